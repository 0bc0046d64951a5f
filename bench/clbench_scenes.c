/* clbench_scenes.c - `clbench scenes` (the paper's table over scene files) and `clbench render`
 * (an image, and a map of the distance error against the exact reference). */
#include <dirent.h>
#include <sys/resource.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "chart.h"
#include "clbench.h"
#include "image.h"
#include "parallel.h"
#include "peer_embree.h"
#include "ref_exact.h"
#include "scene_io.h"
#include "score.h"
#include "score_surface.h"
#include "trace_ref.h"

#define MAX_SCENES 64
#define MAX_METHODS 8
/* The Embree peer's methods, beside brt_method's values. */
#define METHOD_EMBREE_ROUND 100
#define METHOD_EMBREE_FLAT 101

static const char *method_label(int m)
{
    return m == METHOD_EMBREE_ROUND  ? "embree-round"
           : m == METHOD_EMBREE_FLAT ? "embree-flat"
                                     : brt_method_name((brt_method)m);
}

static int method_parse(const char *name, int *out)
{
    brt_method m;
    if (strcmp(name, "embree-round") == 0)
        *out = METHOD_EMBREE_ROUND;
    else if (strcmp(name, "embree-flat") == 0)
        *out = METHOD_EMBREE_FLAT;
    else if (brt_method_from_name(name, &m) == BRT_OK)
        *out = (int)m;
    else
        return -1;
    return 0;
}

static const char *const canonical[] = {"single_hair", "lock", "curls", "straight", "curly", "fur"};

static int host_threads(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

/* ---- shading ---- */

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
static void shade(const brt_scene_data *sd, const brt_camera *cam, const brt_ray *rays,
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
    static const float stops[5][3] = {{0.1f, 0.1f, 0.9f}, {0.0f, 0.8f, 0.9f}, {0.1f, 0.8f, 0.1f},
                                      {0.95f, 0.9f, 0.1f}, {0.9f, 0.1f, 0.1f}};
    v = fmin(1, fmax(0, v)) * 4;
    int i = (int)v;
    if (i > 3)
        i = 3;
    const double f = v - i;
    for (int k = 0; k < 3; ++k)
        px[k] = (float)(stops[i][k] * (1 - f) + stops[i + 1][k] * f);
}

/* ---- scoring a frame against the reference ---- */

typedef struct frame_score {
    size_t rays, hits, ref_hits, band, false_hits, false_misses, wrong_segment, scored;
    double dist_sum, dist_max, dist_rel_max, t_max;
} frame_score;

/* Per pixel: -1 not scored, else |dist(t) - dist*| / w*; *cls 0 agree, 1 false hit, 2 false
 * miss, 3 wrong segment, 4 in the band. */
static double score_pixel(const brt_scene_data *sd, const brt_ray *ray, const brt_hit *h,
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
static double score_surface_ray(const brt_scene_data *sd, const brt_ray *ray,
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

static void error_map(const brt_scene_data *sd, const brt_ray *rays, const brt_hit *hits,
                      const brt_ref_scene_hit *ref, int w, int h, float *rgb, frame_score *fs)
{
    memset(fs, 0, sizeof *fs);
    for (size_t i = 0; i < (size_t)w * h; ++i) {
        int cls;
        const double rel = score_pixel(sd, &rays[i], &hits[i], &ref[i], fs, &cls);
        error_pixel(cls, rel, rgb + 3 * i);
    }
    colour_bar(w, h, rgb);
}

/* ---- one scene ---- */

typedef struct scene_run {
    double read_ms;
    brt_scene_data sd;
    brt_scene *scene;
    brt_camera cam;
    brt_ray *rays;
    brt_ref_scene_hit *ref;
    brt_ref_surface_scene_hit *sref; /* under the surface semantics, with caps */
    brt_bvh_info bvh;
    size_t nrays;
} scene_run;

static void scene_run_free(scene_run *r)
{
    brt_scene_release(r->scene);
    brt_scene_data_free(&r->sd);
    free(r->rays);
    free(r->ref);
    free(r->sref);
    memset(r, 0, sizeof *r);
}

/* Reads, builds, makes the camera rays on the device; with want_ref, the exact closest hits
 * (bit 1: distance semantics, bit 2: surface semantics with `caps`). */
#define WANT_DISTANCE 1
#define WANT_SURFACE 2
static int scene_prepare(brt_context *ctx, const char *path, int w, int h, int want_ref,
                         unsigned caps, scene_run *r, int verbose)
{
    char err[512];
    memset(r, 0, sizeof *r);
    if (verbose)
        fprintf(stderr, "clbench: %s: reading\n", path);
    const double t0 = brt_bench_now_ns();
    const int read_rc = brt_scene_read(path, &r->sd, err, sizeof err);
    r->read_ms = (brt_bench_now_ns() - t0) * 1e-6;
    if (read_rc != 0) {
        fprintf(stderr, "clbench: %s\n", err);
        return -1;
    }
    if (r->sd.nseg > UINT32_MAX) {
        fprintf(stderr, "clbench: %s: %zu segments, at most %u\n", path, r->sd.nseg, UINT32_MAX);
        return -1;
    }
    if (verbose)
        fprintf(stderr, "clbench: %s: %zu segments, building the BVH\n", r->sd.name, r->sd.nseg);
    brt_status st =
        brt_scene_create(ctx, r->sd.curves, r->sd.ends, (uint32_t)r->sd.nseg, &r->scene);
    if (st == BRT_OK)
        st = brt_scene_get_bvh(r->scene, NULL, NULL, &r->bvh);
    if (st != BRT_OK) {
        fprintf(stderr, "clbench: %s: %s: %s\n", path, brt_status_string(st), brt_last_error(ctx));
        return -1;
    }
    /* brt_camera_look_at has no context: its message is the thread's. */
    st = brt_camera_look_at(&r->cam, r->sd.eye, r->sd.look, r->sd.up, r->sd.fov_y, (uint32_t)w,
                            (uint32_t)h);
    if (st != BRT_OK) {
        fprintf(stderr, "clbench: %s: camera: %s: %s\n", path, brt_status_string(st),
                brt_last_error(NULL));
        return -1;
    }
    r->nrays = (size_t)w * h;
    r->rays = malloc(r->nrays * sizeof *r->rays);
    if (!r->rays || brt_camera_rays(ctx, &r->cam, (uint32_t)w, (uint32_t)h, r->rays) != BRT_OK) {
        fprintf(stderr, "clbench: %s: camera rays: %s\n", path, brt_last_error(ctx));
        return -1;
    }
    const brt_bvh_node *nodes;
    const uint32_t *order;
    brt_scene_get_bvh(r->scene, &nodes, &order, NULL);
    brt_scene_view v = {nodes, order, r->sd.curves, r->sd.ends};
    if (want_ref & WANT_DISTANCE) {
        if (verbose)
            fprintf(stderr, "clbench: %s: exact reference for %zu rays\n", r->sd.name, r->nrays);
        r->ref = malloc(r->nrays * sizeof *r->ref);
        if (!r->ref)
            return -1;
        brt_ref_trace_many(&v, r->rays, r->nrays, r->ref, host_threads());
    }
    if (want_ref & WANT_SURFACE) {
        if (verbose)
            fprintf(stderr, "clbench: %s: exact surface reference for %zu rays (caps %s)\n",
                    r->sd.name, r->nrays, brt_bench_caps_name(caps));
        r->sref = malloc(r->nrays * sizeof *r->sref);
        if (!r->sref)
            return -1;
        brt_ref_trace_surface_many(&v, r->rays, r->nrays, caps, r->sref, host_threads());
    }
    return 0;
}

static int write_image(const char *path, int w, int h, const float *rgb)
{
    char err[600];
    if (brt_image_write_rgb(path, w, h, rgb, err, sizeof err) != 0) {
        fprintf(stderr, "clbench: %s\n", err);
        return -1;
    }
    return 0;
}

/* ---- clbench render ---- */

/* Shading with the true normal (surface semantics): Lambert and Blinn-Phong under the light
 * of shade(). */
static void shade_normal(const brt_camera *cam, const brt_ray *rays, const brt_surface_hit *hits,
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
static void error_map_surface(const brt_scene_data *sd, const brt_ray *rays,
                              const brt_surface_hit *hits, const brt_ref_surface_scene_hit *ref,
                              unsigned caps, int w, int h, float *rgb, brt_surface_score *sc)
{
    memset(sc, 0, sizeof *sc);
    for (size_t i = 0; i < (size_t)w * h; ++i) {
        const brt_surface_score b = *sc;
        const double e = score_surface_ray(sd, &rays[i], &hits[i], &ref[i], caps, sc);
        const int cls = sc->false_hits > b.false_hits     ? 1
                        : sc->false_misses > b.false_misses ? 2
                        : sc->far > b.far                   ? 3
                        : sc->band > b.band                 ? 4
                                                            : 0;
        error_pixel(cls, e, rgb + 3 * i);
    }
    colour_bar(w, h, rgb);
}

int brt_bench_cmd_render(int argc, char **argv)
{
    const char *scene = NULL, *method_name = NULL, *out = NULL, *emap = NULL;
    unsigned long w = 512, h = 512;
    unsigned caps = BRT_CAPS_SPHERE;
    int semantics = -1;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (a[0] != '-' && !scene) {
            scene = a;
            continue;
        }
        if (!v) {
            fprintf(stderr, "clbench render: %s needs a value\n", a);
            return 2;
        }
        ++i;
        if (strcmp(a, "--method") == 0)
            method_name = v;
        else if (strcmp(a, "--out") == 0)
            out = v;
        else if (strcmp(a, "--error-map") == 0)
            emap = v;
        else if (strcmp(a, "--caps") == 0) {
            if (brt_bench_parse_caps(v, &caps))
                return 2;
        } else if (strcmp(a, "--semantics") == 0) {
            if (strcmp(v, "distance") == 0)
                semantics = BRT_SEMANTICS_DISTANCE;
            else if (strcmp(v, "surface") == 0)
                semantics = BRT_SEMANTICS_SURFACE;
            else {
                fprintf(stderr, "clbench render: --semantics: '%s' is not distance or surface\n",
                        v);
                return 2;
            }
        } else if (strcmp(a, "--width") == 0) {
            if (brt_bench_parse_uint(a, v, 1, 16384, &w))
                return 2;
        } else if (strcmp(a, "--height") == 0) {
            if (brt_bench_parse_uint(a, v, 1, 16384, &h))
                return 2;
        } else {
            fprintf(stderr, "clbench render: unknown option '%s'\n", a);
            return 2;
        }
    }
    if (!scene || !method_name || !out) {
        fprintf(stderr, "clbench render: needs SCENE, --method and --out\n");
        return 2;
    }
    brt_method method;
    if (brt_method_from_name(method_name, &method) != BRT_OK) {
        fprintf(stderr, "clbench render: unknown method '%s'\n", method_name);
        return 2;
    }
    const int msem = brt_method_semantics(method);
    if (semantics >= 0 && semantics != msem) {
        fprintf(stderr, "clbench render: method '%s' computes the %s semantics, not the %s one\n",
                method_name, msem == BRT_SEMANTICS_SURFACE ? "surface" : "distance",
                semantics == BRT_SEMANTICS_SURFACE ? "surface" : "distance");
        return 2;
    }
    const int surface = msem == BRT_SEMANTICS_SURFACE;
    brt_context *ctx = NULL;
    if (brt_context_create(NULL, &ctx) != BRT_OK) {
        fprintf(stderr, "clbench: %s\n", brt_last_error(NULL));
        return 1;
    }
    scene_run r;
    int rc = scene_prepare(ctx, scene, (int)w, (int)h,
                           emap ? (surface ? WANT_SURFACE : WANT_DISTANCE) : 0, caps, &r, 0);
    brt_hit *hits = rc ? NULL : malloc(r.nrays * sizeof *hits);
    brt_surface_hit *shits = rc ? NULL : malloc(r.nrays * sizeof *shits);
    float *rgb = rc ? NULL : malloc(r.nrays * 3 * sizeof *rgb);
    double ns = 0;
    if (!rc && (!hits || !shits || !rgb))
        rc = -1;
    if (!rc) {
        brt_status st = surface ? brt_scene_render_surface(r.scene, method, caps, &r.cam,
                                                           (uint32_t)w, (uint32_t)h, shits, &ns)
                                : brt_scene_render(r.scene, method, &r.cam, (uint32_t)w,
                                                   (uint32_t)h, hits, &ns);
        if (st != BRT_OK) {
            fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(ctx));
            rc = -1;
        }
    }
    if (!rc) {
        if (surface)
            shade_normal(&r.cam, r.rays, shits, (int)w, (int)h, rgb);
        else
            shade(&r.sd, &r.cam, r.rays, hits, (int)w, (int)h, rgb);
        rc = write_image(out, (int)w, (int)h, rgb);
        if (!rc)
            printf("%s: %s, %lux%lu, %.2f Mrays/s -> %s\n", r.sd.name, method_name, w, h,
                   (double)r.nrays / ns * 1e3, out);
    }
    if (!rc && emap && surface) {
        brt_surface_score sc;
        error_map_surface(&r.sd, r.rays, shits, r.sref, caps, (int)w, (int)h, rgb, &sc);
        rc = write_image(emap, (int)w, (int)h, rgb);
        if (!rc)
            printf("error map -> %s: colour = log10(|s - s*| / radius) from 1e-9 (blue) to 1e-1 "
                   "(red), bar at the bottom; magenta false hit, white false miss, orange another "
                   "crossing, grey inside the float32 band; %zu false hits, %zu false misses, %zu "
                   "other crossings, max %.3g of the radius\n",
                   emap, sc.false_hits, sc.false_misses, sc.far, sc.s_err_max);
    } else if (!rc && emap) {
        frame_score fs;
        error_map(&r.sd, r.rays, hits, r.ref, (int)w, (int)h, rgb, &fs);
        rc = write_image(emap, (int)w, (int)h, rgb);
        if (!rc)
            printf("error map -> %s: colour = log10(|dist - dist*| / radius) from 1e-9 (blue) to "
                   "1e-1 (red), bar at the bottom; magenta false hit, white false miss, orange "
                   "another segment, grey inside the float32 band; %zu false hits, %zu false "
                   "misses, max %.3g of the radius\n",
                   emap, fs.false_hits, fs.false_misses, fs.dist_rel_max);
    }
    free(hits);
    free(shits);
    free(rgb);
    scene_run_free(&r);
    brt_context_release(ctx);
    return rc ? 1 : 0;
}

/* ---- clbench scenes ---- */

/* Peak resident memory of this process so far, in MiB (the CPU device's buffers included). */
static double peak_rss_mb(void)
{
    struct rusage ru;
    return getrusage(RUSAGE_SELF, &ru) == 0 ? (double)ru.ru_maxrss / 1024.0 : NAN;
}

/* Frames per method and scene: a warm-up, then at least --repeat, and more while the timed ones
 * add up to less than FRAME_BUDGET_NS (the median of a few short frames moves by up to 1.7x on
 * a shared machine), FRAMES_MAX at most. */
#define FRAMES_MAX 64
#define FRAME_BUDGET_NS 3e8

/* Whether frame k (0: the warm-up) is to be run, given the times of frames 0..k-1. */
static int more_frames(unsigned long k, unsigned long repeat, const double *times)
{
    if (k <= repeat)
        return 1;
    if (k > FRAMES_MAX)
        return 0;
    double sum = 0;
    for (unsigned long i = 1; i < k; ++i)
        sum += times[i];
    return sum < FRAME_BUDGET_NS;
}

/* The method the others' frame times are paired with, round by round: phantom when it runs
 * (the surface semantics' intersector, the one that embree-round is measured against), else
 * the first. */
static int paired_ref_index(const int *methods, int nm)
{
    for (int i = 0; i < nm; ++i)
        if (methods[i] == BRT_METHOD_PHANTOM)
            return i;
    return 0;
}

/* The median of the n values v[0..n) (sorted in place). */
static double median_of(double *v, size_t n)
{
    qsort(v, n, sizeof *v, brt_bench_cmp_double);
    return v[n / 2];
}

/* One frame of method m over the scene's camera rays, its time in *ns: Embree's (e, on
 * `threads` host threads) or ours; surface-semantics hits into shits, the others into hits. */
static int run_frame(brt_context *ctx, const scene_run *r, int m, brt_embree *e, int threads,
                     uint32_t caps, uint32_t w, uint32_t h, int surface, brt_hit *hits,
                     brt_surface_hit *shits, double *ns)
{
    if (e)
        return brt_embree_trace(e, r->rays, r->nrays, threads, surface ? NULL : hits,
                                surface ? shits : NULL, ns) != 0;
    const brt_status st =
        surface ? brt_scene_render_surface(r->scene, (brt_method)m, caps, &r->cam, w, h, shits, ns)
                : brt_scene_render(r->scene, (brt_method)m, &r->cam, w, h, hits, ns);
    if (st != BRT_OK)
        fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(ctx));
    return st != BRT_OK;
}

typedef struct row {
    char scene[128];
    double bvh_bytes_per_segment, bvh_refs_per_segment, bvh_build_ms, peak_rss_mb;
    unsigned bvh_device_nodes, bvh_oriented_nodes, bvh_stack_need; /* the device's tree */
    double read_ms;
    const char *method;
    int surface; /* embree-round: the swept-surface definition, scored by agreement and |ds| */
    size_t segments, rays, tests;
    double ns_per_test, ns_per_ray, mrays_per_s, build_ms;
    unsigned long frames; /* timed frames behind ns_per_ray (their median) */
    double frame_ms_min, frame_ms_median, frame_ms_max; /* over those frames */
    /* The median over the timed rounds of this method's frame time over paired_ref's in the
     * same round: a ratio that a drift of load during the run moves less than the ratio of
     * the two medians. */
    const char *paired_ref;
    double paired_ratio;
    frame_score fs;
    int semantics;               /* BRT_SEMANTICS_SURFACE: scored against the surface reference */
    brt_surface_score ss;        /* those rows' score */
    size_t disagree;             /* surface: hit/miss disagreements with the reference */
    size_t other_segment;        /* surface: both hit, on different segments */
    double ds_sum, ds_max;       /* surface: |s - s*| |d| / w* over both-hit rays */
    size_t ds_n;
} row;

/* The swept-surface definition against the distance reference: hit/miss agreement, and on rays
 * where both hit the same segment, how far along the ray the surface hit lies from the closest
 * approach, in radii (the entry point precedes the closest approach by up to a radius). */
static void score_surface(const brt_ray *rays, const brt_hit *hits, const brt_ref_scene_hit *ref,
                          size_t n, row *rw)
{
    for (size_t i = 0; i < n; ++i) {
        const int hit = hits[i].segment != BRT_NO_HIT;
        rw->fs.rays++;
        rw->fs.hits += hit;
        rw->fs.ref_hits += ref[i].hit;
        if (hit != ref[i].hit) {
            rw->disagree++;
            continue;
        }
        if (!hit)
            continue;
        if (hits[i].segment != ref[i].segment) {
            rw->other_segment++;
            continue;
        }
        const double dlen = sqrt((double)rays[i].dir_x * rays[i].dir_x +
                                 (double)rays[i].dir_y * rays[i].dir_y +
                                 (double)rays[i].dir_z * rays[i].dir_z);
        const double ds = fabs(hits[i].s - ref[i].min.s) * dlen / ref[i].min.width;
        rw->ds_sum += ds;
        rw->ds_max = fmax(rw->ds_max, ds);
        rw->ds_n++;
    }
}

static void json_number(FILE *f, const char *key, double v)
{
    if (isfinite(v))
        fprintf(f, ", \"%s\": %.6g", key, v);
    else
        fprintf(f, ", \"%s\": null", key);
}

/* dir + "/" + name (+ ext) into out[4096]; -1 when it does not fit. */
static int join_path(char *out, const char *dir, const char *name, const char *ext)
{
    const size_t a = strlen(dir), b = strlen(name), c = strlen(ext);
    if (a + b + c + 2 > 4096)
        return -1;
    memcpy(out, dir, a);
    out[a] = '/';
    memcpy(out + a + 1, name, b);
    memcpy(out + a + 1 + b, ext, c + 1);
    return 0;
}

static int list_scenes(const char *dir, char (*paths)[4096], int cap)
{
    int n = 0;
    for (size_t i = 0; i < sizeof canonical / sizeof canonical[0] && n < cap; ++i)
        if (join_path(paths[n], dir, canonical[i], ".brs") == 0 && access(paths[n], R_OK) == 0)
            ++n;
    DIR *d = opendir(dir);
    if (!d)
        return -1;
    struct dirent *e;
    char extra[MAX_SCENES][256];
    int ne = 0;
    while ((e = readdir(d)) && ne < MAX_SCENES) {
        const char *dot = strrchr(e->d_name, '.');
        if (!dot || (strcmp(dot, ".brs") != 0 && strcmp(dot, ".hair") != 0))
            continue;
        int known = 0;
        for (size_t i = 0; i < sizeof canonical / sizeof canonical[0]; ++i)
            known |= strncmp(e->d_name, canonical[i], strlen(canonical[i])) == 0 &&
                     strcmp(dot, ".brs") == 0 && strlen(e->d_name) == strlen(canonical[i]) + 4;
        if (!known)
            snprintf(extra[ne++], sizeof extra[0], "%s", e->d_name);
    }
    closedir(d);
    qsort(extra, (size_t)ne, sizeof extra[0], (int (*)(const void *, const void *))strcmp);
    for (int i = 0; i < ne && n < cap; ++i)
        if (join_path(paths[n], dir, extra[i], "") == 0)
            ++n;
    return n;
}

/* The candidate pairs of a strided subset of the rays, at least `want` pairs (or all there are),
 * for timing the intersection kernel on what traversal yields. Returns the total candidate
 * count of the whole frame in *tests. */
static size_t gather_pairs(const scene_run *r, size_t want, brt_ray **prays, brt_curve **pcurves,
                           size_t *tests)
{
    const brt_bvh_node *nodes;
    const uint32_t *order;
    brt_scene_get_bvh(r->scene, &nodes, &order, NULL);
    brt_scene_view v = {nodes, order, r->sd.curves, r->sd.ends};
    size_t cap = 1 << 16, n = 0, total = 0;
    uint32_t *buf = malloc(cap * sizeof *buf);
    brt_ray *rays = NULL;
    brt_curve *curves = NULL;
    size_t pcap = 0;
    /* A stride through the image so that the subset covers it evenly. */
    const size_t stride = 7919;
    for (size_t k = 0; k < r->nrays && buf; ++k) {
        const size_t i = (k * stride) % r->nrays;
        size_t c = brt_ref_candidates(&v, &r->rays[i], buf, cap);
        if (c > cap) {
            uint32_t *g = realloc(buf, c * sizeof *buf);
            if (!g)
                break;
            buf = g;
            cap = c;
            c = brt_ref_candidates(&v, &r->rays[i], buf, cap);
        }
        total += c;
        if (n >= want)
            continue;
        if (n + c > pcap) {
            size_t nc = (n + c) * 2;
            brt_ray *gr = realloc(rays, nc * sizeof *gr);
            brt_curve *gc = gr ? realloc(curves, nc * sizeof *gc) : NULL;
            if (gr)
                rays = gr;
            if (!gr || !gc)
                break;
            curves = gc;
            pcap = nc;
        }
        for (size_t j = 0; j < c; ++j) {
            rays[n + j] = r->rays[i];
            curves[n + j] = r->sd.curves[buf[j]];
        }
        n += c;
    }
    free(buf);
    *prays = rays;
    *pcurves = curves;
    *tests = total;
    return n;
}

static void write_json(FILE *f, const char *device, const row *rows, int n)
{
    fprintf(f, "{\"device\": ");
    brt_bench_json_string(f, device);
    fprintf(f, ",\n \"rows\": [");
    for (int i = 0; i < n; ++i) {
        const row *r = &rows[i];
        fprintf(f, "%s\n  {\"scene\": ", i ? "," : "");
        brt_bench_json_string(f, r->scene);
        fprintf(f, ", \"method\": ");
        brt_bench_json_string(f, r->method);
        fprintf(f, ", \"semantics\": \"%s\"",
                r->semantics == BRT_SEMANTICS_SURFACE ? "surface" : "distance");
        fprintf(f, ", \"definition\": \"%s\", \"segments\": %zu, \"rays\": %zu, \"tests\": %zu",
                r->semantics == BRT_SEMANTICS_SURFACE ? "swept surface (surface semantics)"
                : r->surface ? "swept surface (Embree round)"
                             : "distance",
                r->segments, r->rays, r->tests);
        json_number(f, "ns_per_test", r->ns_per_test);
        json_number(f, "ns_per_ray", r->ns_per_ray);
        json_number(f, "mrays_per_s", r->mrays_per_s);
        fprintf(f, ", \"frames\": %lu", r->frames);
        json_number(f, "frame_ms_min", r->frame_ms_min);
        json_number(f, "frame_ms_median", r->frame_ms_median);
        json_number(f, "frame_ms_max", r->frame_ms_max);
        fprintf(f, ", \"paired_ref\": ");
        brt_bench_json_string(f, r->paired_ref);
        json_number(f, "paired_ratio_median", r->paired_ratio);
        json_number(f, "build_ms", r->build_ms);
        json_number(f, "bvh_bytes_per_segment", r->bvh_bytes_per_segment);
        json_number(f, "bvh_refs_per_segment", r->bvh_refs_per_segment);
        json_number(f, "bvh_build_ms", r->bvh_build_ms);
        fprintf(f, ", \"bvh_device_nodes\": %u, \"bvh_oriented_nodes\": %u, \"bvh_stack_need\": %u",
                r->bvh_device_nodes, r->bvh_oriented_nodes, r->bvh_stack_need);
        json_number(f, "scene_read_ms", r->read_ms);
        json_number(f, "peak_rss_mb", r->peak_rss_mb);
        if (r->semantics == BRT_SEMANTICS_SURFACE) {
            const brt_surface_score *q = &r->ss;
            fprintf(f, ", \"dist_err_avg\": null, \"dist_err_max\": null");
            json_number(f, "t_err_max", q->t_err_max);
            fprintf(f, ", \"false_hits\": %zu, \"false_misses\": %zu, \"other_crossing\": %zu, "
                       "\"band\": %zu",
                    q->false_hits, q->false_misses, q->far, q->band);
            json_number(f, "s_err_avg_radii", q->scored ? q->s_err_sum / (double)q->scored : 0.0);
            json_number(f, "s_err_max_radii", q->s_err_max);
            json_number(f, "normal_err_avg_deg",
                        q->scored ? q->n_err_sum / (double)q->scored : 0.0);
            json_number(f, "normal_err_max_deg", q->n_err_max);
            fprintf(f, ", \"hits\": %zu, \"ref_hits\": %zu}", q->hits, q->ref_hits);
            continue;
        }
        if (r->surface) {
            /* Another definition: no distance error; agreement and |ds| in radii instead. */
            fprintf(f, ", \"dist_err_avg\": null, \"dist_err_max\": null, \"t_err_max\": null");
            fprintf(f, ", \"false_hits\": null, \"false_misses\": null");
            fprintf(f, ", \"hit_miss_disagreements\": %zu, \"other_segment\": %zu", r->disagree,
                    r->other_segment);
            json_number(f, "ds_radii_avg", r->ds_n ? r->ds_sum / (double)r->ds_n : 0.0);
            json_number(f, "ds_radii_max", r->ds_max);
        } else {
            json_number(f, "dist_err_avg",
                        r->fs.scored ? r->fs.dist_sum / (double)r->fs.scored : 0.0);
            json_number(f, "dist_err_max", r->fs.dist_max);
            json_number(f, "dist_err_max_radii", r->fs.dist_rel_max);
            json_number(f, "t_err_max", r->fs.t_max);
            fprintf(f, ", \"false_hits\": %zu, \"false_misses\": %zu, \"wrong_segment\": %zu, "
                       "\"band\": %zu",
                    r->fs.false_hits, r->fs.false_misses, r->fs.wrong_segment, r->fs.band);
        }
        fprintf(f, ", \"hits\": %zu, \"ref_hits\": %zu}", r->fs.hits, r->fs.ref_hits);
    }
    fprintf(f, "\n]}\n");
}

int brt_bench_cmd_scenes(int argc, char **argv)
{
    const char *dir = "build/scenes", *methods_arg = "all", *json = NULL,
               *csv = NULL, *chart = NULL, *images = NULL;
    unsigned long w = 320, h = 320, repeat = 3;
    unsigned caps = BRT_CAPS_OPEN;
    const char *semantics = "distance";
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v) {
            fprintf(stderr, "clbench scenes: %s needs a value\n", a);
            return 2;
        }
        ++i;
        if (strcmp(a, "--scenes") == 0)
            dir = v;
        else if (strcmp(a, "--semantics") == 0) {
            if (strcmp(v, "distance") != 0 && strcmp(v, "surface") != 0 && strcmp(v, "all") != 0) {
                fprintf(stderr, "clbench scenes: --semantics: '%s' is not distance, surface or "
                                "all\n", v);
                return 2;
            }
            semantics = v;
        } else if (strcmp(a, "--caps") == 0) {
            if (brt_bench_parse_caps(v, &caps))
                return 2;
        }
        else if (strcmp(a, "--methods") == 0)
            methods_arg = v;
        else if (strcmp(a, "--json") == 0)
            json = v;
        else if (strcmp(a, "--csv") == 0)
            csv = v;
        else if (strcmp(a, "--chart") == 0)
            chart = v;
        else if (strcmp(a, "--images") == 0)
            images = v;
        else if (strcmp(a, "--width") == 0) {
            if (brt_bench_parse_uint(a, v, 1, 16384, &w))
                return 2;
        } else if (strcmp(a, "--height") == 0) {
            if (brt_bench_parse_uint(a, v, 1, 16384, &h))
                return 2;
        } else if (strcmp(a, "--repeat") == 0) {
            if (brt_bench_parse_uint(a, v, 1, 1000, &repeat))
                return 2;
        } else {
            fprintf(stderr, "clbench scenes: unknown option '%s'\n", a);
            return 2;
        }
    }
    int methods[MAX_METHODS];
    int nm = 0;
    char list[256];
    /* embree-round is scored under the surface semantics unless only the distance one runs
     * (then as "another definition" beside it); phantom always is. */
    const int sem_distance = strcmp(semantics, "surface") != 0;
    const int sem_surface = strcmp(semantics, "distance") != 0;
    snprintf(list, sizeof list, "%s",
             strcmp(methods_arg, "all") != 0 ? methods_arg
             : !sem_surface ? "budan,linear,uniform,embree-round,embree-flat"
             : !sem_distance ? "phantom,embree-round"
                             : "budan,linear,uniform,embree-flat,phantom,embree-round");
    char *save = NULL;
    for (char *tok = strtok_r(list, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        if (nm == MAX_METHODS || method_parse(tok, &methods[nm]) != 0) {
            fprintf(stderr, "clbench scenes: --methods: unknown method '%s'\n", tok);
            return 2;
        }
        const int m = methods[nm];
        const int surf = m == METHOD_EMBREE_ROUND
                             ? sem_surface
                             : m < METHOD_EMBREE_ROUND &&
                                   brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE;
        if ((surf && !sem_surface) || (!surf && m != METHOD_EMBREE_ROUND && !sem_distance)) {
            fprintf(stderr, "clbench scenes: --methods: '%s' is not a method of the %s semantics "
                            "(see --semantics)\n", tok, semantics);
            return 2;
        }
        ++nm;
    }
    int want = 0;
    for (int m = 0; m < nm; ++m)
        want |= (methods[m] == METHOD_EMBREE_ROUND ? sem_surface
                 : methods[m] < METHOD_EMBREE_ROUND
                     ? brt_method_semantics((brt_method)methods[m]) == BRT_SEMANTICS_SURFACE
                     : 0)
                    ? WANT_SURFACE
                    : WANT_DISTANCE;
    char (*paths)[4096] = malloc(MAX_SCENES * sizeof *paths);
    int ns = paths ? list_scenes(dir, paths, MAX_SCENES) : -1;
    if (ns <= 0) {
        fprintf(stderr, "clbench scenes: %s: %s\n", dir,
                ns < 0 ? "cannot read the directory" : "no .brs or .hair scene in it");
        free(paths);
        return 1;
    }
    brt_context *ctx = NULL;
    if (brt_context_create(NULL, &ctx) != BRT_OK) {
        fprintf(stderr, "clbench: %s\n", brt_last_error(NULL));
        free(paths);
        return 1;
    }
    brt_context_info info;
    brt_context_get_info(ctx, &info);
    char device[400];
    snprintf(device, sizeof device, "%s (%s, %s)", info.device, info.platform, info.driver);
    row *rows = calloc((size_t)(ns * nm), sizeof *rows);
    int nrows = 0, rc = rows ? 0 : 1;
    options opt = {NULL, NULL, NULL, NULL, NULL, NULL, repeat, 0, 1u << 20, 0, 0};
    for (int si = 0; si < ns && !rc; ++si) {
        scene_run r;
        if (scene_prepare(ctx, paths[si], (int)w, (int)h, want, caps, &r, 1) != 0) {
            scene_run_free(&r);
            rc = 1;
            break;
        }
        brt_ray *prays = NULL;
        brt_curve *pcurves = NULL;
        size_t tests = 0;
        const size_t np = gather_pairs(&r, 1u << 20, &prays, &pcurves, &tests);
        brt_hit *hits = malloc(r.nrays * sizeof *hits);
        brt_surface_hit *shits = malloc(r.nrays * sizeof *shits);
        brt_surface_hit *phits = malloc((np ? np : 1) * sizeof *phits); /* either semantics */
        const size_t stride = (repeat > FRAMES_MAX ? repeat : FRAMES_MAX) + 1; /* per method */
        double *times = malloc((size_t)nm * stride * sizeof *times);
        if (!hits || !shits || !phits || !times)
            rc = 1;
        unsigned imaged = 0; /* bit s: this scene's image of semantics s is written */
        /* Every method is set up first (Embree's build, the candidate pairs' time), then their
         * frames run in rounds, one frame of each a round, in an order that changes from round
         * to round (brt_bench_round_order): a burst of load on this shared machine then lands on
         * every method alike, and the ratios of one run hold steadier than when each method's
         * frames ran in a block. A warm-up round first, then rounds while any method is under
         * --repeat frames or under FRAME_BUDGET_NS, FRAMES_MAX at most. */
        brt_embree *emb[MAX_METHODS] = {NULL};
        const int threads = info.compute_units > 0 ? (int)info.compute_units : 1;
        row *mrow = rows + nrows;
        for (int mi = 0; mi < nm && !rc; ++mi) {
            row *rw = &mrow[mi];
            memset(rw, 0, sizeof *rw);
            snprintf(rw->scene, sizeof rw->scene, "%s", r.sd.name);
            rw->method = method_label(methods[mi]);
            rw->segments = r.sd.nseg;
            rw->rays = r.nrays;
            rw->tests = tests;
            rw->ns_per_test = NAN;
            rw->bvh_bytes_per_segment = (double)r.bvh.bytes / (double)r.sd.nseg;
            rw->bvh_refs_per_segment = (double)r.bvh.references / (double)r.sd.nseg;
            rw->bvh_build_ms = r.bvh.build_ms;
            rw->bvh_device_nodes = r.bvh.device_nodes;
            rw->bvh_oriented_nodes = r.bvh.oriented_nodes;
            rw->bvh_stack_need = r.bvh.stack_need;
            rw->read_ms = r.read_ms;
            const int embree = methods[mi] >= METHOD_EMBREE_ROUND;
            rw->semantics = (methods[mi] == METHOD_EMBREE_ROUND && sem_surface) ||
                                    (!embree && brt_method_semantics((brt_method)methods[mi]) ==
                                                    BRT_SEMANTICS_SURFACE)
                                ? BRT_SEMANTICS_SURFACE
                                : BRT_SEMANTICS_DISTANCE;
            fprintf(stderr, "clbench: %s: %s: %s\n", r.sd.name, rw->method,
                    embree ? "Embree build" : "candidate pairs timed");
            if (embree) {
                /* Embree traces on the host, with as many threads as the device has compute
                 * units; its BVH build is timed apart. It has no per-test time to report. */
                char err[512];
                if (brt_embree_create(r.sd.curves, r.sd.nseg,
                                      methods[mi] == METHOD_EMBREE_FLAT ? BRT_EMBREE_FLAT : 0,
                                      threads, &emb[mi], &rw->build_ms, err, sizeof err)) {
                    fprintf(stderr, "clbench: %s: %s\n", r.sd.name, err);
                    rc = 1;
                }
            } else {
                rw->build_ms = r.bvh.build_ms;
                if (np && brt_bench_time_pairs(ctx, (brt_method)methods[mi], caps, prays, pcurves,
                                               np, &opt, phits, &rw->ns_per_test))
                    rc = 1;
            }
        }
        if (!rc)
            fprintf(stderr, "clbench: %s: whole frames, %d methods in rounds (a warm-up, then at "
                            "least %lu)\n",
                    r.sd.name, nm, repeat);
        unsigned long frames = 0;
        for (int more = 1; !rc && more; ++frames) {
            more = 0;
            for (int j = 0; j < nm && !rc; ++j) {
                const int mi = brt_bench_round_order(frames, j, nm);
                rc = run_frame(ctx, &r, methods[mi], emb[mi], threads, caps, (uint32_t)w,
                               (uint32_t)h, mrow[mi].semantics == BRT_SEMANTICS_SURFACE, hits,
                               shits, &times[(size_t)mi * stride + frames]);
                more |= more_frames(frames + 1, repeat, &times[(size_t)mi * stride]);
            }
        }
        /* Each method's frames against the reference's of the same round (before the sort
         * below takes the rounds apart). */
        const int ref = paired_ref_index(methods, nm);
        double *ratio = malloc(stride * sizeof *ratio);
        if (!ratio)
            rc = 1;
        for (int mi = 0; mi < nm && !rc; ++mi) {
            for (unsigned long k = 1; k < frames; ++k)
                ratio[k - 1] = times[(size_t)mi * stride + k] / times[(size_t)ref * stride + k];
            mrow[mi].paired_ref = mrow[ref].method;
            mrow[mi].paired_ratio = median_of(ratio, frames - 1);
        }
        free(ratio);
        for (int mi = 0; mi < nm && !rc; ++mi) {
            row *rw = &mrow[mi];
            const int srow = rw->semantics == BRT_SEMANTICS_SURFACE;
            double *mt = &times[(size_t)mi * stride];
            /* The median of the timed frames (the first is the warm-up). */
            rw->frames = frames - 1;
            const double med = median_of(mt + 1, rw->frames);
            rw->frame_ms_min = mt[1] * 1e-6;
            rw->frame_ms_median = med * 1e-6;
            rw->frame_ms_max = mt[rw->frames] * 1e-6;
            rw->ns_per_ray = med / (double)r.nrays;
            rw->mrays_per_s = (double)r.nrays / med * 1e3;
            rw->peak_rss_mb = peak_rss_mb();
            /* The hits scored: one more frame of this method's, untimed. */
            double untimed;
            rc = run_frame(ctx, &r, methods[mi], emb[mi], threads, caps, (uint32_t)w, (uint32_t)h,
                           srow, hits, shits, &untimed);
            if (rc)
                break;
            if (srow) {
                for (size_t i = 0; i < r.nrays; ++i)
                    score_surface_ray(&r.sd, &r.rays[i], &shits[i], &r.sref[i], caps, &rw->ss);
            } else if (methods[mi] == METHOD_EMBREE_ROUND) {
                rw->surface = 1;
                score_surface(r.rays, hits, r.ref, r.nrays, rw);
            } else {
                for (size_t i = 0; i < r.nrays; ++i) {
                    int cls;
                    score_pixel(&r.sd, &r.rays[i], &hits[i], &r.ref[i], &rw->fs, &cls);
                }
            }
            ++nrows;
            /* The image of each semantics' first method. */
            if (images && !(imaged & (1u << rw->semantics))) {
                imaged |= 1u << rw->semantics;
                float *rgb = malloc(r.nrays * 3 * sizeof *rgb);
                char path[4600];
                const char *base = strrchr(paths[si], '/');
                snprintf(path, sizeof path, "%s/%.*s%s.png", images,
                         (int)(strrchr(base ? base + 1 : paths[si], '.') -
                               (base ? base + 1 : paths[si])),
                         base ? base + 1 : paths[si], srow ? "-surface" : "");
                if (!rgb) {
                    rc = 1;
                } else {
                    if (srow)
                        shade_normal(&r.cam, r.rays, shits, (int)w, (int)h, rgb);
                    else
                        shade(&r.sd, &r.cam, r.rays, hits, (int)w, (int)h, rgb);
                    rc = write_image(path, (int)w, (int)h, rgb) ? 1 : 0;
                    if (!rc)
                        fprintf(stderr, "clbench: %s: image -> %s\n", r.sd.name, path);
                }
                free(rgb);
            }
        }
        for (int mi = 0; mi < nm; ++mi)
            brt_embree_release(emb[mi]);
        free(hits);
        free(shits);
        free(phits);
        free(times);
        free(prays);
        free(pcurves);
        scene_run_free(&r);
    }
    if (!rc) {
        printf("\nscenes on %s, %lux%lu camera rays; distances in scene units\n", device, w, h);
        printf("%-12s %-13s %8s %9s %8s %8s %9s %9s %9s %9s %9s %6s %6s %6s\n", "scene",
               "method", "segments", "tests", "ns/test", "ns/ray", "Mrays/s", "dist avg",
               "dist max", "max/radius", "|t-t*|", "f.hit", "f.mis", "other");
        for (int i = 0; i < nrows; ++i) {
            const row *x = &rows[i];
            if (x->semantics == BRT_SEMANTICS_SURFACE) {
                const brt_surface_score *q = &x->ss;
                char nst[16] = "-";
                if (isfinite(x->ns_per_test))
                    snprintf(nst, sizeof nst, "%.1f", x->ns_per_test);
                printf("%-12s %-13s %8zu %9zu %8s %8.1f %9.3f   surface (caps %s): f.hit %zu "
                       "f.mis %zu other %zu band %zu; |s - s*| avg %.3g max %.3g radii; normal "
                       "avg %.3g max %.3g deg; |t - t*| max %.3g\n",
                       x->scene, x->method, x->segments, x->tests, nst, x->ns_per_ray,
                       x->mrays_per_s, brt_bench_caps_name(caps), q->false_hits, q->false_misses,
                       q->far, q->band, q->scored ? q->s_err_sum / (double)q->scored : 0.0,
                       q->s_err_max, q->scored ? q->n_err_sum / (double)q->scored : 0.0,
                       q->n_err_max, q->t_err_max);
                continue;
            }
            if (x->surface) {
                printf("%-12s %-13s %8zu %9zu %8s %8.1f %9.3f   another definition: hit/miss "
                       "differs on %zu, another segment on %zu of %zu rays; same segment: "
                       "|s - s*| avg %.3g max %.3g radii\n",
                       x->scene, x->method, x->segments, x->tests, "-", x->ns_per_ray,
                       x->mrays_per_s, x->disagree, x->other_segment, x->fs.rays,
                       x->ds_n ? x->ds_sum / (double)x->ds_n : 0.0, x->ds_max);
                continue;
            }
            char nst[16] = "-";
            if (isfinite(x->ns_per_test))
                snprintf(nst, sizeof nst, "%.1f", x->ns_per_test);
            printf("%-12s %-13s %8zu %9zu %8s %8.1f %9.3f %9.3g %9.3g %9.3g %9.3g %6zu %6zu %6zu\n",
                   x->scene, x->method, x->segments, x->tests, nst, x->ns_per_ray, x->mrays_per_s,
                   x->fs.scored ? x->fs.dist_sum / (double)x->fs.scored : 0.0, x->fs.dist_max,
                   x->fs.dist_rel_max, x->fs.t_max, x->fs.false_hits, x->fs.false_misses,
                   x->fs.wrong_segment);
        }
        printf("\n%-12s %-13s %7s %9s %9s %9s %12s\n", "scene", "method", "frames", "min ms",
               "median ms", "max ms", "paired");
        for (int i = 0; i < nrows; ++i)
            printf("%-12s %-13s %7lu %9.2f %9.2f %9.2f %11.3fx\n", rows[i].scene, rows[i].method,
                   rows[i].frames, rows[i].frame_ms_min, rows[i].frame_ms_median,
                   rows[i].frame_ms_max, rows[i].paired_ratio);
        printf("frames: the timed whole frames, in rounds of one frame a method; paired: the "
               "median over the rounds of the frame's time over %s's in the same round\n",
               nrows ? rows[0].paired_ref : "-");
        printf("\n%-12s %10s %12s %12s %12s %12s %12s %12s %6s %14s\n", "scene", "segments",
               "read ms", "BVH build ms", "BVH refs/seg", "BVH B/segment", "device nodes",
               "oriented", "stack", "peak RSS MiB");
        for (int i = 0; i < nrows; i += nm)
            printf("%-12s %10zu %12.0f %12.0f %12.2f %12.1f %12u %12u %6u %14.0f\n",
                   rows[i].scene, rows[i].segments, rows[i].read_ms, rows[i].bvh_build_ms,
                   rows[i].bvh_refs_per_segment, rows[i].bvh_bytes_per_segment,
                   rows[i].bvh_device_nodes, rows[i].bvh_oriented_nodes, rows[i].bvh_stack_need,
                   rows[i + nm - 1].peak_rss_mb);
        printf("ns/test: the intersection kernel alone on traversal's candidate pairs (Embree "
               "exposes no such time); ns/ray and Mrays/s: whole frames; Embree %s on %u host "
               "threads, BVH builds timed apart (JSON build_ms)\n",
               brt_embree_version(), info.compute_units);
    }
    if (!rc && json) {
        char tmp[4200];
        FILE *f = brt_bench_open_atomic(json, tmp, sizeof tmp);
        if (!f)
            rc = 1;
        else {
            write_json(f, device, rows, nrows);
            rc = brt_bench_close_atomic(f, tmp, json) ? 1 : 0;
        }
    }
    if (!rc && csv) {
        char tmp[4200];
        FILE *f = brt_bench_open_atomic(csv, tmp, sizeof tmp);
        if (!f)
            rc = 1;
        else {
            fprintf(f, "scene,method,definition,segments,rays,tests,ns_per_test,ns_per_ray,"
                       "mrays_per_s,build_ms,dist_err_avg,dist_err_max,dist_err_max_radii,"
                       "t_err_max,false_hits,false_misses,wrong_segment,band,"
                       "hit_miss_disagreements,ds_radii_avg,ds_radii_max,semantics,caps,"
                       "other_crossing,s_err_avg_radii,s_err_max_radii,normal_err_avg_deg,"
                       "normal_err_max_deg,frames,scene_read_ms,bvh_build_ms,bvh_refs_per_segment,"
                       "bvh_bytes_per_segment,bvh_device_nodes,bvh_oriented_nodes,"
                       "bvh_stack_need,peak_rss_mb,frame_ms_min,frame_ms_median,frame_ms_max,"
                       "paired_ref,paired_ratio_median\n");
            for (int i = 0; i < nrows; ++i) {
                const row *x = &rows[i];
                fprintf(f,
                        "\"%s\",%s,%s,%zu,%zu,%zu,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%zu,%zu,"
                        "%zu,%zu,%zu,%.6g,%.6g,",
                        x->scene, x->method, x->surface ? "surface" : "distance", x->segments,
                        x->rays, x->tests, x->ns_per_test, x->ns_per_ray, x->mrays_per_s,
                        x->build_ms, x->fs.scored ? x->fs.dist_sum / (double)x->fs.scored : 0.0,
                        x->fs.dist_max, x->fs.dist_rel_max, x->fs.t_max, x->fs.false_hits,
                        x->fs.false_misses, x->fs.wrong_segment, x->fs.band, x->disagree,
                        x->ds_n ? x->ds_sum / (double)x->ds_n : 0.0, x->ds_max);
                const brt_surface_score *q = &x->ss;
                const int sr = x->semantics == BRT_SEMANTICS_SURFACE;
                fprintf(f, "%s,%s,%zu,%.6g,%.6g,%.6g,%.6g,", sr ? "surface" : "distance",
                        sr ? brt_bench_caps_name(caps) : "", sr ? q->far : 0,
                        sr && q->scored ? q->s_err_sum / (double)q->scored : 0.0,
                        sr ? q->s_err_max : 0.0,
                        sr && q->scored ? q->n_err_sum / (double)q->scored : 0.0,
                        sr ? q->n_err_max : 0.0);
                fprintf(f, "%lu,%.6g,%.6g,%.6g,%.6g,%u,%u,%u,%.6g,", x->frames, x->read_ms,
                        x->bvh_build_ms, x->bvh_refs_per_segment, x->bvh_bytes_per_segment,
                        x->bvh_device_nodes, x->bvh_oriented_nodes, x->bvh_stack_need,
                        x->peak_rss_mb);
                fprintf(f, "%.6g,%.6g,%.6g,%s,%.6g\n", x->frame_ms_min, x->frame_ms_median,
                        x->frame_ms_max, x->paired_ref, x->paired_ratio);
            }
            rc = brt_bench_close_atomic(f, tmp, csv) ? 1 : 0;
        }
    }
    if (!rc && chart) {
        brt_chart_point *avg = calloc((size_t)nrows, sizeof *avg),
                        *mx = calloc((size_t)nrows, sizeof *mx);
        brt_chart_point *fr = calloc((size_t)nrows, sizeof *fr),
                        *sf = calloc((size_t)nrows, sizeof *sf);
        const char *series[MAX_METHODS];
        for (int m = 0; m < nm; ++m)
            series[m] = methods[m] == METHOD_EMBREE_ROUND && !sem_surface
                            ? "embree-round (|s - s*|, another definition)"
                            : method_label(methods[m]);
        int na = 0, nf = 0, nsf = 0;
        for (int i = 0; avg && mx && fr && sf && i < nrows; ++i) {
            const row *x = &rows[i];
            int si = 0;
            for (int m = 0; m < nm; ++m)
                if (strcmp(method_label(methods[m]), x->method) == 0)
                    si = m;
            const int sr = x->semantics == BRT_SEMANTICS_SURFACE;
            /* Rows without a per-test time (Embree) go only into the whole-frame panels. */
            if (!sr) {
                avg[na] = (brt_chart_point){
                    isfinite(x->ns_per_test) ? x->ns_per_test : 0,
                    x->fs.scored ? x->fs.dist_sum / (double)x->fs.scored : 0, si, x->scene};
                mx[na] = avg[na];
                mx[na].y = x->fs.dist_max;
                ++na;
            } else {
                sf[nsf++] = (brt_chart_point){x->ns_per_ray, x->ss.s_err_max, si, x->scene};
            }
            fr[nf++] = (brt_chart_point){x->ns_per_ray,
                                         sr ? x->ss.s_err_max
                                            : x->surface ? x->ds_max : x->fs.dist_rel_max,
                                         si, x->scene};
        }
        char title[600], err[512];
        snprintf(title, sizeof title, "Scenes: ns per ray-segment test against distance error\n%s, "
                 "%lux%lu camera rays, %d scenes", device, w, h, ns);
        brt_chart_panel panels[4] = {{"Average distance error", "kernel time per test (ns)",
                                      "avg |dist - dist*| (scene units)", avg, na},
                                     {"Maximum distance error", "kernel time per test (ns)",
                                      "max |dist - dist*| (scene units)", mx, na},
                                     {"Whole frames", "time per ray (ns), traversal included",
                                      "max error in radii (dist, or s for the surface)", fr, nf},
                                     {"Surface semantics, whole frames",
                                      "time per ray (ns), traversal included",
                                      "max |s - s*| in radii", sf, nsf}};
        const int np_panels = nsf ? (na ? 4 : 2) : 3;
        const brt_chart_panel *pp = na ? panels : panels + 2;
        if (!avg || !mx || !fr || !sf ||
            brt_chart_write_svg(chart, title, series, nm, pp, np_panels, err, sizeof err)) {
            fprintf(stderr, "clbench: %s\n", avg && mx && fr && sf ? err : "out of memory");
            rc = 1;
        }
        free(avg);
        free(mx);
        free(fr);
        free(sf);
    }
    free(rows);
    free(paths);
    brt_context_release(ctx);
    return rc;
}
