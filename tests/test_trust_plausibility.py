"""Issue 10, items 4 and 5: plausibility checks per sample, stated in its notes.

Each case breaks one thing in a copy of a small virtual campaign and asserts the reason in
``results.json``'s ``samples`` table: a note marked suspect (used, ``--strict`` excludes it)
or the sample excluded (refused) with the reason.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from _trust import replace_in_manifest, variant
from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.pipeline import analyze


@pytest.fixture(scope="module")
def campaign(small_campaign):
    return small_campaign  # read-only (conftest.py); the tests edit copies


def _truncate_lcr(root: Path) -> None:
    path = root / "standard-1" / "lcr.csv"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[: len(lines) // 2]))


def _extra_frame(root: Path) -> None:
    frames = root / "standard-1" / "frames"
    shutil.copy(frames / "frame_0000.png", frames / "extra.png")


def _blank_frames(root: Path) -> None:
    for png in (root / "standard-1" / "frames").glob("*.png"):
        shape = np.asarray(Image.open(png)).shape
        Image.fromarray(np.full(shape[:2], 128, np.uint8)).save(png)


def _missing_frame(root: Path) -> None:
    (root / "standard-1" / "frames" / "frame_0005.png").unlink()


# (edit, sample, "suspect" | "excluded", text of the reason)
CASES = {
    "c0-far-from-geometry": (replace_in_manifest("eps_r = ", "eps_r = 3"), "standard-1",
                             "suspect", "its design's geometry predicts"),
    "l0-factor": (replace_in_manifest("l0_mm = 112.3", "l0_mm = 290"), "standard-1",
                  "suspect", "L0 290 mm"),
    "l0-in-metres": (replace_in_manifest("l0_mm = 112.9", "l0_mm = 0.1129"), "standard-2",
                     "excluded", "wrong unit"),
    "log-ends-early": (_truncate_lcr, "standard-1", "suspect", "the LCR log ends at"),
    "same-file-twice": (replace_in_manifest('tensile = "standard-2/', 'tensile = "standard-1/'),
                        "standard-2", "suspect", "also named by sample standard-1"),
    "frame-not-in-frame-times": (_extra_frame, "standard-1", "suspect",
                                 "absent from the frame-time file"),
    "frame-times-lists-a-missing-frame": (_missing_frame, "standard-1", "excluded",
                                          "frame_0005.png"),
    "all-frames-flagged": (_blank_frames, "standard-1", "excluded", "in any frame"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(CASES))
def test_each_check_states_its_reason(campaign, tmp_path, case):
    edit, sid, kind, text = CASES[case]
    result = analyze(variant(campaign, tmp_path / "c", edit))
    entry = result.results["samples"][sid]
    if kind == "suspect":
        assert entry["excluded"] is None
        assert any(text in n for n in entry["suspect"]), entry
        assert set(entry["suspect"]) <= set(entry["notes"])
    else:
        assert entry["excluded"] is not None and text in entry["excluded"], entry
        assert result.results["excluded_samples"][sid] == entry["excluded"]  # kept one release


def test_a_tab_longer_than_the_gauge_is_refused(campaign, tmp_path):
    edit = replace_in_manifest("tab_length_mm = 15.0", "tab_length_mm = 150.0")
    with pytest.raises(StretchcapError, match="tab length 150 mm is longer than its gauge"):
        analyze(variant(campaign, tmp_path / "c", edit))


def test_the_clean_campaign_has_no_note(campaign):
    result = analyze(campaign)
    for sid, entry in result.results["samples"].items():
        u = entry.pop("nu_hencky_u_median")  # the gauge's u of its ν (issue 12 item 3)
        u_sys = entry.pop("nu_hencky_u_sys_median")  # its systematic part (issue 26 item 2)
        assert entry == {"design": "standard", "notes": [], "suspect": [], "excluded": None}, sid
        assert 0 < u < 0.1 and 0 <= u_sys <= u, sid
    assert result.results["manifest_samples"] == {"standard": 2}


def test_thresholds_are_stated_in_paper():
    assert paper.C0_FACTOR_RANGE == (0.5, 2.0) and paper.L0_FACTOR_RANGE == (0.5, 2.0)
    for name in ("MAX_PLAUSIBLE_STRAIN", "LOG_END_FRACTION", "MAX_GRID_POINTS",
                 "MAX_BOOTSTRAP_DRAWS", "MAX_WORKERS_PER_CORE", "MAX_SIMULATED_SAMPLES",
                 "FRAME_SCALE_RANGE"):  # fmt: skip
        assert hasattr(paper, name), name
