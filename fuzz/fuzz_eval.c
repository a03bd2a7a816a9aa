/* fuzz_eval.c - libFuzzer target: the generated nf_<world>_eval (both precisions, chosen
 * by NF_WORLD_HEADER). One input = one parameter set and up to 8 poses; see nf_fuzz.h
 * for the decoding and the invariants. */
#include "nf_fuzz.h"

#if NF_IS_FLOAT && defined(NF_FUZZ_DIFF)
#include "fz_double.h"

/* Differential check: the double build of the same world at the same (float) inputs. */
static void fz_diff(const nf_params *p, const nf_real *q, int pcheck, const nf_eval_out *out)
{
    FZ_D(eval_out) o;
    const int code = fz_double_eval(p, q, &o);
    /* The float build decides inside/outside on its own roundings: compare where both
     * evaluate. V is well conditioned; allow 2^-14 relative (float: |log C| ulps). */
    if (fz_strict() >= 1 && pcheck == NF_OK && fz_physical(p, q) && code == 0 && out != NULL) {
        /* Within sqrt(TINY) of the goal C is subnormal: V is exact to an absolute
         * TINY (c beta(goal))^(-1/kappa) there (docs/numerics.md, distance to the goal). */
        const double near_goal = 4.0 * (double)FLT_MIN
            * exp(-fz_log_cbeta_goal(p) / (double)p->kappa);
        const double tol = 6.103515625e-05 * (o.V > 1e-30 ? o.V : 1e-30) + 1e-37 + near_goal;
        if (!(fabs((double)out->V - o.V) <= tol)) {
            fprintf(stderr, "\nfloat V %.9g, double V %.17g\n", (double)out->V, o.V);
            fz_fail("|V_float - V_double| <= 2^-14 V_double", p, q, code);
        }
    }
}
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* params_check's code against an oracle of its first checks (nf_<world>.h documents the
 * order): any non-finite value gives NONFINITE, else kappa outside [1, 1000] gives KAPPA,
 * else a non-positive gain, saddle or robot constant fails one of the next three checks;
 * and OK only with every obstacle strictly inside the workspace. */
static void fz_check_param_code(const nf_params *p, int pcheck)
{
    const nf_real scalars[] = { p->kappa, p->k_w, p->a, p->b_bar, p->eps_g, p->eps_e, p->eps_f,
        p->eps_s, p->a1, p->a2, p->w, p->b1, p->wheel_radius, p->track, p->wheel_speed_max,
        p->log_beta_scale };
    int finite = 1, i, k;
    for (k = 0; k < 3; ++k) {
        finite = finite && isfinite(p->goal[k]) && isfinite(p->workspace[k]);
    }
    for (i = 0; i < NF_N_OBSTACLES; ++i) {
        for (k = 0; k < 3; ++k) {
            finite = finite && isfinite(p->obstacle[i][k]);
        }
    }
    for (k = 0; k < (int)(sizeof scalars / sizeof scalars[0]); ++k) {
        finite = finite && isfinite(scalars[k]);
    }
    FZ_CHECK(pcheck == NF_OK || (pcheck >= NF_PARAM_CODE_MIN && pcheck <= NF_PARAM_CODE_MAX),
        p, p->goal, pcheck);
    if (!finite) {
        FZ_CHECK(pcheck == NF_ERR_PARAM_NONFINITE, p, p->goal, pcheck);
        return;
    }
    FZ_CHECK((pcheck == NF_ERR_PARAM_KAPPA) == !(p->kappa >= 1 && p->kappa <= 1000), p, p->goal,
        pcheck);
    if (pcheck > NF_ERR_PARAM_ROBOT || pcheck == NF_OK) {
        FZ_CHECK(p->k_w > 0 && p->a > 0 && p->b_bar > 0 && p->eps_g > 0 && p->eps_e > 0
                && p->eps_f > 0 && p->eps_s > 0 && p->a1 > 0 && p->a2 > 0 && p->w > 0 && p->b1 > 0
                && p->wheel_radius > 0 && p->track > 0 && p->wheel_speed_max > 0,
            p, p->goal, pcheck);
    }
    for (i = 0; pcheck == NF_OK && i < NF_N_OBSTACLES; ++i) {
        const nf_real dx = p->obstacle[i][0] - p->workspace[0];
        const nf_real dy = p->obstacle[i][1] - p->workspace[1];
        FZ_CHECK(p->obstacle[i][2] > 0 && dx * dx + dy * dy < p->workspace[2] * p->workspace[2],
            p, p->goal, pcheck);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_in in;
    /* Heap blocks of exactly the API's sizes, so that ASan sees any read beyond them. */
    nf_params *p = (nf_params *)malloc(sizeof *p);
    nf_real *q = (nf_real *)malloc(3 * sizeof *q);
    nf_real prev[3];
    nf_eval_out out;
    int pcheck, k, n;
    if (p == NULL || q == NULL) {
        abort();
    }
    in.p = data;
    in.n = size;
    fz_params(&in, p);
    pcheck = nf_params_check(p);
    fz_check_param_code(p, pcheck);
    FZ_CHECK(nf_params_check(p) == pcheck, p, p->goal, pcheck);
    prev[0] = p->goal[0];
    prev[1] = p->goal[1];
    prev[2] = p->goal[2];
    n = 1 + fz_u8(&in) % 8;
    for (k = 0; k < n; ++k) {
        fz_pose(&in, p, prev, q);
        const int code = fz_check_eval(p, q, pcheck, &out);
#if NF_IS_FLOAT && defined(NF_FUZZ_DIFF)
        fz_diff(p, q, pcheck, code == NF_OK ? &out : NULL);
#else
        (void)code;
#endif
        memcpy(prev, q, sizeof prev);
    }
    free(q);
    free(p);
    return 0;
}
