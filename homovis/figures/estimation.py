"""Figures of the vision front end's accuracy."""

from __future__ import annotations

from matplotlib.figure import Figure

from homovis.experiments.estimation import EstimatorComparison

LABELS = {"dlt": "general DLT (8 dof)", "planar": "planar-motion DLT (6 dof)"}
STYLES = {"dlt": "o-", "planar": "s--"}
QUANTITIES = (("h13", "RMS error of $h_{13}$ [px]"), ("h33", "RMS error of $h_{33}$ [-]"))


def constrained_vs_general_figure(study: EstimatorComparison) -> Figure:
    """RMS error of h13 and h33 against pixel noise (top) and against the number of plane points.

    Parameters
    ----------
    study : EstimatorComparison

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(10, 7), layout="constrained")
    axes = figure.subplots(2, 2)
    for column, (quantity, label) in enumerate(QUANTITIES):
        for estimator in LABELS:
            noise = [r for r in study.by_noise if r.estimator == estimator]
            axes[0, column].plot(
                [r.sigma_px for r in noise],
                [r.rms[quantity] for r in noise],
                STYLES[estimator],
                label=LABELS[estimator],
            )
            count = [(n, r) for n, r in study.by_point_count if r.estimator == estimator]
            axes[1, column].plot(
                [n for n, _ in count],
                [r.rms[quantity] for _, r in count],
                STYLES[estimator],
                label=LABELS[estimator],
            )
        axes[0, column].set_xlabel(r"image noise $\sigma$ [px]")
        axes[0, column].set_title(f"{study.plane_points} plane points")
        axes[1, column].set_xlabel("plane points")
        axes[1, column].set_xscale("log")
        axes[1, column].set_title(rf"$\sigma$ = {study.count_sigma_px:g} px")
        for row in range(2):
            axes[row, column].set_ylabel(label)
            axes[row, column].grid(True, alpha=0.3)
    axes[0, 0].legend()
    trials = study.by_noise[0].trials
    figure.suptitle(
        f"Homography estimators at the start (-5 m, -15 m, 5°), {trials} trials per point"
    )
    return figure
