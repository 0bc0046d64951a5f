/* isect_phantom.cl - the surface semantics (docs/surface.md): a ray against the thick curve's
 * swept surface, by the Phantom ray-hair intersector of Reshetov and Luebke (HPG 2018); see
 * docs/surface.md, "The intersector". In a frame with the ray along +z from the origin, the
 * surface near the circle of t is replaced by the cone tangent to it there (axis C'(t), radius
 * r(t) + r'(t) u); the ray meets that cone at a depth z, whose axial offset dt from the circle's
 * plane is the step to the next t. When the ray misses the cone, its closest approach (the
 * "phantom" hit) still gives a step. A sign change of dt is closed in by regula falsi, with a
 * plain bisection every 4th step; a pass that leaves [0,1] or stalls restarts once from the
 * other end. End caps are intersected directly. */

/* Most cone steps a pass takes (the published ports use 24 to 40). */
#ifndef BRT_PHANTOM_ITERS
#define BRT_PHANTOM_ITERS 32
#endif
/* Pieces the segment's parameter range is cut into, a power of two (the curve is not split;
 * the pieces' hulls are made by halving its control points, de Casteljau): each
 * piece whose hull can meet the ray gets its own passes, so that a loop or a grazing stretch
 * cannot hide a nearer crossing behind a farther one. */
#ifndef BRT_PHANTOM_PIECES
#define BRT_PHANTOM_PIECES 4
#endif
#if BRT_PHANTOM_PIECES == 1
#define BRT_PHANTOM_HALVINGS 0
#elif BRT_PHANTOM_PIECES == 2
#define BRT_PHANTOM_HALVINGS 1
#elif BRT_PHANTOM_PIECES == 4
#define BRT_PHANTOM_HALVINGS 2
#elif BRT_PHANTOM_PIECES == 8
#define BRT_PHANTOM_HALVINGS 3
#elif BRT_PHANTOM_PIECES == 16
#define BRT_PHANTOM_HALVINGS 4
#else
#error "BRT_PHANTOM_PIECES must be 1, 2, 4, 8 or 16 (the pieces are made by halving)"
#endif
/* A last cone step at the converged parameter (1) or not (0). */
#ifndef BRT_PHANTOM_POLISH
#define BRT_PHANTOM_POLISH 1
#endif
/* The stop rule: a real (non-phantom) crossing whose step is below this, in units of t. */
#ifndef BRT_PHANTOM_EPS
#define BRT_PHANTOM_EPS 5e-5f
#endif

/* A crossing in ray space: depth z = s |d|, curve parameter t, unit outward normal n. */
typedef struct brt_surface_x {
    float z, t;
    float3 n;
    uint flags; /* BRT_SURFACE_* */
} brt_surface_x;

/* The cone of t (ray-space control points c0..c3, w = radius): returns dt, the axial offset of
 * the ray's crossing of the cone from the plane of t, in units of t; *z is the crossing's
 * depth: the near one unless it lies before zmin, or the far one with `far`; *real is 0 for a
 * phantom (the ray misses the
 * cone and z is its closest approach). Dropping the (dr u)^2 term makes it a quadratic in the
 * depth offset x = z - C(t).z:  Cq x^2 - 2 B x + A = 0  (docs/surface.md, "The intersector"). */
BRT_INLINE float brt_phantom_cone(float4 c0, float4 c1, float4 c2, float4 c3, float t, float zmin,
                                  int far, float *z, int *real)
{
    const float4 P = brt_bezier4(c0, c1, c2, c3, t);
    const float4 D = brt_bezier4_deriv(c0, c1, c2, c3, t);
    const float r = P.w, dr = D.w;
    const float Cq = D.x * D.x + D.y * D.y;
    const float dd = Cq + D.z * D.z;
    const float p = P.x * D.x + P.y * D.y;  /* (C . C')_xy */
    const float cz = P.x * D.y - P.y * D.x; /* (C x C')_z */
    const float B = D.z * (r * dr - p);
    const float A = 2.0f * r * dr * p + cz * cz + (P.x * P.x + P.y * P.y) * D.z * D.z - dd * r * r;
    /* Reciprocals made beside the square root, so that no division waits on it. */
    const float idd = 1.0f / dd;
    float x;
    if (Cq > FLT_MIN) {
        const float iq = 1.0f / Cq;
        const float disc = B * B - A * Cq;
        *real = disc >= 0.0f;
        const float root = sqrt(disc > 0.0f ? disc : 0.0f);
        x = (B - root) * iq;
        if (far || P.z + x < zmin)
            x = (B + root) * iq;
    } else {
        /* The ray runs along the axis: the circles face it; linear in x. */
        *real = B != 0.0f;
        x = *real ? 0.5f * A / B : 0.0f;
    }
    *z = P.z + x;
    return (x * D.z - p) * idd;
}

/* The unit outward normal at the crossing of depth z with the circle of t: the ray point minus
 * C(t), with any component along C'(t) removed. */
BRT_INLINE float3 brt_phantom_normal(float4 c0, float4 c1, float4 c2, float4 c3, float t, float z)
{
    const float4 P = brt_bezier4(c0, c1, c2, c3, t);
    const float3 D = brt_bezier4_deriv(c0, c1, c2, c3, t).xyz;
    float3 v = (float3)(0.0f, 0.0f, z) - P.xyz;
    const float dd = dot(D, D);
    if (dd > 0.0f)
        v -= (dot(v, D) / dd) * D;
    return brt_max_abs3(v) > 0.0f ? brt_normalize3(v) : (float3)(0.0f, 0.0f, -1.0f);
}

/* Slack in t for a crossing at a strand end (BRT_PHANTOM_END_SLACK, 8 ulps of 1): the
 * converged t + dt of a crossing exactly on the end circle may round past it. */
#define BRT_PHANTOM_END_SLACK (8.0f * FLT_EPSILON)

/* One pass of cone steps over [lo, hi], from t, on the near crossings (or the far ones, `far`);
 * on a crossing with depth in [zmin, zmax], *best is set and 1 is returned. A crossing whose
 * converged parameter lies past a strand end (end_lo: lo is t = 0 of an end, end_hi: hi is
 * t = 1 of one) is none: the cone of the end circle runs on past the tube, whose surface stops
 * there (a ray just past an open tip would hit it). Elsewhere the parameter is clamped to
 * [lo, hi]: past a piece's or a joint's boundary lies the next one's surface. */
BRT_INLINE int brt_phantom_pass(float4 c0, float4 c1, float4 c2, float4 c3, float lo, float hi,
                                int end_lo, int end_hi, float t, int far, float zmin, float zmax,
                                brt_surface_x *best)
{
    float tp = t, dp = 0.0f; /* the previous step */
    /* A bracket: dt(ta) and dt(tb) of opposite sign. */
    float ta = 0.0f, da = 0.0f, tb = 0.0f, db = 0.0f;
    int bracket = 0;
    for (int it = 0; it < BRT_PHANTOM_ITERS; ++it) {
        float z;
        int real;
        float dt = brt_phantom_cone(c0, c1, c2, c3, t, zmin, far, &z, &real);
        if (fabs(dt) < BRT_PHANTOM_EPS) {
            /* A phantom that has settled is the ray's closest approach: a miss here. */
            if (!real || !(z >= zmin && z <= zmax))
                return 0;
            /* One more cone step at the converged t: its crossing is second-order closer. */
            if (BRT_PHANTOM_POLISH) {
                const float tp2 = brt_clampf(t + dt, lo, hi);
                float z2;
                int real2;
                const float dt2 = brt_phantom_cone(c0, c1, c2, c3, tp2, zmin, far, &z2, &real2);
                if (real2 && fabs(dt2) <= fabs(dt) && z2 >= zmin && z2 <= zmax) {
                    t = tp2;
                    z = z2;
                    dt = dt2;
                }
            }
            if ((end_lo && t + dt < lo - BRT_PHANTOM_END_SLACK) ||
                (end_hi && t + dt > hi + BRT_PHANTOM_END_SLACK))
                return 0;
            best->z = z;
            best->t = brt_clampf(t + dt, lo, hi);
            best->n = brt_phantom_normal(c0, c1, c2, c3, best->t, z);
            best->flags = BRT_SURFACE_HIT | (best->n.z > 0.0f ? BRT_SURFACE_INSIDE : 0u);
            return 1;
        }
        if (isnan(dt)) {
            /* C'(t) = 0 (a coincident control point at an end): step inside and go on. */
            if (bracket)
                return 0;
            t += (t < 0.5f) ? 1.0f / 256.0f : -1.0f / 256.0f;
            if (!(t >= lo && t <= hi))
                return 0;
            continue;
        }
        if (bracket) {
            if ((dt < 0.0f) == (da < 0.0f)) {
                ta = t;
                da = dt;
            } else {
                tb = t;
                db = dt;
            }
        } else if (it > 0 && (dt < 0.0f) != (dp < 0.0f)) {
            bracket = 1;
            ta = tp;
            da = dp;
            tb = t;
            db = dt;
        }
        tp = t;
        dp = dt;
        if (bracket) {
            /* A sign change that does not close on a crossing is a jump (a phantom branch). */
            if (fabs(tb - ta) < 4.0f * FLT_EPSILON)
                return 0;
            t = ((it & 3) == 3) ? 0.5f * (ta + tb) : (ta * db - tb * da) / (db - da);
        } else {
            /* Clamped to half the domain; a step past an end lands on it once, then leaves. */
            const float tn = t + brt_clampf(dt, -0.5f, 0.5f);
            if ((tn < lo && t == lo) || (tn > hi && t == hi))
                return 0;
            t = brt_clampf(tn, lo, hi);
        }
    }
    return 0;
}

/* The tube's axis at end e (0 or 1), pointing out of the segment: -C'(0) or +C'(1), and where
 * that is zero (a coincident control point) the limit direction of C'(t) there, which is along
 * the next control point that differs: P0 - P2 (or P0 - P3) at t = 0, P3 - P1 (or P3 - P0) at
 * t = 1. */
BRT_INLINE float3 brt_phantom_end_axis(float4 c0, float4 c1, float4 c2, float4 c3, int e)
{
    const float4 P = e ? c3 : c0;
    float3 T = P.xyz - (e ? c2 : c1).xyz;
    if (brt_max_abs3(T) == 0.0f)
        T = P.xyz - (e ? c1 : c2).xyz;
    if (brt_max_abs3(T) == 0.0f)
        T = P.xyz - (e ? c0 : c3).xyz;
    return T;
}

/* The depth at which the ray (the +z axis) crosses the plane through P normal to T (T.z != 0),
 * and in *d2 the squared distance of that crossing from P: the flat cap's and the end disk's
 * test. */
BRT_INLINE float brt_phantom_plane_depth(float4 P, float3 T, float *d2)
{
    const float zk = P.z + (P.x * T.x + P.y * T.y) / T.z;
    const float3 v = (float3)(-P.x, -P.y, zk - P.z);
    *d2 = dot(v, v);
    return zk;
}

/* The cap at end e (0 or 1) of the ray-space segment, when it is nearer than best->z: a sphere
 * (its outer half) or a flat disk about the end point. */
BRT_INLINE void brt_phantom_cap(float4 c0, float4 c1, float4 c2, float4 c3, int e, uint caps,
                                float zmin, float zmax, brt_surface_x *best)
{
    const float4 P = e ? c3 : c0;
    const float3 T = brt_phantom_end_axis(c0, c1, c2, c3, e);
    const float r = P.w;
    const float lim = brt_minf(zmax, best->z);
    float z = INFINITY;
    float3 n = (float3)(0.0f);
    if (caps == BRT_CAPS_SPHERE) {
        const float disc = r * r - (P.x * P.x + P.y * P.y);
        if (disc < 0.0f)
            return;
        const float root = sqrt(disc);
        for (int k = 0; k < 2; ++k) {
            const float zk = P.z + (k ? root : -root);
            const float3 v = (float3)(-P.x, -P.y, zk - P.z);
            if (zk >= zmin && zk <= lim && dot(v, T) >= 0.0f) {
                z = zk;
                n = v;
                break;
            }
        }
    } else if (caps == BRT_CAPS_FLAT) {
        if (T.z == 0.0f)
            return;
        float d2;
        const float zk = brt_phantom_plane_depth(P, T, &d2);
        if (zk >= zmin && zk <= lim && d2 <= r * r) {
            z = zk;
            n = T;
        }
    }
    if (!(z <= lim) || brt_max_abs3(n) == 0.0f)
        return;
    best->z = z;
    best->t = (float)e;
    best->n = brt_normalize3(n);
    best->flags = BRT_SURFACE_HIT | BRT_SURFACE_CAP | (best->n.z > 0.0f ? BRT_SURFACE_INSIDE : 0u);
}

/* Whether the ray, at a depth in [zmin, zmax], passes through the disk that closes the tube at
 * end e (radius r about the end point, in the plane normal to brt_phantom_end_axis). Generous
 * by 0.1% of the radius and the rounding of the end point. */
BRT_INLINE int brt_phantom_through_end(float4 c0, float4 c1, float4 c2, float4 c3, int e,
                                       float zmin, float zmax)
{
    const float4 P = e ? c3 : c0;
    const float tol = 8.0f * FLT_EPSILON * brt_max_abs3(P.xyz);
    const float r = 1.001f * P.w + tol;
    /* A ray farther than r from the end point misses the disk (most rays: no axis needed). */
    if (P.x * P.x + P.y * P.y > r * r)
        return 0;
    const float3 T = brt_phantom_end_axis(c0, c1, c2, c3, e);
    if (T.z == 0.0f)
        return 1; /* the ray runs in the disk's plane, or the segment is a point */
    float d2;
    const float zk = brt_phantom_plane_depth(P, T, &d2);
    return zk >= zmin - tol && zk <= zmax + tol && d2 <= r * r;
}

/* De Casteljau at t = 1/2: the control points of the two halves of the cubic c0..c3 into
 * q[0..6] (q[3] the midpoint, shared); q may alias the inputs' storage. */
BRT_INLINE void brt_phantom_halve(float4 c0, float4 c1, float4 c2, float4 c3, float4 *q)
{
    const float4 m01 = 0.5f * (c0 + c1), m12 = 0.5f * (c1 + c2), m23 = 0.5f * (c2 + c3);
    const float4 m012 = 0.5f * (m01 + m12), m123 = 0.5f * (m12 + m23);
    q[0] = c0;
    q[1] = m01;
    q[2] = m012;
    q[3] = 0.5f * (m012 + m123);
    q[4] = m123;
    q[5] = m23;
    q[6] = c3;
}

/* Whether the ray can meet, within [zmin, zmax], the tube over a piece whose own control
 * points are q0..q3 (box and band); *pz_lo: the nearest depth of its box. */
BRT_INLINE int brt_phantom_hull_live(float4 q0, float4 q1, float4 q2, float4 q3, float zmin,
                                     float zmax, float *pz_lo)
{
    const float4 lo4 = brt_min4(brt_min4(q0, q1), brt_min4(q2, q3));
    const float4 hi4 = brt_max4(brt_max4(q0, q1), brt_max4(q2, q3));
    *pz_lo = lo4.z - hi4.w;
    return brt_ray_space_bounds_hit(lo4, hi4, zmin, zmax) &&
           brt_ray_space_band_hits(q0, q1, q2, q3, hi4.w);
}

/* brt_surface_miss() : the miss record. */
BRT_INLINE brt_surface_hit brt_surface_miss(void)
{
    brt_surface_hit h;
    h.s = NAN;
    h.t = NAN;
    h.segment = BRT_NO_HIT;
    h.flags = 0u;
    h.nx = NAN;
    h.ny = NAN;
    h.nz = NAN;
    h.pad = 0.0f;
    return h;
}

/* Which side of the plane through the joint J = p_end, normal to the strand's tangent there, the
 * ray's point at s lies on: (o + s d - J) . (J - p_next), with p_next the end's neighbouring
 * control point (P2 at t = 1, P1 at t = 0). Positive: beyond this segment's end, on the other
 * segment's side; zero: on the plane. */
BRT_INLINE float brt_phantom_joint_side(float3 org, float3 dir, float s, float4 p_end,
                                        float4 p_next)
{
    const float3 T = p_end.xyz - p_next.xyz;
    return dot(org - p_end.xyz, T) + s * dot(dir, T);
}

/* brt_phantom_intersect_frame() : the first crossing in [tmin, tmax] of the ray of frame f
 * (o + s d) with the swept surface of segment p0..p3 (w = radius), caps (BRT_CAPS_*) on the
 * ends `ends` allows (BRT_END_T0 / BRT_END_T1). On a hit: s, t, the world-space unit normal
 * and the flags; segment is 0. A zero or non-finite direction is a miss. */
BRT_INLINE brt_surface_hit brt_phantom_intersect_frame(const brt_ray_frame *f, float tmin,
                                                       float tmax, float4 p0, float4 p1,
                                                       float4 p2, float4 p3, uint ends,
                                                       uint caps)
{
    brt_surface_hit out = brt_surface_miss();
    const float dlen = f->dlen;
    if (!(dlen > 0.0f))
        return out;
    const float3 org = f->org, dir = f->dir, dh = f->dh, ex = f->bx, ey = f->by;
    /* Ray space about an anchor on the ray beside the segment, o + s0 d, rather than about o:
     * coordinates of the size of the segment rather than of its distance keep the depth of
     * the crossing to a few ulps of that size (|s - s*| 4x lower, normals 10x closer, at the
     * float32 floor of s itself). The anchor is carried exactly, as a rounded point o2 and
     * its error e (two-sum and two-product), so that a ray far from the world origin is not
     * moved sideways by the rounding of o2. */
    const float3 mid = 0.25f * ((p0.xyz + p3.xyz) + (p1.xyz + p2.xyz));
    const float s0 = dot(mid - org, dh) * f->inv_dlen;
    float3 e;
    const float3 o2 = brt_anchor(org, dir, s0, &e);
    float4 c0 = brt_to_ray_space((float4)((p0.xyz - o2) - e, p0.w), 0.0f, ex, ey, dh);
    float4 c1 = brt_to_ray_space((float4)((p1.xyz - o2) - e, p1.w), 0.0f, ex, ey, dh);
    float4 c2 = brt_to_ray_space((float4)((p2.xyz - o2) - e, p2.w), 0.0f, ex, ey, dh);
    float4 c3 = brt_to_ray_space((float4)((p3.xyz - o2) - e, p3.w), 0.0f, ex, ey, dh);
    float zmin = (tmin - s0) * dlen, zmax = (tmax - s0) * dlen;
    /* Everything below is homogeneous in the lengths (the cone's discriminant is of degree 6 in
     * them), so the ray space is scaled by a power of two to the order of 1 first (the largest of
     * the coordinates and radii), and the depth found is scaled back: the segment's own size can
     * then neither overflow nor underflow it (a radius over 2^31 times the extent still can),
     * and where neither version under- or overflows, the bits are the same. */
    const float4 m4 = brt_max4(brt_max4(fabs(c0), fabs(c1)), brt_max4(fabs(c2), fabs(c3)));
    const float mag = fmax(fmax(m4.x, m4.y), fmax(m4.z, m4.w));
    const int ks = (mag > 0.0f && isfinite(mag)) ? -ilogb(mag) : 0;
    c0 = ldexp(c0, ks);
    c1 = ldexp(c1, ks);
    c2 = ldexp(c2, ks);
    c3 = ldexp(c3, ks);
    zmin = ldexp(zmin, ks);
    zmax = ldexp(zmax, ks);
    /* The surface lies within the largest radius of the control points' hull: of their box,
     * and of the band across their chord (for a segment that crosses the view diagonally the
     * box holds a square of rays that the band does not). */
    float whole_z_lo;
    if (!brt_phantom_hull_live(c0, c1, c2, c3, zmin, zmax, &whole_z_lo))
        return out;
    const float rmax = brt_maxf(brt_maxf(c0.w, c1.w), brt_maxf(c2.w, c3.w));
    brt_surface_x best;
    best.z = INFINITY;
    best.t = NAN;
    best.n = (float3)(0.0f);
    best.flags = 0u;
    /* The pieces' own control points, by halving (de Casteljau), and which of their hulls the
     * ray can meet within [zmin, zmax] (box and band, as for the whole): a bit each, and the
     * hull's nearest depth, against the closer bound that the hits found on the way give.
     * The halves are tested first: where neither is live (a curved segment passed by the ray
     * beside it), no more halving. */
    float4 q[3 * BRT_PHANTOM_PIECES + 1];
    float pz_lo[BRT_PHANTOM_PIECES];
    uint live = 1u;
    pz_lo[0] = -INFINITY;
    q[0] = c0;
    q[1] = c1;
    q[2] = c2;
    q[3] = c3;
#if BRT_PHANTOM_PIECES > 1
    brt_phantom_halve(c0, c1, c2, c3, q);
    float hz[2];
    const uint live2 = (uint)brt_phantom_hull_live(q[0], q[1], q[2], q[3], zmin, zmax, &hz[0]) |
                       (uint)brt_phantom_hull_live(q[3], q[4], q[5], q[6], zmin, zmax, &hz[1])
                           << 1;
    if (!live2)
        return out; /* nor can a cap be met: each end is a control point of a half */
    live = live2;
    pz_lo[0] = hz[0];
    pz_lo[BRT_PHANTOM_PIECES / 2] = hz[1];
#endif
#if BRT_PHANTOM_PIECES > 2
    /* Loops with constant trip counts, unrolled, so that every index of q is a constant and q
     * can live in registers (indexed by a variable, as it was in the piece loop below, PoCL
     * keeps it in memory: more stack a work-group, and more instructions). */
#pragma unroll
    for (int level = 1; level < BRT_PHANTOM_HALVINGS; ++level) {
        const int n = 1 << level; /* n pieces at q[3i .. 3i + 3] */
#pragma unroll
        for (int i = n - 1; i >= 0; --i) /* the last first: in place */
            brt_phantom_halve(q[3 * i], q[3 * i + 1], q[3 * i + 2], q[3 * i + 3], &q[6 * i]);
    }
    live = 0u;
#pragma unroll
    for (int k = 0; k < BRT_PHANTOM_PIECES; ++k)
        if ((live2 >> (2 * k / BRT_PHANTOM_PIECES)) & 1u)
            live |= (uint)brt_phantom_hull_live(q[3 * k], q[3 * k + 1], q[3 * k + 2],
                                                q[3 * k + 3], zmin, zmax, &pz_lo[k])
                    << k;
#endif
    if (!live)
        return out;
    /* Bit k: piece k's end at b is the nearer to the ray origin (its first pass starts there). */
    uint from_b = 0u;
#pragma unroll
    for (int k = 0; k < BRT_PHANTOM_PIECES; ++k)
        from_b |= (uint)(q[3 * k + 3].z < q[3 * k].z) << k;
    const int open = caps == BRT_CAPS_OPEN;
    /* The ray can be inside this segment's tube before its first crossing with it only if it
     * starts inside (its start within the hull's depth range: the cull above has the rest) or
     * comes in through an end's disk: a joint's (the tube goes on; had the ray come into the
     * strand through a wall, that crossing is nearer) or an open strand end's. Only then are
     * the cone's far crossings followed, in every piece (the ray may run inside from one piece
     * into the next). */
    const float zhi4 = brt_maxf(brt_maxf(c0.z, c1.z), brt_maxf(c2.z, c3.z));
    const int far_all = (zmin >= whole_z_lo && zmin <= zhi4 + rmax) ||
                        ((open || !(ends & BRT_END_T0)) &&
                         brt_phantom_through_end(c0, c1, c2, c3, 0, zmin, zmax)) ||
                        ((open || !(ends & BRT_END_T1)) &&
                         brt_phantom_through_end(c0, c1, c2, c3, 1, zmin, zmax));
    /* Each piece [a, b]: its Bezier hull (its own control points, by halving), culled like
     * the whole; then a pass from its end nearer the ray origin, and one from the
     * other end if that finds nothing. Every crossing found is nearer than the last. A ray
     * that came in through an open end, or began inside, meets the wall from inside first, and
     * the cone's near crossing is then another one (beyond the segment's end, or ahead of the
     * exit): so where that can happen (far_all) the far crossings are followed too (for a
     * nearer crossing only). */
    const float h = 1.0f / (float)BRT_PHANTOM_PIECES;
    for (int k = 0; k < BRT_PHANTOM_PIECES; ++k) {
        if (!((live >> k) & 1u) || pz_lo[k] > best.z)
            continue;
        const float a = (float)k * h, b = (k + 1 == BRT_PHANTOM_PIECES) ? 1.0f : (float)(k + 1) * h;
        const float t0 = ((from_b >> k) & 1u) ? b : a, t1 = a + b - t0;
        const int end_lo = k == 0 && (ends & BRT_END_T0);
        const int end_hi = k + 1 == BRT_PHANTOM_PIECES && (ends & BRT_END_T1);
        for (int far = 0; far <= far_all; ++far)
            if (!brt_phantom_pass(c0, c1, c2, c3, a, b, end_lo, end_hi, t0, far, zmin,
                                  brt_minf(zmax, best.z), &best))
                brt_phantom_pass(c0, c1, c2, c3, a, b, end_lo, end_hi, t1, far, zmin,
                                 brt_minf(zmax, best.z), &best);
    }
    if (!open) {
        if (ends & BRT_END_T0)
            brt_phantom_cap(c0, c1, c2, c3, 0, caps, zmin, zmax, &best);
        if (ends & BRT_END_T1)
            brt_phantom_cap(c0, c1, c2, c3, 1, caps, zmin, zmax, &best);
    }
    if (!best.flags)
        return out;
    const float3 n = best.n.x * ex + best.n.y * ey + best.n.z * dh;
    /* Back from the anchor; the rounding of that step must not take s out of [tmin, tmax]. */
    const float s_hit = clamp(s0 + ldexp(best.z, -ks) / dlen, tmin, tmax);
    /* The joint rule on the surface: a strand's wall is cut at each joint by the joint's plane
     * (through J, normal to the tangent there), a crossing on the plane itself going to the
     * later segment. So a crossing in the piece at a joint that lies on the other segment's
     * side is not this segment's (and it reports none: its next crossing is not looked for).
     * Both sides measure the side from the same J, T and ray. A zero tangent there has no
     * plane: no cut. */
    if (!(ends & BRT_END_T1) && best.t >= 1.0f - h && any(p3.xyz != p2.xyz) &&
        brt_phantom_joint_side(org, dir, s_hit, p3, p2) >= 0.0f)
        return out;
    if (!(ends & BRT_END_T0) && best.t <= h && any(p0.xyz != p1.xyz) &&
        brt_phantom_joint_side(org, dir, s_hit, p0, p1) > 0.0f)
        return out;
    out.s = s_hit;
    out.t = best.t;
    out.segment = 0u;
    out.flags = best.flags;
    out.nx = n.x;
    out.ny = n.y;
    out.nz = n.z;
    return out;
}

/* ... for a segment that the lanes' cull let through: the same call (its own hull cull, in its
 * anchored ray space, also gives the depths its passes start from). */
BRT_INLINE brt_surface_hit brt_phantom_intersect_survivor(const brt_ray_frame *f, float tmin,
                                                          float tmax, float4 p0, float4 p1,
                                                          float4 p2, float4 p3, uint ends,
                                                          uint caps)
{
    return brt_phantom_intersect_frame(f, tmin, tmax, p0, p1, p2, p3, ends, caps);
}

/* brt_phantom_intersect() : brt_phantom_intersect_frame() for one ray o + s d and one segment. */
BRT_INLINE brt_surface_hit brt_phantom_intersect(float3 org, float3 dir, float tmin, float tmax,
                                                 float4 p0, float4 p1, float4 p2, float4 p3,
                                                 uint ends, uint caps)
{
    const brt_ray_frame f = brt_ray_frame_make(org, dir);
    return brt_phantom_intersect_frame(&f, tmin, tmax, p0, p1, p2, p3, ends, caps);
}
