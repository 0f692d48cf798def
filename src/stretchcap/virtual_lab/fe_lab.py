r"""The physical lab (``stretchcap simulate --physics fe``): a campaign from the solved sensor.

The lumped lab (:mod:`~stretchcap.virtual_lab.physics`) draws the true ratios from the
paper's trends and the capacitance from parallel plates; here each design is solved once
by finite elements (:func:`stretchcap.fem.solve_sensor`: FElupe section, scikit-fem field,
RC line) over a grid of gauge strains, and every sample of the design reads from that
solution:

- **capacitance** of the active area: the solve's C(ε) (gauge and transitions, fringe field
  included) times the sample's tolerances as a parallel plate scales it,
  :math:`s = (w/w_n)(t_n/t)(L_0/L_{0,n})`;
- **the meter** shows the solved line's Cp(ε) (tabs included) times s and
  :math:`D = \tan\delta + (D_{FE} - \tan\delta)\, s\, R_\square/R_{\square,n}` (the line's
  loss beyond the dielectric's grows with its RC), with the lumped lab's meter noise;
- **the ratios** are the solve's, with *no sample-to-sample scatter* (the lumped lab draws
  ν offsets of 0.01 per sample; the FE lab's samples differ in size, clocks, light and
  sheet resistance only);
- **frames** come from the deformed outline of the section (:mod:`.fe_render`): the top
  view sees the outline's widest point (the free edge), the side view the dielectric's
  thickness at the free face, so the lab measures *edge* ratios while the capacitance
  follows the *mean* ones;
- **the tensile log**: the load is the stack's own (the laminate solve of the same
  materials, :func:`stretchcap.laminate.solve`, force per width times the sample's width,
  scaled by its thickness and the drawn modulus scatter), not FElupe's reaction force.

The solve is memoised on disk (:func:`solve_design`): plain ``.npz`` (read with
``allow_pickle=False``) and ``.json`` named by the SHA-256 of the stack, section, mesh,
grid and code fingerprint (:func:`stretchcap._hashing.code_sha256`), in the user's cache
folder (:func:`default_cache_dir`) unless another is given.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stretchcap import paper
from stretchcap._processes import FORK_OR_SPAWN, process_pool, signals_deferred, terminate
from stretchcap.errors import StretchcapError
from stretchcap.laminate import Stack, standard_stack
from stretchcap.virtual_lab.physics import (
    ELECTRODE,
    SENSOR_SECANT_MODULUS,
    TENSILE_RATE,
    Design,
    Pull,
    Sample,
    _neo_hookean_mu,
    gauge_strain,
)

__all__ = [
    "FE_STACKS",
    "FE_DEFAULT_STACK",
    "FeSolution",
    "default_cache_dir",
    "design_stack",
    "solve_design",
    "fe_state",
    "fe_tensile_log",
    "fe_lcr_log",
    "physics_record",
    "FeRatio",
    "fe_ratios",
    "solve_all",
]

FE_STACKS: Mapping[str, str] = {
    "paper-rise": "the standard stack with electrodes of hyperfoam α = 8 (secant 0.8 MPa "
    "over 10 %): ν_w rises with strain, as the paper measured",
    "laminate-standard": "laminate.standard_stack (electrodes hyperfoam α = 2): ν_w falls "
    "with strain, unlike the paper",
}
"""The FE lab's stacks by name, in words (the manifest's ``[fe]`` table names the one used)."""

FE_DEFAULT_STACK = "paper-rise"
"""The stack of ``--physics fe`` when none is named (and the one a demo of the FE lab uses)."""

FE_GRID_STEP = 0.05  # gauge strain between solved points (ours)
FE_GRID_TOP = 1.8  # largest solved gauge strain: the quarter-length design reaches ≈ 1.76


def design_stack(name: str, design: Design) -> Stack:
    """The stack ``name`` (:data:`FE_STACKS`) with the design's dielectric and electrodes."""
    if name not in FE_STACKS:
        raise StretchcapError(f"unknown FE stack {name!r}; valid: {', '.join(FE_STACKS)}")
    electrode = (
        paper.ELECTRODE_THICKNESS
        if design.electrode_thickness is None
        else design.electrode_thickness
    )
    alpha = 8.0 if name == "paper-rise" else 2.0
    return standard_stack(design.thickness, electrode, electrode_alpha=alpha)


def default_cache_dir() -> Path:
    """The user's cache folder of the FE lab: ``$STRETCHCAP_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/stretchcap/fe-lab``, else ``~/.cache/stretchcap/fe-lab``."""
    own = os.environ.get("STRETCHCAP_CACHE_DIR")
    if own:
        return Path(own) / "fe-lab"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "stretchcap" / "fe-lab"


@dataclass(frozen=True)
class FeSolution:
    """One design's solve, as every sample reads it: arrays over ``strain`` (SI units).

    ``nu_*`` are filled at ε = 0 with their value at the first solved strain; ``half_width``
    is the outline's widest point, ``outer`` the outline's thickness and ``face`` the
    dielectric's at the free face; ``force_per_width`` the laminate's [N/m];
    ``nominal_per_gauge`` the nominal strain x/L0 per gauge strain, (L_g + 2 k L_tr)/L0.
    """

    stack: str
    strain: np.ndarray
    capacitance: np.ndarray
    cp: np.ndarray
    d: np.ndarray
    nu_w_mean: np.ndarray
    nu_t_mean: np.ndarray
    nu_w_edge: np.ndarray
    nu_t_edge: np.ndarray
    half_width: np.ndarray
    outer: np.ndarray
    face: np.ndarray
    force_per_width: np.ndarray
    fringe_factor: float
    width: float
    thickness: float
    stretchable_length: float
    nominal_per_gauge: float
    key: str

    def at(self, name: str, eps: Any) -> np.ndarray:
        """``name`` at gauge strains ``eps`` (monotone cubic through the solved points)."""
        from scipy.interpolate import PchipInterpolator

        eps = np.clip(np.asarray(eps, dtype=float), 0.0, self.strain[-1])
        return np.asarray(PchipInterpolator(self.strain, getattr(self, name))(eps))


_ARRAYS = ("strain", "capacitance", "cp", "d", "nu_w_mean", "nu_t_mean", "nu_w_edge",
           "nu_t_edge", "half_width", "outer", "face", "force_per_width")  # fmt: skip


_SCALARS = ("fringe_factor", "width", "thickness", "stretchable_length", "nominal_per_gauge")


def _key(stack: Stack, design: Design, eps_r: float, mesh: Mapping, levels: int, grid) -> str:
    from stretchcap._hashing import code_sha256

    g = design.geometry(eps_r)
    spec = {
        "stack": repr(stack),
        "section": [g.width, g.length, g.transition_length, g.tab_length],
        "eps_r": eps_r,
        "mesh": dict(sorted(mesh.items())),
        "levels": levels,
        "grid": [float(x) for x in grid],
        "frequency": ELECTRODE["frequency"],
        "code": code_sha256(),
    }
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


def _load(folder: Path, key: str, stack_name: str) -> FeSolution | None:
    """The cached solve, or None when absent or unreadable (then it is solved again)."""
    meta_path, data_path = folder / f"{key}.json", folder / f"{key}.npz"
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
        with np.load(data_path, allow_pickle=False) as z:
            arrays: dict[str, Any] = {k: np.asarray(z[k], dtype=float) for k in _ARRAYS}
        if meta.get("key") != key or len({a.shape for a in arrays.values()}) != 1:
            return None
        scalars: dict[str, Any] = {k: float(meta[k]) for k in _SCALARS}
        return FeSolution(stack=stack_name, key=key, **arrays, **scalars)
    except (OSError, ValueError, KeyError, TypeError, json.JSONDecodeError):
        return None


def _store(folder: Path, sol: FeSolution) -> None:
    """Write the solve beside others, atomically (a temporary name, then a rename)."""
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / f".{sol.key}.{os.getpid()}.npz"
    np.savez(tmp, **{k: getattr(sol, k) for k in _ARRAYS})
    os.replace(tmp, folder / f"{sol.key}.npz")
    meta = {k: getattr(sol, k) for k in ("key", "stack", *_SCALARS)}
    tmp_json = folder / f".{sol.key}.{os.getpid()}.json"
    tmp_json.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp_json, folder / f"{sol.key}.json")


def _outline_measures(section: Any, grid: np.ndarray) -> tuple[np.ndarray, ...]:
    """Half width at the widest point, outer thickness, dielectric's thickness at the free
    face, at each grid strain, from the deformed outline of the section [m]."""
    d = section.dielectric_index
    j_lo = int(np.argmin(np.abs(section.z - section.bounds[d])))
    j_hi = int(np.argmin(np.abs(section.z - section.bounds[d + 1])))
    rows: list[tuple[float, float, float]] = []
    for e in grid:
        hit = np.flatnonzero(np.isclose(section.strain, e, rtol=0, atol=1e-12))
        k = None if e == 0 or not hit.size else int(hit[0])
        poly, face = section.outline(k), section.nodes(k)[-1]
        rows.append((float(np.max(np.abs(poly[:, 0]))), float(np.ptp(poly[:, 1])),
                     float(face[j_hi, 1] - face[j_lo, 1])))  # fmt: skip
    return tuple(np.array(c) for c in zip(*rows, strict=True))


def _filled(nu: np.ndarray) -> np.ndarray:
    """ν with its 0/0 at ε = 0 filled by the next value."""
    out = np.array(nu, dtype=float)
    if out.size > 1 and not np.isfinite(out[0]):
        out[0] = out[1]
    return out


def solve_design(
    design: Design,
    stack_name: str,
    eps_r: float,
    cache_dir: str | os.PathLike | None = None,
    mesh: Mapping[str, int] | None = None,
    levels: int = 3,
    grid: Any = None,
) -> FeSolution:
    """The design solved by finite elements, from the cache when this code solved it before.

    Parameters
    ----------
    design : Design
    stack_name : str
        A key of :data:`FE_STACKS`.
    eps_r : float
        The dielectric's relative permittivity [-].
    cache_dir : path-like, optional
        Folder of the memoised solves (:func:`default_cache_dir` when None).
    mesh, levels : optional
        The finest mesh and the number of meshes (:func:`stretchcap.fem.solve_sensor`).
    grid : array_like, optional
        Gauge strains solved (0 to :data:`FE_GRID_TOP` by :data:`FE_GRID_STEP`).
    """
    from stretchcap import laminate
    from stretchcap.fem import solve_sensor

    stack = design_stack(stack_name, design)
    g = design.geometry(eps_r)
    grid = (
        np.round(np.arange(0, FE_GRID_TOP + 1e-9, FE_GRID_STEP), 10)
        if grid is None
        else np.asarray(grid, dtype=float)
    )
    mesh = dict(mesh or paper.SOLVE_MESH)
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    key = _key(stack, design, eps_r, mesh, levels, grid)
    cached = _load(folder, key, stack_name)
    if cached is not None:
        return cached
    s = solve_sensor(stack, g.width, g.length, grid, transition_length=g.transition_length,
                     tab_length=g.tab_length, frequency=ELECTRODE["frequency"], eps_r=eps_r,
                     mesh=mesh, levels=levels)  # fmt: skip
    if s.section is None:
        raise StretchcapError("FE lab: the strain grid needs a strain above 0")
    half_width, outer, face = _outline_measures(s.section, grid)
    sol = FeSolution(
        stack=stack_name, strain=grid, capacitance=s.capacitance, cp=s.cp, d=s.d,
        nu_w_mean=_filled(s.nu_w_mean), nu_t_mean=_filled(s.nu_t_mean),
        nu_w_edge=_filled(s.nu_w_edge), nu_t_edge=_filled(s.nu_t_edge),
        half_width=half_width, outer=outer, face=face,
        force_per_width=np.asarray(laminate.solve(stack, grid).force_per_width, dtype=float),
        fringe_factor=s.fringe_factor, width=g.width, thickness=g.thickness,
        stretchable_length=g.stretchable_length, key=key,
        nominal_per_gauge=(g.length + 2 * paper.TRANSITION_FACTOR * g.transition_length)
        / g.stretchable_length,
    )  # fmt: skip
    _store(folder, sol)
    return sol


def _scale(sample: Sample, sol: FeSolution) -> float:
    """The sample's tolerances as a parallel plate scales C: (w/w_n)(t_n/t)(L0/L0_n)."""
    g = sample.geometry
    return (
        (g.width / sol.width)
        * (sol.thickness / g.thickness)
        * (g.stretchable_length / sol.stretchable_length)
    )


def fe_state(
    sample: Sample, sol: FeSolution, pull: Pull, t_tensile: np.ndarray
) -> dict[str, np.ndarray]:
    """The true state of an FE-lab sample at tensile-clock times [SI]: the keys of
    :func:`~.physics.true_state` (``width``/``thickness`` the section means), plus
    ``cp``/``d`` (the meter's, noise-free) and ``edge_width``/``face_thickness``/``outer``
    (what the camera sees)."""
    g = sample.geometry
    x = pull.extension(t_tensile)
    eg = np.asarray(gauge_strain(x, g), dtype=float)
    s = _scale(sample, sol)
    ln = np.log1p(eg)
    r_ratio = sample.sheet_resistance / ELECTRODE["sheet_resistance"]
    tan_d = paper.DIELECTRIC_TAN_DELTA
    t_ratio, w_ratio = g.thickness / sol.thickness, g.width / sol.width
    outer = sol.at("outer", eg) * t_ratio
    face = sol.at("face", eg) * t_ratio
    return {
        "tensile_time_s": t_tensile,
        "extension": x,
        "nominal_strain": x / g.stretchable_length,
        "gauge_strain": eg,
        "width": g.width * np.exp(-sol.at("nu_w_mean", eg) * ln),
        "thickness": g.thickness * np.exp(-sol.at("nu_t_mean", eg) * ln),
        "electrode_thickness": (outer - face) / 2.0,
        "nu_w": sol.at("nu_w_mean", eg),
        "nu_t": sol.at("nu_t_mean", eg),
        "capacitance": s * sol.at("capacitance", eg),
        "series_resistance": sample.sheet_resistance * g.stretchable_length / g.width
        * np.exp(ELECTRODE["strain_exponent"] * eg),
        "cp": s * sol.at("cp", eg),
        "d": tan_d + (sol.at("d", eg) - tan_d) * s * r_ratio,
        "edge_width": 2.0 * sol.at("half_width", eg) * w_ratio,
        "face_thickness": face,
        "outer": outer,
    }  # fmt: skip


def fe_tensile_log(
    sample: Sample, sol: FeSolution, pull: Pull, rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """Bluehill channels of an FE-lab sample: time [s], extension [m], load [N] (the
    laminate's force of the stack, with the lumped lab's noise and zero offset)."""
    g = sample.geometry
    t = np.arange(int(np.floor(pull.duration * TENSILE_RATE)) + 1) / TENSILE_RATE
    x = pull.extension(t)
    eg = gauge_strain(x, g)
    thick = (g.thickness + 2 * g.electrode_thickness) / (sol.thickness + 2 * g.electrode_thickness)
    modulus = sample.shear_modulus / _neo_hookean_mu(SENSOR_SECANT_MODULUS)
    load = sol.at("force_per_width", eg) * g.width * thick * modulus
    return {
        "time": t,
        "extension": x + rng.normal(0.0, 1e-6, t.size),
        "load": load + rng.normal(0.0, 0.01) + rng.normal(0.0, 3e-3, t.size),
    }


def fe_lcr_log(state: Mapping[str, np.ndarray], rng: np.random.Generator) -> dict:
    """E4980A Cp-D readings of the solved line, with the lumped lab's meter noise."""
    cp, d = state["cp"], state["d"]
    n = cp.size
    cp = cp + rng.normal(0.0, 1.0, n) * np.hypot(0.02e-12, 5e-4 * cp)
    d = d + rng.normal(0.0, 1.0, n) * np.hypot(5e-5, 5e-3 * d)
    return {"cp": cp, "d": d}


def physics_record(solutions: Mapping[str, FeSolution]) -> dict[str, Any]:
    """``truth/physics.json``: each design's solve over its grid (nominal sample, SI)."""
    designs = {}
    for name, sol in solutions.items():
        designs[name] = {
            "stack": sol.stack,
            "fringe_factor": sol.fringe_factor,
            "strain": sol.strain.tolist(),
            "capacitance_f": sol.capacitance.tolist(),
            **{k: getattr(sol, k).tolist() for k in ("nu_w_mean", "nu_t_mean", "nu_w_edge",
                                                     "nu_t_edge")},
            "cp_f": sol.cp.tolist(),
            "d": sol.d.tolist(),
            "nominal_per_gauge": sol.nominal_per_gauge,
        }  # fmt: skip
    return {"schema_version": 1, "designs": designs}


@dataclass(frozen=True)
class FeRatio:
    """A solved ratio as a function of gauge strain (picklable, unlike a lambda)."""

    solution: FeSolution
    name: str

    def __call__(self, strain: Any) -> np.ndarray:
        return self.solution.at(self.name, strain)


def fe_ratios(solutions: Mapping[str, FeSolution]) -> tuple[dict, dict[str, str]]:
    """Each design's (ν_w, ν_t) means as the plan's true ratios, and where they came from."""
    ratios = {n: (FeRatio(s, "nu_w_mean"), FeRatio(s, "nu_t_mean")) for n, s in solutions.items()}
    origin = {n: f"finite elements (stack {s.stack}, section means)" for n, s in solutions.items()}
    return ratios, origin


_OPTIONS = ("stack", "cache_dir", "mesh", "levels", "grid")


def solve_all(
    specs: Mapping[str, Design],
    designs: Any,
    profile: Any,
    workers: int | None,
    options: Mapping[str, Any],
) -> dict[str, FeSolution]:
    """Solve every design of the campaign (one solve each, memoised), in a process pool
    when more than one worker is allowed, the designs of one section in one process, which
    solves the section once (:func:`_same_sections`); unknown names are left to the plan
    to refuse."""

    from stretchcap.virtual_lab.physics import campaign_eps_r

    if profile is not None:
        raise StretchcapError("physics 'fe' runs the single pull only (no cyclic profile)")
    unknown = sorted(set(options) - set(_OPTIONS))
    if unknown:
        raise StretchcapError(f"FE lab: unknown option(s) {', '.join(unknown)}")
    for module in ("felupe", "skfem"):
        try:
            __import__(module)
        except ImportError:
            raise StretchcapError(
                f"physics 'fe' needs the fem extra ({module} not installed): "
                "pip install 'stretchcap[fem]'"
            ) from None
    stack = options.get("stack") or FE_DEFAULT_STACK
    kw = {k: options[k] for k in ("cache_dir", "mesh", "levels", "grid") if k in options}
    names = [n for n in (list(specs) if designs is None else dict.fromkeys(designs)) if n in specs]
    eps = campaign_eps_r()
    args: list[tuple[Design, str, float]] = [
        (specs[n], str(stack), eps if specs[n].eps_r is None else float(specs[n].eps_r or eps))
        for n in names
    ]
    groups = _same_sections(stack, args)  # refuses an unknown stack before any solve
    n = (os.cpu_count() or 1) if workers is None else int(workers)
    if n <= 1 or len(groups) <= 1:  # a section's designs in turn, as a worker takes them
        done = {k: solve_design(*args[k], **kw) for g in groups for k in g}
        return {name: done[k] for k, name in enumerate(names)}
    pool = process_pool(min(n, len(groups)), method=FORK_OR_SPAWN)
    try:  # the workers ignore SIGINT: on an interrupt they are terminated, not waited for
        with signals_deferred():
            futures = [pool.submit(_solve_group, [args[k] for k in g], kw) for g in groups]
        done = {k: sol for g, f in zip(groups, futures, strict=True)
                for k, sol in zip(g, f.result(), strict=True)}  # fmt: skip
    except BaseException:
        terminate(pool)
        raise
    pool.shutdown()
    return {name: done[k] for k, name in enumerate(names)}


def _same_sections(stack: str, args: list[tuple[Design, str, float]]) -> list[list[int]]:
    """The designs' indices grouped by section (stack, width, ε_r), in their order: a
    group's designs differ in their lengths only, and one process solving them in turn
    solves their section once (:func:`stretchcap.fem.solve_sensor` memoises it)."""
    groups: dict[tuple[str, float, float], list[int]] = {}
    for k, (d, _, eps_r) in enumerate(args):
        key = (repr(design_stack(stack, d)), float(d.geometry(eps_r).width), eps_r)
        groups.setdefault(key, []).append(k)
    return list(groups.values())


def _solve_group(args: list[tuple[Design, str, float]], kw: Mapping[str, Any]) -> list:
    """:func:`solve_design` of each design of one section, in turn (a pool's task)."""
    return [solve_design(*a, **kw) for a in args]
