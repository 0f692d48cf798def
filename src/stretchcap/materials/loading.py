"""Homogeneous loading with a free third direction: uniaxial, equibiaxial, pure shear.

The uniaxial response (Eq :eq:`nominal-free` of :mod:`stretchcap.materials`), the secant
modulus the paper quotes and Drucker stability.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from stretchcap._arrays import FloatArray
from stretchcap.errors import ConvergenceError, StretchcapError
from stretchcap.materials.models import Material

MODES = ("uniaxial", "equibiaxial", "pure-shear")
"""The homogeneous loading modes with a free third direction."""

__all__ = [
    "MODES",
    "equibiaxial_as_compression",
    "compression_as_equibiaxial",
    "stability_by_mode",
    "loading_mode",
    "UniaxialResponse",
    "uniaxial",
    "secant_modulus",
    "check_stability",
]


def _mode_stretches(
    mode: str, lam: FloatArray, x: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    if mode == "uniaxial":
        return lam, x, x
    if mode == "equibiaxial":
        return lam, lam, x
    if mode == "pure-shear":
        return lam, np.ones_like(lam), x
    raise StretchcapError(
        f"invalid loading mode {mode!r}; valid: uniaxial, equibiaxial, pure-shear"
    )


_INCOMPRESSIBLE_FREE = {"uniaxial": -0.5, "equibiaxial": -2.0, "pure-shear": -1.0}


def _free_stretch(material: Material, mode: str, lam: FloatArray) -> FloatArray:
    """Stretch of the free direction (σ3 = 0) in a loading mode, vectorised [-]."""
    if material.incompressible:
        return lam ** _INCOMPRESSIBLE_FREE[mode]
    nu = material.poisson
    guess = {"uniaxial": nu, "equibiaxial": 2 * nu / (1 - nu), "pure-shear": nu / (1 - nu)}

    def residual(y: FloatArray) -> FloatArray:
        return _residual_at(material, mode, lam, y)

    y = -guess[mode] * np.log(lam)
    h = 1e-7
    for _ in range(60):
        r = residual(y)
        dr = (residual(y + h) - residual(y - h)) / (2 * h)
        step = np.clip(-r / np.where(dr > 0, dr, np.nan), -0.5, 0.5)
        y = y + np.nan_to_num(step)
        if np.all(np.abs(step) < 1e-13):
            break
    bad = ~(np.abs(residual(y)) < 1e-9)
    for i in np.flatnonzero(bad):  # robust fallback: bracketed root per point
        li = lam.flat[i]

        def g(yy: float, li: float = li) -> float:
            return float(_residual_at(material, mode, li, yy))

        try:
            y.flat[i] = brentq(g, -12.0, 12.0, xtol=1e-14)
        except ValueError:
            raise ConvergenceError(
                f"{material.name}: no free lateral stretch found in {mode} at stretch {li:.6g}"
            ) from None
    return np.exp(y)


def _residual_at(
    material: Material, mode: str, lam: float | FloatArray, y: float | FloatArray
) -> FloatArray:
    """Normalised free-direction stress ∂W/∂λ3 / μ0 at stretch ``lam`` and ln λ3 = ``y``."""
    stretch = np.asarray(lam, dtype=np.float64)
    g = material.gradient(*_mode_stretches(mode, stretch, np.exp(np.asarray(y, dtype=np.float64))))
    free: FloatArray = g[2]
    return free / material.shear_modulus


def loading_mode(
    material: Material, mode: str, stretch: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Free stretch and nominal stress P1 (Eq :eq:`nominal-free`) in a homogeneous mode.

    Parameters
    ----------
    material : Material
    mode : {"uniaxial", "equibiaxial", "pure-shear"}
        λ = (λ, x, x), (λ, λ, x) or (λ, 1, x), the third direction stress-free.
    stretch : array_like
        λ [-], > 0.

    Returns
    -------
    free_stretch, nominal_stress : ndarray
        x [-] and P1 [Pa].
    """
    lam = np.asarray(stretch, dtype=float)
    if np.any(~(lam > 0)):
        raise StretchcapError(f"stretch must be > 0 (got min {np.min(lam)})")
    x = _free_stretch(material, mode, lam)
    l1, l2, l3 = _mode_stretches(mode, lam, x)
    g = material.gradient(l1, l2, l3)
    p1: FloatArray = g[0] - l3 / l1 * g[2]
    return x, p1


@dataclass(frozen=True)
class UniaxialResponse:
    """Uniaxial tension with free lateral faces.

    Attributes
    ----------
    strain : ndarray
        Engineering strain ε = λ − 1 [-].
    stretch, lateral_stretch : ndarray
        λ and λ2 = λ3 [-].
    nominal_stress, true_stress : ndarray
        P = F/A0 and σ = F/A [Pa].
    """

    strain: FloatArray
    stretch: FloatArray
    lateral_stretch: FloatArray
    nominal_stress: FloatArray
    true_stress: FloatArray

    @property
    def lateral_strain(self) -> FloatArray:
        """Engineering lateral strain λ2 − 1 [-]."""
        return self.lateral_stretch - 1


def uniaxial(material: Material, strain: ArrayLike) -> UniaxialResponse:
    """Uniaxial tension (or compression) with free lateral faces.

    Parameters
    ----------
    material : Material
    strain : array_like
        Engineering strain ε [-], > −1.

    Returns
    -------
    UniaxialResponse
        Incompressible: λ2 = λ3 = λ^(−1/2); compressible: λ2 = λ3 solves ∂W/∂λ2 = 0.
    """
    eps = np.asarray(strain, dtype=float)
    lam = 1 + eps
    x, p = loading_mode(material, "uniaxial", lam)
    return UniaxialResponse(eps, lam, x, p, p * lam / (lam * x * x))


def secant_modulus(material: Material, strain: float = 0.1) -> float:
    """Secant modulus of the nominal uniaxial stress over ``strain``, P(ε)/ε [Pa].

    The paper quotes it over 10 % strain.
    """
    return float(uniaxial(material, strain).nominal_stress / strain)


@overload
def equibiaxial_as_compression(stretch: float) -> float: ...
@overload
def equibiaxial_as_compression(stretch: ArrayLike) -> float | FloatArray: ...
def equibiaxial_as_compression(stretch: ArrayLike) -> float | FloatArray:
    r"""The uniaxial compression stretch λ_c [-] that is the same deformation as an
    equibiaxial stretch λ [-] of an incompressible solid: λ_c = λ⁻².

    Equibiaxial tension has the principal stretches (λ, λ, λ⁻²) (J = 1); uniaxial
    compression λ_c has (λ_c, λ_c^(−1/2), λ_c^(−1/2)). They are one deformation, up to the
    order of the axes, when λ_c = λ⁻², for then λ_c^(−1/2) = λ: its invariants
    I₁ = 2λ² + λ⁻⁴ and I₂ = 2λ⁻² + λ⁴ are those of λ_c, I₁ = λ_c² + 2/λ_c and
    I₂ = λ_c⁻² + 2λ_c (e.g. L. R. G. Treloar, *The Physics of Rubber Elasticity*, 3rd ed.,
    Clarendon (1975), §10.4: equibiaxial extension is uniaxial compression). For a
    compressible solid it is the range's counterpart, not an identity.
    """
    value = np.asarray(stretch, dtype=np.float64)
    if np.ndim(stretch):
        out: FloatArray = value**-2.0
        return out
    scalar: float = float(value) ** -2.0
    return scalar


@overload
def compression_as_equibiaxial(stretch: float) -> float: ...
@overload
def compression_as_equibiaxial(stretch: ArrayLike) -> float | FloatArray: ...
def compression_as_equibiaxial(stretch: ArrayLike) -> float | FloatArray:
    """Inverse of :func:`equibiaxial_as_compression`: λ = λ_c^(−1/2) [-]."""
    value = np.asarray(stretch, dtype=np.float64)
    if np.ndim(stretch):
        out: FloatArray = value**-0.5
        return out
    scalar: float = float(value) ** -0.5
    return scalar


def stability_by_mode(
    material: Material, max_stretch: float | Mapping[str, float], n: int = 200
) -> dict[str, float]:
    """Drucker stability per mode: the largest stretch up to which dP1/dλ > 0.

    Checked on a grid of ``n`` stretches from λ = 1 to ``max_stretch`` in uniaxial,
    equibiaxial and pure-shear tension, and in uniaxial compression to λ_c = λ⁻², λ the
    equibiaxial stretch checked (the same deformation: :func:`equibiaxial_as_compression`).

    Parameters
    ----------
    material : Material
    max_stretch : float or mapping
        The largest stretch checked [-]: one for every mode, or mode (``uniaxial``,
        ``equibiaxial``, ``pure-shear``) → its own; uniaxial compression follows the
        equibiaxial one. A mode checked to λ <= 1 has no tension to check: it is stable.
    n : int

    Returns
    -------
    dict
        ``uniaxial``, ``equibiaxial``, ``pure-shear``, ``uniaxial-compression`` → the
        largest stretch (compression: its equibiaxial equivalent λ_c^(−1/2)) up to which the mode
        is stable [-]; the mode's ``max_stretch`` where it is stable throughout, 1 where it
        fails at once.
    """
    ranges = _ranges(max_stretch)
    ranges["uniaxial-compression"] = ranges["equibiaxial"]
    out: dict[str, float] = {}
    for key, mode in [
        ("uniaxial", "uniaxial"),
        ("equibiaxial", "equibiaxial"),
        ("pure-shear", "pure-shear"),
        ("uniaxial-compression", "uniaxial"),
    ]:
        top = ranges[key]
        if not top > 1:
            out[key] = float(top)
            continue
        compression = key == "uniaxial-compression"
        end = equibiaxial_as_compression(top) if compression else top
        lam = np.linspace(1.0, end, n)
        try:
            _, p = loading_mode(material, mode, lam)
        except ConvergenceError:
            out[key] = 1.0
            continue
        dp = np.diff(p) / np.diff(lam)
        bad = np.flatnonzero(~(dp > 0))
        at = float(lam[bad[0]]) if bad.size else float(lam[-1])
        out[key] = (
            float(top) if not bad.size else (at if at >= 1 else compression_as_equibiaxial(at))
        )
    return out


def _ranges(max_stretch: float | Mapping[str, float]) -> dict[str, float]:
    """Mode → the largest stretch checked, from one number or a mapping of every mode."""
    if isinstance(max_stretch, Mapping):
        missing = set(MODES) - set(max_stretch)
        if missing:
            raise StretchcapError(f"stability range: no stretch for {sorted(missing)[0]!r}")
        ranges = {m: float(max_stretch[m]) for m in MODES}
    else:
        ranges = dict.fromkeys(MODES, float(max_stretch))
    for mode, value in ranges.items():
        if not (np.isfinite(value) and value > 0):
            raise StretchcapError(f"stability range of {mode}: stretch {value!r} is not > 0")
    return ranges


def check_stability(material: Material, max_stretch: float, n: int = 200) -> tuple[bool, float]:
    """Drucker stability: dP1/dλ > 0 in uniaxial, equibiaxial and pure-shear tension.

    Checked as in :func:`stability_by_mode`.

    Returns
    -------
    stable : bool
        True when every mode stiffens monotonically up to ``max_stretch``.
    limit : float
        The largest uniaxial-equivalent stretch up to which it is stable [-]
        (``max_stretch`` when stable).
    """
    limit = min(stability_by_mode(material, max_stretch, n).values())
    return limit >= max_stretch, limit
