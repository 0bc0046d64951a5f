/* pool.c - see pool.h. One way to start threads (run_threads) under both loops: the chunks taken
 * one by one, and the fixed shares, likewise taken by whichever thread is free. */
#include <pthread.h>
#include <stdatomic.h>

#include "pool.h"

/* Runs fn(arg) on `threads` threads, the calling one among them (fewer where threads cannot
 * be made: the calling thread's share then grows, since fn takes work until none is left). */
static void run_threads(int threads, void *(*fn)(void *), void *arg)
{
    pthread_t tid[256];
    int started = 0;
    for (; started + 1 < threads && started < 256; ++started)
        if (pthread_create(&tid[started], NULL, fn, arg) != 0)
            break;
    fn(arg);
    for (int i = 0; i < started; ++i)
        pthread_join(tid[i], NULL);
}

/* brt__pool_for's loop: the next chunk to take. */
typedef struct par_loop {
    void (*fn)(void *arg, uint32_t begin, uint32_t end);
    void *arg;
    uint32_t n, chunk;
    atomic_uint next;
} par_loop;

static void *par_worker(void *arg)
{
    par_loop *L = arg;
    for (;;) {
        const uint64_t b = (uint64_t)atomic_fetch_add(&L->next, 1u) * L->chunk;
        if (b >= L->n)
            return NULL;
        L->fn(L->arg, (uint32_t)b, b + L->chunk < L->n ? (uint32_t)(b + L->chunk) : L->n);
    }
}

void brt__pool_for(int threads, uint32_t n, uint32_t chunk,
                   void (*fn)(void *arg, uint32_t begin, uint32_t end), void *arg)
{
    par_loop L;
    L.fn = fn;
    L.arg = arg;
    L.n = n;
    L.chunk = chunk;
    atomic_init(&L.next, 0u);
    const uint32_t chunks = (uint32_t)(((uint64_t)n + chunk - 1) / chunk);
    run_threads((uint32_t)threads < chunks ? threads : (int)chunks, par_worker, &L);
}

/* brt__pool_shares' loop: the next of `shares` shares to take. */
typedef struct share_loop {
    void (*fn)(void *arg, size_t begin, size_t end);
    void *arg;
    size_t n, shares;
    atomic_uint next;
} share_loop;

static void *share_worker(void *arg)
{
    share_loop *L = arg;
    for (;;) {
        const size_t t = atomic_fetch_add(&L->next, 1u);
        if (t >= L->shares)
            return NULL;
        L->fn(L->arg, L->n * t / L->shares, L->n * (t + 1) / L->shares);
    }
}

void brt__pool_shares(size_t n, int threads, void (*fn)(void *arg, size_t begin, size_t end),
                      void *arg)
{
    enum { MAX_THREADS = 64 };
    if (threads < 1)
        threads = 1;
    if (threads > MAX_THREADS)
        threads = MAX_THREADS;
    share_loop L;
    L.fn = fn;
    L.arg = arg;
    L.n = n;
    L.shares = (size_t)threads;
    atomic_init(&L.next, 0u);
    run_threads(threads, share_worker, &L);
}
