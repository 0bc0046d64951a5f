/* test_vec3.h - the double-precision 3-vectors that the generated-pair tests build their segments
 * and rays with (tests/test_stability.c, tests/test_split_roots.c). Static inline: each test
 * takes what it uses. */
#ifndef BRT_TEST_VEC3_H
#define BRT_TEST_VEC3_H

#include <math.h>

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

#endif
