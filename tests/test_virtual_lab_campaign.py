"""Tests of a virtual campaign written end to end (:mod:`stretchcap.virtual_lab`: campaign,
writers, render, truth) and
``stretchcap simulate``."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from stretchcap.cli import main
from stretchcap.errors import StretchcapError
from stretchcap.poisson import PoissonCurve
from stretchcap.virtual_lab import SimulationProgress, campaign_eps_r, simulate_campaign

# every field docs/manifest.md lists
DESIGN_FIELDS = {
    "length_mm",
    "width_mm",
    "thickness_mm",
    "electrode_thickness_mm",
    "eps_r",
    "tab_length_mm",
    "transition_length_mm",
    "measure_poisson",
}
SAMPLE_FIELDS = {"id", "design", "l0_mm", "tensile", "lcr"}
FRAME_FIELDS = {"view", "frames", "frame_times", "px_per_mm"}  # only samples with frames


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sim") / "campaign"
    return simulate_campaign(out, designs=["standard", "half-thickness"], samples=2, seed=7)


def truth_of(campaign: Path, sample: str) -> pd.DataFrame:
    return pd.read_csv(campaign / "truth" / f"{sample}.csv", keep_default_na=False, na_values=[""])


def record(campaign: Path) -> dict:
    return json.loads((campaign / "truth" / "campaign.json").read_text())


# ---------------------------------------------------------------------------------------------
# the folder and the manifest


def test_manifest_has_every_documented_field(campaign: Path) -> None:
    doc = tomllib.loads((campaign / "experiment.toml").read_text())
    assert doc["schema_version"] == 1 and doc["name"]
    assert doc["camera"]["px_per_mm"] > 0
    assert set(doc["designs"]) == {"standard", "half-thickness"}
    for name, design in doc["designs"].items():
        assert set(design) == DESIGN_FIELDS, name
    assert doc["designs"]["standard"]["measure_poisson"] is True
    assert doc["designs"]["half-thickness"]["measure_poisson"] is False
    ids = [s["id"] for s in doc["samples"]]
    assert ids == ["standard-1", "standard-2", "half-thickness-1", "half-thickness-2"]
    for s in doc["samples"]:
        measured = doc["designs"][s["design"]]["measure_poisson"]
        assert set(s) == SAMPLE_FIELDS | (FRAME_FIELDS if measured else set()), s["id"]
        assert "clock_offset_s" not in s  # sync must estimate it
        for key in ("tensile", "lcr", "frame_times"):
            if key in s:
                assert (campaign / s[key]).is_file()
    assert [s["view"] for s in doc["samples"][:2]] == ["width", "thickness"]


def test_manifest_loads_with_the_reader(campaign: Path) -> None:
    from stretchcap.io import read_manifest

    camp, _ = read_manifest(campaign / "experiment.toml")
    assert [s.id for s in camp.samples][:2] == ["standard-1", "standard-2"]
    assert camp.designs["standard"].eps_r == pytest.approx(campaign_eps_r(), rel=1e-6)


def test_files_exist(campaign: Path) -> None:
    for sample in ("standard-1", "standard-2"):
        times = pd.read_csv(campaign / sample / "frame_times.csv")
        assert list(times.columns) == ["frame", "time_s"]
        assert len(times) == 31  # 0 to 150 % every 5 %
        assert all((campaign / sample / "frames" / f).is_file() for f in times["frame"])
        image = cv2.imread(
            str(campaign / sample / "frames" / times["frame"][0]), cv2.IMREAD_UNCHANGED
        )
        assert image.dtype == np.uint8 and image.ndim == 2
    assert not (campaign / "half-thickness-1" / "frames").exists()
    assert (campaign / "truth" / "half-thickness-1.csv").is_file()
    assert sorted(p.name for p in campaign.parent.iterdir()) == ["campaign"]  # no temp folder left


def test_bluehill_layout(campaign: Path) -> None:
    raw = (campaign / "standard-1" / "tensile.csv").read_bytes()
    lines = raw.decode("ascii").split("\r\n")  # Bluehill writes CRLF
    header = lines.index("Time,Extension,Load")
    assert lines[header + 1] == "(s),(mm),(N)"
    assert lines[header - 1] == ""
    assert all(line.count(",") >= 1 for line in lines[: header - 1])  # name,value[,unit]
    assert lines[header + 2].startswith('"0.00000","')  # quoted, as the pymechtest fixtures
    # SOURCE.md's way to read a Bluehill file with pandas
    data = pd.read_csv(
        campaign / "standard-1" / "tensile.csv", skiprows=[*range(header), header + 1]
    )
    assert list(data.columns) == ["Time", "Extension", "Load"]
    assert_allclose(np.diff(data["Time"]), 0.02, atol=1e-9)  # 50 Hz
    l0 = record(campaign)["samples"]["standard-1"]["l0_mm"]
    assert data["Extension"].max() == pytest.approx(1.5 * l0, abs=0.01)  # 150 %, noise 1 µm
    assert 0.5 < data["Load"].max() < 10.0  # a soft sensor: a few newtons


def test_lcr_log(campaign: Path) -> None:
    lcr = pd.read_csv(campaign / "standard-1" / "lcr.csv")
    assert list(lcr.columns) == ["time_s", "cp_f", "d"]
    dt = np.diff(lcr["time_s"])
    assert np.all(dt > 0)
    assert 0.05 <= np.median(dt) <= 0.055  # about 20 Hz
    s = record(campaign)["samples"]["standard-1"]
    assert 3.0 <= s["clock_offset_s"] <= 15.0
    # the log covers the whole test on the host clock
    assert lcr["time_s"].iloc[0] < s["clock_offset_s"]
    assert lcr["time_s"].iloc[-1] > s["clock_offset_s"] + s["tensile_duration_s"]


def test_host_clock(campaign: Path) -> None:
    s = record(campaign)["samples"]["standard-2"]
    truth = truth_of(campaign, "standard-2")
    tensile = (truth["time_s"] - s["clock_offset_s"]) / (1 + s["clock_drift_ppm"] * 1e-6)
    assert_allclose(tensile, truth["tensile_time_s"], atol=6e-4)  # times written to 1 ms
    frames = pd.read_csv(campaign / "standard-2" / "frame_times.csv")
    assert_allclose(frames["time_s"], truth.loc[truth["kind"] == "frame", "time_s"])


# ---------------------------------------------------------------------------------------------
# physics


def test_truth_capacitance_at_rest(campaign: Path) -> None:
    s = record(campaign)["samples"]["standard-1"]
    truth = truth_of(campaign, "standard-1")
    rest = truth[(truth["kind"] == "lcr") & (truth["nominal_strain"] == 0)]
    assert_allclose(rest["capacitance_pf"], s["c0_pf"], rtol=1e-9)
    # the sample's C0 scatters around the design's 50 pF: width 1 %, thickness 3 %, L0 +1-3 %
    assert s["c0_pf"] == pytest.approx(50.0, rel=0.15)


def test_truth_ratios_follow_the_paper(campaign: Path) -> None:
    s = record(campaign)["samples"]["standard-1"]
    frames = truth_of(campaign, "standard-1").query("kind == 'frame'")
    e = frames["gauge_strain"]
    assert_allclose(frames["nu_w"], 0.30 + 0.06 * e + s["nu_w_offset"], atol=1e-9)  # Figure 1d
    assert_allclose(frames["nu_t"], 0.62 - 0.04 * e + s["nu_t_offset"], atol=1e-9)
    # width follows Eq 3 with that ratio
    assert_allclose(frames["width_mm"], s["width_mm"] * (1 + e) ** -frames["nu_w"], rtol=1e-9)


def test_raw_cp_sags_only_at_high_strain(campaign: Path) -> None:
    s = record(campaign)["samples"]["standard-1"]
    truth = truth_of(campaign, "standard-1").query("kind == 'lcr'").reset_index(drop=True)
    lcr = pd.read_csv(campaign / "standard-1" / "lcr.csv")
    rel = lcr["cp_f"] * 1e12 / (truth["capacitance_pf"] + s["tab_capacitance_pf"]) - 1
    low, high = truth["nominal_strain"] < 0.6, truth["nominal_strain"] > 1.2
    # below 60 %: D ≲ 0.02, so the sag D² ≲ 0.04 %, under the 0.05 % noise of one reading
    assert abs(rel[low].mean()) < 1e-3
    # above 120 %: D ≳ 0.1 (Eq S2 with R_s = 220 Ω/sq · L/w · e^(3.5 ε)), a sag of over 1 %
    assert rel[high].mean() < -0.01
    assert lcr["d"][high].mean() > 5 * lcr["d"][low].mean()


def test_frames_every_five_percent(campaign: Path) -> None:
    frames = truth_of(campaign, "standard-1").query("kind == 'frame'")
    strain = frames["nominal_strain"].to_numpy()
    assert strain[0] == pytest.approx(0.0, abs=1e-3)
    # 5 ms trigger jitter at 5 mm/s over L0 ≈ 112 mm is 2e-4 of strain
    assert_allclose(np.diff(strain), 0.05, atol=2e-3)
    assert strain[-1] == pytest.approx(1.5, abs=2e-3)


def test_width_frames_show_the_true_width(campaign: Path) -> None:
    px = record(campaign)["samples"]["standard-1"]["px_per_mm"]
    frames = truth_of(campaign, "standard-1").query("kind == 'frame'")
    for _, row in frames.iloc[::5].iterrows():
        image = cv2.imread(str(campaign / "standard-1" / "frames" / row["frame"]), 0)
        line = image[image.shape[0] // 2].astype(float)
        level = (np.percentile(line, 95) + np.percentile(line, 5)) / 2
        # a 50 % threshold on symmetric, blurred edges counts the width within a pixel
        assert abs((line < level).sum() - row["width_mm"] * px) <= 1.0, row["frame"]


def test_thickness_frames_show_the_true_thickness(campaign: Path) -> None:
    px = record(campaign)["samples"]["standard-2"]["px_per_mm"]
    frames = truth_of(campaign, "standard-2").query("kind == 'frame'")
    for _, row in frames.iloc[::5].iterrows():
        image = cv2.imread(str(campaign / "standard-2" / "frames" / row["frame"]), 0).astype(float)
        hi, lo = np.percentile(image, 99, axis=1), np.percentile(image, 1, axis=1)
        band = (image > ((hi + lo) / 2)[:, None]).sum(axis=1)  # the white dielectric, per row
        # crude: the 1st percentile of a noisy electrode lies below its mean grey, which widens
        # the band by up to about a pixel at each edge
        assert abs(band.mean() - row["imaged_mm"] * px) <= 2.0, row["frame"]
    # the local thickness varies along the sample (2 % and 1 % waves) around the truth
    assert_allclose(frames["imaged_mm"], frames["thickness_mm"], rtol=0.035)


# ---------------------------------------------------------------------------------------------
# determinism, options, refusals


def test_same_seed_same_bytes_whatever_the_workers(tmp_path: Path) -> None:
    a = simulate_campaign(
        tmp_path / "a", designs=["half-width"], samples=2, seed=1, frame_scale=0.5, workers=1
    )
    b = simulate_campaign(
        tmp_path / "b", designs=["half-width"], samples=2, seed=1, frame_scale=0.5, workers=2
    )
    c = simulate_campaign(
        tmp_path / "c", designs=["half-width"], samples=2, seed=2, frame_scale=0.5
    )
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    assert all((a / f).read_bytes() == (b / f).read_bytes() for f in files)
    assert (a / "half-width-1" / "lcr.csv").read_bytes() != (
        c / "half-width-1" / "lcr.csv"
    ).read_bytes()


def test_frame_scale(tmp_path: Path) -> None:
    out = simulate_campaign(tmp_path / "x", designs=["standard"], samples=1, frame_scale=0.5)
    image = cv2.imread(str(out / "standard-1" / "frames" / "frame_0000.png"), 0)
    assert image.shape == (280, 160)
    assert tomllib.loads((out / "experiment.toml").read_text())["samples"][0]["px_per_mm"] == 5.0


def test_custom_truth_ratios(tmp_path: Path) -> None:
    ratios = {"standard": (PoissonCurve.constant(0.5), lambda e: 0.5 + 0.0 * np.asarray(e))}
    out = simulate_campaign(tmp_path / "x", designs=["standard"], samples=1, truth_ratios=ratios)
    s = record(out)["samples"]["standard-1"]
    truth = truth_of(out, "standard-1")
    assert_allclose(truth["nu_w"], 0.5 + s["nu_w_offset"], atol=1e-12)
    assert_allclose(truth["nu_t"], 0.5 + s["nu_t_offset"], atol=1e-12)


def test_refuses_a_non_empty_folder(tmp_path: Path) -> None:
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("x")
    with pytest.raises(StretchcapError, match="not an empty folder"):
        simulate_campaign(tmp_path / "full", designs=["standard"], samples=1)
    assert sorted(p.name for p in (tmp_path / "full").iterdir()) == ["keep.txt"]
    (tmp_path / "empty").mkdir()
    assert (
        simulate_campaign(tmp_path / "empty", designs=["half-thickness"], samples=1)
        / "experiment.toml"
    ).is_file()


def test_failure_leaves_nothing(tmp_path: Path) -> None:
    def broken(strain: object) -> object:
        raise StretchcapError("no ratio here")

    with pytest.raises(StretchcapError, match="no ratio here"):
        simulate_campaign(
            tmp_path / "x",
            designs=["standard"],
            samples=2,
            truth_ratios={"standard": (broken, broken)},
        )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"designs": ["standard", "nope"]}, "unknown design 'nope'; valid: standard, half-length"),
        ({"samples": 0}, "samples = 0"),
        ({"frame_scale": -1.0}, "frame_scale"),
    ],
)
def test_bad_arguments(tmp_path: Path, kwargs: dict, match: str) -> None:
    with pytest.raises(StretchcapError, match=match):
        simulate_campaign(tmp_path / "x", **kwargs)
    assert not (tmp_path / "x").exists()


# ---------------------------------------------------------------------------------------------
# command line


def test_cli_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli"
    argv = [
        "simulate",
        str(out),
        "--design",
        "half-thickness",
        "--design",
        "standard",
        "--samples",
        "1",
    ]
    assert main([*argv, "--seed", "3", "--format", "json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["sample"] == ["half-thickness-1", "standard-1"]
    assert obj["out"] == str(out) and obj["seed"] == 3
    assert (out / "experiment.toml").is_file()


def test_cli_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", str(tmp_path / "x"), "--design", "tiny"]) == 2
    err = capsys.readouterr().err
    assert (
        err.startswith("stretchcap: error: unknown design 'tiny'")
        and "quarter-length-half-width" in err
    )
    assert "Traceback" not in err
    assert main(["simulate", "--help"]) == 0
    assert "--design NAME" in capsys.readouterr().out


def test_bad_truth_ratios(tmp_path: Path) -> None:
    with pytest.raises(StretchcapError, match="expected a pair"):
        simulate_campaign(tmp_path / "x", designs=["standard"], truth_ratios={"standard": 0.3})


def test_progress(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    events: list = []
    simulate_campaign(tmp_path / "x", designs=["half-thickness"], samples=2, progress=events.append)
    assert [(e.done, e.total, e.sample_id) for e in events] == [
        (1, 2, "half-thickness-1"),
        (2, 2, "half-thickness-2"),
    ]
    assert capsys.readouterr().err == ""  # the library prints nothing itself
    with pytest.raises(StretchcapError, match="progress = True"):  # the old bool flag is gone
        simulate_campaign(tmp_path / "y", designs=["half-thickness"], samples=1, progress=True)


@pytest.mark.parametrize("workers", [1, 2])
def test_progress_callback(
    tmp_path: Path, workers: int, capsys: pytest.CaptureFixture[str]
) -> None:
    events: list[SimulationProgress] = []
    simulate_campaign(
        tmp_path / "x",
        designs=["half-thickness"],
        samples=2,
        progress=events.append,
        workers=workers,
    )
    assert events == [
        SimulationProgress(1, 2, "half-thickness-1"),
        SimulationProgress(2, 2, "half-thickness-2"),
    ]
    assert capsys.readouterr().err == ""  # the library prints nothing itself


def test_progress_refuses_a_non_callable(tmp_path: Path) -> None:
    with pytest.raises(StretchcapError, match="progress = 'yes'"):
        simulate_campaign(tmp_path / "x", designs=["half-thickness"], samples=1, progress="yes")
    assert not (tmp_path / "x").exists()


def test_no_command_line_library_imported() -> None:
    import subprocess
    import sys

    code = (
        "import sys, stretchcap.virtual_lab; "
        "print(sorted(m for m in ('click', 'rich') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
