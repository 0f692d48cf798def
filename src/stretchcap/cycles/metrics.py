"""Sensor metrics of each cycle and across cycles; definitions in ``docs/cycles.md``.

With y the output (capacitance [F], or stress [Pa] for a mechanical test) and ε the strain,
both branches of a cycle are put on one grid of :data:`~stretchcap.paper.CYCLE_GRID_POINTS`
strains over the range both cover (bin means where a branch has many readings, linear
interpolation between readings otherwise). On that grid, with ȳ = (y_load + y_unload)/2 and
the full scale FS = |ȳ(ε_max) − ȳ(ε_min)| (the output span):

- hysteresis  H = max |y_load − y_unload| / FS                                   (H1)
- loop area   A = ∫ (y_load − y_unload) dε  [unit of y; Pa = J/m³ for stress]    (H2)
- linearity   L = max |ȳ − line| / FS, line the least-squares line of ȳ on ε (best fit)
  or the line through ȳ's end points (terminal based)                            (L1)
- gauge factor per branch GF = (dC/dε)/C0, dC/dε the least-squares slope of the branch's
  readings, C0 the output at rest before the cycle referred to the rest length (ε = 0):
  C0 = C(ε_r) − s ε_r, with ε_r the strain of the readings at rest and s the local slope,
  the least-squares slope of the lowest :data:`~stretchcap.paper.CYCLE_C0_SLOPE_SPAN` of the
  loading branch's range (at least :data:`~stretchcap.paper.CYCLE_C0_SLOPE_POINTS`
  readings)                                                                      (G1)

Across cycles: repeatability (the largest spread of one branch between cycles at equal
strain, / FS), the drift of the offset C0 and of the span (the loading branch's output at
the largest strain every cycle reaches, minus C0), the cycle by which the metrics settle
and, where the loading rates differ, the metrics per rate. Referring C0 to the rest length
first keeps a rest length that varies from cycle to cycle (a StretchSense bench's 10.00 to
10.15 mm) out of the drift.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TypedDict

import numpy as np
import scipy.stats
from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap._arrays import as_float_array
from stretchcap.cycles.segment import Cycle
from stretchcap.errors import StretchcapError

__all__ = [
    "CycleMetrics",
    "CycleReport",
    "MetricStatistics",
    "RateGroup",
    "cycle_metrics",
    "analyze_cycles",
    "branch_curve",
]


@dataclass(frozen=True)
class CycleMetrics:
    """The metrics of one cycle (fractions of full scale as fractions: 0.017 = 1.7 % FS).

    Attributes
    ----------
    index : int
    hysteresis_fs, linearity_fs, linearity_terminal_fs : float
        Eq (H1), Eq (L1) best-fit and terminal based [-].
    loop_area : float
        Eq (H2) [unit of the output].
    gauge_factor_loading, gauge_factor_unloading : float or None
        Eq (G1) [-]; None for a mechanical test.
    c0 : float or None
        Output at rest before the cycle, referred to the rest length (ε = 0) by the local
        slope [F]; None for a mechanical test.
    full_scale : float
        FS [unit of the output].
    strain_range : (float, float)
        The strain range both branches cover [-].
    rate : float or None
        Mean strain rate of the loading branch [1/s]; None without times.
    rest_strain : float or None
        Strain of the readings at rest that C0 was referred from [-]; None for a
        mechanical test.
    span : float or None
        The loading branch's output at the largest strain every cycle of the record
        reaches, minus ``c0`` [F] (set by :func:`analyze_cycles`); None for a mechanical
        test or a cycle on its own.
    """

    index: int
    hysteresis_fs: float
    loop_area: float
    linearity_fs: float
    linearity_terminal_fs: float
    gauge_factor_loading: float | None
    gauge_factor_unloading: float | None
    c0: float | None
    full_scale: float
    strain_range: tuple[float, float]
    rate: float | None = None
    rest_strain: float | None = None
    span: float | None = None


class MetricStatistics(TypedDict):
    """One metric over the cycles (:attr:`CycleReport.statistics`): its mean, the sample
    standard deviation across cycles (None for one cycle) and the number of cycles."""

    mean: float
    std: float | None
    n: int


class RateGroup(TypedDict):
    """The cycles of one loading rate (:attr:`CycleReport.rates`): the mean rate [1/s], the
    number of cycles, the mean hysteresis / FS [-] and loading gauge factor (None without C0)."""

    rate: float
    n: int
    hysteresis_fs: float
    gauge_factor_loading: float | None


@dataclass(frozen=True)
class CycleReport:
    """Per-cycle metrics and the metrics across cycles.

    Attributes
    ----------
    cycles : list of CycleMetrics
    settled_cycle : int or None
        The first cycle from which hysteresis and loading GF stay within
        :data:`~stretchcap.paper.CYCLE_SETTLE_HYSTERESIS` and
        :data:`~stretchcap.paper.CYCLE_SETTLE_GAUGE_FACTOR` of the last cycles' median;
        None with fewer than 3 cycles.
    statistics : dict
        Metric name → ``{"mean", "std", "n"}`` over the settled cycles (all when not
        settled); ``std`` is the sample standard deviation across cycles (None for n < 2).
    repeatability_fs : dict
        ``loading``/``unloading`` → the largest spread between cycles at equal strain / FS
        over the settled cycles (None for fewer than 2).
    c0_drift : dict or None
        The offset drift of C0 (each referred to the rest length): ``total`` (last − first)
        [F], ``largest_step`` (largest |C0 change| between consecutive cycles) [F],
        ``per_cycle`` (least-squares slope) [F]; None without C0.
    rates : list of dict
        One entry per distinct loading rate (when there are several): ``rate`` [1/s],
        ``n`` and the mean hysteresis and loading GF.
    notes : list of str
        Cycles left out and why.
    span_drift : dict or None
        The drift of the span (:attr:`CycleMetrics.span`): ``total`` (last − first) [F] and
        ``per_cycle`` (least-squares slope) [F]; None without C0.
    span_strain : float or None
        The strain the spans are taken at: the largest every cycle's loading branch reaches.
    """

    cycles: list[CycleMetrics]
    settled_cycle: int | None
    statistics: dict[str, MetricStatistics]
    repeatability_fs: dict[str, float | None]
    c0_drift: dict[str, float] | None
    rates: list[RateGroup] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    span_drift: dict[str, float] | None = None
    span_strain: float | None = None


def branch_curve(x: np.ndarray, y: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """One branch's output on the strain ``grid``: bin means when dense, else interpolation."""
    n_bins = grid.size
    if x.size >= 4 * n_bins:
        (cx, cy), _, _ = scipy.stats.binned_statistic(x, [x, y], "mean", bins=n_bins)
        keep = np.isfinite(cx)
        x, y = cx[keep], cy[keep]
    order = np.argsort(x, kind="stable")
    out: np.ndarray = np.interp(grid, x[order], y[order])
    return out


def _branches(
    strain: np.ndarray, signal: np.ndarray, cycle: Cycle
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(grid, y_load, y_unload) of a cycle on its common strain range."""
    for name, idx in (("loading", cycle.loading), ("unloading", cycle.unloading)):
        if idx.size < paper.CYCLE_MIN_BRANCH_POINTS:
            raise StretchcapError(
                f"cycle {cycle.index} {name}: {idx.size} readings, fewer than the "
                f"{paper.CYCLE_MIN_BRANCH_POINTS} a fit needs"
            )
    xl, xu = strain[cycle.loading], strain[cycle.unloading]
    lo, hi = max(xl.min(), xu.min()), min(xl.max(), xu.max())
    if not hi > lo:
        raise StretchcapError(f"cycle {cycle.index}: the branches share no strain range")
    grid = np.linspace(lo, hi, paper.CYCLE_GRID_POINTS)
    yl = branch_curve(xl, signal[cycle.loading], grid)
    yu = branch_curve(xu, signal[cycle.unloading], grid)
    return grid, yl, yu


def _linearity(grid: np.ndarray, ybar: np.ndarray, fs: float) -> tuple[float, float]:
    """Eq (L1): (best-fit, terminal-based) largest deviation of ȳ from a line / FS."""
    fit = np.polyval(np.polyfit(grid, ybar, 1), grid)
    terminal = ybar[0] + (ybar[-1] - ybar[0]) * (grid - grid[0]) / (grid[-1] - grid[0])
    return float(np.max(np.abs(ybar - fit)) / fs), float(np.max(np.abs(ybar - terminal)) / fs)


def cycle_metrics(
    strain: ArrayLike,
    signal: ArrayLike,
    cycle: Cycle,
    *,
    capacitance: bool = True,
    time: ArrayLike | None = None,
) -> CycleMetrics:
    """The metrics of one cycle, Eqs (H1), (H2), (L1), (G1).

    Parameters
    ----------
    strain : array_like
        Engineering strain of every reading of the record [-].
    signal : array_like
        The output at each reading: capacitance [F] or stress [Pa].
    cycle : Cycle
        From :func:`~stretchcap.cycles.segment` or :func:`~stretchcap.cycles.from_branches`.
    capacitance : bool
        Whether ``signal`` is a capacitance (gauge factors and C0) or a stress.
    time : array_like, optional
        Time of every reading [s], for the loading rate.

    Raises
    ------
    StretchcapError
        A branch with fewer than :data:`~stretchcap.paper.CYCLE_MIN_BRANCH_POINTS`
        readings, branches without a common strain range, an output that does not change.
    """
    x = as_float_array(strain, "strain").ravel()
    y = as_float_array(signal, "signal").ravel()
    grid, yl, yu = _branches(x, y, cycle)
    ybar = 0.5 * (yl + yu)
    fs = float(abs(ybar[-1] - ybar[0]))
    if not fs > 0:
        raise StretchcapError(f"cycle {cycle.index}: the output does not change with strain")
    lin, lin_terminal = _linearity(grid, ybar, fs)
    c0 = gf_l = gf_u = x_rest = None
    if capacitance:
        rest = cycle.rest if cycle.rest.size else cycle.loading[:1]
        x_rest = float(np.mean(x[rest]))
        c0 = float(np.mean(y[rest])) - _local_slope(x, y, cycle.loading) * x_rest
        gf_l, gf_u = (
            float(np.polyfit(x[idx], y[idx], 1)[0] / c0) for idx in (cycle.loading, cycle.unloading)
        )
    rate = None
    if time is not None:
        t = as_float_array(time, "time").ravel()[cycle.loading]
        rate = float(np.ptp(x[cycle.loading]) / (t[-1] - t[0])) if t[-1] > t[0] else None
    return CycleMetrics(
        cycle.index,
        float(np.max(np.abs(yl - yu)) / fs),
        float(np.trapezoid(yl - yu, grid)),
        lin,
        lin_terminal,
        gf_l,
        gf_u,
        c0,
        fs,
        (float(grid[0]), float(grid[-1])),
        rate,
        x_rest,
    )


def _local_slope(x: np.ndarray, y: np.ndarray, loading: np.ndarray) -> float:
    """dy/dε at the start of the loading branch: the least-squares slope of its readings in
    the lowest ``CYCLE_C0_SLOPE_SPAN`` of its strain range, at least ``CYCLE_C0_SLOPE_POINTS``
    of them (the lowest by strain)."""
    xl, yl = x[loading], y[loading]
    order = np.argsort(xl, kind="stable")
    xl, yl = xl[order], yl[order]
    near = xl <= xl[0] + paper.CYCLE_C0_SLOPE_SPAN * (xl[-1] - xl[0])
    n = max(int(near.sum()), min(paper.CYCLE_C0_SLOPE_POINTS, xl.size))
    return float(np.polyfit(xl[:n], yl[:n], 1)[0])


def _settled(metrics: Sequence[CycleMetrics]) -> int | None:
    """The first cycle from which hysteresis and loading GF stay near the last cycles'."""
    if len(metrics) < 3:
        return None
    tail = max(2, len(metrics) // 4)
    h = np.array([m.hysteresis_fs for m in metrics])
    ok = np.abs(h - np.median(h[-tail:])) <= paper.CYCLE_SETTLE_HYSTERESIS
    if metrics[0].gauge_factor_loading is not None:
        g = np.array([m.gauge_factor_loading for m in metrics], dtype=float)
        ref = np.median(g[-tail:])
        ok &= np.abs(g - ref) <= paper.CYCLE_SETTLE_GAUGE_FACTOR * abs(ref)
    bad = np.flatnonzero(~ok)
    return 0 if not bad.size else int(bad[-1] + 1) if bad[-1] + 1 < len(metrics) else None


def _statistics(metrics: Sequence[CycleMetrics]) -> dict[str, MetricStatistics]:
    names = (
        "hysteresis_fs",
        "loop_area",
        "linearity_fs",
        "linearity_terminal_fs",
        "gauge_factor_loading",
        "gauge_factor_unloading",
        "c0",
    )
    out: dict[str, MetricStatistics] = {}
    for name in names:
        v = np.array([getattr(m, name) for m in metrics], dtype=float)
        if np.isnan(v).all():
            continue
        std = float(np.std(v, ddof=1)) if v.size > 1 else None
        out[name] = {"mean": float(np.mean(v)), "std": std, "n": int(v.size)}
    return out


def _repeatability(
    x: np.ndarray, y: np.ndarray, cycles: Sequence[Cycle], metrics: Sequence[CycleMetrics]
) -> dict[str, float | None]:
    """Largest spread between cycles of each branch at equal strain, / mean FS."""
    if len(cycles) < 2:
        return {"loading": None, "unloading": None}
    lo = max(m.strain_range[0] for m in metrics)
    hi = min(m.strain_range[1] for m in metrics)
    if not hi > lo:
        return {"loading": None, "unloading": None}
    grid = np.linspace(lo, hi, paper.CYCLE_GRID_POINTS)
    fs = float(np.mean([m.full_scale for m in metrics]))
    out: dict[str, float | None] = {}
    for name in ("loading", "unloading"):
        curves = np.array(
            [branch_curve(x[getattr(c, name)], y[getattr(c, name)], grid) for c in cycles]
        )
        out[name] = float(np.max(np.ptp(curves, axis=0)) / fs)
    return out


def _c0_drift(metrics: Sequence[CycleMetrics]) -> dict[str, float] | None:
    if metrics[0].c0 is None or len(metrics) < 2:
        return None
    c0 = np.array([m.c0 for m in metrics], dtype=float)
    return {
        "total": float(c0[-1] - c0[0]),
        "largest_step": float(np.max(np.abs(np.diff(c0)))),
        "per_cycle": float(np.polyfit(np.arange(c0.size), c0, 1)[0]),
    }


def _spans(
    x: np.ndarray, y: np.ndarray, cycles: Sequence[Cycle], metrics: list[CycleMetrics]
) -> tuple[list[CycleMetrics], float | None]:
    """Each cycle's span (loading output at the strain every cycle reaches, minus C0)."""
    if metrics[0].c0 is None:
        return metrics, None
    top = min(float(x[c.loading].max()) for c in cycles)
    out = []
    for c, m in zip(cycles, metrics, strict=True):
        grid = np.linspace(float(x[c.loading].min()), top, paper.CYCLE_GRID_POINTS)
        upper = float(branch_curve(x[c.loading], y[c.loading], grid)[-1])
        out.append(replace(m, span=upper - float(m.c0 or 0.0)))
    return out, top


def _span_drift(metrics: Sequence[CycleMetrics]) -> dict[str, float] | None:
    if metrics[0].span is None or len(metrics) < 2:
        return None
    span = np.array([m.span for m in metrics], dtype=float)
    return {
        "total": float(span[-1] - span[0]),
        "per_cycle": float(np.polyfit(np.arange(span.size), span, 1)[0]),
    }


def _rates(metrics: Sequence[CycleMetrics]) -> list[RateGroup]:
    """Metrics per distinct loading rate (rates within CYCLE_RATE_STEP of each other pool)."""
    rated = sorted((m for m in metrics if m.rate is not None), key=lambda m: float(m.rate or 0))
    groups: list[list[CycleMetrics]] = []
    for m in rated:
        if groups and float(m.rate or 0) <= (1 + paper.CYCLE_RATE_STEP) * float(
            groups[-1][0].rate or 0
        ):
            groups[-1].append(m)
        else:
            groups.append([m])
    if len(groups) < 2:
        return []
    return [
        {
            "rate": float(np.mean([float(m.rate or 0) for m in g])),
            "n": len(g),
            "hysteresis_fs": float(np.mean([m.hysteresis_fs for m in g])),
            "gauge_factor_loading": (
                None
                if g[0].gauge_factor_loading is None
                else float(np.mean([float(m.gauge_factor_loading or 0) for m in g]))
            ),
        }
        for g in groups
    ]


def analyze_cycles(
    strain: ArrayLike,
    signal: ArrayLike,
    cycles: Sequence[Cycle],
    *,
    capacitance: bool = True,
    time: ArrayLike | None = None,
) -> CycleReport:
    """Metrics of every cycle and across cycles (see :class:`CycleReport`).

    A cycle whose metrics cannot be computed (a short branch, no common strain range) is
    left out with a note.

    Raises
    ------
    StretchcapError
        No cycle, or none whose metrics can be computed.
    """
    x = as_float_array(strain, "strain").ravel()
    y = as_float_array(signal, "signal").ravel()
    if x.shape != y.shape:
        raise StretchcapError(f"strain has {x.size} values but the output has {y.size}")
    if not cycles:
        raise StretchcapError("no complete load–unload cycle in the record")
    kept: list[Cycle] = []
    metrics: list[CycleMetrics] = []
    notes: list[str] = []
    for c in cycles:
        try:
            metrics.append(cycle_metrics(x, y, c, capacitance=capacitance, time=time))
        except StretchcapError as exc:
            notes.append(f"left out: {exc}")
            continue
        kept.append(c)
    if not metrics:
        raise StretchcapError("no cycle with computable metrics: " + "; ".join(notes))
    metrics, span_strain = _spans(x, y, kept, metrics)
    settled = _settled(metrics)
    start = 0 if settled is None else settled
    return CycleReport(
        metrics,
        None if settled is None else metrics[settled].index,
        _statistics(metrics[start:]),
        _repeatability(x, y, kept[start:], metrics[start:]),
        _c0_drift(metrics),
        _rates(metrics),
        notes,
        _span_drift(metrics),
        span_strain,
    )
