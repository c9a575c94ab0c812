"""What a lossy video costs the tracker: one rendered sequence as it is, and through two codecs.

``python -m homovis.experiments.codecs`` renders the first 30 s (300 frames, 640 x 480, grey,
the closed loop's blur and noise) of the paper's law's exact loop from the start of Fig. 4,
writes them with OpenCV's ``VideoWriter`` as Motion JPEG (each frame on its own) and as MPEG-4
part 2 (``mp4v``: frames predicted from frames), reads them back, and tracks each sequence
(``homovis.images.tracking.PlaneTracker``).  It prints, per sequence, the size a frame takes,
the median PSNR of the decoded frames against the rendered ones, and the median errors of h13,
h33, phi and phi_t against the renderer's truth (phi_t where measured).  About two minutes.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import cv2
import numpy as np

from homovis.experiments.closed_loop import FIG4_START
from homovis.generated.statuses import Status
from homovis.images.pair import detect
from homovis.images.rendering import default_world, render
from homovis.images.tracking import PlaneTracker
from homovis.model.camera import Camera
from homovis.model.truth import homography_of_pose, target_bearing
from homovis.sim.simulation import SimulationSettings, simulate

FRAMES = 300
CODECS = (("Motion JPEG", "MJPG", "avi"), ("MPEG-4 part 2", "mp4v", "mp4"))


def rendered_sequence() -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    """The target image, the frames and their poses (module docstring).

    Returns
    -------
    tuple
        (H, W) uint8 target, ``FRAMES`` (H, W) uint8 frames, (FRAMES, 3) poses [m, m, rad].
    """
    camera, world = Camera.from_focal_length(), default_world()
    poses = simulate(np.asarray(FIG4_START), SimulationSettings(measurement="exact")).pose[:, 0]
    poses = poses[:FRAMES]
    rng = np.random.default_rng(0)
    frames = [render(world, camera, pose, 0.5, 1.0, rng=rng, grayscale=True) for pose in poses]
    target = render(world, camera, np.zeros(3), 0.5, 1.0, rng=rng, grayscale=True)
    return target, frames, poses


def through_codec(frames: list[np.ndarray], fourcc: str, suffix: str) -> tuple[list, float]:
    """The frames written with a codec and read back, and the bytes a frame took.

    Parameters
    ----------
    frames : list of numpy.ndarray
        (H, W) uint8.
    fourcc : str
        OpenCV's four-character code.
    suffix : str
        The container's file suffix.

    Returns
    -------
    tuple
        The decoded grey frames, and the file's size per frame [bytes].
    """
    height, width = frames[0].shape
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"sequence.{suffix}"
        writer = cv2.VideoWriter(
            str(path), cv2.VideoWriter.fourcc(*fourcc), 10, (width, height), False
        )
        for frame in frames:
            writer.write(frame)
        writer.release()
        capture, decoded = cv2.VideoCapture(str(path)), []
        while True:
            ok, image = capture.read()
            if not ok:
                break
            decoded.append(cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image)
        return decoded, path.stat().st_size / len(frames)


def median_errors(target: np.ndarray, frames: list, poses: np.ndarray) -> dict[str, float]:
    """The tracker's median errors along the frames against the truth.

    Parameters
    ----------
    target : numpy.ndarray
        The target image.
    frames : list of numpy.ndarray
        The sequence.
    poses : numpy.ndarray
        (K, 3) their poses.

    Returns
    -------
    dict
        ``h13_px``, ``h33``, ``phi_deg``, ``phi_t_deg`` -> median absolute error.
    """
    camera = Camera.from_focal_length()
    truth = homography_of_pose(poses, camera, SimulationSettings().plane)
    tracker, found = PlaneTracker(detect(target), camera.alpha_x), []
    for frame in frames:
        m = tracker.measure(frame, np.random.default_rng(0)).measurement
        found.append((m.h13, m.h33, m.phi, m.phi_t if m.status == Status.OK else np.nan))
    got = np.array(found)
    true = np.column_stack([truth[:, 0, 2], truth[:, 2, 2], poses[:, 2], target_bearing(poses)])
    errors = np.abs(got - true)
    errors[:, 2:] = np.degrees(errors[:, 2:])
    medians = np.nanmedian(errors, 0).tolist()
    return dict(zip(("h13_px", "h33", "phi_deg", "phi_t_deg"), medians, strict=True))


def main() -> None:
    """Print the table (module docstring)."""
    target, frames, poses = rendered_sequence()
    print("| sequence | kB a frame | PSNR [dB] | h13 [px] | h33 | phi [deg] | phi_t [deg] |")
    print("|---|---|---|---|---|---|---|")
    rows = [("as rendered", frames, float(frames[0].size), np.inf)]
    for name, fourcc, suffix in CODECS:
        decoded, size = through_codec(frames, fourcc, suffix)
        psnr = float(np.median([cv2.PSNR(a, b) for a, b in zip(frames, decoded, strict=True)]))
        rows.append((name, decoded, size, psnr))
    for name, sequence, size, psnr in rows:
        e = median_errors(target, sequence, poses)
        print(
            f"| {name} | {size / 1e3:.1f} | {psnr:.1f} | {e['h13_px']:.3g} | {e['h33']:.3g} | "
            f"{e['phi_deg']:.3g} | {e['phi_t_deg']:.3g} |"
        )


if __name__ == "__main__":
    main()
