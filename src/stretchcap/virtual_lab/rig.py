"""The virtual rig: an LCR meter, a camera and a tensile signal from the virtual lab's physics.

:class:`VirtualRig` draws one sample of a design as :func:`~.campaign.simulate_campaign`
does (:func:`~.physics.draw_sample`: the same seed gives the same sample) and implements
the interfaces of :mod:`stretchcap.instruments` on a :class:`~stretchcap.instruments.Clock`
that runs ``speed_up`` times faster than real time: the meter answers with the Cp-D
reading of the true state (:func:`~.physics.lcr_log`, Eq S2 with noise) after its
measurement time (:data:`stretchcap.paper.LCR_MEASUREMENT_TIME`), the tensile signal is the
Bluehill log (:func:`~.physics.tensile_log`, 50 Hz, with noise) interpolated at the clock's
time, and the camera renders the true state (:class:`~.render.Renderer`) or cycles through
pre-rendered images. The rig's tensile test starts when the rig is made (tensile time 0 at
clock time 0); the host and tensile clocks are one here, so the manifest's
``clock_offset_s`` is 0.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

from stretchcap import paper
from stretchcap.errors import StretchcapError
from stretchcap.instruments.base import Clock, Frame, LCRReading, TensileReading
from stretchcap.virtual_lab.physics import (
    DESIGNS,
    Pull,
    campaign_eps_r,
    draw_sample,
    lcr_log,
    paper_ratios,
    tensile_log,
    true_state,
)
from stretchcap.virtual_lab.render import Renderer, camera

__all__ = ["VirtualRig", "VirtualLCR", "VirtualCamera", "VirtualTensile", "sample_number"]


def sample_number(sample_id: str) -> int:
    """The number at the end of a sample id (``"standard-2"`` → 2), 1 without one."""
    m = re.search(r"(\d+)$", sample_id)
    return int(m.group(1)) if m else 1


class VirtualRig:
    """One virtual sample on a virtual bench.

    Parameters
    ----------
    design : str
        A name from :data:`~.physics.DESIGNS`.
    number : int
        The sample's number within its design (its draws as in a simulated campaign).
    view : {"width", "thickness"} or None, optional
        The camera's view; by default width for odd numbers, thickness for even ones, none
        for prediction-only designs (as the virtual lab does).
    seed : int
        The campaign's seed.
    speed_up : float
        How much faster than real time the rig's clock runs [-].
    frame_scale : float
        Scale of the frames against :data:`~.physics.VIEWS` [-].
    images : sequence of ndarray, optional
        Pre-rendered frames the camera cycles through instead of rendering (benchmarks).
    """

    def __init__(
        self,
        design: str = "standard",
        number: int = 1,
        view: str | None = None,
        seed: int = 0,
        speed_up: float = 1.0,
        frame_scale: float = 1.0,
        images: Sequence[np.ndarray] | None = None,
    ) -> None:
        if design not in DESIGNS:
            raise StretchcapError(f"unknown design {design!r}; valid: {', '.join(DESIGNS)}")
        d = DESIGNS[design]
        if view is None and d.measure_poisson:
            view = "width" if number % 2 else "thickness"
        self.sample = draw_sample(
            d,
            number,
            view,
            paper_ratios(design),
            campaign_eps_r(),
            seed,
            list(DESIGNS).index(design),
            frame_scale,
        )
        g = self.sample.geometry
        self.pull = Pull(g.stretchable_length, self.sample.speed)
        self.clock = Clock(speed_up)
        rng = np.random.default_rng(self.sample.lab_seed)
        self._log = tensile_log(self.sample, self.pull, rng)
        self.lcr = VirtualLCR(self, rng)
        self.tensile = VirtualTensile(self)
        self.camera = None if view is None and images is None else VirtualCamera(self, rng, images)

    @property
    def duration_s(self) -> float:
        """The whole test, both holds and a second after [s]."""
        return self.pull.duration + 1.0

    @property
    def l0_mm(self) -> float:
        """L0, the stretchable length after precycling [mm]."""
        return round(self.sample.geometry.stretchable_length * 1e3, 1)

    @property
    def px_per_mm(self) -> float | None:
        """The camera's scale [px/mm]; None without a view."""
        return None if self.sample.view is None else round(camera(self.sample)[0] * 1e-3, 6)

    def state(self, t: float) -> dict[str, np.ndarray]:
        """The true state at clock time ``t`` [s] (one-element arrays, SI)."""
        return true_state(self.sample, self.pull, np.array([t]))


class VirtualLCR:
    """The rig's E4980A: one Cp-D reading of the true state per measurement time."""

    def __init__(self, rig: VirtualRig, rng: np.random.Generator) -> None:
        self.name = "virtual LCR meter"
        self._rig, self._rng = rig, rng
        self.period = paper.LCR_MEASUREMENT_TIME[("SHORT", paper.LCR_FREQUENCY)]

    def identify(self) -> str:
        """A virtual meter's ``*IDN?``."""
        return "stretchcap,virtual E4980A,0,0"

    def configure(
        self,
        function: str = "CPD",
        frequency: float = paper.LCR_FREQUENCY,
        level: float = 1.0,
        integration: str = "SHORT",
        averaging: int = 1,
    ) -> None:
        """CPD with SHORT integration at a frequency of :data:`paper.LCR_MEASUREMENT_TIME`."""
        key = (integration.upper(), float(frequency))
        if function.upper() != "CPD" or key not in paper.LCR_MEASUREMENT_TIME:
            raise StretchcapError(
                f"{self.name}: simulates CPD with {list(paper.LCR_MEASUREMENT_TIME)}, "
                f"not {function} {key}"
            )
        self.period = paper.LCR_MEASUREMENT_TIME[key] * max(1, int(averaging))

    def read(self) -> LCRReading:
        """Wait the measurement time, then the reading of the state at its midpoint."""
        clock = self._rig.clock
        t0 = clock.now()
        clock.sleep(self.period)
        t = 0.5 * (t0 + clock.now())
        reading = lcr_log(self._rig.sample, self._rig.state(t), self._rng)
        return LCRReading(t, float(reading["cp"][0]), float(reading["d"][0]))

    def close(self) -> None:
        """Nothing to release."""


class VirtualTensile:
    """The rig's tensile signal: the Bluehill log interpolated at the clock's time."""

    def __init__(self, rig: VirtualRig) -> None:
        self.name = "virtual tensile machine"
        self._rig = rig

    def read(self) -> TensileReading:
        """Extension [m] and load [N] now."""
        t = self._rig.clock.now()
        log = self._rig._log
        x = float(np.interp(t, log["time"], log["extension"]))
        return TensileReading(t, x, float(np.interp(t, log["time"], log["load"])))

    def close(self) -> None:
        """Nothing to release."""


class VirtualCamera:
    """The rig's camera: renders the true state, or cycles through pre-rendered images."""

    def __init__(
        self,
        rig: VirtualRig,
        rng: np.random.Generator,
        images: Sequence[np.ndarray] | None = None,
    ) -> None:
        self.name = "virtual camera"
        self._rig = rig
        self._images = None if images is None else list(images)
        self._renderer = Renderer(rig.sample, rng) if self._images is None else None
        self.count = 0

    def grab(self) -> Frame:
        """One frame of the state now."""
        t = self._rig.clock.now()
        if self._images is not None:
            image = self._images[self.count % len(self._images)]
        else:
            assert self._renderer is not None
            state = {k: float(v[0]) for k, v in self._rig.state(t).items()}
            image = self._renderer.render(state)
        self.count += 1
        return Frame(t, image)

    def close(self) -> None:
        """Nothing to release."""
