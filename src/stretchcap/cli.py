"""The ``stretchcap`` command: a thin layer over the library.

Every command converts the field's units (mm, pF, MPa, %) at this edge, calls the
library, and prints a table, CSV or one JSON object. Bad input raises
:class:`~stretchcap.errors.StretchcapError` in the library; :func:`main` turns it
into one line ``stretchcap: error: ...`` on stderr and exit code 2.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from typing import Any

import click
import numpy as np

from stretchcap import __version__
from stretchcap.errors import StretchcapError

# ---------------------------------------------------------------------------------------------
# shared helpers


def parse_grid(text: str, name: str = "--strain") -> np.ndarray:
    """Parse ``START:STOP:STEP`` (STOP included) into an array; a single number is one point."""
    parts = text.split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise StretchcapError(f"{name} {text!r}: expected START:STOP:STEP of numbers") from None
    if len(values) == 1:
        return np.array(values)
    if len(values) != 3:
        raise StretchcapError(f"{name} {text!r}: expected START:STOP:STEP")
    start, stop, step = values
    if not step > 0 or stop < start or not all(np.isfinite(values)):
        raise StretchcapError(f"{name} {text!r}: need STOP >= START and STEP > 0")
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    grid = start + step * np.arange(n)
    if abs(grid[-1] - stop) > 1e-9 * max(1.0, abs(stop)):
        grid = np.append(grid, stop)
    return grid


def parse_coefficients(text: str | None, name: str) -> list[float] | None:
    """Parse ``A[,B,...]`` polynomial coefficients (constant first)."""
    if text is None:
        return None
    try:
        coefs = [float(p) for p in text.split(",") if p.strip() != ""]
    except ValueError:
        raise StretchcapError(f"{name} {text!r}: expected comma-separated numbers") from None
    if not coefs or not all(np.isfinite(coefs)):
        raise StretchcapError(f"{name} {text!r}: expected finite comma-separated numbers")
    return coefs


def emit(columns: dict[str, Any], fmt: str, extra: dict[str, Any] | None = None) -> None:
    """Print equal-length columns as a table, CSV, or one JSON object (with ``extra`` keys)."""
    if fmt == "json":
        obj = dict(extra or {})
        obj.update({k: _jsonable(v) for k, v in columns.items()})
        click.echo(json.dumps(obj))
        return
    names = list(columns)
    rows = zip(*(np.asarray(columns[n]).tolist() for n in names), strict=True)
    if fmt == "csv":
        click.echo(",".join(names))
        for row in rows:
            click.echo(",".join(_cell(v) for v in row))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(*names, title=(extra or {}).get("title"))
    for row in rows:
        table.add_row(*(_cell(v) for v in row))
    Console().print(table)


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return "" if not np.isfinite(v) else f"{v:.6g}"
    return str(v)


def _jsonable(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, float) and not np.isfinite(v):
        return None
    if isinstance(v, list):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        return _jsonable(v.item())
    return v


FORMAT = click.option(
    "--format", "fmt", type=click.Choice(["table", "json", "csv"]), default="table", show_default=True
)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="stretchcap")
def cli() -> None:
    """stretchcap: Poisson's ratios and capacitance models of stretchable capacitive sensors."""


# ---------------------------------------------------------------------------------------------
# predict and strain (capacitance models)

# ---------------------------------------------------------------------------------------------
# demo

# ---------------------------------------------------------------------------------------------
# measure (imaging)

# ---------------------------------------------------------------------------------------------
# simulate (virtual lab)

# ---------------------------------------------------------------------------------------------
# analyze, calibrate, export

# ---------------------------------------------------------------------------------------------
# fit-material and laminate (mechanics)

# ---------------------------------------------------------------------------------------------
# entry point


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


if __name__ == "__main__":  # pragma: no cover
    entry()
