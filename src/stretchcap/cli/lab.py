"""Lab and campaign commands: ``measure``, ``simulate``, ``analyze`` and ``demo``."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click
import numpy as np

from stretchcap import paper
from stretchcap._output import jsonable, write_text_atomic
from stretchcap.cli._common import (
    FORMAT,
    LENGTH_MM,
    PX_PER_MM,
    SEED,
    WORKERS,
    FiniteRange,
    check_workers,
    cli,
    emit,
    pct_cell,
    progress_bar,
    within,
)
from stretchcap.cli._settings import (
    gauge_window,
    settings_options,
    settings_overrides,
    window_help,
)
from stretchcap.errors import StretchcapError

if TYPE_CHECKING:  # concurrent.futures (and logging) off every command's start
    from concurrent.futures import Executor

# ---------------------------------------------------------------------------------------------
# demo


def echo_report(out: Path | None, *, report: bool = True) -> None:
    """The last line of ``analyze`` and ``demo``: where the report is (without one, where the
    results are)."""
    if out is None:  # analyze() always writes its folder: a result without one is a bug
        raise StretchcapError("the analysis returned no output folder")
    if report:
        click.echo(f"report: {out / 'report.html'}")
    else:
        click.echo(f"results: {out / 'results.json'} (--no-figures: no figures or report)")


@cli.command()
@click.option(
    "--out",
    type=click.Path(file_okay=False),
    default=None,
    help="Output folder [./stretchcap-demo].",
)
@click.option(
    "--seed", type=SEED, default=paper.SEED, show_default=True, help="Seed of the virtual campaign."
)
@click.option(
    "--workers",
    type=WORKERS,
    default=2,
    show_default=True,
    help="Processes for the samples.",
)
@click.option("--force", is_flag=True, help="Replace an existing output folder.")
def demo(out: str | None, seed: int, workers: int, force: bool) -> int:
    """Simulate the paper's campaign with the virtual lab, analyze it and print the summary."""
    import time

    from rich.console import Console

    from stretchcap._hashing import code_sha256
    from stretchcap.pipeline import truth_check

    console = Console()
    check_workers(workers)
    root = Path(out or "stretchcap-demo")
    if root.exists() and not force:
        raise StretchcapError(
            f"{root}: exists (an earlier demo): `stretchcap demo --force` replaces it, "
            "`stretchcap demo --out DIR` writes a fresh one"
        )
    t0 = time.perf_counter()
    campaign = root / "campaign"
    if campaign.exists():
        import shutil

        shutil.rmtree(campaign)
    root.mkdir(parents=True, exist_ok=True)
    _simulate(campaign, seed=seed)
    t1 = time.perf_counter()
    result = _analyze(campaign, root / "results", workers=workers, force=True)
    t2 = time.perf_counter()
    print_samples(result)
    print_design_summary(result, console)
    check = truth_check(result, campaign)
    console.print(
        f"standard design at {100 * check['strain']:.0f} %: empirical model "
        f"{pct_cell(check['empirical_error'])}, isotropic {pct_cell(check['isotropic_error'])} "
        "against the virtual lab's true capacitance (truth/ is read only for this check)"
    )
    console.print(f"simulated in {t1 - t0:.1f} s, analyzed in {t2 - t1:.1f} s")
    # which code made the run: the docs' gallery reuses it while that code is the same
    write_text_atomic(root / "code_sha256", code_sha256() + "\n")
    echo_report(result.out)
    return exit_code(result, allow_partial=False)


# ---------------------------------------------------------------------------------------------
# measure (imaging)


def _measure_scale(
    kind: str,
    frames: tuple[str, ...],
    px_per_mm: float | None,
    experiment: str | None,
    sample: str | None,
    allow_outside: bool = False,
) -> tuple[float, tuple[str, ...], dict[str, Any] | None]:
    """The scale [px/mm], the frames to measure and the manifest's ``[analysis]`` table:
    ``--px-per-mm`` and FRAME... (no table), or the calibration (and, without FRAME, the
    frames folder) of ``--sample`` in ``--experiment``, and its campaign's table."""
    if (px_per_mm is None) == (experiment is None):
        raise StretchcapError(
            "the scale: give either --px-per-mm F or --experiment EXPERIMENT.toml --sample ID"
            + (", not both" if px_per_mm is not None else "")
        )
    if (experiment is None) != (sample is None):
        raise StretchcapError("--experiment and --sample go together (whose calibration?)")
    if px_per_mm is not None:  # and so no --experiment
        if not frames:
            raise StretchcapError("no FRAME given (or --experiment ... --sample ID for its frames)")
        return px_per_mm, frames, None
    from stretchcap.io import read_manifest

    campaign, _ = read_manifest(experiment, allow_outside=allow_outside)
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
    return chosen.px_per_mm, frames or (str(chosen.frames),), campaign.analysis


@contextmanager
def gauging_workers(n: int) -> Iterator[Executor | None]:
    """``n`` gauging processes started now (None for 0), ended when the block ends."""
    if n < 1:
        yield None
        return
    from stretchcap._processes import start_workers, terminate

    pool = start_workers(n, "stretchcap.imaging.sequence:_worker_init")
    try:
        yield pool
    finally:
        terminate(pool)


@cli.command("measure")
@click.argument("kind", type=click.Choice(["width", "thickness"]))
@click.argument("frames", nargs=-1)
@click.option("--px-per-mm", type=PX_PER_MM, default=None, help="Camera scale [px/mm].")
@click.option(
    "--experiment",
    type=click.Path(),
    default=None,
    help="experiment.toml (or its folder): the scale from --sample's calibration.",
)
@click.option("--sample", default=None, help="Sample ID in --experiment (its frames by default).")
@click.option(
    "--allow-outside",
    is_flag=True,
    help="Accept manifest paths that lead outside the campaign folder.",
)
@click.option(
    "--roi-mm",
    type=LENGTH_MM,
    default=None,
    help="Length of the measuring window along the sample [mm]; with --experiment, the "
    "manifest's width_roi_mm or thickness_roi_mm, as analyze takes them."
    + window_help("width_roi_mm", "thickness_roi_mm"),
)
@click.option(
    "--roi-centre-mm",
    type=within(-paper.MAX_OPTION_LENGTH_MM, paper.MAX_OPTION_LENGTH_MM),
    default=None,
    help="Its centre from the frame's centre [mm], + towards the frame's bottom (vertical "
    "axis) or right; width only (the manifest's width_roi_centre_mm)."
    + window_help("width_roi_centre_mm"),
)
@click.option(
    "--axis", type=click.Choice(["vertical", "horizontal"]), default="vertical", show_default=True
)
@click.option("--out", type=click.Path(dir_okay=False), default=None, help="CSV file (stdout).")
@click.option(
    "--workers",
    type=WORKERS,
    default=2,
    show_default=True,
    help="Worker processes.",
)
def measure_cmd(
    kind: str,
    frames: tuple[str, ...],
    px_per_mm: float | None,
    experiment: str | None,
    sample: str | None,
    allow_outside: bool,
    roi_mm: float | None,
    roi_centre_mm: float | None,
    axis: str,
    out: str | None,
    workers: int,
) -> None:
    """Width or thickness [mm] of the sample in each FRAME (files or folders of PNG/TIFF).

    The scale comes from --px-per-mm, or from the manifest: --experiment EXPERIMENT.toml
    --sample ID takes that sample's px_per_mm and, when no FRAME is given, its frames,
    and gauges the window analyze gauges for it (the manifest's [analysis] table under
    --roi-mm and --roi-centre-mm).
    A folder stands for all its PNG/TIFF files in natural order (frame_2 before frame_10).
    Writes CSV: frame,KIND_mm,KIND_std_mm,rows_used,flags.
    """
    check_workers(workers)
    # the other workers start first: they import OpenCV and SciPy while this process does
    with gauging_workers(workers - 1 if kind == "width" else 0) as pool:
        from stretchcap.imaging import measure_frames

        px_per_mm, frames, analysis = _measure_scale(
            kind, frames, px_per_mm, experiment, sample, allow_outside
        )
        if not (np.isfinite(px_per_mm) and px_per_mm > 0):
            raise StretchcapError(f"--px-per-mm {px_per_mm}: must be a finite number > 0")
        roi_mm, roi_centre_mm = gauge_window(kind, roi_mm, roi_centre_mm, analysis)
        with progress_bar(f"measuring {kind}") as update:
            table = measure_frames(
                frames,
                kind=kind,
                px_per_mm=px_per_mm,
                roi_mm=roi_mm,
                axis=axis,
                workers=workers,
                roi_centre_mm=roi_centre_mm,
                progress=lambda done, total: update(done, total),
                pool=pool,
            )
        from stretchcap.imaging.sequence import check_readable

        check_readable(table, frames)  # every frame unreadable: exit 2, nothing written
    text = table.to_csv(index=False, float_format="%.6g", lineterminator="\n")
    if out is None:
        click.echo(text, nl=False)
        return
    write_text_atomic(out, text)


# ---------------------------------------------------------------------------------------------
# simulate (virtual lab)


def _analyze(experiment: Any, out: Path, *, figures: bool = True, **options: Any) -> Any:
    """The pipeline with a progress bar fed by its per-sample events: with the report's
    figures and page (:func:`stretchcap.report.analyze`), or without (``figures=False``:
    :func:`stretchcap.pipeline.analyze`, its numbers the same)."""
    from stretchcap.pipeline import analyze as numbers_only
    from stretchcap.report import analyze as with_report

    analyze: Callable[..., Any] = with_report if figures else numbers_only
    with progress_bar("analyzing") as update:
        return analyze(
            experiment,
            out,
            progress=lambda e: update(e.done, e.total, f"analyzed {e.sample_id}"),
            **options,
        )


def _free_edge_stacks(values: tuple[str, ...]) -> dict[str, str] | None:
    """``--free-edge-correction`` values as design name (``"*"``: every design) → STACK.toml;
    ``NAME=FILE`` where the text before the first ``=`` is no path."""
    from stretchcap.pipeline.free_edge import ALL_DESIGNS

    out: dict[str, str] = {}
    for value in values:
        name, sep, path = value.partition("=")
        if not sep or "/" in name or os.sep in name:
            name, path = ALL_DESIGNS, value
        if not name or not path:
            raise StretchcapError(f"--free-edge-correction {value!r}: expected [DESIGN=]STACK.toml")
        if name in out:
            raise StretchcapError(f"--free-edge-correction: {name!r} given twice")
        out[name] = path
    return out or None


def _free_edge_mesh(value: str | None) -> dict[str, int] | None:
    """``--free-edge-mesh NW,NL`` as the finest mesh (the pipeline checks its counts)."""
    if value is None:
        return None
    parts = [p.strip() for p in value.split(",")]
    if len(parts) != 2 or not all(p.isascii() and p.isdigit() and len(p) <= 9 for p in parts):
        shown = value if len(value) <= 40 else value[:39] + "…"  # the cause stays in view
        raise StretchcapError(
            f"--free-edge-mesh {shown!r}: expected NW,NL (two whole numbers: cells across "
            "the half width and through each layer)"
        )
    return {"n_width": int(parts[0]), "n_layer": int(parts[1])}


def _simulate(out: Any, **options: Any) -> Path:
    """The virtual lab with a progress bar fed by its per-sample events."""
    from stretchcap.virtual_lab import simulate_campaign

    with progress_bar("simulating") as update:
        return simulate_campaign(
            out, progress=lambda e: update(e.done, e.total, f"simulated {e.sample_id}"), **options
        )


@cli.command("simulate")
@click.argument("out", type=click.Path(file_okay=False))
@click.option(
    "--design",
    "designs",
    multiple=True,
    metavar="NAME",
    help="A design of the paper, or of --from (repeatable); all of them when omitted.",
)
@click.option(
    "--from",
    "designs_from",
    type=click.Path(exists=True),
    default=None,
    help="experiment.toml whose [designs.NAME] tables to simulate (samples not needed).",
)
@click.option(
    "--samples",
    type=click.IntRange(1, paper.MAX_SIMULATED_SAMPLES),
    default=None,
    help="Samples per design [default: the paper's 6, 4 for prediction-only designs].",
)
@click.option(
    "--seed", type=SEED, default=paper.SEED, show_default=True, help="Seed of every random draw."
)
@click.option(
    "--frame-scale",
    type=within(*paper.FRAME_SCALE_RANGE),
    default=1.0,
    show_default=True,
    help="Scale of the frames' size and resolution.",
)
@click.option(
    "--workers",
    type=WORKERS,
    default=None,
    help="Worker processes [default: one per CPU].",
)
@click.option(
    "--profile",
    type=click.Choice(["single", "cyclic"]),
    default="single",
    show_default=True,
    help="The paper's single pull, or load–unload cycles.",
)
@click.option(
    "--cycles",
    "n_cycles",
    type=click.IntRange(1, 1000),
    default=paper.CYCLIC_CYCLES,
    show_default=True,
    help="Cycles at each speed (--profile cyclic).",
)
@click.option(
    "--dwell-s",
    type=within(0.0, 3600.0),
    default=paper.CYCLIC_DWELL,
    show_default=True,
    help="Hold at each turning point [s] (--profile cyclic).",
)
@click.option(
    "--physics",
    type=click.Choice(["lumped", "fe"]),
    default="lumped",
    show_default=True,
    help="The fast lumped lab, or the physical lab: each design solved by finite elements "
    "(extra fem), its solve in truth/physics.json.",
)
@click.option(
    "--stack",
    "fe_stack",
    type=click.Choice(["paper-rise", "laminate-standard"]),
    default="paper-rise",
    show_default=True,
    help="--physics fe: the stack (paper-rise: electrodes of α = 8, ν_w rises as the paper's; "
    "laminate-standard: laminate's standard stack, ν_w falls).",
)
@click.option(
    "--fe-cache",
    type=click.Path(file_okay=False),
    default=None,
    help="--physics fe: folder of the memoised solves [default: the user's cache folder, "
    "$STRETCHCAP_CACHE_DIR/fe-lab or ~/.cache/stretchcap/fe-lab].",
)
@FORMAT
def simulate_cmd(
    out: str,
    designs: tuple[str, ...],
    designs_from: str | None,
    samples: int | None,
    seed: int,
    frame_scale: float,
    workers: int | None,
    profile: str,
    n_cycles: int,
    dwell_s: float,
    physics: str,
    fe_stack: str,
    fe_cache: str | None,
    fmt: str,
) -> None:
    """Write a virtual campaign to OUT: experiment.toml, lab files per sample, and truth/."""
    from stretchcap.virtual_lab import CyclicProfile

    check_workers(workers)
    fe: dict[str, Any] = {"stack": fe_stack}
    if fe_cache is not None:
        fe["cache_dir"] = fe_cache
    path = _simulate(
        out,
        designs=designs or None,
        samples=samples,
        seed=seed,
        frame_scale=frame_scale,
        workers=workers,
        profile=None if profile == "single" else CyclicProfile(cycles=n_cycles, dwell_s=dwell_s),
        designs_from=designs_from,
        physics=physics,
        fe=fe if physics == "fe" else None,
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
    title = f"virtual campaign in {path}"
    extra: dict[str, Any] = {"out": str(path), "seed": seed}
    if designs_from is not None:  # say where each design's true ratios came from
        extra["ratios"] = {n: d["ratios"] for n, d in truth["designs"].items()}
        title += " (true ratios: " + "; ".join(f"{n}: {o}" for n, o in extra["ratios"].items())
        title += ")"
    emit(columns, fmt, {"title": title, **extra})


# ---------------------------------------------------------------------------------------------
# analyze


def print_design_summary(result: Any, console: Any = None) -> None:
    """The per-design summary of an analysis: n, ν fits, gauge factor, model errors at max."""
    from rich.console import Console
    from rich.table import Table

    from stretchcap.report.table import iter_design_table

    console = console or Console()
    rows = list(iter_design_table(result))
    table = Table("design", "n", "ν_w (Hencky)", "ν_t (Hencky)", "ν from", "gauge factor", "max ε %",
                  title="Per design")  # fmt: skip
    for r in rows:
        table.add_row(r["design"], r.get("n_text", str(r["n"])), r["nu_w"], r["nu_t"], r["source"],
                      f"{r['gauge_factor']:.3f}", f"{100 * r['max_strain']:.0f}")  # fmt: skip
    console.print(table)
    for r in rows:  # what the report's badges say, here too
        if r["warning"]:
            console.print(f"{r['design']}: {r['warning']}", markup=False)
        if "band-from-one-sample" in r["flags"]:
            ones = [k.replace("nu_", "ν_") for k, n in r["n_by_direction"].items() if n == 1]
            console.print(
                f"{r['design']}: band-from-one-sample: {' and '.join(ones)} from 1 sample "
                "(its scatter is in no band): no band here is a 95 % band",
                markup=False,
            )
    errs = Table("design", "model", "C error at max", "strain read at max",
                 title="Each model against the measured capacitance's fit")  # fmt: skip
    for r in rows:
        for name, e in r["models"].items():
            errs.add_row(r["design"], name, pct_cell(e["capacitance_error_at_max"]),
                         pct_cell(e["strain_error_at_max"]))  # fmt: skip
    console.print(errs)


def print_samples(result: Any) -> None:
    """On stderr, before the summary: every excluded sample with its reason, then every
    sample's notes (failed plausibility checks marked ``suspect``)."""
    samples = result.results.get("samples") or {}
    for note in result.results.get("run_notes") or []:
        click.echo(f"note: {note}", err=True)
    for sid, entry in samples.items():
        if entry.get("excluded") is not None:
            click.echo(f"excluded {sid}: {entry['excluded']}", err=True)
    for sid, entry in samples.items():
        if entry.get("excluded") is not None:
            continue
        suspect = set(entry.get("suspect") or [])
        for note in entry.get("notes") or []:
            kind = "suspect" if note in suspect else "note"
            click.echo(f"{kind} {sid}: {note}", err=True)


def exit_code(result: Any, allow_partial: bool) -> int:
    """The exit-code matrix (``docs/exit-codes.md``): 2 when a sample was excluded and
    ``--allow-partial`` was not given (one line naming them), else 0."""
    samples = result.results.get("samples") or {}
    excluded = [sid for sid, e in samples.items() if e.get("excluded") is not None]
    if excluded and not allow_partial:
        click.echo(
            f"stretchcap: error: {len(excluded)} sample(s) excluded ({', '.join(excluded)}; "
            f"reasons above); results written to {result.out}; --allow-partial accepts them",
            err=True,
        )
        return 2
    return 0


@cli.command()
@click.argument("experiment", metavar="EXPERIMENT", type=click.Path())
@click.option(
    "--out",
    type=click.Path(file_okay=False),
    default=None,
    help="Output folder [EXPERIMENT/results].",
)
@click.option(
    "--workers",
    type=WORKERS,
    default=1,
    show_default=True,
    help="Processes for the samples.",
)
@click.option("--scheduler", default=None, help="Dask scheduler address (extra stretchcap[dask]).")
@click.option(
    "--wait-workers",
    type=FiniteRange(0.0, 3600.0),
    default=0.0,
    metavar="S",
    help="With --scheduler: seconds to wait for a first worker [0].",
)
@click.option("--force", is_flag=True, help="Replace an existing output folder.")
@click.option(
    "--strict", is_flag=True, help="Exclude every sample that fails a plausibility check."
)
@click.option(
    "--allow-partial",
    is_flag=True,
    help="Exit 0 when samples were excluded (they are listed first).",
)
@click.option(
    "--allow-outside",
    is_flag=True,
    help="Accept manifest paths that lead outside the campaign folder.",
)
@click.option(
    "--no-titles",
    is_flag=True,
    help="Draw the report's figures without titles (for a paper; the captions say it).",
)
@click.option(
    "--sample-figures",
    "sample_figures",
    type=click.Choice(["flagged", "all", "none"]),
    default="flagged",
    show_default=True,
    help="Whose per-sample QC figures (clock sync, frames, RC, nu) to draw: the flagged "
    "samples' (excluded, a failed plausibility check or a note of the analysis), every "
    "sample's, or none; a sample page without them says so. A rerun with --force draws "
    "those missing from the earlier run when asked for.",
)
@click.option(
    "--no-figures",
    is_flag=True,
    help="Write the numbers only: results.json, the tables and the models, without figures/ "
    "and report.html (a scripted run; most of a small campaign's time is its figures).",
)
@click.option(
    "--free-edge-correction",
    "free_edge",
    multiple=True,
    metavar="[DESIGN=]STACK.toml",
    help="Correct the side views' nu_t for the free edge, solving each design's section of "
    "this layer stack by finite elements (extra fem; docs/physical-truth.md). DESIGN= for "
    "one design (repeatable); without it, every design.",
)
@click.option(
    "--free-edge-mesh",
    "free_edge_mesh",
    default=None,
    metavar="NW,NL",
    help="The finest of the free-edge correction's three meshes: cells across the half width "
    "and through each layer, multiples of 4 (the others halve it twice) [the correction's "
    "own, stretchcap.fem.FREE_EDGE_MESH].",
)
@settings_options
@FORMAT
def analyze(
    experiment: str,
    out: str | None,
    workers: int,
    scheduler: str | None,
    wait_workers: float,
    force: bool,
    strict: bool,
    allow_partial: bool,
    allow_outside: bool,
    no_titles: bool,
    sample_figures: str,
    no_figures: bool,
    free_edge: tuple[str, ...],
    free_edge_mesh: str | None,
    fmt: str,
    **settings: Any,
) -> int:
    """Analyze a campaign folder: ratios, model comparison, predictions, report, models.

    The settings options override the manifest's [analysis] table, which overrides the
    defaults (docs/manifest.md); results.json's "settings" holds what applied.

    Exit codes (docs/exit-codes.md): 0 done (plausibility notes shown); 2 a sample was
    excluded (every reason listed; the results are still written), unless --allow-partial;
    --strict excludes the samples that fail a plausibility check.
    """
    check_workers(workers)
    if wait_workers and scheduler is None:  # the wait is a cluster's: say so, don't ignore it
        raise StretchcapError(f"--wait-workers {wait_workers:g}: needs --scheduler ADDRESS")
    drawing = _figure_options(no_figures, no_titles, sample_figures)
    overrides = settings_overrides(settings)
    root = Path(experiment)
    out_dir = Path(out) if out else (root if root.is_dir() else root.parent) / "results"
    result = _analyze(
        experiment,
        out_dir,
        workers=workers,
        scheduler=scheduler,
        wait_workers=wait_workers,
        force=force,
        strict=strict,
        allow_outside=allow_outside,
        settings=overrides,
        free_edge=_free_edge_stacks(free_edge),
        free_edge_mesh=_free_edge_mesh(free_edge_mesh),
        **drawing,
    )
    print_samples(result)
    if fmt == "json":
        click.echo(json.dumps(jsonable({**result.results, "out": str(result.out)})))
    else:
        print_design_summary(result)
        echo_report(result.out, report=not no_figures)
    return exit_code(result, allow_partial)


def _figure_options(no_figures: bool, no_titles: bool, sample_figures: str) -> dict[str, Any]:
    """``_analyze``'s drawing options; ``--no-figures`` refuses the options that choose how
    figures are drawn, when given."""
    if not no_figures:
        return {"titles": not no_titles, "sample_figures": sample_figures}
    source = click.get_current_context().get_parameter_source("sample_figures")
    if no_titles or source is not click.core.ParameterSource.DEFAULT:
        given = "--no-titles" if no_titles else f"--sample-figures {sample_figures}"
        raise StretchcapError(f"--no-figures: draws no figures, so {given} has no effect")
    return {"figures": False}
