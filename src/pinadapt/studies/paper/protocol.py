"""The protocol of the paper's simulation study (Section 4; the guide's Theory page, "The
paper's protocol").

Protocol: cubic from (0, 0) to (2.5, 2.5) rad in 3 s, 1 ms period, disturbance
5 sin(200 t) N m on both joints, +5 kg at link 2's centre of mass from t = 1 s, true friction
Fv = diag(11, 1), Fc = diag(5, 1) unknown to the controller (beta_hat(0) = 0),
K = diag(105, 105), Lambda = diag(110, 110). Case 1: exponential law; Case 2: Slotine-Li.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...controller import AdaptiveController
from ...errors import InputError
from ...laws import EstimationLaw
from ...model.friction import JointFriction
from ...model.loading import load_robot
from ...model.robot import Robot
from ...sim.closed_loop import MeasurementNoise, simulate
from ...sim.perturbations import Payload, SineDisturbance
from ...sim.plants import PLANTS, make_plant
from ...sim.result import Result
from ...sim.trajectory import cubic
from ...validation import check_numbers, count, noise_amplitude, periods
from ..settings import setting
from . import tables
from .arm import TwoLinkPaperRegressor

#: The two cases of Table 5, by law name.
CASES = {"exponential": "Case 1 (exponential law)", "slotine-li": "Case 2 (Slotine-Li)"}


@dataclass(frozen=True)
class PaperProtocol:
    """The settings of the paper's study; the defaults are the paper's."""

    duration: float = setting(3.0, "simulated time", "s")
    dt: float = setting(1e-3, "control period", "s")
    goal: tuple[float, float] = setting((2.5, 2.5), "cubic from (0, 0) to this", "rad", cli=False)
    K: object = setting(105.0, "gain K on sigma", "N m s/rad", vector=True)
    Lambda: object = setting(110.0, "sliding-surface gain Lambda", "1/s", vector=True)
    disturbance_amplitude: float = setting(5.0, "tau_d amplitude, both joints", "N m")
    disturbance_angular_frequency: float = setting(200.0, "tau_d = a sin(w t): w", "rad/s")
    payload_mass: float = setting(5.0, "payload at link 2's centre of mass", "kg")
    payload_time: float = setting(1.0, "when the payload joins", "s")
    payload_link: str = setting("link2", "link of the payload", cli=False)
    payload_offset: tuple[float, float, float] = setting(
        (0.0, 0.5, 0.0), "payload position in the link frame (link 2's COM)", "m", cli=False
    )
    viscous: tuple[float, float] = setting(tables.TABLE3_VISCOUS, "true Fv (Table 3)", "N m s/rad")
    coulomb: tuple[float, float] = setting(tables.TABLE3_COULOMB, "true Fc (Table 3)", "N m")
    friction_scale: float = setting(1.0, "true friction times this")
    noise_position: float = setting(0.0, "uniform measurement noise on q", "rad")
    noise_velocity: float = setting(0.0, "uniform measurement noise on dq", "rad/s")
    seed: int = setting(0, "noise seed")
    substeps: int = setting(1, "least RK4 steps per control period")
    plant: str = setting(
        "pinocchio", "the simulating engine (mujoco: extra mujoco)", choices=tuple(PLANTS)
    )

    def __post_init__(self):
        check_numbers(
            self,
            positive=("duration", "dt"),
            nonnegative=(
                "friction_scale",
                "noise_position",
                "noise_velocity",
                "payload_mass",
                "payload_time",
            ),
            finite=("disturbance_amplitude", "disturbance_angular_frequency"),
            gains=("K", "Lambda"),
        )
        count(self.seed, "seed", minimum=0)
        noise_amplitude(self.noise_position, "noise_position")
        noise_amplitude(self.noise_velocity, "noise_velocity")
        periods(self.duration, self.dt)
        count(self.substeps, "substeps", minimum=1)

    def noise(self) -> MeasurementNoise | None:
        """The measurement noise of the protocol, or None without any."""
        if self.noise_position > 0 or self.noise_velocity > 0:
            return MeasurementNoise(self.noise_position, self.noise_velocity, self.seed)
        return None


def build_paper_case(
    law: str | EstimationLaw,
    regressor: str = "paper",
    protocol: PaperProtocol | None = None,
    robot: Robot | None = None,
    **controller_options,
):
    """(plant, controller, trajectory) of one case.

    Args:
        law: ``"exponential"``, ``"slotine-li"``, ``"none"`` or a law object.
        regressor: ``"paper"`` (the 6-parameter closed form, Table 2 start) or ``"pinocchio"``
            (the generic 20-parameter regressor, start at the URDF's nominal parameters).
        controller_options: passed on to :class:`~pinadapt.controller.AdaptiveController`.

    """
    protocol = protocol or PaperProtocol()
    robot = robot or load_robot("two_link")
    # A scalar friction setting (a sweep axis) is the same on both joints.
    viscous, coulomb = (
        protocol.friction_scale * np.broadcast_to(np.asarray(x, dtype=float), (robot.nv,))
        for x in (protocol.viscous, protocol.coulomb)
    )
    plant = make_plant(
        protocol.plant,
        robot,
        friction=JointFriction(viscous, coulomb),
        disturbance=SineDisturbance(
            protocol.disturbance_amplitude, protocol.disturbance_angular_frequency
        ),
        payloads=[
            Payload(
                protocol.payload_time,
                protocol.payload_mass,
                protocol.payload_link,
                protocol.payload_offset,
            )
        ],
        substeps=protocol.substeps,
    )
    if regressor not in ("paper", "pinocchio"):
        raise InputError(f"regressor must be 'paper' or 'pinocchio', got {regressor!r}")
    controller = AdaptiveController(
        robot,
        law,
        K=protocol.K,
        Lambda=protocol.Lambda,
        regressor=TwoLinkPaperRegressor() if regressor == "paper" else None,
        **controller_options,
    )
    trajectory = cubic((0.0, 0.0), protocol.goal, protocol.duration)
    return plant, controller, trajectory


def simulate_paper_case(
    law: str | EstimationLaw,
    regressor: str = "paper",
    protocol: PaperProtocol | None = None,
    **controller_options,
) -> Result:
    """Simulate one case of the study and return its :class:`~pinadapt.sim.result.Result`."""
    protocol = protocol or PaperProtocol()
    plant, controller, trajectory = build_paper_case(law, regressor, protocol, **controller_options)
    result = simulate(
        plant, controller, trajectory, protocol.duration, protocol.dt, noise=protocol.noise()
    )
    result.info["regressor"] = regressor
    return result
