"""How an LCR log is laid out: delimiter, decimal mark, header line and what each column holds.

:func:`infer_layout` reads it from the first lines of a log; a ``[formats.NAME]`` table of
the manifest (:class:`LcrFormat`) says it where inference cannot. Column names are read in
the forms instruments and LabVIEW/Python loggers write them: a quantity (``Cp``, ``CP``,
``Cs``, ``Capacitance``, ``C``, ``D``, ``Dissipation``, ``Q``, ``G``, ``Rp``, ``Rs``,
``Status``, ``Time``, ``Elapsed``, ``Timestamp``...) and an optional unit in brackets,
parentheses, after a slash or as a suffix (``Cp [F]``, ``Cp(pF)``, ``C / nF``, ``cp_pf``,
``time_s``). Index, bin, frequency and level columns are ignored.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io._common import UNITS, quote, to_number
from stretchcap.io.tensile_vocabulary import CLOCK

__all__ = ["Column", "LcrFormat", "Layout", "column_of", "infer_layout", "lcr_format"]

HEAD_LINES = 60
"""Lines of a log searched for the header row (ours)."""

# quantity word (lower case, letters and digits only) → (meaning, kind of unit)
_QUANTITIES: dict[str, tuple[str, str]] = {
    **{w: ("cp", "capacitance") for w in ("cp", "cpar", "cparallel", "capacitancep")},
    **{w: ("cs", "capacitance") for w in ("cs", "cser", "cseries", "capacitances")},
    **{w: ("c", "capacitance") for w in ("c", "cap", "capacitance")},
    **{w: ("d", "ratio") for w in ("d", "df", "dissipation", "dissipationfactor", "tand")},
    **{w: ("q", "ratio") for w in ("q", "quality", "qualityfactor")},
    **{w: ("g", "conductance") for w in ("g", "conductance")},
    **{w: ("rp", "resistance") for w in ("rp", "rpar", "rparallel")},
    **{w: ("rs", "resistance") for w in ("rs", "rser", "rseries", "esr")},
    **{w: ("r", "resistance") for w in ("r", "resistance")},
    **{w: ("status", "ratio") for w in ("status", "stat")},
    **{
        w: ("time", "time")
        for w in ("time", "t", "elapsed", "elapsedtime", "reltime", "zeit", "czas")
    },
    **{w: ("timestamp", "time") for w in ("timestamp", "datetime", "date", "clock")},
    **{
        w: ("ignore", "")
        for w in ("index", "sample", "no", "n", "nr", "number", "bin", "binno", "freq")
    },
    **{w: ("ignore", "") for w in ("frequency", "level", "voltage", "vac", "")},
}
MEANINGS = ("time", "timestamp", "cp", "cs", "c", "d", "q", "g", "rp", "rs", "r", "status")
_UNIT = re.compile(r"^(?P<q>.*?)\s*(?:\[(?P<a>[^\]]*)\]|\((?P<b>[^)]*)\)|/\s*(?P<c>\S+))\s*$")
_SUFFIX = re.compile(r"^(?P<q>[a-z]+)_(?P<u>[a-zµω]+)$")


@dataclass(frozen=True)
class Column:
    """What one column holds: ``meaning`` (one of :data:`MEANINGS` or ``"ignore"``), the
    unit as written (``None`` when the header gives none) and its factor to SI."""

    name: str
    meaning: str
    unit: str | None
    factor: float


@dataclass(frozen=True)
class LcrFormat:
    """A ``[formats.NAME]`` table: how to read one lab's LCR logs (``docs/manifest.md``).

    Attributes
    ----------
    delimiter : str or None
        ``","``, ``";"`` or ``"\\t"``; inferred when None.
    decimal : str or None
        ``"."`` or ``","``; inferred when None.
    header_line : int or None
        1-based line of the column names; 0 for a file without names (then ``columns`` is
        a list, in file order); inferred when None.
    columns : dict or list
        File column name → ``"MEANING [UNIT]"`` (``{"Cap" = "cp pF", "t" = "time s"}``), or a
        list of ``"MEANING [UNIT]"`` in file order; columns not named are inferred.
    time_origin_s : float
        Host-clock time [s] of the first reading of a log timed from its sample interval.
    interval_s : float or None
        Time between readings [s] for a log without a time column.
    """

    name: str = ""
    delimiter: str | None = None
    decimal: str | None = None
    header_line: int | None = None
    columns: Mapping[str, str] | list[str] = field(default_factory=dict)
    time_origin_s: float = 0.0
    interval_s: float | None = None


_FORMAT_KEYS: dict[str, type | tuple[type, ...]] = {
    "delimiter": str,
    "decimal": str,
    "header_line": int,
    "columns": (dict, list),
    "time_origin_s": (int, float),
    "interval_s": (int, float),
}


def lcr_format(name: str, table: Any, where: str = "formats") -> LcrFormat:
    """An :class:`LcrFormat` from a manifest ``[formats.NAME]`` table; bad keys refused."""
    if not isinstance(table, dict):
        raise StretchcapError(f"{where}.{name}: expected a table")
    unknown = sorted(set(table) - set(_FORMAT_KEYS))
    if unknown:
        raise StretchcapError(
            f"{where}.{name}: unknown key(s) {', '.join(unknown)} (allowed: {', '.join(_FORMAT_KEYS)})"
        )
    for key, value in table.items():
        if not isinstance(value, _FORMAT_KEYS[key]) or isinstance(value, bool):
            raise StretchcapError(f"{where}.{name}.{key} = {quote(value)}: wrong type")
    delimiter = {"tab": "\t", "\\t": "\t"}.get(table.get("delimiter", ""), table.get("delimiter"))
    if delimiter not in (None, ",", ";", "\t"):
        raise StretchcapError(f"{where}.{name}.delimiter = {delimiter!r}: expected , ; or tab")
    if table.get("decimal") not in (None, ".", ","):
        raise StretchcapError(f"{where}.{name}.decimal = {table['decimal']!r}: expected . or ,")
    if table.get("header_line", 1) < 0:
        raise StretchcapError(f"{where}.{name}.header_line: must be >= 0")
    interval = table.get("interval_s")
    if interval is not None and not interval > 0:
        raise StretchcapError(f"{where}.{name}.interval_s = {interval!r}: must be > 0")
    columns = table.get("columns", {})
    for spec in columns.values() if isinstance(columns, dict) else columns:
        parse_spec(str(spec), f"{where}.{name}.columns", "<manifest>")
    return LcrFormat(
        name,
        delimiter,
        table.get("decimal"),
        table.get("header_line"),
        columns,
        float(table.get("time_origin_s", 0.0)),
        None if interval is None else float(interval),
    )


def parse_spec(spec: str, where: str, source: object) -> Column:
    """A column from a format's ``"MEANING [UNIT]"`` (``"cp pF"``, ``"time s"``, ``"d"``)."""
    words = spec.split()
    meaning = words[0].lower() if words else ""
    if meaning not in (*MEANINGS, "ignore"):
        raise StretchcapError(
            f"{where}: {spec!r}: expected one of {', '.join(MEANINGS)}, ignore (and a unit)"
        )
    unit = words[1] if len(words) > 1 else None
    kind = next(k for q, k in _QUANTITIES.values() if q == meaning) if meaning != "ignore" else ""
    return Column(spec, meaning, unit, _factor(kind, unit, where, source))


def column_of(name: str, source: object, line: int | None) -> Column | None:
    """What a header cell names, or None when it is no quantity a log holds."""
    raw = name.strip().strip('"').strip()
    low = raw.lower()
    unit: str | None = None
    m = _UNIT.match(low)
    if m:
        low, unit = m.group("q"), next(u for u in m.group("a", "b", "c") if u is not None)
    else:
        s = _SUFFIX.match(low)
        if s and s.group("q") in _QUANTITIES and s.group("u") != "no":
            kind = _QUANTITIES[s.group("q")][1]
            if kind and s.group("u") in UNITS.get(kind, {}):
                low, unit = s.group("q"), s.group("u")
    word = re.sub(r"[^a-z0-9]", "", low)
    if word not in _QUANTITIES:
        return None
    meaning, kind = _QUANTITIES[word]
    if meaning == "ignore":
        return Column(raw, "ignore", unit, 1.0)
    if meaning == "timestamp" and unit is not None:
        meaning = "time"  # "Timestamp [s]": elapsed or POSIX seconds
    return Column(raw, meaning, unit, _factor(kind, unit, f"column {raw!r}", source, line))


def _factor(
    kind: str, unit: str | None, where: str, source: object, line: int | None = None
) -> float:
    if not kind or unit is None:
        return 1.0
    key = unit.strip().lower()
    table = UNITS[kind]
    if key not in table:
        known = ", ".join(sorted(k for k in table if k)) or "none"
        raise InputFileError(
            source, f"{where}: unit {unit!r} is not a {kind} unit (expected one of {known})", line
        )
    return table[key]


@dataclass(frozen=True)
class Layout:
    """Where a log's data are: delimiter, decimal mark, the 0-based index of the header line
    (None: no names) and of the first data line, and the header's cells."""

    delimiter: str
    decimal: str
    header: int | None
    first_data: int
    names: list[str]


def _cells(line: str, sep: str) -> list[str]:
    return [c.strip().strip('"').strip() for c in line.rstrip("\r").split(sep)]


def _numeric(cells: list[str], decimal: str) -> bool:
    filled = [c for c in cells if c]
    return bool(filled) and all(to_number(c, decimal) is not None for c in filled)


def _data_line(cells: list[str], decimal: str) -> bool:
    """A data row: numbers and times of day (:data:`CLOCK`), with at most one other text
    cell (a time stamp, or the date beside a time of day)."""
    filled = [c for c in cells if c]
    numbers = sum(to_number(c, decimal) is not None or bool(CLOCK.match(c)) for c in filled)
    return numbers >= 1 and numbers >= len(filled) - 1


def infer_layout(lines: list[str], fmt: LcrFormat | None, source: object) -> Layout:
    """The layout of a log from its first lines (``fmt`` fixes what it gives).

    The delimiter is the first of TAB, ``;`` and ``,`` that splits the last of the first
    :data:`HEAD_LINES` lines into at least two fields; with TAB or ``;`` a decimal comma is
    read where the data show one. The header is the last line before the first data row,
    when it has as many fields and is not itself numbers.
    """
    head = lines[:HEAD_LINES]
    filled = [ln for ln in head if ln.strip()]
    if not filled:
        raise InputFileError(source, "empty file")
    sep = (fmt.delimiter if fmt else None) or _delimiter(filled)
    decimal = (fmt.decimal if fmt else None) or (
        "," if sep != "," and any(re.search(r"\d,\d", ln) for ln in filled[-5:]) else "."
    )
    if fmt is not None and fmt.header_line is not None:
        header = fmt.header_line - 1 if fmt.header_line > 0 else None
        first = (header + 1) if header is not None else 0
        names = _cells(lines[header], sep) if header is not None else []
        return Layout(sep, decimal, header, first, names)
    last = filled[-1]
    widths = [len(_cells(ln, sep)) for ln in filled[-5:]]
    width = max(set(widths), key=widths.count)  # the last row may be cut short
    found = next(
        (
            i
            for i, ln in enumerate(head)
            if ln.strip()
            and len(_cells(ln, sep)) == width
            and all(_data_line(_cells(x, sep), decimal) for x in head[i : i + 3] if x.strip())
        ),
        None,
    )
    if found is None and not _data_line(_cells(last, sep), decimal):
        line = max(i for i, ln in enumerate(head) if ln.strip()) + 2
        raise InputFileError(source, "no data rows", line)
    if found is None:
        raise InputFileError(
            source,
            f"no rows of numbers in the first {HEAD_LINES} lines (last read: {quote(last)}); "
            "describe the file in a [formats.NAME] table and set the sample's lcr_format",
        )
    first = found
    before = next((i for i in range(first - 1, -1, -1) if lines[i].strip()), None)
    if before is not None and len(_cells(lines[before], sep)) == width:
        cells = _cells(lines[before], sep)
        if not _numeric(cells, decimal):
            return Layout(sep, decimal, before, first, cells)
    return Layout(sep, decimal, None, first, [])


def _delimiter(filled: list[str]) -> str:
    sample = filled[-min(len(filled), 5) :]
    for sep in ("\t", ";", ","):
        if all(len(ln.split(sep)) >= 2 for ln in sample):
            return sep
    return ","
