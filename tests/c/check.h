/* tests/c/check.h -- the counting CHECK macro shared by the C test drivers. */
#ifndef IJC_TEST_CHECK_H
#define IJC_TEST_CHECK_H
#include <stdio.h>

static long n_pass = 0, n_fail = 0;

/* count a check; print the first 60 failures with file:line and a printf message */
#define CHECK(cond, ...)                                                  \
    do {                                                                  \
        if (cond) {                                                       \
            ++n_pass;                                                     \
        } else {                                                          \
            ++n_fail;                                                     \
            if (n_fail <= 60) {                                           \
                printf("FAIL %s:%d: ", __FILE__, __LINE__);               \
                printf(__VA_ARGS__);                                      \
                printf("\n");                                             \
            }                                                             \
        }                                                                 \
    } while (0)

/* exact equality (compared as double, both values printed in full): for expected values that are
 * exactly representable and computed exactly in both precisions (small dyadic sums/products) */
#define CHECK_EQ(a, b, what)                                                                \
    do {                                                                                    \
        double a_ = (double)(a), b_ = (double)(b);                                          \
        CHECK(a_ == b_, "%s: got %.17g, expected %.17g", what, a_, b_);                     \
    } while (0)

#endif
