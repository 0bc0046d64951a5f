/* bvh_internal.h - what the BVH's files share: bvh_refs.c (the references and their boxes),
 * bvh_frame.c (oriented frames), bvh_build.c (the binned SAH build of the binary tree) and
 * bvh_wide.c (the device's 8-wide tree from it). Their constants and structs, the box helpers,
 * and the functions one of them calls in another (brt__ names, hidden like all of them). */
#ifndef BRT_BVH_INTERNAL_H
#define BRT_BVH_INTERNAL_H

#include <float.h>
#include <math.h>

#include "internal.h"

/* The SAH's cost of a node step for a test's 1: a wide node's eight slabs cost far less than
 * a phantom or budan test, so a step is priced at half of one. */
#define SAH_TRAVERSAL 0.5
/* Deeper than this, a node becomes a leaf whatever its size: the device stack holds
 * BRT_BVH_STACK entries and traversal needs at most depth + 1. */
#define MAX_DEPTH (BRT_BVH_STACK - 8)

/* Oriented frames (bvh_frame.c says how they are chosen and used): the most references of a
 * node that gets one, the least gain in its children's boxes' area that keeps it, and the
 * device's padding of the boxes in it. */
#define FRAME_REFS 4096
#define FRAME_GAIN 0.8
#define FRAME_PAD (32 * FLT_EPSILON)

/* The chunk of the loops over segments (brt__count_pieces, brt__make_refs) and over wide nodes. */
#define PAR_CHUNK 4096u

typedef struct box {
    float lo[3], hi[3];
} box;

static inline void box_empty(box *b)
{
    for (int k = 0; k < 3; ++k) {
        b->lo[k] = FLT_MAX;
        b->hi[k] = -FLT_MAX;
    }
}

/* Boxes hold no NaN (finite input; empty ones are +-FLT_MAX), so plain compares: fminf/fmaxf
 * would be calls here, in the build's innermost loops. */
static inline void box_grow(box *b, const box *c)
{
    for (int k = 0; k < 3; ++k) {
        b->lo[k] = c->lo[k] < b->lo[k] ? c->lo[k] : b->lo[k];
        b->hi[k] = c->hi[k] > b->hi[k] ? c->hi[k] : b->hi[k];
    }
}

static inline double box_area(const box *b)
{
    double d[3];
    for (int k = 0; k < 3; ++k)
        d[k] = b->hi[k] > b->lo[k] ? (double)b->hi[k] - b->lo[k] : 0.0;
    return 2.0 * (d[0] * d[1] + d[1] * d[2] + d[2] * d[0]);
}

/* A value moved outwards by a few ulps, so that a box computed in float32 contains the exact
 * one (lo - r is rounded to nearest) and the device's slab test keeps it. */
static inline float widen(float v, int up)
{
    const float pad = fabsf(v) * (8 * FLT_EPSILON) + FLT_MIN;
    return up ? v + pad : v - pad;
}

/* The frame's map x' = M x + m as the device applies it: row a is (M's row a, m[a]), floats,
 * taken as exact here. */
typedef struct frame {
    float m[3][4];
} frame;

/* A binned SAH split: its axis (-1: none), the first bin of its right side, and its cost, the
 * sum over both sides of their box's area times their count. */
typedef struct split {
    int axis, bin;
    double cost;
} split;

/* brt__count_pieces' and brt__make_refs' arguments: the segments, pieces[i] stretches of segment i,
 * the first reference of chunk c (segments c PAR_CHUNK onwards) first[c], and the references'
 * arrays to fill. */
typedef struct refs_in {
    const brt_curve *curves;
    uint8_t *pieces;
    const uint32_t *first;
    box *boxes;
    float (*cent)[3];
    uint32_t *ref_seg, *order;
    uint8_t *ref_piece;
} refs_in;

/* bvh_refs.c: the control points of the stretch [a, b] of segment c; the stretches of segments
 * [begin, end) and their references (arg a refs_in, chunks of brt__pool_for). */
void brt__piece_points(const brt_curve *c, double a, double b, double q[4][4]);
void brt__count_pieces(void *arg, uint32_t begin, uint32_t end);
void brt__make_refs(void *arg, uint32_t begin, uint32_t end);

/* bvh_frame.c: the area of segment c's box in its own frame; the box in frame f of binary node
 * i's references; a frame from the chords of binary node j's; the best split in the frame of
 * references' chords. */
double brt__own_frame_area(const brt_curve *c);
void brt__frame_box(const brt__bvh *b, const brt_curve *curves, uint32_t i, const frame *f,
                    box *out);
int brt__chords_frame(const brt__bvh *b, const brt_curve *curves, uint32_t j, const box *bb,
                      frame *f);
split brt__frame_split(const brt_curve *curves, const uint32_t *ref_seg, const uint8_t *ref_piece,
                       const uint32_t *ix, uint32_t count, const box *bounds, box *fbox,
                       float (*fcent)[3], box *fcb, double *farea);

/* bvh_build.c: the best binned SAH split of `count` references. */
split brt__sah_split(const box *bx, float (*ce)[3], const uint32_t *ix, uint32_t count,
                     const box *cb);

#endif /* BRT_BVH_INTERNAL_H */
