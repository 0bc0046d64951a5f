/* timing.h - clbench's clock and the order statistics of its timings. */
#ifndef BRT_BENCH_TIMING_H
#define BRT_BENCH_TIMING_H

#include <stddef.h>

/* CLOCK_MONOTONIC in nanoseconds. */
double brt_bench_now_ns(void);

/* Today's date in UTC, YYYY-MM-DD, into out[cap] ("?" where the clock cannot say). */
void brt_bench_utc_date(char *out, size_t cap);

/* The median of v[0..n) (sorted in place; the upper one of an even count), n >= 1. */
double brt_bench_median(double *v, size_t n);

#endif
