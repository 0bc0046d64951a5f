/* runners.c - see runners.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "peer_embree.h"
#include "ref_exact.h"
#include "runners.h"
#include "timing.h"

/* ---- the library's methods ---- */

/* One call of the pair kernel of `method`, under its semantics. */
static brt_status pairs_call(brt_context *ctx, brt_method method, unsigned caps,
                             const brt_ray *rays, const brt_curve *curves, void *hits, size_t n,
                             double *ns)
{
    if (brt_method_semantics(method) == BRT_SEMANTICS_SURFACE)
        return brt_intersect_pairs_surface(ctx, method, caps, rays, curves, hits, (uint32_t)n, ns);
    return brt_intersect_pairs(ctx, method, rays, curves, hits, (uint32_t)n, ns);
}

int brt_bench_time_pairs(brt_context *ctx, brt_method method, unsigned caps, const brt_ray *rays,
                         const brt_curve *curves, size_t n, const brt_bench_batch *batch,
                         void *hits, double *ns_per_test)
{
    const size_t hit_bytes = brt_method_semantics(method) == BRT_SEMANTICS_SURFACE
                                 ? sizeof(brt_surface_hit)
                                 : sizeof(brt_pair_hit);
    brt_status st = pairs_call(ctx, method, caps, rays, curves, hits, n, NULL);
    if (st != BRT_OK) {
        fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(ctx));
        return -1;
    }
    size_t reps = (batch->min_batch + n - 1) / n;
    size_t total = reps * n;
    brt_ray *br = malloc(total * sizeof *br);
    brt_curve *bc = malloc(total * sizeof *bc);
    void *bh = malloc(total * hit_bytes);
    double *times = malloc((batch->repeat + 1) * sizeof *times);
    int rc = 0;
    if (!br || !bc || !bh || !times) {
        fprintf(stderr, "clbench: out of memory for a batch of %zu pairs\n", total);
        rc = -1;
    }
    for (size_t r = 0; r < reps && !rc; ++r) {
        memcpy(br + r * n, rays, n * sizeof *br);
        memcpy(bc + r * n, curves, n * sizeof *bc);
    }
    for (unsigned long k = 0; k <= batch->repeat && !rc; ++k) {
        double ns = 0;
        st = pairs_call(ctx, method, caps, br, bc, bh, total, &ns);
        if (st != BRT_OK) {
            fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(ctx));
            rc = -1;
        }
        times[k] = ns; /* times[0] is the warm-up */
    }
    if (!rc) {
        *ns_per_test = brt_bench_median(times + 1, batch->repeat) / (double)total;
    }
    free(br);
    free(bc);
    free(bh);
    free(times);
    return rc;
}

static int library_prepare(const brt_runner *rn, const brt_scene_run *r, int threads, void **state,
                           double *build_ms)
{
    (void)rn;
    (void)threads;
    *state = NULL;
    *build_ms = r->bvh.build_ms;
    return 0;
}

static int library_trace(const brt_runner *rn, void *state, const brt_scene_run *r, int threads,
                         unsigned caps, int surface, brt_hit *hits, brt_surface_hit *shits,
                         double *ns)
{
    (void)state;
    (void)threads;
    const brt_method m = (brt_method)rn->method;
    const brt_status st =
        surface
            ? brt_scene_render_surface(r->scene, m, caps, &r->cam, r->width, r->height, shits, ns)
            : brt_scene_render(r->scene, m, &r->cam, r->width, r->height, hits, ns);
    if (st != BRT_OK)
        fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(r->ctx));
    return st != BRT_OK;
}

static void library_release(void *state)
{
    (void)state;
}

static int library_pairs(const brt_runner *rn, brt_context *ctx, int semantics, unsigned caps,
                         const brt_ray *rays, const brt_curve *curves, size_t n,
                         const brt_bench_batch *batch, int threads, void *hits, double *ns)
{
    (void)semantics;
    (void)threads;
    return brt_bench_time_pairs(ctx, (brt_method)rn->method, caps, rays, curves, n, batch, hits,
                                ns);
}

/* ---- Embree ---- */

/* Embree traces on the host, with as many threads as the device has compute units; its BVH
 * build is timed apart. It has no per-test time to report. */
static int embree_prepare(const brt_runner *rn, const brt_scene_run *r, int threads, void **state,
                          double *build_ms)
{
    char err[512];
    brt_embree *e = NULL;
    if (brt_embree_create(r->sd.curves, r->sd.nseg, rn->embree, threads, &e, build_ms, err,
                          sizeof err)) {
        fprintf(stderr, "clbench: %s: %s\n", r->sd.name, err);
        return -1;
    }
    *state = e;
    return 0;
}

static int embree_trace(const brt_runner *rn, void *state, const brt_scene_run *r, int threads,
                        unsigned caps, int surface, brt_hit *hits, brt_surface_hit *shits,
                        double *ns)
{
    (void)rn;
    (void)caps;
    return brt_embree_trace(state, r->rays, r->nrays, threads, surface ? NULL : hits,
                            surface ? shits : NULL, ns) != 0;
}

static void embree_release(void *state)
{
    brt_embree_release(state);
}

/* Pairs: one scene over the pairs' segments, a filter keeping each ray to its own; the median
 * of batch->repeat batches after a warm-up (the surface semantics only). */
static int embree_pairs(const brt_runner *rn, brt_context *ctx, int semantics, unsigned caps,
                        const brt_ray *rays, const brt_curve *curves, size_t n,
                        const brt_bench_batch *batch, int threads, void *hits, double *ns)
{
    (void)rn;
    (void)ctx;
    (void)semantics;
    (void)caps;
    brt_embree *e = NULL;
    char err[512];
    double build_ms, *times = malloc((batch->repeat + 1) * sizeof *times);
    if (!times ||
        brt_embree_create(curves, n, BRT_EMBREE_PAIRS, threads, &e, &build_ms, err, sizeof err)) {
        fprintf(stderr, "clbench: %s\n", times ? err : "out of memory");
        free(times);
        return -1;
    }
    for (unsigned long k = 0; k <= batch->repeat; ++k)
        brt_embree_pairs(e, rays, n, threads, hits, &times[k]);
    *ns = brt_bench_median(times + 1, batch->repeat) / (double)n;
    free(times);
    brt_embree_release(e);
    return 0;
}

/* ---- the exact reference ---- */

/* The reference's answer as a method's output (float32), for the reference row. */
static brt_surface_hit from_ref(const brt_ref_surface_hit *r)
{
    brt_surface_hit h;
    memset(&h, 0, sizeof h);
    h.segment = r->hit ? 0u : BRT_NO_HIT;
    h.flags = r->hit ? BRT_SURFACE_HIT | (r->cap ? BRT_SURFACE_CAP : 0u) : 0u;
    h.s = r->hit ? (float)r->s : NAN;
    h.t = r->hit ? (float)r->t : NAN;
    h.nx = r->hit ? (float)r->normal[0] : NAN;
    h.ny = r->hit ? (float)r->normal[1] : NAN;
    h.nz = r->hit ? (float)r->normal[2] : NAN;
    return h;
}

/* The exact answers rounded to float32, timed once over the pairs (on the host, one thread). */
static int reference_pairs(const brt_runner *rn, brt_context *ctx, int semantics, unsigned caps,
                           const brt_ray *rays, const brt_curve *curves, size_t n,
                           const brt_bench_batch *batch, int threads, void *hits, double *ns)
{
    (void)rn;
    (void)ctx;
    (void)batch;
    (void)threads;
    const double t0 = brt_bench_now_ns();
    if (semantics == BRT_SEMANTICS_SURFACE) {
        brt_surface_hit *out = hits;
        for (size_t i = 0; i < n; ++i) {
            brt_ref_surface_hit r;
            brt_ref_surface(&rays[i], &curves[i], caps, BRT_END_T0 | BRT_END_T1, &r);
            out[i] = from_ref(&r);
        }
    } else {
        brt_pair_hit *out = hits;
        for (size_t i = 0; i < n; ++i) {
            brt_ref_result r;
            brt_ref_intersect(&rays[i], &curves[i], BRT_END_T0 | BRT_END_T1, &r);
            out[i].hit = (brt_u32)r.hit;
            out[i].t = r.hit ? (float)r.min.t : NAN;
            out[i].s = r.hit ? (float)r.min.s : NAN;
            out[i].dist = r.hit ? (float)r.min.dist : NAN;
        }
    }
    *ns = (brt_bench_now_ns() - t0) / (double)n;
    return 0;
}

/* ---- the table ---- */

#define LIBRARY_RUNNER(name, NAME, id, SEM, CULL)                                                  \
    {#name,           BRT_SEMANTICS_##SEM, BRT_SEMANTICS_##SEM, BRT_METHOD_##NAME, 0,              \
     library_prepare, library_trace,       library_release,     library_pairs},
static const brt_runner runners[] = {
    BRT_METHOD_LIST(LIBRARY_RUNNER){"embree-round", BRT_RUNNER_EITHER, BRT_SEMANTICS_SURFACE, -1, 0,
                                    embree_prepare, embree_trace, embree_release, embree_pairs},
    {"embree-flat", BRT_SEMANTICS_DISTANCE, 0, -1, BRT_EMBREE_FLAT, embree_prepare, embree_trace,
     embree_release, NULL},
    {"reference", 0, BRT_RUNNER_EITHER, -1, 0, NULL, NULL, NULL, reference_pairs},
};

int brt_runner_count(void)
{
    return (int)(sizeof runners / sizeof runners[0]);
}

const brt_runner *brt_runner_at(int i)
{
    return i >= 0 && i < brt_runner_count() ? &runners[i] : NULL;
}

const brt_runner *brt_runner_find(const char *name)
{
    for (int i = 0; i < brt_runner_count(); ++i)
        if (strcmp(runners[i].name, name) == 0)
            return &runners[i];
    return NULL;
}

int brt_runner_pairs_in(const brt_runner *rn, int semantics)
{
    return rn->pairs &&
           (rn->pairs_semantics == BRT_RUNNER_EITHER || rn->pairs_semantics == semantics);
}

int brt_runner_frames_in(const brt_runner *rn, int semantics)
{
    return rn->trace && (rn->semantics == BRT_RUNNER_EITHER || rn->semantics == semantics);
}

int brt_runner_is_embree(const brt_runner *rn)
{
    return rn->prepare == embree_prepare;
}
