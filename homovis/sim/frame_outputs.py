"""One frame's measurements for a batch of runs, and the one rule for what a run keeps.

Every measurement source (exact, simulated images, rendered images) returns ``Outputs``.
The image sources share one hold rule (``hold_last_values``): a run without a usable
measurement this frame keeps its previous values (its status says why), and phi_t is held
at its last value while the epipoles are not measured, once there is a value to hold.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from homovis.generated.statuses import Status
from homovis.images.pair import PairMeasurement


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
    plane_rms_px : numpy.ndarray, optional
        (R,) the RMS residual of the plane matches H was fitted to, this frame [px] (NaN:
        not measured); image sources only.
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
    plane_rms_px: np.ndarray | None = None  # (R,) the plane fit's RMS residual [px]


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

    def outputs(
        self, status: np.ndarray, reliable: np.ndarray, fraction: np.ndarray, **optional
    ) -> Outputs:
        """The frame's ``Outputs`` with these held values.

        Parameters
        ----------
        status, reliable, fraction : numpy.ndarray
            (R,) as in ``Outputs``.
        **optional
            ``plane_inliers``, ``target_plane_px``, ``current_plane_px`` (simulated images),
            ``plane_rms_px``.

        Returns
        -------
        Outputs
        """
        return Outputs(
            self.h13,
            self.h33,
            self.phi,
            self.phi_t,
            status,
            reliable,
            fraction,
            self.H,
            self.epipole_current,
            self.epipole_target,
            **optional,
        )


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


class PairOutputs:
    """``Outputs`` of image front ends that give one ``PairMeasurement`` per run and frame
    (the rendered source, ``homovis track``), under the hold rule; a frame whose
    measurement has no usable H keeps the run's previous values with its own status.

    Parameters
    ----------
    runs : int
    """

    def __init__(self, runs: int) -> None:
        self.last = initial_outputs(runs)
        self._has_phi_t = np.zeros(runs, bool)

    def update(self, results: Sequence[PairMeasurement], target_features: Sequence[int]) -> Outputs:
        """This frame's ``Outputs`` from each run's measurement.

        Parameters
        ----------
        results : sequence of PairMeasurement
            One per run.
        target_features : sequence of int
            (R,) features of each run's target image: the share of them matched in this
            frame is its ``fraction_in_view`` [-].

        Returns
        -------
        Outputs
            Its status is the front end's own (it says ``PHI_T_HELD`` itself).
        """
        last = self.last
        h13, h33, phi, phi_t = (a.copy() for a in (last.h13, last.h33, last.phi, last.phi_t))
        H, e_c, e_t = last.H.copy(), last.epipole_current.copy(), last.epipole_target.copy()
        status = np.array([int(result.status) for result in results])
        matched = np.array([len(result.matches.target_px) for result in results])
        fraction = matched / np.maximum(1, np.asarray(target_features))
        measured = ~np.isin(status, (Status.TOO_FEW_POINTS, Status.BAD_HOMOGRAPHY))
        rms = np.full(len(results), np.nan)
        for run in np.flatnonzero(measured):
            result = results[int(run)]
            h13[run], h33[run], phi[run] = result.h13, result.h33, result.phi
            rms[run] = result.plane_rms_px
            H[run], phi_t[run] = result.H, result.phi_t
            if result.epipole_current is not None:
                e_c[run], e_t[run] = result.epipole_current, result.epipole_target
        reliable = status == Status.OK
        fresh = Outputs(h13, h33, phi, phi_t, status, reliable, fraction, H, e_c, e_t)
        held = hold_last_values(last, fresh, measured, self._has_phi_t)
        self.last = held.outputs(status, reliable, fraction, plane_rms_px=rms)
        return self.last
