"""Where the tests find the real reference data: ``<repo>/../shared/data`` (never copied).

A missing file skips the test with a clear reason; it is never a failure or a silent pass.
"""

from __future__ import annotations

from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


def shared_data(folder: str, name: str = "") -> Path:
    """``../shared/data/<folder>/<name>``, or skip the calling test if it is not there."""
    path = DATA / folder / name if name else DATA / folder
    if not path.exists():
        where = f"{folder}/{name}" if name else folder
        pytest.skip(
            f"reference data {where} not present: the tests read it from ../shared/data "
            "beside the clone (tests/_shared.py)"
        )
    return path
