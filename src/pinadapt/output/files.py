"""Files of a study: metrics.json, one .npz per run, and the CSV table of a sweep."""

from __future__ import annotations

import csv
import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path


def file_stem(label: str) -> str:
    """``label`` (a law name or spec such as ``slotine-li:gamma=0.1``) as a portable file
    name part: letters, digits, ``.``, ``_`` and ``-``; anything else becomes ``_``.
    """
    return re.sub(r"[^A-Za-z0-9._-]", "_", label)


def write_outputs(out: Path, document: dict, results: dict) -> list[Path]:
    """Write ``metrics.json`` (``document``, strict JSON: a NaN or infinity in it is a bug
    and raises ValueError) and ``timeseries-<name>.npz`` for each result.
    """
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "metrics.json"]
    text = json.dumps(document, indent=2, allow_nan=False) + "\n"
    written[0].write_text(text)
    for name, result in results.items():
        written.append(result.to_npz(out / f"timeseries-{file_stem(name)}.npz"))
    return written


def write_csv(rows: Sequence[Mapping], path: Path) -> Path:
    """All rows in one CSV table (columns: the union of the rows' keys, first-seen order)."""
    columns = list(dict.fromkeys(key for row in rows for key in row))
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    return path
