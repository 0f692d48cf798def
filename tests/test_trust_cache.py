"""Issue 10, item 1: the results cache holds plain data only and is checked before use.

A crafted entry (a pickle, an NPZ with an object array, a data file whose SHA-256 does not
match, foreign JSON, another version) is never executed: the sample is recomputed with a
note and the result is the same as from scratch.
"""

from __future__ import annotations

import base64
import hashlib
import io
import json
import os
import pickle
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from stretchcap.pipeline.cache import read_entry, record_sha256
from stretchcap.report import analyze

SRC = Path(__file__).resolve().parents[1] / "src" / "stretchcap"


@pytest.fixture(scope="module")
def analyzed(tmp_path_factory, small_campaign):
    root = tmp_path_factory.mktemp("cache")
    # this module's own (its tests edit cache/), with every sample's figures (the default
    # draws the flagged samples' only), whose files the figure cache's tests tamper with
    result = analyze(small_campaign, root / "out", sample_figures="all")
    return small_campaign, root / "out", result


class _Boom:
    def __reduce__(self):
        return (subprocess.call, (["sh", "-c", f"touch {self.marker}"],))


def _crafted_pickle(marker: Path) -> bytes:
    boom = _Boom()
    boom.marker = marker
    return pickle.dumps(boom)


def _object_npz() -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **{"frames.0": np.array([_Boom, "x"], dtype=object)})
    return buf.getvalue()


def _signed(entry: Path, record: dict) -> None:
    """Write a crafted record with its record_sha256 made again: the edit of someone who
    knows the format (the checks beyond the record's own digest are what is tested)."""
    entry.write_text(json.dumps({**record, "record_sha256": record_sha256(record)}))


def _sabotage(cache: Path, key: str, how: str, marker: Path) -> None:
    entry, data = cache / f"{key}.json", cache / f"{key}.npz"
    record = json.loads(entry.read_text())
    if how == "pickle":  # an old or crafted .pkl beside the entry
        (cache / f"{key}.pkl").write_bytes(_crafted_pickle(marker))
    elif how == "pickle-as-npz":
        data.write_bytes(_crafted_pickle(marker))
        record["npz_sha256"] = __import__("hashlib").sha256(data.read_bytes()).hexdigest()
        _signed(entry, record)
    elif how == "object-array":
        data.write_bytes(_object_npz())
        record["npz_sha256"] = __import__("hashlib").sha256(data.read_bytes()).hexdigest()
        _signed(entry, record)
    elif how == "hash-mismatch":
        data.write_bytes(data.read_bytes()[:-10] + b"0123456789")
    elif how == "truncated-json":
        entry.write_text(entry.read_text()[:40])
    elif how == "foreign-json":
        entry.write_text(json.dumps({"hello": "world"}))
    elif how == "other-version":
        record["stretchcap_version"] = "0.0.0"
        _signed(entry, record)
    elif how == "other-record":
        record["record_version"] = 1
        _signed(entry, record)
    elif how == "other-key":
        record["key"] = "0" * 64
        _signed(entry, record)
    elif how == "binary":
        entry.write_bytes(b"\xff\xfe\x00garbage")
    elif how == "missing-npz":
        data.unlink()
    elif how == "figure-mismatch":  # a per-sample figure (issue 11) changed after it was cached
        png = cache / f"{key}.sync.png"
        png.write_bytes(png.read_bytes() + b"tampered")
    elif how == "figure-path":  # a figure name that would leave the cache folder
        record["figures"] = {"../../x": "0" * 64}
        _signed(entry, record)
    elif how == "missing-figure":
        (cache / f"{key}.frames.png").unlink()
    elif how in ("figure-link", "figure-not-png", "figure-folder"):  # recorded SHA-256 matches
        png = cache / f"{key}.sync.png"
        data = png.read_bytes() if how == "figure-link" else b"NOT A PNG"
        png.unlink()
        if how == "figure-folder":
            png.mkdir()
        else:
            target = marker.with_name("outside.png") if how == "figure-link" else png
            target.write_bytes(data)
            if how == "figure-link":  # a valid PNG outside, its hash recorded: the link counts
                png.symlink_to(target)
            record["figures"]["sync"] = hashlib.sha256(data).hexdigest()
            _signed(entry, record)
    else:  # pragma: no cover
        raise AssertionError(how)


HOW = ["pickle", "pickle-as-npz", "object-array", "hash-mismatch", "truncated-json",
       "foreign-json", "other-version", "other-record", "other-key", "binary", "missing-npz",
       "figure-mismatch", "figure-path", "missing-figure", "figure-link", "figure-not-png",
       "figure-folder"]  # fmt: skip


WHY = {"figure-link": "its figure sync is a symbolic link",  # what the note says, where asked
       "figure-not-png": "its figure sync is not a PNG file",
       "figure-folder": "its figure sync is not a regular file"}  # fmt: skip


@pytest.mark.parametrize("how", HOW)
def test_a_bad_cache_entry_is_never_run_and_is_recomputed_with_a_note(analyzed, tmp_path, how):
    campaign, out, first = analyzed
    cache = out / "cache"
    key = first.results["input_hashes"]["standard-1"]
    saved = {p.name: p.read_bytes() for p in cache.iterdir()}
    marker = tmp_path / "executed"
    try:
        _sabotage(cache, key, how, marker)
        hit, note = read_entry(cache, key)
        assert hit is None and note is not None and "unreadable: recomputed" in note
        assert WHY.get(how, "") in note
        assert not marker.exists(), "a cache entry ran code"
    finally:
        for p in cache.iterdir():
            p.rmdir() if p.is_dir() and not p.is_symlink() else p.unlink()
        for name, data in saved.items():
            (cache / name).write_bytes(data)


@pytest.mark.slow
def test_recomputed_sample_has_the_note_and_the_same_numbers(analyzed, tmp_path):
    campaign, out, first = analyzed
    import shutil

    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    key = first.results["input_hashes"]["standard-2"]
    marker = tmp_path / "executed"
    _sabotage(copy / "cache", key, "object-array", marker)
    again = analyze(campaign, copy, force=True)
    notes = again.results["samples"]["standard-2"]["notes"]
    assert any("cache entry" in n and "unreadable: recomputed" in n for n in notes)
    assert again.results["samples"]["standard-1"]["notes"] == []
    assert _numbers(again) == _numbers(first)
    assert not marker.exists()
    # the note is not stored: the next run reads the fresh entry silently
    third = analyze(campaign, copy, force=True)
    assert third.results["samples"]["standard-2"]["notes"] == []


def _numbers(result):
    """The designs' entries without their notes, as JSON text (NaN compares equal)."""
    designs = {n: {k: v for k, v in d.items() if k != "notes"}
               for n, d in result.results["designs"].items()}  # fmt: skip
    return json.dumps(designs, sort_keys=True, default=str)


def test_a_good_entry_is_read_back_as_written(analyzed):
    _, out, first = analyzed
    for r in first.samples:
        hit, note = read_entry(out / "cache", first.results["input_hashes"][r.id])
        assert note is None and hit is not None
        assert hit.id == r.id and hit.view == r.view and hit.notes == r.notes
        assert hit.offset_s == r.offset_s and hit.max_strain == r.max_strain
        for name in ("frames", "capacitance"):
            a, b = getattr(r, name), getattr(hit, name)
            assert list(a.columns) == list(b.columns)
            for c in a.columns:
                assert np.array_equal(a[c].to_numpy().astype(str), b[c].to_numpy().astype(str))
        assert hit.figures == r.figures and set(r.figures) == {"sync", "frames", "rc"}


def test_no_file_is_unpickled_anywhere_in_the_package():
    for path in SRC.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        for bad in ("pickle.load", "pickle.loads", "allow_pickle=True", "pd.read_pickle"):
            assert bad not in text, f"{path}: {bad}"


# ---------------------------------------------------------------------------------------------
# the figure cache (figures/.cache.json): a file of the earlier run is reused only when it is
# the regular file that run wrote, never through a link, never other bytes

SECRET = b"a local file that must never reach a shared report\n" * 20
PAPER, NU = "figures/figure_1e.png", "figures/samples/standard-1-nu.png"


def _tamper_figure(copy: Path, how: str, outside: Path) -> tuple[str, bytes | None]:
    """Break one figure file of ``copy`` (an output folder); the file and the bytes that must
    not reach the new output (None: only the way the file is read is wrong)."""
    target = NU if how.startswith("nu-") else PAPER
    path = copy / target
    original = path.read_bytes()
    path.unlink()
    if how in ("not-png", "nu-not-png"):  # the reviewer's case
        path.write_bytes(b"NOT A PNG" + SECRET)
        return target, path.read_bytes()
    if how in ("link-outside", "nu-link-outside"):
        outside.write_bytes(SECRET)
        path.symlink_to(outside)
        return target, SECRET
    if how == "same-size-png":  # a PNG of the same size, other pixels: only the hash tells
        other = bytearray(original)
        other[len(other) // 2] ^= 0xFF
        path.write_bytes(bytes(other))
        return target, bytes(other)
    if how == "folder":
        path.mkdir()
        (path / "x").write_bytes(SECRET)
        return target, SECRET
    if how == "fifo":  # would block a reader that opened it without O_NONBLOCK
        os.mkfifo(path)
        return target, None
    if how == "svg-script":
        svg = path.with_suffix(".svg")
        text = svg.read_bytes().replace(b"</svg>", b"<script>alert(1)</script></svg>")
        svg.write_bytes(text)
        path.write_bytes(original)
        _record_hashes(copy / "figures", svg)
        return "figures/figure_1e.svg", text
    raise AssertionError(how)  # pragma: no cover


def _record_hashes(folder: Path, *files: Path) -> None:
    """Record the files' present SHA-256 and size in ``folder/.cache.json`` (a forger's
    edit: only the content checks can refuse them then)."""
    record = json.loads((folder / ".cache.json").read_text())
    for entry in record["figures"].values():
        for f in files:
            if f.name in entry["files"]:
                data = f.read_bytes()
                entry["files"][f.name] = {"sha256": hashlib.sha256(data).hexdigest(),
                                          "size": len(data)}  # fmt: skip
    (folder / ".cache.json").write_text(json.dumps(record))


FIGURE_HOW = ["not-png", "nu-not-png", "link-outside", "nu-link-outside", "same-size-png",
              "folder", "fifo", "svg-script"]  # fmt: skip


@pytest.mark.parametrize("how", FIGURE_HOW)
def test_a_tampered_figure_file_is_drawn_again_and_never_reaches_the_report(
    analyzed, tmp_path, how
):
    campaign, out, _ = analyzed
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    outside = tmp_path / "outside.txt"
    target, foreign = _tamper_figure(copy, how, outside)
    again = analyze(campaign, copy, force=True)
    new = copy / target
    assert not new.is_symlink() and new.is_file()
    data = new.read_bytes()
    assert data != foreign and data.startswith(
        b"\x89PNG\r\n\x1a\n" if target.endswith(".png") else b"<?xml"
    )
    if foreign is not None:
        assert base64.b64encode(foreign) not in (copy / "report.html").read_bytes()
        for p in copy.rglob("*"):  # nothing of it anywhere in the new output
            assert p.is_symlink() is False
            assert not p.is_file() or foreign not in p.read_bytes()
    if how.endswith("link-outside"):
        assert outside.read_bytes() == SECRET
        assert "is a symbolic link" in again.results["run_notes"][0]
    notes = again.results["run_notes"]
    assert len(notes) == 1 and "not reused, drawn again" in notes[0], notes
    assert Path(target).name in notes[0]
    assert json.loads((copy / "results.json").read_text())["run_notes"] == notes
    # the fresh files are recorded: the next rerun reuses them silently
    third = analyze(campaign, copy, force=True)
    assert third.results["run_notes"] == [] and (copy / target).read_bytes() == data


@pytest.mark.slow  # a whole re-analysis with figures (6-7 s)
def test_a_figure_cache_without_hashes_counts_as_no_cache(analyzed, tmp_path):
    """The ``.cache.json`` of the previous version (name → key, no SHA-256): nothing of the
    earlier folder is reused, and that is no error and no note."""
    campaign, out, _ = analyzed
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    for folder in (copy / "figures", copy / "figures" / "samples"):
        record = json.loads((folder / ".cache.json").read_text())
        old = {name: e["key"] for name, e in record["figures"].items()}
        (folder / ".cache.json").write_text(json.dumps(old))
    for name in (PAPER, NU):  # the old version would have copied these
        (copy / name).write_bytes(b"NOT A PNG" + SECRET)
    again = analyze(campaign, copy, force=True)
    assert again.results["run_notes"] == []
    for name in (PAPER, NU):
        assert (copy / name).read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    assert base64.b64encode(b"NOT A PNG" + SECRET) not in (copy / "report.html").read_bytes()
    record = json.loads((copy / "figures" / ".cache.json").read_text())
    assert record["format"] == "stretchcap-figures-2"
    assert set(record["figures"]["figure_1e"]["files"]) == {"figure_1e.png", "figure_1e.svg"}


@pytest.mark.slow  # a whole re-analysis with figures (6-7 s)
def test_a_linked_figures_folder_is_not_followed(analyzed, tmp_path):
    """``figures/`` itself a link to a folder elsewhere (with a forged, matching cache): no
    figure is taken from there."""
    campaign, out, _ = analyzed
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    elsewhere = tmp_path / "elsewhere"
    (copy / "figures").rename(elsewhere)
    (copy / "figures").symlink_to(elsewhere)
    (elsewhere / "figure_1e.png").write_bytes(b"\x89PNG\r\n\x1a\n" + SECRET)
    _record_hashes(elsewhere, elsewhere / "figure_1e.png")
    analyze(campaign, copy, force=True)
    assert not (copy / "figures").is_symlink()
    assert (
        base64.b64encode(b"\x89PNG\r\n\x1a\n" + SECRET) not in (copy / "report.html").read_bytes()
    )


def test_an_entry_written_twice_is_whole_and_the_same(tmp_path):
    """A sample run twice (a Dask task retried after its worker was lost) writes its entry
    again over the first, whole; no temporary file is left; the entry reads back."""
    import pandas as pd

    from stretchcap.pipeline.cache import entry_files, load_entry, write_entry
    from stretchcap.pipeline.results import SampleResult

    result = SampleResult(
        "s-1", "standard", "width",
        frames=pd.DataFrame({"frame": ["a.png"], "strain": [0.1], "flags": [""]}),
        figures={"sync": b"\x89PNG\r\n\x1a\n" + b"0" * 40},
    )  # fmt: skip
    key = "ab" * 32
    write_entry(tmp_path, key, result)
    first = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    write_entry(tmp_path, key, result)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == first
    assert set(first) == set(entry_files(result, key))  # no .part file left
    entry, note = load_entry(tmp_path, key)
    assert note is None and entry is not None
    assert entry[0].figures == result.figures and entry[1] == first
    with pytest.raises(FileNotFoundError):  # a staging folder gone: nothing is made
        write_entry(tmp_path / "gone", key, result)
    assert not (tmp_path / "gone").exists()
