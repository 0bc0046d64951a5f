/* bvh_refs.c - the BVH's references (bvh_build.c says why a segment may have several): how
 * many stretches of its parameter range each segment gets, their boxes, and the arrays of
 * references the build starts from. */
#include <math.h>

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
    float r = fmaxf(fmaxf(c->cp[0][3], c->cp[1][3]), fmaxf(c->cp[2][3], c->cp[3][3]));
    for (int k = 0; k < 3; ++k) {
        float lo = c->cp[0][k], hi = c->cp[0][k];
        for (int i = 1; i < 4; ++i) {
            lo = fminf(lo, c->cp[i][k]);
            hi = fmaxf(hi, c->cp[i][k]);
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

/* The box of the stretch [a, b] of the segment: the hull of its own control points grown by
 * their largest radius, which bounds the radius over the stretch. */
static void piece_box(const brt_curve *c, double a, double b, box *out)
{
    double q[4][4];
    brt__piece_points(c, a, b, q);
    const double r = fmax(fmax(q[0][3], q[1][3]), fmax(q[2][3], q[3][3]));
    for (int k = 0; k < 3; ++k) {
        const double lo = fmin(fmin(q[0][k], q[1][k]), fmin(q[2][k], q[3][k]));
        const double hi = fmax(fmax(q[0][k], q[1][k]), fmax(q[2][k], q[3][k]));
        out->lo[k] = widen((float)(lo - r), 0);
        out->hi[k] = widen((float)(hi + r), 1);
    }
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

/* How many stretches segments [begin, end) get (segment_pieces). */
void brt__count_pieces(void *arg, uint32_t begin, uint32_t end)
{
    refs_in *r = arg;
    for (uint32_t i = begin; i < end; ++i)
        r->pieces[i] = (uint8_t)segment_pieces(&r->curves[i]);
}

/* The references of segments [begin, end), a chunk: their boxes, centroids, segments and
 * stretches, and the identity order. */
void brt__make_refs(void *arg, uint32_t begin, uint32_t end)
{
    refs_in *r = arg;
    const uint8_t *pieces = r->pieces;
    for (uint32_t i = begin, j = r->first[begin / PAR_CHUNK]; i < end; ++i) {
        for (uint32_t p = 0; p < pieces[i]; ++p, ++j) {
            if (pieces[i] == 1)
                segment_box(&r->curves[i], &r->boxes[j]);
            else
                piece_box(&r->curves[i], (double)p / pieces[i], (double)(p + 1) / pieces[i],
                          &r->boxes[j]);
            for (int k = 0; k < 3; ++k)
                r->cent[j][k] = 0.5f * (r->boxes[j].lo[k] + r->boxes[j].hi[k]);
            r->ref_seg[j] = i;
            r->ref_piece[j] = (uint8_t)(p | (uint32_t)pieces[i] << 4);
            r->order[j] = j;
        }
    }
}
