r"""The calibrated sensor model: its JSON file, strain readings with a band, C header, calibration.

A :class:`CalibratedModel` is everything a controller needs to turn a capacitance reading
into strain: a registered capacitance model of :mod:`stretchcap.capacitance` with its C0
and parameters, the strain range the data covered, bootstrap draws of the parameters for
the uncertainty of a reading, and where it came from. ``stretchcap analyze`` writes one per
design (``model-<design>.json``); :func:`calibrate` makes one from capacitance against
strain alone, fitting the effective exponent of Eq 5,

.. math:: \ln(C/C_0) = n(\varepsilon)\,\ln(1+\varepsilon), \qquad
          n(\varepsilon) = 1 - \nu_w(\varepsilon) + \nu_t(\varepsilon)            (5')

The file format (schema version 1) is documented in ``docs/model-file.md``. The file
speaks the field's units (pF, mm); the objects here are SI (F, m).

:func:`export_c_header` writes the model's inverse as a self-contained C99 header: a
monotone table of (capacitance, strain) knots uniform in ln C and a monotone piecewise
cubic Hermite interpolant with Fritsch–Carlson slopes (F. N. Fritsch and R. E. Carlson,
"Monotone piecewise cubic interpolation", SIAM J. Numer. Anal. 17, 238–246 (1980),
doi:10.1137/0717021), found by binary search.
"""

from __future__ import annotations

import datetime as _dt
import io
import json
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from stretchcap._arrays import as_float_array, check_positive, like
from stretchcap._hashing import file_sha256
from stretchcap._output import write_text_atomic
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.poisson import PoissonCurve

__all__ = [
    "SCHEMA_VERSION",
    "FLAG_OUTSIDE",
    "FLAG_OUT_OF_RANGE",
    "CalibratedModel",
    "StrainReading",
    "file_sha256",
    "strain_from_model_file",
    "read_readings",
    "LookupTable",
    "lookup_table",
    "c_identifier",
    "export_c_header",
    "export_csv",
    "calibrate",
    "CalibrationData",
    "read_calibration_data",
    "write_text_atomic",
]

SCHEMA_VERSION = 1
"""Version of the model-file schema this module writes and reads (docs/model-file.md)."""

FLAG_OUTSIDE = "outside-calibrated-range"
"""Flag of a reading whose strain lies outside the strains the calibration data covered."""

FLAG_OUT_OF_RANGE = "out-of-range"
"""Flag of a reading no strain of the model gives (its strain is NaN)."""

_LENGTH_PARAMETERS = ("length", "transition_length")  # model parameters in [m] (file: _mm)
_DIMENSIONLESS_GEOMETRY = ("eps_r",)  # every other geometry key is a length [m] (file: _mm)
_BAND_DRAWS = 200  # draws from the coefficient covariance when a model has no bootstrap draws
_BAND_SEED = 0


# ---------------------------------------------------------------------------------------------
# the model


@dataclass(frozen=True)
class StrainReading:
    """Strain read from capacitance, with its 95 % band and flags.

    Attributes
    ----------
    strain, lower, upper : numeric
        Strain [-] and the bounds of its band, of the kind of the capacitance given.
    flags : str or numpy.ndarray of str
        ``""`` for a good reading, else :data:`FLAG_OUTSIDE` or :data:`FLAG_OUT_OF_RANGE`.
    """

    strain: Any
    lower: Any
    upper: Any
    flags: Any


@dataclass(frozen=True)
class CalibratedModel:
    """A calibrated capacitance model of one sensor design (schema version 1).

    Parameters
    ----------
    design : str
        Name of the sensor design.
    model : str
        A model name of :data:`stretchcap.capacitance.MODELS`.
    c0 : float
        Capacitance at rest [F].
    parameters : dict
        The model's parameters as :func:`stretchcap.capacitance.predict` takes them:
        :class:`~stretchcap.poisson.PoissonCurve` for ``nu_w``, ``nu_t`` or ``exponent``,
        floats for the others (``length`` and ``transition_length`` in [m]).
    strain_range : (float, float)
        Smallest and largest strain of the calibration data [-].
    geometry : dict, optional
        The sensor at rest: lengths in [m] (``length``, ``width``, ``thickness``, ...) and
        ``eps_r`` [-]; any subset.
    draws : tuple of dict, optional
        Bootstrap draws of the parameters: each a dict of the parameters that vary
        (coefficient sequences for the curves, floats otherwise), optionally with ``c0``
        [F]; the others are taken from ``parameters``.
    provenance : dict
        ``inputs`` (list of ``{"path", "sha256"}``), ``stretchcap_version``, ``created``
        (ISO 8601, UTC) and ``command``.
    schema_version : int
        :data:`SCHEMA_VERSION`.
    """

    design: str
    model: str
    c0: float
    parameters: Mapping[str, Any]
    strain_range: tuple[float, float]
    geometry: Mapping[str, float] | None = None
    draws: tuple[Mapping[str, Any], ...] | None = None
    provenance: Mapping[str, Any] = field(default_factory=dict)
    schema_version: int = SCHEMA_VERSION

    def __post_init__(self) -> None:
        from stretchcap.capacitance import MODELS

        if self.schema_version != SCHEMA_VERSION:
            raise StretchcapError(
                f"schema_version = {self.schema_version!r}: this stretchcap reads version {SCHEMA_VERSION}"
            )
        if not isinstance(self.design, str) or not self.design:
            raise StretchcapError(f"design = {self.design!r}: expected a non-empty name")
        if self.model not in MODELS:
            raise StretchcapError(
                f"invalid model selection {self.model!r}; valid names: {', '.join(MODELS)}"
            )
        object.__setattr__(self, "c0", check_positive(self.c0, "c0"))
        lo, hi = (float(v) for v in self.strain_range)
        if not (np.isfinite(lo) and np.isfinite(hi) and -1 < lo <= hi):
            raise StretchcapError(
                f"strain_range = {tuple(self.strain_range)!r}: expected finite (min, max), -1 < min <= max"
            )
        object.__setattr__(self, "strain_range", (lo, hi))
        object.__setattr__(self, "parameters", dict(self.parameters))
        if self.geometry is not None:
            geo = {str(k): check_positive(v, f"geometry.{k}") for k, v in self.geometry.items()}
            object.__setattr__(self, "geometry", geo)
        if self.draws is not None:
            object.__setattr__(self, "draws", tuple(dict(d) for d in self.draws))
        object.__setattr__(self, "provenance", dict(self.provenance))
        self.predict(np.array([lo, hi]))  # refuses parameters the model does not take

    # construction -------------------------------------------------------------------------
    @classmethod
    def from_fit(
        cls,
        design: str,
        model: str,
        c0: float,
        params: Mapping[str, Any],
        strain_range: tuple[float, float],
        geometry: Mapping[str, float] | None = None,
        draws: Sequence[Mapping[str, Any]] | None = None,
        inputs: Iterable[str | os.PathLike] = (),
        command: str | None = None,
    ) -> CalibratedModel:
        """A model from a fit, with its provenance filled in (input hashes, version, time).

        Parameters are those of the class; ``params`` may give curves as PoissonCurve or
        coefficients. ``inputs`` are the files the fit read (hashed with SHA-256);
        ``command`` the command line that made it.
        """
        from stretchcap import __version__

        provenance = {
            "inputs": [{"path": str(p), "sha256": file_sha256(p)} for p in inputs],
            "stretchcap_version": __version__,
            "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "command": command,
        }
        lo, hi = strain_range
        return cls(
            design,
            model,
            c0,
            {k: _as_parameter(k, v) for k, v in params.items()},
            (lo, hi),
            geometry=geometry,
            draws=None if draws is None else tuple(draws),
            provenance=provenance,
        )

    # evaluation ---------------------------------------------------------------------------
    def predict(self, strain: Any) -> Any:
        """Capacitance [F] at engineering strain ``strain`` [-], of the kind of ``strain``."""
        from stretchcap.capacitance import predict

        return predict(strain, self.model, c0=self.c0, **self.parameters)

    def exact_strain(self, capacitance: Any) -> Any:
        """Strain [-] at ``capacitance`` [F] by the model itself, NaN where none gives it."""
        return _inverse(capacitance, self.model, self.c0, self.parameters)

    def strain(self, capacitance: Any, level: float = 0.95) -> StrainReading:
        """Strain read from ``capacitance`` [F], with its band and flags.

        The band holds the central ``level`` share of the strains the parameter draws read
        from the same capacitance: the bootstrap draws where the model has them, else
        draws of the curves' coefficients from their covariance (seeded, so a reading is
        reproducible). A model without either gives a band of zero width.
        """
        if not 0 < level < 1:
            raise StretchcapError(f"level = {level!r}: must be between 0 and 1")
        c = as_float_array(capacitance, "capacitance")
        eps = self.exact_strain(c)
        runs = [_inverse(c, self.model, c0, p) for c0, p in self._band_parameters]
        if runs:
            stack = np.stack(runs)
            with np.errstate(invalid="ignore"), _quiet_nan():
                lower, upper = np.nanpercentile(stack, [50 * (1 - level), 50 * (1 + level)], axis=0)
        else:
            lower, upper = eps.copy(), eps.copy()
        lo, hi = self.strain_range
        flags = np.where(
            np.isnan(eps), FLAG_OUT_OF_RANGE, np.where((eps < lo) | (eps > hi), FLAG_OUTSIDE, "")
        )
        return StrainReading(
            like(eps, capacitance),
            like(lower, capacitance),
            like(upper, capacitance),
            str(flags) if np.ndim(capacitance) == 0 else flags,
        )

    @cached_property
    def _band_parameters(self) -> list[tuple[float, dict[str, Any]]]:
        """(C0, parameters) of each draw behind the band."""
        if self.draws:
            out = []
            for d in self.draws:
                d = dict(d)
                c0 = float(d.pop("c0", self.c0))
                out.append((c0, {**self.parameters, **d}))
            return out
        curves = {
            k: (v.coefficients, v.covariance)
            for k, v in self.parameters.items()
            if isinstance(v, PoissonCurve) and v.covariance is not None
        }
        if not curves:
            return []
        rng = np.random.default_rng(_BAND_SEED)
        samples = {
            k: rng.multivariate_normal(mean, cov, size=_BAND_DRAWS)
            for k, (mean, cov) in curves.items()
        }
        return [
            (self.c0, {**self.parameters, **{k: tuple(s[i]) for k, s in samples.items()}})
            for i in range(_BAND_DRAWS)
        ]

    # the file -----------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The model as the JSON object of schema version 1 (field units: pF, mm)."""
        return {
            "schema_version": self.schema_version,
            "design": self.design,
            "model": self.model,
            "c0_pf": self.c0 * 1e12,
            "geometry": None
            if self.geometry is None
            else {
                _file_key(k, _DIMENSIONLESS_GEOMETRY): _to_file(k, v, _DIMENSIONLESS_GEOMETRY)
                for k, v in self.geometry.items()
            },
            "parameters": {_param_key(k): _param_to_file(k, v) for k, v in self.parameters.items()},
            "valid_strain_range": {"min": self.strain_range[0], "max": self.strain_range[1]},
            "draws": None if self.draws is None else [_draw_to_file(d) for d in self.draws],
            "provenance": dict(self.provenance),
        }

    def to_json(self, path: str | os.PathLike) -> Path:
        """Write the model to ``path`` atomically (a temporary file, then a rename)."""
        path = Path(path)
        write_text_atomic(path, json.dumps(_finite(self.to_dict()), indent=2) + "\n")
        return path

    @classmethod
    def from_dict(cls, data: Any, source: str = "<model>") -> CalibratedModel:
        """Inverse of :meth:`to_dict`; a bad object raises :class:`InputFileError` naming ``source`` and the key."""
        return _model_from_dict(data, source)

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> CalibratedModel:
        """Read a model file, validating its schema (docs/model-file.md)."""
        text = _read_text(path, "utf-8")
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputFileError(path, f"not JSON: {exc.msg}", line=exc.lineno) from None
        return _model_from_dict(data, str(path))


def _inverse(capacitance: Any, model: str, c0: float, params: Mapping[str, Any]) -> np.ndarray:
    from stretchcap.capacitance import strain_from_capacitance

    c = as_float_array(capacitance, "capacitance")
    return np.asarray(strain_from_capacitance(c, model, errors="nan", c0=c0, **params), float)


class _quiet_nan:
    """Silence numpy's 'All-NaN slice' warning where a reading is outside every draw."""

    def __enter__(self) -> None:
        import warnings

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *exc: Any) -> None:
        self._w.__exit__(*exc)


def _as_parameter(key: str, value: Any) -> Any:
    """A model parameter: PoissonCurve as given, a sequence → PoissonCurve, a number → float."""
    if isinstance(value, PoissonCurve) or callable(value):
        return value
    if np.ndim(value) == 0:
        try:
            return float(value)
        except (TypeError, ValueError):
            raise StretchcapError(f"parameter {key} = {value!r} is not a number") from None
    return PoissonCurve(tuple(value))


# ---------------------------------------------------------------------------------------------
# file units and validation


def _file_key(key: str, dimensionless: Sequence[str]) -> str:
    return key if key in dimensionless else f"{key}_mm"


def _to_file(key: str, value: float, dimensionless: Sequence[str]) -> float:
    return value if key in dimensionless else value * 1e3


def _param_key(key: str) -> str:
    return f"{key}_mm" if key in _LENGTH_PARAMETERS else key


def _param_to_file(key: str, value: Any) -> Any:
    if isinstance(value, PoissonCurve):
        return value.to_dict()
    if callable(value):
        raise StretchcapError(f"parameter {key}: a function cannot be written to a model file")
    return _to_file(key, float(value), () if key in _LENGTH_PARAMETERS else (key,))


def _draw_to_file(draw: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in draw.items():
        if k == "c0":
            out["c0_pf"] = float(v) * 1e12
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


_REQUIRED = ("schema_version", "design", "model", "c0_pf", "parameters", "valid_strain_range")


def _model_from_dict(data: Any, source: str) -> CalibratedModel:
    def bad(key: str, why: str) -> InputFileError:
        return InputFileError(source, f"key {key!r}: {why}")

    if not isinstance(data, dict):
        raise InputFileError(source, f"expected a JSON object, found {type(data).__name__}")
    for key in _REQUIRED:
        if key not in data:
            raise bad(key, "missing (a stretchcap model file needs " + ", ".join(_REQUIRED) + ")")
    version = data["schema_version"]
    if version != SCHEMA_VERSION:
        raise bad(
            "schema_version",
            f"{version!r} is not a version this stretchcap reads ({SCHEMA_VERSION})",
        )
    rng = data["valid_strain_range"]
    if not isinstance(rng, dict) or not {"min", "max"} <= set(rng):
        raise bad("valid_strain_range", f"{rng!r}: expected {{'min': ..., 'max': ...}}")
    params = _section(data["parameters"], "parameters", bad)
    parameters: dict[str, Any] = {}
    for k, v in params.items():
        name = k[:-3] if k.endswith("_mm") and k[:-3] in _LENGTH_PARAMETERS else k
        where = f"parameters.{k}"
        if isinstance(v, dict):
            parameters[name] = _wrap(lambda v=v: PoissonCurve.from_dict(v), where, bad)
        else:
            value = _number(v, where, bad)
            parameters[name] = value * 1e-3 if name != k else value
    geometry = None
    if data.get("geometry") is not None:
        geometry = {}
        for k, v in _section(data["geometry"], "geometry", bad).items():
            value = _number(v, f"geometry.{k}", bad)
            if k in _DIMENSIONLESS_GEOMETRY:
                geometry[k] = value
            elif k.endswith("_mm"):
                geometry[k[:-3]] = value * 1e-3
            else:
                raise bad(f"geometry.{k}", "lengths are written KEY_mm (or eps_r)")
    draws = None
    if data.get("draws") is not None:
        if not isinstance(data["draws"], list):
            raise bad("draws", "expected a list of parameter objects or null")
        draws = tuple(_draw_from_file(d, f"draws[{i}]", bad) for i, d in enumerate(data["draws"]))
    provenance = data.get("provenance") or {}
    if not isinstance(provenance, dict):
        raise bad("provenance", "expected an object")
    return _wrap(
        lambda: CalibratedModel(
            design=data["design"],
            model=data["model"],
            c0=_number(data["c0_pf"], "c0_pf", bad) * 1e-12,
            parameters=parameters,
            strain_range=(
                _number(rng["min"], "valid_strain_range.min", bad),
                _number(rng["max"], "valid_strain_range.max", bad),
            ),
            geometry=geometry,
            draws=draws,
            provenance=provenance,
        ),
        "model",
        bad,
        keep=InputFileError,
    )


def _section(value: Any, key: str, bad: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise bad(key, f"expected an object, found {value!r}")
    return value


def _number(value: Any, key: str, bad: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise bad(key, f"{value!r} is not a finite number")
    return float(value)


def _wrap(make: Any, key: str, bad: Any, keep: type[Exception] | None = None) -> Any:
    """Call ``make()``, turning a StretchcapError into one naming the file and key."""
    try:
        return make()
    except StretchcapError as exc:
        if keep is not None and isinstance(exc, keep):
            raise
        raise bad(key, str(exc)) from None


def _draw_from_file(d: Any, where: str, bad: Any) -> dict[str, Any]:
    if not isinstance(d, dict):
        raise bad(where, "expected an object of parameters")
    out: dict[str, Any] = {}
    for k, v in d.items():
        if k == "c0_pf":
            out["c0"] = _number(v, f"{where}.{k}", bad) * 1e-12
        elif isinstance(v, list):
            out[k] = tuple(_number(x, f"{where}.{k}", bad) for x in v)
        elif k.endswith("_mm") and k[:-3] in _LENGTH_PARAMETERS:
            out[k[:-3]] = _number(v, f"{where}.{k}", bad) * 1e-3
        else:
            out[k] = _number(v, f"{where}.{k}", bad)
    return out


# ---------------------------------------------------------------------------------------------
# readings through a model file (`stretchcap strain --model-file`)


def strain_from_model_file(
    model_file: str | os.PathLike,
    readings_csv: str | os.PathLike | None = None,
    values_pf: Sequence[float] = (),
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Strain with its band and flags for readings through a model file.

    Parameters
    ----------
    model_file : path
        A model file (docs/model-file.md).
    readings_csv : path, optional
        READINGS.csv: a column ``capacitance_pf`` (or ``capacitance_f``, or its only
        numeric column, in pF), optionally ``time_s``, passed through.
    values_pf : sequence of float
        Readings [pF], used when there is no CSV.

    Returns
    -------
    columns : dict
        ``time_s`` (when the CSV has it), ``capacitance_pf``, ``strain``, ``strain_lower``,
        ``strain_upper``, ``flags``.
    extra : dict
        ``design``, ``model``, ``c0_pf``, ``valid_strain_range``, ``model_file``, ``title``.
    """
    model = CalibratedModel.from_json(model_file)
    columns: dict[str, Any] = {}
    if readings_csv is not None:
        time_s, c = read_readings(readings_csv)
        if time_s is not None:
            columns["time_s"] = time_s
    else:
        if not values_pf:
            raise StretchcapError("give readings: READINGS.csv or --capacitance-pf V [V ...]")
        c = np.asarray(values_pf, float) * 1e-12
    reading = model.strain(c)
    columns.update(
        capacitance_pf=c * 1e12,
        strain=reading.strain,
        strain_lower=reading.lower,
        strain_upper=reading.upper,
        flags=reading.flags,
    )
    lo, hi = model.strain_range
    extra = {
        "design": model.design,
        "model": model.model,
        "c0_pf": model.c0 * 1e12,
        "valid_strain_range": [lo, hi],
        "model_file": str(model_file),
        "title": f"{model.design} ({model.model}); calibrated {100 * lo:.3g} to {100 * hi:.3g} % strain, "
        "95 % band",
    }
    return columns, extra


def read_readings(path: str | os.PathLike) -> tuple[np.ndarray | None, np.ndarray]:
    """(time [s] or None, capacitance [F]) from READINGS.csv (see :func:`strain_from_model_file`)."""
    table = _read_csv(path)
    names = list(table.columns)
    if "capacitance_pf" in names:
        col, factor = "capacitance_pf", 1e-12
    elif "capacitance_f" in names:
        col, factor = "capacitance_f", 1.0
    else:
        others = [n for n in names if n != "time_s"]
        if len(others) != 1:
            raise InputFileError(
                path, f"needs a column capacitance_pf or capacitance_f (has {names})", line=1
            )
        col, factor = others[0], 1e-12
    c = _numeric(table, col, path) * factor
    time_s = _numeric(table, "time_s", path) if "time_s" in names else None
    return time_s, c


def _read_csv(path: str | os.PathLike) -> pd.DataFrame:
    """A CSV with a header (or a headerless column of numbers); refuses an empty one."""
    text = _read_text(path, "utf-8-sig")
    first = text.lstrip().split("\n", 1)[0]
    headerless = bool(first) and all(_is_number(c) for c in first.split(","))
    try:
        table = pd.read_csv(
            io.StringIO(text), header=None if headerless else 0, dtype=str, skip_blank_lines=True
        )
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputFileError(path, f"not a CSV table: {exc}") from None
    if headerless:
        table.columns = [f"column {i + 1}" for i in range(table.shape[1])]
    if table.empty:
        raise InputFileError(path, "no data rows", line=2)
    table.columns = [str(c).strip() for c in table.columns]
    table.attrs["first_data_line"] = 1 if headerless else 2
    return table


def _read_text(path: str | os.PathLike, encoding: str) -> str:
    """A file's text; a missing, unreadable or non-UTF-8 file raises InputFileError."""
    try:
        return Path(path).read_text(encoding=encoding)
    except UnicodeDecodeError as exc:
        raise InputFileError(path, f"not UTF-8 text ({exc.reason})") from None
    except OSError as exc:
        raise InputFileError(path, f"cannot read it: {exc.strerror or exc}") from None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _numeric(table: pd.DataFrame, col: str, path: str | os.PathLike) -> np.ndarray:
    """A column as floats; a blank or non-numeric cell raises naming its line and value."""
    raw = table[col]
    values = pd.to_numeric(raw.str.strip(), errors="coerce").to_numpy(float)
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        cell = raw.iloc[i]
        what = "an empty cell" if pd.isna(cell) or not cell.strip() else f"{cell.strip()!r}"
        raise InputFileError(
            path,
            f"column {col!r}: {what} is not a finite number",
            line=i + table.attrs["first_data_line"],
        )
    return values


# ---------------------------------------------------------------------------------------------
# lookup table and C header


@dataclass(frozen=True)
class LookupTable:
    """Knots of the model's inverse: capacitance [pF], strain [-] and PCHIP slopes [1/pF].

    ``max_error`` is the largest |strain| difference between the interpolant and the exact
    inverse measured at ``checked`` points between the knots.
    """

    capacitance_pf: np.ndarray
    strain: np.ndarray
    slope: np.ndarray
    max_error: float
    checked: int


def lookup_table(
    model: CalibratedModel,
    n_points: int | None = None,
    tolerance: float = 1e-5,
    per_interval: int = 16,
) -> LookupTable:
    """A monotone table of the model's inverse over its calibrated strain range.

    Knots are uniform in ln C (the inverse is smooth in ln C: ε ≈ (C/C0)^(1/n) − 1); the
    interpolant is the monotone cubic Hermite with Fritsch–Carlson slopes (scipy's PCHIP).
    Its error against the exact inverse is measured at ``per_interval`` points inside each
    interval between knots.

    Parameters
    ----------
    model : CalibratedModel
    n_points : int, optional
        Knots; when omitted, the fewest of 9, 17, 33, ... whose error is at most ``tolerance``.
    tolerance : float
        Largest error in strain allowed when choosing ``n_points`` [-].
    per_interval : int
        Check points per interval.
    """
    if n_points is not None and n_points < 2:
        raise StretchcapError(f"n_points = {n_points!r}: a table needs at least 2 points")
    if not tolerance > 0:
        raise StretchcapError(f"tolerance = {tolerance!r}: must be > 0")
    lo, hi = model.strain_range
    if not hi > lo:
        raise StretchcapError(f"the calibrated strain range {lo}..{hi} is a single point: no table")
    c_lo, c_hi = (float(v) for v in model.predict(np.array([lo, hi])))
    if not c_hi > c_lo:
        raise StretchcapError("the model's capacitance does not rise over its calibrated range")
    sizes = [n_points] if n_points is not None else [2**k + 1 for k in range(3, 17)]
    for n in sizes:
        table = _table(model, c_lo, c_hi, n, per_interval)
        if table.max_error <= tolerance:
            break
    return table


def _table(
    model: CalibratedModel, c_lo: float, c_hi: float, n: int, per_interval: int
) -> LookupTable:
    from scipy.interpolate import PchipInterpolator

    c = np.exp(np.linspace(np.log(c_lo), np.log(c_hi), n)) * 1e12
    c[0], c[-1] = c_lo * 1e12, c_hi * 1e12
    eps = model.exact_strain(c * 1e-12)
    eps[0], eps[-1] = model.strain_range  # the ends exactly
    if not np.all(np.diff(eps) > 0):
        raise StretchcapError("the model's inverse is not increasing over its calibrated range")
    interp = PchipInterpolator(c, eps)
    t = (np.arange(1, per_interval + 1) / (per_interval + 1))[None, :]
    check = (c[:-1, None] + t * np.diff(c)[:, None]).ravel()
    error = float(np.max(np.abs(interp(check) - model.exact_strain(check * 1e-12))))
    return LookupTable(c, eps, interp.derivative()(c), error, check.size)


def export_csv(
    model: CalibratedModel, path: str | os.PathLike | None = None, **table_options: Any
) -> str:
    """The lookup table as CSV ``capacitance_pf,strain,slope_per_pf`` (written to ``path`` if given)."""
    t = lookup_table(model, **table_options)
    text = pd.DataFrame(
        {"capacitance_pf": t.capacitance_pf, "strain": t.strain, "slope_per_pf": t.slope}
    ).to_csv(index=False, float_format="%.17g", lineterminator="\n")
    if path is not None:
        write_text_atomic(path, text)
    return text


def c_identifier(name: str) -> str:
    """A C identifier from a design name (``half-length`` → ``stretchcap_half_length``)."""
    return "stretchcap_" + re.sub(r"\W", "_", name.lower(), flags=re.ASCII)


def export_c_header(
    model: CalibratedModel,
    path: str | os.PathLike | None = None,
    n_points: int | None = None,
    name: str | None = None,
    tolerance: float = 1e-5,
) -> str:
    """A self-contained C99 header reading strain from capacitance by the model's table.

    It defines ``<name>_strain_from_capacitance(double c_pf)`` (capacitance in pF, strain
    as a fraction) and ``<name>_strain_from_capacitance_flagged(double c_pf, int *flag)``,
    which sets ``*flag`` to −1 below the table, +1 above it (the strain clamped to the
    table's end) and 0 inside; NaN in gives NaN out and flag 2. The header's comment states
    the table's maximum error against the exact inverse (see :func:`lookup_table`).

    Parameters
    ----------
    model : CalibratedModel
    path : path, optional
        Where to write the header (atomically); the text is returned either way.
    n_points : int, optional
        Number of knots (chosen to meet ``tolerance`` when omitted).
    name : str, optional
        Prefix of the C names; ``stretchcap_<design>`` when omitted.
    tolerance : float
        Error in strain the automatic choice of ``n_points`` meets [-].
    """
    from stretchcap import __version__

    name = c_identifier(model.design) if name is None else name
    if not re.fullmatch(r"[A-Za-z_]\w*", name, flags=re.ASCII):
        raise StretchcapError(f"name = {name!r} is not a C identifier")
    t = lookup_table(model, n_points=n_points, tolerance=tolerance)
    guard = name.upper() + "_H"
    n = t.capacitance_pf.size
    lo, hi = model.strain_range
    text = _C_TEMPLATE.format(
        version=__version__,
        design=model.design,
        model=model.model,
        c0_pf=model.c0 * 1e12,
        n=n,
        c_lo=t.capacitance_pf[0],
        c_hi=t.capacitance_pf[-1],
        lo=lo,
        hi=hi,
        max_error=t.max_error,
        checked=t.checked,
        guard=guard,
        size_macro=name.upper() + "_TABLE_SIZE",
        name=name,
        c_table=_c_array(t.capacitance_pf),
        eps_table=_c_array(t.strain),
        slope_table=_c_array(t.slope),
    )
    if path is not None:
        write_text_atomic(path, text)
    return text


def _c_array(values: np.ndarray) -> str:
    items = [f"{v:.17g}" for v in values]
    return ",\n".join("    " + ", ".join(items[i : i + 4]) for i in range(0, len(items), 4))


_C_TEMPLATE = """\
/* Strain from capacitance for the sensor design "{design}".
 *
 * Generated by stretchcap {version} from a calibrated model (model "{model}",
 * C0 = {c0_pf:.10g} pF). Self-contained C99; include it where it is used.
 *
 * Units: capacitance in pF, strain as engineering strain (fraction, 1.5 = 150 %).
 * Table: {n} knots uniform in ln C, from {c_lo:.10g} pF to {c_hi:.10g} pF, the calibrated
 * strain range {lo:.6g} to {hi:.6g}. Interpolation: monotone piecewise cubic Hermite with
 * Fritsch-Carlson (PCHIP) slopes, doi:10.1137/0717021; the interval by binary search.
 * Maximum error against the exact inverse of the model, measured at {checked} points
 * between the knots: {max_error:.3e} strain.
 * Outside the table the strain is clamped to the table's end and *flag is -1 (below) or
 * +1 (above); inside, *flag is 0; a NaN reading gives NaN and *flag 2.
 */
#ifndef {guard}
#define {guard}

#define {size_macro} {n}

static const double {name}_c_pf[{n}] = {{
{c_table}
}};

static const double {name}_strain[{n}] = {{
{eps_table}
}};

/* d(strain)/d(capacitance) at each knot [1/pF] */
static const double {name}_slope[{n}] = {{
{slope_table}
}};

static inline double {name}_strain_from_capacitance_flagged(double c_pf, int *flag)
{{
    const int last = {n} - 1;
    int lo = 0, hi = last, f = 0;
    double y;
    if (c_pf != c_pf) {{
        f = 2;
        y = c_pf;
    }} else if (c_pf <= {name}_c_pf[0]) {{
        f = c_pf < {name}_c_pf[0] ? -1 : 0;
        y = {name}_strain[0];
    }} else if (c_pf >= {name}_c_pf[last]) {{
        f = c_pf > {name}_c_pf[last] ? 1 : 0;
        y = {name}_strain[last];
    }} else {{
        while (hi - lo > 1) {{
            int mid = lo + (hi - lo) / 2;
            if ({name}_c_pf[mid] <= c_pf) lo = mid; else hi = mid;
        }}
        {{
            const double h = {name}_c_pf[hi] - {name}_c_pf[lo];
            const double t = (c_pf - {name}_c_pf[lo]) / h;
            const double t2 = t * t, t3 = t2 * t;
            y = (2.0 * t3 - 3.0 * t2 + 1.0) * {name}_strain[lo]
                + (t3 - 2.0 * t2 + t) * h * {name}_slope[lo]
                + (-2.0 * t3 + 3.0 * t2) * {name}_strain[hi]
                + (t3 - t2) * h * {name}_slope[hi];
        }}
    }}
    if (flag) *flag = f;
    return y;
}}

static inline double {name}_strain_from_capacitance(double c_pf)
{{
    return {name}_strain_from_capacitance_flagged(c_pf, 0);
}}

#endif /* {guard} */
"""


# ---------------------------------------------------------------------------------------------
# calibration from capacitance against strain (`stretchcap calibrate`)


def _exponent_design(strain: np.ndarray, degree: int, fit_c0: bool) -> np.ndarray:
    """Columns of Eq 5' linear in its unknowns: [1,] ln(1+ε)·ε^k for k = 0..degree."""
    x = np.log1p(strain)
    cols = [x * strain**k for k in range(degree + 1)]
    return np.column_stack(([np.ones_like(x)] if fit_c0 else []) + cols)


def _least_squares(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least-squares coefficients of X b = y (y may hold one column per right-hand side)."""
    return np.linalg.lstsq(X, y, rcond=None)[0]


def calibrate(
    strain: Any,
    capacitance: Any,
    degree: int = 1,
    c0: float | None = None,
    groups: Any = None,
    n_boot: int = 200,
    seed: int | None = 0,
    design: str = "calibrated",
    geometry: Mapping[str, float] | None = None,
    inputs: Iterable[str | os.PathLike] = (),
    command: str | None = None,
) -> CalibratedModel:
    r"""Fit the effective exponent of Eq 5 to capacitance against strain → a calibrated model.

    Least squares on Eq 5', ln C = ln C0 + n(ε) ln(1+ε) with n(ε) = Σ_k a_k ε^k, which is
    linear in (ln C0, a_0 … a_d); with ``c0`` given, on ln(C/C0) = n(ε) ln(1+ε). The
    residual is in ln C, i.e. relative. The band of a reading comes from ``n_boot``
    bootstrap refits: over the groups (trials, samples) when ``groups`` has two or more,
    else over the residuals.

    Parameters
    ----------
    strain : array_like
        Engineering strain of each reading [-].
    capacitance : array_like
        Capacitance of each reading [F].
    degree : int
        Degree d of the polynomial n(ε) (0: a constant exponent, the hyperelastic model).
    c0 : float, optional
        Capacitance at rest [F]; fitted when omitted.
    groups : array_like, optional
        A label per reading (trial, sample) for the bootstrap over groups.
    n_boot : int
        Bootstrap refits (0: none; the band then comes from the coefficients' covariance).
    seed : int, optional
        Seed of the bootstrap's ``np.random.default_rng``.
    design, geometry, inputs, command
        As for :meth:`CalibratedModel.from_fit`.

    Returns
    -------
    CalibratedModel
        Model ``effective-exponent`` with parameter ``exponent`` (a PoissonCurve of n(ε)
        with its covariance) and C0, valid over the data's strain range.
    """
    eps = as_float_array(strain, "strain").ravel()
    c = as_float_array(capacitance, "capacitance").ravel()
    if eps.shape != c.shape:
        raise StretchcapError(f"strain has {eps.size} values but capacitance has {c.size}")
    for name, v, ok in (("strain", eps, eps > -1), ("capacitance", c, c > 0)):
        bad = ~(np.isfinite(v) & ok)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            limit = "> -1" if name == "strain" else "> 0"
            raise StretchcapError(f"{name}[{i}] = {v[i]!r}: must be finite and {limit}")
    if int(degree) != degree or degree < 0:
        raise StretchcapError(f"degree = {degree!r}: must be a whole number >= 0")
    degree = int(degree)
    if n_boot < 0:
        raise StretchcapError(f"n_boot = {n_boot!r}: must be >= 0")
    fit_c0 = c0 is None
    y = np.log(c) if fit_c0 else np.log(c / check_positive(c0, "c0"))
    X = _exponent_design(eps, degree, fit_c0)
    p = X.shape[1]
    if eps.size < p + 1 or np.linalg.matrix_rank(X) < p:
        raise StretchcapError(
            f"a degree-{degree} exponent{' and C0' if fit_c0 else ''} needs at least {p + 1} "
            f"readings at {p - int(fit_c0) + 1} or more distinct nonzero strains "
            f"(got {eps.size} readings, {np.unique(eps[eps != 0]).size} distinct nonzero strains)"
        )
    coef = _least_squares(X, y)
    resid = y - X @ coef
    s2 = float(resid @ resid) / (eps.size - p)
    cov = s2 * np.linalg.pinv(X.T @ X)
    k = int(fit_c0)
    exponent = PoissonCurve(
        tuple(coef[k:]),
        covariance=cov[k:, k:],
        strain_range=(float(eps.min()), float(eps.max())),
        n=int(eps.size),
    )
    c0_fit = float(np.exp(coef[0])) if c0 is None else float(c0)
    rng = np.random.default_rng(seed)
    boot = _bootstrap(X, y, coef, resid, groups, n_boot, rng)
    draws = [
        {
            "exponent": tuple(float(v) for v in b[k:]),
            **({"c0": float(np.exp(b[0]))} if fit_c0 else {}),
        }
        for b in boot
    ]
    return CalibratedModel.from_fit(
        design,
        "effective-exponent",
        c0_fit,
        {"exponent": exponent},
        (float(eps.min()), float(eps.max())),
        geometry=geometry,
        draws=draws or None,
        inputs=inputs,
        command=command,
    )


def _bootstrap(
    X: np.ndarray,
    y: np.ndarray,
    coef: np.ndarray,
    resid: np.ndarray,
    groups: Any,
    n_boot: int,
    rng: np.random.Generator,
) -> np.ndarray:
    """Refitted coefficients, one row per resample: over groups if there are 2+, else residuals.

    Reference: B. Efron and R. J. Tibshirani, *An Introduction to the Bootstrap*, Chapman &
    Hall (1993), ch. 9 (regression: resampling cases or residuals), doi:10.1201/9780429246593.
    """
    if n_boot == 0:
        return np.empty((0, coef.size))
    labels = None if groups is None else pd.factorize(np.asarray(groups).ravel())[0]
    if labels is not None and labels.size != y.size:
        raise StretchcapError(f"groups has {labels.size} labels for {y.size} readings")
    if labels is None or labels.max() < 1:
        fitted = X @ coef
        ystar = fitted[:, None] + resid[rng.integers(0, y.size, size=(y.size, n_boot))]
        return _least_squares(X, ystar).T
    members = [np.flatnonzero(labels == g) for g in range(labels.max() + 1)]
    out = []
    for _ in range(n_boot):
        rows = np.concatenate([members[g] for g in rng.integers(0, len(members), len(members))])
        out.append(_least_squares(X[rows], y[rows]))
    return np.array(out)


@dataclass(frozen=True)
class CalibrationData:
    """Readings of capacitance against strain read from a file (SI).

    ``groups`` labels each reading's trial (None when the file has none); ``length0`` is
    the rest length [m] strain was computed from when the file gave lengths.
    """

    strain: np.ndarray
    capacitance: np.ndarray
    groups: np.ndarray | None
    length0: float | None
    source: str


_GROUP_COLUMNS = ("trial", "group", "sample")


def read_calibration_data(path: str | os.PathLike, length0: float | None = None) -> CalibrationData:
    """Readings for :func:`calibrate` from a CSV or a StretchSense bench table.

    A CSV has a column ``strain`` (fraction) or ``length_mm``, and ``capacitance_pf`` (or
    ``capacitance_f``); a column ``trial`` (or ``group``, ``sample``) labels the trials for
    the bootstrap. A StretchSense table (:func:`stretchcap.io.read_stretchsense`) gives
    length and capacitance per trial.

    Parameters
    ----------
    path : path
    length0 : float, optional
        Rest length L0 [m] for length data, strain = L/L0 − 1; the smallest length in the
        file when omitted.
    """
    first = _read_text(path, "utf-8-sig").split("\n", 1)[0].strip().lower().split(",")
    if len(first) == 5 and [h.strip() for h in first[1:3]] == ["mm", "pf"]:
        from stretchcap.io import read_stretchsense

        data, _ = read_stretchsense(path)
        lengths, c = data["length_m"].to_numpy(float), data["capacitance_f"].to_numpy(float)
        groups: np.ndarray | None = data["trial"].to_numpy()
    else:
        table = _read_csv(path)
        names = list(table.columns)
        if "capacitance_pf" in names:
            c = _numeric(table, "capacitance_pf", path) * 1e-12
        elif "capacitance_f" in names:
            c = _numeric(table, "capacitance_f", path)
        else:
            raise InputFileError(path, f"needs a column capacitance_pf (has {names})", line=1)
        group_col = next((g for g in _GROUP_COLUMNS if g in names), None)
        groups = None if group_col is None else table[group_col].str.strip().to_numpy()
        if "strain" in names:
            if length0 is not None:
                raise InputFileError(path, "has strain: a rest length applies to length data only")
            return CalibrationData(_numeric(table, "strain", path), c, groups, None, str(path))
        if "length_mm" not in names:
            raise InputFileError(path, f"needs a column strain or length_mm (has {names})", line=1)
        lengths = _numeric(table, "length_mm", path) * 1e-3
    if np.any(lengths <= 0):
        raise InputFileError(
            path, f"length {float(lengths[lengths <= 0][0]) * 1e3!r} mm: must be > 0"
        )
    l0 = float(lengths.min()) if length0 is None else check_positive(length0, "length0")
    return CalibrationData(lengths / l0 - 1.0, c, groups, l0, str(path))
