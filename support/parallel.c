/* parallel.c - see parallel.h. */
#include <pthread.h>

#include "parallel.h"

typedef struct share {
    void (*fn)(void *, size_t, size_t);
    void *arg;
    size_t begin, end;
} share;

static void *run_share(void *p)
{
    const share *s = p;
    s->fn(s->arg, s->begin, s->end);
    return NULL;
}

void brt_bench_parallel(size_t n, int threads, void (*fn)(void *arg, size_t begin, size_t end),
                        void *arg)
{
    enum { MAX_THREADS = 64 };
    if (threads < 1)
        threads = 1;
    if (threads > MAX_THREADS)
        threads = MAX_THREADS;
    pthread_t tid[MAX_THREADS];
    int running[MAX_THREADS] = {0};
    share shares[MAX_THREADS];
    for (int t = 0; t < threads; ++t) {
        shares[t] = (share){fn, arg, n * (size_t)t / (size_t)threads,
                            n * (size_t)(t + 1) / (size_t)threads};
        if (t > 0)
            running[t] = pthread_create(&tid[t], NULL, run_share, &shares[t]) == 0;
    }
    run_share(&shares[0]);
    for (int t = 1; t < threads; ++t) {
        if (running[t])
            pthread_join(tid[t], NULL);
        else
            run_share(&shares[t]);
    }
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
