/* nf_controller.c - see nf_controller.h. Hand-written C99, both precisions from this source. */
#include "nf_strict_fp.h"

#include <float.h>
#include <math.h>
#include <stddef.h>

#include "nf_controller.h"

#if NF_IS_FLOAT
#define NF_C(x) x##f
#define NF_EPS FLT_EPSILON
#define NF_SIN sinf
#define NF_COS cosf
#define NF_SQRT sqrtf
#define NF_FABS fabsf
#define NF_CEIL ceilf
#define NF_FREXP frexpf
#define NF_LDEXP ldexpf
#else
#define NF_C(x) x
#define NF_EPS DBL_EPSILON
#define NF_SIN sin
#define NF_COS cos
#define NF_SQRT sqrt
#define NF_FABS fabs
#define NF_CEIL ceil
#define NF_FREXP frexp
#define NF_LDEXP ldexp
#endif

int NF_API(controller_init)(nf_controller_state *state)
{
    state->escaping = 0;
    state->t_start = NF_C(0.0);
    state->t_end = NF_C(-1.0);
    state->b1 = NF_C(0.0);
    state->a1 = NF_C(0.0);
    state->dir[0] = NF_C(0.0);
    state->dir[1] = NF_C(0.0);
    state->have_dir = 0;
    state->steps = 0;
    state->escape_steps = 0;
    state->last_error = NF_OK;
    return NF_OK;
}

nf_controller_config NF_API(controller_default_config)(void)
{
    nf_controller_config c;
    c.algorithm = NF_ALG_NEW;
    c.saddle_detection = 1;
    c.wheel_scaling = 1;
    c.eps_s = NF_C(0.0);
    return c;
}

void NF_API(sym3_eig)(const nf_real a[9], nf_real w[3], nf_real v[9])
{
    nf_real m[9], amax = NF_C(0.0), down = NF_C(0.0), up = NF_C(0.0);
    int i, j, k, p, q, sweep, e = 0;
    /* Work on a / 2^e with the largest |a_ij| in [0.5, 1) (exact). Near the overflow
     * threshold the diagonal sum below overflowed and no rotation was done (found by
     * fuzz/, inputs fuzz/regressions/controller_double/sym3-eig-large-entries and
     * .../controller_float/..., docs/reliability.md finding F4); near the underflow
     * threshold the rotations would lose digits to subnormals. NaN entries are left to
     * the loop, which stops at once. */
    for (i = 0; i < 9; ++i) {
        amax = NF_FABS(a[i]) > amax ? NF_FABS(a[i]) : amax;
    }
    if (amax > NF_C(0.0) && isfinite(amax)) {
        (void)NF_FREXP(amax, &e);
    }
    /* Within +-125 the powers 2^-e and 2^e are normal, and a product with them rounds
     * exactly as ldexp does; one multiplication each instead of twelve ldexp calls. */
    if (e >= -125 && e <= 125) {
        down = NF_LDEXP(NF_C(1.0), -e);
        up = NF_LDEXP(NF_C(1.0), e);
    }
    for (i = 0; i < 9; ++i) {
        m[i] = up > NF_C(0.0) ? a[i] * down : NF_LDEXP(a[i], -e);
        v[i] = (i % 4 == 0) ? NF_C(1.0) : NF_C(0.0);
    }
    /* Cyclic Jacobi: each rotation zeroes one off-diagonal pair; a 3x3 matrix converges
     * quadratically, so a fixed bound of sweeps keeps the run time fixed. Stop once the
     * off-diagonal part is below rounding (eps of the diagonal): the rotations leave a
     * residue of that size, so a smaller threshold ran all 12 sweeps wherever detection
     * was on (5000-9600 instead of ~2000 instructions per step on a Cortex-M4F,
     * docs/deploy.md), and the eigenvalues move by O(off^2 / gap) only. */
    for (sweep = 0; sweep < 12; ++sweep) {
        nf_real off = NF_FABS(m[1]) + NF_FABS(m[2]) + NF_FABS(m[5]);
        nf_real diag = NF_FABS(m[0]) + NF_FABS(m[4]) + NF_FABS(m[8]);
        if (!(off > NF_C(0.0)) || off <= NF_EPS * diag) {
            break;
        }
        for (p = 0; p < 2; ++p) {
            for (q = p + 1; q < 3; ++q) {
                const nf_real apq = m[3 * p + q];
                nf_real theta, t, c, s;
                if (apq == NF_C(0.0)) {
                    continue;
                }
                theta = (m[3 * q + q] - m[3 * p + p]) / (NF_C(2.0) * apq);
                t = (theta >= NF_C(0.0) ? NF_C(1.0) : NF_C(-1.0))
                    / (NF_FABS(theta) + NF_SQRT(theta * theta + NF_C(1.0)));
                c = NF_C(1.0) / NF_SQRT(t * t + NF_C(1.0));
                s = t * c;
                for (k = 0; k < 3; ++k) { /* columns p, q of m */
                    const nf_real mkp = m[3 * k + p], mkq = m[3 * k + q];
                    m[3 * k + p] = c * mkp - s * mkq;
                    m[3 * k + q] = s * mkp + c * mkq;
                }
                for (k = 0; k < 3; ++k) { /* rows p, q of m */
                    const nf_real mpk = m[3 * p + k], mqk = m[3 * q + k];
                    m[3 * p + k] = c * mpk - s * mqk;
                    m[3 * q + k] = s * mpk + c * mqk;
                }
                for (k = 0; k < 3; ++k) {
                    const nf_real vkp = v[3 * k + p], vkq = v[3 * k + q];
                    v[3 * k + p] = c * vkp - s * vkq;
                    v[3 * k + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    for (i = 0; i < 3; ++i) {
        w[i] = up > NF_C(0.0) ? m[4 * i] * up : NF_LDEXP(m[4 * i], e);
    }
    /* Sort ascending, moving eigenvector columns along. */
    for (i = 0; i < 2; ++i) {
        for (j = 0; j < 2 - i; ++j) {
            if (w[j] > w[j + 1]) {
                const nf_real tw = w[j];
                w[j] = w[j + 1];
                w[j + 1] = tw;
                for (k = 0; k < 3; ++k) {
                    const nf_real tv = v[3 * k + j];
                    v[3 * k + j] = v[3 * k + j + 1];
                    v[3 * k + j + 1] = tv;
                }
            }
        }
    }
}

void NF_API(wheel_speeds)(nf_real v, nf_real omega, nf_real r, nf_real d, nf_real limit,
    int scale, nf_controller_out *out)
{
    /* omega_r,l = (v +- omega d/2) / r; eqs. (28)-(30): scale (v, omega) together so that
     * the faster wheel runs at the limit, which keeps the direction of motion. */
    const nf_real wr = (v + omega * d * NF_C(0.5)) / r;
    const nf_real wl = (v - omega * d * NF_C(0.5)) / r;
    const nf_real wo = NF_FABS(wr) > NF_FABS(wl) ? NF_FABS(wr) : NF_FABS(wl);
    nf_real s = NF_C(1.0);
    if (scale && wo > limit) {
        s = limit / wo;
    }
    out->v_raw = v;
    out->omega_raw = omega;
    out->omega_r_raw = wr;
    out->omega_l_raw = wl;
    out->scale = s;
    out->saturated = s < NF_C(1.0);
    out->v = s * v;
    out->omega = s * omega;
    out->omega_r = s * wr;
    out->omega_l = s * wl;
    /* The faster wheel lands exactly on the limit, not a rounding error above it. */
    if (scale && s < NF_C(1.0)) {
        if (NF_FABS(out->omega_r) > limit) {
            out->omega_r = out->omega_r > NF_C(0.0) ? limit : -limit;
        }
        if (NF_FABS(out->omega_l) > limit) {
            out->omega_l = out->omega_l > NF_C(0.0) ? limit : -limit;
        }
    }
}

static void nf_fail(nf_controller_state *state, nf_controller_out *out, int code)
{
    out->v = out->omega = NF_C(0.0);
    out->omega_r = out->omega_l = NF_C(0.0);
    out->v_raw = out->omega_raw = NF_C(0.0);
    out->omega_r_raw = out->omega_l_raw = NF_C(0.0);
    out->scale = NF_C(1.0);
    out->saturated = 0;
    out->saddle_active = 0;
    out->V = out->grad_norm = out->min_eig = NF_C(0.0);
    out->error = code;
    state->last_error = code;
    state->escaping = 0;
}

static int nf_finite(nf_real x)
{
    return isfinite(x) != 0;
}

/* Escape amplitudes so that the mean drift [b1, a1 a2/(2w)] (body frame) is as long as
 * the limits b1 <= params->b1, a1 <= params->a1 allow, along the body-frame direction d. */
static void nf_escape_amplitudes(const nf_params *p, nf_real dx, nf_real dy, nf_real *b1,
    nf_real *a1)
{
    const nf_real lateral_max = p->a1 * p->a2 / (NF_C(2.0) * p->w);
    nf_real lam = NF_C(0.0);
    int first = 1;
    if (NF_FABS(dx) > NF_C(0.0)) {
        lam = p->b1 / NF_FABS(dx);
        first = 0;
    }
    if (NF_FABS(dy) > NF_C(0.0)) {
        const nf_real l2 = lateral_max / NF_FABS(dy);
        lam = (first || l2 < lam) ? l2 : lam;
    }
    *b1 = lam * dx;
    *a1 = NF_C(2.0) * p->w * lam * dy / p->a2;
}

#ifdef NF_SHAPE_FIELDS
/* A lower bound of the distance from (x, y) to the shapes (issue #11), min with best,
 * clamped at 0 (within a bounding circle, or in a room's corner beyond its inscribed
 * ellipse, 0: the escape is not allowed there; a pose inside a shape is not reported
 * negative, the evaluation's ERR_OUTSIDE tells it):
 * ellipses and boxes by the larger of two bounds: their circumscribed circles (radius
 * hypot(a, b)) and min(a, b) (rho - 1) / |(c, s)| with rho = max(|u|/a, |v|/b) in the
 * shape's frame (rho is at most the shape's own norm ||(u/a, v/b)||_2p, which grows by at
 * most |(c, s)| |w| / min(a, b) over a step w: tight beside a long side), polynomials by
 * their validated discs, a box workspace by its inscribed ellipse (a superellipse of
 * exponent p >= 1 holds the ellipse of its half-axes; a point at normalised radius rho
 * inside it is min(a, b)(1 - rho) from its boundary). Returns the updated best. */
static nf_real nf_shape_clearance(const nf_params *p, nf_real x, nf_real y, nf_real best)
{
    int i;
#ifdef NF_POLY_DISCS
    static const nf_real discs[][3] = NF_POLY_DISCS;
    for (i = 0; i < (int)(sizeof discs / sizeof discs[0]); ++i) {
        const nf_real dx = x - discs[i][0], dy = y - discs[i][1];
        const nf_real d = NF_SQRT(dx * dx + dy * dy) - discs[i][2];
        best = d < best ? (d > NF_C(0.0) ? d : NF_C(0.0)) : best;
    }
#endif
#define NF_SHAPE_DIST(field, rows, width, kind) \
    for (i = 0; i < (rows); ++i) { \
        const nf_real *r_ = (const nf_real *)p->field + i * (width); \
        if ((kind) == 0) { \
            const nf_real dx = x - r_[0], dy = y - r_[1]; \
            const nf_real u = NF_FABS(r_[2] * dx + r_[3] * dy) / r_[4]; \
            const nf_real v = NF_FABS(r_[2] * dy - r_[3] * dx) / r_[5]; \
            const nf_real k = NF_SQRT(r_[2] * r_[2] + r_[3] * r_[3]); \
            const nf_real rho = u > v ? u : v, lo = r_[4] < r_[5] ? r_[4] : r_[5]; \
            nf_real d = NF_SQRT(dx * dx + dy * dy) - NF_SQRT(r_[4] * r_[4] + r_[5] * r_[5]); \
            const nf_real dn = lo * (rho - NF_C(1.0)) / k; /* the norm bound, above */ \
            d = dn > d ? dn : d; \
            d = d > NF_C(0.0) ? d : NF_C(0.0); \
            best = d < best ? d : best; \
        } else if ((kind) == 2) { \
            const nf_real ex = x - p->workspace[0], ey = y - p->workspace[1]; \
            const nf_real u = (r_[0] * ex + r_[1] * ey) / r_[2], v = (r_[0] * ey - r_[1] * ex) / r_[3]; \
            const nf_real rho = NF_SQRT(u * u + v * v); \
            const nf_real d = rho < NF_C(1.0) ? (r_[2] < r_[3] ? r_[2] : r_[3]) * (NF_C(1.0) - rho) : NF_C(0.0); \
            best = d < best ? d : best; /* <= the circle bound of workspace[2] = hypot(a, b) */ \
        } \
    }
    NF_SHAPE_FIELDS(NF_SHAPE_DIST)
#undef NF_SHAPE_DIST
    (void)i;
    return best;
}
#endif

/* Signed distance from (x, y) to the nearest boundary of the free space: inflated
 * obstacles and the workspace circle (negative outside the free space, NaN for NaN). */
static nf_real nf_clearance(const nf_params *p, nf_real x, nf_real y)
{
    const nf_real wx = x - p->workspace[0], wy = y - p->workspace[1];
    nf_real best = p->workspace[2] - NF_SQRT(wx * wx + wy * wy);
    int i;
    for (i = 0; i < NF_N_OBSTACLES; ++i) {
        const nf_real dx = x - p->obstacle[i][0], dy = y - p->obstacle[i][1];
        const nf_real d2 = dx * dx + dy * dy, lim = best + p->obstacle[i][2];
        nf_real d;
        /* Skip the square root where the distance is surely >= best + radius (squares
         * compared with a margin of 16 eps for their rounding): a multiplication and a
         * comparison per obstacle instead of a square root (a libm call on a small core
         * that keeps errno). */
        if (lim > NF_C(0.0) && d2 > lim * lim * (NF_C(1.0) + NF_C(16.0) * NF_EPS)) {
            continue;
        }
        d = NF_SQRT(d2) - p->obstacle[i][2];
        best = d < best ? d : best;
    }
#ifdef NF_SHAPE_FIELDS
    /* First the workspace (a box replaces the circle bound), then the other shapes. */
    best = nf_shape_clearance(p, x, y, best);
#endif
    return best;
}

/* How far eq. (27) with amplitudes (a1, b1) can move the robot in one period:
 * max |v| = |a1| + |b1| times 2 pi / w. */
static nf_real nf_escape_reach(const nf_params *p, nf_real a1, nf_real b1)
{
    return (NF_FABS(a1) + NF_FABS(b1)) * (NF_C(6.283185307179586) / p->w);
}

/* The saddle threshold of a step: the config's when set, else the world's. */
static nf_real nf_eps_s(const nf_controller_config *config, const nf_params *params)
{
    return config->eps_s > NF_C(0.0) ? config->eps_s : params->eps_s;
}

/* A step's checks before the evaluation (controller_step): NF_OK or the error, recorded. */
static int nf_step_checks(nf_controller_state *state, const nf_params *params,
    const nf_controller_config *config, nf_real t, nf_controller_out *out)
{
    const nf_real eps_s = nf_eps_s(config, params);
    if (config->algorithm != NF_ALG_NEW && config->algorithm != NF_ALG_REFERENCE) {
        nf_fail(state, out, NF_ERR_CONFIG);
        return NF_ERR_CONFIG;
    }
    if (!(eps_s > NF_C(0.0)) || !nf_finite(eps_s)) {
        nf_fail(state, out, NF_ERR_CONFIG);
        return NF_ERR_CONFIG;
    }
    if (!nf_finite(t)) {
        nf_fail(state, out, NF_ERR_TIME);
        return NF_ERR_TIME;
    }
    return NF_OK;
}

/* The rest of a step, from the evaluation ev (its code) at pose. The callers evaluate, each
 * through its own entry point, so that controller_step's call tree (the robot's stack
 * bound, runtime/mcu.py) holds eval alone, not eval_packed's lanes. */
static int nf_step(nf_controller_state *state, const nf_params *params,
    const nf_controller_config *config, const nf_real pose[3], nf_real t, int code,
    const nf_eval_out *ev, nf_controller_out *out)
{
    nf_real v, omega, clearance = NF_C(0.0);
    int in_region = 0, have_clearance = 0;
    const nf_real eps_s = nf_eps_s(config, params);
    if (code != NF_OK) {
        nf_fail(state, out, code);
        return code;
    }
    if (!(params->wheel_radius > NF_C(0.0)) || !(params->track > NF_C(0.0))
        || !(params->wheel_speed_max > NF_C(0.0)) || !(params->w > NF_C(0.0))
        || !(params->a2 > NF_C(0.0))) {
        nf_fail(state, out, NF_ERR_PARAMS);
        return NF_ERR_PARAMS;
    }
    out->min_eig = NF_C(0.0);
    if (config->saddle_detection && ev->grad_norm < eps_s) {
        /* Sec. 5.1: ||grad V|| < eps_s and exactly one negative eigenvalue of H(V). */
        nf_real w[3], vec[9];
        NF_API(sym3_eig)(ev->hess, w, vec);
        out->min_eig = w[0];
        in_region = w[0] < NF_C(0.0) && w[1] > NF_C(0.0);
        if (in_region && !state->escaping) {
            /* Negative-curvature direction in the plane, pointing downhill; at the saddle
             * itself (grad V = 0) keep the previous direction, else head towards the goal. */
            nf_real nx = vec[0], ny = vec[3];
            const nf_real nn = NF_SQRT(nx * nx + ny * ny);
            const nf_real slope = nx * ev->grad[0] + ny * ev->grad[1];
            const nf_real tol = NF_C(1e-9) * ev->grad_norm;
            nf_real sgn = NF_C(1.0);
            if (!(nn > NF_C(0.0))) {
                nx = NF_C(1.0);
                ny = NF_C(0.0);
            } else {
                nx /= nn;
                ny /= nn;
            }
            if (slope > tol) {
                sgn = NF_C(-1.0);
            } else if (!(slope < -tol)) {
                /* Tie (at the saddle itself): keep the previous escape's side, or else go
                 * the way that faces the goal; a fixed rule breaks an exact tie. */
                if (state->have_dir) {
                    sgn = nx * state->dir[0] + ny * state->dir[1] < NF_C(0.0) ? NF_C(-1.0) : NF_C(1.0);
                } else {
                    const nf_real towards = nx * (params->goal[0] - pose[0])
                        + ny * (params->goal[1] - pose[1]);
                    const int flip = towards < NF_C(0.0)
                        || (towards == NF_C(0.0) && (ny < NF_C(0.0) || (ny == NF_C(0.0) && nx < NF_C(0.0))));
                    sgn = flip ? NF_C(-1.0) : NF_C(1.0);
                }
            }
            nx *= sgn;
            ny *= sgn;
            {
                /* Body frame: the mean drift of eq. (27) is [b1, a1 a2/(2w)] at heading theta. */
                const nf_real c = NF_COS(pose[2]), s = NF_SIN(pose[2]);
                nf_real b1, a1;
                nf_escape_amplitudes(params, c * nx + s * ny, -s * nx + c * ny, &b1, &a1);
                /* Eq. (27) is open loop: start it only where one period of it cannot
                 * reach a boundary. Near the workspace edge V is flat (V -> 1) and the
                 * test of Sec. 5.1 also holds where there is no saddle; escaping there
                 * drove the robot out of the free space (tests/test_property_based.py,
                 * docs/reliability.md, finding F5). */
                clearance = nf_clearance(params, pose[0], pose[1]);
                have_clearance = 1;
                if (clearance >= nf_escape_reach(params, a1, b1)) {
                    state->b1 = b1;
                    state->a1 = a1;
                    state->dir[0] = nx;
                    state->dir[1] = ny;
                    state->have_dir = 1;
                    state->escaping = 1;
                    state->t_start = t;
                    state->t_end = NF_C(-1.0);
                }
            }
        }
    }
    /* A running escape ends within half a period's reach of a boundary: one control step
     * moves the robot less than that for control periods below pi / w (0.5 s). */
    if (state->escaping && !have_clearance) {
        clearance = nf_clearance(params, pose[0], pose[1]); /* O(N): once per step at most */
        have_clearance = 1;
    }
    if (state->escaping
        && !(clearance >= NF_C(0.5) * nf_escape_reach(params, state->a1, state->b1))) {
        state->escaping = 0;
    }
    if (state->escaping) {
        if (in_region) {
            state->t_end = NF_C(-1.0);
        } else {
            /* Out of the region: finish the current period of eq. (27) first. Its mean
             * drift needs whole periods; stopping at the edge lets the robot fall back. */
            const nf_real period = NF_C(6.283185307179586) / params->w;
            if (state->t_end < NF_C(0.0)) {
                state->t_end = state->t_start + period * NF_CEIL((t - state->t_start) / period);
            }
            if (t >= state->t_end) {
                state->escaping = 0;
            }
        }
    }
    if (state->escaping) {
        /* Eq. (27): u_a = [a1 sin(w tau) + b1, a2 cos(w tau)], tau from the escape's start. */
        const nf_real tau = t - state->t_start;
        v = state->a1 * NF_SIN(params->w * tau) + state->b1;
        omega = params->a2 * NF_COS(params->w * tau);
        state->escape_steps++;
    } else if (config->algorithm == NF_ALG_NEW) {
        v = ev->u_new[0];
        omega = ev->u_new[1];
    } else {
        v = ev->u_ref[0];
        omega = ev->u_ref[1];
    }
    NF_API(wheel_speeds)(v, omega, params->wheel_radius, params->track, params->wheel_speed_max,
        config->wheel_scaling, out);
    out->saddle_active = state->escaping;
    out->V = ev->V;
    out->grad_norm = ev->grad_norm;
    out->error = NF_OK;
    if (!(nf_finite(out->v) && nf_finite(out->omega) && nf_finite(out->omega_r)
            && nf_finite(out->omega_l) && nf_finite(out->omega_r_raw)
            && nf_finite(out->omega_l_raw))) {
        state->escaping = 0;
        nf_fail(state, out, NF_ERR_NONFINITE);
        return NF_ERR_NONFINITE;
    }
    state->steps++;
    state->last_error = NF_OK;
    return NF_OK;
}

int NF_API(controller_step)(nf_controller_state *state, const nf_params *params,
    const nf_controller_config *config, const nf_real pose[3], nf_real t, nf_controller_out *out)
{
    nf_eval_out ev;
    int code = nf_step_checks(state, params, config, t, out);
    if (code != NF_OK) {
        return code;
    }
    code = nf_eval(params, pose, &ev);
    return nf_step(state, params, config, pose, t, code, &ev, out);
}

int NF_API(controller_step_packed)(nf_controller_state *state, const nf_packed *packed,
    const nf_controller_config *config, const nf_real pose[3], nf_real t, nf_controller_out *out)
{
    nf_eval_out ev;
    int code = nf_step_checks(state, &packed->params, config, t, out);
    if (code != NF_OK) {
        return code;
    }
    code = NF_API(eval_packed)(packed, pose, &ev);
    return nf_step(state, &packed->params, config, pose, t, code, &ev, out);
}
