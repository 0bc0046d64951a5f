/* test_reference.c - the exact reference (support/ref_exact.c) against the answers computed in
 * quad precision for the stress pairs of tests/data/pairs.txt (tests/data/pairs.expected). Host
 * only. */
#include <math.h>

#include "ref_exact.h"
#include "test_common.h"

typedef struct expected {
    int hit, nmin;
    double t, s, dist, width;
    double mins[BRT_REF_MAX_MIN][4];
} expected;

static int read_expected(expected **out, size_t *n)
{
    char path[1024];
    FILE *f = fopen(test_data_path("pairs.expected", path, sizeof path), "r");
    if (!f) {
        print_error("cannot open %s\n", path);
        return -1;
    }
    size_t cap = 2048, k = 0;
    expected *e = calloc(cap, sizeof *e);
    char line[4096];
    while (e && fgets(line, sizeof line, f)) {
        if (line[0] == '#' || line[0] == '\n')
            continue;
        if (k == cap)
            break;
        expected *x = &e[k];
        char *p = line, *end;
        x->hit = (int)strtol(p, &end, 10);
        p = end;
        double v[4];
        for (int i = 0; i < 4; ++i, p = end)
            v[i] = strtod(p, &end);
        x->t = v[0], x->s = v[1], x->dist = v[2], x->width = v[3];
        x->nmin = (int)strtol(p, &end, 10);
        p = end;
        for (int m = 0; m < x->nmin && m < BRT_REF_MAX_MIN; ++m)
            for (int i = 0; i < 4; ++i, p = end)
                x->mins[m][i] = strtod(p, &end);
        ++k;
    }
    fclose(f);
    *out = e;
    *n = k;
    return e ? 0 : -1;
}

/* Long double carries 64 significant bits (5e-20) against the file's quad precision, which is
 * printed as doubles (1.1e-16). A minimum's t is a simple root of F in these cases and agrees to
 * the printing (bound 1e-12 leaves room for roots with small |F'|); distances are second order
 * in t. Tolerances are relative to L, the largest distance from the ray origin to a control
 * point, which sets the scale of every coordinate. The hit decision may differ only when
 * |dist - w| is below 1e-12 L. Measured: |t - t*| 3.3e-16, |s - s*|/L 2e-16, |dist - dist*|/L
 * 1.4e-18. */
static void test_reference_matches_quad_precision(void **state)
{
    (void)state;
    brt_pairs p;
    expected *e = NULL;
    size_t ne = 0;
    assert_int_equal(test_load_pairs(&p), 0);
    assert_int_equal(read_expected(&e, &ne), 0);
    assert_int_equal(ne, p.count);
    size_t hit_disagree = 0, nmin_disagree = 0;
    double max_t = 0, max_s = 0, max_d = 0;
    for (size_t i = 0; i < p.count; ++i) {
        brt_ref_result r;
        assert_int_equal(brt_ref_intersect(&p.rays[i], &p.curves[i], BRT_END_T0 | BRT_END_T1, &r),
                         0);
        const expected *x = &e[i];
        const double L = r.L;
        if (r.hit != x->hit) {
            if (fabs(x->dist - x->width) > 1e-12 * L) {
                print_error("pair %zu (line %zu, %s): hit %d, expected %d\n", i, p.line[i],
                            p.names[p.category[i]], r.hit, x->hit);
                ++hit_disagree;
            }
            continue;
        }
        if (r.nmin != x->nmin) {
            print_error("pair %zu (line %zu, %s): %d minima, expected %d\n", i, p.line[i],
                        p.names[p.category[i]], r.nmin, x->nmin);
            ++nmin_disagree;
            continue;
        }
        const double dt = fabs(r.min.t - x->t), ds = fabs(r.min.s - x->s) / L,
                     dd = fabs(r.min.dist - x->dist) / L;
        if (dt > max_t)
            max_t = dt;
        if (ds > max_s)
            max_s = ds;
        if (dd > max_d)
            max_d = dd;
        for (int m = 0; m < r.nmin; ++m) {
            if (fabs(r.mins[m].t - x->mins[m][0]) > 1e-12 ||
                fabs(r.mins[m].dist - x->mins[m][2]) > 1e-13 * L) {
                print_error("pair %zu (line %zu): minimum %d at t %.17g dist %.17g, expected t "
                            "%.17g dist %.17g\n",
                            i, p.line[i], m, r.mins[m].t, r.mins[m].dist, x->mins[m][0],
                            x->mins[m][2]);
                ++nmin_disagree;
            }
        }
    }
    print_message("reference vs quad precision over %zu pairs: max |t - t*| %.3g, max |s - s*|/L "
                  "%.3g, max |dist - dist*|/L %.3g\n",
                  p.count, max_t, max_s, max_d);
    assert_int_equal(hit_disagree, 0);
    assert_int_equal(nmin_disagree, 0);
    assert_true(max_t <= 1e-12);
    assert_true(max_s <= 1e-14);
    assert_true(max_d <= 1e-16);
    free(e);
    brt_pairs_free(&p);
}

/* A straight segment along x at height h above a ray along z through the origin: the distance
 * is h at every t, so the reference must return t = 0 (its stated convention for a constant
 * distance), dist = h, and the ray parameter of that point. */
static void test_reference_constant_distance(void **state)
{
    (void)state;
    brt_ray ray = {0, 0, -5, 0, 0, 0, 2, 100};
    brt_curve c = {{{-1, 0.5f, 0, 1}, {-1, 0.5f, 1, 1}, {-1, 0.5f, 2, 1}, {-1, 0.5f, 3, 1}}};
    /* P_i differ only in z, along the ray: the distance is sqrt(1.25) for every t. */
    brt_ref_result r;
    assert_int_equal(brt_ref_intersect(&ray, &c, BRT_END_T0 | BRT_END_T1, &r), 0);
    assert_int_equal(r.hit, 0);
    assert_int_equal(r.nmin, 1);
    assert_true(r.min.t == 0.0);
    assert_true(fabs(r.min.dist - sqrt(1.25)) < 1e-15);
    assert_true(fabs(r.min.s - 2.5) < 1e-15); /* (0 - (-5)) / |d| with |d| = 2 */
}

/* A segment crossing the ray at right angles: one interior minimum at the crossing, distance 0,
 * and the ends are not minima. With T0 off, an end minimum is listed but never accepted. */
static void test_reference_crossing_and_end_policy(void **state)
{
    (void)state;
    brt_ray ray = {0, 0, -1, 0, 0, 0, 1, 10};
    brt_curve c = {
        {{-1, 0, 0, 0.1f}, {-1.0f / 3, 0, 0, 0.1f}, {1.0f / 3, 0, 0, 0.1f}, {1, 0, 0, 0.1f}}};
    brt_ref_result r;
    assert_int_equal(brt_ref_intersect(&ray, &c, BRT_END_T0 | BRT_END_T1, &r), 0);
    assert_int_equal(r.hit, 1);
    assert_int_equal(r.nmin, 1);
    assert_true(fabs(r.min.t - 0.5) < 1e-15);
    assert_true(fabs(r.min.dist) < 1e-15);
    assert_true(fabs(r.min.s - 1.0) < 1e-15);

    /* Shift the segment so the crossing falls beyond t = 1: the minimum is the end t = 1. */
    brt_curve d = {
        {{-3, 0, 0, 0.1f}, {-2.5f, 0, 0, 0.1f}, {-2.0f, 0, 0, 0.1f}, {-0.05f, 0, 0, 0.1f}}};
    assert_int_equal(brt_ref_intersect(&ray, &d, BRT_END_T0 | BRT_END_T1, &r), 0);
    assert_int_equal(r.hit, 1);
    assert_true(r.min.t == 1.0);
    assert_int_equal(brt_ref_intersect(&ray, &d, BRT_END_T0, &r), 0);
    assert_int_equal(r.hit, 0); /* the end minimum is not accepted without BRT_END_T1 */
    assert_true(r.min.t == 1.0);
}

/* A root of F within rounding of the junction of the reference's two expansions (t = 1/2,
 * each used on its own half), where each expansion's sign of F is rounding. Three symmetric
 * segments, rotated and rounded to float32 (tests/test_split_roots.c, rotated, seeds 1234, 99
 * and 15): a cusp crossed at right angles to its plane on its axis, where each expansion placed
 * the root on the other's side (the minimum was lost, and t = 1, where D grows towards the end,
 * was listed as one); a cusp seen along its plane, where each placed it on its own side (two
 * minima a few ulps apart, one of them spurious, had only the first case been mended); and
 * another cusp crossed on its axis, where the root was found by both a few ulps apart and F
 * rounded to an exact zero on the sliver between them: no minimum at all was listed. Each has one
 * minimum, at t = 1/2 (sampled around below). */
static void test_reference_root_on_the_junction(void **state)
{
    (void)state;
    const brt_ray rays[3] = {{-0x1.6f5a84p-8f, 0x1.751e58p-7f, 0x1.ac4762p-9f, 0.0f,
                              -0x1.c905e6p+1f, -0x1.af0352p+4f, -0x1.12a492p+4f, INFINITY},
                             {-0x1.6d2bb6p+5f, 0x1.34fdcep+7f, -0x1.b6e588p+4f, 0.0f,
                              0x1.e476bp-3f, -0x1.644b3ep-3f, -0x1.41aa8cp-3f, 0x1.19177ep+9f},
                             {0x1.bc511p+7f, -0x1.970182p+7f, 0x1.2c6e2ap+8f, 0.0f,
                              -0x1.d52ceap-6f, 0x1.6e4a72p-15f, -0x1.70df2ap-4f, INFINITY}};
    const brt_curve curves[3] = {
        {{{-0x1.f824e8p-8f, 0x1.ae677ep-10f, -0x1.61ae02p-9f, 0x1.14179cp-14f},
          {-0x1.d458cap-8f, -0x1.e39562p-10f, -0x1.56aaep-8f, 0x1.14179cp-14f},
          {-0x1.b5ad2ep-8f, 0x1.ba02dap-10f, -0x1.867062p-9f, 0x1.14179cp-14f},
          {-0x1.0b6842p-7f, -0x1.ef30bep-10f, -0x1.4449bp-8f, 0x1.14179cp-14f}}},
        {{{0x1.08ea9cp+6f, 0x1.41cb24p+5f, -0x1.54bb58p+6f, 0x1.e419a2p-1f},
          {0x1.1acd5ap+6f, 0x1.5ab02cp+6f, -0x1.03cb04p+7f, 0x1.a7966ep-1f},
          {0x1.46a68ep+6f, 0x1.bd994p+5f, -0x1.3c51ecp+6f, 0x1.6b133ap-1f},
          {0x1.ba22dp+5f, 0x1.1cc91ep+6f, -0x1.0fffbap+7f, 0x1.2e9006p-1f}}},
        {{{0x1.396dcp+5f, -0x1.336b5cp+7f, -0x1.78361cp+7f, 0x1.29bc3ep+0f},
          {0x1.d6481ep+6f, -0x1.b70326p+7f, -0x1.c6d0f8p+5f, 0x1.29bc3ep+0f},
          {0x1.21d63ap+6f, -0x1.b6dfeep+7f, -0x1.8d70b4p+7f, 0x1.29bc3ep+0f},
          {0x1.5128c4p+6f, -0x1.338e94p+7f, -0x1.71e698p+5f, 0x1.29bc3ep+0f}}}};
    for (int k = 0; k < 3; ++k) {
        brt_ref_result r;
        assert_int_equal(brt_ref_intersect(&rays[k], &curves[k], BRT_END_T0 | BRT_END_T1, &r), 0);
        print_message("junction %d: hit %d, %d minima, t %.17g dist %.9g w %.9g\n", k, r.hit,
                      r.nmin, r.min.t, r.min.dist, r.min.width);
        assert_int_equal(r.hit, 1);
        assert_int_equal(r.nmin, 1);
        assert_true(fabs(r.min.t - 0.5) < 1e-12);
        for (int i = 1; i <= 8; ++i) {
            const double dt = ldexp(1, -2 * i);
            assert_true(brt_ref_distance(&rays[k], &curves[k], 0.5 - dt) > r.min.dist);
            assert_true(brt_ref_distance(&rays[k], &curves[k], 0.5 + dt) > r.min.dist);
        }
    }
}

static void test_reference_zero_direction(void **state)
{
    (void)state;
    brt_ray ray = {0, 0, 0, 0, 0, 0, 0, 1};
    brt_curve c = {{{0, 0, 0, 1}, {1, 0, 0, 1}, {2, 0, 0, 1}, {3, 0, 0, 1}}};
    brt_ref_result r;
    assert_int_equal(brt_ref_intersect(&ray, &c, BRT_END_T0 | BRT_END_T1, &r), -1);
    assert_int_equal(r.hit, 0);
    assert_true(isnan(brt_ref_distance(&ray, &c, 0.5)));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reference_matches_quad_precision),
        cmocka_unit_test(test_reference_constant_distance),
        cmocka_unit_test(test_reference_crossing_and_end_policy),
        cmocka_unit_test(test_reference_root_on_the_junction),
        cmocka_unit_test(test_reference_zero_direction),
    };
    return cmocka_run_group_tests_name("reference", tests, NULL, NULL);
}
