"""The distributed RC line (stretchcap.fem.line) against its limits: no resistance, the
leading-order expansion, chaining. Pure numpy: no FE extra needed."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from stretchcap.errors import StretchcapError
from stretchcap.fem.line import Segment, cp_d, line_impedance, lumped_cs

F = 400.0  # the paper's test frequency
L = 0.1
C_PER_M = 50e-12 / L  # a 50 pF line


def test_no_resistance_is_the_capacitor():
    """Issue item 5: R → 0 gives Cp = C (and D = tan δ) to round-off (1e-12)."""
    for tan_delta in (0.0, 0.002):
        cp, d = cp_d([Segment(L, C_PER_M, 0.0, tan_delta)], F)
        assert cp == pytest.approx(50e-12 / (1 + tan_delta**2), rel=1e-12)
        assert d == pytest.approx(tan_delta, rel=1e-12, abs=1e-15)
    cp, d = cp_d([Segment(L, C_PER_M, 1e-9, 0.0)], F)  # and continuously so
    assert cp == pytest.approx(50e-12, rel=1e-12)


def test_line_acts_like_a_third_of_its_resistance():
    """At ωRC ≪ 1 an open line driven at one end is R/3 in series with C
    (Z = 1/(jωC) + R/3 + O(ωR²C)); tolerance 1e-4 at ωRC = 1e-3."""
    omega = 2 * np.pi * F
    r_total = 1e-3 / (omega * 50e-12)
    z = line_impedance([Segment(L, C_PER_M, r_total / L)], F)
    assert z.real == pytest.approx(r_total / 3, rel=1e-4)
    assert z.imag == pytest.approx(-1 / (omega * 50e-12), rel=1e-4)


def test_lumped_correction_errs_by_a_fifth_of_d_squared():
    """Issue item 5: with D = 0.2 the lumped correction C_s = C_p (1 + D²) errs against the
    line's C by −D²/5 (Z ≈ 1/(jωC) + R/3 − jωR²C/45 gives C_s/C − 1 = −x²/45 with D = x/3)
    within 5 % (the next order; measured 0.6 %)."""

    def d_of(r_total):
        return cp_d([Segment(L, C_PER_M, r_total / L)], F)[1] - 0.2

    r_total = brentq(d_of, 1.0, 1e8)
    cp, d = cp_d([Segment(L, C_PER_M, r_total / L)], F)
    assert d == pytest.approx(0.2, rel=1e-9)
    error = lumped_cs(cp, d) / 50e-12 - 1
    assert error == pytest.approx(-(d**2) / 5, rel=0.05)


def test_chained_segments_are_one_line():
    # a uniform line cut into three chained pieces is the same line (round-off, 1e-10)
    seg = Segment(L, C_PER_M, 5e6, 0.002)
    parts = [Segment(L * f, C_PER_M, 5e6, 0.002) for f in (0.2, 0.5, 0.3)]
    assert line_impedance(parts, F) == pytest.approx(line_impedance([seg], F), rel=1e-10)


def test_order_of_segments_matters_for_resistance():
    # a resistive piece near the driven end costs more D than the same piece far from it
    good, bad = Segment(0.05, C_PER_M, 0.0), Segment(0.05, C_PER_M, 2e7)
    assert cp_d([bad, good], F)[1] > cp_d([good, bad], F)[1]


def test_segment_refuses_nonsense():
    with pytest.raises(StretchcapError):
        Segment(0.0, C_PER_M, 1.0)
    with pytest.raises(StretchcapError):
        Segment(L, C_PER_M, -1.0)
    with pytest.raises(StretchcapError):
        line_impedance([], F)
