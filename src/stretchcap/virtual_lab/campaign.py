"""The virtual lab's campaign: plan every sample, write each one, then the manifest and truth.

:func:`simulate_campaign` draws every sample first (:func:`_plan`), so that a bad argument
is refused before anything is written; then writes each sample's lab files and truth
(:func:`_run_sample`), in a process pool when asked, into a temporary folder that becomes
the campaign folder only when everything is written
(:func:`stretchcap.pipeline.outputs.atomic_folder`). Progress reaches the caller through a
callback (:class:`SimulationProgress`); this module prints nothing itself.
"""

from __future__ import annotations

import json
import os
import pickle
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from stretchcap import paper
from stretchcap._arrays import check_positive
from stretchcap._output import progress_adapter
from stretchcap._processes import FORK_OR_SPAWN, process_pool, signals_deferred, terminate
from stretchcap.errors import StretchcapError
from stretchcap.pipeline.outputs import atomic_folder
from stretchcap.virtual_lab.cyclic import (
    CyclicProfile,
    CyclicPull,
    cyclic_state,
    cyclic_tensile_log,
    true_cycle_metrics,
)
from stretchcap.virtual_lab.physics import (
    DESIGNS,
    Design,
    Pull,
    Ratio,
    Sample,
    campaign_eps_r,
    draw_sample,
    frame_tensile_times,
    host_time,
    lcr_log,
    lcr_times,
    paper_ratios,
    tensile_log,
    tensile_time,
    true_state,
)
from stretchcap.virtual_lab.render import camera
from stretchcap.virtual_lab.truth import campaign_record, sample_record, write_truth
from stretchcap.virtual_lab.writers import manifest_text, write_bluehill, write_csv, write_frames

__all__ = [
    "RatioSource",
    "SimulationProgress",
    "ProgressCallback",
    "simulate_campaign",
    "manifest_designs",
]

RatioSource = Mapping[str, tuple[Ratio, Ratio]] | Callable[[str], tuple[Ratio, Ratio]]


@dataclass(frozen=True)
class SimulationProgress:
    """One sample of a campaign written, as reported to the ``progress`` callback.

    Parameters
    ----------
    done : int
        Samples written so far, this one included (1 … ``total``).
    total : int
        Samples in the campaign.
    sample_id : str
        The sample just written (``"standard-1"``).
    """

    done: int
    total: int
    sample_id: str


ProgressCallback = Callable[[SimulationProgress], None]
"""A callable taking one :class:`SimulationProgress`; its return value is ignored."""


def _run_sample(
    sample: Sample, folder: Path, profile: CyclicProfile | None = None, fe: Any = None
) -> dict[str, Any]:
    """Write one sample's lab files and truth; return its manifest entry and truth record.

    ``fe``: the design's :class:`~.fe_lab.FeSolution` for the physical lab (single pull)."""
    rng = np.random.default_rng(sample.lab_seed)
    g = sample.geometry
    pull: Any
    state_of: Callable[..., dict[str, np.ndarray]]
    if fe is not None:  # the physical lab has no sample-to-sample scatter of ν
        sample = replace(sample, nu_w_offset=0.0, nu_t_offset=0.0)
        from stretchcap.virtual_lab.fe_lab import fe_state, fe_tensile_log

        pull = Pull(g.stretchable_length, sample.speed)
        state_of = lambda s, p, t: fe_state(s, fe, p, t)  # noqa: E731
        log = fe_tensile_log(sample, fe, pull, rng)
    elif profile is None:
        pull, state_of = Pull(g.stretchable_length, sample.speed), true_state
        log = tensile_log(sample, pull, rng)
    else:
        pull, state_of = CyclicPull(g.stretchable_length, sample.speed, profile), cyclic_state
        log = cyclic_tensile_log(sample, pull, rng)
    (folder / sample.id).mkdir()
    write_bluehill(folder / sample.id / "tensile.csv", sample, pull, log)

    t_lcr = lcr_times(sample, pull, rng)
    lcr_state = state_of(sample, pull, tensile_time(sample, t_lcr))
    lcr = lcr_log(sample, lcr_state, rng) if fe is None else _fe_lcr(lcr_state, rng)
    write_csv(
        folder / sample.id / "lcr.csv",
        {"time_s": t_lcr, "cp_f": lcr["cp"], "d": lcr["d"]},
        {"time_s": ".3f", "cp_f": ".6e", "d": ".6f"},
    )
    entry: dict[str, Any] = {
        "id": sample.id,
        "design": sample.design,
        "l0_mm": round(g.stretchable_length * 1e3, 1),
        "tensile": f"{sample.id}/tensile.csv",
        "lcr": f"{sample.id}/lcr.csv",
    }
    truth = [("lcr", [""] * t_lcr.size, t_lcr, lcr_state, np.full(t_lcr.size, np.nan))]
    if sample.view is not None:
        t_frames = frame_tensile_times(pull, rng)
        frame_state = state_of(sample, pull, t_frames)
        frames = write_frames if fe is None else _fe_frames
        names, imaged = frames(sample, folder / sample.id / "frames", frame_state, rng)
        t_host = host_time(sample, t_frames)
        write_csv(
            folder / sample.id / "frame_times.csv",
            {"frame": names, "time_s": t_host},
            {"time_s": ".3f"},
        )
        entry.update(
            view=sample.view,
            frames=f"{sample.id}/frames",
            frame_times=f"{sample.id}/frame_times.csv",
            px_per_mm=round(camera(sample)[0] * 1e-3, 6),
        )
        truth.insert(0, ("frame", names, t_host, frame_state, imaged))
    write_truth(folder / "truth" / f"{sample.id}.csv", truth)
    record = sample_record(sample, pull)
    if fe is not None:  # the solved C0, not the parallel plate's
        record["c0_pf"] = float(lcr_state["capacitance"][0]) * 1e12
    if profile is not None:
        record["cycles"] = true_cycle_metrics(sample, lcr_state)
    return {"entry": entry, "truth": record}


def _fe_lcr(state: Any, rng: np.random.Generator) -> dict:
    from stretchcap.virtual_lab.fe_lab import fe_lcr_log

    return fe_lcr_log(state, rng)


def _fe_frames(*args: Any) -> tuple[list[str], np.ndarray]:
    from stretchcap.virtual_lab.fe_render import write_fe_frames

    return write_fe_frames(*args)


def _ratio_source(truth_ratios: RatioSource | None) -> Callable[[str], tuple[Ratio, Ratio]]:
    """``truth_ratios`` as a function of the design name, the paper's trends where not given."""
    if truth_ratios is None:
        return paper_ratios
    if isinstance(truth_ratios, Mapping):

        def lookup(name: str) -> tuple[Ratio, Ratio]:
            return truth_ratios[name] if name in truth_ratios else paper_ratios(name)

        return lookup
    if callable(truth_ratios):
        return truth_ratios
    raise StretchcapError(f"truth_ratios = {truth_ratios!r}: expected a mapping or a callable")


def _plan(
    designs: Sequence[str] | None,
    samples: int | None,
    seed: int,
    frame_scale: float,
    truth_ratios: RatioSource | None,
    specs: Mapping[str, Design] = DESIGNS,
) -> list[Sample]:
    """Check the arguments and draw every sample of the campaign, in the order written."""
    names = list(specs) if designs is None else list(dict.fromkeys(designs))
    unknown = [n for n in names if n not in specs]
    if unknown or not names:
        raise StretchcapError(
            f"unknown design {', '.join(map(repr, unknown)) or '(none given)'}; valid: {', '.join(specs)}"
        )
    if samples is not None and (
        isinstance(samples, bool) or int(samples) != samples or samples < 1
    ):
        raise StretchcapError(f"samples = {samples!r} must be a positive whole number")
    check_positive(frame_scale, "frame_scale")
    ratios = _ratio_source(truth_ratios)
    eps_r = campaign_eps_r()
    plan = []
    for name in names:
        design, pair = specs[name], _check_pair(ratios(name), name)
        n = design.n_samples if samples is None else int(samples)
        e_r = eps_r if design.eps_r is None else design.eps_r
        for i in range(1, n + 1):
            view = ("width" if i % 2 else "thickness") if design.measure_poisson else None
            index = list(specs).index(name)  # a sample's draws do not depend on the others
            plan.append(draw_sample(design, i, view, pair, e_r, seed, index, frame_scale))
    return plan


def _check_pair(pair: Any, design: str) -> tuple[Ratio, Ratio]:
    """Refuse truth ratios that are not a pair of callables ν(ε)."""
    if not (isinstance(pair, tuple | list) and len(pair) == 2 and all(map(callable, pair))):
        raise StretchcapError(
            f"truth_ratios for {design!r} = {pair!r}: expected a pair (nu_w, nu_t) of callables"
        )
    return tuple(pair)


def _check_records(plan: list[Sample], profile: CyclicProfile | None) -> None:
    """A cyclic record longer than :data:`~stretchcap.paper.MAX_CYCLIC_RECORD_S` refused for
    any sample of the plan, before anything is written (:class:`CyclicPull` checks it)."""
    if profile is None:
        return
    for sample in plan:
        CyclicPull(sample.geometry.stretchable_length, sample.speed, profile)


def simulate_campaign(
    out: str | os.PathLike,
    designs: Sequence[str] | None = None,
    samples: int | None = None,
    seed: int = 0,
    frame_scale: float = 1.0,
    truth_ratios: RatioSource | None = None,
    progress: ProgressCallback | None = None,
    workers: int | None = None,
    profile: CyclicProfile | None = None,
    designs_from: str | os.PathLike | None = None,
    physics: str = "lumped",
    fe: Mapping[str, Any] | None = None,
) -> Path:
    """Simulate a test campaign and write it to the folder ``out``.

    Parameters
    ----------
    out : path-like
        Folder to create; an existing one must be empty. The campaign is written into a
        temporary folder beside it and renamed at the end, so an interrupted run leaves
        nothing half-written.
    designs : sequence of str, optional
        Names from :data:`DESIGNS`; all six when omitted.
    samples : int, optional
        Samples per design; the paper's 6 (4 for prediction-only designs) when omitted.
    seed : int
        Seed of every random draw; the same seed writes the same bytes.
    frame_scale : float
        Scale of the frames' pixel size and count against :data:`VIEWS` [-].
    truth_ratios : mapping or callable, optional
        True Hencky (ν_w, ν_t) of each design as callables of strain, by design name
        (``{"standard": (nu_w, nu_t)}``) or as ``f(design) -> (nu_w, nu_t)``; the paper's
        trends (:func:`paper_ratios`) for the designs not given.
    progress : callable, optional
        Called as ``progress(event)`` with a :class:`SimulationProgress` each time a sample
        is written, in the order of the plan (designs as given, samples by number).
    workers : int, optional
        Processes writing samples in parallel; ``None`` for one per CPU. The output does
        not depend on it: every sample draws from its own seed.
    profile : CyclicProfile, optional
        Opt-in cyclic test (:mod:`stretchcap.virtual_lab.cyclic`; each sample's truth gains
        ``cycles``, ``truth/campaign.json`` the profile); omitted: the single pull.
    designs_from : path-like, optional
        An ``experiment.toml`` whose ``[designs.NAME]`` tables (:func:`manifest_designs`)
        replace :data:`DESIGNS`, their predictions carried into the manifest;
        ``truth/campaign.json`` says where each design's true ratios came from.
    physics, fe : str, mapping
        ``"lumped"`` (the fast lab, default) or ``"fe"``: the physical lab (:mod:`.fe_lab`;
        ``fe``: ``stack``, ``cache_dir``, ``mesh``, ``levels``, ``grid``).

    Returns
    -------
    pathlib.Path
        The campaign folder (holding ``experiment.toml``).

    Raises
    ------
    StretchcapError
        An unknown design, a bad sample count or scale, a cyclic record too long, a
        ``progress`` that is not callable, or a non-empty ``out``.
    """
    out = _empty_folder(out)
    report = _progress_callback(progress)
    specs, origin = DESIGNS, dict.fromkeys(DESIGNS, _PAPER_RATIOS)
    if designs_from is not None:
        specs, ratios_of, origin = manifest_designs(designs_from)
        truth_ratios = _merged(truth_ratios, ratios_of)
    solutions, truth_ratios, origin = _solved(
        physics, specs, designs, profile, workers, fe, truth_ratios, origin
    )
    plan = _plan(designs, samples, seed, frame_scale, truth_ratios, specs)
    _check_records(plan, profile)
    with atomic_folder(out) as tmp:
        results = _run_all(plan, tmp, workers, report, profile, solutions)
        _write_campaign_files(
            tmp, plan, results, seed, frame_scale, profile, designs_from, origin, solutions
        )
    return out


def _empty_folder(out: str | os.PathLike) -> Path:
    """``out`` as a path, refused when it exists and is not an empty folder."""
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise StretchcapError(
            f"{out}: exists and is not an empty folder; refusing to write into it"
        )
    return out


def _solved(
    physics: str,
    specs: Mapping[str, Design],
    designs: Any,
    profile: Any,
    workers: int | None,
    fe: Mapping[str, Any] | None,
    ratios: Any,
    origin: Any,
) -> tuple[dict, Any, Any]:
    """The physical lab's solves, its true ratios and where they came from (the lumped
    lab: no solves, ``ratios`` and ``origin`` as given)."""
    if physics == "lumped":
        return {}, ratios, origin
    if physics != "fe":
        raise StretchcapError(f"physics = {physics!r}: expected 'lumped' or 'fe'")
    from stretchcap.virtual_lab.fe_lab import fe_ratios, solve_all

    solutions = solve_all(specs, designs, profile, workers, fe or {})
    return (solutions, *fe_ratios(solutions))


def _write_campaign_files(
    tmp: Path,
    plan: Sequence[Sample],
    results: Sequence[dict],
    seed: int,
    frame_scale: float,
    profile: CyclicProfile | None,
    designs_from: str | os.PathLike | None,
    origin: Mapping[str, str],
    solutions: Mapping[str, Any] | None = None,
) -> None:
    """``experiment.toml`` (with the predictions of ``designs_from``), ``truth/campaign.json``
    and, for the physical lab, ``truth/physics.json``."""
    note = None
    if solutions:
        from stretchcap.virtual_lab.fe_lab import FE_STACKS, physics_record

        stack = next(iter(solutions.values())).stack
        note = (stack, FE_STACKS[stack])
        (tmp / "truth" / "physics.json").write_text(
            json.dumps(physics_record(solutions), indent=1) + "\n", encoding="utf-8"
        )
    (tmp / "experiment.toml").write_text(
        manifest_text(plan, [r["entry"] for r in results], seed, frame_scale, note),
        encoding="utf-8",
    )
    record = campaign_record(plan, [r["truth"] for r in results], seed, frame_scale)
    if solutions:
        record["physics"] = {
            "kind": "fe",
            "stack": stack,
            "stack_text": FE_STACKS[stack],
            "solves": {n: s.key for n, s in solutions.items()},
        }
    if designs_from is not None:
        _carry_predictions(tmp / "experiment.toml", designs_from, list(record["designs"]))
        for name, entry in record["designs"].items():
            entry["ratios"] = origin[name]
    if profile is not None:
        record["profile"] = {"kind": "cyclic", **profile.record()}
    (tmp / "truth" / "campaign.json").write_text(
        json.dumps(record, indent=1) + "\n", encoding="utf-8"
    )


_PAPER_RATIOS = "paper (Figure 1d/e trends, virtual_lab.paper_ratios)"


def manifest_designs(
    path: str | os.PathLike,
) -> tuple[dict[str, Design], dict[str, tuple[Ratio, Ratio]], dict[str, str]]:
    """The designs of a manifest as the virtual lab's, with the true ratios it gives each.

    Dimensions, ε_r, tabs and transitions come from the ``[designs.NAME]`` table; the test
    (speed, samples) is the paper's design of that name's, else the standard test (6
    samples, 4 for a design with ``measure_poisson = false``). The true Hencky ratios: the
    laminate solve of the prediction's ``stack`` (STACK.toml) with the design's
    thicknesses when it has one, otherwise the paper's trends (:func:`paper_ratios`).

    Returns
    -------
    specs : dict
        Name → :class:`~stretchcap.virtual_lab.physics.Design`.
    ratios : dict
        Name → (ν_w, ν_t) callables of strain.
    origin : dict
        Name → where its ratios came from, in words.
    """
    from stretchcap.io.manifest import read_designs

    designs, predictions = read_designs(path)
    specs, ratios, origin = {}, {}, {}
    for name, d in designs.items():
        paper_design = DESIGNS.get(name)
        specs[name] = Design(
            name,
            d.length,
            d.width,
            d.thickness,
            speed=paper_design.speed if paper_design else paper.SPEED,
            measure_poisson=d.measure_poisson,
            n_samples=paper_design.n_samples if paper_design else (6 if d.measure_poisson else 4),
            electrode_thickness=d.electrode_thickness,
            tab_length=d.tab_length,
            transition_length=d.transition_length,
            eps_r=d.eps_r,
        )
        stack = predictions[name].stack if name in predictions else None
        if stack is not None:
            ratios[name] = _laminate_ratios(stack, d.thickness, d.electrode_thickness)
            origin[name] = f"laminate ({stack})"
        else:
            ratios[name], origin[name] = paper_ratios(name), _PAPER_RATIOS
    return specs, ratios, origin


def _laminate_ratios(stack_file: Path, thickness: float, electrode: float) -> tuple[Ratio, Ratio]:
    """The laminate solve of a STACK.toml with the design's thicknesses (grid: ``paper.py``)."""
    from stretchcap.design import stack_ratios
    from stretchcap.laminate import Stack

    top = paper.LOOP_RATIO_STRAIN_REACH * paper.MAX_STRAIN  # gauge strain exceeds nominal
    grid = np.linspace(0.0, top, paper.LOOP_RATIO_POINTS)
    return stack_ratios(Stack.from_toml(stack_file), thickness, electrode, grid)


def _merged(
    given: RatioSource | None, manifest: Mapping[str, tuple[Ratio, Ratio]]
) -> Callable[[str], tuple[Ratio, Ratio]]:
    """The caller's ``truth_ratios`` where they name a design, the manifest's otherwise."""
    if given is None:
        return lambda name: manifest[name]
    if isinstance(given, Mapping):
        return lambda name: given[name] if name in given else manifest[name]
    return _ratio_source(given)


def _carry_predictions(manifest: Path, source: str | os.PathLike, names: Sequence[str]) -> None:
    """Copy the predictions of the simulated designs from ``source`` into ``manifest``."""
    from stretchcap.io.manifest import read_designs
    from stretchcap.io.manifest_writer import add_designs

    src = Path(source)
    src = src / "experiment.toml" if src.is_dir() else src
    _, predictions = read_designs(src)
    carried = [n for n in names if n in predictions]
    if carried:
        add_designs(manifest, src, carried)


def _run_all(
    plan: Sequence[Sample],
    folder: Path,
    workers: int | None,
    report: ProgressCallback | None,
    profile: CyclicProfile | None = None,
    solutions: Mapping[str, Any] | None = None,
) -> list[dict]:
    """Write every sample, in a process pool when more than one worker is asked for.

    Samples whose ``truth_ratios`` cannot be pickled (a lambda, say) are written here.
    ``report`` is called once per sample, in the plan's order, when it is written.
    """
    if workers is not None and int(workers) < 1:
        raise StretchcapError(f"workers = {workers!r}: must be at least 1")
    (folder / "truth").mkdir(exist_ok=True)
    n = (os.cpu_count() or 1) if workers is None else int(workers)
    try:
        pickle.dumps(plan)
    except (pickle.PicklingError, AttributeError, TypeError):
        n = 1
    results: list[dict] = []

    def collect(sample: Sample, result: dict) -> None:
        results.append(result)
        if report is not None:
            report(SimulationProgress(len(results), len(plan), sample.id))

    fe = solutions or {}
    if n == 1 or len(plan) == 1:
        for s in plan:
            collect(s, _run_sample(s, folder, profile, fe.get(s.design)))
        return results
    pool = process_pool(min(n, len(plan)), method=FORK_OR_SPAWN)
    try:  # the workers ignore SIGINT: on an interrupt they are terminated, not waited for
        with signals_deferred():
            futures = [pool.submit(_run_sample, s, folder, profile, fe.get(s.design)) for s in plan]
        for s, f in zip(plan, futures, strict=True):
            collect(s, f.result())
    except BaseException:
        terminate(pool)
        raise
    pool.shutdown()
    return results


def _progress_callback(progress: ProgressCallback | None) -> ProgressCallback | None:
    """The callback for ``simulate_campaign(progress=...)``: None or a callable."""
    return progress_adapter(progress, "SimulationProgress")
