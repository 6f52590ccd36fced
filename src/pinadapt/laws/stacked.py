"""Several laws over consecutive slices of one estimate (parameters, then friction)."""

from __future__ import annotations

import copy
import itertools
from collections.abc import Sequence

import numpy as np

from ..errors import EstimatorOverflowError, InputError
from .law import AdaptationScaling, EstimationLaw


class StackedLaw(EstimationLaw):
    """Several laws side by side, each on its own consecutive slice of one vector.

    Args:
        laws: the laws, in order (used as given: pass copies).
        sizes: the length of each one's slice.

    """

    def __init__(self, laws: Sequence[EstimationLaw], sizes: Sequence[int]):
        if len(laws) != len(sizes):
            raise InputError(f"{len(laws)} laws for {len(sizes)} slices")
        self.laws = list(laws)
        bounds = np.cumsum([0, *sizes])
        self.slices = [slice(int(a), int(b)) for a, b in itertools.pairwise(bounds)]
        self.name = " + ".join(law.name for law in self.laws)
        bandwidths = {
            law.prediction_bandwidth for law in self.laws if law.prediction_bandwidth is not None
        }
        if len(bandwidths) > 1:
            raise InputError(
                f"stacked laws need one prediction bandwidth, got {sorted(bandwidths)}"
            )
        self.prediction_bandwidth = bandwidths.pop() if bandwidths else None

    @property
    def _parts(self) -> list[tuple[EstimationLaw, slice]]:
        """Each law with its slice."""
        return [(law, self.slices[i]) for i, law in enumerate(self.laws)]

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Reset each law on its slice of ``initial`` (and of ``scaling``)."""
        initial = np.asarray(initial)  # each law makes its float copy
        if initial.size != self.slices[-1].stop:
            raise InputError(
                f"initial has {initial.size} entries, the slices {self.slices[-1].stop}"
            )
        for law, part in self._parts:
            law.reset(initial[part], None if scaling is None else scaling.part(part))
        self.finite_estimates = all(law.finite_estimates for law in self.laws)
        self._publish(np.concatenate([law.estimate for law in self.laws]))

    def observe(self, regressor: np.ndarray, torque: np.ndarray) -> None:
        """Each law that uses the prediction error gets its columns of W and the torque
        less the other slices' share (at their current estimates).
        """
        rest = torque - regressor @ self._estimate
        for law, part in self._parts:
            if law.prediction_bandwidth is not None:
                own = regressor[:, part]
                law.observe(own, rest + own @ self._estimate[part])

    def update(self, u: np.ndarray, dt: float) -> None:
        """Update each law on its slice; if one overflows, the others are put back."""
        states = [(law, dict(vars(law))) for law in self.laws]
        for law, part in self._parts:
            try:
                law.update(u[part], dt)
            except EstimatorOverflowError as err:
                for other, state in states:
                    vars(other).update(state)
                raise EstimatorOverflowError(
                    part.start + int(err.parameter), err.integral, limit=err.limit, dt=err.dt
                ) from None
        self._publish(np.concatenate([law.estimate for law in self.laws]))

    def observe_sigma(self, sigma: np.ndarray) -> None:
        """Tell every law sigma."""
        for law in self.laws:
            law.observe_sigma(sigma)

    def design_multiple(self) -> float | None:
        """The first part's that is not None (None when every part matches the design)."""
        return next((m for law in self.laws if (m := law.design_multiple()) is not None), None)

    def small_signal_gain(self) -> np.ndarray:
        """The laws' gains as one block-diagonal (n, n) matrix."""
        n = self.slices[-1].stop
        gain = np.zeros((n, n))
        for law, part in self._parts:
            own = law.small_signal_gain()
            gain[part, part] = np.diag(own) if own.ndim == 1 else own
        return gain

    def uses_unidentifiable(self) -> bool:
        """Whether one of the laws does."""
        return any(law.uses_unidentifiable() for law in self.laws)

    def needs_scaling(self) -> bool:
        """Whether one of the laws does."""
        return any(law.needs_scaling() for law in self.laws)

    def describe(self) -> str:
        """Each law's description, in order."""
        return " + ".join(law.describe() for law in self.laws)


def stack(laws: Sequence[EstimationLaw], sizes: Sequence[int]) -> EstimationLaw:
    """One law over the concatenated slices: a copy of the first law when it can share
    every other one's elements (the usual case: (3.23) and (3.24) are the same law), else a
    :class:`StackedLaw` of copies.
    """
    if all(laws[0].can_share(law) for law in laws[1:]):
        return copy.deepcopy(laws[0])  # pragma: no mutate (a shallow copy runs alike)
    copies = [copy.deepcopy(law) for law in laws]  # pragma: no mutate (reset rebinds arrays)
    return StackedLaw(copies, sizes)
