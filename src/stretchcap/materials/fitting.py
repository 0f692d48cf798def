"""Fitting a strain-energy model to uniaxial data (optionally with lateral strains)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from stretchcap.errors import StretchcapError
from stretchcap.materials.loading import check_stability, uniaxial
from stretchcap.materials.models import Material
from stretchcap.materials.registry import MODELS, FitModel

__all__ = ["FitResult", "fit"]


@dataclass(frozen=True)
class FitResult:
    """Result of :func:`fit`.

    Attributes
    ----------
    model : str
    parameters, stderr : dict
        Fitted values and standard errors from the Jacobian (moduli [Pa]).
    median_relative_error : float
        Median of ``|P_fit − P| / |P|`` over the points with P ≠ 0 [-].
    max_relative_error : float
    lateral_rms : float or None
        RMS error of the lateral strain when lateral strains were fitted [-].
    stable : bool
        Drucker-stable up to ``stability_checked_to`` (2× the largest fitted stretch).
    stability_limit : float
        Largest stretch up to which every checked mode is stable [-].
    stability_checked_to : float
    n_points : int
    success : bool
    message : str
    """

    model: str
    parameters: dict[str, float]
    stderr: dict[str, float]
    median_relative_error: float
    max_relative_error: float
    lateral_rms: float | None
    stable: bool
    stability_limit: float
    stability_checked_to: float
    n_points: int
    success: bool
    message: str

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _validate_series(name: str, values: Any, n: int | None = None) -> np.ndarray:
    arr = np.asarray(values, dtype=float).ravel()
    if n is not None and arr.size != n:
        raise StretchcapError(f"column {name!r}: {arr.size} values, expected {n}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise StretchcapError(f"column {name!r}: non-finite value at row {bad[0]}")
    return arr


def _standard_errors(jac: np.ndarray, s2: float, active: np.ndarray) -> np.ndarray:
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
    strain: Any,
    stress: Any,
    lateral_strain: Any = None,
    *,
    p0: Sequence[float] | None = None,
    stability_factor: float = 2.0,
) -> tuple[Material, FitResult]:
    """Fit a hyperelastic model to uniaxial nominal stress, optionally with lateral strains.

    Least squares (``scipy.optimize.least_squares``, trust-region reflective with bounds) on
    the relative stress error with a floor of 5 % of the largest stress, so that the small-
    strain points count as much as the large ones; measured lateral strains (which identify
    the compressibility) enter as a second block of residuals scaled by their own range.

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
        Initial parameters in the order of ``MODELS[model].names``.
    stability_factor : float
        Drucker stability is checked up to this times the largest fitted stretch.

    Returns
    -------
    material : Material
        The fitted model.
    result : FitResult
    """
    if model not in MODELS:
        raise StretchcapError(f"invalid model selection {model!r}; valid: {', '.join(MODELS)}")
    spec = MODELS[model]
    eps, p, lat = _fit_data(model, spec, strain, stress, lateral_strain)
    scale = float(np.max(np.abs(p)))
    x0, sx = _start(spec, eps, p, scale, p0)
    lower, upper = np.array(spec.lower), np.array(spec.upper)
    sol = least_squares(
        _residuals(spec, eps, p, lat, scale),
        np.clip(x0, lower, upper),
        bounds=(lower, upper),
        x_scale=sx,
    )
    return _fit_result(model, spec, sol, eps, p, lat, stability_factor)


def _fit_data(
    model: str, spec: FitModel, strain: Any, stress: Any, lateral_strain: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The validated strain, stress and lateral strain of :func:`fit`, refused with the column."""
    eps = _validate_series("strain", strain)
    p = _validate_series("stress", stress, eps.size)
    lat = (
        None
        if lateral_strain is None
        else _validate_series("lateral_strain", lateral_strain, eps.size)
    )
    if spec.needs_lateral and lat is None:
        raise StretchcapError(
            f"model {model!r} has a Poisson's ratio that axial data cannot identify: "
            "give lateral strains"
        )
    n_par = len(spec.names)
    if eps.size < n_par + 1:
        raise StretchcapError(
            f"column 'strain': {eps.size} points are too few to fit {n_par} parameters of {model!r}"
        )
    steps = np.diff(eps)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise StretchcapError(
            f"column 'strain' must increase strictly: row {i} has {eps[i]:.6g} after {eps[i - 1]:.6g}"
        )
    if np.any(eps <= -1):
        raise StretchcapError(f"column 'strain': value {eps.min():.6g} <= -1")
    if not float(np.max(np.abs(p))) > 0:
        raise StretchcapError("column 'stress': all values are zero")
    return eps, p, lat


def _start(
    spec: FitModel, eps: np.ndarray, p: np.ndarray, scale: float, p0: Sequence[float] | None
) -> tuple[np.ndarray, np.ndarray]:
    """Initial parameters (from the small-strain slope: μ0 ≈ E/3) and their scales."""
    small = eps > 0
    mu0 = float(np.median(p[small][:5] / eps[small][:5])) / 3 if small.any() else scale / 3
    x0 = np.asarray(p0, dtype=float) if p0 is not None else spec.guess(abs(mu0) or scale)
    sx = np.where(np.abs(x0) > 0, np.abs(x0), 1.0)
    return x0, sx


def _residuals(
    spec: FitModel, eps: np.ndarray, p: np.ndarray, lat: np.ndarray | None, scale: float
) -> Callable[[np.ndarray], np.ndarray]:
    """Relative stress residuals (floor 5 % of the largest stress), then lateral strains."""
    weight = 1 / (np.abs(p) + 0.05 * scale)
    lat_scale = None if lat is None else max(float(np.max(np.abs(lat))), 1e-3)

    def residuals(x):
        try:
            mat = spec.build(x)
            resp = uniaxial(mat, eps)
        except StretchcapError:
            return np.full(eps.size + (0 if lat is None else eps.size), 1e3)
        r = (resp.nominal_stress - p) * weight
        if lat is not None:
            r = np.concatenate([r, (resp.lateral_strain - lat) / lat_scale])
        return np.nan_to_num(r, nan=1e3, posinf=1e3, neginf=-1e3)

    return residuals


def _fit_result(
    model: str,
    spec: FitModel,
    sol: Any,
    eps: np.ndarray,
    p: np.ndarray,
    lat: np.ndarray | None,
    stability_factor: float,
) -> tuple[Material, FitResult]:
    """The fitted material and its :class:`FitResult` from the least-squares solution."""
    n_par = len(spec.names)
    material = spec.build(sol.x)
    resp = uniaxial(material, eps)
    nz = p != 0
    rel = np.abs(resp.nominal_stress[nz] - p[nz]) / np.abs(p[nz])
    dof = max(sol.fun.size - n_par, 1)
    s2 = 2 * sol.cost / dof
    err = _standard_errors(sol.jac, s2, sol.active_mask)
    check_to = stability_factor * float(1 + eps.max())
    stable, limit = check_stability(material, check_to)
    lat_rms = None if lat is None else float(np.sqrt(np.mean((resp.lateral_strain - lat) ** 2)))
    result = FitResult(
        model=model,
        parameters=dict(zip(spec.names, map(float, sol.x), strict=True)),
        stderr=dict(zip(spec.names, map(float, err), strict=True)),
        median_relative_error=float(np.median(rel)),
        max_relative_error=float(np.max(rel)),
        lateral_rms=lat_rms,
        stable=bool(stable),
        stability_limit=float(limit),
        stability_checked_to=check_to,
        n_points=int(eps.size),
        success=bool(sol.success),
        message=str(sol.message),
    )
    return material, result
