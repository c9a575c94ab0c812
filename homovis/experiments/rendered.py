"""How well the real-image front end measures rendered pairs: errors against the truth.

Every pose of a set is rendered (mild blur and sensor noise, colour or grey) and measured
against the target image by ``homovis.images.pair.measure_images``; its errors in h13, h33, phi
and phi_t are taken against eq. (3) and the pose.  A pair counts as in the field of work
when its camera is 1.5-25 m from the target and it sees parallax objects (panels) over at
least ``MIN_PANEL_FRACTION`` of its image; pairs whose epipoles were not measured
(``phi_t_held``) are counted and left out of the phi_t figures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homovis.controllers.registry import make_controller
from homovis.experiments.attraction import AHEAD, start_grid
from homovis.generated.statuses import Status
from homovis.images.pair import detect, measure_images
from homovis.images.rendering import default_world, face_labels, render
from homovis.model.camera import Camera
from homovis.model.truth import homography_of_pose, target_bearing
from homovis.sim.simulation import SimulationSettings, simulate

BLUR_SIGMA_PX = 0.5
NOISE_GREY_LEVELS = 2.0
MIN_PANEL_FRACTION = 0.02
FIELD_OF_WORK_M = (1.5, 25.0)
QUANTITIES = ("h13_px", "h33", "phi_deg", "phi_t_deg")
# The accuracy the front end is to reach at the median (issue 18); p90 within twice that.
TARGETS = {"h13_px": 0.3, "h33": 5e-4, "phi_deg": 0.1, "phi_t_deg": 0.3}


def accuracy_poses() -> np.ndarray:
    """The region-of-attraction starts with the target ahead (500) and a near grid (x in
    [-2, 2] m, z in [-5, -1.5] m, phi in [-20, 20] deg, 125 poses).

    Returns
    -------
    numpy.ndarray
        (625, 3) x [m], z [m], phi [rad].
    """
    near = start_grid(x_m=(-2.0, 2.0), z_m=(-5.0, -1.5), phi_deg=(-20.0, 20.0), counts=(5, 5, 5))
    return np.concatenate([AHEAD, near])


@dataclass(frozen=True)
class PairError:
    """One rendered pair measured against the truth.

    Parameters
    ----------
    pose : numpy.ndarray
        (3,) x [m], z [m], phi [rad].
    status : str
    distance_m : float
        Distance from the target [m].
    panel_fraction : float
        Share of the image the panels cover [-].
    errors : dict
        Quantity -> absolute error (NaN where not measured).
    matches : tuple of int
        (plane, parallax, rejected).
    """

    pose: np.ndarray
    status: str
    distance_m: float
    panel_fraction: float
    errors: dict  # QUANTITIES -> absolute error (NaN where not measured)
    matches: tuple[int, int, int]  # plane, parallax, rejected

    @property
    def in_field_of_work(self) -> bool:
        """Whether the pose lies in the field of work (the accuracy targets' set)."""
        low, high = FIELD_OF_WORK_M
        return low <= self.distance_m <= high and self.panel_fraction >= MIN_PANEL_FRACTION


TARGET_SEED = 1_000_003  # the target image's sensor noise


def pair_errors(
    poses: np.ndarray, detector: str = "sift", grayscale: bool = False, first_index: int = 0
) -> list[PairError]:
    """Every pose rendered and measured (module docstring).  Pose k of the list is pose
    ``first_index + k`` of the whole set: its sensor noise has that seed, so a set split into
    chunks gives the same pairs.

    Parameters
    ----------
    poses : numpy.ndarray
        (n, 3).
    detector : str
    grayscale : bool
    first_index : int

    Returns
    -------
    list of PairError
    """
    camera, world = Camera.from_focal_length(), default_world()
    target = detect(_image(world, camera, np.zeros(3), grayscale, TARGET_SEED), detector)
    rows = []
    for k, pose in enumerate(np.asarray(poses, dtype=float)):
        current = _image(world, camera, pose, grayscale, first_index + k)
        result = measure_images(target, current, detector=detector)
        truth = homography_of_pose(pose, camera, world.plane)
        errors = {
            "h13_px": abs(result.h13 - truth[0, 2]),
            "h33": abs(result.h33 - truth[2, 2]),
            "phi_deg": abs(np.degrees(result.phi - pose[2])),
            "phi_t_deg": abs(np.degrees(result.phi_t - _bearing(pose))),
        }
        m = result.matches
        rows.append(
            PairError(
                pose,
                result.status.name.lower(),
                float(np.hypot(pose[0], pose[1])),
                float(np.mean(face_labels(world, camera, pose) > 0)),
                errors,
                (int(m.plane.sum()), int(m.parallax.sum()), int(m.rejected.sum())),
            )
        )
    return rows


def summary(rows: list[PairError]) -> dict:
    """Median and p90 of each error over the pairs in the field of work, with the counts.

    Parameters
    ----------
    rows : list of PairError

    Returns
    -------
    dict
    """
    chosen = [r for r in rows if r.in_field_of_work]
    measured = [r for r in chosen if r.status in (Status.OK.name.lower(), "phi_t_held")]
    out: dict = {
        "pairs": len(rows),
        "in_field_of_work": len(chosen),
        "not_measured": len(chosen) - len(measured),
        "phi_t_held": sum(r.status == "phi_t_held" for r in chosen),
    }
    for name in QUANTITIES:
        values = np.array(
            [
                r.errors[name]
                for r in measured
                if not (name == "phi_t_deg" and r.status == "phi_t_held")
            ]
        )
        out[f"{name}_median"] = float(np.median(values)) if values.size else np.nan
        out[f"{name}_p90"] = float(np.percentile(values, 90)) if values.size else np.nan
    return out


def rendered_loop(start: np.ndarray, seed: int = 0, controller: str = "published") -> dict:
    """A registered controller closed on rendered images from ``start`` (the controller's
    default duration).

    Parameters
    ----------
    start : numpy.ndarray
        (3,) x [m], z [m], phi [rad].
    seed : int
    controller : str

    Returns
    -------
    dict
        The final errors and how often each status came up.
    """
    chosen = make_controller(controller)
    duration = chosen.default_duration_s
    settings = SimulationSettings(
        controller=chosen, measurement="rendered", seed=seed, duration_s=duration
    )
    result = simulate(np.asarray(start, dtype=float), settings)
    statuses = np.bincount(result.status[:, 0], minlength=len(Status)) / len(result.t)
    return {
        "controller": controller,
        "duration_s": duration,
        "start": f"({start[0]:g}, {start[1]:g}, {np.degrees(start[2]):.0f} deg)",
        "final_position_error_cm": float(result.final_position_error_m[0] * 100),
        "final_orientation_error_deg": float(abs(np.degrees(result.pose[-1, 0, 2]))),
        "converged": bool(result.converged[0]),
        "phi_t_held_fraction": float(statuses[Status.PHI_T_HELD]),
        "no_measurement_fraction": float(
            statuses[Status.TOO_FEW_POINTS] + statuses[Status.BAD_HOMOGRAPHY]
        ),
    }


def _bearing(pose: np.ndarray) -> float:
    """-atan(x / z); NaN at the target itself (0 / 0), where no bearing exists."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return float(target_bearing(pose))


def _image(world, camera, pose, grayscale: bool, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return render(world, camera, pose, BLUR_SIGMA_PX, NOISE_GREY_LEVELS, rng, grayscale)
