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

int brt_embree_create(const brt_curve *curves, size_t n, int flat, int threads, brt_embree **out,
                      double *build_ms, char *err, size_t errcap)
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
    RTCGeometry g = rtcNewGeometry(e->device, flat ? RTC_GEOMETRY_TYPE_FLAT_BEZIER_CURVE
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

typedef struct trace_job {
    RTCScene scene;
    const brt_ray *rays;
    brt_hit *hits;
} trace_job;

static void trace_share(void *arg, size_t begin, size_t end)
{
    const trace_job *j = arg;
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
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
        rtcIntersect1(j->scene, &ctx, &rh);
        brt_hit *h = &j->hits[i];
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
            h->s = h->t = h->dist = NAN;
            h->segment = BRT_NO_HIT;
        } else {
            h->s = rh.ray.tfar;
            h->t = rh.hit.u;
            h->dist = NAN;
            h->segment = rh.hit.primID;
        }
    }
}

int brt_embree_trace(brt_embree *e, const brt_ray *rays, size_t n, int threads, brt_hit *hits,
                     double *wall_ns)
{
    trace_job j = {e->scene, rays, hits};
    const double t0 = now_ms();
    brt_bench_parallel(n, threads, trace_share, &j);
    *wall_ns = (now_ms() - t0) * 1e6;
    return 0;
}
