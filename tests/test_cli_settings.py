"""``analyze``'s settings options (stretchcap.cli._settings) over the manifest's [analysis]
table, over the defaults: what applied is written into results.json, and enters the cache
key; ``check`` shows the settings that will apply."""

from __future__ import annotations

import io
import json
import shutil

import numpy as np
import pandas as pd
import pytest

from stretchcap.cli import main


@pytest.fixture(scope="module")
def lab(small_campaign):
    return small_campaign  # read-only: the tests copy it (_with_analysis)


def _with_analysis(lab, tmp_path, table):
    """A copy of the campaign whose manifest ends with ``[analysis]`` ``table``."""
    copy = tmp_path / "lab"
    shutil.copytree(lab, copy)
    manifest = copy / "experiment.toml"
    manifest.write_text(manifest.read_text() + "\n[analysis]\n" + table, encoding="utf-8")
    return copy


def _results(out):
    return json.loads((out / "results.json").read_text(encoding="utf-8"))


def test_options_over_manifest_over_defaults_into_results(lab, tmp_path, capsys):
    campaign = _with_analysis(lab, tmp_path, "bootstrap = 20\nconstant_nu_strain = 0.1\n")
    out = tmp_path / "out"
    argv = ["analyze", str(campaign), "--out", str(out), "--bootstrap", "10",
            "--fit-range", "0:0.8", "--roi-mm", "30", "--roi-centre-mm", "2", "--seed", "3",
            "--lcr-frequency-hz", "1000", "--nonlinearity-sigma", "4", "--cycle", "0",
            "--no-figures"]  # fmt: skip
    assert main(argv) == 0, capsys.readouterr().err
    settings = _results(out)["settings"]
    assert settings["bootstrap"] == 10  # the command line over the manifest's 20
    assert settings["constant_nu_strain"] == 0.1  # the manifest over the default 0.05
    assert settings["min_nu_strain"] == 0.025  # the default
    assert settings["fit_range"] == [0.0, 0.8]
    assert (settings["width_roi_mm"], settings["width_roi_centre_mm"]) == (30.0, 2.0)
    assert (settings["seed"], settings["lcr_frequency_hz"]) == (3, 1000.0)
    assert (settings["nonlinearity_sigma"], settings["cycle"]) == (4.0, 0)
    design = _results(out)["designs"]["standard"]
    assert design["capacitance_fit"]["fit_range"] == [0.0, 0.8]
    assert "fit_range_found" not in design["capacitance_fit"]  # only with auto


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        (
            "--bootstrap",
            "-1",
            "Invalid value for '--bootstrap': -1 is not in the range 0<=x<=100000",
        ),
        ("--fit-range", "1:0.5", "--fit-range 1:0.5: need 0 <= low < high"),
        (
            "--fit-range",
            "0:1e308",
            "--fit-range 0:1e308: high 1e+308 is beyond the largest plausible strain 10",
        ),
        ("--fit-range", "all", "--fit-range 'all': expected LO:HI (strain, e.g. 0:1) or auto"),
        ("--roi-mm", "0", "Invalid value for '--roi-mm': 0.0 is not in the range 0.0<x<="),
        ("--cycle", "last", '--cycle last: expected "settled" or a cycle number'),
    ],
)
def test_bad_option_values_refused_by_name(lab, tmp_path, capsys, option, value, message):
    assert main(["analyze", str(lab), "--out", str(tmp_path / "o"), option, value]) == 2
    err = capsys.readouterr().err
    assert f"stretchcap: error: {message}" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()  # refused before anything was written


@pytest.mark.slow
def test_manifest_setting_changes_the_cache_key(lab, tmp_path, capsys):
    campaign = _with_analysis(lab, tmp_path, "")
    out = tmp_path / "out"
    assert main(["analyze", str(campaign), "--out", str(out)]) == 0
    first = _results(out)
    assert main(["analyze", str(campaign), "--out", str(out), "--force"]) == 0
    assert _results(out)["input_hashes"] == first["input_hashes"]  # unchanged: cached
    manifest = campaign / "experiment.toml"
    manifest.write_text(manifest.read_text() + "width_roi_mm = 30.0\n", encoding="utf-8")
    assert main(["analyze", str(campaign), "--out", str(out), "--force"]) == 0
    second = _results(out)
    assert second["settings"]["width_roi_mm"] == 30.0
    for sid, key in second["input_hashes"].items():
        assert key != first["input_hashes"][sid]  # a new key: the sample was recomputed
        assert (out / "cache" / f"{key}.json").is_file()
    nu = [r["designs"]["standard"]["poisson"]["nu_w"]["hencky"]["coefficients"]
          for r in (first, second)]  # fmt: skip
    assert nu[0] != nu[1]  # a 30 mm window gauges other rows


def test_check_shows_the_settings_that_apply(lab, tmp_path, capsys):
    campaign = _with_analysis(lab, tmp_path, 'fit_range = "auto"\nbootstrap = 50\n')
    assert main(["check", str(campaign)]) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "settings from [analysis]: fit_range = auto, bootstrap = 50" in out
    assert "settings by default: nonlinearity_sigma = 3, constant_nu_strain = 0.05," in out
    assert main(["check", str(campaign), "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["settings_set"] == ["bootstrap", "fit_range"]
    assert report["settings"]["fit_range"] == "auto" and report["settings"]["seed"] == 0


# ---------------------------------------------------------------------------------------------
# measure's window (gauge_window): the same resolution as analyze's


def _measure(tmp_path, name, *argv):
    """``stretchcap measure ARGV --workers 1``'s CSV as text."""
    out = tmp_path / f"{name}.csv"
    assert main(["measure", *argv, "--workers", "1", "--out", str(out)]) == 0
    return out.read_text(encoding="utf-8")


def _scale_and_frames(campaign, sample_id):
    from stretchcap.io import read_manifest

    sample = {s.id: s for s in read_manifest(campaign)[0].samples}[sample_id]
    return ["--px-per-mm", repr(sample.px_per_mm), str(sample.frames)]


@pytest.mark.slow
def test_measure_gauges_the_width_window_analyze_gauged(lab, tmp_path, capsys):
    """With ``width_roi_centre_mm = -5`` (and a 30 mm window) in the manifest, ``measure
    --experiment --sample`` gauges what ``analyze`` gauged: the per-frame widths of
    ``poisson.csv``, and the same CSV as the window given on the command line."""
    campaign = _with_analysis(lab, tmp_path, "width_roi_mm = 30.0\nwidth_roi_centre_mm = -5.0\n")
    out = tmp_path / "out"
    assert main(["analyze", str(campaign), "--out", str(out), "--bootstrap", "0"]) == 0
    poisson = pd.read_csv(out / "poisson.csv").query("sample == 'standard-1'")
    experiment = ["--experiment", str(campaign), "--sample", "standard-1"]
    text = _measure(tmp_path, "manifest", "width", *experiment)
    measured = pd.read_csv(io.StringIO(text)).set_index("frame")
    assert len(poisson) >= 5  # the loading frames analyze kept
    np.testing.assert_allclose(
        poisson["dimension_mm"], measured.loc[poisson["frame"], "width_mm"], rtol=1e-5
    )  # the CSV's 6 digits
    scale = _scale_and_frames(campaign, "standard-1")
    window = ["--roi-mm", "30", "--roi-centre-mm", "-5"]
    assert text == _measure(tmp_path, "given", "width", *scale, *window)
    assert text != _measure(tmp_path, "centred", "width", *scale, "--roi-mm", "30")
    # the command line over the manifest
    over = ["--roi-mm", "20", "--roi-centre-mm", "3"]
    assert _measure(tmp_path, "over", "width", *experiment, *over) == _measure(
        tmp_path, "over-given", "width", *scale, *over
    )


@pytest.mark.slow  # measure over a campaign's side views (about 9 s)
def test_measure_thickness_takes_thickness_roi_mm(lab, tmp_path, capsys):
    """A thickness sample gauges ``thickness_roi_mm`` (default 2 mm, not the width's 40),
    the manifest's or the command line's; the width's centre does not apply to it."""
    experiment = ["--experiment", str(lab), "--sample", "standard-2"]
    scale = _scale_and_frames(lab, "standard-2")
    default = _measure(tmp_path, "default", "thickness", *experiment)
    assert default == _measure(tmp_path, "two", "thickness", *scale, "--roi-mm", "2")
    assert default == _measure(tmp_path, "plain", "thickness", *scale)  # no manifest: 2 too
    campaign = _with_analysis(lab, tmp_path, "thickness_roi_mm = 3.0\nwidth_roi_centre_mm = -5\n")
    experiment[1] = str(campaign)
    three = _measure(tmp_path, "three", "thickness", *experiment)
    assert three == _measure(tmp_path, "three-given", "thickness", *scale, "--roi-mm", "3")
    assert three != default
    over = _measure(tmp_path, "over", "thickness", *experiment, "--roi-mm", "1.5")
    assert over == _measure(tmp_path, "over-given", "thickness", *scale, "--roi-mm", "1.5")


@pytest.mark.parametrize(
    ("kind", "option", "value", "message"),
    [
        ("width", "--roi-mm", "0", "Invalid value for '--roi-mm': 0.0 is not in the range 0.0<x<="),
        ("thickness", "--roi-mm", "-1", "Invalid value for '--roi-mm': -1.0 is not in the range"),
        (
            "width",
            "--roi-centre-mm",
            "nan",
            "Invalid value for '--roi-centre-mm': nan is not a finite",
        ),
        ("thickness", "--roi-centre-mm", "1", "--roi-centre-mm 1.0: width only (the thickness"),
    ],
)
def test_measure_bad_window_refused_as_analyze_refuses(lab, tmp_path, capsys, kind, option,
                                                       value, message):  # fmt: skip
    sample = {"width": "standard-1", "thickness": "standard-2"}[kind]
    out = tmp_path / "m.csv"
    argv = ["measure", kind, "--experiment", str(lab), "--sample", sample, "--out", str(out)]
    assert main([*argv, option, value]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"stretchcap: error: {message}") and "Traceback" not in err
    assert not out.exists()
    if kind == "width":  # analyze words the same value the same way
        assert main(["analyze", str(lab), "--out", str(tmp_path / "o"), option, value]) == 2
        assert f"stretchcap: error: {message}" in capsys.readouterr().err


def test_gauge_window_without_a_manifest_is_the_analysis_defaults():
    """No manifest (None) and an empty ``[analysis]`` table resolve alike, to
    ``AnalysisSettings``' defaults: 40 mm centred for width, 2 mm for thickness."""
    from stretchcap.cli._settings import gauge_window
    from stretchcap.pipeline import AnalysisSettings

    s = AnalysisSettings()
    for view, expected in (("width", (s.width_roi_mm, s.width_roi_centre_mm)),
                           ("thickness", (s.thickness_roi_mm, 0.0))):  # fmt: skip
        assert gauge_window(view, None, None) == gauge_window(view, None, None, {}) == expected
    assert expected == (2.0, 0.0) and gauge_window("width", None, None) == (40.0, 0.0)
    table = {"width_roi_centre_mm": -5.0, "thickness_roi_mm": 3.0}
    assert gauge_window("thickness", None, 0.0, table) == (3.0, 0.0)
    assert gauge_window("width", 25.0, None, table) == (25.0, -5.0)
