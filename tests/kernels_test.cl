/* kernels_test.cl - entry points that expose the intersector's building blocks to
 * tests/test_kernels.c. Appended after the embeddable sources, as another renderer would do. */

/* in: dh (unit), a3 per item; out: ex, ey. */
__kernel void t_frame(__global const float4 *in, __global float4 *out, const uint n)
{
    const uint i = get_global_id(0);
    if (i >= n)
        return;
    float3 ex, ey;
    brt_budan_frame(in[2 * i].xyz, in[2 * i + 1].xyz, &ex, &ey);
    out[2 * i] = (float4)(ex, 0.0f);
    out[2 * i + 1] = (float4)(ey, 0.0f);
}

/* The setup's coefficients: q[3] c[4] z[4] q1[3] c1[3] z1[2] inv_dlen wmax pad (21 floats). */
__kernel void t_setup(__global const brt_ray *rays, __global const brt_curve *curves,
                      __global float *out, const uint n)
{
    const uint i = get_global_id(0);
    if (i >= n)
        return;
    const float4 r0 = vload4(0, (__global const float *)&rays[i]);
    const float4 r1 = vload4(1, (__global const float *)&rays[i]);
    __global const float *cp = (__global const float *)&curves[i];
    const float dlen = length(r1.xyz);
    const brt_budan_seg g = brt_budan_setup(r0.xyz, r1.xyz, dlen, vload4(0, cp), vload4(1, cp),
                                            vload4(2, cp), vload4(3, cp));
    __global float *o = out + 21 * i;
    for (int k = 0; k < 3; ++k)
        o[k] = g.q[k];
    for (int k = 0; k < 4; ++k) {
        o[3 + k] = g.c[k];
        o[7 + k] = g.z[k];
    }
    for (int k = 0; k < 3; ++k) {
        o[11 + k] = g.q1[k];
        o[14 + k] = g.c1[k];
    }
    o[17] = g.z1[0];
    o[18] = g.z1[1];
    o[19] = g.inv_dlen;
    o[20] = g.pad;
}

/* in: q0 q1 q2 W; out: count, then 3 intervals (7 floats). */
__kernel void t_slab(__global const float4 *in, __global float *out, const uint n)
{
    const uint i = get_global_id(0);
    if (i >= n)
        return;
    const float q[3] = {in[i].x, in[i].y, in[i].z};
    float iv[6] = {0, 0, 0, 0, 0, 0};
    const int k = brt_budan_slab(q, in[i].w, iv);
    out[7 * i] = (float)k;
    for (int j = 0; j < 6; ++j)
        out[7 * i + 1 + j] = iv[j];
}

/* in: four ray-space control points (w = radius); out: the band cull, then the box cull over
 * all depths (1 = the ray may meet the tube). */
__kernel void t_band(__global const float4 *in, __global int *out, const uint n)
{
    const uint i = get_global_id(0);
    if (i >= n)
        return;
    __global const float4 *c = in + 4 * i;
    const float r = fmax(fmax(c[0].w, c[1].w), fmax(c[2].w, c[3].w));
    out[2 * i] = brt_ray_space_band_hits(c[0], c[1], c[2], c[3], r);
    out[2 * i + 1] = brt_ray_space_box_hits(c[0], c[1], c[2], c[3], -INFINITY, INFINITY);
}

/* in: Fa F'a F''a Fb F'b F''b h (8 floats, the last unused); out: v[6] and the sign count. */
__kernel void t_vag(__global const float *in, __global float *out, const uint n)
{
    const uint i = get_global_id(0);
    if (i >= n)
        return;
    __global const float *x = in + 8 * i;
    float v[6];
    brt_budan_vag((float3)(x[0], x[1], x[2]), (float3)(x[3], x[4], x[5]), x[6], v);
    for (int j = 0; j < 6; ++j)
        out[7 * i + j] = v[j];
    out[7 * i + 6] = (float)brt_sign_changes6(v);
}

/* in: v[6] (8 floats a row); out: sign changes. */
__kernel void t_signs(__global const float *in, __global int *out, const uint n)
{
    const uint i = get_global_id(0);
    if (i >= n)
        return;
    float v[6];
    for (int j = 0; j < 6; ++j)
        v[j] = in[8 * i + j];
    out[i] = brt_sign_changes6(v);
}

/* in: lo hi flo fhi fm (8 floats a row); out: the Ridders point. */
__kernel void t_ridders(__global const float *in, __global float *out, const uint n)
{
    const uint i = get_global_id(0);
    if (i >= n)
        return;
    __global const float *x = in + 8 * i;
    out[i] = brt_ridders_step(x[0], x[1], x[2], x[3], x[4]);
}

/* The whole intersector, called as another renderer would. */
__kernel void t_pairs(__global const brt_ray *rays, __global const brt_curve *curves,
                      __global brt_pair_hit *hits, const uint count)
{
    const uint i = get_global_id(0);
    if (i >= count)
        return;
    const float4 r0 = vload4(0, (__global const float *)&rays[i]);
    const float4 r1 = vload4(1, (__global const float *)&rays[i]);
    __global const float *cp = (__global const float *)&curves[i];
    hits[i] = brt_budan_intersect(r0.xyz, r1.xyz, r0.w, r1.w, vload4(0, cp), vload4(1, cp),
                                  vload4(2, cp), vload4(3, cp), BRT_END_T0 | BRT_END_T1);
}

/* pbrt's subdivision depth for each pair, in the kernel's own frame. */
__kernel void t_linear_depth(__global const brt_ray *rays, __global const brt_curve *curves,
                             __global int *out, const uint n)
{
    const uint i = get_global_id(0);
    if (i >= n)
        return;
    const float4 r0 = vload4(0, (__global const float *)&rays[i]);
    const float4 r1 = vload4(1, (__global const float *)&rays[i]);
    __global const float *cp = (__global const float *)&curves[i];
    const float4 p0 = vload4(0, cp), p1 = vload4(1, cp), p2 = vload4(2, cp), p3 = vload4(3, cp);
    const float3 dh = r1.xyz / brt_length3(r1.xyz);
    float3 ex, ey;
    brt_chord_frame(dh, p3.xyz - p0.xyz, &ex, &ey);
    const float rmax = fmax(fmax(p0.w, p1.w), fmax(p2.w, p3.w));
    out[i] = brt_linear_depth(brt_to_ray_space(p0, r0.xyz, ex, ey, dh),
                              brt_to_ray_space(p1, r0.xyz, ex, ey, dh),
                              brt_to_ray_space(p2, r0.xyz, ex, ey, dh),
                              brt_to_ray_space(p3, r0.xyz, ex, ey, dh), BRT_LINEAR_EPS * rmax);
}
