/* SPDX-License-Identifier: MIT */
/*
 * check.h - minimal assertion helpers for the C tests (one test file = one executable = one CTest test).
 *
 *   CHECK(cond)                  fails if cond is false
 *   CHECK_MSG(cond, fmt, ...)    same, with a printf-style context line
 *   CHECK_NEAR(a, b, tol)        fails unless |a - b| <= tol (NaN fails)
 *   return check_report("name"); at the end of main: prints a summary, returns 1 on any failure.
 * Each failure prints file:line, the expression and the values, and is counted; testing goes on.
 */
#ifndef ORIENT_TEST_CHECK_H
#define ORIENT_TEST_CHECK_H

#include <math.h>
#include <stdio.h>

static long check_failures_ = 0;
static long check_count_ = 0;

#define CHECK(cond)                                                                                     \
    do {                                                                                                \
        check_count_++;                                                                                 \
        if (!(cond)) {                                                                                  \
            check_failures_++;                                                                          \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);                    \
        }                                                                                               \
    } while (0)

#define CHECK_MSG(cond, ...)                                                                            \
    do {                                                                                                \
        check_count_++;                                                                                 \
        if (!(cond)) {                                                                                  \
            check_failures_++;                                                                          \
            fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond);                    \
            fprintf(stderr, __VA_ARGS__);                                                               \
            fputc('\n', stderr);                                                                        \
        }                                                                                               \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                                           \
    do {                                                                                                \
        double check_a_ = (double)(a), check_b_ = (double)(b), check_t_ = (double)(tol);                \
        check_count_++;                                                                                 \
        if (!(fabs(check_a_ - check_b_) <= check_t_)) {                                                 \
            check_failures_++;                                                                          \
            fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.9g, %s = %.9g, |diff| = %.3g > %.3g\n",   \
                    __FILE__, __LINE__, #a, check_a_, #b, check_b_, fabs(check_a_ - check_b_), check_t_); \
        }                                                                                               \
    } while (0)

/* Print "name: N checks, F failed" and return the exit status for main (0 = all passed). */
static inline int check_report(const char *name)
{
    printf("%s: %ld checks, %ld failed\n", name, check_count_, check_failures_);
    return check_failures_ ? 1 : 0;
}

#endif
