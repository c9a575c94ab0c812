"""Faults of a camera sequence, for testing the front ends: what goes wrong on a robot.

A fault is ``(kind, start_s, duration_s)``: from ``start_s`` for ``duration_s`` seconds

* ``occlusion``: the left half of the image is covered by a flat grey object (half the plane
  hidden);
* ``black``: the frames are black (a dropped camera);
* ``brightness``: the image is ``BRIGHTNESS_STEP`` times brighter (an exposure step),
  saturating at 255;
* ``blur``: horizontal motion blur over ``BLUR_LENGTH_PX`` pixels;
* ``yaw_jump``: the robot's heading jumps by ``YAW_JUMP_DEG`` at ``start_s`` (a bump; the
  duration is ignored).  It changes the robot, not the image: the closed loop applies it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from homovis.core.validation import InputError, require_choice, require_within

FAULT_KINDS = ("occlusion", "black", "brightness", "blur", "yaw_jump")
IMAGE_FAULTS = FAULT_KINDS[:4]
BRIGHTNESS_STEP = 1.3
BLUR_LENGTH_PX = 5
YAW_JUMP_DEG = 2.0
OCCLUDER_GREY = 128
TIME_BOUND_S = (0.0, 1e5)


@dataclass(frozen=True)
class Fault:
    """One fault of a sequence (module docstring).

    Parameters
    ----------
    kind : str
        One of ``FAULT_KINDS``.
    start_s : float
        When it starts [s].
    duration_s : float
        How long it lasts [s].
    """

    kind: str
    start_s: float
    duration_s: float = 0.0

    def __post_init__(self) -> None:
        require_choice("fault kind", self.kind, FAULT_KINDS)
        require_within("fault start_s", self.start_s, TIME_BOUND_S)
        require_within("fault duration_s", self.duration_s, TIME_BOUND_S)

    def active(self, t_s: float) -> bool:
        """Whether the fault acts on the frame taken at ``t_s`` [s].

        Parameters
        ----------
        t_s : float
            [s].

        Returns
        -------
        bool
        """
        return self.start_s <= t_s < self.start_s + self.duration_s


def faults_from(entries: tuple) -> tuple[Fault, ...]:
    """Faults from ``(kind, start_s, duration_s)`` entries (or ``Fault`` objects).

    Parameters
    ----------
    entries : tuple
        Each ``(kind, start_s[, duration_s])`` or a ``Fault``.

    Returns
    -------
    tuple of Fault

    Raises
    ------
    InputError
        For an entry that is not a fault.
    """
    if not isinstance(entries, (tuple, list)):
        raise InputError(f"faults must be a tuple of (kind, start_s, duration_s), got {entries!r}")
    faults = []
    for entry in entries:
        if isinstance(entry, Fault):
            faults.append(entry)
        elif isinstance(entry, (tuple, list)) and len(entry) in (2, 3):
            faults.append(Fault(*entry))
        else:
            raise InputError(f"a fault must be (kind, start_s, duration_s), got {entry!r}")
    return tuple(faults)


def faulty_image(image: np.ndarray, t_s: float, faults: tuple[Fault, ...]) -> np.ndarray:
    """The image as the faults active at ``t_s`` leave it (the input is not modified).

    Parameters
    ----------
    image : numpy.ndarray
        (H, W) or (H, W, 3) uint8.
    t_s : float
        When it was taken [s].
    faults : tuple of Fault

    Returns
    -------
    numpy.ndarray
        The same shape and dtype.
    """
    for fault in faults:
        if fault.kind not in IMAGE_FAULTS or not fault.active(t_s):
            continue
        if fault.kind == "black":
            image = np.zeros_like(image)
        elif fault.kind == "occlusion":
            image = image.copy()
            image[:, : image.shape[1] // 2] = OCCLUDER_GREY
        elif fault.kind == "brightness":
            image = cv2.convertScaleAbs(image, alpha=BRIGHTNESS_STEP)
        else:
            kernel = np.full((1, BLUR_LENGTH_PX), 1.0 / BLUR_LENGTH_PX)
            image = cv2.filter2D(image, -1, kernel)
    return image


def yaw_jump_rad(t_s: float, period_s: float, faults: tuple[Fault, ...]) -> float:
    """The heading jump the robot takes in the period starting at ``t_s`` [rad].

    Parameters
    ----------
    t_s : float
        Start of the period [s].
    period_s : float
        Its length [s].
    faults : tuple of Fault

    Returns
    -------
    float
    """
    jumps = [f for f in faults if f.kind == "yaw_jump" and t_s <= f.start_s < t_s + period_s]
    return len(jumps) * math.radians(YAW_JUMP_DEG)
