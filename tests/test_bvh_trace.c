/* test_bvh_trace.c - device traversal of a scene: closest and any hits against brute force
 * for every method, loops cut into stretches, the strand joint policy and rays inside strands
 * against the exact reference, scene API errors, rays that cannot hit, and PoCL's CPU paths. */
#include <math.h>

#include "bezierrt.h"
#include "bvh_common.h"
#include "ref_exact.h"
#include "scene_io.h"
#include "test_common.h"
#include "trace_ref.h"

static void test_traversal_matches_brute_force(void **state)
{
    brt_context *ctx = *state;
    bvh_rng = test_seed(4711) | 1;
    enum { NSEG = 600, NRAY = 300 };
    brt_curve *c = bvh_random_soup(NSEG, 1, 0.15f, 0.02f);
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    int cls[NRAY];
    for (int i = 0; i < NRAY; ++i) {
        const brt_curve *aim = &c[(size_t)i * 7 % NSEG];
        float o[3], d[3], n = 0;
        for (int k = 0; k < 3; ++k) {
            o[k] = bvh_frand(-4, 4);
            float target =
                0.5f * (aim->cp[1][k] + aim->cp[2][k]) + (i % 3 == 0 ? bvh_frand(-1, 1) : 0);
            d[k] = target - o[k];
            n += d[k] * d[k];
        }
        cls[i] = i % 4 == 1;
        if (cls[i]) {
            /* Along an axis, through the target: the other two direction components zero, of
             * either sign (infinite reciprocals in the slab tests). */
            const int a = i % 3;
            const float sign = (i / 4) % 2 ? 1.0f : -1.0f;
            for (int k = 0; k < 3; ++k) {
                const float target = o[k] + d[k];
                d[k] = k == a ? sign : ((i / 8) % 2 ? -0.0f : 0.0f);
                o[k] = k == a ? target - 3.0f * sign : target;
            }
        }
        rays[i] = (brt_ray){o[0], o[1], o[2], 0, d[0], d[1], d[2], i % 5 == 0 ? 0.9f : INFINITY};
    }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    /* Most of these bent segments are cut into stretches, each its own reference: the
     * closest hit over a segment's references must still be brute force's. */
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
    print_message("traversal: %d segments, %u references\n", NSEG, info.references);
    assert_true(info.references > 3 * NSEG / 2);
    int hits[BRT_METHOD_COUNT][BVH_MAX_CLASSES];
    bvh_match_brute_force(ctx, sc, c, NSEG, rays, NRAY, cls, hits);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        print_message("traversal %s: %d of %d rays hit (%d of the %d along an axis), all as "
                      "brute force\n",
                      brt_method_name((brt_method)m), hits[m][0] + hits[m][1], NRAY, hits[m][1],
                      NRAY / 4);
        assert_true(hits[m][0] + hits[m][1] > NRAY / 4);
        assert_true(hits[m][1] > NRAY / 16);
    }
    free(rays);
    free(c);
    brt_scene_release(sc);
}

/* Loops cut into stretches: 48 planar self-crossing segments (P1 and P2 far out on either
 * side of the chord, mirror images about its middle, so that the loop crosses itself at t* and
 * 1 - t*, t* about 0.1), each turned at random and 20 apart, so that each of their rays meets
 * that loop alone (s < 5): half from a point of the loop's box grown by 0.5 through a point of
 * its centreline, half from the crossing, inside both tubes there, in any direction. Most loops
 * get 4 references; a ray from the crossing starts in the boxes of the first and last quarters
 * alike, and its nearest crossing (the nearer wall of the two tubes) lies as often in the one
 * traversal visits second. The closest hit must still be brute force's, for every method:
 * each reference tests the whole segment, which is what lets traversal skip the segment of
 * its closest hit (a reference that searched only its own stretch would lose the nearer
 * crossings there). */
static void test_cut_loops_match_brute_force(void **state)
{
    brt_context *ctx = *state;
    bvh_rng = test_seed(1618) | 1;
    enum { NSEG = 48, PER = 12, NRAY = NSEG * PER };
    const double loop[4][2] = {{0, 0}, {2.2, 1.6}, {-1.2, 1.6}, {1, 0}};
    /* The self-crossing: x(t*) = 1/2 for t* in (0.05, 0.2) (the mirror image is 1 - t*). */
    double lo = 0.05, hi = 0.2, xy[2] = {0, 0};
    for (int it = 0; it < 60; ++it) {
        const double t = 0.5 * (lo + hi), u = 1 - t;
        const double w[4] = {u * u * u, 3 * u * u * t, 3 * u * t * t, t * t * t};
        for (int k = 0; k < 2; ++k)
            xy[k] = w[0] * loop[0][k] + w[1] * loop[1][k] + w[2] * loop[2][k] + w[3] * loop[3][k];
        if (xy[0] < 0.5)
            lo = t;
        else
            hi = t;
    }
    brt_curve c[NSEG];
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    int cls[NRAY];
    for (int i = 0; i < NSEG; ++i) {
        const double at[3] = {20.0 * (i % 4), 20.0 * (i / 4 % 4), 20.0 * (i / 16)};
        /* A random rotation: the plane of the loop spanned by a and b. */
        double a[3] = {bvh_frand(-1, 1), bvh_frand(-1, 1), bvh_frand(-1, 1)}, b[3], z[3];
        double l = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        for (int k = 0; k < 3; ++k)
            a[k] /= l;
        const double v[3] = {bvh_frand(-1, 1), bvh_frand(-1, 1), bvh_frand(-1, 1)};
        z[0] = a[1] * v[2] - a[2] * v[1], z[1] = a[2] * v[0] - a[0] * v[2];
        z[2] = a[0] * v[1] - a[1] * v[0];
        l = sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
        for (int k = 0; k < 3; ++k)
            z[k] /= l;
        b[0] = z[1] * a[2] - z[2] * a[1], b[1] = z[2] * a[0] - z[0] * a[2];
        b[2] = z[0] * a[1] - z[1] * a[0];
        const float r = bvh_frand(0.03f, 0.08f);
        for (int q = 0; q < 4; ++q) {
            for (int k = 0; k < 3; ++k)
                c[i].cp[q][k] = (float)(at[k] + loop[q][0] * a[k] + loop[q][1] * b[k]);
            c[i].cp[q][3] = r;
        }
        for (int j = 0; j < PER; ++j) {
            double o[3], d[3], dl = 0;
            cls[i * PER + j] = j & 1;
            if (j & 1) {
                /* From within r / 2 of the crossing, any direction. */
                for (int k = 0; k < 3; ++k) {
                    o[k] = at[k] + xy[0] * a[k] + xy[1] * b[k] + bvh_frand(-0.25f, 0.25f) * r;
                    d[k] = bvh_frand(-1, 1);
                    dl += d[k] * d[k];
                }
            } else {
                const double t = bvh_frand(0, 1), u = 1 - t;
                const double w[4] = {u * u * u, 3 * u * u * t, 3 * u * t * t, t * t * t};
                for (int k = 0; k < 3; ++k) {
                    double blo = c[i].cp[0][k], bhi = blo, p = 0;
                    for (int q = 0; q < 4; ++q) {
                        blo = fmin(blo, c[i].cp[q][k]);
                        bhi = fmax(bhi, c[i].cp[q][k]);
                        p += w[q] * c[i].cp[q][k];
                    }
                    o[k] = bvh_frand((float)blo - 0.5f, (float)bhi + 0.5f);
                    d[k] = p - o[k];
                    dl += d[k] * d[k];
                }
            }
            dl = sqrt(dl);
            rays[i * PER + j] =
                (brt_ray){(float)o[0],        (float)o[1],        (float)o[2],        0,
                          (float)(d[0] / dl), (float)(d[1] / dl), (float)(d[2] / dl), 5.0f};
        }
    }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
    print_message("cut loops: %d segments, %u references\n", NSEG, info.references);
    assert_true(info.references >= 3 * NSEG);
    int hits[BRT_METHOD_COUNT][BVH_MAX_CLASSES];
    bvh_match_brute_force(ctx, sc, c, NSEG, rays, NRAY, cls, hits);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        print_message("cut loops %s: of %d rays each, %d through the centreline and %d from "
                      "the crossing hit, all as brute force\n",
                      brt_method_name((brt_method)m), NRAY / 2, hits[m][0], hits[m][1]);
        assert_true(hits[m][0] > NRAY / 4);
    }
    /* Every ray from inside the tubes crosses a wall on its way out. */
    assert_int_equal(hits[BRT_METHOD_PHANTOM][1], NRAY / 2);
    free(rays);
    brt_scene_release(sc);
}

/* Joints of C1 strands: with the strand-end policy (an end counts only on a strand's own first
 * and last segment) dropping the interior end minima never loses a hit (no gap), never leaves
 * two accepted minima at one point (no double hit), and removes the spurious ones that counting
 * every end would add; budan's traversal with the policy agrees with the reference. */
static void test_strand_joints_no_gap_no_double(void **state)
{
    brt_context *ctx = *state;
    bvh_rng = test_seed(2718) | 1;
    brt_scene_data sd;
    brt_scene_data_init(&sd, "joints");
    enum { STRANDS = 40, PTS = 9 };
    for (int s = 0; s < STRANDS; ++s) {
        float p[PTS][4];
        for (int i = 0; i < PTS; ++i) {
            p[i][0] = 0.1f * (float)s + 0.05f * sinf((float)i + (float)s);
            p[i][1] = 1.0f - 0.25f * (float)i;
            p[i][2] = 0.1f * cosf(0.7f * (float)i + (float)s);
            p[i][3] = 0.01f;
        }
        assert_int_equal(brt_scene_add_strand(&sd, (const float(*)[4])p, PTS), 0);
    }
    brt_scene_data_finish(&sd);
    /* C1 joints: the end of one segment is the start of the next, tangents equal. */
    for (size_t k = 0; k < sd.nstrands; ++k)
        for (size_t i = sd.strand_first[k]; i + 1 < sd.strand_first[k + 1]; ++i)
            for (int j = 0; j < 3; ++j) {
                assert_true(sd.curves[i].cp[3][j] == sd.curves[i + 1].cp[0][j]);
                assert_true(fabsf((sd.curves[i].cp[3][j] - sd.curves[i].cp[2][j]) -
                                  (sd.curves[i + 1].cp[1][j] - sd.curves[i + 1].cp[0][j])) < 1e-6f);
            }
    enum { NRAY = 800 };
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    for (int i = 0; i < NRAY; ++i) {
        /* Aim at a joint (or near one), from the side. */
        const size_t seg = (size_t)i % sd.nseg;
        const float *j = sd.curves[seg].cp[3];
        float o[3] = {j[0] + bvh_frand(-0.5f, 0.5f), j[1] + bvh_frand(-0.5f, 0.5f), 3};
        float d[3] = {j[0] + bvh_frand(-0.012f, 0.012f) - o[0],
                      j[1] + bvh_frand(-0.012f, 0.012f) - o[1], j[2] - o[2]};
        rays[i] = (brt_ray){o[0], o[1], o[2], 0, d[0], d[1], d[2], INFINITY};
    }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, sd.curves, sd.ends, (uint32_t)sd.nseg, &sc), BRT_OK);
    brt_hit *hits = calloc(NRAY, sizeof *hits);
    assert_int_equal(
        brt_scene_intersect(sc, BRT_METHOD_BUDAN, BRT_QUERY_CLOSEST, rays, hits, NRAY, NULL),
        BRT_OK);
    int spurious = 0, ref_hits = 0, disagree = 0;
    for (int i = 0; i < NRAY; ++i) {
        int hit_policy = 0, hit_all = 0, accepted_at_joint = 0;
        double best = INFINITY;
        for (size_t k = 0; k < sd.nseg; ++k) {
            brt_ref_result a, b;
            brt_ref_intersect(&rays[i], &sd.curves[k], sd.ends[k], &a);
            brt_ref_intersect(&rays[i], &sd.curves[k], BRT_END_T0 | BRT_END_T1, &b);
            hit_policy |= a.hit;
            hit_all |= b.hit;
            if (a.hit && a.min.s < best)
                best = a.min.s;
            for (int m = 0; m < b.nmin; ++m) {
                const brt_ref_min *x = &b.mins[m];
                const int interior_end = (x->t == 1 && !(sd.ends[k] & BRT_END_T1)) ||
                                         (x->t == 0 && !(sd.ends[k] & BRT_END_T0));
                if (interior_end && x->dist <= x->width)
                    ++spurious;
            }
            for (int m = 0; m < a.nmin; ++m) {
                const brt_ref_min *x = &a.mins[m];
                if (x->counts && x->dist <= x->width && (x->t == 0 || x->t == 1))
                    ++accepted_at_joint;
            }
        }
        assert_int_equal(hit_policy, hit_all); /* no gap */
        assert_true(accepted_at_joint <= 1);   /* never two at one joint */
        ref_hits += hit_policy;
        if ((hits[i].segment != BRT_NO_HIT) != hit_policy)
            ++disagree;
        else if (hit_policy)
            assert_true(fabs(hits[i].s - best) <= 1e-5 * best);
    }
    print_message("joints: %d of %d rays hit; %d interior end minima that counting every end "
                  "would accept, none with the policy; budan disagrees on %d\n",
                  ref_hits, NRAY, spurious, disagree);
    assert_true(ref_hits > NRAY / 4);
    assert_true(spurious > 0); /* the case exercises the policy */
    assert_int_equal(disagree, 0);
    free(rays);
    free(hits);
    brt_scene_release(sc);
    brt_scene_data_free(&sd);
}

/* Surface semantics, rays that run inside a strand across its joints: in through the open end
 * of a strand (caps open) or from a start inside the tube (sphere caps), along the axis at a
 * small angle, out through the wall of a later segment. Phantom follows the cone's far
 * crossings only where the ray can be inside a segment's tube (its start is within the hull, or
 * it passes an end's disk); this checks that no such exit is lost, against the exact reference
 * over the whole scene. The rays from outside are also traced with flat caps, where they meet
 * the cap closing the strand's end instead. */
static void test_surface_rays_inside_strands(void **state)
{
    brt_context *ctx = *state;
    bvh_rng = test_seed(1618) | 1;
    brt_scene_data sd;
    brt_scene_data_init(&sd, "inside");
    enum { STRANDS = 12, PTS = 13 };
    for (int s = 0; s < STRANDS; ++s) {
        float p[PTS][4];
        for (int i = 0; i < PTS; ++i) {
            /* a gentle arc along +y, strands 1 apart in x; radius 0.05 tapering to 0.03 */
            const float u = (float)i / (float)(PTS - 1);
            p[i][0] = (float)s + 0.3f * sinf(1.5f * u + (float)s);
            p[i][1] = 2.0f * u;
            p[i][2] = 0.3f * cosf(1.1f * u + 0.5f * (float)s);
            p[i][3] = 0.05f - 0.02f * u;
        }
        assert_int_equal(brt_scene_add_strand(&sd, (const float(*)[4])p, PTS), 0);
    }
    brt_scene_data_finish(&sd);
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, sd.curves, sd.ends, (uint32_t)sd.nseg, &sc), BRT_OK);
    const brt_bvh_node *nodes;
    const uint32_t *order;
    brt_scene_get_bvh(sc, &nodes, &order, NULL);
    const brt_scene_view v = {nodes, order, sd.curves, sd.ends};
    enum { NRAY = 400 };
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    brt_surface_hit *hits = calloc(NRAY, sizeof *hits);
    for (int pass = 0; pass < 3; ++pass) {
        const unsigned caps = pass == 0   ? BRT_CAPS_OPEN
                              : pass == 1 ? BRT_CAPS_SPHERE
                                          : BRT_CAPS_FLAT;
        for (int i = 0; i < NRAY; ++i) {
            const size_t k = (size_t)i % sd.nstrands;
            const brt_curve *first = &sd.curves[sd.strand_first[k]];
            /* the axis at the strand's start, and a target point a little off it */
            float a[3], len = 0, tgt[3], o[3], d[3];
            for (int j = 0; j < 3; ++j) {
                a[j] = first->cp[1][j] - first->cp[0][j];
                len += a[j] * a[j];
            }
            len = sqrtf(len);
            const size_t mid = sd.strand_first[k] + (size_t)(i / (int)sd.nstrands) % 3;
            for (int j = 0; j < 3; ++j) {
                a[j] /= len;
                tgt[j] = sd.curves[mid].cp[3][j] + bvh_frand(-0.02f, 0.02f);
            }
            if (pass != 1) {
                /* from outside, through the end's disk (off the axis by < r/2) */
                for (int j = 0; j < 3; ++j)
                    o[j] = first->cp[0][j] - 0.3f * a[j] + bvh_frand(-0.015f, 0.015f);
            } else {
                /* from a start inside the first segment's tube */
                for (int j = 0; j < 3; ++j)
                    o[j] = 0.5f * (first->cp[1][j] + first->cp[2][j]) + bvh_frand(-0.01f, 0.01f);
            }
            for (int j = 0; j < 3; ++j)
                d[j] = tgt[j] - o[j];
            rays[i] = (brt_ray){o[0], o[1], o[2], 0, d[0], d[1], d[2], INFINITY};
        }
        assert_int_equal(brt_scene_intersect_surface(sc, BRT_METHOD_PHANTOM, caps,
                                                     BRT_QUERY_CLOSEST, rays, hits, NRAY, NULL),
                         BRT_OK);
        int ref_hits = 0, past_first = 0, wrong = 0, caps_hit = 0;
        for (int i = 0; i < NRAY; ++i) {
            brt_ref_surface_scene_hit ref;
            brt_ref_trace_surface(&v, &rays[i], caps, &ref);
            if (!ref.hit) {
                wrong += hits[i].segment != BRT_NO_HIT;
                continue;
            }
            ++ref_hits;
            caps_hit += (hits[i].flags & BRT_SURFACE_CAP) != 0;
            const size_t k = (size_t)i % sd.nstrands;
            past_first += ref.segment > sd.strand_first[k];
            const double dl =
                sqrt((double)rays[i].dir_x * rays[i].dir_x + (double)rays[i].dir_y * rays[i].dir_y +
                     (double)rays[i].dir_z * rays[i].dir_z);
            /* the same crossing: within 5e-4 along the ray (1-2% of the radius there) */
            if (hits[i].segment == BRT_NO_HIT || fabs(hits[i].s - ref.h.s) * dl > 5e-4) {
                ++wrong;
                print_error("inside strands (caps %u) ray %d: phantom segment %u s %.9g, "
                            "reference segment %u s %.9g\n",
                            caps, i, hits[i].segment, (double)hits[i].s, ref.segment, ref.h.s);
            }
        }
        print_message("inside strands (caps %s): %d of %d rays hit, %d of them past the first "
                      "segment, %d on a cap; phantom wrong on %d\n",
                      pass == 0   ? "open"
                      : pass == 1 ? "sphere"
                                  : "flat",
                      ref_hits, NRAY, past_first, caps_hit, wrong);
        assert_true(ref_hits > NRAY / 2);
        if (pass < 2)
            assert_true(past_first > NRAY / 4); /* the case runs across joints */
        else
            assert_true(caps_hit > NRAY / 2); /* the case meets the flat caps */
        assert_int_equal(wrong, 0);
    }
    free(rays);
    free(hits);
    brt_scene_release(sc);
    brt_scene_data_free(&sd);
}

static void test_scene_argument_errors(void **state)
{
    brt_context *ctx = *state;
    brt_scene *sc = (brt_scene *)&sc;
    brt_curve c[2] = {{{{0, 0, 0, 0.1f}, {1, 0, 0, 0.1f}, {2, 0, 0, 0.1f}, {3, 0, 0, 0.1f}}}};
    c[1] = c[0];
    brt_scene_release(NULL);
    assert_int_equal(brt_scene_create(NULL, c, NULL, 1, &sc), BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_scene_create(ctx, c, NULL, 0, &sc), BRT_ERR_INVALID_ARG);
    assert_null(sc);
    assert_non_null(strstr(brt_last_error(ctx), "count is 0"));
    c[1].cp[2][1] = NAN;
    assert_int_equal(brt_scene_create(ctx, c, NULL, 2, &sc), BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(ctx), "segment 1, control point 2: y is NaN"));
    c[1].cp[2][1] = INFINITY;
    assert_int_equal(brt_scene_create(ctx, c, NULL, 2, &sc), BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(ctx), "segment 1, control point 2: y is infinite"));
    c[1].cp[2][1] = 0;
    c[1].cp[3][3] = -1;
    assert_int_equal(brt_scene_create(ctx, c, NULL, 2, &sc), BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(ctx), "segment 1, control point 3: radius is negative"));
    c[1].cp[3][3] = 0.1f;
    const uint8_t bad_ends[2] = {1, 7};
    assert_int_equal(brt_scene_create(ctx, c, bad_ends, 2, &sc), BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_scene_create(ctx, c, NULL, 2, &sc), BRT_OK);
    brt_ray r = {1.5f, 0, -5, 0, 0, 0, 1, INFINITY};
    brt_hit h;
    assert_int_equal(brt_scene_intersect(sc, (brt_method)9, BRT_QUERY_CLOSEST, &r, &h, 1, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_scene_intersect(sc, BRT_METHOD_BUDAN, (brt_query)5, &r, &h, 1, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_scene_intersect(sc, BRT_METHOD_BUDAN, BRT_QUERY_CLOSEST, &r, &h, 0, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_scene_intersect(sc, BRT_METHOD_BUDAN, BRT_QUERY_CLOSEST, &r, &h, 1, NULL),
                     BRT_OK);
    assert_true(h.segment == 0 || h.segment == 1); /* two identical segments: either */
    assert_true(fabsf(h.s - 5) < 1e-5f && fabsf(h.t - 0.5f) < 1e-5f);
    brt_scene_release(sc);
}

/* Rays that cannot hit miss, through the whole traversal and under every method, query and
 * semantics: [tmin, tmax] too short or beyond the scene, a single point before it, wholly behind
 * the origin. Each is a variant of a ray aimed at a segment's centreline point C(1/2), which every
 * method hits. (Rays outside the input range, a reversed interval, NaN, a zero direction, are
 * refused rather than missed: tests/test_validate.c.) */
static void test_rays_that_cannot_hit(void **state)
{
    enum { NSEG = 200, AIM = 8, VARIANTS = 5 };
    brt_context *ctx = *state;
    /* Not seeded here: the soup is drawn from bvh_rng as the tests before this one leave it. */
    brt_curve *c = bvh_random_soup(NSEG, 1.0f, 0.2f, 0.01f);
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    brt_ray rays[AIM * VARIANTS];
    for (int a = 0; a < AIM; ++a) {
        const brt_curve *g = &c[a * (NSEG / AIM)];
        float m[2];
        for (int k = 0; k < 2; ++k)
            m[k] = (g->cp[0][k] + 3 * g->cp[1][k] + 3 * g->cp[2][k] + g->cp[3][k]) / 8;
        const brt_ray aimed = {m[0], m[1], 3, 0, 0, 0, -1, INFINITY};
        for (int v = 0; v < VARIANTS; ++v)
            rays[v * AIM + a] = aimed;
        rays[1 * AIM + a].tmax = 0.5f; /* short of the scene: the hits lie at s in [1.8, 4.2] */
        rays[2 * AIM + a].tmin = 10;   /* beyond it */
        rays[3 * AIM + a].tmin = 1;    /* the one point s = 1 */
        rays[3 * AIM + a].tmax = 1;
        rays[4 * AIM + a].tmin = -20; /* behind the origin */
        rays[4 * AIM + a].tmax = -1;
    }
    for (int m = 0; m < BRT_METHOD_COUNT; ++m)
        for (int q = 0; q < 2; ++q) {
            uint32_t seg[AIM * VARIANTS];
            if (brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE) {
                brt_surface_hit h[AIM * VARIANTS];
                assert_int_equal(brt_scene_intersect_surface(sc, (brt_method)m, BRT_CAPS_SPHERE,
                                                             (brt_query)q, rays, h, AIM * VARIANTS,
                                                             NULL),
                                 BRT_OK);
                for (int i = 0; i < AIM * VARIANTS; ++i)
                    seg[i] = h[i].segment;
            } else {
                brt_hit h[AIM * VARIANTS];
                assert_int_equal(brt_scene_intersect(sc, (brt_method)m, (brt_query)q, rays, h,
                                                     AIM * VARIANTS, NULL),
                                 BRT_OK);
                for (int i = 0; i < AIM * VARIANTS; ++i)
                    seg[i] = h[i].segment;
            }
            for (int i = 0; i < AIM * VARIANTS; ++i) {
                if ((i < AIM) != (seg[i] != BRT_NO_HIT))
                    fail_msg("method %d, query %d: ray %d (variant %d) %s", m, q, i, i / AIM,
                             i < AIM ? "missed" : "hit");
            }
        }
    brt_scene_release(sc);
    free(c);
}

/* The two traversal paths that only PoCL's CPU devices take by default (kernels/bvh.cl): the
 * prefetch at a push, a hint, and the entered children as the bits of one movmskps. With both
 * off (the portable code that other devices compile), every method's closest and any hits on a
 * soup are the same, bit for bit. The default context's options name BRT_POCL_CPU exactly where
 * the library sets it. */
static void test_cpu_paths_change_no_hit(void **state)
{
    brt_context *ctx = *state, *off = NULL;
    brt_context_info info;
    assert_int_equal(brt_context_get_info(ctx, &info), BRT_OK);
    const int pocl = strstr(info.platform, "Portable Computing Language") != NULL;
    if (pocl && (strstr(info.device, "pthread") || strstr(info.device, "cpu")))
        assert_non_null(strstr(info.build_options, "-DBRT_POCL_CPU=1"));
    if (!pocl)
        assert_null(strstr(info.build_options, "BRT_POCL_CPU"));
    const brt_context_desc desc = {NULL, NULL, "", "-DBRT_PREFETCH=0 -DBRT_MOVMSK=0"};
    assert_int_equal(brt_context_create(&desc, &off), BRT_OK);
    bvh_rng = test_seed(77) | 1;
    enum { NSEG = 4000, NRAY = 3000 };
    brt_curve *c = bvh_random_soup(NSEG, 1.0f, 0.2f, 0.01f);
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    for (int i = 0; i < NRAY; ++i) {
        rays[i].org_x = bvh_frand(-1.5f, 1.5f);
        rays[i].org_y = bvh_frand(-1.5f, 1.5f);
        rays[i].org_z = 3.0f;
        rays[i].dir_x = bvh_frand(-0.3f, 0.3f);
        rays[i].dir_y = bvh_frand(-0.3f, 0.3f);
        rays[i].dir_z = -1.0f;
        rays[i].tmin = 0.0f;
        rays[i].tmax = INFINITY;
    }
    brt_scene *a = NULL, *b = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &a), BRT_OK);
    assert_int_equal(brt_scene_create(off, c, NULL, NSEG, &b), BRT_OK);
    brt_hit *ha = calloc(NRAY, sizeof *ha), *hb = calloc(NRAY, sizeof *hb);
    brt_surface_hit *sa = calloc(NRAY, sizeof *sa), *sb = calloc(NRAY, sizeof *sb);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m)
        for (int q = 0; q < 2; ++q) {
            const brt_query query = q ? BRT_QUERY_ANY : BRT_QUERY_CLOSEST;
            int hits = 0;
            if (brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE) {
                assert_int_equal(brt_scene_intersect_surface(a, (brt_method)m, BRT_CAPS_SPHERE,
                                                             query, rays, sa, NRAY, NULL),
                                 BRT_OK);
                assert_int_equal(brt_scene_intersect_surface(b, (brt_method)m, BRT_CAPS_SPHERE,
                                                             query, rays, sb, NRAY, NULL),
                                 BRT_OK);
                assert_memory_equal(sa, sb, NRAY * sizeof *sa);
                for (int i = 0; i < NRAY; ++i)
                    hits += sa[i].segment != BRT_NO_HIT;
            } else {
                assert_int_equal(brt_scene_intersect(a, (brt_method)m, query, rays, ha, NRAY, NULL),
                                 BRT_OK);
                assert_int_equal(brt_scene_intersect(b, (brt_method)m, query, rays, hb, NRAY, NULL),
                                 BRT_OK);
                assert_memory_equal(ha, hb, NRAY * sizeof *ha);
                for (int i = 0; i < NRAY; ++i)
                    hits += ha[i].segment != BRT_NO_HIT;
            }
            assert_true(hits > NRAY / 10);
        }
    print_message("prefetch and movmskps (%s): the same hits with both off\n", info.build_options);
    free(ha);
    free(hb);
    free(sa);
    free(sb);
    brt_scene_release(a);
    brt_scene_release(b);
    brt_context_release(off);
    free(rays);
    free(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_traversal_matches_brute_force),
        cmocka_unit_test(test_cut_loops_match_brute_force),
        cmocka_unit_test(test_strand_joints_no_gap_no_double),
        cmocka_unit_test(test_surface_rays_inside_strands),
        cmocka_unit_test(test_scene_argument_errors),
        cmocka_unit_test(test_rays_that_cannot_hit),
        cmocka_unit_test(test_cpu_paths_change_no_hit),
    };
    return cmocka_run_group_tests_name("bvh_trace", tests, test_context_setup,
                                       test_context_teardown);
}
