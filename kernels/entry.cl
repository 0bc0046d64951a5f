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

__kernel void brt_pairs_budan(__global const brt_ray *rays, __global const brt_curve *curves,
                              __global brt_pair_hit *hits, const uint count)
{
    BRT_PAIRS_BODY(brt_budan_intersect, BRT_END_T0 | BRT_END_T1);
}

__kernel void brt_pairs_linear(__global const brt_ray *rays, __global const brt_curve *curves,
                               __global brt_pair_hit *hits, const uint count)
{
    BRT_PAIRS_BODY(brt_linear_intersect, BRT_END_T0 | BRT_END_T1);
}

__kernel void brt_pairs_uniform(__global const brt_ray *rays, __global const brt_curve *curves,
                                __global brt_pair_hit *hits, const uint count)
{
    BRT_PAIRS_BODY(brt_uniform_intersect, BRT_END_T0 | BRT_END_T1);
}

/* Pairs under the surface semantics: the hits are brt_surface_hit; caps as BRT_CAPS_*. */
__kernel void brt_pairs_phantom(__global const brt_ray *rays, __global const brt_curve *curves,
                                __global brt_surface_hit *hits, const uint count, const uint caps)
{
    BRT_PAIRS_BODY(brt_phantom_intersect, BRT_END_T0 | BRT_END_T1, caps);
}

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

/* Scene traversal, one kernel per method: rays in, closest (or any) hits out. */
#define BRT_TRACE_KERNEL(name, method)                                                             \
    __kernel void brt_trace_##name(__global const brt_curve *curves, __global const uint *ends,    \
                                   __global const uint *ids, __global const brt_bvh8_node *nodes,  \
                                   __global const brt_ray *rays, __global brt_hit *hits,           \
                                   const uint count, const uint any_hit)                           \
    {                                                                                              \
        const uint i = get_global_id(0);                                                           \
        if (i >= count)                                                                            \
            return;                                                                                \
        const float4 r0 = vload4(0, (__global const float *)&rays[i]);                             \
        const float4 r1 = vload4(1, (__global const float *)&rays[i]);                             \
        hits[i] = brt_distance_hit(brt_bvh_trace(curves, ends, ids, nodes, r0.xyz, r1.xyz, r0.w,  \
                                                 r1.w, any_hit != 0u, method, 0u));                \
    }

/* Whether the tile's shared start (brt_tile_front_make) is made, into *lfr, by the work-group's
 * first item: where the work-group is one whole tile (BRT_GROUP_SIZE items, global offset 0).
 * Every item of the work-group calls this (a barrier). */
BRT_INLINE int brt_render_front(__global const brt_bvh8_node *nodes, brt_camera cam, uint width,
                                uint height, __local brt_tile_front *lfr, __local int *lmade)
{
    const int whole = get_local_size(0) == BRT_RENDER_TILE * BRT_RENDER_TILE;
    if (whole && get_local_id(0) == 0)
        *lmade = brt_tile_front_make(nodes, cam, (uint)get_group_id(0), width, height, lfr);
    barrier(CLK_LOCAL_MEM_FENCE);
    return whole && *lmade;
}

/* Whole frames: camera rays made here, traced, closest hits out (row-major). */
#define BRT_RENDER_KERNEL(name, method)                                                            \
    __kernel void brt_render_##name(__global const brt_curve *curves, __global const uint *ends,   \
                                    __global const uint *ids, __global const brt_bvh8_node *nodes, \
                                    const brt_camera cam, __global brt_hit *hits,                  \
                                    const uint width, const uint height)                           \
    {                                                                                              \
        __local brt_tile_front lfr;                                                                \
        __local int lmade;                                                                         \
        const int use = brt_render_front(nodes, cam, width, height, &lfr, &lmade);                 \
        uint x, y;                                                                                 \
        if (!brt_tile_pixel(get_global_id(0), width, height, &x, &y))                              \
            return;                                                                                \
        const uint i = y * width + x;                                                              \
        const brt_ray r = brt_camera_ray(cam, x, y);                                               \
        hits[i] = brt_distance_hit(brt_bvh_trace_from(                                            \
            curves, ends, ids, nodes, (float3)(r.org_x, r.org_y, r.org_z),                         \
            (float3)(r.dir_x, r.dir_y, r.dir_z), r.tmin, r.tmax, 0, method, 0u, use ? &lfr : 0));  \
    }

BRT_TRACE_KERNEL(budan, 0)
BRT_TRACE_KERNEL(linear, 1)
BRT_TRACE_KERNEL(uniform, 2)
BRT_RENDER_KERNEL(budan, 0)
BRT_RENDER_KERNEL(linear, 1)
BRT_RENDER_KERNEL(uniform, 2)

/* The surface semantics' scene kernels: brt_surface_hit out, caps as the last argument. */
__kernel void brt_trace_phantom(__global const brt_curve *curves, __global const uint *ends,
                                __global const uint *ids, __global const brt_bvh8_node *nodes,
                                __global const brt_ray *rays, __global brt_surface_hit *hits,
                                const uint count, const uint any_hit, const uint caps)
{
    const uint i = get_global_id(0);
    if (i >= count)
        return;
    const float4 r0 = vload4(0, (__global const float *)&rays[i]);
    const float4 r1 = vload4(1, (__global const float *)&rays[i]);
    hits[i] = brt_surface_hit_of(brt_bvh_trace(curves, ends, ids, nodes, r0.xyz, r1.xyz, r0.w,
                                               r1.w, any_hit != 0u, 3, caps));
}

__kernel void brt_render_phantom(__global const brt_curve *curves, __global const uint *ends,
                                 __global const uint *ids, __global const brt_bvh8_node *nodes,
                                 const brt_camera cam, __global brt_surface_hit *hits,
                                 const uint width, const uint height, const uint caps)
{
    __local brt_tile_front lfr;
    __local int lmade;
    const int use = brt_render_front(nodes, cam, width, height, &lfr, &lmade);
    uint x, y;
    if (!brt_tile_pixel(get_global_id(0), width, height, &x, &y))
        return;
    const uint i = y * width + x;
    const brt_ray r = brt_camera_ray(cam, x, y);
    hits[i] = brt_surface_hit_of(brt_bvh_trace_from(
        curves, ends, ids, nodes, (float3)(r.org_x, r.org_y, r.org_z),
        (float3)(r.dir_x, r.dir_y, r.dir_z), r.tmin, r.tmax, 0, 3, caps, use ? &lfr : 0));
}

__kernel void brt_camera_rays(const brt_camera cam, __global brt_ray *rays, const uint width,
                              const uint height)
{
    const uint i = get_global_id(0);
    if (i >= width * height)
        return;
    rays[i] = brt_camera_ray(cam, i % width, i / width);
}
