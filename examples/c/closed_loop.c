/* Closed loop with exact measurements, in C, on the generated controller.
 *
 * The robot starts at (-5 m, -15 m, 5 deg) (Fig. 4), the world moves by the rigid model
 * (a camera fixed on the robot), h13 and h33 come from eq. (3) of the true pose, and the
 * published controller (eqs. 8-10, paper gains) runs at 10 frames per second for 100 s.
 * Build:  cc -std=c99 -O2 -I homovis/generated/c examples/c/closed_loop.c \
 *            homovis/generated/c/homovis_controller.c -lm -o closed_loop
 * Usage:  ./closed_loop [x z phi_deg] [rigid_law]   -> prints the final pose.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "homovis_controller.h"

/* Exact zero-order hold over dt (as homovis.model.world.step): velocity at the mid-step heading,
   v scaled by sin(omega dt / 2) / (omega dt / 2). */
static void step_rigid(double pose[3], double v, double omega, double dt)
{
    const double half = 0.5 * omega * dt;
    const double sinc = half != 0.0 ? sin(half) / half : 1.0;
    double x_dot, z_dot, phi_dot;
    homovis_rigid_state_derivative(pose[2] + half, v * sinc, omega, &x_dot, &z_dot, &phi_dot);
    pose[0] += dt * x_dot;
    pose[1] += dt * z_dot;
    pose[2] += dt * phi_dot;
}

int main(int argc, char **argv)
{
    const double pi = 3.14159265358979323846;
    double pose[3] = {-5.0, -15.0, 5.0 * pi / 180.0};
    int rigid_law = 0;
    const homovis_gains gains = {1.0, 0.2, 600.0, -0.69, 15.0, 1e-3, 0.0, 0.0, 0.1};
    const double dt = 0.1;
    homovis_trajectory_state state;
    int k;
    if (argc >= 4) {
        pose[0] = atof(argv[1]);
        pose[1] = atof(argv[2]);
        pose[2] = atof(argv[3]) * pi / 180.0;
    }
    if (argc >= 5) {
        rigid_law = atoi(argv[4]);
    }
    if (homovis_trajectory_init(&state, 40.0, 80.0, 1.5, 1e-3) != HOMOVIS_OK) {
        fprintf(stderr, "bad trajectory settings\n");
        return 2;
    }
    for (k = 0; k < 1000; ++k) {
        double h13, h33, v, omega;
        homovis_outputs(pose[0], pose[1], pose[2], gains.alpha_x, gains.n_z, gains.d, &h13, &h33);
        homovis_control(&gains, &state, rigid_law, k * dt, h13, h33, pose[2], -atan(pose[0] / pose[1]),
                        &v, &omega);
        step_rigid(pose, v, omega, dt);
    }
    printf("%.17g %.17g %.17g\n", pose[0], pose[1], pose[2]);
    return 0;
}
