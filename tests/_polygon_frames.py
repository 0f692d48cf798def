"""A second frame renderer for the gauge's tests, independent of the gauge's test renderer
(``tests/test_imaging.py``: an erf edge sampled at 4 × 4 points) and of the virtual lab's
(:mod:`stretchcap.virtual_lab.render`: analytic erf edges; :mod:`~.fe_render`: ``cv2.fillPoly``
masks).

Each band of the sample is a polygon (a tilted strip) whose pixel coverage is computed
exactly across the strip and supersampled along it (``SUB`` rows per pixel: a straight edge's
coverage of a pixel is then exact to the midpoint rule on a linear function); the covered
frame is blurred by a separable Gaussian kernel of its own (numpy convolution), lit unevenly,
given pixel noise and rounded to 8 bit. Written for these tests; it shares no code with
stretchcap.
"""

from __future__ import annotations

import numpy as np

SUB = 8  # sub-rows per pixel row


def _kernel(sigma: float) -> np.ndarray:
    half = int(np.ceil(4.0 * sigma))
    x = np.arange(-half, half + 1, dtype=float)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return k / k.sum()


def _blur(image: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur, the frame extended by its edge values."""
    k = _kernel(sigma)
    half = k.size // 2
    padded = np.pad(image, half, mode="edge")
    rows = np.apply_along_axis(lambda r: np.convolve(r, k, mode="valid"), 1, padded)
    return np.apply_along_axis(lambda c: np.convolve(c, k, mode="valid"), 0, rows)


def sub_rows(n: int) -> np.ndarray:
    """The centres of the ``SUB`` sub-rows of each of ``n`` rows [px]."""
    return (np.arange(n * SUB) + 0.5) / SUB - 0.5


def coverage(
    shape: tuple[int, int], centre: float, half: float | np.ndarray, tilt: float
) -> np.ndarray:
    """Share of each pixel inside the strip |u| ≤ ``half`` [px] across a centre line through
    column ``centre`` at the middle row, tilted by ``tilt`` [rad] (columns grow down the rows
    by tan ``tilt``); ``half`` one number or one per sub-row (:func:`sub_rows`), for a strip
    whose width varies along its length."""
    n, m = shape
    rows = sub_rows(n)
    mid = centre + (rows - 0.5 * (n - 1)) * np.tan(tilt)
    chord = np.asarray(half, dtype=float) / np.cos(tilt)  # half width along a row
    left, right = (mid - chord)[:, None], (mid + chord)[:, None]
    cols = np.arange(m, dtype=float)[None, :]
    inside = np.clip(np.minimum(cols + 0.5, right) - np.maximum(cols - 0.5, left), 0.0, 1.0)
    return inside.reshape(n, SUB, m).mean(axis=1)


def frame(
    rng: np.random.Generator,
    bands: list[tuple[float | np.ndarray, float]],
    background: float,
    shape: tuple[int, int],
    centre: float,
    tilt: float,
    blur: float,
    noise: float,
    light: float = 0.1,
    texture: np.ndarray | None = None,
    vignette: float = 0.0,
) -> np.ndarray:
    """An 8-bit frame: ``bands`` (half width [px], one or one per sub-row, and level),
    painted in order over ``background`` and times ``texture`` (per row: a pattern that
    moves with the material), blurred by ``blur`` [px], lit by 1 ± ``light`` across and
    along and darkened by ``vignette`` towards the corners, plus Gaussian noise of ``noise``
    grey levels."""
    n, m = shape
    image = np.full(shape, background, dtype=float)
    for half, level in bands:
        image += coverage(shape, centre, half, tilt) * (level - image)
    if texture is not None:
        image *= np.asarray(texture, dtype=float).reshape(n, 1)
    image = _blur(image, blur)
    y, x = np.mgrid[0:n, 0:m] / np.array([n - 1, m - 1]).reshape(2, 1, 1) - 0.5
    image *= 1.0 + light * (x + 0.5 * y) - vignette * (x**2 + y**2)
    image += rng.normal(0.0, noise, shape)
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)
