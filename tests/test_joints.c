/* test_joints.c - the joint rule: a minimum of the distance that lies on (or within rounding of)
 * the joint of two segments of a C1 strand is counted by exactly one of them.
 *
 * The class of the issue that found the gap: C1 strands of four segments, with ends
 * {T0, 0, 0, T1} and every value exact in float32, straight or bent, in each of the six axis
 * orders; rays through each joint (the middle one between two interior segments), at offsets
 * within the radius perpendicular to both the tangent and the ray, at several angles to the
 * tangent. For every such ray the distance along the strand has one minimum near the joint,
 * within the radius, so the two segments that meet there must give exactly one hit between them:
 * none is a gap (the pixel goes dark), two a double hit. The exact reference, budan, linear and
 * uniform are counted pair by pair (a one-segment scene for each segment, with its bits of
 * `ends`); phantom (the surface semantics) must not report the joint's crossing twice; and every
 * method's closest hit on the whole strand must exist. */
#include <math.h>

#include "ref_exact.h"
#include "test_common.h"

#define SEGS 4
#define JOINTS (SEGS - 1)
#define RADIUS 0.25f
#define DIRS 4
#define OFFSETS 7
#define SHIFTS 7
#define RAYS_PER_JOINT (DIRS * OFFSETS * SHIFTS)
#define RAYS (JOINTS * RAYS_PER_JOINT)

typedef struct strand {
    brt_curve seg[SEGS];
    uint8_t ends[SEGS];
    brt_ray rays[RAYS];
} strand;

/* The joints and the tangent vectors there (P1 = J + h, P2 = J' - h'): exact in float32, so
 * that P3 - P2 of one segment and P1 - P0 of the next are the same float32 vector. */
static const float joints_straight[SEGS + 1][3] = {
    {0, 0, 0}, {3, 0, 0}, {6, 0, 0}, {9, 0, 0}, {12, 0, 0}};
static const float tangents_straight[SEGS + 1][3] = {
    {1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}};
static const float joints_bent[SEGS + 1][3] = {
    {0, 0, 0}, {3, 1, 0}, {6, 1, 0}, {9, -1, 0}, {12, 0, 0}};
static const float tangents_bent[SEGS + 1][3] = {
    {1, 0, 0}, {1, 0.5f, 0}, {1, -0.5f, 0}, {1, -0.25f, 0}, {1, 0, 0}};

/* The bent strand's joints with zero tangents inside (P2 == P3 and P0 == P1 there): a kink,
 * not C1. The rays are the bent strand's. */
static const float tangents_kinked[SEGS + 1][3] = {
    {1, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {1, 0, 0}};

static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};

static void put(float out[3], const float v[3], const int p[3])
{
    for (int k = 0; k < 3; ++k)
        out[p[k]] = v[k];
}

/* The strand of shape `shape` (0 straight, 1 bent, 2 kinked) in axis order p, and its rays. */
static void make_strand(int shape, const int p[3], strand *s)
{
    const float(*J)[3] = shape ? joints_bent : joints_straight;
    const float(*H)[3] = shape == 2 ? tangents_kinked : shape ? tangents_bent : tangents_straight;
    const float(*HR)[3] = shape ? tangents_bent : tangents_straight; /* the rays' */
    for (int k = 0; k < SEGS; ++k) {
        float cp[4][3];
        for (int a = 0; a < 3; ++a) {
            cp[0][a] = J[k][a];
            cp[1][a] = J[k][a] + H[k][a];
            cp[2][a] = J[k + 1][a] - H[k + 1][a];
            cp[3][a] = J[k + 1][a];
        }
        for (int i = 0; i < 4; ++i) {
            put(s->seg[k].cp[i], cp[i], p);
            s->seg[k].cp[i][3] = RADIUS;
        }
        s->ends[k] = (uint8_t)((k == 0 ? BRT_END_T0 : 0u) | (k == SEGS - 1 ? BRT_END_T1 : 0u));
    }
    /* At each joint J with tangent h (in the xy plane before the permutation), n = (-h.y, h.x)
     * the in-plane normal and z the plane's normal: four directions d, each with an offset
     * direction e perpendicular to both h and d (so that the distance's derivative is exactly
     * zero at J), and offsets 0, +-1/16, +-1/8, +-3/16 along e (|e| < 0.22, within the
     * radius). The origin is o = J + k e - 4 d: exact. */
    int r = 0;
    for (int j = 1; j <= JOINTS; ++j) {
        const float *h = HR[j];
        const float n[3] = {-h[1], h[0], 0}, z[3] = {0, 0, 1}, b[3] = {h[1], -h[0], 0};
        float d[DIRS][3], e[DIRS][3];
        for (int a = 0; a < 3; ++a) {
            d[0][a] = z[a];               /* across the plane of the bend */
            e[0][a] = n[a];
            d[1][a] = n[a];               /* in the plane, across the strand */
            e[1][a] = z[a];
            d[2][a] = h[a] + 2.0f * n[a]; /* in the plane, 63 to 72 degrees to the tangent */
            e[2][a] = z[a];
            d[3][a] = h[a] + z[a];        /* out of the plane, 45 degrees to the tangent */
            e[3][a] = b[a];
        }
        static const float offs[OFFSETS] = {0, 0.0625f, -0.0625f, 0.125f, -0.125f, 0.1875f,
                                            -0.1875f};
        /* And moved along the tangent by 0 or +-2^-22, 2^-14, 2^-8 of it: the minimum is then
         * beside the joint, by about as much, on one side or the other; F at the joint is not
         * zero, but it is still within (or near) rounding of zero for the smaller shifts. */
        static const float shifts[SHIFTS] = {0, 0x1p-22f, -0x1p-22f, 0x1p-14f, -0x1p-14f,
                                             0x1p-8f, -0x1p-8f};
        for (int i = 0; i < DIRS; ++i)
            for (int o = 0; o < OFFSETS; ++o)
                for (int m = 0; m < SHIFTS; ++m, ++r) {
                float org[3], dir[3];
                for (int a = 0; a < 3; ++a) {
                    org[a] = J[j][a] + offs[o] * e[i][a] + shifts[m] * h[a] - 4.0f * d[i][a];
                    dir[a] = d[i][a];
                }
                float po[3], pd[3];
                put(po, org, p);
                put(pd, dir, p);
                s->rays[r] = (brt_ray){po[0], po[1], po[2], 0.0f, pd[0], pd[1], pd[2], INFINITY};
            }
    }
}

/* The two segments that meet at the joint of ray r. */
static int left_of(int r)
{
    return r / RAYS_PER_JOINT;
}

typedef struct counts {
    int rays, lost, twice, strand_lost;
} counts;

static void count_pair(counts *c, int hl, int hr)
{
    c->rays++;
    c->lost += !hl && !hr;
    c->twice += hl && hr;
}

static void report(const char *name, const counts *c)
{
    print_message("%-9s %4d rays through joints: %d lost, %d twice, %d lost on the whole strand\n",
                  name, c->rays, c->lost, c->twice, c->strand_lost);
}

/* The counts of every method over the strands of the shapes [shape0, shape1) in every axis
 * order: c[0] the reference, c[1..3] budan, linear, uniform, c[4] phantom. */
enum { N_COUNTS = 5 };
static const char *const count_names[N_COUNTS] = {"reference", "budan", "linear", "uniform",
                                                  "phantom"};

static void count_shapes(brt_context *ctx, int shape0, int shape1, counts c[N_COUNTS])
{
    static const brt_method dist_methods[] = {BRT_METHOD_BUDAN, BRT_METHOD_LINEAR,
                                              BRT_METHOD_UNIFORM};
    memset(c, 0, N_COUNTS * sizeof *c);
    for (int shape = shape0; shape < shape1; ++shape)
        for (int pi = 0; pi < 6; ++pi) {
            strand s;
            make_strand(shape, perms[pi], &s);
            /* The exact reference, pair by pair. */
            for (int r = 0; r < RAYS; ++r) {
                const int l = left_of(r);
                brt_ref_result a, b;
                assert_int_equal(brt_ref_intersect(&s.rays[r], &s.seg[l], s.ends[l], &a), 0);
                assert_int_equal(brt_ref_intersect(&s.rays[r], &s.seg[l + 1], s.ends[l + 1], &b),
                                 0);
                count_pair(&c[0], a.hit, b.hit);
                int any = 0;
                for (int k = 0; k < SEGS; ++k) {
                    assert_int_equal(brt_ref_intersect(&s.rays[r], &s.seg[k], s.ends[k], &a), 0);
                    any |= a.hit;
                }
                c[0].strand_lost += !any;
            }
            /* Each segment alone, with its ends bits; then the whole strand. */
            brt_hit hit[SEGS][RAYS], whole[RAYS];
            brt_surface_hit sh[SEGS][RAYS], swhole[RAYS];
            for (int m = 0; m < 3; ++m) {
                for (int k = 0; k < SEGS; ++k) {
                    brt_scene *sc = NULL;
                    assert_int_equal(brt_scene_create(ctx, &s.seg[k], &s.ends[k], 1, &sc), BRT_OK);
                    assert_int_equal(brt_scene_intersect(sc, dist_methods[m], BRT_QUERY_CLOSEST,
                                                         s.rays, hit[k], RAYS, NULL),
                                     BRT_OK);
                    if (m == 0)
                        assert_int_equal(brt_scene_intersect_surface(
                                             sc, BRT_METHOD_PHANTOM, BRT_CAPS_SPHERE,
                                             BRT_QUERY_CLOSEST, s.rays, sh[k], RAYS, NULL),
                                         BRT_OK);
                    brt_scene_release(sc);
                }
                brt_scene *sc = NULL;
                assert_int_equal(brt_scene_create(ctx, s.seg, s.ends, SEGS, &sc), BRT_OK);
                assert_int_equal(brt_scene_intersect(sc, dist_methods[m], BRT_QUERY_CLOSEST,
                                                     s.rays, whole, RAYS, NULL),
                                 BRT_OK);
                if (m == 0)
                    assert_int_equal(brt_scene_intersect_surface(sc, BRT_METHOD_PHANTOM,
                                                                 BRT_CAPS_SPHERE,
                                                                 BRT_QUERY_CLOSEST, s.rays,
                                                                 swhole, RAYS, NULL),
                                     BRT_OK);
                brt_scene_release(sc);
                for (int r = 0; r < RAYS; ++r) {
                    const int l = left_of(r);
                    count_pair(&c[1 + m], hit[l][r].segment != BRT_NO_HIT,
                               hit[l + 1][r].segment != BRT_NO_HIT);
                    c[1 + m].strand_lost += whole[r].segment == BRT_NO_HIT;
                    if (m == 0) {
                        const int hl = sh[l][r].segment != BRT_NO_HIT,
                                  hr = sh[l + 1][r].segment != BRT_NO_HIT;
                        /* The same crossing from both sides: s within 4e-5 (the ray's length
                         * to the joint is about 4). */
                        const int same = hl && hr && fabsf(sh[l][r].s - sh[l + 1][r].s) <= 4e-5f;
                        c[4].rays++;
                        c[4].lost += !hl && !hr;
                        c[4].twice += same;
                        c[4].strand_lost += swhole[r].segment == BRT_NO_HIT;
                    }
                }
            }
        }
    for (int k = 0; k < N_COUNTS; ++k)
        report(count_names[k], &c[k]);
}

/* C1 strands, straight and bent: every method counts each joint's minimum exactly once. */
static void test_joint_counts(void **state)
{
    counts c[N_COUNTS];
    count_shapes(*state, 0, 2, c);
    for (int k = 0; k < N_COUNTS; ++k) {
        assert_int_equal(c[k].lost, 0);
        assert_int_equal(c[k].twice, 0);
        assert_int_equal(c[k].strand_lost, 0);
    }
}

/* Joints with zero tangents (P2 == P3, P0 == P1: a kink, not C1), the bent strand's rays: the
 * joint rule has no plane there, and each arm of the kink can hold a minimum of its own within
 * the radius (the reference finds both on many of these rays), so two hits are no double count
 * here. What must hold: no distance method loses the strand's hit. budan takes a minimum on the
 * joint itself by the first non-zero derivative of F, the third where the ray passes through
 * the joint; linear and uniform fall back to pbrt's own end test, which takes the joint on both
 * sides. Phantom is only reported: at a zero tangent the surface has no normal plane, and the
 * wall of a kinked strand has a crack on its outer side (joints are never capped). */
static void test_kinked_joints(void **state)
{
    counts c[N_COUNTS];
    count_shapes(*state, 2, 3, c);
    for (int k = 0; k < N_COUNTS - 1; ++k) {
        assert_int_equal(c[k].lost, 0);
        assert_int_equal(c[k].strand_lost, 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_joint_counts),
        cmocka_unit_test(test_kinked_joints),
    };
    return cmocka_run_group_tests(tests, test_context_setup, test_context_teardown);
}
