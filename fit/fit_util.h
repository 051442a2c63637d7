/* Small helpers shared by the C files of fit/ (internal: not part of the public API). */
#ifndef POISE_FIT_UTIL_H
#define POISE_FIT_UTIL_H

#include <stddef.h>

/* Monotonic wall clock, seconds. */
double fit_now_s(void);

/* Median of n values (the array is reordered); NaN when n == 0. */
double fit_median(double *v, size_t n);

/* Online cores (at least 1). */
int fit_cores(void);

/* Runs fn(ctx, i) for i in [0, n) on up to `threads` threads (the caller's thread
 * included); returns the first non-zero return value of fn (or 0). */
int fit_parallel_for(int n, int threads, int (*fn)(void *ctx, int i), void *ctx);

#endif
