"""Section III, the robot motion model: the paper's two variants and a camera off the axle.

* ``PRINTED``: eq. (4) exactly as the paper prints it, x' = +v sin(phi).
* ``RIGID``: derived, not typed: a camera fixed to the robot and looking along
  its heading moves along its own optical axis.  Under ``P2 = K[R|t]`` that axis
  is R^T e3 in the target frame, so the centre moves as c' = v R^T e3.
* ``OFFSET``: the camera sits at (l_x lateral, l_z forward) from the axle centre, in
  the robot frame, looking along the heading.  The state is the axle pose relative to
  the axle pose where the target image was taken (so the target is still the origin);
  the axle moves as the rigid model's centre, and the camera centre the homography
  sees is the axle plus the offset turned by the heading, minus the offset at the
  target (``KinematicModel.camera_centre``).  With l_x = l_z = 0 it is ``RIGID``.

Everything downstream (eqs. 6, 8, 9, 11, 13) takes a ``KinematicModel`` as a
parameter, so each equation is written once and derived for every model.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derivation.perception import rotation
from derivation.symbols import l_x, l_z, omega, phi, v, x, z


@dataclass(frozen=True)
class KinematicModel:
    """A unicycle model: the state derivative (x', z', phi') as SymPy expressions, where
    the camera sits on the robot, and the model's own constants."""

    name: str
    description: str
    state_derivative: tuple[sp.Expr, sp.Expr, sp.Expr]
    camera_offset: tuple[sp.Expr, sp.Expr] = (sp.Integer(0), sp.Integer(0))  # (lateral, fwd)
    parameters: tuple[sp.Symbol, ...] = ()  # constants the model's functions take
    in_paper: bool = True  # the paper prints its equations (the catalogue compares them)

    def rate(self, expression: sp.Expr) -> sp.Expr:
        """d/dt of a function of the state (x, z, phi) along this model: the chain rule."""
        pairs = zip((x, z, phi), self.state_derivative, strict=True)
        return sum((sp.diff(expression, s) * r for s, r in pairs), sp.Integer(0))

    @property
    def camera_centre(self) -> tuple[sp.Expr, sp.Expr]:
        """(c_x, c_z): the camera centre in the target camera's frame, from the state: the
        state point plus R^T (l_x, 0, l_z), minus the same offset at the target."""
        lateral, forward = self.camera_offset
        if lateral == 0 and forward == 0:
            return (x, z)
        offset = sp.Matrix([lateral, 0, forward])
        moved = rotation().T * offset - offset
        return (x + moved[0], z + moved[2])


def _rigid_state_derivative() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    optical_axis = rotation().T * sp.Matrix([0, 0, 1])
    centre_velocity = v * optical_axis
    assert centre_velocity[1] == 0, "planar motion: the camera must stay at y = 0"
    return (centre_velocity[0], centre_velocity[2], omega)


PRINTED = KinematicModel(
    name="printed",
    description="eq. (4) as printed: x' = v sin(phi), z' = v cos(phi), phi' = omega",
    state_derivative=(v * sp.sin(phi), v * sp.cos(phi), omega),
)

RIGID = KinematicModel(
    name="rigid",
    description="camera moves along its optical axis R^T e3: x' = -v sin(phi), z' = v cos(phi)",
    state_derivative=_rigid_state_derivative(),
)

OFFSET = KinematicModel(
    name="offset",
    description="the rigid model with the camera at (l_x, l_z) from the axle centre; "
    "the state is the axle pose",
    state_derivative=_rigid_state_derivative(),
    camera_offset=(l_x, l_z),
    parameters=(l_x, l_z),
    in_paper=False,
)

MODELS: tuple[KinematicModel, ...] = (PRINTED, RIGID, OFFSET)
