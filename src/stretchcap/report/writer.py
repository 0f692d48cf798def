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

from stretchcap.errors import StretchcapError
from stretchcap.pipeline import analyze as analyze_data
from stretchcap.pipeline.results import CampaignResult, SampleResult, SampleTrace
from stretchcap.report import samples
from stretchcap.report.data import FigureData
from stretchcap.report.files import SAMPLES_DIR, start_figures, start_sample_figures
from stretchcap.report.page import write_report

__all__ = ["SAMPLE_FIGURES", "ReportWriter", "analyze"]

SAMPLE_FIGURES = ("flagged", "all", "none")
"""Which samples get their per-sample figures (``analyze --sample-figures``; the first is
the default): those with a flag (:attr:`~stretchcap.pipeline.results.SampleResult.flagged`:
excluded, a failed plausibility check or a note), every sample, or none. The figures exist
so that a reviewer can audit a sample, and a reviewer opens the flagged ones first; drawn
for every sample they were 0.29 of a fresh analysis' CPU (``docs/performance.md``)."""

_NOT_DRAWN = {
    "flagged": "no flag; `--sample-figures all` draws them",
    "none": "`--sample-figures none`; `--sample-figures all` draws them",
}


@dataclass(frozen=True)
class ReportWriter:
    """The report's figures and ``report.html``, drawn into an analysis' output folder
    (:class:`stretchcap.pipeline.outputs.FigureWriter`); the report's figures without their
    titles unless ``titles`` (``analyze --no-titles``, for a paper: ``report.html``'s
    captions still say what each figure shows); the per-sample figures of the samples
    ``sample_figures`` names (:data:`SAMPLE_FIGURES`). It holds only these two options, so
    it pickles to any worker."""

    titles: bool = True
    sample_figures: str = "flagged"

    def __post_init__(self) -> None:
        if self.sample_figures not in SAMPLE_FIGURES:
            raise StretchcapError(
                f"sample_figures = {self.sample_figures!r}: must be one of "
                + ", ".join(SAMPLE_FIGURES)
            )

    def wants_sample(self, result: SampleResult) -> bool:
        """Whether ``result``'s per-sample figures are drawn (in its worker, once its result
        is known): every sample's with ``all``, none with ``none``, else a flagged one's."""
        if self.sample_figures == "flagged":
            return result.flagged
        return self.sample_figures == "all"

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
        data = FigureData.from_result(result, tables)
        old = None if earlier is None else earlier / "figures"
        previous = old if old is not None and old.is_dir() and not old.is_symlink() else None
        notes: list[str] = []  # earlier figure files refused (drawn again)
        figures = start_figures(
            folder / "figures",
            data,
            previous=previous,
            pool=pool,
            notes=notes,
            titles=self.titles,
        )
        per_sample = start_sample_figures(
            folder / "figures" / SAMPLES_DIR, result.samples, data,
            previous=previous and previous / SAMPLES_DIR, pool=pool, notes=notes,
        )  # fmt: skip

        def finish() -> None:
            figure_paths, sample_paths = figures.done(), per_sample.done()
            if notes:  # after the figures' keys, which hash the results
                result.results.setdefault("run_notes", []).extend(notes)
            why = _NOT_DRAWN.get(self.sample_figures, "")
            not_drawn = {s.id: why for s in result.samples if s.figures_skipped}
            write_report(folder / "report.html", result.results, *data.tables(), figure_paths,
                         sample_paths, not_drawn=not_drawn, data=data)  # fmt: skip

        return finish


def analyze(
    experiment: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    titles: bool = True,
    sample_figures: str = "flagged",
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
    sample_figures : {"flagged", "all", "none"}
        Whose per-sample figures are drawn (:data:`SAMPLE_FIGURES`): the flagged samples'
        (excluded, a failed plausibility check or a note), every sample's, or none; the
        page of a sample without them says so. A cached run's missing figures are drawn
        when a later run asks for them.
    **options
        The other keywords of :func:`stretchcap.pipeline.analyze` (``workers``,
        ``scheduler``, ``force``, ``progress``, ``settings``, ``strict``,
        ``allow_outside``).

    Returns
    -------
    CampaignResult
        The same numbers as without the report.
    """
    writer = ReportWriter(titles, sample_figures)
    return analyze_data(experiment, out, figures=writer, **options)
