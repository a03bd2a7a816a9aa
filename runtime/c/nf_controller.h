/* nf_controller.h - the robot's navigation-function controller (hand-written C99).
 *
 * Wraps the generated evaluation function of one world (nf_<world>_eval): the control
 * of the new algorithm (eqs. 7-10) or of the reference (eq. 31), saddle-point detection
 * (Sec. 5.1) with the escape control of eq. (27), and wheel-speed scaling (eqs. 28-30).
 * It never evaluates the navigation function itself.
 *
 * Build: compile with -DNF_WORLD_HEADER='"nf_<world>.h"' (or "nf_<world>_float.h" for
 * single precision) and the generated source next to it; see runtime/c/Makefile.
 * Every exported symbol carries the world's prefix (NF_API), types are per build.
 * Code written against this header alone is world-independent: use the types nf_real,
 * nf_params, nf_controller_{config,state,out}, the values nf_params_default and NF_*,
 * and the functions nf_params_check, nf_controller_init, nf_controller_default_config,
 * nf_controller_step (macros for the prefixed names of the world being compiled).
 * Re-entrant: all state lives in caller-owned structs; no heap, no globals.
 */
#ifndef NF_CONTROLLER_H
#define NF_CONTROLLER_H

#ifndef NF_WORLD_HEADER
#error "define NF_WORLD_HEADER, e.g. -DNF_WORLD_HEADER='\"nf_paper.h\"'"
#endif
#define NF_USE_GENERIC_NAMES
#include NF_WORLD_HEADER

#ifdef __cplusplus
extern "C" {
#endif

/* Error codes beyond those of the generated evaluation (NF_OK .. NF_ERR_NONFINITE). */
#define NF_ERR_CONFIG 5 /* bad controller configuration (unknown algorithm, eps_s <= 0) */
#define NF_ERR_TIME 6   /* the time argument is not finite */

#define NF_ALG_NEW 0       /* eqs. (7)-(10) */
#define NF_ALG_REFERENCE 1 /* gamma replaced by B^T grad V, eq. (31) */

typedef struct nf_controller_config {
    int algorithm;        /* NF_ALG_NEW or NF_ALG_REFERENCE */
    int saddle_detection; /* 1: detect saddles (Sec. 5.1) and escape with eq. (27); 0: off */
    int wheel_scaling;    /* 1: scale (v, omega) so no wheel exceeds wheel_speed_max */
    nf_real eps_s;        /* detection threshold on ||grad V||; <= 0 means params->eps_s */
} nf_controller_config;

typedef struct nf_controller_state {
    int escaping;        /* 1 while the escape control of eq. (27) drives the robot */
    nf_real t_start;     /* [s] start of the current escape */
    nf_real t_end;       /* [s] end of its last period once the region is left (< 0: inside) */
    nf_real b1, a1;      /* [m/s] escape amplitudes chosen at its start */
    nf_real dir[2];      /* last escape direction (world frame, unit), for sign continuity */
    int have_dir;        /* dir is valid */
    unsigned long steps; /* control steps taken */
    unsigned long escape_steps;
    int last_error;      /* code of the last step */
} nf_controller_state;

typedef struct nf_controller_out {
    nf_real v, omega;             /* [m/s, rad/s] platform command, after scaling */
    nf_real omega_r, omega_l;     /* [rad/s] right/left wheel speeds, after scaling */
    nf_real v_raw, omega_raw;     /* [m/s, rad/s] before scaling */
    nf_real omega_r_raw, omega_l_raw; /* [rad/s] wheel speeds before scaling */
    nf_real scale;                /* s of eq. (29), 1 when not scaled */
    int saturated;                /* s < 1 */
    int saddle_active;            /* escape control in use this step */
    nf_real V, grad_norm;         /* navigation function and ||grad V|| at the pose */
    nf_real min_eig;              /* smallest eigenvalue of H(V) (when detection is on) */
    int error;                    /* NF_OK or an error code; all speeds zero on error */
} nf_controller_out;

/* Reset the state (call once before the first step). Returns NF_OK. */
int NF_API(controller_init)(nf_controller_state *state);

/* A configuration with the defaults: new algorithm, detection on, scaling on,
 * eps_s from the parameters. */
nf_controller_config NF_API(controller_default_config)(void);

/* One control step at pose (x [m], y [m], theta [rad], unwrapped) and time t [s].
 * Fills out (always) and returns out->error. On any error the wheel speeds and the
 * platform command are zero (never NaN) and a running escape is cancelled.
 * Eq. (27) is open loop, so an escape starts only where the clearance to every boundary
 * (inflated obstacles, workspace) is at least one period's reach, (|a1| + |b1|) 2 pi / w,
 * and ends once the clearance falls below half of it; this assumes a control period
 * below pi / w (0.5 s for the default w). */
int NF_API(controller_step)(nf_controller_state *state, const nf_params *params,
    const nf_controller_config *config, const nf_real pose[3], nf_real t, nf_controller_out *out);

/* The same step through eval_packed, the vectorised obstacle loop, of packed->params
 * (make packed with NF_API(pack) after every change of the params): the faster on a host
 * with vector units (the simulator uses it); on a scalar FPU (the robot) controller_step
 * is as fast and needs no packed copy. The outputs agree to rounding. */
int NF_API(controller_step_packed)(nf_controller_state *state, const nf_packed *packed,
    const nf_controller_config *config, const nf_real pose[3], nf_real t, nf_controller_out *out);

/* Eigen-decomposition of a symmetric 3x3 matrix (row-major) by cyclic Jacobi rotations:
 * eigenvalues ascending in w, unit eigenvectors as the columns of v (row-major). */
void NF_API(sym3_eig)(const nf_real a[9], nf_real w[3], nf_real v[9]);

/* Wheel speeds of eqs. (28)-(30): from (v, omega) with wheel radius r, track d, limit. */
void NF_API(wheel_speeds)(nf_real v, nf_real omega, nf_real r, nf_real d, nf_real limit,
    int scale, nf_controller_out *out);

/* World-independent names of the functions above (see the top of this file). */
#define nf_controller_init NF_API(controller_init)
#define nf_controller_default_config NF_API(controller_default_config)
#define nf_controller_step NF_API(controller_step)
#define nf_controller_step_packed NF_API(controller_step_packed)
#define nf_sym3_eig NF_API(sym3_eig)
#define nf_wheel_speeds NF_API(wheel_speeds)

#ifdef __cplusplus
}
#endif

#endif /* NF_CONTROLLER_H */
