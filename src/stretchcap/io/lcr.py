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
    ``time``/``timestamp``, turned into POSIX seconds) and value columns whose names give
    the function (``cp_f``/``cs_f`` with ``d``, ``rp_ohm``, ``rs_ohm``, ``q``, ``g_s``;
    ``_pf`` and ``_nf`` suffixes are converted). An optional ``status`` column is honoured.

Glossary: ``capacitance_f`` [F], ``dissipation`` [-], ``quality`` [-], ``resistance_ohm``
[Ω], ``conductance_s`` [S], plus ``time_s`` [s] where the file has times. The metadata's
``function`` is the E4980A function name (``"CPD"``, ``"CSD"``, ``"CPRP"``, ...) and
``circuit`` ``"parallel"`` or ``"series"``: Cp and Cs differ (see
:func:`stretchcap.measurement.series_capacitance`).
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np
import pandas as pd

from stretchcap import paper
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io._common import (
    Source,
    check_times,
    decode,
    masked_report,
    numeric_body,
    quote,
    read_bytes,
    si_factor,
    to_number,
)
from stretchcap.measurement import impossible_capacitance_steps

__all__ = ["read_e4980", "parse_e4980", "read_stretchsense", "parse_stretchsense", "FUNCTIONS"]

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
OVERFLOW = 9.9e37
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
    path: Source, function: str = "CPD", encoding: str | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a Keysight E4980A/AL log (record lines or a host-timestamped CSV).

    Parameters
    ----------
    path : path-like
        The log file.
    function : str, default "CPD"
        The meter's function pair for record files, which do not name it (``"CPD"``,
        ``"CSD"``, ``"CPRP"``, ``"CPQ"``, ``"CPG"``, ``"CSQ"``, ``"CSRS"``). A host CSV
        names its columns, and its names win.
    encoding : str, optional
        Text encoding (detected when not given).

    Returns
    -------
    data : pandas.DataFrame
        Glossary columns (module docstring), ``time_s`` [s] for host CSVs, ``status`` and
        ``flag`` for record files (and host CSVs with a status column).
    metadata : dict
        ``layout`` (``"records"`` or ``"host-csv"``), ``function``, ``circuit``,
        ``n_flagged``, ``time_origin`` (``"host clock"``, ``"posix"`` for ISO stamps, or
        None when the file has no times).

    Raises
    ------
    InputFileError
        Empty or binary files, non-numeric values, unknown columns or functions, a time that
        goes back or repeats: the file, the line and the cause.
    """
    return parse_e4980(path, function=function, encoding=encoding)


def parse_e4980(
    source: Source, function: str = "CPD", encoding: str | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Parse an E4980A log from a path, an open file or the text. See :func:`read_e4980`."""
    data, name = read_bytes(source)
    text, enc = decode(data, name, encoding)
    lines = text.splitlines()
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise InputFileError(name, "empty file")
    cells = lines[first].split(",")
    if all(to_number(c) is not None for c in cells if c.strip()):
        return _records(text, name, function.upper(), first_line=1)
    names = [c.strip().strip('"').lower() for c in cells]
    if "status" in names and not {"time_s", "time", "timestamp"} & set(names):
        body = "\n".join(lines[first + 1 :])  # a titled record file: Data A,Data B,Status[,BIN]
        return _records(body, name, function.upper(), first_line=first + 2)
    return _host_csv(text, name, first, cells)


def _records(
    text: str, name: str, function: str, first_line: int
) -> tuple[pd.DataFrame, dict[str, Any]]:
    if function not in FUNCTIONS:
        raise StretchcapError(
            f"invalid function selection {function!r}: expected one of {', '.join(FUNCTIONS)}"
        )
    a_name, b_name, circuit = FUNCTIONS[function]
    df = numeric_body(
        text.encode("utf-8"),
        name,
        first_line=first_line,
        names=["a", "b", "status", "bin"],
        encoding="utf-8",
        sep=",",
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
    out["status"] = status.astype(int)
    if df["bin"].notna().any():
        out["bin"] = df["bin"]
    out, counts = _apply_flags(out, [a_name, b_name], None)
    counts["truncated"] = df.attrs.get("truncated", 0)
    return out, _metadata(name, "records", function, circuit, out, None, counts)


def _apply_flags(
    df: pd.DataFrame, values: list[str], time: np.ndarray | None
) -> tuple[pd.DataFrame, dict[str, int]]:
    """Mask (NaN) readings that cannot be right; ``flag`` says why (``""`` when valid).

    In order: a non-zero STATUS, the overflow 9.9E37 in any value, a capacitance that is not
    > 0, and (with times) a capacitance change no test could cause
    (:func:`stretchcap.measurement.impossible_capacitance_steps` at
    :data:`stretchcap.paper.READER_MAX_STRAIN_RATE`). A value already NaN counts as missing.
    Returns the data and the count of each.
    """
    status = df["status"].to_numpy() if "status" in df else np.zeros(len(df), dtype=int)
    vals = df[values].to_numpy(dtype=float)
    flag = np.array([STATUS_FLAGS.get(int(s), "") for s in status], dtype=object)
    bad_status = status != 0
    missing = ~bad_status & np.any(np.isnan(vals), axis=1)
    over = ~bad_status & np.any(np.abs(vals) >= OVERFLOW * 0.999, axis=1)
    flag[over] = "overflow"
    cap = df["capacitance_f"].to_numpy(dtype=float)
    impossible = ~bad_status & ~over & (cap <= 0)
    flag[impossible] = "impossible"
    bad = bad_status | over | impossible
    spike = np.zeros(len(df), dtype=bool)
    if time is not None:
        cap_ok = np.where(bad, np.nan, cap)
        spike = impossible_capacitance_steps(cap_ok, time, paper.READER_MAX_STRAIN_RATE)
        flag[spike] = "spike"
        bad |= spike
    df.loc[bad, values] = np.nan
    counts = {
        "status": int(bad_status.sum()),
        "overflow": int(over.sum()),
        "impossible": int(impossible.sum()),
        "spike": int(spike.sum()),
        "missing": int(missing.sum()),
    }
    if "status" in df or bad.any():
        df["flag"] = flag
    return df, counts


def _host_csv(
    text: str, name: str, first: int, header: list[str]
) -> tuple[pd.DataFrame, dict[str, Any]]:
    cols = [c.strip().lower() for c in header]
    time_col = next((c for c in cols if c in ("time_s", "time", "timestamp")), None)
    if time_col is None:
        raise InputFileError(name, f"no time column (time_s or timestamp) in {cols}", first + 1)
    unknown = [c for c in cols if c not in _HOST_COLUMNS and c not in (time_col, "status")]
    if unknown:
        raise InputFileError(
            name,
            f"unknown column(s) {unknown}: expected {sorted(_HOST_COLUMNS)} and a time",
            first + 1,
        )
    body = "\n".join(text.splitlines()[first + 1 :]).encode("utf-8")
    iso = time_col != "time_s" and not _numeric_first_cell(body)
    df = numeric_body(
        body,
        name,
        first_line=first + 2,
        names=cols,
        encoding="utf-8",
        sep=",",
        index_col=False,
        converters={time_col: str} if iso else None,
    )
    time = _iso_seconds(df[time_col], name, first + 2) if iso else df[time_col].astype(float)
    check_times(time.to_numpy(), name, first + 2)
    out = pd.DataFrame({"time_s": time.to_numpy()})
    letters = []
    for c in cols:
        if c in _HOST_COLUMNS:
            glossary, letter, factor = _HOST_COLUMNS[c]
            out[glossary] = df[c].to_numpy(dtype=float) * factor
            letters.append(letter)
    function = "".join(letters)
    if function not in FUNCTIONS:
        raise InputFileError(
            name, f"columns {cols} are not an E4980A function pair ({', '.join(FUNCTIONS)})", 1
        )
    values = [c for c in out.columns if c != "time_s"]
    if "status" in cols:
        code = df["status"].to_numpy(dtype=float)
        out["status"] = np.where(np.isfinite(code), code, -1).astype(int)  # blank: no data
    out, counts = _apply_flags(out, values, out["time_s"].to_numpy(float))
    counts["truncated"] = df.attrs.get("truncated", 0)
    origin = "posix" if iso else "host clock"
    circuit = FUNCTIONS[function][2]
    return out, _metadata(name, "host-csv", function, circuit, out, origin, counts)


def _numeric_first_cell(body: bytes) -> bool:
    line = next((ln for ln in body.decode("utf-8").splitlines() if ln.strip()), "")
    return to_number(line.split(",")[0]) is not None


def _iso_seconds(col: pd.Series, name: str, first_line: int) -> pd.Series:
    stamps = pd.to_datetime(col.str.strip(), errors="coerce", format="ISO8601")
    if stamps.isna().any():
        row = int(np.flatnonzero(stamps.isna().to_numpy())[0])
        raise InputFileError(
            name, f"time stamp {quote(col.iloc[row])} is not ISO 8601", first_line + row
        )
    if stamps.dt.tz is not None:
        stamps = stamps.dt.tz_convert("UTC").dt.tz_localize(None)
    epoch = pd.Timestamp("1970-01-01")
    return (stamps - epoch).dt.total_seconds()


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
        si_factor(k, u, u, name, 1)
        for k, u in zip(("length", "capacitance", "length", "capacitance"), header[1:], strict=True)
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
