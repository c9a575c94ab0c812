"""Section II, the perceptual model: the homography of eq. (1) and its entries (2)-(3).

Conventions (see the project README): the target camera is ``K[I|0]``, the
current camera ``K[R|t]`` with ``t = -R c``, ``c = (x, 0, z)``; the homography
maps target-image points to current-image points, ``p2 ~ H p1``.  The scene
plane is ``n^T X + d = 0`` in the target frame.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivation.symbols import alpha_x, alpha_y, d, n_x, n_y, n_z, phi, skew, x, x0, y0, z

ENTRY_NAMES = ("h11", "h12", "h13", "h21", "h22", "h23", "h31", "h32", "h33")


def calibration_matrix(centred: bool = False) -> sp.Matrix:
    """K of Section II; ``centred`` sets x0 = y0 = skew = 0 as the paper assumes."""
    if centred:
        return sp.Matrix([[alpha_x, 0, 0], [0, alpha_y, 0], [0, 0, 1]])
    return sp.Matrix([[alpha_x, skew, x0], [0, alpha_y, y0], [0, 0, 1]])


def rotation(angle: sp.Expr = phi) -> sp.Matrix:
    """R of the planar-motion constraint (Section II), a rotation about the camera y axis."""
    return sp.Matrix(
        [[sp.cos(angle), 0, sp.sin(angle)], [0, 1, 0], [-sp.sin(angle), 0, sp.cos(angle)]]
    )


def camera_centre() -> sp.Matrix:
    """c = (x, 0, z): the current optical centre in the target frame."""
    return sp.Matrix([x, 0, z])


def plane_normal() -> sp.Matrix:
    return sp.Matrix([n_x, n_y, n_z])


def homography_translation_form(centred: bool = False) -> sp.Matrix:
    """First form of eq. (1): K (R - t n^T / d) K^-1 with t = -R c."""
    K = calibration_matrix(centred)
    R = rotation()
    t = -R * camera_centre()
    return K * (R - t * plane_normal().T / d) * K.inv()


def homography_centre_form(centred: bool = False) -> sp.Matrix:
    """Second form of eq. (1): K R (I + c n^T / d) K^-1."""
    K = calibration_matrix(centred)
    return K * rotation() * (sp.eye(3) + camera_centre() * plane_normal().T / d) * K.inv()


def normalized_homography(centred: bool = False) -> sp.Matrix:
    """H of eq. (1) normalized by h22 as Section II prescribes, entries as they come (cheap;
    simplifying the general-K matrix takes about 20 s)."""
    H = homography_centre_form(centred)
    return H / H[1, 1]


@cache
def homography(centred: bool = False) -> sp.Matrix:
    """H of eq. (1), normalized by h22 as Section II prescribes, entries simplified."""
    return normalized_homography(centred).applyfunc(lambda e: sp.factor_terms(sp.simplify(e)))


@cache
def homography_entries() -> dict[str, sp.Expr]:
    """The nine entries of eq. (3): H for x0 = y0 = skew = 0, as functions of the pose."""
    H = homography(centred=True)
    return {name: H[i // 3, i % 3] for i, name in enumerate(ENTRY_NAMES)}


def controlled_outputs() -> tuple[sp.Expr, sp.Expr]:
    """The outputs chosen in Section IV-A: y = (h13, h33)."""
    entries = homography_entries()
    return entries["h13"], entries["h33"]
