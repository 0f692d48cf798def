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
from stretchcap._output import jsonable, write_text_atomic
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
    grid = np.round(start + step * np.arange(n), 12)  # 0.1 * 3 is 0.3, not 0.30000000000000004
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
        obj = {k: jsonable(v) for k, v in (extra or {}).items() if k != "title"}
        obj.update({k: jsonable(v) for k, v in columns.items()})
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


FORMAT = click.option(
    "--format",
    "fmt",
    type=click.Choice(["table", "json", "csv"]),
    default="table",
    show_default=True,
)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="stretchcap")
def cli() -> None:
    """stretchcap: Poisson's ratios and capacitance models of stretchable capacitive sensors."""


# ---------------------------------------------------------------------------------------------
# predict and strain (capacitance models)


def model_options(func: Any) -> Any:
    """The model options shared by ``predict`` and ``strain`` (DESIGN.md)."""
    opts = [
        click.option(
            "--model", "model", default=None, help="Model name (see `stretchcap predict --help`)."
        ),
        click.option("--c0-pf", type=float, default=None, help="Capacitance at rest [pF]."),
        click.option("--length-mm", type=float, default=None, help="Gauge length [mm]."),
        click.option("--width-mm", type=float, default=None, help="Electrode width [mm]."),
        click.option("--thickness-mm", type=float, default=None, help="Dielectric thickness [mm]."),
        click.option("--eps-r", type=float, default=None, help="Relative permittivity [-]."),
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
            "--incompressible-sum", type=float, default=None, help="K = ν_w + ν_t (default 0.94)."
        ),
        click.option(
            "--transition-mm", type=float, default=None, help="Transition length at each end [mm]."
        ),
        click.option(
            "--transition-factor",
            type=float,
            default=None,
            help="Transition strain / gauge strain (0.5).",
        ),
    ]
    for opt in reversed(opts):
        func = opt(func)
    return func


def model_from_options(o: dict[str, Any]) -> tuple[str, float, dict[str, Any]]:
    """(model name, C0 [F], model parameters in SI) from the shared model options."""
    from stretchcap.capacitance import MODELS
    from stretchcap.geometry import SensorGeometry, palmer_fringe_factor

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
    gf = capacitance.gauge_factor(strain, c, c0)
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
    type=float,
    help="Reading(s) [pF]; more may follow.",
)
@click.option(
    "--model-file", type=click.Path(dir_okay=False), default=None, help="A calibrated model (JSON)."
)
@click.argument("rest", nargs=-1)
@FORMAT
def strain(
    capacitance_pf: tuple[float, ...],
    model_file: str | None,
    rest: tuple[str, ...],
    fmt: str,
    **o: Any,
) -> None:
    """Strain read from capacitance readings through a model (the inverse of predict)."""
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
        if any(o[k] not in (None, False) for k in _MODEL_OPTION_KEYS):
            raise StretchcapError("--model-file carries the model: drop the model options")
        from stretchcap.export import strain_from_model_file

        columns, extra = strain_from_model_file(model_file, files[0] if files else None, values)
        emit(columns, fmt, extra)
        return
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


# ---------------------------------------------------------------------------------------------
# demo


@cli.command()
@click.option(
    "--out",
    type=click.Path(file_okay=False),
    default=None,
    help="Output folder [./stretchcap-demo].",
)
@click.option(
    "--seed", type=int, default=0, show_default=True, help="Seed of the virtual campaign."
)
@click.option(
    "--workers", type=int, default=2, show_default=True, help="Processes for the samples."
)
@click.option("--force", is_flag=True, help="Replace an existing output folder.")
def demo(out: str | None, seed: int, workers: int, force: bool) -> None:
    """Simulate the paper's campaign with the virtual lab, analyze it and print the summary."""
    import time
    from pathlib import Path

    from rich.console import Console

    from stretchcap.analysis import analyze as run_analysis
    from stretchcap.analysis import truth_check
    from stretchcap.simulate import simulate_campaign

    console = Console()
    root = Path(out or "stretchcap-demo")
    if root.exists() and not force:
        raise StretchcapError(f"{root}: exists; use --force to replace it")
    t0 = time.perf_counter()
    campaign = root / "campaign"
    if campaign.exists():
        import shutil

        shutil.rmtree(campaign)
    root.mkdir(parents=True, exist_ok=True)
    simulate_campaign(campaign, seed=seed, progress=sys.stderr.isatty())
    t1 = time.perf_counter()
    result = run_analysis(campaign, root / "results", workers=workers, force=True,
                          progress=sys.stderr.isatty())  # fmt: skip
    t2 = time.perf_counter()
    print_design_summary(result, console)
    check = truth_check(result, campaign)
    console.print(
        f"standard design at {100 * check['strain']:.0f} %: empirical model "
        f"{_pct_cell(check['empirical_error'])}, isotropic {_pct_cell(check['isotropic_error'])} "
        "against the virtual lab's true capacitance (truth/ is read only for this check)"
    )
    console.print(f"simulated in {t1 - t0:.1f} s, analyzed in {t2 - t1:.1f} s")
    click.echo(f"report: {result.out / 'report.html'}")


# ---------------------------------------------------------------------------------------------
# measure (imaging)


def _measure_scale(
    kind: str,
    frames: tuple[str, ...],
    px_per_mm: float | None,
    experiment: str | None,
    sample: str | None,
) -> tuple[float, tuple[str, ...]]:
    """The scale [px/mm] and the frames to measure: ``--px-per-mm`` and FRAME..., or the
    calibration (and, without FRAME, the frames folder) of ``--sample`` in ``--experiment``."""
    if (px_per_mm is None) == (experiment is None):
        raise StretchcapError(
            "the scale: give either --px-per-mm F or --experiment EXPERIMENT.toml --sample ID"
            + (", not both" if px_per_mm is not None else "")
        )
    if (experiment is None) != (sample is None):
        raise StretchcapError("--experiment and --sample go together (whose calibration?)")
    if experiment is None:
        if not frames:
            raise StretchcapError("no FRAME given (or --experiment ... --sample ID for its frames)")
        return px_per_mm, frames
    from stretchcap.io import read_manifest

    campaign, _ = read_manifest(experiment)
    found = {s.id: s for s in campaign.samples}
    if sample not in found:
        raise StretchcapError(
            f"--sample {sample!r}: not in {campaign.root / 'experiment.toml'}"
            f" (samples: {', '.join(found) or 'none'})"
        )
    chosen = found[sample]
    if chosen.view is not None and chosen.view != kind:
        raise StretchcapError(
            f"--sample {sample}: its frames are a {chosen.view} view, not {kind}"
            f" (stretchcap measure {chosen.view})"
        )
    if chosen.px_per_mm is None:
        raise StretchcapError(f"--sample {sample}: the manifest gives no px_per_mm ([camera])")
    if not frames and chosen.frames is None:
        raise StretchcapError(f"--sample {sample}: no FRAME given and the manifest names none")
    return chosen.px_per_mm, frames or (str(chosen.frames),)


@cli.command("measure")
@click.argument("kind", type=click.Choice(["width", "thickness"]))
@click.argument("frames", nargs=-1)
@click.option("--px-per-mm", type=float, default=None, help="Camera scale [px/mm].")
@click.option(
    "--experiment",
    type=click.Path(),
    default=None,
    help="experiment.toml (or its folder): the scale from --sample's calibration.",
)
@click.option("--sample", default=None, help="Sample ID in --experiment (its frames by default).")
@click.option("--roi-mm", type=float, default=40.0, show_default=True, help="Region length [mm].")
@click.option(
    "--axis", type=click.Choice(["vertical", "horizontal"]), default="vertical", show_default=True
)
@click.option("--out", type=click.Path(dir_okay=False), default=None, help="CSV file (stdout).")
@click.option("--workers", type=int, default=2, show_default=True, help="Worker processes.")
def measure_cmd(
    kind: str,
    frames: tuple[str, ...],
    px_per_mm: float | None,
    experiment: str | None,
    sample: str | None,
    roi_mm: float,
    axis: str,
    out: str | None,
    workers: int,
) -> None:
    """Width or thickness [mm] of the sample in each FRAME (files or folders of PNG/TIFF).

    The scale comes from --px-per-mm, or from the manifest: --experiment EXPERIMENT.toml
    --sample ID takes that sample's px_per_mm and, when no FRAME is given, its frames.
    A folder stands for all its PNG/TIFF files in natural order (frame_2 before frame_10).
    Writes CSV: frame,KIND_mm,KIND_std_mm,rows_used,flags.
    """

    from stretchcap.imaging import measure_frames

    px_per_mm, frames = _measure_scale(kind, frames, px_per_mm, experiment, sample)
    for name, value in (("--px-per-mm", px_per_mm), ("--roi-mm", roi_mm)):
        if not (np.isfinite(value) and value > 0):
            raise StretchcapError(f"{name} {value}: must be a finite number > 0")
    if workers < 1:
        raise StretchcapError(f"--workers {workers}: must be >= 1")
    table = measure_frames(
        frames,
        kind=kind,
        px_per_mm=px_per_mm,
        roi_mm=roi_mm,
        axis=axis,
        workers=workers,
        progress=sys.stderr.isatty(),
    )
    text = table.to_csv(index=False, float_format="%.6g", lineterminator="\n")
    if out is None:
        click.echo(text, nl=False)
        return
    write_text_atomic(out, text)


# ---------------------------------------------------------------------------------------------
# simulate (virtual lab)


@cli.command("simulate")
@click.argument("out", type=click.Path(file_okay=False))
@click.option(
    "--design",
    "designs",
    multiple=True,
    metavar="NAME",
    help="A design of the paper (repeatable); all six when omitted.",
)
@click.option(
    "--samples",
    type=int,
    default=None,
    help="Samples per design [default: the paper's 6, 4 for prediction-only designs].",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of every random draw.")
@click.option(
    "--frame-scale",
    type=float,
    default=1.0,
    show_default=True,
    help="Scale of the frames' size and resolution.",
)
@click.option("--workers", type=int, default=None, help="Worker processes [default: one per CPU].")
@FORMAT
def simulate_cmd(
    out: str,
    designs: tuple[str, ...],
    samples: int | None,
    seed: int,
    frame_scale: float,
    workers: int | None,
    fmt: str,
) -> None:
    """Write a virtual campaign to OUT: experiment.toml, lab files per sample, and truth/."""
    from stretchcap.simulate import simulate_campaign

    path = simulate_campaign(
        out,
        designs=designs or None,
        samples=samples,
        seed=seed,
        frame_scale=frame_scale,
        workers=workers,
    )
    truth = json.loads((path / "truth" / "campaign.json").read_text(encoding="utf-8"))
    rows = truth["samples"].values()
    columns = {
        "sample": list(truth["samples"]),
        "design": [r["design"] for r in rows],
        "view": [r["view"] or "" for r in rows],
        "l0_mm": [round(r["l0_mm"], 2) for r in rows],
        "c0_pf": [round(r["c0_pf"], 3) for r in rows],
    }
    extra = {"title": f"virtual campaign in {path}", "out": str(path), "seed": seed}
    emit(columns, fmt, extra)


# ---------------------------------------------------------------------------------------------
# analyze


def print_design_summary(result: Any, console: Any = None) -> None:
    """The per-design summary of an analysis: n, ν fits, gauge factor, model errors at max."""
    from rich.console import Console
    from rich.table import Table

    from stretchcap.analysis import iter_design_table

    console = console or Console()
    rows = list(iter_design_table(result))
    table = Table("design", "n", "ν_w (Hencky)", "ν_t (Hencky)", "ν from", "gauge factor", "max ε %",
                  title="Per design")  # fmt: skip
    for r in rows:
        table.add_row(r["design"], str(r["n"]), r["nu_w"], r["nu_t"], r["source"],
                      f"{r['gauge_factor']:.3f}", f"{100 * r['max_strain']:.0f}")  # fmt: skip
    console.print(table)
    errs = Table("design", "model", "C error at max", "strain read at max",
                 title="Each model against the measured capacitance's fit")  # fmt: skip
    for r in rows:
        for name, e in r["models"].items():
            errs.add_row(r["design"], name, _pct_cell(e["capacitance_error_at_max"]),
                         _pct_cell(e["strain_error_at_max"]))  # fmt: skip
    console.print(errs)


def _pct_cell(v: Any) -> str:
    return "n/a" if v is None or not np.isfinite(v) else f"{100 * v:+.1f} %"


@cli.command()
@click.argument("experiment", metavar="EXPERIMENT", type=click.Path())
@click.option(
    "--out",
    type=click.Path(file_okay=False),
    default=None,
    help="Output folder [EXPERIMENT/results].",
)
@click.option(
    "--workers", type=int, default=1, show_default=True, help="Processes for the samples."
)
@click.option("--scheduler", default=None, help="Dask scheduler address (extra stretchcap[dask]).")
@click.option("--force", is_flag=True, help="Replace an existing output folder.")
@FORMAT
def analyze(
    experiment: str, out: str | None, workers: int, scheduler: str | None, force: bool, fmt: str
) -> None:
    """Analyze a campaign folder: ratios, model comparison, predictions, report, models."""
    from pathlib import Path

    from stretchcap.analysis import analyze as run_analysis

    root = Path(experiment)
    out_dir = Path(out) if out else (root if root.is_dir() else root.parent) / "results"
    result = run_analysis(
        experiment, out_dir, workers=workers, scheduler=scheduler, force=force,
        progress=sys.stderr.isatty(),
    )  # fmt: skip
    if fmt == "json":
        click.echo(json.dumps(jsonable({**result.results, "out": str(result.out)})))
        return
    print_design_summary(result)
    for sid, why in result.results["excluded_samples"].items():
        click.echo(f"left out {sid}: {why}", err=True)
    click.echo(f"report: {result.out / 'report.html'}")


# ---------------------------------------------------------------------------------------------
# calibrate and export


def _command_line() -> str:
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


def _refuse_overwrite(out: str | None, force: bool) -> None:
    import os

    if out is not None and os.path.exists(out) and not force:
        raise StretchcapError(f"{out} exists: give --force to overwrite it")


@cli.command("calibrate")
@click.argument("data", metavar="DATA.csv", type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--out", type=click.Path(dir_okay=False), default=None, help="Model file to write (JSON)."
)
@click.option(
    "--degree", type=int, default=1, show_default=True, help="Degree of the exponent n(ε)."
)
@click.option(
    "--length-mm",
    "length0_mm",
    type=float,
    default=None,
    help="Rest length L0 [mm] for length data [default: the smallest length].",
)
@click.option(
    "--c0-pf", type=float, default=None, help="Capacitance at rest [pF] [default: fitted]."
)
@click.option("--design", default=None, help="Design name [default: DATA's file name].")
@click.option(
    "--bootstrap",
    "n_boot",
    type=int,
    default=200,
    show_default=True,
    help="Bootstrap refits for the band (over trials when DATA has them).",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the bootstrap.")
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
    force: bool,
    fmt: str,
) -> None:
    """Fit C = C0 (1+ε)^n(ε) (Eq 5) to capacitance against strain or length → a model file.

    DATA: CSV with strain (fraction) or length_mm, capacitance_pf, and optionally trial;
    or a StretchSense bench table.
    """
    from pathlib import Path

    from stretchcap.export import calibrate, read_calibration_data

    _refuse_overwrite(out, force)
    readings = read_calibration_data(data, None if length0_mm is None else length0_mm * 1e-3)
    model = calibrate(
        readings.strain,
        readings.capacitance,
        degree=degree,
        c0=None if c0_pf is None else c0_pf * 1e-12,
        groups=readings.groups,
        n_boot=n_boot,
        seed=seed,
        design=design or Path(data).stem,
        geometry=None if readings.length0 is None else {"length": readings.length0},
        inputs=[data],
        command=_command_line(),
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
            + (f"; written to {out}" if out else "")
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
    "--points", type=int, default=None, help="Table knots [default: enough for 1e-5 strain]."
)
@click.option("--name", default=None, help="Prefix of the C names [default: stretchcap_<design>].")
@click.option("--force", is_flag=True, help="Overwrite an existing --out.")
def export_cmd(
    model_file: str, fmt: str, out: str | None, points: int | None, name: str | None, force: bool
) -> None:
    """Write a model file as a C header (lookup table + routine), normalised JSON, or the table as CSV."""
    from stretchcap import export

    _refuse_overwrite(out, force)
    if fmt == "json" and points is not None:
        raise StretchcapError("--points applies to --format c or csv")
    if fmt != "c" and name is not None:
        raise StretchcapError("--name applies to --format c")
    model = export.CalibratedModel.from_json(model_file)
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


# ---------------------------------------------------------------------------------------------
# fit-material and laminate (mechanics)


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
