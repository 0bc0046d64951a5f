/* test_split_roots.c - issue 30, item 3: no root lost on a split. budan isolates the roots of
 * F = D'/2 (D the squared distance from C(t) to the ray's line) by halving parameter intervals
 * (docs/algorithm.md, "budan", step 6). Two faults of that mechanism lost minima:
 * - a minimum lying exactly on a split point m (F(m) == 0): each half saw the sign change at
 *   its own end, and neither refined it;
 * - a piece still holding two or more sign variations at the depth cap was dropped, even when
 *   it held the nearest minimum.
 * The pairs here are of that class:
 * - in_plane: planar segments whose F vanishes exactly at t = 1/4, 1/2 or 3/4 (mirror-symmetric
 *   arcs, cusps and loops, asymmetric arcs and S-curves with a horizontal tangent there), or at
 *   t = k/8 where the ray passes through C(t); the ray in their plane along the chord axis.
 *   Every coordinate is a short dyadic number, and the placement (axes permuted, signs
 *   flipped, a power-of-two scale 2^-10..2^10, a dyadic shift, a power-of-two direction
 *   length) keeps it exact in float32, so the kernel's frame is exact and F(m) is an exact
 *   zero;
 * - across: rays perpendicular to mirror-symmetric arcs through their axis, and across exactly
 *   straight segments at t = k/8, placed the same way;
 * - rotated: both of the above turned by a random rotation, scaled by 10^-3..10^3 and rounded
 *   to float32 (F(m) is then a rounding-sized value of either sign);
 * - close_minima: grazing rays along the osculating plane at S-curve inflections, loop tips and
 *   random curve points, offset across the tangent: two minima a short parameter apart, or a
 *   near-double root of F (pieces that keep two variations down to the cap).
 * tmax is open, or just before or beyond the aimed point. budan runs three times: with its
 * default depth cap, and with the cap forced to 2 and to 1 (-DBRT_BUDAN_MAX_DEPTH), so that
 * pieces reach the cap while they still hold roots. Asserted against the exact reference
 * (support/ref_exact.h), at each cap, the bounds of tests/test_budan.c: no wrong hit, miss or
 * farther minimum outside the float32 band (two minima at one ray parameter within the band
 * of the ray's interval, as at a self-crossing of the curve on the ray, count with the band:
 * which is nearer is undecidable), |t - t*| <= 1e-4, and on the minima off the
 * centreline a distance error mean <= 1e-6 and max <= 1e-4 of the radius. On the centreline
 * (a ray through it, as in-plane rays are at every crossing) the distance error is of the
 * first order in t, set by float32's resolution of the root alone: there t is the measure.
 * Two kinds of minima are held to what float32 can decide of them instead: flat ones (the ray
 * along a level tangent: D ~ (t - t*)^4, so t is good to about u^(1/3), and, rounded, the one
 * minimum becomes a cluster of three within rounding) must agree in hit or miss and have a
 * distance error <= 1e-4 on any minimum of the cluster; and a pair whose decision hangs on the
 * rounding of F (a double root of F, a stationary inflection of D that rounding turns into a
 * close pair of roots or none; F vanishing at a curve end) is kept only where F vanishes
 * exactly (an exact placement; for a double root, at a short dyadic t) and drawn again
 * elsewhere.
 * The baselines, as tests/test_stability.c explains them: linear's designed distance error
 * (<= 8 eps where its depth formula applies), and no false miss within w - 8 eps off the curve
 * ends for rays that do not run along the curve with an open interval; uniform's exact
 * hit/miss on exactly straight segments of constant radius. Neither applies to a ray in the
 * curve's plane for linear (its chords are taken in the projection across the ray, a line
 * there); those and all other failures are printed as findings.
 * phantom answers the surface semantics, and the class applies to it as well: it runs its
 * passes per piece of [0, 1] (BRT_PHANTOM_PIECES, boundaries at t = k/4), and the rays across
 * the symmetric arcs cross the surface on the circle of t = 1/2, a piece boundary. On the rays
 * across it is held to test_stability.c's bounds. Rays along a tangent (in the plane, or the
 * close minima's grazing rays) are phantom's grazing case, which test_stability.c bounds on
 * its own pairs, and a cusp has no circle at C'(t) = 0 (the reference takes the whole sphere
 * there): phantom's rows for those are findings.
 * BRT_TEST_SEED replays. */
#include <math.h>

#include "bezierrt.h"
#include "ref_exact.h"
#include "score.h"
#include "score_surface.h"
#include "test_common.h"
#include "test_vec3.h"

#define N_PAIRS 480
#define PI 3.14159265358979323846

/* budan's depth caps under test: the default and two forced ones, a context each. */
#define N_CAPS 3
static const char *const cap_options[N_CAPS] = {NULL, "-DBRT_BUDAN_MAX_DEPTH=2",
                                                "-DBRT_BUDAN_MAX_DEPTH=1"};
static const char *const cap_names[N_CAPS] = {"budan", "budan/2", "budan/1"};

static double comp(vec3 a, int i)
{
    return i == 0 ? a.x : i == 1 ? a.y : a.z;
}

static unsigned long long rng;
static double rnd(void)
{
    return test_rand(&rng);
}
static double urange(double lo, double hi)
{
    return lo + (hi - lo) * rnd();
}
/* An integer in [lo, hi]. */
static int irange(int lo, int hi)
{
    int v = lo + (int)(rnd() * (hi - lo + 1));
    return v > hi ? hi : v;
}
static vec3 rnd_unit(void)
{
    return test_rnd_unit(rnd);
}
static vec3 bezier_dd(const vec3 P[4], double t)
{
    vec3 a = add(sub(P[2], mul(P[1], 2)), P[0]), b = add(sub(P[3], mul(P[2], 2)), P[1]);
    return add(mul(a, 6 * (1 - t)), mul(b, 6 * t));
}

/* One pair before it is placed: the segment and the ray in the shape's own frame, the aimed
 * point (tmax is set from its foot point after placement), and what the baselines' checks
 * need to know of it. */
typedef struct pair_spec {
    vec3 P[4];
    double r[4];
    vec3 o, d, aim;
    double tmax_rel;    /* INFINITY, or tmax as a multiple of the aimed point's ray parameter */
    int grazing;        /* the ray runs along the curve's tangent somewhere */
    int in_plane;       /* the ray lies in the curve's plane */
    int cusp;           /* C'(1/2) = 0: the swept surface has no circle there */
    int straight;       /* exactly straight with a constant radius: uniform's exact case */
    int flat;           /* the minimum is of fourth order (D ~ (t - t*)^4): t is ill-conditioned */
    double double_root; /* where F has a double root (a stationary inflection of D), else -1 */
    int end_level;      /* F vanishes at a curve end (the ray along the end's tangent) */
    const char *shape;  /* for the messages */
} pair_spec;

/* A short dyadic number k/4 with k in [lo, hi]: exact in float32 at any power-of-two scale. */
static double quarter(int lo, int hi)
{
    return irange(lo, hi) / 4.0;
}

static void constant_or_tapered(pair_spec *p, double r)
{
    const int tapered = irange(0, 3) == 0;
    for (int i = 0; i < 4; ++i)
        p->r[i] = tapered ? r * (8 - i) / 8 : r;
}

/* The open interval in most pairs; else tmax within 1/8..1/128 before or beyond the aimed
 * point (dyadic factors, so the bound itself is no rounding). */
static double rnd_tmax_rel(void)
{
    if (irange(0, 3) != 0)
        return INFINITY;
    return 1 + (irange(0, 1) ? 1 : -1) * ldexp(1, -irange(3, 7));
}

/* Where the quadratic with Bernstein coefficients d0, d1, d2 (a coordinate's derivative, over
 * 3) has a double root in (0, 1), else -1. Exact for dyadic input. F = D'/2 has a double root
 * there too: D has a stationary inflection, no minimum. */
static double double_critical(double d0, double d1, double d2)
{
    const double den = d0 - 2 * d1 + d2;
    if (d1 * d1 != d0 * d2 || den == 0)
        return -1;
    const double t = (d0 - d1) / den;
    return t > 0 && t < 1 ? t : -1;
}

/* Whether the pair decides a minimum on F's rounding once rounded, so that no float32 method
 * can call it: a double root of F (double_critical), which rounding turns into a close pair of
 * roots or none, or F vanishing at a curve end, whose being a minimum then hangs on F's sign
 * there. Exactly placed, F and its derivatives vanish exactly where they do, and budan sees
 * the order: that is kept, but for a double root off the short dyadic parameters (F is
 * rounded beside it). */
static int rounding_decides(const pair_spec *p, int exact)
{
    if (p->double_root > 0 && !(exact && p->double_root * 8 == floor(p->double_root * 8)))
        return 1;
    return p->end_level && !exact;
}

/* Whether the line y = y0 is a level tangent of the planar segment (y' = 0 and y = y0 at one
 * t): D = (y - y0)^2 then grows like (t - t*)^4 there. */
static int level_tangent(const vec3 P[4], double y0)
{
    const double d0 = P[1].y - P[0].y, d1 = P[2].y - P[1].y, d2 = P[3].y - P[2].y;
    const double a = d0 - 2 * d1 + d2, b = 2 * (d1 - d0), c = d0; /* y'/3 = a t^2 + b t + c */
    double t[2];
    int n = 0;
    if (a == 0) {
        if (b != 0)
            t[n++] = -c / b;
    } else if (b * b - 4 * a * c >= 0) {
        const double q = -0.5 * (b + copysign(sqrt(b * b - 4 * a * c), b));
        t[n++] = q / a;
        if (q != 0)
            t[n++] = c / q;
    }
    for (int i = 0; i < n; ++i)
        if (t[i] >= 0 && t[i] <= 1 && fabs(bezier(P, t[i]).y - y0) <= 1e-12 * (1 + fabs(y0)))
            return 1;
    return 0;
}

/* A mirror-symmetric arc (a > 0), cusp (a = -1) or loop (a < -1) in the xy plane:
 * x(1/2) = 0 and y'(1/2) = 0; returns a. */
static double symmetric_arc(vec3 P[4])
{
    static const double as[] = {-1.5, -1.25, -1, 0.25, 0.5, 0.75};
    static const double bs[] = {0.5, 0.75, 1, 1.5};
    const double a = as[irange(0, 5)], b = bs[irange(0, 3)];
    P[0] = v3(-1, 0, 0);
    P[1] = v3(-a, b, 0);
    P[2] = v3(a, b, 0);
    P[3] = v3(1, 0, 0);
    return a;
}

/* A planar segment with y'(m) = 0 at m = 1/4, 1/2 or 3/4, not symmetric: y0 = 0 and y1, y2
 * drawn, y3 solved from (y1 - y0)(1 - m)^2 + 2 (y2 - y1) m (1 - m) + (y3 - y2) m^2 = 0 (for
 * m = 3/4 the segment for 1/4 is reversed). Dyadic throughout. */
static double tangent_level_shape(vec3 P[4])
{
    const int k = irange(1, 3);
    const double m = k == 2 ? 0.5 : 0.25;
    for (;;) {
        const double y1 = quarter(-6, 6), y2 = quarter(-6, 6);
        const double y3 = y2 - (y1 * (1 - m) * (1 - m) + 2 * (y2 - y1) * m * (1 - m)) / (m * m);
        if (y1 == 0 || fabs(y3) > 3)
            continue;
        const vec3 Q[4] = {v3(-1, 0, 0), v3(quarter(-6, 6), y1, 0), v3(quarter(-6, 6), y2, 0),
                           v3(1, y3, 0)};
        for (int i = 0; i < 4; ++i)
            P[i] = k == 3 ? Q[3 - i] : Q[i];
        return k == 3 ? 0.75 : m;
    }
}

/* In the plane: F vanishes exactly at a dyadic m. The ray runs along +-x at height y(m) + delta
 * (a horizontal tangent at m: the minimum at m, or a maximum for a ray below an arch), or
 * through C(m) itself on a random dyadic shape (a crossing: D(m) = 0). */
static void gen_in_plane(pair_spec *p)
{
    double m, delta;
    const int kind = irange(0, 2);
    const double r = ldexp(1, -irange(3, 6));
    static const char *const shapes[3] = {"symmetric arc", "level tangent", "through C(m)"};
    p->shape = shapes[kind];
    double a = 0;
    if (kind == 0) {
        a = symmetric_arc(p->P);
        m = 0.5;
    } else if (kind == 1) {
        m = tangent_level_shape(p->P);
    } else {
        for (int i = 0; i < 4; ++i)
            p->P[i] = v3(quarter(-8, 8), quarter(-8, 8), 0);
        m = irange(1, 7) / 8.0;
    }
    delta = kind == 2 ? 0 : r * irange(-12, 12) / 8;
    /* F = (y - y0) y' in the plane. */
    p->flat = level_tangent(p->P, bezier(p->P, m).y + delta);
    p->double_root =
        double_critical(p->P[1].y - p->P[0].y, p->P[2].y - p->P[1].y, p->P[3].y - p->P[2].y);
    p->end_level = p->P[1].y == p->P[0].y || p->P[3].y == p->P[2].y;
    constant_or_tapered(p, r);
    const double sgn = irange(0, 1) ? 1 : -1;
    p->aim = add(bezier(p->P, m), v3(0, delta, 0));
    p->d = v3(sgn, 0, 0);
    p->o = sub(p->aim, mul(p->d, quarter(12, 32)));
    p->tmax_rel = rnd_tmax_rel();
    p->grazing = p->in_plane = 1;
    p->cusp = kind == 0 && a == -1;
    p->straight = 0;
}

/* Across: perpendicular to a mirror-symmetric arc's plane through its axis (F(1/2) = 0 by
 * symmetry), or across an exactly straight segment at x(m), m = k/8, with a non-uniform speed
 * (F(m) = 0 there). */
static void gen_across(pair_spec *p)
{
    const double r = ldexp(1, -irange(3, 6));
    double delta = r * irange(-12, 12) / 8;
    vec3 n; /* the ray's direction */
    p->flat = p->cusp = p->end_level = 0;
    p->double_root = -1;
    if (irange(0, 1)) {
        const double a = symmetric_arc(p->P);
        /* Below a loop's apex by more than its (small) radius of curvature, the distance has two
         * mirror minima at the same ray parameter: which is nearer is undecidable. */
        if (a < 0)
            delta = fabs(delta);
        p->cusp = a == -1;
        p->flat = p->cusp && delta == 0; /* D ~ (t - 1/2)^4 */
        constant_or_tapered(p, r);
        p->aim = add(bezier(p->P, 0.5), v3(0, delta, 0));
        n = v3(0, 0, 1);
        p->straight = 0;
        p->shape = "symmetric arc";
    } else {
        const double x1 = quarter(-3, 3), x2 = quarter((int)(4 * x1), 3);
        const double m = irange(1, 7) / 8.0;
        p->P[0] = v3(-1, 0, 0);
        p->P[1] = v3(x1, 0, 0);
        p->P[2] = v3(x2, 0, 0);
        p->P[3] = v3(1, 0, 0);
        for (int i = 0; i < 4; ++i)
            p->r[i] = r;
        const int along_z = irange(0, 1);
        n = along_z ? v3(0, 0, 1) : v3(0, 1, 0);
        p->aim = add(bezier(p->P, m), along_z ? v3(0, delta, 0) : v3(0, 0, delta));
        p->straight = 1;
        p->shape = "straight";
        p->double_root = double_critical(x1 + 1, x2 - x1, 1 - x2); /* F = (x - x0) x' */
    }
    p->d = irange(0, 1) ? n : mul(n, -1);
    p->o = sub(p->aim, mul(p->d, quarter(12, 32)));
    p->tmax_rel = rnd_tmax_rel();
    p->grazing = p->in_plane = 0;
}

/* Two close minima: a ray nearly along the tangent at t0, tilted by 1e-4..1e-1 rad, passing
 * at up to 1.5 radii from C(t0) along the osculating normal: inside the bend the distance dips
 * twice around t0, outside once, and at an inflection F has a near-double root. Shapes: a
 * point-symmetric S-curve near its inflection t = 1/2, a loop near its tip, a random cubic. */
static void gen_close_minima(pair_spec *p)
{
    const int kind = irange(0, 2);
    static const char *const shapes[3] = {"S inflection", "loop tip", "random"};
    p->shape = shapes[kind];
    double t0;
    if (kind == 0) {
        const double a = urange(0, 1), b = urange(0.5, 2), h = urange(-0.5, 0.5);
        const double tilt = urange(0, 0.2);
        p->P[0] = v3(-1, -h, 0);
        p->P[1] = v3(-a, b, tilt);
        p->P[2] = v3(a, -b, 2 * tilt);
        p->P[3] = v3(1, h, 3 * tilt);
        t0 = 0.5 + urange(-0.1, 0.1);
    } else if (kind == 1) {
        const double a = urange(1.2, 2), b = urange(0.8, 1.5), tilt = urange(0, 0.3);
        p->P[0] = v3(-1, 0, 0);
        p->P[1] = v3(a, b, tilt);
        p->P[2] = v3(-a, b, 2 * tilt);
        p->P[3] = v3(1, 0, 3 * tilt);
        t0 = 0.5 + urange(-0.05, 0.05);
    } else {
        for (int i = 0; i < 4; ++i)
            p->P[i] = v3(urange(-1, 1), urange(-1, 1), urange(-1, 1));
        t0 = urange(0.05, 0.95);
    }
    const double r = urange(0.002, 0.05);
    constant_or_tapered(p, r);
    const vec3 T = unit(bezier_d(p->P, t0)), A = bezier_dd(p->P, t0);
    const vec3 An = sub(A, mul(T, dot(A, T)));
    const vec3 N = dot(An, An) > 1e-12 * dot(A, A) + 1e-300 ? unit(An) : perp(T);
    const vec3 B = cross(T, N);
    const double alpha = pow(10, urange(-4, -1)), phi = urange(0, 2 * PI);
    vec3 d =
        unit(add(mul(T, cos(alpha)), mul(add(mul(N, cos(phi)), mul(B, sin(phi))), sin(alpha))));
    if (irange(0, 1))
        d = mul(d, -1);
    const vec3 n = unit(sub(N, mul(d, dot(N, d))));
    p->aim = add(bezier(p->P, t0), mul(n, urange(-1.5, 1.5) * r));
    p->d = d;
    p->o = sub(p->aim, mul(d, urange(2, 8)));
    p->tmax_rel = rnd_tmax_rel();
    p->grazing = 1;
    p->in_plane = p->straight = p->flat = p->cusp = p->end_level = 0;
    p->double_root = -1;
}

/* ---- placing a pair: exactly, or rotated and rounded ---- */

typedef struct placement {
    double m[3][3]; /* the linear part (a signed permutation or a rotation) */
    double scale;   /* applied to points and radii */
    vec3 shift;
    double dscale; /* the direction's length factor */
} placement;

static vec3 place_vec(const placement *pl, vec3 v)
{
    return v3(pl->m[0][0] * v.x + pl->m[0][1] * v.y + pl->m[0][2] * v.z,
              pl->m[1][0] * v.x + pl->m[1][1] * v.y + pl->m[1][2] * v.z,
              pl->m[2][0] * v.x + pl->m[2][1] * v.y + pl->m[2][2] * v.z);
}
static vec3 place_point(const placement *pl, vec3 v)
{
    return add(mul(place_vec(pl, v), pl->scale), pl->shift);
}

/* Axes permuted and signs flipped, a power-of-two scale 2^-10..2^10 (about 1e-3..1e3), a shift
 * of a few eighths of the scale and a direction length 2^-2..2^2: exact for dyadic input. */
static placement exact_placement(void)
{
    placement pl;
    memset(&pl, 0, sizeof pl);
    int perm[3] = {0, 1, 2};
    for (int i = 2; i > 0; --i) {
        const int j = irange(0, i), t = perm[i];
        perm[i] = perm[j];
        perm[j] = t;
    }
    for (int i = 0; i < 3; ++i)
        pl.m[perm[i]][i] = irange(0, 1) ? 1 : -1;
    pl.scale = ldexp(1, irange(-10, 10));
    pl.shift = mul(v3(irange(-32, 32), irange(-32, 32), irange(-32, 32)), pl.scale / 8);
    pl.dscale = ldexp(1, irange(-2, 2));
    return pl;
}

/* A random rotation (axis and angle), a scale 10^-3..10^3, a shift of up to 4 scales and a
 * direction length 10^-2..10^2; rounded to float32 when the pair is written. */
static placement rotated_placement(void)
{
    placement pl;
    const vec3 u = rnd_unit();
    const double a = urange(0, 2 * PI), c = cos(a), s = sin(a), k = 1 - c;
    const double R[3][3] = {{c + u.x * u.x * k, u.x * u.y * k - u.z * s, u.x * u.z * k + u.y * s},
                            {u.y * u.x * k + u.z * s, c + u.y * u.y * k, u.y * u.z * k - u.x * s},
                            {u.z * u.x * k - u.y * s, u.z * u.y * k + u.x * s, c + u.z * u.z * k}};
    memcpy(pl.m, R, sizeof R);
    pl.scale = pow(10, urange(-3, 3));
    pl.shift = mul(v3(urange(-4, 4), urange(-4, 4), urange(-4, 4)), pl.scale);
    pl.dscale = pow(10, urange(-2, 2));
    return pl;
}

/* Writes the placed pair. tmax comes from the foot point of the placed aimed point, in units
 * of the placed direction. */
static void write_pair(const pair_spec *p, const placement *pl, brt_ray *ray, brt_curve *c)
{
    for (int i = 0; i < 4; ++i) {
        const vec3 q = place_point(pl, p->P[i]);
        for (int k = 0; k < 3; ++k)
            c->cp[i][k] = (float)comp(q, k);
        c->cp[i][3] = (float)(p->r[i] * pl->scale);
    }
    const vec3 o = place_point(pl, p->o), d = mul(place_vec(pl, p->d), pl->dscale);
    const vec3 aim = place_point(pl, p->aim);
    const double s_aim = dot(sub(aim, o), d) / dot(d, d);
    *ray = (brt_ray){(float)o.x, (float)o.y,
                     (float)o.z, 0.0f,
                     (float)d.x, (float)d.y,
                     (float)d.z, isinf(p->tmax_rel) ? INFINITY : (float)(p->tmax_rel * s_aim)};
}

/* ---- running a case ---- */


typedef struct case_result {
    brt_score budan[N_CAPS];      /* the pairs whose minimum is not flat */
    brt_score budan_flat[N_CAPS]; /* the flat ones: hit or miss, and their distance error */
    double flat_dist_err[N_CAPS]; /* max |dist(t) - dist*| / w* there, on any minimum */
    /* The distance error over the scored minima off the centreline (dist* > 1e-3 w*). On it (a
     * ray through the centreline, as in-plane rays are at every crossing) the error is of the
     * first order in t, |C' x d| |t - t*| / w*, and float32's resolution of the root alone sets
     * it: there the bound on t is the measure of the method, not the distance. */
    double off_sum[N_CAPS], off_max[N_CAPS];
    size_t off_n[N_CAPS];
    brt_score linear, uniform;
    brt_score uniform_straight;         /* uniform on the exactly straight pairs */
    size_t linear_violations;           /* outside what pbrt's depth formula is designed to give */
    size_t linear_findings;             /* the same on rays in the curve's plane */
    brt_surface_score surface;          /* phantom (open ends) on the rays across, no cusp */
    brt_surface_score surface_findings; /* phantom on the rays along a tangent, and at cusps */
} case_result;

typedef void (*gen_fn)(pair_spec *p);

/* Whether the reference's minimum nearest to t (a farther one than its accepted one, as the
 * scorer found) has the accepted one's ray parameter within the float32 band of the ray's
 * interval (score.h): which is nearer is then undecidable in float32. In-plane rays through
 * a self-crossing of the curve meet two minima at one point. */
static int tie_in_s(const brt_ref_result *ref, double t)
{
    int k = 0;
    for (int i = 1; i < ref->nmin; ++i)
        if (fabs(ref->mins[i].t - t) < fabs(ref->mins[k].t - t))
            k = i;
    return fabs(ref->mins[k].s - ref->min.s) * ref->dlen <= BRT_BAND_ABS * ref->L;
}

static double off_mean(const case_result *r, int k)
{
    return r->off_n[k] ? r->off_sum[k] / (double)r->off_n[k] : 0.0;
}

static void print_row(const char *method, const brt_score *s)
{
    print_message("%-14s %-8s %5zu %5zu %5zu %5zu %5zu %5zu %10.3g %10.3g %10.3g\n", "", method,
                  s->ref_hits, s->hits, s->false_hits, s->false_misses, s->far, s->band,
                  brt_score_dist_err_mean(s), s->dist_err_max, s->t_err_max);
}

/* Linear where its depth formula applies (tests/test_stability.c): the distance error within
 * 8 eps, and for rays off the curve's tangent with an open interval no false miss within
 * w - 8 eps except at a curve end. Neither holds where the ray lies in the curve's plane: the
 * curve's projection across the ray, in which pbrt takes its chords, is then a line, and the
 * chord's parameter is arbitrary. Those pairs count as findings. */
static void check_linear(case_result *res, const char *name, int i, const brt_ray *ray,
                         const brt_curve *c, const brt_ref_result *ref, const brt_pair_hit *hit,
                         const brt_score *before, const pair_spec *p)
{
    if (test_linear_depth(ray, c) >= LINEAR_CAP)
        return;
    const double w = ref->min.width, eps = LINEAR_EPS * w;
    const int end = ref->min.t == 0 || ref->min.t == 1;
    size_t *count = p->in_plane ? &res->linear_findings : &res->linear_violations;
    if (!p->grazing && isinf(ray->tmax) && res->linear.false_misses > before->false_misses &&
        ref->min.dist <= w - 8 * eps && !end) {
        ++*count;
        print_error("  %s linear: false miss at dist*/w %.3f (pair %d, %s)\n", name,
                    ref->min.dist / w, i, p->shape);
    }
    if (res->linear.scored > before->scored) {
        const double err = fabs(brt_ref_distance(ray, c, hit->t) - ref->min.dist);
        if (err > 8 * eps) {
            ++*count;
            print_error("  %s linear: distance error %.3g of the radius (pair %d, %s%s)\n", name,
                        err / w, i, p->shape, p->in_plane ? ", in the plane: a finding" : "");
        }
    }
}

static void run_case(brt_context *const *ctx, const char *name, gen_fn gen0, gen_fn gen1,
                     placement (*place)(void), unsigned long seed_base, case_result *res)
{
    rng = (test_seed(seed_base) * 2654435761ULL) | 1;
    pair_spec *specs = calloc(N_PAIRS, sizeof *specs);
    brt_ray *rays = calloc(N_PAIRS, sizeof *rays);
    brt_curve *curves = calloc(N_PAIRS, sizeof *curves);
    brt_pair_hit *hits = calloc(N_PAIRS, sizeof *hits);
    brt_ref_result *ref = calloc(N_PAIRS, sizeof *ref);
    brt_surface_hit *sh = calloc(N_PAIRS, sizeof *sh);
    assert_true(specs && rays && curves && hits && ref && sh);
    for (int i = 0; i < N_PAIRS; ++i) {
        do
            ((i & 1) && gen1 ? gen1 : gen0)(&specs[i]);
        while (rounding_decides(&specs[i], place == exact_placement));
        const placement pl = place();
        write_pair(&specs[i], &pl, &rays[i], &curves[i]);
        brt_ref_intersect(&rays[i], &curves[i], BRT_END_T0 | BRT_END_T1, &ref[i]);
    }
    memset(res, 0, sizeof *res);
    for (int k = 0; k < N_CAPS; ++k) {
        assert_int_equal(
            brt_intersect_pairs(ctx[k], BRT_METHOD_BUDAN, rays, curves, hits, N_PAIRS, NULL),
            BRT_OK);
        for (int i = 0; i < N_PAIRS; ++i) {
            brt_score *sc = specs[i].flat ? &res->budan_flat[k] : &res->budan[k];
            const size_t wrong = brt_score_wrong(sc), scored = sc->scored, far = sc->far;
            brt_score_add(sc, &rays[i], &curves[i], &ref[i], &hits[i], (size_t)i);
            if (sc->far > far && tie_in_s(&ref[i], hits[i].t)) {
                --sc->far; /* counted with the band */
                ++sc->band;
            }
            if (sc->scored > scored && !specs[i].flat &&
                ref[i].min.dist > 1e-3 * ref[i].min.width) {
                const double e =
                    fabs(brt_ref_distance(&rays[i], &curves[i], hits[i].t) - ref[i].min.dist) /
                    ref[i].min.width;
                res->off_sum[k] += e;
                res->off_max[k] = fmax(res->off_max[k], e);
                ++res->off_n[k];
            }
            if (specs[i].flat && hits[i].hit && ref[i].hit) {
                const double e =
                    fabs(brt_ref_distance(&rays[i], &curves[i], hits[i].t) - ref[i].min.dist);
                res->flat_dist_err[k] = fmax(res->flat_dist_err[k], e / ref[i].min.width);
            } else if (brt_score_wrong(sc) > wrong) {
                print_error("  %s %s: hit %u t %.9g s %.9g, reference %d t %.9g s %.9g dist/w "
                            "%.6f (pair %d, %s)\n",
                            name, cap_names[k], hits[i].hit, (double)hits[i].t, (double)hits[i].s,
                            ref[i].hit, ref[i].min.t, ref[i].min.s,
                            ref[i].min.dist / ref[i].min.width, i, specs[i].shape);
            }
        }
    }
    assert_int_equal(
        brt_intersect_pairs(ctx[0], BRT_METHOD_LINEAR, rays, curves, hits, N_PAIRS, NULL), BRT_OK);
    for (int i = 0; i < N_PAIRS; ++i) {
        const brt_score before = res->linear;
        brt_score_add(&res->linear, &rays[i], &curves[i], &ref[i], &hits[i], (size_t)i);
        check_linear(res, name, i, &rays[i], &curves[i], &ref[i], &hits[i], &before, &specs[i]);
    }
    assert_int_equal(
        brt_intersect_pairs(ctx[0], BRT_METHOD_UNIFORM, rays, curves, hits, N_PAIRS, NULL), BRT_OK);
    for (int i = 0; i < N_PAIRS; ++i) {
        brt_score_add(&res->uniform, &rays[i], &curves[i], &ref[i], &hits[i], (size_t)i);
        if (specs[i].straight)
            brt_score_add(&res->uniform_straight, &rays[i], &curves[i], &ref[i], &hits[i],
                          (size_t)i);
    }
    /* The same pairs under the surface semantics: phantom against the exact surface reference. */
    assert_int_equal(brt_intersect_pairs_surface(ctx[0], BRT_METHOD_PHANTOM, BRT_CAPS_OPEN, rays,
                                                 curves, sh, N_PAIRS, NULL),
                     BRT_OK);
    for (int i = 0; i < N_PAIRS; ++i) {
        brt_ref_surface_hit rs;
        assert_int_equal(
            brt_ref_surface(&rays[i], &curves[i], BRT_CAPS_OPEN, BRT_END_T0 | BRT_END_T1, &rs), 0);
        brt_surface_score *ss =
            specs[i].grazing || specs[i].cusp ? &res->surface_findings : &res->surface;
        const size_t wrong = brt_surface_score_wrong(ss);
        brt_surface_score_add(ss, &rays[i], &curves[i], BRT_CAPS_OPEN, BRT_END_T0 | BRT_END_T1, &rs,
                              &sh[i], (size_t)i);
        if (ss == &res->surface && brt_surface_score_wrong(ss) > wrong)
            print_error("  %s phantom: surface hit %u s %.9g, reference %d s %.9g (pair %d, %s)\n",
                        name, sh[i].flags, (double)sh[i].s, rs.hit, rs.s, i, specs[i].shape);
    }
    print_message("%-14s %-8s %5s %5s %5s %5s %5s %5s %10s %10s %10s\n", name, "method", "ref",
                  "hits", "f.hit", "f.mis", "far", "band", "dist mean", "dist max", "|t-t*|");
    for (int k = 0; k < N_CAPS; ++k)
        print_row(cap_names[k], &res->budan[k]);
    for (int k = 0; k < N_CAPS; ++k) {
        const brt_score *f = &res->budan_flat[k];
        print_message("%-14s %s: distance error mean %.3g max %.3g over the %zu minima off the "
                      "centreline; %zu flat: %zu wrong, %zu on another minimum of the cluster, "
                      "distance error max %.3g\n",
                      "", cap_names[k], off_mean(res, k), res->off_max[k], res->off_n[k], f->pairs,
                      f->false_hits + f->false_misses, f->far, res->flat_dist_err[k]);
    }
    print_row("linear", &res->linear);
    print_row("uniform", &res->uniform);
    if (res->uniform_straight.pairs)
        print_message("%-14s uniform on the %zu straight pairs: %zu wrong\n", "",
                      res->uniform_straight.pairs, brt_score_wrong(&res->uniform_straight));
    if (res->linear_findings)
        print_message("%-14s linear: %zu pairs in the curve's plane outside its design bound\n", "",
                      res->linear_findings);
    for (int f = 0; f < 2; ++f) {
        const brt_surface_score *ss = f ? &res->surface_findings : &res->surface;
        if (!ss->pairs)
            continue;
        print_message("%-14s %-8s %5zu %5zu %5zu %5zu %5zu %5zu |s-s*| mean %.3g max %.3g radii, "
                      "normal max %.3g deg (surface semantics%s, %zu pairs)\n",
                      "", "phantom", ss->ref_hits, ss->hits, ss->false_hits, ss->false_misses,
                      ss->far, ss->band, ss->scored ? ss->s_err_sum / (double)ss->scored : 0.0,
                      ss->s_err_max, ss->n_err_max,
                      f ? "; along a tangent or at a cusp: findings" : "", ss->pairs);
    }
    free(specs);
    free(rays);
    free(curves);
    free(hits);
    free(ref);
    free(sh);
}

/* budan at every cap: the bounds of tests/test_budan.c. The other methods: see the top. */
static void assert_case(const case_result *r)
{
    for (int k = 0; k < N_CAPS; ++k) {
        const brt_score *s = &r->budan[k];
        assert_true(s->ref_hits > N_PAIRS / 4); /* a bound met on no hits proves nothing */
        assert_int_equal(brt_score_wrong(s), 0);
        assert_true(off_mean(r, k) <= 1e-6);
        assert_true(r->off_max[k] <= 1e-4);
        assert_true(s->t_err_max <= 1e-4);
        const brt_score *f = &r->budan_flat[k];
        assert_int_equal(f->false_hits + f->false_misses, 0);
        assert_true(r->flat_dist_err[k] <= 1e-4);
    }
    assert_int_equal(r->linear_violations, 0);
    assert_int_equal(brt_score_wrong(&r->uniform_straight), 0);
    /* phantom: tests/test_stability.c's bounds (assert_phantom) */
    const brt_surface_score *s = &r->surface;
    assert_true(brt_surface_score_wrong(s) <= N_PAIRS / 200);
    assert_true(s->scored == 0 || s->s_err_sum / (double)s->scored <= 4e-5);
    assert_true(s->s_err_max <= 0.004);
    assert_true(s->n_err_max <= 0.25);
}

static void test_split_zero_in_plane(void **state)
{
    case_result r;
    run_case(*state, "in_plane", gen_in_plane, NULL, exact_placement, 301, &r);
    assert_case(&r);
}

static void test_split_zero_across(void **state)
{
    case_result r;
    run_case(*state, "across", gen_across, NULL, exact_placement, 302, &r);
    assert_true(r.uniform_straight.pairs > N_PAIRS / 4);
    assert_case(&r);
}

static void test_split_zero_rotated(void **state)
{
    case_result r;
    run_case(*state, "rotated", gen_in_plane, gen_across, rotated_placement, 303, &r);
    assert_case(&r);
}

static void test_close_minima(void **state)
{
    case_result r;
    run_case(*state, "close_minima", gen_close_minima, NULL, rotated_placement, 304, &r);
    assert_case(&r);
}

/* The minimum on the split point, one pair by hand: the arch (-1,0,0) (-0.5,1,0) (0.5,1,0)
 * (1,0,0) of radius 0.1, whose apex C(1/2) = (0, 0.75, 0) has a horizontal tangent, and rays
 * along x at heights 0.75 (the tangent itself: F has a triple root at 1/2) and 0.8125 (1/16
 * above: a simple root). The ray's frame is exact, q is identically zero, the slab leaves
 * [0, 1], and the first split lands on 1/2 with F(1/2) == 0 exactly. */
static void test_split_on_the_minimum(void **state)
{
    brt_context *const *ctx = *state;
    const brt_curve c = {
        {{-1, 0, 0, 0.1f}, {-0.5f, 1, 0, 0.1f}, {0.5f, 1, 0, 0.1f}, {1, 0, 0, 0.1f}}};
    const brt_ray rays[2] = {{-5, 0.75f, 0, 0, 1, 0, 0, INFINITY},
                             {-5, 0.8125f, 0, 0, 1, 0, 0, INFINITY}};
    const brt_curve curves[2] = {c, c};
    const double dist[2] = {0, 0.0625};
    for (int k = 0; k < N_CAPS; ++k) {
        brt_pair_hit h[2];
        assert_int_equal(brt_intersect_pairs(ctx[k], BRT_METHOD_BUDAN, rays, curves, h, 2, NULL),
                         BRT_OK);
        for (int i = 0; i < 2; ++i) {
            print_message("%s: ray at height %g: hit %u t %.9g s %.9g dist %.9g\n", cap_names[k],
                          (double)rays[i].org_y, h[i].hit, (double)h[i].t, (double)h[i].s,
                          (double)h[i].dist);
            assert_int_equal(h[i].hit, 1);
            assert_true(h[i].t == 0.5f && h[i].s == 5.0f);
            assert_true(fabs(h[i].dist - dist[i]) <= 1e-6);
        }
    }
}

/* One context per budan cap. */
static int setup(void **state)
{
    static brt_context *ctx[N_CAPS];
    for (int k = 0; k < N_CAPS; ++k) {
        brt_context_desc desc;
        memset(&desc, 0, sizeof desc);
        desc.build_options = cap_options[k];
        if (brt_context_create(&desc, &ctx[k]) != BRT_OK) {
            print_error("no OpenCL device (%s): %s\n", cap_names[k], brt_last_error(NULL));
            return -1;
        }
    }
    *state = ctx;
    return 0;
}

static int teardown(void **state)
{
    brt_context **ctx = *state;
    for (int k = 0; k < N_CAPS; ++k)
        brt_context_release(ctx[k]);
    return 0;
}

int main(void)
{
    /* clang-format off */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_split_on_the_minimum),
        cmocka_unit_test(test_split_zero_in_plane),
        cmocka_unit_test(test_split_zero_across),
        cmocka_unit_test(test_split_zero_rotated),
        cmocka_unit_test(test_close_minima),
    };
    /* clang-format on */
    return cmocka_run_group_tests_name("split_roots", tests, setup, teardown);
}
