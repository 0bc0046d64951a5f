/* bvh_common.c - helpers that the BVH tests share: the generator, random soups of segments,
 * and scene traversal matched against brute force. */
#include <math.h>

#include "bezierrt.h"
#include "bvh_common.h"
#include "test_common.h"

unsigned long long bvh_rng;

float bvh_frand(float lo, float hi)
{
    return lo + (hi - lo) * (float)test_rand(&bvh_rng);
}

/* Short random segments scattered in a box: a soup the BVH has to sort. */
brt_curve *bvh_random_soup(size_t n, float extent, float seglen, float r)
{
    brt_curve *c = calloc(n, sizeof *c);
    for (size_t i = 0; i < n; ++i) {
        float base[3] = {bvh_frand(-extent, extent), bvh_frand(-extent, extent),
                         bvh_frand(-extent, extent)};
        for (int p = 0; p < 4; ++p) {
            for (int k = 0; k < 3; ++k)
                c[i].cp[p][k] = base[k] + bvh_frand(-seglen, seglen);
            c[i].cp[p][3] = r * bvh_frand(0.5f, 1.0f);
        }
    }
    return c;
}

/* Traces rays[0..nray) through scene sc (of the nseg segments c) with every method, closest
 * and any hit, and fails unless each closest hit is brute force's (the pair kernel on every
 * segment: the same segment, s and t, and for the surface semantics the same normal and
 * flags) and each any hit is a hit. hits[m][cls[i]] counts ray i's hits by method m. */
void bvh_match_brute_force(brt_context *ctx, brt_scene *sc, const brt_curve *c, int nseg,
                           const brt_ray *rays, int nray, const int *cls,
                           int hits[BRT_METHOD_COUNT][BVH_MAX_CLASSES])
{
    brt_ray *pr = calloc((size_t)nseg, sizeof *pr);
    brt_pair_hit *ph = calloc((size_t)nseg, sizeof *ph);
    brt_surface_hit *psh = calloc((size_t)nseg, sizeof *psh);
    brt_hit *closest = calloc((size_t)nray, sizeof *closest);
    brt_hit *any = calloc((size_t)nray, sizeof *any);
    brt_surface_hit *sclosest = calloc((size_t)nray, sizeof *sclosest);
    brt_surface_hit *sany = calloc((size_t)nray, sizeof *sany);
    memset(hits, 0, sizeof(int) * BRT_METHOD_COUNT * BVH_MAX_CLASSES);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        /* The surface semantics (phantom) through its own calls, with spherical caps. */
        const int surface = brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE;
        if (surface) {
            assert_int_equal(brt_scene_intersect_surface(sc, (brt_method)m, BRT_CAPS_SPHERE,
                                                         BRT_QUERY_CLOSEST, rays, sclosest,
                                                         (uint32_t)nray, NULL),
                             BRT_OK);
            assert_int_equal(brt_scene_intersect_surface(sc, (brt_method)m, BRT_CAPS_SPHERE,
                                                         BRT_QUERY_ANY, rays, sany, (uint32_t)nray,
                                                         NULL),
                             BRT_OK);
            for (int i = 0; i < nray; ++i) {
                closest[i] = (brt_hit){sclosest[i].s, sclosest[i].t, NAN, sclosest[i].segment};
                any[i] = (brt_hit){sany[i].s, sany[i].t, NAN, sany[i].segment};
            }
        } else {
            assert_int_equal(brt_scene_intersect(sc, (brt_method)m, BRT_QUERY_CLOSEST, rays,
                                                 closest, (uint32_t)nray, NULL),
                             BRT_OK);
            assert_int_equal(brt_scene_intersect(sc, (brt_method)m, BRT_QUERY_ANY, rays, any,
                                                 (uint32_t)nray, NULL),
                             BRT_OK);
        }
        for (int i = 0; i < nray; ++i) {
            for (int j = 0; j < nseg; ++j)
                pr[j] = rays[i];
            if (surface) {
                assert_int_equal(brt_intersect_pairs_surface(ctx, (brt_method)m, BRT_CAPS_SPHERE,
                                                             pr, c, psh, (uint32_t)nseg, NULL),
                                 BRT_OK);
                for (int j = 0; j < nseg; ++j)
                    ph[j] = (brt_pair_hit){psh[j].t, psh[j].s, NAN, psh[j].flags & BRT_SURFACE_HIT};
            } else {
                assert_int_equal(
                    brt_intersect_pairs(ctx, (brt_method)m, pr, c, ph, (uint32_t)nseg, NULL),
                    BRT_OK);
            }
            int best = -1;
            for (int j = 0; j < nseg; ++j)
                if (ph[j].hit && (best < 0 || ph[j].s < ph[best].s))
                    best = j;
            if (best < 0) {
                if (closest[i].segment != BRT_NO_HIT || any[i].segment != BRT_NO_HIT)
                    fail_msg("%s ray %d: traversal hit segment %u, brute force none",
                             brt_method_name((brt_method)m), i, closest[i].segment);
                continue;
            }
            ++hits[m][cls[i]];
            /* Two segments at the very same s (float32 at 1e4 from the origin) are both the
             * closest: either answer is brute force's. */
            if (closest[i].segment < (uint32_t)nseg && ph[closest[i].segment].hit &&
                ph[closest[i].segment].s == ph[best].s)
                best = (int)closest[i].segment;
            if (closest[i].segment != (uint32_t)best)
                fail_msg("%s ray %d: traversal hit segment %u at s %.9g, brute force %d at %.9g",
                         brt_method_name((brt_method)m), i, closest[i].segment,
                         (double)closest[i].s, best, (double)ph[best].s);
            assert_true(closest[i].s == ph[best].s);
            assert_true(closest[i].t == ph[best].t);
            if (surface) {
                assert_true(sclosest[i].nx == psh[best].nx && sclosest[i].nz == psh[best].nz);
                assert_int_equal(sclosest[i].flags, psh[best].flags);
            }
            assert_true(any[i].segment < (uint32_t)nseg);
            assert_true(ph[any[i].segment].hit);
        }
    }
    free(psh);
    free(sclosest);
    free(sany);
    free(pr);
    free(ph);
    free(closest);
    free(any);
}
