"""``fit-material`` and ``laminate``: the mechanics of the sensor's materials and layer stack."""

from __future__ import annotations

import json
from typing import Any

import click

from stretchcap._output import jsonable
from stretchcap.cli._common import FORMAT, LENGTH_MM, FiniteRange, cli, emit, parse_grid, positive
from stretchcap.errors import StretchcapError, StretchcapWarning


@cli.command("fit-material")
@click.argument("data", type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--model",
    required=True,
    help="neo-hookean, mooney-rivlin, yeoh, ogden1..ogden3; compressible-neo-hookean, "
    "hyperfoam (need a lateral_strain column), blatz-ko.",
)
@click.option(
    "--modes",
    default="uniaxial",
    show_default=True,
    help="Comma-separated loading modes fitted jointly: uniaxial, equibiaxial, pure-shear "
    "(Treloar.txt has all three).",
)
@click.option(
    "--starts",
    type=click.IntRange(1, 1000),  # trust round two: bounded (1000 starts: minutes, not hours)
    default=None,
    help="Least-squares starts (default 24 for models of more than two parameters, else 1).",
)
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True,
              help="Seed of the random starts.")  # fmt: skip
@click.option(
    "--stretch-range",
    type=FiniteRange(1.0, 100.0, min_open=True),
    default=None,
    help="Largest stretch λ (> 1) over which stability is stated, in every mode (default: "
    "each fitted mode's largest stretch, the largest of them for the other modes).",
)
@click.option(
    "--area-mm2", type=positive(1e8), default=None, help="Bluehill log: cross-section [mm²]."
)
@click.option(
    "--gauge-length-mm", type=LENGTH_MM, default=None, help="Bluehill log: gauge length [mm]."
)
@FORMAT
def fit_material_cmd(
    data: str,
    model: str,
    modes: str,
    starts: int | None,
    seed: int,
    stretch_range: float | None,
    area_mm2: float | None,
    gauge_length_mm: float | None,
    fmt: str,
) -> None:
    """Fit a hyperelastic model to DATA: Treloar.txt, an SRMD file, a raw Bluehill log or a
    CSV (strain, stress_mpa[, lateral_strain])."""
    import warnings

    import numpy as np

    from stretchcap.io import read_fit_data
    from stretchcap.materials import MODES, MPA, field_units, fit_modes

    wanted = [m.strip() for m in modes.split(",") if m.strip()]
    table, _ = read_fit_data(data, wanted, area_mm2=area_mm2, gauge_length_mm=gauge_length_mm)
    try:
        with warnings.catch_warnings():  # the flags say it, once, in the output
            warnings.simplefilter("ignore", StretchcapWarning)
            _, result = fit_modes(
                model, table, starts=starts, seed=seed, stretch_range=stretch_range
            )
    except StretchcapError as exc:
        raise StretchcapError(f"{data}: {exc}") from None
    except np.linalg.LinAlgError:  # a data set no start of the model can be fitted to
        raise StretchcapError(
            f"{data}: the {model} fit is singular (the data do not determine its parameters)"
        ) from None
    _fit_notes(model, result)
    parameters = field_units(model, result.parameters)  # keys and units: the registry's
    stderr = field_units(model, result.stderr)
    extrapolated = {
        m: {"stretch": v["stretch"], "nominal_stress_mpa": v["nominal_stress"] / MPA}
        for m, v in result.extrapolated.items()
    }
    obj = result.to_dict()
    obj.update(parameters=parameters, stderr=stderr, extrapolated=extrapolated)
    if fmt == "json":
        click.echo(json.dumps({k: jsonable(v) for k, v in obj.items()}))
        return
    names = list(parameters)
    errors = ", ".join(f"{m} {e:.3g}" for m, e in result.median_relative_error_by_mode.items())
    emit(
        {
            "parameter": names,
            "value": [parameters[n] for n in names],
            "stderr": [stderr[n] for n in names],
        },
        fmt,
        {
            "title": f"{model}: median relative error {errors}; stable {result.stable} in "
            "uniaxial, equibiaxial and pure shear (checked to stretch "
            + ", ".join(f"{m} {result.stability_range[m]:.3g}" for m in MODES)
            + ")"
            + "".join(
                f"; {m} extrapolated: {v['nominal_stress_mpa']:.3g} MPa at stretch "
                f"{v['stretch']:.3g}"
                for m, v in extrapolated.items()
            )
            + (f"; flags: {', '.join(result.flags)}" if result.flags else "")
        },
    )


def _fit_notes(model: str, result: Any) -> None:
    """fit-material's notes on a fit: one mode for a model of many parameters, and a fit
    whose parameters the data do not determine (``ill-determined``)."""
    import warnings

    from stretchcap import paper
    from stretchcap.materials import MODELS

    n_par = len(MODELS[model].parameters)
    if len(result.modes) == 1 and n_par > paper.FIT_ONE_MODE_MAX_PARAMETERS:
        warnings.warn(
            f"{model} has {n_par} parameters and only {result.modes[0]} data: the other "
            "modes are extrapolated (see 'extrapolated'); fit more modes (--modes) or a "
            "model of at most two parameters",
            category=StretchcapWarning,
            stacklevel=1,
        )
    if "ill-determined" in result.flags:
        hint = f"; try --model {result.simpler_model}" if result.simpler_model else ""
        warnings.warn(
            f"{model} is ill-determined: a parameter's standard error exceeds its value{hint}",
            category=StretchcapWarning,
            stacklevel=1,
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
