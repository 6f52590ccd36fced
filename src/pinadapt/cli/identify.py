"""``pinadapt identify``: a robot's inertia and friction from its own log (``--log``), or
the simulated study: an optimised excitation, learnt online and offline.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..errors import InputError
from ..studies.identify import IdentificationSettings
from ..studies.log_identification import LogIdentificationSettings
from .options import add_settings, given_settings

EPILOG = """examples:
  pinadapt identify --robot panda --log franka.npz --out ident
      identify a Panda from its log (the last 30 %% held out), write ident/identified.urdf
  pinadapt identify --robot arm.urdf --log run.csv --friction viscous-coulomb --out ident
  pinadapt identify --robot ur5 --out study      the simulated study (no --log)

a .csv log has the header t, q:<joint>, dq:<joint>, tau:<joint> (dq optional); an .npz
has arrays t, q, tau, dq (optional) and joints."""


def hold_value(text: str) -> tuple[str, float]:
    """``JOINT=VALUE`` as (joint, value)."""
    joint, equals, value = text.partition("=")
    try:
        if not equals or not joint:
            raise ValueError
        return joint, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--hold takes JOINT=VALUE, got {text!r}") from None


def add_parser(commands) -> argparse.ArgumentParser:
    """The ``identify`` sub-command's parser."""
    parser = commands.add_parser(
        "identify",
        help="identify a robot from its log (--log), or the simulated identification study",
        description="Identify a robot's inertial parameters and friction from the log it "
        "wrote (--log), physically consistent, and write the model back as a URDF; without "
        "--log, the simulated study of the adaptive laws' convergence.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--robot", required=True, help="URDF path, example-robot-data name, two_link"
    )
    parser.add_argument("--out", type=Path, help="write the results here")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    from_log = parser.add_argument_group("from a log (--log)")
    from_log.add_argument("--log", type=Path, help="the robot's log, .npz or .csv (see below)")
    from_log.add_argument(
        "--hold",
        type=hold_value,
        action="append",
        metavar="JOINT=VALUE",
        help="position [rad or m] of a joint the log does not name (default its q0)",
    )
    add_settings(from_log, LogIdentificationSettings)
    simulated = parser.add_argument_group("the simulated study (without --log)")
    add_settings(simulated, IdentificationSettings)
    return parser


def main(args: argparse.Namespace) -> int:
    """Identify from the log, or run the simulated study; print the result, write files."""
    from ..validation import output_folder

    log_settings = given_settings(args, LogIdentificationSettings)
    study_settings = given_settings(args, IdentificationSettings)
    if args.log is not None and study_settings:
        raise InputError(
            f"{', '.join('--' + n.replace('_', '-') for n in study_settings)}: options of the "
            "simulated study, which --log does not run"
        )
    if args.log is None and (log_settings or args.hold):
        given = [*("--" + n.replace("_", "-") for n in log_settings)] + (
            ["--hold"] if args.hold else []
        )
        raise InputError(f"{', '.join(given)}: options of an identification from a log (--log)")
    if args.out is not None:
        output_folder(args.out)  # before the work: a study never ends unable to save
    if args.log is not None:
        return from_log(args, log_settings)
    return simulated_study(args, study_settings)


def from_log(args: argparse.Namespace, given: dict) -> int:
    """``identify --log``: read, identify, print the held-out errors, write the files."""
    from ..logs import read_log
    from ..model import load_robot
    from ..studies.log_identification import identify_log
    from ..studies.settings import with_changes

    start = time.perf_counter()
    settings = with_changes(LogIdentificationSettings(), given)
    log = read_log(args.log)
    robot = load_robot(args.robot)
    study = identify_log(robot, log, settings, dict(args.hold or []))
    summary = study.summary()
    pre = summary["preprocessing"]
    condition = summary["condition_number"]
    print(
        f"{study.robot!r} from {args.log}: {log.samples} samples at {pre['rate']:.4g} Hz, "
        f"low-pass {settings.cutoff:g} Hz, friction {settings.friction}; "
        f"{summary['base_parameter_count']} base parameters, condition number "
        + ("inf" if condition is None else f"{condition:.4g}")
    )
    if not summary["fit"]["converged"]:
        print(
            "the consistent fit stopped before it proved its optimum (its step limit or double "
            "precision): the model is consistent, maybe not optimal"
        )
    if summary["unidentified"]:
        print(f"not identified by the data (held near the URDF): {summary['unidentified']}")
    if summary["validation"]["rms_torque"] is not None:
        count = summary["validation"]["samples"]
        print(f"RMS torque error on the held-out {settings.validate:.0%} ({count} samples):")
        keys = ("validation", "urdf_model", "least_squares", "nominal")
        print(f"{'joint':<24} {'identified':>11} {'as URDF':>11} {'least sq.':>11} {'URDF':>11}")
        for j, name in enumerate(summary["joints"]):
            row = [summary[key]["rms_torque"][j] for key in keys]
            print(f"{name:<24} " + " ".join(f"{v:>11.4g}" for v in row))
    consistent = (
        "every link physically consistent"
        if summary["physically_consistent"]
        else ("NOT physically consistent")
    )
    inconsistent = summary["least_squares"]["inconsistent_bodies"]
    print(
        f"identified: {consistent}; plain least squares: "
        + (f"inconsistent bodies {inconsistent}" if inconsistent else "consistent")
    )
    if args.out is not None:
        from ..output.identified import write_identification

        written = write_identification(study, args.out, figures=not args.no_figures)
        print(f"wrote {', '.join(p.name for p in written)} to {args.out}")
    print(f"wall time {time.perf_counter() - start:.1f} s")
    return 0


def simulated_study(args: argparse.Namespace, given: dict) -> int:
    """Run the simulated study, print the errors, write the files; 1 when a run stopped."""
    from ..model import load_robot
    from ..output.files import write_outputs
    from ..studies.identify import identify
    from ..studies.settings import with_changes

    start = time.perf_counter()
    robot = load_robot(args.robot)
    settings = with_changes(IdentificationSettings(), given)
    study = identify(robot, settings)
    summary = study.summary()
    print(
        f"{robot!r}: {summary['base_parameter_count']} base parameters, excitation condition "
        f"number {summary['condition_number']:.4g}, {settings.duration:g} s, mass scale "
        f"{settings.mass_scale:g}"
    )
    print(f"{'method':<15} {'base error':>11} {'friction error':>15}  status")
    for method, entry in summary["methods"].items():
        print(
            f"{method:<15} {entry['relative_error_base']:>11.4%} "
            f"{entry['relative_error_friction']:>15.4%}  {entry.get('status', 'offline')}"
        )
    if args.out is not None:
        write_outputs(args.out, summary, study.results)
        (args.out / "metrics.json").rename(args.out / "identification.json")
        print(f"wrote identification.json and time series to {args.out}")
        if not args.no_figures:
            from ..output.convergence import save_identification_figures

            save_identification_figures(study, args.out)
            print(f"wrote figures to {args.out}")
    print(f"wall time {time.perf_counter() - start:.1f} s")
    return 0 if all(r.completed for r in study.results.values()) else 1
