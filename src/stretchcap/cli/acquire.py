"""``stretchcap acquire`` and ``stretchcap live``: run a test from stretchcap, read strain live.

``acquire`` opens the instruments its options name through the driver registry
(:mod:`stretchcap.instruments.registry`: ``--lcr`` a VISA resource, ``--camera`` an OpenCV
device index or path, ``--tensile serial:PORT`` or ``daq:AI_EXT,AI_LOAD:MM_PER_V:N_PER_V``,
any ``DRIVER:SPEC`` of a registered driver; their ``--help`` lists the registry's drivers),
or takes the virtual rig (``--rig virtual``), calls
:func:`stretchcap.acquire.acquire` and shows its events as a live Rich view on stderr
(readings, flagged, frames, dropped, strain). ``live`` prints one CSV row or JSON line per
reading and can send each JSON line as a UDP datagram to a host:port on this machine.
"""

from __future__ import annotations

import json
import socket
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import click

from stretchcap import paper
from stretchcap.cli._common import FREQUENCY_HZ, SEED, cli, positive, within
from stretchcap.errors import StretchcapError
from stretchcap.instruments.registry import OpenOptions, drivers, open_instrument, usage

SPEED_UP = click.option(
    "--speed-up",
    type=positive(paper.MAX_SPEED_UP),
    default=1.0,
    show_default=True,
    help="Virtual clock speed.",
)  # the virtual rig's option of acquire and live


class DriverSpecType(click.ParamType):
    """A spec of one kind of instrument: text, completed in a shell with the ``NAME:`` of
    each registered driver of the kind."""

    name = "text"

    def __init__(self, kind: str) -> None:
        self.kind = kind

    def shell_complete(self, ctx: click.Context, param: click.Parameter, incomplete: str) -> Any:
        from click.shell_completion import CompletionItem

        prefixes = ((f"{d.name}:", d.summary) for d in drivers(self.kind))
        return [CompletionItem(p, help=h) for p, h in prefixes if p.startswith(incomplete)]


class DriverOption(click.Option):
    """An instrument option (``--lcr``, ``--camera``, ``--tensile``) whose help lists the
    drivers of its kind as the registry has them when the help is shown
    (:func:`stretchcap.instruments.registry.usage`), then an optional ``tail``; a shell
    completes its drivers' names (:class:`DriverSpecType`)."""

    def __init__(self, *args: Any, kind: str, tail: str = "", **kwargs: Any) -> None:
        self.kind, self.tail = kind, tail
        kwargs["type"] = DriverSpecType(kind)
        super().__init__(*args, **kwargs)

    @property
    def help(self) -> str:
        return usage(self.kind) + self.tail

    @help.setter
    def help(self, value: str | None) -> None:  # made from the registry, never set
        pass


@contextmanager
def _live_view(sample: str) -> Iterator[Callable[[Any], None]]:
    """A Rich live table on stderr fed by acquisition events (only on a terminal)."""
    from rich.console import Console
    from rich.live import Live
    from rich.table import Table

    console = Console(stderr=True)
    last = [0.0]

    def table(e: Any) -> Table:
        t = Table(title=f"acquiring {sample}", show_header=False)
        cp = "—" if e.value_a != e.value_a else f"{e.value_a * 1e12:.3f} pF"
        strain = "—" if e.strain != e.strain else f"{100 * e.strain:.1f} %"
        for k, v in (("time", f"{e.time_s:.1f} / {e.duration_s:.1f} s"), ("reading", cp),
                     ("readings", f"{e.readings} ({e.flagged} flagged)"),
                     ("frames", f"{e.frames} ({e.dropped} dropped)"), ("strain", strain)):  # fmt: skip
            t.add_row(k, v)
        return t

    if not sys.stderr.isatty():
        yield lambda event: None
        return
    with Live(console=console, transient=True) as view:

        def update(event: Any) -> None:
            now = time.monotonic()
            if now - last[0] > 0.1:
                last[0] = now
                view.update(table(event))

        yield update


@cli.command("acquire")
@click.argument("campaign", type=click.Path(file_okay=False))
@click.option("--sample", "sample_id", required=True, help="The new sample's id.")
@click.option("--design", required=True, help="Design name (the manifest's or a virtual-lab one).")
@click.option("--view", type=click.Choice(["width", "thickness"]), help="What the camera images.")
@click.option("--lcr", "resource", cls=DriverOption, kind="lcr")
@click.option("--visa-backend", default="", help="PyVISA backend ('@py', 'defs.yaml@sim').")
@click.option("--frequency-hz", type=FREQUENCY_HZ, default=paper.LCR_FREQUENCY, show_default=True)
@click.option("--camera", "camera_spec", cls=DriverOption, kind="camera")
@click.option("--tensile", "tensile_spec", cls=DriverOption, kind="tensile")
@click.option("--rig", type=click.Choice(["virtual"]), help="The virtual rig instead of devices.")
@SPEED_UP
@click.option(
    "--duration-s",
    type=positive(paper.MAX_OPTION_DURATION_S),
    help="Length of the acquisition [s].",
)
@click.option(
    "--l0-mm",
    type=within(paper.MIN_ACQUIRE_SCALE, paper.MAX_OPTION_LENGTH_MM),
    help="L0 after precycling [mm].",
)
@click.option(
    "--px-per-mm",
    type=within(paper.MIN_ACQUIRE_SCALE, paper.MAX_PX_PER_MM),
    help="Camera scale [px/mm].",
)
@click.option(
    "--frame-every-pct", type=positive(1000.0), help="A frame every this much strain [%]."
)
@click.option("--frame-interval-s", type=positive(3600.0), help="A frame every this long [s].")
@click.option("--seed", type=SEED, default=0, show_default=True, help="The virtual rig's seed.")
def acquire_command(
    campaign: str, sample_id: str, design: str, view: str | None, resource: str | None,
    visa_backend: str, frequency_hz: float, camera_spec: str | None, tensile_spec: str | None,
    rig: str | None, speed_up: float, duration_s: float | None, l0_mm: float | None,
    px_per_mm: float | None, frame_every_pct: float | None, frame_interval_s: float | None,
    seed: int,
) -> None:  # fmt: skip
    """Acquire one sample into CAMPAIGN (experiment.toml and the lab files analyze reads)."""
    from stretchcap.acquire import acquire
    from stretchcap.instruments import Clock

    clock = Clock()
    kwargs: dict[str, Any] = {}
    _not_both(resource, rig)
    if rig is None:
        if resource is None:
            raise StretchcapError("give --lcr RESOURCE or --rig virtual")
        options = OpenOptions(clock, visa_backend, frequency_hz)
        kwargs["lcr"] = open_instrument("lcr", resource, options, "--lcr")
        if camera_spec is not None:
            kwargs["camera"] = open_instrument("camera", camera_spec, options, "--camera")
        if tensile_spec is not None:
            kwargs["tensile"] = open_instrument("tensile", tensile_spec, options, "--tensile")
        kwargs["clock"] = clock
    step = None if frame_every_pct is None else frame_every_pct / 100.0
    with _live_view(sample_id) as update:
        result = acquire(
            campaign, sample_id, design, view, rig=rig, speed_up=speed_up, seed=seed,
            duration_s=duration_s, l0_mm=l0_mm, px_per_mm=px_per_mm,
            frame_interval_s=frame_interval_s, frame_strain_step=step, events=update, **kwargs,
        )  # fmt: skip
    click.echo(
        f"{result.sample_id}: {result.status}, {result.readings} readings "
        f"({result.flagged} flagged), {result.frames} frames ({result.dropped} dropped) "
        f"in {result.campaign}",
        err=True,
    )
    if result.status != "complete":
        raise click.exceptions.Exit(1)
    from stretchcap.pipeline.check import check_sample

    try:  # what analyze will make of the recording
        excluded = check_sample(result.campaign, result.sample_id).excluded
    except StretchcapError as exc:  # a campaign analyze refuses (no tensile signal, say)
        excluded = str(exc)
    if excluded:
        hint = " (a smaller --speed-up records more)" if rig == "virtual" else ""
        click.echo(
            f"note: {result.sample_id}: recorded to the end, but analyze would exclude it: "
            f"{excluded}{hint}",
            err=True,
        )


def _udp(target: str | None) -> Callable[[bytes], None]:
    """A sender of datagrams to HOST:PORT on this machine (nothing without a target)."""
    if target is None:
        return lambda data: None
    host, _, port = target.rpartition(":")
    if host not in ("localhost", "127.0.0.1", "::1") or not port.isascii() or not port.isdigit():
        raise StretchcapError(f"--udp {target!r}: expected localhost:PORT (this machine only)")
    if len(port) > 5 or not 1 <= int(port) <= 65535:  # a 5000-digit port never reaches int()
        shown = port if len(port) <= 10 else f"of {len(port)} digits"
        raise StretchcapError(f"--udp: port {shown}: expected 1 to 65535")
    sock = socket.socket(socket.AF_INET6 if host == "::1" else socket.AF_INET, socket.SOCK_DGRAM)
    address = (host, int(port))

    def send(data: bytes) -> None:
        sock.sendto(data, address)

    return send


@cli.command("live")
@click.option("--model-file", required=True, type=click.Path(dir_okay=False), help="Model file.")
@click.option("--lcr", "resource", cls=DriverOption, kind="lcr", tail=" The meter to read.")
@click.option("--visa-backend", default="", help="PyVISA backend ('@py', 'defs.yaml@sim').")
@click.option("--rig", type=click.Choice(["virtual"]), help="The virtual rig's meter.")
@SPEED_UP
@click.option("--udp", help="Also send each JSON line to localhost:PORT.")
@click.option(
    "--format", "fmt", type=click.Choice(["csv", "json"]), default="csv", show_default=True
)
@click.option("--count", type=click.IntRange(1, 10**9), help="Stop after this many readings.")
@click.option(
    "--duration-s", type=positive(paper.MAX_OPTION_DURATION_S), help="Stop after this long [s]."
)
@click.option("--band/--no-band", default=True, show_default=True,
              help="The 95 % confidence band (costly per reading).")  # fmt: skip
@click.option("--trial", type=within(0.0, 1e6), help="The readings' trial on the calibration's count "
              "(its trials 1..K, K+1 the next): strain at the trials' drift to it.")  # fmt: skip
def live_command(
    model_file: str, resource: str | None, visa_backend: str, rig: str | None, speed_up: float,
    udp: str | None, fmt: str, count: int | None, duration_s: float | None, band: bool,
    trial: float | None,
) -> None:  # fmt: skip
    """Strain from each LCR reading through a calibrated model, one line per reading.

    prediction_lower/prediction_upper are one reading's 95 % prediction interval (null for a
    model file without a residual scatter); strain_lower/strain_upper the curve's 95 % band.
    latency_s is the time from the reading's arrival to its line. With --trial, each line is
    read at that trial (docs/model-file.md) and echoes it.
    """
    from dataclasses import asdict

    from stretchcap.acquire import live_lines as live  # the lines: capacitance in pF
    from stretchcap.calibration import CalibratedModel
    from stretchcap.instruments import Clock

    _not_both(resource, rig)  # before the model file is read
    model = CalibratedModel.from_json(model_file)
    send = _udp(udp)
    if rig is not None:
        from stretchcap.virtual_lab.rig import VirtualRig

        bench = VirtualRig(model.design if model.design in _designs() else "standard",
                           speed_up=speed_up)  # fmt: skip
        meter, clock = bench.lcr, bench.clock
    elif resource is not None:
        clock = Clock()
        meter = open_instrument("lcr", resource, OpenOptions(clock, visa_backend), "--lcr")
    else:
        raise StretchcapError("give --lcr RESOURCE or --rig virtual")
    names = list(_live_fields())
    if fmt == "csv":
        click.echo(",".join(names))
    for r in live(model, meter, clock, duration_s, count, band, trial):
        record = asdict(r)
        line = json.dumps(record)
        send(line.encode())
        if fmt == "json":
            click.echo(line)
        else:
            click.echo(",".join("" if record[n] is None else str(record[n]) for n in names))


def _not_both(resource: str | None, rig: str | None) -> None:
    """Refuse a meter and the virtual rig both: one of them would be silently ignored."""
    if resource is not None and rig is not None:
        raise StretchcapError(f"--lcr {resource!r} and --rig {rig}: give one of --lcr, --rig")


def _designs() -> tuple[str, ...]:
    from stretchcap.virtual_lab import DESIGNS

    return tuple(DESIGNS)


def _live_fields() -> tuple[str, ...]:
    from dataclasses import fields

    from stretchcap.acquire import LiveLine as LiveReading  # the line's fields, pF

    return tuple(f.name for f in fields(LiveReading))
