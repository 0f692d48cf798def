"""Design from measured ratios (issue 17, item 1): ``stretchcap design --ratios results.json``.

The ratios come from ``stretchcap analyze`` of a virtual campaign of the paper's standard
design with the demo's (and the paper's) 6 samples, 3 per direction. The virtual lab is an
independent forward model; its truth (``truth/<sample>.csv``, the paper's ratios of
``virtual_lab.paper_ratios``) is read only here. Expected: the candidate of the measured
geometry is predicted at the measured C0 (ε_r is calibrated on it, by construction) and at
the measured C at the largest strain within the demo's 2 % (``tests/test_demo.py``), and
its bootstrap bands hold the truth's C0, C at the largest strain and gauge factor.
"""

import json
import shutil
import tomllib

import numpy as np
import pandas as pd
import pytest

from stretchcap import design as d
from stretchcap.cli import main
from stretchcap.errors import StretchcapError
from stretchcap.io.manifest import read_designs
from stretchcap.io.results_file import read_measured_ratios
from stretchcap.virtual_lab import paper_ratios, simulate_campaign

MM, PF = 1e-3, 1e-12
AT_STANDARD = ["--length-mm", "100", "--width-mm", "10", "--format", "json"]

pytestmark = pytest.mark.slow  # every test reads a 6-sample campaign analyzed here


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    """A 6-sample standard campaign and its analysis (by the command line)."""
    root = tmp_path_factory.mktemp("measured")
    campaign = simulate_campaign(root / "c", designs=["standard"], samples=6, workers=1)
    assert main(["analyze", str(campaign), "--out", str(root / "r")]) in (0, 1)
    return {"campaign": campaign, "results": root / "r"}


def _run(capsys, args):
    code = main(["design", "--c0-pf", "30:70", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def _truth(analysed, strain):
    """Mean over the samples of the measured and the true active C [pF] at ``strain`` and 0."""
    cap = pd.read_csv(analysed["results"] / "capacitance.csv")
    measured, true, true0 = [], [], []
    for sid, g in cap.groupby("sample"):
        g = g.sort_values("strain")
        measured.append(np.interp(strain, g["strain"], g["c_active_pf"]))
        t = pd.read_csv(analysed["campaign"] / "truth" / f"{sid}.csv")
        t = t[(t["kind"] == "lcr") & np.isfinite(t["nominal_strain"])].sort_values("nominal_strain")
        true.append(np.interp(strain, t["nominal_strain"], t["capacitance_pf"]))
        true0.append(np.interp(0.0, t["nominal_strain"], t["capacitance_pf"]))
    return np.mean(measured), np.mean(true), np.mean(true0)


def test_the_measured_design_is_read_with_its_geometry_and_draws(analysed):
    m = read_measured_ratios(analysed["results"])  # the folder stands for its results.json
    res = json.loads((analysed["results"] / "results.json").read_text())["designs"]["standard"]
    assert m.design == "standard" and m.notes == ()
    assert m.nu_w.coefficients == pytest.approx(res["poisson"]["nu_w"]["hencky"]["coefficients"])
    assert (m.length, m.width, m.thickness) == pytest.approx((0.1, 0.01, 0.6e-3))
    assert m.c0 == pytest.approx(res["c0_pf"] * PF)
    assert m.banded and len(m.draws) >= 100  # of analyze's 200 resamples, those with both views


def test_the_measured_geometry_is_predicted_at_the_measurement_with_bands(analysed, capsys):
    code, out, err = _run(capsys, ["--ratios", str(analysed["results"] / "results.json"),
                                   *AT_STANDARD])  # fmt: skip
    assert code == 0, err
    front = json.loads(out)
    assert front["requirements"]["ratios"].startswith("measured (design 'standard'")
    assert front["requirements"]["thickness_mm"] == [0.6]  # the measured design's, by default
    assert any("eps_r" in n for n in front["notes"]) and "note: eps_r" in err
    (c,) = front["candidates"]
    m = read_measured_ratios(analysed["results"])
    assert c["c0_pf"] == pytest.approx(m.c0 / PF, rel=1e-9)  # ε_r calibrated on it
    measured, true, true0 = _truth(analysed, m.max_strain)
    predicted = np.interp(m.max_strain, c["strain"], c["capacitance_pf"])
    assert predicted == pytest.approx(measured, rel=0.02)  # the demo's tolerance
    # the bands (2.5-97.5 % of the bootstrap draws) hold the virtual lab's truth
    low, high = (np.interp(m.max_strain, c["strain"], c[f"capacitance_pf_{s}"]) for s in
                 ("lower", "upper"))  # fmt: skip
    assert low <= true <= high
    assert c["c0_pf_lower"] <= true0 <= c["c0_pf_upper"]
    assert c["gauge_factor_lower"] <= (true / true0 - 1) / m.max_strain <= c["gauge_factor_upper"]
    for key in ("c0_pf", "gauge_factor", "sensitivity_pf", "strain_error_linear"):
        assert c[f"{key}_lower"] <= c[key] <= c[f"{key}_upper"]


def test_bands_hold_the_prediction_from_the_true_ratios(analysed):
    # the same geometry and ε_r with the virtual lab's true ratios (the paper's trends)
    m = read_measured_ratios(analysed["results"])
    req = d.Requirements(c0_range=(0, 1))
    cand = d.predict_candidate(req, m.length, m.width, m.thickness, ratios=m)
    truth = d.predict_candidate(
        d.Requirements(c0_range=(0, 1), eps_r=cand.eps_r), m.length, m.width, m.thickness,
        ratios=paper_ratios("standard"),
    )  # fmt: skip
    low, high = cand.bands["capacitance"]
    assert np.all((low <= truth.capacitance) & (truth.capacitance <= high))
    assert cand.bands["gauge_factor"][0] <= truth.gauge_factor <= cand.bands["gauge_factor"][1]
    # (not asserted: the strain-error band, 3.3-3.8 % FS on seed 0, misses the true ratios'
    # 2.8 %: the frames' ν_t slope is biased the same way on every sample, which resampling
    # samples cannot show; docs/design.md)


def test_the_front_from_measured_ratios_has_bands_and_one_thickness(analysed, capsys):
    code, out, err = _run(capsys, ["--ratios", str(analysed["results"]), "--format", "json"])
    assert code == 0, err
    cands = json.loads(out)["candidates"]
    assert len(cands) > 10
    assert {c["thickness_mm"] for c in cands} == {0.6}
    assert all(c["gauge_factor_lower"] < c["gauge_factor"] < c["gauge_factor_upper"] for c in cands)
    code, out, _ = _run(capsys, ["--ratios", str(analysed["results"]), "--format", "csv",
                                 "--limit", "3"])  # fmt: skip
    assert code == 0 and "gauge_factor_lower,gauge_factor_upper" in out.splitlines()[0]


def test_other_thicknesses_are_refused(analysed, capsys):
    code, _, err = _run(
        capsys, ["--ratios", str(analysed["results"]), "--thickness-mm", "0.36,0.6"]
    )
    assert code == 2
    assert "stretchcap: error: thickness 0.36 mm" in err and "measured at 0.6 mm" in err
    m = read_measured_ratios(analysed["results"])
    with pytest.raises(StretchcapError, match="laminate model"):
        d.predict_candidate(d.Requirements(c0_range=(0, 1)), 0.1, 0.01, 1.1e-3, ratios=m)


def test_requirements_no_design_meets_list_the_nearest_with_bands(analysed, capsys):
    code, out, err = _run(capsys, ["--ratios", str(analysed["results"]), "--min-gauge-factor",
                                   "2", "--format", "json"])  # fmt: skip
    assert code == 2 and "stretchcap: error: no design" in err and "GF 1.2" in err
    nearest = json.loads(out)["candidates"]
    assert len(nearest) == 5 and all("GF" in c["violations"][0] for c in nearest)
    assert all("gauge_factor_lower" in c for c in nearest)


def test_the_picked_design_is_written_with_measured_ratios(analysed, capsys, tmp_path):
    out = tmp_path / "D"
    code, _, err = _run(capsys, ["--ratios", str(analysed["results"]), *AT_STANDARD,
                                 "--name", "again", "--out", str(out)])  # fmt: skip
    assert code == 0, err
    assert not (out / "STACK.toml").exists()  # no stack: the measured design stands for it
    block = tomllib.loads((out / "design.toml").read_text())["designs"]["again"]
    assert block["prediction"]["ratios"] == "measured"
    _, predictions = read_designs(out / "design.toml")
    record = json.loads((out / "design.json").read_text())
    assert predictions["again"].c0 == pytest.approx(record["c0_pf"] * PF)
    assert record["ratios_design"] == "standard" and "gauge_factor_upper" in record


def _copy(analysed, tmp_path, change=None):
    """A copy of the analysis with ``change(results)`` applied to its results.json."""
    dst = tmp_path / "r"
    dst.mkdir()
    for f in ("results.json", "model-standard.json"):
        shutil.copy(analysed["results"] / f, dst / f)
    if change is not None:
        res = json.loads((dst / "results.json").read_text())
        change(res)
        (dst / "results.json").write_text(json.dumps(res))
    return dst


def test_one_sample_per_direction_gives_no_band_and_says_so(analysed, capsys, tmp_path):
    def one_each(res):
        for key in ("nu_w", "nu_t"):
            res["designs"]["standard"]["poisson"][key]["n_samples"] = 1

    code, out, err = _run(capsys, ["--ratios", str(_copy(analysed, tmp_path, one_each)),
                                   *AT_STANDARD])  # fmt: skip
    assert code == 0, err
    assert "one sample per direction" in err and "no bands" in err
    (c,) = json.loads(out)["candidates"]
    assert not any(k.endswith(("_lower", "_upper")) for k in c)


def _drop_curve(res):
    del res["designs"]["standard"]["poisson"]["nu_t"]["hencky"]


def _borrowed(res):
    res["designs"]["standard"]["poisson"]["source"] = "from:half-length"


def _future(res):
    res["schema_version"] = 99


@pytest.mark.parametrize(
    ("change", "extra", "message"),
    [
        (None, ["--ratios-design", "nope"], "no design 'nope' (designs: standard)"),
        (_drop_curve, [], "poisson.nu_t.hencky: no measured ratio curve"),
        (_borrowed, [], "borrowed its ratios from 'half-length'"),
        (_future, [], "schema_version"),
    ],
)
def test_bad_results_files_are_one_error_line(analysed, capsys, tmp_path, change, extra, message):
    folder = _copy(analysed, tmp_path, change)
    code, out, err = _run(capsys, ["--ratios", str(folder / "results.json"), *extra])
    assert code == 2 and out == ""
    assert err.startswith("stretchcap: error: ") and "results.json" in err and message in err
    assert "Traceback" not in err


def test_a_results_file_without_its_model_file_or_not_json_is_refused(analysed, capsys, tmp_path):
    folder = _copy(analysed, tmp_path)
    (folder / "model-standard.json").unlink()
    code, _, err = _run(capsys, ["--ratios", str(folder)])
    assert code == 2 and "model-standard.json: not found" in err
    (folder / "results.json").write_text("{not json")
    code, _, err = _run(capsys, ["--ratios", str(folder)])
    assert code == 2 and err.startswith("stretchcap: error: ") and "results.json" in err
    code, _, err = _run(capsys, ["--ratios-design", "standard"])
    assert code == 2 and "--ratios-design needs --ratios" in err
