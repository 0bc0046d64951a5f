/* test_validate.c - the input contract (include/bezierrt.h, "The input range") is the same at
 * every entry point. One table of input classes (each a change to a pair that every method hits:
 * a non-finite field, a coordinate, radius, extent or direction out of range, a zero direction, a
 * reversed interval, and the accepted edges: zero radii, a point segment, tmax = +inf, a negative
 * tmin, the bounds themselves) runs through every method (BRT_METHOD_LIST), through its pairs
 * call (the distance or the surface one), brt_scene_create and its scene query, and each call
 * must give the one status and the one message the class states, naming the pair, segment or
 * ray, leaving the outputs untouched. */
#include <math.h>

#include "bezierrt.h"
#include "test_common.h"

enum target {
    RAY,     /* field `field` of the brt_ray (as floats: org, tmin, dir, tmax) */
    RAY_DIR, /* the direction (0, 0, value) */
    RAY_TWO, /* tmin = value, tmax = value2 */
    POINT,   /* coordinate `field` (0..3, 3 the radius) of control point 2 */
    EXTENT   /* the segment along x from 0 to value, zero radii */
};

enum problem {
    OK,       /* accepted by every call */
    IS_NAN,   /* "<field> is NaN" */
    IS_INF,   /* "<field> is infinite" */
    COORD,    /* "<field> is <v>, outside the range: |<field>| <= 2^64 (1.84e+19)" */
    DIR_ZERO, /* "direction is zero" */
    DIR_LEN,  /* "direction is <v> long, outside the range: 2^-32 to 2^32 (...)" */
    NEGATIVE, /* "radius is negative (<v>)" */
    BELOW,    /* "tmax is <v2>, below tmin (<v>)" */
    SIZE      /* a radius or the extent against the range: refused outside it */
};

typedef struct row {
    const char *name;
    enum target target;
    int field;
    float value, value2;
    enum problem problem;
} row;

static const char *const ray_fields[8] = {"org_x", "org_y", "org_z", "tmin",
                                          "dir_x", "dir_y", "dir_z", "tmax"};
static const char *const point_fields[4] = {"x", "y", "z", "radius"};

static const row rows[] = {
    {"org NaN", RAY, 0, NAN, 0, IS_NAN},
    {"org +inf", RAY, 1, INFINITY, 0, IS_INF},
    {"org -inf", RAY, 2, -INFINITY, 0, IS_INF},
    {"org beyond 2^64", RAY, 0, 3e20f, 0, COORD},
    {"org at 2^64", RAY, 1, 0x1p64f, 0, OK},
    {"dir NaN", RAY, 4, NAN, 0, IS_NAN},
    {"dir inf", RAY, 5, INFINITY, 0, IS_INF},
    {"dir zero", RAY_DIR, 0, 0.0f, 0, DIR_ZERO},
    {"dir below 2^-32", RAY_DIR, 0, 1e-12f, 0, DIR_LEN},
    {"dir above 2^32", RAY_DIR, 0, 1e12f, 0, DIR_LEN},
    {"dir at 2^-32", RAY_DIR, 0, 0x1p-32f, 0, OK},
    {"dir at 2^32", RAY_DIR, 0, 0x1p32f, 0, OK},
    {"tmin NaN", RAY, 3, NAN, 0, IS_NAN},
    {"tmin +inf", RAY_TWO, 0, INFINITY, INFINITY, IS_INF},
    {"tmin -inf", RAY, 3, -INFINITY, 0, IS_INF},
    {"tmax NaN", RAY, 7, NAN, 0, IS_NAN},
    {"tmax below tmin", RAY_TWO, 0, 2.0f, 1.0f, BELOW},
    {"tmax -inf", RAY, 7, -INFINITY, 0, BELOW},
    {"tmax +inf", RAY, 7, INFINITY, 0, OK},
    {"tmin == tmax", RAY_TWO, 0, 5.0f, 5.0f, OK},
    {"tmin negative", RAY, 3, -100.0f, 0, OK},
    {"x NaN", POINT, 0, NAN, 0, IS_NAN},
    {"y +inf", POINT, 1, INFINITY, 0, IS_INF},
    {"z beyond 2^64", POINT, 2, -1e20f, 0, COORD},
    {"radius NaN", POINT, 3, NAN, 0, IS_NAN},
    {"radius inf", POINT, 3, INFINITY, 0, IS_INF},
    {"radius negative", POINT, 3, -0.1f, 0, NEGATIVE},
    {"radius -0", POINT, 3, -0.0f, 0, OK},
    {"radius zero", POINT, 3, 0.0f, 0, OK},
    {"radius below 2^-60", POINT, 3, 1e-20f, 0, SIZE},
    {"radius at 2^-60", POINT, 3, 0x1p-60f, 0, SIZE},
    {"radius 1e6", POINT, 3, 1e6f, 0, SIZE},
    {"radius 1e19", POINT, 3, 1e19f, 0, SIZE},
    {"point segment", EXTENT, 0, 0.0f, 0, SIZE},
    {"extent 1e-30", EXTENT, 0, 1e-30f, 0, SIZE},
    {"extent 1e-10", EXTENT, 0, 1e-10f, 0, SIZE},
    {"extent 1e-6", EXTENT, 0, 1e-6f, 0, SIZE},
    {"extent 1e6", EXTENT, 0, 1e6f, 0, SIZE},
    {"extent 1e10", EXTENT, 0, 1e10f, 0, SIZE},
    {"extent 1e19", EXTENT, 0, 1e19f, 0, SIZE},
};
#define NROWS (sizeof rows / sizeof rows[0])

/* The pair every method hits (the README's), and the row's change to it. */
static void good_pair(brt_ray *r, brt_curve *c)
{
    *r = (brt_ray){0, 0.02f, -5, 0, 0, 0, 1, INFINITY};
    *c = (brt_curve){{{-1, 0, 0, 0.1f}, {-0.3f, 0, 0, 0.1f}, {0.3f, 0, 0, 0.1f}, {1, 0, 0, 0.1f}}};
}

static void apply(const row *w, brt_ray *r, brt_curve *c)
{
    float *rf = (float *)r;
    switch (w->target) {
    case RAY:
        rf[w->field] = w->value;
        break;
    case RAY_DIR:
        r->dir_x = r->dir_y = 0;
        r->dir_z = w->value;
        break;
    case RAY_TWO:
        r->tmin = w->value;
        r->tmax = w->value2;
        break;
    case POINT:
        c->cp[2][w->field] = w->value;
        break;
    case EXTENT:
        for (int p = 0; p < 4; ++p) {
            c->cp[p][0] = w->value * (float)p / 3.0f;
            c->cp[p][1] = c->cp[p][2] = c->cp[p][3] = 0;
        }
        c->cp[3][0] = w->value;
        break;
    }
}

/* The row's "<part>: <field> is <what>" for method m (-1: brt_scene_create's widest range), or
 * "" when m accepts it. `pair`: the part as a pair call names it ("ray", "control point 2",
 * "segment"), else as a scene call does (none for the ray and the segment themselves). */
static void expected_tail(const row *w, int pair, char *out, size_t cap)
{
    out[0] = '\0';
    const char *field = w->target == RAY       ? ray_fields[w->field]
                        : w->target == RAY_DIR ? "direction"
                        : w->target == RAY_TWO ? (w->problem == BELOW ? "tmax" : "tmin")
                        : w->target == POINT   ? point_fields[w->field]
                                               : "extent";
    char what[256];
    switch (w->problem) {
    case OK:
        return;
    case IS_NAN:
        snprintf(what, sizeof what, "NaN");
        break;
    case IS_INF:
        snprintf(what, sizeof what, "infinite");
        break;
    case COORD:
        snprintf(what, sizeof what, "%g, outside the range: |%s| <= 2^64 (1.84e+19)",
                 (double)w->value, field);
        break;
    case DIR_ZERO:
        snprintf(what, sizeof what, "zero");
        break;
    case DIR_LEN:
        snprintf(what, sizeof what,
                 "%g long, outside the range: 2^-32 to 2^32 (2.33e-10 to 4.29e+09)",
                 (double)w->value);
        break;
    case NEGATIVE:
        snprintf(what, sizeof what, "negative (%g)", (double)w->value);
        break;
    case BELOW: {
        const float tmin = w->target == RAY_TWO ? w->value : 0.0f;
        const float tmax = w->target == RAY_TWO ? w->value2 : w->value;
        snprintf(what, sizeof what, "%g, below tmin (%g)", (double)tmax, (double)tmin);
        break;
    }
    case SIZE: {
        const int lo = w->target == POINT ? BRT_RANGE_RADIUS_MIN_LOG2 : BRT_RANGE_SIZE_MIN_LOG2;
        const int hi = BRT_RANGE_SIZE_MAX_LOG2;
        const double v = w->value; /* the radius, or the extent (0 to value along x) */
        if (v == 0 || (v >= ldexp(1, lo) && v <= ldexp(1, hi)))
            return;
        snprintf(what, sizeof what, "%g, outside the range: 0, or 2^%d to 2^%d (%.3g to %.3g)", v,
                 lo, hi, ldexp(1, lo), ldexp(1, hi));
        break;
    }
    }
    const char *part = w->target == POINT    ? ", control point 2"
                       : w->target == EXTENT ? (pair ? ", segment" : "")
                                             : (pair ? ", ray" : "");
    snprintf(out, cap, "%s: %s is %s", part, field, what);
}

/* A hit of either semantics, checked for finite fields when it is one. */
static void assert_finite_hit(int surface, const void *hits, int i, const brt_ray *r)
{
    if (surface) {
        const brt_surface_hit *h = (const brt_surface_hit *)hits + i;
        if (h->flags & BRT_SURFACE_HIT)
            assert_true(isfinite(h->s) && isfinite(h->t) && h->s >= r->tmin && h->s <= r->tmax);
    } else {
        const brt_pair_hit *h = (const brt_pair_hit *)hits + i;
        if (h->hit)
            assert_true(isfinite(h->s) && isfinite(h->t) && isfinite(h->dist) && h->s >= r->tmin &&
                        h->s <= r->tmax);
    }
}

static brt_status pairs_call(brt_context *ctx, int m, const brt_ray *r, const brt_curve *c,
                             void *hits, uint32_t n)
{
    if (brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE)
        return brt_intersect_pairs_surface(ctx, (brt_method)m, BRT_CAPS_SPHERE, r, c, hits, n,
                                           NULL);
    return brt_intersect_pairs(ctx, (brt_method)m, r, c, hits, n, NULL);
}

static brt_status query_call(brt_scene *sc, int m, const brt_ray *r, void *hits, uint32_t n)
{
    if (brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE)
        return brt_scene_intersect_surface(sc, (brt_method)m, BRT_CAPS_SPHERE, BRT_QUERY_CLOSEST, r,
                                           hits, n, NULL);
    return brt_scene_intersect(sc, (brt_method)m, BRT_QUERY_CLOSEST, r, hits, n, NULL);
}

/* Status and message of a call against the row's tail ("" : BRT_OK and no message). */
static void assert_outcome(brt_context *ctx, const char *row_name, brt_status st,
                           const char *prefix, const char *tail)
{
    char want[512];
    snprintf(want, sizeof want, "%s%s", prefix, tail);
    if (*tail ? st != BRT_ERR_INVALID_ARG || strcmp(brt_last_error(ctx), want) != 0
              : st != BRT_OK) {
        print_error("%s: got %s \"%s\", want %s \"%s\"\n", row_name, brt_status_string(st),
                    brt_last_error(ctx), *tail ? "BRT_ERR_INVALID_ARG" : "BRT_OK",
                    *tail ? want : "");
        fail();
    }
}

/* Pairs {good, changed, good} through every method's pairs call; segments {good, changed, good}
 * through brt_scene_create and every method's scene query (a ray row: the good scene, rays
 * {good, changed, good}). */
static void test_every_class_every_method_every_call(void **state)
{
    brt_context *ctx = *state;
    enum { N = 3, BAD = 1 };
    brt_ray good_r, r[N];
    brt_curve good_c, c[N];
    good_pair(&good_r, &good_c);
    brt_scene *good_scene = NULL;
    const brt_curve three[N] = {good_c, good_c, good_c};
    assert_int_equal(brt_scene_create(ctx, three, NULL, N, &good_scene), BRT_OK);
    size_t refused = 0, accepted = 0;
    for (size_t k = 0; k < NROWS; ++k) {
        const row *w = &rows[k];
        for (int i = 0; i < N; ++i) {
            r[i] = good_r;
            c[i] = good_c;
        }
        apply(w, &r[BAD], &c[BAD]);
        const int ray_row = w->target <= RAY_TWO;
        /* brt_scene_create. */
        brt_scene *sc = NULL;
        char tail[384], prefix[96];
        if (!ray_row) {
            expected_tail(w, 0, tail, sizeof tail);
            snprintf(prefix, sizeof prefix, "brt_scene_create: segment %d", BAD);
            brt_scene *out = (brt_scene *)&out;
            const brt_status st = brt_scene_create(ctx, c, NULL, N, &out);
            assert_outcome(ctx, w->name, st, prefix, tail);
            if (st == BRT_OK)
                sc = out;
            else
                assert_null(out);
        }
        for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
            const int surface = brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE;
            const char *pfn = surface ? "brt_intersect_pairs_surface" : "brt_intersect_pairs";
            const char *qfn = surface ? "brt_scene_intersect_surface" : "brt_scene_intersect";
            union {
                brt_pair_hit p[N];
                brt_surface_hit s[N];
            } hits, before;
            /* The pairs call. */
            expected_tail(w, 1, tail, sizeof tail);
            snprintf(prefix, sizeof prefix, "%s: pair %d", pfn, BAD);
            memset(&hits, 0x5a, sizeof hits);
            before = hits;
            brt_status st = pairs_call(ctx, m, r, c, &hits, N);
            assert_outcome(ctx, w->name, st, prefix, tail);
            if (st == BRT_OK) {
                ++accepted;
                for (int i = 0; i < N; ++i)
                    assert_finite_hit(surface, &hits, i, &r[i]);
                /* The unchanged pairs still hit. */
                assert_true(surface ? hits.s[0].flags & BRT_SURFACE_HIT : hits.p[0].hit);
            } else {
                ++refused;
                assert_memory_equal(&hits, &before, sizeof hits);
            }
            /* The scene query: the row's rays through the good scene, or the good rays through
             * the row's scene, which the method's own range may refuse. */
            brt_scene *q = ray_row ? good_scene : sc;
            if (!q)
                continue;
            expected_tail(w, 0, tail, sizeof tail);
            snprintf(prefix, sizeof prefix, "%s: %s %d", qfn, ray_row ? "ray" : "segment", BAD);
            const brt_ray good_rays[N] = {good_r, good_r, good_r};
            const brt_ray *qr = ray_row ? r : good_rays;
            union {
                brt_hit p[N];
                brt_surface_hit s[N];
            } qh, qbefore;
            memset(&qh, 0x5a, sizeof qh);
            qbefore = qh;
            st = query_call(q, m, qr, &qh, N);
            assert_outcome(ctx, w->name, st, prefix, tail);
            if (st != BRT_OK) {
                assert_memory_equal(&qh, &qbefore, sizeof qh);
                continue;
            }
            /* Ray 0 is the good one: it hits one of the segments. */
            const uint32_t seg0 = surface ? qh.s[0].segment : qh.p[0].segment;
            assert_true(seg0 < N);
        }
        brt_scene_release(sc);
    }
    print_message("%zu rows x %d methods: %zu pair calls refused, %zu accepted\n", NROWS,
                  BRT_METHOD_COUNT, refused, accepted);
    brt_scene_release(good_scene);
}

/* Of several pairs outside the range, the first is named, in a batch larger than a work-group
 * of the lanes' pairs kernel; the ray of a pair is checked before its segment. */
static void test_first_bad_pair_named(void **state)
{
    brt_context *ctx = *state;
    enum { N = 5000 };
    brt_ray *r = calloc(N, sizeof *r);
    brt_curve *c = calloc(N, sizeof *c);
    brt_pair_hit *h = calloc(N, sizeof *h);
    assert_true(r && c && h);
    for (int i = 0; i < N; ++i)
        good_pair(&r[i], &c[i]);
    c[4321].cp[1][3] = -1;
    r[4321].tmin = NAN;
    r[4400].dir_x = NAN;
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        const int surface = brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE;
        assert_int_equal(pairs_call(ctx, m, r, c, h, N), BRT_ERR_INVALID_ARG);
        char want[128];
        snprintf(want, sizeof want, "%s: pair 4321, ray: tmin is NaN",
                 surface ? "brt_intersect_pairs_surface" : "brt_intersect_pairs");
        assert_string_equal(brt_last_error(ctx), want);
    }
    r[4321].tmin = 0;
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_LINEAR, r, c, h, N, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_string_equal(brt_last_error(ctx),
                        "brt_intersect_pairs: pair 4321, control point 1: radius is negative (-1)");
    c[4321].cp[1][3] = 0.1f;
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_LINEAR, r, c, h, 4400, NULL), BRT_OK);
    assert_string_equal(brt_last_error(ctx), "");
    for (int i = 0; i < 4400; ++i)
        assert_int_equal(h[i].hit, 1);
    free(r);
    free(c);
    free(h);
}

/* A camera filled by hand is checked as rays are, by brt_camera_rays and by the renders: its
 * origin, its vectors, tmax, and the rays of its corner pixels. */
static void test_camera_refused(void **state)
{
    brt_context *ctx = *state;
    brt_camera good;
    const float eye[3] = {0, 0, -5}, look[3] = {0, 0, 0}, up[3] = {0, 1, 0};
    assert_int_equal(brt_camera_look_at(&good, eye, look, up, 30, 8, 8), BRT_OK);
    brt_ray rays[64];
    assert_int_equal(brt_camera_rays(ctx, &good, 8, 8, rays), BRT_OK);
    struct {
        float *field;
        float value;
        const char *message;
    } cases[] = {
        {&good.org_x, NAN, "camera: org_x is NaN"},
        {&good.org_z, -1e20f,
         "camera: org_z is -1e+20, outside the range: |org_z| <= 2^64 (1.84e+19)"},
        {&good.du_y, INFINITY, "camera: du_y is infinite"},
        {&good.dv_z, NAN, "camera: dv_z is NaN"},
        {&good.tmax, NAN, "camera: tmax is NaN"},
        {&good.tmax, -1.0f, "camera: tmax is -1, below tmin (0)"},
        {&good.dir00_z, 1e30f,
         "camera, the ray of pixel (0, 0): direction is 1e+30 long, outside the range: 2^-32 to "
         "2^32 (2.33e-10 to 4.29e+09)"},
    };
    brt_curve c;
    brt_ray gr;
    good_pair(&gr, &c);
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, &c, NULL, 1, &sc), BRT_OK);
    brt_hit h[64];
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        const float keep = *cases[k].field;
        *cases[k].field = cases[k].value;
        char want[256];
        assert_int_equal(brt_camera_rays(ctx, &good, 8, 8, rays), BRT_ERR_INVALID_ARG);
        snprintf(want, sizeof want, "brt_camera_rays: %s", cases[k].message);
        assert_string_equal(brt_last_error(ctx), want);
        assert_int_equal(brt_scene_render(sc, BRT_METHOD_BUDAN, &good, 8, 8, h, NULL),
                         BRT_ERR_INVALID_ARG);
        snprintf(want, sizeof want, "brt_scene_render: %s", cases[k].message);
        assert_string_equal(brt_last_error(ctx), want);
        *cases[k].field = keep;
    }
    assert_int_equal(brt_scene_render(sc, BRT_METHOD_BUDAN, &good, 8, 8, h, NULL), BRT_OK);
    brt_scene_release(sc);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_class_every_method_every_call),
        cmocka_unit_test(test_first_bad_pair_named),
        cmocka_unit_test(test_camera_refused),
    };
    return cmocka_run_group_tests_name("validate", tests, test_context_setup,
                                       test_context_teardown);
}
