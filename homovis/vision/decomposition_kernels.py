"""The homography decomposition compiled for a batch (Numba): every frame's (R, t/d, n)
solutions, their camera poses and the choice among them, in one call.

The method is Malis and Vargas' analytical decomposition (INRIA research report 6303, 2007),
the one ``cv2.decomposeHomographyMat`` implements; ``homovis.vision.decomposition`` documents
the conventions and keeps OpenCV's calls as the reference that the tests compare with.  For
a Euclidean homography H = R + t nᵀ scaled to a middle singular value of 1 (t = translation
/ d, nᵀ X = d in the target camera), the symmetric S = HᵀH - I has rank two; the opposites
of its 2 × 2 minors, M_ij, give the two normals up to scale from the row of S with the
largest |s_ii|, and

    ν = 2 sqrt(1 + tr S - M_00 - M_11 - M_22),  |t| = sqrt(2 + tr S - ν),
    ρ = sqrt(2 + tr S + ν),
    t*_a = |t| / 2 (sign(s_ii) ρ n_b - |t| n_a),  t*_b likewise with a and b swapped,
    R = H (I - 2 t* nᵀ / ν)  (negated if det R < 0),  t = R t*,

and the four solutions are (R_a, ±t_a, ±n_a) and (R_b, ±t_b, ±n_b).  Where S is below
``PURE_ROTATION`` in every entry (|t| small) the decomposition takes H for a rotation,
and the pose comes from the planar-motion form instead (``planar_pose``).
"""

from __future__ import annotations

import numpy as np

from homovis.core.compiled import copy_into, jit

# OpenCV's test for a pure rotation: max |S_ij| below this, S = HᵀH - I of the scaled H.
PURE_ROTATION = 1e-3
SOLUTIONS = 4  # at most, per frame
# Sweeps of the Jacobi eigenvalue iteration (a 3 x 3 matrix converges in 4 or 5).
JACOBI_SWEEPS = 8


@jit
def _gram(E: np.ndarray) -> np.ndarray:
    """EᵀE, written out (NumPy's matrix product calls BLAS: slow for 3 × 3)."""
    G = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            G[i, j] = E[0, i] * E[0, j] + E[1, i] * E[1, j] + E[2, i] * E[2, j]
    return G


@jit
def _middle_eigenvalue(M: np.ndarray) -> float:
    """The middle eigenvalue of a symmetric 3 × 3 matrix by cyclic Jacobi rotations, which
    overwrite M (accurate to rounding even for repeated eigenvalues, as when t is along n)."""
    for _ in range(JACOBI_SWEEPS):
        if M[0, 1] == 0.0 and M[0, 2] == 0.0 and M[1, 2] == 0.0:
            break
        for p, q in ((0, 1), (0, 2), (1, 2)):
            if M[p, q] == 0.0:
                continue
            theta = (M[q, q] - M[p, p]) / (2.0 * M[p, q])
            t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + np.sqrt(theta * theta + 1.0))
            c = 1.0 / np.sqrt(t * t + 1.0)
            s = t * c
            r = 3 - p - q  # the third index
            m_rp, m_rq = M[r, p], M[r, q]
            M[p, p] -= t * M[p, q]
            M[q, q] += t * M[p, q]
            M[p, q] = M[q, p] = 0.0
            M[r, p] = M[p, r] = c * m_rp - s * m_rq
            M[r, q] = M[q, r] = s * m_rp + c * m_rq
    a, b, c = M[0, 0], M[1, 1], M[2, 2]
    return a + b + c - max(a, b, c) - min(a, b, c)


@jit
def euclidean(H: np.ndarray, alpha_x: float) -> np.ndarray:
    """K⁻¹ H K for K = diag(α_x, α_x, 1), scaled to a middle singular value of 1.

    Parameters
    ----------
    H : numpy.ndarray
        (3, 3) homography of centred pixels.
    alpha_x : float
        The focal length [px].

    Returns
    -------
    numpy.ndarray
        (3, 3) the Euclidean homography R + t nᵀ (t = translation / d).
    """
    E = H.copy()
    E[0, 2] /= alpha_x
    E[1, 2] /= alpha_x
    E[2, 0] *= alpha_x
    E[2, 1] *= alpha_x
    E /= np.sqrt(_middle_eigenvalue(_gram(E)))
    return E


@jit
def _opposite_minor(S: np.ndarray, row: int, col: int) -> float:
    """Minus the minor of S without ``row`` and ``col``."""
    r1, r2 = (1, 2) if row == 0 else ((0, 2) if row == 1 else (0, 1))
    c1, c2 = (1, 2) if col == 0 else ((0, 2) if col == 1 else (0, 1))
    return S[r1, c2] * S[r2, c1] - S[r1, c1] * S[r2, c2]


@jit
def _sign(value: float) -> float:
    return 1.0 if value >= 0.0 else -1.0


@jit
def _unnormalized_normals(S: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The two normals up to scale, from the row of S with the largest |s_ii|, and that
    s_ii's sign."""
    root_0 = np.sqrt(max(_opposite_minor(S, 0, 0), 0.0))
    root_1 = np.sqrt(max(_opposite_minor(S, 1, 1), 0.0))
    root_2 = np.sqrt(max(_opposite_minor(S, 2, 2), 0.0))
    d_0, d_1, d_2 = abs(S[0, 0]), abs(S[1, 1]), abs(S[2, 2])
    i = 0 if d_0 >= d_1 and d_0 >= d_2 else (1 if d_1 >= d_2 else 2)
    a, b = np.empty(3), np.empty(3)
    if i == 0:
        e = _sign(_opposite_minor(S, 1, 2))
        a[0], a[1], a[2] = S[0, 0], S[0, 1] + root_2, S[0, 2] + e * root_1
        b[0], b[1], b[2] = S[0, 0], S[0, 1] - root_2, S[0, 2] - e * root_1
    elif i == 1:
        e = _sign(_opposite_minor(S, 0, 2))
        a[0], a[1], a[2] = S[0, 1] + root_2, S[1, 1], S[1, 2] - e * root_0
        b[0], b[1], b[2] = S[0, 1] - root_2, S[1, 1], S[1, 2] + e * root_0
    else:
        e = _sign(_opposite_minor(S, 0, 1))
        a[0], a[1], a[2] = S[0, 2] + e * root_1, S[1, 2] + root_0, S[2, 2]
        b[0], b[1], b[2] = S[0, 2] - e * root_1, S[1, 2] - root_0, S[2, 2]
    return a, b, _sign(S[i, i])


@jit
def _determinant(R: np.ndarray) -> float:
    return (
        R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
        - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
        + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0])
    )


@jit
def _rotation_into(
    E: np.ndarray, t_star: np.ndarray, n: np.ndarray, nu: float, R: np.ndarray
) -> None:
    """Into R: E (I - 2 t* nᵀ / ν) = E - (2 / ν) (E t*) nᵀ, negated if det R < 0."""
    for i in range(3):
        moved = (2.0 / nu) * (E[i, 0] * t_star[0] + E[i, 1] * t_star[1] + E[i, 2] * t_star[2])
        for j in range(3):
            R[i, j] = E[i, j] - moved * n[j]
    if _determinant(R) < 0.0:
        for i in range(3):
            for j in range(3):
                R[i, j] = -R[i, j]


@jit
def solutions(E: np.ndarray) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """Every (R, t, n) of a scaled Euclidean homography (module docstring).

    Parameters
    ----------
    E : numpy.ndarray
        (3, 3) K⁻¹ H K with a middle singular value of 1 (``euclidean``).

    Returns
    -------
    count : int
        4, or 1 for a pure rotation (t = n = 0).
    rotations, translations, normals : numpy.ndarray
        (4, 3, 3), (4, 3) [t / d, -], (4, 3); rows past ``count`` are zero.
    """
    rotations, translations, normals = np.zeros((4, 3, 3)), np.zeros((4, 3)), np.zeros((4, 3))
    count = _solutions_into(E, rotations, translations, normals)
    return count, rotations, translations, normals


@jit
def _solutions_into(
    E: np.ndarray, rotations: np.ndarray, translations: np.ndarray, normals: np.ndarray
) -> int:
    """``solutions`` written into given arrays (one allocation per batch, not per frame);
    returns the count.  With one solution, only ``rotations[0]`` is written."""
    S = _gram(E)
    for i in range(3):
        S[i, i] -= 1.0
    if np.max(np.abs(S)) < PURE_ROTATION:
        copy_into(rotations[0], E)
        return 1
    a, b, sign_sii = _unnormalized_normals(S)  # normalized in place below
    a /= np.sqrt(a @ a)
    b /= np.sqrt(b @ b)
    trace = S[0, 0] + S[1, 1] + S[2, 2]
    minors = _opposite_minor(S, 0, 0) + _opposite_minor(S, 1, 1) + _opposite_minor(S, 2, 2)
    nu = 2.0 * np.sqrt(max(1.0 + trace - minors, 0.0))
    t_norm, rho = np.sqrt(max(2.0 + trace - nu, 0.0)), np.sqrt(2.0 + trace + nu)
    half, scaled = 0.5 * t_norm, sign_sii * rho
    t_star = S[0]  # S is not read again: its first row holds t* (no allocation per frame)
    for k in range(2):
        n, other = (a, b) if k == 0 else (b, a)
        for i in range(3):
            t_star[i] = half * (scaled * other[i] - t_norm * n[i])
        R = rotations[2 * k]
        _rotation_into(E, t_star, n, nu, R)
        for i in range(3):
            t = R[i, 0] * t_star[0] + R[i, 1] * t_star[1] + R[i, 2] * t_star[2]
            translations[2 * k, i], translations[2 * k + 1, i] = t, -t
            normals[2 * k, i], normals[2 * k + 1, i] = n[i], -n[i]
        copy_into(rotations[2 * k + 1], R)
    return 4


@jit
def camera_pose(R: np.ndarray, t: np.ndarray, plane_distance: float) -> np.ndarray:
    """The current camera's pose from one solution: centre -Rᵀ t d, phi = atan2(R_02, R_00).

    Parameters
    ----------
    R : numpy.ndarray
        (3, 3) the solution's rotation.
    t : numpy.ndarray
        (3,) its translation over d [-].
    plane_distance : float
        d [m].

    Returns
    -------
    numpy.ndarray
        (3,) x [m], z [m], phi [rad].
    """
    pose = np.empty(3)
    _pose_into(R, t, plane_distance, pose)
    return pose


@jit
def _pose_into(R: np.ndarray, t: np.ndarray, plane_distance: float, pose: np.ndarray) -> None:
    """``camera_pose`` written into ``pose`` (3,)."""
    pose[0] = -(R[0, 0] * t[0] + R[1, 0] * t[1] + R[2, 0] * t[2]) * plane_distance
    pose[1] = -(R[0, 2] * t[0] + R[1, 2] * t[1] + R[2, 2] * t[2]) * plane_distance
    pose[2] = np.arctan2(R[0, 2], R[0, 0])


@jit
def planar_pose(E: np.ndarray, normal: np.ndarray, plane_distance: float) -> np.ndarray:
    """The pose from the planar-motion form E = R_y(phi) + t nᵀ with the known normal: row 1
    of E is (0, 1, 0) + t_y nᵀ, so its middle column gives t_x = E_01 / n_y and
    t_z = E_21 / n_y (exact for planar motion, n_y != 0), then
    phi = atan2(E_02 - t_x n_z, E_00 - t_x n_x).

    Parameters
    ----------
    E : numpy.ndarray
        (3, 3) the Euclidean homography (``euclidean``).
    normal : numpy.ndarray
        (3,) the plane's unit normal in OpenCV's sign (n'ᵀ X = d).
    plane_distance : float
        d [m].

    Returns
    -------
    numpy.ndarray
        (3,) x [m], z [m], phi [rad].
    """
    t_x, t_z = E[0, 1] / normal[1], E[2, 1] / normal[1]
    phi = np.arctan2(E[0, 2] - t_x * normal[2], E[0, 0] - t_x * normal[0])
    c, s = np.cos(phi), np.sin(phi)
    x = -(c * t_x - s * t_z) * plane_distance  # centre -R_y(phi)ᵀ (t_x, 0, t_z) d
    z = -(s * t_x + c * t_z) * plane_distance
    return np.array([x, z, phi])


@jit
def _normalized_float32(
    points_px: np.ndarray, used: np.ndarray, alpha_x: float, out: np.ndarray
) -> int:
    """Into ``out``: the used points in normalized coordinates (pixels / α_x) rounded to
    float32, as ``cv2.filterHomographyDecompByVisibleRefpoints`` takes them; returns how many."""
    count = 0
    for j in range(points_px.shape[0]):
        if used[j]:
            out[count, 0] = np.float32(points_px[j, 0] / alpha_x)
            out[count, 1] = np.float32(points_px[j, 1] / alpha_x)
            count += 1
    return count


@jit
def _visible(
    R: np.ndarray, n: np.ndarray, before: np.ndarray, after: np.ndarray, count: int
) -> bool:
    """Every point in front of both cameras: n·(x, y, 1) > 0 in the target image and
    (R n)·(x', y', 1) > 0 in the current one (the first ``count`` rows of ``before`` and
    ``after``, from ``_normalized_float32``), as OpenCV's filter tests them."""
    turned_0 = R[0, 0] * n[0] + R[0, 1] * n[1] + R[0, 2] * n[2]
    turned_1 = R[1, 0] * n[0] + R[1, 1] * n[1] + R[1, 2] * n[2]
    turned_2 = R[2, 0] * n[0] + R[2, 1] * n[1] + R[2, 2] * n[2]
    for j in range(count):
        if n[0] * before[j, 0] + n[1] * before[j, 1] + n[2] <= 0.0:
            return False
        if turned_0 * after[j, 0] + turned_1 * after[j, 1] + turned_2 <= 0.0:
            return False
    return True


@jit
def decompose_batch(
    H: np.ndarray,
    alpha_x: float,
    normal: np.ndarray,
    plane_distance: float,
    target_px: np.ndarray,
    current_px: np.ndarray,
    used: np.ndarray,
    runs: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The chosen pose of every run, as ``homovis.vision.decomposition.decompose`` chooses it.

    Parameters
    ----------
    H : numpy.ndarray
        (B, 3, 3) homographies of centred pixels, h22 = 1.
    alpha_x : float
        The focal length assumed [px].
    normal : numpy.ndarray
        (3,) the plane's unit normal as known, in OpenCV's sign (n'ᵀ X = d).
    plane_distance : float
        d [m].
    target_px, current_px : numpy.ndarray
        (B, N, 2) each run's plane matches [px, centred], target and current image.
    used : numpy.ndarray
        (B, N) bool, the matches H was fitted to; fewer than 4 skip the visibility test.
    runs : numpy.ndarray
        (B,) bool, the runs to decompose (the rest stay NaN).

    Returns
    -------
    poses : numpy.ndarray
        (B, 3) x [m], z [m], phi [rad]; NaN where not decomposed.
    candidates : numpy.ndarray
        (B, 4, 3) every solution's pose (NaN past ``count``).
    count : numpy.ndarray
        (B,) int, solutions per run (0: not decomposed).
    chosen : numpy.ndarray
        (B,) int, the chosen candidate (-1: none).
    """
    batch = H.shape[0]
    poses = np.full((batch, 3), np.nan)
    candidates = np.full((batch, SOLUTIONS, 3), np.nan)
    count, chosen = np.zeros(batch, np.int64), np.full(batch, -1, np.int64)
    rotations = np.empty((SOLUTIONS, 3, 3))
    translations, normals = np.empty((SOLUTIONS, 3)), np.empty((SOLUTIONS, 3))
    keep = np.empty(SOLUTIONS, np.bool_)
    before, after = np.empty((used.shape[1], 2)), np.empty((used.shape[1], 2))
    for b in range(batch):
        if not runs[b] or not np.isfinite(H[b]).all():
            continue
        E = euclidean(H[b], alpha_x)
        if _solutions_into(E, rotations, translations, normals) == 1:
            copy_into(poses[b], planar_pose(E, normal, plane_distance))
            copy_into(candidates[b, 0], poses[b])
            count[b], chosen[b] = 1, 0
            continue
        keep[:] = True
        matched = _normalized_float32(target_px[b], used[b], alpha_x, before)
        _normalized_float32(current_px[b], used[b], alpha_x, after)
        if matched >= 4:
            for k in range(SOLUTIONS):
                keep[k] = _visible(rotations[k], normals[k], before, after, matched)
            if not keep.any():
                keep[:] = True
        best, score = -1, -np.inf
        for k in range(SOLUTIONS):
            _pose_into(rotations[k], translations[k], plane_distance, candidates[b, k])
            alignment = normals[k, 0] * normal[0] + normals[k, 1] * normal[1]
            alignment += normals[k, 2] * normal[2]
            if keep[k] and alignment > score:
                best, score = k, alignment
        copy_into(poses[b], candidates[b, best])
        count[b], chosen[b] = SOLUTIONS, best
    return poses, candidates, count, chosen


@jit
def wrong_choices(
    candidates: np.ndarray, chosen: np.ndarray, truth: np.ndarray, far_m: float, far_rad: float
) -> np.ndarray:
    """Per run, whether the chosen candidate is farther than ``far_m`` in position or
    ``far_rad`` in heading from the candidate nearest the true pose (False where none was
    chosen).

    Parameters
    ----------
    candidates : numpy.ndarray
        (B, 4, 3) the solutions' poses (NaN: none), as ``decompose_batch`` returns them.
    chosen : numpy.ndarray
        (B,) int, the chosen candidate (-1: none).
    truth : numpy.ndarray
        (B, 3) the true camera poses, x [m], z [m], phi [rad].
    far_m, far_rad : float
        The distances that make a choice wrong [m], [rad].

    Returns
    -------
    numpy.ndarray
        (B,) bool.
    """
    wrong = np.zeros(chosen.shape[0], np.bool_)
    for b in range(chosen.shape[0]):
        if chosen[b] < 0:
            continue
        nearest, distance = 0, np.inf
        for k in range(SOLUTIONS):
            gap = np.hypot(candidates[b, k, 0] - truth[b, 0], candidates[b, k, 1] - truth[b, 1])
            if gap < distance:  # False for NaN
                nearest, distance = k, gap
        off = candidates[b, chosen[b]] - candidates[b, nearest]
        wrong[b] = np.hypot(off[0], off[1]) > far_m or abs(off[2]) > far_rad
    return wrong
