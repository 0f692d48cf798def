"""The physical lab's camera (virtual_lab.fe_render): the width drawn is the width recorded."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from stretchcap.virtual_lab import DESIGNS, campaign_eps_r
from stretchcap.virtual_lab.fe_render import FeRenderer, band_coverage
from stretchcap.virtual_lab.physics import draw_sample, paper_ratios


def _sample(view: str, tilt: float, offset: float):
    s = draw_sample(DESIGNS["standard"], 1, view, paper_ratios("standard"), campaign_eps_r(),
                    0, 0, 1.0)  # fmt: skip
    return dataclasses.replace(s, tilt=tilt, offset=offset)


@pytest.mark.parametrize("tilt", [0.0, 0.004, -0.011])
@pytest.mark.parametrize(
    ("view", "widths_mm"), [("width", (6.03, 8.117, 9.5)), ("thickness", (0.31, 0.577, 1.0))]
)
def test_mean_column_coverage_is_the_recorded_width(view, widths_mm, tilt):
    """Each row's summed coverage across the strip, times cos(tilt) (the row crosses the
    tilted strip obliquely), averaged over the rows, is the recorded width within 0.05 px
    (the cv2.fillPoly masks this replaced drew 0 to 0.5 px more)."""
    r = FeRenderer(_sample(view, tilt, 0.37e-3), np.random.default_rng(0))
    for w in widths_mm:
        cover = r.coverage(w * 1e-3 / 2)
        assert cover.min() >= 0.0 and cover.max() <= 1.0
        drawn = cover.sum(axis=1).mean() * np.cos(tilt)
        assert drawn == pytest.approx(w * 1e-3 * r.ppm, abs=0.05)


def test_pixel_coverage_is_the_area_share():
    """Against a brute-force count of 400 × 400 points per pixel (its area share to 1/400
    per edge crossing): a tilted band's partial pixels."""
    rng = np.random.default_rng(3)
    angle, half = 0.3, 2.6
    u = rng.uniform(-4.0, 4.0, 12)
    n = 400
    a = (np.arange(n) + 0.5) / n - 0.5
    dx, dy = np.meshgrid(a, a)
    proj = dx * np.cos(angle) + dy * np.sin(angle)
    brute = [np.mean(np.abs(uc + proj) <= half) for uc in u]
    np.testing.assert_allclose(band_coverage(u, half, angle), brute, atol=2.0 / n)


def test_render_draws_the_band_dark_on_white():
    """A top view: the band's middle at the band's level, the background white (within
    the light's gradient and noise), 8-bit frames of the camera's size."""
    s = _sample("width", 0.0, 0.0)
    r = FeRenderer(s, np.random.default_rng(1))
    image = r.render({"edge_width": 8e-3})
    assert image.dtype == np.uint8 and image.shape == (r.h, r.w)
    middle = image[:, r.w // 2 - 5 : r.w // 2 + 5].mean()
    side = image[:, :5].mean()
    assert middle < 60 < 180 < side
