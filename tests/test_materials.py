"""Tests of stretchcap.materials: strain-energy models, uniaxial response, fits."""

from __future__ import annotations

import json

import numpy as np
import pytest

from _shared import shared_data
from stretchcap.cli import main
from stretchcap.errors import StretchcapError
from stretchcap.io import read_srmd, read_treloar
from stretchcap.materials import (
    MATERIALS,
    MODELS,
    BlatzKo,
    CompressibleNeoHooke,
    Hyperfoam,
    MaterialSpec,
    MooneyRivlin,
    NeoHooke,
    Ogden,
    Yeoh,
    check_stability,
    fit,
    material_from_dict,
    register_material,
    secant_modulus,
    uniaxial,
)

# every registered model, built from its registration's example: a model added is tested
EXAMPLES = [
    material_from_dict({"material": name, **spec.example}) for name, spec in MATERIALS.items()
]


def test_the_examples_are_the_models_of_the_registry():
    assert [type(m) for m in EXAMPLES] == [
        NeoHooke,
        MooneyRivlin,
        Yeoh,
        Ogden,
        CompressibleNeoHooke,
        Hyperfoam,
        BlatzKo,
    ]
    ogden = EXAMPLES[3]
    assert ogden.mu == pytest.approx((0.618e6, 0.00118e6, -0.00981e6))  # MPa in files, Pa here


def test_a_material_is_one_registration_checked_on_its_example():
    spec = MaterialSpec(
        "toy-neo-hookean", NeoHooke, (MATERIALS["neo-hookean"].parameters), example={"mu_mpa": 0.2}
    )
    try:
        register_material(spec)
        toy = material_from_dict({"material": "toy-neo-hookean", "mu_mpa": 0.5})
        assert isinstance(toy, NeoHooke) and toy.mu == pytest.approx(0.5e6)
        with pytest.raises(StretchcapError, match="already registered"):
            register_material(spec)
    finally:
        MATERIALS.pop("toy-neo-hookean", None)
    bad = [
        (MaterialSpec("no-example", NeoHooke, spec.parameters), "give an example"),
        (MaterialSpec("bad-example", NeoHooke, spec.parameters, example={"mu_mpa": "x"}), ""),
        (
            MaterialSpec(
                "wrong-class", BlatzKo, spec.parameters, build=NeoHooke, example={"mu_mpa": 0.1}
            ),
            "built a NeoHooke",
        ),
    ]
    for entry, message in bad:
        with pytest.raises((StretchcapError, ValueError), match=message):
            register_material(entry)
        assert entry.name not in MATERIALS  # a refused entry leaves nothing registered


@pytest.mark.parametrize("material", EXAMPLES, ids=lambda m: m.name)
def test_gradient_is_derivative_of_energy(material):
    rng = np.random.default_rng(1)
    lam = rng.uniform(0.6, 2.5, size=(3, 20))
    g = material.gradient(*lam)
    h = 1e-6
    for i in range(3):
        up, dn = lam.copy(), lam.copy()
        up[i] += h
        dn[i] -= h
        fd = (material.energy(*up) - material.energy(*dn)) / (2 * h)
        # central difference: error O(h^2) ~ 1e-12 relative, rounding ~1e-10 relative
        np.testing.assert_allclose(g[i], fd, rtol=1e-6, atol=1e-6 * material.shear_modulus)


@pytest.mark.parametrize("material", EXAMPLES, ids=lambda m: m.name)
def test_small_strain_young_modulus(material):
    # linear elasticity: E = 2 mu0 (1 + nu0); the secant at 1e-5 strain matches to O(strain)
    expected = 2 * material.shear_modulus * (1 + material.poisson)
    assert secant_modulus(material, 1e-5) == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize("material", EXAMPLES, ids=lambda m: m.name)
def test_uniaxial_lateral_faces_are_stress_free(material):
    r = uniaxial(material, np.linspace(-0.3, 3.0, 12))
    if material.incompressible:
        np.testing.assert_allclose(r.lateral_stretch, r.stretch**-0.5, rtol=1e-14)
    else:
        g = material.gradient(r.stretch, r.lateral_stretch, r.lateral_stretch)
        np.testing.assert_allclose(g[1] / material.shear_modulus, 0, atol=1e-9)
    np.testing.assert_allclose(
        r.true_stress, r.nominal_stress * r.stretch / (r.stretch * r.lateral_stretch**2)
    )


@pytest.mark.parametrize("nu", [0.0, 0.25, 0.47])
def test_hyperfoam_lateral_stretch_is_exact_power(nu):
    # Storåkers (1986): uniaxial lateral stretch lambda^(-nu) exactly
    lam = np.linspace(1.05, 3.0, 9)
    r = uniaxial(Hyperfoam(0.3e6, 2.0, nu), lam - 1)
    np.testing.assert_allclose(r.lateral_stretch, lam**-nu, rtol=1e-12)


def test_blatz_ko_lateral_stretch_quarter_power():
    lam = np.linspace(1.1, 4.0, 7)
    np.testing.assert_allclose(
        uniaxial(BlatzKo(1e5), lam - 1).lateral_stretch, lam**-0.25, rtol=1e-12
    )


def test_uniaxial_preserves_shape():
    assert uniaxial(NeoHooke(1e5), 0.5).nominal_stress.shape == ()
    assert uniaxial(NeoHooke(1e5), np.zeros((2, 3))).nominal_stress.shape == (2, 3)


@pytest.mark.parametrize(
    "make",
    [
        lambda: NeoHooke(-1.0),
        lambda: CompressibleNeoHooke.from_poisson(1e5, 0.5),
        lambda: Hyperfoam(1e5, 2.0, 0.55),
        lambda: Ogden([1e5], [0.0]),
        lambda: Ogden([1e5, 2e5], [2.0]),  # refused, not a numpy shape error
        lambda: Yeoh(0.0),
    ],
)
def test_bad_parameters_raise(make):
    with pytest.raises(StretchcapError):
        make()


def test_term_lists_of_different_lengths_name_the_layer_and_both_keys():
    spec = {"material": "ogden", "mu_mpa": [0.1, 0.2], "alpha": [2.0]}
    with pytest.raises(
        StretchcapError, match=r"layer .skin.*mu_mpa \(2 terms\) and alpha \(1 term\):"
    ):
        material_from_dict(spec, where="S.toml: layer 'skin'")


def test_material_from_dict_field_units():
    m = material_from_dict({"material": "hyperfoam", "mu_mpa": 0.32, "alpha": 2.0, "poisson": 0.25})
    assert m.mu == (0.32e6,) and m.poisson == pytest.approx(0.25)
    with pytest.raises(StretchcapError, match="Poisson.*0.5"):
        material_from_dict({"material": "compressible-neo-hookean", "mu_mpa": 0.1, "poisson": 0.5})
    with pytest.raises(StretchcapError, match="invalid material"):
        material_from_dict({"material": "rubber"})
    with pytest.raises(StretchcapError, match="invalid material"):  # a TOML list, not a name
        material_from_dict({"material": ["neo-hookean"]})


def _treloar_uniaxial():
    data, _ = read_treloar(shared_data("treloar1944", "Treloar.txt"))
    uni = data[data["mode"] == "uniaxial"]
    return uni["stretch"].to_numpy(), uni["stress_pa"].to_numpy()


def _median_relative_error(model, stress):
    nz = stress > 0
    return np.median(np.abs(model[nz] - stress[nz]) / stress[nz])


def test_ogden_1972_parameters_reproduce_treloar():
    # Ogden (1972) doi:10.1098/rspa.1972.0026: mu = 0.618, 0.00118, -0.00981 MPa;
    # alpha = 1.3, 5.0, -2.0 fit Treloar's uniaxial curve at about 3 % median (issue 6: <= 4 %)
    lam, stress = _treloar_uniaxial()
    ogden = Ogden([0.618e6, 0.00118e6, -0.00981e6], [1.3, 5.0, -2.0])
    assert _median_relative_error(uniaxial(ogden, lam - 1).nominal_stress, stress) <= 0.04


@pytest.mark.slow
def test_fitted_three_term_ogden_reproduces_treloar():
    lam, stress = _treloar_uniaxial()
    material, result = fit("ogden3", lam - 1, stress)
    assert result.median_relative_error <= 0.05  # issue 6 acceptance
    assert result.median_relative_error == pytest.approx(
        _median_relative_error(uniaxial(material, lam - 1).nominal_stress, stress)
    )
    assert set(result.stderr) == set(MODELS["ogden3"].names)
    assert result.stable  # Drucker-stable in every mode up to Treloar's largest stretch


@pytest.mark.parametrize(
    ("model", "name"),
    [
        ("yeoh", "Dragon Skin 10 MEDIUM.csv"),
        ("yeoh", "Ecoflex 00-30.csv"),
        pytest.param("ogden2", "Dragon Skin 10 MEDIUM.csv", marks=pytest.mark.slow),  # ~15 s
        ("ogden2", "Ecoflex 00-30.csv"),
    ],
)
def test_fit_srmd_silicones_with_stability_verdict(name, model):
    data, _ = read_srmd(shared_data("srmd", name))
    material, result = fit(model, data["strain"], data["stress_pa"])
    # both models follow these pull-to-failure curves to within 10 % median (our check)
    assert result.median_relative_error < 0.10
    assert isinstance(result.stable, bool)
    # stability is stated over the data's range (issue: fits that say where they hold)
    assert result.stability_checked_to == pytest.approx(1 + data["strain"].max())
    stable, limit = check_stability(material, result.stability_checked_to)
    assert (stable, limit) == (result.stable, result.stability_limit)


def test_fit_with_lateral_strain_identifies_poisson():
    truth = Hyperfoam(0.3e6, 3.0, 0.3)
    eps = np.linspace(0.02, 1.5, 30)
    r = uniaxial(truth, eps)
    rng = np.random.default_rng(7)
    stress = r.nominal_stress * (1 + 0.005 * rng.standard_normal(eps.size))
    lateral = r.lateral_strain + 5e-4 * rng.standard_normal(eps.size)
    _, result = fit("hyperfoam", eps, stress, lateral)
    # 0.5 % stress and 5e-4 lateral noise: parameters within 4 standard errors of the truth
    for name, value in {"mu": 0.3e6, "alpha": 3.0, "poisson": 0.3}.items():
        assert abs(result.parameters[name] - value) < 4 * result.stderr[name]
    assert result.parameters["poisson"] == pytest.approx(0.3, abs=0.01)


def test_fit_refuses_badshared_data():
    eps = np.linspace(0, 1, 10)
    with pytest.raises(StretchcapError, match="too few"):
        fit("ogden3", eps[:5], eps[:5])
    with pytest.raises(StretchcapError, match="'strain' must increase.*row 3"):
        fit("neo-hookean", [0, 0.1, 0.2, 0.15, 0.3], [0, 1, 2, 3, 4])
    with pytest.raises(StretchcapError, match="lateral"):
        fit("hyperfoam", eps, eps)
    with pytest.raises(StretchcapError, match="invalid model"):
        fit("rubber", eps, eps)


def test_cli_fit_material_json(tmp_path, capsys):
    eps = np.linspace(0, 1.0, 21)
    stress = uniaxial(NeoHooke(0.1e6), eps).nominal_stress / 1e6
    path = tmp_path / "data.csv"
    path.write_text(
        "strain,stress_mpa\n" + "\n".join(f"{e},{s}" for e, s in zip(eps, stress, strict=True))
    )
    assert main(["fit-material", str(path), "--model", "neo-hookean", "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "neo-hookean"
    assert out["parameters"]["mu_mpa"] == pytest.approx(0.1, rel=1e-6)
    assert out["stable"] is True and out["median_relative_error"] < 1e-6


def test_cli_fit_material_srmd_and_errors(tmp_path, capsys):
    assert (
        main(
            [
                "fit-material",
                str(shared_data("srmd", "Ecoflex 00-30.csv")),
                "--model",
                "yeoh",
                "--format",
                "json",
            ]
        )
        == 0
    )
    assert "median_relative_error" in json.loads(capsys.readouterr().out)
    bad = tmp_path / "bad.csv"
    bad.write_text("strain,stress_mpa\n0,0\n0.2,0.1\n0.1,0.2\n0.3,0.3\n")
    assert main(["fit-material", str(bad), "--model", "neo-hookean"]) == 2
    assert "strain" in capsys.readouterr().err


def _fit_csv(tmp_path, strain_scale=1.0, stress_scale=1.0, overflow_row=None):
    eps = np.linspace(0, 1.0, 21)
    stress = uniaxial(NeoHooke(0.1e6), eps).nominal_stress / 1e6 * stress_scale
    cells = [f"{e * strain_scale:.17g},{s:.17g}" for e, s in zip(eps, stress, strict=True)]
    if overflow_row is not None:
        cells[overflow_row - 1] = f"{eps[overflow_row - 1]:.17g},9.9E37"
    path = tmp_path / "data.csv"
    path.write_text("strain,stress_mpa\n" + "\n".join(cells) + "\n")
    return path


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"strain_scale": 100.0}, ["more than 30 (3000 %)", "not percent"]),
        ({"stress_scale": 1e300}, ["MPa: more than 1000 MPa", "in Pa or kPa?"]),
        ({"stress_scale": 1e6}, ["MPa: more than 1000 MPa", "in Pa or kPa?"]),  # Pa
    ],
)
def test_cli_fit_material_refuses_data_in_the_wrong_unit(tmp_path, capsys, kwargs, words):
    """Trust round two: strain in percent fitted mu 0.0084 MPa; stress x 1e300 was an
    internal error (a singular matrix)."""
    path = _fit_csv(tmp_path, **kwargs)
    assert main(["fit-material", str(path), "--model", "neo-hookean"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"stretchcap: error: {path}"), err
    assert all(w in err[0] for w in words), err[0]


def test_cli_fit_material_notes_an_overflow_and_a_stress_in_kpa(tmp_path, capsys):
    path = _fit_csv(tmp_path, overflow_row=6)
    assert main(["fit-material", str(path), "--model", "neo-hookean", "--format", "json"]) == 0
    captured = capsys.readouterr()
    assert "1 overflow (9.9E37) reading(s) left out (line 7)" in captured.err
    assert json.loads(captured.out)["parameters"]["mu_mpa"] == pytest.approx(0.1, rel=1e-6)
    path = _fit_csv(tmp_path, stress_scale=1e3)  # kPa in the stress_mpa column: 175 MPa
    assert main(["fit-material", str(path), "--model", "neo-hookean", "--format", "json"]) == 0
    assert "implausible for an elastomer" in capsys.readouterr().err


# --- the one registry: parameters with name, file key, unit and bounds --------------------------


def test_fit_models_take_their_parameters_from_the_material_declarations():
    from stretchcap.materials import MATERIALS

    for name, spec in MODELS.items():
        declared = MATERIALS[spec.material]
        for p in spec.parameters:
            base = declared.parameter(p.name.rsplit("_", 1)[0]) or declared.parameter(p.name)
            assert base is not None, (name, p.name)
            assert (p.bounds, p.unit) == (base.bounds, base.unit)
        assert spec.lower == tuple(p.bounds[0] for p in spec.parameters)


@pytest.mark.parametrize(
    "model, expected",
    [
        ("neo-hookean", {"mu_mpa": 0.1}),
        ("mooney-rivlin", {"c10_mpa": 0.1, "c01_mpa": 0.02}),
        ("yeoh", {"c10_mpa": 0.1, "c20_mpa": 0.02, "c30_mpa": 0.003}),
        ("ogden2", {"mu_1_mpa": 0.1, "mu_2_mpa": 0.02, "alpha_1": 2.0, "alpha_2": -2.0}),
        ("compressible-neo-hookean", {"mu_mpa": 0.1, "poisson": 0.3}),
        ("hyperfoam", {"mu_mpa": 0.1, "alpha": 2.0, "poisson": 0.3}),
        ("blatz-ko", {"mu_mpa": 0.1}),
    ],
)
def test_field_units_reads_keys_and_units_from_the_registry(model, expected):
    from stretchcap.materials import field_units

    si = {
        p.name: v * (1e6 if p.unit == "Pa" else 1.0)
        for p, v in zip(MODELS[model].parameters, expected.values(), strict=True)
    }
    out = field_units(model, si)
    assert list(out) == list(expected)
    assert out == pytest.approx(expected, rel=1e-15)


def test_material_from_dict_reads_every_declared_key():
    from stretchcap.materials import MATERIALS

    values = {"poisson": 0.3, "alpha": 2.0}
    for name, spec in MATERIALS.items():
        for parameters in (spec.parameters, spec.alternative):
            if not parameters:
                continue
            entry = {"material": name}
            for p in parameters:
                v = values.get(p.name, 0.1)
                entry[p.key] = [v] if p.terms else v
            m = material_from_dict(entry)
            assert isinstance(m, spec.cls)
            for p in parameters:
                if p.name in m.parameters:  # compressible neo-Hookean stores bulk, not ν
                    got = np.atleast_1d(m.parameters[p.name])[0]
                    assert got == pytest.approx(p.to_si(values.get(p.name, 0.1)), rel=1e-15)


def test_cli_fit_material_prints_registry_keys(tmp_path, capsys):
    eps = np.linspace(0, 1.0, 21)
    stress = uniaxial(MooneyRivlin(0.08e6, 0.02e6), eps).nominal_stress / 1e6
    path = tmp_path / "data.csv"
    path.write_text(
        "strain,stress_mpa\n" + "\n".join(f"{e},{s}" for e, s in zip(eps, stress, strict=True))
    )
    assert main(["fit-material", str(path), "--model", "mooney-rivlin", "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out["parameters"]) == ["c10_mpa", "c01_mpa"] == list(out["stderr"])
    assert out["parameters"]["c10_mpa"] + out["parameters"]["c01_mpa"] == pytest.approx(
        0.1, rel=1e-6
    )


def _invariants(l1, l2, l3):
    """(I1, I2) of the principal stretches, written out here (not the library's)."""
    return l1**2 + l2**2 + l3**2, (l1 * l2) ** 2 + (l2 * l3) ** 2 + (l3 * l1) ** 2


@pytest.mark.parametrize("lam", [1.05, 1.5, 2.0, 4.44])
def test_equibiaxial_stretch_is_uniaxial_compression_lambda_to_minus_two(lam):
    """Equibiaxial λ (λ, λ, λ⁻²) and uniaxial λ_c (λ_c, λ_c^−½, λ_c^−½) are one
    deformation: the compression whose invariants equal the equibiaxial ones, found by a
    root search on I1 alone, is λ⁻² (to 1e-12), and I2 agrees there too."""
    from scipy.optimize import brentq

    from stretchcap.materials.loading import (
        compression_as_equibiaxial,
        equibiaxial_as_compression,
    )

    i1, i2 = _invariants(lam, lam, lam**-2)
    root = brentq(lambda m: _invariants(m, m**-0.5, m**-0.5)[0] - i1, 1e-3, 1 - 1e-12, xtol=1e-15)
    assert equibiaxial_as_compression(lam) == pytest.approx(root, rel=1e-12)
    assert _invariants(root, root**-0.5, root**-0.5)[1] == pytest.approx(i2, rel=1e-10)
    assert compression_as_equibiaxial(equibiaxial_as_compression(lam)) == pytest.approx(lam)


def test_stability_checks_uniaxial_compression_to_the_equibiaxial_counterpart(monkeypatch):
    """stability_by_mode checks uniaxial compression from 1 down to λ⁻² of the equibiaxial
    range (2 → 0.25), not λ^−½ (0.707)."""
    from stretchcap.materials import loading

    seen, real = [], loading.loading_mode

    def spy(material, mode, lam):
        seen.append((mode, float(np.min(lam)), float(np.max(lam))))
        return real(material, mode, lam)

    monkeypatch.setattr(loading, "loading_mode", spy)
    limits = loading.stability_by_mode(NeoHooke(mu=0.3e6), 2.0, n=50)
    assert ("uniaxial", 0.25, 1.0) in seen
    assert limits["uniaxial-compression"] == 2.0  # neo-Hookean: stable throughout
