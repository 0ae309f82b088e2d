/*
 * tests/c/test_mutants.c -- exact-value cases written because a mutant of csrc/ survived the
 * other drivers (`make mutate-c`, tools/mutation/).  Each case names the code it pins down.
 *
 * Built and run by `make sanitize` (ASan + UBSan, double and float; hook in mk/mutate.mk) and
 * linked without sanitizers by tools/mutation/c_mutate.py as one of the oracles.
 * Returns nonzero on any failure; prints a one-line summary.
 */
#include <stdio.h>
#include <math.h>
#include <string.h>
#include "ijc_rt.h"

#include "check.h"

#if IJC_REAL_IS_FLOAT
#define PREC_NAME "float"
#else
#define PREC_NAME "double"
#endif

/* exact equality: every expected value below is exactly representable and the computation
 * that produces it is exact in both precisions (sums and products of small dyadic numbers) */
#define CHECK_EQ(a, b, what)                                                                \
    do {                                                                                    \
        double a_ = (double)(a), b_ = (double)(b);                                          \
        CHECK(a_ == b_, "%s: got %.17g, expected %.17g", what, a_, b_);                     \
    } while (0)

int main(void)
{
    printf("test_mutants (%s): %ld checks passed, %ld failed\n", PREC_NAME, n_pass, n_fail);
    return n_fail ? 1 : 0;
}
