/* parallel.h - a range split evenly over host threads (the reference tracer, the Embree peer),
 * and the order of the methods' frames in clbench's timing rounds. */
#ifndef BRT_PARALLEL_H
#define BRT_PARALLEL_H

#include <stddef.h>

/* Calls fn(arg, begin, end) for `threads` (1..64) contiguous shares of [0, n), share t [n t /
 * threads, n (t + 1) / threads), on as many threads, the calling one among them; a share whose
 * thread cannot start runs on one that did. Returns when all are done. (The host's pool,
 * brt__pool_shares in host/pool.h.) */
void brt_bench_parallel(size_t n, int threads, void (*fn)(void *arg, size_t begin, size_t end),
                        void *arg);

/* The method (0..n-1) that runs j-th of n in round k: the rows of a balanced Latin square
 * (Williams), so that over n rounds (2n for an odd n: the rows, then the same rows reversed)
 * every method runs right after every other one equally often. Turning one order by one each
 * round would have each method always follow the same one: the one that leaves the caches warm
 * with its own tree, or another library's that evicts it. */
int brt_bench_round_order(unsigned long k, int j, int n);

#endif
