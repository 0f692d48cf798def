"""The report's figure files: every paper figure as PNG and SVG, drawn only when changed.

:func:`write_figures` writes ``figures/<name>.png`` (:data:`PNG_DPI`) and ``.svg`` (text kept
as text), taking a figure from the earlier run's folder when its key (what it shows) is the
same and its files are the ones that run wrote (:func:`~stretchcap.pipeline.figure_cache.reuse_figure`:
regular files, not links, with the recorded SHA-256), so that an unchanged rerun never
imports matplotlib (issue 13). Each figure is drawn from what it shows alone
(:meth:`~stretchcap.report.figures.ReportFigure.inputs`: its designs' rows of the tables it
reads), which is what a pool's or a cluster's task is sent and what its key hashes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, TypeVar

from stretchcap._output import safe_file_names
from stretchcap._processes import signals_deferred
from stretchcap.pipeline.figure_cache import (
    FIGURE_CACHE,
    cache_record,
    cached_figures,
    figure_keys,
    reuse_figure,
)
from stretchcap.pipeline.results import VIEW_DIRECTION
from stretchcap.report._plot import PNG_DPI, _rows, drop_titles, png_bytes, save_svg
from stretchcap.report.data import FigureData
from stretchcap.report.figures import REPORT_FIGURES, figures_for

__all__ = [
    "SAMPLES_DIR",
    "Drawing",
    "start_figures",
    "start_sample_figures",
    "write_figures",
    "write_sample_figures",
]

P = TypeVar("P")


@dataclass
class Drawing(Generic[P]):
    """A folder's figures, some perhaps still being drawn in a pool: :meth:`done` waits for
    them (a figure that failed raises there), then writes the folder's ``.cache.json``."""

    paths: P
    pending: list[Future[None]]
    cache_file: Path
    entries: Mapping[str, tuple[str, Sequence[Path]]]  # name → (key, its files): cache_record

    def done(self) -> P:
        """Every figure written (their files hashed into ``.cache.json``); their paths."""
        for future in self.pending:
            future.result()
        self.cache_file.write_text(cache_record(self.entries), encoding="utf-8")
        return self.paths


def _draw_to_files(name: str, data: FigureData, png: Path, svg: Path, titles: bool = True) -> None:
    """Draw figure ``name`` from ``data`` (what it shows: :meth:`ReportFigure.inputs`;
    without its titles unless ``titles``) and write its PNG (200 dpi) and SVG (text as
    text; in a worker, or here)."""
    fig = REPORT_FIGURES[name].draw(data)
    if not titles:
        drop_titles(fig)
    png.write_bytes(png_bytes(fig))
    save_svg(fig, svg)


def start_figures(
    figures_dir: str | Path,
    data: FigureData,
    previous: str | Path | None = None,
    pool: Executor | None = None,
    notes: list[str] | None = None,
    titles: bool = True,
) -> Drawing[dict[str, tuple[Path, Path]]]:
    """Write every figure as ``<name>.png`` (200 dpi) and ``<name>.svg`` into ``figures_dir``:
    drawn here, or submitted to ``pool`` and done when :meth:`Drawing.done` returns.

    Parameters
    ----------
    figures_dir : path
    data : FigureData
        What the figures show (:func:`make_figures`); each figure is sent, and its key
        hashes, only its part (:meth:`~stretchcap.report.figures.ReportFigure.inputs`).
    previous : path, optional
        The figures folder of an earlier run: a figure whose key
        (:func:`~stretchcap.pipeline.figure_cache.figure_keys` of its part) matches its
        ``.cache.json`` entry, and whose files check against the SHA-256 recorded there, is
        taken from there instead of drawn (matplotlib is then not imported at all).
        ``figures_dir/.cache.json`` records the keys and files' SHA-256 of this run.
    pool : Executor, optional
        Worker processes to draw the figures in, in parallel (the analysis's pool).
    notes : list, optional
        Gets a note per figure whose earlier files were refused (and drawn again).
    titles : bool
        Draw the figures' titles (suptitle and panel titles); without them (``analyze
        --no-titles``, for a paper) the report's caption says what the title would.

    Returns
    -------
    Drawing
        Whose :meth:`~Drawing.done` returns figure name → (PNG path, SVG path).
    """
    out = Path(figures_dir)
    out.mkdir(parents=True, exist_ok=True)
    old = None if previous is None else Path(previous)
    cached = cached_figures(old)
    paths, keys = {}, {}
    names = figures_for(data)
    pending: list[Future[None]] = []
    for name in names:
        shown = REPORT_FIGURES[name].inputs(data)
        keys[name] = figure_keys([name], PNG_DPI, shown.key(), *shown.tables(), titles=titles)[name]
        png, svg = out / f"{name}.png", out / f"{name}.svg"
        paths[name] = (png, svg)
        if _reused(old, cached.get(name), keys[name], (png, svg), notes):
            continue
        args = (name, shown, png, svg, titles)
        if pool is None:
            _draw_to_files(*args)
        else:
            with signals_deferred():  # the pool may fork its workers now
                pending.append(pool.submit(_draw_to_files, *args))
    entries = {n: (keys[n], paths[n]) for n in names}
    return Drawing(paths, pending, out / FIGURE_CACHE, entries)


def _reused(
    old: Path | None, entry: Any, key: str, files: Sequence[Path], notes: list[str] | None
) -> bool:
    """Whether a figure's ``files`` were taken from ``old`` (a refused file's note into
    ``notes``)."""
    reused, note = reuse_figure(old, entry, key, {p.name: p for p in files})
    if note is not None and notes is not None:
        notes.append(note)
    return reused


SAMPLES_DIR = "samples"
"""The per-sample figures' folder inside ``figures/``: ``<ID>-<name>.png``."""


def _draw_sample_nu(sample: str, direction: str, poisson: Any, mean: Any, png: Path) -> None:
    from stretchcap.report.samples import sample_nu_figure

    png.write_bytes(png_bytes(sample_nu_figure(sample, direction, poisson, mean)))


def start_sample_figures(
    folder: str | Path,
    samples: Sequence[Any],
    data: FigureData,
    previous: str | Path | None = None,
    pool: Executor | None = None,
    notes: list[str] | None = None,
) -> Drawing[dict[str, dict[str, Path]]]:
    """Write each sample's figures as ``folder/<ID>-<name>.png`` (the ``nu`` figures drawn
    here, or in ``pool`` and done when :meth:`Drawing.done` returns).

    The worker's figures (``sync``, ``frames``, ``rc``; ``SampleResult.figures``, cached with
    the sample) are written as they are; ``nu`` (the sample's ν against its design's mean,
    which needs every sample) is drawn here, or taken from ``previous`` when its key (the
    sample's and the design's rows) is unchanged and its file checks, as
    :func:`write_figures` does; not for a sample whose figures the writer did not ask for
    (``SampleResult.figures_skipped``: ``analyze --sample-figures``).

    Parameters
    ----------
    folder : path
    samples : sequence of SampleResult
    data : FigureData
        The campaign's (its ``poisson`` and ``poisson_mean`` tables, file units, for the
        ``nu`` figures; a task is sent the sample's and its design's rows).
    previous : path, optional
        The samples folder of an earlier run.
    pool : Executor, optional
        Worker processes to draw the ``nu`` figures in.
    notes : list, optional
        Gets a note per ``nu`` figure whose earlier file was refused (and drawn again).

    Returns
    -------
    Drawing
        Whose :meth:`~Drawing.done` returns sample id → figure name → PNG path.
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    old = None if previous is None else Path(previous)
    cached, keys = cached_figures(old), {}
    paths: dict[str, dict[str, Path]] = {}
    pending: list[Future[None]] = []
    stems = safe_file_names(s.id for s in samples)  # as the samples' pages are named
    for s in samples:
        stem = stems[s.id]
        paths[s.id] = {}
        for name, png in s.figures.items():
            paths[s.id][name] = out / f"{stem}-{name}.png"
            paths[s.id][name].write_bytes(png)
        rows = _rows(data.poisson, sample=s.id)
        if getattr(s, "figures_skipped", False) or rows.empty or s.view not in VIEW_DIRECTION:
            continue  # not asked for (``--sample-figures``), or nothing to show
        direction = VIEW_DIRECTION[s.view]
        mean = _rows(data.poisson_mean, design=s.design, direction=direction,
                     definition="hencky")  # fmt: skip
        png = paths[s.id]["nu"] = out / f"{stem}-nu.png"
        keys[png.name] = figure_keys([png.name], PNG_DPI, {"sample": s.id}, rows, mean)[png.name]
        if _reused(old, cached.get(png.name), keys[png.name], [png], notes):
            continue
        args = (s.id, direction, rows, mean, png)
        if pool is None:
            _draw_sample_nu(*args)
        else:
            with signals_deferred():
                pending.append(pool.submit(_draw_sample_nu, *args))
    entries = {n: (k, [out / n]) for n, k in keys.items()}
    return Drawing(paths, pending, out / FIGURE_CACHE, entries)


def write_figures(
    figures_dir: str | Path,
    data: FigureData,
    previous: str | Path | None = None,
    pool: Executor | None = None,
    notes: list[str] | None = None,
    titles: bool = True,
) -> dict[str, tuple[Path, Path]]:
    """:func:`start_figures` (the same parameters), waited for: every figure is written when
    it returns. Figure name → (PNG path, SVG path)."""
    return start_figures(figures_dir, data, previous, pool, notes, titles).done()


def write_sample_figures(
    folder: str | Path,
    samples: Sequence[Any],
    data: FigureData,
    previous: str | Path | None = None,
    pool: Executor | None = None,
    notes: list[str] | None = None,
) -> dict[str, dict[str, Path]]:
    """:func:`start_sample_figures` (the same parameters), waited for: every figure is
    written when it returns. Sample id → figure name → PNG path."""
    return start_sample_figures(folder, samples, data, previous, pool, notes).done()
