/* program.c - the embedded kernel source to a built cl_program, through a disk cache of program
 * binaries keyed by FNV-1a 64 over everything that changes the binary (CLBlast/Cycles style).
 * An entry carries its payload's length and CRC-64, and is checked whole before the driver sees
 * a byte of it. Runs inside brt_context_create: failures are reported on the thread's message. */
#include <errno.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "internal.h"

/* The entry format: the magic with its NUL, then the key, the payload's length and its CRC-64,
 * each a native-endian uint64, then the payload (the driver's binary). A new layout takes a new
 * magic, so that entries of another are read as absent (BRTCACHE1 had no checksum). */
#define CACHE_MAGIC "BRTCACHE2"
#define CACHE_HEADER (sizeof CACHE_MAGIC + 3 * sizeof(uint64_t))
/* Longer payloads are not ours (PoCL's binaries of these kernels are a few MB). */
#define CACHE_MAX_PAYLOAD (1u << 30)

static uint64_t fnv1a(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; ++i) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    /* A separator, so that ("ab","c") and ("a","bc") differ. */
    h ^= 0xff;
    h *= 0x100000001b3ULL;
    return h;
}

/* CRC-64/XZ (ECMA-182's polynomial, reflected; the checksum of xz files), a byte at a time from
 * a table made on each call (2 KB of work, against megabytes of payload). Unlike a hash, a CRC of
 * degree 64 detects every error confined to 64 consecutive bits, such as an overwritten word;
 * other damage goes unseen with probability 2^-64. */
static uint64_t crc64(const unsigned char *p, size_t n)
{
    uint64_t table[256];
    for (unsigned i = 0; i < 256; ++i) {
        uint64_t c = i;
        for (int b = 0; b < 8; ++b)
            c = (c >> 1) ^ (0xc96c5795d7870f42ULL & (0 - (c & 1)));
        table[i] = c;
    }
    uint64_t c = ~0ULL;
    for (size_t i = 0; i < n; ++i)
        c = table[(c ^ p[i]) & 0xff] ^ (c >> 8);
    return ~c;
}

static uint64_t cache_key(const brt_context *ctx, const char *options)
{
    char pver[256] = "";
    clGetPlatformInfo(ctx->platform, CL_PLATFORM_VERSION, sizeof pver - 1, pver, NULL);
    uint64_t h = 0xcbf29ce484222325ULL;
    h = fnv1a(h, BRT_VERSION_STRING, strlen(BRT_VERSION_STRING));
    h = fnv1a(h, brt__kernel_source, brt__kernel_source_len);
    h = fnv1a(h, options, strlen(options));
    h = fnv1a(h, pver, strlen(pver));
    h = fnv1a(h, ctx->info.device, strlen(ctx->info.device));
    h = fnv1a(h, ctx->info.device_version, strlen(ctx->info.device_version));
    h = fnv1a(h, ctx->info.driver, strlen(ctx->info.driver));
    return h;
}

/* The cache directory: the descriptor's, else $BRT_CACHE_DIR, else the XDG default; "" = none. */
static void cache_dir_path(const char *given, char *out, size_t cap)
{
    const char *env = getenv("BRT_CACHE_DIR");
    const char *xdg = getenv("XDG_CACHE_HOME");
    const char *home = getenv("HOME");
    if (given)
        snprintf(out, cap, "%s", given);
    else if (env)
        snprintf(out, cap, "%s", env);
    else if (xdg && *xdg)
        snprintf(out, cap, "%s/bezierrt", xdg);
    else if (home && *home)
        snprintf(out, cap, "%s/.cache/bezierrt", home);
    else
        out[0] = '\0';
}

static int mkdir_p(const char *path)
{
    char tmp[1024];
    if (snprintf(tmp, sizeof tmp, "%s", path) >= (int)sizeof tmp)
        return -1;
    for (char *p = tmp + 1; *p; ++p) {
        if (*p == '/') {
            *p = '\0';
            if (mkdir(tmp, 0755) != 0 && errno != EEXIST)
                return -1;
            *p = '/';
        }
    }
    if (mkdir(tmp, 0755) != 0 && errno != EEXIST)
        return -1;
    return 0;
}

/* Reads a cache entry and returns its payload, or NULL (the entry then counts as absent) unless
 * the whole file is one entry of ours for `key`: the magic, the key, a length that is exactly
 * what follows the header, and the CRC-64 of those bytes. Nothing the driver reads comes from
 * a file that fails one of these. */
static unsigned char *cache_read(const char *file, uint64_t key, size_t *len)
{
    FILE *f = fopen(file, "rb");
    if (!f)
        return NULL;
    char magic[sizeof CACHE_MAGIC];
    uint64_t k = 0, n = 0, crc = 0;
    unsigned char *bin = NULL;
    struct stat sb;
    if (fstat(fileno(f), &sb) == 0 && S_ISREG(sb.st_mode) && sb.st_size > (off_t)CACHE_HEADER &&
        fread(magic, 1, sizeof magic, f) == sizeof magic &&
        memcmp(magic, CACHE_MAGIC, sizeof magic) == 0 && fread(&k, sizeof k, 1, f) == 1 &&
        k == key && fread(&n, sizeof n, 1, f) == 1 && fread(&crc, sizeof crc, 1, f) == 1 && n > 0 &&
        n < CACHE_MAX_PAYLOAD && n == (uint64_t)sb.st_size - CACHE_HEADER) {
        bin = malloc((size_t)n);
        if (bin && (fread(bin, 1, (size_t)n, f) != (size_t)n || /* short: changed under us */
                    fgetc(f) != EOF ||                          /* grown: likewise */
                    crc64(bin, (size_t)n) != crc)) {
            free(bin);
            bin = NULL;
        }
    }
    fclose(f);
    *len = bin ? (size_t)n : 0;
    return bin;
}

/* Writes an entry to a temporary file and renames it into place, so that a crash or a full disk
 * never leaves half an entry (and a reader never sees one). The temporary's name is the
 * process's and a counter's, so that two contexts built at once, in two processes or two
 * threads, never write the same file. Failure is not an error: the program is built either
 * way. */
static void cache_write(const char *dir, const char *file, uint64_t key, const unsigned char *bin,
                        size_t len)
{
    static atomic_uint serial;
    if (len == 0 || len >= CACHE_MAX_PAYLOAD || mkdir_p(dir) != 0)
        return;
    char tmp[1200];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld.%u", file, (long)getpid(),
                 atomic_fetch_add(&serial, 1u)) >= (int)sizeof tmp)
        return;
    FILE *f = fopen(tmp, "wb");
    if (!f)
        return;
    const uint64_t n = len, crc = crc64(bin, len);
    int ok = fwrite(CACHE_MAGIC, 1, sizeof CACHE_MAGIC, f) == sizeof CACHE_MAGIC &&
             fwrite(&key, sizeof key, 1, f) == 1 && fwrite(&n, sizeof n, 1, f) == 1 &&
             fwrite(&crc, sizeof crc, 1, f) == 1 && fwrite(bin, 1, len, f) == len;
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, file) != 0)
        remove(tmp);
}

static char *build_log(const brt_context *ctx, cl_program prog)
{
    size_t n = 0;
    if (clGetProgramBuildInfo(prog, ctx->device, CL_PROGRAM_BUILD_LOG, 0, NULL, &n) != CL_SUCCESS)
        return NULL;
    char *log = malloc(n + 1);
    if (!log)
        return NULL;
    if (clGetProgramBuildInfo(prog, ctx->device, CL_PROGRAM_BUILD_LOG, n, log, NULL) != CL_SUCCESS)
        n = 0;
    log[n] = '\0';
    return log;
}

/* clBuildProgram, with the log read every time (printed with BRT_VERBOSE=1). */
static cl_int build(const brt_context *ctx, cl_program prog, const char *options, char **log)
{
    cl_int err = clBuildProgram(prog, 1, &ctx->device, options, NULL, NULL);
    *log = build_log(ctx, prog);
    const char *verbose = getenv("BRT_VERBOSE");
    if (verbose && *verbose == '1' && *log && **log)
        fprintf(stderr, "bezierrt: build log (%s):\n%s\n", options, *log);
    return err;
}

static cl_program from_binary(const brt_context *ctx, const unsigned char *bin, size_t len,
                              const char *options)
{
    cl_int err = CL_SUCCESS, status = CL_SUCCESS;
    cl_program prog =
        clCreateProgramWithBinary(ctx->cl, 1, &ctx->device, &len, &bin, &status, &err);
    if (err != CL_SUCCESS || status != CL_SUCCESS) {
        if (prog)
            clReleaseProgram(prog);
        return NULL;
    }
    char *log = NULL;
    err = build(ctx, prog, options, &log);
    free(log);
    if (err != CL_SUCCESS) {
        clReleaseProgram(prog);
        return NULL;
    }
    return prog;
}

static unsigned char *program_binary(cl_program prog, size_t *len)
{
    size_t n = 0;
    if (clGetProgramInfo(prog, CL_PROGRAM_BINARY_SIZES, sizeof n, &n, NULL) != CL_SUCCESS || !n)
        return NULL;
    unsigned char *bin = malloc(n);
    if (!bin)
        return NULL;
    if (clGetProgramInfo(prog, CL_PROGRAM_BINARIES, sizeof bin, &bin, NULL) != CL_SUCCESS) {
        free(bin);
        return NULL;
    }
    *len = n;
    return bin;
}

/* The library's own options for the device, into buf: -DBRT_POCL_CPU=1 on PoCL's CPU devices,
 * whose compiler is clang (kernels/bvh.cl then prefetches at a traversal push, BRT_PREFETCH), and
 * -DBRT_LANES=W, the lanes of the exact cull (kernels/lanes.cl): on a CPU device its native float
 * vector width (8 with AVX, 4 with SSE), capped at 8; 1 (the scalar code alone) elsewhere, where
 * a work-item is one lane of the hardware already. BRT_LANES in the environment (1, 4 or 8)
 * overrides it; ctx->info.lanes records the choice. */
static brt_status own_options(brt_context *ctx, char *buf, size_t cap)
{
    cl_device_type type = 0;
    cl_uint width = 1;
    if (clGetDeviceInfo(ctx->device, CL_DEVICE_TYPE, sizeof type, &type, NULL) != CL_SUCCESS)
        type = 0;
    const int pocl_cpu =
        (type & CL_DEVICE_TYPE_CPU) && strstr(ctx->info.platform, "Portable Computing Language");
    unsigned lanes = 1;
    if ((type & CL_DEVICE_TYPE_CPU) &&
        clGetDeviceInfo(ctx->device, CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT, sizeof width, &width,
                        NULL) == CL_SUCCESS)
        lanes = width >= 8 ? 8 : width >= 4 ? 4 : 1;
    const char *env = getenv("BRT_LANES");
    if (env && *env) {
        if (strcmp(env, "1") && strcmp(env, "4") && strcmp(env, "8"))
            return brt__fail(NULL, BRT_ERR_INVALID_ARG,
                             "BRT_LANES '%s': expected 1, 4 or 8 (the lanes of the cull)", env);
        lanes = (unsigned)atoi(env);
    }
    ctx->info.lanes = lanes;
    snprintf(buf, cap, "%s -DBRT_LANES=%u", pocl_cpu ? " -DBRT_POCL_CPU=1" : "", lanes);
    return BRT_OK;
}

/* Whether build options define BRT_LANES itself (-DBRT_LANES or -D BRT_LANES, not a longer name
 * such as BRT_LANES_HALVINGS): the host must know the lanes its pairs kernels take, so they come
 * from $BRT_LANES only. */
static int defines_lanes(const char *opts)
{
    static const char name[] = "BRT_LANES";
    for (const char *p = opts ? strstr(opts, name) : NULL; p; p = strstr(p + 1, name)) {
        const char next = p[sizeof name - 1];
        const int whole = next == 0 || next == '=' || next == ' ' || next == '\t';
        const int after_d = (p - opts >= 2 && p[-2] == '-' && p[-1] == 'D') ||
                            (p - opts >= 3 && p[-3] == '-' && p[-2] == 'D' && p[-1] == ' ');
        if (whole && after_d)
            return 1;
    }
    return 0;
}

brt_status brt__program_build(brt_context *ctx, const char *cache_dir, const char *extra_options)
{
    brt_context_info *info = &ctx->info;
    const char *env_opts = getenv("BRT_BUILD_OPTIONS");
    if (defines_lanes(extra_options) || defines_lanes(env_opts))
        return brt__fail(NULL, BRT_ERR_INVALID_ARG,
                         "%s defines BRT_LANES: set the lanes with the environment's BRT_LANES "
                         "(1, 4 or 8), which the host must know",
                         defines_lanes(extra_options) ? "build_options" : "BRT_BUILD_OPTIONS");
    char own[64];
    brt_status st = own_options(ctx, own, sizeof own);
    if (st != BRT_OK)
        return st;
    int n = snprintf(info->build_options, sizeof info->build_options,
                     "-cl-std=CL1.2%s%s%s%s%s", own, extra_options ? " " : "",
                     extra_options ? extra_options : "", env_opts ? " " : "",
                     env_opts ? env_opts : "");
    if (n >= (int)sizeof info->build_options)
        return brt__fail(NULL, BRT_ERR_INVALID_ARG, "build options longer than %zu characters",
                         sizeof info->build_options - 1);
    const char *options = info->build_options;
    const double t0 = brt__now_ms();

    char dir[1024], file[1100] = "";
    cache_dir_path(cache_dir, dir, sizeof dir);
    const uint64_t key = cache_key(ctx, options);
    if (dir[0]) {
        snprintf(file, sizeof file, "%s/%016llx.bin", dir, (unsigned long long)key);
        size_t len = 0;
        unsigned char *bin = cache_read(file, key, &len);
        if (bin) {
            ctx->program = from_binary(ctx, bin, len, options);
            free(bin);
            if (ctx->program) {
                info->from_cache = 1;
                info->build_ms = brt__now_ms() - t0;
                return BRT_OK;
            }
        }
    }

    cl_int err = CL_SUCCESS;
    const char *src = (const char *)brt__kernel_source;
    size_t src_len = brt__kernel_source_len;
    ctx->program = clCreateProgramWithSource(ctx->cl, 1, &src, &src_len, &err);
    BRT_TRY_CL(NULL, err);
    char *log = NULL;
    err = build(ctx, ctx->program, options, &log);
    if (err != CL_SUCCESS) {
        brt__fail(NULL, BRT_ERR_BUILD, "clBuildProgram(%s) on '%s': %s (%d); build log:\n", options,
                  info->device, brt__cl_error_name(err), (int)err);
        brt__append_error(NULL, log ? log : "(no log)");
        free(log);
        return BRT_ERR_BUILD;
    }
    free(log);
    info->from_cache = 0;
    info->build_ms = brt__now_ms() - t0;
    if (file[0]) {
        size_t len = 0;
        unsigned char *bin = program_binary(ctx->program, &len);
        if (bin)
            cache_write(dir, file, key, bin, len);
        free(bin);
    }
    return BRT_OK;
}
