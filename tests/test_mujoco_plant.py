"""MuJoCo as the plant: its model equals Pinocchio's, its closed loop the internal plant's,
payloads and disturbances act at their time, and Table 5 holds on it.
"""

import json
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from helpers import chain_urdf
from pinadapt.cli import main
from pinadapt.sim.plant import Plant
from pinadapt.sim.plants import make_plant
from pinadapt.studies.scenario import Scenario, simulate_scenario

mujoco = pytest.importorskip("mujoco", reason="mujoco (extra mujoco) is not installed")
from pinadapt.sim.mujoco_plant import MujocoPlant  # noqa: E402

#: A chain with what the importer must get right: an origin with rpy, an unaligned axis,
#: a prismatic joint, and a fixed child link whose mass Pinocchio lumps into its parent.
ODD_URDF = """<?xml version="1.0"?>
<robot name="odd">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0 0.2" rpy="0.3 0.2 0.1"/><mass value="2"/>
    <inertia ixx="0.05" ixy="0.01" ixz="0" iyy="0.04" iyz="0.002" izz="0.03"/></inertial></link>
  <link name="b"><inertial><origin xyz="0 0.1 0.1"/><mass value="1.5"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0.05"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="c"><inertial><origin xyz="0.05 0 0"/><mass value="0.7"/>
    <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.005"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1" rpy="0 0.4 0"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.4" rpy="0.2 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="fix" type="fixed"><parent link="b"/><child link="tool"/>
    <origin xyz="0 0.1 0.2" rpy="0 0 0.5"/></joint>
  <joint name="j3" type="prismatic"><parent link="tool"/><child link="c"/>
    <origin xyz="0 0 0.1"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.1" effort="20" velocity="1"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    folder = tmp_path_factory.mktemp("urdf")
    (folder / "odd.urdf").write_text(ODD_URDF)
    (folder / "chain.urdf").write_text(chain_urdf(["revolute", "prismatic", "continuous"]))
    names = ["two_link", "ur5", "panda", "kinova"]
    return [pinadapt.load_robot(n) for n in names] + [
        pinadapt.load_robot(folder / f) for f in ("odd.urdf", "chain.urdf")
    ]


def test_mujoco_mass_matrix_and_bias_equal_pinocchio_at_random_states(robots):
    rng = np.random.default_rng(7)
    for robot in robots:
        plant = MujocoPlant(robot)
        # G: MuJoCo's velocity of a Pinocchio velocity (a mimic joint's row: its multiplier)
        m, d, G = plant.mj_model, mujoco.MjData(plant.mj_model), plant.layout.G
        M = np.zeros((m.nv, m.nv))
        data = robot.model.createData()
        for _ in range(5):
            q = robot.integrate(robot.q0, rng.uniform(-2, 2, robot.nv))
            v = rng.uniform(-2, 2, robot.nv)
            plant.layout.to_qpos(q, d.qpos)
            d.qvel[:] = G @ v
            mujoco.mj_forward(m, d)
            try:
                mujoco.mj_fullM(m, d, M)
            except TypeError:  # MuJoCo 3
                mujoco.mj_fullM(m, M, d.qM)
            expected = robot.mass_matrix(q)
            np.testing.assert_allclose(
                G.T @ M @ G, expected, rtol=0, atol=1e-10 * np.abs(expected).max()
            )
            bias = pin.rnea(robot.model, data, q, v, np.zeros(robot.nv))
            np.testing.assert_allclose(
                G.T @ d.qfrc_bias, bias, rtol=0, atol=1e-10 * np.abs(bias).max()
            )
            np.testing.assert_allclose(plant.layout.from_qpos(d.qpos, robot.nq), q, atol=1e-12)


def test_a_mismatch_names_the_joint(ur5):
    plant = MujocoPlant(ur5)
    plant.mj_model.dof_armature[plant.layout.dof[3]] += 0.01  # MuJoCo's M(q)[3, 3] only
    with pytest.raises(pinadapt.EngineMismatchError, match="mass matrix.*'wrist_1_joint'"):
        plant.check_against_pinocchio()


def test_the_closed_loop_agrees_with_the_internal_plant_without_coulomb_friction(ur5):
    # Viscous friction and a payload at t = 0.2 s, no Coulomb friction: both plants
    # integrate the same ODE with RK4 at the same step.
    scenario = Scenario(duration=0.5, coulomb=0.0, payload_time=0.2, mass_scale=1.2)
    runs = {
        plant: simulate_scenario(
            ur5, ["slotine-li"], Scenario(**{**vars(scenario), "plant": plant})
        )[0]
        for plant in ("pinocchio", "mujoco")
    }
    ours, theirs = (runs[p]["slotine-li"] for p in ("mujoco", "pinocchio"))
    assert ours.completed and theirs.completed
    assert np.abs(theirs.error).max() > 1e-3  # the comparison is not between two still arms
    np.testing.assert_allclose(ours.q, theirs.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.tau, theirs.tau, rtol=1e-7, atol=1e-7)


def test_payload_and_disturbance_act_from_their_time(ur5):
    """Held at the gravity torque of the bare arm, the plant stays still until the payload
    (t = 0.02 s) joins, then sags; a disturbance from t = 0.04 s adds to it, as on the
    internal plant (to 1e-6 rad/s: MuJoCo holds the disturbance at its mid-step value,
    the internal plant's RK4 samples it at its stages).
    """
    hold = pin.rnea(ur5.model, ur5.model.createData(), ur5.q0, np.zeros(6), np.zeros(6))

    def disturbance(t):  # a ramp from t = 0.04 s, 200 N m/s on the shoulder
        return np.array([0.0, 200.0 * max(t - 0.04, 0.0), 0.0, 0.0, 0.0, 0.0])

    options = {
        "payloads": [pinadapt.Payload(0.02, 3.0, "wrist_3_link")],
        "disturbance": disturbance,
    }
    plants = {kind: make_plant(kind, ur5, **options) for kind in ("pinocchio", "mujoco")}
    states = {kind: [] for kind in plants}
    for kind, plant in plants.items():
        for _ in range(60):
            plant.advance(hold, 1e-3)
            states[kind].append(plant.dq.copy())
    dq = np.array(states["mujoco"])
    assert np.abs(dq[:19]).max() < 1e-9  # t <= 0.019 s: at rest
    assert np.abs(dq[20]).max() > 1e-4  # the payload's weight acts at once
    bare = MujocoPlant(ur5, payloads=options["payloads"])
    for _ in range(60):
        bare.advance(hold, 1e-3)
    assert np.abs(bare.dq[1] - dq[-1, 1]) > 1e-3  # the disturbance did something
    np.testing.assert_allclose(dq, np.array(states["pinocchio"]), rtol=0, atol=1e-6)


def test_reproduce_on_mujoco_matches_the_internal_plant(capsys, tmp_path):
    assert main(["reproduce", "--plant", "mujoco", "--out", str(tmp_path), "--no-figures"]) == 0
    out = capsys.readouterr().out
    assert "Table 5 on mujoco beside the internal plant" in out
    document = json.loads((tmp_path / "metrics.json").read_text())
    assert document["protocol"]["plant"] == "mujoco"
    for law in ("exponential", "slotine-li"):
        ours = np.array(document["cases"][law]["max_abs_error"])
        internal = np.array(document["internal_plant"]["cases"][law]["max_abs_error"])
        assert np.all(np.abs(ours / internal - 1) < 0.25), (law, ours, internal)
    # The guide's table is this run's (4 significant digits).
    table = (Path(__file__).parents[1] / "docs" / "tables" / "table5-mujoco.md").read_text()
    rows = [[c.strip() for c in line.split("|")[1:-1]] for line in table.splitlines()[2:]]
    rows = [row for row in rows if row]
    keys = {
        "max abs": "max_abs_error",
        "2-norm of sampled error": "error_norm_sampled",
        "RMS": "error_rms",
        "2-norm of sampled effort": "effort_norm_sampled",
    }
    assert len(rows) == 8
    for label, joint, *values in rows:
        measure = next(v for k, v in keys.items() if label.startswith(k))
        j = int(joint) - 1
        expected = [
            source[law][measure][j]
            for law in ("exponential", "slotine-li")
            for source in (document["internal_plant"]["cases"], document["cases"])
        ]
        assert [float(v) for v in values] == pytest.approx(expected, rel=1e-3)


def test_run_on_mujoco_with_both_laws(capsys):
    argv = ["run", "--robot", "panda", "--plant", "mujoco", "--duration", "0.2"]
    assert main([*argv, "--law", "exponential", "--law", "slotine-li"]) == 0
    out = capsys.readouterr().out
    assert [line.split()[-1] for line in out.splitlines()[2:5]] == ["completed"] * 3


def test_without_mujoco_the_extra_is_named(monkeypatch, two_link):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(pinadapt.MissingExtraError, match=r"pinadapt\[mujoco\]"):
        make_plant("mujoco", two_link)
    assert isinstance(make_plant("pinocchio", two_link), Plant)
    with pytest.raises(pinadapt.InputError, match="plant must be one of"):
        make_plant("bullet", two_link)


def test_joints_locked_in_pinocchio_are_fixed_in_mujoco():
    robot = pinadapt.load_robot("bravo7_gripper")  # two fingers that move no mass
    locked = robot.with_locked_joints(robot.massless_joints())
    plant = MujocoPlant(locked)
    assert plant.mj_model.nv == locked.nv == robot.nv - 2
    assert plant.check_against_pinocchio(states=5) < 1e-12


def test_a_mimic_joint_follows_its_leader_in_mujoco():
    """Panda's second finger is a MuJoCo joint equality: driven for 0.5 s, it stays on
    q_f = a q_l + b to 1e-6 m, and MuJoCo moves as the internal plant, which holds it exactly.
    """
    panda = pinadapt.load_robot("panda")
    (coupling,) = panda.couplings
    ours, theirs = Plant(panda, compiled=False), MujocoPlant(panda)
    joints = [theirs.mj_model.joint(i).name for i in range(theirs.mj_model.njnt)]
    follower, leader = (
        theirs.mj_model.jnt_qposadr[joints.index(name)]
        for name in (coupling.follower, coupling.leader)
    )
    hold = panda.mimic.bias(panda.q0, np.zeros(panda.nv))
    worst = 0.0
    for k in range(500):
        tau = hold + 0.5 * np.sin(2 * np.pi * k * 1e-3) * np.r_[np.ones(7), 20.0]
        ours.advance(tau, 1e-3)
        theirs.advance(tau, 1e-3)
        qpos = theirs.mj_data.qpos
        worst = max(
            worst, abs(qpos[follower] - coupling.multiplier * qpos[leader] - coupling.offset)
        )
    assert worst < 1e-6
    assert abs(ours.q[-1] - panda.q0[-1]) > 1e-3  # the fingers did move
    np.testing.assert_allclose(theirs.q, ours.q, atol=1e-4)


def test_mujoco_writes_no_log_file_and_its_warnings_are_reported(two_link, tmp_path, monkeypatch):
    # MuJoCo's own handler appends every warning to MUJOCO_LOG.TXT in the working folder.
    monkeypatch.chdir(tmp_path)
    plant = MujocoPlant(two_link)
    plant.reset(two_link.q0, np.zeros(2))
    with pytest.raises(pinadapt.SimulationError, match="bad acceleration"):
        plant.advance(np.array([1e300, -1e300]), 1e-3)
    assert list(tmp_path.iterdir()) == []
    from pinadapt.sim import mujoco_plant

    with pytest.warns(pinadapt.SimulationWarning, match="two_link: MuJoCo: a test message"):
        mujoco.get_mju_user_warning()("a test message")  # as MuJoCo calls it, compiling
        mujoco_plant._compile(mujoco, two_link)
    assert list(tmp_path.iterdir()) == []
