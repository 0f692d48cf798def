"""The report's per-sample figures (issue 11 item 5): what they add to a fresh analysis.

- ``analyze`` of a campaign with the per-sample figures drawn in the worker, against the same
  analysis with the worker's drawing replaced by nothing (the figure ``nu``, drawn with the
  report, stays in both); 1 worker, pairs alternated, median of ``PAIRS`` pairs, after one
  untimed run for the one-time imports. No goal: the figure is reported, so that a change to
  the drawing shows up (a rerun served from the cache draws none: ``bench_analysis``).

Run: ``python benchmarks/bench_report.py``.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from _harness import record
from stretchcap.report import analyze, samples
from stretchcap.virtual_lab import simulate_campaign

PAIRS = 3


def _timed(campaign: Path, out: Path) -> float:
    t = time.perf_counter()
    analyze(campaign, out, workers=1)  # a new folder: no cache
    return time.perf_counter() - t


def main() -> None:
    draw = samples.draw_sample_figures
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        lab = simulate_campaign(root / "lab", designs=["standard", "half-width"], samples=4)
        analyze(lab, root / "warm-up", workers=1)  # one-time imports, untimed
        ratios = []
        for i in range(PAIRS):
            with_figures = _timed(lab, root / f"with-{i}")
            samples.draw_sample_figures = lambda trace, sample: {}  # type: ignore[assignment]
            try:
                without = _timed(lab, root / f"without-{i}")
            finally:
                samples.draw_sample_figures = draw
            ratios.append(with_figures / without)
            print(f"   8 samples: with the per-sample figures {with_figures:.2f} s, "
                  f"without {without:.2f} s")  # fmt: skip
        record(
            "report: 8-sample analyze with per-sample figures / without", statistics.median(ratios)
        )


if __name__ == "__main__":
    main()
