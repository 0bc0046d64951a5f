/* intersect.c - argument binding, upload, enqueue and read-back of the per-pair kernels. */
#include <stdlib.h>
#include <string.h>

#include "internal.h"

/* Grows the pair buffers to hold `count` pairs; keeps them when they already do. */
static brt_status ensure_capacity(brt_context *ctx, size_t count)
{
    if (ctx->capacity >= count)
        return BRT_OK;
    const size_t per = sizeof(brt_ray) + sizeof(brt_curve) + sizeof(brt_pair_hit);
    brt_status st = brt__check_alloc(ctx, "brt_intersect_pairs: the pair curves",
                                     count * sizeof(brt_curve), count * per);
    if (st != BRT_OK)
        return st;
    brt__release_pair_buffers(ctx);
    ctx->staging = malloc(count * sizeof(brt_pair_hit));
    if (!ctx->staging)
        return brt__fail(ctx, BRT_ERR_OUT_OF_MEMORY, "brt_intersect_pairs: %zu bytes of host memory",
                         count * sizeof(brt_pair_hit));
    cl_int err = CL_SUCCESS;
    ctx->rays = clCreateBuffer(ctx->cl, CL_MEM_READ_ONLY, count * sizeof(brt_ray), NULL, &err);
    BRT_TRY_CL(ctx, err);
    ctx->curves = clCreateBuffer(ctx->cl, CL_MEM_READ_ONLY, count * sizeof(brt_curve), NULL, &err);
    BRT_TRY_CL(ctx, err);
    ctx->hits = clCreateBuffer(ctx->cl, CL_MEM_WRITE_ONLY, count * sizeof(brt_pair_hit), NULL, &err);
    BRT_TRY_CL(ctx, err);
    ctx->capacity = count;
    return BRT_OK;
}

brt_status brt_intersect_pairs(brt_context *ctx,
                               brt_method method,
                               const brt_ray *rays,
                               const brt_curve *curves,
                               brt_pair_hit *hits,
                               uint32_t count,
                               double *kernel_ns)
{
    if (!ctx)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_intersect_pairs: ctx is NULL");
    brt__clear_error(ctx);
    if (!rays || !curves || !hits)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "brt_intersect_pairs: %s is NULL",
                         !rays ? "rays" : !curves ? "curves" : "hits");
    if (count == 0)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "brt_intersect_pairs: count is 0");
    if ((unsigned)method >= BRT_METHOD_COUNT)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "brt_intersect_pairs: unknown method %d",
                         (int)method);
    brt_status st = ensure_capacity(ctx, count);
    if (st != BRT_OK)
        return st;

    cl_kernel k = ctx->pairs[method];
    const cl_uint n = count;
    BRT_TRY_CL(ctx, clEnqueueWriteBuffer(ctx->queue, ctx->rays, CL_FALSE, 0,
                                         (size_t)count * sizeof(brt_ray), rays, 0, NULL, NULL));
    BRT_TRY_CL(ctx, clEnqueueWriteBuffer(ctx->queue, ctx->curves, CL_FALSE, 0,
                                         (size_t)count * sizeof(brt_curve), curves, 0, NULL, NULL));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_PAIRS_ARG_RAYS, sizeof(cl_mem), &ctx->rays));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_PAIRS_ARG_CURVES, sizeof(cl_mem), &ctx->curves));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_PAIRS_ARG_HITS, sizeof(cl_mem), &ctx->hits));
    BRT_TRY_CL(ctx, clSetKernelArg(k, BRT_PAIRS_ARG_COUNT, sizeof(cl_uint), &n));
    const size_t global = count;
    cl_event ev = NULL;
    BRT_TRY_CL(ctx, clEnqueueNDRangeKernel(ctx->queue, k, 1, NULL, &global, NULL, 0, NULL, &ev));
    cl_int err = clEnqueueReadBuffer(ctx->queue, ctx->hits, CL_TRUE, 0,
                                     (size_t)count * sizeof(brt_pair_hit), ctx->staging, 0, NULL,
                                     NULL);
    if (err == CL_SUCCESS && kernel_ns) {
        cl_ulong start = 0, end = 0;
        err = clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_START, sizeof start, &start, NULL);
        if (err == CL_SUCCESS)
            err = clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_END, sizeof end, &end, NULL);
        if (err == CL_SUCCESS)
            *kernel_ns = (double)(end - start);
    }
    clReleaseEvent(ev);
    BRT_TRY_CL(ctx, err);
    memcpy(hits, ctx->staging, (size_t)count * sizeof(brt_pair_hit));
    return BRT_OK;
}
