"""Text tables of measures: ours beside the paper's printed values (Table 5)."""

from __future__ import annotations

from ..sim.metrics import MEASURES

LABELS = {
    "max_abs_error": "max |q~| [rad]",
    "error_norm_sampled": "2-norm of sampled q~",
    "error_rms": "RMS of q~ [rad]",
    "effort_norm_sampled": "2-norm of sampled tau",
}


def _number(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{value:.4g}" if abs(value) < 1e4 else f"{value:.4e}"


def format_comparison(
    ours: dict[str, dict],
    printed: dict[str, dict] | None = None,
    title: str = "",
    label: str = "ours",
) -> str:
    """A text table: one row per measure and joint, for each case our value (and the
    printed one, where ``printed`` has it).

    Args:
        ours: {case name: metrics dict} (lists per joint, see :func:`pinadapt.sim.metrics.summary`).
        printed: {case name: metrics dict} of printed values, or None.
        label: put after each case's name in the header, ``""`` for none.

    """
    printed = printed or {}
    header = ["measure", "joint"]
    for case in ours:
        header.append(f"{case} ({label})" if label else case)
        if case in printed:
            header.append(f"{case} (paper)")
    rows = []
    for measure in MEASURES:
        joints = len(next(iter(ours.values()))[measure])
        for joint in range(joints):
            row = [LABELS[measure] if joint == 0 else "", str(joint + 1)]
            for case, metrics in ours.items():
                row.append(_number(metrics[measure][joint]))
                if case in printed:
                    value = printed[case].get(measure)
                    row.append(_number(value[joint] if value else None))
            rows.append(row)
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    lines = [title] if title else []
    lines.append("  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)))
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(lines)
