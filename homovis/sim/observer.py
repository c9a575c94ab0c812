"""The extended Kalman filter between the front end and any controller (``observer="ekf"``).

The model is derived in ``derivation/observer.py`` and emitted to
``homovis.generated.observer``: the state s = (x_s, z_s, phi, c_s) (the offsets scaled by the
plane's inverse depth c_s = n_z / d, the heading, and c_s itself), its prediction over one
period under the command that was applied (an arc, with its Jacobian F), and the measurement
y = (h13, h33, phi, phi_t) of a state (with its Jacobian M).  Every frame the filter

1. predicts with the previous frame's applied (v, omega) (P+ = F P F^T + Q);
2. updates with the frame's measurement if the frame measured one (status OK or PHI_T_HELD;
   phi_t only where it came from the epipoles this frame), unless the normalized innovation
   squared exceeds the 99.9 % point of its chi-squared law (``GATE``): such a frame (wrong
   matches, a jump) is gated out and the filter keeps its prediction; after
   ``RESTART_AFTER_GATED`` gated frames in a row the filter has lost the robot (it would run
   on its prediction for ever) and restarts that run from the frame's measurement;
3. hands the controller y(s) in place of the raw h13, h33, phi, phi_t; with ``ekf-depth``, the
   y of its estimated position as a plane at the controller's assumed n_z / d would show it,
   so that a controller assuming a wrong n_z / d acts on the estimated metres.

The measurement noise R is set per frame from the front end's own plane fit, for the current
image's noise alone (the target image's is a bias, the same on every frame of a run, below):
the pixel noise sigma_hat is the one that explains the fit's RMS residual given how H maps the
target image (``homovis.vision.covariance.pixel_noise``: the residual carries both images'
noise, the target's scaled by H, so the RMS is about 2 sigma next to the target and 1.6 sigma
at 14 m); the (h13, h33) block is the fit's first-order covariance sigma_hat^2 (J^T J)^-1 over
the plane matches the frame used, and with phi where phi comes from H's first column
(``output_covariance``: it grows as the plane leaves the view, and h13 and h33 are correlated,
up to +-0.95 with the robot turned); phi and phi_t from the epipoles have sigma_hat times their
error per pixel at the state's distance from the target (``SENSITIVITY``, interpolated in log
distance), taken as half the variance of their error with both images noisy at 1 px.  The
first-order errors of the current image alone (``sensitivities`` at 0.1 px, with their 0.98
correlation) describe the innovations better but put phi_t's deviation near the target at 0.4x
this, where at 1-2 px the epipoles are far from first order, and the closed loops on the image
grid lost with them (docs/observer.md).  A frame without plane matches (rendered images,
tracking) takes sigma_hat = plane RMS / ``RMS_PER_SIGMA`` and the table for h13 and h33 too.
Exact measurements (no residual) get ``SIGMA_FLOOR_PX``.  The filter starts at a run's first
measured frame, with (x_s, z_s) from the de-rotated entries and c_s the controller's assumed
n_z / d (100 % uncertain).  It models the rigid world with the camera on the axle and no
latency; other settings are refused.

The filter's P leaves out the target image's noise, which shifts every frame of a run alike and
which no filter over frames can remove.  With ``consider_target`` (on the NumPy path) the
filter also carries how its error depends on that noise: e = e_w + T n, with n the target
image's errors (sigma_hat times ``TARGET_SENSITIVITY``, measured with only the target image
noisy) normalized to unit variance and constant over the run, and T propagated with the filter's own
gains (T+ = F T when predicting, (I - K M) T + K D when updating with the deviations D; at a
start, the inverse of the measurement's Jacobian times D).  ``P_with_target`` = P + T T^T is
then the covariance of the error with the target image counted (a consider covariance; it
changes neither the gains nor the estimate).  ``homovis.experiments.observer.consistency``
reports the NEES against both.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from homovis.core.compiled import kernel_array
from homovis.core.validation import InputError, require_choice
from homovis.generated import extended as derived_extended
from homovis.generated import observer as derived
from homovis.generated.statuses import Status
from homovis.sim import observer_kernel
from homovis.sim.frame_outputs import Outputs
from homovis.vision import covariance

# none: each frame's measurement; ekf: the filter's; ekf-depth: the filter's, in the units of
# the controller's assumed n_z / d (MeasurementFilter's ``rescale``)
OBSERVERS = ("none", "ekf", "ekf-depth")
# Standard deviation of each measured quantity's error per pixel of the current image's noise at
# these distances from the target, heading 0, on the line x = -0.3 rho (one run of
# ``python -m homovis.experiments.observer``, ``sensitivities``, 300 trials each): h13 and h33
# with the target image exact, at 0.1 px (first order; the filter takes them from the plane
# fit's own covariance where the frame has its matches); phi and phi_t as half the variance of
# their error with both images noisy at 1 px (the module docstring says why);
# TARGET_SENSITIVITY with only the target image noisy, at 0.1 px. tests/sim/test_observer.py
# measures two columns of each again within 2x.
SENSITIVITY_DISTANCES_M = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 24.0)
SENSITIVITY = {
    "h13": (0.134, 0.136, 0.141, 0.152, 0.178, 0.25, 0.358),  # [px / px]
    "h33": (0.000693, 0.000724, 0.000786, 0.00092, 0.00122, 0.00198, 0.00292),  # [1 / px]
    "phi": (0.00148, 0.00156, 0.00156, 0.00099, 0.00113, 0.00141, 0.0017),  # [rad / px]
    "phi_t": (0.0997, 0.0188, 0.0112, 0.00594, 0.00396, 0.00325, 0.00318),  # [rad / px]
}
TARGET_SENSITIVITY = {
    "h13": (0.131, 0.131, 0.13, 0.131, 0.134, 0.154, 0.184),
    "h33": (0.000679, 0.000694, 0.000725, 0.000786, 0.00091, 0.00116, 0.00141),
    "phi": (0.000863, 0.000877, 0.000881, 0.000884, 0.000888, 0.000898, 0.000908),
    "phi_t": (0.0368, 0.0191, 0.01, 0.00547, 0.00319, 0.00206, 0.00169),
}
RMS_PER_SIGMA = 1.6  # plane RMS / pixel noise without the matches to say better (test_frame.py)
SIGMA_FLOOR_PX = 0.05  # the noise assumed of a frame without a residual (exact)
GATE = {3: 16.27, 4: 18.47}  # chi-squared 99.9 % points for 3 and 4 measured values
# The controller sees the filter's position in its own plane units once c_s is known this well
# (relative standard deviation), blended in between the two.
RESCALE_FROM, RESCALE_BY = 0.2, 0.05
RESTART_AFTER_GATED = 10  # gated frames in a row (1 s at 10 frames/s) before a restart


@dataclass(frozen=True)
class ProcessNoise:
    """What the model leaves out per period: standard deviations of the pose's change.

    Parameters
    ----------
    position_m : float
        Of x and z per period, plus ``slip`` times the distance driven [m].
    heading_rad : float
        Of phi per period, plus ``slip`` times the turn [rad].
    slip : float
        Relative error of the applied motion [-].
    inverse_depth : float
        Relative change of c_s per period [-].
    """

    position_m: float = 0.0002
    heading_rad: float = 0.00005
    slip: float = 0.01
    inverse_depth: float = 1e-4


class MeasurementFilter:
    """The filter for a batch of R runs (module docstring).

    Parameters
    ----------
    runs : int
    alpha_x : float
        The focal length the controllers assume [px].
    c_s : float
        The assumed n_z / d [1/m], the filter's start value.
    period_s : float
        Control period [s].
    noise_scale : float
        Factor on the measurement noise model (1: as derived; a consistency check varies it).
    process : ProcessNoise, optional
    rescale : bool
        Hand the controller the measurement a plane at its assumed n_z / d would give for the
        estimated position (its x_hat, z_hat are then the estimated metres, whatever it
        assumes); False: y(s) itself.
    compiled : bool
        Run each frame as one compiled call (``homovis.sim.observer_kernel``); False: the
        NumPy reference below.
    consider_target : bool
        Also carry ``P_with_target`` (module docstring); needs ``compiled=False``.
    """

    def __init__(
        self,
        runs: int,
        alpha_x: float,
        c_s: float,
        period_s: float,
        noise_scale: float = 1.0,
        process: ProcessNoise | None = None,
        rescale: bool = False,
        compiled: bool = True,
        consider_target: bool = False,
    ) -> None:
        if consider_target and compiled:
            raise InputError("consider_target runs on the NumPy path: set compiled=False")
        self.alpha_x, self.c_s0, self.period_s = alpha_x, c_s, period_s
        self.rescale = rescale
        self.noise_scale, self.process = noise_scale, process or ProcessNoise()
        self.state = np.full((runs, 4), np.nan)
        self.P = np.zeros((runs, 4, 4))  # noqa: N815
        self.started = np.zeros(runs, bool)
        self.nis = np.full(runs, np.nan)  # the last update's normalized innovation squared
        self.measured_count = np.zeros(runs, int)  # values in that update (3 or 4)
        self.gated = np.zeros(runs, bool)
        self.gated_in_a_row = np.zeros(runs, int)
        self.restarts = np.zeros(runs, int)
        self.compiled = compiled
        self._constants = self._settings()
        # with consider_target: T, the error's dependence on the target image's noise
        self._target_map = np.zeros((runs, 4, 4)) if consider_target else None

    def step(self, seen: Outputs, v: np.ndarray, omega: np.ndarray) -> Outputs:
        """One frame: predict with the (v, omega) applied since the last, update, report.

        Parameters
        ----------
        seen : Outputs
            The front end's frame.
        v, omega : numpy.ndarray
            (R,) the command applied over the last period [m/s], [rad/s].

        Returns
        -------
        Outputs
            ``seen`` with h13, h33, phi, phi_t of the filtered state where the filter runs.
        """
        noise = frame_noise(seen, self.alpha_x, self.noise_scale, self.compiled)
        if self.compiled:
            return self._compiled_step(seen, noise, v, omega)
        self._predict(v, omega)
        fresh = np.isin(seen.status, (Status.OK, Status.PHI_T_HELD))
        self._start(seen, noise, fresh & ~self.started)
        self._update(seen, noise, fresh & self.started)
        self.gated_in_a_row = np.where(self.gated, self.gated_in_a_row + 1, 0)
        lost = self.gated_in_a_row >= RESTART_AFTER_GATED
        if lost.any():
            self.restarts += lost
            self.gated_in_a_row[lost] = 0
            self.started &= ~lost
            self._start(seen, noise, lost)
        y = self._outputs(in_assumed_units=self.rescale)
        keep = self.started
        return replace(
            seen,
            h13=np.where(keep, y[:, 0], seen.h13),
            h33=np.where(keep, y[:, 1], seen.h33),
            phi=np.where(keep, y[:, 2], seen.phi),
            phi_t=np.where(keep, y[:, 3], seen.phi_t),
        )

    def _compiled_step(
        self, seen: Outputs, noise: FrameNoise, v: np.ndarray, omega: np.ndarray
    ) -> Outputs:
        """``step`` as one call of ``observer_kernel.filter_step``."""
        measured = _columns((seen.h13, seen.h33, seen.phi, seen.phi_t), len(seen.h13))
        frame = (
            measured,
            np.asarray(seen.status, np.int64),
            np.asarray(seen.epipoles_reliable, bool),
            _float(noise.sigma_px),
            _float(noise.plane_block),
        )
        handed = np.empty_like(measured)
        observer_kernel.filter_step(
            self._arrays(), frame, _float(v), _float(omega), self._constants, *_TABLE, handed
        )
        h13, h33, phi, phi_t = np.ascontiguousarray(handed.T)
        return replace(seen, h13=h13, h33=h33, phi=phi, phi_t=phi_t)

    def _arrays(self) -> tuple:
        """The arrays the kernel updates in place, in its order."""
        return (
            self.state,
            self.P,
            self.started,
            self.nis,
            self.measured_count,
            self.gated,
            self.gated_in_a_row,
            self.restarts,
        )

    def _settings(self) -> np.ndarray:
        """The kernel's constants, in the order of ``observer_kernel.SETTINGS``."""
        q = self.process
        values = {
            "alpha_x": self.alpha_x,
            "c_s0": self.c_s0,
            "period_s": self.period_s,
            "noise_scale": self.noise_scale,
            "position_m": q.position_m,
            "heading_rad": q.heading_rad,
            "slip": q.slip,
            "inverse_depth": q.inverse_depth,
            "rescale": float(self.rescale),
            "gate_3": GATE[3],
            "gate_4": GATE[4],
            "rescale_from": RESCALE_FROM,
            "rescale_by": RESCALE_BY,
            "restart_after_gated": RESTART_AFTER_GATED,
            "nearest_m": SENSITIVITY_DISTANCES_M[0],
            "farthest_m": SENSITIVITY_DISTANCES_M[-1],
        }
        return np.array([float(values[name]) for name in observer_kernel.SETTINGS])

    def _predict(self, v: np.ndarray, omega: np.ndarray) -> None:
        if not self.started.any():
            return
        dt = self.period_s
        turn = omega * dt
        chord = v * dt * np.sinc(turn / 2 / np.pi)
        x_s, z_s, phi, c_s = self.state.T
        values = derived.observer_prediction(x_s, z_s, phi, c_s, chord, turn)
        predicted = _columns(values[:4], len(x_s))
        F = _matrix(values[4:], len(x_s))  # noqa: N806
        q = self.process
        position = np.abs(c_s) * (q.position_m + q.slip * np.abs(chord))
        heading = q.heading_rad + q.slip * np.abs(turn)
        Q = _diagonal(position, position, heading, q.inverse_depth * np.abs(c_s))  # noqa: N806
        P = F @ self.P @ np.swapaxes(F, -1, -2) + Q  # noqa: N806
        on = self.started
        self.state[on], self.P[on] = predicted[on], P[on]
        if self._target_map is not None:
            self._target_map[on] = (F @ self._target_map)[on]

    def _start(self, seen: Outputs, noise: FrameNoise, starting: np.ndarray) -> None:
        if not starting.any():
            return
        g13, g33 = derived_extended.derotated_entries(seen.h13, seen.h33, seen.phi, self.alpha_x)
        known = np.isfinite(self.state[:, 3])  # a restart keeps its estimate of n_z / d
        c_s = np.where(known, self.state[:, 3], self.c_s0)
        state = np.stack([g13 / self.alpha_x, g33 - 1.0, seen.phi, c_s], -1)
        no_phi_t = np.zeros(len(state), bool)  # the start's deviations: phi as if from H
        R = measurement_covariance(noise, state, no_phi_t)  # noqa: N806
        s = np.sqrt(np.diagonal(R, axis1=-2, axis2=-1))
        P = _diagonal(  # noqa: N806
            3 * s[:, 0] / self.alpha_x + 1e-3, 3 * s[:, 1] + 1e-3, 3 * s[:, 2] + 1e-3, np.abs(c_s)
        )
        self.state[starting], self.P[starting] = state[starting], P[starting]
        self.started |= starting
        if self._target_map is not None:
            # the start inverts the measurement of (x_s, z_s, phi): its error is that inverse
            # applied to the frame's, the target image's share included
            _, M = self._outputs(with_jacobian=True)  # noqa: N806
            inverse = np.linalg.inv(np.where(starting[:, None, None], M[:, :3, :3], np.eye(3)))
            start_map = np.zeros_like(P)
            start_map[:, :3, :3] = inverse * target_deviations(noise, state)[:, None, :3]
            self._target_map[starting] = start_map[starting]

    def _update(self, seen: Outputs, noise: FrameNoise, updating: np.ndarray) -> None:
        self.gated[:] = False
        self.nis[:] = np.nan
        if not updating.any():
            return
        y_hat, M = self._outputs(with_jacobian=True)  # noqa: N806
        measured = np.stack([seen.h13, seen.h33, seen.phi, seen.phi_t], -1)
        innovation = measured - y_hat
        innovation[:, 3] = (innovation[:, 3] + np.pi / 2) % np.pi - np.pi / 2  # phi_t: mod pi
        with_phi_t = seen.epipoles_reliable & (seen.status == Status.OK)
        R = measurement_covariance(noise, self.state, with_phi_t)  # noqa: N806
        innovation[~with_phi_t, 3] = 0.0  # no phi_t this frame: its row carries no information
        S = M @ self.P @ np.swapaxes(M, -1, -2) + R  # noqa: N806
        S_inv = np.linalg.inv(S)  # noqa: N806
        nis = np.einsum("ri,rij,rj->r", innovation, S_inv, innovation)
        count = np.where(with_phi_t, 4, 3)
        gate = np.where(count == 4, GATE[4], GATE[3])
        accept = updating & (nis <= gate)
        K = self.P @ np.swapaxes(M, -1, -2) @ S_inv  # noqa: N806
        state = self.state + np.einsum("rij,rj->ri", K, innovation)
        kept = np.eye(4) - K @ M
        # the Joseph form (observer_kernel._update): no cancellation after a vague prior
        P = kept @ self.P @ np.swapaxes(kept, -1, -2) + K @ R @ np.swapaxes(K, -1, -2)  # noqa: N806
        P = (P + np.swapaxes(P, -1, -2)) / 2  # noqa: N806
        if self._target_map is not None:  # at the predicted state, as R
            target = target_deviations(noise, self.state)
            target[~with_phi_t, 3] = 0.0
            updated = kept @ self._target_map + K * target[:, None, :]
            self._target_map[accept] = updated[accept]
        self.state[accept], self.P[accept] = state[accept], P[accept]
        self.nis = np.where(updating, nis, np.nan)
        self.measured_count = count
        self.gated = updating & ~accept

    @property
    def P_with_target(self) -> np.ndarray | None:  # noqa: N802
        """(R, 4, 4) P + T T^T: the error's covariance with the target image's noise counted
        (module docstring); None without ``consider_target``."""
        if self._target_map is None:
            return None
        return self.P + self._target_map @ np.swapaxes(self._target_map, -1, -2)

    def _outputs(self, with_jacobian: bool = False, in_assumed_units: bool = False):
        """y(s) and M; ``in_assumed_units``: of the scaled offsets a plane at the controller's
        assumed n_z / d would give for the estimated position (x_s c_0 / c_s, ...)."""
        x_s, z_s, phi, c_s = self.state.T
        if in_assumed_units:
            factor = self._rescaling(c_s)
            x_s, z_s = x_s * factor, z_s * factor
        with np.errstate(divide="ignore", invalid="ignore"):  # phi_t is undefined at z_s = 0
            values = derived.observer_measurement(x_s, z_s, phi, self.alpha_x)
        y = _columns(values[:4], len(x_s))
        if not with_jacobian:
            return y
        return y, _matrix(values[4:], len(x_s))

    def _rescaling(self, c_s: np.ndarray) -> np.ndarray:
        """c_0 / c_s, blended in as the estimate of c_s firms up: 1 while its relative standard
        deviation exceeds ``RESCALE_FROM``, c_0 / c_s once it is below ``RESCALE_BY``."""
        relative = np.sqrt(np.abs(self.P[:, 3, 3])) / np.abs(c_s)
        weight = np.clip((RESCALE_FROM - relative) / (RESCALE_FROM - RESCALE_BY), 0.0, 1.0)
        return 1.0 + np.nan_to_num(weight * (self.c_s0 / c_s - 1.0))

    def diagnostics(self) -> dict[str, np.ndarray]:
        """The filter's per-frame record: the state's c_s, the NIS, gated frames.

        Returns
        -------
        dict
            ``observer_c_s`` [1/m], ``observer_nis`` (NaN without an update),
            ``observer_values`` (3 or 4 per update), ``observer_gated`` (bool),
            ``observer_restarts`` (so far), each (R,).
        """
        return {
            "observer_c_s": self.state[:, 3].copy(),
            "observer_nis": self.nis.copy(),
            "observer_values": self.measured_count.copy(),
            "observer_gated": self.gated.copy(),
            "observer_restarts": self.restarts.copy(),
        }


def _float(values: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(values, float)


# the sensitivity tables as both paths read them: log distances, (4, n) errors per pixel of
# h13, h33, phi, phi_t (current image), (4, n) the target image's
_TABLE = (
    np.log(SENSITIVITY_DISTANCES_M),
    np.array([SENSITIVITY[name] for name in ("h13", "h33", "phi", "phi_t")]),
)
_UPPER = np.triu_indices(3)  # the order of FrameNoise.plane_block
_TARGET_TABLE = np.array([TARGET_SENSITIVITY[name] for name in ("h13", "h33", "phi", "phi_t")])


@dataclass(frozen=True)
class FrameNoise:
    """What a frame says of its own noise (module docstring).

    Parameters
    ----------
    sigma_px : numpy.ndarray
        (R,) the per-axis pixel noise of each image, from the plane fit's residual, times the
        filter's ``noise_scale`` [px].
    plane_block : numpy.ndarray
        (R, 6) the covariance of h13 [px], h33 [-] and phi from H's first column [rad] from the
        current image's noise, first order in the plane matches (``homovis.vision.covariance``),
        its upper triangle row by row; NaN where the frame carries no plane matches.
    """

    sigma_px: np.ndarray
    plane_block: np.ndarray


def frame_noise(
    seen: Outputs, alpha_x: float, noise_scale: float = 1.0, compiled: bool = True
) -> FrameNoise:
    """The frame's pixel noise and its plane fit's (h13, h33, phi) covariance (module docstring).

    Parameters
    ----------
    seen : Outputs
        The front end's frame; with its plane matches (simulated images) both come from them,
        else sigma is the plane RMS / ``RMS_PER_SIGMA`` and the block is NaN.
    alpha_x : float
        The focal length the front end assumed [px].
    noise_scale : float
        Factor on sigma [-].
    compiled : bool
        One compiled call for the batch (``covariance.frame_noise_batch``); False: the NumPy
        functions of ``homovis.vision.covariance``, which give the same to rounding.

    Returns
    -------
    FrameNoise
    """
    runs = len(seen.h13)
    rms = np.full(runs, np.nan) if seen.plane_rms_px is None else seen.plane_rms_px
    inliers, target_px = seen.plane_inliers, seen.target_plane_px
    if inliers is None or target_px is None:
        sigma = _floored(rms / RMS_PER_SIGMA)
        return FrameNoise(sigma * noise_scale, np.full((runs, len(_UPPER[0])), np.nan))
    if compiled:
        sigma, block = np.empty(runs), np.empty((runs, len(_UPPER[0])))
        arrays = (kernel_array(seen.H), kernel_array(target_px), kernel_array(inliers))
        floor = float(SIGMA_FLOOR_PX)
        covariance.frame_noise_batch(*arrays, _float(rms), float(alpha_x), floor, (sigma, block))
        return FrameNoise(sigma * noise_scale, block * noise_scale**2)
    information, norms = covariance.homography_information(seen.H, target_px, inliers)
    sigma = covariance.pixel_noise(rms, norms, inliers)
    sigma = _floored(sigma)
    block = covariance.output_covariance(seen.H, information, sigma, alpha_x)
    return FrameNoise(sigma * noise_scale, block[:, _UPPER[0], _UPPER[1]] * noise_scale**2)


def _floored(sigma_px: np.ndarray) -> np.ndarray:
    """sigma at least ``SIGMA_FLOOR_PX``, the floor where it is unknown (NaN) [px]."""
    return np.fmax(np.nan_to_num(sigma_px, nan=0.0), SIGMA_FLOOR_PX)


def _per_pixel(state: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """(R, k) a table's rows interpolated at each state's distance from the target."""
    distance = np.hypot(state[:, 0], state[:, 1]) / np.abs(state[:, 3])
    nearest, farthest = SENSITIVITY_DISTANCES_M[0], SENSITIVITY_DISTANCES_M[-1]
    where = np.log(np.clip(np.nan_to_num(distance, nan=1.0), nearest, farthest))
    return np.stack([np.interp(where, _TABLE[0], row) for row in rows], -1)


def measurement_covariance(
    noise: FrameNoise, state: np.ndarray, with_phi_t: np.ndarray
) -> np.ndarray:
    """R, the covariance of the frame's (h13, h33, phi, phi_t) from the current image's noise.

    Parameters
    ----------
    noise : FrameNoise
    state : numpy.ndarray
        (R, 4) the filter's state, whose distance picks the table's column.
    with_phi_t : numpy.ndarray of bool
        (R,) phi and phi_t came from the epipoles; else phi came from H and phi_t is not used
        (its variance 1e12).

    Returns
    -------
    numpy.ndarray
        (R, 4, 4): the plane fit's block for (h13, h33), and phi with them where it came from
        H, where known; the table's deviations elsewhere.
    """
    R = _diagonal(*(noise.sigma_px[:, None] * _per_pixel(state, _TABLE[1])).T)  # noqa: N806
    R[~with_phi_t, 3, 3] = 1e12
    plane = np.full((len(R), 3, 3), np.nan)
    plane[:, _UPPER[0], _UPPER[1]] = noise.plane_block
    plane[:, _UPPER[1], _UPPER[0]] = noise.plane_block
    known = np.isfinite(noise.plane_block).all(-1)
    R[known, :2, :2] = plane[known, :2, :2]
    from_h = known & ~with_phi_t
    R[from_h, :3, :3] = plane[from_h]
    return R


def target_deviations(noise: FrameNoise, state: np.ndarray) -> np.ndarray:
    """The deviations of the frame's values that the target image's noise gives
    (``TARGET_SENSITIVITY``), the bias ``consider_target`` counts.

    Parameters
    ----------
    noise : FrameNoise
        Its sigma_px [px] (both images are taken to be equally noisy).
    state : numpy.ndarray
        (R, 4) the filter's state, whose distance picks the table's column.

    Returns
    -------
    numpy.ndarray
        (R, 4) of h13 [px], h33 [-], phi [rad], phi_t [rad].
    """
    return noise.sigma_px[:, None] * _per_pixel(state, _TARGET_TABLE)


def _columns(entries, runs: int) -> np.ndarray:
    """(R, n) from n entries, each (R,) or a scalar."""
    out = np.empty((runs, len(entries)))
    for column, entry in enumerate(entries):
        out[:, column] = entry
    return out


def _matrix(entries, runs: int) -> np.ndarray:
    """(R, 4, 4) from 16 row-major entries, each (R,) or a scalar."""
    return _columns(entries, runs).reshape(runs, 4, 4)


def _diagonal(*deviations) -> np.ndarray:
    """(R, 4, 4) covariances with these standard deviations on the diagonal."""
    arrays = np.broadcast_arrays(*(np.asarray(d, float) for d in deviations))
    return np.einsum("ri,ij->rij", np.stack(arrays, -1) ** 2, np.eye(4))


def require_observer_settings(
    observer: str, world: str, camera_offset, latency: int, realtime: bool
):
    """Refuse settings the filter does not model.

    Parameters
    ----------
    observer : str
        One of ``OBSERVERS``.
    world : str
    camera_offset : tuple of float
    latency : int
    realtime : bool

    Raises
    ------
    InputError
        For an unknown observer, or ``ekf`` with another world than ``rigid``, a camera
        offset, latency or real time.
    """
    require_choice("observer", observer, OBSERVERS)
    if observer == "none":
        return
    if world != "rigid" or tuple(camera_offset) != (0.0, 0.0) or latency or realtime:
        raise InputError(
            f"observer {observer!r} models the rigid world with the camera on the axle, no latency "
            "and no real time (world='rigid', camera_offset=(0, 0), latency_frames=0, "
            "realtime=False)"
        )
