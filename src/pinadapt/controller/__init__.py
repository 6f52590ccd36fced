"""The controller layer: :class:`AdaptiveController` (the only place where a regressor and a
law meet), its gains (:mod:`.gains`), the Python period's arithmetic (:mod:`.period`), its
input checks and diagnoses (:mod:`.diagnostics`), the sampled-loop margins of a planned
motion (:mod:`.margins`) and the design of its adaptation gains for one (:mod:`.design`),
its safety on hardware (:mod:`.safety`: torque limits, the measurement guard) and its
state on disk (:mod:`.state`).
"""

from __future__ import annotations

from .adaptive import AdaptiveController
from .design import Design, Designer, robot_motion
from .design import design as _design
from .gains import InertiaScaledGain
from .margins import Margins, MotionSamples
from .safety import MeasurementGuard


def design(robot, law, motion=None, dt: float = 1e-3, **options) -> Design:
    """A ready :class:`AdaptiveController` for ``law`` whose adaptation gains are designed
    for ``motion`` (a trajectory, :class:`MotionSamples` of your own q_des(t), or None for
    :func:`robot_motion`) at control period ``dt`` [s], and its sampled-loop margins; the
    other keyword arguments are :func:`pinadapt.controller.design.design`'s (``duration``,
    ``K``, ``Lambda``, ``margin``) and the controller's.
    """
    return _design(AdaptiveController, robot, law, motion, dt, **options)


__all__ = [
    "AdaptiveController",
    "Design",
    "Designer",
    "InertiaScaledGain",
    "Margins",
    "MeasurementGuard",
    "MotionSamples",
    "design",
    "robot_motion",
]
