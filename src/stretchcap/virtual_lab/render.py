"""The virtual lab's camera: 8-bit frames of a sample, rendered from its true state.

Ours (no source): Gaussian optics σ = 1.2 px (:data:`BLUR_PX`), speckle texture fixed to
the material, illumination gradient and vignette drawn per sample, pixel noise σ = 2 grey
levels (:data:`GREY`); the views' scales and sizes are :data:`~stretchcap.virtual_lab.VIEWS`.
Every boundary is a Gaussian-blurred straight edge, evaluated analytically (:func:`_edge`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import cv2
import numpy as np
from scipy.special import ndtr

from stretchcap.errors import StretchcapError
from stretchcap.virtual_lab.physics import (
    MAX_STRAIN,
    TRANSITION_STRAIN_FACTOR,
    VIEWS,
    Sample,
    gauge_strain,
    thickness_profile,
)

__all__ = ["GREY", "BLUR_PX", "camera", "Renderer"]

GREY = {"white": 215.0, "black": 35.0, "grey": 118.0, "speckle": 7.0, "noise": 2.0}
BLUR_PX = 1.2  # optics [px]


def camera(sample: Sample) -> tuple[float, int, int]:
    """Scale [px/m] and image size (width, height) [px] of the sample's view."""
    if sample.view is None:
        raise StretchcapError(f"sample {sample.id} has no camera view")
    cfg = VIEWS[sample.view]
    ppm = cfg["px_per_mm"] * 1e3 * sample.frame_scale
    w, h_px = cfg["size"]
    h = min(h_px / (cfg["px_per_mm"] * 1e3), 0.9 * sample.geometry.length) * ppm
    return ppm, max(16, int(round(w * sample.frame_scale))), max(16, int(round(h)))


def _edge(distance: np.ndarray, sigma: float) -> np.ndarray:
    """Share of a Gaussian-blurred pixel inside a straight edge: Φ(distance / σ), analytic.

    Evaluated only within 6 σ of the edge; 0 or 1 beyond (error < 1e-9).
    """
    d = distance / np.float32(sigma)
    out = (d > 0).astype(np.float32)
    near = np.abs(d) < 6.0
    out[near] = ndtr(d[near])
    return out


def _texture(shape: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """Unit-variance speckle, a grain of a few texels, fixed to the material."""
    tex = cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), 1.5)
    return tex / tex.std()


class Renderer:
    """Renders the frames of one sample; the texture lives in material coordinates."""

    def __init__(self, sample: Sample, rng: np.random.Generator) -> None:
        self.sample = sample
        self.ppm, self.w, self.h = camera(sample)
        g = sample.geometry
        self.zc = g.transition_length + g.length / 2.0  # camera centre above the lower tab [m]
        half_h, margin = self.h / 2.0 / self.ppm, 10.0 / self.ppm
        eg_max = float(gauge_strain(MAX_STRAIN * g.stretchable_length, g))
        self.z_lo = min(self.material_height(eg_max, -half_h), g.length / 2.0 - half_h) - margin
        self.z_hi = g.length / 2.0 + half_h + margin
        across = (
            g.width if sample.view == "width" else g.thickness * 1.1 + 2 * g.electrode_thickness
        )
        self.x_half = across / 2.0 + 10.0 / self.ppm
        rows = int(np.ceil((self.z_hi - self.z_lo) * self.ppm)) + 1
        cols = int(np.ceil(2.0 * self.x_half * self.ppm)) + 1
        self.texture = _texture((rows, cols), rng)
        self.rng = rng
        jj, ii = np.mgrid[0 : self.h, 0 : self.w].astype(np.float32)
        x = (ii - (self.w - 1) / 2.0) / self.ppm - sample.offset
        z = ((self.h - 1) / 2.0 - jj) / self.ppm
        c, s = np.cos(sample.tilt), np.sin(sample.tilt)
        self.u = (x * c - z * s).astype(np.float32)  # across the sample [m]
        self.v = (x * s + z * c).astype(np.float32)  # along it, from the camera centre [m]
        gx, gy, vig = sample.light
        xn, yn = 2.0 * ii / (self.w - 1) - 1.0, 2.0 * jj / (self.h - 1) - 1.0
        self.light = (1.0 + gx * xn + gy * yn - vig * (xn**2 + yn**2) / 2.0).astype(np.float32)

    def material_height(self, eg: float, v: Any) -> Any:
        """Rest height above the gauge's lower end of the material at lab height v [m]."""
        g = self.sample.geometry
        low = g.transition_length * (1.0 + TRANSITION_STRAIN_FACTOR * eg)
        return (self.zc + v - low) / (1.0 + eg)

    def bands(self, state: Mapping[str, float], z0: np.ndarray) -> tuple[float, list]:
        """The view's lateral stretch and its bands, (half extent [m], grey level), in paint order."""
        g = self.sample.geometry
        if self.sample.view == "width":
            return state["width"] / g.width, [(state["width"] / 2.0, GREY["black"])]
        t = state["thickness"] * thickness_profile(self.sample, z0)
        outer = t / 2.0 + state["electrode_thickness"]
        return state["thickness"] / g.thickness, [(outer, GREY["black"]), (t / 2.0, GREY["white"])]

    def render(self, state: Mapping[str, float]) -> np.ndarray:
        """One 8-bit frame of the sample in ``state`` (scalars at the frame's time)."""
        z0 = self.material_height(float(state["gauge_strain"]), self.v)
        background = GREY["white" if self.sample.view == "width" else "grey"]
        image = np.full((self.h, self.w), background, np.float32)
        sigma = np.hypot(BLUR_PX, 1.0 / np.sqrt(12.0)) / self.ppm  # optics and the pixel's box
        stretch, bands = self.bands(state, z0)
        speckle = GREY["speckle"] * self.sample_texture(self.u / stretch, z0)
        for half, level in bands:
            cover = _edge(self.u + half, sigma) - _edge(self.u - half, sigma)
            image += cover * (level + speckle - image)
        image *= self.light * np.float32(1.0 + self.rng.normal(0.0, 0.01))
        image += GREY["noise"] * self.rng.standard_normal(image.shape, dtype=np.float32)
        return np.clip(np.rint(image), 0, 255).astype(np.uint8)

    def sample_texture(self, x0: np.ndarray, z0: np.ndarray) -> np.ndarray:
        """The material's speckle at rest coordinates across (``x0``) and along (``z0``) it [m]."""
        map_x = ((x0 + self.x_half) * self.ppm).astype(np.float32)
        map_y = ((z0 - self.z_lo) * self.ppm).astype(np.float32)
        return cv2.remap(
            self.texture, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
        )

    def mean_thickness(self, state: Mapping[str, float]) -> float:
        """Mean local dielectric thickness over the frame's rows, at its centre column [m]."""
        z0 = self.material_height(float(state["gauge_strain"]), self.v[:, self.w // 2])
        return float(state["thickness"] * np.mean(thickness_profile(self.sample, z0)))
