r"""Poisson's ratios: Cauchy (Eq 2) and Hencky (Eq 3), and their fits against strain.

The paper defines, for an axial strain :math:`\varepsilon_L` and a lateral strain
:math:`\varepsilon_w` (or :math:`\varepsilon_t` in thickness),

.. math::
    \nu_w = -\varepsilon_w / \varepsilon_L                          \qquad (2)

    \nu_w = -\ln(1 + \varepsilon_w) / \ln(1 + \varepsilon_L)         \qquad (3)

Eq 2 is the linear-elastic (Cauchy) ratio, Eq 3 the hyperelastic (Hencky) one. Both are
secant definitions: ν(ε) relates the total lateral strain to the total axial strain, so
substituting a measured ν(ε) into the capacitance models is exact.

The paper reports for its standard sensor's dielectric (Hencky): ν_w rising from 0.30 at
0 % to 0.39 at 150 % strain, ν_t falling from 0.62 to 0.56, both linear
(:data:`PAPER_NU_W`, :data:`PAPER_NU_T`).

:func:`rule_of_mixtures` carries measured ν(ε) to another dielectric thickness by the layers'
volume fractions (the paper's Figure 3b).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal, SupportsFloat, TypedDict, overload

import numpy as np
from numpy.typing import ArrayLike

from stretchcap import paper
from stretchcap._arrays import FloatArray, Numeric, as_float_array, check_strain, like
from stretchcap.errors import StretchcapError

if TYPE_CHECKING:  # pandas is imported where a DataFrame is built: importing ν stays light
    import pandas as pd

__all__ = [
    "cauchy",
    "hencky",
    "lateral_strain",
    "lateral_stretch",
    "ratio_spread",
    "ratio_uncertainty",
    "ratio_series",
    "PoissonCurve",
    "PoissonCurveDict",
    "NuLike",
    "as_curve",
    "average_samples",
    "rule_of_mixtures",
    "PAPER_NU_W",
    "PAPER_NU_T",
]

Definition = Literal["hencky", "cauchy"]
_DEFINITIONS = ("hencky", "cauchy")


def _check_definition(definition: str) -> None:
    if definition not in _DEFINITIONS:
        raise StretchcapError(f"definition = {definition!r}: expected one of {_DEFINITIONS}")


def cauchy(axial_strain: ArrayLike, lateral_strain: ArrayLike) -> Numeric:
    """Linear-elastic Poisson's ratio, Eq 2: ν = −ε_lateral / ε_axial.

    Parameters
    ----------
    axial_strain, lateral_strain : numeric
        Engineering strains [-]. Zero axial strain gives NaN (the ratio is 0/0 there).
    """
    ea = check_strain(axial_strain, "axial_strain")
    el = check_strain(lateral_strain, "lateral_strain")
    with np.errstate(divide="ignore", invalid="ignore"):
        nu = np.where(ea != 0, -el / np.where(ea != 0, ea, 1.0), np.nan)
    return like(nu, axial_strain)


def hencky(axial_strain: ArrayLike, lateral_strain: ArrayLike) -> Numeric:
    """Hyperelastic (Hencky) Poisson's ratio, Eq 3: ν = −ln(1+ε_lateral) / ln(1+ε_axial).

    Parameters
    ----------
    axial_strain, lateral_strain : numeric
        Engineering strains [-]. Zero axial strain gives NaN.
    """
    ea = check_strain(axial_strain, "axial_strain")
    el = check_strain(lateral_strain, "lateral_strain")
    la = np.log1p(ea)
    with np.errstate(divide="ignore", invalid="ignore"):
        nu = np.where(la != 0, -np.log1p(el) / np.where(la != 0, la, 1.0), np.nan)
    return like(nu, axial_strain)


def ratio_uncertainty(
    axial_strain: ArrayLike,
    dimension: ArrayLike,
    u_dimension: ArrayLike,
    reference: float,
    u_reference: float,
    definition: Definition = "hencky",
) -> Numeric:
    r"""Standard uncertainty of ν from those of the gauged dimension and its reference.

    First-order propagation (GUM, JCGM 100:2008 §5.1) through Eq 3 or Eq 2 of the lateral
    strain w/w₀ − 1 of a dimension w against its reference w₀ (their errors independent),
    the axial strain taken as exact:

    .. math:: u(\nu_H) = \frac{\sqrt{(u_w/w)^2 + (u_{w_0}/w_0)^2}}{|\ln(1+\varepsilon)|},
              \qquad
              u(\nu_C) = \frac{\sqrt{u_w^2 + (w\,u_{w_0}/w_0)^2}}{w_0\,|\varepsilon|}

    Parameters
    ----------
    axial_strain : numeric
        Engineering strain [-]; zero gives NaN.
    dimension, u_dimension : numeric
        The dimension w and its standard uncertainty (any one length unit).
    reference, u_reference : float
        The reference w₀ (at rest) and its standard uncertainty (the same unit).
    definition : {"hencky", "cauchy"}

    Returns
    -------
    numeric
        u(ν) [-], of the kind of ``axial_strain``.
    """
    _check_definition(definition)
    ea = check_strain(axial_strain, "axial_strain")
    w = as_float_array(dimension, "dimension")
    uw = as_float_array(u_dimension, "u_dimension")
    w0, u0 = float(reference), float(u_reference)
    with np.errstate(divide="ignore", invalid="ignore"):
        if definition == "hencky":
            u = np.hypot(uw / w, u0 / w0) / np.abs(np.log1p(ea))
        else:
            u = np.hypot(uw, w * u0 / w0) / (w0 * np.abs(ea))
    return like(np.where(ea != 0, u, np.nan), axial_strain)


def ratio_spread(
    axial_strain: ArrayLike, lateral_strains: ArrayLike, definition: Definition = "hencky"
) -> np.ndarray:
    r"""Half the range of ν over alternative readings of each lateral strain.

    A systematic uncertainty of ν: where the lateral strain w/w₀ − 1 of one state has
    several readings of equal standing (the gauge's edge placed at several levels of its
    step, each applied to the dimension and its reference alike), ν is computed by Eq 3 or
    Eq 2 from each, and half the range of those values is returned:

    .. math:: u_\mathrm{sys}(\nu) = \tfrac12 \left(\max_j \nu(\varepsilon, e_j)
          - \min_j \nu(\varepsilon, e_j)\right)

    Parameters
    ----------
    axial_strain : array_like, shape (n,)
        Engineering strain of each state [-]; zero gives NaN.
    lateral_strains : array_like, shape (n, m)
        The ``m`` readings of each state's lateral strain [-] (NaN readings are ignored).
    definition : {"hencky", "cauchy"}

    Returns
    -------
    ndarray, shape (n,)
        Half range of ν [-]; NaN where fewer than two readings are finite.
    """
    _check_definition(definition)
    ea = np.asarray(check_strain(axial_strain, "axial_strain"), dtype=float).reshape(-1, 1)
    el = as_float_array(lateral_strains, "lateral_strains").reshape(ea.shape[0], -1)
    read = np.isfinite(el)
    ratio = hencky if definition == "hencky" else cauchy
    nu = np.asarray(ratio(np.broadcast_to(ea, el.shape), np.where(read, el, 0.0)), dtype=float)
    finite = read & np.isfinite(nu)
    lo = np.where(finite, nu, np.inf).min(axis=1)
    hi = np.where(finite, nu, -np.inf).max(axis=1)
    return np.where(finite.sum(axis=1) >= 2, 0.5 * (hi - lo), np.nan)


def lateral_strain(
    nu: ArrayLike, axial_strain: ArrayLike, definition: Definition = "hencky"
) -> Numeric:
    """Lateral strain from a Poisson's ratio and the axial strain (Eq 2 or 3 inverted).

    Hencky: ε_lat = (1 + ε)^(−ν) − 1; Cauchy: ε_lat = −ν ε.

    Parameters
    ----------
    nu : numeric
        Poisson's ratio [-] (same shape as ``axial_strain`` or scalar).
    axial_strain : numeric
        Engineering axial strain [-].
    definition : {"hencky", "cauchy"}

    Raises
    ------
    StretchcapError
        Where the lateral dimension would not be positive (Cauchy with ν ε ≥ 1).
    """
    _check_definition(definition)
    ea = check_strain(axial_strain, "axial_strain")
    n = as_float_array(nu, "nu")
    if definition == "hencky":
        el = np.expm1(-n * np.log1p(ea))
    else:
        el = -n * ea
        if np.any(el <= -1):
            i = int(np.flatnonzero(np.broadcast_to(el <= -1, el.shape).ravel())[0])
            raise StretchcapError(
                f"nu = {np.broadcast_to(n, el.shape).ravel()[i]!r} at strain "
                f"{np.broadcast_to(ea, el.shape).ravel()[i]!r}: the lateral dimension would be "
                "non-positive (Cauchy definition, nu * strain >= 1)"
            )
    return like(el, axial_strain)


def lateral_stretch(
    nu: ArrayLike, axial_strain: ArrayLike, definition: Definition = "hencky"
) -> Numeric:
    """Lateral stretch λ = 1 + ε_lat from ν and the axial strain (see :func:`lateral_strain`)."""
    el = lateral_strain(nu, axial_strain, definition)
    return like(1.0 + np.asarray(el), axial_strain)


def ratio_series(
    length: ArrayLike,
    lateral: ArrayLike,
    definition: Definition = "hencky",
    length0: float | None = None,
    lateral0: float | None = None,
) -> Numeric:
    """Poisson's ratio series from measured dimension series.

    Parameters
    ----------
    length : array_like
        Axial length (or the axial strain's reference-independent proxy, e.g. the
        clamp distance) at each measurement [m].
    lateral : array_like
        Width or thickness at the same instants [m].
    definition : {"hencky", "cauchy"}
    length0, lateral0 : float, optional
        Dimensions at rest; the first elements when omitted.

    Returns
    -------
    array_like
        ν at each instant; NaN where the axial strain is zero.
    """
    _check_definition(definition)
    L = as_float_array(length, "length")
    W = as_float_array(lateral, "lateral")
    if L.shape != W.shape:
        raise StretchcapError(f"length has shape {L.shape} but lateral has shape {W.shape}")
    if L.size == 0:
        raise StretchcapError("length and lateral are empty")
    L0 = float(L.ravel()[0]) if length0 is None else float(length0)
    W0 = float(W.ravel()[0]) if lateral0 is None else float(lateral0)
    if not (L0 > 0 and W0 > 0):
        raise StretchcapError(
            f"reference dimensions must be positive (length0={L0}, lateral0={W0})"
        )
    ea, el = L / L0 - 1.0, W / W0 - 1.0
    nu = hencky(ea, el) if definition == "hencky" else cauchy(ea, el)
    return like(nu, length)


class PoissonCurveDict(TypedDict):
    """A :class:`PoissonCurve` as JSON (:meth:`PoissonCurve.to_dict`): its fields, tuples
    and arrays as lists."""

    coefficients: list[float]
    stderr: list[float] | None
    covariance: list[list[float]] | None
    definition: Definition
    strain_range: list[float] | None
    n: int


@dataclass(frozen=True)
class PoissonCurve:
    """A Poisson's ratio as a polynomial of engineering strain, ν(ε) = Σ c_i ε^i.

    Parameters
    ----------
    coefficients : sequence of float
        Polynomial coefficients, constant first (``(0.30, 0.06)`` is 0.30 + 0.06 ε).
    covariance : ndarray, optional
        Covariance of the coefficients (from a fit).
    definition : {"hencky", "cauchy"}
        Which definition the ratio follows.
    strain_range : (float, float), optional
        Strain range of the data the curve was fitted to.
    n : int
        Number of points (or samples) behind the fit; 0 for a curve given by hand.
    """

    coefficients: tuple[float, ...]
    covariance: np.ndarray | None = field(default=None, compare=False, repr=False)
    definition: Definition = "hencky"
    strain_range: tuple[float, float] | None = None
    n: int = 0

    def __post_init__(self) -> None:
        raw = self.coefficients
        coefs = _floats(raw) if isinstance(raw, tuple | list) else _floats(np.atleast_1d(raw))
        if not coefs or not all(map(math.isfinite, coefs)):
            raise StretchcapError(f"coefficients = {self.coefficients!r} must be finite numbers")
        object.__setattr__(self, "coefficients", coefs)
        _check_definition(self.definition)

    # construction -------------------------------------------------------------------------
    @classmethod
    def constant(cls, nu: float, definition: Definition = "hencky") -> PoissonCurve:
        """A strain-independent ratio."""
        return cls((float(nu),), definition=definition)

    @classmethod
    def through(
        cls,
        point_a: tuple[float, float],
        point_b: tuple[float, float],
        definition: Definition = "hencky",
    ) -> PoissonCurve:
        """The straight line through two (strain, ν) points."""
        (e1, n1), (e2, n2) = point_a, point_b
        if e1 == e2:
            raise StretchcapError(f"points {point_a} and {point_b} have the same strain")
        slope = (n2 - n1) / (e2 - e1)
        return cls(
            (n1 - slope * e1, slope), definition=definition, strain_range=(min(e1, e2), max(e1, e2))
        )

    @classmethod
    def fit(
        cls,
        strain: ArrayLike,
        nu: ArrayLike,
        degree: int = 1,
        weights: ArrayLike | None = None,
        definition: Definition = "hencky",
    ) -> PoissonCurve:
        """Least-squares polynomial fit of measured (strain, ν) samples.

        ``degree`` 0 is a constant, 1 the paper's linear fit. NaN pairs are dropped (ν is
        0/0 at zero strain). The coefficients' covariance is the usual
        s²(XᵀWX)⁻¹ with s² the residual variance (see :mod:`stretchcap.stats`).
        """
        from stretchcap.stats import fit_polynomial

        x = as_float_array(strain, "strain").ravel()
        y = as_float_array(nu, "nu").ravel()
        if x.shape != y.shape:
            raise StretchcapError(f"strain has {x.size} values but nu has {y.size}")
        w = None if weights is None else as_float_array(weights, "weights").ravel()
        ok = (
            np.isfinite(x)
            & np.isfinite(y)
            & (np.ones_like(x, bool) if w is None else np.isfinite(w))
        )
        if int(ok.sum()) < degree + 2:
            raise StretchcapError(
                f"a degree-{degree} fit of nu needs at least {degree + 2} finite points, got {int(ok.sum())}"
            )
        res = fit_polynomial(x[ok], y[ok], degree, weights=None if w is None else w[ok])
        return cls(
            tuple(res.coefficients),
            covariance=res.covariance,
            definition=definition,
            strain_range=(float(x[ok].min()), float(x[ok].max())),
            n=int(ok.sum()),
        )

    # evaluation ---------------------------------------------------------------------------
    @property
    def is_constant(self) -> bool:
        """True when ν does not depend on strain."""
        return all(c == 0 for c in self.coefficients[1:])

    @property
    def stderr(self) -> tuple[float, ...] | None:
        """Standard errors of the coefficients, when the curve comes from a fit."""
        if self.covariance is None:
            return None
        return tuple(float(s) for s in np.sqrt(np.diag(self.covariance)))

    @overload
    def __call__(self, strain: float) -> float: ...
    @overload
    def __call__(self, strain: ArrayLike) -> Numeric: ...
    def __call__(self, strain: ArrayLike) -> Numeric:
        """ν at engineering strain ``strain`` [-]."""
        e = as_float_array(strain, "strain")
        return like(np.polynomial.polynomial.polyval(e, self.coefficients), strain)

    def derivative(self, strain: ArrayLike) -> Numeric:
        """dν/dε at ``strain``."""
        e = as_float_array(strain, "strain")
        d = (
            np.polynomial.polynomial.polyder(self.coefficients)
            if len(self.coefficients) > 1
            else [0.0]
        )
        return like(np.polynomial.polynomial.polyval(e, d), strain)

    def standard_error(self, strain: ArrayLike) -> Numeric:
        """Standard error of the fitted mean ν at ``strain`` (0 for a curve given by hand)."""
        e = as_float_array(strain, "strain")
        if self.covariance is None:
            return like(np.zeros_like(e), strain)
        X = np.vander(np.ravel(e), len(self.coefficients), increasing=True)
        var = np.einsum("ij,jk,ik->i", X, self.covariance, X)
        return like(np.sqrt(np.clip(var, 0, None)).reshape(e.shape), strain)

    def complement(self, total: float) -> PoissonCurve:
        """The ratio in the other direction from a fixed sum: K − ν(ε) (the paper's near
        incompressibility, ν_w + ν_t = K; K = 1 for an incompressible material)."""
        k = float(total)
        if not np.isfinite(k):
            raise StretchcapError(f"total = {total!r} must be finite")
        return PoissonCurve(
            (k - self.coefficients[0], *(-c for c in self.coefficients[1:])),
            definition=self.definition,
            strain_range=self.strain_range,
        )

    def with_coefficients(self, coefficients: Sequence[float]) -> PoissonCurve:
        """A copy with other coefficients (for bootstrap draws); no covariance."""
        return PoissonCurve(
            tuple(coefficients), definition=self.definition, strain_range=self.strain_range
        )

    def to_dict(self) -> PoissonCurveDict:
        """JSON-ready description."""
        return {
            "coefficients": list(self.coefficients),
            "stderr": None if self.stderr is None else list(self.stderr),
            "covariance": None if self.covariance is None else np.asarray(self.covariance).tolist(),
            "definition": self.definition,
            "strain_range": None if self.strain_range is None else list(self.strain_range),
            "n": self.n,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PoissonCurve:
        """Inverse of :meth:`to_dict` (``data`` as read from JSON: each field checked)."""
        try:
            cov = data.get("covariance")
            rng = data.get("strain_range")
            return cls(
                tuple(data["coefficients"]),
                covariance=None if cov is None else np.asarray(cov, float),
                definition=data.get("definition", "hencky"),
                strain_range=None if rng is None else (float(rng[0]), float(rng[1])),
                n=int(data.get("n", 0)),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise StretchcapError(f"not a Poisson curve: {data!r} ({exc})") from None


NuLike = PoissonCurve | float | Sequence[float] | Callable[[FloatArray], ArrayLike]
"""A Poisson's ratio as the models take it: a curve, a number, polynomial coefficients
(constant first) or a function ν(ε) of an array of strains."""


def _floats(values: Iterable[SupportsFloat | str]) -> tuple[float, ...]:
    """A sequence of numbers as a tuple of floats."""
    return tuple(float(c) for c in values)


def as_curve(nu: NuLike, name: str = "nu") -> PoissonCurve | Callable[[FloatArray], ArrayLike]:
    """Accept a PoissonCurve, a number, polynomial coefficients or a callable ν(ε)."""
    if isinstance(nu, PoissonCurve) or callable(nu):
        return nu
    try:
        if isinstance(nu, int | float):
            coefs: tuple[float, ...] = (float(nu),)
        elif isinstance(nu, tuple | list) and all(isinstance(c, int | float) for c in nu):
            coefs = _floats(nu)  # the common case, without NumPy: a model's draws are many
        else:
            coefs = _floats(np.atleast_1d(np.asarray(nu, dtype=float)))
    except (TypeError, ValueError):
        raise StretchcapError(
            f"{name} = {nu!r}: expected a number, coefficients or a PoissonCurve"
        ) from None
    return PoissonCurve(coefs)


def average_samples(
    samples: Sequence[tuple[ArrayLike, ArrayLike]], grid: ArrayLike
) -> pd.DataFrame:
    """Average n samples' ν(ε) on a common strain grid.

    Each sample's (strain, ν) series is interpolated linearly onto ``grid`` (no
    extrapolation: NaN outside a sample's own strain range), then the mean, the sample
    standard deviation (ddof = 1) and the number of samples contributing are taken at
    each grid strain.

    Parameters
    ----------
    samples : sequence of (strain, nu) pairs of arrays
    grid : array_like
        Strains to average on [-].

    Returns
    -------
    pandas.DataFrame
        Columns ``strain, mean, std, n``.
    """
    import pandas as pd

    g = as_float_array(grid, "grid").ravel()
    if not samples:
        raise StretchcapError("no samples to average")
    rows = []
    for i, (strain, nu) in enumerate(samples):
        x = as_float_array(strain, f"samples[{i}].strain").ravel()
        y = as_float_array(nu, f"samples[{i}].nu").ravel()
        ok = np.isfinite(x) & np.isfinite(y)
        x, y = x[ok], y[ok]
        if x.size < 2:
            rows.append(np.full(g.shape, np.nan))
            continue
        order = np.argsort(x)
        x, y = x[order], y[order]
        rows.append(np.interp(g, x, y, left=np.nan, right=np.nan))
    stack = np.vstack(rows)
    n = np.sum(np.isfinite(stack), axis=0)
    with warnings.catch_warnings():  # all-NaN columns are expected where no sample reaches
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(stack, axis=0)
        std = np.where(n > 1, np.nanstd(stack, axis=0, ddof=1), np.nan)
    return pd.DataFrame({"strain": g, "mean": mean, "std": std, "n": n})


def rule_of_mixtures(
    thickness: float,
    electrode_thickness: float,
    measured: Sequence[tuple[float, float, PoissonCurve]],
) -> PoissonCurve:
    """ν(ε) of a sensor of another dielectric thickness by the rule of mixtures.

    The rule of mixtures ν = ν_1 φ_1 + ν_2 φ_2 (the paper, refs 31-33) is linear in the
    dielectric's volume fraction φ = t/(t + 2 t_e) (the layers share length and width). With
    two or more measured thicknesses, each coefficient of the ν(ε) polynomial is fitted
    linearly in φ and evaluated at the new φ: interpolation between the measured
    thicknesses, extrapolation outside them. With one, that design's curve is returned.

    Parameters
    ----------
    thickness, electrode_thickness : float
        Dielectric and electrode thickness of the design to predict [m].
    measured : sequence of (thickness, electrode_thickness, PoissonCurve)
        Designs with measured ratios: their dielectric and electrode thickness [m] and ν(ε).

    Returns
    -------
    PoissonCurve
        In the definition of the first measured curve.

    Raises
    ------
    StretchcapError
        ``measured`` is empty.
    """
    if not measured:
        raise StretchcapError("rule_of_mixtures: no measured design to extrapolate from")
    phi = [t / (t + 2 * te) for t, te, _ in measured]
    target = thickness / (thickness + 2 * electrode_thickness)
    if len(set(np.round(phi, 6))) < 2:
        return measured[0][2]
    m = max(len(c.coefficients) for *_, c in measured)
    coefs = np.array([np.pad(c.coefficients, (0, m - len(c.coefficients))) for *_, c in measured])
    out = [float(np.polyval(np.polyfit(phi, coefs[:, k], 1), target)) for k in range(m)]
    return PoissonCurve(tuple(out), definition=measured[0][2].definition)


PAPER_NU_W = PoissonCurve.through(*paper.NU_W_POINTS)
"""Hencky ν_w of the standard sensor's dielectric reported by the paper: 0.30 → 0.39, linear."""

PAPER_NU_T = PoissonCurve.through(*paper.NU_T_POINTS)
"""Hencky ν_t of the standard sensor's dielectric reported by the paper: 0.62 → 0.56, linear."""


def ratio_problem(nu: NuLike, strain: Any, symbol: str) -> tuple[bool, str] | None:
    """A Poisson's ratio ν(ε) at ``strain`` checked against the plausible range (ours):
    None when every ``|ν|`` ≤ :data:`stretchcap.paper.MAX_PLAUSIBLE_RATIO`; else
    ``(refused, why)``, ``refused`` when a value is beyond
    :data:`stretchcap.paper.MAX_POSSIBLE_RATIO` (or not finite), ``why`` naming the farthest
    value and its strain as ``symbol`` (``"ν_w"``). Callers say whose ratio it is."""
    eps = np.atleast_1d(np.asarray(strain, dtype=float)).ravel()
    eps = eps[np.isfinite(eps)]
    if not eps.size:
        return None
    curve = as_curve(nu, symbol)
    with np.errstate(all="ignore"):
        values = np.atleast_1d(np.asarray(curve(eps), dtype=float)).ravel()
    size = np.where(np.isfinite(values), np.abs(values), np.inf)
    i = int(np.argmax(size))
    if size[i] <= paper.MAX_PLAUSIBLE_RATIO:
        return None
    value, at = float(values[i]), float(eps[i])
    most = paper.MAX_POSSIBLE_RATIO
    if size[i] > most:
        return True, (
            f"{symbol} = {value:.6g} at strain = {at:.6g} is outside the range of a "
            f"Poisson's ratio: {-most:g} <= {symbol} <= {most:g} (ours: beyond it a width or "
            "thickness would shrink or swell more than 2^10-fold when the length doubles)"
        )
    return False, (
        f"{symbol} = {value:.3g} at strain = {at:.3g}: |{symbol}| > "
        f"{paper.MAX_PLAUSIBLE_RATIO:g} is unusual (an isotropic solid has -1 < ν <= 0.5, "
        "the paper's dielectric ν_w ≈ 0.31, ν_t ≈ 0.63)"
    )
