"""The tables of docs/physical-truth.md, regenerated from the solved sensor.

Run: ``python docs/physical_truth_tables.py [convergence] [rc] [fringe] [edge] [claims]
[free-edge]`` (every table when none is named; the extra ``fem`` is needed). Each prints a
Markdown table; the solves use :data:`stretchcap.paper.SOLVE_MESH` (three meshes,
Richardson's estimate) unless the table says otherwise. On a 2-core machine: convergence
≈ 40 s, rc ≈ 15 s, fringe ≈ 40 s, edge ≈ 30 s, claims ≈ 30 s; free-edge ≈ 75 s of CPU.
"""

from __future__ import annotations

import sys

import numpy as np

from stretchcap import paper
from stretchcap.fem import Segment, cp_d, fem_strip, lumped_cs, richardson, solve_sensor
from stretchcap.geometry import palmer_fringe_factor
from stretchcap.virtual_lab import DESIGNS, campaign_eps_r
from stretchcap.virtual_lab.fe_lab import design_stack

STRAINS = np.round(np.arange(0.0, 1.5 + 1e-9, 0.25), 10)


def _design(name: str, stack: str = "paper-rise"):
    return design_stack(stack, DESIGNS[name]), DESIGNS[name].geometry(campaign_eps_r())


def _solve(name: str, strain, stack: str = "paper-rise", chain: bool = True, **kw):
    st, g = _design(name, stack)
    extra = (
        {"transition_length": g.transition_length, "tab_length": g.tab_length}
        if chain
        else {"transition_length": 0.0, "tab_length": 0.0}
    )
    return solve_sensor(st, g.width, g.length, strain, eps_r=campaign_eps_r(), **extra, **kw)


def convergence() -> None:
    """The section mechanics on four meshes: is the solve's coarsest in the asymptotic range?"""
    st, g = _design("standard")
    eps = [0.5, 1.0, 1.5]
    meshes = [(4, 1), (8, 2), (16, 4), (32, 8)]
    runs = [fem_strip(st, None, g.width, eps, n_width=w, n_layer=n, max_step=0.25)
            for w, n in meshes]  # fmt: skip
    print("| quantity | ε | " + " | ".join(f"{w}×{n}" for w, n in meshes)
          + " | p (4×1…16×4) | p (8×2…32×8) | extrapolated (8×2…32×8) |")  # fmt: skip
    print("|---" * (len(meshes) + 5) + "|")
    for label, attr in (("ν_w mean", "nu_w"), ("ν_t mean", "nu_t"),
                        ("ν_w edge", "nu_w_edge"), ("ν_t edge (face)", "nu_t_face")):  # fmt: skip
        values = [getattr(r, attr) for r in runs]
        _, _, p_coarse = richardson(*values[:3])
        ext, _, p_fine = richardson(*values[1:])
        for k, e in enumerate(eps):
            cells = " | ".join(f"{v[k]:.4f}" for v in values)
            print(f"| {label} | {e:g} | {cells} | {p_coarse[k]:.2f} | {p_fine[k]:.2f} | "
                  f"{ext[k]:.4f} |")  # fmt: skip


def rc() -> None:
    """The lumped correction C_s = C_p (1 + D²) against the solved line's own C."""
    print("Uniform line (fem.line, one segment, tan δ = 0): the lumped correction's error\n")
    print("| D | C_s/C − 1 | −D²/5 | ratio |")
    print("|---|---|---|---|")
    c, length = 1e-9, 0.1  # the law is scale-free: D alone sets the error
    for r_total in (2e4, 6e4, 1e5, 2e5, 3e5, 5e5, 1e6, 2e6):
        seg = Segment(length, c / length, r_total / length, 0.0)
        cp, d = cp_d([seg], paper.LCR_FREQUENCY)
        err = lumped_cs(cp, d) / c - 1
        print(f"| {d:.3f} | {100 * err:+.2f} % | {-100 * d**2 / 5:+.2f} % | "
              f"{err / (-(d**2) / 5):.3f} |")  # fmt: skip
    s = _solve("standard", [0.0, 0.75, 1.5])
    true_c = s.line_capacitance()
    print(
        "\nThe standard design's solved line (tabs, transitions, gauge; R(ε) as Eq "
        "sensor-resistance; tan δ = 0), at gauge strains 0, 75 and 150 %:\n"
    )
    print("| R□ per electrode [Ω/□] | f [Hz] | ε | D | C_s/C − 1 | −D²/5 | ratio |")
    print("|---|---|---|---|---|---|---|")
    cases = [(r, paper.LCR_FREQUENCY) for r in (110.0, 330.0, 1100.0, 3300.0, 11000.0)]
    cases += [(paper.ELECTRODE_SHEET_RESISTANCE, f) for f in (4e3, 2e4, 1e5)]
    for r_sq, f in cases:
        cp, d = s.meter(frequency=f, sheet_resistance=r_sq, tan_delta=0.0)
        for k, e in enumerate(s.strain):
            err = lumped_cs(cp[k], d[k]) / true_c[k] - 1
            law = -(d[k] ** 2) / 5
            print(f"| {r_sq:g} | {f:g} | {e:g} | {d[k]:.3f} | {100 * err:+.2f} % | "
                  f"{100 * law:+.2f} % | {err / law:.2f} |")  # fmt: skip


def fringe() -> None:
    """The fringe factor against strain, at rest (w/t) and on the deformed section."""
    print("| design | w/t at rest → 150 % | " + " | ".join(f"{e:g}" for e in STRAINS)
          + " | Palmer's width term, rest → 150 % |")  # fmt: skip
    print("|---" * (len(STRAINS) + 3) + "|")
    for name in ("standard", "half-width", "double-thickness", "half-thickness"):
        s = _solve(name, STRAINS, chain=False)
        g = DESIGNS[name].geometry(campaign_eps_r())
        cells = " | ".join(f"{f:.4f} ± {e:.4f}" for f, e in
                           zip(s.fringe_factor_strained, s.error["fringe_factor_strained"],
                               strict=True))  # fmt: skip
        lam = 1 + s.strain[-1]
        aspect = [g.width / g.thickness,
                  g.width / g.thickness * lam ** (s.nu_t_mean[-1] - s.nu_w_mean[-1])]  # fmt: skip
        palmer = [palmer_fringe_factor(1e6, a * g.thickness, g.thickness) for a in aspect]
        print(
            f"| {name} | {aspect[0]:.1f} → {aspect[1]:.1f} | {cells} | "
            f"{palmer[0]:.3f} → {palmer[1]:.3f} |"
        )


def edge() -> None:
    """Free-edge against mean ν, and Eq 5 fed each, against the solved gauge's C/C0."""
    for stack in ("paper-rise", "laminate-standard"):
        s = _solve("standard", STRAINS, stack=stack, chain=False)
        print(f"\nStack {stack}, the standard design's gauge alone (no transitions, no tabs):\n")
        print("| ε | ν_w mean | ν_w edge | ν_t mean | ν_t edge (± mech. err) | (C/C0)_FE | "
              "Eq 5, mean ν | Eq 5, edge ν | Eq 5, mean ν_w + edge ν_t |")  # fmt: skip
        print("|---" * 9 + "|")
        lam = 1 + s.strain
        for k in range(1, len(s.strain)):
            w, t = s.nu_w_mean[k], s.nu_t_mean[k]
            we, te = s.nu_w_edge[k], s.nu_t_edge[k]
            fe = s.c_over_c0[k]

            def rel(x: float, fe: float = fe) -> str:
                return f"{100 * (x / fe - 1):+.1f} %"

            print(f"| {s.strain[k]:g} | {w:.3f} | {we:.3f} | {t:.3f} | {te:.3f} ± "
                  f"{s.error['nu_t_edge'][k]:.3f} | {fe:.3f} | "
                  f"{rel(lam[k] ** (1 - w + t))} | {rel(lam[k] ** (1 - we + te))} | "
                  f"{rel(lam[k] ** (1 - w + te))} |")  # fmt: skip


def claims_on_the_solved_sensor(stack: str = "paper-rise") -> dict[str, dict[str, float]]:
    """The paper-claims ledger's numbers on the solved sensor (docs/paper-claims.md,
    "solved sensor" column): the standard design's gauge alone, its C/C0 as the measured
    capacitance and ν fitted linearly (Hencky, 5 % to 150 %, as ``analyze`` fits) to the
    solve's free-edge ratios (what a camera measures: ``edge``) or section means (``mean``);
    the constant-ν models take ν at 5 %, as the paper. Fractions."""
    from stretchcap.capacitance import predict, strain_from_capacitance
    from stretchcap.capacitance.comparison import paper_model_set
    from stretchcap.poisson import PoissonCurve

    eps = np.round(np.arange(0.0, 1.5 + 1e-9, 0.05), 10)
    s = _solve("standard", eps, stack=stack, chain=False)
    top = float(eps[-1])
    c_fe = float(s.c_over_c0[-1])
    c_fe_30 = float(np.interp(0.3, eps, s.c_over_c0))
    out = {}
    for kind in ("edge", "mean"):
        w = PoissonCurve.fit(eps[1:], getattr(s, f"nu_w_{kind}")[1:], degree=1)
        t = PoissonCurve.fit(eps[1:], getattr(s, f"nu_t_{kind}")[1:], degree=1)
        m = paper_model_set(w, t, incompressible_sum=paper.INCOMPRESSIBLE_SUM)

        def c_err(model: str, e: float = top, ref: float = c_fe, m=m) -> float:
            return float(predict(e, model, c0=1.0, **m[model])) / ref - 1

        def strain_err(model: str, m=m) -> float:
            return float(strain_from_capacitance(c_fe, model, c0=1.0, **m[model])) / top - 1

        ends = np.asarray(w(np.array([0.0, top]))) + np.asarray(t(np.array([0.0, top])))
        out[kind] = {
            "c_over_c0_fe": c_fe,
            "isotropic_capacitance": c_err("isotropic"),
            "isotropic_strain": strain_err("isotropic"),
            "incompressible_strain": strain_err("hyperelastic-incompressible"),
            "nu_w_at_5": float(m["hyperelastic-incompressible"]["nu_w"]),
            "linear_elastic_capacitance": c_err("linear-elastic"),
            "empirical_capacitance": c_err("empirical"),
            "linear_elastic_30": c_err("linear-elastic", 0.3, c_fe_30),
            "isotropic_30": c_err("isotropic", 0.3, c_fe_30),
            "sum_at_0": float(ends[0]),
            "sum_at_150": float(ends[1]),
        }
    return out


def claims() -> None:
    """Print :func:`claims_on_the_solved_sensor` (edge ν, then mean ν)."""
    values = claims_on_the_solved_sensor()
    print("| quantity | edge ν (camera) | section-mean ν |")
    print("|---|---|---|")
    for key in values["edge"]:
        print(f"| {key} | {values['edge'][key]:+.4f} | {values['mean'][key]:+.4f} |")


def free_edge() -> None:
    """The correction of ``analyze --free-edge-correction`` (:func:`stretchcap.fem.
    free_edge_nu_t`, default meshes) per design section; beside it the same solve with the
    FE lab's mechanics mesh (16 × 4) as finest, whose free face the lab's side frames draw,
    and for the standard section a triple one level finer (16 × 4 … 64 × 16)."""
    from stretchcap.fem import free_edge_nu_t

    eps = [0.5, 1.0, 1.5]
    print("| design | w × t [mm] | finest mesh | " + " | ".join(f"Δν_t({e:g})" for e in eps)
          + " | extrapolated Δν_t(1.5) | observed p (1.5) |")  # fmt: skip
    print("|---" * (len(eps) + 5) + "|")
    meshes = [(32, 8), (16, 4)]
    for name in ("standard", "half-width", "double-thickness", "half-thickness"):
        st, g = _design(name)
        for w, n in meshes + ([(64, 16)] if name == "standard" else []):
            c = free_edge_nu_t(st, g.width, 1.5, mesh={"n_width": w, "n_layer": n})
            k = [int(np.flatnonzero(np.isclose(c.strain, e))[0]) for e in eps]
            cells = " | ".join(f"{c.difference[j]:+.4f} ± {c.error[j]:.4f}" for j in k)
            print(f"| {name} | {g.width * 1e3:g} × {g.thickness * 1e3:g} | {w}×{n} | {cells} | "
                  f"{c.extrapolated[k[-1]]:+.4f} | {c.order[k[-1]]:.2f} |")  # fmt: skip


TABLES = {"convergence": convergence, "rc": rc, "fringe": fringe, "edge": edge, "claims": claims,
          "free-edge": free_edge}  # fmt: skip

if __name__ == "__main__":
    for name in sys.argv[1:] or list(TABLES):
        print(f"\n## {name}\n")
        TABLES[name]()
