"""stretchcap.pipeline.campaign: the analysis of small virtual campaigns end to end.

The campaigns come from the virtual lab (stretchcap.virtual_lab); expected numbers are its
truth (the paper's trends) with the tolerances stated at each assertion.
"""

import json
import shutil

import numpy as np
import pandas as pd
import pytest

from stretchcap import pipeline, report
from stretchcap.cli import main
from stretchcap.errors import StretchcapError
from stretchcap.pipeline.results import DesignRole, SourceKind
from stretchcap.poisson import PoissonCurve
from stretchcap.virtual_lab import simulate_campaign


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaign") / "lab"
    simulate_campaign(
        root, designs=["standard", "double-thickness", "half-thickness"], samples=2, seed=3
    )
    return root


PROGRESS = []  # the events the analyzed fixture's run reported


@pytest.fixture(scope="module")
def analyzed(campaign, tmp_path_factory):
    out = tmp_path_factory.mktemp("out") / "results"
    return report.analyze(campaign, out, workers=2, progress=PROGRESS.append)


def test_progress_reports_every_sample_through_the_callback(analyzed):
    ids = {r.id for r in analyzed.samples}
    assert [e.done for e in PROGRESS] == list(range(1, len(ids) + 1))
    assert {e.total for e in PROGRESS} == {len(ids)}
    assert {e.sample_id for e in PROGRESS} == ids


def test_design_table_rows_are_plain_values(analyzed):
    from stretchcap.report.table import iter_design_table

    rows = {r["design"]: r for r in iter_design_table(analyzed)}
    assert rows["half-thickness"]["source"] == "from standard"  # what the CLI prints
    assert rows["half-thickness"]["source_value"] == "from:standard"
    assert rows["standard"]["source"] == rows["standard"]["source_value"] == "measured"
    nu_w = analyzed.results["designs"]["standard"]["poisson"]["nu_w"]["hencky"]["coefficients"]
    assert rows["standard"]["nu_w"] == f"{nu_w[0]:.3f} + ({nu_w[1]:.3f}) ε"
    assert rows["standard"]["n"] == 2 and isinstance(rows["standard"]["gauge_factor"], float)


def test_records_are_si_and_files_keep_their_units(analyzed):
    # the records hold F and m; capacitance.csv and poisson.csv hold pF and mm (the same
    # numbers × 1e12 and × 1e3, to floating-point round-off)
    cap = pd.read_csv(analyzed.out / "capacitance.csv")
    np.testing.assert_allclose(cap["c_active_pf"], analyzed.capacitance["c_active_f"] * 1e12)
    assert 20 < cap["c_active_pf"].median() < 200  # pF of a sensor of C0 ≈ 50 pF
    p = pd.read_csv(analyzed.out / "poisson.csv")
    np.testing.assert_allclose(p["dimension_mm"], analyzed.poisson["dimension_m"] * 1e3)
    assert analyzed.summaries["standard"].c0 == pytest.approx(
        analyzed.results["designs"]["standard"]["c0_pf"] * 1e-12, rel=1e-12
    )


def test_outputs_are_written(analyzed):
    out = analyzed.out
    for name in ("results.json", "poisson.csv", "capacitance.csv", "models.csv", "report.html"):
        assert (out / name).is_file(), name
    assert (out / "model-standard.json").is_file()
    assert list((out / "figures").glob("*.png")) and list((out / "figures").glob("*.svg"))
    assert not list(out.parent.glob(".results.*"))  # no temporary folder left behind


def test_results_json_contract(analyzed):
    # DESIGN.md: at least schema_version and per design n_samples, poisson, gauge_factor,
    # max_strain and per model the two errors at max
    res = json.loads((analyzed.out / "results.json").read_text())
    assert res["schema_version"] == pipeline.SCHEMA_VERSION
    std = res["designs"]["standard"]
    assert std["n_samples"] == 2
    assert {"nu_w", "nu_t"} <= set(std["poisson"])
    assert std["gauge_factor"] > 1  # the paper: > 1 for every design
    assert std["max_strain"] == pytest.approx(1.5, abs=0.02)
    for model in (
        "isotropic",
        "linear-elastic",
        "hyperelastic",
        "empirical",
        "empirical-incompressible",
    ):
        assert {"capacitance_error_at_max", "strain_error_at_max"} <= set(std["models"][model])
    # the isotropic model is far low at 150 %, the empirical model close (paper, Figure 2a)
    assert std["models"]["isotropic"]["capacitance_error_at_max"] < -0.10
    assert abs(std["models"]["empirical"]["capacitance_error_at_max"]) < 0.06
    pred = res["designs"]["half-thickness"]
    assert pred["poisson"]["source"] == "from:standard"
    assert pred["poisson"]["source_text"] == "from standard"
    assert std["poisson"]["source"] == "measured"
    assert "empirical (thickness-extrapolated ν)" in pred["models"]


def test_ratios_recovered_from_frames(analyzed):
    # the virtual lab's truth: ν_w = 0.30 → 0.39, ν_t = 0.62 → 0.56 at gauge strain; the
    # analysis measures against nominal strain (as the paper), which reads ν_w slightly high
    nu_w = PoissonCurve.from_dict(
        analyzed.results["designs"]["standard"]["poisson"]["nu_w"]["hencky"]
    )
    assert nu_w(0.05) == pytest.approx(0.30, abs=0.03)
    assert nu_w(1.5) == pytest.approx(0.39, abs=0.03)
    assert nu_w(1.5) > nu_w(0.05)  # strain dependent, rising as the paper found
    nu_t = PoissonCurve.from_dict(
        analyzed.results["designs"]["standard"]["poisson"]["nu_t"]["hencky"]
    )
    # one thickness-view sample here (36 px thick at 60 px/mm, the tracker's frame-to-frame
    # noise about 1 %): the truth 0.59 at 75 % within 0.05, and falling as the paper found
    assert nu_t(0.75) == pytest.approx(0.59, abs=0.05)
    assert nu_t(1.5) < nu_t(0.05)


def test_tidy_tables(analyzed):
    p = pd.read_csv(analyzed.out / "poisson.csv")
    assert {"design", "sample", "direction", "strain", "nu_hencky", "nu_cauchy"} <= set(p.columns)
    m = pd.read_csv(analyzed.out / "models.csv")
    fit = m[(m.design == "standard") & (m.curve == "measured fit")]
    assert np.all(fit.lower_pf < fit.capacitance_pf) and np.all(fit.capacitance_pf < fit.upper_pf)
    emp = m[(m.design == "standard") & (m.curve == "empirical")]
    assert emp.lower_pf.notna().all()  # the bootstrap band


def test_existing_output_needs_force_and_cache_is_reused(analyzed, campaign):
    with pytest.raises(StretchcapError, match="--force"):
        report.analyze(campaign, analyzed.out)
    before = {p.name for p in (analyzed.out / "cache").iterdir()}
    again = report.analyze(campaign, analyzed.out, force=True)
    assert {p.name for p in (again.out / "cache").iterdir()} == before
    same = [
        json.dumps(r.results["designs"]["standard"]["models"], sort_keys=True)
        for r in (again, analyzed)
    ]
    assert same[0] == same[1]  # (as text: NaN, where Eq 4 is past its pole, is not == NaN)


@pytest.fixture(scope="module")
def no_width_view(campaign, tmp_path_factory):
    """The campaign with the standard design's only width-view sample unreadable."""
    lab = tmp_path_factory.mktemp("no-width") / "lab"
    shutil.copytree(campaign, lab)
    (lab / "standard-1" / "lcr.csv").write_text("time_s,cp_f,d\n")  # an empty log
    return pipeline.analyze(lab)


def test_bad_sample_is_left_out_and_named(no_width_view):
    res = no_width_view.results
    assert "standard-1" in res["excluded_samples"]
    assert res["designs"]["standard"]["n_samples"] == 1
    assert "standard-1" in res["designs"]["standard"]["excluded"]
    # its only width-view sample is gone: ν_w comes from near incompressibility
    assert res["designs"]["standard"]["poisson"]["source"] == "complement"
    assert "no width view" in res["designs"]["standard"]["poisson"]["source_text"]


def test_standard_stays_the_reference_without_its_width_view(no_width_view):
    # regression (issue 9): the display text "measured (ν_w = 0.94 − ν_t: no width view)"
    # no longer matched "measured", so the half-thickness design was predicted from the
    # double-thickness design instead of the standard one
    summaries = no_width_view.summaries
    assert summaries["standard"].source.kind is SourceKind.COMPLEMENT
    assert summaries["standard"].role is DesignRole.REFERENCE
    assert summaries["double-thickness"].role is DesignRole.MEASURED
    assert summaries["half-thickness"].role is DesignRole.PREDICTED
    pred = no_width_view.results["designs"]["half-thickness"]["poisson"]
    assert pred["source"] == "from:standard"
    assert pred["source_text"] == "from standard"
    # its standard-ν model uses the standard design's (complemented) ratios, exactly
    std_nu = summaries["standard"].model_params["empirical"]
    used = summaries["half-thickness"].model_params["empirical (standard ν)"]
    assert used["nu_w"].coefficients == std_nu["nu_w"].coefficients
    assert used["nu_t"].coefficients == std_nu["nu_t"].coefficients


def test_nothing_usable_is_exit_2(campaign, tmp_path, capsys):
    lab = tmp_path / "lab"
    shutil.copytree(campaign, lab)
    for d in lab.iterdir():
        if (d / "lcr.csv").exists():
            (d / "lcr.csv").write_text("garbage\n\x00\x01")
    code = main(["analyze", str(lab), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("stretchcap: error: ") and "no usable sample" in err
    assert not (tmp_path / "out").exists()


def test_cli_analyze_and_summary(campaign, analyzed, tmp_path, capsys):
    """`analyze --no-figures` writes the numbers of the run with figures (the module's),
    without figures/ or report.html, and says where the results are."""
    code = main(["analyze", str(campaign), "--out", str(tmp_path / "r"), "--format", "json",
                 "--no-figures"])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0
    written = json.loads(out)
    assert written["designs"]["standard"]["n_samples"] == 2
    with_figures = json.loads((analyzed.out / "results.json").read_text(encoding="utf-8"))
    assert written["designs"] == with_figures["designs"]
    assert not (tmp_path / "r" / "figures").exists()
    assert not (tmp_path / "r" / "report.html").exists()
    assert {p.name for p in (tmp_path / "r").glob("*.csv")} == {p.name for p in
            analyzed.out.glob("*.csv")}  # fmt: skip
    assert main(["analyze", str(campaign), "--out", str(tmp_path / "t"), "--no-figures"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == (
        f"results: {tmp_path / 't' / 'results.json'} (--no-figures: no figures or report)"
    )


@pytest.mark.parametrize("option", [["--no-titles"], ["--sample-figures", "all"]])
def test_no_figures_refuses_the_drawing_options(campaign, tmp_path, capsys, option):
    assert main(["analyze", str(campaign), "--out", str(tmp_path / "r"), "--no-figures",
                 *option]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert (
        err
        == f"stretchcap: error: --no-figures: draws no figures, so {' '.join(option)} has no effect\n"
    )
    assert not (tmp_path / "r").exists()


def test_dask_local_cluster(campaign, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        res = pipeline.analyze(campaign, scheduler=cluster.scheduler_address).results
    assert res["designs"]["standard"]["n_samples"] == 2


@pytest.mark.slow
def test_cache_key_follows_the_design(campaign, tmp_path):
    # a changed design (here its tabs) must not reuse per-sample results made for the old one
    lab = tmp_path / "lab"
    shutil.copytree(campaign, lab)
    out = tmp_path / "out"
    first = report.analyze(lab, out)
    toml = lab / "experiment.toml"
    toml.write_text(toml.read_text().replace("tab_length_mm = 15.0", "tab_length_mm = 30.0"))
    again = report.analyze(lab, out, force=True)
    fresh = pipeline.analyze(lab)
    c0 = [r.results["designs"]["standard"]["c0_pf"] for r in (first, again, fresh)]
    assert c0[1] == pytest.approx(c0[2], rel=1e-12) and c0[1] < c0[0]


@pytest.mark.slow
def test_cp_rp_logs_are_rc_corrected_like_cp_d(campaign, tmp_path):
    # the same readings written as Cp-Rp (Rp = 1/(ω Cp D) at the paper's 400 Hz) give the
    # same corrected capacitance as the Cp-D log, to 0.1 %: the clock-offset estimate uses
    # Cp(1 + D²) where D is logged and Cp otherwise, so the two offsets differ by a few ms
    lab = tmp_path / "lab"
    shutil.copytree(campaign, lab)
    for d in lab.iterdir():
        log = d / "lcr.csv"
        if log.exists():
            df = pd.read_csv(log)
            rp = 1.0 / (2 * np.pi * 400.0 * df["cp_f"] * df["d"])
            pd.DataFrame({"time_s": df["time_s"], "cp_f": df["cp_f"], "rp_ohm": rp}).to_csv(
                log, index=False
            )
    res = pipeline.analyze(lab).results["designs"]["standard"]
    ref = pipeline.analyze(campaign).results["designs"]["standard"]
    assert res["capacitance_fit"]["at_max_pf"] == pytest.approx(
        ref["capacitance_fit"]["at_max_pf"], rel=1e-3
    )


def test_no_design_analyzed_names_each_design_in_a_sentence(small_campaign, monkeypatch):
    # the audit's `no design could be analyzed: {'half-thickness': "design ..."}`: a dict's
    # repr; now each design's reason, named once
    from stretchcap.pipeline import campaign

    def refuse(name, *args):
        return None, "no measured ratios"

    monkeypatch.setattr(campaign, "_summary_or_error", refuse)
    with pytest.raises(StretchcapError) as err:
        pipeline.analyze(small_campaign)
    assert str(err.value) == "no design could be analyzed: design 'standard': no measured ratios"


@pytest.mark.slow  # a campaign analyzed; the fast suite has SampleDrawing's own test
def test_samples_sharing_a_file_get_their_figures_under_flagged(small_campaign, tmp_path):
    """Two samples naming one file (a note the campaign adds after they ran) have their
    per-sample figures drawn under the default ``--sample-figures flagged``, in their
    workers, as a sample its own analysis flagged (issue 27)."""
    from _trust import replace_in_manifest, variant
    from stretchcap.pipeline.figure_cache import PNG_SIGNATURE
    from stretchcap.report.writer import ReportWriter

    class Cheap(ReportWriter):  # which samples are drawn is tested, not matplotlib
        def draw_sample(self, trace, sample):
            return {"sync": PNG_SIGNATURE + sample.encode()}

        def start(self, result, tables, folder, earlier, pool):
            return lambda: None

    dup = replace_in_manifest('tensile = "standard-2/', 'tensile = "standard-1/')
    root = variant(small_campaign, tmp_path / "dup", dup)
    got = pipeline.analyze(root, tmp_path / "out", figures=Cheap())
    for s in got.samples:
        assert any("also named by" in n for n in s.notes) and s.ok, s.id
        assert s.drawn and not s.figures_skipped and set(s.figures) == {"sync"}, s.id
    assert len(list((tmp_path / "out" / "cache").glob("*.sync.png"))) == 2
