"""Strain read back on both branches, and the clock offset of a periodic test.

A sensor with hysteresis gives a different capacitance at the same strain on loading and on
unloading, so one calibration (usually the loading branch) misreads the other branch.
:class:`BranchModels` holds one :func:`~stretchcap.calibration.calibrate` model per branch
and chooses the branch from the direction in which the capacitance changes in a stream
(C rises with strain, so a rise is loading).

On a periodic profile the cross-correlation of :func:`stretchcap.sync.estimate_offset` has
one peak per period; :func:`anchored_offset` anchors the offset instead at the end of the
first dwell (or pre-load), the onset of motion, seen on both clocks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from stretchcap import paper
from stretchcap._arrays import as_float_array
from stretchcap.calibration import CalibratedModel, StrainReading, calibrate
from stretchcap.cycles.segment import segment
from stretchcap.errors import StretchcapError
from stretchcap.sync import OffsetEstimate

__all__ = [
    "BranchModels",
    "calibrate_branches",
    "stream_branches",
    "motion_onset",
    "anchored_offset",
]

BRANCHES = ("loading", "unloading")


def stream_branches(capacitance: Any, deadband: float = 0.0) -> np.ndarray:
    """The branch of each reading of a stream, from the direction of change of C.

    A reading more than ``deadband`` [F] above the last turning level is loading, more than
    ``deadband`` below it unloading; otherwise the branch stays what it was (the first
    readings: loading).
    """
    c = as_float_array(capacitance, "capacitance").ravel()
    out = np.empty(c.size, dtype=object)
    branch, anchor = "loading", c[0] if c.size else 0.0
    for i, v in enumerate(c):
        if v > anchor + deadband:
            branch = "loading"
        elif v < anchor - deadband:
            branch = "unloading"
        anchor = max(anchor, v) if branch == "loading" else min(anchor, v)
        out[i] = branch
    return out.astype(str)


@dataclass(frozen=True)
class BranchModels:
    """A calibrated model per branch (:func:`calibrate_branches`)."""

    loading: CalibratedModel
    unloading: CalibratedModel

    def strain(self, capacitance: Any, branch: str = "loading") -> StrainReading:
        """Strain [-] read from ``capacitance`` [F] by one branch's model, with its band."""
        if branch not in BRANCHES:
            raise StretchcapError(f"branch = {branch!r}: expected 'loading' or 'unloading'")
        model: CalibratedModel = getattr(self, branch)
        return model.strain(capacitance)

    def read_stream(self, capacitance: Any, deadband: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(strain [-], branch) of each reading of a stream in time order (branch chosen by
        :func:`stream_branches`)."""
        c = as_float_array(capacitance, "capacitance").ravel()
        branch = stream_branches(c, deadband)
        eps = np.where(
            branch == "loading",
            self.loading.exact_strain(c),
            self.unloading.exact_strain(c),
        )
        return eps, branch


def calibrate_branches(
    strain: Any,
    capacitance: Any,
    direction: Any,
    groups: Any = None,
    design: str = "calibrated",
    **kwargs: Any,
) -> BranchModels:
    """One :func:`~stretchcap.calibration.calibrate` model per branch.

    Parameters
    ----------
    strain, capacitance : array_like
        Readings [-], [F].
    direction : array_like of str
        ``"loading"`` or ``"unloading"`` per reading.
    groups : array_like, optional
        Trial labels (the bootstrap is over trials).
    design : str
        The models are named ``<design>-loading`` and ``<design>-unloading``.
    **kwargs
        Passed to :func:`~stretchcap.calibration.calibrate` (``degree``, ``n_boot``, ...).
    """
    eps = as_float_array(strain, "strain").ravel()
    c = as_float_array(capacitance, "capacitance").ravel()
    d = np.asarray(direction).ravel()
    g = None if groups is None else np.asarray(groups).ravel()
    for name in BRANCHES:
        if not np.any(d == name):
            raise StretchcapError(f"no {name} readings to calibrate the {name} branch on")
    models = {}
    for name in BRANCHES:
        keep = d == name
        models[name] = calibrate(
            eps[keep],
            c[keep],
            groups=None if g is None else g[keep],
            design=f"{design}-{name}",
            **kwargs,
        )
    return BranchModels(models["loading"], models["unloading"])


def _hinge(t: np.ndarray, a: float, b: float, c: float, t0: float) -> np.ndarray:
    u = np.maximum(0.0, t - t0)
    return a + u * (b + c * u)


def _hinge_design(t: np.ndarray, t0: float) -> np.ndarray:
    u = np.maximum(0.0, t - t0)
    return np.column_stack((np.ones_like(t), u, u * u))


def motion_onset(
    time: Any, signal: Any, window: float = paper.CYCLE_ONSET_WINDOW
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
    tensile_time: Any, strain: Any, host_time: Any, capacitance: Any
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
