/* bvh_build.c - binned SAH BVH over segment references, flattened into brt_bvh_node rows with
 * the two children of an inner node adjacent (first, first + 1). Built on the host,
 * iteratively. A long or diagonal segment is referenced by up to MAX_PIECES boxes, one per
 * stretch [a, b] of its parameter range, each bounding that stretch alone: a ray then meets
 * far fewer leaves than with one box about the whole segment. Every reference stands for the
 * whole segment (the intersectors test all of it), so a hit is the same whichever reference
 * found it; the leaves keep a segment once. In the lower tree a node's split may be chosen in
 * the frame of its hairs' direction. The device's 8-wide tree is made from this one
 * (brt__bvh_widen), each node's boxes in an oriented frame where its hairs share a direction.
 * The references are made in bvh_refs.c, the frames in bvh_frame.c, the wide tree in
 * bvh_wide.c; here, the binned SAH split and the build's tasks and jobs on the host's threads
 * (pool.c). */
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bvh_internal.h"
#include "pool.h"

#define MAX_LEAF 8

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

/* The integer part of a bin coordinate v, 0 where it is negative, NaN or beyond int (a centroid
 * span so small that its scale overflowed): what x86's conversion gave, without the undefined
 * behaviour of converting such a value. */
static inline int bin_index(float v)
{
    return v >= 0.0f && v < 2147483648.0f ? (int)v : 0;
}

/* The bin of centroid coordinate c on `axis` of the centroid bounds cb (extent > 0 there). */
static int split_bin(float c, const box *cb, int axis, int nb)
{
    const float scale = (float)nb / (cb->hi[axis] - cb->lo[axis]);
    const int b = bin_index((c - cb->lo[axis]) * scale);
    return b < 0 ? 0 : b >= nb ? nb - 1 : b;
}

/* The bins of a binned SAH split: per axis, each bin's box and count, and the bin arithmetic
 * of the centroid bounds cb (live: the axis has extent). */
typedef struct sah_bins {
    box bb[3][BINS];
    uint32_t bc[3][BINS];
    float lo[3], scale[3];
    int live[3];
    int nb; /* bins used on each axis (at most BINS) */
} sah_bins;

static void bins_init(sah_bins *s, const box *cb, int nb)
{
    s->nb = nb;
    for (int axis = 0; axis < 3; ++axis) {
        s->live[axis] = cb->hi[axis] - cb->lo[axis] > 0;
        s->lo[axis] = cb->lo[axis];
        s->scale[axis] = s->live[axis] ? (float)nb / (cb->hi[axis] - cb->lo[axis]) : 0.0f;
        for (int b = 0; b < nb; ++b) {
            box_empty(&s->bb[axis][b]);
            s->bc[axis][b] = 0;
        }
    }
}

/* Bins references ix[begin..end) (ix NULL: begin..end) into s, every axis in one pass. */
static void bins_add(sah_bins *s, const box *bx, float (*ce)[3], const uint32_t *ix,
                     uint32_t begin, uint32_t end)
{
    const int nb = s->nb;
    for (uint32_t i = begin; i < end; ++i) {
        const uint32_t r = ix ? ix[i] : i;
        for (int axis = 0; axis < 3; ++axis) {
            /* split_bin's arithmetic, its scale hoisted (the same bins). */
            const int b0 = bin_index((ce[r][axis] - s->lo[axis]) * s->scale[axis]);
            const int b = b0 < 0 ? 0 : b0 >= nb ? nb - 1 : b0;
            ++s->bc[axis][b];
            box_grow(&s->bb[axis][b], &bx[r]);
        }
    }
}

/* s's bins merged into d's (the same bins whatever the order: unions and sums). */
static void bins_merge(sah_bins *d, const sah_bins *s)
{
    for (int axis = 0; axis < 3; ++axis)
        for (int b = 0; b < d->nb; ++b) {
            box_grow(&d->bb[axis][b], &s->bb[axis][b]);
            d->bc[axis][b] += s->bc[axis][b];
        }
}

/* The least-cost split of the binned references. */
static split bins_best(const sah_bins *s)
{
    split best = {-1, 0, INFINITY, s->nb};
    const int nb = s->nb;
    for (int axis = 0; axis < 3; ++axis) {
        if (!s->live[axis])
            continue;
        const box *bb = s->bb[axis];
        const uint32_t *bc = s->bc[axis];
        double right_area[BINS];
        uint32_t right_count[BINS];
        box acc;
        box_empty(&acc);
        uint32_t nacc = 0;
        double area = 0.0;
        for (int b = nb - 1; b > 0; --b) {
            if (bc[b]) { /* an empty bin leaves the box as it was */
                box_grow(&acc, &bb[b]);
                nacc += bc[b];
                area = box_area(&acc);
            }
            right_area[b] = area;
            right_count[b] = nacc;
        }
        box_empty(&acc);
        nacc = 0;
        for (int b = 0; b < nb - 1; ++b) {
            /* After an empty bin the split is the one before it, at the same cost, never
             * taken (the least cost is kept by a strict compare). */
            if (!bc[b])
                continue;
            box_grow(&acc, &bb[b]);
            nacc += bc[b];
            if (right_count[b + 1] == 0)
                continue;
            const double cost = box_area(&acc) * nacc + right_area[b + 1] * right_count[b + 1];
            if (cost < best.cost)
                best = (split){axis, b + 1, cost, nb};
        }
    }
    return best;
}

/* The best split of `count` references, the i-th with box bx[ix[i]] and centroid ce[ix[i]]
 * (ix NULL: bx[i], ce[i]), whose centroids span cb, on nb bins an axis (2..BINS). */
split brt__sah_split(const box *bx, float (*ce)[3], const uint32_t *ix, uint32_t count,
                     const box *cb, int nb)
{
    sah_bins s;
    bins_init(&s, cb, nb);
    bins_add(&s, bx, ce, ix, 0, count);
    return bins_best(&s);
}

int brt__bins_for(uint32_t count)
{
    return count < BINS / 2 ? 2 * (int)count : BINS;
}

typedef struct task {
    uint32_t node, begin, end, depth;
} task;

/* The first node down each path with at most max(JOB_REFS, m / JOB_SHARE) of the m references is
 * the root of a job: its subtree is built by whichever thread takes the job (build_job), after the
 * nodes above the jobs are built in the calling thread (a job holds at most a JOB_SHARE-th of the
 * references once that exceeds JOB_REFS, so that the jobs share out evenly). Each node's split
 * depends on its own references alone, so the tree is the same however the jobs are shared out, and
 * build_assemble numbers it as one thread building it all would: the same tree, bit for bit, on any
 * number of threads. */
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
    const ref_pts *pts; /* NULL: the frame split in double (high quality) */
    ref_pts *pre_pts;   /* pts in the final BVH order, which the jobs write (NULL: none) */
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
    int threads; /* that bin a big node (the upper tree's part; 0 or 1: this one alone) */
    task *deferred;
    task *stack;
    box *fbox;
    float (*fcent)[3];
} build_part;

/* In the upper tree, which the calling thread builds, a node of more references than
 * PAR_BIN_REFS is binned on all the threads, PAR_BIN_CHUNK references a chunk. */
#define PAR_BIN_REFS 32768u
#define PAR_BIN_CHUNK 8192u

/* A big node's references chunk by chunk on the threads: their bounds and centroid bounds
 * (pass 0), then their bins (pass 1), each chunk into its own part, merged in order after. */
typedef struct par_node {
    const box *boxes;
    float (*cent)[3];
    const uint32_t *ix; /* the node's references */
    int pass;
    box *bounds, *cbounds; /* a chunk each */
    const sah_bins *init;  /* the empty bins */
    sah_bins *bins;        /* a chunk each */
} par_node;

static void par_node_chunk(void *arg, uint32_t begin, uint32_t end)
{
    par_node *P = arg;
    const uint32_t c = begin / PAR_BIN_CHUNK;
    if (P->pass == 0) {
        box b, cb;
        box_empty(&b);
        box_empty(&cb);
        for (uint32_t i = begin; i < end; ++i) {
            const uint32_t r = P->ix[i];
            box_grow(&b, &P->boxes[r]);
            const box cc = {{P->cent[r][0], P->cent[r][1], P->cent[r][2]},
                            {P->cent[r][0], P->cent[r][1], P->cent[r][2]}};
            box_grow(&cb, &cc);
        }
        P->bounds[c] = b;
        P->cbounds[c] = cb;
    } else {
        P->bins[c] = *P->init;
        bins_add(&P->bins[c], P->boxes, P->cent, P->ix, begin, end);
    }
}

/* Node t's bounds and centroid bounds, and its best world split, on `threads` threads (t over
 * PAR_BIN_REFS references). The same as one thread's: unions and sums merged in order. 0 when out
 * of memory. */
static int par_node_split(const build_in *in, int threads, task t, box *bounds, box *cb,
                          split *best)
{
    const uint32_t count = t.end - t.begin, chunks = (count + PAR_BIN_CHUNK - 1) / PAR_BIN_CHUNK;
    par_node P = {in->boxes, in->cent, in->order + t.begin, 0, NULL, NULL, NULL, NULL};
    P.bounds = malloc((size_t)chunks * sizeof *P.bounds);
    P.cbounds = malloc((size_t)chunks * sizeof *P.cbounds);
    P.bins = malloc((size_t)chunks * sizeof *P.bins);
    sah_bins init;
    const int ok = P.bounds && P.cbounds && P.bins;
    if (ok) {
        brt__pool_for(threads, count, PAR_BIN_CHUNK, par_node_chunk, &P);
        box_empty(bounds);
        box_empty(cb);
        for (uint32_t c = 0; c < chunks; ++c) {
            box_grow(bounds, &P.bounds[c]);
            box_grow(cb, &P.cbounds[c]);
        }
        bins_init(&init, cb, BINS);
        P.init = &init;
        P.pass = 1;
        brt__pool_for(threads, count, PAR_BIN_CHUNK, par_node_chunk, &P);
        for (uint32_t c = 1; c < chunks; ++c)
            bins_merge(&P.bins[0], &P.bins[c]);
        *best = bins_best(&P.bins[0]);
    }
    free(P.bounds);
    free(P.cbounds);
    free(P.bins);
    return ok;
}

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

/* How node task t splits (its references order[t.begin..t.end), their box bounds and their
 * centroids' cb; par: its world split already binned on the threads, par_best). Returns 1 for a
 * leaf; else 0, the references partitioned and the right child's first at *mid. */
static int node_split(const build_in *in, build_part *p, task t, const box *bounds, const box *cb,
                      int par, split par_best, uint32_t *mid)
{
    const brt_curve *curves = in->curves;
    const box *boxes = in->boxes;
    float(*cent)[3] = in->cent;
    const uint32_t *ref_seg = in->ref_seg;
    const uint8_t *ref_piece = in->ref_piece;
    uint32_t *order = in->order, *tmp = in->tmp;
    const uint32_t count = t.end - t.begin;
    /* The best binned SAH split over the world's axes, and in the lower tree over those of
     * the frame of the node's own hairs (the frame brt__bvh_widen may give a wide node
     * about them), where the boxes of parallel hairs side by side do not overlap: the split
     * whose children's boxes have the smaller area for the node's box in the same frame
     * wins. */
    const double area = box_area(bounds);
    if (in->pts && count == 2 && t.depth < MAX_DEPTH) {
        /* Medium, two references: the one split there is, priced in their frame, then in
         * the world's axes, as the bins would price it (without filling them). */
        double c2 = SAH_TRAVERSAL + brt__pair_frame_cost(&in->pts[order[t.begin]],
                                                         &in->pts[order[t.begin + 1]],
                                                         bounds);
        if (c2 >= 2.0 && area > 0) {
            const double w = SAH_TRAVERSAL + (box_area(&boxes[order[t.begin]]) +
                                              box_area(&boxes[order[t.begin + 1]])) /
                                                 area;
            c2 = w < c2 ? w : c2;
        }
        *mid = t.begin + 1;
        return !(c2 < 2.0);
    }
    split best = {-1, 0, INFINITY, BINS};
    double split_cost = INFINITY; /* SAH_TRAVERSAL + sum of area x count / area */
    /* At medium quality (in->pts) the lower tree bins in the frame first (below). */
    if (count > 1 && t.depth < MAX_DEPTH && !(in->pts && count <= FRAME_REFS)) {
        best = par ? par_best
                   : brt__sah_split(boxes, cent, order + t.begin, count, cb, BINS);
        if (best.axis >= 0 && area > 0)
            split_cost = SAH_TRAVERSAL + best.cost / area;
    }
    int in_frame = 0;
    box fcb;
    if (count > 1 && count <= FRAME_REFS && t.depth < MAX_DEPTH) {
        double farea;
        const split fs =
            in->pts ? brt__frame_split_pts(in->pts, order + t.begin, count, bounds, p->fbox,
                                           p->fcent, &fcb, &farea)
                    : brt__frame_split(curves, ref_seg, ref_piece, order + t.begin, count,
                                       bounds, p->fbox, p->fcent, &fcb, &farea);
        if (fs.axis >= 0 && farea > 0 && SAH_TRAVERSAL + fs.cost / farea < split_cost) {
            best = fs;
            split_cost = SAH_TRAVERSAL + fs.cost / farea;
            in_frame = 1;
        }
        /* Medium: the world's axes too where the frame's split finds none or would make a
         * leaf (hairs crossing, whose mean direction suits neither). */
        if (in->pts && t.depth < MAX_DEPTH &&
            (best.axis < 0 || (count <= MAX_LEAF && split_cost >= (double)count))) {
            const split ws = brt__sah_split(boxes, cent, order + t.begin, count, cb,
                                            brt__bins_for(count));
            if (ws.axis >= 0 && area > 0 && SAH_TRAVERSAL + ws.cost / area < split_cost) {
                best = ws;
                split_cost = SAH_TRAVERSAL + ws.cost / area;
                in_frame = 0;
            }
        }
    }
    /* SAH with traversal cost SAH_TRAVERSAL and intersection cost 1 against a leaf of
     * `count`. */
    int make_leaf = best.axis < 0 || (count <= MAX_LEAF && split_cost >= (double)count);
    if (best.axis >= 0 && !make_leaf) {
        const box *sb = in_frame ? &fcb : cb;
        uint32_t *left = tmp + t.begin;
        uint32_t nl = 0, nr = 0;
        for (uint32_t i = t.begin; i < t.end; ++i) {
            const float c =
                in_frame ? p->fcent[i - t.begin][best.axis] : cent[order[i]][best.axis];
            if (split_bin(c, sb, best.axis, best.nb) < best.bin)
                left[nl++] = order[i];
            else
                tmp[t.end - 1 - nr++] = order[i];
        }
        memcpy(order + t.begin, tmp + t.begin, (size_t)count * sizeof *order);
        *mid = t.begin + nl;
    } else if (count > MAX_LEAF && t.depth < MAX_DEPTH) {
        /* All centroids equal on every axis: split by index. */
        *mid = t.begin + count / 2;
        make_leaf = 0;
    } else {
        make_leaf = 1;
    }
    return make_leaf;
}

/* Builds task root's subtree into part p (root.node one of p's nodes, counted in p->nnodes):
 * binned SAH splits, top down. Returns 0 when out of memory. */
static int build_tasks(const build_in *in, build_part *p, task root)
{
    const box *boxes = in->boxes;
    float(*cent)[3] = in->cent;
    const uint32_t *order = in->order;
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
        split par_best = {-1, 0, INFINITY, BINS};
        const int par = p->threads > 1 && count > PAR_BIN_REFS;
        if (par) {
            if (!par_node_split(in, p->threads, t, &bounds, &cb, &par_best))
                return 0;
        } else {
            box_empty(&bounds);
            box_empty(&cb);
            for (uint32_t i = t.begin; i < t.end; ++i) {
                box_grow(&bounds, &boxes[order[i]]);
                box c = {{cent[order[i]][0], cent[order[i]][1], cent[order[i]][2]},
                         {cent[order[i]][0], cent[order[i]][1], cent[order[i]][2]}};
                box_grow(&cb, &c);
            }
        }
        brt_bvh_node *nd = &nodes[t.node];
        node_set_box(nd, &bounds);
        if (t.depth > p->depth_max)
            p->depth_max = t.depth;
        uint32_t mid = 0;
        const int make_leaf = node_split(in, p, t, &bounds, &cb, par, par_best, &mid);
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

/* A job's references gathered: their data in the job's order, so that its tasks read memory of
 * their own (the order the upper nodes leave is scattered over all the references). */
typedef struct job_refs {
    box *boxes;
    float (*cent)[3];
    uint32_t *ref_seg, *order, *tmp, *id;
    uint8_t *ref_piece;
    ref_pts *pts;
} job_refs;

static void job_refs_free(job_refs *g)
{
    free(g->boxes);
    free(g->cent);
    free(g->ref_seg);
    free(g->order);
    free(g->tmp);
    free(g->id);
    free(g->ref_piece);
    free(g->pts);
}

/* Gathers task t's references from `in` into g (in->order[t.begin + k] becomes local k); 0 when
 * out of memory. */
static int job_refs_gather(const build_in *in, task t, job_refs *g)
{
    const size_t c = t.end - t.begin;
    memset(g, 0, sizeof *g);
    g->boxes = brt__alloc_big(c * sizeof *g->boxes);
    g->cent = brt__alloc_big(c * sizeof *g->cent);
    g->ref_seg = brt__alloc_big(c * sizeof *g->ref_seg);
    g->order = brt__alloc_big(c * sizeof *g->order);
    g->tmp = brt__alloc_big(c * sizeof *g->tmp);
    g->id = brt__alloc_big(c * sizeof *g->id);
    g->ref_piece = brt__alloc_big(c);
    g->pts = in->pts ? brt__alloc_big(c * sizeof *g->pts) : NULL;
    if (!g->boxes || !g->cent || !g->ref_seg || !g->order || !g->tmp || !g->id || !g->ref_piece ||
        (in->pts && !g->pts))
        return 0;
    for (size_t k = 0; k < c; ++k) {
        const uint32_t r = in->order[t.begin + k];
        g->id[k] = r;
        g->boxes[k] = in->boxes[r];
        memcpy(g->cent[k], in->cent[r], sizeof g->cent[k]);
        g->ref_seg[k] = in->ref_seg[r];
        g->ref_piece[k] = in->ref_piece[r];
        if (g->pts)
            g->pts[k] = in->pts[r];
        g->order[k] = (uint32_t)k;
    }
    return 1;
}

/* Jobs [begin, end) (a chunk of brt__pool_for), each into arrays of its own, with scratch of its
 * own, on its references gathered (job_refs): the same splits as on the scattered ones, its
 * positions then moved back to the job's range. */
static void build_job(void *arg, uint32_t begin, uint32_t end)
{
    build_jobs *J = arg;
    for (uint32_t j = begin; j < end && !atomic_load(&J->failed); ++j) {
        const task t = J->task[j];
        const uint32_t count = t.end - t.begin;
        const size_t cap = 2 * (size_t)count - 1; /* a binary tree's nodes */
        build_part p;
        memset(&p, 0, sizeof p);
        job_refs g;
        int ok = job_refs_gather(J->in, t, &g);
        const build_in local = {J->in->curves, g.boxes, g.cent, g.ref_seg, g.ref_piece, g.pts,
                                NULL, g.order, g.tmp};
        p.stack = malloc((size_t)(MAX_DEPTH + 2) * 2 * sizeof *p.stack);
        p.fbox = malloc(FRAME_REFS * sizeof *p.fbox);
        p.fcent = malloc(FRAME_REFS * sizeof *p.fcent);
        p.nodes = brt__alloc_big(cap * sizeof *p.nodes);
        p.range = brt__alloc_big(2 * cap * sizeof *p.range);
        p.nnodes = 1;
        ok = ok && p.stack && p.fbox && p.fcent && p.nodes && p.range &&
             build_tasks(&local, &p, (task){0, 0, count, t.depth});
        free(p.stack);
        free(p.fbox);
        free(p.fcent);
        free(p.deferred); /* none: a job's part defers no task (defer 0, and no task is empty) */
        if (ok) {
            for (uint32_t k = 0; k < count; ++k)
                J->in->order[t.begin + k] = g.id[g.order[k]];
            for (uint32_t k = 0; J->in->pre_pts && k < count; ++k)
                J->in->pre_pts[t.begin + k] = g.pts[g.order[k]];
            for (uint32_t i = 0; i < p.nnodes; ++i) {
                p.range[2 * i] += t.begin;
                p.range[2 * i + 1] += t.begin;
                if (p.nodes[i].count)
                    p.nodes[i].first += t.begin;
            }
        }
        job_refs_free(&g);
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

/* The SAH tree of the m references (quality medium or high) into *nodes and *range (room for
 * 2m - 1 nodes, replaced by arrays that fit): the nodes above the jobs in the calling thread, then
 * the jobs on the threads, then the parts as one. Returns 0 when out of memory (what is left in
 * *nodes_io and *range_io is then the caller's to free). */
static int sah_tree(const build_in *in, int threads, uint32_t m, brt_bvh_node **nodes_io,
                    uint32_t **range_io, uint32_t *nnodes_out, uint32_t *leaves_out,
                    uint32_t *depth_out, task *stack, box *fbox, float (*fcent)[3])
{
    brt_bvh_node *nodes = *nodes_io;
    uint32_t *range = *range_io;
    build_part p1;
    memset(&p1, 0, sizeof p1);
    p1.nodes = nodes;
    p1.range = range;
    p1.nnodes = 1;
    p1.defer = m / JOB_SHARE > JOB_REFS ? m / JOB_SHARE : JOB_REFS;
    p1.threads = threads;
    p1.stack = stack;
    p1.fbox = fbox;
    p1.fcent = fcent;
    int ok = build_tasks(in, &p1, (task){0, 0, m, 0});
    if (ok) { /* room was made for 2m - 1 nodes: keep the first part's */
        brt_bvh_node *fit = realloc(nodes, (size_t)p1.nnodes * sizeof *fit);
        uint32_t *rfit = realloc(range, (size_t)p1.nnodes * 2 * sizeof *rfit);
        p1.nodes = nodes = fit ? fit : nodes;
        p1.range = range = rfit ? rfit : range;
    }
    const uint32_t njobs = p1.ndeferred;
    build_jobs J;
    memset(&J, 0, sizeof J);
    J.in = in;
    J.task = p1.deferred;
    J.out = calloc(njobs ? njobs : 1, sizeof *J.out);
    int32_t *job_of = malloc((size_t)p1.nnodes * sizeof *job_of);
    ok = ok && J.out && job_of;
    if (ok) {
        atomic_init(&J.failed, 0);
        brt__pool_for(threads, njobs, 1, build_job, &J);
        ok = !atomic_load(&J.failed);
    }
    uint32_t nnodes = p1.nnodes, leaves = p1.leaves, depth_max = p1.depth_max;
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
        /* The first part's own leaves' points (the jobs wrote theirs). */
        for (uint32_t i = 0; in->pre_pts && i < p1.nnodes; ++i)
            if (job_of[i] < 0 && p1.nodes[i].count)
                for (uint32_t k = p1.nodes[i].first; k < p1.nodes[i].first + p1.nodes[i].count;
                     ++k)
                    in->pre_pts[k] = in->pts[in->order[k]];
        tree = brt__alloc_big((size_t)nnodes * sizeof *tree);
        tree_range = brt__alloc_big((size_t)nnodes * 2 * sizeof *tree_range);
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
    *nodes_io = tree;
    *range_io = tree_range;
    *nnodes_out = nnodes;
    *leaves_out = leaves;
    *depth_out = depth_max;
    return ok;
}

brt_status brt__bvh_build(const brt_curve *curves, uint32_t n, int quality, brt__bvh *out)
{
    memset(out, 0, sizeof *out);
    out->info.quality = quality;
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
    refs_in ri = {curves, pieces, first, NULL, NULL, NULL, NULL, NULL, NULL,
                  quality == BRT_BUILD_QUALITY_MEDIUM};
    if (quality == BRT_BUILD_QUALITY_LOW)
        memset(pieces, 1, n); /* a reference a segment */
    else
        brt__pool_for(threads, n, PAR_CHUNK, brt__count_pieces, &ri);
    uint64_t m64 = 0;
    for (uint32_t i = 0; i < n; ++i) {
        if (i % PAR_CHUNK == 0)
            first[i / PAR_CHUNK] = (uint32_t)(m64 < UINT32_MAX ? m64 : UINT32_MAX);
        m64 += pieces[i];
    }
    if (m64 > UINT32_MAX / 4) { /* nodes up to 2m, their ranges at 2 node + 1 */
        free(first);
        free(pieces);
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY,
                         "brt_scene_create: BVH of %u segments: %llu references, more than "
                         "32-bit node indices hold",
                         n, (unsigned long long)m64);
    }
    const uint32_t m = (uint32_t)m64;
    box *boxes = brt__alloc_big((size_t)m * sizeof *boxes);
    float(*cent)[3] = brt__alloc_big((size_t)m * sizeof *cent);
    uint32_t *order = brt__alloc_big((size_t)m * sizeof *order);
    uint32_t *tmp = brt__alloc_big((size_t)m * sizeof *tmp);
    uint32_t *ref_seg = brt__alloc_big((size_t)m * sizeof *ref_seg);
    uint8_t *ref_piece = brt__alloc_big((size_t)m);
    brt_bvh_node *nodes = brt__alloc_big((size_t)(2 * (size_t)m) * sizeof *nodes);
    uint32_t *range = brt__alloc_big((size_t)(4 * (size_t)m) * sizeof *range);
    uint32_t *pre_seg = brt__alloc_big((size_t)m * sizeof *pre_seg);
    uint8_t *pre_piece = brt__alloc_big((size_t)m);
    task *stack = malloc((size_t)(MAX_DEPTH + 2) * 2 * sizeof *stack);
    box *fbox = malloc(FRAME_REFS * sizeof *fbox); /* a node's references in its frame */
    float(*fcent)[3] = malloc(FRAME_REFS * sizeof *fcent);
    /* The references' float points, for the faster levels' heuristics. */
    ref_pts *pts =
        quality < BRT_BUILD_QUALITY_HIGH ? brt__alloc_big((size_t)m * sizeof *pts) : NULL;
    if (!boxes || !cent || !order || !tmp || !ref_seg || !ref_piece || !nodes || !range ||
        !pre_seg || !pre_piece || !stack || !fbox || !fcent ||
        (quality < BRT_BUILD_QUALITY_HIGH && !pts)) {
        free(pts);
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
    ri.pts = pts;
    brt__pool_for(threads, n, PAR_CHUNK, brt__make_refs, &ri);
    const double t_refs = brt__now_ms();
    free(first);
    free(pieces);
    /* The float points in BVH order, for the wide tree's frames: written by the jobs of the SAH
     * tree, gathered after the Morton one. */
    ref_pts *pre_pts = pts ? brt__alloc_big((size_t)m * sizeof *pre_pts) : NULL;
    const build_in in = {curves, boxes, cent, ref_seg, ref_piece, pts, pre_pts, order, tmp};
    uint32_t nnodes = 0, leaves = 0, depth_max = 0, leaf_max = 0;
    int ok = !pts || pre_pts;
    if (!ok) {
        free(nodes);
        free(range);
        nodes = NULL;
        range = NULL;
    } else if (quality == BRT_BUILD_QUALITY_LOW) {
        ok = brt__morton_tree(boxes, cent, m, order, nodes, range, &nnodes, &leaves, &depth_max);
        for (uint32_t k = 0; ok && k < m; ++k)
            pre_pts[k] = pts[order[k]];
        if (ok) { /* room was made for 2m - 1 nodes */
            brt_bvh_node *fit = realloc(nodes, (size_t)nnodes * sizeof *fit);
            uint32_t *rfit = realloc(range, (size_t)nnodes * 2 * sizeof *rfit);
            nodes = fit ? fit : nodes;
            range = rfit ? rfit : range;
        } else {
            free(nodes);
            free(range);
            nodes = NULL;
            range = NULL;
        }
    } else {
        ok = sah_tree(&in, threads, m, &nodes, &range, &nnodes, &leaves, &depth_max, stack, fbox,
                      fcent);
    }
    const double t_tree = brt__now_ms();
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
        free(pts);
        free(pre_pts);
        return brt__fail(NULL, BRT_ERR_OUT_OF_MEMORY,
                         "brt_scene_create: BVH of %u segments (%u references)", n, m);
    }
    free(pts);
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
    out->info.refs_ms = t_refs - t0;
    out->info.tree_ms = t_tree - t_refs;
    out->nodes = nodes;
    out->range = range;
    out->threads = threads;
    out->pre_seg = pre_seg;
    out->pre_piece = pre_piece;
    out->pre_pts = pre_pts;
    out->order = order;
    out->info.references = refs;
    out->info.nodes = nnodes;
    out->info.leaves = leaves;
    out->info.depth = depth_max;
    out->info.max_leaf_size = leaf_max;
    out->info.build_ms = brt__now_ms() - t0;
    return BRT_OK;
}
