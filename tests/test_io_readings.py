"""Readers of small numeric CSVs: capacitance readings and uniaxial tests (io/readings)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from _shared import shared_data
from stretchcap.errors import InputFileError
from stretchcap.io import read_readings, read_srmd, read_uniaxial


@pytest.mark.parametrize(
    "text, time_s, capacitance",
    [
        ("time_s,capacitance_pf\n0,50\n0.5,75\n", [0.0, 0.5], [50e-12, 75e-12]),
        ("capacitance_f\n5e-11\n7.5e-11\n", None, [50e-12, 75e-12]),
        ("time_s,reading\n0,50\n0.5,75\n", [0.0, 0.5], [50e-12, 75e-12]),  # the one column: pF
        ("50\n75\n", None, [50e-12, 75e-12]),  # headerless
    ],
)
def test_read_readings(tmp_path, text, time_s, capacitance):
    path = tmp_path / "r.csv"
    path.write_text(text)
    t, c = read_readings(path)
    assert_allclose(c, capacitance, rtol=1e-15)  # pF → F: one rounding
    if time_s is None:
        assert t is None
    else:
        assert_allclose(t, time_s)


@pytest.mark.parametrize(
    "text, match",
    [
        ("capacitance_pf\n50\nabc\n", r"r.csv, line 3: column 'capacitance_pf': 'abc'"),
        ("capacitance_pf\n50\ninf\n", r"r.csv, line 3: .*'inf' is not a finite number"),
        ("time_s,capacitance_pf\n0,50\n1,\n", r"r.csv, line 3: .*empty or 'nan' cell"),
        ("time_s,a,b\n0,50,1\n", r"r.csv, line 1: needs a column capacitance_pf"),
        ("capacitance_pf\n", r"r.csv, line 2: no data rows"),
        ("", r"r.csv: not a CSV table"),
    ],
)
def test_read_readings_refuses(tmp_path, text, match):
    path = tmp_path / "r.csv"
    path.write_text(text)
    with pytest.raises(InputFileError, match=match):
        read_readings(path)


def test_read_uniaxial_csv(tmp_path):
    path = tmp_path / "u.csv"
    path.write_text("strain, stress_mpa,lateral_strain\n0,0,0\n0.1, 0.02,-0.03\n0.2,0.05,\n")
    data, meta = read_uniaxial(path)
    assert meta == {"source": "csv"}
    assert list(data.columns) == ["strain", "stress_pa", "lateral_strain"]
    assert_allclose(data["stress_pa"], [0.0, 0.02e6, 0.05e6], rtol=1e-15)  # MPa → Pa
    assert np.isnan(data["lateral_strain"].iloc[2])  # a blank cell is NaN, not an error


@pytest.mark.parametrize(
    "text, match",
    [
        ("strain,stress\n0,0\n", r"u.csv, line 1: needs a column 'stress_mpa'"),
        ("strain,stress_mpa\n0,0\n0.1,x\n", r"u.csv, line 3: column 'stress_mpa': 'x'"),
    ],
)
def test_read_uniaxial_refuses(tmp_path, text, match):
    path = tmp_path / "u.csv"
    path.write_text(text)
    with pytest.raises(InputFileError, match=match):
        read_uniaxial(path)


def test_read_uniaxial_srmd():
    path = shared_data("srmd", "Ecoflex 00-30.csv")
    data, meta = read_uniaxial(path)
    full, _ = read_srmd(path)
    assert meta["source"] == "srmd" and list(data.columns) == ["strain", "stress_pa"]
    assert data.equals(full[["strain", "stress_pa"]])


# --- trust round two (issue 24): a readings file is never read as something else ---


@pytest.mark.parametrize(
    "text, match",
    [
        (  # a decimal comma under one column name: two fields, never the pandas index
            "capacitance_pf\n55,5\n60,1\n",
            r"r.csv, line 2: 2 fields, the header has 1: '55,5' \(a decimal comma\?",
        ),
        (
            "time_s,capacitance_pf\n0,50,5\n1,55,5\n",
            r"r.csv, line 2: 3 fields, the header has 2: '0,50,5'$",
        ),
        (  # a single column of an unknown name is not taken as pF
            "cp_f\n5.5e-11\n6e-11\n",
            r"r.csv, line 1: column 'cp_f' is not a capacitance column: name it one of "
            r"capacitance_pf, capacitance_f, capacitance, reading",
        ),
        ("time_s,foo\n0,50\n", r"r.csv, line 1: column 'foo' is not a capacitance column"),
        (  # farads in a pF column
            "capacitance_pf\n5.5e-11\n6e-11\n",
            r"r.csv, line 2: column 'capacitance_pf' holds 5.5e-11 pF: every reading is below "
            r"0.001 pF.*capacitance_f",
        ),
    ],
)
def test_read_readings_refuses_a_misread(tmp_path, text, match):
    path = tmp_path / "r.csv"
    path.write_text(text)
    with pytest.raises(InputFileError, match=match):
        read_readings(path)


@pytest.mark.parametrize(
    "name", ["reading", "Capacitance", "c_pf", "CP_PF", "readings", "Capacitance_pF"]
)
def test_read_readings_takes_the_known_pf_names(tmp_path, name):
    path = tmp_path / "r.csv"
    path.write_text(f"time_s,{name}\n0,50\n1,0\n")  # a zero reading is kept (flagged later)
    assert_allclose(read_readings(path)[1], [50e-12, 0.0])


def test_strain_refuses_a_decimal_comma_with_exit_2(capsys, tmp_path):
    from _calibrated import empirical
    from stretchcap.cli import main

    model = empirical(tmp_path).to_json(tmp_path / "m.json")
    path = tmp_path / "r.csv"
    path.write_text("capacitance_pf\n55,5\n60,1\n")
    assert main(["strain", "--model-file", str(model), str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"stretchcap: error: {path}, line 2: 2 fields") and err.count("\n") == 1


_NEO = "".join(f"{e!r},{0.5 * ((1 + e) - (1 + e) ** -2):.6f}\n" for e in (0.0, 0.5, 1.0, 1.5, 2.0))
"""A neo-Hookean test (μ = 0.5 MPa / 3), strain as a fraction, stress in MPa."""


@pytest.mark.parametrize(
    "text, match",
    [
        (  # strain in percent
            "strain,stress_mpa\n0,0\n50,0.2\n150,0.4\n",
            r"u.csv, line 3: strain 50: more than 30 \(3000 %\); the strain column is a "
            r"fraction \(1.5 = 150 %\), not percent$",
        ),
        (
            "strain,stress_mpa\n0,0\n-1.5,0.2\n",
            r"u.csv, line 3: strain -1.5: a strain must be > -1",
        ),
        (  # stress in Pa, and a stress of 1e298
            "strain,stress_mpa\n0,0\n0.5,250000\n",
            r"u.csv, line 3: stress_mpa 250000 MPa: more than 1000 MPa.*in Pa or kPa\?\)$",
        ),
        ("strain,stress_mpa\n0,0\n0.5,9.7e298\n", r"line 3: stress_mpa 9.7e\+298 MPa: more than"),
    ],
)
def test_read_uniaxial_refuses_implausible_values_naming_the_line(tmp_path, text, match):
    path = tmp_path / "u.csv"
    path.write_text(text)
    with pytest.raises(InputFileError, match=match):
        read_uniaxial(path)


def test_read_uniaxial_leaves_out_an_overflow_row_with_a_note(tmp_path):
    from stretchcap.errors import StretchcapWarning

    path = tmp_path / "u.csv"
    lines = _NEO.splitlines()
    lines[2] = "1.0,9.9E37"  # file line 4
    path.write_text("strain,stress_mpa\n" + "\n".join(lines) + "\n")
    with pytest.warns(
        StretchcapWarning, match=r"u.csv: 1 overflow \(9.9E37\) reading\(s\) left out \(line 4\)"
    ):
        data, _ = read_uniaxial(path)
    assert_allclose(data["strain"], [0.0, 0.5, 1.5, 2.0])
    assert np.isfinite(data["stress_pa"]).all()


def test_read_readings_leaves_out_the_overflow_with_a_note_naming_its_line(tmp_path):
    """Issue 24: a 9.9E37 reading was only flagged out of range; now it is left out as the
    other readers leave it, its time with it, and the note names its file line."""
    from stretchcap.errors import StretchcapWarning

    path = tmp_path / "r.csv"
    path.write_text("time_s,capacitance_pf\n0,50\n0.5,9.9E37\n1.0,-9.9E37\n1.5,75\n")
    with pytest.warns(
        StretchcapWarning,
        match=r"r.csv: 2 overflow \(9.9E37\) reading\(s\) left out \(line 3, 4\)$",
    ):
        t, c = read_readings(path)
    assert_allclose(t, [0.0, 1.5])
    assert_allclose(c, [50e-12, 75e-12], rtol=1e-15)


def test_strain_notes_the_overflow_reading_and_reads_the_others(tmp_path, capsys):
    from _calibrated import empirical, run

    model = empirical(tmp_path).to_json(tmp_path / "m.json")
    readings = tmp_path / "r.csv"
    readings.write_text("capacitance_pf\n60\n9.9E37\n70\n")
    code, out, err = run(capsys, "strain", "--model-file", model, readings, "--format", "csv")
    assert code == 0, err
    assert f"stretchcap: note: {readings}: 1 overflow (9.9E37) reading(s) left out (line 3)" in err
    rows = out.strip().splitlines()
    assert len(rows) == 3 and "out-of-range" not in out  # header + the two readings
    assert rows[1].startswith("60") and rows[2].startswith("70")


def test_strain_refuses_a_file_where_every_reading_is_the_overflow_code(tmp_path, capsys):
    from _calibrated import empirical, run

    model = empirical(tmp_path).to_json(tmp_path / "m.json")
    readings = tmp_path / "all.csv"
    readings.write_text("capacitance_pf\n9.9E37\n-9.9E37\n")
    code, out, err = run(capsys, "strain", "--model-file", model, readings, "--format", "csv")
    assert code == 2 and out == ""
    assert f"stretchcap: error: {readings}: every reading is the overflow code 9.9E37" in err


def test_read_readings_refuses_a_value_beyond_the_overflow_code_by_its_line(tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("time_s,capacitance_pf\n0,50\n0.5,1e38\n1.0,75\n")
    with pytest.raises(InputFileError, match=r"r.csv, line 3: capacitance_pf 1e\+38: beyond"):
        read_readings(path)
    path.write_text("time_s,capacitance_pf\n0,50\n-1e38,60\n")
    with pytest.raises(InputFileError, match=r"line 3: time_s -1e\+38: beyond"):
        read_readings(path)
