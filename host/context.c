/* context.c - platform and device choice, OpenCL context and queue, kernels, release. */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

#include <CL/cl_ext.h> /* CL_PLATFORM_ICD_SUFFIX_KHR (cl_khr_icd) */

#define MAX_IDS 64

/* From the method table (BRT_METHOD_LIST): each method's name, BRT_SEMANTICS_*, kernels, and
 * whether its candidates go through the lanes' cull. */
#define METHOD_NAME(name, NAME, id, SEM, CULL) [id] = #name,
#define METHOD_SEMANTICS(name, NAME, id, SEM, CULL) [id] = BRT_SEMANTICS_##SEM,
#define METHOD_KERNELS(name, NAME, id, SEM, CULL)                                                  \
    [id] = {"brt_pairs_" #name, "brt_trace_" #name, "brt_render_" #name},
static const char *const method_names[BRT_METHOD_COUNT] = {BRT_METHOD_LIST(METHOD_NAME)};
static const int method_semantics[BRT_METHOD_COUNT] = {BRT_METHOD_LIST(METHOD_SEMANTICS)};
static const char *const method_kernels[BRT_METHOD_COUNT][3] = {BRT_METHOD_LIST(METHOD_KERNELS)};
#define METHOD_CULL(name, NAME, id, SEM, CULL) [id] = BRT_CULL_##CULL,
static const int method_cull[BRT_METHOD_COUNT] = {BRT_METHOD_LIST(METHOD_CULL)};

unsigned brt__pairs_per_item(const brt_context *ctx, brt_method method)
{
    return method_cull[method] ? ctx->info.lanes : 1u;
}

int brt_method_semantics(brt_method method)
{
    return (unsigned)method < BRT_METHOD_COUNT ? method_semantics[method] : -1;
}

brt_status brt__check_method(brt_context *ctx, const char *fn, brt_method method, int want)
{
    if ((unsigned)method >= BRT_METHOD_COUNT)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "%s: unknown method %d", fn, (int)method);
    if (method_semantics[method] != want)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG,
                         "%s: method '%s' computes the %s semantics; use the %s call", fn,
                         method_names[method],
                         method_semantics[method] == BRT_SEMANTICS_SURFACE ? "surface" : "distance",
                         method_semantics[method] == BRT_SEMANTICS_SURFACE ? "*_surface" : "plain");
    return BRT_OK;
}

brt_status brt__check_caps(brt_context *ctx, const char *fn, unsigned caps)
{
    if (caps >= BRT_CAPS_COUNT)
        return brt__fail(ctx, BRT_ERR_INVALID_ARG,
                         "%s: caps %u is not BRT_CAPS_OPEN, BRT_CAPS_FLAT or BRT_CAPS_SPHERE", fn,
                         caps);
    return BRT_OK;
}

const char *brt_method_name(brt_method method)
{
    if ((unsigned)method >= BRT_METHOD_COUNT)
        return NULL;
    return method_names[method];
}

brt_status brt_method_from_name(const char *name, brt_method *out)
{
    if (!name || !out)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_method_from_name: NULL argument");
    for (unsigned i = 0; i < BRT_METHOD_COUNT; ++i) {
        if (strcmp(name, method_names[i]) == 0) {
            *out = (brt_method)i;
            return BRT_OK;
        }
    }
    return brt__fail(NULL, BRT_ERR_INVALID_ARG, "unknown method '%s'", name);
}

static int is_index(const char *s)
{
    if (!*s)
        return 0;
    for (; *s; ++s)
        if (!isdigit((unsigned char)*s))
            return 0;
    return 1;
}

static int contains_nocase(const char *hay, const char *needle)
{
    size_t n = strlen(needle);
    for (; *hay; ++hay) {
        size_t i = 0;
        while (i < n && hay[i] &&
               tolower((unsigned char)hay[i]) == tolower((unsigned char)needle[i]))
            ++i;
        if (i == n)
            return 1;
    }
    return n == 0;
}

static const char *env_or(const char *value, const char *var)
{
    if (value)
        return value;
    const char *e = getenv(var);
    return (e && *e) ? e : NULL;
}

/* strncpy that always terminates and never warns about truncation, which is intended here. */
static void copy_str(char *out, size_t cap, const char *in)
{
    size_t n = strnlen(in, cap - 1);
    memcpy(out, in, n);
    out[n] = '\0';
}

/* A device string, cut to fit `cap` (CL_INVALID_VALUE would be returned for a short buffer). */
static brt_status device_string(cl_device_id dev, cl_device_info param, const char *what, char *out,
                                size_t cap)
{
    char buf[1024];
    size_t n = 0;
    cl_int err = clGetDeviceInfo(dev, param, sizeof buf, buf, &n);
    if (err != CL_SUCCESS)
        return brt__fail(NULL, BRT_ERR_OPENCL, "clGetDeviceInfo(%s): %s (%d)", what,
                         brt__cl_error_name(err), (int)err);
    buf[sizeof buf - 1] = '\0';
    copy_str(out, cap, buf);
    return BRT_OK;
}

/* Index of the entry `want` names among names[0..n): a decimal index, or the first name that
 * contains it (case-insensitive), else the first whose also[j] contains it, for each of the
 * `nalso` further tables in turn (a platform's vendor and ICD suffix; NULL for devices); with
 * want == NULL, the first name containing `prefer` (if any), else 0. On no match, records
 * "no OpenCL <what> matches ..." with the list (each name with its further ones in brackets)
 * and returns -1. */
static int pick_by_name(char (*names)[128], cl_uint n, char (*const *also)[128], int nalso,
                        const char *want, const char *const *prefer, const char *what)
{
    int pick = -1;
    if (!want) {
        pick = 0;
        int found = 0;
        for (cl_uint i = 0; prefer && i < n && !found; ++i)
            for (const char *const *p = prefer; *p && !found; ++p)
                if (contains_nocase(names[i], *p)) {
                    pick = (int)i;
                    found = 1;
                }
    } else if (is_index(want)) {
        unsigned long k = strtoul(want, NULL, 10);
        if (k < n)
            pick = (int)k;
    } else {
        for (int j = -1; j < nalso && pick < 0; ++j)
            for (cl_uint i = 0; i < n && pick < 0; ++i)
                if (contains_nocase(j < 0 ? names[i] : also[j][i], want))
                    pick = (int)i;
    }
    if (pick < 0) {
        brt__fail(NULL, BRT_ERR_NO_DEVICE, "no OpenCL %s matches '%s'; there are:", what, want);
        for (cl_uint i = 0; i < n; ++i) {
            char line[192];
            snprintf(line, sizeof line, " [%u] %s", i, names[i]);
            brt__append_error(NULL, line);
            for (int j = 0; j < nalso; ++j) {
                snprintf(line, sizeof line, "%s%s", j ? ", " : " (", also[j][i]);
                brt__append_error(NULL, line);
            }
            brt__append_error(NULL, nalso ? ");" : ";");
        }
    }
    return pick;
}

/* A platform string into out (cap 128): "" where the platform does not say. */
static void platform_string(cl_platform_id id, cl_platform_info param, char *out)
{
    out[0] = '\0';
    if (clGetPlatformInfo(id, param, 128, out, NULL) != CL_SUCCESS)
        out[0] = '\0';
    out[127] = '\0';
}

/* The platform `want` names (pick_by_name): by CL_PLATFORM_NAME, else CL_PLATFORM_VENDOR, else
 * cl_khr_icd's CL_PLATFORM_ICD_SUFFIX_KHR, so that "pocl" finds the platform named "Portable
 * Computing Language" (vendor "The pocl project", suffix "POCL"). */
static brt_status pick_platform(const char *want, cl_platform_id *out, char *name, size_t cap)
{
    cl_platform_id ids[MAX_IDS];
    cl_uint n = 0;
    cl_int err = clGetPlatformIDs(MAX_IDS, ids, &n);
    if (err == -1001 || (err == CL_SUCCESS && n == 0))
        return brt__fail(NULL, BRT_ERR_NO_DEVICE,
                         "no OpenCL platform found (clGetPlatformIDs: %s): install an OpenCL "
                         "driver, e.g. `apt-get install pocl-opencl-icd` for the CPU, and check "
                         "that /etc/OpenCL/vendors lists its .icd file",
                         brt__cl_error_name(err));
    BRT_TRY_CL(NULL, err);
    if (n > MAX_IDS)
        n = MAX_IDS;
    char names[MAX_IDS][128], vendors[MAX_IDS][128], suffixes[MAX_IDS][128];
    for (cl_uint i = 0; i < n; ++i) {
        platform_string(ids[i], CL_PLATFORM_NAME, names[i]);
        platform_string(ids[i], CL_PLATFORM_VENDOR, vendors[i]);
        platform_string(ids[i], CL_PLATFORM_ICD_SUFFIX_KHR, suffixes[i]);
    }
    static const char *const pocl[] = {"Portable Computing Language", "pocl", NULL};
    char(*const also[2])[128] = {vendors, suffixes};
    const int pick = pick_by_name(names, n, also, 2, want, pocl, "platform");
    if (pick < 0)
        return BRT_ERR_NO_DEVICE;
    *out = ids[pick];
    copy_str(name, cap, names[pick]);
    return BRT_OK;
}

static brt_status pick_device(cl_platform_id platform, const char *want, cl_device_id *out)
{
    cl_device_id ids[MAX_IDS];
    cl_uint n = 0;
    cl_int err = clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, MAX_IDS, ids, &n);
    if (err == CL_DEVICE_NOT_FOUND || (err == CL_SUCCESS && n == 0))
        return brt__fail(NULL, BRT_ERR_NO_DEVICE, "the OpenCL platform has no device");
    BRT_TRY_CL(NULL, err);
    if (n > MAX_IDS)
        n = MAX_IDS;
    char names[MAX_IDS][128];
    for (cl_uint i = 0; i < n; ++i) {
        names[i][0] = '\0';
        clGetDeviceInfo(ids[i], CL_DEVICE_NAME, sizeof names[i], names[i], NULL);
        names[i][sizeof names[i] - 1] = '\0';
    }
    const int pick = pick_by_name(names, n, NULL, 0, want, NULL, "device");
    if (pick < 0)
        return BRT_ERR_NO_DEVICE;
    *out = ids[pick];
    return BRT_OK;
}

/* OpenCL C 1.2 or later is what the kernels are written for. */
static brt_status check_device(cl_device_id dev, brt_context_info *info)
{
    char ver[128] = "";
    brt_status st = device_string(dev, CL_DEVICE_OPENCL_C_VERSION, "CL_DEVICE_OPENCL_C_VERSION",
                                  ver, sizeof ver);
    if (st != BRT_OK)
        return st;
    int major = 0, minor = 0;
    if (sscanf(ver, "OpenCL C %d.%d", &major, &minor) != 2 || major * 10 + minor < 12)
        return brt__fail(NULL, BRT_ERR_NO_DEVICE, "device '%s' supports '%s'; OpenCL C 1.2 needed",
                         info->device, ver);
    cl_bool avail = CL_FALSE;
    BRT_TRY_CL(NULL, clGetDeviceInfo(dev, CL_DEVICE_AVAILABLE, sizeof avail, &avail, NULL));
    if (!avail)
        return brt__fail(NULL, BRT_ERR_NO_DEVICE, "device '%s' is not available", info->device);
    return BRT_OK;
}

void brt__release_pair_buffers(brt_context *ctx)
{
    if (ctx->rays)
        clReleaseMemObject(ctx->rays);
    if (ctx->curves)
        clReleaseMemObject(ctx->curves);
    if (ctx->hits)
        clReleaseMemObject(ctx->hits);
    ctx->rays = ctx->curves = ctx->hits = NULL;
    free(ctx->staging);
    ctx->staging = NULL;
    ctx->capacity = 0;
}

void brt_context_release(brt_context *ctx)
{
    if (!ctx)
        return;
    brt__release_pair_buffers(ctx);
    for (unsigned i = 0; i < BRT_METHOD_COUNT; ++i) {
        if (ctx->pairs[i])
            clReleaseKernel(ctx->pairs[i]);
        if (ctx->trace[i])
            clReleaseKernel(ctx->trace[i]);
        if (ctx->render[i])
            clReleaseKernel(ctx->render[i]);
    }
    if (ctx->camera_rays)
        clReleaseKernel(ctx->camera_rays);
    if (ctx->work)
        clReleaseMemObject(ctx->work);
    if (ctx->program)
        clReleaseProgram(ctx->program);
    if (ctx->queue)
        clReleaseCommandQueue(ctx->queue);
    if (ctx->cl)
        clReleaseContext(ctx->cl);
    free(ctx);
}

static brt_status create(brt_context *ctx, const brt_context_desc *desc)
{
    brt_status st;
    const char *want_platform = env_or(desc ? desc->platform : NULL, "BRT_PLATFORM");
    const char *want_device = env_or(desc ? desc->device : NULL, "BRT_DEVICE");
    st = pick_platform(want_platform, &ctx->platform, ctx->info.platform,
                       sizeof ctx->info.platform);
    if (st != BRT_OK)
        return st;
    st = pick_device(ctx->platform, want_device, &ctx->device);
    if (st != BRT_OK)
        return st;
    brt_context_info *info = &ctx->info;
    if ((st = device_string(ctx->device, CL_DEVICE_NAME, "CL_DEVICE_NAME", info->device,
                            sizeof info->device)) != BRT_OK ||
        (st = device_string(ctx->device, CL_DRIVER_VERSION, "CL_DRIVER_VERSION", info->driver,
                            sizeof info->driver)) != BRT_OK ||
        (st = device_string(ctx->device, CL_DEVICE_VERSION, "CL_DEVICE_VERSION",
                            info->device_version, sizeof info->device_version)) != BRT_OK)
        return st;
    cl_uint cu = 0;
    BRT_TRY_CL(NULL,
               clGetDeviceInfo(ctx->device, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof cu, &cu, NULL));
    info->compute_units = cu;
    st = check_device(ctx->device, info);
    if (st != BRT_OK)
        return st;
    BRT_TRY_CL(NULL, clGetDeviceInfo(ctx->device, CL_DEVICE_MAX_MEM_ALLOC_SIZE,
                                     sizeof ctx->max_alloc, &ctx->max_alloc, NULL));
    BRT_TRY_CL(NULL, clGetDeviceInfo(ctx->device, CL_DEVICE_GLOBAL_MEM_SIZE,
                                     sizeof ctx->global_mem, &ctx->global_mem, NULL));
    /* A cap on device memory use: for sharing a device, and for testing the refusal path. */
    const char *limit = getenv("BRT_DEVICE_MEMORY_LIMIT");
    if (limit && *limit) {
        char *end = NULL;
        unsigned long long v = strtoull(limit, &end, 10);
        if (*end || v == 0)
            return brt__fail(NULL, BRT_ERR_INVALID_ARG,
                             "BRT_DEVICE_MEMORY_LIMIT '%s': expected a number of bytes", limit);
        ctx->limited = v < ctx->max_alloc || v < ctx->global_mem;
        if (v < ctx->max_alloc)
            ctx->max_alloc = v;
        if (v < ctx->global_mem)
            ctx->global_mem = v;
    }

    cl_int err = CL_SUCCESS;
    cl_context_properties props[] = {CL_CONTEXT_PLATFORM, (cl_context_properties)ctx->platform, 0};
    ctx->cl = clCreateContext(props, 1, &ctx->device, NULL, NULL, &err);
    BRT_TRY_CL(NULL, err);
    ctx->queue = clCreateCommandQueue(ctx->cl, ctx->device, CL_QUEUE_PROFILING_ENABLE, &err);
    BRT_TRY_CL(NULL, err);

    const char *cache_dir = desc ? desc->cache_dir : NULL;
    st = brt__program_build(ctx, cache_dir, desc ? desc->build_options : NULL);
    if (st != BRT_OK)
        return st;
    for (unsigned i = 0; i < BRT_METHOD_COUNT; ++i) {
        cl_kernel *slot[3] = {&ctx->pairs[i], &ctx->trace[i], &ctx->render[i]};
        for (int k = 0; k < 3; ++k) {
            *slot[k] = clCreateKernel(ctx->program, method_kernels[i][k], &err);
            BRT_TRY_CL(NULL, err);
        }
    }
    ctx->camera_rays = clCreateKernel(ctx->program, "brt_camera_rays", &err);
    BRT_TRY_CL(NULL, err);
    cl_uint zero[2] = {0u, 0u};
    ctx->work =
        clCreateBuffer(ctx->cl, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof zero, zero, &err);
    BRT_TRY_CL(NULL, err);
    return BRT_OK;
}

brt_status brt_context_create(const brt_context_desc *desc, brt_context **out)
{
    brt__clear_error(NULL);
    if (!out)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_context_create: out is NULL");
    *out = NULL;
    brt_context *ctx = calloc(1, sizeof *ctx);
    if (!ctx)
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY, "brt_context_create: out of host memory");
    brt_status st = create(ctx, desc);
    if (st != BRT_OK) {
        brt_context_release(ctx);
        return st;
    }
    *out = ctx;
    return BRT_OK;
}

brt_status brt__check_alloc(brt_context *ctx, const char *what, size_t bytes, size_t total)
{
    if (bytes > ctx->max_alloc)
        return brt__fail(ctx, BRT_ERR_OUT_OF_MEMORY,
                         "%s: %zu bytes in one buffer; the device '%s' allows %llu "
                         "(CL_DEVICE_MAX_MEM_ALLOC_SIZE%s)",
                         what, bytes, ctx->info.device, (unsigned long long)ctx->max_alloc,
                         ctx->limited ? ", lowered by BRT_DEVICE_MEMORY_LIMIT" : "");
    if (total > ctx->global_mem)
        return brt__fail(
            ctx, BRT_ERR_OUT_OF_MEMORY,
            "%s: %zu bytes in all; the device '%s' has %llu (CL_DEVICE_GLOBAL_MEM_SIZE%s)", what,
            total, ctx->info.device, (unsigned long long)ctx->global_mem,
            ctx->limited ? ", lowered by BRT_DEVICE_MEMORY_LIMIT" : "");
    return BRT_OK;
}

brt_status brt_context_get_info(const brt_context *ctx, brt_context_info *info)
{
    if (!ctx || !info)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "brt_context_get_info: NULL argument");
    *info = ctx->info;
    return BRT_OK;
}
