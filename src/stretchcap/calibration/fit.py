r"""Calibration from capacitance against strain (``stretchcap calibrate``): the effective
exponent of Eq 5' by least squares, its bootstrap, the residuals' scatter within and between
trials, and one model per branch."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from typing import TypedDict, Unpack

import numpy as np
from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap._arrays import as_float_array, check_positive
from stretchcap.calibration.branches import BranchModels
from stretchcap.calibration.model import CalibratedModel
from stretchcap.errors import StretchcapError
from stretchcap.io._common import check_name
from stretchcap.io.model_file import BRANCHES
from stretchcap.poisson import PoissonCurve


class CalibrateOptions(TypedDict, total=False):
    """The options of :func:`calibrate` that :func:`calibrate_branches` passes on."""

    degree: int
    c0: float | None
    n_boot: int
    seed: int | None
    geometry: Mapping[str, float] | None
    inputs: Iterable[str | os.PathLike[str]]
    command: str | None
    recalibrate_every: int | None


def _exponent_design(strain: np.ndarray, degree: int, fit_c0: bool) -> np.ndarray:
    """Columns of Eq 5' linear in its unknowns: [1,] ln(1+ε)·ε^k for k = 0..degree."""
    x = np.log1p(strain)
    cols = [x * strain**k for k in range(degree + 1)]
    return np.column_stack(([np.ones_like(x)] if fit_c0 else []) + cols)


def _least_squares(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least-squares coefficients of X b = y (y may hold one column per right-hand side)."""
    out: np.ndarray = np.linalg.lstsq(X, y, rcond=None)[0]
    return out


def calibrate(
    strain: ArrayLike,
    capacitance: ArrayLike,
    degree: int = 1,
    c0: float | None = None,
    groups: ArrayLike | None = None,
    n_boot: int = paper.BOOTSTRAP_DRAWS,
    seed: int | None = paper.SEED,
    design: str = "calibrated",
    geometry: Mapping[str, float] | None = None,
    inputs: Iterable[str | os.PathLike[str]] = (),
    command: str | None = None,
    direction: ArrayLike | None = None,
    recalibrate_every: int | None = None,
) -> CalibratedModel:
    r"""Fit the effective exponent of Eq 5 to capacitance against strain → a calibrated model.

    Least squares on Eq 5', ln C = ln C0 + n(ε) ln(1+ε), n(ε) = Σ_k a_k ε^k, linear in
    (ln C0, a_0 … a_d) (with ``c0`` given, on ln(C/C0)): a relative residual. A reading's
    band comes from ``n_boot`` bootstrap refits, over the groups (trials, samples) when
    there are two or more, else over the residuals. ``residual_scatter`` is σ = √(Σr²/(n −
    p)); with 2+ ``groups`` the model carries ``trial_scatter``
    (:func:`stretchcap.stats.group_scatter`: a new trial's interval, the trials' drift).
    With ``direction`` holding both branches, ``branch="both"`` and one model per branch.

    Parameters
    ----------
    strain, capacitance : array_like
        Each reading's engineering strain [-] and capacitance [F].
    degree : int
        Degree d of the polynomial n(ε) (0: a constant exponent, the hyperelastic model).
    c0 : float, optional
        Capacitance at rest [F]; fitted when omitted.
    groups : array_like, optional
        A label per reading (trial, sample) for the bootstrap over groups.
    n_boot, seed : int
        Bootstrap refits (0: none; the band is the coefficients' covariance's) and the seed
        of their ``np.random.default_rng``.
    design, geometry, inputs, command, recalibrate_every
        As for :meth:`CalibratedModel.from_fit` (the last: the declared recalibration
        interval [trials]). ``direction``: ``"loading"``, ``"unloading"`` or ``""`` per reading.

    Returns
    -------
    CalibratedModel
        ``effective-exponent``: n(ε), a PoissonCurve with covariance, and C0, valid over the
        data's strain range.
    """
    check_name(design, "design")
    eps, c, degree = _checked_readings(strain, capacitance, degree, n_boot)
    fit_c0, labels = c0 is None, _group_codes(groups, eps.size)
    y = np.log(c) if fit_c0 else np.log(c / check_positive(c0, "c0"))
    X, coef, resid, exponent = _fit_exponent(eps, y, degree, fit_c0)
    k, c0_fit = int(fit_c0), float(np.exp(coef[0])) if c0 is None else float(c0)
    boot = _bootstrap(X, y, coef, resid, labels, n_boot, np.random.default_rng(seed))
    draws = [_draw(b, k) for b in boot]
    dof, directions = eps.size - X.shape[1], _directions(direction, eps.size)
    model = CalibratedModel.from_fit(
        design,
        "effective-exponent",
        c0_fit,
        {"exponent": exponent},
        (float(eps.min()), float(eps.max())),
        geometry=geometry,
        draws=draws or None,
        inputs=inputs,
        command=command,
        residual_scatter={"sigma": float(np.sqrt(resid @ resid / dof)), "dof": dof},
        branch=None if directions is None else _branch_of(directions),
        trial_scatter=_trial_scatter(resid, labels),
        recalibrate_every=recalibrate_every,
    )
    if directions is None or model.branch != "both":
        return model
    opts = CalibrateOptions(degree=degree, c0=c0, n_boot=n_boot, seed=seed, geometry=geometry)
    opts["recalibrate_every"] = recalibrate_every
    return _with_branches(model, eps, c, directions, groups, opts)


def _draw(coefficients: np.ndarray, k: int) -> dict[str, float | tuple[float, ...]]:
    """A bootstrap refit's coefficients (ln C0 first when ``k`` = 1) as a model file's draw."""
    exponent = tuple(float(v) for v in coefficients[k:])
    return {"exponent": exponent, **({"c0": float(np.exp(coefficients[0]))} if k else {})}


def _group_codes(groups: ArrayLike | None, n: int) -> np.ndarray | None:
    """Each reading's group as 0 … G − 1 in the order the groups first appear (None: none)."""
    if groups is None:
        return None
    import pandas as pd  # calibrating only

    codes = pd.factorize(np.asarray(groups).ravel())[0]
    if codes.size != n:
        raise StretchcapError(f"groups has {codes.size} labels for {n} readings")
    if (codes < 0).any():  # pandas codes a missing label (None, NaN) as −1
        i = int(np.flatnonzero(codes < 0)[0])
        raise StretchcapError(f"groups: reading {i} has no trial label (every reading needs one)")
    return codes


def _trial_scatter(resid: np.ndarray, labels: np.ndarray | None) -> dict[str, object] | None:
    """The model's ``trial_scatter`` from the fit's residuals (None: fewer than 2 groups,
    or no group with two readings)."""
    if labels is None or labels.max() < 1 or labels.max() + 1 >= resid.size:
        return None
    from stretchcap.stats import group_scatter

    gs = group_scatter(resid, labels)
    drift = None
    if np.isfinite(gs.drift):
        drift = {"per_trial": gs.drift, "stderr": gs.drift_stderr, "p_value": gs.drift_p}
    walk = None
    if gs.groups >= 4:
        from stretchcap.calibration.deployment import estimate_walk

        sizes = np.bincount(labels)
        means = np.bincount(labels, weights=resid) / sizes
        walk = estimate_walk(means, gs.within**2 * float(np.mean(1.0 / sizes)))
    return {
        "sigma_within": gs.within,
        "sigma_between": gs.between,
        "dof": gs.dof,
        "trials": gs.groups,
        "drift": drift,
        "random_walk": walk,
    }


def _with_branches(
    model: CalibratedModel,
    eps: np.ndarray,
    c: np.ndarray,
    labels: np.ndarray,
    groups: ArrayLike | None,
    options: CalibrateOptions,
) -> CalibratedModel:
    """``model`` with one model per branch (:func:`calibrate_branches`)."""
    both = calibrate_branches(eps, c, labels, groups=groups, design=model.design, **options)
    return model.with_branches(both.loading, both.unloading)


def calibrate_branches(
    strain: ArrayLike,
    capacitance: ArrayLike,
    direction: ArrayLike,
    groups: ArrayLike | None = None,
    design: str = "calibrated",
    **kwargs: Unpack[CalibrateOptions],
) -> BranchModels:
    """One :func:`calibrate` model per branch, as :class:`~stretchcap.calibration.BranchModels`.

    It lives beside :func:`calibrate`, which calls it for a model's branches (and which it
    calls for each branch).

    Parameters
    ----------
    strain, capacitance : array_like
        Readings [-], [F].
    direction : array_like of str
        ``"loading"`` or ``"unloading"`` per reading.
    groups : array_like, optional
        Trial labels (the bootstrap is over trials).
    design : str
        The models are named ``<design>-loading`` and ``<design>-unloading``.
    **kwargs
        Passed to :func:`calibrate` (``degree``, ``n_boot``, ...).
    """
    eps = as_float_array(strain, "strain").ravel()
    c = as_float_array(capacitance, "capacitance").ravel()
    d = np.asarray(direction).ravel()
    g = None if groups is None else np.asarray(groups).ravel()
    for name in BRANCHES:
        if not np.any(d == name):
            raise StretchcapError(f"no {name} readings to calibrate the {name} branch on")
    models = {}
    for name in BRANCHES:
        keep = d == name
        models[name] = calibrate(
            eps[keep],
            c[keep],
            groups=None if g is None else g[keep],
            design=f"{design}-{name}",
            **kwargs,
        )
    return BranchModels(models["loading"], models["unloading"])


def _directions(direction: ArrayLike | None, n: int) -> np.ndarray | None:
    """The branch labels of :func:`calibrate`, checked (None: none)."""
    if direction is None:
        return None
    d = np.asarray(direction).ravel().astype(str)
    if d.size != n:
        raise StretchcapError(f"direction has {d.size} labels for {n} readings")
    odd = ~np.isin(d, (*BRANCHES, ""))
    if odd.any():
        i = int(np.flatnonzero(odd)[0])
        raise StretchcapError(
            f"direction[{i}] = {str(d[i])!r}: expected 'loading', 'unloading' or '' (neither)"
        )
    return d


def _branch_of(labels: np.ndarray) -> str:
    present = [b for b in BRANCHES if np.any(labels == b)]
    return present[0] if len(present) == 1 else "both"


def _fit_exponent(
    eps: np.ndarray, y: np.ndarray, degree: int, fit_c0: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, PoissonCurve]:
    """Least squares on Eq 5': (design matrix, coefficients, residuals, n(ε) with covariance).

    ``y`` is ln C (``fit_c0``: the first coefficient is ln C0) or ln(C/C0).
    """
    X = _exponent_design(eps, degree, fit_c0)
    p = X.shape[1]
    if eps.size < p + 1 or np.linalg.matrix_rank(X) < p:
        raise StretchcapError(
            f"a degree-{degree} exponent{' and C0' if fit_c0 else ''} needs at least {p + 1} "
            f"readings at {p - int(fit_c0) + 1} or more distinct nonzero strains "
            f"(got {eps.size} readings, {np.unique(eps[eps != 0]).size} distinct nonzero strains)"
        )
    coef = _least_squares(X, y)
    resid = y - X @ coef
    s2 = float(resid @ resid) / (eps.size - p)
    cov = s2 * np.linalg.pinv(X.T @ X)
    k = int(fit_c0)
    exponent = PoissonCurve(
        tuple(coef[k:]),
        covariance=cov[k:, k:],
        strain_range=(float(eps.min()), float(eps.max())),
        n=int(eps.size),
    )
    lo, hi = float(eps.min()), float(eps.max())
    grid = np.linspace(lo, hi, 64)
    if not np.all(np.diff(np.asarray(exponent(grid)) * np.log1p(grid)) > 0):
        raise StretchcapError(
            f"the fitted capacitance does not rise with strain over {lo:.3g} to {hi:.3g}: "
            "strain could not be read back from it (check the capacitance and strain columns)"
        )
    return X, coef, resid, exponent


def _checked_readings(
    strain: ArrayLike, capacitance: ArrayLike, degree: int, n_boot: int
) -> tuple[np.ndarray, np.ndarray, int]:
    """(strain, capacitance, degree) of :func:`calibrate`, refused where out of range."""
    eps = as_float_array(strain, "strain").ravel()
    c = as_float_array(capacitance, "capacitance").ravel()
    if eps.shape != c.shape:
        raise StretchcapError(f"strain has {eps.size} values but capacitance has {c.size}")
    for name, v, ok in (("strain", eps, eps > -1), ("capacitance", c, c > 0)):
        bad = ~(np.isfinite(v) & ok)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            limit = "> -1" if name == "strain" else "> 0"
            raise StretchcapError(f"{name}[{i}] = {v[i]!r}: must be finite and {limit}")
    if int(degree) != degree or degree < 0:
        raise StretchcapError(f"degree = {degree!r}: must be a whole number >= 0")
    if n_boot < 0:
        raise StretchcapError(f"n_boot = {n_boot!r}: must be >= 0")
    return eps, c, int(degree)


def _bootstrap(
    X: np.ndarray,
    y: np.ndarray,
    coef: np.ndarray,
    resid: np.ndarray,
    labels: np.ndarray | None,
    n_boot: int,
    rng: np.random.Generator,
) -> np.ndarray:
    """Refitted coefficients, one row per resample: over groups if there are 2+, else residuals.

    Over groups, the groups are the units of :func:`stretchcap.stats.bootstrap` (the one
    bootstrap) and each resample is refitted on the rows of the groups drawn. Over
    residuals, the residuals of the fit are drawn as an (n, n_boot) index table, one column
    per resample, and all resamples are refitted in one least-squares call (the layout
    fixes which residuals a seed draws; ``stats.bootstrap`` draws one row per resample).

    Reference: B. Efron and R. J. Tibshirani, *An Introduction to the Bootstrap*, Chapman &
    Hall (1993), ch. 9 (regression: resampling cases or residuals), doi:10.1201/9780429246593.
    """
    if n_boot == 0:
        return np.empty((0, coef.size))
    from stretchcap.stats import bootstrap  # SciPy: only when calibrating

    if labels is None or labels.max() < 1:
        fitted = X @ coef
        ystar = fitted[:, None] + resid[rng.integers(0, y.size, size=(y.size, n_boot))]
        return _least_squares(X, ystar).T
    members = [np.flatnonzero(labels == g) for g in range(labels.max() + 1)]

    def refit(drawn: np.ndarray) -> np.ndarray:
        rows = np.concatenate([members[int(g)] for g in drawn])
        return _least_squares(X[rows], y[rows])

    result = bootstrap(np.arange(len(members)), refit, n_resamples=n_boot, rng=rng)
    return np.asarray(result.distribution).T
