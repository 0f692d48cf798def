"""Comparing the models against a measured capacitance (Figure 2a of the paper)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from stretchcap import paper
from stretchcap.capacitance.dispatch import predict
from stretchcap.capacitance.inverse import strain_from_capacitance
from stretchcap.capacitance.models import DEFAULT_INCOMPRESSIBLE_SUM
from stretchcap.errors import ModelDomainError
from stretchcap.poisson import NuLike, as_curve

__all__ = ["CONSTANT_NU_STRAIN", "paper_model_set", "model_errors"]

CONSTANT_NU_STRAIN = paper.CONSTANT_NU_STRAIN
"""Strain whose measured ν the paper's constant-ν models use (5 %)."""


def paper_model_set(
    nu_w: NuLike,
    nu_t: NuLike,
    incompressible_sum: float = DEFAULT_INCOMPRESSIBLE_SUM,
    at: float = CONSTANT_NU_STRAIN,
) -> dict[str, dict[str, object]]:
    """The paper's Figure 2a/2b model set, as model name → parameters (without ``c0``).

    The constant-ν models take the ratios at ``at`` (the paper: 5 % strain), the empirical
    ones the whole curves; ``empirical-incompressible`` uses ν_t = K − ν_w(ε).
    """
    w, t = as_curve(nu_w, "nu_w"), as_curve(nu_t, "nu_t")
    at_strain = np.array(at, dtype=float)  # a curve is called with an array of strains
    w5, t5 = float(np.asarray(w(at_strain))), float(np.asarray(t(at_strain)))
    return {
        "isotropic": {},
        "linear-elastic": {"nu_w": w5, "nu_t": t5},
        "hyperelastic": {"nu_w": w5, "nu_t": t5},
        "hyperelastic-incompressible": {"nu_w": w5},
        "empirical": {"nu_w": w, "nu_t": t},
        "empirical-incompressible": {"nu_w": w, "incompressible_sum": incompressible_sum},
    }


def model_errors(
    strain: float, capacitance: float, c0: float, models: Mapping[str, Mapping[str, object]]
) -> dict[str, dict[str, float]]:
    """Each model's error at one strain against a reference (measured) capacitance.

    Returns, per model, ``capacitance_error`` = C_model(ε)/C_ref − 1 and ``strain_error`` =
    ε_model(C_ref)/ε − 1, the relative error of the strain a controller would read through
    that model (−0.14 = 14 % low). A model that cannot reach C_ref (past a pole) or is not
    defined at ε gives NaN.
    """
    out = {}
    for name, params in models.items():
        try:
            c = float(predict(strain, name, c0=c0, **params))
        except ModelDomainError:
            c = np.nan
        e = float(strain_from_capacitance(capacitance, name, errors="nan", c0=c0, **params))
        out[name] = {"capacitance_error": c / capacitance - 1.0, "strain_error": e / strain - 1.0}
    return out
