"""stretchcap.pipeline.runner: progress callbacks and the cache's record check."""

import pickle

import pytest

from stretchcap.errors import StretchcapError
from stretchcap.pipeline.results import SampleResult
from stretchcap.pipeline.runner import SampleProgress, _cached, progress_callback


def test_progress_callback_forms(capsys):
    assert progress_callback(None) is None and progress_callback(False) is None
    events = []
    assert progress_callback(events.append) == events.append
    with pytest.warns(DeprecationWarning, match="progress=True"):
        printer = progress_callback(True)
    printer(SampleProgress(1, 2, "standard-1"))
    assert capsys.readouterr().err == "analyzed standard-1\n"
    with pytest.raises(StretchcapError, match="progress"):
        progress_callback("yes")


def test_cache_entry_of_another_record_layout_is_recomputed(tmp_path):
    entry = tmp_path / "key.pkl"
    assert _cached(entry) is None  # missing
    entry.write_bytes(pickle.dumps(SampleResult("s-1", "standard", "width")))
    assert _cached(entry).id == "s-1"
    old = SampleResult("s-1", "standard", "width")
    del old.__dict__["record_version"]  # as pickled before the records became SI
    entry.write_bytes(pickle.dumps(old))
    assert _cached(entry) is None
    entry.write_bytes(b"not a pickle")
    assert _cached(entry) is None
