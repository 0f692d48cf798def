"""Bad input never reaches "internal error" (trust round two, item 4): a STACK.toml value that
is not a number, an integer of 5000 digits, and results.json given to ``datasheet`` that is
not results are each one clear line and exit 2. Each family is a Hypothesis strategy: a few
examples here, more under ``slow`` (item 9)."""

from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stretchcap.cli import main

LAYER = '[[layer]]\nname = "d"\nthickness_mm = 0.6\nmaterial = "neo-hookean"\nmu_mpa = {}\n'
BAD_TOML_VALUES = st.one_of(
    st.just("9" * 5000),  # over Python's 4300-digit limit of int()
    st.text("abcx ", min_size=1, max_size=6).map(json.dumps),  # a string
    st.sampled_from(["{a = 1}", "[[1, 2], [3]]", "[]", "true", "nan", "inf"]),
)
BAD_RESULTS = st.one_of(
    st.sampled_from(
        [
            "[]",
            "null",
            "3",
            '"x"',
            '{"designs": null}',
            '{"designs": {}}',
            '{"designs": []}',
            '{"designs": {"a": 3}}',
            '{"designs": {"a": null}}',
            '{"designs": {"a": {}}, "experiment": 5}',
            "[" * 100000,
            "{",
        ]
    ),  # fmt: skip
    st.builds('{{"designs": {{"a": {{"n_samples": {}}}}}}}'.format, st.just("9" * 5000)),
)
FEW = settings(
    max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
MANY = settings(
    max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _one_clear_line(capsys, args):
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("stretchcap: error: "), err
    assert "internal error" not in err
    return err


def _stack(tmp_path, capsys, value):
    path = tmp_path / "STACK.toml"
    path.write_text(LAYER.format(value) + "dielectric = true\n", encoding="utf-8")
    _one_clear_line(capsys, ["laminate", str(path)])


def _results(tmp_path, capsys, text):
    (tmp_path / "r").mkdir(exist_ok=True)
    (tmp_path / "r" / "results.json").write_text(text, encoding="utf-8")
    _one_clear_line(capsys, ["datasheet", str(tmp_path / "r" / "results.json"),
                             "--out", str(tmp_path / "o")])  # fmt: skip
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").glob("datasheet-*"))


@FEW
@given(value=BAD_TOML_VALUES)
def test_a_stack_value_that_is_not_a_number_is_exit_2(tmp_path, capsys, value):
    _stack(tmp_path, capsys, value)


@FEW
@given(text=BAD_RESULTS)
def test_datasheet_of_what_is_not_results_is_exit_2(tmp_path, capsys, text):
    _results(tmp_path, capsys, text)


@pytest.mark.slow
@MANY
@given(value=BAD_TOML_VALUES)
def test_a_stack_value_that_is_not_a_number_is_exit_2_many(tmp_path, capsys, value):
    _stack(tmp_path, capsys, value)


@pytest.mark.slow
@MANY
@given(text=BAD_RESULTS)
def test_datasheet_of_what_is_not_results_is_exit_2_many(tmp_path, capsys, text):
    _results(tmp_path, capsys, text)


# --- the model file: every value it is read with is checked (item 4: 5000 digits, a NaN
# covariance; item 5: draws that do not match the model's parameters)


def _model_text(edit) -> str:
    """The calibrated test model's file (draws of its exponent curve and C0; a valid
    covariance on the curve) as JSON text, ``edit(dict)`` applied; an edit may return text
    for what JSON cannot hold as a Python value (an integer of thousands of digits)."""
    from _calibrated import exponent

    data = exponent().to_dict()
    data["parameters"]["exponent"]["covariance"] = [[1e-4, 2e-5], [2e-5, 1e-4]]
    out = edit(data)
    return out if isinstance(out, str) else json.dumps(data)


def _set(path, value):
    def edit(data):
        *keys, last = path
        for k in keys:
            data = data[k]
        data[last] = value

    return edit


def _raw(key, digits):  # a JSON number of ``digits`` digits where ``key``'s value was
    def edit(data):
        data[key] = 12345
        return json.dumps(data).replace(f'"{key}": 12345', f'"{key}": ' + "9" * digits, 1)

    return edit


COV = ("parameters", "exponent", "covariance")
BAD_MODEL_EDITS = st.one_of(
    st.sampled_from(
        [
            _raw("c0_pf", 5000),  # over the int-str limit: ValueError in json
            _raw("c0_pf", 4000),  # under it: an int too large for a float
            _raw("recalibrate_every", 4000),
            _set(("recalibrate_every",), 0),
            _set(COV, [[1e-4]]),  # one row for two coefficients
            _set(COV, [[1e-4, 1.0], [0.0, 1e-4]]),  # not symmetric
            _set(COV, [[1e-4, 0.0], [0.0, -1.0]]),  # not positive semi-definite
            _set(COV, "x"),
            _set(("draws", 3, "nu_w"), 0.3),  # a parameter the model does not have
            _set(("draws", 0, "exponent"), [1.3]),  # one coefficient of two
            _set(("draws", 0, "exponent"), 1.3),  # a number for a curve
        ]
    ),
    st.builds(  # a covariance entry that is not finite (LinAlgError in the band's draws)
        lambda i, v: _set((*COV, i // 2, i % 2), v),
        st.integers(0, 3),
        st.sampled_from([float("nan"), float("inf"), -float("inf")]),
    ),
)


def _model(tmp_path, capsys, edit):
    path = tmp_path / "model.json"
    path.write_text(_model_text(edit), encoding="utf-8")
    return _one_clear_line(capsys, ["strain", "--model-file", str(path), "--capacitance-pf", "55"])


def test_the_test_model_with_its_covariance_reads(tmp_path, capsys):
    path = tmp_path / "model.json"
    path.write_text(_model_text(lambda data: None), encoding="utf-8")
    assert main(["strain", "--model-file", str(path), "--capacitance-pf", "55"]) == 0, (
        capsys.readouterr().err
    )


@FEW
@given(edit=BAD_MODEL_EDITS)
def test_a_model_file_value_that_cannot_be_used_is_exit_2(tmp_path, capsys, edit):
    _model(tmp_path, capsys, edit)


@pytest.mark.slow
@MANY
@given(edit=BAD_MODEL_EDITS)
def test_a_model_file_value_that_cannot_be_used_is_exit_2_many(tmp_path, capsys, edit):
    _model(tmp_path, capsys, edit)


def test_a_nan_covariance_names_the_file_and_key(tmp_path, capsys):
    err = _model(tmp_path, capsys, _set((*COV, 0, 0), float("nan")))
    assert "model.json: key 'parameters.exponent.covariance'" in err, err


def test_a_draw_of_an_unknown_parameter_names_it(tmp_path, capsys):
    err = _model(tmp_path, capsys, _set(("draws", 3, "nu_w"), 0.3))
    assert "key 'draws[3].nu_w': not a parameter of the model" in err


def test_datasheet_refuses_a_broken_model_file_beside_the_results(tmp_path, capsys, small_analysis):
    folder = tmp_path / "r"
    folder.mkdir()
    (folder / "results.json").write_bytes((small_analysis / "results.json").read_bytes())
    (folder / "model-standard.json").write_text(
        _model_text(_set((*COV, 0, 0), float("nan"))), encoding="utf-8"
    )
    _one_clear_line(capsys, ["datasheet", str(folder), "--out", str(tmp_path / "o")])


# --- the audit of ValueError (item 4): input checks raise StretchcapError; a plain
# ValueError is left only where no user input reaches it, each named here with its reason
INTERNAL_VALUE_ERRORS = {
    # a figure registered by code (a developer's contract, at import time; the fifth: a
    # registration naming a table the figures' data does not have)
    "report/figures.py": 5,
    # RatioSource.complement: called by the pipeline with the literal "nu_w" / "nu_t"
    "pipeline/results.py": 1,
    # the [analysis] table's checkers: every one is caught at analysis_value and raised
    # again as a StretchcapError naming the key and value
    "io/analysis_table.py": 12,
}


def test_every_plain_value_error_in_the_source_is_an_internal_contract():
    import re
    from pathlib import Path

    import stretchcap

    src = Path(stretchcap.__file__).parent
    found = {}
    for path in sorted(src.rglob("*.py")):
        n = len(re.findall(r"raise ValueError\(", path.read_text(encoding="utf-8")))
        if n:
            found[path.relative_to(src).as_posix()] = n
    assert found == INTERNAL_VALUE_ERRORS


# --- the manifest: a number it cannot use is refused by its reader, so `check` and
# `analyze` refuse it alike, before any file is read (items 4 and 6)
BAD_MANIFEST_VALUES = st.one_of(
    st.tuples(
        st.sampled_from(["l0_mm = 112.3", "px_per_mm = 30.0", "length_mm = 100.0"]),
        st.sampled_from(["9" * 5000, "9" * 400, "inf", "nan", "1e308", "-1e308"]),
    ),
    st.tuples(st.just("[camera]\npx_per_mm = 5.0"), st.sampled_from(["1e308", "9" * 5000])),
)


def _manifest(tmp_path, capsys, small_campaign, key, value, command="check", field=None):
    text = (small_campaign / "experiment.toml").read_text(encoding="utf-8")
    assert key in text
    field = field or key.rsplit("\n", 1)[-1].split(" = ")[0]
    text = text.replace(key, key.rsplit(" = ", 1)[0] + " = " + value, 1)
    folder = tmp_path / "m"
    folder.mkdir(exist_ok=True)
    (folder / "experiment.toml").write_text(text, encoding="utf-8")
    err = _one_clear_line(capsys, [command, str(folder), "--out", str(tmp_path / "o")]
                          if command == "analyze" else [command, str(folder)])  # fmt: skip
    assert "experiment.toml" in err and (field in err or "digits" in err), err
    assert not (tmp_path / "o").exists()


@FEW
@given(case=BAD_MANIFEST_VALUES)
def test_a_manifest_number_that_cannot_be_used_is_exit_2(tmp_path, capsys, small_campaign, case):
    _manifest(tmp_path, capsys, small_campaign, *case)


@pytest.mark.slow
@MANY
@given(case=BAD_MANIFEST_VALUES)
def test_a_manifest_number_that_cannot_be_used_is_exit_2_many(
    tmp_path, capsys, small_campaign, case
):
    _manifest(tmp_path, capsys, small_campaign, *case)


@pytest.mark.parametrize("command", ["check", "analyze"])
def test_px_per_mm_1e308_is_refused_by_check_and_analyze_alike(
    tmp_path, capsys, small_campaign, command
):
    _manifest(tmp_path, capsys, small_campaign, "px_per_mm = 30.0", "1e308", command)


@pytest.mark.parametrize("command", ["check", "analyze"])
def test_a_grid_step_of_1e_9_is_refused_by_check_and_analyze_alike(
    tmp_path, capsys, small_campaign, command
):
    # analyze ran out of memory: the grid of the sample means would have 1.5e9 points
    _manifest(tmp_path, capsys, small_campaign, "px_per_mm = 30.0",
              "30.0\n\n[analysis]\ngrid_step = 1e-9", command, "grid_step")  # fmt: skip
