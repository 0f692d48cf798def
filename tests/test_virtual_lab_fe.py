"""The physical lab (``simulate --physics fe``): a campaign read from the solved sensor."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from stretchcap.errors import StretchcapError

pytest.importorskip("felupe", reason="felupe (extra stretchcap[fem]) not installed")
pytest.importorskip("skfem", reason="scikit-fem (extra stretchcap[fem]) not installed")

from stretchcap.io.results_file import RESULTS_SCHEMA_VERSION
from stretchcap.virtual_lab import DESIGNS, campaign_eps_r, simulate_campaign  # noqa: E402
from stretchcap.virtual_lab.fe_lab import FE_STACKS, solve_design  # noqa: E402

COARSE = {"n_width": 4, "n_layer": 2, "n_air": 4}
GRID = [0.0, 0.4, 0.8, 1.2, 1.6]
PHYSICS_KEYS = {"strain", "capacitance_f", "nu_w_mean", "nu_t_mean", "nu_w_edge", "nu_t_edge",
                "cp_f", "d"}  # fmt: skip


def _fe(tmp, **extra):
    return {"mesh": COARSE, "levels": 1, "grid": GRID, "cache_dir": tmp / "cache", **extra}


@pytest.fixture(scope="module")
def fe_campaign(tmp_path_factory):
    """One design, two samples (a width and a thickness view), the coarsest solve."""
    tmp = tmp_path_factory.mktemp("fe-lab")
    out = simulate_campaign(tmp / "c", designs=["standard"], samples=2, physics="fe",
                            fe=_fe(tmp), workers=1)  # fmt: skip
    return tmp, out


def test_truth_physics_json_holds_the_solve(fe_campaign):
    """DESIGN.md's truth/physics.json: every key, one list per design over its grid; the
    manifest names the stack."""
    tmp, out = fe_campaign
    rec = json.loads((out / "truth" / "physics.json").read_text())
    assert rec["schema_version"] == 1
    d = rec["designs"]["standard"]
    assert PHYSICS_KEYS <= set(d)
    assert all(len(d[k]) == len(GRID) for k in PHYSICS_KEYS)
    assert d["stack"] == "paper-rise"
    assert "stack paper-rise" in (out / "experiment.toml").read_text()
    camp = json.loads((out / "truth" / "campaign.json").read_text())
    assert camp["physics"]["stack"] == "paper-rise"
    # the FE lab has no sample-to-sample scatter of ν
    assert {s["nu_w_offset"] for s in camp["samples"].values()} == {0.0}


def test_meter_reads_the_solved_line_scaled_as_a_parallel_plate(fe_campaign):
    """At rest, a sample's Cp is the solved line's Cp(0) times (w/w_n)(t_n/t)(L0/L0_n) within
    the meter's noise; the truth's C0 is the solve's C(0) times the same factor."""
    tmp, out = fe_campaign
    d = json.loads((out / "truth" / "physics.json").read_text())["designs"]["standard"]
    camp = json.loads((out / "truth" / "campaign.json").read_text())
    nominal = DESIGNS["standard"].geometry(campaign_eps_r())
    for sid, s in camp["samples"].items():
        scale = (s["width_mm"] / (nominal.width * 1e3)) * (
            nominal.thickness * 1e3 / s["thickness_mm"]
        )
        scale *= s["l0_mm"] / (nominal.stretchable_length * 1e3)
        np.testing.assert_allclose(s["c0_pf"], d["capacitance_f"][0] * 1e12 * scale, rtol=1e-9)
        lcr = pd.read_csv(out / sid / "lcr.csv")
        rest = lcr["cp_f"].iloc[:20].mean()
        np.testing.assert_allclose(rest, d["cp_f"][0] * scale, rtol=2e-3)


def test_frames_image_the_free_edge(fe_campaign):
    """The top view's width is the outline's widest point (the edge ratio), wider than the
    section's mean width once stretched."""
    tmp, out = fe_campaign
    t = pd.read_csv(out / "truth" / "standard-1.csv")
    frames = t[t["kind"] == "frame"]
    late = frames["gauge_strain"] > 1.0
    assert (frames.loc[late, "imaged_mm"] > frames.loc[late, "width_mm"]).all()


def test_solve_is_memoised_as_plain_files(fe_campaign):
    """One .npz (no pickle) and one .json per solve; a second campaign reuses it; a damaged
    cache entry is solved again, not trusted."""
    tmp, out = fe_campaign
    cache = tmp / "cache"
    npz = sorted(cache.glob("*.npz"))
    assert len(npz) == 1 and len(list(cache.glob("*.json"))) == 1
    with np.load(npz[0], allow_pickle=False) as z:
        assert "capacitance" in z.files
    design = DESIGNS["standard"]
    again = solve_design(design, "paper-rise", campaign_eps_r(), cache, COARSE, 1, GRID)
    assert npz[0].stem == again.key
    npz[0].write_bytes(b"not an npz")
    redone = solve_design(design, "paper-rise", campaign_eps_r(), cache, COARSE, 1, GRID)
    np.testing.assert_allclose(redone.capacitance, again.capacitance)


def test_both_stacks_and_their_trends(tmp_path):
    """laminate's standard stack gives a falling ν_w, the α = 8 electrode a rising one
    (docs/mechanics.md, "The solved sensor")."""
    assert set(FE_STACKS) == {"paper-rise", "laminate-standard"}
    eps_r = campaign_eps_r()
    slopes = {}
    for name in FE_STACKS:
        s = solve_design(DESIGNS["standard"], name, eps_r, tmp_path, COARSE, 1, GRID)
        slopes[name] = s.nu_w_mean[-1] - s.nu_w_mean[1]
    assert slopes["paper-rise"] > 0 > slopes["laminate-standard"]


def test_fe_refusals(tmp_path, capsys):
    with pytest.raises(StretchcapError, match="physics"):
        simulate_campaign(tmp_path / "a", designs=["standard"], physics="magic")
    with pytest.raises(StretchcapError, match="unknown FE stack"):
        simulate_campaign(tmp_path / "b", designs=["standard"], physics="fe",
                          fe=_fe(tmp_path, stack="nope"))  # fmt: skip
    from stretchcap.cli import main

    code = main(["simulate", str(tmp_path / "c"), "--physics", "fe", "--profile", "cyclic",
                 "--design", "standard"])  # fmt: skip
    assert code == 2 and "single pull" in capsys.readouterr().err


@pytest.fixture(scope="module")
def fe_analysis(fe_campaign):
    from stretchcap.pipeline import analyze

    tmp, out = fe_campaign
    return analyze(out, workers=1)  # no output folder: the figures are not drawn


def test_analyze_reports_each_model_against_the_solve(fe_campaign, fe_analysis):
    """results.json (schema 4) → designs.standard.truth_error.MODEL, recomputed here from
    physics.json and the model's own prediction; the report shows the table."""
    from stretchcap.pipeline.design import predict_within_domain

    tmp, out = fe_campaign
    d = fe_analysis.results["designs"]["standard"]
    assert fe_analysis.results["schema_version"] == RESULTS_SCHEMA_VERSION
    fe = json.loads((out / "truth" / "physics.json").read_text())["designs"]["standard"]
    s = fe_analysis.summaries["standard"]
    strain = np.array(fe["strain"]) * fe["nominal_per_gauge"]
    fe_ratio = np.interp(s.max_strain, strain, fe["capacitance_f"]) / fe["capacitance_f"][0]
    for model, params in s.model_params.items():
        c = predict_within_domain(np.array([s.max_strain]), s.c0, params)[0]
        np.testing.assert_allclose(d["truth_error"][model], c / s.c0 / fe_ratio - 1, rtol=1e-9)
    # the empirical model, fed the edge ratios the camera measures, is within a few % of
    # the solve; the isotropic one is not
    assert abs(d["truth_error"]["empirical"]) < 0.05
    assert abs(d["truth_error"]["isotropic"]) > 0.05
    tp = d["truth_poisson"]
    # like with like: the solve's ratios are the same stretches' against the nominal strain,
    # ν(ε_g) ln(1 + ε_g)/ln(1 + ε_n), as the measured ones are taken
    eps_n = s.max_strain
    eps_g = eps_n / fe["nominal_per_gauge"]
    scale = np.log1p(eps_g) / np.log1p(eps_n)
    assert 1.01 < scale < 1.04  # the gauge strains more than nominal: ≈ 3 % at 150 %
    for direction in ("nu_w", "nu_t"):
        for kind, key in (("mean", "fe_mean"), ("edge", "fe_edge")):
            solved = np.interp(eps_g, fe["strain"], fe[f"{direction}_{kind}"])
            assert tp[direction][key] == pytest.approx(scale * solved, rel=1e-12)
    # what analyze recovers from the frames is the free edge, not the section mean
    assert abs(tp["nu_w"]["measured"] - tp["nu_w"]["fe_edge"]) < 0.02
    assert abs(tp["nu_t"]["measured"] - tp["nu_t"]["fe_edge"]) < 0.03
    from stretchcap.report import write_report

    html = write_report(tmp / "report.html", fe_analysis.results, figures={}).read_text()
    assert "Against the solved sensor" in html and "FE free edge" in html


def test_report_draws_the_truth_figure(fe_campaign, fe_analysis):
    """The physical lab's figure applies to this campaign and draws, per design, the solve's
    C/C0 (truth_curve, which ends at the analysis' largest strain with truth_c_over_c0)
    against each model's, and ν measured against the solve's mean and edge; a lumped
    campaign's report has none (tests/test_report_truth.py)."""
    from stretchcap import report

    results = fe_analysis.results
    d = results["designs"]["standard"]
    curve = d["truth_curve"]
    assert curve["strain"][-1] == pytest.approx(d["truth_strain"], rel=1e-12)
    assert curve["c_over_c0"][-1] == pytest.approx(d["truth_c_over_c0"], rel=1e-12)
    assert curve["nu_t_edge"][-1] == pytest.approx(d["truth_poisson"]["nu_t"]["fe_edge"])
    data = report.FigureData.from_result(fe_analysis)
    assert "figure_truth" in report.figures_for(data)
    fig = report.FIGURES["figure_truth"](report.REPORT_FIGURES["figure_truth"].inputs(data))
    ax_c, ax_nu = fig.axes
    lines = {line.get_label(): line for line in ax_c.get_lines()}
    fe_line = lines.pop("solved sensor (FE)")
    np.testing.assert_allclose(fe_line.get_ydata(), curve["c_over_c0"])
    assert set(lines) == set(report.truth.TRUTH_MODELS) & set(d["truth_error"])
    # each model's curve at ε_max over C0 is the ratio truth_error compares
    for model, line in lines.items():
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        at_max = np.interp(100 * d["truth_strain"], x, y)
        ratio = at_max / d["truth_c_over_c0"] - 1
        assert ratio == pytest.approx(d["truth_error"][model], abs=5e-3), model
    assert len(ax_nu.get_lines()) == 6


def test_no_physics_truth_without_physics_json(tmp_path):
    from stretchcap.pipeline.physics_truth import physics_truth

    assert physics_truth(tmp_path, {"standard": object()}) == {}


def _physics_text(per_gauge: object) -> str:
    """A physics.json of one design whose lists are all there, with ``nominal_per_gauge``."""
    lists = ", ".join(f'"{k}": [0.0, 1.0]' for k in sorted(PHYSICS_KEYS))
    return f'{{"designs": {{"standard": {{{lists}, "nominal_per_gauge": {per_gauge}}}}}}}'


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("[]", "no 'designs' object"),
        ('{"designs": null}', "no 'designs' object"),
        ('{"designs": {"standard": {"strain": [0, 1]}}}', "has no list 'capacitance_f'"),
        (_physics_text(0.0), r"design 'standard': nominal_per_gauge 0\.0 is not a number > 0"),
        (_physics_text('"1"'), r"nominal_per_gauge '1' is not a number > 0"),
        (_physics_text("true"), r"nominal_per_gauge True is not a number > 0"),
        ("{", "physics.json"),
    ],
)
def test_a_bad_physics_truth_file_is_one_clear_error(tmp_path, text, why):
    from stretchcap.errors import StretchcapError
    from stretchcap.pipeline.physics_truth import physics_truth

    (tmp_path / "truth").mkdir()
    (tmp_path / "truth" / "physics.json").write_text(text, encoding="utf-8")
    with pytest.raises(StretchcapError, match=why):
        physics_truth(tmp_path, {"standard": object()})


def test_designs_of_one_section_are_solved_by_one_process():
    """The demo's six designs have four sections: half-length is the standard section
    (a shorter gauge), quarter-length-half-width the half-width one; each group goes to one
    worker, which solves its section once (tests/test_fem_sensor.py)."""
    from stretchcap.virtual_lab.fe_lab import _same_sections

    names = list(DESIGNS)
    eps = campaign_eps_r()
    groups = _same_sections("paper-rise", [(DESIGNS[n], "paper-rise", eps) for n in names])
    assert [[names[k] for k in g] for g in groups] == [
        ["standard", "half-length"], ["half-width", "quarter-length-half-width"],
        ["double-thickness"], ["half-thickness"],
    ]  # fmt: skip
    with pytest.raises(StretchcapError, match="unknown FE stack 'nosuch'"):
        _same_sections("nosuch", [(DESIGNS["standard"], "nosuch", eps)])
