"""From a campaign folder to the paper's results: ratios, model comparison, predictions.

:func:`analyze` runs the pipeline of DESIGN.md on a campaign described by
``experiment.toml`` (see ``docs/manifest.md``):

per sample (:func:`process_sample`, in a process pool or on a Dask cluster)
    read the three instruments' files, put them on one time base (:mod:`stretchcap.sync`),
    correct the capacitance (series RC from the dissipation factor, then the tabs,
    :mod:`stretchcap.measurement`), gauge the width or thickness on every frame
    (:mod:`stretchcap.imaging`) and turn it into ν(ε) in Hencky (Eq 3) and Cauchy (Eq 2) form;

per design (:func:`summarize_design`)
    mean ± std of ν over the samples on a common strain grid, linear fits of ν with their
    standard errors, the incompressibility sum ν_w + ν_t, the linear fit of the measured C
    to 100 % with its 95 % band extrapolated to the largest strain (the paper's Figure 2a),
    every model of the paper evaluated against that fit with its errors at the largest
    strain in capacitance and in the strain it would report, the gauge factor, and a
    bootstrap over samples for 95 % bands;

per prediction-only design
    the standard design's ratios; with the transition-area correction where the transitions
    take more than 10 % of the stretchable length; and with ν extrapolated to the design's
    dielectric thickness by the rule of mixtures over layer volume fractions, interpolated
    between the measured thicknesses (the paper's Figure 3).

Numbers that are ours (the paper does not give them) are the fields of
:class:`AnalysisSettings`, each documented there.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from stretchcap import __version__, capacitance, paper
from stretchcap._hashing import file_sha256
from stretchcap._output import jsonable
from stretchcap.errors import StretchcapError
from stretchcap.geometry import SensorGeometry
from stretchcap.pipeline.outputs import atomic_folder
from stretchcap.poisson import PoissonCurve, average_samples, cauchy, hencky

__all__ = [
    "SCHEMA_VERSION",
    "AnalysisSettings",
    "SampleResult",
    "CampaignResult",
    "process_sample",
    "summarize_design",
    "analyze",
    "rule_of_mixtures",
]

SCHEMA_VERSION = 1
"""Version of the ``results.json`` schema (``docs/results.md``)."""

_VIEW_DIRECTION = {"width": "w", "thickness": "t"}


@dataclass(frozen=True)
class AnalysisSettings:
    """Settings of the analysis. The paper's choices are marked; the rest are ours.

    Attributes
    ----------
    fit_range : (float, float)
        Strain range of the linear fit of the measured C (the paper: 0–100 %).
    constant_nu_strain : float
        Strain whose ν the constant-ν models use (the paper: 5 %).
    min_nu_strain : float
        Frames below this strain give no ν (ours: 2.5 %; ν is 0/0 at rest and the gauge's
        noise dominates below it).
    grid_step : float
        Step of the common strain grid of the sample means (ours: 5 %, the paper's frame step).
    width_roi_mm : float
        Length of the region the width is averaged over (the paper: 40–45 mm).
    thickness_roi_mm : float
        Length of the tracked region in side views (ours: 2 mm, a quarter of the virtual
        lab's 8 mm view, so that the material stays in view from one frame to the next).
    transition_threshold : float
        Share of the stretchable length above which the transition correction is applied
        (the paper: "more than 10 %").
    transition_factor : float
        Transition strain over gauge strain (the paper: 0.5).
    incompressible_sum : float or None
        K of ``empirical-incompressible``; None takes the design's measured mean ν_w + ν_t,
        or the paper's 0.94 where it has only one direction.
    rest_strain : float
        Readings below this strain count as "at rest" for C_total(0) and the reference
        dimension (ours: 0.2 %).
    bootstrap : int
        Bootstrap resamples over samples for the 95 % bands (ours: 200).
    seed : int
        Seed of the bootstrap.
    rc_correction : bool
        Correct Cp with the series RC model, C_s = C_p (1 + D²) where D is logged or its Rp
        equivalent where Rp is.
    lcr_frequency_hz : float
        Excitation frequency of Cp-Rp logs, for the Rp form of the correction (the paper:
        400 Hz).
    """

    fit_range: tuple[float, float] = paper.FIT_RANGE
    constant_nu_strain: float = paper.CONSTANT_NU_STRAIN
    min_nu_strain: float = paper.MIN_NU_STRAIN
    grid_step: float = paper.GRID_STEP
    width_roi_mm: float = paper.WIDTH_ROI * 1e3
    thickness_roi_mm: float = paper.THICKNESS_ROI * 1e3
    transition_threshold: float = paper.TRANSITION_THRESHOLD
    transition_factor: float = paper.TRANSITION_FACTOR
    incompressible_sum: float | None = None
    rest_strain: float = paper.REST_STRAIN
    bootstrap: int = paper.BOOTSTRAP_DRAWS
    seed: int = paper.SEED
    rc_correction: bool = True
    lcr_frequency_hz: float = paper.LCR_FREQUENCY

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# ---------------------------------------------------------------------------------------------
# per sample


@dataclass
class SampleResult:
    """What one sample gives: per-frame ratios and the corrected capacitance, or why not."""

    id: str
    design: str
    view: str
    frames: pd.DataFrame | None = None
    capacitance: pd.DataFrame | None = None
    offset_s: float = float("nan")
    offset_std_s: float = float("nan")
    max_strain: float = float("nan")
    notes: list[str] = field(default_factory=list)
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None

    @cached_property
    def arrays(self) -> dict[str, np.ndarray]:
        """The columns the design statistics use, as arrays (finite ν only), computed once."""
        out: dict[str, np.ndarray] = {}
        if self.frames is not None:
            strain = self.frames["strain"].to_numpy(float)
            for column in ("nu_hencky", "nu_cauchy"):
                nu = self.frames[column].to_numpy(float)
                ok = np.isfinite(nu)
                out[column] = np.stack([strain[ok], nu[ok]])
        if self.capacitance is not None:
            out["capacitance"] = np.stack(
                [
                    self.capacitance["strain"].to_numpy(float),
                    self.capacitance["c_active_pf"].to_numpy(float) * 1e-12,
                ]
            )
        return out


def _design_geometry(design: Any) -> SensorGeometry:
    return SensorGeometry(
        design.length,
        design.width,
        design.thickness,
        design.eps_r,
        design.tab_length,
        design.transition_length,
        design.electrode_thickness,
    )


def _loading(strain: np.ndarray) -> np.ndarray:
    """Mask of the loading part of a record: from the start to the peak strain."""
    finite = np.isfinite(strain)
    if not finite.any():
        return finite
    peak = int(np.nanargmax(np.where(finite, strain, -np.inf)))
    mask = finite.copy()
    mask[peak + 1 :] = False
    return mask


def process_sample(sample: Any, design: Any, settings: AnalysisSettings) -> SampleResult:
    """Analyze one sample; a bad sample comes back with ``error`` set, never raises."""
    result = SampleResult(sample.id, sample.design, sample.view)
    try:
        _process(sample, design, settings, result)
    except (StretchcapError, OSError) as exc:
        result.error = str(exc)
    return result


def _process(sample: Any, design: Any, settings: AnalysisSettings, result: SampleResult) -> None:
    import warnings

    from stretchcap import io, measurement, sync

    with warnings.catch_warnings(record=True) as caught:  # a reader's warnings (assumed
        warnings.simplefilter("always")  # units, say) go into the sample's notes
        tensile, _ = io.read_bluehill(sample.tensile)
        lcr, lcr_meta = io.read_e4980(sample.lcr)
    result.notes.extend(str(w.message) for w in caught)
    frame_times = None
    if sample.frames is not None and sample.frame_times is not None and design.measure_poisson:
        frame_times, _ = io.read_frame_times(sample.frame_times)
    synced = sync.align(
        tensile, lcr, frame_times, l0_m=sample.l0, clock_offset_s=sample.clock_offset_s
    )
    result.offset_s, result.offset_std_s = synced.offset_s, synced.offset_std_s

    # capacitance: series RC correction, then the stationary tabs
    rec = synced.lcr
    assert rec is not None  # align() was given the LCR record
    strain = rec["strain"].to_numpy(float)
    load = _loading(strain)
    if load.sum() < 10:
        raise StretchcapError(f"sample {sample.id}: fewer than 10 LCR readings while loading")
    cp = rec["capacitance_f"].to_numpy(float)
    c_series = _series_capacitance(rec, lcr_meta.get("function", "CPD"), settings, result)
    rest = load & (strain < settings.rest_strain) & np.isfinite(c_series)
    if not rest.any():
        raise StretchcapError(
            f"sample {sample.id}: no LCR reading at rest (strain < {settings.rest_strain:g})"
        )
    geo = _design_geometry(design)
    c_active = measurement.subtract_tabs(
        c_series, geo.tab_area, geo.active_area, c_total_at_rest=float(np.median(c_series[rest]))
    )
    keep = load & np.isfinite(c_active)
    result.capacitance = pd.DataFrame(
        {
            "time_s": rec["time_s"].to_numpy(float)[keep],
            "strain": strain[keep],
            "c_raw_pf": cp[keep] * 1e12,
            "c_active_pf": np.asarray(c_active)[keep] * 1e12,
        }
    )
    result.max_strain = float(np.max(strain[keep]))

    if frame_times is not None and synced.frames is not None:
        result.frames = _frame_ratios(sample, synced.frames, settings, result)


def _series_capacitance(
    rec: pd.DataFrame, function: str, settings: AnalysisSettings, result: SampleResult
) -> np.ndarray:
    """The series-model capacitance of the LCR readings (the electrode-resistance artifact
    corrected): Cs = Cp (1 + D²) for Cp-D logs, the Rp equivalent for Cp-Rp logs at the
    excitation frequency, Cs as read for series-mode logs; a note where it cannot be done."""
    from stretchcap import measurement

    c = rec["capacitance_f"].to_numpy(float)
    function = function.upper()
    if not settings.rc_correction or function.startswith("CS"):
        return c
    if "dissipation" in rec:
        return np.asarray(measurement.series_capacitance(c, rec["dissipation"].to_numpy(float)))
    if "resistance_ohm" in rec and function == "CPRP":
        rp = rec["resistance_ohm"].to_numpy(float)
        return np.asarray(measurement.series_capacitance_from_rp(c, rp, settings.lcr_frequency_hz))
    result.notes.append(f"{function} log without D or Rp: Cp used without the RC correction")
    return c


def _frame_ratios(
    sample: Any, frames: pd.DataFrame, settings: AnalysisSettings, result: SampleResult
) -> pd.DataFrame:
    from stretchcap import imaging

    if sample.px_per_mm is None:
        raise StretchcapError(f"sample {sample.id}: no px_per_mm (sample or [camera])")
    strain = frames["strain"].to_numpy(float)
    load = _loading(strain)
    frames = frames[load]
    strain = strain[load]
    paths = [Path(sample.frames) / str(name) for name in frames["frame"]]
    roi = settings.width_roi_mm if sample.view == "width" else settings.thickness_roi_mm
    gauged = imaging.measure_frames(
        paths,
        kind=sample.view,
        px_per_mm=sample.px_per_mm,
        roi_mm=roi,
        workers=1,
        stretches=1.0 + strain if sample.view == "thickness" else None,
    )
    value = gauged[f"{sample.view}_mm"].to_numpy(float)
    flags = gauged["flags"].fillna("").astype(str).to_numpy()
    serious = np.array(
        [bool(set(filter(None, f.split(";"))) - imaging.INFORMATIONAL_FLAGS) for f in flags]
    )
    good = ~serious & np.isfinite(value) & np.isfinite(strain)
    if not good.any():
        raise StretchcapError(
            f"sample {sample.id}: the gauge found no {sample.view} in any frame "
            f"(first flag: {flags[0] or 'none'})"
        )
    if (~good).any():
        result.notes.append(f"{int((~good).sum())} of {good.size} frames flagged and left out")
    at_rest = good & (np.abs(strain) < max(settings.rest_strain, 0.01))
    if not at_rest.any():
        raise StretchcapError(f"sample {sample.id}: no usable frame at rest for the reference")
    ref = float(np.median(value[at_rest]))
    lateral = value / ref - 1.0
    usable = good & (strain >= settings.min_nu_strain)
    nu_h = np.full(strain.shape, np.nan)
    nu_c = np.full(strain.shape, np.nan)
    nu_h[usable] = hencky(strain[usable], lateral[usable])
    nu_c[usable] = cauchy(strain[usable], lateral[usable])
    return pd.DataFrame(
        {
            "frame": frames["frame"].astype(str).to_numpy(),
            "strain": strain,
            "dimension_mm": value,
            "nu_hencky": nu_h,
            "nu_cauchy": nu_c,
            "flags": flags,
        }
    )


# ---------------------------------------------------------------------------------------------
# per design


def _pooled(
    results: Sequence[SampleResult], view: str, column: str
) -> tuple[np.ndarray, np.ndarray]:
    parts = [r.arrays[column] for r in results if r.view == view and column in r.arrays]
    if not parts:
        return np.empty(0), np.empty(0)
    both = np.concatenate(parts, axis=1)
    return both[0], both[1]


def _fit_nu(results: Sequence[SampleResult], view: str, definition: str) -> PoissonCurve | None:
    column = "nu_hencky" if definition == "hencky" else "nu_cauchy"
    x, y = _pooled(results, view, column)
    if x.size < 3:
        return None
    return PoissonCurve.fit(x, y, degree=1, definition=definition)  # type: ignore[arg-type]


def _pooled_capacitance(results: Sequence[SampleResult]) -> tuple[np.ndarray, np.ndarray]:
    both = np.concatenate([r.arrays["capacitance"] for r in results], axis=1)
    return both[0], both[1]


def rule_of_mixtures(
    thickness: float,
    electrode_thickness: float,
    measured: Sequence[tuple[float, float, PoissonCurve]],
) -> PoissonCurve:
    """ν(ε) of a sensor of another dielectric thickness by the rule of mixtures.

    The rule of mixtures ν = ν_1 φ_1 + ν_2 φ_2 (the paper, refs 31-33) is linear in the
    dielectric's volume fraction φ = t/(t + 2 t_e) (the layers share length and width). With
    two or more measured thicknesses, each coefficient of the ν(ε) polynomial is fitted
    linearly in φ and evaluated at the new φ: interpolation between the measured
    thicknesses, extrapolation outside them. With one, that design's curve is returned.

    Parameters
    ----------
    thickness, electrode_thickness : float
        Dielectric and electrode thickness of the design to predict [m].
    measured : sequence of (thickness, electrode_thickness, PoissonCurve)
        Designs with measured ratios.
    """
    if not measured:
        raise StretchcapError("rule_of_mixtures: no measured design to extrapolate from")
    phi = [t / (t + 2 * te) for t, te, _ in measured]
    target = thickness / (thickness + 2 * electrode_thickness)
    if len(set(np.round(phi, 6))) < 2:
        return measured[0][2]
    m = max(len(c.coefficients) for *_, c in measured)
    coefs = np.array([np.pad(c.coefficients, (0, m - len(c.coefficients))) for *_, c in measured])
    out = [np.polyval(np.polyfit(phi, coefs[:, k], 1), target) for k in range(m)]
    return PoissonCurve(tuple(float(v) for v in out), definition=measured[0][2].definition)


def _both_ratios(
    nu_w: PoissonCurve | None, nu_t: PoissonCurve | None, k: float
) -> tuple[PoissonCurve, PoissonCurve, str | None]:
    """ν_w and ν_t, the missing one (no sample of that view) from ν_w + ν_t = K (the paper's
    near incompressibility of the dielectric, Figure 2b)."""
    if nu_w is not None and nu_t is not None:
        return nu_w, nu_t, None
    known = nu_w if nu_w is not None else nu_t
    assert known is not None
    other = known.complement(k)
    if nu_w is None:
        return other, known, f"ν_w = {k:g} − ν_t: no width view"
    return known, other, f"ν_t = {k:g} − ν_w: no thickness view"


@dataclass
class DesignSummary:
    """Everything the outputs need for one design."""

    name: str
    results: dict[str, Any]
    poisson_mean: pd.DataFrame
    curves: pd.DataFrame
    model_params: dict[str, dict[str, Any]]
    c0: float
    max_strain: float
    draws: list[dict[str, Any]]


def _mean_table(design: str, results: Sequence[SampleResult], grid: np.ndarray) -> pd.DataFrame:
    rows = []
    for view, d in _VIEW_DIRECTION.items():
        for definition, column in (("hencky", "nu_hencky"), ("cauchy", "nu_cauchy")):
            series = [
                (r.frames["strain"].to_numpy(float), r.frames[column].to_numpy(float))
                for r in results
                if r.view == view and r.frames is not None
            ]
            if not series:
                continue
            df = average_samples(series, grid)
            df.insert(0, "definition", definition)
            df.insert(0, "direction", d)
            df.insert(0, "design", design)
            rows.append(df)
    cols = ["design", "direction", "definition", "strain", "mean", "std", "n"]
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame(columns=cols)


def _errors(
    max_strain: float, c_ref: float, c0: float, params: dict[str, dict[str, Any]]
) -> dict[str, dict[str, float]]:
    out = {}
    for name, p in params.items():
        p = dict(p)
        model = p.pop("model")
        err = capacitance.model_errors(max_strain, c_ref, c0, {model: p})[model]
        out[name] = {
            "capacitance_error_at_max": err["capacitance_error"],
            "strain_error_at_max": err["strain_error"],
        }
    return out


def _curve_rows(
    design: str, name: str, strain: np.ndarray, c: np.ndarray, lo: Any = None, hi: Any = None
) -> pd.DataFrame:
    nan = np.full(strain.shape, np.nan)
    return pd.DataFrame(
        {
            "design": design,
            "curve": name,
            "strain": strain,
            "capacitance_pf": np.asarray(c) * 1e12,
            "lower_pf": nan if lo is None else np.asarray(lo) * 1e12,
            "upper_pf": nan if hi is None else np.asarray(hi) * 1e12,
        }
    )


def _safe_predict(strain: np.ndarray, c0: float, params: dict[str, Any]) -> np.ndarray:
    p = dict(params)
    model = p.pop("model")
    out = np.full(strain.shape, np.nan)
    lo, hi = capacitance.strain_domain(model, **p)
    inside = (strain > lo) & (strain < hi)
    out[inside] = capacitance.predict(strain[inside], model, c0=c0, **p)
    return out


def _bootstrap(
    results: Sequence[SampleResult],
    nu_builder: Callable[[Sequence[SampleResult]], dict[str, Any] | None],
    strain: np.ndarray,
    settings: AnalysisSettings,
) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """95 % percentile band of the empirical C(ε) over samples resampled with replacement."""
    from stretchcap.measurement import linear_capacitance_fit

    rng = np.random.default_rng(settings.seed)
    curves, draws = [], []
    n = len(results)
    for _ in range(settings.bootstrap):
        pick = [results[i] for i in rng.integers(0, n, n)]
        params = nu_builder(pick)
        if params is None:
            continue
        x, y = _pooled_capacitance(pick)
        try:
            c0 = linear_capacitance_fit(x, y, settings.fit_range).c0
            curves.append(_safe_predict(strain, c0, params))
        except StretchcapError:
            continue
        draws.append({"c0": c0, **{k: v for k, v in params.items() if k != "model"}})
    if len(curves) < 10:
        nan = np.full(strain.shape, np.nan)
        return nan, nan, draws
    stack = np.vstack(curves)
    lo, hi = np.nanpercentile(stack, [2.5, 97.5], axis=0)
    return lo, hi, draws


def summarize_design(
    name: str,
    design: Any,
    results: Sequence[SampleResult],
    settings: AnalysisSettings,
    reference: dict[str, Any] | None = None,
    excluded: dict[str, str] | None = None,
) -> DesignSummary:
    """Aggregate a design's samples (see the module docstring).

    ``reference`` (from :func:`_reference`) carries, for prediction-only designs, the
    reference design's ``name``, ``nu_w`` and ``nu_t`` curves, ``thickness``, the
    ``measured`` designs' (thickness, electrode thickness, ν_w, ν_t) for the rule of
    mixtures, and its identified ``laminate`` stack (or None).
    """
    from stretchcap.measurement import linear_capacitance_fit

    x, y = _pooled_capacitance(results)
    fit = linear_capacitance_fit(x, y, settings.fit_range)
    c0 = fit.c0
    max_strain = float(np.median([r.max_strain for r in results]))
    strain = np.round(np.arange(0.0, max_strain + 1e-9, 0.01), 10)
    if strain[-1] < max_strain:
        strain = np.append(strain, max_strain)
    c_fit = np.asarray(fit.predict(strain))  # ndarray in, ndarray out
    band = fit.confidence_band(strain)
    curves = [_curve_rows(name, "measured fit", strain, c_fit, *band)]
    c_ref = float(np.asarray(fit.predict(max_strain)))

    poisson: dict[str, Any] = {}
    fits: dict[str, dict[str, PoissonCurve]] = {}
    for view, d in _VIEW_DIRECTION.items():
        key = f"nu_{d}"
        h, c = _fit_nu(results, view, "hencky"), _fit_nu(results, view, "cauchy")
        if h is not None and c is not None:
            fits[key] = {"hencky": h, "cauchy": c}
            poisson[key] = {
                "hencky": h.to_dict(),
                "cauchy": c.to_dict(),
                "at_constant_strain": float(h(settings.constant_nu_strain)),
                "n_samples": sum(1 for r in results if r.view == view and r.frames is not None),
            }
    k_default = settings.incompressible_sum
    if k_default is None:
        k_default = capacitance.DEFAULT_INCOMPRESSIBLE_SUM
    measured_nu = bool(design.measure_poisson and ("nu_w" in fits or "nu_t" in fits))
    model_params: dict[str, dict[str, Any]] = {}
    bootstrap_builder: Callable[[Sequence[SampleResult]], dict[str, Any] | None]
    if measured_nu:
        nu_w, nu_t, derived = _both_ratios(
            fits.get("nu_w", {}).get("hencky"), fits.get("nu_t", {}).get("hencky"), k_default
        )
        poisson["source"] = "measured" if derived is None else f"measured ({derived})"
        if derived is None:
            total = PoissonCurve(
                tuple(np.add(nu_w.coefficients, nu_t.coefficients)), definition="hencky"
            )
            poisson["sum"] = {"hencky": total.to_dict()}
            k = settings.incompressible_sum
            if k is None:
                k = float(np.mean(total(np.linspace(0.0, max_strain, 31))))
        else:
            k = k_default
        poisson["incompressible_sum"] = k
        for model, params in capacitance.paper_model_set(
            nu_w, nu_t, k, settings.constant_nu_strain
        ).items():
            model_params[model] = {"model": model, **params}

        def bootstrap_builder(pick: Sequence[SampleResult]) -> dict[str, Any] | None:
            w, t = _fit_nu(pick, "width", "hencky"), _fit_nu(pick, "thickness", "hencky")
            if (w is None) != (fits.get("nu_w") is None) or (t is None) != (
                fits.get("nu_t") is None
            ):
                return None  # a resample without a view the design has
            w, t, _ = _both_ratios(w, t, k_default)
            return {"model": "empirical", "nu_w": w, "nu_t": t}

        boot_name = "empirical"
    else:
        if reference is None:
            raise StretchcapError(
                f"design {name!r}: no measured ratios and no measured design to predict from"
            )
        nu_w, nu_t = reference["nu_w"], reference["nu_t"]
        poisson["source"] = f"from {reference['name']}"
        poisson["nu_w"] = {"hencky": nu_w.to_dict()}
        poisson["nu_t"] = {"hencky": nu_t.to_dict()}
        model_params["isotropic"] = {"model": "isotropic"}
        model_params["empirical (standard ν)"] = {
            "model": "empirical",
            "nu_w": nu_w,
            "nu_t": nu_t,
        }
        geo = _design_geometry(design)
        if geo.transition_fraction > settings.transition_threshold:
            model_params["empirical (transition-corrected)"] = {
                "model": "empirical",
                "nu_w": nu_w,
                "nu_t": nu_t,
                "length": design.length,
                "transition_length": design.transition_length,
                "transition_factor": settings.transition_factor,
            }
        measured = reference.get("measured", [])
        thicknesses = {round(t, 9) for t, *_ in measured}
        if len(thicknesses) >= 2 and abs(design.thickness / reference["thickness"] - 1) > 0.05:
            w_x = rule_of_mixtures(
                design.thickness,
                design.electrode_thickness,
                [(t, te, w) for t, te, w, _ in measured],
            )
            t_x = rule_of_mixtures(
                design.thickness,
                design.electrode_thickness,
                [(t, te, tt) for t, te, _, tt in measured],
            )
            poisson["thickness_extrapolated"] = {"nu_w": w_x.to_dict(), "nu_t": t_x.to_dict()}
            model_params["empirical (thickness-extrapolated ν)"] = {
                "model": "empirical",
                "nu_w": w_x,
                "nu_t": t_x,
            }
        if reference.get("laminate") is not None:
            stack, info = reference["laminate"]
            model_params["laminate"] = {
                "model": "laminate",
                "stack": stack.with_dielectric_thickness(design.thickness),
            }
            poisson["laminate_electrode"] = info
        boot_name = "empirical (standard ν)"
        boot_params = model_params[boot_name]

        def bootstrap_builder(pick: Sequence[SampleResult]) -> dict[str, Any] | None:
            return boot_params

    models_out = _errors(max_strain, c_ref, c0, model_params)
    for curve_name, params in model_params.items():
        c_model = _safe_predict(strain, c0, params)
        lo = hi = None
        if curve_name == boot_name:
            lo, hi, draws = _bootstrap(results, bootstrap_builder, strain, settings)
        curves.append(_curve_rows(name, curve_name, strain, c_model, lo, hi))
    if boot_name not in model_params:
        draws = []
    if measured_nu:  # the fits' stderr treat frames as independent; resampling samples does not
        for key in ("nu_w", "nu_t"):
            if key in fits and draws and poisson[key]["n_samples"] >= 2:
                coefs = np.array([d[key].coefficients for d in draws])
                poisson[key]["bootstrap_stderr"] = coefs.std(axis=0, ddof=1).tolist()

    grid = np.round(np.arange(settings.grid_step, max_strain + 1e-9, settings.grid_step), 10)
    summary = {
        "n_samples": len(results),
        "samples": [r.id for r in results],
        "measure_poisson": bool(design.measure_poisson),
        "c0_pf": c0 * 1e12,
        "max_strain": max_strain,
        "gauge_factor": fit.gauge_factor,
        "capacitance_fit": {
            "intercept_pf": fit.c0 * 1e12,
            "slope_pf": fit.slope * 1e12,
            "fit_range": list(settings.fit_range),
            "n_points": fit.n_points,
            "at_max_pf": c_ref * 1e12,
            "band_at_max_pf": [
                float(np.asarray(b)) * 1e12 for b in fit.confidence_band(max_strain)
            ],
        },
        "poisson": poisson,
        "models": models_out,
        "excluded": dict(excluded or {}),
        "notes": {r.id: r.notes for r in results if r.notes},
        "clock_offsets_s": {r.id: [r.offset_s, r.offset_std_s] for r in results},
    }
    if len(results) < 2:
        summary["warning"] = "fewer than 2 usable samples: no spread, no bootstrap band"
    return DesignSummary(
        name,
        summary,
        _mean_table(name, results, grid),
        pd.concat(curves, ignore_index=True),
        model_params,
        c0,
        max_strain,
        draws,
    )


# ---------------------------------------------------------------------------------------------
# campaign


@dataclass
class CampaignResult:
    """The analysis of a campaign, as written to the output folder."""

    results: dict[str, Any]
    poisson: pd.DataFrame
    poisson_mean: pd.DataFrame
    capacitance: pd.DataFrame
    models: pd.DataFrame
    summaries: dict[str, DesignSummary]
    samples: list[SampleResult]
    out: Path | None = None


def _hash_inputs(sample: Any, design: Any, settings: AnalysisSettings) -> str:
    """SHA-256 of everything a sample's result depends on: the stretchcap version, the
    settings, the sample's manifest entry, its design (geometry, tabs, transitions) and the
    bytes of every input file."""
    h = hashlib.sha256()
    h.update(__version__.encode())
    h.update(json.dumps(settings.to_dict(), sort_keys=True, default=str).encode())
    h.update(json.dumps(asdict(design), sort_keys=True, default=str).encode())
    h.update(repr((sample.id, sample.design, sample.view, sample.l0, sample.px_per_mm)).encode())
    h.update(repr(sample.clock_offset_s).encode())
    for path in _sample_files(sample):
        h.update(path.name.encode())
        h.update(file_sha256(path).encode())
    return h.hexdigest()


def _sample_files(sample: Any) -> list[Path]:
    files = [Path(sample.tensile), Path(sample.lcr)]
    if sample.frame_times is not None:
        files.append(Path(sample.frame_times))
    if sample.frames is not None and Path(sample.frames).is_dir():
        files.extend(sorted(p for p in Path(sample.frames).iterdir() if p.is_file()))
    return files


def _run_samples(
    jobs: list[tuple[Any, Any]],
    settings: AnalysisSettings,
    workers: int,
    scheduler: str | None,
    progress: bool,
) -> list[SampleResult]:
    from rich.progress import Progress

    args = [(s, d, settings) for s, d in jobs]
    results: list[SampleResult | None] = [None] * len(args)
    with Progress(disable=not progress, transient=True) as bar:
        task = bar.add_task("samples", total=len(args))
        if scheduler is not None:
            try:
                from distributed import Client
                from distributed import as_completed as dask_as_completed
            except ImportError:
                raise StretchcapError(
                    "--scheduler needs the dask extra: pip install 'stretchcap[dask]'"
                ) from None
            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise StretchcapError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
            with client:
                futures = [client.submit(process_sample, *a, pure=False) for a in args]
                index = {f.key: i for i, f in enumerate(futures)}
                for fut in dask_as_completed(futures):
                    results[index[fut.key]] = fut.result()
                    bar.advance(task)
        elif workers > 1 and len(args) > 1:
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(max_workers=workers) as pool:
                futs = {pool.submit(process_sample, *a): i for i, a in enumerate(args)}
                for fut in as_completed(futs):
                    results[futs[fut]] = fut.result()
                    bar.advance(task)
        else:
            for i, a in enumerate(args):
                results[i] = process_sample(*a)
                bar.advance(task)
    return [r for r in results if r is not None]


def _identified_stack(
    name: str, strain: np.ndarray, nu_w: np.ndarray, thickness: float, electrode: float
) -> tuple[Any, dict[str, Any]] | None:
    """The layer-stack model of the reference design, for the prediction-only ones.

    The standard stack of :mod:`stretchcap.laminate` with the reference design's layer
    thicknesses, the electrodes' ν and strain stiffening (hyperfoam ν and α) identified from
    its measured mean ν_w(ε). A design then takes its own dielectric thickness.
    """
    from stretchcap import laminate

    if strain.size < 3:
        return None
    base = laminate.standard_stack(thickness, electrode)
    try:
        fitted, ident = laminate.identify_electrode(strain, nu_w, base, params=("poisson", "alpha"))
    except StretchcapError:
        return None
    info = {
        "parameters": ident.parameters,
        "stderr": ident.stderr,
        "rms_error": ident.rms_error,
        "identified_on": name,
    }
    return fitted, info


def _reference(campaign: Any, summaries: dict[str, DesignSummary]) -> dict[str, Any] | None:
    measured = [
        (campaign.designs[n].thickness, campaign.designs[n].electrode_thickness, s)
        for n, s in summaries.items()
        if s.results["poisson"].get("source") == "measured"
    ]
    if not measured:
        return None
    name = "standard" if "standard" in summaries else next(iter(summaries))
    if (
        summaries.get(name) is None
        or summaries[name].results["poisson"].get("source") != "measured"
    ):
        name = next(
            n for n, s in summaries.items() if s.results["poisson"].get("source") == "measured"
        )
    std = summaries[name]
    mean = std.poisson_mean
    mean = mean[(mean.direction == "w") & (mean.definition == "hencky") & mean["mean"].notna()]
    thickness = campaign.designs[name].thickness
    electrode = campaign.designs[name].electrode_thickness
    return {
        "name": name,
        "laminate": _identified_stack(
            name, mean["strain"].to_numpy(float), mean["mean"].to_numpy(float), thickness, electrode
        ),
        "thickness": thickness,
        "electrode_thickness": electrode,
        "nu_w": std.model_params["empirical"]["nu_w"],
        "nu_t": std.model_params["empirical"]["nu_t"],
        "measured": [
            (t, te, s.model_params["empirical"]["nu_w"], s.model_params["empirical"]["nu_t"])
            for t, te, s in measured
        ],
    }


_NOT_YET = object()


def analyze(
    experiment: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    force: bool = False,
    progress: bool = False,
    settings: AnalysisSettings | None = None,
) -> CampaignResult:
    """Analyze a campaign and, with ``out``, write its results there.

    Parameters
    ----------
    experiment : path-like
        ``experiment.toml`` or the folder that holds it.
    out : path-like, optional
        Output folder; written to a temporary folder beside it and moved into place, so an
        interrupted run leaves nothing half-written. An existing folder is replaced only
        with ``force``; per-sample results in its ``cache/`` whose inputs are unchanged
        (SHA-256 of every input file and the settings) are reused.
    workers : int
        Processes for the samples (1: in this process).
    scheduler : str, optional
        Address of a Dask distributed scheduler to run the samples on instead.
    force : bool
        Replace an existing output folder.
    progress : bool
        Rich progress bar on stderr.
    settings : AnalysisSettings, optional

    Raises
    ------
    StretchcapError
        A manifest that cannot be read, an output folder that exists without ``force``, or
        nothing usable left (every sample failed).
    """
    from stretchcap.io import read_manifest

    settings = settings or AnalysisSettings()
    if workers < 1:
        raise StretchcapError(f"--workers {workers}: must be at least 1")
    out_path = None if out is None else Path(out)
    if out_path is not None and out_path.exists() and not force:
        raise StretchcapError(f"{out_path}: exists; use --force to replace it")
    campaign, meta = read_manifest(experiment)

    cache_dir = None if out_path is None else out_path / "cache"
    jobs, hashes, cached = [], {}, {}
    for s in campaign.samples:
        hashes[s.id] = _hash_inputs(s, campaign.designs[s.design], settings)
        entry = None if cache_dir is None else cache_dir / f"{hashes[s.id]}.pkl"
        if entry is not None and entry.is_file():
            try:
                cached[s.id] = pickle.loads(entry.read_bytes())
                continue
            except (pickle.UnpicklingError, EOFError, AttributeError, ValueError):
                pass
        jobs.append((s, campaign.designs[s.design]))
    fresh = _run_samples(jobs, settings, workers, scheduler, progress)
    by_id = {**cached, **{r.id: r for r in fresh}}
    samples = [by_id[s.id] for s in campaign.samples]

    excluded = {r.id: r.error for r in samples if not r.ok}
    usable = [r for r in samples if r.ok]
    if not usable:
        reasons = "; ".join(f"{k}: {v}" for k, v in excluded.items())
        raise StretchcapError(f"no usable sample in {campaign.root}: {reasons}")

    summaries: dict[str, DesignSummary] = {}
    order = sorted(campaign.designs, key=lambda n: not campaign.designs[n].measure_poisson)
    design_errors: dict[str, str] = {}
    reference: Any = _NOT_YET
    for name in order:
        design = campaign.designs[name]
        rs = [r for r in usable if r.design == name]
        ex = {r.id: r.error for r in samples if r.design == name and not r.ok}
        if not rs:
            if ex:
                design_errors[name] = "every sample was left out"
            continue
        if not design.measure_poisson and reference is _NOT_YET:
            reference = _reference(campaign, summaries)  # once, after every measured design
        try:
            summaries[name] = summarize_design(
                name, design, rs, settings, None if design.measure_poisson else reference, ex
            )
        except StretchcapError as exc:
            design_errors[name] = str(exc)
    if not summaries:
        raise StretchcapError(f"no design could be analyzed: {design_errors}")

    result = _collect(campaign, meta, settings, samples, summaries, excluded, design_errors, hashes)
    if out_path is not None:
        _write(result, out_path, campaign, hashes, by_id, force)
    return result


def _collect(
    campaign: Any,
    meta: dict[str, Any],
    settings: AnalysisSettings,
    samples: list[SampleResult],
    summaries: dict[str, DesignSummary],
    excluded: dict[str, str | None],
    design_errors: dict[str, str],
    hashes: dict[str, str],
) -> CampaignResult:
    poisson_rows, cap_rows = [], []
    for r in samples:
        if not r.ok:
            continue
        if r.frames is not None:
            df = r.frames.copy()
            df.insert(0, "direction", _VIEW_DIRECTION[r.view])
            df.insert(0, "sample", r.id)
            df.insert(0, "design", r.design)
            poisson_rows.append(df)
        assert r.capacitance is not None  # every sample that is ok has its capacitance
        df = r.capacitance.copy()
        df.insert(0, "sample", r.id)
        df.insert(0, "design", r.design)
        cap_rows.append(df)
    cols_p = ["design", "sample", "direction", "frame", "strain", "nu_hencky", "nu_cauchy",
              "dimension_mm", "flags"]  # fmt: skip
    poisson = (
        pd.concat(poisson_rows, ignore_index=True)[cols_p]
        if poisson_rows
        else pd.DataFrame(columns=cols_p)
    )
    cap = pd.concat(cap_rows, ignore_index=True)
    results = {
        "schema_version": SCHEMA_VERSION,
        "stretchcap_version": __version__,
        "campaign": campaign.name,
        "experiment": str(campaign.root),
        "settings": settings.to_dict(),
        "designs": {n: s.results for n, s in summaries.items()},
        "excluded_samples": {k: v for k, v in excluded.items()},
        "design_errors": design_errors,
        "input_hashes": hashes,
    }
    return CampaignResult(
        results,
        poisson,
        pd.concat([s.poisson_mean for s in summaries.values()], ignore_index=True),
        cap,
        pd.concat([s.curves for s in summaries.values()], ignore_index=True),
        summaries,
        samples,
    )


def _write(
    result: CampaignResult,
    out: Path,
    campaign: Any,
    hashes: dict[str, str],
    by_id: dict[str, SampleResult],
    force: bool,
) -> None:
    from stretchcap import report

    out = out.resolve()
    with atomic_folder(out, replace=force) as tmp:
        (tmp / "cache").mkdir()
        for sid, h in hashes.items():
            (tmp / "cache" / f"{h}.pkl").write_bytes(pickle.dumps(by_id[sid]))
        (tmp / "results.json").write_text(json.dumps(jsonable(result.results), indent=2))
        result.poisson.to_csv(tmp / "poisson.csv", index=False)
        result.poisson_mean.to_csv(tmp / "poisson_mean.csv", index=False)
        result.capacitance.to_csv(tmp / "capacitance.csv", index=False)
        result.models.to_csv(tmp / "models.csv", index=False)
        _write_models(result, campaign, tmp)
        figures = report.write_figures(
            tmp / "figures",
            result.results,
            result.poisson,
            result.poisson_mean,
            result.capacitance,
            result.models,
        )
        report.write_report(
            tmp / "report.html",
            result.results,
            result.poisson,
            result.poisson_mean,
            result.capacitance,
            result.models,
            figures,
        )
    result.out = out


def _write_models(result: CampaignResult, campaign: Any, folder: Path) -> None:
    from stretchcap.export import CalibratedModel

    for name, s in result.summaries.items():
        params = s.model_params.get("empirical") or s.model_params.get("empirical (standard ν)")
        if params is None:
            continue
        p = {k: v for k, v in params.items() if k != "model"}
        design = campaign.designs[name]
        geo = _design_geometry(design)
        inputs = [  # the logs behind the fit; results.json hashes every input, frames too
            path
            for sample in campaign.samples
            if sample.id in s.results["samples"]
            for path in (sample.tensile, sample.lcr)
        ]
        model = CalibratedModel.from_fit(
            name,
            params["model"],
            s.c0,
            p,
            (0.0, s.max_strain),
            geometry={
                "length": geo.length,
                "width": geo.width,
                "thickness": geo.thickness,
                "eps_r": geo.eps_r,
                "tab_length": geo.tab_length,
                "transition_length": geo.transition_length,
                "electrode_thickness": geo.electrode_thickness,
            },
            draws=s.draws or None,
            inputs=inputs,
        )
        model.to_json(folder / f"model-{name}.json")


def iter_design_table(result: CampaignResult) -> Iterable[dict[str, Any]]:
    """Rows of the per-design summary the CLI prints."""
    from stretchcap.report import fit_text

    for name, d in result.results["designs"].items():
        p = d["poisson"]
        yield {
            "design": name,
            "n": d["n_samples"],
            "nu_w": fit_text(p.get("nu_w", {}).get("hencky"), with_stderr=False),
            "nu_t": fit_text(p.get("nu_t", {}).get("hencky"), with_stderr=False),
            "source": p.get("source", ""),
            "gauge_factor": d["gauge_factor"],
            "max_strain": d["max_strain"],
            "models": d["models"],
        }


def truth_check(
    result: CampaignResult, campaign_folder: str | os.PathLike, design: str = "standard"
) -> dict[str, float]:
    """Compare a design's predictions at its largest strain with a virtual campaign's truth.

    Reads ``truth/<sample>.csv`` of a campaign written by :mod:`stretchcap.simulate` (the
    analysis itself never does): the mean over the design's samples of the true active
    capacitance at the largest strain, against the empirical and isotropic models with the
    analysis' C0 and ratios. Returns the relative errors.
    """
    s = result.summaries[design]
    root = Path(campaign_folder)
    strain = s.max_strain
    true_c = []
    for sid in s.results["samples"]:
        t = pd.read_csv(root / "truth" / f"{sid}.csv")
        t = t[(t["kind"] == "lcr") & np.isfinite(t["nominal_strain"])]
        t = t.sort_values("nominal_strain")  # the virtual test only loads
        true_c.append(np.interp(strain, t["nominal_strain"], t["capacitance_pf"]))
    truth = float(np.mean(true_c)) * 1e-12
    emp = float(_safe_predict(np.array([strain]), s.c0, s.model_params["empirical"])[0])
    iso = float(_safe_predict(np.array([strain]), s.c0, s.model_params["isotropic"])[0])
    return {
        "strain": strain,
        "true_capacitance_pf": truth * 1e12,
        "empirical_error": emp / truth - 1.0,
        "isotropic_error": iso / truth - 1.0,
    }
