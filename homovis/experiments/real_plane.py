"""The front end's H on a real planar scene with a known homography.

The pair is the "graffiti" pair of the Visual Geometry Group's affine covariant features data
set, as OpenCV ships it (``examples/data/oxford_graffiti``: ``graf1.png``, ``graf3.png`` and
the true H from the first to the second image, ``H1to3p.xml``; its README says where they come
from). The camera moved around a painted wall, so the wall's H is known and any point of the
first image has a true place in the second. ``transfer_errors`` measures an estimated H
against it on a grid of the first image's pixels whose true place lies inside the second.

``outcome`` compares, in each direction, the front end refined on the images (what
``measure_images`` does: ``detect``, ``match``, ``measure_matches`` with the views), the front
end from the same matches alone (``align=False``) and OpenCV's robust homography on those
matches (USAC/MAGSAC++ at 1 px and RANSAC at 3 px, OpenCV's default), the obvious
alternatives. Each image is detected once. Nothing in the front end was chosen on this pair.
The camera's focal length is not known and its motion is not the robot's planar motion, so
phi and phi_t are not judged here, only H.

Run: ``python -m homovis.experiments.real_plane [FOLDER]`` (default
``examples/data/oxford_graffiti``; about 4 s).
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

from homovis.images.pair import detect, match, measure_matches

FOLDER = Path("examples/data/oxford_graffiti")
GRID_STEP_PX = 10
# Any focal length gives the same H in centred pixels (the DLT and the alignment never use it).
ALPHA_X_PX = 800.0


def load_pair(folder: Path = FOLDER) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The two images (RGB) and the true H from the first to the second, in pixels.

    Parameters
    ----------
    folder : pathlib.Path
        Holds ``graf1.png``, ``graf3.png`` and ``H1to3p.xml``.

    Returns
    -------
    tuple
        (first image, second image, H (3, 3) with h22 = 1, array pixel coordinates).
    """
    first, second = (cv2.imread(str(folder / name)) for name in ("graf1.png", "graf3.png"))
    if first is None or second is None:
        raise FileNotFoundError(f"graf1.png and graf3.png are needed in {folder}")
    storage = cv2.FileStorage(str(folder / "H1to3p.xml"), cv2.FILE_STORAGE_READ)
    true_H = storage.getNode("H13").mat()
    storage.release()
    rgb = [cv2.cvtColor(image, cv2.COLOR_BGR2RGB) for image in (first, second)]
    return rgb[0], rgb[1], true_H / true_H[2, 2]


def transfer_errors(H_px: np.ndarray, true_H_px: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:  # noqa: N803
    """|H p - H_true p| over a grid of the first image whose true place is inside the second.

    Parameters
    ----------
    H_px, true_H_px : numpy.ndarray
        (3, 3) estimated and true H, first image -> second, array pixel coordinates.
    shape : tuple of int
        The images' (height, width, ...) [px].

    Returns
    -------
    numpy.ndarray
        (N,) transfer errors [px].
    """
    height, width = shape[:2]
    columns, rows = np.meshgrid(
        np.arange(0, width, GRID_STEP_PX), np.arange(0, height, GRID_STEP_PX)
    )
    points = np.stack([columns.ravel(), rows.ravel(), np.ones(columns.size)])
    true_place, estimated = (_projected(H @ points) for H in (true_H_px, H_px))
    inside = np.all((true_place >= 0) & (true_place <= [[width - 1], [height - 1]]), axis=0)
    return np.linalg.norm(estimated[:, inside] - true_place[:, inside], axis=0)


def _projected(homogeneous: np.ndarray) -> np.ndarray:
    return homogeneous[:2] / homogeneous[2]


def in_pixels(H_centred: np.ndarray, centre: np.ndarray) -> np.ndarray:  # noqa: N803
    """H in pixels centred on ``centre`` (the front end's) -> H in array pixel coordinates.

    Parameters
    ----------
    H_centred : numpy.ndarray
        (3, 3) H on pixel coordinates centred on ``centre``.
    centre : numpy.ndarray
        (2,) the centre, column and row [px].

    Returns
    -------
    numpy.ndarray
        (3, 3) the same H on array pixel coordinates, h22 = 1.
    """
    shift = np.array([[1.0, 0.0, centre[0]], [0.0, 1.0, centre[1]], [0.0, 0.0, 1.0]])
    H = shift @ H_centred @ np.linalg.inv(shift)  # noqa: N806
    return H / H[2, 2]


def outcome(folder: Path = FOLDER) -> list[dict]:
    """Transfer errors of each way of estimating H, both directions (module docstring).

    Parameters
    ----------
    folder : pathlib.Path
        As for ``load_pair``.

    Returns
    -------
    list of dict
        One per direction and method: ``direction``, ``method``, ``status`` (the front end's,
        None for OpenCV), ``median_px``, ``p90_px``, ``max_px`` [px], ``points`` (grid points
        compared).
    """
    first, second, true_H = load_pair(folder)
    inverse_H = np.linalg.inv(true_H)  # noqa: N806
    features = detect(first), detect(second)  # each image's once, for every method
    centre = (np.array(first.shape[1::-1]) - 1) / 2
    rows = []
    for direction, (target, current, truth) in {
        "graf1 -> graf3": (features[0], features[1], true_H),
        "graf3 -> graf1": (
            features[1],
            features[0],
            inverse_H / inverse_H[2, 2],
        ),
    }.items():
        matches = match(target, current)  # what measure_images matches
        for method, views in (
            ("front end, aligned", (target, current)),
            ("front end, matches only", None),
        ):
            found = measure_matches(matches, ALPHA_X_PX, centre, views=views)
            H = in_pixels(np.asarray(found.H), centre)  # noqa: N806
            rows.append(_row(direction, method, found.status.name.lower(), H, truth, first.shape))
        for method, flag, threshold in (
            ("OpenCV USAC_MAGSAC, 1 px", cv2.USAC_MAGSAC, 1.0),
            ("OpenCV RANSAC, 3 px", cv2.RANSAC, 3.0),
        ):
            H, _ = cv2.findHomography(matches.target_px, matches.current_px, flag, threshold)  # noqa: N806
            rows.append(_row(direction, method, None, H / H[2, 2], truth, first.shape))
    return rows


def _row(
    direction: str,
    method: str,
    status: str | None,
    H: np.ndarray,  # noqa: N803
    truth: np.ndarray,
    shape: tuple[int, ...],
) -> dict:
    """One row of ``outcome``: H's transfer errors against the truth, summarized."""
    errors = transfer_errors(H, truth, shape)
    return {
        "direction": direction,
        "method": method,
        "status": status,
        "median_px": float(np.median(errors)),
        "p90_px": float(np.percentile(errors, 90)),
        "max_px": float(errors.max()),
        "points": int(errors.size),
    }


def main(argv: list[str] | None = None) -> None:
    """Print ``outcome`` as a Markdown table.

    Parameters
    ----------
    argv : list of str, optional
        The command line (default: ``sys.argv[1:]``): the data folder, by default ``FOLDER``.
    """
    arguments = sys.argv[1:] if argv is None else argv
    folder = Path(arguments[0]) if arguments else FOLDER
    print("| direction | H from | status | median [px] | p90 [px] | max [px] | grid points |")
    print("|---|---|---|---|---|---|---|")
    for row in outcome(folder):
        print(
            f"| {row['direction']} | {row['method']} | {row['status'] or '-'} | "
            f"{row['median_px']:.3f} | {row['p90_px']:.3f} | {row['max_px']:.3f} | "
            f"{row['points']} |"
        )


if __name__ == "__main__":
    main()
