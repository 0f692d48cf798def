r"""Isotropic hyperelastic strain-energy models in principal stretches, and their fits.

Every model is a frozen dataclass holding its parameters (SI: moduli in [Pa]) with

* ``energy(l1, l2, l3)`` — the strain energy density :math:`W` per unit reference volume
  [J/m^3], and
* ``gradient(l1, l2, l3)`` — the principal derivatives :math:`\partial W/\partial\lambda_i`
  [Pa], vectorised over arrays of stretches.

Incompressible models (``incompressible = True``) hold :math:`J = \lambda_1\lambda_2\lambda_3
= 1` with a pressure :math:`p`; the principal Cauchy stress is

.. math:: \sigma_i = \lambda_i \frac{\partial W}{\partial\lambda_i} - p \quad\text{(incompressible)},
   \qquad \sigma_i = \frac{\lambda_i}{J}\frac{\partial W}{\partial\lambda_i}
   \quad\text{(compressible)}
   :label: cauchy

and the nominal (first Piola–Kirchhoff) stress :math:`P_i = \sigma_i J/\lambda_i`. With the
third direction free (:math:`\sigma_3 = 0`) the pressure is eliminated and

.. math:: P_1 = \frac{\partial W}{\partial\lambda_1}
   - \frac{\lambda_3}{\lambda_1}\frac{\partial W}{\partial\lambda_3},
   :label: nominal-free

which holds for compressible models too, where :math:`\partial W/\partial\lambda_3 = 0`.

Uniaxial tension with free lateral faces (:func:`uniaxial`) has
:math:`\lambda_2 = \lambda_3 = \lambda^{-1/2}` when incompressible; otherwise the lateral
stretch solves :math:`\partial W/\partial\lambda_2 = 0` (by isotropy both lateral stretches
are equal). :func:`fit` fits any registered model (:data:`MODELS`) to uniaxial data,
optionally with measured lateral strains, and checks Drucker stability.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from scipy.optimize import brentq, least_squares

from stretchcap.errors import ConvergenceError, StretchcapError

__all__ = [
    "Material",
    "NeoHooke",
    "MooneyRivlin",
    "Yeoh",
    "Ogden",
    "CompressibleNeoHooke",
    "Hyperfoam",
    "BlatzKo",
    "MODELS",
    "material_from_dict",
    "UniaxialResponse",
    "uniaxial",
    "loading_mode",
    "secant_modulus",
    "check_stability",
    "FitResult",
    "fit",
]

MPA = 1e6


def _tuple(x: Any) -> tuple[float, ...]:
    return tuple(float(v) for v in np.atleast_1d(x))


@dataclass(frozen=True)
class Material:
    """Base of the strain-energy models; see the module docstring for the conventions."""

    incompressible: ClassVar[bool] = False
    name: ClassVar[str] = ""

    def energy(self, l1: Any, l2: Any, l3: Any) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def gradient(self, l1: Any, l2: Any, l3: Any) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def shear_modulus(self) -> float:  # pragma: no cover - abstract
        """Initial (small-strain) shear modulus μ0 [Pa]."""
        raise NotImplementedError

    @property
    def poisson(self) -> float:
        """Initial (small-strain) Poisson's ratio [-]; 0.5 when incompressible."""
        return 0.5

    @property
    def parameters(self) -> dict[str, Any]:
        """The model's parameters as a dict (moduli in [Pa])."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def _validate(self, checks: dict[str, tuple[Any, bool]]) -> None:
        for what, (value, ok) in checks.items():
            if not ok:
                raise StretchcapError(f"{self.name}: {what} (got {value})")

    def cauchy(self, l1: Any, l2: Any, l3: Any) -> np.ndarray:
        """Principal Cauchy stresses of a compressible model, Eq :eq:`cauchy` [Pa].

        For an incompressible model the pressure is undetermined: this returns the
        deviatoric-free part :math:`\\lambda_i\\,\\partial W/\\partial\\lambda_i` (add −p).
        """
        l1, l2, l3 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (l1, l2, l3)))
        g = self.gradient(l1, l2, l3)
        lam = np.stack([l1, l2, l3])
        return lam * g if self.incompressible else lam * g / (l1 * l2 * l3)


def _invariant_gradient(w1: Any, w2: Any, l1: Any, l2: Any, l3: Any) -> np.ndarray:
    """∂W/∂λi from ∂W/∂I1 = w1 and ∂W/∂I2 = w2 (I2 = Σ λj²λk²)."""
    lam = np.stack(np.broadcast_arrays(l1, l2, l3))
    i1 = np.sum(lam**2, axis=0)
    return 2 * lam * (w1 + w2 * (i1 - lam**2))


@dataclass(frozen=True)
class NeoHooke(Material):
    r"""Incompressible neo-Hookean solid, :math:`W = \frac{\mu}{2}(I_1 - 3)` (:eq:`nh`).

    Parameters
    ----------
    mu : float
        Shear modulus μ [Pa].
    """

    mu: float
    incompressible: ClassVar[bool] = True
    name: ClassVar[str] = "neo-hookean"

    def __post_init__(self) -> None:
        self._validate({"shear modulus mu must be > 0": (self.mu, self.mu > 0)})

    def energy(self, l1, l2, l3):
        return 0.5 * self.mu * (np.square(l1) + np.square(l2) + np.square(l3) - 3)

    def gradient(self, l1, l2, l3):
        return self.mu * np.stack(np.broadcast_arrays(l1, l2, l3)).astype(float)

    @property
    def shear_modulus(self) -> float:
        return self.mu


@dataclass(frozen=True)
class MooneyRivlin(Material):
    r"""Incompressible Mooney–Rivlin solid, :math:`W = C_{10}(I_1-3) + C_{01}(I_2-3)`.

    Shear modulus μ = 2(C10 + C01).

    Parameters
    ----------
    C10, C01 : float
        Moduli [Pa].
    """

    C10: float
    C01: float
    incompressible: ClassVar[bool] = True
    name: ClassVar[str] = "mooney-rivlin"

    def __post_init__(self) -> None:
        mu = 2 * (self.C10 + self.C01)
        self._validate({"shear modulus 2(C10 + C01) must be > 0": (mu, mu > 0)})

    def energy(self, l1, l2, l3):
        lam2 = np.stack(np.broadcast_arrays(l1, l2, l3)) ** 2
        i1 = lam2.sum(axis=0)
        i2 = lam2[0] * lam2[1] + lam2[1] * lam2[2] + lam2[2] * lam2[0]
        return self.C10 * (i1 - 3) + self.C01 * (i2 - 3)

    def gradient(self, l1, l2, l3):
        return _invariant_gradient(self.C10, self.C01, l1, l2, l3)

    @property
    def shear_modulus(self) -> float:
        return 2 * (self.C10 + self.C01)


@dataclass(frozen=True)
class Yeoh(Material):
    r"""Incompressible Yeoh solid, :math:`W = C_{10}(I_1-3) + C_{20}(I_1-3)^2 + C_{30}(I_1-3)^3`.

    Yeoh, Rubber Chem. Technol. 66 (1993) 754, doi:10.5254/1.3538343. μ = 2 C10.

    Parameters
    ----------
    C10, C20, C30 : float
        Moduli [Pa].
    """

    C10: float
    C20: float = 0.0
    C30: float = 0.0
    incompressible: ClassVar[bool] = True
    name: ClassVar[str] = "yeoh"

    def __post_init__(self) -> None:
        self._validate({"C10 must be > 0": (self.C10, self.C10 > 0)})

    def _i1m3(self, l1, l2, l3):
        return np.square(l1) + np.square(l2) + np.square(l3) - 3

    def energy(self, l1, l2, l3):
        x = self._i1m3(l1, l2, l3)
        return self.C10 * x + self.C20 * x**2 + self.C30 * x**3

    def gradient(self, l1, l2, l3):
        x = self._i1m3(l1, l2, l3)
        return _invariant_gradient(self.C10 + 2 * self.C20 * x + 3 * self.C30 * x**2, 0, l1, l2, l3)

    @property
    def shear_modulus(self) -> float:
        return 2 * self.C10


@dataclass(frozen=True)
class Ogden(Material):
    r"""Incompressible N-term Ogden solid (convention of Ogden 1972):

    .. math:: W = \sum_{p=1}^{N} \frac{\mu_p}{\alpha_p}
       \left(\lambda_1^{\alpha_p} + \lambda_2^{\alpha_p} + \lambda_3^{\alpha_p} - 3\right)
       :label: ogden

    R.W. Ogden, Proc. R. Soc. Lond. A 326 (1972) 565, doi:10.1098/rspa.1972.0026. With this
    convention the shear modulus is μ0 = ½ Σ μ_p α_p (FElupe and Abaqus write 2μ_p/α_p²,
    for which μ0 = Σ μ_p).

    Parameters
    ----------
    mu : sequence of float
        μ_p [Pa].
    alpha : sequence of float
        α_p [-], non-zero.
    """

    mu: tuple[float, ...]
    alpha: tuple[float, ...]
    incompressible: ClassVar[bool] = True
    name: ClassVar[str] = "ogden"

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu", _tuple(self.mu))
        object.__setattr__(self, "alpha", _tuple(self.alpha))
        self._validate(
            {
                "mu and alpha need the same number of terms": (
                    (len(self.mu), len(self.alpha)),
                    len(self.mu) == len(self.alpha) and len(self.mu) > 0,
                ),
                "alpha must be non-zero": (self.alpha, all(a != 0 for a in self.alpha)),
                "shear modulus ½ Σ mu_p alpha_p must be > 0": (
                    self.shear_modulus,
                    self.shear_modulus > 0,
                ),
            }
        )

    def energy(self, l1, l2, l3):
        return sum(
            m / a * (np.power(l1, a) + np.power(l2, a) + np.power(l3, a) - 3)
            for m, a in zip(self.mu, self.alpha, strict=True)
        )

    def gradient(self, l1, l2, l3):
        lam = np.stack(np.broadcast_arrays(l1, l2, l3)).astype(float)
        return sum(m * lam ** (a - 1) for m, a in zip(self.mu, self.alpha, strict=True))

    @property
    def shear_modulus(self) -> float:
        return 0.5 * float(np.dot(self.mu, self.alpha))


def _poisson_from_moduli(bulk: float, mu: float) -> float:
    return (3 * bulk - 2 * mu) / (2 * (3 * bulk + mu))


def _check_poisson(material: Material, nu: Any) -> None:
    nu = np.atleast_1d(nu)
    material._validate(
        {
            "Poisson's ratio must be in (-1, 0.5) for a compressible model": (
                _tuple(nu) if nu.size > 1 else float(nu[0]),
                bool(np.all((nu > -1) & (nu < 0.5))),
            )
        }
    )


@dataclass(frozen=True)
class CompressibleNeoHooke(Material):
    r"""Compressible neo-Hookean solid with a decoupled volumetric part:

    .. math:: W = \frac{\mu}{2}\left(J^{-2/3} I_1 - 3\right) + \frac{\kappa}{2}(J - 1)^2
       :label: cnh

    the form of FElupe's ``NeoHooke(mu, bulk)`` and Abaqus's (D1 = 2/κ). Small-strain
    Poisson's ratio ν = (3κ − 2μ)/(2(3κ + μ)); build from ν with :meth:`from_poisson`.

    Parameters
    ----------
    mu : float
        Shear modulus μ [Pa].
    bulk : float
        Bulk modulus κ [Pa].
    """

    mu: float
    bulk: float
    name: ClassVar[str] = "compressible-neo-hookean"

    def __post_init__(self) -> None:
        self._validate(
            {
                "shear modulus mu must be > 0": (self.mu, self.mu > 0),
                "bulk modulus must be > 0": (self.bulk, self.bulk > 0),
            }
        )

    @classmethod
    def from_poisson(cls, mu: float, poisson: float) -> CompressibleNeoHooke:
        """Build from μ [Pa] and the small-strain Poisson's ratio ν [-] (−1 < ν < 0.5)."""
        if not -1 < poisson < 0.5:
            raise StretchcapError(
                f"{cls.name}: Poisson's ratio must be in (-1, 0.5) for a compressible "
                f"model (got {poisson})"
            )
        return cls(mu, 2 * mu * (1 + poisson) / (3 * (1 - 2 * poisson)))

    def energy(self, l1, l2, l3):
        j = l1 * l2 * l3
        i1 = np.square(l1) + np.square(l2) + np.square(l3)
        return 0.5 * self.mu * (j ** (-2 / 3) * i1 - 3) + 0.5 * self.bulk * (j - 1) ** 2

    def gradient(self, l1, l2, l3):
        lam = np.stack(np.broadcast_arrays(l1, l2, l3)).astype(float)
        j = np.prod(lam, axis=0)
        i1 = np.sum(lam**2, axis=0)
        return self.mu * j ** (-2 / 3) * (lam - i1 / (3 * lam)) + self.bulk * (j - 1) * j / lam

    @property
    def shear_modulus(self) -> float:
        return self.mu

    @property
    def poisson(self) -> float:
        return _poisson_from_moduli(self.bulk, self.mu)


@dataclass(frozen=True)
class Hyperfoam(Material):
    r"""Storåkers hyperfoam, N terms:

    .. math:: W = \sum_p \frac{2\mu_p}{\alpha_p^2}\left(\lambda_1^{\alpha_p}
       + \lambda_2^{\alpha_p} + \lambda_3^{\alpha_p} - 3
       + \frac{1}{\beta_p}\left(J^{-\alpha_p\beta_p} - 1\right)\right),
       \qquad \beta_p = \frac{\nu_p}{1 - 2\nu_p}
       :label: hyperfoam

    B. Storåkers, J. Mech. Phys. Solids 34 (1986) 125, doi:10.1016/0022-5096(86)90033-5.
    μ0 = Σ μ_p, κ0 = Σ 2μ_p(1/3 + β_p). With one ν for all terms, uniaxial tension with free
    faces gives a lateral stretch of exactly λ^(−ν): a constant Hencky Poisson's ratio.
    Terms with different ν_p give a strain-dependent compressibility.

    Parameters
    ----------
    mu : sequence of float
        μ_p [Pa].
    alpha : sequence of float
        α_p [-], non-zero.
    poisson : float or sequence of float
        ν_p [-], one per term or one for all (−1 < ν < 0.5).
    """

    mu: tuple[float, ...]
    alpha: tuple[float, ...]
    poisson_p: tuple[float, ...] = field(default=(0.0,))
    name: ClassVar[str] = "hyperfoam"

    def __init__(self, mu: Any, alpha: Any, poisson: Any = 0.0) -> None:
        mu, alpha, nu = _tuple(mu), _tuple(alpha), _tuple(poisson)
        if len(nu) == 1:
            nu = nu * len(mu)
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "alpha", alpha)
        object.__setattr__(self, "poisson_p", nu)
        self._validate(
            {
                "mu, alpha and poisson need the same number of terms": (
                    (len(mu), len(alpha), len(nu)),
                    len(mu) == len(alpha) == len(nu) and len(mu) > 0,
                ),
                "alpha must be non-zero": (alpha, all(a != 0 for a in alpha)),
                "shear modulus Σ mu_p must be > 0": (sum(mu), sum(mu) > 0),
            }
        )
        _check_poisson(self, nu)

    @property
    def parameters(self) -> dict[str, Any]:
        return {"mu": self.mu, "alpha": self.alpha, "poisson": self.poisson_p}

    def _terms(self):
        for m, a, nu in zip(self.mu, self.alpha, self.poisson_p, strict=True):
            yield m, a, nu / (1 - 2 * nu)

    def energy(self, l1, l2, l3):
        j = l1 * l2 * l3
        return sum(
            2 * m / a**2 * (l1**a + l2**a + l3**a - 3 + (j ** (-a * b) - 1) / b)
            if b != 0
            else 2 * m / a**2 * (l1**a + l2**a + l3**a - 3 - a * np.log(j))
            for m, a, b in self._terms()
        )

    def gradient(self, l1, l2, l3):
        lam = np.stack(np.broadcast_arrays(l1, l2, l3)).astype(float)
        j = np.prod(lam, axis=0)
        return sum(2 * m / a * (lam ** (a - 1) - j ** (-a * b) / lam) for m, a, b in self._terms())

    @property
    def shear_modulus(self) -> float:
        return float(sum(self.mu))

    @property
    def poisson(self) -> float:
        bulk = sum(2 * m * (1 / 3 + b) for m, _, b in self._terms())
        return _poisson_from_moduli(bulk, self.shear_modulus)


@dataclass(frozen=True)
class BlatzKo(Material):
    r"""Blatz–Ko foam rubber, :math:`W = \frac{\mu}{2}\left(\frac{I_2}{I_3} + 2\sqrt{I_3} - 5\right)`.

    P.J. Blatz, W.L. Ko, Trans. Soc. Rheol. 6 (1962) 223, doi:10.1122/1.548937. In principal
    stretches I2/I3 = Σ λi⁻², √I3 = J; ν = 1/4, and uniaxially the lateral stretch is λ^(−1/4).

    Parameters
    ----------
    mu : float
        Shear modulus μ [Pa].
    """

    mu: float
    name: ClassVar[str] = "blatz-ko"

    def __post_init__(self) -> None:
        self._validate({"shear modulus mu must be > 0": (self.mu, self.mu > 0)})

    def energy(self, l1, l2, l3):
        return 0.5 * self.mu * (l1**-2.0 + l2**-2.0 + l3**-2.0 + 2 * l1 * l2 * l3 - 5)

    def gradient(self, l1, l2, l3):
        lam = np.stack(np.broadcast_arrays(l1, l2, l3)).astype(float)
        return self.mu * (np.prod(lam, axis=0) / lam - lam**-3.0)

    @property
    def shear_modulus(self) -> float:
        return self.mu

    @property
    def poisson(self) -> float:
        return 0.25


# --------------------------------------------------------------------------------------------
# construction from field units (STACK.toml and the CLI)

_DICT_KEYS: dict[str, tuple[type[Material], dict[str, str]]] = {
    "neo-hookean": (NeoHooke, {"mu_mpa": "mu"}),
    "mooney-rivlin": (MooneyRivlin, {"c10_mpa": "C10", "c01_mpa": "C01"}),
    "yeoh": (Yeoh, {"c10_mpa": "C10", "c20_mpa": "C20", "c30_mpa": "C30"}),
    "ogden": (Ogden, {"mu_mpa": "mu", "alpha": "alpha"}),
    "compressible-neo-hookean": (CompressibleNeoHooke, {"mu_mpa": "mu", "poisson": "poisson"}),
    "hyperfoam": (Hyperfoam, {"mu_mpa": "mu", "alpha": "alpha", "poisson": "poisson"}),
    "blatz-ko": (BlatzKo, {"mu_mpa": "mu"}),
}


def material_from_dict(spec: dict[str, Any], where: str = "material") -> Material:
    """Build a material from field units: ``{"material": "hyperfoam", "mu_mpa": 0.32, ...}``.

    Keys per material (moduli in [MPa]): ``neo-hookean`` mu_mpa; ``mooney-rivlin`` c10_mpa,
    c01_mpa; ``yeoh`` c10_mpa, c20_mpa, c30_mpa; ``ogden`` mu_mpa = [...], alpha = [...]
    (Eq :eq:`ogden`); ``compressible-neo-hookean`` mu_mpa, poisson (or bulk_mpa);
    ``hyperfoam`` mu_mpa, alpha, poisson (Eq :eq:`hyperfoam`); ``blatz-ko`` mu_mpa.
    Keys other than these and ``name``, ``thickness_mm``, ``dielectric`` are refused.
    """
    kind = spec.get("material")
    if kind not in _DICT_KEYS:
        raise StretchcapError(
            f"{where}: invalid material {kind!r}; valid: {', '.join(sorted(_DICT_KEYS))}"
        )
    cls, keys = _DICT_KEYS[kind]
    keys = dict(keys)
    if kind == "compressible-neo-hookean" and "bulk_mpa" in spec:
        keys = {"mu_mpa": "mu", "bulk_mpa": "bulk"}
    unknown = set(spec) - set(keys) - {"material", "name", "thickness_mm", "dielectric"}
    if unknown:
        raise StretchcapError(f"{where}: unknown keys {sorted(unknown)} for material {kind!r}")
    kwargs: dict[str, Any] = {}
    for key, arg in keys.items():
        if key not in spec:
            if cls is Yeoh and key != "c10_mpa":
                continue
            raise StretchcapError(f"{where}: material {kind!r} needs {key!r}")
        value = np.asarray(spec[key], dtype=float)
        if not np.all(np.isfinite(value)):
            raise StretchcapError(f"{where}: {key} = {spec[key]!r} is not finite")
        value = value * MPA if key.endswith("_mpa") else value
        kwargs[arg] = value.item() if value.ndim == 0 else tuple(value.tolist())
    try:
        if cls is CompressibleNeoHooke and "poisson" in kwargs:
            return CompressibleNeoHooke.from_poisson(kwargs["mu"], kwargs["poisson"])
        return cls(**kwargs)
    except StretchcapError as exc:
        raise StretchcapError(f"{where}: {exc}") from None


# --------------------------------------------------------------------------------------------
# homogeneous loading modes with a free third direction


def _mode_stretches(mode: str, lam: np.ndarray, x: np.ndarray):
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


def _free_stretch(material: Material, mode: str, lam: np.ndarray) -> np.ndarray:
    """Stretch of the free direction (σ3 = 0) in a loading mode, vectorised [-]."""
    if material.incompressible:
        return lam ** _INCOMPRESSIBLE_FREE[mode]
    nu = material.poisson
    guess = {"uniaxial": nu, "equibiaxial": 2 * nu / (1 - nu), "pure-shear": nu / (1 - nu)}

    def residual(y):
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

        def g(yy, li=li):
            return float(_residual_at(material, mode, li, yy))

        try:
            y.flat[i] = brentq(g, -12.0, 12.0, xtol=1e-14)
        except ValueError:
            raise ConvergenceError(
                f"{material.name}: no free lateral stretch found in {mode} at stretch {li:.6g}"
            ) from None
    return np.exp(y)


def _residual_at(material: Material, mode: str, lam: float | np.ndarray, y: float) -> float:
    """Normalised free-direction stress ∂W/∂λ3 / μ0 at stretch ``lam`` and ln λ3 = ``y``."""
    lam = np.asarray(lam, dtype=float)
    return material.gradient(*_mode_stretches(mode, lam, np.exp(np.asarray(y))))[2] / (
        material.shear_modulus
    )


def loading_mode(material: Material, mode: str, stretch: Any) -> tuple[np.ndarray, np.ndarray]:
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
    return x, g[0] - l3 / l1 * g[2]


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

    strain: np.ndarray
    stretch: np.ndarray
    lateral_stretch: np.ndarray
    nominal_stress: np.ndarray
    true_stress: np.ndarray

    @property
    def lateral_strain(self) -> np.ndarray:
        """Engineering lateral strain λ2 − 1 [-]."""
        return self.lateral_stretch - 1


def uniaxial(material: Material, strain: Any) -> UniaxialResponse:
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


def check_stability(material: Material, max_stretch: float, n: int = 200) -> tuple[bool, float]:
    """Drucker stability: dP1/dλ > 0 in uniaxial, equibiaxial and pure-shear tension.

    Checked on a grid from λ = 1 to ``max_stretch`` in each mode, and in uniaxial
    compression to λ = 1/√max_stretch (the uniaxial counterpart of equibiaxial tension).

    Returns
    -------
    stable : bool
        True when every mode stiffens monotonically up to ``max_stretch``.
    limit : float
        The largest uniaxial-equivalent stretch up to which it is stable [-]
        (``max_stretch`` when stable).
    """
    tension = np.linspace(1.0, max_stretch, n)
    limit = float(max_stretch)
    for mode, lam in [
        ("uniaxial", tension),
        ("pure-shear", tension),
        ("equibiaxial", tension),
        ("uniaxial", np.linspace(1.0, 1 / np.sqrt(max_stretch), n)),
    ]:
        try:
            _, p = loading_mode(material, mode, lam)
        except ConvergenceError:
            return False, float(lam[0])
        dp = np.diff(p) / np.diff(lam)
        bad = np.flatnonzero(~(dp > 0))
        if bad.size:
            at = lam[bad[0]]
            limit = min(limit, float(at if at >= 1 else 1 / at**2))
    return limit >= max_stretch, limit


# --------------------------------------------------------------------------------------------
# fitting


@dataclass(frozen=True)
class _ModelSpec:
    names: tuple[str, ...]
    build: Callable[[np.ndarray], Material]
    guess: Callable[[float], np.ndarray]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    needs_lateral: bool = False


def _ogden_spec(n: int) -> _ModelSpec:
    alphas = {1: (2.0,), 2: (2.0, -2.0), 3: (1.5, 5.0, -2.0)}[n]

    def guess(mu0: float) -> np.ndarray:
        return np.array([2 * mu0 / (n * a) for a in alphas] + list(alphas))

    return _ModelSpec(
        tuple(f"mu_{p + 1}" for p in range(n)) + tuple(f"alpha_{p + 1}" for p in range(n)),
        lambda x: Ogden(tuple(x[:n]), tuple(x[n:])),
        guess,
        (-np.inf,) * n + (-30.0,) * n,
        (np.inf,) * n + (30.0,) * n,
    )


MODELS: dict[str, _ModelSpec] = {
    "neo-hookean": _ModelSpec(
        ("mu",), lambda x: NeoHooke(x[0]), lambda m: np.array([m]), (0.0,), (np.inf,)
    ),
    "mooney-rivlin": _ModelSpec(
        ("C10", "C01"),
        lambda x: MooneyRivlin(*x),
        lambda m: np.array([0.4 * m, 0.1 * m]),
        (-np.inf, -np.inf),
        (np.inf, np.inf),
    ),
    "yeoh": _ModelSpec(
        ("C10", "C20", "C30"),
        lambda x: Yeoh(*x),
        lambda m: np.array([0.5 * m, 0.0, 0.0]),
        (0.0, -np.inf, -np.inf),
        (np.inf, np.inf, np.inf),
    ),
    **{f"ogden{n}": _ogden_spec(n) for n in (1, 2, 3)},
    "compressible-neo-hookean": _ModelSpec(
        ("mu", "poisson"),
        lambda x: CompressibleNeoHooke.from_poisson(x[0], x[1]),
        lambda m: np.array([m, 0.3]),
        (0.0, -0.99),
        (np.inf, 0.4999),
        needs_lateral=True,
    ),
    "hyperfoam": _ModelSpec(
        ("mu", "alpha", "poisson"),
        lambda x: Hyperfoam(x[0], x[1], x[2]),
        lambda m: np.array([m, 2.0, 0.3]),
        (0.0, -30.0, -0.99),
        (np.inf, 30.0, 0.4999),
        needs_lateral=True,
    ),
    "blatz-ko": _ModelSpec(
        ("mu",), lambda x: BlatzKo(x[0]), lambda m: np.array([m]), (0.0,), (np.inf,)
    ),
}
"""Fittable models: name → parameter names (moduli [Pa]), builder, initial guess, bounds."""


@dataclass(frozen=True)
class FitResult:
    """Result of :func:`fit`.

    Attributes
    ----------
    model : str
    parameters, stderr : dict
        Fitted values and standard errors from the Jacobian (moduli [Pa]).
    median_relative_error : float
        Median of |P_fit − P| / |P| over the points with P ≠ 0 [-].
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
    scale = float(np.max(np.abs(p)))
    if not scale > 0:
        raise StretchcapError("column 'stress': all values are zero")
    weight = 1 / (np.abs(p) + 0.05 * scale)
    lat_scale = None if lat is None else max(float(np.max(np.abs(lat))), 1e-3)
    small = eps > 0
    mu0 = float(np.median(p[small][:5] / eps[small][:5])) / 3 if small.any() else scale / 3
    x0 = np.asarray(p0, dtype=float) if p0 is not None else spec.guess(abs(mu0) or scale)
    sx = np.where(np.abs(x0) > 0, np.abs(x0), 1.0)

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

    lower, upper = np.array(spec.lower), np.array(spec.upper)
    sol = least_squares(residuals, np.clip(x0, lower, upper), bounds=(lower, upper), x_scale=sx)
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
