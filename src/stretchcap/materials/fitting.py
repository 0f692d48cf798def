"""Fitting a strain-energy model to one or several loading modes (optionally with lateral
strains): multi-start least squares, flags for parameters on a bound and failed fits."""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from stretchcap import paper
from stretchcap._arrays import FloatArray
from stretchcap.errors import ConvergenceError, StretchcapError, StretchcapWarning
from stretchcap.materials.loading import MODES, loading_mode, stability_by_mode
from stretchcap.materials.models import Material
from stretchcap.materials.registry import MODELS, FitModel, Parameter

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["FitResult", "fit", "fit_modes", "FIT_FLAGS"]

FIT_FLAGS = {
    "parameter-at-bound": "a fitted parameter ended on (or within 1e-6 of the range of) a bound",
    "not-converged": "the best least-squares run stopped without meeting its tolerances",
    "ill-determined": "a parameter's standard error exceeds its value (|σ/θ| > 1), or the data "
    "do not identify it (rank-deficient Jacobian): the simpler model of the family is suggested",
    "extrapolated:<mode>": "the loading mode was not in the data: its stress and stability are "
    "the model's prediction, up to the largest stretch fitted in any mode",
}
"""The flags a :class:`FitResult` may carry, with what each means (``extrapolated:<mode>``
once per mode that was not fitted: ``extrapolated:equibiaxial``)."""


class _Solution(Protocol):
    """The parts of :func:`scipy.optimize.least_squares`'s result read here (scipy ships no
    types): the parameters, half the sum of squared residuals, the residuals, the Jacobian,
    the bound each parameter ended on (−1, 0 or 1) and the optimiser's verdict."""

    x: FloatArray
    cost: float
    fun: FloatArray
    jac: FloatArray
    active_mask: NDArray[np.int_]
    status: int
    message: str
    success: bool


@dataclass(frozen=True)
class FitResult:
    """Result of :func:`fit` and :func:`fit_modes`.

    Attributes
    ----------
    model : str
    modes : list of str
        The fitted loading modes.
    parameters, stderr : dict
        Fitted values and standard errors from the Jacobian (moduli [Pa]).
    median_relative_error : float or dict
        Median of ``|P_fit − P| / |P|`` over the points with P ≠ 0 [-]: a number for one
        mode, mode → number for several.
    median_relative_error_by_mode : dict
        Mode → median relative error [-], always a mapping.
    max_relative_error : float
        Largest relative error over every fitted point [-].
    lateral_rms : float or None
        RMS error of the lateral strain when lateral strains were fitted [-].
    stable : bool
        Drucker-stable in uniaxial, equibiaxial and pure-shear tension (and uniaxial
        compression, the counterpart of equibiaxial tension) over ``stability_range``: in
        every mode, fitted or not.
    stability_limit : float
        Largest stretch up to which every checked mode is stable [-].
    stability_by_mode : dict
        Mode → the largest stretch up to which that mode is stable [-].
    stability_range : dict
        Mode → the stretch it was checked to [-]: a fitted mode to its data's largest
        stretch, every other mode to the largest stretch fitted in any mode (the same
        largest principal stretch); ``stretch_range`` for every mode when given.
    stability_checked_to : float
        The largest stretch of ``stability_range`` [-].
    extrapolated : dict
        Mode not in the data → ``{"stretch": λ, "nominal_stress": P [Pa]}``: the model's
        prediction at the end of that mode's range (each also flagged
        ``extrapolated:<mode>``).
    simpler_model : str or None
        The simpler model of the family, suggested when the fit is ``ill-determined``.
    n_points : int
    cost : float
        Half the sum of squared (weighted, relative) residuals of the best start.
    starts : int
        Least-squares starts tried (the first from the registry's guess or ``p0``).
    seed : int
        Seed of the random starts.
    flags : list of str
        Keys of :data:`FIT_FLAGS` that apply (``parameter-at-bound``, ``not-converged``,
        ``ill-determined``, ``extrapolated:<mode>``).
    success : bool
        The optimiser's verdict (and not ``not-converged``); an ill-determined or
        extrapolated fit may succeed: read ``flags``.
    message : str
    """

    model: str
    modes: list[str]
    parameters: dict[str, float]
    stderr: dict[str, float]
    median_relative_error: float | dict[str, float]
    median_relative_error_by_mode: dict[str, float]
    max_relative_error: float
    lateral_rms: float | None
    stable: bool
    stability_limit: float
    stability_by_mode: dict[str, float]
    stability_range: dict[str, float]
    stability_checked_to: float
    extrapolated: dict[str, dict[str, float]]
    simpler_model: str | None
    n_points: int
    cost: float
    starts: int
    seed: int
    flags: list[str]
    success: bool
    message: str

    def to_dict(self) -> dict[str, object]:
        return dataclasses.asdict(self)

    def to_dataframe(self) -> pd.DataFrame:
        """The fitted parameters as a :class:`pandas.DataFrame`: ``value`` and ``stderr``
        in SI (moduli [Pa]), one row per parameter."""
        import pandas as pd

        names = list(self.parameters)
        return pd.DataFrame(
            {
                "value": [self.parameters[k] for k in names],
                "stderr": [self.stderr.get(k, float("nan")) for k in names],
            },
            index=pd.Index(names, name="parameter"),
        )

    def _repr_html_(self) -> str:
        from stretchcap._output import html_table

        error = self.median_relative_error
        text = error if isinstance(error, dict) else {"": error}
        lines = [
            "median relative error: " + ", ".join(f"{k} {v:.2%}".strip() for k, v in text.items()),
            f"stable: {self.stable}; flags: {', '.join(self.flags) or 'none'}",
        ]
        return html_table(f"{self.model} fit ({', '.join(self.modes)})", self.to_dataframe(), lines)


@dataclass(frozen=True)
class _Block:
    """One loading mode's data: stretch λ, nominal stress P [Pa], lateral strain, weight."""

    mode: str
    stretch: FloatArray
    stress: FloatArray
    lateral: FloatArray | None
    weight: float


def _validate_series(name: str, values: ArrayLike | None, n: int | None = None) -> FloatArray:
    """A column as a flat float array: ``n`` values when given, all finite (None is refused)."""
    arr = np.asarray(values, dtype=float).ravel()
    if n is not None and arr.size != n:
        raise StretchcapError(f"column {name!r}: {arr.size} values, expected {n}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise StretchcapError(f"column {name!r}: non-finite value at row {bad[0]}")
    return arr


def _standard_errors(jac: FloatArray, s2: float, active: NDArray[np.int_]) -> FloatArray:
    """Standard errors s √diag((JᵀJ)⁻¹); NaN for parameters at a bound and for all of
    them where JᵀJ is rank deficient (a parameter the data do not identify), instead of
    the tiny numbers a pseudo-inverse would give there."""
    free = active == 0
    err = np.full(jac.shape[1], np.nan)
    j = jac[:, free]
    if j.shape[1] == 0 or np.linalg.matrix_rank(j) < j.shape[1]:
        return err
    cov = np.linalg.inv(j.T @ j) * s2
    err[free] = np.sqrt(np.clip(np.diag(cov), 0, None))
    return err


def fit(
    model: str,
    strain: ArrayLike,
    stress: ArrayLike,
    lateral_strain: ArrayLike | None = None,
    *,
    p0: Sequence[float] | None = None,
    stretch_range: float | None = None,
    starts: int | None = None,
    seed: int = paper.SEED,
) -> tuple[Material, FitResult]:
    """Fit a hyperelastic model to uniaxial nominal stress, optionally with lateral strains.

    The uniaxial case of :func:`fit_modes`; see there for the method.

    Parameters
    ----------
    model : str
        A key of :data:`MODELS`: ``neo-hookean``, ``mooney-rivlin``, ``yeoh``, ``ogden1`` …
        ``ogden3``, ``compressible-neo-hookean``, ``hyperfoam``, ``blatz-ko``. The ones with
        a Poisson's ratio need ``lateral_strain``.
    strain : array_like
        Engineering strain [-], strictly increasing.
    stress : array_like
        Nominal stress [Pa].
    lateral_strain : array_like, optional
        Engineering lateral strain λ2 − 1 [-] at the same points.
    p0 : sequence of float, optional
        Initial parameters in the order of ``MODELS[model].names`` (the first start).
    stretch_range : float, optional
        The largest stretch λ over which stability is stated, in every mode; default the
        data's largest stretch (see :func:`fit_modes`).
    starts : int, optional
        Least-squares starts; default :data:`~stretchcap.paper.FIT_STARTS` for models with
        more than two parameters, else 1.
    seed : int
        Seed of the random starts.

    Returns
    -------
    material : Material
        The fitted model.
    result : FitResult
    """
    eps = _validate_series("strain", strain)
    data = {"uniaxial": (1 + eps, stress, lateral_strain)}
    return fit_modes(model, data, p0=p0, stretch_range=stretch_range, starts=starts, seed=seed)


def fit_modes(
    model: str,
    data: Mapping[str, Sequence[ArrayLike | None]],
    *,
    weights: Mapping[str, float] | None = None,
    p0: Sequence[float] | None = None,
    stretch_range: float | None = None,
    starts: int | None = None,
    seed: int = paper.SEED,
) -> tuple[Material, FitResult]:
    """Fit a hyperelastic model jointly to uniaxial, equibiaxial and pure-shear data.

    Least squares (``scipy.optimize.least_squares``, trust-region reflective with bounds) on
    the relative stress error with a floor of :data:`~stretchcap.paper.FIT_STRESS_FLOOR` of
    each mode's largest stress, so that the small-strain points count as much as the large
    ones; each mode's block is scaled by √(weight / points) so that a mode's weight, not its
    number of points, sets its share. Measured lateral strains (uniaxial only: they identify
    the compressibility) enter as a further block scaled by their own range. Models with more
    than two parameters are started ``starts`` times (the guess, then random starts drawn
    with ``seed``: moduli within ±:data:`~stretchcap.paper.FIT_START_MODULUS` × the
    small-strain μ0, α within ±:data:`~stretchcap.paper.FIT_START_ALPHA`) and the lowest
    cost wins. A parameter ending on a bound, a best run that did not converge, or a
    parameter whose standard error exceeds its value (``ill-determined``) is flagged
    (:data:`FIT_FLAGS`) and warned about (``UserWarning``).

    Where the fit holds: Drucker stability is checked in uniaxial, equibiaxial and pure
    shear, each fitted mode to its data's largest stretch, every other mode to the largest
    stretch fitted in any mode (or all to ``stretch_range``). A mode not in the data is
    flagged ``extrapolated:<mode>`` with the model's stress at the end of its range: a fit
    to one mode says little about the others (a uniaxial-only Ogden-3 of Treloar misses
    his equibiaxial stress by orders of magnitude).

    Parameters
    ----------
    model : str
        A key of :data:`MODELS`.
    data : mapping
        Mode (``uniaxial``, ``equibiaxial``, ``pure-shear``) → ``(stretch, stress)`` or
        ``(stretch, stress, lateral_strain)``: stretch λ [-] strictly increasing, nominal
        stress [Pa], lateral engineering strain [-] (uniaxial only; None for none).
    weights : mapping, optional
        Mode → weight (default 1 each).
    p0, stretch_range, starts, seed
        As in :func:`fit`.

    Returns
    -------
    material : Material
    result : FitResult
    """
    if model not in MODELS:
        raise StretchcapError(f"invalid model selection {model!r}; valid: {', '.join(MODELS)}")
    spec = MODELS[model]
    blocks = _blocks(model, spec, data, weights or {})
    n_starts = starts if starts is not None else (paper.FIT_STARTS if len(spec.names) > 2 else 1)
    if n_starts < 1:
        raise StretchcapError(f"starts must be >= 1 (got {n_starts})")
    ranges = _stability_ranges(blocks, stretch_range)
    residuals = _residuals(spec, blocks)
    mu0 = _mu0(blocks)
    bounds = (spec.lower, spec.upper)

    def solve(x0: FloatArray, max_nfev: int | None) -> _Solution:
        sx = np.where(np.abs(x0) > 0, np.abs(x0), 1.0)
        sol: _Solution = least_squares(residuals, x0, bounds=bounds, x_scale=sx, max_nfev=max_nfev)
        try:
            spec.build(sol.x)
        except StretchcapError:  # it left the model's domain: never the answer
            sol.cost = np.inf
        return sol

    # a short run from every start, then the three lowest polished to convergence
    short = 40 * len(spec.names) if n_starts > 1 else None
    runs = sorted((solve(x0, short) for x0 in _starts(spec, mu0, p0, n_starts, seed)), key=_cost)
    polish = 300 * len(spec.names)
    best = min((solve(r.x, polish) for r in runs[:3]) if n_starts > 1 else runs[:1], key=_cost)
    if not np.isfinite(best.cost):
        raise ConvergenceError(f"{model}: no start ended inside the model's domain")
    return _fit_result(model, spec, best, blocks, ranges, n_starts, seed)


def _cost(sol: _Solution) -> float:
    return float(sol.cost)


def _stability_ranges(blocks: list[_Block], stretch_range: float | None) -> dict[str, float]:
    """Mode → the stretch its stability is stated to: the fitted modes' largest stretches,
    the largest of them for the other modes; ``stretch_range`` for all when given."""
    if stretch_range is not None:
        value = float(stretch_range)
        if not (np.isfinite(value) and value > 1):
            raise StretchcapError(f"stretch range must be a stretch λ > 1 (got {stretch_range})")
        return dict.fromkeys(MODES, value)
    fitted: dict[str, float] = {}
    for b in blocks:
        fitted[b.mode] = max(fitted.get(b.mode, 0.0), float(b.stretch.max()))
    top = max(fitted.values())
    return {m: fitted.get(m, top) for m in MODES}


def _extrapolated(
    material: Material, blocks: list[_Block], ranges: Mapping[str, float]
) -> dict[str, dict[str, float]]:
    """Every mode not in the data → its stretch range's end and the predicted stress there."""
    fitted = {b.mode for b in blocks}
    out: dict[str, dict[str, float]] = {}
    for mode in MODES:
        if mode in fitted:
            continue
        lam = ranges[mode]
        try:
            with np.errstate(all="ignore"):
                stress = float(loading_mode(material, mode, np.array([lam]))[1][0])
        except ConvergenceError:
            stress = float("nan")
        out[mode] = {"stretch": float(lam), "nominal_stress": stress}
    return out


def _ill_determined(
    model: str, spec: FitModel, sol: _Solution, stderr: FloatArray
) -> tuple[list[str], str | None]:
    """``ill-determined`` when a free parameter's ``|σ/θ| > 1`` or the data do not identify it
    (NaN standard error off the bounds); warned about once with the simpler model."""
    free = sol.active_mask == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(stderr) / np.abs(sol.x)
    bad = free & ~(ratio <= paper.FIT_ILL_DETERMINED_RATIO)
    if not np.any(bad):
        return [], None
    names = [n for n, b in zip(spec.names, bad, strict=True) if b]
    simpler = spec.simpler
    hint = f"; try the simpler {simpler!r}" if simpler else ""
    warnings.warn(
        f"fit: {model} is ill-determined: the standard error of {', '.join(names)} exceeds "
        f"its value (or the data do not identify it){hint}",
        category=StretchcapWarning,
        stacklevel=4,
    )
    return ["ill-determined"], simpler


def _blocks(
    model: str,
    spec: FitModel,
    data: Mapping[str, Sequence[ArrayLike | None]],
    weights: Mapping[str, float],
) -> list[_Block]:
    """The validated blocks of :func:`fit_modes`, refused with the mode and column."""
    if not data:
        raise StretchcapError("no loading mode to fit")
    unknown = (set(data) | set(weights)) - set(MODES)
    if unknown:
        raise StretchcapError(
            f"invalid loading mode {sorted(unknown)[0]!r}; valid: {', '.join(MODES)}"
        )
    blocks = [
        _block(model, spec, mode, v, float(weights.get(mode, 1.0))) for mode, v in data.items()
    ]
    n_points = sum(b.stretch.size for b in blocks)
    n_par = len(spec.names)
    if n_points < n_par + 1:
        raise StretchcapError(
            f"column 'strain': {n_points} points are too few to fit {n_par} parameters of {model!r}"
        )
    has_lateral = any(b.lateral is not None for b in blocks)
    if spec.needs_lateral and not has_lateral:
        raise StretchcapError(
            f"model {model!r} has a Poisson's ratio that axial data cannot identify: "
            "give lateral strains"
        )
    return blocks


def _block(
    model: str, spec: FitModel, mode: str, values: Sequence[ArrayLike | None], weight: float
) -> _Block:
    """One mode's validated data."""
    if len(values) not in (2, 3):
        raise StretchcapError(f"{mode}: give (stretch, stress) or (stretch, stress, lateral)")
    lam = _validate_series(f"{mode} stretch", values[0])
    p = _validate_series(f"{mode} stress", values[1], lam.size)
    raw_lat = values[2] if len(values) == 3 else None
    lat = None if raw_lat is None else _validate_series("lateral_strain", raw_lat, lam.size)
    if lat is not None and mode != "uniaxial":
        raise StretchcapError(f"{mode}: lateral strains are fitted in uniaxial tension only")
    if lam.size == 0:
        raise StretchcapError(f"{mode}: no data points")
    steps = np.diff(lam)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise StretchcapError(
            f"column 'strain' must increase strictly: {mode} row {i} has strain "
            f"{lam[i] - 1:.6g} after {lam[i - 1] - 1:.6g}"
        )
    if np.any(lam <= 0):
        raise StretchcapError(f"column 'strain': {mode} value {lam.min() - 1:.6g} <= -1")
    if not float(np.max(np.abs(p))) > 0:
        raise StretchcapError(f"column 'stress': all {mode} values are zero")
    if not (np.isfinite(weight) and weight > 0):
        raise StretchcapError(f"weight of {mode} must be > 0 (got {weight})")
    return _Block(mode, lam, p, lat, weight)


def _mu0(blocks: list[_Block]) -> float:
    """Initial shear modulus from the small-strain slope of the first block (μ0 ≈ E/3) [Pa]."""
    b = blocks[0]
    eps, p = b.stretch - 1, b.stress
    small = eps > 0
    scale = float(np.max(np.abs(p)))
    mu0 = float(np.median(p[small][:5] / eps[small][:5])) / 3 if small.any() else scale / 3
    return abs(mu0) or scale


def _starts(
    spec: FitModel, mu0: float, p0: Sequence[float] | None, n: int, seed: int
) -> list[FloatArray]:
    """The first start (``p0`` or the guess) and ``n − 1`` random valid ones, clipped to bounds."""
    lower, upper = np.array(spec.lower), np.array(spec.upper)
    first = np.asarray(p0, dtype=float) if p0 is not None else spec.guess(mu0)
    out = [np.clip(first, lower, upper)]
    rng = np.random.default_rng(seed)
    tries = 0
    while len(out) < n and tries < 100 * n:
        tries += 1
        x = np.array([_draw(rng, p, mu0) for p in spec.parameters])
        x = np.clip(x, lower, upper)
        try:
            spec.build(x)
        except StretchcapError:
            continue
        out.append(x)
    return out


def _draw(rng: np.random.Generator, parameter: Parameter, mu0: float) -> float:
    """One random start value of a declared parameter."""
    lo, hi = parameter.bounds
    if parameter.unit == "Pa":
        m = paper.FIT_START_MODULUS * mu0
        return float(rng.uniform(max(lo, -m), min(hi, m)))
    if parameter.name.startswith("alpha"):
        a = paper.FIT_START_ALPHA
        return float(rng.choice([-1, 1]) * rng.uniform(0.1, a))
    return float(rng.uniform(max(lo, -0.5), min(hi, 0.45)))  # a Poisson's ratio


def _block_residual(mat: Material, b: _Block) -> FloatArray:
    """Weighted relative stress residuals of one block, then its lateral strains."""
    x, stress = loading_mode(mat, b.mode, b.stretch)
    scale = float(np.max(np.abs(b.stress)))
    share = np.sqrt(b.weight / b.stretch.size)
    r: FloatArray = (
        (stress - b.stress) / (np.abs(b.stress) + paper.FIT_STRESS_FLOOR * scale) * share
    )
    if b.lateral is not None:
        lat_scale = max(float(np.max(np.abs(b.lateral))), 1e-3)
        r = np.concatenate([r, (x - 1 - b.lateral) / lat_scale * share])
    return r


def _residuals(spec: FitModel, blocks: list[_Block]) -> Callable[[FloatArray], FloatArray]:
    """Residuals of every block, stacked; a large constant where the model is undefined."""
    size = sum(b.stretch.size * (1 if b.lateral is None else 2) for b in blocks)

    def residuals(x: FloatArray) -> FloatArray:
        try:
            mat = spec.build(x)
            with np.errstate(all="ignore"):
                r = np.concatenate([_block_residual(mat, b) for b in blocks])
        except StretchcapError:
            return np.full(size, 1e3)
        return np.nan_to_num(r, nan=1e3, posinf=1e3, neginf=-1e3)

    return residuals


def _flags(spec: FitModel, sol: _Solution) -> list[str]:
    """The :data:`FIT_FLAGS` of a least-squares solution, each warned about."""
    flags = []
    lower, upper = np.array(spec.lower), np.array(spec.upper)
    span = np.where(np.isfinite(upper - lower), upper - lower, 1.0)
    tol = paper.FIT_AT_BOUND_RTOL * span
    at = (sol.active_mask != 0) | (np.abs(sol.x - lower) <= tol) | (np.abs(upper - sol.x) <= tol)
    if np.any(at):
        names = [n for n, a in zip(spec.names, at, strict=True) if a]
        flags.append("parameter-at-bound")
        warnings.warn(
            f"fit: parameter(s) {', '.join(names)} ended on a bound",
            category=StretchcapWarning,
            stacklevel=4,
        )
    if sol.status <= 0:
        flags.append("not-converged")
        warnings.warn(
            f"fit did not converge: {sol.message}", category=StretchcapWarning, stacklevel=4
        )
    return flags


def _fit_result(
    model: str,
    spec: FitModel,
    sol: _Solution,
    blocks: list[_Block],
    ranges: dict[str, float],
    starts: int,
    seed: int,
) -> tuple[Material, FitResult]:
    """The fitted material and its :class:`FitResult` from the best least-squares solution."""
    material = spec.build(sol.x)
    errors: dict[str, float] = {}
    rel_all, lat_rms = [], None
    for b in blocks:
        x, stress = loading_mode(material, b.mode, b.stretch)
        nz = b.stress != 0
        rel = np.abs(stress[nz] - b.stress[nz]) / np.abs(b.stress[nz])
        errors[b.mode] = float(np.median(rel))
        rel_all.append(rel)
        if b.lateral is not None:
            lat_rms = float(np.sqrt(np.mean((x - 1 - b.lateral) ** 2)))
    dof = max(sol.fun.size - len(spec.names), 1)
    err = _standard_errors(sol.jac, 2 * sol.cost / dof, sol.active_mask)
    by_mode = stability_by_mode(material, ranges)
    checked = {**ranges, "uniaxial-compression": ranges["equibiaxial"]}
    stable = all(by_mode[m] >= checked[m] for m in by_mode)
    limit = min(by_mode.values())
    flags = _flags(spec, sol)
    ill, simpler = _ill_determined(model, spec, sol, err)
    extrapolated = _extrapolated(material, blocks, ranges)
    flags += ill + [f"extrapolated:{m}" for m in extrapolated]
    result = FitResult(
        model=model,
        modes=[b.mode for b in blocks],
        parameters=dict(zip(spec.names, map(float, sol.x), strict=True)),
        stderr=dict(zip(spec.names, map(float, err), strict=True)),
        median_relative_error=errors if len(errors) > 1 else next(iter(errors.values())),
        median_relative_error_by_mode=errors,
        max_relative_error=float(np.max(np.concatenate(rel_all))),
        lateral_rms=lat_rms,
        stable=bool(stable),
        stability_limit=float(limit),
        stability_by_mode=by_mode,
        stability_range=checked,
        stability_checked_to=max(ranges.values()),
        extrapolated=extrapolated,
        simpler_model=simpler,
        n_points=int(sum(b.stretch.size for b in blocks)),
        cost=float(sol.cost),
        starts=starts,
        seed=seed,
        flags=flags,
        success=bool(sol.success) and "not-converged" not in flags,
        message=str(sol.message),
    )
    return material, result
