"""``check``: the pre-flight of ``analyze`` (reads every file, decodes no frame, writes nothing)."""

from __future__ import annotations

import json
from typing import Any

import click

from stretchcap.cli._common import cli


def _file_line(key: str, info: dict[str, Any]) -> str:
    if "error" in info:
        return f"  {key}: cannot be read: {info['error']}"
    if key == "frames":
        times = info["frame_times"]
        listed = (
            f"{times.get('rows', '?')} listed" if "error" not in times else "unreadable frame times"
        )
        if times.get("layout") == "names":
            listed += f", timed by their names ({times.get('pattern')})"
        sizes = ", ".join(f"{n} × {k}" for k, n in (info.get("sizes") or {}).items())
        return f"  frames: {info['files']} file(s), {listed}; headers: {sizes or 'none'}"
    span = info.get("time_span_s")
    how = ", ".join(
        f"{k} {info[k]!r}"
        for k in ("format", "layout", "function", "delimiter", "decimal")
        if k in info
    )
    units = info.get("units")
    table = info.get("description")
    if table:  # the sample's [formats.NAME] table, as the reader took it
        keys = ", ".join(f"{k} = {v!r}" for k, v in table.items() if k != "name")
        how += f"{', ' if how else ''}by [formats.{table['name']}] ({keys})"
    return (
        f"  {key}: {info['rows']} rows, columns {', '.join(info['columns'])}"
        + (f", units {units}" if units else "")
        + (f", {how}" if how else "")
        + (f", t {span[0]:.4g}–{span[1]:.4g} s" if span else "")
    )


def _print(report: dict[str, Any]) -> None:
    for sid, s in report["samples"].items():
        state = "EXCLUDED: " + s["excluded"] if s["excluded"] else "ok"
        click.echo(f"{sid} ({s['design']}): {state}")
        for key, info in s["files"].items():
            click.echo(_file_line(key, info))
        for d in s["defaults"]:
            click.echo(f"  default: {d}")
        suspect = set(s["suspect"])
        for note in s["notes"]:
            click.echo(f"  {'suspect' if note in suspect else 'note'}: {note}")
    given = set(report["settings_set"])
    for label, keys in (
        ("settings from [analysis]", [k for k in report["settings"] if k in given]),
        ("settings by default", [k for k in report["settings"] if k not in given]),
    ):
        if keys:
            click.echo(f"{label}: " + ", ".join(_setting(k, report["settings"][k]) for k in keys))
    click.echo("only analyze can check: " + "; ".join(report["analyze_only"]))


def _setting(key: str, value: Any) -> str:
    if isinstance(value, list | tuple):
        value = "[" + ", ".join(f"{v:g}" for v in value) + "]"
    elif isinstance(value, float):
        value = f"{value:g}"
    return f"{key} = {value}"


@cli.command("check")
@click.argument("experiment", metavar="EXPERIMENT", type=click.Path())
@click.option(
    "--allow-outside",
    is_flag=True,
    help="Accept manifest paths that lead outside the campaign folder.",
)
@click.option(
    "--strict", is_flag=True, help="As analyze --strict: a failed plausibility check excludes."
)
@click.option(
    "--allow-partial", is_flag=True, help="As analyze --allow-partial: exit 0 with exclusions."
)
@click.option(
    "--format", "fmt", type=click.Choice(["table", "json"]), default="table", show_default=True
)
def check_cmd(
    experiment: str, allow_outside: bool, strict: bool, allow_partial: bool, fmt: str
) -> int:
    """Pre-flight a campaign: what analyze will read, the defaults and the checks it fails.

    Reads every file but decodes no frame and writes nothing. Exit 2 exactly when
    `analyze EXPERIMENT` with the same --strict/--allow-partial would exit 2: a sample it
    would exclude, or a campaign it would refuse (docs/exit-codes.md).
    """
    from stretchcap._output import jsonable
    from stretchcap.pipeline.check import check_campaign

    report = check_campaign(experiment, allow_outside=allow_outside).to_dict(strict, allow_partial)
    excluded, code = report["excluded"], report["exit_code"]
    if fmt == "json":
        click.echo(json.dumps(jsonable(report)))
    else:
        _print(report)
    for sid, why in excluded.items():
        click.echo(f"excluded {sid}: {why}", err=True)
    if code:
        reasons = report["problems"] + [f"{sid} would be excluded" for sid in excluded]
        click.echo(f"stretchcap: error: analyze would exit 2: {'; '.join(reasons)}", err=True)
    return code
