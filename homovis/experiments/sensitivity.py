"""The sweeps of Section V: image noise (Fig. 4h), calibration (Fig. 5), plane parameters (Fig. 6).

Every point runs both controllers in the rigid world with image measurements from
the paper's start (-5 m, -15 m, 5 deg).  The calibration and plane sweeps use
sigma = 0.3 px (the paper's noise level of Fig. 4), so their spread over seeds is
the noise's; the noise sweep varies sigma itself.

* Fig. 5 (left): the controller assumes f = 6 mm (alpha_x = 600 px); the true focal
  length varies, with the same pixels, so the true alpha_x = f / 10 um.
* Fig. 5 (right): the controller centres pixel coordinates on the image centre
  (x0 = 0); the true principal point x0 varies.
* Wrong matches (not in the paper): a fraction of the current image's matches replaced
  by random pixels, H by OpenCV's USAC/MAGSAC++ and the epipoles by MSAC.
* Fig. 6: the true plane is d = 15 m, n_z = -0.69; the controller's estimates vary.
  The controller uses them only as the ratio n_z / d (eqs. 8-9), so the two sweeps
  are one effect seen along two axes; the report gives the ratio of each point.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from homovis.controllers.paper_law import Controller
from homovis.experiments.closed_loop import FIG4_START, LAWS
from homovis.model.camera import Camera
from homovis.sim.simulation import SimulationSettings
from homovis.sim.sweeps import SweepPoint

SWEEP_SIGMA_PX = 0.3


@dataclass(frozen=True)
class SweepPlan:
    """The values of each sweep and the seeds per point.

    Parameters
    ----------
    seeds : int
    noise_px : tuple of float
        [px].
    focal_length_mm : tuple of float
        True focal lengths [mm] (the controller assumes 6 mm).
    principal_point_px : tuple of float
        Principal-point offsets [px].
    plane_distance_m : tuple of float
        The d the controller assumes [m].
    plane_normal_z : tuple of float
        The n_z it assumes [-].
    outlier_fraction : tuple of float
        [-].
    """

    seeds: int
    noise_px: tuple[float, ...]
    focal_length_mm: tuple[float, ...]
    principal_point_px: tuple[float, ...]
    plane_distance_m: tuple[float, ...]
    plane_normal_z: tuple[float, ...]
    outlier_fraction: tuple[float, ...] = ()


FULL = SweepPlan(
    seeds=20,
    noise_px=(0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0),
    focal_length_mm=(4.0, 5.0, 6.0, 7.0, 8.0),
    principal_point_px=(-40.0, -20.0, 0.0, 20.0, 40.0),
    plane_distance_m=(5.0, 10.0, 15.0, 20.0, 30.0),
    plane_normal_z=(-0.3, -0.5, -0.69, -0.85, -1.0),
    outlier_fraction=(0.0, 0.1, 0.2, 0.3),
)
# Quick mode leaves out the nominal point of each sweep (f = 6 mm, x0 = 0, d = 15 m): at
# sigma = 0.3 px all three are the same runs, and the noise sweep's neighbours bracket them.
QUICK = SweepPlan(
    seeds=3,
    noise_px=(0.0, 1.0, 2.0),
    focal_length_mm=(4.0, 8.0),
    principal_point_px=(-40.0, 40.0),
    plane_distance_m=(5.0, 30.0),
    plane_normal_z=(-0.3, -1.0),
    outlier_fraction=(0.3,),
)
SWEEPS = {
    "noise": ("sigma_px", "Fig. 4(h): image noise sigma [px]"),
    "focal_length": ("true_focal_length_mm", "Fig. 5 (left): true focal length [mm]"),
    "principal_point": ("true_x0_px", "Fig. 5 (right): true principal point x0 [px]"),
    "plane_distance": ("estimated_d_m", "Fig. 6: controller's estimate of d [m]"),
    "plane_normal": ("estimated_n_z", "Fig. 6: controller's estimate of n_z [-]"),
    "outliers": ("outlier_fraction", "Wrong matches (robust path): fraction of wrong matches [-]"),
}


def sweep_points(plan: SweepPlan, seed: int = 0) -> list[SweepPoint]:
    """Every point of every sweep, for both laws.

    Parameters
    ----------
    plan : SweepPlan
    seed : int
        The first noise seed.

    Returns
    -------
    list of SweepPoint
    """
    points = []
    for law in LAWS:
        law_controller = Controller(law=law)
        base = SimulationSettings(
            controller=law_controller, measurement="image", sigma_px=SWEEP_SIGMA_PX, seed=seed
        )
        variants = [("noise", s, replace(base, sigma_px=s)) for s in plan.noise_px]
        variants += [
            ("focal_length", f, replace(base, camera=Camera.from_focal_length(f)))
            for f in plan.focal_length_mm
        ]
        variants += [
            ("principal_point", x0, replace(base, camera=Camera.from_focal_length(x0=x0)))
            for x0 in plan.principal_point_px
        ]
        variants += [
            ("plane_distance", d, replace(base, controller=replace(law_controller, d=d)))
            for d in plan.plane_distance_m
        ]
        variants += [
            ("plane_normal", n_z, replace(base, controller=replace(law_controller, n_z=n_z)))
            for n_z in plan.plane_normal_z
        ]
        variants += [
            ("outliers", f, replace(base, estimator="robust", outlier_fraction=f))
            for f in plan.outlier_fraction
        ]
        points += [
            SweepPoint(sweep, SWEEPS[sweep][0], float(value), settings, FIG4_START, plan.seeds)
            for sweep, value, settings in variants
        ]
    return points
