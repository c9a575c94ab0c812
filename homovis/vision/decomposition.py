"""The camera pose from a homography by decomposition (for the ``decomposition`` baseline).

Two implementations of one method: ``decompose`` calls OpenCV for one H and is the reference;
``decompose_runs`` computes the same solutions and the same choice for a whole batch in one
compiled call (``homovis.vision.decomposition_kernels``), and is what the controller runs.
``tests/vision/test_decomposition_kernels.py`` holds them together: the solutions of 10⁴
plane-induced H within 1e-9 times the condition number, the same choice on every recorded
frame, the commands within 1.2e-11 (measured; the issue asked 1e-12).

``cv2.decomposeHomographyMat`` (Malis & Vargas' analytical method) gives up to four
(R, t/d, n) solutions of H = K (R + t n'ᵀ / d) K⁻¹, where H maps target pixels to current
pixels, X_current = R X_target + t, and n' = -n is the plane normal in OpenCV's sign
(n'ᵀ X = d; this package writes nᵀ X + d = 0).  The solution is chosen in two steps:

1. where plane matches are given, ``cv2.filterHomographyDecompByVisibleRefpoints`` keeps the
   solutions that put every inlier point in front of both cameras;
2. among those, the one whose normal is closest to the controller's plane estimate.

The pose follows from the chosen solution: the heading phi = atan2(R_13, R_11) (a rotation
about the vertical axis) and the camera centre c = -Rᵀ t d in the target frame, so the
metric scale comes from the estimate of d.  A controller that decomposes H is therefore
given n and d, more than the paper's law (which uses n_z / d only).

OpenCV treats H as a pure rotation (one solution, t = 0) when ||HᵀH - I|| < 1e-3 for the
Euclidean H = K⁻¹ H K scaled to a middle singular value of 1, i.e. for |t| / d below about
7e-4: 1.1 cm at d = 15 m.  There the decomposition would stop seeing the translation, so the
pose is taken from the planar-motion form of the same H with the known normal instead:
H = R_y(phi) + t n'ᵀ / d has row 1 = (0, 1, 0) + t_y n'ᵀ, and its middle column gives
t_x = H_12 / n'_y, t_z = H_32 / n'_y (exact for planar motion, n'_y != 0), then
phi = atan2(H_13 - t_x n'_z, H_11 - t_x n'_x).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from homovis.core.compiled import kernel_array
from homovis.vision.decomposition_kernels import (
    camera_pose,
    decompose_batch,
    euclidean,
    planar_pose,
)


@dataclass(frozen=True)
class Decomposition:
    """The pose from one H, and the candidates it was chosen from.

    Parameters
    ----------
    pose : numpy.ndarray
        (3,) x [m], z [m], phi [rad] of the current camera; NaN if H could not be decomposed.
    candidates : numpy.ndarray
        (m, 3) every solution's pose, in OpenCV's order.
    chosen : int
        Index of ``pose`` among the candidates (-1: none).
    """

    pose: np.ndarray  # (3,) x [m], z [m], phi [rad]; NaN if H could not be decomposed
    candidates: np.ndarray  # (m, 3) every solution's pose, in OpenCV's order
    chosen: int  # index of ``pose`` among the candidates (-1: none)


def candidate_poses(
    H: np.ndarray, alpha_x: float, plane_distance: float
) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Every solution of OpenCV's decomposition of ``H``.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3) homography of centred pixels, h22 = 1.
    alpha_x : float
        The focal length assumed [px].
    plane_distance : float
        The plane distance d assumed [m] (it scales the translation).

    Returns
    -------
    poses : numpy.ndarray
        (m, 3) each solution's (x [m], z [m], phi [rad]).
    normals : numpy.ndarray
        (m, 3) each solution's plane normal, in OpenCV's sign.
    rotations : list of numpy.ndarray
        Each solution's (3, 3) rotation.
    """
    K = np.diag([alpha_x, alpha_x, 1.0])
    _, rotations, translations, normals = cv2.decomposeHomographyMat(H, K)
    poses = []
    for R, t in zip(rotations, translations, strict=True):
        poses.append(camera_pose(R, t.ravel(), float(plane_distance)))
    return np.array(poses), np.array([n.ravel() for n in normals]), list(rotations)


def decompose(
    H: np.ndarray,
    alpha_x: float,
    plane_normal: tuple[float, float, float],
    plane_distance: float,
    target_px: np.ndarray | None = None,
    current_px: np.ndarray | None = None,
) -> Decomposition:
    """The pose of the current camera from ``H``, chosen as the module docstring says.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3) homography of centred pixels, h22 = 1.
    alpha_x : float
        The focal length assumed [px].
    plane_normal : tuple of float
        The plane's unit normal, as known to the controller.
    plane_distance : float
        The plane distance d assumed [m].
    target_px, current_px : numpy.ndarray, optional
        (n, 2) H's inlier plane matches [px]: they pick the solutions with the points in
        front of both cameras.

    Returns
    -------
    Decomposition
    """
    if not np.isfinite(H).all():
        return Decomposition(np.full(3, np.nan), np.empty((0, 3)), -1)
    poses, normals, rotations = candidate_poses(H, alpha_x, plane_distance)
    if len(poses) == 1:  # OpenCV's pure rotation: |t| / d below its threshold
        pose = near_target_pose(H, alpha_x, plane_normal, plane_distance)
        return Decomposition(pose, pose[None], 0)
    keep = np.arange(len(poses))
    if target_px is not None and current_px is not None and len(target_px) >= 4:
        keep = _visible(rotations, normals, target_px, current_px, alpha_x)
        if not keep.size:  # no solution passes (noise): fall back to the normal alone
            keep = np.arange(len(poses))
    expected = -np.asarray(plane_normal, dtype=float)  # OpenCV's sign
    best = keep[int(np.argmax(normals[keep] @ expected))]
    return Decomposition(poses[best], poses, int(best))


def near_target_pose(
    H: np.ndarray, alpha_x: float, plane_normal: tuple[float, float, float], plane_distance: float
) -> np.ndarray:
    """The pose from H by the planar-motion form with the known normal (module docstring).

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3), h22 = 1.
    alpha_x : float
        The focal length assumed [px].
    plane_normal : tuple of float
        The plane's unit normal.
    plane_distance : float
        d [m].

    Returns
    -------
    numpy.ndarray
        (3,) x [m], z [m], phi [rad].
    """
    normal = -np.asarray(plane_normal, dtype=float)  # OpenCV's sign, n'ᵀ X = d
    E = euclidean(np.asarray(H, dtype=float), float(alpha_x))
    return planar_pose(E, normal, float(plane_distance))


def _visible(
    rotations: list[np.ndarray],
    normals: np.ndarray,
    target_px: np.ndarray,
    current_px: np.ndarray,
    alpha_x: float,
) -> np.ndarray:
    """Indices of the solutions that keep the points in front of both cameras (OpenCV)."""
    before = (target_px / alpha_x).astype(np.float32).reshape(-1, 1, 2)
    after = (current_px / alpha_x).astype(np.float32).reshape(-1, 1, 2)
    found = cv2.filterHomographyDecompByVisibleRefpoints(
        rotations, list(normals.reshape(-1, 3, 1)), before, after
    )
    return np.zeros(0, int) if found is None else np.asarray(found, dtype=int).ravel()


@dataclass(frozen=True)
class BatchDecomposition:
    """Every run's pose from its H, compiled (``homovis.vision.decomposition_kernels``).

    Parameters
    ----------
    poses : numpy.ndarray
        (R, 3) x [m], z [m], phi [rad] of each current camera; NaN where not decomposed.
    candidates : numpy.ndarray
        (R, 4, 3) each run's solutions' poses in OpenCV's order (NaN past ``count``).
    count : numpy.ndarray
        (R,) int, solutions per run: 4, 1 (pure rotation, planar form) or 0.
    chosen : numpy.ndarray
        (R,) int, index of ``poses`` among the candidates (-1: none).
    """

    poses: np.ndarray
    candidates: np.ndarray
    count: np.ndarray
    chosen: np.ndarray


def decompose_runs(
    H: np.ndarray,
    alpha_x: float,
    plane_normal: tuple[float, float, float],
    plane_distance: float,
    runs: np.ndarray,
    matches: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> BatchDecomposition:
    """``decompose`` for a batch of runs in one compiled call: the same solutions (to
    rounding) and the same choice.

    Parameters
    ----------
    H : numpy.ndarray
        (R, 3, 3) homographies of centred pixels, h22 = 1.
    alpha_x : float
        The focal length assumed [px].
    plane_normal : tuple of float
        The plane's unit normal, as known to the controller.
    plane_distance : float
        The plane distance d assumed [m].
    runs : numpy.ndarray
        (R,) bool, the runs to decompose.
    matches : tuple of numpy.ndarray, optional
        (target_px (R, n, 2), current_px (R, n, 2), inliers (R, n) bool): the plane matches
        [px] and which of them H was fitted to; they pick the solutions with the points in
        front of both cameras.

    Returns
    -------
    BatchDecomposition
    """
    H = np.ascontiguousarray(H, dtype=float)
    if matches is None:
        target_px = current_px = np.zeros((len(H), 0, 2))
        used = np.zeros((len(H), 0), bool)
    else:
        target_px, current_px, used = (kernel_array(a) for a in matches)
    normal = -np.asarray(plane_normal, dtype=float)  # OpenCV's sign
    found = decompose_batch(
        H, float(alpha_x), normal, float(plane_distance), target_px, current_px, used, runs
    )
    return BatchDecomposition(*found)
