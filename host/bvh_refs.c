/* bvh_refs.c - the BVH's references (bvh_build.c says why a segment may have several): how
 * many stretches of its parameter range each segment gets, their boxes, and the arrays of
 * references the build starts from. */
#include <math.h>
#include <string.h>

#include "bvh_internal.h"

/* Most references a segment gets (1, 2 or 4 stretches of its parameter range), and the
 * surface-area gain a finer cut must bring: its boxes' total area below SPLIT_GAIN times the
 * coarser cut's. A segment whose box in its own frame (third axis its chord) has at most
 * OWN_FRAME_GAIN times the area of the cut kept stays whole: an oriented node about it and its
 * neighbours bounds it as tightly as the pieces would (straight short hairs: fur). */
#define MAX_PIECES 4
#define SPLIT_GAIN 0.7
#define OWN_FRAME_GAIN 0.5

/* The segment's box: the control points' hull grown by its largest radius. */
static void segment_box(const brt_curve *c, box *b)
{
    float r = fmaxf_(fmaxf_(c->cp[0][3], c->cp[1][3]), fmaxf_(c->cp[2][3], c->cp[3][3]));
    for (int k = 0; k < 3; ++k) {
        float lo = c->cp[0][k], hi = c->cp[0][k];
        for (int i = 1; i < 4; ++i) {
            lo = fminf_(lo, c->cp[i][k]);
            hi = fmaxf_(hi, c->cp[i][k]);
        }
        b->lo[k] = widen(lo - r, 0);
        b->hi[k] = widen(hi + r, 1);
    }
}

/* The Bezier control points (x, y, z, r) of the stretch [a, b] of the segment, from its end
 * points and tangents (exact for a cubic; in double). */
void brt__piece_points(const brt_curve *c, double a, double b, double q[4][4])
{
    const double ts[2] = {a, b};
    for (int e = 0; e < 2; ++e) {
        const double t = ts[e], u = 1.0 - t;
        for (int k = 0; k < 4; ++k) {
            const double p0 = c->cp[0][k], p1 = c->cp[1][k], p2 = c->cp[2][k], p3 = c->cp[3][k];
            const double p =
                u * u * u * p0 + 3 * u * u * t * p1 + 3 * u * t * t * p2 + t * t * t * p3;
            const double d = 3 * (u * u * (p1 - p0) + 2 * u * t * (p2 - p1) + t * t * (p3 - p2));
            q[3 * e][k] = p;
            q[e ? 2 : 1][k] = p + (e ? -1 : 1) * (b - a) / 3 * d;
        }
    }
}

void brt__stretch_points(const brt_curve *c, uint32_t p, uint32_t pieces, double q[4][4])
{
    if (pieces == 1) {
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k)
                q[j][k] = c->cp[j][k];
    } else {
        brt__piece_points(c, (double)p / pieces, (double)(p + 1) / pieces, q);
    }
}

/* The box of the stretch [a, b] of the segment: the hull of its own control points grown by
 * their largest radius, which bounds the radius over the stretch. */
static void points_box(double q[4][4], box *out)
{
    const double r = dmax(dmax(q[0][3], q[1][3]), dmax(q[2][3], q[3][3]));
    for (int k = 0; k < 3; ++k) {
        const double lo = dmin(dmin(q[0][k], q[1][k]), dmin(q[2][k], q[3][k]));
        const double hi = dmax(dmax(q[0][k], q[1][k]), dmax(q[2][k], q[3][k]));
        out->lo[k] = widen((float)(lo - r), 0);
        out->hi[k] = widen((float)(hi + r), 1);
    }
}

static void piece_box(const brt_curve *c, double a, double b, box *out)
{
    double q[4][4];
    brt__piece_points(c, a, b, q);
    points_box(q, out);
}

/* How many references the segment gets: the finest cut (1, 2, 4 .. MAX_PIECES equal stretches)
 * whose boxes' total area is below SPLIT_GAIN times that of the coarser cut kept before it;
 * one where its own frame's box beats that cut by OWN_FRAME_GAIN. */
static uint32_t segment_pieces(const brt_curve *c)
{
    box b;
    segment_box(c, &b);
    double kept = box_area(&b);
    uint32_t pieces = 1;
    for (uint32_t k = 2; k <= MAX_PIECES; k *= 2) {
        double sum = 0.0;
        for (uint32_t j = 0; j < k; ++j) {
            piece_box(c, (double)j / k, (double)(j + 1) / k, &b);
            sum += box_area(&b);
        }
        if (sum < SPLIT_GAIN * kept) {
            kept = sum;
            pieces = k;
        }
    }
    return pieces > 1 && brt__own_frame_area(c) <= OWN_FRAME_GAIN * kept ? 1 : pieces;
}

static void points_ref(const brt_curve *c, double q[4][4], ref_pts *out);

/* The float points of stretch p of `pieces` of segment c, for the faster levels' heuristics. */
static void ref_points(const brt_curve *c, uint32_t p, uint32_t pieces, ref_pts *out)
{
    double q[4][4];
    brt__stretch_points(c, p, pieces, q);
    points_ref(c, q, out);
}

/* The float points of a stretch of segment c whose control points are q. */
static void points_ref(const brt_curve *c, double q[4][4], ref_pts *out)
{
    for (int j = 0; j < 4; ++j) {
        out->x[j] = (float)q[j][0];
        out->y[j] = (float)q[j][1];
        out->z[j] = (float)q[j][2];
    }
    out->r = (float)dmax(dmax(q[0][3], q[1][3]), dmax(q[2][3], q[3][3]));
    for (int k = 0; k < 3; ++k)
        out->chord[k] = c->cp[3][k] - c->cp[0][k];
}

/* The halves of cubic Bezier control points p (x, y, z, r), by de Casteljau's construction. */
static void bezier_halves(double p[4][4], double l[4][4], double h[4][4])
{
    for (int k = 0; k < 4; ++k) {
        const double a = 0.5 * (p[0][k] + p[1][k]), b = 0.5 * (p[1][k] + p[2][k]);
        const double c = 0.5 * (p[2][k] + p[3][k]);
        const double d = 0.5 * (a + b), e = 0.5 * (b + c), m = 0.5 * (d + e);
        l[0][k] = p[0][k];
        l[1][k] = a;
        l[2][k] = d;
        l[3][k] = m;
        h[0][k] = m;
        h[1][k] = e;
        h[2][k] = c;
        h[3][k] = p[3][k];
    }
}

/* The area of the box of control points q grown by their largest radius, widened as piece_box's
 * is. */
static double points_area(double q[4][4])
{
    const double r = dmax(dmax(q[0][3], q[1][3]), dmax(q[2][3], q[3][3]));
    box b;
    for (int k = 0; k < 3; ++k) {
        b.lo[k] = widen((float)(dmin(dmin(q[0][k], q[1][k]), dmin(q[2][k], q[3][k])) - r), 0);
        b.hi[k] = widen((float)(dmax(dmax(q[0][k], q[1][k]), dmax(q[2][k], q[3][k])) + r), 1);
    }
    return box_area(&b);
}

/* segment_pieces' rule with the stretches made by halving (medium quality): the same cut but
 * where an area lies within rounding of a threshold (halving rounds otherwise than evaluating
 * the curve at the stretch's ends). */
static uint32_t segment_pieces_halving(const brt_curve *c)
{
    box b;
    segment_box(c, &b);
    double kept = box_area(&b);
    uint32_t pieces = 1;
    double p[4][4], h[2][4][4], q[4][4][4];
    for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 4; ++k)
            p[j][k] = c->cp[j][k];
    bezier_halves(p, h[0], h[1]);
    const double two = points_area(h[0]) + points_area(h[1]);
    if (two < SPLIT_GAIN * kept) {
        kept = two;
        pieces = 2;
    }
    bezier_halves(h[0], q[0], q[1]);
    bezier_halves(h[1], q[2], q[3]);
    const double four = points_area(q[0]) + points_area(q[1]) + points_area(q[2]) +
                        points_area(q[3]);
    if (four < SPLIT_GAIN * kept) {
        kept = four;
        pieces = 4;
    }
    return pieces > 1 && brt__own_frame_area(c) <= OWN_FRAME_GAIN * kept ? 1 : pieces;
}

/* How many stretches segments [begin, end) get (segment_pieces; by halving at medium quality,
 * r->halving). */
void brt__count_pieces(void *arg, uint32_t begin, uint32_t end)
{
    refs_in *r = arg;
    for (uint32_t i = begin; i < end; ++i)
        r->pieces[i] = (uint8_t)(r->halving ? segment_pieces_halving(&r->curves[i])
                                        : segment_pieces(&r->curves[i]));
}

/* The references of segments [begin, end), a chunk: their boxes, centroids, segments and
 * stretches, and the identity order. */
void brt__make_refs(void *arg, uint32_t begin, uint32_t end)
{
    refs_in *r = arg;
    const uint8_t *pieces = r->pieces;
    for (uint32_t i = begin, j = r->first[begin / PAR_CHUNK]; i < end; ++i) {
        if (r->halving && pieces[i] > 1) {
            /* Medium: the stretches by halving, each made once for its box and its points. */
            double q[4][4][4], h[2][4][4];
            for (int a = 0; a < 4; ++a)
                for (int k = 0; k < 4; ++k)
                    q[0][a][k] = r->curves[i].cp[a][k];
            bezier_halves(q[0], h[0], h[1]);
            if (pieces[i] == 2) {
                memcpy(q[0], h[0], sizeof q[0]);
                memcpy(q[1], h[1], sizeof q[1]);
            } else {
                bezier_halves(h[0], q[0], q[1]);
                bezier_halves(h[1], q[2], q[3]);
            }
            for (uint32_t p = 0; p < pieces[i]; ++p, ++j) {
                points_box(q[p], &r->boxes[j]);
                for (int k = 0; k < 3; ++k)
                    r->cent[j][k] = 0.5f * (r->boxes[j].lo[k] + r->boxes[j].hi[k]);
                points_ref(&r->curves[i], q[p], &r->pts[j]);
                r->ref_seg[j] = i;
                r->ref_piece[j] = (uint8_t)(p | (uint32_t)pieces[i] << 4);
                r->order[j] = j;
            }
            continue;
        }
        for (uint32_t p = 0; p < pieces[i]; ++p, ++j) {
            if (pieces[i] == 1)
                segment_box(&r->curves[i], &r->boxes[j]);
            else
                piece_box(&r->curves[i], (double)p / pieces[i], (double)(p + 1) / pieces[i],
                          &r->boxes[j]);
            for (int k = 0; k < 3; ++k)
                r->cent[j][k] = 0.5f * (r->boxes[j].lo[k] + r->boxes[j].hi[k]);
            if (r->pts)
                ref_points(&r->curves[i], p, pieces[i], &r->pts[j]);
            r->ref_seg[j] = i;
            r->ref_piece[j] = (uint8_t)(p | (uint32_t)pieces[i] << 4);
            r->order[j] = j;
        }
    }
}
