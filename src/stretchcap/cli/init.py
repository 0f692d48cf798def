"""``init``: a commented ``experiment.toml`` from the lab files found in a folder."""

from __future__ import annotations

from typing import Any

import click

from stretchcap import paper
from stretchcap.cli._common import cli


def _pairs(values: tuple[str, ...], option: str) -> list[tuple[str, str]]:
    """``NAME=VALUE`` option values as pairs; a value without ``=`` is refused."""
    out = []
    for text in values:
        name, sep, value = text.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise click.BadParameter(f"{text!r}: expected NAME=VALUE", param_hint=option)
        out.append((name.strip(), value.strip()))
    return out


def _designs(values: tuple[str, ...]) -> dict[str, Any] | None:
    from stretchcap.io._common import check_name
    from stretchcap.io.scan import DesignSpec

    designs = {}
    for name, value in _pairs(values, "--design"):
        check_name(name, "--design")
        try:
            numbers = [float(v) for v in value.split(",")]
        except ValueError:
            numbers = []
        if len(numbers) not in (3, 4) or not all(n > 0 for n in numbers):
            raise click.BadParameter(
                f"{name}={value}: expected L,W,T[,EPS_R] (mm, all > 0)", param_hint="--design"
            )
        highs = (paper.MAX_OPTION_LENGTH_MM,) * 3 + (paper.MAX_OPTION_EPS_R,)
        for what, n, high in zip(("L", "W", "T", "EPS_R"), numbers, highs, strict=False):
            if not n <= high:  # NaN and inf too
                unit = "" if what == "EPS_R" else " mm"
                raise click.BadParameter(
                    f"{name}={value}: {what} at most {high:g}{unit}", param_hint="--design"
                )
        designs[name] = DesignSpec(*numbers)
    return designs or None


def _px(values: tuple[str, ...]) -> dict[str, float]:
    out = {}
    for name, value in _pairs(values, "--px-per-mm"):
        try:
            out[name] = float(value)
        except ValueError:
            out[name] = float("nan")
        if not out[name] > 0:
            raise click.BadParameter(
                f"{name}={value}: expected a number > 0", param_hint="--px-per-mm"
            )
        if not out[name] <= paper.MAX_PX_PER_MM:  # NaN and inf too
            raise click.BadParameter(
                f"{name}={value}: at most {paper.MAX_PX_PER_MM:g}", param_hint="--px-per-mm"
            )
    return out


def _views(values: tuple[str, ...]) -> dict[str, str]:
    from stretchcap.io.manifest import VIEWS

    views = dict(_pairs(values, "--view"))
    for name, view in views.items():
        if view not in VIEWS:
            raise click.BadParameter(
                f"{name}={view}: expected width or thickness", param_hint="--view"
            )
    return views


def ascii_path(path: Any, root: Any) -> str:
    """A found path relative to the folder, on one line (control characters escaped)."""
    text = path.relative_to(root).as_posix()
    return "".join(ch if ch.isprintable() else ascii(ch)[1:-1] for ch in text)


@cli.command("init")
@click.argument("folder", metavar="FOLDER", type=click.Path(file_okay=False))
@click.option("--force", is_flag=True, help="Replace an existing FOLDER/experiment.toml.")
@click.option(
    "--design",
    "designs",
    multiple=True,
    metavar="NAME=L,W,T[,EPS_R]",
    help="A design: gauge length, width, dielectric thickness [mm] (and ε_r). Repeatable.",
)
@click.option(
    "--view",
    "views",
    multiple=True,
    metavar="SAMPLE=width|thickness",
    help="What the camera saw of a sample. Repeatable.",
)
@click.option(
    "--px-per-mm",
    "px",
    multiple=True,
    metavar="SAMPLE=F",
    help="A sample's camera scale [px/mm]. Repeatable.",
)
def init_cmd(
    folder: str, force: bool, designs: tuple[str, ...], views: tuple[str, ...], px: tuple[str, ...]
) -> None:
    """Write FOLDER/experiment.toml from the lab files found in FOLDER.

    Tensile logs, LCR logs, frames (folders, videos, TIFF stacks) and frame-time files are
    told by their content and grouped into samples by name (a folder per sample, a folder per
    instrument with files named by sample, or a shared name prefix). Every
    default is written out; each guess and placeholder is marked 'TODO confirm'. Files no
    reader recognises are listed in the manifest and on stderr. An existing manifest is
    replaced only with --force.
    """
    from stretchcap.io.manifest_writer import write_manifest
    from stretchcap.io.scan import draft_manifest, scan_lab

    spec, view_map, px_map = _designs(designs), _views(views), _px(px)
    scan = scan_lab(folder)
    text = draft_manifest(scan, spec, view_map, px_map)
    path = write_manifest(folder, text, force=force)
    for p in scan.unrecognised:
        why = scan.reasons.get(p)
        click.echo(f"unrecognised: {ascii_path(p, scan.root)}{f': {why}' if why else ''}", err=True)
    for p, why in scan.skipped:
        click.echo(f"note: skipped {ascii_path(p, scan.root)}: {why}", err=True)
    for s in scan.samples:
        if not s.complete:  # named with every file it has: frames are never left unsaid
            missing = " and no ".join(k for k in ("tensile", "lcr") if k not in s.files)
            have = ", ".join(f"{k} {ascii_path(f.path, scan.root)}" for k, f in s.files.items())
            click.echo(
                f"incomplete sample {s.id} (no {missing} log), not written: {have}", err=True
            )
        for f in s.extra:
            click.echo(
                f"note: also found for {s.id}, not used: {ascii_path(f.path, scan.root)} ({f.kind})",
                err=True,
            )
    todo = text.count("TODO confirm")
    click.echo(f"{path} ({todo} value(s) marked TODO confirm)")
