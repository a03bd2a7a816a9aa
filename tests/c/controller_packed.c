/* controller_packed.c - controller_step and controller_step_packed at the same poses
 * (tests/test_controller_packed.py): the simulator steps through the packed entry, the
 * robot through the plain one; both must decide alike and agree to rounding. */
#include <math.h>

#include "nf_controller.h"

static double nf_rel(double a, double b)
{
    const double m = fabs(b) > 1e-9 ? fabs(b) : 1e-9;
    return fabs(a - b) / m;
}

/* The largest relative difference of the wheel speeds, V and ||grad V|| over n poses
 * (x, y, theta) with saddle detection off (no state between steps), or -1.0 if a return
 * code differs at some pose; *ok counts the poses where both returned NF_OK. */
double nf_check_packed(const nf_params *params, const double *poses, int n, int *ok)
{
    static nf_packed packed; /* large for many obstacles: not on the stack */
    nf_controller_config config = nf_controller_default_config();
    nf_controller_state s1, s2;
    double worst = 0.0;
    int i;
    config.saddle_detection = 0;
    NF_API(pack)(params, &packed);
    *ok = 0;
    for (i = 0; i < n; ++i) {
        nf_controller_out o1, o2;
        nf_real q[3];
        int c1, c2;
        q[0] = (nf_real)poses[3 * i];
        q[1] = (nf_real)poses[3 * i + 1];
        q[2] = (nf_real)poses[3 * i + 2];
        nf_controller_init(&s1);
        nf_controller_init(&s2);
        c1 = nf_controller_step(&s1, params, &config, q, (nf_real)0.0, &o1);
        c2 = nf_controller_step_packed(&s2, &packed, &config, q, (nf_real)0.0, &o2);
        if (c1 != c2) {
            return -1.0;
        }
        if (c1 == NF_OK) {
            const double d[4] = {nf_rel((double)o2.omega_r, (double)o1.omega_r),
                nf_rel((double)o2.omega_l, (double)o1.omega_l), nf_rel((double)o2.V, (double)o1.V),
                nf_rel((double)o2.grad_norm, (double)o1.grad_norm)};
            int k;
            for (k = 0; k < 4; ++k) {
                worst = d[k] > worst ? d[k] : worst;
            }
            ++*ok;
        }
    }
    return worst;
}
