"""Why one scalar Gamma cannot serve every robot, and what own units change.

    python benchmarks/critical_gain.py [--robots two_link,ur5,...] [--duration 1.5]

For each robot, the default scenario (K(q) = 100 M(q), Lambda = 20, motion inside the
limits, no payload) with the Slotine-Li law: the largest Gamma of a log grid (factors of
sqrt(10)) that still completes, once in SI units (Gamma = scalar) and once in each
parameter's own unit (gamma times the designed reference, whose rho_K is 0.05 at gamma 1),
with the adaptation margin rho_K at that gain.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np
import tables

import pinadapt
from pinadapt.laws import SlotineLiLaw
from pinadapt.studies.scenario import Scenario, simulate_scenario

GRID = 10.0 ** np.arange(-5.0, 4.01, 0.5)


def critical(robot, units: str, duration: float) -> tuple[float, float]:
    """(largest completing gain of GRID, its rho_K); nan when even the smallest fails."""
    scenario = Scenario(duration=duration, payload_mass=0.0, adaptation_margin=0.05)
    best = (np.nan, np.nan)
    for gain in GRID:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            results, settings = simulate_scenario(
                robot, {"law": SlotineLiLaw(float(gain), units=units)}, scenario
            )
        if not results["law"].completed:
            break
        best = (float(gain), settings["margins"]["law"]["rho_K"])
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", default="two_link,ur5,ur10,panda,kinova,xarm7,z1,baxter")
    parser.add_argument("--duration", type=float, default=1.5)
    parser.add_argument("--table", help="write the table into docs/tables/NAME.md")
    args = parser.parse_args()
    lines = [
        "| robot | critical Gamma, SI | its rho_K | critical gamma, own units | its rho_K |",
        "|---|---|---|---|---|",
    ]
    print("\n".join(lines))
    for name in args.robots.split(","):
        robot = pinadapt.load_robot(name)
        si, si_rho = critical(robot, "si", args.duration)
        own, own_rho = critical(robot, "own", args.duration)
        lines.append(f"| {name} | {si:.3g} | {si_rho:.3g} | {own:.3g} | {own_rho:.3g} |")
        print(lines[-1], flush=True)
    if args.table:
        tables.write_table(args.table, "\n".join(lines), tables.invoked())


if __name__ == "__main__":
    main()
