"""``pinadapt check``: the sampled-loop margins of the default gains along the planned
motion, before anything runs.
"""

from __future__ import annotations

import argparse

from ..studies.scenario import Scenario
from .options import add_law_arguments, add_settings, given_settings, laws_from


def add_parser(commands) -> argparse.ArgumentParser:
    """The ``check`` sub-command's parser: the options of ``pinadapt run``."""
    parser = commands.add_parser(
        "check", help="sampled-loop margins (rho_K, mu) of a run's gains, before it runs"
    )
    parser.add_argument(
        "--robot", required=True, help="URDF path, example-robot-data name, two_link"
    )
    add_law_arguments(parser, default="exponential,slotine-li")
    add_settings(parser, Scenario)
    return parser


def main(args: argparse.Namespace) -> int:
    """Print each law's margins, the joint and parameter that limit them, and the motion's
    fit into the joint limits; 1 when a margin is exceeded.
    """
    from ..controller.margins import MU_LIMIT, RHO_LIMIT
    from ..model import load_robot
    from ..studies.scenario import build_controllers, build_scenario, scenario_margins
    from ..studies.settings import with_changes

    robot = load_robot(args.robot)
    scenario = with_changes(Scenario(), given_settings(args, Scenario))
    laws = laws_from(args, default="exponential,slotine-li")
    parts = build_scenario(robot, scenario)
    controllers = build_controllers(laws, parts)
    margins = scenario_margins(controllers, parts, scenario)
    print(f"{robot!r}, dt = {scenario.dt:g} s, {scenario.trajectory} for {scenario.duration:g} s")
    print(f"K = {parts.settings['K']}, gain reference {parts.scaling.reference:.4g} (own units)")
    lowered = parts.settings["lowered_gains"]
    if lowered:
        print(
            "gains lowered (columns far above the rest of the margin): "
            + ", ".join(f"{name} x {weight:.3g}" for name, weight in lowered.items())
        )
    limits = parts.settings["limits"]
    print("motion: " + (limits if isinstance(limits, str) else "; ".join(limits)))
    exceeded = False
    for label, margin in margins.items():
        rho = "n/a" if margin.rho_K is None else f"{margin.rho_K:.3g}"
        print(
            f"{label}: rho_K = {rho} (< {RHO_LIMIT:g}; at t = {margin.rho_time:.3g} s, joint "
            f"{margin.rho_joint}, parameter {margin.rho_parameter}), mu = {margin.mu:.3g} "
            f"(< {MU_LIMIT:g}; at t = {margin.mu_time:.3g} s, joint {margin.mu_joint})"
        )
        for line in margin.advice():
            print(f"  {line}")
        exceeded |= not margin.ok
    return 1 if exceeded else 0
