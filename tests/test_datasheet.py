"""``stretchcap datasheet``: one page per design, HTML and PDF, from a campaign or its results."""

import json

import pytest

from stretchcap.cli import main
from stretchcap.datasheet import sample_cycles, write_datasheets
from stretchcap.io import read_manifest
from stretchcap.virtual_lab import CyclicProfile, simulate_campaign


@pytest.fixture(scope="module")
def cyclic_lab(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "lab"
    simulate_campaign(
        out,
        ["standard"],
        samples=1,
        seed=2,
        frame_scale=0.3,
        profile=CyclicProfile(cycles=2),
        workers=1,
    )
    return out


@pytest.mark.slow
def test_datasheet_from_experiment_then_results(cyclic_lab, tmp_path, capsys):
    code = main(["datasheet", str(cyclic_lab), "--out", str(tmp_path / "sheets")])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    html_page = tmp_path / "sheets" / "datasheet-standard.html"
    pdf = tmp_path / "sheets" / "datasheet-standard.pdf"
    assert out.split() == [str(html_page), str(pdf)]
    assert pdf.read_bytes().startswith(b"%PDF")  # Matplotlib's PDF backend
    text = html_page.read_text(encoding="utf-8")
    for row in (
        "hysteresis [% FS]",
        "GF loading",
        "working range",
        "C0 drift over the test (at rest length)",
        "span drift per cycle",
        "Calibration: model",
    ):
        assert row in text
    # RESULTS: the analysis written under OUT/analysis, read back as results
    results = tmp_path / "sheets" / "analysis"
    assert json.loads((results / "results.json").read_text())["designs"]["standard"]
    paths = write_datasheets(results, tmp_path / "again")
    assert [p.name for p in paths] == ["datasheet-standard.html", "datasheet-standard.pdf"]
    assert "hysteresis [% FS]" in paths[0].read_text(encoding="utf-8")


def test_single_pull_has_no_cycle_metrics(tmp_path):
    lab = simulate_campaign(
        tmp_path / "lab", ["standard"], samples=1, seed=1, frame_scale=0.3, workers=1
    )
    campaign, _ = read_manifest(lab / "experiment.toml")
    got = sample_cycles(campaign.samples[0])
    assert got.report is None and "no complete cycle" in got.note  # never a made-up metric


def test_neither_campaign_nor_results_is_exit_2(tmp_path, capsys):
    code = main(["datasheet", str(tmp_path)])
    _, err = capsys.readouterr()
    assert code == 2 and err.startswith("stretchcap: error: ") and "neither a campaign" in err


@pytest.mark.slow
def test_single_pull_campaign_gets_a_datasheet(tmp_path):
    """A single-pull campaign (the README's) gets its sheet: the C–ε curve pairs readings on
    one clock, and the metrics table says there is no cycle."""
    lab = simulate_campaign(tmp_path / "lab", designs=["standard"], samples=1, seed=1,
                            frame_scale=0.5, workers=1)  # fmt: skip
    campaign, _ = read_manifest(lab)
    one = sample_cycles(campaign.samples[0])
    assert one.report is None and len(one.strain) == len(one.capacitance) > 0
    paths = write_datasheets(lab, tmp_path / "sheet")
    assert sorted(p.suffix for p in paths) == [".html", ".pdf"]
    assert all(p.stat().st_size > 0 for p in paths)


def _results(tmp_path, text: str):
    folder = tmp_path / "res"
    folder.mkdir()
    (folder / "results.json").write_text(text)
    return folder / "results.json"


_RESULTS = {
    "schema_version": 6,
    "designs": {"standard": {"c0_pf": 50.0, "gauge_factor": 0.9, "max_strain": 1.5}},
}


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (json.dumps(_RESULTS).replace("50.0", "1e308"), ["designs.standard.c0_pf = 1e+308"]),
        (json.dumps(_RESULTS).replace("1.5", "NaN"), ["designs.standard.max_strain = nan"]),
        ('{"schema_version": ' + "9" * 5000 + "}", ["more than 4300 digits: not a file"]),
        ("[" * 100_000, ["nested 100000 deep (at most 64)"]),
        (json.dumps({**_RESULTS, "schema_version": 999}), ["schema_version", "999"]),
        (json.dumps({"designs": _RESULTS["designs"]}), ["no schema_version"]),
    ],
)
def test_results_beyond_reason_are_refused_naming_the_key(tmp_path, capsys, text, words):
    """Trust round two: 1e308 or NaN everywhere made a datasheet stating C0 = 1e308 pF; 5000
    digits or deep nesting gave Python's words; the bounded reader of model files now."""
    path = _results(tmp_path, text)
    assert main(["datasheet", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"stretchcap: error: {path}"), err
    assert all(w in err[0] for w in words), err[0]
    assert "sys.set_int" not in err[0] and "recursion" not in err[0]
    assert not (tmp_path / "out").exists()
