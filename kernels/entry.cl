/* entry.cl - __kernel entry points: a bounds check, the loads, one call. */

/* Loads pair i and runs `fn` (an intersector with brt_budan_intersect's arguments, then any
 * more of its own) on it. */
#define BRT_PAIRS_BODY(fn, ...)                                                                    \
    const uint i = get_global_id(0);                                                               \
    if (i >= count)                                                                                \
        return;                                                                                    \
    const float4 r0 = vload4(0, (__global const float *)&rays[i]);                                 \
    const float4 r1 = vload4(1, (__global const float *)&rays[i]);                                 \
    __global const float *cp = (__global const float *)&curves[i];                                 \
    hits[i] = fn(r0.xyz, r1.xyz, r0.w, r1.w, vload4(0, cp), vload4(1, cp), vload4(2, cp),          \
                 vload4(3, cp), __VA_ARGS__)

/* A method's pairs kernel, by its semantics: brt_pair_hit out (distance), or brt_surface_hit
 * out with the caps (BRT_CAPS_*) as the last argument (surface); and by its CULL column: one
 * pair a work-item (SCALAR, and every method when BRT_LANES is 1), or BRT_LANES pairs a
 * work-item through the lanes' cull first (LANES; the host launches count / BRT_LANES items,
 * rounded up), the survivors then one by one through the same scalar code. */
#define BRT_PAIRS_ARGS_DISTANCE                                                                    \
    __global const brt_ray *rays, __global const brt_curve *curves, __global brt_pair_hit *hits,   \
        const uint count
#define BRT_PAIRS_ARGS_SURFACE                                                                     \
    __global const brt_ray *rays, __global const brt_curve *curves,                                \
        __global brt_surface_hit *hits, const uint count, const uint caps
#define BRT_PAIRS_EXTRA_DISTANCE BRT_END_T0 | BRT_END_T1
#define BRT_PAIRS_EXTRA_SURFACE BRT_END_T0 | BRT_END_T1, caps
#define BRT_PAIRS_MISS_DISTANCE brt_pair_miss()
#define BRT_PAIRS_MISS_SURFACE brt_surface_miss()
/* What a pairs kernel built with BRT_STAGE (kernels/isect_budan.cl) writes for a pair that
 * passes the stage: a miss record with hit (flags) 2. */
#define BRT_PAIRS_MARK_DISTANCE brt_pair_marked()
#define BRT_PAIRS_MARK_SURFACE brt_surface_marked()
BRT_INLINE brt_surface_hit brt_surface_marked(void)
{
    brt_surface_hit h = brt_surface_miss();
    h.flags = 2u;
    return h;
}
#define BRT_PAIRS_KERNEL_SCALAR(name, SEM)                                                         \
    __kernel void brt_pairs_##name(BRT_PAIRS_ARGS_##SEM)                                           \
    {                                                                                              \
        BRT_PAIRS_BODY(brt_##name##_intersect, BRT_PAIRS_EXTRA_##SEM);                             \
    }
#if BRT_LANES > 1
/* W pairs from pair base on: each lane its own ray (the lanes' frames made here) and segment;
 * lanes past count repeat the last pair, and are masked off. */
#define BRT_PAIRS_KERNEL_LANES(name, SEM)                                                          \
    __kernel void brt_pairs_##name(BRT_PAIRS_ARGS_##SEM)                                           \
    {                                                                                              \
        const uint base = get_global_id(0) * BRT_LANES;                                            \
        if (base >= count)                                                                         \
            return;                                                                                \
        float4 cv[4][BRT_LANES], rv[2][BRT_LANES];                                                 \
        uint live = 0u;                                                                            \
        _Pragma("unroll") for (int l = 0; l < BRT_LANES; ++l) {                                    \
            const uint i = min(base + (uint)l, count - 1u);                                        \
            live |= (uint)(base + (uint)l < count) << l;                                           \
            _Pragma("unroll") for (int k = 0; k < 4; ++k)                                          \
                cv[k][l] = vload4(k, (__global const float *)&curves[i]);                          \
            rv[0][l] = vload4(0, (__global const float *)&rays[i]);                                \
            rv[1][l] = vload4(1, (__global const float *)&rays[i]);                                \
        }                                                                                          \
        const brt_lanes_segs s = brt_lanes_segs_of(cv);                                            \
        const brt_lanes_ray r = brt_lanes_ray_load(rv);                                            \
        const uint may = BRT_STAGE_AT(0) ? live : brt_lanes_cull(&r, &s, live);                    \
        for (int l = 0; l < BRT_LANES; ++l) {                                                      \
            if (!((live >> l) & 1u))                                                               \
                break;                                                                             \
            const uint i = base + (uint)l;                                                         \
            if (!((may >> l) & 1u)) {                                                              \
                hits[i] = BRT_PAIRS_MISS_##SEM;                                                    \
                continue;                                                                          \
            }                                                                                      \
            if (BRT_STAGE_AT(0) || BRT_STAGE_AT(1)) {                                              \
                hits[i] = BRT_PAIRS_MARK_##SEM;                                                    \
                continue;                                                                          \
            }                                                                                      \
            const float4 r0 = rv[0][l], r1 = rv[1][l];                                             \
            const brt_ray_frame f = brt_ray_frame_make(r0.xyz, r1.xyz);                            \
            hits[i] = brt_##name##_intersect_survivor(&f, r0.w, r1.w, cv[0][l], cv[1][l],          \
                                                      cv[2][l], cv[3][l], BRT_PAIRS_EXTRA_##SEM);  \
        }                                                                                          \
    }
#else
#define BRT_PAIRS_KERNEL_LANES BRT_PAIRS_KERNEL_SCALAR
#endif

/* A traversal result as the distance semantics reports it. */
BRT_INLINE brt_hit brt_distance_hit(brt_leaf_hit h)
{
    brt_hit o;
    o.s = h.s;
    o.t = h.t;
    o.dist = h.dist;
    o.segment = h.segment;
    return o;
}

/* ... and as the surface semantics does. */
BRT_INLINE brt_surface_hit brt_surface_hit_of(brt_leaf_hit h)
{
    brt_surface_hit o;
    o.s = h.s;
    o.t = h.t;
    o.segment = h.segment;
    o.flags = h.flags;
    o.nx = h.n.x;
    o.ny = h.n.y;
    o.nz = h.n.z;
    o.pad = 0.0f;
    return o;
}

/* Scene traversal, one kernel per method: rays in, closest (or any) hits out. The surface
 * semantics' kernel takes the caps as its last argument and writes brt_surface_hit. */
#define BRT_TRACE_BODY(method, caps, to_hit)                                                       \
    const uint i = get_global_id(0);                                                               \
    if (i >= count)                                                                                \
        return;                                                                                    \
    const float4 r0 = vload4(0, (__global const float *)&rays[i]);                                 \
    const float4 r1 = vload4(1, (__global const float *)&rays[i]);                                 \
    hits[i] = to_hit(brt_bvh_trace(curves, ends, ids, nodes, r0.xyz, r1.xyz, r0.w, r1.w,           \
                                   any_hit != 0u, method, caps))
#define BRT_TRACE_KERNEL_DISTANCE(name, method)                                                    \
    __kernel void brt_trace_##name(__global const brt_curve *curves, __global const uint *ends,    \
                                   __global const uint *ids, __global const brt_bvh8_node *nodes,  \
                                   __global const brt_ray *rays, __global brt_hit *hits,           \
                                   const uint count, const uint any_hit)                           \
    {                                                                                              \
        BRT_TRACE_BODY(method, 0u, brt_distance_hit);                                              \
    }
#define BRT_TRACE_KERNEL_SURFACE(name, method)                                                     \
    __kernel void brt_trace_##name(__global const brt_curve *curves, __global const uint *ends,    \
                                   __global const uint *ids, __global const brt_bvh8_node *nodes,  \
                                   __global const brt_ray *rays, __global brt_surface_hit *hits,   \
                                   const uint count, const uint any_hit, const uint caps)          \
    {                                                                                              \
        BRT_TRACE_BODY(method, caps, brt_surface_hit_of);                                          \
    }

/* The render kernels' work-groups take the image's tiles one at a time from a counter that all
 * of a launch's work-groups share (work[0]), rather than a tile each by their group id: a device
 * deals its work-groups to its threads in chunks (PoCL's CPU device: 32 or more at a time), and
 * the thread left with the last chunk then works on while the other waits; taken one by one, the
 * tiles end within a tile of each other (the same pixels either way).
 * The host launches a few work-groups per compute unit (BRT_RENDER_GROUPS_PER_UNIT), and the
 * last to finish (counted in work[1]) sets both counters back to 0 for the next launch. */

/* The work-group's next tile, the same for all its items, or a value >= ntiles when none is
 * left. Its first item takes it and makes the tile's shared start (brt_tile_front_make) into
 * *lfr; *use says whether that was made (not where the root is oriented). Every item of the
 * work-group calls this (barriers), the first time and after each tile. */
BRT_INLINE uint brt_render_next_tile(__global volatile uint *work,
                                     __global const brt_bvh8_node *nodes, brt_camera cam,
                                     uint width, uint height, uint ntiles,
                                     __local brt_tile_front *lfr, __local uint *ltile,
                                     __local int *lmade, int *use)
{
    barrier(CLK_LOCAL_MEM_FENCE); /* every item is done with the tile before */
    if (get_local_id(0) == 0) {
        const uint t = atomic_inc(&work[0]);
        *ltile = t;
        *lmade = t < ntiles && brt_tile_front_make(nodes, cam, t, width, height, lfr);
    }
    barrier(CLK_LOCAL_MEM_FENCE);
    *use = *lmade;
    return *ltile;
}

/* The work-group is done: the last one of the launch to get here zeroes the counters. */
BRT_INLINE void brt_render_done(__global volatile uint *work)
{
    if (get_local_id(0) == 0 && atomic_inc(&work[1]) == (uint)get_num_groups(0) - 1u) {
        atomic_xchg(&work[0], 0u);
        atomic_xchg(&work[1], 0u);
    }
}

/* Whole frames: the camera rays made here, tile by tile, traced, the closest hits out
 * (row-major); `emit` writes pixel i's hit from brt_leaf_hit h (caps: the surface semantics'
 * BRT_CAPS_*, 0 for the distance semantics). Each item of the work-group, of any size, traces
 * a run of the tile's pixels in row-major order (BRT_GROUP_SIZE items: four each, along a
 * row), so that a CPU device, which runs the items one after the other, traces the tile row by
 * row. */
#define BRT_RENDER_BODY(method, caps, emit)                                                        \
    __local brt_tile_front lfr;                                                                    \
    __local uint ltile;                                                                            \
    __local int lmade;                                                                             \
    const uint ts = BRT_RENDER_TILE;                                                               \
    const uint ntiles = (width + ts - 1) / ts * ((height + ts - 1) / ts);                          \
    int use;                                                                                       \
    for (uint tile; (tile = brt_render_next_tile(work, nodes, cam, width, height, ntiles, &lfr,   \
                                                 &ltile, &lmade, &use)) < ntiles;) {              \
        uint x0, y0;                                                                               \
        brt_tile_corner(tile, width, &x0, &y0);                                                    \
        const uint per = (ts * ts + get_local_size(0) - 1) / get_local_size(0);                   \
        const uint j0 = get_local_id(0) * per, j1 = min(j0 + per, ts * ts);                       \
        for (uint j = j0; j < j1; ++j) {                                                           \
            const uint x = x0 + j % ts, y = y0 + j / ts;                                           \
            if (x >= width || y >= height)                                                         \
                continue;                                                                          \
            const uint i = y * width + x;                                                          \
            const brt_ray r = brt_camera_ray(cam, x, y);                                           \
            const brt_leaf_hit h = brt_bvh_trace_from(                                            \
                curves, ends, ids, nodes, (float3)(r.org_x, r.org_y, r.org_z),                     \
                (float3)(r.dir_x, r.dir_y, r.dir_z), r.tmin, r.tmax, 0, method, caps,              \
                use ? &lfr : 0);                                                                   \
            emit;                                                                                  \
        }                                                                                          \
    }                                                                                              \
    brt_render_done(work)

/* A method's render kernel. Every render kernel has the same arguments (BRT_SCENE_ARG_*): the
 * distance semantics' ones take the caps too, and ignore them. */
#define BRT_RENDER_KERNEL_DISTANCE(name, method)                                                   \
    __kernel void brt_render_##name(__global const brt_curve *curves, __global const uint *ends,   \
                                    __global const uint *ids, __global const brt_bvh8_node *nodes, \
                                    const brt_camera cam, __global brt_hit *hits,                  \
                                    const uint width, const uint height, const uint caps,          \
                                    __global volatile uint *work)                                  \
    {                                                                                              \
        (void)caps;                                                                                \
        BRT_RENDER_BODY(method, 0u, hits[i] = brt_distance_hit(h));                                \
    }
#define BRT_RENDER_KERNEL_SURFACE(name, method)                                                    \
    __kernel void brt_render_##name(__global const brt_curve *curves, __global const uint *ends,   \
                                    __global const uint *ids, __global const brt_bvh8_node *nodes, \
                                    const brt_camera cam, __global brt_surface_hit *hits,          \
                                    const uint width, const uint height, const uint caps,          \
                                    __global volatile uint *work)                                  \
    {                                                                                              \
        BRT_RENDER_BODY(method, caps, hits[i] = brt_surface_hit_of(h));                            \
    }

/* The three kernels of every method in the table (BRT_METHOD_LIST), by its semantics. */
#define BRT_METHOD_KERNELS(name, NAME, id, SEM, CULL)                                             \
    BRT_PAIRS_KERNEL_##CULL(name, SEM)                                                             \
    BRT_TRACE_KERNEL_##SEM(name, BRT_METHOD_##NAME)                                                \
    BRT_RENDER_KERNEL_##SEM(name, BRT_METHOD_##NAME)
BRT_METHOD_LIST(BRT_METHOD_KERNELS)

__kernel void brt_camera_rays(const brt_camera cam, __global brt_ray *rays, const uint width,
                              const uint height)
{
    const uint i = get_global_id(0);
    if (i >= width * height)
        return;
    rays[i] = brt_camera_ray(cam, i % width, i / width);
}
