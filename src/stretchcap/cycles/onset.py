"""The clock offset of a periodic test, anchored at the onset of motion.

On a periodic profile the cross-correlation of :func:`stretchcap.sync.estimate_offset` has
one peak per period; :func:`anchored_offset` anchors the offset instead at the end of the
first dwell (or pre-load), the onset of motion, seen on both clocks.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap._arrays import as_float_array
from stretchcap.cycles.segment import segment
from stretchcap.errors import StretchcapError
from stretchcap.sync import OffsetEstimate

__all__ = ["motion_onset", "anchored_offset"]


def _hinge(t: np.ndarray, a: float, b: float, c: float, t0: float) -> np.ndarray:
    u = np.maximum(0.0, t - t0)
    out: np.ndarray = a + u * (b + c * u)
    return out


def _hinge_design(t: np.ndarray, t0: float) -> np.ndarray:
    u = np.maximum(0.0, t - t0)
    return np.column_stack((np.ones_like(t), u, u * u))


def motion_onset(
    time: ArrayLike, signal: ArrayLike, window: float = paper.CYCLE_ONSET_WINDOW
) -> tuple[float, float]:
    """Time [s] the record leaves its first dwell, and its standard error [s].

    A hinge y = a + b u + c u², u = max(0, t − t0) (the quadratic term takes up a curved
    response such as C(ε) or a lagging one) is fitted by least squares
    (:func:`scipy.optimize.curve_fit`) to the readings from the start up to the first time
    the signal has covered ``window`` of its rise to the first peak; t0 is started from the
    best reading on a grid.
    """
    t = as_float_array(time, "time").ravel()
    y = as_float_array(signal, "signal").ravel()
    seg = segment(y)
    p = int(seg.peaks[0]) if seg.peaks.size else int(np.argmax(y))
    lo = float(np.percentile(y[: p + 1], 5))
    reach = np.flatnonzero(y[: p + 1] >= lo + window * (y[p] - lo))
    end = int(reach[0]) if reach.size else p
    if end < 5:
        raise StretchcapError("the record starts moving at once: no dwell to anchor the clock")
    tw, yw = t[: end + 1], y[: end + 1]
    ssr = []
    for t0 in tw[1:-2]:
        x = _hinge_design(tw, t0)
        ssr.append(np.sum((yw - x @ np.linalg.lstsq(x, yw, rcond=None)[0]) ** 2))
    t0 = float(tw[1 + int(np.argmin(ssr))])
    a, b, c = np.linalg.lstsq(_hinge_design(tw, t0), yw, rcond=None)[0]
    popt, pcov = scipy.optimize.curve_fit(_hinge, tw, yw, p0=(a, b, c, t0))
    return float(popt[3]), float(np.sqrt(pcov[3, 3]))


def anchored_offset(
    tensile_time: ArrayLike, strain: ArrayLike, host_time: ArrayLike, capacitance: ArrayLike
) -> OffsetEstimate:
    """Clock offset τ [s] (host time at tensile time 0) from the onset of motion on each clock.

    τ = t0_host − t0_tensile (:func:`motion_onset` of the capacitance on the host clock and
    of the strain on the tensile clock), with the two standard errors added in quadrature.
    ``method="onset"``.
    """
    t_tensile, s_tensile = motion_onset(tensile_time, strain)
    t_host, s_host = motion_onset(host_time, capacitance)
    return OffsetEstimate(
        offset_s=t_host - t_tensile, offset_std_s=float(np.hypot(s_tensile, s_host)), method="onset"
    )
