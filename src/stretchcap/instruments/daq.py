"""The tensile machine's analog outputs read through NI-DAQmx: volts → extension and load.

Two analog-input channels carry the machine's extension and load as voltages; the scales
(``mm_per_volt``, ``n_per_volt``) and zero offsets are the machine's analog-output settings
(the manifest states them). :meth:`DAQTensile.nidaqmx` reads them with ``nidaqmx`` (an
optional extra): **untested on hardware**; no NI device can be reached here. The scaling
is tested through a fake ``read_volts``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from stretchcap.errors import StretchcapError
from stretchcap.instruments.base import Clock, TensileReading

__all__ = ["DAQTensile"]


class DAQTensile:
    """Extension [m] and load [N] from two voltages.

    Parameters
    ----------
    read_volts : callable
        Returns the (extension, load) voltages [V] now.
    clock : Clock
        The acquisition's clock; the time stamp is the midpoint of the read.
    mm_per_volt, n_per_volt : float
        Scales of the machine's analog outputs [mm/V], [N/V].
    zero_volts : (float, float)
        Voltages at zero extension and zero load [V].
    name : str
        Names the device in errors.
    """

    def __init__(
        self,
        read_volts: Callable[[], Sequence[float]],
        clock: Clock,
        mm_per_volt: float,
        n_per_volt: float,
        zero_volts: tuple[float, float] = (0.0, 0.0),
        name: str = "DAQ",
    ) -> None:
        if not (mm_per_volt > 0 and n_per_volt > 0):
            raise StretchcapError(
                f"{name}: scales {mm_per_volt!r} mm/V and {n_per_volt!r} N/V must be > 0"
            )
        self._read = read_volts
        self.clock = clock
        self.scales = (mm_per_volt * 1e-3, n_per_volt)
        self.zero = zero_volts
        self.name = name
        self._close: Callable[[], None] = lambda: None

    @classmethod
    def nidaqmx(
        cls,
        channels: tuple[str, str],
        clock: Clock,
        mm_per_volt: float,
        n_per_volt: float,
        zero_volts: tuple[float, float] = (0.0, 0.0),
    ) -> DAQTensile:  # pragma: no cover - untested on hardware
        """Read ``channels`` (``("Dev1/ai0", "Dev1/ai1")``: extension, load) with NI-DAQmx."""
        try:
            import nidaqmx
        except ImportError:
            raise StretchcapError(
                f"DAQ {channels[0]}: nidaqmx is not installed (pip install nidaqmx)"
            ) from None
        task = nidaqmx.Task()
        try:
            for ch in channels:
                task.ai_channels.add_ai_voltage_chan(ch)
        except nidaqmx.errors.DaqError as exc:
            task.close()
            raise StretchcapError(f"DAQ {', '.join(channels)}: {exc}") from None

        def read_volts() -> Sequence[float]:
            return [float(v) for v in task.read()]

        gauge = cls(read_volts, clock, mm_per_volt, n_per_volt, zero_volts, f"DAQ {channels[0]}")
        gauge._close = task.close
        return gauge

    def read(self) -> TensileReading:
        """The current extension and load."""
        t0 = self.clock.now()
        volts = self._read()
        t = 0.5 * (t0 + self.clock.now())
        if len(volts) != 2:
            raise StretchcapError(f"{self.name}: read {len(volts)} channels, expected 2")
        x = (volts[0] - self.zero[0]) * self.scales[0]
        load = (volts[1] - self.zero[1]) * self.scales[1]
        return TensileReading(t, x, load)

    def close(self) -> None:
        """Close the task."""
        self._close()
