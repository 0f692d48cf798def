"""Tensile logs of other labs: a ``[formats.NAME]`` description of a tensile log
(``tensile_format``), and the vendors' layouts (testXpert II and III, Trapezium X, Bluehill
Universal with its results table), each a simulated campaign's log rewritten in the layout
and read back to the same numbers.

The fast tests compare the reader's table with the Bluehill log it was rewritten from; the
slow ones analyse the rewritten campaign and compare ν_w, ν_t and the gauge factor (0.5 %)
and the sample count with the original's.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import copy_of
from stretchcap import io
from stretchcap.cli import main
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io.formats import read_tensile
from stretchcap.io.tensile_layout import TensileFormat, tensile_format


def _original(campaign: Path, sample: str = "standard-1") -> pd.DataFrame:
    table = pd.read_csv(campaign / sample / "tensile.csv", skiprows=8, dtype=str)
    return table.iloc[1:].reset_index(drop=True)  # the units row dropped: text as written


def _comma(v: str) -> str:
    return v.replace(".", ",")


def _sci_comma(v: str) -> str:
    return f"{float(v):.9E}".replace(".", ",")


# each layout: (campaign, sample) -> (bytes of the rewritten log, format expected); positions
# of the crosshead start 250 mm above the extension's zero
def _described(t: pd.DataFrame) -> bytes:
    rows = [f"{_comma(a)};{_comma(str(round(float(b) + 250.0, 5)))};{_comma(c)}"
            for a, b, c in zip(t.Time, t.Extension, t.Load, strict=True)]  # fmt: skip
    return ("Rig 3 export\nrun;42\nt_run;pos_abs;Fz\n" + "\n".join(rows) + "\n").encode()


def _testxpert2(t: pd.DataFrame) -> bytes:
    rows = [
        "\t".join(_comma(v) for v in row) for row in zip(t.Time, t.Load, t.Extension, strict=True)
    ]
    head = '"Prüfzeit"\t"Standardkraft"\t"Standardweg"\n"s"\t"N"\t"mm"\n'
    return (head + "\n".join(rows) + "\n").encode("cp1252")


def _testxpert3(t: pd.DataFrame) -> bytes:
    rows = [";".join([_sci_comma(a), _sci_comma(c), _sci_comma(str(float(b) + 250.0)),
                      _sci_comma(b)]) for a, b, c in zip(t.Time, t.Extension, t.Load, strict=True)]  # fmt: skip
    head = "Prüfzeit;Standardkraft;Traversenposition absolut;Standardweg\ns;N;mm;mm\n"
    return (head + "\n".join(rows) + "\n").encode("utf-8")


def _trapezium(t: pd.DataFrame, japanese: bool) -> bytes:
    names = "時間,試験力,変位" if japanese else "Time,Force,Stroke"
    cond = "試験名,引張試験\n試験速度,5,mm/s\n" if japanese else "Test Name,Tensile\nSpeed,5,mm/s\n"
    rows = [f"{a},{c},{b}" for a, b, c in zip(t.Time, t.Extension, t.Load, strict=True)]
    block = f"{names}\nsec,N,mm\n" + "\n".join(rows) + "\n"
    text = cond + "\n[1]\n" + block + "\n[2]\n" + block
    return text.encode("shift_jis" if japanese else "utf-8")


LAYOUTS: dict[str, tuple[Callable[[pd.DataFrame], bytes], str]] = {
    "testxpert2": (_testxpert2, "testxpert2"),
    "testxpert3": (_testxpert3, "testxpert3"),
    "trapezium-utf8": (lambda t: _trapezium(t, False), "trapezium"),
    "trapezium-shift-jis": (lambda t: _trapezium(t, True), "trapezium"),
}

DESCRIPTION = """
[formats.rig3]
delimiter = ";"
decimal = ","
header_row = 3
units_row = 0
time = { column = "t_run", unit = "s" }
extension = { column = "pos_abs", unit = "mm" }
load = { column = "Fz", unit = "N" }
extension_from_position = true
"""


def _same_numbers(data: pd.DataFrame, campaign: Path, from_position: bool = False) -> None:
    """The Bluehill log's numbers (an extension from the position: less its first value)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        own, _ = io.read_bluehill(campaign / "standard-1" / "tensile.csv")
    if from_position:
        own["extension_m"] -= own["extension_m"].iloc[0]
    assert len(data) == len(own)
    for col in ("time_s", "extension_m", "load_n"):
        np.testing.assert_allclose(data[col], own[col], rtol=1e-6, atol=1e-9, err_msg=col)


def _rewrite_all(root: Path, layout: Callable[[pd.DataFrame], bytes]) -> None:
    for sample in ("standard-1", "standard-2"):
        (root / sample / "tensile.csv").write_bytes(layout(_original(root, sample)))


def _describe(root: Path) -> None:
    _rewrite_all(root, _described)
    path = root / "experiment.toml"
    text = path.read_text(encoding="utf-8")
    text = text.replace('tensile = "standard-1/tensile.csv"',
                        'tensile = "standard-1/tensile.csv"\ntensile_format = "rig3"')  # fmt: skip
    text = text.replace('tensile = "standard-2/tensile.csv"',
                        'tensile = "standard-2/tensile.csv"\ntensile_format = "rig3"')  # fmt: skip
    path.write_text(text + DESCRIPTION, encoding="utf-8")


# ---------------------------------------------------------------------------------------------
# (1) a [formats.NAME] table describes a tensile log


def test_a_described_tensile_log_reads_to_the_same_numbers(small_campaign, tmp_path):
    root = copy_of(small_campaign, tmp_path / "c")
    _describe(root)
    campaign, _ = io.read_manifest(root)
    fmt = campaign.samples[0].tensile_format
    assert fmt is not None and fmt.extension_from_position and fmt.header_row == 3
    data, meta = read_tensile(campaign.samples[0].tensile, fmt)
    assert meta["format"] == "tensile-table"
    assert meta["columns"]["extension_m"] == "pos_abs"
    assert meta["results"] == {"Rig 3 export": None, "run": 42.0}
    _same_numbers(data, small_campaign, from_position=True)


def test_check_prints_the_description_it_read_by(small_campaign, tmp_path, capsys):
    root = copy_of(small_campaign, tmp_path / "c")
    _describe(root)
    main(["check", str(root)])
    out = capsys.readouterr().out
    assert "by [formats.rig3]" in out and "extension_from_position = True" in out
    main(["check", str(root), "--format", "json"])
    report = json.loads(capsys.readouterr().out)
    assert report["samples"]["standard-1"]["files"]["tensile"]["description"]["name"] == "rig3"


@pytest.mark.parametrize(
    ("table", "match"),
    [
        ({"header_row": 3, "columns": {}}, "give each log a table of its own"),
        ({"header_row": 0}, "must be >= 1"),
        ({"header_row": 3, "units_row": 7}, "the units row is the line under header_row"),
        ({"time": {"column": "t", "unit": "parsec"}}, "not a time unit"),
        ({"time": {"name": "t"}}, "allowed: column, unit"),
        ({"extension_from_position": "yes"}, "wrong type"),
        ({"encoding": "klingon"}, "unknown"),
        ({"delimiter": "|", "header_row": 2}, "expected , ; or tab"),
    ],
)
def test_a_bad_tensile_description_is_refused(table, match):
    from stretchcap.io.tensile_layout import lab_format

    with pytest.raises(StretchcapError, match=match):
        lab_format("rig3", table)


def test_an_lcr_table_named_as_a_tensile_format_is_refused(small_campaign, tmp_path):
    root = copy_of(small_campaign, tmp_path / "c")
    path = root / "experiment.toml"
    text = path.read_text(encoding="utf-8").replace(
        'tensile = "standard-1/tensile.csv"',
        'tensile = "standard-1/tensile.csv"\ntensile_format = "bench"',
    )
    path.write_text(text + "\n[formats.bench]\nheader_line = 2\n", encoding="utf-8")
    with pytest.raises(StretchcapError, match=r"\[formats.bench\] describes an LCR log"):
        io.read_manifest(root)


def test_a_units_row_given_as_the_header_says_what_to_set(small_campaign, tmp_path):
    path = tmp_path / "zwick.txt"
    path.write_bytes(_testxpert2(_original(small_campaign)))
    fmt = TensileFormat("tensile-zwick", header_row=2)
    with pytest.raises(StretchcapError) as err:
        read_tensile(path, fmt)
    text = str(err.value)
    assert "a units row (s, N, mm) where the header was expected" in text
    assert "`[formats.tensile-zwick] header_row = 1` and `units_row = 2`" in text
    assert "line 2" in text


def test_a_description_names_a_missing_column_and_the_columns_there(small_campaign, tmp_path):
    path = tmp_path / "rig.csv"
    path.write_bytes(_described(_original(small_campaign)))
    fmt = tensile_format("rig3", {"header_row": 3, "time": {"column": "time", "unit": "s"}})
    with pytest.raises(StretchcapError, match=r"time.column = 'time': no such column "
                       r"\(the header names t_run, pos_abs, Fz\)"):  # fmt: skip
        read_tensile(path, fmt)


# ---------------------------------------------------------------------------------------------
# (2) the vendors' layouts, recognised and read back to the same numbers


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_a_vendor_layout_is_recognised_and_reads_to_the_same_numbers(layout, small_campaign,
                                                                     tmp_path):  # fmt: skip
    write, expected = LAYOUTS[layout]
    path = tmp_path / "log.csv"
    path.write_bytes(write(_original(small_campaign)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data, meta = read_tensile(path)
    assert meta["format"] == expected
    _same_numbers(data, small_campaign)


def test_testxpert3_never_takes_the_absolute_position_as_the_extension(small_campaign, tmp_path):
    t = _original(small_campaign)
    path = tmp_path / "t3.csv"
    path.write_bytes(_testxpert3(t))
    data, meta = read_tensile(path, "testxpert3")
    assert meta["columns"]["extension_m"] == "Standardweg"
    only = "\n".join(";".join(c for i, c in enumerate(line.split(";")) if i != 3)
                     for line in path.read_text(encoding="utf-8").splitlines())  # fmt: skip
    path.write_text(only + "\n", encoding="utf-8")
    with pytest.raises(StretchcapError) as err:
        read_tensile(path, "testxpert3")
    assert "only the crosshead's absolute position ('Traversenposition absolut')" in str(err.value)
    assert "extension_from_position = true" in str(err.value)
    fmt = tensile_format("t3", {"extension_from_position": True})
    data, _ = read_tensile(path, fmt)
    _same_numbers(data, small_campaign, from_position=True)


def test_a_shift_jis_log_of_unknown_names_is_refused_naming_the_encoding(small_campaign,
                                                                         tmp_path):  # fmt: skip
    t = _original(small_campaign)
    text = "経過秒,伸び量,力量\n" + "\n".join(f"{a},{b},{c}" for a, b, c in
                                        zip(t.Time, t.Extension, t.Load, strict=True))  # fmt: skip
    path = tmp_path / "jis.csv"
    path.write_bytes(text.encode("shift_jis"))
    with pytest.raises(StretchcapError, match='encoding = "shift_jis"'):
        read_tensile(path, "tensile-table")


def test_the_chinese_bluehill_file_is_not_taken_for_shift_jis():
    from _shared import shared_data

    path = shared_data("bluehill", "zh-qiu-cyclic.csv")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, meta = read_tensile(path)
    assert meta["format"] == "bluehill" and meta["encoding"] == "gbk"


def test_trapezium_reads_the_first_of_its_blocks_and_says_so(small_campaign, tmp_path):
    path = tmp_path / "trap.csv"
    path.write_bytes(_trapezium(_original(small_campaign), True))
    with pytest.warns(UserWarning, match="2 specimen blocks; the first"):
        _, meta = read_tensile(path, "trapezium")
    assert meta["encoding"] == "shift_jis" and meta["columns"]["load_n"] == "試験力"


def _universal(campaign: Path) -> bytes:
    """Bluehill Universal: a results table (names, units, one row per specimen) above the
    raw data."""
    raw = (campaign / "standard-1" / "tensile.csv").read_text(encoding="utf-8").splitlines()
    data = raw[raw.index("Time,Extension,Load") :]
    results = ['"Results Table 1"',
               '"Specimen label","Maximum Load","Extension at Maximum Load","Modulus",'
               '"Width","Thickness"', '"","(N)","(mm)","(MPa)","(mm)","(mm)"',
               '"1","2.66773","168.4","0.31","10.0","1.0"', ""]  # fmt: skip
    return ("\n".join(results + data) + "\n").encode("utf-8")


def test_bluehill_universal_results_table_above_the_data_is_not_the_data(small_campaign,
                                                                          tmp_path):  # fmt: skip
    path = tmp_path / "universal.csv"
    path.write_bytes(_universal(small_campaign))
    data, meta = read_tensile(path)
    assert meta["format"] == "bluehill" and meta["header_line"] == 6
    _same_numbers(data, small_campaign)


def _testxpert3_position_only(t: pd.DataFrame, units: str = "(s);(N);(mm)") -> bytes:
    """testXpert III with bracketed units and only the crosshead's absolute position (250 mm
    above the extension's zero): the file Bluehill's glossary once read as extension."""
    rows = [";".join([_sci_comma(a), _sci_comma(c), _sci_comma(str(float(b) + 250.0))])
            for a, b, c in zip(t.Time, t.Extension, t.Load, strict=True)]  # fmt: skip
    head = f"Prüfzeit;Standardkraft;Traversenposition absolut\n{units}\n"
    return (head + "\n".join(rows) + "\n").encode("utf-8")


@pytest.mark.parametrize("units", ["(s);(N);(mm)", "[s];[N];[mm]"])
def test_an_absolute_position_is_never_the_extension_in_any_reader(units, small_campaign,
                                                                    tmp_path):  # fmt: skip
    path = tmp_path / "t3.csv"
    path.write_bytes(_testxpert3_position_only(_original(small_campaign), units))
    with pytest.raises(StretchcapError) as err:  # no longer recognised as Bluehill
        read_tensile(path)
    text = str(err.value)
    assert "a testXpert III tensile log, not read:" in text and "bluehill" not in text
    assert "only the crosshead's absolute position ('Traversenposition absolut')" in text
    assert "extension_from_position = true" in text
    with pytest.raises(StretchcapError, match="testXpert channels"):
        io.read_bluehill(path)  # Bluehill's reader leaves a testXpert header to its format
    data, meta = read_tensile(path, tensile_format("t3", {"extension_from_position": True}))
    assert meta["columns"]["extension_m"] == "Traversenposition absolut"
    _same_numbers(data, small_campaign, from_position=True)


def test_an_undescribed_position_only_log_is_refused_in_one_line(
    small_campaign, tmp_path, capsys, monkeypatch
):
    # the refusal named every format tried, each with the same long reason, and was cut at
    # the CLI's 300 characters: one line now, each format's reason under --verbose. The
    # file is named relative to its folder, so the line's length does not depend on where
    # pytest puts tmp_path (under xdist the path is longer)
    monkeypatch.chdir(tmp_path)
    path = Path("t3.csv")
    path.write_bytes(_testxpert3_position_only(_original(small_campaign)))
    with pytest.raises(InputFileError) as err:
        read_tensile(path)
    assert str(err.value) == (
        f"{path}, line 1: a testXpert III tensile log, not read: only the crosshead's absolute "
        "position ('Traversenposition absolut'), no extension: set `[formats.NAME] "
        'extension_from_position = true` and the sample\'s `tensile_format = "NAME"`'
    )
    assert [n.split(":")[0] for n in err.value.__notes__] == ["as testxpert3", "as tensile-table"]
    args = ["fit-material", str(path), "--model", "neo-hookean"]
    assert main(args) == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines == [f"stretchcap: error: {err.value}"]  # whole: under the CLI's 300 characters
    assert main(["--verbose", *args]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines[0] == f"stretchcap: error: {err.value}"
    assert lines[1:] == [f"stretchcap: detail: {n}" for n in err.value.__notes__]
    described = tensile_format("t3", {})  # a sample's own table, without the key
    with pytest.raises(InputFileError, match=r"set `\[formats.t3\] extension_from_position = "
                       r"true`$"):  # fmt: skip
        read_tensile(path, described)


def test_bluehill_reads_a_position_column_as_the_position_not_the_extension(tmp_path):
    path = tmp_path / "bh.csv"
    path.write_text("Time,Position,Load\n(s),(mm),(N)\n0,250,0\n0.1,250.5,0.2\n0.2,251,0.4\n")
    with pytest.raises(StretchcapError) as err:
        io.read_bluehill(path)
    assert "only the crosshead's absolute position ('Position')" in str(err.value)
    assert 'tensile_format = "NAME"' in str(err.value)
    path.write_text(
        "Time,Position,Extension,Load\n(s),(mm),(mm),(N)\n0,250,0,0\n0.1,250.5,0.5,0.2\n"
    )
    data, meta = io.read_bluehill(path)
    assert meta["columns"]["extension_m"] == "Extension"
    np.testing.assert_allclose(data["position_m"], [0.25, 0.2505])


@pytest.mark.parametrize(
    ("tail", "summary"),
    [("\nMax Load;0.61\n", 1), ("Results;Peak\nMax Load;0.61\n", 2), ("3.0;15.0;0.3x\n", None),
     ("Max Load;0.61\n", None)],
)  # fmt: skip
def test_summary_lines_are_cut_only_when_set_apart_from_the_data(tail, summary, tmp_path):
    path = tmp_path / "log.csv"
    rows = "".join(f"{i}.0;{5 * i}.0;0.{i}\n" for i in range(3))
    path.write_text("Time (s);Extension (mm);Load (N)\n" + rows + tail)
    if summary is None:  # a bad last data row is refused by its line
        with pytest.raises(InputFileError, match=r"line 5: .* is not a number"):
            read_tensile(path)
        return
    data, meta = read_tensile(path)
    assert len(data) == 3
    assert meta["notes"] == [f"{path}: {summary} summary line(s) after the data (from line 5) "
                             "left out"]  # fmt: skip


def test_the_scan_and_the_lcr_columns_import_without_pandas():
    import subprocess
    import sys

    code = (
        "import sys, stretchcap.io.scan, stretchcap.io.lcr_columns; print('pandas' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", out.stderr


def test_clock_seconds_counts_from_the_first_time_of_day_past_midnight():
    from stretchcap.io.tensile_vocabulary import clock_seconds

    times = pd.Series(["23:59:59.5", "00:00:00.5", "x"])
    assert np.allclose(clock_seconds(times), [0.0, 1.0, np.nan], equal_nan=True)


def test_fit_data_refuses_a_section_or_gauge_length_for_a_file_with_stress(tmp_path):
    from stretchcap.errors import StretchcapError
    from stretchcap.io import read_fit_data

    path = tmp_path / "u.csv"
    path.write_text("strain,stress_mpa\n0,0\n0.5,0.1\n1,0.2\n")
    for option in ({"area_mm2": 5.0}, {"gauge_length_mm": 20.0}):
        with pytest.raises(StretchcapError, match="applies to a force column only"):
            read_fit_data(path, **option)


def test_fit_data_notes_a_strain_beyond_an_elastomer_s_as_maybe_percent(tmp_path):
    import warnings

    from stretchcap import paper
    from stretchcap.io import read_fit_data

    path = tmp_path / "u.csv"
    path.write_text("strain,stress_mpa\n0,0\n5,0.1\n25,0.4\n")
    with pytest.warns(UserWarning, match=r"strain up to 25 \(2500 %\).*in percent\?"):
        read_fit_data(path)
    for top in (16, paper.ELASTOMER_NOTE_STRAIN):  # the SRMD Ecoflex 00-30's 16, the limit
        path.write_text(f"strain,stress_mpa\n0,0\n{top:g},0.4\n")
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            read_fit_data(path)  # no note
