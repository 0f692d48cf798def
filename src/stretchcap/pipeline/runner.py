"""Running the samples: in this process, a process pool or on a Dask cluster; the cache.

Each sample's result depends on the stretchcap code, the settings, its manifest entry, its
design and the bytes of its input files; :func:`hash_inputs` hashes all of them
(:func:`stretchcap._hashing.file_sha256` for the files) into the key of the sample's entry
``cache/<key>.json`` + ``.npz`` in the output folder (:mod:`.cache`: plain data, checked
before use), so a re-run recomputes only what changed.

One task a sample (:func:`run_sample`), where the sample runs (this process, a pool's or a
Dask cluster's worker): it hashes the sample's files, looks its key up in the earlier
run's cache and, on a miss, processes the sample right away
(:func:`process_and_store`), so that a frame is read from the campaign's file system once
(the processing reads it again from the worker's page cache, seconds later, not from the
file system behind it); the client reads no input file. The task writes the sample's entry
and figures into the run's staging folder and returns its key and result, whose figures are
the paths and digests of those files (:class:`~stretchcap.pipeline.figure_cache.FigureFiles`),
never their bytes. Progress reaches the caller through a callback (:class:`SampleProgress`);
the runner draws nothing itself.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from stretchcap import __version__
from stretchcap._hashing import code_sha256, file_sha256
from stretchcap._output import progress_adapter
from stretchcap._processes import FORK_OR_SPAWN, process_pool, signals_deferred, terminate
from stretchcap.errors import InputReadError
from stretchcap.pipeline.cache import (
    StoredTables,
    entry_figures,
    load_entry,
    read_tables,
    store_entry,
    write_cache,
    write_files,
)
from stretchcap.pipeline.cluster import (
    ClusterChecks,
    ReadFailure,
    check_code,
    cluster_client,
    run_isolated,
    unread_sample,
)
from stretchcap.pipeline.figure_cache import FigureFiles
from stretchcap.pipeline.results import AnalysisSettings, SampleFigures, SampleResult, SampleTrace
from stretchcap.pipeline.sample import draw_figures, process_sample

if TYPE_CHECKING:
    from stretchcap.io.manifest import Campaign, Design, Sample

__all__ = [
    "SampleOutcome",
    "SampleProgress",
    "ProgressCallback",
    "hash_inputs",
    "moved_figures",
    "run_sample",
    "sample_files",
    "progress_callback",
    "run_executor",
    "run_samples",
    "process_and_store",
    "process_campaign",
    "signals_deferred",
    "worker_pool",
    "write_cache",
]


@dataclass(frozen=True)
class SampleProgress:
    """One sample processed, as reported to the ``progress`` callback.

    Parameters
    ----------
    done : int
        Samples processed so far in this run, this one included (1 … ``total``).
    total : int
        Samples this run goes through, those its task takes from the cache included
        (whether a sample is cached is found where it runs, by its task).
    sample_id : str
        The sample just processed.
    """

    done: int
    total: int
    sample_id: str


ProgressCallback = Callable[[SampleProgress], None]
"""A callable taking one :class:`SampleProgress`; its return value is ignored."""


def progress_callback(progress: ProgressCallback | None) -> ProgressCallback | None:
    """The callback for ``analyze(progress=...)``: None or a callable.

    Raises
    ------
    StretchcapError
        ``progress`` is neither None nor callable.
    """
    return progress_adapter(progress, "SampleProgress")


# ---------------------------------------------------------------------------------------------
# hashing and the cache


_PATH_KEYS = ("tensile", "lcr", "frames", "frame_times")


def hash_inputs(sample: Sample, design: Design, settings: AnalysisSettings) -> str:
    """SHA-256 of everything a sample's result depends on: the stretchcap version, the
    settings, the sample's manifest entry, its design (geometry, tabs, transitions) and the
    bytes of every input file."""
    return _hash(sample, design, settings, sample_files(sample))


def _hash(sample: Sample, design: Design, settings: AnalysisSettings, files: list[Path]) -> str:
    """:func:`hash_inputs` with the sample's input ``files`` already listed."""
    h = hashlib.sha256()
    h.update(__version__.encode())
    h.update(code_sha256().encode())
    h.update(json.dumps(settings.to_dict(), sort_keys=True, default=str).encode())
    h.update(json.dumps(asdict(design), sort_keys=True, default=str).encode())
    # every key of the sample's manifest entry (the reading format and interval included)
    # but its paths: the files enter by name and content below
    entry = {k: v for k, v in asdict(sample).items() if k not in _PATH_KEYS}
    h.update(json.dumps(entry, sort_keys=True, default=str).encode())
    for path in files:
        h.update(path.name.encode())
        h.update(file_sha256(path).encode())
    return h.hexdigest()


def sample_files(sample: Sample) -> list[Path]:
    """Every input file of a sample: the tensile and LCR logs, frame times, the frames."""
    files = [Path(sample.tensile), Path(sample.lcr)]
    if sample.frame_times is not None:
        files.append(Path(sample.frame_times))
    if sample.frames is not None and Path(sample.frames).is_dir():
        files.extend(sorted(p for p in Path(sample.frames).iterdir() if p.is_file()))
    elif sample.frames is not None and Path(sample.frames).is_file():  # a video
        files.append(Path(sample.frames))
    return files


# ---------------------------------------------------------------------------------------------
# execution


@contextmanager
def _dask_client(scheduler: str | Any, checks: ClusterChecks | None = None) -> Iterator[Any]:
    """A ``distributed.Client`` of the scheduler at ``scheduler`` for the block (a client
    already connected is used as it is, and left open), after the cluster's pre-flight
    (:func:`stretchcap.pipeline.cluster.cluster_client`)."""
    with cluster_client(scheduler, checks) as client:
        yield client


def process_and_store(
    sample: Sample,
    design: Design,
    settings: AnalysisSettings,
    key: str,
    stage: Path | None,
    draw: SampleFigures | None = None,
    read_errors: str = "exclude",
) -> SampleResult:
    """:func:`process_sample`, its result written as the cache entry ``key`` into ``stage``
    (the run's staging cache folder) here, where the sample ran (without ``stage``, or once
    it is gone, nothing is written); the result's figures are then the entry's files
    (:class:`~stretchcap.pipeline.figure_cache.FigureFiles`), not their bytes.

    ``draw`` (the caller's, e.g. the report's per-sample figures) draws the sample's figures
    here too, into the result and its entry, once the result is known, for the samples it
    asks for (:func:`wants_figures`: the report's ``--sample-figures``; the others come back
    with :attr:`SampleResult.figures_skipped`). Without ``stage`` the run writes no output (an
    analysis in memory), so they are not drawn: a third of a small sample's time, and the
    numbers are the same.

    A file that cannot be read (the file system's fault, perhaps passing) is never cached:
    the sample comes back excluded, or with ``read_errors="raise"`` (on a cluster, which
    tries another worker: :func:`~stretchcap.pipeline.cluster.run_isolated`) the error is
    raised."""
    return _process_and_store(sample, design, settings, key, stage, draw, read_errors)[0]


def _process_and_store(
    sample: Sample,
    design: Design,
    settings: AnalysisSettings,
    key: str,
    stage: Path | None,
    draw: SampleFigures | None,
    read_errors: str,
) -> tuple[SampleResult, StoredTables | None]:
    """:func:`process_and_store` and where it stored the result's tables (None: nowhere)."""
    traces: list[SampleTrace] = []  # the sample's trace, kept until its result is known
    try:
        result = process_sample(
            sample, design, settings, draw=None if draw is None or stage is None else
            _Kept(traces), read_errors="raise",
        )  # fmt: skip
    except (InputReadError, OSError) as exc:
        if read_errors == "raise":
            raise
        return SampleResult(sample.id, sample.design, sample.view, error=str(exc)), None
    if draw is not None and traces:  # the writer asks for them (its flags known now) or not
        result.figures, result.drawn = {}, False
        if wants_figures(draw, result):
            draw_figures(result, traces[0], draw)
        else:
            result.figures_skipped = True
    stored = None
    if stage is not None and stage.is_dir():  # gone: the run failed or was interrupted
        stored = store_entry(stage, key, result)
        if result.figures:
            result.figures = entry_figures(stage, key, result)
    return result, stored


@dataclass(frozen=True)
class SampleOutcome:
    """What a sample's task (:func:`run_sample`) gives back.

    Parameters
    ----------
    key : str or None
        The sample's :func:`hash_inputs` key; None where its files could not be read.
    result : SampleResult
        Its result; its figures (if any) are the files its entry holds in the staging
        folder (:class:`~stretchcap.pipeline.figure_cache.FigureFiles`).
    cached : bool
        The result was taken from the earlier run's cache entry, not computed.
    tables : StoredTables, optional
        Where the result's tables are (its entry in the staging folder) when they were left
        there, not sent back (the result's ``frames`` and ``capacitance`` are then None
        until :func:`~stretchcap.pipeline.cache.read_tables` reads them).
    """

    key: str | None
    result: SampleResult
    cached: bool = False
    tables: StoredTables | None = None

    def whole(self, stage: Path | None) -> SampleResult:
        """The result with its tables, read from their entry in ``stage`` if they were left
        there (:func:`~stretchcap.pipeline.cache.read_tables`)."""
        if self.tables is not None and stage is not None:
            self.result.frames, self.result.capacitance = read_tables(stage, self.tables)
        return self.result


def run_sample(
    sample: Sample,
    design: Design,
    settings: AnalysisSettings,
    cache_dir: Path | None = None,
    stage: Path | None = None,
    draw: SampleFigures | None = None,
    read_errors: str = "exclude",
    code: str | None = None,
    send_tables: bool = True,
) -> SampleOutcome:
    """One sample's task, where it runs: its inputs hashed (:func:`hash_inputs`), the key
    looked up in ``cache_dir`` (the earlier run's ``OUT/cache``; :func:`~.cache.load_entry`
    checks the entry) and, on a miss, the sample processed at once
    (:func:`process_and_store`), so that its files are read from the file system once.

    A cache hit's files (checked) are written into ``stage``; with ``draw``, an entry of no
    error whose figures were never drawn (:attr:`SampleResult.drawn`: written by a run
    without them or by one that did not ask for them, or their files unreadable then) is
    processed again, so that they are, when ``draw`` asks for them
    (:func:`wants_figures`); else it is served as it is. An entry that cannot be used gives
    its note to the recomputed sample.

    With ``code`` (the client's :func:`~stretchcap._hashing.code_sha256`), a worker running
    other code refuses (:func:`~stretchcap.pipeline.cluster.check_code`): every key holds
    the client's code fingerprint, whichever worker hashed it. A file that cannot be read
    while hashing is treated as one that cannot be read while processing
    (``read_errors``, :func:`process_and_store`): never cached.

    Without ``send_tables`` (a task that runs in another process) a result whose entry is
    in ``stage`` comes back without its tables, and the outcome says where they are
    (:attr:`SampleOutcome.tables`): the bytes stay where they were written.
    """
    if code is not None:
        check_code(code)
    try:
        key = _hash(sample, design, settings, sample_files(sample))
    except OSError as exc:
        error = InputReadError(
            exc.filename or sample.tensile, f"cannot read it: {exc.strerror or exc}"
        )
        if read_errors == "raise":
            raise error from None
        return SampleOutcome(
            None, SampleResult(sample.id, sample.design, sample.view, error=str(error))
        )
    hit, note = (None, None) if cache_dir is None else load_entry(cache_dir, key)
    if hit is not None and (
        draw is None or hit[0].drawn or hit[0].error is not None or not wants_figures(draw, hit[0])
    ):
        result, files = hit
        result.figures_skipped = (
            draw is not None and stage is not None and not result.drawn
            and not wants_figures(draw, result)
        )  # fmt: skip
        stored = None
        if stage is not None and stage.is_dir():
            write_files(stage, files)
            result.figures = entry_figures(stage, key, result) if result.figures else {}
            stored = StoredTables.of(key, files, result)
        return _outcome(key, result, True, stored, send_tables)
    result, stored = _process_and_store(sample, design, settings, key, stage, draw, read_errors)
    if note is not None:
        result.notes.append(note)
    return _outcome(key, result, False, stored, send_tables)


class _Kept:
    """A sample's "draw" that keeps its trace and draws nothing, so that whether its figures
    are drawn is decided once its result (its notes, suspects, error) is known."""

    def __init__(self, traces: list[SampleTrace]) -> None:
        self.traces = traces

    def __call__(self, trace: SampleTrace, sample: str) -> dict[str, bytes]:
        self.traces.append(trace)
        return {}


def wants_figures(draw: SampleFigures, result: SampleResult) -> bool:
    """Whether ``draw`` asks for ``result``'s figures: its ``wants(result)`` where it has one
    (:class:`~stretchcap.pipeline.outputs.SampleDrawing`: the report's ``--sample-figures``),
    else always."""
    wants = getattr(draw, "wants", None)
    return True if wants is None else bool(wants(result))


def _outcome(
    key: str, result: SampleResult, cached: bool, stored: StoredTables | None, send: bool
) -> SampleOutcome:
    if send or stored is None:
        return SampleOutcome(key, result, cached)
    light = dataclasses.replace(result, frames=None, capacitance=None)
    return SampleOutcome(key, light, cached, stored)


def moved_figures(results: Iterable[SampleResult], old: Path, new: Path) -> None:
    """The results' figure files moved from the folder ``old`` to ``new`` (the staging
    folder's cache become ``OUT/cache``): their :class:`FigureFiles` point there now."""
    for r in results:
        if isinstance(r.figures, FigureFiles):
            r.figures.moved(old, new)


_Task = tuple[
    "Sample", "Design", AnalysisSettings, "Path | None", "Path | None", "SampleFigures | None"
]
"""The arguments of :func:`run_sample` (sample, design, settings, cache folder, stage, draw)."""


def _on_dask(
    args: list[_Task],
    scheduler: str | Any,
    done: Callable[[int, SampleOutcome], None],
    order: list[int],
) -> None:
    """Each sample on the cluster (``scheduler``: an address or a connected client). Only
    the sample's manifest entry travels: the worker reads its files itself, and sends back
    its key, result and the paths of the files it wrote."""
    if isinstance(scheduler, str):
        with _dask_client(scheduler) as client:
            _on_dask(args, client, done, order)
        return

    def failed(i: int, failures: list[ReadFailure]) -> None:
        done(i, SampleOutcome(None, unread_sample(args[i][0], failures)))

    # a read that fails on a worker is tried on the others before the sample is excluded
    run_isolated(scheduler, run_sample, args, done, failed, order, stop=_stop_on_cluster,
                 read_errors="raise", code=code_sha256(), send_tables=False)  # fmt: skip


def _stop_on_cluster(client: Any, futures: list[Any]) -> None:
    """Cancel the ``futures`` not yet running on the cluster and wait (at most a minute)
    for those running: a running task cannot be stopped, and it writes into the run's
    staging folder, which the failed run then removes."""
    from distributed import wait as wait_for

    running = {key for keys in client.processing().values() for key in keys}
    client.cancel([f for f in futures if f.key not in running])
    try:
        wait_for([f for f in futures if f.key in running], timeout=60)
    except Exception:  # noqa: S110 - a timeout: nothing more to wait for
        pass


def _in_pool(
    args: list[_Task],
    pool: Executor,
    done: Callable[[int, SampleOutcome], None],
    order: list[int],
) -> None:
    from concurrent.futures import as_completed

    with signals_deferred():  # a signal during a fork would be lost in its at-fork hooks
        futs = {pool.submit(run_sample, *args[i], send_tables=False): i for i in order}
    for fut in as_completed(futs):
        done(futs[fut], fut.result())
        del futs[fut]  # the pool's future released once its result is stored


@contextmanager
def worker_pool(workers: int) -> Iterator[Executor | None]:
    """A process pool of ``workers`` for the whole run (None for 1): the samples and then
    the figures run in the same processes, which import the heavy modules once. On an
    interrupt (or a worker that died) the workers are terminated, leaving no orphan."""
    if workers <= 1:
        yield None
        return
    pool = process_pool(workers, method=FORK_OR_SPAWN)
    try:
        yield pool
    except BaseException:
        terminate(pool)
        raise
    pool.shutdown()


@contextmanager
def run_executor(
    workers: int, scheduler: str | Any = None, checks: ClusterChecks | None = None
) -> Iterator[tuple[Executor | None, Any]]:
    """The run's executor for everything but the samples (the designs' summaries, the
    figures) and, with a ``scheduler``, its connected Dask client (else None).

    Without a scheduler: :func:`worker_pool` (None for 1 worker). With one: the client's
    ``concurrent.futures`` executor (``Client.get_executor``), so that the summaries and
    figures run on the cluster's workers, as the samples do; the cluster is checked first
    (``checks``: :func:`stretchcap.pipeline.cluster.preflight`).
    """
    if scheduler is None:
        with worker_pool(workers) as pool:
            yield pool, None
        return
    with _dask_client(scheduler, checks) as client:
        executor = client.get_executor(pure=False)
        try:
            yield executor, client
        except BaseException:  # its summaries and figures (short) are let finish first
            executor.shutdown(wait=True)
            raise


def input_bytes(sample: Sample) -> int:
    """The bytes of a sample's input files, from the file system's metadata (``stat``: no
    file is read), the measure of its cost that orders the samples."""
    total = 0
    for path in sample_files(sample):
        try:
            total += path.stat().st_size
        except OSError:  # its task finds out why, where it runs
            pass
    return total


def run_samples(
    jobs: list[tuple[Sample, Design]],
    settings: AnalysisSettings,
    workers: int = 1,
    scheduler: str | Any = None,
    progress: ProgressCallback | None = None,
    pool: Executor | None = None,
    cache_dir: Path | None = None,
    stage: Path | None = None,
    sizes: list[int] | None = None,
    draw: SampleFigures | None = None,
) -> list[SampleOutcome]:
    """Run each job's (sample, design) task (:func:`run_sample`) and return its outcome, in
    the order given.

    Parameters
    ----------
    jobs : list of (Sample, Design)
    settings : AnalysisSettings
    workers : int
        Processes (1: in this process).
    scheduler : str, optional
        Address of a Dask distributed scheduler to run them on instead (or a connected
        ``distributed.Client``).
    progress : callable, optional
        Called with a :class:`SampleProgress` as each sample is done (in completion order).
    pool : Executor, optional
        The run's :func:`worker_pool`; without one, ``workers`` > 1 makes a pool for the call.
    cache_dir : path, optional
        The earlier run's cache folder, looked up by each task.
    stage : path, optional
        An existing folder (the run's staging cache folder) into which each sample's cache
        entry is written where it ran (:func:`process_and_store`).
    sizes : list of int, optional
        Each job's input bytes (:func:`input_bytes`): in a pool or on a cluster the largest
        are started first, so that no long sample is left to run alone at the end
        (longest-processing-time-first order).
    draw : callable, optional
        Draws each sample's figures where it runs, with ``stage``
        (:data:`~stretchcap.pipeline.results.SampleFigures`; :func:`process_and_store`).
    """
    args: list[_Task] = [(s, d, settings, cache_dir, stage, draw) for s, d in jobs]
    outcomes: list[SampleOutcome | None] = [None] * len(args)
    count = 0

    def done(i: int, outcome: SampleOutcome) -> None:
        nonlocal count
        outcomes[i] = outcome
        count += 1
        if progress is not None:
            progress(SampleProgress(count, len(args), outcome.result.id))

    order = list(range(len(args)))
    if sizes is not None:
        order.sort(key=lambda i: -sizes[i])  # stable: ties keep the manifest's order
    if scheduler is not None:
        _on_dask(args, scheduler, done, order)
    elif pool is not None and len(args) > 1:
        _in_pool(args, pool, done, order)
    elif workers > 1 and len(args) > 1:
        with worker_pool(workers) as own:
            assert own is not None
            _in_pool(args, own, done, order)
    else:
        for i, a in enumerate(args):
            done(i, run_sample(*a))
    return [o for o in outcomes if o is not None]


def process_campaign(
    campaign: Campaign,
    settings: AnalysisSettings,
    cache_dir: Path | None = None,
    workers: int = 1,
    scheduler: str | Any = None,
    progress: ProgressCallback | None = None,
    pool: Executor | None = None,
    stage: Path | None = None,
    draw: SampleFigures | None = None,
) -> tuple[list[SampleResult], dict[str, str]]:
    """Every sample of a campaign, from ``cache_dir`` where its inputs are unchanged.

    One task a sample (:func:`run_sample`), where the samples run (this process, the
    pool's or the cluster's workers): it hashes the sample's files, looks the key up in
    ``cache_dir`` and processes the sample only when its entry is not found there. With
    ``stage`` (an existing folder: the run's staging cache, which becomes ``OUT/cache``),
    every sample's entry is written there by its task. ``scheduler`` is a Dask scheduler's
    address or a connected ``distributed.Client``. ``draw`` draws each processed sample's
    figures where it runs (:func:`process_and_store`). Here, in the client, only the
    samples' input sizes are taken from the file system's metadata, to start the largest
    first (with more than one worker).

    Returns
    -------
    samples : list of SampleResult
        In the manifest's order.
    hashes : dict
        Sample id → its :func:`hash_inputs` key (none for a sample whose files could not be
        read).
    """
    if scheduler is not None:
        with _dask_client(scheduler) as client:
            return _process_campaign(
                campaign, settings, cache_dir, workers, client, progress, None, stage, draw
            )
    return _process_campaign(
        campaign, settings, cache_dir, workers, None, progress, pool, stage, draw
    )


def _process_campaign(
    campaign: Campaign,
    settings: AnalysisSettings,
    cache_dir: Path | None,
    workers: int,
    client: Any,
    progress: ProgressCallback | None,
    pool: Executor | None,
    stage: Path | None,
    draw: SampleFigures | None,
) -> tuple[list[SampleResult], dict[str, str]]:
    """:func:`process_campaign` on a connected Dask ``client``, a ``pool`` or here."""
    jobs = [(s, campaign.designs[s.design]) for s in campaign.samples]
    parallel = client is not None or (workers > 1 and len(jobs) > 1)
    sizes = [input_bytes(s) for s, _ in jobs] if parallel else None
    outcomes = run_samples(
        jobs, settings, workers, client, progress, pool, cache_dir, stage, sizes, draw
    )
    hashes = {o.result.id: o.key for o in outcomes if o.key is not None}
    return [o.whole(stage) for o in outcomes], hashes
