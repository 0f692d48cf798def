"""stretchcap.pipeline.runner: progress callbacks (the cache: tests/test_trust_cache.py)."""

import pytest

from stretchcap.errors import StretchcapError
from stretchcap.pipeline.runner import SampleProgress, progress_callback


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
