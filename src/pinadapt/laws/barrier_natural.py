"""The barrier and natural laws in parallel: Slotine-Li's gains at the start, a gain that
grows with a body that grows (a payload), every body physically consistent at every period.

    pi_hat = pi_1 + pi_2,   d/dt grad psi_1(pi_1) = u,   d/dt grad psi_2(pi_2) = u   (u = Y' sigma)

- psi_1 is the barrier law's potential (:class:`~pinadapt.laws.barrier.BarrierLaw`:
  Slotine-Li's own-unit quadratic, a log-det barrier, free along the unidentifiable
  directions) at gain (1 - a) gamma.
- psi_2(pi) = sum_b -(1 / gamma_b) log det J_b(pi) + pi' (C gamma Gamma)^-1 pi / 2 is the
  natural law's potential (:class:`~pinadapt.laws.natural.NaturalLaw`, its per-body rates
  gamma_b at share a of the gain) with a quadratic that caps its gain below C gamma Gamma
  (Gamma: Slotine-Li's own-unit gain). Without the cap the natural gain grows like J^2:
  the default payload of alex_psyonic_hands (8.7 kg on a 5.5 g thumb link, 1600 times its
  mass) made the sampled loop diverge within 0.15 s of its pick-up.

The gain is the sum H_1^-1 + H_2^-1 of the two parts' gains: Slotine-Li's where the
barrier is flat, and a part that follows each body's size, so that a body that grows
learns faster (the natural law's strength on arms whose payload is heavy against their
last link, e.g. ur10, sawyer, xarm7), without the natural law's gain distribution at the
start (its weakness on e.g. finger_edu, kinova). It is mirror descent on the infimal
convolution of psi_1 and psi_2, whose conjugate is the sum of theirs.

- **Consistency.** J_b(pi_hat) = J_b(pi_1) + J_b(pi_2), a sum of two positive definite
  matrices. Each part is the mirror descent grad psi_i(pi_i+) = grad psi_i(pi_i) + dt u
  in its dual form (:class:`~pinadapt.laws.barrier.DualMirror`), whose every step stays in
  J > 0, so the guarantee holds at any dt.
- **Tracking.** For any split pi* = pi_1* + pi_2* of the true parameters into two
  consistent parts (e.g. (1 - a) pi* and a pi*), V = sigma' M sigma / 2 + D_1(pi_1* ||
  pi_1) + D_2(pi_2* || pi_2) (D_i the Bregman divergence of psi_i) has dV/dt = -sigma' K
  sigma - sigma' Y (pi_hat - pi*) + (pi_1 - pi_1* + pi_2 - pi_2*)' u = -sigma' K sigma:
  Slotine-Li's argument, unchanged (friction's projection only lowers V).
- **Start.** pi_1 = (1 - a) pi_0 and pi_2 = a pi_0, consistent when pi_0 is (a body that
  is not is lifted in each part, as in the barrier law). Armature and friction follow the
  projected gradient in each part (>= 0 in each, so in the sum) at (1 - a) and a of the
  gain; entries of a regressor of their own the plain gradient.
- **Design.** The scenario sets each part's gain so that its rho_K alone is its share of
  the design margin ((1 - a) and a; :meth:`BarrierNaturalLaw.design_components` are the
  two laws it measures), then rescales gamma_ref so that the sum's rho_K is gamma x the
  margin (rho_K is subadditive in the gain, so the first step leaves it at most that).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np

from ..errors import InputError
from ..validation import positive_scalar
from . import pseudo_inertia as pseudo
from .barrier import BarrierLaw
from .law import AdaptationScaling, EstimationLaw, LawOption, checked_layout, register
from .natural import NaturalLaw, matched_rates


@register
class BarrierNaturalLaw(EstimationLaw):
    """The barrier law and a capped natural law in parallel (the module docstring).

    Args:
        gamma: positive scalar, times the designed gamma_ref (dimensionless).
        share: a in (0, 1), the natural part's share of the gain and of the prior
            (dimensionless). The default 0.1 met 1.2x Slotine-Li's error on every arm of
            the robot matrix's default scenario (the guide's Validation page, "Physical
            consistency").
        cap: C > 0, the natural part's gain stays below C gamma Gamma (dimensionless).
        barrier: epsilon of the barrier part (:class:`~pinadapt.laws.barrier.BarrierLaw`).
        unidentifiable: delta of the barrier part.

    """

    name = "barrier-natural"
    summary = (
        "the barrier law and a capped natural law in parallel (estimate = their sum): "
        "Slotine-Li's gains at the start, a gain that grows with a body that grows; "
        "physically consistent at every period; armature and friction >= 0"
    )
    options = (
        LawOption("gamma", 1.0, "1", "gain, times gamma_ref (own units)"),
        LawOption("share", 0.1, "1", "the natural part's share of the gain and of the prior"),
        LawOption("cap", 5.0, "1", "the natural part's gain stays below cap x Slotine-Li's"),
        LawOption("barrier", 1e-2, "1", "weight of the barrier part's log-det barrier"),
        LawOption(
            "unidentifiable", 1e-4, "1", "the barrier part's weight along what no torque sees"
        ),
    )
    physically_consistent = True

    def __init__(
        self,
        gamma: float = 1.0,
        share: float = 0.1,
        cap: float = 5.0,
        barrier: float = 1e-2,
        unidentifiable: float = 1e-4,
    ):
        self.gamma = positive_scalar(gamma, "barrier-natural law gamma")
        self.share = float(share)
        if not 0.0 < self.share < 1.0:
            raise InputError(f"barrier-natural law share must be in (0, 1), got {share!r}")
        self.cap = positive_scalar(cap, "barrier-natural law cap")
        # the barrier part checks its own options now rather than at reset
        BarrierLaw(barrier=barrier, unidentifiable=unidentifiable)
        self.barrier, self.unidentifiable = float(barrier), float(unidentifiable)
        #: Each part's gain factor from its own design (set by the scenario), dimensionless.
        self.factors = (1.0, 1.0)
        self._parts: tuple[BarrierLaw, CappedNaturalPart] | None = None

    def design_components(self) -> tuple[EstimationLaw, EstimationLaw]:
        """The two parts as laws of their own at the whole gain, whose rho_K the scenario
        measures for :meth:`designed`: the barrier law and the natural law (its leakage,
        which this law has not, does not change its gain).
        """
        return (
            BarrierLaw(barrier=self.barrier, unidentifiable=self.unidentifiable),
            NaturalLaw(),
        )

    def designed(self, factors: Sequence[float]) -> BarrierNaturalLaw:
        """A copy whose parts' gains are multiplied by ``factors`` (2,): the gamma_ref
        factors that put each of :meth:`design_components` at the design margin.
        """
        values = tuple(float(f) for f in factors)
        if len(values) != 2 or not all(np.isfinite(f) and f > 0 for f in values):
            raise InputError(f"barrier-natural law: two positive factors, got {factors!r}")
        law = copy.copy(self)
        law.factors = values
        law._parts = None
        return law

    def needs_scaling(self) -> bool:
        """True: its estimate is per body, which the scaling's layout says."""
        return True

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """Start each part from its share of ``initial`` (n,); needs ``scaling.layout``."""
        estimate, _ = checked_layout(self.name, initial, scaling)
        assert scaling is not None  # checked_layout refuses None
        a, (first_factor, second_factor) = self.share, self.factors
        first = BarrierLaw((1.0 - a) * self.gamma * first_factor, self.barrier, self.unidentifiable)
        first.reset((1.0 - a) * estimate, scaling)
        second = CappedNaturalPart(a * self.gamma * second_factor, self.cap * self.gamma)
        second.reset(a * estimate, scaling)
        self._parts = (first, second)
        self._publish(first.estimate + second.estimate)

    def update(self, u: np.ndarray, dt: float) -> None:
        """One mirror step of each part; the estimate is their sum."""
        first, second = self._checked_parts()
        first.update(u, dt)
        second.update(u, dt)
        self._publish(first.estimate + second.estimate)

    def uses_unidentifiable(self) -> bool:
        """Whether the barrier part moves along them more freely (delta < 1)."""
        return self.unidentifiable < 1.0

    def small_signal_gain(self) -> np.ndarray:
        """The sum of the parts' gains H_1^-1 + H_2^-1 at the current state, (n, n)."""
        first, second = self._checked_parts()
        return first.small_signal_gain() + second.small_signal_gain()

    def design_multiple(self) -> float:
        """gamma: the scenario rescales gamma_ref until the sum's rho_K is gamma x the
        design margin (after each part's own design, :meth:`design_components`).
        """
        return self.gamma

    def describe(self) -> str:
        """``"barrier-natural (gamma ..., share ..., cap ..., barrier ..., ...)"``."""
        return (
            f"{self.name} (gamma {self.gamma:g}, share {self.share:g}, cap {self.cap:g}, "
            f"barrier {self.barrier:g}, unidentifiable {self.unidentifiable:g}, parts "
            f"designed x{self.factors[0]:.3g} / x{self.factors[1]:.3g}, own units)"
        )

    def can_share(self, other: EstimationLaw) -> bool:
        """Another barrier-natural law with the same options and design."""
        return type(other) is BarrierNaturalLaw and _settings(other) == _settings(self)

    def _checked_parts(self) -> tuple[BarrierLaw, CappedNaturalPart]:
        if self._parts is None:
            raise InputError("barrier-natural law: reset it before use")
        return self._parts


class CappedNaturalPart(BarrierLaw):
    """The natural law's potential with a quadratic cap, psi_2 of :mod:`this module
    <pinadapt.laws.barrier_natural>`: the barrier law's mirror step with a weight per body
    and a diagonal quadratic, and its projected gradient for armature and friction.

    Args:
        gamma: the part's gain, times gamma_ref: its per-body rates gamma_b are the natural
            law's at this gamma (:func:`~pinadapt.laws.natural.matched_rates`), and its
            armature and friction gain is gamma Gamma.
        cap: the quadratic is (cap Gamma)^-1: the bodies' gain stays below cap Gamma.

    """

    name = "barrier-natural"

    def __init__(self, gamma: float, cap: float):
        super().__init__(gamma=gamma)  # its quadratic, and so N's weight, is replaced
        self.cap = cap

    def reset(self, initial: np.ndarray, scaling: AdaptationScaling | None = None) -> None:
        """The barrier law's start (bodies that are not consistent lifted), then the
        natural law's weights 1 / gamma_b and the cap's quadratic.
        """
        super().reset(initial, scaling)
        assert scaling is not None  # the barrier law's reset refuses None
        nb, start = self._layout.bodies, self._layout.other
        stop = start + 10 * nb
        bodies = self._estimate[start:stop].reshape(nb, 10)
        lifted = np.any(bodies != np.asarray(initial)[start:stop].reshape(nb, 10), 1)
        rate = self.gamma * scaling.reference
        body_scales = scaling.scales[start:stop].reshape(nb, 10)
        rates = matched_rates(pseudo.pseudo_inertia(bodies), body_scales, rate)
        self._weights = 1.0 / np.where(lifted, rate, rates)
        self._inverse_gain = 1.0 / (self.cap * self._gain[start:stop] / self.gamma)
        self._start_dual()


def _settings(law: BarrierNaturalLaw) -> tuple:
    return (law.gamma, law.share, law.cap, law.barrier, law.unidentifiable, law.factors)
