"""The one file hash of stretchcap: SHA-256 of a file's bytes, read in blocks.

It lives low in the tree (it imports nothing from stretchcap) so that the model file, the
calibration and the pipeline's cache all hash the same way without importing each other.
"""

from __future__ import annotations

import hashlib
import os

__all__ = ["file_sha256"]

_BLOCK = 1 << 20  # bytes read at a time


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes, as lowercase hex."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(_BLOCK), b""):
            h.update(block)
    return h.hexdigest()
