/* launch.c - one kernel launch over a 1-D range, its results read back and its time taken from
 * its event: the per-pair kernels (intersect.c), and the scene queries, camera rays and frames
 * (scene.c). */
#include <stdlib.h>
#include <string.h>

#include "internal.h"

brt_status brt__launch(brt_context *ctx, cl_kernel k, size_t global, size_t group, cl_mem out,
                       size_t bytes, void *dst, void *staging, double *kernel_ns)
{
    size_t most = 0;
    if (group && (clGetKernelWorkGroupInfo(k, ctx->device, CL_KERNEL_WORK_GROUP_SIZE, sizeof most,
                                           &most, NULL) != CL_SUCCESS ||
                  most < group))
        group = 0;
    if (group)
        global = (global + group - 1) / group * group;
    cl_event ev = NULL;
    BRT_TRY_CL(ctx, clEnqueueNDRangeKernel(ctx->queue, k, 1, NULL, &global, group ? &group : NULL,
                                           0, NULL, &ev));
    void *own = staging ? NULL : malloc(bytes);
    void *buf = staging ? staging : own;
    cl_int err = buf ? clEnqueueReadBuffer(ctx->queue, out, CL_TRUE, 0, bytes, buf, 0, NULL, NULL)
                     : CL_OUT_OF_HOST_MEMORY;
    cl_ulong start = 0, end = 0;
    if (err == CL_SUCCESS && kernel_ns)
        err = clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_START, sizeof start, &start, NULL);
    if (err == CL_SUCCESS && kernel_ns)
        err = clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_END, sizeof end, &end, NULL);
    clReleaseEvent(ev);
    if (err != CL_SUCCESS) {
        free(own);
        BRT_TRY_CL(ctx, err);
    }
    memcpy(dst, buf, bytes);
    free(own);
    if (kernel_ns)
        *kernel_ns = (double)(end - start);
    return BRT_OK;
}
