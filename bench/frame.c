/* frame.c - see frame.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame.h"
#include "image.h"
#include "score.h"

static void normalize3(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (n > 0)
        for (int k = 0; k < 3; ++k)
            v[k] /= n;
}

/* The unit tangent of segment c at t. */
static void tangent(const brt_curve *c, double t, double T[3])
{
    const double s = 1 - t;
    for (int k = 0; k < 3; ++k)
        T[k] = 3 * s * s * (c->cp[1][k] - c->cp[0][k]) + 6 * s * t * (c->cp[2][k] - c->cp[1][k]) +
               3 * t * t * (c->cp[3][k] - c->cp[2][k]);
    if (T[0] == 0 && T[1] == 0 && T[2] == 0)
        for (int k = 0; k < 3; ++k)
            T[k] = c->cp[3][k] - c->cp[0][k];
    normalize3(T);
}

/* The light of both shadings: above-left of the camera, tilted towards it so that the front is
 * lit. */
static void scene_light(const brt_camera *cam, const brt_ray *rays, int w, int h, double L[3])
{
    L[0] = -cam->du_x - 2 * cam->dv_x;
    L[1] = -cam->du_y - 2 * cam->dv_y;
    L[2] = -cam->du_z - 2 * cam->dv_z;
    normalize3(L);
    const brt_ray *mid = &rays[(size_t)(h / 2) * w + w / 2];
    double f[3] = {mid->dir_x, mid->dir_y, mid->dir_z};
    normalize3(f);
    for (int k = 0; k < 3; ++k)
        L[k] = L[k] - 0.8 * f[k];
    normalize3(L);
}

/* The background of row y: a dark gradient. */
static void background(float *px, int y, int h)
{
    const float g = 0.08f + 0.06f * (float)y / (float)h;
    px[0] = g, px[1] = g, px[2] = g * 1.2f;
}

/* Kajiya-Kay: diffuse sin(T, L), specular (cos(T,L) cos(T,V) + sin(T,L) sin(T,V))^p, with the
 * light above-left of the camera; the background a dark gradient. */
void brt_frame_shade(const brt_scene_data *sd, const brt_camera *cam, const brt_ray *rays,
                     const brt_hit *hits, int w, int h, float *rgb)
{
    double L[3];
    scene_light(cam, rays, w, h, L);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = (size_t)y * w + x;
            float *px = rgb + 3 * i;
            if (hits[i].segment == BRT_NO_HIT) {
                background(px, y, h);
                continue;
            }
            double T[3], V[3] = {-rays[i].dir_x, -rays[i].dir_y, -rays[i].dir_z};
            tangent(&sd->curves[hits[i].segment], hits[i].t, T);
            normalize3(V);
            const double tl = T[0] * L[0] + T[1] * L[1] + T[2] * L[2];
            const double tv = T[0] * V[0] + T[1] * V[1] + T[2] * V[2];
            const double sl = sqrt(fmax(0, 1 - tl * tl)), sv = sqrt(fmax(0, 1 - tv * tv));
            const double spec = pow(fmax(0, tl * tv + sl * sv), 40);
            const double d = 0.15 + 0.85 * sl;
            const float base[3] = {0.55f, 0.33f, 0.17f};
            for (int k = 0; k < 3; ++k)
                px[k] = (float)fmin(1, base[k] * d + 0.35 * spec);
        }
}

/* A colour for v in [0,1]: blue, cyan, green, yellow, red. */
static void colour_map(double v, float *px)
{
    static const float stops[5][3] = {{0.1f, 0.1f, 0.9f},
                                      {0.0f, 0.8f, 0.9f},
                                      {0.1f, 0.8f, 0.1f},
                                      {0.95f, 0.9f, 0.1f},
                                      {0.9f, 0.1f, 0.1f}};
    v = fmin(1, fmax(0, v)) * 4;
    int i = (int)v;
    if (i > 3)
        i = 3;
    const double f = v - i;
    for (int k = 0; k < 3; ++k)
        px[k] = (float)(stops[i][k] * (1 - f) + stops[i + 1][k] * f);
}

/* Per pixel: -1 not scored, else |dist(t) - dist*| / w*; *cls 0 agree, 1 false hit, 2 false
 * miss, 3 wrong segment, 4 in the band. */
double brt_frame_score_pixel(const brt_scene_data *sd, const brt_ray *ray, const brt_hit *h,
                             const brt_ref_scene_hit *r, frame_score *fs, int *cls)
{
    *cls = 0;
    const int hit = h->segment != BRT_NO_HIT;
    fs->rays++;
    fs->hits += hit;
    fs->ref_hits += r->hit;
    if (r->ambiguous) {
        fs->band++;
        if (hit != r->hit || (hit && h->segment != r->segment)) {
            *cls = 4;
            return -1;
        }
    }
    if (hit != r->hit) {
        fs->false_hits += hit;
        fs->false_misses += r->hit;
        *cls = hit ? 1 : 2;
        return -1;
    }
    if (!hit)
        return -1;
    brt_ref_min m = r->min;
    if (h->segment != r->segment) {
        /* Another segment: fine only if it holds an accepted minimum tying in s with the best. */
        brt_ref_result rr;
        const unsigned ends = sd->ends[h->segment];
        brt_ref_intersect(ray, &sd->curves[h->segment], ends, &rr);
        if (!rr.hit ||
            fabs(rr.min.s - r->min.s) * rr.dlen > BRT_BAND_ABS * rr.L + 1e-6 * rr.min.width) {
            fs->wrong_segment++;
            *cls = 3;
            return -1;
        }
        m = rr.min;
    }
    const double d = brt_ref_distance(ray, &sd->curves[h->segment], h->t);
    const double e = fabs(d - m.dist), rel = m.width > 0 ? e / m.width : e;
    fs->scored++;
    fs->dist_sum += e;
    fs->dist_max = fmax(fs->dist_max, e);
    fs->dist_rel_max = fmax(fs->dist_rel_max, rel);
    fs->t_max = fmax(fs->t_max, fabs(h->t - m.t));
    return rel;
}

/* One ray under the surface semantics against the exact closest crossing; returns |s - s*| in
 * radii where the two agree on the crossing, else -1. The band and the radius are those of the
 * reference's segment (or the method's, where the reference misses). A hit on another segment
 * than the reference's, whose own exact crossing is the same crossing (the next segment at a
 * joint, or strands that touch or cross there: a tie in s), is scored against that segment's
 * crossing: its normal and t are the ones the method had to find. */
double brt_frame_score_surface_ray(const brt_scene_data *sd, const brt_ray *ray,
                                   const brt_surface_hit *h, const brt_ref_surface_scene_hit *r,
                                   unsigned caps, brt_surface_score *sc)
{
    uint32_t seg = r->hit ? r->segment : h->segment;
    if (seg == BRT_NO_HIT) {
        ++sc->pairs;
        return -1;
    }
    const brt_ref_surface_hit *ref = &r->h;
    brt_ref_surface_hit own;
    if (r->hit && h->segment != BRT_NO_HIT && h->segment != r->segment &&
        brt_ref_surface(ray, &sd->curves[h->segment], caps, sd->ends[h->segment], &own) == 0 &&
        own.hit && brt_surface_same_crossing(ray, &sd->curves[seg], &r->h, &own)) {
        seg = h->segment;
        ref = &own;
    }
    /* Otherwise |t - t*| is measured on the same segment only (at a joint, t = 1 of one is
     * t = 0 of the next, and a crossing just past the joint belongs to the next). */
    brt_surface_hit same = *h;
    if (ref == &r->h && r->hit && h->segment != BRT_NO_HIT && h->segment != r->segment)
        same.t = (float)r->h.t;
    const size_t scored = sc->scored;
    const double before = sc->s_err_sum;
    brt_surface_score_add(sc, ray, &sd->curves[seg], caps, sd->ends[seg], ref, &same, 0);
    return sc->scored > scored ? sc->s_err_sum - before : -1;
}

/* One pixel of an error map: a class colour (cls 1 false hit: magenta, 2 false miss: white,
 * 3 another segment or crossing: orange, 4 in the float32 band: grey), black where nothing is
 * scored (e < 0), else log10 of the error e in radii, 1e-9 .. 1e-1 across the colour map. */
static void error_pixel(int cls, double e, float *px)
{
    static const float cls_colour[5][3] = {
        {0, 0, 0}, {1, 0, 1}, {1, 1, 1}, {1, 0.5f, 0}, {0.4f, 0.4f, 0.4f}};
    if (cls)
        memcpy(px, cls_colour[cls], sizeof cls_colour[0]);
    else if (e < 0)
        px[0] = px[1] = px[2] = 0;
    else
        colour_map(e > 0 ? (log10(e) + 9) / 8 : 0, px);
}

/* A colour bar along the bottom rows of an error map: its scale, left 1e-9 to right 1e-1. */
static void colour_bar(int w, int h, float *rgb)
{
    for (int y = h - (h > 40 ? 6 : 0); y < h; ++y)
        for (int x = 0; x < w; ++x)
            colour_map((double)x / (w - 1), rgb + 3 * ((size_t)y * w + x));
}

void brt_frame_error_map(const brt_scene_data *sd, const brt_ray *rays, const brt_hit *hits,
                         const brt_ref_scene_hit *ref, int w, int h, float *rgb, frame_score *fs)
{
    memset(fs, 0, sizeof *fs);
    for (size_t i = 0; i < (size_t)w * h; ++i) {
        int cls;
        const double rel = brt_frame_score_pixel(sd, &rays[i], &hits[i], &ref[i], fs, &cls);
        error_pixel(cls, rel, rgb + 3 * i);
    }
    colour_bar(w, h, rgb);
}

int brt_frame_write_image(const char *path, int w, int h, const float *rgb)
{
    char err[600];
    if (brt_image_write_rgb(path, w, h, rgb, err, sizeof err) != 0) {
        fprintf(stderr, "clbench: %s\n", err);
        return -1;
    }
    return 0;
}

/* Shading with the true normal (surface semantics): Lambert and Blinn-Phong under the light
 * of brt_frame_shade(). */
void brt_frame_shade_normal(const brt_camera *cam, const brt_ray *rays, const brt_surface_hit *hits,
                            int w, int h, float *rgb)
{
    double L[3];
    scene_light(cam, rays, w, h, L);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = (size_t)y * w + x;
            float *px = rgb + 3 * i;
            if (hits[i].segment == BRT_NO_HIT) {
                background(px, y, h);
                continue;
            }
            double N[3] = {hits[i].nx, hits[i].ny, hits[i].nz},
                   V[3] = {-rays[i].dir_x, -rays[i].dir_y, -rays[i].dir_z}, H[3];
            normalize3(V);
            /* Seen from inside (a ray that began in a tube): light the inner wall. */
            if (N[0] * V[0] + N[1] * V[1] + N[2] * V[2] < 0)
                for (int k = 0; k < 3; ++k)
                    N[k] = -N[k];
            for (int k = 0; k < 3; ++k)
                H[k] = L[k] + V[k];
            normalize3(H);
            const double nl = fmax(0, N[0] * L[0] + N[1] * L[1] + N[2] * L[2]);
            const double spec = pow(fmax(0, N[0] * H[0] + N[1] * H[1] + N[2] * H[2]), 60);
            const float base[3] = {0.55f, 0.33f, 0.17f};
            for (int k = 0; k < 3; ++k)
                px[k] = (float)fmin(1, base[k] * (0.12 + 0.88 * nl) + 0.4 * spec);
        }
}

/* The surface error map: log10 |s - s*| in radii where both hit the same crossing; magenta
 * false hit, white false miss, orange another crossing, grey inside the band. */
void brt_frame_error_map_surface(const brt_scene_data *sd, const brt_ray *rays,
                                 const brt_surface_hit *hits, const brt_ref_surface_scene_hit *ref,
                                 unsigned caps, int w, int h, float *rgb, brt_surface_score *sc)
{
    memset(sc, 0, sizeof *sc);
    for (size_t i = 0; i < (size_t)w * h; ++i) {
        const brt_surface_score b = *sc;
        const double e = brt_frame_score_surface_ray(sd, &rays[i], &hits[i], &ref[i], caps, sc);
        const int cls = sc->false_hits > b.false_hits       ? 1
                        : sc->false_misses > b.false_misses ? 2
                        : sc->far > b.far                   ? 3
                        : sc->band > b.band                 ? 4
                                                            : 0;
        error_pixel(cls, e, rgb + 3 * i);
    }
    colour_bar(w, h, rgb);
}
