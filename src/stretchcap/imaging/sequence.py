"""Many frames: :func:`measure_frames`, and the flags that need the whole sequence."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from typing import TYPE_CHECKING

import cv2
import numpy as np

if TYPE_CHECKING:  # a gauging worker never imports pandas
    import pandas as pd

from stretchcap._output import progress_adapter
from stretchcap._processes import map_shared, start_workers, terminate
from stretchcap.errors import StretchcapError
from stretchcap.imaging.gauge import GaugeResult, _check_scale, _orient, measure_width
from stretchcap.imaging.tracker import ThicknessTracker
from stretchcap.io.analysis_table import roi_centre
from stretchcap.io.frames import GaugeRow, frame_paths, gauge_row, gauge_table, read_gray

__all__ = ["ProgressCallback", "flag_smeared", "measure_frames", "width_in_window"]

ProgressCallback = Callable[[int, int], None]
"""``progress(done, total)``: frames gauged so far and in all."""

# ---------------------------------------------------------------------------------------------
# many frames


def width_in_window(
    image: np.ndarray | None,
    px_per_mm: float,
    roi_mm: float,
    axis: str = "vertical",
    centre_mm: float = 0.0,
) -> GaugeResult:
    """:func:`measure_width` with its window ``centre_mm`` [mm] from the frame's centre along
    the length (+ towards the bottom or right), as :func:`measure_frames` gauges a frame."""
    centre = None  # the frame's centre
    if centre_mm and image is not None:
        length = image.shape[0 if axis == "vertical" else 1]
        centre = 0.5 * (length - 1) + centre_mm * px_per_mm
    return measure_width(image, px_per_mm, roi_mm=roi_mm, axis=axis, roi_centre_px=centre)


def _width_task(args: tuple[str, float, float, str, float]) -> GaugeRow:
    path, px_per_mm, roi_mm, axis, centre_mm = args
    return gauge_row(path, width_in_window(read_gray(path), px_per_mm, roi_mm, axis, centre_mm))


def _worker_init() -> None:
    """A gauging worker's set-up (:func:`stretchcap._processes.start_workers`): one OpenCV
    thread, the worker being one of several processes."""
    cv2.setNumThreads(1)


WORKER_INIT = f"{__name__}:_worker_init"
"""The ``initializer`` of :func:`stretchcap._processes.start_workers` for gauging workers."""


def _width_rows(
    paths: list[str],
    px_per_mm: float,
    roi_mm: float,
    axis: str,
    workers: int,
    centre_mm: float,
    pool: Executor | None,
) -> Iterator[GaugeRow]:
    """Each frame's row in order: here, or here and in ``workers`` - 1 other processes (the
    ``pool`` given, else started now and ended with the last frame)."""
    tasks = [(p, px_per_mm, roi_mm, axis, centre_mm) for p in paths]
    if workers == 1 or len(tasks) < 2:
        yield from map(_width_task, tasks)
        return
    own = pool is None
    if pool is None:  # fresh interpreters: never a fork of this process's OpenCV/BLAS threads
        pool = start_workers(workers - 1, WORKER_INIT)
    try:
        yield from map_shared(_width_task, tasks, pool, workers - 1)
    finally:
        if own:
            terminate(pool)  # idle by now, or still starting on a short series


def _thickness_rows(
    paths: list[str],
    px_per_mm: float,
    roi_mm: float,
    axis: str,
    workers: int,
    stretches: Sequence[float] | None,
) -> Iterator[GaugeRow]:
    """Decode ahead in threads (at most 2 × workers frames in memory), track in order."""
    tracker = ThicknessTracker(px_per_mm, roi_mm, axis)
    depth = 2 * workers
    with ThreadPoolExecutor(max_workers=workers) as pool:
        pending = {i: pool.submit(read_gray, p) for i, p in enumerate(paths[:depth])}
        for i, path in enumerate(paths):
            image = pending.pop(i).result()  # the frame is freed once used
            if i + depth < len(paths):
                pending[i + depth] = pool.submit(read_gray, paths[i + depth])
            stretch = None if stretches is None else float(stretches[i])
            yield gauge_row(path, tracker.update(image, stretch))


def measure_frames(
    paths: Iterable[str | os.PathLike],
    kind: str = "width",
    px_per_mm: float = 1.0,
    roi_mm: float = 40.0,
    axis: str = "vertical",
    workers: int = 2,
    progress: ProgressCallback | None = None,
    stretches: Sequence[float] | None = None,
    roi_centre_mm: float = 0.0,
    pool: Executor | None = None,
) -> pd.DataFrame:
    """Gauge a series of frames, streaming them (memory does not grow with their number).

    Parameters
    ----------
    paths : iterable of path-like
        Frame files (PNG, TIFF); folders are expanded by :func:`frame_paths`.
    kind : {"width", "thickness"}
        :func:`measure_width` per frame (in ``workers`` processes: this one and
        ``workers`` - 1 others, sharing the frames), or
        :class:`ThicknessTracker` over the frames in order (decoding in ``workers`` threads).
    px_per_mm : float
        Scale [px/mm].
    roi_mm : float
        Length of the region along the sample [mm].
    axis : {"vertical", "horizontal"}
        Direction of the sample's length in the frames.
    workers : int
        Processes (width) or decoding threads (thickness); 1 runs in this process. The
        other width processes are fresh interpreters, which import the calling script
        again: a script that calls this with ``workers`` > 1 keeps its own work under
        ``if __name__ == "__main__":``.
    progress : callable, optional
        ``progress(done, total)``, called with 0 before the first frame and after each
        frame (the CLI draws its bar from it).
    stretches : sequence of float, optional
        Axial stretch λ of the sample at each frame (thickness tracking) [-].
    roi_centre_mm : float, default 0
        Centre of the width's region along the sample, from the frame's centre [mm]:
        positive towards the frame's bottom (``axis`` vertical) or right (horizontal). The
        thickness tracker follows the material and takes none (0 only); checked by
        :func:`stretchcap.io.analysis_table.roi_centre`, as the manifest's
        ``width_roi_centre_mm``.
    pool : Executor, optional
        Width with ``workers`` > 1: the ``workers`` - 1 processes that gauge beside this one,
        started earlier by the caller (``stretchcap measure`` starts them before its own
        imports, :func:`stretchcap._processes.start_workers` with :data:`WORKER_INIT`) and
        left running; without it they are started here and ended at the last frame.

    Returns
    -------
    DataFrame
        Columns ``frame, width_mm, width_std_mm, rows_used, flags, width_u_mm`` (thickness:
        ``thickness_mm, thickness_std_mm, …, thickness_u_mm``); ``frame`` is the file name,
        ``flags`` joined by ";" and empty when the frame is fine (:func:`flag_smeared` adds
        "edge-smeared" from the whole sequence), ``*_u_mm`` the value's standard uncertainty
        (:attr:`~stretchcap.imaging.GaugeResult.u_mm`).

    Raises
    ------
    StretchcapError
        For a missing file, an option out of range or a stretch list of the wrong length.
    """
    if kind not in ("width", "thickness"):
        raise StretchcapError(f"kind {kind!r}: expected width or thickness")
    _check_scale(px_per_mm, roi_mm)
    _orient(np.empty((1, 1)), axis)
    roi_centre_mm = roi_centre(kind, roi_centre_mm)
    if not (isinstance(workers, int | np.integer) and workers >= 1):
        raise StretchcapError(f"workers = {workers!r}: must be an integer >= 1")
    files = [str(p) for p in frame_paths(paths)]
    if stretches is not None and len(stretches) != len(files):
        raise StretchcapError(f"stretches: {len(stretches)} values for {len(files)} frames")
    if kind == "width":
        rows = _width_rows(files, px_per_mm, roi_mm, axis, workers, roi_centre_mm, pool)
    else:
        rows = _thickness_rows(files, px_per_mm, roi_mm, axis, workers, stretches)
    return gauge_table(kind, flag_smeared(list(_reporting(rows, len(files), _callback(progress)))))


def flag_smeared(rows: Sequence[GaugeRow]) -> list[GaugeRow]:
    """Add "edge-smeared" to the frames whose edge profile is broken, judged in the sequence.

    A frame's rows scatter about their mean width by ``std`` (a cracked, torn or smeared edge
    wanders along the length); a frame whose scatter exceeds
    :data:`~stretchcap.paper.GAUGE_SMEAR_SCATTER_RATIO` × the median scatter of the
    sequence's measured frames is flagged (with at least
    :data:`~stretchcap.paper.GAUGE_SMEAR_MIN_FRAMES` measured frames; fewer are not judged).
    Its value is kept; the flag is not informational, so the pipeline leaves the frame out.
    """
    from stretchcap.paper import GAUGE_SMEAR_MIN_FRAMES, GAUGE_SMEAR_SCATTER_RATIO

    scatter = np.array([r[2] for r in rows], dtype=float)
    measured = np.isfinite(scatter) & np.isfinite([r[1] for r in rows])
    if measured.sum() < GAUGE_SMEAR_MIN_FRAMES:
        return list(rows)
    limit = GAUGE_SMEAR_SCATTER_RATIO * float(np.median(scatter[measured]))
    out = []
    for row, s, ok in zip(rows, scatter, measured, strict=True):
        if ok and s > limit:
            flags = ";".join(filter(None, [row[4], "edge-smeared"]))
            row = (*row[:4], flags, *row[5:])
        out.append(row)
    return out


def _callback(progress: ProgressCallback | None) -> ProgressCallback | None:
    """The progress callback of :func:`measure_frames`: None or a callable."""
    return progress_adapter(progress, "(done, total) pair")


def _reporting(
    rows: Iterator[GaugeRow], total: int, progress: ProgressCallback | None
) -> Iterator[GaugeRow]:
    """The rows, calling ``progress(done, total)`` before the first and after each."""
    if progress is None:
        yield from rows
        return
    progress(0, total)
    for done, row in enumerate(rows, start=1):
        yield row
        progress(done, total)
