/* camera.cl - primary rays of a pinhole camera (brt_camera, filled by brt_camera_look_at), and
 * the front of the tree that a tile of them shares. */

/* The ray of pixel (x, y): from the eye through the pixel's centre; s in [0, cam.tmax]. */
BRT_INLINE brt_ray brt_camera_ray(brt_camera cam, uint x, uint y)
{
    const float fx = (float)x + 0.5f, fy = (float)y + 0.5f;
    brt_ray r;
    r.org_x = cam.org_x;
    r.org_y = cam.org_y;
    r.org_z = cam.org_z;
    r.tmin = 0.0f;
    r.dir_x = fma(fy, cam.dv_x, fma(fx, cam.du_x, cam.dir00_x));
    r.dir_y = fma(fy, cam.dv_y, fma(fx, cam.du_y, cam.dir00_y));
    r.dir_z = fma(fy, cam.dv_z, fma(fx, cam.du_z, cam.dir00_z));
    r.tmax = cam.tmax;
    return r;
}

/* The first pixel (x0, y0) of render tile `tile`: the image in tiles of BRT_RENDER_TILE x
 * BRT_RENDER_TILE pixels, row-major, tile after tile. */
BRT_INLINE void brt_tile_corner(uint tile, uint width, uint *x0, uint *y0)
{
    const uint ts = BRT_RENDER_TILE, tiles_x = (width + ts - 1) / ts;
    *x0 = tile % tiles_x * ts;
    *y0 = tile / tiles_x * ts;
}

/* Narrows [*s0, *s1] to the s where s d <= c, lane by lane (id = 1 / d); where d is 0, keeps
 * only the lanes where 0 <= c. */
BRT_INLINE void brt_frustum_half(float8 c, float d, float id, float8 *s0, float8 *s1, int8 *ok)
{
    if (d > 0.0f)
        *s1 = fmin(*s1, c * id);
    else if (d < 0.0f)
        *s0 = fmax(*s0, c * id);
    else
        *ok &= isgreaterequal(c, (float8)(0.0f));
}

/* Which of the eight boxes of world-frame node nd some ray o + s d of a tile may enter, s >= 0,
 * each d within [dlo, dhi] component by component (as bits, slot k bit k): on each axis the
 * rays' points at s fill [o + s dlo, o + s dhi], which meets the box's slab for an interval of
 * s; a box is kept when those intervals meet. il and ih are 1 / dlo and 1 / dhi. The boxes are
 * grown by 1e-5 of their and the origin's coordinates' magnitudes, far more than a ray's own
 * float32 slab test or this one can err by, so that no box a ray of the tile enters
 * (brt_box8_enter) is dropped. An empty slot's NaN bounds are never kept. */
BRT_INLINE uint brt_frustum8(float3 o, float o1, float3 dlo, float3 dhi, float3 il, float3 ih,
                             __global const brt_bvh8_node *nd)
{
    __global const float *f = (__global const float *)nd;
    const float8 lx = vload8(0, f), hx = vload8(1, f), ly = vload8(2, f), hy = vload8(3, f);
    const float8 lz = vload8(4, f), hz = vload8(5, f);
    const float8 g = 1e-5f * (o1 + fabs(lx) + fabs(hx) + fabs(ly) + fabs(hy) + fabs(lz) +
                              fabs(hz));
    float8 s0 = (float8)(0.0f), s1 = (float8)(INFINITY);
    int8 ok = isequal(lx, lx); /* -1 where not NaN */
    /* On each axis, o + s dlo <= hi + g and o + s dhi >= lo - g, the second as
     * s (-dhi) <= -(lo - g - o). */
#define BRT_FRUSTUM_AXIS(lo, hi, oa, dl, dh, il, ih)                                             \
    brt_frustum_half(hi + g - oa, dl, il, &s0, &s1, &ok);                                        \
    brt_frustum_half(-(lo - g - oa), -dh, -ih, &s0, &s1, &ok);
    BRT_FRUSTUM_AXIS(lx, hx, o.x, dlo.x, dhi.x, il.x, ih.x)
    BRT_FRUSTUM_AXIS(ly, hy, o.y, dlo.y, dhi.y, il.y, ih.y)
    BRT_FRUSTUM_AXIS(lz, hz, o.z, dlo.z, dhi.z, il.z, ih.z)
#undef BRT_FRUSTUM_AXIS
    return brt_lane_bits8(ok & islessequal(s0, s1));
}

/* At most BRT_BVH_WIDTH entries of the tree, in place of its root, that together hold every
 * leaf a camera ray of render tile `tile` can reach (brt_bvh_trace_from then tests them as its
 * first node): from the root's children that some ray of the tile may enter (brt_frustum8),
 * world-frame inner entries are replaced by their children likewise, shallowest first, while
 * the entries stay within eight (at most 16 nodes looked at). The rays share the camera's
 * origin, and their directions lie within the hull of the tile's four corner rays' (each
 * component of brt_camera_ray is monotonic in x and in y). Returns 0 where the root is
 * oriented (no world boxes to start from): trace from the root then. */
BRT_INLINE int brt_tile_front_make(__global const brt_bvh8_node *nodes, brt_camera cam,
                                   uint tile, uint width, uint height,
                                   __local brt_tile_front *fr)
{
    if (nodes[0].frame[3][3] != 0.0f)
        return 0;
    uint x0, y0;
    brt_tile_corner(tile, width, &x0, &y0);
    const uint x1 = min(x0 + BRT_RENDER_TILE, width) - 1;
    const uint y1 = min(y0 + BRT_RENDER_TILE, height) - 1;
    const brt_ray r00 = brt_camera_ray(cam, x0, y0), r10 = brt_camera_ray(cam, x1, y0);
    const brt_ray r01 = brt_camera_ray(cam, x0, y1), r11 = brt_camera_ray(cam, x1, y1);
    const float3 d00 = (float3)(r00.dir_x, r00.dir_y, r00.dir_z);
    const float3 d10 = (float3)(r10.dir_x, r10.dir_y, r10.dir_z);
    const float3 d01 = (float3)(r01.dir_x, r01.dir_y, r01.dir_z);
    const float3 d11 = (float3)(r11.dir_x, r11.dir_y, r11.dir_z);
    const float3 dlo = fmin(fmin(d00, d10), fmin(d01, d11));
    const float3 dhi = fmax(fmax(d00, d10), fmax(d01, d11));
    const float3 o = (float3)(cam.org_x, cam.org_y, cam.org_z);
    const float o1 = fabs(o.x) + fabs(o.y) + fabs(o.z);
    const float3 il = 1.0f / dlo, ih = 1.0f / dhi;
    /* The entries in order, entry i being slot es[i] of node en[i]; never more than eight, since
     * an entry is replaced by its children only where they fit. */
    uint en[BRT_BVH_WIDTH], es[BRT_BVH_WIDTH];
    int n = 0;
    uint in = brt_frustum8(o, o1, dlo, dhi, il, ih, &nodes[0]);
    for (int k = 0; k < BRT_BVH_WIDTH; ++k)
        if (in & (1u << k)) {
            en[n] = 0u;
            es[n++] = (uint)k;
        }
    for (int i = 0, looked = 0; i < n && looked < 16;) {
        __global const brt_bvh8_node *p = &nodes[en[i]];
        if (p->count[es[i]] != 0u) { /* a leaf or an oriented node: kept */
            ++i;
            continue;
        }
        const uint c = p->first[es[i]];
        ++looked;
        in = brt_frustum8(o, o1, dlo, dhi, il, ih, &nodes[c]);
        if (n - 1 + (int)popcount(in) > BRT_BVH_WIDTH) {
            ++i;
            continue;
        }
        for (int j = i; j + 1 < n; ++j) {
            en[j] = en[j + 1];
            es[j] = es[j + 1];
        }
        --n;
        for (int k = 0; k < BRT_BVH_WIDTH; ++k)
            if (in & (1u << k)) {
                en[n] = c;
                es[n++] = (uint)k;
            }
    }
    fr->n = (uint)n;
    if (n == 0) /* no ray of the tile can hit: brt_bvh_trace_from reads no box */
        return 1;
    for (int k = 0; k < BRT_BVH_WIDTH; ++k) {
        if (k >= n) {
            fr->lo_x[k] = fr->hi_x[k] = fr->lo_y[k] = fr->hi_y[k] = NAN;
            fr->lo_z[k] = fr->hi_z[k] = NAN;
            fr->first[k] = BRT_NO_HIT;
            fr->count[k] = 0u;
            continue;
        }
        __global const brt_bvh8_node *p = &nodes[en[k]];
        const uint s = es[k];
        fr->lo_x[k] = p->lo_x[s];
        fr->hi_x[k] = p->hi_x[s];
        fr->lo_y[k] = p->lo_y[s];
        fr->hi_y[k] = p->hi_y[s];
        fr->lo_z[k] = p->lo_z[s];
        fr->hi_z[k] = p->hi_z[s];
        fr->first[k] = p->first[s];
        fr->count[k] = p->count[s];
    }
    return 1;
}
