"""The identification study of ``pinadapt identify``: do the laws' estimates converge.

An optimised Fourier excitation (:mod:`.excitation`) is tracked by the composite law
(least-squares gain) and by the gradient law, both in base coordinates, on a plant whose
inertias differ from the controller's model (``mass_scale``) and whose friction is
unknown; the composite run's recording (with the measurement noise drawn again) is then
identified offline by weighted least squares (:mod:`.identification`). Every estimate is
compared with the plant's true base parameters and friction. Each run's convergence
diagnostics (:mod:`pinadapt.sim.convergence`) are computed on that noisy recording, the
data the offline fit sees (a plain ``pinadapt run`` computes them on the true states).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..controller import AdaptiveController
from ..laws import CompositeLaw, SlotineLiLaw
from ..model.robot import Robot
from ..sim.closed_loop import MeasurementNoise, simulate
from ..sim.convergence import WINDOWS, convergence, relative_error
from ..sim.result import Result
from .excitation import Excitation, optimise_excitation
from .identification import Recording, filtered_data, least_squares
from .scenario import Scenario, build_scenario
from .settings import setting


@dataclass(frozen=True)
class IdentificationSettings:
    """Settings of the identification study (the scenario's, plus the laws' gains)."""

    duration: float = setting(20.0, "simulated time", "s")
    mass_scale: float = setting(1.5, "true inertias = the model's times this (mismatch)")
    noise_position: float = setting(1e-4, "uniform measurement noise on q", "rad or m")
    noise_velocity: float = setting(1e-3, "uniform measurement noise on dq", "rad/s or m/s")
    seed: int = setting(0, "noise seed")
    gamma: float = setting(100.0, "P(0) of the composite law's least-squares gain", "SI")
    gradient_gamma: float = setting(1.0, "Gamma of the gradient (slotine-li) law", "SI")
    bandwidth: float = setting(20.0, "bandwidth of the prediction filters", "1/s")
    frequency: float = setting(0.1, "base frequency of the Fourier excitation", "Hz")
    harmonics: int = setting(4, "harmonics of the Fourier excitation")
    amplitude: float = setting(1.0, "cap on each joint's excursion", "rad or m")
    iterations: int = setting(30, "iterations of the excitation optimiser (L-BFGS-B)")


@dataclass
class Identification:
    """What the study found. ``summary()`` is identification.json."""

    robot: Robot
    settings: IdentificationSettings
    excitation: Excitation
    names: list[str]
    truth: np.ndarray
    results: dict[str, Result]
    estimates: dict[str, np.ndarray]
    diagnostics: dict[str, dict[str, np.ndarray | None]] = field(default_factory=dict)

    def summary(self) -> dict:
        """The JSON-ready document: counts, condition number, one entry per method."""
        r = len(self.names) - 2 * self.robot.nv
        truth = self.truth
        methods = {}
        for method, theta in self.estimates.items():
            entry = {
                "relative_error_base": float(relative_error(theta[:r], truth[:r])),
                "relative_error_friction": float(relative_error(theta[r:], truth[r:])),
                "friction": theta[r:].tolist(),
            }
            if method in self.results:
                entry["status"] = self.results[method].status
                entry["controller"] = self.results[method].info["controller"]
                entry["max_abs_error"] = np.abs(self.results[method].error).max(0).tolist()
            methods[method] = entry
        return {
            "robot": self.robot.name,
            "settings": vars(self.settings),
            "standard_parameter_count": self.robot.n_parameters,
            "base_parameter_count": r,
            "condition_number": self.excitation.condition_number,
            "excitation": {
                "frequency": self.excitation.trajectory.frequency,
                "harmonics": int(self.excitation.trajectory.a.shape[1]),
                "initial_condition_number": self.excitation.initial_condition_number,
            },
            "parameter_names": self.names,
            "true_parameters": truth.tolist(),
            "methods": methods,
        }


def identify(robot: Robot, settings: IdentificationSettings | None = None) -> Identification:
    """Run the study on ``robot`` (the controller's model; the plant is it scaled)."""
    settings = settings or IdentificationSettings()
    base = robot.base_parameters()
    excitation = optimise_excitation(
        robot,
        base,
        harmonics=settings.harmonics,
        frequency=settings.frequency,
        amplitude=settings.amplitude,
        iterations=settings.iterations,
    )
    scenario = Scenario(
        duration=settings.duration,
        mass_scale=settings.mass_scale,
        payload_mass=0.0,
        noise_position=settings.noise_position,
        noise_velocity=settings.noise_velocity,
        seed=settings.seed,
    )
    setup = build_scenario(robot, scenario)
    plant = setup.plant
    truth = np.concatenate(
        [base.base(plant.robot.parameters()), plant.friction.viscous, plant.friction.coulomb]
    )
    laws = {
        "composite": CompositeLaw(
            gamma=settings.gamma, bandwidth=settings.bandwidth, least_squares=True
        ),
        "gradient": SlotineLiLaw(gamma=settings.gradient_gamma),
    }
    results = {}
    for method, law in laws.items():
        controller = AdaptiveController(
            robot, law, K=setup.K, Lambda=setup.Lambda, regressor=base.regressor_of()
        )
        results[method] = simulate(
            plant, controller, excitation.trajectory, scenario.duration, scenario.dt, setup.noise
        )
    names = list(base.names()) + controller.friction_names
    estimates = {
        method: np.concatenate([res.parameter_estimate[-1], res.friction_estimate[-1]])
        for method, res in results.items()
    }
    noise = setup.noise or MeasurementNoise()
    diagnostics = {}
    for method, res in results.items():
        recorded = Recording.of(res).with_noise(
            robot, noise.position, noise.velocity, seed=settings.seed + 1
        )
        W, tau_f = filtered_data(robot, base, recorded, settings.bandwidth)
        estimates_t = np.hstack([res.parameter_estimate, res.friction_estimate])
        diagnostics[method] = convergence(
            [(W, tau_f)], res.t, estimates_t, truth[: base.rank], window=settings.duration / WINDOWS
        )
        for name, series in diagnostics[method].items():  # as in every run, on measured data
            setattr(res, name, series)
        if method == "composite":  # offline, on the composite run's data
            skip = int(round(5.0 / (settings.bandwidth * scenario.dt)))  # 5 time constants
            estimates["least-squares"] = least_squares(W, tau_f, skip=skip)[0]
    return Identification(
        robot, settings, excitation, names, truth, results, estimates, diagnostics
    )
