/* ref_exact.h - the exact reference for the distance semantics, on the host, in long double
 * (x87 80-bit on x86-64: 64-bit significand). Every accuracy figure in tests/ and clbench is
 * measured against it. Linked into the tests and clbench; not part of libbezierrt. */
#ifndef BRT_REF_EXACT_H
#define BRT_REF_EXACT_H

#include "bezierrt_types.h"

/* One local minimum of the distance from C(t) to the ray's line on [0,1]. */
typedef struct brt_ref_min {
    double t;     /* curve parameter */
    double s;     /* ray parameter of the foot point */
    double dist;  /* distance from C(t) to the ray's line */
    double width; /* interpolated radius at t */
    int counts;   /* 0 for an end point that may not count: its ends bit is clear, and it is no
                     minimum of the strand's that the joint rule gives this segment */
} brt_ref_min;

#define BRT_REF_MAX_MIN 8

typedef struct brt_ref_result {
    int hit;         /* an accepted minimum exists: dist <= width and s in [tmin, tmax] */
    brt_ref_min min; /* hit: the accepted minimum of smallest s; miss: the global minimum */
    int nmin;        /* number of local minima on [0,1], end points included */
    brt_ref_min mins[BRT_REF_MAX_MIN]; /* sorted by t */
    double L;        /* largest distance from the ray origin to a control point */
    double dlen;     /* |d| */
} brt_ref_result;

/* Finds every local minimum of the distance on [0,1] (roots of the quintic D'/2 isolated by the
 * derivative chain and bisected to full precision; an end point counts when the distance grows
 * away from it) and the accepted one. `ends` as for the kernels (BRT_END_T0 | BRT_END_T1).
 * @return 0, or -1 when the ray direction is zero or not finite (out is then a miss). */
int brt_ref_intersect(const brt_ray *ray, const brt_curve *curve, unsigned ends,
                      brt_ref_result *out);

/* The exact distance from C(t) to the ray's line, for scoring a method's t. */
double brt_ref_distance(const brt_ray *ray, const brt_curve *curve, double t);

/* The exact ray parameter of the foot point of C(t). */
double brt_ref_ray_param(const brt_ray *ray, const brt_curve *curve, double t);


/* ---- The surface semantics (issue 7; docs/surface.md): the ray against the thick curve. ----
 * The surface is swept by the circles of radius r(t) centred on C(t) in the planes normal to
 * C'(t), t in [0,1]; a strand's own ends may be capped. A hit is the crossing of that surface
 * of smallest s in [tmin, tmax]. */

/* caps: BRT_CAPS_OPEN, BRT_CAPS_FLAT or BRT_CAPS_SPHERE (bezierrt_types.h). */

typedef struct brt_ref_surface_hit {
    int hit;          /* a crossing with s in [tmin, tmax] */
    double s, t;      /* the ray parameter; the curve parameter of the circle (0 or 1 on a cap) */
    double normal[3]; /* unit, pointing out of the tube */
    int cap;          /* the hit is on an end cap */
    int inside;       /* the ray starts inside: an odd number of crossings before tmin */
    int crossings;    /* crossings of the whole line (s of any sign) found */
} brt_ref_surface_hit;

/* The exact surface hit. The circles a ray can meet are where the distance from C(t) to the ray's
 * line is at most r(t): the intervals between the roots of the sextic D(t) - r(t)^2. On them, the
 * ray meets the sphere of radius r(t) about C(t) at s-(t) <= s+(t), and a point of the circle of
 * t is a root of h(t) = (o + s(t) d - C(t)).C'(t) on either branch: sign changes on a fine
 * sampling of each interval, bisected in long double. Caps are added on the ends `ends` allows.
 * @return 0, or -1 for a zero or non-finite direction (a miss). */
int brt_ref_surface(const brt_ray *ray, const brt_curve *curve, unsigned caps, unsigned ends,
                    brt_ref_surface_hit *out);

#endif
