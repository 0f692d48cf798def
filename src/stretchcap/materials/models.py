r"""The strain-energy models: one frozen dataclass per model, parameters in SI ([Pa]).

See :mod:`stretchcap.materials` for the conventions (Eqs :eq:`cauchy`, :eq:`nominal-free`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from stretchcap._arrays import FloatArray
from stretchcap.errors import StretchcapError

__all__ = [
    "Material",
    "NeoHooke",
    "MooneyRivlin",
    "Yeoh",
    "Ogden",
    "CompressibleNeoHooke",
    "Hyperfoam",
    "BlatzKo",
]


def _tuple(x: ArrayLike) -> tuple[float, ...]:
    return tuple(float(v) for v in np.atleast_1d(x))


def _floats(
    l1: ArrayLike, l2: ArrayLike, l3: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The three principal stretches as float arrays (not broadcast)."""
    return (
        np.asarray(l1, dtype=np.float64),
        np.asarray(l2, dtype=np.float64),
        np.asarray(l3, dtype=np.float64),
    )


def _stacked(l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
    """The three principal stretches broadcast and stacked, shape ``(3, ...)``, float."""
    return np.stack(np.broadcast_arrays(l1, l2, l3)).astype(float)


def _total(terms: Iterable[FloatArray]) -> FloatArray:
    """The sum of a model's terms (as the built-in ``sum``, typed)."""
    return sum(terms, start=np.zeros((), dtype=np.float64))


@dataclass(frozen=True)
class Material:
    """Base of the strain-energy models; see the module docstring for the conventions."""

    incompressible: ClassVar[bool] = False
    name: ClassVar[str] = ""

    def energy(
        self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike
    ) -> FloatArray:  # pragma: no cover - abstract
        """Strain energy density W(λ1, λ2, λ3) [J/m³ = Pa]."""
        raise NotImplementedError

    def gradient(
        self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike
    ) -> FloatArray:  # pragma: no cover - abstract
        """∂W/∂λi, shape ``(3, ...)`` [Pa]."""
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
    def parameters(self) -> dict[str, float | tuple[float, ...]]:
        """The model's parameters as a dict (moduli in [Pa])."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def _validate(self, checks: dict[str, tuple[object, bool]]) -> None:
        for what, (value, ok) in checks.items():
            if not ok:
                raise StretchcapError(f"{self.name}: {what} (got {value})")

    def cauchy(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        """Principal Cauchy stresses of a compressible model, Eq :eq:`cauchy` [Pa].

        For an incompressible model the pressure is undetermined: this returns the
        deviatoric-free part :math:`\\lambda_i\\,\\partial W/\\partial\\lambda_i` (add −p).
        """
        l1, l2, l3 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (l1, l2, l3)))
        g = self.gradient(l1, l2, l3)
        lam: FloatArray = np.stack([l1, l2, l3])
        return lam * g if self.incompressible else lam * g / (l1 * l2 * l3)


def _invariant_gradient(
    w1: float | FloatArray, w2: float, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike
) -> FloatArray:
    """∂W/∂λi from ∂W/∂I1 = w1 and ∂W/∂I2 = w2 (I2 = Σ λj²λk²)."""
    lam: FloatArray = np.stack(np.broadcast_arrays(l1, l2, l3))
    i1: FloatArray = np.sum(lam**2, axis=0)
    return 2 * lam * (w1 + w2 * (i1 - lam**2))


@dataclass(frozen=True)
class NeoHooke(Material):
    r"""Incompressible neo-Hookean solid, :math:`W = \frac{\mu}{2}(I_1 - 3)`.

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

    def energy(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        l1, l2, l3 = _floats(l1, l2, l3)
        i1: FloatArray = np.square(l1) + np.square(l2) + np.square(l3)
        return 0.5 * self.mu * (i1 - 3)

    def gradient(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        return self.mu * _stacked(l1, l2, l3)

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

    def energy(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        lam2 = _stacked(l1, l2, l3) ** 2
        i1: FloatArray = lam2.sum(axis=0)
        i2: FloatArray = lam2[0] * lam2[1] + lam2[1] * lam2[2] + lam2[2] * lam2[0]
        return self.C10 * (i1 - 3) + self.C01 * (i2 - 3)

    def gradient(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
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

    def _i1m3(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        l1, l2, l3 = _floats(l1, l2, l3)
        i1: FloatArray = np.square(l1) + np.square(l2) + np.square(l3)
        return i1 - 3

    def energy(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        l1, l2, l3 = _floats(l1, l2, l3)
        x = self._i1m3(l1, l2, l3)
        return self.C10 * x + self.C20 * x**2 + self.C30 * x**3

    def gradient(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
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
            }
        )
        self._validate(  # after the term counts: the modulus needs them equal
            {
                "shear modulus ½ Σ mu_p alpha_p must be > 0": (
                    self.shear_modulus,
                    self.shear_modulus > 0,
                ),
            }
        )

    def energy(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        l1, l2, l3 = _floats(l1, l2, l3)
        return _total(
            m / a * (np.power(l1, a) + np.power(l2, a) + np.power(l3, a) - 3)
            for m, a in zip(self.mu, self.alpha, strict=True)
        )

    def gradient(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        lam = _stacked(l1, l2, l3)
        return _total(m * lam ** (a - 1) for m, a in zip(self.mu, self.alpha, strict=True))

    @property
    def shear_modulus(self) -> float:
        return 0.5 * float(np.dot(self.mu, self.alpha))


def _poisson_from_moduli(bulk: float, mu: float) -> float:
    return (3 * bulk - 2 * mu) / (2 * (3 * bulk + mu))


def _check_poisson(material: Material, nu: ArrayLike) -> None:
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

    def energy(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        l1, l2, l3 = _floats(l1, l2, l3)
        j = l1 * l2 * l3
        i1: FloatArray = np.square(l1) + np.square(l2) + np.square(l3)
        return 0.5 * self.mu * (j ** (-2 / 3) * i1 - 3) + 0.5 * self.bulk * (j - 1) ** 2

    def gradient(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        lam = _stacked(l1, l2, l3)
        j: FloatArray = np.prod(lam, axis=0)
        i1: FloatArray = np.sum(lam**2, axis=0)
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

    def __init__(self, mu: ArrayLike, alpha: ArrayLike, poisson: ArrayLike = 0.0) -> None:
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
    def parameters(self) -> dict[str, float | tuple[float, ...]]:
        return {"mu": self.mu, "alpha": self.alpha, "poisson": self.poisson_p}

    def _terms(self) -> Iterator[tuple[float, float, float]]:
        for m, a, nu in zip(self.mu, self.alpha, self.poisson_p, strict=True):
            yield m, a, nu / (1 - 2 * nu)

    def energy(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        l1, l2, l3 = _floats(l1, l2, l3)
        j = l1 * l2 * l3
        return _total(
            2 * m / a**2 * (l1**a + l2**a + l3**a - 3 + (j ** (-a * b) - 1) / b)
            if b != 0
            else 2 * m / a**2 * (l1**a + l2**a + l3**a - 3 - a * np.log(j))
            for m, a, b in self._terms()
        )

    def gradient(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        lam = _stacked(l1, l2, l3)
        j: FloatArray = np.prod(lam, axis=0)
        return _total(
            2 * m / a * (lam ** (a - 1) - j ** (-a * b) / lam) for m, a, b in self._terms()
        )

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

    def energy(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        l1, l2, l3 = _floats(l1, l2, l3)
        return 0.5 * self.mu * (l1**-2.0 + l2**-2.0 + l3**-2.0 + 2 * l1 * l2 * l3 - 5)

    def gradient(self, l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> FloatArray:
        lam = _stacked(l1, l2, l3)
        j: FloatArray = np.prod(lam, axis=0)
        return self.mu * (j / lam - lam**-3.0)

    @property
    def shear_modulus(self) -> float:
        return self.mu

    @property
    def poisson(self) -> float:
        return 0.25
