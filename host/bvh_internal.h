/* bvh_internal.h - what the BVH's files share: bvh_refs.c (the references and their boxes),
 * bvh_frame.c (oriented frames), bvh_build.c (the binned SAH build of the binary tree),
 * bvh_morton.c (the low quality's Morton-ordered one) and bvh_wide.c (the device's 8-wide tree
 * from either). Their constants and structs, the box helpers,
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

/* A box; the fourth lane is padding, so that a compiler makes box_grow two vector instructions:
 * it is grown like the others but may hold anything, and nothing reads it for a result. */
typedef struct box {
    float lo[4], hi[4];
} box;

static inline void box_empty(box *b)
{
    for (int k = 0; k < 4; ++k) {
        b->lo[k] = FLT_MAX;
        b->hi[k] = -FLT_MAX;
    }
}

/* Boxes hold no NaN (finite input; empty ones are +-FLT_MAX), so plain compares: fminf/fmaxf
 * would be calls here, in the build's innermost loops. */
static inline void box_grow(box *b, const box *c)
{
    for (int k = 0; k < 4; ++k) {
        b->lo[k] = c->lo[k] < b->lo[k] ? c->lo[k] : b->lo[k];
        b->hi[k] = c->hi[k] > b->hi[k] ? c->hi[k] : b->hi[k];
    }
}

/* max and min of finite values as plain compares, for the same reason (fmax is a call). */
static inline double dmax(double a, double b)
{
    return a > b ? a : b;
}
static inline double dmin(double a, double b)
{
    return a < b ? a : b;
}
static inline float fmaxf_(float a, float b)
{
    return a > b ? a : b;
}
static inline float fminf_(float a, float b)
{
    return a < b ? a : b;
}

/* A binary node's bounds from box b. */
static inline void node_set_box(brt_bvh_node *nd, const box *b)
{
    nd->min_x = b->lo[0];
    nd->min_y = b->lo[1];
    nd->min_z = b->lo[2];
    nd->max_x = b->hi[0];
    nd->max_y = b->hi[1];
    nd->max_z = b->hi[2];
}

/* Surface area; 0 for an empty or flat box. The difference of two floats in double is positive
 * exactly when hi > lo, so the compare comes after the subtraction (no branch). */
static inline double box_area(const box *b)
{
    double d[3];
    for (int k = 0; k < 3; ++k) {
        const double e = (double)b->hi[k] - b->lo[k];
        d[k] = e > 0.0 ? e : 0.0;
    }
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

/* Bins an axis of a binned SAH split. */
#define BINS 16

/* A binned SAH split: its axis (-1: none), the first bin of its right side, its cost (the sum
 * over both sides of their box's area times their count), and the bins an axis it was found on. */
typedef struct split {
    int axis, bin;
    double cost;
    int nb;
} split;

/* A reference's stretch as the faster levels' heuristics read it (medium and low): its control
 * points in float (rounded from the exact ones), their largest radius, and its segment's chord.
 * 64 bytes, one cache line. */
struct ref_pts {
    float x[4], y[4], z[4];
    float r;
    float chord[3];
};
typedef struct ref_pts ref_pts;

/* Grows [lo, hi] by the box of reference q in frame f, in float: for choosing splits and frames
 * only (the boxes the device tests are made exactly, in bvh_frame.c). */
static inline void ref_pts_grow(const ref_pts *q, const frame *f, float lo[3], float hi[3])
{
    for (int a = 0; a < 3; ++a) {
        const float m0 = f->m[a][0], m1 = f->m[a][1], m2 = f->m[a][2], m3 = f->m[a][3];
        float v[4];
        for (int j = 0; j < 4; ++j)
            v[j] = m0 * q->x[j] + m1 * q->y[j] + m2 * q->z[j] + m3;
        const float l = fminf_(fminf_(v[0], v[1]), fminf_(v[2], v[3])) - q->r;
        const float h = fmaxf_(fmaxf_(v[0], v[1]), fmaxf_(v[2], v[3])) + q->r;
        lo[a] = fminf_(lo[a], l);
        hi[a] = fmaxf_(hi[a], h);
    }
}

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
    ref_pts *pts; /* NULL at high quality */
    int halving;  /* medium: the stretches' cut from halvings (bvh_refs.c) */
} refs_in;

/* bvh_refs.c: the control points of the stretch [a, b] of segment c; the stretches of segments
 * [begin, end) and their references (arg a refs_in, chunks of brt__pool_for). */
void brt__piece_points(const brt_curve *c, double a, double b, double q[4][4]);
/* The control points of stretch p of `pieces` equal stretches of segment c (pieces 1: its own). */
void brt__stretch_points(const brt_curve *c, uint32_t p, uint32_t pieces, double q[4][4]);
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
/* The same from the references' float points (medium and low quality). */
split brt__frame_split_pts(const ref_pts *pts, const uint32_t *ix, uint32_t count,
                           const box *bounds, box *fbox, float (*fcent)[3], box *fcb,
                           double *farea);
/* brt__frame_box from the references' float points b->pre_pts (medium and low): their float
 * box padded by a bound on its rounding, so that it too contains the exact one. */
void brt__frame_box_pts(const brt__bvh *b, uint32_t i, const frame *f, box *out);
/* Two references' split priced in the frame of their chords about box bounds: their boxes'
 * areas there over their union's (INFINITY without a frame). */
double brt__pair_frame_cost(const ref_pts *a, const ref_pts *b, const box *bounds);
/* The unit mean direction of the float chords of every step-th reference of pts[k0..k1) (0
 * where they have none), and the frame with that third axis about the centre of box bb (orient's
 * candidates at medium and low). */
int brt__pts_chords_dir(const ref_pts *pts, uint32_t k0, uint32_t k1, uint32_t step, double z[3]);
int brt__frame_from_dir(const double z[3], const box *bb, frame *f);

/* bvh_morton.c: the low quality's tree of the m references with boxes `boxes` and centroids
 * `cent`: order (room for m) set to their BVH order, nodes and range (room for 2m - 1) filled,
 * their count, the leaves and the depth in *nnodes, *leaves and *depth. 0 when out of memory. */
int brt__morton_tree(const box *boxes, float (*cent)[3], uint32_t m, uint32_t *order,
                     brt_bvh_node *nodes, uint32_t *range, uint32_t *nnodes, uint32_t *leaves,
                     uint32_t *depth);

/* bvh_build.c: the best binned SAH split of `count` references. */
split brt__sah_split(const box *bx, float (*ce)[3], const uint32_t *ix, uint32_t count,
                     const box *cb, int nb);
/* The bins an axis the medium level gives a node of `count` references: twice the count for a
 * small node, else BINS (high always bins on BINS). */
int brt__bins_for(uint32_t count);

#endif /* BRT_BVH_INTERNAL_H */
