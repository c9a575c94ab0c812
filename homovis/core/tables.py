"""Markdown tables of result rows: what the report and the experiments print."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np


def format_cell(value: object) -> str:
    """A table cell: 4 significant digits, scientific notation outside [1e-3, 1e5).

    Parameters
    ----------
    value : object

    Returns
    -------
    str
    """
    if isinstance(value, float | np.floating):
        number = float(value)
        if number == 0 or 1e-3 <= abs(number) < 1e5:
            return f"{number:.4g}"
        return f"{number:.3e}"
    return str(value)


def markdown_table(rows: Iterable[dict]) -> str:
    """Rows as a Markdown table, columns in order of first appearance.

    Parameters
    ----------
    rows : iterable of dict

    Returns
    -------
    str
    """
    rows = list(rows)
    names = list(dict.fromkeys(key for row in rows for key in row))
    lines = ["| " + " | ".join(names) + " |", "|" + "---|" * len(names)]
    lines += [
        "| " + " | ".join(format_cell(row.get(name, "")) for name in names) + " |" for row in rows
    ]
    return "\n".join(lines)
