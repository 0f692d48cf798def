"""``fit-material`` and ``laminate``: the mechanics of the sensor's materials and layer stack."""

from __future__ import annotations

import json

import click

from stretchcap._output import jsonable
from stretchcap.cli._common import FORMAT, cli, emit, parse_grid
from stretchcap.errors import StretchcapError


@cli.command("fit-material")
@click.argument("data", type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--model",
    required=True,
    help="neo-hookean, mooney-rivlin, yeoh, ogden1..ogden3; compressible-neo-hookean, "
    "hyperfoam (need a lateral_strain column), blatz-ko.",
)
@FORMAT
def fit_material_cmd(data: str, model: str, fmt: str) -> None:
    """Fit a hyperelastic model to uniaxial DATA (CSV: strain, stress_mpa[, lateral_strain]; or SRMD)."""
    from stretchcap.io import read_uniaxial
    from stretchcap.materials import field_units, fit

    table, _ = read_uniaxial(data)
    lateral = table["lateral_strain"].to_numpy() if "lateral_strain" in table else None
    try:
        _, result = fit(model, table["strain"].to_numpy(), table["stress_pa"].to_numpy(), lateral)
    except StretchcapError as exc:
        raise StretchcapError(f"{data}: {exc}") from None
    obj = result.to_dict()
    obj["parameters"] = field_units(model, result.parameters)  # keys and units: the registry's
    obj["stderr"] = field_units(model, result.stderr)
    if fmt == "json":
        click.echo(json.dumps({k: jsonable(v) for k, v in obj.items()}))
        return
    names = list(obj["parameters"])
    emit(
        {
            "parameter": names,
            "value": [obj["parameters"][n] for n in names],
            "stderr": [obj["stderr"][n] for n in names],
        },
        fmt,
        {
            "title": f"{model}: median relative error {result.median_relative_error:.3g}, "
            f"stable {result.stable} (checked to stretch {result.stability_checked_to:.3g})"
            + ("" if result.success else "; the fit did NOT converge")
        },
    )


@cli.command("laminate")
@click.argument("stack_file", metavar="STACK.toml", type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--strain",
    "grid",
    default="0:1.5:0.05",
    show_default=True,
    help="START:STOP:STEP engineering strain (fraction), STOP included.",
)
@FORMAT
def laminate_cmd(stack_file: str, grid: str, fmt: str) -> None:
    """Poisson's ratios and C/C0 of a bonded layer stack under uniaxial stretch."""
    from stretchcap.laminate import Stack, solve

    result = solve(Stack.from_toml(stack_file), parse_grid(grid))
    emit(
        {
            "strain": result.strain,
            "stretch_width": result.stretch_width,
            "nu_w": result.nu_w,
            "nu_t": result.nu_t,
            "capacitance_ratio": result.capacitance_ratio,
        },
        fmt,
        {"title": f"laminate {stack_file} (Hencky ratios; nu_t of the dielectric)"}
        if fmt == "table"
        else None,
    )
