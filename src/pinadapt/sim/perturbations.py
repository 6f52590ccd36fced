"""What the plant meets and the controller does not know: payloads that join the robot at
a given time, and disturbance torques.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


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
    """tau_d(t) = amplitude * sin(frequency * t) on every joint [N m]; the paper's is
    amplitude 5 N m, frequency 200 rad/s.
    """

    amplitude: float
    frequency: float

    def __call__(self, t: float) -> float:
        """The disturbance torque at t [s] (the same on every joint)."""
        return self.amplitude * math.sin(self.frequency * t)
