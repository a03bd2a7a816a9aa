/* nf_sim.h - closed-loop simulation of the unicycle (1) around the robot controller.
 *
 * The plant is integrated in double precision with RK4 at a fine step; the controller
 * (nf_controller.c, same code as on the robot, in the build's precision) runs as a
 * zero-order hold every substeps plant steps. One call simulates a whole run; the
 * caller owns every buffer. Measurement noise (Gaussian, seeded) and quantisation act on
 * the pose the controller sees, not on the true pose.
 */
#ifndef NF_SIM_H
#define NF_SIM_H

#include "nf_controller.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct nf_sim_config {
    double control_period;   /* [s] controller period (0.01 = 100 Hz) */
    int substeps;            /* RK4 plant steps per control period (>= 1) */
    long n_control_steps;    /* steps to simulate (duration / control_period) */
    double noise_sigma;      /* [m, rad] std. dev. of the measured x, y, theta; 0 = none */
    unsigned long long seed; /* noise generator seed */
    double quantum;          /* [m, rad] pose quantisation step; 0 = none */
} nf_sim_config;

/* Per control step (arrays of n_control_steps + 1 entries; any may be NULL). */
typedef struct nf_sim_log {
    double *t, *x, *y, *theta;      /* true pose at the start of each step */
    double *v, *omega;              /* commanded platform velocities (after scaling) */
    double *omega_r_raw, *omega_l_raw, *omega_r, *omega_l; /* wheel speeds before/after */
    double *V, *grad_norm, *clearance; /* NF, ||grad V||, distance to nearest inflated obstacle */
    int *saddle_active, *saturated, *error;
} nf_sim_log;

/* Simulate from start; returns NF_OK, or the first controller error (the run goes on
 * with zero speeds) or NF_ERR_CONFIG for a bad configuration. */
int NF_API(simulate)(const nf_params *params, const nf_controller_config *config,
    const nf_sim_config *sim, const double start[3], nf_sim_log *rec);

/* Signed distance from (x, y) to the nearest inflated obstacle or the workspace boundary
 * (negative inside an obstacle or outside the workspace). */
double NF_API(clearance)(const nf_params *params, double x, double y);

#ifdef __cplusplus
}
#endif

#endif /* NF_SIM_H */
