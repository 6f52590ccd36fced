"""Base (identifiable) parameters: the independent combinations of a regressor's columns.

Gautier & Khalil (1990): stack the regressor at many random states into W (N nv, p), then a
QR decomposition with column pivoting of W (its columns scaled to unit norm, so the rank
decision does not depend on units) splits the columns into r independent ones W1 and the
rest W2 = W1 beta. Every torque the model can produce is then

    Y pi = Y1 pi1 + Y2 pi2 = Y1 (pi1 + beta pi2) = Y_b pi_b,

so Y_b = Y[:, independent] and pi_b = pi1 + beta pi2 = ``to_base @ pi``; the columns that
are zero at every state (parameters with no effect at all) fall in W2 with beta = 0.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import InputError
from .regressor import Regressor

#: Default rank tolerance: a pivot below this fraction of the largest (unit-norm columns)
#: is a dependent column. Independent pivots of the example-robot-data arms lie above 1e-7,
#: dependent ones below 1e-12.
RANK_TOLERANCE = 1e-10
#: A column whose norm is below this fraction of the largest column's is zero.
ZERO_COLUMN = 1e-12
#: :meth:`BaseParameters.names` shows a dependent parameter's coupling (scaled to unit
#: columns) from this size on; smaller ones are kept in ``beta`` but not written out.
NAMED_COUPLING = 1e-12


class BaseParameters:
    """The base parameters of a :class:`~pinadapt.model.regressor.Regressor`.

    Args:
        regressor: the standard parametrisation (e.g. ``robot.dynamics_regressor``), p parameters.
        model: the Pinocchio model whose configurations are sampled.
        samples: number of random states stacked (N).
        seed: seed of the random states.
        tolerance: rank tolerance (see :data:`RANK_TOLERANCE`).

    Attributes:
        independent: indices (r,) of the standard parameters kept as columns of Y_b.
        dependent: indices (p - r,) of the others.
        beta: (r, p - r): W[:, dependent] = W[:, independent] @ beta.
        to_base: (r, p): pi_b = to_base @ pi.
        rank: r, the number of base parameters.
        pivots: the scaled |R_ii| / |R_00| of the pivoted QR, (min(N nv, p),).

    """

    def __init__(
        self,
        regressor: Regressor,
        model: pin.Model,
        samples: int = 200,
        seed: int = 0,
        tolerance: float = RANK_TOLERANCE,
    ):
        if samples < 1 or not 0 < tolerance < 1:
            raise InputError(
                f"samples must be >= 1 and 0 < tolerance < 1, got {samples}, {tolerance}"
            )
        self.regressor = regressor
        self.standard_names = list(regressor.parameter_names())
        self.samples, self.seed, self.tolerance = samples, seed, tolerance
        import scipy.linalg  # here, not at import: it costs a third of a second

        W = stacked_regressor(regressor, model, samples, np.random.default_rng(seed))
        p = W.shape[1]
        norms = np.linalg.norm(W, axis=0)
        # Columns at round-off level (a parameter with no effect, computed as 1e-16 instead
        # of 0) are zero: scaled to unit norm they would look independent.
        zero = norms <= ZERO_COLUMN * norms.max()
        scale = np.where(zero, 1.0, norms)
        W = np.where(zero, 0.0, W)
        R, order = scipy.linalg.qr(W / scale, mode="r", pivoting=True)
        diagonal = np.abs(np.diag(R))
        self.pivots = diagonal / diagonal[0] if diagonal[0] > 0 else diagonal
        r = int(np.sum(self.pivots > tolerance))
        self.rank = r
        self.independent = np.sort(order[:r])
        self.dependent = np.sort(order[r:])
        # beta from the scaled columns, then back to the parameters' units.
        beta_scaled = scipy.linalg.lstsq(
            W[:, self.independent] / scale[self.independent],
            W[:, self.dependent] / scale[self.dependent],
        )[0]
        beta = beta_scaled * scale[self.dependent] / scale[self.independent][:, None]
        # No cut: couplings of 1e-15 to 1e-11 (scaled) are real on arms whose URDF writes
        # pi/2 as 1.5708 (pybullet's kuka_iiwa), and round-off is as small; zeroing below
        # 1e-9, as before, reproduced the full regressor to 5e-12 instead of 6e-15 there.
        self.beta = beta
        self._named = np.abs(beta_scaled) >= NAMED_COUPLING
        self._column_scale = scale
        self.to_base = np.zeros((r, p))
        self.to_base[np.arange(r), self.independent] = 1.0
        self.to_base[:, self.dependent] = beta

    @property
    def n_standard(self) -> int:
        """p, the number of standard parameters."""
        return len(self.standard_names)

    def base(self, standard: np.ndarray) -> np.ndarray:
        """pi_b = to_base @ pi, (r,), from standard parameters (p,)."""
        standard = np.asarray(standard, dtype=float)
        if standard.shape != (self.n_standard,):
            raise InputError(
                f"standard parameters must have shape ({self.n_standard},), got {standard.shape}"
            )
        return self.to_base @ standard

    def standard(self, base: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """Standard parameters (p,) with base parameters ``base`` (r,): the dependent ones
        keep their values in ``reference`` (p,) and the independent ones absorb the rest, so
        Y @ result == Y_b @ base at every state.
        """
        base = np.asarray(base, dtype=float)
        if base.shape[-1] != self.rank:
            raise InputError(f"base parameters must have {self.rank} entries, got {base.shape}")
        result = np.array(reference, dtype=float) * np.ones(base.shape[:-1] + (self.n_standard,))
        dependent = result[..., self.dependent]
        result[..., self.independent] = base - dependent @ self.beta.T
        return result

    def null_space(self, within: int | None = None) -> np.ndarray:
        """A basis N (p, k) of the directions no torque sees, Y N = 0 at every state: for
        each dependent parameter d, e_d - sum_i beta_id e_(independent i).

        ``within``: a basis of the part of that null space that moves only the first
        ``within`` parameters (zero in the others), e.g. the bodies without the armature.
        """
        p, k = self.n_standard, self.n_standard - self.rank
        basis = np.zeros((p, k))
        basis[self.dependent, np.arange(k)] = 1.0
        basis[self.independent] = -self.beta
        if within is None or within >= p:
            return basis
        import scipy.linalg

        # In unit-norm columns (dimensionless), so that round-off couplings of the last
        # parameters to the first (1e-16 scaled) do not count as a constraint.
        scaled = basis[within:] * self._column_scale[within:, None]
        inside = scipy.linalg.null_space(scaled / np.abs(scaled).max(initial=1.0), rcond=1e-12)
        return np.vstack((basis[:within] @ inside, np.zeros((p - within, inside.shape[1]))))

    def names(self, digits: int = 4) -> list[str]:
        """One readable name per base parameter: ``"j3.m + 0.425 j4.m + ..."`` (couplings
        below :data:`NAMED_COUPLING`, scaled, left out of the name).
        """
        names = []
        for row, column in enumerate(self.independent):
            terms = [self.standard_names[column]]
            for k, j in enumerate(self.dependent):
                c = self.beta[row, k]
                if self._named[row, k]:
                    sign = "-" if c < 0 else "+"
                    factor = "" if np.isclose(abs(c), 1.0) else f"{abs(c):.{digits}g} "
                    terms.append(f"{sign} {factor}{self.standard_names[j]}")
            names.append(" ".join(terms))
        return names

    def regressor_of(self) -> BaseRegressor:
        """Y_b as a :class:`~pinadapt.model.regressor.Regressor` for the controller."""
        return BaseRegressor(self)


class BaseRegressor:
    """Y_b(q, dq, dq_r, ddq_r) = Y[:, independent], (nv, r): a
    :class:`~pinadapt.model.regressor.Regressor` in base coordinates, whose nominal
    parameters are the base parameters of the standard regressor's.
    """

    def __init__(self, base: BaseParameters):
        self.base_parameters = base
        self.nv = base.regressor.nv
        self.n_parameters = base.rank
        self._standard = base.regressor
        self._Y = np.empty((self.nv, base.n_standard))
        self._columns = base.independent

    def parameters(self) -> np.ndarray:
        """pi_b of the standard regressor's nominal parameters, (r,)."""
        return self.base_parameters.base(self._standard.parameters())

    def parameter_names(self) -> list[str]:
        """The base parameters' readable names (:meth:`BaseParameters.names`)."""
        return self.base_parameters.names()

    def parameter_scales(self) -> np.ndarray:
        """Each base parameter's magnitude (r,): l_1 + |beta| l_2 from the standard
        regressor's scales (its own parameter plus the ones it absorbs).
        """
        return self._combined(self._standard.parameter_scales())

    def parameter_extents(self) -> np.ndarray:
        """How far each base parameter may move (r,), combined as the scales."""
        return self._combined(self._standard.parameter_extents())

    def _combined(self, standard: np.ndarray) -> np.ndarray:
        base = self.base_parameters
        return standard[base.independent] + np.abs(base.beta) @ standard[base.dependent]

    def __call__(self, q, dq, dq_r, ddq_r, out: np.ndarray | None = None) -> np.ndarray:
        """Y_b (nv, r), written into ``out`` when given."""
        self._standard(q, dq, dq_r, ddq_r, out=self._Y)
        if out is None:
            return self._Y[:, self._columns]
        np.take(self._Y, self._columns, axis=1, out=out)
        return out


def random_states(model: pin.Model, count: int, rng: np.random.Generator):
    """``count`` random (q, dq, dq_r, ddq_r): q within the joint limits where they are
    declared (finite, upper > lower) and within +-pi elsewhere, the others standard normal.
    """
    low, high = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
    neutral = pin.neutral(model)
    bounded = np.zeros(model.nq, dtype=bool)  # 1-DOF joints with finite limits
    for j in range(1, model.njoints):
        i = model.idx_qs[j]
        if (
            model.nqs[j] == 1
            and np.isfinite(low[i])
            and np.isfinite(high[i])
            and 0 < high[i] - low[i] < 1e6
        ):
            bounded[i] = True
    for _ in range(count):
        q = pin.integrate(model, neutral, rng.uniform(-np.pi, np.pi, model.nv))
        q[bounded] = rng.uniform(low[bounded], high[bounded])
        yield (q, *rng.standard_normal((3, model.nv)))


def stacked_regressor(
    regressor: Regressor, model: pin.Model, samples: int, rng: np.random.Generator
) -> np.ndarray:
    """The regressor at ``samples`` random states (:func:`random_states`), stacked:
    (samples nv, p).
    """
    return np.vstack([regressor(*state) for state in random_states(model, samples, rng)])
