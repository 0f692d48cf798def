"""Many frames: :func:`measure_frames`, and the flags that need the whole sequence."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from typing import TYPE_CHECKING, NamedTuple

import cv2
import numpy as np

if TYPE_CHECKING:  # a gauging worker never imports pandas
    import pandas as pd

from stretchcap import paper
from stretchcap._output import progress_adapter
from stretchcap._processes import map_shared, start_workers, terminate
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.imaging.gauge import (
    GaugeResult,
    _check_scale,
    _orient,
    level_readings,
    measure_width,
    serious,
)
from stretchcap.imaging.tracker import ThicknessTracker
from stretchcap.io.analysis_table import roi_centre
from stretchcap.io.frames import (
    GaugeRow,
    frame_paths,
    gauge_row,
    gauge_table,
    read_gray,
    read_image,
)

__all__ = [
    "GaugedFrames",
    "ProgressCallback",
    "check_readable",
    "flag_smeared",
    "gauge_frames",
    "level_frames",
    "measure_frames",
    "systematic_column",
    "systematic_readings",
    "width_in_window",
]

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
    edge_levels: Sequence[float] = (),
) -> GaugeResult:
    """:func:`measure_width` with its window ``centre_mm`` [mm] from the frame's centre along
    the length (+ towards the bottom or right), as :func:`measure_frames` gauges a frame."""
    centre = None  # the frame's centre
    if centre_mm and image is not None:
        length = image.shape[0 if axis == "vertical" else 1]
        centre = 0.5 * (length - 1) + centre_mm * px_per_mm
    return measure_width(
        image, px_per_mm, roi_mm=roi_mm, axis=axis, roi_centre_px=centre, edge_levels=edge_levels
    )


Levels = tuple[float, ...]
"""A frame's values at :data:`~stretchcap.paper.GAUGE_EDGE_LEVELS` [mm]; empty if not asked."""


def _width_task(args: tuple[str, float, float, str, float, bool]) -> tuple[GaugeRow, Levels]:
    path, px_per_mm, roi_mm, axis, centre_mm, levels = args
    asked = paper.GAUGE_EDGE_LEVELS if levels else ()
    result = width_in_window(read_gray(path), px_per_mm, roi_mm, axis, centre_mm, asked)
    return gauge_row(path, result), result.level_values_mm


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
    at_levels: frozenset[int] = frozenset(),
) -> Iterator[tuple[GaugeRow, Levels]]:
    """Each frame's row (and its values at the edge levels, for the frames ``at_levels``) in
    order: here, or here and in ``workers`` - 1 other processes (the ``pool`` given, else
    started now and ended with the last frame)."""
    tasks = [(p, px_per_mm, roi_mm, axis, centre_mm, i in at_levels) for i, p in enumerate(paths)]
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
    at_levels: frozenset[int] = frozenset(),
) -> Iterator[tuple[GaugeRow, Levels]]:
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
            asked = paper.GAUGE_EDGE_LEVELS if i in at_levels else ()
            result = tracker.update(image, stretch, asked)
            yield gauge_row(path, result), result.level_values_mm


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
    """Gauge a series of frames, streaming them (memory does not grow with their number):
    the table of :func:`gauge_frames`, its edge levels at the default frames.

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
        Columns ``frame, width_mm, width_std_mm, rows_used, flags, width_u_mm,
        width_u_sys_mm`` (thickness: ``thickness_mm, thickness_std_mm, …, thickness_u_mm,
        thickness_u_sys_mm``); ``frame`` is the file name, ``flags`` joined by ";" and empty
        when the frame is fine (:func:`flag_smeared` adds "edge-smeared" from the whole
        sequence), ``*_u_mm`` the random part of the value's standard uncertainty
        (:attr:`~stretchcap.imaging.GaugeResult.u_mm`), ``*_u_sys_mm`` its systematic part
        (:func:`systematic_column`).

    Raises
    ------
    StretchcapError
        For a missing file, an option out of range or a stretch list of the wrong length.
    """
    return gauge_frames(
        paths, kind, px_per_mm, roi_mm, axis, workers, progress, stretches, roi_centre_mm, pool
    ).table


def check_readable(
    table: pd.DataFrame, items: Sequence[str | os.PathLike], source: object = None
) -> None:
    """Refuse a series none of whose frames could be read (each flagged ``unreadable`` in
    ``table``, :func:`measure_frames`'): an InputFileError naming ``source`` (default: the
    one folder or frame in ``items``, else the first frame) and why the first frame could
    not be read (that frame read again, alone). A series with one readable frame passes:
    its other frames are flagged, row by row."""
    flags = table["flags"] if "flags" in table else ()
    if not len(flags) or not all("unreadable" in str(f).split(";") for f in flags):
        return
    first = frame_paths(items)[0]
    try:
        read_image(first)
        cause = "not decoded"  # pragma: no cover - it failed a moment ago
    except InputFileError as exc:
        cause = exc.reason
    if source is None:
        source = items[0] if len(items) == 1 else first
    raise InputFileError(
        source,
        f"none of its {len(flags)} frame(s) could be read (the first, {first.name}: {cause})",
    )


class GaugedFrames(NamedTuple):
    """What :func:`gauge_frames` returns."""

    table: pd.DataFrame
    """The table of :func:`measure_frames`."""
    levels: dict[int, Levels]
    """Frame index → its values at :data:`~stretchcap.paper.GAUGE_EDGE_LEVELS` [mm], for
    the frames measured at the levels."""


def level_frames(n: int, count: int = paper.GAUGE_SYS_FRAMES) -> list[int]:
    """The indices of at most ``count`` of ``n`` frames, evenly spread, first and last
    included: where :func:`gauge_frames` measures the edge levels by default."""
    return sorted({int(i) for i in np.linspace(0, n - 1, min(count, n)).round()}) if n else []


def gauge_frames(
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
    at_levels: Sequence[int] | None = None,
) -> GaugedFrames:
    """:func:`measure_frames`, and each of the frames ``at_levels`` (indices into the frames;
    default :func:`level_frames`, at most :data:`~stretchcap.paper.GAUGE_SYS_FRAMES`) also
    measured with its edges at each of :data:`~stretchcap.paper.GAUGE_EDGE_LEVELS`, in the
    same pass (no frame is read twice). The parameters are those of :func:`measure_frames`.

    Raises
    ------
    StretchcapError
        As :func:`measure_frames`; for more than ``GAUGE_SYS_FRAMES`` or out-of-range
        ``at_levels``.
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
    chosen = level_frames(len(files)) if at_levels is None else sorted({int(i) for i in at_levels})
    if len(chosen) > paper.GAUGE_SYS_FRAMES or any(not 0 <= i < len(files) for i in chosen):
        raise StretchcapError(
            f"at_levels {chosen!r}: at most {paper.GAUGE_SYS_FRAMES} indices of the "
            f"{len(files)} frames"
        )
    at = frozenset(chosen)
    if kind == "width":
        rows = _width_rows(files, px_per_mm, roi_mm, axis, workers, roi_centre_mm, pool, at)
    else:
        rows = _thickness_rows(files, px_per_mm, roi_mm, axis, workers, stretches, at)
    done = list(_reporting(rows, len(files), _callback(progress)))
    table_rows = flag_smeared([row for row, _ in done])
    levels = {i: done[i][1] for i in chosen if done[i][1]}
    values = np.array([row[1] for row in table_rows], dtype=float)
    knots = {i: v for i, v in levels.items() if not serious(table_rows[i][4])}  # as analyze
    return GaugedFrames(gauge_table(kind, table_rows, systematic_column(values, knots)), levels)


def systematic_readings(values: np.ndarray, levels: dict[int, Levels]) -> np.ndarray:
    """Each frame's value and the readings its edge levels give [mm]: the one definition of
    the gauge's systematic part, which ``measure``'s ``*_u_sys_mm`` (:func:`systematic_column`)
    and ``analyze``'s u_sys(ν) (:mod:`stretchcap.pipeline.sample`) both take.

    On the frames measured at the levels (``levels``: index → values at
    :data:`~stretchcap.paper.GAUGE_EDGE_LEVELS` [mm]) the readings are those values'
    :func:`~.gauge.level_readings`; on every frame, each reading's ratio to the value is
    interpolated linearly over the value itself between those frames (held beyond the
    ends). The value, not the frame index or the strain: what moves the readings apart is
    the edge's shape, which changes with the deformation that the value follows, on a pull
    and on every cycle of a cyclic test alike, and ``measure`` knows no strain.

    Returns
    -------
    ndarray, shape (n, 1 + r)
        Column 0 the value, then the ``r`` readings; NaN where the value is NaN, and only
        column 0 where no frame was measured at the levels.
    """
    values = np.asarray(values, dtype=float)
    known = sorted((values[i], i) for i, v in levels.items()
                   if len(v) and np.isfinite(values[i]) and values[i] > 0)  # fmt: skip
    if not known:
        return values[:, None].copy()
    at = np.array([v for v, _ in known])
    ratios = np.array([level_readings(levels[i], paper.GAUGE_EDGE_LEVELS) / v for v, i in known])
    ok = np.isfinite(ratios)
    cols = [np.interp(values, at[ok[:, j]], ratios[ok[:, j], j])
            for j in range(ratios.shape[1]) if ok[:, j].any()]  # fmt: skip
    return np.column_stack([values, *(c * values for c in cols)])


def systematic_column(values: np.ndarray, levels: dict[int, Levels]) -> np.ndarray:
    """Each frame's systematic standard uncertainty [mm]: half the range of its
    :func:`systematic_readings` (as :func:`~.gauge.systematic_u` of the frame's value and
    its :func:`~.gauge.level_readings`, on the frames measured at the levels). NaN where no
    frame was measured at the levels or the value is NaN."""
    readings = systematic_readings(values, levels)
    if readings.shape[1] < 2:
        return np.full(readings.shape[0], np.nan)
    with np.errstate(invalid="ignore"):
        return 0.5 * (readings.max(axis=1) - readings.min(axis=1))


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
    rows: Iterator[tuple[GaugeRow, Levels]], total: int, progress: ProgressCallback | None
) -> Iterator[tuple[GaugeRow, Levels]]:
    """The rows, calling ``progress(done, total)`` before the first and after each."""
    if progress is None:
        yield from rows
        return
    progress(0, total)
    for done, row in enumerate(rows, start=1):
        yield row
        progress(done, total)
