"""The Slotine-Li regressor from Pinocchio, and the interface every regressor meets.

The Slotine-Li (passivity) regressor Y(q, dq, dq_r, ddq_r) satisfies

    Y @ pi == M(q) ddq_r + C(q, dq) dq_r + g(q)

with C the Christoffel-form Coriolis matrix (Mdot - 2C skew). Pinocchio's
``computeJointTorqueRegressor(q, v, a)`` gives Yt with Yt pi = M a + B(v, v) + g, where
B(v, w) = C(q, v) w is a symmetric bilinear form in (v, w) (Christoffel symbols). Polarisation
of B gives the Slotine-Li term from two calls (the guide's Theory page, "The regressor",
has the three-call form Yt(q, 0, ddq_r) + (Yt(q, dq + dq_r, 0) - Yt(q, dq - dq_r, 0)) / 4).
With u = (dq + dq_r) / 2 and w = (dq - dq_r) / 2,

    B(u, u) - B(w, w) = (B(dq, dq) + 2 B(dq, dq_r) + B(dq_r, dq_r)) / 4
                        - (B(dq, dq) - 2 B(dq, dq_r) + B(dq_r, dq_r)) / 4 = B(dq, dq_r),

so, with Yt0 the regressor of the same model without gravity (Yt0(q, w, 0) pi = B(w, w)),

    Y = Yt(q, u, ddq_r) - Yt0(q, w, 0):

M a + g comes from the first call alone, B(dq, dq_r) from the difference (the form
2 Yt(q, (dq + dq_r) / (2 sqrt 2), ddq_r) - Yt(q, w, ddq_r) needs one more array operation
and forms M a + g as a difference; the compiled period, for which that costs nothing,
keeps it). It rounds differently from the three-call form: the two agree to within
1.1e-15 of ``max |Y|`` (the other two-call form: 1.9e-15; measured over 200 states on each
of the six robots of ``tests/test_regressor.py``); ``calls=3`` keeps the three-call form.

``computeJointTorqueRegressor`` leaves out the rotor inertia (``model.armature``) that the
mass matrix includes; it enters as nv extra parameters with regressor columns diag(ddq_r).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from ..errors import InputError
from .mimic import MimicMap, has_mimic

#: Least mass scale of a body, relative to the mean body mass (massless frames).
MASS_FLOOR = 1e-3
#: Least radius of gyration [m] of a body's parameter scales (point masses at the origin).
RADIUS_FLOOR = 0.01

#: The 10 standard inertial parameters of one body, in Pinocchio's order.
INERTIAL_FIELDS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def dof_names(model: pin.Model) -> list[str]:
    """One name per velocity coordinate: the joint's name (every supported joint has 1 DOF)."""
    return [model.names[j] for j in range(1, model.njoints) for _ in range(model.joints[j].nv)]


@runtime_checkable
class Regressor(Protocol):
    """A linear parametrisation of the rigid-body dynamics: Y(q, dq, dq_r, ddq_r) @ theta ==
    M(q) ddq_r + C(q, dq) dq_r + g(q) for the model's parameters theta.

    :class:`SlotineLiRegressor` (Pinocchio, 10 per body) and the paper's 6-parameter
    :class:`~pinadapt.studies.paper.arm.TwoLinkPaperRegressor` implement it.

    Attributes:
        nv: degrees of freedom (rows of Y).
        n_parameters: columns of Y.

    """

    nv: int
    n_parameters: int

    def parameters(self) -> np.ndarray:
        """Nominal parameters (n_parameters,)."""
        ...

    def parameter_names(self) -> list[str]:
        """One name per parameter."""
        ...

    def parameter_scales(self) -> np.ndarray:
        """The magnitude of each parameter in its own unit (n_parameters,), all > 0."""
        ...

    def parameter_extents(self) -> np.ndarray:
        """How far each parameter may plausibly move (n_parameters,), all > 0."""
        ...

    def __call__(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        dq_r: np.ndarray,
        ddq_r: np.ndarray,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """Y (nv, n_parameters), written into ``out`` when given."""
        ...


class SlotineLiRegressor:
    """Y(q, dq, dq_r, ddq_r) for one Pinocchio model, with its own work data.

    Args:
        model: the Pinocchio model. Calls read only its kinematics, so Y stays valid for any
            parameter vector; :meth:`parameters` reads its inertias and armature. The rotor
            inertia columns are there when ``model.armature`` has a nonzero entry.
        calls: 2 (default) or 3 calls of ``computeJointTorqueRegressor`` (see the module).
        mimic: for a model with mimic joints, its :class:`~pinadapt.model.mimic.MimicMap`:
            each call is then G' Yt(Q q + c, G v, G a) on the model without them.

    """

    def __init__(self, model: pin.Model, calls: int = 2, mimic: MimicMap | None = None):
        if calls not in (2, 3):
            raise InputError(f"calls must be 2 or 3, got {calls!r}")
        if mimic is None and has_mimic(model):
            raise InputError(
                "the model has mimic joints, which Pinocchio's regressor refuses: give its "
                "MimicMap (a Robot's dynamics_regressor has it)"
            )
        self.calls = calls
        self.model = model
        self.mimic = mimic
        kinematics = model if mimic is None else mimic.free
        self.data = kinematics.createData()
        # The same kinematics without gravity, for the second call of the two-call form.
        self.coriolis_model = kinematics.copy()
        self.coriolis_model.gravity = pin.Motion.Zero()
        self.coriolis_data = self.coriolis_model.createData()
        self._kinematics = kinematics
        self.nv = model.nv
        self.n_inertial = 10 * (model.njoints - 1)
        self.with_armature = bool(np.any(np.asarray(model.armature) != 0))
        self.n_parameters = self.n_inertial + (self.nv if self.with_armature else 0)
        self._zero = np.zeros(self.nv)
        self._diagonal = np.arange(self.nv)
        self._v_plus, self._v_minus = np.empty((2, self.nv))

    def parameters(self) -> np.ndarray:
        """The model's parameters, shape (n_parameters,): 10 per body in Pinocchio's
        ``Inertia.toDynamicParameters()`` order [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy,
        I_xz, I_yz, I_zz] (kg, kg m, kg m^2; inertia about the joint frame origin), then the
        armature (nv,) [kg m^2] when the model has any.
        """
        bodies = [
            self.model.inertias[j].toDynamicParameters() for j in range(1, self.model.njoints)
        ]
        if self.with_armature:
            bodies.append(np.asarray(self.model.armature, dtype=float))
        return np.concatenate(bodies)

    def parameter_names(self) -> list[str]:
        """One name per parameter, ``"<joint>.<field>"``, in the order of :meth:`parameters`."""
        joints = list(self.model.names)[1:]
        names = [f"{joint}.{field}" for joint in joints for field in INERTIAL_FIELDS]
        if self.with_armature:
            names += [f"{joint}.armature" for joint in dof_names(self.model)]
        return names

    def parameter_scales(self) -> np.ndarray:
        """The magnitude l of each parameter in its own body, (n_parameters,), all > 0.

        For a body of mass m, inertia I_c about its centre of mass and centre of mass c in
        its joint frame, with ``r^2 = (tr(I_c) + m |c|^2) / (2 m) = tr(I_c) / (2 m) + |c|^2 / 2``
        (a radius of gyration about the joint that counts half the parallel-axis shift; the
        full shift, ``tr(I_o) / (2 m)``, would give ``r^2 = tr(I_c) / (2 m) + |c|^2``):
        l = m [kg] for the mass, m r [kg m] for the first moments, m r^2 [kg m^2] for the
        second moments. These are the units in which the adaptation gains are set
        (:class:`~pinadapt.laws.law.AdaptationScaling`): a gain of 1 in them means the same
        on a 50 g wrist link as on a 20 kg shoulder. Floors keep massless frames and point
        masses at the origin adaptable: m >= 1e-3 times the mean body mass, r >= 1 cm.
        Armature: its own value (the smallest nonzero one where a joint has none).
        """
        bodies = [self.model.inertias[j] for j in range(1, self.model.njoints)]
        masses = np.array([body.mass for body in bodies])
        mass = np.maximum(masses, MASS_FLOOR * max(masses.mean(), np.finfo(float).tiny))
        traces = np.array(
            [np.trace(body.inertia) + body.mass * body.lever @ body.lever for body in bodies]
        )
        radius = np.maximum(np.sqrt(np.divide(traces, 2 * mass)), RADIUS_FLOOR)
        per_body = np.column_stack(
            (mass, *(3 * [mass * radius]), *(6 * [mass * radius**2]))
        ).reshape(-1)
        if not self.with_armature:
            return per_body
        armature = np.asarray(self.model.armature, dtype=float)
        floor = armature[armature > 0].min()
        return np.concatenate((per_body, np.where(armature > 0, armature, floor)))

    def parameter_extents(self) -> np.ndarray:
        """The robot's total of each kind of parameter, (n_parameters,): the sum over bodies
        of the :meth:`parameter_scales` of the same field (mass, first moment, second
        moment), and of the armature. How far an estimate may plausibly move: a payload,
        up to the robot's own mass, can join any link.
        """
        scales = self.parameter_scales()
        bodies = scales[: self.n_inertial].reshape(-1, 10)
        totals = np.broadcast_to(bodies.sum(axis=0), bodies.shape).reshape(-1)
        if not self.with_armature:
            return totals
        armature = scales[self.n_inertial :]
        return np.concatenate((totals, np.full(armature.size, armature.sum())))

    def __call__(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        dq_r: np.ndarray,
        ddq_r: np.ndarray,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """Y of shape (nv, n_parameters); ``out`` (same shape) is filled when given.

        Args:
            q: configuration (nq,); dq: measured velocity (nv,);
            dq_r: reference velocity (nv,); ddq_r: reference acceleration (nv,).

        """
        Y = np.empty((self.nv, self.n_parameters)) if out is None else out
        if self.calls == 2:
            u = np.add(dq, dq_r, out=self._v_plus)
            u *= 0.5
            w = np.subtract(dq, dq_r, out=self._v_minus)
            w *= 0.5
            return self.from_velocities(q, u, w, ddq_r, Y)
        inertial = self._inertial(Y)
        plus = np.add(dq, dq_r, out=self._v_plus)
        minus = np.subtract(dq, dq_r, out=self._v_minus)
        inertia = self.joint_torque_regressor(q, self._zero, ddq_r)
        coriolis = self.joint_torque_regressor(q, plus, self._zero)
        coriolis -= self.joint_torque_regressor(q, minus, self._zero)
        coriolis *= 0.25
        np.add(inertia, coriolis, out=inertial)
        self._armature(Y, ddq_r)
        return Y

    def from_velocities(
        self, q: np.ndarray, u: np.ndarray, w: np.ndarray, ddq_r: np.ndarray, out: np.ndarray
    ) -> np.ndarray:
        """The two-call form from its velocities, Y = Yt(q, u, ddq_r) - Yt0(q, w, 0),
        written into ``out`` (nv, n_parameters) and returned.

        Args:
            q: configuration (nq,); ddq_r: reference acceleration (nv,);
            u: (dq + dq_r) / 2 (nv,); w: (dq - dq_r) / 2 (nv,), for callers that form them
                with their other signals (the controller, in one product).

        """
        if self.mimic is None:
            first = pin.computeJointTorqueRegressor(self.model, self.data, q, u, ddq_r)
            second = pin.computeJointTorqueRegressor(
                self.coriolis_model, self.coriolis_data, q, w, self._zero
            )
            np.subtract(first, second, first)
        else:
            first = self.joint_torque_regressor(q, u, ddq_r)
            first -= self.joint_torque_regressor(q, w, self._zero, gravity=False)
        # out is often a block of a wider array: a copy writes it faster than a ufunc does.
        if not self.with_armature:
            np.copyto(out, first)
            return out
        np.copyto(self._inertial(out), first)
        self._armature(out, ddq_r)
        return out

    def joint_torque_regressor(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, gravity: bool = True
    ) -> np.ndarray:
        """Pinocchio's Yt(q, v, a) (nv, 10 nbodies): Yt pi = M a + C(q, v) v [+ g(q)], of
        the model without gravity when not ``gravity``; G' Yt_free(Q q + c, G v, G a) for a
        model with mimic joints (Pinocchio's regressor refuses them).
        """
        model, data = (
            (self._kinematics, self.data) if gravity else (self.coriolis_model, self.coriolis_data)
        )
        if self.mimic is None:
            return pin.computeJointTorqueRegressor(model, data, q, v, a)
        mimic = self.mimic
        free = pin.computeJointTorqueRegressor(
            model, data, mimic.configuration(q), mimic.velocity(v), mimic.velocity(a)
        )
        return mimic.G.T @ free

    def _inertial(self, Y: np.ndarray) -> np.ndarray:
        """The columns of Y of the 10 parameters per body."""
        return Y[:, : self.n_inertial] if self.with_armature else Y

    def _armature(self, Y: np.ndarray, ddq_r: np.ndarray) -> None:
        """The rotor inertia columns of Y, diag(ddq_r), when the model has armature."""
        if self.with_armature:
            armature = Y[:, self.n_inertial :]
            armature[:] = 0.0
            armature[self._diagonal, self._diagonal] = ddq_r
