/* runners.h - everything clbench runs, in one table: the library's methods (one runner each,
 * made from the method table BRT_METHOD_LIST) and the peers that are not the library's,
 * Embree's round and flat curves and the exact host reference. A command looks a runner up by
 * name and calls what it offers: whole frames over a scene (prepare, trace, release) for clbench
 * scenes and render, pairs for clbench pairs. */
#ifndef BRT_BENCH_RUNNERS_H
#define BRT_BENCH_RUNNERS_H

#include <stddef.h>

#include "bezierrt.h"
#include "scene_run.h"

/* A runner's semantics beside BRT_SEMANTICS_*: either one. embree-round's frames are scored
 * under the surface semantics where it runs, else beside the distance methods as another
 * definition; the reference answers pairs under both. */
#define BRT_RUNNER_EITHER (-1)

/* How a pairs time is taken: the median of `repeat` runs after a warm-up, each over the input
 * repeated to at least `min_batch` pairs. */
typedef struct brt_bench_batch {
    unsigned long repeat, min_batch;
} brt_bench_batch;

typedef struct brt_runner brt_runner;
struct brt_runner {
    const char *name;
    int semantics;       /* of its frames: BRT_SEMANTICS_* or BRT_RUNNER_EITHER */
    int pairs_semantics; /* of its pairs: BRT_SEMANTICS_* or BRT_RUNNER_EITHER */
    int method;          /* the library's brt_method; -1 for a peer */
    int embree;          /* Embree's BRT_EMBREE_* flags, for its two runners */
    /* Whole frames of a scene's camera rays (all NULL: no frames). prepare makes the runner's
     * state for scene r (its build time into *build_ms); trace runs one frame, hits of the
     * distance semantics into hits, of the surface semantics (surface != 0) into shits, its time
     * into *ns. Each returns 0, or non-zero after a message. */
    int (*prepare)(const brt_runner *rn, const brt_scene_run *r, int threads, void **state,
                   double *build_ms);
    int (*trace)(const brt_runner *rn, void *state, const brt_scene_run *r, int threads,
                 unsigned caps, int surface, brt_hit *hits, brt_surface_hit *shits, double *ns);
    void (*release)(void *state);
    /* Pairs: rays[i] against curves[i] under `semantics`, hits (brt_pair_hit or
     * brt_surface_hit) out, the time per pair into *ns (NULL: no pairs). */
    int (*pairs)(const brt_runner *rn, brt_context *ctx, int semantics, unsigned caps,
                 const brt_ray *rays, const brt_curve *curves, size_t n,
                 const brt_bench_batch *batch, int threads, void *hits, double *ns);
};

/* The runners, the library's methods first (in brt_method order), then the peers. */
int brt_runner_count(void);
const brt_runner *brt_runner_at(int i);
/* The runner called `name`, or NULL. */
const brt_runner *brt_runner_find(const char *name);
/* Whether rn answers pairs, or is scored in frames, under `semantics`. */
int brt_runner_pairs_in(const brt_runner *rn, int semantics);
int brt_runner_frames_in(const brt_runner *rn, int semantics);

/* Whether rn is one of Embree's runners. */
int brt_runner_is_embree(const brt_runner *rn);

/* Times the library's `method` on n pairs (hits out, under its semantics, with caps for the
 * surface one), as brt_bench_batch says. 0, or -1 after a message. */
int brt_bench_time_pairs(brt_context *ctx, brt_method method, unsigned caps, const brt_ray *rays,
                         const brt_curve *curves, size_t n, const brt_bench_batch *batch,
                         void *hits, double *ns_per_test);

#endif
