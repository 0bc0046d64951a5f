/* bvh_build.c - binned SAH BVH over segment references, flattened into brt_bvh_node rows with
 * the two children of an inner node adjacent (first, first + 1). Built on the host,
 * iteratively. A long or diagonal segment is referenced by up to MAX_PIECES boxes, one per
 * stretch [a, b] of its parameter range, each bounding that stretch alone: a ray then meets
 * far fewer leaves than with one box about the whole segment. Every reference stands for the
 * whole segment (the intersectors test all of it), so a hit is the same whichever reference
 * found it; the leaves keep a segment once. In the lower tree a node's split may be chosen in
 * the frame of its hairs' direction. The device's 8-wide tree is made from this one
 * (brt__bvh_widen), each node's boxes in an oriented frame where its hairs share a direction. */
#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "internal.h"

#define BINS 16
#define MAX_LEAF 8
/* The SAH's cost of a node step for a test's 1: a wide node's eight slabs cost far less than
 * a phantom or budan test (0.5 against 1: frames 3-7% faster on fur, curly and straight; 0.1
 * to 0.5 alike; 2 and 4 slower, with fewer nodes). */
#define SAH_TRAVERSAL 0.5
/* Deeper than this, a node becomes a leaf whatever its size: the device stack holds
 * BRT_BVH_STACK entries and traversal needs at most depth + 1. */
#define MAX_DEPTH (BRT_BVH_STACK - 8)
/* Most references a segment gets (1, 2 or 4 stretches of its parameter range), and the
 * surface-area gain a finer cut must bring: its boxes' total area below SPLIT_GAIN times the
 * coarser cut's. A segment whose box in its own frame (third axis its chord) has at most
 * OWN_FRAME_GAIN times the area of the cut kept stays whole: an oriented node about it and its
 * neighbours bounds it as tightly as the pieces would (straight short hairs: fur). */
#define MAX_PIECES 4
#define SPLIT_GAIN 0.7
#define OWN_FRAME_GAIN 0.5

typedef struct box {
    float lo[3], hi[3];
} box;

static void box_empty(box *b)
{
    for (int k = 0; k < 3; ++k) {
        b->lo[k] = FLT_MAX;
        b->hi[k] = -FLT_MAX;
    }
}

/* Boxes hold no NaN (finite input; empty ones are +-FLT_MAX), so plain compares: fminf/fmaxf
 * are calls here, a third of the build's time. */
static void box_grow(box *b, const box *c)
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
static float widen(float v, int up)
{
    const float pad = fabsf(v) * (8 * FLT_EPSILON) + FLT_MIN;
    return up ? v + pad : v - pad;
}

/* The segment's box: the control points' hull grown by its largest radius. */
static void segment_box(const brt_curve *c, box *b)
{
    float r = fmaxf(fmaxf(c->cp[0][3], c->cp[1][3]), fmaxf(c->cp[2][3], c->cp[3][3]));
    for (int k = 0; k < 3; ++k) {
        float lo = c->cp[0][k], hi = c->cp[0][k];
        for (int i = 1; i < 4; ++i) {
            lo = fminf(lo, c->cp[i][k]);
            hi = fmaxf(hi, c->cp[i][k]);
        }
        b->lo[k] = widen(lo - r, 0);
        b->hi[k] = widen(hi + r, 1);
    }
}

/* The Bezier control points (x, y, z, r) of the stretch [a, b] of the segment, from its end
 * points and tangents (exact for a cubic; in double). */
static void piece_points(const brt_curve *c, double a, double b, double q[4][4])
{
    const double ts[2] = {a, b};
    for (int e = 0; e < 2; ++e) {
        const double t = ts[e], u = 1.0 - t;
        for (int k = 0; k < 4; ++k) {
            const double p0 = c->cp[0][k], p1 = c->cp[1][k], p2 = c->cp[2][k], p3 = c->cp[3][k];
            const double p =
                u * u * u * p0 + 3 * u * u * t * p1 + 3 * u * t * t * p2 + t * t * t * p3;
            const double d = 3 * (u * u * (p1 - p0) + 2 * u * t * (p2 - p1) + t * t * (p3 - p2));
            q[3 * e][k] = p;
            q[e ? 2 : 1][k] = p + (e ? -1 : 1) * (b - a) / 3 * d;
        }
    }
}

/* The box of the stretch [a, b] of the segment: the hull of its own control points grown by
 * their largest radius, which bounds the radius over the stretch. */
static void piece_box(const brt_curve *c, double a, double b, box *out)
{
    double q[4][4];
    piece_points(c, a, b, q);
    const double r = fmax(fmax(q[0][3], q[1][3]), fmax(q[2][3], q[3][3]));
    for (int k = 0; k < 3; ++k) {
        const double lo = fmin(fmin(q[0][k], q[1][k]), fmin(q[2][k], q[3][k]));
        const double hi = fmax(fmax(q[0][k], q[1][k]), fmax(q[2][k], q[3][k]));
        out->lo[k] = widen((float)(lo - r), 0);
        out->hi[k] = widen((float)(hi + r), 1);
    }
}

/* x and y completing unit z to an orthonormal frame: x the unit vector normal to z in the
 * plane of z and the axis z is least along. */
static void frame_axes(const double z[3], double x[3], double y[3])
{
    const int least = fabs(z[0]) <= fabs(z[1]) && fabs(z[0]) <= fabs(z[2]) ? 0
                      : fabs(z[1]) <= fabs(z[2])                        ? 1
                                                                        : 2;
    for (int a = 0; a < 3; ++a)
        x[a] = -z[least] * z[a];
    x[least] += 1.0;
    const double xl = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    for (int a = 0; a < 3; ++a)
        x[a] /= xl;
    y[0] = z[1] * x[2] - z[2] * x[1];
    y[1] = z[2] * x[0] - z[0] * x[2];
    y[2] = z[0] * x[1] - z[1] * x[0];
}

/* Surface area of the segment's box in its own frame (third axis its chord): its control
 * points' extent along each axis plus twice their largest radius. INFINITY for a closed
 * segment (no chord). */
static double own_frame_area(const brt_curve *c)
{
    double ax[3][3], len = 0.0;
    for (int k = 0; k < 3; ++k) {
        ax[2][k] = (double)c->cp[3][k] - c->cp[0][k];
        len += ax[2][k] * ax[2][k];
    }
    len = sqrt(len);
    if (!(len > 0) || !isfinite(len))
        return INFINITY;
    for (int k = 0; k < 3; ++k)
        ax[2][k] /= len;
    frame_axes(ax[2], ax[0], ax[1]);
    const double r = fmax(fmax(c->cp[0][3], c->cp[1][3]), fmax(c->cp[2][3], c->cp[3][3]));
    double e[3];
    for (int k = 0; k < 3; ++k) {
        double lo = INFINITY, hi = -INFINITY;
        for (int j = 0; j < 4; ++j) {
            const double v = ax[k][0] * c->cp[j][0] + ax[k][1] * c->cp[j][1] +
                             ax[k][2] * c->cp[j][2];
            lo = fmin(lo, v);
            hi = fmax(hi, v);
        }
        e[k] = hi - lo + 2 * r;
    }
    return 2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0]);
}

/* How many references the segment gets: the finest cut (1, 2, 4 .. MAX_PIECES equal stretches)
 * whose boxes' total area is below SPLIT_GAIN times that of the coarser cut kept before it;
 * one where its own frame's box beats that cut by OWN_FRAME_GAIN. */
static uint32_t segment_pieces(const brt_curve *c)
{
    box b;
    segment_box(c, &b);
    double kept = box_area(&b);
    uint32_t pieces = 1;
    for (uint32_t k = 2; k <= MAX_PIECES; k *= 2) {
        double sum = 0.0;
        for (uint32_t j = 0; j < k; ++j) {
            piece_box(c, (double)j / k, (double)(j + 1) / k, &b);
            sum += box_area(&b);
        }
        if (sum < SPLIT_GAIN * kept) {
            kept = sum;
            pieces = k;
        }
    }
    return pieces > 1 && own_frame_area(c) <= OWN_FRAME_GAIN * kept ? 1 : pieces;
}

/* Oriented frames. A wide node over at most FRAME_REFS references (the lower tree, where
 * neighbouring hairs run alike) gets a frame whose third axis is a mean direction of segments:
 * of all its own, or of one child's (where hairs of two directions cross, the mean of all
 * suits neither), whichever gives its children's boxes the least surface area, when that is
 * at most FRAME_GAIN times the area of their world boxes (both summed). The device then tests
 * the ray, moved into the frame, against those boxes grown by FRAME_PAD * (|o|_1 + base): o
 * the ray's origin, base = |m|_1 + |c|_1 + 2 |B|_1 (m the frame's offset, c and B the centre
 * and extent of the node's world box). That covers the rounding of the ray's transform (4 eps
 * (|o|_1 + |m|_1) for the origin, 3 eps |d|_1 a unit of s for the direction, s |d| below |o -
 * c| + 2 |B| inside any box of the node) and of the slab test itself, with room to spare. The
 * binary build below FRAME_REFS references also bins in such a frame, its node's own
 * (frame_split), and keeps that split where its children's boxes are the smaller there. */
#define FRAME_REFS 4096
#define FRAME_GAIN 0.8
#define FRAME_PAD (32 * FLT_EPSILON)

/* The frame's map x' = M x + m as the device applies it: row a is (M's row a, m[a]), floats,
 * taken as exact here. */
typedef struct frame {
    float m[3][4];
} frame;

/* Grows [lo, hi] by the box in frame f of one reference: the stretch `code` (index | pieces <<
 * 4) of segment c, in double from the exact floats of the frame. A stretch's tube lies in the
 * hull of its control points grown by their largest radius (times a hair more than the rows'
 * norms). */
static void ref_frame_grow(const brt_curve *c, uint32_t code, const frame *f, double lo[3],
                           double hi[3])
{
    const uint32_t pieces = code >> 4, p = code & 15u;
    double q[4][4];
    if (pieces == 1) {
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k)
                q[j][k] = c->cp[j][k];
    } else {
        piece_points(c, (double)p / pieces, (double)(p + 1) / pieces, q);
    }
    const double r = fmax(fmax(q[0][3], q[1][3]), fmax(q[2][3], q[3][3])) * (1.0 + 1e-6);
    for (int a = 0; a < 3; ++a) {
        for (int j = 0; j < 4; ++j) {
            const double v = (double)f->m[a][0] * q[j][0] + (double)f->m[a][1] * q[j][1] +
                             (double)f->m[a][2] * q[j][2] + (double)f->m[a][3];
            lo[a] = v - r < lo[a] ? v - r : lo[a]; /* finite: plain compares (see box_grow) */
            hi[a] = v + r > hi[a] ? v + r : hi[a];
        }
    }
}

/* The box in frame f of binary node i's references, rounded outwards. */
static void frame_box(const brt__bvh *b, const brt_curve *curves, uint32_t i, const frame *f,
                      box *out)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t k = b->range[2 * i]; k < b->range[2 * i + 1]; ++k)
        ref_frame_grow(&curves[b->pre_seg[k]], b->pre_piece[k], f, lo, hi);
    for (int a = 0; a < 3; ++a) {
        out->lo[a] = widen(nextafterf((float)lo[a], -INFINITY), 0);
        out->hi[a] = widen(nextafterf((float)hi[a], INFINITY), 1);
    }
}

/* Adds segment c's chord to z, turned to agree with the sum so far. */
static void chord_add(const brt_curve *c, double z[3])
{
    double d[3];
    for (int a = 0; a < 3; ++a)
        d[a] = (double)c->cp[3][a] - c->cp[0][a];
    const double sgn = d[0] * z[0] + d[1] * z[1] + d[2] * z[2] < 0 ? -1.0 : 1.0;
    for (int a = 0; a < 3; ++a)
        z[a] += sgn * d[a];
}

/* The frame whose third axis is the direction of zs and whose origin is the centre of box bb
 * (the axes rounded to float, m from them). 0 where zs is zero or not finite. */
static int frame_make(const double zs[3], const box *bb, frame *f)
{
    const double len = sqrt(zs[0] * zs[0] + zs[1] * zs[1] + zs[2] * zs[2]);
    if (!(len > 0) || !isfinite(len))
        return 0;
    const double z[3] = {zs[0] / len, zs[1] / len, zs[2] / len};
    double x[3], y[3];
    frame_axes(z, x, y);
    const double *axes[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
        double m = 0.0;
        for (int k = 0; k < 3; ++k) {
            f->m[a][k] = (float)axes[a][k];
            m -= (double)f->m[a][k] * 0.5 * ((double)bb->lo[k] + bb->hi[k]);
        }
        f->m[a][3] = (float)m;
    }
    return 1;
}

/* A candidate frame: third axis the mean of binary node j's references' segment chords,
 * origin the centre of box bb. 0 where they have none. */
static int chords_frame(const brt__bvh *b, const brt_curve *curves, uint32_t j, const box *bb,
                        frame *f)
{
    double z[3] = {0, 0, 0};
    for (uint32_t k = b->range[2 * j]; k < b->range[2 * j + 1]; ++k)
        chord_add(&curves[b->pre_seg[k]], z);
    return frame_make(z, bb, f);
}

/* Leaves hold each segment once: references of one segment that met in a leaf are merged (the
 * leaf's box already bounds them all). order[k] holds segment indices; copy has room for as
 * many. Compacts order leaf by leaf, rewriting the leaves' (first, count); returns its new
 * length. */
static uint32_t merge_leaf_duplicates(brt_bvh_node *nodes, uint32_t nnodes, uint32_t *order,
                                      uint32_t n, uint32_t *copy)
{
    memcpy(copy, order, (size_t)n * sizeof *copy);
    uint32_t w = 0;
    for (uint32_t i = 0; i < nnodes; ++i) {
        brt_bvh_node *nd = &nodes[i];
        if (!nd->count)
            continue;
        const uint32_t first = w;
        for (uint32_t k = nd->first; k < nd->first + nd->count; ++k) {
            uint32_t j = first;
            while (j < w && order[j] != copy[k])
                ++j;
            if (j == w)
                order[w++] = copy[k];
        }
        nd->first = first;
        nd->count = w - first;
    }
    return w;
}

/* A binned SAH split: its axis (-1: none), the first bin of its right side, and its cost, the
 * sum over both sides of their box's area times their count. */
typedef struct split {
    int axis, bin;
    double cost;
} split;

/* The bin of centroid coordinate c on `axis` of the centroid bounds cb (extent > 0 there). */
static int split_bin(float c, const box *cb, int axis)
{
    const float scale = (float)BINS / (cb->hi[axis] - cb->lo[axis]);
    const int b = (int)((c - cb->lo[axis]) * scale);
    return b < 0 ? 0 : b >= BINS ? BINS - 1 : b;
}

/* The best split of `count` references, the i-th with box bx[ix[i]] and centroid ce[ix[i]]
 * (ix NULL: bx[i], ce[i]), whose centroids span cb. */
static split sah_split(const box *bx, float (*ce)[3], const uint32_t *ix, uint32_t count,
                       const box *cb)
{
    split best = {-1, 0, INFINITY};
    for (int axis = 0; axis < 3; ++axis) {
        if (!(cb->hi[axis] - cb->lo[axis] > 0))
            continue;
        box bb[BINS];
        uint32_t bc[BINS] = {0};
        for (int b = 0; b < BINS; ++b)
            box_empty(&bb[b]);
        for (uint32_t i = 0; i < count; ++i) {
            const uint32_t r = ix ? ix[i] : i;
            const int b = split_bin(ce[r][axis], cb, axis);
            ++bc[b];
            box_grow(&bb[b], &bx[r]);
        }
        double right_area[BINS];
        uint32_t right_count[BINS];
        box acc;
        box_empty(&acc);
        uint32_t nacc = 0;
        for (int b = BINS - 1; b > 0; --b) {
            box_grow(&acc, &bb[b]);
            nacc += bc[b];
            right_area[b] = box_area(&acc);
            right_count[b] = nacc;
        }
        box_empty(&acc);
        nacc = 0;
        for (int b = 0; b < BINS - 1; ++b) {
            box_grow(&acc, &bb[b]);
            nacc += bc[b];
            if (nacc == 0 || right_count[b + 1] == 0)
                continue;
            const double cost = box_area(&acc) * nacc + right_area[b + 1] * right_count[b + 1];
            if (cost < best.cost)
                best = (split){axis, b + 1, cost};
        }
    }
    return best;
}

/* The best split of references ix[0..count) (segments ref_seg, stretches ref_piece) in the
 * frame of their chords about world box bounds: their boxes and centroids there in fbox and
 * fcent, the centroids' bounds in *fcb, the union's area in *farea. Axis -1 without a frame. */
static split frame_split(const brt_curve *curves, const uint32_t *ref_seg,
                         const uint8_t *ref_piece, const uint32_t *ix, uint32_t count,
                         const box *bounds, box *fbox, float (*fcent)[3], box *fcb,
                         double *farea)
{
    const split none = {-1, 0, INFINITY};
    *farea = 0.0;
    double z[3] = {0, 0, 0};
    for (uint32_t i = 0; i < count; ++i)
        chord_add(&curves[ref_seg[ix[i]]], z);
    frame f;
    if (!frame_make(z, bounds, &f))
        return none;
    box fbounds;
    box_empty(&fbounds);
    box_empty(fcb);
    for (uint32_t i = 0; i < count; ++i) {
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        ref_frame_grow(&curves[ref_seg[ix[i]]], ref_piece[ix[i]], &f, lo, hi);
        for (int k = 0; k < 3; ++k) {
            fbox[i].lo[k] = (float)lo[k];
            fbox[i].hi[k] = (float)hi[k];
            fcent[i][k] = (float)(0.5 * (lo[k] + hi[k]));
        }
        box_grow(&fbounds, &fbox[i]);
        const box c = {{fcent[i][0], fcent[i][1], fcent[i][2]},
                       {fcent[i][0], fcent[i][1], fcent[i][2]}};
        box_grow(fcb, &c);
    }
    *farea = box_area(&fbounds);
    return sah_split(fbox, fcent, NULL, count, fcb);
}

typedef struct task {
    uint32_t node, begin, end, depth;
} task;

/* The first node down each path with at most max(JOB_REFS, m / JOB_SHARE) of the m references
 * is the root of a job: its subtree is built by whichever thread takes the job (build_job),
 * after the nodes above the jobs are built in the calling thread (fur: 53 jobs of at most 11,972
 * references; the nodes above them take 0.15 s). Each node's split depends on its own references
 * alone, so the tree is the same however the jobs are shared out, and build_assemble numbers it as
 * one thread building it all would: the same tree, bit for bit, on any number of threads. */
#define JOB_REFS 4096
#define JOB_SHARE 32

/* What every task of a build reads, and the references' order with its scratch (each task
 * rearranges only its own range [begin, end) of them). */
typedef struct build_in {
    const brt_curve *curves;
    const box *boxes;
    float (*cent)[3];
    const uint32_t *ref_seg;
    const uint8_t *ref_piece;
    uint32_t *order, *tmp;
} build_in;

/* A part of the tree under construction: its nodes and their ranges (range[2 i], range[2 i +
 * 1]), nnodes of them used; tasks of at most `defer` references (0: none) set aside in
 * deferred[0..ndeferred) instead of built (room for cap_deferred); the part's leaf count and
 * depth; a worker's scratch (the task stack, a node's references in its frame). */
typedef struct build_part {
    brt_bvh_node *nodes;
    uint32_t *range;
    uint32_t nnodes, leaves, depth_max;
    uint32_t defer, ndeferred, cap_deferred;
    task *deferred;
    task *stack;
    box *fbox;
    float (*fcent)[3];
} build_part;

/* Appends t to p's deferred tasks; 0 when out of memory. */
static int defer_task(build_part *p, task t)
{
    if (p->ndeferred == p->cap_deferred) {
        const uint32_t cap = p->cap_deferred ? 2 * p->cap_deferred : 256;
        task *d = realloc(p->deferred, (size_t)cap * sizeof *d);
        if (!d)
            return 0;
        p->deferred = d;
        p->cap_deferred = cap;
    }
    p->deferred[p->ndeferred++] = t;
    return 1;
}

/* Builds task root's subtree into part p (root.node one of p's nodes, counted in p->nnodes):
 * binned SAH splits, top down. Returns 0 when out of memory. */
static int build_tasks(const build_in *in, build_part *p, task root)
{
    const brt_curve *curves = in->curves;
    const box *boxes = in->boxes;
    float(*cent)[3] = in->cent;
    const uint32_t *ref_seg = in->ref_seg;
    const uint8_t *ref_piece = in->ref_piece;
    uint32_t *order = in->order, *tmp = in->tmp;
    brt_bvh_node *nodes = p->nodes;
    uint32_t *range = p->range;
    task *stack = p->stack;
    uint32_t sp = 0;
    stack[sp++] = root;
    while (sp > 0) {
        const task t = stack[--sp];
        const uint32_t count = t.end - t.begin;
        if (count <= p->defer) {
            if (!defer_task(p, t))
                return 0;
            continue;
        }
        range[2 * t.node] = t.begin;
        range[2 * t.node + 1] = t.end;
        box bounds, cb;
        box_empty(&bounds);
        box_empty(&cb);
        for (uint32_t i = t.begin; i < t.end; ++i) {
            box_grow(&bounds, &boxes[order[i]]);
            box c = {{cent[order[i]][0], cent[order[i]][1], cent[order[i]][2]},
                     {cent[order[i]][0], cent[order[i]][1], cent[order[i]][2]}};
            box_grow(&cb, &c);
        }
        brt_bvh_node *nd = &nodes[t.node];
        nd->min_x = bounds.lo[0];
        nd->min_y = bounds.lo[1];
        nd->min_z = bounds.lo[2];
        nd->max_x = bounds.hi[0];
        nd->max_y = bounds.hi[1];
        nd->max_z = bounds.hi[2];
        if (t.depth > p->depth_max)
            p->depth_max = t.depth;

        /* The best binned SAH split over the world's axes, and in the lower tree over those of
         * the frame of the node's own hairs (the frame brt__bvh_widen may give a wide node
         * about them), where the boxes of parallel hairs side by side do not overlap: the split
         * whose children's boxes have the smaller area for the node's box in the same frame
         * wins. */
        split best = {-1, 0, INFINITY};
        const double area = box_area(&bounds);
        double split_cost = INFINITY; /* SAH_TRAVERSAL + sum of area x count / area */
        if (count > 1 && t.depth < MAX_DEPTH) {
            best = sah_split(boxes, cent, order + t.begin, count, &cb);
            if (best.axis >= 0 && area > 0)
                split_cost = SAH_TRAVERSAL + best.cost / area;
        }
        int in_frame = 0;
        box fcb;
        if (count > 1 && count <= FRAME_REFS && t.depth < MAX_DEPTH) {
            double farea;
            const split fs = frame_split(curves, ref_seg, ref_piece, order + t.begin, count,
                                         &bounds, p->fbox, p->fcent, &fcb, &farea);
            if (fs.axis >= 0 && farea > 0 && SAH_TRAVERSAL + fs.cost / farea < split_cost) {
                best = fs;
                split_cost = SAH_TRAVERSAL + fs.cost / farea;
                in_frame = 1;
            }
        }
        /* SAH with traversal cost SAH_TRAVERSAL and intersection cost 1 against a leaf of
         * `count`. */
        int make_leaf = best.axis < 0 || (count <= MAX_LEAF && split_cost >= (double)count);
        uint32_t mid = 0;
        if (best.axis >= 0 && !make_leaf) {
            const box *sb = in_frame ? &fcb : &cb;
            uint32_t *left = tmp + t.begin;
            uint32_t nl = 0, nr = 0;
            for (uint32_t i = t.begin; i < t.end; ++i) {
                const float c =
                    in_frame ? p->fcent[i - t.begin][best.axis] : cent[order[i]][best.axis];
                if (split_bin(c, sb, best.axis) < best.bin)
                    left[nl++] = order[i];
                else
                    tmp[t.end - 1 - nr++] = order[i];
            }
            memcpy(order + t.begin, tmp + t.begin, (size_t)count * sizeof *order);
            mid = t.begin + nl;
        } else if (count > MAX_LEAF && t.depth < MAX_DEPTH) {
            /* All centroids equal on every axis: split by index. */
            mid = t.begin + count / 2;
            make_leaf = 0;
        } else {
            make_leaf = 1;
        }
        if (make_leaf) {
            nd->first = t.begin;
            nd->count = count;
            ++p->leaves;
            continue;
        }
        nd->first = p->nnodes;
        nd->count = 0;
        stack[sp++] = (task){p->nnodes + 1, mid, t.end, t.depth + 1};
        stack[sp++] = (task){p->nnodes, t.begin, mid, t.depth + 1};
        p->nnodes += 2;
    }
    return 1;
}

/* What a job left: its nodes (node 0 the job's task's node) and their ranges, its node and
 * leaf counts and its depth. */
typedef struct job_out {
    brt_bvh_node *nodes;
    uint32_t *range;
    uint32_t nnodes, leaves, depth_max;
} job_out;

/* The jobs of a build (the tasks its first part deferred) and what each left; `failed` is set
 * when one runs out of memory. */
typedef struct build_jobs {
    const build_in *in;
    const task *task;
    job_out *out;
    atomic_int failed;
} build_jobs;

/* Jobs [begin, end) (par_for's share), each into arrays of its own, with scratch of its own. */
static void build_job(void *arg, uint32_t begin, uint32_t end)
{
    build_jobs *J = arg;
    for (uint32_t j = begin; j < end && !atomic_load(&J->failed); ++j) {
        const task t = J->task[j];
        const size_t cap = 2 * (size_t)(t.end - t.begin) - 1; /* a binary tree's nodes */
        build_part p;
        memset(&p, 0, sizeof p);
        p.stack = malloc((size_t)(MAX_DEPTH + 2) * 2 * sizeof *p.stack);
        p.fbox = malloc(FRAME_REFS * sizeof *p.fbox);
        p.fcent = malloc(FRAME_REFS * sizeof *p.fcent);
        p.nodes = malloc(cap * sizeof *p.nodes);
        p.range = malloc(2 * cap * sizeof *p.range);
        p.nnodes = 1;
        const int ok = p.stack && p.fbox && p.fcent && p.nodes && p.range &&
                       build_tasks(J->in, &p, (task){0, t.begin, t.end, t.depth});
        free(p.stack);
        free(p.fbox);
        free(p.fcent);
        free(p.deferred); /* none: a job's part defers no task (defer 0, and no task is empty) */
        if (!ok) {
            free(p.nodes);
            free(p.range);
            atomic_store(&J->failed, 1);
            return;
        }
        /* Room was made for 2 count - 1 nodes; keep what the job used. */
        brt_bvh_node *fit = realloc(p.nodes, (size_t)p.nnodes * sizeof *fit);
        uint32_t *rfit = realloc(p.range, (size_t)p.nnodes * 2 * sizeof *rfit);
        J->out[j] =
            (job_out){fit ? fit : p.nodes, rfit ? rfit : p.range, p.nnodes, p.leaves, p.depth_max};
    }
}

/* How many threads build a tree: $BRT_BUILD_THREADS (1-256), else the processors online (at
 * most 64); 0 and a message on a bad value. */
static int build_threads(void)
{
    const char *e = getenv("BRT_BUILD_THREADS");
    if (e && *e) {
        char *end = NULL;
        const long v = strtol(e, &end, 10);
        if (*end || v < 1 || v > 256) {
            brt__fail(NULL, BRT_ERR_INVALID_ARG,
                      "BRT_BUILD_THREADS '%s': expected a number of threads from 1 to 256", e);
            return 0;
        }
        return (int)v;
    }
    const long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : n > 64 ? 64 : (int)n;
}

/* Runs fn(arg) on `threads` threads, the calling one among them (fewer where threads cannot
 * be made: the calling thread's share then grows, since fn takes work until none is left). */
static void run_threads(int threads, void *(*fn)(void *), void *arg)
{
    pthread_t tid[256];
    int started = 0;
    for (; started + 1 < threads && started < 256; ++started)
        if (pthread_create(&tid[started], NULL, fn, arg) != 0)
            break;
    fn(arg);
    for (int i = 0; i < started; ++i)
        pthread_join(tid[i], NULL);
}

/* A loop over [0, n) in chunks of `chunk`, each taken by the next thread free: fn(arg, begin,
 * end) writes only what belongs to its range, so the result is the same on any number of
 * threads. */
typedef struct par_loop {
    void (*fn)(void *arg, uint32_t begin, uint32_t end);
    void *arg;
    uint32_t n, chunk;
    atomic_uint next;
} par_loop;

static void *par_worker(void *arg)
{
    par_loop *L = arg;
    for (;;) {
        const uint64_t b = (uint64_t)atomic_fetch_add(&L->next, 1u) * L->chunk;
        if (b >= L->n)
            return NULL;
        L->fn(L->arg, (uint32_t)b, b + L->chunk < L->n ? (uint32_t)(b + L->chunk) : L->n);
    }
}

static void par_for(int threads, uint32_t n, uint32_t chunk, void (*fn)(void *, uint32_t, uint32_t),
                    void *arg)
{
    par_loop L;
    L.fn = fn;
    L.arg = arg;
    L.n = n;
    L.chunk = chunk;
    atomic_init(&L.next, 0u);
    const uint32_t chunks = (uint32_t)(((uint64_t)n + chunk - 1) / chunk);
    run_threads((uint32_t)threads < chunks ? threads : (int)chunks, par_worker, &L);
}

/* The chunk of the loops over segments (count_pieces, make_refs) and over wide nodes. */
#define PAR_CHUNK 4096u

/* count_pieces' and make_refs' arguments: the segments, pieces[i] stretches of segment i, the
 * first reference of chunk c (segments c PAR_CHUNK onwards) first[c], and the references'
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

/* How many stretches segments [begin, end) get (segment_pieces). */
static void count_pieces(void *arg, uint32_t begin, uint32_t end)
{
    refs_in *r = arg;
    for (uint32_t i = begin; i < end; ++i)
        r->pieces[i] = (uint8_t)segment_pieces(&r->curves[i]);
}

/* The references of segments [begin, end), a chunk: their boxes, centroids, segments and
 * stretches, and the identity order. */
static void make_refs(void *arg, uint32_t begin, uint32_t end)
{
    refs_in *r = arg;
    const uint8_t *pieces = r->pieces;
    for (uint32_t i = begin, j = r->first[begin / PAR_CHUNK]; i < end; ++i) {
        for (uint32_t p = 0; p < pieces[i]; ++p, ++j) {
            if (pieces[i] == 1)
                segment_box(&r->curves[i], &r->boxes[j]);
            else
                piece_box(&r->curves[i], (double)p / pieces[i], (double)(p + 1) / pieces[i],
                          &r->boxes[j]);
            for (int k = 0; k < 3; ++k)
                r->cent[j][k] = 0.5f * (r->boxes[j].lo[k] + r->boxes[j].hi[k]);
            r->ref_seg[j] = i;
            r->ref_piece[j] = (uint8_t)(p | (uint32_t)pieces[i] << 4);
            r->order[j] = j;
        }
    }
}

/* One node of the tree being assembled: in the first part (part -1) or in job `part`, and its
 * index in the finished tree. */
typedef struct build_ref {
    int32_t part;
    uint32_t i, out;
} build_ref;

/* The first part's node i, or the job whose task's node it is (job_of[i] >= 0). */
static build_ref build_resolve(const int32_t *job_of, uint32_t i, uint32_t out)
{
    return job_of[i] >= 0 ? (build_ref){job_of[i], 0, out} : (build_ref){-1, i, out};
}

/* The first part p1 and the jobs J as one tree in nodes and range (room for all their nodes
 * but the jobs' roots, which are p1's), numbered as one thread building it all would: depth
 * first, an inner node's children given the next two indices when it is reached, the left one
 * reached first. stack: room for MAX_DEPTH + 2 entries. */
static void build_assemble(const build_part *p1, const build_jobs *J, const int32_t *job_of,
                           brt_bvh_node *nodes, uint32_t *range, build_ref *stack)
{
    uint32_t sp = 0, next = 1;
    stack[sp++] = build_resolve(job_of, 0, 0);
    while (sp > 0) {
        const build_ref r = stack[--sp];
        const brt_bvh_node *src = r.part < 0 ? &p1->nodes[r.i] : &J->out[r.part].nodes[r.i];
        const uint32_t *sr = r.part < 0 ? &p1->range[2 * r.i] : &J->out[r.part].range[2 * r.i];
        nodes[r.out] = *src;
        range[2 * r.out] = sr[0];
        range[2 * r.out + 1] = sr[1];
        if (src->count)
            continue;
        const uint32_t a = src->first;
        nodes[r.out].first = next;
        if (r.part < 0) {
            stack[sp++] = build_resolve(job_of, a + 1, next + 1);
            stack[sp++] = build_resolve(job_of, a, next);
        } else {
            stack[sp++] = (build_ref){r.part, a + 1, next + 1};
            stack[sp++] = (build_ref){r.part, a, next};
        }
        next += 2;
    }
}

brt_status brt__bvh_build(const brt_curve *curves, uint32_t n, brt__bvh *out)
{
    memset(out, 0, sizeof *out);
    const double t0 = brt__now_ms();
    const int threads = build_threads();
    if (threads <= 0)
        return BRT_ERR_INVALID_ARG;
    /* The references: pieces[i] stretches of segment i, those of chunk c from first[c]. */
    uint8_t *pieces = malloc((size_t)n);
    const uint32_t chunks = (n + PAR_CHUNK - 1) / PAR_CHUNK;
    uint32_t *first = malloc((size_t)chunks * sizeof *first);
    if (!pieces || !first) {
        free(pieces);
        free(first);
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY, "brt_scene_create: BVH of %u segments", n);
    }
    refs_in ri = {curves, pieces, first, NULL, NULL, NULL, NULL, NULL};
    par_for(threads, n, PAR_CHUNK, count_pieces, &ri);
    uint64_t m64 = 0;
    for (uint32_t i = 0; i < n; ++i) {
        if (i % PAR_CHUNK == 0)
            first[i / PAR_CHUNK] = (uint32_t)(m64 < UINT32_MAX ? m64 : UINT32_MAX);
        m64 += pieces[i];
    }
    if (m64 > UINT32_MAX / 2) {
        free(first);
        free(pieces);
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY,
                         "brt_scene_create: BVH of %u segments: %llu references, more than "
                         "32-bit node indices hold",
                         n, (unsigned long long)m64);
    }
    const uint32_t m = (uint32_t)m64;
    box *boxes = malloc((size_t)m * sizeof *boxes);
    float(*cent)[3] = malloc((size_t)m * sizeof *cent);
    uint32_t *order = malloc((size_t)m * sizeof *order);
    uint32_t *tmp = malloc((size_t)m * sizeof *tmp);
    uint32_t *ref_seg = malloc((size_t)m * sizeof *ref_seg);
    uint8_t *ref_piece = malloc((size_t)m);
    brt_bvh_node *nodes = malloc((size_t)(2 * (size_t)m) * sizeof *nodes);
    uint32_t *range = malloc((size_t)(4 * (size_t)m) * sizeof *range);
    uint32_t *pre_seg = malloc((size_t)m * sizeof *pre_seg);
    uint8_t *pre_piece = malloc((size_t)m);
    task *stack = malloc((size_t)(MAX_DEPTH + 2) * 2 * sizeof *stack);
    box *fbox = malloc(FRAME_REFS * sizeof *fbox); /* a node's references in its frame */
    float(*fcent)[3] = malloc(FRAME_REFS * sizeof *fcent);
    if (!boxes || !cent || !order || !tmp || !ref_seg || !ref_piece || !nodes || !range ||
        !pre_seg || !pre_piece || !stack || !fbox || !fcent) {
        free(fbox);
        free(fcent);
        free(ref_piece);
        free(range);
        free(pre_seg);
        free(pre_piece);
        free(first);
        free(pieces);
        free(boxes);
        free(cent);
        free(order);
        free(tmp);
        free(ref_seg);
        free(nodes);
        free(stack);
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY,
                         "brt_scene_create: BVH of %u segments (%u references)", n, m);
    }
    ri.boxes = boxes;
    ri.cent = cent;
    ri.ref_seg = ref_seg;
    ri.order = order;
    ri.ref_piece = ref_piece;
    par_for(threads, n, PAR_CHUNK, make_refs, &ri);
    free(first);
    free(pieces);
    /* The nodes above the jobs here, then the jobs on the threads, then the parts as one. */
    const build_in in = {curves, boxes, cent, ref_seg, ref_piece, order, tmp};
    build_part p1;
    memset(&p1, 0, sizeof p1);
    p1.nodes = nodes;
    p1.range = range;
    p1.nnodes = 1;
    p1.defer = m / JOB_SHARE > JOB_REFS ? m / JOB_SHARE : JOB_REFS;
    p1.stack = stack;
    p1.fbox = fbox;
    p1.fcent = fcent;
    int ok = build_tasks(&in, &p1, (task){0, 0, m, 0});
    if (ok) { /* room was made for 2m - 1 nodes: keep the first part's */
        brt_bvh_node *fit = realloc(nodes, (size_t)p1.nnodes * sizeof *fit);
        uint32_t *rfit = realloc(range, (size_t)p1.nnodes * 2 * sizeof *rfit);
        p1.nodes = nodes = fit ? fit : nodes;
        p1.range = range = rfit ? rfit : range;
    }
    const uint32_t njobs = p1.ndeferred;
    build_jobs J;
    memset(&J, 0, sizeof J);
    J.in = &in;
    J.task = p1.deferred;
    J.out = calloc(njobs ? njobs : 1, sizeof *J.out);
    int32_t *job_of = malloc((size_t)p1.nnodes * sizeof *job_of);
    ok = ok && J.out && job_of;
    if (ok) {
        atomic_init(&J.failed, 0);
        par_for(threads, njobs, 1, build_job, &J);
        ok = !atomic_load(&J.failed);
    }
    uint32_t nnodes = p1.nnodes, leaves = p1.leaves, depth_max = p1.depth_max, leaf_max = 0;
    brt_bvh_node *tree = NULL;
    uint32_t *tree_range = NULL;
    if (ok) {
        for (uint32_t i = 0; i < p1.nnodes; ++i)
            job_of[i] = -1;
        for (uint32_t j = 0; j < njobs; ++j) {
            job_of[J.task[j].node] = (int32_t)j;
            nnodes += J.out[j].nnodes - 1;
            leaves += J.out[j].leaves;
            if (J.out[j].depth_max > depth_max)
                depth_max = J.out[j].depth_max;
        }
        tree = malloc((size_t)nnodes * sizeof *tree);
        tree_range = malloc((size_t)nnodes * 2 * sizeof *tree_range);
        build_ref *rs = malloc((size_t)(MAX_DEPTH + 2) * 2 * sizeof *rs);
        ok = tree && tree_range && rs;
        if (ok)
            build_assemble(&p1, &J, job_of, tree, tree_range, rs);
        free(rs);
    }
    for (uint32_t j = 0; J.out && j < njobs; ++j) {
        free(J.out[j].nodes);
        free(J.out[j].range);
    }
    free(J.out);
    free(job_of);
    free(p1.deferred);
    free(nodes);
    free(range);
    nodes = tree;
    range = tree_range;
    if (!ok) {
        free(boxes);
        free(cent);
        free(order);
        free(tmp);
        free(ref_seg);
        free(ref_piece);
        free(pre_seg);
        free(pre_piece);
        free(stack);
        free(fbox);
        free(fcent);
        free(nodes);
        free(range);
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY,
                         "brt_scene_create: BVH of %u segments (%u references)", n, m);
    }
    for (uint32_t k = 0; k < m; ++k) {
        pre_piece[k] = ref_piece[order[k]];
        order[k] = ref_seg[order[k]];
    }
    memcpy(pre_seg, order, (size_t)m * sizeof *pre_seg);
    const uint32_t refs = merge_leaf_duplicates(nodes, nnodes, order, m, tmp);
    for (uint32_t i = 0; i < nnodes; ++i)
        if (nodes[i].count > leaf_max)
            leaf_max = nodes[i].count;
    free(boxes);
    free(cent);
    free(tmp);
    free(ref_seg);
    free(ref_piece);
    free(stack);
    free(fbox);
    free(fcent);
    out->nodes = nodes;
    out->range = range;
    out->threads = threads;
    out->pre_seg = pre_seg;
    out->pre_piece = pre_piece;
    out->order = order;
    out->info.references = refs;
    out->info.nodes = nnodes;
    out->info.leaves = leaves;
    out->info.depth = depth_max;
    out->info.max_leaf_size = leaf_max;
    out->info.build_ms = brt__now_ms() - t0;
    return BRT_OK;
}

static double node_area(const brt_bvh_node *n)
{
    const box b = {{n->min_x, n->min_y, n->min_z}, {n->max_x, n->max_y, n->max_z}};
    return box_area(&b);
}

/* The collapse of the binary tree into wide nodes by least SAH cost (the dynamic programme of
 * Ylitie, Karras and Laine, HPG 2017, without merging leaves): cost[W i + j - 1] is the least
 * cost of binary node i's subtree when it may take j (1..W) slots of its wide parent: a leaf
 * takes one, area x count; an inner node in one slot is a wide node of its own, area x
 * SAH_TRAVERSAL plus the best split of W slots between its two children; with more slots, the
 * better of that split of j and of j - 1 slots. Children come after their parent. */
static void collapse_costs(const brt_bvh_node *n2, uint32_t nn2, float *cost)
{
    const int W = BRT_BVH_WIDTH;
    for (uint32_t i = nn2; i-- > 0;) {
        float *c = &cost[(size_t)W * i];
        const double a = node_area(&n2[i]);
        if (n2[i].count) {
            for (int j = 0; j < W; ++j)
                c[j] = (float)(a * n2[i].count);
            continue;
        }
        const float *l = &cost[(size_t)W * n2[i].first];
        const float *r = &cost[(size_t)W * (n2[i].first + 1)];
        float best[BRT_BVH_WIDTH + 1];
        for (int j = 2; j <= W; ++j) {
            best[j] = INFINITY;
            for (int k = 1; k < j; ++k)
                if (l[k - 1] + r[j - k - 1] < best[j])
                    best[j] = l[k - 1] + r[j - k - 1];
        }
        c[0] = (float)(a * SAH_TRAVERSAL) + best[W];
        for (int j = 2; j <= W; ++j)
            c[j - 1] = best[j] < c[j - 2] ? best[j] : c[j - 2];
    }
}

/* The slots of j (2..W) given to the left child of inner node m by the best split. */
static int collapse_left(const brt_bvh_node *n2, const float *cost, uint32_t m, int j)
{
    const int W = BRT_BVH_WIDTH;
    const float *l = &cost[(size_t)W * n2[m].first];
    const float *r = &cost[(size_t)W * (n2[m].first + 1)];
    int best = 1;
    for (int k = 2; k < j; ++k)
        if (l[k - 1] + r[j - k - 1] < l[best - 1] + r[j - best - 1])
            best = k;
    return best;
}

/* Binary node m's subtree given j slots: the wide children it contributes, into kids[*k..]. */
static void collapse_assign(const brt_bvh_node *n2, const float *cost, uint32_t m, int j,
                            uint32_t *kids, int *k)
{
    const float *c = &cost[(size_t)BRT_BVH_WIDTH * m];
    while (j > 1 && c[j - 1] == c[j - 2]) /* fewer slots do as well */
        --j;
    if (j == 1 || n2[m].count) {
        kids[(*k)++] = m;
        return;
    }
    const int left = collapse_left(n2, cost, m, j);
    collapse_assign(n2, cost, n2[m].first, left, kids, k);
    collapse_assign(n2, cost, n2[m].first + 1, j - left, kids, k);
}

/* Inner node i's children for a wide node of at most `width` (2..BRT_BVH_WIDTH) slots, by the
 * collapse costs. Returns how many. */
static int collapse_children(const brt_bvh_node *n2, const float *cost, uint32_t i, int width,
                             uint32_t kids[BRT_BVH_WIDTH])
{
    int k = 0;
    const int left = collapse_left(n2, cost, i, width);
    collapse_assign(n2, cost, n2[i].first, left, kids, &k);
    collapse_assign(n2, cost, n2[i].first + 1, width - left, kids, &k);
    return k;
}

/* Wide node w over binary node i with children kids[0..k): its frame (the identity, or an
 * oriented one by the rule above) and its children's boxes in it, kb[]. Returns 1 for an
 * oriented frame. */
static int orient_node(const brt__bvh *b, const brt_curve *curves, uint32_t i,
                       const uint32_t *kids, int k, box *kb, brt_bvh8_node *w)
{
    const brt_bvh_node *n2 = b->nodes;
    for (int j = 0; j < k; ++j) {
        const brt_bvh_node *c = &n2[kids[j]];
        kb[j] = (box){{c->min_x, c->min_y, c->min_z}, {c->max_x, c->max_y, c->max_z}};
    }
    memset(w->frame, 0, sizeof w->frame);
    for (int a = 0; a < 3; ++a)
        w->frame[a][a] = 1.0f;
    if (n2[i].count != 0 || b->range[2 * i + 1] - b->range[2 * i] > FRAME_REFS)
        return 0;
    /* The candidates: the mean direction of all the node's segments (c = -1), then each
     * child's own, about the node's centre; the children's boxes' summed area in each, a
     * candidate dropped once its sum reaches the best so far. Against the mean of all alone,
     * curly: 83,383 -> 136,061 oriented nodes of 186,180, build 40-70% longer, frames 2-7%
     * faster; fur 76,871 -> 78,031, frames 1-9% faster. */
    const box bi = {{n2[i].min_x, n2[i].min_y, n2[i].min_z},
                    {n2[i].max_x, n2[i].max_y, n2[i].max_z}};
    double world = 0.0, oriented = INFINITY;
    for (int j = 0; j < k; ++j)
        world += box_area(&kb[j]);
    frame f;
    box fb[BRT_BVH_WIDTH];
    for (int c = -1; c < k; ++c) {
        frame g;
        if (!chords_frame(b, curves, c < 0 ? i : kids[c], &bi, &g))
            continue;
        box gb[BRT_BVH_WIDTH];
        double area = 0.0;
        for (int j = 0; j < k && area < oriented; ++j) {
            frame_box(b, curves, kids[j], &g, &gb[j]);
            area += box_area(&gb[j]);
        }
        if (area < oriented) {
            oriented = area;
            f = g;
            memcpy(fb, gb, (size_t)k * sizeof *fb);
        }
    }
    if (!(oriented < FRAME_GAIN * world))
        return 0;
    /* The device's rows are M's columns (see brt_bvh8_node), then (m, FRAME_PAD). */
    const brt_bvh_node *nd = &n2[i];
    const double lo[3] = {nd->min_x, nd->min_y, nd->min_z};
    const double hi[3] = {nd->max_x, nd->max_y, nd->max_z};
    double base = 0.0;
    for (int a = 0; a < 3; ++a) {
        for (int c = 0; c < 3; ++c)
            w->frame[c][a] = f.m[a][c];
        w->frame[3][a] = f.m[a][3];
        base += fabs((double)f.m[a][3]) + 0.5 * fabs(lo[a] + hi[a]) + 2.0 * (hi[a] - lo[a]);
    }
    w->frame[0][3] = nextafterf((float)base, INFINITY);
    w->frame[3][3] = FRAME_PAD;
    memcpy(kb, fb, (size_t)k * sizeof *kb);
    return 1;
}

/* make_wide's own stack: a node pops one task and pushes at most BRT_BVH_WIDTH, and a path of
 * the wide tree is no longer than the binary tree's (MAX_DEPTH at most). */
#define WIDE_STACK (BRT_BVH_WIDTH * (MAX_DEPTH + 2))

typedef struct wide_task {
    uint32_t n2, n4, below; /* below: traversal stack entries under this node's children */
    uint32_t parent, slot;  /* where the parent holds it (parent UINT32_MAX: the root) */
} wide_task;

/* A wide node as make_wide lays it out, for orient_nodes to fill in: its binary node, its
 * children's binary nodes, and where its parent holds it. */
typedef struct wide_plan {
    uint32_t n2, kids[BRT_BVH_WIDTH];
    uint32_t parent, slot, k;
} wide_plan;

/* The device tree from the binary one (children after their parent, as brt__bvh_build makes
 * them). Traversal holds at most below + k stack entries at a node with `below` entries under
 * it and k children, and each child then has below + k - 1 under it. A node's children are
 * descendants of its binary node chosen by the collapse costs (collapse_children) for at most
 * as many slots as BRT_BVH_WIDTH and the stack's budget allow: k <= BRT_BVH_STACK - below - h,
 * h its binary subtree's height. That bounds every path's need by BRT_BVH_STACK, and always
 * leaves a child room for two (its h is at least one less): where a deep tree would need more
 * stack with 8 children everywhere, the nodes near the top keep 8 and deep ones get fewer.
 * *need: the most entries any path holds. cost: collapse_costs of the binary tree. The nodes'
 * frames and boxes are left to orient_nodes (plan[i]: what node i needs for them). */
static int make_wide(const brt__bvh *b, uint32_t cap, brt_bvh8_node *out, wide_plan *plan,
                     uint32_t *nout, uint32_t *need, wide_task *stack, uint32_t *height,
                     const float *cost)
{
    const brt_bvh_node *n2 = b->nodes;
    const uint32_t nn2 = b->info.nodes;
    for (uint32_t i = nn2; i-- > 0;)
        height[i] = n2[i].count ? 0 : 1 + (height[n2[i].first] > height[n2[i].first + 1]
                                                ? height[n2[i].first]
                                                : height[n2[i].first + 1]);
    uint32_t n4 = 1, sp = 0, most = 1;
    stack[sp++] = (wide_task){0, 0, 0, UINT32_MAX, 0};
    while (sp > 0) {
        const wide_task t = stack[--sp];
        wide_plan *pl = &plan[t.n4];
        int k = 1;
        if (n2[t.n2].count == 0) {
            const int64_t room = (int64_t)BRT_BVH_STACK - t.below - height[t.n2];
            if (room < 2)
                return -1; /* cannot happen: the parent's rule left room for two */
            const int width = room < BRT_BVH_WIDTH ? (int)room : BRT_BVH_WIDTH;
            k = collapse_children(n2, cost, t.n2, width, pl->kids);
        } else {
            pl->kids[0] = t.n2; /* the root is a leaf: one slot */
        }
        pl->n2 = t.n2;
        pl->k = (uint32_t)k;
        pl->parent = t.parent;
        pl->slot = t.slot;
        brt_bvh8_node *w = &out[t.n4];
        if (t.below + (uint32_t)k > most)
            most = t.below + (uint32_t)k;
        for (int j = 0; j < BRT_BVH_WIDTH; ++j) {
            if (j >= k) {
                /* NaN bounds: no ray enters an empty slot (brt_box8_enter). */
                w->lo_x[j] = w->lo_y[j] = w->lo_z[j] = NAN;
                w->hi_x[j] = w->hi_y[j] = w->hi_z[j] = NAN;
                w->first[j] = BRT_NO_HIT;
                w->count[j] = 0;
                continue;
            }
            const brt_bvh_node *c = &n2[pl->kids[j]];
            w->count[j] = c->count;
            if (c->count) {
                w->first[j] = c->first;
                continue;
            }
            if (n4 >= cap || sp >= WIDE_STACK)
                return -1; /* cannot happen: see brt__bvh_widen */
            w->first[j] = n4;
            stack[sp++] =
                (wide_task){pl->kids[j], n4++, t.below + (uint32_t)k - 1, t.n4, (uint32_t)j};
        }
    }
    *nout = n4;
    *need = most;
    return 0;
}

/* orient_nodes' arguments: the trees, the plan, and a flag per node, 1 for an oriented frame. */
typedef struct orient_in {
    const brt__bvh *b;
    const brt_curve *curves;
    const wide_plan *plan;
    brt_bvh8_node *out;
    uint8_t *framed;
} orient_in;

/* Wide nodes [begin, end): their frames (orient_node) and their children's boxes in them. */
static void orient_nodes(void *arg, uint32_t begin, uint32_t end)
{
    const orient_in *o = arg;
    for (uint32_t i = begin; i < end; ++i) {
        const wide_plan *pl = &o->plan[i];
        brt_bvh8_node *w = &o->out[i];
        box kb[BRT_BVH_WIDTH];
        o->framed[i] = (uint8_t)orient_node(o->b, o->curves, pl->n2, pl->kids, (int)pl->k, kb, w);
        for (uint32_t j = 0; j < pl->k; ++j) {
            w->lo_x[j] = kb[j].lo[0];
            w->lo_y[j] = kb[j].lo[1];
            w->lo_z[j] = kb[j].lo[2];
            w->hi_x[j] = kb[j].hi[0];
            w->hi_y[j] = kb[j].hi[1];
            w->hi_z[j] = kb[j].hi[2];
        }
    }
}

brt_status brt__bvh_widen(brt__bvh *b, const brt_curve *curves)
{
    const double t0 = brt__now_ms();
    /* A wide node per binary inner node at most ((nodes - 1) / 2 of them: every inner node
     * has two children), or the one root slot of a tree that is a leaf. */
    const uint32_t nn2 = b->info.nodes, cap = nn2 > 1 ? (nn2 - 1) / 2 : 1;
    b->wide = malloc((size_t)cap * sizeof *b->wide);
    wide_task *stack = malloc(WIDE_STACK * sizeof *stack);
    uint32_t *height = malloc((size_t)nn2 * sizeof *height);
    float *cost = malloc((size_t)nn2 * BRT_BVH_WIDTH * sizeof *cost);
    wide_plan *plan = malloc((size_t)cap * sizeof *plan);
    if (!b->wide || !stack || !height || !cost || !plan) {
        free(plan);
        free(cost);
        free(height);
        free(stack);
        free(b->wide);
        b->wide = NULL;
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY, "brt_scene_create: BVH of %u nodes",
                         nn2);
    }
    uint32_t n4 = 0, need = 0, frames = 0;
    collapse_costs(b->nodes, nn2, cost);
    int rc = make_wide(b, cap, b->wide, plan, &n4, &need, stack, height, cost);
    free(cost);
    free(height);
    free(stack);
    uint8_t *framed = rc == 0 ? malloc(n4) : NULL;
    if (rc == 0 && !framed)
        rc = -2;
    if (rc == 0) {
        /* The frames, node by node on the threads; then each oriented node is marked in its
         * parent's count (see brt_bvh8_node). */
        orient_in o = {b, curves, plan, b->wide, framed};
        par_for(b->threads, n4, PAR_CHUNK, orient_nodes, &o);
        for (uint32_t i = 0; i < n4; ++i) {
            frames += framed[i];
            if (framed[i] && plan[i].parent != UINT32_MAX)
                b->wide[plan[i].parent].count[plan[i].slot] = BRT_BVH_FRAMED;
        }
    }
    free(framed);
    free(plan);
    free(b->pre_seg);
    free(b->pre_piece);
    free(b->range);
    b->pre_seg = b->range = NULL;
    b->pre_piece = NULL;
    if (rc == -2) {
        free(b->wide);
        b->wide = NULL;
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY, "brt_scene_create: BVH of %u nodes", nn2);
    }
    if (rc != 0 || need > BRT_BVH_STACK) {
        free(b->wide);
        b->wide = NULL;
        return brt__fail(NULL, BRT_ERR_INVALID_ARG,
                         "brt_scene_create: the BVH needs %u traversal stack entries, more "
                         "than BRT_BVH_STACK (%d)",
                         need, BRT_BVH_STACK);
    }
    brt_bvh8_node *fit = realloc(b->wide, (size_t)n4 * sizeof *fit);
    if (fit)
        b->wide = fit;
    b->wide_nodes = n4;
    b->stack_need = need;
    b->frames = frames;
    b->info.build_ms += brt__now_ms() - t0;
    return BRT_OK;
}

void brt__bvh_free(brt__bvh *b)
{
    free(b->nodes);
    free(b->wide);
    free(b->order);
    free(b->pre_seg);
    free(b->pre_piece);
    free(b->range);
    memset(b, 0, sizeof *b);
}
