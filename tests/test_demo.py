"""`stretchcap demo`: the paper's campaign from the virtual lab, analyzed end to end.

Issue 5's acceptance: on the demo campaign the empirical model predicts C at 150 % within
2 % of the virtual lab's truth while the isotropic one is off by more than 10 %, because
the analysis recovers the ratios from the frames (it never reads truth/; only this check
does, through pipeline.truth_check).
"""

import json

import pytest

from stretchcap import pipeline
from stretchcap.cli import main


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "run"
    code = main(["demo", "--out", str(out)])
    assert code == 0
    return out


def test_demo_writes_the_report_and_models(demo, capsys):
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


def test_empirical_within_2_percent_of_truth_isotropic_off_by_more_than_10(demo):
    campaign = demo / "campaign"
    result = pipeline.analyze(campaign)  # the same analysis, in memory
    check = pipeline.truth_check(result, campaign)
    assert check["strain"] == pytest.approx(1.5, abs=0.01)
    assert abs(check["empirical_error"]) <= 0.02
    assert check["isotropic_error"] < -0.10


def test_demo_refuses_an_existing_folder(demo, capsys):
    assert main(["demo", "--out", str(demo)]) == 2
    assert "--force" in capsys.readouterr().err
