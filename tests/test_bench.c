/* test_bench.c - clbench's own helpers: the order of the methods' frames in its timing rounds,
 * and the host threads' shares of a range. Host only. */
#include <stdatomic.h>

#include "parallel.h"
#include "test_common.h"

/* Every round runs each of the n methods once, and over one period (n rounds, 2n for an odd n)
 * every method runs right after every other one equally often: once for an even n, twice for an
 * odd one. The order of the rounds before (one order turned by one each round) fails it from
 * n = 3 on: each method always followed the same one. */
static void test_rounds_balanced(void **state)
{
    (void)state;
    enum { MOST = 9 };
    for (int n = 1; n <= MOST; ++n) {
        const int period = n % 2 ? 2 * n : n;
        int follows[MOST][MOST] = {{0}};
        for (unsigned long k = 0; k < 3ul * (unsigned long)period; ++k) {
            unsigned seen = 0;
            for (int j = 0; j < n; ++j) {
                const int m = brt_bench_round_order(k, j, n);
                assert_in_range(m, 0, n - 1);
                assert_false(seen & (1u << m));
                seen |= 1u << m;
                if (j > 0 && k < (unsigned long)period)
                    ++follows[brt_bench_round_order(k, j - 1, n)][m];
            }
        }
        for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b)
                if (follows[a][b] != (a == b ? 0 : n % 2 ? 2 : 1))
                    fail_msg("n = %d: method %d runs right after %d %d times in a period", n, b, a,
                             follows[a][b]);
    }
}

static void add_share(void *arg, size_t begin, size_t end)
{
    int *hits = arg;
    for (size_t i = begin; i < end; ++i)
        ++hits[i]; /* the shares are disjoint: no two threads write one element */
}

/* brt_bench_parallel covers [0, n) once for any number of threads, more threads than items
 * included. */
static void test_parallel_covers_once(void **state)
{
    (void)state;
    enum { N = 1000 };
    static int hits[N];
    const int threads[] = {0, 1, 2, 3, 7, 64, 100};
    const size_t ns[] = {0, 1, 5, N};
    for (size_t t = 0; t < sizeof threads / sizeof threads[0]; ++t)
        for (size_t k = 0; k < sizeof ns / sizeof ns[0]; ++k) {
            memset(hits, 0, sizeof hits);
            brt_bench_parallel(ns[k], threads[t], add_share, hits);
            for (size_t i = 0; i < N; ++i)
                if (hits[i] != (i < ns[k]))
                    fail_msg("%d threads, n = %zu: item %zu done %d times", threads[t], ns[k], i,
                             hits[i]);
        }
}

/* The shares brt_bench_parallel records: their bounds, in the order they ran. */
typedef struct share_log {
    atomic_uint n;
    size_t begin[64], end[64];
} share_log;

static void log_share(void *arg, size_t begin, size_t end)
{
    share_log *g = arg;
    const unsigned k = atomic_fetch_add(&g->n, 1u);
    if (k < 64) {
        g->begin[k] = begin;
        g->end[k] = end;
    }
}

/* brt_bench_parallel's shares are [n t / T, n (t + 1) / T) for t < T, T the threads asked for
 * held to 1..64, each run once whichever thread runs it: a caller that keeps a result per share
 * gets the same ones on any run. */
static void test_parallel_shares_contiguous(void **state)
{
    (void)state;
    const int threads[] = {0, 1, 2, 3, 7, 64, 100};
    const size_t ns[] = {0, 1, 5, 1000};
    for (size_t t = 0; t < sizeof threads / sizeof threads[0]; ++t)
        for (size_t k = 0; k < sizeof ns / sizeof ns[0]; ++k) {
            share_log g;
            memset(&g, 0, sizeof g);
            atomic_init(&g.n, 0u);
            brt_bench_parallel(ns[k], threads[t], log_share, &g);
            const size_t T = threads[t] < 1 ? 1 : threads[t] > 64 ? 64 : (size_t)threads[t];
            assert_int_equal(atomic_load(&g.n), T);
            /* Each expected share once: the bounds, nondecreasing in t, matched in any order. */
            int used[64] = {0};
            for (size_t s = 0; s < T; ++s) {
                const size_t b = ns[k] * s / T, e = ns[k] * (s + 1) / T;
                size_t j = 0;
                while (j < T && (used[j] || g.begin[j] != b || g.end[j] != e))
                    ++j;
                if (j == T)
                    fail_msg("%d threads, n = %zu: share [%zu, %zu) not run", threads[t], ns[k], b,
                             e);
                used[j] = 1;
            }
        }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rounds_balanced),
        cmocka_unit_test(test_parallel_covers_once),
        cmocka_unit_test(test_parallel_shares_contiguous),
    };
    return cmocka_run_group_tests_name("bench", tests, NULL, NULL);
}
