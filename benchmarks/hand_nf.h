/* hand_nf.h - see hand_nf.c. Outputs: V, grad (3), hess (9, row-major), u_new (2). */
#ifndef HAND_NF_H
#define HAND_NF_H

#define HAND_NF_OUT 15
#define HAND_NF_MAX 4096

typedef struct hand_nf_params {
    int n;
    double goal[3], workspace[3];
    double obstacle[HAND_NF_MAX][3]; /* x, y, radius + margin */
    double kappa, k_w, a, b_bar, eps_g, eps_e, eps_f;
} hand_nf_params;

int hand_nf_eval(const hand_nf_params *p, const double q[3], double out[HAND_NF_OUT]);

#endif
