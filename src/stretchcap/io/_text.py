"""Text helpers of the readers: a file's text, and a value quoted for a message.

Not public API; a base of :mod:`stretchcap.io._common` and :mod:`stretchcap.io._json` that
imports nothing but the errors (the model file's path stays light).
"""

from __future__ import annotations

import os

from stretchcap import paper
from stretchcap._files import open_regular
from stretchcap.errors import InputFileError, InputReadError

__all__ = ["UTF16_BOMS", "open_regular", "quote", "read_text", "utf16_as_utf8"]

UTF16_BOMS = (b"\xff\xfe", b"\xfe\xff")
"""The byte-order marks of UTF-16 text (little, big endian): Excel's "Unicode Text" and
Windows programs' "Unicode" exports."""


def read_text(path: str | os.PathLike, encoding: str = "utf-8") -> str:
    """A file's text; a missing, unreadable or non-UTF-8 file raises InputFileError, as
    does one that is not a regular file or is larger than
    :data:`stretchcap.paper.MAX_READ_BYTES` (:func:`open_regular`)."""
    try:
        with open_regular(path) as fh:
            data = fh.read()
    except OSError as exc:
        raise InputReadError(path, f"cannot read it: {exc.strerror or exc}") from None
    try:
        return data.decode(encoding).replace("\r\n", "\n").replace("\r", "\n")
    except UnicodeDecodeError as exc:
        raise InputFileError(path, f"not UTF-8 text ({exc.reason})") from None


def quote(text: object, limit: int = paper.MAX_QUOTE) -> str:
    """``repr`` of the first line of ``text``, cut to ``limit`` characters, for messages."""
    lines = str(text).splitlines() or [""]
    first = lines[0]
    more = len(lines) > 1 or len(first) > limit
    return repr(first[:limit] + ("…" if more else ""))


def utf16_as_utf8(data: bytes, name: str) -> bytes | None:
    """UTF-16 text that starts with its byte-order mark (:data:`UTF16_BOMS`) as UTF-8
    bytes, its line ends kept; None for any other data (left as it is). UTF-16 that does
    not decode raises InputFileError naming the file and line."""
    if not data.startswith(UTF16_BOMS):
        return None
    try:
        return data.decode("utf-16").encode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].decode("utf-16", errors="replace").count("\n") + 1
        raise InputFileError(
            f"{name}, line {line}" if line > 1 else name,
            f"not UTF-16 text, though it starts with a UTF-16 byte-order mark ({exc.reason})",
        ) from None
