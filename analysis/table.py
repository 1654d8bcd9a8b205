"""The comparison table: a row per controller, a column per declared metric (:mod:`.metrics`).

The same cells serve the terminal (:func:`format_table`), the Markdown report and the HTML
report, so the three never disagree.
"""

from __future__ import annotations

from typing import Any

from .metrics import MetricRegistry, default_metrics

__all__ = ["TABLE_NOTE", "table_columns", "table_cells", "format_table"]


TABLE_NOTE = (
    "Psi NRMSE / skill: the estimate at t_k against the mean of Psi over [t_k-1, t_k] (skill: per-leg std as unit,"
    " a constant scores about 1); raw: against the sample of Psi at t_k; '-': no estimator, or no perturbation to estimate"
)


def table_columns(registry: MetricRegistry | None = None) -> tuple[tuple[str, int], ...]:
    """Columns of the comparison table, ``(heading, width)``: the controller, then each declared metric's."""
    reg = registry if registry is not None else default_metrics
    return (("controller", 10),) + tuple((m.header, m.width) for m in reg.columns())  # type: ignore[misc]


def table_cells(
    metrics_by_name: dict[str, dict[str, Any]], registry: MetricRegistry | None = None
) -> tuple[list[list[str]], list[str]]:
    """The table's rows as text cells (one row per controller, :func:`table_columns`) and its footnotes."""
    reg = registry if registry is not None else default_metrics
    rows, notes = [], [TABLE_NOTE]
    for name, m in metrics_by_name.items():
        stopped = m.get("status", "completed") != "completed"
        rows.append([name + (" *" if stopped else "")] + [metric.format(m) for metric in reg.columns()])
        if stopped:
            notes.append(f"* {name} stopped at t = {m['failed_at_s']:.2f} s: {m['failure']} (metrics up to there)")
    return rows, notes


def format_table(metrics_by_name: dict[str, dict[str, Any]], registry: MetricRegistry | None = None) -> str:
    """A fixed-width table, a row per controller."""
    rows, notes = table_cells(metrics_by_name, registry)
    cols = table_columns(registry)
    first = max([cols[0][1]] + [len(cells[0].removesuffix(" *")) for cells in rows])
    columns = ((cols[0][0], first),) + cols[1:]  # the name column fits the longest name
    head = " ".join(f"{h:<{w}}" if i == 0 else f"{h:>{w}}" for i, (h, w) in enumerate(columns))
    lines = [head, "-" * len(head)]
    for cells in rows:
        name = cells[0].removesuffix(" *")
        text = " ".join(f"{name:<{w}}" if i == 0 else f"{c:>{w}}" for i, (c, (_, w)) in enumerate(zip(cells, columns)))
        lines.append(text + ("  *" if cells[0].endswith(" *") else ""))
    return "\n".join(lines + notes)
