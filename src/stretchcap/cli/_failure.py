"""How a command ends when something goes wrong: one line on stderr, an exit code.

Bad input, a file that cannot be read or decoded, memory exhausted, a nesting too deep:
``stretchcap: error: …``, exit 2. Anything else is a bug: one line
``stretchcap: internal error: <type>: <msg> (traceback in <path>)``, exit 1, with the
traceback in a log file: in the command's output folder when it has one, else the user's
cache folder (``platformdirs`` when installed, else ``$XDG_CACHE_HOME`` or ``~/.cache``,
then ``stretchcap/``). SIGINT and SIGTERM end in exit 130 and 143 (``docs/exit-codes.md``).
"""

from __future__ import annotations

import os
import sys
from typing import TYPE_CHECKING

from stretchcap.errors import StretchcapError

if TYPE_CHECKING:
    from pathlib import Path

__all__ = ["is_user_error", "user_error_line", "internal_error_line", "log_folder"]

_USER_ERRORS: tuple[type[BaseException], ...] = (
    StretchcapError,
    OSError,
    MemoryError,
    UnicodeDecodeError,
    RecursionError,
)
_DECODE_ERRORS = {"tomllib": "TOMLDecodeError", "json": "JSONDecodeError"}
"""The parsers' errors by module: a command that never imported the module cannot meet its
error, so the check looks them up in ``sys.modules`` (no import on a command's start)."""


def _decode_error(exc: BaseException) -> str | None:
    """The name of the parser (``tomllib``, ``json``) whose decoding error ``exc`` is."""
    for module, name in _DECODE_ERRORS.items():
        loaded = sys.modules.get(module)
        if loaded is not None and isinstance(exc, getattr(loaded, name)):
            return module
    return None


def is_user_error(exc: BaseException) -> bool:
    """Whether ``exc`` is the input's fault (or the machine's): a one-line error, exit 2.
    Those are :class:`~stretchcap.errors.StretchcapError`, ``OSError``, ``MemoryError``,
    ``UnicodeDecodeError``, ``RecursionError`` and TOML's and JSON's decoding errors."""
    return isinstance(exc, _USER_ERRORS) or _decode_error(exc) is not None


_MAX_MESSAGE = 300  # characters of an exception's message on the error line


def _one_line(text: str) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= _MAX_MESSAGE else line[: _MAX_MESSAGE - 1] + "…"


def user_error_line(exc: BaseException) -> str:
    """The one line for an exception that :func:`is_user_error`."""
    if isinstance(exc, MemoryError):
        return "stretchcap: error: out of memory (a smaller grid, fewer draws or workers?)"
    if isinstance(exc, RecursionError):
        return "stretchcap: error: input nested too deep to read"
    if isinstance(exc, UnicodeDecodeError):
        return f"stretchcap: error: a file is not valid {exc.encoding} text ({exc.reason})"
    parser = _decode_error(exc)
    if parser is not None:
        kind = "TOML" if parser == "tomllib" else "JSON"
        return f"stretchcap: error: not valid {kind}: {_one_line(str(exc))}"
    return f"stretchcap: error: {_one_line(str(exc)) or type(exc).__name__}"


def log_folder(out: str | os.PathLike | None) -> Path:
    """Where the traceback of an internal error goes: ``out`` when the command has one and
    it exists, else the user's cache folder for stretchcap."""
    from pathlib import Path  # here: pathlib is not on the light commands' path

    if out is not None and Path(out).is_dir():
        return Path(out)
    try:
        import platformdirs

        return Path(platformdirs.user_cache_dir("stretchcap"))
    except ImportError:
        base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        return Path(base) / "stretchcap"


def internal_error_line(exc: BaseException, out: str | os.PathLike | None = None) -> str:
    """Write the traceback of an unexpected exception to a log file; return the one line
    that names it (the line says so when even the log cannot be written)."""
    import time
    import traceback  # here: only a failing command pays for it

    text = "".join(traceback.format_exception(exc))
    where: str
    try:
        folder = log_folder(out)
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"stretchcap-error-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
        path.write_text(text, encoding="utf-8")
        where = f"traceback in {path}"
    except OSError as log_exc:
        where = f"traceback not written: {log_exc}"
    return f"stretchcap: internal error: {type(exc).__name__}: {_one_line(str(exc))} ({where})"
