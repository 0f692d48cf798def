"""stretchcap: nonlinear, anisotropic Poisson's ratios and capacitance models for
stretchable capacitive strain sensors.

The package implements and extends Rijkers et al., "Nonlinear Poisson's ratio for
modeling hyperelastic capacitive sensors" (the paper in ``shared/paper``).
Inside the library every quantity is SI (m, F, Pa, s) and strain is engineering
strain as a fraction (1.5 = 150 %).

The main entry points are here, each imported on first use (so ``import stretchcap`` stays
cheap): the paper's models (:func:`predict`, :func:`strain_from_capacitance`,
:class:`PoissonCurve`), a calibrated sensor (:func:`calibrate`, :class:`CalibratedModel`),
a campaign from the bench (:func:`read_manifest`, :func:`analyze`, which draws the report's
figures) or from the virtual lab (:func:`simulate_campaign`), and the solved sensor
(:func:`solve_sensor`, needs the ``fem`` extra). The subpackages hold the rest.
"""

from __future__ import annotations

from typing import Any

from stretchcap._lazy import attach
from stretchcap.errors import StretchcapError

# The public facade: name → the module that defines it. The library never reaches these
# names through the package root (tests/test_layers.py checks it), so the facade closes no
# import circle and breaks no layer.
_ENTRY_POINTS = {
    "PoissonCurve": "stretchcap.poisson",
    "predict": "stretchcap.capacitance",
    "strain_from_capacitance": "stretchcap.capacitance",
    "calibrate": "stretchcap.calibration",
    "CalibratedModel": "stretchcap.calibration",
    "read_manifest": "stretchcap.io",
    "analyze": "stretchcap.report",
    "simulate_campaign": "stretchcap.virtual_lab",
    "solve_sensor": "stretchcap.fem",
}
_SUBPACKAGES = ("capacitance", "poisson", "materials", "calibration", "fem", "design", "io",
                "pipeline", "report", "virtual_lab")  # fmt: skip
_facade, __dir__ = attach(__name__, _ENTRY_POINTS, _SUBPACKAGES)


def __getattr__(name: str) -> Any:
    """An entry point or subpackage on first use; ``__version__`` read from the installed
    metadata on first use (importlib.metadata costs ≈ 30 ms of every command's start-up)."""
    if name != "__version__":
        return _facade(name)
    from importlib.metadata import PackageNotFoundError, version

    try:
        value = version("stretchcap")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        value = "0.0.0"
    globals()["__version__"] = value
    return value


__all__ = ["StretchcapError", "__version__", *_ENTRY_POINTS]
