"""Folders written atomically: a result folder is either complete on disk or absent.

The analysis and the virtual lab both build their output in a temporary sibling folder and
move it into place only when everything is written; an existing folder is replaced only
when asked, and stays in place until its replacement is complete.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from stretchcap.errors import StretchcapError

__all__ = ["atomic_folder"]


@contextmanager
def atomic_folder(out: str | os.PathLike, *, replace: bool = False) -> Iterator[Path]:
    """Yield a temporary folder beside ``out``; on success it becomes ``out``.

    Parameters
    ----------
    out : path
        The folder to create. An empty folder is taken over.
    replace : bool
        Replace an existing non-empty ``out`` (the old folder is removed only once the new
        one is in place). Without it an existing non-empty ``out`` is an error, raised
        after the work is done, so nothing in ``out`` is touched.

    Raises
    ------
    StretchcapError
        ``out`` exists, is not empty and ``replace`` is False.
    """
    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        yield tmp
        tmp.chmod(0o755)
        if out.is_dir() and not any(out.iterdir()):
            os.replace(tmp, out)
        elif out.exists():
            if not replace:
                raise StretchcapError(f"{out}: exists; use --force to replace it")
            old = out.with_name(f".{out.name}.old")
            if old.exists():
                shutil.rmtree(old)
            out.rename(old)
            tmp.rename(out)
            shutil.rmtree(old)
        else:
            tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
