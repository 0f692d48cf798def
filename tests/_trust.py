"""A small virtual campaign for the trust tests (issue 10), made once per test session.

:func:`make_small_campaign` simulates the standard design with two samples (one width, one
thickness view) at half the frames' size; the session fixture ``small_campaign``
(conftest.py) builds it once for every module. :func:`variant` copies it and edits the copy
(the manifest's text, files), so each test breaks one thing.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

from stretchcap.virtual_lab import simulate_campaign


def make_small_campaign(root: Path) -> Path:
    """The standard design, 2 samples, frame scale 0.5 (a second or two)."""
    return simulate_campaign(root / "campaign", designs=["standard"], samples=2, frame_scale=0.5)


def variant(campaign: Path, dest: Path, edit: Callable[[Path], None] | None = None) -> Path:
    """A copy of ``campaign`` at ``dest`` with ``edit(copy)`` applied."""
    shutil.copytree(campaign, dest)
    if edit is not None:
        edit(dest)
    return dest


def replace_in_manifest(old: str, new: str) -> Callable[[Path], None]:
    """An edit: ``old`` → ``new`` once in ``experiment.toml``."""

    def edit(root: Path) -> None:
        path = root / "experiment.toml"
        text = path.read_text(encoding="utf-8")
        assert old in text, old
        path.write_text(text.replace(old, new, 1), encoding="utf-8")

    return edit
