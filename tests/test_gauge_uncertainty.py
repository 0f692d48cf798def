"""The gauge's standard uncertainty: its random part (``GaugeResult.u_mm``, ``*_u_mm``,
issue 26 item 2: calibrated on frames of a second renderer), its systematic part over edge
levels (``*_u_sys_mm``), and the sequence flag "edge-smeared" (issue 12, item 3), on the real
Imada and muDIC frames (../shared/data) and on rendered frames of known width."""

from __future__ import annotations

import numpy as np
import pytest

import _polygon_frames
from _shared import shared_data
from stretchcap import paper
from stretchcap.imaging import (
    level_frames,
    level_readings,
    measure_frames,
    measure_thickness,
    measure_width,
    systematic_u,
)
from stretchcap.imaging.sequence import flag_smeared, systematic_column
from stretchcap.io.frames import gauge_row, read_gray
from test_imaging import cases, strip

LEVELS = paper.GAUGE_EDGE_LEVELS


def half_level_width(image: np.ndarray, cols: slice, margin: int = 10) -> tuple[float, float]:
    """An independent half-level width [px] of a light horizontal strip on dark, and its
    standard error over the columns [px].

    Per column: the strip is where the profile exceeds the midpoint of its extremes; its level
    is the median more than ``margin`` px inside, the background's the median more than
    ``margin`` px outside; the edges are the outermost crossings of the level halfway between,
    interpolated linearly. Written here, independently of stretchcap.imaging.
    """
    widths = []
    for col in image[:, cols].astype(float).T:
        idx = np.flatnonzero(col > 0.5 * (col.max() + col.min()))
        a, b = idx[0], idx[-1]
        inside = np.median(col[a + margin : b - margin + 1])
        background = np.median(np.r_[col[: a - margin], col[b + margin :]])
        level = 0.5 * (inside + background)
        up = np.flatnonzero((col[1:] > level) & (col[:-1] <= level)) + 1
        down = np.flatnonzero((col[:-1] > level) & (col[1:] <= level))
        up = up[(up >= a - 3 * margin) & (up <= b + 3 * margin)]
        down = down[(down >= a - 3 * margin) & (down <= b + 3 * margin)]
        i, j = up[0], down[-1]
        left = i - 1 + (level - col[i - 1]) / (col[i] - col[i - 1])
        right = j + (col[j] - level) / (col[j] - col[j + 1])
        widths.append(right - left)
    w = np.array(widths)
    return float(w.mean()), float(w.std(ddof=1) / np.sqrt(w.size))


@pytest.fixture(scope="module")
def imada():
    folder = shared_data("imada_ut", "img_png")
    files = sorted(folder.glob("Cam_*.png"))
    images = [read_gray(p) for p in files]
    # the gauge section, columns 380–580, as in test_imaging.test_imada_frames; 1 px/mm → px
    results = [measure_width(im, 1.0, 200.0, axis="horizontal", roi_centre_px=480.0)
               for im in images]  # fmt: skip
    return files, images, results


@pytest.fixture(scope="module")
def imada_levels(imada):
    """Frames 1–142 (before the crack) measured at the edge levels on the 5 frames the
    sequence gauge picks, and each frame's systematic u from them [px]."""
    _, images, results = imada
    chosen = level_frames(142)
    levels = {i: measure_width(images[i], 1.0, 200.0, axis="horizontal", roi_centre_px=480.0,
                               edge_levels=LEVELS).level_values_mm
              for i in chosen}  # fmt: skip
    values = np.array([r.value_mm for r in results[:142]])
    return levels, systematic_column(values, levels)


def test_imada_uncertainty_covers_half_level(imada):
    """The gauge's width change (each frame against frame 1: the lateral strain that ν is
    made of) and an independent half-level estimator's differ by more than the random u
    (a systematic: where on the bevel each puts the edge, and the bevel's shape changes);
    with the systematic part in quadrature (half the range of the change over the gauge's
    and its edge levels' readings) they agree within 2 u on ≥ 95 % of frames 2–142 (issue
    12's goal). Measured: 95.0 %; the random part alone 77 %; the absolute widths, with
    ``systematic_u`` of each frame, 92 % (the half-level estimator sits at the 45 % level,
    0.7 px from the gauge, beyond the readings' spread on a fifth of the frames)."""
    _, images, _ = imada
    results = [measure_width(im, 1.0, 200.0, axis="horizontal", roi_centre_px=480.0,
                             edge_levels=LEVELS) for im in images[:142]]  # fmt: skip
    w = np.array([r.value_mm for r in results])
    u = np.array([r.u_mm for r in results])
    assert np.all(np.isfinite(u)) and np.all(u > 0)
    ref = np.array([half_level_width(im, slice(380, 580)) for im in images[:142]])
    readings = np.array([level_readings(r.level_values_mm, LEVELS) for r in results])
    change = np.column_stack([w, readings]) / np.r_[w[0], readings[0]] - 1.0
    u_sys = 0.5 * np.ptp(change, axis=1)
    rel = np.column_stack([u / w, ref[:, 1] / ref[:, 0]])
    u_random = np.sqrt(np.sum(rel**2, axis=1) + np.sum(rel[0] ** 2))
    diff = change[:, 0] - (ref[:, 0] / ref[0, 0] - 1.0)
    covered = np.abs(diff[1:]) <= 2.0 * np.hypot(u_sys, u_random)[1:]
    assert covered.mean() >= 0.95


def test_imada_random_u_matches_frame_to_frame_scatter(imada):
    """Consecutive frames differ by the random error (and the slow necking, which the
    second difference removes): RMS(d² w / √6 / u) is 0.5–2 over frames 1–142 (measured
    0.62; the uncertainty of issue 12, estimator differences included, gave 0.07)."""
    _, _, results = imada
    w = np.array([r.value_mm for r in results[:142]])
    u = np.array([r.u_mm for r in results[:142]])
    d2 = (w[2:] - 2.0 * w[1:-1] + w[:-2]) / np.sqrt(6.0)
    ratio = float(np.sqrt(np.mean(d2**2 / u[1:-1] ** 2)))
    assert 0.5 <= ratio <= 2.0


def test_imada_width_change_depends_on_the_edge_level(imada, imada_levels):
    """Issue 26: the width change of frame 142 against frame 1 moves with the edge level (the
    issue: −3.9 % to −6.1 % over 30–70 %; measured here −3.96 % to −5.22 %, and −7.43 % by
    the gauge's centroid); the systematic part of that change, half the range over the gauge
    and the levels' readings, holds the levels' spread."""
    _, _, results = imada
    levels, _ = imada_levels
    last = level_frames(142)[-1]
    raw = np.array(levels[last]) / np.array(levels[0]) - 1.0
    assert np.ptp(raw) > 0.01  # the edge level moves the change by more than 1 point
    readings = level_readings(levels[last], LEVELS) / level_readings(levels[0], LEVELS) - 1.0
    own = results[last].value_mm / results[0].value_mm - 1.0
    spread = 0.5 * np.ptp(np.r_[own, readings])
    assert spread >= 0.5 * np.ptp(raw)


def _calibration(frames, measure, true):
    """RMS(error / u) per noise level over ``frames`` (noise → list of (image, truth))."""
    out = {}
    for noise, items in frames.items():
        r = [(measure(im), t) for im, t in items]
        z = [(g.value_mm - t) / g.u_mm for g, t in r]
        out[noise] = float(np.sqrt(np.mean(np.square(z))))
    return out


@pytest.fixture(scope="module")
def polygon_widths():
    """Width views by the second renderer: dark strips 70–120 px wide on light, blur
    0.8–2 px, tilt ±1.5°, 10 frames at each of three noise levels [px]."""
    rng = np.random.default_rng(3)
    frames = {}
    for noise in (1.0, 4.0, 12.0):
        items = []
        for _ in range(10):
            half = rng.uniform(35, 60)
            im = _polygon_frames.frame(rng, [(half, 40.0)], 210.0, (480, 260),
                                       130 + rng.uniform(-10, 10),
                                       np.radians(rng.uniform(-1.5, 1.5)), rng.uniform(0.8, 2.0),
                                       noise)  # fmt: skip
            items.append((im, 2.0 * half))
        frames[noise] = items
    return frames


def test_random_u_is_calibrated_on_a_second_renderer(polygon_widths):
    """Issue 26 item 2: RMS(error / u) is 0.5–2 at each noise level (measured 0.91, 1.18,
    1.22 at noise 1, 4, 12 grey levels; issue 12's u gave 0.06–0.10)."""
    rms = _calibration(polygon_widths, lambda im: measure_width(im, 1.0, 400.0), None)
    assert all(0.5 <= v <= 2.0 for v in rms.values()), rms


def test_random_u_of_thickness_is_calibrated_on_a_second_renderer():
    """The side view: a light dielectric 24–40 px thick between dark electrodes on grey,
    RMS(error / u) 0.5–2 at each noise level (measured 1.37, 0.87, 0.87)."""
    rng = np.random.default_rng(5)
    frames = {}
    for noise in (1.0, 3.0, 8.0):
        items = []
        for _ in range(10):
            half = rng.uniform(12, 20)
            im = _polygon_frames.frame(rng, [(half + 12, 40.0), (half, 210.0)], 120.0,
                                       (200, 200), 100 + rng.uniform(-5, 5),
                                       np.radians(rng.uniform(-1.0, 1.0)), rng.uniform(0.8, 2.0),
                                       noise)  # fmt: skip
            items.append((im, 2.0 * half))
        frames[noise] = items
    rms = _calibration(frames, lambda im: measure_thickness(im, 1.0, 120.0), None)
    assert all(0.5 <= v <= 2.0 for v in rms.values()), rms


def test_random_u_is_calibrated_on_the_erf_renderer():
    """The same on tests/test_imaging.py's renderer (erf edges, 16-bit light, 400 rows)."""
    z = []
    for case in cases(12, seed=11):
        r = measure_width(strip(**case), px_per_mm=10.0, roi_mm=40.0)
        z.append((r.value_mm * 10.0 - case["width"]) / (r.u_mm * 10.0))
    assert 0.5 <= float(np.sqrt(np.mean(np.square(z)))) <= 2.0


def test_edge_levels_spread_by_the_blur_alone_on_a_symmetric_edge(polygon_widths):
    """On a blurred polygon the widths at the levels spread as a Gaussian edge does (each
    edge's crossing of level q at Φ⁻¹(1 − q) σ outside its 50 % point, σ² the blur's, the
    band smoothing's 1 px² and a pixel's 1/12 px²: within 10 %), while the readings the
    levels give, and so the systematic u, stay within 0.05 px of the gauge."""
    from scipy.stats import norm

    rng = np.random.default_rng(8)
    for blur in (0.8, 1.5, 2.5):
        im = _polygon_frames.frame(rng, [(45.0, 40.0)], 210.0, (480, 260), 131.3,
                                   np.radians(0.7), blur, 0.5)  # fmt: skip
        g = measure_width(im, 1.0, 400.0, edge_levels=LEVELS)
        sigma = np.sqrt(blur**2 + 1.0 + 1.0 / 12.0)
        expected = 2.0 * sigma * norm.ppf(1.0 - np.array(LEVELS))  # dark strip: q from light
        np.testing.assert_allclose(np.array(g.level_values_mm) - 90.0, expected, rtol=0.1,
                                   atol=0.05)  # fmt: skip
        assert systematic_u(g.value_mm, g.level_values_mm, LEVELS) < 0.05


def test_measure_frames_gives_the_systematic_part(tmp_path):
    """``width_u_sys_mm``: every frame's systematic u, from the levels of 5 frames only (on
    the frames measured at the levels it is :func:`systematic_u` of that frame)."""
    import cv2

    rng = np.random.default_rng(9)
    for i in range(7):
        im = _polygon_frames.frame(rng, [(40.0 - i, 40.0)], 210.0, (300, 200), 100.0,
                                   np.radians(0.5), 1.2, 2.0)  # fmt: skip
        cv2.imwrite(str(tmp_path / f"f_{i}.png"), im)
    table = measure_frames([tmp_path], "width", px_per_mm=1.0, roi_mm=250.0, workers=1)
    assert level_frames(7) == [0, 2, 3, 4, 6] and paper.GAUGE_SYS_FRAMES == 5
    u_sys = table["width_u_sys_mm"].to_numpy(float)
    assert np.all(np.isfinite(u_sys)) and np.all(u_sys >= 0.0)
    assert np.all(u_sys < 0.05)  # symmetric edges: the levels agree
    im = read_gray(tmp_path / "f_3.png")
    g = measure_width(im, 1.0, 250.0, edge_levels=LEVELS)
    assert u_sys[3] == pytest.approx(systematic_u(g.value_mm, g.level_values_mm, LEVELS))


def test_imada_smeared_edges_flagged(imada):
    files, _, results = imada
    rows = flag_smeared([gauge_row(p, r) for p, r in zip(files, results, strict=True)])
    flagged = [i + 1 for i, row in enumerate(rows) if "edge-smeared" in row[4].split(";")]
    assert flagged == [143]  # the cracked frame's smeared edge (its scatter: 2.4 × median)
    assert rows[143][4] != ""  # frame 144, the fracture, is flagged by the gauge itself
    serious = [
        i + 1
        for i, row in enumerate(rows[:139])
        if set(row[4].split(";")) - {"", "outliers-rejected"}
    ]
    assert serious == []


def test_mudic_frames_gain_no_flag():
    files = sorted(shared_data("mudic_frames").glob("ut_*.tif"))
    table = measure_frames(files, "width", px_per_mm=1.0, roi_mm=1400.0, workers=1)
    assert not table["flags"].str.contains("edge-smeared").any()
    assert np.all(np.isfinite(table["width_u_mm"])) and np.all(table["width_u_mm"] > 0)


def test_flag_smeared_needs_a_sequence():
    row = ("f.png", 1.0, 0.01, 100, "", 0.001)
    few = [row] * 3 + [("g.png", 1.0, 0.5, 100, "outliers-rejected", 0.01)]
    assert flag_smeared(few) == few  # fewer than 5 measured frames: not judged
    many = [row] * 6 + [("g.png", 1.0, 0.05, 100, "outliers-rejected", 0.01)]
    assert flag_smeared(many)[-1][4] == "outliers-rejected;edge-smeared"
    assert flag_smeared(many)[:6] == many[:6]
