"""Figures of the Section V sweeps: Fig. 4(h), Fig. 5, Fig. 6 (final errors against a parameter)."""

from __future__ import annotations

from matplotlib.figure import Figure

from homovis.experiments.sensitivity import SWEEPS
from homovis.sim.sweeps import PointSummary

STYLES = {"published": ("o-", "tab:blue"), "rederived": ("s--", "tab:orange")}
# The value each sweep's parameter has when nothing is wrong (drawn as a dotted line).
NOMINAL = {
    "focal_length": 6.0,
    "principal_point": 0.0,
    "plane_distance": 15.0,
    "plane_normal": -0.69,
}


def sweep_figure(summaries: list[PointSummary], sweeps: tuple[str, ...], title: str) -> Figure:
    """One column per sweep; final position error (top) and orientation error (bottom).

    Lines are medians over the seeds, shaded bands reach the 90th percentile.

    Parameters
    ----------
    summaries : list of PointSummary
    sweeps : tuple of str
        The sweeps to show, one column each.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(5.2 * len(sweeps), 7), layout="constrained")
    axes = figure.subplots(2, len(sweeps), squeeze=False)
    for column, sweep in enumerate(sweeps):
        for law, (style, color) in STYLES.items():
            chosen = sorted(
                (
                    s
                    for s in summaries
                    if s.point.sweep == sweep and s.point.settings.controller.name == law
                ),
                key=lambda s: s.point.value,
            )
            if not chosen:
                continue
            values = [s.point.value for s in chosen]
            for row, (median, p90) in enumerate(
                (
                    ([s.median_position_m for s in chosen], [s.p90_position_m for s in chosen]),
                    (
                        [s.median_orientation_deg for s in chosen],
                        [s.p90_orientation_deg for s in chosen],
                    ),
                )
            ):
                ax = axes[row, column]
                ax.plot(values, median, style, color=color, label=f"{law} (median)")
                ax.fill_between(
                    values, median, p90, color=color, alpha=0.2, label=f"{law} (to 90th pct.)"
                )
        seeds = max((s.point.seeds for s in summaries if s.point.sweep == sweep), default=0)
        for row, ylabel in enumerate(("final position error [m]", "final orientation error [deg]")):
            ax = axes[row, column]
            ax.set_xlabel(SWEEPS[sweep][1].split(": ", 1)[1])
            ax.set_ylabel(ylabel)
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            if sweep in NOMINAL:
                ax.axvline(NOMINAL[sweep], color="k", ls=":", lw=1)
        axes[0, column].set_title(f"{seeds} seeds per point", fontsize=9)
    axes[0, 0].legend(fontsize=8)
    figure.suptitle(title)
    return figure
