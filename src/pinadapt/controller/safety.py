"""What a controller on hardware does that no simulation asks for: a torque limit that does
not wind up the estimate, and a guard against measurements that cannot be right.

**Torque limit and anti-windup.** The command is clipped to +-limit per joint; in a period
where a joint's command is clipped, that joint's sigma is left out of the adaptation input
u = Yx' sigma for every law (the estimate does not integrate an error the actuator could
not act on), and the other joints' adapt as usual.

**Measurement guard.** Before a period runs, its dt and measured state are checked: dt must
be positive and within ``dt_tolerance`` (relative) of the nominal period, q and dq finite,
and no joint may move more than ``max_jump`` [rad or m] since the last finite measurement
(so one wrong sample is refused with the one after it, and a lasting jump, a restart at
another pose, only once). A
refused period never reaches the law (the estimate is unchanged) and is answered by the
``policy``: ``"hold"`` the last accepted torque, ``"damp"`` a damping torque -D dq (D the
diagonal of K, zero where dq is not finite), ``"raise"`` a
:class:`~pinadapt.errors.MeasurementError`; ``"hold"`` and ``"damp"`` also warn
(:class:`~pinadapt.errors.MeasurementWarning`) the first time and every 1000th time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..validation import positive_scalar

#: What a guard does with a refused period.
POLICIES = ("hold", "damp", "raise")


@dataclass(frozen=True)
class MeasurementGuard:
    """The checks of a period's measurement, and what to do when one fails (see the module).

    Attributes:
        dt: the nominal control period [s].
        dt_tolerance: the largest relative difference of a period from ``dt``.
        max_jump: the largest change of any joint's position [rad or m] from the last finite
            measurement (inf: no check).
        policy: ``"hold"``, ``"damp"`` or ``"raise"``.

    """

    dt: float
    dt_tolerance: float = 0.5
    max_jump: float = 0.1
    policy: str = "hold"

    def __post_init__(self):
        positive_scalar(self.dt, "guard dt")
        positive_scalar(self.dt_tolerance, "guard dt_tolerance")
        if not self.max_jump > 0:
            raise InputError(f"guard max_jump must be > 0, got {self.max_jump!r}")
        if self.policy not in POLICIES:
            raise InputError(f"guard policy must be one of {POLICIES}, got {self.policy!r}")

    def problem(self, q, dq, dt, previous_q: np.ndarray | None) -> str | None:
        """What is wrong with this period's measurement, or None."""
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            return f"dt {dt!r} is not a number"
        if not dt > 0 or not math.isfinite(dt):
            return f"dt = {dt!r} s is not a positive period"
        if abs(dt - self.dt) > self.dt_tolerance * self.dt:
            return f"dt = {dt:.6g} s is more than {self.dt_tolerance:.0%} from {self.dt:g} s"
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        if not np.isfinite(q).all() or not np.isfinite(dq).all():
            return "the measured q or dq is not finite"
        if previous_q is not None and q.shape == previous_q.shape:
            jump = float(np.abs(q - previous_q).max(initial=0.0))
            if jump > self.max_jump:
                return f"q jumped by {jump:.3g} (more than {self.max_jump:g}) since the last period"
        return None
