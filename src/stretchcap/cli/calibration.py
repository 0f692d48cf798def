"""``calibrate`` and ``export``: a calibrated model file from bench data, and its exports."""

from __future__ import annotations

import json
from typing import Any

import click

from stretchcap import paper
from stretchcap._output import write_text_atomic
from stretchcap.cli._common import (
    CAPACITANCE_PF,
    FORMAT,
    LENGTH_MM,
    SEED,
    cli,
    command_line,
    emit,
    refuse_overwrite,
)
from stretchcap.errors import StretchcapError


@cli.command("calibrate")
@click.argument("data", metavar="DATA.csv", type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--out", type=click.Path(dir_okay=False), default=None, help="Model file to write (JSON)."
)
@click.option(
    "--degree",
    type=click.IntRange(0, 10),
    default=1,
    show_default=True,
    help="Degree of the exponent n(ε).",
)
@click.option(
    "--length-mm",
    "length0_mm",
    type=LENGTH_MM,
    default=None,
    help="Rest length L0 [mm] for length data [default: the smallest length].",
)
@click.option(
    "--c0-pf", type=CAPACITANCE_PF, default=None, help="Capacitance at rest [pF] [default: fitted]."
)
@click.option("--design", default=None, help="Design name [default: DATA's file name].")
@click.option(
    "--bootstrap",
    "n_boot",
    type=click.IntRange(0, paper.MAX_BOOTSTRAP_DRAWS),
    default=paper.BOOTSTRAP_DRAWS,
    show_default=True,
    help="Bootstrap refits for the band (over trials when DATA has them).",
)
@click.option(
    "--seed", type=SEED, default=paper.SEED, show_default=True, help="Seed of the bootstrap."
)
@click.option(
    "--no-branches",
    is_flag=True,
    help="One model only, even when DATA holds both the loading and the unloading branch.",
)
@click.option(
    "--recalibrate-every",
    type=click.IntRange(1, paper.MAX_RECALIBRATE_EVERY),
    default=None,
    help="Declared recalibration interval [trials]: a reading without its trial number "
    "gets a prediction interval holding the drift over that many trials after the "
    "calibration's [default: none declared].",
)
@click.option(
    "--validate-trials",
    type=click.IntRange(1, paper.MAX_RECALIBRATE_EVERY),
    default=None,
    help="Hold out DATA's last K trials, calibrate on the others and report the held-out "
    "coverage of the 95 % prediction interval and the strain RMS, without and with a "
    "trial number (the model written is still fitted to every trial).",
)
@click.option("--force", is_flag=True, help="Overwrite an existing --out.")
@FORMAT
def calibrate_cmd(
    data: str,
    out: str | None,
    degree: int,
    length0_mm: float | None,
    c0_pf: float | None,
    design: str | None,
    n_boot: int,
    seed: int,
    no_branches: bool,
    recalibrate_every: int | None,
    validate_trials: int | None,
    force: bool,
    fmt: str,
) -> None:
    """Fit C = C0 (1+ε)^n(ε) (Eq 5) to capacitance against strain or length → a model file.

    DATA: CSV with strain (fraction) or length_mm, capacitance_pf, and optionally trial
    and direction (loading/unloading); or a StretchSense bench table. When DATA holds both
    branches (its direction column, StretchSense's IN/DE, or cycles found in each trial's
    record in file order), the model file also carries one model per branch
    (strain --branch); the top-level model is fitted to all readings.
    """
    from pathlib import Path

    from stretchcap.calibration import branch_labels, calibrate, read_calibration_data

    refuse_overwrite(out, force)
    if design is None:  # DATA's file name becomes the design: the same name check, said so
        from stretchcap.io._common import check_name

        try:
            design = check_name(Path(data).stem, "design")
        except StretchcapError as exc:
            raise StretchcapError(f"{exc} (from DATA's file name: give --design NAME)") from None
    readings = read_calibration_data(data, None if length0_mm is None else length0_mm * 1e-3)
    options: dict[str, Any] = {
        "degree": degree, "c0": None if c0_pf is None else c0_pf * 1e-12, "n_boot": n_boot,
        "seed": seed, "design": design, "recalibrate_every": recalibrate_every,
        "geometry": None if readings.length0 is None else {"length": readings.length0},
    }  # fmt: skip
    direction = None if no_branches else branch_labels(readings)
    check = None
    if validate_trials is not None:
        check = _held_out_check(readings, direction, validate_trials, options)
    model = calibrate(
        readings.strain,
        readings.capacitance,
        groups=readings.groups,
        inputs=[data],
        command=command_line(),
        direction=direction,
        **options,
    )
    if out is not None:
        model.to_json(out)
    curve = model.parameters["exponent"]
    if fmt == "json":
        validation = None if check is None else check.as_dict()
        click.echo(json.dumps({**model.to_dict(), "out": out, "validation": validation}))
        return
    lo, hi = model.strain_range
    emit(
        {
            "parameter": ["c0_pf", *(f"n{k}" for k in range(len(curve.coefficients)))],
            "value": [model.c0 * 1e12, *curve.coefficients],
            "stderr": [float("nan"), *(curve.stderr or ())],
        },
        fmt,
        {
            "title": f"{model.design}: n(ε) = Σ n_k ε^k, calibrated {100 * lo:.3g} to {100 * hi:.3g} % "
            f"strain, {len(model.draws or ())} bootstrap draws"
            + ("; with loading and unloading branches" if model.branches else "")
            + (f"; written to {out}" if out else "")
            + (f"; note: {note}" if (note := model.drift_note()) else "")
            + ("" if check is None else "; " + _check_line(check))
        },
    )


def _held_out_check(readings: Any, direction: Any, k: int, options: dict[str, Any]) -> Any:
    """The calibration on all but the last ``k`` trials, checked on those (--validate-trials)."""
    import numpy as np

    from stretchcap.calibration import calibrate
    from stretchcap.calibration.deployment import check_held_out, split_trials

    keep, cal, held = split_trials(readings.groups, k)
    model = calibrate(
        readings.strain[keep],
        readings.capacitance[keep],
        groups=np.asarray(readings.groups)[keep],
        direction=None if direction is None else np.asarray(direction)[keep],
        **options,
    )
    codes = {name: i + 1 for i, name in enumerate((*cal, *held))}
    number = np.array([codes[str(g)] for g in np.asarray(readings.groups)[~keep]], float)
    strain, c = readings.strain[~keep], readings.capacitance[~keep]
    return check_held_out(model, strain, c, number, (cal, held))


def _check_line(check: Any) -> str:
    """The held-out check in words (the title of calibrate's table)."""
    parts = []
    for key, words in (("without_trial", "without a trial number"), ("with_trial", "with it")):
        share, inside, n, lo, hi = check.coverage[key]
        parts.append(
            f"{words} {100 * share:.1f} % ({inside} of {n}; Clopper–Pearson 95 % "
            f"{100 * lo:.1f}–{100 * hi:.1f} %), strain RMS {check.rms[key]:.3g}"
        )
    every = check.recalibrate_every
    return (
        f"held out {check.held_out_trials[0]}…{check.held_out_trials[-1]} "
        f"({len(check.held_out_trials)} trials; calibrated on {len(check.calibration_trials)}, "
        + ("no --recalibrate-every declared" if every is None else f"recalibrate every {every}")
        + "): the 95 % prediction interval covers "
        + "; ".join(parts)
    )


@cli.command("export")
@click.argument("model_file", metavar="M.json", type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--format", "fmt", type=click.Choice(["c", "json", "csv"]), default="c", show_default=True
)
@click.option(
    "--out", type=click.Path(dir_okay=False), default=None, help="File to write [default: stdout]."
)
@click.option(
    "--points",
    type=click.IntRange(max=paper.MAX_GRID_POINTS),
    default=None,
    help="Table knots [default: enough for 1e-5 strain].",
)
@click.option("--name", default=None, help="Prefix of the C names [default: stretchcap_<design>].")
@click.option(
    "--branch",
    type=click.Choice(["loading", "unloading"]),
    default=None,
    help="Export that branch's model (the file must carry branches) [default: the file's model].",
)
@click.option("--force", is_flag=True, help="Overwrite an existing --out.")
def export_cmd(
    model_file: str,
    fmt: str,
    out: str | None,
    points: int | None,
    name: str | None,
    branch: str | None,
    force: bool,
) -> None:
    """Write a model file as a C header (lookup table + routine), normalised JSON, or the table as CSV."""
    from stretchcap import export
    from stretchcap.calibration import CalibratedModel

    refuse_overwrite(out, force)
    if fmt == "json" and points is not None:
        raise StretchcapError("--points applies to --format c or csv")
    if fmt != "c" and name is not None:
        raise StretchcapError("--name applies to --format c")
    model = CalibratedModel.from_json(model_file).for_branch(branch)
    if fmt == "c":
        text = export.export_c_header(model, n_points=points, name=name)
    elif fmt == "csv":
        text = export.export_csv(model, n_points=points)
    else:
        text = json.dumps(model.to_dict(), indent=2) + "\n"
    if out is None:
        click.echo(text, nl=False)
    else:
        write_text_atomic(out, text)
