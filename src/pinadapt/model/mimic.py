"""Mimic joints: a URDF ``<mimic>`` joint moves with the joint it follows.

A follower f of a leader l moves as q_f = a q_l + b (``multiplier`` a, ``offset`` b). With
q the coordinates of the joints that move on their own and q_free those of every joint,

    q_free = Q q + c,    dq_free = G dq,    ddq_free = G ddq,

G (nv_free, nv) has one nonzero per row (1 for a joint that moves on its own, a for a
follower) and Q, c are its configuration counterparts (a and b in a follower's row). The map
is linear with a constant G, so the virtual work and the Lagrangian reduce exactly:

    M(q) = G' M_free(q_free) G,    C(q, dq) w = G' C_free(q_free, G dq) G w,
    g(q) = G' g_free(q_free),      Y(q, dq, dq_r, ddq_r) = G' Y_free(q_free, G dq, G dq_r, G ddq_r),

and a follower's viscous friction d_f, Coulomb friction F_f and armature I_f act on its
coordinate as a^2 d_f, abs(a) F_f and a^2 I_f. Pinocchio's mimic joints
(``pinocchio.transformJointIntoMimic``) give the kinematics, the mass matrix and the
recursive Newton-Euler terms of the coupled model, but its ABA and joint-torque regressor
refuse mimic joints, its Coriolis matrix of a mimic model is not the Christoffel form
(Mdot - 2C is not skew), and its CRBA is right only on a fresh ``Data`` (measured, Pinocchio
4.1.0). pinadapt therefore takes from the coupled model only its kinematics, and computes
the dynamics by the forms above on the model without mimic joints:
:meth:`MimicMap.mass_matrix`, :meth:`MimicMap.bias`, :meth:`MimicMap.acceleration` and the
regressor (:class:`~pinadapt.model.regressor.SlotineLiRegressor`).

Pinocchio needs a follower to come after its leader in the model's joint order: a group of
joints that move together is coordinated by its first joint in that order (the leader
itself, for every URDF of example-robot-data), the others expressed through it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InputError


@dataclass(frozen=True)
class Coupling:
    """One mimic joint: q_follower = multiplier * q_leader + offset [rad or m]."""

    follower: str
    leader: str
    multiplier: float = 1.0
    offset: float = 0.0


class MimicMap:
    """The coupled model of ``free`` (a model whose every joint moves on its own) and the
    maps between their coordinates.

    Args:
        free: the Pinocchio model without mimic joints.
        couplings: each follower's leader, itself no follower (chains are resolved by the
            URDF reader), both 1-DOF revolute or prismatic joints of ``free``.

    Attributes:
        free: the model without mimic joints.
        model: the coupled model (Pinocchio mimic joints); its armature, damping, friction
            and velocity and position limits carry the followers' (see the module).
        couplings: the couplings as the coupled model holds them (leader first in joint
            order).
        Q, c, G: q_free = Q q + c (nq_free, nq), (nq_free,); dq_free = G dq (nv_free, nv).
        notes: what was assumed, one sentence each (for a warning).

    """

    def __init__(self, free: pin.Model, couplings: Sequence[Coupling]):
        _check(free, couplings)
        self.free = free
        self.notes: list[str] = []
        self.couplings = self._ordered(free, couplings)
        model = free
        for coupling in self.couplings:
            model = pin.transformJointIntoMimic(
                model,
                model.getJointId(coupling.leader),
                model.getJointId(coupling.follower),
                coupling.multiplier,
                coupling.offset,
            )
        self.model = model
        # the entries of q_free and dq_free of the joints that move on their own, in order
        own = [j for j in range(1, model.njoints) if model.nvs[j] > 0]
        self.own_q = np.array([free.idx_qs[j] + k for j in own for k in range(free.nqs[j])])
        self.own_v = np.array([free.idx_vs[j] + k for j in own for k in range(free.nvs[j])])
        self.Q = np.zeros((free.nq, model.nq))
        self.Q[self.own_q, np.arange(model.nq)] = 1.0
        self.c = np.zeros(free.nq)
        self.G = np.zeros((free.nv, model.nv))
        self.G[self.own_v, np.arange(model.nv)] = 1.0
        for coupling in self.couplings:
            f, lead = free.getJointId(coupling.follower), model.getJointId(coupling.leader)
            self.Q[free.idx_qs[f], model.idx_qs[lead]] = coupling.multiplier
            self.c[free.idx_qs[f]] = coupling.offset
            self.G[free.idx_vs[f], model.idx_vs[lead]] = coupling.multiplier
        self._carry_joint_values()
        self._data = free.createData()

    def configuration(self, q: np.ndarray) -> np.ndarray:
        """q_free = Q q + c (nq_free,) for a configuration q (nq,) of the coupled model."""
        return self.Q @ q + self.c

    def velocity(self, v: np.ndarray) -> np.ndarray:
        """G v (nv_free,) for a velocity or acceleration v (nv,) of the coupled model."""
        return self.G @ v

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) = G' M_free(Q q + c) G, full symmetric (nv, nv), armature included."""
        M = pin.crba(self.free, self._data, self.configuration(q))
        M = np.triu(M) + np.triu(M, 1).T
        return self.G.T @ M @ self.G

    def bias(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, v) v + g(q) = G' h_free(Q q + c, G v) (nv,)."""
        h = pin.nonLinearEffects(self.free, self._data, self.configuration(q), self.G @ v)
        return self.G.T @ h

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """M(q)^-1 (tau - C(q, v) v - g(q)) (nv,), by a Cholesky solve; NaN where M(q) is not
        positive definite (as ABA gives non-finite numbers there; the plant names them).
        """
        try:
            lower = np.linalg.cholesky(self.mass_matrix(q))  # M = L L'
        except np.linalg.LinAlgError:
            return np.full(self.model.nv, np.nan)
        return np.linalg.solve(lower.T, np.linalg.solve(lower, tau - self.bias(q, v)))

    def reduced(self, q_free: np.ndarray) -> np.ndarray:
        """The coupled model's coordinates (nq,) of q_free (nq_free,): the entries of the
        joints that move on their own (a follower's entry is not read).
        """
        return q_free[self.own_q]

    def _ordered(self, free: pin.Model, couplings: Sequence[Coupling]) -> list[Coupling]:
        """The couplings with each group's first joint in model order as its leader."""
        groups: dict[str, list[Coupling]] = {}
        for coupling in couplings:
            groups.setdefault(coupling.leader, []).append(coupling)
        ordered = []
        for leader, members in groups.items():
            # the joints of the group as (joint, a, b): q_joint = a q_leader + b
            joints = [(leader, 1.0, 0.0)] + [(c.follower, c.multiplier, c.offset) for c in members]
            movable = [j for j in joints if j[1] != 0.0]
            first = min(movable, key=lambda j: free.getJointId(j[0]))
            for name, a, b in joints:
                if name == first[0]:
                    continue
                if free.getJointId(name) < free.getJointId(first[0]):
                    self.notes.append(
                        f"<mimic> of joint {name!r} ignored: it holds joint {name!r} at "
                        f"{b:g} (multiplier 0) and comes before its group's joint {first[0]!r}"
                        " in the model; it is an independent joint"
                    )
                    continue
                # q_name = a q_leader + b and q_first = a1 q_leader + b1
                a1, b1 = first[1], first[2]
                ordered.append(Coupling(name, first[0], a / a1, b - a * b1 / a1))
            if first[0] != leader:
                self.notes.append(
                    f"the joints that follow {leader!r} by <mimic> are coordinated by "
                    f"{first[0]!r}, the first of them in the model's joint order"
                )
        return ordered

    def _carry_joint_values(self) -> None:
        """A follower's armature, damping, friction and limits, carried to its coordinate."""
        model, free, G = self.model, self.free, self.G
        model.armature = np.square(G).T @ np.asarray(free.armature)
        model.damping = np.square(G).T @ np.asarray(free.damping)
        model.friction = np.abs(G).T @ np.asarray(free.friction)
        velocity = np.asarray(free.velocityLimit)
        limits = velocity[self.own_v]
        model.effortLimit = np.asarray(free.effortLimit)[self.own_v]
        lower = np.asarray(free.lowerPositionLimit)[self.own_q]
        upper = np.asarray(free.upperPositionLimit)[self.own_q]
        for coupling in self.couplings:
            f, lead = free.getJointId(coupling.follower), model.getJointId(coupling.leader)
            a, b = coupling.multiplier, coupling.offset
            v, iq = model.idx_vs[lead], model.idx_qs[lead]
            if velocity[free.idx_vs[f]] > 0 and a != 0:
                own = limits[v] if limits[v] > 0 else np.inf
                limits[v] = min(own, velocity[free.idx_vs[f]] / abs(a))
            low = free.lowerPositionLimit[free.idx_qs[f]]
            high = free.upperPositionLimit[free.idx_qs[f]]
            if a == 0 or not (np.isfinite(low) and np.isfinite(high) and high > low):
                continue
            ends = sorted(((low - b) / a, (high - b) / a))
            new_low, new_high = max(lower[iq], ends[0]), min(upper[iq], ends[1])
            if new_high > new_low:
                lower[iq], upper[iq] = new_low, new_high
            else:
                self.notes.append(
                    f"the position range of joint {coupling.follower!r} leaves none of the "
                    f"range of {coupling.leader!r}, which it follows: the range of "
                    f"{coupling.leader!r} is kept"
                )
        model.velocityLimit = limits
        model.lowerPositionLimit, model.upperPositionLimit = lower, upper


def _check(free: pin.Model, couplings: Sequence[Coupling]) -> None:
    """Raise InputError unless each coupling joins two 1-DOF joints of ``free`` (one
    coordinate each), with a finite multiplier and offset, and no follower is coupled twice
    or leads another.
    """
    followers = [c.follower for c in couplings]
    for coupling in couplings:
        for role, name in (("follower", coupling.follower), ("leader", coupling.leader)):
            j = free.getJointId(name) if free.existJointName(name) else 0
            if j == 0 or free.nqs[j] != 1 or free.nvs[j] != 1:
                raise InputError(
                    f"mimic {role} {name!r} is not a joint of one coordinate in the model"
                )
        if not (math.isfinite(coupling.multiplier) and math.isfinite(coupling.offset)):
            raise InputError(f"mimic joint {coupling.follower!r}: {coupling} is not finite")
        if followers.count(coupling.follower) > 1 or coupling.leader in followers:
            raise InputError(
                f"mimic joint {coupling.follower!r} is coupled twice or its leader "
                f"{coupling.leader!r} follows another joint: give each follower once, with "
                "the leader that follows none"
            )


def has_mimic(model: pin.Model) -> bool:
    """Whether ``model`` has mimic joints."""
    return len(model.mimicking_joints) > 0
