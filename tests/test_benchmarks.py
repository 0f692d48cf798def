"""The benchmark runner on an install without FElupe and Dask, and the light commands'
imports (issue 13 items 3 and 6).

No timing here: the runner's exit code and its skip lines, and ``sys.modules`` after a
command, each in a subprocess.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"

# a meta-path finder that refuses the optional extras, as on an install without them
BLOCK = """
import sys
class _Refuse:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {"felupe", "tensortrax", "dask", "distributed"}:
            raise ModuleNotFoundError(f"No module named {name!r} (blocked)", name=name)
        return None
sys.meta_path.insert(0, _Refuse())
"""


def _env(extra_path: Path | None = None) -> dict[str, str]:
    env = dict(os.environ)
    parts = [str(p) for p in (extra_path, SRC) if p is not None]
    env["PYTHONPATH"] = os.pathsep.join([*parts, env.get("PYTHONPATH", "")])
    env["OMP_NUM_THREADS"] = "1"
    return env


@pytest.mark.slow  # two quick benchmarks run for real (about 13 s)
def test_quick_benchmarks_skip_missing_extras_with_reason(tmp_path: Path) -> None:
    (tmp_path / "sitecustomize.py").write_text(BLOCK, encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick", "laminate", "scale"],
        env=_env(tmp_path),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    assert "skipped laminate: FE validation: felupe not installed" in out
    assert "skipped scale: Dask LocalCluster: distributed not installed" in out
    table = out.split("benchmark figure", 1)[1]  # the final table lists the skips too
    assert "laminate: 31-point curve / scipy minimize" in table
    assert table.count("skipped:") == 2


def test_a_failing_benchmark_is_reported_and_the_others_run(tmp_path: Path) -> None:
    bench = tmp_path / "benchmarks"
    bench.mkdir()
    for name in ("run.py", "_harness.py"):
        (bench / name).write_text((ROOT / "benchmarks" / name).read_text(), encoding="utf-8")
    (bench / "bench_a.py").write_text("def main():\n    raise RuntimeError('boom')\n")
    (bench / "bench_b.py").write_text(
        "from _harness import record\ndef main():\n    record('b ratio', 0.5, 1.0)\n"
    )
    proc = subprocess.run(
        [sys.executable, str(bench / "run.py")], env=_env(), capture_output=True, text=True
    )
    assert proc.returncode == 1
    assert "FAILED: bench_a" in proc.stdout and "RuntimeError: boom" in proc.stdout
    assert "b ratio" in proc.stdout.split("benchmark figure", 1)[1]


LIGHT = ("pandas", "scipy", "matplotlib")
PROBE = """
import contextlib, io, json, sys
from stretchcap.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    rc = main(sys.argv[1:])
print(json.dumps({"rc": rc, "loaded": [m for m in %r if m in sys.modules]}))
"""


@pytest.fixture(scope="module")
def model_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from stretchcap.calibration import calibrate

    strain = np.linspace(0, 1.5, 31)
    path = tmp_path_factory.mktemp("model") / "model.json"
    calibrate(strain, 50e-12 * (1 + strain) ** 1.3, design="t").to_json(path)
    return path


@pytest.mark.parametrize(
    "argv",
    [
        ["predict", "--model", "isotropic", "--c0-pf", "50", "--strain", "0:1:0.5"],
        ["strain", "--model", "empirical", "--c0-pf", "50", "--nu-w", "0.3,0.06",
         "--nu-t", "0.62,-0.04", "--capacitance-pf", "80", "120"],
        ["strain", "--model-file", "MODEL", "--capacitance-pf", "80", "120"],
    ],
)  # fmt: skip
def test_light_commands_import_no_pandas_scipy_matplotlib(argv: list[str], model_file: Path):
    argv = [str(model_file) if a == "MODEL" else a for a in argv]
    proc = subprocess.run(
        [sys.executable, "-c", PROBE % (LIGHT,), *argv],
        env=_env(),
        capture_output=True,
        text=True,
        check=True,
    )
    probe = json.loads(proc.stdout)
    assert probe == {"rc": 0, "loaded": []}, proc.stderr
