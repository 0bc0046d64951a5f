/* lanes.cl - one ray against BRT_LANES segments at once (or BRT_LANES rays, one segment each), in
 * the lanes of OpenCL vectors: an exact cull that runs before an intersector's own scalar code,
 * so that the many candidates that miss cost a share of one vector pass instead of a scalar
 * setup each. The cull decides only "cannot hit"; every lane it lets through is then handed to
 * the method's scalar intersector, unchanged, so answers are those of the scalar path bit for
 * bit (docs/algorithm.md, "Lanes").
 *
 * BRT_LANES (1, 4 or 8): the host sets it for its device (host/program.c: the device's
 * native float vector width on CPU devices, 1 elsewhere; BRT_LANES in the environment overrides).
 * With 1 nothing here is used and every method runs its scalar code alone. An OpenCL renderer
 * that embeds these kernels may define it, or leave the default, 1. */
#ifndef BRT_LANES
#define BRT_LANES 1
#endif

/* BRT_STAGE (defined only by `clbench stages`, which times the stages one build each): where the
 * work on a pair stops. A pair that passes stage k of a build with BRT_STAGE = k is written as
 * a miss marked hit = 2 (brt_pair_marked), any other as a miss: 0 the loads (and, in lanes, the
 * lanes' rays), 1 the lanes' cull, then budan's own stages (kernels/isect_budan.cl). */
#ifdef BRT_STAGE
#define BRT_STAGE_AT(k) (BRT_STAGE == (k))
#else
#define BRT_STAGE_AT(k) 0
#endif
BRT_INLINE brt_pair_hit brt_pair_marked(void)
{
    brt_pair_hit h = brt_pair_miss();
    h.hit = 2u;
    return h;
}

/* BRT_MOVMSK (default: on PoCL's CPU devices with AVX; -DBRT_MOVMSK=0 turns it off): the lanes
 * of a vector compare as the bits of one movmskps (clang's x86 builtin). Elsewhere the portable
 * code of brt_lane_bits8 / brt_lanes_bits. */
#ifndef BRT_MOVMSK
#if defined(BRT_POCL_CPU) && defined(__AVX__)
#define BRT_MOVMSK 1
#else
#define BRT_MOVMSK 0
#endif
#endif

/* The lanes of a mask (-1 or 0 each, as a vector compare gives) as the bits of a uint, lane k
 * bit k: with BRT_MOVMSK one movmskps, elsewhere an AND and an OR reduction. */
BRT_INLINE uint brt_lane_bits8(int8 in)
{
#if BRT_MOVMSK
    return (uint)__builtin_ia32_movmskps256(as_float8(in));
#else
    const uint8 b = as_uint8(in) & (uint8)(1u, 2u, 4u, 8u, 16u, 32u, 64u, 128u);
    const uint4 b4 = b.lo | b.hi;
    const uint2 b2 = b4.lo | b4.hi;
    return b2.x | b2.y;
#endif
}

BRT_INLINE uint brt_lane_bits4(int4 in)
{
#if BRT_MOVMSK
    return (uint)__builtin_ia32_movmskps(as_float4(in));
#else
    const uint4 b = as_uint4(in) & (uint4)(1u, 2u, 4u, 8u);
    const uint2 b2 = b.lo | b.hi;
    return b2.x | b2.y;
#endif
}

#if BRT_LANES > 1
#if BRT_LANES == 4
typedef float4 brt_fw;
typedef int4 brt_iw;
#define brt_lanes_bits brt_lane_bits4
/* The lanes of component `comp` of the vectors c[0..W): a transposition, by shuffles. */
#define BRT_LANES_T(c, comp) ((brt_fw)((c)[0].comp, (c)[1].comp, (c)[2].comp, (c)[3].comp))
#elif BRT_LANES == 8
typedef float8 brt_fw;
typedef int8 brt_iw;
#define brt_lanes_bits brt_lane_bits8
#define BRT_LANES_T(c, comp)                                                                       \
    ((brt_fw)((c)[0].comp, (c)[1].comp, (c)[2].comp, (c)[3].comp, (c)[4].comp, (c)[5].comp,        \
              (c)[6].comp, (c)[7].comp))
#else
#error "BRT_LANES must be 1, 4 or 8"
#endif

/* Halvings of each segment in the lanes' cull: its 2^BRT_LANES_HALVINGS pieces are culled one
 * by one (1 piece: the whole segment). */
#ifndef BRT_LANES_HALVINGS
#define BRT_LANES_HALVINGS 2
#endif
#define BRT_LANES_PIECES (1 << BRT_LANES_HALVINGS)

/* BRT_LANES_TRAVERSAL (default 0): 1 takes a leaf's segments through the lanes' cull in the
 * traversal too, W at a time, when it holds at least BRT_LANES_LEAF_MIN segments (default 2).
 * Off by default: the leaves hold one to a few segments, and on PoCL's CPU device the lanes'
 * loads, transposition and tests then cost more than the scalar hull cull they replace (whole
 * frames measured slower, docs/performance.md); the pairs kernel, whose lanes are all in use,
 * gains. The answers are the same either way. */
#ifndef BRT_LANES_TRAVERSAL
#define BRT_LANES_TRAVERSAL 0
#endif
#ifndef BRT_LANES_LEAF_MIN
#define BRT_LANES_LEAF_MIN 2
#endif

/* W segments as structure of arrays, lane l segment l: control point i's x, y, z and radius in
 * x[i], y[i], z[i], r[i]. */
typedef struct brt_lanes_segs {
    brt_fw x[4], y[4], z[4], r[4];
} brt_lanes_segs;

/* The segments of lanes 0..W in lanes: c[i][l] is control point i of lane l's segment (xyz,
 * radius in w). float4 loads rather than one float16 a segment, whose return by value some
 * targets' ABI warns about. */
BRT_INLINE brt_lanes_segs brt_lanes_segs_of(const float4 c[4][BRT_LANES])
{
    brt_lanes_segs s;
#pragma unroll
    for (int i = 0; i < 4; ++i) {
        s.x[i] = BRT_LANES_T(c[i], x);
        s.y[i] = BRT_LANES_T(c[i], y);
        s.z[i] = BRT_LANES_T(c[i], z);
        s.r[i] = BRT_LANES_T(c[i], w);
    }
    return s;
}

/* Compare-select min and max of lanes (NaN lanes: either operand, as brt_minf). */
BRT_INLINE brt_fw brt_minw(brt_fw a, brt_fw b)
{
    return a < b ? a : b;
}
BRT_INLINE brt_fw brt_maxw(brt_fw a, brt_fw b)
{
    return a > b ? a : b;
}
#define BRT_LANES_MIN4(a) brt_minw(brt_minw((a)[0], (a)[1]), brt_minw((a)[2], (a)[3]))
#define BRT_LANES_MAX4(a) brt_maxw(brt_maxw((a)[0], (a)[1]), brt_maxw((a)[2], (a)[3]))

/* The ray frame of W lanes: origin, unit direction h, the orthonormal pair (bx, by) that
 * brt_basis_perp gives, |d| and [tmin, tmax]. Broadcast from one brt_ray_frame (traversal), or
 * made lane by lane (the pairs kernels). */
typedef struct brt_lanes_ray {
    brt_fw ox, oy, oz, hx, hy, hz, bxx, bxy, bxz, byx, byy, byz, dlen, tmin, tmax;
} brt_lanes_ray;

BRT_INLINE brt_lanes_ray brt_lanes_ray_of(const brt_ray_frame *f, float tmin, float tmax)
{
    brt_lanes_ray r;
    r.ox = (brt_fw)(f->org.x);
    r.oy = (brt_fw)(f->org.y);
    r.oz = (brt_fw)(f->org.z);
    r.hx = (brt_fw)(f->dh.x);
    r.hy = (brt_fw)(f->dh.y);
    r.hz = (brt_fw)(f->dh.z);
    r.bxx = (brt_fw)(f->bx.x);
    r.bxy = (brt_fw)(f->bx.y);
    r.bxz = (brt_fw)(f->bx.z);
    r.byx = (brt_fw)(f->by.x);
    r.byy = (brt_fw)(f->by.y);
    r.byz = (brt_fw)(f->by.z);
    r.dlen = (brt_fw)(f->dlen);
    r.tmin = (brt_fw)(tmin);
    r.tmax = (brt_fw)(tmax);
    return r;
}

/* ... lane by lane from W rays (c[0][l]: org, tmin; c[1][l]: dir, tmax, as brt_ray holds them).
 * The frame needs only to be orthonormal to a few ulps (the cull's margins cover that), not
 * brt_ray_frame_make's bits. A lane whose direction is zero, tiny, huge or not finite gets a
 * NaN frame, which the cull lets through (to the scalar code, which decides it as it always
 * has). */
BRT_INLINE brt_lanes_ray brt_lanes_ray_load(const float4 c[2][BRT_LANES])
{
    brt_lanes_ray r;
    r.ox = BRT_LANES_T(c[0], x);
    r.oy = BRT_LANES_T(c[0], y);
    r.oz = BRT_LANES_T(c[0], z);
    r.tmin = BRT_LANES_T(c[0], w);
    const brt_fw dx = BRT_LANES_T(c[1], x), dy = BRT_LANES_T(c[1], y), dz = BRT_LANES_T(c[1], z);
    r.tmax = BRT_LANES_T(c[1], w);
    const brt_fw d2 = dx * dx + dy * dy + dz * dz;
    r.dlen = sqrt(d2);
    const brt_fw inv = 1.0f / r.dlen;
    /* A zero, tiny (|d|^2 subnormal: its sum lost digits), overflowing or non-finite |d|: a
     * NaN direction, and so a NaN basis below, which the cull lets through. */
    const brt_iw odd = !(d2 >= FLT_MIN && d2 < INFINITY);
    r.hx = odd ? (brt_fw)(NAN) : dx * inv;
    r.hy = odd ? (brt_fw)(NAN) : dy * inv;
    r.hz = odd ? (brt_fw)(NAN) : dz * inv;
    /* brt_basis_perp, lane by lane. */
    const brt_fw sg = copysign((brt_fw)(1.0f), r.hz);
    const brt_fw a = -1.0f / (sg + r.hz);
    const brt_fw b = r.hx * r.hy * a;
    r.bxx = 1.0f + sg * r.hx * r.hx * a;
    r.bxy = sg * b;
    r.bxz = -sg * r.hx;
    r.byx = b;
    r.byy = sg + r.hy * r.hy * a;
    r.byz = -r.hy;
    return r;
}

/* Whether the projections [lo, hi] on an axis can reach within thr of the ray's point (0): a
 * NaN anywhere lets the lane through. */
BRT_INLINE brt_iw brt_lanes_reach(brt_fw lo, brt_fw hi, brt_fw thr)
{
    return !(lo > thr || hi < -thr);
}

/* The four control values of a cubic in Bernstein form, halved at 1/2 (de Casteljau): the left
 * half's into a[0..3], the right half's into b[0..3]. */
BRT_INLINE void brt_lanes_halve(const brt_fw c[4], brt_fw a[4], brt_fw b[4])
{
    const brt_fw m01 = 0.5f * (c[0] + c[1]), m12 = 0.5f * (c[1] + c[2]);
    const brt_fw m23 = 0.5f * (c[2] + c[3]);
    const brt_fw l2 = 0.5f * (m01 + m12), r1 = 0.5f * (m12 + m23);
    const brt_fw mid = 0.5f * (l2 + r1), c0 = c[0], c3 = c[3];
    a[0] = c0, a[1] = m01, a[2] = l2, a[3] = mid; /* a may be c: c read first */
    b[0] = mid, b[1] = r1, b[2] = m23, b[3] = c3;
}

/* Whether a piece with ray-space control values x, y (across the ray) and z (along it) may lie
 * within m of the ray within [zlo, zhi]: its depths, and the box of its hull across and along
 * its chord in the plane perpendicular to the ray (the chord frame that linearization tests in:
 * tight for a thin piece whatever its direction on the screen). m holds the rounding of the
 * control values; the dot products' own, at most about 4u of the largest coordinate cmax times
 * |u.x| + |u.y| (u = 2^-24), is covered 8x. */
BRT_INLINE brt_iw brt_lanes_piece(const brt_fw x[4], const brt_fw y[4], const brt_fw z[4], brt_fw m,
                                  brt_fw zlo, brt_fw zhi, brt_fw cmax)
{
    const brt_fw ux = x[3] - x[0], uy = y[3] - y[0];
    brt_fw cn[4], cl[4];
#pragma unroll
    for (int i = 0; i < 4; ++i) {
        cn[i] = x[i] * uy - y[i] * ux;
        cl[i] = x[i] * ux + y[i] * uy;
    }
    const brt_fw u2 = ux * ux + uy * uy;
    const brt_fw thr = m * sqrt(u2) * (1.0f + 4.0f * FLT_EPSILON) +
                       (16.0f * FLT_EPSILON) * cmax * (fabs(ux) + fabs(uy));
    /* A chord whose square is subnormal (or 0: the piece seen end-on) tests nothing. */
    const brt_iw across = brt_lanes_reach(BRT_LANES_MIN4(cn), BRT_LANES_MAX4(cn), thr) &
                          brt_lanes_reach(BRT_LANES_MIN4(cl), BRT_LANES_MAX4(cl), thr);
    return !(BRT_LANES_MAX4(z) < zlo || BRT_LANES_MIN4(z) > zhi) & (across | !(u2 >= FLT_MIN));
}

/* brt_lanes_cull() : the lanes of s whose segment can be within its largest radius of the ray
 * r (each lane its own ray) at a ray parameter in [tmin, tmax], as the bits of a uint (lane l,
 * bit l); `live` masks the lanes in use. The curve lies in its control points' convex hull, and
 * so does each of its pieces in its own (de Casteljau) control points' hull: a hit needs some
 * piece's hull, projected on the plane perpendicular to the ray, within w_max of the ray's
 * point, and its depths within [tmin, tmax] |d| grown by w_max. In the ray's basis (bx, by),
 * which the frame already holds: first the whole segment's box and depths; then each of its
 * BRT_LANES_PIECES pieces across and along its own chord (brt_lanes_piece). Any axis gives a
 * valid test: only rounding matters, which the margins bound (the projections are within
 * 8u sum |P_i - o| of exact, as in budan's early cull, u = 2^-24; each halving adds at most 2u
 * of the largest coordinate, covered 4x by 16u). The surface semantics' tube, its caps too, lies
 * within w_max of the centreline, so the same cull serves phantom. */
BRT_INLINE uint brt_lanes_cull(const brt_lanes_ray *r, const brt_lanes_segs *s, uint live)
{
    brt_fw px[4], py[4], pz[4], w = (brt_fw)(0.0f), mag = (brt_fw)(0.0f);
#pragma unroll
    for (int i = 0; i < 4; ++i) {
        const brt_fw vx = s->x[i] - r->ox, vy = s->y[i] - r->oy, vz = s->z[i] - r->oz;
        w = brt_maxw(w, s->r[i]);
        mag += brt_maxw(brt_maxw(fabs(vx), fabs(vy)), fabs(vz));
        px[i] = r->bxx * vx + r->bxy * vy + r->bxz * vz;
        py[i] = r->byx * vx + r->byy * vy + r->byz * vz;
        pz[i] = r->hx * vx + r->hy * vy + r->hz * vz;
    }
    /* The whole segment's box and depths. */
    const brt_fw cmax = brt_maxw(brt_maxw(BRT_LANES_MAX4(px), -BRT_LANES_MIN4(px)),
                                 brt_maxw(BRT_LANES_MAX4(py), -BRT_LANES_MIN4(py)));
    const brt_fw zmax = brt_maxw(BRT_LANES_MAX4(pz), -BRT_LANES_MIN4(pz));
    const brt_fw m = w + (4.0f * FLT_EPSILON) * mag + (8.0f * FLT_EPSILON) * cmax;
    const brt_fw zm = m + (8.0f * FLT_EPSILON) * zmax;
    const brt_fw zlo = r->tmin * r->dlen - zm, zhi = r->tmax * r->dlen + zm;
    brt_iw ok = brt_lanes_reach(BRT_LANES_MIN4(px), BRT_LANES_MAX4(px), m) &
                brt_lanes_reach(BRT_LANES_MIN4(py), BRT_LANES_MAX4(py), m) &
                !(BRT_LANES_MAX4(pz) < zlo || BRT_LANES_MIN4(pz) > zhi);
    const uint bits = brt_lanes_bits(ok) & live;
    if (!bits)
        return 0u;
    /* The pieces. */
    brt_fw qx[BRT_LANES_PIECES][4], qy[BRT_LANES_PIECES][4], qz[BRT_LANES_PIECES][4];
#pragma unroll
    for (int i = 0; i < 4; ++i) {
        qx[0][i] = px[i];
        qy[0][i] = py[i];
        qz[0][i] = pz[i];
    }
#pragma unroll
    for (int level = 0; level < BRT_LANES_HALVINGS; ++level) {
        const int n = 1 << level, step = BRT_LANES_PIECES >> level;
#pragma unroll
        for (int k = 0; k < n; ++k) {
            const int at = k * step, to = at + step / 2;
            brt_lanes_halve(qx[at], qx[at], qx[to]);
            brt_lanes_halve(qy[at], qy[at], qy[to]);
            brt_lanes_halve(qz[at], qz[at], qz[to]);
        }
    }
    brt_iw any = (brt_iw)(0);
#pragma unroll
    for (int k = 0; k < BRT_LANES_PIECES; ++k)
        any |= brt_lanes_piece(qx[k], qy[k], qz[k], m, zlo, zhi, cmax);
    return bits & brt_lanes_bits(any);
}
#endif /* BRT_LANES > 1 */
