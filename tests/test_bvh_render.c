/* test_bvh_render.c - the camera and the render kernels: tiles, the tiles' fronts and the
 * sharing out of tiles, every pixel as its camera ray traced alone. */
#include <math.h>

#include "bezierrt.h"
#include "bvh_common.h"
#include "test_common.h"

/* The camera: the centre pixel looks at `look`, rays made on the device agree with the
 * camera's formula, and bad cameras are refused. */
static void test_camera(void **state)
{
    brt_context *ctx = *state;
    brt_camera cam;
    const float eye[3] = {0, 0, 5}, look[3] = {0, 0, 0}, up[3] = {0, 1, 0};
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up, 40, 101, 51), BRT_OK);
    brt_ray *rays = calloc(101 * 51, sizeof *rays);
    assert_int_equal(brt_camera_rays(ctx, &cam, 101, 51, rays), BRT_OK);
    const brt_ray *c = &rays[25 * 101 + 50];
    assert_true(fabsf(c->dir_x) < 1e-6f && fabsf(c->dir_y) < 1e-6f && c->dir_z < 0);
    assert_true(c->org_z == 5 && c->tmin == 0 && isinf(c->tmax));
    /* Up in the image is +y: row 0 looks up, column 0 looks left (-x). */
    assert_true(rays[50].dir_y > 0 && rays[25 * 101].dir_x < 0);
    /* The vertical field of view: 40 degrees edge to edge, so pixel centres half a pixel in. */
    const brt_ray *top = &rays[50], *bot = &rays[50 * 101 + 50];
    double a = atan2(top->dir_y, -top->dir_z) - atan2(bot->dir_y, -bot->dir_z);
    const double want = 2 * atan(tan(20 * 3.14159265358979 / 180) * 50.0 / 51);
    assert_true(fabs(a - want) < 1e-5);
    assert_int_equal(brt_camera_look_at(&cam, eye, eye, up, 40, 10, 10), BRT_ERR_INVALID_ARG);
    const float up_bad[3] = {0, 0, 1};
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up_bad, 40, 10, 10), BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up, 180, 10, 10), BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up, 40, 0, 10), BRT_ERR_INVALID_ARG);
    /* NaN and Inf in any vector get their own message, naming the vector and the component,
     * before anything takes them for a degenerate view (eye == look, up parallel). */
    const struct {
        int vec, k;
        float v;
        const char *msg;
    } bad[] = {{0, 0, NAN, "brt_camera_look_at: eye.x is NaN"},
               {0, 1, -INFINITY, "brt_camera_look_at: eye.y is infinite"},
               {0, 2, INFINITY, "brt_camera_look_at: eye.z is infinite"},
               {1, 2, NAN, "brt_camera_look_at: look.z is NaN"},
               {1, 0, -INFINITY, "brt_camera_look_at: look.x is infinite"},
               {2, 0, INFINITY, "brt_camera_look_at: up.x is infinite"},
               {2, 1, NAN, "brt_camera_look_at: up.y is NaN"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        float v[3][3] = {{0, 0, 5}, {0, 0, 0}, {0, 1, 0}};
        v[bad[i].vec][bad[i].k] = bad[i].v;
        assert_int_equal(brt_camera_look_at(&cam, v[0], v[1], v[2], 40, 10, 10),
                         BRT_ERR_INVALID_ARG);
        assert_string_equal(brt_last_error(NULL), bad[i].msg);
    }
    free(rays);
}

/* Image sizes at the edge of what the render kernels number in 32 bits, (width + tile) *
 * (height + tile) below 2^32: beyond it BRT_ERR_INVALID_ARG naming the size (also where the
 * 32-bit sums wrap, as 4294967281 + 16 does), at it the size passes and the hits' buffer is
 * what is refused (on a context whose device memory is capped, so that nothing is allocated).
 * brt_camera_rays refuses a ray buffer too large for the device before OpenCL is asked. */
static void test_image_size_limits(void **state)
{
    (void)state;
    assert_int_equal(setenv("BRT_DEVICE_MEMORY_LIMIT", "1000000", 1), 0);
    brt_context *ctx = NULL;
    assert_int_equal(brt_context_create(NULL, &ctx), BRT_OK);
    unsetenv("BRT_DEVICE_MEMORY_LIMIT");
    const brt_curve c = {
        {{-1, 0, 0, 0.1f}, {-0.3f, 0, 0, 0.1f}, {0.3f, 0, 0, 0.1f}, {1, 0, 0, 0.1f}}};
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, &c, NULL, 1, &sc), BRT_OK);
    brt_camera cam;
    const float eye[3] = {0, 0, 5}, look[3] = {0, 0, 0}, up[3] = {0, 1, 0};
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up, 40, 10, 10), BRT_OK);
    brt_hit hits[4];
    brt_surface_hit shits[4];
    const struct {
        uint32_t w, h;
        brt_status want;
    } sizes[] = {
        {4294967281u, 268435457u, BRT_ERR_INVALID_ARG}, /* width + 16 wraps to 1 in 32 bits */
        {268435457u, 4294967281u, BRT_ERR_INVALID_ARG},
        {4294967280u, 1, BRT_ERR_INVALID_ARG}, /* width + 16 wraps to 0 */
        {4294967279u, 1, BRT_ERR_INVALID_ARG},
        {UINT32_MAX, UINT32_MAX, BRT_ERR_INVALID_ARG},
        {65522, 65519, BRT_ERR_INVALID_ARG},   /* 65538 * 65535 */
        {65521, 65520, BRT_ERR_INVALID_ARG},   /* 65537 * 65536 = 2^32 + 65536 */
        {65521, 65519, BRT_ERR_OUT_OF_MEMORY}, /* 65537 * 65535 = 2^32 - 1 */
        {65519, 65521, BRT_ERR_OUT_OF_MEMORY},
        {0, 10, BRT_ERR_INVALID_ARG},
    };
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; ++i) {
        const uint32_t w = sizes[i].w, h = sizes[i].h;
        char size[64];
        snprintf(size, sizeof size, "image size %ux%u: ", w, h);
        for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
            const int surface = brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE;
            const brt_status st = surface
                                      ? brt_scene_render_surface(sc, (brt_method)m, BRT_CAPS_SPHERE,
                                                                 &cam, w, h, shits, NULL)
                                      : brt_scene_render(sc, (brt_method)m, &cam, w, h, hits, NULL);
            const char *msg = brt_last_error(ctx);
            if (st != sizes[i].want)
                fail_msg("%s %ux%u: %s, expected %s: %s", brt_method_name((brt_method)m), w, h,
                         brt_status_string(st), brt_status_string(sizes[i].want), msg);
            if (st == BRT_ERR_OUT_OF_MEMORY) {
                assert_non_null(strstr(msg, "a query buffer"));
                assert_non_null(strstr(msg, "lowered by BRT_DEVICE_MEMORY_LIMIT"));
            } else {
                assert_non_null(
                    strstr(msg, surface ? "brt_scene_render_surface: " : "brt_scene_render: "));
                assert_non_null(strstr(msg, size));
                assert_non_null(strstr(msg, w && h ? "too large, (width + 16) * (height + 16) "
                                                     "must be below 2^32"
                                                   : "a side is 0"));
            }
        }
    }
    /* What fits still renders. */
    assert_int_equal(brt_scene_render(sc, BRT_METHOD_BUDAN, &cam, 2, 2, hits, NULL), BRT_OK);

    brt_ray rays[4];
    assert_int_equal(brt_camera_rays(ctx, &cam, 65536, 65535, rays), BRT_ERR_OUT_OF_MEMORY);
    const char *msg = brt_last_error(ctx);
    print_message("  %s\n", msg);
    assert_non_null(strstr(msg, "brt_camera_rays: the rays: "));
    assert_non_null(strstr(msg, "bytes in one buffer"));
    assert_non_null(strstr(msg, "lowered by BRT_DEVICE_MEMORY_LIMIT"));
    assert_int_equal(brt_camera_rays(ctx, &cam, 65536, 65536, rays), BRT_ERR_INVALID_ARG);
    assert_string_equal(brt_last_error(ctx),
                        "brt_camera_rays: image size 65536x65536: more than 2^32 - 1 pixels");
    assert_int_equal(brt_camera_rays(ctx, &cam, 0, 3, rays), BRT_ERR_INVALID_ARG);
    assert_string_equal(brt_last_error(ctx), "brt_camera_rays: image size 0x3: a side is 0");
    assert_int_equal(brt_camera_rays(ctx, &cam, 2, 2, rays), BRT_OK);
    brt_scene_release(sc);
    brt_context_release(ctx);
}

/* Fails unless the w x h records of `size` bytes in render and trace are the same bits; returns
 * the pixels hit. s_at, seg_at: where a record holds s and segment. */
static int same_pixels(int method, const void *render, const void *trace, size_t size, int w, int h,
                       size_t s_at, size_t seg_at)
{
    const unsigned char *r = render, *t = trace;
    int hits = 0;
    for (int i = 0; i < w * h; ++i, r += size, t += size) {
        float rs, ts;
        uint32_t rseg, tseg;
        memcpy(&rs, r + s_at, sizeof rs);
        memcpy(&ts, t + s_at, sizeof ts);
        memcpy(&rseg, r + seg_at, sizeof rseg);
        memcpy(&tseg, t + seg_at, sizeof tseg);
        if (memcmp(r, t, size) != 0)
            fail_msg("%s pixel (%d, %d): render segment %u s %.9g, trace %u s %.9g",
                     brt_method_name((brt_method)method), i % w, i / w, rseg, (double)rs, tseg,
                     (double)ts);
        hits += tseg != BRT_NO_HIT;
    }
    return hits;
}

/* Renders the w x h image of cam with every method and traces the same camera rays one by one
 * (the render kernels start each tile's rays from the front that brt_tile_front_make finds for
 * it, the trace kernels from the root): every pixel the same, bit for bit, where no two
 * segments meet at the same s, as in a soup. Returns the fewest pixels hit by any method. */
static int render_as_traced(brt_context *ctx, brt_scene *sc, const brt_camera *cam, int W, int H,
                            const char *what)
{
    brt_ray *rays = calloc((size_t)W * H, sizeof *rays);
    assert_int_equal(brt_camera_rays(ctx, cam, W, H, rays), BRT_OK);
    brt_hit *rh = malloc((size_t)W * H * sizeof *rh), *th = malloc((size_t)W * H * sizeof *th);
    brt_surface_hit *rs = malloc((size_t)W * H * sizeof *rs);
    brt_surface_hit *ts = malloc((size_t)W * H * sizeof *ts);
    int fewest = W * H;
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        const int surface = brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE;
        int hits = 0;
        /* A pattern that no pixel keeps unless the kernel writes it. */
        memset(rh, 0xA5, (size_t)W * H * sizeof *rh);
        memset(rs, 0xA5, (size_t)W * H * sizeof *rs);
        if (surface) {
            assert_int_equal(
                brt_scene_render_surface(sc, (brt_method)m, BRT_CAPS_SPHERE, cam, W, H, rs, NULL),
                BRT_OK);
            assert_int_equal(brt_scene_intersect_surface(sc, (brt_method)m, BRT_CAPS_SPHERE,
                                                         BRT_QUERY_CLOSEST, rays, ts, W * H, NULL),
                             BRT_OK);
            hits = same_pixels(m, rs, ts, sizeof *rs, W, H, offsetof(brt_surface_hit, s),
                               offsetof(brt_surface_hit, segment));
        } else {
            assert_int_equal(brt_scene_render(sc, (brt_method)m, cam, W, H, rh, NULL), BRT_OK);
            assert_int_equal(
                brt_scene_intersect(sc, (brt_method)m, BRT_QUERY_CLOSEST, rays, th, W * H, NULL),
                BRT_OK);
            hits = same_pixels(m, rh, th, sizeof *rh, W, H, offsetof(brt_hit, s),
                               offsetof(brt_hit, segment));
        }
        print_message("render %s, %s: %d of %d pixels hit, all as traced\n", what,
                      brt_method_name((brt_method)m), hits, W * H);
        if (hits < fewest)
            fewest = hits;
    }
    free(rh);
    free(th);
    free(rs);
    free(ts);
    free(rays);
    return fewest;
}

/* render_as_traced() of the w x h view from eye towards look (up +y, fov degrees), with at
 * least min_hits pixels hit by every method. */
static void view_renders_as_traced(brt_context *ctx, brt_scene *sc, const float eye[3],
                                   const float look[3], float fov, int w, int h, const char *what,
                                   int min_hits)
{
    brt_camera cam;
    const float up[3] = {0, 1, 0};
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up, fov, (uint32_t)w, (uint32_t)h),
                     BRT_OK);
    const int fewest = render_as_traced(ctx, sc, &cam, w, h, what);
    if (fewest < min_hits)
        fail_msg("%s: %d pixels hit, fewer than %d", what, fewest, min_hits);
}

/* The render kernels take the image tile by tile (BRT_RENDER_TILE pixels a side): every pixel
 * of an image whose sides are not multiples of the tile gets the same hit, bit for bit, as its
 * camera ray traced alone. */
static void test_render_matches_trace(void **state)
{
    brt_context *ctx = *state;
    bvh_rng = test_seed(2024) | 1;
    enum { W = 101, H = 51, NSEG = 3000 };
    brt_curve *c = bvh_random_soup(NSEG, 1.0f, 0.2f, 0.01f);
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    const float eye[3] = {0.3f, 0.2f, 4}, look[3] = {0, 0, 0};
    view_renders_as_traced(ctx, sc, eye, look, 40, W, H, "soup", W * H / 10 + 1);
    brt_scene_release(sc);
    free(c);
}

/* The render kernels' work-groups share the tiles out through a counter that each launch leaves
 * zero (kernels/entry.cl): a launch runs at most a few work-groups a compute unit, so that an
 * image of hundreds of tiles takes each of them through many, and one of a few tiles leaves most
 * of them none. Images of either kind, from a different camera each time, one after the other:
 * every pixel as its camera ray traced alone (a tile that a launch skipped would keep the hits
 * of the render before, another camera's), for every method. */
static void test_render_shares_out_tiles(void **state)
{
    brt_context *ctx = *state;
    bvh_rng = test_seed(2026) | 1;
    enum { NSEG = 2000 };
    brt_curve *c = bvh_random_soup(NSEG, 1.0f, 0.2f, 0.01f);
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    brt_context_info info;
    assert_int_equal(brt_context_get_info(ctx, &info), BRT_OK);
    const struct {
        float eye[3];
        int w, h;
    } views[] = {
        {{0.3f, 0.2f, 4}, 331, 219},   /* 21 x 14 tiles, the last column and row partial */
        {{-0.5f, 0.1f, 3.5f}, 40, 40}, /* 3 x 3 */
        {{0.2f, -0.4f, 3}, 331, 219},  /* as the first, from elsewhere */
        {{0.1f, 0.3f, 3.8f}, 16, 16},  /* one */
        {{0.3f, 0.2f, 4}, 64, 200},    /* 4 x 13 */
    };
    for (size_t v = 0; v < sizeof views / sizeof views[0]; ++v) {
        const float look[3] = {0, 0, 0};
        char what[64];
        const int ts = BRT_RENDER_TILE;
        snprintf(what, sizeof what, "%dx%d, %d tiles on %u compute units", views[v].w, views[v].h,
                 (views[v].w + ts - 1) / ts * ((views[v].h + ts - 1) / ts), info.compute_units);
        view_renders_as_traced(ctx, sc, views[v].eye, look, 40, views[v].w, views[v].h, what,
                               views[v].w * views[v].h / 10);
    }
    brt_scene_release(sc);
    free(c);
}

/* A tile's front (kernels/camera.cl) drops no box that one of its rays enters. A ball of short
 * hairs, 24,000 segments, whose tree's top is world-frame nodes (above 4096 references; the
 * fronts replace them), seen from outside (the ball filling the image), from far away (the
 * ball inside a few tiles, whose fronts then stop at eight entries), along an axis (the
 * centre rays' x and y components about 0, of either sign within a tile), and from its centre
 * with a wide field of view (the origin inside every box on the way out): every method's
 * pixels as its camera rays traced alone, bit for bit. */
static void test_render_fronts_drop_nothing(void **state)
{
    brt_context *ctx = *state;
    bvh_rng = test_seed(2025) | 1;
    enum { NSEG = 24000 };
    brt_curve *c = calloc(NSEG, sizeof *c);
    for (int i = 0; i < NSEG; ++i) {
        float u[3], v[3], l2 = 0;
        do {
            l2 = 0;
            for (int k = 0; k < 3; ++k) {
                u[k] = bvh_frand(-1, 1);
                l2 += u[k] * u[k];
            }
        } while (l2 > 1 || l2 < 0.01f);
        for (int k = 0; k < 3; ++k) {
            u[k] /= sqrtf(l2);
            v[k] = u[k] + bvh_frand(-0.3f, 0.3f); /* the hair's direction, tilted */
        }
        const float len = bvh_frand(0.1f, 0.3f);
        for (int p = 0; p < 4; ++p) {
            for (int k = 0; k < 3; ++k)
                c[i].cp[p][k] = u[k] + v[k] * len * (float)p / 3 + bvh_frand(-0.01f, 0.01f);
            c[i].cp[p][3] = 0.004f * (1 - 0.2f * (float)p);
        }
    }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    const struct {
        const char *what;
        float eye[3], look[3], fov;
        int w, h, min_hits;
    } views[] = {
        {"outside", {0.3f, 0.2f, 3.5f}, {0, 0, 0}, 45, 77, 45, 77 * 45 / 4},
        {"far away", {1, 2, 60}, {0, 0, 0}, 6, 90, 70, 300},
        {"along z", {0, 0, 4}, {0, 0, 0}, 40, 64, 48, 64 * 48 / 4},
        {"from the centre", {0, 0, 0}, {1, 0.3f, 0.2f}, 110, 83, 61, 83 * 61 / 4},
    };
    for (size_t v = 0; v < sizeof views / sizeof views[0]; ++v)
        view_renders_as_traced(ctx, sc, views[v].eye, views[v].look, views[v].fov, views[v].w,
                               views[v].h, views[v].what, views[v].min_hits);
    brt_scene_release(sc);
    free(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_camera),
        cmocka_unit_test(test_image_size_limits),
        cmocka_unit_test(test_render_matches_trace),
        cmocka_unit_test(test_render_fronts_drop_nothing),
        cmocka_unit_test(test_render_shares_out_tiles),
    };
    return cmocka_run_group_tests_name("bvh_render", tests, test_context_setup,
                                       test_context_teardown);
}
