"""Trust, round two, item 1: names become paths nowhere unchecked.

Every name that becomes a path or a manifest entry (``acquire --sample/--design``,
``design --name``, ``init``'s sample ids and ``--design`` names, ``calibrate``'s design, the
manifest writer's designs and samples) goes through the one check,
:func:`stretchcap.io._common.check_name`; a refused name is exit 2 with one line on stderr
and leaves nothing behind: no folder created, no file written, a manifest unchanged.
"""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import pytest

from stretchcap.cli import main
from stretchcap.errors import StretchcapError
from stretchcap.io.manifest_writer import design_block, set_design, set_sample

BAD = ["../../x", "<script>", "a\nb", "..", "x/y", "", " lead", "a;b"]


def _listing(root: Path) -> dict[str, bytes | None]:
    return {
        p.relative_to(root).as_posix(): (p.read_bytes() if p.is_file() else None)
        for p in sorted(root.rglob("*"))
    }


def _one_error(err: str) -> None:
    assert err.startswith("stretchcap: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err


@pytest.mark.parametrize("sample", BAD)
def test_acquire_refuses_a_bad_sample_id_and_writes_nothing(tmp_path, capsys, sample):
    lab = tmp_path / "a" / "b" / "lab"
    args = ["acquire", str(lab), "--sample", sample, "--design", "standard",
            "--rig", "virtual", "--speed-up", "200", "--duration-s", "1"]  # fmt: skip
    assert main(args) == 2
    _one_error(capsys.readouterr().err)
    assert list(tmp_path.rglob("*")) == []  # not even the campaign folder


def test_acquire_refuses_a_bad_design_and_leaves_the_campaign_as_it_was(tmp_path, capsys):
    lab = tmp_path / "lab"
    good = ["acquire", str(lab), "--sample", "standard-1", "--design", "standard",
            "--rig", "virtual", "--speed-up", "200", "--duration-s", "1"]  # fmt: skip
    assert main(good) == 0
    capsys.readouterr()
    before = _listing(tmp_path)
    for args in (
        [*good[:3], "<b>", *good[4:]],  # a bad sample into an existing campaign
        [*good[:5], "../up", *good[6:]],  # a bad design
        [*good[:3], "standard-1", *good[4:]],  # already there: refused before any write
    ):
        assert main(args) == 2
        _one_error(capsys.readouterr().err)
        assert _listing(tmp_path) == before


@pytest.mark.parametrize("name", ["BAD/x", "<script>", "a\nb", ".."])
def test_design_out_with_a_bad_name_leaves_no_folder(tmp_path, capsys, name):
    out = tmp_path / "D"
    args = ["design", "--c0-pf", "40:60", "--max-strain", "1.5", "--out", str(out),
            "--name", name]  # fmt: skip
    assert main(args) == 2
    _one_error(capsys.readouterr().err)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_design_into_a_manifest_with_a_bad_name_changes_nothing(tmp_path, capsys, small_campaign):
    manifest = tmp_path / "experiment.toml"
    shutil.copy(small_campaign / "experiment.toml", manifest)
    before = _listing(tmp_path)
    args = ["design", "--c0-pf", "40:60", "--max-strain", "1.5", "--out", str(tmp_path / "D"),
            "--name", "x]\n[y", "--into", str(manifest)]  # fmt: skip
    assert main(args) == 2
    _one_error(capsys.readouterr().err)
    assert _listing(tmp_path) == before


def test_the_manifest_writer_refuses_bad_names_before_touching_the_file(tmp_path, small_campaign):
    manifest = tmp_path / "experiment.toml"
    shutil.copy(small_campaign / "experiment.toml", manifest)
    before = manifest.read_bytes()
    for name in BAD:
        with pytest.raises(StretchcapError, match="design"):
            set_design(manifest, name, {"length_mm": 100.0})
        with pytest.raises(StretchcapError, match="id"):
            set_sample(manifest, {"id": name, "design": "standard"})
        with pytest.raises(StretchcapError, match="design"):
            design_block(name, {"length_mm": 100.0})
    assert manifest.read_bytes() == before


def _bare(campaign: Path, dest: Path, rename: dict[str, str]) -> Path:
    shutil.copytree(campaign, dest)
    (dest / "experiment.toml").unlink()
    shutil.rmtree(dest / "truth")
    for old, new in rename.items():
        (dest / old).rename(dest / new)
    return dest


@pytest.mark.parametrize("bad", ["<script>", "a\nb", "x;y"])
def test_init_skips_a_sample_whose_name_is_refused_with_a_note(tmp_path, capsys, small_campaign,
                                                               bad):  # fmt: skip
    lab = _bare(small_campaign, tmp_path / "lab", {"standard-1": bad})
    assert main(["init", str(lab)]) == 0
    err = capsys.readouterr().err
    assert "note: skipped" in err and "name is refused" in err
    text = (lab / "experiment.toml").read_text(encoding="utf-8")
    doc = tomllib.loads(text)  # the footer's comments stay comments
    assert [s["id"] for s in doc["samples"]] == ["standard-2"]
    assert all(line.startswith("#") or "<script>" not in line for line in text.splitlines())


def test_init_refuses_a_bad_design_name_and_writes_no_manifest(tmp_path, capsys, small_campaign):
    lab = _bare(small_campaign, tmp_path / "lab", {})
    assert main(["init", str(lab), "--design", "../d=100,10,0.6"]) == 2
    _one_error(capsys.readouterr().err)
    assert not (lab / "experiment.toml").exists()


def test_calibrate_refuses_a_design_name_from_a_bad_file_name(tmp_path, capsys):
    data = tmp_path / "x;y.csv"
    data.write_text("strain,capacitance_pf\n0,50\n0.5,62\n1.0,75\n1.5,88\n")
    out = tmp_path / "model.json"
    assert main(["calibrate", str(data), "--out", str(out), "--bootstrap", "0"]) == 2
    err = capsys.readouterr().err
    _one_error(err)
    assert "--design" in err and not out.exists()
    assert main(["calibrate", str(data), "--out", str(out), "--bootstrap", "0",
                 "--design", "x-y"]) == 0  # fmt: skip
