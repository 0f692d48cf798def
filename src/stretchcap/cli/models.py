"""``predict`` and ``strain``: the capacitance models forward and inverted (DESIGN.md)."""

from __future__ import annotations

from typing import Any

import click
import numpy as np

from stretchcap import paper
from stretchcap.capacitance import MODELS
from stretchcap.cli._common import (
    CAPACITANCE_PF,
    EPS_R,
    FORMAT,
    LENGTH_MM,
    cli,
    emit,
    parse_coefficients,
    parse_grid,
    positive,
    within,
)
from stretchcap.errors import StretchcapError


def model_options(func: Any) -> Any:
    """The model options shared by ``predict`` and ``strain`` (DESIGN.md)."""
    opts = [
        click.option(
            "--model",
            "model",
            default=None,
            metavar="MODEL",
            help=f"Capacitance model: {', '.join(MODELS)}.",
        ),
        click.option(
            "--c0-pf", type=CAPACITANCE_PF, default=None, help="Capacitance at rest [pF]."
        ),
        click.option("--length-mm", type=LENGTH_MM, default=None, help="Gauge length [mm]."),
        click.option("--width-mm", type=LENGTH_MM, default=None, help="Electrode width [mm]."),
        click.option(
            "--thickness-mm", type=LENGTH_MM, default=None, help="Dielectric thickness [mm]."
        ),
        click.option("--eps-r", type=EPS_R, default=None, help="Relative permittivity [-]."),
        click.option(
            "--fringe", is_flag=True, help="Palmer's fringe-field factor on C0 (an upper bound)."
        ),
        click.option("--nu-w", default=None, help="ν_w coefficients A[,B,..] (constant first)."),
        click.option("--nu-t", default=None, help="ν_t coefficients A[,B,..] (constant first)."),
        click.option(
            "--exponent", default=None, help="n(ε) coefficients A[,B,..] (effective-exponent)."
        ),
        click.option(
            "--stack", default=None, type=click.Path(dir_okay=False), help="STACK.toml (laminate)."
        ),
        click.option(
            "--incompressible-sum",
            type=positive(2.0),
            default=None,
            help=f"K = ν_w + ν_t (default {paper.INCOMPRESSIBLE_SUM}).",
        ),
        click.option(
            "--transition-mm",
            type=within(0.0, paper.MAX_OPTION_LENGTH_MM),
            default=None,
            help="Transition length at each end [mm].",
        ),
        click.option(
            "--transition-factor",
            type=within(0.0, 10.0),
            default=None,
            help=f"Transition strain / gauge strain ({paper.TRANSITION_FACTOR}).",
        ),
    ]
    for opt in reversed(opts):
        func = opt(func)
    return func


def model_from_options(o: dict[str, Any]) -> tuple[str, float, dict[str, Any]]:
    """(model name, C0 [F], model parameters in SI) from the shared model options."""
    model = o["model"]
    if model is None:
        raise StretchcapError(f"--model is required; valid names: {', '.join(MODELS)}")
    if model not in MODELS:
        raise StretchcapError(
            f"invalid model selection {model!r}; valid names: {', '.join(MODELS)}"
        )
    dims = [o[k] for k in ("length_mm", "width_mm", "thickness_mm", "eps_r")]
    if o["c0_pf"] is not None:
        if o["width_mm"] is not None or o["thickness_mm"] is not None or o["eps_r"] is not None:
            raise StretchcapError(
                "give either --c0-pf or the geometry (--length-mm ... --eps-r), not both"
            )
        if not (np.isfinite(o["c0_pf"]) and o["c0_pf"] > 0):
            raise StretchcapError(f"--c0-pf {o['c0_pf']!r}: must be a positive number of pF")
        if o["fringe"]:
            raise StretchcapError("--fringe needs the geometry, not --c0-pf")
        if o["length_mm"] is not None and o["transition_mm"] is None:
            raise StretchcapError(
                "--length-mm with --c0-pf is used only by the transition correction: "
                "add --transition-mm, or give the whole geometry instead of --c0-pf"
            )
        c0 = o["c0_pf"] * 1e-12
    elif all(d is not None for d in dims):
        from stretchcap.geometry import SensorGeometry, palmer_fringe_factor

        lt = 0.0 if o["transition_mm"] is None else o["transition_mm"]
        geo = SensorGeometry.from_mm(
            o["length_mm"], o["width_mm"], o["thickness_mm"], o["eps_r"], transition_length_mm=lt
        )
        c0 = geo.c0
        if o["fringe"]:
            c0 *= palmer_fringe_factor(geo.stretchable_length, geo.width, geo.thickness)
    else:
        raise StretchcapError(
            "give --c0-pf, or all of --length-mm --width-mm --thickness-mm --eps-r"
        )
    names = {
        "nu_w": "--nu-w",
        "nu_t": "--nu-t",
        "incompressible_sum": "--incompressible-sum",
        "exponent": "--exponent",
        "stack": "--stack",
    }
    # the model's parameters, and which of them it needs, from its parameter table
    table = {p.name: p for p in MODELS[model].parameters}
    params: dict[str, Any] = {}
    for key, flag in names.items():
        value = o[key]
        if value is None:
            if key in table and table[key].required:
                raise StretchcapError(f"model {model!r} needs {flag}")
            continue
        if key not in table:
            raise StretchcapError(f"{flag} is not a parameter of model {model!r}")
        if key == "stack":
            from stretchcap.laminate import Stack

            params[key] = Stack.from_toml(value)
        elif key == "incompressible_sum":
            params[key] = value
        else:
            params[key] = parse_coefficients(value, flag)
    if o["transition_mm"] is not None:
        if o["length_mm"] is None:
            raise StretchcapError("--transition-mm needs --length-mm (the gauge length)")
        params["length"] = o["length_mm"] * 1e-3
        params["transition_length"] = o["transition_mm"] * 1e-3
        if o["transition_factor"] is not None:
            params["transition_factor"] = o["transition_factor"]
    elif o["transition_factor"] is not None:
        raise StretchcapError("--transition-factor needs --transition-mm")
    return model, c0, params


_MODEL_OPTION_KEYS = (
    "model", "c0_pf", "length_mm", "width_mm", "thickness_mm", "eps_r", "fringe",
    "nu_w", "nu_t", "exponent", "stack", "incompressible_sum", "transition_mm",
    "transition_factor",
)  # fmt: skip


@cli.command()
@model_options
@click.option(
    "--strain",
    "strain_grid",
    default="0:1.5:0.1",
    show_default=True,
    help="START:STOP:STEP (fraction).",
)
@FORMAT
def predict(strain_grid: str, fmt: str, **o: Any) -> None:
    """Capacitance of a sensor against strain by one of the paper's models."""
    from stretchcap import capacitance

    model, c0, params = model_from_options(o)
    strain = parse_grid(strain_grid)
    c = capacitance.predict(strain, model, c0=c0, **params)
    gf = np.asarray(capacitance.gauge_factor(strain, c, c0))  # an array, as strain is
    at_zero = strain == 0
    if np.any(at_zero):  # the limit of (ΔC/C0)/ε at ε = 0 is the local slope
        gf[at_zero] = capacitance.local_gauge_factor(strain[at_zero], model, c0=c0, **params)
    emit(
        {"strain": strain, "capacitance_pf": c * 1e12, "gauge_factor": gf},
        fmt,
        {"model": model, "c0_pf": c0 * 1e12, "title": f"{model}: C0 = {c0 * 1e12:.4g} pF"},
    )


@cli.command()
@model_options
@click.option(
    "--capacitance-pf",
    "capacitance_pf",
    multiple=True,
    type=CAPACITANCE_PF,
    help="Reading(s) [pF]; more may follow.",
)
@click.option(
    "--model-file", type=click.Path(dir_okay=False), default=None, help="A calibrated model (JSON)."
)
@click.option(
    "--branch",
    type=click.Choice(["loading", "unloading", "auto"]),
    default=None,
    help="With --model-file: read by that branch's model; auto: each reading's branch from "
    "the direction of change across the readings [default: the file's model].",
)
@click.option(
    "--trial",
    type=within(0.0, 1e6),
    default=None,
    help="With --model-file: the readings' trial on the calibration's count (its trials "
    "1..K in file order, K+1 the next): the curve shifted by the trials' drift to it.",
)
@click.option(
    "--no-band",
    "no_band",
    is_flag=True,
    help="With --model-file: leave out the curve's confidence band (strain_lower/upper), "
    "which costs one inversion per draw and reading: any number of readings is read "
    f"(with the band, at most {paper.MAX_BAND_READINGS}).",
)
@click.argument("rest", nargs=-1)
@FORMAT
def strain(
    capacitance_pf: tuple[float, ...],
    model_file: str | None,
    branch: str | None,
    trial: float | None,
    no_band: bool,
    rest: tuple[str, ...],
    fmt: str,
    **o: Any,
) -> None:
    """Strain read from capacitance readings through a model (the inverse of predict).

    With --model-file: strain_lower/upper is the curve's 95 % confidence band,
    prediction_lower/upper one reading's 95 % prediction interval; with --trial, both at that
    trial (docs/model-file.md).
    """
    from stretchcap import capacitance

    values, files = list(capacitance_pf), []
    for item in rest:
        try:
            values.append(float(item))
        except ValueError:
            files.append(item)
    if model_file is not None:
        if len(files) > 1 or (files and values):
            raise StretchcapError("give readings either as values or as one READINGS.csv, not both")
        if not files and not values:
            raise StretchcapError("give readings: READINGS.csv or --capacitance-pf V [V ...]")
        if any(o[k] not in (None, False) for k in _MODEL_OPTION_KEYS):
            raise StretchcapError("--model-file carries the model: drop the model options")
        from stretchcap.calibration import strain_from_model_file

        columns, extra = strain_from_model_file(
            model_file,
            files[0] if files else None,
            values,
            branch=branch,
            trial=trial,
            band=not no_band,
        )
        emit(columns, fmt, extra)
        return
    if branch is not None:
        raise StretchcapError("--branch needs --model-file (a model file with branches)")
    if no_band:
        raise StretchcapError("--no-band needs --model-file (only a model file has a band)")
    if trial is not None:
        raise StretchcapError("--trial needs --model-file (a model calibrated on trials)")
    if files:
        raise StretchcapError(
            f"{files[0]!r} is not a capacitance in pF (a READINGS.csv needs --model-file)"
        )
    if not values:
        raise StretchcapError(
            "give --capacitance-pf V [V ...] or --model-file M.json [READINGS.csv]"
        )
    model, c0, params = model_from_options(o)
    c = np.array(values) * 1e-12
    eps = capacitance.strain_from_capacitance(c, model, errors="nan", c0=c0, **params)
    flags = np.where(np.isnan(eps), "out-of-range", "")
    emit(
        {"capacitance_pf": c * 1e12, "strain": eps, "flags": flags},
        fmt,
        {
            "model": model,
            "c0_pf": c0 * 1e12,
            "range": capacitance.invertible_range(model, **params),
        },
    )
