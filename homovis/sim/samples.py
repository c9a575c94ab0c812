"""What the closed loop hands a frame observer (``simulate(..., on_frame=...)``) each frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homovis.controllers.interface import FrameRecord
from homovis.sim.frame_outputs import Outputs


@dataclass(frozen=True)
class FrameSample:
    """One frame of a batch of R runs, as the loop sees it when the frame's command is set.

    Parameters
    ----------
    frame : int
        The frame number k.
    t_s : float
        Its time [s].
    pose : numpy.ndarray
        (R, 3) the axle pose when the frame's image was taken: x [m], z [m], phi [rad].
    v, omega : numpy.ndarray
        (R,) the command held over [t_k, t_k+1) [m/s], [rad/s].
    status : numpy.ndarray of int
        (R,) the applied ``Status`` codes.
    h13_d, h33_d : numpy.ndarray
        (R,) the desired values (NaN for a controller that tracks none) [px], [-].
    outputs : Outputs or None
        The measurements the command was computed from (with latency, an earlier frame's);
        None where a real-time run's front end was busy and the last command was held.
    images : tuple of numpy.ndarray or None
        The rendered images of this frame, one per run (``measurement="rendered"``, after the
        image faults: what the front end was given); None otherwise.
    target_images : tuple of numpy.ndarray or None
        On frame 0 of a rendered run, each run's target image (taken at the target pose);
        None otherwise.
    given : FrameRecord or None
        What the controller's step was given for this command (replaying these through
        another implementation of the controller compares the two); None where the last
        command was held.
    """

    frame: int
    t_s: float
    pose: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    status: np.ndarray
    h13_d: np.ndarray
    h33_d: np.ndarray
    outputs: Outputs | None
    images: tuple[np.ndarray, ...] | None
    target_images: tuple[np.ndarray, ...] | None = None
    given: FrameRecord | None = None
