"""Start-up of the light commands, each run as a process, against ``python -c "import numpy"``.

``stretchcap predict`` and ``stretchcap strain --capacitance-pf`` (with model options and
with ``--model-file``) should start in ≤ 2× a bare numpy import (issue 13 item 3): pandas,
SciPy and matplotlib stay off their path. Best of ``REPEATS`` runs each, in the same run.

Every process runs with its bytecode cached, as an installed package starts (pip compiles
the modules at install; a checkout writes ``__pycache__`` on its first run): the runs get
an environment without ``PYTHONDONTWRITEBYTECODE`` and with ``PYTHONPYCACHEPREFIX`` in a
temporary folder, and the first (compiling) run of each command is one of the ``REPEATS``
that ``best`` leaves out. Where bytecode is forbidden, every start recompiles every module
and the figure would measure the compiler (numpy's own bytecode is in site-packages).

Run: ``python benchmarks/bench_cli.py``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _harness import record

REPEATS = 7
MODEL = ["--model", "empirical", "--c0-pf", "50", "--nu-w", "0.30,0.06", "--nu-t", "0.62,-0.04"]
COMMANDS = {
    "predict": ["predict", *MODEL, "--strain", "0:1.5:0.1"],
    "strain (model options)": ["strain", *MODEL, "--capacitance-pf", "80", "120"],
}


def _best(args: list[str], env: dict[str, str]) -> float:
    best = float("inf")
    for _ in range(REPEATS):
        t = time.perf_counter()
        subprocess.run(args, check=True, stdout=subprocess.DEVNULL, env=env)
        best = min(best, time.perf_counter() - t)
    return best


def _cached_bytecode_env(folder: Path) -> dict[str, str]:
    """This environment, with bytecode written (to ``folder``) and read back."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(folder)
    return env


def _model_file(folder: Path) -> Path:
    """A calibrated model file (with bootstrap draws) from readings C0 (1 + ε)^1.3."""
    from stretchcap.calibration import calibrate

    strain = np.linspace(0, 1.5, 31)
    path = folder / "model.json"
    calibrate(strain, 50e-12 * (1 + strain) ** 1.3, design="bench").to_json(path)
    return path


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = _cached_bytecode_env(Path(tmp) / "pycache")
        numpy_s = _best([sys.executable, "-c", "import numpy"], env)
        print(f"   python -c 'import numpy': {numpy_s * 1e3:.0f} ms")
        commands = dict(COMMANDS)
        model = _model_file(Path(tmp))
        commands["strain --model-file"] = ["strain", "--model-file", str(model), "80", "120"]
        for label, argv in commands.items():
            seconds = _best([sys.executable, "-m", "stretchcap", *argv], env)
            print(f"   stretchcap {label}: {seconds * 1e3:.0f} ms = {seconds / numpy_s:.2f}x")
            record(f"cli: {label} start / import numpy", seconds / numpy_s, 2.0)


quick = main

if __name__ == "__main__":
    main()
