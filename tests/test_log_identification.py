"""Identification from a robot's log: known truth recovered, the URDF exported and read back,
the consistent fit against an independent solver, bad input, the command line."""

import json
import math

import numpy as np
import pinocchio as pin
import pytest
import scipy.optimize
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pinadapt
from pinadapt.cli import main
from pinadapt.laws.pseudo_inertia import pseudo_inertia, smallest_eigenvalue
from pinadapt.logs import RobotLog, write_log
from pinadapt.model.building import link_parameters
from pinadapt.model.urdf import read_urdf
from pinadapt.output.identified import write_identification
from pinadapt.output.urdf_export import write_urdf
from pinadapt.studies.excitation import ExcitationSettings, export_excitation
from pinadapt.studies.log_identification import LogIdentificationSettings, identify_log
from pinadapt.studies.physical_fit import MARGIN, LinkInertia, Problem, compress, physical, solve
from pinadapt.studies.synthetic_log import LogNoise, sigmoid_friction, simulated_log

#: Friction of the form Gaz et al. identified on a Panda (RA-L 2019), per joint.
GAZ = (
    [0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489],
    [5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336],
    [0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526],
)
NOISE = LogNoise(position=1e-4, velocity=1e-3, torque=0.05)
DURATION = 14.0


def scaled_urdf(robot, factor, path):
    """``robot``'s URDF with every link's mass and inertia times ``factor`` (a user's wrong
    model, written as a file)."""
    own = link_parameters(read_urdf(robot.files.urdf, warn_now=False))
    inertials = {}
    for name, pi in own.items():
        if pi[0] > 0:
            values = physical(pi)
            inertials[name] = np.concatenate(
                ([factor * values[0]], values[1:4], factor * values[4:])
            )
    return write_urdf(robot.files.urdf, path, inertials, {}, package_dirs=robot.files.package_dirs)


def arm_of(name):
    """The robot and the arm that logs (grippers held at q0, as a libfranka log has none)."""
    robot = pinadapt.load_robot(name)
    fingers = [j for j in robot.joint_names if "finger" in j]
    return robot, robot.with_locked_joints(fingers) if fingers else robot


@pytest.fixture(scope="module", params=["ur5", "panda"])
def case(request, tmp_path_factory):
    """A 14 s log of the true robot with Gaz-like friction (Panda: no velocities logged),
    the robot given with 50 % more inertia (as a URDF file), and its identification."""
    robot, arm = arm_of(request.param)
    motion = export_excitation(arm, ExcitationSettings(duration=DURATION, iterations=5))
    k = arm.nv
    friction = sigmoid_friction(*(np.array(p[:k]) for p in GAZ))
    log = simulated_log(
        arm,
        motion.trajectory,
        DURATION,
        friction=lambda dq: friction(dq) + 0.1 * dq,
        noise=NOISE,
        velocities=request.param != "panda",
    )
    folder = tmp_path_factory.mktemp(request.param)
    wrong = pinadapt.load_robot(scaled_urdf(robot, 1.5, folder / "wrong.urdf"))
    with pytest.warns(pinadapt.PinadaptWarning) if arm is not robot else _nothing():
        study = identify_log(wrong, log)
    return request.param, arm, log, study, folder


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *args):
        return False


def test_the_truth_is_recovered_from_an_irregular_noisy_log(case):
    name, arm, log, study, _ = case
    steps = np.diff(log.t)
    assert steps.min() < 0.8e-3 and steps.max() > 5e-3  # the log is irregular
    base = study.robot.base_parameters()
    truth = base.base(arm.parameters())
    found = study.base_parameters(study.identified.model.standard)
    assert np.linalg.norm(found - truth) / np.linalg.norm(truth) < 0.01
    urdf = study.base_parameters(study.nominal.standard)
    assert np.linalg.norm(urdf - truth) / np.linalg.norm(truth) > 0.3  # the given model is wrong
    held_out = np.array(study.held_out_rms("identified"))
    assert np.all(held_out < 1.5 * NOISE.torque), held_out
    assert np.all(np.array(study.held_out_rms("nominal")) > 3 * held_out)
    assert study.identified.consistent(study.links)
    for i, link in enumerate(study.links):
        J = pseudo_inertia(study.identified.solution.link(i))
        assert np.linalg.eigvalsh(J)[0] > 0, link.name
    summary = study.summary()
    assert summary["physically_consistent"] and summary["validation"]["samples"] > 3000
    # Standard deviations: never above the prior's (data only adds information), and the
    # prior's for the first link's mass, which no joint torque sees (its axis is vertical).
    masses = [summary["links"][link.name] for link in study.links]
    prior = [entry["urdf"]["mass"] * study.settings.prior for entry in masses]
    assert all(e["mass_std"] <= p * 1.0001 for e, p in zip(masses, prior, strict=True))
    assert masses[0]["mass_std"] > 0.99 * prior[0]
    assert summary["preprocessing"]["repeated_samples_dropped"] > 0
    json.dumps(summary, allow_nan=False)


def test_the_exported_urdf_reads_back_and_predicts_as_the_fit(case):
    name, arm, log, study, folder = case
    out = folder / "out"
    written = write_identification(study, out)
    assert {p.name for p in written} == {"identified.urdf", "identification.json", "torques.png"}
    document = json.loads((out / "identification.json").read_text())
    check = document["exported_urdf"]
    assert check["parameters_read_back_relative_difference"] < 1e-9
    # Pinocchio alone reads the file and predicts what the fit written predicts.
    np.testing.assert_allclose(check["rms_torque"], study.held_out_rms("exported"), rtol=1e-9)
    assert np.all(np.array(check["rms_torque"]) < 3 * NOISE.torque)
    loaded = pinadapt.load_robot(out / "identified.urdf")
    assert loaded.joint_names == pinadapt.load_robot(name).joint_names  # <mimic> kept
    model = pin.buildModelFromUrdf(str(out / "identified.urdf"))
    for link in study.links:
        inertia = model.inertias[model.frames[model.getFrameId(link.name)].parentJoint]
        assert inertia.mass > 0
    exported = document["urdf_model"]["friction_per_joint"]
    np.testing.assert_allclose(
        np.asarray(model.damping)[: arm.nv], [exported[j]["viscous"] for j in arm.joint_names]
    )
    from pinadapt.sim.mujoco_plant import MujocoPlant

    held = [j for j in loaded.joint_names if j not in arm.joint_names]
    plant = MujocoPlant(loaded.with_locked_joints(held) if held else loaded)
    assert plant.check_against_pinocchio(states=3) < 1e-6
    # pinadapt runs its controller on the identified robot.
    assert main(["run", "--robot", str(out / "identified.urdf"), "--duration", "0.2"]) == 0


def reference_cost(problem, x_start):
    """The same program solved another way: each link's J = U U' + margin with U upper
    triangular (the log-Cholesky map of Rucker & Wensing, RA-L 2022), x >= 0 as squares,
    scipy's least squares; its cost 1/2 ||G z - g||^2, an upper bound of the optimum (its
    point is feasible), near it but slow to reach a boundary optimum."""
    G, g, s = problem.linear()
    n_links = len(problem.links)
    bounded = problem.x_bounded

    def unpack(v):
        z = []
        for i in range(n_links):
            a = v[10 * i : 10 * i + 10]
            U = np.zeros((4, 4))
            U[np.triu_indices(4)] = a
            U[np.diag_indices(4)] = np.exp(U[np.diag_indices(4)])
            J = U @ U.T + MARGIN * np.diag(problem.prior_scales[i][[4, 4, 4, 0]])
            z.append(pinadapt.laws.pseudo_inertia.parameters(J))
        x = v[10 * n_links :].copy()
        x[bounded] = x[bounded] ** 2
        return np.concatenate(z + [x])

    def start(pi, scale):
        J = pseudo_inertia(pi) - MARGIN * np.diag(scale[[4, 4, 4, 0]])
        reverse = np.eye(4)[::-1]
        U = reverse @ np.linalg.cholesky(reverse @ J @ reverse) @ reverse
        U[np.diag_indices(4)] = np.log(np.diag(U))
        return U[np.triu_indices(4)]

    v0 = np.concatenate(
        [
            start(link.nominal, sc)
            for link, sc in zip(problem.links, problem.prior_scales, strict=True)
        ]
        + [np.where(bounded, np.sqrt(np.maximum(x_start, 1e-6)), x_start)]
    )
    result = scipy.optimize.least_squares(lambda v: G @ unpack(v) - g, v0, max_nfev=300)
    return result.cost


def random_problem(rng, consistent_truth: bool):
    """Two links on one body and two bounded unknowns; data from a truth (consistent or
    not) with noise."""
    links = []
    for _ in range(2):
        A = rng.standard_normal((4, 4))
        J = A @ A.T + 0.1 * np.eye(4)
        placement = pin.SE3(pin.exp3(rng.standard_normal(3)), rng.uniform(-1, 1, 3)).homogeneous
        links.append(
            LinkInertia.placed("l", 0, placement, pinadapt.laws.pseudo_inertia.parameters(J))
        )
    # Near the prior (an interior optimum), or one link's Ixx far below zero (a boundary one).
    truth_links = [link.nominal * rng.uniform(0.97, 1.03, 10) for link in links]
    if not consistent_truth:
        truth_links[0] = truth_links[0] - 3.0 * np.abs(truth_links[0]).max() * np.eye(10)[4]
    pi = sum(link.to_body @ t for link, t in zip(links, truth_links, strict=True))
    x_true = np.array([0.5, 0.2])
    rows = 200
    A = rng.standard_normal((rows, 12))
    b = A @ np.concatenate((pi, x_true)) + 0.01 * rng.standard_normal(rows)
    scales = np.array([link.scales(1e-3, 1e-2) for link in links])
    return Problem(
        compress(A, b), links, np.zeros(10), scales, np.zeros(2), np.ones(2), np.array([True, True])
    )


@pytest.mark.parametrize("consistent_truth", [True, False])
def test_the_consistent_fit_matches_an_independent_solver(consistent_truth):
    rng = np.random.default_rng(7 + consistent_truth)
    problem = random_problem(rng, consistent_truth)
    solution = solve(problem, np.array([0.3, 0.3]))
    for i in range(2):
        J = pseudo_inertia(solution.link(i))
        margin = MARGIN * np.diag(problem.prior_scales[i][[4, 4, 4, 0]])
        assert np.linalg.eigvalsh(J - margin)[0] > 0
    assert np.all(solution.z[20:] > 0)
    assert solution.cost <= reference_cost(problem, np.array([0.3, 0.3])) * (1 + 1e-9)
    G, g, _ = problem.linear()

    def cost(z):
        return 0.5 * np.sum((G @ z - g) ** 2)

    def feasible(z):
        return all(
            np.linalg.eigvalsh(
                pseudo_inertia(z[10 * i : 10 * i + 10])
                - MARGIN * np.diag(problem.prior_scales[i][[4, 4, 4, 0]])
            )[0]
            > 0
            for i in range(2)
        ) and np.all(z[20:] > 0)

    # A convex program: along the segment to any feasible point the cost does not fall.
    for _ in range(100):
        links = []
        for i in range(2):
            A = rng.standard_normal((4, 4))
            J = A @ A.T + MARGIN * np.diag(problem.prior_scales[i][[4, 4, 4, 0]]) * 2
            links.append(pinadapt.laws.pseudo_inertia.parameters(J))
        other = np.concatenate(links + [rng.uniform(0.01, 2.0, 2)])
        assert feasible(other)
        for t in (1e-6, 1e-4, 1e-2, 0.3, 1.0):
            trial = (1 - t) * solution.z + t * other
            assert cost(trial) >= solution.cost - 1e-9 * (1 + solution.cost)
    unconstrained = np.linalg.lstsq(G, g, rcond=None)[0]
    inside = all(
        np.linalg.eigvalsh(pseudo_inertia(unconstrained[10 * i : 10 * i + 10]))[0] > 1e-3
        for i in range(2)
    ) and np.all(unconstrained[20:] > 0)
    assert inside == consistent_truth
    if inside:  # an interior optimum is the plain linear least squares
        np.testing.assert_allclose(solution.z, unconstrained, rtol=1e-6, atol=1e-9)
    else:
        assert solution.cost > 0.5 * np.sum((G @ unconstrained - g) ** 2)


@pytest.mark.parametrize("seed", range(6))
def test_the_fit_proves_its_gap_on_random_boundary_problems(seed):
    # Optima on the boundary (an inconsistent truth): the fit reaches its gap, no feasible
    # point found another way costs less, and cost - gap bounds every feasible cost.
    problem = random_problem(np.random.default_rng(100 + seed), consistent_truth=False)
    solution = solve(problem, np.array([0.3, 0.3]))
    other = reference_cost(problem, np.array([0.3, 0.3]))
    assert solution.converged and 0 <= solution.gap <= 1e-12 * (1 + solution.cost)
    assert solution.cost <= other * (1 + 1e-9)
    assert solution.cost - solution.gap <= other


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), torque=st.floats(0.01, 100.0))
def test_random_logs_give_consistent_links(two_link, seed, torque):
    rng = np.random.default_rng(seed)
    n = 3000
    t = np.cumsum(rng.uniform(0.7e-3, 1.3e-3, n))
    phase = rng.uniform(0, 2 * np.pi, 2)
    q = np.sin(2 * np.pi * 0.5 * t[:, None] + phase) * rng.uniform(0.1, 2.0, 2)
    tau = torque * rng.standard_normal((n, 2))  # torques that no rigid body explains
    log = RobotLog(t, q, tau, tuple(two_link.joint_names))
    study = identify_log(two_link, log)
    assert study.identified.consistent(study.links) and study.exported.consistent(study.links)
    for i in range(len(study.links)):
        assert smallest_eigenvalue(study.identified.solution.link(i)) > 0
    json.dumps(study.summary(), allow_nan=False)


def short_log(robot, seconds, rng):
    t = np.arange(0, seconds, 1e-3)
    q = 0.3 * np.sin(np.outer(t, np.arange(1, robot.nv + 1)))
    return RobotLog(t, q, rng.standard_normal(q.shape), tuple(robot.joint_names))


def test_too_short_a_log_says_how_long_it_must_be(ur5, rng):
    with pytest.raises(pinadapt.InputError, match=r"need at least \d+ \(\d[\d.]* s of log"):
        identify_log(ur5, short_log(ur5, 0.35, rng), LogIdentificationSettings(validate=0.0))


def test_a_log_shorter_than_its_validation_part_is_refused(ur5, rng):
    log = short_log(ur5, 3.0, rng)
    with pytest.raises(pinadapt.InputError, match="too short for its validation part"):
        identify_log(ur5, log, LogIdentificationSettings(validate=0.05))


def test_columns_that_name_no_joint_and_wrong_holds_are_refused(ur5, rng):
    log = short_log(ur5, 3.0, rng)
    renamed = RobotLog(log.t, log.q, log.tau, ("elbow", *log.joints[1:]))
    with pytest.raises(pinadapt.InputError, match=r"\['elbow'\] name no joint of ur5"):
        identify_log(ur5, renamed)
    with pytest.raises(pinadapt.InputError, match="only joints the log does not name"):
        identify_log(ur5, log, hold={"elbow_joint": 0.1})
    for bad in (dict(validate=1.0), dict(cutoff=0.0), dict(friction="stribeck"), dict(prior=-1)):
        with pytest.raises(pinadapt.InputError):
            LogIdentificationSettings(**bad)


def test_a_joint_that_never_moves_is_reported_not_identified(ur5):
    t = np.arange(0, 8, 1e-3)
    q = 0.4 * np.sin(np.outer(t, [0.7, 1.1, 1.3, 1.7, 1.9, 2.3]))
    q[:, 5] = 0.2  # the last joint is still
    rng = np.random.default_rng(1)
    log = RobotLog(t, q, rng.standard_normal(q.shape), tuple(ur5.joint_names))
    study = identify_log(ur5, log)
    summary = study.summary()
    assert "wrist_3_joint.viscous" in summary["unidentified"]
    assert summary["physically_consistent"]


def test_held_joints_are_held_where_the_user_says(tmp_path):
    robot, arm = arm_of("panda")
    finger = "panda_finger_joint1"
    log = short_log(arm, 12.0, np.random.default_rng(2))
    with pytest.warns(pinadapt.PinadaptWarning, match=rf"held \({finger} at 0.03\)"):
        study = identify_log(robot, log, hold={finger: 0.03})
    assert study.matched.positions == {finger: 0.03, "panda_finger_joint2": 0.03}
    wide = pinadapt.studies.log_matching.held_robot(robot, [finger], {finger: 0.03})[0]
    near = robot.with_locked_joints([finger])  # at q0
    # The fingers 3 cm open move the hand's centre of mass: a different model from q0's.
    assert not np.allclose(wide.parameters(), near.parameters())
    np.testing.assert_allclose(study.nominal.standard, wide.parameters())


def test_the_command_identifies_a_log_and_names_what_it_wrote(tmp_path, capsys):
    robot, arm = arm_of("ur5")
    motion = export_excitation(arm, ExcitationSettings(duration=10.0, iterations=3))
    log = simulated_log(arm, motion.trajectory, 10.0, friction=lambda dq: 0.4 * np.sign(dq))
    path = write_log(log, tmp_path / "ur5.csv")
    code = main(["identify", "--robot", "ur5", "--log", str(path), "--out", str(tmp_path / "o")])
    out = capsys.readouterr().out
    assert code == 0
    assert "wrote identified.urdf, identification.json, torques.png" in out
    document = json.loads((tmp_path / "o" / "identification.json").read_text())
    assert document["physically_consistent"] and len(document["validation"]["rms_torque"]) == 6
    assert document["settings"]["friction"] == "viscous-coulomb-offset"


@pytest.mark.parametrize(
    "args, message",
    [
        (["--log", "missing.npz"], "no such log file"),
        (["--log", "log.csv", "--duration", "3"], "--duration: options of the simulated study"),
        (["--validate", "0.2"], r"--validate: options of an identification from a log"),
        (["--log", "log.csv", "--validate", "1"], r"validate must be in \[0, 1\)"),
        (["--log", "log.csv", "--hold", "wrist=1"], "only joints the log does not name"),
    ],
)
def test_bad_identify_commands_are_one_line_errors(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    log = short_log(pinadapt.load_robot("ur5"), 3.0, np.random.default_rng(0))
    write_log(log, tmp_path / "log.csv")
    code = main(["identify", "--robot", "ur5", *args])
    err = capsys.readouterr().err
    assert code == 2
    lines = [line for line in err.splitlines() if not line.startswith("pinadapt: warning")]
    assert len(lines) == 1 and lines[0].startswith("pinadapt: error:")
    assert __import__("re").search(message, lines[0]), lines[0]


def test_exported_excitation_is_rest_to_rest_within_the_limits(tmp_path, capsys):
    code = main(
        ["excite", "--robot", "panda", "--duration", "12", "--iterations", "3", "--rate", "500",
         "--hold", "panda_finger_joint1=0.01", "--out", str(tmp_path)]
    )  # fmt: skip
    assert code == 0 and "condition number" in capsys.readouterr().out
    data = np.load(tmp_path / "excitation.npz")
    t, q, dq, ddq = data["t"], data["q"], data["dq"], data["ddq"]
    robot = pinadapt.load_robot("panda")
    arm = pinadapt.studies.log_matching.held_robot(robot, ["panda_finger_joint1"], {})[0]
    assert list(data["joints"]) == arm.joint_names and q.shape == (6001, 7)
    np.testing.assert_allclose(t[[0, -1]], [0.0, 12.0])
    home = arm.q0
    for k in (0, -1):  # at rest at q0, with no acceleration
        np.testing.assert_allclose(q[k], home, atol=1e-12)
        np.testing.assert_allclose(dq[k], 0.0, atol=1e-12)
        np.testing.assert_allclose(ddq[k], 0.0, atol=1e-9)
    lower, upper = arm.position_limits()
    assert np.all(q >= lower) and np.all(q <= upper)
    assert np.all(np.abs(dq) <= arm.velocity_limit * (1 + 1e-9))
    assert np.all(np.abs(ddq) <= 5.0 * (1 + 1e-9))
    np.testing.assert_allclose(np.gradient(q, t, axis=0)[1:-1], dq[1:-1], atol=2e-3)
    document = json.loads((tmp_path / "excitation.json").read_text())
    assert math.isfinite(document["condition_number"]) and document["held_joints"]
    header = (tmp_path / "excitation.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["t", "q:panda_joint1"] and header[-1] == "ddq:panda_joint7"


def test_lagging_logged_velocities_are_replaced_by_the_derivative_of_the_positions():
    # A driver that filters its velocity estimate logs it 10 ms late: auto notices (the
    # logged velocity differs from the positions' derivative) and differentiates instead.
    robot, arm = arm_of("ur5")
    motion = export_excitation(arm, ExcitationSettings(duration=10.0, iterations=3))
    log = simulated_log(arm, motion.trajectory, 10.0, noise=NOISE)
    late = np.array([np.interp(log.t - 0.01, log.t, log.dq[:, j]) for j in range(6)]).T
    lagging = RobotLog(log.t, log.q, log.tau, log.joints, late)
    auto = identify_log(robot, lagging)
    forced = identify_log(robot, lagging, LogIdentificationSettings(velocities="logged"))
    assert auto.preprocessing["velocities"] == "derivative of the filtered positions"
    assert max(auto.preprocessing["velocity_disagreement"]) > 0.01
    assert forced.preprocessing["velocities"] == "logged, filtered"
    # Differentiating the positions twice amplifies their noise (1e-4 rad here): within 2x
    # the torque noise, where the lagging velocities err by several times more.
    assert max(auto.held_out_rms("identified")) < 2.0 * NOISE.torque
    assert max(forced.held_out_rms("identified")) > 3 * max(auto.held_out_rms("identified"))
    clean = identify_log(robot, log)  # the same log with its velocities on time
    assert clean.preprocessing["velocities"] == "logged, filtered"


def test_prefixed_or_shortened_joint_names_are_matched_when_unambiguous(ur5, rng):
    from pinadapt.studies.log_matching import match

    log = short_log(ur5, 0.1, rng)
    short = [n.replace("_joint", "") for n in ur5.joint_names]  # shoulder_pan, ... no match
    prefixed = [f"ur5/{n}" for n in ur5.joint_names]
    with pytest.warns(pinadapt.PinadaptWarning, match="ur5/elbow_joint -> elbow_joint"):
        matched = match(ur5, RobotLog(log.t, log.q, log.tau, tuple(prefixed)))
    assert matched.log.joints == tuple(ur5.joint_names)
    with pytest.raises(pinadapt.InputError, match="name no joint of ur5"):
        match(ur5, RobotLog(log.t, log.q, log.tau, tuple(short)))
    panda = pinadapt.load_robot("panda")
    names = tuple(f"joint{i}" for i in range(1, 8))
    log = RobotLog(log.t, np.zeros((len(log.t), 7)), np.zeros((len(log.t), 7)), names)
    with pytest.warns(pinadapt.PinadaptWarning, match="joint1 -> panda_joint1"):
        matched = match(panda, log)
    assert matched.log.joints == tuple(f"panda_joint{i}" for i in range(1, 8))


def test_a_fit_stopped_at_its_step_limit_is_kept_inside_the_set():
    problem = random_problem(np.random.default_rng(11), consistent_truth=False)
    full = solve(problem, np.array([0.3, 0.3]))
    stopped = solve(problem, np.array([0.3, 0.3]), max_newton=3)
    assert full.converged and not stopped.converged and stopped.newton == 3
    assert stopped.cost > full.cost
    # what the stopped fit proves still holds: its gap bounds its distance to the optimum
    assert np.isfinite(stopped.gap) and stopped.gap > 1e-12 * (1 + stopped.cost)
    assert stopped.cost - stopped.gap <= full.cost * (1 + 1e-12)
    for i in range(2):
        assert smallest_eigenvalue(stopped.link(i)) > 0
