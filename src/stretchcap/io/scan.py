"""A folder of lab files sorted into samples: what ``stretchcap init`` finds.

Each file is recognised **by its content** (:func:`classify`): the formats of the registry
(:mod:`stretchcap.io.formats`) of the kinds a sample names, tensile logs first, then LCR logs
(a Bluehill log, :func:`~stretchcap.io.read_bluehill`; an LCR log,
:func:`~stretchcap.io.read_e4980`; and any format registered for those kinds), are tried in
turn where their sniff recognises the file, and the first whose reader reads it names its kind
and format; then a frame-time file (:func:`~stretchcap.io.read_frame_times`). A folder
holding frames (:func:`stretchcap.io.frames.scan_folder`), a video and a multi-page TIFF
stack (:mod:`stretchcap.io.video`) are frames. Nothing else is
parsed here.

Files are grouped into samples by name (:func:`scan_lab`), in any of three layouts:

- a folder per sample: everything inside a sub-folder of the scanned folder belongs to the
  sample named after that sub-folder;
- a folder per instrument (``instron/``, ``lcr/``, ``camera/``, … :data:`INSTRUMENT_FOLDERS`,
  or any sub-folder whose files are all of one kind): its files are named by sample and
  grouped as loose files are;
- loose files, directly in the scanned folder: grouped by the longest name prefix (cut at
  ``_``, ``-``, ``.`` or a space) they share with a file of another kind (``s1_tensile.csv``,
  ``s1_lcr.csv``, ``s1_frames/`` → sample ``s1``).

The draft manifest (:func:`draft_manifest`) reads L0 from the tensile log's metadata in any
unit it finds (mm, cm, m, in) and writes a ``[formats.NAME]`` table for a tester it
recognised other than Bluehill (the columns and layout it read the log by).
"""

from __future__ import annotations

import os
import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stretchcap.errors import StretchcapError
from stretchcap.io._common import check_name
from stretchcap.io.tensile_vocabulary import LENGTH_KEYS, LENGTH_UNITS_MM, log_length_mm  # noqa: F401 (init's L0)

__all__ = [
    "KINDS",
    "DesignSpec",
    "FileKind",
    "FoundSample",
    "LabFile",
    "LabScan",
    "classify",
    "draft_manifest",
    "refusal",
    "scan_lab",
]

#: The kinds of lab file a sample names, in the manifest's key order.
KINDS = ("tensile", "lcr", "frames", "frame_times")
FileKind = str  # one of KINDS
_SEPARATORS = re.compile(r"[_\-. ]+")
#: Sub-folder names (case ignored) that hold one instrument's files, named by sample.
INSTRUMENT_FOLDERS = frozenset(
    {"instron", "bluehill", "zwick", "zwickroell", "testxpert", "shimadzu", "trapezium", "mts",
     "tensile", "tester", "load", "lcr", "e4980", "e4980a", "keysight", "hioki", "capacitance",
     "camera", "cam", "frames", "images", "video", "videos", "photos", "horizon", "tinius",
     "tiniusolsen", "admet", "mtest", "mtestquattro", "mark10", "mesur", "imada", "testworks",
     "gwinstek", "keithley", "lcr6000", "im3536"}
)  # fmt: skip
_SKIPPED = {"experiment.toml"}


@dataclass(frozen=True)
class LabFile:
    """One recognised file or frames folder, with the metadata of the reader that read it and
    the name of its format (:data:`stretchcap.io.formats.FORMATS`; None for frames and frame
    times, which are not in the registry)."""

    path: Path
    kind: FileKind
    metadata: dict[str, Any]
    format: str | None = None


@dataclass
class FoundSample:
    """The files found for one sample; ``extra`` holds further files of a kind it has."""

    id: str
    files: dict[FileKind, LabFile] = field(default_factory=dict)
    extra: list[LabFile] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        """True when it has the two files every sample needs (tensile and LCR logs)."""
        return "tensile" in self.files and "lcr" in self.files


@dataclass
class LabScan:
    """What :func:`scan_lab` found: samples in natural order and the unrecognised paths."""

    root: Path
    samples: list[FoundSample]
    unrecognised: list[Path]
    skipped: list[tuple[Path, str]] = field(default_factory=list)
    """Paths left out, with the reason: not a regular file or folder (a FIFO, a device), or
    a sample whose name is not a plain label (:func:`stretchcap.io._common.check_name`)."""
    reasons: dict[Path, str] = field(default_factory=dict)
    """Why an unrecognised file that a format recognises was not read (:func:`refusal`)."""


_UNREADABLE = (StretchcapError, OSError, UnicodeError)


def _registered(path: Path, refused: dict[Path, str] | None = None) -> LabFile | None:
    """The first format of the registry's tensile and LCR kinds, in that order, whose sniff
    recognises ``path`` and whose reader reads it; None when there is none, and then, where
    a format recognised it, the first kind's refusal in ``refused[path]`` (its one reader's
    error, or the formats' joint one: :func:`stretchcap.io.formats.read_lab_file`'s)."""
    from stretchcap.io import formats

    try:
        head = formats.file_head(path)
    except _UNREADABLE as exc:
        _keep(refused, path, exc)
        return None
    first: list[tuple[Any, Exception]] = []
    for kind in (k for k in KINDS if k in formats.KINDS):  # tensile, then lcr; not frames
        failed: list[tuple[Any, Exception]] = []
        for fmt in formats.formats_of(kind):
            if not fmt.sniff(head):
                continue
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # a reader's notes matter once it is chosen
                    _, metadata = fmt.read(path)
            except _UNREADABLE as exc:
                failed.append((fmt, exc))
                continue
            return LabFile(path, kind, metadata, fmt.name)
        first = first or failed
    if first:
        _keep(refused, path, first[0][1] if len(first) == 1 else formats._refused(path, first))
    return None


def _keep(refused: dict[Path, str] | None, path: Path, exc: Exception) -> None:
    """Keep in ``refused`` why ``path`` was not read: the reason (with its line) of an
    :class:`~stretchcap.errors.InputFileError`, else the error's text."""
    from stretchcap.errors import InputFileError

    if refused is None:
        return
    if isinstance(exc, InputFileError):
        refused[path] = exc.reason if exc.line is None else f"line {exc.line}: {exc.reason}"
    else:
        refused[path] = str(exc)


def refusal(path: str | os.PathLike) -> str | None:
    """Why a file that :func:`classify` does not take is not read, where a tensile or LCR
    format recognises it (its reader's refusal, which says what to set); None where no
    format recognises it (or one reads it)."""
    refused: dict[Path, str] = {}
    _registered(Path(path), refused)
    return refused.get(Path(path))


def classify(path: str | os.PathLike, refused: dict[Path, str] | None = None) -> LabFile | None:
    """The kind of one file or folder, told by reading it; None when no reader takes it.

    Parameters
    ----------
    path : path-like
        A file (a video or a multi-page TIFF stack is frames; others are tried with the
        registry's tensile and LCR formats that recognise them, then as a frame-time file)
        or a folder (a frames folder when it holds frames).
    refused : dict, optional
        Where a tensile or LCR format recognises a file it cannot read, why
        (:func:`refusal`), by path.

    Returns
    -------
    LabFile or None
        The kind, the reader's metadata (for a frames folder: ``n_frames``, ``first``) and
        the format.
    """
    from stretchcap.io.frames import read_frame_times, scan_folder
    from stretchcap.io.video import is_video

    path = Path(path)
    if path.is_dir() or is_video(path):  # a folder of frames, a video or a TIFF stack
        try:
            frames = scan_folder(path)
        except StretchcapError:
            return None
        return LabFile(path, "frames", {"n_frames": len(frames), "first": frames[0].name})
    found = _registered(path, refused)
    if found is not None:
        return found
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _, metadata = read_frame_times(path)
    except _UNREADABLE:
        return None
    return LabFile(path, "frame_times", metadata)


def _natural(text: str) -> list[Any]:
    from stretchcap.io.frames import natural_key

    return natural_key(text)


def _walk(
    folder: Path,
    found: list[LabFile],
    unrecognised: list[Path],
    skipped: list[tuple[Path, str]],
    refused: dict[Path, str],
) -> None:
    """Classify every entry below ``folder`` (hidden ones skipped); frames folders whole.
    Anything but a regular file or a folder (a FIFO, a socket, a device: opening one could
    block for ever) is skipped with a note, never opened (a link to a file is judged by its
    target); a link to a folder is skipped with a note, not followed (it may loop back, or
    lead outside the folder scanned)."""
    import stat

    for entry in sorted(folder.iterdir(), key=lambda p: _natural(p.name)):
        if entry.name.startswith(".") or entry.name in _SKIPPED:
            continue
        try:
            mode = entry.stat().st_mode
        except OSError as exc:
            skipped.append((entry, f"cannot be read ({exc.strerror or exc})"))
            continue
        if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
            skipped.append((entry, "not a regular file or folder"))
            continue
        if stat.S_ISDIR(mode) and entry.is_symlink():  # a loop, or a folder outside
            skipped.append((entry, "a symbolic link"))
            continue
        item = classify(entry, refused)
        if item is not None:
            found.append(item)
        elif entry.is_dir():
            _walk(entry, found, unrecognised, skipped, refused)
        else:
            unrecognised.append(entry)


def _tokens(name: str) -> list[str]:
    return [t for t in _SEPARATORS.split(name) if t]


def _prefix(name: str, n_tokens: int) -> str:
    """The part of ``name`` up to the end of its ``n_tokens``-th token."""
    seen = 0
    for match in re.finditer(r"[^_\-. ]+", name):
        seen += 1
        if seen == n_tokens:
            return name[: match.end()]
    return name


#: Words that name a file's kind at the end of its name (``s1_tensile.csv``, ``s1_frames``).
KIND_WORDS = frozenset(
    {"tensile", "instron", "bluehill", "load", "lcr", "capacitance", "cap", "frames", "frame",
     "times", "time", "images", "video", "camera", "cam", "log", "data", "raw", "stack"}
)  # fmt: skip


def _loose_key(item: LabFile, loose: list[LabFile]) -> str:
    """The sample of a file grouped by name (in the scanned folder itself or an instrument
    folder): its name less the words that name its kind at the end (:data:`KIND_WORDS`),
    when there are such words; else the longest name prefix it shares with a file of
    another kind (its whole stem when it shares none)."""
    stem = item.path.stem if item.path.is_file() else item.path.name
    mine = _tokens(stem)
    kept = len(mine)
    while kept > 1 and mine[kept - 1].lower() in KIND_WORDS:
        kept -= 1
    if kept < len(mine):
        return _prefix(stem, kept)
    best = 0
    for other in loose:
        if other.kind == item.kind:
            continue
        theirs = _tokens(other.path.stem if other.path.is_file() else other.path.name)
        n = 0
        while n < min(len(mine), len(theirs)) and mine[n] == theirs[n]:
            n += 1
        best = max(best, n)
    return _prefix(stem, best) if best else stem


def _instrument_folders(root: Path, found: list[LabFile]) -> set[str]:
    """The sub-folders of ``root`` that hold one instrument's files: named as one
    (:data:`INSTRUMENT_FOLDERS`), or holding at least two items, all of one kind, none of
    them deeper than the folder itself (frames folders apart)."""
    kinds: dict[str, set[str]] = {}
    counts: dict[str, int] = {}
    deep: set[str] = set()
    for item in found:
        rel = item.path.relative_to(root)
        if len(rel.parts) < 2:
            continue
        top = rel.parts[0]
        kinds.setdefault(top, set()).add(item.kind)
        counts[top] = counts.get(top, 0) + 1
        if len(rel.parts) > 2:
            deep.add(top)
    return {
        top
        for top in kinds
        if top.lower() in INSTRUMENT_FOLDERS
        or (len(kinds[top]) == 1 and counts[top] > 1 and top not in deep)
    }


def _loose(item: LabFile, root: Path, by_instrument: set[str]) -> bool:
    """Whether ``item`` is grouped by its name: in ``root`` itself or an instrument folder."""
    parts = item.path.relative_to(root).parts
    return len(parts) == 1 or parts[0] in by_instrument


def scan_lab(folder: str | os.PathLike) -> LabScan:
    """Find the lab files below ``folder`` and group them into samples by name.

    Parameters
    ----------
    folder : path-like
        The campaign folder (a folder per sample, or every file in the folder itself).

    Returns
    -------
    LabScan
        The samples (in natural order of their ids; a sample's first file of each kind is
        used, further ones are in ``extra``) and every file no reader recognised.

    Raises
    ------
    StretchcapError
        ``folder`` is not a folder.
    """
    root = Path(folder)
    if not root.is_dir():
        raise StretchcapError(f"{root}: not a folder")
    found: list[LabFile] = []
    unrecognised: list[Path] = []
    skipped: list[tuple[Path, str]] = []
    refused: dict[Path, str] = {}  # why a recognised file was not read: one read per file
    _walk(root, found, unrecognised, skipped, refused)
    by_instrument = _instrument_folders(root, found)
    loose = [f for f in found if _loose(f, root, by_instrument)]
    samples: dict[str, FoundSample] = {}
    for item in found:
        rel = item.path.relative_to(root)
        key = _loose_key(item, loose) if item in loose else rel.parts[0]
        sample = samples.setdefault(key, FoundSample(key))
        if item.kind in sample.files:
            sample.extra.append(item)
        else:
            sample.files[item.kind] = item
    ordered = []
    for key in sorted(samples, key=_natural):
        try:
            check_name(key, "sample id")
        except StretchcapError as exc:
            for f in samples[key].files.values():
                skipped.append((f.path, f"its sample's name is refused: {exc}"))
            continue
        ordered.append(samples[key])
    reasons = {p: refused[p] for p in unrecognised if p.is_file() and p in refused}
    return LabScan(root, ordered, unrecognised, skipped, reasons)


# ---------------------------------------------------------------------------------------------
# the draft manifest of `stretchcap init`


@dataclass(frozen=True)
class DesignSpec:
    """A design given by the user: gauge length, width, dielectric thickness [mm], ε_r."""

    length_mm: float
    width_mm: float
    thickness_mm: float
    eps_r: float | None = None


def _placeholder_eps_r(spec: DesignSpec) -> float:
    """ε_r that gives the design the standard sensor's C0 (the paper's 50 pF) over its
    stretchable length (gauge and both default transitions), a placeholder to confirm."""
    from stretchcap import paper
    from stretchcap.geometry import SensorGeometry

    length = (spec.length_mm + 2 * paper.TRANSITION_LENGTH * 1e3) * 1e-3
    return round(
        SensorGeometry.eps_r_for(
            paper.STANDARD_C0, length, spec.width_mm * 1e-3, spec.thickness_mm * 1e-3
        ),
        4,
    )


def _design_fields(spec: DesignSpec | None) -> dict[str, Any]:
    """A design's keys: the given dimensions, or the paper's standard sensor marked TODO;
    every optional key with its default (the reader's, :mod:`stretchcap.io.manifest`)."""
    from stretchcap import paper
    from stretchcap.io.manifest import _DESIGN
    from stretchcap.io.manifest_writer import TODO, Entry

    given = spec is not None
    if spec is None:
        spec = DesignSpec(
            paper.STANDARD_LENGTH * 1e3, paper.STANDARD_WIDTH * 1e3, paper.STANDARD_THICKNESS * 1e3
        )
    mark = "as given" if given else f"{TODO}: placeholder, the paper's standard sensor"
    eps = (
        Entry(spec.eps_r, "as given")
        if spec.eps_r is not None
        else Entry(_placeholder_eps_r(spec), f"{TODO}: placeholder, gives the paper's C0 50 pF")
    )
    fields: dict[str, Any] = {
        "length_mm": Entry(spec.length_mm, f"gauge length [mm], {mark}"),
        "width_mm": Entry(spec.width_mm, f"electrode width [mm], {mark}"),
        "thickness_mm": Entry(spec.thickness_mm, f"dielectric thickness [mm], {mark}"),
        "eps_r": eps,
    }
    for key, (_, required, default) in _DESIGN.items():
        if not required:
            fields[key] = Entry(default, "default (ours; docs/manifest.md)")
    return fields


def _l0_guess(tensile: LabFile, design: dict[str, Any]) -> Any:
    """L0 [mm]: the tensile log's specimen length in any unit it gives (a guess,
    :func:`log_length_mm`), else the design's stretchable length (gauge and both
    transitions, a placeholder)."""
    from stretchcap.io.manifest_writer import TODO, Entry

    found = log_length_mm(tensile.metadata)
    if found is not None:
        value, given = found
        return Entry(
            round(value, 6), f"{TODO}: the tensile log's {given}; L0 after precycling [mm]"
        )
    gauge = design["length_mm"].value + 2 * design["transition_length_mm"].value
    return Entry(gauge, f"{TODO}: placeholder, the design's stretchable length [mm]")


def tensile_description(tensile: LabFile) -> dict[str, Any] | None:
    """The ``[formats.NAME]`` table of a tensile log recognised as another tester's than
    Bluehill (testXpert, Trapezium, …): the layout and the columns its reader took, so the
    manifest says how the log is read; None for a Bluehill log or an unknown format."""
    meta = tensile.metadata
    if tensile.format in (None, "bluehill") or "columns" not in meta:
        return None
    table: dict[str, Any] = {}
    if meta.get("delimiter"):
        table["delimiter"] = "tab" if meta["delimiter"] == "\t" else meta["delimiter"]
    for key in ("decimal", "encoding"):
        if meta.get(key):
            table[key] = meta[key]
    if meta.get("header_line"):
        table["header_row"] = meta["header_line"]
        table["units_row"] = meta.get("units_line") or 0
    units = meta.get("units") or {}
    for key, glossary in (("time", "time_s"), ("extension", "extension_m"), ("load", "load_n")):
        column = meta["columns"].get(glossary)
        if column is not None:
            table[key] = {
                "column": column,
                **({"unit": units[glossary]} if units.get(glossary) else {}),
            }
    if (meta.get("description") or {}).get("extension_from_position"):  # MTS: from its first
        table["extension_from_position"] = True  # reading, as the recognised reader reads it
    return table if _reads_alike(tensile, table) else None


def _reads_alike(tensile: LabFile, table: dict[str, Any]) -> bool:
    """Whether ``table``, as a ``[formats.NAME]`` description, reads the log to the numbers
    its recognised reader read (a layout the plain table cannot say, as Trapezium's
    specimen blocks, is left to that reader)."""
    import numpy as np

    from stretchcap.io import formats
    from stretchcap.io.formats import read_tensile
    from stretchcap.io.tensile_layout import tensile_format

    assert tensile.format is not None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            want, _ = formats.FORMATS[tensile.format].read(tensile.path)
            got, _ = read_tensile(tensile.path, tensile_format(tensile.format, table))
    except _UNREADABLE:
        return False
    columns = ["time_s", "extension_m", "load_n"]
    return (
        got.shape == want.shape
        and set(columns) <= set(got.columns)
        and bool(np.allclose(got[columns], want[columns], rtol=0, atol=0, equal_nan=True))
    )


def _sample_fields(
    found: FoundSample,
    root: Path,
    design: tuple[str, bool],
    design_fields: dict[str, Any],
    view: str | None,
    px_per_mm: float | None,
    tensile_format: str | None = None,
) -> dict[str, Any]:
    from stretchcap.io.manifest_writer import TODO, Entry

    def rel(kind: str) -> str:
        return found.files[kind].path.relative_to(root).as_posix()

    def recognised(kind: str) -> str:
        from stretchcap.io.formats import FORMATS

        fmt = found.files[kind].format
        return f"recognised as {FORMATS[fmt].label if fmt in FORMATS else kind}"

    fields: dict[str, Any] = {
        "id": Entry(found.id, "from the file names"),
        "design": Entry(design[0], "by name" if design[1] else f"{TODO}: guessed"),
        "l0_mm": _l0_guess(found.files["tensile"], design_fields),
        "tensile": Entry(rel("tensile"), recognised("tensile")),
        "lcr": Entry(rel("lcr"), recognised("lcr")),
    }
    if tensile_format is not None:
        fields["tensile_format"] = Entry(
            tensile_format, f"the [formats.{tensile_format}] table below: how it was read"
        )
    frames = "frames" in found.files
    if frames or view is not None:
        fields["view"] = (
            Entry(view, "as given")
            if view is not None
            else Entry("width", f"{TODO}: 'width' or 'thickness', what the camera saw")
        )
    if frames:
        n = found.files["frames"].metadata["n_frames"]
        holder = "a folder" if found.files["frames"].path.is_dir() else "a file"
        fields["frames"] = Entry(rel("frames"), f"{holder} of {n} frames")
        if "frame_times" in found.files:
            fields["frame_times"] = Entry(rel("frame_times"), "recognised as a frame-time file")
        else:
            fields["frame_times"] = Entry(None, _times_from_names(found.files["frames"]))
    if frames or px_per_mm is not None:
        fields["px_per_mm"] = (
            Entry(px_per_mm, "as given")
            if px_per_mm is not None
            else Entry(None, f"{TODO}: the camera scale [px/mm], or set [camera] px_per_mm")
        )
    fields["clock_offset_s"] = Entry(None, "optional: estimated by cross-correlation when absent")
    return fields


def _times_from_names(frames: LabFile) -> str:
    """The comment of an absent ``frame_times``: the frames' times from their names (the
    default pattern matches them), a video's from its container, or what to set."""
    from stretchcap.io.frames import frame_table
    from stretchcap.io.manifest_writer import TODO

    try:
        _, meta = frame_table(frames.path)
    except _UNREADABLE as exc:
        return f"{TODO}: no frame-time file found, and {exc}"
    if meta.get("layout") == "container":
        return "none found: the video's own times (frame index over frame rate)"
    return f"none found: the times in the frames' names, by {meta['pattern']}"


def _design_of(sample_id: str, designs: Sequence[str]) -> tuple[str, bool]:
    """The design whose name the sample's id starts with (the longest), else the first; and
    whether that is sure (a match, or the only design)."""
    matches = [d for d in designs if sample_id.startswith(d)]
    if matches:
        return max(matches, key=len), True
    return designs[0], len(designs) == 1


def draft_manifest(
    scan: LabScan,
    designs: Mapping[str, DesignSpec] | None = None,
    views: Mapping[str, str] | None = None,
    px_per_mm: Mapping[str, float] | None = None,
) -> str:
    """The text of a commented ``experiment.toml`` for what :func:`scan_lab` found.

    Every default is written out, every guess and placeholder marked ``TODO confirm``;
    incomplete samples and unrecognised files are listed as comments at the end.

    Parameters
    ----------
    scan : LabScan
    designs : mapping, optional
        Design name → :class:`DesignSpec` (dimensions in [mm]); without it one design
        ``standard`` with the paper's standard sensor as placeholder.
    views : mapping, optional
        Sample id → ``"width"`` or ``"thickness"``.
    px_per_mm : mapping, optional
        Sample id → camera scale [px/mm].

    Raises
    ------
    StretchcapError
        No complete sample (a tensile and an LCR log) was found, or an option names a
        sample that was not found.
    """
    from stretchcap.io.manifest_writer import TODO, new_manifest

    views, px_per_mm = dict(views or {}), dict(px_per_mm or {})
    complete = [s for s in scan.samples if s.complete]
    ids = {s.id for s in complete}
    for option, given in (("--view", views), ("--px-per-mm", px_per_mm)):
        unknown = sorted(set(given) - ids)
        if unknown:
            raise StretchcapError(
                f"{option} {unknown[0]}: no such sample found (found: {', '.join(sorted(ids))})"
            )
    if not complete:
        raise StretchcapError(
            f"{scan.root}: no sample with both a tensile log and an LCR log found" + _unplaced(scan)
        )
    specs: dict[str, DesignSpec | None] = dict(designs) if designs else {"standard": None}
    design_fields = {name: _design_fields(spec) for name, spec in specs.items()}
    formats, named = _descriptions(complete)
    samples = []
    for s in complete:
        design = _design_of(s.id, list(specs))
        if designs is None:
            design = (design[0], False)
        samples.append(
            _sample_fields(
                s,
                scan.root,
                design,
                design_fields[design[0]],
                views.get(s.id),
                px_per_mm.get(s.id),
                named.get(s.id),
            )
        )
    header = [
        f"experiment.toml written by `stretchcap init` from the files in {scan.root.name}/.",
        f"Values marked '{TODO}' are guesses or placeholders: check each one.",
        "Keys and defaults: docs/manifest.md. Then run `stretchcap check` on this folder.",
    ]
    return new_manifest(
        scan.root.name,
        design_fields,
        samples,
        header=header,
        footer=_footer(scan),
        analysis=default_analysis(),
        formats=formats,
    )


def _descriptions(complete: list[FoundSample]) -> tuple[dict[str, Any], dict[str, str]]:
    """The ``[formats.NAME]`` tables of the samples' tensile logs (:func:`tensile_description`),
    one per distinct layout, named after the format (``testxpert2``, ``testxpert2-2``, …),
    and the name each sample's log is read by."""
    tables: dict[str, Any] = {}
    named: dict[str, str] = {}
    for s in complete:
        table = tensile_description(s.files["tensile"])
        if table is None:
            continue
        base = str(s.files["tensile"].format)
        same = [k for k, v in tables.items() if v == table and k.startswith(base)]
        name = same[0] if same else base
        k = 2
        while name in tables and tables[name] != table:
            name, k = f"{base}-{k}", k + 1
        tables[name] = table
        named[s.id] = name
    return tables, named


def _unplaced(scan: LabScan, most: int = 10) -> str:
    """What was found but placed in no complete sample, named (the first ``most`` of each)."""

    def named(paths: list[Path]) -> str:
        shown = ", ".join(p.relative_to(scan.root).as_posix() for p in paths[:most])
        return shown + (f" and {len(paths) - most} more" if len(paths) > most else "")

    parts = []
    for s in scan.samples:
        kinds = ", ".join(f"{k} {f.path.relative_to(scan.root).as_posix()}"
                          for k, f in s.files.items())  # fmt: skip
        parts.append(f"sample {s.id} has {kinds}")
    if scan.unrecognised:
        parts.append(f"{len(scan.unrecognised)} unrecognised file(s): {named(scan.unrecognised)}")
    if scan.skipped:
        parts.append(f"skipped: {named([p for p, _ in scan.skipped])}")
    return f" ({'; '.join(parts)})" if parts else ""


def _why(scan: LabScan, path: Path) -> str:
    """`` (why it was not read)`` for an unrecognised file a format recognises, else ``""``."""
    why = scan.reasons.get(path)
    return f" ({why})" if why else ""


def default_analysis() -> dict[str, Any]:
    """The ``[analysis]`` table ``init`` writes: every key commented out with its default,
    unit and meaning (uncomment one to set it; ``analyze``'s options override it)."""
    from stretchcap.io.analysis_table import ANALYSIS_KEYS
    from stretchcap.io.manifest_writer import Entry

    return {
        key: Entry(s.default, f"{s.unit}; {s.help}", commented=True)
        for key, s in ANALYSIS_KEYS.items()
    }


def _footer(scan: LabScan) -> list[str]:
    lines = []
    for s in scan.samples:
        if not s.complete:
            missing = [k for k in ("tensile", "lcr") if k not in s.files]
            have = ", ".join(f.path.relative_to(scan.root).as_posix() for f in s.files.values())
            lines.append(f"incomplete sample {s.id} (no {' and no '.join(missing)} log): {have}")
        lines += [
            f"also found for {s.id}, not used: {f.path.relative_to(scan.root).as_posix()} "
            f"({f.kind})"
            for f in s.extra
        ]
    lines += [f"unrecognised: {p.relative_to(scan.root).as_posix()}{_why(scan, p)}"
              for p in scan.unrecognised]  # fmt: skip
    lines += [f"skipped: {p.relative_to(scan.root).as_posix()}: {why}" for p, why in scan.skipped]
    return ([""] if lines else []) + lines
