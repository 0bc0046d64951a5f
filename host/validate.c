/* validate.c - the input contract (include/bezierrt.h, "The input range"; its derivation is in
 * docs/algorithm.md), checked the same way at every call that takes segments or rays, with one
 * message shape:
 *     "<call>: <item> <i>[, <part>]: <field> is <what>"
 * with item "pair", "segment" or "ray" and part "ray", "segment" or "control point p". */
#include <math.h>
#include <stdio.h>

#include "internal.h"

/* Where a message points. */
typedef struct where {
    const char *fn;
    const char *item; /* "pair", "segment" or "ray" */
    uint32_t index;
    const char *part; /* NULL, "ray" or "segment" */
    int point;        /* >= 0: the part is this control point */
} where;

static brt_status refuse(brt_context *ctx, const where *w, const char *field, const char *what)
{
    char part[64] = "";
    if (w->point >= 0)
        snprintf(part, sizeof part, ", control point %d", w->point);
    else if (w->part)
        snprintf(part, sizeof part, ", %s", w->part);
    if (w->index == UINT32_MAX) /* an item of its own: the camera */
        return brt__fail(ctx, BRT_ERR_INVALID_ARG, "%s: %s%s: %s is %s", w->fn, w->item, part,
                         field, what);
    return brt__fail(ctx, BRT_ERR_INVALID_ARG, "%s: %s %u%s: %s is %s", w->fn, w->item, w->index,
                     part, field, what);
}

/* NaN and infinities. */
static brt_status check_finite(brt_context *ctx, const where *w, const char *field, float v)
{
    if (isnan(v))
        return refuse(ctx, w, field, "NaN");
    if (isinf(v))
        return refuse(ctx, w, field, "infinite");
    return BRT_OK;
}

/* A coordinate: finite and |v| <= 2^BRT_RANGE_COORD_LOG2. */
static brt_status check_coord(brt_context *ctx, const where *w, const char *field, float v)
{
    brt_status st = check_finite(ctx, w, field, v);
    if (st == BRT_OK && fabs((double)v) > ldexp(1, BRT_RANGE_COORD_LOG2)) {
        char what[128];
        snprintf(what, sizeof what, "%g, outside the range: |%s| <= 2^%d (%.3g)", (double)v, field,
                 BRT_RANGE_COORD_LOG2, ldexp(1, BRT_RANGE_COORD_LOG2));
        st = refuse(ctx, w, field, what);
    }
    return st;
}

/* A size (a radius, or the extent): 0, or within [2^lo, 2^BRT_RANGE_SIZE_MAX_LOG2]. */
static brt_status check_size(brt_context *ctx, const where *w, const char *field, double v, int lo)
{
    const int hi = BRT_RANGE_SIZE_MAX_LOG2;
    if (v == 0 || (v >= ldexp(1, lo) && v <= ldexp(1, hi)))
        return BRT_OK;
    char what[192];
    snprintf(what, sizeof what, "%g, outside the range: 0, or 2^%d to 2^%d (%.3g to %.3g)", v, lo,
             hi, ldexp(1, lo), ldexp(1, hi));
    return refuse(ctx, w, field, what);
}

/* The largest side of the box of the control points (in double, so that it cannot overflow).
 * The coordinates are finite (checked first), so plain compares: fmin and fmax are calls, and a
 * scene of millions of segments is checked before its build. */
double brt__extent(const brt_curve *c)
{
    double e = 0;
    for (int k = 0; k < 3; ++k) {
        double lo = c->cp[0][k], hi = lo;
        for (int p = 1; p < 4; ++p) {
            const double v = c->cp[p][k];
            lo = v < lo ? v : lo;
            hi = v > hi ? v : hi;
        }
        e = hi - lo > e ? hi - lo : e;
    }
    return e;
}

/* One segment: its control points' coordinates and radii, then its extent. `seg` is the part
 * the extent is reported on ("segment" for a pair's, NULL for a scene's, the item itself). */
static brt_status check_curve(brt_context *ctx, where w, const char *seg, const brt_curve *c)
{
    static const char *const names[4] = {"x", "y", "z", "radius"};
    for (int p = 0; p < 4; ++p) {
        w.point = p;
        for (int k = 0; k < 3; ++k) {
            const brt_status st = check_coord(ctx, &w, names[k], c->cp[p][k]);
            if (st != BRT_OK)
                return st;
        }
        const float rad = c->cp[p][3];
        brt_status st = check_finite(ctx, &w, "radius", rad);
        if (st != BRT_OK)
            return st;
        if (rad < 0) {
            char what[64];
            snprintf(what, sizeof what, "negative (%g)", (double)rad);
            return refuse(ctx, &w, "radius", what);
        }
        st = check_size(ctx, &w, "radius", rad, BRT_RANGE_RADIUS_MIN_LOG2);
        if (st != BRT_OK)
            return st;
    }
    w.point = -1;
    w.part = seg;
    return check_size(ctx, &w, "extent", brt__extent(c), BRT_RANGE_SIZE_MIN_LOG2);
}

/* One ray: its origin, direction (each component, then the length), tmin and tmax. */
static brt_status check_ray(brt_context *ctx, const where *w, const brt_ray *ray)
{
    static const char *const org[3] = {"org_x", "org_y", "org_z"};
    static const char *const dir[3] = {"dir_x", "dir_y", "dir_z"};
    const float o[3] = {ray->org_x, ray->org_y, ray->org_z};
    const float d[3] = {ray->dir_x, ray->dir_y, ray->dir_z};
    for (int k = 0; k < 3; ++k) {
        const brt_status st = check_coord(ctx, w, org[k], o[k]);
        if (st != BRT_OK)
            return st;
    }
    for (int k = 0; k < 3; ++k) {
        const brt_status st = check_finite(ctx, w, dir[k], d[k]);
        if (st != BRT_OK)
            return st;
    }
    const double len = sqrt((double)d[0] * d[0] + (double)d[1] * d[1] + (double)d[2] * d[2]);
    if (len == 0)
        return refuse(ctx, w, "direction", "zero");
    if (len < ldexp(1, -BRT_RANGE_DIR_LOG2) || len > ldexp(1, BRT_RANGE_DIR_LOG2)) {
        char what[128];
        snprintf(what, sizeof what, "%g long, outside the range: 2^%d to 2^%d (%.3g to %.3g)", len,
                 -BRT_RANGE_DIR_LOG2, BRT_RANGE_DIR_LOG2, ldexp(1, -BRT_RANGE_DIR_LOG2),
                 ldexp(1, BRT_RANGE_DIR_LOG2));
        return refuse(ctx, w, "direction", what);
    }
    brt_status st = check_finite(ctx, w, "tmin", ray->tmin);
    if (st != BRT_OK)
        return st;
    if (isnan(ray->tmax))
        return refuse(ctx, w, "tmax", "NaN");
    if (ray->tmax < ray->tmin) {
        char what[96];
        snprintf(what, sizeof what, "%g, below tmin (%g)", (double)ray->tmax, (double)ray->tmin);
        return refuse(ctx, w, "tmax", what);
    }
    return BRT_OK;
}

brt_status brt__validate_pairs(brt_context *ctx, const char *fn, const brt_ray *rays,
                               const brt_curve *curves, uint32_t count)
{
    for (uint32_t i = 0; i < count; ++i) {
        where w = {fn, "pair", i, "ray", -1};
        brt_status st = check_ray(ctx, &w, &rays[i]);
        if (st == BRT_OK)
            st = check_curve(ctx, w, "segment", &curves[i]);
        if (st != BRT_OK)
            return st;
    }
    return BRT_OK;
}

brt_status brt__validate_rays(brt_context *ctx, const char *fn, const brt_ray *rays, uint32_t count)
{
    for (uint32_t i = 0; i < count; ++i) {
        const where w = {fn, "ray", i, NULL, -1};
        const brt_status st = check_ray(ctx, &w, &rays[i]);
        if (st != BRT_OK)
            return st;
    }
    return BRT_OK;
}

brt_status brt__validate_segments(brt_context *ctx, const char *fn, const brt_curve *curves,
                                  uint32_t count)
{
    for (uint32_t i = 0; i < count; ++i) {
        const where w = {fn, "segment", i, NULL, -1};
        const brt_status st = check_curve(ctx, w, NULL, &curves[i]);
        if (st != BRT_OK)
            return st;
    }
    return BRT_OK;
}

brt_status brt__validate_camera(brt_context *ctx, const char *fn, const brt_camera *cam,
                                uint32_t width, uint32_t height)
{
    where w = {fn, "camera", UINT32_MAX, NULL, -1};
    const float o[3] = {cam->org_x, cam->org_y, cam->org_z};
    const float *const vec[3] = {&cam->dir00_x, &cam->du_x, &cam->dv_x};
    static const char *const org[3] = {"org_x", "org_y", "org_z"};
    static const char *const names[3][3] = {{"dir00_x", "dir00_y", "dir00_z"},
                                            {"du_x", "du_y", "du_z"},
                                            {"dv_x", "dv_y", "dv_z"}};
    for (int k = 0; k < 3; ++k) {
        const brt_status st = check_coord(ctx, &w, org[k], o[k]);
        if (st != BRT_OK)
            return st;
    }
    for (int v = 0; v < 3; ++v)
        for (int k = 0; k < 3; ++k) {
            const brt_status st = check_finite(ctx, &w, names[v][k], vec[v][k]);
            if (st != BRT_OK)
                return st;
        }
    if (isnan(cam->tmax))
        return refuse(ctx, &w, "tmax", "NaN");
    if (cam->tmax < 0) {
        char what[64];
        snprintf(what, sizeof what, "%g, below tmin (0)", (double)cam->tmax);
        return refuse(ctx, &w, "tmax", what);
    }
    /* The rays of the four corner pixels, as the kernel makes them (their directions are the
     * extremes of the image's: the rest lie between them); each checked as a ray is. */
    const float fx[2] = {0.5f, (float)width - 0.5f}, fy[2] = {0.5f, (float)height - 0.5f};
    for (int c = 0; c < 4; ++c) {
        const float x = fx[c & 1], y = fy[c >> 1];
        const brt_ray r = {cam->org_x, cam->org_y, cam->org_z, 0.0f,
                           fmaf(y, cam->dv_x, fmaf(x, cam->du_x, cam->dir00_x)),
                           fmaf(y, cam->dv_y, fmaf(x, cam->du_y, cam->dir00_y)),
                           fmaf(y, cam->dv_z, fmaf(x, cam->du_z, cam->dir00_z)), cam->tmax};
        char part[48];
        snprintf(part, sizeof part, "the ray of pixel (%u, %u)", (c & 1) ? width - 1 : 0u,
                 (c >> 1) ? height - 1 : 0u);
        where wr = {fn, "camera", UINT32_MAX, part, -1};
        const brt_status st = check_ray(ctx, &wr, &r);
        if (st != BRT_OK)
            return st;
    }
    return BRT_OK;
}
