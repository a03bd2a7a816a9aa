/* fz_double.h - the double build of the same world beside a float target (NF_FUZZ_DIFF):
 * NF_FUZZ_DIFF_HEADER names its header, NF_FUZZ_DIFF_PREFIX its prefix (nf_paper_).
 * Included by the float targets after nf_fuzz.h, which declares fz_double_fits_float. */
#ifndef FZ_DOUBLE_H
#define FZ_DOUBLE_H

#undef NF_USE_GENERIC_NAMES
#include NF_FUZZ_DIFF_HEADER
#define FZ_CAT2(a, b) a##b
#define FZ_CAT(a, b) FZ_CAT2(a, b)
#define FZ_D(name) FZ_CAT(NF_FUZZ_DIFF_PREFIX, name)

/* p as the double build's params: every field, the shape arrays included. */
static void fz_to_double(const nf_params *p, FZ_D(params) *d)
{
    int i, k;
    for (k = 0; k < 3; ++k) {
        d->goal[k] = (double)p->goal[k];
        d->workspace[k] = (double)p->workspace[k];
    }
    for (i = 0; i < NF_N_OBSTACLES; ++i) {
        for (k = 0; k < 3; ++k) {
            d->obstacle[i][k] = (double)p->obstacle[i][k];
        }
    }
    d->kappa = (double)p->kappa;
    d->k_w = (double)p->k_w;
    d->a = (double)p->a;
    d->b_bar = (double)p->b_bar;
    d->eps_g = (double)p->eps_g;
    d->eps_e = (double)p->eps_e;
    d->eps_f = (double)p->eps_f;
    d->eps_s = (double)p->eps_s;
    d->a1 = (double)p->a1;
    d->a2 = (double)p->a2;
    d->w = (double)p->w;
    d->b1 = (double)p->b1;
    d->wheel_radius = (double)p->wheel_radius;
    d->track = (double)p->track;
    d->wheel_speed_max = (double)p->wheel_speed_max;
    d->log_beta_scale = (double)p->log_beta_scale;
#ifdef NF_SHAPE_FIELDS
#define FZ_SHAPE_TO_DOUBLE(field, rows, width, kind) \
    for (i = 0; i < (rows) * (width); ++i) { \
        ((double *)d->field)[i] = (double)((const nf_real *)p->field)[i]; \
    }
    NF_SHAPE_FIELDS(FZ_SHAPE_TO_DOUBLE)
#undef FZ_SHAPE_TO_DOUBLE
#endif
    (void)i;
}

/* The double build at p, q: code, outputs in o. */
static int fz_double_eval(const nf_params *p, const nf_real *q, FZ_D(eval_out) *o)
{
    FZ_D(params) d;
    double qd[3];
    int k;
    fz_to_double(p, &d);
    for (k = 0; k < 3; ++k) {
        qd[k] = (double)q[k];
    }
    return FZ_D(eval)(&d, qd, o);
}

#ifdef NF_SHAPE_FIELDS
/* The float build's claims hold where its outputs are representable: the double build at
 * the same inputs returns OK with every output below FLT_MAX / 256. (Next to a shape or a
 * box wall H(V) may exceed the float range, as next to a circle at large kappa, finding F6,
 * where fz_beyond_range decides for circles; it does not know the shapes.) */
static int fz_double_fits_float(const nf_params *p, const nf_real *q)
{
    FZ_D(eval_out) o;
    const double big = (double)FLT_MAX / 256.0;
    int k, ok = fz_double_eval(p, q, &o) == 0 && fabs(o.V) <= big && fabs(o.grad_norm) <= big;
    for (k = 0; k < 3; ++k) ok = ok && fabs(o.grad[k]) <= big;
    for (k = 0; k < 9; ++k) ok = ok && fabs(o.hess[k]) <= big;
    for (k = 0; k < 2; ++k) ok = ok && fabs(o.u_new[k]) <= big && fabs(o.u_ref[k]) <= big;
    return ok;
}
#endif

#endif /* FZ_DOUBLE_H */
