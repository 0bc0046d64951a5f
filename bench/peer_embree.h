/* peer_embree.h - Embree 3 as the peer that clbench measures against: the same segments as
 * RTC_GEOMETRY_TYPE_ROUND_BEZIER_CURVE or RTC_GEOMETRY_TYPE_FLAT_BEZIER_CURVE, traced on the
 * host with as many threads as the OpenCL device has compute units. */
#ifndef BRT_PEER_EMBREE_H
#define BRT_PEER_EMBREE_H

#include <stddef.h>

#include "bezierrt_types.h"

typedef struct brt_embree brt_embree;

#define BRT_EMBREE_FLAT 1  /* ribbons (Embree's flat curves) instead of round tubes */
#define BRT_EMBREE_PAIRS 2 /* allow brt_embree_pairs (a context filter function) */

/* Builds an Embree scene over `curves` (shared, not copied: a brt_curve array is Embree's FLOAT4
 * x, y, z, r vertex layout, 4 vertices a segment; the index of segment i is 4 i). `curves` must
 * outlive the scene. flags: BRT_EMBREE_*. Embree's own worker threads are limited to `threads`.
 * build_ms: rtcCommitScene's wall time.
 * @return 0, or -1 with err set (Embree's error code and message). */
int brt_embree_create(const brt_curve *curves, size_t n, int flags, int threads,
                      brt_embree **out, double *build_ms, char *err, size_t errcap);

/* Traces rays[0..n) with rtcIntersect1 on `threads` host threads. hits (may be NULL) get
 * s = tfar, t = u (the curve parameter), segment = primID (BRT_NO_HIT on a miss), dist = NaN;
 * shits (may be NULL) the same with the unit geometric normal Ng and the flags of the surface
 * semantics (BRT_SURFACE_INSIDE when Ng . d > 0). wall_ns: the wall time of the whole batch. */
int brt_embree_trace(brt_embree *e, const brt_ray *rays, size_t n, int threads, brt_hit *hits,
                     brt_surface_hit *shits, double *wall_ns);

/* Pairs: rays[i] against segment i alone, for a scene made with BRT_EMBREE_PAIRS (a context
 * filter rejects every other segment, so the time includes traversing the others' boxes).
 * hits[i] as shits above, segment 0 on a hit. */
int brt_embree_pairs(brt_embree *e, const brt_ray *rays, size_t n, int threads,
                     brt_surface_hit *hits, double *wall_ns);

void brt_embree_release(brt_embree *e);

/* "3.13.5" */
const char *brt_embree_version(void);

#endif
