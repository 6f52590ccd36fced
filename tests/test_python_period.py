"""The Python control period where the compiled one is missing: the fallback and its
notice, and the diagnosis of a torque that leaves double precision. These run with or
without the extension built (tests/test_compiled.py compares the two periods)."""

import sys
import warnings

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from pinadapt import compiled
from pinadapt.controller import AdaptiveController
from pinadapt.errors import CompiledUnavailableError, CompiledUnavailableWarning

#: (controller options, step inputs, words of the message): a torque beyond double precision.
BEYOND_DOUBLE = [
    ({"K": 1e308}, {}, "K up to 1e+308"),
    ({"initial_parameters": [1e308] * 20}, {}, "estimates pi_hat"),
    ({}, {"dq": [1e308, 1e308]}, "dq up to 1e+308"),
    ({}, {"ddq_des": [1e308, 0.0]}, "ddq_des + Lambda de up to 1e+308"),
]
#: (controller options, step inputs): a torque made NaN.
MADE_NAN = [
    # Y theta = +inf (9.81 x 1e308) against K sigma = -2e308: inf - inf in the torque
    ({"K": 1e308, "Lambda": 1.0, "initial_parameters": [1e308] * 20}, {"q_des": [-2.0, -2.0]}),
    # M ddq_r beyond double precision in Y, times zero estimates: inf x 0 in Y theta
    ({"initial_parameters": [0.0] * 20}, {"ddq_des": [1e308, 0.0]}),
]


def stop_message(
    two_link, options, state, match=None, compiled_period=False, unchecked=False
) -> str:
    """The SimulationError message (matching ``match``) of one step (``step_unchecked``
    when ``unchecked``) of the exponential law's controller from the home pose, with the
    inputs ``state`` overrides."""
    options = {"K": 105.0, "Lambda": 110.0, **options}
    controller = AdaptiveController(two_link, "exponential", compiled=compiled_period, **options)
    inputs = dict(q=two_link.q0, dq=np.zeros(2), q_des=two_link.q0 + 0.1)
    inputs.update(dq_des=np.zeros(2), ddq_des=np.zeros(2))
    inputs.update({k: np.array(v) for k, v in state.items()})
    with pytest.raises(pinadapt.SimulationError, match=match) as info:
        (controller.step_unchecked if unchecked else controller.step)(**inputs, dt=1e-3)
    return str(info.value)


@pytest.mark.parametrize("options, state, named", BEYOND_DOUBLE)
def test_a_torque_leaving_double_precision_names_the_term(two_link, options, state, named):
    message = stop_message(two_link, options, state)
    assert named in message and "joint 'joint1'" in message


@pytest.mark.parametrize("options, state", MADE_NAN)
def test_a_torque_made_nan_names_the_model_term_without_a_warning(two_link, options, state):
    stop_message(two_link, options, state, match="the model term")


def test_missing_extension_falls_back_once_with_a_warning(monkeypatch, two_link):
    """compiled=None (the default, whatever PINADAPT_COMPILED says): the Python period with
    one warning (in a clone, where it can be built); compiled=True: an error."""
    monkeypatch.setattr(compiled, "in_clone", lambda: True)
    monkeypatch.setattr(compiled, "default", None)
    monkeypatch.setitem(sys.modules, "pinadapt_compiled", None)  # import fails
    monkeypatch.setattr(compiled, "_module", None)
    monkeypatch.setattr(compiled, "_reason", None)
    monkeypatch.setattr(compiled, "_warned", False)
    with pytest.warns(CompiledUnavailableWarning, match="Python control period is used"):
        ctrl = AdaptiveController(two_link, K=10, Lambda=5)
    assert not ctrl.compiled
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        AdaptiveController(two_link, K=10, Lambda=5)  # said once only
    with pytest.raises(CompiledUnavailableError, match="not installed"):
        AdaptiveController(two_link, K=10, Lambda=5, compiled=True)


def test_an_installed_wheel_says_nothing_of_the_missing_extension(monkeypatch, two_link):
    assert compiled.in_clone()  # the tests run from the repository, where ext/ is
    monkeypatch.setattr(compiled, "in_clone", lambda: False)  # as in site-packages
    monkeypatch.setattr(compiled, "default", None)
    monkeypatch.setitem(sys.modules, "pinadapt_compiled", None)
    monkeypatch.setattr(compiled, "_module", None)
    monkeypatch.setattr(compiled, "_reason", None)
    monkeypatch.setattr(compiled, "_warned", False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not AdaptiveController(two_link, K=10, Lambda=5).compiled


@pytest.mark.parametrize(
    ("built_against", "interface", "expected"),
    [
        ("3.0.0", compiled.INTERFACE, "built against pinocchio 3.0.0"),
        (pin.__version__, None, f"has interface 1, this pinadapt needs {compiled.INTERFACE}"),
        (None, None, "cannot open shared object"),
    ],
    ids=["another pin", "older sources", "a library missing"],
)
def test_an_installed_extension_that_cannot_load_is_said_once(
    monkeypatch, two_link, built_against, interface, expected
):
    """Outside a clone too: an extension built against another pin, one built from older
    sources (its bindings not the ones this pinadapt calls), or one whose import fails
    inside the package (a library missing), gets one warning naming why."""

    class Other:  # the installed module, built against another pin or from older sources
        pinocchio_version = built_against

    if interface is not None:
        Other.interface = interface

    def broken(*args, **kwargs):
        raise ImportError("libpinocchio_default.so: cannot open shared object file")

    monkeypatch.setattr(compiled, "in_clone", lambda: False)
    monkeypatch.setattr(compiled, "default", None)
    if built_against is None:
        monkeypatch.delitem(sys.modules, "pinadapt_compiled", raising=False)
        real_import = __import__
        monkeypatch.setattr(
            "builtins.__import__",
            lambda name, *a, **k: (
                broken() if name == "pinadapt_compiled" else real_import(name, *a, **k)
            ),
        )
    else:
        monkeypatch.setitem(sys.modules, "pinadapt_compiled", Other)
    monkeypatch.setattr(compiled, "_module", None)
    monkeypatch.setattr(compiled, "_reason", None)
    monkeypatch.setattr(compiled, "_warned", False)
    with pytest.warns(CompiledUnavailableWarning, match=expected):
        assert not AdaptiveController(two_link, K=10, Lambda=5).compiled
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        AdaptiveController(two_link, K=10, Lambda=5)  # said once only


@pytest.mark.parametrize("calls", [2, 3])
def test_the_python_period_takes_the_two_call_regressors_own_form(ur5, calls, monkeypatch, rng):
    """With the two-call regressor the period builds its velocities itself and calls
    ``from_velocities`` (not the regressor, which would form them again); with the
    three-call one it calls the regressor. Both give the regressor's torque."""
    from helpers import random_state
    from pinadapt.controller.period import TorquePeriod
    from pinadapt.model.regressor import SlotineLiRegressor

    regressor = SlotineLiRegressor(ur5.model, calls=calls)
    nv = ur5.nv
    period = TorquePeriod(ur5, regressor, 3.0 * np.eye(nv), 10.0 * np.eye(nv), None, None)
    called = []
    plain = SlotineLiRegressor.__call__

    def counted(self, *args, **kwargs):
        called.append(1)
        return plain(self, *args, **kwargs)

    monkeypatch.setattr(SlotineLiRegressor, "__call__", counted)
    q, dq, _, _ = random_state(ur5, rng)
    dq_des = rng.standard_normal(nv)
    theta = np.concatenate((regressor.parameters(), np.ones(2 * nv)))  # Fv = Fc = 1
    tau = period.torque(q, dq, q, dq_des, np.zeros(nv), theta)
    assert len(called) == (calls == 3)
    # q_des = q: dq_r = dq_des, ddq_r = Lambda (dq_des - dq), sigma = dq_r - dq
    Y = plain(regressor, q, dq, dq_des, 3.0 * (dq_des - dq))
    expected = Y @ theta[: regressor.n_parameters] + dq_des + np.sign(dq_des)
    expected += 10.0 * (dq_des - dq)
    np.testing.assert_allclose(tau, expected, rtol=1e-13, atol=1e-12)


def test_the_python_period_takes_q_des_minus_q_where_it_is_the_difference(monkeypatch, rng):
    """On a robot whose every joint has nq = nv the tracking error is q_des - q itself (no
    pin.difference call); on one with a continuous joint it is pin.difference. A constant K
    is folded into the reference map (K sigma comes out of the same product), a scheduled
    one is not."""
    from pinadapt.controller import InertiaScaledGain
    from pinadapt.controller.period import TorquePeriod

    called = []
    difference = pin.difference

    def counted(*args):
        called.append(1)
        return difference(*args)

    monkeypatch.setattr(pin, "difference", counted)
    for name, calls in (("ur5", 0), ("double_pendulum_continuous", 1)):
        robot = pinadapt.load_robot(name)
        nv = robot.nv
        period = TorquePeriod(robot, robot.dynamics_regressor, np.eye(nv), np.eye(nv), None, None)
        assert period.K_folded and period.A.shape == (6 * nv, 4 * nv)
        called.clear()
        q = robot.integrate(robot.q0, rng.uniform(-1, 1, nv))
        q_des = robot.integrate(q, 0.1 * np.ones(nv))
        theta = np.zeros(robot.n_parameters + 2 * nv)
        tau = period.torque(q, np.zeros(nv), q_des, np.zeros(nv), np.zeros(nv), theta)
        assert len(called) == calls
        np.testing.assert_allclose(tau, 0.1 * np.ones(nv), rtol=1e-12)  # K sigma = Lambda e
    robot = pinadapt.load_robot("ur5")
    scheduled = TorquePeriod(robot, robot.dynamics_regressor, np.eye(6), np.eye(6),
                             InertiaScaledGain(10.0), None)  # fmt: skip
    assert not scheduled.K_folded and scheduled.A.shape == (30, 24)


def test_the_python_step_normalises_only_a_robot_with_continuous_joints(monkeypatch):
    """A robot whose every joint has nq = nv has no (cos, sin) pair to scale: its step does
    not call Robot.normalized; one with a continuous joint normalises q and q_des."""
    called = []
    normalized = pinadapt.Robot.normalized

    def counted(self, q):
        called.append(1)
        return normalized(self, q)

    monkeypatch.setattr(pinadapt.Robot, "normalized", counted)
    for name, calls in (("ur5", 0), ("double_pendulum_continuous", 2)):
        robot = pinadapt.load_robot(name)
        ctrl = AdaptiveController(robot, "slotine-li", K=10.0, Lambda=3.0, compiled=False)
        called.clear()
        zero = np.zeros(robot.nv)
        ctrl.step(robot.q0, zero, robot.q0, zero, zero, 1e-3)
        assert len(called) == calls
