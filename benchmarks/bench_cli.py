"""Start-up of the light commands, each run as a process, against ``python -c "import numpy"``.

``stretchcap predict`` and ``stretchcap strain --capacitance-pf`` (with model options and
with ``--model-file``) should start in ≤ 2× a bare numpy import (issue 13 item 3): pandas,
SciPy and matplotlib stay off their path. Each is run as the user runs it: the ``stretchcap``
console script installed beside this interpreter (``python -m stretchcap`` where there is
none). Best of ``REPEATS`` runs each, the commands taken in turn (round robin), so that a
slow spell of the machine falls on every command alike and not on one of them.

Also run, and shown without a goal: the floor, a script that imports numpy and click and
prints a Rich table of 16 rows (what the issue's budget counts as fitting), so that the
figure says how much of the start is stretchcap's own.

Every process runs with its bytecode cached, as an installed package starts (pip compiles
the modules at install; a checkout writes ``__pycache__`` on its first run): the runs get
an environment without ``PYTHONDONTWRITEBYTECODE`` and with ``PYTHONPYCACHEPREFIX`` in a
temporary folder, and the first (compiling) run of each command is one of the ``REPEATS``
that ``best`` leaves out. Where bytecode is forbidden, every start recompiles every module
and the figure would measure the compiler (numpy's own bytecode is in site-packages).

Run: ``python benchmarks/bench_cli.py``.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _harness import bytecode_env, record

REPEATS = 15
MODEL = ["--model", "empirical", "--c0-pf", "50", "--nu-w", "0.30,0.06", "--nu-t", "0.62,-0.04"]
COMMANDS = {
    "predict": ["predict", *MODEL, "--strain", "0:1.5:0.1"],
    "strain (model options)": ["strain", *MODEL, "--capacitance-pf", "80", "120"],
}


FLOOR = """
import click
import numpy as np

@click.command()
def main():
    from rich.console import Console
    from rich.table import Table

    table = Table("strain", "capacitance_pf")
    for e in np.linspace(0, 1.5, 16).tolist():
        table.add_row(f"{e:.6g}", f"{50 * (1 + e) ** 1.3:.6g}")
    Console(width=200).print(table)

main()
"""


def _best_in_turn(commands: dict[str, list[str]], env: dict[str, str]) -> dict[str, float]:
    """The best wall time of each command over ``REPEATS`` rounds, each round running every
    command once, in turn."""
    best = dict.fromkeys(commands, float("inf"))
    for _ in range(REPEATS):
        for label, args in commands.items():
            t = time.perf_counter()
            subprocess.run(args, check=True, stdout=subprocess.DEVNULL, env=env)
            best[label] = min(best[label], time.perf_counter() - t)
    return best


def _stretchcap() -> list[str]:
    """The command a user types: the console script beside this interpreter."""
    script = Path(sys.executable).with_name("stretchcap")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "stretchcap"]


def _model_file(folder: Path) -> Path:
    """A calibrated model file (with bootstrap draws) from readings C0 (1 + ε)^1.3."""
    from stretchcap.calibration import calibrate

    strain = np.linspace(0, 1.5, 31)
    path = folder / "model.json"
    calibrate(strain, 50e-12 * (1 + strain) ** 1.3, design="bench").to_json(path)
    return path


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = bytecode_env(Path(tmp) / "pycache")
        commands = dict(COMMANDS)
        model = _model_file(Path(tmp))
        commands["strain --model-file"] = ["strain", "--model-file", str(model), "80", "120"]
        runs = {"numpy": [sys.executable, "-c", "import numpy"]}
        runs["floor"] = [sys.executable, "-c", FLOOR]
        runs.update({label: [*_stretchcap(), *argv] for label, argv in commands.items()})
        best = _best_in_turn(runs, env)
        numpy_s, floor_s = best.pop("numpy"), best.pop("floor")
        print(f"   python -c 'import numpy': {numpy_s * 1e3:.0f} ms")
        print(f"   numpy + click + a Rich table: {floor_s * 1e3:.0f} ms = {floor_s / numpy_s:.2f}x")
        record("cli: numpy + click + Rich table (the floor) / import numpy", floor_s / numpy_s)
        for label, seconds in best.items():
            print(f"   stretchcap {label}: {seconds * 1e3:.0f} ms = {seconds / numpy_s:.2f}x")
            record(f"cli: {label} start / import numpy", seconds / numpy_s, 2.0)


quick = main

if __name__ == "__main__":
    main()
