"""Where the cases of a sweep run: in this process or in a pool of local processes."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from concurrent.futures import ProcessPoolExecutor

from ..errors import MissingExtraError
from .sweep import check_case, simulate_case


def run_sweep(
    cases: Iterable[Mapping], workers: int | None = None, progress: bool = True
) -> list[dict]:
    """Run every case, ``workers`` processes at a time (default: the cores), in order.

    Args:
        cases: dicts of settings (see :func:`~pinadapt.studies.sweep.grid`).
        workers: processes; 1 runs in this process.
        progress: show a tqdm progress bar (extra ``sweep``).

    Returns:
        One row per case, in the order of ``cases``.

    """
    cases = [dict(c) for c in cases]
    for case in cases:
        check_case(case)
    workers = workers or os.cpu_count() or 1
    bar = _progress_bar(len(cases)) if progress else None
    rows: list[dict] = []
    try:
        if workers == 1:
            for case in cases:
                rows.append(simulate_case(case))
                if bar is not None:
                    bar.update()
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                for row in pool.map(simulate_case, cases):
                    rows.append(row)
                    if bar is not None:
                        bar.update()
    finally:
        if bar is not None:
            bar.close()
    return rows


def _progress_bar(total: int):
    try:
        from tqdm import tqdm
    except ImportError as err:
        raise MissingExtraError(
            "tqdm", "sweep", "or run without a progress bar: --no-progress"
        ) from err
    return tqdm(total=total, unit="run", desc="sweep")
