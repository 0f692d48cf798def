"""Benchmark of the laminate model and its finite-element validation.

Prints: the time of a 31-point laminate curve (0-150 %) against a baseline measured in the
same run (scipy.optimize.minimize of the stack energy point by point), and, when FElupe is
installed, the FE times as ratios to the laminate's: a 3D strip (L/w = 10 and 2) with its
centre-line agreement, and ``free_edge_difference`` at its default (converged) mesh for the
standard (10 mm) and half-width (5 mm) designs.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import minimize

from _harness import optional, record
from stretchcap.laminate import solve, standard_stack


def _timed(fun, repeat: int = 1):
    t = time.perf_counter()
    for _ in range(repeat):
        out = fun()
    return out, (time.perf_counter() - t) / repeat


def _baseline(stack, strain):
    """Point-by-point energy minimisation with scipy (the obvious way)."""
    out = []
    for e in strain:
        ll = 1 + e

        def energy(x, ll=ll):
            lw, lts = x[0], x[1:]
            return sum(
                layer.thickness * layer.material.energy(ll, lw, lt) / stack.thickness / 1e5
                for layer, lt in zip(stack.layers, lts, strict=True)
            )

        x0 = np.full(1 + len(stack.layers), ll**-0.3)
        out.append(minimize(energy, x0, method="BFGS", options={"gtol": 1e-10}).x[0])
    return np.array(out)


def _curve():
    """The laminate curve against the point-by-point baseline; returns (stack, its time)."""
    stack = standard_stack()
    strain = np.linspace(0, 1.5, 31)
    result, t_lam = _timed(lambda: solve(stack, strain), repeat=20)
    lw_base, t_base = _timed(lambda: _baseline(stack, strain))
    print(
        f"laminate 31-point curve: {t_lam * 1e3:.2f} ms; baseline scipy minimize per point "
        f"{t_base * 1e3:.1f} ms; speed-up x{t_base / t_lam:.0f}; "
        f"max |dλ_w| {np.max(np.abs(lw_base - result.stretch_width)):.1e}"
    )
    record("laminate: 31-point curve / scipy minimize", t_lam / t_base)
    return stack, t_lam


def quick() -> None:
    """The laminate curve; the FE part only says whether it could run."""
    _curve()
    if optional("felupe", "laminate: FE validation") is not None:
        print("   FE validation: not part of --quick")


def main() -> None:
    stack, t_lam = _curve()
    if optional("felupe", "laminate: FE validation") is None:
        return
    from stretchcap.fem import fem_strip, free_edge_difference

    steps = [0.5, 1.0, 1.5]
    for label, length, width, mesh in [
        ("standard 100x10 mm, 3D strip", 100e-3, 10e-3, {"n_width": 8, "n_layer": 2}),
        ("short 20x10 mm (L/w = 2), 3D strip", 20e-3, 10e-3, {"n_width": 8, "n_layer": 2}),
    ]:
        fe, t_fe = _timed(
            lambda length=length, width=width, mesh=mesh: fem_strip(
                stack, length, width, steps, **mesh
            )
        )
        lam = solve(stack, fe.local_strain)
        print(
            f"{label}: FE {t_fe:.2f} s ({fe.n_cells} cells) = x{t_fe / t_lam:.0f} the laminate "
            f"curve; mid-length strain {fe.local_strain[-1]:.4f} at 1.5 applied; centre vs "
            f"laminate at 150 %: dν_w {fe.nu_w_centre[-1] - lam.nu_w[-1]:+.1e}, "
            f"dν_t {fe.nu_t_centre[-1] - lam.nu_t[-1]:+.1e}"
        )
    for label, width in [("standard 10 mm", 10e-3), ("half-width 5 mm", 5e-3)]:
        diff, t_fe = _timed(lambda width=width: free_edge_difference(stack, None, width, steps))
        print(
            f"free edge, {label} (long strip, default mesh): {t_fe:.2f} s = "
            f"x{t_fe / t_lam:.0f} the laminate curve; ν_t avg − face "
            + " ".join(f"{v:+.4f}" for v in diff["nu_t"])
            + "; ν_w avg − top "
            + " ".join(f"{v:+.4f}" for v in diff["nu_w"])
            + " at 50/100/150 %"
        )


if __name__ == "__main__":
    main()
