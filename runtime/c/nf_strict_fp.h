/* nf_strict_fp.h - included first by the runtime's .c files: no FMA contraction, as in the
 * generated sources (see their comment and docs/deploy.md), so that a build in GCC's
 * default gnu modes gives the same bits as -std=c99. Not for headers users include. */
#ifndef NF_STRICT_FP_H
#define NF_STRICT_FP_H
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("fp-contract=off")
#else
#pragma STDC FP_CONTRACT OFF
#endif
#endif
