"""Keysight E4980A/AL precision LCR meter (and the HP/Agilent 4284A subset) over SCPI.

The commands, from the E4980A User's Guide (Keysight E4980-90230), chapter "SCPI Command
Reference" (the 4284A Operation Manual's chapter "Command Reference" has the same subset):

- ``*IDN?`` (common commands): ``<manufacturer>,<model>,<serial>,<firmware>``;
- ``:FUNCtion:IMPedance[:TYPE] CPD`` (``:FUNCtion`` subsystem), ``CSD``, ``CPRP`` …;
- ``:FREQuency[:CW] <Hz>`` (``:FREQuency`` subsystem);
- ``:VOLTage[:LEVel] <V>`` (``:VOLTage`` subsystem);
- ``:APERture {SHORt|MEDium|LONG},<1-256>`` (``:APERture`` subsystem): integration time
  and averaging rate;
- ``:TRIGger:SOURce BUS`` and ``:INITiate:CONTinuous ON`` (``:TRIGger``/``:INITiate``);
- ``*TRG`` (common commands): with the bus as trigger source, triggers one measurement and
  returns its result, as ``:FETCh[:IMPedance][:FORMatted]?`` (``:FETCh`` subsystem) does:
  ``<DATA A>,<DATA B>,<STATUS>[,<BIN No.>]``; STATUS 0 normal, −1 no data, +1 analog
  bridge unbalanced, +2 A/D converter not working, +3 signal source overloaded, +4 ALC
  unable to regulate; a value of 9.9E37 is an overflow.

Why PyVISA directly: PyMeasure's ``AgilentE4980`` reads ``:FETCH?`` and keeps only DATA A
and B (the status, which decides whether a reading is valid, is dropped) and has no bus
trigger; QCoDeS' ``KeysightE4980A`` keeps it but brings QCoDeS' instrument and dataset
framework for six commands. A reading here is one ``*TRG`` query, time-stamped around it.
"""

from __future__ import annotations

from typing import Any

from stretchcap.errors import StretchcapError
from stretchcap.instruments.base import Clock, LCRReading
from stretchcap.io._common import OVERFLOW_TOP, is_overflow
from stretchcap.io.lcr import FUNCTIONS, STATUS_FLAGS

__all__ = ["E4980A", "parse_result", "MODELS", "INTEGRATION"]

#: Models that answer this command set (``*IDN?``'s second field).
MODELS = ("E4980A", "E4980AL", "4284A")
#: Integration time keyword → the ``:APERture`` mnemonic.
INTEGRATION = {"SHORT": "SHOR", "MEDIUM": "MED", "LONG": "LONG"}


def parse_result(text: str, time_s: float, source: str = "meter") -> LCRReading:
    """A measurement result ``<A>,<B>,<STATUS>[,<BIN>]`` as an :class:`LCRReading`.

    Parameters
    ----------
    text : str
        The meter's answer to ``*TRG`` or ``:FETCh?``.
    time_s : float
        Host time stamp [s].
    source : str
        Names the device in errors.

    Raises
    ------
    StretchcapError
        An answer that is not three or four numbers, or an unknown status.
    """
    fields = [f.strip() for f in text.strip().split(",")]
    try:
        a, b, status = float(fields[0]), float(fields[1]), int(float(fields[2]))
    except (IndexError, ValueError):
        raise StretchcapError(
            f"{source}: answered {text.strip()!r}, expected <DATA A>,<DATA B>,<STATUS>"
        ) from None
    if status != 0 and status not in STATUS_FLAGS:
        raise StretchcapError(f"{source}: unknown STATUS {status} in {text.strip()!r}")
    nan = float("nan")
    if status != 0:
        return LCRReading(time_s, nan, nan, status, STATUS_FLAGS[status])
    if is_overflow([a, b]).any():
        return LCRReading(time_s, nan, nan, status, "overflow")
    if abs(a) > OVERFLOW_TOP or abs(b) > OVERFLOW_TOP:  # beyond the code: garbage
        return LCRReading(time_s, nan, nan, status, "impossible")
    return LCRReading(time_s, a, b, status, "")


class E4980A:
    """A Keysight E4980A/AL (or 4284A) on a VISA resource, triggered from the bus.

    Parameters
    ----------
    resource : str
        VISA resource name (``USB0::0x2A8D::0x2F01::MY46618801::INSTR``, ``GPIB0::17::INSTR``).
    clock : Clock
        The acquisition's clock; each reading's time stamp is the midpoint of its query.
    backend : str
        PyVISA backend (``""`` for the installed VISA, ``"@py"``, ``"path.yaml@sim"``).
    timeout_ms : int
        VISA timeout [ms].

    Raises
    ------
    StretchcapError
        No instrument at the resource (PyVISA missing, or the resource does not open).
    """

    def __init__(
        self, resource: str, clock: Clock, *, backend: str = "", timeout_ms: int = 5000
    ) -> None:
        try:
            import pyvisa
        except ImportError:  # pragma: no cover - the extra is installed in tests
            raise StretchcapError(
                f"LCR meter {resource}: PyVISA is not installed (pip install stretchcap[instruments])"
            ) from None
        self.name = f"LCR meter {resource}"
        self.clock = clock
        self.function = "CPD"
        try:
            rm = pyvisa.ResourceManager(backend)
            self._inst: Any = rm.open_resource(resource)
        except (pyvisa.errors.Error, ValueError, OSError) as exc:
            raise StretchcapError(f"{self.name}: no instrument answers ({exc})") from None
        inst: Any = self._inst
        inst.timeout = timeout_ms
        inst.read_termination = inst.write_termination = "\n"
        self._errors: tuple[type[BaseException], ...] = (pyvisa.errors.Error, OSError)

    def _query(self, command: str) -> str:
        try:
            return str(self._inst.query(command))
        except self._errors as exc:
            raise StretchcapError(f"{self.name}: no answer to {command} ({exc})") from None

    def _write(self, command: str) -> None:
        try:
            self._inst.write(command)
        except self._errors as exc:
            raise StretchcapError(f"{self.name}: could not send {command} ({exc})") from None

    def identify(self) -> str:
        """``*IDN?``; refuses an answer whose model is not one of :data:`MODELS`."""
        idn = self._query("*IDN?").strip()
        if not idn:
            raise StretchcapError(f"{self.name}: no instrument answers *IDN?")
        fields = [f.strip() for f in idn.split(",")]
        if len(fields) < 2 or fields[1].upper() not in MODELS:
            raise StretchcapError(
                f"{self.name}: *IDN? answered {idn!r}, not an LCR meter of {', '.join(MODELS)}"
            )
        return idn

    def configure(
        self,
        function: str = "CPD",
        frequency: float = 400.0,
        level: float = 1.0,
        integration: str = "SHORT",
        averaging: int = 1,
    ) -> None:
        """Function, test frequency [Hz], level [V], integration time and averaging rate.

        Sends ``:FUNC:IMP``, ``:FREQ``, ``:VOLT``, ``:APER``, ``:TRIG:SOUR BUS`` and
        ``:INIT:CONT ON`` (the meter then waits for ``*TRG``).

        Raises
        ------
        StretchcapError
            A function the log readers do not know, an integration other than
            SHORT/MEDIUM/LONG, averaging outside 1–256, a frequency or level not > 0.
        """
        function = function.upper()
        if function not in FUNCTIONS:
            raise StretchcapError(
                f"{self.name}: function {function!r}; valid: {', '.join(FUNCTIONS)}"
            )
        if integration.upper() not in INTEGRATION:
            raise StretchcapError(
                f"{self.name}: integration {integration!r}; valid: {', '.join(INTEGRATION)}"
            )
        if not (isinstance(averaging, int) and 1 <= averaging <= 256):
            raise StretchcapError(f"{self.name}: averaging {averaging!r} must be 1–256")
        if not (frequency > 0 and level > 0):
            raise StretchcapError(
                f"{self.name}: frequency {frequency!r} Hz and level {level!r} V must be > 0"
            )
        for command in (
            f":FUNC:IMP {function}",
            f":FREQ {frequency:g}",
            f":VOLT {level:g}",
            f":APER {INTEGRATION[integration.upper()]},{averaging}",
            ":TRIG:SOUR BUS",
            ":INIT:CONT ON",
        ):
            self._write(command)
        self.function = function

    def read(self) -> LCRReading:
        """Trigger one measurement (``*TRG``) and parse its result, time-stamped."""
        t0 = self.clock.now()
        text = self._query("*TRG")
        return parse_result(text, 0.5 * (t0 + self.clock.now()), self.name)

    def fetch(self) -> LCRReading:
        """The last result (``:FETC?``), time-stamped when it arrives."""
        text = self._query(":FETC?")
        return parse_result(text, self.clock.now(), self.name)

    def close(self) -> None:
        """Close the VISA session."""
        try:
            self._inst.close()
        except self._errors:  # pragma: no cover - closing a dead session
            pass
