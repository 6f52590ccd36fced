"""The natural adaptation law of Lee, Kwon, Park & Wensing (IROS 2018): every body's
estimate stays physically consistent, by construction, at every control period.
"""

from __future__ import annotations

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

#: Least smallest eigenvalue of a body's normalised pseudo-inertia at the start; a body
#: below it (a massless frame, a point mass, an inconsistent URDF) is lifted to it.
START_FLOOR = 1e-4
#: Longest step of one period: the largest absolute eigenvalue of a body's exponent
#: gamma_b dt F' U F (a change of log J). A longer step is shortened to it along the same
#: geodesic (see :class:`NaturalLaw`).
STEP_LIMIT = 0.1


@register
class NaturalLaw(EstimationLaw):
    """The Riemannian (log-det Bregman) gradient law on each body's pseudo-inertia J.

    Continuous time, with u_b = the body's 10 entries of Y' sigma and U_b its dual
    (tr(U_b dJ) = u_b' d pi_b, :func:`~pinadapt.laws.pseudo_inertia.dual`):

        dJ_b/dt = gamma_b J_b U_b J_b,

    the gradient of u' pi in the affine-invariant metric tr(J^-1 dJ J^-1 dJ), whose
    potential is the log-det Bregman divergence D(J*||J) = log det J - log det J*
    + tr(J^-1 J*) - 4. Along the law, d/dt D(J*||J) = tr(J^-1 (J - J*) J^-1 dJ/dt)
    = gamma_b u_b' (pi_hat - pi*)_b, so V = sigma' M sigma / 2 + sum_b D_b / gamma_b has
    dV/dt = -sigma' K sigma, as for the Slotine-Li law: the same tracking argument.
    Its small-signal gain is the (10, 10) block G_b = gamma_b P^-1(J U(.) J) per body
    (gamma_b m^2 on the mass, of order gamma_b (m r^2)^2 on the second moments): gamma_b is
    set at reset so that the mean of diag(L^-1 G_b L^-1), L = diag(l) the body's own scales,
    is gamma * gamma_ref (gamma_b = gamma gamma_ref for a lifted body, below): the same
    own-unit gain as the gradient laws' Gamma = gamma
    gamma_ref L^2 (any gamma_b > 0 keeps the Lyapunov argument: V sums D_b / gamma_b).

    Discrete time (period dt, u held): the exact geodesic step of that metric,

        J+ = F exp(gamma_b dt F' U F) F',   J = F F',

    i.e. F+ = F V diag(exp(w / 2)) with F' U F gamma_b dt = V diag(w) V'. J+ is a congruence
    of a positive definite matrix, so it is positive definite for any step size, input or
    period: the guarantee does not depend on dt (it is J^(1/2) exp(.) J^(1/2) written with
    any square root F of J). The factor F is kept, never recomputed, so no Cholesky can
    fail on an ill-conditioned J. A step whose exponent has an eigenvalue beyond
    :data:`STEP_LIMIT` (J would change by more than e^0.1 in one period) is shortened to it
    along the same geodesic (w scaled down): still a congruence, so still consistent. In
    normal tracking the steps are far shorter; the limit acts when the multiplicative law
    runs away (a payload many times a light link's mass: dm/dt = gamma m^2 u reaches
    infinity in finite time), and it bounds J's growth to e^(STEP_LIMIT / dt) per second
    instead of a blow-up within a few periods.

    Leakage toward the prior J0 (rate rho [1/s], 0 for the pure law) in the same metric:
    the natural gradient of the divergence D(J0||J) is J (J^-1 - J^-1 J0 J^-1) J = J - J0,
    so the law with leakage is dJ/dt = gamma_b J U J - rho (J - J0), i.e. U is replaced by
    U - (rho / gamma_b)(J^-1 - J^-1 J0 J^-1) and the same geodesic step applies, with
    gamma_b dt F' U F - rho dt (1 - G G'), G = F^-1 F0: still positive definite for any
    step. Without it the law is multiplicative (its gain grows like J^2): with noise and
    no excitation an unidentifiable mass can grow without bound in finite time; the
    leakage keeps it near the prior while J U J stays below rho J.

    Armature and friction (the entries after the bodies) follow the projected gradient
    x+ = max(0, x + dt (gamma gamma_ref l^2 u - rho (x - x0))): rotor inertia and friction
    stay >= 0.
    Entries of a regressor of its own (``other``) follow the plain gradient. A body whose
    initial J is singular or indefinite (massless frames, point masses, URDFs that violate
    the triangle inequality) starts from J + (START_FLOOR - lambda) D^-2, lambda the
    smallest eigenvalue of D J D, D = diag(1/(r sqrt(l_m)) x3, 1/sqrt(l_m)) from the
    body's scales: for a massless frame, a mass of START_FLOOR l_m; an inconsistent body
    moves by its own violation (reported by the diagnostics of the plain laws).

    Args:
        gamma: positive scalar, times the designed gamma_ref (dimensionless).
        rate: leakage rate rho >= 0 toward the initial estimate [1/s]. The default 1/s is
            the lowest of 0.2, 0.5, 1 with which the 60 s drift study completes on two_link
            and UR5 at the default design (with 0.2 the estimate leaves double precision at
            6 s on two_link and 30 s on UR5; with 0.5 at 28 s on two_link).

    """

    name = "natural"
    summary = (
        "natural (log-det Bregman) law on each body's pseudo-inertia: physically "
        "consistent at every period; armature and friction >= 0"
    )
    options = (
        LawOption("gamma", 1.0, "1", "gain, times gamma_ref (own units)"),
        LawOption("rate", 1.0, "1/s", "leakage toward the prior, in the same metric (0: none)"),
    )
    physically_consistent = True

    def __init__(self, gamma: float = 1.0, rate: float = 1.0):
        self.gamma = positive_scalar(gamma, "natural law gamma")
        self.rate = float(rate)
        if not (np.isfinite(self.rate) and self.rate >= 0):
            raise InputError(f"natural law rate must be a number >= 0, got {rate!r}")
        self._layout = ParameterLayout()
        self._factor = np.zeros((0, 4, 4))
        self._rate = 0.0
        self._rates = np.zeros(0)
        self._gradient = np.zeros(0)
        self._lower = self._initial = np.zeros(0)
        self._prior_factor = self._factor

    def needs_scaling(self) -> bool:
        """True: its estimate is per body, which the scaling's layout says."""
        return True

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Start from ``initial`` (n,); needs ``scaling.layout`` to know the bodies."""
        estimate, layout = checked_layout("natural", initial, scaling)
        assert scaling is not None  # checked_layout refuses None
        self._layout = layout
        self._rate = self.gamma * scaling.reference
        start, stop = layout.other, layout.other + 10 * layout.bodies
        self._gradient = self.gamma * scaling.unit_gain(estimate.size)
        self._lower = np.full(estimate.size, -np.inf)
        self._lower[stop:] = 0.0
        estimate[stop:] = np.maximum(estimate[stop:], 0.0)
        body_scales = scaling.scales[start:stop].reshape(-1, 10)
        J = pseudo.pseudo_inertia(estimate[start:stop].reshape(-1, 10))
        J = pseudo.lifted(J, body_scales[:, 0], body_scales[:, 4] / body_scales[:, 0], START_FLOOR)
        self._factor = np.linalg.cholesky(J)
        self._prior_factor = self._factor
        # lifted bodies, massless frames, keep gamma gamma_ref: they barely move
        bodies = estimate[start:stop].reshape(-1, 10)  # a view: lifted bodies change
        lifted = np.any(pseudo.pseudo_inertia(bodies) != J, axis=(1, 2))
        self._rates = np.where(lifted, self._rate, matched_rates(J, body_scales, self._rate))
        bodies[lifted] = pseudo.parameters(J[lifted])
        self._initial = estimate.copy()
        self._publish(estimate)

    def update(self, u: np.ndarray, dt: float) -> None:
        """One exact geodesic step per body, a projected gradient step for the rest."""
        start, stop = self._layout.other, self._layout.other + 10 * self._layout.bodies
        estimate = self._estimate + dt * (
            self._gradient * u - self.rate * (self._estimate - self._initial)
        )
        np.maximum(estimate, self._lower, out=estimate)
        if stop > start:
            F = self._factor
            U = pseudo.dual(u[start:stop].reshape(-1, 10))
            A = (self._rates * dt)[:, None, None] * (np.swapaxes(F, -1, -2) @ U @ F)
            if self.rate:
                G = np.linalg.solve(F, self._prior_factor)
                A += (self.rate * dt) * (G @ np.swapaxes(G, -1, -2) - np.eye(4))
            # eigh refuses a non-finite A (LinAlgError); a finite A can still have an
            # eigenvalue beyond double precision (inf): both are the same refusal
            finite = np.isfinite(A).all(axis=(1, 2))
            if finite.all():
                w, V = np.linalg.eigh(A)
                longest = np.max(np.abs(w), axis=1)
                finite = np.isfinite(longest)
            if not finite.all():
                body = int(np.flatnonzero(~finite)[0])
                raise SimulationError(
                    f"natural law: the step of body {body} (parameters {start + 10 * body}..) "
                    "is not finite: the input u = Y' sigma left double precision"
                )
            w *= (STEP_LIMIT / np.maximum(longest, STEP_LIMIT))[:, None]
            F = (F @ V) * np.exp(0.5 * w)[:, None, :]
            J = F @ np.swapaxes(F, -1, -2)
            self._factor = F
            estimate[start:stop] = pseudo.parameters(J).reshape(-1)
        self._publish(estimate)

    def small_signal_gain(self) -> np.ndarray:
        """d estimate = G u dt at the current state, (n, n): block diagonal, one
        (10, 10) block gamma_b P^-1 (J U(.) J) per body, diagonal elsewhere.
        """
        gain = np.diag(self._gradient.copy())
        start = self._layout.other
        blocks = _unit_blocks(self._factor @ np.swapaxes(self._factor, -1, -2))
        for b, block in enumerate(blocks):
            rows = slice(start + 10 * b, start + 10 * b + 10)
            gain[rows, rows] = self._rates[b] * block
        return gain

    def design_multiple(self) -> float:
        """gamma: the body blocks follow J, so the mean-diagonal match above is not the
        design margin; the scenario rescales gamma_ref so that rho_K = gamma x margin.
        """
        return self.gamma

    def describe(self) -> str:
        """``"natural (gamma ..., leakage ... /s, own units)"``."""
        return f"{self.name} (gamma {self.gamma:g}, leakage {self.rate:g}/s, own units)"

    def can_share(self, other: EstimationLaw) -> bool:
        """Another natural law with the same gamma and rate."""
        return type(other) is NaturalLaw and other.gamma == self.gamma and other.rate == self.rate


def matched_rates(J: np.ndarray, body_scales: np.ndarray, rate: float) -> np.ndarray:
    """Each body's gamma_b (nb,) such that the mean own-unit diagonal of its gain block
    gamma_b P^-1 (J U(.) J) is ``rate`` (gamma gamma_ref), from J (nb, 4, 4) and the
    bodies' own-unit scales (nb, 10).
    """
    own = np.einsum("bii->bi", _unit_blocks(J)) / body_scales**2
    return rate / own.mean(axis=1)


def _unit_blocks(J: np.ndarray) -> np.ndarray:
    """The gain block P^-1 (J U(.) J) of each body at rate 1, (nb, 10, 10)."""
    U = pseudo.dual(np.eye(10))  # (10, 4, 4): the dual of each unit input
    columns = pseudo.parameters(J[:, None] @ U[None] @ J[:, None])  # (nb, input, output)
    return np.swapaxes(columns, -1, -2)
