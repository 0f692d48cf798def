"""Running the samples: in this process, a process pool or on a Dask cluster; the cache.

Each sample's result depends on the stretchcap version, the settings, its manifest entry,
its design and the bytes of its input files; :func:`hash_inputs` hashes all of them
(:func:`stretchcap._hashing.file_sha256` for the files) into the key of the sample's entry
``cache/<key>.json`` + ``.npz`` in the output folder (:mod:`.cache`: plain data, checked
before use), so a re-run recomputes only what changed. A sample's entry is written by the
process that computed it (:func:`process_and_store`), into the run's staging folder.
Progress reaches the caller through a callback (:class:`SampleProgress`); the runner draws
nothing itself.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterator
from concurrent.futures import Executor
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from stretchcap import __version__
from stretchcap._hashing import code_sha256, file_sha256
from stretchcap._output import progress_adapter
from stretchcap._processes import FORK_OR_SPAWN, process_pool, signals_deferred, terminate
from stretchcap.errors import InputReadError, StretchcapError
from stretchcap.pipeline.cache import load_entry, write_cache, write_entry, write_files
from stretchcap.pipeline.cluster import (
    ClusterChecks,
    ReadFailure,
    check_code,
    cluster_client,
    run_isolated,
    unread_sample,
)
from stretchcap.pipeline.results import AnalysisSettings, SampleFigures, SampleResult
from stretchcap.pipeline.sample import process_sample

if TYPE_CHECKING:
    from stretchcap.io.manifest import Campaign, Design, Sample

__all__ = [
    "SampleProgress",
    "ProgressCallback",
    "hash_inputs",
    "hashed_inputs",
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
        Samples this run processes (those not taken from the cache).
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
    it is gone, nothing is written).

    ``draw`` (the caller's, e.g. the report's per-sample figures) draws the sample's figures
    here too, into the result and its entry. Without ``stage`` the run writes no output (an
    analysis in memory), so they are not drawn: a third of a small sample's time, and the
    numbers are the same.

    A file that cannot be read (the file system's fault, perhaps passing) is never cached:
    the sample comes back excluded, or with ``read_errors="raise"`` (on a cluster, which
    tries another worker: :func:`~stretchcap.pipeline.cluster.run_isolated`) the error is
    raised."""
    try:
        result = process_sample(
            sample, design, settings, draw=draw if stage is not None else None, read_errors="raise"
        )
    except (InputReadError, OSError) as exc:
        if read_errors == "raise":
            raise
        return SampleResult(sample.id, sample.design, sample.view, error=str(exc))
    if stage is not None and stage.is_dir():  # gone: the run failed or was interrupted
        write_entry(stage, key, result)
    return result


_Task = tuple["Sample", "Design", AnalysisSettings, str, "Path | None", "SampleFigures | None"]
"""The arguments of :func:`process_and_store`."""


def _on_dask(
    args: list[_Task],
    scheduler: str | Any,
    done: Callable[[int, SampleResult], None],
    order: list[int],
) -> None:
    """Each sample on the cluster (``scheduler``: an address or a connected client). Only
    the sample's manifest entry travels: the worker reads its files itself."""
    if isinstance(scheduler, str):
        with _dask_client(scheduler) as client:
            _on_dask(args, client, done, order)
        return

    def failed(i: int, failures: list[ReadFailure]) -> None:
        done(i, unread_sample(args[i][0], failures))

    # a read that fails on a worker is tried on the others before the sample is excluded
    run_isolated(scheduler, process_and_store, args, done, failed, order,
                 stop=_stop_on_cluster, read_errors="raise")  # fmt: skip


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


def hashed_inputs(
    sample: Sample, design: Design, settings: AnalysisSettings, code: str | None = None
) -> tuple[str, int]:
    """:func:`hash_inputs` and the bytes of the sample's input files (its cost's measure).
    With ``code`` (the client's :func:`~stretchcap._hashing.code_sha256`), a worker running
    other code refuses (:func:`~stretchcap.pipeline.cluster.check_code`): every key holds
    the client's code fingerprint, whichever worker hashed it."""
    if code is not None:
        check_code(code)
    files = sample_files(sample)  # a frames folder listed once
    return _hash(sample, design, settings, files), sum(p.stat().st_size for p in files)


def _hash_all(
    pairs: list[tuple[Sample, Design]],
    settings: AnalysisSettings,
    client: Any = None,
    pool: Executor | None = None,
) -> list[tuple[str, int]]:
    """:func:`hashed_inputs` of each (sample, design), where the samples run: on the Dask
    ``client``'s workers, in the ``pool``, or here. Each reads the files its sample names."""
    if not pairs:
        return []
    samples, designs = (list(x) for x in zip(*pairs, strict=True))
    every = [settings] * len(pairs)
    if client is not None:  # a sample no worker can read: excluded (unread_sample)
        got: list[Any] = [None] * len(pairs)
        run_isolated(client, hashed_inputs, list(zip(samples, designs, every, strict=True)),
                     got.__setitem__, lambda i, f: got.__setitem__(i, unread_sample(samples[i], f)),
                     code=code_sha256())  # fmt: skip
        return got
    if pool is not None and len(pairs) > 1:
        return list(pool.map(hashed_inputs, samples, designs, every))
    return [hashed_inputs(*a) for a in zip(samples, designs, every, strict=True)]


def _in_pool(
    args: list[_Task],
    pool: Executor,
    done: Callable[[int, SampleResult], None],
    order: list[int],
) -> None:
    from concurrent.futures import as_completed

    with signals_deferred():  # a signal during a fork would be lost in its at-fork hooks
        futs = {pool.submit(process_and_store, *args[i]): i for i in order}
    for fut in as_completed(futs):
        done(futs[fut], fut.result())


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


def run_samples(
    jobs: list[tuple[Sample, Design]],
    settings: AnalysisSettings,
    workers: int = 1,
    scheduler: str | Any = None,
    progress: ProgressCallback | None = None,
    pool: Executor | None = None,
    keys: list[str] | None = None,
    stage: Path | None = None,
    sizes: list[int] | None = None,
    draw: SampleFigures | None = None,
) -> list[SampleResult]:
    """Process ``jobs`` (sample, design) and return their results in the order given.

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
    keys : list of str, optional
        Each job's :func:`hash_inputs` key, with ``stage``.
    stage : path, optional
        An existing folder (the run's staging cache folder) into which each sample's cache
        entry is written where it ran (:func:`process_and_store`).
    sizes : list of int, optional
        Each job's input bytes (:func:`hashed_inputs`): in a pool or on a cluster the
        largest are started first, so that no long sample is left to run alone at the end
        (longest-processing-time-first order).
    draw : callable, optional
        Draws each sample's figures where it runs, with ``stage``
        (:data:`~stretchcap.pipeline.results.SampleFigures`; :func:`process_and_store`).
    """
    if stage is not None and (keys is None or len(keys) != len(jobs)):
        raise StretchcapError("run_samples: stage needs one key a job")
    names = keys if keys is not None else [""] * len(jobs)
    args: list[_Task] = [
        (s, d, settings, k, stage, draw) for (s, d), k in zip(jobs, names, strict=True)
    ]
    results: list[SampleResult | None] = [None] * len(args)
    count = 0

    def done(i: int, result: SampleResult) -> None:
        nonlocal count
        results[i] = result
        count += 1
        if progress is not None:
            progress(SampleProgress(count, len(args), result.id))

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
            done(i, process_and_store(*a))
    return [r for r in results if r is not None]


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

    The inputs are hashed where the samples run (the pool's or the cluster's workers, each
    reading the files its sample names); the cache is looked up here, and only the samples
    not found in it are processed. With ``stage`` (an existing folder: the run's staging
    cache, which becomes ``OUT/cache``), every sample's entry is written there: by the worker
    that processed it, or here from the checked bytes of the entry it was taken from.
    ``scheduler`` is a Dask scheduler's address or a connected ``distributed.Client``.
    ``draw`` draws each processed sample's figures where it runs (:func:`process_and_store`);
    with it, a cached sample of no error that holds no figures (written by a run without
    them) is processed again, so that its figures are drawn.

    Returns
    -------
    samples : list of SampleResult
        In the manifest's order.
    hashes : dict
        Sample id → its :func:`hash_inputs` key.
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
    pairs = [(s, campaign.designs[s.design]) for s in campaign.samples]
    hashed = _hash_all(pairs, settings, client, pool if workers > 1 else None)
    jobs, job_keys, job_sizes, hashes, cached, cache_notes = [], [], [], {}, {}, {}
    for (s, design), got in zip(pairs, hashed, strict=True):
        if isinstance(got, SampleResult):  # read by no worker: excluded, never cached
            cached[s.id] = got
            continue
        key, size = got
        hashes[s.id] = key
        hit, note = (None, None) if cache_dir is None else load_entry(cache_dir, key)
        if hit is not None and draw is not None and not hit[0].figures and hit[0].error is None:
            hit = None  # cached without its figures: drawn now
        if hit is not None:
            cached[s.id] = hit[0]
            if stage is not None:
                write_files(stage, hit[1])
        else:
            jobs.append((s, design))
            job_keys.append(key)
            job_sizes.append(size)
            if note is not None:
                cache_notes[s.id] = note
    fresh = run_samples(
        jobs, settings, workers, client, progress, pool, job_keys, stage, job_sizes, draw
    )
    for r in fresh:
        if r.id in cache_notes:
            r.notes.append(cache_notes[r.id])
    by_id = {**cached, **{r.id: r for r in fresh}}
    return [by_id[s.id] for s in campaign.samples], hashes
