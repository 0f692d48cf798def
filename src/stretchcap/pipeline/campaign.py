"""From a campaign folder to the paper's results: :func:`analyze`, the entry of the pipeline.

:func:`analyze` runs the pipeline of DESIGN.md on a campaign described by
``experiment.toml`` (see ``docs/manifest.md``): every sample (:mod:`.sample`, run by
:mod:`.runner` in a process pool or on a Dask cluster, cached by its inputs' hashes), then
every design (:mod:`.design`): the measured designs first, then the prediction-only designs
from the reference design (:class:`~stretchcap.pipeline.design.Reference`: the standard
design where its ratios were measured, else the first measured one), and writes the result
(:mod:`.outputs`).

:func:`truth_check` compares a design's predictions with a virtual campaign's truth.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import Executor
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from stretchcap import __version__, laminate
from stretchcap.errors import StretchcapError
from stretchcap.io import read_manifest
from stretchcap.pipeline.check import shared_files
from stretchcap.pipeline.cluster import ClusterChecks
from stretchcap.pipeline.design import Reference, predict_within_domain, summarize_design
from stretchcap.pipeline.free_edge import FreeEdgePlan, apply_free_edge, free_edge_plan
from stretchcap.pipeline.outputs import (
    FigureWriter,
    SampleDrawing,
    atomic_folder,
    recover_leftovers,
    write_outputs,
)
from stretchcap.pipeline.physics_truth import physics_truth
from stretchcap.pipeline.prediction import prediction_check
from stretchcap.pipeline.results import (
    EMPIRICAL,
    ISOTROPIC,
    SCHEMA_VERSION,
    STANDARD,
    VIEW_DIRECTION,
    AnalysisSettings,
    CampaignResult,
    DesignRole,
    DesignSummary,
    SampleResult,
)
from stretchcap.pipeline.runner import (
    ProgressCallback,
    moved_figures,
    process_campaign,
    progress_callback,
    run_executor,
)

if TYPE_CHECKING:
    from stretchcap.io.manifest import Campaign, Design

__all__ = ["analyze", "truth_check"]

_MIN_STACK_POINTS = 3  # mean ν_w points below which no layer stack is identified
_POISSON_COLUMNS = ["design", "sample", "direction", "frame", "strain", "nu_hencky",
                    "nu_cauchy", "dimension_m", "flags", "nu_hencky_u", "nu_cauchy_u",
                    "nu_hencky_u_sys", "nu_cauchy_u_sys"]  # fmt: skip


# ---------------------------------------------------------------------------------------------
# the reference design


def _identified_stack(
    name: str, strain: np.ndarray, nu_w: np.ndarray, thickness: float, electrode: float
) -> tuple[Any, dict[str, Any]] | None:
    """The layer-stack model of the reference design, for the prediction-only ones.

    The standard stack of :mod:`stretchcap.laminate` with the reference design's layer
    thicknesses, the electrodes' ν and strain stiffening (hyperfoam ν and α) identified from
    its measured mean ν_w(ε). A design then takes its own dielectric thickness.
    """
    if strain.size < _MIN_STACK_POINTS:
        return None
    base = laminate.standard_stack(thickness, electrode)
    try:
        fitted, ident = laminate.identify_electrode(strain, nu_w, base, params=("poisson", "alpha"))
    except StretchcapError:
        return None
    info = {
        "parameters": ident.parameters,
        "stderr": ident.stderr,
        "rms_error": ident.rms_error,
        "identified_on": name,
    }
    return fitted, info


def _reference(campaign: Campaign, summaries: dict[str, DesignSummary]) -> Reference | None:
    """The reference of the prediction-only designs, chosen by the designs' typed ratio
    source (a design with one direction from the sum is measured too); marks its role."""
    measured = [n for n, s in summaries.items() if s.source is not None and s.source.is_measured]
    if not measured:
        return None
    name = STANDARD if STANDARD in measured else measured[0]
    std = summaries[name]
    std.role = DesignRole.REFERENCE
    mean = std.poisson_mean
    mean = mean[(mean.direction == "w") & (mean.definition == "hencky") & mean["mean"].notna()]
    design = campaign.designs[name]
    stack = _identified_stack(
        name,
        mean["strain"].to_numpy(float),
        mean["mean"].to_numpy(float),
        design.thickness,
        design.electrode_thickness,
    )
    return Reference(
        name=name,
        nu_w=std.model_params[EMPIRICAL]["nu_w"],
        nu_t=std.model_params[EMPIRICAL]["nu_t"],
        thickness=design.thickness,
        electrode_thickness=design.electrode_thickness,
        measured=[
            (
                campaign.designs[n].thickness,
                campaign.designs[n].electrode_thickness,
                summaries[n].model_params[EMPIRICAL]["nu_w"],
                summaries[n].model_params[EMPIRICAL]["nu_t"],
            )
            for n in measured
        ],
        laminate=stack,
    )


# ---------------------------------------------------------------------------------------------
# analyze


def _summarize(
    campaign: Campaign,
    samples: Sequence[SampleResult],
    settings: AnalysisSettings,
    pool: Executor | None = None,
) -> tuple[dict[str, DesignSummary], dict[str, str]]:
    """Every design's summary (measured designs first), and why a design has none.

    With a ``pool`` (a process pool's or a Dask cluster's workers) every design is
    summarized there, its bootstrap with it, the measured designs side by side (each one's
    bootstrap is seeded by the settings, so the result does not depend on where it ran),
    then the prediction-only ones, which need the reference made from the measured ones.
    """
    usable = [r for r in samples if r.ok]
    summaries: dict[str, DesignSummary] = {}
    design_errors: dict[str, str] = {}
    jobs: dict[str, tuple[list[SampleResult], dict[str, str]]] = {}
    for name in sorted(campaign.designs, key=lambda n: not campaign.designs[n].measure_poisson):
        # the report's per-sample figures stay here: a summary does not use them (and they
        # would be pickled to the pool, ~0.2 MB a sample)
        rs = [replace(r, figures={}) for r in usable if r.design == name]
        ex = {r.id: str(r.error) for r in samples if r.design == name and not r.ok}
        if rs:
            jobs[name] = (rs, ex)
        elif ex:
            design_errors[name] = "every sample was left out"
    measured = [n for n in jobs if campaign.designs[n].measure_poisson]
    predicted = [n for n in jobs if not campaign.designs[n].measure_poisson]
    for names, referenced in ((measured, False), (predicted, True)):
        reference = _reference(campaign, summaries) if referenced and names else None
        args = [(n, campaign.designs[n], *jobs[n], settings, reference) for n in names]
        if pool is not None and args:  # every design group, one design too, on the workers
            done = list(pool.map(_summary_or_error, *zip(*args, strict=True)))
        else:
            done = [_summary_or_error(*a) for a in args]
        for name, (summary, error) in zip(names, done, strict=True):
            if summary is not None:
                summaries[name] = summary
            else:
                design_errors[name] = str(error)
    return summaries, design_errors


def _summary_or_error(
    name: str,
    design: Design,
    rs: list[SampleResult],
    ex: dict[str, str],
    settings: AnalysisSettings,
    reference: Reference | None,
) -> tuple[DesignSummary | None, str | None]:
    """:func:`summarize_design`, or why it could not be made (in a worker: plain data back)."""
    try:
        return summarize_design(name, design, rs, settings, reference, ex), None
    except StretchcapError as exc:
        return None, str(exc)


def _campaign_checks(
    campaign: Campaign,
    samples: Sequence[SampleResult],
    strict: bool,
    shared: Mapping[str, list[str]] | None = None,
) -> list[SampleResult]:
    """Copies of the samples with the campaign's own checks applied: two samples naming the
    same input file (a note on both, a copy-paste slip; ``shared``, the run's
    :func:`shared_files` when it has them already) and, with ``strict``, a sample with a
    failed plausibility check excluded for it. The originals, which the cache stores, are
    left as they are: these depend on the other samples and on the flags."""
    out = [replace(r, notes=list(r.notes), suspect=list(r.suspect)) for r in samples]
    by_id = {r.id: r for r in out}
    for sid, notes in (shared_files(campaign) if shared is None else shared).items():
        by_id[sid].notes.extend(notes)
        by_id[sid].suspect.extend(notes)
    for r in out if strict else []:
        if r.ok and r.suspect:
            r.error = "strict: " + "; ".join(r.suspect)
    return out


def samples_table(
    campaign: Campaign, samples: Sequence[SampleResult], auto_fit_range: bool = False
) -> dict[str, Any]:
    """``results.json``'s ``samples``: every sample of the manifest with its notes, the
    plausibility checks it failed and why it was excluded (None when it was not); with the
    automatic fit range, its ``rc_onset_strain`` (None: never left n σ); for a sample with
    frames the median gauge uncertainty of its per-frame Hencky ν (``nu_hencky_u_median``,
    random and systematic parts in quadrature) and of its systematic part alone
    (``nu_hencky_u_sys_median``; None where no frame has one)."""
    by_id = {r.id: r for r in samples}
    table: dict[str, dict[str, Any]] = {}
    for s in campaign.samples:
        r = by_id[s.id]
        entry: dict[str, Any] = {
            "design": s.design,
            "notes": list(r.notes),
            "suspect": list(r.suspect),
            "excluded": r.error,
        }
        if auto_fit_range:
            onset = r.rc_onset_strain
            entry["rc_onset_strain"] = float(onset) if np.isfinite(onset) else None
        for key in ("nu_hencky_u", "nu_hencky_u_sys"):
            if r.frames is not None and key in r.frames:
                u = r.frames[key].to_numpy(float)
                entry[f"{key}_median"] = float(np.nanmedian(u)) if np.isfinite(u).any() else None
        table[s.id] = entry
    return table


def _tagged(table: pd.DataFrame, r: SampleResult, **columns: str) -> pd.DataFrame:
    """A copy of one sample's table with ``design``, ``sample`` (and ``columns``) in front."""
    df = table.copy()
    for column, value in reversed(list(columns.items())):
        df.insert(0, column, value)
    df.insert(0, "sample", r.id)
    df.insert(0, "design", r.design)
    return df


def _collect(
    campaign: Campaign,
    settings: AnalysisSettings,
    samples: list[SampleResult],
    summaries: dict[str, DesignSummary],
    design_errors: dict[str, str],
    hashes: dict[str, str],
) -> CampaignResult:
    """The campaign's tidy tables (SI) and its ``results.json``."""
    usable = [r for r in samples if r.ok]
    frames = [
        _tagged(r.frames, r, direction=VIEW_DIRECTION[str(r.view)])
        for r in usable
        if r.frames is not None
    ]
    poisson = (
        pd.concat(frames, ignore_index=True).reindex(columns=_POISSON_COLUMNS)
        if frames
        else pd.DataFrame(columns=_POISSON_COLUMNS)
    )
    cap = pd.concat(
        [_tagged(r.capacitance, r) for r in usable if r.capacitance is not None], ignore_index=True
    )
    results = {
        "schema_version": SCHEMA_VERSION,
        "stretchcap_version": __version__,
        "campaign": campaign.name,
        "experiment": str(campaign.root),
        "settings": settings.to_dict(),
        "designs": {n: s.results for n, s in summaries.items()},
        "samples": samples_table(campaign, samples, settings.auto_fit_range),
        "manifest_samples": {
            n: sum(1 for s in campaign.samples if s.design == n) for n in campaign.designs
        },
        "excluded_samples": {r.id: r.error for r in samples if not r.ok},
        "design_errors": design_errors,
        "input_hashes": hashes,
    }
    for name, entry in physics_truth(campaign.root, summaries).items():  # FE lab only
        summaries[name].results.update(entry)
    for name, summary in summaries.items():
        if name in campaign.predictions:
            rows = cap[cap["design"] == name]
            summary.results["prediction"] = prediction_check(
                campaign.predictions[name], summary, rows
            )
    return CampaignResult(
        results,
        poisson,
        pd.concat([s.poisson_mean for s in summaries.values()], ignore_index=True),
        cap,
        pd.concat([s.curves for s in summaries.values()], ignore_index=True),
        summaries,
        samples,
    )


def _campaign_result(
    campaign: Campaign,
    settings: AnalysisSettings,
    computed: list[SampleResult],
    hashes: dict[str, str],
    strict: bool,
    pool: Executor | None = None,
    free_edge: FreeEdgePlan | None = None,
    shared: Mapping[str, list[str]] | None = None,
) -> CampaignResult:
    """The campaign's checks (``shared``: :func:`_campaign_checks`), the free-edge
    correction where asked for, the design summaries (in ``pool`` where given) and the
    collected result."""
    samples = _campaign_checks(campaign, computed, strict, shared)
    samples, free_edge_applied = apply_free_edge(free_edge, campaign, samples, settings)
    if not any(r.ok for r in samples):
        reasons = "; ".join(f"{r.id}: {r.error}" for r in samples)
        raise StretchcapError(f"no usable sample in {campaign.root}: {reasons}")
    summaries, design_errors = _summarize(campaign, samples, settings, pool)
    if not summaries:
        named = (
            v if v.startswith(f"design {k!r}") else f"design {k!r}: {v}"
            for k, v in design_errors.items()
        )
        reasons = "; ".join(named)
        raise StretchcapError(f"no design could be analyzed: {reasons}")
    result = _collect(campaign, settings, samples, summaries, design_errors, hashes)
    for name, entry in free_edge_applied.items():
        if name in summaries:
            summaries[name].results["free_edge_correction"] = entry
    return result


def _refuse_out_over_inputs(out: Path | None, campaign: Campaign) -> None:
    """Refuse an output folder that holds the manifest or a sample's files: replacing it
    (``force``) would delete the raw data."""
    if out is None:
        return
    target = out.resolve()
    inputs = [campaign.root / "experiment.toml"]
    for s in campaign.samples:
        inputs += [p for p in (s.tensile, s.lcr, s.frames, s.frame_times) if p is not None]
    for path in inputs:
        if Path(path).resolve().is_relative_to(target):
            raise StretchcapError(
                f"out = {out}: holds the campaign's input {path}; choose a folder of its own"
            )


def analyze(
    experiment: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    workers: int = 1,
    scheduler: str | Any = None,
    force: bool = False,
    progress: ProgressCallback | None = None,
    settings: AnalysisSettings | Mapping[str, Any] | None = None,
    strict: bool = False,
    allow_outside: bool = False,
    wait_workers: float = 0.0,
    figures: FigureWriter | None = None,
    free_edge: Mapping[str, str | os.PathLike | Any] | None = None,
    free_edge_mesh: Mapping[str, int] | None = None,
) -> CampaignResult:
    """Analyze a campaign and, with ``out``, write its data there (figures: see ``figures``).

    Parameters
    ----------
    experiment : path-like
        ``experiment.toml`` or the folder that holds it.
    out : path-like, optional
        Output folder; written to a temporary folder beside it and moved into place, so an
        interrupted run leaves nothing half-written. An existing folder is replaced only
        with ``force``; per-sample results in its ``cache/`` whose inputs are unchanged
        (SHA-256 of every input file and the settings) are reused.
    workers : int
        Processes for the samples (1: in this process).
    scheduler : str or distributed.Client, optional
        A Dask scheduler's address (or a connected client) to run the samples, the designs'
        summaries and the figures on; its workers write into the output folder. The cluster
        is checked first (:func:`~stretchcap.pipeline.cluster.preflight`; a worker that
        fails it is left out, with a note in ``results["run_notes"]``).
    force : bool
        Replace an existing output folder.
    progress : callable, optional
        Called with a :class:`~stretchcap.pipeline.runner.SampleProgress` per sample done.
    settings : AnalysisSettings or mapping, optional
        :meth:`AnalysisSettings.resolve`: a mapping (``{"fit_range": "auto"}``) on top of the
        manifest's ``[analysis]`` table on top of the defaults; an AnalysisSettings as it is.
    strict : bool
        Exclude every sample that failed a plausibility check (``--strict``); without it
        such a sample is used, its ``suspect`` notes saying why.
    allow_outside : bool
        Accept manifest paths that resolve outside the campaign folder (refused by default).
    wait_workers : float
        With ``scheduler``: seconds to wait for a first worker when it has none [s].
    figures : FigureWriter, optional
        Draws the figures (a sample's if :meth:`~FigureWriter.wants_sample`) and
        ``report.html`` into ``out``; :func:`stretchcap.report.analyze` passes the report's.
    free_edge, free_edge_mesh : mapping, optional
        Design (``"*"``: all) → STACK.toml or Stack, and the finest mesh (``--free-edge-mesh``):
        the side views' ν_t corrected for the free edge (:mod:`~stretchcap.pipeline.free_edge`).

    Returns
    -------
    CampaignResult
        SI records, and ``results`` (``results.json``), whose ``samples`` table gives each
        sample's notes and why it was excluded. Excluded samples never raise: the caller
        decides (the command line's exit codes, ``docs/exit-codes.md``).

    Raises
    ------
    StretchcapError
        ``workers`` below 1, a manifest that cannot be read, an output folder that exists
        without ``force``, or nothing usable left (every sample or every design failed).
    ClusterError
        A cluster that cannot run the samples (:func:`~stretchcap.pipeline.cluster.preflight`).
    """
    out_path = None if out is None else Path(out)
    run_notes = _refuse_bad_calls(workers, settings, out_path, force)
    campaign, _ = read_manifest(experiment, allow_outside=allow_outside)
    resolved = AnalysisSettings.resolve(campaign.analysis, settings)
    _refuse_out_over_inputs(out_path, campaign)
    run = _Run(workers, scheduler, force, strict, wait_workers, progress_callback(progress),
               figures, free_edge_plan(campaign, free_edge, free_edge_mesh))  # fmt: skip
    result = _analyze_staged(campaign, resolved, out_path, run, run_notes)
    result.out = None if out_path is None else out_path.resolve()
    return result


@dataclass(frozen=True)
class _Run:
    """How :func:`analyze` runs: the executor's options, the output's, the callback and the
    figure writer."""

    workers: int
    scheduler: Any
    force: bool
    strict: bool
    wait_workers: float
    report: Any
    figures: FigureWriter | None = None
    free_edge: FreeEdgePlan | None = None


def _analyze_staged(
    campaign: Any, settings: AnalysisSettings, out_path: Path | None, run: _Run, run_notes: list
) -> CampaignResult:
    """The campaign processed, and written into ``out_path`` through its staging folder."""
    cache_dir = None if out_path is None else out_path / "cache"
    # the staging folder first (the workers write the cache there): out once all is written
    with (
        _staging(out_path, run.force) as (tmp, stage),
        run_executor(  # samples, then figures; a cluster checked first
            run.workers,
            run.scheduler,
            ClusterChecks(_one_input(campaign), stage, run.wait_workers),
        ) as (pool, client),
    ):
        shared = shared_files(campaign)  # flags known before any sample runs
        draw = None if run.figures is None else SampleDrawing(run.figures, shared)
        computed, hashes = process_campaign(
            campaign, settings, cache_dir, run.workers, client, run.report, pool, stage, draw
        )
        result = _campaign_result(
            campaign, settings, computed, hashes, run.strict, pool, run.free_edge, shared
        )
        result.results["run_notes"] = run_notes + list(getattr(client, "notes", []))
        if out_path is not None and tmp is not None:
            write_outputs(result, tmp, out_path.resolve(), campaign, run.force, pool, run.figures)
    if out_path is not None and stage is not None:  # the staging folder is OUT now
        moved_figures(result.samples, stage, out_path.resolve() / "cache")
    return result


def _refuse_bad_calls(workers: int, settings: Any, out: Path | None, force: bool) -> list[str]:
    """Refuse bad options before anything is read; the notes of leftovers beside ``out``
    cleaned up (:func:`recover_leftovers`)."""
    if workers < 1:
        raise StretchcapError(f"workers = {workers}: must be at least 1")
    if not isinstance(settings, AnalysisSettings):
        AnalysisSettings.layered(settings)
    notes = [] if out is None else recover_leftovers(out)
    if out is not None and out.exists() and not force:
        raise StretchcapError(f"{out}: exists; pass force=True (--force) to replace it")
    return notes


def _one_input(campaign: Campaign) -> Path | None:
    """The file each cluster worker reads in pre-flight: the first sample's tensile log."""
    return Path(campaign.samples[0].tensile) if campaign.samples else None


@contextmanager
def _staging(out: Path | None, force: bool) -> Iterator[tuple[Path | None, Path | None]]:
    """:func:`~stretchcap.pipeline.outputs.atomic_folder` of ``out`` and its ``cache/``,
    made (Nones without ``out``)."""
    if out is None:
        yield None, None
        return
    with atomic_folder(out, replace=force) as tmp:
        (tmp / "cache").mkdir()
        yield tmp, tmp / "cache"


# ---------------------------------------------------------------------------------------------
# the virtual lab's truth


def truth_check(
    result: CampaignResult, campaign_folder: str | os.PathLike, design: str = STANDARD
) -> dict[str, float]:
    """Compare a design's predictions at its largest strain with a virtual campaign's truth.

    Reads ``truth/<sample>.csv`` of a campaign written by the virtual lab (the analysis
    itself never does): the mean over the design's samples of the true active capacitance
    at the largest strain, against the empirical and isotropic models with the analysis' C0
    and ratios.

    Returns
    -------
    dict
        ``strain`` [-], ``true_capacitance_f`` [F], and the relative errors
        ``empirical_error``, ``isotropic_error`` [-].
    """
    s = result.summaries[design]
    root = Path(campaign_folder)
    strain = s.max_strain
    true_c = []
    for sid in s.results["samples"]:
        t = pd.read_csv(root / "truth" / f"{sid}.csv")
        t = t[(t["kind"] == "lcr") & np.isfinite(t["nominal_strain"])]
        t = t.sort_values("nominal_strain")  # the virtual test only loads
        true_c.append(np.interp(strain, t["nominal_strain"], t["capacitance_pf"]))
    truth = float(np.mean(true_c)) * 1e-12
    at = np.array([strain])
    emp = float(predict_within_domain(at, s.c0, s.model_params[EMPIRICAL])[0])
    iso = float(predict_within_domain(at, s.c0, s.model_params[ISOTROPIC])[0])
    return {
        "strain": strain,
        "true_capacitance_f": truth,
        "empirical_error": emp / truth - 1.0,
        "isotropic_error": iso / truth - 1.0,
    }
