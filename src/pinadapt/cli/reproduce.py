"""``pinadapt reproduce``: the paper's 2-link study, Table 5 beside the printed numbers."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..errors import Interrupted
from ..studies.paper import PaperProtocol
from ..validation import output_folder
from .options import add_settings, given_settings


def add_parser(commands) -> argparse.ArgumentParser:
    """The ``reproduce`` sub-command's parser."""
    parser = commands.add_parser(
        "reproduce", help="the paper's 2-link study: Table 5 beside the printed numbers"
    )
    parser.add_argument("--out", type=Path, help="write metrics.json, .npz and PNGs here")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    add_settings(parser, PaperProtocol, only=("plant",))
    return parser


def main(args: argparse.Namespace) -> int:
    """Run both cases, print Table 5, write the files; 1 when a case stopped early.

    On another plant than the internal one (``--plant mujoco``), the internal plant's
    Table 5 is computed too and printed beside it (``internal_plant`` in metrics.json).
    """
    from ..output.files import write_outputs
    from ..output.paper_report import format_plants, format_table5, save_paper_figures
    from ..studies.paper import CASES, reproduce
    from ..studies.settings import with_changes

    if args.out is not None:
        output_folder(args.out)  # before the work: a run never ends unable to save
    start = time.perf_counter()
    protocol = with_changes(PaperProtocol(), given_settings(args, PaperProtocol))
    try:
        document, results = reproduce(protocol)
    except Interrupted as err:
        if args.out is not None and err.partial:
            finished = {
                "cases": {name: result.metrics() for name, result in err.partial.items()},
                "status": {name: result.status for name, result in err.partial.items()},
                "interrupted": str(err),
            }
            write_outputs(args.out, finished, err.partial)
            err = Interrupted(f"{err}; kept {len(err.partial)} run(s) in {args.out}")
        raise err from None
    print(format_table5(document))
    if protocol.plant != PaperProtocol().plant:
        internal, _ = reproduce(with_changes(protocol, {"plant": PaperProtocol().plant}))
        document["internal_plant"] = {"cases": internal["cases"], "status": internal["status"]}
        print()
        print(format_plants(document["cases"], internal["cases"], protocol.plant))
    for name, result in results.items():
        if not result.completed:
            print(f"{name}: {result.status}")
    if args.out is not None:
        write_outputs(args.out, document, {law: results[law] for law in CASES})
        print(f"\nwrote metrics.json and time series to {args.out}")
        if not args.no_figures:
            save_paper_figures(results, args.out, protocol)
            print(f"wrote figures to {args.out}")
    print(f"wall time {time.perf_counter() - start:.2f} s")
    return 0 if all(r.completed for r in results.values()) else 1
