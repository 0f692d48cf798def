"""Issue 11, item 3: ``stretchcap check``, the pre-flight of ``analyze``.

For a clean campaign and for each kind of problem (a missing file, a tab longer than the
gauge, L0 in metres, two samples naming one file, a frame the frame-time file lists but
the folder lacks, a frame the file does not list), ``check`` exits 2 exactly when
``analyze`` without flags does: both commands are run on the same copy and compared.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from _trust import replace_in_manifest, variant
from stretchcap import io
from stretchcap.cli import main
from stretchcap.pipeline.check import ANALYZE_ONLY, check_campaign


def _remove(rel: str):
    def edit(root: Path) -> None:
        (root / rel).unlink()

    return edit


def _truncated_lcr(root: Path) -> None:  # a log cut after its first 39 readings
    log = root / "standard-1" / "lcr.csv"
    log.write_text("".join(log.read_text(encoding="utf-8").splitlines(True)[:45]), encoding="utf-8")


def _extra_frame(root: Path) -> None:
    frames = root / "standard-1" / "frames"
    (frames / "extra.png").write_bytes((frames / "frame_0000.png").read_bytes())


VARIANTS = {
    "clean": None,
    "missing-file": _remove("standard-1/lcr.csv"),
    "tab-longer-than-gauge": replace_in_manifest("tab_length_mm = 15.0", "tab_length_mm = 150.0"),
    "l0-in-metres": replace_in_manifest("l0_mm = 112.9", "l0_mm = 0.1129"),
    "same-file-twice": replace_in_manifest('lcr = "standard-2/', 'lcr = "standard-1/'),
    "frame-listed-but-missing": _remove("standard-1/frames/frame_0005.png"),
    "frame-not-listed": _extra_frame,
    "truncated-lcr": _truncated_lcr,
}
EXPECTED = {"clean": 0, "missing-file": 2, "tab-longer-than-gauge": 2, "l0-in-metres": 2,
            "same-file-twice": 0, "frame-listed-but-missing": 2, "frame-not-listed": 0,
            "truncated-lcr": 2}  # fmt: skip


@pytest.fixture(scope="module")
def campaign(small_campaign):
    return small_campaign  # read-only (conftest.py); the tests edit copies


def _tree(root: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*")
    }


# each case analyzes a campaign: a clean one, a missing and a truncated file, a note in the fast
# suite; the other cases in make test-slow
FAST = {
    "missing-file",
    "truncated-lcr",
}  # the clean case is also the corpus harness's (tests/_check_corpus.py)


@pytest.mark.parametrize(
    "name", [n if n in FAST else pytest.param(n, marks=pytest.mark.slow) for n in VARIANTS]
)
def test_check_exits_2_exactly_when_analyze_does(campaign, tmp_path, capsys, name):
    root = variant(campaign, tmp_path / "c", VARIANTS[name])
    before = _tree(root)
    code = main(["check", str(root)])
    assert _tree(root) == before  # check writes nothing
    check_err = capsys.readouterr().err
    analyzed = main(["analyze", str(root), "--out", str(tmp_path / "out"), "--no-figures"])
    analyze_err = capsys.readouterr().err
    assert code == analyzed == EXPECTED[name], (check_err, analyze_err)
    for line in analyze_err.splitlines():  # the samples analyze excludes, check names too
        if line.startswith("excluded "):
            assert line in check_err, (line, check_err)


FLAGS = [["--strict"], ["--allow-partial"], ["--strict", "--allow-partial"]]


@pytest.mark.parametrize("flags", FLAGS, ids=" ".join)
@pytest.mark.parametrize(
    "name", [pytest.param("same-file-twice", marks=pytest.mark.slow), "tab-longer-than-gauge"]
)
def test_check_follows_analyze_flags(campaign, tmp_path, capsys, name, flags):
    """The exit-code matrix's flags (docs/exit-codes.md): a note (two samples naming one
    file) that --strict turns into exclusions, an exclusion that --allow-partial accepts."""
    root = variant(campaign, tmp_path / "c", VARIANTS[name])
    code = main(["check", str(root), *flags, "--format", "json"])
    report = json.loads(capsys.readouterr().out)
    analyzed = main(["analyze", str(root), "--out", str(tmp_path / "out"), "--no-figures", *flags])
    analyze_err = capsys.readouterr().err
    assert code == analyzed == report["exit_code"], analyze_err
    assert report["would_fail"] == (code == 2)
    assert {sid for sid, s in report["samples"].items() if s["excluded"]} == set(report["excluded"])
    if len(report["excluded"]) == len(report["samples"]):  # none left: analyze refuses
        assert code == 2 and "stretchcap: error:" in analyze_err
        return
    excluded = {ln.split(":")[0][len("excluded ") :] for ln in analyze_err.splitlines()
                if ln.startswith("excluded ")}  # fmt: skip
    assert set(report["excluded"]) == excluded


def test_the_json_report_describes_how_each_file_is_read(campaign, capsys):
    assert main(["check", str(campaign), "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["would_fail"] is False and report["analyze_only"] == list(ANALYZE_ONLY)
    s = report["samples"]["standard-1"]
    tensile, meta = io.read_bluehill(campaign / "standard-1" / "tensile.csv")
    t = s["files"]["tensile"]
    assert t["rows"] == len(tensile) and t["delimiter"] == meta["delimiter"] == ","
    assert t["units"]["extension_m"] == "mm" and t["file_columns"]["extension_m"] == "Extension"
    assert t["time_span_s"] == [tensile["time_s"].min(), tensile["time_s"].max()]
    lcr, lcr_meta = io.read_e4980(campaign / "standard-1" / "lcr.csv")
    assert s["files"]["lcr"]["rows"] == len(lcr) and s["files"]["lcr"]["function"] == "CPD"
    frames = s["files"]["frames"]
    n = len(list((campaign / "standard-1" / "frames").iterdir()))
    assert frames["files"] == frames["frame_times"]["rows"] == n
    assert sum(frames["sizes"].values()) == n and frames["unreadable_headers"] == []
    h, w = io.read_image(next((campaign / "standard-1" / "frames").iterdir())).shape
    assert frames["sizes"] == {f"{w}x{h} 8-bit grey": n}  # the mode, as the header says
    assert any("clock_offset_s" in d for d in s["defaults"])
    assert s["excluded"] is None and s["notes"] == []


def test_check_decodes_no_frame(campaign, monkeypatch):
    """No frame decoder is called: OpenCV's and the io layer's image readers both fail."""
    import cv2

    from stretchcap.io import frames

    def refuse(*args, **kwargs):
        raise AssertionError("a frame was decoded")

    monkeypatch.setattr(cv2, "imdecode", refuse)
    monkeypatch.setattr(cv2, "imread", refuse)
    monkeypatch.setattr(frames, "read_image", refuse)
    result = check_campaign(campaign)
    assert not result.would_fail


def test_check_draws_no_report_figure(campaign, monkeypatch):
    """The per-sample figures (issue 11) belong to ``analyze``'s report: ``check`` draws none."""
    from stretchcap.report import samples

    def refuse(*args, **kwargs):
        raise AssertionError("check drew a per-sample figure")

    monkeypatch.setattr(samples, "draw_sample_figures", refuse)
    assert not check_campaign(campaign).would_fail


def test_defaults_left_out_are_listed(campaign, tmp_path):
    root = variant(campaign, tmp_path / "c", replace_in_manifest("tab_length_mm = 15.0\n", ""))
    sample = check_campaign(root).samples["standard-1"]
    assert "designs.standard.tab_length_mm = 15.0 (default)" in sample.defaults


def test_an_existing_results_folder_is_a_problem_as_for_analyze(campaign, tmp_path, capsys):
    root = variant(campaign, tmp_path / "c")
    os.mkdir(root / "results")
    assert main(["check", str(root)]) == 2
    assert "results" in capsys.readouterr().err
    assert main(["analyze", str(root)]) == 2
    capsys.readouterr()


def test_frames_timed_by_their_names_are_listed_as_analyze_reads_them(campaign, tmp_path,
                                                                     capsys):  # fmt: skip
    """Issue 25: frames named ``f_15.677s.png`` and no frame-time file; a name without a time
    excludes its sample, naming the frame and the key to set (analyze alike: the corpus)."""
    from test_io_lab_variants import VARIANTS as LAB

    root = variant(campaign, tmp_path / "c", LAB["frames-times-in-names"])
    assert main(["check", str(root), "--format", "json"]) == 0
    frames = json.loads(capsys.readouterr().out)["samples"]["standard-1"]["files"]["frames"]
    n = len(list((root / "standard-1" / "frames").iterdir()))
    assert frames["frame_times"]["layout"] == "names" and frames["frame_times"]["rows"] == n
    assert frames["frame_times"]["path"] == str((root / "standard-1" / "frames").resolve())
    (root / "standard-1" / "frames" / "f_15.677s.png").rename(
        root / "standard-1" / "frames" / "first.png"
    )
    assert main(["check", str(root)]) == 2
    out = capsys.readouterr().out
    assert "standard-1 (standard): EXCLUDED: " in out and "'first.png'" in out
    assert "frame_time_pattern" in out and "standard-2 (standard): ok" in out


def test_check_reads_each_file_once_and_analyses_look_alike_samples_once(campaign, tmp_path):
    import shutil

    from stretchcap.pipeline.check import _ReadOnce

    root = tmp_path / "many"
    (root / "standard-1").mkdir(parents=True)
    for name in ("tensile.csv", "lcr.csv"):
        shutil.copy(campaign / "standard-1" / name, root / "standard-1" / name)
    head = (campaign / "experiment.toml").read_text(encoding="utf-8").split("[[samples]]")[0]
    samples = "".join(
        f'[[samples]]\nid = "x{i}"\ndesign = "standard"\nl0_mm = 112.3\n'
        'tensile = "standard-1/tensile.csv"\nlcr = "standard-1/lcr.csv"\n\n'
        for i in range(60)
    )
    (root / "experiment.toml").write_text(head + samples, encoding="utf-8")
    memo = _ReadOnce()
    out = check_campaign(root, read_once=memo)
    assert memo.reads == 2 and memo.analyses == 1  # one tensile log, one LCR log
    assert list(out.samples) == [f"x{i}" for i in range(60)]
    x7 = out.samples["x7"]
    assert any(n.startswith("sample x7 has no frames") for n in x7.notes)
    assert not any("\x00" in n or "x0 " in n for n in x7.notes + x7.suspect)
    assert out.samples["x0"].notes != x7.notes  # each under its own id
