/* bvh_build.c - binned SAH BVH over segment references, flattened into brt_bvh_node rows with
 * the two children of an inner node adjacent (first, first + 1). Built on the host,
 * iteratively. A long or diagonal segment is referenced by up to MAX_PIECES boxes, one per
 * stretch [a, b] of its parameter range, each bounding that stretch alone: a ray then meets
 * far fewer leaves than with one box about the whole segment. Every reference stands for the
 * whole segment (the intersectors test all of it), so a hit is the same whichever reference
 * found it; the leaves keep a segment once. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

#define BINS 16
#define MAX_LEAF 8
/* Deeper than this, a node becomes a leaf whatever its size: the device stack holds
 * BRT_BVH_STACK entries and traversal needs at most depth + 1. */
#define MAX_DEPTH (BRT_BVH_STACK - 8)
/* Most references a segment gets (1, 2 or 4 stretches of its parameter range), and the
 * surface-area gain a finer cut must bring: its boxes' total area below SPLIT_GAIN times the
 * coarser cut's. */
#define MAX_PIECES 4
#define SPLIT_GAIN 0.7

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

static double box_area(const box *b)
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

/* The box of the stretch [a, b] of the segment: the hull of its own Bezier control points
 * (from the end points and tangents, exact for a cubic; in double) grown by their largest
 * radius, which bounds the radius over the stretch. */
static void piece_box(const brt_curve *c, double a, double b, box *out)
{
    double q[4][4];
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
    const double r = fmax(fmax(q[0][3], q[1][3]), fmax(q[2][3], q[3][3]));
    for (int k = 0; k < 3; ++k) {
        const double lo = fmin(fmin(q[0][k], q[1][k]), fmin(q[2][k], q[3][k]));
        const double hi = fmax(fmax(q[0][k], q[1][k]), fmax(q[2][k], q[3][k]));
        out->lo[k] = widen((float)(lo - r), 0);
        out->hi[k] = widen((float)(hi + r), 1);
    }
}

/* How many references the segment gets: the finest cut (1, 2, 4 .. MAX_PIECES equal stretches)
 * whose boxes' total area is below SPLIT_GAIN times that of the coarser cut kept before it. */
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
    return pieces;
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

typedef struct task {
    uint32_t node, begin, end, depth;
} task;

brt_status brt__bvh_build(const brt_curve *curves, uint32_t n, brt__bvh *out)
{
    memset(out, 0, sizeof *out);
    const double t0 = brt__now_ms();
    /* The references: pieces[i] stretches of segment i. */
    uint8_t *pieces = malloc((size_t)n);
    if (!pieces)
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY, "brt_scene_create: BVH of %u segments", n);
    uint64_t m64 = 0;
    for (uint32_t i = 0; i < n; ++i) {
        pieces[i] = (uint8_t)segment_pieces(&curves[i]);
        m64 += pieces[i];
    }
    if (m64 > UINT32_MAX / 2) {
        free(pieces);
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY,
                         "brt_scene_create: BVH of %u segments: %llu references, more than "
                         "32-bit node indices hold",
                         n, (unsigned long long)m64);
    }
    const uint32_t m = (uint32_t)m64;
    box *boxes = malloc((size_t)m * sizeof *boxes);
    float (*cent)[3] = malloc((size_t)m * sizeof *cent);
    uint32_t *order = malloc((size_t)m * sizeof *order);
    uint32_t *tmp = malloc((size_t)m * sizeof *tmp);
    uint32_t *ref_seg = malloc((size_t)m * sizeof *ref_seg);
    brt_bvh_node *nodes = malloc((size_t)(2 * (size_t)m) * sizeof *nodes);
    task *stack = malloc((size_t)(MAX_DEPTH + 2) * 2 * sizeof *stack);
    if (!boxes || !cent || !order || !tmp || !ref_seg || !nodes || !stack) {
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
    for (uint32_t i = 0, j = 0; i < n; ++i) {
        for (uint32_t p = 0; p < pieces[i]; ++p, ++j) {
            if (pieces[i] == 1)
                segment_box(&curves[i], &boxes[j]);
            else
                piece_box(&curves[i], (double)p / pieces[i], (double)(p + 1) / pieces[i],
                          &boxes[j]);
            for (int k = 0; k < 3; ++k)
                cent[j][k] = 0.5f * (boxes[j].lo[k] + boxes[j].hi[k]);
            ref_seg[j] = i;
            order[j] = j;
        }
    }
    free(pieces);
    uint32_t nnodes = 1, sp = 0, leaves = 0, depth_max = 0, leaf_max = 0;
    stack[sp++] = (task){0, 0, m, 0};
    while (sp > 0) {
        const task t = stack[--sp];
        const uint32_t count = t.end - t.begin;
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
        if (t.depth > depth_max)
            depth_max = t.depth;

        /* The best binned SAH split over the three axes. */
        int best_axis = -1, best_split = 0;
        double best_cost = INFINITY;
        if (count > 1 && t.depth < MAX_DEPTH) {
            for (int axis = 0; axis < 3; ++axis) {
                const float lo = cb.lo[axis], ext = cb.hi[axis] - cb.lo[axis];
                if (!(ext > 0))
                    continue;
                const float scale = (float)BINS / ext; /* the same in the partition below */
                box bb[BINS];
                uint32_t bc[BINS] = {0};
                for (int b = 0; b < BINS; ++b)
                    box_empty(&bb[b]);
                for (uint32_t i = t.begin; i < t.end; ++i) {
                    int b = (int)((cent[order[i]][axis] - lo) * scale);
                    b = b < 0 ? 0 : b >= BINS ? BINS - 1 : b;
                    ++bc[b];
                    box_grow(&bb[b], &boxes[order[i]]);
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
                    double cost = box_area(&acc) * nacc + right_area[b + 1] * right_count[b + 1];
                    if (cost < best_cost) {
                        best_cost = cost;
                        best_axis = axis;
                        best_split = b + 1;
                    }
                }
            }
        }
        /* SAH with traversal cost 1 and intersection cost 1 against a leaf of `count`. */
        const double area = box_area(&bounds);
        const double split_cost = area > 0 ? 1.0 + best_cost / area : INFINITY;
        int make_leaf = best_axis < 0 || (count <= MAX_LEAF && split_cost >= (double)count);
        uint32_t mid = 0;
        if (best_axis >= 0 && !make_leaf) {
            const float lo = cb.lo[best_axis];
            const float scale = (float)BINS / (cb.hi[best_axis] - cb.lo[best_axis]);
            uint32_t *left = tmp + t.begin;
            uint32_t nl = 0, nr = 0;
            for (uint32_t i = t.begin; i < t.end; ++i) {
                int b = (int)((cent[order[i]][best_axis] - lo) * scale);
                b = b < 0 ? 0 : b >= BINS ? BINS - 1 : b;
                if (b < best_split)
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
            ++leaves;
            continue;
        }
        nd->first = nnodes;
        nd->count = 0;
        stack[sp++] = (task){nnodes + 1, mid, t.end, t.depth + 1};
        stack[sp++] = (task){nnodes, t.begin, mid, t.depth + 1};
        nnodes += 2;
    }
    for (uint32_t k = 0; k < m; ++k)
        order[k] = ref_seg[order[k]];
    const uint32_t refs = merge_leaf_duplicates(nodes, nnodes, order, m, tmp);
    for (uint32_t i = 0; i < nnodes; ++i)
        if (nodes[i].count > leaf_max)
            leaf_max = nodes[i].count;
    free(boxes);
    free(cent);
    free(tmp);
    free(ref_seg);
    free(stack);
    /* Room was made for 2m - 1 nodes; keep what the tree uses. */
    brt_bvh_node *fit = realloc(nodes, (size_t)nnodes * sizeof *fit);
    out->nodes = fit ? fit : nodes;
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

/* Inner node i's children pulled up to `width` (2..BRT_BVH_WIDTH) of them: while there is
 * room, the inner child of largest box area gives way to its two children. Returns how many. */
static int gather_children(const brt_bvh_node *n2, uint32_t i, int width,
                           uint32_t kids[BRT_BVH_WIDTH])
{
    int k = 2;
    kids[0] = n2[i].first;
    kids[1] = n2[i].first + 1;
    while (k < width) {
        int pick = -1;
        for (int j = 0; j < k; ++j)
            if (n2[kids[j]].count == 0 &&
                (pick < 0 || node_area(&n2[kids[j]]) > node_area(&n2[kids[pick]])))
                pick = j;
        if (pick < 0)
            break;
        const uint32_t c = kids[pick];
        kids[pick] = n2[c].first;
        kids[k++] = n2[c].first + 1;
    }
    return k;
}

/* make_wide's own stack: a node pops one task and pushes at most BRT_BVH_WIDTH, and a path of
 * the wide tree is no longer than the binary tree's (MAX_DEPTH at most). */
#define WIDE_STACK (BRT_BVH_WIDTH * (MAX_DEPTH + 2))

typedef struct wide_task {
    uint32_t n2, n4, below; /* below: traversal stack entries under this node's children */
} wide_task;

/* The device tree from the binary one (children after their parent, as brt__bvh_build makes
 * them). Traversal holds at most below + k stack entries at a node with `below` entries under
 * it and k children, and each child then has below + k - 1 under it. A node gets as many
 * children as BRT_BVH_WIDTH allows and the stack's budget: k <= BRT_BVH_STACK - below - h, h
 * its binary subtree's height. That bounds every path's need by BRT_BVH_STACK, and always
 * leaves a child room for two (its h is at least one less): where a deep tree would need more
 * stack with 8 children everywhere, the nodes near the top keep 8 and deep ones get fewer.
 * *need: the most entries any path holds. */
static int make_wide(const brt_bvh_node *n2, uint32_t nn2, uint32_t cap, brt_bvh8_node *out,
                     uint32_t *nout, uint32_t *need, wide_task *stack, uint32_t *height)
{
    for (uint32_t i = nn2; i-- > 0;)
        height[i] = n2[i].count ? 0 : 1 + (height[n2[i].first] > height[n2[i].first + 1]
                                                ? height[n2[i].first]
                                                : height[n2[i].first + 1]);
    uint32_t n4 = 1, sp = 0, most = 1;
    stack[sp++] = (wide_task){0, 0, 0};
    while (sp > 0) {
        const wide_task t = stack[--sp];
        uint32_t kids[BRT_BVH_WIDTH];
        int k = 1;
        if (n2[t.n2].count == 0) {
            const int64_t room = (int64_t)BRT_BVH_STACK - t.below - height[t.n2];
            if (room < 2)
                return -1; /* cannot happen: the parent's rule left room for two */
            const int width = room < BRT_BVH_WIDTH ? (int)room : BRT_BVH_WIDTH;
            k = gather_children(n2, t.n2, width, kids);
        } else {
            kids[0] = t.n2; /* the root is a leaf: one slot */
        }
        brt_bvh8_node *w = &out[t.n4];
        if (t.below + (uint32_t)k > most)
            most = t.below + (uint32_t)k;
        for (int j = 0; j < BRT_BVH_WIDTH; ++j) {
            if (j >= k) {
                w->lo_x[j] = w->lo_y[j] = w->lo_z[j] = 0.0f;
                w->hi_x[j] = w->hi_y[j] = w->hi_z[j] = 0.0f;
                w->first[j] = BRT_NO_HIT;
                w->count[j] = 0;
                continue;
            }
            const brt_bvh_node *c = &n2[kids[j]];
            w->lo_x[j] = c->min_x;
            w->lo_y[j] = c->min_y;
            w->lo_z[j] = c->min_z;
            w->hi_x[j] = c->max_x;
            w->hi_y[j] = c->max_y;
            w->hi_z[j] = c->max_z;
            w->count[j] = c->count;
            if (c->count) {
                w->first[j] = c->first;
                continue;
            }
            if (n4 >= cap || sp >= WIDE_STACK)
                return -1; /* cannot happen: see brt__bvh_widen */
            w->first[j] = n4;
            stack[sp++] = (wide_task){kids[j], n4++, t.below + (uint32_t)k - 1};
        }
    }
    *nout = n4;
    *need = most;
    return 0;
}

brt_status brt__bvh_widen(brt__bvh *b)
{
    const double t0 = brt__now_ms();
    /* A wide node per binary inner node at most ((nodes - 1) / 2 of them: every inner node
     * has two children), or the one root slot of a tree that is a leaf. */
    const uint32_t nn2 = b->info.nodes, cap = nn2 > 1 ? (nn2 - 1) / 2 : 1;
    b->wide = malloc((size_t)cap * sizeof *b->wide);
    wide_task *stack = malloc(WIDE_STACK * sizeof *stack);
    uint32_t *height = malloc((size_t)nn2 * sizeof *height);
    if (!b->wide || !stack || !height) {
        free(height);
        free(stack);
        free(b->wide);
        b->wide = NULL;
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY, "brt_scene_create: BVH of %u nodes",
                         nn2);
    }
    uint32_t n4 = 0, need = 0;
    const int rc = make_wide(b->nodes, nn2, cap, b->wide, &n4, &need, stack, height);
    free(height);
    free(stack);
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
    b->info.build_ms += brt__now_ms() - t0;
    return BRT_OK;
}

void brt__bvh_free(brt__bvh *b)
{
    free(b->nodes);
    free(b->wide);
    free(b->order);
    memset(b, 0, sizeof *b);
}
