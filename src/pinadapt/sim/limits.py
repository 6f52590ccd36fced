"""Desired motions that stay inside the joint limits.

A default motion moves each joint by an excursion from a start configuration. Here each
joint with position limits starts inside them (5 % of the range from either end), moves
towards the side with more room and by at most that room, and no faster than 80 % of its
velocity limit; joints without limits (continuous, or none declared) keep the requested
excursion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.robot import Robot

#: Fraction of a joint's range kept free at either end.
RANGE_MARGIN = 0.05
#: Fraction of a joint's velocity limit a default motion may reach.
SPEED_FRACTION = 0.8


@dataclass(frozen=True)
class Excursion:
    """Where each joint starts and how far it moves.

    Attributes:
        start: the start configuration (nq,), inside the limits.
        amplitude: signed excursion per degree of freedom (nv,) [rad or m].
        notes: one line per joint whose start or excursion was changed, and why.

    """

    start: np.ndarray
    amplitude: np.ndarray
    notes: tuple[str, ...]


def fit_excursion(
    robot: Robot, start: np.ndarray, amplitude: float, speed_per_amplitude: np.ndarray
) -> Excursion:
    """The excursion ``amplitude`` [rad or m] per joint from ``start`` (nq,), fitted into the
    robot's position limits and, with ``speed_per_amplitude`` (nv,) [1/s] (the motion's
    peak speed per unit excursion), its velocity limits.
    """
    model = robot.model
    lower, upper = robot.position_limits()
    speed_limit = robot.velocity_limit
    start = np.array(start, dtype=float)
    signed = np.full(robot.nv, float(amplitude))
    notes = []
    for j in range(1, model.njoints):
        if model.nvs[j] == 0:  # a mimic joint: it moves with its leader, fitted there
            continue
        v = model.idx_vs[j]
        name = model.names[j]
        if np.isfinite(lower[v]):
            free = RANGE_MARGIN * (upper[v] - lower[v])
            low, high = lower[v] + free, upper[v] - free
            index = model.idx_qs[j]
            if not low <= start[index] <= high:
                inside = float(np.clip(start[index], low, high))
                notes.append(
                    f"{name}: starts at {inside:.4g}, inside its limits, not {start[index]:.4g}"
                )
                start[index] = inside
            up, down = high - start[index], start[index] - low
            room = max(up, down)
            if room < amplitude:
                notes.append(f"{name}: moves {room:.4g} (its range), not {amplitude:g}")
            signed[v] = min(amplitude, room) * (1.0 if up >= down else -1.0)
        fastest = SPEED_FRACTION * speed_limit[v] / speed_per_amplitude[v]
        if abs(signed[v]) > fastest:
            notes.append(
                f"{name}: moves {fastest:.4g}, below {SPEED_FRACTION:.0%} of its speed limit"
            )
            signed[v] = np.copysign(fastest, signed[v])
    return Excursion(start, signed, tuple(notes))
