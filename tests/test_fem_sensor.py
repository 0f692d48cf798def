"""One design solved (stretchcap.fem.sensor) and the stack's electrical keys."""

from __future__ import annotations

import numpy as np
import pytest

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.geometry import EPSILON_0
from stretchcap.laminate import Layer, Stack, standard_stack
from stretchcap.materials import CompressibleNeoHooke

pytest.importorskip("felupe", reason="felupe (extra stretchcap[fem]) not installed")
pytest.importorskip("skfem", reason="scikit-fem (extra stretchcap[fem]) not installed")

from stretchcap.fem import ROW_KEYS, electrical, solve_sensor  # noqa: E402

COARSE = {"n_width": 8, "n_layer": 2, "n_air": 6}


def _with(stack: Stack, index: int, **keys) -> Stack:
    layers = list(stack.layers)
    u = layers[index]
    layers[index] = Layer(u.name, u.thickness, u.material, u.dielectric, **keys)
    return Stack(tuple(layers))


def test_homogeneous_sensor_stretches_as_one_plus_strain():
    """Issue item 5, through the whole solve: a homogeneous strip (ν = 0.3) without
    transitions has C/C0 = 1 + ε (its section's C′ is scale-free) and ν_w = ν_t; FE within
    0.5 % (the issue's tolerance)."""
    m = CompressibleNeoHooke.from_poisson(0.1e6, 0.3)
    st = Stack(tuple(Layer(u.name, u.thickness, m, u.dielectric) for u in standard_stack().layers))
    eps = np.array([0.0, 0.75, 1.5])
    s = solve_sensor(st, 10e-3, 100e-3, eps, transition_length=0, tab_length=0, mesh=COARSE,
                     levels=1)  # fmt: skip
    np.testing.assert_allclose(s.c_over_c0, 1 + eps, rtol=5e-3)
    np.testing.assert_allclose(s.nu_w_mean[1:], s.nu_t_mean[1:], rtol=5e-3)
    # width and thickness scale alike, so the fringe of the deformed section stays the one
    # at rest (the statement; same 0.5 %)
    np.testing.assert_allclose(s.fringe_factor_strained, s.fringe_factor, rtol=5e-3)


def test_standard_sensor_rows():
    eps = np.array([0.0, 0.5, 1.5])
    # three meshes, the default finest; load steps of up to 0.5 (fem_strip's default) to
    # keep the fast suite fast
    s = solve_sensor(standard_stack(), 10e-3, 100e-3, eps, max_step=0.5)
    rows = s.rows()
    assert [list(r)[: len(ROW_KEYS)] for r in rows] == [list(ROW_KEYS)] * 3
    # at rest every section has the same C′: C0 = fringe × the parallel plate over the gauge
    # and both transitions (an identity of the chain: 1e-12)
    plate = EPSILON_0 * paper.DIELECTRIC_EPS_R * 10e-3 * (100e-3 + 2 * 5e-3) / 0.6e-3
    assert s.capacitance[0] == pytest.approx(s.fringe_factor * plate, rel=1e-12)
    assert s.c_over_c0[0] == 1.0 and np.all(np.diff(s.c_over_c0) > 0)
    assert np.isnan(s.nu_w_mean[0]) and np.all(np.isfinite(s.nu_w_mean[1:]))
    # the standard stack of `laminate`: ν_w falls (0.32 → 0.30, the statement)
    assert s.nu_w_mean[1] > s.nu_w_mean[2]
    # tabs add capacitance; the resistance shows in D, which grows with strain
    assert np.all(s.cp > s.capacitance * 0.99) and np.all(np.diff(s.d) > 0)
    # a Richardson estimate for every quantity, finite where the quantity is
    for q, err in s.error.items():
        assert np.all(np.isfinite(err) | np.isnan(getattr(s, q, np.nan))), q
    # the ratios' own estimate comes from the mechanics on the medium, finest and twice the
    # finest mesh (the coarsest, one cell per layer, is outside the asymptotic range:
    # docs/physical-truth.md), with its observed order in every row
    assert s.mechanics_meshes == ({"n_width": 8, "n_layer": 2}, {"n_width": 16, "n_layer": 4},
                                  {"n_width": 32, "n_layer": 8})  # fmt: skip
    for q in ("nu_w_mean", "nu_t_mean", "nu_w_edge", "nu_t_edge"):
        assert np.all(np.isfinite(s.error[q][1:]) & (s.error[q][1:] > 0)), q
        assert all(np.isfinite(r[f"{q}_order"]) for r in rows[1:]), q
    # the free face's ν_t converges slowest (the interface corner is singular): its
    # estimate is the largest of the ratios'
    assert np.all(s.error["nu_t_edge"][1:] > s.error["nu_t_mean"][1:])


def test_no_resistance_meter_sees_the_capacitance():
    """Issue item 5 through the solve: R → 0 and tan δ = 0 give Cp = C, tabs included
    (C of the chain, the sum of its sections at rest: 1e-12), and D = 0."""
    st = _with(_with(standard_stack(), 0, sheet_resistance=0.0), 2, sheet_resistance=0.0)
    st = _with(st, 1, tan_delta=0.0)
    s = solve_sensor(st, 10e-3, 100e-3, [0.0], mesh=COARSE, levels=1)
    tabs = s.capacitance[0] * 2 * paper.TAB_LENGTH / (100e-3 + 2 * paper.TRANSITION_LENGTH)
    assert s.cp[0] == pytest.approx(s.capacitance[0] + tabs, rel=1e-12)
    assert abs(s.d[0]) < 1e-12


def test_meter_driven_again_from_the_solved_line():
    """SensorSolution.meter rebuilds the same line: the solve's own Cp and D with no
    arguments (1e-12); ideal electrodes and no loss give the line's capacitance; more sheet
    resistance or frequency raises D, and the lumped correction then falls short of C, as a
    distributed line does (tests/test_fem_line.py for the uniform line's −D²/5)."""
    from stretchcap.fem import lumped_cs

    s = solve_sensor(standard_stack(), 10e-3, 100e-3, [0.0, 1.5], mesh=COARSE, levels=1)
    cp, d = s.meter()
    np.testing.assert_allclose(cp, s.cp, rtol=1e-12)
    np.testing.assert_allclose(d, s.d, rtol=1e-12)
    cp0, d0 = s.meter(sheet_resistance=0.0, tan_delta=0.0)
    np.testing.assert_allclose(cp0, s.line_capacitance(), rtol=1e-12)
    assert np.all(np.abs(d0) < 1e-12)
    cp_hi, d_hi = s.meter(sheet_resistance=1100.0, tan_delta=0.0)
    assert d_hi[1] > 5 * s.d[1] > 0
    assert lumped_cs(cp_hi[1], d_hi[1]) < s.line_capacitance()[1]
    _, d_f = s.meter(frequency=4000.0, tan_delta=0.0)
    np.testing.assert_allclose(d_f, d_hi, rtol=1e-9)  # ωRC is what counts: 10 R = 10 f


def test_rc_correction_range_of_validity_on_the_solved_line():
    """docs/physical-truth.md and docs/paper-claims.md: on the standard sensor's line at 150 %
    the lumped C_s = C_p (1 + D²) is within 1 % of the line's C wherever D ≤ 0.15, its
    error ≈ 1.45 × −D²/5 while D is small (the tabs add C without loss), and near D ≈ 0.47
    it fails by several per cent. A coarse mesh and laminate's standard stack: the ratio
    depends on the chain's proportions, not on the C′ to 1 %."""
    from stretchcap.fem import lumped_cs

    s = solve_sensor(standard_stack(), 10e-3, 100e-3, [1.5], mesh=COARSE, levels=1)
    true_c = s.line_capacitance()[0]
    sweep = []
    for r_sq in (55.0, 110.0, 220.0, 280.0, 330.0, 900.0):
        cp, d = s.meter(sheet_resistance=r_sq, tan_delta=0.0)
        sweep.append((float(d[0]), lumped_cs(cp[0], d[0]) / true_c - 1))
    ds = [d for d, _ in sweep]
    assert ds == sorted(ds) and ds[0] < 0.05 and 0.4 < ds[-1] < 0.55
    for d, err in sweep:
        if d <= 0.15:
            assert -0.01 < err < 0, (d, err)
            assert err / (-(d**2) / 5) == pytest.approx(1.46, abs=0.06), (d, err)
    assert sweep[-1][1] < -0.05


def test_electrical_defaults_and_keys():
    e = electrical(standard_stack())
    assert e["sheet_resistance"] == (paper.ELECTRODE_SHEET_RESISTANCE,) * 2
    assert e["tan_delta"] == paper.DIELECTRIC_TAN_DELTA
    assert e["eps_r"][1] == paper.DIELECTRIC_EPS_R
    st = _with(_with(standard_stack(), 2, sheet_resistance=50.0), 1, eps_r=4.0, tan_delta=0.01)
    e = electrical(st)
    assert e["sheet_resistance"] == (paper.ELECTRODE_SHEET_RESISTANCE, 50.0)
    assert e["eps_r"][1] == 4.0 and e["tan_delta"] == 0.01
    assert electrical(st, eps_r=2.5)["eps_r"][1] == 2.5


def test_default_eps_r_is_the_lumped_labs():
    # paper.py's default is the lumped virtual lab's ε_r (virtual_lab.physics.campaign_eps_r:
    # Eq 1 solved for C0 = 50 pF over the standard gauge and transitions), to round-off
    from stretchcap.geometry import SensorGeometry

    lumped = SensorGeometry.eps_r_for(
        paper.STANDARD_C0,
        paper.STANDARD_LENGTH + 2 * paper.TRANSITION_LENGTH,
        paper.STANDARD_WIDTH,
        paper.STANDARD_THICKNESS,
    )
    assert paper.DIELECTRIC_EPS_R == pytest.approx(lumped, rel=1e-12)


def test_stack_toml_electrical_keys(tmp_path):
    text = (
        '[[layer]]\nname = "b"\nthickness_mm = 0.2\nmaterial = "neo-hookean"\nmu_mpa = 0.3\n'
        "sheet_resistance_ohm_sq = 80\n"
        '[[layer]]\nname = "d"\nthickness_mm = 0.6\nmaterial = "neo-hookean"\nmu_mpa = 0.07\n'
        "dielectric = true\neps_r = 3.5\ntan_delta = 0.004\n"
        '[[layer]]\nname = "t"\nthickness_mm = 0.2\nmaterial = "neo-hookean"\nmu_mpa = 0.3\n'
    )
    path = tmp_path / "STACK.toml"
    path.write_text(text)
    st = Stack.from_toml(path)
    assert st.layers[0].sheet_resistance == 80.0 and st.layers[2].sheet_resistance is None
    assert st.layers[1].eps_r == 3.5 and st.layers[1].tan_delta == 0.004
    path.write_text(text.replace("sheet_resistance_ohm_sq = 80", 'sheet_resistance_ohm_sq = "x"'))
    with pytest.raises(StretchcapError, match="not a number"):
        Stack.from_toml(path)
    path.write_text(text.replace("eps_r = 3.5", "eps_r = 0.5"))
    with pytest.raises(StretchcapError, match="eps_r must be >= 1"):
        Stack.from_toml(path)
    path.write_text(text.replace("tan_delta = 0.004", "sheet_resistance_ohm_sq = 1"))
    with pytest.raises(StretchcapError, match="dielectric has no sheet"):
        Stack.from_toml(path)


def test_solve_refuses_bad_input():
    with pytest.raises(StretchcapError, match="increase"):
        solve_sensor(standard_stack(), 10e-3, 100e-3, [0.5, 0.1], mesh=COARSE, levels=1)
    with pytest.raises(StretchcapError, match="width"):
        solve_sensor(standard_stack(), -1.0, 100e-3, [0.5], mesh=COARSE, levels=1)
    with pytest.raises(StretchcapError, match="too coarse"):
        solve_sensor(standard_stack(), 10e-3, 100e-3, [0.5], mesh={"n_width": 2, "n_layer": 1,
                     "n_air": 2})  # fmt: skip


def test_designs_of_one_section_share_its_solves(monkeypatch):
    """Two designs of one stack and width, differing in length only: the second solve in
    the same process reuses the section's mechanics and field (fem_strip runs once per
    mesh), and gives what a solve of its own gives, to the last bit."""
    import stretchcap.fem.sensor as sensor

    calls = []
    real = sensor.fem_strip

    def counted(*args, **kwargs):
        calls.append(kwargs.get("n_width"))
        return real(*args, **kwargs)

    monkeypatch.setattr(sensor, "fem_strip", counted)
    monkeypatch.setattr(sensor, "_MEMO", {"section": None})
    st, eps = standard_stack(), np.array([0.0, 0.5])
    mesh = {"n_width": 4, "n_layer": 2, "n_air": 4}
    first = solve_sensor(st, 10e-3, 100e-3, eps, mesh=mesh, levels=1)
    second = solve_sensor(st, 10e-3, 50e-3, eps, mesh=mesh, levels=1)
    assert calls == [4]  # the second design found the section solved
    sensor._MEMO.clear()
    sensor._MEMO["section"] = None
    alone = solve_sensor(st, 10e-3, 50e-3, eps, mesh=mesh, levels=1)
    assert calls == [4, 4]
    for q in ("capacitance", "cp", "d", "nu_w_mean", "nu_t_edge"):
        np.testing.assert_array_equal(getattr(second, q), getattr(alone, q))
    assert second.capacitance[1] < first.capacitance[1]  # the shorter gauge: its own length
    # another width is another section: solved again, the last one's solves dropped
    solve_sensor(st, 5e-3, 50e-3, eps, mesh=mesh, levels=1)
    assert calls == [4, 4, 4] and sensor._MEMO["section"][1] == 5e-3
