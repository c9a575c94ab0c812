"""The front end through a distorting lens, read with its calibration file or not.

Rendered pairs (the ideal camera: alpha = 600 px, the principal point 4 px right of and 3 px
above the centre) are taken through a lens with k1 = -0.3, k2 = 0.1 and f_y = 630 px
(the renderer draws through ``homovis.images.calibration.Lens.distort_map``), then measured
three ways: the ideal images themselves, the lens's images rectified with the calibration
(``Lens.rectify``, what ``--camera FILE`` does), and the lens's images as they are (the
calibration ignored).
``python -m homovis.experiments.lens`` prints the medians; ``--sequence`` the tracker's along a
rendered sequence, through the pinhole and through the lens with its calibration.
"""

from __future__ import annotations

import argparse

import numpy as np

from homovis.controllers.registry import make_controller
from homovis.experiments.closed_loop import FIG4_START
from homovis.experiments.tracking import errors_along
from homovis.images.calibration import Lens
from homovis.images.pair import measure_images
from homovis.images.rendering import default_world, render
from homovis.model.camera import Camera
from homovis.model.scene import Plane
from homovis.model.truth import homography_of_pose, target_bearing
from homovis.sim.simulation import SimulationSettings, simulate

LENS = Lens(600.0, 630.0, 323.5, 236.5, (-0.3, 0.1, 0.0, 0.0, 0.0), 640, 480, "k1 -0.3, k2 0.1")
POSES = np.array(
    [[-2, -12, 0.1], [1.5, -9, -0.15], [-4, -15, 0.2], [0.5, -6, 0.05], [3, -14, -0.1]]
)
QUANTITIES = ("h13_px", "h33", "phi_deg", "phi_t_deg")
WAYS = ("undistorted", "calibrated", "ignored")


def lens_image(camera: Camera, pose, seed: int, lens: Lens | None = None) -> np.ndarray:
    """A grey rendered image of the default world, blurred and with sensor noise.

    Parameters
    ----------
    camera : Camera
        The pinhole camera (``lens.ideal_camera()`` with a lens).
    pose : array_like
        (3,) x [m], z [m], phi [rad].
    seed : int
        The sensor noise's seed.
    lens : Lens, optional
        Taken through this lens (``render`` through its ``distort_map``).

    Returns
    -------
    numpy.ndarray
        (height, width) uint8.
    """
    noise = np.random.default_rng(seed).standard_normal((camera.height, camera.width))
    world = default_world(Plane())
    pose = np.asarray(pose, float)
    return render(
        world,
        camera,
        pose,
        0.5,
        1.0,
        grayscale=True,
        noise_draws=noise.astype(np.float32),
        pixel_map=None if lens is None else lens.distort_map,
    )


def _median_errors(lens: Lens, pairs: list[tuple[np.ndarray, np.ndarray]]) -> dict[str, float]:
    """Median |error| over ``POSES``; H is measured in pixels centred on the principal point,
    so the truth is that of the camera without the offset."""
    centred = Camera(lens.fx, lens.fx, 0.0, 0.0, 0.0, lens.width, lens.height)
    errors = []
    for pose, (target, current) in zip(POSES, pairs, strict=True):
        found = measure_images(
            target, current, lens.fx, lens.principal_point, rng=np.random.default_rng(0)
        )
        truth = homography_of_pose(pose[None], centred, Plane())[0]
        errors.append(
            [
                abs(found.h13 - truth[0, 2]),
                abs(found.h33 - truth[2, 2]),
                np.degrees(abs(found.phi - pose[2])),
                np.degrees(abs(found.phi_t - target_bearing(pose[None])[0])),
            ]
        )
    return dict(zip(QUANTITIES, np.median(errors, 0).tolist(), strict=True))


def lens_errors(lens: Lens = LENS) -> dict[str, dict[str, float]]:
    """The medians of the three ways (module docstring).

    Parameters
    ----------
    lens : Lens
        The lens the pairs are taken through.

    Returns
    -------
    dict
        ``undistorted``, ``calibrated``, ``ignored`` -> quantity -> median absolute error
        (h13 [px], h33 [-], phi and phi_t [deg]).
    """
    camera = lens.ideal_camera()
    ideal, taken = (
        [
            (lens_image(camera, np.zeros(3), 0, through), lens_image(camera, pose, k + 1, through))
            for k, pose in enumerate(POSES)
        ]
        for through in (None, lens)
    )
    rectified = [(lens.rectify(a), lens.rectify(b)) for a, b in taken]
    return {
        way: _median_errors(lens, pairs)
        for way, pairs in zip(WAYS, (ideal, rectified, taken), strict=True)
    }


def sequence_errors(lens: Lens = LENS, duration_s: float = 100.0) -> dict[str, dict[str, float]]:
    """The tracker along one sequence of poses, the exact closed loop of the paper's law from
    the start of Fig. 4, rendered by the ideal camera and through ``lens`` read with its
    calibration (``SimulationSettings(lens=...)``): the same frames, open loop.

    Parameters
    ----------
    lens : Lens
    duration_s : float
        The sequence's length [s] (10 frames a second).

    Returns
    -------
    dict
        ``undistorted``, ``calibrated`` -> quantity -> median absolute error over the frames
        (h13 [px], h33 [-], phi and phi_t [deg]; phi_t where measured).
    """
    exact = SimulationSettings(measurement="exact", duration_s=duration_s)
    poses = simulate(np.asarray(FIG4_START), exact).pose[:, 0]
    controller = make_controller("extended", alpha_x=lens.fx)
    found = {}
    for way, chosen in (("undistorted", None), ("calibrated", lens)):
        settings = SimulationSettings(
            controller=controller,
            measurement="rendered",
            camera=lens.rectified_camera(),
            lens=chosen,
        )
        errors = errors_along(settings, poses)
        found[way] = {name: float(np.nanmedian(errors[name])) for name in QUANTITIES}
    return found


def _table(found: dict[str, dict[str, float]]) -> None:
    print("| images | h13 [px] | h33 | phi [deg] | phi_t [deg] |")
    print("|---|---|---|---|---|")
    for way, errors in found.items():
        print(f"| {way} | " + " | ".join(f"{errors[q]:.3g}" for q in QUANTITIES) + " |")


def main(argv: list[str] | None = None) -> None:
    """Print the medians as a Markdown table (module docstring).

    Parameters
    ----------
    argv : list of str, optional
        The command line (default: ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(prog="python -m homovis.experiments.lens")
    parser.add_argument("--sequence", action="store_true", help="the tracked sequence instead")
    arguments = parser.parse_args(argv)
    _table(sequence_errors() if arguments.sequence else lens_errors())


if __name__ == "__main__":
    main()
