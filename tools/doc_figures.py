"""The figures of the user guide's "Reading the outputs" page, drawn by the commands a user
runs, into docs/_generated/ (``make docs`` runs this first; about a minute).

    python tools/doc_figures.py

Each folder under docs/_generated/ is one command's ``--out``: reproduce, run (UR5, three
laws), sweep (the paper's gains), identify (the simulated study, 5 s) and identify-log (a
simulated 20 s log of UR5, identified with ``--log``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the command runs (pinadapt.cli)

import contextlib
import io
import shutil
import sys
import tempfile
import warnings
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "docs" / "_generated"


def pinadapt(*args: str, cwd: Path | None = None) -> str:
    """Run one pinadapt command in this process, quietly; returns what it printed; stops
    on a failure.
    """
    from pinadapt.cli import main

    printed = io.StringIO()
    quiet = contextlib.redirect_stdout(printed), contextlib.redirect_stderr(io.StringIO())
    here = Path.cwd()
    with warnings.catch_warnings(), quiet[0], quiet[1]:
        warnings.simplefilter("ignore")
        os.chdir(cwd or here)  # the folder names it prints are the command's own
        try:
            code = main(list(args))
        finally:
            os.chdir(here)
    if code != 0:
        raise SystemExit(f"pinadapt {' '.join(args)} exited with {code}")
    return printed.getvalue()


def ur5_log(path: Path) -> Path:
    """A simulated 20 s log of UR5 following its exported excitation (the messy timing and
    noise of :mod:`pinadapt.studies.synthetic_log`).
    """
    import numpy as np

    import pinadapt as pa
    from pinadapt.logs import write_log
    from pinadapt.studies.excitation import ExcitationSettings, export_excitation
    from pinadapt.studies.synthetic_log import LogNoise, simulated_log

    robot = pa.load_robot("ur5")
    motion = export_excitation(robot, ExcitationSettings(duration=20.0))
    log = simulated_log(
        robot, motion.trajectory, 20.0, lambda dq: 0.5 * dq + np.tanh(dq), LogNoise()
    )
    return write_log(log, path)


def main() -> int:
    """Draw every figure into :data:`OUT`, emptied first."""
    shutil.rmtree(OUT, ignore_errors=True)
    OUT.mkdir(parents=True)
    pinadapt("reproduce", "--out", "reproduce", cwd=OUT)
    console = pinadapt("run", "--robot", "ur5", "--duration", "3", "--out", "run", cwd=OUT)
    (OUT / "run" / "console.txt").write_text(console)
    pinadapt("sweep", "--K", "10,30,105", "--Lambda", "5,20,110", "--workers", "1",
             "--out", str(OUT / "sweep"))  # fmt: skip
    pinadapt("identify", "--robot", "ur5", "--duration", "5", "--out", str(OUT / "identify"))
    with tempfile.TemporaryDirectory() as tmp:
        log = ur5_log(Path(tmp) / "ur5.npz")
        pinadapt(
            "identify", "--robot", "ur5", "--log", str(log), "--out", str(OUT / "identify-log")
        )
    print(f"wrote the guide's figures into {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
