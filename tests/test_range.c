/* test_range.c - the stated input range (include/bezierrt.h, "The input range") holds on both of
 * its sides for every method: the stress pairs (tests/data/pairs.txt, all 17 categories), their
 * geometry and ray origin (and tmin, tmax) scaled by 10^k for k = -30 .. 30, the direction kept.
 * Inside the range, each method's stated accuracy; outside, a refusal (BRT_ERR_INVALID_ARG, the
 * pair named), never a hit with an infinite or NaN field.
 *
 * Two sweeps:
 * - every pair, each 10^k rounded to the nearest power of two, so that the scaled float inputs
 *   are the scale-1 pairs exactly and every difference is the method's own (10^k itself moves each
 *   coordinate by up to half an ulp, which for the `faroff` pairs, 1e4 of their size from the
 *   world origin, is a different pair at each scale). The exact answer scales exactly: the
 *   reference is computed once and scaled. Inside the range budan meets its stated bounds
 *   (tests/test_budan.c: per category, no wrong decision outside the float32 band, distance
 *   error mean <= 1e-6 and max <= 1e-4 of the radius, |t - t*| <= 1e-4, thin max 0.5), phantom
 *   its own (tests/test_stability.c: at most 1 in 200 wrong, |s - s*| <= 0.004 radii and the
 *   normal within 0.25 degrees outside thin), and linear and uniform, whose accuracy is their
 *   design's, give their scale-1 answers (the same decision outside the band, the distance and
 *   t errors within 1e-3 of the scale-1 ones);
 * - 10^k itself, on a few pairs of each category, with the reference recomputed on the rounded
 *   inputs: budan's and phantom's bounds pair by pair (phantom's |s - s*| and normal bounds not
 *   on `edge`, rays grazing the tube within 1e-5 of its radius, where s moves by about 200 times
 *   the rounding of the inputs that each 10^k changes), every method's hits finite. */
#include <math.h>

#include "bezierrt.h"
#include "ref_exact.h"
#include "score.h"
#include "score_surface.h"
#include "test_common.h"

#define K_LO (-30)
#define K_HI 30
#define BOTH (BRT_END_T0 | BRT_END_T1)
#define CAPS BRT_CAPS_OPEN

/* The pair against the range, read from the header's constants (the library's own check
 * is what is under test). */
static int size_ok(double v, int lo, int hi)
{
    return v == 0 || (v >= ldexp(1, lo) && v <= ldexp(1, hi));
}
static int in_range(const brt_ray *r, const brt_curve *c)
{
    const double cmax = ldexp(1, BRT_RANGE_COORD_LOG2);
    const float o[3] = {r->org_x, r->org_y, r->org_z};
    for (int k = 0; k < 3; ++k)
        if (!(fabs((double)o[k]) <= cmax))
            return 0;
    double ext = 0;
    for (int k = 0; k < 3; ++k) {
        double lo = c->cp[0][k], hi = lo;
        for (int p = 0; p < 4; ++p) {
            if (!(fabs((double)c->cp[p][k]) <= cmax))
                return 0;
            lo = fmin(lo, c->cp[p][k]);
            hi = fmax(hi, c->cp[p][k]);
        }
        ext = fmax(ext, hi - lo);
    }
    for (int p = 0; p < 4; ++p)
        if (!size_ok(c->cp[p][3], BRT_RANGE_RADIUS_MIN_LOG2, BRT_RANGE_SIZE_MAX_LOG2))
            return 0;
    /* The direction and the interval are the scale-1 pair's, inside the range. */
    return size_ok(ext, BRT_RANGE_SIZE_MIN_LOG2, BRT_RANGE_SIZE_MAX_LOG2);
}

static void scale_pair(const brt_ray *r0, const brt_curve *c0, double lam, brt_ray *r, brt_curve *c)
{
    *r = *r0;
    r->org_x = (float)(r0->org_x * lam);
    r->org_y = (float)(r0->org_y * lam);
    r->org_z = (float)(r0->org_z * lam);
    r->tmin = (float)(r0->tmin * lam);
    r->tmax = (float)(r0->tmax * lam);
    for (int p = 0; p < 4; ++p)
        for (int k = 0; k < 4; ++k)
            c->cp[p][k] = (float)(c0->cp[p][k] * lam);
}

/* The exact answers of a pair scaled by lam (a power of two): s, the distance, the radius and L
 * scale, t and the normal do not. */
static brt_ref_result scale_ref(const brt_ref_result *r0, double lam)
{
    brt_ref_result r = *r0;
    brt_ref_min *all[BRT_REF_MAX_MIN + 1] = {&r.min};
    for (int i = 0; i < r.nmin; ++i)
        all[i + 1] = &r.mins[i];
    for (int i = 0; i <= r.nmin; ++i) {
        all[i]->s *= lam;
        all[i]->dist *= lam;
        all[i]->width *= lam;
    }
    r.L *= lam;
    return r;
}

static int is_surface(int m)
{
    return brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE;
}

static brt_status pairs_call(brt_context *ctx, int m, const brt_ray *r, const brt_curve *c,
                             void *hits, uint32_t n)
{
    if (is_surface(m))
        return brt_intersect_pairs_surface(ctx, (brt_method)m, CAPS, r, c, hits, n, NULL);
    return brt_intersect_pairs(ctx, (brt_method)m, r, c, hits, n, NULL);
}

/* No hit with an infinite or NaN field, or s outside the ray's interval. */
static void assert_hit_sane(int m, const void *hits, size_t i, const brt_ray *r)
{
    if (is_surface(m)) {
        const brt_surface_hit *h = (const brt_surface_hit *)hits + i;
        if (!(h->flags & BRT_SURFACE_HIT))
            return;
        if (!(isfinite(h->s) && isfinite(h->t) && isfinite(h->nx) && isfinite(h->ny) &&
              isfinite(h->nz) && h->s >= r->tmin && h->s <= r->tmax && h->t >= 0 && h->t <= 1))
            fail_msg("phantom: pair %zu: hit s %g t %g", i, (double)h->s, (double)h->t);
    } else {
        const brt_pair_hit *h = (const brt_pair_hit *)hits + i;
        if (!h->hit)
            return;
        if (!(isfinite(h->s) && isfinite(h->t) && isfinite(h->dist) && h->s >= r->tmin &&
              h->s <= r->tmax && h->t >= 0 && h->t <= 1))
            fail_msg("%s: pair %zu: hit s %g t %g dist %g", brt_method_name((brt_method)m), i,
                     (double)h->s, (double)h->t, (double)h->dist);
    }
}

/* The refusal of pairs outside the range: each alone, named pair 0, the hit untouched; and the
 * whole batch, naming the first. */
static void assert_refused(brt_context *ctx, int m, const brt_ray *r, const brt_curve *c,
                           const int *in, size_t n)
{
    const char *fn = is_surface(m) ? "brt_intersect_pairs_surface" : "brt_intersect_pairs";
    char want[96];
    size_t first = n;
    for (size_t i = 0; i < n; ++i) {
        if (in[i])
            continue;
        if (first == n)
            first = i;
        brt_surface_hit h, before; /* the larger of the two hit types */
        memset(&h, 0x5a, sizeof h);
        before = h;
        const brt_status st = pairs_call(ctx, m, &r[i], &c[i], &h, 1);
        snprintf(want, sizeof want, "%s: pair 0, ", fn);
        if (st != BRT_ERR_INVALID_ARG || strncmp(brt_last_error(ctx), want, strlen(want)) != 0)
            fail_msg("%s: pair %zu outside the range: %s \"%s\"", brt_method_name((brt_method)m), i,
                     brt_status_string(st), brt_last_error(ctx));
        assert_memory_equal(&h, &before, sizeof h);
    }
    if (first == n)
        return;
    void *hits = calloc(n, sizeof(brt_surface_hit));
    assert_non_null(hits);
    assert_int_equal(pairs_call(ctx, m, r, c, hits, (uint32_t)n), BRT_ERR_INVALID_ARG);
    snprintf(want, sizeof want, "%s: pair %zu, ", fn, first);
    assert_true(strncmp(brt_last_error(ctx), want, strlen(want)) == 0);
    free(hits);
}

/* Per method, over the sweep: scales with some pair inside and with some pair refused. */
typedef struct sides {
    int scales_in, scales_out;
    size_t pairs_in, pairs_out;
} sides;

static void report_sides(const sides *sd)
{
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        print_message("%-8s %2d scales with pairs inside (%zu pairs), %2d with pairs refused "
                      "(%zu)\n",
                      brt_method_name((brt_method)m), sd[m].scales_in, sd[m].pairs_in,
                      sd[m].scales_out, sd[m].pairs_out);
        /* Both sides are exercised: scale 1 and its neighbours inside, the sweep's ends out. */
        assert_true(sd[m].scales_in >= 5);
        assert_true(sd[m].scales_out >= 20);
    }
}

static void test_scales_by_powers_of_two(void **state)
{
    brt_context *ctx = *state;
    brt_pairs p;
    assert_int_equal(test_load_pairs(&p), 0);
    const size_t n = p.count;
    int thin = -1;
    for (int c = 0; c < p.ncat; ++c)
        if (strcmp(p.names[c], "thin") == 0)
            thin = c;
    assert_true(thin >= 0);
    /* Scale 1: the exact answers and every method's own. */
    brt_ref_result *ref = calloc(n, sizeof *ref);
    brt_ref_surface_hit *sref = calloc(n, sizeof *sref);
    brt_pair_hit *h1[BRT_METHOD_COUNT] = {NULL};
    brt_ray *r = calloc(n, sizeof *r);
    brt_curve *c = calloc(n, sizeof *c);
    int *in = calloc(n, sizeof *in);
    brt_pair_hit *h = calloc(n, sizeof *h);
    brt_surface_hit *sh = calloc(n, sizeof *sh);
    brt_ray *rin = calloc(n, sizeof *rin);
    brt_curve *cin = calloc(n, sizeof *cin);
    size_t *idx = calloc(n, sizeof *idx);
    assert_true(ref && sref && r && c && in && h && sh && rin && cin && idx);
    for (size_t i = 0; i < n; ++i) {
        brt_ref_intersect(&p.rays[i], &p.curves[i], BOTH, &ref[i]);
        assert_int_equal(brt_ref_surface(&p.rays[i], &p.curves[i], CAPS, BOTH, &sref[i]), 0);
    }
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        if (is_surface(m))
            continue;
        h1[m] = calloc(n, sizeof *h1[m]);
        assert_non_null(h1[m]);
        assert_int_equal(pairs_call(ctx, m, p.rays, p.curves, h1[m], (uint32_t)n), BRT_OK);
    }
    sides sd[BRT_METHOD_COUNT];
    memset(sd, 0, sizeof sd);
    for (int k = K_LO; k <= K_HI; ++k) {
        const int e = (int)lround(k * log2(10.0));
        const double lam = ldexp(1, e);
        for (size_t i = 0; i < n; ++i)
            scale_pair(&p.rays[i], &p.curves[i], lam, &r[i], &c[i]);
        for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
            size_t nin = 0;
            for (size_t i = 0; i < n; ++i) {
                in[i] = in_range(&r[i], &c[i]);
                if (in[i]) {
                    rin[nin] = r[i];
                    cin[nin] = c[i];
                    idx[nin++] = i;
                }
            }
            sd[m].scales_in += nin > 0;
            sd[m].scales_out += nin < n;
            sd[m].pairs_in += nin;
            sd[m].pairs_out += n - nin;
            if (k == 0) /* every stress pair is inside the range */
                assert_int_equal(nin, n);
            assert_refused(ctx, m, r, c, in, n);
            if (nin == 0)
                continue;
            void *out = is_surface(m) ? (void *)sh : (void *)h;
            assert_int_equal(pairs_call(ctx, m, rin, cin, out, (uint32_t)nin), BRT_OK);
            brt_score cat[BRT_PAIRS_MAX_CATEGORIES];
            brt_surface_score ss;
            memset(cat, 0, sizeof cat);
            memset(&ss, 0, sizeof ss);
            for (size_t j = 0; j < nin; ++j) {
                const size_t i = idx[j];
                assert_hit_sane(m, out, j, &rin[j]);
                if (is_surface(m)) {
                    brt_ref_surface_hit rs = sref[i];
                    rs.s *= lam;
                    brt_surface_score one;
                    memset(&one, 0, sizeof one);
                    brt_surface_score_add(&one, &rin[j], &cin[j], CAPS, BOTH, &rs, &sh[j], i);
                    brt_surface_score_add(&ss, &rin[j], &cin[j], CAPS, BOTH, &rs, &sh[j], i);
                    if (p.category[i] != thin && one.scored &&
                        (one.s_err_max > 0.004 || one.n_err_max > 0.25))
                        fail_msg("phantom, scale 2^%d: pair %zu (line %zu): |s - s*| %g radii, "
                                 "normal %g degrees",
                                 e, i, p.line[i], one.s_err_max, one.n_err_max);
                    continue;
                }
                const brt_ref_result rr = scale_ref(&ref[i], lam);
                brt_score_add(&cat[p.category[i]], &rin[j], &cin[j], &rr, &h[j], i);
                if (m == BRT_METHOD_BUDAN)
                    continue;
                /* linear and uniform: their answer at scale 1, up to float32 (a decision outside
                 * the band is the same, the errors within 1e-3 of the scale-1 ones). */
                brt_score now, then;
                memset(&now, 0, sizeof now);
                memset(&then, 0, sizeof then);
                brt_score_add(&now, &rin[j], &cin[j], &rr, &h[j], i);
                brt_score_add(&then, &p.rays[i], &p.curves[i], &ref[i], &h1[m][i], i);
                if ((h[j].hit != h1[m][i].hit && !brt_score_in_band(&rin[j], &rr)) ||
                    (now.scored && then.scored &&
                     (now.dist_err_max > then.dist_err_max + 1e-3 ||
                      now.t_err_max > then.t_err_max + 1e-3)))
                    fail_msg("%s, scale 2^%d: pair %zu (line %zu): hit %u (scale 1: %u), "
                             "distance error %g (%g), |t - t*| %g (%g)",
                             brt_method_name((brt_method)m), e, i, p.line[i], h[j].hit,
                             h1[m][i].hit, now.dist_err_max, then.dist_err_max, now.t_err_max,
                             then.t_err_max);
            }
            if (is_surface(m)) {
                if (brt_surface_score_wrong(&ss) > nin / 200)
                    fail_msg("phantom, scale 2^%d: %zu of %zu wrong", e,
                             brt_surface_score_wrong(&ss), nin);
                continue;
            }
            if (m != BRT_METHOD_BUDAN)
                continue;
            for (int g = 0; g < p.ncat; ++g) {
                const brt_score *s = &cat[g];
                const double mean = brt_score_dist_err_mean(s);
                if (brt_score_wrong(s) != 0 ||
                    (g == thin ? s->dist_err_max > 0.5
                               : mean > 1e-6 || s->dist_err_max > 1e-4 || s->t_err_max > 1e-4))
                    fail_msg("budan, scale 2^%d, %s: %zu wrong, distance error mean %g max %g, "
                             "|t - t*| %g (worst: line %zu)",
                             e, p.names[g], brt_score_wrong(s), mean, s->dist_err_max, s->t_err_max,
                             p.line[s->worst_index]);
            }
        }
    }
    report_sides(sd);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m)
        free(h1[m]);
    free(ref);
    free(sref);
    free(r);
    free(c);
    free(in);
    free(h);
    free(sh);
    free(rin);
    free(cin);
    free(idx);
    brt_pairs_free(&p);
}

#define PER_CATEGORY 3

static void test_scales_by_powers_of_ten(void **state)
{
    brt_context *ctx = *state;
    brt_pairs p;
    assert_int_equal(test_load_pairs(&p), 0);
    brt_ray r0[BRT_PAIRS_MAX_CATEGORIES * PER_CATEGORY], r[BRT_PAIRS_MAX_CATEGORIES * PER_CATEGORY];
    brt_curve c0[BRT_PAIRS_MAX_CATEGORIES * PER_CATEGORY],
        c[BRT_PAIRS_MAX_CATEGORIES * PER_CATEGORY];
    int cat[BRT_PAIRS_MAX_CATEGORIES * PER_CATEGORY], count[BRT_PAIRS_MAX_CATEGORIES] = {0};
    size_t line[BRT_PAIRS_MAX_CATEGORIES * PER_CATEGORY], n = 0;
    int thin = -1, edge = -1;
    for (int g = 0; g < p.ncat; ++g) {
        if (strcmp(p.names[g], "thin") == 0)
            thin = g;
        if (strcmp(p.names[g], "edge") == 0)
            edge = g;
    }
    for (size_t i = 0; i < p.count; ++i)
        if (count[p.category[i]]++ < PER_CATEGORY) {
            r0[n] = p.rays[i];
            c0[n] = p.curves[i];
            cat[n] = p.category[i];
            line[n++] = p.line[i];
        }
    assert_int_equal(n, (size_t)p.ncat * PER_CATEGORY);
    sides sd[BRT_METHOD_COUNT];
    memset(sd, 0, sizeof sd);
    for (int k = K_LO; k <= K_HI; ++k) {
        const double lam = pow(10, k);
        for (size_t i = 0; i < n; ++i)
            scale_pair(&r0[i], &c0[i], lam, &r[i], &c[i]);
        for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
            int in[BRT_PAIRS_MAX_CATEGORIES * PER_CATEGORY];
            size_t nin = 0;
            for (size_t i = 0; i < n; ++i)
                nin += in[i] = in_range(&r[i], &c[i]);
            sd[m].scales_in += nin > 0;
            sd[m].scales_out += nin < n;
            sd[m].pairs_in += nin;
            sd[m].pairs_out += n - nin;
            assert_refused(ctx, m, r, c, in, n);
            for (size_t i = 0; i < n; ++i) {
                if (!in[i])
                    continue;
                union {
                    brt_pair_hit p;
                    brt_surface_hit s;
                } out;
                assert_int_equal(pairs_call(ctx, m, &r[i], &c[i], &out, 1), BRT_OK);
                assert_hit_sane(m, &out, 0, &r[i]);
                if (is_surface(m)) {
                    brt_ref_surface_hit rs;
                    assert_int_equal(brt_ref_surface(&r[i], &c[i], CAPS, BOTH, &rs), 0);
                    brt_surface_score one;
                    memset(&one, 0, sizeof one);
                    brt_surface_score_add(&one, &r[i], &c[i], CAPS, BOTH, &rs, &out.s, i);
                    if (brt_surface_score_wrong(&one) ||
                        (cat[i] != thin && cat[i] != edge && one.scored &&
                         (one.s_err_max > 0.004 || one.n_err_max > 0.25)))
                        fail_msg("phantom, scale 1e%d: line %zu: %zu wrong, |s - s*| %g radii, "
                                 "normal %g degrees",
                                 k, line[i], brt_surface_score_wrong(&one), one.s_err_max,
                                 one.n_err_max);
                } else if (m == BRT_METHOD_BUDAN) {
                    brt_ref_result rr;
                    brt_ref_intersect(&r[i], &c[i], BOTH, &rr);
                    brt_score one;
                    memset(&one, 0, sizeof one);
                    brt_score_add(&one, &r[i], &c[i], &rr, &out.p, i);
                    if (brt_score_wrong(&one) ||
                        (cat[i] == thin ? one.dist_err_max > 0.5
                                        : one.dist_err_max > 1e-4 || one.t_err_max > 1e-4))
                        fail_msg("budan, scale 1e%d: line %zu: %zu wrong, distance error %g, "
                                 "|t - t*| %g",
                                 k, line[i], brt_score_wrong(&one), one.dist_err_max,
                                 one.t_err_max);
                }
            }
        }
    }
    report_sides(sd);
    brt_pairs_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_scales_by_powers_of_two),
        cmocka_unit_test(test_scales_by_powers_of_ten),
    };
    return cmocka_run_group_tests_name("range", tests, test_context_setup, test_context_teardown);
}
