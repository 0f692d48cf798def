"""The campaign manifest ``experiment.toml`` (schema in ``docs/manifest.md``).

Loaded with :mod:`tomllib` into typed dataclasses, lengths converted from mm to m and
paths resolved against the folder that holds the manifest. Validation refuses, each by
name: unknown keys, missing fields, wrong types, non-positive lengths, a ``view`` other than
``width``/``thickness``, a sample naming a design that does not exist, duplicate sample ids,
a ``frame_time_pattern`` that is not a regular expression with a group ``t``, and every file a sample names that is not there (all of them
in one error).

Defaults (ours, as in DESIGN.md, where a design leaves them out): ``electrode_thickness_mm``
0.2, ``tab_length_mm`` 15, ``transition_length_mm`` 5, ``measure_poisson`` true.

An ``[analysis]`` table sets the analysis' settings (:mod:`stretchcap.io.analysis_table`:
the keys, their units and defaults); :attr:`Campaign.analysis` holds the keys it sets,
checked, as plain values.

A design may carry what was predicted for it before it was built (``stretchcap design``):
a ``[designs.NAME.prediction]`` table, or a ``prediction_file`` key naming the
``design.json`` that ``stretchcap design --out`` writes (not both). It is read into
:attr:`Campaign.predictions` (:class:`Prediction`), apart from the design itself, so that the
per-sample analysis (and its cache) does not depend on it.
"""

from __future__ import annotations

import math
import os
import re
import sys
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stretchcap import paper
from stretchcap._files import long_number_at
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io._common import Source, check_name, decode, quote, read_bytes
from stretchcap.io._json import load_json
from stretchcap.io.analysis_table import read_analysis_table
from stretchcap.io.lcr_columns import LcrFormat
from stretchcap.io.tensile_layout import TensileFormat, as_tensile, lab_format
from stretchcap.io.video import is_video

__all__ = [
    "manifest_path",
    "read_manifest",
    "parse_manifest",
    "read_designs",
    "Campaign",
    "Design",
    "Prediction",
    "Sample",
    "SCHEMA_VERSION",
]

SCHEMA_VERSION = 1
MM = 1e-3
PF = 1e-12

# key → (type, required, default); lengths in mm become SI fields without the suffix.
_TOP = {
    "schema_version": (int, True, None),
    "name": (str, True, None),
    "camera": (dict, False, None),
    "designs": (dict, True, None),
    "samples": (list, True, None),
    "formats": (dict, False, None),
    "analysis": (dict, False, None),
}
_CAMERA = {"px_per_mm": (float, False, None), "frame_time_pattern": (str, False, None)}


def _MM(metres: float) -> float:  # noqa: N802 - a unit, as in the keys' "_mm"
    """A default of :mod:`stretchcap.paper` [m] as the manifest's mm (rounded to 1 nm: the
    values the manifest has always had, 0.2, 15 and 5)."""
    return round(metres * 1e3, 6)


_DESIGN = {
    "length_mm": (float, True, None),
    "width_mm": (float, True, None),
    "thickness_mm": (float, True, None),
    "electrode_thickness_mm": (float, False, _MM(paper.ELECTRODE_THICKNESS)),
    "eps_r": (float, True, None),
    "tab_length_mm": (float, False, _MM(paper.TAB_LENGTH)),
    "transition_length_mm": (float, False, _MM(paper.TRANSITION_LENGTH)),
    "measure_poisson": (bool, False, True),
    "prediction": (dict, False, None),
    "prediction_file": (str, False, None),
}
_PREDICTION = {
    "c0_pf": (float, True, None),
    "gauge_factor": (float, True, None),
    "strain": (list, True, None),
    "capacitance_pf": (list, True, None),
    "sensitivity_strain": (float, False, None),
    "strain_error_linear": (float, False, None),
    "ratios": (str, False, "paper"),
    "stack": (str, False, None),
    "source": (str, False, None),
}
_SAMPLE = {
    "id": (str, True, None),
    "design": (str, True, None),
    "view": (str, False, None),
    "l0_mm": (float, True, None),
    "tensile": (str, True, None),
    "lcr": (str, True, None),
    "frames": (str, False, None),
    "frame_times": (str, False, None),
    "frame_time_pattern": (str, False, None),
    "px_per_mm": (float, False, None),
    "clock_offset_s": (float, False, None),
    "lcr_interval_s": (float, False, None),
    "lcr_format": (str, False, None),
    "tensile_format": (str, False, None),
    "status": (str, False, None),
    "clock_offset_guess_s": (float, False, None),
    "clock_offset_window_s": (float, False, None),
}
STATUSES = ("complete", "incomplete")
_NON_NEGATIVE = {"electrode_thickness_mm", "tab_length_mm", "transition_length_mm"}
_POSITIVE = {
    "length_mm",
    "width_mm",
    "thickness_mm",
    "eps_r",
    "l0_mm",
    "px_per_mm",
    "lcr_interval_s",
    "clock_offset_window_s",
    "c0_pf",
}
_LARGEST = {
    **{k: paper.MAX_OPTION_LENGTH_MM for k in (*_DESIGN, *_SAMPLE) if k.endswith("_mm")},
    **{k: paper.MAX_OPTION_DURATION_S for k in _SAMPLE if k.endswith("_s")},
    "px_per_mm": paper.MAX_PX_PER_MM,
    "eps_r": paper.MAX_OPTION_EPS_R,
    "c0_pf": paper.MAX_OPTION_CAPACITANCE_PF,
}
"""Largest magnitude of a number key (the command-line options' bounds, ours in
:mod:`stretchcap.paper`): a larger one is refused, as the option would be, by this reader,
so ``check`` and ``analyze`` refuse it alike (``px_per_mm = 1e308`` crashed the gauge)."""
VIEWS = ("width", "thickness")


@dataclass(frozen=True)
class Design:
    """A sensor design; lengths in [m]."""

    name: str
    length: float
    width: float
    thickness: float
    electrode_thickness: float
    eps_r: float
    tab_length: float
    transition_length: float
    measure_poisson: bool


@dataclass(frozen=True)
class Prediction:
    """What was predicted for a design before it was built (``stretchcap design``), SI.

    Attributes
    ----------
    c0 : float
        Predicted active capacitance at rest [F].
    gauge_factor : float
        Predicted (C/C0 − 1)/ε at ``sensitivity_strain`` [-].
    strain, capacitance : tuple of float
        Predicted C(ε): strain [-] (increasing) and capacitance [F].
    sensitivity_strain : float or None
        The strain the gauge factor is taken at [-].
    strain_error_linear : float or None
        Predicted strain-reading error of a linear readout, fraction of full scale [-].
    ratios : str
        Where its Poisson's ratios came from: ``"laminate"`` (the layer stack ``stack``),
        ``"measured"`` or ``"paper"`` (the paper's Figure 1d/e trends).
    stack : pathlib.Path or None
        The STACK.toml of a laminate prediction (absolute).
    source : str or None
        What made it (free text), or the ``prediction_file`` it was read from.
    """

    c0: float
    gauge_factor: float
    strain: tuple[float, ...]
    capacitance: tuple[float, ...]
    sensitivity_strain: float | None = None
    strain_error_linear: float | None = None
    ratios: str = "paper"
    stack: Path | None = None
    source: str | None = None


@dataclass(frozen=True)
class Sample:
    """One tested sample: its files (absolute paths), L0 [m] and calibration.

    ``px_per_mm`` is the sample's own or the campaign camera's (None when neither is given);
    ``clock_offset_s`` is the host-clock time at tensile time 0 [s], None when sync must
    estimate it. ``lcr_interval_s`` [s] times an LCR log without a time column;
    ``lcr_format`` is the ``[formats.NAME]`` table its ``lcr_format`` key names, and
    ``tensile_format`` the one its ``tensile_format`` key names (None: recognised).
    ``status`` is ``"complete"``, or ``"incomplete"`` for an acquisition that was cut short
    (what was recorded is kept); ``clock_offset_guess_s`` ± ``clock_offset_window_s`` [s]
    is the start marker ``acquire`` writes when the tensile log comes later.
    ``frame_time_pattern`` (the sample's own or ``[camera]``'s) reads frame times from the
    frames' names when there is no ``frame_times`` file (None: the default,
    :data:`stretchcap.paper.FRAME_TIME_PATTERN`).
    """

    id: str
    design: str
    view: str | None
    l0: float
    tensile: Path
    lcr: Path
    frames: Path | None
    frame_times: Path | None
    px_per_mm: float | None
    clock_offset_s: float | None
    lcr_interval_s: float | None = None
    lcr_format: LcrFormat | None = None
    status: str = "complete"
    clock_offset_guess_s: float | None = None
    clock_offset_window_s: float | None = None
    tensile_format: TensileFormat | None = None
    frame_time_pattern: str | None = None


@dataclass(frozen=True)
class Campaign:
    """A campaign: the folder that holds ``experiment.toml``, its designs and samples.

    ``analysis`` holds the keys its ``[analysis]`` table sets, checked and normalised
    (:func:`stretchcap.io.analysis_table.analysis_value`); the defaults are not filled in.
    """

    root: Path
    name: str
    camera_px_per_mm: float | None
    designs: dict[str, Design]
    samples: list[Sample]
    schema_version: int = SCHEMA_VERSION
    predictions: dict[str, Prediction] = field(default_factory=dict)
    analysis: dict[str, Any] = field(default_factory=dict)

    def samples_of(self, design: str) -> list[Sample]:
        """The samples of one design, in manifest order."""
        return [s for s in self.samples if s.design == design]


def manifest_path(path: str | os.PathLike) -> Path:
    """``path`` itself, or the ``experiment.toml`` in it when it is a folder."""
    path = Path(path)
    return path / "experiment.toml" if path.is_dir() else path


def read_manifest(
    path: str | os.PathLike, allow_outside: bool = False
) -> tuple[Campaign, dict[str, Any]]:
    """Read and validate ``experiment.toml`` (or the folder that holds it).

    Parameters
    ----------
    path : path-like
        The manifest or its folder.
    allow_outside : bool, default False
        Accept sample paths that resolve outside the manifest's folder (``..``, absolute
        paths, symlinks leading out); refused otherwise, naming the path.

    Returns
    -------
    campaign : Campaign
        Designs and samples in SI, paths resolved against the manifest's folder.
    metadata : dict
        ``source`` (the manifest path), ``schema_version``.

    Raises
    ------
    InputFileError
        TOML syntax (with its line), and every validation failure listed in the module
        docstring, naming the field (``samples[2].l0_mm``) or the missing files.
    """
    path = manifest_path(path)
    return parse_manifest(path, root=path.parent, allow_outside=allow_outside)


def parse_manifest(
    source: Source,
    root: str | os.PathLike | None = None,
    check_files: bool = True,
    allow_outside: bool = False,
) -> tuple[Campaign, dict[str, Any]]:
    """Parse a manifest from a path, an open file or its text.

    Parameters
    ----------
    source : path-like, file or str
        The manifest.
    root : path-like, optional
        Folder the sample paths are relative to (default: the manifest's folder for a path,
        the current directory otherwise).
    check_files : bool, default True
        Refuse samples whose files are missing.
    allow_outside : bool, default False
        Accept sample paths that resolve (symlinks followed) outside ``root``.
    """
    data, name = read_bytes(source)
    text, _ = decode(data, name)
    if root is None:
        if isinstance(source, str | os.PathLike) and name == str(source):
            root = Path(source).parent
        else:
            root = Path.cwd()
    root = Path(root).resolve()
    doc = _toml(text, name)
    top = _fields(doc, _TOP, "", name, _line_of(text))
    if top["schema_version"] != SCHEMA_VERSION:
        raise InputFileError(
            name, f"schema_version {top['schema_version']} not supported (expected 1)"
        )
    camera = (
        _fields(top["camera"], _CAMERA, "camera.", name, _line_of(text))
        if top["camera"] is not None
        else dict.fromkeys(_CAMERA)
    )
    if camera["frame_time_pattern"] is not None:
        _pattern(camera["frame_time_pattern"], "camera.frame_time_pattern", name, text)
    designs, predictions = _designs(
        top["designs"], root, name, text, None if allow_outside else root
    )
    formats = _formats(top["formats"], name, _line_of(text))
    analysis = (
        {}
        if top["analysis"] is None
        else read_analysis_table(top["analysis"], name, _line_of(text, "analysis"))
    )
    if not designs:
        raise InputFileError(name, "designs: no design defined")
    samples = [
        _inside(
            _sample(i, value, designs, formats, camera, root, name, text),
            None if allow_outside else root,
            name,
        )
        for i, value in enumerate(top["samples"])
    ]
    if not samples:
        raise InputFileError(name, "samples: no sample listed")
    ids = [s.id for s in samples]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise InputFileError(name, f"samples: duplicate id(s) {', '.join(dup)}")
    if check_files:
        _check_files(samples, root, name)
    campaign = Campaign(
        root,
        top["name"],
        camera["px_per_mm"],
        designs,
        samples,
        predictions=predictions,
        analysis=analysis,
    )
    return campaign, {"source": name, "schema_version": top["schema_version"]}


def _toml(text: str, name: str) -> dict[str, Any]:
    """The TOML document of a manifest, or the InputFileError naming the file (and the line
    of a syntax error); an integer past Python's int-str conversion limit is one too."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        raise InputFileError(name, f"TOML syntax: {exc}", int(m.group(1)) if m else None) from None
    except ValueError:  # tomllib's int() of more digits than Python converts
        line, key = long_number_at(text)
        where = f"{key} = " if key else ""
        raise InputFileError(
            name,
            f"{where}an integer of more than {sys.get_int_max_str_digits()} digits: not a value",
            line,
        ) from None


def _line_of(text: str, table: str | None = None) -> Callable[[str], int | None]:
    """A function giving the first line where ``key =`` appears (after the ``[table]``
    header when ``table`` is given), or None.

    Used for unknown keys (typos, unlikely to repeat); values of keys that every sample has
    are named by their path (``samples[2].l0_mm``) instead.
    """
    lines = text.splitlines()
    header = re.compile(rf"^\s*\[\s*{re.escape(table)}\s*\]") if table else None
    start = next((i for i, ln in enumerate(lines) if header.match(ln)), 0) if header else 0

    def find(key: str) -> int | None:
        pattern = re.compile(rf"^\s*{re.escape(key)}\s*=")
        found = (i + 1 for i, ln in enumerate(lines) if i >= start and pattern.match(ln))
        return next(found, None)

    return find


def _fields(
    table: Any, spec: Mapping[str, tuple[type, bool, Any]], where: str, name: str, line_of: Any
) -> dict[str, Any]:
    """Check a TOML table against ``spec``: unknown keys, missing fields, types, signs."""
    if not isinstance(table, dict):
        raise InputFileError(name, f"{where.rstrip('.')}: expected a table")
    unknown = sorted(set(table) - set(spec))
    if unknown:
        raise InputFileError(
            name,
            f"unknown key(s) {', '.join(where + k for k in unknown)} (allowed: {', '.join(spec)})",
            line_of(unknown[0]),
        )
    missing = [where + k for k, (_, required, _) in spec.items() if required and k not in table]
    if missing:
        raise InputFileError(name, f"missing field(s) {', '.join(missing)}")
    out = {}
    for key, (kind, _, default) in spec.items():
        value = table.get(key, default)
        if key in table:
            value = _typed(value, kind, where + key, name)
            if key in _POSITIVE and not value > 0:
                raise InputFileError(name, f"{where}{key} = {value!r}: must be > 0")
            if key in _NON_NEGATIVE and not value >= 0:
                raise InputFileError(name, f"{where}{key} = {value!r}: must be >= 0")
            if key in _LARGEST and abs(value) > _LARGEST[key]:
                raise InputFileError(
                    name, f"{where}{key} = {value!r}: at most {_LARGEST[key]:g} in magnitude"
                )
        out[key] = value
    return out


def _typed(value: Any, kind: type, field: str, name: str) -> Any:
    ok = (
        isinstance(value, int | float) and not isinstance(value, bool)
        if kind is float
        else isinstance(value, kind) and (kind is bool or not isinstance(value, bool))
    )
    if not ok:
        raise InputFileError(name, f"{field} = {value!r}: expected {kind.__name__}")
    if kind is not float:
        return value
    try:
        number = float(value)
    except OverflowError:  # an integer of hundreds of digits
        number = math.inf
    if not math.isfinite(number):
        raise InputFileError(name, f"{field} = {quote(value)}: expected a finite number")
    return number


def _named(value: str, where: str, name: str, text: str) -> None:
    """Refuse a design or sample name that is not a plain label (:func:`check_name`)."""
    try:
        check_name(value, where)
    except StretchcapError as exc:
        line = next((i + 1 for i, ln in enumerate(text.splitlines()) if value in ln), None)
        raise InputFileError(name, str(exc), line) from None


def read_designs(
    path: str | os.PathLike, allow_outside: bool = False
) -> tuple[dict[str, Design], dict[str, Prediction]]:
    """The designs of a manifest and their predictions, with or without samples.

    For a campaign being planned (``stretchcap simulate --from``): only ``designs`` is read
    and checked, as :func:`read_manifest` checks it; the samples, if any, are not.

    Parameters
    ----------
    path : path-like
        ``experiment.toml`` or the folder that holds it.
    allow_outside : bool, default False
        Accept a ``prediction_file`` that resolves outside the manifest's folder.

    Returns
    -------
    designs : dict
        Design name → :class:`Design` [m].
    predictions : dict
        Design name → :class:`Prediction`, for the designs that carry one.

    Raises
    ------
    InputFileError
        TOML syntax, no ``designs`` table or no design, and the design checks.
    """
    path = manifest_path(path)
    data, name = read_bytes(path)
    text, _ = decode(data, name)
    doc = _toml(text, name)
    if not isinstance(doc.get("designs"), dict) or not doc["designs"]:
        raise InputFileError(name, "designs: no design defined")
    root = path.parent.resolve()
    return _designs(doc["designs"], root, name, text, None if allow_outside else root)


def _designs(
    tables: Mapping[str, Any], root: Path, name: str, text: str, inside: Path | None = None
) -> tuple[dict[str, Design], dict[str, Prediction]]:
    """Every ``[designs.NAME]`` table checked, and the predictions some of them carry (a
    ``prediction_file`` outside ``inside`` refused; any with ``inside`` None)."""
    designs, predictions = {}, {}
    for key, value in tables.items():
        designs[key] = _design(key, value, name, text)
        prediction = _prediction(key, value, root, name, inside)
        if prediction is not None:
            predictions[key] = prediction
    return designs, predictions


def _prediction(
    key: str, table: Mapping[str, Any], root: Path, name: str, inside: Path | None = None
) -> Prediction | None:
    """A design's ``prediction`` table or ``prediction_file`` (design.json), checked."""
    where = f"designs.{key}."
    inline, file = table.get("prediction"), table.get("prediction_file")
    if inline is not None and file is not None:
        raise InputFileError(name, f"{where}prediction and {where}prediction_file: give one")
    if inline is None and file is None:
        return None
    source = None
    if file is not None:
        path = (root / file).resolve()
        _contained(path, inside, f"{where}prediction_file", name)
        try:
            raw = load_json(path)  # bounded: a regular file, size- and depth-capped
        except InputFileError as exc:
            raise InputFileError(name, f"{where}prediction_file = {file!r}: {exc}") from None
        if not isinstance(raw, dict):
            raise InputFileError(name, f"{where}prediction_file = {file!r}: not a JSON object")
        reqs = raw.get("requirements") or {}
        inline = {k: raw[k] for k in _PREDICTION if k in raw}
        if "sensitivity_strain" in reqs:
            inline.setdefault("sensitivity_strain", reqs["sensitivity_strain"])
        where, source = f"{file}: ", str(path)
    f = _fields(inline, _PREDICTION, where + ("prediction." if file is None else ""), name,
                lambda _: None)  # fmt: skip
    strain, cap = (_numbers(f[k], where + k, name) for k in ("strain", "capacitance_pf"))
    if len(strain) != len(cap) or len(strain) < 2 or any(np.diff(strain) <= 0):
        raise InputFileError(
            name, f"{where}strain and capacitance_pf: need equal lengths (≥ 2), strain increasing"
        )
    if f["ratios"] not in ("laminate", "measured", "paper"):
        raise InputFileError(
            name, f"{where}ratios = {f['ratios']!r}: expected 'laminate', 'measured' or 'paper'"
        )
    stack_root = root if file is None else (root / file).resolve().parent
    return Prediction(
        c0=f["c0_pf"] * PF,
        gauge_factor=f["gauge_factor"],
        strain=tuple(strain),
        capacitance=tuple(c * PF for c in cap),
        sensitivity_strain=f["sensitivity_strain"],
        strain_error_linear=f["strain_error_linear"],
        ratios=f["ratios"],
        stack=None if f["stack"] is None else (stack_root / f["stack"]).resolve(),
        source=" ".join(filter(None, (f["source"], source and f"({source})"))) or None,
    )


def _numbers(values: list, where: str, name: str) -> list[float]:
    """A list of plain numbers, or the error naming the field."""
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        raise InputFileError(name, f"{where}: expected a list of numbers")
    try:
        out = [float(v) for v in values]
    except OverflowError:  # an integer of hundreds of digits
        out = [math.inf]
    if not all(np.isfinite(out)):
        raise InputFileError(name, f"{where}: not finite")
    return out


def _design(key: str, table: Any, name: str, text: str) -> Design:
    f = _fields(table, _DESIGN, f"designs.{key}.", name, _line_of(text))
    _named(key, "designs", name, text)
    return Design(
        name=key,
        length=f["length_mm"] * MM,
        width=f["width_mm"] * MM,
        thickness=f["thickness_mm"] * MM,
        electrode_thickness=f["electrode_thickness_mm"] * MM,
        eps_r=f["eps_r"],
        tab_length=f["tab_length_mm"] * MM,
        transition_length=f["transition_length_mm"] * MM,
        measure_poisson=f["measure_poisson"],
    )


def _formats(
    table: Any, name: str, line_of: Callable[[str], int | None]
) -> dict[str, LcrFormat | TensileFormat]:
    """The ``[formats.NAME]`` tables (how to read a lab's LCR or tensile logs), each checked
    (:func:`~stretchcap.io.tensile_layout.lab_format`)."""
    out = {}
    for key, value in (table or {}).items():
        try:
            out[key] = lab_format(key, value)
        except StretchcapError as exc:
            raise InputFileError(name, str(exc), line_of(key)) from None
    return out


def _sample(
    index: int,
    table: Any,
    designs: dict[str, Design],
    formats: dict[str, LcrFormat | TensileFormat],
    camera: dict[str, Any],
    root: Path,
    name: str,
    text: str,
) -> Sample:
    where = f"samples[{index}]."
    f = _fields(table, _SAMPLE, where, name, _line_of(text))
    _named(f["id"], f"{where}id", name, text)
    if f["view"] is None and f["frames"] is not None:
        raise InputFileError(name, f"{where}view: needed with frames ('width' or 'thickness')")
    if f["view"] is not None and f["view"] not in VIEWS:
        raise InputFileError(name, f"{where}view = {f['view']!r}: expected 'width' or 'thickness'")
    if f["design"] not in designs:
        raise InputFileError(
            name,
            f"{where}design = {f['design']!r}: no such design (defined: {', '.join(designs)})",
        )
    described = {k: _described(f, k, formats, where, name) for k in ("lcr", "tensile")}
    if f["status"] is not None and f["status"] not in STATUSES:
        raise InputFileError(
            name, f"{where}status = {f['status']!r}: expected 'complete' or 'incomplete'"
        )
    if f["frame_times"] is not None and f["frames"] is None:
        raise InputFileError(
            name, f"{where}frame_times: given without frames (set {where}frames, the folder)"
        )
    if f["frame_time_pattern"] is not None:
        _pattern(f["frame_time_pattern"], f"{where}frame_time_pattern", name, text)

    def resolve(key: str) -> Path | None:
        return None if f[key] is None else (root / f[key]).resolve()

    return Sample(
        id=f["id"],
        design=f["design"],
        view=f["view"],
        l0=f["l0_mm"] * MM,
        tensile=(root / f["tensile"]).resolve(),  # required: never None
        lcr=(root / f["lcr"]).resolve(),
        frames=resolve("frames"),
        frame_times=resolve("frame_times"),
        px_per_mm=f["px_per_mm"] if f["px_per_mm"] is not None else camera["px_per_mm"],
        clock_offset_s=f["clock_offset_s"],
        lcr_interval_s=f["lcr_interval_s"],
        lcr_format=described["lcr"],
        tensile_format=described["tensile"],
        status=f["status"] or "complete",
        clock_offset_guess_s=f["clock_offset_guess_s"],
        clock_offset_window_s=f["clock_offset_window_s"],
        frame_time_pattern=f["frame_time_pattern"] or camera["frame_time_pattern"],
    )


def _pattern(pattern: str, where: str, name: str, text: str) -> None:
    """Refuse a ``frame_time_pattern`` that is not a regular expression with a group ``t``
    (the time in seconds), naming the key and its line."""
    try:
        regex = re.compile(pattern)
    except re.error as exc:
        problem = f"not a regular expression ({exc})"
    else:
        if "t" in regex.groupindex:
            return
        problem = "needs a group named t, the time in seconds"
    m = re.match(r"samples\[(\d+)\]", where)  # the key's line in its own table
    header = re.compile(r"^\s*\[\[\s*samples\s*\]\]" if m else r"^\s*\[\s*camera\s*\]")
    lines = text.splitlines()
    starts = [i for i, ln in enumerate(lines) if header.match(ln)]
    start = starts[int(m.group(1))] if m and int(m.group(1)) < len(starts) else 0
    key = re.compile(r"^\s*frame_time_pattern\s*=")
    line = next((i + 1 for i in range(start, len(lines)) if key.match(lines[i])), None)
    raise InputFileError(
        name,
        f"{where} = {quote(pattern)}: {problem}; set it as in '{paper.FRAME_TIME_PATTERN}' "
        "(a frame named f_12.5s.png is at 12.5 s)",
        line,
    )


def _described(
    f: dict[str, Any],
    log: str,
    formats: dict[str, LcrFormat | TensileFormat],
    where: str,
    name: str,
) -> Any:
    """The ``[formats.NAME]`` description a sample's ``lcr_format`` or ``tensile_format``
    names (None when it names none); a name without a table, or a table of the other log,
    refused."""
    key = f"{log}_format"
    chosen = f[key]
    if chosen is None:
        return None
    if chosen not in formats:
        raise InputFileError(
            name,
            f"{where}{key} = {chosen!r}: no [formats.{chosen}] table "
            f"(defined: {', '.join(formats) or 'none'})",
        )
    fmt = formats[chosen]
    try:
        if log == "tensile":
            return as_tensile(fmt, f"{where}{key} = {chosen!r}")
    except StretchcapError as exc:
        raise InputFileError(name, str(exc)) from None
    if isinstance(fmt, TensileFormat):
        raise InputFileError(
            name,
            f"{where}{key} = {chosen!r}: [formats.{chosen}] describes a tensile log "
            "(header_row, units_row, time, extension, load); name it with tensile_format, "
            "and describe the LCR log in a table of its own",
        )
    return fmt


def _inside(sample: Sample, root: Path | None, name: str) -> Sample:
    """``sample``, unless one of its paths resolves outside ``root`` (refused, named); any
    path with ``root`` None."""
    if root is None:
        return sample
    for key in ("tensile", "lcr", "frames", "frame_times"):
        _contained(getattr(sample, key), root, f"{sample.id}.{key}", name)
    return sample


def _contained(path: Path | None, root: Path | None, field: str, name: str) -> None:
    """Refuse ``path`` (resolved) when it lies outside ``root``, naming ``field``; any path
    with ``root`` None."""
    if root is not None and path is not None and not path.is_relative_to(root):
        raise InputFileError(
            name,
            f"{field}: {path} is outside the campaign folder {root} (a '..', an "
            "absolute path or a symlink leading out; allow it with allow_outside=True)",
        )


def _check_files(samples: list[Sample], root: Path, name: str) -> None:
    missing = []
    for s in samples:
        for key in ("tensile", "lcr", "frames", "frame_times"):
            path = getattr(s, key)
            if path is None:
                continue
            exists = (path.is_dir() or is_video(path)) if key == "frames" else path.is_file()
            kind = _special_kind(path)
            if kind is not None and not (key == "frames" and path.is_dir()):
                raise InputFileError(
                    name, f"{s.id}.{key}: {_relative(path, root)} is not a regular file ({kind})"
                )
            if not exists:
                missing.append(f"{s.id}.{key}: {_relative(path, root)}")
    if missing:
        raise InputFileError(name, f"{len(missing)} missing file(s): " + "; ".join(missing))


def _special_kind(path: Path) -> str | None:
    """What ``path`` is when it is there but neither a regular file nor a folder (a FIFO, a
    device, a socket), else None."""
    import stat

    try:
        mode = path.stat().st_mode
    except OSError:
        return None
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return None
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "a socket" if stat.S_ISSOCK(mode) else "not a file"


def _relative(path: Path, root: Path) -> str:
    try:
        return str(path.relative_to(root))
    except ValueError:
        return str(path)
