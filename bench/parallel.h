/* parallel.h - a range split evenly over host threads (the reference tracer, the Embree peer). */
#ifndef BRT_PARALLEL_H
#define BRT_PARALLEL_H

#include <stddef.h>

/* Calls fn(arg, begin, end) for `threads` (1..64) contiguous shares of [0, n), the first on the
 * calling thread; a share whose thread cannot start runs on the calling thread. Returns when
 * all are done. */
void brt_bench_parallel(size_t n, int threads, void (*fn)(void *arg, size_t begin, size_t end),
                        void *arg);

#endif
