/* trace_ref.c - see trace_ref.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "parallel.h"
#include "score.h"
#include "trace_ref.h"

/* The ray's entry into the node's box within [tmin, tmax] in double, or INFINITY. */
static double box_enter(const brt_bvh_node *n, const double o[3], const double inv[3],
                        double tmin, double tmax)
{
    const double lo[3] = {n->min_x, n->min_y, n->min_z}, hi[3] = {n->max_x, n->max_y, n->max_z};
    double a = tmin, b = tmax;
    for (int k = 0; k < 3; ++k) {
        double t0 = (lo[k] - o[k]) * inv[k], t1 = (hi[k] - o[k]) * inv[k];
        if (isnan(t0) || isnan(t1)) /* 0 * inf: the origin on the slab's plane */
            continue;
        if (t0 > t1) {
            double t = t0;
            t0 = t1;
            t1 = t;
        }
        a = t0 > a ? t0 : a;
        b = t1 < b ? t1 : b;
    }
    return a <= b ? a : INFINITY;
}

typedef struct ray_frame {
    double o[3], d[3], inv[3], e1[3], e2[3], n[3], dlen;
} ray_frame;

static void make_frame(const brt_ray *r, ray_frame *f)
{
    f->o[0] = r->org_x, f->o[1] = r->org_y, f->o[2] = r->org_z;
    f->d[0] = r->dir_x, f->d[1] = r->dir_y, f->d[2] = r->dir_z;
    f->dlen = sqrt(f->d[0] * f->d[0] + f->d[1] * f->d[1] + f->d[2] * f->d[2]);
    for (int k = 0; k < 3; ++k) {
        f->inv[k] = 1.0 / f->d[k];
        f->n[k] = f->d[k] / f->dlen;
    }
    double a[3] = {fabs(f->n[0]) < 0.6 ? 1 : 0, fabs(f->n[0]) < 0.6 ? 0 : 1, 0};
    f->e1[0] = f->n[1] * a[2] - f->n[2] * a[1];
    f->e1[1] = f->n[2] * a[0] - f->n[0] * a[2];
    f->e1[2] = f->n[0] * a[1] - f->n[1] * a[0];
    double l = sqrt(f->e1[0] * f->e1[0] + f->e1[1] * f->e1[1] + f->e1[2] * f->e1[2]);
    for (int k = 0; k < 3; ++k)
        f->e1[k] /= l;
    f->e2[0] = f->n[1] * f->e1[2] - f->n[2] * f->e1[1];
    f->e2[1] = f->n[2] * f->e1[0] - f->n[0] * f->e1[2];
    f->e2[2] = f->n[0] * f->e1[1] - f->n[1] * f->e1[0];
}

/* Exact cull: the curve lies in its control points' hull, so if the hull's projection is wholly
 * beyond the largest radius on one side of the ray, or its foot points wholly outside
 * [smin, smax], no point of the curve can be a hit. A margin of 1e-9 of the coordinates keeps
 * the rounding of this double test on the safe side. */
static int can_hit(const ray_frame *f, const brt_curve *c, double smin, double smax)
{
    double rmax = 0, lo[3] = {INFINITY, INFINITY, INFINITY},
           hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double mag = 0;
    for (int i = 0; i < 4; ++i) {
        double v[3] = {c->cp[i][0] - f->o[0], c->cp[i][1] - f->o[1], c->cp[i][2] - f->o[2]};
        double p[3] = {v[0] * f->e1[0] + v[1] * f->e1[1] + v[2] * f->e1[2],
                       v[0] * f->e2[0] + v[1] * f->e2[1] + v[2] * f->e2[2],
                       v[0] * f->n[0] + v[1] * f->n[1] + v[2] * f->n[2]};
        for (int k = 0; k < 3; ++k) {
            lo[k] = fmin(lo[k], p[k]);
            hi[k] = fmax(hi[k], p[k]);
            mag = fmax(mag, fabs(p[k]));
        }
        rmax = fmax(rmax, c->cp[i][3]);
    }
    const double m = rmax + 1e-9 * (mag + 1);
    if (lo[0] > m || hi[0] < -m || lo[1] > m || hi[1] < -m)
        return 0;
    if (hi[2] < smin * f->dlen - m || lo[2] > smax * f->dlen + m)
        return 0;
    return 1;
}

/* The segments a ray has visited: a segment can be referenced from several leaves. */
typedef struct seen_set {
    uint32_t local[256], *ids;
    size_t n, cap;
} seen_set;

/* Adds seg; returns 0 when it was there already. */
static int seen_add(seen_set *s, uint32_t seg)
{
    for (size_t i = 0; i < s->n; ++i)
        if (s->ids[i] == seg)
            return 0;
    if (s->n == s->cap) {
        const size_t cap = 2 * s->cap;
        uint32_t *grown = s->ids == s->local ? malloc(cap * sizeof *grown)
                                             : realloc(s->ids, cap * sizeof *grown);
        if (!grown) {
            fprintf(stderr, "trace_ref: out of memory for %zu candidate segments of a ray\n", cap);
            exit(1);
        }
        if (s->ids == s->local)
            memcpy(grown, s->local, sizeof s->local);
        s->ids = grown;
        s->cap = cap;
    }
    s->ids[s->n++] = seg;
    return 1;
}

/* Calls `visit` once on every segment that can hold the ray's closest hit: those in the leaves
 * whose box the ray enters within [tmin, limit] and whose hull passes can_hit, where limit is
 * *best_s (which the visits lower) plus a margin, so that near ties are still seen. */
typedef void (*visit_fn)(void *ctx, const brt_ray *ray, uint32_t seg, const brt_curve *c,
                         unsigned ends);

static void visit_candidates(const brt_scene_view *v, const brt_ray *ray, const double *best_s,
                             visit_fn visit, void *ctx)
{
    ray_frame f;
    make_frame(ray, &f);
    seen_set seen;
    seen.ids = seen.local;
    seen.n = 0;
    seen.cap = sizeof seen.local / sizeof seen.local[0];
    uint32_t stack[2 * BRT_BVH_STACK];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const brt_bvh_node *n = &v->nodes[stack[--sp]];
        const double limit = isfinite(*best_s) ? *best_s * (1 + 1e-5) + 1e-6 : *best_s;
        if (box_enter(n, f.o, f.inv, ray->tmin, limit) == INFINITY)
            continue;
        if (n->count == 0) {
            stack[sp++] = n->first;
            stack[sp++] = n->first + 1;
            continue;
        }
        for (uint32_t k = n->first; k < n->first + n->count; ++k) {
            const uint32_t seg = v->order[k];
            const brt_curve *c = &v->curves[seg];
            if (can_hit(&f, c, ray->tmin, limit) && seen_add(&seen, seg))
                visit(ctx, ray, seg, c, v->ends ? v->ends[seg] : (BRT_END_T0 | BRT_END_T1));
        }
    }
    if (seen.ids != seen.local)
        free(seen.ids);
}

/* brt_ref_trace's state: the hit so far, its s, and the next accepted minimum's s (a tie). */
typedef struct distance_visit {
    brt_ref_scene_hit *out;
    double best_s, tie_s;
} distance_visit;

static void visit_distance(void *ctx, const brt_ray *ray, uint32_t seg, const brt_curve *c,
                           unsigned ends)
{
    distance_visit *d = ctx;
    brt_ref_scene_hit *out = d->out;
    brt_ref_result r;
    brt_ref_intersect(ray, c, ends, &r);
    if (brt_score_in_band(ray, &r))
        out->ambiguous = 1;
    for (int i = 0; i < r.nmin; ++i) {
        const brt_ref_min *m = &r.mins[i];
        if (!m->counts || !(m->dist <= m->width) || m->s < ray->tmin || m->s > ray->tmax)
            continue;
        if (!out->hit || m->s < out->min.s) {
            if (out->hit)
                d->tie_s = out->min.s;
            out->hit = 1;
            out->segment = seg;
            out->min = *m;
            out->L = r.L;
            out->dlen = r.dlen;
            d->best_s = m->s;
        } else if (m->s < d->tie_s) {
            d->tie_s = m->s;
        }
    }
}

void brt_ref_trace(const brt_scene_view *v, const brt_ray *ray, brt_ref_scene_hit *out)
{
    memset(out, 0, sizeof *out);
    out->segment = BRT_NO_HIT;
    out->min.s = out->min.t = out->min.dist = out->min.width = NAN;
    distance_visit d = {out, ray->tmax, INFINITY};
    visit_candidates(v, ray, &d.best_s, visit_distance, &d);
    /* A second accepted minimum within the band in s of the best is a tie. */
    if (out->hit &&
        (d.tie_s - out->min.s) * out->dlen <= BRT_BAND_ABS * out->L + 1e-6 * out->min.width)
        out->ambiguous = 1;
}

size_t brt_ref_candidates(const brt_scene_view *v, const brt_ray *ray, uint32_t *out, size_t cap)
{
    ray_frame f;
    make_frame(ray, &f);
    size_t n = 0;
    uint32_t stack[2 * BRT_BVH_STACK];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const brt_bvh_node *nd = &v->nodes[stack[--sp]];
        if (box_enter(nd, f.o, f.inv, ray->tmin, ray->tmax) == INFINITY)
            continue;
        if (nd->count == 0) {
            stack[sp++] = nd->first;
            stack[sp++] = nd->first + 1;
            continue;
        }
        for (uint32_t k = nd->first; k < nd->first + nd->count; ++k) {
            if (n < cap)
                out[n] = v->order[k];
            ++n;
        }
    }
    return n;
}

typedef struct trace_job {
    const brt_scene_view *v;
    const brt_ray *rays;
    brt_ref_scene_hit *out;
} trace_job;

static void trace_share(void *arg, size_t begin, size_t end)
{
    const trace_job *j = arg;
    for (size_t i = begin; i < end; ++i)
        brt_ref_trace(j->v, &j->rays[i], &j->out[i]);
}

void brt_ref_trace_many(const brt_scene_view *v, const brt_ray *rays, size_t n,
                        brt_ref_scene_hit *out, int threads)
{
    trace_job j = {v, rays, out};
    brt_bench_parallel(n, threads, trace_share, &j);
}

/* ---- the surface semantics ---- */

/* brt_ref_trace_surface's state: the hit so far, its s, the caps. */
typedef struct surface_visit {
    brt_ref_surface_scene_hit *out;
    double best_s;
    unsigned caps;
} surface_visit;

static void visit_surface(void *ctx, const brt_ray *ray, uint32_t seg, const brt_curve *c,
                          unsigned ends)
{
    surface_visit *d = ctx;
    brt_ref_surface_hit h;
    if (brt_ref_surface(ray, c, d->caps, ends, &h) != 0 || !h.hit)
        return;
    if (!d->out->hit || h.s < d->out->h.s) {
        d->out->hit = 1;
        d->out->segment = seg;
        d->out->h = h;
        d->best_s = h.s;
    }
}

void brt_ref_trace_surface(const brt_scene_view *v, const brt_ray *ray, unsigned caps,
                           brt_ref_surface_scene_hit *out)
{
    memset(out, 0, sizeof *out);
    out->segment = BRT_NO_HIT;
    out->h.s = out->h.t = NAN;
    surface_visit d = {out, ray->tmax, caps};
    visit_candidates(v, ray, &d.best_s, visit_surface, &d);
}

typedef struct surface_job {
    const brt_scene_view *v;
    const brt_ray *rays;
    unsigned caps;
    brt_ref_surface_scene_hit *out;
} surface_job;

static void surface_share(void *arg, size_t begin, size_t end)
{
    const surface_job *j = arg;
    for (size_t i = begin; i < end; ++i)
        brt_ref_trace_surface(j->v, &j->rays[i], j->caps, &j->out[i]);
}

void brt_ref_trace_surface_many(const brt_scene_view *v, const brt_ray *rays, size_t n,
                                unsigned caps, brt_ref_surface_scene_hit *out, int threads)
{
    surface_job j = {v, rays, caps, out};
    brt_bench_parallel(n, threads, surface_share, &j);
}
