"""The layer rule of docs/architecture.md, checked on the source by an AST walk.

Three layers, each importing only from the ones before it:

- physics (``paper, poisson, geometry, capacitance, materials, laminate, fem, stats, design``
  and the base ``errors, _arrays, _output, _hashing, _processes, _lazy, _files``, the package's
  ``__init__``) imports
  no lab or workflow module;
- lab (``io, measurement, sync, imaging, calibration, cycles, instruments``) imports no
  workflow module;
- workflow (``pipeline, virtual_lab, export, report, cli, acquire, datasheet`` and the
  entry point ``__main__``) may import anything.

Only the ``cli`` package and ``__main__`` import ``stretchcap.cli``, click or rich. No two
stretchcap modules import each other, directly or around a circle: an import inside a
function counts (it is there for start-up time, never to hide a circle), and so does a
name of a lazy table (``__getattr__, __dir__ = attach(__name__, where, submodules)`` of
:mod:`stretchcap._lazy`: the package imports the module on first use of the name); only
imports under ``if TYPE_CHECKING:`` do not (they never run).
A package (``cli/``, ``capacitance/``) counts as the module of the same name; circles are
looked for between those and, finer, between the files themselves. None is known today
(``KNOWN_CIRCLE_IMPORTS``, a list that only shrinks, is empty): the pipeline takes the
report's figure writer from its caller instead of importing it.

Every ``import`` and ``from ... import`` is seen, at any depth, relative ones included.
A lazy table is read by evaluating the arguments of ``attach`` from the module's constant
assignments (and the ones it imports by name); a table the checker cannot read fails the
test, so that no lazy import goes unseen. Imports by a name computed at run time
(``importlib.import_module(f"...{name}")``) are not seen. The checker is itself tested on
small fake trees.
"""

from __future__ import annotations

import ast
import inspect
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import stretchcap
from stretchcap._lazy import attach

SRC = Path(stretchcap.__file__).resolve().parent

BASE = {"stretchcap", "errors", "_arrays", "_output", "_hashing", "_processes", "_lazy", "_files"}
PHYSICS = {"paper", "poisson", "geometry", "capacitance", "materials", "laminate", "fem", "stats",
           "design"} | BASE  # fmt: skip
LAB = {"io", "measurement", "sync", "imaging", "calibration", "cycles", "instruments"}
WORKFLOW = {"pipeline", "virtual_lab", "export", "report", "cli", "acquire", "datasheet",
            "__main__"}  # fmt: skip
UI = {"click", "rich"}  # only the entry point talks to the terminal
ENTRY = {"cli", "__main__"}

# Known violations of the rule, each with its reason (none today). The test fails when an entry
# here is no longer a violation, so the list only shrinks.
KNOWN_VIOLATIONS: dict[tuple[str, str], str] = {}

# Known circles, by the imports (importer, what it imports) that close them, each with its
# reason (none today). The test fails on any other circle, when such an import is gone, and
# when one no longer closes a circle, so the list only shrinks.
KNOWN_CIRCLE_IMPORTS: dict[tuple[str, str], str] = {}


# When an import runs: on import of the module, when a function runs, on first use of a
# lazy table's name, or never (under ``if TYPE_CHECKING:``). The package root's lazy table is
# its public facade (``stretchcap.analyze``, …): it runs only when a user touches the name,
# since no module of the package reaches a name through the root (checked below), so it
# counts for neither the layers nor the circles.
MODULE, FUNCTION, LAZY, TYPING, FACADE = "module", "function", "lazy", "typing", "facade"


@dataclass(frozen=True)
class Import:
    """One import statement's target, as seen from the importing file."""

    source: str  # dotted name of the importing module (``stretchcap.cli.models``)
    target: str  # dotted name imported (``stretchcap.capacitance``, ``click``)
    line: int
    when: str = MODULE  # MODULE, FUNCTION, LAZY or TYPING

    def describe(self) -> str:
        how = "" if self.when == MODULE else f" ({self.when})"
        return f"{self.source} (line {self.line}) imports {self.target}{how}"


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


def _walk(node: ast.AST, when: str = MODULE):
    """(import node, when it runs) for every import below ``node``, at any depth."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.Import | ast.ImportFrom):
            yield child, when
        elif isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
            yield from _walk(child, FUNCTION if when == MODULE else when)
        elif isinstance(child, ast.If) and _is_type_checking(child.test):
            yield from _walk(ast.Module(body=child.body, type_ignores=[]), TYPING)
            yield from _walk(ast.Module(body=child.orelse, type_ignores=[]), when)
        else:
            yield from _walk(child, when)


def _package(name: str, path: Path) -> str:
    """The package a module's relative imports start from."""
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def _stem(node: ast.ImportFrom, package: str) -> str:
    """The dotted module of ``from ... import``, relative ones resolved."""
    if not node.level:
        return node.module or ""
    parts = package.split(".")
    base = ".".join(parts[: len(parts) - node.level + 1])
    return f"{base}.{node.module}" if node.module else base


# what a lazy table may be written with, besides literals and the names of such values
_TABLE_BUILTINS = {"dict": dict, "list": list, "set": set, "sorted": sorted, "tuple": tuple}


def _evaluate(expr: ast.expr, env: dict[str, object], path: Path) -> object:
    return eval(compile(ast.Expression(expr), str(path), "eval"), env)


def _constants(
    name: str, modules: dict[str, Path], seen: frozenset[str] = frozenset()
) -> dict[str, object]:
    """The module-level names of module ``name`` whose values need only literals, the
    builtins of ``_TABLE_BUILTINS`` and such names that it imports by name from the
    package's modules (how a lazy table is written); every other assignment is left out."""
    path, seen = modules[name], seen | {name}
    env: dict[str, object] = {"__name__": name, "__builtins__": _TABLE_BUILTINS}
    for node in ast.parse(path.read_text(encoding="utf-8"), filename=str(path)).body:
        if isinstance(node, ast.ImportFrom) and _stem(node, _package(name, path)) in modules:
            stem = _stem(node, _package(name, path))
            there = {} if stem in seen else _constants(stem, modules, seen)
            env |= {a.asname or a.name: there[a.name] for a in node.names if a.name in there}
        elif isinstance(node, ast.Assign | ast.AnnAssign) and node.value is not None:
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if not all(isinstance(t, ast.Name) for t in targets):
                continue
            try:
                value = _evaluate(node.value, env, path)
            except Exception:  # needs more than constants: not part of a table
                continue
            env |= {t.id: value for t in targets if isinstance(t, ast.Name)}
    return env


def _attach_calls(tree: ast.Module, package: str, root: str) -> list[ast.Call]:
    """The module-level calls of ``stretchcap._lazy.attach`` in a module (by the names its
    imports give the function or its module)."""
    lazy = f"{root}._lazy"
    funcs, mods = set(), set()
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            stem = _stem(node, package)
            funcs |= {a.asname or a.name for a in node.names if stem == lazy and a.name == "attach"}
            mods |= {a.asname or a.name for a in node.names if f"{stem}.{a.name}" == lazy}
    calls = []
    for node in tree.body:
        call = getattr(node, "value", None)
        if not isinstance(call, ast.Call):
            continue
        f = call.func
        if (isinstance(f, ast.Name) and f.id in funcs) or (
            isinstance(f, ast.Attribute) and f.attr == "attach"
            and isinstance(f.value, ast.Name) and f.value.id in mods
        ):  # fmt: skip
            calls.append(call)
    return calls


def _lazy_imports(name: str, tree: ast.Module, modules: dict[str, Path]) -> list[Import]:
    """The modules named by the lazy tables (``attach(package, where, submodules)``) that
    module ``name`` makes: each name's module, and each submodule."""
    path, found = modules[name], []
    for call in _attach_calls(tree, _package(name, path), name.split(".")[0]):
        env = _constants(name, modules)
        try:
            args = [_evaluate(a, env, path) for a in call.args]
            kwargs = {k.arg: _evaluate(k.value, env, path) for k in call.keywords if k.arg}
            table = inspect.signature(attach).bind(*args, **kwargs)
        except Exception as exc:  # a table must be seen: refuse one that cannot be read
            raise AssertionError(f"{name} line {call.lineno}: cannot read its lazy table") from exc
        table.apply_defaults()
        package, where, subs = table.arguments.values()
        targets = [*where.values(), *(f"{package}.{s}" for s in subs)]
        when = FACADE if "." not in name else LAZY  # the package root's table: its facade
        found += [Import(name, t, call.lineno, when) for t in dict.fromkeys(targets)]
    return found


def collect(root: Path) -> list[Import]:
    """Every import in the package folder ``root`` (its name is the package's name), the
    names of its lazy tables included."""
    modules = module_files(root)
    found = []
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node, when in _walk(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                stem = _stem(node, _package(name, path))
                # ``from pkg import sub`` imports the submodule when there is one
                targets = [
                    f"{stem}.{a.name}" if f"{stem}.{a.name}" in modules else stem
                    for a in node.names
                ]
            found += [Import(name, t, node.lineno, when) for t in dict.fromkeys(targets)]
        found += _lazy_imports(name, tree, modules)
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
        if imp.when == FACADE:
            continue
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
    """Circles of imports that run (at module level, in a function or through a lazy table;
    not under TYPE_CHECKING) between stretchcap modules (packages as their module; between
    the files themselves with ``files=True``): one closed path per group of modules that
    reach each other, the shortest through its first module."""
    key = (lambda n: n) if files else (lambda n: top(n, package))
    graph: dict[str, set[str]] = {}
    for imp in imports:
        if imp.when not in (TYPING, FACADE) and imp.target.split(".")[0] == package:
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


def _circles(imports: list[Import]) -> list[list[str]]:
    return cycles(imports) + cycles(imports, files=True)


def test_no_import_circles():
    imports = [imp for imp in collect(SRC) if imp.when != TYPING]
    rest = [imp for imp in imports if (imp.source, imp.target) not in KNOWN_CIRCLE_IMPORTS]
    found = _circles(rest)
    assert not found, "import circles:\n" + "\n".join(" → ".join(c) for c in found)
    seen = {(imp.source, imp.target) for imp in imports}
    gone = [f"{k}: {why}" for k, why in KNOWN_CIRCLE_IMPORTS.items() if k not in seen]
    assert not gone, "no longer imported; remove from KNOWN_CIRCLE_IMPORTS:\n" + "\n".join(gone)
    opened = [f"{k}: {why}" for k, why in KNOWN_CIRCLE_IMPORTS.items()
              if not _circles([*rest, Import(*k, line=0, when=FUNCTION)])]  # fmt: skip
    assert not opened, "closes no circle; remove from KNOWN_CIRCLE_IMPORTS:\n" + "\n".join(opened)


def facade_uses(root: Path) -> list[str]:
    """Where a module of the package reaches a name of the root's facade through the root
    (``from stretchcap import analyze``, ``stretchcap.analyze``) instead of from its home."""
    package, names, found = root.name, _facade_names(root), []
    for name, path in module_files(root).items():
        if name == package:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and _stem(node, _package(name, path)) == package:
                found += [f"{name} line {node.lineno}: {a.name}" for a in node.names
                          if a.name in names]  # fmt: skip
            elif (isinstance(node, ast.Attribute) and node.attr in names
                  and isinstance(node.value, ast.Name) and node.value.id == package):  # fmt: skip
                found.append(f"{name} line {node.lineno}: {package}.{node.attr}")
    return found


def _facade_names(root: Path) -> set[str]:
    """The names (not the subpackages) of the root's lazy table."""
    path = root / "__init__.py"
    tree = ast.parse(path.read_text(encoding="utf-8"))
    env = _constants(root.name, module_files(root))
    names: set[str] = set()
    for call in _attach_calls(tree, root.name, root.name):
        bound = inspect.signature(attach).bind(*[_evaluate(a, env, path) for a in call.args])
        names |= set(bound.arguments.get("where", {}))
    return names


def test_the_library_reaches_no_name_through_the_facade():
    assert _facade_names(SRC), "the package root has no facade"
    found = facade_uses(SRC)
    assert not found, "import these from their own module:\n" + "\n".join(found)


def test_the_facade_gives_the_entry_points_lazily():
    code = (
        "import sys, stretchcap; heavy = 'stretchcap.report' in sys.modules; "
        "print(heavy, sorted(set(stretchcap.__all__) - set(dir(stretchcap))), "
        "stretchcap.predict.__module__, stretchcap.analyze.__module__)"
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(SRC.parent), os.environ.get("PYTHONPATH", "")]),
    }
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120, check=True)  # fmt: skip
    heavy, missing, predict, analyze = run.stdout.split()
    assert (heavy, missing) == ("False", "[]"), run.stdout  # nothing loaded before use
    assert predict.startswith("stretchcap.capacitance") and analyze.startswith("stretchcap.report")


def test_checker_sees_a_facade_use(tmp_path):
    root = _tree(tmp_path, {
        "__init__.py": (
            "from stretchcap._lazy import attach\n"
            "_facade, __dir__ = attach(__name__, {'analyze': 'stretchcap.report'})\n"
        ),
        "_lazy.py": "", "report.py": "from stretchcap import errors\n", "errors.py": "",
        "pipeline.py": "import stretchcap\nfrom stretchcap import analyze\nx = stretchcap.analyze\n",
    })  # fmt: skip
    assert facade_uses(root) == ["stretchcap.pipeline line 2: analyze",
                                 "stretchcap.pipeline line 3: stretchcap.analyze"]  # fmt: skip
    imports = collect(root)
    assert [
        i.when for i in imports if i.source == "stretchcap" and i.target.endswith("report")
    ] == [FACADE]
    assert not layer_violations(imports) and not cycles(imports)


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


def test_checker_sees_module_level_circles(tmp_path):
    root = _tree(tmp_path, {
        "geometry.py": "from stretchcap import poisson\n",
        "poisson.py": "import stretchcap.geometry\n",
        # an import under TYPE_CHECKING never runs: no circle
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


def test_checker_sees_a_circle_closed_by_an_import_in_a_function(tmp_path):
    root = _tree(tmp_path, {
        # closed inside a function, as a circle hidden from an import-time check is
        "calibration/__init__.py": "", "calibration/fit.py": (
            "def fit():\n    from stretchcap.cycles import branches\n"),
        "cycles/__init__.py": "from .reading import branches\n",
        "cycles/reading.py": "from stretchcap.calibration.fit import fit\n",
        # in a method, and a TYPE_CHECKING block inside a function: the method's import runs,
        # the other never does
        "sync.py": "class Clock:\n    def f(self):\n        from stretchcap import measurement\n",
        "measurement.py": "import stretchcap.sync\n",
        "stats.py": "from stretchcap import fem\n",
        "fem.py": (
            "from typing import TYPE_CHECKING\n"
            "def f():\n    if TYPE_CHECKING:\n        from stretchcap.stats import band\n"
        ),
    })  # fmt: skip
    imports = collect(root)
    when = {(i.source, i.target): i.when for i in imports}
    assert when[("stretchcap.sync", "stretchcap.measurement")] == FUNCTION
    assert when[("stretchcap.fem", "stretchcap.stats")] == TYPING
    assert cycles(imports) == [
        ["calibration", "cycles", "calibration"],
        ["measurement", "sync", "measurement"],
    ]
    assert cycles(imports, files=True) == [
        ["stretchcap.calibration.fit", "stretchcap.cycles", "stretchcap.cycles.reading",
         "stretchcap.calibration.fit"],
        ["stretchcap.measurement", "stretchcap.sync", "stretchcap.measurement"],
    ]  # fmt: skip


def test_checker_sees_a_circle_through_a_lazy_table(tmp_path):
    root = _tree(tmp_path, {
        "_lazy.py": "",
        # a table of names → modules, written with a name imported from another module
        "io/__init__.py": (
            "from stretchcap._lazy import attach\nfrom stretchcap.io._names import READERS\n"
            "_WHERE = {n: f'stretchcap.io.{m}' for m, names in READERS.items() for n in names}\n"
            "__getattr__, __dir__ = attach(__name__, _WHERE)\n"
        ),
        "io/_names.py": "READERS = {'lcr': ['read_lcr']}\n",
        "io/lcr.py": "from stretchcap.calibration import CalibratedModel\n",
        # submodules by name, the function reached through its module
        "calibration/__init__.py": (
            "from stretchcap import _lazy\n"
            "__getattr__, __dir__ = _lazy.attach(__name__, "
            "dict.fromkeys(['read_data'], 'stretchcap.io.lcr'), submodules=('model',))\n"
        ),
        "calibration/model.py": "",
    })  # fmt: skip
    imports = collect(root)
    lazy = sorted((i.source, i.target) for i in imports if i.when == LAZY)
    assert lazy == [
        ("stretchcap.calibration", "stretchcap.calibration.model"),
        ("stretchcap.calibration", "stretchcap.io.lcr"),
        ("stretchcap.io", "stretchcap.io.lcr"),
    ]
    assert cycles(imports) == [["calibration", "io", "calibration"]]
    assert cycles(imports, files=True) == [
        ["stretchcap.calibration", "stretchcap.io.lcr", "stretchcap.calibration"],
    ]


def test_checker_refuses_a_lazy_table_it_cannot_read(tmp_path):
    root = _tree(tmp_path, {
        "io/__init__.py": (
            "import os\nfrom stretchcap._lazy import attach\n"
            "__getattr__, __dir__ = attach(__name__, {'read_x': os.environ['READER']})\n"
        ),
    })  # fmt: skip
    with pytest.raises(AssertionError, match="stretchcap.io line 3: cannot read its lazy table"):
        collect(root)


def test_checker_sees_a_module_without_a_layer(tmp_path):
    root = _tree(tmp_path, {"poisson.py": "", "helpers/__init__.py": "", "gadgets.py": ""})
    assert unclassified(root) == ["gadgets", "helpers"]
