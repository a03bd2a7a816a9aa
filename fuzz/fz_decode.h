/* fz_decode.h - part of nf_fuzz.h: bytes to a parameter set and poses: the byte reader, special values, parameters, poses.
 * Included by nf_fuzz.h only (it needs that file's macros and types). */
#ifndef FZ_DECODE_H
#define FZ_DECODE_H

/* ---- byte reader -------------------------------------------------------------------- */

typedef struct fz_in {
    const uint8_t *p;
    size_t n;
} fz_in;

static inline uint8_t fz_u8(fz_in *in)
{
    uint8_t b;
    if (in->n == 0) {
        return 0;
    }
    b = *in->p;
    in->p++;
    in->n--;
    return b;
}

static inline uint32_t fz_u16(fz_in *in)
{
    const uint32_t lo = fz_u8(in);
    return lo | ((uint32_t)fz_u8(in) << 8);
}

static inline uint32_t fz_u32(fz_in *in)
{
    const uint32_t lo = fz_u16(in);
    return lo | (fz_u16(in) << 16);
}

static inline uint64_t fz_u64(fz_in *in)
{
    const uint64_t lo = fz_u32(in);
    return lo | ((uint64_t)fz_u32(in) << 32);
}

static inline nf_real fz_from_bits(fz_in *in)
{
    nf_real r;
#if NF_IS_FLOAT
    const fz_bits b = fz_u32(in);
#else
    const fz_bits b = fz_u64(in);
#endif
    memcpy(&r, &b, sizeof r);
    return r;
}

/* ---- values ------------------------------------------------------------------------- */

#define FZ_N_SPECIAL 32

static inline nf_real fz_special(unsigned k)
{
    const nf_real sub_min = FZ_LDEXP(FZ_R(1.0), -(FZ_MANT_BITS + (NF_IS_FLOAT ? 125 : 1021)));
    switch (k % FZ_N_SPECIAL) {
    case 0: return FZ_R(NAN);
    case 1: return -FZ_R(NAN);
    case 2: return FZ_R(INFINITY);
    case 3: return -FZ_R(INFINITY);
    case 4: return FZ_R(0.0);
    case 5: return -FZ_R(0.0);
    case 6: return sub_min;                        /* smallest subnormal */
    case 7: return -sub_min;
    case 8: return FZ_TINY - sub_min;              /* largest subnormal */
    case 9: return FZ_TINY;
    case 10: return -FZ_TINY;
    case 11: return FZ_HUGE;
    case 12: return -FZ_HUGE;
    case 13: return FZ_R(1.0);
    case 14: return FZ_R(-1.0);
    case 15: return FZ_EPS;
    case 16: return FZ_R(0.5);
    case 17: return FZ_R(2.0);
    case 18: return FZ_R(3.141592653589793);
    case 19: return FZ_R(6.283185307179586);
    case 20: return FZ_R(1e-12);
    case 21: return FZ_R(1e12);
    case 22: return FZ_R(NF_IS_FLOAT ? 1e-30 : 1e-300);
    case 23: return FZ_R(NF_IS_FLOAT ? 1e30 : 1e300);
    case 24: return FZ_R(NF_IS_FLOAT ? 1.8e19 : 1.3e154); /* about sqrt(HUGE) */
    case 25: return FZ_R(NF_IS_FLOAT ? 1.1e-19 : 1.5e-154); /* about sqrt(TINY) */
    case 26: return FZ_R(1000.0);
    case 27: return FZ_R(10000.0);
    case 28: return FZ_R(1e-6);
    case 29: return FZ_R(0.33);
    case 30: return FZ_R(5.0);
    default: return FZ_R(FZ_SADDLE);
    }
}

/* x moved by k ulps (k may be negative). */
static inline nf_real fz_nudge(nf_real x, int k)
{
    const nf_real dir = k > 0 ? FZ_R(INFINITY) : -FZ_R(INFINITY);
    int i;
    for (i = 0; i < (k > 0 ? k : -k); ++i) {
        x = FZ_NEXT(x, dir);
    }
    return x;
}

static inline nf_real fz_signed_small(fz_in *in)
{
    return FZ_R((int)(fz_u8(in)) - 128);
}

/* A value near `hint`, or a special, or arbitrary bits; a selector byte decides. */
static inline nf_real fz_real(fz_in *in, nf_real hint)
{
    const uint8_t sel = fz_u8(in);
    switch (sel % 16) {
    case 1:
        return fz_special(fz_u8(in));
    case 2:
        return fz_from_bits(in);
    case 3:
        return fz_nudge(hint, (int)(fz_u8(in) % 65) - 32);
    case 4: {
        const int e = (int)(fz_u8(in) % 24);
        const nf_real d = FZ_R((double)((int)fz_u16(in) - 32768) / 32768.0);
        return hint * (FZ_R(1.0) + FZ_LDEXP(d, -e));
    }
    case 5:
        return FZ_LDEXP(hint, (int)(fz_u8(in)) - 128);
    case 6:
        return -hint;
    case 7:
        return FZ_R((double)fz_u32(in) / 4294967295.0 * 20.0 - 10.0);
    case 8:
        return hint + fz_signed_small(in) * fz_special(6);
    case 9:
        return hint + fz_signed_small(in) * FZ_R(1e-3);
    default:
        return hint;
    }
}

static inline int fz_finite(nf_real x)
{
    return isfinite(x) != 0;
}

/* ---- parameters --------------------------------------------------------------------- */

#ifdef NF_SHAPE_REALS
#define FZ_N_SHAPE NF_SHAPE_REALS
#else
#define FZ_N_SHAPE 0
#endif
/* Every real of the params: goal, workspace, circles, gains, then the shape arrays of a
 * shaped world (issue #11, NF_SHAPE_FIELDS of the generated header). */
#define FZ_N_FIELDS (3 + 3 + 3 * NF_N_OBSTACLES + 7 + 8 + 1 + FZ_N_SHAPE)

/* Pointers to every field of p, in declaration order; returns the count. */
static inline int fz_fields(nf_params *p, nf_real *f[FZ_N_FIELDS])
{
    int n = 0, i, k;
    for (k = 0; k < 3; ++k) f[n++] = &p->goal[k];
    for (k = 0; k < 3; ++k) f[n++] = &p->workspace[k];
    for (i = 0; i < NF_N_OBSTACLES; ++i) {
        for (k = 0; k < 3; ++k) f[n++] = &p->obstacle[i][k];
    }
    f[n++] = &p->kappa;
    f[n++] = &p->k_w;
    f[n++] = &p->a;
    f[n++] = &p->b_bar;
    f[n++] = &p->eps_g;
    f[n++] = &p->eps_e;
    f[n++] = &p->eps_f;
    f[n++] = &p->eps_s;
    f[n++] = &p->a1;
    f[n++] = &p->a2;
    f[n++] = &p->w;
    f[n++] = &p->b1;
    f[n++] = &p->wheel_radius;
    f[n++] = &p->track;
    f[n++] = &p->wheel_speed_max;
    f[n++] = &p->log_beta_scale;
#ifdef NF_SHAPE_FIELDS
#define FZ_SHAPE_PTRS(field, rows, width, kind) \
    for (k = 0; k < (rows) * (width); ++k) f[n++] = (nf_real *)p->field + k;
    NF_SHAPE_FIELDS(FZ_SHAPE_PTRS)
#undef FZ_SHAPE_PTRS
#endif
    (void)i;
    return n;
}

/* Multiply every length of the world (goal x, y, workspace, obstacles, robot) by s. */
static inline void fz_rescale(nf_params *p, nf_real s)
{
    int i, k;
    p->goal[0] *= s;
    p->goal[1] *= s;
    for (k = 0; k < 3; ++k) p->workspace[k] *= s;
    for (i = 0; i < NF_N_OBSTACLES; ++i) {
        for (k = 0; k < 3; ++k) p->obstacle[i][k] *= s;
    }
#ifdef NF_SHAPE_FIELDS
    /* Shapes: centres and half-axes are lengths (a rotation is not); a polynomial's row
     * (kind 1: its centre, then its coefficients c'_ij of d_x^i d_y^j about it) would
     * scale its centre by s and c'_ij by s^-(i + j) up to a constant: left as is, so a
     * rescaled shaped world is a different (usually invalid) world, also a test. */
#define FZ_SHAPE_SCALE(field, rows, width, kind) \
    for (i = 0; i < (rows); ++i) { \
        nf_real *r_ = (nf_real *)p->field + i * (width); \
        if ((kind) == 0) { r_[0] *= s; r_[1] *= s; r_[4] *= s; r_[5] *= s; } \
        if ((kind) == 2) { r_[2] *= s; r_[3] *= s; } \
    }
    NF_SHAPE_FIELDS(FZ_SHAPE_SCALE)
#undef FZ_SHAPE_SCALE
#endif
}

static inline void fz_params(fz_in *in, nf_params *p)
{
    nf_real *f[FZ_N_FIELDS];
    nf_params hint = nf_params_default;
    nf_real *h[FZ_N_FIELDS];
    const uint8_t mode = fz_u8(in);
    int n, i, k, count;
    *p = nf_params_default;
    n = fz_fields(p, f);
    fz_fields(&hint, h);
    switch (mode % 8) {
    case 0: /* the defaults */
        break;
    case 1:
    case 2:
    case 3: /* a few fields perturbed */
        count = 1 + fz_u8(in) % 4;
        for (i = 0; i < count; ++i) {
            k = fz_u8(in) % n;
            *f[k] = fz_real(in, *h[k]);
        }
        break;
    case 4: /* the whole world rescaled by 2^e, |e| <= 1016, then perturbed */
        k = (int)fz_u8(in) - 128;
        fz_rescale(p, FZ_LDEXP(FZ_R(1.0), k * (1 + fz_u8(in) % 8)));
        count = fz_u8(in) % 3;
        for (i = 0; i < count; ++i) {
            k = fz_u8(in) % n;
            *f[k] = fz_real(in, *f[k]);
        }
        break;
    case 5: /* every field near its default, a few percent */
        for (i = 0; i < n; ++i) {
            *f[i] = *h[i] * (FZ_R(1.0) + FZ_R((double)((int)fz_u8(in) - 128) / 2048.0));
        }
        break;
    case 6: /* every field decoded independently */
        for (i = 0; i < n; ++i) {
            *f[i] = fz_real(in, *h[i]);
        }
        break;
    default: /* raw bytes */
        for (i = 0; i < n; ++i) {
            *f[i] = fz_from_bits(in);
        }
        break;
    }
}

/* ---- poses -------------------------------------------------------------------------- */

static inline nf_real fz_angle(fz_in *in)
{
    return FZ_R((double)fz_u16(in) / 65536.0 * 6.283185307179586);
}

static inline void fz_pose(fz_in *in, const nf_params *p, const nf_real prev[3], nf_real q[3])
{
    const uint8_t mode = fz_u8(in);
    const int i = NF_N_OBSTACLES > 0 ? (int)(fz_u8(in) % NF_N_OBSTACLES) : 0;
    const nf_real *o = p->obstacle[i];
    const nf_real *ws = p->workspace;
    nf_real phi, s;
    q[2] = p->goal[2];
    switch (mode % 16) {
    case 0: /* arbitrary */
        q[0] = fz_real(in, FZ_R(2.0));
        q[1] = fz_real(in, FZ_R(2.0));
        q[2] = fz_real(in, q[2]);
        break;
    case 1: /* on an obstacle boundary, some ulps off */
        phi = fz_angle(in);
        q[0] = fz_nudge(o[0] + o[2] * FZ_COS(phi), (int)(fz_u8(in) % 9) - 4);
        q[1] = fz_nudge(o[1] + o[2] * FZ_SIN(phi), (int)(fz_u8(in) % 9) - 4);
        break;
    case 2: /* on an obstacle's axis point (exact where representable) */
        s = (fz_u8(in) & 1) ? o[2] : -o[2];
        if (fz_u8(in) & 1) {
            q[0] = o[0] + s;
            q[1] = o[1];
        } else {
            q[0] = o[0];
            q[1] = o[1] + s;
        }
        q[0] = fz_nudge(q[0], (int)(fz_u8(in) % 5) - 2);
        break;
    case 3: /* on the workspace boundary */
        phi = fz_angle(in);
        q[0] = fz_nudge(ws[0] + ws[2] * FZ_COS(phi), (int)(fz_u8(in) % 9) - 4);
        q[1] = fz_nudge(ws[1] + ws[2] * FZ_SIN(phi), (int)(fz_u8(in) % 9) - 4);
        break;
    case 4: /* workspace axis point */
        s = (fz_u8(in) & 1) ? ws[2] : -ws[2];
        q[0] = fz_nudge(ws[0] + s, (int)(fz_u8(in) % 5) - 2);
        q[1] = ws[1];
        break;
    case 5: /* exactly at the goal */
        q[0] = p->goal[0];
        q[1] = p->goal[1];
        break;
    case 6: /* at the goal plus tiny offsets (subnormal, squares underflowing, ...) */
        s = fz_signed_small(in);
        q[0] = p->goal[0] + s * fz_special(fz_u8(in) % 2 ? 6 : 25);
        s = fz_signed_small(in);
        q[1] = p->goal[1] + s * fz_special(fz_u8(in) % 2 ? 22 : 20);
        s = fz_signed_small(in);
        q[2] = p->goal[2] + s * fz_special(fz_u8(in) % 2 ? 6 : 28);
        break;
    case 7: /* at a saddle of the paper world, some ulps off */
        s = fz_nudge(FZ_R(FZ_SADDLE), (int)(fz_u8(in) % 9) - 4);
        s = (fz_u8(in) & 1) ? s : -s;
        if (fz_u8(in) & 1) {
            q[0] = s;
            q[1] = fz_nudge(FZ_R(0.0), (int)(fz_u8(in) % 5) - 2);
        } else {
            q[0] = fz_nudge(FZ_R(0.0), (int)(fz_u8(in) % 5) - 2);
            q[1] = s;
        }
        q[2] = fz_real(in, q[2]);
        break;
    case 8: /* uniform in the workspace disc */
        phi = fz_angle(in);
        s = ws[2] * FZ_R((double)fz_u16(in) / 65535.0);
        q[0] = ws[0] + s * FZ_COS(phi);
        q[1] = ws[1] + s * FZ_SIN(phi);
        q[2] = fz_real(in, q[2]);
        break;
    case 9: /* an obstacle's centre */
        q[0] = o[0];
        q[1] = o[1];
        break;
    case 10: /* just outside an obstacle, at a relative distance 2^-k */
        phi = fz_angle(in);
        s = o[2] * (FZ_R(1.0) + FZ_LDEXP(FZ_R(1.0), -(int)(fz_u8(in) % (FZ_MANT_BITS + 2))));
        q[0] = o[0] + s * FZ_COS(phi);
        q[1] = o[1] + s * FZ_SIN(phi);
        break;
    case 11: /* midway between two obstacles */
        q[0] = FZ_R(0.5) * (o[0] + p->obstacle[(i + 1) % NF_N_OBSTACLES][0]);
        q[1] = FZ_R(0.5) * (o[1] + p->obstacle[(i + 1) % NF_N_OBSTACLES][1]);
        break;
    case 12: /* a valid position with a large heading */
        q[0] = FZ_R(2.0);
        q[1] = FZ_R(2.0);
        s = fz_special(fz_u8(in) % 2 ? 21 : 23);
        q[2] = (fz_u8(in) & 1) ? s : -s;
        break;
    case 13: /* raw bits */
        q[0] = fz_from_bits(in);
        q[1] = fz_from_bits(in);
        q[2] = fz_from_bits(in);
        break;
    default: /* near the previous pose */
        q[0] = prev[0] + fz_signed_small(in) * FZ_R(1e-3);
        q[1] = prev[1] + fz_signed_small(in) * FZ_R(1e-3);
        q[2] = prev[2] + fz_signed_small(in) * FZ_R(1e-2);
        break;
    }
    if ((fz_u8(in) & 7) == 7) { /* one coordinate replaced by a special */
        const int k = fz_u8(in) % 3;
        q[k] = fz_special(fz_u8(in));
    }
}

#endif /* FZ_DECODE_H */
