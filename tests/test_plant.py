"""The plant's integrator against an independent ODE solver, energy, events, limits."""

import math
import re

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import pinadapt
from helpers import chain_urdf, full_mass_matrix
from pinadapt import InputError, SimulationError
from pinadapt.model.friction import JointFriction
from pinadapt.sim import Payload, Plant, SineDisturbance
from pinadapt.sim.metrics import MEASURES
from pinadapt.sim.plants import make_plant
from pinadapt.studies.paper import PaperProtocol, simulate_paper_case


def energy(robot, q, dq):
    data = robot.model.createData()
    return pin.computeKineticEnergy(robot.model, data, q, dq) + pin.computePotentialEnergy(
        robot.model, data, q
    )


def test_matches_scipy_solve_ivp_with_friction_and_disturbance(two_link):
    friction = JointFriction([11.0, 1.0], [5.0, 1.0], sign_width=0.05)
    disturbance = SineDisturbance(5.0, 200.0)
    plant = Plant(two_link, friction=friction, disturbance=disturbance)
    tau = np.array([150.0, 30.0])
    q0, dq0 = np.array([0.1, 0.2]), np.array([0.5, -0.3])
    plant.reset(q0, dq0)
    for _ in range(200):
        plant.advance(tau, 1e-3)
    model, data = two_link.model, two_link.model.createData()

    def rhs(t, x):
        q, v = x[:2], x[2:]
        M = full_mass_matrix(model, data, q)
        h = pin.nonLinearEffects(model, data, q, v)
        return np.concatenate(
            (v, np.linalg.solve(M, tau - h - friction.torque(v) - disturbance(t)))
        )

    ref = solve_ivp(rhs, (0, 0.2), np.concatenate((q0, dq0)), rtol=1e-11, atol=1e-12).y[:, -1]
    np.testing.assert_allclose(plant.q, ref[:2], atol=1e-8)
    np.testing.assert_allclose(plant.dq, ref[2:], atol=1e-6)
    assert plant.t == pytest.approx(0.2)


def test_energy_is_conserved_without_friction_and_lost_with_it(ur5):
    q0, dq0 = ur5.q0 + 0.3, np.full(6, 0.5)
    free = Plant(ur5)
    free.reset(q0, dq0)
    for _ in range(500):
        free.advance(np.zeros(6), 1e-3)
    assert energy(ur5, free.q, free.dq) == pytest.approx(energy(ur5, q0, dq0), rel=1e-7)
    damped = Plant(ur5, friction=JointFriction(np.full(6, 0.5), np.full(6, 0.2)))
    damped.reset(q0, dq0)
    for _ in range(500):
        damped.advance(np.zeros(6), 1e-3)
    assert energy(ur5, damped.q, damped.dq) < energy(ur5, q0, dq0) - 1e-3


def test_continuous_joints_stay_on_the_circle():
    robot = pinadapt.load_robot("double_pendulum_continuous")
    plant = Plant(robot)
    plant.reset(robot.q0, np.array([8.0, -6.0]))
    for _ in range(1000):
        plant.advance(np.zeros(2), 1e-3)
    pairs = plant.q.reshape(2, 2)
    np.testing.assert_allclose(np.linalg.norm(pairs, axis=1), 1.0, atol=1e-12)


def test_payload_switches_the_model_at_its_time(two_link):
    """Each payload applies from its time on (a time summed from periods that rounds to just
    below it counts), not a microsecond before; two payloads add up."""
    plant = Plant(
        two_link,
        payloads=[Payload(1.0, 5.0, "link2", (0, 0.5, 0)), Payload(2.0, 1.0, "link2", (0, 0.5, 0))],
    )
    mass = [plant.robot_at(t).parameters()[10] for t in (0.0, 1.0 - 1e-6, 1.0, 1.5, 2.0, 9.0)]
    assert mass == [5.0, 5.0, 10.0, 10.0, 11.0, 11.0]
    summed = sum([0.1] * 10)  # 0.9999999999999999
    assert summed < 1.0 and plant.robot_at(summed).parameters()[10] == 10.0


def test_gravity_compensation_holds_the_arm_until_the_payload_arrives(two_link):
    plant = Plant(two_link, payloads=[Payload(0.05, 5.0, "link2", (0, 0.5, 0))])
    q = np.array([0.3, 0.2])
    plant.reset(q, np.zeros(2))
    g = pin.computeGeneralizedGravity(two_link.model, two_link.model.createData(), q)
    for _ in range(50):
        plant.advance(g, 1e-3)
    np.testing.assert_allclose(plant.q, q, atol=1e-12)
    for _ in range(50):
        plant.advance(g, 1e-3)
    assert plant.q[0] < q[0] - 1e-3  # the extra mass pulls the arm down


def test_torque_limits_clip(two_link):
    plant = Plant(two_link, torque_limit=[10.0, 5.0])
    np.testing.assert_array_equal(plant.applied_torque(np.array([50.0, -50.0])), [10.0, -5.0])
    with pytest.raises(InputError, match="torque limits must be > 0"):
        Plant(two_link, torque_limit=[10.0, 0.0])


def test_halving_the_substep_changes_table5_by_less_than_0_01_percent():
    """Justifies RK4 with one sub-step per 1 ms period (the default), as the guide says.
    Measured: at most 2.2e-6 relative."""
    coarse = simulate_paper_case("exponential", protocol=PaperProtocol(substeps=1)).metrics()
    fine = simulate_paper_case("exponential", protocol=PaperProtocol(substeps=2)).metrics()
    for measure in MEASURES:
        np.testing.assert_allclose(coarse[measure], fine[measure], rtol=1e-4)


@pytest.mark.parametrize(
    "masses, inertias, refused",
    [
        # a massless tip: M22 = 0; only joint2 is named (joint1's M11 = 0.11 moves mass)
        ([1.0, 0.0], [(0.1, 0.1, 0.1), (0, 0, 0)], True),
        # a light arm (|M| < 1): the floor 1e-12 kg m^2 of the threshold decides
        ([0.5, 1e-15], [(0.01, 0.01, 0.01), (1.5e-12,) * 3], False),
        ([0.5, 1e-15], [(0.01, 0.01, 0.01), (0.5e-12,) * 3], True),
        # a heavy arm (|M| = 112): the threshold is relative, 1e-12 x 112; M22 = 1.5e-13
        ([1000.0, 1e-12], [(100, 100, 100), (1e-13,) * 3], True),
    ],
)
def test_singular_mass_matrix_is_refused(write_urdf, masses, inertias, refused):
    """Singular: the smallest eigenvalue of M(q0) at most 1e-12 x max(1, |M|); the joints
    named are those whose M_ii is at most 1e-12."""
    urdf = chain_urdf(["revolute", "revolute"], masses=masses, inertias=inertias)
    robot = pinadapt.load_robot(write_urdf(urdf))
    if not refused:
        assert Plant(robot).max_step == math.inf
        return
    with pytest.raises(
        InputError,
        match=r"singular at the initial configuration; joints that move no mass: \['joint2'\]: ",
    ):
        Plant(robot)


@pytest.mark.parametrize("compiled", [False, None])  # None: the compiled RK4 where built
def test_divergence_is_reported(two_link, compiled):
    """Diverged means sum |dq| beyond DIVERGED_SPEED (or non-finite): just below it runs."""
    from pinadapt.sim.plant import DIVERGED_SPEED

    plant = Plant(two_link, compiled=compiled)
    plant.reset(two_link.q0, [0.6 * DIVERGED_SPEED, 0.39 * DIVERGED_SPEED])
    plant.advance(np.zeros(2), 1e-7)
    plant.reset(two_link.q0, [0.6 * DIVERGED_SPEED, 0.41 * DIVERGED_SPEED])
    with pytest.raises(SimulationError, match="diverged") as info:
        plant.advance(np.zeros(2), 1e-7)
    assert info.value.time == pytest.approx(1e-7)
    plant = Plant(two_link, compiled=compiled)
    with pytest.raises(SimulationError, match="diverged"):
        for _ in range(100):
            plant.advance(np.array([1e9, -1e9]), 1e-3)


def test_stiff_damping_gets_enough_substeps(write_urdf):
    """A light joint with strong viscous damping (decay rate Fv / M far above 1 / dt) makes
    explicit RK4 at one step per period blow up; the plant takes more steps and stays
    accurate against scipy's stiff solver."""
    text = chain_urdf(
        ["revolute", "revolute"],
        masses=[1.0, 0.05],
        inertias=[(0.01, 0.01, 0.01), (1e-5, 1e-5, 1e-5)],
    )
    robot = pinadapt.load_robot(write_urdf(text))
    friction = JointFriction([0.5, 10.0], [0.0, 0.0])
    plant = Plant(robot, friction=friction)
    model, data = robot.model, robot.model.createData()
    rate = np.max(
        np.linalg.eigvals(
            np.linalg.solve(robot.mass_matrix(robot.q0), np.diag(friction.viscous))
        ).real
    )
    assert rate * 1e-3 > 2.78  # one RK4 step per millisecond would be unstable
    assert plant.steps_per_period(1e-3) >= rate * 1e-3
    q0, dq0, tau = robot.q0 + 0.2, np.array([1.0, -2.0]), np.array([0.3, 0.01])
    plant.reset(q0, dq0)
    for _ in range(100):
        plant.advance(tau, 1e-3)

    def rhs(t, x):
        q, v = x[:2], x[2:]
        M = full_mass_matrix(model, data, q)
        return np.concatenate(
            (
                v,
                np.linalg.solve(
                    M, tau - pin.nonLinearEffects(model, data, q, v) - friction.torque(v)
                ),
            )
        )

    ref = solve_ivp(
        rhs, (0, 0.1), np.concatenate((q0, dq0)), method="Radau", rtol=1e-10, atol=1e-12
    ).y[:, -1]
    np.testing.assert_allclose(plant.q, ref[:2], atol=1e-7)
    np.testing.assert_allclose(plant.dq, ref[2:], atol=1e-5)
    assert Plant(robot).steps_per_period(1e-3) == 1  # frictionless: one step per period


@pytest.mark.parametrize("compiled", [False, None])  # None: the compiled RK4 where built
def test_a_period_of_another_length_or_substeps_takes_its_own_rk4_steps(two_link, compiled):
    """A real loop's dt jitters, and substeps may be changed between periods: each period
    integrates exactly as a new plant started from the same state would."""
    friction = JointFriction([0.0, 200.0], [0.0, 0.0])  # stiff: long periods need more steps
    plant = Plant(two_link, friction=friction, compiled=compiled)
    periods = [(1e-3, 1), (8e-3, 1), (1e-3, 1), (4e-3, 1), (4e-3, 3), (1e-3, 3)]
    assert len({plant.steps_per_period(dt) for dt, _ in periods}) == 3
    tau = np.array([3.0, -1.0])
    for dt, substeps in periods:
        plant.substeps = substeps
        new = Plant(two_link, friction=friction, substeps=substeps, compiled=compiled)
        new.reset(plant.q, plant.dq, plant.t)
        plant.advance(tau, dt)
        new.advance(tau, dt)
        np.testing.assert_array_equal(plant.q, new.q)
        np.testing.assert_array_equal(plant.dq, new.dq)


@pytest.mark.parametrize("compiled", [False, None])
def test_the_held_torque_is_one_per_joint(two_link, compiled):
    plant = Plant(two_link, compiled=compiled)
    for tau in (np.zeros(3), np.zeros((2, 1)), 1.0):
        with pytest.raises(
            InputError, match=re.escape(f"tau must have shape (2,), got {np.shape(tau)}")
        ):
            plant.advance(tau, 1e-3)
    assert plant.t == 0.0
    plant.advance([1, 2], 1e-3)  # a list of ints is a torque too
    same = Plant(two_link, compiled=compiled)
    same.advance(np.array([1.0, 2.0]), 1e-3)
    np.testing.assert_array_equal(plant.dq, same.dq)
    assert plant.dq[1] != 0.0


@pytest.mark.parametrize("substeps", [0, -1, 1.5, "2"])
def test_substeps_must_be_a_positive_integer(two_link, substeps):
    with pytest.raises(InputError, match=f"substeps must be a positive integer, got {substeps!r}"):
        Plant(two_link, substeps=substeps)
    assert Plant(two_link, substeps=np.int64(2)).substeps == 2


def test_the_compiled_plant_says_why_it_cannot_take_a_disturbance():
    from pinadapt.errors import CompiledUnavailableError

    two_link = pinadapt.load_robot("two_link")
    per_joint = SineDisturbance(np.array([1.0, 2.0]), 200.0)
    with pytest.raises(CompiledUnavailableError, match="one amplitude per joint"):
        Plant(two_link, disturbance=per_joint, compiled=True)
    with pytest.raises(CompiledUnavailableError, match="the disturbance is a function"):
        Plant(two_link, disturbance=lambda t: 0.0, compiled=True)


def test_torque_limit_from_the_urdf_and_a_zero_period(two_link):
    plant = Plant(two_link, torque_limit="urdf")
    np.testing.assert_array_equal(plant.torque_limit, two_link.effort_limit)
    with pytest.raises(
        InputError, match="torque_limit must be None, 'urdf' or \\(nv,\\), got 'URDF'"
    ):
        Plant(two_link, torque_limit="URDF")
    for dt in (0.0, -1e-3, math.nan, math.inf):  # inf: not a ValueError of ceil(nan)
        with pytest.raises(InputError, match=f"dt must be a positive number, got {dt!r}"):
            plant.advance(np.zeros(2), dt)


@pytest.mark.parametrize("name", ["two_link", "panda"])  # panda: mimic joints, no ABA
def test_a_plant_pickles_and_copies_and_its_copies_move_alike(name):
    import copy
    import pickle

    plant = Plant(pinadapt.load_robot(name), compiled=False)
    copies = [pickle.loads(pickle.dumps(plant)), copy.deepcopy(plant)]
    tau = np.linspace(1.0, 2.0, plant.robot.nv)
    for each in (plant, *copies):
        each.advance(tau, 1e-3)
    for each in copies:
        np.testing.assert_array_equal(each.q, plant.q)
        np.testing.assert_array_equal(each.dq, plant.dq)


def test_a_single_payload_whose_mass_matrix_leaves_double_precision_is_refused(two_link):
    """3e307 kg at the tip: the body's inertia is still finite, M(q0) is not; refused when
    the plant is built, naming the payload's time (one payload: the first stage after the
    robot's own)."""
    heavy = Payload(0.5, 3e307, "link2", (0, 0.5, 0))
    loaded = two_link.with_payload(heavy.mass, heavy.link, heavy.offset)
    assert not np.isfinite(loaded.mass_matrix(two_link.q0)).all()
    with pytest.raises(
        InputError,
        match=r"two_link: with the payload from t = 0\.5 s the mass matrix is not finite",
    ):
        Plant(two_link, payloads=[heavy])


@pytest.mark.parametrize("mass", [1e12, 1e17, 1e300])
def test_a_payload_that_makes_the_mass_matrix_singular_in_double_precision_is_refused(
    two_link, mass
):
    """M(q0) finite but of condition number beyond 1e12 (the arm's own inertia near its last
    digits, or lost: from about 1e17 kg a Cholesky factorisation or an inverse fails) is
    refused by name when the plant is built, as the robot's own singular M(q0) is; 1e10 kg
    (condition number 1e11) still builds."""
    heavy = Payload(0.5, mass, "link2", (0, 0.5, 0))
    M = two_link.with_payload(heavy.mass, heavy.link, heavy.offset).mass_matrix(two_link.q0)
    assert np.isfinite(M).all() and np.linalg.cond(M) > 1e12
    friction = JointFriction(np.ones(2), np.ones(2))
    with pytest.raises(
        InputError,
        match=rf"two_link: with the payload from t = 0\.5 s \({re.escape(f'{mass:g}')} kg on "
        r"link2\) the mass matrix at q0 is singular in double precision",
    ):
        Plant(two_link, friction=friction, payloads=[heavy])
    lighter = Payload(0.5, 1e10, "link2", (0, 0.5, 0))
    M = two_link.with_payload(lighter.mass, lighter.link, lighter.offset).mass_matrix(two_link.q0)
    assert np.linalg.cond(M) < 1e12
    assert Plant(two_link, friction=friction, payloads=[lighter]).max_step > 0


def test_a_running_plant_switches_stages_at_each_payload_and_back_after_a_reset(two_link):
    """Periods of 0.1 s across payloads at 0.3 s and 0.8 s (eight periods sum to
    0.7999999999999999, which counts as 0.8), then resets to earlier times: every period is
    the period of a plant without payloads built on the robot in force then (robot_at)."""
    payloads = [Payload(0.3, 5.0, "link2", (0, 0.5, 0)), Payload(0.8, 8.0, "link1", (0, 0.2, 0))]
    plant = Plant(two_link, payloads=payloads, compiled=False)
    tau = np.array([3.0, -1.0])

    def check_period():
        q, dq, t = plant.q.copy(), plant.dq.copy(), plant.t
        alone = Plant(plant.robot_at(t), compiled=False)
        alone.reset(q, dq, t)
        plant.advance(tau, 0.1)
        alone.advance(tau, 0.1)
        np.testing.assert_allclose(plant.q, alone.q, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(plant.dq, alone.dq, rtol=1e-14, atol=1e-14)

    stages = []
    for _ in range(10):
        stages.append(plant.stage(plant.t))
        check_period()
    assert stages == [0, 0, 0, 1, 1, 1, 1, 1, 2, 2]
    for t, stage in ((0.45, 1), (0.1, 0), (0.85, 2)):
        plant.reset(two_link.q0, np.zeros(2), t)
        assert plant.stage(t) == stage
        check_period()


def test_make_plant_builds_each_kind_with_its_options(two_link):
    plant = make_plant("pinocchio", two_link, substeps=3)
    assert type(plant) is Plant and plant.substeps == 3
    with pytest.raises(InputError, match=r"must be one of \['pinocchio', 'mujoco'\], got 'x'"):
        make_plant("x", two_link)
    pytest.importorskip("mujoco")
    from pinadapt.sim.mujoco_plant import MujocoPlant

    assert isinstance(make_plant("mujoco", two_link), MujocoPlant)


def test_a_new_engine_is_one_registered_class(two_link):
    """A plant registered under a new name is built by make_plant and satisfies the
    protocol the closed loop runs; both shipped engines do too."""
    from pinadapt.sim.mujoco_plant import MujocoPlant
    from pinadapt.sim.plants import PLANTS, PlantProtocol, register_plant

    assert PLANTS["pinocchio"] is Plant and PLANTS["mujoco"] is MujocoPlant
    try:

        @register_plant("test-engine")
        class Engine(Plant):
            pass

        plant = make_plant("test-engine", two_link, substeps=2)
        assert type(plant) is Engine and isinstance(plant, PlantProtocol)
        with pytest.raises(ValueError, match="already registered"):
            register_plant("test-engine")(Engine)
    finally:
        PLANTS.pop("test-engine", None)
    assert isinstance(Plant(two_link), PlantProtocol)
