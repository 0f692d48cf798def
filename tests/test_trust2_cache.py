"""Trust, round two, item 7: the cache cannot be edited into a result.

An entry's JSON carries ``record_sha256`` over its canonical bytes; its scalars are checked
against the digested arrays (the largest strain recomputed from the readings, each scalar
against its copy in the ``.npz``). Its files are opened ``O_NOFOLLOW | O_NONBLOCK``, regular
files only, size-capped: a FIFO, a link to ``/dev/zero``, an oversized record or a zip that
declares a huge array is recomputed with a note, at once.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import stat
import struct
import threading
from pathlib import Path

import numpy as np
import pytest

from conftest import copy_of
from stretchcap import paper
from stretchcap._output import json_float
from stretchcap.pipeline import analyze
from stretchcap.pipeline.cache import read_entry, record_sha256


@pytest.fixture(scope="module")
def first(small_analysis):
    return json.loads((small_analysis / "results.json").read_text())


def _key(first: dict, sid: str = "standard-1") -> str:
    return first["input_hashes"][sid]


def _read_soon(cache: Path, key: str, timeout: float = 10.0):
    """read_entry in a thread: a FIFO or a device read for ever fails the test, not hangs it."""
    box: list = []
    t = threading.Thread(target=lambda: box.append(read_entry(cache, key)), daemon=True)
    t.start()
    t.join(timeout)
    assert box, f"read_entry did not return within {timeout} s"
    return box[0]


def test_the_record_carries_its_sha256_and_the_scalars_their_copies(small_analysis, first):
    cache = small_analysis / "cache"
    record = json.loads((cache / f"{_key(first)}.json").read_text())
    assert record["record_sha256"] == record_sha256(record)
    with np.load(cache / f"{_key(first)}.npz", allow_pickle=False) as data:
        assert float(data["scalars.max_strain"]) == record["scalars"]["max_strain"]


def test_a_hand_edited_offset_and_strain_are_recomputed_with_a_note(
    small_campaign, small_analysis, first, tmp_path
):
    """The issue's case: offset and largest strain set to 77 in the JSON."""
    out = copy_of(small_analysis, tmp_path / "out")
    entry = out / "cache" / f"{_key(first)}.json"
    record = json.loads(entry.read_text())
    record["scalars"].update(offset_s=77.0, max_strain=77.0)
    entry.write_text(json.dumps(record, indent=1))
    again = analyze(small_campaign, out, force=True)
    notes = again.results["samples"]["standard-1"]["notes"]
    assert any("record_sha256" in n and "recomputed" in n for n in notes), notes
    sample = next(s for s in again.samples if s.id == "standard-1")
    assert sample.offset_s != 77.0 and sample.max_strain != 77.0
    # first is results.json, whose floats are written to 12 significant digits
    assert (
        json_float(again.results["designs"]["standard"]["max_strain"])
        == first["designs"]["standard"]["max_strain"]
    )


@pytest.mark.parametrize(
    ("edit", "why"),
    [
        (lambda r: r["scalars"].update(offset_s=77.0), "offset_s does not match its data file"),
        (lambda r: r["scalars"].update(max_strain=77.0), "max_strain does not match"),
        (lambda r: r.pop("record_sha256"), "no record_sha256"),
    ],
)
def test_a_resigned_edit_is_still_caught_by_the_cross_check(small_analysis, first, tmp_path,
                                                            edit, why):  # fmt: skip
    cache = copy_of(small_analysis / "cache", tmp_path / "cache")
    entry = cache / f"{_key(first)}.json"
    record = json.loads(entry.read_text())
    edit(record)
    if "record_sha256" in record:
        record["record_sha256"] = record_sha256(record)
    entry.write_text(json.dumps(record))
    hit, note = read_entry(cache, _key(first))
    assert hit is None and note is not None and why in note, note


def _patched_zip_size(npz: bytes, size: int) -> bytes:
    """The npz with its first central-directory entry declaring ``size`` bytes."""
    at = npz.index(b"PK\x01\x02")
    return npz[: at + 24] + struct.pack("<I", size) + npz[at + 28 :]


@pytest.mark.parametrize("how", ["fifo-npz", "fifo-json", "zero-link-npz", "zero-link-json",
                                 "big-json", "zip-bomb", "folder-npz", "device-npz",
                                 "device-json"])  # fmt: skip
def test_a_file_that_is_not_a_bounded_regular_file_is_refused_at_once(small_analysis, first,
                                                                      tmp_path, how):  # fmt: skip
    cache = copy_of(small_analysis / "cache", tmp_path / "cache")
    key = _key(first)
    npz, entry = cache / f"{key}.npz", cache / f"{key}.json"
    target = npz if how.endswith("npz") else entry
    if how.startswith("fifo"):
        target.unlink()
        os.mkfifo(target)
    elif how.startswith("zero-link"):
        target.unlink()
        target.symlink_to("/dev/zero")
    elif how.startswith("device"):  # /dev/zero's own node in the entry's place (root only)
        target.unlink()
        try:
            os.mknod(target, stat.S_IFCHR | 0o600, os.makedev(1, 5))
        except PermissionError:
            pytest.skip("making a device node needs root")
    elif how == "folder-npz":
        target.unlink()
        target.mkdir()
    elif how == "big-json":
        entry.write_bytes(entry.read_bytes() + b" " * paper.MAX_CACHE_RECORD_BYTES)
    elif how == "zip-bomb":  # declared far above the cap, the digests made to match
        data = _patched_zip_size(npz.read_bytes(), 0xFFFFFFF0)
        npz.write_bytes(data)
        record = json.loads(entry.read_text())
        record["npz_sha256"] = hashlib.sha256(data).hexdigest()
        record["record_sha256"] = record_sha256(record)
        entry.write_text(json.dumps(record))
    hit, note = _read_soon(cache, key)
    assert hit is None and note is not None and "recomputed" in note, note
    expected = {"fifo": "not a regular file", "zero": "symbolic link", "big": "limit",
                "zip": "uncompressed", "folder": "not a regular file",
                "device": "not a regular file"}[how.split("-")[0]]  # fmt: skip
    assert expected in note, note


def test_the_canonical_digest_ignores_layout_and_order():
    a = {"b": 1.5, "a": [1, None, "x"], "record_sha256": "zz"}
    b = json.loads(json.dumps({"a": [1, None, "x"], "b": 1.5}, indent=3))
    assert record_sha256(a) == record_sha256(b)
    buf = io.BytesIO()
    np.savez(buf, x=np.zeros(3))
    assert _patched_zip_size(buf.getvalue(), 5) != buf.getvalue()
