/* bvh_wide.c - the device's 8-wide tree from the binary one (brt__bvh_widen): the binary tree
 * collapsed into wide nodes by least SAH cost within the traversal stack's budget, each node's
 * children's boxes in its frame (bvh_frame.c); and brt__bvh_free. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bvh_internal.h"
#include "pool.h"

/* The most references of a child the medium and low levels' choice of frame looks at, and the
 * cosine above which two candidate directions count as one (about 2.6 degrees). */
#define ORIENT_SAMPLE 16
#define ORIENT_SAME_DIR 0.999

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
 * oriented one by the rule in bvh_frame.c) and its children's boxes in it, kb[]. Returns 1 for an
 * oriented frame. */
static int orient_node(const brt__bvh *b, const brt_curve *curves, uint32_t i, const uint32_t *kids,
                       int k, box *kb, brt_bvh8_node *w)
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
     * candidate dropped once its sum reaches the best so far. A child's direction orients a
     * node where hairs of two directions cross, which the mean of all would leave in the
     * world's frame (curly hair has many), at the cost of a longer build. */
    const box bi = {{n2[i].min_x, n2[i].min_y, n2[i].min_z},
                    {n2[i].max_x, n2[i].max_y, n2[i].max_z}};
    double world = 0.0, oriented = INFINITY;
    for (int j = 0; j < k; ++j)
        world += box_area(&kb[j]);
    frame f;
    box fb[BRT_BVH_WIDTH];
    if (b->pre_pts) {
        /* Medium and low: the candidates' areas estimated from the float points, then the
         * chosen frame's boxes from all of them, padded to contain the exact ones
         * (brt__frame_box_pts). */
        const ref_pts *pts = b->pre_pts;
        const int cands = b->info.quality == BRT_BUILD_QUALITY_LOW ? 0 : k;
        int found = 0, ndirs = 0;
        double dirs[BRT_BVH_WIDTH + 1][3];
        for (int c = -1; c < cands; ++c) {
            /* The candidate's direction from at most ORIENT_SAMPLE chords a child; one within
             * ORIENT_SAME_DIR of a direction already tried is not tried again. */
            const uint32_t cj = c < 0 ? i : kids[c];
            const uint32_t k0 = b->range[2 * cj], k1 = b->range[2 * cj + 1];
            const uint32_t per = c < 0 ? ORIENT_SAMPLE * (uint32_t)k : ORIENT_SAMPLE;
            double *z = dirs[ndirs];
            if (!brt__pts_chords_dir(pts, k0, k1, (k1 - k0 + per - 1) / per, z))
                continue;
            int seen = 0;
            for (int d = 0; d < ndirs && !seen; ++d)
                seen = fabs(z[0] * dirs[d][0] + z[1] * dirs[d][1] + z[2] * dirs[d][2]) >
                       ORIENT_SAME_DIR;
            if (seen)
                continue;
            ++ndirs;
            frame g;
            if (!brt__frame_from_dir(z, &bi, &g))
                continue;
            if (cands == 0) { /* low: the one candidate needs no estimate */
                f = g;
                found = 1;
                oriented = 0.0;
                break;
            }
            double area = 0.0;
            for (int j = 0; j < k && area < oriented; ++j) {
                float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
                /* At most ORIENT_SAMPLE of a child's references, evenly strided: the choice
                 * needs the boxes' sizes, not their exact bounds. */
                const uint32_t q0 = b->range[2 * kids[j]], q1 = b->range[2 * kids[j] + 1];
                const uint32_t step = (q1 - q0 + ORIENT_SAMPLE - 1) / ORIENT_SAMPLE;
                for (uint32_t q = q0; q < q1; q += step)
                    ref_pts_grow(&pts[q], &g, lo, hi);
                if (step > 1)
                    ref_pts_grow(&pts[q1 - 1], &g, lo, hi);
                const box gb = {{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}};
                area += box_area(&gb);
            }
            if (area < oriented) {
                oriented = area;
                f = g;
                found = 1;
            }
        }
        if (!found || !(oriented < FRAME_GAIN * world))
            return 0;
        oriented = 0.0;
        for (int j = 0; j < k; ++j) {
            brt__frame_box_pts(b, kids[j], &f, &fb[j]);
            oriented += box_area(&fb[j]);
        }
        if (!(oriented < FRAME_GAIN * world)) /* the samples may have promised too much */
            return 0;
    }
    for (int c = -1; !b->pre_pts && c < k; ++c) {
        frame g;
        if (!brt__chords_frame(b, curves, c < 0 ? i : kids[c], &bi, &g))
            continue;
        box gb[BRT_BVH_WIDTH];
        double area = 0.0;
        for (int j = 0; j < k && area < oriented; ++j) {
            brt__frame_box(b, curves, kids[j], &g, &gb[j]);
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
        height[i] = n2[i].count ? 0
                                : 1 + (height[n2[i].first] > height[n2[i].first + 1]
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

/* brt_bvh_info.sah_cost of the device tree (its plan: each node's children). */
static double sah_cost(const brt__bvh *b, const wide_plan *plan, uint32_t n4)
{
    double sah = 0.0;
    for (uint32_t i = 0; i < n4; ++i) {
        const brt_bvh8_node *w = &b->wide[i];
        for (uint32_t j = 0; j < plan[i].k; ++j) {
            const box cb = {{w->lo_x[j], w->lo_y[j], w->lo_z[j]},
                            {w->hi_x[j], w->hi_y[j], w->hi_z[j]}};
            const uint32_t c = w->count[j];
            sah += box_area(&cb) * (c == 0 || c == BRT_BVH_FRAMED ? 1.0 : (double)c);
        }
    }
    const double root = node_area(&b->nodes[0]);
    return root > 0 ? sah / root : 0.0;
}

brt_status brt__bvh_widen(brt__bvh *b, const brt_curve *curves)
{
    const double t0 = brt__now_ms();
    /* A wide node per binary inner node at most ((nodes - 1) / 2 of them: every inner node
     * has two children), or the one root slot of a tree that is a leaf. */
    const uint32_t nn2 = b->info.nodes, cap = nn2 > 1 ? (nn2 - 1) / 2 : 1;
    b->wide = brt__alloc_big((size_t)cap * sizeof *b->wide);
    wide_task *stack = malloc(WIDE_STACK * sizeof *stack);
    uint32_t *height = brt__alloc_big((size_t)nn2 * sizeof *height);
    float *cost = brt__alloc_big((size_t)nn2 * BRT_BVH_WIDTH * sizeof *cost);
    wide_plan *plan = brt__alloc_big((size_t)cap * sizeof *plan);
    if (!b->wide || !stack || !height || !cost || !plan) {
        free(plan);
        free(cost);
        free(height);
        free(stack);
        free(b->wide);
        b->wide = NULL;
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY, "brt_scene_create: BVH of %u nodes", nn2);
    }
    uint32_t n4 = 0, need = 0, frames = 0;
    collapse_costs(b->nodes, nn2, cost);
    int rc = make_wide(b, cap, b->wide, plan, &n4, &need, stack, height, cost);
    const double t_collapse = brt__now_ms();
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
        brt__pool_for(b->threads, n4, PAR_CHUNK, orient_nodes, &o);
        for (uint32_t i = 0; i < n4; ++i) {
            frames += framed[i];
            if (framed[i] && plan[i].parent != UINT32_MAX)
                b->wide[plan[i].parent].count[plan[i].slot] = BRT_BVH_FRAMED;
        }
    }
    if (rc == 0)
        b->info.sah_cost = sah_cost(b, plan, n4);
    b->info.collapse_ms = t_collapse - t0;
    b->info.frames_ms = brt__now_ms() - t_collapse;
    free(framed);
    free(plan);
    free(b->pre_seg);
    free(b->pre_piece);
    free(b->pre_pts);
    b->pre_pts = NULL;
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
    free(b->pre_pts);
    b->pre_pts = NULL;
    free(b->range);
    memset(b, 0, sizeof *b);
}
