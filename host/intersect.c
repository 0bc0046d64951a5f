/* intersect.c - argument binding, upload, enqueue and read-back of the per-pair kernels. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

/* Bytes of one pair's hit, whichever the semantics: the buffers serve both. */
#define HIT_BYTES (sizeof(brt_surface_hit) > sizeof(brt_pair_hit) ? sizeof(brt_surface_hit) \
                                                                   : sizeof(brt_pair_hit))

/* Grows the pair buffers to hold `count` pairs; keeps them when they already do. */
static brt_status ensure_capacity(brt_context *ctx, const char *fn, size_t count)
{
    if (ctx->capacity >= count)
        return BRT_OK;
    const size_t per = sizeof(brt_ray) + sizeof(brt_curve) + HIT_BYTES;
    char what[96];
    snprintf(what, sizeof what, "%s: the pair curves", fn);
    brt_status st = brt__check_alloc(ctx, what, count * sizeof(brt_curve), count * per);
    if (st != BRT_OK)
        return st;
    brt__release_pair_buffers(ctx);
    ctx->staging = malloc(count * HIT_BYTES);
    if (!ctx->staging)
        return brt__fail(ctx, BRT_ERR_OUT_OF_MEMORY, "%s: %zu bytes of host memory", fn,
                         count * HIT_BYTES);
    cl_int err = CL_SUCCESS;
    ctx->rays = clCreateBuffer(ctx->cl, CL_MEM_READ_ONLY, count * sizeof(brt_ray), NULL, &err);
    BRT_TRY_CL(ctx, err);
    ctx->curves = clCreateBuffer(ctx->cl, CL_MEM_READ_ONLY, count * sizeof(brt_curve), NULL, &err);
    BRT_TRY_CL(ctx, err);
    ctx->hits = clCreateBuffer(ctx->cl, CL_MEM_WRITE_ONLY, count * HIT_BYTES, NULL, &err);
    BRT_TRY_CL(ctx, err);
    ctx->capacity = count;
    return BRT_OK;
}

/* Checks the arguments both pair calls share, the pairs themselves last (the input contract);
 * `want` is the semantics the call computes, and caps are checked for the surface one. */
static brt_status check_pairs(brt_context *ctx, const char *fn, brt_method method, int want,
                              unsigned caps, const brt_ray *rays, const brt_curve *curves,
                              const void *hits, uint32_t count)
{
    if (!ctx)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "%s: ctx is NULL", fn);
    brt__clear_error(ctx);
    if (!rays || !curves || !hits)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "%s: %s is NULL", fn,
                         !rays ? "rays" : !curves ? "curves" : "hits");
    if (count == 0)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "%s: count is 0", fn);
    brt_status st = brt__check_method(ctx, fn, method, want);
    if (st == BRT_OK && want == BRT_SEMANTICS_SURFACE)
        st = brt__check_caps(ctx, fn, caps);
    if (st == BRT_OK)
        st = brt__validate_pairs(ctx, fn, rays, curves, count);
    return st;
}

/* Uploads, runs the method's pairs kernel (its hit and count arguments and any extra set here;
 * BRT_LANES pairs a work-item for the methods of the lanes' cull), reads `hit_bytes` a pair back
 * into `hits`. */
static brt_status run_pairs(brt_context *ctx, brt_method method, const brt_ray *rays,
                            const brt_curve *curves, void *hits, size_t hit_bytes, uint32_t count,
                            double *kernel_ns)
{
    cl_kernel k = ctx->pairs[method];
    const size_t per = brt__pairs_per_item(ctx, method);
    const cl_uint n = count;
    BRT_TRY_CL(ctx, clEnqueueWriteBuffer(ctx->queue, ctx->rays, CL_FALSE, 0,
                                         (size_t)count * sizeof(brt_ray), rays, 0, NULL, NULL));
    BRT_TRY_CL(ctx, clEnqueueWriteBuffer(ctx->queue, ctx->curves, CL_FALSE, 0,
                                         (size_t)count * sizeof(brt_curve), curves, 0, NULL, NULL));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_PAIRS_ARG_RAYS, sizeof(cl_mem), &ctx->rays));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_PAIRS_ARG_CURVES, sizeof(cl_mem), &ctx->curves));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_PAIRS_ARG_HITS, sizeof(cl_mem), &ctx->hits));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_PAIRS_ARG_COUNT, sizeof(cl_uint), &n));
    /* The lanes' kernels in work-groups of BRT_GROUP_SIZE: PoCL keeps their private arrays
     * once a work-item of the group, on its thread's stack, which the size it would choose
     * itself overflows. */
    return brt__launch(ctx, k, ((size_t)count + per - 1) / per, per > 1 ? BRT_GROUP_SIZE : 0,
                       ctx->hits, (size_t)count * hit_bytes, hits, ctx->staging, kernel_ns);
}

brt_status brt_intersect_pairs(brt_context *ctx,
                               brt_method method,
                               const brt_ray *rays,
                               const brt_curve *curves,
                               brt_pair_hit *hits,
                               uint32_t count,
                               double *kernel_ns)
{
    static const char fn[] = "brt_intersect_pairs";
    brt_status st =
        check_pairs(ctx, fn, method, BRT_SEMANTICS_DISTANCE, 0u, rays, curves, hits, count);
    if (st == BRT_OK)
        st = ensure_capacity(ctx, fn, count);
    if (st != BRT_OK)
        return st;
    return run_pairs(ctx, method, rays, curves, hits, sizeof *hits, count, kernel_ns);
}

brt_status brt_intersect_pairs_surface(brt_context *ctx,
                                       brt_method method,
                                       unsigned caps,
                                       const brt_ray *rays,
                                       const brt_curve *curves,
                                       brt_surface_hit *hits,
                                       uint32_t count,
                                       double *kernel_ns)
{
    static const char fn[] = "brt_intersect_pairs_surface";
    brt_status st =
        check_pairs(ctx, fn, method, BRT_SEMANTICS_SURFACE, caps, rays, curves, hits, count);
    if (st == BRT_OK)
        st = ensure_capacity(ctx, fn, count);
    if (st != BRT_OK)
        return st;
    cl_kernel k = ctx->pairs[method];
    const cl_uint c = caps;
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_PAIRS_ARG_CAPS, sizeof c, &c));
    return run_pairs(ctx, method, rays, curves, hits, sizeof *hits, count, kernel_ns);
}
