"""stretchcap.pipeline.runner: progress callbacks (the cache: tests/test_trust_cache.py)."""

import pytest

from stretchcap.errors import StretchcapError
from stretchcap.pipeline.runner import SampleProgress, progress_callback


def test_progress_callback_forms():
    assert progress_callback(None) is None
    events: list[SampleProgress] = []
    assert progress_callback(events.append) == events.append
    for bad in ("yes", True, False):  # the old bool flag is gone: a callable or None
        with pytest.raises(StretchcapError, match="progress = .*expected a callable"):
            progress_callback(bad)


@pytest.mark.slow
def test_dask_local_cluster_of_two_processes_gives_the_local_result(tmp_path):
    """Issue 13 item 7: a distributed.LocalCluster of 2 worker processes (1 thread each)
    analyzes a campaign to the same results.json, tables and cache entries as the local
    run, with each sample's task (hashing and processing) and the figures on the cluster's
    workers, and no separate hashing task (issue 27 item 3)."""
    distributed = pytest.importorskip("distributed")
    import json

    import pandas as pd

    from stretchcap.report import analyze
    from stretchcap.virtual_lab import simulate_campaign

    lab = simulate_campaign(tmp_path / "lab", designs=["standard"], samples=3, frame_scale=0.5)
    analyze(lab, tmp_path / "local", workers=1, sample_figures="all")  # every figure drawn
    with (
        distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
        distributed.get_task_stream(client) as stream,
    ):
        analyze(lab, tmp_path / "dask", scheduler=client, sample_figures="all")
    ran = {str(task["key"]).split("-")[0] for task in stream.data}
    # the samples (each hashed, processed and its cache entry written by one task) and the
    # figures ran on the cluster
    assert {"run_sample", "_draw_to_files", "_draw_sample_nu"} <= ran
    assert "hashed_inputs" not in ran
    local, dask = (
        json.loads((tmp_path / d / "results.json").read_text()) for d in ("local", "dask")
    )
    assert dask == local
    for name in ("poisson", "capacitance", "models"):
        pd.testing.assert_frame_equal(
            pd.read_csv(tmp_path / "dask" / f"{name}.csv"),
            pd.read_csv(tmp_path / "local" / f"{name}.csv"),
        )
    # the cache entries the cluster's workers wrote are the local run's, file for file
    assert _cache_files(tmp_path / "dask") == _cache_files(tmp_path / "local")


def _cache_files(out):
    return {p.name: p.read_bytes() for p in sorted((out / "cache").iterdir())}


@pytest.mark.slow
def test_cache_entries_are_written_by_the_workers_that_ran_the_samples(tmp_path, monkeypatch):
    """Issue 13 item 7: each sample's cache entry is written where it ran (the pool's
    workers), into the run's staging folder; the client writes none. A rerun takes the
    entries and writes the checked bytes into the new output folder."""
    import os

    from stretchcap.pipeline import runner
    from stretchcap.pipeline.cache import store_entry
    from stretchcap.report import analyze
    from stretchcap.virtual_lab import simulate_campaign

    lab = simulate_campaign(tmp_path / "lab", designs=["standard"], samples=3, frame_scale=0.3)
    writers = tmp_path / "writers"
    writers.mkdir()
    client = os.getpid()

    def recording(folder, key, result):  # the pool's workers are forks: they run this too
        assert folder.name == "cache" and folder.parent.name.startswith(".out.")
        (writers / key).write_text(str(os.getpid()))
        return store_entry(folder, key, result)

    monkeypatch.setattr(runner, "store_entry", recording)
    first = analyze(lab, tmp_path / "out", workers=2)
    keys = first.results["input_hashes"]
    pids = {k: int((writers / k).read_text()) for k in keys.values()}
    assert set(pids) == set(keys.values())
    assert client not in pids.values()  # every entry written by a worker
    before = _cache_files(tmp_path / "out")
    assert {f"{k}.json" for k in keys.values()} <= set(before)
    for f in writers.iterdir():
        f.unlink()
    second = analyze(lab, tmp_path / "out", workers=2, force=True)
    assert not list(writers.iterdir())  # nothing recomputed, nothing written by a worker
    assert second.results["input_hashes"] == keys
    assert _cache_files(tmp_path / "out") == before  # the checked bytes, carried over


def test_each_file_is_hashed_once_by_the_worker_that_processes_its_sample(
    small_campaign, tmp_path, monkeypatch
):
    """Issue 27 item 3: one task a sample hashes its files and processes it, in the same
    worker (the pool's forks); the client hashes no file, and no file is hashed twice. A
    rerun's tasks take every sample from the cache, hashing each file once again."""
    import os

    from stretchcap.pipeline import analyze, runner
    from stretchcap.pipeline.cache import store_entry

    log = tmp_path / "log"
    real_sha, client = runner.file_sha256, os.getpid()

    def hashing(path):  # the pool's workers are forks: they run this too
        with open(log, "a") as f:
            f.write(f"hash {os.getpid()} {path}\n")
        return real_sha(path)

    def writing(folder, key, result):
        with open(log, "a") as f:
            f.write(f"entry {os.getpid()} {result.id}\n")
        return store_entry(folder, key, result)

    monkeypatch.setattr(runner, "file_sha256", hashing)
    monkeypatch.setattr(runner, "store_entry", writing)
    first = analyze(small_campaign, tmp_path / "out", workers=2)
    rows = [line.split(" ", 2) for line in log.read_text().splitlines()]
    hashed = [(int(pid), path) for what, pid, path in rows if what == "hash"]
    entries = {sid: int(pid) for what, pid, sid in rows if what == "entry"}
    assert client not in {pid for pid, _ in hashed} | set(entries.values())
    paths = [path for _, path in hashed]
    assert len(paths) == len(set(paths))  # every file hashed once
    for s in first.samples:  # each sample's files hashed where its entry was written
        mine = {pid for pid, path in hashed if path in {str(f) for f in runner.sample_files(
            next(x for x in _samples(small_campaign) if x.id == s.id))}}  # fmt: skip
        assert mine == {entries[s.id]}
    log.unlink()
    again = analyze(small_campaign, tmp_path / "out", workers=2, force=True)
    rows = [line.split(" ", 2) for line in log.read_text().splitlines()]
    assert sorted(p for what, _, p in rows if what == "hash") == sorted(paths)
    assert not [r for r in rows if r[0] == "entry"]  # nothing processed again
    assert again.results["input_hashes"] == first.results["input_hashes"]


def _samples(campaign_folder):
    from stretchcap.io import read_manifest

    return read_manifest(campaign_folder)[0].samples


def test_cache_key_follows_the_reading_format_and_interval(tmp_path):
    """A sample's LCR interval or format changes its cache key; moving the folder does not."""
    import dataclasses

    from stretchcap.io import read_manifest
    from stretchcap.pipeline.results import AnalysisSettings
    from stretchcap.pipeline.runner import hash_inputs
    from stretchcap.virtual_lab import simulate_campaign

    campaign = simulate_campaign(
        tmp_path / "c", designs=["half-thickness"], samples=1, seed=2, workers=1
    )
    manifest, _ = read_manifest(campaign)
    sample, design = manifest.samples[0], manifest.designs["half-thickness"]
    key = hash_inputs(sample, design, AnalysisSettings())
    timed = dataclasses.replace(sample, lcr_interval_s=0.05)
    assert hash_inputs(timed, design, AnalysisSettings()) != key
    moved = simulate_campaign(
        tmp_path / "elsewhere", designs=["half-thickness"], samples=1, seed=2, workers=1
    )
    again, _ = read_manifest(moved)
    assert hash_inputs(again.samples[0], again.designs["half-thickness"], AnalysisSettings()) == key


def test_cache_key_follows_a_video_and_the_code(tmp_path, monkeypatch):
    """A sample whose frames are a video file: the video's bytes are in its key; so is the
    code (a result from other code is never served)."""
    import dataclasses

    from stretchcap import _hashing
    from stretchcap.io import read_manifest
    from stretchcap.pipeline.results import AnalysisSettings
    from stretchcap.pipeline.runner import hash_inputs
    from stretchcap.virtual_lab import simulate_campaign

    campaign = simulate_campaign(
        tmp_path / "c", designs=["half-thickness"], samples=1, seed=2, workers=1
    )
    manifest, _ = read_manifest(campaign)
    design = manifest.designs["half-thickness"]
    video = tmp_path / "run.avi"
    video.write_bytes(b"one video")
    sample = dataclasses.replace(manifest.samples[0], frames=video)
    key = hash_inputs(sample, design, AnalysisSettings())
    video.write_bytes(b"another video")
    assert hash_inputs(sample, design, AnalysisSettings()) != key
    changed = hash_inputs(sample, design, AnalysisSettings())
    monkeypatch.setattr(_hashing, "code_sha256", lambda: "other code")
    monkeypatch.setattr("stretchcap.pipeline.runner.code_sha256", lambda: "other code")
    assert hash_inputs(sample, design, AnalysisSettings()) != changed


def test_analyze_refuses_an_output_folder_that_holds_the_campaign(tmp_path, capsys):
    """`analyze EXP --out EXP --force` would replace the raw data: refused, nothing lost."""
    from stretchcap.cli import main
    from stretchcap.virtual_lab import simulate_campaign

    campaign = simulate_campaign(
        tmp_path / "c", designs=["half-thickness"], samples=1, seed=2, workers=1
    )
    before = sorted(p.relative_to(campaign) for p in campaign.rglob("*"))
    for out in (campaign, tmp_path, campaign / "half-thickness-1"):
        assert main(["analyze", str(campaign), "--out", str(out), "--force"]) == 2
        assert "holds the campaign's input" in capsys.readouterr().err
    assert sorted(p.relative_to(campaign) for p in campaign.rglob("*")) == before


def test_a_malformed_scheduler_address_is_one_clear_line(tmp_path, capsys):
    pytest.importorskip("distributed")
    from stretchcap.cli import main
    from stretchcap.virtual_lab import simulate_campaign

    campaign = simulate_campaign(
        tmp_path / "c", designs=["half-thickness"], samples=1, seed=2, workers=1
    )
    code = main(["analyze", str(campaign), "--out", str(tmp_path / "r"), "--scheduler", "nope"])
    assert code == 2 and "scheduler 'nope': cannot connect" in capsys.readouterr().err


@pytest.mark.slow
def test_inputs_hashed_in_the_pool_and_designs_summarized_there_give_the_serial_result(
    tmp_path,
):
    """Issue 13 item 1: hashing in the workers (each reading its sample's files, in the
    sample's own task) and the measured designs summarized side by side in the pool change
    nothing in the result; the sizes that order the samples are the files' bytes."""
    import json

    from stretchcap.io import read_manifest
    from stretchcap.pipeline import AnalysisSettings
    from stretchcap.pipeline.runner import (
        hash_inputs,
        input_bytes,
        run_samples,
        sample_files,
        worker_pool,
    )
    from stretchcap.report import analyze
    from stretchcap.virtual_lab import simulate_campaign

    lab = simulate_campaign(
        tmp_path / "lab", designs=["standard", "half-width"], samples=2, frame_scale=0.3, seed=4
    )
    campaign, _ = read_manifest(lab)
    pairs = [(s, campaign.designs[s.design]) for s in campaign.samples]
    settings = AnalysisSettings()
    with worker_pool(2) as pool:
        pooled = [o.key for o in run_samples(pairs, settings, pool=pool)]
    assert pooled == [hash_inputs(s, d, settings) for s, d in pairs]
    sizes = [input_bytes(s) for s, _ in pairs]
    assert sizes == [sum(f.stat().st_size for f in sample_files(s)) for s, _ in pairs]
    one = analyze(lab, tmp_path / "one", workers=1).results
    two = analyze(lab, tmp_path / "two", workers=2).results
    assert json.dumps(two, sort_keys=True) == json.dumps(one, sort_keys=True)
    assert two["input_hashes"] == dict(zip([s.id for s in campaign.samples], pooled, strict=True))


@pytest.mark.slow  # three samples processed for real in a one-thread pool
def test_the_largest_samples_start_first_and_results_keep_the_manifest_order(tmp_path):
    """Longest-processing-time-first: in a pool the samples are submitted by decreasing
    input bytes; the results come back in the order of the jobs."""
    from concurrent.futures import ThreadPoolExecutor

    from stretchcap.io import read_manifest
    from stretchcap.pipeline import AnalysisSettings, runner
    from stretchcap.virtual_lab import simulate_campaign

    lab = simulate_campaign(tmp_path / "lab", designs=["standard"], samples=3, frame_scale=0.3)
    campaign, _ = read_manifest(lab)
    jobs = [(s, campaign.designs[s.design]) for s in campaign.samples]
    submitted = []

    class Recording(ThreadPoolExecutor):
        def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
            submitted.append(args[0].id)
            return super().submit(fn, *args, **kwargs)

    with Recording(1) as pool:
        out = runner.run_samples(jobs, AnalysisSettings(), pool=pool, sizes=[5, 30, 10])
    assert submitted == [jobs[1][0].id, jobs[2][0].id, jobs[0][0].id]
    assert [o.result.id for o in out] == [s.id for s, _ in jobs]


@pytest.mark.slow
def test_a_failed_run_on_dask_waits_for_its_running_samples_and_leaves_nothing(
    tmp_path, monkeypatch
):
    """A sample that fails on the cluster fails the run; the samples not started are
    cancelled, those running (which write into the staging folder) are waited for, and no
    temporary folder is left, nor the output folder made."""
    distributed = pytest.importorskip("distributed")
    import threading
    import time

    from stretchcap.pipeline import runner
    from stretchcap.report import analyze
    from stretchcap.virtual_lab import simulate_campaign

    lab = simulate_campaign(tmp_path / "lab", designs=["standard"], samples=4, frame_scale=0.3)
    real = runner.process_sample
    ended: list[float] = []
    lock = threading.Lock()

    def flaky(sample, design, settings, **options):  # the cluster's workers are threads here
        if sample.id.endswith("-1"):
            raise RuntimeError("a sample that crashed")
        time.sleep(1.0)
        result = real(sample, design, settings, **options)
        with lock:
            ended.append(time.monotonic())
        return result

    monkeypatch.setattr(runner, "process_sample", flaky)
    out = tmp_path / "out"
    with (
        distributed.LocalCluster(
            n_workers=2, processes=False, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        with pytest.raises(RuntimeError, match="crashed"):
            analyze(lab, out, scheduler=client)
        failed = time.monotonic()
        time.sleep(1.5)  # anything still running would end (and write) now
    assert ended and all(t <= failed for t in ended)  # the running samples were waited for
    assert not out.exists()
    assert not list(tmp_path.glob(".out.*"))


def test_a_file_that_cannot_be_read_is_excluded_but_never_cached(small_campaign, tmp_path):
    """Issue 27 item 2: a read that fails (the file system's fault, perhaps passing) gives
    an excluded sample and no cache entry; a file that is read but is no tensile log is
    excluded and cached, as before."""
    import dataclasses

    from stretchcap.io import read_manifest
    from stretchcap.pipeline import AnalysisSettings
    from stretchcap.pipeline.runner import process_and_store

    campaign, _ = read_manifest(small_campaign)
    sample = campaign.samples[0]
    design, settings = campaign.designs[sample.design], AnalysisSettings()
    stage = tmp_path / "stage"
    stage.mkdir()
    gone = dataclasses.replace(sample, tensile=tmp_path / "unmounted" / "tensile.csv")
    result = process_and_store(gone, design, settings, "k1", stage)
    assert result.error is not None and "cannot read" in result.error
    assert list(stage.iterdir()) == []
    garbage = tmp_path / "tensile.csv"
    garbage.write_bytes(b"\x00\x01 not a tensile log")
    bad = dataclasses.replace(sample, tensile=garbage)
    result = process_and_store(bad, design, settings, "k2", stage)
    assert result.error is not None
    assert {p.name for p in stage.iterdir()} >= {"k2.json"}


def _undrawable(trace, sample):
    raise ValueError("no axes for these readings")  # as a figure that cannot be drawn


def _unreadable(trace, sample):
    raise FileNotFoundError(2, "No such file or directory", "frame_0001.png")  # passing?


def test_figures_that_cannot_be_drawn_are_not_redrawn_on_every_run(small_campaign, tmp_path):
    """Review: an entry whose figures could not be drawn from its inputs is served by the
    next run with its note (it was processed again on every run); one whose drawing could
    not read a file (perhaps passing) is processed again, so that its figures are drawn."""
    from stretchcap.pipeline import AnalysisSettings
    from stretchcap.pipeline.runner import run_sample

    sample = _samples(small_campaign)[0]
    design = read_design(small_campaign, sample)
    settings = AnalysisSettings()
    stages = [tmp_path / str(i) for i in range(3)]
    for stage in stages:
        stage.mkdir()
    first = run_sample(sample, design, settings, None, stages[0], _undrawable)
    assert not first.cached and first.result.drawn and not first.result.figures
    note = "the report's per-sample figures were not drawn (no axes for these readings)"
    assert note in first.result.notes
    again = run_sample(sample, design, settings, stages[0], stages[1], _undrawable)
    assert again.cached and again.key == first.key and again.result.notes == first.result.notes
    assert {p.name for p in stages[1].iterdir()} == {p.name for p in stages[0].iterdir()}
    passing = run_sample(sample, design, settings, None, stages[2], _unreadable)
    assert not passing.result.drawn and not passing.result.figures
    retried = run_sample(sample, design, settings, stages[2], stages[2], _undrawable)
    assert not retried.cached and retried.result.drawn


def read_design(campaign_folder, sample):
    from stretchcap.io import read_manifest

    return read_manifest(campaign_folder)[0].designs[sample.design]


# --- which samples' figures are drawn (issue 27 item 8: ``--sample-figures``) -------------


def _cheap_writer(which):
    """The report's writer with its policy ``which`` and a drawing of a few bytes (what is
    tested is which samples are drawn, not matplotlib)."""
    from stretchcap.pipeline.figure_cache import PNG_SIGNATURE
    from stretchcap.pipeline.outputs import SampleDrawing
    from stretchcap.report.writer import ReportWriter

    class Cheap(ReportWriter):
        def draw_sample(self, trace, sample):
            return {"sync": PNG_SIGNATURE + sample.encode()}

    return SampleDrawing(Cheap(sample_figures=which))


def test_flagged_draws_a_flagged_samples_figures_in_its_worker_and_not_a_clean_ones(
    small_campaign, tmp_path
):
    """The default (``flagged``) draws the figures of a sample whose analysis noted
    something (here an acquisition cut short), decided where the sample ran, and none for
    a clean one, which says so (``figures_skipped``) and whose entry holds no figure."""
    import dataclasses

    from stretchcap.pipeline import AnalysisSettings
    from stretchcap.pipeline.runner import run_sample

    clean = _samples(small_campaign)[0]
    cut = dataclasses.replace(clean, status="incomplete")  # a note: flagged
    design, settings = read_design(small_campaign, clean), AnalysisSettings()
    stage = tmp_path / "stage"
    stage.mkdir()
    draw = _cheap_writer("flagged")
    plain = run_sample(clean, design, settings, None, stage, draw).result
    assert not plain.flagged and plain.figures_skipped and not plain.drawn
    assert dict(plain.figures) == {} and not list(stage.glob("*.png"))
    noted = run_sample(cut, design, settings, None, stage, draw).result
    assert noted.flagged and "acquisition incomplete" in noted.notes[0]
    assert noted.drawn and not noted.figures_skipped and set(noted.figures) == {"sync"}
    assert [p.name.split(".")[1] for p in stage.glob("*.png")] == ["sync"]


def test_all_after_flagged_draws_what_the_cached_run_left_out(small_campaign, tmp_path):
    """A cached run of ``flagged`` is served as it is to ``flagged`` (no figure), and to
    ``all`` the clean sample is processed again and drawn: no stale "no figures"; ``none``
    serves the entry of ``all`` as it is (its figures were drawn already)."""
    from stretchcap.pipeline import AnalysisSettings
    from stretchcap.pipeline.runner import run_sample

    sample = _samples(small_campaign)[0]
    design, settings = read_design(small_campaign, sample), AnalysisSettings()
    stages = [tmp_path / str(i) for i in range(4)]
    for stage in stages:
        stage.mkdir()
    first = run_sample(sample, design, settings, None, stages[0], _cheap_writer("flagged"))
    again = run_sample(sample, design, settings, stages[0], stages[1], _cheap_writer("flagged"))
    assert again.cached and again.result.figures_skipped and not again.result.figures
    every = run_sample(sample, design, settings, stages[1], stages[2], _cheap_writer("all"))
    assert not every.cached and every.key == first.key
    assert every.result.drawn and not every.result.figures_skipped
    assert set(every.result.figures) == {"sync"} and every.result.figures["sync"].endswith(b"1")
    none = run_sample(sample, design, settings, stages[2], stages[3], _cheap_writer("none"))
    assert none.cached and not none.result.figures_skipped and set(none.result.figures) == {"sync"}
