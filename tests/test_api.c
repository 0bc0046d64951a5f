/* test_api.c - the public API's contracts: NULL handles, status strings, release(NULL), version,
 * method names, device selection and its errors, build failures reaching the caller (and the
 * relaxed math that the kernels refuse), and the disk cache (miss -> store -> hit; a corrupt or
 * unwritable cache falls back to building from source; tests/test_cache.c damages entries). */
#include <math.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bezierrt.h"
#include "test_common.h"

static void test_status_strings_distinct(void **state)
{
    (void)state;
    for (int i = 0; i < BRT_STATUS_COUNT; ++i) {
        const char *a = brt_status_string((brt_status)i);
        assert_non_null(a);
        assert_true(strncmp(a, "BRT_", 4) == 0);
        assert_string_not_equal(a, "BRT_ERR_UNKNOWN");
        for (int j = 0; j < i; ++j)
            assert_string_not_equal(a, brt_status_string((brt_status)j));
    }
    assert_string_equal(brt_status_string((brt_status)999), "BRT_ERR_UNKNOWN");
    assert_string_equal(brt_status_string(BRT_OK), "BRT_OK");
}

static void test_version(void **state)
{
    (void)state;
    assert_int_equal(brt_version_number(), BRT_VERSION_NUMBER);
    assert_string_equal(brt_version_string(), BRT_VERSION_STRING);
}

static void test_method_names(void **state)
{
    (void)state;
    for (int i = 0; i < BRT_METHOD_COUNT; ++i) {
        const char *name = brt_method_name((brt_method)i);
        assert_non_null(name);
        brt_method m = (brt_method)-1;
        assert_int_equal(brt_method_from_name(name, &m), BRT_OK);
        assert_int_equal(m, i);
    }
    assert_string_equal(brt_method_name(BRT_METHOD_BUDAN), "budan");
    assert_null(brt_method_name((brt_method)BRT_METHOD_COUNT));
    brt_method m = BRT_METHOD_BUDAN;
    assert_int_equal(brt_method_from_name("no-such-method", &m), BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(NULL), "no-such-method"));
    assert_int_equal(brt_method_from_name(NULL, &m), BRT_ERR_INVALID_ARG);
}

static void test_null_arguments(void **state)
{
    (void)state;
    brt_context_release(NULL); /* a no-op */
    assert_int_equal(brt_context_create(NULL, NULL), BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(NULL), "out is NULL"));
    assert_int_equal(brt_context_get_info(NULL, NULL), BRT_ERR_INVALID_ARG);
    brt_ray r = {0, 0, 0, 0, 0, 0, 1, 1};
    brt_curve c = {{{0}}};
    brt_pair_hit h;
    assert_int_equal(brt_intersect_pairs(NULL, BRT_METHOD_BUDAN, &r, &c, &h, 1, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(NULL), "ctx is NULL"));
}

static void test_no_such_platform_or_device(void **state)
{
    (void)state;
    brt_context *ctx = (brt_context *)&ctx; /* must be reset to NULL */
    brt_context_desc d = {"no-such-platform", NULL, "", NULL};
    assert_int_equal(brt_context_create(&d, &ctx), BRT_ERR_NO_DEVICE);
    assert_null(ctx);
    print_message("  %s\n", brt_last_error(NULL));
    assert_non_null(strstr(brt_last_error(NULL), "no-such-platform"));
    assert_non_null(strstr(brt_last_error(NULL), "[0]")); /* lists what there is */
    brt_context_desc d2 = {NULL, "99", "", NULL};
    assert_int_equal(brt_context_create(&d2, &ctx), BRT_ERR_NO_DEVICE);
    assert_non_null(strstr(brt_last_error(NULL), "'99'"));
}

/* BRT_PLATFORM (or desc.platform) names a platform by a substring of its name, else of its
 * vendor, else of its ICD suffix: "pocl" finds PoCL, "Portable Computing Language" by name. */
static void test_platform_by_short_name(void **state)
{
    (void)state;
    brt_context *ctx = NULL;
    brt_context_info info;
    assert_int_equal(setenv("BRT_PLATFORM", "pocl", 1), 0);
    assert_int_equal(brt_context_create(NULL, &ctx), BRT_OK);
    brt_context_get_info(ctx, &info);
    assert_non_null(strstr(info.platform, "Portable Computing Language"));
    brt_context_release(ctx);
    const char *names[] = {"POCL", "The pocl project", "portable computing"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; ++i) {
        brt_context_desc d = {names[i], NULL, "", NULL};
        assert_int_equal(brt_context_create(&d, &ctx), BRT_OK);
        brt_context_get_info(ctx, &info);
        assert_non_null(strstr(info.platform, "Portable Computing Language"));
        brt_context_release(ctx);
    }
    /* A name that none has still fails, listing each platform with its vendor and suffix. */
    assert_int_equal(setenv("BRT_PLATFORM", "no-such-platform", 1), 0);
    ctx = (brt_context *)&ctx;
    assert_int_equal(brt_context_create(NULL, &ctx), BRT_ERR_NO_DEVICE);
    assert_null(ctx);
    const char *msg = brt_last_error(NULL);
    print_message("  %s\n", msg);
    assert_non_null(strstr(msg, "no OpenCL platform matches 'no-such-platform'"));
    assert_non_null(strstr(msg, "[0] Portable Computing Language (The pocl project, POCL);"));
    unsetenv("BRT_PLATFORM");
}

/* The kernels need IEEE arithmetic: a build with -cl-fast-relaxed-math (here from
 * BRT_BUILD_OPTIONS) or -cl-finite-math-only stops at math.cl's #error, and says why. */
static void test_build_refuses_relaxed_math(void **state)
{
    (void)state;
    const char *old = getenv("BRT_BUILD_OPTIONS");
    char opts[512];
    snprintf(opts, sizeof opts, "%s -cl-fast-relaxed-math", old ? old : "");
    assert_int_equal(setenv("BRT_BUILD_OPTIONS", opts, 1), 0);
    brt_context *ctx = (brt_context *)&ctx;
    assert_int_equal(brt_context_create(NULL, &ctx), BRT_ERR_BUILD);
    assert_null(ctx);
    const char *msg = brt_last_error(NULL);
    assert_non_null(strstr(msg, "build log"));
    assert_non_null(strstr(msg, "kernels/math.cl"));
    assert_non_null(strstr(msg, "the kernels need IEEE arithmetic; build them without "
                                "-cl-fast-relaxed-math"));
    if (old)
        setenv("BRT_BUILD_OPTIONS", old, 1);
    else
        unsetenv("BRT_BUILD_OPTIONS");
    brt_context_desc d = {NULL, NULL, "", "-cl-finite-math-only"};
    assert_int_equal(brt_context_create(&d, &ctx), BRT_ERR_BUILD);
    msg = brt_last_error(NULL);
    assert_non_null(strstr(msg, "kernels/math.cl"));
    assert_non_null(strstr(msg, "(NaN and Inf); build them without -cl-finite-math-only"));
}

/* A kernel that fails to compile: the status says so and the message holds the build log. */
static void test_build_failure_reports_log(void **state)
{
    (void)state;
    brt_context *ctx = NULL;
    brt_context_desc d = {NULL, NULL, "", "-DBRT_BUDAN_K=not_a_number"};
    assert_int_equal(brt_context_create(&d, &ctx), BRT_ERR_BUILD);
    assert_null(ctx);
    const char *msg = brt_last_error(NULL);
    assert_non_null(strstr(msg, "clBuildProgram"));
    assert_non_null(strstr(msg, "build log"));
    assert_non_null(strstr(msg, "not_a_number"));       /* the compiler's own words */
    assert_non_null(strstr(msg, "kernels/isect_budan.cl")); /* #line names the file */
}

static void test_intersect_argument_errors(void **state)
{
    (void)state;
    brt_context *ctx = NULL;
    brt_context_desc d = {NULL, NULL, "", NULL};
    assert_int_equal(brt_context_create(&d, &ctx), BRT_OK);
    brt_ray r = {0, 0, -5, 0, 0, 0, 1, 100};
    brt_curve c = {{{-1, 0, 0, 0.1f}, {-0.3f, 0, 0, 0.1f}, {0.3f, 0, 0, 0.1f}, {1, 0, 0, 0.1f}}};
    brt_pair_hit h = {7, 7, 7, 7};
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, NULL, &c, &h, 1, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(ctx), "rays is NULL"));
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, &r, NULL, &h, 1, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(ctx), "curves is NULL"));
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, &r, &c, NULL, 1, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, &r, &c, &h, 0, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(ctx), "count is 0"));
    assert_int_equal(brt_intersect_pairs(ctx, (brt_method)42, &r, &c, &h, 1, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(ctx), "unknown method 42"));
    assert_true(h.t == 7 && h.hit == 7); /* untouched on failure */

    double ns = -1;
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, &r, &c, &h, 1, &ns), BRT_OK);
    assert_string_equal(brt_last_error(ctx), "");
    assert_int_equal(h.hit, 1);
    assert_true(fabs(h.t - 0.5f) < 1e-6 && fabs(h.s - 5.0f) < 1e-6 && fabs(h.dist) < 1e-6);
    assert_true(ns >= 0);

    brt_context_info info;
    assert_int_equal(brt_context_get_info(ctx, &info), BRT_OK);
    assert_true(info.device[0] != '\0' && info.platform[0] != '\0');
    assert_true(info.compute_units > 0);
    assert_true(strncmp(info.build_options, "-cl-std=CL1.2", 13) == 0);
    brt_context_release(ctx);
}

/* Buffers grow and are reused: a large call, a small one, a larger one agree pair by pair. */
static void test_buffer_reuse(void **state)
{
    (void)state;
    brt_context *ctx = NULL;
    brt_context_desc d = {NULL, NULL, "", NULL};
    assert_int_equal(brt_context_create(&d, &ctx), BRT_OK);
    enum { N = 300 };
    brt_ray *r = calloc(N, sizeof *r);
    brt_curve *c = calloc(N, sizeof *c);
    brt_pair_hit *a = calloc(N, sizeof *a), *b = calloc(N, sizeof *b);
    for (int i = 0; i < N; ++i) {
        r[i] = (brt_ray){0.001f * i, 0, -5, 0, 0, 0, 1, 100};
        c[i] = (brt_curve){{{-1, 0, 0, 0.1f}, {-0.3f, 0.2f, 0, 0.1f}, {0.3f, -0.2f, 0, 0.1f},
                            {1, 0, 0, 0.1f}}};
    }
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, r, c, a, 100, NULL), BRT_OK);
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, r, c, b, 10, NULL), BRT_OK);
    assert_memory_equal(a, b, 10 * sizeof *a);
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, r, c, b, N, NULL), BRT_OK);
    assert_memory_equal(a, b, 100 * sizeof *a);
    free(r);
    free(c);
    free(a);
    free(b);
    brt_context_release(ctx);
}

static int count_bin_files(const char *dir, char *first, size_t cap)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "ls %s/*.bin 2>/dev/null", dir);
    FILE *p = popen(cmd, "r");
    int n = 0;
    char line[1100];
    while (p && fgets(line, sizeof line, p)) {
        if (n++ == 0 && first) {
            line[strcspn(line, "\n")] = '\0';
            snprintf(first, cap, "%s", line);
        }
    }
    if (p)
        pclose(p);
    return n;
}

static void test_disk_cache_miss_store_hit_and_corruption(void **state)
{
    (void)state;
    char dir[] = "/tmp/brt-cache-test-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char sub[1024];
    snprintf(sub, sizeof sub, "%s/nested/dir", dir); /* created on demand */
    brt_context_desc d = {NULL, NULL, sub, "-DBRT_TEST_CACHE_KEY=1"};
    brt_context *ctx = NULL;
    brt_context_info info;

    assert_int_equal(brt_context_create(&d, &ctx), BRT_OK);
    brt_context_get_info(ctx, &info);
    assert_int_equal(info.from_cache, 0);
    brt_context_release(ctx);
    char file[1100] = "";
    assert_int_equal(count_bin_files(sub, file, sizeof file), 1);

    assert_int_equal(brt_context_create(&d, &ctx), BRT_OK);
    brt_context_get_info(ctx, &info);
    assert_int_equal(info.from_cache, 1);
    brt_ray r = {0, 0, -5, 0, 0, 0, 1, 100};
    brt_curve c = {{{-1, 0, 0, 0.1f}, {-0.3f, 0, 0, 0.1f}, {0.3f, 0, 0, 0.1f}, {1, 0, 0, 0.1f}}};
    brt_pair_hit h;
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, &r, &c, &h, 1, NULL), BRT_OK);
    assert_int_equal(h.hit, 1);
    brt_context_release(ctx);

    /* Corrupt the entry: same name, garbage inside. It is rejected and rebuilt. */
    FILE *f = fopen(file, "wb");
    assert_non_null(f);
    fputs("BRTCACHE2 garbage garbage garbage", f);
    fclose(f);
    assert_int_equal(brt_context_create(&d, &ctx), BRT_OK);
    brt_context_get_info(ctx, &info);
    assert_int_equal(info.from_cache, 0);
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, &r, &c, &h, 1, NULL), BRT_OK);
    assert_int_equal(h.hit, 1);
    brt_context_release(ctx);
    assert_int_equal(brt_context_create(&d, &ctx), BRT_OK); /* the rebuilt entry is good */
    brt_context_get_info(ctx, &info);
    assert_int_equal(info.from_cache, 1);
    brt_context_release(ctx);

    /* Another option string is another key. */
    brt_context_desc d2 = {NULL, NULL, sub, "-DBRT_TEST_CACHE_KEY=2"};
    assert_int_equal(brt_context_create(&d2, &ctx), BRT_OK);
    brt_context_get_info(ctx, &info);
    assert_int_equal(info.from_cache, 0);
    brt_context_release(ctx);
    assert_int_equal(count_bin_files(sub, NULL, 0), 2);

    char cmd[1100];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    assert_int_equal(system(cmd), 0);
}

static void test_disk_cache_off_and_unwritable(void **state)
{
    (void)state;
    brt_context *ctx = NULL;
    brt_context_info info;
    brt_context_desc off = {NULL, NULL, "", NULL};
    assert_int_equal(brt_context_create(&off, &ctx), BRT_OK);
    brt_context_get_info(ctx, &info);
    assert_int_equal(info.from_cache, 0);
    brt_context_release(ctx);
    /* A cache directory that cannot be created: the program is built all the same. */
    brt_context_desc bad = {NULL, NULL, "/proc/self/no-such-dir/cache", NULL};
    assert_int_equal(brt_context_create(&bad, &ctx), BRT_OK);
    brt_context_get_info(ctx, &info);
    assert_int_equal(info.from_cache, 0);
    brt_context_release(ctx);
}

/* More than the device holds: a clear error naming the buffer and the limit, no crash, and the
 * context still works. The limit is lowered with BRT_DEVICE_MEMORY_LIMIT to test the path. */
static void test_larger_than_device_memory(void **state)
{
    (void)state;
    setenv("BRT_DEVICE_MEMORY_LIMIT", "not-a-number", 1);
    brt_context *ctx = NULL;
    brt_context_desc d = {NULL, NULL, "", NULL};
    assert_int_equal(brt_context_create(&d, &ctx), BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(NULL), "BRT_DEVICE_MEMORY_LIMIT 'not-a-number'"));
    setenv("BRT_DEVICE_MEMORY_LIMIT", "100000", 1);
    assert_int_equal(brt_context_create(&d, &ctx), BRT_OK);
    unsetenv("BRT_DEVICE_MEMORY_LIMIT");
    enum { N = 4000 };
    brt_curve *c = calloc(N, sizeof *c);
    brt_ray *r = calloc(N, sizeof *r);
    brt_pair_hit *h = calloc(N, sizeof *h);
    for (int i = 0; i < N; ++i) {
        c[i] = (brt_curve){{{0, 0, 0, 0.1f}, {1, 0, 0, 0.1f}, {2, 0, 0, 0.1f}, {3, 0, 0, 0.1f}}};
        r[i] = (brt_ray){1, 0, -5, 0, 0, 0, 1, 100};
    }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, N, &sc), BRT_ERR_OUT_OF_MEMORY);
    assert_null(sc);
    print_message("  %s\n", brt_last_error(ctx));
    assert_non_null(strstr(brt_last_error(ctx), "brt_scene_create: the segments: 256000 bytes"));
    assert_non_null(strstr(brt_last_error(ctx), "allows 100000"));
    assert_non_null(strstr(brt_last_error(ctx), "lowered by BRT_DEVICE_MEMORY_LIMIT"));
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, r, c, h, N, NULL),
                     BRT_ERR_OUT_OF_MEMORY);
    assert_non_null(strstr(brt_last_error(ctx), "brt_intersect_pairs"));
    /* What fits still works. */
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, r, c, h, 100, NULL), BRT_OK);
    assert_int_equal(h[0].hit, 1);
    assert_int_equal(brt_scene_create(ctx, c, NULL, 100, &sc), BRT_OK);
    brt_scene_release(sc);
    free(c);
    free(r);
    free(h);
    brt_context_release(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_status_strings_distinct),
        cmocka_unit_test(test_version),
        cmocka_unit_test(test_method_names),
        cmocka_unit_test(test_null_arguments),
        cmocka_unit_test(test_no_such_platform_or_device),
        cmocka_unit_test(test_platform_by_short_name),
        cmocka_unit_test(test_build_refuses_relaxed_math),
        cmocka_unit_test(test_build_failure_reports_log),
        cmocka_unit_test(test_intersect_argument_errors),
        cmocka_unit_test(test_buffer_reuse),
        cmocka_unit_test(test_disk_cache_miss_store_hit_and_corruption),
        cmocka_unit_test(test_disk_cache_off_and_unwritable),
        cmocka_unit_test(test_larger_than_device_memory),
    };
    return cmocka_run_group_tests_name("api", tests, NULL, NULL);
}
