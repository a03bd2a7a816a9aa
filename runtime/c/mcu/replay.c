/* replay.c - feed a recorded trajectory (nf_replay.h) through the controller, print it all.
 *
 * Built for the Cortex-M4F (qemu-system-arm -M mps2-an386, output by semihosting) and for
 * the host from the same source, so the two outputs can be compared line by line. Per
 * pose one line: index, controller error code, saddle flag, then V, grad V (3), v, omega,
 * omega_r, omega_l as the hexadecimal bit patterns of the build's nf_real (exact).
 * The double build runs with its parameters rounded to float, each rotation then scaled
 * back to a unit vector: the reference at the float build's inputs. On the target, each
 * controller step is bracketed by calls of nf_mark_begin() and nf_mark_end() (an
 * instruction trace counts what lies between, see runtime/mcu.py), and the stack it used
 * is measured by painting: a last line "stack <bytes>".
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "nf_controller.h"
#include "nf_replay.h"

#if defined(__arm__) && !defined(__linux__)
#define NF_BARE_METAL 1
#else
#define NF_BARE_METAL 0
#endif

/* Markers for the instruction trace: not inlined, so their entry addresses appear. */
__attribute__((noinline)) void nf_mark_begin(void);
__attribute__((noinline)) void nf_mark_end(void);
__attribute__((noinline)) void nf_mark_begin(void)
{
    __asm__ volatile("" ::: "memory");
}
__attribute__((noinline)) void nf_mark_end(void)
{
    __asm__ volatile("" ::: "memory");
}

static void print_real(nf_real x)
{
#if NF_IS_FLOAT
    unsigned long bits;
    unsigned int b;
    memcpy(&b, &x, sizeof b);
    bits = b;
    printf(" %08lx", bits);
#else
    unsigned long long bits;
    memcpy(&bits, &x, sizeof bits);
    printf(" %016llx", bits);
#endif
}

#if NF_BARE_METAL
#define NF_PAINT_WORDS 1024u /* 4 KiB below the caller's frame */
#define NF_PAINT 0x5AA5C33Cu

static unsigned long stack_max;

/* Paint the 4 KiB below sp (minus a margin for this function's own frame). */
__attribute__((noinline)) static void paint_stack(unsigned int sp)
{
    volatile unsigned int *p = (volatile unsigned int *)(sp - 4u * NF_PAINT_WORDS);
    unsigned int i;
    for (i = 0; i < NF_PAINT_WORDS - 32u; ++i) {
        p[i] = NF_PAINT;
    }
}

/* Deepest painted word overwritten since paint_stack(sp). */
static unsigned long stack_used(unsigned int sp)
{
    const volatile unsigned int *p = (const volatile unsigned int *)(sp - 4u * NF_PAINT_WORDS);
    unsigned int i = 0;
    while (i < NF_PAINT_WORDS - 32u && p[i] == NF_PAINT) {
        ++i;
    }
    return (unsigned long)(4u * (NF_PAINT_WORDS - i));
}
#endif

#if !NF_IS_FLOAT && defined(NF_SHAPE_FIELDS)
/* (c, s) of every rotated shape (NF_SHAPE_FIELDS kind 0: cx, cy, c, s, a, b per row; kind
 * 2, the box workspace: c, s, a, b) back on the unit circle: rounded to float it is off by
 * up to ~1e-7, which the double build's params_check (1e-12) refuses as a wrong rotation. */
#define NF_REPLAY_UNIT(field, rows, width, kind)                                        \
    if ((kind) != 1) {                                                                  \
        nf_real *q = (nf_real *)(void *)&params.field;                                 \
        int r;                                                                          \
        for (r = 0; r < (rows); ++r) {                                                  \
            nf_real *cs = q + r * (width) + ((kind) == 2 ? 0 : 2);                      \
            const nf_real n = sqrt(cs[0] * cs[0] + cs[1] * cs[1]);                      \
            cs[0] /= n;                                                                 \
            cs[1] /= n;                                                                 \
        }                                                                               \
    }
#endif

int main(void)
{
    nf_params params = nf_params_default;
    nf_controller_config config = nf_controller_default_config();
    nf_controller_state state;
    long k;
    printf("replay %s %s %ld\n", NF_IS_FLOAT ? "float" : "double", NF_BARE_METAL ? "mcu" : "host",
        nf_replay_count);
    if (nf_params_check(&params) != NF_OK) { /* the set as generated (certified) */
        printf("params_check %d\n", nf_params_check(&params));
        return 2;
    }
#if !NF_IS_FLOAT
    {
        /* The double build is the reference at the float build's inputs: its parameters
         * rounded to float as well (the poses are floats already), as in docs/numerics.md.
         * nf_params holds nf_real members only. */
        nf_real *v = (nf_real *)(void *)&params;
        size_t i;
        for (i = 0; i < sizeof params / sizeof *v; ++i) {
            v[i] = (nf_real)(float)v[i];
        }
#ifdef NF_SHAPE_FIELDS
        NF_SHAPE_FIELDS(NF_REPLAY_UNIT)
#endif
    }
#endif
    nf_controller_init(&state);
    nf_mark_begin(); /* calibration: an empty bracket, the overhead of the markers */
    nf_mark_end();
    for (k = 0; k < nf_replay_count; ++k) {
        nf_controller_out out;
        nf_eval_out ev;
        nf_real pose[3];
        nf_real t;
        int code, i;
#if NF_BARE_METAL
        unsigned int sp;
#endif
        for (i = 0; i < 3; ++i) {
            pose[i] = (nf_real)nf_replay_poses[k][i];
        }
        t = (nf_real)nf_replay_poses[k][3];
#if NF_BARE_METAL
        __asm__ volatile("mov %0, sp" : "=r"(sp));
        paint_stack(sp);
#endif
        nf_mark_begin();
        code = nf_controller_step(&state, &params, &config, pose, t, &out);
        nf_mark_end();
#if NF_BARE_METAL
        {
            const unsigned long used = stack_used(sp);
            stack_max = used > stack_max ? used : stack_max;
        }
#endif
        (void)nf_eval(&params, pose, &ev);
        printf("%ld %d %d", k, code, out.saddle_active);
        print_real(ev.V);
        print_real(ev.grad[0]);
        print_real(ev.grad[1]);
        print_real(ev.grad[2]);
        print_real(out.v);
        print_real(out.omega);
        print_real(out.omega_r);
        print_real(out.omega_l);
        printf("\n");
    }
#if NF_BARE_METAL
    printf("stack %lu\n", stack_max);
#endif
    printf("end\n");
    return 0;
}
