"""What every command shares: the group, ``--format``, grids, numbers, output formatting.

The commands register themselves on :func:`cli`, the group, when their modules are
imported; the group imports a command's module when the command is asked for
(:data:`COMMAND_MODULES`), so a command pays for its own imports only.
:func:`stretchcap.cli.main` runs it.
"""

from __future__ import annotations

import importlib
import itertools
import math
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import click
import numpy as np

from stretchcap import paper
from stretchcap._output import jsonable
from stretchcap._processes import VERBOSE  # --verbose's flag: the workers print as this process
from stretchcap.errors import StretchcapError


def _refuse_underscore(text: str, name: str, form: str) -> None:
    """Refuse ``1_0``, a Python literal float() reads as 10, not a number a user types."""
    if "_" in text:
        raise StretchcapError(f"{name} {text!r}: '_' is not part of a number ({form})")


def _count(n: float) -> str:
    """A number of points as a user counts them: 1,000,001, not 1e+06 (rounded to the limit)."""
    return f"{int(n):,d}" if n < 1e15 else f"{n:.3g}"


def parse_grid(text: str, name: str = "--strain") -> np.ndarray:
    """Parse ``START:STOP:STEP`` (STOP included) into an array; a single number is one point."""
    _refuse_underscore(text, name, "START:STOP:STEP of numbers")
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
    count = (stop - start) / step + 1
    if not count <= paper.MAX_GRID_POINTS:
        raise StretchcapError(
            f"{name} {text!r}: {_count(count)} points; at most {paper.MAX_GRID_POINTS:,d} "
            "(a larger STEP)"
        )
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    grid = np.round(start + step * np.arange(n), 12)  # 0.1 * 3 is 0.3, not 0.30000000000000004
    if abs(grid[-1] - stop) > 1e-9 * max(1.0, abs(stop)):
        grid = np.append(grid, stop)
    return grid


def parse_coefficients(text: str | None, name: str) -> list[float] | None:
    """Parse ``A[,B,...]`` polynomial coefficients (constant first); an empty one
    (``0.3,,0.1``, a trailing comma) is refused, never dropped: dropping it would move every
    later coefficient to a lower power."""
    if text is None:
        return None
    parts = text.split(",")
    empty = [i + 1 for i, p in enumerate(parts) if not p.strip()]
    if empty and text.strip():
        raise StretchcapError(
            f"{name} {text!r}: coefficient {empty[0]} of {len(parts)} is empty "
            "(comma-separated numbers, constant first)"
        )
    _refuse_underscore(text, name, "comma-separated numbers, constant first")
    try:
        coefs = [float(p) for p in parts if p.strip()]
    except ValueError:
        raise StretchcapError(f"{name} {text!r}: expected comma-separated numbers") from None
    if not coefs or not all(np.isfinite(coefs)):
        raise StretchcapError(f"{name} {text!r}: expected finite comma-separated numbers")
    return coefs


def emit(
    columns: dict[str, Any],
    fmt: str,
    extra: dict[str, Any] | None = None,
    headers: dict[str, str] | None = None,
) -> None:
    """Print equal-length columns as a table, CSV, or one JSON object (with ``extra`` keys).

    ``headers`` relabels columns in the table only (CSV and JSON keep the column names)."""
    if fmt == "json":
        import json

        obj = {k: jsonable(v) for k, v in (extra or {}).items() if k != "title"}
        obj.update({k: jsonable(v) for k, v in columns.items()})
        click.echo(json.dumps(obj))
        return
    names = list(columns)
    rows = zip(*(np.asarray(columns[n]).tolist() for n in names), strict=True)
    if fmt == "csv":  # written in blocks of rows: one echo a row cost more than the reading
        click.echo(",".join(names))
        while block := list(itertools.islice(rows, _CSV_BLOCK)):
            click.echo("\n".join(",".join(map(_cell, row)) for row in block))
        return
    n_rows = len(columns[names[0]]) if names else 0
    if n_rows > paper.MAX_TABLE_ROWS:
        raise StretchcapError(
            f"{n_rows} rows: a table shows at most {paper.MAX_TABLE_ROWS} "
            "(--format csv or --format json for more)"
        )
    from rich.console import Console
    from rich.table import Table

    labels = [(headers or {}).get(n, n) for n in names]
    table = Table(*labels, title=(extra or {}).get("title"))
    for row in rows:
        table.add_row(*(_cell(v) for v in row))
    # a terminal's own width; piped into a file, the table's natural width (up to 200).
    # Cells and titles are plain text: a "[x]" or ":name:" in a design's name is printed
    # as it is (no markup, no emoji codes), and no highlighter runs over numbers.
    console = Console(
        width=None if sys.stdout.isatty() else 200, markup=False, emoji=False, highlight=False
    )
    console.print(table)


_CSV_BLOCK = 10_000  # rows per write of a CSV


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}" if math.isfinite(v) else ""
    return str(v)


FORMAT = click.option(
    "--format",
    "fmt",
    type=click.Choice(["table", "json", "csv"]),
    default="table",
    show_default=True,
)


COMMAND_MODULES = {
    "acquire": "acquire",
    "live": "acquire",
    "calibrate": "calibration",
    "export": "calibration",
    "check": "check",
    "cycles": "cycles",
    "datasheet": "datasheet",
    "design": "design",
    "init": "init",
    "demo": "lab",
    "measure": "lab",
    "simulate": "lab",
    "analyze": "lab",
    "fit-material": "materials",
    "laminate": "materials",
    "predict": "models",
    "strain": "models",
    "solve": "solve",
}
"""Each command's module in :mod:`stretchcap.cli` (``tests/test_cli.py`` checks that the
modules register exactly these)."""


class _LazyGroup(click.Group):
    """A group whose commands' modules are imported when a command is looked up."""

    def get_command(self, ctx: click.Context | None, cmd_name: str) -> click.Command | None:
        if cmd_name not in self.commands and cmd_name in COMMAND_MODULES:
            importlib.import_module(f"stretchcap.cli.{COMMAND_MODULES[cmd_name]}")
        return super().get_command(ctx, cmd_name)  # type: ignore[arg-type]

    def list_commands(self, ctx: click.Context | None) -> list[str]:
        return sorted(set(self.commands) | set(COMMAND_MODULES))

    def resolve_command(
        self, ctx: click.Context, args: list[str]
    ) -> tuple[str | None, click.Command | None, list[str]]:
        name = args[0] if args else ""
        if name not in self.commands and name not in COMMAND_MODULES and name[:1] != "-":
            all_commands()  # a name we do not know: click's "Did you mean …?" needs them all
        return super().resolve_command(ctx, args)


def all_commands() -> dict[str, click.Command]:
    """Every command of :func:`cli` by name (their modules imported)."""
    found = {name: cli.get_command(None, name) for name in cli.list_commands(None)}
    return {name: command for name, command in found.items() if command is not None}


def _verbose(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    """``--verbose`` into :data:`stretchcap._processes.VERBOSE` (``main`` resets it): this
    process and the workers of a pool made meanwhile print the libraries' warnings."""
    VERBOSE["on"] = bool(value)


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="stretchcap", prog_name="stretchcap")
@click.option(
    "--verbose",
    is_flag=True,
    expose_value=False,
    is_eager=True,
    callback=_verbose,
    help="Also print the warnings of the libraries underneath (NumPy's RuntimeWarnings, "
    "say) on stderr, as 'python warning: …'; they are never notes of ours.",
)
def cli() -> None:
    """stretchcap: Poisson's ratios and capacitance models of stretchable capacitive sensors."""


def max_workers() -> int:
    """The most ``--workers`` a command takes: :data:`stretchcap.paper.MAX_WORKERS_PER_CORE`
    × the machine's cores."""
    return paper.MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)


def check_workers(workers: int | None) -> None:
    """Refuse ``--workers`` below 1 or above :func:`max_workers`."""
    if workers is not None and not 1 <= workers <= max_workers():
        raise StretchcapError(
            f"--workers {workers}: must be between 1 and {max_workers()} "
            f"({paper.MAX_WORKERS_PER_CORE} × {os.cpu_count() or 1} cores)"
        )


class _Workers(click.IntRange):
    """``--workers``: 1 to :func:`max_workers`, refused with :func:`check_workers`' line."""

    def __init__(self) -> None:
        super().__init__(1, max_workers())

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        rv = click.INT.convert(value, param, ctx)
        check_workers(rv)
        return rv


WORKERS = _Workers()
"""The type of every ``--workers``."""


SEED = click.IntRange(min=0)
"""The type of every ``--seed``: a non-negative integer."""


class FiniteRange(click.FloatRange):
    """A click FloatRange that also refuses NaN (which passes every comparison) and ±inf;
    its bounds are shown in ``--help`` as any range's (trust round two, item 3)."""

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        if isinstance(value, str) and "_" in value:  # float() reads '1_0' as 10
            self.fail(f"{value!r}: '_' is not part of a number", param, ctx)
        rv = super().convert(value, param, ctx)
        if isinstance(rv, float) and not np.isfinite(rv):
            self.fail(f"{rv} is not a finite number", param, ctx)
        return rv


def positive(high: float) -> FiniteRange:
    """A finite float in (0, high]."""
    return FiniteRange(0.0, high, min_open=True)


def within(low: float, high: float) -> FiniteRange:
    """A finite float in [low, high]."""
    return FiniteRange(low, high)


LENGTH_MM = positive(paper.MAX_OPTION_LENGTH_MM)
"""The type of a length option [mm] (a sample, a window, a scale's unit)."""
CAPACITANCE_PF = positive(paper.MAX_OPTION_CAPACITANCE_PF)
"""The type of a capacitance option [pF]."""
FREQUENCY_HZ = positive(paper.MAX_OPTION_FREQUENCY_HZ)
"""The type of a test frequency [Hz]."""
EPS_R = within(1.0, paper.MAX_OPTION_EPS_R)
"""The type of a relative permittivity [-]."""
PX_PER_MM = positive(paper.MAX_PX_PER_MM)
"""The type of a camera scale [px/mm]."""


def pct_cell(v: Any) -> str:
    """A relative error as a signed percentage cell; ``n/a`` when missing or not finite."""
    return "n/a" if v is None or not np.isfinite(v) else f"{100 * v:+.1f} %"


def command_line() -> str:
    """The running command with its parameters, for a model's provenance."""
    ctx = click.get_current_context()
    words = [ctx.command_path]
    for param in ctx.command.params:
        value = ctx.params.get(param.name)
        if value is None or value is False:
            continue
        if isinstance(param, click.Argument):
            words.append(str(value))
        else:
            words.append(param.opts[0] if value is True else f"{param.opts[0]} {value}")
    return " ".join(words)


def refuse_overwrite(out: str | None, force: bool) -> None:
    """Refuse to replace an existing output file unless ``--force`` was given."""
    if out is not None and os.path.exists(out) and not force:
        raise StretchcapError(f"{out} exists: give --force to overwrite it")


@contextmanager
def progress_bar(description: str, enabled: bool | None = None) -> Iterator[Callable[..., None]]:
    """A Rich progress bar on stderr; yields ``update(done, total, label)`` for the library.

    The library reports progress through callbacks and never draws: this is where the bar
    lives. Shown only when stderr is a terminal unless ``enabled`` says otherwise.
    """
    show = sys.stderr.isatty() if enabled is None else enabled
    if not show:  # no bar at all (a disabled one of Rich before 14.3 leaves an empty line)
        yield lambda done, total, label="": None
        return
    from rich.console import Console
    from rich.progress import Progress

    with Progress(console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(description, total=None)

        def update(done: int, total: int | None, label: str = "") -> None:
            bar.update(task, completed=done, total=total, description=label or description)

        yield update
