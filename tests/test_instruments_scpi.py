"""The E4980A SCPI driver against a pyvisa-sim instrument definition (tests/data/e4980a.yaml).

pyvisa-sim answers statically: these tests check the dialogue (``*IDN?``, the configuration
commands, ``*TRG``/``:FETC?`` in the documented ``+A,+B,+STATUS`` form), not physics. A
configuration command the definition does not know queues ``ERROR``, which the next query
would read, so a wrong command fails the test. Expected values are the canned answers, exact.
"""

import math
from pathlib import Path

import pytest

pytest.importorskip("pyvisa_sim")

from stretchcap.errors import StretchcapError  # noqa: E402
from stretchcap.instruments.base import Clock  # noqa: E402
from stretchcap.instruments.scpi import E4980A, parse_result  # noqa: E402

SIM = f"{Path(__file__).parent / 'data' / 'e4980a.yaml'}@sim"
NORMAL = "USB0::0x2A8D::0x2F01::MY46618801::INSTR"


def meter(resource: str = NORMAL) -> E4980A:
    return E4980A(resource, Clock(), backend=SIM)


def test_identify_configure_and_read_a_normal_reading():
    m = meter()
    assert m.identify().split(",")[1] == "E4980A"
    m.configure()  # CPD, 400 Hz, 1 V, SHORT, averaging 1
    r = m.read()
    assert (r.a, r.b, r.status, r.flag) == (5.01234e-11, 1.234e-2, 0, "")
    assert r.valid and r.time_s >= 0
    f = m.fetch()
    assert (f.a, f.b) == (5.01e-11, 1.2e-2)
    m.configure("CSD", 1000.0, 0.5, "MEDIUM", 4)
    assert m.read().valid  # an unknown command would have queued ERROR here
    m.close()


def test_overflow_is_flagged_never_a_value():
    m = meter("USB0::0x2A8D::0x2F01::MY46618802::INSTR")
    m.identify()
    r = m.read()
    assert r.flag == "overflow" and math.isnan(r.a) and math.isnan(r.b)


def test_non_zero_status_is_flagged():
    m = meter("USB0::0x2A8D::0x2F01::MY46618803::INSTR")
    r = m.read()
    assert (r.status, r.flag) == (3, "source-overload") and math.isnan(r.a)
    assert m.fetch().flag == "no-data"  # status -1


def test_the_4284a_subset_with_a_bin_field():
    m = meter("GPIB0::17::INSTR")
    assert "4284A" in m.identify()
    m.configure()
    assert m.read().a == 4.99e-11


def test_a_device_that_is_not_a_meter_is_refused_by_name():
    m = meter("GPIB0::16::INSTR")
    with pytest.raises(StretchcapError, match=r"GPIB0::16::INSTR.*MODEL 2000.*not an LCR meter"):
        m.identify()


def test_no_instrument_at_the_resource():
    with pytest.raises(StretchcapError, match=r"LCR meter GPIB0::3::INSTR: no instrument answers"):
        meter("GPIB0::3::INSTR").identify()  # pyvisa-sim opens it; nothing answers


def test_bad_configuration_and_garbled_answers():
    m = meter()
    with pytest.raises(StretchcapError, match="averaging 0"):
        m.configure(averaging=0)
    with pytest.raises(StretchcapError, match="integration 'FAST'"):
        m.configure(integration="FAST")
    with pytest.raises(StretchcapError, match=r"answered 'ERROR'"):
        parse_result("ERROR", 0.0, "LCR meter X")
    with pytest.raises(StretchcapError, match="unknown STATUS 7"):
        parse_result("+1,+2,+7", 0.0)


def test_a_value_beyond_the_overflow_code_is_flagged_impossible():
    for answer, flag in (("1e38,0.01,+0", "impossible"), ("5e-11,-2e38,+0", "impossible"),
                         ("9.9E37,0.01,+0", "overflow"), ("5e-11,0.01,+0", "")):  # fmt: skip
        reading = parse_result(answer, 1.0)
        assert reading.flag == flag, answer
        assert math.isnan(reading.a) == bool(flag) and math.isnan(reading.b) == bool(flag)
