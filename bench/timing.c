/* timing.c - see timing.h. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "timing.h"

double brt_bench_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

/* qsort's comparison of two doubles, ascending. */
static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double brt_bench_median(double *v, size_t n)
{
    qsort(v, n, sizeof *v, cmp_double);
    return v[n / 2];
}

void brt_bench_utc_date(char *out, size_t cap)
{
    const time_t now = time(NULL);
    struct tm tm;
    if (!cap)
        return;
    out[0] = '\0';
    if (!gmtime_r(&now, &tm) || !strftime(out, cap, "%Y-%m-%d", &tm))
        snprintf(out, cap, "?");
}
