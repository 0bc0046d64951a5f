/* math.cl - small helpers shared by the intersectors. Prefixed brt_ so that they never collide
 * with OpenCL builtins (dot, cross, mix, clamp, ...). */

/* Largest absolute component of v. */
inline float brt_max_abs3(float3 v)
{
    return fmax(fabs(v.x), fmax(fabs(v.y), fabs(v.z)));
}

/* v / |v| computed after scaling by the largest component, so that vectors whose squared length
 * under- or overflows float32 still normalize. v must not be zero. */
inline float3 brt_normalize3(float3 v)
{
    const float m = brt_max_abs3(v);
    v /= m;
    return v * rsqrt(dot(v, v));
}

/* Orthonormal (x, y) with x, y, n right-handed, for unit n (Duff et al., "Building an
 * Orthonormal Basis, Revisited", JCGT 2017): branch-free and continuous except at n.z = 0-. */
inline void brt_basis_perp(float3 n, float3 *x, float3 *y)
{
    const float sign = copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    *x = (float3)(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    *y = (float3)(b, sign + n.y * n.y * a, -n.y);
}

/* Bernstein interpolation of four scalars (the radius along a segment), convex in the r_i. */
inline float brt_bernstein3(float r0, float r1, float r2, float r3, float t)
{
    const float s = 1.0f - t;
    return s * s * (s * r0 + 3.0f * t * r1) + t * t * (3.0f * s * r2 + t * r3);
}

/* Sign of x as -1, 0 or +1. */
inline int brt_sign(float x)
{
    return (x > 0.0f) - (x < 0.0f);
}

/* The first non-zero sign of (x0, x1, x2): the sign of a function just beside a point, from its
 * value and derivatives there (pass the odd derivatives negated to look to the left). */
inline int brt_first_sign3(float x0, float x1, float x2)
{
    int s = brt_sign(x0);
    if (s == 0)
        s = brt_sign(x1);
    if (s == 0)
        s = brt_sign(x2);
    return s;
}
