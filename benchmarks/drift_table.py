"""The drift study's table: each law's largest relative parameter change up to given times
and its fraction of physically consistent samples, read from the series a drift run wrote.

    pinadapt run --robot two_link --drift --law slotine-li --law exponential --law leak \
        --law dead-zone --law projection --law natural --law leak:base=exponential --out DIR
    python benchmarks/drift_table.py DIR [DIR ...] [--times 15,30,45,60]

One markdown row per law, one column pair per DIR (its robot); a law that stopped early
shows where it stopped.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import tables

from pinadapt.output.files import file_stem


def law_rows(folder: Path, times: list[float]) -> tuple[str, dict[str, str]]:
    """(robot, {law: "change at each time / consistent fraction"}) of one drift run, the
    laws as the run named them (its metrics.json), in its order, without ``none``.
    """
    cells, robot = {}, folder.name
    labels = json.loads((folder / "metrics.json").read_text())["cases"]
    for label in (name for name in labels if name != "none"):
        data = np.load(folder / f"timeseries-{file_stem(label)}.npz")
        meta = json.loads(str(data["meta"]))
        robot = meta["info"]["robot"]
        t, change = data["t"], data["relative_parameter_change"]
        eigen = data["pseudo_inertia_eigenvalue"]
        upto = [f"{change[t <= s].max():.3g}" if t[-1] >= s else "-" for s in times]
        consistent = float(np.mean(np.all(eigen > 0, axis=1))) if eigen.size else 1.0
        stopped = "" if meta["completed"] else f" (stopped at {t[-1]:.3g} s)"
        cells[label] = f"{' / '.join(upto)}{stopped} | {100 * consistent:.3g} %"
    return robot, cells


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", type=Path, nargs="+")
    parser.add_argument("--times", default="15,30,45,60", help="comma-separated times [s]")
    parser.add_argument("--table", help="write the table into docs/tables/NAME.md")
    args = parser.parse_args()
    times = [float(x) for x in args.times.split(",")]
    runs = [law_rows(folder, times) for folder in args.folders]
    when = "/".join(f"{s:g}" for s in times)
    header = "| law | " + " | ".join(f"{robot} change {when} s | consistent" for robot, _ in runs)
    lines = [header + " |", "|---" * (1 + 2 * len(runs)) + "|"]
    for law in runs[0][1]:
        row = " | ".join(cells.get(law, "- | -") for _, cells in runs)
        lines.append(f"| {law} | {row} |")
    print("\n".join(lines))
    if args.table:
        tables.write_table(args.table, "\n".join(lines), tables.invoked())


if __name__ == "__main__":
    main()
