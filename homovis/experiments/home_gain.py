"""What the home phase's bearing gain kappa of ``extended`` trades.

The home phase steers the heading to (1 + kappa) phi_t, so the bearing decays as |z|^kappa
(``derivation/extended.py``) and a run reaches the final phase's depth ``z_final`` with a
heading of about (1 + kappa) phi_t(z_final).  When that heading still makes |h13| >=
``h13_final`` the run arrives misaligned: near the axis it aligns there (the align phase),
farther out it crosses and homes again.  A larger kappa aligns earlier, but the speed that
keeps the heading reference's rate within omega_f, v_cap <= omega_f rho / (1 + kappa), slows
the last metres in proportion.  This experiment measures both sides on the wide-basin grids
with headings -45..45 deg: with exact measurements, the runs that enter a phase more than
twice, the median path and final error; the final errors of the comparison's noise runs from
the Fig. 4 start (sigma 0.3 px, 20 seeds, DLT); with images (sigma 0.5 px, 10 % wrong matches,
robust estimator), the starts behind the target that converge within the runs' 150 s.

Run: ``python -m homovis.experiments.home_gain [--kappa K ...] [--no-image]`` (about 40 s a
value of kappa with images, 7 s without, on a 2-core machine).
"""

from __future__ import annotations

import argparse

import numpy as np
from tqdm.auto import tqdm

from homovis.controllers.extended import ExtendedControl
from homovis.core.tables import markdown_table
from homovis.experiments.wide_basin import BasinRuns, basin_runs, merge, noise_seeds, summary_row

KAPPAS = (1.0, 1.5, 2.0, 3.0)
EXACT_GRIDS = ("ahead ±45°", "behind ±45°")
IMAGE_GRID = "behind ±45°"


def gain_runs(kappa: float, measurement: str, grids: tuple[str, ...], step: int = 1) -> BasinRuns:
    """``extended`` with home gain ``kappa`` on ``grids`` (every ``step``-th start), merged.

    Parameters
    ----------
    kappa : float
        The home phase's bearing gain [-].
    measurement : str
        ``exact`` or ``image``.
    grids : tuple of str
        Names of ``homovis.experiments.wide_basin.GRIDS``.
    step : int
        Every ``step``-th start.

    Returns
    -------
    BasinRuns
    """
    control = ExtendedControl(kappa=kappa)
    return merge([basin_runs(g, "extended", measurement, step, control=control) for g in grids])


def gain_row(kappa: float, image: bool = True) -> dict[str, object]:
    """The trade-off of one kappa (module docstring).

    Parameters
    ----------
    kappa : float
        [-].
    image : bool
        Also the image runs behind the target.

    Returns
    -------
    dict
    """
    exact = gain_runs(kappa, "exact", EXACT_GRIDS)
    summary = summary_row(exact)
    errors = exact.final_position_error_m[exact.in_view]
    row: dict[str, object] = {
        "kappa": kappa,
        "exact_in_view": summary["in_view_starts"],
        "exact_converged": summary["converged"],
        "phase_entered_over_twice": summary["phase_entered_over_twice"],
        "median_path_m": round(float(summary["median_path_m"]), 2),  # type: ignore[arg-type]
        "median_final_error_cm": round(100 * float(np.median(errors)), 2),
        "max_final_error_cm": round(100 * float(errors.max()), 2),
    }
    noisy = noise_seeds(control=ExtendedControl(kappa=kappa))  # sigma 0.3 px, 20 seeds
    row["noise_median_cm"] = round(100 * float(np.median(noisy)), 2)
    row["noise_max_cm"] = round(100 * float(noisy.max()), 2)
    if image:
        behind = summary_row(gain_runs(kappa, "image", (IMAGE_GRID,)))
        row["image_behind_converged"] = f"{behind['converged']} of {behind['in_view_starts']}"
    return row


def main(argv: list[str] | None = None) -> None:
    """Print one row per kappa.

    Parameters
    ----------
    argv : list of str, optional
        The command line (default ``sys.argv[1:]``): ``--kappa``, ``--no-image``.
    """
    parser = argparse.ArgumentParser(prog="python -m homovis.experiments.home_gain")
    parser.add_argument("--kappa", nargs="+", type=float, default=list(KAPPAS))
    parser.add_argument("--no-image", action="store_true", help="exact measurements only")
    arguments = parser.parse_args(argv)
    for kappa in arguments.kappa:
        ExtendedControl(kappa=kappa)  # a bad value is refused before anything runs
    rows = [
        gain_row(kappa, not arguments.no_image) for kappa in tqdm(arguments.kappa, desc="kappa")
    ]
    print(markdown_table(rows))


if __name__ == "__main__":
    main()
