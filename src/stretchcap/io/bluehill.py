"""Instron Bluehill raw-data CSV (``Specimen_RawData_*.csv``), Bluehill 2/3 and Universal.

A file is an optional *results block* (``name,value[,unit]`` lines), a header row of column
names (in the language of the Bluehill installation), an optional unit row (``(s),(mm),(N)``)
and the data. Delimiter ``,`` or ``;``, decimal point or comma, quoted or bare numbers with
thousands separators, and the encodings utf-8, utf-8-sig, cp1250, latin-1 and GBK are
detected.

Columns are renamed to the glossary, whose names carry the SI unit the values are given in,
by the one vocabulary of tensile logs that every tensile reader shares
(:mod:`stretchcap.io.tensile_vocabulary`: ``time_s``, ``extension_m``, ``load_n``,
``strain``, ``stress_pa``, ``cycle`` and ``position_m``). The crosshead's absolute position
(``Position``, ``Traversenposition absolut``) is ``position_m``, never the extension: a log
whose only length column is the position is refused with the ``[formats.NAME]`` keys that
read it (``extension_from_position = true``).

Units come from the unit row, else from the column name (``Extension (mm)``, ``Load [kN]``,
``Time [ms]``), else from ``units=``, else Bluehill's defaults. A strain in % becomes a
fraction. A second column with the same meaning gets ``_2``; columns
that match no entry keep their (lower-cased) name and their values unconverted. Signs are
kept as written (a compression test's "compressive strain" stays positive in compression).

A log of :data:`stretchcap.paper.READER_MAP_BYTES` or more is mapped read-only and its rows
parsed in place (``docs/performance.md``, Readers).
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from stretchcap import paper
from stretchcap.errors import InputFileError, StretchcapWarning
from stretchcap.io._common import (
    SNIFF_BYTES,
    Buffer,
    Source,
    check_columns,
    check_times,
    decode,
    detect_encoding,
    file_bytes,
    head_is_cut,
    masked_report,
    numeric_body,
    si_factor,
    to_number,
)
from stretchcap.io.tensile_vocabulary import (
    HEAD_LINES,
    KIND,
    VENDOR_MARKS,
    VOCABULARY,
    cells,
    column_map,
    decimal_mark,
    delimiter,
    is_units_row,
    meaning,
    position_only,
    unit_in_name,
    unit_of_cell,
    vendor_of,
)

__all__ = ["read_bluehill", "parse_bluehill", "sniff_bluehill", "GLOSSARY", "DEFAULT_UNITS"]

GLOSSARY = VOCABULARY
"""Glossary name → the words of a column name holding it: the one vocabulary of tensile logs
(:data:`stretchcap.io.tensile_vocabulary.VOCABULARY`), shared with every tensile reader."""
#: Units assumed where a file has no unit row and the caller gives none (Bluehill's defaults).
DEFAULT_UNITS = {
    "time_s": "s",
    "extension_m": "mm",
    "load_n": "N",
    "strain": "%",
    "stress_pa": "MPa",
    "cycle": "",
    "position_m": "mm",
}
_HEAD_LINES = HEAD_LINES


def read_bluehill(
    path: Source, units: Mapping[str, str] | None = None, encoding: str | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a Bluehill raw-data CSV file.

    Parameters
    ----------
    path : path-like
        The ``Specimen_RawData_*.csv`` file.
    units : mapping, optional
        Units of the columns, by glossary or file column name (``{"extension_m": "in"}``),
        used where the file has no unit row. Without either, Bluehill's defaults
        (:data:`DEFAULT_UNITS`) are assumed and a warning says so.
    encoding : str, optional
        The text encoding; detected when not given.

    Returns
    -------
    data : pandas.DataFrame
        One row per sample, glossary columns in SI (see the module docstring).
    metadata : dict
        ``results`` (the results block, numbers as floats, IDs such as ``"009"`` as text,
        a name without value as None), ``result_units``, ``columns`` (glossary → file
        name), ``units`` (glossary → unit as written or assumed), ``encoding``,
        ``delimiter``, ``decimal``, ``header_line`` (1-based), ``duplicate_times``.

    Raises
    ------
    InputFileError
        Empty or binary files, no header, a non-numeric cell, a unit that does not fit its
        column, a time that goes back, no time or extension column: the file, line and cause.
    """
    return parse_bluehill(path, units=units, encoding=encoding)


def parse_bluehill(
    source: Source, units: Mapping[str, str] | None = None, encoding: str | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Parse Bluehill raw data from a path, an open (binary or text) file or the text itself.

    See :func:`read_bluehill` for parameters and returns.
    """
    with file_bytes(source) as (data, name):  # a long log is mapped, not read
        if _BLANK.fullmatch(data):
            raise InputFileError(name, "empty file")
        enc = encoding or detect_encoding(data[: SNIFF_BYTES + 1])
        raw_lines = _head_lines(data)
        head, _ = decode(b"\n".join(raw_lines), name, enc)
        lines = head.split("\n")
        sep = delimiter(lines[:60])
        rows = [cells(line, sep) for line in lines]
        decimal = decimal_mark(lines, sep)
        thousands = _thousands(head, decimal)
        header = _header_row(rows, decimal, thousands, name)
        names = [c.strip() or f"column_{j + 1}" for j, c in enumerate(rows[header])]
        vendor = vendor_of(names)
        if vendor is not None:
            raise InputFileError(
                name,
                f"the header names {vendor} channels ({', '.join(c for c in names if c)}): "
                f"not a Bluehill log; read it with the {VENDOR_MARKS[vendor][0]} format",
                header + 1,
            )
        while names and names[-1].startswith("column_") and not rows[header][-1].strip():
            names.pop()
        has_units = header + 1 < len(rows) and is_units_row(rows[header + 1], bare=False)
        first = header + (2 if has_units else 1)
        df = _body(data, name, first, sum(len(raw) + 1 for raw in raw_lines[:first]), names,
                   enc, sep, decimal, thousands)  # fmt: skip
    mapping = column_map(names)
    df = df.rename(columns=mapping)
    file_units = (
        [unit_of_cell(c) for c in rows[header + 1]] + [""] * len(names) if has_units else None
    )
    written = _units(names, mapping, file_units, units, name, header + 2)
    for col, unit in written.items():
        if col in KIND:
            factor = si_factor(KIND[col], unit, col, name, header + 2)
            if factor != 1.0 or df[col].dtype.kind != "f":  # × 1.0 of floats: the same values
                df[col] = df[col] * factor
    _require_time_and_extension(df, names, mapping, name, header + 1)
    time = df["time_s"].to_numpy()
    check_times(time, name, first + 1, allow_duplicates=True)
    counts = _mask_extension(df)
    counts["truncated"] = df.attrs.get("truncated", 0)
    masked, notes = masked_report(name, counts)
    results, result_units = _results(rows[:header], decimal, thousands)
    metadata = {
        "source": name,
        "masked": masked,
        "notes": notes,
        "results": results,
        "result_units": result_units,
        "columns": {v: k for k, v in mapping.items()},
        "units": written,
        "encoding": enc,
        "delimiter": sep,
        "decimal": decimal,
        "thousands": thousands,
        "header_line": header + 1,
        "duplicate_times": int(np.count_nonzero(np.diff(time) == 0)),
    }
    return df, metadata


def _require_time_and_extension(
    df: pd.DataFrame, names: list[str], mapping: dict[str, str], name: str, line: int
) -> None:
    """Refuse a log without a time or an extension column, naming what it holds (and, for
    a crosshead position alone, the description that would read it)."""
    for needed in ("time_s", "extension_m"):
        if needed not in df:
            found = f"columns: {', '.join(names)}"
            if needed == "extension_m" and "position_m" in df:
                found += f"; {position_only(_file_name(mapping, 'position_m'))}"
            raise InputFileError(name, f"no {needed.split('_')[0]} column ({found})", line)


def sniff_bluehill(head: bytes) -> bool:
    """Whether a file whose first bytes are ``head`` may be a Bluehill log: its first 300
    lines (where :func:`parse_bluehill` looks for the header) name a time and an extension
    column (a word of :data:`GLOSSARY` each, in the encoding detected) and hold no NUL byte.

    False only for a file :func:`parse_bluehill` refuses when it detects the encoding itself:
    the header it needs is a row of those lines whose cells hold those words. True where the
    head ends before the 300th line and the words are not in it (the file may name them
    further on).

    Parameters
    ----------
    head : bytes
        The file's first bytes (:func:`stretchcap.io.formats.file_head`).
    """
    lines = head.split(b"\n", _HEAD_LINES)
    block = b"\n".join(lines[:_HEAD_LINES])
    if b"\x00" in block:
        return False  # decoded, the header search refuses a NUL as binary content
    text = block.decode(detect_encoding(head), errors="replace").lower()
    if all(any(w in text for w in GLOSSARY[c]) for c in ("time_s", "extension_m")):
        return True
    return len(lines) <= _HEAD_LINES and head_is_cut(head)


_BLANK = re.compile(rb"\s*")  # what bytes.strip() removes


def _head_lines(data: Buffer) -> list[bytes]:
    """The first :data:`HEAD_LINES` lines of ``data`` (split at ``\\n``), found without
    copying the rest of a long (or mapped) file."""
    end = -1
    for _ in range(_HEAD_LINES):
        end = data.find(b"\n", end + 1)
        if end < 0:
            return bytes(data[:]).split(b"\n")
    return bytes(data[:end]).split(b"\n")


def _body(
    data: Buffer, name: str, first: int, start: int, names: list[str], encoding: str,
    sep: str, decimal: str, thousands: str | None,
) -> pd.DataFrame:  # fmt: skip
    """The rows from line ``first`` + 1 on (byte ``start``): :func:`numeric_body`.

    With a thousands mark, the rows are parsed without it first (pandas' parser takes about
    a tenth longer with one), and again with it only when that fails: a cell holding the
    mark is never a number to the parser without it, so the table is the same either way.
    """
    kwargs: dict[str, Any] = {"first_line": first + 1, "names": names, "encoding": encoding,
                              "start": start, "sep": sep, "decimal": decimal,
                              "quotechar": '"', "index_col": False}  # fmt: skip
    if thousands is not None:
        try:
            return numeric_body(data, name, **kwargs)
        except InputFileError:
            pass  # a cell with the mark (or a bad one, which the parse below names)
    return numeric_body(data, name, thousands=thousands, **kwargs)


def _file_name(mapping: dict[str, str], glossary: str) -> str:
    """The file's name of the column that became ``glossary``."""
    return next(k for k, v in mapping.items() if v == glossary)


def _mask_extension(df: pd.DataFrame) -> dict[str, int]:
    """Mask (NaN) extension samples outside any test's range (absolute value above
    :data:`stretchcap.paper.MAX_EXTENSION`) or whose jump the crosshead could not make
    (:func:`stretchcap.measurement.impossible_extension_steps`); their counts."""
    from stretchcap.measurement import impossible_extension_steps

    column = df["extension_m"]
    x = column.to_numpy(dtype=float)
    missing = np.isnan(x)
    outside = np.abs(x) > paper.MAX_EXTENSION  # an infinity too, never a NaN
    spike = impossible_extension_steps(
        np.where(outside, np.nan, x) if outside.any() else x, df["time_s"].to_numpy(dtype=float)
    )
    if outside.any() or spike.any() or column.dtype.kind != "f":
        df["extension_m"] = np.where(outside | spike, np.nan, x)
    return {
        "impossible": int(outside.sum()),
        "spike": int(spike.sum()),
        "missing": int(missing.sum()),
    }


def _thousands(head: str, decimal: str) -> str | None:
    if decimal == ".":
        return ","
    return "." if re.search(r"\d\.\d{3},\d", head) else None


def _is_numeric_row(fields: list[str], decimal: str, thousands: str | None) -> bool:
    cells = [f for f in fields if f.strip()]
    return len(cells) >= 2 and all(to_number(f, decimal, thousands) is not None for f in cells)


def _header_row(rows: list[list[str]], decimal: str, thousands: str | None, name: str) -> int:
    """Index of the column-name row: non-numeric names followed by units or numbers; of
    such rows the first that names a time and an extension column (Bluehill Universal
    writes a results table, names, units and values, above the raw data), else the first."""
    found = []
    for i in range(len(rows) - 1):
        filled = [f for f in rows[i] if f.strip()]
        if len(filled) < 2 or any(to_number(f, decimal, thousands) is not None for f in filled):
            continue
        if is_units_row(rows[i + 1], bare=False) or _is_numeric_row(
            rows[i + 1], decimal, thousands
        ):
            check_columns(len(rows[i]), name, i + 1)  # a header too wide is refused unread
            if {"time_s", "extension_m"} <= {meaning(f) for f in filled}:
                return i
            found.append(i)
    if found:
        return found[0]
    raise InputFileError(
        name,
        "no header row of column names followed by units or data; a header naming a time "
        "and an extension column is what a Bluehill log needs (or describe the file in a "
        "[formats.NAME] table and set the sample's tensile_format)",
    )


def _units(
    names: list[str],
    mapping: dict[str, str],
    file_units: list[str] | None,
    given: Mapping[str, str] | None,
    name: str,
    unit_line: int,
) -> dict[str, str]:
    """Unit of each column: the unit row, else the column name's, else ``given``, else the
    default (with a warning)."""
    given = dict(given or {})
    out: dict[str, str] = {}
    assumed = []
    for j, col in enumerate(names):
        target = mapping[col]
        option = given.get(target, given.get(col))
        if file_units is not None:
            unit = file_units[j]
            if option is not None and option.strip().lower() != unit.strip().lower():
                raise InputFileError(
                    name,
                    f"{target}: the unit row says {unit!r}, units= says {option!r}",
                    unit_line,
                )
        elif (stated := unit_in_name(col)) is not None:
            unit = stated
        elif option is not None:
            unit = option
        else:
            unit = DEFAULT_UNITS.get(target, "")
            if target in KIND:
                assumed.append(f"{target} [{unit}]")
        out[target] = unit
    if assumed:
        warnings.warn(
            f"{name}: no unit row and no units= given; assuming Bluehill defaults "
            + ", ".join(assumed),
            category=StretchcapWarning,
            stacklevel=3,
        )
    return out


def _results(
    rows: list[list[str]], decimal: str, thousands: str | None
) -> tuple[dict[str, Any], dict[str, str]]:
    """The results block: name → number (or text, or None), name → unit."""
    values: dict[str, Any] = {}
    units: dict[str, str] = {}
    for fields in rows:
        if not fields or not fields[0].strip():
            continue
        key = fields[0].strip()
        if len(fields) == 1:
            values[key] = None
            continue
        text = fields[1].strip()
        number = None if re.match(r"^0\d", text) else to_number(text, decimal, thousands)
        values[key] = text if number is None else number
        if len(fields) > 2 and fields[2].strip():
            units[key] = fields[2].strip()
    return values, units
