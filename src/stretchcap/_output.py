"""Writing results: files written atomically, and values made ready for JSON and for text.

Not public API; the modules that write (``cli``, ``analysis``, ``export``, ``imaging``'s
command) share these so that a result is either complete on disk or absent. The text of a
number that may be missing (:func:`number_text`) and of a fitted curve (:func:`fit_text`)
are here, below every layer, because a result's own table (a notebook's view) shows them
as the report and the command line do.
"""

from __future__ import annotations

import errno
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd


def _umask() -> int:
    """The process's umask (read by setting it and putting it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


class OutputWriteError(OSError):
    """A file that could not be written: an ``OSError`` (its ``errno`` kept) whose message
    names the file as the user gave it and why, never a temporary file's name."""

    def __str__(self) -> str:
        return str(self.strerror)


def _missing_folder(folder: str) -> str | None:
    """The first folder on the way to ``folder`` (as written) that does not exist, or None."""
    parts = folder.split(os.sep)
    for i in range(1, len(parts) + 1):
        head = os.sep.join(parts[:i])
        if head and not os.path.isdir(head):
            return head
    return None


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename:
    the file is either its old self or complete, never half-written.

    Raises
    ------
    OutputWriteError
        The folder does not exist (naming the first missing one), or the file cannot be
        written (the system's reason); nothing is left behind.
    """
    import tempfile  # here: the light commands that never write do not pay for it

    folder, name = os.path.split(os.fspath(path))
    if folder and not os.path.isdir(folder):
        missing = _missing_folder(folder) or folder
        raise OutputWriteError(
            errno.ENOENT, f"cannot write {os.fspath(path)}: folder {missing} does not exist"
        )
    # the folder as the system resolves it ('a/link/..' is not 'a'): the temporary file and
    # the rename then stay in the one folder
    where = os.path.realpath(folder or ".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{name}-", suffix=".tmp", dir=where)
    except OSError as exc:
        raise _write_error(path, exc) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a plain file follows the umask
        os.replace(tmp, os.path.join(where, name))
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _write_error(path, exc) from None
        raise


def _write_error(path: str | os.PathLike[str], exc: OSError) -> OutputWriteError:
    return OutputWriteError(exc.errno, f"cannot write {os.fspath(path)}: {exc.strerror or exc}")


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically (:func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode("utf-8"))


JSON_DIGITS = 12
"""Significant digits of a float in the JSON we write (ours): past them a float's repr
shows the arithmetic's noise (``0.050000000000000044``), not a measured digit; 12 keep
every result far below its own uncertainty and read back as the same number."""


def json_float(value: float) -> float:
    """``value`` rounded to :data:`JSON_DIGITS` significant digits (its repr is then short)."""
    return float(f"{value:.{JSON_DIGITS}g}")


def jsonable(obj: Any) -> Any:
    """Nested dicts, lists, arrays and NumPy scalars as plain JSON values; NaN/inf → None;
    floats rounded to :data:`JSON_DIGITS` significant digits (:func:`json_float`)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray) and obj.ndim == 1 and obj.dtype.kind == "f":
        # a column of readings: one pass, no recursion per number
        return [json_float(v) if math.isfinite(v) else None for v in obj.tolist()]
    if isinstance(obj, np.ndarray):
        obj = obj.tolist()
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float):
        return json_float(obj) if math.isfinite(obj) else None
    return obj


def number_text(value: Any, fmt: str = "{:.3g}") -> str:
    """``value`` formatted with ``fmt``; '—' for None, text or a non-finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return "—"
    return fmt.format(v) if math.isfinite(v) else "—"


def fit_text(fit: Mapping[str, Any] | None, with_stderr: bool = True) -> str:
    """A fitted ν(ε) curve (its dict) as 'a ± sa + (b ± sb) ε' (ε a fraction); '—' if none."""
    if not fit or not fit.get("coefficients"):
        return "—"
    coefs = list(fit["coefficients"])
    errs = list(fit.get("stderr") or []) if with_stderr else []
    errs += [None] * (len(coefs) - len(errs))
    terms = []
    for k, (c, s) in enumerate(zip(coefs, errs, strict=False)):
        text = number_text(c, "{:.3f}") + ("" if s is None else " ± " + number_text(s, "{:.3f}"))
        terms.append(text if k == 0 else f"({text}) ε" + ("" if k == 1 else f"^{k}"))
    return " + ".join(terms)


def safe_file_name(name: str, max_length: int = 100) -> str:
    """``name`` as one file-name component: ASCII letters, digits and ``._-#+()`` kept, any
    other character (a separator, a control character, a space, non-ASCII) ``_``; no
    leading dot, at most ``max_length`` characters, never empty."""
    import re

    out = re.sub(r"[^A-Za-z0-9._\-#+()]", "_", name)[:max_length].lstrip(".")
    return out or "_"


def safe_file_names(ids: Iterable[str]) -> dict[str, str]:
    """Id → its file stem: :func:`safe_file_name`, made unique (``~2``, …) where two ids give
    the same name (case-insensitively, for such file systems). The ids are taken in sorted
    order, so every caller (a sample's page, its figures) gets the same stem for an id."""
    stems: dict[str, str] = {}
    taken: set[str] = set()
    for sid in sorted(set(ids)):
        stem, k = safe_file_name(sid), 1
        while stem.lower() in taken:
            k += 1
            stem = f"{safe_file_name(sid)}~{k}"
        taken.add(stem.lower())
        stems[sid] = stem
    return stems


def html_table(title: str, frame: pd.DataFrame, lines: Sequence[str] = ()) -> str:
    """A notebook's view of a result: an escaped title, a few lines, the table as HTML.

    ``frame`` is a :class:`pandas.DataFrame`; every string is escaped (names are data).
    """
    import html

    head = f"<p><strong>{html.escape(title)}</strong></p>"
    body = "".join(f"<p>{html.escape(line)}</p>" for line in lines)
    return head + body + frame.to_html(float_format=lambda v: f"{v:.6g}", escape=True)


def progress_adapter(progress: Any, event: str) -> Any:
    """The callback of a long run's ``progress=...``: None (report nothing) or a callable
    taking one ``event``.

    Raises
    ------
    StretchcapError
        ``progress`` is neither None nor callable (a bool included: the old flag is gone).
    """
    from stretchcap.errors import StretchcapError

    if progress is None or callable(progress):
        return progress
    raise StretchcapError(f"progress = {progress!r}: expected a callable taking a {event}, or None")
