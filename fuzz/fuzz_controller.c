/* fuzz_controller.c - libFuzzer target: controller_step of runtime/c/nf_controller.c over
 * the generated evaluation (both precisions, chosen by NF_WORLD_HEADER).
 *
 * One input = parameters, a configuration, an initial state (fresh, an escape in progress
 * with decoded times and amplitudes, or raw bytes), then up to 64 steps: each either a
 * newly decoded pose or the previous pose moved by the command just given (a short
 * closed loop, so that escapes start, run and end), at decoded times. Every step is
 * checked against the invariants of nf_fuzz.h. An input starting with 0xE7 instead
 * calls sym3_eig or wheel_speeds directly on decoded arguments. */
#include "nf_fuzz.h"
#if NF_IS_FLOAT && defined(NF_FUZZ_DIFF) && defined(NF_SHAPE_FIELDS)
#include "fz_double.h" /* the strict claims' float domain in a shaped world */
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_in in;
    nf_params *p = (nf_params *)malloc(sizeof *p);
    nf_controller_config *config = (nf_controller_config *)malloc(sizeof *config);
    nf_controller_state *state = (nf_controller_state *)malloc(sizeof *state);
    nf_controller_out *out = (nf_controller_out *)malloc(sizeof *out);
    nf_real *q = (nf_real *)malloc(3 * sizeof *q);
    nf_real prev[3], t = FZ_R(0.0);
    int pcheck, k, n;
    if (p == NULL || config == NULL || state == NULL || out == NULL || q == NULL) {
        abort();
    }
    in.p = data;
    in.n = size;
    if (size > 0 && data[0] == 0xE7) { /* the helpers directly */
        fz_u8(&in);
        if (fz_u8(&in) & 1) {
            fz_check_sym3_eig(&in);
        } else {
            fz_check_wheel_speeds(&in);
        }
        size = 0; /* nothing left for the steps */
        in.n = 0;
    }
    fz_params(&in, p);
    pcheck = nf_params_check(p);
    fz_config(&in, config);
    fz_state(&in, p, state);
    prev[0] = p->goal[0];
    prev[1] = p->goal[1];
    prev[2] = p->goal[2];
    n = 1 + fz_u8(&in) % 64;
    for (k = 0; k < n; ++k) {
        const uint8_t how = fz_u8(&in);
        if (k == 0 || (how & 3) == 3) {
            fz_pose(&in, p, prev, q);
        } else {
            memcpy(q, prev, sizeof prev);
            fz_plant(q, out, FZ_R(0.01));
        }
        t = k == 0 ? fz_time(&in, t - FZ_R(0.01)) : fz_time(&in, t);
        fz_check_step(state, p, config, q, t, pcheck, out);
        memcpy(prev, q, sizeof prev);
        if ((how & 0x3c) == 0x3c) { /* occasionally: the state reset, as after a restart */
            NF_API(controller_init)(state);
        }
    }
    free(q);
    free(out);
    free(state);
    free(config);
    free(p);
    return 0;
}
