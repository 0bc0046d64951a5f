/* test_kernels.c - the intersector's building blocks run on the device, and the embedding
 * contract: this test compiles the embeddable kernel sources into an OpenCL program of its own,
 * with its own context and entry points (tests/kernels_test.cl) and no libbezierrt host code,
 * and checks it against host math in double and against the library. Twice: from the sources
 * as the Makefile lists them (BRT_KERNEL_LIB_SRC), and from the one file that make install
 * installs (BRT_KERNEL_FILE, build/bezierrt.cl), which must also build alone. */
#include <ctype.h>
#include <float.h>
#include <math.h>

#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include "bezierrt.h"
#include "ref_exact.h"
#include "test_common.h"

typedef struct cl_env {
    cl_context ctx;
    cl_device_id dev;
    cl_command_queue q;
    cl_program prog;
} cl_env;

static char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)n + 1);
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
    }
    if (buf)
        buf[n] = '\0';
    fclose(f);
    *len = (size_t)n;
    return buf;
}

/* Appends "#line 1 \"file\"\n" and the file to *src. */
static int append_source(char **src, size_t *len, const char *rel)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", BRT_SOURCE_ROOT, rel);
    size_t n = 0;
    char *text = read_file(path, &n);
    if (!text) {
        print_error("cannot read %s\n", path);
        return -1;
    }
    char head[1100];
    int hn = snprintf(head, sizeof head, "#line 1 \"%s\"\n", rel);
    char *grown = realloc(*src, *len + (size_t)hn + n + 2);
    if (!grown) {
        free(text);
        return -1;
    }
    *src = grown;
    memcpy(*src + *len, head, (size_t)hn);
    memcpy(*src + *len + hn, text, n);
    *len += (size_t)hn + n;
    (*src)[(*len)++] = '\n';
    (*src)[*len] = '\0';
    free(text);
    return 0;
}

/* Builds src (len bytes) for the device of e with the tests' options; 0 or -1 with the log. */
static int build_program(cl_env *e, const char *src, size_t len, cl_program *out)
{
    cl_int err;
    *out = clCreateProgramWithSource(e->ctx, 1, &src, &len, &err);
    if (err != CL_SUCCESS)
        return -1;
    err = clBuildProgram(*out, 1, &e->dev, "-cl-std=CL1.2 -Werror", NULL, NULL);
    if (err != CL_SUCCESS) {
        char log[16384] = "";
        clGetProgramBuildInfo(*out, e->dev, CL_PROGRAM_BUILD_LOG, sizeof log - 1, log, NULL);
        print_error("build failed (%d):\n%s\n", err, log);
        clReleaseProgram(*out);
        *out = NULL;
        return -1;
    }
    return 0;
}

/* single: the program from BRT_KERNEL_FILE (built alone first), else from BRT_KERNEL_LIB_SRC. */
static int setup_from(void **state, int single)
{
    cl_env *e = calloc(1, sizeof *e);
    cl_platform_id plats[16];
    cl_uint np = 0;
    if (!e || clGetPlatformIDs(16, plats, &np) != CL_SUCCESS || np == 0) {
        print_error("no OpenCL platform\n");
        free(e);
        return -1;
    }
    /* The same default as the library: PoCL when present, unless BRT_PLATFORM names an index. */
    cl_uint pick = 0;
    const char *want = getenv("BRT_PLATFORM");
    if (want && isdigit((unsigned char)*want)) {
        pick = (cl_uint)strtoul(want, NULL, 10);
    } else {
        for (cl_uint i = 0; i < np; ++i) {
            char name[256] = "";
            clGetPlatformInfo(plats[i], CL_PLATFORM_NAME, sizeof name - 1, name, NULL);
            if (strstr(name, "Portable Computing Language")) {
                pick = i;
                break;
            }
        }
    }
    if (pick >= np ||
        clGetDeviceIDs(plats[pick], CL_DEVICE_TYPE_ALL, 1, &e->dev, NULL) != CL_SUCCESS) {
        free(e);
        return -1;
    }
    cl_int err;
    e->ctx = clCreateContext(NULL, 1, &e->dev, NULL, NULL, &err);
    e->q = clCreateCommandQueue(e->ctx, e->dev, 0, &err);
    char *src = NULL;
    size_t len = 0;
    if (single) {
        /* The installed file alone: no entry points, but it must build, #include-free. */
        if (append_source(&src, &len, BRT_KERNEL_FILE) != 0)
            return -1;
        if (strstr(src, "#include")) {
            print_error("%s holds an #include\n", BRT_KERNEL_FILE);
            free(src);
            return -1;
        }
        cl_program alone = NULL;
        if (build_program(e, src, len, &alone) != 0) {
            free(src);
            return -1;
        }
        clReleaseProgram(alone);
        print_message("%s (%zu bytes) builds alone\n", BRT_KERNEL_FILE, len);
    } else {
        char list[] = BRT_KERNEL_LIB_SRC;
        for (char *tok = strtok(list, " "); tok; tok = strtok(NULL, " "))
            if (append_source(&src, &len, tok) != 0)
                return -1;
    }
    if (append_source(&src, &len, "kernels/probe.cl") != 0 ||
        append_source(&src, &len, "tests/kernels_test.cl") != 0)
        return -1;
    const int rc = build_program(e, src, len, &e->prog);
    free(src);
    if (rc != 0)
        return -1;
    *state = e;
    return 0;
}

static int group_setup(void **state)
{
    return setup_from(state, 0);
}

static int group_setup_single(void **state)
{
    return setup_from(state, 1);
}

static int group_teardown(void **state)
{
    cl_env *e = *state;
    clReleaseProgram(e->prog);
    clReleaseCommandQueue(e->q);
    clReleaseContext(e->ctx);
    free(e);
    return 0;
}

/* Runs kernel `name` over n items: buffer 0 is `in` (copied), buffer 1 is `out`. */
static void run(cl_env *e, const char *name, const void *in, size_t in_bytes, void *out,
                size_t out_bytes, cl_uint n)
{
    cl_int err;
    cl_kernel k = clCreateKernel(e->prog, name, &err);
    assert_int_equal(err, CL_SUCCESS);
    cl_mem bi = clCreateBuffer(e->ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, in_bytes,
                               (void *)in, &err);
    assert_int_equal(err, CL_SUCCESS);
    cl_mem bo = clCreateBuffer(e->ctx, CL_MEM_WRITE_ONLY, out_bytes, NULL, &err);
    assert_int_equal(err, CL_SUCCESS);
    clSetKernelArg(k, 0, sizeof bi, &bi);
    clSetKernelArg(k, 1, sizeof bo, &bo);
    clSetKernelArg(k, 2, sizeof n, &n);
    size_t global = n;
    assert_int_equal(clEnqueueNDRangeKernel(e->q, k, 1, NULL, &global, NULL, 0, NULL, NULL),
                     CL_SUCCESS);
    assert_int_equal(clEnqueueReadBuffer(e->q, bo, CL_TRUE, 0, out_bytes, out, 0, NULL, NULL),
                     CL_SUCCESS);
    clReleaseMemObject(bi);
    clReleaseMemObject(bo);
    clReleaseKernel(k);
}

/* Runs a (rays, curves) -> out kernel. */
static void run_pairs(cl_env *e, const char *name, const brt_ray *rays, const brt_curve *curves,
                      void *out, size_t out_bytes, cl_uint n)
{
    cl_int err;
    cl_kernel k = clCreateKernel(e->prog, name, &err);
    assert_int_equal(err, CL_SUCCESS);
    cl_mem br = clCreateBuffer(e->ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                               n * sizeof *rays, (void *)rays, &err);
    cl_mem bc = clCreateBuffer(e->ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                               n * sizeof *curves, (void *)curves, &err);
    cl_mem bo = clCreateBuffer(e->ctx, CL_MEM_WRITE_ONLY, out_bytes, NULL, &err);
    assert_int_equal(err, CL_SUCCESS);
    clSetKernelArg(k, 0, sizeof br, &br);
    clSetKernelArg(k, 1, sizeof bc, &bc);
    clSetKernelArg(k, 2, sizeof bo, &bo);
    clSetKernelArg(k, 3, sizeof n, &n);
    size_t global = n;
    assert_int_equal(clEnqueueNDRangeKernel(e->q, k, 1, NULL, &global, NULL, 0, NULL, NULL),
                     CL_SUCCESS);
    assert_int_equal(clEnqueueReadBuffer(e->q, bo, CL_TRUE, 0, out_bytes, out, 0, NULL, NULL),
                     CL_SUCCESS);
    clReleaseMemObject(br);
    clReleaseMemObject(bc);
    clReleaseMemObject(bo);
    clReleaseKernel(k);
}

static void test_layout_probe_matches_host(void **state)
{
    cl_env *e = *state;
    cl_uint out[BRT_LAYOUT_PROBE_WORDS];
    cl_int err;
    cl_kernel k = clCreateKernel(e->prog, "brt_layout_probe", &err);
    assert_int_equal(err, CL_SUCCESS);
    cl_mem bo = clCreateBuffer(e->ctx, CL_MEM_WRITE_ONLY, sizeof out, NULL, &err);
    assert_int_equal(err, CL_SUCCESS);
    assert_int_equal(clSetKernelArg(k, 0, sizeof bo, &bo), CL_SUCCESS);
    size_t one = 1;
    assert_int_equal(clEnqueueNDRangeKernel(e->q, k, 1, NULL, &one, NULL, 0, NULL, NULL),
                     CL_SUCCESS);
    assert_int_equal(clEnqueueReadBuffer(e->q, bo, CL_TRUE, 0, sizeof out, out, 0, NULL, NULL),
                     CL_SUCCESS);
    clReleaseMemObject(bo);
    clReleaseKernel(k);
    const cl_uint host[BRT_LAYOUT_PROBE_WORDS] = {
        sizeof(brt_curve),          _Alignof(brt_curve),         offsetof(brt_curve, cp[3][3]),
        sizeof(brt_ray),            _Alignof(brt_ray),           offsetof(brt_ray, tmin),
        offsetof(brt_ray, dir_x),   offsetof(brt_ray, tmax),     sizeof(brt_pair_hit),
        _Alignof(brt_pair_hit),     offsetof(brt_pair_hit, dist), offsetof(brt_pair_hit, hit),
        sizeof(brt_bvh_node),       offsetof(brt_bvh_node, first), offsetof(brt_bvh_node, count),
        sizeof(brt_hit),            offsetof(brt_hit, segment),  sizeof(brt_camera),
        offsetof(brt_camera, du_x), offsetof(brt_camera, dv_z), sizeof(brt_surface_hit),
        _Alignof(brt_surface_hit),  offsetof(brt_surface_hit, flags),
        offsetof(brt_surface_hit, nz), sizeof(brt_bvh8_node), offsetof(brt_bvh8_node, hi_z),
        offsetof(brt_bvh8_node, first), offsetof(brt_bvh8_node, count),
        offsetof(brt_bvh8_node, frame[3][3])};
    for (int i = 0; i < BRT_LAYOUT_PROBE_WORDS; ++i) {
        if (out[i] != host[i])
            print_error("layout word %d: device %u, host %u\n", i, out[i], host[i]);
        assert_int_equal(out[i], host[i]);
    }
}

static void unit3(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int k = 0; k < 3; ++k)
        v[k] /= n;
}

static double dot3f(const float *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* The frame is orthonormal and right-handed, perpendicular to the ray, and ex is perpendicular
 * to A3 (which makes q quadratic) to float32 accuracy: |ex.A3| <= 8u |A3|. Includes A3 nearly
 * parallel to d (1e-3 .. 1e-7 rad), exactly parallel, zero and tiny. */
static void test_frame_orthonormal_and_kills_cubic(void **state)
{
    cl_env *e = *state;
    enum { N = 512 };
    cl_float4 *in = calloc(2 * N, sizeof *in), *out = calloc(2 * N, sizeof *out);
    double (*a3)[3] = calloc(N, sizeof *a3);
    unsigned long long st = test_seed(12345) | 1;
    for (int i = 0; i < N; ++i) {
        double d[3] = {test_rand(&st) - 0.5, test_rand(&st) - 0.5, test_rand(&st) - 0.5};
        unit3(d);
        for (int k = 0; k < 3; ++k)
            a3[i][k] = 4 * (test_rand(&st) - 0.5);
        if (i % 8 == 1) { /* nearly parallel: d + eps * random */
            double eps = pow(10.0, -3.0 - (i % 5));
            for (int k = 0; k < 3; ++k)
                a3[i][k] = d[k] + eps * a3[i][k];
        } else if (i % 8 == 2) {
            for (int k = 0; k < 3; ++k)
                a3[i][k] = 2 * d[k]; /* parallel after rounding of d: the fallback may fire */
        } else if (i % 8 == 3) {
            a3[i][0] = a3[i][1] = a3[i][2] = 0;
        } else if (i % 8 == 4) {
            for (int k = 0; k < 3; ++k)
                a3[i][k] *= 1e-30;
        }
        for (int k = 0; k < 3; ++k) {
            in[2 * i].s[k] = (float)d[k];
            in[2 * i + 1].s[k] = (float)a3[i][k];
            a3[i][k] = in[2 * i + 1].s[k];
        }
    }
    run(e, "t_frame", in, 2 * N * sizeof *in, out, 2 * N * sizeof *out, N);
    double worst_orth = 0, worst_cubic = 0;
    for (int i = 0; i < N; ++i) {
        const float *ex = out[2 * i].s, *ey = out[2 * i + 1].s, *d = in[2 * i].s;
        double dd[3] = {d[0], d[1], d[2]}, exd[3] = {ex[0], ex[1], ex[2]},
               eyd[3] = {ey[0], ey[1], ey[2]};
        double checks[5] = {fabs(dot3f(ex, exd) - 1), fabs(dot3f(ey, eyd) - 1), fabs(dot3f(ex, dd)),
                            fabs(dot3f(ey, dd)), fabs(dot3f(ex, eyd))};
        for (int k = 0; k < 5; ++k)
            if (checks[k] > worst_orth)
                worst_orth = checks[k];
        /* Right-handed: ey = d x ex. */
        double cx = dd[1] * exd[2] - dd[2] * exd[1], cy = dd[2] * exd[0] - dd[0] * exd[2],
               cz = dd[0] * exd[1] - dd[1] * exd[0];
        assert_true(fabs(cx - ey[0]) + fabs(cy - ey[1]) + fabs(cz - ey[2]) < 1e-6);
        double n3 = sqrt(a3[i][0] * a3[i][0] + a3[i][1] * a3[i][1] + a3[i][2] * a3[i][2]);
        if (n3 > 0) {
            double r = fabs(dot3f(ex, a3[i])) / n3;
            if (r > worst_cubic)
                worst_cubic = r;
        }
    }
    print_message("frame: worst orthonormality error %.3g, worst |ex.A3|/|A3| %.3g\n", worst_orth,
                  worst_cubic);
    assert_true(worst_orth <= 8 * FLT_EPSILON);
    assert_true(worst_cubic <= 8 * FLT_EPSILON);
    free(in);
    free(out);
    free(a3);
}

/* Evaluates a float power basis in double. */
static double hornerf(const float *c, int deg, double t)
{
    double v = 0;
    for (int k = deg; k >= 0; --k)
        v = v * t + c[k];
    return v;
}

/* The projected polynomials describe the segment: sqrt(q^2 + c^2) is the exact distance to the
 * ray's line and z/|d| the exact foot point, to the rounding allowance `pad` the kernel itself
 * assumes (so culling with w + pad never drops a true minimum), on every pair of the test data;
 * the end data at t = 1 agree with the power basis there. */
static void test_setup_coefficients_describe_the_segment(void **state)
{
    cl_env *e = *state;
    brt_pairs p;
    assert_int_equal(test_load_pairs(&p), 0);
    const cl_uint n = (cl_uint)p.count;
    float *out = calloc(21 * (size_t)n, sizeof *out);
    run_pairs(e, "t_setup", p.rays, p.curves, out, 21 * (size_t)n * sizeof *out, n);
    double worst = 0;
    for (cl_uint i = 0; i < n; ++i) {
        const float *o = out + 21 * i;
        const double pad = o[20];
        for (int j = 0; j <= 8; ++j) {
            double t = j / 8.0;
            double q = hornerf(o, 2, t), c = hornerf(o + 3, 3, t), z = hornerf(o + 7, 3, t);
            if (j == 8) {
                q = o[11];
                c = o[14];
                z = o[17];
            }
            double dist = sqrt(q * q + c * c);
            double dref = brt_ref_distance(&p.rays[i], &p.curves[i], t);
            double sref = brt_ref_ray_param(&p.rays[i], &p.curves[i], t);
            double derr = fabs(dist - dref) / pad, serr = fabs(z * o[19] - sref) / (pad * o[19]);
            if (derr > worst)
                worst = derr;
            if (serr > worst)
                worst = serr;
            if (derr > 1 || serr > 1)
                print_error("pair line %zu t %g: dist err %.3g pads, s err %.3g pads\n", p.line[i],
                            t, derr, serr);
        }
    }
    print_message("setup: worst coordinate error %.3g of the kernel's rounding allowance\n", worst);
    assert_true(worst <= 1.0);
    free(out);
    brt_pairs_free(&p);
}

/* The slab intervals are exactly where |q| <= W: sampled densely in double, every t with
 * |q(t)| clearly below W lies inside an interval, every t clearly above lies outside. */
static void test_slab_intervals(void **state)
{
    cl_env *e = *state;
    enum { N = 2000 };
    cl_float4 *in = calloc(N, sizeof *in);
    float *out = calloc(7 * N, sizeof *out);
    unsigned long long st = test_seed(777) | 1;
    for (int i = 0; i < N; ++i) {
        in[i].s[0] = (float)(2 * test_rand(&st) - 1);
        in[i].s[1] = (float)(4 * test_rand(&st) - 2);
        in[i].s[2] = (float)((i % 10 == 0) ? 0 : 4 * test_rand(&st) - 2); /* some linear q */
        in[i].s[3] = (float)(0.5 * test_rand(&st));
        if (i % 17 == 0)
            in[i].s[1] = in[i].s[2] = 0; /* constant q */
    }
    run(e, "t_slab", in, N * sizeof *in, out, 7 * N * sizeof *out, N);
    int intervals = 0;
    for (int i = 0; i < N; ++i) {
        const float *q = in[i].s;
        const double W = q[3];
        const int k = (int)out[7 * i];
        assert_true(k >= 0 && k <= 2); /* a quadratic gives at most two */
        intervals += k;
        const float *iv = out + 7 * i + 1;
        for (int j = 0; j < k; ++j) {
            assert_true(iv[2 * j] >= 0 && iv[2 * j] < iv[2 * j + 1] && iv[2 * j + 1] <= 1);
            if (j > 0)
                assert_true(iv[2 * j] > iv[2 * j - 1]);
        }
        const double tol = 1e-5 * (fabs(q[0]) + fabs(q[1]) + fabs(q[2]) + W);
        for (int s = 0; s <= 1000; ++s) {
            const double t = s / 1000.0, v = fabs(q[0] + t * (q[1] + t * q[2]));
            int inside = 0;
            for (int j = 0; j < k; ++j)
                inside |= t >= iv[2 * j] && t <= iv[2 * j + 1];
            if (v < W - tol && !inside)
                fail_msg("item %d: t %g has |q| %g < W %g but lies outside the intervals", i, t, v,
                         W);
            if (v > W + tol && inside)
                fail_msg("item %d: t %g has |q| %g > W %g but lies inside an interval", i, t, v, W);
        }
    }
    print_message("slab: %d intervals over %d quadratics\n", intervals, N);
    free(in);
    free(out);
}

/* The band cull never drops a curve whose tube (radius r(t), any t) the ray (the ray-space z
 * axis) meets, and drops most of those that run diagonally past it while the box keeps them:
 * random cubics near the axis (met where one of 2001 t is within r(t), in double), and straight
 * tubes at any angle whose axis passes the ray at (1 -+ 1e-4) r: just touching, just missing. */
static void test_band_cull(void **state)
{
    cl_env *e = *state;
    enum { N = 4000, NLINE = 1000 };
    cl_float4 *in = calloc(4 * N, sizeof *in);
    int *out = calloc(2 * N, sizeof *out);
    unsigned long long st = test_seed(4242) | 1;
    for (int i = 0; i < N - NLINE; ++i)
        for (int j = 0; j < 4; ++j) {
            cl_float4 *c = &in[4 * i + j];
            c->s[0] = (float)(2 * test_rand(&st) - 1);
            c->s[1] = (float)(2 * test_rand(&st) - 1);
            c->s[2] = (float)(4 * test_rand(&st) - 2);
            c->s[3] = (float)(0.05 + 0.2 * test_rand(&st));
        }
    for (int i = N - NLINE; i < N; ++i) {
        /* A straight tube of radius r along a random direction u, its axis at distance
         * (1 + s 1e-4) r from the ray, s = -1 for even i (touching), +1 for odd (missing). */
        const double a = 6.283185307179586 * test_rand(&st), r = 0.01 + 0.1 * test_rand(&st);
        const double off = r * (1 + ((i & 1) ? 1e-4 : -1e-4)), L = 0.5 + test_rand(&st);
        const double ux = cos(a), uy = sin(a), shift = L * (test_rand(&st) - 0.5);
        for (int j = 0; j < 4; ++j) {
            const double t = j / 3.0, along = shift + L * (t - 0.5);
            cl_float4 *c = &in[4 * i + j];
            c->s[0] = (float)(-uy * off + ux * along);
            c->s[1] = (float)(ux * off + uy * along);
            c->s[2] = (float)(t - 0.5);
            c->s[3] = (float)r;
        }
    }
    run(e, "t_band", in, 4 * N * sizeof *in, out, 2 * N * sizeof *out, N);
    int meets = 0, dropped = 0, box_only = 0, line_in = 0, line_out_dropped = 0;
    for (int i = 0; i < N; ++i) {
        const cl_float4 *c = &in[4 * i];
        double gap = INFINITY; /* min over t of |C_xy(t)| - r(t) */
        for (int k = 0; k <= 2000; ++k) {
            const double t = k / 2000.0, u = 1 - t;
            const double b[4] = {u * u * u, 3 * u * u * t, 3 * u * t * t, t * t * t};
            double x = 0, y = 0, r = 0;
            for (int j = 0; j < 4; ++j) {
                x += b[j] * c[j].s[0];
                y += b[j] * c[j].s[1];
                r += b[j] * c[j].s[3];
            }
            gap = fmin(gap, sqrt(x * x + y * y) - r);
        }
        if (i >= N - NLINE) {
            /* A line: the axis's exact distance from the ray (the float points' chord). */
            const double dx = c[3].s[0] - c[0].s[0], dy = c[3].s[1] - c[0].s[1];
            gap = fabs(c[0].s[0] * dy - c[0].s[1] * dx) / sqrt(dx * dx + dy * dy) - c[0].s[3];
        }
        const int band = out[2 * i], box = out[2 * i + 1];
        if (gap <= 0) {
            ++meets;
            if (!band)
                fail_msg("item %d: the ray meets the tube (gap %g) but the band drops it", i, gap);
            if (i >= N - NLINE)
                ++line_in;
        } else if (!band) {
            ++dropped;
            box_only += box;
            if (i >= N - NLINE && (i & 1))
                ++line_out_dropped;
        }
    }
    print_message("band: %d of %d tubes meet the ray; %d dropped, %d of them kept by the box; "
                  "%d of %d just-missing lines dropped\n",
                  meets, N, dropped, box_only, line_out_dropped, NLINE / 2);
    assert_int_equal(line_in, NLINE / 2); /* every touching line met, none dropped (above) */
    assert_true(box_only > N / 10);          /* tighter than the box on many */
    assert_true(line_out_dropped > NLINE / 4); /* and tight to ~1e-4 r on most lines */
    free(in);
    free(out);
}

/* Bernstein coefficients of g(u) = F(a + h u), F a quintic given in the power basis. */
static void bernstein_of_shift(const double F[6], double a, double h, double beta[6])
{
    /* Power coefficients of g: Taylor shift to a, then scale by h. */
    double g[6];
    for (int k = 0; k < 6; ++k) {
        double s = 0, binom = 1; /* sum_j C(j,k) F_j a^(j-k) */
        for (int j = k; j < 6; ++j) {
            if (j > k)
                binom = binom * j / (j - k);
            s += binom * F[j] * pow(a, j - k);
        }
        g[k] = s * pow(h, k);
    }
    /* beta_i = sum_{k<=i} C(i,k)/C(5,k) g_k */
    static const double C5[6] = {1, 5, 10, 10, 5, 1};
    for (int i = 0; i < 6; ++i) {
        double s = 0, cik = 1;
        for (int k = 0; k <= i; ++k) {
            if (k > 0)
                cik = cik * (i - k + 1) / k;
            s += cik / C5[k] * g[k];
        }
        beta[i] = s;
    }
}

/* The VAG vector built from (F, F', F'') at the two ends equals (b5, 5b4, 10b3, 10b2, 5b1, b0),
 * the Bernstein coefficients of F on the interval computed directly, and the kernel's sign
 * count matches the count of those coefficients wherever no coefficient is near zero. */
static void test_vag_vector_equals_bernstein(void **state)
{
    cl_env *e = *state;
    enum { N = 1000 };
    float *in = calloc(8 * N, sizeof *in), *out = calloc(7 * N, sizeof *out);
    double (*beta)[6] = calloc(N, sizeof *beta);
    unsigned long long st = test_seed(4242) | 1;
    for (int i = 0; i < N; ++i) {
        double F[6], roots[5];
        /* A quintic with roots spread over [0,1] (so that sign patterns vary), scaled. */
        for (int k = 0; k < 5; ++k)
            roots[k] = 1.4 * test_rand(&st) - 0.2;
        double c[6] = {1, 0, 0, 0, 0, 0};
        for (int k = 0; k < 5; ++k) { /* multiply by (t - r_k) */
            for (int j = 5; j > 0; --j)
                c[j] = c[j - 1] - roots[k] * c[j];
            c[0] = -roots[k] * c[0];
        }
        for (int k = 0; k < 6; ++k)
            F[k] = c[k] * (test_rand(&st) < 0.5 ? -3 : 3);
        double a = 0.8 * test_rand(&st), h = (1 - a) * (0.05 + 0.95 * test_rand(&st));
        double fa[3] = {0, 0, 0}, fb[3] = {0, 0, 0}, b = a + h;
        for (int j = 0; j <= 5; ++j) {
            fa[0] += F[j] * pow(a, j);
            fb[0] += F[j] * pow(b, j);
            if (j >= 1) {
                fa[1] += j * F[j] * pow(a, j - 1);
                fb[1] += j * F[j] * pow(b, j - 1);
            }
            if (j >= 2) {
                fa[2] += j * (j - 1) * F[j] * pow(a, j - 2);
                fb[2] += j * (j - 1) * F[j] * pow(b, j - 2);
            }
        }
        for (int k = 0; k < 3; ++k) {
            in[8 * i + k] = (float)fa[k];
            in[8 * i + 3 + k] = (float)fb[k];
        }
        in[8 * i + 6] = (float)h;
        bernstein_of_shift(F, a, (double)in[8 * i + 6], beta[i]);
    }
    run(e, "t_vag", in, 8 * N * sizeof *in, out, 7 * N * sizeof *out, N);
    static const double scale[6] = {1, 5, 10, 10, 5, 1};
    int counted = 0;
    for (int i = 0; i < N; ++i) {
        double vmax = 0;
        for (int j = 0; j < 6; ++j)
            vmax = fmax(vmax, fabs(beta[i][5 - j] * scale[j]));
        int near_zero = 0, changes = 0, last = 0;
        for (int j = 0; j < 6; ++j) {
            double want = beta[i][5 - j] * scale[j];
            double got = out[7 * i + j];
            if (fabs(got - want) > 1e-5 * vmax)
                fail_msg("item %d: v[%d] = %.9g, Bernstein gives %.9g", i, j, got, want);
            near_zero |= fabs(want) < 1e-4 * vmax;
            int s = (want > 0) - (want < 0);
            if (s) {
                changes += last && s != last;
                last = s;
            }
        }
        if (!near_zero) {
            ++counted;
            assert_int_equal((int)out[7 * i + 6], changes);
        }
    }
    print_message("vag: %d vectors, %d sign counts compared\n", N, counted);
    assert_true(counted > N / 2);
    free(in);
    free(out);
    free(beta);
}

static void test_sign_changes_skip_zeros(void **state)
{
    cl_env *e = *state;
    static const float v[][8] = {{1, -1, 1, -1, 1, -1}, {1, 0, 0, 0, 0, -1},
                                 {0, 0, 0, 0, 0, 0},    {1, 2, 3, 0, -1, 0},
                                 {-1, 0, 2, 0, -3, 4},  {0, -1, 0, 0, 0, 0},
                                 {5, 4, 3, 2, 1, 1},    {-0.0f, 1, -1e-30f, 0, 0, 1e30f}};
    static const int want[] = {5, 1, 0, 1, 3, 0, 0, 2};
    enum { N = sizeof want / sizeof want[0] };
    cl_int out[N];
    run(e, "t_signs", v, sizeof v, out, sizeof out, N);
    for (int i = 0; i < N; ++i)
        assert_int_equal(out[i], want[i]);
}

/* The Ridders step is exact for a linear function, stays in its bracket, agrees with the formula
 * in double, and takes f(x) = exp(x) - 2 on [0, 1] from a bracket of 1 to within 2e-3 of ln 2
 * (the step's own error there is 1.7e-3). */
static void test_ridders_step(void **state)
{
    cl_env *e = *state;
    float in[4][8] = {{-1, 3, -2, 6, 2, 0, 0, 0}, /* f = 2x: root 0 */
                      {0, 1, -1, (float)(exp(1.0) - 2), (float)(exp(0.5) - 2), 0, 0, 0},
                      {0.25f, 0.5f, -1e-3f, 2e-3f, -1e-4f, 0, 0, 0},
                      {0, 1, -1, 1, 0, 0, 0, 0}};
    float out[4];
    run(e, "t_ridders", in, sizeof in, out, sizeof out, 4);
    assert_true(fabs(out[0]) < 1e-6);
    assert_true(fabs(out[1] - log(2.0)) < 2e-3);
    for (int i = 0; i < 4; ++i) {
        double lo = in[i][0], hi = in[i][1], flo = in[i][2], fhi = in[i][3], fm = in[i][4];
        double m = 0.5 * (lo + hi), s = sqrt(fm * fm - flo * fhi);
        double x = m - (m - lo) * fm / s;
        x = fmin(fmax(x, lo), hi);
        assert_true(out[i] >= lo && out[i] <= hi);
        assert_true(fabs(out[i] - x) <= 1e-6 * (hi - lo) + 1e-7);
    }
    assert_true(out[3] == 0.5f); /* fm = 0 at the midpoint */
}

/* pbrt's depth: floor(log2(sqrt(2) * 6 * L0 / (8 eps))) / 2 clamped to [0, 10], with L0 the
 * largest second difference in ray space; the kernel agrees with the formula in double except
 * where log2 lands within float32 rounding of an integer. */
static void test_linear_depth_formula(void **state)
{
    cl_env *e = *state;
    brt_pairs p;
    assert_int_equal(test_load_pairs(&p), 0);
    const cl_uint n = (cl_uint)p.count;
    cl_int *out = calloc(n, sizeof *out);
    run_pairs(e, "t_linear_depth", p.rays, p.curves, out, n * sizeof *out, n);
    int agree = 0, hist[11] = {0};
    for (cl_uint i = 0; i < n; ++i) {
        const brt_ray *r = &p.rays[i];
        const brt_curve *c = &p.curves[i];
        double d[3] = {r->dir_x, r->dir_y, r->dir_z}, P[4][3], rmax = 0;
        unit3(d);
        for (int k = 0; k < 4; ++k) {
            for (int j = 0; j < 3; ++j)
                P[k][j] = c->cp[k][j];
            rmax = fmax(rmax, c->cp[k][3]);
        }
        double ch[3] = {P[3][0] - P[0][0], P[3][1] - P[0][1], P[3][2] - P[0][2]};
        double y[3] = {d[1] * ch[2] - d[2] * ch[1], d[2] * ch[0] - d[0] * ch[2],
                       d[0] * ch[1] - d[1] * ch[0]};
        unit3(y);
        double x[3] = {y[1] * d[2] - y[2] * d[1], y[2] * d[0] - y[0] * d[2],
                       y[0] * d[1] - y[1] * d[0]};
        double L0 = 0;
        for (int k = 0; k < 2; ++k) {
            double s2[3];
            for (int j = 0; j < 3; ++j)
                s2[j] = P[k][j] - 2 * P[k + 1][j] + P[k + 2][j];
            L0 = fmax(L0, fmax(fabs(s2[0] * x[0] + s2[1] * x[1] + s2[2] * x[2]),
                               fmax(fabs(s2[0] * y[0] + s2[1] * y[1] + s2[2] * y[2]),
                                    fabs(s2[0] * d[0] + s2[1] * d[1] + s2[2] * d[2]))));
        }
        double r0 = 1.41421356 * 6 * L0 / (8 * 0.1 * rmax);
        double lg = log2(r0);
        int want = L0 == 0 || r0 < 1 ? 0 : (int)floor(lg) / 2;
        want = want > 10 ? 10 : want;
        const int near_integer = fabs(lg - nearbyint(lg)) < 1e-4;
        if (out[i] == want)
            ++agree;
        else if (!near_integer)
            fail_msg("pair line %zu: kernel depth %d, formula %d (log2 r0 = %.6f)", p.line[i],
                     out[i], want, lg);
        assert_true(out[i] >= 0 && out[i] <= 10);
        ++hist[out[i]];
    }
    print_message("linear depth: %d of %u agree exactly; depths 0..10:", agree, n);
    for (int k = 0; k <= 10; ++k)
        print_message(" %d", hist[k]);
    print_message("\n");
    free(out);
    brt_pairs_free(&p);
}

/* Embedding: the intersector compiled into this program gives the same hits, bit for bit, as
 * the library's own kernel on the same device with the same build options. */
static void test_embedded_intersector_matches_library(void **state)
{
    cl_env *e = *state;
    brt_pairs p;
    assert_int_equal(test_load_pairs(&p), 0);
    const cl_uint n = (cl_uint)p.count;
    brt_pair_hit *mine = calloc(n, sizeof *mine), *lib = calloc(n, sizeof *lib);
    run_pairs(e, "t_pairs", p.rays, p.curves, mine, n * sizeof *mine, n);

    brt_context *ctx = NULL;
    brt_context_desc desc = {NULL, NULL, "", "-Werror"};
    unsetenv("BRT_BUILD_OPTIONS"); /* the same options as this program: -cl-std=CL1.2 -Werror */
    assert_int_equal(brt_context_create(&desc, &ctx), BRT_OK);
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, p.rays, p.curves, lib, n, NULL),
                     BRT_OK);
    size_t hits = 0;
    for (cl_uint i = 0; i < n; ++i) {
        assert_int_equal(mine[i].hit, lib[i].hit);
        hits += mine[i].hit;
        if (mine[i].hit) {
            assert_memory_equal(&mine[i], &lib[i], sizeof mine[i]);
        }
    }
    print_message("embedded: %zu of %u pairs hit, identical to the library\n", hits, n);
    assert_true(hits > n / 2);
    brt_context_release(ctx);
    free(mine);
    free(lib);
    brt_pairs_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_layout_probe_matches_host),
        cmocka_unit_test(test_frame_orthonormal_and_kills_cubic),
        cmocka_unit_test(test_setup_coefficients_describe_the_segment),
        cmocka_unit_test(test_slab_intervals),
        cmocka_unit_test(test_band_cull),
        cmocka_unit_test(test_vag_vector_equals_bernstein),
        cmocka_unit_test(test_sign_changes_skip_zeros),
        cmocka_unit_test(test_ridders_step),
        cmocka_unit_test(test_linear_depth_formula),
        cmocka_unit_test(test_embedded_intersector_matches_library),
    };
    const int failed = cmocka_run_group_tests_name("kernels", tests, group_setup, group_teardown);
    return failed + cmocka_run_group_tests_name("kernels from bezierrt.cl", tests,
                                                group_setup_single, group_teardown);
}
