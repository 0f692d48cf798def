"""The pre-flight of ``stretchcap check``: what ``analyze`` will find, without decoding a frame.

:func:`check_campaign` reads the manifest and, per sample, runs the pipeline's own sample
step (:func:`~stretchcap.pipeline.sample.process_sample`) with the frames left out — the
readers, the clock sync, the RC and tab corrections and every plausibility check that
needs no frame run exactly as in ``analyze`` — then lists the frames, checks their headers
and their times against the tensile record, and applies the campaign's own check
(:func:`shared_files`, which ``analyze`` calls too). What only the gauge can tell (the
frames' edges, flagged frames, the reference frames at rest) is listed in
:data:`ANALYZE_ONLY`.

A sample is *excluded* here only where ``analyze`` would exclude it too, so the command's
exit code is that of ``analyze`` without flags (``docs/exit-codes.md``).
"""

from __future__ import annotations

import os
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from stretchcap import io, sync
from stretchcap.errors import StretchcapError
from stretchcap.io._text import read_text
from stretchcap.io.image_size import declared_header
from stretchcap.pipeline.results import AnalysisSettings, SampleResult
from stretchcap.pipeline.sample import (
    Readers,
    _check_frames_listed,
    _loading,
    no_frames_note,
    process_sample,
)

if TYPE_CHECKING:
    import pandas as pd

    from stretchcap.io.manifest import Campaign, Design, Sample

__all__ = [
    "ANALYZE_ONLY",
    "CampaignCheck",
    "SampleCheck",
    "check_campaign",
    "check_sample",
    "shared_files",
]

#: The checks only ``analyze`` can make: they need the frames decoded and gauged.
ANALYZE_ONLY = (
    "the width or thickness gauged on each frame, and the frames it flags (left out)",
    "a sample whose frames were all flagged (refused)",
    "a usable frame at rest for the reference dimension (refused without one)",
    "frames listed in the frame-time file but missing from the folder: whether enough remain",
)


@dataclass
class SampleCheck:
    """What the pre-flight found for one sample.

    ``files`` maps each manifest key (``tensile``, ``lcr``, ``frames``) to how its file
    will be read; ``excluded`` is the reason ``analyze`` would exclude the sample, or None.
    """

    id: str
    design: str
    files: dict[str, dict[str, Any]] = field(default_factory=dict)
    defaults: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    suspect: list[str] = field(default_factory=list)
    excluded: str | None = None


@dataclass
class CampaignCheck:
    """The pre-flight of a campaign: per sample, the settings that will apply
    (``settings_set``: the keys the manifest's ``[analysis]`` table sets, the others are
    defaults), and the campaign's problems (``problems``: what makes ``analyze`` fail as a
    whole)."""

    experiment: Path
    samples: dict[str, SampleCheck]
    settings: dict[str, Any]
    settings_set: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    @property
    def would_fail(self) -> bool:
        """True when ``analyze`` without flags would exit 2 (a sample excluded, a problem)."""
        return self.exit_code() == 2

    def excluded(self, strict: bool = False) -> dict[str, str]:
        """The samples ``analyze`` would exclude, with the reason; ``strict`` adds those with
        a failed plausibility check (``analyze --strict``)."""
        out = {sid: s.excluded for sid, s in self.samples.items() if s.excluded}
        for sid, s in self.samples.items() if strict else ():
            if sid not in out and s.suspect:
                out[sid] = "strict: " + "; ".join(s.suspect)
        return out

    def exit_code(self, strict: bool = False, allow_partial: bool = False) -> int:
        """The exit code of ``analyze`` with these flags (``docs/exit-codes.md``): 2 for a
        problem of the campaign or when no sample is left, in every column; 2 for an excluded
        sample unless ``allow_partial``; else 0."""
        excluded = self.excluded(strict)
        if self.problems or (self.samples and len(excluded) == len(self.samples)):
            return 2
        return 2 if excluded and not allow_partial else 0

    def to_dict(self, strict: bool = False, allow_partial: bool = False) -> dict[str, Any]:
        """Plain values (``check --format json``), for ``analyze`` with these flags:
        ``would_fail`` and ``exit_code`` its exit, ``excluded`` (also per sample) the samples
        it would exclude and why."""
        excluded = self.excluded(strict)
        code = self.exit_code(strict, allow_partial)
        return {
            "experiment": str(self.experiment),
            "would_fail": code == 2,
            "exit_code": code,
            "excluded": excluded,
            "problems": list(self.problems),
            "samples": {
                sid: {
                    "design": s.design,
                    "files": s.files,
                    "defaults": s.defaults,
                    "notes": s.notes,
                    "suspect": s.suspect,
                    "excluded": excluded.get(sid),
                }
                for sid, s in self.samples.items()
            },
            "settings": self.settings,
            "settings_set": list(self.settings_set),
            "analyze_only": list(ANALYZE_ONLY),
        }


_NAMED_OTHERS = 3  # other samples a shared-file note names; the rest are counted


def shared_files(campaign: Campaign) -> dict[str, list[str]]:
    """The campaign-level check: samples naming the same input file (a copy-paste slip).

    Returns
    -------
    dict
        Sample id → one note per shared file (``"X is also named by sample B"``); a failed
        plausibility check on every sample involved.
    """
    users: dict[Path, list[str]] = {}
    for s in campaign.samples:
        paths = [s.tensile, s.lcr, s.frame_times, s.frames]
        for p in {Path(p).resolve() for p in paths if p is not None}:
            users.setdefault(p, []).append(s.id)
    notes: dict[str, list[str]] = {}
    for path, ids in users.items():
        for sid in ids if len(ids) > 1 else []:
            others = [i for i in ids if i != sid]
            named = ", ".join(others[:_NAMED_OTHERS])
            if len(others) > _NAMED_OTHERS:  # a note per sample, not the whole list in each
                named += f" and {len(others) - _NAMED_OTHERS} more"
            notes.setdefault(sid, []).append(f"{path.name} is also named by sample {named}")
    return notes


_ID = "\x00sample id\x00"
"""The id a sample shared by its look-alikes is analysed under (:meth:`_ReadOnce.analysis`),
then replaced by each one's own: no id or path holds it."""


def _file_key(path: Any) -> str:
    """A file as the memo of ``check`` knows it: its resolved path and its stat (size,
    modification time, inode), so that a file changed between two reads is read again."""
    resolved = Path(path).resolve()
    try:
        st = resolved.stat()
    except OSError:
        return f"{resolved}|-"
    return f"{resolved}|{st.st_size}|{st.st_mtime_ns}|{st.st_ino}"


class _ReadOnce:
    """The readers of one ``check``: each file read once whatever number of samples name it
    (1000 samples naming one log read it 2000 times), keyed by the reader, the resolved
    path and the options it is read with. A hit hands back a copy of the table and of the
    metadata, issues the reader's warnings again (``process_sample`` puts them into the
    sample's notes) and raises its error again."""

    def __init__(self) -> None:
        self._done: dict[tuple[str, ...], tuple[Any, list[warnings.WarningMessage]]] = {}
        self._analysed: dict[tuple[str, ...], SampleResult] = {}
        self.reads = 0  # files actually read (for the test that counts them)
        self.analyses = 0  # samples actually analysed (the same, for the analyses)

    def __call__(self, kind: str, reader: Any, path: Any, *args: Any, **kw: Any) -> Any:
        key = (kind, _file_key(path), repr((args, sorted(kw.items()))))
        if key not in self._done:
            self.reads += 1
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                try:
                    out: Any = reader(path, *args, **kw)
                except (StretchcapError, OSError) as exc:
                    out = exc
            self._done[key] = (out, list(caught))
        out, caught = self._done[key]
        for w in caught:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        if isinstance(out, BaseException):
            raise out
        df, meta = out
        return df.copy(), dict(meta)

    def analysis(self, sample: Sample, design: Design, settings: AnalysisSettings) -> SampleResult:
        """:func:`process_sample` of a sample, its frames set aside (checked apart, none
        decoded), analysed once for all the samples that differ from it by their id alone
        (1000 samples naming one pair of logs: one analysis, not 1000), keyed by its fields,
        its design, the settings and its files' resolved paths and stats. Each sample gets
        a copy of the result under its own id."""
        import copy

        files = (sample.tensile, sample.lcr)
        key: tuple[str, ...] = (repr(replace(sample, id="")), repr(design), repr(settings))
        key += tuple(_file_key(p) for p in files if p is not None)
        if key not in self._analysed:
            self.analyses += 1
            self._analysed[key] = process_sample(
                replace(sample, id=_ID, frames=None, frame_times=None),
                replace(design, measure_poisson=False),
                settings,
                readers=self.readers(),
            )
        result = copy.deepcopy(self._analysed[key])
        result.id = sample.id
        result.notes = [n.replace(_ID, sample.id) for n in result.notes]
        result.suspect = [n.replace(_ID, sample.id) for n in result.suspect]
        result.error = None if result.error is None else result.error.replace(_ID, sample.id)
        return result

    def readers(self) -> Readers:
        """These readers as :func:`process_sample` takes them."""
        return Readers(
            tensile=lambda p, *a, **k: self("tensile", io.read_tensile, p, *a, **k),
            lcr=lambda p, *a, **k: self("lcr", io.read_lcr, p, *a, **k),
            frame_table=lambda p, *a, **k: self("frame_table", io.frame_table, p, *a, **k),
        )


def _span(df: pd.DataFrame) -> list[float] | None:
    t = df["time_s"].to_numpy(float) if "time_s" in df else np.array([])
    t = t[np.isfinite(t)]
    return [float(t.min()), float(t.max())] if t.size else None


def _read(reader: Any, path: Path) -> tuple[Any, dict[str, Any]]:
    """A reader's table and a description of how it read the file (or why it could not)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # process_sample puts them into the notes
            df, meta = reader(path)
    except (StretchcapError, OSError) as exc:
        return None, {"path": str(path), "error": str(exc)}
    keys = ("format", "layout", "function", "circuit", "time_origin", "delimiter", "decimal",
            "header_line", "units_line", "encoding", "units", "masked",
            "description", "pattern")  # fmt: skip
    info = {"path": str(path), **{k: meta[k] for k in keys if k in meta}}
    if isinstance(meta.get("columns"), dict):  # glossary name → the file's own
        info["file_columns"] = meta["columns"]
    info.update(columns=[str(c) for c in df.columns], rows=len(df), time_span_s=_span(df))
    return df, info


def _headers(folder: Path, names: list[str]) -> dict[str, Any]:
    """Sizes and pixel modes of the listed frames from their headers, counted by
    ``WxH MODE`` (``600x280 8-bit grey``; Pillow reads only the header on open; nothing is
    decoded; an image over the pixel limit was refused before)."""
    sizes: dict[str, int] = {}
    unreadable = []
    for name in names:
        path = folder / name
        if not path.is_file():
            continue
        header = declared_header(path)
        if header is None:
            unreadable.append(name)
            continue
        key = f"{header[0]}x{header[1]} {header[2]}"
        sizes[key] = sizes.get(key, 0) + 1
    return {"sizes": sizes, "unreadable_headers": unreadable}


def _check_frames(
    sample: Sample,
    tensile: pd.DataFrame | None,
    check: SampleCheck,
    result: Any,
    readers: Readers,
) -> None:
    """The frames of a sample that ``analyze`` gauges: listed, header-checked and placed on
    the tensile clock; an exclusion where ``analyze`` would refuse the sample."""
    assert sample.frames is not None
    times = sample.frame_times  # a frame given by number is the file carrying it, and
    pattern = sample.frame_time_pattern  # without a file its time is in its name, as in analyze
    ft, info = _read(lambda p: readers.frame_table(p, times, pattern=pattern), sample.frames)
    info["path"] = str(times if times is not None else sample.frames)
    folder = Path(sample.frames)
    images = sorted(p.name for p in folder.iterdir()) if folder.is_dir() else []
    check.files["frames"] = {"path": str(folder), "files": len(images), "frame_times": info}
    if ft is None:
        check.excluded = check.excluded or info["error"]
        return
    try:  # the pipeline's own check, notes into result; an image over the pixel limit
        _check_frames_listed(sample, ft, result)  # refuses the sample, as in analyze
    except StretchcapError as exc:
        check.excluded = check.excluded or str(exc)
        return
    check.files["frames"].update(_headers(folder, [str(f) for f in ft["frame"]]))
    if sample.px_per_mm is None:
        check.excluded = check.excluded or f"sample {sample.id}: no px_per_mm (sample or [camera])"
    if tensile is None or not result.ok or not np.isfinite(result.offset_s):
        return
    try:  # the frames on the tensile clock, and the loading ones the gauge opens, as analyze
        synced = sync.align(tensile, None, ft, l0_m=sample.l0, clock_offset_s=result.offset_s)
        assert synced.frames is not None
        load = _loading(synced.frames["strain"].to_numpy(float))
        io.frame_paths([folder / str(name) for name in synced.frames["frame"][load]])
    except StretchcapError as exc:
        check.excluded = check.excluded or str(exc)


def _defaults(raw: dict[str, Any], sample: Sample, index: int) -> list[str]:
    """The defaults that apply to a sample: its design's keys left out, a camera scale from
    ``[camera]``, a clock offset to be estimated."""
    from stretchcap.io.manifest import _DESIGN

    given = (raw.get("designs") or {}).get(sample.design) or {}
    out = [
        f"designs.{sample.design}.{key} = {default!r} (default)"
        for key, (_, required, default) in _DESIGN.items()
        if not required and key not in given
    ]
    mine = (raw.get("samples") or [{}] * (index + 1))[index]
    if sample.px_per_mm is not None and "px_per_mm" not in mine:
        out.append(f"px_per_mm = {sample.px_per_mm:g} from [camera]")
    if sample.clock_offset_s is None:
        out.append("clock_offset_s: estimated by cross-correlation (capacitance against extension)")
    return out


def _check_sample(
    sample: Sample,
    design: Design,
    settings: AnalysisSettings,
    raw: dict[str, Any],
    index: int,
    read_once: _ReadOnce,
) -> SampleCheck:
    readers = read_once.readers()
    check = SampleCheck(sample.id, sample.design, defaults=_defaults(raw, sample, index))
    tensile, check.files["tensile"] = _read(
        lambda p: readers.tensile(p, sample.tensile_format), sample.tensile
    )
    _, check.files["lcr"] = _read(  # as analyze reads them: by their [formats.NAME] tables
        lambda p: readers.lcr(p, sample.lcr_format, interval_s=sample.lcr_interval_s), sample.lcr
    )
    result = read_once.analysis(sample, design, settings)  # the frames: checked below
    no_frames_note(sample, design, result)  # of the sample as analyze sees it
    check.excluded = result.error
    if sample.frames is not None and design.measure_poisson:
        _check_frames(sample, tensile, check, result, readers)
    elif sample.frames is not None:
        check.notes.append(f"design {design.name} has measure_poisson = false: frames not read")
    check.notes[:0] = result.notes
    check.suspect[:0] = result.suspect
    return check


def check_campaign(
    experiment: str | os.PathLike,
    settings: AnalysisSettings | Mapping[str, Any] | None = None,
    allow_outside: bool = False,
    read_once: _ReadOnce | None = None,
) -> CampaignCheck:
    """Check a campaign before ``analyze``: reads every file but decodes no frame, writes
    nothing.

    Parameters
    ----------
    experiment : path-like
        ``experiment.toml`` or the folder that holds it.
    settings : AnalysisSettings or mapping, optional
        The settings ``analyze`` would be given (as for :func:`~stretchcap.pipeline.analyze`:
        None takes the manifest's ``[analysis]`` table over the defaults).
    allow_outside : bool
        As for :func:`~stretchcap.pipeline.analyze`.
    read_once : optional
        The memo of the files read (a test passes one to count the reads); each file is
        read once whatever number of samples name it.

    Returns
    -------
    CampaignCheck
        Per sample the files as read, the defaults, the notes and failed plausibility
        checks, and whether ``analyze`` would exclude it.

    Raises
    ------
    StretchcapError
        A manifest that cannot be read (as ``analyze`` raises it).
    """
    campaign, meta = io.read_manifest(experiment, allow_outside=allow_outside)
    settings = AnalysisSettings.resolve(campaign.analysis, settings)
    raw = tomllib.loads(read_text(meta["source"]))  # read and checked by read_manifest
    memo = read_once or _ReadOnce()
    checks = {
        s.id: _check_sample(s, campaign.designs[s.design], settings, raw, i, memo)
        for i, s in enumerate(campaign.samples)
    }
    for sid, notes in shared_files(campaign).items():
        checks[sid].notes += notes
        checks[sid].suspect += notes
    out = CampaignCheck(campaign.root, checks, settings.to_dict(), sorted(campaign.analysis))
    results = campaign.root / "results"
    if results.exists():
        out.problems.append(
            f"{results} exists: analyze without flags refuses to replace it (--force or --out)"
        )
    if checks and all(c.excluded for c in checks.values()):
        out.problems.append(f"no usable sample in {campaign.root}")
    return out


def check_sample(experiment: str | os.PathLike, sample_id: str) -> SampleCheck:
    """The pre-flight of one sample of a campaign (as :func:`check_campaign` checks it,
    without the campaign-level checks): what ``acquire`` asks of the sample it has just
    recorded, so that a recording ``analyze`` would exclude (too few readings at a high
    ``--speed-up``) is said at once.

    Raises
    ------
    StretchcapError
        A manifest that cannot be read, or no sample ``sample_id`` in it.
    """
    campaign, meta = io.read_manifest(experiment)
    settings = AnalysisSettings.resolve(campaign.analysis, None)
    raw = tomllib.loads(read_text(meta["source"]))
    for i, s in enumerate(campaign.samples):
        if s.id == sample_id:
            design = campaign.designs[s.design]
            return _check_sample(s, design, settings, raw, i, _ReadOnce())
    raise StretchcapError(f"{meta['source']}: no sample {sample_id!r}")
