/* hand_nf.c - a hand-written navigation-function controller step, the benchmark's yardstick.
 *
 * Written the way one would write it by hand for speed: one pass over the obstacles,
 * each contributing to the logarithmic-derivative sums S = sum grad b_i / b_i and
 * T = sum (H b_i / b_i - grad b_i grad b_i^T / b_i^2), and to the product of the b_i kept
 * as mantissa and exponent (frexp every 32 factors) so that it cannot overflow; no pow,
 * one exp and two logs per call. It is an independent oracle for nfgen's generated code
 * (tests/test_bench.py checks both agree), not part of nfgen: it divides by b_i, so it
 * is exact in the open free space only and loses digits within ~1e-8 of a boundary.
 */
#include <math.h>

#include "hand_nf.h"

int hand_nf_eval(const hand_nf_params *p, const double q[3], double out[HAND_NF_OUT])
{
    const double x = q[0], y = q[1], th = q[2];
    const double dx = x - p->goal[0], dy = y - p->goal[1], dt = th - p->goal[2];
    const double kappa = p->kappa, ik = 1.0 / kappa;
    double sx, sy, txx, txy, tyy, prod, lb;
    int e2 = 0, i, e;
    /* Workspace factor b_0 = r0^2 - |r - p0|^2. */
    {
        const double ux = x - p->workspace[0], uy = y - p->workspace[1];
        const double b = p->workspace[2] * p->workspace[2] - ux * ux - uy * uy;
        const double inv = 1.0 / b;
        if (!(b > 0.0)) return 3;
        sx = -2.0 * ux * inv;
        sy = -2.0 * uy * inv;
        txx = -2.0 * inv - sx * sx;
        txy = -sx * sy;
        tyy = -2.0 * inv - sy * sy;
        prod = b;
    }
    for (i = 0; i < p->n; ++i) {
        const double ux = x - p->obstacle[i][0], uy = y - p->obstacle[i][1];
        const double r = p->obstacle[i][2];
        const double b = ux * ux + uy * uy - r * r;
        const double inv = 1.0 / b;
        const double gx = 2.0 * ux * inv, gy = 2.0 * uy * inv;
        if (!(b > 0.0)) return 3;
        sx += gx;
        sy += gy;
        txx += 2.0 * inv - gx * gx;
        txy -= gx * gy;
        tyy += 2.0 * inv - gy * gy;
        prod *= b;
        if ((i & 31) == 31) {
            prod = frexp(prod, &e);
            e2 += e;
        }
    }
    lb = log(prod) + e2 * 0.6931471805599453; /* log beta */
    {
        /* C and its derivatives, eq. (5). */
        const double r2 = dx * dx + dy * dy, k = p->k_w + r2, ikk = 1.0 / k;
        const double w = p->k_w * ikk, wt = dt * dt * w * ikk; /* k_w th^2 / k^2 */
        const double c = r2 + dt * dt * w;
        const double cx = 2.0 * dx * (1.0 - wt), cy = 2.0 * dy * (1.0 - wt), ct = 2.0 * dt * w;
        const double cxx = 2.0 - 2.0 * wt + 8.0 * wt * dx * dx * ikk;
        const double cyy = 2.0 - 2.0 * wt + 8.0 * wt * dy * dy * ikk;
        const double cxy = 8.0 * wt * dx * dy * ikk;
        const double cxt = -4.0 * dt * dx * w * ikk, cyt = -4.0 * dt * dy * w * ikk;
        const double ctt = 2.0 * w;
        /* s = C^k / (C^k + beta), q = 1 - s, from logs; W = D^(-1/k). */
        const double lc = kappa * log(c > 0.0 ? c : 1e-300);
        const double m = lc > lb ? lc : lb, ex = exp(-fabs(lc - lb));
        const double s = (lc > lb ? 1.0 : ex) / (1.0 + ex), qq = (lc > lb ? ex : 1.0) / (1.0 + ex);
        const double wv = exp(-(m + log1p(ex)) * ik);
        /* grad beta / D = q S, H beta / D = q (T + S S^T). */
        const double gbx = qq * sx, gby = qq * sy;
        const double hbxx = qq * (txx + sx * sx), hbxy = qq * (txy + sx * sy), hbyy = qq * (tyy + sy * sy);
        const double soc = c > 0.0 ? s / c : 0.0, a1 = (kappa + 1.0) * qq * soc, a2 = s - qq * ik;
        const double a3 = c * (kappa + 1.0) * ik * ik, ck = c * ik;
        const double vx = wv * (qq * cx - ck * gbx), vy = wv * (qq * cy - ck * gby), vt = wv * qq * ct;
        double *h = out + 4;
        out[0] = c * wv;
        out[1] = vx;
        out[2] = vy;
        out[3] = vt;
        h[0] = wv * (qq * cxx - ck * hbxx - a1 * cx * cx + 2.0 * a2 * cx * gbx + a3 * gbx * gbx);
        h[1] = wv * (qq * cxy - ck * hbxy - a1 * cx * cy + a2 * (cx * gby + cy * gbx) + a3 * gbx * gby);
        h[2] = wv * (qq * cxt - a1 * cx * ct + a2 * ct * gbx);
        h[4] = wv * (qq * cyy - ck * hbyy - a1 * cy * cy + 2.0 * a2 * cy * gby + a3 * gby * gby);
        h[5] = wv * (qq * cyt - a1 * cy * ct + a2 * ct * gby);
        h[8] = wv * (qq * ctt - a1 * ct * ct);
        h[3] = h[1];
        h[6] = h[2];
        h[7] = h[5];
        {
            /* Controls, eqs. (7)-(10). */
            const double co = cos(th), si = sin(th);
            const double e1 = co * vx + si * vy, g2 = e1 * e1 + vt * vt, g = sqrt(g2);
            const double sg = sqrt(g > 1e-300 ? g : 1e-300);
            const double lv = si * vx - co * vy;
            const double bs = -p->b_bar * lv / (g * sg + p->eps_g) / sg;
            const double gam = (sqrt(dx * dx + dy * dy + dt * dt) + p->eps_e) / (g2 + p->eps_f);
            out[13] = -gam * (p->a * e1 + bs * vt);
            out[14] = -gam * (p->a * vt - bs * e1);
        }
    }
    return 0;
}
