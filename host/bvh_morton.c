/* bvh_morton.c - the low quality's binary tree: the references sorted by the Morton code of
 * their centroids (LBVH), each node split where its codes first differ. Linear in the references
 * but for the sort's passes, and no surface-area heuristic at all: the tree the wide collapse and
 * the frames (bvh_wide.c) then work from is a spatial subdivision, not a cost-guided one. */
#include <stdlib.h>
#include <string.h>

#include "bvh_internal.h"

/* 10 bits of v spread to every third bit of 30. */
static uint32_t spread3(uint32_t v)
{
    uint32_t x = v & 0x3ffu;
    x = (x | x << 16) & 0x030000ffu;
    x = (x | x << 8) & 0x0300f00fu;
    x = (x | x << 4) & 0x030c30c3u;
    x = (x | x << 2) & 0x09249249u;
    return x;
}

/* The cell (0 .. 1023) of coordinate c on an axis of the bounds [lo, lo + extent): the
 * centroids' box cut into 2^30 cells. References that share a cell (dense hair, or a box
 * stretched by an outlier) are halved in their sorted order, not by position. */
static uint32_t cell(float c, float lo, float scale)
{
    const float v = (c - lo) * scale;
    return !(v > 0.0f) ? 0u : v >= 1023.0f ? 1023u : (uint32_t)v; /* NaN: 0 */
}

/* Sorts the pairs (key[i], val[i]) by key, stably: least significant digit first, 11 bits a
 * pass (2048 buckets: the scatter stays in cache), with ktmp and vtmp as scratch (the result ends
 * in key and val). Passes whose digit is the same for every key are skipped. 0 when out of memory.
 */
static int radix_sort(uint32_t *key, uint32_t *val, uint32_t *ktmp, uint32_t *vtmp, uint32_t n)
{
    uint32_t *hist = malloc(2048 * sizeof *hist);
    if (!hist)
        return 0;
    uint32_t *ks = key, *kd = ktmp;
    uint32_t *vs = val, *vd = vtmp;
    for (int shift = 0; shift < 32; shift += 11) {
        memset(hist, 0, 2048 * sizeof *hist);
        for (uint32_t i = 0; i < n; ++i)
            ++hist[(ks[i] >> shift) & 0x7ffu];
        if (hist[(ks[0] >> shift) & 0x7ffu] == n)
            continue;
        uint32_t sum = 0;
        for (uint32_t d = 0; d < 2048; ++d) {
            const uint32_t c = hist[d];
            hist[d] = sum;
            sum += c;
        }
        for (uint32_t i = 0; i < n; ++i) {
            const uint32_t at = hist[(ks[i] >> shift) & 0x7ffu]++;
            kd[at] = ks[i];
            vd[at] = vs[i];
        }
        uint32_t *kt = ks;
        ks = kd;
        kd = kt;
        uint32_t *vt = vs;
        vs = vd;
        vd = vt;
    }
    if (ks != key) {
        memcpy(key, ks, (size_t)n * sizeof *key);
        memcpy(val, vs, (size_t)n * sizeof *val);
    }
    free(hist);
    return 1;
}

/* The first index in [b, e) whose code has bit `bit` set (the codes in [b, e) share every
 * bit above it, and are sorted). */
static uint32_t first_with_bit(const uint32_t *code, uint32_t b, uint32_t e, int bit)
{
    while (b < e) {
        const uint32_t mid = b + (e - b) / 2;
        if (code[mid] >> bit & 1u)
            e = mid;
        else
            b = mid + 1;
    }
    return b;
}

/* The leading zero bits of x != 0. */
static int highest_clz(uint32_t x)
{
#if defined(__GNUC__) || defined(__clang__)
    return __builtin_clz(x);
#else
    int n = 0;
    while (!(x >> 31)) {
        x <<= 1;
        ++n;
    }
    return n;
#endif
}

typedef struct mtask {
    uint32_t node, begin, end, depth;
} mtask;

int brt__morton_tree(const box *boxes, float (*cent)[3], uint32_t m, uint32_t *order,
                     brt_bvh_node *nodes, uint32_t *range, uint32_t *nnodes, uint32_t *leaves,
                     uint32_t *depth)
{
    uint32_t *code = brt__alloc_big((size_t)m * sizeof *code);
    uint32_t *ktmp = brt__alloc_big((size_t)m * sizeof *ktmp);
    uint32_t *vtmp = brt__alloc_big((size_t)m * sizeof *vtmp);
    mtask *stack = malloc((size_t)(MAX_DEPTH + 2) * 2 * sizeof *stack);
    int ok = code && ktmp && vtmp && stack;
    if (ok) {
        box cb;
        box_empty(&cb);
        for (uint32_t i = 0; i < m; ++i) {
            const box c = {{cent[i][0], cent[i][1], cent[i][2]},
                           {cent[i][0], cent[i][1], cent[i][2]}};
            box_grow(&cb, &c);
        }
        float scale[3];
        for (int a = 0; a < 3; ++a) {
            const float ext = cb.hi[a] - cb.lo[a];
            scale[a] = ext > 0 ? 1024.0f / ext : 0.0f;
        }
        for (uint32_t i = 0; i < m; ++i) {
            code[i] = spread3(cell(cent[i][0], cb.lo[0], scale[0])) << 2 |
                      spread3(cell(cent[i][1], cb.lo[1], scale[1])) << 1 |
                      spread3(cell(cent[i][2], cb.lo[2], scale[2]));
            order[i] = i;
        }
        ok = radix_sort(code, order, ktmp, vtmp, m);
    }
    free(ktmp);
    free(vtmp);
    if (!ok) {
        free(code);
        free(stack);
        return 0;
    }
    /* Top down, numbered as bvh_build.c numbers its tree: an inner node's children take the
     * next two indices when it is split, and the left one is split first. */
    uint32_t n = 1, nl = 0, dmax = 0, sp = 0;
    stack[sp++] = (mtask){0, 0, m, 0};
    while (sp > 0) {
        const mtask t = stack[--sp];
        const uint32_t count = t.end - t.begin;
        brt_bvh_node *nd = &nodes[t.node];
        range[2 * t.node] = t.begin;
        range[2 * t.node + 1] = t.end;
        if (t.depth > dmax)
            dmax = t.depth;
        if (count == 1 || t.depth >= MAX_DEPTH) {
            nd->first = t.begin;
            nd->count = count;
            ++nl;
            continue;
        }
        const uint32_t diff = code[t.begin] ^ code[t.end - 1];
        uint32_t mid = t.begin + count / 2; /* equal codes: halves */
        if (diff)
            mid = first_with_bit(code, t.begin, t.end, 31 - highest_clz(diff));
        nd->first = n;
        nd->count = 0;
        stack[sp++] = (mtask){n + 1, mid, t.end, t.depth + 1};
        stack[sp++] = (mtask){n, t.begin, mid, t.depth + 1};
        n += 2;
    }
    free(code);
    free(stack);
    /* The boxes bottom up: children come after their parent. */
    for (uint32_t i = n; i-- > 0;) {
        brt_bvh_node *nd = &nodes[i];
        box b;
        box_empty(&b);
        if (nd->count) {
            for (uint32_t k = nd->first; k < nd->first + nd->count; ++k)
                box_grow(&b, &boxes[order[k]]);
        } else {
            for (uint32_t c = nd->first; c < nd->first + 2; ++c) {
                const box cbx = {{nodes[c].min_x, nodes[c].min_y, nodes[c].min_z},
                                 {nodes[c].max_x, nodes[c].max_y, nodes[c].max_z}};
                box_grow(&b, &cbx);
            }
        }
        node_set_box(nd, &b);
    }
    *nnodes = n;
    *leaves = nl;
    *depth = dmax;
    return 1;
}
