"""Issue 11, item 2: ``stretchcap init`` and the one manifest writer.

The kinds are told by the readers of :mod:`stretchcap.io` (real Bluehill exports and the
real LabVIEW frame-time file of ``../shared/data``); ``init`` on a simulated campaign with
its manifest and truth removed, given the design table, the views and the camera scales,
reproduces the original campaign's analysis (tolerance 1e-9: the same numbers).
"""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import pytest

from _shared import shared_data
from stretchcap.cli import main
from stretchcap.io import parse_manifest, read_manifest
from stretchcap.io.manifest_writer import Entry, set_design, set_sample
from stretchcap.io.scan import classify, scan_lab
from stretchcap.pipeline import analyze

BLUEHILL = ["en-as627.csv", "en-pymechtest-no-ids-1.csv", "en-pymechtest-tens-no-yield-2.csv",
            "en-pymechtest-tens-yield-1.csv", "en-pymechtest-tens-yield-3.csv",
            "pl-rychlowski.csv", "zh-qiu-cyclic.csv"]  # fmt: skip


@pytest.mark.parametrize("name", BLUEHILL)
def test_real_bluehill_exports_are_tensile_logs(name):
    found = classify(shared_data("bluehill", name))
    assert found is not None and found.kind == "tensile"


def test_real_labview_frame_times_frames_and_an_imada_log():
    """The Imada log is no kind ``init`` knows (it has no reader among init's): unrecognised."""
    assert classify(shared_data("imada_ut", "img_png/_image_times.txt")).kind == "frame_times"
    frames = classify(shared_data("imada_ut", "img_png"))
    assert frames.kind == "frames" and frames.metadata["n_frames"] == 144  # SOURCE.md: 144
    assert classify(shared_data("imada_ut", "data_tensile/1mm_100 overlap infill.csv")) is None


@pytest.fixture(scope="module")
def campaign(small_campaign):
    return small_campaign  # read-only (conftest.py); the tests edit copies


def _bare(campaign: Path, dest: Path) -> Path:
    """A copy of the campaign without its manifest and truth: the files a lab has."""
    shutil.copytree(campaign, dest)
    (dest / "experiment.toml").unlink()
    shutil.rmtree(dest / "truth")
    return dest


def _options(campaign: Path) -> list[str]:
    """What init cannot read from the files, taken from the original manifest by hand."""
    doc = tomllib.loads((campaign / "experiment.toml").read_text(encoding="utf-8"))
    d = doc["designs"]["standard"]
    args = ["--design", f"standard={d['length_mm']},{d['width_mm']},{d['thickness_mm']},"
            f"{d['eps_r']}"]  # fmt: skip
    for s in doc["samples"]:
        args += ["--view", f"{s['id']}={s['view']}", "--px-per-mm", f"{s['id']}={s['px_per_mm']}"]
    return args


def _numbers(result) -> dict[str, float]:
    d = result.results["designs"]["standard"]
    out = {"c0_pf": d["c0_pf"], "gauge_factor": d["gauge_factor"], "n": d["n_samples"]}
    for direction in ("nu_w", "nu_t"):
        for definition in ("hencky", "cauchy"):
            coef = d["poisson"][direction][definition]["coefficients"]
            out.update({f"{direction}_{definition}_{i}": c for i, c in enumerate(coef)})
    return out


def test_init_then_analyze_reproduces_the_campaign(campaign, tmp_path, capsys):
    bare = _bare(campaign, tmp_path / "lab")
    assert main(["init", str(bare), *_options(campaign)]) == 0
    capsys.readouterr()
    original, _ = read_manifest(campaign)
    drafted, _ = read_manifest(bare)
    assert [s.id for s in drafted.samples] == [s.id for s in original.samples]
    for a, b in zip(drafted.samples, original.samples, strict=True):
        assert a.l0 == pytest.approx(b.l0, rel=1e-12)  # the Bluehill log's Length
        assert (a.tensile.name, a.lcr.name, a.frames.name, a.frame_times.name) == (
            b.tensile.name, b.lcr.name, b.frames.name, b.frame_times.name)  # fmt: skip
    want, got = _numbers(analyze(campaign)), _numbers(analyze(bare))
    assert got.keys() == want.keys()
    for key, value in want.items():
        assert got[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_init_marks_guesses_shows_defaults_and_lists_unrecognised(campaign, tmp_path, capsys):
    bare = _bare(campaign, tmp_path / "lab")
    (bare / "notes.txt").write_text("bench notes\n", encoding="utf-8")
    assert main(["init", str(bare)]) == 0
    err = capsys.readouterr().err
    assert "unrecognised: notes.txt" in err
    text = (bare / "experiment.toml").read_text(encoding="utf-8")
    assert "# unrecognised: notes.txt" in text
    for key in ("tab_length_mm = 15.0", "transition_length_mm = 5.0",
                "electrode_thickness_mm = 0.2", "measure_poisson = true"):  # fmt: skip
        line = next(ln for ln in text.splitlines() if ln.startswith(key))
        assert "default" in line, line
    for key in ("length_mm", "view", "px_per_mm", "l0_mm"):  # placeholders and guesses
        line = next(ln for ln in text.splitlines() if ln.lstrip("# ").startswith(key))
        assert "TODO confirm" in line, line
    parse_manifest(text, root=bare)  # the draft loads as it is


def test_init_shows_every_analysis_default_commented_out(campaign, tmp_path, capsys):
    from stretchcap.io.analysis_table import ANALYSIS_KEYS
    from stretchcap.pipeline import AnalysisSettings

    bare = _bare(campaign, tmp_path / "lab")
    assert main(["init", str(bare)]) == 0
    text = (bare / "experiment.toml").read_text(encoding="utf-8")
    lines = text.splitlines()
    assert "[analysis]" in lines
    defaults = AnalysisSettings().to_dict()
    for key in ANALYSIS_KEYS:  # each key shown with its default, not set
        line = next(ln for ln in lines if ln.startswith(f"# {key} = "))
        shown = line.split(" = ", 1)[1].split("  # ", 1)[0]
        if defaults[key] is None:
            assert shown == "?", line
        else:
            value = tomllib.loads(f"v = {shown}")["v"]
            expected = list(defaults[key]) if isinstance(defaults[key], tuple) else defaults[key]
            assert value == expected, line
    drafted, _ = read_manifest(bare)
    assert drafted.analysis == {}  # nothing set: the defaults apply
    # uncommenting a line sets it
    edited = text.replace("# bootstrap = 200", "bootstrap = 50", 1)
    (bare / "experiment.toml").write_text(edited, encoding="utf-8")
    assert read_manifest(bare)[0].analysis == {"bootstrap": 50}


def test_init_never_overwrites_without_force(campaign, tmp_path, capsys):
    bare = _bare(campaign, tmp_path / "lab")
    (bare / "experiment.toml").write_text("# mine\n", encoding="utf-8")
    assert main(["init", str(bare)]) == 2
    assert "exists" in capsys.readouterr().err
    assert (bare / "experiment.toml").read_text(encoding="utf-8") == "# mine\n"
    assert main(["init", str(bare), "--force"]) == 0
    assert "schema_version = 1" in (bare / "experiment.toml").read_text(encoding="utf-8")


def test_loose_files_group_by_shared_prefix(campaign, tmp_path):
    flat = tmp_path / "flat"
    flat.mkdir()
    for sid in ("standard-1", "standard-2"):
        src = campaign / sid
        for name in ("tensile.csv", "lcr.csv", "frame_times.csv"):
            shutil.copy(src / name, flat / f"{sid}_{name}")
        shutil.copytree(src / "frames", flat / f"{sid}_frames")
    scan = scan_lab(flat)
    assert [s.id for s in scan.samples] == ["standard-1", "standard-2"]
    for s in scan.samples:
        assert {k: f.path.name for k, f in s.files.items()} == {
            "tensile": f"{s.id}_tensile.csv", "lcr": f"{s.id}_lcr.csv",
            "frame_times": f"{s.id}_frame_times.csv", "frames": f"{s.id}_frames"}  # fmt: skip
    assert scan.unrecognised == []


@pytest.mark.parametrize(
    "args",
    [
        ["--view", "standard-1=side"],
        ["--design", "standard=1,2"],
        ["--view", "nobody=width"],
        ["--px-per-mm", "standard-1=-3"],
        ["--px-per-mm", "standard-1=1e308"],
        ["--design", "x=100,10,0.6,1e308"],
        ["--design", "x=1e308,10,0.6"],
    ],
)
def test_bad_options_are_one_line_errors(campaign, tmp_path, capsys, args):
    bare = _bare(campaign, tmp_path / "lab")
    assert main(["init", str(bare), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("stretchcap: error:"), err
    assert args[0] in err[0] and args[1].split("=")[0] in err[0], err  # the option, the name
    assert "<text>" not in err[0] and "samples[" not in err[0]
    assert not (bare / "experiment.toml").exists()


def test_the_writer_updates_in_place_keeping_comments(campaign, tmp_path, capsys):
    bare = _bare(campaign, tmp_path / "lab")
    assert main(["init", str(bare), *_options(campaign)]) == 0
    capsys.readouterr()
    set_sample(bare, {"id": "standard-1", "l0_mm": Entry(112.0, "measured after precycling")})
    set_design(bare, "half-width", {"length_mm": 100.0, "width_mm": 5.0, "thickness_mm": 0.6,
                                    "eps_r": 3.08, "measure_poisson": False})  # fmt: skip
    text = (bare / "experiment.toml").read_text(encoding="utf-8")
    assert "l0_mm = 112.0 # measured after precycling" in text
    assert "# recognised as a Bluehill tensile log" in text  # init's comments stay
    campaign_read, _ = read_manifest(bare)
    assert campaign_read.samples[0].l0 == pytest.approx(0.112, rel=1e-12)
    assert campaign_read.designs["half-width"].width == pytest.approx(0.005, rel=1e-12)
    with pytest.raises(ValueError, match="view"):  # a value the reader refuses is not written
        set_sample(bare, {"id": "standard-1", "view": "side"})
    assert "l0_mm = 112.0" in (bare / "experiment.toml").read_text(encoding="utf-8")


def test_scan_reads_a_refused_file_once_and_keeps_its_reader_s_refusal(tmp_path, monkeypatch):
    from stretchcap.io import formats
    from stretchcap.io.scan import refusal

    lab = tmp_path / "lab"
    lab.mkdir()
    bad = lab / "s1_tensile.csv"
    rows = "".join(f"{i}.0;{5 * i}.0;0.{i}\n" for i in range(3))
    bad.write_text("Time (s);Extension (mm);Load (N)\n" + rows + "3.0;15.0;0.3x\n")
    opened: list[Path] = []
    head = formats.file_head
    monkeypatch.setattr(formats, "file_head", lambda p: opened.append(Path(p)) or head(p))
    found = scan_lab(lab)
    assert found.unrecognised == [bad] and opened.count(bad) == 1
    assert found.reasons[bad].startswith("line 5: ")
    assert "'0.3x' is not a number" in found.reasons[bad]
    assert refusal(bad) == found.reasons[bad]
    (lab / "notes.csv").write_text("nothing,here\n")
    assert refusal(lab / "notes.csv") is None and lab / "notes.csv" not in scan_lab(lab).reasons


def test_scan_skips_a_symlinked_folder_once_and_never_follows_it(tmp_path):
    root = tmp_path / "lab"
    (root / "standard-1").mkdir(parents=True)
    (root / "standard-1" / "notes.txt").write_text("no data\n")
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (outside / "other.txt").write_text("no data\n")
    (root / "standard-1" / "up").symlink_to("../")  # a loop
    (root / "out").symlink_to(outside)  # a folder outside the lab
    scan = scan_lab(root)
    links = sorted(p.relative_to(root).as_posix() for p, why in scan.skipped if "symbolic" in why)
    assert links == ["out", "standard-1/up"]
    seen = [p.relative_to(root).as_posix() for p in scan.unrecognised]
    assert seen == ["standard-1/notes.txt"]
