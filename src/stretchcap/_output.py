"""Writing results: files written atomically, and values made ready for JSON.

Not public API; the modules that write (``cli``, ``analysis``, ``export``, ``imaging``'s
command) share these so that a result is either complete on disk or absent.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np


def _umask() -> int:
    """The process's umask (read by setting it and putting it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename:
    the file is either its old self or complete, never half-written."""
    import tempfile  # here: the light commands that never write do not pay for it

    folder, name = os.path.split(os.fspath(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{name}-", suffix=".tmp", dir=folder or ".")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a plain file follows the umask
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically (:func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode("utf-8"))


def jsonable(obj: Any) -> Any:
    """Nested dicts, lists, arrays and NumPy scalars as plain JSON values; NaN/inf → None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        obj = obj.tolist()
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def safe_file_name(name: str, max_length: int = 100) -> str:
    """``name`` as one file-name component: ASCII letters, digits and ``._-#+()`` kept, any
    other character (a separator, a control character, a space, non-ASCII) ``_``; no
    leading dot, at most ``max_length`` characters, never empty."""
    import re

    out = re.sub(r"[^A-Za-z0-9._\-#+()]", "_", name)[:max_length].lstrip(".")
    return out or "_"


def html_table(title: str, frame: Any, lines: Sequence[str] = ()) -> str:
    """A notebook's view of a result: an escaped title, a few lines, the table as HTML.

    ``frame`` is a :class:`pandas.DataFrame`; every string is escaped (names are data).
    """
    import html

    head = f"<p><strong>{html.escape(title)}</strong></p>"
    body = "".join(f"<p>{html.escape(line)}</p>" for line in lines)
    return head + body + frame.to_html(float_format=lambda v: f"{v:.6g}", escape=True)


def progress_adapter(progress: Any, caller: str, event: str, verb: str) -> Any:
    """The callback for ``caller(progress=...)`` of the library's long runs; a bool is the
    old interface (deprecated, kept for one release): ``True`` prints ``<verb> <sample>`` on
    stderr per event, ``False`` and ``None`` report nothing.

    Raises
    ------
    StretchcapError
        ``progress`` is neither a bool, None nor callable.
    """
    import sys
    import warnings

    from stretchcap.errors import StretchcapError

    if progress is None or progress is False:
        return None
    if progress is True:
        warnings.warn(
            f"{caller}(progress=True) is deprecated: pass a callable taking a {event}; "
            "kept for one release",
            DeprecationWarning,
            stacklevel=4,
        )
        return lambda e: print(f"{verb} {e.sample_id}", file=sys.stderr, flush=True)
    if callable(progress):
        return progress
    raise StretchcapError(f"progress = {progress!r}: expected a callable taking a {event}, or None")
