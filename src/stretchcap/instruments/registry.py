"""The registry of instrument drivers: each driver with its kind, how a spec opens it, and
what it needs installed.

Like the capacitance models and the lab-file formats, a driver is one module of this
package plus one :func:`register_driver` call, the one way into :data:`DRIVERS`, for the
built-in drivers (at the end of this module) as for a user's. :func:`open_instrument` opens
the driver a spec names, ``NAME:REST`` (``serial:/dev/ttyUSB0``), or the kind's default
driver with the whole spec (a VISA resource for ``lcr``, a device index or path for
``camera``); ``stretchcap acquire`` and ``stretchcap live`` open their ``--lcr``,
``--camera`` and ``--tensile`` through it, their ``--help`` lists :func:`usage`, and
``docs/acquisition.md`` shows :func:`drivers_table`.

A driver's modules (PyVISA, pyserial, nidaqmx, harvesters) are imported when it is opened
(a spec is read first); one that is missing is refused with the extra (or the package) to
install. The virtual rig
(``--rig virtual``) is the workflow's (``stretchcap.virtual_lab.rig``), not a driver here.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.instruments.base import Camera, Clock, LCRMeter, TensileSignal

__all__ = [
    "KINDS",
    "OpenOptions",
    "SpecError",
    "DriverSpec",
    "DRIVERS",
    "register_driver",
    "drivers",
    "usage",
    "open_instrument",
    "drivers_table",
]

#: The kinds of instrument an acquisition reads, and the interface each one implements.
KINDS: dict[str, type] = {"lcr": LCRMeter, "camera": Camera, "tensile": TensileSignal}


class SpecError(StretchcapError):
    """Raised by a driver's ``open`` for a spec it cannot read (as a ``ValueError`` of
    ``float()`` is): :func:`open_instrument` answers with the specs the kind takes."""


@dataclass(frozen=True)
class OpenOptions:
    """What a driver is opened with besides its spec: the command line's other options.

    Attributes
    ----------
    clock : Clock
        The acquisition's clock, shared by every instrument.
    visa_backend : str
        PyVISA backend (``""`` the installed VISA, ``"@py"``, ``"defs.yaml@sim"``).
    frequency_hz : float
        The LCR meter's test frequency [Hz].
    """

    clock: Clock
    visa_backend: str = ""
    frequency_hz: float = paper.LCR_FREQUENCY


@dataclass(frozen=True)
class DriverSpec:
    """A registered driver (built by :func:`register_driver`).

    Attributes
    ----------
    name : str
        The driver's name, the ``NAME:`` of a spec (``"serial"``).
    kind : {"lcr", "camera", "tensile"}
        What it drives (:data:`KINDS`).
    open : callable
        ``open(rest, options)`` → the opened instrument, from the spec after ``NAME:``
        (the whole spec for the default driver) and :class:`OpenOptions`; raises
        :class:`SpecError` (or a ``ValueError``) for a spec it cannot read,
        ``StretchcapError`` for a device that does not answer.
    syntax : str
        What follows ``NAME:`` (``"PORT[@BAUD]"``).
    summary : str
        The device in one line, for ``--help`` and the docs.
    driver : str
        The class or function that drives it (``"stretchcap.instruments.scpi.E4980A"``).
    tested : str
        How it is tested (the docs' table).
    modules : tuple of str
        The modules it imports; when opening it fails and one of them does not import, the
        error names what to install.
    extra : str or None
        stretchcap's extra that installs them; None: install ``packages`` yourself.
    packages : tuple of str
        The distributions that hold ``modules`` (``pyserial`` for ``serial``), what to
        ``pip install`` without an extra; by default the modules' names.
    default : bool
        The kind's driver for a spec that names none.
    """

    name: str
    kind: str
    open: Callable[[str, OpenOptions], Any]
    syntax: str
    summary: str
    driver: str = ""
    tested: str = ""
    modules: tuple[str, ...] = ()
    extra: str | None = None
    packages: tuple[str, ...] = ()
    default: bool = False

    @property
    def usage(self) -> str:
        """The spec as given on the command line (``[e4980a:]RESOURCE``, ``serial:PORT``)."""
        return f"[{self.name}:]{self.syntax}" if self.default else f"{self.name}:{self.syntax}"

    @property
    def install(self) -> str:
        """The command that installs what the driver needs."""
        if self.extra is not None:
            return f"pip install 'stretchcap[{self.extra}]'"
        return "pip install " + " ".join(self.packages or self.modules)

    def missing(self) -> str | None:
        """The first of :attr:`modules` that does not import, else None."""
        for module in self.modules:
            try:
                importlib.import_module(module)
            except ImportError:
                return module
        return None


DRIVERS: dict[str, DriverSpec] = {}
"""The registered drivers by name, in registration order."""


def register_driver(
    name: str,
    kind: str,
    open: Callable[[str, OpenOptions], Any],
    *,
    syntax: str,
    summary: str,
    driver: str = "",
    tested: str = "",
    modules: tuple[str, ...] = (),
    extra: str | None = None,
    packages: tuple[str, ...] = (),
    default: bool = False,
) -> DriverSpec:
    """Register an instrument driver (fields: :class:`DriverSpec`).

    After registration ``stretchcap acquire`` (and, for an LCR meter, ``stretchcap live``)
    opens ``NAME:REST`` with it, their ``--help`` lists it and the docs' table has it.

    Raises
    ------
    StretchcapError
        A name taken, not a lowercase word, an unknown kind, an ``open`` not callable, or a
        second default driver for a kind.

    Examples
    --------
    >>> from stretchcap.instruments.registry import register_driver
    >>> def open_gauge(rest, options):
    ...     return MyGauge(rest, options.clock)
    >>> spec = register_driver(
    ...     "mygauge", "tensile", open_gauge, syntax="PORT", summary="my gauge"
    ... )  # doctest: +SKIP
    """
    if not (isinstance(name, str) and name.isidentifier() and name == name.lower()):
        raise StretchcapError(f"register_driver: name = {name!r} must be a lowercase word")
    if name in DRIVERS:
        raise StretchcapError(
            f"register_driver: a driver named {name!r} is already registered; choose another name"
        )
    if kind not in KINDS:
        raise StretchcapError(
            f"register_driver({name!r}): kind {kind!r}; valid: {', '.join(KINDS)}"
        )
    if not callable(open):
        raise StretchcapError(f"register_driver({name!r}): open = {open!r} is not callable")
    if default and any(d.default for d in drivers(kind)):
        raise StretchcapError(
            f"register_driver({name!r}): {kind} already has a default driver "
            f"({next(d.name for d in drivers(kind) if d.default)})"
        )
    spec = DriverSpec(
        name,
        kind,
        open,
        syntax,
        summary,
        driver,
        tested,
        tuple(modules),
        extra,
        tuple(packages),
        default,
    )
    DRIVERS[name] = spec
    return spec


def drivers(kind: str) -> tuple[DriverSpec, ...]:
    """The drivers of one kind, the default first, then in registration order."""
    found = [d for d in DRIVERS.values() if d.kind == kind]
    return tuple(sorted(found, key=lambda d: not d.default))


def usage(kind: str) -> str:
    """The specs a kind takes, as ``--help`` shows them: ``USAGE: SUMMARY`` of each driver."""
    return "; or ".join(f"{d.usage}: {d.summary}" for d in drivers(kind)) + "."


def open_instrument(kind: str, spec: str, options: OpenOptions, label: str | None = None) -> Any:
    """Open the instrument ``spec`` names: ``NAME:REST`` with driver NAME of ``kind``, else
    the kind's default driver with the whole spec.

    Parameters
    ----------
    kind : {"lcr", "camera", "tensile"}
    spec : str
        What the command line was given (``serial:/dev/ttyUSB0@9600``).
    options : OpenOptions
        The clock and the other settings of the acquisition.
    label : str, optional
        Names the spec in errors (``"--tensile"``); by default the kind.

    Raises
    ------
    StretchcapError
        A spec no driver of the kind reads (listing the specs it takes), a driver whose
        modules are missing (naming what to install), a device that does not open, or an
        opened object without the kind's interface (:data:`KINDS`).
    """
    if kind not in KINDS:
        raise StretchcapError(f"open_instrument: kind {kind!r}; valid: {', '.join(KINDS)}")
    name, sep, rest = spec.partition(":")
    found = DRIVERS.get(name.lower()) if sep else None
    where = label or kind
    expected = " or ".join(d.usage for d in drivers(kind))
    if found is not None and found.kind != kind:
        raise StretchcapError(
            f"{where} {spec!r}: {found.name!r} drives a {found.kind} instrument, not a {kind} "
            f"one; expected {expected}"
        )
    if found is None:
        found = next((d for d in drivers(kind) if d.default), None)
        rest = spec
    if found is None:
        raise StretchcapError(f"{where} {spec!r}: expected {expected}")
    try:
        instrument = found.open(rest, options)
    except SpecError:
        raise StretchcapError(f"{where} {spec!r}: expected {expected}") from None
    except (StretchcapError, ImportError) as exc:  # the device's own line, or a module missing
        module = found.missing() or (exc.name if isinstance(exc, ImportError) else None)
        if module is None:
            raise
        raise StretchcapError(
            f"{where} {spec!r}: driver {found.name!r} needs {module}, which is not installed "
            f"({found.install})"
        ) from None
    except ValueError:  # a spec the driver cannot read (a StretchcapError is one too)
        raise StretchcapError(f"{where} {spec!r}: expected {expected}") from None
    if not isinstance(instrument, KINDS[kind]):
        raise StretchcapError(
            f"{where} {spec!r}: driver {found.name!r} opened {type(instrument).__name__}, which "
            f"is not a {KINDS[kind].__name__} (stretchcap.instruments.base)"
        )
    return instrument


def drivers_table(registry: Mapping[str, DriverSpec] | None = None) -> str:
    """The registered drivers as a Markdown table (MyST): name, kind, spec, device, driver,
    what it needs, how it is tested. ``docs/acquisition.md`` shows it (``docs/conf.py``
    fills it in at build time)."""
    rows = [
        "| driver | kind | spec | instrument | implementation | needs | tested |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for d in (DRIVERS if registry is None else registry).values():
        needs = ", ".join(d.packages or d.modules) or "—"
        if d.modules:
            needs += f" (`{d.install}`)"
        code = f"`{d.driver}`" if d.driver else ""
        cells = (f"`{d.name}`", d.kind, f"`{d.usage}`", d.summary, code, needs, d.tested)
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(rows) + "\n"


# ---------------------------------------------------------------------------------------------
# the built-in drivers: each opens its module's class from the spec (imported when opened)


def _open_e4980a(resource: str, options: OpenOptions) -> Any:
    from stretchcap.instruments.scpi import E4980A

    if not resource:
        raise SpecError(resource)
    meter = E4980A(resource, options.clock, backend=options.visa_backend)
    meter.identify()
    meter.configure(frequency=options.frequency_hz)
    return meter


def _open_opencv(spec: str, options: OpenOptions) -> Any:
    from stretchcap.instruments.camera import OpenCVCamera

    if not spec:
        raise SpecError(spec)
    return OpenCVCamera(int(spec) if spec.isdigit() else spec, options.clock)


def _open_genicam(spec: str, options: OpenOptions) -> Any:  # pragma: no cover - no camera here
    from stretchcap.instruments.camera import HarvestersCamera

    cti, _, index = spec.partition("@")
    if not cti:
        raise SpecError(spec)
    return HarvestersCamera(cti, options.clock, int(index or 0))


def _open_serial(spec: str, options: OpenOptions) -> Any:
    from stretchcap.instruments.serial_gauge import SerialGauge

    port, _, baud = spec.partition("@")
    if not port:
        raise SpecError(spec)
    return SerialGauge.open(port, options.clock, int(baud or 19200))


def _open_daq(spec: str, options: OpenOptions) -> Any:  # pragma: no cover - no NI device here
    from stretchcap.instruments.daq import DAQTensile

    channels, mm_v, n_v = spec.split(":")
    ext, load = channels.split(",")
    return DAQTensile.nidaqmx((ext, load), options.clock, float(mm_v), float(n_v))


register_driver(
    "e4980a",
    "lcr",
    _open_e4980a,
    syntax="RESOURCE",
    summary="VISA resource of the E4980A/AL or 4284A",
    driver="stretchcap.instruments.scpi.E4980A",
    tested="dialogue against a pyvisa-sim definition (`tests/data/e4980a.yaml`); not on a meter",
    modules=("pyvisa",),
    extra="instruments",
    default=True,
)
register_driver(
    "opencv",
    "camera",
    _open_opencv,
    syntax="INDEX|PATH",
    summary="OpenCV camera: device index or path",
    driver="stretchcap.instruments.camera.OpenCVCamera",
    tested="with a fake capture; not on a camera",
    default=True,
)
register_driver(
    "genicam",
    "camera",
    _open_genicam,
    syntax="PRODUCER.cti[@INDEX]",
    summary="GenICam camera (Grasshopper 3 class) through its GenTL producer, untested on hardware",
    driver="stretchcap.instruments.camera.HarvestersCamera",
    tested="**untested on hardware**",
    modules=("harvesters",),
)
register_driver(
    "serial",
    "tensile",
    _open_serial,
    syntax="PORT[@BAUD]",
    summary="serial force/displacement gauge (Imada, Mark-10)",
    driver="stretchcap.instruments.serial_gauge.SerialGauge",
    tested="through pyserial's `loop://`; not on a gauge",
    modules=("serial",),
    extra="instruments",
    packages=("pyserial",),
)
register_driver(
    "daq",
    "tensile",
    _open_daq,
    syntax="AI_EXT,AI_LOAD:MM_PER_V:N_PER_V",
    summary="the tensile machine's analog outputs through NI-DAQmx, untested on hardware",
    driver="stretchcap.instruments.daq.DAQTensile.nidaqmx",
    tested="scaling with a fake; **untested on hardware**",
    modules=("nidaqmx",),
)
