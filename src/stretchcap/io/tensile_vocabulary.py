"""The one vocabulary of tensile logs: column names, units rows, delimiters and decimal marks.

Every tensile reader (:mod:`stretchcap.io.bluehill`, :mod:`stretchcap.io.tensile_layout` and
the vendors' layouts built on it, :mod:`stretchcap.io.zwick`, :mod:`stretchcap.io.shimadzu`)
tells what a column holds, where the header and the units row are, and which delimiter and
decimal mark a log uses with the functions here, so that a word means the same in every
reader:

- ``strain`` [fraction]: strain, odkształcenie, 应变, dehnung;
- ``stress_pa`` [Pa]: stress, naprężenie, 应力, spannung;
- ``time_s`` [s]: time, zeit, czas, godzina, 时间, 時間, temps, tiempo;
- ``position_m`` [m]: absolut, position, 位置, grip to grip, traverse;
- ``extension_m`` [m]: extension, displacement, elongation, travel, stroke, weg, ...;
- ``load_n`` [N]: load, force, kraft, obciążenie, siła, 载荷, 负荷, 荷重, 試験力;
- ``cycle`` [count]: cycle, cykl, 循环.

The first entry whose word a name holds wins (strain and stress first: the Chinese
``压缩应变 (位移)`` names its displacement basis). ``position_m`` is the crosshead's
*absolute* position (testXpert's ``Traversenposition absolut``, ``Grip to grip
separation``): it is never read as the extension; a log that has only the position is read
with ``extension_from_position = true`` in a ``[formats.NAME]`` table (the position less
its first value, :func:`position_only` says so).
"""

from __future__ import annotations

import csv
import re
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from stretchcap.io._common import UNITS, detect_encoding, rename_map, to_number

if TYPE_CHECKING:  # pandas is imported where a clock column is read, not with the module
    import numpy as np
    import pandas as pd

__all__ = [
    "HEAD_LINES",
    "VOCABULARY",
    "KIND",
    "JAPANESE_WORDS",
    "VENDOR_MARKS",
    "cells",
    "column_map",
    "decimal_mark",
    "decoded_head",
    "delimiter",
    "is_units_row",
    "meaning",
    "position_only",
    "unit_in_name",
    "unit_of_cell",
    "vendor_of",
    "LENGTH_KEYS",
    "LENGTH_UNITS_MM",
    "log_length_mm",
    "CLOCK",
    "clock_seconds",
]

HEAD_LINES = 300
"""Lines of a log searched for its header row (ours)."""

VOCABULARY: dict[str, tuple[str, ...]] = {
    "strain": ("strain", "odkształcenie", "应变", "dehnung"),
    "stress_pa": ("stress", "naprężenie", "应力", "spannung"),
    "time_s": ("time", "zeit", "czas", "godzina", "时间", "時間", "temps", "tiempo"),
    "position_m": ("absolut", "position", "位置", "grip to grip", "traverse"),
    "extension_m": (
        "extension",
        "displacement",
        "elongation",
        "travel",
        "stroke",
        "weg",
        "verlängerung",
        "wydłużenie",
        "przemieszczenie",
        "位移",
        "変位",
        "ストローク",
    ),  # fmt: skip
    "load_n": ("load", "force", "kraft", "obciążenie", "siła", "载荷", "负荷", "荷重", "試験力"),
    "cycle": ("cycle", "cykl", "循环"),
}
"""Glossary name → the words a column name holding it contains (module docstring)."""

KIND: dict[str, str] = {
    "time_s": "time",
    "position_m": "length",
    "extension_m": "length",
    "load_n": "force",
    "strain": "strain",
    "stress_pa": "stress",
    "cycle": "count",
}
"""Glossary name → the kind of unit its column is in (:data:`stretchcap.io._common.UNITS`)."""

JAPANESE_WORDS = ("試験力", "変位", "時間", "ストローク", "荷重")
"""The Japanese channel names by which a Shift-JIS head is told from GBK or cp1250."""

VENDOR_MARKS: dict[str, tuple[str, tuple[str, ...]]] = {
    "testXpert": (
        "testxpert2 or testxpert3",
        (
            "prüfzeit",
            "standardkraft",
            "standardweg",
            "traversenposition",
            "standard force",
            "standard travel",
            "grip to grip",
        ),
    ),  # fmt: skip
    "Trapezium": ("trapezium", ("試験力", "ストローク", "変位", "stroke")),
}
"""Channel names only one vendor's software writes: vendor → (the formats that read its
exports, the words). A header holding one is that vendor's (the Bluehill reader leaves such
a log to the vendor's format)."""

_WORDS = {g: re.compile("|".join(map(re.escape, w))) for g, w in VOCABULARY.items()}
_BRACKETED = re.compile(r"^\s*[\[(](?P<u>[^\[\]()]*)[\])]\s*$")
_NAME_UNIT = re.compile(r"[\[(]([^\])]*)[\])]\s*$|\s+in\s+(\S+)$")
_DECIMAL_COMMA = re.compile(r"^[+-]?\d+,\d+([eE][+-]?\d+)?$")
_KNOWN_UNITS = {u for table in UNITS.values() for u in table if u}


def meaning(cell: str) -> str | None:
    """The glossary name a column name means (:data:`VOCABULARY`), or None (a number, an
    empty cell, a word of none)."""
    low = cell.strip().lower()
    if not low or to_number(low) is not None:
        return None
    return next((g for g, words in _WORDS.items() if words.search(low)), None)


def column_map(names: list[str]) -> dict[str, str]:
    """File column name → glossary name (:func:`~stretchcap.io._common.rename_map` with
    :data:`VOCABULARY`: a second column of one meaning gets ``_2``, a name of none its own
    lower-cased name)."""
    return rename_map(names, VOCABULARY)


def cells(line: str, sep: str) -> list[str]:
    """The cells of one line, quotes removed and each stripped."""
    try:
        row = next(csv.reader([line.rstrip("\r")], delimiter=sep), [])
    except csv.Error:  # a stray carriage return or NUL inside the line
        row = line.rstrip("\r").split(sep)
    return [c.strip().strip('"').strip() for c in row]


def delimiter(lines: list[str]) -> str:
    """TAB or ``;`` where each of the last lines has one outside quotes (a ``,`` there is a
    decimal comma), else the delimiter that occurs most often outside quotes."""
    bare = re.sub(r'"[^"\n]*"', "", "\n".join(lines))
    last = [ln for ln in bare.split("\n") if ln.strip()][-5:]
    for sep in ("\t", ";"):
        if last and all(sep in ln for ln in last):
            return sep
    return max((";", ",", "\t"), key=bare.count)


def decimal_mark(lines: list[str], sep: str) -> str:
    """``,`` where the delimiter is not a comma and a cell of the last lines is a number
    written with a decimal comma (``0,5``, ``1,234E+01``), else ``.``."""
    if sep == ",":
        return "."
    last = [ln for ln in lines if ln.strip()][-5:]
    hit = any(_DECIMAL_COMMA.match(c) for ln in last for c in cells(ln, sep))
    return "," if hit else "."


def unit_of_cell(cell: str) -> str:
    """A units row's cell as the unit it names: ``(mm)`` and ``[mm]`` → ``mm``."""
    m = _BRACKETED.match(cell)
    return m.group("u").strip() if m else cell.strip()


def is_units_row(row: list[str], bare: bool = True) -> bool:
    """Whether a row is a units row: every filled cell a unit in brackets (``(s)``,
    ``[mm]``, ``(mm/mm)``) or, with ``bare``, a bare unit of time, length, force, strain or
    stress (``s  N  mm``, as testXpert and Trapezium write it; Bluehill writes brackets)."""
    filled = [c for c in row if c.strip()]
    return bool(filled) and all(
        _BRACKETED.match(c) or (bare and c.strip().lower() in _KNOWN_UNITS) for c in filled
    )


def unit_in_name(column: str) -> str | None:
    """The unit a column name states (``Extension (mm)``, ``Load [kN]``, ``Time in s``),
    else None."""
    m = _NAME_UNIT.search(column)
    found = next((g for g in m.groups() if g), None) if m else None
    return found.strip() if found else None


def decoded_head(data: bytes, encoding: str | None) -> tuple[str, str]:
    """The text of a log's first :data:`HEAD_LINES` lines and its encoding: ``encoding`` if
    given, else the detected one, unless the head read as Shift-JIS names a column in
    Japanese (:data:`JAPANESE_WORDS`: a Shift-JIS head decodes as cp1250 or GBK too; the
    vocabulary tells, not the bytes)."""
    head = b"\n".join(data.split(b"\n", HEAD_LINES)[:HEAD_LINES])
    enc = encoding or detect_encoding(head)
    if encoding is None and not enc.startswith("utf-8"):
        try:
            jis = head.decode("shift_jis")
        except UnicodeDecodeError:
            jis = ""
        if any(w in jis for w in JAPANESE_WORDS):
            enc = "shift_jis"
    return head.decode(enc, errors="replace"), enc


def vendor_of(row: list[str]) -> str | None:
    """The vendor whose own channel names (:data:`VENDOR_MARKS`) a header row holds, or
    None."""
    low = " ".join(row).lower()
    return next((v for v, (_, words) in VENDOR_MARKS.items() if any(w in low for w in words)), None)


def position_only(column: str, table: str | None = None) -> str:
    """What a refusal says of a log whose only length column is the crosshead's absolute
    position ``column``: the description that reads it, in the sample's own
    ``[formats.NAME]`` table where it has one (``table``, its name), else a new one and the
    sample's ``tensile_format`` that names it."""
    found = f"only the crosshead's absolute position ({column!r}), no extension"
    if table:
        return f"{found}: set `[formats.{table}] extension_from_position = true`"
    return (
        f"{found}: set `[formats.NAME] extension_from_position = true` and the sample's "
        '`tensile_format = "NAME"`'
    )


# ---------------------------------------------------------------------------------------------
# a specimen's length in a log's header, and clock times


#: A length's unit → mm (the units a tensile log's metadata gives a specimen's length in).
LENGTH_UNITS_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4, "inch": 25.4, "inches": 25.4,
                   "µm": 1e-3, "um": 1e-3, '"': 25.4}  # fmt: skip
#: Metadata names of a specimen's (gauge) length, lower case, as the testers write them.
LENGTH_KEYS = ("length", "gauge length", "specimen length", "initial length", "l0",
               "gage length", "grip separation", "messlänge", "anfangsmesslänge",
               "anfangsmesslänge l0", "länge", "einspannlänge",
               "標点間距離", "つかみ具間距離", "試験片長さ")  # fmt: skip
_NUMBER_UNIT = re.compile(r"^\s*([0-9]+(?:[.,][0-9]+)?)\s*(\S+)?\s*$")


def log_length_mm(metadata: Mapping[str, Any]) -> tuple[float, str] | None:
    """A specimen length in a tensile log's metadata, converted to [mm], with the name and
    unit it was given under (``"Length 11.23 cm"``); None when there is none in a known
    unit (:data:`LENGTH_UNITS_MM`). The unit comes from the log's units of its results, a
    unit in the name (``Length (in)``, ``Länge [cm]``) or one after the number (``"4.4 in"``).
    """
    results = metadata.get("results") or {}
    units = metadata.get("result_units") or {}
    for key, value in results.items():
        m = re.match(r"^\s*(.*?)\s*(?:[\(\[]\s*([^\)\]]+?)\s*[\)\]])?\s*:?\s*$", str(key))
        if m is None or m.group(1).lower() not in LENGTH_KEYS:
            continue
        unit = units.get(key) or m.group(2)
        number = value if isinstance(value, int | float) and not isinstance(value, bool) else None
        n = _NUMBER_UNIT.match(value) if isinstance(value, str) else None
        if n is not None:
            number, unit = float(n.group(1).replace(",", ".")), n.group(2) or unit
        factor = LENGTH_UNITS_MM.get(str(unit).strip().lower()) if unit else None
        if number is not None and factor is not None and 0 < number < float("inf"):
            shown = value if isinstance(value, str) and n else f"{value:g} {unit}"
            return float(number) * factor, f"{key} {shown}"
    return None


CLOCK = re.compile(r"^\s*\d{1,2}:\d{2}:\d{2}(\.\d+)?\s*$")
"""A time of day, ``hh:mm:ss`` or ``hh:mm:ss.sss`` (Mark-10 MESURgauge's time column)."""


def clock_seconds(values: pd.Series) -> np.ndarray:
    """Times of day (:data:`CLOCK`) as seconds from the first one, a day added where the
    clock passes midnight; a cell that is not a time of day is NaN."""
    import numpy as np
    import pandas as pd

    text = values.astype(str).str.strip()
    seconds = pd.to_timedelta(text.where(text.str.match(CLOCK.pattern)), errors="coerce")
    s = seconds.dt.total_seconds().to_numpy(dtype=float)
    back = np.r_[False, np.diff(s) < -43200.0]  # the clock wrapped at midnight
    s = s + 86400.0 * np.cumsum(back)
    finite = s[np.isfinite(s)]
    return s - (finite[0] if finite.size else 0.0)
