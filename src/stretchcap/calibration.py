r"""The calibrated sensor model: strain read from capacitance with a band, and calibration.

A :class:`CalibratedModel` is everything a controller needs to turn a capacitance reading
into strain: a registered capacitance model of :mod:`stretchcap.capacitance` with its C0
and parameters, the strain range the data covered, bootstrap draws of the parameters for
the uncertainty of a reading, and where it came from. ``stretchcap analyze`` writes one per
design (``model-<design>.json``); :func:`calibrate` makes one from capacitance against
strain alone, fitting the effective exponent of Eq 5,

.. math:: \ln(C/C_0) = n(\varepsilon)\,\ln(1+\varepsilon), \qquad
          n(\varepsilon) = 1 - \nu_w(\varepsilon) + \nu_t(\varepsilon)            (5')

A model also carries the residual scatter of the readings about its curve (in ln C), for
the prediction interval of one reading, and may carry one model per branch (loading,
unloading) of a hysteretic sensor.

The objects here are SI (F, m). The model file (schema version 2, ``docs/model-file.md``)
is read and written by :mod:`stretchcap.io.model_file` as plain data, which
:meth:`CalibratedModel.from_dict` turns into the object; the file speaks the field's units
(pF, mm).
"""

from __future__ import annotations

import datetime as _dt
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from stretchcap import paper
from stretchcap._arrays import as_float_array, check_positive, like, nan_percentiles
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io import model_file as schema
from stretchcap.io._common import check_name
from stretchcap.io.calibration_data import CalibrationData, read_calibration_data  # noqa: F401
from stretchcap.io.model_file import BRANCH_VALUES, BRANCHES, SCHEMA_VERSION
from stretchcap.poisson import PoissonCurve

__all__ = [
    "SCHEMA_VERSION",
    "BRANCHES",
    "NOTE_NO_SCATTER",
    "FLAG_OUTSIDE",
    "FLAG_OUT_OF_RANGE",
    "CalibratedModel",
    "StrainReading",
    "strain_from_model_file",
    "calibrate",
]
# CalibrationData and read_calibration_data (stretchcap.io.calibration_data) are imported
# here too, for the callers of calibrate

FLAG_OUTSIDE = "outside-calibrated-range"
"""Flag of a reading whose strain lies outside the strains the calibration data covered."""

FLAG_OUT_OF_RANGE = "out-of-range"
"""Flag of a reading no strain of the model gives (its strain is NaN)."""

NOTE_NO_SCATTER = (
    "the model carries no residual scatter (a version-1 file, or a model not fitted to "
    "readings): no prediction interval"
)
"""Note of a reading whose model cannot give a prediction interval (its bounds are NaN)."""

# ---------------------------------------------------------------------------------------------
# the model


@dataclass(frozen=True)
class StrainReading:
    """Strain read from capacitance, with its 95 % band, prediction interval and flags.

    Attributes
    ----------
    strain, lower, upper : numeric
        Strain [-] and the bounds of the curve's confidence band (where the mean curve
        lies), of the kind of the capacitance given.
    flags : str or numpy.ndarray of str
        ``""`` for a good reading, else :data:`FLAG_OUTSIDE` or :data:`FLAG_OUT_OF_RANGE`.
    prediction_lower, prediction_upper : numeric
        Bounds of the prediction interval of one reading [-] (the curve's uncertainty and
        the readings' scatter about it); NaN where the model has no residual scatter.
    """

    strain: Any
    lower: Any
    upper: Any
    flags: Any
    prediction_lower: Any = None
    prediction_upper: Any = None


@dataclass(frozen=True)
class CalibratedModel:
    """A calibrated capacitance model of one sensor design (schema version 2).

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
    residual_scatter : dict, optional
        ``{"sigma", "dof"}``: the standard deviation [-] of the calibration readings' ln C
        about the curve (their relative scatter) and its degrees of freedom; behind the
        prediction interval of one reading. None: no prediction interval.
    branch : str, optional
        The readings the model was fitted to: ``"loading"``, ``"unloading"`` or ``"both"``
        (one curve over both branches); None when not known.
    branches : dict, optional
        ``{"loading": CalibratedModel, "unloading": CalibratedModel}``, one model per
        branch of a hysteretic sensor (:meth:`for_branch`); None when not calibrated.
    trial_scatter : dict, optional
        The residuals' scatter within and between the calibration's trials (ln C [-],
        :func:`stretchcap.stats.group_scatter`): ``sigma_within``, ``sigma_between``,
        ``dof`` (of their sum of squares), ``trials`` and ``drift`` (``{"per_trial",
        "stderr", "p_value"}``: the trend of the trials' offsets, per trial in file order;
        None with fewer than 3 trials). With it, the prediction interval is that of a
        reading in a new trial; None: of the calibration's own trials (``residual_scatter``).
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
    residual_scatter: Mapping[str, Any] | None = None
    branch: str | None = None
    branches: Mapping[str, CalibratedModel] | None = None
    trial_scatter: Mapping[str, Any] | None = None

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
        self._check_extensions()
        self.predict(np.array([lo, hi]))  # refuses parameters the model does not take

    def _check_extensions(self) -> None:
        """Validate (and normalise) the keys of schema version 2."""
        if self.residual_scatter is not None:
            sigma = float(self.residual_scatter["sigma"])
            dof = self.residual_scatter["dof"]
            if not (np.isfinite(sigma) and sigma >= 0) or int(dof) != dof or dof < 1:
                raise StretchcapError(
                    f"residual_scatter = {dict(self.residual_scatter)!r}: expected sigma >= 0 "
                    "and a whole number dof >= 1"
                )
            object.__setattr__(self, "residual_scatter", {"sigma": sigma, "dof": int(dof)})
        if self.trial_scatter is not None:
            ts = {"space": schema.SCATTER_SPACE, **self.trial_scatter}
            object.__setattr__(self, "trial_scatter", schema.trial_scatter_from_file(ts))
        if self.branch is not None and self.branch not in BRANCH_VALUES:
            raise StretchcapError(
                f"branch = {self.branch!r}: expected one of {', '.join(BRANCH_VALUES)} or None"
            )
        if self.branches is not None:
            if set(self.branches) != set(BRANCHES):
                raise StretchcapError(
                    f"branches {sorted(self.branches)!r}: expected {', '.join(BRANCHES)}"
                )
            for name, sub in self.branches.items():
                if not isinstance(sub, CalibratedModel) or sub.branches is not None:
                    raise StretchcapError(f"branches.{name}: expected a model without branches")
            object.__setattr__(self, "branches", {b: self.branches[b] for b in BRANCHES})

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
        residual_scatter: Mapping[str, Any] | None = None,
        branch: str | None = None,
        trial_scatter: Mapping[str, Any] | None = None,
    ) -> CalibratedModel:
        """A model from a fit, with its provenance filled in (input hashes, version, time).

        Parameters are those of the class; ``params`` may give curves as PoissonCurve or
        coefficients. ``inputs`` are the files the fit read (hashed with SHA-256);
        ``command`` the command line that made it.
        """
        from stretchcap import __version__
        from stretchcap._hashing import file_sha256  # hashlib: only when making a model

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
            residual_scatter=residual_scatter,
            branch=branch,
            trial_scatter=trial_scatter,
        )

    def with_branches(
        self, loading: CalibratedModel, unloading: CalibratedModel
    ) -> CalibratedModel:
        """This model with one model per branch (their own branches and provenance dropped;
        the file keeps this model's provenance)."""
        import dataclasses

        subs = {
            name: dataclasses.replace(m, branch=name, branches=None, provenance={})
            for name, m in (("loading", loading), ("unloading", unloading))
        }
        return dataclasses.replace(self, branches=subs)

    def for_branch(self, branch: str | None) -> CalibratedModel:
        """The model of ``branch`` (``"loading"`` or ``"unloading"``); None: this model."""
        if branch is None:
            return self
        if branch not in BRANCHES:
            raise StretchcapError(f"branch = {branch!r}: expected 'loading' or 'unloading'")
        if self.branches is None:
            raise StretchcapError(
                f"model {self.design!r} has no branches: calibrate it on readings of both "
                "the loading and the unloading branch"
            )
        return self.branches[branch]

    # evaluation ---------------------------------------------------------------------------
    def predict(self, strain: Any) -> Any:
        """Capacitance [F] at engineering strain ``strain`` [-], of the kind of ``strain``."""
        from stretchcap.capacitance import predict

        return predict(strain, self.model, c0=self.c0, **self.parameters)

    def to_dataframe(self, points: int = 16) -> Any:
        """The calibrated curve on ``points`` strains over its valid range, as a
        :class:`pandas.DataFrame`: ``strain`` [-], ``capacitance_f`` [F] and the strain read
        back with its band (``strain_lower``, ``strain_upper``) [-]."""
        import pandas as pd

        strain = np.linspace(*self.strain_range, points)
        c = np.asarray(self.predict(strain), float)
        reading = self.strain(c)
        return pd.DataFrame(
            {
                "strain": strain,
                "capacitance_f": c,
                "strain_lower": reading.lower,
                "strain_upper": reading.upper,
            }
        )

    def _repr_html_(self) -> str:
        from stretchcap._output import html_table

        lo, hi = self.strain_range
        lines = [
            f"model {self.model}, C0 = {self.c0 * 1e12:.4g} pF, valid {lo:.3g} to {hi:.3g} strain",
            f"branches: {', '.join(self.branches)}" if self.branches else "one branch",
        ]
        return html_table(f"calibrated model of {self.design}", self.to_dataframe(), lines)

    def exact_strain(self, capacitance: Any) -> Any:
        """Strain [-] at ``capacitance`` [F] by the model itself, NaN where none gives it."""
        return _inverse(capacitance, self.model, self.c0, self.parameters)

    def strain(self, capacitance: Any, level: float = 0.95) -> StrainReading:
        """Strain read from ``capacitance`` [F], with its band and flags.

        The confidence band holds the central ``level`` share of the strains the
        parameter draws read from the same capacitance: the bootstrap draws where the model
        has them, else draws of the curves' coefficients from their covariance (seeded, so
        a reading is reproducible). A model without either gives a band of zero width.
        The prediction interval is that of :meth:`prediction_interval`.
        """
        if not 0 < level < 1:
            raise StretchcapError(f"level = {level!r}: must be between 0 and 1")
        c = as_float_array(capacitance, "capacitance")
        eps = self.exact_strain(c)
        if self._band_parameters:
            from stretchcap.capacitance.inverse import strains_of_parameter_sets

            sets = [{"c0": c0, **p} for c0, p in self._band_parameters]
            stack = strains_of_parameter_sets(c, self.model, sets)
            lower, upper = nan_percentiles(stack, [50 * (1 - level), 50 * (1 + level)])
        else:
            lower, upper = eps.copy(), eps.copy()
        p_lower, p_upper = self.prediction_interval(c, level, eps)
        lo, hi = self.strain_range
        flags = np.where(
            np.isnan(eps), FLAG_OUT_OF_RANGE, np.where((eps < lo) | (eps > hi), FLAG_OUTSIDE, "")
        )
        return StrainReading(
            like(eps, capacitance),
            like(lower, capacitance),
            like(upper, capacitance),
            str(flags) if np.ndim(capacitance) == 0 else flags,
            like(p_lower, capacitance),
            like(p_upper, capacitance),
        )

    def prediction_interval(
        self, capacitance: Any, level: float = 0.95, strain: Any = None
    ) -> tuple[np.ndarray, np.ndarray]:
        r"""Bounds [-] of the ``level`` prediction interval of the strain of one reading.

        A reading is ln c = ln C(ε) + r, r the scatter of the readings about the curve
        plus the curve's own uncertainty, whose variance s_c²(ε) is that of ln C(ε) over
        the band's parameter draws. The scatter σ², with ν degrees of freedom, is that of a
        reading in a new trial, σ_w² + τ² (``trial_scatter``: within a trial and between
        trials), where the model has it; else the residuals' (``residual_scatter``). The
        half-width in ln C is h = t_ν((1 + level)/2) √(σ² + s_c²(ε̂)) at the strain ε̂ read,
        and the bounds are the strains the model reads from c e^{−h} and c e^{+h}
        (Student's t: the prediction interval of a new observation of a regression, e.g.
        N. R. Draper and H. Smith, *Applied Regression Analysis*, 3rd ed., Wiley (1998),
        §3.1). NaN without a residual scatter, and where a bound leaves the model.

        Parameters
        ----------
        capacitance : array_like
            Readings [F].
        level : float
            Coverage of the interval (0 < level < 1).
        strain : array_like, optional
            The strains read from ``capacitance`` [-], when already computed.
        """
        c = as_float_array(capacitance, "capacitance")
        eps = self.exact_strain(c) if strain is None else np.asarray(strain, float)
        if self.residual_scatter is None and self.trial_scatter is None:
            nan = np.full(np.shape(c), np.nan)
            return nan, nan.copy()
        sigma, dof = self.scatter_of_a_reading
        var = np.full(np.shape(c), sigma**2)
        if self._band_parameters:
            from stretchcap.capacitance import predict

            with np.errstate(invalid="ignore", divide="ignore"):
                ln_c = np.stack(
                    [
                        np.log(predict(eps, self.model, c0=c0, **p))
                        for c0, p in self._band_parameters
                    ]
                )
            var = var + np.var(ln_c, axis=0, ddof=1)
        h = _t_quantile(dof, 0.5 * (1 + level)) * np.sqrt(var)
        a = _inverse(c * np.exp(-h), self.model, self.c0, self.parameters)
        b = _inverse(c * np.exp(h), self.model, self.c0, self.parameters)
        unread = np.isnan(eps)
        return np.where(unread, np.nan, np.fmin(a, b)), np.where(unread, np.nan, np.fmax(a, b))

    @property
    def scatter_of_a_reading(self) -> tuple[float, float]:
        """(σ [-], degrees of freedom) of one reading's ln C about the curve: in a new trial
        (``trial_scatter``) where the model has it, else the residuals'."""
        ts = self.trial_scatter
        if ts is not None:
            return float(np.hypot(ts["sigma_within"], ts["sigma_between"])), float(ts["dof"])
        if self.residual_scatter is None:
            raise StretchcapError(f"model {self.design!r} carries no residual scatter")
        return self.residual_scatter["sigma"], float(self.residual_scatter["dof"])

    def drift_note(self) -> str | None:
        """A note when the calibration's trials drift (p < :data:`paper.DRIFT_P_VALUE`)."""
        ts = self.trial_scatter
        drift = None if ts is None else ts["drift"]
        if ts is None or drift is None or not drift["p_value"] < paper.DRIFT_P_VALUE:
            return None
        return (
            f"the calibration trials drift: ln C moves {100 * drift['per_trial']:+.3g} % per "
            f"trial (± {100 * drift['stderr']:.2g} %, p = {drift['p_value']:.2g}, over "
            f"{ts['trials']} trials in file order); the prediction interval "
            "holds for trials like the calibration's, not for a sensor that keeps drifting "
            "(recalibrate it)"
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
        rng = np.random.default_rng(paper.SEED)
        samples = {
            k: rng.multivariate_normal(mean, cov, size=paper.BOOTSTRAP_DRAWS)
            for k, (mean, cov) in curves.items()
        }
        return [
            (self.c0, {**self.parameters, **{k: tuple(s[i]) for k, s in samples.items()}})
            for i in range(paper.BOOTSTRAP_DRAWS)
        ]

    # the file (its schema: stretchcap.io.model_file) --------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The model as the JSON object of schema version 2 (field units: pF, mm)."""
        return schema.to_file_dict(self._record())

    def _record(self) -> dict[str, Any]:
        """The SI record of :mod:`stretchcap.io.model_file`."""
        return {
            "schema_version": self.schema_version,
            "design": self.design,
            "model": self.model,
            "c0": self.c0,
            "geometry": self.geometry,
            "parameters": self.parameters,
            "strain_range": self.strain_range,
            "draws": self.draws,
            "provenance": self.provenance,
            "residual_scatter": self.residual_scatter,
            "branch": self.branch,
            "trial_scatter": self.trial_scatter,
            "branches": None
            if self.branches is None
            else {k: m._record() for k, m in self.branches.items()},
        }

    def to_json(self, path: str | os.PathLike) -> Path:
        """Write the model to ``path`` atomically (a temporary file, then a rename)."""
        return schema.write_model_file(path, self.to_dict())

    @classmethod
    def from_dict(cls, data: Any, source: str = "<model>") -> CalibratedModel:
        """Inverse of :meth:`to_dict`; a bad object raises :class:`InputFileError` naming ``source`` and the key."""
        record = schema.from_file_dict(data, source)
        subs = record.pop("branches")
        branches = None
        if subs is not None:
            branches = {
                name: cls._from_record(sub, source, f"branches.{name}.model")
                for name, sub in subs.items()
            }
        return cls._from_record({**record, "branches": branches}, source, "model")

    @classmethod
    def _from_record(cls, record: dict[str, Any], source: str, key: str) -> CalibratedModel:
        try:
            return cls(**record)
        except InputFileError:
            raise
        except StretchcapError as exc:
            raise schema.key_error(source, key, str(exc)) from None

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> CalibratedModel:
        """Read a model file, validating its schema (docs/model-file.md)."""
        return cls.from_dict(schema.read_model_file(path), str(path))


def _inverse(capacitance: Any, model: str, c0: float, params: Mapping[str, Any]) -> np.ndarray:
    from stretchcap.capacitance import strain_from_capacitance

    c = as_float_array(capacitance, "capacitance")
    return np.asarray(strain_from_capacitance(c, model, errors="nan", c0=c0, **params), float)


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
# readings through a model file (`stretchcap strain --model-file`)


def strain_from_model_file(
    model_file: str | os.PathLike,
    readings_csv: str | os.PathLike | None = None,
    values_pf: Sequence[float] = (),
    branch: str | None = None,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Strain with its band, prediction interval and flags for readings through a model file.

    Parameters
    ----------
    model_file : path
        A model file (docs/model-file.md).
    readings_csv : path, optional
        READINGS.csv: ``capacitance_pf`` (or ``capacitance_f``, or its only numeric column,
        in pF), optionally ``time_s``, passed through.
    values_pf : sequence of float
        Readings [pF], used when there is no CSV.
    branch : {None, "loading", "unloading", "auto"}
        None: the file's top-level model; a branch's model (the file must carry branches);
        ``"auto"``: each reading's branch from the direction of change across the readings
        in the order given (:func:`stretchcap.cycles.stream_branches`).

    Returns
    -------
    columns : dict
        ``time_s`` (when the CSV has it), ``capacitance_pf``, ``strain``, ``strain_lower``,
        ``strain_upper`` (the curve's 95 % confidence band), ``prediction_lower``,
        ``prediction_upper`` (one reading's 95 % prediction interval; NaN without a residual
        scatter), ``branch`` (when ``branch`` is given), ``flags``.
    extra : dict
        ``design``, ``model``, ``c0_pf``, ``valid_strain_range``, ``model_file``, ``branch``
        (the file model's branch), ``notes``, ``title``.
    """
    model = CalibratedModel.from_json(model_file)
    columns: dict[str, Any] = {}
    if readings_csv is not None:
        from stretchcap.io.readings import read_readings  # pandas: only for a CSV

        time_s, c = read_readings(readings_csv)
        if time_s is not None:
            columns["time_s"] = time_s
    else:
        if not values_pf:
            raise StretchcapError("strain_from_model_file: give readings_csv or values_pf")
        c = np.asarray(values_pf, float) * 1e-12
    if branch not in (None, "auto", *BRANCHES):
        raise StretchcapError(f"branch = {branch!r}: expected loading, unloading or auto")
    if branch == "auto":
        from stretchcap.cycles import stream_branches

        model.for_branch("loading")  # refuses a file without branches
        labels = stream_branches(c)
    else:
        labels = np.full(np.shape(c), branch or "")
    r = _read_by_branch(model, c, labels)
    columns.update(capacitance_pf=c * 1e12, strain=r.strain, strain_lower=r.lower)
    columns.update(strain_upper=r.upper, prediction_lower=r.prediction_lower)
    columns.update(prediction_upper=r.prediction_upper)
    if branch is not None:
        columns["branch"] = labels
    columns["flags"] = r.flags
    lo, hi = model.strain_range
    notes = [] if model.residual_scatter is not None else [NOTE_NO_SCATTER]
    drift = model.drift_note()
    notes += [] if drift is None else [drift]
    extra = {
        "design": model.design,
        "model": model.model,
        "c0_pf": model.c0 * 1e12,
        "valid_strain_range": [lo, hi],
        "model_file": str(model_file),
        "branch": model.branch,
        "notes": notes,
        "title": f"{model.design} ({model.model}); calibrated {100 * lo:.3g} to {100 * hi:.3g} % strain, "
        "95 % band of the curve (strain_lower/upper) and prediction interval of one reading "
        "(prediction_lower/upper)" + "".join(f"; {n}" for n in notes),
    }
    return columns, extra


def _read_by_branch(model: CalibratedModel, c: np.ndarray, labels: np.ndarray) -> StrainReading:
    """Each reading read by the model of its label (``""``: the model itself)."""
    keys = ("strain", "lower", "upper", "prediction_lower", "prediction_upper")
    out = {k: np.full(c.shape, np.nan) for k in keys}
    flags = np.full(c.shape, "", dtype=object)
    for b in dict.fromkeys(labels.tolist()):  # np.unique of strings imports numpy.ma
        rows = labels == b
        reading = model.for_branch(str(b) or None).strain(c[rows])
        for k in keys:
            out[k][rows] = getattr(reading, k)
        flags[rows] = reading.flags
    return StrainReading(flags=flags.astype(str), **out)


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
    n_boot: int = paper.BOOTSTRAP_DRAWS,
    seed: int | None = paper.SEED,
    design: str = "calibrated",
    geometry: Mapping[str, float] | None = None,
    inputs: Iterable[str | os.PathLike] = (),
    command: str | None = None,
    direction: Any = None,
) -> CalibratedModel:
    r"""Fit the effective exponent of Eq 5 to capacitance against strain → a calibrated model.

    Least squares on Eq 5', ln C = ln C0 + n(ε) ln(1+ε) with n(ε) = Σ_k a_k ε^k, which is
    linear in (ln C0, a_0 … a_d); with ``c0`` given, on ln(C/C0) = n(ε) ln(1+ε). The
    residual is in ln C, i.e. relative. The band of a reading comes from ``n_boot``
    bootstrap refits: over the groups (trials, samples) when ``groups`` has two or more,
    else over the residuals. The model's ``residual_scatter`` is the residuals' standard
    deviation σ = √(Σr²/(n − p)) with n − p degrees of freedom (p coefficients); on the
    StretchSense log it is the same at every strain (0.0028–0.0036 at each set length).
    With 2+ ``groups`` it also carries ``trial_scatter`` (:func:`stretchcap.stats.group_scatter`),
    behind the prediction interval of a reading in a new trial, and the trials' drift.

    With ``direction`` holding both branches the model is fitted to all readings
    (``branch="both"``) and carries one model per branch (the same options).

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
    direction : array_like of str, optional
        ``"loading"``, ``"unloading"`` or ``""`` per reading.

    Returns
    -------
    CalibratedModel
        Model ``effective-exponent``: ``exponent``, a PoissonCurve of n(ε) with its
        covariance, and C0, valid over the data's strain range.
    """
    check_name(design, "design")
    eps, c, degree = _checked_readings(strain, capacitance, degree, n_boot)
    fit_c0, labels = c0 is None, _group_codes(groups, eps.size)
    y = np.log(c) if fit_c0 else np.log(c / check_positive(c0, "c0"))
    X, coef, resid, exponent = _fit_exponent(eps, y, degree, fit_c0)
    k, c0_fit = int(fit_c0), float(np.exp(coef[0])) if c0 is None else float(c0)
    boot = _bootstrap(X, y, coef, resid, labels, n_boot, np.random.default_rng(seed))
    draws = [
        {"exponent": tuple(float(v) for v in b[k:]), **({"c0": float(np.exp(b[0]))} if k else {})}
        for b in boot
    ]
    dof, directions = eps.size - X.shape[1], _directions(direction, eps.size)
    model = CalibratedModel.from_fit(
        design, "effective-exponent", c0_fit, {"exponent": exponent},
        (float(eps.min()), float(eps.max())), geometry=geometry, draws=draws or None,
        inputs=inputs, command=command,
        residual_scatter={"sigma": float(np.sqrt(resid @ resid / dof)), "dof": dof},
        branch=None if directions is None else _branch_of(directions),
        trial_scatter=_trial_scatter(resid, labels),
    )  # fmt: skip
    if directions is None or model.branch != "both":
        return model
    opts = {"degree": degree, "c0": c0, "n_boot": n_boot, "seed": seed, "geometry": geometry}
    return _with_branches(model, eps, c, directions, groups, opts)


def _group_codes(groups: Any, n: int) -> np.ndarray | None:
    """Each reading's group as 0 … G − 1 in the order the groups first appear (None: none)."""
    if groups is None:
        return None
    import pandas as pd  # calibrating only

    codes = pd.factorize(np.asarray(groups).ravel())[0]
    if codes.size != n:
        raise StretchcapError(f"groups has {codes.size} labels for {n} readings")
    return codes


def _trial_scatter(resid: np.ndarray, labels: np.ndarray | None) -> dict[str, Any] | None:
    """The model's ``trial_scatter`` from the fit's residuals (None: fewer than 2 groups,
    or no group with two readings)."""
    if labels is None or labels.max() < 1 or labels.max() + 1 >= resid.size:
        return None
    from stretchcap.stats import group_scatter

    gs = group_scatter(resid, labels)
    drift = None
    if np.isfinite(gs.drift):
        drift = {"per_trial": gs.drift, "stderr": gs.drift_stderr, "p_value": gs.drift_p}
    return {"sigma_within": gs.within, "sigma_between": gs.between, "dof": gs.dof,
            "trials": gs.groups, "drift": drift}  # fmt: skip


def _with_branches(
    model: CalibratedModel,
    eps: np.ndarray,
    c: np.ndarray,
    labels: np.ndarray,
    groups: Any,
    options: dict[str, Any],
) -> CalibratedModel:
    """``model`` with one model per branch (:func:`stretchcap.cycles.calibrate_branches`)."""
    from stretchcap.cycles import calibrate_branches

    both = calibrate_branches(eps, c, labels, groups=groups, design=model.design, **options)
    return model.with_branches(both.loading, both.unloading)


def _directions(direction: Any, n: int) -> np.ndarray | None:
    """The branch labels of :func:`calibrate`, checked (None: none)."""
    if direction is None:
        return None
    d = np.asarray(direction).ravel().astype(str)
    if d.size != n:
        raise StretchcapError(f"direction has {d.size} labels for {n} readings")
    odd = ~np.isin(d, (*BRANCHES, ""))
    if odd.any():
        i = int(np.flatnonzero(odd)[0])
        raise StretchcapError(
            f"direction[{i}] = {str(d[i])!r}: expected 'loading', 'unloading' or '' (neither)"
        )
    return d


def _branch_of(labels: np.ndarray) -> str:
    present = [b for b in BRANCHES if np.any(labels == b)]
    return present[0] if len(present) == 1 else "both"


def _fit_exponent(
    eps: np.ndarray, y: np.ndarray, degree: int, fit_c0: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, PoissonCurve]:
    """Least squares on Eq 5': (design matrix, coefficients, residuals, n(ε) with covariance).

    ``y`` is ln C (``fit_c0``: the first coefficient is ln C0) or ln(C/C0).
    """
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
    lo, hi = float(eps.min()), float(eps.max())
    grid = np.linspace(lo, hi, 64)
    if not np.all(np.diff(np.asarray(exponent(grid)) * np.log1p(grid)) > 0):
        raise StretchcapError(
            f"the fitted capacitance does not rise with strain over {lo:.3g} to {hi:.3g}: "
            "strain could not be read back from it (check the capacitance and strain columns)"
        )
    return X, coef, resid, exponent


def _checked_readings(
    strain: Any, capacitance: Any, degree: int, n_boot: int
) -> tuple[np.ndarray, np.ndarray, int]:
    """(strain, capacitance, degree) of :func:`calibrate`, refused where out of range."""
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
    if n_boot < 0:
        raise StretchcapError(f"n_boot = {n_boot!r}: must be >= 0")
    return eps, c, int(degree)


def _t_quantile(dof: float, p: float) -> float:
    r"""Quantile ``p`` of Student's t with ``dof`` degrees of freedom.

    For ``dof`` ≥ 10 the Cornish–Fisher expansion about the normal quantile z
    (Abramowitz & Stegun 26.7.5, terms to ν⁻⁴; relative error < 1e-5 at p = 0.975 and
    ν ≥ 10, tested against SciPy) keeps SciPy off the path of reading strain from a model
    file; below that, SciPy's exact inverse.
    """
    if dof < 10:
        from scipy.special import stdtrit

        return float(stdtrit(dof, p))
    from statistics import NormalDist

    z = NormalDist().inv_cdf(p)
    g1 = (z**3 + z) / 4
    g2 = (5 * z**5 + 16 * z**3 + 3 * z) / 96
    g3 = (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / 384
    g4 = (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / 92160
    return float(z + g1 / dof + g2 / dof**2 + g3 / dof**3 + g4 / dof**4)


def _bootstrap(
    X: np.ndarray,
    y: np.ndarray,
    coef: np.ndarray,
    resid: np.ndarray,
    labels: np.ndarray | None,
    n_boot: int,
    rng: np.random.Generator,
) -> np.ndarray:
    """Refitted coefficients, one row per resample: over groups if there are 2+, else residuals.

    Over groups, the groups are the units of :func:`stretchcap.stats.bootstrap` (the one
    bootstrap) and each resample is refitted on the rows of the groups drawn. Over
    residuals, the residuals of the fit are drawn as an (n, n_boot) index table, one column
    per resample, and all resamples are refitted in one least-squares call (the layout
    fixes which residuals a seed draws; ``stats.bootstrap`` draws one row per resample).

    Reference: B. Efron and R. J. Tibshirani, *An Introduction to the Bootstrap*, Chapman &
    Hall (1993), ch. 9 (regression: resampling cases or residuals), doi:10.1201/9780429246593.
    """
    if n_boot == 0:
        return np.empty((0, coef.size))
    from stretchcap.stats import bootstrap  # SciPy: only when calibrating

    if labels is None or labels.max() < 1:
        fitted = X @ coef
        ystar = fitted[:, None] + resid[rng.integers(0, y.size, size=(y.size, n_boot))]
        return _least_squares(X, ystar).T
    members = [np.flatnonzero(labels == g) for g in range(labels.max() + 1)]

    def refit(drawn: np.ndarray) -> np.ndarray:
        rows = np.concatenate([members[int(g)] for g in drawn])
        return _least_squares(X[rows], y[rows])

    result = bootstrap(np.arange(len(members)), refit, n_resamples=n_boot, rng=rng)
    return np.asarray(result.distribution).T
