/* trace_ref.h - exact scene queries on the host: the reference closest hit of a ray among a
 * scene's segments (support/ref_exact.c on every candidate the BVH yields), and the candidate
 * (ray, segment) pairs themselves. Used by clbench and the tests. */
#ifndef BRT_TRACE_REF_H
#define BRT_TRACE_REF_H

#include <stddef.h>
#include <stdint.h>

#include "bezierrt_types.h"
#include "ref_exact.h"

typedef struct brt_scene_view {
    const brt_bvh_node *nodes; /* the scene's BVH (brt_scene_get_bvh) */
    const uint32_t *order;     /* BVH order -> the caller's segment index (a segment may come
                                  more than once: brt_scene_get_bvh) */
    const brt_curve *curves;   /* the caller's segments */
    const uint8_t *ends;       /* per segment, BRT_END_* (NULL: both) */
} brt_scene_view;

typedef struct brt_ref_scene_hit {
    int hit;
    uint32_t segment;  /* BRT_NO_HIT on a miss */
    brt_ref_min min;   /* the accepted minimum of smallest s */
    int ambiguous;     /* some minimum is within the float32 band of the radius or of the ray's
                          ends, or a second accepted minimum ties with this one in s */
    double L, dlen;    /* of the hit segment (for the band) */
} brt_ref_scene_hit;

/* The exact closest hit. */
void brt_ref_trace(const brt_scene_view *v, const brt_ray *ray, brt_ref_scene_hit *out);

/* The candidates: every reference of every leaf whose box the ray crosses within [tmin, tmax],
 * no closest-hit pruning (a method-independent set; what the device tests, so a segment
 * referenced from two such leaves comes twice). Writes up to `cap` segment indices (the
 * caller's) and returns how many there are in all. */
size_t brt_ref_candidates(const brt_scene_view *v, const brt_ray *ray, uint32_t *out, size_t cap);

/* brt_ref_trace over rays[0..n) on `threads` host threads. */
void brt_ref_trace_many(const brt_scene_view *v, const brt_ray *rays, size_t n,
                        brt_ref_scene_hit *out, int threads);

/* The exact closest hit under the surface semantics (docs/surface.md): the crossing of smallest
 * s over the segments, with caps (BRT_CAPS_*) at the strands' own ends (the view's ends). */
typedef struct brt_ref_surface_scene_hit {
    int hit;
    uint32_t segment; /* BRT_NO_HIT on a miss */
    brt_ref_surface_hit h;
} brt_ref_surface_scene_hit;

void brt_ref_trace_surface(const brt_scene_view *v, const brt_ray *ray, unsigned caps,
                           brt_ref_surface_scene_hit *out);

/* brt_ref_trace_surface over rays[0..n) on `threads` host threads. */
void brt_ref_trace_surface_many(const brt_scene_view *v, const brt_ray *rays, size_t n,
                                unsigned caps, brt_ref_surface_scene_hit *out, int threads);

#endif
