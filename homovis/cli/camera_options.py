"""The camera options of ``measure`` and ``track``: a calibration file, or a focal length and
principal point typed in; and the strict-JSON form of their records."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from homovis.core.validation import InputError
from homovis.images.calibration import Lens, load_lens
from homovis.model.camera import ALPHA_X_BOUND_PX, DEFAULT_ALPHA_X_PX


def add_camera_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--camera``, ``--alpha-x`` and ``--principal-point``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument(
        "--camera",
        type=Path,
        metavar="FILE",
        help="calibration file, OpenCV (YAML/XML) or ROS camera_info (YAML): the images are "
        "undistorted and resampled to square pixels, alpha_x = f_x and the principal point "
        "come from it (homovis.images.calibration); not with --alpha-x or --principal-point",
    )
    parser.add_argument(
        "--alpha-x",
        type=float,
        metavar="PX",
        help=f"focal length in pixels, in [{ALPHA_X_BOUND_PX[0]:g}, {ALPHA_X_BOUND_PX[1]:g}] "
        f"(default {DEFAULT_ALPHA_X_PX:g})",
    )
    parser.add_argument(
        "--principal-point",
        nargs=2,
        type=float,
        metavar=("U", "V"),
        help="principal point, column and row [px], inside the image (default: its centre)",
    )


@dataclass(frozen=True)
class CameraChoice:
    """The camera the front end is told about.

    Parameters
    ----------
    alpha_x : float
        Focal length [px].
    principal_point : tuple of float or None
        (column, row) [px]; None: the image centre.
    lens : Lens or None
        The calibration file's lens, whose images are rectified first.
    """

    alpha_x: float
    principal_point: tuple[float, float] | None
    lens: Lens | None = None

    def ideal(self, image: np.ndarray) -> np.ndarray:
        """The image as the ideal camera takes it (``Lens.rectify``; itself without a file).

        Parameters
        ----------
        image : numpy.ndarray

        Returns
        -------
        numpy.ndarray
        """
        return image if self.lens is None else self.lens.rectify(image)

    def record(self) -> dict:
        """``alpha_x_px`` and ``camera`` (the file's lens, or None) for a record.

        Returns
        -------
        dict
        """
        return {"alpha_x_px": self.alpha_x, "camera": self.lens and self.lens.record()}


def camera_of(arguments: argparse.Namespace, bag_camera: Lens | None = None) -> CameraChoice:
    """The camera options as given, the calibration file read and checked.

    Parameters
    ----------
    arguments : argparse.Namespace
    bag_camera : Lens, optional
        The camera a ROS 2 bag or recording gives for its image topic (its ``camera_info``),
        used when no camera option is given.

    Returns
    -------
    CameraChoice

    Raises
    ------
    InputError
        For a bad file, or a file beside a typed focal length or principal point.
    """
    point = arguments.principal_point
    nothing_typed = arguments.alpha_x is None and point is None
    if arguments.camera is None and nothing_typed and bag_camera is not None:
        return CameraChoice(bag_camera.fx, (bag_camera.cx, bag_camera.cy), bag_camera)
    if arguments.camera is None:
        alpha_x = DEFAULT_ALPHA_X_PX if arguments.alpha_x is None else arguments.alpha_x
        return CameraChoice(alpha_x, None if point is None else (float(point[0]), float(point[1])))
    typed = [
        option
        for option, value in (("--alpha-x", arguments.alpha_x), ("--principal-point", point))
        if value is not None
    ]
    if typed:
        raise InputError(f"--camera gives the focal length and principal point: drop {typed[0]}")
    lens = load_lens(arguments.camera)
    return CameraChoice(lens.fx, lens.principal_point, lens)


def strict(value):
    """A record as strict JSON: NaN (not measured, e.g. phi_t when held) becomes null.

    Parameters
    ----------
    value : dict, list, float or other

    Returns
    -------
    The same structure with non-finite floats as None.
    """
    if isinstance(value, dict):
        return {key: strict(item) for key, item in value.items()}
    if isinstance(value, list):
        return [strict(item) for item in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value
