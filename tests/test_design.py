"""Controllers designed without the simulation layer: every law from the robot alone, and
pinadapt.design on a user's own samples equal to what pinadapt run builds."""

import warnings

import numpy as np
import pytest

import pinadapt
from pinadapt.controller import AdaptiveController, MotionSamples, design, robot_motion
from pinadapt.laws import REGISTRY
from pinadapt.studies.scenario import Scenario, build_controllers, build_scenario

ROBOTS = ["two_link", "ur5", "panda", "tests/data/urdfs/pybullet/kuka_iiwa.urdf"]


@pytest.fixture(scope="module", params=ROBOTS, ids=lambda r: r.split("/")[-1])
def robot(request):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pinadapt.load_robot(request.param)


@pytest.mark.parametrize("law", sorted(REGISTRY))
def test_every_law_starts_from_the_robot_alone(robot, law):
    controller = AdaptiveController(robot, law=law)
    q = robot.q0
    zero = np.zeros(robot.nv)
    tau = controller.step(q, zero, q, zero, zero, 1e-3)
    assert np.isfinite(tau).all()
    # The unforced arm at rest: the torque holds it against gravity (the model's).
    expected = robot.regressor(q, zero, zero, zero) @ robot.parameters()
    np.testing.assert_allclose(tau, expected, atol=1e-9 * (1 + np.abs(expected).max()))
    if controller.estimator.needs_scaling():
        assert controller.scaling is not None and controller.scaling.reference > 0


def test_the_robot_only_motion_stays_inside_the_limits(robot):
    motion = robot_motion(robot)
    lower, upper = robot.position_limits()
    position = robot.angles(motion.q)
    assert np.all(position >= lower - 1e-12) and np.all(position <= upper + 1e-12)
    assert np.all(np.abs(motion.dq) <= robot.velocity_limit)
    assert np.ptp(position, axis=0).max() > 0.1  # it moves


LAWS = [("exponential", {}), ("slotine-li", {"units": "own"}), ("barrier-natural", {})]


@pytest.mark.parametrize("law, options", LAWS, ids=[name for name, _ in LAWS])
def test_a_design_on_the_users_samples_equals_what_run_builds(ur5, law, options):
    from pinadapt.laws import make_law

    scenario = Scenario(duration=3.0)
    parts = build_scenario(ur5, scenario)
    run = build_controllers({"law": make_law(law, **options)}, parts)["law"]
    dt = scenario.dt
    t = np.arange(int(round(scenario.duration / dt)) + 1) * dt
    samples = MotionSamples(t, *parts.trajectory.sample(t))
    mine = design(ur5, make_law(law, **options), samples, dt, K=parts.K, Lambda=parts.Lambda)
    assert mine.controller.describe() == run.describe()
    if run.scaling is None:
        assert mine.controller.scaling is parts.scaling or run.law_name == "exponential"
    else:
        np.testing.assert_allclose(
            mine.controller.scaling.reference, run.scaling.reference, rtol=1e-6
        )
    expected = parts.designer().margins(run)
    for field in ("rho_K", "mu"):
        got, want = getattr(mine.margins, field), getattr(expected, field)
        assert (got is None) == (want is None)
        if want is not None:
            np.testing.assert_allclose(got, want, rtol=1e-6)
    assert mine.margins.ok


def test_design_refuses_a_motion_without_its_duration_and_bad_samples(ur5):
    with pytest.raises(pinadapt.InputError, match="duration"):
        design(ur5, "slotine-li", pinadapt.cubic(ur5.q0, ur5.q0 + 0.1, 2.0, robot=ur5))
    with pytest.raises(pinadapt.InputError, match="increasing"):
        MotionSamples(np.array([0.0, 0.0]), np.zeros((2, 6)), np.zeros((2, 6)), np.zeros((2, 6)))
    with pytest.raises(pinadapt.InputError, match="one row per time"):
        MotionSamples(np.array([0.0, 1.0]), np.zeros((3, 6)), np.zeros((2, 6)), np.zeros((2, 6)))
