"""Text helpers of the readers: a file's text, and a value quoted for a message.

Not public API; a base of :mod:`stretchcap.io._common` and :mod:`stretchcap.io._json` that
imports nothing but the errors (the model file's path stays light).
"""

from __future__ import annotations

import os

from stretchcap import paper
from stretchcap.errors import InputFileError


def read_text(path: str | os.PathLike, encoding: str = "utf-8") -> str:
    """A file's text; a missing, unreadable or non-UTF-8 file raises InputFileError."""
    try:
        with open(path, encoding=encoding) as fh:
            return fh.read()
    except UnicodeDecodeError as exc:
        raise InputFileError(path, f"not UTF-8 text ({exc.reason})") from None
    except OSError as exc:
        raise InputFileError(path, f"cannot read it: {exc.strerror or exc}") from None


def quote(text: object, limit: int = paper.MAX_QUOTE) -> str:
    """``repr`` of the first line of ``text``, cut to ``limit`` characters, for messages."""
    lines = str(text).splitlines() or [""]
    first = lines[0]
    more = len(lines) > 1 or len(first) > limit
    return repr(first[:limit] + ("…" if more else ""))
