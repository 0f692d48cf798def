"""Issue 11 item 1: the LCR reader infers other labs' layouts; a format table where it cannot.

Expected values are the numbers written into each small log (exact, rel 1e-12), the
Keysight E4980A status codes, and the real Imada frame-time file (153 times, 144 frames,
``../shared/data/imada_ut/SOURCE.md``).
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
from numpy.testing import assert_allclose

from _shared import shared_data
from stretchcap.errors import InputFileError, StretchcapError, StretchcapWarning
from stretchcap.io.frames import read_frame_times, scan_folder
from stretchcap.io.lcr import parse_e4980
from stretchcap.io.lcr_columns import column_of, lcr_format
from stretchcap.io.manifest import parse_manifest

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")
CP = [65.41699e-12, 65.34537e-12, 65.36352e-12, 65.4e-12]
D = [0.002455, 0.002414, 0.002422, 0.0024]


@pytest.mark.parametrize(
    ("header", "meaning", "factor"),
    [
        ("Cp", "cp", 1.0),
        ("CP", "cp", 1.0),
        ("Cp [F]", "cp", 1.0),
        ("Cp(pF)", "cp", 1e-12),
        ("C / nF", "c", 1e-9),
        ("cp_pf", "cp", 1e-12),
        ("Capacitance", "c", 1.0),
        ("Dissipation", "d", 1.0),
        ("Rp [kOhm]", "rp", 1e3),
        ("Status", "status", 1.0),
        ("Time (ms)", "time", 1e-3),
        ("time_s", "time", 1.0),
        ("Timestamp", "timestamp", 1.0),
        ("Frequency [Hz]", "ignore", 1.0),
    ],
)
def test_column_names_as_loggers_write_them(header, meaning, factor):
    col = column_of(header, "<t>", 1)
    assert col is not None and col.meaning == meaning and col.factor == factor


def _log(rows: list[str], header: str, sep: str = ",", preamble: tuple[str, ...] = ()) -> str:
    return "\n".join([*preamble, header, *rows]) + "\n"


def _rows(sep: str, comma: bool = False, cp_scale: float = 1.0) -> list[str]:
    out = []
    for i, (c, d) in enumerate(zip(CP, D, strict=True)):
        cells = [f"{0.05 * i:.2f}", repr(c * cp_scale), repr(d)]
        out.append(sep.join(x.replace(".", ",") if comma else x for x in cells))
    return out


@pytest.mark.parametrize(
    ("text", "delimiter", "decimal", "header_line"),
    [
        (_log(_rows("\t"), "Time\tCp\tD"), "\t", ".", 1),
        (_log(_rows(";", comma=True), "Zeit [s];Cp [F];D"), ";", ",", 1),
        (_log(_rows(",", cp_scale=1e12), "t (s),Cp(pF),D"), ",", ".", 1),
        (
            _log(_rows(","), "time_s,cp_f,d", preamble=("E4980A", "f,1000,Hz", "V,1,V", "", "x")),
            ",",
            ".",
            6,
        ),
    ],
)
def test_layouts_read_to_the_same_numbers(text, delimiter, decimal, header_line):
    df, md = parse_e4980(text)
    assert (md["delimiter"], md["decimal"], md["header_line"]) == (delimiter, decimal, header_line)
    assert md["function"] == "CPD" and md["time_origin"] == "host clock"
    assert_allclose(df["capacitance_f"], CP, rtol=1e-12)
    assert_allclose(df["dissipation"], D, rtol=1e-12)
    assert_allclose(df["time_s"], [0, 0.05, 0.1, 0.15], rtol=1e-12)


def test_unitless_capacitance_from_its_magnitude_with_a_note():
    with pytest.warns(UserWarning, match=r"no unit; read as pF from its magnitude"):
        df, md = parse_e4980(_log(_rows(",", cp_scale=1e12), "Time,Capacitance,D"))
    assert md["units"]["capacitance_f"] == "pF" and md["circuit"] == "parallel"
    assert_allclose(df["capacitance_f"], CP, rtol=1e-12)
    with pytest.warns(UserWarning, match="read as F"):
        parse_e4980(_log(_rows(","), "Time,Capacitance,D"))


def test_unitless_capacitance_that_cannot_be_told_is_refused():
    with pytest.raises(InputFileError, match=r"could be F, nF or pF.*lcr_format"):
        parse_e4980(_log(_rows(",", cp_scale=1e9), "Time,Capacitance,D"))  # 0.065 nF


def test_wall_clock_timestamps_become_posix_seconds():
    rows = [
        f"2026-03-02T10:15:{i:02d}.500,{c!r},{d!r}"
        for i, (c, d) in enumerate(zip(CP, D, strict=True))
    ]
    df, md = parse_e4980(_log(rows, "Timestamp,Cp,D"))
    assert md["time_origin"] == "posix"
    assert_allclose(np.diff(df["time_s"]), 1.0, rtol=1e-9)
    rows = [
        f"20260302-101500.{i}00\t{c!r}\t{d!r}" for i, (c, d) in enumerate(zip(CP, D, strict=True))
    ]
    df, _ = parse_e4980(_log(rows, "Time\tCp\tD"))
    assert_allclose(np.diff(df["time_s"]), 0.1, atol=1e-6)  # POSIX s: float64 ~2e-7 s


def test_a_time_of_day_beside_a_date_is_seconds_from_the_first_reading_past_midnight():
    # HIOKI IM3536's USB log: Date, Time (of day), Cp[F], D; the clock passes midnight
    clock = ["23:59:58.500", "23:59:59.500", "00:00:00.500", "00:00:01.500"]
    days = ["2026/03/02"] * 2 + ["2026/03/03"] * 2
    rows = [f"{day},{t},{c!r},{d!r}" for day, t, c, d in zip(days, clock, CP, D, strict=False)]
    with pytest.warns(StretchcapWarning, match=r"times of day \(from 23:59:58.500\).*frame"):
        df, md = parse_e4980("Date,Time,Cp[F],D\n" + "\n".join(rows) + "\n")
    assert md["time_origin"] == "time of day" and md["columns"]["Time"] == "time_s"
    assert_allclose(df["time_s"], [0.0, 1.0, 2.0, 3.0])
    assert_allclose(df["capacitance_f"], CP[:4])


def test_a_numeric_seconds_column_wins_over_a_time_of_day():
    clock = ["23:59:58.500", "23:59:59.500", "00:00:00.500", "00:00:01.500"]
    rows = [f"{10.5 + i},{t},{c!r},{d!r}" for i, (t, c, d) in enumerate(zip(clock, CP, D,
                                                                           strict=True))]  # fmt: skip
    df, md = parse_e4980("time_s,clock,cp_f,d\n" + "\n".join(rows) + "\n")
    assert md["time_origin"] == "host clock" and md["columns"]["time_s"] == "time_s"
    assert_allclose(df["time_s"], [10.5, 11.5, 12.5, 13.5])
    # the time of day still wins over a date column, whichever comes first
    rows = [f"{t},2026/03/02,{c!r},{d!r}" for t, c, d in zip(clock, CP, D, strict=True)]
    with pytest.warns(StretchcapWarning, match=r"times of day"):
        df, md = parse_e4980("Time,Date,Cp[F],D\n" + "\n".join(rows) + "\n")
    assert md["time_origin"] == "time of day"
    assert_allclose(df["time_s"], [0.0, 1.0, 2.0, 3.0])


def test_usb_records_timed_from_an_interval():
    records = "".join(f"{c!r},{d!r},0\n" for c, d in zip(CP, D, strict=True))
    df, md = parse_e4980(records, interval_s=0.05)
    assert md["layout"] == "records" and md["time_origin"] == "interval"
    assert_allclose(df["time_s"], [0, 0.05, 0.1, 0.15])
    df, md = parse_e4980(records)  # no interval: no times, as before
    assert "time_s" not in df and md["time_origin"] is None


def test_interval_read_from_the_preamble():
    text = _log(
        [",".join(r.split(",")[1:]) for r in _rows(",")], "Cp,D", preamble=("Interval: 50 ms",)
    )
    df, md = parse_e4980(text)
    assert md["time_origin"] == "interval"
    assert_allclose(df["time_s"], [0, 0.05, 0.1, 0.15])


def test_no_time_and_no_interval_names_the_header_and_the_key():
    text = _log([",".join(r.split(",")[1:]) for r in _rows(",")], "Cp,D")
    with pytest.raises(InputFileError, match=r"line 1: no time column.*'Cp,D'.*lcr_interval_s"):
        parse_e4980(text)


def test_unknown_column_names_the_header_and_the_format_key():
    with pytest.raises(InputFileError, match=r"unknown column\(s\) \['kanal'\].*lcr_format"):
        parse_e4980(_log(_rows(","), "t,Kanal,D"))


def test_format_table_settles_what_inference_cannot():
    fmt = lcr_format("bench", {"columns": {"Kanal": "cp pF"}, "decimal": ","})
    df, md = parse_e4980(_log(_rows(";", True, 1e12), "t;Kanal;D"), fmt=fmt)
    assert_allclose(df["capacitance_f"], CP, rtol=1e-12)
    headerless = lcr_format(
        "usb", {"header_line": 0, "columns": ["cp F", "d", "status"], "interval_s": 0.1}
    )
    records = "".join(f"{c!r};{d!r};0\n" for c, d in zip(CP, D, strict=True))
    df, md = parse_e4980(records, fmt=headerless)
    assert_allclose(df["time_s"], [0, 0.1, 0.2, 0.3])
    assert_allclose(df["dissipation"], D)


@pytest.mark.parametrize(
    ("table", "match"),
    [
        ({"delimiter": "|"}, "expected , ; or tab"),
        ({"colums": {}}, "unknown key"),
        ({"columns": {"x": "voltage V"}}, "expected one of"),
        ({"interval_s": -1.0}, "must be > 0"),
    ],
)
def test_bad_format_tables(table, match):
    with pytest.raises(StretchcapError, match=match):
        lcr_format("x", table)


MANIFEST = """
schema_version = 1
name = "t"
[designs.d]
length_mm = 100.0
width_mm = 10.0
thickness_mm = 0.6
eps_r = 3.0
[[samples]]
id = "s1"
design = "d"
l0_mm = 110.0
tensile = "t.csv"
lcr = "l.csv"
lcr_interval_s = 0.05
lcr_format = "{fmt}"
[formats.usb]
delimiter = "tab"
columns = {{ "C" = "cp pF" }}
"""


def test_manifest_keys_reach_the_sample():
    campaign, _ = parse_manifest(textwrap.dedent(MANIFEST.format(fmt="usb")), check_files=False)
    sample = campaign.samples[0]
    assert sample.lcr_interval_s == 0.05
    assert sample.lcr_format is not None and sample.lcr_format.delimiter == "\t"
    with pytest.raises(InputFileError, match=r"lcr_format = 'other': no \[formats.other\]"):
        parse_manifest(textwrap.dedent(MANIFEST.format(fmt="other")), check_files=False)


def test_imada_frame_numbers_map_to_files_in_natural_order():
    times_file = shared_data("imada_ut", "img_png/_image_times.txt")
    df, md = read_frame_times(times_file, frames=times_file.parent)
    files = [p.name for p in scan_folder(times_file.parent)]
    # SOURCE.md: 153 times for 144 frames; times beyond the last frame are left out
    assert md["n_frames"] == 144 and md["unmatched"] == 9
    assert list(df["frame"]) == files and df["frame"].iloc[11] == "Cam_00012.png"
    assert df["time_s"].iloc[0] == pytest.approx(-9.886074e-2, rel=1e-12)


@pytest.mark.parametrize("suffix", [".bmp", ".jpg", ".tif"])
def test_scan_folder_finds_bmp_jpeg_tiff(tmp_path, suffix):
    import cv2

    for k in (10, 2):
        cv2.imwrite(str(tmp_path / f"f_{k}{suffix}"), np.full((8, 8), 100, np.uint8))
    assert [p.name for p in scan_folder(tmp_path)] == [f"f_2{suffix}", f"f_10{suffix}"]
