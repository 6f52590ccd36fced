"""The drift study: hold a pose, move slowly, read noisy sensors, meet a disturbance.

With the regressor poorly excited, measurement noise and a disturbance drive u = Y' sigma
with no information about the parameters, and the gradient laws integrate it: the
classical parameter drift (Ioannou & Sun, sec. 8.3). :data:`DRIFT` is the scenario: 60 s
of a 0.05 rad excitation at 0.02 Hz (one slow period per 50 s), uniform noise of
1e-3 rad and 1e-2 rad/s, a 0.5 Hz disturbance of 1 N m per kg m^2 of M_ii(q0), no payload.
The adaptation gains are the ones of the default scenario (designed on its motion, as a
user running both would have), not designed on this poor motion, which would raise them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace

from ..laws import EstimationLaw
from ..model.robot import Robot
from ..sim.result import Result
from .scenario import Scenario, build_scenario, simulate_parts

#: The drift scenario (see the module's docstring).
DRIFT = Scenario(
    duration=60.0,
    amplitude=0.05,
    frequency=0.02,
    payload_mass=0.0,
    noise_position=1e-3,
    noise_velocity=1e-2,
    disturbance=1.0,
    disturbance_frequency=0.5,
)


def simulate_drift(
    robot: Robot,
    laws: Sequence[str | EstimationLaw] | Mapping[str, str | EstimationLaw],
    scenario: Scenario = DRIFT,
    on_start: Callable[[str], None] | None = None,
    on_progress: Callable[[str, float], None] | None = None,
    **controller_options,
) -> tuple[dict[str, Result], dict]:
    """Run ``scenario`` (default :data:`DRIFT`) once per law, the adaptation gains designed
    on the default scenario's motion (same K, Lambda, dt, margin).

    Returns:
        ({label: Result}, settings), as :func:`~pinadapt.studies.scenario.simulate_scenario`.

    """
    parts = build_scenario(robot, scenario)
    design = replace(
        Scenario(),
        K=scenario.K,
        K_bandwidth=scenario.K_bandwidth,
        Lambda=scenario.Lambda,
        dt=scenario.dt,
        adaptation_margin=scenario.adaptation_margin,
    )
    designed = build_scenario(robot, design)
    parts.scaling, parts.design_path = designed.scaling, designed.path
    parts.settings["gain_reference"] = parts.scaling.reference
    parts.settings["gains_designed_on"] = "the default scenario's motion"
    return simulate_parts(parts, laws, scenario, on_start, on_progress, **controller_options)
