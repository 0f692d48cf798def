"""The documentation site builds with warnings as errors (what ``make docs`` runs).

Needs the docs extra (Sphinx and friends, part of the test extra) and KaTeX from npm in
build/katex (``make docs`` installs it; this test does too when npm is on the PATH). The
gallery uses the session's one demo run (``demo_run``, conftest.py) instead of a run of its
own in build/docs-demo.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
KATEX = ROOT / "build" / "katex"

pytest.importorskip("sphinx", reason="the docs need the docs extra: pip install -e '.[docs]'")
katex_ext = pytest.importorskip(
    "sphinxcontrib.katex", reason="the docs need the docs extra: pip install -e '.[docs]'"
)
for _module in ("myst_parser", "myst_nb", "furo", "sphinx_click"):
    pytest.importorskip(_module, reason="the docs need the docs extra: pip install -e '.[docs]'")


def _katex() -> None:
    if (KATEX / "node_modules" / "katex" / "package.json").exists():
        return
    npm = shutil.which("npm")
    if npm is None:
        pytest.skip("the docs need npm for KaTeX (math); `make docs` says the same")
    try:
        subprocess.run(
            [npm, "install", "--prefix", str(KATEX), "--no-save", "--no-audit", "--no-fund",
             f"katex@{katex_ext.katex_version}"],
            check=True, capture_output=True, timeout=300,
        )  # fmt: skip
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as exc:
        pytest.skip(f"npm could not fetch KaTeX from the registry ({type(exc).__name__})")


def _notebook_outputs():
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "notebook_outputs", ROOT / "docs" / "notebook_outputs.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_site_builds_strict(tmp_path, demo_run):
    _katex()
    site = tmp_path / "site"
    # the notebooks' stored outputs (tests/test_notebooks.py, make docs) that are current
    outputs = _notebook_outputs()
    current = [p.stem for p in outputs.notebooks() if outputs.stored(p) is not None]
    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT / "src"), os.environ.get("PYTHONPATH")])),
        STRETCHCAP_DOCS_DEMO=str(demo_run / "run"),  # the session's one demo (conftest.py)
    )
    run = subprocess.run(
        [sys.executable, "-m", "sphinx", "-E", "-W", "--keep-going", "-q", "-b", "html",
         "-d", str(tmp_path / "doctrees"), str(ROOT / "docs"), str(site)],
        cwd=ROOT, env=env, capture_output=True, text=True,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    # every page the issue asks for, a page per command, the gallery's figures, local KaTeX
    from stretchcap.cli import all_commands

    for page in ("getting-started", "lab-files", "models", "gallery", "manifest", "results",
                 "model-file", "architecture", "api/paper", "api/capacitance", "api/virtual_lab"):  # fmt: skip
        assert (site / f"{page}.html").exists(), page
    for name in all_commands():
        assert (site / "commands" / f"{name}.html").exists(), name
    from stretchcap.io.formats import FORMATS

    lab_files = (site / "lab-files.html").read_text(encoding="utf-8")  # the registry's table
    assert all(f'<span class="pre">{name}</span>' in lab_files for name in FORMATS)
    assert "<!-- formats -->" not in lab_files
    gallery = (site / "gallery.html").read_text(encoding="utf-8")
    assert gallery.count('src="_images/figure_') == 8
    assert (site / "_static" / "katex.min.css").exists()
    assert (site / "_static" / "fonts" / "KaTeX_Main-Regular.woff2").exists()
    index = (site / "index.html").read_text(encoding="utf-8")
    assert "cdn.jsdelivr" not in index and "https://" not in index.split("<body")[0]
    # the facade's page: every entry point of `import stretchcap`, linked to its home page
    import stretchcap

    facade = (site / "api" / "stretchcap.html").read_text(encoding="utf-8")
    for name, module in stretchcap._ENTRY_POINTS.items():
        assert f"stretchcap.{name}</span>" in facade, name
        assert re.search(rf'href="[^"]*#{re.escape(module)}[.\w]*\.{name}"', facade), name
    paper = (site / "api" / "paper.html").read_text(encoding="utf-8")
    assert "INCOMPRESSIBLE_SUM" in paper and "NU_W_POINTS" in paper
    # the notebooks rendered (myst-nb), with their figures where outputs are stored
    for path in outputs.notebooks():
        page = (site / "notebooks" / f"{path.stem}.html").read_text(encoding="utf-8")
        title = json.loads(path.read_text(encoding="utf-8"))["cells"][0]["source"][0]
        assert f"<h1>{title.removeprefix('# ').strip()}" in page, path.stem
        if path.stem in current:
            assert re.search(r'<img [^>]*src="\.\./_images/', page), path.stem
    assert "figure_3b" in gallery and json.loads(
        (demo_run / "run" / "results" / "results.json").read_text()
    )
