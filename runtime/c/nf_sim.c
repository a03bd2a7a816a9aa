/* nf_sim.c - see nf_sim.h. */
#include "nf_strict_fp.h"

#include <math.h>

#include "nf_sim.h"

#ifdef NF_SHAPE_FIELDS
/* A lower bound of the distance from (x, y) to the shapes (issue #11), min with best,
 * clamped at 0 (within a bounding circle, or in a room's corner beyond its inscribed
 * ellipse, 0: the escape is not allowed there; a pose inside a shape is not reported
 * negative, the evaluation's ERR_OUTSIDE tells it):
 * ellipses and boxes by the larger of their circumscribed circle's bound and the norm
 * bound min(a, b) (rho - 1) / |(c, s)| (nf_controller.c says why), polynomials by their
 * validated discs, a box workspace by its inscribed ellipse (a superellipse of
 * exponent p >= 1 holds the ellipse of its half-axes; a point at normalised radius rho
 * inside it is min(a, b)(1 - rho) from its boundary). Returns the updated best. */
static double nf_sim_shape_clearance(const nf_params *p, double x, double y, double best)
{
    int i;
#ifdef NF_POLY_DISCS
    static const nf_real discs[][3] = NF_POLY_DISCS;
    for (i = 0; i < (int)(sizeof discs / sizeof discs[0]); ++i) {
        const double dx = x - (double)discs[i][0], dy = y - (double)discs[i][1];
        const double d = sqrt(dx * dx + dy * dy) - (double)discs[i][2];
        best = d < best ? (d > 0.0 ? d : 0.0) : best;
    }
#endif
/* In double from the row's values (explicit conversions: the float build compiles with
 * -Wdouble-promotion -Werror). */
#define NF_SHAPE_DIST(field, rows, width, kind) \
    for (i = 0; i < (rows); ++i) { \
        const nf_real *r_ = (const nf_real *)p->field + i * (width); \
        if ((kind) == 0) { \
            const double dx = x - (double)r_[0], dy = y - (double)r_[1]; \
            const double ha = (double)r_[4], hb = (double)r_[5]; \
            const double c_ = (double)r_[2], s_ = (double)r_[3]; \
            const double u = fabs(c_ * dx + s_ * dy) / ha, v = fabs(c_ * dy - s_ * dx) / hb; \
            const double rho = u > v ? u : v, lo = ha < hb ? ha : hb; \
            const double dn = lo * (rho - 1.0) / sqrt(c_ * c_ + s_ * s_); \
            double d = sqrt(dx * dx + dy * dy) - sqrt(ha * ha + hb * hb); \
            d = dn > d ? dn : d; /* the controller's two bounds (nf_controller.c) */ \
            d = d > 0.0 ? d : 0.0; \
            best = d < best ? d : best; \
        } else if ((kind) == 2) { \
            const double ex = x - (double)p->workspace[0], ey = y - (double)p->workspace[1]; \
            const double c_ = (double)r_[0], s_ = (double)r_[1]; \
            const double ha = (double)r_[2], hb = (double)r_[3]; \
            const double u = (c_ * ex + s_ * ey) / ha, v = (c_ * ey - s_ * ex) / hb; \
            const double rho = sqrt(u * u + v * v); \
            const double d = rho < 1.0 ? (ha < hb ? ha : hb) * (1.0 - rho) : 0.0; \
            best = d < best ? d : best; /* <= the circle bound of workspace[2] = hypot(a, b) */ \
        } \
    }
    NF_SHAPE_FIELDS(NF_SHAPE_DIST)
#undef NF_SHAPE_DIST
    (void)i;
    return best;
}
#endif

double NF_API(clearance)(const nf_params *params, double x, double y)
{
    const double wx = x - (double)params->workspace[0], wy = y - (double)params->workspace[1];
    double best = (double)params->workspace[2] - sqrt(wx * wx + wy * wy);
    int i;
    for (i = 0; i < NF_N_OBSTACLES; ++i) {
        const double dx = x - (double)params->obstacle[i][0];
        const double dy = y - (double)params->obstacle[i][1];
        const double d = sqrt(dx * dx + dy * dy) - (double)params->obstacle[i][2];
        best = d < best ? d : best;
    }
#ifdef NF_SHAPE_FIELDS
    best = nf_sim_shape_clearance(params, x, y, best);
#endif
    return best;
}

/* xoshiro-style generator (splitmix64), with Box-Muller for normal deviates. */
static unsigned long long nf_next(unsigned long long *s)
{
    unsigned long long z = (*s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static double nf_uniform(unsigned long long *s)
{
    return ((double)(nf_next(s) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

static double nf_normal(unsigned long long *s)
{
    const double u1 = nf_uniform(s), u2 = nf_uniform(s);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

static void nf_unicycle(const double q[3], double v, double w, double dq[3])
{
    dq[0] = v * cos(q[2]);
    dq[1] = v * sin(q[2]);
    dq[2] = w;
}

static void nf_rk4(double q[3], double v, double w, double h)
{
    double k1[3], k2[3], k3[3], k4[3], t[3];
    int k;
    nf_unicycle(q, v, w, k1);
    for (k = 0; k < 3; ++k) t[k] = q[k] + 0.5 * h * k1[k];
    nf_unicycle(t, v, w, k2);
    for (k = 0; k < 3; ++k) t[k] = q[k] + 0.5 * h * k2[k];
    nf_unicycle(t, v, w, k3);
    for (k = 0; k < 3; ++k) t[k] = q[k] + h * k3[k];
    nf_unicycle(t, v, w, k4);
    for (k = 0; k < 3; ++k) q[k] += h / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]);
}

#define NF_LOG(field, value) \
    do { \
        if (rec->field) rec->field[step] = (value); \
    } while (0)

int NF_API(simulate)(const nf_params *params, const nf_controller_config *config,
    const nf_sim_config *sim, const double start[3], nf_sim_log *rec)
{
    nf_controller_state state;
    nf_packed packed; /* the vectorised obstacle loop (controller_step_packed) */
    unsigned long long rng = sim->seed;
    double q[3];
    long step;
    int k, first_error = NF_OK;
    if (!(sim->control_period > 0.0) || sim->substeps < 1 || sim->n_control_steps < 0
        || !(sim->noise_sigma >= 0.0) || !(sim->quantum >= 0.0)) {
        return NF_ERR_CONFIG;
    }
    NF_API(controller_init)(&state);
    NF_API(pack)(params, &packed);
    for (k = 0; k < 3; ++k) q[k] = start[k];
    for (step = 0; step <= sim->n_control_steps; ++step) {
        const double t = (double)step * sim->control_period;
        nf_real meas[3];
        nf_controller_out out;
        int code, sub;
        for (k = 0; k < 3; ++k) {
            double m = q[k];
            if (sim->noise_sigma > 0.0) m += sim->noise_sigma * nf_normal(&rng);
            if (sim->quantum > 0.0) m = sim->quantum * floor(m / sim->quantum + 0.5);
            meas[k] = (nf_real)m;
        }
        code = NF_API(controller_step_packed)(&state, &packed, config, meas, (nf_real)t, &out);
        if (code != NF_OK && first_error == NF_OK) first_error = code;
        NF_LOG(t, t);
        NF_LOG(x, q[0]);
        NF_LOG(y, q[1]);
        NF_LOG(theta, q[2]);
        NF_LOG(v, (double)out.v);
        NF_LOG(omega, (double)out.omega);
        NF_LOG(omega_r_raw, (double)out.omega_r_raw);
        NF_LOG(omega_l_raw, (double)out.omega_l_raw);
        NF_LOG(omega_r, (double)out.omega_r);
        NF_LOG(omega_l, (double)out.omega_l);
        NF_LOG(V, (double)out.V);
        NF_LOG(grad_norm, (double)out.grad_norm);
        NF_LOG(clearance, NF_API(clearance)(params, q[0], q[1]));
        NF_LOG(saddle_active, out.saddle_active);
        NF_LOG(saturated, out.saturated);
        NF_LOG(error, out.error);
        if (step == sim->n_control_steps) break;
        for (sub = 0; sub < sim->substeps; ++sub) {
            nf_rk4(q, (double)out.v, (double)out.omega, sim->control_period / sim->substeps);
        }
    }
    return first_error;
}
