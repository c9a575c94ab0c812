"""One frame's measurements for a batch of runs, and the one rule for what a run keeps.

Every measurement source (exact, simulated images, rendered images) returns ``Outputs``.
The image sources share one hold rule (``hold_last_values``): a run without a usable
measurement this frame keeps its previous values (its status says why), and phi_t is held
at its last value while the epipoles are not measured, once there is a value to hold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Outputs:
    """One frame's measurements for a batch of R runs (arrays have the runs first).

    Parameters
    ----------
    h13, h33 : numpy.ndarray
        (R,) [px], [-], h22 = 1.
    phi, phi_t : numpy.ndarray
        (R,) [rad].
    status : numpy.ndarray of int
        (R,) ``Status`` codes.
    epipoles_reliable : numpy.ndarray of bool
        (R,).
    fraction_in_view : numpy.ndarray
        (R,) share of the scene in the image [-].
    H : numpy.ndarray
        (R, 3, 3), h22 = 1.
    epipole_current, epipole_target : numpy.ndarray
        (R, 3) unit norm (NaN where unknown).
    plane_inliers : numpy.ndarray of bool, optional
        (R, n), simulated images only.
    target_plane_px, current_plane_px : numpy.ndarray, optional
        (R, n, 2) the plane matches in the target image and this frame [px] (NaN: not seen).
    """

    h13: np.ndarray  # (R,) [px], h22 = 1
    h33: np.ndarray  # (R,)
    phi: np.ndarray  # (R,) [rad]
    phi_t: np.ndarray  # (R,) [rad]
    status: np.ndarray  # (R,) Status codes
    epipoles_reliable: np.ndarray  # (R,) bool
    fraction_in_view: np.ndarray  # (R,)
    H: np.ndarray  # (R, 3, 3), h22 = 1
    epipole_current: np.ndarray  # (R, 3), unit norm (NaN where unknown)
    epipole_target: np.ndarray  # (R, 3)
    plane_inliers: np.ndarray | None = None  # (R, n) bool, simulated images only
    target_plane_px: np.ndarray | None = None  # (R, n, 2) the plane matches, target image
    current_plane_px: np.ndarray | None = None  # (R, n, 2) and this frame (NaN: not seen)


@dataclass(frozen=True)
class Held:
    """The values a frame reports after the hold rule, and where phi_t was held.

    Parameters
    ----------
    h13, h33, phi, phi_t : numpy.ndarray
        (R,) as in ``Outputs``.
    H : numpy.ndarray
        (R, 3, 3).
    epipole_current, epipole_target : numpy.ndarray
        (R, 3).
    phi_t_held : numpy.ndarray of bool
        (R,) measured this frame, phi_t kept from before.
    """

    h13: np.ndarray
    h33: np.ndarray
    phi: np.ndarray
    phi_t: np.ndarray
    H: np.ndarray
    epipole_current: np.ndarray
    epipole_target: np.ndarray
    phi_t_held: np.ndarray  # (R,) bool: measured this frame, phi_t kept from before


def hold_last_values(
    last: Outputs, fresh: Outputs, measured: np.ndarray, has_phi_t: np.ndarray
) -> Held:
    """The one hold rule of the image sources.

    Parameters
    ----------
    last : Outputs
        What each run reported on its previous frame.
    fresh : Outputs
        This frame's new values (any value where ``measured`` is False); its
        ``epipoles_reliable`` says where phi_t was measured from the epipoles.
    measured : numpy.ndarray of bool
        (R,) runs with a usable measurement this frame.
    has_phi_t : numpy.ndarray of bool
        (R,) runs that have had a phi_t; updated in place.

    Returns
    -------
    Held
        h13, h33, phi, H and the epipoles from ``fresh`` where measured, else from ``last``;
        phi_t from ``fresh`` where measured, finite and either measured from the epipoles or
        the run's first (before it, the front end's value is the best there is), else from
        ``last``.
    """
    take_phi_t = measured & (fresh.epipoles_reliable | ~has_phi_t) & np.isfinite(fresh.phi_t)
    has_phi_t |= take_phi_t
    rows, vectors = measured, measured[:, None]
    return Held(
        np.where(rows, fresh.h13, last.h13),
        np.where(rows, fresh.h33, last.h33),
        np.where(rows, fresh.phi, last.phi),
        np.where(take_phi_t, fresh.phi_t, last.phi_t),
        np.where(vectors[..., None], fresh.H, last.H),
        np.where(vectors, fresh.epipole_current, last.epipole_current),
        np.where(vectors, fresh.epipole_target, last.epipole_target),
        measured & ~take_phi_t,
    )


def initial_outputs(runs: int) -> Outputs:
    """What a run reports before its first good frame: H = I, no motion (never tracked: the
    trajectories start at a run's first valid frame).

    Parameters
    ----------
    runs : int

    Returns
    -------
    Outputs
    """
    zeros, unknown = np.zeros(runs), np.full((runs, 3), np.nan)
    identity = np.broadcast_to(np.eye(3), (runs, 3, 3)).copy()
    flags = zeros.astype(bool)
    return Outputs(
        zeros,
        zeros + 1.0,
        zeros,
        zeros,
        zeros.astype(int),
        flags,
        zeros,
        identity,
        unknown,
        unknown,
    )
