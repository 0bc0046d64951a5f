/* pool.h - the host's threads: the library's BVH build and, compiled into the support library as
 * well (support/pool.c), the reference tracer and the Embree peer of the tests and clbench. POSIX
 * threads only, no OpenCL; brt__ names, hidden in libbezierrt. Each call starts its threads and
 * joins them before it returns. */
#ifndef BRT_POOL_H
#define BRT_POOL_H

#include <stddef.h>
#include <stdint.h>

/* A loop over [0, n) in chunks of `chunk`, each taken by the next thread free, on at most
 * `threads` threads (the calling one among them) and no more than there are chunks: fn(arg,
 * begin, end) writes only what belongs to its range, so the result is the same on any number of
 * threads. */
void brt__pool_for(int threads, uint32_t n, uint32_t chunk,
                   void (*fn)(void *arg, uint32_t begin, uint32_t end), void *arg);

/* Calls fn(arg, begin, end) for `threads` (1..64) contiguous shares of [0, n), share t [n t /
 * threads, n (t + 1) / threads) whichever thread runs it, on as many threads, the calling one
 * among them; a share whose thread cannot start runs on one that did. Returns when all are
 * done. */
void brt__pool_shares(size_t n, int threads, void (*fn)(void *arg, size_t begin, size_t end),
                      void *arg);

#endif /* BRT_POOL_H */
