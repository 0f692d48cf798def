"""The report's per-sample parts (issues 11 and 27): what they add to a fresh analysis, and
what they add to ``report.html``.

- ``analyze`` of a campaign with the per-sample figures drawn in the worker, against the same
  analysis with the worker's drawing replaced by nothing (the figure ``nu``, drawn with the
  report, stays in both); 1 worker, pairs alternated, median of ``PAIRS`` pairs, after one
  untimed run for the one-time imports. No goal: the figure is reported, so that a change to
  the drawing shows up (a rerun served from the cache draws none: ``bench_analysis``).
- ``report.html``'s size at two sample counts of the same designs, N2 = 4 × N1 (issue 27
  item 8: O(designs), not O(samples)): size at N2 over size at N1, goal ≤ 1.1 (a report
  that grew with its samples would be close to 4; each sample's checks are a page of their
  own, ``samples/<ID>.html``, and the report holds a row of its index per sample). The bytes
  per added sample and the sample pages' size are printed beside it.

``quick()`` (``run.py --quick``) measures the size figure only, on small campaigns (2 and 8
samples per design, frames at a quarter size).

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
DESIGNS = ["standard", "half-width"]
SIZE_GOAL = 1.1


def _timed(campaign: Path, out: Path) -> float:
    t = time.perf_counter()
    analyze(campaign, out, workers=1)  # a new folder: no cache
    return time.perf_counter() - t


def _sizes(out: Path) -> tuple[int, int, int, int]:
    """``report.html``'s bytes, its index of the samples' [bytes], the sample pages' count
    and their largest size [bytes]."""
    pages = [p.stat().st_size for p in (out / "samples").glob("*.html")]
    text = (out / "report.html").read_bytes()
    start = text.find(b'<h2 id="samples">')
    index = 0 if start < 0 else text.find(b"<h2>Settings used", start) - start
    return len(text), index, len(pages), max(pages, default=0)


def report_growth(root: Path, per_design: int, frame_scale: float = 1.0,
                  first: Path | None = None) -> float:  # fmt: skip
    """Record report.html's size at 4 × ``per_design`` samples per design over its size at
    ``per_design`` (``first``: that analysis, done already), 2 workers."""
    n1, n2 = per_design, 4 * per_design
    if first is None:
        lab1 = simulate_campaign(root / "size-1", designs=DESIGNS, samples=n1,
                                 frame_scale=frame_scale)  # fmt: skip
        first = root / "size-1-out"
        analyze(lab1, first, workers=2)
    lab2 = simulate_campaign(root / "size-2", designs=DESIGNS, samples=n2, frame_scale=frame_scale)
    analyze(lab2, root / "size-2-out", workers=2)
    (s1, i1, p1, m1), (s2, i2, p2, m2) = _sizes(first), _sizes(root / "size-2-out")
    k1, k2 = len(DESIGNS) * n1, len(DESIGNS) * n2
    print(f"   report.html: {s1 / 1e6:.3f} MB at {k1} samples, {s2 / 1e6:.3f} MB at {k2}; its "
          f"samples' part {i1 / k1:.0f} and {i2 / k2:.0f} bytes a sample; {p1} and {p2} "
          f"sample pages, the largest {max(m1, m2) / 1e3:.1f} kB")  # fmt: skip
    return record(f"report: report.html size at {k2} / at {k1} samples", s2 / s1, SIZE_GOAL)


def quick() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        report_growth(Path(tmp), 2, frame_scale=0.25)


def main() -> None:
    draw = samples.draw_sample_figures
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        lab = simulate_campaign(root / "lab", designs=DESIGNS, samples=4)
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
        report_growth(root, 4, first=root / "warm-up")


if __name__ == "__main__":
    main()
