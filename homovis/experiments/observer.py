"""The observer's noise model and its consistency (``homovis.sim.observer``).

``sensitivities`` measures the front end's error per pixel of noise at a distance from the
target, the table the filter's measurement noise is built from.  ``consistency`` runs the
closed loop on the filter from one start with several seeds, then replays each run's poses and
applied commands through a fresh filter (the same inputs give the same filter; ``noise_scale``
may change its noise model) and
returns per frame the normalized innovation squared (NIS) and, against the truth the
simulation knows, the normalized estimation error squared (NEES), with the two-sided 95 %
chi-squared bounds of their Monte-Carlo averages (Bar-Shalom, Li and Kirubarajan, *Estimation
with Applications to Tracking and Navigation*, 2001, Sec. 5.4).

Run: ``python -m homovis.experiments.observer`` (``--narrow``: the 40 deg camera's table;
``--consistency``: the consistency alone; ``--grid``: ``extended`` on the image grid at 1 and
2 px with 20 % wrong matches, with and without the filter; ``--gating``: how much of a loop the
filter gates out on the robust path, ``gating``).
"""

from __future__ import annotations

import sys
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.stats import chi2

from homovis.controllers.registry import make_controller
from homovis.core.validation import require_choice
from homovis.experiments.attraction import AHEAD, Attraction, attraction
from homovis.experiments.closed_loop import FIG4_START
from homovis.experiments.comparison import COMPARED, DURATION_S, IMAGE_GRID_STEP, grid_starts
from homovis.experiments.estimation import QUANTITIES, estimation_errors
from homovis.experiments.tracking import random_starts
from homovis.model.camera import Camera
from homovis.sim.observer import OBSERVERS, SENSITIVITY_DISTANCES_M, MeasurementFilter
from homovis.sim.simulation import (
    SimulationSettings,
    assumed_inverse_depth,
    measurement_source,
    simulate,
)

SENSITIVITY_NOISE_PX = {"current": 0.1, "target": 0.1, "both": 1.0}  # [px], ``sensitivities``
IMAGES = tuple(SENSITIVITY_NOISE_PX)


def sensitivities(
    distance_m: float, trials: int = 300, seed: int = 0, image: str = "current"
) -> dict[str, float]:
    """Standard deviation of each measured quantity's error per pixel of noise, at a distance
    from the target on the line x = -0.3 rho, heading 0.

    ``current`` and ``target`` put the noise in one image (the other exact) at 0.1 px, where
    the errors are first order and the epipoles reliable on every trial down to 0.5 m; ``both``
    in both images at 1 px, where the epipoles are not reliable nearer than 2 m (phi_t is then
    ill-conditioned, and phi the epipoles' or H's as the frame decides): the measurement the
    filter's phi and phi_t rows come from (``homovis.sim.observer``).

    Parameters
    ----------
    distance_m : float
        rho [m].
    trials : int
    seed : int
    image : str
        ``current``, ``target`` or ``both`` (``IMAGES``).

    Returns
    -------
    dict
        ``h13`` [px], ``h33`` [-], ``phi`` [rad], ``phi_t`` [rad], per pixel of noise.
    """
    require_choice("image", image, IMAGES)
    pose = (-0.3 * distance_m, -np.sqrt(1 - 0.09) * distance_m, 0.0)
    noisy = SENSITIVITY_NOISE_PX[image]
    current = 0.0 if image == "target" else noisy
    target = 0.0 if image == "current" else noisy
    errors = estimation_errors(
        pose, sigma_px=current, trials=trials, seed=seed, target_sigma_px=target
    )
    return {name: float(np.nanstd(errors[name])) / noisy for name in QUANTITIES}


def consistency(
    runs: int = 20,
    sigma_px: float = 0.3,
    noise_scale: float = 1.0,
    controller: str = "extended",
    duration_s: float | None = None,
) -> dict:
    """NIS and NEES of the filter along closed loops from Fig. 4's start (module docstring).

    Parameters
    ----------
    runs : int
        Monte-Carlo runs (seeds 0 .. runs - 1).
    sigma_px : float
        Image noise [px].
    noise_scale : float
        Factor on the replayed filter's measurement noise model.
    controller : str
        A registered controller.
    duration_s : float, optional
        Default: the controller's own.

    Returns
    -------
    dict
        ``t`` (K,) [s]; ``c_s`` (K, R) the closed loops' estimates of n_z / d and
        ``true_c_s`` [1/m]; ``nis``, ``nis_values`` (K, R) (NaN without an update),
        ``nees`` (K, R) against the filter's P and ``nees_with_target`` against its
        ``P_with_target`` (the target image's noise counted), the time-averaged
        ``nis_per_value``, ``nees_per_state`` and ``nees_with_target_per_state`` with their
        95 % bounds (``nis_bounds``, ...), and the per-frame ``nis_coverage``,
        ``nees_coverage``, ``nees_with_target_coverage`` (share of frames whose Monte-Carlo
        average is inside its bounds), ``final_error_m`` (R,).
    """
    chosen = make_controller(controller)
    settings = SimulationSettings(
        controller=chosen,
        sigma_px=sigma_px,
        observer="ekf",
        duration_s=duration_s or chosen.default_duration_s,
    )
    result = simulate(np.tile(np.asarray(FIG4_START), (runs, 1)), settings)
    nis, values, nees, nees_with_target = _replayed(result, settings, noise_scale)
    plane = result.scene.plane
    return {
        "t": result.t,
        "c_s": result.diagnostics["observer_c_s"],
        "true_c_s": plane.normal[2] / plane.d,
        "nis": nis,
        "nis_values": values,
        "nees": nees,
        **_averages("nis", nis, values),
        **_averages("nees", nees, np.where(np.isfinite(nees), 4, 0)),
        "nees_with_target": nees_with_target,
        **_averages("nees_with_target", nees_with_target, np.where(np.isfinite(nees), 4, 0)),
        "final_error_m": result.final_position_error_m,
    }


def _replayed(result, settings: SimulationSettings, noise_scale: float):
    """NIS, its number of values and NEES per frame (against P and against P_with_target),
    replaying the runs' inputs on the filter's NumPy path."""
    runs = result.pose.shape[1]
    source = measurement_source(settings, result.scene, result.seeds)
    controller = settings.controller
    c_s = assumed_inverse_depth(controller)
    filter_ = MeasurementFilter(
        runs,
        controller.alpha_x,
        c_s,
        settings.period_s,
        noise_scale,
        compiled=False,
        consider_target=True,
    )
    plane = result.scene.plane
    true_c = plane.normal[2] / plane.d
    shape = result.v.shape
    nis, values = np.full(shape, np.nan), np.zeros(shape, int)
    nees, nees_with_target = np.full(shape, np.nan), np.full(shape, np.nan)
    applied = (np.zeros(runs), np.zeros(runs))
    for k in range(shape[0]):
        filter_.step(source(result.pose[k], k), *applied)
        applied = (result.v[k], result.omega[k])
        nis[k] = filter_.nis
        values[k] = np.where(np.isfinite(filter_.nis), filter_.measured_count, 0)
        x, z, phi = result.pose[k].T
        truth = np.stack([true_c * x, true_c * z, phi, np.full(runs, true_c)], -1)
        error = filter_.state - truth
        started = filter_.started
        with_target = filter_.P_with_target
        assert with_target is not None  # the filter was built with consider_target=True
        for squared, covariance in ((nees, filter_.P), (nees_with_target, with_target)):
            inverse = np.linalg.inv(np.where(started[:, None, None], covariance, np.eye(4)))
            normalized = np.einsum("ri,rij,rj->r", error, inverse, error)
            squared[k] = np.where(started, normalized, np.nan)
    return nis, values, nees, nees_with_target


def _averages(name: str, squared: np.ndarray, values: np.ndarray) -> dict:
    """Time-averaged value per degree of freedom with its bounds, and per-frame coverage."""
    measured = values > 0
    total = float(values[measured].sum())
    average = float(np.nansum(np.where(measured, squared, 0.0)) / total)
    bounds = (chi2.ppf(0.025, total) / total, chi2.ppf(0.975, total) / total)
    frames = measured.all(axis=1)  # the frames every run updated
    per_frame = np.nansum(squared[frames], axis=1)
    dof = values[frames].sum(axis=1)
    low, high = chi2.ppf(0.025, dof), chi2.ppf(0.975, dof)
    coverage = float(np.mean((per_frame >= low) & (per_frame <= high))) if frames.any() else np.nan
    key = "per_value" if name == "nis" else "per_state"
    return {f"{name}_{key}": average, f"{name}_bounds": bounds, f"{name}_coverage": coverage}


def final_errors(
    controller: str,
    observer: str,
    sigma_px: float,
    wrong: float,
    estimator: str,
    runs: int = 20,
    starts: np.ndarray | None = None,
    seed: int = 0,
) -> np.ndarray:
    """Final position errors of closed loops from Fig. 4's start (seeds seed .. seed + runs - 1),
    or from ``starts``.

    Parameters
    ----------
    controller : str
        A registered controller (its own duration).
    observer : str
        ``none`` or ``ekf``.
    sigma_px : float
        Image noise [px].
    wrong : float
        Share of wrong matches [-].
    estimator : str
        The homography estimator.
    runs : int
        Runs from Fig. 4's start (without ``starts``).
    starts : numpy.ndarray, optional
        (R, 3) start poses instead.
    seed : int
        The first run's seed.

    Returns
    -------
    numpy.ndarray
        (runs,) [m].
    """
    chosen = make_controller(controller)
    settings = SimulationSettings(
        controller=chosen,
        sigma_px=sigma_px,
        outlier_fraction=wrong,
        estimator=estimator,
        observer=observer,
        seed=seed,
        duration_s=chosen.default_duration_s,
    )
    poses = np.tile(np.asarray(FIG4_START), (runs, 1)) if starts is None else starts
    return simulate(poses, settings).final_position_error_m


GATING_DURATION_S = 60.0  # the loops of ``gating``


def gating(sigma_px: float, wrong: float) -> dict[str, float]:
    """One closed loop of ``extended`` on the filter from Fig. 4's start (noise seed 0,
    ``GATING_DURATION_S``), image points through the robust estimator.

    Parameters
    ----------
    sigma_px : float
        Image noise [px].
    wrong : float
        Share of wrong matches [-].

    Returns
    -------
    dict
        ``median_nis`` over the frames updated [-], ``gated`` share of the frames [-] and
        ``final_m``, the final position error [m].
    """
    settings = SimulationSettings(
        controller=make_controller("extended"),
        sigma_px=sigma_px,
        outlier_fraction=wrong,
        estimator="robust",
        observer="ekf",
        duration_s=GATING_DURATION_S,
    )
    run = simulate(np.asarray(FIG4_START), settings)
    nis = np.asarray(run.diagnostics["observer_nis"], float)
    return {
        "median_nis": float(np.nanmedian(nis)),
        "gated": float(np.nanmean(np.asarray(run.diagnostics["observer_gated"], float))),
        "final_m": float(run.final_position_error_m[0]),
    }


def wrong_depth(controller: str, factor: float, observer: str, runs: int = 24) -> np.ndarray:
    """Which exact-measurement runs converge when the controller assumes the plane ``factor``
    times as far as it is (n_z / d off by 1 / factor), from random in-view starts
    (``homovis.experiments.tracking.random_starts``, seed 3).

    Parameters
    ----------
    controller : str
    factor : float
        Assumed d / true d [-].
    observer : str
    runs : int

    Returns
    -------
    numpy.ndarray of bool
        (runs,) converged (within 10 cm and 1 deg).
    """
    starts = random_starts(runs, seed=3)
    base: Any = make_controller(controller)  # a controller with an assumed plane (n_z, d)
    settings = SimulationSettings(
        controller=replace(base, d=base.d * factor),
        measurement="exact",
        observer=observer,
        duration_s=base.default_duration_s,
    )
    return simulate(starts, settings).converged


def grid_runs(
    controller: str, observer: str, sigma_px: float = 1.0, wrong: float = 0.2
) -> Attraction:
    """The comparison's image grid (every ``IMAGE_GRID_STEP``-th start, ahead and behind) run
    with images at ``sigma_px`` and ``wrong`` wrong matches through the robust estimator,
    150 s.

    Parameters
    ----------
    controller : str
    observer : str
    sigma_px : float
        [px].
    wrong : float
        [-].

    Returns
    -------
    Attraction
        Every start; ``in_view`` marks those counted, ``converged`` is 10 cm and 1 deg.
    """
    grid = grid_starts(IMAGE_GRID_STEP)
    changes = {
        "duration_s": DURATION_S,
        "estimator": "robust",
        "outlier_fraction": wrong,
        "observer": observer,
    }
    return attraction(grid, controller, "image", sigma_px, changes=changes)


def grid_summary(runs: Attraction) -> dict[str, float]:
    """Share converged and median final position errors of a grid's in-view starts.

    Parameters
    ----------
    runs : Attraction

    Returns
    -------
    dict
        ``converged`` [-], ``median_m`` over the in-view starts and ``median_converged_m``
        over those that converged [m] (NaN if none did).
    """
    error = runs.final_position_m[runs.in_view]
    converged = runs.converged[runs.in_view]
    return {
        "converged": float(converged.mean()),
        "median_m": float(np.median(error)),
        "median_converged_m": float(np.median(error[converged])) if converged.any() else np.nan,
    }


NARROW_FOCAL_LENGTH_MM = 8.79  # alpha_x = 879 px at 10 um pixels: 40 deg across 640 px


def narrow_camera_converged(
    controller: str, observer: str, narrow: bool = True, step: int = IMAGE_GRID_STEP
) -> tuple[float, int]:
    """The share of the region-of-attraction grid ahead (every ``step``-th start, in view:
    ``scene_in_view``) that converges with a 40 deg camera (or the default one), the
    controller told the same alpha_x; sigma 0.5 px, 10 % wrong matches, robust, 150 s.

    Parameters
    ----------
    controller : str
    observer : str
    narrow : bool
        The 40 deg camera (False: the default 56 deg one).
    step : int
        Every this many starts of the grid (the comparison's image grid by default; 1: all).

    Returns
    -------
    share : float
        Converged (10 cm, 1 deg) among the in-view starts [-].
    starts : int
        The in-view starts.
    """
    camera = (
        Camera.from_focal_length(NARROW_FOCAL_LENGTH_MM) if narrow else Camera.from_focal_length()
    )
    base: Any = make_controller(controller)  # a controller told alpha_x
    chosen = replace(base, alpha_x=camera.alpha_x)
    changes = {
        "duration_s": DURATION_S,
        "estimator": "robust",
        "outlier_fraction": 0.1,
        "observer": observer,
        "camera": camera,
    }
    runs = attraction(AHEAD[::step], chosen, "image", 0.5, changes=changes)
    return float(runs.converged[runs.in_view].mean()), int(runs.in_view.sum())


def _narrow_table() -> None:
    print("| controller | camera | grid ahead | in view | none | ekf |")
    print("|---|---|---|---|---|---|")
    for controller in ("extended", "published"):
        for narrow in (False, True):
            found = [narrow_camera_converged(controller, o, narrow) for o in ("none", "ekf")]
            camera = "40 deg (879 px)" if narrow else "default (600 px)"
            print(
                f"| {controller} | {camera} | every {IMAGE_GRID_STEP}th | {found[0][1]} | "
                f"{found[0][0]:.1%} | {found[1][0]:.1%} |"
            )
    share, starts = narrow_camera_converged("extended", "none", step=1)
    print(f"| extended | 40 deg (879 px) | all | {starts} | {share:.1%} | |")


def _print_consistency(scale: float, found: dict) -> None:
    """One noise model's line of ``main``: NIS, and NEES against P and with the target."""
    low, high = found["nis_bounds"]
    with_target = found["nees_with_target_per_state"]
    print(
        f"noise model x{scale:g}: NIS per value {found['nis_per_value']:.3f} "
        f"(95 % bounds {low:.3f}-{high:.3f}), per-frame coverage {found['nis_coverage']:.1%}; "
        f"NEES per state {found['nees_per_state']:.3f}, coverage {found['nees_coverage']:.1%}; "
        f"with the target image's noise {with_target:.3f}, "
        f"coverage {found['nees_with_target_coverage']:.1%}"
    )


def _grid_table() -> None:
    """The issue's grid targets for ``extended``: 1 px and 2 px, 20 % wrong, with and without
    the filter."""
    print(
        "| extended, image grid, 20 % wrong, robust | observer | converged | median [cm] |"
        " median of the converged [cm] |"
    )
    print("|---|---|---|---|---|")
    for sigma in (1.0, 2.0):
        for observer in ("none", "ekf"):
            summary = grid_summary(grid_runs("extended", observer, sigma))
            print(
                f"| {sigma:g} px | {observer} | {summary['converged']:.1%} | "
                f"{100 * summary['median_m']:.2f} | {100 * summary['median_converged_m']:.2f} |"
            )


def _gating_table() -> None:
    """``gating`` at 1 and 2 px, with and without a fifth of the matches wrong."""
    print("| sigma [px] | wrong | median NIS (4 values: 3.36) | gated | final error [cm] |")
    print("|---|---|---|---|---|")
    for sigma in (1.0, 2.0):
        for wrong in (0.0, 0.2):
            found = gating(sigma, wrong)
            print(
                f"| {sigma:g} | {wrong:.0%} | {found['median_nis']:.1f} | "
                f"{found['gated']:.0%} | {100 * found['final_m']:.2f} |"
            )


def main() -> None:
    """Print the sensitivities, the consistency at the nominal noise model and 3x off, the
    final errors with and without the filter, and the share converging with a wrong n_z / d;
    with ``--narrow``, only the 40 deg camera's table; with ``--consistency``, only the
    consistency; with ``--grid``, only ``extended`` on the image grid at 1 and 2 px; with
    ``--gating``, only ``gating`` at 1 and 2 px, with and without wrong matches."""
    if "--narrow" in sys.argv[1:]:
        _narrow_table()
        return
    if "--grid" in sys.argv[1:]:
        _grid_table()
        return
    if "--gating" in sys.argv[1:]:
        _gating_table()
        return
    if "--consistency" not in sys.argv[1:]:
        for image in IMAGES:
            for distance in SENSITIVITY_DISTANCES_M:
                errors = sensitivities(distance, image=image)
                rounded = {k: float(f"{v:.3g}") for k, v in errors.items()}
                print(f"{image} image, error per px at {distance:g} m:", rounded)
    for scale in (1.0, 3.0):
        _print_consistency(scale, consistency(noise_scale=scale))
    if "--consistency" in sys.argv[1:]:
        return
    print("| starts | controller | noise | observer | median [cm] | max [cm] | within 10 cm |")
    print("|---|---|---|---|---|---|---|")
    # starts the filter's constants were not chosen on (they were set on Fig. 4's start)
    held_out: dict[str, Any] = {"starts": random_starts(20, seed=11), "seed": 100}
    fig4: dict[str, Any] = {}
    for where, chosen in (("Fig. 4, seeds 0-19", fig4), ("20 held out, seeds 100-119", held_out)):
        for controller in ("extended", "published"):
            for sigma, wrong, estimator in ((0.3, 0.0, "dlt"), (1.0, 0.2, "robust")):
                for observer in ("none", "ekf"):
                    error = final_errors(controller, observer, sigma, wrong, estimator, **chosen)
                    error = error * 100
                    noise = f"{sigma:g} px, {wrong:.0%} wrong ({estimator})"
                    print(
                        f"| {where} | {controller} | {noise} | {observer} | "
                        f"{np.median(error):.2f} | {error.max():.2f} | {np.mean(error <= 10):.0%} |"
                    )
    print("| controller (image grid, 1 px, 20 % wrong, robust) | none | ekf |")
    print("|---|---|---|")
    for controller in COMPARED:
        shares = [
            grid_summary(grid_runs(controller, name))["converged"] for name in ("none", "ekf")
        ]
        print(f"| {controller} | {shares[0]:.0%} | {shares[1]:.0%} |")
    print("| controller | assumed d / true d | none | ekf | ekf-depth |")
    print("|---|---|---|---|---|")
    for controller in ("extended", "rederived"):
        for factor in (1 / 3, 3.0):
            shares = [wrong_depth(controller, factor, observer).mean() for observer in OBSERVERS]
            cells = " | ".join(f"{share:.0%}" for share in shares)
            print(f"| {controller} | {factor:.3g} | {cells} |")


if __name__ == "__main__":
    main()
