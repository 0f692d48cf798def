"""Packages that import their names on first use (PEP 562): importing the package costs
only what is used (``stretchcap.imaging`` without OpenCV's gauges, ``stretchcap.calibration``
without the fit). :func:`attach` makes a package's ``__getattr__`` and ``__dir__``.

Not public API; a base module (standard library only).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterable, Mapping
from typing import Any


def attach(
    package: str, where: Mapping[str, str], submodules: Iterable[str] = ()
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package``: a name of ``where`` is imported
    from the module it maps to, a name of ``submodules`` is that submodule of the package."""
    subs = tuple(submodules)

    def __getattr__(name: str) -> Any:
        if name in where:
            return getattr(importlib.import_module(where[name]), name)
        if name in subs:
            return importlib.import_module(f"{package}.{name}")
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        module = sys.modules[package]
        return sorted({*vars(module), *getattr(module, "__all__", ()), *where, *subs})

    return __getattr__, __dir__
