/* bvh_build.c - binned SAH BVH over segment boxes, flattened into brt_bvh_node rows with the
 * two children of an inner node adjacent (first, first + 1). Built on the host, iteratively. */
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

static void box_grow(box *b, const box *c)
{
    for (int k = 0; k < 3; ++k) {
        b->lo[k] = fminf(b->lo[k], c->lo[k]);
        b->hi[k] = fmaxf(b->hi[k], c->hi[k]);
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

typedef struct task {
    uint32_t node, begin, end, depth;
} task;

brt_status brt__bvh_build(const brt_curve *curves, uint32_t n, brt__bvh *out)
{
    memset(out, 0, sizeof *out);
    const double t0 = brt__now_ms();
    box *boxes = malloc((size_t)n * sizeof *boxes);
    float (*cent)[3] = malloc((size_t)n * sizeof *cent);
    uint32_t *order = malloc((size_t)n * sizeof *order);
    uint32_t *tmp = malloc((size_t)n * sizeof *tmp);
    brt_bvh_node *nodes = malloc((size_t)(2 * (size_t)n) * sizeof *nodes);
    task *stack = malloc((size_t)(MAX_DEPTH + 2) * 2 * sizeof *stack);
    if (!boxes || !cent || !order || !tmp || !nodes || !stack) {
        free(boxes);
        free(cent);
        free(order);
        free(tmp);
        free(nodes);
        free(stack);
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY, "brt_scene_create: BVH of %u segments", n);
    }
    for (uint32_t i = 0; i < n; ++i) {
        segment_box(&curves[i], &boxes[i]);
        for (int k = 0; k < 3; ++k)
            cent[i][k] = 0.5f * (boxes[i].lo[k] + boxes[i].hi[k]);
        order[i] = i;
    }
    uint32_t nnodes = 1, sp = 0, leaves = 0, depth_max = 0, leaf_max = 0;
    stack[sp++] = (task){0, 0, n, 0};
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
                box bb[BINS];
                uint32_t bc[BINS] = {0};
                for (int b = 0; b < BINS; ++b)
                    box_empty(&bb[b]);
                for (uint32_t i = t.begin; i < t.end; ++i) {
                    int b = (int)((cent[order[i]][axis] - lo) / ext * BINS);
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
            const float lo = cb.lo[best_axis], ext = cb.hi[best_axis] - cb.lo[best_axis];
            uint32_t *left = tmp + t.begin;
            uint32_t nl = 0, nr = 0;
            for (uint32_t i = t.begin; i < t.end; ++i) {
                int b = (int)((cent[order[i]][best_axis] - lo) / ext * BINS);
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
            if (count > leaf_max)
                leaf_max = count;
            continue;
        }
        nd->first = nnodes;
        nd->count = 0;
        stack[sp++] = (task){nnodes + 1, mid, t.end, t.depth + 1};
        stack[sp++] = (task){nnodes, t.begin, mid, t.depth + 1};
        nnodes += 2;
    }
    free(boxes);
    free(cent);
    free(tmp);
    free(stack);
    out->nodes = nodes;
    out->order = order;
    out->info.nodes = nnodes;
    out->info.leaves = leaves;
    out->info.depth = depth_max;
    out->info.max_leaf_size = leaf_max;
    out->info.build_ms = brt__now_ms() - t0;
    return BRT_OK;
}

void brt__bvh_free(brt__bvh *b)
{
    free(b->nodes);
    free(b->order);
    memset(b, 0, sizeof *b);
}
