"""``calibrate`` and ``export``: a calibrated model file from bench data, and its exports."""

from __future__ import annotations

import json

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
    model = calibrate(
        readings.strain,
        readings.capacitance,
        degree=degree,
        c0=None if c0_pf is None else c0_pf * 1e-12,
        groups=readings.groups,
        n_boot=n_boot,
        seed=seed,
        design=design,
        geometry=None if readings.length0 is None else {"length": readings.length0},
        inputs=[data],
        command=command_line(),
        direction=None if no_branches else branch_labels(readings),
    )
    if out is not None:
        model.to_json(out)
    curve = model.parameters["exponent"]
    if fmt == "json":
        click.echo(json.dumps({**model.to_dict(), "out": out}))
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
        },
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
