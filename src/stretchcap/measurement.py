"""From the meter's reading to the capacitance of the stretchable area.

Three corrections, in the order a measurement needs them:

1. the electrode-resistance artifact: the meter reports the parallel-model Cp, which sags
   when the electrodes' resistance rises at large strain; the series RC model gives
   C_s = C_p (1 + D²) (Eq M2), or from a logged Rp (Eq M3);
2. the stationary tabs: their capacitance is removed by area, Eq (M1);
3. the paper's own remedy for the artifact: fit the linear part (to 100 % strain) and
   extrapolate (:func:`linear_capacitance_fit`), with :func:`detect_sag` to find where
   the raw data leave the line, and :func:`rc_nonlinearity_onset` to find where the
   electrode resistance starts to bend the reading (the automatic fit range).

References
----------
.. [1] Keysight Technologies, *Impedance Measurement Handbook*, 6th ed. (2016),
   publication 5950-3000, section 1 (series and parallel equivalent circuits, D = 1/Q).
.. [2] The paper in ``shared/paper``: Rijkers et al., "Nonlinear Poisson's ratio for
   modeling hyperelastic capacitive sensors", Experimental Section (tab subtraction) and
   Section 2 (linear fit to 100 %, extrapolated to 150 %).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap._arrays import Numeric, like
from stretchcap.errors import StretchcapError
from stretchcap.geometry import subtract_tab_capacitance
from stretchcap.stats import LinearFit, fit_polynomial

__all__ = [
    "subtract_tabs",
    "series_capacitance",
    "series_capacitance_from_rp",
    "CapacitanceFit",
    "linear_capacitance_fit",
    "SagResult",
    "detect_sag",
    "RcOnset",
    "rc_nonlinearity_onset",
    "impossible_capacitance_steps",
    "impossible_extension_steps",
]


subtract_tabs = subtract_tab_capacitance
"""The tab subtraction of the paper's Experimental Section, Eq (M1):
C_active = C_total − C_total(0) A_tab/(A_tab + A_active); see
:func:`stretchcap.geometry.subtract_tab_capacitance`, which this is."""


def series_capacitance(cp: Numeric, d: Numeric) -> Numeric:
    """Series-model capacitance from the parallel-model Cp and dissipation factor D.

    .. math::

        C_s = C_p \\left(1 + D^2\\right),\\qquad D = \\frac{1}{\\omega C_p R_p}
            = \\omega C_s R_s                                                   (M2)

    the exact conversion between the parallel (Cp‖Rp) and series (Cs–Rs) equivalent
    circuits of one impedance at one frequency ([1], section 1). For a sensor whose
    electrodes add series resistance, C_s is the capacitance the geometry sets and C_p the
    sagging reading.

    Parameters
    ----------
    cp : numeric
        Parallel-model capacitance [F].
    d : numeric
        Dissipation factor [-].

    Returns
    -------
    numeric
        C_s [F], the type of ``cp``.
    """
    return like(np.asarray(cp, dtype=float) * (1.0 + np.asarray(d, dtype=float) ** 2), cp)


def series_capacitance_from_rp(cp: Numeric, rp: Numeric, frequency: float) -> Numeric:
    """Series-model capacitance from Cp and Rp (the E4980A's Cp-Rp function).

    .. math::

        D = \\frac{1}{2\\pi f C_p R_p},\\qquad C_s = C_p (1 + D^2)             (M3)

    Parameters
    ----------
    cp : numeric
        Parallel-model capacitance [F].
    rp : numeric
        Parallel-model resistance [Ω].
    frequency : float
        Excitation frequency f [Hz] (the paper: 400 Hz).
    """
    if not frequency > 0:
        raise StretchcapError(f"frequency {frequency!r}: must be > 0 [Hz]")
    d = 1.0 / (2.0 * np.pi * frequency * np.asarray(cp, dtype=float) * np.asarray(rp, dtype=float))
    return series_capacitance(cp, d)


@dataclass(frozen=True)
class CapacitanceFit:
    """A straight line C(ε) = C0 + S ε fitted over ``fit_range`` and its uncertainty.

    ``predict``, ``confidence_band`` (95 % of the mean line by default) and
    ``prediction_band`` work at any strain, also outside the fitted range (extrapolation:
    the band widens as it should).
    """

    fit: LinearFit
    fit_range: tuple[float, float]
    n_points: int

    @property
    def c0(self) -> float:
        """Intercept C0 [F]."""
        return self.fit.intercept

    @property
    def slope(self) -> float:
        """dC/dε [F per unit strain]."""
        return self.fit.slope

    @property
    def gauge_factor(self) -> float:
        """(ΔC/C0)/ε = S / C0 [-]."""
        return self.slope / self.c0

    def predict(self, strain: Numeric) -> Numeric:
        """C at ``strain`` [F]."""
        return self.fit.predict(strain)

    def confidence_band(self, strain: Numeric, level: float = 0.95) -> tuple[Numeric, Numeric]:
        """(lower, upper) of the mean line at ``strain`` [F]."""
        return self.fit.confidence_band(strain, level)

    def prediction_band(self, strain: Numeric, level: float = 0.95) -> tuple[Numeric, Numeric]:
        """(lower, upper) for one new reading at ``strain`` [F]."""
        return self.fit.prediction_band(strain, level)


def linear_capacitance_fit(
    strain: ArrayLike, c: ArrayLike, fit_range: tuple[float, float] = (0.0, 1.0)
) -> CapacitanceFit:
    """Fit C against strain over ``fit_range`` (the paper: 0–100 %, then extrapolate).

    Parameters
    ----------
    strain : array-like
        Engineering strain [-] (fraction).
    c : array-like
        Capacitance [F].
    fit_range : (float, float), default (0, 1)
        Strain interval [-] whose points are fitted (both ends included). Non-finite pairs
        are left out.

    Returns
    -------
    CapacitanceFit
    """
    lo, hi = (float(v) for v in fit_range)
    if not hi > lo:
        raise StretchcapError(f"fit_range {fit_range!r}: need low < high")
    e = np.asarray(strain, dtype=float).ravel()
    y = np.asarray(c, dtype=float).ravel()
    if e.shape != y.shape:
        raise StretchcapError(f"strain and c: lengths {e.size} and {y.size} differ")
    use = np.isfinite(e) & np.isfinite(y) & (e >= lo) & (e <= hi)
    if use.sum() < 3:
        raise StretchcapError(
            f"fit_range {fit_range!r}: {int(use.sum())} finite points inside, need at least 3"
        )
    return CapacitanceFit(fit_polynomial(e[use], y[use], 1), (lo, hi), int(use.sum()))


@dataclass(frozen=True)
class SagResult:
    """Where the raw capacitance falls below the linear fit.

    ``onset_strain`` is the first strain above the fitted range from which ``min_points``
    consecutive readings lie below the lower prediction band (NaN when none); ``below`` marks
    every reading below it.
    """

    onset_strain: float
    below: np.ndarray


def detect_sag(
    strain: ArrayLike, c: ArrayLike, fit: CapacitanceFit, level: float = 0.99, min_points: int = 5
) -> SagResult:
    """Find the strain above which the raw Cp sags below the extrapolated linear fit.

    Parameters
    ----------
    strain, c : array-like
        Strain [-] and raw capacitance [F], ordered by strain (a loading ramp).
    fit : CapacitanceFit
        The line fitted to the linear part (:func:`linear_capacitance_fit`).
    level : float, default 0.99
        Level of the prediction band a reading must fall below.
    min_points : int, default 5
        Consecutive readings needed, so that one noisy point does not count.
    """
    e = np.asarray(strain, dtype=float).ravel()
    y = np.asarray(c, dtype=float).ravel()
    lower, _ = fit.prediction_band(e, level)
    below = np.isfinite(y) & (y < lower)
    run = np.convolve(below.astype(int), np.ones(min_points, dtype=int), "valid") == min_points
    start = np.flatnonzero(run & (e[: run.size] > fit.fit_range[1]))
    onset = float(e[start[0]]) if start.size else float("nan")
    return SagResult(onset, below)


@dataclass(frozen=True)
class RcOnset:
    """Where the electrode-resistance nonlinearity starts (:func:`rc_nonlinearity_onset`).

    Attributes
    ----------
    onset_strain : float
        The first strain of the run of readings beyond ``n_sigma`` × ``scatter``; NaN when
        the nonlinearity never leaves it (the whole range is linear in this sense).
    scatter : float
        σ, the scatter of the RC-corrected C about its line over the low strains [F].
    n_sigma : float
        n of the criterion.
    residual : numpy.ndarray
        The RC part of the raw reading's departure from linearity at each reading [F], in
        the order given (NaN where a reading is not finite).
    """

    onset_strain: float
    scatter: float
    n_sigma: float
    residual: np.ndarray


def rc_nonlinearity_onset(
    strain: ArrayLike,
    c_raw: ArrayLike,
    c_series: ArrayLike,
    n_sigma: float = paper.NONLINEARITY_SIGMA,
    low_strain: float = paper.NONLINEARITY_LOW_STRAIN,
    min_points: int = paper.NONLINEARITY_MIN_POINTS,
) -> RcOnset:
    """The first strain where the electrode resistance bends the reading beyond n σ.

    The RC correction's size e(ε) = C_s − C_p is the part of the raw reading's departure
    from a straight line that the electrode resistance causes (the geometry's own curvature
    is common to C_s and C_p and cancels). Its residual from a line fitted over the low
    strains (``strain <= low_strain``), r(ε) = e(ε) − (a + b ε), is compared with σ, the
    scatter (standard deviation, 2 degrees of freedom for the line) of the RC-corrected C_s
    about its own line over the same strains: the meter's noise and the timing's, as the
    readings hold them. The onset is the first strain, readings ordered by strain, of a run
    of ``min_points`` readings with r > n σ. A constant loss (tan δ) scales C, and a
    constant (the tabs) shifts it: the line absorbs both, so C_s may be given with the tabs
    subtracted.

    Parameters
    ----------
    strain : array-like
        Strain of each reading [-] (a loading ramp; any order).
    c_raw, c_series : array-like
        The meter's Cp [F] and its RC-corrected C_s (:func:`series_capacitance`) [F]; with
        no correction (``c_series`` = ``c_raw``) there is no onset.
    n_sigma : float
        n [-] (:data:`stretchcap.paper.NONLINEARITY_SIGMA`).
    low_strain : float
        Upper end of the low strains [-] (:data:`~stretchcap.paper.NONLINEARITY_LOW_STRAIN`).
    min_points : int
        Readings in the run (:data:`~stretchcap.paper.NONLINEARITY_MIN_POINTS`).

    Returns
    -------
    RcOnset

    Raises
    ------
    StretchcapError
        Mismatched lengths, n σ not > 0, or fewer than 3 finite readings at low strain.
    """
    e = np.asarray(strain, dtype=float).ravel()
    raw = np.asarray(c_raw, dtype=float).ravel()
    cs = np.asarray(c_series, dtype=float).ravel()
    if not e.size == raw.size == cs.size:
        raise StretchcapError(f"strain, c_raw, c_series: lengths {e.size}, {raw.size}, {cs.size}")
    if not n_sigma > 0:
        raise StretchcapError(f"n_sigma {n_sigma!r}: must be > 0")
    ok = np.isfinite(e) & np.isfinite(raw) & np.isfinite(cs)
    low = ok & (e <= low_strain)
    if low.sum() < 3:
        raise StretchcapError(
            f"{int(low.sum())} finite readings up to {100 * low_strain:g} % strain: need at least "
            "3 for the low-strain line of the fit range's onset"
        )
    line = np.polyval(np.polyfit(e[low], cs[low], 1), e[low])
    scatter = float(np.std(cs[low] - line, ddof=2))
    effect = cs - raw
    residual = np.full(e.shape, np.nan)
    residual[ok] = effect[ok] - np.polyval(np.polyfit(e[low], effect[low], 1), e[ok])
    order = np.flatnonzero(ok)[np.argsort(e[ok], kind="stable")]
    beyond = residual[order] > n_sigma * scatter
    run = np.convolve(beyond.astype(int), np.ones(min_points, dtype=int), "valid") == min_points
    start = np.flatnonzero(run)
    onset = float(e[order[start[0]]]) if start.size else float("nan")
    return RcOnset(onset, scatter, float(n_sigma), residual)


def _beyond_running_median(
    values: np.ndarray, times: np.ndarray, window: int, per_median: float, constant: float
) -> np.ndarray:
    """Readings farther from the running median of ``window`` readings than
    (``per_median`` × abs(median) + ``constant``) × Δt, Δt the window's half span [s].

    Only finite (time, value) pairs take part (the window runs over them; at the ends it
    repeats the end reading, as :func:`scipy.ndimage.median_filter` ``mode="nearest"``).
    Most readings of a log cannot be that far: the median is one of the window's readings,
    so abs(v − median) is at most R, the sum of abs(steps) inside the window, and
    abs(median) ≥ abs(v) − R. Only readings with 2 R > (``per_median`` × (abs(v) − R) +
    ``constant``) × Δt (the factor 2, and R taken a little long, are room for rounding) get
    their median, exactly; a log where most do is filtered whole. One pass per operation,
    three arrays of the log's length.
    """
    v = np.asarray(values, dtype=float)
    t = np.asarray(times, dtype=float)
    # a finite sum has no NaN or infinity in it (one that overflows is looked at element-wise)
    with np.errstate(over="ignore", invalid="ignore"):
        every = bool(np.isfinite(v.sum()) and np.isfinite(t.sum()))
    idx = None if every else np.flatnonzero(np.isfinite(v) & np.isfinite(t))
    n = v.size if idx is None else idx.size
    h = window // 2  # the window runs from h readings behind to h ahead, clamped at the ends
    beyond = np.zeros(v.shape, dtype=bool)
    if n < window or h == 0:
        return beyond
    vf, tf = (v, t) if idx is None else (v[idx], t[idx])  # all finite: no copies
    if _none_can_be_far(vf, tf, h, per_median, constant):
        return beyond
    half = _across(tf, h, np.empty(n))
    half *= 0.5
    work = np.empty(n)  # the steps' running sum, then the bound
    work[0] = 0.0
    with np.errstate(over="ignore", invalid="ignore"):  # steps of 1e308: looked at below
        np.subtract(vf[1:], vf[:-1], out=work[1:])
        np.abs(work, out=work)
        np.cumsum(work, out=work)
    rows = None  # every reading looked at: where the steps overflow
    if np.isfinite(work[-1]):
        reach = _across(work, h, np.empty(n))  # R of each reading
        reach += 4.0 * n * np.finfo(float).eps * work[-1]  # the running sum's rounding
        np.abs(vf, out=work)
        work -= reach  # below abs(median); where negative, the reading is looked at
        work *= per_median
        work += constant
        work *= half
        reach *= 2.0
        rows = np.flatnonzero(reach > work)
    del work
    if rows is None or rows.size > n // 8:  # a noisy log: one filter over it all
        import scipy.ndimage

        rows = np.arange(n)
        med = scipy.ndimage.median_filter(vf, size=window, mode="nearest")
    else:
        spans = np.clip(rows[:, None] + np.arange(-h, h + 1), 0, n - 1)
        med = np.median(vf[spans], axis=1)  # an odd count: the middle reading, exactly
    far = np.abs(vf[rows] - med) > (per_median * np.abs(med) + constant) * half[rows]
    beyond[rows[far] if idx is None else idx[rows[far]]] = True
    return beyond


def _none_can_be_far(
    v: np.ndarray, t: np.ndarray, h: int, per_median: float, constant: float
) -> bool:
    """Whether the whole log passes at once (reductions only): no window's steps add up to
    more than 2h × the largest step, abs(median) is at least the smallest abs(v) less that,
    and Δt is at least h/2 × the smallest time step (a window spans h steps or more), so no
    reading is beyond :func:`_beyond_running_median`'s bound when twice that sum is below
    the smallest bound."""
    if per_median < 0 or constant < 0:
        return False
    with np.errstate(over="ignore", invalid="ignore"):
        steps = np.diff(v)
        reach = 2 * h * max(float(steps.max()), -float(steps.min()))
        del steps
        low, high = float(v.min()), float(v.max())
        smallest = 0.0 if low <= 0.0 <= high else min(abs(low), abs(high))
        span = 0.5 * h * float(np.diff(t).min())
        bound = (per_median * max(smallest - reach, 0.0) + constant) * max(span, 0.0)
        return bool(4.0 * reach < bound)  # twice the sum against half the bound: rounding


def _across(a: np.ndarray, h: int, out: np.ndarray) -> np.ndarray:
    """``a[i + h] − a[i − h]`` for each i, the indices clamped to the array, into ``out``."""
    n = a.size
    np.subtract(a[2 * h :], a[: n - 2 * h], out=out[h : n - h])
    np.subtract(a[h : 2 * h], a[0], out=out[:h])
    np.subtract(a[-1], a[n - 2 * h : n - h], out=out[n - h :])
    return out


def impossible_capacitance_steps(
    capacitance: ArrayLike,
    time: ArrayLike,
    max_strain_rate: float,
    *,
    gauge_factor: float = paper.MAX_GAUGE_FACTOR,
    margin: float = paper.STEP_MARGIN,
    window: int = paper.SPIKE_WINDOW,
) -> np.ndarray:
    """Readings whose change no strain in the test could cause (spikes).

    A reading is impossible when it leaves the running median of ``window`` readings by
    more than a test can change C in the window's half span Δt:
    abs(C − median) > abs(median) × ``gauge_factor`` × ``max_strain_rate`` × Δt ×
    ``margin``.

    Parameters
    ----------
    capacitance : array_like
        Readings [F] (NaN readings are skipped).
    time : array_like
        Their times [s].
    max_strain_rate : float
        The test's largest strain rate [1/s] (readers that do not know it use
        :data:`stretchcap.paper.READER_MAX_STRAIN_RATE`).
    gauge_factor, margin : float
        The largest gauge factor [-] and the margin [-] (:mod:`stretchcap.paper`).
    window : int
        Readings in the running median (odd).

    Returns
    -------
    numpy.ndarray of bool
        True where the reading is impossible.
    """
    if not max_strain_rate > 0:
        raise StretchcapError(f"max_strain_rate {max_strain_rate!r}: must be > 0 [1/s]")
    per_median = gauge_factor * max_strain_rate * margin
    return _beyond_running_median(
        np.asarray(capacitance), np.asarray(time), window, per_median, 0.0
    )


def impossible_extension_steps(
    extension: ArrayLike,
    time: ArrayLike,
    max_speed: float = paper.MAX_CROSSHEAD_SPEED,
    *,
    margin: float = paper.STEP_MARGIN,
    window: int = paper.SPIKE_WINDOW,
) -> np.ndarray:
    """Extension samples whose jump the crosshead could not make.

    abs(x − running median) > ``max_speed`` × Δt × ``margin``, Δt the window's half span [s].

    Parameters
    ----------
    extension : array_like
        Extension [m].
    time : array_like
        Its times [s].
    max_speed : float
        The largest crosshead speed [m/s].

    Returns
    -------
    numpy.ndarray of bool
        True where the sample is impossible.
    """
    if not max_speed > 0:
        raise StretchcapError(f"max_speed {max_speed!r}: must be > 0 [m/s]")
    return _beyond_running_median(
        np.asarray(extension), np.asarray(time), window, 0.0, max_speed * margin
    )
