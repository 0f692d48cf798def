"""Capacitance logs: Keysight E4980A/AL LCR meter, and the StretchSense bench table.

E4980A layouts (detected from the first line):

``records``
    The meter's own measurement-result format, one result a line,
    ``<DATA A>,<DATA B>,<STATUS>[,<BIN No.>]`` as returned by ``:FETCh:IMPedance?`` and as
    written to USB memory (no time stamps; the row index is the sample number), with or
    without a title line naming the fields (``Data A,Data B,Status,BIN No.``). Line numbers
    in errors count non-blank lines from the first record. The meter
    does not say which function pair A and B are: give ``function=`` (default ``"CPD"``).
    STATUS (E4980A User's Guide, ``:FETCh?``): 0 normal, −1 no data in the buffer,
    +1 analog bridge unbalanced, +2 A/D converter not working, +3 signal source overloaded,
    +4 ALC unable to regulate. Any non-zero status, and the overflow value 9.9E37, make A and
    B NaN; ``status`` keeps the code and ``flag`` says why (``""`` when valid).
``host-csv``
    A CSV with a header written by a script that polls the meter, e.g. the virtual lab's
    ``time_s,cp_f,d``: a time column (``time_s`` in seconds, or ISO 8601 time stamps under
    ``time``/``timestamp``, turned into POSIX seconds, or a time of day ``hh:mm:ss[.sss]``
    such as HIOKI IM3536's ``Time`` beside its ``Date``, turned into seconds from the first
    reading, a day added where the clock passes midnight) and value columns whose names give
    the function (``cp_f``/``cs_f`` with ``d``, ``rp_ohm``, ``rs_ohm``, ``q``, ``g_s``;
    ``_pf`` and ``_nf`` suffixes are converted). An optional ``status`` column is honoured.

Glossary: ``capacitance_f`` [F], ``dissipation`` [-], ``quality`` [-], ``resistance_ohm``
[Ω], ``conductance_s`` [S], plus ``time_s`` [s] where the file has times. The metadata's
``function`` is the E4980A function name (``"CPD"``, ``"CSD"``, ``"CPRP"``, ...) and
``circuit`` ``"parallel"`` or ``"series"``: Cp and Cs differ (see
:func:`stretchcap.measurement.series_capacitance`).
"""

from __future__ import annotations

import codecs
import io
import os
import re
import warnings
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import pandas as pd

from stretchcap import paper
from stretchcap.errors import InputFileError, StretchcapError, StretchcapWarning
from stretchcap.io._common import (
    OVERFLOW_LIMIT,
    UNITS,
    Buffer,
    Source,
    check_columns,
    check_times,
    decode,
    file_bytes,
    head_is_cut,
    head_text,
    is_overflow,
    masked_report,
    numeric_body,
    quote,
    read_bytes,
    si_factor,
    to_number,
)
from stretchcap.io.lcr_columns import (
    HEAD_LINES,
    Column,
    Layout,
    LcrFormat,
    column_of,
    infer_layout,
    parse_spec,
)
from stretchcap.io.tensile_vocabulary import CLOCK, clock_seconds
from stretchcap.measurement import impossible_capacitance_steps

__all__ = [
    "read_e4980",
    "parse_e4980",
    "sniff_e4980",
    "read_stretchsense",
    "parse_stretchsense",
    "sniff_stretchsense",
    "FUNCTIONS",
]

#: E4980A function → (glossary name of A, glossary name of B, circuit).
FUNCTIONS: dict[str, tuple[str, str, str]] = {
    "CPD": ("capacitance_f", "dissipation", "parallel"),
    "CPQ": ("capacitance_f", "quality", "parallel"),
    "CPG": ("capacitance_f", "conductance_s", "parallel"),
    "CPRP": ("capacitance_f", "resistance_ohm", "parallel"),
    "CSD": ("capacitance_f", "dissipation", "series"),
    "CSQ": ("capacitance_f", "quality", "series"),
    "CSRS": ("capacitance_f", "resistance_ohm", "series"),
}
STATUS_FLAGS = {
    -1: "no-data",
    1: "bridge-unbalanced",
    2: "adc-failure",
    3: "source-overload",
    4: "alc-unregulated",
}
# host-csv column name (lower case) → (glossary, function letter(s), factor to SI)
_HOST_COLUMNS: dict[str, tuple[str, str, float]] = {
    "cp_f": ("capacitance_f", "CP", 1.0),
    "cp_pf": ("capacitance_f", "CP", 1e-12),
    "cp_nf": ("capacitance_f", "CP", 1e-9),
    "cs_f": ("capacitance_f", "CS", 1.0),
    "cs_pf": ("capacitance_f", "CS", 1e-12),
    "cs_nf": ("capacitance_f", "CS", 1e-9),
    "d": ("dissipation", "D", 1.0),
    "q": ("quality", "Q", 1.0),
    "g_s": ("conductance_s", "G", 1.0),
    "rp_ohm": ("resistance_ohm", "RP", 1.0),
    "rs_ohm": ("resistance_ohm", "RS", 1.0),
}


def read_e4980(
    path: Source,
    function: str = "CPD",
    encoding: str | None = None,
    fmt: LcrFormat | None = None,
    interval_s: float | None = None,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a Keysight E4980A/AL log (record lines or a table with a header).

    Parameters
    ----------
    path : path-like
        The log file.
    function : str, default "CPD"
        The meter's function pair for record files, which do not name it (``"CPD"``,
        ``"CSD"``, ``"CPRP"``, ``"CPQ"``, ``"CPG"``, ``"CSQ"``, ``"CSRS"``); for a table, the
        circuit of a capacitance column that does not say (``Capacitance``). A table names
        its columns, and its names win.
    encoding : str, optional
        Text encoding (detected when not given).
    fmt : LcrFormat, optional
        The layout of the file (a manifest ``[formats.NAME]`` table) where it cannot be
        inferred.
    interval_s : float, optional
        Time between readings [s] of a log without a time column (USB front-panel logs);
        the readings are then timed from ``fmt.time_origin_s`` (default 0) on. Without it,
        ``fmt.interval_s`` or an ``interval`` line in the file's preamble is used.

    Returns
    -------
    data : pandas.DataFrame
        Glossary columns (module docstring), ``time_s`` [s] where the file has times or an
        interval is known, ``status`` and ``flag`` for record files (and tables with a status
        column).
    metadata : dict
        ``layout`` (``"records"`` or ``"host-csv"``), ``function``, ``circuit``,
        ``n_flagged``, ``time_origin`` (``"host clock"``, ``"posix"`` for wall-clock stamps,
        ``"time of day"`` for times of day (from the first reading), ``"interval"`` for
        times from the sample interval, or None when the file has no times), ``delimiter``,
        ``decimal``, ``header_line`` (1-based, None without names), ``columns`` (file name →
        glossary name), ``units`` (glossary → unit, as written or inferred), ``notes``.

    Raises
    ------
    InputFileError
        Empty or binary files, non-numeric values, unknown columns or functions, a time that
        goes back or repeats, a column that cannot be told: the file, the line (the header
        line quoted) and the manifest key that would settle it.
    """
    return parse_e4980(path, function=function, encoding=encoding, fmt=fmt, interval_s=interval_s)


def parse_e4980(
    source: Source,
    function: str = "CPD",
    encoding: str | None = None,
    fmt: LcrFormat | None = None,
    interval_s: float | None = None,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Parse an E4980A log from a path, an open file or the text. See :func:`read_e4980`."""
    with file_bytes(source) as (data, name):  # a long log is mapped, not read
        path = None if isinstance(data, bytes) else cast(os.PathLike, source)
        try:
            return _parse(data, name, function, encoding, fmt, interval_s, exact=False, path=path)
        except InputFileError:
            if not any(data.find(ch) >= 0 for ch in _ASCII_BREAKS_BYTES):
                raise
        # a vertical tab, form feed or separator code in the rows: read as text, split as Python
        return _parse(data, name, function, encoding, fmt, interval_s, exact=True)


def sniff_e4980(head: bytes) -> bool:
    """Whether a file whose first bytes are ``head`` may be an LCR log :func:`parse_e4980`
    reads: no NUL byte, and a digit in its first lines (a record, or a row of a table).

    False only for a file :func:`parse_e4980` refuses when it detects the encoding and
    infers the layout itself (no ``fmt``): it looks for a row of numbers in the first
    :data:`~stretchcap.io.lcr_columns.HEAD_LINES` lines, and refuses a NUL anywhere. True
    where the head ends before those lines do.

    Parameters
    ----------
    head : bytes
        The file's first bytes (:func:`stretchcap.io.formats.file_head`).
    """
    if b"\x00" in head:
        return False
    text = head_text(head)
    if re.search(r"\d", text):  # str patterns: the Unicode digits float() reads too
        return True
    return head_is_cut(head) and len(text.splitlines()) <= HEAD_LINES


def _parse(
    data: Buffer,
    name: str,
    function: str,
    encoding: str | None,
    fmt: LcrFormat | None,
    interval_s: float | None,
    exact: bool,
    path: os.PathLike | None = None,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """:func:`parse_e4980` of the bytes (or mapped file) ``data``; ``exact``: see
    :func:`_head`; ``path``: the file ``data`` maps."""
    header_line = fmt.header_line if fmt and fmt.header_line else 0
    text, lines, starts = _head(data, name, encoding, max(HEAD_LINES, header_line) + 2, exact)
    layout = infer_layout(lines, fmt, name)
    check_columns(len(layout.names), name, (layout.header or 0) + 1)  # before any is read
    interval = interval_s or (fmt.interval_s if fmt else None) or _file_interval(lines, layout)
    origin = fmt.time_origin_s if fmt else 0.0
    named = bool(fmt and isinstance(fmt.columns, list))
    first = layout.first_data
    # the rest, unsplit; pandas may read it from the file itself where the file is the text
    # (not decoded) and the lines before it hold no quote (pandas counts lines as Python)
    same = path is not None and text is data and not any('"' in line for line in lines[:first])
    body = _Body(text, starts[first] if first < len(lines) else len(text), path if same else None)
    if not named and (layout.header is None or _titled_records(layout.names)):
        return _records(body, name, function.upper(), layout, interval, origin)
    columns = _table_columns(layout, fmt, function.upper(), name)
    return _table(lines, body, name, layout, columns, interval, origin)


# Line breaks of str.splitlines that pandas' parser does not know (it knows \n, \r\n).
_ASCII_BREAKS = "\v\f\x1c\x1d\x1e"
_OTHER_BREAKS = _ASCII_BREAKS + "\x85\u2028\u2029"
_ASCII_BREAKS_BYTES = [ch.encode() for ch in _ASCII_BREAKS]
_ASCII_SUPERSETS = {"ascii", "utf-8", "utf-8-sig", "iso8859-1", "cp1250", "cp1252", "gbk"}
_LONE_CR_BYTES = re.compile(rb"\r(?!\n)")
_LONE_CR = re.compile(r"\r(?!\n)")
_NOT_SPACE_BYTES = re.compile(rb"\S")


@dataclass(frozen=True)
class _Body:
    """The data rows: ``text[start:]``, ``text`` the file's bytes (ASCII, read or mapped)
    or its text."""

    text: str | Buffer
    start: int
    path: os.PathLike | None = None  # the file ``text`` maps, byte for byte

    def source(self) -> tuple[Buffer, int]:
        """UTF-8 bytes and where the rows begin in them (ASCII bytes are not copied)."""
        if not isinstance(self.text, str):
            return self.text, self.start
        return self.text[self.start :].encode("utf-8"), 0


def _head(
    data: Buffer, name: str, encoding: str | None, n: int, exact: bool = False
) -> tuple[str | Buffer, list[str], list[int]]:
    """The first ``n`` lines of a log (``str.splitlines``) and where each begins: one pass
    over the head only, the rest is left to the parser.

    Returns the file as ASCII bytes or mapping (the common case: not decoded nor copied)
    or as text (decoded; its line breaks made ``\\n`` where it has breaks the parser would
    not see, or a lone ``\\r``), the lines (all of them in a shorter file) and their start
    offsets, with the offset after the last line appended. Bytes are only checked for such breaks in the
    head unless ``exact`` (the rows' parser refuses them: :func:`parse_e4980` then reads
    the file again, exactly).
    """
    text: str | Buffer = data
    ascii_ok = encoding is None or codecs.lookup(encoding).name in _ASCII_SUPERSETS
    odd = exact and any(data.find(ch) >= 0 for ch in _ASCII_BREAKS_BYTES)
    if not ascii_ok or not _is_ascii(data) or data.find(b"\x00") >= 0 or odd or _lone_cr(data):
        text, _ = decode(data if isinstance(data, bytes) else data[:], name, encoding)
    if not text or (text.isspace() if isinstance(text, str) else not _NOT_SPACE_BYTES.search(text)):
        raise InputFileError(name, "empty file")
    if isinstance(text, str) and (_lone_cr(text) or any(ch in text for ch in _OTHER_BREAKS)):
        end = "\n" if text.endswith(("\n", "\r")) else ""  # a last line without one may be cut
        text = "\n".join(text.splitlines()) + end
    size = 8192
    while True:
        pieces = text[:size].splitlines(keepends=True)
        if size >= len(text):
            break
        pieces.pop()  # may be cut (a \r\n split by the chunk's end too)
        if len(pieces) >= n:
            break
        size *= 4
    starts = [0]
    for piece in pieces[:n]:
        starts.append(starts[-1] + len(piece))
    head = text[: starts[-1]]
    if isinstance(head, bytes) and any(ch in head for ch in _ASCII_BREAKS_BYTES):
        return _head(data, name, encoding, n, exact=True)
    lines = head.splitlines() if isinstance(head, str) else head.decode("ascii").splitlines()
    return text, lines, starts


def _lone_cr(text: str | Buffer) -> bool:
    """Whether a ``\\r`` ends a line on its own (old Mac OS line ends)."""
    if isinstance(text, str):
        return "\r" in text and _LONE_CR.search(text) is not None
    return text.find(b"\r") >= 0 and _LONE_CR_BYTES.search(text) is not None


def _is_ascii(data: Buffer) -> bool:
    """``bytes.isascii`` of bytes or a mapped file (through a NumPy view, not copied)."""
    if isinstance(data, bytes):
        return data.isascii()
    return len(data) == 0 or int(np.frombuffer(data, dtype=np.uint8).max()) < 128


def _titled_records(names: list[str]) -> bool:
    """A record file with its title line (``Data A,Data B,Status[,BIN No.]``)."""
    low = [n.lower().replace(" ", "") for n in names]
    return len(low) >= 3 and low[:3] == ["dataa", "datab", "status"]


_INTERVAL = re.compile(
    r"interval\D{0,20}?([0-9]+(?:[.,][0-9]+)?(?:[eE][-+]?[0-9]+)?)\s*\(?(ms|s)?\b", re.I
)


def _file_interval(lines: list[str], layout: Layout) -> float | None:
    """A sample interval stated in the preamble (``Interval: 50 ms``, ``interval_s,0.05``)."""
    stop = layout.header if layout.header is not None else layout.first_data
    for line in lines[:stop]:
        m = _INTERVAL.search(line.replace("interval_s", "interval s"))
        if m:
            value = float(m.group(1).replace(",", "."))
            return value * (1e-3 if (m.group(2) or "s").lower() == "ms" else 1.0)
    return None


def _records(
    body: _Body, name: str, function: str, layout: Layout, interval: float | None, origin: float
) -> tuple[pd.DataFrame, dict[str, Any]]:
    if function not in FUNCTIONS:
        raise StretchcapError(
            f"invalid function selection {function!r}: expected one of {', '.join(FUNCTIONS)}"
        )
    first_line = layout.first_data + 1
    a_name, b_name, circuit = FUNCTIONS[function]
    source, start = body.source()
    df = numeric_body(
        source,
        name,
        start=start,
        path=body.path,
        first_line=first_line,
        names=["a", "b", "status", "bin"],
        encoding="utf-8",
        sep=layout.delimiter,
        decimal=layout.decimal,
        index_col=False,
    )
    if df["status"].isna().any():
        row = int(np.flatnonzero(df["status"].isna().to_numpy())[0])
        raise InputFileError(
            name, "record without STATUS field (need A,B,STATUS)", first_line + row
        )
    status = df["status"].to_numpy()
    if not np.all(np.isin(status, [0, *STATUS_FLAGS])):
        row = int(np.flatnonzero(~np.isin(status, [0, *STATUS_FLAGS]))[0])
        raise InputFileError(name, f"unknown STATUS {status[row]:g}", first_line + row)
    out = pd.DataFrame({a_name: df["a"], b_name: df["b"]})
    time = None
    if interval is not None:
        time = origin + interval * np.arange(len(out))
        out.insert(0, "time_s", time)
    out["status"] = status.astype(int)
    if df["bin"].notna().any():
        out["bin"] = df["bin"]
    out, counts = _apply_flags(out, [a_name, b_name], time)
    counts["truncated"] = df.attrs.get("truncated", 0)
    meta = _metadata(name, "records", function, circuit, out, None, counts)
    meta.update(_layout_meta(layout, {}, {}), time_origin="interval" if time is not None else None)
    return out, meta


def _apply_flags(
    df: pd.DataFrame, values: list[str], time: np.ndarray | None
) -> tuple[pd.DataFrame, dict[str, int]]:
    """Mask (NaN) readings that cannot be right; ``flag`` says why (``""`` when valid).

    In order: a non-zero STATUS, the overflow 9.9E37 in any value
    (:func:`~stretchcap.io._common.is_overflow`), a capacitance that is not > 0 or a value
    beyond the code in size (impossible), and (with times) a capacitance change no test could cause
    (:func:`stretchcap.measurement.impossible_capacitance_steps` at
    :data:`stretchcap.paper.READER_MAX_STRAIN_RATE`). A value already NaN counts as missing.
    Returns the data and the count of each.
    """
    has_status = "status" in df
    n = len(df)
    status = df["status"].to_numpy() if has_status else None
    bad_status = status != 0 if status is not None else np.zeros(n, dtype=bool)
    arrays = [df[column].to_numpy(dtype=float) for column in values]
    cap = df["capacitance_f"].to_numpy(dtype=float)
    # the common log, where nothing is wrong, in reductions: a NaN makes min and max NaN and
    # fails every comparison, as an overflow fails the bounds and C <= 0 the minimum
    limit = OVERFLOW_LIMIT  # is_overflow's rule as a reduction
    if not n or (cap.min() > 0 and all(v.max() < limit and v.min() > -limit for v in arrays)):
        none = np.zeros(n, dtype=bool)
        missing, over, impossible = none, none, none
    else:
        nan, coded, huge = (np.zeros(n, dtype=bool) for _ in range(3))
        for v in arrays:  # column by column, in place: no table-wide copies
            nan |= np.isnan(v)
            coded |= is_overflow(v)
            huge |= (v >= limit) | (v <= -limit)  # no abs() copy
        missing, over = ~bad_status & nan, ~bad_status & coded
        impossible = ~bad_status & ~over & ((cap <= 0) | huge)  # beyond the code: garbage
    bad = bad_status | over | impossible
    spike = np.zeros(n, dtype=bool)
    if time is not None:
        cap_ok = np.where(bad, np.nan, cap) if bad.any() else cap
        spike = impossible_capacitance_steps(cap_ok, time, paper.READER_MAX_STRAIN_RATE)
        bad |= spike
    counts = {
        "status": int(bad_status.sum()),
        "overflow": int(over.sum()),
        "impossible": int(impossible.sum()),
        "spike": int(spike.sum()),
        "missing": int(missing.sum()),
    }
    if not (has_status or bad.any()):
        return df, counts  # nothing to mask, no flag column
    for column, v in zip(values, arrays, strict=True):  # new columns: the parsed ones may be views
        df[column] = np.where(bad, np.nan, v)
    flag = np.full(len(df), "", dtype=object)
    for code, why in STATUS_FLAGS.items() if status is not None else ():
        flag[status == code] = why
    for mask, why in ((over, "overflow"), (impossible, "impossible"), (spike, "spike")):
        flag[mask] = why
    df["flag"] = flag
    return df, counts


# table column meaning → (glossary, E4980A function letters)
_GLOSSARY = {
    "cp": ("capacitance_f", "CP"),
    "cs": ("capacitance_f", "CS"),
    "d": ("dissipation", "D"),
    "q": ("quality", "Q"),
    "g": ("conductance_s", "G"),
    "rp": ("resistance_ohm", "RP"),
    "rs": ("resistance_ohm", "RS"),
}


def _table_columns(layout: Layout, fmt: LcrFormat | None, function: str, name: str) -> list[Column]:
    """What each column of a table holds: the format's word, else the header's."""
    line = (layout.header or 0) + 1
    given = fmt.columns if fmt is not None else {}
    if isinstance(given, list):
        where = f"formats.{fmt.name}.columns" if fmt else "columns"
        return [parse_spec(spec, where, name) for spec in given]
    out: list[Column | None] = [
        parse_spec(given[cell], f"formats.{fmt.name if fmt else ''}.columns", name)
        if cell in given
        else column_of(cell, name, line)
        for cell in layout.names
    ]
    unknown = [cell.lower() for cell, c in zip(layout.names, out, strict=True) if c is None]
    if unknown:
        raise _cannot_tell(name, layout, f"unknown column(s) {unknown}")
    return _circuit([c for c in out if c is not None], layout, function, name)


def _circuit(out: list[Column], layout: Layout, function: str, name: str) -> list[Column]:
    """One capacitance column; ``Capacitance`` and ``R`` given the circuit of ``function``."""
    caps = [c for c in out if c.meaning in ("cp", "cs", "c")]
    if len(caps) != 1:
        what = "no capacitance column" if not caps else f"{len(caps)} capacitance columns"
        raise _cannot_tell(name, layout, what)
    circuit = (
        caps[0].meaning if caps[0].meaning != "c" else ("cs" if function[:2] == "CS" else "cp")
    )
    return [
        Column(c.name, circuit, c.unit, c.factor)
        if c.meaning == "c"
        else Column(c.name, "r" + circuit[1], c.unit, c.factor)
        if c.meaning == "r"
        else c
        for c in out
    ]


def _cannot_tell(name: str, layout: Layout, what: str, key: str = "lcr_format") -> InputFileError:
    """The error for a log the reader cannot read alone: what was found and the key to set."""
    line = (layout.header or 0) + 1
    found = quote(layout.delimiter.join(layout.names)) if layout.names else "no header"
    fix = (
        "set the sample's lcr_interval_s [s] (or interval_s in its [formats.NAME] table)"
        if key == "lcr_interval_s"
        else "describe the file in a [formats.NAME] table of the manifest and set the "
        'sample\'s lcr_format = "NAME"'
    )
    return InputFileError(name, f"{what} (header {found}): {fix} (docs/manifest.md)", line)


def _table(
    lines: list[str],
    body: _Body,
    name: str,
    layout: Layout,
    columns: list[Column],
    interval: float | None,
    origin: float,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    first = layout.first_data
    keys = [f"c{j}" for j in range(len(columns))]
    time_key, kind = _time_column(lines[first], layout, keys, columns)
    source, start = body.source()
    used = [k for k, c in zip(keys, columns, strict=True) if c.meaning != "ignore"
            and (c.meaning not in ("time", "timestamp") or k == time_key)]  # fmt: skip
    df = numeric_body(
        source,
        name,
        start=start,
        path=body.path,
        first_line=first + 1,
        names=keys,
        encoding="utf-8",
        sep=layout.delimiter,
        decimal=layout.decimal,
        index_col=False,
        converters={time_key: str} if time_key is not None and kind != "seconds" else None,
        usecols=used if len(used) < len(keys) else None,  # usecols costs ≈ 1/3 of a parse
    )
    units: dict[str, str] = {}
    mapping: dict[str, str] = {}
    time_origin: str | None
    if time_key is not None:
        col = columns[keys.index(time_key)]
        time, time_origin = _times(df[time_key], col, kind, name, first + 1)
        mapping[col.name] = "time_s"
        units["time_s"] = col.unit or ("s" if kind == "seconds" else "clock")
    elif interval is not None:
        time, time_origin = origin + interval * np.arange(len(df)), "interval"
    else:
        raise _cannot_tell(name, layout, "no time column and no sample interval", "lcr_interval_s")
    check_times(np.asarray(time, float), name, first + 1)
    arrays = {"time_s": np.asarray(time, float)}  # the parsed columns, not copied
    letters = ""
    for key, col in zip(keys, columns, strict=True):
        if col.meaning not in _GLOSSARY:
            continue
        glossary, letter = _GLOSSARY[col.meaning]
        factor, unit = col.factor, col.unit
        if glossary == "capacitance_f" and unit is None:
            factor, unit = _capacitance_unit(df[key].to_numpy(float), col.name, name)
        arrays[glossary] = _to_si(df[key], factor)
        mapping[col.name], units[glossary] = glossary, unit or ""
        letters += letter
    function = letters if letters in FUNCTIONS or len(letters) == 2 else letters[:2]
    values = [c for c in arrays if c != "time_s"]
    status = [k for k, c in zip(keys, columns, strict=True) if c.meaning == "status"]
    if status:
        code = df[status[0]].to_numpy(dtype=float)
        arrays["status"] = np.where(np.isfinite(code), code, -1).astype(int)  # blank: no data
    out = pd.DataFrame(arrays, index=df.index, copy=False)
    out, counts = _apply_flags(out, values, arrays["time_s"])
    counts["truncated"] = df.attrs.get("truncated", 0)
    circuit = "series" if function.startswith("CS") else "parallel"
    meta = _metadata(name, "host-csv", function, circuit, out, time_origin, counts)
    meta.update(_layout_meta(layout, mapping, units))
    return out, meta


def _to_si(values: pd.Series, factor: float) -> np.ndarray:
    """A column's values times its factor to SI (no copy for a factor of 1); the overflow
    code stays the code (9.9E37 pF is no 9.9E25 F reading: :func:`_apply_flags` masks it)."""
    a = values.to_numpy(float)
    if factor == 1.0:
        return a
    return np.where(is_overflow(a), a, a * factor)


def _time_column(
    line: str, layout: Layout, keys: list[str], columns: list[Column]
) -> tuple[str | None, str]:
    """The key of the column the times are read from, and how its first cell (on ``line``)
    reads: ``"seconds"`` the first time column that holds a number (``time_s``: the host's
    clock), else ``"day"`` a time of day (:data:`CLOCK`, HIOKI's ``Time`` beside its
    ``Date``: it is read before any date or stamp column), else the first time column's
    ``"stamp"`` (a wall-clock stamp); (None, "") without a time column."""
    cells = [c.strip().strip('"') for c in line.split(layout.delimiter)]
    times = [j for j, c in enumerate(columns) if c.meaning in ("time", "timestamp")]
    first: dict[str, int | None] = {"seconds": None, "day": None}
    for j in reversed(times):
        cell = cells[j] if j < len(cells) else ""
        if to_number(cell, layout.decimal) is not None:
            first["seconds"] = j
        elif CLOCK.match(cell):
            first["day"] = j
    for kind, at in first.items():
        if at is not None:
            return keys[at], kind
    return (keys[times[0]], "stamp") if times else (None, "")


def _times(
    values: pd.Series, column: Column, kind: str, name: str, first_line: int
) -> tuple[np.ndarray, str]:
    """The times [s] of a time column read as :func:`_time_column` says, and their origin:
    ``"time of day"`` (seconds from the first reading, a day added where the clock passes
    midnight: :func:`~stretchcap.io.tensile_vocabulary.clock_seconds`), ``"posix"`` or
    ``"host clock"``."""
    if kind == "seconds":
        return _to_si(values, column.factor), "host clock"
    if kind == "stamp":
        return _stamp_seconds(values, name, first_line), "posix"
    time = clock_seconds(values)
    bad = np.flatnonzero(~np.isfinite(time))
    if bad.size:
        raise InputFileError(
            name,
            f"{column.name} {quote(values.iloc[bad[0]])} is not a time of day (hh:mm:ss)",
            first_line + int(bad[0]),
        )
    warnings.warn(
        f"{name}: {column.name} holds times of day (from {str(values.iloc[0]).strip()}), read "
        "as seconds from the first reading: the frame times must count from that reading too",
        StretchcapWarning,
        stacklevel=5,
    )
    return time, "time of day"


def _capacitance_unit(values: np.ndarray, column: str, name: str) -> tuple[float, str]:
    """F or pF for a capacitance column without a unit, from the median magnitude."""
    finite = np.abs(values[np.isfinite(values) & (values != 0)])
    median = float(np.median(finite)) if finite.size else float("nan")
    if median < paper.LCR_UNITLESS_FARAD_BELOW:
        factor, unit = 1.0, "F"
    elif median > paper.LCR_UNITLESS_PICOFARAD_ABOVE:
        factor, unit = 1e-12, "pF"
    else:
        raise InputFileError(
            name,
            f"capacitance column {column!r} has no unit and its median {median:g} could be "
            "F, nF or pF: give the unit in the header or in a [formats.NAME] table "
            "(lcr_format)",
        )
    warnings.warn(
        f"{name}: capacitance column {column!r} has no unit; read as {unit} from its "
        f"magnitude (median {median:.4g})",
        StretchcapWarning,
        stacklevel=4,
    )
    return factor, unit


def _stamp_seconds(col: pd.Series, name: str, first_line: int) -> np.ndarray:
    """Wall-clock stamps (ISO 8601, or LabVIEW ``YYYYMMDD-HHMMSS.mmm``) as POSIX seconds."""
    text = col.str.strip().str.strip('"')
    stamps = pd.to_datetime(text, errors="coerce", format="ISO8601")
    if stamps.isna().any():
        stamps = pd.to_datetime(text, errors="coerce", format="%Y%m%d-%H%M%S.%f")
    if stamps.isna().any():
        row = int(np.flatnonzero(stamps.isna().to_numpy())[0])
        raise InputFileError(
            name,
            f"time stamp {quote(col.iloc[row])} is not ISO 8601 nor YYYYMMDD-HHMMSS.mmm",
            first_line + row,
        )
    if stamps.dt.tz is not None:
        stamps = stamps.dt.tz_convert("UTC").dt.tz_localize(None)
    epoch = pd.Timestamp("1970-01-01")
    return (stamps - epoch).dt.total_seconds().to_numpy(float)


def _layout_meta(layout: Layout, mapping: dict[str, str], units: dict[str, str]) -> dict[str, Any]:
    return {
        "delimiter": layout.delimiter,
        "decimal": layout.decimal,
        "header_line": None if layout.header is None else layout.header + 1,
        "columns": mapping,
        "units": units,
    }


def _metadata(
    name: str,
    layout: str,
    function: str,
    circuit: str,
    df: pd.DataFrame,
    origin: str | None,
    counts: dict[str, int],
) -> dict[str, Any]:
    flagged = int((df["flag"] != "").sum()) if "flag" in df else 0
    masked, notes = masked_report(name, counts)
    return {
        "masked": masked,
        "notes": notes,
        "source": name,
        "layout": layout,
        "function": function,
        "circuit": circuit,
        "n_flagged": flagged,
        "time_origin": origin,
    }


# ---------------------------------------------------------------------------------------------
# StretchSense bench table


def read_stretchsense(path: Source) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a StretchSense bench calibration table (``StretchTesting.csv``).

    The file has one header ``test-IN-DE,mm,pf,mm,pf`` (names not unique) and one row per
    set length of a trial: the length and capacitance on the loading (IN) pass, then on the
    unloading (DE) pass.

    Returns
    -------
    data : pandas.DataFrame
        Tidy, one reading a row: ``trial`` (str, ``"T1"``...), ``direction``
        (``"loading"`` or ``"unloading"``), ``step`` (0-based position within the trial's
        pass), ``length_m`` [m], ``capacitance_f`` [F].
    metadata : dict
        ``source``, ``n_trials``, ``columns`` (the header as written).

    Raises
    ------
    InputFileError
        Not five columns, a non-numeric reading, a missing trial label.
    """
    return parse_stretchsense(path)


_STRETCHSENSE_UNITS = ("length", "capacitance", "length", "capacitance")


def sniff_stretchsense(head: bytes) -> bool:
    """Whether a file whose first bytes are ``head`` may be a StretchSense table: a first
    line of five fields whose second to fifth are a length, a capacitance, a length and a
    capacitance unit (``test-IN-DE,mm,pf,mm,pf``).

    False only for a file :func:`parse_stretchsense` refuses (it reads that header so).

    Parameters
    ----------
    head : bytes
        The file's first bytes (:func:`stretchcap.io.formats.file_head`).
    """
    lines = head_text(head).splitlines()
    if len(lines) <= 1 and head_is_cut(head):
        return True  # a first line longer than the head: undecided
    header = [c.strip() for c in lines[0].split(",")] if lines else []
    return len(header) == 5 and all(
        unit.strip().strip("()[]").strip().lower() in UNITS[kind]
        for kind, unit in zip(_STRETCHSENSE_UNITS, header[1:], strict=True)
    )


def parse_stretchsense(source: Source) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Parse a StretchSense table from a path, open file or text. See :func:`read_stretchsense`."""
    data, name = read_bytes(source)
    text, _ = decode(data, name)
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise InputFileError(name, "empty file", 1)
    header = [c.strip() for c in lines[0].split(",")]
    if len(header) != 5:
        raise InputFileError(
            name, f"expected 5 columns (trial, mm, pf, mm, pf), found {len(header)}", 1
        )
    factors = [
        si_factor(k, u, u, name, 1) for k, u in zip(_STRETCHSENSE_UNITS, header[1:], strict=True)
    ]
    try:
        df = pd.read_csv(
            io.StringIO(text),
            header=0,
            names=["trial", "l_in", "c_in", "l_de", "c_de"],
            dtype={"trial": str},
            index_col=False,
        )
    except (pd.errors.ParserError, ValueError) as exc:
        raise InputFileError(name, f"unreadable table: {exc}") from None
    if df.empty:
        raise InputFileError(name, "no data rows", 2)
    numbers = df.columns[1:]
    coerced = df[numbers].apply(pd.to_numeric, errors="coerce")
    bad = coerced.isna() & df[numbers].notna()
    missing = df["trial"].isna() | df["trial"].str.strip().eq("")
    if bad.to_numpy().any() or missing.any():
        row = int(np.flatnonzero(bad.any(axis=1).to_numpy() | missing.to_numpy())[0])
        raise InputFileError(name, "non-numeric reading or missing trial label", row + 2)
    df[numbers] = coerced * np.asarray(factors)
    df["trial"] = df["trial"].str.strip()
    df["step"] = df.groupby("trial", sort=False).cumcount()
    passes = [
        df[["trial", "step", length, cap]]
        .rename(columns={length: "length_m", cap: "capacitance_f"})
        .assign(direction=direction)
        for direction, length, cap in (("loading", "l_in", "c_in"), ("unloading", "l_de", "c_de"))
    ]
    tidy = pd.concat(passes, ignore_index=True)[
        ["trial", "direction", "step", "length_m", "capacitance_f"]
    ]
    metadata = {"source": name, "n_trials": int(df["trial"].nunique()), "columns": header}
    return tidy, metadata
