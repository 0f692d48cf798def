"""The reader families of trust round two (item 9), one Hypothesis corpus per reader that
``tests/test_io_fuzz.py`` does not cover: a valid file of each, mangled (lines deleted,
repeated or swapped, bytes flipped, cut short), read from disk. The only exception that may
escape is StretchcapError, and a file that reads is read within its limits. A few examples
each in the fast suite, more under ``slow``."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from _calibrated import exponent
from stretchcap.errors import StretchcapError
from test_io_fuzz import mangled


def _model_file(path):
    from stretchcap.io.model_file import from_file_dict, read_model_file

    return from_file_dict(read_model_file(path), str(path))


def _readings(path):
    from stretchcap.io.readings import read_readings

    return read_readings(path)


def _uniaxial(path):
    from stretchcap.io.readings import read_uniaxial

    return read_uniaxial(path)


def _cycles(path):
    from stretchcap.cycles import read_cycle_file

    return read_cycle_file(path)


def _stack(path):
    from stretchcap.laminate import Stack

    return Stack.from_toml(path)


def _model_text() -> bytes:
    data = exponent().to_dict()
    data["draws"] = data["draws"][:3]
    return json.dumps(data, indent=1).encode()


_t = np.arange(0.0, 20.0, 0.5)
_strain = 0.5 * (1 - np.cos(2 * np.pi * _t / 10))
READERS = {
    "model file": (_model_file, "model.json", _model_text()),
    "readings": (_readings, "r.csv", b"time_s,capacitance_pf\n0,50\n0.1,55.5\n0.2,61\n0.3,70\n"),
    "uniaxial": (_uniaxial, "m.csv", b"strain,stress_mpa\n0.1,0.03\n0.5,0.12\n1.0,0.2\n"),
    "cycles": (
        _cycles,
        "c.csv",
        (
            "time_s,strain,capacitance_pf\n"
            + "".join(
                f"{a},{b:.4f},{50 * (1 + 1.3 * b):.4f}\n" for a, b in zip(_t, _strain, strict=True)
            )
        ).encode(),
    ),
    "stack": (
        _stack,
        "STACK.toml",
        b'[[layer]]\nname = "d"\nthickness_mm = 0.6\nmaterial = "neo-hookean"\n'
        b"mu_mpa = 0.0667\ndielectric = true\n",
    ),
}
FEW = settings(
    max_examples=10,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
MANY = settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


def _read(tmp_path, name: str, blob: bytes) -> None:
    reader, file_name, _ = READERS[name]
    path = tmp_path / file_name
    path.write_bytes(blob)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a reader's notes are fine here
        try:
            reader(path)
        except StretchcapError:
            pass


@pytest.mark.parametrize("name", sorted(READERS))
def test_each_valid_file_reads(tmp_path, name):
    reader, file_name, data = READERS[name]
    (tmp_path / file_name).write_bytes(data)
    reader(tmp_path / file_name)  # the family's seed is a file the reader takes


@pytest.mark.parametrize("name", sorted(READERS))
def test_a_mangled_file_is_read_or_refused_cleanly(tmp_path, name):
    @FEW
    @given(mangled(READERS[name][2]))
    def run(blob: bytes) -> None:
        _read(tmp_path, name, blob)

    run()


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(READERS))
def test_a_mangled_file_is_read_or_refused_cleanly_many(tmp_path, name):
    @MANY
    @given(mangled(READERS[name][2]))
    def run(blob: bytes) -> None:
        _read(tmp_path, name, blob)

    run()
