"""Session-wide campaigns: each shape simulated (and analyzed) once per test session.

Simulating and analyzing a campaign is most of the suite's cost, and many test modules need
the same small campaign. Each shape here is built once per session: under pytest-xdist a
session fixture runs once per *worker*, so the build goes into the session's common temporary
folder (``getbasetemp().parent`` under xdist) behind a file lock, and the first worker to
ask builds it while the others wait and reuse it.

The shared folders are read-only by contract: a test that edits files copies the folder
first (:func:`copy_of`, or ``_trust.variant``). Every shared tree is listed when built and
listed again when the session ends; a test that wrote into one fails the session there
(`SharedTreeChanged`) rather than leaking its edit into other tests.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
from filelock import FileLock


class SharedTreeChanged(AssertionError):
    """A test wrote into a shared campaign instead of a copy of it."""


def _listing(root: Path) -> dict[str, tuple[int, int]]:
    return {
        str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def _shared_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Where the shared trees live: ``$STRETCHCAP_TEST_SHARED`` when set (``make test`` sets
    it for its two pytest runs, the parallel and the serial one, so the second reuses what
    the first built), else the session's common temporary folder."""
    if given := os.environ.get("STRETCHCAP_TEST_SHARED"):
        root = Path(given)
    else:
        base = tmp_path_factory.getbasetemp()
        if os.environ.get("PYTEST_XDIST_WORKER"):
            base = base.parent  # the session's folder, common to every worker
        root = base / "shared"
    root.mkdir(exist_ok=True)
    return root


def build_once(
    request: pytest.FixtureRequest,
    tmp_path_factory: pytest.TempPathFactory,
    name: str,
    build: Callable[[Path], None],
) -> Path:
    """``<session>/shared/<name>``, made by ``build(path)`` once for all workers.

    A build that fails leaves no marker, so the next worker tries again (and fails the same
    way, with its own traceback) instead of reusing half a tree.
    """
    root = _shared_root(tmp_path_factory)
    target = root / name
    done = root / f"{name}.done"  # the tree's listing when it was built, as JSON
    with FileLock(str(root / f"{name}.lock")):
        if not done.exists():
            if target.exists():
                shutil.rmtree(target)
            build(target)
            done.write_text(json.dumps(_listing(target)), encoding="utf-8")
    # what the builder saw, so that an edit by another worker's test is caught here too
    before = {k: tuple(v) for k, v in json.loads(done.read_text(encoding="utf-8")).items()}

    def unchanged() -> None:
        after = _listing(target)
        if after != before:
            changed = sorted(set(before.items()) ^ set(after.items()))
            raise SharedTreeChanged(
                f"a test wrote into the shared {name!r} (copy it first): "
                + ", ".join(path for path, _ in changed[:5])
            )

    request.addfinalizer(unchanged)
    return target


def copy_of(tree: Path, dest: Path) -> Path:
    """A private copy of a shared tree, for a test that edits it."""
    shutil.copytree(tree, dest, symlinks=True)
    return dest


# ---------------------------------------------------------------------------------------------
# the shapes


@pytest.fixture(scope="session")
def small_campaign(request, tmp_path_factory) -> Path:
    """The standard design, 2 samples (one width, one thickness view), frames at half size,
    seed 0: the campaign of the trust, check, init, cache and report tests (read-only)."""
    from _trust import make_small_campaign

    def build(target: Path) -> None:
        target.mkdir()
        make_small_campaign(target)

    return build_once(request, tmp_path_factory, "small", build) / "campaign"


@pytest.fixture(scope="session")
def small_analysis(request, tmp_path_factory, small_campaign) -> Path:
    """``analyze`` of :func:`small_campaign` into a folder of its own, figures and report
    included (read-only; its ``out`` is the returned folder)."""
    from stretchcap.report import analyze  # the figures and report.html too

    return build_once(
        request, tmp_path_factory, "small-analysis", lambda t: analyze(small_campaign, t)
    )


@pytest.fixture(scope="session")
def demo_run(request, tmp_path_factory) -> Path:
    """``stretchcap demo --out DIR`` as a user runs it, once per session (read-only).

    ``DIR/stdout.txt`` holds what the command printed; ``DIR/exit_code`` its exit code. The
    demo test, the README test and the docs build share it.
    """
    from stretchcap.cli import main

    def build(target: Path) -> None:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            code = main(["demo", "--out", str(target / "run")])
        (target / "stdout.txt").write_text(out.getvalue(), encoding="utf-8")
        (target / "exit_code").write_text(str(code), encoding="utf-8")

    return build_once(request, tmp_path_factory, "demo", build)
