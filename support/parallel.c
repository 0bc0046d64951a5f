/* parallel.c - see parallel.h. The threads are the library's own pool (host/pool.c, compiled
 * here as support/pool.c). */
#include "parallel.h"
#include "../host/pool.h"

void brt_bench_parallel(size_t n, int threads, void (*fn)(void *arg, size_t begin, size_t end),
                        void *arg)
{
    brt__pool_shares(n, threads, fn, arg);
}

int brt_bench_round_order(unsigned long k, int j, int n)
{
    const unsigned long period = (unsigned long)(n % 2 ? 2 * n : n), q = k % period;
    if (q >= (unsigned long)n)
        j = n - 1 - j;
    /* The first row: 0, 1, n - 1, 2, n - 2, ... */
    const int b = j % 2 ? (j + 1) / 2 : j == 0 ? 0 : n - j / 2;
    return (int)(((unsigned long)b + q % (unsigned long)n) % (unsigned long)n);
}
