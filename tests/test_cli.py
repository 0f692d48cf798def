"""The command line, called through main(argv): predict, strain and the shared conventions."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import stretchcap
from stretchcap import capacitance as cap
from stretchcap._output import JSON_DIGITS
from stretchcap.cli import main, parse_grid
from stretchcap.errors import StretchcapError
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W

# the JSON's written precision: floats rounded to JSON_DIGITS significant digits
JSON_RTOL = 0.5 * 10.0 ** (1 - JSON_DIGITS)


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_grid_includes_stop():
    assert parse_grid("0:1.5:0.05").size == 31  # DESIGN.md: STOP is included
    assert_allclose(parse_grid("0:1.5:0.5"), [0, 0.5, 1.0, 1.5])


def test_predict_json_contract(capsys):
    code, out, err = run(
        capsys, "predict", "--model", "empirical", "--c0-pf", "50", "--nu-w", "0.30,0.06",
        "--nu-t", "0.62,-0.04", "--strain", "0:1.5:0.5", "--format", "json",
    )  # fmt: skip
    assert code == 0, err
    obj = json.loads(out)
    assert set(obj) == {"model", "c0_pf", "strain", "capacitance_pf", "gauge_factor"}
    assert obj["model"] == "empirical" and obj["c0_pf"] == 50
    expected = cap.predict(
        np.array(obj["strain"]), "empirical", c0=50e-12, nu_w=PAPER_NU_W, nu_t=PAPER_NU_T
    )
    assert_allclose(obj["capacitance_pf"], expected * 1e12, rtol=JSON_RTOL)
    assert obj["gauge_factor"][0] == pytest.approx(1.32)  # slope at 0: 1 - 0.30 + 0.62


def test_predict_from_geometry_csv(capsys):
    code, out, _ = run(
        capsys, "predict", "--model", "isotropic", "--length-mm", "100", "--width-mm", "10",
        "--thickness-mm", "0.6", "--eps-r", "3", "--strain", "0:1:0.5", "--format", "csv",
    )  # fmt: skip
    assert code == 0
    lines = out.strip().splitlines()
    assert lines[0] == "strain,capacitance_pf,gauge_factor" and len(lines) == 4
    assert float(lines[1].split(",")[1]) == pytest.approx(44.2709, rel=1e-5)  # Eq 1 by hand


def test_strain_inverts_predict(capsys):
    code, out, _ = run(
        capsys, "strain", "--model", "hyperelastic", "--c0-pf", "50", "--nu-w", "0.3", "--nu-t", "0.6",
        "--capacitance-pf", "60", "80", "120", "--format", "json",
    )  # fmt: skip
    assert code == 0
    obj = json.loads(out)
    assert_allclose(obj["strain"], (np.array([60, 80, 120]) / 50) ** (1 / 1.3) - 1, rtol=JSON_RTOL)
    assert obj["flags"] == ["", "", ""]


def test_strain_out_of_range_is_flagged(capsys):
    code, out, _ = run(
        capsys, "strain", "--model", "empirical", "--c0-pf", "50", "--nu-w", "0.5,0.3", "--nu-t", "0.5",
        "--capacitance-pf", "1000", "--format", "json",
    )  # fmt: skip
    assert code == 0
    obj = json.loads(out)
    assert obj["strain"] == [None] and obj["flags"] == ["out-of-range"]


@pytest.mark.parametrize(
    "argv, match",
    [
        (["predict", "--model", "nope", "--c0-pf", "50"], "valid names: isotropic"),
        (["predict", "--model", "isotropic"], "--c0-pf"),
        (["predict", "--model", "isotropic", "--c0-pf", "-5"], "--c0-pf"),
        (["predict", "--model", "hyperelastic", "--c0-pf", "50", "--nu-w", "0.3"], "--nu-t"),
        (
            [
                "predict",
                "--model",
                "hyperelastic",
                "--c0-pf",
                "50",
                "--nu-w",
                "0.3,0.1",
                "--nu-t",
                "0.6",
            ],
            "constant",
        ),
        (["predict", "--model", "isotropic", "--c0-pf", "50", "--nu-w", "0.3"], "not a parameter"),
        (["predict", "--model", "isotropic", "--c0-pf", "50", "--strain", "0:-1:0.1"], "--strain"),
        (
            [
                "predict",
                "--model",
                "linear-elastic",
                "--c0-pf",
                "50",
                "--nu-w",
                "0.3",
                "--nu-t",
                "0.62",
                "--strain",
                "0:2:0.5",
            ],
            "domain",
        ),
        (["predict", "--model", "isotropic", "--c0-pf", "abc"], "abc"),
        (["strain", "--model", "isotropic", "--c0-pf", "50"], "--capacitance-pf"),
        (["predict", "--bogus-option"], "bogus"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, match):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert err.startswith("stretchcap: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    assert match in err


def test_help_exits_zero(capsys):
    code, out, _ = run(capsys, "predict", "--help")
    assert code == 0 and "--nu-w" in out


def test_every_registered_model_is_usable_from_the_cli(capsys):
    # effective-exponent takes --exponent, laminate --stack (examples/stack-standard.toml)
    from stretchcap.laminate import Stack

    stack = Path(__file__).resolve().parents[1] / "examples" / "stack-standard.toml"
    code, out, err = run(
        capsys, "predict", "--model", "laminate", "--c0-pf", "50", "--stack", str(stack),
        "--strain", "0:1.5:0.5", "--format", "json",
    )  # fmt: skip
    assert code == 0, err
    expected = cap.predict(
        np.array([0, 0.5, 1, 1.5]), "laminate", c0=50e-12, stack=Stack.from_toml(stack)
    )
    assert_allclose(json.loads(out)["capacitance_pf"], expected * 1e12, rtol=JSON_RTOL)
    code, out, err = run(
        capsys, "strain", "--model", "effective-exponent", "--c0-pf", "50", "--exponent", "1.32,-0.1",
        "--capacitance-pf", "80", "--format", "json",
    )  # fmt: skip
    assert code == 0, err
    e = json.loads(out)["strain"][0]
    assert cap.predict(e, "effective-exponent", c0=50e-12, exponent=[1.32, -0.1]) == pytest.approx(
        80e-12
    )


@pytest.mark.parametrize("module", ["stretchcap", "stretchcap.cli"])
def test_python_dash_m_runs_the_command_line(module):
    # `python -m stretchcap` is the console script; its exit codes are main()'s
    src = str(Path(stretchcap.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
    ok = subprocess.run(
        [sys.executable, "-m", module, "predict", "--model", "isotropic", "--c0-pf", "50",
         "--strain", "0:1:0.5", "--format", "json"],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["c0_pf"] == 50
    bad = subprocess.run(
        [sys.executable, "-m", module, "predict", "--model", "nope", "--c0-pf", "50"],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert bad.returncode == 2 and bad.stderr.startswith("stretchcap: error: ")


def test_model_help_lists_every_registered_model(capsys):
    from stretchcap.capacitance import MODELS

    assert main(["predict", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for name in MODELS:
        assert name in re.sub(r"(?<=\w)- (?=\w)", "-", text)  # a name wrapped at its hyphen


def test_strain_branch_and_prediction_through_calibrate(capsys, tmp_path):
    """calibrate on StretchSense builds both branches; strain --branch reads by them."""
    from _shared import shared_data

    data = shared_data("stretchsense", "StretchTesting.csv")
    model = tmp_path / "m.json"
    code, _, err = run(capsys, "calibrate", data, "--out", model, "--bootstrap", "20")
    assert code == 0, err
    obj = json.loads(model.read_text())
    assert obj["branch"] == "both" and set(obj["branches"]) == {"loading", "unloading"}
    argv = ["strain", "--model-file", model, "--capacitance-pf", "222", "300", "330", "300"]
    code, out, err = run(capsys, *argv, "--branch", "auto", "--format", "json")
    assert code == 0, err
    got = json.loads(out)
    assert got["branch"] == ["loading", "loading", "loading", "unloading"]
    for lo, mid, hi in zip(
        got["prediction_lower"], got["strain"], got["prediction_upper"], strict=True
    ):
        assert lo < mid < hi
    assert got["strain_lower"][1] > got["prediction_lower"][1]  # one reading's is wider
    code, out, _ = run(capsys, *argv, "--format", "csv")
    assert out.splitlines()[0] == (
        "capacitance_pf,strain,strain_lower,strain_upper,prediction_lower,prediction_upper,flags"
    )
    code, _, _ = run(capsys, "calibrate", data, "--out", tmp_path / "one.json", "--no-branches")
    assert code == 0 and json.loads((tmp_path / "one.json").read_text())["branches"] is None
    code, _, err = run(capsys, "strain", "--model-file", tmp_path / "one.json",
                       "--capacitance-pf", "250", "--branch", "loading")  # fmt: skip
    assert code == 2 and "has no branches" in err and err.count("\n") == 1
    code, _, err = run(capsys, "strain", "--model", "isotropic", "--c0-pf", "50",
                       "--capacitance-pf", "60", "--branch", "auto")  # fmt: skip
    assert code == 2 and "--branch needs --model-file" in err


# --- the group imports a command's module when the command is asked for ---------------------

LOADED = """
import contextlib, io, json, sys
from stretchcap.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    rc = main(sys.argv[1:])
print(json.dumps([rc, sorted(m for m in sys.modules if m.startswith("stretchcap.cli."))]))
"""


def test_command_modules_register_exactly_their_commands():
    """COMMAND_MODULES names each command's module: importing every module of the package
    registers exactly those commands, each from the module named (a fresh interpreter, so
    that no module is imported before the check)."""
    code = (
        "import importlib, json\n"
        "from stretchcap.cli._common import COMMAND_MODULES, cli\n"
        "for m in sorted(set(COMMAND_MODULES.values())):\n"
        "    importlib.import_module('stretchcap.cli.' + m)\n"
        "print(json.dumps({n: c.callback.__module__ for n, c in cli.commands.items()}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    from stretchcap.cli._common import COMMAND_MODULES

    registered = json.loads(out.stdout)
    assert registered == {n: f"stretchcap.cli.{m}" for n, m in COMMAND_MODULES.items()}


@pytest.mark.parametrize(
    ("argv", "modules"),
    [
        (["predict", "--model", "isotropic", "--c0-pf", "50", "--strain", "0"], ["models"]),
        (["laminate", "--help"], ["materials"]),
        (["--help"], None),  # every command's help line: every module
    ],
)
def test_a_command_imports_only_its_own_module(argv, modules):
    out = subprocess.run([sys.executable, "-c", LOADED, *argv], capture_output=True,
                         text=True, check=True)  # fmt: skip
    rc, loaded = json.loads(out.stdout)
    from stretchcap.cli._common import COMMAND_MODULES

    base = ["stretchcap.cli._common", "stretchcap.cli._failure", "stretchcap.cli._signals"]
    every = sorted(f"stretchcap.cli.{m}" for m in set(COMMAND_MODULES.values()))
    assert rc == 0
    if modules is None:
        assert set(every) <= set(loaded)
    else:
        assert [m for m in loaded if m not in base] == [f"stretchcap.cli.{m}" for m in modules]


def test_help_lists_every_command_and_an_unknown_one_is_refused(capsys):
    from stretchcap.cli import all_commands

    code, out, _ = run(capsys, "--help")
    assert code == 0
    assert all(f"  {name} " in out for name in all_commands())
    code, _, err = run(capsys, "predikt")
    assert code == 2 and "No such command 'predikt'" in err
    unknown = subprocess.run([sys.executable, "-m", "stretchcap", "predic"], capture_output=True,
                             text=True)  # fmt: skip
    assert unknown.returncode == 2
    import click

    if hasattr(click.exceptions, "NoSuchCommand"):  # click 8.2 and newer suggest a name
        assert "Did you mean 'predict'?" in unknown.stderr


def test_tables_print_cells_and_titles_as_they_are(capsys):
    """A name with brackets or colons is text, not Rich markup or an emoji code (a closing
    tag such as "[/]" once stopped the command with Rich's markup error)."""
    from stretchcap.cli import emit

    names = ["[bold]A[/bold]", "[/]", ":smile:", "[red]x"]
    emit({"design": names, "c0_pf": [1.0, 2.0, 3.0, 4.0]}, "table", {"title": "of [/] :x:"})
    out = capsys.readouterr().out
    assert all(name in out for name in names) and "of [/] :x:" in out


def test_grid_too_large_counts_its_points_exactly():
    """The count is the grid's own, not rounded to the limit it passes (1,000,001 points)."""
    with pytest.raises(StretchcapError, match=r"1,000,001 points; at most 1,000,000"):
        parse_grid("0:1:1e-6")
