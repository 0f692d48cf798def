"""The per-sample figures' share of a fresh analysis' CPU (issue 27 item 8: ≤ 10 %).

A fresh ``analyze`` (a new process, a new output folder: nothing cached, ``--workers 1``, so
that every figure is drawn in this process) of a virtual campaign of four designs × 6
samples, the frames at the virtual lab's size, runs in a child process. The child counts
the CPU time [s] (``time.process_time``) spent in the per-sample figures: the worker's
(``report.samples.draw_sample_figures``: ``sync``, ``frames``, ``rc``, the three frames
decoded and gauged again included) and the report's ``nu`` figures
(``report.files._draw_sample_nu``), each call timed around it; the ratio is that time over
the child's whole CPU time, from its start to the analysis' end (interpreter, imports, the
analysis, the paper's figures and ``report.html``). What a fresh analysis pays once for the
paper's figures anyway, whichever figure comes first, is paid before the analysis and
counts in the whole, not in the per-sample figures: the imports of matplotlib's figure and
Agg backend and of Pillow, and matplotlib's mathtext parser (built on the first label with
mathtext; the paper's figures have such labels too); its CPU time is printed. CPU time, not
wall time, so that a loaded machine changes the ratio little. Goal: ≤ 0.10.

The analysis runs with the default ``--sample-figures flagged`` (the figures of the samples
with a flag: excluded, a failed plausibility check or a note), so the ratio follows the
share of flagged samples (printed). The virtual lab's samples at full size carry no flag,
so a quarter of them (every fourth) is marked in the manifest as an acquisition cut short
(``status = "incomplete"``: a note, nothing else changes), a campaign with more flags than
a good one; ``--all`` measures drawing every sample's (``sample_figures="all"``), the cost
before issue 27 item 8, for comparison.

``quick()`` (``run.py --quick``) measures the same ratio on a small campaign (two designs ×
2 samples, frames at a quarter size), without a goal: there the fixed costs (imports, the
paper's figures) weigh more, so the ratio is lower than a campaign's.

Run: ``python benchmarks/bench_sample_figures.py [SAMPLES] [--all]`` (samples per design,
default 6), or ``python benchmarks/run.py [--quick] sample_figures``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _harness import record

GOAL = 0.10
DESIGNS = ["standard", "half-width", "half-length", "double-thickness"]
SAMPLES = 6
FLAG_EVERY = 4  # every fourth sample flagged (an acquisition cut short)


def _flag_some(lab: Path, every: int) -> None:
    """Mark every ``every``-th sample of ``lab``'s manifest as cut short (a note: flagged)."""
    manifest = lab / "experiment.toml"
    blocks = manifest.read_text(encoding="utf-8").split("[[samples]]\n")
    for i in range(every, len(blocks), every):  # blocks[0] is what precedes the samples
        blocks[i] = 'status = "incomplete"\n' + blocks[i]
    manifest.write_text("[[samples]]\n".join(blocks), encoding="utf-8")


def _child(lab: str, out: str, which: str) -> None:
    """In the child: a fresh analysis of ``lab`` into ``out``, the per-sample figures of the
    samples ``which`` names; prints its CPU times."""
    once = time.process_time()
    import matplotlib.backends.backend_agg  # noqa: F401  (paid for the paper's figures too)
    import matplotlib.figure  # noqa: F401
    import PIL.Image  # noqa: F401
    from matplotlib.mathtext import MathTextParser

    MathTextParser("agg").parse(r"$\nu$")  # builds the parser, kept for the process
    once = time.process_time() - once

    from stretchcap.report import analyze, files, samples

    spent = {"worker": 0.0, "nu": 0.0, "count": 0, "once": once}
    draw, draw_nu = samples.draw_sample_figures, files._draw_sample_nu

    def timed_draw(*args, **kwargs):  # type: ignore[no-untyped-def]
        t = time.process_time()
        try:
            return draw(*args, **kwargs)
        finally:
            spent["worker"] += time.process_time() - t
            spent["count"] += 1

    def timed_nu(*args, **kwargs):  # type: ignore[no-untyped-def]
        t = time.process_time()
        try:
            return draw_nu(*args, **kwargs)
        finally:
            spent["nu"] += time.process_time() - t

    samples.draw_sample_figures = timed_draw  # type: ignore[assignment]
    files._draw_sample_nu = timed_nu  # type: ignore[assignment]
    result = analyze(lab, out, workers=1, sample_figures=which)
    spent["total"] = time.process_time()  # the whole process, from its start
    spent["samples"] = len(result.samples)
    spent["flagged"] = sum(r.flagged for r in result.samples)
    print(json.dumps(spent))


def share(
    designs: list[str], samples: int, frame_scale: float = 1.0, which: str = "flagged"
) -> tuple[float, dict]:
    """The per-sample figures' share of a fresh analysis' CPU (the figures of the samples
    ``which`` names), and the child's times."""
    from stretchcap.virtual_lab import simulate_campaign

    with tempfile.TemporaryDirectory() as tmp:
        lab = simulate_campaign(Path(tmp) / "lab", designs=designs, samples=samples,
                                frame_scale=frame_scale)  # fmt: skip
        _flag_some(lab, FLAG_EVERY)
        done = subprocess.run(
            [sys.executable, __file__, "--child", str(lab), str(Path(tmp) / "out"), which],
            check=True, capture_output=True, text=True,
        )  # fmt: skip
    times = json.loads(done.stdout.strip().splitlines()[-1])
    figures = times["worker"] + times["nu"]
    n = max(int(times["count"]), 1)
    print(f"   --sample-figures {which}: {times['count']} of {times['samples']} samples drawn "
          f"({times['flagged']} flagged)")  # fmt: skip
    print(f"   {n} samples: per-sample figures {figures:.2f} s CPU ({1e3 * figures / n:.0f} ms "
          f"a sample: worker {1e3 * times['worker'] / n:.0f}, nu {1e3 * times['nu'] / n:.0f}) "
          f"of a fresh analysis' {times['total']:.2f} s (of which {times['once']:.2f} s "
          "paid before it: matplotlib's and Pillow's imports, the mathtext parser)")  # fmt: skip
    return figures / times["total"], times


def quick() -> None:
    ratio, _ = share(["standard", "half-width"], 2, frame_scale=0.25)
    record("sample figures: 4 samples (quick), CPU share of a fresh analyze", ratio)


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    per_design = int(args[0]) if args and args[0].isdigit() else SAMPLES
    n = len(DESIGNS) * per_design
    if "--all" in args:  # every sample's, for comparison: no goal
        ratio, _ = share(DESIGNS, per_design, which="all")
        record(f"sample figures: {n} samples, all drawn, CPU share of a fresh analyze", ratio)
        return
    ratio, _ = share(DESIGNS, per_design)
    record(f"sample figures: {n} samples, CPU share of a fresh analyze", ratio, GOAL)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        _child(sys.argv[2], sys.argv[3], sys.argv[4])
    else:
        main()
