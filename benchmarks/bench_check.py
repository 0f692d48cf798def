"""``check`` against ``analyze`` on the same campaign (issue 11, item 3: at most 0.2×).

The demo's virtual campaign (seed 0), checked (:func:`stretchcap.pipeline.check.check_campaign`:
every file read, frames listed and header-checked, none decoded) and analyzed with one
worker, in memory and with its output folder written (as the command line does); the
ratios come from timings in this one run.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from _timing import best_of
from stretchcap.pipeline.check import check_campaign
from stretchcap.report import analyze
from stretchcap.virtual_lab import simulate_campaign

TARGET = 0.2  # issue 11: check at most 0.2 × the time of analyze


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        campaign = simulate_campaign(Path(tmp) / "lab", seed=0)
        check_campaign(campaign)  # imports and file caches warm, as for analyze below
        checked = best_of(lambda: check_campaign(campaign), repeat=3)
        t = time.perf_counter()
        analyze(campaign)
        in_memory = time.perf_counter() - t
        t = time.perf_counter()
        analyze(campaign, Path(tmp) / "out")
        written = time.perf_counter() - t
    print(f"check: {checked:.2f} s; analyze: {in_memory:.2f} s in memory, {written:.2f} s written")
    ratio = checked / in_memory
    print(f"check / analyze: {ratio:.3f} (in memory), {checked / written:.3f} (written)")
    print(f"target <= {TARGET}: {'met' if ratio <= TARGET else 'NOT met'}")


if __name__ == "__main__":
    main()
