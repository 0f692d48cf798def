"""The report as the pipeline's figure writer, and the analysis with its report.

The pipeline returns and writes data (``results.json``, the tables, the models, the cache)
and imports nothing of the report. What draws the figures is passed to it:
:class:`ReportWriter` is the report's :class:`~stretchcap.pipeline.outputs.FigureWriter`,
drawing each sample's figures in its worker (:func:`~stretchcap.report.samples.draw_sample_figures`)
and, once the samples are summarised, the paper's figures, the per-sample ν figures and
``report.html`` into the output folder. :func:`analyze` is
:func:`stretchcap.pipeline.analyze` with it: what ``stretchcap analyze`` runs.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from stretchcap.pipeline import analyze as analyze_data
from stretchcap.pipeline.results import CampaignResult, SampleTrace
from stretchcap.report import samples
from stretchcap.report.files import SAMPLES_DIR, start_figures, start_sample_figures
from stretchcap.report.page import write_report

__all__ = ["ReportWriter", "analyze"]


@dataclass(frozen=True)
class ReportWriter:
    """The report's figures and ``report.html``, drawn into an analysis' output folder
    (:class:`stretchcap.pipeline.outputs.FigureWriter`); the report's figures without their
    titles unless ``titles`` (``analyze --no-titles``, for a paper: ``report.html``'s
    captions still say what each figure shows). It holds only that flag, so it pickles to
    any worker."""

    titles: bool = True

    def draw_sample(self, trace: SampleTrace, sample: str) -> dict[str, bytes]:
        """The per-sample figures drawn in the worker (:data:`samples.WORKER_FIGURES`)."""
        return samples.draw_sample_figures(trace, sample)

    def start(
        self,
        result: CampaignResult,
        tables: Mapping[str, pd.DataFrame],
        folder: Path,
        earlier: Path | None,
        pool: Executor | None,
    ) -> Callable[[], None]:
        """Submit every figure into ``folder/figures`` (those of ``earlier``'s unchanged
        figures copied, not drawn; a link there is not followed); the returned call waits
        for them, adds the notes of refused earlier files to the run's notes and writes
        ``folder/report.html``."""
        four = (tables["poisson"], tables["poisson_mean"], tables["capacitance"], tables["models"])
        old = None if earlier is None else earlier / "figures"
        previous = old if old is not None and old.is_dir() and not old.is_symlink() else None
        notes: list[str] = []  # earlier figure files refused (drawn again)
        figures = start_figures(
            folder / "figures",
            result.results,
            *four,
            previous=previous,
            pool=pool,
            notes=notes,
            titles=self.titles,
        )
        per_sample = start_sample_figures(
            folder / "figures" / SAMPLES_DIR, result.samples, four[0], four[1],
            previous=previous and previous / SAMPLES_DIR, pool=pool, notes=notes,
        )  # fmt: skip

        def finish() -> None:
            figure_paths, sample_paths = figures.done(), per_sample.done()
            if notes:  # after the figures' keys, which hash the results
                result.results.setdefault("run_notes", []).extend(notes)
            write_report(folder / "report.html", result.results, *four, figure_paths, sample_paths)

        return finish


def analyze(
    experiment: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    titles: bool = True,
    **options: Any,
) -> CampaignResult:
    """:func:`stretchcap.pipeline.analyze` with the report: with ``out``, the figures
    (``figures/``, the per-sample ones in ``figures/samples/``) and ``report.html`` are
    written there beside the results, tables and models.

    Parameters
    ----------
    experiment, out
        As :func:`stretchcap.pipeline.analyze` takes them.
    titles : bool
        Draw the report figures' titles (:class:`ReportWriter`).
    **options
        The other keywords of :func:`stretchcap.pipeline.analyze` (``workers``,
        ``scheduler``, ``force``, ``progress``, ``settings``, ``strict``,
        ``allow_outside``).

    Returns
    -------
    CampaignResult
        The same numbers as without the report.
    """
    return analyze_data(experiment, out, figures=ReportWriter(titles), **options)
