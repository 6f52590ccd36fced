"""What pinadapt guarantees for inputs at the edge (issue 10), in process: the sub-step cap,
the run size cap, output folders, settings checks, undefined metrics, Ctrl-C.
"""

import json
import math
import time

import numpy as np
import pytest

import pinadapt
from pinadapt import InputError
from pinadapt.model.friction import JointFriction
from pinadapt.sim import Plant
from pinadapt.sim.plant import DIVERGED_SPEED, MAX_SUBSTEPS
from pinadapt.studies import executors
from pinadapt.studies.paper import PaperProtocol, build_paper_case
from pinadapt.studies.scenario import build_scenario
from pinadapt.validation import MAX_SAMPLES, count, number, output_folder, periods


def _decay_rate(robot, viscous):
    """The fastest friction decay rate [1/s] of M(q0)^-1 D, computed independently."""
    M = robot.mass_matrix(robot.q0)
    return float(np.max(np.linalg.eigvals(np.linalg.solve(M, np.diag(viscous))).real))


def test_substeps_follow_the_decay_rate_up_to_the_cap_then_a_clear_error(two_link):
    dt = 1e-3
    # just under the cap: the plant takes ceil(dt * rate) steps; just over: refused
    unit = _decay_rate(two_link, [0.0, 1.0])
    for factor, allowed in ((0.9, True), (1.1, False)):
        viscous = [0.0, factor * MAX_SUBSTEPS / (dt * unit)]
        plant = Plant(two_link, friction=JointFriction(viscous, [0.0, 0.0]))
        if allowed:
            assert plant.steps_per_period(dt) == math.ceil(dt * _decay_rate(two_link, viscous))
        else:
            with pytest.raises(InputError, match=r"joint 'joint2' \(damping .*cap of 1000"):
                plant.steps_per_period(dt)


def test_stiff_friction_is_refused_before_any_work(two_link):
    plant, controller, trajectory = build_paper_case("exponential")
    plant.friction = JointFriction([1e9, 1.0], [0.0, 0.0])
    plant.max_step = plant._stable_step()
    start = time.perf_counter()
    with pytest.raises(InputError, match="joint1.*sub-steps"):
        pinadapt.simulate(plant, controller, trajectory, duration=3.0)
    assert time.perf_counter() - start < 0.5


def test_coulomb_friction_that_chatters_past_divergence_is_refused_naming_it(two_link):
    dt = 1e-3
    # the speed one step of exact-sign Coulomb friction gives joint2 per N m: h (M^-1)_22
    per_newton_metre = dt * np.linalg.inv(two_link.mass_matrix(two_link.q0))[1, 1]
    for factor, allowed in ((0.9, True), (1.1, False)):
        coulomb = [0.0, factor * DIVERGED_SPEED / per_newton_metre]
        plant = Plant(two_link, friction=JointFriction([0.0, 0.0], coulomb))
        if allowed:
            assert plant.steps_per_period(dt) == 1
        else:
            with pytest.raises(InputError, match=r"Coulomb friction of joint 'joint2' \(Fc = "):
                plant.steps_per_period(dt)
    # a scenario's friction beyond double precision: refused before the run, the setting named
    for changes in ({"coulomb": 1e308}, {"coulomb": 1e300, "viscous": 0.0, "friction_scale": 1e8}):
        with pytest.raises(InputError, match=r"Coulomb friction of joint.*\(with .*coulomb = 1e"):
            build_scenario(two_link, pinadapt.Scenario(**changes))


def test_a_divergence_the_coulomb_friction_drives_names_it_not_the_gains(two_link):
    # 1e5 N m on joint2 chatters by about 200 rad/s per 1 ms step: the run diverges early
    scenario = pinadapt.Scenario(coulomb=1e5, duration=0.05)
    (result,) = pinadapt.simulate_scenario(two_link, ["exponential"], scenario)[0].values()
    assert not result.completed and "diverged" in result.message
    assert "Coulomb friction of joint 'joint2' (Fc = 1e+05" in result.message
    assert "lower the Coulomb friction" in result.message


@pytest.mark.parametrize("duration, dt", [(1e9, 1e-3), (0.05, 1e-12)])
def test_a_run_too_large_to_hold_is_refused_before_any_allocation(duration, dt):
    with pytest.raises(InputError, match="samples a run may hold"):
        periods(duration, dt)
    assert periods(MAX_SAMPLES * 1e-3 - 1.0, 1e-3) == MAX_SAMPLES - 1000


def test_output_folder(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(InputError, match="'.*f' is not a folder"):
        output_folder(tmp_path / "f")
    with pytest.raises(InputError, match="lies under '.*f'"):
        output_folder(tmp_path / "f" / "sub" / "deeper")
    with pytest.raises(InputError, match="/dev/null"):
        output_folder("/dev/null")
    assert output_folder(tmp_path / "new" / "sub").is_dir()


@pytest.mark.parametrize(
    "changes, named",
    [
        ({"payload_mass": -1.0}, "payload_mass"),
        ({"payload_mass": float("nan")}, "payload_mass"),
        ({"payload_time": float("nan")}, "payload_time"),
        ({"noise_position": -0.1}, "noise_position"),
        ({"noise_velocity": float("inf")}, "noise_velocity"),
        ({"mass_scale": 0.0}, "mass_scale"),
        ({"seed": -1}, "seed"),
        ({"duration": 0.0}, "duration"),
    ],
)
def test_settings_refuse_invalid_values_naming_the_field(changes, named):
    with pytest.raises(InputError, match=named):
        pinadapt.Scenario(**changes)
    paper = {k: v for k, v in changes.items() if k != "mass_scale"}
    if paper:
        with pytest.raises(InputError, match=named):
            PaperProtocol(**paper)


def test_number_and_count():
    assert number(np.float32(2.5), "x", minimum=0.0) == 2.5
    for bad in (float("nan"), float("inf"), "1", None, True, -1.0):
        with pytest.raises(InputError, match="x must be a finite number >= 0"):
            number(bad, "x", minimum=0.0)
    assert count(3.0, "n") == 3
    for bad in (0, 2.5, -1, "3", None, float("inf")):
        with pytest.raises(InputError, match="n must be a whole number >= 1"):
            count(bad, "n")


def _stopped_run(initial_parameters):
    plant, controller, trajectory = build_paper_case(
        "exponential", initial_parameters=initial_parameters
    )
    return pinadapt.simulate(plant, controller, trajectory, duration=0.05)


def test_metrics_of_a_run_with_no_sample_are_null_and_strict_json():
    result = _stopped_run([1e308] * 6)
    assert not result.completed and result.t.size == 0
    metrics = result.metrics()
    assert metrics["max_abs_error"] == [None, None] and metrics["effort_integral"] is None
    json.dumps(metrics, allow_nan=False)
    assert result.status.count("t = ") == 1, result.status


def test_metrics_of_one_sample():
    plant, controller, trajectory = build_paper_case("exponential")
    full = pinadapt.simulate(plant, controller, trajectory, duration=0.05)
    one = pinadapt.Result(**{name: getattr(full, name)[:1] for name in pinadapt.sim.result.SERIES})
    metrics = one.metrics()
    assert metrics["error_rms"] == [None, None]
    assert metrics["max_abs_error"] == np.abs(full.error[0]).tolist()
    assert metrics["effort_integral"] == 0.0


def test_a_huge_adaptation_gain_stops_the_run_naming_why():
    plant, controller, trajectory = build_paper_case(pinadapt.SlotineLiLaw(1e308))
    result = pinadapt.simulate(plant, controller, trajectory, duration=0.05)
    assert not result.completed
    assert np.isfinite(result.parameter_estimate).all() and np.isfinite(result.tau).all()
    json.dumps(result.metrics(), allow_nan=False)


def test_ctrl_c_in_a_run_keeps_its_samples_and_says_interrupted():
    protocol = PaperProtocol(duration=0.2)
    plant, controller, trajectory = build_paper_case("exponential", protocol=protocol)

    def disturbance(t):
        if t > 0.05:
            raise KeyboardInterrupt
        return 0.0

    plant.disturbance = disturbance
    result = pinadapt.simulate(plant, controller, trajectory, duration=0.2)
    assert result.interrupted and not result.completed
    assert 40 <= result.t.size <= 52 and result.stopped_at == pytest.approx(result.t[-1] + 1e-3)
    assert result.status.count("t = ") == 1


def test_ctrl_c_in_a_sweep_keeps_the_finished_rows(monkeypatch):
    calls = []

    def fake(case):
        calls.append(case)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return {"seed": case["seed"], "status": "completed"}

    monkeypatch.setattr(executors, "simulate_case", fake)
    cases = [{"robot": None, "law": "exponential", "seed": s} for s in range(5)]
    with pytest.raises(executors.SweepInterrupted, match="2 of 5 runs finished") as caught:
        executors.run_sweep(cases, workers=1, progress=False)
    assert [row["seed"] for _, row in sorted(caught.value.rows.items())] == [0, 1]
    with pytest.raises(InputError, match="workers"):
        executors.run_sweep(cases, workers=-1, progress=False)


def test_sub_steps_divide_the_coulomb_chatter_by_their_number(two_link):
    """With substeps = 2 each RK4 step is dt / 2: the exact sign's Coulomb friction chatters
    half as much, so 1.8 times the one-step limit runs and 2.2 times is refused, naming the
    step of 0.0005 s."""
    dt = 1e-3
    per_newton_metre = dt * np.linalg.inv(two_link.mass_matrix(two_link.q0))[1, 1]
    for factor, allowed in ((1.8, True), (2.2, False)):
        coulomb = [0.0, factor * DIVERGED_SPEED / per_newton_metre]
        plant = Plant(two_link, friction=JointFriction([0.0, 0.0], coulomb), substeps=2)
        if allowed:
            assert plant.steps_per_period(dt) == 2
        else:
            with pytest.raises(InputError, match=r"in one RK4 step of 0\.0005 s"):
                plant.steps_per_period(dt)


def test_an_engine_that_holds_coulomb_friction_itself_is_not_refused_for_chatter(two_link):
    """explicit_coulomb False (MuJoCo's frictionloss): the friction that the internal plant
    refuses for its chatter (20 x the one-step limit) is no reason to refuse a period."""
    dt = 1e-3
    per_newton_metre = dt * np.linalg.inv(two_link.mass_matrix(two_link.q0))[1, 1]
    friction = JointFriction([0.0, 0.0], [0.0, 20 * DIVERGED_SPEED / per_newton_metre])

    class Holding(Plant):
        explicit_coulomb = False

    with pytest.raises(InputError, match="Coulomb friction of joint 'joint2'"):
        Plant(two_link, friction=friction).steps_per_period(dt)
    assert Holding(two_link, friction=friction).steps_per_period(dt) == 1


def test_a_friction_decay_beyond_double_precision_needs_infinitely_many_sub_steps(two_link):
    """Fv = 1.5e308 on joint2: M^-1 D leaves double precision (inf, and inf x 0 on the way:
    no RuntimeWarning), the stable step is 0 and any period is refused, naming the joint,
    without a division by zero."""
    plant = Plant(two_link, friction=JointFriction([0.0, 1.5e308], [0.0, 0.0]))
    assert plant.max_step == 0.0
    with pytest.raises(
        InputError, match=r"joint 'joint2' \(damping 1\.5e\+308 .* would need inf RK4 sub-steps"
    ):
        plant.steps_per_period(1e-3)


@pytest.mark.parametrize("name", ["two_link", "ur5"])
def test_the_stable_step_is_one_over_the_fastest_friction_decay_rate(name):
    """max_step = 1 / lambda_max(M(q0)^-1 D) with D = diag(Fv + Fc / width) (h lambda <= 1),
    from the eigenvalues of M^-1 D here; light damping (rates below 1/s) included; the exact
    sign's Coulomb friction does not damp, and a damping whose rate underflows to 0 (5e-324
    on joint1) gives none: no limit (not a division by zero)."""
    robot = pinadapt.load_robot(name)
    nv = robot.nv
    M = robot.mass_matrix(robot.q0)
    light, some = np.linspace(0.2, 0.3, nv), np.linspace(0.5, 2.0, nv)
    for viscous, coulomb, width in (
        (light, np.zeros(nv), None),
        (light, some, 0.25),
        (np.zeros(nv), some, None),
        (np.r_[5e-324, np.zeros(nv - 1)], np.zeros(nv), None),
    ):
        plant = Plant(robot, friction=JointFriction(viscous, coulomb, width))
        slopes = np.zeros(nv) if width is None else coulomb / width
        rates = np.linalg.eigvals(np.linalg.solve(M, np.diag(viscous + slopes))).real
        expected = math.inf if rates.max() <= 0 else 1.0 / rates.max()
        assert plant.max_step == pytest.approx(expected, rel=1e-10)


def test_the_friction_too_stiff_to_integrate_is_named_by_its_own_decay_rate(two_link):
    """Fv = (5e6, 1e6): joint1 has the larger damping, joint2 the faster own rate
    Fv_i (M^-1)_ii (M^-1 = (0.22, 1.96) on the diagonal): joint2 is named."""
    inverse = np.diag(np.linalg.inv(two_link.mass_matrix(two_link.q0)))
    viscous = np.array([5e6, 1e6])
    assert np.argmax(viscous * inverse) == 1 and np.argmax(viscous / inverse) == 0
    plant = Plant(two_link, friction=JointFriction(viscous, [0.0, 0.0]))
    with pytest.raises(InputError, match=r"the friction of joint 'joint2' \(damping 1e\+06 "):
        plant.steps_per_period(1e-3)


def test_a_chatter_beyond_double_precision_is_refused_as_such_without_warnings(two_link):
    """Fc = 1e307 on joint2: Fc (M^-1)_22 is still finite, a step of 100 s times it is not;
    refused, said as more than double precision holds (no RuntimeWarning on the way)."""
    plant = Plant(two_link, friction=JointFriction([0.0, 0.0], [0.0, 1e307]))
    with pytest.raises(InputError, match=r"changes its speed by more than double precision holds"):
        plant.steps_per_period(100.0)
