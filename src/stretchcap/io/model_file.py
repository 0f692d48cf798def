"""The model file's schema: a calibrated model as plain data ↔ its JSON file.

A model file (``model-<design>.json``, schema version 5, ``docs/model-file.md``) speaks
the field's units (pF, mm); the record this module hands out and takes back is SI (F, m),
plain data that :class:`stretchcap.calibration.CalibratedModel` turns into its object
(this module does not import it: the object depends on the file format, not the other way).

A *record* is a dict with the keys

``schema_version`` (int), ``design`` (str), ``model`` (str), ``c0`` [F],
``parameters`` (name → float, or :class:`~stretchcap.poisson.PoissonCurve` for curves;
``length`` and ``transition_length`` in [m]), ``strain_range`` ((min, max) [-]),
``geometry`` (name → float: lengths [m], ``eps_r`` [-]; or None), ``draws`` (tuple of
dicts of the parameters that vary, with ``c0`` [F] optionally; or None),
``provenance`` (dict), and since version 2 ``residual_scatter`` (``{"sigma", "dof"}``: the
standard deviation of the readings' ln C about the curve [-] and its degrees of freedom; or
None), ``trial_scatter`` (``{"sigma_within", "sigma_between", "dof", "trials", "drift"}``:
the residuals' scatter within and between the calibration's trials, ``drift`` a dict
``{"per_trial", "stderr", "p_value"}`` or None; or None; optional in version 2, written by
stretchcap 0.1 after issue 12), ``branch`` (``"loading"``, ``"unloading"``, ``"both"`` or
None: the readings the model was fitted to) and ``branches`` (``{"loading": record, "unloading": record}`` without
``schema_version``, ``provenance`` and ``branches``; or None), and since version 3
``band_flags`` (tuple of :data:`BAND_FLAGS` values: what the band rests on,
``band-from-one-sample`` when a direction's ratio rests on one sample; empty), and since
version 4 ``recalibrate_every`` (the declared recalibration interval in trials, a whole
number >= 1, or None; a model and each branch), and since version 5 ``trial_scatter`` may
hold ``random_walk`` (``{"increment_variance", "mean_variance", "offset_variance",
"offsets"}`` [-]: the trial offsets' random walk and white parts and the trials' mean
offsets, or None). A version-1 file reads with these
None (``band_flags`` empty); a file before version 4 without ``recalibrate_every``, before
5 without ``random_walk``.

:func:`to_file_dict` and :func:`from_file_dict` convert a record to and from the file's
JSON object (units at the edge, the schema validated with the file and key named);
:func:`write_model_file` and :func:`read_model_file` write and read that object.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from stretchcap import paper
from stretchcap._output import write_text_atomic
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io._json import check_schema_version, load_json
from stretchcap.io._text import quote
from stretchcap.poisson import PoissonCurve

if TYPE_CHECKING:
    from pathlib import Path

__all__ = [
    "SCHEMA_VERSION",
    "BAND_FLAGS",
    "REQUIRED_KEYS",
    "key_error",
    "to_file_dict",
    "from_file_dict",
    "write_model_file",
    "read_model_file",
    "trial_scatter_from_file",
]

SCHEMA_VERSION = 5
"""Version of the model-file schema this stretchcap writes; it reads 1 to this one
(docs/model-file.md). 2 added ``residual_scatter``, ``branch`` and ``branches``, and later
the optional ``trial_scatter`` (a file without it reads as before); 3 the optional
``band_flags``; 4 the optional ``recalibrate_every`` (a model and each branch); 5 the
optional ``trial_scatter.random_walk``."""

BAND_FLAGS = ("band-from-one-sample",)
"""Values of ``band_flags``: ``band-from-one-sample``, a direction's ratio (ν_w or ν_t)
rests on one sample, so its scatter is not in the band (no band at all when both do)."""

REQUIRED_KEYS = ("schema_version", "design", "model", "c0_pf", "parameters", "valid_strain_range")
"""Keys every model file has."""

BRANCH_REQUIRED_KEYS = REQUIRED_KEYS[1:]
"""Keys every object of ``branches`` has."""

BRANCHES = ("loading", "unloading")
"""Names of the branches a model file may carry."""

BRANCH_VALUES = (*BRANCHES, "both")
"""Values of ``branch``: the readings a model was fitted to (``both``: one curve over both)."""

SCATTER_SPACE = "ln_c"
"""The space of ``residual_scatter``: residuals of ln C about the curve (relative)."""

DRIFT_KEYS = ("per_trial", "stderr", "p_value")
"""Keys of ``trial_scatter.drift``: the slope of the trials' offsets in ln C per trial, its
standard error and the p-value of no drift."""

WALK_KEYS = ("increment_variance", "mean_variance", "offset_variance")
"""Keys of ``trial_scatter.random_walk`` (schema 5) beside its ``offsets`` (the K trials'
mean offsets of ln C about the curve [-]): the trial
offsets' random-walk variance per trial q, the white variance of a trial's mean offset w
and a trial's own white offset τ_u² [-] (ln C squared;
:func:`stretchcap.calibration.deployment.estimate_walk`)."""

LENGTH_PARAMETERS = ("length", "transition_length")  # model parameters in [m] (file: _mm)
DIMENSIONLESS_GEOMETRY = ("eps_r",)  # every other geometry key is a length [m] (file: _mm)
_PF = 1e12  # [pF] per F
_F_PER_PF = 1e-12
_MM = 1e3  # [mm] per m
_M_PER_MM = 1e-3

Bad = Callable[[str, str], StretchcapError]


def key_error(source: str, key: str, why: str) -> InputFileError:
    """The error of a bad model file: the file (``source``), the key and why."""
    return InputFileError(source, f"key {key!r}: {why}")


# ---------------------------------------------------------------------------------------------
# writing


def to_file_dict(record: Mapping[str, Any]) -> dict[str, Any]:
    """The JSON object of schema version 4 (field units: pF, mm) of an SI record."""
    branches = record.get("branches")
    return {
        "schema_version": record["schema_version"],
        **_core_to_file(record),
        "band_flags": list(record.get("band_flags") or ()),
        "provenance": dict(record.get("provenance") or {}),
        "branches": None
        if branches is None
        else {name: _core_to_file(branches[name]) for name in BRANCHES},
    }


def _core_to_file(record: Mapping[str, Any]) -> dict[str, Any]:
    """The keys a model and each of its branches have, in field units."""
    geometry = record.get("geometry")
    draws = record.get("draws")
    scatter = record.get("residual_scatter")
    lo, hi = record["strain_range"]
    return {
        "design": record["design"],
        "model": record["model"],
        "c0_pf": record["c0"] * _PF,
        "geometry": None
        if geometry is None
        else {
            _file_key(k, DIMENSIONLESS_GEOMETRY): _to_file(k, v, DIMENSIONLESS_GEOMETRY)
            for k, v in geometry.items()
        },
        "parameters": {
            _param_key(k): _param_to_file(k, v) for k, v in record["parameters"].items()
        },
        "valid_strain_range": {"min": lo, "max": hi},
        "draws": None if draws is None else [_draw_to_file(d) for d in draws],
        "residual_scatter": None
        if scatter is None
        else {
            "space": SCATTER_SPACE,
            "sigma": float(scatter["sigma"]),
            "dof": int(scatter["dof"]),
        },
        "branch": record.get("branch"),
        "trial_scatter": _trial_scatter_to_file(record.get("trial_scatter")),
        "recalibrate_every": record.get("recalibrate_every"),
    }


def _trial_scatter_to_file(ts: Mapping[str, Any] | None) -> dict[str, Any] | None:
    if ts is None:
        return None
    drift, walk = ts["drift"], ts.get("random_walk")
    return {
        "space": SCATTER_SPACE,
        **{k: float(ts[k]) for k in ("sigma_within", "sigma_between", "dof")},
        "trials": int(ts["trials"]),
        "drift": None if drift is None else {k: float(drift[k]) for k in DRIFT_KEYS},
        "random_walk": None
        if walk is None
        else {
            **{k: float(walk[k]) for k in WALK_KEYS},
            "offsets": [float(v) for v in walk["offsets"]],
        },
    }


def write_model_file(path: str | os.PathLike, data: Mapping[str, Any]) -> Path:
    """Write the JSON object ``data`` (:func:`to_file_dict`) to ``path`` atomically.

    Refuses NaN and infinities, which JSON cannot spell.
    """
    from pathlib import Path  # here: reading a model file does not import pathlib

    path = Path(path)
    write_text_atomic(path, json.dumps(_finite(data), indent=2) + "\n")
    return path


def _file_key(key: str, dimensionless: Sequence[str]) -> str:
    return key if key in dimensionless else f"{key}_mm"


def _to_file(key: str, value: float, dimensionless: Sequence[str]) -> float:
    return value if key in dimensionless else value * _MM


def _param_key(key: str) -> str:
    return f"{key}_mm" if key in LENGTH_PARAMETERS else key


def _param_to_file(key: str, value: Any) -> Any:
    if isinstance(value, PoissonCurve):
        return value.to_dict()
    if callable(value):
        raise StretchcapError(f"parameter {key}: a function cannot be written to a model file")
    return _to_file(key, float(value), () if key in LENGTH_PARAMETERS else (key,))


def _draw_to_file(draw: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in draw.items():
        if k == "c0":
            out["c0_pf"] = float(v) * _PF
        elif isinstance(v, PoissonCurve):
            out[k] = list(v.coefficients)
        elif np.ndim(v) > 0:
            out[k] = [float(x) for x in v]
        else:
            out[_param_key(k)] = _param_to_file(k, v)
    return out


def _finite(obj: Any) -> Any:
    """Refuse NaN/inf on the way out: JSON has no spelling for them."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        raise StretchcapError(f"value {obj!r} cannot be written to a model file")
    return obj


# ---------------------------------------------------------------------------------------------
# reading


def read_model_file(path: str | os.PathLike) -> Any:
    """The JSON value in a model file (:func:`from_file_dict` validates it); nesting deeper
    than :data:`stretchcap.paper.MAX_JSON_DEPTH` is refused before parsing."""
    return load_json(path)


def from_file_dict(data: Any, source: str = "<model>") -> dict[str, Any]:
    """The SI record of a model file's JSON object (any version 1 … :data:`SCHEMA_VERSION`),
    the schema checked; the keys a version-1 file lacks are None.

    Raises
    ------
    InputFileError
        Naming ``source`` and the key: not an object, a missing key, an unknown
        ``schema_version``, a value that is not a finite number, a bad curve, a bad branch.
    """

    def bad(key: str, why: str) -> InputFileError:
        return key_error(source, key, why)

    if not isinstance(data, dict):
        raise InputFileError(source, f"expected a JSON object, found {type(data).__name__}")
    _require(data, REQUIRED_KEYS, bad, "a stretchcap model file")
    check_schema_version(data["schema_version"], SCHEMA_VERSION, source, "model file")
    provenance = data.get("provenance") or {}
    if not isinstance(provenance, dict):
        raise bad("provenance", "expected an object")
    branches = None
    if data.get("branches") is not None:
        section = _section(data["branches"], "branches", bad)
        missing = [b for b in BRANCHES if b not in section]
        if missing:
            raise bad("branches", f"missing {', '.join(missing)} (expected {', '.join(BRANCHES)})")
        branches = {}
        for name in BRANCHES:
            where = f"branches.{name}"
            sub = _section(section[name], where, bad)
            branches[name] = _core_from_file(sub, _prefixed(bad, where + "."), where)
    return {
        "schema_version": SCHEMA_VERSION,
        **_core_from_file(data, bad, "model file"),
        "provenance": provenance,
        "branches": branches,
        "band_flags": _band_flags_from_file(data.get("band_flags"), bad),
    }


def _band_flags_from_file(value: Any, bad: Bad) -> tuple[str, ...]:
    """``band_flags`` checked: a list of :data:`BAND_FLAGS` values (absent: none)."""
    if value is None:
        return ()
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise bad("band_flags", f"{value!r}: expected a list of strings")
    unknown = [v for v in value if v not in BAND_FLAGS]
    if unknown:
        raise bad("band_flags", f"{unknown[0]!r}: expected one of {', '.join(BAND_FLAGS)}")
    return tuple(value)


def _prefixed(bad: Bad, prefix: str) -> Bad:
    return lambda key, why: bad(prefix + key, why)


def _require(data: Mapping[str, Any], keys: Sequence[str], bad: Bad, what: str) -> None:
    for key in keys:
        if key not in data:
            raise bad(key, f"missing ({what} needs " + ", ".join(keys) + ")")


def _core_from_file(data: Mapping[str, Any], bad: Bad, what: str) -> dict[str, Any]:
    """The keys a model and each of its branches have, in SI, checked."""
    if what != "model file":
        _require(data, BRANCH_REQUIRED_KEYS, bad, "a branch")
    rng = data["valid_strain_range"]
    if not isinstance(rng, dict) or not {"min", "max"} <= set(rng):
        raise bad("valid_strain_range", 'expected an object {"min": ..., "max": ...}')
    strain_range = _strain_range_from_file(rng, bad)
    parameters = _parameters_from_file(_section(data["parameters"], "parameters", bad), bad)
    _check_ratios(parameters, strain_range, bad)
    geometry = None
    if data.get("geometry") is not None:
        geometry = _geometry_from_file(_section(data["geometry"], "geometry", bad), bad)
    draws = None
    if data.get("draws") is not None:
        if not isinstance(data["draws"], list):
            raise bad("draws", "expected a list of parameter objects or null")
        if len(data["draws"]) > paper.MAX_MODEL_DRAWS:
            raise bad("draws", f"{len(data['draws'])} draws: at most {paper.MAX_MODEL_DRAWS}")
        draws = tuple(_draw_from_file(d, f"draws[{i}]", bad) for i, d in enumerate(data["draws"]))
        _check_draws(draws, parameters, bad)
    branch = data.get("branch")
    if branch is not None and branch not in BRANCH_VALUES:
        raise bad("branch", f"{branch!r}: expected one of {', '.join(BRANCH_VALUES)} or null")
    return {
        "design": data["design"],
        "model": data["model"],
        "c0": _c0_from_file(data["c0_pf"], bad) * _F_PER_PF,
        "parameters": parameters,
        "strain_range": strain_range,
        "geometry": geometry,
        "draws": draws,
        "residual_scatter": _scatter_from_file(data.get("residual_scatter"), bad),
        "branch": branch,
        "trial_scatter": trial_scatter_from_file(data.get("trial_scatter"), bad),
        "recalibrate_every": _every_from_file(data.get("recalibrate_every"), bad),
    }


def _c0_from_file(value: Any, bad: Bad) -> float:
    """``c0_pf`` checked [pF]: a finite number from
    :data:`stretchcap.paper.MIN_PLAUSIBLE_CAPACITANCE_PF` on (below: farads in a pF key)."""
    c0 = _number(value, "c0_pf", bad)
    if c0 <= 0:
        raise bad("c0_pf", f"{c0:g} pF: the capacitance at rest must be > 0")
    if c0 < paper.MIN_PLAUSIBLE_CAPACITANCE_PF:
        raise bad(
            "c0_pf",
            f"{c0:g} pF: below {paper.MIN_PLAUSIBLE_CAPACITANCE_PF:g} pF, no sensor's "
            "capacitance (farads written in a pF key?)",
        )
    return c0


def _strain_range_from_file(rng: Mapping[str, Any], bad: Bad) -> tuple[float, float]:
    """``valid_strain_range`` checked: -1 < min <= max <=
    :data:`stretchcap.paper.MAX_PLAUSIBLE_STRAIN` (a calibration valid beyond it would flag
    no reading out of range)."""
    lo = _number(rng["min"], "valid_strain_range.min", bad)
    hi = _number(rng["max"], "valid_strain_range.max", bad)
    most = paper.MAX_PLAUSIBLE_STRAIN
    if lo <= -1:
        raise bad("valid_strain_range.min", f"{lo:g}: a strain must be > -1")
    if hi > most:
        raise bad(
            "valid_strain_range.max",
            f"{hi:g}: beyond {most:g} ({100 * most:g} % strain), the most a calibration of "
            "these sensors is plausibly valid to (strain is a fraction)",
        )
    if lo > hi:
        raise bad("valid_strain_range", f"min {lo:g} is above max {hi:g}")
    return lo, hi


RATIO_PARAMETERS = {"nu_w": "ν_w", "nu_t": "ν_t"}
"""Parameters that are Poisson's ratios (their symbols): checked for plausibility."""


def _check_ratios(
    parameters: Mapping[str, Any], strain_range: tuple[float, float], bad: Bad
) -> None:
    """Refuse a Poisson's ratio far outside the plausible range over the valid strain range,
    and note one beyond :data:`stretchcap.paper.MAX_PLAUSIBLE_RATIO`
    (:func:`stretchcap.poisson.ratio_problem`)."""
    import warnings

    from stretchcap.errors import StretchcapWarning
    from stretchcap.poisson import ratio_problem

    strain = np.linspace(strain_range[0], strain_range[1], 101)
    for name, symbol in RATIO_PARAMETERS.items():
        if name not in parameters:
            continue
        problem = ratio_problem(parameters[name], strain, symbol)
        if problem is None:
            continue
        refused, why = problem
        error = bad(f"parameters.{name}", why)
        if refused:
            raise error
        warnings.warn(str(error), StretchcapWarning, stacklevel=2)


def _every_from_file(value: Any, bad: Bad) -> int | None:
    """``recalibrate_every`` checked: a whole number of trials >= 1, or absent/null."""
    if value is None:
        return None
    most = paper.MAX_RECALIBRATE_EVERY
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= most:
        raise bad(
            "recalibrate_every", f"{quote(value)}: expected a whole number of trials, 1 to {most}"
        )
    return value


def _plain_error(key: str, why: str) -> StretchcapError:
    return StretchcapError(f"{key}: {why}")


def trial_scatter_from_file(value: Any, bad: Bad = _plain_error) -> dict[str, Any] | None:
    """The record's ``trial_scatter`` of the file's object (or None), checked: the one check
    of the key, which :class:`~stretchcap.calibration.CalibratedModel` applies too."""
    if value is None:
        return None
    keys = ("space", "sigma_within", "sigma_between", "dof", "trials", "drift")
    section = _section(value, "trial_scatter", bad)
    at = _prefixed(bad, "trial_scatter.")
    _require(section, keys, at, "trial_scatter")
    if section["space"] != SCATTER_SPACE:
        raise at("space", f"{section['space']!r}: expected {SCATTER_SPACE!r}")
    out: dict[str, Any] = {}
    for key, least in (("sigma_within", 0), ("sigma_between", 0), ("dof", 1), ("trials", 2)):
        out[key] = _number(section[key], f"trial_scatter.{key}", bad)
        if out[key] < least or (key == "trials" and out[key] != int(out[key])):
            raise at(
                key, f"{section[key]!r}: expected {'an integer ' * (key == 'trials')}>= {least}"
            )
    out["trials"] = int(out["trials"])
    drift = section["drift"]
    if drift is not None:
        drift = _section(drift, "trial_scatter.drift", bad)
        _require(drift, DRIFT_KEYS, _prefixed(at, "drift."), "trial_scatter.drift")
        drift = {k: _number(drift[k], f"trial_scatter.drift.{k}", bad) for k in DRIFT_KEYS}
    walk = section.get("random_walk")
    if walk is not None:
        walk = _walk_from_file(walk, out["trials"], _prefixed(at, "random_walk."), bad)
    return {**out, "drift": drift, "random_walk": walk}


def _walk_from_file(value: Any, trials: int, at: Bad, bad: Bad) -> dict[str, Any]:
    """``trial_scatter.random_walk`` checked: its variances, each >= 0, and one offset per
    trial."""
    section = _section(value, "trial_scatter.random_walk", bad)
    _require(section, (*WALK_KEYS, "offsets"), at, "trial_scatter.random_walk")
    out: dict[str, Any] = {}
    for key in WALK_KEYS:
        out[key] = _number(section[key], f"trial_scatter.random_walk.{key}", bad)
        if out[key] < 0:
            raise at(key, f"{section[key]!r}: must be >= 0")
    if out["offset_variance"] > out["mean_variance"]:  # τ_u² = w − (the readings' part >= 0)
        raise at(
            "offset_variance",
            f"{out['offset_variance']!r} is above mean_variance {out['mean_variance']!r}: "
            "a trial's own white offset is part of its mean's white variance (a negative "
            "readings' part)",
        )
    offsets = section["offsets"]
    if not isinstance(offsets, list) or len(offsets) != trials:
        raise at("offsets", f"expected a list of {trials} numbers, one per trial")
    out["offsets"] = [
        _number(v, f"trial_scatter.random_walk.offsets[{i}]", bad) for i, v in enumerate(offsets)
    ]
    return out


def _scatter_from_file(value: Any, bad: Bad) -> dict[str, Any] | None:
    if value is None:
        return None
    section = _section(value, "residual_scatter", bad)
    _require(
        section, ("space", "sigma", "dof"), _prefixed(bad, "residual_scatter."), "residual_scatter"
    )
    if section["space"] != SCATTER_SPACE:
        raise bad("residual_scatter.space", f"{section['space']!r}: expected {SCATTER_SPACE!r}")
    sigma = _number(section["sigma"], "residual_scatter.sigma", bad)
    dof = section["dof"]
    if isinstance(dof, bool) or not isinstance(dof, int) or dof < 1:
        raise bad("residual_scatter.dof", f"{dof!r}: expected an integer >= 1")
    if sigma < 0:
        raise bad("residual_scatter.sigma", f"{sigma!r}: must be >= 0")
    return {"sigma": sigma, "dof": dof}


def _parameters_from_file(params: Mapping[str, Any], bad: Bad) -> dict[str, Any]:
    parameters: dict[str, Any] = {}
    for k, v in params.items():
        name = k[:-3] if k.endswith("_mm") and k[:-3] in LENGTH_PARAMETERS else k
        where = f"parameters.{k}"
        if isinstance(v, dict):
            _check_curve(v, where, bad)
            _check_covariance(v, where, bad)
            _check_stderr(v, where, bad)
            parameters[name] = _wrap(partial(PoissonCurve.from_dict, v), where, bad)
        else:
            value = _number(v, where, bad)
            parameters[name] = value * _M_PER_MM if name != k else value
    return parameters


def _check_curve(curve: Mapping[str, Any], where: str, bad: Bad) -> None:
    """A curve's fields checked, each named: ``coefficients`` a list of 1 to
    :data:`stretchcap.paper.MAX_CURVE_COEFFICIENTS` finite numbers (not text), ``definition``
    hencky or cauchy, ``strain_range`` null or two numbers, ``n`` a whole number >= 0."""
    coefficients = curve.get("coefficients")
    most = paper.MAX_CURVE_COEFFICIENTS
    if "coefficients" not in curve:
        raise bad(f"{where}.coefficients", "missing (a curve's coefficients, constant first)")
    if not isinstance(coefficients, list) or not 1 <= len(coefficients) <= most:
        found = (
            f"{len(coefficients)} coefficients"
            if isinstance(coefficients, list)
            else _shown(coefficients)
        )
        raise bad(f"{where}.coefficients", f"{found}: expected a list of 1 to {most} numbers")
    for i, c in enumerate(coefficients):
        _number(c, f"{where}.coefficients[{i}]", bad)
    definition = curve.get("definition", "hencky")
    if definition not in ("hencky", "cauchy"):
        raise bad(f"{where}.definition", f"{quote(definition)}: expected hencky or cauchy")
    _check_curve_range(curve.get("strain_range"), f"{where}.strain_range", bad)
    n = curve.get("n", 0)
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise bad(f"{where}.n", f"{_shown(n)}: expected a whole number >= 0 (the fit's points)")


def _check_curve_range(rng: Any, key: str, bad: Bad) -> None:
    """A curve's ``strain_range`` checked: null, or two finite numbers, min <= max."""
    if rng is None:
        return
    if not isinstance(rng, list) or len(rng) != 2:
        raise bad(key, "expected null or a list of two numbers")
    lo, hi = (_number(x, f"{key}[{i}]", bad) for i, x in enumerate(rng))
    if lo > hi:
        raise bad(key, f"min {lo:g} is above max {hi:g}")


def _check_stderr(curve: Mapping[str, Any], where: str, bad: Bad) -> None:
    """A curve's ``stderr`` checked: null, or one finite number >= 0 per coefficient (the
    √diag of its covariance, informative: the band is drawn from the covariance)."""
    stderr, key = curve.get("stderr"), f"{where}.stderr"
    if stderr is None:
        return
    k = len(curve["coefficients"])
    if not isinstance(stderr, list) or len(stderr) != k:
        found = f"{len(stderr)} numbers" if isinstance(stderr, list) else _shown(stderr)
        raise bad(key, f"{found}: expected null or a list of {k} numbers, one per coefficient")
    for i, x in enumerate(stderr):
        if _number(x, f"{key}[{i}]", bad) < 0:
            raise bad(f"{key}[{i}]", f"{_shown(x)}: a standard error must be >= 0")


def _shown(value: Any) -> str:
    """A JSON value for a message: a number as written, anything else quoted."""
    if isinstance(value, float) or (isinstance(value, int) and not isinstance(value, bool)):
        text = repr(value)
        return text if len(text) <= 30 else f"an integer of {len(text)} digits"
    return quote(value)


def _check_covariance(curve: Mapping[str, Any], where: str, bad: Bad) -> None:
    """A curve's ``covariance`` (null, or the coefficients' covariance), refused unless it is
    a square matrix of finite numbers, one row per coefficient, symmetric and positive
    semi-definite: the band's draws are made from it (a NaN in it fails in LAPACK)."""
    cov, coefficients = curve.get("covariance"), curve.get("coefficients")
    if cov is None or not isinstance(coefficients, list):
        return  # nothing to draw from; PoissonCurve.from_dict checks the coefficients
    k, key = len(coefficients), f"{where}.covariance"
    rows = cov if isinstance(cov, list) and all(isinstance(r, list) for r in cov) else None
    if rows is None or len(rows) != k or any(len(r) != k for r in rows):
        raise bad(key, f"expected a {k} × {k} matrix (one row per coefficient)")
    matrix = np.array([[_number(x, key, bad) for x in r] for r in rows], dtype=float)
    scale = float(np.abs(matrix).max(initial=0.0))
    tol = 1e-9 * scale
    if not np.allclose(matrix, matrix.T, rtol=0.0, atol=tol):
        raise bad(key, "not symmetric: not a covariance matrix")
    if k and float(np.linalg.eigvalsh(matrix).min()) < -tol:
        raise bad(key, "a negative eigenvalue: not a covariance matrix")


def _check_draws(
    draws: Sequence[Mapping[str, Any]], parameters: Mapping[str, Any], bad: Bad
) -> None:
    """Each draw varies parameters the model has, each in its shape: a curve's draw holds
    as many coefficients as the curve, a number's draw is a number (``c0_pf`` too)."""
    for i, draw in enumerate(draws):
        for k, v in draw.items():
            key = f"draws[{i}].{'c0_pf' if k == 'c0' else k}"
            if k == "c0":
                continue
            if k not in parameters:
                known = ", ".join(["c0_pf", *parameters])
                raise bad(key, f"not a parameter of the model (it has {known})")
            base = parameters[k]
            want = len(base.coefficients) if isinstance(base, PoissonCurve) else None
            got = len(v) if isinstance(v, tuple) else None
            if got != want:
                shape = "a number" if want is None else f"{want} coefficients"
                found = "a number" if got is None else f"{got} coefficients"
                raise bad(key, f"{found}, but the model's parameter is {shape}")


def _geometry_from_file(section: Mapping[str, Any], bad: Bad) -> dict[str, float]:
    geometry = {}
    for k, v in section.items():
        value = _number(v, f"geometry.{k}", bad)
        if k in DIMENSIONLESS_GEOMETRY:
            geometry[k] = value
        elif k.endswith("_mm"):
            geometry[k[:-3]] = value * _M_PER_MM
        else:
            raise bad(f"geometry.{k}", "lengths are written KEY_mm (or eps_r)")
    return geometry


def _section(value: Any, key: str, bad: Bad) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise bad(key, f"expected an object, found {value!r}")
    return value


def _number(value: Any, key: str, bad: Bad) -> float:
    try:
        number = float(value) if isinstance(value, int | float) else math.nan
    except OverflowError:  # an integer of hundreds of digits
        number = math.inf
    if isinstance(value, bool) or not math.isfinite(number):
        raise bad(key, f"{quote(value)} is not a finite number")
    return number


def _wrap(make: Callable[[], Any], key: str, bad: Bad) -> Any:
    """Call ``make()``, turning a StretchcapError into one naming the file and key."""
    try:
        return make()
    except StretchcapError as exc:
        raise bad(key, str(exc)) from None


def _draw_from_file(d: Any, where: str, bad: Bad) -> dict[str, Any]:
    if not isinstance(d, dict):
        raise bad(where, "expected an object of parameters")
    out: dict[str, Any] = {}
    for k, v in d.items():
        if k == "c0_pf":
            out["c0"] = _number(v, f"{where}.{k}", bad) * _F_PER_PF
        elif isinstance(v, list):
            out[k] = tuple(_number(x, f"{where}.{k}", bad) for x in v)
        elif k.endswith("_mm") and k[:-3] in LENGTH_PARAMETERS:
            out[k[:-3]] = _number(v, f"{where}.{k}", bad) * _M_PER_MM
        else:
            out[k] = _number(v, f"{where}.{k}", bad)
    return out
