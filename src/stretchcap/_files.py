"""Reading a file the user named: a regular file of bounded size, never a FIFO or a device.

Base layer (the standard library, :mod:`stretchcap.paper` and the errors only), so that the
physics modules (``laminate``'s STACK.toml) and the readers of :mod:`stretchcap.io` open
files the same way.
"""

from __future__ import annotations

import os
import stat
from typing import BinaryIO

from stretchcap import paper
from stretchcap.errors import InputFileError

__all__ = ["MAX_UNZIPPED_BYTES", "open_regular"]

MAX_UNZIPPED_BYTES = paper.MAX_READ_BYTES
"""The most a zip container a reader opens (an ``.xlsx`` workbook) may declare uncompressed,
summed over its members (``zipfile.ZipInfo.file_size``) and checked before anything is
inflated: the size of the largest lab file read (:data:`stretchcap.paper.MAX_READ_BYTES`)."""


def open_regular(path: str | os.PathLike, limit: int | None = None) -> BinaryIO:
    """``path`` opened for reading in binary, refused (InputFileError) unless it is a
    regular file of at most ``limit`` bytes (:data:`stretchcap.paper.MAX_READ_BYTES`): a FIFO, a device (``/dev/zero``), a socket or a
    folder is never read. Opened with ``O_NONBLOCK``, so that a FIFO cannot block the open
    itself (the flag changes nothing for a regular file)."""
    limit = paper.MAX_READ_BYTES if limit is None else limit
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # OSError: the caller's
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise InputFileError(path, "not a regular file (a FIFO, a device or a folder)")
        if info.st_size > limit:
            raise InputFileError(path, f"{info.st_size} bytes (limit {limit}): too large to read")
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
