/* edge_cases.c - deterministic edge-case sweep of eval and controller_step, for the
 * sanitizer builds (tests/test_sanitizers.py; make -C fuzz edge). Every case goes through
 * the invariant checks of nf_fuzz.h (which abort on a violation); the sanitizers abort on
 * any report. Prints the number of evaluations and controller steps.
 *
 * Cases: a grid over the workspace at several headings; every boundary (each obstacle and
 * the workspace) at 720 angles and -3..3 ulps; the goal and the paper's saddles and ulps
 * around them; every pose coordinate and every parameter set to each special value
 * (NaN, +-Inf, +-0, subnormals, DBL/FLT_MIN and _MAX, ...); the world rescaled by 2^e;
 * controller configurations, states and times at special values; closed loops from the
 * paper's start and from a saddle; sym3_eig and wheel_speeds on pseudo-random inputs. */
#include "nf_fuzz.h"

static long n_eval, n_step;

static int check_pose(const nf_params *p, int pcheck, nf_real x, nf_real y, nf_real th)
{
    nf_real *q = (nf_real *)malloc(3 * sizeof *q);
    nf_eval_out out;
    int code;
    if (q == NULL) {
        abort();
    }
    q[0] = x;
    q[1] = y;
    q[2] = th;
    code = fz_check_eval(p, q, pcheck, &out);
    free(q);
    ++n_eval;
    return code;
}

static void one_step(const nf_params *p, int pcheck, const nf_controller_config *c,
    nf_controller_state *s, nf_real x, nf_real y, nf_real th, nf_real t)
{
    nf_real q[3];
    nf_controller_out out;
    q[0] = x;
    q[1] = y;
    q[2] = th;
    fz_check_step(s, p, c, q, t, pcheck, &out);
    ++n_step;
}

/* Evaluations and a fresh-state controller step at q. */
static void both(const nf_params *p, int pcheck, nf_real x, nf_real y, nf_real th)
{
    nf_controller_config c = NF_API(controller_default_config)();
    nf_controller_state s;
    NF_API(controller_init)(&s);
    check_pose(p, pcheck, x, y, th);
    one_step(p, pcheck, &c, &s, x, y, th, FZ_R(0.0));
}

static void boundaries(const nf_params *p, int pcheck, int angles)
{
    int i, k, u;
    for (i = -1; i < NF_N_OBSTACLES; ++i) {
        const nf_real *c = i < 0 ? p->workspace : p->obstacle[i];
        for (k = 0; k < angles; ++k) {
            const nf_real phi = FZ_R(6.283185307179586 * k / angles);
            const nf_real x = c[0] + c[2] * FZ_COS(phi), y = c[1] + c[2] * FZ_SIN(phi);
            for (u = -3; u <= 3; ++u) {
                check_pose(p, pcheck, fz_nudge(x, u), fz_nudge(y, -u), p->goal[2]);
            }
        }
        for (u = -3; u <= 3; ++u) { /* axis points */
            both(p, pcheck, fz_nudge(c[0] + c[2], u), c[1], FZ_R(0.0));
            both(p, pcheck, c[0], fz_nudge(c[1] - c[2], u), FZ_R(0.5));
        }
    }
}

static void special_points(const nf_params *p, int pcheck)
{
    const nf_real sx[4] = { FZ_R(FZ_SADDLE), FZ_R(-FZ_SADDLE), FZ_R(0.0), FZ_R(0.0) };
    const nf_real sy[4] = { FZ_R(0.0), FZ_R(0.0), FZ_R(FZ_SADDLE), FZ_R(-FZ_SADDLE) };
    int k, u, j;
    for (u = -4; u <= 4; ++u) {
        both(p, pcheck, fz_nudge(p->goal[0], u), p->goal[1], p->goal[2]);
        both(p, pcheck, p->goal[0], fz_nudge(p->goal[1], u), p->goal[2]);
        both(p, pcheck, p->goal[0], p->goal[1], fz_nudge(p->goal[2], u));
        for (k = 0; k < 4; ++k) {
            both(p, pcheck, fz_nudge(sx[k], u), fz_nudge(sy[k], -u), p->goal[2]);
        }
    }
    for (j = 0; j < FZ_N_SPECIAL; ++j) { /* tiny offsets from the goal */
        const nf_real d = fz_special((unsigned)j);
        if (fz_finite(d) && FZ_FABS(d) < FZ_R(1e-3)) {
            both(p, pcheck, p->goal[0] + d, p->goal[1], p->goal[2]);
            both(p, pcheck, p->goal[0], p->goal[1] - d, p->goal[2] + d);
        }
    }
}

static void grid(const nf_params *p, int pcheck, int n)
{
    const nf_real th[4] = { FZ_R(0.0), FZ_R(1.5), FZ_R(-3.0), FZ_R(40.0) };
    int i, j, k;
    for (i = 0; i <= n; ++i) {
        for (j = 0; j <= n; ++j) {
            const nf_real x = p->workspace[0] + p->workspace[2] * FZ_R(2.2 * i / n - 1.1);
            const nf_real y = p->workspace[1] + p->workspace[2] * FZ_R(2.2 * j / n - 1.1);
            for (k = 0; k < 4; ++k) {
                check_pose(p, pcheck, x, y, th[k]);
            }
            both(p, pcheck, x, y, th[(i + j) % 4]);
        }
    }
}

static void special_inputs(void)
{
    nf_params p = nf_params_default;
    nf_real *f[FZ_N_FIELDS];
    const int n = fz_fields(&p, f);
    int i, j;
    for (j = 0; j < FZ_N_SPECIAL; ++j) { /* pose coordinates */
        const nf_real v = fz_special((unsigned)j);
        both(&p, NF_OK, v, FZ_R(2.0), FZ_R(0.0));
        both(&p, NF_OK, FZ_R(2.0), v, FZ_R(0.0));
        both(&p, NF_OK, FZ_R(2.0), FZ_R(2.0), v);
    }
    for (i = 0; i < n; ++i) { /* every parameter */
        for (j = 0; j < FZ_N_SPECIAL; ++j) {
            int pcheck;
            const nf_real keep = *f[i];
            *f[i] = fz_special((unsigned)j);
            pcheck = nf_params_check(&p);
            both(&p, pcheck, FZ_R(2.0), FZ_R(2.0), FZ_R(0.0));
            both(&p, pcheck, p.goal[0], p.goal[1], p.goal[2]);
            both(&p, pcheck, FZ_R(1.33), FZ_R(0.0), FZ_R(0.0));
            *f[i] = keep;
        }
    }
}

static void rescaled(void)
{
    int e;
    for (e = -60; e <= 60; e += 6) {
        nf_params p = nf_params_default;
        int pcheck;
        fz_rescale(&p, FZ_LDEXP(FZ_R(1.0), e));
        pcheck = nf_params_check(&p);
        boundaries(&p, pcheck, 16);
        special_points(&p, pcheck);
        grid(&p, pcheck, 6);
    }
}

static void controller_cases(void)
{
    const nf_params p = nf_params_default;
    const int algorithms[4] = { NF_ALG_NEW, NF_ALG_REFERENCE, 7, -1 };
    int a, d, s, j, k;
    for (a = 0; a < 4; ++a) {
        for (d = 0; d < 2; ++d) {
            for (s = 0; s < 3; ++s) {
                for (j = 0; j < FZ_N_SPECIAL; ++j) {
                    nf_controller_config c = NF_API(controller_default_config)();
                    nf_controller_state st;
                    c.algorithm = algorithms[a];
                    c.saddle_detection = d;
                    c.wheel_scaling = s;
                    c.eps_s = fz_special((unsigned)j);
                    NF_API(controller_init)(&st);
                    one_step(&p, NF_OK, &c, &st, FZ_R(-FZ_SADDLE), FZ_R(0.0), FZ_R(0.0),
                        FZ_R(0.0));
                    one_step(&p, NF_OK, &c, &st, FZ_R(2.0), FZ_R(2.0), FZ_R(0.0),
                        fz_special((unsigned)j));
                }
            }
        }
    }
    for (j = 0; j < FZ_N_SPECIAL; ++j) { /* an escape in progress with special times */
        for (k = 0; k < FZ_N_SPECIAL; k += 3) {
            nf_controller_config c = NF_API(controller_default_config)();
            nf_controller_state st;
            NF_API(controller_init)(&st);
            c.eps_s = FZ_R(0.05);
            st.escaping = 1;
            st.t_start = fz_special((unsigned)j);
            st.t_end = fz_special((unsigned)k);
            st.a1 = fz_special((unsigned)(j + k));
            st.b1 = fz_special((unsigned)(j + 2 * k));
            one_step(&p, NF_OK, &c, &st, FZ_R(-FZ_SADDLE), FZ_R(0.01), FZ_R(0.0), FZ_R(1.0));
            one_step(&p, NF_OK, &c, &st, FZ_R(2.0), FZ_R(2.0), FZ_R(0.0), FZ_R(2.0));
            one_step(&p, NF_OK, &c, &st, FZ_R(2.0), FZ_R(2.0), FZ_R(0.0), fz_special((unsigned)k));
        }
    }
}

/* 100 Hz closed loop (Euler plant) with every step checked. */
static void closed_loop(nf_real x, nf_real y, nf_real th, int detection, int algorithm)
{
    const nf_params p = nf_params_default;
    nf_controller_config c = NF_API(controller_default_config)();
    nf_controller_state st;
    nf_controller_out out;
    nf_real q[3];
    int k;
    c.saddle_detection = detection;
    c.algorithm = algorithm;
    NF_API(controller_init)(&st);
    q[0] = x;
    q[1] = y;
    q[2] = th;
    for (k = 0; k <= 3000; ++k) {
        fz_check_step(&st, &p, &c, q, FZ_R(0.01) * FZ_R(k), NF_OK, &out);
        ++n_step;
        fz_plant(q, &out, FZ_R(0.01));
    }
}

static void helpers(void)
{
    uint64_t s = 12345;
    uint8_t buf[96];
    int n, k;
    for (n = 0; n < 20000; ++n) {
        fz_in in;
        for (k = 0; k < (int)sizeof buf; ++k) {
            s = s * 6364136223846793005ULL + 1442695040888963407ULL;
            buf[k] = (uint8_t)(s >> 56);
        }
        in.p = buf;
        in.n = sizeof buf;
        if (n % 2) {
            fz_check_sym3_eig(&in);
        } else {
            fz_check_wheel_speeds(&in);
        }
    }
}

int main(void)
{
    const nf_params p = nf_params_default;
    if (nf_params_check(&p) != NF_OK) {
        fprintf(stderr, "default parameters fail params_check\n");
        return 1;
    }
    grid(&p, NF_OK, 60);
    boundaries(&p, NF_OK, 720);
    special_points(&p, NF_OK);
    special_inputs();
    rescaled();
    controller_cases();
    closed_loop(FZ_R(-2.0), FZ_R(-0.48), FZ_R(1.5), 1, NF_ALG_NEW); /* Sec. 6.2 */
    closed_loop(FZ_R(-2.0), FZ_R(-0.48), FZ_R(1.5), 1, NF_ALG_REFERENCE);
    closed_loop(FZ_R(-FZ_SADDLE), FZ_R(0.0), FZ_R(0.0), 1, NF_ALG_NEW);
    closed_loop(FZ_R(0.0), FZ_R(FZ_SADDLE), FZ_R(0.3), 0, NF_ALG_NEW);
    helpers();
    printf("edge cases (%s): %ld evaluations, %ld controller steps, 20000 helper calls: ok\n",
        NF_IS_FLOAT ? "float" : "double", n_eval, n_step);
    return 0;
}
