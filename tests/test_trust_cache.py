"""Issue 10, item 1: the results cache holds plain data only and is checked before use.

A crafted entry (a pickle, an NPZ with an object array, a data file whose SHA-256 does not
match, foreign JSON, another version) is never executed: the sample is recomputed with a
note and the result is the same as from scratch.
"""

from __future__ import annotations

import io
import json
import pickle
import subprocess
from pathlib import Path

import numpy as np
import pytest

from _trust import make_small_campaign
from stretchcap.pipeline import analyze
from stretchcap.pipeline.cache import read_entry

SRC = Path(__file__).resolve().parents[1] / "src" / "stretchcap"


@pytest.fixture(scope="module")
def analyzed(tmp_path_factory):
    root = tmp_path_factory.mktemp("cache")
    campaign = make_small_campaign(root)
    result = analyze(campaign, root / "out")
    return campaign, root / "out", result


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


def _sabotage(cache: Path, key: str, how: str, marker: Path) -> None:
    entry, data = cache / f"{key}.json", cache / f"{key}.npz"
    record = json.loads(entry.read_text())
    if how == "pickle":  # an old or crafted .pkl beside the entry
        (cache / f"{key}.pkl").write_bytes(_crafted_pickle(marker))
    elif how == "pickle-as-npz":
        data.write_bytes(_crafted_pickle(marker))
        record["npz_sha256"] = __import__("hashlib").sha256(data.read_bytes()).hexdigest()
        entry.write_text(json.dumps(record))
    elif how == "object-array":
        data.write_bytes(_object_npz())
        record["npz_sha256"] = __import__("hashlib").sha256(data.read_bytes()).hexdigest()
        entry.write_text(json.dumps(record))
    elif how == "hash-mismatch":
        data.write_bytes(data.read_bytes()[:-10] + b"0123456789")
    elif how == "truncated-json":
        entry.write_text(entry.read_text()[:40])
    elif how == "foreign-json":
        entry.write_text(json.dumps({"hello": "world"}))
    elif how == "other-version":
        record["stretchcap_version"] = "0.0.0"
        entry.write_text(json.dumps(record))
    elif how == "other-record":
        record["record_version"] = 1
        entry.write_text(json.dumps(record))
    elif how == "other-key":
        record["key"] = "0" * 64
        entry.write_text(json.dumps(record))
    elif how == "binary":
        entry.write_bytes(b"\xff\xfe\x00garbage")
    elif how == "missing-npz":
        data.unlink()
    elif how == "figure-mismatch":  # a per-sample figure (issue 11) changed after it was cached
        png = cache / f"{key}.sync.png"
        png.write_bytes(png.read_bytes() + b"tampered")
    elif how == "figure-path":  # a figure name that would leave the cache folder
        record["figures"] = {"../../x": "0" * 64}
        entry.write_text(json.dumps(record))
    elif how == "missing-figure":
        (cache / f"{key}.frames.png").unlink()
    else:  # pragma: no cover
        raise AssertionError(how)


HOW = ["pickle", "pickle-as-npz", "object-array", "hash-mismatch", "truncated-json",
       "foreign-json", "other-version", "other-record", "other-key", "binary", "missing-npz",
       "figure-mismatch", "figure-path", "missing-figure"]  # fmt: skip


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
        assert not marker.exists(), "a cache entry ran code"
    finally:
        for p in cache.iterdir():
            p.unlink()
        for name, data in saved.items():
            (cache / name).write_bytes(data)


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
