"""Helpers shared by the readers: getting bytes, guessing encodings, units, numbers.

Not public API. Every function here raises :class:`~stretchcap.errors.InputFileError`
(naming the file and, where known, the line) for input it cannot make sense of.
"""

from __future__ import annotations

import io
import mmap
import os
import re
import unicodedata
import warnings
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from typing import IO, TYPE_CHECKING, Any, cast

import numpy as np

if TYPE_CHECKING:  # pandas is imported where it is used: the model file's path stays light
    import pandas as pd

from stretchcap import paper
from stretchcap.errors import InputFileError, InputReadError, StretchcapError, StretchcapWarning
from stretchcap.io._text import UTF16_BOMS, open_regular, quote, read_text  # noqa: F401 (the readers' helpers too)

Source = str | bytes | os.PathLike | IO[str] | IO[bytes]
Buffer = bytes | mmap.mmap  # a file's bytes, read or mapped (:func:`file_bytes`)

# Factors to SI, per kind of quantity. Keys are lower-case unit spellings as instruments write
# them (Bluehill writes "(sec)", Imada "N,mm").
UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "sec": 1.0, "secs": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0, "hr": 3600.0},
    "length": {
        "m": 1.0,
        "mm": 1e-3,
        "cm": 1e-2,
        "um": 1e-6,
        "µm": 1e-6,
        "μm": 1e-6,
        "in": 0.0254,
        "inch": 0.0254,
        "inches": 0.0254,
    },
    "force": {
        "n": 1.0,
        "kn": 1e3,
        "mn": 1e-3,
        "lbf": 4.4482216152605,
        "kgf": 9.80665,
        "gf": 9.80665e-3,
    },
    "strain": {"": 1.0, "mm/mm": 1.0, "in/in": 1.0, "m/m": 1.0, "%": 1e-2, "-": 1.0},
    "stress": {
        "pa": 1.0,
        "kpa": 1e3,
        "mpa": 1e6,
        "gpa": 1e9,
        "n/mm^2": 1e6,
        "n/mm²": 1e6,
        "n/mm2": 1e6,
        "psi": 6894.757293168,
        "ksi": 6894757.293168,
    },
    "count": {"": 1.0, "-": 1.0},
    "capacitance": {"f": 1.0, "pf": 1e-12, "nf": 1e-9, "uf": 1e-6, "µf": 1e-6, "ff": 1e-15},
    "resistance": {
        "ohm": 1.0,
        "ohms": 1.0,
        "ω": 1.0,  # Ω, lower-cased
        "kohm": 1e3,
        "kω": 1e3,
        "megohm": 1e6,  # not "MΩ": lower-cased it would read as mΩ
    },
    "conductance": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6},
    "ratio": {"": 1.0, "-": 1.0},
}


def si_factor(kind: str, unit: str, where: str, path: object, line: int | None = None) -> float:
    """Factor that converts a value in ``unit`` to SI for a quantity of ``kind``.

    Refuses, naming ``where`` (a column), a unit that is not one of ``kind``.
    """
    key = unit.strip().strip("()[]").strip().lower()
    table = UNITS[kind]
    if key not in table:
        known = ", ".join(sorted(k for k in table if k)) or "none"
        raise InputFileError(
            path, f"{where}: unit {unit!r} is not a {kind} unit (expected one of {known})", line
        )
    return table[key]


def name_of(source: Source) -> str:
    """A name for messages: the path, or ``<stream>``/``<text>``."""
    if isinstance(source, str | os.PathLike) and not _looks_like_text(source):
        return str(source)
    return getattr(source, "name", "<text>" if isinstance(source, str | bytes) else "<stream>")


def _looks_like_text(source: Any) -> bool:
    return isinstance(source, str) and ("\n" in source or "\r" in source)


def read_bytes(source: Source) -> tuple[bytes, str]:
    """The raw bytes of a path, an open file, or a text/bytes literal, and a name for messages.

    A ``str`` holding a line break is taken as the file's text; other strings are paths. An
    Excel workbook (``.xlsx``) comes back as the TAB-separated text of its first sheet
    (:mod:`stretchcap.io.spreadsheet`), so every reader parses a sheet as a text table.
    """
    name = name_of(source)
    if isinstance(source, bytes):
        return _as_text(source, name), name
    if _looks_like_text(source):
        return str(source).encode("utf-8"), name
    if isinstance(source, str | os.PathLike):
        try:
            with open_regular(source) as fh:  # a regular file, size-capped
                return _as_text(fh.read(), name), name
        except OSError as exc:
            raise InputReadError(name, f"cannot read: {exc.strerror or exc}") from None
    data = source.read()
    return (data.encode("utf-8") if isinstance(data, str) else _as_text(bytes(data), name)), name


def _as_text(data: bytes, name: str) -> bytes:
    """``data``, or the first sheet's text where it is an Excel workbook, or as UTF-8 where
    it is UTF-16 text with its byte-order mark (:func:`~stretchcap.io._text.utf16_as_utf8`)."""
    from stretchcap.io._text import utf16_as_utf8
    from stretchcap.io.spreadsheet import is_workbook, workbook_text

    if is_workbook(data):
        return workbook_text(data, name)
    utf8 = utf16_as_utf8(data, name)
    return data if utf8 is None else utf8


@contextmanager
def file_bytes(source: Source) -> Iterator[tuple[Buffer, str]]:
    """:func:`read_bytes`, but a file of :data:`stretchcap.paper.READER_MAP_BYTES` or more is
    mapped read-only (its pages are the page cache's, nothing is copied) for the ``with``
    block.

    A mapping has ``find``, ``rfind``, slicing (to bytes) and the buffer protocol, not the
    other methods of bytes.
    """
    mapped = None
    if isinstance(source, str | os.PathLike) and not _looks_like_text(source):
        try:
            with open_regular(source) as fh:
                if os.fstat(fh.fileno()).st_size >= paper.READER_MAP_BYTES:
                    mapped = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
        except (OSError, ValueError, InputFileError):
            mapped = None  # read_bytes names what is wrong
        if mapped is not None and (mapped[:4] == b"PK\x03\x04" or mapped[:2] in UTF16_BOMS):
            mapped.close()
            mapped = None
    if mapped is None:
        yield read_bytes(source)
        return
    try:
        yield mapped, name_of(source)
    finally:
        mapped.close()


SNIFF_BYTES = 65536
"""Bytes of a file's head that :func:`detect_encoding` reads, and that a format's sniff is
given (:func:`file_head` reads one more, so that a sniff can tell a cut head from a whole
file and the encoding it detects is the one detected from the whole file)."""


def file_head(path: str | os.PathLike) -> bytes:
    """The first :data:`SNIFF_BYTES` + 1 bytes of a file (all of a shorter one; of an Excel
    workbook, of its first sheet's text, :func:`read_bytes`): what the sniffs of
    :mod:`stretchcap.io.formats` look at. An unreadable file raises InputFileError, worded
    as the readers word it."""
    try:
        with open_regular(path) as fh:
            head = fh.read(SNIFF_BYTES + 1)
            if head.startswith((b"PK\x03\x04", *UTF16_BOMS)):  # a workbook, UTF-16: as text
                return read_bytes(path)[0][: SNIFF_BYTES + 1]
            return head
    except OSError as exc:
        raise InputReadError(name_of(path), f"cannot read: {exc.strerror or exc}") from None


def head_is_cut(head: bytes) -> bool:
    """Whether a :func:`file_head` is only the start of its file (the file goes on)."""
    return len(head) > SNIFF_BYTES


def head_text(head: bytes) -> str:
    """A :func:`file_head` as text for a sniff: decoded in the encoding a reader detects in
    the whole file, undecodable bytes replaced (a sniff never raises)."""
    return head.decode(detect_encoding(head), errors="replace")


def detect_encoding(data: bytes) -> str:
    """Guess the text encoding of an instrument file.

    UTF-8 (with or without BOM) when it decodes; otherwise the first of GBK, cp1250 and
    latin-1 whose decoding of the non-ASCII bytes reads most like letters. GBK is only a
    candidate when every run of bytes >= 0x80 has even length, as double-byte text has.
    Only the first :data:`SNIFF_BYTES` are looked at.
    """
    if data.startswith(b"\xef\xbb\xbf"):
        return "utf-8-sig"
    head = data[:SNIFF_BYTES]
    try:
        head.decode("utf-8")
        return "utf-8"
    except UnicodeDecodeError as exc:
        if exc.start >= len(head) - 3 and len(data) > len(head):
            return "utf-8"  # a multi-byte character cut by the sample's end
    runs = [len(m) for m in re.findall(rb"[\x80-\xff]+", head)]
    candidates = (["gbk"] if all(r % 2 == 0 for r in runs) else []) + ["cp1250", "latin-1"]
    best, best_score = "latin-1", -np.inf
    for enc in candidates:
        try:
            text = head.decode(enc)
        except UnicodeDecodeError:
            continue
        score = _letter_score(text)
        if score > best_score:
            best, best_score = enc, score
    return best


def _letter_score(text: str) -> float:
    """Fraction of non-ASCII bytes that decode into letters (CJK counts for its 2 bytes)."""
    covered = total = 0
    for ch in text:
        if ord(ch) < 128:
            continue
        width = 2 if ord(ch) >= 0x2E80 else 1
        total += width
        if unicodedata.category(ch).startswith("L") or ch in "°µ²³":
            covered += width
    return covered / total if total else 0.0


def decode(data: bytes, name: str, encoding: str | None = None) -> tuple[str, str]:
    """Decode ``data`` with ``encoding`` (detected when None); refuse binary garbage."""
    enc = encoding or detect_encoding(data)
    try:
        text = data.decode(enc)
    except (UnicodeDecodeError, LookupError) as exc:
        line = data[: getattr(exc, "start", 0)].count(b"\n") + 1
        raise InputFileError(name, f"not {enc} text: {exc}", line) from None
    if "\x00" in text:
        line = text[: text.index("\x00")].count("\n") + 1
        raise InputFileError(name, "binary content (a NUL byte): not a text file", line)
    return text, enc


_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


def to_number(text: str, decimal: str = ".", thousands: str | None = None) -> float | None:
    """A float for a number written with the given decimal and thousands marks, else None."""
    s = text.strip().strip('"').strip()
    if thousands:
        s = re.sub(rf"(?<=\d){re.escape(thousands)}(?=\d{{3}}(\D|$))", "", s)
    if decimal != ".":
        s = s.replace(decimal, ".")
    return float(s) if _NUMBER.match(s) else None


def numeric_body(
    source: Buffer,
    name: str,
    *,
    first_line: int,
    names: list[str],
    encoding: str,
    start: int = 0,
    path: str | os.PathLike | None = None,
    **read_csv_kwargs: Any,
) -> pd.DataFrame:
    """Parse a numeric table with pandas' C parser; refuse non-numeric cells by line.

    The table is ``source[start:]`` (bytes or a mapped file, read in place, not copied;
    a mapping is left at its end); ``first_line`` is the 1-based line in the file of its
    first row. A last row cut short (:func:`drop_truncated_row`) is dropped;
    ``attrs["truncated"]`` counts it. ``path``: the file ``source`` holds, byte for byte,
    whose ``first_line − 1`` lines before the table hold no quote: pandas then reads the
    rows from the path (its reader of a path parses in parallel), and anything else than a
    clean numeric table whose first row is ``source``'s (an error, a cut last row, a
    converter) is parsed from ``source`` instead, which names what is wrong.
    """
    import pandas as pd

    check_columns(len(names), name, first_line - 1 or None)
    source, truncated = drop_truncated_row(source, str(read_csv_kwargs.get("sep") or ","), start)
    df = None
    if path is not None and not truncated and not read_csv_kwargs.get("converters"):
        df = _parsed_from_path(path, source, start, first_line, names, encoding, read_csv_kwargs)
    try:
        if df is None:
            buffer = io.BytesIO(source) if isinstance(source, bytes) else cast(IO[bytes], source)
            buffer.seek(start)
            df = pd.read_csv(
                buffer,
                header=None,
                names=names,
                encoding=encoding,
                engine="c",
                skip_blank_lines=True,
                **read_csv_kwargs,
            )
    except pd.errors.EmptyDataError:
        raise InputFileError(name, "no data rows", first_line) from None
    except (pd.errors.ParserError, UnicodeDecodeError, ValueError) as exc:
        msg = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
        m = re.search(r"line (\d+)", msg)
        line = first_line + int(m.group(1)) - 1 if m else None
        msg = re.sub(r"(Error tokenizing data\. C error: )|( in line \d+)", "", msg)
        raise InputFileError(name, f"unreadable table: {msg}", line) from None
    if df.empty:
        raise InputFileError(name, "no data rows", first_line)
    df.attrs["truncated"] = truncated
    text_columns = set(read_csv_kwargs.get("converters") or {})
    for col in df.columns:
        if col not in text_columns and df[col].dtype.kind not in "fiub":
            bad = _first_non_numeric(df[col])
            raise InputFileError(
                name,
                f"column {col!r}: {quote(df[col].iloc[bad])} is not a number",
                _file_line(source[start:], bad, first_line),
            )
    return df


def _parsed_from_path(
    path: str | os.PathLike,
    source: Buffer,
    start: int,
    first_line: int,
    names: list[str],
    encoding: str,
    read_csv_kwargs: dict[str, Any],
) -> pd.DataFrame | None:
    """:func:`numeric_body`'s table read from ``path``, or None where it is not clean: a
    parse error, a column that is not numeric, or a first row that is not the first
    non-blank line of ``source[start:]``."""
    import pandas as pd

    try:
        df = pd.read_csv(
            path,
            header=None,
            names=names,
            encoding=encoding,
            engine="c",
            skip_blank_lines=True,
            skiprows=first_line - 1,
            **read_csv_kwargs,
        )
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, ValueError):
        return None
    if df.empty or any(df[c].dtype.kind not in "fiub" for c in df.columns):
        return None
    sep = str(read_csv_kwargs.get("sep") or ",")
    decimal = str(read_csv_kwargs.get("decimal") or ".")
    row = source[start : start + 65536].lstrip(b" \t\r\n").split(b"\n", 1)[0]
    cells = [to_number(c, decimal) for c in row.decode("ascii", "replace").split(sep)]
    used = read_csv_kwargs.get("usecols")
    if used is not None:
        cells = [c for n, c in zip(names, cells, strict=False) if n in used]
    first = df.iloc[0].to_numpy(dtype=float)
    if len(cells) < first.size:
        cells += [None] * (first.size - len(cells))
    want = np.array([np.nan if c is None else c for c in cells[: first.size]], dtype=float)
    if not np.allclose(first, want, rtol=1e-12, atol=0.0, equal_nan=True):
        return None
    return df


def _first_non_numeric(col: pd.Series) -> int:
    import pandas as pd

    as_num = pd.to_numeric(col, errors="coerce")
    bad = np.flatnonzero(as_num.isna().to_numpy() & col.notna().to_numpy())
    return int(bad[0]) if bad.size else 0


def _file_line(source: bytes, row: int, first_line: int) -> int:
    """1-based file line of data row ``row``, counting the non-blank lines of ``source``."""
    count = -1
    for i, raw in enumerate(source.splitlines()):
        if raw.strip():
            count += 1
        if count == row:
            return first_line + i
    return first_line + row


def check_times(
    times: np.ndarray,
    name: str,
    first_line: int,
    column: str = "time_s",
    allow_duplicates: bool = False,
    rows: Iterable[int] | None = None,
) -> None:
    """Refuse missing, decreasing (or, unless allowed, repeated) time stamps, naming the line.

    ``rows`` maps each value to its file line offset from ``first_line`` (default: consecutive).
    """
    t = np.asarray(times, dtype=float)
    step = np.diff(t)
    with np.errstate(over="ignore", invalid="ignore"):  # the common case, in reductions
        if np.isfinite(t.sum()) and (
            not step.size or (step.min() >= 0 if allow_duplicates else step.min() > 0)
        ):
            return  # nothing to name: a finite sum has no NaN or infinity in it
    finite = np.isfinite(t)
    wrong = step < 0 if allow_duplicates else step <= 0
    lines = np.arange(t.size) if rows is None else np.asarray(list(rows))
    nan = np.flatnonzero(~finite)
    if nan.size:
        raise InputFileError(
            name, f"{column}: missing or non-finite time", int(first_line + lines[nan[0]])
        )
    bad = np.flatnonzero(wrong)
    if bad.size:
        i = bad[0] + 1
        what = "goes back" if step[bad[0]] < 0 else "repeats"
        raise InputFileError(
            name, f"{column}: time {what} ({t[i - 1]:g} then {t[i]:g})", int(first_line + lines[i])
        )


def rename_map(columns: Iterable[str], glossary: Mapping[str, Iterable[str]]) -> dict[str, str]:
    """Map file column names to glossary names by keyword (first glossary entry that matches).

    A second column that maps to a name already taken gets ``_2``, ``_3``, ... appended;
    columns that match nothing become their lower-case, underscore-joined name.
    """
    out: dict[str, str] = {}
    taken: set[str] = set()
    for col in columns:
        low = col.strip().lower()
        target = next(
            (g for g, words in glossary.items() if any(w in low for w in words)),
            re.sub(r"\W+", "_", low).strip("_") or "column",
        )
        base, k = target, 2
        while target in taken:
            target, k = f"{base}_{k}", k + 1
        taken.add(target)
        out[col] = target
    return out


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_csv_table(path: str | os.PathLike) -> pd.DataFrame:
    """A small CSV as text cells, with a header (or a headerless column of numbers).

    Column names are stripped; a headerless file's columns are ``column 1``, ``column 2``,
    ...; ``attrs["first_data_line"]`` is the file line of the first row. Refuses an empty
    table. Cells stay text: :func:`numeric_column` turns a column into numbers.
    """
    import pandas as pd

    text = read_text(path, "utf-8-sig")
    first = text.lstrip().split("\n", 1)[0]
    check_columns(first.count(",") + 1, path, 1)  # before pandas parses a row
    headerless = bool(first) and all(_is_number(c) for c in first.split(","))
    if not headerless:
        check_header(first, path)
    try:
        table = pd.read_csv(
            io.StringIO(text), header=None if headerless else 0, dtype=str, skip_blank_lines=True
        )
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputFileError(path, f"not a CSV table: {exc}") from None
    if headerless:
        table.columns = [f"column {i + 1}" for i in range(table.shape[1])]
    if table.empty:
        raise InputFileError(path, "no data rows", line=2)
    table.columns = [str(c).strip() for c in table.columns]
    table.attrs["first_data_line"] = 1 if headerless else 2
    return table


SAME_QUANTITY = (("capacitance_pf", "capacitance_f"), ("strain", "length_mm"))
"""Columns of a small CSV that give one quantity (a capacitance in two units; a strain and
the length it is computed from): a table with two of one group is refused, as a reader
would silently read one and ignore the other."""


class HeaderError(InputFileError):
    """A header of :func:`read_csv_table` that names a column twice, or one quantity in
    two columns (:func:`check_header`)."""


def check_header(header: str, path: object) -> None:
    """Refuse a header line that repeats a column name (pandas would rename the second
    ``name.1``) or that has two columns of one quantity (:data:`SAME_QUANTITY`), naming
    both columns and their places."""
    import csv

    names = [c.strip() for c in next(csv.reader([header.rstrip("\r")]), [])]
    seen: dict[str, int] = {}
    for col, name in enumerate(names, start=1):
        if name and name in seen:
            raise HeaderError(
                path,
                f"column {quote(name)} appears twice (columns {seen[name]} and {col}): "
                "which one is meant? keep one",
                line=1,
            )
        seen.setdefault(name, col)
    for group in SAME_QUANTITY:
        both = [n for n in group if n in seen]
        if len(both) > 1:
            raise HeaderError(
                path,
                f"columns {quote(both[0])} and {quote(both[1])} give the same quantity "
                f"(columns {seen[both[0]]} and {seen[both[1]]}): keep one",
                line=1,
            )


def numeric_column(
    table: pd.DataFrame, col: str, path: str | os.PathLike, blank_is_nan: bool = False
) -> np.ndarray:
    """A column of :func:`read_csv_table` as floats.

    A non-numeric or infinite cell (and a blank one unless ``blank_is_nan``) raises
    InputFileError naming its line and value.
    """
    import pandas as pd

    raw = table[col]
    values = pd.to_numeric(raw.str.strip(), errors="coerce").to_numpy(float)
    blank = raw.isna().to_numpy() | (raw.str.strip() == "").to_numpy()
    bad = ~np.isfinite(values) & ~(blank & blank_is_nan)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        cell = raw.iloc[i]
        # pandas reads a cell that says nan (or NA, N/A) as missing, as it does a blank one
        missing = pd.isna(cell) or not cell.strip()
        what = "an empty or 'nan' cell" if missing else quote(cell.strip())
        raise InputFileError(
            path,
            f"column {col!r}: {what} is not a finite number",
            line=i + table.attrs["first_data_line"],
        )
    return values


_NUMERIC_BYTES = re.compile(rb'^[\s"+\-0-9.,eE]*$')
_TRUNCATION_ROWS = 200  # complete rows the last row's field widths are compared with


def drop_truncated_row(source: Buffer, sep: str = ",", start: int = 0) -> tuple[Buffer, int]:
    """``source`` without a last row cut short by an interrupted write, and 0 or 1.

    The table is ``source[start:]``; only its last :data:`_TRUNCATION_ROWS` rows are read. A
    last row without its line ending is cut short when it has fewer fields than the rows
    before it, or when its last field (where a write is cut) is shorter than every value of
    that column in the last :data:`_TRUNCATION_ROWS` rows (``21.316,1`` where the column's
    values have 12 characters). A row with its line ending, a row with a non-numeric field
    (the parser names it), or a file of one row is kept.
    """
    end = len(source)
    while end > start and source[end - 1] in b" \t":
        end -= 1
    if end == start or source[end - 1] in b"\n\r":
        return source, 0
    cut = source.rfind(b"\n", start, end)
    if cut < 0:
        return source, 0
    lo = cut
    for _ in range(_TRUNCATION_ROWS):  # the start of the last rows before the cut one
        lo = source.rfind(b"\n", start, lo)
        if lo < 0:
            break
    tail = source[max(lo + 1, start) : cut].splitlines()[-_TRUNCATION_ROWS:]
    before = [ln for ln in tail if ln.strip()]
    if not before:
        return source, 0
    bsep = sep.encode() if len(sep) == 1 else b","
    last = source[cut + 1 : end].rstrip(b"\r").split(bsep)
    if not all(_NUMERIC_BYTES.match(f) for f in last):
        return source, 0  # not a cut number: the parser names the bad cell
    rows = [ln.rstrip(b"\r").split(bsep) for ln in before]
    width = max(len(r) for r in rows)
    full = [r for r in rows if len(r) == width]
    if len(last) < width:
        return source[: cut + 1], 1
    shortest = min(len(r[width - 1].strip()) for r in full)
    if len(last[width - 1].strip()) < shortest:
        return source[: cut + 1], 1
    return source, 0


OVERFLOW = 9.9e37
"""The instruments' overflow code (SCPI's +∞; −9.9E37 is −∞ and 9.91E37 not-a-number): an
LCR meter, a DAQ or a tensile tester writes it where a reading is out of range."""

OVERFLOW_LIMIT = OVERFLOW * (1 - paper.OVERFLOW_RTOL)
"""The least size of the overflow code (:func:`is_overflow`); a value this large that is
not the code (beyond :data:`OVERFLOW_TOP`) is no measurement either: the readings and
uniaxial readers, the cycle and tensile readers refuse it naming its line or file, the LCR
reader masks it and the SCPI driver flags it as impossible."""

OVERFLOW_TOP = 9.91e37 * (1 + paper.OVERFLOW_RTOL)
"""The largest size of the overflow code: SCPI's not-a-number 9.91E37 (:func:`is_overflow`)."""


def is_overflow(values: Any, scales: Iterable[float] = (1.0,)) -> np.ndarray:
    """Which of ``values`` are an instrument's overflow code: from :data:`OVERFLOW_LIMIT` to
    :data:`OVERFLOW_TOP` in size, as written, or times one of ``scales`` (values already in
    SI from a file in kPa or MPa: ``scales=(1, 1e3, 1e6)``). The one rule of every reader
    and driver; NaN is not the code, and neither is a larger value (1e38: garbage)."""
    size = np.abs(np.asarray(values, dtype=float))
    out = np.zeros(size.shape, dtype=bool)
    for scale in scales:
        out |= (size >= OVERFLOW_LIMIT * scale) & (size <= OVERFLOW_TOP * scale)
    return out


def overflow_note(path: object, lines: Any, what: str = "reading(s)", where: str = "line") -> str:
    """The note of ``what`` left out as the overflow code, naming the file's ``lines`` (five
    at most; ``where``: what they count, ``"data row"`` for a table's rows)."""
    rows = np.asarray(lines)
    shown = ", ".join(str(int(r)) for r in rows[:5]) + (", …" if rows.size > 5 else "")
    return f"{path}: {rows.size} overflow (9.9E37) {what} left out ({where} {shown})"


MASK_KINDS = ("overflow", "status", "impossible", "spike", "missing", "truncated")
"""What a reader counts in ``metadata["masked"]``: the meter's overflow 9.9E37, a non-zero
STATUS, a physically impossible value, a change the test could not cause, a missing value,
and a last row cut short."""

_MASK_TEXT = {
    "overflow": "overflow (9.9E37) readings",
    "status": "readings with a non-zero STATUS",
    "impossible": "physically impossible readings",
    "spike": "readings changing faster than the test could",
    "missing": "missing (NaN) readings",
    "truncated": "last row cut short",
}


def masked_report(name: str, counts: Mapping[str, int]) -> tuple[dict[str, int], list[str]]:
    """The reader's ``masked`` counts (every kind, 0 included) and one note per kind found.

    Each note is also issued as a :class:`UserWarning` (the analysis copies a reader's
    warnings into the sample's notes).
    """
    masked = {kind: int(counts.get(kind, 0)) for kind in MASK_KINDS}
    notes = [
        f"{name}: {n} {_MASK_TEXT[kind]} masked"
        if kind != "truncated"
        else f"{name}: {_MASK_TEXT[kind]} dropped"
        for kind, n in masked.items()
        if n
    ]
    for note in notes:
        warnings.warn(note, StretchcapWarning, stacklevel=3)
    return masked, notes


_NAME_PUNCTUATION = " ._-#+()"


def check_columns(n: int, name: object, line: int | None = None) -> None:
    """Refuse a table of more than :data:`stretchcap.paper.MAX_COLUMNS` columns (counted on
    its header line, before any row is parsed)."""
    if n > paper.MAX_COLUMNS:
        raise InputFileError(name, f"{n} columns (limit {paper.MAX_COLUMNS})", line)


def check_name(value: object, where: str) -> str:
    """A design or sample name, refused unless it is a plain label.

    Allowed: letters (any script), digits, space and ``._-#+()``, as in ``13.01_seg9_#1``;
    refused: anything else (path separators, control characters, quotes), ``..``, a name
    that starts with ``.`` (``.`` itself, or a hidden file or folder once it is a path), an
    empty name and a leading or trailing space. ``where`` names the key in the message.
    """
    if not isinstance(value, str) or not value:
        raise StretchcapError(f"{where} = {quote(value)}: a name must be a non-empty string")
    if len(value) > paper.MAX_NAME_LENGTH:
        raise StretchcapError(
            f"{where} = {quote(value)}: {len(value)} characters (at most {paper.MAX_NAME_LENGTH})"
        )
    bad = next((ch for ch in value if not (ch.isalnum() or ch in _NAME_PUNCTUATION)), None)
    why = (
        f"character {bad!r} is not allowed (letters, digits, space and {_NAME_PUNCTUATION.strip()})"
        if bad is not None
        else "'..' is not allowed"
        if ".." in value
        else "a leading '.' is not allowed (the name would be a hidden or relative path)"
        if value.startswith(".")
        else "leading or trailing space"
        if value != value.strip()
        else None
    )
    if why is not None:
        raise StretchcapError(f"{where} = {quote(value)}: {why}")
    return value
