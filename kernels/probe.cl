/* probe.cl - the device's view of the shared structs, compared with the host's in
 * tests/test_kernels.c (OpenCL C 1.2 has no _Static_assert). */
#define BRT_OFFSET(var, field) ((uint)((__private char *)&(var).field - (__private char *)&(var)))

__kernel void brt_layout_probe(__global uint *out)
{
    brt_curve c;
    brt_ray r;
    brt_pair_hit h;
    brt_bvh_node n;
    brt_hit sh;
    brt_camera cam;
    brt_surface_hit su;
    brt_bvh8_node w;
    if (get_global_id(0) != 0)
        return;
    out[0] = (uint)sizeof(brt_curve);
    out[1] = (uint)__alignof__(brt_curve);
    out[2] = BRT_OFFSET(c, cp[3][3]);
    out[3] = (uint)sizeof(brt_ray);
    out[4] = (uint)__alignof__(brt_ray);
    out[5] = BRT_OFFSET(r, tmin);
    out[6] = BRT_OFFSET(r, dir_x);
    out[7] = BRT_OFFSET(r, tmax);
    out[8] = (uint)sizeof(brt_pair_hit);
    out[9] = (uint)__alignof__(brt_pair_hit);
    out[10] = BRT_OFFSET(h, dist);
    out[11] = BRT_OFFSET(h, hit);
    out[12] = (uint)sizeof(brt_bvh_node);
    out[13] = BRT_OFFSET(n, first);
    out[14] = BRT_OFFSET(n, count);
    out[15] = (uint)sizeof(brt_hit);
    out[16] = BRT_OFFSET(sh, segment);
    out[17] = (uint)sizeof(brt_camera);
    out[18] = BRT_OFFSET(cam, du_x);
    out[19] = BRT_OFFSET(cam, dv_z);
    out[20] = (uint)sizeof(brt_surface_hit);
    out[21] = (uint)__alignof__(brt_surface_hit);
    out[22] = BRT_OFFSET(su, flags);
    out[23] = BRT_OFFSET(su, nz);
    out[24] = (uint)sizeof(brt_bvh8_node);
    out[25] = BRT_OFFSET(w, hi_z);
    out[26] = BRT_OFFSET(w, first);
    out[27] = BRT_OFFSET(w, count);
    out[28] = BRT_OFFSET(w, frame[3][3]);
}
