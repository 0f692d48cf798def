"""The one file hash of stretchcap: SHA-256 of a file's bytes, read in blocks.

It lives low in the tree (it imports nothing from stretchcap) so that the model file, the
calibration and the pipeline's cache all hash the same way without importing each other.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

__all__ = ["code_sha256", "file_sha256"]

_BLOCK = 1 << 20  # bytes read at a time


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes, as lowercase hex."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(_BLOCK), b""):
            h.update(block)
    return h.hexdigest()


@functools.cache
def code_sha256() -> str:
    """SHA-256 of stretchcap's own source files (computed once per process).

    Cache keys include it beside the version, so a result computed by other code — a new
    release, a checkout between releases, a local edit — is never served as this code's.
    """
    h = hashlib.sha256()
    root = Path(__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()
