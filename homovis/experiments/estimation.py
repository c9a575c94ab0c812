"""Accuracy of the vision front end under pixel noise and wrong matches (Sections IV-B, V).

Every trial takes a fresh noisy target image and a fresh noisy current image of
the same scene from the same pose, and compares h13, h33, phi and phi_t from
``homovis.vision.frame`` with their exact values (eq. 3 and the pose).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tqdm.auto import tqdm

from homovis.core.validation import require_count
from homovis.model.camera import Camera
from homovis.model.scene import Scene, make_scene
from homovis.model.truth import homography_of_pose, target_bearing
from homovis.model.views import take_view
from homovis.vision.frame import FrontEndOptions, measure_views

QUANTITIES = ("h13", "h33", "phi", "phi_t")
PAPER_START = (-5.0, -15.0, np.deg2rad(5.0))  # Fig. 4, (x [m], z [m], phi [rad])


@dataclass(frozen=True)
class ErrorSummary:
    """Bias (mean error), spread (standard deviation) and RMS of each quantity over ``trials``.

    Parameters
    ----------
    sigma_px : float
        Pixel noise [px].
    estimator : str
    outlier_fraction : float
        [-].
    trials : int
    bias, spread, rms : dict
        Quantity (``h13`` [px], ``h33`` [-], ``phi``, ``phi_t`` [rad]) -> value.
    """

    sigma_px: float
    estimator: str
    outlier_fraction: float
    trials: int
    bias: dict[str, float]
    spread: dict[str, float]
    rms: dict[str, float]


def estimation_errors(
    pose: tuple[float, float, float] = PAPER_START,
    sigma_px: float = 0.3,
    trials: int = 500,
    estimator: str = "dlt",
    outlier_fraction: float = 0.0,
    seed: int = 0,
    camera: Camera | None = None,
    scene: Scene | None = None,
    target_sigma_px: float | None = None,
) -> dict[str, np.ndarray]:
    """Estimated minus exact value of each quantity, one entry per trial.

    Parameters
    ----------
    pose : tuple of float
        x [m], z [m], phi [rad] (default: the paper's Fig. 4 start).
    sigma_px : float
        [px].
    trials : int
    estimator : str
    outlier_fraction : float
        [-].
    seed : int
    camera : Camera, optional
    scene : Scene, optional
    target_sigma_px : float, optional
        The target image's noise [px] when it differs from the current one's (0: an exact
        target image, the error of the current image alone).

    Returns
    -------
    dict
        Quantity -> (trials,) errors.
    """
    trials = require_count("trials", trials, 1)
    camera = camera or Camera.from_focal_length()
    scene = scene or make_scene(camera, seed=seed)
    rng = np.random.default_rng(seed)
    start = np.asarray(pose, dtype=float)
    origins = np.zeros((trials, 3))
    target_sigma = sigma_px if target_sigma_px is None else target_sigma_px
    target = take_view(camera, scene, origins, target_sigma, rng)
    current = take_view(
        camera, scene, np.broadcast_to(start, (trials, 3)), sigma_px, rng, outlier_fraction
    )
    options = FrontEndOptions(estimator)
    estimate = measure_views(target, current, camera.alpha_x, options, rng=rng)
    H = homography_of_pose(start, camera, scene.plane)
    exact = {"h13": H[0, 2], "h33": H[2, 2], "phi": start[2], "phi_t": target_bearing(start)}
    return {q: getattr(estimate, q) - exact[q] for q in QUANTITIES}


def summarize(
    errors: dict[str, np.ndarray], sigma_px: float, estimator: str, outlier_fraction: float
) -> ErrorSummary:
    """Bias, spread and RMS of each quantity's error.

    Parameters
    ----------
    errors : dict
        From ``estimation_errors``.
    sigma_px, estimator, outlier_fraction
        What they were measured with.

    Returns
    -------
    ErrorSummary
    """
    return ErrorSummary(
        sigma_px,
        estimator,
        outlier_fraction,
        len(errors["h13"]),
        {q: float(np.mean(e)) for q, e in errors.items()},
        {q: float(np.std(e)) for q, e in errors.items()},
        {q: float(np.sqrt(np.mean(e**2))) for q, e in errors.items()},
    )


@dataclass(frozen=True)
class EstimatorComparison:
    """General vs planar-motion DLT: against noise (at ``plane_points``) and against point count.

    Parameters
    ----------
    by_noise : list of ErrorSummary
    by_point_count : list of tuple
        (points, ErrorSummary).
    plane_points : int
    count_sigma_px : float
        The noise of the point-count sweep [px].
    """

    by_noise: list[ErrorSummary]
    by_point_count: list[tuple[int, ErrorSummary]]
    plane_points: int
    count_sigma_px: float


def constrained_vs_general(
    sigmas_px: tuple[float, ...] = (0.1, 0.3, 0.5, 1.0, 1.5, 2.0),
    point_counts: tuple[int, ...] = (5, 8, 12, 25, 50, 100),
    count_sigma_px: float = 1.0,
    trials: int = 500,
    pose: tuple[float, float, float] = PAPER_START,
    seed: int = 0,
    progress: bool = True,
) -> EstimatorComparison:
    """The error of the general DLT and of the planar-motion DLT (row 2 fixed) under noise; both
    see the same noisy images (same seed), so the difference is theirs.

    Parameters
    ----------
    sigmas_px : tuple of float
        [px].
    point_counts : tuple of int
    count_sigma_px : float
        [px].
    trials : int
    pose : tuple of float
        x [m], z [m], phi [rad].
    seed : int
    progress : bool

    Returns
    -------
    EstimatorComparison
    """
    camera = Camera.from_focal_length()
    scene = make_scene(camera, seed=seed)
    settings = [(sigma, scene) for sigma in sigmas_px]
    settings += [
        (count_sigma_px, make_scene(camera, plane_points=n, seed=seed)) for n in point_counts
    ]
    rows = []
    for sigma, chosen in tqdm(settings, desc="estimator comparison", disable=not progress):
        for estimator in ("dlt", "planar"):
            errors = estimation_errors(
                pose, sigma, trials, estimator, seed=seed, camera=camera, scene=chosen
            )
            rows.append(summarize(errors, sigma, estimator, 0.0))
    split = 2 * len(sigmas_px)
    counts = [n for n in point_counts for _ in range(2)]
    return EstimatorComparison(
        rows[:split],
        list(zip(counts, rows[split:], strict=True)),
        len(scene.plane_points),
        count_sigma_px,
    )
