"""The opt-in free-edge correction of side-view ν_t (stretchcap.pipeline.free_edge) and
``analyze --free-edge-correction``."""

from __future__ import annotations

import dataclasses
import json
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from stretchcap.cli import main
from stretchcap.errors import StretchcapError
from stretchcap.io import read_manifest
from stretchcap.laminate import Stack
from stretchcap.pipeline import AnalysisSettings
from stretchcap.pipeline.free_edge import (
    ALL_DESIGNS,
    FreeEdgePlan,
    apply_free_edge,
    free_edge_plan,
    gauge_per_nominal,
)
from stretchcap.pipeline.results import SampleResult

STACK = Path(__file__).resolve().parents[1] / "examples" / "stack-standard.toml"
COARSE = {"n_width": 8, "n_layer": 4}


@pytest.fixture(scope="module")
def campaign(small_campaign):
    return read_manifest(small_campaign)[0]


def _two_designs(campaign):
    """The campaign with a second design ("other") holding a side-view sample too."""
    side = next(s for s in campaign.samples if s.view == "thickness")
    other = dataclasses.replace(campaign.designs["standard"], name="other")
    return dataclasses.replace(
        campaign,
        designs={**campaign.designs, "other": other},
        samples=[*campaign.samples, dataclasses.replace(side, id="other-1", design="other")],
    )


def test_plan_takes_each_design_its_stack_at_its_thickness(campaign):
    assert free_edge_plan(campaign, None) is None
    plan = free_edge_plan(campaign, {ALL_DESIGNS: STACK})
    assert plan is not None and set(plan.stacks) == {"standard"}
    design = campaign.designs["standard"]
    assert plan.stacks["standard"].dielectric.thickness == design.thickness
    assert plan.sources["standard"] == str(STACK)
    # a design's own entry wins over the one for all
    own = Stack.from_toml(STACK).with_dielectric_thickness(1e-3)
    assert free_edge_plan(campaign, {ALL_DESIGNS: STACK, "standard": own}).stacks[
        "standard"
    ].dielectric.thickness == pytest.approx(design.thickness)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"nosuch": STACK}, "no design 'nosuch' in the manifest"),
        ({"standard": STACK}, "design 'other' measures nu_t but has no stack"),
        ({ALL_DESIGNS: STACK.parent / "missing.toml"}, "missing.toml"),
    ],
)
def test_plan_refuses_what_it_cannot_correct(campaign, spec, message):
    with pytest.raises(StretchcapError, match=message):
        free_edge_plan(_two_designs(campaign), spec)


def test_plan_refuses_without_the_fem_extra(campaign, monkeypatch):
    monkeypatch.setitem(sys.modules, "felupe", None)  # import felupe raises ImportError
    with pytest.raises(StretchcapError, match=r"needs the fem extra .*stretchcap\[fem\]"):
        free_edge_plan(campaign, {ALL_DESIGNS: STACK})


def _frames(strain, nu):
    lateral = np.expm1(-nu * np.log1p(strain))
    return pd.DataFrame({"strain": strain, "nu_hencky": nu, "nu_cauchy": -lateral / strain})


def test_apply_corrects_copies_of_the_side_views_only(campaign):
    """The side view's ν_t moves by the Δν_t the record lists, its Cauchy ν_t follows the
    corrected thickness, the top view and the originals are left as they were."""
    strain = np.array([0.2, 0.3, 0.4, 0.5])
    side = SampleResult("s-1", "standard", "thickness", frames=_frames(strain, 0.6 - 0.03 * strain))
    top = SampleResult("s-2", "standard", "width", frames=_frames(strain, 0.3 + 0.06 * strain))
    stack = Stack.from_toml(STACK).with_dielectric_thickness(campaign.designs["standard"].thickness)
    plan = FreeEdgePlan({"standard": stack}, {"standard": "stack.toml"}, COARSE)
    out, applied = apply_free_edge(plan, campaign, [side, top], AnalysisSettings())
    rec = applied["standard"]
    assert rec["applied"] and rec["stack"] == "stack.toml" and rec["max_nominal_strain"] == 0.5
    # the mesh given is the finest solved, recorded beside what was applied
    assert rec["mesh"] == COARSE and rec["mesh_default"] is False
    assert rec["solve"]["meshes"] == [{"n_width": 2, "n_layer": 1}, {"n_width": 4, "n_layer": 2},
                                      COARSE]  # fmt: skip
    g = gauge_per_nominal(campaign.designs["standard"], AnalysisSettings().transition_factor)
    assert rec["gauge_per_nominal"] == pytest.approx(g) and g > 1
    assert rec["solve"]["strain"][-1] >= g * 0.5  # the solve covers the gauge's strain
    new = out[0].frames
    shift = new["nu_hencky"].to_numpy() - side.frames["nu_hencky"].to_numpy()
    assert shift[3] == pytest.approx(rec["delta_nu_t_at"]["0.5"], rel=1e-12)
    assert list(rec["delta_nu_t_at"]) == ["0.5"]  # the listed strains within the range
    assert np.all(shift < 0)  # the face over-reads ν_t
    lam = (1 + strain) ** -new["nu_hencky"].to_numpy()
    np.testing.assert_allclose(new["nu_cauchy"], (1 - lam) / strain, rtol=1e-12)
    assert out[1] is top and out[0] is not side
    np.testing.assert_array_equal(side.frames["nu_hencky"], 0.6 - 0.03 * strain)
    np.testing.assert_allclose(out[0].arrays["nu_hencky"][1], new["nu_hencky"])


def test_plan_takes_the_mesh_given_or_the_default(campaign):
    assert free_edge_plan(campaign, {ALL_DESIGNS: STACK}).mesh is None  # FREE_EDGE_MESH
    given = {"n_width": 16, "n_layer": 4}
    assert free_edge_plan(campaign, {ALL_DESIGNS: STACK}, given).mesh == given
    with pytest.raises(StretchcapError, match=r"^--free-edge-mesh 16,4: needs --free-edge-corr"):
        free_edge_plan(campaign, None, given)
    with pytest.raises(StretchcapError, match=r"^--free-edge-mesh 16,6: n_layer = 6 must be"):
        free_edge_plan(campaign, {ALL_DESIGNS: STACK}, {"n_width": 16, "n_layer": 6})


def test_analyze_hands_the_mesh_to_the_plan(small_campaign, tmp_path, monkeypatch):
    """``--free-edge-mesh 16,4`` reaches the plan as the finest mesh, with the stacks; no
    option, no mesh (the plan's default)."""
    import stretchcap.pipeline.campaign as pipeline_campaign

    seen = []

    def plan(campaign, spec, mesh=None):
        seen.append((spec, mesh))
        raise StretchcapError("stop here")

    monkeypatch.setattr(pipeline_campaign, "free_edge_plan", plan)
    base = ["analyze", str(small_campaign), "--out", str(tmp_path / "o"),
            "--free-edge-correction", str(STACK)]  # fmt: skip
    assert main([*base, "--free-edge-mesh", "16,4"]) == 2
    assert main(base) == 2
    assert seen == [({ALL_DESIGNS: str(STACK)}, {"n_width": 16, "n_layer": 4}),
                    ({ALL_DESIGNS: str(STACK)}, None)]  # fmt: skip


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("30,8", r"--free-edge-mesh 30,8: n_width = 30 must be a multiple of 4 from 4 to 128"),
        ("32,2", r"--free-edge-mesh 32,2: n_layer = 2 must be a multiple of 4 from 4 to 32"),
        ("256,8", r"--free-edge-mesh 256,8: n_width = 256 must .* to 128 "),
        ("0,8", r"--free-edge-mesh 0,8: n_width = 0 must"),
        ("32", r"--free-edge-mesh '32': expected NW,NL \(two whole numbers"),
        ("32,8,4", r"--free-edge-mesh '32,8,4': expected NW,NL"),
        ("-8,8", r"--free-edge-mesh '-8,8': expected NW,NL"),
        ("32.0,8", r"--free-edge-mesh '32\.0,8': expected NW,NL"),
        ("9" * 5000 + ",8", r"--free-edge-mesh '9{39}…': expected NW,NL"),
        ("fine", r"--free-edge-mesh 'fine': expected NW,NL"),
    ],
)
def test_analyze_refuses_a_bad_mesh_before_writing(small_campaign, tmp_path, capsys, value,
                                                   message):  # fmt: skip
    """A bad --free-edge-mesh is one line naming the option, its value and the cause, exit 2,
    nothing written."""
    out = tmp_path / "o"
    argv = ["analyze", str(small_campaign), "--out", str(out),
            "--free-edge-correction", str(STACK), "--free-edge-mesh", value]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("stretchcap: error: "), err
    assert re.search(message, err[0]), err[0]
    assert not out.exists()


def test_analyze_refuses_a_mesh_without_the_correction(small_campaign, tmp_path, capsys):
    out = tmp_path / "o"
    argv = ["analyze", str(small_campaign), "--out", str(out), "--free-edge-mesh", "16,4"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["stretchcap: error: --free-edge-mesh 16,4: needs --free-edge-correction"]
    assert not out.exists()


def test_apply_without_a_plan_changes_nothing(campaign):
    r = SampleResult("s-1", "standard", "thickness", frames=_frames(np.array([0.5]), 0.6))
    out, applied = apply_free_edge(None, campaign, [r], AnalysisSettings())
    assert out == [r] and applied == {}


def _bad_stacks(tmp_path: Path) -> dict[str, Path]:
    """STACK.toml files that cannot be used: not TOML, and TOML with a bad layer."""
    not_toml = tmp_path / "not-toml.toml"
    not_toml.write_text('[[layer]]\nname = "dielectric"\nthickness_mm = = 0.6\n', encoding="utf-8")
    bad_layer = tmp_path / "bad-layer.toml"
    bad_layer.write_text(
        STACK.read_text(encoding="utf-8").replace("thickness_mm = 0.6", "thickness_mm = -0.6"),
        encoding="utf-8",
    )
    return {"not-toml": not_toml, "bad-layer": bad_layer}


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("nosuch={stack}", r"--free-edge-correction: no design 'nosuch' in the manifest"),
        ("{missing}", r"missing\.toml: cannot read it"),
        ("standard={missing}", r"missing\.toml: cannot read it"),
        ("{not-toml}", r"not-toml\.toml: not valid TOML: .*line 3"),
        ("{bad-layer}", r"bad-layer\.toml: .*thickness"),
        ("=stack.toml", r"--free-edge-correction '=stack\.toml': expected \[DESIGN=\]STACK\.toml"),
        ("standard=", r"expected \[DESIGN=\]STACK\.toml"),
    ],
)
def test_analyze_refuses_a_bad_stack_before_writing(small_campaign, tmp_path, capsys, value,
                                                    message):  # fmt: skip
    """Every bad --free-edge-correction value is one line, ``stretchcap: error:`` naming
    the option or the file (and the line where known), exit 2, nothing written."""
    files = {"stack": STACK, "missing": tmp_path / "missing.toml", **_bad_stacks(tmp_path)}
    out = tmp_path / "o"
    argv = ["analyze", str(small_campaign), "--out", str(out),
            "--free-edge-correction", value.format_map(files)]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("stretchcap: error: "), err
    assert re.search(message, err[0]), err[0]
    assert "Traceback" not in err[0] and not out.exists()


def test_analyze_refuses_a_design_given_twice(small_campaign, tmp_path, capsys):
    argv = ["analyze", str(small_campaign), "--out", str(tmp_path / "o"),
            "--free-edge-correction", f"standard={STACK}",
            "--free-edge-correction", f"standard={STACK}"]  # fmt: skip
    assert main(argv) == 2
    assert "'standard' given twice" in capsys.readouterr().err


@pytest.mark.slow
def test_analyze_applies_and_records_the_correction(small_campaign, tmp_path, capsys):
    """End to end with the default meshes: results.json records the correction and the
    design's ν_t fit lies below the uncorrected one by about Δν_t."""
    plain, corrected = tmp_path / "plain", tmp_path / "corrected"
    assert main(["analyze", str(small_campaign), "--out", str(plain)]) == 0
    argv = ["analyze", str(small_campaign), "--out", str(corrected),
            "--free-edge-correction", str(STACK)]  # fmt: skip
    assert main(argv) == 0, capsys.readouterr().err
    a, b = (json.loads((p / "results.json").read_text())["designs"]["standard"]
            for p in (plain, corrected))  # fmt: skip
    assert "free_edge_correction" not in a
    rec = b["free_edge_correction"]
    assert rec["applied"] and rec["max_mesh_error"] < 0.02
    assert rec["mesh"] == {"n_width": 32, "n_layer": 8} and rec["mesh_default"] is True
    assert len(rec["solve"]["meshes"]) == 3
    nu_a = np.polynomial.polynomial.polyval(1.0, a["poisson"]["nu_t"]["hencky"]["coefficients"])
    nu_b = np.polynomial.polynomial.polyval(1.0, b["poisson"]["nu_t"]["hencky"]["coefficients"])
    assert nu_b - nu_a == pytest.approx(rec["delta_nu_t_at"]["1"], abs=0.005)
    assert b["poisson"]["nu_w"] == a["poisson"]["nu_w"]


def test_plan_reads_every_stack_given(campaign, tmp_path):
    """A stack named for a design that needs none (no side view) is still read: a missing
    or broken file is refused, not ignored."""
    top = next(s for s in campaign.samples if s.view == "width")
    other = dataclasses.replace(campaign.designs["standard"], name="other")
    c = dataclasses.replace(
        campaign,
        designs={**campaign.designs, "other": other},
        samples=[*campaign.samples, dataclasses.replace(top, id="other-1", design="other")],
    )
    plan = free_edge_plan(c, {ALL_DESIGNS: STACK, "other": STACK})
    assert plan is not None and set(plan.stacks) == {"standard"}
    with pytest.raises(StretchcapError, match=r"missing\.toml: cannot read it"):
        free_edge_plan(c, {ALL_DESIGNS: STACK, "other": tmp_path / "missing.toml"})


@pytest.mark.slow
def test_correction_brings_the_fe_labs_nu_t_to_its_mean(tmp_path, monkeypatch):
    """On a small FE campaign (one design, a top and a side view, the lab's section on
    8 × 4 cells) corrected on the lab's own mesh: the side view's ν_t, which reads the free
    face, is brought to the section's mean within the correction's stated (Richardson)
    error, and the empirical model's C(ε_max) moves towards the solve's. ≈ 11 s of CPU.

    truth_poisson gives the solve's ratios against the nominal strain, as the measured ones
    are taken (like with like); the correction adds Δν_t(ε_g) s, s = ln(1 + ε_g)/ln(1 + ε_n)
    (Eq free-edge-corrected), so its stated error there is s times the solve's. What remains
    after the correction is the camera's own error, the uncorrected measurement against the
    free face."""
    pytest.importorskip("felupe", reason="felupe (extra stretchcap[fem]) not installed")
    pytest.importorskip("skfem", reason="scikit-fem (extra stretchcap[fem]) not installed")
    import stretchcap.fem.free_edge as fem_free_edge
    from stretchcap.pipeline import analyze
    from stretchcap.virtual_lab import DESIGNS, simulate_campaign
    from stretchcap.virtual_lab.fe_lab import design_stack

    lab = {"n_width": 8, "n_layer": 4}
    fe = {"mesh": {**lab, "n_air": 4}, "levels": 1, "grid": [0.0, 0.4, 0.8, 1.2, 1.6],
          "cache_dir": tmp_path / "cache", "stack": "paper-rise"}  # fmt: skip
    root = simulate_campaign(tmp_path / "c", designs=["standard"], samples=2, physics="fe",
                             fe=fe, workers=1)  # fmt: skip
    stack = tmp_path / "paper-rise.toml"
    stack.write_text(design_stack("paper-rise", DESIGNS["standard"]).to_toml(), encoding="utf-8")
    plain = analyze(root, workers=1).results["designs"]["standard"]
    monkeypatch.setattr(fem_free_edge, "FREE_EDGE_MESH", lab)  # the lab's mesh, finest
    corrected = analyze(root, workers=1, free_edge={ALL_DESIGNS: stack}).results["designs"][
        "standard"
    ]
    rec = corrected["free_edge_correction"]
    assert rec["applied"] and rec["solve"]["meshes"][-1] == lab
    eps = corrected["truth_strain"]
    eps_g = rec["gauge_per_nominal"] * eps
    s = np.log1p(eps_g) / np.log1p(eps)
    error = s * float(np.interp(eps_g, rec["solve"]["strain"], rec["solve"]["error"]))
    p, c = plain["truth_poisson"]["nu_t"], corrected["truth_poisson"]["nu_t"]
    mean, face = c["fe_mean"], c["fe_edge"]
    assert (mean, face) == (p["fe_mean"], p["fe_edge"])  # the truth is not corrected
    camera = p["measured"] - face  # the camera's own error, left by the correction
    assert abs(p["measured"] - mean) > abs(camera) + error  # uncorrected: the free face
    assert abs(c["measured"] - mean - camera) <= error  # corrected: the mean
    assert abs(corrected["truth_error"]["empirical"]) < abs(plain["truth_error"]["empirical"])
    assert corrected["poisson"]["nu_w"] == plain["poisson"]["nu_w"]
