"""A design's summary: its samples pooled into ratios, models, errors and bands.

:func:`summarize_design` gives, for one design, mean ± std of ν over the samples on a common
strain grid, linear fits of ν with their standard errors, the incompressibility sum
ν_w + ν_t, the linear fit of the measured C to 100 % with its 95 % band extrapolated to the
largest strain (the paper's Figure 2a), every model of the paper evaluated against that fit
with its errors at the largest strain in capacitance and in the strain it would report, the
gauge factor, and a bootstrap over samples (:func:`stretchcap.stats.bootstrap`) for the 95 %
band of the empirical model.

A prediction-only design takes the reference design's ratios (:class:`Reference`); with the
transition-area correction where the transitions take more than 10 % of the stretchable
length; with ν extrapolated to the design's dielectric thickness by the rule of mixtures
over layer volume fractions (:func:`stretchcap.poisson.rule_of_mixtures`, the paper's
Figure 3); and with the layer-stack model identified on the reference design.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from stretchcap import capacitance, paper
from stretchcap.errors import StretchcapError
from stretchcap.measurement import CapacitanceFit, linear_capacitance_fit
from stretchcap.pipeline.cycles import design_cycles
from stretchcap.pipeline.results import (
    EMPIRICAL,
    ISOTROPIC,
    LAMINATE,
    MEASURED_FIT,
    STANDARD_NU,
    THICKNESS_EXTRAPOLATED,
    TRANSITION_CORRECTED,
    VIEW_DIRECTION,
    AnalysisSettings,
    DesignRole,
    DesignSummary,
    RatioSource,
    SampleResult,
)
from stretchcap.pipeline.sample import design_geometry
from stretchcap.poisson import PoissonCurve, average_samples, rule_of_mixtures
from stretchcap.stats import LinearFit, Moments, bootstrap, fit_summed, polynomial_moments

if TYPE_CHECKING:
    from stretchcap.io.manifest import Design

__all__ = ["Reference", "summarize_design", "predict_within_domain"]

_CURVE_STEP = 0.01  # strain step of the curves' grid [-] (ours: 1 %)
_SUM_POINTS = 31  # points on 0 … max strain over which ν_w + ν_t is averaged into K
_SAME_THICKNESS = 0.05  # relative thickness difference below which ν is not extrapolated
_MIN_BAND_DRAWS = 10  # bootstrap draws kept below which a band is not given
_GRID_TOL = 1e-9  # strain tolerance of the grids' last point [-]

Params = dict[str, Any]
"""A capacitance model and its parameters: ``{"model": name, **parameters}``."""


@dataclass(frozen=True)
class Reference:
    """What the prediction-only designs take from the reference design.

    Attributes
    ----------
    name : str
        The reference design.
    nu_w, nu_t : PoissonCurve
        Its Hencky ratios (linear fits).
    thickness, electrode_thickness : float
        Its dielectric and electrode thickness [m].
    measured : list of (float, float, PoissonCurve, PoissonCurve)
        Every measured design's (thickness [m], electrode thickness [m], ν_w, ν_t), for the
        rule of mixtures.
    laminate : (LayerStack, dict) or None
        The layer stack identified on the reference's mean ν_w(ε) and the identification's
        record (``parameters``, ``stderr``, ``rms_error``, ``identified_on``); None when it
        could not be identified.
    """

    name: str
    nu_w: PoissonCurve
    nu_t: PoissonCurve
    thickness: float
    electrode_thickness: float
    measured: list[tuple[float, float, PoissonCurve, PoissonCurve]] = field(default_factory=list)
    laminate: tuple[Any, dict[str, Any]] | None = None


@dataclass
class _Ratios:
    """A design's ratios as the summary uses them."""

    source: RatioSource
    model_params: dict[str, Params]  # curve name → model
    banded: str  # the curve that gets the bootstrap band
    # the banded model of a resample: (the design's samples, the indices drawn)
    resample: Callable[[Sequence[SampleResult], np.ndarray], Params | None]


# ---------------------------------------------------------------------------------------------
# pooling and fitting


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


class _MomentTable:
    """Per-sample least-squares moments (:class:`~stretchcap.stats.Moments`) stacked, so a
    bootstrap resample (an index array, repeats allowed) is refitted by summing rows:
    O(samples) per draw instead of re-pooling every point; the fit equals the pooled one to
    rounding. A sample without points has zero moments."""

    def __init__(self, parts: Sequence[Moments | None], raw: Sequence[int]) -> None:
        ok = [m for m in parts if m is not None]
        p = ok[0].vty.size if ok else 2
        self.vtv = np.array([np.zeros((p, p)) if m is None else m.vtv for m in parts])
        self.vty = np.array([np.zeros(p) if m is None else m.vty for m in parts])
        self.yty = np.array([0.0 if m is None else m.yty for m in parts])
        self.n = np.array([0 if m is None else m.n for m in parts], dtype=int)
        self.raw = np.asarray(raw, dtype=int)  # points before dropping NaN
        self.lo = np.array([np.inf if m is None or not m.n else m.x_min for m in parts])
        self.hi = np.array([-np.inf if m is None or not m.n else m.x_max for m in parts])

    def fit(self, index: np.ndarray) -> LinearFit:
        """The fit of the samples ``index`` pooled (StretchcapError as fit_polynomial)."""
        return fit_summed(
            self.vtv[index].sum(axis=0),
            self.vty[index].sum(axis=0),
            float(self.yty[index].sum()),
            int(self.n[index].sum()),
        )


def _nu_table(results: Sequence[SampleResult], view: str) -> _MomentTable:
    """Hencky ν moments of each sample of ``view`` (zero for the others), as _fit_nu pools."""
    parts: list[Moments | None] = []
    raw = []
    for r in results:
        nu = r.arrays.get("nu_hencky") if r.view == view else None
        parts.append(None if nu is None else polynomial_moments(nu[0], nu[1], 1))
        raw.append(0 if nu is None else int(nu.shape[1]))
    return _MomentTable(parts, raw)


def _capacitance_table(
    results: Sequence[SampleResult], fit_range: tuple[float, float]
) -> _MomentTable:
    """Capacitance moments of each sample inside ``fit_range`` (as linear_capacitance_fit)."""
    parts: list[Moments | None] = []
    for r in results:
        x, c = r.arrays["capacitance"]
        inside = (x >= fit_range[0]) & (x <= fit_range[1])
        parts.append(polynomial_moments(x[inside], c[inside], 1))
    return _MomentTable(parts, [m.n for m in parts if m is not None])


def _resampled_nu(table: _MomentTable, index: np.ndarray) -> PoissonCurve | None:
    """The Hencky ν fit of a resample (None where its samples hold fewer than 3 points)."""
    if table.raw[index].sum() < 3:
        return None
    n = int(table.n[index].sum())
    if n < 3:
        raise StretchcapError(f"a degree-1 fit of nu needs at least 3 finite points, got {n}")
    fit = table.fit(index)
    return PoissonCurve(
        tuple(float(c) for c in fit.coefficients),
        covariance=fit.covariance,
        definition="hencky",
        strain_range=(float(table.lo[index].min()), float(table.hi[index].max())),
        n=n,
    )


def _pooled_capacitance(results: Sequence[SampleResult]) -> tuple[np.ndarray, np.ndarray]:
    both = np.concatenate([r.arrays["capacitance"] for r in results], axis=1)
    return both[0], both[1]


def _both_ratios(
    nu_w: PoissonCurve | None, nu_t: PoissonCurve | None, k: float
) -> tuple[PoissonCurve, PoissonCurve, str | None]:
    """ν_w and ν_t, the missing one (no sample of that view) from ν_w + ν_t = K (the paper's
    near incompressibility of the dielectric, Figure 2b); the third value names the one
    derived (``"nu_w"``, ``"nu_t"``) or is None."""
    if nu_w is not None and nu_t is not None:
        return nu_w, nu_t, None
    known = nu_w if nu_w is not None else nu_t
    assert known is not None
    other = known.complement(k)
    if nu_w is None:
        return other, known, "nu_w"
    return known, other, "nu_t"


def _ratio_fits(
    results: Sequence[SampleResult], settings: AnalysisSettings
) -> tuple[dict[str, Any], dict[str, dict[str, PoissonCurve]]]:
    """The linear fits of ν_w and ν_t (Hencky and Cauchy) of the views the samples have."""
    poisson: dict[str, Any] = {}
    fits: dict[str, dict[str, PoissonCurve]] = {}
    for view, d in VIEW_DIRECTION.items():
        key = f"nu_{d}"
        h, c = _fit_nu(results, view, "hencky"), _fit_nu(results, view, "cauchy")
        if h is not None and c is not None:
            fits[key] = {"hencky": h, "cauchy": c}
            poisson[key] = {
                "hencky": h.to_dict(),
                "cauchy": c.to_dict(),
                "at_constant_strain": float(h(settings.constant_nu_strain)),
                "gauge_u_median": _median_gauge_u(results, view, h),
                "gauge_u_sys_median": _median_gauge_u(results, view, h, systematic=True),
                "n_samples": sum(1 for r in results if r.view == view and r.frames is not None),
            }
    return poisson, fits


def _gauge_u(
    results: Sequence[SampleResult], view: str, column: str, grid: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The gauge's standard uncertainty of the samples' mean ν at each ``grid`` strain, and
    its systematic part. Each sample's per-frame u(ν) (``column`` + ``_u``) is taken at the
    strain (as :func:`average_samples` takes ν) and split into its systematic part
    (``column`` + ``_u_sys``) and the random rest; the random parts are independent between
    samples, √(Σ u_r,i²)/n, the systematic parts are not (the same optics and edge profile
    in every sample of a design: their mean is not reduced by n), and the two add in
    quadrature. A sample whose systematic part is unknown (NaN: its frames measured at the
    edge levels all flagged; its u(ν) is the random part alone, and its note says so) gives
    its random part and leaves the systematic part to the samples that have one (where none
    has, the random part alone, and the systematic part NaN). NaN where no sample has u."""
    series_r, series_s = [], []
    for r in results:
        if r.view != view or r.frames is None or f"{column}_u" not in r.frames:
            continue
        strain = r.frames["strain"].to_numpy(float)
        u = r.frames[f"{column}_u"].to_numpy(float)
        sys_col = f"{column}_u_sys"
        s = r.frames[sys_col].to_numpy(float) if sys_col in r.frames else np.zeros_like(u)
        s = np.where(np.isfinite(u), s, np.nan)  # NaN where unknown (the sample's note)
        series_r.append((strain, np.clip(u**2 - np.nan_to_num(s) ** 2, 0.0, None)))
        series_s.append((strain, s))
    if not series_r:
        nan = np.full(np.shape(grid), np.nan)
        return nan, nan
    mean_r2 = average_samples(series_r, grid)
    mean_s = average_samples(series_s, grid)["mean"].to_numpy(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        random = np.sqrt(mean_r2["mean"].to_numpy(float) / mean_r2["n"].to_numpy(float))
    return np.hypot(random, np.nan_to_num(mean_s)), mean_s


def _median_gauge_u(
    results: Sequence[SampleResult], view: str, fit: PoissonCurve, systematic: bool = False
) -> float | None:
    """The median of :func:`_gauge_u` (Hencky; its systematic part with ``systematic``) at
    :data:`~stretchcap.paper.GAUGE_U_SUMMARY_POINTS` strains over the fit's strain range: the
    gauge's share of the uncertainty of the design's mean ν (None: no gauge u)."""
    lo, hi = fit.strain_range or (np.nan, np.nan)
    grid = np.linspace(lo, hi, paper.GAUGE_U_SUMMARY_POINTS)
    u = _gauge_u(results, view, "nu_hencky", grid)[1 if systematic else 0]
    return float(np.nanmedian(u)) if np.isfinite(u).any() else None


def _mean_table(design: str, results: Sequence[SampleResult], grid: np.ndarray) -> pd.DataFrame:
    rows = []
    for view, d in VIEW_DIRECTION.items():
        for definition, column in (("hencky", "nu_hencky"), ("cauchy", "nu_cauchy")):
            series = [
                (r.frames["strain"].to_numpy(float), r.frames[column].to_numpy(float))
                for r in results
                if r.view == view and r.frames is not None
            ]
            if not series:
                continue
            df = average_samples(series, grid)
            df["gauge_u"], df["gauge_u_sys"] = _gauge_u(results, view, column, grid)
            df.insert(0, "definition", definition)
            df.insert(0, "direction", d)
            df.insert(0, "design", design)
            rows.append(df)
    cols = ["design", "direction", "definition", "strain", "mean", "std", "n", "gauge_u",
            "gauge_u_sys"]  # fmt: skip
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame(columns=cols)


# ---------------------------------------------------------------------------------------------
# the ratios of a measured and of a prediction-only design


def _default_sum(settings: AnalysisSettings) -> float:
    """K where it is not measured: the settings' or the paper's 0.94."""
    k = settings.incompressible_sum
    return paper.INCOMPRESSIBLE_SUM if k is None else k


def _measured_ratios(
    poisson: dict[str, Any],
    fits: dict[str, dict[str, PoissonCurve]],
    settings: AnalysisSettings,
    max_strain: float,
) -> _Ratios:
    """The design's own ratios, a missing direction from the sum, and the paper's models;
    ``poisson`` (the design's ``poisson`` entry of results.json) is filled in place."""
    k_default = _default_sum(settings)
    nu_w, nu_t, derived = _both_ratios(
        fits.get("nu_w", {}).get("hencky"), fits.get("nu_t", {}).get("hencky"), k_default
    )
    if derived is None:
        source = RatioSource.measured()
        poisson.update(source=source.value, source_text=source.text)
        total = PoissonCurve(
            tuple(np.add(nu_w.coefficients, nu_t.coefficients)), definition="hencky"
        )
        poisson["sum"] = {"hencky": total.to_dict()}
        k = settings.incompressible_sum
        if k is None:
            k = float(np.mean(total(np.linspace(0.0, max_strain, _SUM_POINTS))))
    else:
        source = RatioSource.complement(derived, k_default)
        poisson.update(source=source.value, source_text=source.text)
        k = k_default
    poisson["incompressible_sum"] = k
    model_params = {
        model: {"model": model, **params}
        for model, params in capacitance.paper_model_set(
            nu_w, nu_t, k, settings.constant_nu_strain
        ).items()
    }
    has_w, has_t = "nu_w" in fits, "nu_t" in fits

    tables: dict[int, tuple[_MomentTable, _MomentTable]] = {}

    def resample(results: Sequence[SampleResult], index: np.ndarray) -> Params | None:
        if id(results) not in tables:  # once per design: the samples' moments
            tables.clear()
            tables[id(results)] = (_nu_table(results, "width"), _nu_table(results, "thickness"))
        width, thickness = tables[id(results)]
        w, t = _resampled_nu(width, index), _resampled_nu(thickness, index)
        if (w is not None) != has_w or (t is not None) != has_t:
            return None  # a resample without a view the design has
        w, t, _ = _both_ratios(w, t, k_default)
        return {"model": EMPIRICAL, "nu_w": w, "nu_t": t}

    return _Ratios(source, model_params, EMPIRICAL, resample)


def _predicted_ratios(
    name: str,
    design: Design,
    poisson: dict[str, Any],
    reference: Reference | None,
    settings: AnalysisSettings,
) -> _Ratios:
    """The reference design's ratios, corrected for transitions and thickness where needed;
    ``poisson`` is filled in place."""
    if reference is None:
        raise StretchcapError(
            f"design {name!r}: no measured ratios and no measured design to predict from"
        )
    nu_w, nu_t = reference.nu_w, reference.nu_t
    source = RatioSource.from_design(reference.name)
    poisson.update(source=source.value, source_text=source.text)
    poisson["nu_w"] = {"hencky": nu_w.to_dict()}
    poisson["nu_t"] = {"hencky": nu_t.to_dict()}
    model_params: dict[str, Params] = {
        ISOTROPIC: {"model": ISOTROPIC},
        STANDARD_NU: {"model": EMPIRICAL, "nu_w": nu_w, "nu_t": nu_t},
    }
    if design_geometry(design).transition_fraction > settings.transition_threshold:
        model_params[TRANSITION_CORRECTED] = {
            "model": EMPIRICAL,
            "nu_w": nu_w,
            "nu_t": nu_t,
            "length": design.length,
            "transition_length": design.transition_length,
            "transition_factor": settings.transition_factor,
        }
    extrapolated = _thickness_extrapolated(design, reference)
    if extrapolated is not None:
        w_x, t_x = extrapolated
        poisson["thickness_extrapolated"] = {"nu_w": w_x.to_dict(), "nu_t": t_x.to_dict()}
        model_params[THICKNESS_EXTRAPOLATED] = {"model": EMPIRICAL, "nu_w": w_x, "nu_t": t_x}
    if reference.laminate is not None:
        stack, info = reference.laminate
        model_params[LAMINATE] = {
            "model": LAMINATE,
            "stack": stack.with_dielectric_thickness(design.thickness),
        }
        poisson["laminate_electrode"] = info
    banded = model_params[STANDARD_NU]
    return _Ratios(source, model_params, STANDARD_NU, lambda results, index: banded)


def _thickness_extrapolated(
    design: Design, reference: Reference
) -> tuple[PoissonCurve, PoissonCurve] | None:
    """ν_w, ν_t at the design's thickness by the rule of mixtures, where two or more measured
    thicknesses exist and the design's differs from the reference's by more than 5 %."""
    measured = reference.measured
    thicknesses = {round(t, 9) for t, *_ in measured}
    if len(thicknesses) < 2 or abs(design.thickness / reference.thickness - 1) <= _SAME_THICKNESS:
        return None
    w_x = rule_of_mixtures(
        design.thickness, design.electrode_thickness, [(t, te, w) for t, te, w, _ in measured]
    )
    t_x = rule_of_mixtures(
        design.thickness, design.electrode_thickness, [(t, te, tt) for t, te, _, tt in measured]
    )
    return w_x, t_x


# ---------------------------------------------------------------------------------------------
# models, curves and the bootstrap band


def predict_within_domain(strain: np.ndarray, c0: float, params: Params) -> np.ndarray:
    """C(ε) of a model [F], NaN outside its strain domain (past a pole, say)."""
    p = dict(params)
    model = p.pop("model")
    out = np.full(strain.shape, np.nan)
    lo, hi = capacitance.strain_domain(model, **p)
    inside = (strain > lo) & (strain < hi)
    out[inside] = capacitance.predict(strain[inside], model, c0=c0, **p)
    return out


def _errors(
    max_strain: float, c_ref: float, c0: float, params: dict[str, Params]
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
    design: str, name: str, strain: np.ndarray, c: Any, lo: Any = None, hi: Any = None
) -> pd.DataFrame:
    """One curve on the strain grid [F]; NaN bounds where it has no band."""
    nan = np.full(strain.shape, np.nan)
    return pd.DataFrame(
        {
            "design": design,
            "curve": name,
            "strain": strain,
            "capacitance_f": np.asarray(c),
            "lower_f": nan if lo is None else np.asarray(lo),
            "upper_f": nan if hi is None else np.asarray(hi),
        }
    )


def _band(
    results: Sequence[SampleResult],
    ratios: _Ratios,
    strain: np.ndarray,
    estimate: np.ndarray,
    settings: AnalysisSettings,
) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """95 % percentile band of the banded model's C(ε) over samples resampled with
    replacement (each resample refits ν and C0), and the parameters of every kept draw."""
    draws: list[dict[str, Any]] = []

    cap = _capacitance_table(results, settings.fit_bounds)

    def statistic(index: np.ndarray) -> np.ndarray | None:
        params = ratios.resample(results, index)
        if params is None:
            return None
        try:
            c0 = cap.fit(index).intercept
            curve = predict_within_domain(strain, c0, params)
        except StretchcapError:
            return None
        draws.append({"c0": c0, **{k: v for k, v in params.items() if k != "model"}})
        return curve

    boot = bootstrap(
        np.arange(len(results)),  # resamples are index arrays into ``results``
        statistic,
        settings.bootstrap,
        rng=settings.seed,
        method="sequential",
        estimate=estimate,
    )
    if boot.distribution.shape[0] < _MIN_BAND_DRAWS:
        nan = np.full(strain.shape, np.nan)
        return nan, nan, draws
    return np.asarray(boot.low), np.asarray(boot.high), draws


def _model_curves(
    name: str,
    ratios: _Ratios,
    results: Sequence[SampleResult],
    strain: np.ndarray,
    c0: float,
    settings: AnalysisSettings,
) -> tuple[list[pd.DataFrame], list[dict[str, Any]]]:
    """Every model's curve, the banded one with its bootstrap band, and the band's draws."""
    curves: list[pd.DataFrame] = []
    draws: list[dict[str, Any]] = []
    for curve_name, params in ratios.model_params.items():
        c = predict_within_domain(strain, c0, params)
        lo = hi = None
        if curve_name == ratios.banded:
            lo, hi, draws = _band(results, ratios, strain, c, settings)
        curves.append(_curve_rows(name, curve_name, strain, c, lo, hi))
    return curves, draws


def _bootstrap_stderr(
    poisson: dict[str, Any], fits: dict[str, dict[str, PoissonCurve]], draws: list[dict[str, Any]]
) -> None:
    """The ν fits' coefficient spread over the draws (the fits' own stderr treat frames as
    independent; resampling samples does not)."""
    for key in ("nu_w", "nu_t"):
        if key in fits and draws and poisson[key]["n_samples"] >= 2:
            coefs = np.array([d[key].coefficients for d in draws])
            poisson[key]["bootstrap_stderr"] = coefs.std(axis=0, ddof=1).tolist()


# ---------------------------------------------------------------------------------------------
# the summary


def _strain_grid(max_strain: float) -> np.ndarray:
    """0 … max strain in steps of 1 %, the largest strain itself included."""
    strain = np.round(np.arange(0.0, max_strain + _GRID_TOL, _CURVE_STEP), 10)
    if strain[-1] < max_strain:
        strain = np.append(strain, max_strain)
    return strain


def _summary_record(
    results: Sequence[SampleResult],
    design: Design,
    fit: CapacitanceFit,
    max_strain: float,
    c_ref: float,
    poisson: dict[str, Any],
    models: dict[str, dict[str, float]],
    settings: AnalysisSettings,
    excluded: dict[str, str] | None,
) -> dict[str, Any]:
    """The design's entry of ``results.json`` (pF where its keys say so); ``c_ref`` is the
    measured fit at ``max_strain`` [F]."""
    summary = {
        "n_samples": len(results),
        "samples": [r.id for r in results],
        "measure_poisson": bool(design.measure_poisson),
        "c0_pf": fit.c0 * 1e12,
        "max_strain": max_strain,
        "gauge_factor": fit.gauge_factor,
        "capacitance_fit": {
            "intercept_pf": fit.c0 * 1e12,
            "slope_pf": fit.slope * 1e12,
            "fit_range": list(settings.fit_bounds),
            "n_points": fit.n_points,
            "at_max_pf": c_ref * 1e12,
            "band_at_max_pf": [
                float(np.asarray(b)) * 1e12 for b in fit.confidence_band(max_strain)
            ],
        },
        "poisson": poisson,
        "models": models,
        "excluded": dict(excluded or {}),
        "notes": {r.id: r.notes for r in results if r.notes},
        "clock_offsets_s": {r.id: [r.offset_s, r.offset_std_s] for r in results},
        "cycles": design_cycles(list(results), settings),
    }
    if len(results) < 2:
        summary["warning"] = "fewer than 2 usable samples: no spread, no bootstrap band"
    return summary


def design_fit_range(
    results: Sequence[SampleResult], settings: AnalysisSettings
) -> tuple[float, float]:
    """A design's capacitance fit range: the setting's, or with ``fit_range = "auto"`` from
    0 to the lowest electrode-resistance onset of its samples (their whole range, to the
    largest strain, where none has one)."""
    if not settings.auto_fit_range:
        return settings.fit_bounds
    onsets = [r.rc_onset_strain for r in results if np.isfinite(r.rc_onset_strain)]
    hi = min(onsets) if onsets else max(r.max_strain for r in results)
    return paper.FIT_RANGE[0], float(hi)


def summarize_design(
    name: str,
    design: Design,
    results: Sequence[SampleResult],
    settings: AnalysisSettings,
    reference: Reference | None = None,
    excluded: dict[str, str] | None = None,
) -> DesignSummary:
    """Aggregate a design's usable samples (see the module docstring).

    Parameters
    ----------
    name : str
    design : stretchcap.io.manifest.Design
    results : sequence of SampleResult
        The design's usable samples.
    settings : AnalysisSettings
    reference : Reference, optional
        For a prediction-only design (or one whose samples measured no ratio): the design
        its ratios come from.
    excluded : dict, optional
        The design's samples left out, id → reason (recorded in the summary).

    Raises
    ------
    StretchcapError
        No ratio measured and no reference, or too few readings for the capacitance fit.
    """
    auto = settings.auto_fit_range
    settings = replace(settings, fit_range=design_fit_range(results, settings))
    x, y = _pooled_capacitance(results)
    fit = linear_capacitance_fit(x, y, settings.fit_bounds)
    max_strain = float(np.median([r.max_strain for r in results]))
    strain = _strain_grid(max_strain)
    curves = [
        _curve_rows(name, MEASURED_FIT, strain, fit.predict(strain), *fit.confidence_band(strain))
    ]
    poisson, fits = _ratio_fits(results, settings)
    if design.measure_poisson and fits:
        ratios = _measured_ratios(poisson, fits, settings, max_strain)
    else:
        ratios = _predicted_ratios(name, design, poisson, reference, settings)
    c_ref = float(np.asarray(fit.predict(max_strain)))
    models = _errors(max_strain, c_ref, fit.c0, ratios.model_params)
    model_curves, draws = _model_curves(name, ratios, results, strain, fit.c0, settings)
    if ratios.source.is_measured:
        _bootstrap_stderr(poisson, fits, draws)
    grid = np.round(np.arange(settings.grid_step, max_strain + _GRID_TOL, settings.grid_step), 10)
    record = _summary_record(
        results, design, fit, max_strain, c_ref, poisson, models, settings, excluded
    )
    if auto:
        record["capacitance_fit"]["fit_range_found"] = list(settings.fit_bounds)
    return DesignSummary(
        name,
        record,
        _mean_table(name, results, grid),
        pd.concat(curves + model_curves, ignore_index=True),
        ratios.model_params,
        fit.c0,
        max_strain,
        draws,
        source=ratios.source,
        role=DesignRole.MEASURED if ratios.source.is_measured else DesignRole.PREDICTED,
    )
