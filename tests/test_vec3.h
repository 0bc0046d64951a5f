/* test_vec3.h - the double-precision geometry that the generated-pair tests build their segments
 * and rays with and check linear by (tests/test_stability.c, tests/test_split_roots.c). Static
 * inline: each test takes what it uses. */
#ifndef BRT_TEST_VEC3_H
#define BRT_TEST_VEC3_H

#include <math.h>

#include "bezierrt.h"

#define LINEAR_EPS 0.1 /* BRT_LINEAR_EPS's default */
#define LINEAR_CAP 10  /* BRT_LINEAR_MAX_DEPTH's */

typedef struct vec3 {
    double x, y, z;
} vec3;

static inline vec3 v3(double x, double y, double z)
{
    return (vec3){x, y, z};
}
static inline vec3 add(vec3 a, vec3 b)
{
    return v3(a.x + b.x, a.y + b.y, a.z + b.z);
}
static inline vec3 sub(vec3 a, vec3 b)
{
    return v3(a.x - b.x, a.y - b.y, a.z - b.z);
}
static inline vec3 mul(vec3 a, double s)
{
    return v3(a.x * s, a.y * s, a.z * s);
}
static inline double dot(vec3 a, vec3 b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
static inline vec3 cross(vec3 a, vec3 b)
{
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline vec3 unit(vec3 a)
{
    return mul(a, 1.0 / sqrt(dot(a, a)));
}
/* A unit vector perpendicular to a. */
static inline vec3 perp(vec3 a)
{
    vec3 t = fabs(a.x) < 0.6 ? v3(1, 0, 0) : v3(0, 1, 0);
    return unit(cross(a, t));
}

/* The cubic Bezier curve of control points P at t, and its derivative. */
static inline vec3 bezier(const vec3 P[4], double t)
{
    double s = 1 - t;
    vec3 r = mul(P[0], s * s * s);
    r = add(r, mul(P[1], 3 * s * s * t));
    r = add(r, mul(P[2], 3 * s * t * t));
    return add(r, mul(P[3], t * t * t));
}
static inline vec3 bezier_d(const vec3 P[4], double t)
{
    double s = 1 - t;
    vec3 r = mul(sub(P[1], P[0]), 3 * s * s);
    r = add(r, mul(sub(P[2], P[1]), 6 * s * t));
    return add(r, mul(sub(P[3], P[2]), 3 * t * t));
}

/* pbrt's subdivision depth for the pair, in double, in the kernel's frame (brt_chord_frame). */
static inline int test_linear_depth(const brt_ray *ray, const brt_curve *c)
{
    vec3 d = unit(v3(ray->dir_x, ray->dir_y, ray->dir_z)), P[4];
    double rmax = 0;
    for (int i = 0; i < 4; ++i) {
        P[i] = v3(c->cp[i][0], c->cp[i][1], c->cp[i][2]);
        rmax = fmax(rmax, c->cp[i][3]);
    }
    vec3 y = cross(d, sub(P[3], P[0]));
    vec3 ey = dot(y, y) > 0 ? unit(y) : perp(d), ex = cross(ey, d);
    double L0 = 0;
    for (int i = 0; i < 2; ++i) {
        vec3 s = add(sub(P[i], mul(P[i + 1], 2)), P[i + 2]);
        L0 = fmax(L0, fmax(fabs(dot(s, ex)), fmax(fabs(dot(s, ey)), fabs(dot(s, d)))));
    }
    if (L0 == 0)
        return 0;
    double r0 = 1.41421356 * 6 * L0 / (8 * LINEAR_EPS * rmax);
    if (r0 < 1)
        return 0;
    int depth = ilogb(r0) / 2;
    return depth > LINEAR_CAP ? LINEAR_CAP : depth;
}

/* A uniformly random unit vector, by rejection from the cube, drawing from the test's own
 * generator `rnd` (uniform in [0, 1)). */
static inline vec3 test_rnd_unit(double (*rnd)(void))
{
    for (;;) {
        vec3 v = v3(2 * rnd() - 1, 2 * rnd() - 1, 2 * rnd() - 1);
        double n = dot(v, v);
        if (n > 1e-4 && n <= 1)
            return mul(v, 1 / sqrt(n));
    }
}

#endif
