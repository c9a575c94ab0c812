"""The one place where the symbols of the derivation are declared.

Assumptions follow the physics: focal lengths and the plane distance are
positive, everything else is real.  Names follow the paper (López-Nicolás,
Sagüés, Guerrero 2007); the units are SI (m, rad, s) and pixels.
"""

from __future__ import annotations

import sympy as sp

# Robot pose in the target frame (Fig. 1b): lateral x [m], depth z [m], heading phi [rad].
x, z = sp.symbols("x z", real=True)
phi = sp.Symbol("phi", real=True)
# Angle of the line from the robot to the target, Section IV-B [rad].
phi_t = sp.Symbol("phi_t", real=True)

# Unicycle inputs: linear velocity v [m/s], angular velocity omega [rad/s].
v = sp.Symbol("v", real=True)
omega = sp.Symbol("omega", real=True)
t = sp.Symbol("t", real=True)

# Intrinsic parameters of K (Section II): focal lengths [px], principal point [px], skew.
alpha_x, alpha_y = sp.symbols("alpha_x alpha_y", positive=True)
x0, y0 = sp.symbols("x0 y0", real=True)
skew = sp.Symbol("skew", real=True)

# Scene plane n^T X + d = 0 in the target frame (docs/design-notes.md §1):
# unit normal n, distance d [m].
n_x, n_y, n_z = sp.symbols("n_x n_y n_z", real=True)
d = sp.Symbol("d", positive=True)

# Homography entries used as measured outputs (eq. 5) once the pose is eliminated.
h13, h33 = sp.symbols("h13 h33", real=True)

# Auxiliary inputs of the linearized system (eq. 10).
nu13, nu33 = sp.symbols("nu13 nu33", real=True)

# Lyapunov references (eq. 12) and their rates; the paper takes them constant.
z_d, phi_d = sp.symbols("z_d phi_d", real=True)
z_d_dot, phi_d_dot = sp.symbols("z_d_dot phi_d_dot", real=True)

POSE = (x, z, phi)
INPUTS = (v, omega)
PLANE = (n_x, n_y, n_z, d)
INTRINSICS = (alpha_x, alpha_y, x0, y0, skew)

# Desired trajectories, Section IV-C: time t [s] (declared above), switch times T1 < T2 [s],
# values captured at t = 0 and at t = T1, and the path gain g_t = alpha_x sin(k_t phi_t).
T1, T2 = sp.symbols("T1 T2", positive=True)
h13_0, h33_0 = sp.symbols("h13_0 h33_0", real=True)
h13_T1, phi_t_T1 = sp.symbols("h13_T1 phi_t_T1", real=True)
g_t = sp.Symbol("g_t", real=True)
k_t = sp.Symbol("k_t", positive=True)
# Desired values of the outputs, as arguments of the Lyapunov references.
h13_d, h33_d = sp.symbols("h13_d h33_d", real=True)
