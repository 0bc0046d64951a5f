/* test_lanes.c - the lanes' cull (kernels/lanes.cl) changes no answer: budan's and phantom's pairs
 * kernels give the same bits with BRT_LANES = 1 (the scalar code alone), 4 and 8, on the test
 * pairs and on pairs that mostly pass near the segments (what the cull decides); the traversal
 * with its leaves through the lanes (-DBRT_LANES_TRAVERSAL=1) gives the same hits as without;
 * the cull keeps every pair that hits and drops some that miss; and a bad BRT_LANES, or build
 * options that define it, are refused with a message naming it. */
#include <math.h>

#include "bvh_common.h"
#include "test_common.h"

#define N_NEAR 4099 /* not a multiple of a lane count: the last work-item's lanes are masked */

typedef struct lanes_env {
    brt_pairs p;   /* tests/data/pairs.txt, then N_NEAR near pairs */
    size_t n;
} lanes_env;

/* Pairs whose rays pass within a few radii of a random point of their segment, at random
 * angles: about as many just inside as just outside the cull's margins. */
static void near_pairs(brt_ray *rays, brt_curve *curves, size_t n, unsigned long long *st)
{
    for (size_t i = 0; i < n; ++i) {
        float P[4][3];
        const float r = (float)(0.001 + 0.05 * test_rand(st));
        for (int k = 0; k < 4; ++k)
            for (int j = 0; j < 3; ++j)
                P[k][j] = (float)(k * (j == 0) + 0.6 * (test_rand(st) - 0.5));
        for (int k = 0; k < 4; ++k) {
            for (int j = 0; j < 3; ++j)
                curves[i].cp[k][j] = P[k][j];
            curves[i].cp[k][3] = r * (float)(0.5 + test_rand(st));
        }
        const double t = test_rand(st), s = 1 - t;
        double aim[3], d[3], len = 0;
        for (int j = 0; j < 3; ++j) {
            aim[j] = s * s * s * P[0][j] + 3 * s * s * t * P[1][j] + 3 * s * t * t * P[2][j] +
                     t * t * t * P[3][j] + 4 * r * (test_rand(st) - 0.5);
            d[j] = test_rand(st) - 0.5;
            len += d[j] * d[j];
        }
        len = sqrt(len);
        const double back = 2 + 3 * test_rand(st);
        rays[i] = (brt_ray){(float)(aim[0] - back * d[0] / len),
                            (float)(aim[1] - back * d[1] / len),
                            (float)(aim[2] - back * d[2] / len),
                            0.0f,
                            (float)d[0],
                            (float)d[1],
                            (float)d[2],
                            i % 7 == 3 ? (float)(back / len * 0.999) : INFINITY};
    }
}

static int setup(void **state)
{
    lanes_env *e = calloc(1, sizeof *e);
    if (!e || test_load_pairs(&e->p) != 0)
        return -1;
    const size_t n0 = e->p.count;
    e->n = n0 + N_NEAR;
    brt_ray *rays = realloc(e->p.rays, e->n * sizeof *rays);
    brt_curve *curves = rays ? realloc(e->p.curves, e->n * sizeof *curves) : NULL;
    if (rays)
        e->p.rays = rays;
    if (!curves)
        return -1;
    e->p.curves = curves;
    unsigned long long st = test_seed(4242) | 1;
    near_pairs(e->p.rays + n0, e->p.curves + n0, N_NEAR, &st);
    *state = e;
    return 0;
}

static int teardown(void **state)
{
    lanes_env *e = *state;
    brt_pairs_free(&e->p);
    free(e);
    return 0;
}

/* A context with BRT_LANES = lanes ("" leaves the host's choice) and extra build options. */
static brt_context *context_with(const char *lanes, const char *options)
{
    if (*lanes)
        setenv("BRT_LANES", lanes, 1);
    else
        unsetenv("BRT_LANES");
    brt_context_desc desc = {NULL, NULL, NULL, options};
    brt_context *ctx = NULL;
    const brt_status st = brt_context_create(&desc, &ctx);
    unsetenv("BRT_LANES");
    if (st != BRT_OK)
        print_error("%s\n", brt_last_error(NULL));
    assert_int_equal(st, BRT_OK);
    return ctx;
}

static void test_pairs_same_bits_every_width(void **state)
{
    lanes_env *e = *state;
    const uint32_t n = (uint32_t)e->n;
    brt_pair_hit *ref = calloc(n, sizeof *ref), *h = calloc(n, sizeof *h);
    brt_surface_hit *sref = calloc(n, sizeof *sref), *sh = calloc(n, sizeof *sh);
    assert_non_null(ref && h && sref && sh);
    static const char *const widths[] = {"1", "4", "8", ""};
    size_t hits = 0;
    for (int w = 0; w < 4; ++w) {
        brt_context *ctx = context_with(widths[w], NULL);
        brt_context_info info;
        assert_int_equal(brt_context_get_info(ctx, &info), BRT_OK);
        if (*widths[w])
            assert_int_equal(info.lanes, (unsigned)atoi(widths[w]));
        brt_pair_hit *out = w ? h : ref;
        brt_surface_hit *sout = w ? sh : sref;
        assert_int_equal(
            brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, e->p.rays, e->p.curves, out, n, NULL),
            BRT_OK);
        assert_int_equal(brt_intersect_pairs_surface(ctx, BRT_METHOD_PHANTOM, BRT_CAPS_SPHERE,
                                                     e->p.rays, e->p.curves, sout, n, NULL),
                         BRT_OK);
        if (w) {
            assert_memory_equal(h, ref, n * sizeof *h);
            assert_memory_equal(sh, sref, n * sizeof *sh);
        } else {
            for (uint32_t i = 0; i < n; ++i)
                hits += ref[i].hit != 0;
        }
        print_message("lanes %u: %u pairs, the same bits as BRT_LANES=1\n", info.lanes, n);
        brt_context_release(ctx);
    }
    /* The near pairs are meant to decide the cull both ways: some hits, some misses. */
    assert_true(hits > n / 10 && hits < n - n / 10);
    /* What the cull lets through (a build that stops after it and marks the survivors): fewer
     * than all the pairs, and every pair that hits among them. */
    brt_context *ctx = context_with("8", "-DBRT_STAGE=1");
    assert_int_equal(
        brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, e->p.rays, e->p.curves, h, n, NULL), BRT_OK);
    brt_context_release(ctx);
    size_t kept = 0;
    for (uint32_t i = 0; i < n; ++i) {
        kept += h[i].hit == 2u;
        if (ref[i].hit)
            assert_int_equal(h[i].hit, 2u);
    }
    print_message("the lanes' cull keeps %zu of %u pairs, %zu of them hits\n", kept, n, hits);
    assert_true(kept >= hits && kept < n - n / 10);
    free(ref);
    free(h);
    free(sref);
    free(sh);
}

static void test_traversal_lanes_same_hits(void **state)
{
    (void)state;
    enum { NSEG = 3000, NRAY = 4000 };
    bvh_rng = test_seed(777) | 1;
    brt_curve *c = bvh_random_soup(NSEG, 1.0f, 0.3f, 0.01f);
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    brt_hit *a = calloc(NRAY, sizeof *a), *b = calloc(NRAY, sizeof *b);
    brt_surface_hit *sa = calloc(NRAY, sizeof *sa), *sb = calloc(NRAY, sizeof *sb);
    assert_non_null(c && rays && a && b && sa && sb);
    for (int i = 0; i < NRAY; ++i)
        rays[i] = (brt_ray){bvh_frand(-1.5f, 1.5f), bvh_frand(-1.5f, 1.5f), -3.0f, 0.0f,
                            bvh_frand(-0.2f, 0.2f), bvh_frand(-0.2f, 0.2f), 1.0f, INFINITY};
    brt_context *plain = context_with("8", NULL);
    brt_context *laned = context_with("8", "-DBRT_LANES_TRAVERSAL=1 -DBRT_LANES_LEAF_MIN=1");
    brt_scene *sp = NULL, *sl = NULL;
    assert_int_equal(brt_scene_create(plain, c, NULL, NSEG, &sp), BRT_OK);
    assert_int_equal(brt_scene_create(laned, c, NULL, NSEG, &sl), BRT_OK);
    int nhit = 0;
    for (int q = 0; q < 2; ++q) {
        const brt_query query = q ? BRT_QUERY_ANY : BRT_QUERY_CLOSEST;
        assert_int_equal(brt_scene_intersect(sp, BRT_METHOD_BUDAN, query, rays, a, NRAY, NULL),
                         BRT_OK);
        assert_int_equal(brt_scene_intersect(sl, BRT_METHOD_BUDAN, query, rays, b, NRAY, NULL),
                         BRT_OK);
        assert_memory_equal(a, b, NRAY * sizeof *a);
        assert_int_equal(brt_scene_intersect_surface(sp, BRT_METHOD_PHANTOM, BRT_CAPS_SPHERE,
                                                     query, rays, sa, NRAY, NULL),
                         BRT_OK);
        assert_int_equal(brt_scene_intersect_surface(sl, BRT_METHOD_PHANTOM, BRT_CAPS_SPHERE,
                                                     query, rays, sb, NRAY, NULL),
                         BRT_OK);
        assert_memory_equal(sa, sb, NRAY * sizeof *sa);
        for (int i = 0; i < NRAY && !q; ++i)
            nhit += a[i].segment != BRT_NO_HIT;
    }
    print_message("traversal through the lanes: %d of %d rays hit, the same hits\n", nhit, NRAY);
    assert_true(nhit > NRAY / 20 && nhit < NRAY - NRAY / 20);
    brt_scene_release(sp);
    brt_scene_release(sl);
    brt_context_release(plain);
    brt_context_release(laned);
    free(c);
    free(rays);
    free(a);
    free(b);
    free(sa);
    free(sb);
}

static void test_bad_lanes_refused(void **state)
{
    (void)state;
    static const char *const bad[] = {"3", "16", "eight", "-8"};
    for (int i = 0; i < 4; ++i) {
        setenv("BRT_LANES", bad[i], 1);
        brt_context *ctx = NULL;
        assert_int_equal(brt_context_create(NULL, &ctx), BRT_ERR_INVALID_ARG);
        assert_null(ctx);
        assert_non_null(strstr(brt_last_error(NULL), "BRT_LANES"));
        assert_non_null(strstr(brt_last_error(NULL), bad[i]));
    }
    unsetenv("BRT_LANES");
    /* The host must know the lanes: build options may not define BRT_LANES itself. */
    static const char *const opts[] = {"-DBRT_LANES=4", "-DBRT_BUDAN_K=6 -D BRT_LANES=8"};
    for (int i = 0; i < 2; ++i) {
        brt_context_desc desc = {NULL, NULL, NULL, opts[i]};
        brt_context *ctx = NULL;
        assert_int_equal(brt_context_create(&desc, &ctx), BRT_ERR_INVALID_ARG);
        assert_null(ctx);
        assert_non_null(strstr(brt_last_error(NULL), "defines BRT_LANES"));
    }
    const char *was = getenv("BRT_BUILD_OPTIONS");
    char saved[512];
    snprintf(saved, sizeof saved, "%s", was ? was : "");
    setenv("BRT_BUILD_OPTIONS", "-Werror -DBRT_LANES=1", 1);
    brt_context *ctx = NULL;
    const brt_status st = brt_context_create(NULL, &ctx);
    if (was)
        setenv("BRT_BUILD_OPTIONS", saved, 1);
    else
        unsetenv("BRT_BUILD_OPTIONS");
    assert_int_equal(st, BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(NULL), "BRT_BUILD_OPTIONS defines BRT_LANES"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pairs_same_bits_every_width),
        cmocka_unit_test(test_traversal_lanes_same_hits),
        cmocka_unit_test(test_bad_lanes_refused),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
