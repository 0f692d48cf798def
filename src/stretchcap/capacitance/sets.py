"""Many parameter sets of one model at once: the draws behind a calibrated model's band.

A :class:`ParameterSets` is built once (each set's log ratio and C0; for the effective
exponent of Eq 5, C/C0 = (1+ε)^n(ε) with n a polynomial, which every calibrated model is,
the sets' coefficients as one matrix). It then predicts C(ε) and reads strain from
capacitance for all its sets together: the band of a reading and its prediction interval
cost a few array operations over the sets instead of one call of :func:`predict` or
:func:`strain_from_capacitance` per draw (issue 13 item 3: ``stretchcap strain
--model-file`` reads through 200 draws as it starts). :func:`strains_of_parameter_sets`
builds the sets and reads through them in one call.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from stretchcap._arrays import as_float_array, check_positive, check_strain
from stretchcap.capacitance import inverse
from stretchcap.capacitance._ratios import _LogRatio, _Power
from stretchcap.capacitance.registry import _build, _check_domain
from stretchcap.errors import StretchcapError

__all__ = ["ParameterSets", "strains_of_parameter_sets"]


class ParameterSets:
    """Parameter sets of one registered model, each with its ``c0``, evaluated together.

    Parameters
    ----------
    model : str
        A registered model name.
    parameter_sets : sequence of dict
        ``c0`` [F] and the model's parameters, as for :func:`predict`, one dict per set.
    """

    def __init__(self, model: str, parameter_sets: Sequence[Mapping[str, object]]) -> None:
        c0, lrs = [], []
        for i, params in enumerate(parameter_sets):
            params = dict(params)
            if "c0" not in params:
                raise StretchcapError(f"parameter set {i} of model {model!r} has no c0")
            c0.append(check_positive(params.pop("c0"), "c0"))
            lrs.append(_build(model, params))
        self.model = model
        self.c0 = np.array(c0, dtype=float)
        self._lrs = lrs
        self._coef = _exponent_matrix(lrs)

    def __len__(self) -> int:
        return len(self._lrs)

    def predict(self, strain: ArrayLike) -> np.ndarray:
        """Capacitance [F] at ``strain`` [-] by every set: shape ``(len(self), *shape)``.

        Row k is ``predict(strain, model, **parameter_sets[k])`` (to rounding); a NaN strain
        gives NaN (a reading no set read), a strain outside a set's domain raises
        :class:`ModelDomainError` as :func:`predict` does.
        """
        eps = check_strain(strain, allow_nan=True)
        for lr in self._lrs if self._coef is None else self._lrs[:1]:  # one domain: (−1, ∞)
            _check_domain(lr, eps, self.model)
        flat = eps.reshape(1, -1)
        if not len(self):
            return np.empty((0, *eps.shape))
        with np.errstate(invalid="ignore"):
            if self._coef is not None:
                g = inverse._power_g(self._coef, flat[0], np.log1p(flat[0]))
            else:
                g = np.stack([np.asarray(lr.g(flat[0]), float) for lr in self._lrs])
        shape = (len(self), *eps.shape)
        out: np.ndarray = (self.c0[:, None] * np.exp(g)).reshape(shape)
        return out

    def strains(self, capacitance: ArrayLike) -> np.ndarray:
        """Strain [-] read from ``capacitance`` [F] by every set: shape
        ``(len(self), *shape)``; see :func:`~stretchcap.capacitance.strains_of_parameter_sets`."""
        c = as_float_array(capacitance, "capacitance")
        with np.errstate(divide="ignore", invalid="ignore"):
            y = np.log(c.reshape(1, -1) / self.c0[:, None])
        if not len(self):
            return np.empty((0, *c.shape))
        if self._coef is not None and len(self) > 1:
            out = inverse._power_strains(self._lrs, self._coef, y)
        else:
            out = np.stack(
                [inverse._strains_of_one(lr, row) for lr, row in zip(self._lrs, y, strict=True)]
            )
        return out.reshape(len(self), *c.shape)


def _exponent_matrix(lrs: Sequence[_LogRatio]) -> np.ndarray | None:
    """The exponents' polynomial coefficients of sets of C/C0 = (1+ε)^n(ε), one row per set
    (constant first, padded with zeros); None when a set is another kind of model."""
    polys = []
    for lr in lrs:
        if type(lr) is not _Power or callable(lr.exponent):
            return None
        polys.append(tuple(lr.exponent))
    if not polys:
        return None
    coef = np.zeros((len(polys), max(len(p) for p in polys)))
    for i, p in enumerate(polys):
        coef[i, : len(p)] = p
    return coef


def strains_of_parameter_sets(
    capacitance: ArrayLike, model: str, parameter_sets: Sequence[Mapping[str, object]]
) -> np.ndarray:
    """Strain read from ``capacitance`` by each of several parameter sets of one model.

    Row k is ``strain_from_capacitance(capacitance, model, errors="nan", **parameter_sets[k])``
    (to the inverse's own accuracy, 1e-10 in strain): the band of a calibrated model reads
    each reading through its 200 bootstrap draws. A set whose inverse table is not cached
    is not tabulated: its monotone branch is found on the table's grid, only as far out as
    the readings need, and each reading is bracketed between two grid points and solved
    there by Newton–bisection, which costs a few readings' worth of work instead of an
    8193-point table per set. Sets of the effective exponent (C/C0 = (1+ε)^n(ε), n a
    polynomial) are solved all together, with array operations over the sets.
    :class:`ParameterSets` keeps the built sets for more readings.

    Parameters
    ----------
    capacitance : array_like
        Capacitance [F].
    model : str
        A registered model name.
    parameter_sets : sequence of dict
        ``c0`` [F] and the model's parameters, as for :func:`predict`, one dict per set.

    Returns
    -------
    numpy.ndarray
        Strain [-], shape ``(len(parameter_sets), *np.shape(capacitance))``; NaN where a
        set's monotone branch does not reach the reading.
    """
    return ParameterSets(model, parameter_sets).strains(capacitance)
