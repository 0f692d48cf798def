"""stretchcap: nonlinear, anisotropic Poisson's ratios and capacitance models for
stretchable capacitive strain sensors.

The package implements and extends Rijkers et al., "Nonlinear Poisson's ratio for
modeling hyperelastic capacitive sensors" (the paper in ``shared/paper``).
Inside the library every quantity is SI (m, F, Pa, s) and strain is engineering
strain as a fraction (1.5 = 150 %).
"""

from __future__ import annotations

from typing import Any

from stretchcap.errors import StretchcapError


def __getattr__(name: str) -> Any:
    """``__version__`` read from the installed metadata on first use (importlib.metadata
    costs ≈ 30 ms of every command's start-up)."""
    if name != "__version__":
        raise AttributeError(f"module 'stretchcap' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        value = version("stretchcap")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        value = "0.0.0"
    globals()["__version__"] = value
    return value


__all__ = ["StretchcapError", "__version__"]
