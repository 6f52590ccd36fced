"""What a plant is, and the registry of the engines that provide one.

A plant is the "true" robot the closed loop (:func:`~pinadapt.sim.closed_loop.simulate`)
drives: anything with the members of :class:`PlantProtocol`. Each engine is one module of
this package that defines its plant class and registers it with :func:`register_plant`
(``sim/__init__.py`` imports it); :func:`make_plant` builds one by name and ``pinadapt
run --plant`` offers the registry's names. An engine whose library is an optional extra
imports that library only when a plant is built, and says which extra to install.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from ..errors import InputError

if TYPE_CHECKING:
    from ..model.friction import JointFriction
    from ..model.robot import Robot
    from .perturbations import Payload


@runtime_checkable
class PlantProtocol(Protocol):
    """What the closed loop needs of a plant.

    Attributes:
        robot: the true robot at the start (:meth:`robot_at` gives it with its payloads).
        q, dq: the current state (nq,), (nv,).
        friction: its :class:`~pinadapt.model.friction.JointFriction` (zeros: none).
        payloads: its :class:`~pinadapt.sim.perturbations.Payload` events.
        torque_limit: the applied torque's bound (nv,) [N m or N], or None.

    """

    robot: Robot
    q: np.ndarray
    dq: np.ndarray
    friction: JointFriction
    payloads: Sequence[Payload]
    torque_limit: np.ndarray | None

    def reset(self, q, dq, t: float = 0.0) -> None:
        """Start again at state (q, dq) and time t [s]."""
        ...

    def advance(self, tau: np.ndarray, dt: float) -> None:
        """Hold ``tau`` (nv,) over one control period of ``dt`` [s]."""
        ...

    def applied_torque(self, tau: np.ndarray) -> np.ndarray:
        """The torque (nv,) the actuators apply for the command ``tau`` (its saturation)."""
        ...

    def steps_per_period(self, dt: float) -> int:
        """Integration steps per period of ``dt`` [s]; refuses (InputError) a period the
        plant cannot integrate.
        """
        ...

    def robot_at(self, t: float) -> Robot:
        """The true robot at time ``t`` [s] (with the payloads that joined by then)."""
        ...


#: Plant classes by engine name, in registration order.
PLANTS: dict[str, type] = {}


def register_plant(name: str) -> Callable[[type], type]:
    """Class decorator: add a plant class to :data:`PLANTS` under ``name``."""

    def add(cls: type) -> type:
        if not name or name in PLANTS:
            raise ValueError(f"plant name {name!r} is empty or already registered")
        PLANTS[name] = cls
        return cls

    return add


def make_plant(kind: str, robot: Robot, **options) -> PlantProtocol:
    """A plant of the engine ``kind`` (a key of :data:`PLANTS`) for ``robot``; ``options``
    are its class's keyword arguments (friction, disturbance, payloads, torque_limit, ...).
    """
    cls = PLANTS.get(kind)
    if cls is None:
        raise InputError(f"plant must be one of {list(PLANTS)}, got {kind!r}")
    return cls(robot, **options)
