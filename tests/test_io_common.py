"""The readers' shared helpers (io/_common): the one overflow rule every reader applies."""

import re
import warnings

import numpy as np
import pytest

from stretchcap.errors import StretchcapError
from stretchcap.io._common import OVERFLOW_LIMIT, OVERFLOW_TOP, is_overflow, overflow_note

# SCPI's +∞ and −∞, and a value just below and one above the code: no code, so each reader
# refuses or masks it as it does any implausible value
EDGES = {"9.9E37": True, "-9.9E37": True, "9.89E37": False, "1e38": False}


def test_is_overflow_on_the_edges_and_in_the_units_of_a_converted_column():
    assert OVERFLOW_LIMIT == pytest.approx(9.9e37 * (1 - 1e-3), rel=1e-15)  # paper.OVERFLOW_RTOL
    assert OVERFLOW_TOP == pytest.approx(9.91e37 * (1 + 1e-3), rel=1e-15)  # SCPI's NaN code
    values = np.array([float(v) for v in EDGES] + [9.91e37, np.nan, 50e-12, -OVERFLOW_LIMIT])
    assert is_overflow(values).tolist() == [*EDGES.values(), True, False, False, True]
    assert bool(is_overflow(9.9e37)) and not bool(is_overflow(-9.89e37))  # scalars too
    in_pa = np.array([9.9e37, 9.9e40, 9.9e43, 9.9e39, 1e300])  # written in Pa, kPa, MPa
    assert is_overflow(in_pa, (1.0, 1e3, 1e6)).tolist() == [True, True, True, False, False]


def test_overflow_note_names_the_lines_five_at_most():
    assert overflow_note("r.csv", [4]) == "r.csv: 1 overflow (9.9E37) reading(s) left out (line 4)"
    many = overflow_note("r.csv", range(2, 9))
    assert many.endswith("(line 2, 3, 4, 5, 6, …)") and ": 7 overflow" in many


def _noted(call):
    """(whether ``call()`` noted an overflow, its value or None where refused)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            value = call()
        except StretchcapError as exc:
            assert "overflow" not in str(exc)
            value = None
    return any("overflow" in str(w.message) for w in caught), value


def _lcr(tmp_path, v, column):
    from stretchcap.io.lcr import parse_e4980

    rows = [f"{0.05 * i:.3f},{60 + 0.05 * i:.4f},0.0021" for i in range(60)]
    rows[30] = "1.5,60.5,0.0021".replace("60.5", v) if column == "cp_pf" else f"1.5,60.5,{v}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the masked readings' note
        _, md = parse_e4980(f"time_s,{column},d\n" + "\n".join(rows) + "\n")
    assert md["masked"]["overflow"] in (0, 1)
    return md["masked"]["overflow"] == 1


def _readings(tmp_path, v):
    from stretchcap.io.readings import read_readings

    path = tmp_path / "r.csv"
    path.write_text(f"capacitance_pf\n50\n{v}\n51\n")
    noted, out = _noted(lambda: read_readings(path))
    assert noted == (out is not None and len(out[1]) == 2)  # left out exactly when noted
    return noted


def _uniaxial(tmp_path, v):
    from stretchcap.io.readings import read_uniaxial

    path = tmp_path / "u.csv"
    path.write_text(f"strain,stress_mpa\n0,0\n0.5,0.1\n1.0,{v}\n1.5,0.3\n")
    return _noted(lambda: read_uniaxial(path))[0]


def _cycles(tmp_path, v):
    from stretchcap.cycles.files import read_cycle_file

    e = np.r_[np.zeros(5), np.linspace(0, 1, 40), np.linspace(1, 0, 40), np.zeros(5)]
    cells = [f"{a},{50 * (1 + a)}" for a in np.r_[e, e]]
    cells[20] = f"{e[20]},{v}"
    path = tmp_path / "loop.csv"
    path.write_text("strain,capacitance_pf\n" + "\n".join(cells) + "\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            out = read_cycle_file(path)
        except StretchcapError as exc:
            assert "overflow" not in str(exc)
            return False
    return any("overflow" in n for n in out.notes)


def _tensile(tmp_path, v):
    from stretchcap.io.tensile import _checked_fit_data

    stretch = np.array([1.0, 1.5, 2.0, 2.5])
    stress = np.array([0.0, 1e5, float(v), 3e5])  # Pa
    return _noted(lambda: _checked_fit_data("t.csv", "uniaxial", (stretch, stress)))[0]


def _scpi(tmp_path, v):
    from stretchcap.instruments.scpi import parse_result

    return parse_result(f"5.0E-11,{v},+0", 0.0).flag == "overflow"


READERS = {
    "lcr (dissipation)": lambda t, v: _lcr(t, v, "cp_f"),
    "lcr (pF column)": lambda t, v: _lcr(t, v, "cp_pf"),
    "readings": _readings,
    "uniaxial": _uniaxial,
    "cycles": _cycles,
    "tensile": _tensile,
    "scpi": _scpi,
}


@pytest.mark.parametrize("value", list(EDGES))
def test_every_reader_agrees_on_the_overflow_edges(tmp_path, value):
    """Issue 24, round two: one rule (is_overflow) in every reader and the driver: the codes
    are left out as overflow; 9.89E37 (below the code) and 1e38 (above it) are not called
    one (refused, masked or flagged as any implausible value)."""
    verdicts = {name: bool(reader(tmp_path, value)) for name, reader in READERS.items()}
    assert verdicts == dict.fromkeys(READERS, EDGES[value]), verdicts


def test_a_tensile_file_s_overflow_note_is_the_shared_one_naming_data_rows():
    from stretchcap.errors import StretchcapWarning
    from stretchcap.io.tensile import _checked_fit_data

    stretch = np.linspace(1.0, 1.5, 12)
    stress = np.linspace(0.0, 3e5, 12)
    stress[2:9] = 9.9e37
    with pytest.warns(StretchcapWarning) as caught:
        kept = _checked_fit_data("t.csv", "uniaxial", (stretch, stress))
    assert [str(w.message) for w in caught] == [
        "t.csv: uniaxial: 7 overflow (9.9E37) value(s) left out (data row 3, 4, 5, 6, 7, …)"
    ]
    assert len(kept[0]) == 5


def test_a_nan_cell_is_not_called_empty(tmp_path):
    """pandas reads a cell that says nan as missing: the refusal names both readings."""
    from stretchcap.io._common import numeric_column, read_csv_table

    path = tmp_path / "r.csv"
    path.write_text("strain,capacitance_pf\n0.1,50\n0.2,nan\n", encoding="utf-8")
    with pytest.raises(StretchcapError, match=r"line 3: column 'capacitance_pf': an empty or"
                       r" 'nan' cell is not a finite number"):  # fmt: skip
        numeric_column(read_csv_table(path), "capacitance_pf", path)


@pytest.mark.parametrize(
    ("header", "said"),
    [
        ("capacitance_pf,capacitance_pf", "'capacitance_pf' appears twice (columns 1 and 2)"),
        ("capacitance_pf,capacitance_f", "'capacitance_pf' and 'capacitance_f' give the same"),
        ("strain,strain,capacitance_pf", "'strain' appears twice (columns 1 and 2)"),
        ("strain,length_mm,capacitance_pf", "'strain' and 'length_mm' give the same"),
        ("time_s,strain, strain,capacitance_pf", "'strain' appears twice (columns 2 and 3)"),
        ("strain,stress_mpa,stress_mpa", "'stress_mpa' appears twice (columns 2 and 3)"),
    ],
)
def test_every_small_csv_reader_refuses_a_repeated_or_doubled_column(tmp_path, header, said):
    from stretchcap.cycles.files import read_cycle_file
    from stretchcap.errors import InputFileError
    from stretchcap.io._common import read_csv_table
    from stretchcap.io.calibration_data import read_calibration_data
    from stretchcap.io.readings import read_readings, read_uniaxial

    path = tmp_path / "t.csv"
    width = header.count(",") + 1
    path.write_text(header + "\n" + "\n".join(",".join([f"{i}e-1"] * width) for i in range(4)))
    for read in (read_csv_table, read_readings, read_calibration_data, read_uniaxial):
        with pytest.raises(InputFileError, match=re.escape(said)) as caught:
            read(path)
        assert caught.value.line == 1
    if "strain" in header:  # not taken for a tensile log and refused as one
        with pytest.raises(InputFileError, match=re.escape(said)):
            read_cycle_file(path)
