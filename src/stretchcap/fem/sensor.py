r"""One sensor design solved over a strain grid: the library behind ``stretchcap solve``.

The sensor is a chain of sections along its length, each a long strip of the same stack
and width (:func:`~stretchcap.fem.fem_strip` with ``length=None``: the slice) at its own
axial strain:

- the gauge, rest length L, at the gauge strain ε;
- a transition at each end, rest length L_tr, at k ε (k = :data:`stretchcap.paper.TRANSITION_FACTOR`,
  the paper's 0.5: the transitions' strain is prescribed, not solved);
- a tab at each end, rest length L_tab, at rest (held in the grips).

Each section's capacitance is its C′ (:func:`~stretchcap.fem.section_capacitance`, on the
section deformed by FElupe) times its deformed length. The capacitance reported is the
gauge's and the transitions' (the tabs are what the paper subtracts); the meter's Cp and D
come from the RC line of the whole chain, tabs included, driven at one end
(:mod:`stretchcap.fem.line`), with per unit deformed length

.. math:: r(\varepsilon) = \frac{R_{\square,\mathrm{top}}(\varepsilon)
   + R_{\square,\mathrm{bottom}}(\varepsilon)}{w\,\lambda_w(\varepsilon)},\qquad
   R_\square(\varepsilon) = R_\square(0)\,e^{a\varepsilon}\,\frac{\lambda_w}{1 + \varepsilon}
   :label: sensor-resistance

(a = :data:`stretchcap.paper.ELECTRODE_RESISTANCE_EXPONENT`: a segment's resistance grows as
the lumped virtual lab's, R(0) e^{aε}).

Every solve runs three meshes, each with half the cells of the next in every direction
(:data:`stretchcap.paper.SOLVE_MESH` the finest), and reports the finest mesh's values with
Richardson's error estimate of each (:func:`~stretchcap.fem.richardson`) and its observed
order. The coarsest of these has one cell per electrode and half-dielectric, outside the
asymptotic range of the section mechanics (docs/physical-truth.md, "Mesh convergence"), so
the Poisson's ratios get an estimate of their own: the mechanics alone is solved once more on
a mesh twice the finest (cells across the width and through each layer), and the ratios'
error is that of the finest mesh's value within the triple (medium, finest, twice the
finest),

.. math:: e_2 = 1.25\,|f_\infty - f_2|,\qquad f_\infty = f_3 + \frac{f_3 - f_2}{2^p - 1}
   :label: sensor-mechanics-error

(:func:`~stretchcap.fem.richardson` on that triple; where it does not converge monotonically,
the larger of its two differences), reported with its observed order p.

The fringe factor is also reported at strain, ``fringe_factor_strained``: the gauge's
C′(ε) over the parallel plate of the deformed section,
ε0 εr (w λ_w)/(t λ_t) with λ_w and λ_t the section means' stretches (those of
``nu_w_mean`` and ``nu_t_mean``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.fem.field import field_grid, section_capacitance
from stretchcap.fem.line import Segment, cp_d
from stretchcap.fem.mechanics import Section, fem_strip, reference_section, richardson
from stretchcap.geometry import EPSILON_0
from stretchcap.laminate import Stack

__all__ = ["Line", "SensorSolution", "solve_sensor", "ROW_KEYS", "electrical"]

ROW_KEYS = (
    "strain",
    "capacitance_pf",
    "c_over_c0",
    "fringe_factor",
    "nu_w_mean",
    "nu_t_mean",
    "nu_w_edge",
    "nu_t_edge",
    "cp_pf",
    "d",
)
"""The columns of ``stretchcap solve`` (DESIGN.md), in order."""

_QUANTITIES = ("capacitance", "fringe_factor", "fringe_factor_strained", "nu_w_mean",
               "nu_t_mean", "nu_w_edge", "nu_t_edge", "cp", "d")  # fmt: skip
_MECHANICS = ("nu_w_mean", "nu_t_mean", "nu_w_edge", "nu_t_edge")
"""The quantities of the section mechanics alone (their error: Eq :eq:`sensor-mechanics-error`)."""
_KEY = {"capacitance": "capacitance_pf", "cp": "cp_pf"}
_SCALE = {"capacitance": 1e12, "cp": 1e12}


@dataclass(frozen=True)
class Line:
    """What the meter's RC line is made of, kept to drive it again (:meth:`SensorSolution.meter`).

    Attributes
    ----------
    width, length, transition_length, tab_length : float
        Rest width, gauge length and each transition's and tab's length [m].
    transition_factor : float
        The transitions' strain over the gauge's [-].
    frequency : float
        The meter's test frequency of the solve [Hz].
    sheet_resistance : tuple of float
        Each electrode's sheet resistance at rest (bottom, top) [Ω/□].
    tan_delta : float
        The dielectric's loss tangent [-].
    c_gauge, c_transition : ndarray
        C′ of the gauge and of a transition at each gauge strain [F/m].
    c_rest : float
        C′ at rest (the tabs') [F/m].
    """

    width: float
    length: float
    transition_length: float
    tab_length: float
    transition_factor: float
    frequency: float
    sheet_resistance: tuple[float, ...]
    tan_delta: float
    c_gauge: np.ndarray
    c_transition: np.ndarray
    c_rest: float

    def chain(self, eps: float, k: int, sheets: float | None = None) -> list[Segment]:
        """The segments of the line at gauge strain ``eps`` (index ``k``), tab to tab, with
        both electrodes' sheet resistance summed (``sheets`` [Ω/□], default the stack's),
        Eq :eq:`sensor-resistance`."""
        total = sum(self.sheet_resistance) if sheets is None else sheets
        k_tr = self.transition_factor

        def segment(rest_length: float, e: float, c: float) -> Segment:
            r_per = total * np.exp(paper.ELECTRODE_RESISTANCE_EXPONENT * e) / (self.width * (1 + e))
            return Segment(rest_length * (1 + e), c, r_per, self.tan_delta)

        pieces = [
            (self.tab_length, 0.0, self.c_rest),
            (self.transition_length, k_tr * eps, float(self.c_transition[k])),
            (self.length, eps, float(self.c_gauge[k])),
        ]
        return [segment(*p) for p in pieces + pieces[-2::-1] if p[0] > 0]


@dataclass(frozen=True)
class SensorSolution:
    """A design solved over ``strain``: the finest mesh's values, arrays over ``strain``.

    Attributes
    ----------
    strain : ndarray
        Gauge strain [-].
    capacitance : ndarray
        Gauge plus transitions, without the tabs [F].
    c_over_c0 : ndarray
        ``capacitance`` over its value at rest [-].
    fringe_factor : float
        The gauge section's C′ at rest over ε0 εr w/t [-].
    fringe_factor_strained : ndarray
        The gauge section's C′(ε) over the deformed section's parallel plate (module
        docstring) [-]; ``fringe_factor`` at ε = 0.
    nu_w_mean, nu_t_mean : ndarray
        Hencky ratios of the section averages (NaN at ε = 0, where they are 0/0) [-].
    nu_w_edge : ndarray
        From the widest point of the deformed outline [-].
    nu_t_edge : ndarray
        Dielectric's thickness at the free face [-].
    cp, d : ndarray
        The meter's Cp [F] and D [-] of the whole chain, tabs included.
    error : dict
        Error estimate of each quantity (same shapes): Richardson's over the three meshes,
        for the ratios the mechanics' own (Eq :eq:`sensor-mechanics-error`).
    order : dict
        The observed order of convergence behind each estimate (NaN where the values did
        not converge monotonically with an order of at least 0.5).
    meshes : tuple of dict
        The three meshes, coarse to fine.
    mechanics_meshes : tuple of dict
        The section mechanics' three meshes behind the ratios' estimate, coarse to fine.
    section : Section or None
        The finest mesh's deformed section at every strain it solved (the gauge's and the
        transitions'; ``section.strain``); None when only ε = 0 was asked for.
    line : Line or None
        The finest mesh's RC line (:meth:`meter`).
    """

    strain: np.ndarray
    capacitance: np.ndarray
    c_over_c0: np.ndarray
    fringe_factor: float
    nu_w_mean: np.ndarray
    nu_t_mean: np.ndarray
    nu_w_edge: np.ndarray
    nu_t_edge: np.ndarray
    cp: np.ndarray
    d: np.ndarray
    fringe_factor_strained: np.ndarray = field(default_factory=lambda: np.zeros(0))
    error: dict[str, Any] = field(default_factory=dict)
    order: dict[str, Any] = field(default_factory=dict)
    meshes: tuple[dict[str, int], ...] = ()
    mechanics_meshes: tuple[dict[str, int], ...] = ()
    section: Section | None = field(default=None, repr=False)
    line: Line | None = field(default=None, repr=False)

    def meter(
        self,
        frequency: float | None = None,
        sheet_resistance: float | None = None,
        tan_delta: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The meter's Cp [F] and D [-] at every strain for another frequency [Hz], sheet
        resistance of each electrode [Ω/□] or loss tangent [-] (default: the solve's), from
        the solved C′ (no new solve)."""
        line = self._line()
        if tan_delta is not None:
            line = replace(line, tan_delta=tan_delta)
        f = line.frequency if frequency is None else frequency
        sheets = None if sheet_resistance is None else 2 * sheet_resistance
        out = [cp_d(line.chain(e, k, sheets), f) for k, e in enumerate(self.strain)]
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])

    def line_capacitance(self) -> np.ndarray:
        """The line's own capacitance, tabs included, Σ C′ℓ over its segments [F]: what the
        meter shows with ideal electrodes and a lossless dielectric."""
        line = self._line()
        return np.array(
            [sum(s.capacitance_per_length * s.length for s in line.chain(e, k))
             for k, e in enumerate(self.strain)]
        )  # fmt: skip

    def _line(self) -> Line:
        if self.line is None:
            raise StretchcapError("solve: this solution keeps no RC line")
        return self.line

    def rows(self) -> list[dict[str, float]]:
        """One dict per strain in the field's units (:data:`ROW_KEYS`, then
        ``fringe_factor_strained``, then each quantity's error estimate as ``<key>_err``
        and its observed order as ``<key>_order``)."""
        cols: dict[str, Any] = {
            "strain": self.strain,
            "capacitance_pf": self.capacitance * 1e12,
            "c_over_c0": self.c_over_c0,
            "fringe_factor": np.full(self.strain.shape, self.fringe_factor),
            "nu_w_mean": self.nu_w_mean,
            "nu_t_mean": self.nu_t_mean,
            "nu_w_edge": self.nu_w_edge,
            "nu_t_edge": self.nu_t_edge,
            "cp_pf": self.cp * 1e12,
            "d": self.d,
            "fringe_factor_strained": self.fringe_factor_strained,
        }
        for suffix, values, scaled in (("err", self.error, True), ("order", self.order, False)):
            for q in _QUANTITIES:
                factor = _SCALE.get(q, 1.0) if scaled else 1.0
                cols[f"{_KEY.get(q, q)}_{suffix}"] = np.broadcast_to(
                    np.asarray(values[q], dtype=float) * factor, self.strain.shape
                )
        return [{k: float(v[i]) for k, v in cols.items()} for i in range(len(self.strain))]


def electrical(stack: Stack, eps_r: float | None = None) -> dict[str, Any]:
    """The stack's electrical properties, defaults from :mod:`stretchcap.paper`: ``eps_r``
    per layer (the dielectric's overridden by ``eps_r``), the dielectric's ``tan_delta`` and
    the two electrodes' ``sheet_resistance`` [Ω/□] (bottom, top)."""
    d = stack.dielectric_index
    if not 0 < d < len(stack.layers) - 1:
        raise StretchcapError("solve: the dielectric needs an electrode layer on each side")
    eps = [paper.DIELECTRIC_EPS_R if u.eps_r is None else u.eps_r for u in stack.layers]
    if eps_r is not None:
        if not eps_r >= 1:
            raise StretchcapError(f"solve: eps_r must be >= 1 (got {eps_r})")
        eps[d] = eps_r
    diel = stack.layers[d]
    sheets = tuple(
        paper.ELECTRODE_SHEET_RESISTANCE if u.sheet_resistance is None else u.sheet_resistance
        for u in (stack.layers[d - 1], stack.layers[d + 1])
    )
    return {
        "eps_r": eps,
        "tan_delta": paper.DIELECTRIC_TAN_DELTA if diel.tan_delta is None else diel.tan_delta,
        "sheet_resistance": sheets,
    }


def _levels(mesh: Mapping[str, int], levels: int) -> tuple[dict[str, int], ...]:
    out = []
    for k in reversed(range(levels)):
        m = {key: int(v) // 2**k for key, v in mesh.items()}
        if min(m.values()) < 1:
            raise StretchcapError(f"solve: mesh {dict(mesh)} is too coarse to halve {levels - 1}×")
        out.append(m)
    return tuple(out)


_RATIOS = (("nu_w_mean", "nu_w"), ("nu_t_mean", "nu_t"), ("nu_w_edge", "nu_w_edge"),
           ("nu_t_edge", "nu_t_face"))  # fmt: skip


def _ratios(eps: np.ndarray, solved: np.ndarray, r: Any) -> dict[str, np.ndarray]:
    """The Hencky ratios of :class:`SensorSolution` at ``eps`` from a strip solved at
    ``solved`` (NaN at rest)."""
    table = {float(x): k for k, x in enumerate(solved)}
    return {
        name: np.array([np.nan if x == 0 else getattr(r, attr)[table[float(x)]] for x in eps])
        for name, attr in _RATIOS
    }


def _one_mesh(
    stack: Stack,
    width: float,
    length: float,
    eps: np.ndarray,
    transition_length: float,
    tab_length: float,
    k_tr: float,
    frequency: float,
    elec: dict[str, Any],
    mesh: dict[str, int],
    max_step: float,
) -> dict[str, Any]:
    """Every quantity of :class:`SensorSolution` on one mesh."""
    wanted = np.concatenate([eps, k_tr * eps])
    solved = np.unique(wanted[wanted > 0])
    r, c_rest, c_solved = _section_field(stack, width, solved, mesh, elec["eps_r"], max_step)

    def at(e: np.ndarray, values: Any, rest: float) -> np.ndarray:
        table = dict(zip(solved.tolist(), values, strict=True))
        return np.array([rest if x == 0 else table[float(x)] for x in e])

    cg, ct = at(eps, c_solved, c_rest), at(k_tr * eps, c_solved, c_rest)
    capacitance = cg * length * (1 + eps) + 2 * ct * transition_length * (1 + k_tr * eps)
    ratios = _ratios(eps, solved, r)
    d_index = stack.dielectric_index
    plate = EPSILON_0 * elec["eps_r"][d_index] * width / stack.layers[d_index].thickness
    log_l = np.log1p(eps)  # the slice's axial stretch is the applied one
    nu_w, nu_t = (np.nan_to_num(ratios[q]) for q in ("nu_w_mean", "nu_t_mean"))
    stretch = np.exp(-(nu_w - nu_t) * log_l)  # λ_w/λ_t of the section means
    line = Line(width, length, transition_length, tab_length, k_tr, frequency,
                tuple(elec["sheet_resistance"]), elec["tan_delta"], cg, ct, c_rest)  # fmt: skip
    meter = [cp_d(line.chain(e, k), frequency) for k, e in enumerate(eps)]
    return {
        "capacitance": capacitance,
        "capacitance_at_rest": c_rest * (length + 2 * transition_length),
        "fringe_factor": c_rest / plate,
        "fringe_factor_strained": cg / (plate * stretch),
        **ratios,
        "cp": np.array([m[0] for m in meter]),
        "d": np.array([m[1] for m in meter]),
        "section": r.section if r is not None else None,
        "line": line,
        "mesh": mesh,
    }


_MEMO: dict[Any, Any] = {"section": None}
"""The section last solved in this process (its stack and width): each solve of it, by mesh,
strains and the rest of what it depends on. A design's chain solves one section; two
designs of one stack and width (differing in their lengths only) solve the same section
over the same strains, so the second reuses the first's (the FE lab groups them)."""


def _memoised(stack: Stack, width: float, key: tuple, compute: Any) -> Any:
    """``compute()``, or its earlier value for ``key`` of the same section (stack, width);
    a new section drops the last one's."""
    section = (repr(stack), float(width))
    if _MEMO["section"] != section:
        _MEMO.clear()
        _MEMO["section"] = section
    if key not in _MEMO:
        _MEMO[key] = compute()
    return _MEMO[key]


def _strip(stack: Stack, width: float, solved: np.ndarray, max_step: float, **mesh: Any) -> Any:
    """The slice of ``stack`` solved at the strains ``solved`` (None for none), memoised."""
    if not solved.size:
        return None
    key = ("strip", tuple(solved.tolist()), tuple(sorted(mesh.items())), float(max_step))
    return _memoised(stack, width, key, lambda: fem_strip(
        stack, None, width, solved, max_step=max_step, **mesh))  # fmt: skip


def _section_field(
    stack: Stack, width: float, solved: np.ndarray, mesh: Mapping[str, int], eps_r: Any,
    max_step: float,
) -> tuple[Any, float, list[float]]:  # fmt: skip
    """The slice solved at ``solved`` on ``mesh`` (:func:`_strip`), and C′ of the section at
    rest and at each of those strains (memoised alike)."""
    strip_mesh: dict[str, Any] = {k: v for k, v in mesh.items() if k != "n_air"}
    r = _strip(stack, width, solved, max_step, **strip_mesh)

    def field() -> tuple[float, list[float]]:
        ref = reference_section(stack, width, **strip_mesh)
        grid = field_grid(ref, mesh["n_air"])
        rest = section_capacitance(ref, eps_r, None, grid=grid)
        if r is None:
            return rest, []
        return rest, [section_capacitance(r.section, eps_r, k, grid=grid)
                      for k in range(solved.size)]  # fmt: skip

    key = ("field", tuple(solved.tolist()), tuple(sorted(mesh.items())), float(max_step),
           tuple(float(e) for e in eps_r))  # fmt: skip
    c_rest, c_solved = _memoised(stack, width, key, field)
    return r, c_rest, c_solved


def _mechanics_error(
    stack: Stack, width: float, eps: np.ndarray, runs: list[dict[str, Any]], max_step: float
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], tuple[dict[str, int], ...]]:
    """The ratios' error, Eq :eq:`sensor-mechanics-error`, and observed order, from the
    medium and finest meshes' ratios and one more mechanics solve on twice the finest."""
    medium, fine = ({k: v for k, v in run["mesh"].items() if k != "n_air"} for run in runs[-2:])
    double = {k: 2 * v for k, v in fine.items()}
    solved = eps[eps > 0]
    r = _strip(stack, width, solved, max_step, **double)
    nan = np.full(eps.shape, np.nan)
    finer = _ratios(eps, solved, r) if r is not None else dict.fromkeys(_MECHANICS, nan)
    error, order = {}, {}
    for q in _MECHANICS:
        f1, f2, f3 = runs[-2][q], runs[-1][q], finer[q]
        ext, _, p = richardson(f1, f2, f3)
        fallback = np.maximum(np.abs(f1 - f2), np.abs(f2 - f3))
        error[q] = np.where(np.isfinite(p), 1.25 * np.abs(ext - f2), fallback)
        order[q] = p
    return error, order, (medium, fine, double)


def _checked(strain, width, length, frequency, transition_length, tab_length, levels):
    """The strain grid as an array, once every input is checked."""
    eps = np.asarray(strain, dtype=float).ravel()
    if eps.size == 0 or not np.all(np.isfinite(eps)) or np.any(eps < 0):
        raise StretchcapError(f"solve: strain must be finite and >= 0 (got {eps})")
    if np.any(np.diff(eps) <= 0):
        raise StretchcapError("solve: strain must increase")
    for name, value in (("width", width), ("length", length), ("frequency", frequency)):
        if not (np.isfinite(value) and value > 0):
            raise StretchcapError(f"solve: {name} must be > 0 (got {value})")
    if not (transition_length >= 0 and tab_length >= 0):
        raise StretchcapError("solve: transition and tab lengths must be >= 0")
    if levels not in (1, 3):
        raise StretchcapError(f"solve: levels must be 1 or 3 (got {levels})")
    return eps


def _estimates(
    stack: Stack, width: float, eps: np.ndarray, runs: list[Any], max_step: float, levels: int
) -> tuple[dict[str, Any], dict[str, Any], tuple[dict[str, int], ...]]:
    """Each quantity's error estimate and observed order (Richardson over the three meshes,
    the ratios' from the mechanics alone), and the mechanics' meshes; NaN with one mesh."""
    if levels != 3:
        fine = runs[-1]
        error = {q: np.full_like(np.asarray(fine[q], dtype=float), np.nan) for q in _QUANTITIES}
        return error, dict(error), ()
    study = {q: richardson(*(run[q] for run in runs)) for q in _QUANTITIES}
    error = {q: v[1] for q, v in study.items()}
    order = {q: v[2] for q, v in study.items()}
    mech_error, mech_order, mechanics_meshes = _mechanics_error(stack, width, eps, runs, max_step)
    error.update(mech_error)
    order.update(mech_order)
    return error, order, mechanics_meshes


def solve_sensor(
    stack: Stack,
    width: float,
    length: float,
    strain: Any,
    transition_length: float = paper.TRANSITION_LENGTH,
    tab_length: float = paper.TAB_LENGTH,
    frequency: float = paper.LCR_FREQUENCY,
    eps_r: float | None = None,
    transition_factor: float = paper.TRANSITION_FACTOR,
    mesh: Mapping[str, int] | None = None,
    levels: int = 3,
    max_step: float = paper.SOLVE_MAX_STEP,
) -> SensorSolution:
    """Solve one design by finite elements over ``strain`` (see the module docstring).

    Parameters
    ----------
    stack : Stack
        The layer stack (the layers next to the dielectric are the electrodes).
    width, length : float
        Width and gauge length at rest [m].
    strain : array_like
        Gauge strains >= 0, increasing [-]; beyond 1.5 too.
    transition_length, tab_length : float
        Rest length of each transition and each tab [m] (0: none).
    frequency : float
        The meter's test frequency [Hz].
    eps_r : float, optional
        The dielectric's relative permittivity, over the stack's (or the default's).
    transition_factor : float
        The transitions' strain over the gauge's [-].
    mesh : mapping, optional
        The finest mesh: ``n_width``, ``n_layer``, ``n_air`` (default
        :data:`stretchcap.paper.SOLVE_MESH`); each coarser one halves every count.
    levels : int
        Meshes run (3 for Richardson's estimate, and the section mechanics once more on
        twice the finest mesh for the ratios' own, Eq :eq:`sensor-mechanics-error`; 1: the
        finest alone, no error estimate).
    max_step : float
        Largest strain increment of a load step [-].

    Returns
    -------
    SensorSolution
    """
    eps = _checked(strain, width, length, frequency, transition_length, tab_length, levels)
    elec = electrical(stack, eps_r)
    meshes = _levels(mesh or paper.SOLVE_MESH, levels)
    runs = [
        _one_mesh(stack, width, length, eps, transition_length, tab_length,
                  transition_factor, frequency, elec, m, max_step)
        for m in meshes
    ]  # fmt: skip
    fine = runs[-1]
    error, order, mechanics_meshes = _estimates(stack, width, eps, runs, max_step, levels)
    c = fine["capacitance"]
    c0 = fine["capacitance_at_rest"]
    return SensorSolution(
        strain=eps,
        capacitance=c,
        c_over_c0=c / c0,
        fringe_factor=float(fine["fringe_factor"]),
        nu_w_mean=fine["nu_w_mean"],
        nu_t_mean=fine["nu_t_mean"],
        nu_w_edge=fine["nu_w_edge"],
        nu_t_edge=fine["nu_t_edge"],
        cp=fine["cp"],
        d=fine["d"],
        fringe_factor_strained=fine["fringe_factor_strained"],
        error=error,
        order=order,
        meshes=meshes,
        mechanics_meshes=mechanics_meshes,
        section=fine["section"],
        line=fine["line"],
    )
