/* frame.h - one frame of camera rays as clbench shows and scores it: shading (the distance
 * semantics' hits lit by the curve's tangent, the surface semantics' by their true normal),
 * scoring against the exact reference, error maps, and the image written. */
#ifndef BRT_BENCH_FRAME_H
#define BRT_BENCH_FRAME_H

#include <stddef.h>

#include "bezierrt.h"
#include "ref_exact.h"
#include "scene_io.h"
#include "score_surface.h"
#include "trace_ref.h"

/* A frame's distance-semantics hits against the exact closest hits. */
typedef struct frame_score {
    size_t rays, hits, ref_hits, band, false_hits, false_misses, wrong_segment, scored;
    double dist_sum, dist_max, dist_rel_max, t_max;
} frame_score;

/* Shades the hits of the distance semantics (row-major w x h) into rgb[3 w h]. */
void brt_frame_shade(const brt_scene_data *sd, const brt_camera *cam, const brt_ray *rays,
                     const brt_hit *hits, int w, int h, float *rgb);

/* ... and those of the surface semantics, with their true normals. */
void brt_frame_shade_normal(const brt_camera *cam, const brt_ray *rays, const brt_surface_hit *hits,
                            int w, int h, float *rgb);

/* One pixel under the distance semantics, added to *fs: -1 not scored, else
 * |dist(t) - dist*| / w*; *cls 0 agree, 1 false hit, 2 false miss, 3 wrong segment, 4 in the
 * band. */
double brt_frame_score_pixel(const brt_scene_data *sd, const brt_ray *ray, const brt_hit *h,
                             const brt_ref_scene_hit *r, frame_score *fs, int *cls);

/* One ray under the surface semantics, added to *sc: |s - s*| in radii where it agrees with
 * the exact closest crossing on the crossing, else -1. */
double brt_frame_score_surface_ray(const brt_scene_data *sd, const brt_ray *ray,
                                   const brt_surface_hit *h, const brt_ref_surface_scene_hit *r,
                                   unsigned caps, brt_surface_score *sc);

/* The error maps of the two semantics into rgb (and the frame's score into *fs or *sc). */
void brt_frame_error_map(const brt_scene_data *sd, const brt_ray *rays, const brt_hit *hits,
                         const brt_ref_scene_hit *ref, int w, int h, float *rgb, frame_score *fs);
void brt_frame_error_map_surface(const brt_scene_data *sd, const brt_ray *rays,
                                 const brt_surface_hit *hits, const brt_ref_surface_scene_hit *ref,
                                 unsigned caps, int w, int h, float *rgb, brt_surface_score *sc);

/* Writes rgb to path (the format from its extension): 0, or -1 after a message. */
int brt_frame_write_image(const char *path, int w, int h, const float *rgb);

#endif
