"""``datasheet``: a one-page sensor datasheet per design (HTML and PDF)."""

from __future__ import annotations

import click

from stretchcap.cli._common import cli


@cli.command("datasheet")
@click.argument("source", metavar="EXPERIMENT|RESULTS", type=click.Path(exists=True))
@click.option(
    "--out",
    type=click.Path(file_okay=False),
    default=None,
    help="Folder to write into [default: the results' folder].",
)
@click.option("--force", is_flag=True, help="Replace an existing OUT/analysis.")
def datasheet_cmd(source: str, out: str | None, force: bool) -> None:
    """A one-page datasheet per design: metrics, C–ε loops, GF, working range, calibration.

    EXPERIMENT (experiment.toml or its folder) is analyzed into OUT/analysis first; RESULTS
    (results.json or its folder) is read as it is. Cycle metrics come from the samples' files.
    """
    from stretchcap.datasheet import write_datasheets

    for path in write_datasheets(source, out, force=force):
        click.echo(str(path))
