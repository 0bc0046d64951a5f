/* score_surface.h - scoring under the surface semantics (docs/surface.md) against the exact
 * reference brt_ref_surface, shared by clbench and the tests. */
#ifndef BRT_SCORE_SURFACE_H
#define BRT_SCORE_SURFACE_H

#include <stddef.h>

#include "bezierrt_types.h"
#include "ref_exact.h"

/* A hit on the same crossing as the reference is within this many radii of it in s; farther is
 * another crossing ("far"). */
#define BRT_SURFACE_SAME_CROSSING 0.01

typedef struct brt_surface_score {
    size_t pairs;
    size_t hits, ref_hits;
    size_t band;         /* disagreements that a float32-sized change of the input also makes */
    size_t false_hits;   /* method hit, reference miss, outside the band */
    size_t false_misses; /* the converse */
    size_t far;          /* both hit, on another crossing, outside the band */
    size_t scored;       /* both hit on the same crossing: the statistics below */
    double s_err_sum, s_err_max; /* |s - s*| |d| / r(t*): along the ray, in radii */
    double n_err_sum, n_err_max; /* angle between the normals, degrees */
    double t_err_max;            /* |t - t*| */
    size_t worst_index;          /* the pair with s_err_max (input order) */
} brt_surface_score;

/* The float32 band of the surface semantics: 1 if moving the ray sideways by
 * BRT_BAND_REL r_max + BRT_BAND_ABS L (score.h), or its ends by as much, changes the reference's
 * answer (hit or miss, or the crossing hit). Only asked where a method disagrees. */
int brt_surface_in_band(const brt_ray *ray, const brt_curve *curve, unsigned caps, unsigned ends,
                        const brt_ref_surface_hit *ref);

/* Adds one pair: hit (flags, s, t, n) against ref. `index` is remembered for the worst case. */
void brt_surface_score_add(brt_surface_score *sc, const brt_ray *ray, const brt_curve *curve,
                           unsigned caps, unsigned ends, const brt_ref_surface_hit *ref,
                           const brt_surface_hit *hit, size_t index);

/* 1 if `other` is the same answer as `ref` (of `curve`): both miss, or both hit within the
 * same-crossing tolerance in s. */
int brt_surface_same_crossing(const brt_ray *ray, const brt_curve *curve,
                              const brt_ref_surface_hit *ref, const brt_ref_surface_hit *other);

/* Wrong answers outside the band: false hits + false misses + far. */
size_t brt_surface_score_wrong(const brt_surface_score *sc);

/* The radius of the segment at t (Bernstein weights, as the kernels interpolate it). */
double brt_surface_radius(const brt_curve *curve, double t);

#endif
