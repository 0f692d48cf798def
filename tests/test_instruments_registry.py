"""The instrument-driver registry: a checked registration, dispatch by ``NAME:`` (or the
kind's default), what to install when a driver's modules are missing, and ``acquire``'s
``--help`` and the docs' table made from it; a toy driver added by one registration is
listed and records end to end beside the pyvisa-sim meter."""

from __future__ import annotations

import importlib.util
import re
import tomllib
from pathlib import Path

import click
import pytest

from stretchcap.cli import main
from stretchcap.cli._common import all_commands
from stretchcap.errors import StretchcapError
from stretchcap.instruments import Clock, TensileReading
from stretchcap.instruments.registry import (
    DRIVERS,
    KINDS,
    OpenOptions,
    drivers,
    drivers_table,
    open_instrument,
    register_driver,
    usage,
)
from stretchcap.instruments.serial_gauge import SerialGauge

SIM = f"{Path(__file__).parent / 'data' / 'e4980a.yaml'}@sim"
METER = "USB0::0x2A8D::0x2F01::MY46618801::INSTR"
DOCS = Path(__file__).resolve().parents[1] / "docs"
OPTION = {"lcr": "--lcr", "camera": "--camera", "tensile": "--tensile"}


class Ramp:
    """A toy tensile signal: the extension grows at ``rate`` [mm/s] on the clock, no load."""

    def __init__(self, rate_mm_s: float, clock: Clock) -> None:
        self.name, self.rate, self.clock = f"ramp {rate_mm_s:g} mm/s", rate_mm_s, clock

    def read(self) -> TensileReading:
        t = self.clock.now()
        return TensileReading(t, self.rate * t * 1e-3, 0.0)

    def close(self) -> None:
        pass


def _open_ramp(rest: str, options: OpenOptions) -> Ramp:
    return Ramp(float(rest), options.clock)  # a ValueError: a spec it cannot read


@pytest.fixture
def ramp():
    spec = register_driver(
        "ramp", "tensile", _open_ramp, syntax="RATE_MM_S", summary="a toy ramp of the extension"
    )
    try:
        yield spec
    finally:
        DRIVERS.pop("ramp")


def _help(command: str, kind: str) -> str:
    option = next(p for p in all_commands()[command].params if p.opts == [OPTION[kind]])
    return option.help


# ---------------------------------------------------------------------------------------------
# the registry as it ships: every driver in --help and in the docs' table


@pytest.mark.parametrize("name", list(DRIVERS))
def test_every_driver_is_in_the_help_and_the_docs_table(name):
    d = DRIVERS[name]
    assert f"{d.usage}: {d.summary}" in _help("acquire", d.kind)
    if d.kind == "lcr":
        assert d.usage in _help("live", "lcr")
    row = next(r for r in drivers_table().splitlines() if r.startswith(f"| `{name}` |"))
    assert f"| {d.kind} |" in row and d.tested in row and (d.driver in row)
    assert d.kind in KINDS and isinstance(d.open, type(_open_ramp))


def test_the_kinds_defaults_and_the_acquisition_page():
    assert [d.name for d in drivers("lcr")][0] == "e4980a" and drivers("lcr")[0].default
    assert drivers("camera")[0].name == "opencv" and not any(d.default for d in drivers("tensile"))
    page = (DOCS / "acquisition.md").read_text(encoding="utf-8")
    conf = (DOCS / "conf.py").read_text(encoding="utf-8")
    assert page.count("<!-- instruments -->") == 1
    assert 'INSTRUMENTS_MARKER = "<!-- instruments -->"' in conf and "drivers_table()" in conf


def test_a_spec_is_dispatched_by_its_driver_name_or_to_the_default(tmp_path):
    options = OpenOptions(Clock(), visa_backend=SIM)
    for spec in (METER, f"e4980a:{METER}"):  # a VISA resource's "USB0:" names no driver
        meter = open_instrument("lcr", spec, options)
        assert meter.name == f"LCR meter {METER}" and meter.read().valid
        meter.close()
    gauge = open_instrument("tensile", "serial:loop://@9600", options)
    assert isinstance(gauge, SerialGauge) and gauge.name == "gauge loop://"
    gauge.close()
    expected = "expected serial:PORT[@BAUD] or daq:AI_EXT,AI_LOAD:MM_PER_V:N_PER_V"
    for bad in ("COM3", "serial:", "serial:loop://@fast", "daq:ai0:1:2"):
        with pytest.raises(
            StretchcapError, match=re.escape(f"--tensile '{bad}': {expected}") + "$"
        ):
            open_instrument("tensile", bad, options, label="--tensile")
    with pytest.raises(StretchcapError, match="'serial' drives a tensile instrument, not a lcr"):
        open_instrument("lcr", "serial:loop://", options)


def _open_needing_a_module(rest: str, options: OpenOptions) -> Ramp:
    importlib.import_module("stretchcap_no_such_module")  # as a driver imports its library
    return Ramp(float(rest), options.clock)


def test_a_driver_without_its_modules_names_what_to_install(tmp_path, capsys):
    register_driver(
        "nomod",
        "tensile",
        _open_needing_a_module,
        syntax="X",
        summary="needs a module",
        modules=("stretchcap_no_such_module",),
        extra="nomod",
    )
    try:
        args = [
            "acquire",
            str(tmp_path / "lab"),
            "--sample",
            "s-1",
            "--design",
            "standard",
            "--lcr",
            METER,
            "--visa-backend",
            SIM,
            "--tensile",
            "nomod:1",
            "--duration-s",
            "0.1",
            "--l0-mm",
            "100",
        ]
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("stretchcap: error: --tensile 'nomod:1'")
        assert "needs stretchcap_no_such_module" in err and "pip install 'stretchcap[nomod]'" in err
        assert not (tmp_path / "lab").exists()  # nothing written
    finally:
        DRIVERS.pop("nomod")
    if importlib.util.find_spec("nidaqmx") is None:  # a built-in one without an extra
        with pytest.raises(StretchcapError, match=r"needs nidaqmx.*\(pip install nidaqmx\)"):
            open_instrument("tensile", "daq:Dev1/ai0,Dev1/ai1:10:100", OpenOptions(Clock()))


def test_registration_is_checked():
    with pytest.raises(StretchcapError, match="'serial' is already registered"):
        register_driver("serial", "tensile", _open_ramp, syntax="X", summary="again")
    with pytest.raises(StretchcapError, match="must be a lowercase word"):
        register_driver("My:Driver", "tensile", _open_ramp, syntax="X", summary="bad name")
    with pytest.raises(StretchcapError, match="kind 'scale'; valid: lcr, camera, tensile"):
        register_driver("scale", "scale", _open_ramp, syntax="X", summary="bad kind")
    with pytest.raises(StretchcapError, match="is not callable"):
        register_driver("nocall", "tensile", "open", syntax="X", summary="no function")
    with pytest.raises(StretchcapError, match="lcr already has a default driver \\(e4980a\\)"):
        register_driver("other", "lcr", _open_ramp, syntax="X", summary="x", default=True)
    assert not {"scale", "nocall", "other"} & set(DRIVERS)


def test_an_opened_object_without_the_kinds_interface_is_refused(ramp):
    register_driver("badlcr", "lcr", _open_ramp, syntax="X", summary="opens a tensile signal")
    try:
        with pytest.raises(StretchcapError, match="opened Ramp, which is not a LCRMeter"):
            open_instrument("lcr", "badlcr:5", OpenOptions(Clock()))
    finally:
        DRIVERS.pop("badlcr")
    assert isinstance(open_instrument("tensile", "ramp:5", OpenOptions(Clock())), Ramp)


# ---------------------------------------------------------------------------------------------
# one registration: the toy driver is in acquire's --help and records end to end


def _completions(kind: str, incomplete: str) -> list[str]:
    option = next(p for p in all_commands()["acquire"].params if p.opts == [OPTION[kind]])
    ctx = click.Context(all_commands()["acquire"])
    return [item.value for item in option.type.shell_complete(ctx, option, incomplete)]


def test_a_shell_completes_the_drivers_of_the_options_kind():
    assert _completions("tensile", "") == ["serial:", "daq:"]
    assert _completions("camera", "gen") == ["genicam:"] and _completions("lcr", "x") == []


def test_a_registered_driver_is_listed_and_records_end_to_end(tmp_path, capsys, ramp):
    assert _completions("tensile", "r") == ["ramp:"]
    assert main(["acquire", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "or ramp:RATE_MM_S: a toy ramp of the extension." in text
    assert usage("tensile").endswith("; or ramp:RATE_MM_S: a toy ramp of the extension.")
    out = tmp_path / "lab"
    args = [
        "acquire",
        str(out),
        "--sample",
        "s-1",
        "--design",
        "standard",
        "--lcr",
        METER,
        "--visa-backend",
        SIM,
        "--tensile",
        "ramp:5",
        "--duration-s",
        "0.2",
        "--l0-mm",
        "100",
    ]
    assert main(args) == 0
    assert "s-1: complete" in capsys.readouterr().err
    rows = (out / "s-1" / "tensile.csv").read_text().splitlines()
    assert rows[:2] == ["Time,Extension,Load", "(s),(mm),(N)"] and len(rows) > 3
    for row in rows[2:]:  # the ramp's extension on the acquisition's clock
        t, x, load = map(float, row.split(","))
        assert x == pytest.approx(5 * t, abs=3e-4) and load == 0  # t written to 0.1 ms
    lcr = (out / "s-1" / "lcr.csv").read_text().splitlines()
    assert len(lcr) == len(rows) - 1  # a tensile row per LCR reading
    entry = tomllib.loads((out / "experiment.toml").read_text())["samples"][0]
    assert entry["status"] == "complete" and entry["clock_offset_s"] == 0.0
    assert main([*args[:-6], "--tensile", "ramp:fast", "--duration-s", "0.2"]) == 2
    assert "--tensile 'ramp:fast': expected serial:PORT[@BAUD] or " in capsys.readouterr().err


def test_live_opens_its_meter_through_the_registry(tmp_path, capsys):
    from _calibrated import empirical

    model = empirical(tmp_path).to_json(tmp_path / "model.json")
    argv = [
        "live",
        "--model-file",
        str(model),
        "--lcr",
        f"e4980a:{METER}",
        "--visa-backend",
        SIM,
        "--count",
        "2",
        "--no-band",
        "--format",
        "csv",
    ]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("time_s,capacitance_pf,strain") and len(lines) == 3
    for line in lines[1:]:  # the sim's +5.01234E-11, read to a strain
        cells = line.split(",")
        assert float(cells[1]) == pytest.approx(50.1234) and 0 < float(cells[2]) < 0.01
