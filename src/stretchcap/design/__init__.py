r"""Sensor design: from requirements to dimensions, ranked on a Pareto front.

A designer starts from what the readout and the robot need — a C0 range, a sensitivity at
the working strain, a largest strain-reading error of a linear readout, the length and
width that fit the joint, the dielectric and electrode thicknesses that can be made — and a
stack (layer materials, :class:`stretchcap.laminate.Stack`, or measured Poisson's ratios).
:func:`design` walks every geometry of the grid and returns the feasible ones that no
other feasible one beats on all three goals at once (the Pareto front):

- a smaller active area :math:`(L + 2L_t)\,w` [m²],
- a higher sensitivity :math:`S = (C(\varepsilon_s) - C_0)/\varepsilon_s` [F per unit
  strain] (ΔC per strain at the working strain :math:`\varepsilon_s`),
- a lower strain-reading error :math:`e_\mathrm{lin}` of a linear readout,

with C0 and the bounds as constraints.

How the prediction is built
---------------------------
The ratios :math:`\nu_w(\varepsilon)` and :math:`\nu_t(\varepsilon)` do not depend on the
in-plane size, only on the stack through its thicknesses. They are found **once per
(dielectric thickness, electrode thickness)**: by the laminate solve
(:func:`stretchcap.laminate.solve`) of the stack with those thicknesses, or taken from the
measured curves given. For every gauge length :math:`L` the capacitance ratio
:math:`r(\varepsilon) = C/C_0` then comes from the empirical model (Eq 5 with
:math:`\nu(\varepsilon)`) with the paper's transition correction
(:func:`stretchcap.capacitance.transition_area`: the transitions of length :math:`L_t`
strain by :math:`k = 0.5` times the gauge). The width only scales C0:

.. math:: C_0 = \epsilon_0\epsilon_r\,\frac{(L + 2L_t)\,w}{t}\,F(L + 2L_t, w, t)

with Palmer's fringe factor :math:`F` (:func:`stretchcap.geometry.palmer_fringe_factor`,
an upper bound; applied at rest, as ``stretchcap predict --fringe`` does). So a grid of
:math:`n_L \times n_w \times n_t \times n_e` geometries costs :math:`n_t n_e` laminate
solves and :math:`n_L n_t n_e` evaluations of Eq 5.

A built design's measured ratios (:class:`MeasuredRatios`, :mod:`stretchcap.design.measured`)
hold only for the thicknesses they were measured at, set ε_r from the measured C0 unless it
is given, and carry the analysis' bootstrap draws: every candidate then has bands
(``Candidate.bands``), the percentiles of its prediction over the draws.

The gauge factor is :math:`GF = (r(\varepsilon_s) - 1)/\varepsilon_s`; a linear readout
calibrated at rest and at the working strain :math:`\varepsilon_m` reads
:math:`\hat\varepsilon = \varepsilon_m (r - 1)/(r(\varepsilon_m) - 1)`, and its
strain-reading error is :math:`e_\mathrm{lin} = \max_{0\le\varepsilon\le\varepsilon_m}
|\hat\varepsilon - \varepsilon| / \varepsilon_m` (a fraction of full scale; ours).

How thickness and stack trade sensitivity against linearity
-----------------------------------------------------------
With Hencky ratios :math:`r = (1+\varepsilon)^{n(\varepsilon)}`, :math:`n = 1 - \nu_w + \nu_t`.
An isotropic incompressible sensor has :math:`n = 1`: GF = 1 and a perfectly linear
:math:`r`. Stiff electrodes with a low Poisson's ratio hold the width (low :math:`\nu_w`)
while the dielectric thins (high :math:`\nu_t`): :math:`n > 1`, GF > 1, and :math:`r`
curves upwards — more sensitivity, more nonlinearity. A thicker dielectric carries more of
the stack's stiffness, so the electrodes restrain it less: :math:`\nu_w` rises,
:math:`\nu_t` falls (the paper's double-thickness sensor), GF drops towards 1 and the
readout becomes more linear; thicker or stiffer electrodes do the opposite. A ratio that
drifts with strain (the paper's :math:`\nu_w` 0.30 → 0.39) bends :math:`r` back and reduces
the error. In-plane size changes only C0 (and, through the transition share of short
sensors, slightly lowers GF): area buys C0 and with it ΔC per strain at a fixed GF.
:func:`tradeoff` gives GF and :math:`e_\mathrm{lin}` for every thickness pair
(:func:`stretchcap.report.plot_tradeoff` draws them).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from stretchcap import capacitance, paper
from stretchcap.design.measured import MeasuredRatios, RatioDraw
from stretchcap.errors import StretchcapError
from stretchcap.geometry import EPSILON_0, palmer_fringe_factor
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W, NuLike
from stretchcap.stats import percentile_band

__all__ = [
    "Requirements",
    "Candidate",
    "DesignResult",
    "InfeasibleDesign",
    "MeasuredRatios",
    "RatioDraw",
    "RatioSource",
    "design",
    "standard_eps_r",
    "stack_ratios",
    "predict_candidate",
    "tradeoff",
    "FLAT_FRONT",
    "front_span_note",
    "pareto_mask",
]

RatioPair = tuple[NuLike, NuLike]
RatioSource = Any
"""A :class:`stretchcap.laminate.Stack`, :class:`MeasuredRatios` (a built design's measured
curves with their bootstrap draws), a pair (ν_w, ν_t) of Hencky curves, or a callable
``f(thickness, electrode_thickness) -> (ν_w, ν_t)`` [m → -]."""

_BAND_KEYS = {  # Candidate.bands key → its JSON name and the factor to the field's unit
    "c0": ("c0_pf", 1e12),
    "gauge_factor": ("gauge_factor", 1.0),
    "sensitivity": ("sensitivity_pf", 1e12),
    "strain_error_linear": ("strain_error_linear", 1.0),
    "capacitance": ("capacitance_pf", 1e12),
}


def standard_eps_r(fringe: bool = True) -> float:
    """ε_r that gives the paper's standard sensor C0 = 50 pF (with Palmer's factor if ``fringe``).

    Over the stretchable area (gauge plus our 5 mm transitions), as the virtual lab chooses
    it (there without the fringe factor) [-].
    """
    length = paper.STANDARD_LENGTH + 2 * paper.TRANSITION_LENGTH
    w, t = paper.STANDARD_WIDTH, paper.STANDARD_THICKNESS
    factor = palmer_fringe_factor(length, w, t) if fringe else 1.0
    return paper.STANDARD_C0 * t / (EPSILON_0 * length * w * factor)


def _grid_size(bounds: tuple[float, float], step: float) -> float:
    """About how many points :func:`_grid` gives (inf when the bounds are not finite); the
    bounds' own checks come with the grid."""
    lo, hi = (float(v) for v in bounds)
    span = (hi - lo) / step if np.isfinite(lo) and np.isfinite(hi) else np.inf
    return max(span, 0.0) + 2


def _grid(bounds: tuple[float, float], step: float, name: str) -> np.ndarray:
    lo, hi = (float(v) for v in bounds)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= hi):
        raise StretchcapError(f"{name}: need 0 < low <= high (got {lo * 1e3:g}:{hi * 1e3:g} mm)")
    n = int(np.floor((hi - lo) / step + 1e-9)) + 1
    return np.unique(np.round(np.append(lo + step * np.arange(n), hi), 9))  # whole nm


@dataclass(frozen=True)
class Requirements:
    """What the sensor must do (SI: m, F; strain as a fraction).

    Attributes
    ----------
    c0_range : (float, float)
        Allowed capacitance at rest [F].
    max_strain : float
        Working strain ε_m: the readout's full scale [-] (1.5 = 150 %).
    length_range, width_range : (float, float)
        Bounds of the gauge length and the electrode width [m].
    thicknesses, electrode_thicknesses : sequence of float
        Dielectric and electrode thicknesses that can be made [m].
    min_sensitivity : float, optional
        Smallest ΔC per strain at ``sensitivity_strain`` [F per unit strain].
    min_gauge_factor : float, optional
        Smallest GF at ``sensitivity_strain`` [-].
    max_linearity_error : float, optional
        Largest strain-reading error of a linear readout, as a fraction of full scale [-].
    sensitivity_strain : float, optional
        Strain at which ΔC per strain and GF are taken [-]; ``max_strain`` when omitted.
    eps_r : float, optional
        Relative permittivity of the dielectric [-]; :func:`standard_eps_r` when omitted.
    tab_length, transition_length : float
        At each end [m] (ours: 15 and 5 mm).
    transition_factor : float
        Transition strain as a share of the gauge strain [-] (paper: 0.5).
    fringe : bool
        Palmer's fringe factor on C0.
    length_step, width_step : float
        Steps of the grids [m].
    """

    c0_range: tuple[float, float]
    max_strain: float = paper.MAX_STRAIN
    length_range: tuple[float, float] = (20e-3, 120e-3)
    width_range: tuple[float, float] = (3e-3, 15e-3)
    thicknesses: Sequence[float] = (
        paper.HALF_THICKNESS,
        paper.STANDARD_THICKNESS,
        paper.DOUBLE_THICKNESS,
    )
    electrode_thicknesses: Sequence[float] = (paper.ELECTRODE_THICKNESS,)
    min_sensitivity: float | None = None
    min_gauge_factor: float | None = None
    max_linearity_error: float | None = None
    sensitivity_strain: float | None = None
    eps_r: float | None = None
    tab_length: float = paper.TAB_LENGTH
    transition_length: float = paper.TRANSITION_LENGTH
    transition_factor: float = paper.TRANSITION_FACTOR
    fringe: bool = True
    length_step: float = paper.DESIGN_LENGTH_STEP
    width_step: float = paper.DESIGN_WIDTH_STEP

    def __post_init__(self) -> None:
        lo, hi = self.c0_range
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi):
            raise StretchcapError(f"c0 range {lo * 1e12:g}:{hi * 1e12:g} pF: need 0 <= low <= high")
        if not (np.isfinite(self.max_strain) and 0 < self.max_strain < 4):
            raise StretchcapError(f"max strain {self.max_strain!r} must be in (0, 4)")
        for name in ("thicknesses", "electrode_thicknesses"):
            values = tuple(float(v) for v in getattr(self, name))
            if not values or not all(np.isfinite(v) and v > 0 for v in values):
                shown = ", ".join(f"{v * 1e3:g}" for v in values) or "none"
                raise StretchcapError(f"{name}: need positive values in mm (got {shown} mm)")
            object.__setattr__(self, name, values)
        n = (
            _grid_size(self.length_range, self.length_step)
            * _grid_size(self.width_range, self.width_step)
            * len(self.thicknesses)
            * len(self.electrode_thicknesses)
        )
        if n > paper.MAX_DESIGN_GEOMETRIES:
            (l_lo, l_hi), (w_lo, w_hi) = self.length_range, self.width_range
            raise StretchcapError(
                f"length {l_lo * 1e3:g}:{l_hi * 1e3:g} mm, width {w_lo * 1e3:g}:{w_hi * 1e3:g} mm, "
                f"{len(self.thicknesses)} thickness(es) and {len(self.electrode_thicknesses)} "
                f"electrode thickness(es): {n:.3g} geometries (limit "
                f"{paper.MAX_DESIGN_GEOMETRIES}); narrow the ranges"
            )
        s = self.strain_for_sensitivity
        if not 0 < s <= self.max_strain:
            raise StretchcapError(f"sensitivity strain {s!r} must be in (0, max strain]")

    @property
    def strain_for_sensitivity(self) -> float:
        return self.max_strain if self.sensitivity_strain is None else self.sensitivity_strain

    @property
    def permittivity(self) -> float:
        return standard_eps_r(self.fringe) if self.eps_r is None else float(self.eps_r)

    def lengths(self) -> np.ndarray:
        return _grid(self.length_range, self.length_step, "length")

    def widths(self) -> np.ndarray:
        return _grid(self.width_range, self.width_step, "width")

    def to_dict(self) -> dict[str, Any]:
        """The requirements in the field's units (mm, pF, fractions), for files and JSON."""
        mm, pf = 1e3, 1e12
        out: dict[str, Any] = {
            "c0_pf": [self.c0_range[0] * pf, self.c0_range[1] * pf],
            "max_strain": self.max_strain,
            "sensitivity_strain": self.strain_for_sensitivity,
            "length_mm": [v * mm for v in self.length_range],
            "width_mm": [v * mm for v in self.width_range],
            "thickness_mm": [v * mm for v in self.thicknesses],
            "electrode_thickness_mm": [v * mm for v in self.electrode_thicknesses],
            "min_sensitivity_pf": None
            if self.min_sensitivity is None
            else self.min_sensitivity * pf,
            "min_gauge_factor": self.min_gauge_factor,
            "max_linearity_error": self.max_linearity_error,
            "eps_r": self.permittivity,
            "tab_length_mm": self.tab_length * mm,
            "transition_length_mm": self.transition_length * mm,
            "fringe": self.fringe,
        }
        return out


@dataclass(frozen=True)
class Candidate:
    """One sensor design with its prediction (SI).

    Attributes
    ----------
    length, width, thickness, electrode_thickness, tab_length, transition_length : float
        Gauge length, width, dielectric and electrode thickness, tab and transition length
        at each end [m].
    eps_r : float
        Relative permittivity [-].
    c0 : float
        Predicted capacitance of the stretchable area at rest [F].
    gauge_factor : float
        (C/C0 − 1)/ε at the sensitivity strain [-].
    sensitivity : float
        ΔC per strain at the sensitivity strain [F per unit strain].
    strain_error_linear : float
        Largest strain-reading error of a linear readout, fraction of full scale [-].
    strain, capacitance : ndarray
        Predicted C(ε) [-, F].
    nu_w, nu_t : ndarray
        The Hencky ratios behind it at ``strain`` [-].
    violations : tuple of str
        The requirements it breaks (empty on the front).
    bands : dict
        Where the ratios carry bootstrap draws (:class:`MeasuredRatios`): ``c0``,
        ``gauge_factor``, ``sensitivity``, ``strain_error_linear`` → (lower, upper) and
        ``capacitance`` → (lower, upper) arrays on ``strain``, SI; empty without a band.
    """

    length: float
    width: float
    thickness: float
    electrode_thickness: float
    tab_length: float
    transition_length: float
    eps_r: float
    c0: float
    gauge_factor: float
    sensitivity: float
    strain_error_linear: float
    strain: np.ndarray = field(repr=False)
    capacitance: np.ndarray = field(repr=False)
    nu_w: np.ndarray = field(repr=False)
    nu_t: np.ndarray = field(repr=False)
    violations: tuple[str, ...] = ()
    bands: Mapping[str, tuple[Any, Any]] = field(default_factory=dict, repr=False)

    @property
    def active_area(self) -> float:
        """(L + 2 L_t) w [m²]."""
        return (self.length + 2 * self.transition_length) * self.width

    def to_dict(self) -> dict[str, Any]:
        """Field units: mm, pF, mm²; curves as lists; bands as ``<key>_lower``/``_upper``."""
        out = {
            "length_mm": self.length * 1e3,
            "width_mm": self.width * 1e3,
            "thickness_mm": self.thickness * 1e3,
            "electrode_thickness_mm": self.electrode_thickness * 1e3,
            "tab_length_mm": self.tab_length * 1e3,
            "transition_length_mm": self.transition_length * 1e3,
            "eps_r": self.eps_r,
            "active_area_mm2": self.active_area * 1e6,
            "c0_pf": self.c0 * 1e12,
            "gauge_factor": self.gauge_factor,
            "sensitivity_pf": self.sensitivity * 1e12,
            "strain_error_linear": self.strain_error_linear,
            "violations": list(self.violations),
            "strain": self.strain.tolist(),
            "capacitance_pf": (self.capacitance * 1e12).tolist(),
            "nu_w": self.nu_w.tolist(),
            "nu_t": self.nu_t.tolist(),
        }
        for key, (low, high) in self.bands.items():
            name, scale = _BAND_KEYS[key]
            for side, value in (("lower", low), ("upper", high)):
                v = np.asarray(value, dtype=float) * scale
                out[f"{name}_{side}"] = v.tolist() if v.ndim else float(v)
        return out


@dataclass(frozen=True)
class DesignResult:
    """The Pareto front (smallest area first), what the search covered and notes on it."""

    requirements: Requirements
    candidates: tuple[Candidate, ...]
    n_geometries: int
    n_feasible: int
    notes: tuple[str, ...] = ()


class InfeasibleDesign(StretchcapError):
    """No geometry meets the requirements; ``nearest`` are the closest, with what each breaks."""

    def __init__(
        self, message: str, nearest: Sequence[Candidate], notes: Sequence[str] = ()
    ) -> None:
        super().__init__(message)
        self.nearest = tuple(nearest)
        self.notes = tuple(notes)


# ---------------------------------------------------------------------------------------------
# ratios: once per (dielectric thickness, electrode thickness)


def stack_ratios(stack: Any, thickness: float, electrode_thickness: float, strain: Any):
    """Hencky (ν_w, ν_t) of ``stack`` with the given thicknesses, solved once on ``strain``.

    Every non-dielectric layer gets ``electrode_thickness`` [m], the dielectric
    ``thickness`` [m]. Returns two callables of strain (linear interpolation of the solve on
    the grid ``strain`` [-], which should reach the largest strain needed).
    """
    from stretchcap.laminate import Layer, Stack, solve

    layers = tuple(
        Layer(
            layer.name,
            thickness if layer.dielectric else electrode_thickness,
            layer.material,
            layer.dielectric,
        )
        for layer in stack.layers
    )
    grid = np.asarray(strain, dtype=float)
    res = solve(Stack(layers), grid)
    nu_w, nu_t = res.nu_w.copy(), res.nu_t.copy()

    def interp(values: np.ndarray) -> Callable[[Any], Any]:
        return lambda eps: np.interp(eps, grid, values)

    return interp(nu_w), interp(nu_t)


def _ratio_lookup(source: RatioSource, strain: np.ndarray) -> Callable[[float, float], RatioPair]:
    from stretchcap.laminate import Stack

    if source is None:
        return lambda t, te: (PAPER_NU_W, PAPER_NU_T)
    if isinstance(source, Stack):
        return lambda t, te: stack_ratios(source, t, te, strain)
    if isinstance(source, MeasuredRatios):

        def measured(t: float, te: float) -> RatioPair:
            source.check_thickness(t, te)
            return source.pair

        return measured
    if callable(source):
        return source
    if isinstance(source, Sequence) and len(source) == 2:
        pair = (source[0], source[1])
        return lambda t, te: pair
    raise StretchcapError(
        f"ratios: expected a Stack, a (nu_w, nu_t) pair or a callable (got {type(source).__name__})"
    )


def _ratio_curve(
    req: Requirements, length: float, pair: RatioPair, strain: np.ndarray
) -> np.ndarray:
    """C/C0 at ``strain`` by Eq 5 with ν(ε) and the transition correction [-]."""
    return np.asarray(
        capacitance.transition_area(
            strain,
            1.0,
            length,
            req.transition_length,
            model="empirical",
            transition_factor=req.transition_factor,
            nu_w=pair[0],
            nu_t=pair[1],
        )
    )


def _linearity(strain: np.ndarray, ratio: np.ndarray) -> np.ndarray:
    """Strain error of the endpoint-line readout, as a fraction of full scale (last axis)."""
    span = ratio[..., -1:] - 1.0
    read = strain[-1] * (ratio - 1.0) / span
    return np.max(np.abs(read - strain), axis=-1) / strain[-1]


# ---------------------------------------------------------------------------------------------
# the search


@dataclass
class _Table:
    """Every geometry of the grid as flat arrays (SI)."""

    length: np.ndarray
    width: np.ndarray
    thickness: np.ndarray
    electrode: np.ndarray
    c0: np.ndarray
    gf: np.ndarray
    sensitivity: np.ndarray
    linearity: np.ndarray
    curve_index: np.ndarray  # into the (L, t, te) curves
    curves: np.ndarray  # C/C0, (n_curves, n_strain)
    pairs: list[RatioPair]
    pair_index: np.ndarray  # of each curve, into pairs


def _evaluate(req: Requirements, ratios: RatioSource) -> tuple[_Table, np.ndarray]:
    strain = np.linspace(0.0, req.max_strain, paper.DESIGN_STRAIN_POINTS)
    es = req.strain_for_sensitivity
    if not np.any(np.isclose(strain, es)):
        strain = np.sort(np.append(strain, es))
    i_s = int(np.argmin(np.abs(strain - es)))
    lookup = _ratio_lookup(ratios, strain)
    lengths, widths = req.lengths(), req.widths()
    eps_r = req.permittivity
    stretch = lengths + 2 * req.transition_length
    rows: dict[str, list[np.ndarray]] = {k: [] for k in ("L", "w", "t", "te", "c0", "ci")}
    curves, pairs, pair_index = [], [], []
    for t in req.thicknesses:
        for te in req.electrode_thicknesses:
            pairs.append(lookup(t, te))  # the ratios, once per thickness pair
            for length in lengths:
                pair_index.append(len(pairs) - 1)
                curves.append(_ratio_curve(req, float(length), pairs[-1], strain))
            fringe = np.array(
                [
                    [palmer_fringe_factor(s, w, t) if req.fringe else 1.0 for w in widths]
                    for s in stretch
                ]
            )
            c0 = EPSILON_0 * eps_r * stretch[:, None] * widths[None, :] / t * fringe
            first = len(curves) - lengths.size
            for key, value in (
                ("L", np.broadcast_to(lengths[:, None], c0.shape)),
                ("w", np.broadcast_to(widths[None, :], c0.shape)),
                ("t", np.full(c0.shape, t)),
                ("te", np.full(c0.shape, te)),
                ("c0", c0),
                ("ci", np.broadcast_to(first + np.arange(lengths.size)[:, None], c0.shape)),
            ):
                rows[key].append(np.ravel(value))
    curve_arr = np.array(curves)
    gf_curve = (curve_arr[:, i_s] - 1.0) / strain[i_s]
    lin_curve = _linearity(strain, curve_arr)
    ci = np.concatenate(rows["ci"])
    c0 = np.concatenate(rows["c0"])
    table = _Table(
        length=np.concatenate(rows["L"]),
        width=np.concatenate(rows["w"]),
        thickness=np.concatenate(rows["t"]),
        electrode=np.concatenate(rows["te"]),
        c0=c0,
        gf=gf_curve[ci],
        sensitivity=gf_curve[ci] * c0,
        linearity=lin_curve[ci],
        curve_index=ci,
        curves=curve_arr,
        pairs=pairs,
        pair_index=np.array(pair_index),
    )
    return table, strain


def _shortfalls(req: Requirements, tab: _Table) -> dict[str, np.ndarray]:
    """Per requirement, how far each geometry misses it (relative; 0 where it is met)."""
    lo, hi = req.c0_range
    out = {
        "c0": np.maximum(lo - tab.c0, 0) / max(lo, 1e-30)
        + np.maximum(tab.c0 - hi, 0) / max(hi, 1e-30)
    }
    if req.min_sensitivity is not None:
        out["sensitivity"] = np.maximum(req.min_sensitivity - tab.sensitivity, 0) / max(
            req.min_sensitivity, 1e-30
        )
    if req.min_gauge_factor is not None:
        out["gauge_factor"] = np.maximum(req.min_gauge_factor - tab.gf, 0) / req.min_gauge_factor
    if req.max_linearity_error is not None:
        out["linearity"] = np.maximum(tab.linearity - req.max_linearity_error, 0) / max(
            req.max_linearity_error, 1e-12
        )
    return out


def _describe(name: str, req: Requirements, tab: _Table, i: int) -> str:
    lo, hi = req.c0_range
    if name == "c0":
        return f"C0 {tab.c0[i] * 1e12:.1f} pF outside {lo * 1e12:g}:{hi * 1e12:g} pF"
    if name == "sensitivity":
        assert req.min_sensitivity is not None
        return (
            f"sensitivity {tab.sensitivity[i] * 1e12:.1f} pF/strain < "
            f"{req.min_sensitivity * 1e12:g}"
        )
    if name == "gauge_factor":
        return f"GF {tab.gf[i]:.3f} < {req.min_gauge_factor:g}"
    return f"linearity error {tab.linearity[i]:.4f} > {req.max_linearity_error:g}"


def pareto_mask(
    objectives: np.ndarray, chunk: int = 1024, rtol: float = paper.PARETO_TIE_RTOL
) -> np.ndarray:
    """Non-dominated rows of ``objectives`` (n, k), every column minimised.

    A row is dominated when another is no worse in every column and better in one. Values
    of a column that agree to ``rtol`` of the column's largest magnitude count as equal
    (equal areas of different length and width differ by float rounding): a row is then
    dominated by one no worse in every column so rounded and better in one, or, where the
    rounded rows are equal, by one that dominates it exactly. That is a strict partial
    order (no two rows dominate each other) and every exactly dominated row is dominated
    in it, so the front is exactly non-dominated too; exact duplicates are all kept.
    """
    obj = np.asarray(objectives, dtype=float)
    scale = np.max(np.abs(obj), axis=0, initial=0.0) if obj.size else np.ones(obj.shape[1:])
    scale = np.where(scale > 0, scale, 1.0)
    snap = np.round(obj / scale / rtol) if rtol > 0 else obj
    keep = np.ones(len(obj), dtype=bool)
    for start in range(0, len(obj), chunk):
        block, sblock = obj[start : start + chunk, None, :], snap[start : start + chunk, None, :]
        le = np.all(snap[None] <= sblock, axis=2)
        lt = np.any(snap[None] < sblock, axis=2)
        tie = np.all(snap[None] == sblock, axis=2)
        exact = np.all(obj[None] <= block, axis=2) & np.any(obj[None] < block, axis=2)
        keep[start : start + chunk] = ~np.any((le & lt) | (tie & exact), axis=1)
    return keep


FLAT_FRONT = "span less than"
"""The words of :func:`front_span_note` that mark a flat front (the --serve page finds it)."""


def front_span_note(objectives: np.ndarray, names: Sequence[str]) -> str | None:
    """A note when the front spans less than :data:`paper.PARETO_FLAT_SPAN` of each
    objective's magnitude (its candidates are then one design in practice); None else."""
    obj = np.asarray(objectives, dtype=float)
    if len(obj) < 2:
        return None
    mag = np.max(np.abs(obj), axis=0)
    span = np.where(mag > 0, (obj.max(axis=0) - obj.min(axis=0)) / np.where(mag > 0, mag, 1), 0)
    if np.any(span >= paper.PARETO_FLAT_SPAN):
        return None
    parts = ", ".join(f"{n} {100 * v:.2g} %" for n, v in zip(names, span, strict=True))
    return (
        f"the front's {len(obj)} candidates {FLAT_FRONT} "
        f"{100 * paper.PARETO_FLAT_SPAN:g} % in every objective ({parts}): in practice "
        "one design, pick by what the objectives leave out"
    )


def _candidate(req: Requirements, tab: _Table, strain: np.ndarray, i: int, why=()) -> Candidate:
    ci = int(tab.curve_index[i])
    pair = tab.pairs[int(tab.pair_index[ci])]
    return Candidate(
        length=float(tab.length[i]),
        width=float(tab.width[i]),
        thickness=float(tab.thickness[i]),
        electrode_thickness=float(tab.electrode[i]),
        tab_length=req.tab_length,
        transition_length=req.transition_length,
        eps_r=req.permittivity,
        c0=float(tab.c0[i]),
        gauge_factor=float(tab.gf[i]),
        sensitivity=float(tab.sensitivity[i]),
        strain_error_linear=float(tab.linearity[i]),
        strain=strain,
        capacitance=tab.c0[i] * tab.curves[ci],
        nu_w=_nu(pair[0], strain),
        nu_t=_nu(pair[1], strain),
        violations=tuple(why),
    )


def _nu(nu: NuLike, strain: np.ndarray) -> np.ndarray:
    from stretchcap.poisson import as_curve

    return np.asarray(as_curve(nu)(strain), dtype=float) * np.ones_like(strain)


# ---------------------------------------------------------------------------------------------
# measured ratios: their permittivity, notes and bands


def _prepare(req: Requirements, ratios: RatioSource) -> tuple[Requirements, tuple[str, ...]]:
    """The requirements with measured ratios' ε_r filled in (unless given), and the notes."""
    if not isinstance(ratios, MeasuredRatios):
        return req, ()
    for t in req.thicknesses:
        for te in req.electrode_thicknesses:
            ratios.check_thickness(t, te)
    notes = list(ratios.notes)
    if req.eps_r is None:
        req = replace(req, eps_r=ratios.eps_r(req.fringe))
        notes.append(
            f"eps_r {req.eps_r:.4g}: from the measured C0 {ratios.c0 * 1e12:.4g} pF of design "
            f"{ratios.design!r} at its geometry"
            + (" (with Palmer's fringe factor)" if req.fringe else "")
        )
    if req.max_strain > ratios.max_strain * (1 + 1e-3):
        notes.append(
            f"the ratios of design {ratios.design!r} were measured up to "
            f"{ratios.max_strain:.3g}; extrapolated to the working strain {req.max_strain:g}"
        )
    if not ratios.banded:
        notes.append(
            f"no bands: design {ratios.design!r} comes with {len(ratios.draws)} bootstrap "
            f"draws (a band needs {paper.DESIGN_MIN_BAND_DRAWS})"
        )
    return req, tuple(notes)


def _with_bands(
    req: Requirements, ratios: RatioSource, c0_measured: bool, cands: Sequence[Candidate]
) -> list[Candidate]:
    """``cands`` with the bands of measured ratios' bootstrap draws (the candidates' C0 scaled
    by each draw's measured C0 where ε_r comes from it), or as they are."""
    if not (isinstance(ratios, MeasuredRatios) and ratios.banded and cands):
        return list(cands)
    strain = cands[0].strain
    i_s = int(np.argmin(np.abs(strain - req.strain_for_sensitivity)))
    pairs = ratios.draw_pairs()
    scale = ratios.c0_scale() if c0_measured else np.ones(len(pairs))
    curves = {  # C/C0 of every draw, once per gauge length
        length: np.array([_ratio_curve(req, length, p, strain) for p in pairs])
        for length in sorted({c.length for c in cands})
    }
    level = paper.DESIGN_BAND_LEVEL
    out = []
    for c in cands:
        r = curves[c.length]
        c0 = c.c0 * scale
        gf = (r[:, i_s] - 1.0) / strain[i_s]
        stats = {
            "c0": c0,
            "gauge_factor": gf,
            "sensitivity": gf * c0,
            "strain_error_linear": _linearity(strain, r),
            "capacitance": c0[:, None] * r,
        }
        if not c0_measured:
            del stats["c0"]
        out.append(replace(c, bands={k: percentile_band(v, level) for k, v in stats.items()}))
    return out


def design(requirements: Requirements, ratios: RatioSource = None) -> DesignResult:
    """The Pareto front of the geometries that meet ``requirements``.

    Parameters
    ----------
    requirements : Requirements
    ratios : Stack, MeasuredRatios, (ν_w, ν_t) or callable, optional
        The stack (laminate model, solved once per thickness pair); a measured design's
        ratios (only its thicknesses; its C0 sets ε_r unless given; its bootstrap draws give
        the candidates bands); Hencky curves (the same for every thickness); or
        ``f(thickness, electrode_thickness) -> (ν_w, ν_t)`` [m → -]. The paper's
        standard-sensor lines when omitted.

    Returns
    -------
    DesignResult
        The non-dominated feasible candidates, smallest active area first.

    Raises
    ------
    InfeasibleDesign
        When no geometry meets the requirements: the message names the nearest candidates
        and what each breaks.
    StretchcapError
        Measured ratios and a thickness they were not measured at.
    """
    req, notes = _prepare(requirements, ratios)
    c0_measured = isinstance(ratios, MeasuredRatios) and requirements.eps_r is None
    tab, strain = _evaluate(req, ratios)
    short = _shortfalls(req, tab)
    total = np.sum(np.stack(list(short.values())), axis=0)
    feasible = np.flatnonzero(total == 0)
    if feasible.size == 0:
        order = np.argsort(total, kind="stable")[: paper.DESIGN_NEAREST]
        nearest = []
        for i in order:
            why = [_describe(n, req, tab, int(i)) for n, v in short.items() if v[i] > 0]
            nearest.append(_candidate(req, tab, strain, int(i), why))
        text = "; ".join(
            f"{c.length * 1e3:g} x {c.width * 1e3:g} x {c.thickness * 1e3:g} mm: "
            + ", ".join(c.violations)
            for c in nearest
        )
        raise InfeasibleDesign(
            f"no design of the {total.size} geometries meets the requirements; nearest: {text}",
            _with_bands(req, ratios, c0_measured, nearest),
            notes,
        )
    area = (tab.length + 2 * req.transition_length) * tab.width
    obj = np.column_stack([area, -tab.sensitivity, tab.linearity])[feasible]
    front = feasible[pareto_mask(obj)]
    front = front[np.lexsort((tab.linearity[front], -tab.sensitivity[front], area[front]))]
    cands = [_candidate(req, tab, strain, int(i)) for i in front]
    names = ("active area", "ΔC/ε", "linear readout error")
    flat = front_span_note(np.column_stack([area, tab.sensitivity, tab.linearity])[front], names)
    return DesignResult(
        requirements=req,
        candidates=tuple(_with_bands(req, ratios, c0_measured, cands)),
        n_geometries=int(total.size),
        n_feasible=int(feasible.size),
        notes=notes + ((flat,) if flat else ()),
    )


def predict_candidate(
    requirements: Requirements,
    length: float,
    width: float,
    thickness: float,
    electrode_thickness: float | None = None,
    ratios: RatioSource = None,
) -> Candidate:
    """The prediction for one geometry [m] under ``requirements`` (its bounds ignored).

    With :class:`MeasuredRatios` the electrode thickness defaults to the measured one, and
    the candidate carries its bands.
    """
    if electrode_thickness is not None:
        te = electrode_thickness
    elif isinstance(ratios, MeasuredRatios):
        te = ratios.electrode_thickness
    else:
        te = paper.ELECTRODE_THICKNESS
    one = replace(
        requirements,
        length_range=(length, length),
        width_range=(width, width),
        thicknesses=(thickness,),
        electrode_thicknesses=(te,),
    )
    one, _ = _prepare(one, ratios)
    tab, strain = _evaluate(one, ratios)
    why = [_describe(n, one, tab, 0) for n, v in _shortfalls(one, tab).items() if v[0] > 0]
    cand = _candidate(one, tab, strain, 0, why)
    c0_measured = isinstance(ratios, MeasuredRatios) and requirements.eps_r is None
    return _with_bands(one, ratios, c0_measured, [cand])[0]


def tradeoff(
    requirements: Requirements, ratios: RatioSource = None
) -> Mapping[tuple[float, float], tuple[float, float]]:
    """GF and linearity error of the standard length per (thickness, electrode thickness) [m]."""
    out = {}
    for t in requirements.thicknesses:
        for te in requirements.electrode_thicknesses:
            c = predict_candidate(
                requirements, paper.STANDARD_LENGTH, paper.STANDARD_WIDTH, t, te, ratios
            )
            out[(t, te)] = (c.gauge_factor, c.strain_error_linear)
    return out
