"""Tests of the E4980A and StretchSense readers.

The E4980A fixtures are written here, in the formats of the Keysight E4980A/AL User's Guide
(``:FETCh:IMPedance?`` ASCII records ``<A>,<B>,<STATUS>[,<BIN>]``, SN.NNNNNESNN numbers,
overflow 9.9E37) and of a polling script (``time_s,cp_f,d``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from _shared import shared_data
from stretchcap import paper
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io import parse_e4980, parse_stretchsense, read_e4980, read_stretchsense

FETCH = """\
+5.01234E-11,+1.23456E-03,+0
+5.01301E-11,+1.23501E-03,+0
+9.90000E+37,+9.90000E+37,+3
+5.01400E-11,+1.23612E-03,+4
+9.90000E+37,+1.20000E-03,+0
-1.00000E+00,-1.00000E+00,-1
+5.01502E-11,+1.23700E-03,+0
"""

USB_WITH_BIN = """\
+5.01234E-11,+1.00000E+07,+0,+1
+5.02234E-11,+1.00100E+07,+0,+2

+5.03234E-11,+1.00200E+07,+1,+0
"""

# readers issue each masked-reading note as a UserWarning (the analysis copies them into the
# sample's notes); tests that are not about the notes leave them out of the report
pytestmark = pytest.mark.filterwarnings("ignore:.*(masked|dropped):UserWarning")

HOST = "time_s,cp_f,d\n12.000,5.0123e-11,0.00123\n12.051,5.0130e-11,0.00124\n12.099,5.0141e-11,0.00125\n"


def test_fetch_records_flags():
    df, md = parse_e4980(FETCH)
    assert md["layout"] == "records" and md["function"] == "CPD" and md["circuit"] == "parallel"
    assert list(df.columns) == ["capacitance_f", "dissipation", "status", "flag"]
    assert df["flag"].tolist() == [
        "",
        "",
        "source-overload",
        "alc-unregulated",
        "overflow",
        "no-data",
        "",
    ]
    assert df["capacitance_f"].isna().tolist() == [False, False, True, True, True, True, False]
    assert md["n_flagged"] == 4
    assert_allclose(df["capacitance_f"].iloc[0], 5.01234e-11)


def test_usb_records_with_bin_and_function():
    df, md = parse_e4980(USB_WITH_BIN, function="cprp")
    assert md["function"] == "CPRP" and "resistance_ohm" in df and "bin" in df
    assert len(df) == 3 and df["flag"].iloc[2] == "bridge-unbalanced"
    _, md = parse_e4980(USB_WITH_BIN, function="CSD")
    assert md["circuit"] == "series"


def test_usb_records_with_title_line():
    df, md = parse_e4980("Data A,Data B,Status,BIN No.\n" + USB_WITH_BIN, function="CPRP")
    assert md["layout"] == "records" and len(df) == 3
    with pytest.raises(InputFileError, match="unknown STATUS 9") as exc:
        parse_e4980("Data A,Data B,Status\n+5.0E-11,+1.0E-03,+0\n+5.0E-11,+1.0E-03,+9\n")
    assert exc.value.line == 3


def test_unknown_function():
    with pytest.raises(StretchcapError, match="invalid function selection 'XYZ'"):
        parse_e4980(FETCH, function="xyz")


def test_host_csv(tmp_path):
    path = tmp_path / "lcr.csv"
    path.write_text(HOST)
    df, md = read_e4980(path)
    assert (
        md["layout"] == "host-csv" and md["function"] == "CPD" and md["time_origin"] == "host clock"
    )
    assert list(df.columns) == ["time_s", "capacitance_f", "dissipation"]
    assert_allclose(df["time_s"], [12.0, 12.051, 12.099])


def test_host_csv_iso_timestamps_and_picofarads():
    text = (
        "timestamp,cs_pf,d,status\n"
        "2024-03-01T10:00:00.000+01:00,50.10,0.0012,0\n"
        "2024-03-01T10:00:00.050+01:00,50.20,0.0013,3\n"
    )
    df, md = parse_e4980(text)
    assert md["function"] == "CSD" and md["time_origin"] == "posix"
    assert_allclose(np.diff(df["time_s"]), [0.05], atol=1e-6)  # float64 POSIX s: ~0.2 µs steps
    assert_allclose(df["time_s"].iloc[0], 1709283600.0)  # 09:00 UTC
    assert_allclose(df["capacitance_f"].iloc[0], 50.1e-12)
    assert df["flag"].tolist() == ["", "source-overload"]


@pytest.mark.parametrize(
    ("text", "match", "line"),
    [
        ("", "empty file", None),
        ("\n\n", "empty file", None),
        ("time_s,cp_f,d\n", "no data rows", 2),
        ("time_s,cp_f,d\n0,1e-11,0.1\n0,1e-11,0.1\n", "time repeats", 3),
        ("time_s,cp_f,d\n1,1e-11,0.1\n0.5,1e-11,0.1\n", "time goes back", 3),
        ("time_s,cp_f,d\n0,1e-11,0.1\n1,abc,0.1\n", "'abc' is not a number", 3),
        ("time_s,cp_f,x\n0,1e-11,0.1\n", r"unknown column\(s\) \['x'\]", 1),
        ("cp_f,d\n1e-11,0.1\n", "no time column", 1),
        ("time_s,cp_f,cs_f\n0,1e-11,1e-11\n", "2 capacitance columns", 1),
        ("+5.0E-11,+1.0E-03\n", "without STATUS", 1),
        ("+5.0E-11,+1.0E-03,+7\n", "unknown STATUS 7", 1),
        ("timestamp,cp_f,d\nyesterday,1e-11,0.1\n", "not ISO 8601", 2),
        (
            "Date,Time,Cp,D\n" + "x,10:15:00,1e-11,0.1\n" * 3 + "x,soon,1e-11,0.1\n",
            "'soon' is not a time of",
            5,
        ),
    ],
)
def test_bad_e4980(text, match, line):
    with pytest.raises(InputFileError, match=match) as exc:
        parse_e4980(text if text else b"")
    if line is not None:
        assert exc.value.line == line


def test_truncated_last_row_is_dropped_and_counted():
    # issue 10 item 9: a last row cut by an interrupted write is dropped, not read
    with pytest.warns(UserWarning, match="cut short"):
        df, md = parse_e4980(HOST + "12.150,5.01")
    assert len(df) == 3 and md["masked"]["truncated"] == 1


def _stretchsense() -> Path:
    return shared_data("stretchsense", "StretchTesting.csv")


def test_stretchsense_tidy():
    df, md = read_stretchsense(_stretchsense())
    assert md["n_trials"] == 20 and md["columns"] == ["test-IN-DE", "mm", "pf", "mm", "pf"]
    assert len(df) == 160 and set(df["direction"]) == {"loading", "unloading"}
    assert_allclose(df["length_m"].agg(["min", "max"]), [10.0e-3, 16.0e-3])
    assert_allclose(df["capacitance_f"].agg(["min", "max"]), [220.3e-12, 333.0e-12])
    # SOURCE.md: OLS over all 160 pairs ≈ 18.12 pF/mm, intercept ≈ 40.3 pF
    slope, intercept = np.polyfit(df["length_m"] * 1e3, df["capacitance_f"] * 1e12, 1)
    assert_allclose(slope, 18.12, atol=0.01)
    assert_allclose(intercept, 40.3, atol=0.1)
    first = df[(df.trial == "T1") & (df.direction == "loading") & (df.step == 0)]
    assert_allclose(first["capacitance_f"], [220.7e-12])


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty file"),
        ("a,b,c\n1,2,3\n", "expected 5 columns"),
        ("test-IN-DE,mm,pf,mm,pf\n", "no data rows"),
        ("test-IN-DE,mm,pf,mm,pf\nT1,10,x,10,220\n", "non-numeric"),
        ("test-IN-DE,mm,N,mm,pf\nT1,10,220,10,220\n", "not a capacitance unit"),
    ],
)
def test_bad_stretchsense(text, match):
    with pytest.raises(InputFileError, match=match):
        parse_stretchsense(text if text else b"")


def _host_rows(n: int = 60) -> list[str]:
    return [f"{0.05 * i:.3f},{(60 + 0.05 * i) * 1e-12:.6e},0.0021" for i in range(n)]


@pytest.mark.parametrize(
    ("value", "kind"),
    [("9.9E37", "overflow"), ("-6.0e-11", "impossible"), ("0", "impossible"),
     ("6.0e-10", "spike"), ("NaN", "missing")],
)  # fmt: skip
def test_host_csv_masks_and_counts_one_bad_reading(value, kind):
    # issue 10 item 3: the overflow, C <= 0 and a step no test could cause (x10 in 50 ms at
    # the reader's 1000 %/s, gauge factor 5, margin 3) are NaN, counted and noted
    rows = _host_rows()
    cells = rows[30].split(",")
    cells[1] = value
    rows[30] = ",".join(cells)
    with pytest.warns(UserWarning, match="masked"):
        df, md = parse_e4980("time_s,cp_f,d\n" + "\n".join(rows) + "\n")
    assert np.isnan(df["capacitance_f"].iloc[30]) and df["capacitance_f"].notna().sum() == 59
    assert md["masked"][kind] == 1 and sum(md["masked"].values()) == 1
    assert len(md["notes"]) == 1 and str(md["masked"][kind]) in md["notes"][0]
    if kind != "missing":
        assert df["flag"].iloc[30] == kind


def test_clean_host_csv_masks_nothing():
    df, md = parse_e4980("time_s,cp_f,d\n" + "\n".join(_host_rows()) + "\n")
    assert md["notes"] == [] and not any(md["masked"].values()) and "flag" not in df


@pytest.mark.parametrize("cut", [True, False])
@pytest.mark.parametrize("newline", ["\n", "\r\n", "\f"])
@pytest.mark.parametrize("layout", ["host-csv", "records"])
def test_mapped_log_reads_as_the_read_one(tmp_path, monkeypatch, newline, layout, cut):
    # a long log is mapped, not read into memory (paper.READER_MAP_BYTES), and pandas reads
    # its rows from the path where it can: the same table, flags, counts and notes as the
    # file read whole; overflow, STATUS, C <= 0, a spike, NaN and a last row cut short are
    # all caught
    if layout == "host-csv":
        rows = [r + ",0" for r in _host_rows(400)]
        for i, value in ((30, "9.9E37"), (60, "-6.0e-11"), (90, "6.0e-10"), (120, "NaN")):
            cells = rows[i].split(",")
            cells[1] = value
            rows[i] = ",".join(cells)
        rows[150] = rows[150][:-1] + "3"  # status: source overloaded
        text = "# bench 1" + newline * 2 + "time_s,cp_f,d,status" + newline + newline.join(rows)
        text += newline + ("20.000,6.0" if cut else "")
    else:
        text = FETCH.replace("\n", newline) * 50 + ("+5.01234E-11,+1.2" if cut else "")
    path = tmp_path / "lcr.csv"
    path.write_bytes(text.encode())
    results = []
    for threshold in (1, 10**12):  # mapped, read
        monkeypatch.setattr(paper, "READER_MAP_BYTES", threshold)
        with pytest.warns(UserWarning):
            results.append(read_e4980(path))
    (mapped, mapped_meta), (read, read_meta) = results
    pd.testing.assert_frame_equal(mapped, read)
    assert mapped_meta == read_meta and mapped_meta["masked"]["truncated"] == int(cut)
    assert mapped_meta["masked"]["status"] > 0 and mapped_meta["masked"]["overflow"] > 0
    if layout == "host-csv":
        assert all(mapped_meta["masked"][k] == 1 for k in ("impossible", "spike", "missing"))


def test_mapped_log_not_ascii_and_empty(tmp_path, monkeypatch):
    # the mapped path decodes a log that is not ASCII and refuses an empty one, as the read one
    monkeypatch.setattr(paper, "READER_MAP_BYTES", 1)
    path = tmp_path / "lcr.csv"
    path.write_bytes(("time_s,cp_pf,d\n" + "\n".join(
        f"{0.05 * i:.3f},{60 + 0.05 * i:.3f},0.0021" for i in range(20)) + "\n# µ\n").encode("latin-1"))  # fmt: skip
    with pytest.raises(InputFileError, match="not a number"):
        read_e4980(path)
    path.write_bytes(b" \n\n ")
    with pytest.raises(InputFileError, match="empty file"):
        read_e4980(path)


def test_a_header_over_the_column_limit_is_refused_by_its_count(tmp_path):
    """docs/exit-codes.md: '… N columns (limit 1000)', not a line listing ~1000 names."""
    names = ["time_s", "cp_f", "d"] + [f"x{i}" for i in range(paper.MAX_COLUMNS - 2)]
    path = tmp_path / "wide.csv"
    path.write_text(",".join(names) + "\n" + ",".join(["0"] * len(names)) + "\n")
    with pytest.raises(InputFileError, match=r"line 1: 1001 columns \(limit 1000\)") as exc:
        read_e4980(path)
    assert "x500" not in str(exc.value)
