"""Where the decoupling matrix L is invertible: a dense scan of det L (Section IV-B, eq. 11).

The paper argues that det L never vanishes in the "field of work": target and
scene in view (|phi|, |phi_t| <= 40 deg), lateral offset smaller than depth,
plane in front (n_z < 0).  ``scan`` evaluates the generated det L(x, z, phi) on
a grid and reports the smallest |det L| relative to its value at the target,
and every grid point where det L has the opposite sign of that value (a sign
change means det L crossed zero between the target and that pose).

Run ``python -m homovis.controllers.singularity`` for the table quoted in docs/derivation.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homovis import generated

ALPHA_X = 600.0  # det L scales with alpha_x; the sign and its zero set do not depend on it.


@dataclass(frozen=True)
class Region:
    """A box of robot poses; x is sampled as -z tan(phi_t), so |x| <= |z| tan(phi_t_max).

    Parameters
    ----------
    name : str
        Its label in the table.
    z_m : tuple of float
        (smallest, largest) depth z [m].
    phi_max_deg, phi_t_max_deg : float
        Largest |phi| and |phi_t| [deg].
    """

    name: str
    z_m: tuple[float, float]
    phi_max_deg: float = 40.0
    phi_t_max_deg: float = 40.0


@dataclass(frozen=True)
class Scan:
    """det L over one region for one model, over every plane of the scan.

    Parameters
    ----------
    model : str
        The kinematic model.
    region : str
        The region's name.
    points : int
        Grid poses scanned: those in front of the plane, summed over the planes.
    min_relative_det : float
        Min over the grid of det L / det L(target) [-].
    opposite_sign : int
        Grid points where det L has the opposite sign of det L(target).
    first_crossing : float
        Min of |z| |n_z| / d over those points (NaN if none): how far towards the plane the
        first sign change lies [-].
    worst_pose : tuple of float
        (x [m], z [m], phi [deg], n_z, d [m]) at the minimum.
    """

    model: str
    region: str
    points: int  # grid poses scanned: those in front of the plane, summed over the planes
    min_relative_det: float  # min over the grid of det L / det L(target)
    opposite_sign: int  # grid points where det L has the opposite sign of det L(target)
    first_crossing: float  # min of |z| |n_z| / d over those points (nan if none): how far
    # along the way to the plane, as a fraction of its depth on the target axis
    worst_pose: tuple[float, float, float, float, float]  # (x, z, phi_deg, n_z, d) at the min


FIELD_OF_WORK = Region("target ahead (z < 0)", (-40.0, -0.25))
TARGET_BEHIND = Region("target behind (z > 0)", (0.25, 40.0))
PLANES = [(n_z, d) for n_z in (-1.0, -0.69, -0.3) for d in (5.0, 15.0, 30.0)]


def scan(model: str, region: Region, resolution: int = 81, planes=PLANES) -> Scan:
    """Evaluate det L over the region for each plane (n_z, d) (module docstring).

    Parameters
    ----------
    model : str
        ``printed`` or ``rigid``.
    region : Region
        The poses.
    resolution : int
        Grid points per axis.
    planes : list of tuple
        (n_z, d [m]) of each plane.

    Returns
    -------
    Scan
    """
    module = generated.MODELS[model]
    z = np.linspace(*region.z_m, 2 * resolution)
    phi = np.deg2rad(np.linspace(-region.phi_max_deg, region.phi_max_deg, resolution))
    phi_t = np.deg2rad(np.linspace(-region.phi_t_max_deg, region.phi_t_max_deg, resolution))
    Z, PHI, PHI_T = np.meshgrid(z, phi, phi_t, indexing="ij")
    X = -Z * np.tan(PHI_T)
    worst_value, worst_pose = np.inf, (0.0, 0.0, 0.0, 0.0, 0.0)
    opposite = scanned = 0
    first_crossing = np.nan
    for n_z, d in planes:
        # Keep poses whose optical centre is on the target's side of the plane (taken with
        # n_x = 0: det L does not depend on n_x, the side test would).
        in_front = n_z * Z + d > 0
        scanned += int(np.count_nonzero(in_front))
        det = module.decoupling_determinant_pose(X, Z, PHI, ALPHA_X, n_z, d)
        at_target = module.decoupling_determinant_pose(0.0, 0.0, 0.0, ALPHA_X, n_z, d)
        relative = np.where(in_front, det / at_target, np.inf)
        crossed = relative < 0
        opposite += int(np.count_nonzero(crossed))
        if crossed.any():
            first_crossing = np.fmin(first_crossing, np.min(np.abs(Z[crossed]) * -n_z / d))
        i = np.unravel_index(np.argmin(relative), relative.shape)
        if relative[i] < worst_value:
            worst_value = float(relative[i])
            worst_pose = (float(X[i]), float(Z[i]), float(np.rad2deg(PHI[i])), n_z, d)
    return Scan(
        model,
        region.name,
        scanned,
        worst_value,
        opposite,
        float(first_crossing),
        worst_pose,
    )


def main() -> None:
    """Print the table of ``python -m homovis.controllers.singularity`` (docs/derivation.md)."""
    print(
        "| model | region | grid poses in front of the plane | min det L / det L(target) |"
        " points past det L = 0 |"
        " first crossing, fraction of plane depth | pose of the minimum (x m, z m, phi deg, n_z,"
        " d m) |"
    )
    print("|---|---|---|---|---|---|---|")
    for model in generated.MODELS:
        for region in (FIELD_OF_WORK, TARGET_BEHIND):
            s = scan(model, region)
            pose = ", ".join(f"{p:.2f}" for p in s.worst_pose)
            print(
                f"| {s.model} | {s.region} | {s.points} | {s.min_relative_det:.3f} |"
                f" {s.opposite_sign} | {s.first_crossing:.3f} | {pose} |"
            )


if __name__ == "__main__":
    main()
