"""Tests of the Bluehill reader on the real fixtures in ../shared/data/bluehill and on bad input."""

from __future__ import annotations

import io
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from _shared import shared_data
from stretchcap.errors import InputFileError
from stretchcap.io import parse_bluehill, read_bluehill

# rows, time span, max load, extra checks: shared/data/bluehill/SOURCE.md
FIXTURES = [
    ("en-as627.csv", 202, 100.0, 22840.0, "utf-8", ","),
    ("pl-rychlowski.csv", 460, 44.694, 7746.60889, "cp1250", ";"),
    ("zh-qiu-cyclic.csv", 24679, 2457.916, 41.42487, "gbk", ","),
    ("en-pymechtest-tens-yield-1.csv", 279, 46.462, 3802.00708, "utf-8", ","),
    ("en-pymechtest-no-ids-1.csv", 279, 46.462, 3802.00708, "utf-8", ","),
    ("en-pymechtest-tens-yield-3.csv", 185, 35.072, 2916.58789, "utf-8", ","),
    ("en-pymechtest-tens-no-yield-2.csv", 1066, 126.44, 14812.69629, "utf-8", ","),
]


@pytest.mark.parametrize(("name", "rows", "t_end", "max_load", "encoding", "sep"), FIXTURES)
def test_fixture_shape_and_ranges(name, rows, t_end, max_load, encoding, sep):
    df, md = read_bluehill(shared_data("bluehill", name))
    assert len(df) == rows
    assert md["encoding"] == encoding and md["delimiter"] == sep
    assert {"time_s", "extension_m", "load_n"} <= set(df.columns)
    assert df["time_s"].iloc[0] == 0.0
    # values are printed with 3-5 decimals in the files: compare to that resolution
    assert_allclose(df["time_s"].iloc[-1], t_end, atol=1e-9)
    assert_allclose(df["load_n"].max(), max_load, rtol=1e-6)
    assert all(df[c].dtype == float for c in df.columns)


def test_as627_units_and_results():
    df, md = read_bluehill(shared_data("bluehill", "en-as627.csv"))
    assert md["units"]["time_s"] == "sec"  # the file writes (sec)
    assert md["results"]["Material"] == "7075 Aluminum"
    assert md["results"]["Maximum Load"] == 22840.0 and md["result_units"]["Maximum Load"] == "N"
    assert md["results"]["Heat treatment"] == ""
    assert md["duplicate_times"] == 1  # the first two rows are both 0.00 s
    assert_allclose(df["strain"].max(), 0.09501)  # mm/mm: already a fraction
    assert_allclose(df["extension_m"].iloc[3], 0.07e-3)  # 0.07 mm


def test_pymechtest_percent_thousands_and_ids():
    df, md = read_bluehill(shared_data("bluehill", "en-pymechtest-tens-yield-1.csv"))
    assert md["results"]["Specimen ID"] == "009"  # leading zeros kept as text
    assert md["results"]["Modulus (Automatic Young's)"] == 178383.19763  # thousands separator
    # metadata stress equals the column maximum to 4 decimals (SOURCE.md)
    assert_allclose(
        df["stress_pa"].max(), md["results"]["Tensile stress at Tensile strength"] * 1e6, atol=1e2
    )
    assert_allclose(df["strain"].max(), 1.5715e-2, rtol=1e-9)  # % → fraction
    _, md2 = read_bluehill(shared_data("bluehill", "en-pymechtest-no-ids-1.csv"))
    assert md2["results"]["Specimen ID"] is None  # line is just "Specimen ID"


def test_polish_decimal_comma_and_localized_names():
    df, md = read_bluehill(shared_data("bluehill", "pl-rychlowski.csv"))
    assert md["decimal"] == ","
    assert md["columns"]["time_s"] == "Godzina" and md["columns"]["load_n"] == "Obciążenie"
    assert md["results"]["Właściwości próbki : Szerokość"] == 6.66
    assert md["results"]["Właściwości próbki : Etykietka próbki"] == "13.01_seg9_#1"
    assert_allclose(df["extension_m"].max(), 4.542e-3, rtol=1e-4)  # SOURCE.md: 4 digits
    # the extensometer jump at data row 290 is data, not an error (SOURCE.md)
    assert df["strain"].iloc[290] < 0 < df["strain"].iloc[288]


def test_chinese_gbk_cycles_percent():
    df, md = read_bluehill(shared_data("bluehill", "zh-qiu-cyclic.csv"))
    assert md["results"] == {} and md["header_line"] == 1
    assert list(df.columns) == ["time_s", "extension_m", "load_n", "strain", "stress_pa", "cycle"]
    assert_allclose(df["strain"].max(), 0.50, atol=1e-3)  # 50 % in the file
    assert_allclose(df["stress_pa"].max(), 0.408e6, rtol=2e-3)
    assert df["cycle"].max() == 19.5


def test_parse_accepts_streams_and_text():
    path = shared_data("bluehill", "en-as627.csv")
    a, _ = read_bluehill(path)
    b, _ = parse_bluehill(io.BytesIO(path.read_bytes()))
    c, _ = parse_bluehill(path.read_text())
    assert a.equals(b) and a.equals(c)


SMALL = "Time,Extension,Load\n(s),(mm),(N)\n0,0,1\n0.1,0.5,2\n0.2,1.0,3\n"


def test_utf8_sig_and_latin1():
    df, md = parse_bluehill(("\ufeff" + SMALL).encode("utf-8"))
    assert md["encoding"] == "utf-8-sig" and list(df.columns)[0] == "time_s"
    text = 'Matériau,"acier"\n\n' + SMALL
    df, md = parse_bluehill(text.encode("latin-1"))
    # é is 0xE9 in both latin-1 and cp1250: either decoding gives the same text
    assert md["encoding"] in ("latin-1", "cp1250") and md["results"]["Matériau"] == "acier"


def test_inches_converted():
    df, md = parse_bluehill("Time,Extension,Load\n(s),(in),(lbf)\n0,0,0\n1,1,1\n")
    assert_allclose(df["extension_m"], [0, 0.0254])
    assert_allclose(df["load_n"], [0, 4.4482216152605])
    assert md["units"]["extension_m"] == "in"


def test_non_length_extension_refused():
    with pytest.raises(InputFileError, match=r"line 2: extension_m: unit '(N|kg)'") as exc:
        parse_bluehill("Time,Extension,Load\n(s),(N),(N)\n0,0,0\n1,1,1\n")
    assert exc.value.line == 2


def test_no_unit_row_option_and_default_warning():
    text = "Time,Extension,Load\n0,0,0\n1,2,3\n"
    with pytest.warns(UserWarning, match=r"time_s \[s\], load_n \[N\]"):
        df, md = parse_bluehill(text, units={"extension_m": "cm"})
    assert_allclose(df["extension_m"], [0, 0.02])
    with pytest.warns(UserWarning, match="assuming Bluehill defaults"):
        df, md = parse_bluehill(text)
    assert md["units"]["extension_m"] == "mm"
    assert_allclose(df["extension_m"], [0, 2e-3])


def test_units_option_disagreeing_with_unit_row():
    with pytest.raises(InputFileError, match="unit row says 'mm', units= says 'in'"):
        parse_bluehill(SMALL, units={"extension_m": "in"})


@pytest.mark.parametrize(
    ("text", "match", "line"),
    [
        ("", "empty file", None),
        ("Time,Extension,Load\n(s),(mm),(N)\n", "no data rows", 3),
        ("Time,Extension,Load\n(s),(mm),(N)\n0,0,0\n0.1,x,1\n", "'x' is not a number", 4),
        ("Time,Load\n(s),(N)\n0,0\n1,1\n", "no extension column", 1),
        ("Time,Extension,Load\n(s),(mm),(N)\n0,0,0\n0.2,1,1\n0.1,2,2\n", "time goes back", 5),
        ("Time,Extension,Load\n(s),(mm),(N)\n0,0,0\n,1,1\n", "missing or non-finite time", 4),
        ("Time,Extension,Load\n(s),(mm),(N)\n0,0,0\n1,1,1,7,8\n", "unreadable table", 4),
        ('Time,Extension,Load\n(s),(mm),(N)\n"0,0,0\n', "unreadable table", None),
        ("just some words\nand more words\n", "no header row", None),
    ],
)
def test_bad_input(text, match, line):
    with pytest.raises(InputFileError, match=match) as exc:
        parse_bluehill(text if text else b"")
    if line is not None:
        assert exc.value.line == line


def test_binary_garbage_refused():
    rng = np.random.default_rng(0)
    with pytest.raises(InputFileError):
        parse_bluehill(rng.integers(0, 256, 4000, dtype=np.uint8).tobytes())


@pytest.mark.filterwarnings("ignore:.*missing:UserWarning")
def test_nan_runs_kept_in_values():
    df, _ = parse_bluehill("Time,Extension,Load\n(s),(mm),(N)\n0,0,0\n1,,\n2,,\n3,3,3\n")
    assert df["extension_m"].isna().sum() == 2 and np.isfinite(df["time_s"]).all()


def test_missing_file_named(tmp_path):
    with pytest.raises(InputFileError, match="nope.csv: cannot read"):
        read_bluehill(tmp_path / "nope.csv")


def test_no_warning_with_unit_row():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parse_bluehill(SMALL)


@pytest.mark.parametrize("rows", [40, 40_000])  # as text; a file of over 1 MiB, mapped
def test_quoted_numbers_with_thousands_separators(tmp_path, rows):
    """Quoted cells holding thousands separators (``"1,234.5"``) read as numbers, whether or
    not the reader's first parse (without the mark) sees them; a bad cell is still named."""
    head = 'Sample ID,"x"\r\n\r\nTime,Extension,Load\r\n(s),(mm),(N)\r\n'
    body = "".join(f'"{i * 0.01:.2f}","{i * 0.05:,.3f}","{i * 2.5:,.1f}"\r\n' for i in range(rows))
    path = tmp_path / "Specimen_RawData_1.csv"
    path.write_text(head + body, newline="")
    assert (path.stat().st_size > 1 << 20) == (rows > 1000)
    df, md = read_bluehill(path)
    assert md["thousands"] == "," and len(df) == rows
    i = np.arange(rows)
    assert_allclose(df["extension_m"], i * 0.05e-3, rtol=1e-12)
    assert_allclose(df["load_n"], i * 2.5, rtol=1e-12)  # 1,000.0 N and more: the mark read
    path.write_text(head + body.replace('"1.000"', '"1.0x0"', 1), newline="")
    with pytest.raises(InputFileError, match="'1.0x0' is not a number") as exc:
        read_bluehill(path)
    assert exc.value.line == 5 + 20
