"""How a tensile log is laid out, and the reader of a laid-out table.

A ``[formats.NAME]`` table of the manifest describes a sample's tensile log as it describes
an LCR log (:mod:`stretchcap.io.lcr_columns`): :class:`TensileFormat` holds ``delimiter``,
``decimal``, ``encoding``, ``header_row``, ``units_row``, the ``time``, ``extension`` and
``load`` columns (each ``{column, unit}``) and ``extension_from_position``.
:func:`read_tensile_table` reads a delimited tensile table by such a description, and
infers what it leaves out: the delimiter and decimal mark from the last lines, the header
as the first row that names a time and an extension (or a crosshead position) in the one
vocabulary of tensile logs (:mod:`stretchcap.io.tensile_vocabulary`, which the Bluehill
reader shares), a units row (bare ``s  N  mm`` or in brackets) right under it, and each
column's unit from the units row or its own name. The vendors' readers
(:mod:`stretchcap.io.zwick`, :mod:`stretchcap.io.shimadzu`) are this reader with the
vendor's layout given.

Every refusal says what was found and which key of a ``[formats.NAME]`` table to set.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io._common import (
    Source,
    check_times,
    decode,
    head_is_cut,
    masked_report,
    numeric_body,
    quote,
    read_bytes,
    si_factor,
    to_number,
)
from stretchcap.io.tensile_vocabulary import (
    CLOCK,
    HEAD_LINES,
    VOCABULARY,
    cells,
    clock_seconds,
    decimal_mark,
    decoded_head,
    delimiter,
    is_units_row,
    log_length_mm,
    meaning,
    position_only,
    unit_in_name,
    unit_of_cell,
)

__all__ = [
    "ColumnSpec",
    "TensileFormat",
    "TENSILE_KEYS",
    "VOCABULARY",
    "tensile_format",
    "read_tensile_table",
    "find_header",
    "decoded_head",
    "sniff_tensile_table",
]

_KIND = {"time": "time", "extension": "length", "load": "force"}
_GLOSSARY = {"time": "time_s", "extension": "extension_m", "load": "load_n"}
_COLUMN_KEYS = ("time", "extension", "load")
TENSILE_KEYS: dict[str, type | tuple[type, ...]] = {
    "delimiter": str,
    "decimal": str,
    "encoding": str,
    "header_row": int,
    "units_row": int,
    "time": dict,
    "extension": dict,
    "load": dict,
    "extension_from_position": bool,
    "gauge_length_mm": (int, float),
}
"""The keys of a tensile ``[formats.NAME]`` table and their TOML types."""


@dataclass(frozen=True)
class ColumnSpec:
    """One column of a tensile description: the file's name for it (or its 1-based
    position) and its unit (None: from the units row or the name)."""

    column: str | int | None = None
    unit: str | None = None


@dataclass(frozen=True)
class TensileFormat:
    """A tensile ``[formats.NAME]`` table (``docs/manifest.md``); None: inferred.

    ``header_row`` and ``units_row`` are 1-based lines (``units_row = 0``: none);
    ``extension_from_position``: the extension is the crosshead position less its first
    value (a log that gives only the absolute position).
    """

    name: str = ""
    delimiter: str | None = None
    decimal: str | None = None
    encoding: str | None = None
    header_row: int | None = None
    units_row: int | None = None
    time: ColumnSpec = field(default_factory=ColumnSpec)
    extension: ColumnSpec = field(default_factory=ColumnSpec)
    load: ColumnSpec = field(default_factory=ColumnSpec)
    extension_from_position: bool = False
    gauge_length_mm: float | None = None
    """The length a strain column is referred to (the extension is the strain times it),
    where the log's header does not give it."""
    preset: bool = field(default=False, compare=False)
    """A vendor reader's own layout (``testxpert3``), not a sample's ``[formats.NAME]``."""
    reader: ClassVar[str] = "tensile-table"
    """The registered format that reads a description (:func:`stretchcap.io.read_tensile`)."""

    def table(self) -> dict[str, Any]:
        """The keys it sets, as the manifest writes them (``check`` prints it)."""
        out: dict[str, Any] = {}
        for key in ("delimiter", "decimal", "encoding", "header_row", "units_row"):
            value = getattr(self, key)
            if value is not None:
                out[key] = "tab" if value == "\t" else value
        for key in _COLUMN_KEYS:
            spec = getattr(self, key)
            given = {k: v for k, v in (("column", spec.column), ("unit", spec.unit)) if v}
            if given:
                out[key] = given
        if self.extension_from_position:
            out["extension_from_position"] = True
        if self.gauge_length_mm is not None:
            out["gauge_length_mm"] = self.gauge_length_mm
        return out

    def given(self, **preset: Any) -> TensileFormat:
        """This description over a vendor's ``preset`` (what it leaves None)."""
        from dataclasses import fields, replace

        keep = {f.name: getattr(self, f.name) for f in fields(self)}
        over = {k: v for k, v in preset.items() if keep.get(k) in (None, ColumnSpec())}
        return replace(self, **over)


def layout_value(key: str, value: Any, where: str) -> Any:
    """A checked ``delimiter`` (``,`` ``;`` ``tab``) or ``decimal`` (``.`` ``,``) of a
    ``[formats.NAME]`` table, LCR or tensile."""
    if key == "delimiter":
        sep = {"tab": "\t", "\\t": "\t"}.get(value, value)
        if sep not in (",", ";", "\t"):
            raise StretchcapError(f"{where}.delimiter = {value!r}: expected , ; or tab")
        return sep
    if value not in (".", ","):
        raise StretchcapError(f"{where}.decimal = {value!r}: expected . or ,")
    return value


def tensile_format(name: str, table: Any, where: str = "formats") -> TensileFormat:
    """A :class:`TensileFormat` from a manifest ``[formats.NAME]`` table; bad keys refused."""
    at = f"{where}.{name}"
    if not isinstance(table, dict):
        raise StretchcapError(f"{at}: expected a table")
    unknown = sorted(set(table) - set(TENSILE_KEYS))
    if unknown:
        raise StretchcapError(
            f"{at}: unknown key(s) {', '.join(unknown)} for a tensile log "
            f"(allowed: {', '.join(TENSILE_KEYS)})"
        )
    for key, value in table.items():
        wanted = TENSILE_KEYS[key]
        if not isinstance(value, wanted) or (isinstance(value, bool) and wanted is not bool):
            raise StretchcapError(f"{at}.{key} = {quote(value)}: wrong type")
    out: dict[str, Any] = {}
    for key in ("delimiter", "decimal"):
        if key in table:
            out[key] = layout_value(key, table[key], at)
    if "encoding" in table:
        try:
            "".encode(table["encoding"])
        except LookupError:
            raise StretchcapError(f"{at}.encoding = {table['encoding']!r}: unknown") from None
        out["encoding"] = table["encoding"]
    for key in ("header_row", "units_row"):
        if key in table and table[key] < (1 if key == "header_row" else 0):
            raise StretchcapError(f"{at}.{key} = {table[key]}: must be >= 1 (0: none, units)")
    if "header_row" in table and table.get("units_row", 0) not in (0, table["header_row"] + 1):
        raise StretchcapError(
            f"{at}.units_row = {table['units_row']}: the units row is the line under "
            f"header_row ({table['header_row'] + 1}), or 0 for none"
        )
    for key in _COLUMN_KEYS:
        if key in table:
            out[key] = _column_spec(table[key], f"{at}.{key}", _KIND[key])
    if "gauge_length_mm" in table:
        length = float(table["gauge_length_mm"])
        if not 0 < length < float("inf"):
            raise StretchcapError(f"{at}.gauge_length_mm = {table['gauge_length_mm']}: must be > 0")
        out["gauge_length_mm"] = length
    return TensileFormat(
        name,
        header_row=table.get("header_row"),
        units_row=table.get("units_row"),
        extension_from_position=table.get("extension_from_position", False),
        **out,
    )


def _column_spec(table: dict[str, Any], at: str, kind: str) -> ColumnSpec:
    unknown = sorted(set(table) - {"column", "unit"})
    if unknown:
        raise StretchcapError(f"{at}: unknown key(s) {', '.join(unknown)} (allowed: column, unit)")
    column, unit = table.get("column"), table.get("unit")
    if column is not None and (isinstance(column, bool) or not isinstance(column, str | int)):
        raise StretchcapError(f"{at}.column = {quote(column)}: a name or a 1-based position")
    if isinstance(column, int) and column < 1:
        raise StretchcapError(f"{at}.column = {column}: positions start at 1")
    if unit is not None:
        if not isinstance(unit, str):
            raise StretchcapError(f"{at}.unit = {quote(unit)}: wrong type")
        si_factor(kind, unit, at, "<manifest>")
    return ColumnSpec(column, unit)


# ---------------------------------------------------------------------------------------------
# reading


def find_header(rows: list[list[str]]) -> int | None:
    """The first row that names a time and an extension, a position or a strain column
    (:func:`~stretchcap.io.tensile_vocabulary.meaning`)."""
    for i, row in enumerate(rows):
        found = {meaning(c) for c in row}
        if "time_s" in found and found & {"extension_m", "position_m", "strain"}:
            return i
    return None


def _where(fmt: TensileFormat, default: str) -> str:
    return f"[formats.{fmt.name or default}]"


def read_tensile_table(
    path: Source, fmt: TensileFormat | None = None, encoding: str | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a delimited tensile log by its description (what ``fmt`` leaves None inferred).

    See :func:`read_laid_out` (``one_block=False``) for parameters, returns and errors.
    """
    return read_laid_out(path, fmt, encoding)


def read_laid_out(
    path: Source,
    fmt: TensileFormat | None = None,
    encoding: str | None = None,
    one_block: bool = False,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a delimited tensile log by its description (what ``fmt`` leaves None inferred).

    Parameters
    ----------
    path : path-like
    one_block : bool
        Read the table under the header only down to its first blank or non-numeric line
        (a log of several blocks, one per specimen, read as its first); ``blocks`` in the
        metadata counts the headers of the kind found.
    fmt : TensileFormat, optional
        The sample's ``[formats.NAME]`` table (``tensile_format``).
    encoding : str, optional
        The text encoding (``fmt.encoding`` wins); detected when neither gives it.

    Returns
    -------
    data : pandas.DataFrame
        ``time_s`` [s], ``extension_m`` [m] and, where the log has one, ``load_n`` [N].
    metadata : dict
        ``columns`` (glossary → file name), ``units``, ``encoding``, ``delimiter``,
        ``decimal``, ``header_line``, ``units_line`` (1-based; None: none), ``results`` (the
        ``name, value`` lines above the header), ``description`` (the table as given).

    Raises
    ------
    InputFileError
        Naming the file, the line, what was found there and what to set.
    """
    fmt = fmt or TensileFormat()
    data, name = read_bytes(path)
    if not data.strip():
        raise InputFileError(name, "empty file")
    head, enc = decoded_head(data, fmt.encoding or encoding)
    lines = head.split("\n")
    sep = fmt.delimiter or delimiter(lines[:60])
    decimal = fmt.decimal or decimal_mark(lines, sep)
    rows = [cells(ln, sep) for ln in lines]
    header, units_at = _rows(rows, fmt, name, enc)
    names = [c or f"column_{j + 1}" for j, c in enumerate(rows[header])]
    while len(names) > 1 and names[-1].startswith("column_") and not rows[header][-1]:
        names.pop()
    first = (units_at if units_at is not None else header) + 1
    clocks = _clock_columns(rows, first, names)
    body, blocks = _body(data, name, enc, sep, decimal, names, first, one_block, clocks)
    units_cells = rows[units_at] + [""] * len(names) if units_at is not None else None
    results = {c[0]: _value(c[1] if len(c) > 1 else None, decimal) for c in rows[:header]
               if c and c[0]}  # fmt: skip
    result_units = {c[0]: c[2] for c in rows[:header] if len(c) > 2 and c[0] and c[2]}
    gauge = fmt.gauge_length_mm, log_length_mm({"results": results, "result_units": result_units})
    df, columns, units = _columns(body, names, units_cells, fmt, name, header + 1, gauge)
    check_times(df["time_s"].to_numpy(), name, first + 1, allow_duplicates=True)
    from stretchcap.io.bluehill import _mask_extension

    counts = _mask_extension(df)
    counts["truncated"] = body.attrs.get("truncated", 0)
    masked, notes = masked_report(name, counts)
    if body.attrs.get("summary"):
        notes.append(f"{name}: {body.attrs['summary']}")
    return df, {
        "source": name,
        "masked": masked,
        "notes": notes,
        "results": results,
        "result_units": result_units,
        "columns": columns,
        "units": units,
        "encoding": enc,
        "delimiter": sep,
        "decimal": decimal,
        "header_line": header + 1,
        "units_line": None if units_at is None else units_at + 1,
        "description": {"name": fmt.name, **fmt.table()} if fmt.name else None,
        "blocks": blocks,
    }


def _body(
    data: bytes,
    name: str,
    enc: str,
    sep: str,
    decimal: str,
    names: list[str],
    first: int,
    one_block: bool,
    clocks: list[str] | None = None,
) -> tuple[pd.DataFrame, int]:
    """The numbers from 0-based line ``first`` on (down to the block's end with
    ``one_block``; without, down to a block of summary lines that ends the file:
    :func:`_summary_start`) and the count of blocks; ``clocks``: the columns of times of
    day, kept as text."""
    raw_lines = data.split(b"\n")
    offset = sum(len(raw) + 1 for raw in raw_lines[:first])
    blocks = 1
    summary = None if one_block else _summary_start(raw_lines, first, name, enc, sep, decimal)
    if summary is not None:
        data = b"\n".join(raw_lines[:summary]) + b"\n"
    if one_block:
        every = [cells(ln, sep) for ln in decode(data, name, enc)[0].split("\n")]
        end = next((i for i in range(first, len(every)) if not _numbers(every[i], decimal)), None)
        blocks += sum(find_header([r]) is not None for r in every[first:])
        if end is not None:
            data = data[: sum(len(raw) + 1 for raw in raw_lines[:end])]
    text_data = decode(data[offset:], name, enc)[0] if not enc.startswith("utf-8") else None
    body = numeric_body(
        text_data.encode("utf-8") if text_data is not None else data,
        name,
        first_line=first + 1,
        names=names,
        encoding="utf-8" if text_data is not None else enc,
        start=0 if text_data is not None else offset,
        sep=sep,
        decimal=decimal,
        index_col=False,
        converters={c: str for c in clocks} if clocks else None,
    )
    body.attrs["clocks"] = tuple(clocks or ())
    if summary is not None:
        body.attrs["summary"] = (
            f"{len([r for r in raw_lines[summary:] if r.strip()])} summary line(s) after the "
            f"data (from line {summary + 1}) left out"
        )
    return body, blocks


def _summary_start(
    raw_lines: list[bytes], first: int, name: str, enc: str, sep: str, decimal: str
) -> int | None:
    """The 0-based line where a block of summary lines (results written after the data:
    ``Max Load (lbf),0.61``) starts, or None: the lines after the last row of numbers, when
    none of them is one and a blank line or a row of names sets them apart. A cell that is
    not a number inside the data is not cut here: the rows of numbers below it keep it in,
    and the parser names it."""
    tail = [i for i in range(len(raw_lines) - 1, first - 1, -1) if raw_lines[i].strip()]
    if not tail:
        return None
    for count, i in enumerate(tail):
        text = decode(raw_lines[i], name, enc)[0]
        if _numbers(cells(text, sep), decimal):
            if count == 0 or not _sets_apart(raw_lines[i + 1], name, enc, sep, decimal):
                return None
            return i + 1
        if count >= _SUMMARY_LINES:
            return None
    return None


def _sets_apart(raw: bytes, name: str, enc: str, sep: str, decimal: str) -> bool:
    """Whether the line after the data sets a block of summary lines apart from it: a
    blank line or a row of names (no cell a number)."""
    found = [c for c in cells(decode(raw, name, enc)[0], sep) if c]
    return all(to_number(c, decimal) is None and not CLOCK.match(c) for c in found)


_SUMMARY_LINES = 50
"""The most summary lines after a log's data that are left out (ours)."""


def _clock_columns(rows: list[list[str]], first: int, names: list[str]) -> list[str]:
    """The columns whose first value is a time of day (:data:`CLOCK`), by name."""
    row = next((r for r in rows[first:] if any(r)), [])
    return [n for n, c in zip(names, row, strict=False) if CLOCK.match(c)]


def _numbers(cells: list[str], decimal: str) -> bool:
    filled = [c for c in cells if c]
    return bool(filled) and all(to_number(c, decimal) is not None or CLOCK.match(c)
                                for c in filled)  # fmt: skip


def _value(text: str | None, decimal: str) -> Any:
    if text is None or not text:
        return None
    number = to_number(text, decimal)
    return text if number is None else number


def _rows(rows: list[list[str]], fmt: TensileFormat, name: str, enc: str) -> tuple[int, int | None]:
    """0-based header row and units row (None: none), as given or found."""
    where = _where(fmt, "NAME")
    if fmt.header_row is not None:
        header = fmt.header_row - 1
        if header >= len(rows) or not any(rows[header]):
            raise InputFileError(
                name, f"header_row = {fmt.header_row}: no such line in the first lines", None
            )
        if is_units_row(rows[header]):
            shown = ", ".join(c for c in rows[header] if c)
            raise InputFileError(
                name,
                f"a units row ({shown}) where the header was expected: set `{where} "
                f"header_row = {fmt.header_row - 1}` and `units_row = {fmt.header_row}`",
                fmt.header_row,
            )
    else:
        found = find_header(rows)
        if found is None:
            raise InputFileError(name, _no_header(rows, where, enc))
        header = found
    if fmt.units_row is not None:
        return header, (fmt.units_row - 1 if fmt.units_row else None)
    below = header + 1
    return header, (below if below < len(rows) and is_units_row(rows[below]) else None)


def _no_header(rows: list[list[str]], where: str, enc: str) -> str:
    """Why no header was found, and what to set."""
    named = next((r for r in rows if sum(bool(c) and to_number(c) is None for c in r) >= 2), None)
    seen = f" (first row of names: {', '.join(c for c in named if c)})" if named else ""
    hint = ""
    if not enc.startswith("utf-8") and enc != "shift_jis":
        hint = (
            f"; read as {enc}: if the file is Japanese (Shift-JIS), set `{where} "
            'encoding = "shift_jis"`'
        )
    return (
        f"no row names a time and an extension column in its first {HEAD_LINES} lines{seen}"
        f"{hint}; set `{where} header_row = N` and name the columns "
        '(`time = {column = "..."}`, `extension = {column = "..."}`)'
    )


def _pick(names: list[str], spec: ColumnSpec, key: str, where: str, name: str) -> int | None:
    """The index of the column ``spec`` names, else the first whose name means ``key``."""
    if isinstance(spec.column, int):
        if spec.column > len(names):
            raise InputFileError(
                name, f"{where} {key}.column = {spec.column}: the table has {len(names)} columns"
            )
        return spec.column - 1
    if spec.column is not None:
        wanted = spec.column.strip().lower()
        hit = next((j for j, n in enumerate(names) if n.strip().lower() == wanted), None)
        if hit is None:
            raise InputFileError(
                name,
                f"{where} {key}.column = {spec.column!r}: no such column "
                f"(the header names {', '.join(names)})",
            )
        return hit
    return next((j for j, n in enumerate(names) if meaning(n) == _GLOSSARY[key]), None)


def _columns(
    body: pd.DataFrame,
    names: list[str],
    units_cells: list[str] | None,
    fmt: TensileFormat,
    name: str,
    header_line: int,
    gauge: tuple[float | None, tuple[float, str] | None] = (None, None),
) -> tuple[pd.DataFrame, dict[str, str], dict[str, str]]:
    """The glossary columns in SI; ``gauge``: the description's gauge length [mm] and the
    header's (length, as shown), for a log whose length column is a strain."""
    where = _where(fmt, "NAME")
    picked = {k: _pick(names, getattr(fmt, k), k, where, name) for k in _COLUMN_KEYS}
    if picked["time"] is None:
        raise InputFileError(
            name,
            f"no time column (the header names {', '.join(names)}): set "
            f'`{where} time = {{column = "...", unit = "s"}}`',
            header_line,
        )
    position = next((j for j, n in enumerate(names) if meaning(n) == "position_m"), None)
    from_position = fmt.extension_from_position
    if picked["extension"] is None and from_position and position is not None:
        picked["extension"] = position
    if picked["extension"] is None and position is not None:
        table = None if fmt.preset else fmt.name  # the sample's own table, where it has one
        raise InputFileError(name, position_only(names[position], table), header_line)
    strain = None
    if picked["extension"] is None:
        strain = _strain_column(names, fmt, gauge, name, header_line)
    df = pd.DataFrame(index=body.index)
    columns, units = {}, {}
    for key in _COLUMN_KEYS:
        j = picked[key]
        if j is None:
            continue
        spec: ColumnSpec = getattr(fmt, key)
        unit = spec.unit or _unit_of(names[j], units_cells[j] if units_cells else None)
        if key == "time" and names[j] in body.attrs.get("clocks", ()):
            df[_GLOSSARY[key]] = clock_seconds(body.iloc[:, j])
            columns[_GLOSSARY[key]], units[_GLOSSARY[key]] = names[j], "hh:mm:ss"
            continue
        if unit is None:
            raise InputFileError(
                name,
                f"no unit for column {names[j]!r} (no units row, none in its name): set "
                f'`{where} {key} = {{column = "{names[j]}", unit = "..."}}`',
                header_line,
            )
        glossary = _GLOSSARY[key]
        values = pd.to_numeric(body.iloc[:, j], errors="coerce").to_numpy(dtype=float)
        df[glossary] = values * si_factor(_KIND[key], unit, names[j], name, header_line + 1)
        columns[glossary], units[glossary] = names[j], unit
    if strain is not None:
        _extension_from_strain(df, body, strain, names, units_cells, name, header_line)
        columns["extension_m"], units["extension_m"] = names[strain[0]], f"× {strain[2]}"
    if from_position:
        x = df["extension_m"].to_numpy()
        finite = x[np.isfinite(x)]
        df["extension_m"] = x - (finite[0] if finite.size else 0.0)
    return df, columns, units


def _strain_column(
    names: list[str],
    fmt: TensileFormat,
    gauge: tuple[float | None, tuple[float, str] | None],
    name: str,
    header_line: int,
) -> tuple[int, float, str]:
    """A log without an extension column: its strain column, the gauge length [mm] it is
    referred to and how that was found; refused, saying what to set, where there is no
    strain column or no gauge length."""
    where = _where(fmt, "NAME")
    j = next((j for j, n in enumerate(names) if meaning(n) == "strain"), None)
    if j is None:
        raise InputFileError(
            name,
            f"no extension column (the header names {', '.join(names)}): set "
            f'`{where} extension = {{column = "...", unit = "mm"}}`',
            header_line,
        )
    given, found = gauge
    if given is not None:
        return j, given, f"gauge_length_mm = {given:g}"
    if found is not None:
        return j, found[0], found[1]
    raise InputFileError(
        name,
        f"no extension column, only a strain ({names[j]!r}) and no gauge length in the lines "
        f"above the header: set `{where} gauge_length_mm = L` (the length the strain is "
        "referred to) and the sample's `tensile_format`",
        header_line,
    )


def _extension_from_strain(
    df: pd.DataFrame,
    body: pd.DataFrame,
    strain: tuple[int, float, str],
    names: list[str],
    units_cells: list[str] | None,
    name: str,
    header_line: int,
) -> None:
    """``extension_m`` of the strain column (its unit from the units row or its name, else
    a fraction) times the gauge length."""
    j, length_mm, _ = strain
    unit = _unit_of(names[j], units_cells[j] if units_cells else None) or ""
    factor = si_factor("strain", unit, names[j], name, header_line + 1)
    values = pd.to_numeric(body.iloc[:, j], errors="coerce").to_numpy(dtype=float)
    df["extension_m"] = values * factor * length_mm * 1e-3


def _unit_of(column: str, cell: str | None) -> str | None:
    return unit_of_cell(cell) if cell else unit_in_name(column)


def sniff_tensile_table(head: bytes) -> bool:
    """Whether a file whose first bytes are ``head`` may be a tensile table: no NUL byte,
    and a row of its first :data:`HEAD_LINES` lines names a time and an extension or a
    crosshead position (:data:`VOCABULARY`), or the head ends before that line (undecided).
    """
    if b"\x00" in head:
        return False
    text, _ = decoded_head(head, None)
    lines = text.split("\n")
    sep = delimiter(lines[:60])
    if find_header([cells(ln, sep) for ln in lines]) is not None:
        return True
    return len(lines) < HEAD_LINES and head_is_cut(head)


_LCR_ONLY = ("header_line", "columns", "time_origin_s", "interval_s")
_TENSILE_ONLY = tuple(k for k in TENSILE_KEYS if k not in ("delimiter", "decimal"))


def lab_format(name: str, table: Any, where: str = "formats") -> Any:
    """A manifest ``[formats.NAME]`` table as the description it is: a
    :class:`TensileFormat` when it sets a key only a tensile log has (``header_row``,
    ``units_row``, ``time``, ``extension``, ``load``, ``encoding``,
    ``extension_from_position``), else an :class:`~stretchcap.io.lcr_columns.LcrFormat`
    (a table of ``delimiter`` and ``decimal`` alone reads either: :func:`as_tensile`)."""
    from stretchcap.io.lcr_columns import lcr_format

    if isinstance(table, dict) and any(k in table for k in _TENSILE_ONLY):
        lcr = sorted(k for k in table if k in _LCR_ONLY)
        if lcr:
            raise StretchcapError(
                f"{where}.{name}: {', '.join(lcr)} describe an LCR log and "
                f"{', '.join(k for k in table if k in _TENSILE_ONLY)} a tensile log: give "
                "each log a table of its own"
            )
        return tensile_format(name, table, where)
    try:
        return lcr_format(name, table, where)
    except StretchcapError as exc:
        if "unknown key" not in str(exc):
            raise
        raise StretchcapError(
            f"{exc}; a tensile log's table takes {', '.join(TENSILE_KEYS)}"
        ) from None


def as_tensile(fmt: Any, where: str) -> TensileFormat:
    """The tensile description a sample's ``tensile_format`` names; an LCR table refused."""
    if isinstance(fmt, TensileFormat):
        return fmt
    lcr_keys = [k for k in _LCR_ONLY if getattr(fmt, k, None) not in (None, {}, [], 0.0)]
    if lcr_keys:
        raise StretchcapError(
            f"{where}: [formats.{fmt.name}] describes an LCR log ({', '.join(lcr_keys)}); "
            f"describe the tensile log in a table of its own (keys: {', '.join(TENSILE_KEYS)})"
        )
    return TensileFormat(fmt.name, delimiter=fmt.delimiter, decimal=fmt.decimal)
