"""stretchcap.pipeline.outputs: the atomic folder writer and the files' units."""

import json
from pathlib import Path

import pandas as pd
import pytest

from conftest import copy_of
from stretchcap.errors import StretchcapError
from stretchcap.pipeline.outputs import atomic_folder, file_tables
from stretchcap.pipeline.results import CampaignResult


def test_atomic_folder_replaces_only_when_asked(tmp_path):
    out = tmp_path / "out"
    with atomic_folder(out) as tmp:
        (tmp / "a.txt").write_text("1")
    assert (out / "a.txt").read_text() == "1"
    with pytest.raises(StretchcapError, match="replace=True"), atomic_folder(out) as tmp:
        (tmp / "b.txt").write_text("2")
    assert not (out / "b.txt").exists()
    with atomic_folder(out, replace=True) as tmp:
        (tmp / "b.txt").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == ["b.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no temporary folder left


def test_file_tables_speak_pf_and_mm_in_the_same_column_order():
    poisson = pd.DataFrame(
        {"design": ["d"], "strain": [0.5], "dimension_m": [0.0095], "flags": [""]}
    )
    cap = pd.DataFrame(
        {"design": ["d"], "strain": [0.5], "c_raw_f": [5.1e-11], "c_active_f": [4e-11]}
    )
    models = pd.DataFrame({"design": ["d"], "curve": ["measured fit"], "strain": [0.5],
                           "capacitance_f": [4e-11], "lower_f": [3.9e-11], "upper_f": [4.1e-11]})  # fmt: skip
    result = CampaignResult({}, poisson, pd.DataFrame(), cap, models, {}, [])
    t = file_tables(result)
    assert list(t) == ["poisson", "poisson_mean", "capacitance", "models"]
    assert list(t["poisson"].columns) == ["design", "strain", "dimension_mm", "flags"]
    assert t["poisson"]["dimension_mm"].iloc[0] == pytest.approx(9.5, rel=1e-12)
    assert list(t["capacitance"].columns) == ["design", "strain", "c_raw_pf", "c_active_pf"]
    assert t["models"][["capacitance_pf", "lower_pf", "upper_pf"]].iloc[0].tolist() == (
        pytest.approx([40.0, 39.0, 41.0], rel=1e-12)
    )
    assert "dimension_m" in result.poisson.columns  # the record itself stays SI


def test_rerun_copies_cached_figures_without_matplotlib(
    tmp_path: Path, small_campaign: Path, small_analysis: Path
) -> None:
    """Issue 13 item 2: an unchanged rerun (``--force`` into the same folder) takes every
    figure from the earlier run's ``figures/.cache.json`` (the per-sample ones from the cache
    and ``figures/samples/.cache.json``) and imports neither matplotlib nor scipy.stats (checked through ``sys.modules`` in a fresh interpreter); the bytes are the same."""
    import json
    import os
    import subprocess
    import sys

    from stretchcap.report import analyze

    lab = small_campaign
    out = copy_of(small_analysis, tmp_path / "out")

    def files() -> dict[str, bytes]:  # with the per-sample figures (issue 11) in figures/samples
        return {str(p.relative_to(out)): p.read_bytes()
                for p in (out / "figures").rglob("*") if p.is_file()}  # fmt: skip

    # the shared analysis drew the flagged samples' figures (none of its two): every one now
    assert not any(name.endswith(".png") for name in files() if "/samples/" in name)
    analyze(lab, out, force=True, sample_figures="all")
    before = files()
    pngs = [n for n in before if n.startswith("figures/samples/") and n.endswith(".png")]
    assert len(pngs) == 8  # sync, frames, rc and nu of each sample
    code = (
        "import sys, json\nfrom stretchcap.report import analyze\n"
        f"analyze({str(lab)!r}, {str(out)!r}, force=True, sample_figures='all')\n"
        "print(json.dumps([m for m in ('matplotlib', 'scipy.stats') if m in sys.modules]))"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert json.loads(proc.stdout) == []
    after = files()
    assert after == before and "figures/.cache.json" in after


def test_one_sample_per_direction_is_flagged_everywhere(small_analysis, tmp_path, capsys):
    # issue "honest uncertainty", item 3: the small campaign has one width and one thickness
    # sample; no surface may show its band as a 95 % band, and each says band-from-one-sample
    from stretchcap.cli import main
    from stretchcap.pipeline.results import band_flags

    results = json.loads((small_analysis / "results.json").read_text())
    design = results["designs"]["standard"]
    assert band_flags(design) == ["band-from-one-sample"]
    model = json.loads((small_analysis / "model-standard.json").read_text())
    assert model["band_flags"] == ["band-from-one-sample"] and model["draws"] is None
    path = str(small_analysis / "model-standard.json")
    assert main(["strain", "--model-file", path, "--capacitance-pf", "60", "80", "--format",
                 "json"]) == 0  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert out["strain_lower"] == [None, None] and out["strain_upper"] == [None, None]
    assert out["flags"] == ["band-from-one-sample"] * 2
    assert main(["strain", "--model-file", path, "--capacitance-pf", "60"]) == 0
    table = capsys.readouterr().out
    assert "no 95 % band of the curve (band-from-one-sample)" in " ".join(table.split())
    assert "band-from-one-sample" in (small_analysis / "report.html").read_text()


def test_analyze_table_carries_the_one_sample_warning():
    from rich.console import Console

    from stretchcap.cli.lab import print_design_summary

    class Result:  # the rows the analysis gives (CampaignResult.design_rows)
        def design_rows(self):
            yield {"design": "d", "n": 1, "n_manifest": 1, "nu_w": None, "nu_t": None,
                   "source": "measured", "source_value": "measured", "gauge_factor": 1.3,
                   "max_strain": 1.5, "models": {}, "flags": ["band-from-one-sample"],
                   "warning": "fewer than 2 usable samples: no spread, no bootstrap band",
                   "n_by_direction": {"nu_w": 1, "nu_t": 1}}  # fmt: skip

    console = Console(record=True, width=200)
    print_design_summary(Result(), console)
    text = console.export_text()
    assert "d: fewer than 2 usable samples" in text
    assert "d: band-from-one-sample: ν_w and ν_t from 1 sample" in text


def test_the_campaigns_notes_make_a_clean_sample_flagged_for_its_figures():
    """A sample the campaign flags once every sample has run (two samples naming one file;
    ``--strict`` then excludes for it) is asked for under ``flagged`` as the report will
    show it, with those notes; ``none`` still draws none, and the result is not changed."""
    from stretchcap.pipeline.outputs import SampleDrawing
    from stretchcap.pipeline.results import SampleResult
    from stretchcap.report.writer import ReportWriter

    clean = SampleResult("a", "d", "width")
    shared = {"a": ["tensile.csv is also named by sample b"]}
    assert not SampleDrawing(ReportWriter()).wants(clean)
    assert SampleDrawing(ReportWriter(), shared).wants(clean)
    assert not SampleDrawing(ReportWriter(), {"b": shared["a"]}).wants(clean)  # another's
    assert not SampleDrawing(ReportWriter(sample_figures="none"), shared).wants(clean)
    assert clean.notes == [] and clean.suspect == [] and not clean.flagged
