"""Numbers of reference runs, pinned before the speed work: optimisations must not change
results. Tolerances are at the level of floating-point reordering, not of physics."""

import numpy as np
import pytest

import pinadapt
from pinadapt import compiled
from pinadapt.laws import PrintedExponentialLaw, SlotineLiLaw
from pinadapt.studies.paper import simulate_paper_case
from pinadapt.studies.scenario import Scenario, simulate_scenario

RTOL, ATOL = 1e-9, 1e-12


@pytest.fixture(autouse=True, params=["python", "compiled"])
def period(request, monkeypatch):
    """Every reference run with the Python period and with the compiled one (where the
    controller can have it: the Pinocchio regressor; the paper's 6-parameter model is Python).
    """
    if request.param == "compiled" and compiled.unavailable_reason() is not None:
        pytest.skip(f"no compiled period: {compiled.unavailable_reason()}")
    monkeypatch.setattr(compiled, "default", None if request.param == "compiled" else False)
    return request.param


PAPER = {
    "exponential": {
        "tau_end": [-96.52350035242503, 17.781708753842057],
        "error_1500": [0.001244714970707328, -0.0007053256522404627],
        "parameters_end": [
            8.614108974996068,
            2.089120602113913,
            2.0084863522965914,
            5.391027609355588,
            5.391027609355588,
            2.989840516918626,
        ],
        "friction_end": [
            0.10011323668346095,
            -0.09540594160100868,
            -0.014542449197852747,
            -0.07202792986922191,
        ],
    },
    "slotine-li": {
        "tau_end": [-98.41697859626515, 17.175723348069955],
        "error_1500": [0.0008494010822399645, -0.0007059920098280159],
        "parameters_end": [
            8.527952919374577,
            2.062204173665793,
            2.375748472928032,
            6.6643605471646215,
            6.6643605471646215,
            3.9194548665482514,
        ],
        "friction_end": [
            0.11203802210194895,
            -0.0718006399682209,
            0.04791733097300625,
            -0.054418132076692285,
        ],
    },
}


@pytest.mark.parametrize("law", list(PAPER))
def test_paper_case(law):
    result = simulate_paper_case(law)
    ref = PAPER[law]
    np.testing.assert_allclose(result.tau[-1], ref["tau_end"], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(result.error[1500], ref["error_1500"], rtol=1e-7, atol=ATOL)
    np.testing.assert_allclose(result.parameter_estimate[-1], ref["parameters_end"], rtol=RTOL)
    np.testing.assert_allclose(
        result.friction_estimate[-1], ref["friction_end"], rtol=1e-7, atol=ATOL
    )


UR5 = {
    "exponential": (
        [
            0.14522923535283105,
            -86.36272215131262,
            -28.033355524935132,
            1.41573632219505,
            -0.3746375625636886,
            -0.14153343776934266,
        ],
        23.670507868997028,
    ),
    "slotine-li": (
        [
            0.14571808851095902,
            -86.36060701336888,
            -28.033877526646393,
            1.4168536549247792,
            -0.3733406907759927,
            -0.14186747039135308,
        ],
        23.8261134125934,
    ),
}


def test_ur5_noisy_scenario():
    ur5 = pinadapt.load_robot("ur5")
    # The defaults of the scenario when these numbers were taken: K = 100 M_ii(q0), and
    # the URDF friction when the URDF has some.
    K = 100 * np.diag(ur5.mass_matrix(ur5.q0))
    scenario = Scenario(duration=0.5, K=K, noise_position=1e-4, noise_velocity=1e-3, seed=3)
    # The laws as they were then: the printed exponential law, Slotine-Li with Gamma = 1 (SI).
    laws = {"exponential": PrintedExponentialLaw(), "slotine-li": SlotineLiLaw(1.0, units="si")}
    results, _ = simulate_scenario(ur5, laws, scenario)
    for law, (tau_end, estimate_sum) in UR5.items():
        np.testing.assert_allclose(results[law].tau[-1], tau_end, rtol=1e-7, atol=1e-9)
        assert results[law].parameter_estimate[-1].sum() == pytest.approx(estimate_sum, rel=RTOL)


def test_continuous_joints_scenario():
    robot = pinadapt.load_robot("double_pendulum_continuous")
    K = 100 * np.diag(robot.mass_matrix(robot.q0))
    scenario = Scenario(duration=1.0, trajectory="quintic", amplitude=4.0, K=K, friction="urdf")
    results, _ = simulate_scenario(robot, {"exponential": PrintedExponentialLaw()}, scenario)
    result = results["exponential"]
    np.testing.assert_allclose(
        result.q[-1],
        [-0.65360058155403, -0.7568396658422667, -0.6535010066538509, -0.7569256464821386],
        rtol=1e-8,
    )
    np.testing.assert_allclose(
        result.tau[-1], [0.07673312254499161, -0.3314311622135944], rtol=1e-7
    )
    assert result.parameter_estimate[-1].sum() == pytest.approx(0.7044850007590325, rel=RTOL)
