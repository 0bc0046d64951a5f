/* error.c - status names, OpenCL error names and the per-context / per-thread detail message:
 * the single list of strings. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "internal.h"

static _Thread_local char thread_err[BRT__ERR_CAP];

static char *err_buf(brt_context *ctx)
{
    return ctx ? ctx->err : thread_err;
}

brt_status brt__fail(brt_context *ctx, brt_status status, const char *fmt, ...)
{
    char *buf = err_buf(ctx);
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(buf, BRT__ERR_CAP, fmt, ap);
    va_end(ap);
    if (n >= BRT__ERR_CAP)
        memcpy(buf + BRT__ERR_CAP - 16, "... (cut)", 10);
    return status;
}

void brt__append_error(brt_context *ctx, const char *text)
{
    char *buf = err_buf(ctx);
    size_t used = strlen(buf);
    if (used + 1 < BRT__ERR_CAP)
        snprintf(buf + used, BRT__ERR_CAP - used, "%s", text);
}

void brt__clear_error(brt_context *ctx)
{
    err_buf(ctx)[0] = '\0';
}

const char *brt_last_error(const brt_context *ctx)
{
    return ctx ? ctx->err : thread_err;
}

const char *brt_status_string(brt_status status)
{
    switch (status) {
    case BRT_OK:
        return "BRT_OK";
    case BRT_ERR_INVALID_ARG:
        return "BRT_ERR_INVALID_ARG";
    case BRT_ERR_OUT_OF_MEMORY:
        return "BRT_ERR_OUT_OF_MEMORY";
    case BRT_ERR_NO_DEVICE:
        return "BRT_ERR_NO_DEVICE";
    case BRT_ERR_BUILD:
        return "BRT_ERR_BUILD";
    case BRT_ERR_OPENCL:
        return "BRT_ERR_OPENCL";
    }
    return "BRT_ERR_UNKNOWN";
}

unsigned brt_version_number(void)
{
    return BRT_VERSION_NUMBER;
}

const char *brt_version_string(void)
{
    return BRT_VERSION_STRING;
}

double brt__now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

const char *brt__cl_error_name(cl_int err)
{
    switch (err) {
#define BRT_CL_ERR(name)                                                                           \
    case name:                                                                                     \
        return #name;
        BRT_CL_ERR(CL_SUCCESS)
        BRT_CL_ERR(CL_DEVICE_NOT_FOUND)
        BRT_CL_ERR(CL_DEVICE_NOT_AVAILABLE)
        BRT_CL_ERR(CL_COMPILER_NOT_AVAILABLE)
        BRT_CL_ERR(CL_MEM_OBJECT_ALLOCATION_FAILURE)
        BRT_CL_ERR(CL_OUT_OF_RESOURCES)
        BRT_CL_ERR(CL_OUT_OF_HOST_MEMORY)
        BRT_CL_ERR(CL_PROFILING_INFO_NOT_AVAILABLE)
        BRT_CL_ERR(CL_MEM_COPY_OVERLAP)
        BRT_CL_ERR(CL_IMAGE_FORMAT_MISMATCH)
        BRT_CL_ERR(CL_IMAGE_FORMAT_NOT_SUPPORTED)
        BRT_CL_ERR(CL_BUILD_PROGRAM_FAILURE)
        BRT_CL_ERR(CL_MAP_FAILURE)
        BRT_CL_ERR(CL_MISALIGNED_SUB_BUFFER_OFFSET)
        BRT_CL_ERR(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
        BRT_CL_ERR(CL_COMPILE_PROGRAM_FAILURE)
        BRT_CL_ERR(CL_LINKER_NOT_AVAILABLE)
        BRT_CL_ERR(CL_LINK_PROGRAM_FAILURE)
        BRT_CL_ERR(CL_DEVICE_PARTITION_FAILED)
        BRT_CL_ERR(CL_KERNEL_ARG_INFO_NOT_AVAILABLE)
        BRT_CL_ERR(CL_INVALID_VALUE)
        BRT_CL_ERR(CL_INVALID_DEVICE_TYPE)
        BRT_CL_ERR(CL_INVALID_PLATFORM)
        BRT_CL_ERR(CL_INVALID_DEVICE)
        BRT_CL_ERR(CL_INVALID_CONTEXT)
        BRT_CL_ERR(CL_INVALID_QUEUE_PROPERTIES)
        BRT_CL_ERR(CL_INVALID_COMMAND_QUEUE)
        BRT_CL_ERR(CL_INVALID_HOST_PTR)
        BRT_CL_ERR(CL_INVALID_MEM_OBJECT)
        BRT_CL_ERR(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR)
        BRT_CL_ERR(CL_INVALID_IMAGE_SIZE)
        BRT_CL_ERR(CL_INVALID_SAMPLER)
        BRT_CL_ERR(CL_INVALID_BINARY)
        BRT_CL_ERR(CL_INVALID_BUILD_OPTIONS)
        BRT_CL_ERR(CL_INVALID_PROGRAM)
        BRT_CL_ERR(CL_INVALID_PROGRAM_EXECUTABLE)
        BRT_CL_ERR(CL_INVALID_KERNEL_NAME)
        BRT_CL_ERR(CL_INVALID_KERNEL_DEFINITION)
        BRT_CL_ERR(CL_INVALID_KERNEL)
        BRT_CL_ERR(CL_INVALID_ARG_INDEX)
        BRT_CL_ERR(CL_INVALID_ARG_VALUE)
        BRT_CL_ERR(CL_INVALID_ARG_SIZE)
        BRT_CL_ERR(CL_INVALID_KERNEL_ARGS)
        BRT_CL_ERR(CL_INVALID_WORK_DIMENSION)
        BRT_CL_ERR(CL_INVALID_WORK_GROUP_SIZE)
        BRT_CL_ERR(CL_INVALID_WORK_ITEM_SIZE)
        BRT_CL_ERR(CL_INVALID_GLOBAL_OFFSET)
        BRT_CL_ERR(CL_INVALID_EVENT_WAIT_LIST)
        BRT_CL_ERR(CL_INVALID_EVENT)
        BRT_CL_ERR(CL_INVALID_OPERATION)
        BRT_CL_ERR(CL_INVALID_GL_OBJECT)
        BRT_CL_ERR(CL_INVALID_BUFFER_SIZE)
        BRT_CL_ERR(CL_INVALID_MIP_LEVEL)
        BRT_CL_ERR(CL_INVALID_GLOBAL_WORK_SIZE)
        BRT_CL_ERR(CL_INVALID_PROPERTY)
        BRT_CL_ERR(CL_INVALID_IMAGE_DESCRIPTOR)
        BRT_CL_ERR(CL_INVALID_COMPILER_OPTIONS)
        BRT_CL_ERR(CL_INVALID_LINKER_OPTIONS)
        BRT_CL_ERR(CL_INVALID_DEVICE_PARTITION_COUNT)
#undef BRT_CL_ERR
    case -1001:
        return "CL_PLATFORM_NOT_FOUND_KHR";
    }
    return "unknown OpenCL error";
}
