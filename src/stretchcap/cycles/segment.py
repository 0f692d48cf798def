"""Cycles and their loading and unloading branches, from the strain (or extension) record.

The grips set the strain, so the strain record alone says where the cycles are; the
synchronised capacitance (or stress) rides along by index.

1. The noise σ of the record comes from its second differences, σ = 1.4826 MAD(Δ²x)/√6,
   which a smooth motion (ramp, sine) leaves near zero.
2. The turning points are the peaks and valleys of prominence above
   :data:`~stretchcap.paper.CYCLE_MIN_AMPLITUDE` × the record's range
   (:func:`scipy.signal.find_peaks`), made to alternate; a record that starts or ends low
   gains a valley there.
3. A cycle is valley → peak → valley. Its loading branch runs from the last reading at the
   valley's level (within :data:`~stretchcap.paper.CYCLE_NOISE_TOLERANCE` σ) to the first at
   the peak's level; the unloading branch from the last at the peak's level to the first at
   the next valley's. Dwells at the turning points belong to neither branch; the readings at
   rest before the loading branch give C0.
4. A pre-load: when the record starts below the level of its second valley (a rise to a
   pre-load, then cycles from there), the first cycle's loading branch starts at that level,
   and the readings before it are the pre-load.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap._arrays import as_float_array
from stretchcap.errors import StretchcapError

__all__ = ["Cycle", "Segmentation", "noise_level", "segment", "from_branches"]


@dataclass(frozen=True)
class Cycle:
    """One load–unload cycle: integer indices into the record, each in time order.

    Attributes
    ----------
    index : int
        0-based number of the cycle in the record.
    loading, unloading : numpy.ndarray of int
        The readings of each branch.
    rest : numpy.ndarray of int
        Readings at rest before the loading branch (for C0); may be empty.
    """

    index: int
    loading: np.ndarray
    unloading: np.ndarray
    rest: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=int))


@dataclass(frozen=True)
class Segmentation:
    """The cycles of a record, its turning points and what was set aside.

    Attributes
    ----------
    cycles : list of Cycle
        The complete cycles.
    peaks, valleys : numpy.ndarray of int
        Indices of the turning points.
    noise : float
        σ of the strain record [unit of the record].
    notes : list of str
        Why a stretch of the record is not a cycle (an incomplete last cycle, a pre-load).
    """

    cycles: list[Cycle]
    peaks: np.ndarray
    valleys: np.ndarray
    noise: float
    notes: list[str]


def noise_level(x: ArrayLike) -> float:
    """Standard deviation of white noise on a smooth record, from its second differences.

    σ = 1.4826 · MAD(Δ²x) / √6: Δ² of white noise has variance 6σ², and the MAD (median
    absolute deviation about the median) ignores the few large Δ² at corners.
    """
    d2 = np.diff(as_float_array(x, "strain").ravel(), 2)
    if d2.size == 0:
        return 0.0
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0))


def _turning_points(x: np.ndarray, prominence: float) -> tuple[np.ndarray, np.ndarray]:
    """Alternating (peaks, valleys); the record's ends are valleys where it starts/ends low."""
    peaks, _ = scipy.signal.find_peaks(x, prominence=prominence)
    valleys, _ = scipy.signal.find_peaks(-x, prominence=prominence)
    marks = sorted([(int(i), 1) for i in peaks] + [(int(i), -1) for i in valleys])
    if marks and marks[0][1] == 1 and x[0] < x[marks[0][0]] - prominence:
        marks.insert(0, (0, -1))
    if marks and marks[-1][1] == 1 and x[-1] < x[marks[-1][0]] - prominence:
        marks.append((x.size - 1, -1))
    merged: list[tuple[int, int]] = []
    for i, kind in marks:
        if merged and merged[-1][1] == kind:  # two of a kind in a row: keep the extreme one
            j = merged[-1][0]
            if kind * x[i] > kind * x[j]:
                merged[-1] = (i, kind)
            continue
        merged.append((i, kind))
    return (
        np.array([i for i, k in merged if k == 1], dtype=int),
        np.array([i for i, k in merged if k == -1], dtype=int),
    )


def _check_monotonic(x: np.ndarray, idx: np.ndarray, sign: int, limit: float, what: str) -> None:
    """Refuse a branch whose strain turns back by more than ``limit`` (an empty one has
    nothing to refuse)."""
    if idx.size == 0:
        return
    v = sign * x[idx]
    back = np.maximum.accumulate(v) - v
    k = int(np.argmax(back))
    if back[k] > limit:
        raise StretchcapError(
            f"{what}: strain is not monotonic inside the branch (it turns back by "
            f"{back[k]:.4g} at reading {int(idx[k])}, more than {limit:.4g})"
        )


def segment(strain: ArrayLike, min_amplitude: float = paper.CYCLE_MIN_AMPLITUDE) -> Segmentation:
    """Split a strain (or extension) record into cycles and branches (see the module notes).

    Parameters
    ----------
    strain : array_like
        The record in time order [-] (or [m]; any unit).
    min_amplitude : float
        Smallest reversal that is a turning point, as a fraction of the record's range [-].

    Returns
    -------
    Segmentation

    Raises
    ------
    StretchcapError
        A non-finite value, a record without motion, or strain that turns back inside a
        branch by more than :data:`~stretchcap.paper.CYCLE_REVERSAL` of the amplitude.
    """
    x = as_float_array(strain, "strain").ravel()
    if not np.all(np.isfinite(x)):
        i = int(np.flatnonzero(~np.isfinite(x))[0])
        raise StretchcapError(f"strain[{i}] = {x[i]!r}: must be finite")
    span = float(np.ptp(x)) if x.size else 0.0
    if not span > 0:
        raise StretchcapError("strain does not change: no cycle in the record")
    sigma = noise_level(x)
    tol = max(paper.CYCLE_NOISE_TOLERANCE * sigma, 1e-9 * span)
    peaks, valleys = _turning_points(x, min_amplitude * span)
    notes: list[str] = []
    cycles: list[Cycle] = []
    lo_first = x[valleys[0]] if valleys.size else x[0]
    if valleys.size > 1 and valleys[0] == 0 and x[valleys[1]] > lo_first + tol:
        lo_first = x[valleys[1]]
        notes.append(f"pre-load to {lo_first:.4g} before the first cycle")
    end_prev = 0
    for p in peaks:
        before, after = valleys[valleys < p], valleys[valleys > p]
        if not before.size or not after.size:
            notes.append(f"an incomplete cycle around reading {int(p)} (no valley on one side)")
            continue
        v0, v1 = int(before[-1]), int(after[0])
        lo0 = lo_first if not cycles else x[v0]
        seg = np.arange(v0, p + 1)
        start = int(seg[x[seg] <= lo0 + tol][-1]) if np.any(x[seg] <= lo0 + tol) else v0
        top = int(seg[x[seg] >= x[p] - tol][0])
        down = np.arange(p, v1 + 1)
        turn = int(down[x[down] >= x[p] - tol][-1])
        stop = int(down[x[down] <= x[v1] + tol][0])
        loading, unloading = np.arange(start, top + 1), np.arange(turn, stop + 1)
        amp = x[p] - min(lo0, x[v1])
        limit = max(paper.CYCLE_REVERSAL * amp, 2 * tol)
        _check_monotonic(x, loading, 1, limit, f"cycle {len(cycles)} loading")
        _check_monotonic(x, unloading, -1, limit, f"cycle {len(cycles)} unloading")
        pre = np.arange(end_prev, start + 1)
        rest = pre[np.abs(x[pre] - lo0) <= tol]
        cycles.append(Cycle(len(cycles), loading, unloading, rest))
        end_prev = stop
    last = int(valleys[-1]) if valleys.size else 0
    if not np.any(peaks > last) and np.ptp(x[last:]) > min_amplitude * span:
        notes.append(f"an incomplete last cycle: the record ends inside it (from reading {last})")
    return Segmentation(cycles, peaks, valleys, sigma, notes)


def from_branches(direction: ArrayLike, groups: ArrayLike) -> list[Cycle]:
    """Cycles of a table already split into branches (StretchSense: one trial, one cycle).

    Parameters
    ----------
    direction : array_like of str
        ``"loading"`` or ``"unloading"`` for each reading.
    groups : array_like
        The cycle (trial) each reading belongs to; cycles keep their first appearance order.
        Readings of each branch are taken in table order; the rest reading is the loading
        branch's first.
    """
    d = np.asarray(direction).ravel()
    g = np.asarray(groups).ravel()
    if d.shape != g.shape:
        raise StretchcapError(f"direction has {d.size} values but groups has {g.size}")
    bad = ~np.isin(d, ["loading", "unloading"])
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise StretchcapError(f"direction[{i}] = {d[i]!r}: expected 'loading' or 'unloading'")
    _, first = np.unique(g, return_index=True)
    cycles = []
    for k, label in enumerate(g[np.sort(first)]):
        load = np.flatnonzero((g == label) & (d == "loading"))
        unload = np.flatnonzero((g == label) & (d == "unloading"))
        cycles.append(Cycle(k, load, unload, load[:1]))
    return cycles
