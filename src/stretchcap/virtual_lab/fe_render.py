r"""The physical lab's camera: frames drawn from the solved section's deformed outline.

Its own renderer, not :mod:`.render`'s analytic erf edge: each band of the sample (the top
view: the outline's widest extent, the free edge; the side view: the stack's outline
thickness in black over the dielectric's thickness at the free face in white) is a tilted
strip |u| ≤ h across the sample, and each pixel gets the exact share of its area inside
the strip (:func:`band_coverage`: the limit of supersampling the polygon ever finer), so
the width a frame shows is the width recorded, to rounding. The covered frame is then
blurred by Gaussian optics (:data:`BLUR_PX`), lit (the sample's gradient and vignette) and
given pixel noise (:data:`NOISE`). The camera's scale and size are the lumped lab's
(:func:`.render.camera`, :data:`~stretchcap.virtual_lab.VIEWS`); no speckle texture.

A pixel centred at signed distance u_c from the strip's centre line (pixel units), the
strip's normal at angle θ to the rows, covers the strip by

.. math:: a = F(h - u_c) - F(-h - u_c),\qquad F(d) = P(p\,U_1 + q\,U_2 \le d)
   :label: fe-render-coverage

with p = max(|cos θ|, |sin θ|), q = min(…) and U_1, U_2 uniform on [−½, ½] (the pixel's
square projected onto the normal): F is the integral of a trapezoid, piecewise quadratic.
An earlier version filled ``cv2.fillPoly`` masks at 4 × the pixel grid; that fill includes
the boundary's sub-pixels and rounds the vertices, which drew the strips 0.1–0.4 px wider
than recorded.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import cv2
import numpy as np

from stretchcap.virtual_lab.physics import Sample
from stretchcap.virtual_lab.render import camera
from stretchcap.virtual_lab.writers import write_rendered

__all__ = ["BLUR_PX", "NOISE", "FeRenderer", "band_coverage", "write_fe_frames"]

BLUR_PX = 1.0  # optics σ [px] (ours)
NOISE = 2.5  # pixel noise σ [grey levels] (ours)
_LEVEL = {"white": 210.0, "black": 40.0, "grey": 120.0}
_TILT_MIN = 1e-6  # |sin θ| below which the projection is a single box (ours)


def _box_cdf(d: np.ndarray, p: float, q: float) -> np.ndarray:
    """F(d) of Eq :eq:`fe-render-coverage`: P(p U1 + q U2 ≤ d), p ≥ q ≥ 0, p > 0."""
    if q < _TILT_MIN:
        return np.clip(d / p + 0.5, 0.0, 1.0)
    s, t = (p + q) / 2.0, (p - q) / 2.0
    d = np.clip(d, -s - 1.0, s + 1.0)  # F is 0 or 1 beyond: keeps the differences small

    def ramp2(x: np.ndarray) -> np.ndarray:
        return np.square(np.maximum(x, 0.0)) / 2.0

    out = (ramp2(d + s) - ramp2(d + t) - ramp2(d - t) + ramp2(d - s)) / (p * q)
    return np.clip(out, 0.0, 1.0)


def band_coverage(u_centre: np.ndarray, half: float, angle: float) -> np.ndarray:
    """Share of each pixel's area inside the strip |u| ≤ ``half``, Eq :eq:`fe-render-coverage`.

    Parameters
    ----------
    u_centre : ndarray
        Signed distance of each pixel's centre from the strip's centre line [px].
    half : float
        The strip's half width [px].
    angle : float
        Angle of the strip's normal to the pixel rows [rad].
    """
    c, s = abs(np.cos(angle)), abs(np.sin(angle))
    p, q = max(c, s), min(c, s)
    return np.clip(_box_cdf(half - u_centre, p, q) - _box_cdf(-half - u_centre, p, q), 0.0, 1.0)


class FeRenderer:
    """Renders one FE-lab sample's frames from its state (``edge_width`` or ``outer`` and
    ``face_thickness`` of :func:`~.fe_lab.fe_state`)."""

    def __init__(self, sample: Sample, rng: np.random.Generator) -> None:
        self.sample = sample
        self.ppm, self.w, self.h = camera(sample)
        self.rng = rng
        gx, gy, vig = sample.light
        jj, ii = np.mgrid[0 : self.h, 0 : self.w].astype(np.float32)
        xn, yn = 2.0 * ii / (self.w - 1) - 1.0, 2.0 * jj / (self.h - 1) - 1.0
        self.light = (1.0 + gx * xn + gy * yn - vig * (xn**2 + yn**2) / 2.0).astype(np.float32)
        # each pixel centre's distance across the sample from its axis [px]: a pixel at
        # column i, row j sits at x = (i − (w−1)/2)/ppm, z = ((h−1)/2 − j)/ppm [m]
        c, si = np.cos(sample.tilt), np.sin(sample.tilt)
        col = np.arange(self.w, dtype=float) - (self.w - 1) / 2.0 - sample.offset * self.ppm
        row = np.arange(self.h, dtype=float) - (self.h - 1) / 2.0
        self.u = col[None, :] * c + row[:, None] * si

    def bands(self, state: Mapping[str, float]) -> tuple[str, list[tuple[float, str]]]:
        """Background and (half extent [m], level) of each band, in paint order."""
        if self.sample.view == "width":
            return "white", [(state["edge_width"] / 2.0, "black")]
        return "grey", [(state["outer"] / 2.0, "black"), (state["face_thickness"] / 2.0, "white")]

    def coverage(self, half: float) -> np.ndarray:
        """Each pixel's share inside the band |u| ≤ ``half`` [m] across the sample."""
        return band_coverage(self.u, half * self.ppm, self.sample.tilt)

    def render(self, state: Mapping[str, float]) -> np.ndarray:
        """One 8-bit frame of the sample in ``state`` (scalars at the frame's time)."""
        background, bands = self.bands(state)
        image = np.full((self.h, self.w), _LEVEL[background], np.float32)
        for half, level in bands:
            cover = self.coverage(half).astype(np.float32)
            image += cover * (_LEVEL[level] - image)
        image = np.asarray(
            cv2.GaussianBlur(image, (0, 0), BLUR_PX, borderType=cv2.BORDER_REPLICATE), np.float32
        )
        image *= self.light * np.float32(1.0 + self.rng.normal(0.0, 0.01))
        image += NOISE * self.rng.standard_normal(image.shape, dtype=np.float32)
        return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def write_fe_frames(
    sample: Sample, folder: Path, states: Mapping[str, np.ndarray], rng: np.random.Generator
) -> tuple[list[str], np.ndarray]:
    """Render and write an FE-lab sample's frames as ``frame_NNNN.png`` into the new
    ``folder``; return their names and what each images (the edge width, or the
    dielectric's thickness at the free face) [m]."""
    key = "edge_width" if sample.view == "width" else "face_thickness"
    render = FeRenderer(sample, rng).render
    return write_rendered(folder, states, render, lambda state: state[key])
