"""V (eq. 12) and dV/dt (eq. 13) along continuous closed loops, with where V increases."""

from __future__ import annotations

from matplotlib.figure import Figure

from homovis.sim.casadi_loop import V_DOT_TOLERANCE, ContinuousResult


def lyapunov_figure(
    runs: dict[str, ContinuousResult], switch_times_s: tuple[float, float] = (40.0, 80.0)
) -> Figure:
    """One column per run: V against time (top) and dV/dt (bottom), increases shaded red.

    Parameters
    ----------
    runs : dict
        Label -> ContinuousResult.
    switch_times_s : tuple of float
        (T1, T2) [s], marked.

    Returns
    -------
    matplotlib.figure.Figure
    """
    figure = Figure(figsize=(4.6 * len(runs), 6.5), layout="constrained")
    axes = figure.subplots(2, len(runs), squeeze=False, sharex="col")
    for column, (label, result) in enumerate(runs.items()):
        top, bottom = axes[0, column], axes[1, column]
        top.semilogy(result.t, result.V)
        bottom.plot(result.t, result.V_dot, lw=1)
        bottom.axhline(0, color="k", lw=0.8)
        increasing = result.V_dot > V_DOT_TOLERANCE
        for ax in (top, bottom):
            ax.fill_between(
                result.t,
                0,
                1,
                where=increasing,
                color="tab:red",
                alpha=0.2,
                transform=ax.get_xaxis_transform(),
                label="dV/dt > 0",
            )
            for switch in switch_times_s:
                ax.axvline(switch, color="k", ls=":", lw=0.8)
            ax.grid(True, alpha=0.3)
        top.set_title(label, fontsize=10)
        top.set_ylabel("V  (m² and rad² summed)")
        bottom.set_ylabel("dV/dt  [1/s]")
        bottom.set_xlabel("t [s]")
        if result.failure:
            bottom.text(
                0.02, 0.04, result.failure, transform=bottom.transAxes, fontsize=7, color="tab:red"
            )
    axes[0, 0].legend(fontsize=8)
    figure.suptitle("Lyapunov function along the continuous exact loop (dotted: T1, T2)")
    return figure
