"""Section III, the robot motion model, in the two variants the project keeps.

* ``PRINTED``: eq. (4) exactly as the paper prints it, x' = +v sin(phi).
* ``RIGID``: derived, not typed: a camera fixed to the robot and looking along
  its heading moves along its own optical axis.  Under ``P2 = K[R|t]`` that axis
  is R^T e3 in the target frame, so the centre moves as c' = v R^T e3.

Everything downstream (eqs. 6, 8, 9, 11, 13) takes a ``KinematicModel`` as a
parameter, so each equation is written once and derived for both models.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derivation.perception import rotation
from derivation.symbols import omega, phi, v


@dataclass(frozen=True)
class KinematicModel:
    """A unicycle model: the state derivative (x', z', phi') as SymPy expressions."""

    name: str
    description: str
    state_derivative: tuple[sp.Expr, sp.Expr, sp.Expr]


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

MODELS: tuple[KinematicModel, ...] = (PRINTED, RIGID)
