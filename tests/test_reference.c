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
        cmocka_unit_test(test_reference_zero_direction),
    };
    return cmocka_run_group_tests_name("reference", tests, NULL, NULL);
}
