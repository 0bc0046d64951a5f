/* isect_linear.cl - baselines: adaptive linearization as pbrt-v3/v4's Curve does it (Nakamaru and
 * Ohno 2002), and fixed-N linearization in the style of Embree's flat curves (Woop et al. 2014).
 * See docs/algorithm.md, "The baselines". Both return the distance-semantics outputs (t, s,
 * distance) so that they are scored exactly like budan. */

/* linear: the flatness eps as a fraction of the largest radius. pbrt uses width/20 with width
 * the diameter, i.e. radius/10. */
#ifndef BRT_LINEAR_EPS
#define BRT_LINEAR_EPS 0.1f
#endif
/* pbrt's cap: at most 2^10 = 1024 leaves. A finer eps needs a higher cap to reach the depth
 * that pbrt's formula asks for: each quartering of eps adds one level (clbench pairs --sweep
 * raises it so). The descent's stack holds at most one pending half per level, plus the root. */
#ifndef BRT_LINEAR_MAX_DEPTH
#define BRT_LINEAR_MAX_DEPTH 10
#endif
#define BRT_LINEAR_STACK (BRT_LINEAR_MAX_DEPTH + 1)

/* uniform: the number of linear pieces (Embree's tessellation rate; default 4, 1..16). */
#ifndef BRT_UNIFORM_N
#define BRT_UNIFORM_N 4
#endif

/* pbrt's subdivision depth: L0 the largest second difference of the ray-space control points,
 * depth = floor(log2(sqrt(2) * 6 * L0 / (8 eps))) / 2 clamped to [0, 10]; 0 when L0 = 0 (v4).
 * After k halvings the chord is within r0 eps / 4^k of the curve (a Wang-type bound). */
BRT_INLINE int brt_linear_depth(float4 c0, float4 c1, float4 c2, float4 c3, float eps)
{
    const float3 d0 = fabs(c0.xyz - 2.0f * c1.xyz + c2.xyz);
    const float3 d1 = fabs(c1.xyz - 2.0f * c2.xyz + c3.xyz);
    const float L0 = fmax(brt_max_abs3(d0), brt_max_abs3(d1));
    if (!(L0 > 0.0f))
        return 0;
    if (!(eps > 0.0f))
        return BRT_LINEAR_MAX_DEPTH;
    const float r0 = 1.41421356f * 6.0f * L0 / (8.0f * eps);
    if (!(r0 >= 1.0f))
        return 0;
    return clamp(ilogb(r0) / 2, 0, BRT_LINEAR_MAX_DEPTH);
}

/* The joint rule for the chord-space methods (docs/algorithm.md, "Joints"): -1 where the
 * segment's end `end` (0: t = 0, 1: t = 1) is not a joint (its bit in `ends` is set); else 1 if
 * the joint is this segment's to count, 0 if it is the other's (brt_joint_owned), from the sign
 * of F there in the chord space c (the tangent against the joint's offset from the ray, as
 * pbrt's end plane has it) and, within its rounding, the joint's own value. */
BRT_INLINE int brt_chord_joint(const brt_ray_frame *f, const float4 c[4], float4 p_end,
                               float4 p_next, int end, uint ends)
{
    /* A zero tangent there (P3 == P2, P1 == P0) has no plane: pbrt's own test, which may take
     * the joint on both sides but never on neither. */
    if ((ends & (end ? BRT_END_T1 : BRT_END_T0)) || all(p_end.xyz == p_next.xyz))
        return -1;
    const float4 cj = end ? c[3] : c[0], cn = end ? c[2] : c[1];
    const float3 tc = end ? cj.xyz - cn.xyz : cn.xyz - cj.xyz; /* the way t grows */
    const float3 T = end ? p_end.xyz - p_next.xyz : p_next.xyz - p_end.xyz;
    const float3 av = fabs(cj.xyz), at = fabs(tc);
    const float noise = 64.0f * FLT_EPSILON * (av.x + av.y + av.z) *
                        (at.x + at.y + at.z + fabs(cj.x) + fabs(cj.y));
    return brt_joint_owned(end, dot(tc.xy, cj.xy), noise, f->org, f->dh, p_end.xyz, T);
}

/* pbrt's leaf test on the sub-curve c0..c3 covering [u0, u1] of the segment. j0, j1: for a leaf
 * end on a joint of the strand, whether the joint is this segment's (1) or not (0), from
 * brt_chord_joint; -1 elsewhere. */
BRT_INLINE void brt_linear_leaf(float4 c0, float4 c1, float4 c2, float4 c3, float u0, float u1,
                                int j0, int j1, float inv_dlen, float tmin, float tmax,
                                brt_pair_hit *best)
{
    /* The origin must lie ahead of the planes through c0 and c3 perpendicular to the end
     * tangents (flat ends at every leaf); on a joint, the joint rule decides instead, so that
     * exactly one of its two segments takes a ray on the plane. */
    const float edge0 = (c1.y - c0.y) * -c0.y + c0.x * (c0.x - c1.x);
    const float edge1 = (c2.y - c3.y) * -c3.y + c3.x * (c3.x - c2.x);
    if ((j0 < 0 ? edge0 < 0.0f : !j0) || (j1 < 0 ? edge1 < 0.0f : !j1))
        return;
    /* The closest point of the 2D chord to the ray, and the curve point at that parameter. A
     * chord of zero length (all four points equal) is its one point, at u0, as the reference
     * takes it. */
    const float2 seg = c3.xy - c0.xy;
    const float denom = dot(seg, seg);
    const float w = denom > 0.0f ? dot(-c0.xy, seg) / denom : 0.0f;
    const float wc = clamp(w, 0.0f, 1.0f);
    const float4 pc = brt_bezier4(c0, c1, c2, c3, wc);
    const float d2 = pc.x * pc.x + pc.y * pc.y;
    if (d2 > pc.w * pc.w)
        return;
    const float s = pc.z * inv_dlen;
    if (s < tmin || s > tmax || !(s < best->s))
        return;
    best->t = clamp(mix(u0, u1, w), u0, u1);
    best->s = s;
    best->dist = sqrt(d2);
    best->hit = 1u;
}

/* The four control points in pbrt's ray frame (brt_chord_frame). Returns 0 for a zero or
 * non-finite direction, which never hits. */
BRT_INLINE int brt_chord_space(const brt_ray_frame *f, float4 p0, float4 p1, float4 p2, float4 p3,
                               float4 c[4])
{
    if (!(f->dlen > 0.0f))
        return 0;
    const float3 org = f->org, dh = f->dh;
    float3 ex, ey;
    brt_chord_frame(dh, p3.xyz - p0.xyz, &ex, &ey);
    c[0] = brt_to_ray_space(p0, org, ex, ey, dh);
    c[1] = brt_to_ray_space(p1, org, ex, ey, dh);
    c[2] = brt_to_ray_space(p2, org, ex, ey, dh);
    c[3] = brt_to_ray_space(p3, org, ex, ey, dh);
    return 1;
}

/* brt_linear_intersect_frame() : adaptive linearization (pbrt). Same arguments and outputs as
 * brt_budan_intersect_frame(). Every end has pbrt's flat end plane; `ends` says which are joints,
 * where the joint rule decides which segment takes a ray on the plane. */
BRT_INLINE brt_pair_hit brt_linear_intersect_frame(const brt_ray_frame *f, float tmin, float tmax,
                                               float4 p0, float4 p1, float4 p2, float4 p3,
                                               uint ends)
{
    brt_pair_hit best = brt_pair_miss();
    float4 cs[BRT_LINEAR_STACK][4];
    float us[BRT_LINEAR_STACK][2];
    int ds[BRT_LINEAR_STACK];
    if (!brt_chord_space(f, p0, p1, p2, p3, cs[0]))
        return best;
    const float dlen = f->dlen;
    best.s = INFINITY;
    const float zlo = tmin * dlen, zhi = tmax * dlen, inv_dlen = f->inv_dlen;
    const float rmax = fmax(fmax(p0.w, p1.w), fmax(p2.w, p3.w));
    const int j0 = brt_chord_joint(f, cs[0], p0, p1, 0, ends);
    const int j1 = brt_chord_joint(f, cs[0], p3, p2, 1, ends);
    us[0][0] = 0.0f;
    us[0][1] = 1.0f;
    ds[0] = brt_linear_depth(cs[0][0], cs[0][1], cs[0][2], cs[0][3], BRT_LINEAR_EPS * rmax);
    int sp = 1;
    while (sp > 0) {
        --sp;
        const float4 c0 = cs[sp][0], c1 = cs[sp][1], c2 = cs[sp][2], c3 = cs[sp][3];
        const float u0 = us[sp][0], u1 = us[sp][1];
        const int depth = ds[sp];
        if (!brt_ray_space_box_hits(c0, c1, c2, c3, zlo, zhi))
            continue;
        if (depth == 0) {
            brt_linear_leaf(c0, c1, c2, c3, u0, u1, u0 == 0.0f ? j0 : -1, u1 == 1.0f ? j1 : -1,
                            inv_dlen, tmin, tmax, &best);
            continue;
        }
        /* de Casteljau halves at the parameter midpoint, position and radius alike. */
        const float4 m01 = 0.5f * (c0 + c1), m12 = 0.5f * (c1 + c2), m23 = 0.5f * (c2 + c3);
        const float4 m012 = 0.5f * (m01 + m12), m123 = 0.5f * (m12 + m23);
        const float4 mid = 0.5f * (m012 + m123);
        const float um = 0.5f * (u0 + u1);
        cs[sp][0] = mid; /* the right half first, so the left one is taken next */
        cs[sp][1] = m123;
        cs[sp][2] = m23;
        cs[sp][3] = c3;
        us[sp][0] = um;
        us[sp][1] = u1;
        ds[sp] = depth - 1;
        ++sp;
        cs[sp][0] = c0;
        cs[sp][1] = m01;
        cs[sp][2] = m012;
        cs[sp][3] = mid;
        us[sp][0] = u0;
        us[sp][1] = um;
        ds[sp] = depth - 1;
        ++sp;
    }
    if (!best.hit)
        best.s = NAN;
    return best;
}

/* brt_uniform_intersect_frame() : BRT_UNIFORM_N linear pieces between uniformly spaced curve
 * points, each tested at the closest point of its 2D projection with the radius interpolated
 * along it (Embree's flat curves). Same arguments and outputs as brt_budan_intersect_frame().
 * At a joint (`ends`), the piece there is cut by the joint's plane, as pbrt's are: it counts
 * only for rays on this segment's side, the joint rule deciding for a ray on the plane. */
BRT_INLINE brt_pair_hit brt_uniform_intersect_frame(const brt_ray_frame *f, float tmin,
                                                float tmax, float4 p0, float4 p1, float4 p2,
                                                float4 p3, uint ends)
{
    brt_pair_hit best = brt_pair_miss();
    float4 c[4];
    if (!brt_chord_space(f, p0, p1, p2, p3, c))
        return best;
    const int j0 = brt_chord_joint(f, c, p0, p1, 0, ends);
    const int j1 = brt_chord_joint(f, c, p3, p2, 1, ends);
    best.s = INFINITY;
    const float4 c0 = c[0], c1 = c[1], c2 = c[2], c3 = c[3];
    const float inv_dlen = f->inv_dlen;
    /* Four equal points are one point, at t = 0 as the reference takes it (the curve points
     * between them would differ from it by the rounding of the Bernstein weights). */
    const int n = all(p0.xyz == p1.xyz) && all(p1.xyz == p2.xyz) && all(p2.xyz == p3.xyz)
                      ? 1
                      : BRT_UNIFORM_N;
    float4 a = c0;
    for (int i = 1; i <= n; ++i) {
        const float4 b = (i == n) ? c3 : brt_bezier4(c0, c1, c2, c3, (float)i / (float)n);
        const float4 v = b - a;
        const float vv = dot(v.xy, v.xy);
        const float u = (vv > 0.0f) ? clamp(dot(-a.xy, v.xy) / vv, 0.0f, 1.0f) : 0.0f;
        const float4 p = a + u * v;
        const float d2 = p.x * p.x + p.y * p.y;
        const float s = p.z * inv_dlen;
        const int cut = (i == 1 && j0 == 0) || (i == n && j1 == 0);
        if (!cut && d2 <= p.w * p.w && s >= tmin && s <= tmax && s < best.s) {
            best.t = ((float)(i - 1) + u) / (float)n;
            best.s = s;
            best.dist = sqrt(d2);
            best.hit = 1u;
        }
        a = b;
    }
    if (!best.hit)
        best.s = NAN;
    return best;
}

/* brt_linear_intersect(), brt_uniform_intersect() : the _frame forms for one ray o + s d and
 * one segment; the arguments of brt_budan_intersect(). */
BRT_INLINE brt_pair_hit brt_linear_intersect(float3 org, float3 dir, float tmin, float tmax,
                                         float4 p0, float4 p1, float4 p2, float4 p3, uint ends)
{
    const brt_ray_frame f = brt_ray_frame_make(org, dir);
    return brt_linear_intersect_frame(&f, tmin, tmax, p0, p1, p2, p3, ends);
}

BRT_INLINE brt_pair_hit brt_uniform_intersect(float3 org, float3 dir, float tmin, float tmax,
                                          float4 p0, float4 p1, float4 p2, float4 p3, uint ends)
{
    const brt_ray_frame f = brt_ray_frame_make(org, dir);
    return brt_uniform_intersect_frame(&f, tmin, tmax, p0, p1, p2, p3, ends);
}
