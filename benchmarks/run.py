"""Run every benchmark script in this folder (``make bench``) and print one table of ratios.

Each ``bench_*.py`` has a ``main()`` that measures its figures as ratios against a baseline
timed in the same run, prints them and records them (``_harness.record``); a part whose
optional dependency (FElupe, Dask) is missing is skipped with the reason. A benchmark that
fails is reported and the others still run; the exit code is then 1. A missed goal shows
``FAIL`` in the table (exit 1 only with ``--strict``).

``--quick`` runs only the light parts: each script's ``quick()`` where it has one (the test
``tests/test_benchmarks.py`` runs this on an install without FElupe and Dask).

Run: ``python benchmarks/run.py [--quick] [--strict] [NAME ...]``, e.g. ``… capacitance cli``.
"""

from __future__ import annotations

import importlib.util
import sys
import time
import traceback
from pathlib import Path

OPTIONAL = {"felupe", "tensortrax", "dask", "distributed"}  # the fem and dask extras


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    quick = "--quick" in args
    strict = "--strict" in args
    wanted = {a for a in args if not a.startswith("--")}
    here = Path(__file__).resolve().parent
    sys.path.insert(0, str(here))  # the scripts share benchmarks/_harness.py
    import _harness

    failed: list[str] = []
    for path in sorted(here.glob("bench_*.py")):
        name = path.stem.removeprefix("bench_")
        if wanted and name not in wanted:
            continue
        print(f"== {path.name}", flush=True)
        t = time.perf_counter()
        try:
            spec = importlib.util.spec_from_file_location(path.stem, path)
            assert spec is not None and spec.loader is not None
            module = importlib.util.module_from_spec(spec)
            sys.modules[path.stem] = module  # pickle (process pools) finds its functions
            spec.loader.exec_module(module)
            entry = getattr(module, "quick", None) if quick else module.main
            if entry is None:
                print("   (no quick part)")
                continue
            entry()
        except _harness.Skipped as exc:
            _harness.skip(path.stem, str(exc))
        except ImportError as exc:
            if (exc.name or "").split(".")[0] not in OPTIONAL:
                failed.append(path.stem)
                print(f"   FAILED: {path.stem}\n" + traceback.format_exc(), flush=True)
            else:  # an optional dependency the whole script needs
                _harness.skip(path.stem, f"{exc.name} not installed")
        except Exception:  # report it and go on with the others
            failed.append(path.stem)
            print(f"   FAILED: {path.stem}\n" + traceback.format_exc(), flush=True)
        print(f"   ({time.perf_counter() - t:.1f} s)", flush=True)
    print("\n" + _harness.table())
    missed = [f.name for f in _harness.FIGURES if f.passed is False]
    if failed:
        print(f"failed benchmarks: {', '.join(failed)}")
    if missed:
        print(f"goals missed: {len(missed)}")
    return 1 if failed or (strict and missed) else 0


if __name__ == "__main__":
    sys.exit(main())
