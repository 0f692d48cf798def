"""analyze on a cyclic virtual campaign (issue 14, pipeline part): the cycle metrics in
results.json recover the virtual lab's truth (truth/campaign.json, computed from the
noiseless series C by the same definitions) within the issue's tolerances (hysteresis within
0.5 % FS, total C0 drift within 0.1 pF), and the ν and C fits come from the chosen cycle's
loading branch only."""

import json

import numpy as np
import pytest

from stretchcap.errors import StretchcapError
from stretchcap.pipeline.results import AnalysisSettings
from stretchcap.report import analyze
from stretchcap.virtual_lab import CyclicProfile, simulate_campaign


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("cyclic") / "lab"
    simulate_campaign(
        out,
        ["standard"],
        samples=2,
        seed=3,
        frame_scale=0.3,
        profile=CyclicProfile(cycles=3),
        workers=1,
    )
    return out


@pytest.fixture(scope="module")
def truth(campaign):
    return json.loads((campaign / "truth" / "campaign.json").read_text())


def test_cycle_metrics_recover_the_truth(campaign, truth, tmp_path):
    result = analyze(campaign / "experiment.toml", tmp_path / "out")
    written = json.loads((tmp_path / "out" / "results.json").read_text())
    cycles = written["designs"]["standard"]["cycles"]
    assert cycles["n_samples"] == 2
    for sid, entry in cycles["samples"].items():
        true = truth["samples"][sid]["cycles"]
        assert entry["n_cycles"] == len(true["hysteresis_fs"]) == 3
        # issue 14: hysteresis within 0.5 % FS (measured 0.009–0.045 % FS off, seed 3)
        assert np.max(np.abs(np.subtract(entry["hysteresis_fs"], true["hysteresis_fs"]))) < 0.005
        # issue 14: drift within 0.1 pF (measured 0.008–0.015 pF off; true 0.6–0.7 pF)
        assert abs(entry["c0_drift_pf"]["total"] - true["c0_drift_pf"]["total"]) < 0.1
        _check_drifts(entry, true, next(s for s in result.samples if s.id == sid).cycles)
    metrics = cycles["metrics"]
    true_h = [np.mean(truth["samples"][s]["cycles"]["hysteresis_fs"]) for s in cycles["samples"]]
    assert metrics["hysteresis_fs"]["n"] == 2 and metrics["hysteresis_fs"]["std"] is not None
    # the design mean is of each sample's mean over its settled cycles; the true hysteresis
    # changes by ≈ 0.13 % FS between cycles, within the tolerance either way
    assert abs(metrics["hysteresis_fs"]["mean"] - np.mean(true_h)) < 0.005
    for key in ("c0_drift_pf", "span_drift_pf"):
        assert abs(metrics[key]["mean"] - np.mean(
            [truth["samples"][s]["cycles"][key]["total"] for s in cycles["samples"]]
        )) < 0.1, key  # fmt: skip
    html = (tmp_path / "out" / "report.html").read_text()
    assert "Cyclic tests: design standard" in html
    for sample in result.samples:
        assert sample.ok, sample.error
        # the anchored offset, not cross-correlation's ≈ 130 ms error (docs/cycles.md)
        assert abs(sample.offset_s - truth["samples"][sample.id]["clock_offset_s"]) < 0.02


def _check_drifts(entry, true, record):
    """Issue 26 item 5: results.json's span drift beside the offset drift, both "later minus
    earlier": ``total`` the last cycle's value minus the first's, ``per_cycle`` the slope of
    a straight line over the cycles [pF]; their signs those of the noiseless truth's."""
    c0 = np.asarray(entry["c0_pf"], float)
    span = np.array([m["span"] for m in record["per_cycle"]], float) * 1e12
    for key, values in (("c0_drift_pf", c0), ("span_drift_pf", span)):
        drift = entry[key]
        assert set(drift) >= {"total", "per_cycle"}, key
        assert drift["total"] == pytest.approx(values[-1] - values[0], rel=1e-9), key
        slope = np.polyfit(np.arange(values.size), values, 1)[0]
        assert drift["per_cycle"] == pytest.approx(slope, rel=1e-9), key
        assert np.sign(drift["total"]) == np.sign(true[key]["total"]) != 0, (key, drift, true)
    # the span drift within 0.2 pF of the truth's (measured 0.014 and 0.157 pF off, seed 3;
    # true −0.60 and −0.71 pF, against C0 drifts of +0.60 and +0.71 pF): the span is read at
    # the top of each noisy loading branch, so it is looser than C0's 0.1 pF
    assert abs(entry["span_drift_pf"]["total"] - true["span_drift_pf"]["total"]) < 0.2


def test_fits_use_only_the_chosen_cycles_loading_branch(campaign):
    result = analyze(campaign / "experiment.toml", settings=AnalysisSettings(cycle=1))
    for sample in result.samples:
        rec = sample.cycles
        assert rec["fit_cycle"] == 1
        strain = sample.capacitance["strain"].to_numpy()
        t = sample.capacitance["time_s"].to_numpy()
        # one loading branch: strain never falls by more than the noise, over one cycle's time
        assert np.all(np.diff(strain) > -0.01) and strain.max() > 1.4
        assert t.min() > 40.0  # after cycle 0 (≈ 70 s a cycle at 1× speed, seed 3)
        # the virtual lab takes frames on the first loading only: ν from cycle 0, noted
        assert rec["frames_cycle"] == 0
        assert any("ν from cycle 0" in n for n in rec["notes"])
    frames = result.samples[0].frames
    assert frames is not None and np.isfinite(frames["nu_hencky"]).sum() >= 10


def test_frames_of_the_chosen_cycle_feed_nu(campaign):
    result = analyze(campaign / "experiment.toml", settings=AnalysisSettings(cycle=0))
    for sample in result.samples:
        assert sample.cycles["fit_cycle"] == sample.cycles["frames_cycle"] == 0
        assert not any("ν from cycle" in n for n in sample.cycles["notes"])
        strain = sample.frames["strain"].to_numpy()
        assert np.all(np.diff(strain) > -0.01)  # loading frames only


def test_a_cycle_the_test_lacks_excludes_the_sample(campaign):
    with pytest.raises(StretchcapError, match="cycle 7 asked for the fits, but the test has 3"):
        analyze(campaign / "experiment.toml", settings=AnalysisSettings(cycle=7))


@pytest.mark.slow
def test_the_cache_keeps_the_cycles(campaign, tmp_path):
    first = analyze(campaign / "experiment.toml", tmp_path / "out")
    entries = [json.loads(p.read_text()) for p in (tmp_path / "out" / "cache").glob("*.json")]
    assert len(entries) == 2 and all(e["cycles"]["n_cycles"] == 3 for e in entries)
    again = analyze(campaign / "experiment.toml", tmp_path / "out", force=True)
    assert (
        first.results["designs"]["standard"]["cycles"]
        == again.results["designs"]["standard"]["cycles"]
    )
    assert all(not any(n.startswith("cache entry") for n in s.notes) for s in again.samples)


def test_analyze_cycle_option_is_checked(tmp_path, capsys):
    """`analyze --cycle` takes settled or a cycle number; anything else is one clear line."""
    from stretchcap.cli import main

    for bad in ("first", "-1"):
        assert main(["analyze", str(tmp_path), "--cycle", bad]) == 2
        assert "--cycle" in capsys.readouterr().err
