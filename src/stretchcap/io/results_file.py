"""Reading ``results.json`` back (for ``datasheet RESULTS``, ``design --ratios`` and others).

The file is written by :mod:`stretchcap.pipeline.results`; io may not import the pipeline,
so the newest version read is :data:`RESULTS_SCHEMA_VERSION` here, and a test asserts it
equals ``stretchcap.pipeline.SCHEMA_VERSION``. :func:`read_measured_ratios` takes one
design's measured ratios from it, with the geometry and bootstrap draws of the
``model-<design>.json`` that analyze writes beside it.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from stretchcap import paper
from stretchcap.errors import InputFileError
from stretchcap.io._json import check_schema_version, json_leaves, load_json

__all__ = ["RESULTS_SCHEMA_VERSION", "check_values", "read_results", "read_measured_ratios"]

RESULTS_SCHEMA_VERSION = 6
"""Newest ``results.json`` schema this stretchcap reads (every older one is read too)."""


def read_results(path: str | os.PathLike, max_version: int = RESULTS_SCHEMA_VERSION) -> Any:
    """The JSON object of a ``results.json``, its ``schema_version`` checked.

    Parameters
    ----------
    path : path-like
        The file.
    max_version : int
        Newest schema version accepted.

    Returns
    -------
    dict
        The file's object as written (units as in the file: pF, fractions).

    Raises
    ------
    InputFileError
        Not UTF-8 JSON, nested deeper than :data:`stretchcap.paper.MAX_JSON_DEPTH`, not an
        object, no ``schema_version``, or one newer than ``max_version``.
    """
    data = load_json(path)
    if not isinstance(data, dict):
        raise InputFileError(path, f"expected a JSON object, found {type(data).__name__}")
    if "schema_version" not in data:
        raise InputFileError(path, "no schema_version: not a stretchcap results.json")
    check_schema_version(data["schema_version"], max_version, path, "results.json")
    check_values(data, path)
    return data


def check_values(data: Any, path: object) -> None:
    """Refuse, naming its key, the first float of ``data`` that is not finite (stretchcap
    writes ``null`` for those) or beyond :data:`stretchcap.paper.MAX_RESULTS_VALUE` in
    magnitude; the nesting is walked without recursion."""
    for where, item in json_leaves(data):
        if isinstance(item, float) and not abs(item) <= paper.MAX_RESULTS_VALUE:
            why = (
                f"beyond {paper.MAX_RESULTS_VALUE:g} in magnitude"
                if math.isfinite(item)
                else "not a finite number"
            )
            raise InputFileError(path, f"{where} = {item!r}: {why}; not a results.json we wrote")


def _pick_design(designs: dict[str, Any], design: str | None, path: Path) -> str:
    if design is not None:
        if design not in designs:
            known = ", ".join(sorted(designs)) or "none"
            raise InputFileError(path, f"no design {design!r} (designs: {known})")
        return design
    if len(designs) != 1:
        known = ", ".join(sorted(designs)) or "none"
        raise InputFileError(path, f"designs {known}: name the one whose ratios to use")
    return next(iter(designs))


def _curve(poisson: dict[str, Any], key: str, where: str, path: Path) -> Any:
    from stretchcap.errors import StretchcapError
    from stretchcap.poisson import PoissonCurve

    fit = (poisson.get(key) or {}).get("hencky") if isinstance(poisson, dict) else None
    if not isinstance(fit, dict) or not fit.get("coefficients"):
        raise InputFileError(
            path, f"{where}.{key}.hencky: no measured ratio curve (was the design's ν measured?)"
        )
    try:
        rng = fit.get("strain_range")
        return PoissonCurve(
            tuple(fit["coefficients"]),
            strain_range=None if rng is None else (float(rng[0]), float(rng[1])),
            n=int(fit.get("n") or 0),
        )
    except (StretchcapError, TypeError, ValueError, IndexError) as exc:
        raise InputFileError(path, f"{where}.{key}.hencky: {exc}") from None


def _notes(name: str, poisson: dict[str, Any], draws: int) -> tuple[list[str], bool]:
    """Notes on a design's ratios, and whether its draws make a band (a direction measured
    on two samples or more)."""
    notes = []
    if poisson.get("source") == "complement":
        notes.append(f"design {name!r}: {poisson.get('source_text', 'one ratio from the sum')}")
    counts = {k: int((poisson.get(k) or {}).get("n_samples") or 0) for k in ("nu_w", "nu_t")}
    if max(counts.values()) < 2 or draws == 0:
        notes.append(f"design {name!r}: one sample per direction, so no bootstrap draws")
        return notes, False
    for key, n in counts.items():
        if n == 1:
            notes.append(f"design {name!r}: {key} from one sample; its scatter is not in the bands")
    return notes, True


def _model_file(path: Path, name: str) -> tuple[dict[str, float], list[Any]]:
    """Geometry [m] and bootstrap draws of the ``model-<name>.json`` beside ``path``."""
    from stretchcap._output import safe_file_name
    from stretchcap.design.measured import RatioDraw
    from stretchcap.io.model_file import from_file_dict, read_model_file
    from stretchcap.poisson import PoissonCurve

    model_path = path.parent / f"model-{safe_file_name(name)}.json"
    if not model_path.is_file():
        raise InputFileError(
            model_path, "not found: analyze writes it beside results.json (the design's "
            "geometry and bootstrap draws)",
        )  # fmt: skip
    record = from_file_dict(read_model_file(model_path), str(model_path))
    if record["design"] != name:
        raise InputFileError(model_path, f"design = {record['design']!r}: expected {name!r}")
    geo = record.get("geometry") or {}
    missing = [k for k in ("length", "width", "thickness") if k not in geo]
    if missing:
        raise InputFileError(model_path, f"geometry: no {', '.join(missing)}")
    draws = [
        RatioDraw(PoissonCurve(tuple(d["nu_w"])), PoissonCurve(tuple(d["nu_t"])), d.get("c0"))
        for d in record.get("draws") or ()
        if "nu_w" in d and "nu_t" in d
    ]
    return geo, draws


def read_measured_ratios(path: str | os.PathLike, design: str | None = None) -> Any:
    """One design's measured ratios from an analysis, for :func:`stretchcap.design.design`.

    Parameters
    ----------
    path : path-like
        ``results.json`` or the analysis folder that holds it; ``model-<design>.json`` beside
        it gives the geometry and the bootstrap draws.
    design : str, optional
        The design; needed when the file holds several.

    Returns
    -------
    stretchcap.design.MeasuredRatios

    Raises
    ------
    InputFileError
        Naming the file and key: not a results.json (or a newer schema), no such design,
        no measured Hencky curves, ratios taken from another design, no model file.
    """
    from stretchcap.design.measured import MeasuredRatios
    from stretchcap.errors import StretchcapError

    path = Path(path)
    if path.is_dir():
        path = path / "results.json"
    data = read_results(path)
    designs = data.get("designs")
    if not isinstance(designs, dict) or not designs:
        raise InputFileError(path, "designs: no design in the file")
    name = _pick_design(designs, design, path)
    entry, where = designs[name], f"designs.{name}.poisson"
    poisson = entry.get("poisson") if isinstance(entry, dict) else None
    if not isinstance(poisson, dict):
        raise InputFileError(path, f"{where}: no Poisson's ratios for this design")
    source = str(poisson.get("source") or "")
    if source.startswith("from:"):
        raise InputFileError(
            path,
            f"{where}.source = {source!r}: design {name!r} borrowed its ratios from "
            f"{source[5:]!r}, measured at that design's geometry; use {source[5:]!r}",
        )
    nu_w, nu_t = (_curve(poisson, key, where, path) for key in ("nu_w", "nu_t"))
    geo, draws = _model_file(path, name)
    notes, banded = _notes(name, poisson, len(draws))
    if not banded:
        draws = []
    try:
        return MeasuredRatios(
            design=name,
            nu_w=nu_w,
            nu_t=nu_t,
            thickness=geo["thickness"],
            electrode_thickness=geo.get("electrode_thickness", paper.ELECTRODE_THICKNESS),
            length=geo["length"],
            width=geo["width"],
            transition_length=geo.get("transition_length", paper.TRANSITION_LENGTH),
            c0=float(entry.get("c0_pf", float("nan"))) * 1e-12,
            max_strain=float(entry.get("max_strain", float("nan"))),
            draws=tuple(draws),
            notes=tuple(notes),
        )
    except (StretchcapError, TypeError, ValueError) as exc:
        raise InputFileError(path, f"designs.{name}: {exc}") from None
