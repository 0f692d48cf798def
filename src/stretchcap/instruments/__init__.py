"""Instruments: the interfaces an acquisition uses, and the drivers of real devices.

:mod:`.base` defines :class:`Clock` and the interfaces :class:`LCRMeter`, :class:`Camera`
and :class:`TensileSignal`; :mod:`.scpi` drives a Keysight E4980A/AL (or 4284A) over
PyVISA, :mod:`.camera` a USB/UVC camera through OpenCV (GenICam through harvesters,
untested on hardware), :mod:`.serial_gauge` an ASCII force/displacement gauge over
pyserial, :mod:`.daq` a tensile machine's analog outputs through NI-DAQmx (untested on
hardware). :mod:`.registry` holds the drivers by name (:func:`~.registry.register_driver`,
one registration per driver): the command line opens its ``--lcr``, ``--camera`` and
``--tensile`` specs through :func:`~.registry.open_instrument`. This package is in the lab
layer: it imports nothing of the virtual lab or the workflow; the virtual rig
(``stretchcap.virtual_lab.rig``) implements the same interfaces. PyVISA, pyserial,
harvesters and nidaqmx are imported inside the functions that use them.
"""

from __future__ import annotations

from stretchcap.instruments.base import (
    Camera,
    Clock,
    Frame,
    LCRMeter,
    LCRReading,
    TensileReading,
    TensileSignal,
)

__all__ = [
    "Clock",
    "LCRReading",
    "Frame",
    "TensileReading",
    "LCRMeter",
    "Camera",
    "TensileSignal",
]
