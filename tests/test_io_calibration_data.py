"""Calibration data (io/calibration_data): a CSV of capacitance against strain or length
is read as the bench wrote it, or refused naming the line and the value as written."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from _calibrated import run
from stretchcap.errors import InputFileError, StretchcapWarning
from stretchcap.io.calibration_data import read_calibration_data


def _rows(strain, c="{:.5f}", head="strain,capacitance_pf"):
    """A calibration CSV of an n = 1 sensor (C = 50 pF (1 + ε)) at ``strain``."""
    return head + "\n" + "".join(f"{e!r},{c.format(50 * (1 + e))}\n" for e in strain)


STRAIN = [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5]


@pytest.mark.parametrize(
    "text, match",
    [
        (  # percent beyond the plausible strain
            _rows([0.0, 50.0, 100.0, 150.0]),
            r"bad.csv, line 3: strain 50: more than 10 \(1000 %\); the strain column is a "
            r"fraction \(1.5 = 150 %\), not percent$",
        ),
        (
            "strain,capacitance_pf\n0,50\n0.5,75\n-1,40\n",
            r"bad.csv, line 4: strain -1: a strain must",
        ),
        (  # negative capacitance: pF as written, the line, no NumPy repr
            "strain,capacitance_pf\n0,-50\n0.5,-75\n",
            r"bad.csv, line 2: capacitance_pf -50 pF: a capacitance must be > 0$",
        ),
        ("strain,capacitance_f\n0,5e-11\n0.5,0\n", r"line 3: capacitance_f 0 F: a capacitance"),
        (
            "strain,capacitance_pf\n0,50\n0.5,1e300\n",
            r"line 3: capacitance_pf 1e\+300 pF: more than 1e\+09 pF",
        ),
        (  # farads in the pF column
            "strain,capacitance_pf\n0,5e-11\n0.5,7.5e-11\n",
            r"bad.csv, line 2: column 'capacitance_pf' holds 5e-11 pF: every reading is below",
        ),
        (  # a decimal comma: more fields than the header
            "strain,capacitance_pf\n0,50,5\n0.5,75,5\n",
            r"bad.csv, line 2: 3 fields, the header has 2",
        ),
        (  # a number among trial numbers that is not a whole one, and a 5000-digit one
            "trial,strain,capacitance_pf\n1,0,50\n1,0.5,75\nx,0,50\n",
            r"bad.csv, line 4: trial 'x': expected a whole number of at most 9 digits",
        ),
        ("trial,strain,capacitance_pf\n2.5,0,50\n", r"line 2: trial '2.5': expected a whole"),
        (f"trial,strain,capacitance_pf\n{'9' * 5000},0,50\n", r"line 2: trial '9999"),
        ("length_mm,capacitance_pf\n10,50\n0,60\n", r"bad.csv, line 3: length_mm 0 mm: must be"),
        (  # lengths in metres with an L0 in mm: strains of thousands
            "length_mm,capacitance_pf\n0.1,50\n150,60\n",
            r"line 3: length_mm \(as strain L/L0 − 1\) 1499: more than 10 .*another unit\?$",
        ),
    ],
)
def test_bad_calibration_data_is_refused_naming_the_line(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InputFileError, match=match) as info:
        read_calibration_data(path)
    assert "np." not in str(info.value)


def test_calibrate_refuses_percent_with_exit_2(capsys, tmp_path):
    path = tmp_path / "pct.csv"
    path.write_text(_rows([100 * e for e in STRAIN]))
    code, _, err = run(capsys, "calibrate", path, "--bootstrap", "0")
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"stretchcap: error: {path}, line 3: strain 25: more than 10")


def test_a_strain_that_may_be_percent_is_noted(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text(_rows([0.0, 1.0, 2.0, 3.0, 5.0]))  # 0 … 5 %, or 0 … 500 %?
    with pytest.warns(StretchcapWarning, match=r"largest strain is 5 \(500 %\).*percent\?"):
        data = read_calibration_data(path)
    assert data.strain.max() == 5.0


def test_the_meters_overflow_is_left_out_with_a_note_naming_its_line(tmp_path):
    path = tmp_path / "o.csv"
    path.write_text(_rows(STRAIN).replace("0.5,75.00000", "0.5,9.9E37"))
    with pytest.warns(
        StretchcapWarning, match=r"1 overflow \(9.9E37\) reading\(s\) left out \(line 4\)"
    ):
        data = read_calibration_data(path)
    assert_allclose(data.strain, [e for e in STRAIN if e != 0.5])
    assert np.all(data.capacitance < 1e-9)


def test_trial_labels_and_numbers(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("trial,strain,capacitance_pf\n1,0,50\n1.0,0.5,75\n02,0,50\n")
    assert list(read_calibration_data(path).groups) == ["1", "1", "2"]  # 1.0 and 02: numbers
    path.write_text("trial,strain,capacitance_pf\nA,0,50\nT2,0.5,75\n")
    assert list(read_calibration_data(path).groups) == ["A", "T2"]  # named trials stay names
    path.write_text("trial,strain,capacitance_pf\nx,0,50\nx,0.5,75\n")
    with pytest.warns(StretchcapWarning, match=r"the trial column holds one trial \('x'\)"):
        read_calibration_data(path)


def test_a_stretchsense_table_is_checked_as_a_csv_is(tmp_path):
    # the review: the IN/DE table skipped the CSV's checks (an overflow read as 9.9e25 F
    # without a note, a negative reading reported as a NumPy repr without its line)
    from _shared import shared_data

    lines = shared_data("stretchsense", "StretchTesting.csv").read_text().splitlines()
    cells = lines[3].split(",")  # file line 4: T1, 14 mm
    over, negative = tmp_path / "over.csv", tmp_path / "negative.csv"
    over.write_text("\n".join([*lines[:3], ",".join([*cells[:4], "9.9E37"]), *lines[4:]]) + "\n")
    note = r"over.csv: 1 overflow \(9.9E37\) reading\(s\) left out \(line 4\)"
    with pytest.warns(StretchcapWarning, match=note):
        data = read_calibration_data(over)
    assert data.strain.size == 2 * (len(lines) - 1) - 1
    bad = ",".join([cells[0], cells[1], "-298.1", *cells[3:]])
    negative.write_text("\n".join([*lines[:3], bad, *lines[4:]]) + "\n")
    with pytest.raises(
        InputFileError,
        match=r"negative.csv, line 4: capacitance -298.1 pF: a capacitance must be > 0",
    ):
        read_calibration_data(negative)
