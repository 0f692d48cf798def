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
optionally with measured lateral strains; :func:`fit_modes` fits uniaxial, equibiaxial and
pure-shear data jointly (multi-start for models of more than two parameters); both check
Drucker stability in every mode (:func:`stability_by_mode`).

One registry (:mod:`~stretchcap.materials.registry`) declares every parameter once, with its
name, file key, unit and bounds (:class:`Parameter`): :data:`MATERIALS` (the models by the
name files give them, read by :func:`material_from_dict`) and :data:`MODELS` (the fittable
models, whose bounds :func:`fit` uses) are built from it, and :func:`field_units` gives the
file keys and units the CLI prints.

Package layout: :mod:`~stretchcap.materials.models` (the strain-energy models),
:mod:`~stretchcap.materials.registry`, :mod:`~stretchcap.materials.loading` (loading modes,
uniaxial response, stability) and :mod:`~stretchcap.materials.fitting`.
"""

from __future__ import annotations

from stretchcap.materials.fitting import FIT_FLAGS, FitResult, fit, fit_modes
from stretchcap.materials.loading import (
    MODES,
    UniaxialResponse,
    check_stability,
    loading_mode,
    secant_modulus,
    stability_by_mode,
    uniaxial,
)
from stretchcap.materials.models import (
    BlatzKo,
    CompressibleNeoHooke,
    Hyperfoam,
    Material,
    MooneyRivlin,
    NeoHooke,
    Ogden,
    Yeoh,
)
from stretchcap.materials.registry import (
    MATERIALS,
    MODELS,
    MPA,
    FitModel,
    MaterialSpec,
    Parameter,
    field_units,
    material_from_dict,
    register_material,
)

__all__ = [
    "Material",
    "NeoHooke",
    "MooneyRivlin",
    "Yeoh",
    "Ogden",
    "CompressibleNeoHooke",
    "Hyperfoam",
    "BlatzKo",
    "Parameter",
    "MaterialSpec",
    "MATERIALS",
    "FitModel",
    "MODELS",
    "MPA",
    "field_units",
    "material_from_dict",
    "register_material",
    "UniaxialResponse",
    "uniaxial",
    "loading_mode",
    "secant_modulus",
    "check_stability",
    "FitResult",
    "fit",
    "fit_modes",
    "FIT_FLAGS",
    "MODES",
    "stability_by_mode",
]
