"""Sphinx configuration of the stretchcap documentation (``make docs`` → ``build/site``).

Five things are made at build time, none of them committed:

- ``api/`` and ``commands/``: one page per module of :data:`API_MODULES` (autodoc) and one
  page per command of the ``stretchcap.cli.cli`` group (sphinx-click); each folder ignores
  itself in git;
- the gallery's figures: those of ``make demo``'s ``stretchcap-demo/`` when the same code
  made it (its ``code_sha256`` stamp), else of ``stretchcap demo --out build/docs-demo``,
  run once and reused while the code is the same; the environment variable
  ``STRETCHCAP_DOCS_DEMO`` names another demo folder to use instead;
- KaTeX: its style sheet and fonts come from the npm registry (``make docs`` installs the
  KaTeX that sphinxcontrib-katex bundles into ``build/katex``), so math renders offline;
- the table of lab-file formats in ``lab-files.md``: the registry's own
  (:func:`stretchcap.io.formats.formats_table`), so a registered format is listed; the
  table of instrument drivers in ``acquisition.md`` and of the models' parameters in
  ``models.md`` likewise (:func:`stretchcap.instruments.registry.drivers_table`,
  :func:`stretchcap.capacitance.registry.parameters_table`);
- ``notebooks/``: the notebooks of ``examples/``, rendered by myst-nb with the outputs stored
  by ``docs/notebook_outputs.py`` (``make docs`` and ``tests/test_notebooks.py`` write them)
  while those are of this code and notebook, else without outputs; the build executes
  nothing (``nb_execution_mode = "off"``): the lab-files notebook simulates and analyses a
  campaign of its own, about a minute, which would be a second demo run per build.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import json
import logging
import os
import pkgutil
import shutil
import subprocess
import sys
import types
from pathlib import Path

from docutils import nodes
from sphinx.errors import ConfigError
from sphinx.util.logging import WarningStreamHandler, get_node_location

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
BUILD = ROOT / "build"
sys.path.insert(0, str(ROOT / "src"))

import sphinxcontrib.katex  # noqa: E402

import stretchcap  # noqa: E402
from stretchcap.cli import all_commands  # noqa: E402

project = "stretchcap"
author = "the stretchcap authors"
release = version = stretchcap.__version__
copyright = "stretchcap authors"

extensions = [
    "myst_nb",  # MyST Markdown pages (myst-parser) and the notebooks
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinxcontrib.katex",
    "sphinx_click",
]
source_suffix = {".md": "myst-nb", ".rst": "restructuredtext", ".ipynb": "myst-nb"}
nb_execution_mode = "off"  # the outputs stored by docs/notebook_outputs.py (above)
exclude_patterns = ["_build"]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
# the existing format pages start at level 2 below their title now and then; a word of a free-
# text parameter type ("sequence of (strain, nu) pairs") may name several attributes
suppress_warnings = ["myst.header", "ref.python"]

html_theme = "furo"
html_title = f"stretchcap {release}"
html_static_path: list[str] = []

# numpydoc docstrings with Sphinx roles (:func:, :data:, :math:, .. math:: with labels)
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_preserve_defaults = True
# array types by their names, not their expansions (``ArrayLike`` is a union of eight types,
# ``NDArray[np.float64]`` an ``ndarray[tuple[Any, ...], dtype[float64]]``)
autodoc_type_aliases = {
    "ArrayLike": "numpy.typing.ArrayLike",
    "FloatArray": "stretchcap._arrays.FloatArray",
    "Numeric": "stretchcap._arrays.Numeric",
}

# Modules on the light commands' path import pathlib only for type checking (it costs their
# start-up); autodoc evaluates their annotations, so it is given the name here.
for _module in ("stretchcap.calibration.model", "stretchcap.io.model_file"):
    vars(importlib.import_module(_module)).setdefault("Path", Path)

# ---------------------------------------------------------------------------------------------
# API reference: one page per module, grouped by the layers of docs/architecture.md.

API_MODULES = {
    "Physics": [
        "paper",
        "poisson",
        "geometry",
        "capacitance",
        "materials",
        "laminate",
        "fem",
        "stats",
        "design",
    ],
    "Lab files and frames": ["io", "measurement", "sync", "imaging", "calibration"],
    "Workflow": ["pipeline", "virtual_lab", "export", "report"],
}


def _submodules(package: str) -> list[str]:
    """The public modules of a package (no leading underscore), sorted: every one has its
    section on the package's page, so a module added is a module documented."""
    found = pkgutil.iter_modules(importlib.import_module(f"stretchcap.{package}").__path__)
    return sorted(m.name for m in found if not m.name.startswith("_"))


# the packages whose page documents each submodule once, in its own section
SUBMODULE_PAGES = ("io", "fem")


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def _generated_folder(name: str) -> Path:
    folder = DOCS / name
    folder.mkdir(exist_ok=True)
    _write_if_changed(folder / ".gitignore", "# written by docs/conf.py at every build\n*\n")
    return folder


def _facade_page() -> str:
    """The page of ``import stretchcap``: the package's docstring and a table of its entry
    points, each linked to where it is documented (its defining module's page), from the
    facade's own table (``stretchcap._ENTRY_POINTS``), so an entry point added is listed."""
    import stretchcap

    rows = []
    for name, module in stretchcap._ENTRY_POINTS.items():
        obj = getattr(importlib.import_module(module), name)
        summary = (inspect.getdoc(obj) or "").split("\n\n")[0].replace("\n", " ")
        role = "class" if inspect.isclass(obj) else "func"
        home = obj.__module__ if module.removeprefix("stretchcap.") in SUBMODULE_PAGES else module
        link = f"{{py:{role}}}`stretchcap.{name} <{home}.{name}>`"
        rows.append(f"| {link} | `{module}` | {summary.replace('|', '∣')} |\n")
    return (
        "# `stretchcap`\n\n```{eval-rst}\n.. automodule:: stretchcap\n   :no-members:\n```\n\n"
        "| entry point | defined in | what it does |\n|---|---|---|\n" + "".join(rows)
    )


def _api_pages() -> None:
    folder = _generated_folder("api")
    _write_if_changed(folder / "stretchcap.md", _facade_page())
    toc = ["\n```{toctree}\n:caption: The package\n:maxdepth: 1\n\nstretchcap\n```\n"]
    for group, modules in API_MODULES.items():
        toc.append(f"\n```{{toctree}}\n:caption: {group}\n:maxdepth: 1\n\n")
        toc.extend(f"{m}\n" for m in modules)
        toc.append("```\n")
        for m in modules:
            body = f"# `stretchcap.{m}`\n\n```{{eval-rst}}\n.. automodule:: stretchcap.{m}\n"
            if m in SUBMODULE_PAGES:
                body += "   :no-members:\n"
                for sub in _submodules(m):
                    body += f"\n.. automodule:: stretchcap.{m}.{sub}\n"
            body += "```\n"
            _write_if_changed(folder / f"{m}.md", body)
    index = (
        "# API reference\n\nGenerated from the numpydoc docstrings. Inside the library every "
        "quantity is SI (m, F, Pa, s) and strain is a fraction (1.5 = 150 %).\n" + "".join(toc)
    )
    _write_if_changed(folder / "index.md", index)


# sphinx-click documents `module:attribute`; the commands of the group are not attributes of
# stretchcap.cli (and the module becomes a package), so they are offered by name here
# (all_commands: every command's module imported; the group imports them when asked).
_COMMANDS = types.ModuleType("_stretchcap_commands")
for _name, _command in all_commands().items():
    setattr(_COMMANDS, _name, _command)
sys.modules[_COMMANDS.__name__] = _COMMANDS


def _command_pages() -> None:
    folder = _generated_folder("commands")
    names = sorted(all_commands())
    for name in names:
        # in eval-rst: sphinx-click writes reStructuredText for the nested parser
        page = (
            f"```{{eval-rst}}\n.. click:: _stretchcap_commands:{name}\n"
            f"   :prog: stretchcap {name}\n   :nested: full\n```\n"
        )
        _write_if_changed(folder / f"{name}.md", page)
    index = (
        "# Commands\n\nOne page per command of `stretchcap`, generated from the commands' "
        "`--help`. Every command exits 0 on success and 2 on bad input with one line "
        "`stretchcap: error: …` on stderr; `--format json` prints one JSON object.\n\n"
        "```{toctree}\n:maxdepth: 1\n\n" + "".join(f"{n}\n" for n in names) + "```\n"
    )
    _write_if_changed(folder / "index.md", index)


# ---------------------------------------------------------------------------------------------
# gallery: the report's figures of one cached demo run

CODE_STAMP = "code_sha256"  # written by `stretchcap demo` beside campaign/ and results/


def _made_by_this_code(folder: Path) -> bool:
    from stretchcap._hashing import code_sha256

    stamp = folder / CODE_STAMP
    return (
        stamp.is_file()
        and stamp.read_text(encoding="utf-8").strip() == code_sha256()
        and (folder / "results" / "figures" / "figure_3b.png").is_file()
    )


def _demo_folder() -> Path:
    """The demo run the gallery shows: the folder ``STRETCHCAP_DOCS_DEMO`` names (the test
    suite's one demo of the session); else ``make demo``'s ``stretchcap-demo/`` when this
    code made it (its code fingerprint matches); else ``build/docs-demo``, run once here
    and reused while the code is the same."""
    given = os.environ.get("STRETCHCAP_DOCS_DEMO")
    if given:
        return Path(given)
    for folder in (ROOT / "stretchcap-demo", BUILD / "docs-demo"):
        if _made_by_this_code(folder):
            return folder
    demo = BUILD / "docs-demo"
    print(f"docs: running `stretchcap demo --out {demo}` once for the gallery", flush=True)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), *sys.path[1:]]))
    run = subprocess.run(
        [sys.executable, "-m", "stretchcap", "demo", "--out", str(demo), "--force"],
        env=env, capture_output=True, text=True,
    )  # fmt: skip
    if run.returncode != 0:
        raise ConfigError(f"`stretchcap demo` failed for the gallery:\n{run.stderr}")
    return demo


DEMO = BUILD / "docs-demo"  # set by _demo_figures before the gallery is filled


def _demo_figures() -> None:
    global DEMO
    DEMO = _demo_folder()


def _gallery_page() -> str:
    from stretchcap import report

    results = json.loads((DEMO / "results" / "results.json").read_text(encoding="utf-8"))
    out = []
    for name in report.figures_for(report.FigureData.from_files(results)):
        label = name.removeprefix("figure_")
        rel = os.path.relpath(DEMO / "results" / "figures" / f"{name}.png", DOCS)
        out.append(
            f"## Figure {label}\n\n```{{figure}} {rel}\n:alt: Figure {label}\n:width: 100%\n\n"
            f"{report.CAPTIONS[name]}\n```\n"
        )
    return (
        f"\n*Campaign: {results.get('campaign', 'virtual')}, stretchcap "
        f"{results.get('stretchcap_version', release)}.*\n\n" + "\n".join(out)
    )


def _fill_gallery(app, docname, source) -> None:  # noqa: ANN001 (Sphinx event signature)
    if docname == "gallery":
        source[0] = source[0].replace("<!-- figures -->", _gallery_page())


# ---------------------------------------------------------------------------------------------
# lab-files: the formats of the registry, as the registry has them

FORMATS_MARKER = "<!-- formats -->"


def _fill_formats(app, docname, source) -> None:  # noqa: ANN001 (Sphinx event signature)
    if docname == "lab-files":
        from stretchcap.io.formats import formats_table

        if FORMATS_MARKER not in source[0]:
            raise ConfigError(f"docs/lab-files.md lost its {FORMATS_MARKER} line")
        source[0] = source[0].replace(FORMATS_MARKER, formats_table())


# ---------------------------------------------------------------------------------------------
# acquisition: the instrument drivers of the registry, as the registry has them

# models: the capacitance models' parameter tables, likewise

INSTRUMENTS_MARKER = "<!-- instruments -->"
PARAMETERS_MARKER = "<!-- model parameters -->"


def _fill_registry_tables(app, docname, source) -> None:  # noqa: ANN001 (Sphinx event signature)
    if docname == "acquisition":
        from stretchcap.instruments.registry import drivers_table

        marker, table = INSTRUMENTS_MARKER, drivers_table()
    elif docname == "models":
        from stretchcap.capacitance.registry import parameters_table

        marker, table = PARAMETERS_MARKER, parameters_table()
    else:
        return
    if marker not in source[0]:
        raise ConfigError(f"docs/{docname}.md lost its {marker} line")
    source[0] = source[0].replace(marker, table)


# ---------------------------------------------------------------------------------------------
# notebooks: examples/*.ipynb with their stored outputs (docs/notebook_outputs.py)

_spec = importlib.util.spec_from_file_location("notebook_outputs", DOCS / "notebook_outputs.py")
notebook_outputs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(notebook_outputs)


def _notebook_pages() -> None:
    folder = _generated_folder("notebooks")
    for path in notebook_outputs.notebooks():
        executed = notebook_outputs.stored(path)
        if executed is None:
            print(
                f"docs: examples/{path.name} rendered without outputs (none stored for this "
                "code): `python docs/notebook_outputs.py` executes it, as `make docs` does",
                flush=True,
            )
        _write_if_changed(folder / path.name, (executed or path).read_text(encoding="utf-8"))


# ---------------------------------------------------------------------------------------------
# KaTeX from the npm registry: sphinxcontrib-katex ships KaTeX's JavaScript; its style sheet
# and fonts come from the same KaTeX version, installed by `make docs`.

KATEX_VERSION = sphinxcontrib.katex.katex_version
KATEX_DIST = BUILD / "katex" / "node_modules" / "katex" / "dist"


def _katex_static() -> Path:
    package = KATEX_DIST.parent / "package.json"
    if not package.exists():
        raise ConfigError(
            f"KaTeX {KATEX_VERSION} is missing from {KATEX_DIST.parent}: run `make docs` (it "
            f"needs npm: `npm install --prefix build/katex katex@{KATEX_VERSION}`)"
        )
    found = json.loads(package.read_text(encoding="utf-8"))["version"]
    if found != KATEX_VERSION:
        raise ConfigError(
            f"{KATEX_DIST.parent} holds KaTeX {found}, sphinxcontrib-katex bundles "
            f"{KATEX_VERSION}: delete build/katex and run `make docs` again"
        )
    static = BUILD / "katex" / "static"  # the style sheet with fonts/ beside it, as it expects
    static.mkdir(exist_ok=True)
    shutil.copy2(KATEX_DIST / "katex.min.css", static)
    shutil.copytree(KATEX_DIST / "fonts", static / "fonts", dirs_exist_ok=True)
    return static


# ---------------------------------------------------------------------------------------------
# Docstring errors in src/ found by this build, to be fixed there by the modules' owners (the
# docs branch does not edit src/). Each is reported as a note, not a warning; every other
# warning fails the build. Remove an entry when its docstring is fixed.

KNOWN_DOCSTRING_ISSUES: list[tuple[str, str]] = [
    # (object whose docstring it is, start of the message): none today
]


class _KnownDocstringIssues(logging.Filter):
    def __init__(self) -> None:
        super().__init__()
        self.seen: list[str] = []

    def filter(self, record: logging.LogRecord) -> bool:
        where = getattr(record, "location", None)
        if isinstance(where, nodes.Node):
            where = get_node_location(where)
        where, message = str(where or ""), record.getMessage()
        for obj, start in KNOWN_DOCSTRING_ISSUES:
            if where.endswith(f"docstring of {obj}") or f"docstring of {obj}:" in where:
                if message.startswith(start):
                    self.seen.append(f"{where}: {message.splitlines()[0]}")
                    return False
        return True


_known = _KnownDocstringIssues()


def _report_known(app, exception) -> None:  # noqa: ANN001
    if _known.seen:
        print(
            f"docs: {len(_known.seen)} known docstring issues in src/ (docs/conf.py "
            "KNOWN_DOCSTRING_ISSUES):\n  " + "\n  ".join(_known.seen),
            file=sys.stderr,
        )


katex_css_path = "katex.min.css"
katex_options = "{throwOnError: true}"


def setup(app) -> None:  # noqa: ANN001
    _api_pages()
    _command_pages()
    _notebook_pages()
    _demo_figures()
    app.config.html_static_path.append(str(_katex_static()))
    app.connect("source-read", _fill_gallery)
    app.connect("source-read", _fill_formats)
    app.connect("source-read", _fill_registry_tables)
    for handler in logging.getLogger("sphinx").handlers:
        if isinstance(handler, WarningStreamHandler):
            handler.filters.insert(0, _known)  # before the filter that counts warnings
    app.connect("build-finished", _report_known)
