"""Tests of stretchcap.laminate: the bonded stack under uniaxial stretch."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from stretchcap import paper
from stretchcap.cli import main
from stretchcap.errors import StretchcapError
from stretchcap.laminate import (
    Layer,
    Stack,
    free_edge_correction,
    gauge_factor_map,
    identify_electrode,
    solve,
    standard_stack,
)
from stretchcap.materials import CompressibleNeoHooke, Hyperfoam, NeoHooke, secant_modulus, uniaxial
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "stack-standard.toml"
STRAIN = np.linspace(0, 1.5, 31)


def test_defaults_match_paper_moduli():
    st = standard_stack()
    # DESIGN.md / paper: secant moduli over 10 %: electrode 0.8 MPa, dielectric 0.2 MPa
    assert secant_modulus(st.layers[0].material) == pytest.approx(0.8e6, rel=1e-9)
    assert secant_modulus(st.dielectric.material) == pytest.approx(0.2e6, rel=1e-9)
    assert st.thickness == pytest.approx(1.0e-3)


def test_example_toml_is_the_standard_stack():
    a = solve(Stack.from_toml(EXAMPLE), STRAIN)
    b = solve(standard_stack(), STRAIN)
    # the TOML rounds mu to 3 digits: ratios agree to 1e-3
    np.testing.assert_allclose(a.nu_w, b.nu_w, atol=1e-3)
    np.testing.assert_allclose(a.nu_t, b.nu_t, atol=1e-3)


@pytest.mark.parametrize(
    "material",
    [Hyperfoam(0.2e6, 3.0, 0.3), CompressibleNeoHooke.from_poisson(1e5, 0.45), NeoHooke(1e5)],
)
def test_single_layer_is_uniaxial_tension(material):
    r = solve(Stack((Layer("d", 1e-3, material, dielectric=True),)), STRAIN)
    u = uniaxial(material, STRAIN)
    np.testing.assert_allclose(r.stretch_width, u.lateral_stretch, rtol=1e-10)
    np.testing.assert_allclose(r.stretch_thickness[0], u.lateral_stretch, rtol=1e-10)
    np.testing.assert_allclose(r.nominal_stress, u.nominal_stress, rtol=1e-8, atol=1e-6)


def test_equilibrium_and_energy_minimum():
    st = standard_stack()
    r = solve(st, STRAIN)
    ll = 1 + r.strain
    # width forces sum to zero with current thicknesses: sum t_i sigma_w,i = 0
    total = sum(
        layer.thickness * lt * layer.material.cauchy(ll, r.stretch_width, lt)[1]
        for layer, lt in zip(st.layers, r.stretch_thickness, strict=True)
    )
    assert np.max(np.abs(total)) < 1e-9 * st.layers[0].material.shear_modulus * st.thickness

    def energy(lw, lts):
        return sum(
            layer.thickness * layer.material.energy(ll, lw, lt)
            for layer, lt in zip(st.layers, lts, strict=True)
        )

    e0 = energy(r.stretch_width, r.stretch_thickness)
    for dw in (-1e-3, 1e-3):
        assert np.all(energy(r.stretch_width * (1 + dw), r.stretch_thickness) > e0)


def test_standard_stack_between_its_layers():
    r = solve(standard_stack(), STRAIN)
    assert np.all((r.nu_w > 0.25) & (r.nu_w < 0.47))  # paper: between EIG 0.25 and silicone 0.47
    assert np.all(r.nu_t > 0.47)  # the dielectric thins more than it narrows
    assert r.capacitance_ratio[0] == 1.0 and np.all(np.diff(r.capacitance_ratio) > 0)
    # gauge factor above 1 through the Poisson mismatch (paper)
    assert (r.capacitance_ratio[-1] - 1) / 1.5 > 1
    assert r.stretch_thickness.shape == (3, 31)
    np.testing.assert_allclose(r.nu_w_cauchy[1:], -(r.stretch_width[1:] - 1) / r.strain[1:])


def test_incompressible_layers_give_half():
    st = Stack((Layer("d", 1e-3, NeoHooke(1e5), True), Layer("e", 1e-3, NeoHooke(3e5))))
    r = solve(st, STRAIN)
    np.testing.assert_allclose(r.nu_w, 0.5, atol=1e-10)
    np.testing.assert_allclose(r.nu_t, 0.5, atol=1e-10)


def test_thicker_dielectric_raises_nu_w():
    # paper: the double-thickness sensor has a slightly higher nu_w and lower nu_t
    st = standard_stack()
    std, dbl = solve(st, STRAIN), solve(st.with_dielectric_thickness(1.1e-3), STRAIN)
    assert np.all(dbl.nu_w > std.nu_w) and np.all(dbl.nu_t < std.nu_t)


def test_strain_stiffening_electrode_makes_nu_w_rise():
    # docs/mechanics.md: alpha = 2 hyperfoam -> nu_w falls; a stiffening one (alpha = 8) -> rises
    st = standard_stack()
    assert solve(st, [0.05, 1.5]).nu_w[1] < solve(st, [0.05, 1.5]).nu_w[0]
    stiff = Hyperfoam(st.layers[0].material.mu[0], 8.0, 0.25)
    st8 = st.with_layer_material(0, stiff).with_layer_material(2, stiff)
    r = solve(st8, [0.05, 1.5])
    assert r.nu_w[1] > r.nu_w[0] + 0.02


def test_identify_electrode_recovers_parameters():
    truth = standard_stack()
    eps = np.linspace(0.05, 1.5, 16)
    measured = solve(truth, eps).nu_w
    start = Hyperfoam(0.2e6, 2.0, 0.15)
    guess = truth.with_layer_material(0, start).with_layer_material(2, start)
    fitted, result = identify_electrode(eps, measured, guess, params=("mu", "poisson"))
    assert result.parameters["poisson"] == pytest.approx(0.25, abs=1e-4)
    assert result.parameters["mu"] == pytest.approx(truth.layers[0].material.mu[0], rel=1e-3)
    assert result.rms_error < 1e-6
    # prediction for the half-thickness design
    half = solve(fitted.with_dielectric_thickness(0.36e-3), eps)
    np.testing.assert_allclose(
        half.nu_t, solve(truth.with_dielectric_thickness(0.36e-3), eps).nu_t, atol=1e-4
    )


def test_gauge_factor_map():
    gf = gauge_factor_map([0.0, 0.25], 4.0, [[0.33], [0.1]], strain=1.0)
    assert gf.shape == (2, 2)
    assert np.all(gf > 1)  # low-nu electrodes: above 1 (paper)
    assert gf[0, 0] > gf[0, 1]  # the lower the electrode nu, the higher the gauge factor
    # electrodes like the dielectric: a nearly isotropic sensor, gauge factor <= 1
    assert gauge_factor_map(0.47, 1.0, 0.33, strain=1.0) <= 1.0


def test_free_edge_correction_types():
    assert free_edge_correction(0.55, 0.01) == pytest.approx(0.56)
    s = free_edge_correction(pd.Series([0.5, 0.6]), np.array([0.01, 0.02]))
    assert isinstance(s, pd.Series)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"thickness_mm": 0.0}, "thickness must be > 0"),
        ({"mu_mpa": -0.1}, "layer .e.*mu_p must be > 0"),
        ({"poisson": 0.5}, "Poisson.*0.5"),
        ({"dielectric": False}, "dielectric"),
    ],
)
def test_bad_stack_names_layer(change, message):
    spec = {
        "layer": [
            {
                "name": "e",
                "thickness_mm": 0.2,
                "material": "hyperfoam",
                "mu_mpa": 0.3,
                "alpha": 2,
                "poisson": 0.25,
            },
            {
                "name": "d",
                "thickness_mm": 0.6,
                "material": "compressible-neo-hookean",
                "mu_mpa": 0.07,
                "poisson": 0.47,
                "dielectric": True,
            },
        ]
    }
    target = spec["layer"][1] if "dielectric" in change else spec["layer"][0]
    if "poisson" in change:
        target = spec["layer"][1]
    target.update(change)
    with pytest.raises(StretchcapError, match=message):
        Stack.from_dict(spec)


def test_unknown_top_level_key_refused_as_a_layers_is():
    layer = {"name": "d", "thickness_mm": 0.6, "material": "neo-hookean", "mu_mpa": 0.07}
    with pytest.raises(StretchcapError, match=r"S.toml: unknown top-level keys \['eps_r'\]"):
        Stack.from_dict({"eps_r": -3, "layer": [{**layer, "dielectric": True}]}, "S.toml")


def test_cli_laminate_json(capsys):
    assert main(["laminate", str(EXAMPLE), "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"strain", "stretch_width", "nu_w", "nu_t", "capacitance_ratio"}
    assert len(out["strain"]) == 31 and out["strain"][-1] == pytest.approx(1.5)
    assert main(["laminate", str(EXAMPLE), "--strain", "0:1:0.5", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["strain"] == [0.0, 0.5, 1.0]


def test_cli_laminate_bad_stack(tmp_path, capsys):
    bad = tmp_path / "stack.toml"
    bad.write_text(
        '[[layer]]\nname = "x"\nthickness_mm = -1\nmaterial = "neo-hookean"\nmu_mpa = 0.1\ndielectric = true\n'
    )
    assert main(["laminate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("stretchcap: error:") and "'x'" in err


# --------------------------------------------------------------------------------------------
# issue 12 item 4: a laminate that explains the paper's ν_w(ε) and ν_t(ε)

PAPER_EPS = np.linspace(0.05, 1.5, 12)


@pytest.fixture(scope="module")
def paper_identified():
    """The standard stack with hyperfoam electrodes (μ, α, ν) and the dielectric's bulk modulus
    identified from the paper's ν_w and ν_t (docs/mechanics.md)."""
    return identify_electrode(
        PAPER_EPS,
        PAPER_NU_W(PAPER_EPS),
        standard_stack(),
        ("mu", "alpha", "poisson"),
        nu_t_measured=PAPER_NU_T(PAPER_EPS),
        dielectric_params=("bulk",),
        starts=paper.IDENTIFY_STARTS,
        seed=1,
    )


def test_incompressible_dielectric_forces_nu_t_one_minus_nu_w():
    # λ_t = 1/(λ_L λ_w) exactly, so −ln λ_t/ln λ_L = 1 − ν_w (to rounding)
    st = standard_stack().with_layer_material(1, NeoHooke(0.07e6))
    r = solve(st, STRAIN[1:])
    np.testing.assert_allclose(r.nu_t, 1 - r.nu_w, atol=1e-12)


@pytest.mark.slow  # the electrode identified from the paper's data (about 10 s)
def test_identified_stack_reproduces_paper_trend(paper_identified):
    fitted, result = paper_identified
    r = solve(fitted, [0.0, 1.5])
    # issue 12 item 4: the values at 0 and 150 % within ±0.02 of the paper's (0.30 → 0.39,
    # 0.62 → 0.56; paper.NU_W_POINTS, NU_T_POINTS) and the sign of each slope
    # (measured: 0.314 → 0.376, 0.633 → 0.547)
    (_, w0), (_, w1) = paper.NU_W_POINTS
    (_, t0), (_, t1) = paper.NU_T_POINTS
    np.testing.assert_allclose(r.nu_w, [w0, w1], atol=0.02)
    np.testing.assert_allclose(r.nu_t, [t0, t1], atol=0.02)
    assert r.nu_w[1] > r.nu_w[0] and r.nu_t[1] < r.nu_t[0]
    assert result.success and result.rms_error_w < 0.01 and result.rms_error_t < 0.01
    assert set(result.parameters) == {"mu", "alpha", "poisson", "dielectric.bulk"}
    # the stderr is in the parameter's own scale (not cut off by the Pa/ratio disparity)
    assert 0 < result.stderr["mu"] < result.parameters["mu"]
    assert 0 < result.stderr["dielectric.bulk"] < result.parameters["dielectric.bulk"]
    # the dielectric's secant modulus stays the paper's 0.2 MPa (bulk changes it little)
    assert secant_modulus(fitted.dielectric.material) == pytest.approx(0.2e6, rel=0.02)


@pytest.mark.slow  # the electrode identified from the paper's data (about 10 s)
def test_double_thickness_prediction_matches_paper_statement(paper_identified):
    fitted, _ = paper_identified
    eps = [0.5, 1.0, 1.5]
    std = solve(fitted, eps)
    double = solve(fitted.with_dielectric_thickness(paper.DOUBLE_THICKNESS), eps)
    # paper: the double-thickness sensor has slightly higher ν_w and lower ν_t than the standard
    # (measured: ν_w +0.02 to +0.03, ν_t −0.02 to −0.03)
    assert np.all(double.nu_w > std.nu_w) and np.all(double.nu_t < std.nu_t)
    assert np.all(double.nu_w - std.nu_w < 0.05) and np.all(std.nu_t - double.nu_t < 0.05)


def test_incompressible_dielectric_cannot_reach_paper_sum():
    # ν_w + ν_t ≈ 0.92–0.95 in the paper; an incompressible dielectric gives exactly 1
    st = standard_stack().with_layer_material(1, NeoHooke(0.07e6))
    fitted, res = identify_electrode(
        PAPER_EPS,
        PAPER_NU_W(PAPER_EPS),
        st,
        ("mu", "alpha", "poisson"),
        nu_t_measured=PAPER_NU_T(PAPER_EPS),
    )
    r = solve(fitted, PAPER_EPS)
    np.testing.assert_allclose(r.nu_w + r.nu_t, 1.0, atol=1e-9)
    assert res.rms_error > 0.02


def test_identify_refuses_bad_input():
    st = standard_stack()
    with pytest.raises(StretchcapError, match="nu_t_measured: 3 values for 4 strains"):
        identify_electrode([0.1, 0.5, 1, 1.5], [0.3] * 4, st, nu_t_measured=[0.6] * 3)
    with pytest.raises(StretchcapError, match="dielectric .*has no parameter 'alpha'"):
        identify_electrode([0.1, 0.5, 1], [0.3] * 3, st, dielectric_params=("alpha",))
    with pytest.raises(StretchcapError, match="starts must be >= 1"):
        identify_electrode([0.1, 0.5, 1], [0.3] * 3, st, starts=0)


def test_to_toml_is_the_inverse_of_from_dict():
    # the one STACK.toml writer (design's output, the FE lab's stacks for the free-edge
    # correction): read back, every layer, material parameter and electrical value is equal
    import dataclasses
    import tomllib

    standard = standard_stack()
    layers = list(standard.layers)
    layers[0] = dataclasses.replace(layers[0], sheet_resistance=250.0)
    layers[standard.dielectric_index] = dataclasses.replace(
        standard.dielectric, eps_r=3.1, tan_delta=0.02
    )
    foam = Hyperfoam((0.05e6, 0.01e6), (2.0, -1.5), (0.3, 0.25))
    dielectric = Layer("d", 5e-4, CompressibleNeoHooke(0.1e6, 2e6), dielectric=True)
    stacks = [standard, Stack(tuple(layers)), Stack((Layer("e", 1e-4, foam), dielectric))]
    # NumPy scalars write as numbers, not as np.float64(...), which TOML cannot read
    stacks.append(standard_stack(dielectric_thickness=np.float64(5e-4)))
    for stack in stacks:
        text = stack.to_toml("a comment\nof two lines")
        assert text.startswith("# a comment\n# of two lines\n\n[[layer]]\n")
        back = Stack.from_dict(tomllib.loads(text))
        assert back == stack


_ONE_LAYER = """\
[[layer]]
name = "dielectric"
thickness_mm = 0.6
material = "compressible-neo-hookean"
mu_mpa = {mu}
bulk_mpa = {bulk}
dielectric = true
"""


@pytest.mark.parametrize(
    ("mu", "bulk", "words"),
    [
        ("9" * 5000, "10.0", ["line 5: mu_mpa = an integer of more than", "digits"]),
        ("0.07", "1e308", ["bulk_mpa = 1e+308: expected at most 1e+06 MPa"]),
        ("-1e7", "10.0", ["mu_mpa = -10000000.0: expected at most 1e+06 MPa"]),
    ],
)
def test_stack_file_values_beyond_reason_name_the_key(tmp_path, capsys, mu, bulk, words):
    """Trust round two: no Python advice ('sys.set_int_max_str_digits'), no 'did not
    converge at strain 0' for a modulus of 1e308 MPa."""
    path = tmp_path / "STACK.toml"
    path.write_text(_ONE_LAYER.format(mu=mu, bulk=bulk))
    assert main(["laminate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"stretchcap: error: {path}"), err
    assert all(w in err[0] for w in words) and "sys." not in err[0], err[0]
