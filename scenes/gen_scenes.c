/* gen_scenes.c - deterministic generators of the six benchmark scenes, named as in the paper.
 * Strands are polylines of points taken as Catmull-Rom control points and converted to C1
 * chains of cubic Bezier segments (support/scene_io.c), a radius per point, one camera each.
 *
 *   gen_scenes --out DIR [--scale S] [--only NAME]
 *
 * --scale multiplies the strand counts (and the fur's density); the same seed always gives the
 * same files. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "scene_io.h"

#define PI 3.14159265358979323846

static unsigned long long rng_state;
static double rnd(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}
static double urange(double a, double b)
{
    return a + (b - a) * rnd();
}
static void seed(unsigned long long s)
{
    rng_state = s * 0x9E3779B97F4A7C15ULL | 1;
}

static void set_camera(brt_scene_data *s, double ex, double ey, double ez, double lx, double ly,
                       double lz, double fov)
{
    s->has_camera = 1;
    s->eye[0] = (float)ex, s->eye[1] = (float)ey, s->eye[2] = (float)ez;
    s->look[0] = (float)lx, s->look[1] = (float)ly, s->look[2] = (float)lz;
    s->up[0] = 0, s->up[1] = 1, s->up[2] = 0;
    s->fov_y = (float)fov;
}

/* One long wavy strand. */
static int gen_single(brt_scene_data *s, double scale)
{
    (void)scale;
    enum { N = 97 };
    float p[N][4];
    for (int i = 0; i < N; ++i) {
        double u = (double)i / (N - 1);
        p[i][0] = (float)(0.15 * sin(3 * PI * u) + 0.05 * sin(11 * PI * u));
        p[i][1] = (float)(1.0 - 2.0 * u);
        p[i][2] = (float)(0.1 * cos(5 * PI * u));
        p[i][3] = (float)(0.004 * (1 - 0.7 * u));
    }
    set_camera(s, 0.2, 0, 3.2, 0, 0, 0, 40);
    return brt_scene_add_strand(s, (const float (*)[4])p, N);
}

/* A lock: strands bundled around a wavy centre line. */
static int gen_lock(brt_scene_data *s, double scale)
{
    const int strands = (int)(300 * scale);
    enum { N = 33 };
    for (int k = 0; k < strands; ++k) {
        float p[N][4];
        const double a = urange(0, 2 * PI), r = 0.06 * sqrt(rnd()), ph = urange(-0.3, 0.3);
        for (int i = 0; i < N; ++i) {
            double u = (double)i / (N - 1), spread = 1 + 0.6 * u;
            p[i][0] = (float)(0.2 * sin(2 * PI * u + ph * u) + r * spread * cos(a));
            p[i][1] = (float)(1.0 - 2.0 * u);
            p[i][2] = (float)(0.15 * cos(1.5 * PI * u) + r * spread * sin(a));
            p[i][3] = (float)(0.0025 * (1 - 0.6 * u));
        }
        if (brt_scene_add_strand(s, (const float (*)[4])p, N))
            return -1;
    }
    set_camera(s, 0.4, 0, 3.0, 0, 0, 0, 45);
    return 0;
}

/* A few tight helices (curvature radius a few hair radii). */
static int gen_curls(brt_scene_data *s, double scale)
{
    const int strands = (int)(6 * scale + 0.5);
    enum { N = 129 };
    for (int k = 0; k < strands; ++k) {
        float p[N][4];
        const double cx = 0.25 * (k % 3) - 0.25, cz = 0.2 * (k / 3 % 2) - 0.1,
                     ph = urange(0, 2 * PI);
        for (int i = 0; i < N; ++i) {
            double u = (double)i / (N - 1), ang = ph + 8 * 2 * PI * u;
            p[i][0] = (float)(cx + 0.05 * cos(ang));
            p[i][1] = (float)(0.8 - 1.6 * u);
            p[i][2] = (float)(cz + 0.05 * sin(ang));
            p[i][3] = (float)0.006;
        }
        if (brt_scene_add_strand(s, (const float (*)[4])p, N))
            return -1;
    }
    set_camera(s, 0.0, 0.1, 2.4, 0, 0, 0, 45);
    return 0;
}

/* Hair on a head (the upper half of a unit sphere): each strand leaves the scalp along its
 * normal, then falls; `curl` adds a helix of that radius around the path. */
static int gen_head(brt_scene_data *s, int strands, int npts, double length, double curl,
                    double r_root)
{
    float (*p)[4] = malloc((size_t)npts * sizeof *p);
    if (!p)
        return -1;
    for (int k = 0; k < strands; ++k) {
        /* A root on the upper hemisphere, area-uniform. */
        const double z = urange(0.05, 1), phi = urange(0, 2 * PI), rr = sqrt(1 - z * z);
        const double n[3] = {rr * cos(phi), z, rr * sin(phi)};
        const double turns = urange(3, 6), ph = urange(0, 2 * PI);
        double x[3] = {n[0], n[1], n[2]}, v[3] = {n[0] * 0.3, n[1] * 0.3, n[2] * 0.3};
        const double step = length / (npts - 1);
        for (int i = 0; i < npts; ++i) {
            const double u = (double)i / (npts - 1);
            double q[3] = {x[0], x[1], x[2]};
            if (curl > 0 && i > 0) {
                /* A helix around the falling path, in the plane perpendicular to y. */
                const double a = ph + turns * 2 * PI * u, c = curl * fmin(1, 4 * u);
                q[0] += c * cos(a);
                q[2] += c * sin(a);
            }
            for (int j = 0; j < 3; ++j)
                p[i][j] = (float)q[j];
            p[i][3] = (float)(r_root * (1 - 0.7 * u));
            /* Gravity bends the direction downwards; the head pushes strands outwards. */
            v[1] -= 0.35;
            double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            for (int j = 0; j < 3; ++j)
                x[j] += step * v[j] / nv;
            double rx = sqrt(x[0] * x[0] + x[2] * x[2]);
            if (x[1] < 0.3 && rx < 1.02) { /* keep outside the head's outline */
                x[0] *= 1.02 / rx;
                x[2] *= 1.02 / rx;
            }
        }
        if (brt_scene_add_strand(s, (const float (*)[4])p, (size_t)npts)) {
            free(p);
            return -1;
        }
    }
    free(p);
    return 0;
}

static int gen_straight(brt_scene_data *s, double scale)
{
    set_camera(s, 0.0, 0.2, 4.2, 0, -0.2, 0, 45);
    return gen_head(s, (int)(10000 * scale), 17, 1.6, 0.0, 0.0015);
}

static int gen_curly(brt_scene_data *s, double scale)
{
    set_camera(s, 0.0, 0.2, 4.2, 0, -0.2, 0, 45);
    return gen_head(s, (int)(10000 * scale), 25, 1.4, 0.04, 0.0015);
}

/* A furry ball: short, slightly bent strands all over a unit sphere. */
static int gen_fur(brt_scene_data *s, double scale)
{
    const int strands = (int)(100000 * scale);
    enum { N = 4 };
    for (int k = 0; k < strands; ++k) {
        const double z = urange(-1, 1), phi = urange(0, 2 * PI), rr = sqrt(1 - z * z);
        const double n[3] = {rr * cos(phi), z, rr * sin(phi)};
        const double len = urange(0.06, 0.1), bend = urange(-0.3, 0.3);
        double t[3] = {-n[2], 0, n[0]};
        double tn = sqrt(t[0] * t[0] + t[2] * t[2]);
        if (tn < 1e-6)
            t[0] = 1, t[2] = 0, tn = 1;
        float p[N][4];
        for (int i = 0; i < N; ++i) {
            double u = (double)i / (N - 1);
            for (int j = 0; j < 3; ++j)
                p[i][j] = (float)(n[j] * (1 + len * u) + t[j] / tn * bend * len * u * u);
            p[i][3] = (float)(0.0012 * (1 - 0.7 * u));
        }
        if (brt_scene_add_strand(s, (const float (*)[4])p, N))
            return -1;
    }
    set_camera(s, 0.0, 0.6, 3.6, 0, 0, 0, 40);
    return 0;
}

typedef struct generator {
    const char *file, *name;
    int (*fn)(brt_scene_data *, double);
} generator;

static const generator generators[] = {
    {"single_hair", "single hair", gen_single}, {"lock", "lock", gen_lock},
    {"curls", "curls", gen_curls},              {"straight", "straight", gen_straight},
    {"curly", "curly", gen_curly},              {"fur", "fur", gen_fur},
};

int main(int argc, char **argv)
{
    const char *out = NULL, *only = NULL;
    double scale = 1;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
            out = argv[++i];
        } else if (strcmp(argv[i], "--only") == 0 && i + 1 < argc) {
            only = argv[++i];
        } else if (strcmp(argv[i], "--scale") == 0 && i + 1 < argc) {
            char *end = NULL;
            scale = strtod(argv[++i], &end);
            if (*end || !(scale > 0 && scale <= 1000)) {
                fprintf(stderr, "gen_scenes: --scale '%s': expected a number in (0, 1000]\n",
                        argv[i]);
                return 2;
            }
        } else {
            fprintf(stderr, "usage: gen_scenes --out DIR [--scale S] [--only NAME]\n");
            return 2;
        }
    }
    if (!out) {
        fprintf(stderr, "usage: gen_scenes --out DIR [--scale S] [--only NAME]\n");
        return 2;
    }
    int matched = 0;
    for (size_t g = 0; g < sizeof generators / sizeof generators[0]; ++g) {
        if (only && strcmp(only, generators[g].file) != 0 && strcmp(only, generators[g].name) != 0)
            continue;
        ++matched;
        brt_scene_data s;
        brt_scene_data_init(&s, generators[g].name);
        seed(1000 + g);
        char path[4096], err[512];
        snprintf(path, sizeof path, "%s/%s.brs", out, generators[g].file);
        if (!s.strand_first || generators[g].fn(&s, scale) != 0) {
            fprintf(stderr, "gen_scenes: %s: out of memory\n", generators[g].name);
            brt_scene_data_free(&s);
            return 1;
        }
        brt_scene_data_finish(&s);
        if (brt_scene_write(path, &s, err, sizeof err) != 0) {
            fprintf(stderr, "gen_scenes: %s\n", err);
            brt_scene_data_free(&s);
            return 1;
        }
        printf("%-12s %8zu strands %9zu segments  radius %.2g..%.2g  box (%.3g %.3g %.3g)..(%.3g "
               "%.3g %.3g)  %s\n",
               generators[g].name, s.nstrands, s.nseg, (double)s.rmin, (double)s.rmax,
               (double)s.bbox_lo[0], (double)s.bbox_lo[1], (double)s.bbox_lo[2],
               (double)s.bbox_hi[0], (double)s.bbox_hi[1], (double)s.bbox_hi[2], path);
        brt_scene_data_free(&s);
    }
    if (!matched) {
        fprintf(stderr, "gen_scenes: --only '%s': no such scene\n", only);
        return 2;
    }
    return 0;
}
