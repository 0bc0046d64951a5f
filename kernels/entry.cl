/* entry.cl - __kernel entry points: a bounds check, the loads, one call. */

/* Loads pair i and runs `fn` (an intersector with brt_budan_intersect's signature) on it. */
#define BRT_PAIRS_BODY(fn)                                                                         \
    const uint i = get_global_id(0);                                                               \
    if (i >= count)                                                                                \
        return;                                                                                    \
    const float4 r0 = vload4(0, (__global const float *)&rays[i]);                                 \
    const float4 r1 = vload4(1, (__global const float *)&rays[i]);                                 \
    __global const float *cp = (__global const float *)&curves[i];                                 \
    hits[i] = fn(r0.xyz, r1.xyz, r0.w, r1.w, vload4(0, cp), vload4(1, cp), vload4(2, cp),          \
                 vload4(3, cp), BRT_END_T0 | BRT_END_T1)

__kernel void brt_pairs_budan(__global const brt_ray *rays, __global const brt_curve *curves,
                              __global brt_pair_hit *hits, const uint count)
{
    BRT_PAIRS_BODY(brt_budan_intersect);
}

__kernel void brt_pairs_linear(__global const brt_ray *rays, __global const brt_curve *curves,
                               __global brt_pair_hit *hits, const uint count)
{
    BRT_PAIRS_BODY(brt_linear_intersect);
}

__kernel void brt_pairs_uniform(__global const brt_ray *rays, __global const brt_curve *curves,
                                __global brt_pair_hit *hits, const uint count)
{
    BRT_PAIRS_BODY(brt_uniform_intersect);
}
