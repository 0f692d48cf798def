"""A serial force/displacement gauge streaming ASCII lines (Imada, Mark-10 style), over pyserial.

A line holds the load and, for gauges on a test stand with a travel display, the
displacement, each a signed number with an optional unit, separated by a comma, a
semicolon or spaces: ``+012.34N``, ``12.34 N,3.40 mm``, ``1.234 lbF 0.50 in``. Loads in N,
kN, mN, lbF (lbf), kgF; displacements in mm, m, in; a number without a unit is N (load) or
mm (displacement). With ``request`` the gauge is polled (Mark-10: ``?`` + CR), otherwise it
streams (Imada's continuous output). Tested through pyserial's ``loop://`` URL; not tested on
a real gauge.
"""

from __future__ import annotations

import re
from typing import Any

from stretchcap.errors import StretchcapError
from stretchcap.instruments.base import Clock, TensileReading

__all__ = ["SerialGauge", "parse_gauge_line", "LOAD_UNITS", "LENGTH_UNITS"]

LOAD_UNITS = {"n": 1.0, "kn": 1e3, "mn": 1e-3, "lbf": 4.4482216152605, "kgf": 9.80665}
LENGTH_UNITS = {"mm": 1e-3, "m": 1.0, "in": 0.0254}
_VALUE = re.compile(r"([-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)\s*([A-Za-z]*)")


def parse_gauge_line(line: str, source: str = "gauge") -> tuple[float, float]:
    """Load [N] and displacement [m] (NaN when the line has none) from one gauge line.

    Raises
    ------
    StretchcapError
        A line without a number, or a unit that is not a load or a length.
    """
    values = _VALUE.findall(line)
    if not values:
        raise StretchcapError(f"{source}: line {line.strip()!r} holds no reading")
    number, unit = values[0]
    factor = LOAD_UNITS.get(unit.lower() or "n")
    if factor is None:
        raise StretchcapError(f"{source}: load unit {unit!r} in {line.strip()!r}")
    load = float(number) * factor
    extension = float("nan")
    if len(values) > 1:
        number, unit = values[1]
        scale = LENGTH_UNITS.get(unit.lower() or "mm")
        if scale is None:
            raise StretchcapError(f"{source}: displacement unit {unit!r} in {line.strip()!r}")
        extension = float(number) * scale
    return load, extension


class SerialGauge:
    """A force/displacement gauge on a serial port.

    Parameters
    ----------
    port : serial.Serial
        An open port (:meth:`open` opens one from a URL).
    clock : Clock
        The acquisition's clock; the time stamp is taken when the line arrives.
    request : bytes, optional
        What to send to poll one reading (Mark-10: ``b"?\\r"``); None for a streaming gauge.
    name : str
        Names the device in errors.
    """

    def __init__(
        self, port: Any, clock: Clock, request: bytes | None = None, name: str = "gauge"
    ) -> None:
        self._port = port
        self.clock = clock
        self.request = request
        self.name = name

    @classmethod
    def open(
        cls, url: str, clock: Clock, baudrate: int = 19200, request: bytes | None = None
    ) -> SerialGauge:
        """Open a gauge at a pyserial URL or device (``/dev/ttyUSB0``, ``COM3``, ``loop://``)."""
        try:
            import serial
        except ImportError:  # pragma: no cover
            raise StretchcapError(
                f"gauge {url}: pyserial is not installed (pip install stretchcap[instruments])"
            ) from None
        try:
            port = serial.serial_for_url(url, baudrate=baudrate, timeout=1.0)
        except (serial.SerialException, ValueError, OSError) as exc:
            raise StretchcapError(f"gauge {url}: cannot open ({exc})") from None
        return cls(port, clock, request, name=f"gauge {url}")

    def read(self) -> TensileReading:
        """The next line as a reading; refuses a silent gauge (1 s timeout)."""
        if self.request is not None:
            self._port.write(self.request)
        raw = self._port.readline()
        if not raw:
            raise StretchcapError(f"{self.name}: no reading within the port's timeout")
        t = self.clock.now()
        load, extension = parse_gauge_line(raw.decode("ascii", "replace"), self.name)
        return TensileReading(t, extension, load)

    def close(self) -> None:
        """Close the port."""
        self._port.close()
