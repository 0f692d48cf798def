"""The per-sample cache of an output folder: plain data only, checked before it is used.

Each sample's result is stored as two files in ``OUT/cache/``, named by the key of its
inputs (:func:`stretchcap.pipeline.runner.hash_inputs`):

- ``<key>.json``: the scalars (offsets, largest strain, the fit range's onset), notes, error, the record layout
  (:data:`~stretchcap.pipeline.results.RECORD_VERSION`), the stretchcap version, the key
  itself, the column names of each table and the SHA-256 of the ``.npz`` file;
- ``<key>.npz``: the tables' columns as plain numeric or fixed-width string arrays, read
  with ``allow_pickle=False``;
- ``<key>.<name>.png``: the report's per-sample figures the worker drew
  (:mod:`stretchcap.report.samples`), each with its SHA-256 in the JSON, so that a sample
  served from the cache is never drawn again; each is read as a regular file without
  following a symbolic link and must start with the PNG signature
  (:func:`~stretchcap.pipeline.figure_cache.read_figure_file`).

An entry is written where its sample ran (:func:`write_entry`: a pool's or a Dask cluster's
worker, into the run's staging folder, which becomes ``OUT/`` with the rest of the output);
an entry reused from the earlier run is written there by the client from the bytes it
checked (:func:`load_entry`, :func:`write_files`).

Nothing here unpickles or evaluates anything: an entry is used only when

- its files are regular files, opened with ``O_NOFOLLOW | O_NONBLOCK`` (a symbolic link, a
  FIFO or a device in an entry's place is never followed, waited on or read) and no larger
  than :data:`~stretchcap.paper.MAX_CACHE_RECORD_BYTES` (the JSON) and
  :data:`~stretchcap.paper.MAX_CACHE_DATA_BYTES` (the ``.npz``, whose arrays' declared
  sizes are checked against it too before it is read);
- its JSON parses, carries ``record_sha256`` (the SHA-256 of its canonical bytes without
  that key: :func:`record_sha256`), names the same key, stretchcap version and record
  layout, and the SHA-256 of its ``.npz`` matches;
- its scalars agree with the digested arrays they summarise: the largest strain is
  recomputed from the capacitance table's strain, and each scalar (the offset, its
  uncertainty, the fit range's onset) equals the copy stored in the ``.npz``;

otherwise the sample is recomputed with a note saying so
(``cache entry <key> unreadable: recomputed (<why>)``). A ``.pkl`` entry (the cache of
earlier versions) is never read: its sample is recomputed with that note. The threat
model is in ``docs/results.md``: the cache is no security boundary against someone who can
write ``OUT/``, but no accident and no hand edit changes a result silently.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import uuid
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from stretchcap import __version__, paper
from stretchcap._files import open_regular
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.pipeline.figure_cache import (
    FigureFiles,
    UntrustedFile,
    figure_digests,
    read_figure_file,
)
from stretchcap.pipeline.results import RECORD_VERSION, SampleResult

__all__ = [
    "CACHE_FORMAT",
    "entry_figures",
    "entry_files",
    "load_entry",
    "read_entry",
    "StoredTables",
    "read_tables",
    "record_sha256",
    "store_entry",
    "write_cache",
    "write_entry",
    "write_files",
]

CACHE_FORMAT = "stretchcap-cache-3"
"""The ``format`` field of every entry's JSON; an entry with another one is foreign (2: the
per-sample figures beside it; 3: ``record_sha256`` and the scalars' copies in the ``.npz``)."""

_TABLES = ("frames", "capacitance")
_SCALARS = ("offset_s", "offset_std_s", "max_strain", "rc_onset_strain")


class _Unusable(Exception):
    """An entry that exists but cannot be used (the message says why)."""


def _npz_bytes(result: SampleResult) -> tuple[bytes, dict[str, list[str] | None]]:
    """The tables' columns as one ``.npz`` (no object arrays) and their column orders."""
    arrays: dict[str, np.ndarray] = {}
    columns: dict[str, list[str] | None] = {}
    for name in _TABLES:
        table: pd.DataFrame | None = getattr(result, name)
        if table is None:
            columns[name] = None
            continue
        columns[name] = [str(c) for c in table.columns]
        for i, column in enumerate(table.columns):
            values = table[column].to_numpy()
            if values.dtype.kind not in "biuf":
                values = values.astype(str)  # fixed-width unicode: loadable without pickle
            arrays[f"{name}.{i}"] = values
    for k in _SCALARS:  # the scalars' digested copies (cross-checked as the entry is read)
        arrays[f"scalars.{k}"] = np.asarray(getattr(result, k), dtype=float)
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # type: ignore[arg-type]
    return buf.getvalue(), columns


def _entry_record(result: SampleResult, key: str, npz: bytes, columns: dict[str, Any]) -> dict:
    return {
        "format": CACHE_FORMAT,
        "key": key,
        "stretchcap_version": __version__,
        "record_version": RECORD_VERSION,
        "npz_sha256": hashlib.sha256(npz).hexdigest(),
        "id": result.id,
        "design": result.design,
        "view": result.view,
        "scalars": {k: _finite_or_none(getattr(result, k)) for k in _SCALARS},
        "notes": list(result.notes),
        "suspect": list(result.suspect),
        "error": result.error,
        "cycles": result.cycles,
        "columns": columns,
        "figures": figure_digests(result.figures),
        "drawn": bool(result.drawn),
    }


def record_sha256(record: Mapping[str, Any]) -> str:
    """The SHA-256 of a cache record's canonical bytes without its ``record_sha256`` key:
    JSON with sorted keys, no spaces, ASCII only (a float is written as Python writes it,
    which reads back as the same float, so a record read back hashes as it was written)."""
    body = {k: v for k, v in record.items() if k != "record_sha256"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=True)  # fmt: skip
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def _read_capped(path: Path, limit: int) -> bytes:
    """The bytes of an entry's file: a regular file (no symbolic link followed, no FIFO or
    device waited on or read) of at most ``limit`` bytes, read through the readers' one
    :func:`~stretchcap._files.open_regular`."""
    try:
        with open_regular(path, limit, follow_links=False) as f:
            return f.read()
    except InputFileError as exc:
        raise _Unusable(f"{path.name}: {exc.reason}") from None
    except OSError as exc:
        raise _Unusable(f"{path.name}: {exc.strerror or exc}") from None


def _check_zip_sizes(npz: bytes, limit: int) -> None:
    """Refuse an ``.npz`` whose arrays declare more than ``limit`` bytes in all."""
    try:
        with zipfile.ZipFile(io.BytesIO(npz)) as z:
            total = sum(i.file_size for i in z.infolist())
    except (zipfile.BadZipFile, ValueError) as exc:
        raise _Unusable(f"its data file is not an npz ({exc})") from None
    if total > limit:
        raise _Unusable(f"its data file declares {total} bytes uncompressed (limit {limit})")


def _same(a: float, b: float) -> bool:
    return (np.isnan(a) and np.isnan(b)) or a == b


def _cross_check(result: SampleResult, copies: Mapping[str, float]) -> None:
    """The record's scalars against the digested arrays: the largest strain recomputed
    from the capacitance table, every scalar against its copy in the ``.npz``."""
    for k in _SCALARS:
        if k not in copies or not _same(getattr(result, k), copies[k]):
            raise _Unusable(f"its {k} does not match its data file")
    table = result.capacitance
    if table is not None and "strain" in table and len(table):
        strain = table["strain"].to_numpy(float)
        largest = float(np.max(strain)) if np.isfinite(strain).any() else float("nan")
        if not _same(result.max_strain, largest):
            raise _Unusable("its max_strain is not the largest strain of its readings")


def _finite_or_none(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


def entry_files(result: SampleResult, key: str) -> dict[str, bytes]:
    """The files of ``result``'s entry under ``key``: file name → bytes, the JSON last.
    Notes the cache itself added (a bad entry recomputed) are not stored."""
    npz, columns = _npz_bytes(result)
    record = _entry_record(result, key, npz, columns)
    record["notes"] = [n for n in record["notes"] if not n.startswith("cache entry ")]
    record["record_sha256"] = record_sha256(record)
    return _entry_layout(key, npz, result.figures, json.dumps(record, indent=1).encode("utf-8"))


@dataclass(frozen=True)
class StoredTables:
    """Where a result's tables are once its entry is written: the entry's ``.npz``, by its
    key and SHA-256, and the tables' columns (what a worker sends back instead of the
    tables; :func:`read_tables` reads them where they are needed).

    Parameters
    ----------
    key : str
    npz_sha256 : str
    columns : dict
        Table name (``frames``, ``capacitance``) → its column names, or None (no table).
    """

    key: str
    npz_sha256: str
    columns: dict[str, list[str] | None]

    @classmethod
    def of(cls, key: str, files: Mapping[str, bytes], result: SampleResult) -> StoredTables:
        """The tables of ``result`` as its entry's ``files`` (:func:`entry_files`) hold them."""
        columns = {}
        for name in _TABLES:
            table = getattr(result, name)
            columns[name] = None if table is None else [str(c) for c in table.columns]
        return cls(key, hashlib.sha256(files[f"{key}.npz"]).hexdigest(), columns)


def store_entry(folder: Path, key: str, result: SampleResult) -> StoredTables:
    """Write ``result`` as the entry ``key`` in the existing ``folder`` (:func:`write_entry`)
    and say where its tables are."""
    files = entry_files(result, key)
    write_files(folder, files)
    return StoredTables.of(key, files, result)


def read_tables(
    folder: Path, stored: StoredTables
) -> tuple[pd.DataFrame | None, pd.DataFrame | None]:
    """The ``frames`` and ``capacitance`` tables of the entry ``stored`` in ``folder``, read
    (a regular file, no link followed, within the size limits) and checked against its
    SHA-256.

    Raises
    ------
    StretchcapError
        The file is not there, or not the one written: the process that wrote it does not
        share this folder's file system.
    """
    try:
        npz = _read_capped(folder / f"{stored.key}.npz", paper.MAX_CACHE_DATA_BYTES)
        if hashlib.sha256(npz).hexdigest() != stored.npz_sha256:
            raise _Unusable("it does not match the SHA-256 its worker sent")
        _check_zip_sizes(npz, paper.MAX_CACHE_DATA_BYTES)
    except _Unusable as exc:
        raise StretchcapError(
            f"{folder / stored.key}.npz, written by a worker, cannot be used here ({exc}): "
            "the workers must write into this process's output folder (a shared file system)"
        ) from None
    tables, _ = _tables(npz, stored.columns)
    return tables["frames"], tables["capacitance"]


def _entry_layout(
    key: str, npz: bytes, figures: Mapping[str, bytes], record: bytes
) -> dict[str, bytes]:
    """An entry's files by name: the ``.npz``, the per-sample PNGs, the JSON last."""
    files = {f"{key}.npz": npz}
    files.update({f"{key}.{name}.png": png for name, png in figures.items()})
    files[f"{key}.json"] = record
    return files


def entry_figures(folder: Path, key: str, result: SampleResult) -> FigureFiles:
    """``result``'s figures as the files of its entry ``key`` in ``folder`` (written there:
    :func:`write_entry`, :func:`write_files`): their paths and SHA-256, read on access."""
    return FigureFiles(
        {n: (folder / f"{key}.{n}.png", sha) for n, sha in figure_digests(result.figures).items()}
    )


def write_files(folder: Path, files: Mapping[str, bytes]) -> None:
    """Write an entry's files into ``folder``, which must exist (the run's staging folder:
    a worker whose run has ended finds it gone and writes nothing), the JSON last, each to
    a temporary name first and then renamed: an entry whose JSON is there is whole, and a
    sample run twice (a Dask worker lost and its task retried) writes it twice, whole."""
    for name, data in files.items():
        part = folder / f".{name}.{os.getpid()}.{uuid.uuid4().hex}.part"
        with open(part, "xb") as f:
            f.write(data)
        os.replace(part, folder / name)


def write_entry(folder: Path, key: str, result: SampleResult) -> None:
    """Write ``result`` as the entry ``key`` in the existing ``folder`` (where the sample
    ran: a pool's or a Dask cluster's worker writes into the run's staging folder)."""
    store_entry(folder, key, result)


def write_cache(folder: Path, hashes: Mapping[str, str], by_id: Mapping[str, SampleResult]) -> None:
    """Write each sample's result as ``folder/<key>.json`` and ``.npz`` (``folder`` is
    created)."""
    folder.mkdir()
    for sid, key in hashes.items():
        write_entry(folder, key, by_id[sid])


def _check_record(record: Any, key: str) -> None:
    if not isinstance(record, dict) or record.get("format") != CACHE_FORMAT:
        raise _Unusable("not a stretchcap cache entry")
    if record.get("key") != key:
        raise _Unusable("made for other inputs")
    if record.get("record_version") != RECORD_VERSION:
        raise _Unusable(f"record layout {record.get('record_version')!r}, not {RECORD_VERSION}")
    if record.get("stretchcap_version") != __version__:
        raise _Unusable(f"made by stretchcap {record.get('stretchcap_version')!r}")


def _tables(
    npz: bytes, columns: Mapping[str, Any]
) -> tuple[dict[str, pd.DataFrame | None], dict[str, float]]:
    out: dict[str, pd.DataFrame | None] = {}
    with np.load(io.BytesIO(npz), allow_pickle=False) as data:
        copies = {
            k: float(data[f"scalars.{k}"])
            for k in _SCALARS
            if f"scalars.{k}" in data and data[f"scalars.{k}"].shape == ()
        }
        for name in _TABLES:
            names = columns.get(name)
            if names is None:
                out[name] = None
                continue
            out[name] = pd.DataFrame({str(c): data[f"{name}.{i}"] for i, c in enumerate(names)})
    return out, copies


def _load(folder: Path, key: str) -> tuple[SampleResult, dict[str, bytes]]:
    """The entry's result and the bytes of its files, as read and checked."""
    raw = _read_capped(folder / f"{key}.json", paper.MAX_CACHE_RECORD_BYTES)
    record = json.loads(raw.decode("utf-8"))
    _check_record(record, key)
    if not isinstance(record.get("record_sha256"), str):
        raise _Unusable("no record_sha256")
    if record_sha256(record) != record["record_sha256"]:
        raise _Unusable("its record does not match its record_sha256 (edited?)")
    npz = _read_capped(folder / f"{key}.npz", paper.MAX_CACHE_DATA_BYTES)
    if hashlib.sha256(npz).hexdigest() != record.get("npz_sha256"):
        raise _Unusable("its data file does not match its SHA-256")
    _check_zip_sizes(npz, paper.MAX_CACHE_DATA_BYTES)
    tables, copies = _tables(npz, record.get("columns") or {})
    figures = {}
    for name, sha in (record.get("figures") or {}).items():
        if not str(name).isalnum():  # a name is a part of a file name, never a path
            raise _Unusable(f"figure name {name!r}")
        path = folder / f"{key}.{name}.png"
        try:  # a regular file (no link followed), its SHA-256 and the PNG signature
            figures[str(name)] = read_figure_file(path, sha)
        except OSError as exc:
            raise _Unusable(f"its figure {name}: {exc.strerror or exc}") from None
        except UntrustedFile as exc:
            raise _Unusable(f"its figure {name} {str(exc).removeprefix(path.name + ' ')}") from None
    scalars = record.get("scalars") or {}
    result = SampleResult(
        str(record["id"]),
        str(record["design"]),
        None if record.get("view") is None else str(record["view"]),
        frames=tables["frames"],
        capacitance=tables["capacitance"],
        notes=[str(n) for n in record.get("notes") or []],
        suspect=[str(n) for n in record.get("suspect") or []],
        cycles=record.get("cycles"),
        error=None if record.get("error") is None else str(record["error"]),
        figures=figures,
        drawn=record.get("drawn") is True,
    )
    for k in _SCALARS:
        v = scalars.get(k)
        setattr(result, k, float("nan") if v is None else float(v))
    _cross_check(result, copies)
    return result, _entry_layout(key, npz, figures, raw)


def load_entry(
    folder: Path, key: str
) -> tuple[tuple[SampleResult, dict[str, bytes]] | None, str | None]:
    """The cached result of ``key`` in ``folder`` with the bytes of its files (as checked:
    :func:`write_files` puts them in the next run's cache unread again), or None and, where
    an entry exists but cannot be used, the note to add to the recomputed sample."""
    present = [p for p in (folder / f"{key}.json", folder / f"{key}.npz") if p.exists()]
    if (folder / f"{key}.pkl").exists():
        return None, f"cache entry {key[:12]}… unreadable: recomputed (a pickle, never read)"
    if not present:
        return None, None
    try:
        return _load(folder, key), None
    except Exception as exc:  # any fault of a cache entry means: recompute
        why = str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__
        return None, f"cache entry {key[:12]}… unreadable: recomputed ({why})"


def read_entry(folder: Path, key: str) -> tuple[SampleResult | None, str | None]:
    """The cached result of ``key`` in ``folder``, or None and, where an entry exists but
    cannot be used, the note to add to the recomputed sample (:func:`load_entry`)."""
    entry, note = load_entry(folder, key)
    return (None if entry is None else entry[0]), note
