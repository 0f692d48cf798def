"""One time base per test: the tensile clock.

The Bluehill log's ``time_s`` is the tensile clock (0 at the start of the test). The LCR
log and the frame times are on the host computer's clock. With an offset τ (the host time
at tensile time 0, the manifest's ``clock_offset_s``) and an optional linear drift δ,

.. math::

    t_\\mathrm{tensile} = (t_\\mathrm{host} - \\tau)(1 + \\delta)                 (T1)

and the axial strain is ε = ΔL / L0 (T2), with ΔL the Bluehill extension (zeroed by
Bluehill at the start of the test) and L0 the stretchable length after precycling.

Estimating τ (:func:`estimate_offset`) matches the series capacitance Cp (1 + D²) where
the log has D (a sagging Cp is not a single-valued function of extension), in two steps:

1. *coarse*: both records are resampled on one grid (step: the finer median sample
   interval), smoothed, differentiated and normalized; the cross-correlation of dC/dt with
   dΔL/dt (overlap-normalized) peaks at the offset, refined between samples by a parabola
   through the peak and its neighbours;
2. *fine*: a least-squares fit of C(t_host) = Σ_k a_k P_k(ΔL(t)) with t from (T1)
   over (τ[, δ]) (the linear coefficients a_k projected out), P_k Legendre polynomials
   up to degree 7 in the extension scaled to [−1, 1]. Any smooth, single-valued C(ΔL)
   fits, such as a linear sensor whose Cp sags at large strain, so the offset is set by
   the corners of the motion (start, stop, reversal), not by an assumed C(ε). Hysteresis
   between loading and unloading (C lagging ΔL) is indistinguishable from a shift and
   biases τ; so does a C that falls steeply with strain.

Before both steps, isolated outliers of either record (a reading far from its running
median, ``_without_outliers``) are left out, so a single spike moves τ by far less
than 10 ms.

The uncertainty ``offset_std_s`` is the standard error of τ from that fit's Jacobian,
scaled by the residual variance and inflated by (1 + r1)/(1 − r1), r1 the lag-1
autocorrelation of the residuals (an AR(1) effective sample size), since residuals of a
real test are not independent.

Drift is only weakly determined by one stretch (on virtual-lab tests its standard error is
≈ 10⁻³, far above a real clock's 10⁻⁵): fit it only over long or repeated motions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import scipy.ndimage
import scipy.optimize
from numpy.polynomial import legendre
from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap.errors import ConvergenceError, StretchcapError
from stretchcap.measurement import series_capacitance

__all__ = [
    "OffsetEstimate",
    "SyncedTest",
    "estimate_offset",
    "offset_from_event",
    "fracture_time",
    "align",
]

_MAX_GRID = 400_000
_DEGREE = 7  # degree of the Legendre series C(ΔL) in the refinement


@dataclass(frozen=True)
class OffsetEstimate:
    """A clock offset τ [s] (host time at tensile time 0) and drift δ [-], Eq (T1)."""

    offset_s: float
    offset_std_s: float
    drift: float = 0.0
    drift_std: float = 0.0
    correlation: float = float("nan")
    method: str = "given"

    def to_tensile(self, t_host: ArrayLike) -> np.ndarray:
        """Host times [s] on the tensile clock, Eq (T1)."""
        return (np.asarray(t_host, dtype=float) - self.offset_s) * (1.0 + self.drift)

    def to_host(self, t_tensile: ArrayLike) -> np.ndarray:
        """Tensile times [s] on the host clock (inverse of Eq T1)."""
        return np.asarray(t_tensile, dtype=float) / (1.0 + self.drift) + self.offset_s


@dataclass(frozen=True)
class SyncedTest:
    """A test on the tensile clock.

    Attributes
    ----------
    lcr : pandas.DataFrame or None
        The LCR readings within the tensile record: ``time_s`` (tensile clock),
        ``host_time_s``, ``extension_m``, ``strain`` and the LCR columns
        (``capacitance_f``, ``dissipation``, ...), plus ``load_n`` when logged.
    frames : pandas.DataFrame or None
        Per frame: ``frame``, ``time_s`` (tensile clock), ``host_time_s``, ``extension_m``,
        ``strain`` (NaN outside the tensile record) and the LCR columns interpolated at the
        frame's host time (NaN outside the LCR record).
    offset : OffsetEstimate
        The offset used and its uncertainty (std 0 when given).
    l0_m : float
        L0 [m].
    """

    lcr: pd.DataFrame | None
    frames: pd.DataFrame | None
    offset: OffsetEstimate
    l0_m: float

    @property
    def offset_s(self) -> float:
        """τ [s]."""
        return self.offset.offset_s

    @property
    def offset_std_s(self) -> float:
        """Standard uncertainty of τ [s]."""
        return self.offset.offset_std_s


def _series(df: pd.DataFrame, column: str, what: str) -> tuple[np.ndarray, np.ndarray]:
    """Finite (time_s, column) pairs, sorted, with repeated times averaged."""
    for col in ("time_s", column):
        if col not in df:
            raise StretchcapError(f"{what}: no {col!r} column (has {', '.join(map(str, df))})")
    table = df[["time_s", column]].astype(float)
    table = table[np.isfinite(table.to_numpy()).all(axis=1)]
    pair = table.groupby("time_s", sort=True)[column].mean()
    if pair.size < 3:
        raise StretchcapError(f"{what}: fewer than 3 finite {column} readings")
    return pair.index.to_numpy(dtype=float), pair.to_numpy(dtype=float)


def _without_outliers(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The readings without isolated outliers (a Hampel filter), so one spike cannot move τ.

    A reading is left out when it is further from the running median of
    :data:`~stretchcap.paper.SPIKE_WINDOW` readings than both
    :data:`~stretchcap.paper.SYNC_OUTLIER_SIGMAS` robust standard deviations of the noise
    (1.4826 × the median |second difference| / √6) and :data:`~stretchcap.paper.SYNC_OUTLIER_FLOOR` of the signal's range.
    """
    if y.size < 4 * paper.SPIKE_WINDOW:
        return t, y
    dev = np.abs(y - scipy.ndimage.median_filter(y, size=paper.SPIKE_WINDOW, mode="nearest"))
    # the noise from second differences (a ramp's median filter has no residual to measure)
    sigma = 1.4826 * float(np.median(np.abs(np.diff(y, 2)))) / np.sqrt(6.0)
    span = float(np.percentile(y, 99) - np.percentile(y, 1))
    keep = dev <= max(paper.SYNC_OUTLIER_SIGMAS * sigma, paper.SYNC_OUTLIER_FLOOR * span)
    return t[keep], y[keep]


def _grid_signal(t: np.ndarray, y: np.ndarray, dt: float, window: int) -> tuple[float, np.ndarray]:
    """Start time and the normalized derivative of y resampled every dt."""
    grid = np.arange(t[0], t[-1], dt)
    y = np.interp(grid, t, y)
    d = np.gradient(scipy.ndimage.uniform_filter1d(y, window, mode="nearest"), dt)
    sd = d.std()
    if not sd > 0:
        raise StretchcapError("a signal does not change in time: nothing to correlate")
    return float(grid[0]), (d - d.mean()) / sd


def _coarse_offset(
    te: np.ndarray,
    xe: np.ndarray,
    tc: np.ndarray,
    yc: np.ndarray,
    max_offset_s: float | None,
    min_overlap: float,
) -> tuple[float, float, float]:
    """Offset from the cross-correlation peak of the derivatives; (τ, peak value, dt)."""
    import scipy.signal  # it imports scipy.stats: only where samples are synchronised

    dt = min(np.median(np.diff(te)), np.median(np.diff(tc)))
    span = max(te[-1] - te[0], tc[-1] - tc[0])
    dt = max(dt, span / _MAX_GRID)
    window = max(3, int(round(5 * max(np.median(np.diff(te)), np.median(np.diff(tc))) / dt)))
    e0, de = _grid_signal(te, xe, dt, window)
    c0, dc = _grid_signal(tc, yc, dt, window)
    corr = scipy.signal.correlate(dc, de, mode="full", method="fft")
    lags = scipy.signal.correlation_lags(dc.size, de.size, mode="full")
    overlap = scipy.signal.correlate(np.ones(dc.size), np.ones(de.size), mode="full", method="fft")
    ok = overlap >= min_overlap * min(dc.size, de.size)
    offsets = c0 - e0 + lags * dt
    if max_offset_s is not None:
        ok &= np.abs(offsets) <= max_offset_s
    if not ok.any():
        raise StretchcapError(
            "records do not overlap in time for any offset allowed "
            f"(max_offset_s={max_offset_s}, min_overlap={min_overlap})"
        )
    r = np.where(ok, corr / np.maximum(overlap, 1.0), -np.inf)
    k = int(np.argmax(r))
    shift = 0.0
    if 0 < k < r.size - 1 and np.isfinite(r[k - 1]) and np.isfinite(r[k + 1]):
        denom = r[k - 1] - 2 * r[k] + r[k + 1]
        shift = 0.5 * (r[k - 1] - r[k + 1]) / denom if denom < 0 else 0.0
    return float(offsets[k] + shift * dt), float(r[k]), float(dt)


def _projected_residuals(
    theta: np.ndarray, te: np.ndarray, xe: np.ndarray, tc: np.ndarray, yc: np.ndarray
) -> np.ndarray:
    drift = theta[1] if theta.size > 1 else 0.0
    x = np.interp((tc - theta[0]) * (1.0 + drift), te, xe)
    lo, hi = xe.min(), xe.max()
    v = legendre.legvander((2.0 * x - lo - hi) / max(hi - lo, np.finfo(float).tiny), _DEGREE)
    coef, *_ = np.linalg.lstsq(v, yc, rcond=None)
    return yc - v @ coef


def estimate_offset(
    tensile_df: pd.DataFrame,
    lcr_df: pd.DataFrame,
    *,
    signal: str = "capacitance_f",
    reference: str = "extension_m",
    max_offset_s: float | None = None,
    fit_drift: bool = False,
    min_overlap: float = 0.3,
    series_correction: bool = True,
) -> OffsetEstimate:
    """Estimate the host-clock offset (and drift) by matching capacitance to extension.

    Parameters
    ----------
    tensile_df : pandas.DataFrame
        ``time_s`` [s] (tensile clock) and ``reference`` (default ``extension_m`` [m]).
    lcr_df : pandas.DataFrame
        ``time_s`` [s] (host clock) and ``signal`` (default ``capacitance_f`` [F]).
    max_offset_s : float, optional
        Largest ``|τ|`` [s] to consider: it bounds both the coarse search and the
        least-squares refinement. A refined offset that ends on that bound is refused
        (:class:`StretchcapError`): the records' best match lies outside the window, so the
        window (a start marker's prior, for instance) and the records disagree.
    fit_drift : bool, default False
        Also fit the linear drift δ of Eq (T1).
    min_overlap : float, default 0.3
        Fraction of the shorter record that must overlap at a candidate offset.
    series_correction : bool, default True
        With ``signal="capacitance_f"`` and a ``dissipation`` column, match the series
        capacitance Cp (1 + D²) (:func:`stretchcap.measurement.series_capacitance`): a
        parallel-model Cp that sags (and falls) at large strain would otherwise not be a
        single-valued function of the extension. Turn off for a Cs-D log.

    Returns
    -------
    OffsetEstimate
        ``method="xcorr+lsq"``; ``correlation`` is the peak of the overlap-normalized
        correlation of the standardized derivatives (about 1 for a clear match; it can
        exceed 1 slightly where the overlap holds more motion than the records' average).

    Raises
    ------
    StretchcapError
        Missing columns, constant signals, records that cannot overlap, an offset on the
        ``max_offset_s`` bound.
    ConvergenceError
        The least-squares refinement failed.
    """
    te, xe = _series(tensile_df, reference, "tensile record")
    if series_correction and signal == "capacitance_f" and "dissipation" in lcr_df:
        lcr_df = lcr_df.assign(
            capacitance_f=series_capacitance(lcr_df["capacitance_f"], lcr_df["dissipation"])
        )
    tc, yc = _series(lcr_df, signal, "LCR record")
    te, xe = _without_outliers(te, xe)
    tc, yc = _without_outliers(tc, yc)
    tau0, peak, dt = _coarse_offset(te, xe, tc, yc, max_offset_s, min_overlap)
    return _refined_offset(te, xe, tc, yc, tau0, peak, dt, fit_drift, max_offset_s)


def _refined_offset(
    te: np.ndarray,
    xe: np.ndarray,
    tc: np.ndarray,
    yc: np.ndarray,
    tau0: float,
    peak: float,
    dt: float,
    fit_drift: bool,
    max_offset_s: float | None = None,
) -> OffsetEstimate:
    """Least-squares refinement of the coarse offset ``tau0`` [s] (and the drift), Eq (T1),
    held to ``|τ| ≤ max_offset_s`` where given.

    The standard errors are inflated by (1 + r1)/(1 − r1) for the lag-1 autocorrelation
    r1 of the residuals.
    """
    margin = 10 * dt
    inside = (tc - tau0 > te[0] + margin) & (tc - tau0 < te[-1] - margin)
    if inside.sum() < 10:
        raise StretchcapError("records overlap in fewer than 10 LCR readings at the best offset")
    tci, yci = tc[inside], yc[inside]
    scale = np.std(yci) or 1.0
    theta0 = np.array([tau0, 0.0]) if fit_drift else np.array([tau0])
    bound = np.inf if max_offset_s is None else float(max_offset_s)
    res = scipy.optimize.least_squares(
        _projected_residuals,
        theta0,
        args=(te, xe, tci, yci / scale),
        x_scale=np.array([dt, 1e-4])[: theta0.size],
        diff_step=np.array([dt * 1e-3 / max(abs(tau0), 1.0), 1e-6])[: theta0.size],
        bounds=(
            np.array([-bound, -np.inf])[: theta0.size],
            np.array([bound, np.inf])[: theta0.size],
        ),
    )
    if not res.success:
        raise ConvergenceError(f"offset refinement did not converge: {res.message}")
    if np.isfinite(bound) and abs(res.x[0]) >= bound - 1e-3 * dt:
        raise StretchcapError(
            f"the clock offset's best match lies on the bound |τ| = {bound:g} s of the window "
            "searched: the records' match lies outside it (for a start marker: "
            "clock_offset_guess_s and the logs disagree; widen clock_offset_window_s or give "
            "clock_offset_s)"
        )
    r = res.fun
    dof = r.size - theta0.size - 3
    s2 = float(r @ r / dof)
    r1 = float(np.clip(np.corrcoef(r[:-1], r[1:])[0, 1], 0.0, 0.99)) if r.size > 3 else 0.0
    jtj = res.jac.T @ res.jac
    try:
        cov = np.linalg.inv(jtj) * s2 * (1 + r1) / (1 - r1)
    except np.linalg.LinAlgError:
        raise ConvergenceError("offset is not determined by the data (singular Jacobian)") from None
    std = np.sqrt(np.diag(cov))
    return OffsetEstimate(
        offset_s=float(res.x[0]),
        offset_std_s=float(std[0]),
        drift=float(res.x[1]) if fit_drift else 0.0,
        drift_std=float(std[1]) if fit_drift else 0.0,
        correlation=peak,
        method="xcorr+lsq",
    )


def offset_from_event(
    tensile_time_s: float,
    host_before_s: float,
    host_after_s: float,
    tensile_time_std_s: float = 0.0,
) -> OffsetEstimate:
    """Offset from one event seen on both clocks, e.g. a fracture.

    The event happened at ``tensile_time_s`` on the tensile clock, and between two host
    observations (the last frame before and the first frame showing it). With the event
    uniformly likely within that interval, τ = (before + after)/2 − t_event with standard
    uncertainty sqrt((after − before)²/12 + σ_t²).
    """
    if not host_after_s > host_before_s:
        raise StretchcapError(
            f"host_after_s {host_after_s!r} must be later than host_before_s {host_before_s!r}"
        )
    width = host_after_s - host_before_s
    return OffsetEstimate(
        offset_s=float(0.5 * (host_before_s + host_after_s) - tensile_time_s),
        offset_std_s=float(np.hypot(width / np.sqrt(12.0), tensile_time_std_s)),
        method="event",
    )


def fracture_time(tensile_df: pd.DataFrame, column: str = "load_n", fraction: float = 0.5) -> float:
    """Time [s] of fracture: the first reading after the peak load below ``fraction`` × peak.

    Raises
    ------
    StretchcapError
        The load never falls that far after its peak (no fracture in the record).
    """
    t, load = _series(tensile_df, column, "tensile record")
    k = int(np.argmax(load))
    after = np.flatnonzero(load[k:] < fraction * load[k])
    if not after.size:
        raise StretchcapError(
            f"{column} never falls below {fraction:g} × its peak after it: no fracture"
        )
    return float(t[k + after[0]])


def align(
    tensile_df: pd.DataFrame,
    lcr_df: pd.DataFrame | None = None,
    frame_times_df: pd.DataFrame | None = None,
    *,
    l0_m: float,
    clock_offset_s: float | None = None,
    offset: OffsetEstimate | None = None,
    **estimate_kwargs: Any,
) -> SyncedTest:
    """Put the LCR readings and the frames on the tensile clock, with strain.

    Parameters
    ----------
    tensile_df : pandas.DataFrame
        ``time_s`` [s] and ``extension_m`` [m] (``load_n`` carried when present).
    lcr_df : pandas.DataFrame, optional
        ``time_s`` [s] on the host clock and the LCR columns.
    frame_times_df : pandas.DataFrame, optional
        ``frame`` and ``time_s`` [s] on the host clock (:func:`stretchcap.io.read_frame_times`
        or ``FrameSequence.table()``).
    l0_m : float
        L0, the stretchable length after precycling [m], Eq (T2).
    clock_offset_s : float, optional
        τ [s] from the manifest; used as given (uncertainty 0).
    offset : OffsetEstimate, optional
        An offset found otherwise (:func:`offset_from_event`, an earlier estimate).
    **estimate_kwargs
        Passed to :func:`estimate_offset` when neither offset is given.

    Raises
    ------
    StretchcapError
        L0 not > 0, no offset and no LCR log to estimate it from, or LCR readings / frames
        that do not overlap the tensile record in time.
    """
    if not l0_m > 0:
        raise StretchcapError(f"l0_m {l0_m!r}: must be > 0 [m]")
    if clock_offset_s is not None:
        offset = OffsetEstimate(float(clock_offset_s), 0.0, method="given")
    elif offset is None:
        if lcr_df is None:
            raise StretchcapError("no clock offset given and no LCR log to estimate it from")
        offset = estimate_offset(tensile_df, lcr_df, **estimate_kwargs)
    te, xe = _series(tensile_df, "extension_m", "tensile record")
    load = _series(tensile_df, "load_n", "tensile record") if "load_n" in tensile_df else None
    record = _TensileRecord(te, xe, load, float(l0_m))
    lcr = None if lcr_df is None else _lcr_on_tensile(lcr_df, offset, record)
    frames = None
    if frame_times_df is not None:
        frames = _frames_on_tensile(frame_times_df, lcr_df, offset, record)
    return SyncedTest(lcr, frames, offset, float(l0_m))


@dataclass(frozen=True)
class _TensileRecord:
    """The tensile record :func:`align` interpolates: time [s], extension [m], load, L0 [m]."""

    te: np.ndarray
    xe: np.ndarray
    load: tuple[np.ndarray, np.ndarray] | None
    l0_m: float

    def mechanics(self, t_tensile: np.ndarray) -> dict[str, np.ndarray]:
        """Extension, strain (Eq T2) and load at tensile times, NaN outside the record."""
        te, xe = self.te, self.xe
        inside = (t_tensile >= te[0]) & (t_tensile <= te[-1])
        ext = np.where(inside, np.interp(t_tensile, te, xe), np.nan)
        out = {"extension_m": ext, "strain": ext / self.l0_m}
        if self.load is not None:
            out["load_n"] = np.where(inside, np.interp(t_tensile, *self.load), np.nan)
        return out


def _lcr_on_tensile(
    lcr_df: pd.DataFrame, offset: OffsetEstimate, record: _TensileRecord
) -> pd.DataFrame:
    """The LCR readings inside the tensile record, on its clock, with the mechanics."""
    te = record.te
    host = lcr_df["time_s"].to_numpy(dtype=float)
    tt = offset.to_tensile(host)
    inside = (tt >= te[0]) & (tt <= te[-1])
    if not inside.any():
        raise StretchcapError(_no_overlap("LCR log", host, tt, te))
    lcr = pd.DataFrame({"time_s": tt[inside], "host_time_s": host[inside]})
    for key, values in record.mechanics(tt[inside]).items():
        lcr[key] = values
    for col in lcr_df.columns.drop("time_s"):
        lcr[col] = lcr_df[col].to_numpy()[inside]
    return lcr


def _frames_on_tensile(
    frame_times_df: pd.DataFrame,
    lcr_df: pd.DataFrame | None,
    offset: OffsetEstimate,
    record: _TensileRecord,
) -> pd.DataFrame:
    """Every frame on the tensile clock, with the mechanics and the LCR signals at it."""
    te = record.te
    host = frame_times_df["time_s"].to_numpy(dtype=float)
    tt = offset.to_tensile(host)
    if not np.any((tt >= te[0]) & (tt <= te[-1])):
        raise StretchcapError(_no_overlap("frames", host, tt, te))
    frames = pd.DataFrame(
        {"frame": frame_times_df["frame"].to_numpy(), "time_s": tt, "host_time_s": host}
    )
    for key, values in record.mechanics(tt).items():
        frames[key] = values
    if lcr_df is not None:
        for col in lcr_df.columns.drop("time_s"):
            if pd.api.types.is_numeric_dtype(lcr_df[col]) and col != "status":
                frames[col] = _interp_inside(host, *_series(lcr_df, col, "LCR record"))
    return frames


def _interp_inside(x: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    return np.where((x >= xp[0]) & (x <= xp[-1]), np.interp(x, xp, fp), np.nan)


def _no_overlap(what: str, host: np.ndarray, tt: np.ndarray, te: np.ndarray) -> str:
    return (
        f"records do not overlap in time: the {what} spans host {np.nanmin(host):g}–"
        f"{np.nanmax(host):g} s = tensile {np.nanmin(tt):g}–{np.nanmax(tt):g} s, the tensile "
        f"record {te[0]:g}–{te[-1]:g} s"
    )
