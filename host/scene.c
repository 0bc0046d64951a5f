/* scene.c - segments and their BVH on the device; scene queries, camera rays, whole frames. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

/* The segments against the input contract (host/validate.c), then the ends bits. */
static brt_status validate(brt_context *ctx, const char *call, const brt_curve *curves,
                           const uint8_t *ends, uint32_t count)
{
    brt_status st = brt__validate_segments(ctx, call, curves, count);
    if (st != BRT_OK)
        return st;
    for (uint32_t i = 0; ends && i < count; ++i)
        if (ends[i] & ~(BRT_END_T0 | BRT_END_T1))
            return brt__fail(ctx, BRT_ERR_INVALID_ARG,
                             "%s: segment %u: ends %u has bits other than "
                             "BRT_END_T0 | BRT_END_T1",
                             call, i, (unsigned)ends[i]);
    return BRT_OK;
}

static cl_mem upload(brt_context *ctx, const void *data, size_t bytes, cl_int *err)
{
    return clCreateBuffer(ctx->cl, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes, (void *)data,
                          err);
}

/* A device buffer of `bytes` mapped for writing (its old contents not kept), for the caller to
 * fill in place and unmap: no copy of it on the host (PoCL's CPU devices map the buffer itself;
 * others give a staging area that the unmap writes). NULL and *err on failure. */
static cl_mem create_mapped(brt_context *ctx, size_t bytes, void **ptr, cl_int *err)
{
    cl_mem m = clCreateBuffer(ctx->cl, CL_MEM_READ_ONLY, bytes, NULL, err);
    if (*err != CL_SUCCESS)
        return NULL;
    *ptr = clEnqueueMapBuffer(ctx->queue, m, CL_TRUE, CL_MAP_WRITE_INVALIDATE_REGION, 0, bytes, 0,
                              NULL, NULL, err);
    if (*err != CL_SUCCESS) {
        clReleaseMemObject(m);
        return NULL;
    }
    return m;
}

void brt_scene_release(brt_scene *scene)
{
    if (!scene)
        return;
    cl_mem bufs[] = {scene->curves, scene->ends, scene->ids, scene->nodes, scene->rays,
                     scene->hits};
    for (size_t i = 0; i < sizeof bufs / sizeof bufs[0]; ++i)
        if (bufs[i])
            clReleaseMemObject(bufs[i]);
    brt__bvh_free(&scene->bvh);
    free(scene);
}

static brt_status scene_upload(brt_scene *sc, const brt_curve *curves, const uint8_t *ends)
{
    brt_context *ctx = sc->ctx;
    const uint32_t n = sc->bvh.info.references;
    const size_t cbytes = (size_t)n * sizeof(brt_curve);
    const size_t nbytes = (size_t)sc->bvh.wide_nodes * sizeof(brt_bvh8_node);
    const size_t total = cbytes + nbytes + 2 * (size_t)n * sizeof(uint32_t);
    brt_status st = brt__check_alloc(ctx, "brt_scene_create: the segments", cbytes, total);
    if (st == BRT_OK)
        st = brt__check_alloc(ctx, "brt_scene_create: the BVH nodes", nbytes, total);
    if (st != BRT_OK)
        return st;
    /* The references' segments and ends bits in BVH order, written straight into their
     * mapped buffers; the ids and nodes copied from the host's arrays. */
    void *pc = NULL, *pe = NULL;
    cl_int err = CL_SUCCESS, e2 = CL_SUCCESS, e3 = CL_SUCCESS, e4 = CL_SUCCESS;
    sc->curves = create_mapped(ctx, cbytes, &pc, &err);
    if (err == CL_SUCCESS)
        sc->ends = create_mapped(ctx, (size_t)n * sizeof(cl_uint), &pe, &err);
    if (err == CL_SUCCESS) {
        brt_curve *oc = pc;
        cl_uint *oe = pe;
        for (uint32_t k = 0; k < n; ++k) {
            const uint32_t i = sc->bvh.order[k];
            oc[k] = curves[i];
            oe[k] = ends ? ends[i] : (BRT_END_T0 | BRT_END_T1);
        }
    }
    if (pc)
        e2 = clEnqueueUnmapMemObject(ctx->queue, sc->curves, pc, 0, NULL, NULL);
    if (pe)
        e3 = clEnqueueUnmapMemObject(ctx->queue, sc->ends, pe, 0, NULL, NULL);
    if (err == CL_SUCCESS)
        err = e2 != CL_SUCCESS ? e2 : e3;
    if (err == CL_SUCCESS) {
        sc->ids = upload(ctx, sc->bvh.order, (size_t)n * sizeof(uint32_t), &e3);
        sc->nodes = upload(ctx, sc->bvh.wide, nbytes, &e4);
        err = e3 != CL_SUCCESS ? e3 : e4 != CL_SUCCESS ? e4 : clFinish(ctx->queue);
    }
    if (err != CL_SUCCESS)
        clFinish(ctx->queue); /* the unmaps done before the buffers are released */
    BRT_TRY_CL(ctx, err);
    sc->bvh.info.bytes = (uint64_t)n * (sizeof(brt_curve) + 2 * sizeof(uint32_t)) + nbytes;
    sc->bvh.info.device_nodes = sc->bvh.wide_nodes;
    sc->bvh.info.oriented_nodes = sc->bvh.frames;
    sc->bvh.info.stack_need = sc->bvh.stack_need;
    return BRT_OK;
}

/* The quality a descriptor's level means: DEFAULT is $BRT_BUILD_QUALITY (low, medium or high)
 * when set, else medium. 0 and a message on an unknown level or a bad variable. */
static int build_quality(brt_context *ctx, const char *call, brt_build_quality q)
{
    if (q == BRT_BUILD_QUALITY_LOW || q == BRT_BUILD_QUALITY_MEDIUM || q == BRT_BUILD_QUALITY_HIGH)
        return (int)q;
    if (q != BRT_BUILD_QUALITY_DEFAULT) {
        brt__fail(ctx, BRT_ERR_INVALID_ARG,
                  "%s: quality %d is not a brt_build_quality (0 default, 1 low, 2 medium, 3 high)",
                  call, (int)q);
        return 0;
    }
    const char *e = getenv("BRT_BUILD_QUALITY");
    if (!e || !*e)
        return BRT_BUILD_QUALITY_MEDIUM;
    static const char *const names[] = {"low", "medium", "high"};
    for (int k = 0; k < 3; ++k)
        if (!strcmp(e, names[k]))
            return BRT_BUILD_QUALITY_LOW + k;
    brt__fail(ctx, BRT_ERR_INVALID_ARG,
              "%s: BRT_BUILD_QUALITY '%s': expected low, medium or high", call, e);
    return 0;
}

static brt_status scene_create(brt_context *ctx, const char *call, const brt_curve *curves,
                               const uint8_t *ends, uint32_t count, brt_build_quality quality,
                               brt_scene **out)
{
    const int q = build_quality(ctx, call, quality);
    if (!q)
        return BRT_ERR_INVALID_ARG;
    if (!curves || count == 0)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "%s: %s", call,
                         !curves ? "curves is NULL" : "count is 0 (a scene needs a segment)");
    brt_status st = validate(ctx, call, curves, ends, count);
    if (st != BRT_OK)
        return st;
    brt_scene *sc = calloc(1, sizeof *sc);
    if (!sc)
        return brt__fail(ctx, BRT_ERR_OUT_OF_MEMORY, "%s: out of host memory", call);
    sc->ctx = ctx;
    sc->count = count;
    st = brt__bvh_build(curves, count, q, &sc->bvh);
    if (st == BRT_OK)
        st = brt__bvh_widen(&sc->bvh, curves);
    if (st != BRT_OK) {
        brt__fail(ctx, st, "%s", brt_last_error(NULL));
        brt_scene_release(sc);
        return st;
    }
    const double t0 = brt__now_ms();
    st = scene_upload(sc, curves, ends);
    if (st != BRT_OK) {
        brt_scene_release(sc);
        return st;
    }
    sc->bvh.info.upload_ms = brt__now_ms() - t0;
    *out = sc;
    return BRT_OK;
}

brt_status brt_scene_create(brt_context *ctx, const brt_curve *curves, const uint8_t *ends,
                            uint32_t count, brt_scene **out)
{
    if (!ctx)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_scene_create: ctx is NULL");
    brt__clear_error(ctx);
    if (!out)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "brt_scene_create: out is NULL");
    *out = NULL;
    return scene_create(ctx, "brt_scene_create", curves, ends, count, BRT_BUILD_QUALITY_DEFAULT,
                        out);
}

brt_status brt_scene_create_desc(brt_context *ctx, const brt_scene_desc *desc, brt_scene **out)
{
    if (!ctx)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_scene_create_desc: ctx is NULL");
    brt__clear_error(ctx);
    if (!out || !desc)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "brt_scene_create_desc: %s is NULL",
                         !out ? "out" : "desc");
    *out = NULL;
    return scene_create(ctx, "brt_scene_create_desc", desc->curves, desc->ends, desc->count,
                        desc->quality, out);
}

brt_status brt_scene_get_bvh(const brt_scene *scene, const brt_bvh_node **nodes,
                             const uint32_t **order, brt_bvh_info *info)
{
    if (!scene)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_scene_get_bvh: scene is NULL");
    if (nodes)
        *nodes = scene->bvh.nodes;
    if (order)
        *order = scene->bvh.order;
    if (info)
        *info = scene->bvh.info;
    return BRT_OK;
}

/* Grows a scene buffer to `bytes`. */
static brt_status ensure(brt_context *ctx, cl_mem *buf, size_t *cap, size_t bytes, cl_mem_flags f)
{
    if (*cap >= bytes)
        return BRT_OK;
    brt_status st = brt__check_alloc(ctx, "a query buffer", bytes, bytes);
    if (st != BRT_OK)
        return st;
    if (*buf)
        clReleaseMemObject(*buf);
    *buf = NULL;
    *cap = 0;
    cl_int err = CL_SUCCESS;
    *buf = clCreateBuffer(ctx->cl, f, bytes, NULL, &err);
    BRT_TRY_CL(ctx, err);
    *cap = bytes;
    return BRT_OK;
}

static brt_status set_scene_args(brt_scene *sc, cl_kernel k)
{
    brt_context *ctx = sc->ctx;
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_CURVES, sizeof(cl_mem), &sc->curves));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_ENDS, sizeof(cl_mem), &sc->ends));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_IDS, sizeof(cl_mem), &sc->ids));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_NODES, sizeof(cl_mem), &sc->nodes));
    return BRT_OK;
}

/* Checks what every scene query shares: the scene, the method and the caps. */
static brt_status check_query(brt_scene *scene, const char *fn, brt_method method, int want,
                              unsigned caps)
{
    if (!scene)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "%s: scene is NULL", fn);
    brt__clear_error(scene->ctx);
    brt_status st = brt__check_method(scene->ctx, fn, method, want);
    if (st == BRT_OK && want == BRT_SEMANTICS_SURFACE)
        st = brt__check_caps(scene->ctx, fn, caps);
    return st;
}

/* Traces rays with kernel k (trace_<method>), hit_bytes a ray read back into hits. */
static brt_status trace(brt_scene *scene, const char *fn, cl_kernel k, brt_query query,
                        const brt_ray *rays, void *hits, size_t hit_bytes, uint32_t count,
                        double *kernel_ns)
{
    brt_context *ctx = scene->ctx;
    if (!rays || !hits || count == 0)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "%s: %s", fn,
                         !rays ? "rays is NULL" : !hits ? "hits is NULL" : "count is 0");
    if (query != BRT_QUERY_CLOSEST && query != BRT_QUERY_ANY)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "%s: unknown query %d", fn, (int)query);
    brt_status st = brt__validate_rays(ctx, fn, rays, count);
    if (st != BRT_OK)
        return st;
    st = ensure(ctx, &scene->rays, &scene->ray_capacity, (size_t)count * sizeof(brt_ray),
                CL_MEM_READ_ONLY);
    if (st == BRT_OK)
        st = ensure(ctx, &scene->hits, &scene->hit_capacity, (size_t)count * hit_bytes,
                    CL_MEM_WRITE_ONLY);
    if (st == BRT_OK)
        st = set_scene_args(scene, k);
    if (st != BRT_OK)
        return st;
    const cl_uint n = count, any = query == BRT_QUERY_ANY;
    BRT_TRY_CL(ctx, clEnqueueWriteBuffer(ctx->queue, scene->rays, CL_FALSE, 0,
                                         (size_t)count * sizeof(brt_ray), rays, 0, NULL, NULL));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_INPUT, sizeof(cl_mem), &scene->rays));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_HITS, sizeof(cl_mem), &scene->hits));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_COUNT, sizeof n, &n));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_EXTRA, sizeof any, &any));
    /* In work-groups of BRT_GROUP_SIZE where the device allows: small groups of neighbouring
     * rays keep a CPU device's per-group private memory in cache (PoCL chose 4096-item groups,
     * whose traversal stacks alone are 3 MB) and a GPU's warps coherent. */
    return brt__launch(ctx, k, count, BRT_GROUP_SIZE, scene->hits, (size_t)count * hit_bytes, hits,
                       NULL, kernel_ns);
}

brt_status brt_scene_intersect(brt_scene *scene, brt_method method, brt_query query,
                               const brt_ray *rays, brt_hit *hits, uint32_t count,
                               double *kernel_ns)
{
    static const char fn[] = "brt_scene_intersect";
    brt_status st = check_query(scene, fn, method, BRT_SEMANTICS_DISTANCE, 0);
    if (st != BRT_OK)
        return st;
    return trace(scene, fn, scene->ctx->trace[method], query, rays, hits, sizeof *hits, count,
                 kernel_ns);
}

brt_status brt_scene_intersect_surface(brt_scene *scene, brt_method method, unsigned caps,
                                       brt_query query, const brt_ray *rays,
                                       brt_surface_hit *hits, uint32_t count, double *kernel_ns)
{
    static const char fn[] = "brt_scene_intersect_surface";
    brt_status st = check_query(scene, fn, method, BRT_SEMANTICS_SURFACE, caps);
    if (st != BRT_OK)
        return st;
    cl_kernel k = scene->ctx->trace[method];
    const cl_uint c = caps;
    BRT_TRY_CL(scene->ctx, clSetKernelArg(k, BRT_SCENE_ARG_CAPS, sizeof c, &c));
    return trace(scene, fn, k, query, rays, hits, sizeof *hits, count, kernel_ns);
}

brt_status brt_camera_look_at(brt_camera *cam, const float eye[3], const float look[3],
                              const float up[3], float fov_y_deg, uint32_t width, uint32_t height)
{
    if (!cam || !eye || !look || !up)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_camera_look_at: NULL argument");
    /* Non-finite vectors first: the tests below would take them for a degenerate view. */
    const float *const vecs[3] = {eye, look, up};
    for (int v = 0; v < 3; ++v)
        for (int k = 0; k < 3; ++k)
            if (!isfinite(vecs[v][k]))
                return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_camera_look_at: %s.%c is %s",
                                 (const char *[]){"eye", "look", "up"}[v], "xyz"[k],
                                 isnan(vecs[v][k]) ? "NaN" : "infinite");
    if (width == 0 || height == 0)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_camera_look_at: image size %ux%u",
                         width, height);
    if (!(fov_y_deg > 0 && fov_y_deg < 180))
        return brt__fail(NULL, BRT_ERR_INVALID_ARG,
                         "brt_camera_look_at: fov %g degrees, expected (0, 180)",
                         (double)fov_y_deg);
    double f[3], u[3], r[3], n = 0, m = 0;
    for (int k = 0; k < 3; ++k) {
        f[k] = (double)look[k] - eye[k];
        n += f[k] * f[k];
    }
    if (!(n > 0))
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_camera_look_at: eye == look");
    for (int k = 0; k < 3; ++k)
        f[k] /= sqrt(n);
    /* right = f x up, true up = right x f */
    r[0] = f[1] * up[2] - f[2] * up[1];
    r[1] = f[2] * up[0] - f[0] * up[2];
    r[2] = f[0] * up[1] - f[1] * up[0];
    for (int k = 0; k < 3; ++k)
        m += r[k] * r[k];
    if (!(m > 1e-20))
        return brt__fail(NULL, BRT_ERR_INVALID_ARG,
                         "brt_camera_look_at: up is parallel to the view direction");
    for (int k = 0; k < 3; ++k)
        r[k] /= sqrt(m);
    u[0] = r[1] * f[2] - r[2] * f[1];
    u[1] = r[2] * f[0] - r[0] * f[2];
    u[2] = r[0] * f[1] - r[1] * f[0];
    const double h = 2 * tan(fov_y_deg * 3.14159265358979323846 / 360), px = h / height;
    const double w = px * width;
    memset(cam, 0, sizeof *cam);
    cam->org_x = eye[0];
    cam->org_y = eye[1];
    cam->org_z = eye[2];
    cam->tmax = INFINITY;
    /* The image plane at distance 1: top-left corner, then one pixel right and one down. */
    cam->dir00_x = (float)(f[0] - r[0] * w / 2 + u[0] * h / 2);
    cam->dir00_y = (float)(f[1] - r[1] * w / 2 + u[1] * h / 2);
    cam->dir00_z = (float)(f[2] - r[2] * w / 2 + u[2] * h / 2);
    cam->du_x = (float)(r[0] * px);
    cam->du_y = (float)(r[1] * px);
    cam->du_z = (float)(r[2] * px);
    cam->dv_x = (float)(-u[0] * px);
    cam->dv_y = (float)(-u[1] * px);
    cam->dv_z = (float)(-u[2] * px);
    return BRT_OK;
}

brt_status brt_camera_rays(brt_context *ctx, const brt_camera *cam, uint32_t width,
                           uint32_t height, brt_ray *rays)
{
    if (!ctx)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_camera_rays: ctx is NULL");
    brt__clear_error(ctx);
    if (!cam || !rays)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "brt_camera_rays: NULL argument");
    if (width == 0 || height == 0 || (uint64_t)width * height > UINT32_MAX)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "brt_camera_rays: image size %ux%u: %s", width,
                         height,
                         width == 0 || height == 0 ? "a side is 0" : "more than 2^32 - 1 pixels");
    brt_status st = brt__validate_camera(ctx, "brt_camera_rays", cam, width, height);
    if (st != BRT_OK)
        return st;
    const size_t n = (size_t)width * height;
    st = brt__check_alloc(ctx, "brt_camera_rays: the rays", n * sizeof(brt_ray),
                          n * sizeof(brt_ray));
    if (st != BRT_OK)
        return st;
    cl_int err = CL_SUCCESS;
    cl_mem out = clCreateBuffer(ctx->cl, CL_MEM_WRITE_ONLY, n * sizeof(brt_ray), NULL, &err);
    BRT_TRY_CL(ctx, err);
    cl_kernel k = ctx->camera_rays;
    const cl_uint w = width, h = height;
    err = clSetKernelArg(k, 0, sizeof *cam, cam);
    if (err == CL_SUCCESS)
        err = clSetKernelArg(k, 1, sizeof out, &out);
    if (err == CL_SUCCESS)
        err = clSetKernelArg(k, 2, sizeof w, &w);
    if (err == CL_SUCCESS)
        err = clSetKernelArg(k, 3, sizeof h, &h);
    if (err != CL_SUCCESS) {
        clReleaseMemObject(out);
        BRT_TRY_CL(ctx, err);
    }
    st = brt__launch(ctx, k, n, 0, out, n * sizeof(brt_ray), rays, NULL, NULL);
    clReleaseMemObject(out);
    return st;
}

/* Work-groups a render launches per compute unit: each takes tile after tile from the shared
 * counter (kernels/entry.cl), so that a few a unit keep every unit busy to the last tile. The
 * number is not critical: any few a unit balance the tiles alike. */
#define BRT_RENDER_GROUPS_PER_UNIT 16

/* Renders width x height camera rays with kernel k (render_<method>; caps for the surface
 * semantics, 0 for the distance one). */
static brt_status render(brt_scene *scene, const char *fn, cl_kernel k, unsigned caps,
                         const brt_camera *cam, uint32_t width, uint32_t height, void *hits,
                         size_t hit_bytes, double *kernel_ns)
{
    brt_context *ctx = scene->ctx;
    if (!cam || !hits)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "%s: NULL argument", fn);
    /* The kernels number the pixels of the image padded to whole tiles in 32 bits. The padded
     * sides are taken in 64 bits and their product is compared by a division, which cannot
     * wrap. */
    const uint64_t pw = (uint64_t)width + BRT_RENDER_TILE, ph = (uint64_t)height + BRT_RENDER_TILE;
    if (width == 0 || height == 0)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "%s: image size %ux%u: a side is 0", fn, width,
                         height);
    if (pw > UINT32_MAX / ph)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG,
                         "%s: image size %ux%u: too large, (width + %d) * (height + %d) must be "
                         "below 2^32 (the pixels of whole tiles)",
                         fn, width, height, BRT_RENDER_TILE, BRT_RENDER_TILE);
    brt_status st = brt__validate_camera(ctx, fn, cam, width, height);
    if (st != BRT_OK)
        return st;
    const size_t n = (size_t)width * height;
    st = ensure(ctx, &scene->hits, &scene->hit_capacity, n * hit_bytes, CL_MEM_WRITE_ONLY);
    if (st == BRT_OK)
        st = set_scene_args(scene, k);
    if (st != BRT_OK)
        return st;
    if (ctx->work_unsure) {
        const cl_uint zero[2] = {0u, 0u};
        BRT_TRY_CL(ctx, clEnqueueWriteBuffer(ctx->queue, ctx->work, CL_TRUE, 0, sizeof zero, zero,
                                             0, NULL, NULL));
        ctx->work_unsure = 0;
    }
    const cl_uint w = width, h = height, c = caps;
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_INPUT, sizeof *cam, cam));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_HITS, sizeof(cl_mem), &scene->hits));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_COUNT, sizeof w, &w));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_EXTRA, sizeof h, &h));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_CAPS, sizeof c, &c));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_SCENE_ARG_WORK, sizeof(cl_mem), &ctx->work));
    /* A work-group of BRT_GROUP_SIZE items a tile, as many as the tiles up to a few a compute
     * unit. */
    const size_t tiles = (size_t)((width + BRT_RENDER_TILE - 1) / BRT_RENDER_TILE) *
                         ((height + BRT_RENDER_TILE - 1) / BRT_RENDER_TILE);
    const size_t most = (size_t)(ctx->info.compute_units ? ctx->info.compute_units : 1) *
                        BRT_RENDER_GROUPS_PER_UNIT;
    st = brt__launch(ctx, k, (tiles < most ? tiles : most) * BRT_GROUP_SIZE, BRT_GROUP_SIZE,
                     scene->hits, n * hit_bytes, hits, NULL, kernel_ns);
    if (st != BRT_OK)
        ctx->work_unsure = 1;
    return st;
}

brt_status brt_scene_render(brt_scene *scene, brt_method method, const brt_camera *cam,
                            uint32_t width, uint32_t height, brt_hit *hits, double *kernel_ns)
{
    static const char fn[] = "brt_scene_render";
    brt_status st = check_query(scene, fn, method, BRT_SEMANTICS_DISTANCE, 0);
    if (st != BRT_OK)
        return st;
    return render(scene, fn, scene->ctx->render[method], 0u, cam, width, height, hits, sizeof *hits,
                  kernel_ns);
}

brt_status brt_scene_render_surface(brt_scene *scene, brt_method method, unsigned caps,
                                    const brt_camera *cam, uint32_t width, uint32_t height,
                                    brt_surface_hit *hits, double *kernel_ns)
{
    static const char fn[] = "brt_scene_render_surface";
    brt_status st = check_query(scene, fn, method, BRT_SEMANTICS_SURFACE, caps);
    if (st != BRT_OK)
        return st;
    return render(scene, fn, scene->ctx->render[method], caps, cam, width, height, hits,
                  sizeof *hits, kernel_ns);
}
