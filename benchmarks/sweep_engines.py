"""Sweep throughput and parallel efficiency: the local process pool and a Dask LocalCluster
against the same runs one after another in this process.

    python benchmarks/sweep_engines.py [--robot ur5] [--runs 20] [--duration 3]
        [--workers 1 2] [--repeat 3] [--table sweep-engines]

The grid is the default scenario on ``--robot`` (payload masses x noise seeds, the
exponential law), each run ``--duration`` s of simulated time. The reference is the same
sweep run in this process (``workers=1``: no pool), after a warm-up run. For each backend
and worker count: the wall time, runs per second, the parallel efficiency (reference wall /
(workers x wall)) and what it loses: the start-up (from the call to the moment the first
run started in a worker: processes, imports, robot load), the runs' own time in the
workers against this process's (two processes on two cores share caches and memory) and
the bytes pickled per task. The load average is printed since a shared machine's other
jobs change every number.
"""

from __future__ import annotations

import argparse
import os
import pickle
import time

import tables

from pinadapt.studies.executors import chunks, run_sweep
from pinadapt.studies.sweep import grid, simulate_case


def measure(cases, repeat: int, **options) -> dict:
    """The median by wall time of ``repeat`` sweeps (a shared machine's noise)."""
    runs = sorted((sweep(cases, **options) for _ in range(repeat)), key=lambda m: m["wall"])
    return runs[len(runs) // 2]


def sweep(cases, **options) -> dict:
    """Wall [s], the first run's start after the call [s] and the runs' mean own time [s]."""
    finished: list[tuple[float, dict]] = []
    start = time.perf_counter()
    rows = run_sweep(
        cases,
        progress=False,
        on_row=lambda i, row: finished.append((time.perf_counter(), row)),
        **options,
    )
    wall = time.perf_counter() - start
    # the first task's rows arrive together: its runs started after the start-up
    first_done = min(t for t, _ in finished)
    first_task = sum(row["wall_time_s"] for t, row in finished if t - first_done < 1e-3)
    return {
        "wall": wall,
        "startup": first_done - first_task - start,
        "run": sum(row["wall_time_s"] for row in rows) / len(rows),
        "completed": sum(row["status"] == "completed" for row in rows),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="ur5")
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--duration", type=float, default=3.0)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--repeat", type=int, default=3, help="sweeps per row (the median)")
    parser.add_argument("--table", help="write the table into docs/tables/NAME.md")
    args = parser.parse_args()
    seeds = max(1, args.runs // 5)
    cases = grid(
        robot=args.robot,
        law="exponential",
        payload_mass=[0.0, 0.5, 1.0, 1.5, 2.0],
        noise_position=1e-4,
        seed=list(range(seeds)),
        duration=args.duration,
    )
    n = len(cases)
    simulate_case(cases[0])  # warm-up: imports, the robot's cache
    reference = measure(cases, args.repeat, workers=1)
    print(f"{n} runs of {args.duration:g} s on {args.robot}: {reference['wall']:.2f} s here")
    lines = [
        "| backend | workers | wall [s] | runs/s | efficiency | start-up [s] | run in a worker "
        "[s] | bytes per task | load average |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        f"| this process (reference) | 1 | {reference['wall']:.2f} | {n / reference['wall']:.2f} "
        f"| 1 | 0 | {reference['run']:.3f} | 0 | {os.getloadavg()[0]:.1f} |",
    ]
    print("\n".join(lines), flush=True)
    last = max(args.workers)
    old_size = -(-n // (4 * last))  # the default before equal tasks: ceil(n / 4 workers)
    runs = [("process pool", {}, w) for w in args.workers]
    runs += [
        (
            f"process pool, {old_size} cases per task (former default)",
            {"chunk_size": old_size},
            last,
        )
    ]
    runs += [("Dask LocalCluster", {"dask": "local"}, w) for w in args.workers]
    for backend, options, workers in runs:
        got = measure(cases, args.repeat, workers=workers, **options)
        assert got["completed"] == n, f"{backend}: {got['completed']} of {n} runs completed"
        tasks = chunks(list(enumerate(cases)), workers, options.get("chunk_size"))
        sent = sum(len(pickle.dumps(task)) for task in tasks) / len(tasks)
        efficiency = reference["wall"] / (workers * got["wall"])
        lines.append(
            f"| {backend} | {workers} | {got['wall']:.2f} | {n / got['wall']:.2f} | "
            f"{efficiency:.2f} | {got['startup']:.2f} | {got['run']:.3f} | {sent:.0f} | "
            f"{os.getloadavg()[0]:.1f} |"
        )
        print(lines[-1], flush=True)
    note = (
        f"{n} runs of the default scenario on {args.robot}, {args.duration:g} s simulated "
        f"each; the median of {args.repeat} sweeps per row; efficiency = the reference's "
        "wall / (workers x wall); start-up: from the call to the start of the first run in "
        "a worker; run in a worker: a run's own mean time there."
    )
    if args.table:
        tables.write_table(args.table, "\n".join(lines), tables.invoked(), note)


if __name__ == "__main__":
    main()
