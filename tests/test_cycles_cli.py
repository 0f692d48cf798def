"""``stretchcap cycles FILE``, called through main(argv): the JSON contract and bad input."""

import json

import numpy as np
from numpy.testing import assert_allclose
from tests._shared import shared_data

from stretchcap.cli import main

KEYS = {
    "index",
    "hysteresis_fs",
    "loop_area",
    "linearity_fs",
    "gauge_factor_loading",
    "gauge_factor_unloading",
    "c0_pf",
}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cycles_json_on_stretchsense(capsys):
    code, out, _ = run(
        capsys, "cycles", str(shared_data("stretchsense", "StretchTesting.csv")), "--format", "json"
    )
    assert code == 0
    obj = json.loads(out)
    assert len(obj["cycles"]) == 20 and KEYS <= set(obj["cycles"][0])
    assert_allclose(obj["cycles"][0]["c0_pf"], 220.7, atol=1e-9)  # T1's first IN reading
    assert obj["units"]["loop_area"] == "pF"
    # SOURCE.md: 220.7 → 221.6 pF, but at 10.00 and 10.09 mm: at the rest length C0 falls
    assert -0.9 < obj["c0_drift_pf"]["total"] < -0.6 and obj["c0_drift_pf"]["per_cycle"] < 0
    assert set(obj["span_drift_pf"]) == {"total", "per_cycle"}
    assert obj["span_drift_pf"]["per_cycle"] < 0


def test_cycles_json_on_bluehill_has_null_capacitance_fields(capsys):
    path = str(shared_data("bluehill", "zh-qiu-cyclic.csv"))
    code, out, _ = run(capsys, "cycles", path, "--format", "json")
    obj = json.loads(out)
    assert code == 0 and len(obj["cycles"]) == 20 and obj["units"]["loop_area"] == "MPa"
    assert all(c["c0_pf"] is None and c["gauge_factor_loading"] is None for c in obj["cycles"])
    assert obj["c0_drift_pf"] is None


def test_cycles_table_from_csv(capsys, tmp_path):
    e = np.r_[np.zeros(5), np.linspace(0, 1, 40), np.linspace(1, 0, 40), np.zeros(5)]
    e = np.r_[e, e]
    c = 50 * (1 + e)
    path = tmp_path / "loop.csv"
    path.write_text(
        "strain,capacitance_pf\n" + "".join(f"{a},{b}\n" for a, b in zip(e, c, strict=True))
    )
    code, out, _ = run(capsys, "cycles", str(path))
    assert code == 0 and "2 cycles" in out


def test_an_overflow_reading_is_left_out_with_a_note_naming_its_line(capsys, tmp_path):
    """Trust round two: one 9.9E37 (the LCR meter's overflow) made cycle 0's hysteresis
    3.1e36 FS; it is masked as the LCR reader masks it."""
    e = np.r_[np.zeros(5), np.linspace(0, 1, 40), np.linspace(1, 0, 40), np.zeros(5)]
    e = np.r_[e, e]
    cells = [f"{a},{50 * (1 + a)}" for a in e]
    cells[20] = f"{e[20]},9.9E37"  # line 22: the header is line 1
    path = tmp_path / "loop.csv"
    path.write_text("strain,capacitance_pf\n" + "\n".join(cells) + "\n")
    code, out, _ = run(capsys, "cycles", str(path), "--format", "json")
    assert code == 0
    obj = json.loads(out)
    assert any("1 overflow (9.9E37) reading(s) left out (line 22)" in n for n in obj["notes"])
    cycles = obj["cycles"]
    assert all(abs(c["hysteresis_fs"]) < 0.05 for c in cycles), cycles


def test_no_cycle_is_exit_2(capsys, tmp_path):
    path = tmp_path / "pull.csv"
    path.write_text("strain,capacitance_pf\n" + "".join(f"{e},{50 + e}\n" for e in range(10)))
    code, out, err = run(capsys, "cycles", str(path))
    assert code == 2 and out == ""
    assert err.startswith("stretchcap: error: ") and "no complete load–unload cycle" in err


def test_short_branch_is_exit_2(capsys, tmp_path):
    path = tmp_path / "short.csv"
    path.write_text("strain,capacitance_pf\n0,50\n1,100\n0,50\n")  # one reading a branch
    code, _, err = run(capsys, "cycles", str(path))
    assert code == 2 and "fewer than the 3" in err and err.count("\n") == 1
