/* nf_fuzz.h - input decoding and invariant checks shared by the fuzz targets, the
 * standalone replay driver and the sanitizer edge-case program (fuzz/edge_cases.c).
 *
 * Compiled against one world and precision, like the robot runtime:
 *   -DNF_WORLD_HEADER='"nf_paper.h"'  or  '"nf_paper_float.h"'
 * Everything here is static: each target is one translation unit plus the generated
 * evaluation and runtime/c/nf_controller.c.
 *
 * Decoding: bytes are consumed front to back (one read per full expression, so that the
 * order does not depend on the compiler); reading past the end gives zeros, so every
 * input (including the empty one) decodes to something. A decoded case is a parameter
 * set (the defaults, perturbed defaults, a rescaled world, arbitrary values or raw
 * bytes), poses chosen from the parameters (on obstacle and workspace boundaries, at the
 * goal, at the paper's saddle points, ulps away from them, arbitrary), and for the
 * controller a configuration, an initial state and a sequence of times.
 *
 * Invariants (violations print the case and abort()):
 *   eval        return code in 0..4; code 1 iff the pose is not finite; code 2 only if
 *               params_check fails; on 0 every output finite and H symmetric; on any
 *               other code every output exactly zero; inputs not modified; a second call
 *               gives the same bytes.
 *   controller  return code in 0..6 and equal to out->error and state->last_error; on 0
 *               every output finite; on any other code wheel speeds, (v, omega) and the
 *               raw values exactly zero and no escape running; the code of a failing
 *               evaluation is passed through; with scaling on and params_check OK no
 *               wheel above wheel_speed_max; inputs not modified.
 *   helpers     (controller inputs starting with 0xE7) sym3_eig on a finite symmetric
 *               matrix with representable eigenvalues: finite ascending eigenvalues,
 *               orthonormal eigenvectors, residual |A v - v w| small relative to max |a_ij|;
 *               wheel_speeds with scaling, a positive finite limit and finite arguments and
 *               wheel speeds: no wheel above the limit.
 * Strictness level 1 (the default) adds claims of the README and the header comments that
 * are not return-code contract: with params_check OK and a finite pose, eval returns 0 or 3
 * (no overflow or 0/0 anywhere in the closed free space), 0 <= V <= 1, V = 1 on a
 * boundary, and V, grad V and the controls are exactly 0 at the goal. The float eval
 * target built with NF_FUZZ_DIFF also compares V with the double build.
 */
#ifndef NF_FUZZ_H
#define NF_FUZZ_H

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "nf_controller.h"

/* Strictness: the environment variable NF_FUZZ_STRICT (read once), else the macro.
 * Level 0 checks the contract only. Level 1 checks the strict claims on "physical"
 * inputs (fz_physical: headings within NF_FUZZ_THETA_MAX rad of the goal's, workspace and
 * obstacle radii of at least NF_FUZZ_MIN_LENGTH m, gains k_w .. eps_f in
 * [NF_FUZZ_GAIN_MIN, NF_FUZZ_GAIN_MAX], not where the exact grad V overflows:
 * fz_beyond_range; in a shaped world its geometry as generated, fz_default_geometry); level 2 wherever params_check passes, which is known to fail
 * (docs/reliability.md, findings F1-F3 and F6; fuzz/regressions/known/). */
#ifndef NF_FUZZ_STRICT
#define NF_FUZZ_STRICT 1
#endif
#ifndef NF_FUZZ_THETA_MAX
#define NF_FUZZ_THETA_MAX 1e6
#endif
#ifndef NF_FUZZ_GAIN_MIN
#define NF_FUZZ_GAIN_MIN 1e-6
#endif
#ifndef NF_FUZZ_GAIN_MAX
#define NF_FUZZ_GAIN_MAX 1e6
#endif
#ifndef NF_FUZZ_MIN_LENGTH
#define NF_FUZZ_MIN_LENGTH 1e-3
#endif

#if NF_IS_FLOAT
#define FZ_NEXT nextafterf
#define FZ_SIN sinf
#define FZ_COS cosf
#define FZ_FABS fabsf
#define FZ_LDEXP ldexpf
#define FZ_HUGE FLT_MAX
#define FZ_TINY FLT_MIN
#define FZ_EPS FLT_EPSILON
#define FZ_MANT_BITS 24
typedef uint32_t fz_bits;
#else
#define FZ_NEXT nextafter
#define FZ_SIN sin
#define FZ_COS cos
#define FZ_FABS fabs
#define FZ_LDEXP ldexp
#define FZ_HUGE DBL_MAX
#define FZ_TINY DBL_MIN
#define FZ_EPS DBL_EPSILON
#define FZ_MANT_BITS 53
typedef uint64_t fz_bits;
#endif

#define FZ_R(x) ((nf_real)(x))

/* The paper world's saddle points (nfgen critical-points): (+-S, 0) and (0, +-S). */
#define FZ_SADDLE 1.73664899450667

static inline int fz_strict(void)
{
    static int level = -1;
    if (level < 0) {
        const char *s = getenv("NF_FUZZ_STRICT");
        level = s != NULL && *s != '\0' ? atoi(s) : NF_FUZZ_STRICT;
        level = level < 0 ? 0 : level;
    }
    return level;
}

/* NF_FUZZ_TRACE set in the environment: print every decoded case (to see what an input
 * does; slow). */
static inline int fz_trace(void)
{
    static int on = -1;
    if (on < 0) {
        on = getenv("NF_FUZZ_TRACE") != NULL;
    }
    return on;
}

/* The harness by topic (each file's first line says what it holds). */
#include "fz_decode.h"
#include "fz_report.h"
#include "fz_eval.h"
#include "fz_controller.h"
#include "fz_helpers.h"

#endif /* NF_FUZZ_H */
