"""stretchcap.pipeline.outputs: the atomic folder writer and the files' units."""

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

    lab = small_campaign
    out = copy_of(small_analysis, tmp_path / "out")

    def files() -> dict[str, bytes]:  # with the per-sample figures (issue 11) in figures/samples
        return {str(p.relative_to(out)): p.read_bytes()
                for p in (out / "figures").rglob("*") if p.is_file()}  # fmt: skip

    before = files()
    assert any(name.startswith("figures/samples/") for name in before)
    code = (
        "import sys, json\nfrom stretchcap.pipeline import analyze\n"
        f"analyze({str(lab)!r}, {str(out)!r}, force=True)\n"
        "print(json.dumps([m for m in ('matplotlib', 'scipy.stats') if m in sys.modules]))"
    )
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert json.loads(proc.stdout) == []
    after = files()
    assert after == before and "figures/.cache.json" in after
