/* test_budan.c - the budan intersector (library, default build) against the exact reference on
 * every pair of the test data and on seeded random pairs, with bounds per category.
 *
 * Bounds, and where they come from (u = 2^-24 = 6e-8):
 * - hit/miss: no disagreement outside the float32 band of support/score.h (1e-6 w + 4u L: the
 *   kernel's coordinates carry ~u L of rounding; the worst flip seen is 0.92 u L).
 * - distance error |dist(t) - dist*| / w: the goal, mean <= 1e-6 and max <= 1e-4, in every
 *   category but `thin`. With K = 8 bisections the bracket is below 2^-8 of the slab interval and
 *   one Ridders step is then good to float32 rounding of F; the distance is second order in the
 *   t error. Measured: mean <= 2.6e-7, max <= 1.6e-5 (unnormalized), 2.7e-7 in coincident.
 * - |t - t*| <= 1e-4 outside `thin` (measured 1.1e-5, on grazing rays where D is flat).
 * - thin (radius 1e-6..3e-5 at distance ~5): a float32 t near 0.5 resolves 3e-8, which moves the
 *   closest point by |C'| * 3e-8 ~ 1e-7, a tenth of the smallest radius; the bound is half the
 *   radius (measured max 0.098, mean 4e-3), reported as the floor of a single float32 t. */
#include <math.h>

#include "bezierrt.h"
#include "ref_exact.h"
#include "score.h"
#include "test_common.h"

#define GOAL_MEAN 1e-6
#define GOAL_MAX 1e-4
#define GOAL_T 1e-4
#define THIN_MAX 0.5

static void score_all(brt_context *ctx, const brt_ray *rays, const brt_curve *curves, size_t n,
                      const int *category, int ncat, brt_score *total, brt_score *cat)
{
    brt_pair_hit *hits = calloc(n, sizeof *hits);
    assert_non_null(hits);
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, rays, curves, hits, (uint32_t)n,
                                         NULL),
                     BRT_OK);
    memset(total, 0, sizeof *total);
    if (cat)
        memset(cat, 0, (size_t)ncat * sizeof *cat);
    for (size_t i = 0; i < n; ++i) {
        brt_ref_result r;
        brt_ref_intersect(&rays[i], &curves[i], BRT_END_T0 | BRT_END_T1, &r);
        brt_score_add(total, &rays[i], &curves[i], &r, &hits[i], i);
        if (cat)
            brt_score_add(&cat[category[i]], &rays[i], &curves[i], &r, &hits[i], i);
    }
    free(hits);
}

static void test_budan_matches_reference_per_category(void **state)
{
    brt_context *ctx = *state;
    brt_pairs p;
    assert_int_equal(test_load_pairs(&p), 0);
    brt_score total, cat[BRT_PAIRS_MAX_CATEGORIES];
    score_all(ctx, p.rays, p.curves, p.count, p.category, p.ncat, &total, cat);
    int failures = 0;
    print_message("%-13s %5s %5s %5s %5s %10s %10s %10s\n", "category", "pairs", "hits", "wrong",
                  "band", "dist mean", "dist max", "|t-t*|");
    for (int c = 0; c < p.ncat; ++c) {
        const brt_score *s = &cat[c];
        const int thin = strcmp(p.names[c], "thin") == 0;
        const double mean = brt_score_dist_err_mean(s);
        print_message("%-13s %5zu %5zu %5zu %5zu %10.3g %10.3g %10.3g\n", p.names[c], s->pairs,
                      s->hits, brt_score_wrong(s), s->band, mean, s->dist_err_max, s->t_err_max);
        if (brt_score_wrong(s) != 0) {
            print_error(
                "%s: %zu false hits, %zu false misses, %zu farther minima outside the band\n",
                p.names[c], s->false_hits, s->false_misses, s->far);
            ++failures;
        }
        if (thin ? s->dist_err_max > THIN_MAX
                 : (mean > GOAL_MEAN || s->dist_err_max > GOAL_MAX || s->t_err_max > GOAL_T)) {
            print_error("%s: distance error mean %.3g max %.3g, |t - t*| %.3g over the bound\n",
                        p.names[c], mean, s->dist_err_max, s->t_err_max);
            ++failures;
        }
        /* Every category but nearmiss and clipped has hits to score; a bound met on no hits
         * proves nothing. */
        if (strcmp(p.names[c], "nearmiss") != 0)
            assert_true(s->scored > 0);
    }
    assert_int_equal(total.pairs, 1700);
    assert_int_equal(failures, 0);
    brt_pairs_free(&p);
}

/* A random cubic in [-1,1]^3 with radius 0.002..0.05 (constant or tapered), and a ray from 3..10
 * away aimed at a random curve point, offset by up to 2 radii: about half hit. */
static void random_pair(unsigned long long *st, brt_ray *ray, brt_curve *c)
{
    const double r0 = 0.002 + 0.048 * test_rand(st);
    const int tapered = test_rand(st) < 0.3;
    for (int i = 0; i < 4; ++i) {
        for (int k = 0; k < 3; ++k)
            c->cp[i][k] = (float)(2 * test_rand(st) - 1);
        c->cp[i][3] = (float)(tapered ? r0 * (1 - i / 3.5) : r0);
    }
    const double t = test_rand(st), s = 1 - t;
    const double b[4] = {s * s * s, 3 * s * s * t, 3 * s * t * t, t * t * t};
    double aim[3] = {0, 0, 0};
    for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k)
            aim[k] += b[i] * c->cp[i][k];
    double dir[3], n = 0;
    for (int k = 0; k < 3; ++k) {
        dir[k] = 2 * test_rand(st) - 1;
        n += dir[k] * dir[k];
    }
    n = sqrt(n);
    const double dist = 3 + 7 * test_rand(st), off = 2 * r0 * test_rand(st);
    double o[3];
    for (int k = 0; k < 3; ++k) {
        dir[k] /= n;
        o[k] = aim[k] - dist * dir[k] + off * (2 * test_rand(st) - 1);
    }
    *ray = (brt_ray){(float)o[0], (float)o[1], (float)o[2], 0.0f, (float)dir[0], (float)dir[1],
                     (float)dir[2], INFINITY};
}

static void test_budan_matches_reference_on_random_pairs(void **state)
{
    brt_context *ctx = *state;
    enum { N = 20000 };
    brt_ray *rays = calloc(N, sizeof *rays);
    brt_curve *curves = calloc(N, sizeof *curves);
    unsigned long long st = test_seed(20261212) | 1;
    for (int i = 0; i < N; ++i)
        random_pair(&st, &rays[i], &curves[i]);
    brt_score s;
    score_all(ctx, rays, curves, N, NULL, 0, &s, NULL);
    print_message("random: %d pairs, %zu hits, %zu wrong, %zu in band, distance error mean %.3g "
                  "max %.3g, |t-t*| %.3g\n",
                  N, s.hits, brt_score_wrong(&s), s.band, brt_score_dist_err_mean(&s),
                  s.dist_err_max, s.t_err_max);
    assert_true(s.hits > N / 4);
    assert_int_equal(brt_score_wrong(&s), 0);
    assert_true(brt_score_dist_err_mean(&s) <= GOAL_MEAN);
    assert_true(s.dist_err_max <= GOAL_MAX);
    assert_true(s.t_err_max <= GOAL_T);
    free(rays);
    free(curves);
}

/* A miss is reported as hit 0 with NaN fields. A zero direction is refused (include/bezierrt.h,
 * "The input range"), the hits left as they were. */
static void test_budan_miss_fields(void **state)
{
    brt_context *ctx = *state;
    brt_ray rays[2] = {{0, 5, -5, 0, 0, 0, 1, 100}, {0, 0, -5, 0, 0, 0, 0, 100}};
    brt_curve c = {{{-1, 0, 0, 0.1f}, {-0.3f, 0, 0, 0.1f}, {0.3f, 0, 0, 0.1f}, {1, 0, 0, 0.1f}}};
    brt_curve curves[2] = {c, c};
    brt_pair_hit h[2];
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, rays, curves, h, 1, NULL), BRT_OK);
    assert_int_equal(h[0].hit, 0);
    assert_true(isnan(h[0].t) && isnan(h[0].s) && isnan(h[0].dist));
    memset(h, 0x5a, sizeof h);
    const brt_pair_hit before = h[1];
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, rays, curves, h, 2, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_string_equal(brt_last_error(ctx), "brt_intersect_pairs: pair 1, ray: direction is zero");
    assert_memory_equal(&h[1], &before, sizeof before);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_budan_matches_reference_per_category),
        cmocka_unit_test(test_budan_matches_reference_on_random_pairs),
        cmocka_unit_test(test_budan_miss_fields),
    };
    return cmocka_run_group_tests_name("budan", tests, test_context_setup, test_context_teardown);
}
