/* demo.c - the controller in a 100 Hz loop, as on the robot, with a simulated unicycle.
 *
 *   demo_<world>[_float] [x y theta [duration]]
 *
 * Start pose [m, m, rad] (default: the paper's start, -2 -0.48 1.5) and simulated
 * duration [s] (default 40). Prints the world header and the precision it was built for,
 * then the pose and wheel speeds every 5 s; exits 0 when the robot ends within 1 cm (and
 * 0.01 rad) of the goal with no controller error, 1 otherwise, 2 on bad arguments or a
 * start outside the free space.
 * Replace read_pose() and send_wheel_speeds() with the robot's pose source (units m and
 * rad, heading unwrapped) and motor interface. Build: make -C runtime/c (see Makefile).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "nf_controller.h"

#define NF_STR_(x) #x
#define NF_STR(x) NF_STR_(x)

/* Obstacles of every kind: NF_N_OBSTACLES counts the circles, each other kind is a row
 * count in NF_SHAPE_FIELDS (kind 2 is the box workspace, not an obstacle). */
#ifdef NF_SHAPE_FIELDS
#define NF_DEMO_ROWS(field, rows, width, kind) +((kind) == 2 ? 0 : (rows))
#define NF_DEMO_OBSTACLES (NF_N_OBSTACLES NF_SHAPE_FIELDS(NF_DEMO_ROWS))
#else
#define NF_DEMO_OBSTACLES NF_N_OBSTACLES
#endif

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

static int parse(const char *text, double *value)
{
    char *end = NULL;
    *value = strtod(text, &end);
    return end != text && *end == '\0' && isfinite(*value);
}

int main(int argc, char **argv)
{
    const double dt = 0.01; /* 100 Hz */
    double q[3] = { -2.0, -0.48, 1.5 }; /* the paper's start, Sec. 6.2 */
    double duration = 40.0, ex, ey, eth, dist;
    nf_params params = nf_params_default; /* the world file's values; edit, then check */
    nf_controller_config config = nf_controller_default_config();
    nf_controller_state state;
    long k, n_steps;
    int i, errors = 0, first_error = NF_OK;
    if (argc != 1 && argc != 4 && argc != 5) {
        fprintf(stderr, "usage: %s [x y theta [duration]]  (m, m, rad, s)\n", argv[0]);
        return 2;
    }
    for (i = 1; i < argc; ++i) {
        double *dst = i <= 3 ? &q[i - 1] : &duration;
        if (!parse(argv[i], dst) || (i == 4 && !(duration > 0.0 && duration <= 1e6))) {
            fprintf(stderr, "%s: argument %d (%s) must be a finite number%s\n", argv[0], i,
                argv[i], i == 4 ? " in (0, 1e6] seconds" : "");
            return 2;
        }
    }
    printf("world header %s, %s precision, %d obstacle(s); start (%g, %g, %g), %g s at 100 Hz\n",
        NF_STR(NF_WORLD_HEADER), NF_IS_FLOAT ? "float" : "double", NF_DEMO_OBSTACLES, q[0], q[1],
        q[2], duration);
    if (nf_params_check(&params) != NF_OK) {
        fprintf(stderr, "invalid parameters (code %d)\n", nf_params_check(&params));
        return 2;
    }
    nf_controller_init(&state);
    {
        /* A start outside this world's free space (the default is the paper's): refuse
         * it before the loop, which would only count errors (the state is a plain struct:
         * the probe step changes a copy). */
        nf_controller_state probe = state;
        nf_controller_out out;
        const nf_real pose[3] = { (nf_real)q[0], (nf_real)q[1], (nf_real)q[2] };
        if (nf_controller_step(&probe, &params, &config, pose, (nf_real)0.0, &out) == NF_ERR_OUTSIDE) {
            fprintf(stderr, "%s: start (%g, %g, %g) is outside the free space of this world: "
                "give a start as x y theta\n", argv[0], q[0], q[1], q[2]);
            return 2;
        }
    }
    n_steps = (long)(duration / dt + 0.5);
    for (k = 0; k <= n_steps; ++k) {
        nf_controller_out out;
        const nf_real pose[3] = { (nf_real)q[0], (nf_real)q[1], (nf_real)q[2] };
        const int code = nf_controller_step(&state, &params, &config, pose, (nf_real)((double)k * dt), &out);
        if (code != NF_OK) {
            ++errors; /* wheel speeds are zero: the robot stops */
            first_error = first_error == NF_OK ? code : first_error;
        }
        if (k % 500 == 0 || k == n_steps) {
            printf("t=%6.2f  x=% .4f y=% .4f th=% .4f  wheels r=% 7.3f l=% 7.3f rad/s%s\n",
                (double)k * dt, q[0], q[1], q[2], (double)out.omega_r, (double)out.omega_l,
                out.saturated ? "  (scaled)" : "");
        }
        plant_step(q, (double)out.v, (double)out.omega, dt);
    }
    ex = q[0] - (double)params.goal[0];
    ey = q[1] - (double)params.goal[1];
    eth = q[2] - (double)params.goal[2];
    dist = sqrt(ex * ex + ey * ey);
    printf("final distance to goal %.2e m, heading error %.2e rad, controller errors %d",
        dist, eth, errors);
    if (errors) {
        printf(" (first code %d%s)", first_error,
            first_error == NF_ERR_OUTSIDE ? ": pose outside the free space" : "");
    }
    printf("\n");
    return dist < 0.01 && fabs(eth) < 0.01 && errors == 0 ? 0 : 1;
}
