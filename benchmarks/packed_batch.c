/* eval_packed at n poses (benchmarks/mixed.py), as nfgen/analysis/c/critical_batch.c
 * does with eval: prm packed once per call by pack.
 * Compiled with one world's double source and -DNF_WORLD_HEADER='"nf_<world>.h"'. */
#define NF_USE_GENERIC_NAMES
#include NF_WORLD_HEADER

int NF_API(packed_batch)(const nf_params *prm, int n, const double *poses, double *out,
                         int *codes);

int NF_API(packed_batch)(const nf_params *prm, int n, const double *poses, double *out,
                         int *codes)
{
    NF_API(packed) pk;
    nf_eval_out o;
    int k;
    NF_API(pack)(prm, &pk);
    for (k = 0; k < n; ++k) {
        codes[k] = NF_API(eval_packed)(&pk, poses + 3 * k, &o);
        out[4 * k] = o.grad_norm;
        out[4 * k + 1] = o.hess[0];
        out[4 * k + 2] = o.hess[1];
        out[4 * k + 3] = o.hess[4];
    }
    return 0;
}
