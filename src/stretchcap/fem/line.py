r"""The electrodes as a distributed RC line, and what a Cp–D meter shows for it.

Both electrodes are connected at the same end (the tabs of the near end); the far end is
open. Along the line, with V(x) between the electrodes and I(x) in the top electrode
(−I in the bottom one),

.. math:: \frac{dV}{dx} = -r I,\qquad \frac{dI}{dx} = -y V,\qquad
   r = \frac{R_{\square,\mathrm{top}} + R_{\square,\mathrm{bottom}}}{w},\qquad
   y = \omega c' (\tan\delta + j)
   :label: rc-line

per unit (deformed) length: r the two electrodes' resistance in series, c' the
capacitance per unit length (:mod:`stretchcap.fem.field`), tan δ the dielectric's loss. A
uniform segment of length ℓ has the transmission (ABCD) matrix

.. math:: \begin{pmatrix}\cosh\gamma\ell & Z_0\sinh\gamma\ell\\
   \sinh(\gamma\ell)/Z_0 & \cosh\gamma\ell\end{pmatrix},\qquad
   \gamma = \sqrt{r y},\quad Z_0 = \sqrt{r / y},
   :label: rc-abcd

segments chain by matrix products from the driven end, and with the far end open the
input impedance is Z = A/C of the product. The E4980A's Cp–D mode shows the parallel
equivalent of Z: with Y = 1/Z = G + jB, Cp = B/ω and D = G/B.

For a uniform line with ωRC ≪ 1 (R = rℓ, C = c'ℓ),
Z ≈ 1/(jωC) + R/3 − jωR²C/45: the line acts like R/3 in series, and the lumped correction
C_s = C_p (1 + D²), exact for one series resistor, errs by −D²/5 to leading order
(tests/test_fem_line.py).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from stretchcap.errors import StretchcapError

__all__ = ["Segment", "line_impedance", "cp_d", "lumped_cs"]


@dataclass(frozen=True)
class Segment:
    """A uniform piece of the line.

    Attributes
    ----------
    length : float
        Deformed length ℓ [m].
    capacitance_per_length : float
        c' [F/m].
    resistance_per_length : float
        r, both electrodes in series [Ω/m]; 0 for ideal conductors.
    tan_delta : float
        Loss tangent of the dielectric [-].
    """

    length: float
    capacitance_per_length: float
    resistance_per_length: float
    tan_delta: float = 0.0

    def __post_init__(self) -> None:
        if not (self.length > 0 and self.capacitance_per_length > 0):
            raise StretchcapError(
                f"line: a segment needs length > 0 and capacitance > 0 (got {self.length}, "
                f"{self.capacitance_per_length})"
            )
        if not (self.resistance_per_length >= 0 and self.tan_delta >= 0):
            raise StretchcapError("line: resistance and tan_delta must be >= 0")

    def abcd(self, omega: float) -> np.ndarray:
        """The segment's transmission matrix, Eq :eq:`rc-abcd`."""
        y = omega * self.capacitance_per_length * (self.tan_delta + 1j)
        r = self.resistance_per_length
        gl = np.sqrt(r * y) * self.length
        if abs(gl) < 1e-6:  # series to second order in γℓ: exact for r = 0, no 0/0
            return np.array(
                [[1 + gl**2 / 2, r * self.length * (1 + gl**2 / 6)],
                 [y * self.length * (1 + gl**2 / 6), 1 + gl**2 / 2]]
            )  # fmt: skip
        z0 = np.sqrt(r / y)
        return np.array([[np.cosh(gl), z0 * np.sinh(gl)], [np.sinh(gl) / z0, np.cosh(gl)]])


def line_impedance(segments: Sequence[Segment], frequency: float) -> complex:
    """Input impedance of the chained segments, driven at the first, open at the last [Ω]."""
    if not segments:
        raise StretchcapError("line: no segments")
    if not frequency > 0:
        raise StretchcapError(f"line: frequency must be > 0 (got {frequency})")
    omega = 2 * np.pi * frequency
    m = np.eye(2, dtype=complex)
    for s in segments:
        m = m @ s.abcd(omega)
    return complex(m[0, 0] / m[1, 0])


def cp_d(segments: Sequence[Segment], frequency: float) -> tuple[float, float]:
    """The meter's Cp [F] and D [-] for the line (its parallel equivalent circuit)."""
    y = 1 / line_impedance(segments, frequency)
    b = y.imag
    return b / (2 * np.pi * frequency), y.real / b


def lumped_cs(cp: float, d: float) -> float:
    """The lumped correction C_s = C_p (1 + D²) of one series resistor [F]."""
    return cp * (1 + d**2)
