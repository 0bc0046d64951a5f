/* peer_embree.c - see peer_embree.h. */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "parallel.h"
#include "peer_embree.h"

struct brt_embree {
    RTCDevice device;
    RTCScene scene;
    unsigned *index;
};

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

const char *brt_embree_version(void)
{
    return RTC_VERSION_STRING;
}

void brt_embree_release(brt_embree *e)
{
    if (!e)
        return;
    if (e->scene)
        rtcReleaseScene(e->scene);
    if (e->device)
        rtcReleaseDevice(e->device);
    free(e->index);
    free(e);
}

static int embree_failed(RTCDevice dev, const char *what, char *err, size_t errcap)
{
    const enum RTCError code = rtcGetDeviceError(dev);
    if (code == RTC_ERROR_NONE)
        return 0;
    snprintf(err, errcap, "Embree: %s failed (error %d)", what, (int)code);
    return -1;
}

int brt_embree_create(const brt_curve *curves, size_t n, int flags, int threads,
                      brt_embree **out, double *build_ms, char *err, size_t errcap)
{
    *out = NULL;
    brt_embree *e = calloc(1, sizeof *e);
    if (!e || !(e->index = malloc(n * sizeof *e->index))) {
        free(e);
        snprintf(err, errcap, "Embree: out of memory for %zu segments", n);
        return -1;
    }
    char config[64];
    snprintf(config, sizeof config, "threads=%d", threads > 0 ? threads : 1);
    e->device = rtcNewDevice(config);
    if (!e->device) {
        snprintf(err, errcap, "Embree: rtcNewDevice(\"%s\") failed (error %d)", config,
                 (int)rtcGetDeviceError(NULL));
        brt_embree_release(e);
        return -1;
    }
    for (size_t i = 0; i < n; ++i)
        e->index[i] = (unsigned)(4 * i);
    e->scene = rtcNewScene(e->device);
    if (flags & BRT_EMBREE_PAIRS)
        rtcSetSceneFlags(e->scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
    RTCGeometry g = rtcNewGeometry(e->device, (flags & BRT_EMBREE_FLAT)
                                                  ? RTC_GEOMETRY_TYPE_FLAT_BEZIER_CURVE
                                                  : RTC_GEOMETRY_TYPE_ROUND_BEZIER_CURVE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, curves, 0,
                               4 * sizeof(float), 4 * n);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, e->index, 0,
                               sizeof(unsigned), n);
    rtcCommitGeometry(g);
    rtcAttachGeometry(e->scene, g);
    rtcReleaseGeometry(g);
    if (embree_failed(e->device, "building the curve geometry", err, errcap)) {
        brt_embree_release(e);
        return -1;
    }
    const double t0 = now_ms();
    rtcCommitScene(e->scene);
    *build_ms = now_ms() - t0;
    if (embree_failed(e->device, "rtcCommitScene", err, errcap)) {
        brt_embree_release(e);
        return -1;
    }
    *out = e;
    return 0;
}

/* The intersect context of a pair query: Embree's own first, then the one primitive wanted. */
typedef struct pair_context {
    struct RTCIntersectContext ctx;
    unsigned prim;
} pair_context;

static void only_the_pair(const struct RTCFilterFunctionNArguments *args)
{
    const pair_context *pc = (const pair_context *)args->context;
    /* RTCHitN is N-wide SoA: Ng x, y, z, u, v, then primID (RTCHitN_primID, C++ only). */
    const unsigned *prim = (const unsigned *)(const void *)args->hit + 5 * args->N;
    for (unsigned i = 0; i < args->N; ++i)
        if (args->valid[i] && prim[i] != pc->prim)
            args->valid[i] = 0;
}

typedef struct trace_job {
    RTCScene scene;
    const brt_ray *rays;
    brt_hit *hits;
    brt_surface_hit *shits;
    int pairs;
} trace_job;

static void trace_share(void *arg, size_t begin, size_t end)
{
    const trace_job *j = arg;
    pair_context pc;
    rtcInitIntersectContext(&pc.ctx);
    if (j->pairs)
        pc.ctx.filter = only_the_pair;
    for (size_t i = begin; i < end; ++i) {
        const brt_ray *r = &j->rays[i];
        struct RTCRayHit rh;
        memset(&rh, 0, sizeof rh);
        rh.ray.org_x = r->org_x;
        rh.ray.org_y = r->org_y;
        rh.ray.org_z = r->org_z;
        rh.ray.tnear = r->tmin;
        rh.ray.dir_x = r->dir_x;
        rh.ray.dir_y = r->dir_y;
        rh.ray.dir_z = r->dir_z;
        rh.ray.tfar = r->tmax;
        rh.ray.mask = 0xFFFFFFFFu;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        pc.prim = (unsigned)i;
        rtcIntersect1(j->scene, &pc.ctx, &rh);
        const int miss = rh.hit.geomID == RTC_INVALID_GEOMETRY_ID;
        if (j->hits) {
            brt_hit *h = &j->hits[i];
            h->s = miss ? NAN : rh.ray.tfar;
            h->t = miss ? NAN : rh.hit.u;
            h->dist = NAN;
            h->segment = miss ? BRT_NO_HIT : rh.hit.primID;
        }
        if (j->shits) {
            brt_surface_hit *h = &j->shits[i];
            const float nl = sqrtf(rh.hit.Ng_x * rh.hit.Ng_x + rh.hit.Ng_y * rh.hit.Ng_y +
                                   rh.hit.Ng_z * rh.hit.Ng_z);
            h->s = miss ? NAN : rh.ray.tfar;
            h->t = miss ? NAN : rh.hit.u;
            h->segment = miss ? BRT_NO_HIT : j->pairs ? 0u : rh.hit.primID;
            h->nx = miss || !(nl > 0) ? NAN : rh.hit.Ng_x / nl;
            h->ny = miss || !(nl > 0) ? NAN : rh.hit.Ng_y / nl;
            h->nz = miss || !(nl > 0) ? NAN : rh.hit.Ng_z / nl;
            const float nd = h->nx * r->dir_x + h->ny * r->dir_y + h->nz * r->dir_z;
            h->flags = miss ? 0u : BRT_SURFACE_HIT | (nd > 0 ? BRT_SURFACE_INSIDE : 0u);
            h->pad = 0;
        }
    }
}

int brt_embree_trace(brt_embree *e, const brt_ray *rays, size_t n, int threads, brt_hit *hits,
                     brt_surface_hit *shits, double *wall_ns)
{
    trace_job j = {e->scene, rays, hits, shits, 0};
    const double t0 = now_ms();
    brt_bench_parallel(n, threads, trace_share, &j);
    *wall_ns = (now_ms() - t0) * 1e6;
    return 0;
}

int brt_embree_pairs(brt_embree *e, const brt_ray *rays, size_t n, int threads,
                     brt_surface_hit *hits, double *wall_ns)
{
    trace_job j = {e->scene, rays, NULL, hits, 1};
    const double t0 = now_ms();
    brt_bench_parallel(n, threads, trace_share, &j);
    *wall_ns = (now_ms() - t0) * 1e6;
    return 0;
}
