"""Run every benchmark script in this folder (``make bench``).

Each ``bench_*.py`` has a ``main()`` that measures its figures as ratios against a baseline
timed in the same run and prints them. Pass names to run a subset: ``python benchmarks/run.py
capacitance imaging``.
"""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    wanted = set(sys.argv[1:] if argv is None else argv)
    here = Path(__file__).resolve().parent
    sys.path.insert(0, str(here))  # the scripts share benchmarks/_timing.py
    for path in sorted(here.glob("bench_*.py")):
        name = path.stem.removeprefix("bench_")
        if wanted and name not in wanted:
            continue
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        assert spec.loader is not None
        spec.loader.exec_module(module)
        print(f"== {path.name}", flush=True)
        t = time.perf_counter()
        module.main()
        print(f"   ({time.perf_counter() - t:.1f} s)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
