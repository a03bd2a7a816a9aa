/* fz_eval.h - part of nf_fuzz.h: the eval invariants, the domain of the strict claims (fz_physical) and fz_check_eval.
 * Included by nf_fuzz.h only (it needs that file's macros and types). */
#ifndef FZ_EVAL_H
#define FZ_EVAL_H

/* ---- eval invariants ---------------------------------------------------------------- */

/* V of eq. (4) lies in [0, 1]; the log form computes it with a relative error of a few
 * ulps times |log C|, so on a boundary allow that much below 1. */
#if NF_IS_FLOAT
#define FZ_V_TOL FZ_LDEXP(FZ_R(1.0), -16)
#else
#define FZ_V_TOL FZ_LDEXP(FZ_R(1.0), -40)
#endif

/* a - b computed exactly (TwoSum error zero)? */
static inline int fz_exact_diff(nf_real a, nf_real b, nf_real *d)
{
    const nf_real t = a - b, bb = t - a;
    *d = t;
    return (a - (t - bb)) - (b + bb) == FZ_R(0.0);
}

#ifdef NF_SHAPE_FIELDS
/* A box workspace (kind 2 of NF_SHAPE_FIELDS): workspace[2] is then hypot(a, b), a size
 * scale, not a radius of its boundary. */
#define FZ_KIND_IS_WS_BOX(field, rows, width, kind) || (kind) == 2
#define FZ_WS_IS_BOX (0 NF_SHAPE_FIELDS(FZ_KIND_IS_WS_BOX))
#else
#define FZ_WS_IS_BOX 0
#endif

/* q exactly on a circle of the world: an axis point whose offset from the centre is
 * the radius exactly (the obstacle or workspace function is then exactly zero). */
static inline int fz_on_boundary(const nf_params *p, const nf_real *q)
{
    int i;
    for (i = FZ_WS_IS_BOX ? 0 : -1; i < NF_N_OBSTACLES; ++i) {
        const nf_real *c = i < 0 ? p->workspace : p->obstacle[i];
        nf_real dx, dy;
        if (fz_exact_diff(q[0], c[0], &dx) && fz_exact_diff(q[1], c[1], &dy)
            && ((dy == FZ_R(0.0) && FZ_FABS(dx) == c[2])
                || (dx == FZ_R(0.0) && FZ_FABS(dy) == c[2]))) {
            return 1;
        }
    }
    return 0;
}

/* Where the exact H(V) is not representable (finding F6). On a boundary circle k
 * (beta = 0) dV/dbeta = -C^-kappa / kappa and d2V/dbeta2 = (1 + 1/kappa) C^-2kappa / kappa,
 * so |H(V)| ~ |grad beta|^2 C^-2kappa with |grad beta| = |grad f_k| prod_(j != k) |f_j|:
 * beyond the floating-point range where C^kappa < |grad beta| / sqrt(HUGE), and near the
 * boundary in a sliver of width ~ C^kappa / |grad beta|. ERR_NONFINITE is the right answer
 * there. Conservatively: within a relative 2^-10 of a circle and C^kappa below 64 times
 * that bound (in logarithms, double precision for both builds). */
static inline int fz_beyond_range(const nf_params *p, const nf_real *q)
{
    const double dx = (double)q[0] - (double)p->goal[0], dy = (double)q[1] - (double)p->goal[1];
    const double dt = (double)q[2] - (double)p->goal[2], kw = (double)p->k_w;
    const double r2 = dx * dx + dy * dy;
    const double lck = (double)p->kappa * log(r2 + dt * dt * kw / (kw + r2));
    double lf[NF_N_OBSTACLES + 1], lsum = (double)p->log_beta_scale, lbeta = lsum;
    int i, k = -2, n_near = 0;
    for (i = -1; i < NF_N_OBSTACLES; ++i) {
        const nf_real *o = i < 0 ? p->workspace : p->obstacle[i];
        const double ox = (double)q[0] - (double)o[0], oy = (double)q[1] - (double)o[1];
        const double d2 = ox * ox + oy * oy, rr = (double)o[2] * (double)o[2];
        lf[i + 1] = log(fabs(d2 - rr));
        lbeta += lf[i + 1];
        n_near += fabs(d2 - rr) < 0.03125 * (d2 + rr);
        if (fabs(d2 - rr) < 0.0009765625 * (d2 + rr) && k == -2) {
            k = i;
            lf[i + 1] = log(2.0 * fabs((double)o[2])); /* |grad f_k| on the circle */
        }
        lsum += lf[i + 1];
    }
    /* Beyond the domain of docs/numerics.md (issue #17), where eval returns ERR_NONFINITE
     * rather than lose digits: W = D^(-1/kappa) below the smallest normal number (D =
     * C^kappa + beta; V = C W < 4e8 TINY there), and two boundaries both within a relative
     * 2^-5 (the second one's factor is folded into the product, which may underflow). */
    if ((lck > lbeta ? lck : lbeta) / (double)p->kappa > -log((double)FZ_TINY) - 2.0
        || n_near > 1) {
        return 1;
    }
    return k != -2 && lck < lsum - 0.5 * log((double)FZ_HUGE) + log(64.0);
}

/* ln (c beta) at the goal (double for both builds): near the goal V ~ C (c beta)^(-1/kappa). */
static inline double fz_log_cbeta_goal(const nf_params *p)
{
    double l = (double)p->log_beta_scale;
    int i;
    for (i = -1; i < NF_N_OBSTACLES; ++i) {
        const nf_real *o = i < 0 ? p->workspace : p->obstacle[i];
        const double ox = (double)p->goal[0] - (double)o[0], oy = (double)p->goal[1] - (double)o[1];
        l += log(fabs(ox * ox + oy * oy - (double)o[2] * (double)o[2]));
    }
    return l;
}

#ifdef NF_SHAPE_FIELDS
/* A shaped world's geometry as generated: goal position, workspace, circles and every
 * shape parameter equal to the defaults (certified by the world validation's interval
 * arithmetic, docs/numerics.md). Edited geometry passes params_check only with bounding
 * discs apart and inside the room (since 22 Dec; before, it was not re-checked and a pose
 * could lie on two boundaries at once, where ERR_NONFINITE is a right answer:
 * docs/reliability.md, after F11); the harness keeps that weaker invariant for it. */
static inline int fz_default_geometry(const nf_params *p)
{
    const nf_params *d = &nf_params_default;
    int i, k;
    if (!(p->goal[0] == d->goal[0] && p->goal[1] == d->goal[1])) {
        return 0;
    }
    for (k = 0; k < 3; ++k) {
        if (!(p->workspace[k] == d->workspace[k])) {
            return 0;
        }
    }
    for (i = 0; i < NF_N_OBSTACLES; ++i) {
        for (k = 0; k < 3; ++k) {
            if (!(p->obstacle[i][k] == d->obstacle[i][k])) {
                return 0;
            }
        }
    }
#define FZ_SHAPE_DEFAULT(field, rows, width, kind) \
    for (i = 0; i < (rows) * (width); ++i) { \
        if (!(((const nf_real *)p->field)[i] == ((const nf_real *)d->field)[i])) return 0; \
    }
    NF_SHAPE_FIELDS(FZ_SHAPE_DEFAULT)
#undef FZ_SHAPE_DEFAULT
    return 1;
}
#endif

#if NF_IS_FLOAT && defined(NF_FUZZ_DIFF) && defined(NF_SHAPE_FIELDS)
static int fz_double_fits_float(const nf_params *p, const nf_real *q); /* fz_double.h */
#define FZ_FLOAT_CLAIM(p, q) fz_double_fits_float(p, q)
#else
#define FZ_FLOAT_CLAIM(p, q) 1
#endif

/* The domain of the strict claims at level 1 (see NF_FUZZ_STRICT). It includes the
 * beta-scale row of docs/numerics.md: c beta(goal) >= e^(-14 kappa), so that V rises from 0
 * at the goal over a distance the precision resolves (found by the campaign: ln c = -FLT_MAX
 * makes V a step, 0 at the goal and 1 at 1e-45 m, where C underflows). */
static inline int fz_physical(const nf_params *p, const nf_real *q)
{
    int i;
    if (!(fz_log_cbeta_goal(p) >= -14.0 * (double)p->kappa)) {
        return 0;
    }
    const nf_real gains[6] = { p->k_w, p->a, p->b_bar, p->eps_g, p->eps_e, p->eps_f };
    if (!(FZ_FABS(q[2] - p->goal[2]) <= FZ_R(NF_FUZZ_THETA_MAX))
        || !(p->workspace[2] >= FZ_R(NF_FUZZ_MIN_LENGTH))) {
        return 0;
    }
    for (i = 0; i < 6; ++i) {
        if (!(gains[i] >= FZ_R(NF_FUZZ_GAIN_MIN) && gains[i] <= FZ_R(NF_FUZZ_GAIN_MAX))) {
            return 0;
        }
    }
    for (i = 0; i < NF_N_OBSTACLES; ++i) {
        if (!(p->obstacle[i][2] >= FZ_R(NF_FUZZ_MIN_LENGTH))) {
            return 0;
        }
    }
#ifdef NF_SHAPE_FIELDS
    if (!fz_default_geometry(p)) {
        return 0;
    }
#if !(NF_IS_FLOAT && defined(NF_FUZZ_DIFF))
    /* fz_beyond_range bounds H(V) next to circles only; next to a shape or a box wall it
     * exceeds the range for some kappa and ln c (ln c = 1e4 on the room's wall, double).
     * Without the double build's outputs to decide (FZ_FLOAT_CLAIM), keep both as
     * generated. */
    if (!(p->kappa == nf_params_default.kappa
            && p->log_beta_scale == nf_params_default.log_beta_scale)) {
        return 0;
    }
#endif
#endif
    return !fz_beyond_range(p, q) && FZ_FLOAT_CLAIM(p, q);
}

static inline int fz_eval_all_finite(const nf_eval_out *o)
{
    int k, ok = fz_finite(o->V) && fz_finite(o->grad_norm);
    for (k = 0; k < 3; ++k) ok = ok && fz_finite(o->grad[k]);
    for (k = 0; k < 9; ++k) ok = ok && fz_finite(o->hess[k]);
    for (k = 0; k < 2; ++k) ok = ok && fz_finite(o->u_new[k]) && fz_finite(o->u_ref[k]);
    return ok;
}

static inline int fz_eval_all_zero(const nf_eval_out *o)
{
    int k, ok = o->V == FZ_R(0.0) && o->grad_norm == FZ_R(0.0);
    for (k = 0; k < 3; ++k) ok = ok && o->grad[k] == FZ_R(0.0);
    for (k = 0; k < 9; ++k) ok = ok && o->hess[k] == FZ_R(0.0);
    for (k = 0; k < 2; ++k) ok = ok && o->u_new[k] == FZ_R(0.0) && o->u_ref[k] == FZ_R(0.0);
    return ok;
}

/* eval_packed (the vectorised loop, what the simulator steps through) of pack(p) at q: the
 * invariants of eval's outputs, and eval's verdict (code) up to the one place where the
 * two passes may differ, the product's range (OK against ERR_NONFINITE: the lanes group
 * the factors differently). */
static inline void fz_check_packed(const nf_params *p, const nf_real *q, int pcheck, int code,
    int strict)
{
    static nf_packed pk; /* large; the targets are single-threaded */
    nf_eval_out o;
    const int pose_finite = fz_finite(q[0]) && fz_finite(q[1]) && fz_finite(q[2]);
    int c;
    NF_API(pack)(p, &pk);
    memset(&o, 0xA5, sizeof o);
    c = NF_API(eval_packed)(&pk, q, &o);
    FZ_CHECK(c == code || ((c == NF_OK || c == NF_ERR_NONFINITE)
                 && (code == NF_OK || code == NF_ERR_NONFINITE)), p, q, c);
    FZ_CHECK((c == NF_ERR_INPUT) == !pose_finite, p, q, c);
    FZ_CHECK(c != NF_ERR_PARAMS || pcheck != NF_OK, p, q, c);
    if (c == NF_OK) {
        FZ_CHECK(fz_eval_all_finite(&o), p, q, c);
        FZ_CHECK(o.hess[1] == o.hess[3] && o.hess[2] == o.hess[6] && o.hess[5] == o.hess[7],
            p, q, c);
        FZ_CHECK(o.grad_norm >= FZ_R(0.0), p, q, c);
        if (strict) {
            FZ_CHECK(o.V >= FZ_R(0.0) && o.V <= FZ_R(1.0), p, q, c);
        }
    } else {
        FZ_CHECK(fz_eval_all_zero(&o), p, q, c);
    }
}

/* Evaluate at q (params in caller memory of exactly sizeof(nf_params) bytes) and check
 * every eval invariant; pcheck is nf_params_check(p). Returns the code. */
static inline int fz_check_eval(const nf_params *p, const nf_real *q, int pcheck, nf_eval_out *out)
{
    nf_params p_copy;
    nf_real q_copy[3];
    nf_eval_out again;
    const int pose_finite = fz_finite(q[0]) && fz_finite(q[1]) && fz_finite(q[2]);
    /* The strict claims' domain, once per evaluation (in a shaped float world it runs the
     * double build, FZ_FLOAT_CLAIM). */
    const int strict = fz_strict() >= 1 && pcheck == NF_OK
        && (fz_strict() > 1 || fz_physical(p, q));
    int code;
    memcpy(&p_copy, p, sizeof p_copy);
    memcpy(q_copy, q, sizeof q_copy);
    memset(out, 0xA5, sizeof *out); /* garbage: every output must be written */
    code = nf_eval(p, q, out);
    FZ_CHECK(code >= NF_OK && code <= NF_ERR_NONFINITE, p, q, code);
    FZ_CHECK(memcmp(&p_copy, p, sizeof p_copy) == 0, p, q, code);
    FZ_CHECK(memcmp(q_copy, q, sizeof q_copy) == 0, p, q, code);
    FZ_CHECK((code == NF_ERR_INPUT) == !pose_finite, p, q, code);
    FZ_CHECK(code != NF_ERR_PARAMS || pcheck != NF_OK, p, q, code);
    if (code == NF_OK) {
        FZ_CHECK(fz_eval_all_finite(out), p, q, code);
        FZ_CHECK(out->hess[1] == out->hess[3] && out->hess[2] == out->hess[6]
                && out->hess[5] == out->hess[7], p, q, code);
        FZ_CHECK(out->grad_norm >= FZ_R(0.0), p, q, code);
    } else {
        FZ_CHECK(fz_eval_all_zero(out), p, q, code);
    }
    if (strict && pose_finite) {
        FZ_CHECK(code == NF_OK || code == NF_ERR_OUTSIDE, p, q, code);
        if (code == NF_OK) {
            /* V <= 1 exactly: the head clamps the rounding of C W (issue #17). */
            FZ_CHECK(out->V >= FZ_R(0.0) && out->V <= FZ_R(1.0), p, q, code);
        }
        if (code == NF_OK && fz_on_boundary(p, q)) { /* eq. (4): V = 1 where beta = 0 */
            FZ_CHECK(FZ_FABS(out->V - FZ_R(1.0)) <= FZ_V_TOL, p, q, code);
        }
    }
    if (strict && q[0] == p->goal[0] && q[1] == p->goal[1] && q[2] == p->goal[2]) {
        /* At the goal V, grad V and both controls are exactly zero. */
        FZ_CHECK(code == NF_OK && out->V == FZ_R(0.0) && out->grad_norm == FZ_R(0.0), p, q, code);
        FZ_CHECK(out->grad[0] == FZ_R(0.0) && out->grad[1] == FZ_R(0.0)
                && out->grad[2] == FZ_R(0.0), p, q, code);
        FZ_CHECK(out->u_new[0] == FZ_R(0.0) && out->u_new[1] == FZ_R(0.0)
                && out->u_ref[0] == FZ_R(0.0) && out->u_ref[1] == FZ_R(0.0), p, q, code);
    }
    if (fz_trace()) {
        fprintf(stderr, "eval (%a, %a, %a) check %d -> %d V %a\n", (double)q[0], (double)q[1],
            (double)q[2], pcheck, code, (double)out->V);
    }
    memset(&again, 0x5A, sizeof again);
    FZ_CHECK(nf_eval(p, q, &again) == code, p, q, code);
    FZ_CHECK(memcmp(&again, out, sizeof again) == 0, p, q, code);
    fz_check_packed(p, q, pcheck, code, strict);
    return code;
}

#endif /* FZ_EVAL_H */
