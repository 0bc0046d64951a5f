/* bvh.cl - traversal of the 8-wide BVH with a fixed stack, closest-hit and any-hit, over any
 * of the intersectors. Nodes as in bezierrt_types.h (brt_bvh8_node): six rows of the eight
 * children's bounds, one slab each, then their first and count rows, then the node's frame. */

/* What a leaf test yields under either semantics: s, t and dist (distance semantics), or the
 * ray-space-free outputs of the surface semantics (world normal, flags); flags != 0 on a hit.
 * segment: the caller's index, once traversal has chosen. */
typedef struct brt_leaf_hit {
    float s, t, dist;
    uint flags, segment;
    float3 n;
} brt_leaf_hit;

/* An intersector's result as the traversal keeps it, by the method's semantics. */
BRT_INLINE brt_leaf_hit brt_leaf_hit_of_distance(brt_pair_hit h)
{
    brt_leaf_hit out;
    out.segment = BRT_NO_HIT;
    out.s = h.s;
    out.t = h.t;
    out.dist = h.dist;
    out.flags = h.hit ? BRT_SURFACE_HIT : 0u;
    out.n = (float3)(NAN);
    return out;
}

BRT_INLINE brt_leaf_hit brt_leaf_hit_of_surface(brt_surface_hit h)
{
    brt_leaf_hit out;
    out.segment = BRT_NO_HIT;
    out.s = h.s;
    out.t = h.t;
    out.dist = NAN;
    out.flags = h.flags;
    out.n = (float3)(h.nx, h.ny, h.nz);
    return out;
}

/* How each semantics' intersector is called in a leaf: the surface semantics' ones take the
 * caps after the ends. */
#define BRT_LEAF_HIT_OF_DISTANCE brt_leaf_hit_of_distance
#define BRT_LEAF_HIT_OF_SURFACE brt_leaf_hit_of_surface
#define BRT_CAPS_ARG_DISTANCE
#define BRT_CAPS_ARG_SURFACE , caps
#define BRT_INTERSECT_CASE(name, NAME, id, SEM, CULL)                                              \
    if (method == BRT_METHOD_##NAME)                                                               \
        return BRT_LEAF_HIT_OF_##SEM(brt_##name##_intersect_frame(f, tmin, tmax, p0, p1, p2, p3,   \
                                                                  ends BRT_CAPS_ARG_##SEM));

/* Whether a method's candidates go through the lanes' cull first (the table's CULL column). */
#define BRT_CULL_CASE(name, NAME, id, SEM, CULL)                                                   \
    if (method == BRT_METHOD_##NAME)                                                               \
        return BRT_CULL_##CULL;
BRT_INLINE int brt_method_culled(int method)
{
    BRT_METHOD_LIST(BRT_CULL_CASE)
    return 0;
}

/* The intersector of a method (a BRT_METHOD_* value), one case a method of the table
 * (BRT_METHOD_LIST). Called with a constant, so each entry point compiles to one intersector
 * with no branch left and no unused output computed. */
BRT_INLINE brt_leaf_hit brt_intersect_method(int method, const brt_ray_frame *f, float tmin,
                                             float tmax, float4 p0, float4 p1, float4 p2,
                                             float4 p3, uint ends, uint caps)
{
    BRT_METHOD_LIST(BRT_INTERSECT_CASE)
    (void)caps;
    brt_pair_hit miss;
    miss.t = miss.s = miss.dist = NAN;
    miss.hit = 0u;
    return brt_leaf_hit_of_distance(miss);
}

/* ... and the one for a segment that the lanes' cull let through (brt_<name>_intersect_survivor,
 * the same answer without the cull that the lanes' already made), for the methods of the lanes'
 * cull. */
#define BRT_SURVIVOR_CASE(name, NAME, id, SEM, CULL) BRT_SURVIVOR_CASE_##CULL(name, NAME, SEM)
#define BRT_SURVIVOR_CASE_SCALAR(name, NAME, SEM)
#define BRT_SURVIVOR_CASE_LANES(name, NAME, SEM)                                                   \
    if (method == BRT_METHOD_##NAME)                                                               \
        return BRT_LEAF_HIT_OF_##SEM(brt_##name##_intersect_survivor(                              \
            f, tmin, tmax, p0, p1, p2, p3, ends BRT_CAPS_ARG_##SEM));
BRT_INLINE brt_leaf_hit brt_intersect_survivor(int method, const brt_ray_frame *f, float tmin,
                                               float tmax, float4 p0, float4 p1, float4 p2,
                                               float4 p3, uint ends, uint caps)
{
    BRT_METHOD_LIST(BRT_SURVIVOR_CASE)
    return brt_intersect_method(method, f, tmin, tmax, p0, p1, p2, p3, ends, caps);
}

/* Entry distances of the ray org + s / inv (in the boxes' frame) into eight boxes given slab by
 * slab (a row of eight lower or upper bounds each, as in brt_bvh8_node), each grown by pad,
 * within [tmin, tmax] (one float8 per slab), and in *in the boxes entered (-1 in their lanes;
 * the other lanes' distances mean nothing). The entered lanes come straight from the compare,
 * without a select of INFINITY into the others and a second compare against it: the same
 * lanes, one select and one compare fewer. An empty slot's bounds are NaN (host/bvh_build.c),
 * and so are all its slab distances: a compare-select a < b ? a : b gives b when either is NaN,
 * so with the slot's values second in the selects below (and NaN in both operands before that)
 * its entry distance is NaN and fails the final test. That order drops a NaN tmin: the caller
 * makes sure that tmin <= tmax. A zero direction component gives an infinite reciprocal: a ray
 * strictly between that axis's planes gets (-inf, inf), one outside them an empty interval, and
 * one exactly in a plane the NaN of 0 * inf, which the compare-selects turn into an empty
 * interval: a miss, harmless, because every box is widened by a few ulps past what it bounds
 * (host/bvh_build.c), so nothing in it touches its faces. A NaN ray misses. Plain
 * compare-selects are one instruction each on x86 (fmin's NaN rule costs three). */
BRT_INLINE float8 brt_box8_rows(float3 org, float3 inv, float pad, float tmin, float tmax,
                                float8 lo_x, float8 hi_x, float8 lo_y, float8 hi_y, float8 lo_z,
                                float8 hi_z, int8 *in)
{
    const float8 ax = (lo_x - pad - org.x) * inv.x;
    const float8 bx = (hi_x + pad - org.x) * inv.x;
    const float8 ay = (lo_y - pad - org.y) * inv.y;
    const float8 by = (hi_y + pad - org.y) * inv.y;
    const float8 az = (lo_z - pad - org.z) * inv.z;
    const float8 bz = (hi_z + pad - org.z) * inv.z;
    const float8 enter = brt_max8(brt_max8(brt_min8(ax, bx), brt_min8(ay, by)),
                                  brt_max8((float8)(tmin), brt_min8(az, bz)));
    const float8 leave = brt_min8(brt_min8(brt_max8(ax, bx), brt_max8(ay, by)),
                                  brt_min8(brt_max8(az, bz), (float8)(tmax)));
    *in = enter <= leave;
    return enter;
}

/* ... of the eight boxes of wide node nd. */
BRT_INLINE float8 brt_box8_enter(float3 org, float3 inv, float pad, float tmin, float tmax,
                                 __global const brt_bvh8_node *nd, int8 *in)
{
    __global const float *f = (__global const float *)nd;
    return brt_box8_rows(org, inv, pad, tmin, tmax, vload8(0, f), vload8(1, f), vload8(2, f),
                         vload8(3, f), vload8(4, f), vload8(5, f), in);
}

/* BRT_PREFETCH (default: BRT_POCL_CPU, which host/program.c defines for PoCL's CPU devices;
 * -DBRT_PREFETCH=0 in the build options turns it off): a pushed child's node, or its leaf's
 * first segment, is asked of memory when it is pushed, so that the loads of the several
 * children a node enters overlap rather than each waiting for the one before. clang's
 * __builtin_prefetch (PoCL's compiler; OpenCL's prefetch() is a no-op in PoCL 3.1). Elsewhere
 * a push touches no memory but the stack: unmeasured there. */
#ifndef BRT_PREFETCH
#ifdef BRT_POCL_CPU
#define BRT_PREFETCH BRT_POCL_CPU
#else
#define BRT_PREFETCH 0
#endif
#endif
#if BRT_PREFETCH
#define BRT_PREFETCH_LINE(p) __builtin_prefetch(p)
#else
#define BRT_PREFETCH_LINE(p) ((void)(p))
#endif

/* Whether a child's count is a leaf's (an inner child's is 0 or BRT_BVH_FRAMED). */
#define BRT_BVH_LEAF(count) ((int)(count) > 0)

/* Pushes a child (first, count) that the ray enters, with its entry distance. A stack
 * entry is (first, count) in one 64-bit word, count in the high half, and the entry distance
 * in an array of its own: two stores a push, two loads a pop, two moves a step of the sort
 * (three separate arrays, one 16-byte entry, or one 64-bit word with the distance's bits over
 * a packed index: each slower). */
BRT_INLINE void brt_bvh_push(ulong *st_node, float *st_enter, int *sp, uint first, uint count,
                             float enter, __global const brt_bvh8_node *nodes,
                             __global const brt_curve *curves)
{
    if (!BRT_BVH_LEAF(count)) {
        __global const float4 *p = (__global const float4 *)&nodes[first];
        BRT_PREFETCH_LINE(p); /* 320 bytes: five 64-byte lines */
        BRT_PREFETCH_LINE(p + 4);
        BRT_PREFETCH_LINE(p + 8);
        BRT_PREFETCH_LINE(p + 12);
        BRT_PREFETCH_LINE(p + 16);
    } else {
        BRT_PREFETCH_LINE(&curves[first]);
    }
    st_node[*sp] = (ulong)first | (ulong)count << 32;
    st_enter[*sp] = enter;
    ++*sp;
}

/* Farthest at the bottom, nearest on top: an insertion sort of the stack entries from base up
 * to sp (most nodes enter one to three children, at most eight). */
BRT_INLINE void brt_bvh_sort_top(ulong *st_node, float *st_enter, int base, int sp)
{
    for (int i = base + 1; i < sp; ++i) {
        const ulong kn = st_node[i];
        const float ke = st_enter[i];
        int j = i - 1;
        while (j >= base && st_enter[j] < ke) {
            st_node[j + 1] = st_node[j];
            st_enter[j + 1] = st_enter[j];
            --j;
        }
        st_node[j + 1] = kn;
        st_enter[j + 1] = ke;
    }
}

/* Pushes the children entered (lanes of int8 `in`, from brt_box8_rows), at entry distances
 * float8 e, onto the stack (st_node, st_enter; int *psp entries), nearest on top. cf and cc:
 * the children's first and count rows as arrays indexed by slot, a node's in global memory or
 * a tile front's in local memory (a macro, since OpenCL 1.2 has no pointer to both). A push
 * loads its child's two entries as scalars, rather than the node step loading both rows as
 * vectors and a push extracting a lane of each: only the children entered are loaded, and no
 * lane is extracted (every pixel the same). */
#define BRT_BVH_PUSH_ENTERED(e, in, cf, cc, st_node, st_enter, psp, nodes, curves)                 \
    do {                                                                                           \
        const uint m_ = brt_lane_bits8(in);                                                        \
        const int base_ = *(psp);                                                                  \
        int sp_ = base_;                                                                           \
        BRT_BVH_PUSH_LANE(0, s0, e, cf, cc, st_node, st_enter, nodes, curves)                      \
        BRT_BVH_PUSH_LANE(1, s1, e, cf, cc, st_node, st_enter, nodes, curves)                      \
        BRT_BVH_PUSH_LANE(2, s2, e, cf, cc, st_node, st_enter, nodes, curves)                      \
        BRT_BVH_PUSH_LANE(3, s3, e, cf, cc, st_node, st_enter, nodes, curves)                      \
        BRT_BVH_PUSH_LANE(4, s4, e, cf, cc, st_node, st_enter, nodes, curves)                      \
        BRT_BVH_PUSH_LANE(5, s5, e, cf, cc, st_node, st_enter, nodes, curves)                      \
        BRT_BVH_PUSH_LANE(6, s6, e, cf, cc, st_node, st_enter, nodes, curves)                      \
        BRT_BVH_PUSH_LANE(7, s7, e, cf, cc, st_node, st_enter, nodes, curves)                      \
        brt_bvh_sort_top(st_node, st_enter, base_, sp_);                                           \
        *(psp) = sp_;                                                                              \
    } while (0)
/* Lane k (component sk) of BRT_BVH_PUSH_ENTERED, whose m_ and sp_ it uses. */
#define BRT_BVH_PUSH_LANE(k, sk, e, cf, cc, st_node, st_enter, nodes, curves)                      \
    if (m_ & (1u << k))                                                                            \
        brt_bvh_push(st_node, st_enter, &sp_, (cf)[k], (cc)[k], (e).sk, nodes, curves);

/* The inner node `first` of brt_bvh_trace() (oriented when `framed`): the ray (org + s dir,
 * inv = 1 / dir, org1 its origin's 1-norm) against its eight children's boxes within
 * [tmin, best_s], and those it enters pushed onto the stack (st_node, st_enter; *psp entries),
 * nearest on top. */
BRT_INLINE void brt_bvh_node_step(__global const brt_bvh8_node *nodes,
                                  __global const brt_curve *curves, uint first, int framed,
                                  float3 org, float3 dir, float3 inv, float org1, float tmin,
                                  float best_s, ulong *st_node, float *st_enter, int *psp)
{
    __global const brt_bvh8_node *nd = &nodes[first];
    /* The ray in the node's frame (bezierrt_types.h): s is the same there, so entry
     * distances compare across nodes. The world frame costs nothing. Whether the node is
     * oriented comes from its parent's count (from the stack), not from a bit in its own count
     * row, so that this branch waits on no load of the node. */
    __global const float *nf = (__global const float *)nd;
    float3 fo = org, fi = inv;
    float pad = 0.0f;
    if (framed) {
        const float4 c0 = vload4(16, nf), c1 = vload4(17, nf), c2 = vload4(18, nf);
        const float4 mt = vload4(19, nf);
        fo = c0.xyz * org.x + c1.xyz * org.y + c2.xyz * org.z + mt.xyz;
        fi = 1.0f / (c0.xyz * dir.x + c1.xyz * dir.y + c2.xyz * dir.z);
        pad = mt.w * (org1 + c0.w);
    }
    int8 in;
    const float8 e = brt_box8_enter(fo, fi, pad, tmin, best_s, nd, &in);
    BRT_BVH_PUSH_ENTERED(e, in, nd->first, nd->count, st_node, st_enter, psp, nodes, curves);
}

/* A start shared by a work-group's rays (kernels/camera.cl, brt_tile_front_make): at most eight
 * entries of the tree in place of the root, laid out as the first rows of a brt_bvh8_node: their
 * world boxes slab by slab (NaN in the slots unused), first and count; then their number. */
typedef struct brt_tile_front {
    float lo_x[BRT_BVH_WIDTH], hi_x[BRT_BVH_WIDTH];
    float lo_y[BRT_BVH_WIDTH], hi_y[BRT_BVH_WIDTH];
    float lo_z[BRT_BVH_WIDTH], hi_z[BRT_BVH_WIDTH];
    uint first[BRT_BVH_WIDTH], count[BRT_BVH_WIDTH];
    uint n; /* the entries in use; with none, the rows are not filled in */
} brt_tile_front;

/* brt_bvh_trace_from() : the closest hit (any_hit == 0) or the first hit found (any_hit != 0) of
 * the ray o + s d, s in [tmin, tmax], among the scene's segments, with `method` (and `caps` for
 * the surface semantics). nodes: the 8-wide tree (brt_bvh8_node). Each node's box is tested by
 * its parent, the eight together, and the stack keeps a child's (first, count) with its entry
 * distance: a popped entry farther than the closest hit so far is dropped without touching
 * the node. The children entered are pushed nearest on top. An oriented node's boxes are tested
 * with the ray moved into its frame. The walk starts at the root, or, where `front` is not 0,
 * at the entries of a front (brt_tile_front_make) that holds every leaf this ray can reach:
 * their boxes are tested as a node's would be, so the same leaves are reached; they may come in
 * another order, which can change only which of two segments meeting at the same s is kept.
 * The host keeps every path's stack need within BRT_BVH_STACK; a front's entries, at most
 * BRT_BVH_WIDTH - 1 of them under the one popped, come on top of that, hence the larger stack. */
BRT_INLINE brt_leaf_hit brt_bvh_trace_from(__global const brt_curve *curves,
                                           __global const uint *ends, __global const uint *ids,
                                           __global const brt_bvh8_node *nodes, float3 org,
                                           float3 dir, float tmin, float tmax, int any_hit,
                                           int method, uint caps,
                                           __local const brt_tile_front *front)
{
    brt_leaf_hit best;
    best.s = NAN;
    best.t = NAN;
    best.dist = NAN;
    best.flags = 0u;
    best.segment = BRT_NO_HIT;
    best.n = (float3)(NAN);
    /* [tmin, tmax] empty or NaN: no hit (brt_box8_enter drops a NaN tmin). */
    if (!(tmin <= tmax))
        return best;
    /* A front without entries: no ray of the tile can hit. */
    if (front && front->n == 0u)
        return best;
    float best_s = tmax;
    const float3 inv = 1.0f / dir;
    const float org1 = fabs(org.x) + fabs(org.y) + fabs(org.z); /* for oriented nodes' pad */
    ulong st_node[BRT_BVH_STACK + BRT_BVH_WIDTH];
    float st_enter[BRT_BVH_STACK + BRT_BVH_WIDTH];
    int sp = 0;
    /* The root (or the front) before the loop rather than pushed and popped: its loads then
     * wait on nothing but the ray, and a ray that enters none of its boxes never starts the
     * loop. Then inner nodes alone until a leaf is on top: a ray that reaches none never
     * makes the intersectors' frame (a square root and three divisions). No hit is known yet,
     * so nothing on the stack lies beyond best_s. */
    if (front) {
        __local const float *lf = (__local const float *)front;
        int8 in;
        const float8 e =
            brt_box8_rows(org, inv, 0.0f, tmin, best_s, vload8(0, lf), vload8(1, lf), vload8(2, lf),
                          vload8(3, lf), vload8(4, lf), vload8(5, lf), &in);
        BRT_BVH_PUSH_ENTERED(e, in, front->first, front->count, st_node, st_enter, &sp, nodes,
                             curves);
    } else {
        const int root_framed = nodes[0].frame[3][3] != 0.0f; /* its scale: no parent to say */
        brt_bvh_node_step(nodes, curves, 0u, root_framed, org, dir, inv, org1, tmin, best_s,
                          st_node, st_enter, &sp);
    }
    for (;;) {
        if (sp == 0)
            return best;
        const uint count = (uint)(st_node[sp - 1] >> 32);
        if (BRT_BVH_LEAF(count))
            break;
        --sp;
        brt_bvh_node_step(nodes, curves, (uint)st_node[sp], count != 0u, org, dir, inv, org1,
                          tmin, best_s, st_node, st_enter, &sp);
    }
    const brt_ray_frame f = brt_ray_frame_make(org, dir); /* once for all the ray's segments */
    while (sp > 0) {
        --sp;
        if (st_enter[sp] > best_s)
            continue;
        const uint first = (uint)st_node[sp], count = (uint)(st_node[sp] >> 32);
        if (!BRT_BVH_LEAF(count)) {
            brt_bvh_node_step(nodes, curves, first, count != 0u, org, dir, inv, org1, tmin,
                              best_s, st_node, st_enter, &sp);
            continue;
        }
        /* Segment k of the leaf: a segment referenced from several leaves, the closest hit's
         * own, is not retested (a retest bounded by its own s could land a rounding away from
         * it). */
#define BRT_BVH_LEAF_TEST(k, fn)                                                                   \
    {                                                                                              \
        const uint id = ids[k];                                                                    \
        if (id != best.segment) {                                                                  \
            __global const float *cp = (__global const float *)&curves[k];                        \
            const brt_leaf_hit h = fn(method, &f, tmin, best_s, vload4(0, cp), vload4(1, cp),      \
                                      vload4(2, cp), vload4(3, cp), ends[k], caps);                \
            if (h.flags && h.s <= best_s) {                                                        \
                best_s = h.s;                                                                      \
                best = h;                                                                          \
                best.segment = id;                                                                 \
                if (any_hit)                                                                       \
                    return best;                                                                   \
            }                                                                                      \
        }                                                                                          \
    }
#if BRT_LANES > 1 && BRT_LANES_TRAVERSAL
        /* The leaf's segments W at a time through the lanes' cull (bounded by best_s when the
         * leaf is reached, which only lets more through), those it keeps then in order as
         * below: the same tests, with the same best_s each, as without the cull. */
        if (brt_method_culled(method) && count >= BRT_LANES_LEAF_MIN) {
            const uint end = first + count;
            for (uint k0 = first; k0 < end; k0 += BRT_LANES) {
                const uint n = min(end - k0, (uint)BRT_LANES);
                float4 cv[4][BRT_LANES]; /* the lanes past n repeat the last: masked off */
#pragma unroll
                for (uint l = 0; l < BRT_LANES; ++l)
#pragma unroll
                    for (int i = 0; i < 4; ++i)
                        cv[i][l] = vload4(i, (__global const float *)&curves[k0 + min(l, n - 1u)]);
                const brt_lanes_segs ls = brt_lanes_segs_of(cv);
                /* Made here from f, not kept across the walk: its vectors would take registers
                 * from the traversal's loop. */
                const brt_lanes_ray lr = brt_lanes_ray_of(&f, tmin, best_s);
                uint may = brt_lanes_cull(&lr, &ls, (uint)((1ul << n) - 1ul));
                while (may) {
                    const uint k = k0 + 31u - clz(may & (0u - may));
                    may &= may - 1u;
                    BRT_BVH_LEAF_TEST(k, brt_intersect_survivor)
                }
            }
            continue;
        }
#endif
        for (uint k = first; k < first + count; ++k)
            BRT_BVH_LEAF_TEST(k, brt_intersect_method)
#undef BRT_BVH_LEAF_TEST
    }
    return best;
}

/* brt_bvh_trace_from() from the root. */
BRT_INLINE brt_leaf_hit brt_bvh_trace(__global const brt_curve *curves, __global const uint *ends,
                                      __global const uint *ids,
                                      __global const brt_bvh8_node *nodes, float3 org,
                                      float3 dir, float tmin, float tmax, int any_hit,
                                      int method, uint caps)
{
    return brt_bvh_trace_from(curves, ends, ids, nodes, org, dir, tmin, tmax, any_hit, method,
                              caps, 0);
}
