"""The gauge's standard uncertainty (``GaugeResult.u_mm``, ``*_u_mm``) and the sequence flag
"edge-smeared" (issue 12, item 3), on the real Imada and muDIC frames (../shared/data) and on
rendered frames of known width."""

from __future__ import annotations

import numpy as np
import pytest

from _shared import shared_data
from stretchcap.imaging import measure_frames, measure_width
from stretchcap.imaging.sequence import flag_smeared
from stretchcap.io.frames import gauge_row, read_gray
from test_imaging import cases, strip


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


def test_imada_uncertainty_covers_half_level(imada):
    files, images, results = imada
    u = np.array([r.u_mm for r in results[:142]])
    assert np.all(np.isfinite(u)) and np.all(u > 0)
    ref = np.array([half_level_width(im, slice(380, 580)) for im in images[:142]])
    diff = np.array([r.value_mm for r in results[:142]]) - ref[:, 0]
    covered = np.abs(diff) <= 2.0 * np.hypot(u, ref[:, 1])
    # issue 12: >= 95 % of frames 1–142 (measured: 100 %; mean difference +0.59 px, s.d.
    # 0.52 px; median u 1.28 px, 1.6 % of the width)
    assert covered.mean() >= 0.95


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


def test_uncertainty_covers_rendered_truth():
    """On rendered blurred steps (tests/test_imaging.py's renderer) the error is within 2 u."""
    errors, u = [], []
    for case in cases(12, seed=11):
        r = measure_width(strip(**case), px_per_mm=10.0, roi_mm=40.0)
        errors.append(r.value_mm * 10.0 - case["width"])
        u.append(r.u_mm * 10.0)
    errors, u = np.array(errors), np.array(u)
    assert np.all(np.abs(errors) <= 2.0 * u)
    assert np.median(u) < 0.15  # sharp steps: u stays at issue 4's max error or below


def test_flag_smeared_needs_a_sequence():
    row = ("f.png", 1.0, 0.01, 100, "", 0.001)
    few = [row] * 3 + [("g.png", 1.0, 0.5, 100, "outliers-rejected", 0.01)]
    assert flag_smeared(few) == few  # fewer than 5 measured frames: not judged
    many = [row] * 6 + [("g.png", 1.0, 0.05, 100, "outliers-rejected", 0.01)]
    assert flag_smeared(many)[-1][4] == "outliers-rejected;edge-smeared"
    assert flag_smeared(many)[:6] == many[:6]
