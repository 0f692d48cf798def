"""``stretchcap solve`` (DESIGN.md's contract): a thin command over stretchcap.fem."""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

import pytest

from stretchcap.cli import main

STACK = Path(__file__).resolve().parents[1] / "examples" / "stack-standard.toml"
KEYS = ["strain", "capacitance_pf", "c_over_c0", "fringe_factor", "nu_w_mean", "nu_t_mean",
        "nu_w_edge", "nu_t_edge", "cp_pf", "d"]  # fmt: skip
ARGS = ["solve", str(STACK), "--width-mm", "10", "--length-mm", "100"]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def json_rows():
    pytest.importorskip("felupe")
    pytest.importorskip("skfem")
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        code = main([*ARGS, "--strain", "0:0.5:0.5", "--format", "json"])
    assert code == 0
    return json.loads(buf.getvalue())


def test_json_is_a_list_of_rows(json_rows):
    assert isinstance(json_rows, list) and len(json_rows) == 2
    for row in json_rows:
        assert list(row)[: len(KEYS)] == KEYS
        assert all(f"{k}_err" in row for k in ("capacitance_pf", "cp_pf", "d"))
        assert all(f"{k}_order" in row for k in ("capacitance_pf", "nu_w_mean", "nu_t_edge"))
        assert "fringe_factor_strained" in row
    rest, stretched = json_rows
    assert rest["strain"] == 0 and rest["c_over_c0"] == 1 and rest["nu_w_mean"] is None
    assert stretched["c_over_c0"] > 1.5 and 0.2 < stretched["nu_w_mean"] < 0.4
    # the paper's standard sensor: C0 ≈ 50 pF, a few per cent more with the fringe
    assert 50 < rest["capacitance_pf"] < 55 and 1 < rest["fringe_factor"] < 1.108
    assert stretched["cp_pf"] > stretched["capacitance_pf"]  # the tabs are in Cp
    # the ratios' own estimate, from the mechanics alone: finite with its observed order
    assert 0 < stretched["nu_w_mean_err"] < 0.01 and stretched["nu_w_mean_order"] > 0.5


def test_csv_has_the_columns(capsys):
    pytest.importorskip("felupe")
    pytest.importorskip("skfem")
    code, out, err = run(capsys, *ARGS, "--strain", "0.5", "--format", "csv", "--eps-r", "4")
    assert code == 0, err
    rows = list(csv.DictReader(io.StringIO(out)))
    assert len(rows) == 1 and list(rows[0])[: len(KEYS)] == KEYS


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--width-mm", "-1"], "'--width-mm': -1.0 is not in the range"),
        (["--strain", "a:b"], "--strain"),
        (["--frequency-hz", "0"], "'--frequency-hz': 0.0 is not in the range"),
    ],
)
def test_bad_input_is_one_line(capsys, extra, words):
    argv = [*ARGS, "--strain", "0.5", *extra]
    if extra[0] == "--width-mm":
        argv = ["solve", str(STACK), "--length-mm", "100", "--strain", "0.5", *extra]
    elif extra[0] == "--strain":
        argv = [*ARGS, *extra]
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith("stretchcap: error:") and words in err and err.count("\n") == 1


def test_without_the_extra_one_line_names_it(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "skfem", None)  # import skfem raises ImportError
    code, out, err = run(capsys, *ARGS, "--strain", "0.5")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "stretchcap[fem]" in err and "skfem" in err


def test_help(capsys):
    code, out, _ = run(capsys, "solve", "--help")
    assert code == 0 and "--frequency-hz" in out and "--transition-mm" in out
