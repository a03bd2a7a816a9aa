/* demo.c - the controller in a 100 Hz loop, as on the robot, with a simulated unicycle.
 *
 * Replace read_pose() and send_wheel_speeds() with the robot's pose source (units m and
 * rad, heading unwrapped) and motor interface. Build: make -C runtime/c (see Makefile).
 */
#include <math.h>
#include <stdio.h>

#include "nf_controller.h"

/* Stand-in plant: the unicycle (1), integrated exactly over one period (arc). */
static void plant_step(double q[3], double v, double w, double dt)
{
    if (fabs(w) < 1e-12) {
        q[0] += v * dt * cos(q[2]);
        q[1] += v * dt * sin(q[2]);
    } else {
        q[0] += v / w * (sin(q[2] + w * dt) - sin(q[2]));
        q[1] -= v / w * (cos(q[2] + w * dt) - cos(q[2]));
        q[2] += w * dt;
    }
}

int main(void)
{
    const double dt = 0.01; /* 100 Hz */
    double q[3] = { -2.0, -0.48, 1.5 }; /* the paper's start, Sec. 6.2 */
    nf_params params = nf_params_default; /* the world file's values; edit, then check */
    nf_controller_config config = NF_API(controller_default_config)();
    nf_controller_state state;
    long k;
    int errors = 0;
    if (nf_params_check(&params) != NF_OK) {
        fprintf(stderr, "invalid parameters\n");
        return 2;
    }
    NF_API(controller_init)(&state);
    for (k = 0; k <= 4000; ++k) {
        nf_controller_out out;
        const nf_real pose[3] = { (nf_real)q[0], (nf_real)q[1], (nf_real)q[2] };
        const int code = NF_API(controller_step)(&state, &params, &config, pose, (nf_real)(k * dt), &out);
        if (code != NF_OK) {
            ++errors; /* wheel speeds are zero: the robot stops */
        }
        if (k % 500 == 0) {
            printf("t=%5.1f  x=% .4f y=% .4f th=% .4f  wheels r=% 7.3f l=% 7.3f rad/s%s\n",
                k * dt, q[0], q[1], q[2], (double)out.omega_r, (double)out.omega_l,
                out.saturated ? "  (scaled)" : "");
        }
        plant_step(q, (double)out.v, (double)out.omega, dt);
    }
    printf("final error %.2e, controller errors %d\n", sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]), errors);
    return sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]) < 0.01 && errors == 0 ? 0 : 1;
}
