"""Whether a run's estimates stay physical and how far they move, from the recorded series
(vectorised after the run, nothing inside the control loop).

- ``pseudo_inertia_eigenvalue`` (N, nbodies): the smallest eigenvalue of each body's
  estimated pseudo-inertia J [kg m^2, lengths in m]; a body is consistent at a sample when
  it is >= 0 (J >= 0: positive mass, triangle inequalities; 0 for massless frames), up to
  a rounding tolerance of 1e-12 times the body's largest eigenvalue.
- ``relative_parameter_change`` (N,): ``max_i |theta_i(t) - theta_i(0)| / l_i`` over every
  estimated parameter, l_i its own scale
  (:meth:`~pinadapt.controller.AdaptiveController.parameter_scales`): 1 = a change of one
  body's own mass, moment or inertia.
"""

from __future__ import annotations

import numpy as np

from ..controller import AdaptiveController
from ..laws.pseudo_inertia import pseudo_inertia

#: Rounding tolerance of the consistency test, relative to the body's largest eigenvalue.
TOLERANCE = 1e-12


def diagnostics(
    controller: AdaptiveController, parameters: np.ndarray, friction: np.ndarray
) -> dict[str, np.ndarray]:
    """The two diagnostic series of a run from its estimates (N, p) and (N, 2 nv)."""
    layout = controller.parameter_layout()
    if len(parameters) == 0:  # a run that stopped before its first sample
        return {
            "pseudo_inertia_eigenvalue": np.zeros((0, layout.bodies)),
            "relative_parameter_change": np.zeros(0),
        }
    bodies = parameters[:, layout.other : layout.other + 10 * layout.bodies]
    values = np.linalg.eigvalsh(pseudo_inertia(bodies.reshape(len(bodies), -1, 10)))
    smallest = values[..., 0]
    tolerance = TOLERANCE * np.abs(values).max(axis=-1)
    smallest = np.where(np.abs(smallest) <= tolerance, 0.0, smallest)
    theta = np.hstack((parameters, friction))
    change = np.abs(theta - theta[:1]) / controller.parameter_scales()
    return {
        "pseudo_inertia_eigenvalue": smallest,
        "relative_parameter_change": change.max(axis=1) if change.size else np.zeros(len(theta)),
    }


def consistent_fraction(eigenvalues: np.ndarray) -> float:
    """The fraction of samples at which every body's smallest eigenvalue is >= 0."""
    if len(eigenvalues) == 0:
        return 1.0
    return float(np.mean(np.all(eigenvalues >= 0.0, axis=1)))
