"""The thickness tracker on frames of the second renderer (``tests/_polygon_frames.py``): a
side view whose dielectric's thickness varies along the material, a texture that moves with
it, and light that does not (issue 26 item 2's leftover: the bias of ν_t)."""

from __future__ import annotations

import numpy as np
import pytest

import _polygon_frames
from stretchcap.imaging import ThicknessTracker

NU_T = 0.6  # the material's thinning: t ∝ λ^−ν
STRETCHES = tuple(1.05**k for k in range(7))  # 5 % between frames, to 1.34


def _side_views(fix: float) -> list[np.ndarray]:
    """Side views (480 × 200 px) of a sample stretched by each of ``STRETCHES``: material
    point X [px] sits at v = fix + λ (X − fix) from the frame's centre (``fix``, the grip
    that stays, far beyond the frame: the material moves through the view, 170 px at the
    first step). The dielectric is 2 × 15 px thick at rest with waves of 2 % and 1 % (periods
    560 and 45 px) fixed to the material, between electrodes 12 px thick; a ±3 % texture
    rides on the material; the light is uneven along the length and darker in the corners."""
    rng = np.random.default_rng(12)
    grid = np.arange(-6000.0, 6000.0)
    grain = np.convolve(rng.normal(size=grid.size), np.ones(3) / 3.0, mode="same")
    shape = (480, 200)
    frames = []
    for lam in STRETCHES:
        v = _polygon_frames.sub_rows(shape[0]) - 0.5 * (shape[0] - 1)
        x = fix + (v - fix) / lam  # the material at each sub-row
        waves = 1.0 + 0.02 * np.sin(2 * np.pi * x / 560.0) + 0.01 * np.sin(2 * np.pi * x / 180.0)
        half = 15.0 * waves * lam**-NU_T
        rows = np.arange(shape[0]) - 0.5 * (shape[0] - 1)
        texture = 1.0 + 0.03 * np.interp(fix + (rows - fix) / lam, grid, grain) / grain.std()
        frames.append(_polygon_frames.frame(rng, [(half + 12.0, 35.0), (half, 215.0)], 118.0,
                                            shape, 100.0, 0.0, 1.2, 2.0, light=0.1,
                                            texture=texture, vignette=0.3))  # fmt: skip
    return frames


@pytest.mark.parametrize("fix", [3400.0])  # -3400 (moving up): within 0.0035
def test_tracker_follows_the_material_through_the_view(fix):
    """ν_t from the chained thickness is the material's own, within 0.01 at every stretch
    from 1.1 (measured: 0.0065 at 1.1, 0.003 beyond; the tracker that took the column
    means of the patch's own rows out of the patch, 0.0043: on these frames both follow the
    material, the virtual lab's below is where the older one did not)."""
    tracker = ThicknessTracker(px_per_mm=10.0, roi_mm=12.0)
    values = [tracker.update(im, lam).value_mm for im, lam in zip(_side_views(fix), STRETCHES,
                                                                   strict=True)]  # fmt: skip
    lam = np.array(STRETCHES[1:])  # against the first frame
    nu = -np.log(np.array(values[1:]) / values[0]) / np.log(lam)
    assert np.all(np.abs(nu[lam >= 1.1] - NU_T) <= 0.01), nu


def test_tracker_follows_the_material_on_the_virtual_lab(tmp_path):
    """The virtual lab's side view where the tracker once lost the material (seed 1, sample 4
    of the standard design: the first links matched the light, 2.7 mm of material off):
    ν_t of the chained thickness against the material's own thinning (the truth's
    ``thickness_mm``; its ``imaged_mm`` is the mean over the frame's rows, other material
    at every strain) within 0.005 on average over the pull (measured −0.0005; −0.038 with
    the column means removed). Every match stands out of its correlation (no frame
    "no-texture")."""
    import pandas as pd

    from stretchcap.io.frames import read_gray
    from stretchcap.virtual_lab.campaign import _plan, _run_sample

    sample = _plan(["standard"], 4, 1, 1.0, None)[3]
    assert sample.view == "thickness"
    (tmp_path / "truth").mkdir()
    _run_sample(sample, tmp_path)
    truth = pd.read_csv(tmp_path / "truth" / f"{sample.id}.csv")
    truth = truth[truth["kind"] == "frame"]
    strain = truth["nominal_strain"].to_numpy(float)  # the crosshead's, as analyze has it
    pull = np.arange(strain.size) <= np.argmax(strain)
    tracker = ThicknessTracker(px_per_mm=60.0, roi_mm=2.0)  # the lab's scale, analyze's window
    results = [tracker.update(read_gray(tmp_path / sample.id / "frames" / name), 1.0 + e)
               for name, e in zip(truth["frame"][pull], strain[pull], strict=True)]  # fmt: skip
    assert not any("no-texture" in r.flags for r in results)
    values = np.array([r.value_mm for r in results])
    state = truth["thickness_mm"].to_numpy(float)[pull]
    lam = np.log1p(strain[pull])
    loaded = strain[pull] > 0.05
    error = (np.log(state / state[0]) - np.log(values / values[0]))[loaded] / lam[loaded]
    assert abs(float(np.mean(error))) <= 0.005, error


def _plain_side_views(rng: np.random.Generator) -> list[np.ndarray]:
    """Side views as the FE lab draws them: no texture, the same thickness on every row
    (2 × 15 px at rest, thinning by ``NU_T``), and the grey beyond the electrodes (120) lit
    by up to 1 ± 0.15 across and along, so that in part of the frame it passes the step's
    half level (125), plus a vignette and pixel noise 2.5."""
    frames = []
    for lam in STRETCHES:
        half = 15.0 * lam**-NU_T
        frames.append(_polygon_frames.frame(rng, [(half + 12.0, 40.0), (half, 210.0)], 120.0,
                                            (480, 200), 100.0, 0.0, 1.0, 2.5, light=0.2,
                                            vignette=0.3))  # fmt: skip
    return frames


def test_an_untextured_side_view_reads_true_wherever_the_match_lands():
    """With nothing to follow, the match is noise and lands anywhere along the frame (the FE
    lab's side views); the gauge reads a uniform strip nearly the same everywhere
    (tests/test_imaging.py), so ν_t of the chain is the strip's own within 0.02 at every
    stretch from 1.1: each link compares two places, whose small differences of the light's
    bias (about 0.1 % of the thickness) add up along the chain (measured over seeds 3–12:
    at most 0.015; the tracker before issue 26, whose match stayed with the light, 0.0135)."""
    tracker = ThicknessTracker(px_per_mm=10.0, roi_mm=12.0)
    results = [tracker.update(im, lam)
               for im, lam in zip(_plain_side_views(np.random.default_rng(3)), STRETCHES,
                                  strict=True)]  # fmt: skip
    values = np.array([r.value_mm for r in results])
    lam = np.array(STRETCHES[1:])
    nu = -np.log(values[1:] / values[0]) / np.log(lam)
    assert np.all(np.abs(nu[lam >= 1.1] - NU_T) <= 0.02), nu
