"""stretchcap: nonlinear, anisotropic Poisson's ratios and capacitance models for
stretchable capacitive strain sensors.

The package implements and extends Rijkers et al., "Nonlinear Poisson's ratio for
modeling hyperelastic capacitive sensors" (the paper in ``shared/paper``).
Inside the library every quantity is SI (m, F, Pa, s) and strain is engineering
strain as a fraction (1.5 = 150 %).
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from stretchcap.errors import StretchcapError

try:
    __version__ = version("stretchcap")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

__all__ = ["StretchcapError", "__version__"]
