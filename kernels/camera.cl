/* camera.cl - primary rays of a pinhole camera (brt_camera, filled by brt_camera_look_at). */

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

/* The pixel of render work-item g: the image in tiles of BRT_RENDER_TILE x BRT_RENDER_TILE,
 * row-major within a tile and tile by tile; 0 for an item of a partial tile past the image. */
BRT_INLINE int brt_tile_pixel(uint g, uint width, uint height, uint *x, uint *y)
{
    const uint ts = BRT_RENDER_TILE, tiles_x = (width + ts - 1) / ts;
    const uint tile = g / (ts * ts), j = g % (ts * ts);
    *x = (tile % tiles_x) * ts + j % ts;
    *y = (tile / tiles_x) * ts + j / ts;
    return *x < width && *y < height;
}
