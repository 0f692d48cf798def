"""The ``stretchcap`` command: a thin layer over the library.

Every command converts the field's units (mm, pF, MPa, %) at this edge, calls the
library, and prints a table, CSV or one JSON object. Bad input raises
:class:`~stretchcap.errors.StretchcapError` in the library; :func:`main` turns it
into one line ``stretchcap: error: ...`` on stderr and exit code 2.

The package is the only place that imports click and rich. Its modules:

- ``_common``: the group, ``--format``, ``START:STOP:STEP`` grids, coefficient lists and
  the table / CSV / JSON output;
- ``models``: ``predict`` and ``strain`` (the capacitance models and their options);
- ``lab``: ``measure``, ``simulate``, ``analyze`` and ``demo``;
- ``calibration``: ``calibrate`` and ``export``;
- ``materials``: ``fit-material`` and ``laminate``;
- ``solve``: the sensor solved by finite elements (the extra ``fem``);
- ``acquire`` (``acquire``, ``live``), ``check``, ``cycles``, ``datasheet``, ``design`` and
  ``init``: one concern each.

The command line starts in :func:`stretchcap.__main__.run` (``python -m stretchcap`` and
the console script ``stretchcap``), which imports :func:`main` from here only once it has
its Ctrl-C handling in place; this package imports nothing of it.

A new command goes in the module of its concern (or a new one) and registers itself with
``@cli.command()``; its name and module go in
:data:`stretchcap.cli._common.COMMAND_MODULES`, where the group finds the module to import
when the command is asked for: a command imports only its own module.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Sequence

import click

from stretchcap._lazy import attach
from stretchcap.cli._common import (
    COMMAND_MODULES,
    VERBOSE,
    all_commands,
    cli,
    emit,
    parse_coefficients,
    parse_grid,
)
from stretchcap.cli._failure import internal_error_line, is_user_error, user_error_line
from stretchcap.cli._signals import Interrupted, interruptible
from stretchcap.errors import StretchcapWarning

__getattr__, __dir__ = attach(
    __name__,
    {"print_design_summary": "stretchcap.cli.lab", "model_from_options": "stretchcap.cli.models"},
    sorted(set(COMMAND_MODULES.values())),  # the command modules themselves
)


__all__ = [
    "all_commands",
    "cli",
    "emit",
    "main",
    "model_from_options",
    "parse_coefficients",
    "parse_grid",
    "print_design_summary",
]


def _out_option(args: Sequence[str]) -> str | None:
    """The ``--out`` of the command line, where the traceback of an internal error goes."""
    for i, a in enumerate(args):
        if a == "--out" and i + 1 < len(args):
            return args[i + 1]
        if a.startswith("--out="):
            return a.split("=", 1)[1]
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return its exit code (``docs/exit-codes.md``): 0 success,
    2 bad input or an excluded sample, 1 an internal error, 130/143 interrupted."""
    args = list(sys.argv[1:] if argv is None else argv)
    VERBOSE["on"] = False
    try:
        with interruptible(), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")  # library warnings become notes, one line each
            rv = cli.main(args=args, prog_name="stretchcap", standalone_mode=False)
        _echo_notes(caught)
    except Interrupted as exc:
        click.echo(f"stretchcap: error: interrupted ({exc.signal_name})", err=True)
        return exc.exit_code
    except click.exceptions.Abort:
        click.echo("stretchcap: error: aborted", err=True)
        return 130
    except click.ClickException as exc:
        click.echo(f"stretchcap: error: {exc.format_message()}", err=True)
        return 2
    except Exception as exc:
        if is_user_error(exc):
            click.echo(user_error_line(exc), err=True)
            for note in getattr(exc, "__notes__", ()) if VERBOSE["on"] else ():
                click.echo(f"stretchcap: detail: {' '.join(str(note).split())}", err=True)
            return 2
        # a bug: one line, the traceback in a log file
        click.echo(internal_error_line(exc, _out_option(args)), err=True)
        return 1
    return int(rv) if isinstance(rv, int) else 0


def _echo_notes(caught: Sequence[warnings.WarningMessage]) -> None:
    """The library's warnings of a command that succeeded, as ``stretchcap: note: …`` lines
    on stderr, each once. Our notes are StretchcapWarnings; any other category (NumPy's
    RuntimeWarning, a deprecation) is the noise of a library underneath, never shown as a
    note: with ``--verbose`` it is printed as what it is, ``python warning: CATEGORY: …
    (FILE:LINE)``, else not at all."""
    seen: set[str] = set()
    for w in caught:
        text = " ".join(str(w.message).split())
        ours = issubclass(w.category, StretchcapWarning)
        line = (
            f"stretchcap: note: {text}"
            if ours
            else f"python warning: {w.category.__name__}: {text} ({w.filename}:{w.lineno})"
        )
        if line in seen or not (ours or VERBOSE["on"]):
            continue
        seen.add(line)
        click.echo(line, err=True)
