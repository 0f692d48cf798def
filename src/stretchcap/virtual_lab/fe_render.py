"""The physical lab's camera: frames drawn from the solved section's deformed outline.

Its own renderer, not :mod:`.render`'s analytic erf edge: each band of the sample is a
polygon (the top view: the outline's widest extent, the free edge; the side view: the
stack's outline thickness in black over the dielectric's thickness at the free face in
white), filled at :data:`SUPERSAMPLE` × the pixel grid with sub-pixel vertices
(``cv2.fillPoly`` with a fractional shift), averaged down to pixels (area resampling), then
blurred by Gaussian optics (:data:`BLUR_PX`), lit (the sample's gradient and vignette) and
given pixel noise (:data:`NOISE`). The camera's scale and size are the lumped lab's
(:func:`.render.camera`, :data:`~stretchcap.virtual_lab.VIEWS`); no speckle texture.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import cv2
import numpy as np

from stretchcap.virtual_lab.physics import Sample
from stretchcap.virtual_lab.render import camera
from stretchcap.virtual_lab.writers import write_rendered

__all__ = ["SUPERSAMPLE", "BLUR_PX", "NOISE", "FeRenderer", "write_fe_frames"]

SUPERSAMPLE = 4  # sub-pixels per pixel and axis (ours)
BLUR_PX = 1.0  # optics σ [px] (ours)
NOISE = 2.5  # pixel noise σ [grey levels] (ours)
_LEVEL = {"white": 210.0, "black": 40.0, "grey": 120.0}
_SHIFT = 8  # fractional bits of fillPoly's vertices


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

    def bands(self, state: Mapping[str, float]) -> tuple[str, list[tuple[float, str]]]:
        """Background and (half extent [m], level) of each band, in paint order."""
        if self.sample.view == "width":
            return "white", [(state["edge_width"] / 2.0, "black")]
        return "grey", [(state["outer"] / 2.0, "black"), (state["face_thickness"] / 2.0, "white")]

    def polygon(self, half: float) -> np.ndarray:
        """The band |u| ≤ half across the sample, tilted and offset, in sub-pixel units."""
        s = self.sample
        reach = 2.0 * (self.h + self.w) / self.ppm  # beyond the frame along the sample
        corners = np.array([[-half, -reach], [half, -reach], [half, reach], [-half, reach]])
        c, si = np.cos(s.tilt), np.sin(s.tilt)
        x = corners[:, 0] * c + corners[:, 1] * si + s.offset
        z = -corners[:, 0] * si + corners[:, 1] * c
        col = x * self.ppm + (self.w - 1) / 2.0
        row = (self.h - 1) / 2.0 - z * self.ppm
        k = SUPERSAMPLE
        sub = np.stack([(col + 0.5) * k - 0.5, (row + 0.5) * k - 0.5], axis=1)
        return np.round(sub * 2**_SHIFT).astype(np.int32)

    def render(self, state: Mapping[str, float]) -> np.ndarray:
        """One 8-bit frame of the sample in ``state`` (scalars at the frame's time)."""
        k = SUPERSAMPLE
        background, bands = self.bands(state)
        image = np.full((self.h, self.w), _LEVEL[background], np.float32)
        for half, level in bands:
            mask = np.zeros((self.h * k, self.w * k), np.uint8)
            cv2.fillPoly(mask, [self.polygon(half)], 255, lineType=cv2.LINE_8, shift=_SHIFT)
            cover = cv2.resize(
                mask.astype(np.float32) / 255.0, (self.w, self.h), interpolation=cv2.INTER_AREA
            )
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
