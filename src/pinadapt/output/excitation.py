"""Files of an exported excitation: excitation.csv, excitation.npz and excitation.json."""

from __future__ import annotations

import io
import json
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..atomic import atomic_file

if TYPE_CHECKING:
    from ..studies.excitation import ExcitationSettings, ExportedExcitation


def write_excitation(
    motion: ExportedExcitation,
    joints: list[str],
    settings: ExcitationSettings,
    out: Path,
    held: dict[str, float],
) -> list[Path]:
    """Write the motion as excitation.csv (header ``t,q:<joint>,...,dq:<joint>,...,
    ddq:<joint>,...``), excitation.npz (t, q, dq, ddq, joints) and excitation.json (the
    settings, the condition number, the share of each limit used), each whole or not at all.
    """
    out.mkdir(parents=True, exist_ok=True)
    header = ["t"] + [f"{kind}:{j}" for kind in ("q", "dq", "ddq") for j in joints]
    table = np.column_stack((motion.t, motion.q, motion.dq, motion.ddq))
    paths = [out / "excitation.csv", out / "excitation.npz", out / "excitation.json"]
    with atomic_file(paths[0], "w") as file:
        file.write(",".join(header) + "\n")
        np.savetxt(file, table, delimiter=",", fmt="%.17g")
    buffer = io.BytesIO()
    np.savez(buffer, t=motion.t, q=motion.q, dq=motion.dq, ddq=motion.ddq, joints=np.array(joints))
    with atomic_file(paths[1]) as file:
        file.write(buffer.getvalue())
    document = {
        "joints": joints,
        "held_joints": held,
        "settings": asdict(settings),
        "samples": len(motion.t),
        "condition_number": motion.condition_number,
        "limits_used": motion.limits,
        "start": motion.q[0].tolist(),
    }
    with atomic_file(paths[2], "w") as file:
        file.write(json.dumps(document, indent=2, allow_nan=False) + "\n")
    return paths
