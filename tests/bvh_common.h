/* bvh_common.h - helpers that the BVH tests (test_bvh_build, test_bvh_trace, test_bvh_render)
 * share, in tests/bvh_common.c. */
#ifndef BRT_BVH_COMMON_H
#define BRT_BVH_COMMON_H

#include <stddef.h>

#include "bezierrt.h"

/* The generator behind bvh_frand (test_rand's state): a test seeds it with test_seed. */
extern unsigned long long bvh_rng;

/* A float uniform in [lo, hi) from bvh_rng. */
float bvh_frand(float lo, float hi);

/* n short random segments (control points within seglen of a base point in the box of half side
 * extent, radii in [r / 2, r)) scattered in a box: a soup the BVH has to sort. The caller frees
 * it. */
brt_curve *bvh_random_soup(size_t n, float extent, float seglen, float r);

/* Most ray classes that bvh_match_brute_force counts hits in. */
#define BVH_MAX_CLASSES 4

/* Traces rays[0..nray) through scene sc (of the nseg segments c) with every method, closest
 * and any hit, and fails unless each closest hit is brute force's (the pair kernel on every
 * segment: the same segment, s and t, and for the surface semantics the same normal and
 * flags) and each any hit is a hit. hits[m][cls[i]] counts ray i's hits by method m. */
void bvh_match_brute_force(brt_context *ctx, brt_scene *sc, const brt_curve *c, int nseg,
                           const brt_ray *rays, int nray, const int *cls,
                           int hits[BRT_METHOD_COUNT][BVH_MAX_CLASSES]);

#endif
