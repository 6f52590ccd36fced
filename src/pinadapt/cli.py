"""The ``pinadapt`` command: ``reproduce``, ``run``, ``sweep``, ``robots``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .errors import PinadaptError


def _robots(args: argparse.Namespace) -> int:
    from .robot import load_robot
    from .robot_files import robot_names

    names = robot_names()
    if not args.details:
        print("\n".join(names))
        return 0
    for name in names:
        try:
            robot = load_robot(name)
        except PinadaptError as err:
            print(f"{name:28s} cannot be loaded: {err}")
            continue
        print(
            f"{name:28s} nq={robot.nq:<3d} nv={robot.nv:<3d} parameters={robot.n_parameters:<4d}"
            f" armature={'yes' if robot.slotine_li.with_armature else 'no'}"
        )
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from .paper_study import format_table5, reproduce, save_paper_figures

    start = time.perf_counter()
    document, results = reproduce(args.out, figures=False)
    print(format_table5(document))
    for name, result in results.items():
        if not result.completed:
            print(f"{name}: {result.status}")
    if args.out is not None:
        print(f"\nwrote metrics.json and time series to {args.out}")
        if not args.no_figures:
            save_paper_figures(results, args.out)
            print(f"wrote figures to {args.out}")
    print(f"wall time {time.perf_counter() - start:.2f} s")
    return 0 if all(r.completed for r in results.values()) else 1


def _run(args: argparse.Namespace) -> int:
    import json

    from .laws import SlotineLiLaw
    from .report import format_comparison, write_outputs
    from .robot import load_robot
    from .scenario import Scenario, run

    robot = load_robot(args.robot)
    scenario = Scenario(
        duration=args.duration,
        dt=args.dt,
        trajectory=args.trajectory,
        amplitude=args.amplitude,
        K=args.K,
        Lambda=args.Lambda,
        payload_mass=args.payload_mass,
        payload_time=args.payload_time,
        payload_link=args.payload_link,
        friction=args.friction,
        viscous=args.viscous,
        coulomb=args.coulomb,
        mass_scale=args.mass_scale,
        noise_position=args.noise_position,
        noise_velocity=args.noise_velocity,
        seed=args.seed,
        torque_limit=args.torque_limit,
    )
    laws = [
        SlotineLiLaw(args.gamma) if law == "slotine-li" else law
        for law in args.law or ["exponential"]
    ]
    results, settings = run(robot, laws, scenario, adapt_friction=not args.no_friction_adaptation)
    metrics = {name: result.metrics() for name, result in results.items()}
    shown = {k: settings[k] for k in _SHOWN}
    if args.K is None:
        shown["K"] = f"{scenario.K_bandwidth:g} M(q0)"
    print(f"{robot!r}: {json.dumps(shown)}")
    print(format_comparison(metrics, None, f"{robot.name}, {scenario.duration:g} s"))
    for name, result in results.items():
        print(f"{name}: {result.info['controller']}; {result.status}")
    if args.out is not None:
        document = {
            "cases": metrics,
            "scenario": settings,
            "status": {n: r.status for n, r in results.items()},
        }
        write_outputs(args.out, document, results)
        print(f"wrote metrics.json and time series to {args.out}")
        if not args.no_figures:
            from .plots import save_figures

            save_figures(results, args.out)
            print(f"wrote figures to {args.out}")
    if args.html is not None:
        from .viz import export_html

        export_html(robot, next(iter(results.values())), args.html)
        print(f"wrote {args.html}")
    return 0 if all(r.completed for r in results.values()) else 1


def _sweep(args: argparse.Namespace) -> int:
    from .sweep import grid, summary_figure, sweep, write_csv

    values = {
        "law": args.law or ["exponential", "slotine-li"],
        "K": args.K,
        "Lambda": args.Lambda,
        "payload_mass": args.payload_mass,
        "friction_scale": args.friction_scale,
        "mass_scale": args.mass_scale,
        "noise_position": args.noise_position,
        "seed": list(range(args.seeds)),
        "duration": args.duration,
        "robot": args.robot,
    }
    cases = grid(**{k: v for k, v in values.items() if v is not None})
    start = time.perf_counter()
    rows = sweep(cases, workers=args.workers, progress=not args.no_progress)
    elapsed = time.perf_counter() - start
    table = write_csv(rows, args.out / "sweep.csv")
    figure = args.out / "sweep.png"
    summary_figure(rows).savefig(figure, dpi=110)
    stopped = [r for r in rows if r["status"] != "completed"]
    print(
        f"{len(rows)} runs in {elapsed:.1f} s ({len(stopped)} stopped early); "
        f"wrote {table} and {figure}"
    )
    return 0


_SHOWN = (
    "trajectory",
    "K",
    "Lambda",
    "payload_mass",
    "payload_time",
    "payload_link",
    "viscous",
    "coulomb",
    "friction",
    "mass_scale",
)


def _numbers(text: str):
    """A scalar or a comma-separated list of numbers."""
    values = [float(v) for v in text.split(",")]
    return values[0] if len(values) == 1 else values


def _list(text: str) -> list[float]:
    """A comma-separated list of numbers."""
    return [float(v) for v in text.split(",")]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``pinadapt`` command."""
    parser = argparse.ArgumentParser(
        prog="pinadapt", description="Adaptive control of robot manipulators on Pinocchio."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    robots = commands.add_parser("robots", help="list the robot names load_robot accepts")
    robots.add_argument("--details", action="store_true", help="load each and print its sizes")
    robots.set_defaults(run=_robots)

    reproduce = commands.add_parser(
        "reproduce", help="the paper's 2-link study: Table 5 beside the printed numbers"
    )
    reproduce.add_argument("--out", type=Path, help="write metrics.json, .npz and PNGs here")
    reproduce.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    reproduce.set_defaults(run=_reproduce)

    run = commands.add_parser("run", help="the default tracking scenario on any robot")
    run.add_argument("--robot", required=True, help="URDF path, example-robot-data name, two_link")
    run.add_argument(
        "--law",
        action="append",
        choices=["exponential", "slotine-li", "none"],
        help="estimation law; repeat to compare (default exponential)",
    )
    run.add_argument("--duration", type=float, default=5.0, help="[s] (default 5)")
    run.add_argument("--dt", type=float, default=1e-3, help="control period [s] (default 1e-3)")
    run.add_argument("--trajectory", choices=["excitation", "quintic"], default="excitation")
    run.add_argument("--amplitude", type=float, default=0.5, help="joint excursion [rad]")
    run.add_argument("--K", type=_numbers, help="gain K: number or list (default 100 M(q0))")
    run.add_argument("--Lambda", type=_numbers, default=20.0, help="gain Lambda (default 20)")
    run.add_argument("--payload-mass", type=float, help="[kg] (default 20%% of robot mass)")
    run.add_argument("--payload-time", type=float, help="[s] (default duration / 3)")
    run.add_argument("--payload-link", help="link or frame (default last revolute link)")
    run.add_argument(
        "--friction",
        choices=["scaled", "urdf"],
        default="scaled",
        help="true friction: 0.5 M_ii viscous, 1.0 M_ii Coulomb (default), "
        "or the URDF's <dynamics>",
    )
    run.add_argument("--viscous", type=_numbers, help="true Fv, overrides --friction")
    run.add_argument("--coulomb", type=_numbers, help="true Fc, overrides --friction")
    run.add_argument(
        "--gamma",
        type=float,
        default=1.0,
        help="Gamma of the slotine-li law (default 1; the exponential law has no gain)",
    )
    run.add_argument(
        "--mass-scale",
        type=float,
        default=1.0,
        help="true inertias = model's times this (parameter mismatch)",
    )
    run.add_argument("--noise-position", type=float, default=0.0, help="uniform noise [rad]")
    run.add_argument("--noise-velocity", type=float, default=0.0, help="uniform noise [rad/s]")
    run.add_argument("--seed", type=int, default=0, help="noise seed")
    run.add_argument("--torque-limit", choices=["urdf"], help="clip torques to URDF efforts")
    run.add_argument("--no-friction-adaptation", action="store_true")
    run.add_argument("--out", type=Path, help="write metrics.json, .npz and PNGs here")
    run.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    run.add_argument(
        "--html",
        type=Path,
        help="write the first law's run as a standalone MeshCat page (extra viz)",
    )
    run.set_defaults(run=_run)

    sweep = commands.add_parser(
        "sweep", help="many runs in parallel (gains, payloads, friction, seeds): one CSV, one PNG"
    )
    sweep.add_argument("--robot", help="default: the paper's study on two_link")
    sweep.add_argument(
        "--law",
        action="append",
        choices=["exponential", "slotine-li", "none"],
        help="repeat for several (default exponential and slotine-li)",
    )
    sweep.add_argument("--K", type=_list, help="comma-separated values of K")
    sweep.add_argument("--Lambda", type=_list, help="comma-separated values of Lambda")
    sweep.add_argument("--payload-mass", type=_list, help="comma-separated masses [kg]")
    sweep.add_argument("--friction-scale", type=_list, help="true friction times these")
    sweep.add_argument("--mass-scale", type=_list, help="true inertias times these")
    sweep.add_argument("--noise-position", type=_list, help="uniform noise amplitudes [rad]")
    sweep.add_argument("--seeds", type=int, default=1, help="noise seeds per case (Monte Carlo)")
    sweep.add_argument("--duration", type=float, help="[s] (default: the study's own)")
    sweep.add_argument("--workers", type=int, help="processes (default: all cores)")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.add_argument("--out", type=Path, default=Path("sweep"), help="folder (default sweep/)")
    sweep.set_defaults(run=_sweep)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (errors print one line, status 2)."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except PinadaptError as err:
        print(f"pinadapt: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
