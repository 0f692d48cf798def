"""Every numeric option of every command has a range, shown in its --help, and a float one
refuses NaN and ±inf (trust round two, item 3). The walk takes the commands from the CLI's
registry, so that a command or option added is an option checked."""

from __future__ import annotations

import click
import pytest

from stretchcap.cli import all_commands
from stretchcap.cli._common import FiniteRange

NUMERIC = (click.types.IntParamType, click.types.FloatParamType)


def _numeric_options():
    for name, command in sorted(all_commands().items()):
        for param in command.params:
            if isinstance(param, click.Option) and isinstance(param.type, NUMERIC):
                yield name, command, param


def test_the_walk_sees_the_commands_and_their_numeric_options():
    found = {(name, p.name) for name, _, p in _numeric_options()}
    assert len(found) > 40
    assert {("design", "port"), ("measure", "px_per_mm"), ("acquire", "speed_up")} <= found


def test_every_numeric_option_has_a_range_shown_in_its_help():
    missing, unshown, not_finite = [], [], []
    for name, command, param in _numeric_options():
        kind = param.type
        where = f"{name} {param.opts[0]}"
        if not isinstance(kind, click.types._NumberRangeBase) or (
            kind.min is None and kind.max is None
        ):
            missing.append(where)
            continue
        if isinstance(kind, click.types.FloatParamType) and not isinstance(kind, FiniteRange):
            not_finite.append(where)
        ctx = click.Context(command, info_name=name)
        record = param.get_help_record(ctx)
        if record is None or kind._describe_range() not in record[1]:
            unshown.append(where)
    assert not missing, f"numeric options without a range: {missing}"
    assert not not_finite, f"float options that take NaN (use FiniteRange): {not_finite}"
    assert not unshown, f"ranges not shown in --help: {unshown}"


@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "1e309"])
def test_finite_ranges_refuse_what_is_not_a_finite_number(text):
    for _name, _, param in _numeric_options():
        if isinstance(param.type, FiniteRange):
            with pytest.raises(click.BadParameter):
                param.type.convert(text, param, None)


@pytest.mark.parametrize(
    "args, option",
    [
        (["measure", "width", "f.png", "--px-per-mm", "1e308"], "--px-per-mm"),
        (["acquire", "C", "--sample", "a", "--design", "d", "--speed-up", "0"], "--speed-up"),
        (["acquire", "C", "--sample", "a", "--design", "d", "--frame-every-pct", "0"],
         "--frame-every-pct"),
        (["design", "--c0-pf", "40:60", "--max-strain", "1.5", "--eps-r", "nan"], "--eps-r"),
        (["design", "--serve", "--port", "99999"], "--port"),
    ],
)  # fmt: skip
def test_the_audits_option_values_are_refused_by_their_ranges(capsys, args, option):
    # internal errors in the audit (trust round two, item 4); refused before anything runs
    from stretchcap.cli import main

    assert main(args) == 2
    err = capsys.readouterr().err
    assert (
        err.startswith(f"stretchcap: error: Invalid value for '{option}'") and err.count("\n") == 1
    )
