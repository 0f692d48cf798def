"""The loop from design to measurement (issue 17, item 2's end).

``stretchcap design … --out D --into experiment.toml`` puts the picked candidate and its
prediction into an experiment through the one manifest writer; ``stretchcap simulate
--from`` makes a virtual campaign of that design; ``stretchcap analyze`` compares the
prediction with the measurement. The expected agreement is the demo's tolerance
(``tests/test_demo.py``: the empirical model within 2 % of the virtual lab's C at the
largest strain, with the analysis' C0). The measurement comes from the virtual lab, an
independent forward model (plates in series with the tabs, read through a Cp-D meter,
strain from the Bluehill extension), not from :mod:`stretchcap.design`.
"""

import json
import tomllib

import numpy as np
import pytest

from stretchcap import pipeline
from stretchcap.cli import main
from stretchcap.errors import StretchcapError
from stretchcap.io.manifest import read_designs, read_manifest
from stretchcap.io.manifest_writer import add_designs, design_block
from stretchcap.laminate import standard_stack
from stretchcap.virtual_lab import simulate_campaign
from stretchcap.virtual_lab.campaign import manifest_designs

DESIGN_ARGS = ["design", "--c0-pf", "40:60", "--length-mm", "60:120", "--width-mm", "5:10",
               "--thickness-mm", "0.6", "--format", "json"]  # fmt: skip


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    """design → experiment (via the writer) → simulate --from → analyze, all by the CLI."""
    root = tmp_path_factory.mktemp("loop")
    base = root / "base"  # an experiment to add the design to: one standard sample
    assert main(["simulate", str(base), "--design", "standard", "--samples", "1"]) == 0
    d_out = root / "D"
    args = [*DESIGN_ARGS, "--out", str(d_out), "--into", str(base / "experiment.toml")]
    assert main(args) == 0
    sim = root / "sim"
    assert main(["simulate", str(sim), "--from", str(base / "experiment.toml"),
                 "--design", "designed", "--samples", "3"]) == 0  # fmt: skip
    out = root / "results"
    assert main(["analyze", str(sim), "--out", str(out)]) in (0, 1)
    return {"root": root, "base": base, "D": d_out, "sim": sim, "out": out}


@pytest.mark.slow  # the design → simulate → analyze loop by the CLI (about 10 s)
def test_the_design_lands_in_the_experiment_with_its_prediction(loop):
    picked = json.loads((loop["D"] / "design.json").read_text())
    designs, predictions = read_designs(loop["base"])
    assert set(designs) == {"standard", "designed"}
    assert designs["designed"].length == pytest.approx(picked["length_mm"] * 1e-3, rel=1e-9)
    p = predictions["designed"]
    assert p.c0 == pytest.approx(picked["c0_pf"] * 1e-12, rel=1e-9)
    assert p.ratios == "paper" and p.stack is None  # no --stack: the paper's ratios
    # the experiment's own sample is still read as before
    campaign, _ = read_manifest(loop["base"])
    assert [s.id for s in campaign.samples] == ["standard-1"]


@pytest.mark.slow  # the design → simulate → analyze loop by the CLI (about 10 s)
def test_simulate_from_uses_the_designs_dimensions_and_says_which_ratios(loop):
    truth = json.loads((loop["sim"] / "truth" / "campaign.json").read_text())
    picked = json.loads((loop["D"] / "design.json").read_text())
    entry = truth["designs"]["designed"]
    for key in ("length_mm", "width_mm", "thickness_mm", "eps_r"):
        assert entry[key] == pytest.approx(picked[key], rel=1e-9)
    assert entry["ratios"].startswith("paper")
    assert len(truth["samples"]) == 3
    # the campaign's manifest carries the prediction on to analyze
    campaign, _ = read_manifest(loop["sim"])
    assert set(campaign.predictions) == {"designed"}


@pytest.mark.slow  # the design → simulate → analyze loop by the CLI (about 10 s)
def test_prediction_matches_the_measurement_within_the_demos_2_percent(loop):
    res = json.loads((loop["out"] / "results.json").read_text())
    p = res["designs"]["designed"]["prediction"]
    assert p["strain"] == pytest.approx(1.5, abs=0.01)  # the paper's largest strain
    assert abs(p["error"]) <= 0.02  # the demo's tolerance (tests/test_demo.py)
    # C0 is the absolute part: the prediction's Palmer fringe factor (an upper bound) has
    # no counterpart in the virtual lab's plates, so the prediction is high, by less than
    # the factor itself plus precycling (≤ 3 %, the lab's draw) and scatter.
    assert 0 < p["c0_error"] < 0.25
    # the measurement is the virtual lab's truth: the samples' mean at the largest strain
    result = pipeline.analyze(loop["sim"])
    check = pipeline.truth_check(result, loop["sim"], "designed")
    assert p["measured_c_at_max_pf"] == pytest.approx(check["true_capacitance_f"] * 1e12, rel=0.01)
    html = (loop["out"] / "report.html").read_text()
    assert "Prediction against measurement" in html and 'id="prediction-designed"' in html


def test_a_laminate_prediction_makes_the_virtual_lab_use_the_stack(tmp_path):
    stack_file = tmp_path / "stack.toml"
    assert main([*DESIGN_ARGS, "--limit", "1", "--out", str(tmp_path / "D")]) == 0
    stack_file.write_text((tmp_path / "D" / "STACK.toml").read_text())
    assert main([*DESIGN_ARGS, "--stack", str(stack_file), "--name", "lam",
                 "--out", str(tmp_path / "L")]) == 0  # fmt: skip
    block = tomllib.loads((tmp_path / "L" / "design.toml").read_text())
    pred = block["designs"]["lam"]["prediction"]
    assert pred["ratios"] == "laminate" and pred["stack"] == "STACK.toml"
    specs, ratios, origin = manifest_designs(tmp_path / "L" / "design.toml")
    assert origin["lam"].startswith("laminate")
    # the lab's truth is the laminate solve the prediction used (stretchcap.laminate)
    nu_w, nu_t = ratios["lam"]
    eps = np.array(pred["strain"])
    assert nu_w(eps) == pytest.approx(np.array(json.loads(
        (tmp_path / "L" / "design.json").read_text())["nu_w"]), abs=1e-6)  # fmt: skip
    assert specs["lam"].thickness == pytest.approx(0.6e-3, rel=1e-12)


def test_prediction_file_is_read_relative_to_the_manifest(tmp_path):
    assert main([*DESIGN_ARGS, "--limit", "1", "--out", str(tmp_path / "D")]) == 0
    text = (tmp_path / "D" / "design.toml").read_text()
    fields = tomllib.loads(text)["designs"]["designed"]
    fields.pop("prediction")
    fields["prediction_file"] = "D/design.json"
    manifest = tmp_path / "plan.toml"
    manifest.write_text(design_block("designed", fields, root=tmp_path))
    designs, predictions = read_designs(manifest)
    picked = json.loads((tmp_path / "D" / "design.json").read_text())
    assert predictions["designed"].gauge_factor == pytest.approx(picked["gauge_factor"])
    assert predictions["designed"].source.endswith("design.json)")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"prediction_file": "x.json"}, "give one"),
        (
            {
                "prediction": {
                    "c0_pf": 40.0,
                    "gauge_factor": 1.2,
                    "strain": [0.0, 1.0],
                    "capacitance_pf": [40.0],
                }
            },
            "equal lengths",
        ),  # fmt: skip
        (
            {
                "prediction": {
                    "c0_pf": 40.0,
                    "gauge_factor": 1.2,
                    "strain": [0.0, 1.0],
                    "capacitance_pf": [40.0, 80.0],
                    "ratios": "guess",
                }
            },
            "ratios",
        ),  # fmt: skip
        (
            {
                "prediction": {
                    "c0_pf": -1.0,
                    "gauge_factor": 1.2,
                    "strain": [0.0, 1.0],
                    "capacitance_pf": [40.0, 80.0],
                }
            },
            "c0_pf",
        ),  # fmt: skip
    ],
)
def test_bad_predictions_are_refused_naming_the_key(tmp_path, change, message):
    fields = {"length_mm": 100.0, "width_mm": 10.0, "thickness_mm": 0.6, "eps_r": 3.0,
              "prediction": {"c0_pf": 40.0, "gauge_factor": 1.2, "strain": [0.0, 1.0],
                             "capacitance_pf": [40.0, 80.0]}}  # fmt: skip
    fields.update(change)
    with pytest.raises(StretchcapError, match=message):
        design_block("x", fields, root=tmp_path)


def test_add_designs_reroots_the_stack_path(tmp_path):
    (tmp_path / "D").mkdir()
    fields = {"length_mm": 100.0, "width_mm": 10.0, "thickness_mm": 0.6, "eps_r": 3.0,
              "prediction": {"c0_pf": 40.0, "gauge_factor": 1.2, "strain": [0.0, 1.0],
                             "capacitance_pf": [40.0, 80.0], "ratios": "laminate",
                             "stack": "STACK.toml"}}  # fmt: skip
    (tmp_path / "D" / "design.toml").write_text(design_block("x", fields, root=tmp_path / "D"))
    (tmp_path / "D" / "STACK.toml").write_text("")
    exp = tmp_path / "exp"
    simulate_campaign(exp, designs=["half-length"], samples=1, workers=1)
    add_designs(exp, tmp_path / "D" / "design.toml")
    _, predictions = read_designs(exp)
    assert predictions["x"].stack == (tmp_path / "D" / "STACK.toml").resolve()
    assert not standard_stack().layers == ()  # the default stack the CLI writes exists
