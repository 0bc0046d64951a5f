/* bvh_frame.c - oriented frames: their axes, the boxes in them, the frames of chords and the
 * binned SAH split in one.
 *
 * A wide node over at most FRAME_REFS references (the lower tree, where neighbouring hairs run
 * alike) gets a frame whose third axis is a mean direction of segments: of all its own, or of one
 * child's (where hairs of two directions cross, the mean of all suits neither), whichever gives
 * its children's boxes the least surface area, when that is at most FRAME_GAIN times the area of
 * their world boxes (both summed). The device then tests the ray, moved into the frame, against
 * those boxes grown by FRAME_PAD * (|o|_1 + base): o the ray's origin, base = |m|_1 + |c|_1 + 2
 * |B|_1 (m the frame's offset, c and B the centre and extent of the node's world box). That covers
 * the rounding of the ray's transform (4 eps (|o|_1 + |m|_1) for the origin, 3 eps |d|_1 a unit of
 * s for the direction, s |d| below |o - c| + 2 |B| inside any box of the node) and of the slab
 * test itself, with room to spare. The binary build below FRAME_REFS references also bins in such
 * a frame, its node's own (brt__frame_split), and keeps that split where its children's boxes are
 * the smaller there. */
#include <math.h>

#include "bvh_internal.h"

/* x and y completing unit z to an orthonormal frame: x the unit vector normal to z in the
 * plane of z and the axis z is least along. */
static void frame_axes(const double z[3], double x[3], double y[3])
{
    const int least = fabs(z[0]) <= fabs(z[1]) && fabs(z[0]) <= fabs(z[2]) ? 0
                      : fabs(z[1]) <= fabs(z[2])                           ? 1
                                                                           : 2;
    for (int a = 0; a < 3; ++a)
        x[a] = -z[least] * z[a];
    x[least] += 1.0;
    const double xl = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    for (int a = 0; a < 3; ++a)
        x[a] /= xl;
    y[0] = z[1] * x[2] - z[2] * x[1];
    y[1] = z[2] * x[0] - z[0] * x[2];
    y[2] = z[0] * x[1] - z[1] * x[0];
}

/* Surface area of the segment's box in its own frame (third axis its chord): its control
 * points' extent along each axis plus twice their largest radius. INFINITY for a closed
 * segment (no chord). */
double brt__own_frame_area(const brt_curve *c)
{
    double ax[3][3], len = 0.0;
    for (int k = 0; k < 3; ++k) {
        ax[2][k] = (double)c->cp[3][k] - c->cp[0][k];
        len += ax[2][k] * ax[2][k];
    }
    len = sqrt(len);
    if (!(len > 0) || !isfinite(len))
        return INFINITY;
    for (int k = 0; k < 3; ++k)
        ax[2][k] /= len;
    frame_axes(ax[2], ax[0], ax[1]);
    const double r = dmax(dmax(c->cp[0][3], c->cp[1][3]), dmax(c->cp[2][3], c->cp[3][3]));
    double e[3];
    for (int k = 0; k < 3; ++k) {
        double lo = INFINITY, hi = -INFINITY;
        for (int j = 0; j < 4; ++j) {
            const double v =
                ax[k][0] * c->cp[j][0] + ax[k][1] * c->cp[j][1] + ax[k][2] * c->cp[j][2];
            lo = dmin(lo, v);
            hi = dmax(hi, v);
        }
        e[k] = hi - lo + 2 * r;
    }
    return 2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0]);
}

/* Grows [lo, hi] by the box in frame f of one reference: the stretch `code` (index | pieces <<
 * 4) of segment c, in double from the exact floats of the frame. A stretch's tube lies in the
 * hull of its control points grown by their largest radius (times a hair more than the rows'
 * norms). */
static void ref_frame_grow(const brt_curve *c, uint32_t code, const frame *f, double lo[3],
                           double hi[3])
{
    double q[4][4];
    brt__stretch_points(c, code & 15u, code >> 4, q);
    const double r = dmax(dmax(q[0][3], q[1][3]), dmax(q[2][3], q[3][3])) * (1.0 + 1e-6);
    for (int a = 0; a < 3; ++a) {
        for (int j = 0; j < 4; ++j) {
            const double v = (double)f->m[a][0] * q[j][0] + (double)f->m[a][1] * q[j][1] +
                             (double)f->m[a][2] * q[j][2] + (double)f->m[a][3];
            lo[a] = v - r < lo[a] ? v - r : lo[a]; /* finite: plain compares (see box_grow) */
            hi[a] = v + r > hi[a] ? v + r : hi[a];
        }
    }
}

/* The box in frame f of binary node i's references, rounded outwards. */
void brt__frame_box(const brt__bvh *b, const brt_curve *curves, uint32_t i, const frame *f,
                    box *out)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t k = b->range[2 * i]; k < b->range[2 * i + 1]; ++k)
        ref_frame_grow(&curves[b->pre_seg[k]], b->pre_piece[k], f, lo, hi);
    for (int a = 0; a < 3; ++a) {
        out->lo[a] = widen(nextafterf((float)lo[a], -INFINITY), 0);
        out->hi[a] = widen(nextafterf((float)hi[a], INFINITY), 1);
    }
}

/* Adds direction d to z, turned to agree with the sum so far. */
static void dir_add(const double d[3], double z[3])
{
    const double sgn = d[0] * z[0] + d[1] * z[1] + d[2] * z[2] < 0 ? -1.0 : 1.0;
    for (int a = 0; a < 3; ++a)
        z[a] += sgn * d[a];
}

/* Adds segment c's chord to z (dir_add). */
static void chord_add(const brt_curve *c, double z[3])
{
    double d[3];
    for (int a = 0; a < 3; ++a)
        d[a] = (double)c->cp[3][a] - c->cp[0][a];
    dir_add(d, z);
}

/* The best split of `count` references whose boxes in a frame are fbox, their centroids fcent,
 * on nb bins an axis: the centroids' bounds in *fcb, the boxes' union's area in *farea. */
static split frame_boxes_split(const box *fbox, float (*fcent)[3], uint32_t count, int nb,
                               box *fcb, double *farea)
{
    box fbounds;
    box_empty(&fbounds);
    box_empty(fcb);
    for (uint32_t i = 0; i < count; ++i) {
        box_grow(&fbounds, &fbox[i]);
        const box c = {{fcent[i][0], fcent[i][1], fcent[i][2]},
                       {fcent[i][0], fcent[i][1], fcent[i][2]}};
        box_grow(fcb, &c);
    }
    *farea = box_area(&fbounds);
    return brt__sah_split(fbox, fcent, NULL, count, fcb, nb);
}

/* The frame whose third axis is the direction of zs and whose origin is the centre of box bb
 * (the axes rounded to float, m from them). 0 where zs is zero or not finite. */
static int frame_make(const double zs[3], const box *bb, frame *f)
{
    const double len = sqrt(zs[0] * zs[0] + zs[1] * zs[1] + zs[2] * zs[2]);
    if (!(len > 0) || !isfinite(len))
        return 0;
    const double z[3] = {zs[0] / len, zs[1] / len, zs[2] / len};
    double x[3], y[3];
    frame_axes(z, x, y);
    const double *axes[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
        double m = 0.0;
        for (int k = 0; k < 3; ++k) {
            f->m[a][k] = (float)axes[a][k];
            m -= (double)f->m[a][k] * 0.5 * ((double)bb->lo[k] + bb->hi[k]);
        }
        f->m[a][3] = (float)m;
    }
    return 1;
}

/* A candidate frame: third axis the mean of binary node j's references' segment chords,
 * origin the centre of box bb. 0 where they have none. */
int brt__chords_frame(const brt__bvh *b, const brt_curve *curves, uint32_t j, const box *bb,
                      frame *f)
{
    double z[3] = {0, 0, 0};
    for (uint32_t k = b->range[2 * j]; k < b->range[2 * j + 1]; ++k)
        chord_add(&curves[b->pre_seg[k]], z);
    return frame_make(z, bb, f);
}

/* The best split of references ix[0..count) (segments ref_seg, stretches ref_piece) in the
 * frame of their chords about world box bounds: their boxes and centroids there in fbox and
 * fcent, the centroids' bounds in *fcb, the union's area in *farea. Axis -1 without a frame. */
split brt__frame_split(const brt_curve *curves, const uint32_t *ref_seg, const uint8_t *ref_piece,
                       const uint32_t *ix, uint32_t count, const box *bounds, box *fbox,
                       float (*fcent)[3], box *fcb, double *farea)
{
    const split none = {-1, 0, INFINITY, BINS};
    *farea = 0.0;
    double z[3] = {0, 0, 0};
    for (uint32_t i = 0; i < count; ++i)
        chord_add(&curves[ref_seg[ix[i]]], z);
    frame f;
    if (!frame_make(z, bounds, &f))
        return none;
    for (uint32_t i = 0; i < count; ++i) {
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        ref_frame_grow(&curves[ref_seg[ix[i]]], ref_piece[ix[i]], &f, lo, hi);
        for (int k = 0; k < 3; ++k) {
            fbox[i].lo[k] = (float)lo[k];
            fbox[i].hi[k] = (float)hi[k];
            fcent[i][k] = (float)(0.5 * (lo[k] + hi[k]));
        }
    }
    return frame_boxes_split(fbox, fcent, count, BINS, fcb, farea);
}

/* Adds chord d to z, turned to agree with the sum so far (chord_add's rule, from floats). */
static void pts_chord_add(const float d[3], double z[3])
{
    const double dd[3] = {d[0], d[1], d[2]};
    dir_add(dd, z);
}

int brt__pts_chords_dir(const ref_pts *pts, uint32_t k0, uint32_t k1, uint32_t step, double z[3])
{
    z[0] = z[1] = z[2] = 0.0;
    for (uint32_t k = k0; k < k1; k += step)
        pts_chord_add(pts[k].chord, z);
    const double len = sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
    if (!(len > 0) || !isfinite(len))
        return 0;
    for (int a = 0; a < 3; ++a)
        z[a] /= len;
    return 1;
}

int brt__frame_from_dir(const double z[3], const box *bb, frame *f)
{
    return frame_make(z, bb, f);
}

split brt__frame_split_pts(const ref_pts *pts, const uint32_t *ix, uint32_t count,
                           const box *bounds, box *fbox, float (*fcent)[3], box *fcb,
                           double *farea)
{
    const split none = {-1, 0, INFINITY, BINS};
    *farea = 0.0;
    /* The frame's direction from at most 64 of the chords, evenly strided. */
    double z[3] = {0, 0, 0};
    const uint32_t step = (count + 63) / 64;
    for (uint32_t i = 0; i < count; i += step)
        pts_chord_add(pts[ix[i]].chord, z);
    frame f;
    if (!frame_make(z, bounds, &f))
        return none;
    for (uint32_t i = 0; i < count; ++i) {
        box_empty(&fbox[i]);
        ref_pts_grow(&pts[ix[i]], &f, fbox[i].lo, fbox[i].hi);
        for (int k = 0; k < 3; ++k)
            fcent[i][k] = 0.5f * (fbox[i].lo[k] + fbox[i].hi[k]);
    }
    return frame_boxes_split(fbox, fcent, count, brt__bins_for(count), fcb, farea);
}

/* The float box of binary node i's references in frame f, from their float points, grown by a
 * bound on every rounding between it and the exact box of the exact stretches: the points'
 * rounding to float (u |p| each), the float dot products and sums (4 u of the terms' magnitudes),
 * the radius's and the bounds' own rounding (u each), u = 2^-24. With |x|, |y|, |z| at most the
 * node's world box's magnitudes and r at most its largest radius, 8 u (sum |M_ak| |c_k| + |m_a| +
 * r) covers them all with room; the radius is also grown by 1e-6 of itself as ref_frame_grow's. */
void brt__frame_box_pts(const brt__bvh *b, uint32_t i, const frame *f, box *out)
{
    const brt_bvh_node *nd = &b->nodes[i];
    const double mag[3] = {dmax(fabs(nd->min_x), fabs(nd->max_x)),
                           dmax(fabs(nd->min_y), fabs(nd->max_y)),
                           dmax(fabs(nd->min_z), fabs(nd->max_z))};
    float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    float rmax = 0.0f;
    const ref_pts *pts = b->pre_pts;
    for (uint32_t k = b->range[2 * i]; k < b->range[2 * i + 1]; ++k) {
        ref_pts_grow(&pts[k], f, lo, hi);
        rmax = fmaxf_(rmax, pts[k].r);
    }
    const double r = (double)rmax * (1.0 + 1e-6), u = 0x1p-24;
    for (int a = 0; a < 3; ++a) {
        const double s = fabs((double)f->m[a][0]) * mag[0] + fabs((double)f->m[a][1]) * mag[1] +
                         fabs((double)f->m[a][2]) * mag[2] + fabs((double)f->m[a][3]) + r;
        /* widen's 8 eps of the value also covers rounding the sum to float (half an ulp). */
        const double pad = 8 * u * s + r * 1e-6;
        out->lo[a] = widen((float)(lo[a] - pad), 0);
        out->hi[a] = widen((float)(hi[a] + pad), 1);
    }
}

double brt__pair_frame_cost(const ref_pts *a, const ref_pts *b, const box *bounds)
{
    double z[3] = {0, 0, 0};
    pts_chord_add(a->chord, z);
    pts_chord_add(b->chord, z);
    frame f;
    if (!frame_make(z, bounds, &f))
        return INFINITY;
    box fa, fb, fu;
    box_empty(&fa);
    box_empty(&fb);
    ref_pts_grow(a, &f, fa.lo, fa.hi);
    ref_pts_grow(b, &f, fb.lo, fb.hi);
    fu = fa;
    box_grow(&fu, &fb);
    const double au = box_area(&fu);
    return au > 0 ? (box_area(&fa) + box_area(&fb)) / au : INFINITY;
}
