/* bvh.cl - flat BVH2 traversal with a fixed stack, closest-hit and any-hit, over any of the
 * intersectors. Nodes as in bezierrt_types.h: a row of min.xyz | first and a row of
 * max.xyz | count, read as float4 with the .w lanes bit-cast. */

/* Entry distance of the ray into the box within [tmin, tmax], or INFINITY when it misses.
 * A zero direction component gives an infinite reciprocal; the NaN of 0 * inf that follows is
 * ignored by fmin/fmax, which leaves that axis unconstrained (conservative). */
BRT_INLINE float brt_box_enter(float3 org, float3 inv_dir, float tmin, float tmax, float4 lo,
                               float4 hi)
{
    const float3 t0 = (lo.xyz - org) * inv_dir, t1 = (hi.xyz - org) * inv_dir;
    const float3 tn = fmin(t0, t1), tf = fmax(t0, t1);
    const float enter = fmax(fmax(tn.x, tn.y), fmax(tn.z, tmin));
    const float leave = fmin(fmin(tf.x, tf.y), fmin(tf.z, tmax));
    return enter <= leave ? enter : INFINITY;
}

/* What a leaf test yields under either semantics: s, t and dist (distance semantics), or the
 * ray-space-free outputs of the surface semantics (world normal, flags); flags != 0 on a hit.
 * segment: the caller's index, once traversal has chosen. */
typedef struct brt_leaf_hit {
    float s, t, dist;
    uint flags, segment;
    float3 n;
} brt_leaf_hit;

/* The intersector of a method (BRT_METHOD_* values). Called with a constant, so each entry point
 * compiles to one intersector with no branch left and no unused output computed. */
BRT_INLINE brt_leaf_hit brt_intersect_method(int method, const brt_ray_frame *f, float tmin,
                                             float tmax, float4 p0, float4 p1, float4 p2,
                                             float4 p3, uint ends, uint caps)
{
    brt_leaf_hit out;
    out.segment = BRT_NO_HIT;
    if (method == 3) {
        const brt_surface_hit h =
            brt_phantom_intersect_frame(f, tmin, tmax, p0, p1, p2, p3, ends, caps);
        out.s = h.s;
        out.t = h.t;
        out.dist = NAN;
        out.flags = h.flags;
        out.n = (float3)(h.nx, h.ny, h.nz);
        return out;
    }
    const brt_pair_hit h =
        method == 1   ? brt_linear_intersect_frame(f, tmin, tmax, p0, p1, p2, p3, ends)
        : method == 2 ? brt_uniform_intersect_frame(f, tmin, tmax, p0, p1, p2, p3, ends)
                      : brt_budan_intersect_frame(f, tmin, tmax, p0, p1, p2, p3, ends);
    out.s = h.s;
    out.t = h.t;
    out.dist = h.dist;
    out.flags = h.hit ? BRT_SURFACE_HIT : 0u;
    out.n = (float3)(NAN);
    return out;
}

/* Pushes the node whose rows are lo, hi (first and count in their .w) with its entry distance. */
BRT_INLINE void brt_bvh_push(uint *st_first, uint *st_count, float *st_enter, int *sp, float4 lo,
                             float4 hi, float enter)
{
    st_first[*sp] = as_uint(lo.w);
    st_count[*sp] = as_uint(hi.w);
    st_enter[*sp] = enter;
    ++*sp;
}

/* brt_bvh_trace() : the closest hit (any_hit == 0) or the first hit found (any_hit != 0) of the
 * ray o + s d, s in [tmin, tmax], among the scene's segments, with `method` (and `caps` for the
 * surface semantics). Each node's box is tested once, by its parent, and the stack keeps the
 * child's (first, count) with its entry distance: a popped entry farther than the closest hit
 * so far is dropped without touching the node. An inner node pushes its farther child first.
 * The host builder keeps the depth below BRT_BVH_STACK. */
BRT_INLINE brt_leaf_hit brt_bvh_trace(__global const brt_curve *curves, __global const uint *ends,
                                      __global const uint *ids,
                                      __global const brt_bvh_node *nodes, float3 org, float3 dir,
                                      float tmin, float tmax, int any_hit, int method, uint caps)
{
    brt_leaf_hit best;
    best.s = NAN;
    best.t = NAN;
    best.dist = NAN;
    best.flags = 0u;
    best.segment = BRT_NO_HIT;
    best.n = (float3)(NAN);
    float best_s = tmax;
    const float3 inv = 1.0f / dir;
    const brt_ray_frame f = brt_ray_frame_make(org, dir); /* once for all the ray's segments */
    uint st_first[BRT_BVH_STACK], st_count[BRT_BVH_STACK];
    float st_enter[BRT_BVH_STACK];
    int sp = 0;
    {
        __global const float *nf = (__global const float *)&nodes[0];
        const float4 lo = vload4(0, nf), hi = vload4(1, nf);
        const float e = brt_box_enter(org, inv, tmin, best_s, lo, hi);
        if (e != INFINITY)
            brt_bvh_push(st_first, st_count, st_enter, &sp, lo, hi, e);
    }
    while (sp > 0) {
        --sp;
        if (st_enter[sp] > best_s)
            continue;
        const uint first = st_first[sp], count = st_count[sp];
        if (count == 0u) {
            __global const float *a = (__global const float *)&nodes[first];
            __global const float *b = (__global const float *)&nodes[first + 1u];
            const float4 alo = vload4(0, a), ahi = vload4(1, a);
            const float4 blo = vload4(0, b), bhi = vload4(1, b);
            const float ea = brt_box_enter(org, inv, tmin, best_s, alo, ahi);
            const float eb = brt_box_enter(org, inv, tmin, best_s, blo, bhi);
            /* The nearer child goes on top; a missed child (INFINITY) not at all. */
            const int a_near = ea <= eb;
            const float en = a_near ? ea : eb, ef = a_near ? eb : ea;
            if (ef != INFINITY)
                brt_bvh_push(st_first, st_count, st_enter, &sp, a_near ? blo : alo,
                             a_near ? bhi : ahi, ef);
            if (en != INFINITY)
                brt_bvh_push(st_first, st_count, st_enter, &sp, a_near ? alo : blo,
                             a_near ? ahi : bhi, en);
            continue;
        }
        for (uint k = first; k < first + count; ++k) {
            __global const float *cp = (__global const float *)&curves[k];
            const brt_leaf_hit h =
                brt_intersect_method(method, &f, tmin, best_s, vload4(0, cp), vload4(1, cp),
                                     vload4(2, cp), vload4(3, cp), ends[k], caps);
            if (h.flags && h.s <= best_s) {
                best_s = h.s;
                best = h;
                best.segment = ids[k];
                if (any_hit)
                    return best;
            }
        }
    }
    return best;
}
