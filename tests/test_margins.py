"""Sampled-loop margins: rho_K and mu against independent computations, the gain design,
and that the margins mean what they say in a closed loop."""

import warnings

import numpy as np
import pytest

import pinadapt
from pinadapt.controller import InertiaScaledGain
from pinadapt.controller.margins import design_scaling, sampled_margins
from pinadapt.laws import SlotineLiLaw
from pinadapt.studies.scenario import Scenario, simulate_scenario


def excitation(robot):
    return pinadapt.SineExcitation(robot.q0, robot, 0.3, 0.4)


def rho_by_hand(controller, trajectory, duration, dt, samples=100):
    """dt max_t max |eig(K^-1 Yx G Yx')| with numpy's general eigensolver."""
    gain = controller.estimator.small_signal_gain()
    gain = np.diag(gain) if gain.ndim == 1 else gain
    worst = 0.0
    for t in np.linspace(0, duration, samples):
        q, dq, ddq = trajectory(t)
        Y = controller.robot.regressor(q, dq, dq, ddq)
        Yx = np.hstack((Y, np.diag(dq), np.diag(np.sign(dq))))
        K = controller.gain_at(q)
        worst = max(worst, np.abs(np.linalg.eigvals(np.linalg.solve(K, Yx @ gain @ Yx.T))).max())
    return dt * worst


@pytest.mark.parametrize("name", ["two_link", "ur5"])
def test_rho_is_the_largest_eigenvalue_along_the_path(name):
    robot = pinadapt.load_robot(name)
    controller = pinadapt.AdaptiveController(
        robot, SlotineLiLaw(0.02, units="si"), K=InertiaScaledGain(50.0), Lambda=10.0
    )
    trajectory = excitation(robot)
    margins = sampled_margins(controller, trajectory, 2.0, 1e-3)
    assert margins.rho_K == pytest.approx(rho_by_hand(controller, trajectory, 2.0, 1e-3), rel=1e-9)
    assert margins.rho_joint in robot.joint_names
    assert margins.rho_parameter in controller.parameter_names + controller.friction_names


def test_mu_of_the_scheduled_gain_is_dt_times_lambda_plus_k(ur5):
    controller = pinadapt.AdaptiveController(ur5, "none", K=InertiaScaledGain(80.0), Lambda=15.0)
    margins = sampled_margins(controller, excitation(ur5), 2.0, 2e-3)
    assert margins.mu == pytest.approx(2e-3 * (15.0 + 80.0), rel=1e-9)
    assert margins.rho_K == 0.0


def test_mu_of_a_constant_gain_changes_along_the_path(ur5):
    K = 100 * ur5.mass_matrix(ur5.q0)
    controller = pinadapt.AdaptiveController(ur5, "none", K=K, Lambda=20.0)
    margins = sampled_margins(controller, excitation(ur5), 4.0, 1e-3)
    at_start = (
        1e-3
        * np.abs(
            np.linalg.eigvals(
                np.linalg.solve(ur5.mass_matrix(ur5.q0), 20 * ur5.mass_matrix(ur5.q0) + K)
            )
        ).max()
    )
    assert at_start == pytest.approx(0.12)
    assert margins.mu > at_start * 1.05


def test_the_design_puts_the_worst_margin_where_asked(ur5):
    designer = pinadapt.AdaptiveController(ur5, "none", K=InertiaScaledGain(100.0), Lambda=20.0)
    trajectory = excitation(ur5)
    scaling = design_scaling(designer, trajectory, 2.0, 1e-3, margin=0.2)
    for gamma in (1.0, 0.5):
        for law in (SlotineLiLaw(gamma), pinadapt.ExponentialLaw(gamma=gamma)):
            controller = pinadapt.AdaptiveController(
                ur5, law, K=InertiaScaledGain(100.0), Lambda=20.0, scaling=scaling
            )
            margins = sampled_margins(controller, trajectory, 2.0, 1e-3)
            assert margins.rho_K == pytest.approx(0.2 * gamma, rel=1e-9)


def test_far_past_the_margin_the_loop_diverges_and_below_it_holds(two_link):
    """The same Slotine-Li law at the design gain (rho_K = 0.1) completes, at 160x it
    (rho_K = 16) diverges. The frozen analysis is conservative: measured, two_link and UR5
    still complete at rho_K = 8, z1 at 4 (the peak of rho_K lasts a moment of the path)."""
    scenario = Scenario(duration=1.5, payload_mass=0.0, adaptation_margin=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pinadapt.MarginWarning)
        results, settings = simulate_scenario(
            two_link, {"design": SlotineLiLaw(1.0), "160x": SlotineLiLaw(160.0)}, scenario
        )
    assert settings["margins"]["160x"]["rho_K"] == pytest.approx(16.0, rel=1e-6)
    assert results["design"].completed
    assert not results["160x"].completed
    assert "diverged" in results["160x"].message


def test_a_run_warns_before_it_starts_when_a_margin_is_exceeded(two_link):
    with pytest.warns(pinadapt.MarginWarning, match="lower the adaptation gain"):
        results, _ = simulate_scenario(
            two_link, [SlotineLiLaw(30.0)], Scenario(duration=0.05, adaptation_margin=0.1)
        )
    assert len(results) == 1


def shares_by_hand(designer, trajectory, duration, dt, samples=100):
    """max_t dt l_i^2 Yx_i' K^-1 Yx_i: each column's margin alone at unit own-unit gain."""
    scales = designer.parameter_scales()
    worst = np.zeros(scales.size)
    for t in np.linspace(0, duration, samples):
        q, dq, ddq = trajectory(t)
        Yx = np.hstack(
            (designer.robot.regressor(q, dq, dq, ddq), np.diag(dq), np.diag(np.sign(dq)))
        )
        worst = np.maximum(
            worst, np.einsum("ji,ji->i", Yx, np.linalg.solve(designer.gain_at(q), Yx))
        )
    return dt * worst * scales**2


@pytest.mark.parametrize("name", ["tiago_no_hand", "two_link"])
def test_the_design_lowers_only_the_columns_far_above_the_rest(name):
    warnings.simplefilter("ignore")
    robot = pinadapt.load_robot(name)
    designer = pinadapt.AdaptiveController(robot, "none", K=InertiaScaledGain(100.0), Lambda=20.0)
    trajectory = excitation(robot)
    scaling = design_scaling(designer, trajectory, 2.0, 1e-3, margin=0.2)
    shares = shares_by_hand(designer, trajectory, 2.0, 1e-3)
    ceiling = 10.0 * np.quantile(shares, 0.9)
    if name == "two_link":  # no column stands out: the plain own-unit design
        assert shares.max() <= ceiling and scaling.weights is None
    else:  # a near-massless wrist's friction stands decades above the rest
        assert shares.max() > 100 * ceiling
        expected = np.minimum(1.0, ceiling / shares)
        np.testing.assert_allclose(scaling.weights, expected, rtol=1e-9)
        weighted = shares * scaling.weights
        assert weighted.max() == pytest.approx(ceiling, rel=1e-9)
    law = pinadapt.AdaptiveController(
        robot, SlotineLiLaw(1.0), K=InertiaScaledGain(100.0), Lambda=20.0, scaling=scaling
    )
    gain = law.estimator.small_signal_gain()
    weights = 1.0 if scaling.weights is None else scaling.weights
    np.testing.assert_allclose(gain, scaling.reference * weights * designer.parameter_scales() ** 2)
    assert sampled_margins(law, trajectory, 2.0, 1e-3).rho_K == pytest.approx(0.2, rel=1e-9)


@pytest.mark.parametrize("gamma", [1.0, 2.0])
def test_the_natural_law_runs_at_the_design_margin_like_the_gradient_laws(gamma):
    from pinadapt.studies.scenario import build_controllers, build_scenario, scenario_margins

    scenario = Scenario(duration=1.0)
    parts = build_scenario(pinadapt.load_robot("finger_edu"), scenario)
    law = pinadapt.make_law("natural", gamma=gamma)
    controllers = build_controllers({"natural": law, "slotine-li": SlotineLiLaw(gamma)}, parts)
    margins = scenario_margins(controllers, parts, scenario)
    for margin in margins.values():
        assert margin.rho_K == pytest.approx(gamma * scenario.adaptation_margin, rel=1e-9)


def test_check_reports_the_margins_the_lowered_gains_and_fails_past_the_limit(capsys):
    from pinadapt.cli import main

    warnings.simplefilter("ignore")
    assert main(["check", "--robot", "tiago_no_hand", "--duration", "2"]) == 0
    out = capsys.readouterr().out
    assert "gains lowered" in out and "arm_7_joint.Fv x 0.0" in out
    assert out.count("rho_K = 0.2 (< 1") == 2  # exponential and slotine-li at the design
    assert main(["check", "--robot", "two_link", "--duration", "2", "--gamma", "6"]) == 1
    out = capsys.readouterr().out
    assert "gains lowered" not in out and "rho_K = 1.2 (< 1" in out


def test_margins_hold_strictly_below_their_limits_and_advise_by_how_much():
    from pinadapt.controller.margins import Margins

    def margins(rho, mu):
        return Margins(rho, 1.5, "j2", "j2.m", mu, 0.5, "j1", 1e-3)

    assert margins(0.999, 1.999).ok and margins(None, 1.0).ok
    assert not margins(1.0, 1.0).ok and not margins(0.5, 2.0).ok
    assert margins(0.99, 1.99).advice() == [] and margins(None, 1.0).advice() == []
    (rho_line,) = margins(1.0, 1.0).advice()
    assert "rho_K = 1 >= 1 at t = 1.5 s (joint j2, parameter j2.m)" in rho_line
    assert "by 2x" in rho_line  # back to half the limit
    assert "by 6x" in margins(3.0, 1.0).advice()[0]
    (mu_line,) = margins(0.1, 2.0).advice()
    assert mu_line.startswith("velocity-loop margin mu = 2 >= 2 at t = 0.5 s (joint j1)")
    assert len(margins(1.2, 2.5).advice()) == 2


def where_rho_by_hand(controller, trajectory, duration, dt, samples):
    """(t, joint, parameter) of the worst rho_K, from the right eigenvectors w of
    K^-1 Yx G Yx' (numpy's general eigensolver) and the column shares G_ii Yx_i' K^-1 Yx_i."""
    gain = controller.estimator.small_signal_gain()
    gain = np.diag(gain) if gain.ndim == 1 else gain
    names = controller.parameter_names + controller.friction_names
    worst = (0.0, None, None, None)
    for t in np.linspace(0, duration, samples):
        q, dq, ddq = trajectory(t)
        Y = controller.robot.regressor(q, dq, dq, ddq)
        Yx = np.hstack((Y, np.diag(dq), np.diag(np.sign(dq))))
        K = controller.gain_at(q)
        values, vectors = np.linalg.eig(np.linalg.solve(K, Yx @ gain @ Yx.T))
        k = int(np.argmax(values.real))
        if dt * values[k].real > worst[0]:
            joint = int(np.argmax(np.abs(vectors[:, k])))
            share = np.diag(gain) * np.einsum("ji,ji->i", Yx, np.linalg.solve(K, Yx))
            names_at = (controller.robot.joint_names[joint], names[int(np.argmax(share))])
            worst = (dt * values[k].real, float(t), *names_at)
    return worst


@pytest.mark.parametrize("name, full", [("two_link", False), ("two_link", True), ("ur5", False)])
def test_rho_is_reached_where_and_in_the_joint_and_parameter_that_the_eigenvector_says(name, full):
    """A diagonal (n,) gain and a full (n, n) one, neither proportional to the columns: the
    time, limiting joint and parameter of rho_K are those of an independent computation."""
    robot = pinadapt.load_robot(name)
    rng = np.random.default_rng(7)
    n = robot.n_parameters + 2 * robot.nv
    weights = rng.uniform(0.01, 1.0, n)
    if full:
        mixing = np.eye(n) + 0.1 * rng.standard_normal((n, n))
        gain = mixing @ np.diag(weights) @ mixing.T
    else:
        gain = weights
    controller = pinadapt.AdaptiveController(
        robot, SlotineLiLaw(gain, units="si"), K=InertiaScaledGain(50.0), Lambda=10.0
    )
    trajectory = excitation(robot)
    margins = sampled_margins(controller, trajectory, 2.0, 1e-3, samples=25)
    rho, t, joint, parameter = where_rho_by_hand(controller, trajectory, 2.0, 1e-3, 25)
    assert margins.rho_K == pytest.approx(rho, rel=1e-9)
    assert (margins.rho_time, margins.rho_joint, margins.rho_parameter) == (t, joint, parameter)


def test_margins_without_adaptation_or_samples_name_no_time_joint_or_parameter(two_link):
    """The "none" law: rho_K = 0 at no time, joint or parameter; no sample at all: mu = 0 too."""
    controller = pinadapt.AdaptiveController(two_link, "none", K=10.0, Lambda=5.0)
    margins = sampled_margins(controller, excitation(two_link), 1.0, 1e-3, samples=5)
    assert (margins.rho_K, margins.rho_time, margins.rho_joint, margins.rho_parameter) == (
        0.0,
        0.0,
        "-",
        "-",
    )
    assert margins.mu > 0
    empty = sampled_margins(controller, excitation(two_link), 1.0, 1e-3, samples=0)
    assert (empty.mu, empty.mu_time, empty.mu_joint) == (0.0, 0.0, "-")


def test_margins_of_a_held_pose_are_reached_at_the_start_and_a_law_without_gain_has_no_rho(
    two_link,
):
    """Holding still, every sample is the same state: the worst margins are first reached
    at t = 0. A law that cannot linearise (no small-signal gain) has rho_K None, and its
    margins hold on mu alone."""
    from pinadapt.sim.trajectory import Trajectory

    class Hold(Trajectory):
        def tangent(self, times):
            still = np.zeros((len(times), self.nv))
            return still, still, still

    hold = Hold(two_link, two_link.q0, two_link.nv)
    controller = pinadapt.AdaptiveController(
        two_link, SlotineLiLaw(0.5, units="si"), K=10.0, Lambda=5.0
    )
    margins = sampled_margins(controller, hold, 2.0, 1e-3, samples=4)
    assert margins.rho_K > 0 and margins.mu > 0
    assert margins.rho_time == 0.0 and margins.mu_time == 0.0

    class NoGain(SlotineLiLaw):
        def small_signal_gain(self):
            raise NotImplementedError

    controller = pinadapt.AdaptiveController(two_link, NoGain(), K=10.0, Lambda=5.0)
    margins = sampled_margins(controller, excitation(two_link), 1.0, 1e-3, samples=5)
    assert margins.rho_K is None and margins.rho_parameter == "-" and margins.ok


def test_the_design_margin_must_lie_strictly_between_0_and_1(two_link):
    controller = pinadapt.AdaptiveController(two_link, "none", K=10.0, Lambda=5.0)
    for margin in (0.0, 1.0, -0.1):
        with pytest.raises(pinadapt.InputError, match=r"design margin must be in \(0, 1\), got"):
            design_scaling(controller, excitation(two_link), 1.0, 1e-3, margin, samples=3)
    scaling = design_scaling(controller, excitation(two_link), 1.0, 1e-3, 0.999, samples=3)
    assert scaling.reference > 0


def test_a_motion_that_excites_nothing_has_no_gain_to_design():
    """Without gravity, holding still makes every column of Yx zero: refused, by name."""
    import pinocchio as pin

    from pinadapt.sim.trajectory import Trajectory

    class Hold(Trajectory):
        def tangent(self, times):
            still = np.zeros((len(times), self.nv))
            return still, still, still

    robot = pinadapt.load_robot("two_link")  # a copy of its own: its gravity is switched off
    robot.model.gravity = pin.Motion.Zero()
    controller = pinadapt.AdaptiveController(robot, "none", K=10.0, Lambda=5.0)
    with pytest.raises(pinadapt.InputError, match="does not excite any parameter"):
        design_scaling(controller, Hold(robot, robot.q0, robot.nv), 1.0, 1e-3, 0.5, samples=3)


def test_the_designed_weights_do_not_depend_on_the_size_of_k():
    """K times 10^6 divides every column's share by 10^6: the same weights (ratios of
    shares), a reference gain 10^6 times larger."""
    warnings.simplefilter("ignore")
    robot = pinadapt.load_robot("tiago_no_hand")
    trajectory = excitation(robot)
    scalings = [
        design_scaling(
            pinadapt.AdaptiveController(robot, "none", K=InertiaScaledGain(k), Lambda=20.0),
            trajectory,
            2.0,
            1e-3,
            margin=0.2,
            samples=20,
        )
        for k in (100.0, 1e8)
    ]
    assert scalings[0].weights is not None and scalings[0].weights.min() < 1e-2
    np.testing.assert_allclose(scalings[1].weights, scalings[0].weights, rtol=1e-6)
    assert scalings[1].reference == pytest.approx(1e6 * scalings[0].reference, rel=1e-6)
