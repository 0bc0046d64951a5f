/* math.cl - small helpers shared by the intersectors. Prefixed brt_ so that they never collide
 * with OpenCL builtins (dot, cross, mix, clamp, ...). */

/* The kernels need IEEE arithmetic: brt_anchor's error terms hold only for correctly rounded
 * operations in the written order, the intersectors and the lanes' cull let non-finite values
 * through as NaN on purpose, and the lanes' answers are the scalar path's bits. Fast relaxed
 * math breaks all of these and finite-only math the second, so a build with either stops here
 * (__FINITE_MATH_ONLY__ is clang's, which PoCL's and most vendors' compilers are). Options that
 * define no macro cannot be caught: do not build the kernels with -cl-unsafe-math-optimizations,
 * -cl-mad-enable or -cl-no-signed-zeros either. */
#if defined(__FAST_RELAXED_MATH__)
#error "bezierrt: the kernels need IEEE arithmetic; build them without -cl-fast-relaxed-math"
#elif defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__
#error "bezierrt: the kernels need IEEE arithmetic (NaN and Inf); build them without -cl-finite-math-only"
#endif

/* Clang-based OpenCL compilers (PoCL, and most vendors') leave large helpers out of line, and a
 * call inside a work-item loop costs PoCL its loop optimizations; elsewhere plain inline. */
#if defined(__clang__)
#define BRT_INLINE inline __attribute__((always_inline))
#else
#define BRT_INLINE inline
#endif

/* Min and max of values that are never NaN (ray-space coordinates of finite input) as plain
 * compare-selects: one instruction each on x86, where fmin/fmax/clamp's NaN rule costs three
 * and PoCL makes some of them conditional branches, which can be mispredicted. A NaN from
 * non-finite input gives either operand, where fmin would give the other: garbage either way. */
BRT_INLINE float brt_minf(float a, float b)
{
    return a < b ? a : b;
}
BRT_INLINE float brt_maxf(float a, float b)
{
    return a > b ? a : b;
}
BRT_INLINE float brt_clampf(float x, float lo, float hi)
{
    return brt_minf(brt_maxf(x, lo), hi);
}

/* Largest absolute component of v. */
BRT_INLINE float brt_max_abs3(float3 v)
{
    return brt_maxf(fabs(v.x), brt_maxf(fabs(v.y), fabs(v.z)));
}

/* v / |v| computed after scaling by the largest component, so that vectors whose squared length
 * under- or overflows float32 still normalize. v must not be zero. */
BRT_INLINE float3 brt_normalize3(float3 v)
{
    const float m = brt_max_abs3(v);
    v /= m;
    return v * rsqrt(dot(v, v));
}

/* Orthonormal (x, y) with x, y, n right-handed, for unit n (Duff et al., "Building an
 * Orthonormal Basis, Revisited", JCGT 2017): branch-free and continuous except at n.z = 0-. */
BRT_INLINE void brt_basis_perp(float3 n, float3 *x, float3 *y)
{
    const float sign = copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    *x = (float3)(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    *y = (float3)(b, sign + n.y * n.y * a, -n.y);
}

/* Bernstein interpolation of four scalars (the radius along a segment), convex in the r_i. */
BRT_INLINE float brt_bernstein3(float r0, float r1, float r2, float r3, float t)
{
    const float s = 1.0f - t;
    return s * s * (s * r0 + 3.0f * t * r1) + t * t * (3.0f * s * r2 + t * r3);
}

/* Sign of x as -1, 0 or +1. */
BRT_INLINE int brt_sign(float x)
{
    return (x > 0.0f) - (x < 0.0f);
}

/* The first non-zero sign of (x0, x1, x2): the sign of a function just beside a point, from its
 * value and derivatives there (pass the odd derivatives negated to look to the left). */
BRT_INLINE int brt_first_sign3(float x0, float x1, float x2)
{
    int s = brt_sign(x0);
    if (s == 0)
        s = brt_sign(x1);
    if (s == 0)
        s = brt_sign(x2);
    return s;
}

/* The unit vector along dh x v (v scaled first, so that tiny and huge v keep their direction);
 * returns 0, leaving *out alone, when the cross product is exactly zero (v zero or parallel). */
BRT_INLINE int brt_unit_cross(float3 dh, float3 v, float3 *out)
{
    const float m = brt_max_abs3(v);
    const float3 x = (m > 0.0f) ? cross(dh, v / m) : (float3)(0.0f);
    if (x.x == 0.0f && x.y == 0.0f && x.z == 0.0f)
        return 0;
    *out = brt_normalize3(x);
    return 1;
}

/* The ray frame of pbrt's curve intersector (Nakamaru-Ohno): z along the unit direction dh, y
 * along dh x chord (chord = P3 - P0), so that the curve lies roughly along x; an arbitrary
 * basis when the chord is parallel to the ray or zero. */
BRT_INLINE void brt_chord_frame(float3 dh, float3 chord, float3 *ex, float3 *ey)
{
    float3 y;
    if (!brt_unit_cross(dh, chord, &y)) {
        brt_basis_perp(dh, ex, ey);
        return;
    }
    *ey = y;
    *ex = cross(y, dh);
}

/* |d| computed without overflow or underflow of its square; 0 for a zero vector. */
BRT_INLINE float brt_length3(float3 v)
{
    const float m = brt_max_abs3(v);
    return (m > 0.0f) ? m * length(v / m) : 0.0f;
}

/* What the intersectors need of a ray, once per ray rather than once per segment: |d| (0 for a
 * zero or non-finite direction, which never hits), the unit direction dh and the orthonormal
 * pair (bx, by) of brt_basis_perp(dh). Make it with brt_ray_frame_make() and pass it to the
 * *_intersect_frame() forms when one ray meets many segments (a BVH leaf, a candidate list). */
typedef struct brt_ray_frame {
    float3 org, dir, dh, bx, by;
    float dlen, inv_dlen; /* |d| and 1 / |d|: 0 for a zero or non-finite direction */
} brt_ray_frame;

BRT_INLINE brt_ray_frame brt_ray_frame_make(float3 org, float3 dir)
{
    brt_ray_frame f;
    f.org = org;
    f.dir = dir;
    f.dlen = brt_length3(dir);
    if (!(f.dlen > 0.0f) || !isfinite(f.dlen)) {
        f.dlen = f.inv_dlen = 0.0f;
        f.dh = f.bx = f.by = (float3)(0.0f);
        return f;
    }
    f.inv_dlen = 1.0f / f.dlen;
    f.dh = dir / f.dlen;
    brt_basis_perp(f.dh, &f.bx, &f.by);
    return f;
}

/* A control point in ray space: (x, y, z) relative to the origin, w = radius. */
BRT_INLINE float4 brt_to_ray_space(float4 p, float3 org, float3 ex, float3 ey, float3 dh)
{
    const float3 v = p.xyz - org;
    return (float4)(dot(ex, v), dot(ey, v), dot(dh, v), p.w);
}

/* The point o + s d as a rounded point plus its error: returns a = fl(o + fl(s d)) and sets
 * *err so that o + s d = a + *err up to the rounding of *err itself (Dekker's two-product by
 * fma, Knuth's two-sum). Contraction is off here: it would break the error terms (so would
 * -cl-fast-relaxed-math or -cl-unsafe-math-optimizations, which reassociate). */
BRT_INLINE float3 brt_anchor(float3 o, float3 d, float s, float3 *err)
{
#pragma OPENCL FP_CONTRACT OFF
    const float3 sd = s * d;
    const float3 pe = fma((float3)(s), d, -sd);
    const float3 a = o + sd;
    const float3 b = a - o;
    *err = ((o - (a - b)) + (sd - b)) + pe;
    return a;
}

/* a b - c d to within about 1.5 ulps of the result, however much the products cancel (Kahan's
 * determinant: the rounding of c d is put back by fma). */
BRT_INLINE float brt_det2(float a, float b, float c, float d)
{
#pragma OPENCL FP_CONTRACT OFF
    const float w = c * d;
    const float e = fma(c, d, -w);
    return fma(a, b, -w) - e;
}

/* The joint rule (docs/algorithm.md, "Joints"): at a joint J of a strand, with tangent T (the
 * direction of growing t; P3 - P2 or P1 - P0), the ray o + s d with unit direction dh. Returns
 * 2^-k sigma, with sigma = ((J - o) x dh) . (T x dh) = (J - o)_perp . T_perp, which is F / 3 for
 * F = D'/2 there, and *tau, 2^-k times a bound on its rounding; *k is the exponent of the power of
 * two that J - o and T were scaled by, so that neither the products overflow nor the bound
 * underflows in any coordinate range. (J - o) is carried exactly (two-sum) and its cross product
 * with dh by brt_det2, so that the bound scales with the ray's distance from J, not with J's
 * distance from o: sigma is exact in sign wherever |sigma| > tau. Both segments of a joint
 * evaluate it from the same J, T and ray, in the same operations, and so agree on it. */
BRT_INLINE float brt_joint_sigma(float3 org, float3 dh, float3 J, float3 T, float *tau, int *k)
{
#pragma OPENCL FP_CONTRACT OFF
    float3 v = J - org;
    const float3 bb = v - J;
    float3 vl = (J - (v - bb)) + (-org - bb);
    const float mv = brt_max_abs3(v), mt = brt_max_abs3(T);
    const int kv = mv > 0.0f ? -ilogb(mv) : 0, kt = mt > 0.0f ? -ilogb(mt) : 0;
    v = ldexp(v, kv);
    vl = ldexp(vl, kv);
    T = ldexp(T, kt);
    float3 u = (float3)(brt_det2(v.y, dh.z, v.z, dh.y), brt_det2(v.z, dh.x, v.x, dh.z),
                        brt_det2(v.x, dh.y, v.y, dh.x));
    u += cross(vl, dh);
    const float3 w = cross(T, dh);
    const float3 au = fabs(u), at = fabs(T), ad = fabs(dh);
    *tau = 8.0f * FLT_EPSILON * (au.x + au.y + au.z) * (at.x + at.y + at.z) * (ad.x + ad.y + ad.z);
    *k = kv + kt;
    return dot(u, w);
}

/* F at a joint as the segment should see it: its own value f (F itself, or for `scaled` == 0
 * any positive multiple of it) where that is beyond its rounding `noise`; otherwise the joint's
 * own value (3 sigma; for `scaled` == 0, just its sign), or exactly 0 where that is within its
 * rounding. Zero is then the joint rule's case: the minimum lies on the joint itself, and
 * belongs to the segment that starts there. */
BRT_INLINE float brt_joint_f(float f, float noise, int scaled, float3 org, float3 dh, float3 J,
                             float3 T)
{
    if (!(fabs(f) <= noise))
        return f;
    float tau;
    int k;
    const float sigma = brt_joint_sigma(org, dh, J, T, &tau, &k);
    if (fabs(sigma) <= tau)
        return 0.0f;
    return scaled ? ldexp(3.0f * sigma, -k) : sigma;
}

/* The rounding bound that the intersectors give their own F at a joint J with tangent T: a
 * generous multiple of the projections' rounding, |J - o| |T| u (the frames' own error is of that
 * order). Within it, brt_joint_f() decides. */
BRT_INLINE float brt_joint_noise(float3 org, float3 J, float3 T)
{
    const float3 v = fabs(J - org), t = fabs(T);
    return 64.0f * FLT_EPSILON * (v.x + v.y + v.z) * (t.x + t.y + t.z);
}

/* Whether a segment's end that is a joint (its BRT_END_T0 / BRT_END_T1 bit clear) is this
 * segment's to count (end 0: t = 0, the joint's later segment; end 1: t = 1, the earlier one),
 * from f, the segment's own value of F there (any positive multiple) within `noise`: a joint
 * whose F is zero, or negative (the minimum lies beyond it, in the later segment), is the later
 * segment's; a positive F, the earlier one's. Both sides come to the same answer. */
BRT_INLINE int brt_joint_owned(int end, float f, float noise, float3 org, float3 dh, float3 J,
                               float3 T)
{
    const float g = brt_joint_f(f, noise, 0, org, dh, J, T);
    return end ? g > 0.0f : g <= 0.0f;
}

/* The cubic with control points c0..c3 (4D: position and radius) at u, by Bernstein weights. */
BRT_INLINE float4 brt_bezier4(float4 c0, float4 c1, float4 c2, float4 c3, float u)
{
    const float s = 1.0f - u;
    return s * s * (s * c0 + 3.0f * u * c1) + u * u * (3.0f * s * c2 + u * c3);
}

/* The derivative of that cubic at u (position and radius alike). */
BRT_INLINE float4 brt_bezier4_deriv(float4 c0, float4 c1, float4 c2, float4 c3, float u)
{
    const float s = 1.0f - u;
    return 3.0f * (s * s * (c1 - c0) + 2.0f * s * u * (c2 - c1) + u * u * (c3 - c2));
}

/* Componentwise min and max of values that are never NaN: as brt_minf and brt_maxf. */
BRT_INLINE float4 brt_min4(float4 a, float4 b)
{
    return a < b ? a : b;
}
BRT_INLINE float4 brt_max4(float4 a, float4 b)
{
    return a > b ? a : b;
}
BRT_INLINE float8 brt_min8(float8 a, float8 b)
{
    return a < b ? a : b;
}
BRT_INLINE float8 brt_max8(float8 a, float8 b)
{
    return a > b ? a : b;
}

/* A ray-space box (lo, hi: x, y, z; hi.w the largest radius) grown by that radius must contain
 * the ray's segment: x and y contain 0, z overlaps [zlo, zhi]. */
BRT_INLINE int brt_ray_space_bounds_hit(float4 lo, float4 hi, float zlo, float zhi)
{
    const float r = hi.w;
    return !(lo.x - r > 0.0f || hi.x + r < 0.0f || lo.y - r > 0.0f || hi.y + r < 0.0f ||
             lo.z - r > zhi || hi.z + r < zlo);
}

/* The same for the box of four (ray-space) control points. */
BRT_INLINE int brt_ray_space_box_hits(float4 c0, float4 c1, float4 c2, float4 c3, float zlo,
                                      float zhi)
{
    return brt_ray_space_bounds_hit(brt_min4(brt_min4(c0, c1), brt_min4(c2, c3)),
                                    brt_max4(brt_max4(c0, c1), brt_max4(c2, c3)), zlo, zhi);
}

/* Whether the ray (the z axis of ray space) passes within r of the band that holds the xy
 * projections of four control points across their chord c3 - c0: with the convex hull
 * property, a separating-axis test like the box's, but one that stays tight for a curve that
 * runs diagonally across the view (where the box holds a square of rays that miss). Any axis
 * gives a valid test, so the rounding of the normal n does not matter, only that of the dot
 * products, within 2 ulps of m (|n.x| + |n.y|), covered 4x by the slack. A chord that projects
 * to a point (the ray along it) gives n = 0: the test passes. */
BRT_INLINE int brt_ray_space_band_hits(float4 c0, float4 c1, float4 c2, float4 c3, float r)
{
    const float nx = c0.y - c3.y, ny = c3.x - c0.x;
    const float4 x = (float4)(c0.x, c1.x, c2.x, c3.x), y = (float4)(c0.y, c1.y, c2.y, c3.y);
    const float4 d = x * nx + y * ny;
    const float4 a = brt_max4(fabs(x), fabs(y));
    const float m = brt_maxf(brt_maxf(a.x, a.y), brt_maxf(a.z, a.w));
    const float lo = brt_minf(brt_minf(d.x, d.y), brt_minf(d.z, d.w));
    const float hi = brt_maxf(brt_maxf(d.x, d.y), brt_maxf(d.z, d.w));
    const float rn = r * sqrt(nx * nx + ny * ny) * (1.0f + 4.0f * FLT_EPSILON) +
                     8.0f * FLT_EPSILON * m * (fabs(nx) + fabs(ny));
    return !(lo - rn > 0.0f || hi + rn < 0.0f);
}

/* The miss record of the pair kernels. */
BRT_INLINE brt_pair_hit brt_pair_miss(void)
{
    brt_pair_hit h;
    h.t = NAN;
    h.s = NAN;
    h.dist = NAN;
    h.hit = 0u;
    return h;
}
