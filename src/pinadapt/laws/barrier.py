"""The Slotine-Li gradient law in the mirror geometry of a log-det barrier on each body's
pseudo-inertia: Slotine-Li's gains inside, physically consistent at every control period,
and free to move the directions no torque sees.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError, SimulationError
from ..validation import positive_scalar
from . import pseudo_inertia as pseudo
from .law import (
    AdaptationScaling,
    EstimationLaw,
    LawOption,
    ParameterLayout,
    checked_layout,
    register,
)
from .natural import START_FLOOR

#: Newton iterations of one period's exact mirror step, at most.
MAX_ITERATIONS = 100
#: The exact step is solved when the Newton decrement (dimensionless) is below this, or
#: when the Newton step is below rounding (1e-13 of the estimate).
TOLERANCE = 1e-8
#: The Hessian kept across periods serves while the estimate stays within this distance
#: of where it was computed, in the norm of the barrier's Hessian there (Dikin radii of
#: the barrier, dimensionless): there the barrier's Hessian, the part of the Hessian that
#: changes, is within a factor (1 - RADIUS)^-2 = 1.78 of the kept one either way.
RADIUS = 0.25


@register
class BarrierLaw(EstimationLaw):
    """Mirror descent with the potential psi = Slotine-Li's quadratic + a log-det barrier.

    With pi the 10 nb parameters of the bodies, J_b(pi) body b's pseudo-inertia
    (:mod:`~pinadapt.laws.pseudo_inertia`) and Gamma the own-unit Slotine-Li gain
    (gamma gamma_ref diag(w l^2), :class:`~pinadapt.laws.law.AdaptationScaling`):

        psi(pi) = pi' G pi / 2 - beta sum_b log det J_b(pi),   beta = epsilon / (gamma gamma_ref)

    and the law is d/dt grad psi(pi_hat) = u (u = Y' sigma): H(pi) d pi/dt = u with
    H = G + beta blockdiag_b P'(J_b^-1 x J_b^-1)P, the Hessian of psi. G is Gamma^-1 but
    in the directions N no torque sees (Y N = 0 at every state, ``scaling.unidentifiable``,
    e.g. what a link's mass is beside the mass of the link it is lumped with), where it is
    delta times smaller:

        G = Gamma^-1 - (1 - delta) Gamma^-1 N (N' Gamma^-1 N)^-1 N' Gamma^-1

    (delta = ``unidentifiable``). Since N' u = 0 for every u = Y' sigma, G^-1 u =
    Gamma u (in Gamma^-1/2-whitened coordinates G^-1 = 1 + (1/delta - 1) times the projector
    on Gamma^-1/2 N, which u's image Gamma^1/2 u is orthogonal to): without the barrier
    this is Slotine-Li's law. With it, the estimate moves along N, which changes no torque,
    to keep away from the edge of the consistent set J > 0: the tracking is Slotine-Li's
    wherever its base parameters have a consistent realisation well inside the set. Its
    gain H^-1 falls toward the edge, which the estimate therefore never reaches. With D the
    Bregman divergence of psi, d/dt D(pi*||pi_hat) = (pi_hat - pi*)' u, so V = sigma' M
    sigma / 2 + D has dV/dt = -sigma' K sigma: Slotine-Li's tracking argument, unchanged.
    Without N (a law reset without it), or with delta = 1, G = Gamma^-1 and the law splits
    into one per body.

    Discrete time (period dt, u held): the law is kept in its dual form, z = grad psi of
    the estimate, which the exact mirror step moves by z+ = z + dt u; the estimate is
    grad psi^-1(z). psi is of Legendre type (strictly convex, its gradient blows up at the
    edge of J > 0 and is onto), so this point is unique and lies in J > 0 for any dt and u.
    Each period takes one step toward it, x+ = x - H_0^-1 (grad psi(x) - z+), with H_0 the
    Hessian at an earlier estimate x_0 kept across periods (a chord step of Newton's
    method), and computes H_0 anew at x when the step would take the estimate beyond
    :data:`RADIUS` of x_0 in the norm of the barrier's Hessian B_0 at x_0 (H = G + B and G
    is constant; the barrier -sum_b (w_b / min w) log det J_b is self-concordant, so every
    such point is consistent and B is within (1 - RADIUS)^-2 of B_0 there, hence H - H_0
    within ((1 - RADIUS)^-2 - 1) H_0: each step leaves at most 0.78 of what it takes). What
    one step leaves of the distance to grad psi^-1(z+) stays in z, and the next step takes
    it with the next input: the estimate lags the exact law's (by under 0.3 of one
    period's motion in default runs, ``benchmarks/mirror_lag.py``), reaches it
    geometrically when the input stops, and never drifts from it, because z itself is
    exact. A step longer than :data:`RADIUS` (an input far beyond tracking) is solved
    exactly by damped Newton on the self-concordant phi(x) = (psi(x) - x'z+) / beta from
    x: the step x -= dx / (1 + lambda) (lambda the Newton decrement) stays inside the Dikin
    ellipsoid, hence in J > 0, at every iterate, until (lambda / (1 - lambda))^2, the bound
    on the next decrement after a full step, is below :data:`TOLERANCE`. The consistency
    guarantee does not rest on the radius or the tolerance: every iterate is checked
    consistent, and one that rounding pushed out is not taken. A step too long for
    :data:`MAX_ITERATIONS` (each damped iteration lowers phi by at least 1/4 - log(5/4) =
    0.027) stops at its last iterate, consistent, and the rest stays in z.

    Armature and friction (after the bodies) follow the projected gradient x+ = max(0, x +
    dt Gamma u): rotor inertia and friction stay >= 0. Entries of a regressor of its own
    (``other``) follow the plain gradient. A body whose initial J is singular or indefinite
    (a massless frame, a point mass, an inconsistent URDF) starts lifted to J > 0 as in the
    natural law (:data:`~pinadapt.laws.natural.START_FLOOR`).

    Args:
        gamma: positive scalar, times the designed gamma_ref (dimensionless), as Slotine-Li's.
        barrier: epsilon > 0, the barrier's weight against the quadratic (dimensionless).
            The default 1e-2 (gamma_ref matched to the design margin, :meth:`design_multiple`)
            met 1.2x Slotine-Li's error on 53 of the robot matrix's 61 arms, median ratio
            0.98, against 53 and 1.00 at 1e-3 (per body, it did better than 1e-4 or 1 on 7 of
            8 arms). As epsilon grows the law tends to the natural law (psi -> -beta log det
            J, whose mirror descent is the natural law's dJ/dt = J U J / beta).
        unidentifiable: delta in (0, 1], the quadratic's weight along the unidentifiable
            directions against Slotine-Li's (dimensionless); 1: none of them is free.

    """

    name = "barrier"
    summary = (
        "Slotine-Li gradient with a log-det barrier on each body's pseudo-inertia (mirror "
        "descent), free along the unidentifiable directions: physically consistent at every "
        "period; armature and friction >= 0"
    )
    options = (
        LawOption("gamma", 1.0, "1", "gain, times gamma_ref (own units), as Slotine-Li's"),
        LawOption("barrier", 1e-2, "1", "weight of the log-det barrier against the quadratic"),
        LawOption("unidentifiable", 1e-4, "1", "the quadratic's weight along what no torque sees"),
    )
    physically_consistent = True

    def __init__(self, gamma: float = 1.0, barrier: float = 1e-2, unidentifiable: float = 1e-4):
        self.gamma = positive_scalar(gamma, "barrier law gamma")
        self.barrier = positive_scalar(barrier, "barrier law weight")
        self.unidentifiable = positive_scalar(unidentifiable, "barrier law unidentifiable weight")
        if self.unidentifiable > 1.0:
            raise InputError(
                f"barrier law unidentifiable weight must be in (0, 1], got {unidentifiable!r}"
            )
        self._layout = ParameterLayout()
        self._gain = np.zeros(0)
        self._lower = np.zeros(0)
        self._beta = 1.0
        self._weights = np.zeros(0)
        self._inverse_gain = np.zeros((0, 0))
        self._dual = DualMirror(np.zeros(0), self._weights, self._inverse_gain)

    def needs_scaling(self) -> bool:
        """True: its estimate is per body, which the scaling's layout says."""
        return True

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Start from ``initial`` (n,); needs ``scaling.layout`` to know the bodies, and uses
        ``scaling.unidentifiable`` when given.
        """
        estimate, layout = checked_layout("barrier", initial, scaling)
        assert scaling is not None  # checked_layout refuses None
        with np.errstate(over="ignore"):
            self._gain = self.gamma * scaling.unit_gain(estimate.size)
        if not np.all(np.isfinite(self._gain)):
            raise InputError(
                f"barrier law gamma {self.gamma:g} in the parameters' own units leaves double "
                "precision in SI units: give a smaller gamma"
            )
        self._layout = layout
        self._beta = self.barrier / (self.gamma * scaling.reference)
        #: Each body's barrier weight (nb,): beta for every one.
        self._weights = np.full(layout.bodies, self._beta)
        start, stop = layout.other, layout.other + 10 * layout.bodies
        self._lower = np.full(estimate.size, -np.inf)
        self._lower[stop:] = 0.0
        estimate[stop:] = np.maximum(estimate[stop:], 0.0)
        _lift_inconsistent(_per_body(estimate[start:stop]), _per_body(scaling.scales[start:stop]))
        self._inverse_gain = _inverse_gain(
            self._gain[start:stop], _body_directions(scaling), self.unidentifiable
        )
        self._publish(estimate)
        self._start_dual()

    def __setstate__(self, state: dict) -> None:
        """Unpickle; a law pickled before it kept its dual point starts it from its
        estimate (z = grad psi of it, no Hessian kept).
        """
        self.__dict__.update(state)
        if "_dual" not in state:
            self._start_dual()

    def _start_dual(self) -> None:
        """z = grad psi of the bodies' estimate, no Hessian kept (after reset or a change of
        psi's weights or quadratic).
        """
        start, stop = self._layout.other, self._layout.other + 10 * self._layout.bodies
        self._dual = DualMirror(self._estimate[start:stop], self._weights, self._inverse_gain)

    def uses_unidentifiable(self) -> bool:
        """Whether it moves along them more freely (delta < 1)."""
        return self.unidentifiable < 1.0

    def update(self, u: np.ndarray, dt: float) -> None:
        """One mirror step for the bodies (:class:`DualMirror`), a projected gradient step
        for the rest.
        """
        start, stop = self._layout.other, self._layout.other + 10 * self._layout.bodies
        estimate = self._estimate + dt * self._gain * u
        np.maximum(estimate, self._lower, out=estimate)
        if stop > start:
            estimate[start:stop] = self._dual.step(
                self._estimate[start:stop], dt * u[start:stop], f"{self.name} law", start
            )
        self._publish(estimate)

    def small_signal_gain(self) -> np.ndarray:
        """d estimate = G u dt at the current state, (n, n): H(pi)^-1 for the bodies, Gamma
        elsewhere.
        """
        gain = np.diag(self._gain)
        start, stop = self._layout.other, self._layout.other + 10 * self._layout.bodies
        if stop > start:
            pi = _per_body(self._estimate[start:stop])
            gain[start:stop, start:stop] = mirror_gain(pi, self._weights, self._inverse_gain)
        return gain

    def design_multiple(self) -> float:
        """gamma: the gain is below Slotine-Li's where the barrier bends, so the scenario
        rescales gamma_ref until rho_K on the planned motion is gamma x the design margin,
        as for the natural law (the weight beta scales with it: epsilon is unchanged).
        """
        return self.gamma

    def describe(self) -> str:
        """``"barrier (gamma ..., barrier ..., unidentifiable ..., own units)"``."""
        return (
            f"{self.name} (gamma {self.gamma:g}, barrier {self.barrier:g}, unidentifiable "
            f"{self.unidentifiable:g}, own units)"
        )

    def can_share(self, other: EstimationLaw) -> bool:
        """Another barrier law with the same gamma and weights."""
        return (
            type(other) is BarrierLaw
            and other.gamma == self.gamma
            and other.barrier == self.barrier
            and other.unidentifiable == self.unidentifiable
        )


def _body_directions(scaling: AdaptationScaling) -> np.ndarray:
    """The unidentifiable directions that move only the bodies, as rows of the bodies'
    parameters (10 nb, k); (10 nb, 0) when the scaling gives none.
    """
    layout, basis = scaling.layout, scaling.unidentifiable
    assert layout is not None  # checked_layout refuses None
    if basis is None:
        return np.zeros((10 * layout.bodies, 0))
    if np.ndim(basis) != 2 or len(basis) != layout.size or not np.all(np.isfinite(basis)):
        raise InputError(
            f"the unidentifiable directions must be a finite ({layout.size}, k) array, got "
            f"shape {np.shape(basis)}"
        )
    bodies = slice(layout.other, layout.other + 10 * layout.bodies)
    part = scaling.part(bodies).unidentifiable
    assert part is not None
    return part


def _inverse_gain(gain: np.ndarray, directions: np.ndarray, delta: float) -> np.ndarray:
    """G = Gamma^-1 - (1 - delta) Gamma^-1 N (N' Gamma^-1 N)^-1 N' Gamma^-1 (m, m), from
    Gamma's diagonal ``gain`` (m,) and the directions N (m, k) (rank k or less).

    A row of N at rounding (below 1e-12 of its largest entry: a parameter no direction
    moves, whose row a null-space computation leaves at about 1e-16) is taken as zero, so
    that G is exactly diagonal there: the compiled mirror step eliminates those rows first.
    """
    root = 1.0 / np.sqrt(gain)
    whitened = np.eye(gain.size)
    size = np.abs(directions).max(axis=1, initial=0.0)
    moved = size > 1e-12 * size.max(initial=0.0)
    if moved.any():
        U, S, _ = np.linalg.svd(root[moved, None] * directions[moved], full_matrices=False)
        Q = U[:, S > 1e-10 * S.max()] if S.max() > 0 else U[:, :0]
        whitened[np.ix_(moved, moved)] -= (1.0 - delta) * (Q @ Q.T)
    return root[:, None] * whitened * root[None, :]


class DualMirror:
    """The bodies' mirror step across periods for psi(x) = x' G x / 2 - sum_b weights_b log
    det J_b(x) (the x are the bodies' parameters, (10 nb,)): the dual point z = grad psi of
    the exact law's estimate, and the Hessian kept from an earlier estimate (the
    :class:`BarrierLaw` docstring says how a period uses them).

    G is (10 nb, 10 nb), or (10 nb,) for a diagonal one (then the bodies decouple and each
    solve is nb solves of 10 x 10); weights (nb,) > 0. Decrements and distances are in psi
    / min(weights) and its barrier, which are self-concordant (each barrier term has a
    weight >= 1). State: ``z`` (10 nb,), ``reference`` x_0 (10 nb,) and
    ``squared_distance`` ||x - x_0||^2 in the norm of the barrier's Hessian at x_0, inf when
    no Hessian is kept (then the next period computes one).
    """

    _hessian: np.ndarray | None = None  # H(reference), set with the reference
    _barrier: np.ndarray = np.zeros((0, 10, 10))  # the barrier's blocks at the reference

    def __init__(self, x: np.ndarray, weights: np.ndarray, G: np.ndarray):
        self.weights, self.G = weights, G
        self.z = gradient(x, weights, G)
        self.reference = x.copy()
        self.squared_distance = math.inf

    def state(self) -> np.ndarray:
        """(z, reference, squared_distance) as one vector (20 nb + 1,), as the compiled
        period has it.
        """
        return np.concatenate((self.z, self.reference, [self.squared_distance]))

    def set_state(self, state: np.ndarray) -> None:
        """Put back a :meth:`state`: its Hessian is computed again at the reference."""
        m = self.z.size
        self.z, reference, squared = np.array(state[:m]), np.array(state[m : 2 * m]), state[2 * m]
        self._hessian = None
        if math.isfinite(squared):
            self._keep(reference)
        self.reference, self.squared_distance = reference, float(squared)

    def step(self, x: np.ndarray, drive: np.ndarray, law: str, first: int = 0) -> np.ndarray:
        """The estimate after a period of ``drive`` = dt u (10 nb,) from ``x`` (every J_b(x)
        > 0). Errors name ``law`` and the body, whose parameters start at ``first`` + 10 b.
        """
        if not np.all(np.isfinite(drive)):
            body = int(np.flatnonzero(~np.isfinite(_per_body(drive)).all(axis=1))[0])
            raise SimulationError(
                f"{law}: the step of body {body} (parameters {first + 10 * body}..) "
                "is not finite: the input u = Y' sigma left double precision"
            )
        target = self.z + drive
        if math.isinf(self.squared_distance):
            self._keep(x)
        fresh = self.squared_distance == 0.0
        residual = gradient(x, self.weights, self.G) - target
        step, pushed, length = self._chord(residual, law)
        if math.sqrt(self.squared_distance) + length > RADIUS and not fresh:
            self._keep(x)
            step, pushed, length = self._chord(residual, law)
        following = x - step
        inside = math.sqrt(self.squared_distance) + length <= RADIUS
        if inside and _positive_definite(_pseudo_inertia(_per_body(following))).all():
            moved = x - self.reference
            floor = float(self.weights.min())
            squared = self.squared_distance - 2.0 * float(moved @ pushed) / floor + length**2
            self.z, self.squared_distance = target, max(squared, 0.0)
            return following
        self.squared_distance = math.inf  # the exact step computes its own Hessians
        following = mirror_step(x, target, self.weights, self.G, law)
        self.z = target
        return following

    def _keep(self, x: np.ndarray) -> None:
        """Keep the Hessian at x, and the barrier's."""
        A = _inverse_terms(x)
        self._hessian = psi_hessian(A, self.weights, self.G)
        self._barrier = _barrier_hessians(A, self.weights)
        self.reference, self.squared_distance = x.copy(), 0.0

    def _chord(self, residual: np.ndarray, law: str) -> tuple[np.ndarray, np.ndarray, float]:
        """s = H_0^-1 residual, B_0 s and the length of s in B_0's norm (B_0: the barrier's
        Hessian at the reference).
        """
        assert self._hessian is not None
        floor = float(self.weights.min())
        step, _ = _newton_step(self._hessian, residual, floor, law)
        pushed = (self._barrier @ _per_body(step)[:, :, None]).ravel()
        return step, pushed, math.sqrt(max(float(step @ pushed), 0.0) / floor)


def _per_body(v: np.ndarray) -> np.ndarray:
    """The bodies' parameters (10 nb,) as rows (nb, 10), a view."""
    return v.reshape(v.size // 10, 10)


def gradient(x: np.ndarray, weights: np.ndarray, G: np.ndarray) -> np.ndarray:
    """grad psi(x) (10 nb,) for :class:`DualMirror`'s psi."""
    return _gradient(_inverse_terms(x), x, weights, G)


def _gradient(A: np.ndarray, x: np.ndarray, weights: np.ndarray, G: np.ndarray) -> np.ndarray:
    """grad psi(x) from A = J^-1 dJ/dpi_k (nb, 10, 4, 4) at x."""
    quadratic = G * x if G.ndim == 1 else G @ x
    return quadratic - (weights[:, None] * np.trace(A, axis1=2, axis2=3)).ravel()


def _inverse_terms(x: np.ndarray) -> np.ndarray:
    """J_b^-1 dJ/dpi_k (nb, 10, 4, 4) at the bodies x (10 nb,)."""
    return np.linalg.inv(_pseudo_inertia(_per_body(x)))[:, None] @ pseudo.BASIS[None]


def _newton_step(
    hessian: np.ndarray, residual: np.ndarray, floor: float, law: str
) -> tuple[np.ndarray, float]:
    """hessian^-1 residual (10 nb,) and its length sqrt(residual' hessian^-1 residual /
    floor), for a whole Hessian (10 nb, 10 nb) or the bodies' blocks (nb, 10, 10).
    """
    if hessian.ndim == 3:
        step = np.linalg.solve(hessian, _per_body(residual)[:, :, None]).ravel()
    else:
        step = np.linalg.solve(hessian, residual)
    with np.errstate(over="ignore", invalid="ignore"):  # checked next
        products = step * residual
        length = math.sqrt(max(float(products.sum()), 0.0) / floor)
    if not math.isfinite(length):
        finite = np.isfinite(_per_body(products)).all(axis=1)
        body = int(np.flatnonzero(~finite)[0]) if not finite.all() else 0
        raise SimulationError(
            f"{law}: the step of body {body} is not finite: the input "
            "u = Y' sigma left double precision"
        )
    return step, length


def mirror_step(
    pi: np.ndarray, target: np.ndarray, weights: np.ndarray, G: np.ndarray, law: str
) -> np.ndarray:
    """The x (10 nb,) with grad psi(x) = target for :class:`DualMirror`'s psi, by damped
    Newton from pi (every J_b(pi) > 0): every damped iterate stays in J > 0. Errors name
    ``law`` and the body.
    """
    floor = float(weights.min())
    x, J = pi.copy(), _pseudo_inertia(_per_body(pi))
    for _ in range(MAX_ITERATIONS):
        A = np.linalg.inv(J)[:, None] @ pseudo.BASIS[None]  # (nb, 10, 4, 4): J^-1 dJ/dpi_k
        residual = _gradient(A, x, weights, G) - target
        H = psi_hessian(A, weights, G)
        step, decrement = _newton_step(H, residual, floor, law)
        damped = decrement > 0.25
        following = x - step / (1.0 + decrement if damped else 1.0)
        # Every damped iterate is consistent in exact arithmetic; one that rounding
        # pushed out is not taken (the bodies keep their last consistent iterate).
        J_following = _pseudo_inertia(_per_body(following))
        if not _positive_definite(J_following).all():
            break
        x, J = following, J_following
        # after a full step the decrement is at most (lambda / (1 - lambda))^2
        # (self-concordance): no further iteration is needed once that is below TOLERANCE
        solved = not damped and (decrement / (1.0 - decrement)) ** 2 < TOLERANCE
        if solved or np.abs(step).max() <= 1e-13 * np.abs(x).max():
            break
    return x


def mirror_gain(pi: np.ndarray, weights: np.ndarray, G: np.ndarray) -> np.ndarray:
    """H(pi)^-1 (10 nb, 10 nb), the gain of the mirror step of :class:`DualMirror`'s psi."""
    A = _inverse_terms(pi)
    if G.ndim == 2:
        return np.linalg.inv(_hessian(A, weights, G))
    nb = len(weights)
    gain = np.zeros((nb, 10, nb, 10))
    gain[np.arange(nb), :, np.arange(nb), :] = np.linalg.inv(_body_hessians(A, weights, G))
    return gain.reshape(10 * nb, 10 * nb)


def _lift_inconsistent(bodies: np.ndarray, body_scales: np.ndarray) -> None:
    """Lift in place each body (nb, 10) whose J is singular or indefinite (a massless
    frame, a point mass, an inconsistent URDF) to J > 0, as the natural law starts
    (:data:`~pinadapt.laws.natural.START_FLOOR`), from its own-unit scales (nb, 10).
    """
    J = pseudo.pseudo_inertia(bodies)
    lifted = pseudo.lifted(J, body_scales[:, 0], body_scales[:, 4] / body_scales[:, 0], START_FLOOR)
    moved = np.any(lifted != J, axis=(1, 2))
    bodies[moved] = pseudo.parameters(lifted[moved])


def psi_hessian(A: np.ndarray, weights: np.ndarray, G: np.ndarray) -> np.ndarray:
    """H = G + the barrier's blocks from A = J^-1 dJ/dpi_k (nb, 10, 4, 4): (10 nb, 10 nb), or
    per body (nb, 10, 10) for a diagonal G (10 nb,).
    """
    return _body_hessians(A, weights, G) if G.ndim == 1 else _hessian(A, weights, G)


def _barrier_hessians(A: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """weights_b P'(J_b^-1 x J_b^-1)P (nb, 10, 10), from A = J^-1 dJ/dpi_k (nb, 10, 4, 4)."""
    return weights[:, None, None] * np.einsum("bkij,blji->bkl", A, A)


def _body_hessians(A: np.ndarray, weights: np.ndarray, G: np.ndarray) -> np.ndarray:
    """Each body's block of the Hessian (nb, 10, 10) for a diagonal quadratic G (10 nb,)."""
    blocks = _barrier_hessians(A, weights)
    blocks[:, np.arange(10), np.arange(10)] += _per_body(G)
    return blocks


def _hessian(A: np.ndarray, weights: np.ndarray, G: np.ndarray) -> np.ndarray:
    """H = G + blockdiag_b weights_b P'(J_b^-1 x J_b^-1)P, (10 nb, 10 nb), from A = J^-1
    dJ/dpi_k (nb, 10, 4, 4) and the quadratic's matrix G (10 nb, 10 nb): the Hessian of psi.
    """
    nb = A.shape[0]
    hessian = G.copy()
    blocks = hessian.reshape(nb, 10, nb, 10)  # a view
    own = np.arange(nb)
    blocks[own, :, own, :] += _barrier_hessians(A, weights)
    return hessian


def _pseudo_inertia(pi: np.ndarray) -> np.ndarray:
    """J(pi) (nb, 4, 4) of pi (nb, 10): J is linear, J(pi) = sum_k pi_k dJ/dpi_k."""
    return np.tensordot(pi, pseudo.BASIS, axes=(1, 0))


def _positive_definite(J: np.ndarray) -> np.ndarray:
    """Whether each J (nb, 4, 4) is positive definite beyond rounding (its smallest
    eigenvalue above 1e-12 times its largest), (nb,) bool.
    """
    eigenvalues = np.linalg.eigvalsh(J)
    return eigenvalues[:, 0] > 1e-12 * eigenvalues[:, -1]
