"""Sweep throughput: in this process, on the local process pool, on a Dask LocalCluster.

    python benchmarks/sweep_engines.py [--runs 200] [--duration 1] [--workers 2]

The grid is the default scenario on two_link (payload masses x noise seeds, one law), each
run ``--duration`` s of simulated time. Prints runs per second for each backend, whole
sweep (start-up included) and after the first row (steady state), and the load average,
since a shared machine's other jobs change every number.
"""

from __future__ import annotations

import argparse
import os
import time

import tables

from pinadapt.studies.executors import run_sweep
from pinadapt.studies.sweep import grid


def measure(cases, **options) -> tuple[float, float]:
    """(runs/s over the whole sweep, runs/s from the first finished row to the last)."""
    stamps: list[float] = []
    start = time.perf_counter()
    run_sweep(
        cases, progress=False, on_row=lambda i, r: stamps.append(time.perf_counter()), **options
    )
    total = time.perf_counter() - start
    steady = (len(stamps) - 1) / (stamps[-1] - stamps[0]) if len(stamps) > 1 else float("nan")
    return len(cases) / total, steady


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--duration", type=float, default=1.0)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--table", help="write the table into docs/tables/NAME.md")
    args = parser.parse_args()
    seeds = max(1, args.runs // 5)
    cases = grid(
        robot="two_link",
        law="exponential",
        payload_mass=[0.0, 1.0, 2.0, 3.0, 4.0],
        noise_position=1e-4,
        seed=list(range(seeds)),
        duration=args.duration,
    )
    print(f"{len(cases)} runs of {args.duration:g} s, {args.workers} workers")
    backends = {
        "this process": {"workers": 1},
        "process pool": {"workers": args.workers},
        "dask LocalCluster": {"workers": args.workers, "dask": "local"},
        "dask LocalCluster, 1 run per task": {
            "workers": args.workers,
            "dask": "local",
            "chunk_size": 1,
        },
    }
    lines = [
        "| backend | runs/s (whole sweep) | runs/s (steady) | load average |",
        "|---|---|---|---|",
    ]
    print("\n".join(lines))
    for name, options in backends.items():
        whole, steady = measure(cases, **options)
        lines.append(f"| {name} | {whole:.3g} | {steady:.3g} | {os.getloadavg()[0]:.1f} |")
        print(lines[-1], flush=True)
    if args.table:
        tables.write_table(args.table, "\n".join(lines), tables.invoked())


if __name__ == "__main__":
    main()
