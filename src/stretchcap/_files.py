"""Reading a file the user named: a regular file of bounded size, never a FIFO or a device.

Base layer (the standard library, :mod:`stretchcap.paper` and the errors only), so that the
physics modules (``laminate``'s STACK.toml) and the readers of :mod:`stretchcap.io` open
files the same way.
"""

from __future__ import annotations

import errno
import io
import os
import re
import stat
import sys
from typing import Any, BinaryIO

from stretchcap import paper
from stretchcap.errors import InputFileError

__all__ = ["MAX_UNZIPPED_BYTES", "open_regular"]

MAX_UNZIPPED_BYTES = paper.MAX_READ_BYTES
"""The most a zip container a reader opens (an ``.xlsx`` workbook) may declare uncompressed,
summed over its members (``zipfile.ZipInfo.file_size``) and checked before anything is
inflated: the size of the largest lab file read (:data:`stretchcap.paper.MAX_READ_BYTES`)."""


def open_regular(
    path: str | os.PathLike, limit: int | None = None, *, follow_links: bool = True
) -> BinaryIO:
    """``path`` opened for reading in binary, refused (InputFileError) unless it is a
    regular file of at most ``limit`` bytes (:data:`stretchcap.paper.MAX_READ_BYTES`): a
    FIFO, a device (``/dev/zero``), a socket or a folder is never read. Opened with
    ``O_NONBLOCK``, so that a FIFO cannot block the open itself (the flag changes nothing
    for a regular file); with ``follow_links=False`` also ``O_NOFOLLOW``, and a symbolic
    link is refused (what the output folder's own cache reads).

    The size the file states is checked on open, and the reads are capped as well: the
    file object reads at most ``limit`` + 1 bytes in all and refuses the file at the byte
    past the limit, so a file that grows while it is read (or states a size of 0, as the
    files of ``/proc`` do) is never read beyond it.
    """
    limit = paper.MAX_READ_BYTES if limit is None else limit
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags | (0 if follow_links else getattr(os, "O_NOFOLLOW", 0)))
    except OSError as exc:  # the caller's, but for a link not followed
        if not follow_links and exc.errno in (errno.ELOOP, errno.EMLINK):
            raise InputFileError(path, "a symbolic link (not followed)") from None
        raise
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise InputFileError(path, "not a regular file (a FIFO, a device or a folder)")
        if info.st_size > limit:
            raise InputFileError(path, f"{info.st_size} bytes (limit {limit}): too large to read")
        raw = _CappedFile(fd, path, limit)
    except BaseException:
        os.close(fd)
        raise
    return io.BufferedReader(raw)


class _CappedFile(io.FileIO):
    """A file descriptor read through :class:`io.FileIO` that raises InputFileError once a
    read reaches past ``limit`` bytes from the start (what :func:`open_regular` returns,
    buffered)."""

    def __init__(self, fd: int, path: str | os.PathLike, limit: int) -> None:
        super().__init__(fd, "rb", closefd=True)
        self._path = path
        self._limit = limit

    def _checked(self) -> None:
        if self.tell() > self._limit:
            raise InputFileError(
                self._path,
                f"more than {self._limit} bytes (limit {self._limit}): too large to read",
            )

    def readinto(self, buffer: Any) -> int | None:
        room = self._limit + 1 - self.tell()
        view = memoryview(buffer).cast("B")
        n = super().readinto(view[: max(room, 0)]) if room < len(view) else super().readinto(view)
        self._checked()
        return n

    def read(self, size: int | None = -1) -> bytes:
        if size is None or size < 0:
            return self.readall()
        data = super().read(min(size, max(self._limit + 1 - self.tell(), 0)))
        self._checked()
        return data or b""

    def readall(self) -> bytes:
        # the size the file states in one read (no block larger than the file is allocated:
        # a frame of 50 kB costs 50 kB), then in blocks of 64 kB while it still gives bytes
        # (a file that grows, or states a size of 0 as /proc's do), up to the limit
        step = max(os.fstat(self.fileno()).st_size - self.tell() + 1, 1)
        chunks: list[bytes] = []
        while True:
            chunk = self.read(step)
            if not chunk:
                return b"".join(chunks)
            chunks.append(chunk)
            step = 1 << 16


def long_number_at(text: str) -> tuple[int | None, str | None]:
    """The line and key of the first run of more digits than Python converts (the value
    tomllib refused), or (None, None)."""
    limit = sys.get_int_max_str_digits()
    found = re.search(rf"\d{{{limit + 1},}}", text) if limit else None
    if found is None:
        return None, None
    start = text.rfind("\n", 0, found.start()) + 1
    key = re.match(r"\s*([A-Za-z0-9_.\"' -]+?)\s*=", text[start : found.start()])
    return text.count("\n", 0, found.start()) + 1, key.group(1).strip() if key else None
