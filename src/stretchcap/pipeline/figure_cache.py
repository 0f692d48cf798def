"""The figure cache of an output folder: each figure is drawn again only when what it shows
changed (issue 13), and a file of the earlier run is reused only when it is the one that run
wrote.

``figures/.cache.json`` (:data:`FIGURE_CACHE_FORMAT`) maps a figure's name to
:func:`figure_keys` and, per file the figure wrote, its SHA-256 and size. An unchanged rerun
takes the earlier run's bytes instead of drawing (and never imports matplotlib), but only
through :func:`read_figure_file`: a regular file opened without following a symbolic link,
whose bytes hash to the recorded SHA-256 and start as a PNG or SVG file does. A results
folder received from someone else can therefore not slip a local file (a link to it) or
other bytes into the new report; such a figure is drawn again with a note. A ``.cache.json``
of earlier versions (no hashes) counts as no cache.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from stretchcap import __version__
from stretchcap._files import open_regular
from stretchcap._hashing import code_sha256, file_sha256
from stretchcap._output import jsonable
from stretchcap.errors import InputFileError

__all__ = [
    "FIGURE_CACHE",
    "FIGURE_CACHE_FORMAT",
    "FigureFiles",
    "PNG_SIGNATURE",
    "cached_figures",
    "cache_record",
    "figure_digests",
    "figure_keys",
    "read_figure_file",
    "reuse_figure",
    "UntrustedFile",
]

FIGURE_CACHE = ".cache.json"
"""In a figures folder: figure name → the key of the data it was drawn from and its files'
SHA-256."""

FIGURE_CACHE_FORMAT = "stretchcap-figures-2"
"""The ``format`` field of ``.cache.json`` (2: each file's SHA-256 and size; 1, a plain name →
key map without hashes, is never trusted)."""

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
"""The first eight bytes of every PNG file (PNG specification, section 5.2)."""

_SVG_START = re.compile(  # an XML declaration, comments and a doctype, then the svg element
    rb"\A(?:\xef\xbb\xbf)?\s*(?:<\?xml[^>]*\?>\s*)?(?:<!--.*?-->\s*|<!DOCTYPE[^>]*>\s*)*<svg[\s>]",
    re.S,
)
_WHY = {"a symbolic link (not followed)": "a symbolic link",
        "not a regular file (a FIFO, a device or a folder)": "not a regular file"}  # fmt: skip
"""What :func:`read_figure_file` says of the refusals of
:func:`~stretchcap._files.open_regular` (its words before that helper opened the file)."""


class UntrustedFile(ValueError):
    """A cached figure file that is not what the cache recorded (the message says why)."""


def figure_keys(
    names: Iterable[str],
    png_dpi: int,
    results: Mapping[str, Any],
    *tables: pd.DataFrame | None,
    titles: bool = True,
) -> dict[str, str]:
    """SHA-256 per figure name of what the figures are drawn from: the results, the tidy
    tables (values, columns and index), the stretchcap version, the PNG resolution and
    whether the titles are drawn."""
    h = hashlib.sha256(f"{__version__}\0{code_sha256()}\0{png_dpi}\0".encode())
    if not titles:
        h.update(b"no-titles\0")
    h.update(json.dumps(jsonable(results), sort_keys=True, default=str).encode())
    for table in tables:
        if table is None:
            h.update(b"\0none")
            continue
        h.update(json.dumps([str(c) for c in table.columns]).encode())
        h.update(pd.util.hash_pandas_object(table, index=True).to_numpy().tobytes())
    common = h.hexdigest()
    return {n: hashlib.sha256(f"{n}\0{common}".encode()).hexdigest() for n in names}


def read_figure_file(path: Path, sha256: Any, size: Any = None) -> bytes:
    """The bytes of a cached figure file, checked before anyone uses them.

    Raises
    ------
    OSError
        The file is missing or unreadable.
    UntrustedFile
        A symbolic link (not followed: :func:`~stretchcap._files.open_regular`), not a
        regular file, larger than :data:`stretchcap.paper.MAX_READ_BYTES`, another size or
        SHA-256 than recorded, or, by its suffix, not the start of a PNG
        (:data:`PNG_SIGNATURE`) or an SVG document, or an SVG with a script.
    """
    try:
        with open_regular(path, follow_links=False) as f:
            stated = os.fstat(f.fileno()).st_size
            if size is not None and stated != size:
                raise UntrustedFile(f"{path.name} has {stated} bytes, not {size}")
            data = f.read()
    except InputFileError as exc:  # a link, not a regular file, larger than any lab file
        raise UntrustedFile(f"{path.name} is {_WHY.get(exc.reason, exc.reason)}") from None
    if not isinstance(sha256, str) or hashlib.sha256(data).hexdigest() != sha256:
        raise UntrustedFile(f"{path.name} does not match its SHA-256")
    if path.suffix == ".png" and not data.startswith(PNG_SIGNATURE):
        raise UntrustedFile(f"{path.name} is not a PNG file")
    if path.suffix == ".svg" and (_SVG_START.match(data) is None or b"<script" in data.lower()):
        raise UntrustedFile(f"{path.name} is not a plain SVG document")
    return data


class FigureFiles(Mapping[str, bytes]):
    """A sample's per-sample figures as the files its worker wrote (``SampleResult.figures``
    on its way back from a worker): figure name → PNG bytes, read from the file on access
    and checked against its SHA-256 (:func:`read_figure_file`), so that only the paths and
    digests travel through a pool or a Dask scheduler, never the bytes.

    Parameters
    ----------
    files : mapping
        Figure name → (path, SHA-256 of its bytes).
    """

    def __init__(self, files: Mapping[str, tuple[str | os.PathLike[str], str]]) -> None:
        self.files = {str(n): (str(p), str(sha)) for n, (p, sha) in files.items()}

    def __getitem__(self, name: str) -> bytes:
        path, sha = self.files[name]
        return read_figure_file(Path(path), sha)

    def __iter__(self) -> Iterator[str]:
        return iter(self.files)

    def __len__(self) -> int:
        return len(self.files)

    def __repr__(self) -> str:
        return f"FigureFiles({sorted(self.files)})"

    def moved(self, old: Path, new: Path) -> None:
        """The files moved from the folder ``old`` to ``new`` (the staging folder's cache
        become the output's): the paths under ``old`` now point under ``new``."""
        for name, (path, sha) in list(self.files.items()):
            p = Path(path)
            if p.is_relative_to(old):
                self.files[name] = (str(new / p.relative_to(old)), sha)


def figure_digests(figures: Mapping[str, bytes]) -> dict[str, str]:
    """Figure name → SHA-256 of its bytes (those of :class:`FigureFiles` as recorded, not
    read again)."""
    if isinstance(figures, FigureFiles):
        return {n: sha for n, (_, sha) in figures.files.items()}
    return {n: hashlib.sha256(png).hexdigest() for n, png in figures.items()}


def _is_real_folder(folder: Path) -> bool:
    try:
        return stat.S_ISDIR(folder.lstat().st_mode)
    except OSError:
        return False


def cached_figures(folder: Path | None) -> dict[str, dict[str, Any]]:
    """The figure cache of an earlier figures folder: name → ``{"key", "files"}`` ({} when
    missing, unreadable, a symbolic link, or of an earlier format without hashes)."""
    if folder is None or not _is_real_folder(folder):
        return {}
    try:
        with open_regular(folder / FIGURE_CACHE, follow_links=False) as f:
            record = json.loads(f.read().decode("utf-8"))
    except (OSError, ValueError):  # ValueError: open_regular refused it (a link...) or no JSON
        return {}
    if not isinstance(record, dict) or record.get("format") != FIGURE_CACHE_FORMAT:
        return {}
    figures = record.get("figures")
    if not isinstance(figures, dict):
        return {}
    return {str(n): e for n, e in figures.items() if isinstance(e, dict)}


def reuse_figure(
    old: Path | None, entry: Any, key: str, out: Mapping[str, Path]
) -> tuple[bool, str | None]:
    """Write a figure's files from the earlier run ``old`` into ``out`` (file name → new
    path) when its cache ``entry`` has this ``key`` and every file checks
    (:func:`read_figure_file`); nothing is written unless all do.

    Returns
    -------
    (bool, str or None)
        Whether the figure was reused, and, when a file with the right key was refused,
        the note saying so.
    """
    if old is None or not isinstance(entry, dict) or entry.get("key") != key:
        return False, None
    files = entry.get("files")
    if not isinstance(files, dict) or set(files) != set(out):
        return False, None
    data = {}
    try:
        for name in out:
            meta = files[name] if isinstance(files[name], dict) else {}
            data[name] = read_figure_file(old / name, meta.get("sha256"), meta.get("size"))
    except FileNotFoundError:  # a file of the earlier run is gone: draw it again
        return False, None
    except (OSError, UntrustedFile) as exc:
        why = str(exc) if isinstance(exc, UntrustedFile) else f"{name}: {exc.strerror or exc}"
        return False, f"figure file {why}: not reused, drawn again"
    for name, path in out.items():
        path.write_bytes(data[name])
    return True, None


def cache_record(entries: Mapping[str, tuple[str, Iterable[Path]]]) -> str:
    """The text of ``.cache.json``: per figure name its key and, per file it wrote (read
    back now), the SHA-256 and size."""
    figures = {}
    for name, (key, paths) in entries.items():
        files = {}
        for p in paths:
            files[p.name] = {"sha256": file_sha256(p), "size": p.stat().st_size}
        figures[name] = {"key": key, "files": files}
    return json.dumps({"format": FIGURE_CACHE_FORMAT, "figures": figures}, indent=1)
