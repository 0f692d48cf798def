"""Sub-pixel width and thickness gauges for test frames.

A frame shows a strip (the sensor seen from the front: its width; or from the side: the
white dielectric between two black electrodes, its thickness). Its length runs along
``axis`` ("vertical": along the image rows' index, as in a tensile tester). On every image
row of a region of interest (ROI) centred along the length, the two edges of the strip are
located to a fraction of a pixel by fitting a blurred step, Eq. (1), to the row's profile.
The row widths are corrected for the strip's tilt, Eq. (2), outlier rows are rejected and
the rest averaged.

.. math::

    I(x) = a + b\\,\\Phi\\!\\left(\\frac{x - x_0}{\\sigma}\\right) + c\\,(x - x_c)
    \\qquad (1)

    w = (x_r - x_l)\\cos\\theta, \\qquad \\tan\\theta = \\frac{d x_m}{d y}
    \\qquad (2)

with :math:`\\Phi` the standard normal CDF (an erf), :math:`x_0` the edge (the 50 % point
of the step), :math:`\\sigma` the blur, :math:`c` a linear background for uneven light,
:math:`x_m = (x_l + x_r)/2` the centre line and :math:`\\theta` its tilt. Method, bias and
noise are in ``docs/imaging.md``.

Functions never raise for a bad frame: they return a :class:`GaugeResult` whose ``flags``
say what is wrong (:data:`FLAGS`) and whose value is NaN where no measurement is possible.
Pixel sizes enter as ``px_per_mm`` and leave as mm, the field's units for frames.

Frames are decoded by :mod:`stretchcap.io.frames` (the one decoder and folder scan), which
also shapes the results as the table of ``stretchcap measure``; :func:`measure_frames`
reports its progress through a callback. ``read_gray``, ``read_array`` and ``frame_paths``
are re-exported here (deprecated: moved to :mod:`stretchcap.io.frames`; kept for one
release).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace

import cv2
import numpy as np
import pandas as pd
from scipy.ndimage import gaussian_filter1d, median_filter
from scipy.special import erf

from stretchcap.errors import StretchcapError
from stretchcap.io.frames import (
    GaugeRow,
    frame_paths,
    gauge_row,
    gauge_table,
    read_array,
    read_gray,
)

__all__ = [
    "FLAGS",
    "INFORMATIONAL_FLAGS",
    "GaugeResult",
    "ThicknessTracker",
    "ProgressCallback",
    "edge_centroid",
    "edge_erf",
    "measure_frames",
    "measure_thickness",
    "measure_width",
    # deprecated: moved to stretchcap.io.frames; kept for one release
    "frame_paths",
    "read_array",
    "read_gray",
]

ProgressCallback = Callable[[int, int], None]
"""``progress(done, total)``: frames gauged so far and in all."""

#: Every flag a result may carry, and what it means.
FLAGS = {
    "unreadable": "the file could not be decoded as an image (truncated, not an image)",
    "blank": "the frame is (nearly) uniform: no measurement",
    "saturated": "a large part of the region is at the top of the intensity scale",
    "no-strip": "no pair of opposite edges stands out of the noise",
    "touches-border": "the strip reaches the frame's border (it leaves the frame)",
    "low-contrast": "the edge step is below 10 × the pixel noise or 5 % of the full scale",
    "outliers-rejected": "some rows were rejected as outliers (speckle, dirt, a defect)",
    "tilt-above-limit": "the strip's tilt exceeds max_tilt_deg",
    "roi-longer-than-strip": "the region is longer than the frame or than the visible strip",
    "track-lost": "the tracked material was not found again in this frame",
}

INFORMATIONAL_FLAGS = frozenset({"outliers-rejected"})
"""Flags that report what the gauge did but leave the value usable."""

_AXES = ("vertical", "horizontal")
_POLARITIES = ("auto", "dark", "light")
WINDOW_PX = 7  # half width of the per-row edge window [px]; holds ±3σ of a σ = 2 px blur
_BAND_ROWS = 16  # rows averaged for the coarse edge search [px]
_PERSIST_PX = 3  # px a half-level crossing must stay inside the strip to count
_MAD = 1.4826  # MAD → standard deviation for normal data


@dataclass(frozen=True)
class GaugeResult:
    """One frame's gauge reading.

    Attributes
    ----------
    value_mm : float
        Width (or thickness) perpendicular to the strip's axis [mm]; NaN when not measured.
    std_mm : float
        Standard deviation of the row values (not of the mean) [mm].
    rows_used : int
        Rows that entered the mean.
    flags : tuple of str
        Keys of :data:`FLAGS`; empty when the frame is fine.
    tilt_deg : float
        Tilt of the strip's centre line against the axis [deg], positive when the centre
        moves to larger column index down the rows (in the rotated frame for "horizontal").
    rows_px : ndarray
        Row index of each measured row (along the length) [px].
    edges_px : ndarray
        (n, 2) sub-pixel positions of the two edges on each row [px]; NaN on rejected rows.
    centre_px : ndarray
        Centre line ``(x_l + x_r) / 2`` per row [px].
    polarity : str
        "dark" (dark strip on light) or "light".
    contrast : float
        Step between strip and background, in the frame's intensity units.
    region_px : tuple of float
        (start, stop) of the region along the length [px].
    """

    value_mm: float
    std_mm: float
    rows_used: int
    flags: tuple[str, ...]
    tilt_deg: float = float("nan")
    rows_px: np.ndarray = field(default_factory=lambda: np.empty(0), repr=False)
    edges_px: np.ndarray = field(default_factory=lambda: np.empty((0, 2)), repr=False)
    centre_px: np.ndarray = field(default_factory=lambda: np.empty(0), repr=False)
    polarity: str = ""
    contrast: float = float("nan")
    region_px: tuple[float, float] = (float("nan"), float("nan"))


def _failed(flags: Iterable[str], region: tuple[float, float] = (np.nan, np.nan)) -> GaugeResult:
    return GaugeResult(np.nan, np.nan, 0, tuple(dict.fromkeys(flags)), region_px=region)


def _full_scale(image: np.ndarray) -> float:
    if np.issubdtype(image.dtype, np.integer):
        return float(np.iinfo(image.dtype).max)
    return float(max(np.nanmax(image), 1.0))


# ---------------------------------------------------------------------------------------------
# sub-pixel edge location on many rows at once


def edge_centroid(profiles: np.ndarray, sign: np.ndarray | float) -> np.ndarray:
    """Edge position in each row's window by the centroid of its gradient (Eq. 3).

    .. math:: x_0 = \\frac{\\sum_i x_i\\, g_i}{\\sum_i g_i}, \\quad
              g_i = \\max(s\\,(I_{i+1} - I_{i-1})/2 - g_b, 0) \\qquad (3)

    with :math:`s = \\pm 1` the edge's sign and :math:`g_b` the larger of the window's two
    end gradients (a baseline that removes uneven light).

    Parameters
    ----------
    profiles : ndarray, shape (n, k)
        Intensity on ``k`` consecutive pixels of ``n`` rows.
    sign : float or ndarray, shape (n,)
        +1 for a rising edge (dark → light with increasing x), −1 for a falling one.

    Returns
    -------
    ndarray, shape (n,)
        Edge position [px] relative to the window's first pixel; NaN where no gradient.
    """
    s = np.asarray(sign, dtype=float).reshape(-1, 1)
    g = s * (profiles[:, 2:] - profiles[:, :-2]) * 0.5
    base = np.maximum(g[:, :1], g[:, -1:]).clip(min=0.0)
    w = np.clip(g - base, 0.0, None)
    x = np.arange(1, profiles.shape[1] - 1, dtype=float)
    total = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, (w * x).sum(axis=1) / total, np.nan)


def edge_erf(
    profiles: np.ndarray, sign: np.ndarray | float, iterations: int = 8
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edge position in each row's window by a least-squares fit of the blurred step, Eq. (1).

    Gauss–Newton on all rows at once (batched 5 × 5 normal equations), started from
    :func:`edge_centroid`.

    Parameters
    ----------
    profiles : ndarray, shape (n, k)
        Intensity on ``k`` consecutive pixels of ``n`` rows.
    sign : float or ndarray, shape (n,)
        +1 for a rising edge, −1 for a falling one (sets the starting step height).
    iterations : int
        Gauss–Newton steps.

    Returns
    -------
    x0 : ndarray, shape (n,)
        Edge position [px] relative to the window's first pixel; NaN where the fit failed.
    sigma : ndarray, shape (n,)
        Fitted blur [px].
    step : ndarray, shape (n,)
        Fitted step height ``b`` (signed) [intensity].
    """
    n, k = profiles.shape
    x = np.arange(k, dtype=float)
    xc = 0.5 * (k - 1)
    y = profiles.astype(float)
    x0 = edge_centroid(y, sign)
    x0 = np.where(np.isfinite(x0), x0, xc)
    a = y[:, :2].mean(axis=1)
    b = y[:, -2:].mean(axis=1) - a
    p = np.column_stack([a, b, x0, np.full(n, 1.5), np.zeros(n)])
    for _ in range(iterations):
        u = (x - p[:, 2:3]) / p[:, 3:4]
        phi = np.exp(-0.5 * u * u) / np.sqrt(2.0 * np.pi)
        cdf = 0.5 * (1.0 + erf(u / np.sqrt(2.0)))
        model = p[:, :1] + p[:, 1:2] * cdf + p[:, 4:5] * (x - xc)
        jac = np.stack(
            [
                np.ones_like(u),
                cdf,
                -p[:, 1:2] * phi / p[:, 3:4],
                -p[:, 1:2] * phi * u / p[:, 3:4],
                np.broadcast_to(x - xc, u.shape),
            ],
            axis=2,
        )
        jtj = np.einsum("nki,nkj->nij", jac, jac) + 1e-9 * np.eye(5)
        jtr = np.einsum("nki,nk->ni", jac, y - model)
        try:
            dp = np.linalg.solve(jtj, jtr[..., None])[..., 0]
        except np.linalg.LinAlgError:
            dp = np.zeros_like(p)
        p = p + np.nan_to_num(dp)
        p[:, 2] = p[:, 2].clip(-1.0, k)
        p[:, 3] = np.abs(p[:, 3]).clip(0.2, k)
    ok = (p[:, 2] > 0) & (p[:, 2] < k - 1)
    return np.where(ok, p[:, 2], np.nan), p[:, 3], p[:, 1]


_EDGE_METHODS: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    "centroid": edge_centroid,
    "erf": lambda prof, s: edge_erf(prof, s)[0],
}


def _windows(block: np.ndarray, centres: np.ndarray, half: int) -> tuple[np.ndarray, np.ndarray]:
    """Gather ``2 half + 1`` pixels around each row's integer centre (clipped to the row)."""
    n, m = block.shape
    start = np.clip(np.rint(centres).astype(int) - half, 0, m - 2 * half - 1)
    cols = start[:, None] + np.arange(2 * half + 1)
    return np.take_along_axis(block, cols, axis=1), start


# ---------------------------------------------------------------------------------------------
# finding the strip


def _strip_pair(profile: np.ndarray, polarity: str) -> tuple[int, int, str, float]:
    """Coarse edges of the strip in a smoothed profile: the pair of opposite gradients whose
    weaker one is strongest. Returns (left, right, polarity, score)."""
    g = np.gradient(gaussian_filter1d(profile, 2.0))
    best = (0, 0, "", -np.inf)
    for name, s in (("light", 1.0), ("dark", -1.0)):
        if polarity not in ("auto", name) or g.size < 3:
            continue
        rise, fall = s * g, -s * g
        after = np.maximum.accumulate(fall[::-1])[::-1]  # strongest falling edge at >= i
        score = np.minimum(rise[:-1], after[1:])
        i = int(np.argmax(score))
        j = i + 1 + int(np.argmax(fall[i + 1 :]))
        if score[i] > best[3]:
            best = (i, j, name, float(score[i]))
    return best


def _band_edges(
    block: np.ndarray, coarse: float, sign: float, side: int, level: float, reach: int
) -> np.ndarray:
    """Per-row coarse edge: the strip's outermost crossing of ``level`` in bands of rows.

    Each band (``_BAND_ROWS`` rows averaged, smoothed σ = 1 px across) is searched within
    ``reach`` px of ``coarse``, walking from the background side (``side`` +1: the left
    edge, towards larger columns; −1: the right edge), for the first pixel where the profile
    crosses ``level`` into the strip (``sign`` +1: a light strip) and stays inside for
    ``_PERSIST_PX`` px; linear interpolation gives the crossing. The strongest gradient in
    the band is the fallback where no crossing is found. Band positions are median-filtered
    across 5 bands and interpolated to rows.

    The silhouette's edge, not the strongest gradient: a bevel or a ridge inside the strip
    (a bright rim, a shadow line) can have a steeper gradient than the strip's own edge.
    """
    n, m = block.shape
    nb = max(n // _BAND_ROWS, 1)
    rows = n // nb
    bands = block[: nb * rows].reshape(nb, rows, m).mean(axis=1)
    lo, hi = max(int(coarse) - reach, 1), min(int(coarse) + reach + 1, m - 1)
    smooth = gaussian_filter1d(bands[:, lo - 1 : hi + 1], 1.0, axis=1)[:, ::side]
    inside = sign * (smooth - level) > 0
    entered = ~inside[:, :-_PERSIST_PX]
    for k in range(1, _PERSIST_PX + 1):
        entered &= inside[:, k : inside.shape[1] - _PERSIST_PX + k]
    found = entered.any(axis=1)
    i = np.argmax(entered, axis=1)  # the last pixel outside, in the searched order
    a, b = np.take_along_axis(smooth, np.c_[i, i + 1], axis=1).T
    with np.errstate(invalid="ignore", divide="ignore"):
        cross = i + np.clip((level - a) / (b - a), 0.0, 1.0)
    grad = sign * np.gradient(smooth, axis=1)
    cross = np.where(found, cross, np.argmax(grad, axis=1).astype(float))
    span = smooth.shape[1] - 1
    pos = lo - 1 + (cross if side > 0 else span - cross)
    if nb >= 5:
        pos = median_filter(pos, size=5, mode="nearest")
    centres = (np.arange(nb) + 0.5) * rows - 0.5
    return np.interp(np.arange(n), centres, pos)


def _half_levels(
    profile: np.ndarray, left: int, right: int, sign: float, gap: int, reach: int
) -> tuple[float, float]:
    """Half-maximum levels of the two edges in the mean profile: halfway between the strip's
    median level and the background's extreme (darkest for a light strip, ``sign`` +1)
    within ``reach`` px outside each edge (the adjacent background: an electrode in a side
    view, not the light beyond it)."""
    inner = profile[left + gap : right - gap + 1] if right - left > 2 * gap else profile[left:right]
    strip = float(np.median(inner)) if inner.size else 0.5 * (profile[left] + profile[right])
    outer = [profile[max(left - reach, 0) : left + 1], profile[right : right + reach + 1]]
    lo, hi = (0.5 * (strip + sign * float(np.min(sign * o))) for o in outer)
    return lo, hi


def _step_height(profile: np.ndarray, left: int, right: int, gap: int) -> float:
    """Smaller of the two edges' steps: median level within 3 gaps inside vs outside each."""
    inner = [
        profile[left + gap : min(left + 3 * gap, right)],
        profile[max(right - 3 * gap, left) : right - gap + 1],
    ]
    outer = [
        profile[max(left - 3 * gap, 0) : max(left - gap, 0) + 1],
        profile[right + gap : right + 3 * gap],
    ]
    steps = [
        abs(np.median(a) - np.median(b))
        for a, b in zip(inner, outer, strict=True)
        if a.size and b.size
    ]
    return float(min(steps)) if steps else 0.0


def _noise(block: np.ndarray) -> float:
    """Pixel noise [intensity] from differences between rows along the length (robust)."""
    d = np.diff(block, axis=0)
    if d.size == 0:
        return 0.0
    return float(_MAD * np.median(np.abs(d - np.median(d))) / np.sqrt(2.0))


def _orient(image: np.ndarray, axis: str) -> np.ndarray:
    if axis not in _AXES:
        raise StretchcapError(f"axis {axis!r}: expected one of {', '.join(_AXES)}")
    return image if axis == "vertical" else image.T


def _roi_rows(length: int, roi_px: float, centre_px: float | None) -> tuple[int, int, bool]:
    centre = 0.5 * (length - 1) if centre_px is None else float(centre_px)
    start = int(np.floor(centre - 0.5 * roi_px + 0.5))
    stop = start + int(round(roi_px))
    clipped = start < 0 or stop > length
    return max(start, 0), min(stop, length), clipped


def _check_scale(px_per_mm: float, roi_mm: float) -> None:
    for name, value in (("px_per_mm", px_per_mm), ("roi_mm", roi_mm)):
        if not (np.isfinite(value) and value > 0):
            raise StretchcapError(f"{name} = {value!r}: must be a finite number > 0")


# ---------------------------------------------------------------------------------------------
# the gauges


def measure_width(
    image: np.ndarray | None,
    px_per_mm: float,
    roi_mm: float = 40.0,
    axis: str = "vertical",
    polarity: str = "auto",
    max_tilt_deg: float = 3.0,
    roi_centre_px: float | None = None,
    method: str = "centroid",
    search: tuple[float, float] | None = None,
) -> GaugeResult:
    """Width of a strip perpendicular to its axis, averaged over a centred region of length.

    Parameters
    ----------
    image : ndarray or None
        Gray frame (2-D; a 3-channel BGR frame is converted); None stands for a frame that
        could not be decoded and gives the flag "unreadable".
    px_per_mm : float
        Scale [px/mm].
    roi_mm : float
        Length of the region along the strip [mm] (the paper averaged over 40–45 mm).
    axis : {"vertical", "horizontal"}
        Direction of the strip's length in the frame.
    polarity : {"auto", "dark", "light"}
        Dark strip on light background, light on dark, or detected.
    max_tilt_deg : float
        Tilt [deg] above which the flag "tilt-above-limit" is set (the value is still
        tilt-corrected by Eq. 2).
    roi_centre_px : float, optional
        Centre of the region along the length [px]; default the frame's centre.
    method : {"erf", "centroid"}
        Sub-pixel edge estimator: fit of Eq. (1) or gradient centroid, Eq. (3).
    search : (float, float), optional
        Range of positions across the strip [px] to search for its edges; default the whole
        frame.

    Returns
    -------
    GaugeResult
        Width [mm] and its row statistics; flags instead of exceptions.
    """
    _check_scale(px_per_mm, roi_mm)
    if polarity not in _POLARITIES:
        raise StretchcapError(f"polarity {polarity!r}: expected one of {', '.join(_POLARITIES)}")
    if method not in _EDGE_METHODS:
        raise StretchcapError(f"invalid method selection {method!r}: use erf or centroid")
    if image is None:
        return _failed(["unreadable"])
    image = read_array(image)
    if image is None:
        return _failed(["unreadable"])
    frame = _orient(image, axis)
    start, stop, clipped = _roi_rows(frame.shape[0], roi_mm * px_per_mm, roi_centre_px)
    offset = 0
    if search is not None:
        offset = max(int(np.floor(search[0])), 0)
        frame = frame[:, offset : int(np.ceil(search[1])) + 1]
    flags = ["roi-longer-than-strip"] if clipped else []
    if stop - start < 3 or frame.shape[1] < 2 * WINDOW_PX + 3:
        return _failed(flags + ["no-strip"], (start, stop))
    raw = frame[start:stop]
    full = _full_scale(raw)
    if np.count_nonzero(raw == full) > 0.5 * raw.size:
        flags.append("saturated")
    lo, hi = np.percentile(raw[::4, ::4], [0.1, 99.9])
    if hi - lo <= 0.02 * full:
        return _failed(flags + ["blank"], (start, stop))
    block = raw.astype(np.float32)
    result = _measure_block(block, polarity, max_tilt_deg, method, full, flags)
    return _rescale(result, px_per_mm, (start, stop), offset)


def _measure_block(
    block: np.ndarray,
    polarity: str,
    max_tilt_deg: float,
    method: str,
    full: float,
    flags: list[str],
) -> GaugeResult:
    """Edges, tilt and width on the ROI (rows along the length), in px."""
    n, m = block.shape
    profile = block.mean(axis=0, dtype=np.float64)
    left, right, pol, score = _strip_pair(profile, polarity)
    g_noise = float(_MAD * np.median(np.abs(np.diff(profile))) + 1e-12)
    if not score > max(6.0 * g_noise, 1e-3 * full):
        strongest = float(np.abs(np.gradient(gaussian_filter1d(profile, 2.0))).max())
        single = strongest > max(6.0 * g_noise, 1e-2 * full)
        return _failed(flags + ["touches-border" if single else "no-strip"])
    gap = WINDOW_PX + 1
    contrast = _step_height(profile, left, right, gap)
    reach = int(np.ceil(0.5 * n * np.tan(np.radians(max(max_tilt_deg, 2.0) * 1.5)))) + 2 * gap
    outside_cols = np.r_[0 : max(left - reach, 0), min(right + reach, m) : m]
    noise = _noise(block[::4][:, outside_cols] if outside_cols.size >= 8 else block[::4])
    sign = 1.0 if pol == "light" else -1.0
    half = _half_levels(profile, left, right, sign, gap, reach)
    coarse = np.column_stack(
        [
            _band_edges(block, left, sign, 1, half[0], reach),
            _band_edges(block, right, sign, -1, half[1], reach),
        ]
    )
    if coarse.min() < gap or coarse.max() > m - 1 - gap:
        return _failed(flags + ["touches-border"])
    edges = np.empty((n, 2))
    for k, s in enumerate((sign, -sign)):
        windows, first = _windows(block, coarse[:, k], WINDOW_PX)
        edges[:, k] = first + _EDGE_METHODS[method](windows, np.full(n, s))
    if contrast < max(10.0 * noise, 0.05 * full):
        flags.append("low-contrast")
    return _combine(edges, max_tilt_deg, flags, pol, contrast)


def _combine(
    edges: np.ndarray, max_tilt_deg: float, flags: list[str], pol: str, contrast: float
) -> GaugeResult:
    """Reject outlier rows, fit the centre line (tilt), correct and average the widths."""
    n = edges.shape[0]
    rows = np.arange(n, dtype=float)
    width = edges[:, 1] - edges[:, 0]
    centre = edges.mean(axis=1)
    good = np.isfinite(width) & (width > 0)
    for _ in range(3):  # reject rows whose edges leave their running median along the length
        if good.sum() < 3:
            break
        keep = good & _near_trend(edges[:, 0], good) & _near_trend(edges[:, 1], good)
        if keep.sum() == good.sum():
            break
        good = keep
    if good.sum() < max(3, 0.2 * n):
        return _failed(flags + ["no-strip"])
    if good.sum() < np.isfinite(width).sum() or good.sum() < n:
        flags.append("outliers-rejected")
    slope = np.polyfit(rows[good], centre[good], 1)[0]
    tilt = float(np.degrees(np.arctan(slope)))
    if abs(tilt) > max_tilt_deg:
        flags.append("tilt-above-limit")
    corrected = width[good] * np.cos(np.radians(tilt))
    edges = np.where(good[:, None], edges, np.nan)
    return GaugeResult(
        float(corrected.mean()),
        float(corrected.std(ddof=1)) if corrected.size > 1 else 0.0,
        int(good.sum()),
        tuple(dict.fromkeys(flags)),
        tilt,
        rows,
        edges,
        np.where(good, centre, np.nan),
        pol,
        contrast,
    )


def _near_trend(values: np.ndarray, good: np.ndarray, size: int = 61) -> np.ndarray:
    """Rows within max(5 MAD, 0.5 px) of the running median (``size`` rows) of ``values``.

    A running median keeps a neck or a taper (slow change along the length) and drops
    speckles and blots shorter than half the window."""
    rows = np.arange(values.size)
    filled = np.interp(rows, rows[good], values[good])
    resid = values - median_filter(filled, size=min(size, values.size), mode="nearest")
    mad = _MAD * np.median(np.abs(resid[good]))
    with np.errstate(invalid="ignore"):
        return np.abs(resid) <= max(5.0 * mad, 0.5)


def _rescale(
    result: GaugeResult, px_per_mm: float, region: tuple[int, int], offset: int
) -> GaugeResult:
    """px → mm for the value; positions back to frame coordinates (still px)."""
    start, stop = region
    return GaugeResult(
        result.value_mm / px_per_mm,
        result.std_mm / px_per_mm,
        result.rows_used,
        result.flags,
        result.tilt_deg,
        result.rows_px + start,
        result.edges_px + offset,
        result.centre_px + offset,
        result.polarity,
        result.contrast,
        (float(start), float(stop)),
    )


def measure_thickness(
    image: np.ndarray | None,
    px_per_mm: float,
    roi_mm: float = 10.0,
    axis: str = "vertical",
    region: tuple[float, float] | None = None,
    search: tuple[float, float] | None = None,
    method: str = "centroid",
) -> GaugeResult:
    """Thickness of the light dielectric between two dark electrodes in a side view.

    The two inner edges (dark → light, light → dark across the strip) are located on every
    row of the region as in :func:`measure_width` (same Eqs. 1–3, polarity "light").

    Parameters
    ----------
    image : ndarray or None
        Gray side-view frame; None gives the flag "unreadable".
    px_per_mm : float
        Scale [px/mm].
    roi_mm : float
        Length of the region along the sample [mm], centred in the frame, when ``region``
        is not given.
    axis : {"vertical", "horizontal"}
        Direction of the sample's length in the frame.
    region : (float, float), optional
        (start, stop) of the region along the length [px]; overrides ``roi_mm``.
    search : (float, float), optional
        Range across the sample [px] in which to look for the dielectric.
    method : {"centroid", "erf"}
        Sub-pixel edge estimator.

    Returns
    -------
    GaugeResult
        Thickness [mm] as ``value_mm``.
    """
    centre, length_mm = None, roi_mm
    if region is not None:
        start, stop = float(region[0]), float(region[1])
        if not stop > start:
            raise StretchcapError(f"region {region!r}: need stop > start")
        centre, length_mm = 0.5 * (start + stop - 1.0), (stop - start) / px_per_mm
    return measure_width(
        image,
        px_per_mm,
        roi_mm=length_mm,
        axis=axis,
        polarity="light",
        roi_centre_px=centre,
        method=method,
        search=search,
    )


class ThicknessTracker:
    """Thickness of the same piece of material over a series of side-view frames.

    The paper found the thickness "by tracking the thickness change of a specified area over
    two subsequent images". The tracker does exactly that, and chains the changes:

    1. in each frame an anchor region (``roi_mm`` long, centred, or at ``centre_px``) is
       measured and its patch (the region's rows, the dielectric's columns with a margin of
       electrode) kept;
    2. in the next frame that patch, stretched along the length by the axial stretch between
       the two frames, is found again by normalised cross-correlation
       (``cv2.matchTemplate``, ``TM_CCOEFF_NORMED``, sub-pixel parabolic peak) and measured:
       the ratio of the two is the thickness stretch of that material between the frames;
    3. the reported thickness is the first anchor's thickness times the product of the
       ratios, so it follows one material's thickness even when the material moves through
       and out of the view (a fixed camera and a moving grip), and does not mix in the
       variation of thickness along the sample.

    A frame whose patch is not found, or whose measurement fails, is flagged and skipped; the
    next frame is tracked from the last good anchor. Without a stretch the ratio between
    frames is searched over ``scales``. The sample needs some texture or thickness variation
    along its length.

    Parameters
    ----------
    px_per_mm : float
        Scale [px/mm].
    roi_mm : float
        Length of the anchor region [mm].
    axis : {"vertical", "horizontal"}
        Direction of the sample's length in the frame.
    centre_px : float, optional
        Centre of the anchor region along the length [px]; the frame's centre by default.
    scales : sequence of float
        Candidate stretch ratios between consecutive frames when no stretch is given [-].
    """

    def __init__(
        self,
        px_per_mm: float,
        roi_mm: float = 10.0,
        axis: str = "vertical",
        centre_px: float | None = None,
        scales: Sequence[float] = tuple(np.round(np.arange(0.96, 1.1001, 0.005), 4)),
    ) -> None:
        _check_scale(px_per_mm, roi_mm)
        _orient(np.empty((1, 1)), axis)
        self.px_per_mm, self.roi_mm, self.axis = px_per_mm, roi_mm, axis
        self.centre_px = centre_px
        self.scales = np.asarray(scales, dtype=float)
        self.region: tuple[float, float] | None = None
        self._patch: np.ndarray | None = None
        self._cols = (0, 0)
        self._stretch: float | None = None
        self._anchor_mm = float("nan")  # the anchor's thickness in its frame
        self._chain = float("nan")  # thickness of the first material, chained [mm]
        self._shift = 0.0  # how far the material moved along the length last time [px]

    def update(self, image: np.ndarray | None, axial_stretch: float | None = None) -> GaugeResult:
        """Measure the next frame.

        Parameters
        ----------
        image : ndarray or None
            Gray side-view frame (None: "unreadable"; the anchor is kept for the next one).
        axial_stretch : float, optional
            Axial stretch λ = 1 + ε of the sample at this frame, relative to any fixed
            reference (only ratios between frames are used) [-].

        Returns
        -------
        GaugeResult
            Chained thickness [mm] of the first frame's material; ``region_px`` is where the
            tracked patch is in this frame.
        """
        gray = None if image is None else read_array(image)
        if gray is None:
            return _failed(["unreadable"], self.region or (np.nan, np.nan))
        frame = _orient(gray, self.axis)
        if self._patch is None:
            anchor = self._anchor(gray, frame, axial_stretch)
            if np.isfinite(anchor.value_mm):
                self._chain = anchor.value_mm
            return anchor
        ratio = None
        if axial_stretch is not None and self._stretch is not None:
            ratio = float(axial_stretch) / self._stretch
        start, stop = self._locate(frame, ratio)
        lo, hi = max(start, 0.0), min(stop, float(frame.shape[0]))
        if hi - lo < 0.3 * (stop - start):
            return _failed(["track-lost"], (start, stop))
        tracked = measure_thickness(gray, self.px_per_mm, self.roi_mm, self.axis, region=(lo, hi))
        if not np.isfinite(tracked.value_mm) or set(tracked.flags) - INFORMATIONAL_FLAGS:
            return tracked if tracked.flags else _failed(["track-lost"], (start, stop))
        change = tracked.value_mm / self._anchor_mm
        assert self.region is not None  # set with the patch, by the first frame
        self._shift = 0.5 * (start + stop) - 0.5 * sum(self.region)
        anchor = self._anchor(gray, frame, axial_stretch)
        if not np.isfinite(anchor.value_mm):
            return anchor
        self._chain *= change
        return replace(
            tracked,
            value_mm=self._chain,
            std_mm=tracked.std_mm * self._chain / tracked.value_mm,
        )

    def _anchor(
        self, gray: np.ndarray, frame: np.ndarray, axial_stretch: float | None
    ) -> GaugeResult:
        """Measure the anchor region of this frame and keep its patch for the next one."""
        result = measure_thickness(
            gray, self.px_per_mm, self.roi_mm, self.axis, region=self._anchor_region(frame)
        )
        if not np.isfinite(result.value_mm):
            return result
        self.region = result.region_px
        self._anchor_mm = result.value_mm
        centre = np.nanmedian(result.centre_px)
        half = 0.5 * result.value_mm * self.px_per_mm + 2 * WINDOW_PX
        self._cols = (max(int(centre - half), 0), min(int(centre + half) + 1, frame.shape[1]))
        r0, r1 = (int(round(v)) for v in self.region)
        if self._cols[1] > self._cols[0] and r1 - r0 > 8:
            self._patch = frame[max(r0, 0) : r1, self._cols[0] : self._cols[1]].astype(np.float32)
        self._stretch = None if axial_stretch is None else float(axial_stretch)
        return result

    def _anchor_region(self, frame: np.ndarray) -> tuple[float, float] | None:
        """The anchor: at ``centre_px`` or the frame's centre, moved against the material's
        last motion by half of it, so that the material stays in view in the next frame."""
        length = frame.shape[0]
        half = 0.5 * self.roi_mm * self.px_per_mm
        centre = 0.5 * (length - 1) if self.centre_px is None else float(self.centre_px)
        centre -= 0.5 * self._shift
        centre = min(max(centre, half), length - half)
        if self.centre_px is None and self._shift == 0.0:
            return None
        return (centre - half, centre + half)

    def _locate(self, frame: np.ndarray, ratio: float | None) -> tuple[float, float]:
        """Where the previous patch, stretched by ``ratio``, is in ``frame``: (start, stop)."""
        patch, region = self._patch, self.region
        assert patch is not None and region is not None  # set by the first frame
        c0, c1 = self._cols
        pad = 2 * WINDOW_PX
        lo, hi = max(c0 - pad, 0), min(c1 + pad, frame.shape[1])
        band = _texture_only(frame[:, lo:hi].astype(np.float32))
        best = (-np.inf, 0.0, 1.0)
        for q in [ratio] if ratio is not None else self.scales:
            h = int(round(patch.shape[0] * q))
            if h < 8 or h > band.shape[0] or patch.shape[1] > band.shape[1]:
                continue
            templ = cv2.resize(patch, (patch.shape[1], h), interpolation=cv2.INTER_LINEAR)
            score = cv2.matchTemplate(band, _texture_only(templ), cv2.TM_CCOEFF_NORMED)
            line = score[:, score.max(axis=0).argmax()]
            y = int(line.argmax())
            if line[y] > best[0]:
                best = (float(line[y]), y + _parabolic_peak(line, y), h / patch.shape[0])
        _, top, q = best
        r0, r1 = region
        start = top + (r0 - round(r0)) * q
        return (start, start + (r1 - r0) * q)


def _texture_only(image: np.ndarray) -> np.ndarray:
    """The image less its mean along the length (per column).

    A side view is nearly the same on every row (two parallel edges); what tells one piece
    of material from another is its texture and its small thickness variation. Matching
    what is left after removing the column means keeps the edges from dominating the
    correlation, which would otherwise be almost flat along the length.
    """
    return image - image.mean(axis=0, keepdims=True)


def _parabolic_peak(values: np.ndarray, i: int) -> float:
    """Sub-sample offset of a peak at index ``i`` by a parabola through its neighbours."""
    if i <= 0 or i >= len(values) - 1:
        return 0.0
    a, b, c = values[i - 1], values[i], values[i + 1]
    den = a - 2.0 * b + c
    return float(0.5 * (a - c) / den) if den < 0 else 0.0


# ---------------------------------------------------------------------------------------------
# many frames


def _width_task(args: tuple[str, float, float, str]) -> tuple[str, float, float, int, str]:
    path, px_per_mm, roi_mm, axis = args
    result = measure_width(read_gray(path), px_per_mm, roi_mm=roi_mm, axis=axis)
    return gauge_row(path, result)


def _worker_init() -> None:
    cv2.setNumThreads(1)


def _width_rows(
    paths: list[str], px_per_mm: float, roi_mm: float, axis: str, workers: int
) -> Iterator[tuple[str, float, float, int, str]]:
    tasks = ((p, px_per_mm, roi_mm, axis) for p in paths)
    if workers == 1:
        yield from map(_width_task, tasks)
        return
    import multiprocessing as mp
    from multiprocessing.context import BaseContext

    # never fork a process whose OpenCV/BLAS threads may hold locks: a fresh forkserver
    # (with this module preloaded, so workers start fast) or spawn
    ctx: BaseContext
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(["stretchcap.imaging"])
    else:
        ctx = mp.get_context("spawn")
    with ctx.Pool(workers, initializer=_worker_init) as pool:
        yield from pool.imap(_width_task, tasks, chunksize=1)


def _thickness_rows(
    paths: list[str],
    px_per_mm: float,
    roi_mm: float,
    axis: str,
    workers: int,
    stretches: Sequence[float] | None,
) -> Iterator[tuple[str, float, float, int, str]]:
    """Decode ahead in threads (at most 2 × workers frames in memory), track in order."""
    tracker = ThicknessTracker(px_per_mm, roi_mm, axis)
    depth = 2 * workers
    with ThreadPoolExecutor(max_workers=workers) as pool:
        pending = {i: pool.submit(read_gray, p) for i, p in enumerate(paths[:depth])}
        for i, path in enumerate(paths):
            image = pending.pop(i).result()  # the frame is freed once used
            if i + depth < len(paths):
                pending[i + depth] = pool.submit(read_gray, paths[i + depth])
            stretch = None if stretches is None else float(stretches[i])
            yield gauge_row(path, tracker.update(image, stretch))


def measure_frames(
    paths: Iterable[str | os.PathLike],
    kind: str = "width",
    px_per_mm: float = 1.0,
    roi_mm: float = 40.0,
    axis: str = "vertical",
    workers: int = 2,
    progress: ProgressCallback | bool | None = None,
    stretches: Sequence[float] | None = None,
) -> pd.DataFrame:
    """Gauge a series of frames, streaming them (memory does not grow with their number).

    Parameters
    ----------
    paths : iterable of path-like
        Frame files (PNG, TIFF); folders are expanded by :func:`frame_paths`.
    kind : {"width", "thickness"}
        :func:`measure_width` per frame (in a pool of ``workers`` processes), or
        :class:`ThicknessTracker` over the frames in order (decoding in ``workers`` threads).
    px_per_mm : float
        Scale [px/mm].
    roi_mm : float
        Length of the region along the sample [mm].
    axis : {"vertical", "horizontal"}
        Direction of the sample's length in the frames.
    workers : int
        Processes (width) or decoding threads (thickness); 1 runs in this process.
    progress : callable, optional
        ``progress(done, total)``, called with 0 before the first frame and after each
        frame (the CLI draws its bar from it). A bool is accepted for one release: False is
        no callback; True (deprecated: pass a callback) warns and draws nothing.
    stretches : sequence of float, optional
        Axial stretch λ of the sample at each frame (thickness tracking) [-].

    Returns
    -------
    DataFrame
        Columns ``frame, width_mm, width_std_mm, rows_used, flags`` (thickness:
        ``thickness_mm, thickness_std_mm``); ``frame`` is the file name, ``flags`` joined by
        ";" and empty when the frame is fine.

    Raises
    ------
    StretchcapError
        For a missing file, an option out of range or a stretch list of the wrong length.
    """
    if kind not in ("width", "thickness"):
        raise StretchcapError(f"kind {kind!r}: expected width or thickness")
    _check_scale(px_per_mm, roi_mm)
    _orient(np.empty((1, 1)), axis)
    if not (isinstance(workers, int | np.integer) and workers >= 1):
        raise StretchcapError(f"workers = {workers!r}: must be an integer >= 1")
    files = [str(p) for p in frame_paths(paths)]
    if stretches is not None and len(stretches) != len(files):
        raise StretchcapError(f"stretches: {len(stretches)} values for {len(files)} frames")
    if kind == "width":
        rows = _width_rows(files, px_per_mm, roi_mm, axis, workers)
    else:
        rows = _thickness_rows(files, px_per_mm, roi_mm, axis, workers, stretches)
    return gauge_table(kind, _reporting(rows, len(files), _callback(progress)))


def _callback(progress: ProgressCallback | bool | None) -> ProgressCallback | None:
    """The progress callback of :func:`measure_frames` (a bool: the old flag, deprecated)."""
    if progress is True:
        warnings.warn(
            "measure_frames(progress=True) is deprecated: pass a callback progress(done, total)",
            DeprecationWarning,
            stacklevel=3,
        )
    return None if isinstance(progress, bool) else progress


def _reporting(
    rows: Iterator[GaugeRow], total: int, progress: ProgressCallback | None
) -> Iterator[GaugeRow]:
    """The rows, calling ``progress(done, total)`` before the first and after each."""
    if progress is None:
        yield from rows
        return
    progress(0, total)
    for done, row in enumerate(rows, start=1):
        yield row
        progress(done, total)
