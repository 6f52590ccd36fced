"""Result: the time series of one closed-loop run, and whether it ran to the end."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import write_bytes
from ..errors import Interrupted

#: The arrays of a Result, in the order they are written to .npz.
SERIES = (
    "t",
    "q",
    "dq",
    "q_des",
    "dq_des",
    "error",
    "tau",
    "tau_applied",
    "parameter_estimate",
    "friction_estimate",
)
#: Series derived from the estimates after the run (:mod:`pinadapt.sim.consistency`);
#: written to .npz when present.
DIAGNOSTICS = ("pseudo_inertia_eigenvalue", "relative_parameter_change")
#: Convergence diagnostics (:mod:`pinadapt.sim.convergence`); written to .npz when present.
CONVERGENCE = ("relative_error_base", "prediction_error", "excitation_time", "excitation")


@dataclass
class Result:
    """Samples at t = 0, dt, ..., T (N + 1 rows) of one run; fewer when it stopped early.

    Attributes:
        t: (N+1,) [s]. q, q_des: (N+1, nq). dq, dq_des: (N+1, nv).
        error: q_des - q in the tangent space (``pinocchio.difference``), (N+1, nv).
        tau: commanded torque (N+1, nv) [N m]; tau_applied: after torque limits.
        parameter_estimate: pi_hat used at each sample (N+1, p).
        friction_estimate: beta_hat used at each sample (N+1, 2 nv).
        pseudo_inertia_eigenvalue: smallest eigenvalue of each body's estimated
            pseudo-inertia (N+1, nbodies) [kg m^2]; >= 0 when consistent. None if not computed.
        relative_parameter_change: ``max_i |theta_i - theta_i(0)| / l_i`` (N+1,); None if not
            computed (see :mod:`pinadapt.sim.consistency`).
        relative_error_base: ||pi_b_hat - pi_b|| / ||pi_b|| against the plant (N+1,);
            prediction_error: ||tau_f - W theta_hat|| (N+1,) [N m]; excitation_time (M,)
            [s] and excitation (M,) [s]: the windowed excitation level. None if not computed
            or undefined for the law's parametrisation (:mod:`pinadapt.sim.convergence`).
        completed: True when the run reached its duration.
        message: why it stopped early ("" when completed).
        stopped_at: simulated time [s] of the failure, or None.
        interrupted: True when it stopped because the user pressed Ctrl-C.
        info: what was run: robot, law, gains, dt, duration, parameter names.

    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_des: np.ndarray
    dq_des: np.ndarray
    error: np.ndarray
    tau: np.ndarray
    tau_applied: np.ndarray
    parameter_estimate: np.ndarray
    friction_estimate: np.ndarray
    pseudo_inertia_eigenvalue: np.ndarray | None = None
    relative_parameter_change: np.ndarray | None = None
    relative_error_base: np.ndarray | None = None
    prediction_error: np.ndarray | None = None
    excitation_time: np.ndarray | None = None
    excitation: np.ndarray | None = None
    completed: bool = True
    message: str = ""
    stopped_at: float | None = None
    interrupted: bool = False
    info: dict = field(default_factory=dict)

    @property
    def status(self) -> str:
        """``"completed"``, or ``"stopped at t = ... s: <why>"``."""
        if self.completed:
            return "completed"
        return f"stopped at t = {self.stopped_at:.6g} s: {self.message}"

    def stopped_by_ctrl_c(self) -> Result:
        """The run as Ctrl-C leaves it once its periods are done, in the diagnostics computed
        after them: ``interrupted``, without the convergence diagnostics; a completed run
        counts as stopped at its last sample, one that stopped earlier keeps its reason.
        """
        without: dict[str, Any] = dict.fromkeys(CONVERGENCE)
        if not self.completed:
            return replace(self, **without, interrupted=True)
        return replace(
            self,
            **without,
            completed=False,
            message=Interrupted().reason,  # interrupted (Ctrl-C), or terminated (SIGTERM)
            stopped_at=float(self.t[-1]),
            interrupted=True,
        )

    def metrics(self) -> dict[str, list[float | None] | float | None]:
        """The paper's measures of this run (see :func:`pinadapt.sim.metrics.summary`); None
        where a measure is undefined (no sample, a single one) or overflows.
        """
        from .metrics import summary

        return summary(self)

    def to_npz(self, path: str | Path) -> Path:
        """Write every series plus ``status`` and ``info`` (JSON) to ``path`` (.npz)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {name: getattr(self, name) for name in SERIES}
        optional = DIAGNOSTICS + CONVERGENCE
        arrays |= {n: getattr(self, n) for n in optional if getattr(self, n) is not None}
        meta = {
            "completed": self.completed,
            "message": self.message,
            "stopped_at": self.stopped_at,
            "interrupted": self.interrupted,
            "info": self.info,
        }
        buffer = io.BytesIO()
        meta_text = np.array(json.dumps(meta, allow_nan=False))
        np.savez_compressed(buffer, **arrays, meta=meta_text)
        return write_bytes(path, buffer.getvalue())

    @classmethod
    def from_npz(cls, path: str | Path) -> Result:
        """Read a file written by :meth:`to_npz`."""
        with np.load(path) as data:
            arrays = {name: data[name] for name in SERIES}
            arrays |= {name: data[name] for name in DIAGNOSTICS + CONVERGENCE if name in data}
            meta = json.loads(str(data["meta"]))
        return cls(**arrays, **meta)
