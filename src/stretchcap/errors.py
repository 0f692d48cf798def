"""Errors raised by stretchcap.

Every error a user can cause is a :class:`StretchcapError`, which is also a
:class:`ValueError`, so callers that only know the standard library can catch it.
The command line turns it into one line ``stretchcap: error: ...`` and exit code 2.
"""

from __future__ import annotations

__all__ = [
    "StretchcapError",
    "InputFileError",
    "InputReadError",
    "ModelDomainError",
    "ConvergenceError",
    "ClusterError",
    "StretchcapWarning",
]


class StretchcapError(ValueError):
    """Base class of every error stretchcap raises for bad input or an impossible request."""


class InputFileError(StretchcapError):
    """A file that cannot be read as what it claims to be.

    Parameters
    ----------
    path : str or path-like
        The file.
    message : str
        What is wrong.
    line : int, optional
        1-based line number where the problem is, when known.
    """

    def __init__(self, path: object, message: str, line: int | None = None) -> None:
        self.path = str(path)
        self.line = line
        self.reason = message
        where = f"{self.path}, line {line}" if line is not None else self.path
        super().__init__(f"{where}: {message}")


class InputReadError(InputFileError):
    """An input file that could not be read at all (missing, no permission, an I/O error):
    a fault of the file system where it was read, not of the data, and possibly passing;
    a cluster tries the sample on another worker, and never caches it as excluded."""


class ModelDomainError(StretchcapError):
    """A value outside the domain where a model is defined (a strain past a pole, say)."""


class ConvergenceError(StretchcapError):
    """A numerical solve that did not converge; the message says where."""


class ClusterError(StretchcapError):
    """A Dask cluster a run cannot use: no scheduler at the address, no worker, a worker
    running other stretchcap code, or no worker that can reach the campaign and the
    output (:mod:`stretchcap.pipeline.cluster`)."""


class StretchcapWarning(UserWarning):
    """A note of ours (a reader's, a fit's): shown as ``stretchcap: note: …`` and kept in a
    sample's notes. Every other warning, a library's own (SciPy's OptimizeWarning, which is a
    UserWarning too, NumPy's RuntimeWarning), is never shown as a note."""
