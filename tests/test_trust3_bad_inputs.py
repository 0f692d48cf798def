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
