"""What the plant meets and the controller does not know: payloads that join the robot at
a given time, and disturbance torques.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Payload:
    """A point mass that joins the robot at ``time`` [s]: ``mass`` [kg] at ``offset`` (3,) [m]
    in the frame of ``link``.
    """

    time: float
    mass: float
    link: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class SineDisturbance:
    """tau_d(t) = amplitude * sin(frequency * t) on every joint [N m], frequency in rad/s;
    the paper's is amplitude 5 N m, frequency 200 rad/s. ``amplitude`` may be an (nv,)
    array (one per joint).
    """

    amplitude: Any
    frequency: float

    def __call__(self, t: float) -> Any:
        """The disturbance torque at t [s]: a scalar (every joint) or (nv,)."""
        return self.amplitude * math.sin(self.frequency * t)
