"""The calibrated model: strain read from capacitance with its band, prediction interval
and flags, the drift of its trials, and the model's file (:mod:`stretchcap.io.model_file`).
"""

from __future__ import annotations

import datetime as _dt
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from statistics import NormalDist
from typing import TYPE_CHECKING, Any

import numpy as np

from stretchcap import paper
from stretchcap._arrays import as_float_array, check_positive, like, nan_percentiles
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io import model_file as schema
from stretchcap.io.model_file import BAND_FLAGS, BRANCH_VALUES
from stretchcap.io.model_file import BRANCHES as BRANCHES  # the package's, re-exported
from stretchcap.io.model_file import SCHEMA_VERSION as SCHEMA_VERSION
from stretchcap.poisson import PoissonCurve

if TYPE_CHECKING:
    from pathlib import Path

    from stretchcap.capacitance.sets import ParameterSets

FLAG_OUTSIDE = "outside-calibrated-range"
"""Flag of a reading whose strain lies outside the strains the calibration data covered."""

FLAG_OUT_OF_RANGE = "out-of-range"
"""Flag of a reading no strain of the model gives (its strain is NaN)."""

FLAG_BAND_ONE_SAMPLE = "band-from-one-sample"
"""Flag of every reading of a model whose band rests on one sample in a direction (ν_w or
ν_t of one sample: that direction's scatter is not in the band; with both, there is no band
and its bounds are NaN, never a 95 % band of zero width)."""

FLAG_DRIFT_EXTRAPOLATED = "drift-extrapolated"
"""Flag of a reading whose trial lies beyond the calibration's trials 1 … K (its drift is
extrapolated); joined to another flag by ``;``."""

NOTE_NO_SCATTER = (
    "the model carries no residual scatter (a version-1 file, or a model not fitted to "
    "readings): no prediction interval"
)

NOTE_BAND_ONE_SAMPLE = (
    "band-from-one-sample: a direction's ratio (nu_w or nu_t) rests on one sample, so its "
    "scatter is not in the band; where both do there is no band (strain_lower/upper null)"
)
"""The note of a model flagged :data:`FLAG_BAND_ONE_SAMPLE` (``strain``, ``live``)."""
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
    """A calibrated capacitance model of one sensor design (schema version 5).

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
    band_flags : tuple of str
        What the band rests on (:data:`stretchcap.io.model_file.BAND_FLAGS`):
        :data:`FLAG_BAND_ONE_SAMPLE` when a direction's ratio rests on one sample; every
        reading carries these flags.
    trial_scatter : dict, optional
        The residuals' scatter within and between the calibration's trials (ln C [-],
        :func:`stretchcap.stats.group_scatter`): ``sigma_within``, ``sigma_between``,
        ``dof`` (of their sum of squares), ``trials`` and ``drift`` (``{"per_trial",
        "stderr", "p_value"}``: the trend of the trials' offsets, per trial in file order;
        None with fewer than 3 trials) and ``random_walk`` (schema 5, ``{"increment_variance",
        "mean_variance", "offset_variance"}``: the offsets' random-walk and white parts,
        :mod:`stretchcap.calibration.deployment`; None with fewer than 4 trials, or from an
        older file). With it, the prediction interval is that of a
        reading in a new trial; None: of the calibration's own trials (``residual_scatter``).
    recalibrate_every : int, optional
        The declared recalibration interval N [trials] (schema 4): a reading without its
        trial number is one of trials K + 1 … K + N, and its prediction interval holds the
        drift over them (:mod:`stretchcap.calibration.deployment`). None: not declared (the
        interval is that of a trial like the calibration's).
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
    band_flags: tuple[str, ...] = ()
    recalibrate_every: int | None = None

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
        object.__setattr__(self, "band_flags", tuple(self.band_flags))
        unknown = [f for f in self.band_flags if f not in BAND_FLAGS]
        if unknown:
            raise StretchcapError(
                f"band_flags: {unknown[0]!r}: expected one of {', '.join(BAND_FLAGS)}"
            )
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
        every = self.recalibrate_every
        if every is not None and (isinstance(every, bool) or int(every) != every or every < 1):
            raise StretchcapError(
                f"recalibrate_every = {every!r}: expected a whole number of trials >= 1 or None"
            )
        if every is not None:
            object.__setattr__(self, "recalibrate_every", int(every))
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
        inputs: Iterable[str | os.PathLike[str]] = (),
        command: str | None = None,
        residual_scatter: Mapping[str, Any] | None = None,
        branch: str | None = None,
        trial_scatter: Mapping[str, Any] | None = None,
        band_flags: Sequence[str] = (),
        recalibrate_every: int | None = None,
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
            band_flags=tuple(band_flags),
            recalibrate_every=recalibrate_every,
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

    def exact_strain(self, capacitance: Any, *, trial: Any = None) -> Any:
        """Strain [-] at ``capacitance`` [F] by the model itself, NaN where none gives it;
        with ``trial``, by the curve shifted by the drift to that trial (:meth:`trial_drift`)."""
        c = as_float_array(capacitance, "capacitance")
        if trial is not None:
            c = c * np.exp(-self.trial_drift(trial, np.shape(c))[0])
        return _inverse(c, self.model, self.c0, self.parameters)

    def strain(
        self, capacitance: Any, level: float = 0.95, *, trial: Any = None, band: bool = True
    ) -> StrainReading:
        """Strain read from ``capacitance`` [F], with its band and flags.

        The confidence band holds the central ``level`` share of the strains the
        parameter draws read from the same capacitance: the bootstrap draws where the model
        has them, else draws of the curves' coefficients from their covariance (seeded, so
        a reading is reproducible). A model without either gives a band of zero width. A
        model flagged :data:`FLAG_BAND_ONE_SAMPLE` without bootstrap draws (every direction
        on one sample: nothing to resample) has no band: its bounds are NaN, never a band of
        zero width that reads as certain, nor one of the frames' scatter alone.
        The prediction interval is that of :meth:`prediction_interval`. With ``trial`` (a
        number, or one per reading, on the calibration's count: :meth:`trial_drift`) the
        reading is first brought back by the drift to that trial, ``c e^{−δ}``, and flagged
        :data:`FLAG_DRIFT_EXTRAPOLATED` where the trial lies beyond the calibration's.
        With ``band=False`` the band is not computed (its bounds are NaN): it costs one
        inversion per draw and reading, the rest one per reading.
        """
        if not 0 < level < 1:
            raise StretchcapError(f"level = {level!r}: must be between 0 and 1")
        c = raw = as_float_array(capacitance, "capacitance")
        if trial is not None:
            c = raw * np.exp(-self.trial_drift(trial, np.shape(raw))[0])
        eps = self.exact_strain(c)
        if not band or (FLAG_BAND_ONE_SAMPLE in self.band_flags and not self.draws):
            lower, upper = np.full(np.shape(eps), np.nan), np.full(np.shape(eps), np.nan)
        elif self._band is not None:
            stack = self._band.strains(c)
            lower, upper = nan_percentiles(stack, [50 * (1 - level), 50 * (1 + level)])
        else:
            lower, upper = eps.copy(), eps.copy()
        p_lower, p_upper = self.prediction_interval(raw, level, eps, trial=trial)
        flags = self.flags(eps, trial)
        return StrainReading(
            like(eps, capacitance),
            like(lower, capacitance),
            like(upper, capacitance),
            str(flags) if np.ndim(capacitance) == 0 else flags,
            like(p_lower, capacitance),
            like(p_upper, capacitance),
        )

    def flags(self, strain: Any, trial: Any = None) -> np.ndarray:
        """The flags of readings at ``strain`` [-] (NaN: none read) at ``trial``:
        :data:`FLAG_OUT_OF_RANGE`, :data:`FLAG_OUTSIDE` the calibrated range,
        :data:`FLAG_DRIFT_EXTRAPOLATED` beyond the calibration's trials and the model's
        ``band_flags`` (:data:`FLAG_BAND_ONE_SAMPLE`), joined by ``;``."""
        eps = np.asarray(strain, dtype=float)
        lo, hi = self.strain_range
        flags = np.where(
            np.isnan(eps), FLAG_OUT_OF_RANGE, np.where((eps < lo) | (eps > hi), FLAG_OUTSIDE, "")
        )
        if trial is not None and self._drift is not None:
            n = np.broadcast_to(as_float_array(trial, "trial"), np.shape(eps))
            beyond = (n < 1) | (n > self._drift[1])
            tail = np.where(beyond, np.where(flags == "", "", ";") + FLAG_DRIFT_EXTRAPOLATED, "")
            flags = np.strings.add(flags, tail)
        for flag in self.band_flags:
            flags = np.strings.add(flags, np.where(flags == "", flag, ";" + flag))
        return flags

    def prediction_interval(
        self, capacitance: Any, level: float = 0.95, strain: Any = None, *, trial: Any = None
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

        Without ``trial``, a model with a declared ``recalibrate_every`` N and trial scatter
        reads c as one of trials K + 1 … K + N: the bounds are the mixture of those trials'
        drifts at the probabilities that the parametric bootstrap calibrates to cover
        ``level`` (:mod:`stretchcap.calibration.deployment`); a file before schema 5 (no
        random walk): its central ``level``, each trial's normal widened by its t quantile.

        With ``trial``, c is first brought back by the drift to that trial, c e^{−δ}, and
        σ² is that reading's about its trial's level plus the trend's error there, σ₀² + v
        (:meth:`trial_drift`; σ₀² = σ_w² + τ_u² with the offsets' random walk, Eq D1 of
        :mod:`stretchcap.calibration.deployment`), and the bounds are that normal's
        quantiles at the bootstrap's calibrated probabilities for the trial; a file before
        schema 5: Student's t with Satterthwaite's degrees of freedom
        (σ₀² + v)²/(σ₀⁴/ν + v²/(K − 2)).

        Parameters
        ----------
        capacitance : array_like
            Readings [F].
        level : float
            Coverage of the interval (0 < level < 1).
        strain : array_like, optional
            The strains read from ``capacitance`` [-] (at ``trial``), when already computed.
        trial : float or array_like, optional
            The readings' trial on the calibration's count (:meth:`trial_drift`).
        """
        c = as_float_array(capacitance, "capacitance")
        if self.residual_scatter is None and self.trial_scatter is None:
            nan = np.full(np.shape(c), np.nan)
            return nan, nan.copy()
        sigma, dof = self.scatter_of_a_reading
        if trial is None and self._deployed:
            return self._deployed_interval(c, level, strain)
        var, nu = np.full(np.shape(c), sigma**2), np.asarray(dof)
        z_lo = z_hi = None
        if trial is not None and self._drift is not None:
            shift, base, v, nu_v = self._drift_terms(trial, np.shape(c))
            c, var = c * np.exp(-shift), base + v
            with np.errstate(invalid="ignore", divide="ignore"):  # 0/0 where σ = v = 0
                ratio = var**2 / (base**2 / dof + v**2 / nu_v)
            nu = np.where(v > 0, ratio, dof)
            z_lo, z_hi = self._trial_quantiles(trial, np.shape(c), level)
        eps = self.exact_strain(c) if strain is None else np.asarray(strain, float)
        if self._band is not None:
            with np.errstate(invalid="ignore", divide="ignore"):
                ln_c = np.log(self._band.predict(eps))  # NaN where no strain was read
            var = var + np.var(ln_c, axis=0, ddof=1)
        if z_lo is None or z_hi is None:
            h = _t_quantile(nu, 0.5 * (1 + level)) * np.sqrt(var)
            z_lo, z_hi = -h, h
        else:
            z_lo, z_hi = z_lo * np.sqrt(var), z_hi * np.sqrt(var)
        a = _inverse(c * np.exp(-z_hi), self.model, self.c0, self.parameters)
        b = _inverse(c * np.exp(-z_lo), self.model, self.c0, self.parameters)
        unread = np.isnan(eps)
        return np.where(unread, np.nan, np.fmin(a, b)), np.where(unread, np.nan, np.fmax(a, b))

    @property
    def _deployed(self) -> bool:
        return self.recalibrate_every is not None and self.trial_scatter is not None

    def _deployed_interval(
        self, c: np.ndarray, level: float, strain: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """The interval of a reading at an unknown trial K + 1 … K + N (:meth:`prediction_interval`)."""
        from stretchcap.calibration import deployment

        ts = self.trial_scatter
        assert ts is not None and self.recalibrate_every is not None
        means, base_n, v, nu_v = deployment.drift_components(ts, self.recalibrate_every)
        eps = self.exact_strain(c) if strain is None else np.asarray(strain, float)
        base = np.full(np.shape(c), base_n[0])
        if self._band is not None:
            with np.errstate(invalid="ignore", divide="ignore"):
                ln_c = np.log(self._band.predict(eps))
            base = base + np.var(ln_c, axis=0, ddof=1)
        var = np.ravel(base)[:, None] + v
        shape = np.shape(c)
        if ts.get("random_walk") is None:  # a file before schema 5: Satterthwaite's t
            scale = deployment.t_scale(var, base, v, float(ts["dof"]), nu_v, level, _t_quantile)
            q_lo, q_hi = deployment.mixture_bounds(means, var, scale, level)
        else:  # the plug-in mixture at the bootstrap's calibrated probabilities
            k = int(ts["trials"])
            trials = np.arange(k + 1, k + self.recalibrate_every + 1, dtype=float)
            tails = deployment.calibrated_levels(ts, trials, level, pooled=True)
            q_lo, q_hi = deployment.mixture_bounds(means, var, 1.0, level, tails)
        q_lo, q_hi = q_lo.reshape(shape), q_hi.reshape(shape)
        a = _inverse(c * np.exp(-q_hi), self.model, self.c0, self.parameters)
        b = _inverse(c * np.exp(-q_lo), self.model, self.c0, self.parameters)
        unread = np.isnan(eps)
        return np.where(unread, np.nan, np.fmin(a, b)), np.where(unread, np.nan, np.fmax(a, b))

    def _trial_quantiles(
        self, trial: Any, shape: tuple[int, ...], level: float
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(lower, upper) standard normal quantiles of a reading's interval at ``trial``
        (broadcast to ``shape``): at the bootstrap's calibrated probabilities
        (:func:`~stretchcap.calibration.deployment.calibrated_levels`); None without the
        offsets' random walk (a file before schema 5: Satterthwaite's t)."""
        from stretchcap.calibration import deployment

        ts = self.trial_scatter
        if ts is None or ts.get("random_walk") is None:
            return None, None
        n = _trials(trial, shape)
        flat, inverse = np.unique(n, return_inverse=True)
        tails = deployment.calibrated_levels(ts, flat, level, pooled=False)
        inv = NormalDist().inv_cdf
        z = np.array([[inv(min(max(p, 1e-15), 1 - 1e-15)) for p in row] for row in tails])
        return z[inverse, 0].reshape(n.shape), z[inverse, 1].reshape(n.shape)

    def _drift_terms(self, trial: Any, shape: tuple[int, ...]) -> tuple[np.ndarray, ...]:
        """:func:`~stretchcap.calibration.deployment.drift_terms` of ``trial`` broadcast to
        ``shape`` (each of the shape)."""
        from stretchcap.calibration import deployment

        n = _trials(trial, shape)
        assert self.trial_scatter is not None
        flat, inverse = np.unique(n, return_inverse=True)
        terms = deployment.drift_terms(self.trial_scatter, flat)
        return tuple(t[inverse].reshape(n.shape) for t in terms)

    def trial_drift(self, trial: Any, shape: tuple[int, ...] = ()) -> tuple[Any, Any]:
        r"""(δ, v): the shift of ln C and its variance [-] at trial ``trial``, by the drift.

        Trials count as the calibration's did: its K trials are 1 … K in the order their
        labels first appear in its data (:func:`calibrate`'s ``groups``; a branch's model:
        among the readings of that branch), so that K + 1 is the next trial. With the drift
        b per trial of ``trial_scatter`` (the least-squares slope of the trials' mean
        offsets), δ = b (N − N̄) with N̄ = (K + 1)/2, the calibration's mean trial: the
        trend's prediction at N. v is the variance of its error there, Eq D2 of
        :mod:`stretchcap.calibration.deployment` (the slope's white part and the random walk
        of the trials' offsets, growing with the trials since the calibration); a model
        file before schema 5, without the walk: v = (N − N̄)² s_b². Applied whether or not
        the drift is significant (docs/model-file.md). Both 0 where the model has no drift
        (fewer than 3 trials, or no ``trial_scatter``). ``trial`` may be an array,
        broadcast to ``shape``.
        """
        n = _trials(trial, shape)
        if self._drift is None:
            return np.zeros(n.shape), np.zeros(n.shape)
        shift, _, v, _ = self._drift_terms(n, n.shape)
        return shift, v

    @property
    def _drift(self) -> tuple[tuple[float, float], int] | None:
        """((drift per trial, its standard error), trials K), or None without a drift."""
        ts = self.trial_scatter
        if ts is None or ts["drift"] is None:
            return None
        return (ts["drift"]["per_trial"], ts["drift"]["stderr"]), int(ts["trials"])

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

    def drift_note(self, trial: float | None = None) -> str | None:
        """A note when the calibration's trials drift (p < :data:`paper.DRIFT_P_VALUE`);
        with ``trial``, what reading at that trial does (always)."""
        ts = self.trial_scatter
        drift = None if ts is None else ts["drift"]
        if trial is not None:
            if ts is None or drift is None:
                return "the model carries no drift of its trials: the trial changes nothing"
            k, (shift, v) = ts["trials"], self.trial_drift(trial)
            return (
                f"read at trial {trial:g} of the calibration's 1 … {k}: ln C shifted by "
                f"{100 * float(shift):+.3g} % (drift {100 * drift['per_trial']:+.3g} ± "
                f"{100 * drift['stderr']:.2g} % per trial, p = {drift['p_value']:.2g}); the "
                f"prediction interval adds its extrapolation u = {100 * float(np.sqrt(v)):.2g} %"
                + ("; extrapolated beyond the calibration's trials" * (not 1 <= trial <= k))
            )
        if ts is None or drift is None or not drift["p_value"] < paper.DRIFT_P_VALUE:
            return None
        every = self.recalibrate_every
        holds = (
            "holds for trials like the calibration's, not for a sensor that keeps drifting "
            "(recalibrate it, and declare how often: --recalibrate-every)"
            if every is None
            else f"without a trial number holds the drift over the {every} trials after the "
            f"calibration (recalibrated every {every})"
        )
        return (
            f"the calibration trials drift: ln C moves {100 * drift['per_trial']:+.3g} % per "
            f"trial (± {100 * drift['stderr']:.2g} %, p = {drift['p_value']:.2g}, over "
            f"{ts['trials']} trials in file order); the prediction interval {holds}"
        )

    @cached_property
    def _band(self) -> ParameterSets | None:
        """The draws behind the band, built once for every reading (None: no draws)."""
        if not self._band_parameters:
            return None
        from stretchcap.capacitance.sets import ParameterSets

        return ParameterSets(self.model, [{"c0": c0, **p} for c0, p in self._band_parameters])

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

    def __getstate__(self) -> dict[str, Any]:
        """The fields, for a pickle: the draws built for reading (``_band``,
        ``_band_parameters``) are built again where the model is read."""
        return {k: v for k, v in self.__dict__.items() if k not in ("_band", "_band_parameters")}

    # the file (its schema: stretchcap.io.model_file) --------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The model as the JSON object of schema version 5 (field units: pF, mm)."""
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
            "band_flags": self.band_flags,
            "recalibrate_every": self.recalibrate_every,
            "branches": None
            if self.branches is None
            else {k: m._record() for k, m in self.branches.items()},
        }

    def to_json(self, path: str | os.PathLike[str]) -> Path:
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
    def from_json(cls, path: str | os.PathLike[str]) -> CalibratedModel:
        """Read a model file, validating its schema (docs/model-file.md)."""
        return cls.from_dict(schema.read_model_file(path), str(path))


def _trials(trial: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``trial`` as floats broadcast to ``shape``, refused unless finite."""
    n = as_float_array(trial, "trial")
    if not np.all(np.isfinite(n)):
        raise StretchcapError(f"trial = {trial!r}: expected a finite trial number")
    return np.broadcast_to(n, np.broadcast_shapes(np.shape(n), shape))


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


def _t_quantile(dof: Any, p: float) -> Any:
    r"""Quantile ``p`` of Student's t with ``dof`` degrees of freedom.

    For ``dof`` ≥ 10 the Cornish–Fisher expansion about the normal quantile z
    (Abramowitz & Stegun 26.7.5, terms to ν⁻⁴; relative error < 1e-5 at p = 0.975 and
    ν ≥ 10, tested against SciPy) keeps SciPy off the path of reading strain from a model
    file; below that, SciPy's exact inverse. ``dof`` may be an array (the quantiles are
    then one; a float for a number).
    """
    if np.ndim(dof):
        dof = np.asarray(dof, float)
    if np.any(dof < 10):
        from scipy.special import stdtrit

        return stdtrit(dof, p) if np.ndim(dof) else float(stdtrit(dof, p))
    from statistics import NormalDist

    z = NormalDist().inv_cdf(p)
    g1 = (z**3 + z) / 4
    g2 = (5 * z**5 + 16 * z**3 + 3 * z) / 96
    g3 = (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / 384
    g4 = (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / 92160
    q = z + g1 / dof + g2 / dof**2 + g3 / dof**3 + g4 / dof**4
    return q if np.ndim(q) else float(q)


# the classes' public home (API pages, pickles, reprs): the package, as before it was one
CalibratedModel.__module__ = StrainReading.__module__ = "stretchcap.calibration"
