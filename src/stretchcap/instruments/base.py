"""The instruments' interfaces: an LCR meter, a camera, a tensile signal, and one clock.

Every reading carries its host time stamp from one :class:`Clock` (monotonic, seconds since
the clock started, with the wall-clock time of that start), so that the LCR log, the frame
times and a live tensile signal share one time base. The drivers (:mod:`.scpi`,
:mod:`.camera`, :mod:`.serial_gauge`, :mod:`.daq`) and the virtual lab's rig
(``stretchcap.virtual_lab.rig``) implement these interfaces; :mod:`stretchcap.acquire`
uses only them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Protocol, runtime_checkable

import numpy as np

from stretchcap.errors import StretchcapError

__all__ = [
    "Clock",
    "LCRReading",
    "Frame",
    "TensileReading",
    "LCRMeter",
    "Camera",
    "TensileSignal",
]


class Clock:
    """A monotonic clock shared by every instrument of an acquisition.

    Parameters
    ----------
    speed_up : float
        How much faster than real time the clock runs [-]; 1 for a real bench (the virtual
        rig runs faster).

    Attributes
    ----------
    wall_start : datetime.datetime
        Wall-clock time (UTC) at which the clock read 0.
    """

    def __init__(self, speed_up: float = 1.0) -> None:
        if not 0 < speed_up < float("inf"):  # a library caller's value: the CLI's has a range
            raise StretchcapError(f"speed_up = {speed_up!r}: must be a finite number > 0")
        self.speed_up = float(speed_up)
        self._t0 = time.monotonic()
        self.wall_start = datetime.now(UTC)

    def now(self) -> float:
        """Seconds since the start, on this clock [s]."""
        return (time.monotonic() - self._t0) * self.speed_up

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` of this clock's time [s]."""
        if seconds > 0:
            time.sleep(seconds / self.speed_up)


@dataclass(frozen=True)
class LCRReading:
    """One LCR meter reading.

    Parameters
    ----------
    time_s : float
        Host time stamp on the acquisition's :class:`Clock` [s].
    a, b : float
        The function's two values (Cp [F] and D [-] for CPD); NaN when flagged.
    status : int
        The meter's status field (0 normal).
    flag : str
        ``""`` for a valid reading, else why not (``"overflow"``, ``"source-overload"``, …).
    """

    time_s: float
    a: float
    b: float
    status: int = 0
    flag: str = ""

    @property
    def valid(self) -> bool:
        """True when the reading carries values."""
        return not self.flag


@dataclass(frozen=True)
class Frame:
    """One camera frame: the image (8- or 16-bit grey) and its host time stamp [s]."""

    time_s: float
    image: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class TensileReading:
    """One tensile-machine sample: host time [s], extension [m], load [N]."""

    time_s: float
    extension_m: float
    load_n: float


@runtime_checkable
class LCRMeter(Protocol):
    """An LCR meter triggered from the host, one reading per :meth:`read`."""

    name: str

    def identify(self) -> str:
        """The meter's identification (``*IDN?``); refuses a device that is not a meter."""
        ...

    def configure(
        self,
        function: str = "CPD",
        frequency: float = 400.0,
        level: float = 1.0,
        integration: str = "SHORT",
        averaging: int = 1,
    ) -> None:
        """Set the function, test frequency [Hz], level [V], integration time and averaging."""
        ...

    def read(self) -> LCRReading:
        """Trigger one measurement and fetch it, time-stamped."""
        ...

    def close(self) -> None:
        """Release the device."""
        ...


@runtime_checkable
class Camera(Protocol):
    """A camera that returns one frame per :meth:`grab`."""

    name: str

    def grab(self) -> Frame:
        """One frame, time-stamped; refuses (``StretchcapError``) when none comes."""
        ...

    def close(self) -> None:
        """Release the device."""
        ...


@runtime_checkable
class TensileSignal(Protocol):
    """The tensile machine's live extension and load."""

    name: str

    def read(self) -> TensileReading:
        """The current extension [m] and load [N], time-stamped."""
        ...

    def close(self) -> None:
        """Release the device."""
        ...
