/* isect_budan.cl - ray/cubic-Bezier intersection by root isolation (Reshetov, "Exploiting
 * Budan-Fourier and Vincent's Theorems for Ray Tracing 3D Bezier Curves", HPG 2017).
 * The segment is moved into a ray-centric frame whose x axis kills the cubic term of one
 * coordinate; slabs |q| <= w in that frame cut [0,1] into at most two short intervals; the
 * Vincent (Alesina-Galuzzi) sign-variation count of the distance's derivative, built from its
 * values and two derivatives at the interval ends, decides whether an interval holds a minimum;
 * intervals with two or more variations are split (the parameter only, never the control
 * points); an isolated minimum is bisected BRT_BUDAN_K times and finished with one Ridders step.
 * docs/algorithm.md, section "budan", gives the steps and the float32 safeguards used here.
 *
 * Use from another OpenCL program: build bezierrt.cl (make install puts it in share/bezierrt),
 * or the Makefile's KERNEL_LIB_SRC in its order, ahead of your own code, and call
 * brt_budan_intersect(). Nothing here touches global memory or assumes anything of the host. */

/* Bisections of an isolated bracket before the Ridders step. 8 is the smallest K at which every
 * stress category but `thin` reaches the float32 floor (coincident control points need it: their
 * brackets are wide); 6 leaves 2.5e-4 of the radius there. See the K table in
 * docs/performance.md ("K, the bisections before the Ridders step"). */
#ifndef BRT_BUDAN_K
#define BRT_BUDAN_K 8
#endif
/* Split depth cap. Measured on tests/data/pairs.txt: never above 5 (curly loops, grazing rays). */
#ifndef BRT_BUDAN_MAX_DEPTH
#define BRT_BUDAN_MAX_DEPTH 8
#endif
/* The exact hull cull before the frame (see brt_budan_intersect): 1 on, 0 off. It spares
 * the frame where the candidates mostly miss (the three large scenes) and is a test more where
 * they mostly hit (single hair, curls, the aimed test pairs). */
#ifndef BRT_BUDAN_EARLY_CULL
#define BRT_BUDAN_EARLY_CULL 1
#endif
/* A piece that reaches the depth cap with two or more sign variations is split further
 * without the stack (brt_budan_deeper): at most BRT_BUDAN_CAP_LEVELS more levels, and no more
 * splits once BRT_BUDAN_CAP_EVALS evaluations of F's data are spent, which bounds the cost where
 * rounding keeps the counts up. 16 levels take a piece at the default cap to float32's
 * resolution in t. */
#ifndef BRT_BUDAN_CAP_LEVELS
#define BRT_BUDAN_CAP_LEVELS 16
#endif
#ifndef BRT_BUDAN_CAP_EVALS
#define BRT_BUDAN_CAP_EVALS 64
#endif
/* At most 3 slab intervals are pushed; every split then pops one entry and pushes two. */
#define BRT_BUDAN_STACK (BRT_BUDAN_MAX_DEPTH + 3)

/* The segment in the ray-centric frame, relative to the ray origin:
 * q(t) = ex.(C(t) - o) (quadratic: ex.A3 is zero by construction and never computed),
 * c(t) = ey.(C(t) - o) (cubic), z(t) = dh.(C(t) - o) (cubic, the foot point along the ray), as
 * power-basis coefficients, plus the data at t = 1 taken from the control points
 * (C'(1) = 3(P3 - P2), C''(1) = 6(P3 - 2P2 + P1)), so that exact zeros there stay zero. */
typedef struct brt_budan_seg {
    float q[3], c[4], z[4];
    float q1[3], c1[3], z1[2]; /* value, first and second derivative at t = 1 */
    float r[4];                /* radii at the control points */
    float inv_dlen;            /* 1 / |d|: z / |d| is the ray parameter s */
    float wmax;                /* culling half-width: the largest radius */
    float pad;                 /* rounding allowance of q, c and z (see brt_budan_setup) */
} brt_budan_seg;

/* Values and derivatives of q, c, z at one parameter. */
typedef struct brt_budan_pt {
    float q, dq, ddq, c, dc, ddc, z, dz;
} brt_budan_pt;

/* q and c re-expanded about a bracket's midpoint (Taylor coefficients), for the refinement. */
typedef struct brt_budan_local {
    float q0, q1, q2, c0, c1, c2, c3;
} brt_budan_local;

/* Ray-centric frame (docs/algorithm.md, "budan", step 2): ex = normalize(dh x A3),
 * re-orthogonalized against dh (normalizing a tiny cross product amplifies its rounding, which
 * would leak z into q), and ey = dh x ex. The arbitrary basis is used only when the cross
 * product is exactly zero (A3 = 0 or A3 parallel to d): every switch-over threshold tried
 * produced wrong hits. */
BRT_INLINE void brt_budan_frame(float3 dh, float3 a3, float3 *ex, float3 *ey)
{
    float3 x;
    if (!brt_unit_cross(dh, a3, &x)) {
        brt_basis_perp(dh, ex, ey);
        return;
    }
    x = brt_normalize3(x - dot(x, dh) * dh);
    *ex = x;
    *ey = cross(dh, x);
}

/* The part of the setup that the slab test needs: translate (before projecting, so that curves
 * far from the world origin keep their digits), build the frame, project the quadratic q, and
 * the culling width. `dlen` is |d| > 0, dh = d / |d|. The power-basis vectors A0..A3 are
 * returned for brt_budan_setup_rest(), which runs only when the slab leaves something to search. */
BRT_INLINE void brt_budan_setup_q(float3 org, float3 dh, float dlen, float4 p0, float4 p1,
                                  float4 p2, float4 p3, brt_budan_seg *g, float3 *ex, float3 *ey,
                                  float3 A[4])
{
    A[0] = p0.xyz - org;
    A[1] = 3.0f * (p1.xyz - p0.xyz);
    A[2] = 3.0f * ((p2.xyz - p1.xyz) - (p1.xyz - p0.xyz));
    A[3] = (p3.xyz - p0.xyz) + 3.0f * (p1.xyz - p2.xyz);
    brt_budan_frame(dh, A[3], ex, ey);
    g->q[0] = dot(*ex, A[0]);
    g->q[1] = dot(*ex, A[1]);
    g->q[2] = dot(*ex, A[2]);
    g->r[0] = p0.w;
    g->r[1] = p1.w;
    g->r[2] = p2.w;
    g->r[3] = p3.w;
    g->inv_dlen = 1.0f / dlen;
    g->wmax = fmax(fmax(p0.w, p1.w), fmax(p2.w, p3.w));
    /* Each coefficient is a 3-term dot product with a frame vector that is itself a few ulps off,
     * and Horner on [0,1] adds one rounding per term: the evaluated q, c, z are within about
     * 8u * sum|A_k| (u = 2^-24) of the exact projections. Culling uses w_max + pad so that it
     * never drops a true minimum; acceptance uses the unpadded radius. */
    g->pad = 4.0f * FLT_EPSILON *
             (brt_max_abs3(A[0]) + brt_max_abs3(A[1]) + brt_max_abs3(A[2]) + brt_max_abs3(A[3])) *
             1.7320508f;
}

/* The rest of the setup: c and z, and the data at t = 1 from the control points. */
BRT_INLINE void brt_budan_setup_rest(float3 org, float4 p1, float4 p2, float4 p3, float3 dh,
                                     float3 ex, float3 ey, const float3 A[4], brt_budan_seg *g)
{
    const float3 e0 = p3.xyz - org;
    const float3 e1 = 3.0f * (p3.xyz - p2.xyz);
    const float3 e2 = 6.0f * ((p3.xyz - p2.xyz) - (p2.xyz - p1.xyz));
    for (int k = 0; k < 4; ++k) {
        g->c[k] = dot(ey, A[k]);
        g->z[k] = dot(dh, A[k]);
    }
    g->q1[0] = dot(ex, e0);
    g->q1[1] = dot(ex, e1);
    g->q1[2] = dot(ex, e2);
    g->c1[0] = dot(ey, e0);
    g->c1[1] = dot(ey, e1);
    g->c1[2] = dot(ey, e2);
    g->z1[0] = dot(dh, e0);
    g->z1[1] = dot(dh, e1);
}

/* The whole setup (both parts), for callers that want every coefficient. */
BRT_INLINE brt_budan_seg brt_budan_setup(float3 org, float3 dir, float dlen, float4 p0, float4 p1,
                                         float4 p2, float4 p3)
{
    brt_budan_seg g;
    float3 ex, ey, A[4];
    const float3 dh = dir / dlen;
    brt_budan_setup_q(org, dh, dlen, p0, p1, p2, p3, &g, &ex, &ey, A);
    brt_budan_setup_rest(org, p1, p2, p3, dh, ex, ey, A, &g);
    return g;
}

/* q, c, z and their derivatives at t by Horner; at t = 1 from the control-point end data. */
BRT_INLINE brt_budan_pt brt_budan_eval(const brt_budan_seg *g, float t)
{
    brt_budan_pt p;
    if (t == 1.0f) {
        p.q = g->q1[0];
        p.dq = g->q1[1];
        p.ddq = g->q1[2];
        p.c = g->c1[0];
        p.dc = g->c1[1];
        p.ddc = g->c1[2];
        p.z = g->z1[0];
        p.dz = g->z1[1];
        return p;
    }
    p.q = fma(fma(g->q[2], t, g->q[1]), t, g->q[0]);
    p.dq = fma(2.0f * g->q[2], t, g->q[1]);
    p.ddq = 2.0f * g->q[2];
    p.c = fma(fma(fma(g->c[3], t, g->c[2]), t, g->c[1]), t, g->c[0]);
    p.dc = fma(fma(3.0f * g->c[3], t, 2.0f * g->c[2]), t, g->c[1]);
    p.ddc = fma(6.0f * g->c[3], t, 2.0f * g->c[2]);
    p.z = fma(fma(fma(g->z[3], t, g->z[2]), t, g->z[1]), t, g->z[0]);
    p.dz = fma(fma(3.0f * g->z[3], t, 2.0f * g->z[2]), t, g->z[1]);
    return p;
}

/* (F, F', F'') with F = D'/2 = q q' + c c' (a quintic) and q''' = 0 (docs/algorithm.md,
 * "budan", step 5). c3 is the cubic coefficient of c, so c''' = 6 c3. */
BRT_INLINE float3 brt_budan_fdata(brt_budan_pt p, float c3)
{
    const float f = fma(p.q, p.dq, p.c * p.dc);
    const float df = fma(p.dq, p.dq, fma(p.q, p.ddq, fma(p.dc, p.dc, p.c * p.ddc)));
    const float ddf = fma(3.0f, fma(p.dq, p.ddq, p.dc * p.ddc), 6.0f * c3 * p.c);
    return (float3)(f, df, ddf);
}

/* Roots of A t^2 + B t + C in the open interval (0,1), appended to pts[np..]; returns the new
 * count. Stable form q = -(B + sign(B) sqrt(disc))/2, roots q/A and C/q. */
BRT_INLINE int brt_quad_roots01(float A, float B, float C, float *pts, int np)
{
    if (A == 0.0f) {
        if (B != 0.0f) {
            const float r = -C / B;
            if (r > 0.0f && r < 1.0f)
                pts[np++] = r;
        }
        return np;
    }
    const float disc = fma(B, B, -4.0f * A * C);
    if (disc < 0.0f)
        return np;
    const float s = -0.5f * (B + copysign(sqrt(disc), B));
    const float r1 = s / A;
    const float r2 = (s != 0.0f) ? C / s : r1;
    if (r1 > 0.0f && r1 < 1.0f)
        pts[np++] = r1;
    if (r2 > 0.0f && r2 < 1.0f && r2 != r1)
        pts[np++] = r2;
    return np;
}

/* The parameter intervals of [0,1] on which |q(t)| <= W, q quadratic (docs/algorithm.md,
 * "budan", step 3): the roots of q = +W and q = -W sorted with 0 and 1, pieces kept by their
 * midpoint, neighbours merged. Exactly at most two intervals; three slots absorb rounding.
 * Returns the count and writes [iv[2i], iv[2i+1]]. No interval: the ray misses. */
BRT_INLINE int brt_budan_slab(const float q[3], float W, float iv[6])
{
    float pts[6];
    int np = 0;
    pts[np++] = 0.0f;
    np = brt_quad_roots01(q[2], q[1], q[0] - W, pts, np);
    np = brt_quad_roots01(q[2], q[1], q[0] + W, pts, np);
    pts[np++] = 1.0f;
    for (int i = 2; i < np - 1; ++i) {
        const float v = pts[i];
        int j = i - 1;
        while (j > 0 && pts[j] > v) {
            pts[j + 1] = pts[j];
            --j;
        }
        pts[j + 1] = v;
    }
    int n = 0;
    for (int i = 0; i + 1 < np; ++i) {
        const float a = pts[i], b = pts[i + 1];
        if (!(b > a))
            continue;
        const float m = 0.5f * (a + b);
        const float qm = fma(fma(q[2], m, q[1]), m, q[0]);
        if (!(fabs(qm) <= W))
            continue;
        if (n > 0 && iv[2 * n - 1] == a) {
            iv[2 * n - 1] = b;
        } else if (n < 3) {
            iv[2 * n] = a;
            iv[2 * n + 1] = b;
            ++n;
        }
    }
    return n;
}

/* Vincent/Alesina-Galuzzi vector of F on [a, a + h] from (F, F', F'') at both ends
 * (docs/algorithm.md, "budan", step 5): the coefficients of (1+x)^5 g(1/(1+x)) with
 * g(u) = F(a + h u), which are (b5, 5b4, 10b3, 10b2, 5b1, b0) in terms of g's Bernstein
 * coefficients. */
BRT_INLINE void brt_budan_vag(float3 ea, float3 eb, float h, float v[6])
{
    const float a1 = ea.x, a2 = h * ea.y, a3 = h * h * ea.z;
    const float b1 = eb.x, b2 = h * eb.y, b3 = h * h * eb.z;
    v[0] = b1;
    v[1] = fma(5.0f, b1, -b2);
    v[2] = fma(10.0f, b1, fma(-4.0f, b2, 0.5f * b3));
    v[3] = fma(10.0f, a1, fma(4.0f, a2, 0.5f * a3));
    v[4] = fma(5.0f, a1, a2);
    v[5] = a1;
}

/* Sign variations of v[0..5], zeros skipped (Descartes' rule: an upper bound on the roots of F
 * in the open interval, of the same parity). */
BRT_INLINE int brt_sign_changes6(const float v[6])
{
    int n = 0, last = 0;
    for (int i = 0; i < 6; ++i) {
        const int s = brt_sign(v[i]);
        if (s != 0) {
            n += (last != 0 && s != last);
            last = s;
        }
    }
    return n;
}

/* F at local parameter u about the bracket midpoint; also returns q(u) and c(u). */
BRT_INLINE float brt_budan_flocal(const brt_budan_local *l, float u, float *q, float *c)
{
    *q = fma(fma(l->q2, u, l->q1), u, l->q0);
    *c = fma(fma(fma(l->c3, u, l->c2), u, l->c1), u, l->c0);
    const float dq = fma(2.0f * l->q2, u, l->q1);
    const float dc = fma(fma(3.0f * l->c3, u, 2.0f * l->c2), u, l->c1);
    return fma(*q, dq, *c * dc);
}

/* One Ridders step on a bracket [lo, hi] with f(lo) < 0 < f(hi) and fm = f((lo + hi)/2):
 * x = m - (m - lo) fm / sqrt(fm^2 - f(lo) f(hi)), clamped into the bracket. The step does not
 * depend on the scale of f, so the three values are first scaled by a power of two to the
 * order of 1: their squares can then neither overflow nor underflow at any segment size (and
 * where neither version under- or overflows, the bits are the same). */
BRT_INLINE float brt_ridders_step(float lo, float hi, float flo, float fhi, float fm)
{
    const float m = 0.5f * (lo + hi);
    const float big = fmax(fmax(fabs(flo), fabs(fhi)), fabs(fm));
    if (big > 0.0f && isfinite(big)) {
        const int k = -ilogb(big);
        flo = ldexp(flo, k);
        fhi = ldexp(fhi, k);
        fm = ldexp(fm, k);
    }
    const float s = sqrt(fma(fm, fm, -flo * fhi));
    const float x = (s > 0.0f) ? m - (m - lo) * (fm / s) : m;
    return clamp(x, lo, hi);
}

/* Refines the isolated minimum in [a, b] (F below zero just right of a, above zero just left
 * of b; fa, fb the values, either possibly an exact zero at a zero-tangent curve end): q and c
 * are re-expanded about the midpoint (3x better on thin radii; docs/algorithm.md, "budan",
 * step 8), the bracket is bisected BRT_BUDAN_K times, and one Ridders step is taken. An end
 * where F is exactly zero cannot anchor the Ridders step, so it is bisected away first. Returns
 * t and q(t), c(t). */
BRT_INLINE float brt_budan_refine(const brt_budan_seg *g, float a, float b, float fa, float fb,
                              float *q, float *c)
{
    const float m0 = 0.5f * (a + b);
    const brt_budan_pt pm = brt_budan_eval(g, m0);
    brt_budan_local l;
    l.q0 = pm.q;
    l.q1 = pm.dq;
    l.q2 = g->q[2];
    l.c0 = pm.c;
    l.c1 = pm.dc;
    l.c2 = 0.5f * pm.ddc;
    l.c3 = g->c[3];
    float lo = a - m0, hi = b - m0, flo = fa, fhi = fb;
    /* Each step by selects rather than branches (the sign of F at the midpoint is a coin toss
     * to a branch predictor). An exact root u closes the bracket on itself, [u, u] with F = 0 at
     * both ends, and is returned below with q, c at it. */
    for (int k = 0; k < BRT_BUDAN_K + 24; ++k) {
        if (k >= BRT_BUDAN_K && flo != 0.0f && fhi != 0.0f)
            break;
        const float u = 0.5f * (lo + hi);
        const float fu = brt_budan_flocal(&l, u, q, c);
        const int left = fu <= 0.0f, right = !(fu < 0.0f); /* NaN: right, as a branch had it */
        lo = left ? u : lo;
        flo = left ? fu : flo;
        hi = right ? u : hi;
        fhi = right ? fu : fhi;
        if (lo == hi)
            break;
    }
    const float um = 0.5f * (lo + hi);
    const float fm = brt_budan_flocal(&l, um, q, c);
    if (flo == 0.0f || fhi == 0.0f)
        return m0 + um;
    const float x = brt_ridders_step(lo, hi, flo, fhi, fm);
    brt_budan_flocal(&l, x, q, c);
    return m0 + x;
}

/* Acceptance (docs/algorithm.md, "budan", step 9): D(t) <= w(t)^2 and s = z(t)/|d| in
 * [tmin, tmax]; the smallest s wins. */
BRT_INLINE void brt_budan_accept(const brt_budan_seg *g, float t, float q, float c, float z,
                             float tmin, float tmax, brt_pair_hit *best)
{
    const float w = brt_bernstein3(g->r[0], g->r[1], g->r[2], g->r[3], t);
    const float d2 = fma(q, q, c * c);
    const float s = z * g->inv_dlen;
    if (d2 <= w * w && s >= tmin && s <= tmax && s < best->s) {
        best->t = t;
        best->s = s;
        best->dist = sqrt(d2);
        best->hit = 1u;
    }
}

/* Whether a point where F is exactly zero is a minimum of D: F changes sign from - to + across
 * it exactly when its first non-zero derivative there has odd order and is positive. e holds
 * (F, F', F'') at the point and p its q and c data; with q''' = 0 the higher derivatives are
 * F''' = 3 q''^2 + 3 c''^2 + 4 c' c''', F'''' = 10 c'' c''' and F^(5) = 10 c'''^2 >= 0, where
 * c''' = 6 c3. All of them zero: F vanishes identically (a constant distance), and no point is
 * a minimum of its own (brt_budan_intersect_frame takes t = 0 for that). */
BRT_INLINE int brt_budan_zero_is_min(brt_budan_pt p, float3 e, float c3)
{
    if (e.y != 0.0f)
        return e.y > 0.0f;
    if (e.z != 0.0f)
        return 0;
    const float f3 = fma(3.0f, fma(p.ddq, p.ddq, p.ddc * p.ddc), 24.0f * c3 * p.dc);
    if (f3 != 0.0f)
        return f3 > 0.0f;
    if (c3 * p.ddc != 0.0f)
        return 0;
    return c3 != 0.0f;
}

/* An inner point m of a piece (a split point of the main loop or of brt_budan_deeper) where F is
 * exactly zero: a root of F lies on m itself. Both sides then see its sign change at one of
 * their ends, and neither can bracket it, so it is decided here, as the curve ends are: by the
 * first non-zero derivative of F on each side, and accepted at m itself when it is a minimum.
 * No parameter is better in float32: F rounds to zero at m. */
BRT_INLINE void brt_budan_on_point(const brt_budan_seg *g, float m, brt_budan_pt p, float3 e,
                                   float tmin, float tmax, brt_pair_hit *best)
{
    if (e.x == 0.0f && brt_budan_zero_is_min(p, e, g->c[3]))
        brt_budan_accept(g, m, p.q, p.c, p.z, tmin, tmax, best);
}

/* A bracket [a, b] of a minimum (F < 0 just right of a, > 0 just left of b), refined and
 * offered for acceptance. */
BRT_INLINE void brt_budan_bracket(const brt_budan_seg *g, float a, float b, float fa, float fb,
                                  float tmin, float tmax, brt_pair_hit *best)
{
    float q, c;
    const float t = brt_budan_refine(g, a, b, fa, fb, &q, &c);
    brt_budan_accept(g, t, q, c, brt_budan_eval(g, t).z, tmin, tmax, best);
}

/* A bound on the rounding of F = q q' + c c' as brt_budan_fdata evaluates it at t from the
 * power-basis coefficients: each of q, c and their derivatives is within 4 u (u = 2^-24) times
 * the sum of its terms' magnitudes (their own rounding and Horner's), and F within the sum of
 * those bounds times the other factor. The frame's own error is not in it: it moves the whole
 * polynomial smoothly (the float32 band of the input), while this is what can flip the sign of
 * F from one point to the next. */
BRT_INLINE float brt_budan_fnoise(const brt_budan_seg *g, brt_budan_pt p, float t)
{
    const float nq = fma(fma(fabs(g->q[2]), t, fabs(g->q[1])), t, fabs(g->q[0]));
    const float ndq = fma(2.0f * fabs(g->q[2]), t, fabs(g->q[1]));
    const float nc =
        fma(fma(fma(fabs(g->c[3]), t, fabs(g->c[2])), t, fabs(g->c[1])), t, fabs(g->c[0]));
    const float ndc = fma(fma(3.0f * fabs(g->c[3]), t, 2.0f * fabs(g->c[2])), t, fabs(g->c[1]));
    return 2.0f * FLT_EPSILON *
           (nq * fabs(p.dq) + nc * fabs(p.dc) + fabs(p.q) * ndq + fabs(p.c) * ndc);
}

/* A leaf [x0, x1] of brt_budan_deeper with the same sign sigma of F just inside both ends that
 * still has two or more sign variations: it can hold a maximum of D and a minimum (F crosses
 * to -sigma and back), or merely a place where F comes close to zero without crossing (a
 * double root, or a complex pair nearby: a stationary inflection of D, no minimum). Only a
 * point where F has the sign -sigma tells them apart, and the likeliest one is F's extremum in
 * the leaf, so that is searched for: bisection on the sign of F', which points towards it. The
 * first point where F has the sign -sigma by more than its rounding (brt_budan_fnoise; within
 * it, an exact zero included, the sign of F is no evidence) closes a bracket of the minimum
 * with the far end (sigma > 0) or the near end (sigma < 0), which is refined. Without one at
 * float32's resolution in t, the leaf holds no minimum that float32 resolves. */
BRT_INLINE void brt_budan_extremum(const brt_budan_seg *g, float x0, float x1, float3 e0,
                                   float3 e1, int sigma, float tmin, float tmax,
                                   brt_pair_hit *best)
{
    float lo = x0, hi = x1;
    for (int k = 0; k < 24; ++k) {
        const float u = 0.5f * (lo + hi);
        if (!(u > lo && u < hi))
            return;
        const brt_budan_pt p = brt_budan_eval(g, u);
        const float3 e = brt_budan_fdata(p, g->c[3]);
        const float noise = brt_budan_fnoise(g, p, u);
        if (sigma * e.x < -noise) {
            if (sigma > 0)
                brt_budan_bracket(g, u, x1, e.x, e1.x, tmin, tmax, best);
            else
                brt_budan_bracket(g, x0, u, e0.x, e.x, tmin, tmax, best);
            return;
        }
        if (!(sigma * e.x > noise) || e.y == 0.0f)
            return; /* F within its rounding of zero, or F's extremum itself, of the sign sigma */
        if (sigma * e.y < 0.0f)
            lo = u;
        else
            hi = u;
    }
}

/* A piece [a, b] that still has two or more sign variations at the depth cap. Its end signs
 * alone can miss a minimum (a maximum and a minimum between ends of one sign, or two minima
 * around a maximum between a bracket's ends), so instead of being dropped it is split further,
 * by the same rule, without the stack: a depth-first walk over its dyadic sub-intervals (level
 * L, index i: [a + i h / 2^L, a + (i + 1) h / 2^L]), which needs only the current interval's
 * left end (carried over from the interval before) and costs one evaluation of F's data per
 * interval, at its right end (a right half's is its parent's, evaluated again: the walk keeps
 * no stack of them). It stops splitting at BRT_BUDAN_CAP_LEVELS more levels, at float32's
 * resolution in t, or once BRT_BUDAN_CAP_EVALS evaluations are spent, and then only finishes
 * the right halves still open, one a level: at most BRT_BUDAN_CAP_EVALS + BRT_BUDAN_CAP_LEVELS
 * evaluations, however long rounding keeps the counts up (F near zero over a stretch). Each
 * interval it does not split is decided as a leaf of the main loop is, an exact zero of F on a
 * split point as there (brt_budan_on_point), and a leaf whose ends have one sign but that still
 * has two or more variations is searched for a bracket (brt_budan_extremum). */
BRT_INLINE void brt_budan_deeper(const brt_budan_seg *g, float a, float b, float3 ea, float3 eb,
                                 float tmin, float tmax, brt_pair_hit *best)
{
    const float h = b - a;
    float x0 = a;
    float3 e0 = ea;
    int level = 0, evals = 0;
    uint idx = 0;
    for (;;) {
        float x1 = b;
        float3 e1 = eb;
        if (idx + 1u < (1u << level)) {
            x1 = fma((float)(idx + 1u), ldexp(h, -level), a);
            const brt_budan_pt p1 = brt_budan_eval(g, x1);
            e1 = brt_budan_fdata(p1, g->c[3]);
            ++evals;
            if (x1 > x0 && x1 < b)
                brt_budan_on_point(g, x1, p1, e1, tmin, tmax, best);
        }
        float v[6];
        brt_budan_vag(e0, e1, x1 - x0, v);
        const int nv = brt_sign_changes6(v);
        if (nv >= 2 && level < BRT_BUDAN_CAP_LEVELS && evals < BRT_BUDAN_CAP_EVALS) {
            const float xm = fma((float)(2u * idx + 1u), ldexp(h, -(level + 1)), a);
            if (xm > x0 && xm < x1) {
                ++level; /* the left half next: same left end */
                idx *= 2u;
                continue;
            }
        }
        const int s0 = brt_first_sign3(e0.x, e0.y, e0.z);
        const int s1 = brt_first_sign3(e1.x, -e1.y, e1.z);
        if (s0 < 0 && s1 > 0)
            brt_budan_bracket(g, x0, x1, e0.x, e1.x, tmin, tmax, best);
        else if (nv >= 2 && s0 == s1 && s0 != 0)
            brt_budan_extremum(g, x0, x1, e0, e1, s0, tmin, tmax, best);
        /* The next interval: up past every right half just finished, then the right sibling. */
        while (idx & 1u) {
            idx >>= 1;
            --level;
        }
        if (level == 0)
            return;
        ++idx;
        x0 = x1;
        e0 = e1;
    }
}

/* Bounds of a cubic on [t0, t0 + h] from its values and derivatives at the ends: the min and
 * max of its Bernstein coefficients there. */
BRT_INLINE float2 brt_cubic_bound(float v0, float d0, float v1, float d1, float h)
{
    const float b1 = fma(h / 3.0f, d0, v0);
    const float b2 = fma(-h / 3.0f, d1, v1);
    return (float2)(fmin(fmin(v0, v1), fmin(b1, b2)), fmax(fmax(v0, v1), fmax(b1, b2)));
}

/* The method itself, with the early hull cull (hull != 0) or without it (the lanes' cull of
 * kernels/lanes.cl, which holds the same test, came first). */
BRT_INLINE brt_pair_hit brt_budan_solve(const brt_ray_frame *f, float tmin, float tmax, float4 p0,
                                        float4 p1, float4 p2, float4 p3, uint ends, int hull)
{
    brt_pair_hit best;
    best.t = NAN;
    best.s = INFINITY;
    best.dist = NAN;
    best.hit = 0u;
    const float3 org = f->org, dh = f->dh;
    const float dlen = f->dlen;
    /* Under BRT_STAGE (`clbench stages`): stop after stage k, a pair that passed it marked.
     * 0 and 1: the kernel and the loads (where no lanes' cull runs: the lanes' pairs kernel
     * stops those builds itself); 2: the hull cull; 3: the frame and the q slab; 4: the c and
     * z bounds (what reaches root isolation). */
#define BRT_BUDAN_STAGE_END(k)                                                                     \
    if (BRT_STAGE_AT(k))                                                                           \
        return brt_pair_marked();
    BRT_BUDAN_STAGE_END(0)
    BRT_BUDAN_STAGE_END(1)
    if (!(dlen > 0.0f)) {
        best.s = NAN;
        return best;
    }
    /* Exact early cull, before any frame is built: the curve lies in its control points'
     * hull, so if the hull projected on any plane perpendicular to the ray misses the square
     * of half-side w_max around the ray, or its depth range misses [tmin, tmax], nothing can
     * hit. Most candidate segments a BVH yields end here. */
    if (hull) {
        const float3 bx = f->bx, by = f->by;
        const float3 v0 = p0.xyz - org, v1 = p1.xyz - org, v2 = p2.xyz - org, v3 = p3.xyz - org;
        const float4 px = (float4)(dot(bx, v0), dot(bx, v1), dot(bx, v2), dot(bx, v3));
        const float4 py = (float4)(dot(by, v0), dot(by, v1), dot(by, v2), dot(by, v3));
        const float4 pz = (float4)(dot(dh, v0), dot(dh, v1), dot(dh, v2), dot(dh, v3));
        const float m = fmax(fmax(p0.w, p1.w), fmax(p2.w, p3.w)) +
                        4.0f * FLT_EPSILON * (brt_max_abs3(v0) + brt_max_abs3(v1) +
                                              brt_max_abs3(v2) + brt_max_abs3(v3));
        const float xlo = fmin(fmin(px.x, px.y), fmin(px.z, px.w));
        const float xhi = fmax(fmax(px.x, px.y), fmax(px.z, px.w));
        const float ylo = fmin(fmin(py.x, py.y), fmin(py.z, py.w));
        const float yhi = fmax(fmax(py.x, py.y), fmax(py.z, py.w));
        const float zlo0 = fmin(fmin(pz.x, pz.y), fmin(pz.z, pz.w));
        const float zhi0 = fmax(fmax(pz.x, pz.y), fmax(pz.z, pz.w));
        if (xlo > m || xhi < -m || ylo > m || yhi < -m || zhi0 < tmin * dlen - m ||
            zlo0 > tmax * dlen + m) {
            best.s = NAN;
            return best;
        }
    }
    BRT_BUDAN_STAGE_END(2)
    brt_budan_seg g;
    float3 ex, ey, A[4];
    brt_budan_setup_q(org, dh, dlen, p0, p1, p2, p3, &g, &ex, &ey, A);
    const float W = g.wmax + g.pad;

    /* The q slab first: most candidate segments of a ray end here. */
    float iv[6];
    const int n = brt_budan_slab(g.q, W, iv);
    if (n == 0) {
        best.s = NAN;
        return best;
    }
    BRT_BUDAN_STAGE_END(3)
    brt_budan_setup_rest(org, p1, p2, p3, dh, ex, ey, A, &g);

    float st_a[BRT_BUDAN_STACK], st_b[BRT_BUDAN_STACK];
    float3 st_ea[BRT_BUDAN_STACK], st_eb[BRT_BUDAN_STACK];
    int st_depth[BRT_BUDAN_STACK];
    int sp = 0;
    const float zlo = tmin * dlen - g.pad, zhi = tmax * dlen + g.pad;
    for (int i = n - 1; i >= 0; --i) {
        const float t0 = iv[2 * i], t1 = iv[2 * i + 1], h = t1 - t0;
        const brt_budan_pt e0 = brt_budan_eval(&g, t0), e1 = brt_budan_eval(&g, t1);
        /* The c slab: the interval's rectangle must reach the band |c| <= W. */
        const float2 cb = brt_cubic_bound(e0.c, e0.dc, e1.c, e1.dc, h);
        if (cb.x > W || cb.y < -W)
            continue;
        /* The ray's own extent: the foot point must be able to lie in [tmin, tmax]. */
        const float2 zb = brt_cubic_bound(e0.z, e0.dz, e1.z, e1.dz, h);
        if (zb.y < zlo || zb.x > zhi)
            continue;
        st_a[sp] = t0;
        st_b[sp] = t1;
        st_ea[sp] = brt_budan_fdata(e0, g.c[3]);
        st_eb[sp] = brt_budan_fdata(e1, g.c[3]);
        /* A joint's F as the joint rule sees it (math.cl, brt_joint_f): the same sign from
         * both of its segments, and exactly 0 where it is zero within rounding. */
        if (t0 == 0.0f && !(ends & BRT_END_T0)) {
            const float3 T = p1.xyz - p0.xyz;
            st_ea[sp].x = brt_joint_f(st_ea[sp].x, 3.0f * brt_joint_noise(org, p0.xyz, T), 1,
                                      org, dh, p0.xyz, T);
        }
        if (t1 == 1.0f && !(ends & BRT_END_T1)) {
            const float3 T = p3.xyz - p2.xyz;
            st_eb[sp].x = brt_joint_f(st_eb[sp].x, 3.0f * brt_joint_noise(org, p3.xyz, T), 1,
                                      org, dh, p3.xyz, T);
        }
        st_depth[sp] = 0;
        ++sp;
    }

    if (sp > 0)
        BRT_BUDAN_STAGE_END(4)
#undef BRT_BUDAN_STAGE_END
    while (sp > 0) {
        --sp;
        const float a = st_a[sp], b = st_b[sp];
        const float3 ea = st_ea[sp], eb = st_eb[sp];
        const int depth = st_depth[sp];
        float v[6];
        brt_budan_vag(ea, eb, b - a, v);
        const int nv = brt_sign_changes6(v);
        if (nv >= 2 && depth < BRT_BUDAN_MAX_DEPTH) {
            const float m = 0.5f * (a + b);
            const brt_budan_pt pm = brt_budan_eval(&g, m);
            const float3 em = brt_budan_fdata(pm, g.c[3]);
            /* A root of F exactly on m is at an end of both halves: neither would refine it. */
            if (m > a && m < b)
                brt_budan_on_point(&g, m, pm, em, tmin, tmax, &best);
            st_a[sp] = m;
            st_b[sp] = b;
            st_ea[sp] = em;
            st_eb[sp] = eb;
            st_depth[sp] = depth + 1;
            ++sp;
            st_a[sp] = a;
            st_b[sp] = m;
            st_ea[sp] = ea;
            st_eb[sp] = em;
            st_depth[sp] = depth + 1;
            ++sp;
            continue;
        }
        /* The sign of F just inside each end, by its first non-zero derivative (an exact zero
         * marks a zero tangent, P0 == P1 or P2 == P3; docs/algorithm.md, "budan", step 6). */
        const int sa = brt_first_sign3(ea.x, ea.y, ea.z);
        const int sb = brt_first_sign3(eb.x, -eb.y, eb.z);
        /* F and two derivatives vanishing at both ends of an interval without sign variations:
         * the distance is constant (a zero-length segment, all control points equal). Its
         * minimum is taken at t = 0, the reference's convention. */
        const int flat = sa == 0 && sb == 0 && nv == 0;
        /* F, F' and F'' all zero at t = 0 (a zero tangent, the ray through P0): the sign just
         * inside is F''' = 3 q''^2 + 3 c''^2 + 4 c' c''' there. */
        const int sa3 = sa != 0 || a != 0.0f
                            ? sa
                            : brt_sign(fma(12.0f, fma(g.q[2], g.q[2], g.c[2] * g.c[2]),
                                           24.0f * g.c[1] * g.c[3]));
        /* A joint where F is zero (the joint rule) is the later segment's: its t = 0 counts as
         * an end point then, and the earlier segment's t = 1 never does. */
        if (a == 0.0f && ((ends & BRT_END_T0) || ea.x == 0.0f) && (sa3 > 0 || flat))
            brt_budan_accept(&g, 0.0f, g.q[0], g.c[0], g.z[0], tmin, tmax, &best);
        if (b == 1.0f && (ends & BRT_END_T1) && sb < 0)
            brt_budan_accept(&g, 1.0f, g.q1[0], g.c1[0], g.z1[0], tmin, tmax, &best);
        if (nv >= 2) /* at the depth cap */
            brt_budan_deeper(&g, a, b, ea, eb, tmin, tmax, &best);
        else if (sa < 0 && sb > 0)
            brt_budan_bracket(&g, a, b, ea.x, eb.x, tmin, tmax, &best);
    }
    if (!best.hit)
        best.s = NAN;
    return best;
}

/* brt_budan_intersect_frame() : the distance-semantics hit of the ray of frame f (o + s d, s in
 * [tmin, tmax]) with the segment P0..P3 (xyz = point, w = radius): the local minimum of the
 * distance from C(t) to the ray's line with the smallest s among those within the radius.
 * `ends` (BRT_END_T0 | BRT_END_T1) says which curve ends may count as end-point minima. A zero
 * or non-finite d never hits. */
BRT_INLINE brt_pair_hit brt_budan_intersect_frame(const brt_ray_frame *f, float tmin, float tmax,
                                                  float4 p0, float4 p1, float4 p2, float4 p3,
                                                  uint ends)
{
    return brt_budan_solve(f, tmin, tmax, p0, p1, p2, p3, ends, BRT_BUDAN_EARLY_CULL);
}

/* ... for a segment that the lanes' cull let through: the same answer, without the hull cull
 * that the lanes' holds. */
BRT_INLINE brt_pair_hit brt_budan_intersect_survivor(const brt_ray_frame *f, float tmin,
                                                     float tmax, float4 p0, float4 p1, float4 p2,
                                                     float4 p3, uint ends)
{
    return brt_budan_solve(f, tmin, tmax, p0, p1, p2, p3, ends, 0);
}

/* brt_budan_intersect() : brt_budan_intersect_frame() for one ray o + s d and one segment. */
BRT_INLINE brt_pair_hit brt_budan_intersect(float3 org, float3 dir, float tmin, float tmax,
                                        float4 p0, float4 p1, float4 p2, float4 p3, uint ends)
{
    const brt_ray_frame f = brt_ray_frame_make(org, dir);
    return brt_budan_intersect_frame(&f, tmin, tmax, p0, p1, p2, p3, ends);
}
