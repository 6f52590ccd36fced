"""Excitation, offline least squares and pinadapt identify."""

import json

import numpy as np
import pytest

import pinadapt
from pinadapt.cli import main
from pinadapt.sim.fourier import FourierTrajectory
from pinadapt.studies.excitation import IdentificationMatrix, joint_bounds, optimise_excitation
from pinadapt.studies.identification import Recording, filtered_data, least_squares, relative_error


def test_fourier_derivatives_are_consistent(two_link, rng):
    a, b = rng.standard_normal((2, 2, 3))
    traj = FourierTrajectory(two_link.q0, two_link, a, b, frequency=0.2, offset=[0.1, -0.2])
    t, h = np.linspace(0, 5, 7), 1e-5
    q, dq, ddq = traj.sample(t)
    q_plus, dq_plus, _ = traj.sample(t + h)
    q_minus, dq_minus, _ = traj.sample(t - h)
    np.testing.assert_allclose((q_plus - q_minus) / (2 * h), dq, atol=1e-7)
    np.testing.assert_allclose((dq_plus - dq_minus) / (2 * h), ddq, atol=1e-6)
    np.testing.assert_allclose(traj.sample(t + traj.period)[0], q, atol=1e-12)  # periodic
    with pytest.raises(pinadapt.InputError, match="shape"):
        FourierTrajectory(two_link.q0, two_link, a[:1], b, 0.2)


def test_optimised_excitation_is_better_conditioned_and_within_limits(two_link):
    excitation = optimise_excitation(two_link, harmonics=3, samples=30, iterations=15, starts=4)
    assert excitation.condition_number <= excitation.initial_condition_number
    low, high, speeds = joint_bounds(two_link, 1.0, 2.0)
    times = np.linspace(0, excitation.trajectory.period, 400)
    x, dx, _ = excitation.trajectory.tangent(times)
    # The bounds hold at the optimiser's samples; between them a little overshoot is possible.
    assert np.all(x >= low - 0.02) and np.all(x <= high + 0.02)
    assert np.all(np.abs(dx) <= speeds * 1.02)


def test_offline_least_squares_recovers_base_parameters_and_friction_noise_free(two_link):
    """On a noise-free recording the filtered regression has only the O(dt^2) trapezoidal
    error: the base parameters and friction come back to 0.1 %."""
    robot = two_link
    base = robot.base_parameters()
    true_robot = robot.with_scaled_inertia(1.5)
    friction = pinadapt.JointFriction(np.array([2.0, 1.0]), np.array([1.0, 0.5]))
    plant = pinadapt.Plant(true_robot, friction=friction)
    a = np.array([[1.0, 0.4, -0.3], [-0.8, 0.6, 0.5]])
    trajectory = FourierTrajectory(robot.q0, robot, a, -0.5 * a[::-1], frequency=0.3)
    ctrl = pinadapt.AdaptiveController(robot, "none", K=50, Lambda=10)
    result = pinadapt.simulate(plant, ctrl, trajectory, 4.0)
    W, tau_f = filtered_data(robot, base, Recording.of(result))
    theta, residual = least_squares(W, tau_f, skip=250)
    truth = np.concatenate([base.base(true_robot.parameters()), [2.0, 1.0, 1.0, 0.5]])
    assert relative_error(theta, truth) < 1e-3
    assert residual.max() < 1e-2


def test_identification_matrix_is_the_inverse_dynamics(two_link, rng):
    base = two_link.base_parameters()
    q, dq, ddq = rng.standard_normal((3, 4, 2))
    W = IdentificationMatrix(two_link, base)(q, dq, ddq)
    theta = np.concatenate([base.base(two_link.parameters()), [1.0, 2.0, 3.0, 4.0]])
    import pinocchio as pin

    data = two_link.model.createData()
    expected = [
        pin.rnea(two_link.model, data, qk, vk, ak) + [1, 2] * vk + [3, 4] * np.sign(vk)
        for qk, vk, ak in zip(q, dq, ddq, strict=True)
    ]
    np.testing.assert_allclose(W @ theta, np.concatenate(expected), atol=1e-10)


def test_recording_from_npz_needs_its_arrays(tmp_path):
    path = tmp_path / "log.npz"
    np.savez(path, q=np.zeros((3, 2)), dq=np.zeros((3, 2)))
    with pytest.raises(pinadapt.InputError, match="tau"):
        Recording.of(path)
    np.savez(path, q=np.zeros((3, 2)), dq=np.zeros((3, 2)), tau=np.zeros((3, 2)), dt=1e-3)
    assert Recording.of(path).dt == 1e-3


def test_identify_command_writes_the_document(tmp_path, capsys):
    out = tmp_path / "id"
    status = main(
        ["identify", "--robot", "two_link", "--duration", "2", "--harmonics", "2"]
        + ["--iterations", "3", "--out", str(out)]
    )
    assert status == 0
    document = json.loads((out / "identification.json").read_text())
    assert document["base_parameter_count"] == 6
    assert document["condition_number"] >= 1
    assert set(document["methods"]) == {"composite", "gradient", "least-squares"}
    errors = {m: e["relative_error_base"] for m, e in document["methods"].items()}
    assert errors["least-squares"] < errors["composite"] < errors["gradient"]
    assert (out / "convergence.png").exists() and (out / "friction.png").exists()
    assert "least-squares" in capsys.readouterr().out
