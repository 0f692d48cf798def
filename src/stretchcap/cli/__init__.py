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
- ``materials``: ``fit-material`` and ``laminate``.

A new command goes in the module of its concern (or a new one imported below) and
registers itself with ``@cli.command()``.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

import click

from stretchcap.cli import acquire as _acquire  # noqa: F401 (registers acquire, live)
from stretchcap.cli import calibration, design, lab, materials, models  # noqa: F401 (registers commands)
from stretchcap.cli._common import cli, emit, parse_coefficients, parse_grid
from stretchcap.cli.lab import print_design_summary
from stretchcap.cli.models import model_from_options
from stretchcap.errors import StretchcapError

__all__ = [
    "cli",
    "emit",
    "entry",
    "main",
    "model_from_options",
    "parse_coefficients",
    "parse_grid",
    "print_design_summary",
]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return its exit code (0 success, 2 bad input)."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        rv = cli.main(args=args, prog_name="stretchcap", standalone_mode=False)
    except StretchcapError as exc:
        click.echo(f"stretchcap: error: {exc}", err=True)
        return 2
    except click.exceptions.Abort:
        click.echo("stretchcap: error: aborted", err=True)
        return 1
    except click.ClickException as exc:
        click.echo(f"stretchcap: error: {exc.format_message()}", err=True)
        return 2
    except OSError as exc:
        click.echo(f"stretchcap: error: {exc}", err=True)
        return 2
    return int(rv) if isinstance(rv, int) else 0


def entry() -> None:  # pragma: no cover - the console script
    """Console-script entry point."""
    sys.exit(main())
