r"""Capacitance models of a stretchable parallel-plate sensor (Eqs 4-6 of the paper).

Every model gives the capacitance of the stretchable area at engineering strain ε from its
value at rest C0 and the sensor's Poisson's ratios in width (ν_w) and thickness (ν_t):

===============================  ==============================================  ======
model name                       capacitance                                     source
===============================  ==============================================  ======
``isotropic``                    C0 (1 + ε)                                      Eq 6
``linear-elastic``               C0 (1 + ε)(1 − ν_w ε) / (1 − ν_t ε)             Eq 4
``hyperelastic``                 C0 (1 + ε)^(1 − ν_w + ν_t), constant ν          Eq 5
``hyperelastic-incompressible``  C0 (1 + ε)^(2 (1 − ν_w)), ν_t = 1 − ν_w         Eq 5
``empirical``                    C0 (1 + ε)^(1 − ν_w(ε) + ν_t(ε))                Eq 5
``empirical-incompressible``     C0 (1 + ε)^(1 − ν_w(ε) + K − ν_w(ε)), K = 0.94  Eq 5
===============================  ==============================================  ======

With Hencky ratios (Eq 3) the width is w0 (1+ε)^(−ν_w) and the thickness t0 (1+ε)^(−ν_t),
so Eq 1 gives Eq 5; because Eq 3 is a secant definition, a strain-dependent ν(ε) enters the
exponent unchanged (the paper's empirical model). Eq 4 uses the Cauchy form (Eq 2) and has a
pole at ε = 1/ν_t.

:func:`predict` dispatches by name; :func:`strain_from_capacitance` inverts every model
(vectorised, to 1e-10 in strain) on the monotone branch that contains ε = 0 and refuses,
or returns NaN for, a capacitance no strain of that branch gives.

Each model is registered with its parameter table (:class:`ModelParameter`: name, unit,
default, kind, description) through :func:`register_model`, the one way into
:data:`MODELS` for the built-in models and for new ones; :func:`predict`, the inverse, the
CLI and the docs read ``MODELS[name].parameters``. A name is registered once: a second
registration under it is refused.

Package layout: :mod:`~stretchcap.capacitance.registry` (the table and
:func:`register_model`), :mod:`~stretchcap.capacitance.models` (one public function per
model), :mod:`~stretchcap.capacitance.dispatch` (:func:`predict`, transition correction,
gauge factors), :mod:`~stretchcap.capacitance.inverse` and
:mod:`~stretchcap.capacitance.comparison` (Figure 2a). Importing it loads neither pandas,
SciPy, OpenCV nor matplotlib.
"""

from __future__ import annotations

from stretchcap.capacitance.comparison import CONSTANT_NU_STRAIN, model_errors, paper_model_set
from stretchcap.capacitance.dispatch import (
    gauge_factor,
    local_gauge_factor,
    predict,
    transition_area,
)
from stretchcap.capacitance.inverse import (
    invertible_range,
    strain_domain,
    strain_from_capacitance,
)
from stretchcap.capacitance.models import (
    DEFAULT_INCOMPRESSIBLE_SUM,
    effective_exponent,
    empirical,
    empirical_incompressible,
    hyperelastic,
    hyperelastic_incompressible,
    isotropic,
    laminate,
    linear_elastic,
)
from stretchcap.capacitance.registry import (
    DEFAULT_TRANSITION_FACTOR,
    MODELS,
    REQUIRED,
    ModelParameter,
    ModelSpec,
    register_model,
)
from stretchcap.capacitance.sets import ParameterSets, strains_of_parameter_sets

__all__ = [
    "isotropic",
    "linear_elastic",
    "hyperelastic",
    "hyperelastic_incompressible",
    "empirical",
    "empirical_incompressible",
    "effective_exponent",
    "laminate",
    "transition_area",
    "predict",
    "strain_from_capacitance",
    "strains_of_parameter_sets",
    "ParameterSets",
    "invertible_range",
    "strain_domain",
    "gauge_factor",
    "local_gauge_factor",
    "MODELS",
    "ModelSpec",
    "ModelParameter",
    "REQUIRED",
    "register_model",
    "DEFAULT_INCOMPRESSIBLE_SUM",
    "DEFAULT_TRANSITION_FACTOR",
    "CONSTANT_NU_STRAIN",
    "paper_model_set",
    "model_errors",
]
