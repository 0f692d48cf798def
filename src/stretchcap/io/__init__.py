"""Readers of lab files, in the style of pvlib's iotools.

Each reader is ``read_x(path) -> (DataFrame, metadata)`` with a ``parse_x(fileobj)`` beside it;
columns are renamed to one glossary whose names carry the SI unit (``time_s``,
``extension_m``, ``load_n``, ``strain`` as a fraction, ``stress_pa``, ``capacitance_f``,
``dissipation``, ``resistance_ohm``, ...), values converted on the way in.
Submodules are imported when a reader is first used.

The formats come from one registry (:mod:`stretchcap.io.formats`): each reader registered with
its kind (tensile log, LCR log, ...) and a sniff that recognises its files;
:func:`read_tensile` and :func:`read_lcr` read a sample's files by format, recognised or named.
"""

from __future__ import annotations

from stretchcap._lazy import attach

_READERS = {
    "bluehill": ["read_bluehill", "parse_bluehill"],
    "lcr": ["read_e4980", "parse_e4980", "read_stretchsense", "parse_stretchsense"],
    "frames": [
        "read_frames",
        "read_frame_times",
        "parse_frame_times",
        "read_image",
        "read_gray",
        "frame_paths",
        "frame_table",
        "frame_times_from_names",
    ],
    "manifest": ["read_manifest", "parse_manifest"],
    "srmd": ["read_srmd", "parse_srmd", "read_treloar", "parse_treloar"],
    "readings": ["read_readings", "read_uniaxial"],
    "model_file": ["read_model_file", "write_model_file"],
    "imada": ["read_imada", "parse_imada"],
    "tensile": ["read_fit_data", "bluehill_uniaxial"],
    "formats": [
        "FORMATS",
        "FileFormat",
        "register_format",
        "recognise",
        "read_lab_file",
        "read_tensile",
        "read_lcr",
    ],
    "results_file": ["read_results"],
}
_WHERE = {name: f"stretchcap.io.{module}" for module, names in _READERS.items() for name in names}

__all__ = sorted(_WHERE)

__getattr__, __dir__ = attach(__name__, _WHERE)
