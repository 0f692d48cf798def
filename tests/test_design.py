"""stretchcap.design and ``stretchcap design`` (issue 17).

Expected numbers come from the paper (the standard geometry 100 × 10 × 0.6 mm at C0 ≈ 50 pF,
C0 24-30 pF of its half-size designs, GF > 1, double thickness the least sensitive), from
the virtual lab's campaign truth (an independent forward model of the sensor), and from a
brute-force dominance check; tolerances are stated at each assertion.
"""

import json
import tomllib

import numpy as np
import pandas as pd
import pytest

from stretchcap import design as d
from stretchcap import laminate
from stretchcap.cli import main
from stretchcap.virtual_lab import DESIGNS, campaign_eps_r, paper_ratios, simulate_campaign

MM, PF = 1e-3, 1e-12


def _by_thickness(t, te):
    """The virtual lab's true ratios of the paper's design of that thickness."""
    name = {0.36e-3: "half-thickness", 1.1e-3: "double-thickness"}.get(round(t, 6), "standard")
    return paper_ratios(name)


def test_standard_sensor_is_the_smallest_design_that_reaches_50_pf():
    # Stated reason: the joint fixes the width at 10 mm, the film applicator makes 0.6 mm,
    # and the readout wants C0 >= 50 pF (the paper's standard sensor). The shortest length
    # that reaches it has the smallest area, so it is non-dominated: the paper's 100 mm.
    req = d.Requirements(
        c0_range=(49.9 * PF, 80 * PF),
        length_range=(20 * MM, 120 * MM),
        width_range=(10 * MM, 10 * MM),
        thicknesses=(0.6 * MM,),
    )
    front = d.design(req).candidates
    first = front[0]
    assert (first.length, first.width, first.thickness) == pytest.approx((0.1, 0.01, 0.6e-3))
    assert first.c0 == pytest.approx(50 * PF, rel=1e-9)  # ε_r is chosen so (standard_eps_r)
    assert all(c.violations == () for c in front)


def test_paper_designs_land_where_their_c0_and_gauge_factor_put_them():
    req = d.Requirements(c0_range=(0, 1), eps_r=campaign_eps_r(), fringe=False)
    got = {
        name: d.predict_candidate(req, x.length, x.width, x.thickness, ratios=paper_ratios(name))
        for name, x in DESIGNS.items()
    }
    assert got["standard"].c0 == pytest.approx(50 * PF, rel=1e-9)
    for name in ("half-length", "half-width", "double-thickness"):
        assert 24 * PF <= got[name].c0 <= 30 * PF  # the paper: "almost identical C0 (24-30 pF)"
    assert all(c.gauge_factor > 1 for c in got.values())  # the paper: GF > 1 for every design
    measured = ("standard", "half-length", "half-width", "double-thickness")
    # the paper: double thickness "has a slightly lower capacitance increase per unit strain"
    assert min(measured, key=lambda n: got[n].gauge_factor) == "double-thickness"


def test_prediction_matches_the_virtual_campaign_of_the_design(tmp_path):
    name = "quarter-length-half-width"  # prediction-only in the paper (Figure 3a)
    out = simulate_campaign(tmp_path / "c", designs=[name], workers=1)
    ratios = []
    for f in sorted((out / "truth").glob(f"{name}-*.csv")):
        t = pd.read_csv(f)
        t = t[(t["kind"] == "lcr") & np.isfinite(t["nominal_strain"])].sort_values("nominal_strain")
        c = np.interp([0.0, 1.5], t["nominal_strain"], t["capacitance_pf"])
        ratios.append(c[1] / c[0])
    x = DESIGNS[name]
    req = d.Requirements(c0_range=(0, 1), eps_r=campaign_eps_r(), fringe=False)
    cand = d.predict_candidate(req, x.length, x.width, x.thickness, ratios=paper_ratios(name))
    # the demo's tolerance: 2 % at 150 %
    assert cand.capacitance[-1] / cand.c0 == pytest.approx(np.mean(ratios), rel=0.02)


def test_laminate_ratios_are_solved_once_per_thickness_pair(monkeypatch):
    calls = []
    real = laminate.solve
    monkeypatch.setattr(laminate, "solve", lambda s, e: calls.append(1) or real(s, e))
    req = d.Requirements(
        c0_range=(40 * PF, 60 * PF), thicknesses=(0.6 * MM, 1.1 * MM),
        electrode_thicknesses=(0.1 * MM, 0.2 * MM),
    )  # fmt: skip
    result = d.design(req, laminate.standard_stack())
    assert len(calls) == 4
    assert result.n_geometries == 101 * 49 * 4


def test_thicker_dielectric_trades_sensitivity_for_linearity():
    req = d.Requirements(c0_range=(0, 1))
    trade = d.tradeoff(req, laminate.standard_stack())
    gf = [v[0] for _, v in sorted(trade.items())]  # thin → thick dielectric, 0.2 mm electrodes
    lin = [v[1] for _, v in sorted(trade.items())]
    assert gf[0] > gf[1] > gf[2] > 1 and lin[0] > lin[1] > lin[2]


def test_front_is_non_dominated_and_complete():
    req = d.Requirements(c0_range=(30 * PF, 60 * PF), length_step=5 * MM, width_step=1 * MM)
    res = d.design(req, _by_thickness)
    obj = np.array([[c.active_area, -c.sensitivity, c.strain_error_linear] for c in res.candidates])
    for i, row in enumerate(obj):  # brute force: no front member dominates another
        others = np.delete(obj, i, axis=0)
        assert not np.any(np.all(others <= row, axis=1) & np.any(others < row, axis=1))
    rng = np.random.default_rng(0)
    pts = rng.random((300, 3))
    mask = d.pareto_mask(pts)
    brute = [not np.any(np.all(pts <= p, 1) & np.any(pts < p, 1)) for p in pts]
    assert mask.tolist() == brute


def test_infeasible_requirements_name_the_nearest_and_what_they_break():
    req = d.Requirements(c0_range=(400 * PF, 500 * PF), max_linearity_error=1e-4)
    with pytest.raises(d.InfeasibleDesign) as info:
        d.design(req)
    assert len(info.value.nearest) == 5
    assert all(c.violations for c in info.value.nearest)
    assert "C0" in str(info.value) and "linearity error" in str(info.value)


def test_cli_json_front_and_written_design(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["design", "--c0-pf", "40:60", "--max-strain", "1.5", "--length-mm", "20:120",
                 "--width-mm", "3:15", "--thickness-mm", "0.36,0.6,1.1", "--format", "json",
                 "--pick", "2", "--out", str(out)])  # fmt: skip
    assert code == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["requirements"]["c0_pf"] == [40.0, 60.0]
    cand = obj["candidates"][1]
    for key in ("length_mm", "width_mm", "thickness_mm", "electrode_thickness_mm", "c0_pf",
                "gauge_factor", "strain_error_linear"):  # fmt: skip
        assert key in cand
    block = tomllib.loads((out / "design.toml").read_text())["designs"]["designed"]
    from stretchcap.io.manifest import _DESIGN  # the keys read_manifest accepts

    assert set(block) == set(_DESIGN) - {"prediction_file"}  # the prediction inline
    assert block["length_mm"] == pytest.approx(cand["length_mm"])
    stack = laminate.Stack.from_toml(out / "STACK.toml")
    assert stack.dielectric.thickness == pytest.approx(cand["thickness_mm"] * MM)
    ref = laminate.solve(laminate.standard_stack(cand["thickness_mm"] * MM), [1.5])
    assert laminate.solve(stack, [1.5]).nu_w == pytest.approx(ref.nu_w, abs=1e-9)


def test_cli_stack_keeps_its_electrical_values_when_restacked(tmp_path, capsys):
    """Issue 24: ``design --stack`` writes the candidate's thicknesses into STACK.toml and
    keeps each layer's material and electrical values (they were dropped)."""
    from pathlib import Path

    example = (Path(__file__).parents[1] / "examples" / "stack-standard.toml").read_text()
    lines = example.replace(
        'name = "bottom electrode"', 'name = "bottom electrode"\nsheet_resistance_ohm_sq = 250.0'
    )
    lines = lines.replace("dielectric = true", "dielectric = true\neps_r = 2.9\ntan_delta = 0.01")
    given = tmp_path / "stack.toml"
    given.write_text(lines)  # fmt: skip
    out = tmp_path / "out"
    assert main(["design", "--c0-pf", "20:60", "--length-mm", "60:120", "--width-mm", "5:10",
                 "--thickness-mm", "1.1", "--electrode-thickness-mm", "0.3", "--stack", str(given),
                 "--limit", "1", "--format", "json", "--out", str(out)]) == 0  # fmt: skip
    capsys.readouterr()
    before, after = laminate.Stack.from_toml(given), laminate.Stack.from_toml(out / "STACK.toml")
    assert [la.thickness for la in after.layers] == pytest.approx([0.3 * MM, 1.1 * MM, 0.3 * MM])
    for a, b in zip(before.layers, after.layers, strict=True):
        assert (b.name, b.material, b.dielectric) == (a.name, a.material, a.dielectric)
        assert (b.sheet_resistance, b.eps_r, b.tan_delta) == (a.sheet_resistance, a.eps_r,
                                                               a.tan_delta)  # fmt: skip
    assert after.layers[0].sheet_resistance == 250.0 and after.dielectric.eps_r == 2.9
    assert after.dielectric.tan_delta == 0.01 and after.layers[2].sheet_resistance is None


def test_cli_infeasible_exits_2_with_the_reason(capsys):
    assert main(["design", "--c0-pf", "400:600", "--format", "json"]) == 2
    captured = capsys.readouterr()
    assert json.loads(captured.out)["feasible"] is False
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("stretchcap: error: no design")
    assert "outside 400:600 pF" in err[0]


def test_cli_bad_range_is_one_line(capsys):
    assert main(["design", "--c0-pf", "60:40"]) == 2
    assert "--c0-pf '60:40'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args, words",
    [
        (["--length-mm", "1e300:1e301"], ["--length-mm 1e300:1e301", "(0, 10000] mm"]),
        (["--width-mm", "0:5"], ["--width-mm 0:5", "(0, 10000] mm"]),
        (["--c0-pf", "40:1e308"], ["--c0-pf 40:1e308", "[0, 1e+09] pF"]),
        (["--thickness-mm", "0.5,,1"], ["--thickness-mm 0.5,,1", "entry 2 of 3 is empty"]),
        (["--thickness-mm", "-1"], ["entry 1 -1 mm", "(0, 10000] mm"]),
        (["--electrode-thickness-mm", "nan"], ["--electrode-thickness-mm nan", "entry 1 nan"]),
        (
            ["--length-mm", "1:10000", "--width-mm", "0.001:10000"],
            ["length 1:10000 mm, width 0.001:10000 mm", "geometries (limit 100000)"],
        ),
    ],
)
def test_cli_ranges_and_lists_are_bounded_in_the_units_written(capsys, args, words):
    """Trust round two: every range in (0, its option limit], no empty list entry dropped, no
    grid beyond MAX_DESIGN_GEOMETRIES searched (a hang), values shown as written (mm, pF)."""
    base = ["design", "--c0-pf", "40:60"]
    assert main([*base, *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("stretchcap: error: ")
    assert all(w in err[0] for w in words), err[0]
    assert "0.001," not in err[0] and "(-" not in err[0]  # no tuples of metres


def test_requirements_thickness_refusal_is_in_mm():
    with pytest.raises(d.StretchcapError, match=r"got -1 mm"):
        d.Requirements((40e-12, 60e-12), thicknesses=(-1e-3,))


def test_tradeoff_figure_draws_one_line_per_electrode_thickness():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from stretchcap.report.design_figure import plot_tradeoff

    req = d.Requirements(c0_range=(0, 1), electrode_thicknesses=(0.1 * MM, 0.2 * MM))
    fig = plot_tradeoff(d.tradeoff(req, laminate.standard_stack()), req.strain_for_sensitivity)
    assert len(fig.axes[0].lines) == 2
    plt.close(fig)


def test_front_is_strict_on_equal_area_ties():
    """The CLI's example (40–60 pF, 1.5 strain, 20–120 × 3–15 mm, three thicknesses): 82
    candidates (84 before ties were equal: 2 were dominated by a candidate of the same area,
    (L + 2 L_t) w, to float rounding, with more ΔC/ε). Brute force on the candidates: none
    is dominated, exactly or with areas equal to 1e-9."""
    req = d.Requirements(
        c0_range=(40 * PF, 60 * PF), max_strain=1.5, length_range=(20 * MM, 120 * MM),
        width_range=(3 * MM, 15 * MM), thicknesses=(0.36 * MM, 0.6 * MM, 1.1 * MM),
    )  # fmt: skip
    res = d.design(req)
    obj = np.array([[c.active_area, -c.sensitivity, c.strain_error_linear] for c in res.candidates])
    tied = obj.copy()
    tied[:, 0] = np.round(obj[:, 0] / obj[:, 0].max(), 9)
    for pts in (obj, tied):
        for i, row in enumerate(pts):
            others = np.delete(pts, i, axis=0)
            assert not np.any(np.all(others <= row, axis=1) & np.any(others < row, axis=1)), i
    assert len(res.candidates) == 82


def test_pareto_mask_ties_and_flat_front_note():
    a = 360e-6
    pts = np.array([[a * (1 + 2e-16), -2.0, 1.0], [a, -1.0, 1.0], [a, -1.0, 1.0], [1e-3, -3, 0]])
    assert d.pareto_mask(pts).tolist() == [True, False, False, True]
    assert d.pareto_mask(pts, rtol=0).tolist() == [True, True, True, True]
    dup = np.array([[1.0, 2.0], [1.0, 2.0]])
    assert d.pareto_mask(dup).tolist() == [True, True]  # exact duplicates are kept
    flat = np.array([[100.0, 2.0, 0.010], [100.5, 2.01, 0.0100]])
    note = d.front_span_note(flat, ("area", "ΔC/ε", "error"))
    assert note is not None and "less than 1 % in every objective" in note
    assert d.front_span_note(np.array([[100.0, 2.0, 0.01], [102.0, 2.0, 0.01]]), "abc") is None
