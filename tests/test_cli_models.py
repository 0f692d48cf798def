"""The model options of ``predict`` and ``strain`` are the capacitance registry's: one
option per parameter name, typed and described by the parameter table, and a model
registered later brings its options with it (no edit of the CLI)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from stretchcap import capacitance as cap
from stretchcap.cli import main
from stretchcap.cli._common import FiniteRange, all_commands
from stretchcap.cli.models import ParameterOption, parameter_options

STACK = Path(__file__).resolve().parents[1] / "examples" / "stack-standard.toml"
OPTIONS = {opt.name: opt for opt in parameter_options()}  # the built-in registry's


def _option(command: str, name: str):
    return next(p for p in all_commands()[command].params if p.name == name)


def test_the_options_follow_the_registry_in_kind_order():
    names = [spec.parameter_names for spec in cap.MODELS.values()]
    assert set(OPTIONS) == {n for table in names for n in table}
    kinds = [opt.kind for opt in OPTIONS.values()]
    assert kinds == sorted(kinds, key=("curve", "stack", "constant").index)
    # the command line of DESIGN.md, in the order --help has always shown
    assert [opt.flag for opt in OPTIONS.values()] == [
        "--nu-w",
        "--nu-t",
        "--exponent",
        "--stack",
        "--incompressible-sum",
    ]


@pytest.mark.parametrize("name", list(OPTIONS))
@pytest.mark.parametrize("command", ["predict", "strain"])
def test_each_parameter_is_one_option_described_by_its_table(command, name):
    opt: ParameterOption = OPTIONS[name]
    param = _option(command, name)
    assert param.opts == [opt.flag] and param.default is None
    assert param.help == opt.help()
    for model, row in opt.rows:
        assert model in param.help and (row.symbol or row.name) in param.help
    if len({row.description for _, row in opt.rows}) == 1:
        assert opt.rows[0][1].description in param.help
    bounds = {row.bounds for _, row in opt.rows} - {None}
    if opt.kind == "constant":
        assert isinstance(param.type, FiniteRange)
        assert (param.type.min, param.type.max) == (bounds.pop() if bounds else (None, None))


def _arguments(spec: cap.ModelSpec, library: bool = True) -> tuple[list[str], dict]:
    """Command-line words for every parameter of ``spec`` and (``library``) the library's
    keywords for the same values."""
    words, params = [], {}
    for row in spec.parameters:
        opt = OPTIONS[row.name]
        if opt.kind == "stack":
            words += [opt.flag, str(STACK)]
            if library:
                from stretchcap.laminate import Stack

                params[row.name] = Stack.from_toml(STACK)
        elif opt.kind == "curve":
            words += [opt.flag, "0.3"]
            params[row.name] = [0.3]
        else:
            lo, hi = row.bounds or (0.0, 2.0)
            value = 0.5 * (lo + hi)
            words += [opt.flag, repr(value)]
            params[row.name] = value
    return words, params


def _models():
    for name, spec in cap.MODELS.items():
        costly = any(OPTIONS[p].kind == "stack" for p in spec.parameter_names)
        yield pytest.param(name, marks=pytest.mark.slow) if costly else name  # a laminate solve


@pytest.mark.parametrize("model", list(_models()))
def test_every_model_predicts_through_its_registry_options(capsys, model):
    words, params = _arguments(cap.MODELS[model])
    argv = ["predict", "--model", model, "--c0-pf", "50", *words, "--strain", "0:1:0.25"]
    assert main([*argv, "--format", "json"]) == 0
    got = json.loads(capsys.readouterr().out)
    expected = cap.predict(np.linspace(0, 1, 5), model, c0=50e-12, **params)
    assert_allclose(got["capacitance_pf"], expected * 1e12, rtol=1e-9)


@pytest.mark.parametrize("model", list(cap.MODELS))
def test_a_model_needs_its_parameters_and_refuses_the_others(capsys, model):
    spec = cap.MODELS[model]
    required = [row.name for row in spec.parameters if row.required]
    words, _ = _arguments(spec, library=False)
    if required:  # each required option left out is named
        flag = OPTIONS[required[0]].flag
        i = words.index(flag)
        assert (
            main(["predict", "--model", model, "--c0-pf", "50", *words[:i], *words[i + 2 :]]) == 2
        )
        assert f"model {model!r} needs {flag}" in capsys.readouterr().err
    other = next(opt for opt in OPTIONS.values() if opt.name not in spec.parameter_names)
    extra = [other.flag, "1" if other.kind == "constant" else "0.3"]
    assert main(["predict", "--model", model, "--c0-pf", "50", *words, *extra]) == 2
    assert f"{other.flag} is not a parameter of model {model!r}" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# one registration: the toy model's options are in the CLI, typed and described


def _toy(strain, c0, n):
    return c0 * (1 + strain) ** n


@pytest.fixture
def toy():
    row = cap.ModelParameter("n", "-", "the toy's exponent", symbol="n_toy", bounds=(0.0, 5.0))
    spec = cap.register_model("test-cli-toy", _toy, [row], equation="ours")
    try:
        yield spec
    finally:
        cap.MODELS.pop("test-cli-toy")


def test_a_registered_model_brings_its_options_to_the_cli(capsys, toy):
    assert main(["predict", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "test-cli-toy" in text.replace("- ", "-")
    assert "--n FLOAT RANGE n_toy (test-cli-toy): the toy's exponent. [0.0<x<=5.0]" in text
    argv = ["--model", "test-cli-toy", "--c0-pf", "50"]
    assert main(["predict", *argv, "--n", "1.5", "--strain", "0:1:0.5", "--format", "json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert_allclose(
        got["capacitance_pf"], 50 * (1 + np.array([0, 0.5, 1])) ** 1.5, rtol=1e-11
    )  # JSON: 12 digits
    assert main(["strain", *argv, "--n", "2", "--capacitance-pf", "112.5", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["strain"] == pytest.approx([0.5], abs=1e-10)
    # refused as every option is: its range, its absence, another model's
    assert main(["predict", *argv, "--n", "7"]) == 2
    assert "--n" in capsys.readouterr().err
    assert main(["predict", *argv]) == 2
    assert "model 'test-cli-toy' needs --n" in capsys.readouterr().err
    assert main(["predict", "--model", "isotropic", "--c0-pf", "50", "--n", "1"]) == 2
    assert "--n is not a parameter of model 'isotropic'" in capsys.readouterr().err
    assert main(["strain", "--model-file", "m.json", "--n", "1", "--capacitance-pf", "60"]) == 2
    assert "drop the model options" in capsys.readouterr().err


def test_a_removed_model_takes_its_options_away(capsys, toy):
    assert _option("predict", "n").opts == ["--n"]
    cap.MODELS.pop("test-cli-toy")
    try:
        assert all(p.name != "n" for p in all_commands()["predict"].params)
        assert main(["predict", "--model", "isotropic", "--c0-pf", "50", "--n", "1"]) == 2
        err = capsys.readouterr().err  # click's wording varies: "No such option: --n" (8.1)
        assert "No such option" in err and "--n" in err
    finally:
        cap.MODELS["test-cli-toy"] = toy


@pytest.mark.parametrize(
    ("name", "command", "message"),
    [
        ("trial", "strain", "--trial clashes with strain's own"),
        ("fringe", "predict", "--fringe clashes with the model options"),
    ],
)
def test_a_parameter_that_takes_an_options_name_is_refused(capsys, name, command, message):
    row = cap.ModelParameter(name, "-", "takes a name already taken", bounds=(0.0, 1.0))
    cap.register_model("test-cli-clash", lambda strain, c0, **p: c0 * (1 + strain), [row])
    try:
        assert main([command, "--help"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("stretchcap: error: ") and message in err
    finally:
        cap.MODELS.pop("test-cli-clash")


# --- trust round two (issue 24): a ratio no material has is refused, an unusual one noted ---


def _predict(capsys, *words, grid="0:1.5:0.5"):
    code = main(["predict", "--c0-pf", "50", *words, "--strain", grid, "--format", "csv"])
    return code, capsys.readouterr().err


@pytest.mark.parametrize(
    "words, message",
    [
        (
            ["--model", "empirical", "--nu-w", "1e308", "--nu-t", "0.3"],
            "--nu-w: ν_w = 1e+308 at strain = 0 is outside the range of a Poisson's ratio: "
            "-10 <= ν_w <= 10",
        ),
        (
            ["--model", "hyperelastic", "--nu-w", "0.3", "--nu-t", "1e308"],
            "--nu-t: ν_t = 1e+308 at strain = 0 is outside the range",
        ),
        (
            ["--model", "empirical", "--nu-w", "0.3,1e6", "--nu-t", "0.3"],
            "--nu-w: ν_w = 1.5e+06 at strain = 1.5 is outside the range",
        ),
        (
            ["--model", "empirical", "--nu-w", ",".join(["0.1"] * 5000), "--nu-t", "0.3"],
            "--nu-w: 5000 coefficients, at most 11",
        ),
        (
            ["--model", "hyperelastic", "--nu-w", "1_0", "--nu-t", "0.3"],
            "--nu-w '1_0': '_' is not part of a number",
        ),
    ],
)
def test_predict_refuses_an_impossible_ratio(capsys, words, message):
    code, err = _predict(capsys, *words)
    assert code == 2 and err.startswith(f"stretchcap: error: {message}"), err
    assert err.count("\n") == 1


def test_predict_notes_an_unusual_ratio_and_keeps_a_plausible_one_quiet(capsys):
    code, err = _predict(capsys, "--model", "hyperelastic", "--nu-w", "-5", "--nu-t", "0.3")
    assert code == 0 and "stretchcap: note: --nu-w: ν_w = -5 at strain = 0: |ν_w| > 1" in err
    code, err = _predict(
        capsys, "--model", "empirical", "--nu-w", "0.3,0.06", "--nu-t", "0.63,-0.06"
    )
    assert code == 0 and err == ""


def test_strain_refuses_an_underscore_reading_as_a_number(capsys):
    argv = ["strain", "--model", "isotropic", "--c0-pf", "50", "1_0"]
    assert main(argv) == 2
    assert "'1_0' is not a capacitance in pF" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args",
    [
        ["predict", "--model", "isotropic", "--c0-pf", "1_0", "--strain", "0.5"],
        ["predict", "--model", "isotropic", "--c0-pf", "50", "--strain", "0:1_0:0.5"],
    ],
)
def test_an_underscore_number_is_refused_by_every_number_option(args, capsys):
    # float() reads '1_0' as 10 (a Python literal): the shared option types and grid refuse it
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("stretchcap: error:") and err.count("\n") == 1 and "1_0" in err
