"""``solve``: the sensor solved by finite elements (the extra ``fem``)."""

from __future__ import annotations

import json

import click

from stretchcap import paper
from stretchcap._output import jsonable
from stretchcap.cli._common import (
    EPS_R,
    FORMAT,
    FREQUENCY_HZ,
    LENGTH_MM,
    cli,
    emit,
    parse_grid,
    within,
)
from stretchcap.errors import StretchcapError

MM = 1e-3


def _require_fem() -> None:
    """One line naming the extra when FElupe, tensortrax or scikit-fem is missing."""
    import importlib

    missing = []
    for module in ("felupe", "tensortrax", "skfem"):
        try:
            importlib.import_module(module)
        except ImportError:
            missing.append(module)
    if missing:
        raise StretchcapError(
            f"solve: needs the fem extra ({', '.join(missing)} not installed): "
            "pip install 'stretchcap[fem]'"
        )


@cli.command("solve")
@click.argument("stack_file", metavar="STACK.toml", type=click.Path(exists=True, dir_okay=False))
@click.option("--width-mm", type=LENGTH_MM, required=True, help="Width of the sensor at rest [mm].")
@click.option("--length-mm", type=LENGTH_MM, required=True, help="Gauge length at rest [mm].")
@click.option(
    "--transition-mm",
    type=within(0.0, paper.MAX_OPTION_LENGTH_MM),
    default=paper.TRANSITION_LENGTH / MM,
    show_default=True,
    help="Length of each transition between gauge and tab [mm] (ours; its strain is "
    f"{paper.TRANSITION_FACTOR:g} × the gauge's, the paper's).",
)
@click.option(
    "--eps-r",
    type=EPS_R,
    default=None,
    help="Relative permittivity of the dielectric (default: the stack's eps_r, else "
    f"{paper.DIELECTRIC_EPS_R:.4g}).",
)
@click.option(
    "--strain",
    "grid",
    required=True,
    help="START:STOP:STEP gauge strain (fraction), STOP included; may reach beyond 1.5.",
)
@click.option(
    "--frequency-hz",
    type=FREQUENCY_HZ,
    default=paper.LCR_FREQUENCY,
    show_default=True,
    help="The meter's test frequency [Hz].",
)
@FORMAT
def solve_cmd(
    stack_file: str,
    width_mm: float,
    length_mm: float,
    transition_mm: float,
    eps_r: float | None,
    grid: str,
    frequency_hz: float,
    fmt: str,
) -> None:
    """The sensor of STACK.toml solved by finite elements, one row per strain.

    Section mechanics by FElupe, the electrostatics of the deformed section with the air
    around it by scikit-fem, and the electrodes as an RC line (tabs at one end). Each value
    is the finest of three meshes; CSV and JSON add fringe_factor_strained (the deformed
    section's) and, per column, its Richardson error estimate as <column>_err and the
    observed order as <column>_order (the ratios' from the section mechanics alone, on the
    medium, finest and twice the finest mesh). Needs the extra stretchcap[fem].
    """
    from stretchcap.laminate import Stack

    stack = Stack.from_toml(stack_file)
    strain = parse_grid(grid)
    _require_fem()
    from stretchcap.fem import ROW_KEYS, solve_sensor

    solution = solve_sensor(
        stack,
        width_mm * MM,
        length_mm * MM,
        strain,
        transition_length=transition_mm * MM,
        frequency=frequency_hz,
        eps_r=eps_r,
    )
    rows = solution.rows()
    if fmt == "json":
        click.echo(json.dumps(jsonable(rows)))
        return
    keys = list(rows[0]) if fmt == "csv" else list(ROW_KEYS)
    columns = {k: [r[k] for r in rows] for k in keys}
    err_c = max(r["capacitance_pf_err"] for r in rows)
    err_nu = max((r["nu_t_edge_err"] for r in rows if r["strain"] > 0), default=float("nan"))
    title = (
        f"solve {stack_file}: {width_mm:g} × {length_mm:g} mm (Hencky ratios; capacitance "
        f"without the tabs, Cp and D with them); mesh error ≤ {err_c:.2g} pF, "
        f"ν_t edge ≤ {err_nu:.2g} (Richardson)"
    )
    emit(columns, fmt, {"title": title} if fmt == "table" else None)
