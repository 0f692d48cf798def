"""One frame's gauge: sub-pixel edges, width and thickness, and their uncertainty.

Equations (1)–(3) and the method are in :mod:`stretchcap.imaging` and ``docs/imaging.md``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from stretchcap.errors import StretchcapError
from stretchcap.io.frames import read_array

__all__ = [
    "FLAGS",
    "INFORMATIONAL_FLAGS",
    "GaugeResult",
    "edge_centroid",
    "edge_erf",
    "measure_thickness",
    "measure_width",
    "level_readings",
    "serious",
    "systematic_u",
]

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
    "edge-smeared": "the edges are much more blurred, or fit the blurred step much worse, "
    "than in the rest of the sequence (a crack, a tear, motion): the value is not trusted",
}

INFORMATIONAL_FLAGS = frozenset({"outliers-rejected"})
"""Flags that report what the gauge did but leave the value usable."""


def serious(flags: str) -> bool:
    """Whether a frame's flags (joined by ";", as in the gauge's table) leave its value
    unusable: any flag but the :data:`INFORMATIONAL_FLAGS`."""
    return bool(set(filter(None, flags.split(";"))) - INFORMATIONAL_FLAGS)


_AXES = ("vertical", "horizontal")
_POLARITIES = ("auto", "dark", "light")
WINDOW_PX = 7  # half width of the per-row edge window [px]; holds ±3σ of a σ = 2 px blur
_BAND_ROWS = 16  # rows averaged for the coarse edge search [px]
_PERSIST_PX = 3  # px a half-level crossing must stay inside the strip to count
_MAD = 1.4826  # MAD → standard deviation for normal data
_MAX_BLUR_PX = WINDOW_PX / 2  # a fit of Eq. (1) with more blur than this is not an edge [px]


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
    u_mm : float
        Standard uncertainty of ``value_mm`` from its random part [mm]: the row widths'
        standard error with their correlation along the length, Eq. (4). The estimator's
        systematic part comes from :attr:`level_values_mm` (:func:`systematic_u`).
    blur_px : float
        Edge sharpness: the larger of the two edges' median blur σ [px], from the fit of
        Eq. (1) (``method="erf"``) or from the second moment of the gradient the centroid
        weighs, Eq. (5) (``method="centroid"``).
    misfit : float
        Profile residual: the larger of the two edges' median RMS residual of the fit of
        Eq. (1), relative to the fitted step [-]; NaN unless ``method="erf"``.
    level_values_mm : tuple of float
        The value with each edge placed at a level of the step between background and strip
        instead (``edge_levels`` of :func:`measure_width`; 0.5 is the half-level crossing)
        [mm]; empty when not asked. The gauge's systematic uncertainty comes from them
        (:func:`systematic_u`).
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
    u_mm: float = float("nan")
    blur_px: float = float("nan")
    misfit: float = float("nan")
    level_values_mm: tuple[float, ...] = ()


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
    w, x = _centroid_weights(profiles, sign)
    total = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, (w * x).sum(axis=1) / total, np.nan)


def _centroid_weights(
    profiles: np.ndarray, sign: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray]:
    """The weights ``g_i`` of Eq. (3) on each row, and their positions ``x_i`` [px]."""
    s = np.asarray(sign, dtype=float).reshape(-1, 1)
    g = s * (profiles[:, 2:] - profiles[:, :-2]) * 0.5
    base = np.maximum(g[:, :1], g[:, -1:]).clip(min=0.0)
    return np.clip(g - base, 0.0, None), np.arange(1, profiles.shape[1] - 1, dtype=float)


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
    p, _ = _erf_fit(profiles, sign, iterations)
    k = profiles.shape[1]
    ok = (p[:, 2] > 0) & (p[:, 2] < k - 1)
    return np.where(ok, p[:, 2], np.nan), p[:, 3], p[:, 1]


def _erf_fit(
    profiles: np.ndarray, sign: np.ndarray | float, iterations: int = 8
) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Newton fit of Eq. (1) to every row.

    Returns the parameters (n, 5) ``a, b, x0, σ, c`` and the RMS residual of each row
    [intensity].
    """
    n, k = profiles.shape
    x = np.arange(k, dtype=float)
    y = profiles.astype(float)
    x0 = edge_centroid(y, sign)
    x0 = np.where(np.isfinite(x0), x0, 0.5 * (k - 1))
    a = y[:, :2].mean(axis=1)
    b = y[:, -2:].mean(axis=1) - a
    p = np.column_stack([a, b, x0, np.full(n, 1.5), np.zeros(n)])
    for _ in range(iterations):
        model, jac = _erf_model(p, x)
        jtj = np.einsum("nki,nkj->nij", jac, jac) + 1e-9 * np.eye(5)
        jtr = np.einsum("nki,nk->ni", jac, y - model)
        try:
            dp = np.linalg.solve(jtj, jtr[..., None])[..., 0]
        except np.linalg.LinAlgError:
            dp = np.zeros_like(p)
        p = p + np.nan_to_num(dp)
        p[:, 2] = p[:, 2].clip(-1.0, k)
        p[:, 3] = np.abs(p[:, 3]).clip(0.2, k)
    model, _ = _erf_model(p, x)
    return p, np.sqrt(np.mean((y - model) ** 2, axis=1))


def _erf_model(p: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (1) on ``x`` for every row's parameters ``p`` (n, 5), and its Jacobian (n, k, 5)."""
    from scipy.special import erf  # here: the default gauge (the centroid) needs no SciPy

    xc = 0.5 * (x.size - 1)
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
    return model, jac


_METHODS = ("centroid", "erf")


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
    g = np.gradient(_smooth(profile, 2.0))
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


def _smooth(values: np.ndarray, sigma: float) -> np.ndarray:
    """A Gaussian blur of σ = ``sigma`` px along the last axis, the ends mirrored: the numbers
    of :func:`scipy.ndimage.gaussian_filter1d` (``mode="reflect"``, truncated at 4 σ), to the
    bit (the same weights, summed in the same order, in float64, returned in the input's
    dtype), without importing SciPy's ndimage (a quarter of a second per process)."""
    r = int(4.0 * float(sigma) + 0.5)
    x = np.arange(-r, r + 1)
    w = np.exp(-0.5 / (sigma * sigma) * x**2)
    w = w / w.sum()
    n = values.shape[-1]
    padded = np.pad(values.astype(float), [(0, 0)] * (values.ndim - 1) + [(r, r)], "symmetric")
    out = padded[..., r : r + n] * w[r]
    for k in range(r, 0, -1):
        out += (padded[..., r - k : r - k + n] + padded[..., r + k : r + k + n]) * w[r - k]
    return out.astype(values.dtype, copy=False)


class _Bands(NamedTuple):
    """One edge's smoothed bands of rows (:func:`_edge_bands`), searched for each level."""

    smooth: np.ndarray  # (bands, columns): the profiles, in search order
    strongest: np.ndarray  # (bands,): the strongest gradient's position in search order
    first: int  # column of the bands' first column, in search order's reverse for side −1
    side: int
    rows: int  # image rows per band
    n: int  # rows of the block


def _edge_bands(block: np.ndarray, coarse: float, sign: float, side: int, reach: int) -> _Bands:
    """The bands of rows that :func:`_band_edges` searches for one edge: ``_BAND_ROWS`` rows
    averaged, smoothed σ = 1 px across, within ``reach`` px of ``coarse`` (the columns
    there only: the rest of the frame is never averaged), in search order."""
    n, m = block.shape
    nb = max(n // _BAND_ROWS, 1)
    rows = n // nb
    lo, hi = max(int(coarse) - reach, 1), min(int(coarse) + reach + 1, m - 1)
    cut = block[: nb * rows, lo - 1 : hi + 1]
    bands = cut.reshape(nb, rows, cut.shape[1]).mean(axis=1)
    smooth = _smooth(bands, 1.0)[:, ::side]
    strongest = np.argmax(sign * np.gradient(smooth, axis=1), axis=1).astype(float)
    return _Bands(smooth, strongest, lo - 1, side, rows, n)


def _band_edges(bands: _Bands, sign: float, level: float) -> np.ndarray:
    """Per-row coarse edge: the strip's outermost crossing of ``level`` in bands of rows.

    Each band (:func:`_edge_bands`: ``_BAND_ROWS`` rows averaged, smoothed σ = 1 px across,
    within ``reach`` px of the coarse edge) is searched, walking from the background's
    extreme before the band's strongest gradient (:func:`_adjacent_background`; ``side`` +1:
    the left edge, towards larger columns; −1: the right edge), for the first
    pixel where the profile crosses ``level`` into the strip (``sign`` +1: a light strip) and
    stays inside for ``_PERSIST_PX`` px; linear interpolation gives the crossing. The
    strongest gradient in the band is the fallback where no crossing is found. Band
    positions are median-filtered across 5 bands and interpolated to rows.

    The silhouette's edge, not the strongest gradient: a bevel or a ridge inside the strip
    (a bright rim, a shadow line) can have a steeper gradient than the strip's own edge.
    """
    smooth = bands.smooth
    inside = sign * (smooth - level) > 0
    entered = ~inside[:, :-_PERSIST_PX]
    for k in range(1, _PERSIST_PX + 1):
        entered &= inside[:, k : inside.shape[1] - _PERSIST_PX + k]
    entered &= np.arange(entered.shape[1]) >= _adjacent_background(bands, sign)[:, None]
    found = entered.any(axis=1)
    i = np.argmax(entered, axis=1)  # the last pixel outside, in the searched order
    a, b = np.take_along_axis(smooth, np.c_[i, i + 1], axis=1).T
    with np.errstate(invalid="ignore", divide="ignore"):
        cross = i + np.clip((level - a) / (b - a), 0.0, 1.0)
    cross = np.where(found, cross, bands.strongest)
    span = smooth.shape[1] - 1
    pos = bands.first + (cross if bands.side > 0 else span - cross)
    nb = smooth.shape[0]
    if nb >= 5:
        pos = _running_median(pos, 5)
    centres = (np.arange(nb) + 0.5) * bands.rows - 0.5
    return np.interp(np.arange(bands.n), centres, pos)


def _adjacent_background(bands: _Bands, sign: float) -> np.ndarray:
    """Per band, the column (in search order) of the background's extreme before the
    strongest gradient: the darkest pixel outside a light strip (``sign`` +1), the lightest
    outside a dark one. A crossing is searched from there on, so that the background beyond
    it does not count: in a side view the light beyond an electrode can reach the half level
    of the step where the light is uneven (the FE lab's grey 120 against a half level of 125,
    lit by up to ±8 %: the electrode's outer edge was taken for the dielectric's on some
    rows, and a thickness read up to 8 % off in parts of a frame of uniform thickness)."""
    cols = np.arange(bands.smooth.shape[1])
    ahead = cols[None, :] > bands.strongest[:, None]
    return np.argmin(np.where(ahead, np.inf, sign * bands.smooth), axis=1)


def _step_levels(
    profile: np.ndarray, left: int, right: int, sign: float, gap: int, reach: int
) -> tuple[float, float, float]:
    """The strip's level and the two edges' background levels in the mean profile: the
    strip's median level, and the background's extreme (darkest for a light strip, ``sign``
    +1) within ``reach`` px outside each edge (the adjacent background: an electrode in a
    side view, not the light beyond it). An edge's level ``q`` of the step is
    ``background + q (strip − background)``; ``q`` = 0.5 is its half-maximum level."""
    inner = profile[left + gap : right - gap + 1] if right - left > 2 * gap else profile[left:right]
    strip = float(np.median(inner)) if inner.size else 0.5 * (profile[left] + profile[right])
    outer = [profile[max(left - reach, 0) : left + 1], profile[right : right + reach + 1]]
    lo, hi = (sign * float(np.min(sign * o)) for o in outer)
    return strip, lo, hi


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


def _noise(block: np.ndarray, cols: np.ndarray | None = None) -> float:
    """Pixel noise [intensity] from differences between rows along the length (robust), on
    the columns ``cols`` (all by default; only the rows used are gathered)."""
    rows = block[:: max(block.shape[0] // 64, 1)]
    d = np.diff(rows if cols is None else rows[:, cols], axis=0)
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


def _checked_options(
    px_per_mm: float, roi_mm: float, polarity: str, method: str, edge_levels: Sequence[float]
) -> tuple[float, ...]:
    """:func:`measure_width`'s options checked (StretchcapError); the edge levels as floats."""
    _check_scale(px_per_mm, roi_mm)
    if polarity not in _POLARITIES:
        raise StretchcapError(f"polarity {polarity!r}: expected one of {', '.join(_POLARITIES)}")
    if method not in _METHODS:
        raise StretchcapError(f"invalid method selection {method!r}: use erf or centroid")
    levels = tuple(float(q) for q in edge_levels)
    if not all(0.0 < q < 1.0 for q in levels):
        raise StretchcapError(f"edge_levels {levels!r}: each must lie between 0 and 1")
    return levels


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
    edge_levels: Sequence[float] = (),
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
    edge_levels : sequence of float, optional
        Levels of the step between background and strip, as fractions (0.3 = 30 % of the way
        from the background), at which the width is measured too, on the same rows
        (:attr:`GaugeResult.level_values_mm`; :data:`~stretchcap.paper.GAUGE_EDGE_LEVELS`
        for the systematic uncertainty). Each level costs about a tenth of the frame.

    Returns
    -------
    GaugeResult
        Width [mm] and its row statistics; flags instead of exceptions.
    """
    levels = _checked_options(px_per_mm, roi_mm, polarity, method, edge_levels)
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
    at_top = raw.dtype.kind == "f" or raw.max() == full  # the maximum first: a tenth the cost
    if at_top and np.count_nonzero(raw == full) > 0.5 * raw.size:
        flags.append("saturated")
    lo, hi = np.percentile(raw[::4, ::4], [0.1, 99.9])
    if hi - lo <= 0.02 * full:
        return _failed(flags + ["blank"], (start, stop))
    block = raw.astype(np.float32)
    result = _measure_block(block, polarity, max_tilt_deg, method, full, flags, levels)
    return _rescale(result, px_per_mm, (start, stop), offset)


def _measure_block(
    block: np.ndarray,
    polarity: str,
    max_tilt_deg: float,
    method: str,
    full: float,
    flags: list[str],
    edge_levels: tuple[float, ...] = (),
) -> GaugeResult:
    """Edges, tilt and width on the ROI (rows along the length), and the width at each of
    ``edge_levels``, in px."""
    n, m = block.shape
    profile = block.mean(axis=0, dtype=np.float64)
    left, right, pol, score = _strip_pair(profile, polarity)
    g_noise = float(_MAD * np.median(np.abs(np.diff(profile))) + 1e-12)
    if not score > max(6.0 * g_noise, 1e-3 * full):
        strongest = float(np.abs(np.gradient(_smooth(profile, 2.0))).max())
        single = strongest > max(6.0 * g_noise, 1e-2 * full)
        return _failed(flags + ["touches-border" if single else "no-strip"])
    gap = WINDOW_PX + 1
    contrast = _step_height(profile, left, right, gap)
    reach = int(np.ceil(0.5 * n * np.tan(np.radians(max(max_tilt_deg, 2.0) * 1.5)))) + 2 * gap
    outside_cols = np.r_[0 : max(left - reach, 0), min(right + reach, m) : m]
    noise = _noise(block, outside_cols[::4] if outside_cols.size >= 32 else None)
    sign = 1.0 if pol == "light" else -1.0
    strip, *backgrounds = _step_levels(profile, left, right, sign, gap, reach)

    bands = [_edge_bands(block, c, sign, side, reach) for c, side in ((left, 1), (right, -1))]

    def edges_at(q: float) -> np.ndarray:  # the two edges' crossings of level q, every row
        return np.column_stack(
            [
                _band_edges(e, sign, b + q * (strip - b))
                for e, b in zip(bands, backgrounds, strict=True)
            ]
        )

    coarse = edges_at(0.5)
    if coarse.min() < gap or coarse.max() > m - 1 - gap:
        return _failed(flags + ["touches-border"])
    edges, blur, misfit = _edges(block, coarse, sign, method)
    if contrast < max(10.0 * noise, 0.05 * full):
        flags.append("low-contrast")
    result = _combine(edges, max_tilt_deg, flags, pol, contrast)
    levels = _level_values(result, [edges_at(q) for q in edge_levels])
    return replace(
        result, u_mm=_uncertainty(result), blur_px=blur, misfit=misfit, level_values_mm=levels
    )


def _edges(
    block: np.ndarray, coarse: np.ndarray, sign: float, method: str
) -> tuple[np.ndarray, float, float]:
    """Both edges on every row by ``method`` (``centroid``, Eq. 3; ``erf``, Eq. 1) [px], the
    larger of the two edges' median blur σ [px] and, for ``erf``, the larger of their median
    RMS residuals over the step [-] (NaN for the centroid).

    The centroid's blur is the second moment of the weights it averages, Eq. (5):

    .. math:: \\sigma^2 = \\frac{\\sum_i g_i (x_i - x_0)^2}{\\sum_i g_i} - \\frac{5}{12}
              \\qquad (5)

    (a blurred step integrated over whole pixels and differenced over two has the blur's
    variance plus those of a 1 px box, 1/12, and of the ±½ px difference, 1/4; the baseline
    and the window's ends make it a lower bound for blur beyond ``WINDOW_PX / 3``).
    """
    n = block.shape[0]
    edges = np.empty((n, 2))
    blur, misfit = [], []
    for k, s in enumerate((sign, -sign)):
        windows, first = _windows(block, coarse[:, k], WINDOW_PX)
        signs = np.full(n, s)
        if method == "erf":
            p, rms = _erf_fit(windows, signs)
            inside = (p[:, 2] > 0) & (p[:, 2] < windows.shape[1] - 1) & (p[:, 3] <= _MAX_BLUR_PX)
            edges[:, k] = first + np.where(inside, p[:, 2], np.nan)
            if inside.any():
                blur.append(float(np.median(p[inside, 3])))
                misfit.append(float(np.median(rms[inside] / np.abs(p[inside, 1]).clip(1e-9))))
            continue
        x0, var = _centroid_moments(windows, signs)
        edges[:, k] = first + x0
        if np.isfinite(var).any():
            blur.append(float(np.sqrt(max(np.nanmedian(var) - 5.0 / 12.0, 0.0))))
    worst = max(blur) if len(blur) == 2 else float("nan")
    return edges, worst, max(misfit) if len(misfit) == 2 else float("nan")


def _centroid_moments(profiles: np.ndarray, sign: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`edge_centroid`'s position and the variance of its weights about it [px²]."""
    x0 = edge_centroid(profiles, sign)
    w, x = _centroid_weights(profiles, sign)
    total = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        var = (w * (x - x0[:, None]) ** 2).sum(axis=1) / total
    return x0, np.where(total > 0, var, np.nan)


def _uncertainty(result: GaugeResult) -> float:
    """Standard uncertainty of the mean width from its random part [px], Eq. (4).

    .. math:: u^2 = \\frac{\\sigma_r^2}{n_\\mathrm{eff}}, \\qquad
              \\sigma_r^2 = \\frac{\\operatorname{var}(\\Delta w)}{2 (1 - \\rho)},
              \\qquad n_\\mathrm{eff} = n\\,\\frac{1 - \\rho}{1 + \\rho},
              \\qquad \\rho = 1 + 2\\,r_1(\\Delta w) \\qquad (4)

    from the row-to-row differences :math:`\\Delta w` of the :math:`n` rows' tilt-corrected
    widths: their variance and lag-1 correlation :math:`r_1` give the rows' own scatter
    :math:`\\sigma_r` and its lag-1 correlation along the length :math:`\\rho \\in [0,
    0.95]` (AR(1) rows: differences of independent rows correlate by −½, and a blur or a
    filter along the length that makes neighbouring rows share noise raises that). What
    changes slowly along the length — the specimen's own taper or waviness, which a frame's
    mean over its region holds as it is — cancels in the differences and is not an error of
    that mean; what the estimator does the same on every row (where on a bevel it puts the
    edge) does not shrink with the rows and is not in ``u`` either: it is the spread over
    edge levels (:func:`systematic_u`).
    """
    good = np.isfinite(result.centre_px)
    if good.sum() < 3:
        return float("nan")
    e = result.edges_px[good]
    w = (e[:, 1] - e[:, 0]) * np.cos(np.radians(result.tilt_deg))
    d = np.diff(w)
    d = d - d.mean()
    var = float(np.dot(d, d)) / d.size
    corr = float(np.dot(d[1:], d[:-1])) / max(var * d.size, 1e-30)
    rho = float(np.clip(1.0 + 2.0 * corr, 0.0, 0.95))
    return float(np.sqrt(var * (1.0 + rho) / (2.0 * (1.0 - rho) ** 2 * w.size)))


def _level_values(result: GaugeResult, level_edges: list[np.ndarray]) -> tuple[float, ...]:
    """The mean tilt-corrected width [px] over the result's rows with the edges of each of
    ``level_edges`` (n, 2) instead (NaN where the result has no rows)."""
    good = np.isfinite(result.centre_px)
    if not good.any():
        return tuple(float("nan") for _ in level_edges)
    cos = np.cos(np.radians(result.tilt_deg))
    return tuple(float(np.mean(e[good, 1] - e[good, 0]) * cos) for e in level_edges)


def level_readings(level_values: Sequence[float], levels: Sequence[float]) -> np.ndarray:
    """The readings of a value that the edge levels give: for each level ``q`` < 0.5 whose
    partner ``1 − q`` was measured too, the mean of the two values, and the value at 0.5.

    A symmetric edge profile — a sharp edge behind any symmetric blur — puts the crossings
    of ``q`` and ``1 − q`` at equal distances either side of its 50 % point, so every reading
    is the same; where the profile is not symmetric (a bevel, a rim, a shadow on one side)
    they differ by where the edge is taken to be. The blur's own spread of the levels is no
    error of the 50 % point, and so is not counted.

    Parameters
    ----------
    level_values : sequence of float
        The value at each of ``levels`` (:attr:`GaugeResult.level_values_mm`).
    levels : sequence of float
        The levels, as fractions of the step (:data:`~stretchcap.paper.GAUGE_EDGE_LEVELS`).
    """
    by_level = dict(zip((round(float(q), 6) for q in levels), level_values, strict=True))
    out = [0.5 * (by_level[q] + by_level[round(1.0 - q, 6)])
           for q in sorted(by_level) if q < 0.5 and round(1.0 - q, 6) in by_level]  # fmt: skip
    if 0.5 in by_level:
        out.append(by_level[0.5])
    return np.asarray(out, dtype=float)


def systematic_u(value: float, level_values: Sequence[float], levels: Sequence[float]) -> float:
    """The gauge's systematic standard uncertainty: half the range of a value and of its
    :func:`level_readings` (the same unit); NaN for fewer than two finite readings.

    Half the range, not divided by √3 as JCGM 100:2008 §4.3.7 would for bounds: the levels
    (:data:`~stretchcap.paper.GAUGE_EDGE_LEVELS`) span where an edge plausibly is, they do
    not bound it (ours). The gauge's own value is one of the readings, so a value whose
    estimator sits elsewhere on the edge than every level (the centroid on a bevel whose
    shape changes) is covered too."""
    v = np.r_[float(value), level_readings(level_values, levels)]
    v = v[np.isfinite(v)]
    return float(0.5 * (v.max() - v.min())) if v.size >= 2 else float("nan")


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


def _running_median(values: np.ndarray, size: int) -> np.ndarray:
    """The median of each value's ``size`` neighbours (fewer when the series is shorter), the
    series extended with its end values: the numbers of :func:`scipy.ndimage.median_filter`
    (``mode="nearest"``; for an even size the upper of the two middle values, and the window
    one further behind than ahead), exactly (a median is one of the values), without
    importing SciPy's ndimage."""
    size = min(size, values.size)
    half = size // 2
    padded = np.pad(values, (half, size - 1 - half), mode="edge")
    return np.partition(sliding_window_view(padded, size), half, axis=1)[:, half]


def _near_trend(values: np.ndarray, good: np.ndarray, size: int = 61) -> np.ndarray:
    """Rows within max(5 MAD, 0.5 px) of the running median (``size`` rows) of ``values``.

    A running median keeps a neck or a taper (slow change along the length) and drops
    speckles and blots shorter than half the window."""
    rows = np.arange(values.size)
    filled = np.interp(rows, rows[good], values[good])
    resid = values - _running_median(filled, size)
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
        result.u_mm / px_per_mm,
        result.blur_px,
        result.misfit,
        tuple(v / px_per_mm for v in result.level_values_mm),
    )


def measure_thickness(
    image: np.ndarray | None,
    px_per_mm: float,
    roi_mm: float = 10.0,
    axis: str = "vertical",
    region: tuple[float, float] | None = None,
    search: tuple[float, float] | None = None,
    method: str = "centroid",
    edge_levels: Sequence[float] = (),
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
    edge_levels : sequence of float, optional
        As for :func:`measure_width`.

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
        edge_levels=edge_levels,
    )
