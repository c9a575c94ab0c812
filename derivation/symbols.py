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

# Camera offset from the axle centre in the robot frame (kinematics.OFFSET): lateral l_x and
# forward l_z [m].
l_x, l_z = sp.symbols("l_x l_z", real=True)

# A car (derivation/car.py): the steering angle delta [rad] of the front wheels, the
# wheelbase [m] from the rear axle to the front axle, and the path's curvature [1/m].
delta = sp.Symbol("delta", real=True)
wheelbase = sp.Symbol("wheelbase", positive=True)
curvature = sp.Symbol("curvature", real=True)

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
phi_t_0 = sp.Symbol("phi_t_0", real=True)
h13_T1, phi_t_T1 = sp.symbols("h13_T1 phi_t_T1", real=True)
g_t = sp.Symbol("g_t", real=True)
k_t = sp.Symbol("k_t", positive=True)
# Desired values of the outputs, as arguments of the Lyapunov references.
h13_d, h33_d = sp.symbols("h13_d h33_d", real=True)

# Baseline controllers (derivation/baselines.py).  Polar coordinates of the pose
# (Aicardi et al. 1995): distance rho [m] to the target, alpha [rad] the target's bearing
# relative to the heading, psi [rad] the bearing of the target from the robot in the target
# frame (0 on the target's optical axis, behind it); the regulator's gains.
rho = sp.Symbol("rho", positive=True)
alpha, psi = sp.symbols("alpha psi", real=True)
k_rho, k_alpha, h_psi = sp.symbols("k_rho k_alpha h_psi", positive=True)
# Epipole angles arctan(e_x / alpha_x) of the current (a_c) and target (a_t) epipoles [rad],
# the epipole steering's gains and the feature-error speed gain.
a_c, a_t = sp.symbols("a_c a_t", real=True)
k_c, k_s, lambda_t, k_v, k_phi = sp.symbols("k_c k_s lambda_t k_v k_phi", positive=True)

# The wide-basin controller (derivation/extended.py): the speed bound, the heading-rate
# budget split into the reference's rate omega_f and the correction's omega_c, the
# cross phase's look-ahead length and heading bound, the home phase's bearing gain kappa,
# its heading bound phi_lim and depth gain k_z, the final phase's output gains, the
# heading-tracking gain.
v_max, omega_f, omega_c = sp.symbols("v_max omega_f omega_c", positive=True)
ell, phi_max, kappa, phi_lim, k_z = sp.symbols("ell phi_max kappa phi_lim k_z", positive=True)
k_13, k_33, k_h = sp.symbols("k_13 k_33 k_h", positive=True)

# The car's controller (derivation/extended_car.py): the direction of motion (+1 forward,
# -1 reverse), the largest curvature tan(delta_max) / wheelbase, the lateral gain of the
# heading reference and the heading gain of the curvature command (both per metre driven).
direction = sp.Symbol("direction", real=True)
x_hat, z_hat = sp.symbols("x_hat z_hat", real=True)  # the rear axle's offsets read from H [m]
curvature_max = sp.Symbol("curvature_max", positive=True)
k_e, k_psi = sp.symbols("k_e k_psi", positive=True)
view_margin = sp.Symbol("view_margin", positive=True)

# The observer (derivation/observer.py): the scaled offsets, the inverse depth it estimates,
# and the motion over one control period.
x_s, z_s = sp.symbols("x_s z_s", real=True)
c_s = sp.Symbol("c_s", real=True)
chord, turn = sp.symbols("chord turn", real=True)

# What each symbol is, with its unit: the docstrings of every generated function use these.
SYMBOL_DOCS: dict[sp.Symbol, str] = {
    x_s: "scaled lateral offset (n_z / d) x [-]",
    z_s: "scaled depth offset (n_z / d) z [-]",
    c_s: "the plane's inverse depth n_z / d [1/m]",
    chord: "distance between the poses before and after one period, v dt sinc(omega dt / 2) [m]",
    turn: "heading change over one period, omega dt [rad]",
    x: "lateral position of the current camera (of the axle, with a camera offset) [m]",
    z: "depth position of the current camera (of the axle, with a camera offset) [m]",
    phi: "heading of the current camera relative to the target [rad]",
    phi_t: "angle of the line from the robot to the target [rad]",
    v: "linear velocity [m/s]",
    l_x: "lateral offset of the camera from the axle centre, robot frame [m]",
    l_z: "forward offset of the camera from the axle centre, robot frame [m]",
    omega: "angular velocity [rad/s]",
    delta: "steering angle of the front wheels [rad] (> 0 turns left, phi increasing)",
    wheelbase: "distance from the rear axle to the front axle [m]",
    curvature: "curvature of the rear axle's path, phi' / v [1/m]",
    direction: "direction of motion: +1 forward, -1 reverse [-]",
    x_hat: "lateral offset read from the homography with the assumed n_z / d [m]",
    z_hat: "depth offset read from the homography with the assumed n_z / d [m]",
    curvature_max: "largest curvature, tan(delta_max) / wheelbase [1/m]",
    k_e: "lateral gain of the car's heading reference [1/m]",
    k_psi: "heading gain of the car's curvature command [1/m]",
    view_margin: "largest angle between the car's heading reference and the scene's bearing [rad]",
    alpha_x: "horizontal focal length [px]",
    alpha_y: "vertical focal length [px]",
    x0: "principal point, horizontal [px]",
    y0: "principal point, vertical [px]",
    skew: "skew of K [px]",
    n_x: "scene-plane normal, x component (unit normal)",
    n_y: "scene-plane normal, y component",
    n_z: "scene-plane normal, z component (< 0 for a plane in front)",
    d: "scene-plane distance from the target optical centre [m]",
    h13: "homography entry h13 [px]",
    h33: "homography entry h33 [-]",
    nu13: "auxiliary input nu13 of eq. (10) [px/s]",
    nu33: "auxiliary input nu33 of eq. (10) [1/s]",
    z_d: "Lyapunov reference depth z_d [m]",
    phi_d: "Lyapunov reference heading phi_d [rad]",
    z_d_dot: "rate of z_d [m/s]",
    phi_d_dot: "rate of phi_d [rad/s]",
    t: "time since the start of the motion [s]",
    T1: "end of phase 1 [s]",
    T2: "end of phase 2 [s]",
    h13_0: "h13 measured at t = 0 [px]",
    h33_0: "h33 measured at t = 0 [-]",
    phi_t_0: "phi_t measured at t = 0 [rad]",
    g_t: "phase-1 goal of h13, alpha_x sin(k_t phi_t) [px]",
    k_t: "path curvature parameter k_t [-]",
    h13_T1: "h13 measured at the switch t = T1 [px]",
    phi_t_T1: "phi_t measured at the switch t = T1 [rad]",
    h13_d: "desired h13 [px]",
    h33_d: "desired h33 [-]",
    rho: "distance from the target, sqrt(x^2 + z^2) [m]",
    alpha: "bearing of the target relative to the heading, psi - phi wrapped [rad]",
    psi: "bearing of the target from the robot, atan2(x, -z) [rad] (0: on the target axis)",
    k_rho: "regulator distance gain (gamma of Aicardi et al.) [1/s]",
    k_alpha: "regulator bearing gain (k of Aicardi et al.) [1/s]",
    h_psi: "regulator weight of psi in V (h of Aicardi et al.) [-]",
    a_c: "current epipole angle arctan(e_cx / alpha_x) [rad]",
    a_t: "target epipole angle arctan(e_tx / alpha_x) [rad]",
    k_c: "turn-in-place gain on a_c [1/s]",
    k_s: "epipole steering gain [1/s]",
    lambda_t: "weight of the target epipole in the steering output [-]",
    k_v: "speed gain on the feature error h33 - 1 [m/s]",
    k_phi: "final-rotation gain on phi [1/s]",
    v_max: "largest |v| the law commands [m/s]",
    omega_f: "largest rate of the heading reference, v_max / ell [rad/s]",
    omega_c: "largest heading correction rate, omega_max - omega_f [rad/s]",
    ell: "shortest look-ahead length of the cross phase's axis pursuit [m]",
    phi_max: "largest heading the cross phase asks for [rad]",
    kappa: "home phase's bearing gain: heading (1 + kappa) phi_t for small angles [-]",
    phi_lim: "largest heading the home phase (and the car's line pursuit) asks for [rad]",
    k_z: "depth gain of the home phase and of the car's approach [1/s]",
    k_13: "final phase's gain on h13 [1/s]",
    k_33: "final phase's gain on h33 - 1 [1/s]",
    k_h: "heading-tracking gain of the cross and home phases [1/s]",
}
# Every documented symbol by its name.
SYMBOLS: dict[str, sp.Symbol] = {symbol.name: symbol for symbol in SYMBOL_DOCS}
