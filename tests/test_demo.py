"""`stretchcap demo`: the paper's campaign from the virtual lab, analyzed end to end.

Issue 5's acceptance: on the demo campaign the empirical model predicts C at 150 % within
2 % of the virtual lab's truth while the isotropic one is off by more than 10 %, because
the analysis recovers the ratios from the frames (it never reads truth/; only this check
does, through pipeline.truth_check, whose line the command prints).

The demo runs once per session (``demo_run`` in conftest.py, shared with the README and docs
tests). Its numbers are compared with a golden file taken before the house-in-order issue
moved code (``tests/data/demo_golden.json``): an issue that changes results on purpose
refreshes it in the same commit and says why.
"""

import json
import math
import re
from pathlib import Path

import pytest

from stretchcap._hashing import code_sha256
from stretchcap.cli import main

GOLDEN = Path(__file__).parent / "data" / "demo_golden.json"
# results.json writes floats to 12 significant digits; across machines and the declared
# floors (make test-lowest) BLAS, libm and SciPy may differ in the last digits, so the golden
# numbers are compared to 1e-7 relative (1e-12 absolute)
REL, ABS = 1e-7, 1e-12


@pytest.fixture(scope="module")
def demo(demo_run):
    assert (demo_run / "exit_code").read_text() == "0", (demo_run / "stdout.txt").read_text()
    return demo_run / "run"


def test_demo_writes_the_report_and_models(demo):
    results = demo / "results"
    assert (results / "report.html").is_file()
    res = json.loads((results / "results.json").read_text())
    assert set(res["designs"]) == {
        "standard", "half-length", "half-width", "double-thickness", "half-thickness",
        "quarter-length-half-width",
    }  # fmt: skip
    assert res["designs"]["standard"]["n_samples"] == 6  # the paper: n = 6 (4 for Figure 3)
    assert res["designs"]["half-thickness"]["n_samples"] == 4
    for d in res["designs"].values():
        assert d["gauge_factor"] > 1  # the paper: larger than 1 for all sensor variations
    for name in res["designs"]:
        assert (results / f"model-{name}.json").is_file()
    # the code that made it, which the docs' gallery checks before it reuses the run
    assert (demo / "code_sha256").read_text().strip() == code_sha256()


def test_empirical_within_2_percent_of_truth_isotropic_off_by_more_than_10(demo_run):
    text = " ".join((demo_run / "stdout.txt").read_text(encoding="utf-8").split())
    found = re.search(
        r"standard design at (\d+) %: empirical model ([+-]?[\d.]+) %, isotropic ([+-]?[\d.]+) %",
        text,
    )
    assert found, text
    strain, empirical, isotropic = (float(g) for g in found.groups())
    assert strain == 150
    assert abs(empirical) <= 2.0
    assert isotropic < -10.0


def _compare(want, got, where: str) -> list[str]:
    if isinstance(want, dict):
        if not isinstance(got, dict) or set(want) != set(got):
            return [
                f"{where}: keys {sorted(want)} != {sorted(got) if isinstance(got, dict) else got!r}"
            ]
        return [m for k in want for m in _compare(want[k], got[k], f"{where}.{k}")]
    if isinstance(want, list):
        if not isinstance(got, list) or len(want) != len(got):
            return [f"{where}: {want!r} != {got!r}"]
        return [
            m
            for i, (a, b) in enumerate(zip(want, got, strict=True))
            for m in _compare(a, b, f"{where}[{i}]")
        ]
    if isinstance(want, float) and isinstance(got, int | float) and not isinstance(got, bool):
        if (
            math.isnan(want)
            and math.isnan(got)
            or math.isclose(want, got, rel_tol=REL, abs_tol=ABS)
        ):
            return []
        return [f"{where}: {want!r} != {got!r}"]
    return [] if want == got else [f"{where}: {want!r} != {got!r}"]


def _versions() -> dict[str, str]:
    import cv2
    import numpy
    import pandas
    import PIL
    import scipy

    return {"numpy": numpy.__version__, "scipy": scipy.__version__, "pandas": pandas.__version__,
            "opencv": cv2.__version__, "pillow": PIL.__version__}  # fmt: skip


def test_demo_numbers_match_the_golden_file(demo):
    """The same code on the same libraries gives the same numbers. Other versions do not:
    on the declared floors (make test-lowest: NumPy 2.0.2, SciPy 1.15.2, OpenCV 4.10) the
    demo's ratios' coefficients move by up to 0.4 % and their standard errors by up to 6 %
    (measured this session), far past any tolerance that would still catch a changed
    result, so there the comparison is skipped, naming the versions."""
    golden = json.loads(GOLDEN.read_text(encoding="utf-8"))
    if (now := _versions()) != golden["_versions"]:
        differ = {k: f"{golden['_versions'].get(k)} -> {v}" for k, v in now.items()
                  if golden["_versions"].get(k) != v}  # fmt: skip
        pytest.skip(f"the golden numbers were taken with other library versions: {differ}")
    res = json.loads((demo / "results" / "results.json").read_text(encoding="utf-8"))
    diffs = _compare(golden["designs"], res["designs"], "designs")
    diffs += _compare(golden["samples"], res["samples"], "samples")
    assert not diffs, f"{len(diffs)} differences, first: " + "; ".join(diffs[:5])


def test_demo_refuses_an_existing_folder(demo, capsys):
    assert main(["demo", "--out", str(demo)]) == 2
    err = capsys.readouterr().err
    assert "stretchcap demo --force" in err and "--out DIR" in err  # how to rerun
