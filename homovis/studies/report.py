"""Writing what a study produced: its figures, CSV files and its section of report.md.

A study returns ``Section`` objects (plain data: a title, a paragraph, the rows of its table,
figures, time series, other files); ``write_section`` is the one place that turns them into
files, so every table in the report is the same data as its CSV.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

from matplotlib.figure import Figure

from homovis.core.tables import markdown_table
from homovis.sim.simulation import SimulationResult

FIGURE_DPI = 110
SeriesRun = tuple[str, SimulationResult, int]  # (label, result, run index)


@dataclass
class Section:
    """One section of the report and the files behind it.

    Parameters
    ----------
    title : str
        Its heading.
    text : str
        What it shows and how it was run (Markdown).
    rows : list of dict
        The report's table.
    csv_name : str, optional
        Where ``rows`` are written as CSV.
    figures : dict
        File name -> matplotlib figure.
    series : dict
        File name -> runs written as long-format time series.
    extra_rows : dict
        Other CSV files: file name -> rows.
    files : dict
        Other text files: relative path -> text.
    """

    title: str
    text: str
    rows: list[dict] = field(default_factory=list)  # the report's table
    csv_name: str | None = None  # where ``rows`` are written as CSV
    figures: dict[str, Figure] = field(default_factory=dict)  # file name -> figure
    series: dict[str, list[SeriesRun]] = field(default_factory=dict)  # file name -> runs
    extra_rows: dict[str, list[dict]] = field(default_factory=dict)  # other CSV files
    files: dict[str, str] = field(default_factory=dict)  # other text files, relative paths


def write_section(out: Path, section: Section) -> str:
    """Write a section's files.

    Parameters
    ----------
    out : pathlib.Path
        The output folder.
    section : Section

    Returns
    -------
    str
        Its Markdown for report.md.
    """
    for name, figure in section.figures.items():
        figure.savefig(out / name, dpi=FIGURE_DPI)
    for name, runs in section.series.items():
        write_series(out / name, runs)
    if section.csv_name:
        write_rows(out / section.csv_name, section.rows)
    for name, rows in section.extra_rows.items():
        write_rows(out / name, rows)
    for name, text in section.files.items():
        path = out / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    body = [f"## {section.title}", "", section.text.strip(), ""]
    if section.rows:
        body += [markdown_table(section.rows), ""]
    return "\n".join(body)


SERIES_COLUMNS = (
    "run",
    "t_s",
    "x_m",
    "z_m",
    "phi_deg",
    "v_m_per_s",
    "omega_deg_per_s",
    "h13_px",
    "h33",
    "h13_d_px",
    "h33_d",
    "status",
)


def write_series(path: Path, runs: list[SeriesRun]) -> None:
    """Long-format time series, one block of rows per (label, result, run index).

    Parameters
    ----------
    path : pathlib.Path
    runs : list of tuple
        (label, SimulationResult, run index).
    """
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(SERIES_COLUMNS)
        for label, result, i in runs:
            for k, t in enumerate(result.t):
                x, z, phi = result.pose[k, i]
                writer.writerow(
                    [
                        label,
                        f"{t:.3f}",
                        f"{x:.6f}",
                        f"{z:.6f}",
                        f"{math.degrees(phi):.6f}",
                        f"{result.v[k, i]:.6f}",
                        f"{math.degrees(result.omega[k, i]):.6f}",
                        f"{result.h13[k, i]:.6f}",
                        f"{result.h33[k, i]:.8f}",
                        f"{result.h13_d[k, i]:.6f}",
                        f"{result.h33_d[k, i]:.8f}",
                        int(result.status[k, i]),
                    ]
                )


def write_rows(path: Path, rows: list[dict]) -> None:
    """Rows as CSV, columns in order of first appearance.

    Parameters
    ----------
    path : pathlib.Path
    rows : list of dict
    """
    names = list(dict.fromkeys(key for row in rows for key in row))
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=names)
        writer.writeheader()
        writer.writerows(rows)
