"""Issue 25, item 3: ``stretchcap init`` on any folder layout, then ``check``.

Each layout is :func:`small_campaign`'s files rearranged: a folder per instrument
(``instron/``, ``lcr/``, ``camera/``, files named by sample), a flat folder with name
prefixes (a frame-time file headed ``file,t``; one sample's frames timed by their names),
a testXpert II log (``init`` writes the ``[formats.NAME]`` table it read it by). ``init``
names every file it could not place and never drops frames; ``check`` then says ok, and
says so where a design that measures ratios has a sample without frames.
"""

from __future__ import annotations

import json
import shutil
import tomllib
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from stretchcap.cli import main
from stretchcap.io.scan import classify, log_length_mm
from test_io_tensile_formats import LAYOUTS, _original

SAMPLES = ("standard-1", "standard-2")
OPTIONS = ["--view", "standard-1=width", "--view", "standard-2=thickness",
           "--px-per-mm", "standard-1=5", "--px-per-mm", "standard-2=30"]  # fmt: skip


def _init(folder: Path, capsys, *args: str) -> tuple[dict, str]:
    assert main(["init", str(folder), *args]) == 0
    err = capsys.readouterr().err
    return tomllib.loads((folder / "experiment.toml").read_text(encoding="utf-8")), err


def _check(folder: Path, capsys, *args: str) -> tuple[int, dict]:
    code = main(["check", str(folder), "--format", "json", *args])
    return code, json.loads(capsys.readouterr().out)


def _by_id(doc: dict) -> dict[str, dict]:
    return {s["id"]: s for s in doc["samples"]}


def test_init_reads_a_folder_per_instrument_and_names_what_it_left(small_campaign, tmp_path,
                                                                  capsys):  # fmt: skip
    lab = tmp_path / "lab"
    for folder in ("instron", "lcr", "camera"):
        (lab / folder).mkdir(parents=True)
    for sid in SAMPLES:
        src = small_campaign / sid
        shutil.copy(src / "tensile.csv", lab / "instron" / f"{sid}.csv")
        shutil.copy(src / "lcr.csv", lab / "lcr" / f"{sid}.csv")
        shutil.copytree(src / "frames", lab / "camera" / sid)
        shutil.copy(src / "frame_times.csv", lab / "camera" / f"{sid}.csv")
    (lab / "lcr" / "notes.txt").write_text("bench 3, LCR warmed up 30 min\n", encoding="utf-8")
    doc, err = _init(lab, capsys, *OPTIONS)
    assert "unrecognised: lcr/notes.txt" in err
    samples = _by_id(doc)
    for sid, view, px in (("standard-1", "width", 5.0), ("standard-2", "thickness", 30.0)):
        s = samples[sid]
        assert (s["tensile"], s["lcr"]) == (f"instron/{sid}.csv", f"lcr/{sid}.csv")
        assert (s["frames"], s["frame_times"]) == (f"camera/{sid}", f"camera/{sid}.csv")
        assert (s["view"], s["px_per_mm"]) == (view, px)
    assert samples["standard-1"]["l0_mm"] == 112.3  # the log's "Length,112.3,mm"
    code, report = _check(lab, capsys)
    assert code == 0 and not report["excluded"], report["excluded"]


def test_init_on_a_flat_folder_keeps_every_frames_folder_and_the_options(small_campaign,
                                                                        tmp_path, capsys):  # fmt: skip
    flat = tmp_path / "flat"
    flat.mkdir()
    for sid in SAMPLES:
        src = small_campaign / sid
        shutil.copy(src / "tensile.csv", flat / f"{sid}_tensile.csv")
        shutil.copy(src / "lcr.csv", flat / f"{sid}_lcr.csv")
        shutil.copytree(src / "frames", flat / f"{sid}_frames")
    times = pd.read_csv(small_campaign / "standard-1" / "frame_times.csv")
    times.rename(columns={"frame": "file", "time_s": "t"}).to_csv(
        flat / "standard-1_frame_times.csv", index=False
    )  # the header `file,t`
    second = pd.read_csv(small_campaign / "standard-2" / "frame_times.csv")
    for frame, t in zip(second["frame"], second["time_s"], strict=True):  # no time file
        (flat / "standard-2_frames" / frame).rename(flat / "standard-2_frames" / f"f_{t!r}s.png")
    doc, _ = _init(flat, capsys, *OPTIONS)
    samples = _by_id(doc)
    assert samples["standard-1"]["frame_times"] == "standard-1_frame_times.csv"
    assert samples["standard-2"]["frames"] == "standard-2_frames"
    assert "frame_times" not in samples["standard-2"]  # commented: the times in the names
    text = (flat / "experiment.toml").read_text(encoding="utf-8")
    assert "# frame_times = ?  # none found: the times in the frames' names" in text
    assert [samples[s]["view"] for s in SAMPLES] == ["width", "thickness"]
    assert [samples[s]["px_per_mm"] for s in SAMPLES] == [5.0, 30.0]
    code, report = _check(flat, capsys)
    assert code == 0 and not report["excluded"], report["excluded"]
    names = report["samples"]["standard-2"]["files"]["frames"]["frame_times"]
    assert names["layout"] == "names" and names["rows"] == len(second)


def test_with_no_complete_sample_init_names_every_file_it_found(small_campaign, tmp_path,
                                                               capsys):  # fmt: skip
    lab = tmp_path / "lab"
    (lab / "lcr").mkdir(parents=True)
    for sid in SAMPLES:
        shutil.copy(small_campaign / sid / "lcr.csv", lab / "lcr" / f"{sid}.csv")
    (lab / "readme.txt").write_text("the tensile logs are on the other PC\n", encoding="utf-8")
    (lab / "run.log").write_text("\x00\x01", encoding="utf-8")
    assert main(["init", str(lab)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("stretchcap: error: ") and len(err.splitlines()) == 1
    for named in ("sample standard-1 has lcr lcr/standard-1.csv", "lcr/standard-2.csv",
                  "2 unrecognised file(s): readme.txt, run.log"):  # fmt: skip
        assert named in err, err


@pytest.mark.parametrize(
    ("results", "units", "mm"),
    [
        ({"Length": 112.3}, {"Length": "mm"}, 112.3),
        ({"Length": 11.23}, {"Length": "cm"}, 112.3),
        ({"Length": 0.1123}, {"Length": "m"}, 112.3),
        ({"Gauge Length (in)": 4.0}, {}, 101.6),
        ({"Specimen length": "4.5 in"}, {}, 114.3),
        ({"Messlänge [mm]": "112,3"}, {}, 112.3),
        ({"標点間距離": 112.3}, {"標点間距離": "mm"}, 112.3),
    ],
)
def test_the_length_is_read_from_the_logs_metadata_in_any_unit(results, units, mm):
    found = log_length_mm({"results": results, "result_units": units})
    assert found is not None and found[0] == pytest.approx(mm, rel=1e-12)  # exact factors


@pytest.mark.parametrize(
    "results", [{"Length": 112.3}, {"Length": "long"}, {"Width": 10.0}, {"Length": -1.0}]
)
def test_a_length_without_a_known_unit_is_no_length(results):
    assert log_length_mm({"results": results, "result_units": {"Width": "mm"}}) is None


def test_init_reads_the_length_in_cm_and_describes_a_testxpert_log(small_campaign, tmp_path,
                                                                  capsys):  # fmt: skip
    lab = tmp_path / "lab"
    shutil.copytree(small_campaign, lab, ignore=shutil.ignore_patterns("truth", "*.toml"))
    log = lab / "standard-1" / "tensile.csv"
    log.write_text(log.read_text(encoding="utf-8").replace('Length,"112.30000",mm',
                                                           'Length,"11.23000",cm'))  # fmt: skip
    write = LAYOUTS["testxpert2"][0]
    (lab / "standard-2" / "tensile.csv").write_bytes(write(_original(small_campaign, "standard-2")))
    doc, _ = _init(lab, capsys, *OPTIONS)
    samples = _by_id(doc)
    assert samples["standard-1"]["l0_mm"] == pytest.approx(112.3, rel=1e-12)
    assert "tensile_format" not in samples["standard-1"]  # Bluehill: recognised, not described
    assert samples["standard-2"]["tensile_format"] == "testxpert2"
    table = doc["formats"]["testxpert2"]
    assert table["extension"] == {"column": "Standardweg", "unit": "mm"}
    assert (table["delimiter"], table["decimal"], table["header_row"], table["units_row"]) == (
        "tab",
        ",",
        1,
        2,
    )
    code, report = _check(lab, capsys)
    assert code == 0 and not report["excluded"], report["excluded"]
    read = report["samples"]["standard-2"]["files"]["tensile"]
    assert read["description"]["name"] == "testxpert2"


def test_check_says_so_when_a_design_that_measures_ratios_has_a_sample_without_frames(
    small_campaign, tmp_path, capsys
):
    flat = tmp_path / "flat"
    flat.mkdir()
    for sid in SAMPLES:
        for name in ("tensile.csv", "lcr.csv"):
            shutil.copy(small_campaign / sid / name, flat / f"{sid}_{name}")
    _init(flat, capsys)
    code, report = _check(flat, capsys, "--strict")
    assert code == 2
    for sid in SAMPLES:
        suspect = report["samples"][sid]["suspect"]
        assert any("has no frames, but its design standard measures" in n for n in suspect)


def test_a_video_is_frames(tmp_path):
    video = tmp_path / "run.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (64, 48), False)
    for k in range(5):
        writer.write(np.full((48, 64), 40 * k, dtype=np.uint8))
    writer.release()
    found = classify(video)
    assert found is not None and found.kind == "frames" and found.metadata["n_frames"] == 5


def test_frames_of_a_sample_without_logs_are_named_not_dropped(small_campaign, tmp_path, capsys):
    flat = tmp_path / "flat"
    flat.mkdir()
    for name in ("tensile.csv", "lcr.csv"):
        shutil.copy(small_campaign / "standard-1" / name, flat / f"standard-1_{name}")
    shutil.copytree(small_campaign / "standard-2" / "frames", flat / "standard-2_frames")
    _, err = _init(flat, capsys)
    assert "incomplete sample standard-2 (no tensile and no lcr log), not written: " in err
    assert "frames standard-2_frames" in err
    text = (flat / "experiment.toml").read_text(encoding="utf-8")
    assert "# incomplete sample standard-2 (no tensile and no lcr log): standard-2_frames" in text


def test_a_layout_a_plain_table_cannot_say_is_left_to_its_reader(small_campaign, tmp_path,
                                                                capsys):  # fmt: skip
    """Trapezium's specimen blocks: a [formats.NAME] table would read on into the second
    block, so init writes none and the recognised reader reads the log (check: ok)."""
    lab = tmp_path / "lab"
    shutil.copytree(small_campaign, lab, ignore=shutil.ignore_patterns("truth", "*.toml"))
    write = LAYOUTS["trapezium-shift-jis"][0]
    for sid in SAMPLES:
        (lab / sid / "tensile.csv").write_bytes(write(_original(small_campaign, sid)))
    doc, _ = _init(lab, capsys, *OPTIONS)
    assert "formats" not in doc and all("tensile_format" not in s for s in doc["samples"])
    code, report = _check(lab, capsys)
    assert code == 0 and not report["excluded"], report["excluded"]
    assert report["samples"]["standard-1"]["files"]["tensile"]["format"] == "trapezium"
