"""The Slotine-Li gradient law in the mirror geometry of a log-det barrier on each body's
pseudo-inertia: Slotine-Li's gains inside, physically consistent at every control period.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, SimulationError
from ..validation import positive_scalar
from . import pseudo_inertia as pseudo
from .law import AdaptationScaling, EstimationLaw, LawOption, ParameterLayout, register
from .natural import START_FLOOR

#: dJ / d pi_k, the pseudo-inertia of each unit parameter vector, (10, 4, 4).
_BASIS = pseudo.pseudo_inertia(np.eye(10))
#: Newton iterations of one period's mirror step, at most.
MAX_ITERATIONS = 50
#: The step is solved when the Newton decrement (dimensionless) is below this.
TOLERANCE = 1e-10


@register
class BarrierLaw(EstimationLaw):
    """Mirror descent with the potential psi = Slotine-Li's quadratic + a log-det barrier.

    Per body, with pi_b its 10 parameters, J(pi_b) its pseudo-inertia
    (:mod:`~pinadapt.laws.pseudo_inertia`) and Gamma_b its block of the own-unit Slotine-Li
    gain (gamma gamma_ref diag(w l^2), :class:`~pinadapt.laws.law.AdaptationScaling`):

        psi_b(pi) = pi' Gamma_b^-1 pi / 2 - beta log det J(pi),   beta = epsilon / (gamma gamma_ref)

    and the law is d/dt grad psi_b(pi_hat_b) = u_b (u = Y' sigma): H(pi) d pi/dt = u with
    H = Gamma^-1 + beta P'(J^-1 x J^-1)P, the Hessian of psi. Its gain H^-1 is below
    Gamma: Slotine-Li's gain where the barrier is flat (beta's term is epsilon times
    Gamma^-1 for a well-conditioned body in own units), falling to zero toward the edge of
    the consistent set J > 0, which the estimate therefore never reaches. With D the
    Bregman divergence of psi, d/dt D(pi*||pi_hat) = (pi_hat - pi*)' u, so V =
    sigma' M sigma / 2 + sum_b D_b has dV/dt = -sigma' K sigma: Slotine-Li's tracking
    argument, unchanged. As epsilon -> 0 the law is Slotine-Li's inside the set.

    Discrete time (period dt, u held): the exact mirror step grad psi(pi+) = grad psi(pi)
    + dt u. psi is of Legendre type (strictly convex, its gradient blows up at the edge of
    J > 0 and is onto), so the step has one solution, and it lies in J > 0 for any dt and
    u. It is found by damped Newton on the self-concordant phi(x) = (psi(x) - x'(grad
    psi(pi) + dt u)) / beta, starting at pi: the step x -= dx / (1 + lambda) (lambda the
    Newton decrement) stays inside the Dikin ellipsoid, hence in J > 0, at every iterate;
    the first iterate is the linearised step pi + dt H(pi)^-1 u, and two or three reach
    lambda < :data:`TOLERANCE` in normal tracking. The consistency guarantee therefore does
    not rest on a tolerance: every iterate is consistent.

    Armature and friction (after the bodies) follow the projected gradient x+ = max(0, x +
    dt Gamma u): rotor inertia and friction stay >= 0. Entries of a regressor of its own
    (``other``) follow the plain gradient. A body whose initial J is singular or indefinite
    (a massless frame, a point mass, an inconsistent URDF) starts lifted to J > 0 as in the
    natural law (:data:`~pinadapt.laws.natural.START_FLOOR`).

    Args:
        gamma: positive scalar, times the designed gamma_ref (dimensionless), as Slotine-Li's.
        barrier: epsilon > 0, the barrier's weight against the quadratic (dimensionless).

    """

    name = "barrier"
    summary = (
        "Slotine-Li gradient with a log-det barrier on each body's pseudo-inertia (mirror "
        "descent): physically consistent at every period; armature and friction >= 0"
    )
    options = (
        LawOption("gamma", 1.0, "1", "gain, times gamma_ref (own units), as Slotine-Li's"),
        LawOption("barrier", 1e-3, "1", "weight of the log-det barrier against the quadratic"),
    )
    physically_consistent = True

    def __init__(self, gamma: float = 1.0, barrier: float = 1e-3):
        self.gamma = positive_scalar(gamma, "barrier law gamma")
        self.barrier = positive_scalar(barrier, "barrier law weight")
        self._layout = ParameterLayout()
        self._gain = np.zeros(0)
        self._lower = np.zeros(0)
        self._beta = 1.0

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Start from ``initial`` (n,); needs ``scaling.layout`` to know the bodies."""
        estimate = np.array(initial, dtype=float)
        if scaling is None or scaling.layout is None:
            raise InputError(
                "the barrier law needs the parameter layout (which entries are bodies): "
                "give the controller scaling=pinadapt.sim.margins.design_scaling(...)"
            )
        layout = scaling.layout
        if layout.size != estimate.size or scaling.scales.shape != estimate.shape:
            raise InputError(
                f"layout for {layout.size} and {scaling.scales.size} scales, "
                f"the estimate has {estimate.size} parameters"
            )
        with np.errstate(over="ignore"):
            self._gain = self.gamma * scaling.unit_gain(estimate.size)
        if not np.all(np.isfinite(self._gain)):
            raise InputError(
                f"barrier law gamma {self.gamma:g} in the parameters' own units leaves double "
                "precision in SI units: give a smaller gamma"
            )
        self._layout = layout
        self._beta = self.barrier / (self.gamma * scaling.reference)
        start, stop = layout.other, layout.other + 10 * layout.bodies
        self._lower = np.full(estimate.size, -np.inf)
        self._lower[stop:] = 0.0
        estimate[stop:] = np.maximum(estimate[stop:], 0.0)
        body_scales = scaling.scales[start:stop].reshape(-1, 10)
        bodies = estimate[start:stop].reshape(-1, 10)  # a view: lifted bodies change
        J = pseudo.pseudo_inertia(bodies)
        lifted = pseudo.lifted(
            J, body_scales[:, 0], body_scales[:, 4] / body_scales[:, 0], START_FLOOR
        )
        moved = np.any(lifted != J, axis=(1, 2))
        bodies[moved] = pseudo.parameters(lifted[moved])
        self._publish(estimate)

    def update(self, u: np.ndarray, dt: float) -> None:
        """One exact mirror step per body, a projected gradient step for the rest."""
        start, stop = self._layout.other, self._layout.other + 10 * self._layout.bodies
        estimate = self._estimate + dt * self._gain * u
        np.maximum(estimate, self._lower, out=estimate)
        if stop > start:
            pi = self._estimate[start:stop].reshape(-1, 10)
            inverse_gain = 1.0 / self._gain[start:stop].reshape(-1, 10)
            target = inverse_gain * pi - self._beta * _log_det_gradient(pi)
            target += dt * u[start:stop].reshape(-1, 10)
            if not np.all(np.isfinite(target)):
                body = int(np.flatnonzero(~np.isfinite(target).all(axis=1))[0])
                raise SimulationError(
                    f"barrier law: the step of body {body} (parameters {start + 10 * body}..) "
                    "is not finite: the input u = Y' sigma left double precision"
                )
            estimate[start:stop] = self._mirror_step(pi, inverse_gain, target).reshape(-1)
        self._publish(estimate)

    def _mirror_step(self, pi: np.ndarray, inverse_gain: np.ndarray, target: np.ndarray):
        """The x (nb, 10) with grad psi(x) = target, by damped Newton from J(x) > 0: the
        Slotine-Li step where it is consistent (the solution as epsilon -> 0), else pi.
        """
        beta = self._beta
        x = pi + (target - inverse_gain * pi + self._beta * _log_det_gradient(pi)) / inverse_gain
        inside = _consistent(x)
        x[~inside] = pi[~inside]
        for _ in range(MAX_ITERATIONS):
            Jinv = np.linalg.inv(pseudo.pseudo_inertia(x))
            A = Jinv[:, None] @ _BASIS[None]  # (nb, 10, 4, 4): J^-1 dJ/dpi_k
            gradient = np.einsum("bkii->bk", A)  # grad log det J
            hessian = beta * np.einsum("bkij,blji->bkl", A, A)
            hessian[:, range(10), range(10)] += inverse_gain
            residual = inverse_gain * x - beta * gradient - target
            step = np.linalg.solve(hessian, residual[..., None])[..., 0]
            decrement = np.sqrt(np.maximum(np.einsum("bk,bk->b", step, residual), 0.0) / beta)
            if not np.all(np.isfinite(decrement)):
                body = int(np.flatnonzero(~np.isfinite(decrement))[0])
                raise SimulationError(
                    f"barrier law: the step of body {body} is not finite: the input "
                    "u = Y' sigma left double precision"
                )
            following = x - step / np.where(decrement > 0.25, 1.0 + decrement, 1.0)[:, None]
            # Every damped iterate is consistent in exact arithmetic; one that rounding
            # pushed out is not taken (the body keeps its last consistent iterate).
            inside = _consistent(following)
            x[inside] = following[inside]
            if decrement.max() < TOLERANCE or not inside.any():
                break
        return x

    def small_signal_gain(self) -> np.ndarray:
        """d estimate = G u dt at the current state, (n, n): H(pi_b)^-1 per body, Gamma
        elsewhere.
        """
        gain = np.diag(self._gain)
        start, bodies = self._layout.other, self._layout.bodies
        if bodies:
            pi = self._estimate[start : start + 10 * bodies].reshape(-1, 10)
            Jinv = np.linalg.inv(pseudo.pseudo_inertia(pi))
            A = Jinv[:, None] @ _BASIS[None]
            hessian = self._beta * np.einsum("bkij,blji->bkl", A, A)
            hessian[:, range(10), range(10)] += 1.0 / self._gain[
                start : start + 10 * bodies
            ].reshape(-1, 10)
            for b, block in enumerate(np.linalg.inv(hessian)):
                rows = slice(start + 10 * b, start + 10 * b + 10)
                gain[rows, rows] = block
        return gain

    def describe(self) -> str:
        """``"barrier (gamma ..., barrier ..., own units)"``."""
        return f"{self.name} (gamma {self.gamma:g}, barrier {self.barrier:g}, own units)"

    def can_share(self, other: EstimationLaw) -> bool:
        """Another barrier law with the same gamma and weight."""
        return (
            type(other) is BarrierLaw
            and other.gamma == self.gamma
            and other.barrier == self.barrier
        )


def _consistent(pi: np.ndarray) -> np.ndarray:
    """Whether each body's J(pi) (nb, 10) is positive definite beyond rounding (its
    smallest eigenvalue above 1e-12 times its largest), (nb,) bool.
    """
    eigenvalues = np.linalg.eigvalsh(pseudo.pseudo_inertia(pi))
    return eigenvalues[:, 0] > 1e-12 * eigenvalues[:, -1]


def _log_det_gradient(pi: np.ndarray) -> np.ndarray:
    """grad_pi log det J(pi) (nb, 10): tr(J^-1 dJ/dpi_k)."""
    Jinv = np.linalg.inv(pseudo.pseudo_inertia(pi))
    return np.einsum("bij,kji->bk", Jinv, _BASIS)
