"""One frame of ``ImageMeasurement`` compiled for a batch (Numba): every run's image, its
measurement and the hold rule in one call.

For each run the kernel projects the scene from the camera's pose (``project_points``), adds
the frame's noise and wrong matches, pairs the points seen in both images, measures the frame
with the front end's one-frame kernel (``homovis.vision.kernels.frame_into``: the DLT, the
epipoles and the angles) and applies the hold rule of ``homovis.sim.frame_outputs``: a run
without enough matches gets TOO_FEW_POINTS, one whose estimate fails or is not finite or fits
its plane matches worse than ``MAX_PLANE_RMS_PX`` gets BAD_HOMOGRAPHY, and both keep their
previous values; phi_t is held where it did not come from the epipoles (PHI_T_HELD).  The
robust estimator (OpenCV's USAC per frame) is not compiled: ``ImageMeasurement`` measures it
on its NumPy path, which stays the reference of this one
(``tests/sim/test_image_kernel.py`` holds the two equal on recorded poses).
"""

from __future__ import annotations

import numpy as np

from homovis.core.compiled import copy_into, jit
from homovis.generated.statuses import Status
from homovis.model.camera import project_points
from homovis.vision.kernels import OK as ESTIMATE_OK
from homovis.vision.kernels import frame_into
from homovis.vision.limits import MAX_PLANE_RMS_PX, MIN_OFFPLANE_MATCHES, MIN_PLANE_MATCHES

OK, PHI_T_HELD = int(Status.OK), int(Status.PHI_T_HELD)
TOO_FEW_POINTS, BAD_HOMOGRAPHY = int(Status.TOO_FEW_POINTS), int(Status.BAD_HOMOGRAPHY)


@jit
def _imaged(pixels, visible, draws, sigma, outliers, half) -> None:
    """A run's projected pixels with the noise, the wrong matches and NaN where unseen, in
    place (``homovis.model.views.take_view``)."""
    noise, wrong, replacement = draws
    for k in range(pixels.shape[0]):
        if sigma > 0:
            for axis in range(2):
                pixels[k, axis] = pixels[k, axis] + sigma * noise[k, axis]
        if outliers > 0 and visible[k] and wrong[k] < outliers:
            for axis in range(2):
                pixels[k, axis] = half[axis] * (2.0 * replacement[k, axis] - 1.0)
        if not visible[k]:
            pixels[k, 0] = pixels[k, 1] = np.nan


@jit
def _is_good(H, rms, phi, phi_t) -> bool:
    """A usable estimate: finite H, angles and a plane RMS within ``MAX_PLANE_RMS_PX``."""
    return (
        np.isfinite(H).all() and rms <= MAX_PLANE_RMS_PX and np.isfinite(phi) and np.isfinite(phi_t)
    )


@jit
def _measured(target_px, pixels, seen, hypotheses, n, front_end, estimates):
    """(measured, phi, phi_t, reliable, rms) of one run's frame: ``frame_into`` on the points
    both images see, and whether its estimate is usable (``estimates``: H, e_c, e_t written)."""
    planar, alpha_x, thresholds, iterations = front_end
    H, e_c, e_t = estimates  # noqa: N806
    matches = (target_px[:n], pixels[:n], seen[:n], target_px[n:], pixels[n:], seen[n:], hypotheses)
    epipole_inliers = np.zeros(len(seen) - n, np.bool_)
    rms, _, phi, phi_t, reliable, code, _ = frame_into(
        matches, planar, alpha_x, thresholds, iterations, (H, e_c, e_t, epipole_inliers)
    )
    measured = code == ESTIMATE_OK and _is_good(H, rms, phi, phi_t)
    return measured, phi, phi_t, reliable, rms


@jit
def _run_frame(r, pixels, visible, draws, imaging, scene, target, front_end, last, held, out):
    """Run ``r``'s frame of ``image_frame``, in place (``held``: has_phi_t)."""
    K, half, sigma, outliers = imaging  # noqa: N806
    points, n = scene
    h13, h33, phi, phi_t, status, reliable, fraction, H, e_c, e_t, inliers, rms, current = out
    _imaged(pixels, visible, (draws[0][r], draws[1][r], draws[2][r]), sigma, outliers, half)
    copy_into(current[r], pixels[:n])
    fraction[r] = visible.sum() / points.shape[0]
    seen = target[1][r] & visible
    usable = seen[:n].sum() >= MIN_PLANE_MATCHES and seen[n:].sum() >= MIN_OFFPLANE_MATCHES
    estimate = np.full((3, 3), np.nan)
    measured, phi_r, phi_t_r, reliable_r, rms_r = False, np.nan, np.nan, False, np.nan
    if usable:
        measured, phi_r, phi_t_r, reliable_r, rms_r = _measured(
            target[0][r], pixels, seen, draws[3][r], n, front_end, (estimate, e_c[r], e_t[r])
        )
    status[r] = OK if measured else (BAD_HOMOGRAPHY if usable else TOO_FEW_POINTS)
    take_phi_t = measured and (reliable_r or not held[r]) and np.isfinite(phi_t_r)
    held[r] = held[r] or take_phi_t
    if measured:
        copy_into(H[r], estimate)
        copy_into(inliers[r], seen[:n])
        reliable[r], rms[r] = reliable_r, rms_r
    else:  # the previous frame's values
        copy_into(H[r], last[4][r])
        copy_into(e_c[r], last[5][r])
        copy_into(e_t[r], last[6][r])
        inliers[r], reliable[r], rms[r] = False, False, np.nan
    h13[r] = H[r, 0, 2] if measured else last[0][r]
    h33[r] = H[r, 2, 2] if measured else last[1][r]
    phi[r] = phi_r if measured else last[2][r]
    phi_t[r] = phi_t_r if take_phi_t else last[3][r]
    if measured and not take_phi_t:
        status[r] = PHI_T_HELD


@jit
def image_frame(runs, pose, imaging, scene, draws, target, front_end, last, has_phi_t, out):
    """One frame of the runs ``runs``, in place (module docstring).

    Parameters
    ----------
    runs : tuple of int
        (first, stop): the runs this call measures (the others' rows are left alone, so that
        threads can share a batch; the kernel holds no GIL).
    pose : numpy.ndarray
        (R, 3) the camera poses x [m], z [m], phi [rad].
    imaging : tuple
        (K (3, 3) [px], half the image size (2,) [px], sigma [px], share of wrong matches).
    scene : tuple
        (points (N, 3) [m], plane points first; n, the number of plane points).
    draws : tuple
        (noise (R, N, 2), wrong-match uniforms (R, N), their pixels' uniforms (R, N, 2),
        epipole hypotheses' uniforms (R, hypotheses, 2)).
    target : tuple
        The target view: pixels (R, N, 2) [px] and visibility (R, N).
    front_end : tuple
        (planar, alpha_x [px], thresholds, iterations) as ``frame_into`` takes them.
    last : tuple
        The previous frame's h13, h33, phi, phi_t (R,), H (R, 3, 3), e_c, e_t (R, 3).
    has_phi_t : numpy.ndarray of bool
        (R,) runs that have had a phi_t; updated.
    out : tuple
        Written: h13, h33, phi, phi_t, status, reliable, fraction in view, H, e_c, e_t, plane
        inliers (R, n), plane RMS (R,) [px], current plane pixels (R, n, 2) [px].
    """
    K, half = imaging[0], imaging[1]  # noqa: N806
    first, stop = runs
    poses = pose[first:stop]
    pixels, visible = project_points(scene[0], poses, K, 2.0 * half[0], 2.0 * half[1])
    for r in range(first, stop):
        k = r - first
        _run_frame(
            r, pixels[k], visible[k], draws, imaging, scene, target, front_end, last, has_phi_t, out
        )
