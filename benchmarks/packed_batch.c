/* eval_packed at n poses (benchmarks/mixed.py), as nfgen/analysis/c/critical_batch.c
 * does with eval: prm packed once per call by pack. The poses come as doubles and are
 * rounded to the build's precision (nf_real) one pose at a time, as a controller would.
 * Compiled with one world's source (double or float) and -DNF_WORLD_HEADER='"nf_<world>.h"'. */
#define NF_USE_GENERIC_NAMES
#include NF_WORLD_HEADER

int NF_API(packed_batch)(const nf_params *prm, int n, const double *poses, double *out,
                         int *codes);

int NF_API(packed_batch)(const nf_params *prm, int n, const double *poses, double *out,
                         int *codes)
{
    NF_API(packed) pk;
    nf_eval_out o;
    nf_real q[3];
    int k;
    NF_API(pack)(prm, &pk);
    for (k = 0; k < n; ++k) {
        q[0] = (nf_real)poses[3 * k];
        q[1] = (nf_real)poses[3 * k + 1];
        q[2] = (nf_real)poses[3 * k + 2];
        codes[k] = NF_API(eval_packed)(&pk, q, &o);
        out[4 * k] = (double)o.grad_norm;
        out[4 * k + 1] = (double)o.hess[0];
        out[4 * k + 2] = (double)o.hess[1];
        out[4 * k + 3] = (double)o.hess[4];
    }
    return 0;
}
