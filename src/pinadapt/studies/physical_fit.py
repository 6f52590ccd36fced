"""Least squares that cannot leave the physically consistent set: a small semidefinite
program, solved by an interior-point (log-det barrier) method.

Each link that carries mass has its own 10 parameters pi_l (mass, first moment, inertia
about its frame's origin, Pinocchio's order) in its own frame, and its pseudo-inertia
J(pi_l) (4, 4) (:mod:`pinadapt.laws.pseudo_inertia`) must be positive definite: mass > 0,
inertia about the centre of mass positive definite, the triangle inequalities strict
(Wensing, Kim & Slotine, RA-L 2018). A body of the regressor (a joint and the links it
carries) holds the sum of its links' parameters moved into its frame, a linear map, so the
torque model is linear in z = [pi_l ...; x] (x: friction and armature, some of them >= 0):

    minimise   1/2 ||G z - g||^2                     (data, then the prior)
    subject to J(pi_l) - eps S_l > 0 for every link,   x_i > 0 where bounded,

with S_l = diag(m r^2, m r^2, m r^2, m) from the link's prior scales, so that each link
keeps a margin ``eps`` (relative) that no rounding of the written file can undo. The data term is
compressed once: with [A | b] = Q R (A the weighted regressor rows, b the weighted
torques), ||A z - b||^2 = ||R [z; -1]||^2, so the program's size is the parameters', not
the log's. The prior is a Gaussian toward the URDF: (pi_l - pi_l,URDF) / (prior scale_l)
per link and (x - x_0) / s_x for the rest, which keeps what the data does not see near
the URDF's values. The barrier -mu log det(...) - mu log x_i is followed down from mu =
cost / (number of barrier terms) at the start, each mu's point centred by damped Newton
steps whose line search keeps every iterate strictly inside the set, until a duality gap
below 1e-12 of the cost is proven (or, an optimum on the boundary, double precision stops
the Newton steps first: below 1e-8 is then accepted). Every Newton step gives a dual point
(the multipliers mu (K^-1 - K^-1 dK K^-1), dK the step's change of K = J - eps S, and
mu (1 - dx/x) / x), valid when they are >= 0, whose dual value bounds the optimum from
below.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import SimulationError
from ..laws.pseudo_inertia import BASIS, parameters, pseudo_inertia

#: Each link's smallest eigenvalue of D J D (D from its scales) stays above this.
MARGIN = 1e-6
#: The factor the barrier weight shrinks by, and the duality gap to reach (relative to 1 +
#: the cost); a fit whose Newton systems leave double precision first (an optimum on the
#: boundary of the set) has converged if the gap it proved is below GAP_ACCEPTED.
MU_FACTOR, GAP, GAP_ACCEPTED = 10.0, 1e-12, 1e-8
#: A barrier weight's point is centred once the Newton decrement is below this times mu
#: (the barrier objective's, divided by mu: self-concordant, within 1e-2 of its minimum).
CENTRED = 1e-2


@dataclass
class LinkInertia:
    """One link whose inertia is identified.

    Attributes:
        name: the URDF link.
        body: index of the regressor's body it belongs to (columns 10 body ... + 10).
        to_body: (10, 10) map from its parameters in its own frame to its body's frame.
        nominal: its URDF parameters (10,) in its own frame.

    """

    name: str
    body: int
    to_body: np.ndarray
    nominal: np.ndarray

    @classmethod
    def placed(cls, name: str, body: int, placement: np.ndarray, nominal: np.ndarray):
        """The link at ``placement`` (4, 4), the homogeneous transform from its frame to its
        body's, with URDF parameters ``nominal`` (10,).
        """
        moved = placement @ BASIS @ placement.T
        return cls(name, body, parameters(moved).T, np.asarray(nominal, dtype=float))

    def scales(self, mass_floor: float, radius_floor: float) -> np.ndarray:
        """(10,): the link's mass m, m r for the first and m r^2 for the second moments,
        ``r^2 = tr(I_c) / (2 m) + |c|^2 / 2`` as for a body's adaptation scales, with m and r at
        least the floors [kg], [m].
        """
        m, h = self.nominal[0], self.nominal[1:4]
        mass = max(m, mass_floor)
        trace_origin = self.nominal[4] + self.nominal[6] + self.nominal[9]  # tr(I_o)
        # tr(I_c) + m |c|^2 = tr(I_o) - m |c|^2 = tr(I_o) - |h|^2 / m
        radius2 = (trace_origin - float(h @ h) / m) / (2 * mass) if m > 0 else 0.0
        radius = max(np.sqrt(max(radius2, 0.0)), radius_floor)
        return np.array([mass, *(3 * [mass * radius]), *(6 * [mass * radius**2])])


def _scale_matrix(scale: np.ndarray) -> np.ndarray:
    """S = diag(m r^2 x3, m) (4, 4) of a link's scales (10,)."""
    return np.diag([scale[4], scale[4], scale[4], scale[0]])


def inside(nominal: np.ndarray, scale: np.ndarray, floor: float = 1e-3) -> np.ndarray:
    """``nominal`` (10,) when D J D has its eigenvalues at least ``floor`` (D = S^-1/2),
    else the parameters of J with those eigenvalues raised to ``floor``: a strictly
    consistent point near the URDF's values (an inconsistent or point-mass link).
    """
    d = 1.0 / np.sqrt(np.diag(_scale_matrix(scale)))
    normalised = d[:, None] * pseudo_inertia(nominal) * d[None, :]
    values, vectors = np.linalg.eigh(normalised)
    if values[0] >= floor:
        return np.asarray(nominal, dtype=float)
    lifted = (vectors * np.maximum(values, floor)) @ vectors.T
    return parameters(lifted / d[:, None] / d[None, :])


@dataclass
class Problem:
    """The compressed least squares of one identification.

    Attributes:
        R: (m, z + 1) from the QR of the weighted [A | b], A's columns the regressor's
            10 nb parameters then x.
        links: the identified links.
        fixed: (10 nb,) parameters of the bodies' links that are not identified.
        prior_scales: (len(links), 10) prior standard deviation of each link's parameters.
        x_prior, x_scale: prior mean and standard deviation of the other unknowns (len(x),).
        x_bounded: which of them must stay > 0.

    """

    R: np.ndarray
    links: list[LinkInertia]
    fixed: np.ndarray
    prior_scales: np.ndarray
    x_prior: np.ndarray
    x_scale: np.ndarray
    x_bounded: np.ndarray

    @property
    def n_inertial(self) -> int:
        """10 nb, the standard inertial parameters of the regressor."""
        return len(self.fixed)

    def standard(self, z: np.ndarray) -> np.ndarray:
        """The regressor's parameters (10 nb,) of the links' parameters in z."""
        pi = self.fixed.copy()
        for i, link in enumerate(self.links):
            pi[10 * link.body : 10 * link.body + 10] += link.to_body @ z[10 * i : 10 * i + 10]
        return pi

    def linear(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """G, g of 1/2 ||G z - g||^2 (data rows, then the prior) and the scales s of z."""
        n_links, n_x = len(self.links), len(self.x_prior)
        R, n = self.R, self.n_inertial
        to_standard = np.zeros((n, 10 * n_links + n_x))
        for i, link in enumerate(self.links):
            to_standard[10 * link.body : 10 * link.body + 10, 10 * i : 10 * i + 10] = link.to_body
        G_data = R[:, :n] @ to_standard
        G_data[:, 10 * n_links :] += R[:, n:-1]
        g_data = R[:, -1] - R[:, :n] @ self.fixed
        s = np.concatenate((self.prior_scales.reshape(-1), self.x_scale))
        z0 = np.concatenate([link.nominal for link in self.links] + [self.x_prior])
        G = np.vstack((G_data, np.diag(1.0 / s)))
        return G, np.concatenate((g_data, z0 / s)), s


@dataclass
class Solution:
    """What :func:`solve` found.

    Attributes:
        z: [pi_l ...; x], the links' parameters (10 each, in their frames) then the others.
        standard: the regressor's parameters (10 nb,).
        information: the data's G_d' G_d (the data rows of G), for the covariance of z:
            (G_d' G_d / c + S^-2)^-1 with c the variance of a data residual (1 when the
            rows are weighted by their inverse standard deviation) and S the prior scales.
        cost: 1/2 ||G z - g||^2; newton: Newton steps taken; gap: final duality gap bound;
        converged: False when the step limit stopped it first.

    """

    z: np.ndarray
    standard: np.ndarray
    information: np.ndarray
    cost: float
    newton: int
    gap: float
    converged: bool = True

    def link(self, i: int) -> np.ndarray:
        """The parameters (10,) of link ``i``."""
        return self.z[10 * i : 10 * i + 10]

    def covariance(self, data_variance: float, prior_scales: np.ndarray) -> np.ndarray:
        """(G_d' G_d / data_variance + diag(prior_scales)^-2)^-1, the covariance of z."""
        return np.linalg.pinv(self.information / data_variance + np.diag(prior_scales**-2.0))


def solve(problem: Problem, x_start: np.ndarray, max_newton: int = 2000) -> Solution:
    """Solve the program of the module from the URDF's links (lifted inside the set when
    they are not) and ``x_start`` (raised to a positive value where bounded).

    Raises:
        SimulationError: when the start is not inside the set (a bug: it is lifted there).

    It stops at a proven gap of :data:`GAP`, after ``max_newton`` Newton steps, or where a
    Newton system leaves double precision; it returns the iterate (inside the set) whose
    proven gap is the smallest, ``converged`` when that gap is below :data:`GAP_ACCEPTED`
    (infinite gap: none was proven).

    """
    G, g, s = problem.linear()
    n_links = len(problem.links)
    H_data = (G * s).T @ (G * s)  # in w = z / s, where every variable is of order 1
    b_data = (G * s).T @ g
    margins = np.array([MARGIN * _scale_matrix(scale) for scale in problem.prior_scales])
    margins = margins.reshape(n_links, 4, 4)
    bases = [BASIS * scale[:, None, None] for scale in problem.prior_scales]  # dJ / dw
    bounded = np.flatnonzero(problem.x_bounded) + 10 * n_links
    z0 = np.concatenate(
        [
            inside(link.nominal, scale)
            for link, scale in zip(problem.links, problem.prior_scales, strict=True)
        ]
    )
    x0 = np.array(x_start, dtype=float)
    floor = 1e-3 * problem.x_scale
    x0 = np.where(problem.x_bounded, np.maximum(x0, floor), x0)
    w = np.concatenate((z0, x0)) / s
    barriers = n_links * 4 + bounded.size

    def slack(w: np.ndarray) -> np.ndarray | None:
        """Each link's Cholesky factor of K = J - eps S (n_links, 4, 4), or None when one is
        not > 0 (or a bounded unknown is not).
        """
        if bounded.size and np.any(w[bounded] <= 0):
            return None
        z = (w[: 10 * n_links] * s[: 10 * n_links]).reshape(n_links, 10)
        try:
            return np.linalg.cholesky(pseudo_inertia(z) - margins)
        except np.linalg.LinAlgError:
            return None

    def cost_of(w: np.ndarray) -> float:
        r = (G * s) @ w - g
        return 0.5 * float(r @ r)

    def value(w: np.ndarray, factors: np.ndarray, mu: float) -> float:
        log_det = 2 * float(np.log(np.diagonal(factors, axis1=1, axis2=2)).sum())
        return cost_of(w) - mu * (log_det + np.log(w[bounded]).sum())

    start = slack(w)
    if start is None:
        raise SimulationError("the identification's start point is not inside the set")
    factors: np.ndarray = start
    mu = max(cost_of(w), 1.0) / barriers
    steps, gap, converged = 0, np.inf, False
    best = (np.inf, w)  # the smallest gap proven, at its iterate
    while not converged:
        while True:
            data_gradient = H_data @ w - b_data
            gradient, hessian = data_gradient.copy(), H_data.copy()
            inverses = [scipy.linalg.solve_triangular(L, np.eye(4), lower=True) for L in factors]
            for i, inverse in enumerate(inverses):
                N = inverse @ bases[i] @ inverse.T  # (10, 4, 4): L^-1 dK/dw_j L^-T
                block = slice(10 * i, 10 * i + 10)
                gradient[block] -= mu * np.trace(N, axis1=1, axis2=2)
                hessian[block, block] += mu * np.einsum("iab,jab->ij", N, N)
            gradient[bounded] -= mu / w[bounded]
            hessian[bounded, bounded] += mu / w[bounded] ** 2
            step = _newton_step(hessian, gradient)
            if step is None:  # no dual point at this w: nothing proven of it
                break
            cost = cost_of(w)
            gap = _proven_gap(step, data_gradient, H_data, inverses, bases, w, bounded, mu)
            if gap < best[0]:
                best = (gap, w)
            converged = gap <= GAP * (1.0 + cost)
            decrement = float(-gradient @ step)
            if converged or decrement <= CENTRED * mu or steps >= max_newton:
                break
            accepted = _line_search(w, step, decrement, value(w, factors, mu), mu, slack, value)
            steps += 1
            if accepted is None:  # as close to the centre as double precision gets
                break
            w, factors = accepted
        if step is None or steps >= max_newton:
            break
        mu /= MU_FACTOR
    gap, w = best
    z = w * s
    r = G @ z - g
    rows = problem.R.shape[0]
    information = G[:rows].T @ G[:rows]
    cost = 0.5 * float(r @ r)
    converged = gap <= GAP_ACCEPTED * (1.0 + cost)
    return Solution(z, problem.standard(z), information, cost, steps, gap, converged)


def _proven_gap(
    step: np.ndarray,
    data_gradient: np.ndarray,
    H_data: np.ndarray,
    inverses: list[np.ndarray],
    bases: list[np.ndarray],
    w: np.ndarray,
    bounded: np.ndarray,
    mu: float,
) -> float:
    """An upper bound of cost(w) - the optimum, from the dual point of the Newton ``step``
    at w: the multipliers Z_l = mu L^-T (I - E_l) L^-1 (E_l = L^-1 dK_l L^-T) and
    mu (1 - r) / x (r = dx / x) make w + step the Lagrangian's minimiser, so that the dual
    value cost(w + step) - mu (barriers - |E|^2 - |r|^2) is a lower bound of the optimum
    when every I - E_l is >= 0 and r <= 1; infinite otherwise.
    """
    E = [
        inverse @ np.tensordot(step[10 * i : 10 * i + 10], bases[i], 1) @ inverse.T
        for i, inverse in enumerate(inverses)
    ]
    ratio = step[bounded] / w[bounded]
    if any(np.linalg.eigvalsh(e)[-1] > 1.0 for e in E) or np.any(ratio > 1.0):
        return np.inf
    barrier_part = sum(float(np.sum(e * e)) for e in E) + float(ratio @ ratio)
    drop = -float(data_gradient @ step) - 0.5 * float(
        step @ H_data @ step
    )  # cost(w) - cost(w + step)
    barriers = 4 * len(inverses) + bounded.size
    return max(drop + mu * (barriers - barrier_part), 0.0)


def _newton_step(hessian: np.ndarray, gradient: np.ndarray) -> np.ndarray | None:
    """-H^-1 g, solved with H scaled to a unit diagonal; None when that system is singular
    in double precision (the barrier's curvature at a nearly active constraint).
    """
    d = 1.0 / np.sqrt(np.diag(hessian))
    try:
        step = -d * np.linalg.solve(hessian * d[:, None] * d[None, :], d * gradient)
    except np.linalg.LinAlgError:
        return None
    return step if np.all(np.isfinite(step)) else None


def _line_search(w, step, decrement, current, mu, slack, value):
    """The longest step w + t step, t = 1, 1/2, ..., that stays inside the set and lowers
    the barrier objective by a quarter of the Newton decrement's share (Armijo), as (point,
    its Cholesky factors); None when t falls below 1e-12.
    """
    length = 1.0
    while length >= 1e-12:
        trial = w + length * step
        factors = slack(trial)
        if factors is not None and value(trial, factors, mu) <= current - 0.25 * length * decrement:
            return trial, factors
        length *= 0.5
    return None


def compress(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """R (m, z + 1) of the QR decomposition of [A | b] (A (rows, z), b (rows,))."""
    return np.asarray(np.linalg.qr(np.column_stack((A, b)), mode="r"))


def physical(pi: np.ndarray) -> np.ndarray:
    """(10,): mass [kg], centre of mass (3,) [m] and inertia about it (Ixx, Ixy, Iyy, Ixz,
    Iyz, Izz) [kg m^2] of the parameters pi (10,) (mass > 0).
    """
    m, h = pi[0], pi[1:4]
    c = h / m
    shift = m * (float(c @ c) * np.eye(3) - np.outer(c, c))
    rows, columns = np.array([0, 0, 1, 0, 1, 2]), np.array([0, 1, 1, 2, 2, 2])
    origin = np.zeros((3, 3))
    origin[rows, columns] = pi[4:]
    origin[columns, rows] = pi[4:]
    centre = origin - shift
    return np.concatenate(([m], c, centre[rows, columns]))


def physical_std(pi: np.ndarray, covariance: np.ndarray) -> np.ndarray:
    """Standard deviation (10,) of :func:`physical` of one link's pi (10,) with
    ``covariance`` (10, 10) (first order, central differences).
    """
    G = np.empty((10, 10))
    step = 1e-7 * np.maximum(np.abs(pi), 1e-9 * max(abs(pi[0]), 1e-12))
    for k in range(10):
        e = np.zeros(10)
        e[k] = step[k]
        G[:, k] = (physical(pi + e) - physical(pi - e)) / (2 * step[k])
    return np.sqrt(np.maximum(np.diag(G @ covariance @ G.T), 0.0))
