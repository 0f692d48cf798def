"""Cycle metrics (stretchcap.cycles.metrics) on loops with closed-form answers and on real data."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.stats import linregress
from tests._shared import shared_data

from stretchcap.cycles import Cycle, analyze_cycles, cycle_metrics, read_cycle_file
from stretchcap.errors import StretchcapError


def loops(h=0.05, n=300, c0=(100e-12,), gf=0.8, shift=(0.0,), times=None):
    """Records of cycles: loading C0(1 + GF ε), unloading lower by 4 h ε (1 − ε) C0 GF.

    For each cycle: H = h (at ε = 0.5, FS = C0 GF), loop area = (2/3) h C0 GF, terminal
    linearity = h/2 and best-fit linearity = h/3 (the least-squares line of ε² on [0, 1] is
    ε − 1/6, largest residual 1/6 at the ends).
    """
    e = np.linspace(0, 1, n)
    xs, ys, cycles, ts = [], [], [], []
    start = 0
    for k, (c, s) in enumerate(zip(c0, shift, strict=True)):
        load = c * (1 + gf * e) + s * c * gf
        unload = c * (1 + gf * e) - 4 * h * e * (1 - e) * c * gf
        xs += [e, e[::-1]]
        ys += [load, unload[::-1]]
        cycles.append(Cycle(k, np.arange(start, start + n), np.arange(start + n, start + 2 * n)))
        cycles[-1].rest.resize(0)
        start += 2 * n
        if times is not None:
            ts.append(times[k] * np.arange(2 * n) + (ts[-1][-1] + 1 if ts else 0))
    return np.concatenate(xs), np.concatenate(ys), cycles, (np.concatenate(ts) if ts else None)


def test_closed_form_loop():
    x, y, cycles, _ = loops(h=0.05)
    m = cycle_metrics(x, y, cycles[0])
    fs = 100e-12 * 0.8
    assert_allclose(m.hysteresis_fs, 0.05, rtol=1e-3)  # grid of 101 strains holds ε = 0.5
    assert_allclose(m.loop_area, 2 / 3 * 0.05 * fs, rtol=1e-3)  # trapezoid on 101 points
    assert_allclose(m.linearity_terminal_fs, 0.05 / 2, rtol=1e-3)
    assert_allclose(m.linearity_fs, 0.05 / 3, rtol=0.02)  # LS line on 101 points, not on [0, 1]
    assert_allclose(m.gauge_factor_loading, 0.8, rtol=1e-9)  # an exact line
    assert_allclose(m.c0, 100e-12, rtol=1e-12)  # no rest readings: the first loading one
    assert m.gauge_factor_unloading < 0.8


def test_mechanical_cycle_has_no_gauge_factor():
    x, y, cycles, _ = loops()
    m = cycle_metrics(x, y * 1e16, cycles[0], capacitance=False)  # a "stress" [Pa]
    assert m.gauge_factor_loading is None and m.c0 is None
    assert_allclose(m.hysteresis_fs, 0.05, rtol=1e-3)  # fractions do not depend on the unit


def test_repeatability_drift_and_settling():
    # five cycles; C0 falls 1 pF a cycle; cycle 1's loading branch sits 1 % FS high
    c0 = 100e-12 - 1e-12 * np.arange(5)
    x, y, cycles, _ = loops(c0=tuple(c0), shift=(0, 0.01, 0, 0, 0))
    rep = analyze_cycles(x, y, cycles)
    # no rest readings: C0 is each cycle's first loading reading, raised by the shift in cycle 1
    first = c0 * (1 + 0.8 * np.array([0, 0.01, 0, 0, 0]))
    assert_allclose(rep.c0_drift["total"], -4e-12, rtol=1e-9)
    assert_allclose(rep.c0_drift["per_cycle"], linregress(np.arange(5), first).slope, rtol=1e-9)
    assert_allclose(rep.c0_drift["largest_step"], first[1] - first[2], rtol=1e-9)
    assert rep.settled_cycle == 2  # cycle 1's hysteresis is off by 1 % FS > 0.5 % FS
    # settled cycles 2–4: branches of different C0 differ by up to 2 pF × (1 + 0.8) / FS
    fs = np.mean(c0[2:]) * 0.8
    assert_allclose(rep.repeatability_fs["loading"], 2e-12 * 1.8 / fs, rtol=1e-2)
    assert rep.statistics["hysteresis_fs"]["n"] == 3


def test_rate_dependence_groups_speeds():
    x, y, cycles, t = loops(c0=(100e-12,) * 4, shift=(0,) * 4, times=(0.01, 0.01, 0.1, 0.1))
    rep = analyze_cycles(x, y, cycles, time=t)
    assert [r["n"] for r in rep.rates] == [2, 2]
    assert_allclose([r["rate"] for r in rep.rates], [1 / 299 / 0.1, 1 / 299 / 0.01], rtol=1e-9)


def test_short_branch_is_left_out_with_a_note():
    x, y, cycles, _ = loops(c0=(100e-12, 100e-12), shift=(0, 0))
    short = Cycle(1, cycles[1].loading[:2], cycles[1].unloading)
    rep = analyze_cycles(x, y, [cycles[0], short])
    assert len(rep.cycles) == 1 and "fewer than the 3" in rep.notes[0]
    with pytest.raises(StretchcapError, match="no cycle with computable metrics"):
        analyze_cycles(x, y, [short])
    with pytest.raises(StretchcapError, match="no complete"):
        analyze_cycles(x, y, [])


def test_stretchsense_metrics_match_the_reference_numbers():
    f = read_cycle_file(shared_data("stretchsense", "StretchTesting.csv"))
    rep = f.report()
    assert len(rep.cycles) == 20  # 20 trials, each one load–unload cycle
    gf = rep.statistics["gauge_factor_loading"]["mean"]
    c0 = rep.statistics["c0"]["mean"]
    # SOURCE.md: OLS slope ≈ 18.12 pF/mm over all readings; GF = slope × L0 / C0, L0 = 10 mm
    assert_allclose(gf, 18.12e-12 * 10 / c0, rtol=0.02)
    # SOURCE.md: C at ~10 mm, T1 220.7 pF, T20 221.6 pF, but T20's first reading is at
    # 10.09 mm: referred to the rest length (10.00 mm) by the local slope, C0 falls
    first = [np.min(f.strain[c.loading]) for c in f.cycles]
    assert_allclose([m.rest_strain for m in rep.cycles], first)  # 10.00 … 10.15 mm
    assert_allclose(rep.cycles[0].c0, 220.7e-12, atol=1e-18)  # T1 starts at 10.00 mm
    assert -0.9e-12 < rep.c0_drift["total"] < -0.6e-12  # measured −0.77 pF (raw: +0.9)
    # SOURCE.md: the IN line ≈ 0.5 pF above the DE line (fitted lines); ours: the mean gap
    gap = np.mean([m.loop_area / np.ptp(m.strain_range) for m in rep.cycles])
    assert 0.2e-12 < gap < 0.8e-12
    assert all(0 < m.hysteresis_fs < 0.05 for m in rep.cycles)  # a small hysteresis


def test_bluehill_cyclic_compression_softens():
    f = read_cycle_file(shared_data("bluehill", "zh-qiu-cyclic.csv"))
    rep = f.report()
    assert len(rep.cycles) == 20
    h = [m.hysteresis_fs for m in rep.cycles]
    assert h[0] > 2 * h[-1]  # Mullins: the first cycle dissipates most (our 0.31 vs 0.078)
    # SOURCE.md: peak stress 0.408 MPa in cycle 1 → 0.369 MPa in cycle 20; FS follows
    assert_allclose(rep.cycles[0].full_scale, 0.408e6, rtol=0.01)
    assert_allclose(rep.cycles[-1].full_scale, 0.369e6, rtol=0.03)
    assert rep.settled_cycle is not None and rep.settled_cycle > 1
    assert rep.c0_drift is None and rep.cycles[0].gauge_factor_loading is None


def _rest_jittered(rest_strain, offset, span, gf_strain=0.6, n=40):
    """Cycles of a linear sensor C = offset + span ε / gf_strain from ε = rest_strain to
    gf_strain and back, the rest readings at the cycle's first strain."""
    xs, ys, cycles, start = [], [], [], 0
    for k, (r, c, sp) in enumerate(zip(rest_strain, offset, span, strict=True)):
        e = np.linspace(r, gf_strain, n)
        y = c + sp * e / gf_strain
        xs += [e[:1], e, e[::-1]]
        ys += [y[:1], y, y[::-1]]
        load = np.arange(start + 1, start + 1 + n)
        cycles.append(Cycle(k, load, load + n, np.array([start])))
        start += 1 + 2 * n
    return np.concatenate(xs), np.concatenate(ys), cycles


def test_c0_is_referred_to_the_rest_length_before_the_drift():
    # no drift at all, but rest lengths that vary from cycle to cycle (0 … 1.5 % strain):
    # the raw first reading would drift by +0.9 pF, the referred C0 does not move
    rest = np.array([0.0, 0.01, 0.015, 0.005, 0.0, 0.012])
    x, y, cycles = _rest_jittered(rest, [220e-12] * 6, [110e-12] * 6)
    rep = analyze_cycles(x, y, cycles)
    assert_allclose([m.c0 for m in rep.cycles], 220e-12, rtol=1e-12)
    assert abs(rep.c0_drift["total"]) < 1e-20 and abs(rep.c0_drift["per_cycle"]) < 1e-20
    assert_allclose([m.span for m in rep.cycles], 110e-12, rtol=1e-12)
    assert abs(rep.span_drift["total"]) < 1e-20
    # a known offset and span drift, with the same jitter: both recovered, with their signs
    k = np.arange(6)
    x, y, cycles = _rest_jittered(rest, 220e-12 - 0.05e-12 * k, 110e-12 - 0.3e-12 * k)
    rep = analyze_cycles(x, y, cycles)
    assert_allclose(rep.c0_drift["per_cycle"], -0.05e-12, rtol=1e-9)
    assert_allclose(rep.c0_drift["total"], -0.25e-12, rtol=1e-9)
    assert_allclose(rep.span_drift["per_cycle"], -0.3e-12, rtol=1e-9)
    assert_allclose(rep.span_drift["total"], -1.5e-12, rtol=1e-9)
    assert rep.span_strain == pytest.approx(0.6)


def test_stretchsense_drifts_have_calibrates_sign():
    # the issue: cycles said +0.9 pF while calibrate's drift over the same trials is negative
    from stretchcap.calibration import calibrate, read_calibration_data

    path = shared_data("stretchsense", "StretchTesting.csv")
    rep = read_cycle_file(path).report()
    d = read_calibration_data(path)
    model = calibrate(d.strain, d.capacitance, groups=d.groups, seed=0, n_boot=0)
    drift = model.trial_scatter["drift"]["per_trial"]  # of ln C, per trial
    assert drift < 0
    for what in (rep.c0_drift, rep.span_drift):
        assert np.sign(what["total"]) == np.sign(what["per_cycle"]) == np.sign(drift)
    # span drift: measured −0.26 pF per trial (the issue: −0.29), −4.9 pF over the 20
    assert -0.35e-12 < rep.span_drift["per_cycle"] < -0.2e-12
