/* score.h - scoring of a method's hits against the exact reference (docs/algorithm.md, "The
 * metrics"), shared by clbench and the tests so that both count the same way. */
#ifndef BRT_SCORE_H
#define BRT_SCORE_H

#include <stddef.h>

#include "bezierrt_types.h"
#include "ref_exact.h"

/* The float32 band. A float32 method sees the segment through coordinates q, c, z relative to
 * the ray origin that carry rounding of a few ulps of L (the largest distance from the ray
 * origin to a control point): the setup's dot products and Horner steps give about 8u*L with
 * u = 2^-24 = 6e-8, so 5e-7*L. Its t is good to about 1e-4 at worst, which moves the distance
 * by at most 1e-4 of the radius. So a pair whose decision hangs on less than
 *     |dist* - w*| <= BRT_BAND_REL * w* + BRT_BAND_ABS * L      (radius test)
 *     |s* - tmin| * |d|, |s* - tmax| * |d| <= BRT_BAND_ABS * L   (ray-interval test)
 * for some local minimum cannot be decided in float32; such pairs are counted apart ("band"),
 * and hit/miss agreement is required everywhere else. */
#define BRT_BAND_REL 1e-6
#define BRT_BAND_ABS 2.4e-7

typedef struct brt_score {
    size_t pairs;
    size_t hits;       /* hits of the method */
    size_t ref_hits;   /* hits of the reference */
    size_t band;       /* pairs inside the float32 band (any disagreement there not counted) */
    size_t false_hits; /* method hit, reference miss, outside the band */
    size_t false_misses;
    size_t far;        /* both hit, the method on a farther minimum, outside the band */
    size_t scored;     /* both hit on the same minimum: the error statistics below */
    double dist_err_sum, dist_err_max;         /* |dist(t) - dist*| / w*  */
    double dist_err_abs_sum, dist_err_abs_max; /* |dist(t) - dist*|, scene units */
    double t_err_max;                          /* |t - t*| */
    double s_err_max;                          /* |s - s*| * |d|, scene units */
    size_t worst_index;                        /* the pair with dist_err_max (input order) */
} brt_score;

/* 1 if some local minimum of `ref` is within the float32 band of the radius or of the ray's
 * interval ends. */
int brt_score_in_band(const brt_ray *ray, const brt_ref_result *ref);

/* Adds one pair. `index` is remembered for the worst case. */
void brt_score_add(brt_score *sc, const brt_ray *ray, const brt_curve *curve,
                   const brt_ref_result *ref, const brt_pair_hit *hit, size_t index);

/* Wrong decisions outside the band: false hits + false misses + hits on a farther minimum. */
size_t brt_score_wrong(const brt_score *sc);

/* Mean of dist_err over the scored pairs (0 if none). */
double brt_score_dist_err_mean(const brt_score *sc);

#endif
