"""The layer rule of docs/architecture.md, checked on the source by an AST walk.

Three layers, each importing only from the ones before it:

- physics (``paper, poisson, geometry, capacitance, materials, laminate, fem, stats, design``
  and the base ``errors, _arrays, _output, _hashing, _processes, _lazy``, the package's
  ``__init__``) imports
  no lab or workflow module;
- lab (``io, measurement, sync, imaging, calibration, cycles, instruments``) imports no
  workflow module;
- workflow (``pipeline, virtual_lab, export, report, cli, acquire, datasheet`` and the
  shims ``analysis, simulate``, the entry point ``__main__``) may import anything.

Only the ``cli`` package and ``__main__`` import ``stretchcap.cli``, click or rich. No two
stretchcap modules import each other at module level, directly or around a circle
(imports inside functions and under ``if TYPE_CHECKING:`` are not module-level).
A package (``cli/``, ``capacitance/``) counts as the module of the same name; circles are
looked for between those and, finer, between the files themselves.

Every ``import`` and ``from ... import`` is seen, at any depth, relative ones included.
The checker is itself tested on small fake trees.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import stretchcap

SRC = Path(stretchcap.__file__).resolve().parent

BASE = {"stretchcap", "errors", "_arrays", "_output", "_hashing", "_processes", "_lazy"}
PHYSICS = {"paper", "poisson", "geometry", "capacitance", "materials", "laminate", "fem", "stats",
           "design"} | BASE  # fmt: skip
LAB = {"io", "measurement", "sync", "imaging", "calibration", "cycles", "instruments"}
WORKFLOW = {"pipeline", "virtual_lab", "export", "report", "cli", "acquire", "datasheet",
            "analysis", "simulate", "__main__"}  # fmt: skip
UI = {"click", "rich"}  # only the entry point talks to the terminal
ENTRY = {"cli", "__main__"}

# Known violations of the rule, each with its reason (none today). The test fails when an entry
# here is no longer a violation, so the list only shrinks.
KNOWN_VIOLATIONS: dict[tuple[str, str], str] = {}


@dataclass(frozen=True)
class Import:
    """One import statement's target, as seen from the importing file."""

    source: str  # dotted name of the importing module (``stretchcap.cli.models``)
    target: str  # dotted name imported (``stretchcap.capacitance``, ``click``)
    line: int
    module_level: bool  # executed on import (not in a function, not under TYPE_CHECKING)

    def describe(self) -> str:
        return f"{self.source} (line {self.line}) imports {self.target}"


def module_files(root: Path) -> dict[str, Path]:
    """Dotted module name → file, for every ``.py`` under the package folder ``root``."""
    names = {}
    for path in sorted(root.rglob("*.py")):
        parts = [root.name, *path.relative_to(root).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = path
    return names


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _walk(node: ast.AST, module_level: bool = True):
    """(import node, module_level) for every import below ``node``, at any depth."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.Import | ast.ImportFrom):
            yield child, module_level
        elif isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
            yield from _walk(child, False)
        elif isinstance(child, ast.If) and _is_type_checking(child.test):
            yield from _walk(ast.Module(body=child.body, type_ignores=[]), False)
            yield from _walk(ast.Module(body=child.orelse, type_ignores=[]), module_level)
        else:
            yield from _walk(child, module_level)


def collect(root: Path) -> list[Import]:
    """Every import in the package folder ``root`` (its name is the package's name)."""
    modules = module_files(root)
    found = []
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node, module_level in _walk(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                if node.level:
                    parts = package.split(".")
                    base = ".".join(parts[: len(parts) - node.level + 1])
                    stem = f"{base}.{node.module}" if node.module else base
                else:
                    stem = node.module or ""
                # ``from pkg import sub`` imports the submodule when there is one
                targets = [
                    f"{stem}.{a.name}" if f"{stem}.{a.name}" in modules else stem
                    for a in node.names
                ]
            found += [Import(name, t, node.lineno, module_level) for t in dict.fromkeys(targets)]
    return found


def top(name: str, package: str) -> str:
    """The layer-level module of a dotted name: ``stretchcap.cli.models`` → ``cli``; a
    third-party name → its distribution's top (``rich.table`` → ``rich``)."""
    parts = name.split(".")
    if parts[0] != package:
        return parts[0]
    return parts[1] if len(parts) > 1 else package


def layer_violations(imports: list[Import], package: str = "stretchcap") -> list[Import]:
    """The imports that break rules (a) to (c) of the module docstring."""
    bad = []
    for imp in imports:
        src, dst = top(imp.source, package), top(imp.target, package)
        own = imp.target.split(".")[0] == package
        if dst == src and own:
            continue
        if src in PHYSICS and own and dst in LAB | WORKFLOW:
            bad.append(imp)  # (a)
        elif src in LAB and own and dst in WORKFLOW:
            bad.append(imp)  # (b)
        elif src not in ENTRY and (dst in UI and not own or own and dst == "cli"):
            bad.append(imp)  # (c)
    return bad


def cycles(
    imports: list[Import], package: str = "stretchcap", files: bool = False
) -> list[list[str]]:
    """Circles of module-level imports between stretchcap modules (packages as their
    module; between the files themselves with ``files=True``): one closed path per group
    of modules that reach each other, the shortest through its first module."""
    key = (lambda n: n) if files else (lambda n: top(n, package))
    graph: dict[str, set[str]] = {}
    for imp in imports:
        if imp.module_level and imp.target.split(".")[0] == package:
            a, b = key(imp.source), key(imp.target)
            if a != b:
                graph.setdefault(a, set()).add(b)

    def reach(start: str) -> dict[str, list[str]]:
        """Shortest path from ``start`` to every module it reaches (breadth first)."""
        paths, queue = {start: [start]}, [start]
        for node in queue:
            for nxt in sorted(graph.get(node, ())):
                if nxt not in paths:
                    paths[nxt] = [*paths[node], nxt]
                    queue.append(nxt)
        return paths

    found, seen = [], set()
    for start in sorted(graph):
        if start in seen:
            continue
        back = [n for n in sorted(graph[start]) if start in reach(n)]
        if back:
            group = {n for n in reach(start) if start in reach(n)}
            seen |= group
            found.append(min((reach(n)[start] for n in back), key=len))
            found[-1].insert(0, start)
    return found


def unclassified(root: Path) -> list[str]:
    """Modules of the package that belong to no layer."""
    layers = PHYSICS | LAB | WORKFLOW
    return sorted({top(n, root.name) for n in module_files(root)} - layers)


# ---------------------------------------------------------------------------------------------
# the rule on stretchcap itself


def _key(imp: Import) -> tuple[str, str]:
    """(importer, what it imports): a third-party package by its top name."""
    own = imp.target.split(".")[0] == "stretchcap"
    return imp.source, imp.target if own else imp.target.split(".")[0]


def test_physics_and_lab_import_no_higher_layer_and_only_cli_talks_to_the_terminal():
    seen = {_key(imp): imp for imp in layer_violations(collect(SRC))}
    new = [imp.describe() for key, imp in seen.items() if key not in KNOWN_VIOLATIONS]
    fixed = [f"{k}: {why}" for k, why in KNOWN_VIOLATIONS.items() if k not in seen]
    assert not new, "layer rule broken:\n" + "\n".join(new)
    assert not fixed, "no longer violations; remove from KNOWN_VIOLATIONS:\n" + "\n".join(fixed)


def test_no_module_level_import_circles():
    imports = collect(SRC)
    found = cycles(imports) + cycles(imports, files=True)
    assert not found, "import circles:\n" + "\n".join(" → ".join(c) for c in found)


def test_every_module_belongs_to_a_layer():
    assert not unclassified(SRC), f"add to a layer in {Path(__file__).name}: {unclassified(SRC)}"


def test_capacitance_loads_no_pandas_opencv_or_matplotlib():
    code = (
        "import sys, stretchcap.capacitance; "
        "print(sorted(m for m in ('pandas', 'cv2', 'matplotlib') if m in sys.modules))"
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(SRC.parent), os.environ.get("PYTHONPATH", "")]),
    }
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120, check=True)  # fmt: skip
    assert run.stdout.strip() == "[]", f"import stretchcap.capacitance loads {run.stdout.strip()}"


# ---------------------------------------------------------------------------------------------
# the checker on fake trees


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "stretchcap"
    for rel, text in {"__init__.py": "", **files}.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return root


def _violations(root: Path) -> list[tuple[str, str]]:
    return sorted((imp.source, imp.target) for imp in layer_violations(collect(root)))


def test_checker_sees_physics_importing_lab_or_workflow(tmp_path):
    root = _tree(tmp_path, {
        "paper.py": "def f():\n    from .pipeline import runner\n",  # relative, in a function
        "capacitance/__init__.py": "from stretchcap.capacitance import models\n",
        "capacitance/models.py": "from .. import imaging\nimport stretchcap.geometry\n",
        "geometry.py": "", "imaging.py": "", "pipeline/__init__.py": "", "pipeline/runner.py": "",
    })  # fmt: skip
    assert _violations(root) == [
        ("stretchcap.capacitance.models", "stretchcap.imaging"),
        ("stretchcap.paper", "stretchcap.pipeline.runner"),
    ]


def test_checker_sees_lab_importing_workflow(tmp_path):
    root = _tree(tmp_path, {
        "io/__init__.py": "", "io/frames.py": "from stretchcap.report import figure\n",
        "sync.py": "from stretchcap import poisson, export\n",
        "report.py": "from stretchcap.io import frames\n", "poisson.py": "", "export.py": "",
    })  # fmt: skip
    assert _violations(root) == [
        ("stretchcap.io.frames", "stretchcap.report"),
        ("stretchcap.sync", "stretchcap.export"),
    ]


def test_checker_sees_the_terminal_outside_cli(tmp_path):
    root = _tree(tmp_path, {
        "cli/__init__.py": "import click\nfrom rich.table import Table\nfrom . import models\n",
        "cli/models.py": "from stretchcap.cli import _common\n", "cli/_common.py": "",
        "__main__.py": "from stretchcap.cli import main\n",
        "report.py": "def f():\n    from rich.console import Console\n",
        "pipeline/__init__.py": "from stretchcap.cli import emit\n",
        "stats.py": "import click\n",
    })  # fmt: skip
    assert _violations(root) == [
        ("stretchcap.pipeline", "stretchcap.cli"),
        ("stretchcap.report", "rich.console"),
        ("stretchcap.stats", "click"),
    ]


def test_checker_sees_module_level_circles_only(tmp_path):
    root = _tree(tmp_path, {
        "geometry.py": "from stretchcap import poisson\n",
        "poisson.py": "import stretchcap.geometry\n",
        # in a function or under TYPE_CHECKING: not a circle at import time
        "stats.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import fem\n",
        "fem.py": "def f():\n    from stretchcap import stats\n",
        # inside a package: a circle between its files, not between modules
        "pipeline/__init__.py": "", "pipeline/campaign.py": "from .outputs import write\n",
        "pipeline/outputs.py": "from stretchcap.pipeline.campaign import Result\n",
    })  # fmt: skip
    imports = collect(root)
    assert cycles(imports) == [["geometry", "poisson", "geometry"]]
    assert cycles(imports, files=True) == [
        ["stretchcap.geometry", "stretchcap.poisson", "stretchcap.geometry"],
        ["stretchcap.pipeline.campaign", "stretchcap.pipeline.outputs", "stretchcap.pipeline.campaign"],
    ]  # fmt: skip
    assert _violations(root) == []


def test_checker_sees_a_module_without_a_layer(tmp_path):
    root = _tree(tmp_path, {"poisson.py": "", "helpers/__init__.py": "", "gadgets.py": ""})
    assert unclassified(root) == ["gadgets", "helpers"]
