/* test_bvh.c - the host BVH builder's invariants, device traversal against brute force for
 * every method, the strand joint policy, scene API errors and camera rays. */
#include <float.h>
#include <math.h>

#include "bezierrt.h"
#include "ref_exact.h"
#include "scene_io.h"
#include "score.h"
#include "test_common.h"
#include "trace_ref.h"

static unsigned long long rng;
static float frand(float lo, float hi)
{
    return lo + (hi - lo) * (float)test_rand(&rng);
}

/* Short random segments scattered in a box: a soup the BVH has to sort. */
static brt_curve *random_soup(size_t n, float extent, float seglen, float r)
{
    brt_curve *c = calloc(n, sizeof *c);
    for (size_t i = 0; i < n; ++i) {
        float base[3] = {frand(-extent, extent), frand(-extent, extent), frand(-extent, extent)};
        for (int p = 0; p < 4; ++p) {
            for (int k = 0; k < 3; ++k)
                c[i].cp[p][k] = base[k] + frand(-seglen, seglen);
            c[i].cp[p][3] = r * frand(0.5f, 1.0f);
        }
    }
    return c;
}

static int box_inside(const brt_bvh_node *in, const brt_bvh_node *out)
{
    return in->min_x >= out->min_x && in->min_y >= out->min_y && in->min_z >= out->min_z &&
           in->max_x <= out->max_x && in->max_y <= out->max_y && in->max_z <= out->max_z;
}

static int point_inside(const brt_bvh_node *nd, double x, double y, double z)
{
    return x >= nd->min_x && x <= nd->max_x && y >= nd->min_y && y <= nd->max_y &&
           z >= nd->min_z && z <= nd->max_z;
}

/* Most leaves a segment may be referenced from (MAX_PIECES in host/bvh_build.c). */
#define MAX_REFS 4

/* Checks the builder's invariants on the n segments c and returns the number of references. */
static uint32_t check_bvh(brt_context *ctx, const brt_curve *c, uint32_t n)
{
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, n, &sc), BRT_OK);
    const brt_bvh_node *nodes;
    const uint32_t *order;
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, &nodes, &order, &info), BRT_OK);
    print_message("bvh: %u segments, %u references, %u nodes, %u leaves, depth %u, largest "
                  "leaf %u, %.1f ms, %.1f bytes per segment on the device\n",
                  n, info.references, info.nodes, info.leaves, info.depth, info.max_leaf_size,
                  info.build_ms, (double)info.bytes / n);
    assert_int_equal(info.nodes, 2 * info.leaves - 1);
    assert_true(info.depth < BRT_BVH_STACK);
    /* The collapse into wide nodes keeps them full: children a device node (every device node
     * but the root is a child; the leaves are the rest). */
    const double fill = (double)(info.device_nodes - 1 + info.leaves) / info.device_nodes;
    print_message("bvh: %u device nodes, %.2f children a node\n", info.device_nodes, fill);
    /* Pulling up the largest inner child first gave 4.09 on the 5000-segment soup (4.87 now):
     * many nodes of two leaves under full ones. */
    if (info.leaves >= 64)
        assert_true(fill >= 4.5);
    assert_true(info.references >= n && info.references <= MAX_REFS * (uint64_t)n);
    /* Leaves cover [0, references) exactly once; children lie inside their parent; a leaf
     * holds a segment at most once. The leaves of each segment are noted. */
    const uint32_t m = info.references;
    unsigned char *seen = calloc(m, 1);
    uint32_t *nrefs = calloc(n, sizeof *nrefs);
    uint32_t(*leaf_of)[MAX_REFS] = calloc(n, sizeof *leaf_of);
    uint32_t stack[2 * BRT_BVH_STACK], sp = 0, leaves = 0;
    stack[sp++] = 0;
    while (sp) {
        const uint32_t ni = stack[--sp];
        const brt_bvh_node *nd = &nodes[ni];
        if (nd->count == 0) {
            assert_true(nd->first + 1 < info.nodes);
            assert_true(box_inside(&nodes[nd->first], nd));
            assert_true(box_inside(&nodes[nd->first + 1], nd));
            stack[sp++] = nd->first;
            stack[sp++] = nd->first + 1;
            assert_true(sp < 2 * BRT_BVH_STACK);
            continue;
        }
        ++leaves;
        assert_true(nd->first + nd->count <= m);
        for (uint32_t k = nd->first; k < nd->first + nd->count; ++k) {
            assert_int_equal(seen[k], 0);
            seen[k] = 1;
            assert_true(order[k] < n);
            for (uint32_t j = nd->first; j < k; ++j)
                assert_int_not_equal(order[j], order[k]);
            assert_true(nrefs[order[k]] < MAX_REFS);
            leaf_of[order[k]][nrefs[order[k]]++] = ni;
        }
    }
    for (uint32_t k = 0; k < m; ++k)
        assert_int_equal(seen[k], 1);
    assert_int_equal(leaves, info.leaves);
    /* Every segment is referenced, and its leaves' boxes together hold its whole tube: the
     * sphere of radius r(t) about C(t) (its six extreme points) at 65 values of t. */
    for (uint32_t i = 0; i < n; ++i) {
        assert_true(nrefs[i] >= 1);
        for (int j = 0; j <= 64; ++j) {
            const double t = j / 64.0, u = 1 - t;
            const double w[4] = {u * u * u, 3 * u * u * t, 3 * u * t * t, t * t * t};
            double p[4] = {0, 0, 0, 0};
            for (int q = 0; q < 4; ++q)
                for (int k = 0; k < 4; ++k)
                    p[k] += w[q] * c[i].cp[q][k];
            for (int e = 0; e < 6; ++e) {
                double x[3] = {p[0], p[1], p[2]};
                x[e / 2] += (e & 1 ? 1 : -1) * p[3] * (1 - 1e-6);
                int inside = 0;
                for (uint32_t l = 0; l < nrefs[i] && !inside; ++l)
                    inside = point_inside(&nodes[leaf_of[i][l]], x[0], x[1], x[2]);
                if (!inside)
                    fail_msg("segment %u: C(%g) +- r on axis %d outside its leaves", i, t, e / 2);
            }
        }
    }
    free(seen);
    free(nrefs);
    free(leaf_of);
    brt_scene_release(sc);
    return m;
}

static void test_bvh_invariants(void **state)
{
    rng = test_seed(31337) | 1;
    brt_curve *c = random_soup(5000, 2, 0.1f, 0.01f);
    check_bvh(*state, c, 5000);
    /* Identical segments: every centroid equal; split by index, still a valid tree. */
    for (int i = 1; i < 300; ++i)
        c[i] = c[0];
    check_bvh(*state, c, 300);
    check_bvh(*state, c, 1);
    /* A long bent diagonal segment gets four boxes, one per quarter of its parameter range
     * (its whole box has 4 times their total area, its box in its own frame more than half
     * of it); a straight one stays whole (its box in its own frame, about its chord, is far
     * smaller than the four: an oriented node bounds it as tightly); a compact one keeps one. */
    brt_curve d;
    for (int p = 0; p < 4; ++p)
        for (int k = 0; k < 4; ++k)
            d.cp[p][k] = k < 3 ? (float)p / 3.0f : 0.001f;
    assert_int_equal(check_bvh(*state, &d, 1), 1);
    d.cp[1][0] = 1.0f;
    d.cp[2][1] = 0.0f;
    assert_int_equal(check_bvh(*state, &d, 1), 4);
    for (int p = 0; p < 4; ++p)
        for (int k = 0; k < 3; ++k)
            d.cp[p][k] = (p == 1 || p == 2) && k == p - 1 ? 0.001f : 0.0f;
    assert_int_equal(check_bvh(*state, &d, 1), 1);
    /* A tree that is a single leaf (the wide root's one slot): a ray aimed at the segment gets
     * the pair kernel's answer, a ray beside it none. */
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(*state, &d, NULL, 1, &sc), BRT_OK);
    const brt_ray rays[2] = {{0.0004f, 0.0004f, 1, 0, 0, 0, -1, INFINITY},
                             {0.5f, 0.5f, 1, 0, 0, 0, -1, INFINITY}};
    brt_hit hits[2];
    brt_pair_hit ph;
    assert_int_equal(brt_scene_intersect(sc, BRT_METHOD_BUDAN, BRT_QUERY_CLOSEST, rays, hits, 2,
                                         NULL),
                     BRT_OK);
    assert_int_equal(brt_intersect_pairs(*state, BRT_METHOD_BUDAN, rays, &d, &ph, 1, NULL), BRT_OK);
    assert_true(ph.hit);
    assert_int_equal(hits[0].segment, 0);
    assert_true(hits[0].s == ph.s && hits[0].t == ph.t);
    assert_int_equal(hits[1].segment, BRT_NO_HIT);
    brt_scene_release(sc);
    free(c);
}

/* A tree too deep for 8 children a node within BRT_BVH_STACK: 26 nested levels, each with a
 * segment at seven corners of its cube and the next level, a quarter the size, about the
 * centre (with 8 children everywhere its device tree would need more than 64 entries: the
 * scene is refused). Its device tree stays within the stack (the lower nodes get fewer
 * children), is still wider than binary, and a ray aimed at each segment gets the pair
 * kernel's hit on it. */
static void test_deep_tree_within_stack(void **state)
{
    enum { LEVELS = 26, N = 7 * LEVELS + 1 };
    brt_curve c[N];
    brt_ray rays[N];
    double half = 1;
    int n = 0;
    for (int level = 0; level <= LEVELS; ++level, half /= 4) {
        for (int o = 0; o < 8; ++o) {
            if (o == 7 && level < LEVELS)
                break; /* the next level, a quarter the size, about the origin */
            if (level == LEVELS && o > 0)
                break;
            double p[3];
            for (int k = 0; k < 3; ++k)
                p[k] = ((o >> k) & 1 ? 0.5 : -0.5) * half;
            for (int q = 0; q < 4; ++q) {
                c[n].cp[q][0] = (float)(p[0] + 0.05 * half * (q - 1.5));
                c[n].cp[q][1] = (float)p[1];
                c[n].cp[q][2] = (float)p[2];
                c[n].cp[q][3] = (float)(0.01 * half);
            }
            /* From outside its cube along z, on the side of its own half (nothing between). */
            const float side = (o >> 2) & 1 ? 1.0f : -1.0f;
            const float z0 = (float)(p[2] + 4 * half * side);
            rays[n] = (brt_ray){(float)p[0], (float)p[1], z0, 0, 0, 0, -side, INFINITY};
            ++n;
        }
    }
    assert_int_equal(n, N);
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(*state, c, NULL, N, &sc), BRT_OK);
    const brt_bvh_node *nodes;
    const uint32_t *order;
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, &nodes, &order, &info), BRT_OK);
    print_message("deep: depth %u, %u nodes, %u device nodes, stack need %u of %d\n",
                  info.depth, info.nodes, info.device_nodes, info.stack_need, BRT_BVH_STACK);
    assert_true(info.stack_need <= BRT_BVH_STACK);
    assert_true(info.device_nodes < (info.nodes - 1) / 4); /* binary: (nodes - 1) / 2 */
    brt_hit hits[N];
    brt_pair_hit ph[N];
    assert_int_equal(brt_scene_intersect(sc, BRT_METHOD_BUDAN, BRT_QUERY_CLOSEST, rays, hits, N,
                                         NULL),
                     BRT_OK);
    assert_int_equal(brt_intersect_pairs(*state, BRT_METHOD_BUDAN, rays, c, ph, N, NULL), BRT_OK);
    for (int i = 0; i < N; ++i) {
        assert_true(ph[i].hit);
        assert_int_equal(hits[i].segment, (uint32_t)i);
        assert_true(hits[i].s == ph[i].s && hits[i].t == ph[i].t);
    }
    brt_scene_release(sc);
}

/* Traces rays[0..nray) through scene sc (of the nseg segments c) with every method, closest
 * and any hit, and fails unless each closest hit is brute force's (the pair kernel on every
 * segment: the same segment, s and t, and for the surface semantics the same normal and
 * flags) and each any hit is a hit. hits[m][cls[i]] counts ray i's hits by method m. */
#define MAX_CLASSES 4
static void match_brute_force(brt_context *ctx, brt_scene *sc, const brt_curve *c, int nseg,
                              const brt_ray *rays, int nray, const int *cls,
                              int hits[BRT_METHOD_COUNT][MAX_CLASSES])
{
    brt_ray *pr = calloc((size_t)nseg, sizeof *pr);
    brt_pair_hit *ph = calloc((size_t)nseg, sizeof *ph);
    brt_surface_hit *psh = calloc((size_t)nseg, sizeof *psh);
    brt_hit *closest = calloc((size_t)nray, sizeof *closest);
    brt_hit *any = calloc((size_t)nray, sizeof *any);
    brt_surface_hit *sclosest = calloc((size_t)nray, sizeof *sclosest);
    brt_surface_hit *sany = calloc((size_t)nray, sizeof *sany);
    memset(hits, 0, sizeof(int) * BRT_METHOD_COUNT * MAX_CLASSES);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        /* The surface semantics (phantom) through its own calls, with spherical caps. */
        const int surface = brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE;
        if (surface) {
            assert_int_equal(brt_scene_intersect_surface(sc, (brt_method)m, BRT_CAPS_SPHERE,
                                                         BRT_QUERY_CLOSEST, rays, sclosest,
                                                         (uint32_t)nray, NULL),
                             BRT_OK);
            assert_int_equal(brt_scene_intersect_surface(sc, (brt_method)m, BRT_CAPS_SPHERE,
                                                         BRT_QUERY_ANY, rays, sany,
                                                         (uint32_t)nray, NULL),
                             BRT_OK);
            for (int i = 0; i < nray; ++i) {
                closest[i] = (brt_hit){sclosest[i].s, sclosest[i].t, NAN, sclosest[i].segment};
                any[i] = (brt_hit){sany[i].s, sany[i].t, NAN, sany[i].segment};
            }
        } else {
            assert_int_equal(brt_scene_intersect(sc, (brt_method)m, BRT_QUERY_CLOSEST, rays,
                                                 closest, (uint32_t)nray, NULL),
                             BRT_OK);
            assert_int_equal(brt_scene_intersect(sc, (brt_method)m, BRT_QUERY_ANY, rays, any,
                                                 (uint32_t)nray, NULL),
                             BRT_OK);
        }
        for (int i = 0; i < nray; ++i) {
            for (int j = 0; j < nseg; ++j)
                pr[j] = rays[i];
            if (surface) {
                assert_int_equal(brt_intersect_pairs_surface(ctx, (brt_method)m, BRT_CAPS_SPHERE,
                                                             pr, c, psh, (uint32_t)nseg, NULL),
                                 BRT_OK);
                for (int j = 0; j < nseg; ++j)
                    ph[j] = (brt_pair_hit){psh[j].t, psh[j].s, NAN, psh[j].flags & BRT_SURFACE_HIT};
            } else {
                assert_int_equal(
                    brt_intersect_pairs(ctx, (brt_method)m, pr, c, ph, (uint32_t)nseg, NULL),
                    BRT_OK);
            }
            int best = -1;
            for (int j = 0; j < nseg; ++j)
                if (ph[j].hit && (best < 0 || ph[j].s < ph[best].s))
                    best = j;
            if (best < 0) {
                if (closest[i].segment != BRT_NO_HIT || any[i].segment != BRT_NO_HIT)
                    fail_msg("%s ray %d: traversal hit segment %u, brute force none",
                             brt_method_name((brt_method)m), i, closest[i].segment);
                continue;
            }
            ++hits[m][cls[i]];
            /* Two segments at the very same s (float32 at 1e4 from the origin) are both the
             * closest: either answer is brute force's. */
            if (closest[i].segment < (uint32_t)nseg && ph[closest[i].segment].hit &&
                ph[closest[i].segment].s == ph[best].s)
                best = (int)closest[i].segment;
            if (closest[i].segment != (uint32_t)best)
                fail_msg("%s ray %d: traversal hit segment %u at s %.9g, brute force %d at %.9g",
                         brt_method_name((brt_method)m), i, closest[i].segment,
                         (double)closest[i].s, best, (double)ph[best].s);
            assert_true(closest[i].s == ph[best].s);
            assert_true(closest[i].t == ph[best].t);
            if (surface) {
                assert_true(sclosest[i].nx == psh[best].nx && sclosest[i].nz == psh[best].nz);
                assert_int_equal(sclosest[i].flags, psh[best].flags);
            }
            assert_true(any[i].segment < (uint32_t)nseg);
            assert_true(ph[any[i].segment].hit);
        }
    }
    free(psh);
    free(sclosest);
    free(sany);
    free(pr);
    free(ph);
    free(closest);
    free(any);
}

static void test_traversal_matches_brute_force(void **state)
{
    brt_context *ctx = *state;
    rng = test_seed(4711) | 1;
    enum { NSEG = 600, NRAY = 300 };
    brt_curve *c = random_soup(NSEG, 1, 0.15f, 0.02f);
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    int cls[NRAY];
    for (int i = 0; i < NRAY; ++i) {
        const brt_curve *aim = &c[(size_t)i * 7 % NSEG];
        float o[3], d[3], n = 0;
        for (int k = 0; k < 3; ++k) {
            o[k] = frand(-4, 4);
            float target = 0.5f * (aim->cp[1][k] + aim->cp[2][k]) + (i % 3 == 0 ? frand(-1, 1) : 0);
            d[k] = target - o[k];
            n += d[k] * d[k];
        }
        cls[i] = i % 4 == 1;
        if (cls[i]) {
            /* Along an axis, through the target: the other two direction components zero, of
             * either sign (infinite reciprocals in the slab tests). */
            const int a = i % 3;
            const float sign = (i / 4) % 2 ? 1.0f : -1.0f;
            for (int k = 0; k < 3; ++k) {
                const float target = o[k] + d[k];
                d[k] = k == a ? sign : ((i / 8) % 2 ? -0.0f : 0.0f);
                o[k] = k == a ? target - 3.0f * sign : target;
            }
        }
        rays[i] = (brt_ray){o[0], o[1], o[2], 0, d[0], d[1], d[2], i % 5 == 0 ? 0.9f : INFINITY};
    }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    /* Most of these bent segments are cut into stretches, each its own reference: the
     * closest hit over a segment's references must still be brute force's. */
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
    print_message("traversal: %d segments, %u references\n", NSEG, info.references);
    assert_true(info.references > 3 * NSEG / 2);
    int hits[BRT_METHOD_COUNT][MAX_CLASSES];
    match_brute_force(ctx, sc, c, NSEG, rays, NRAY, cls, hits);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        print_message("traversal %s: %d of %d rays hit (%d of the %d along an axis), all as "
                      "brute force\n",
                      brt_method_name((brt_method)m), hits[m][0] + hits[m][1], NRAY, hits[m][1],
                      NRAY / 4);
        assert_true(hits[m][0] + hits[m][1] > NRAY / 4);
        assert_true(hits[m][1] > NRAY / 16);
    }
    free(rays);
    free(c);
    brt_scene_release(sc);
}

/* Oriented nodes (a frame about the hairs' common direction): straight parallel diagonal
 * hairs, as on a patch of fur, centred at (at, at, at), whose tree gets them, traced as brute
 * force does; at least min_hits of each class of 80 rays hit. Their frame's
 * axes are the host's (host/bvh_build.c, frame_axes: z the hairs' direction). The rays: aimed
 * at a hair; grazing one at (1 - 1e-4) of its radius off its axis along the frame's x or y
 * axis, normal to both (so parallel to its box's faces in the frame, 1e-4 r inside: a box a
 * few ulps too tight loses them); the same at 0.99 r from 2000 units away (the pad that covers
 * the rounding of the ray's transform, 1e-3 there, grows with |o|); along a world axis. */
static void oriented_patch(brt_context *ctx, double at, int min_hits)
{
    rng = test_seed(9001) | 1;
    enum { NSEG = 500, NRAY = 320 };
    const double len = sqrt(1.0 + 0.64 + 0.36);
    const double u[3] = {1.0 / len, 0.8 / len, 0.6 / len}; /* the hairs' direction */
    /* x: normal to u in the plane of u and the axis u is least along (z here); y = u x x. */
    double fx[3] = {-u[2] * u[0], -u[2] * u[1], 1.0 - u[2] * u[2]}, fy[3];
    const double xl = sqrt(fx[0] * fx[0] + fx[1] * fx[1] + fx[2] * fx[2]);
    for (int k = 0; k < 3; ++k)
        fx[k] /= xl;
    fy[0] = u[1] * fx[2] - u[2] * fx[1], fy[1] = u[2] * fx[0] - u[0] * fx[2];
    fy[2] = u[0] * fx[1] - u[1] * fx[0];
    brt_curve *c = calloc(NSEG, sizeof *c);
    for (int i = 0; i < NSEG; ++i) {
        const double x = frand(-0.6f, 0.6f), y = frand(-0.6f, 0.6f), h = frand(0.08f, 0.12f);
        const float r = frand(0.003f, 0.008f);
        for (int p = 0; p < 4; ++p) {
            for (int k = 0; k < 3; ++k)
                c[i].cp[p][k] = (float)(at + x * fx[k] + y * fy[k] + h * (p / 3.0) * u[k]);
            c[i].cp[p][3] = r;
        }
    }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
    print_message("oriented (at %g): %u segments, %u references, %u of %u device nodes "
                  "oriented\n",
                  at, NSEG, info.references, info.oriented_nodes, info.device_nodes);
    assert_true(info.oriented_nodes > info.device_nodes / 2);
    assert_true(info.references < NSEG + NSEG / 10); /* straight hairs stay whole */
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    int cls[NRAY];
    for (int i = 0; i < NRAY; ++i) {
        const brt_curve *h = &c[(size_t)i * 13 % NSEG];
        const double t = frand(0.05f, 0.95f), w = 1 - t;
        const double bw[4] = {w * w * w, 3 * w * w * t, 3 * w * t * t, t * t * t};
        double p[4] = {0, 0, 0, 0};
        for (int q = 0; q < 4; ++q)
            for (int k = 0; k < 4; ++k)
                p[k] += bw[q] * h->cp[q][k];
        double o[3], d[3] = {frand(-1, 1), frand(-1, 1), frand(-1, 1)};
        cls[i] = i % 4; /* 0 aimed, 1 grazing, 2 grazing from far away, 3 along an axis */
        if (cls[i] == 1 || cls[i] == 2) {
            /* n: +-x or +-y of the frame; d = u x n, normal to both. */
            const double sg = (i / 4) % 2 ? 1.0 : -1.0;
            const double *ax = (i / 8) % 2 ? fx : fy;
            const double n[3] = {sg * ax[0], sg * ax[1], sg * ax[2]};
            d[0] = u[1] * n[2] - u[2] * n[1], d[1] = u[2] * n[0] - u[0] * n[2];
            d[2] = u[0] * n[1] - u[1] * n[0];
            const double off = cls[i] == 1 ? 1 - 1e-4 : 0.99, far = cls[i] == 1 ? 3.0 : 2000.0;
            for (int k = 0; k < 3; ++k)
                o[k] = p[k] + off * p[3] * n[k] - far * d[k];
            /* d lies in the patch: only s within 0.02 of the target, short of the others. */
            rays[i] = (brt_ray){(float)o[0], (float)o[1], (float)o[2], (float)(far - 0.02),
                                (float)d[0], (float)d[1], (float)d[2], (float)(far + 0.02)};
            continue;
        } else {
            const double dl = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            for (int k = 0; k < 3; ++k) {
                d[k] = cls[i] == 3 ? (k == i % 3 ? 1.0 : 0.0) : d[k] / dl;
                o[k] = p[k] - 3.0 * d[k];
            }
        }
        rays[i] = (brt_ray){(float)o[0], (float)o[1], (float)o[2], 0,
                            (float)d[0], (float)d[1], (float)d[2], INFINITY};
    }
    int hits[BRT_METHOD_COUNT][MAX_CLASSES];
    match_brute_force(ctx, sc, c, NSEG, rays, NRAY, cls, hits);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        print_message("oriented %s: of %d rays each, %d aimed, %d grazing, %d grazing from 2000 "
                      "away, %d along an axis hit, all as brute force\n",
                      brt_method_name((brt_method)m), NRAY / 4, hits[m][0], hits[m][1],
                      hits[m][2], hits[m][3]);
        for (int k = 0; k < MAX_CLASSES; ++k)
            assert_true(hits[m][k] >= min_hits);
    }
    free(rays);
    free(c);
    brt_scene_release(sc);
}

/* The patch at the origin, where at least 90% of each class hits, and moved to (1e4, 1e4,
 * 1e4), where the frames' offsets and the pad's base are 1e4 and float32 rounds the hairs and
 * rays by 1e-3 (a fifth of a radius): fewer grazing rays hit there, but each as brute force. */
static void test_oriented_nodes_match_brute_force(void **state)
{
    oriented_patch(*state, 0.0, 72);
    oriented_patch(*state, 1e4, 32);
}

/* Two bundles of straight hairs crossing at right angles, along (1, 1, 1) and (1, -1, 0),
 * interleaved 0.05 apart along their common normal: the mean direction of all suits neither,
 * so a node's frame comes from one child's own hairs; every device node is oriented (with the
 * mean of all alone, 1 of 3 were), and traversal matches brute force. */
static void test_crossed_bundles_get_frames(void **state)
{
    brt_context *ctx = *state;
    enum { NSEG = 16, NRAY = 400 };
    brt_curve c[NSEG];
    const double a[3] = {1 / sqrt(3.0), 1 / sqrt(3.0), 1 / sqrt(3.0)};
    const double b[3] = {1 / sqrt(2.0), -1 / sqrt(2.0), 0};
    const double n[3] = {1 / sqrt(6.0), 1 / sqrt(6.0), -2 / sqrt(6.0)};
    for (int i = 0; i < NSEG; ++i)
        for (int p = 0; p < 4; ++p) {
            for (int k = 0; k < 3; ++k)
                c[i].cp[p][k] = (float)(0.05 * i * n[k] + (i % 2 ? b : a)[k] * (p / 3.0 - 0.5));
            c[i].cp[p][3] = 0.01f;
        }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
    print_message("crossed bundles: %u of %u device nodes oriented\n", info.oriented_nodes,
                  info.device_nodes);
    assert_true(info.device_nodes > 1);
    assert_int_equal(info.oriented_nodes, info.device_nodes);
    rng = test_seed(31) | 1;
    brt_ray rays[NRAY];
    int cls[NRAY];
    for (int i = 0; i < NRAY; ++i) {
        /* From a random direction, 3 away, through a point of a random hair's axis. */
        const brt_curve *h = &c[(int)frand(0, NSEG - 0.01f)];
        const float t = frand(0, 1);
        float d[3] = {frand(-1, 1), frand(-1, 1), frand(-1, 1)};
        const float dl = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        float o[3];
        for (int k = 0; k < 3; ++k) {
            d[k] /= dl;
            o[k] = h->cp[0][k] + t * (h->cp[3][k] - h->cp[0][k]) - 3.0f * d[k];
        }
        rays[i] = (brt_ray){o[0], o[1], o[2], 0, d[0], d[1], d[2], INFINITY};
        cls[i] = 0;
    }
    int hits[BRT_METHOD_COUNT][MAX_CLASSES];
    match_brute_force(ctx, sc, c, NSEG, rays, NRAY, cls, hits);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        print_message("crossed bundles %s: %d of %d rays hit, all as brute force\n",
                      brt_method_name((brt_method)m), hits[m][0], NRAY);
        assert_true(hits[m][0] >= NRAY * 9 / 10);
    }
    brt_scene_release(sc);
}

/* Loops cut into stretches: 48 planar self-crossing segments (P1 and P2 far out on either
 * side of the chord, mirror images about its middle, so that the loop crosses itself at t* and
 * 1 - t*, t* about 0.1), each turned at random and 20 apart, so that each of their rays meets
 * that loop alone (s < 5): half from a point of the loop's box grown by 0.5 through a point of
 * its centreline, half from the crossing, inside both tubes there, in any direction. Most loops
 * get 4 references; a ray from the crossing starts in the boxes of the first and last quarters
 * alike, and its nearest crossing (the nearer wall of the two tubes) lies as often in the one
 * traversal visits second. The closest hit must still be brute force's, for every method:
 * each reference tests the whole segment, which is what lets traversal skip the segment of
 * its closest hit (a reference that searched only its own stretch would lose the nearer
 * crossings there). */
static void test_cut_loops_match_brute_force(void **state)
{
    brt_context *ctx = *state;
    rng = test_seed(1618) | 1;
    enum { NSEG = 48, PER = 12, NRAY = NSEG * PER };
    const double loop[4][2] = {{0, 0}, {2.2, 1.6}, {-1.2, 1.6}, {1, 0}};
    /* The self-crossing: x(t*) = 1/2 for t* in (0.05, 0.2) (the mirror image is 1 - t*). */
    double lo = 0.05, hi = 0.2, xy[2] = {0, 0};
    for (int it = 0; it < 60; ++it) {
        const double t = 0.5 * (lo + hi), u = 1 - t;
        const double w[4] = {u * u * u, 3 * u * u * t, 3 * u * t * t, t * t * t};
        for (int k = 0; k < 2; ++k)
            xy[k] = w[0] * loop[0][k] + w[1] * loop[1][k] + w[2] * loop[2][k] + w[3] * loop[3][k];
        if (xy[0] < 0.5)
            lo = t;
        else
            hi = t;
    }
    brt_curve c[NSEG];
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    int cls[NRAY];
    for (int i = 0; i < NSEG; ++i) {
        const double at[3] = {20.0 * (i % 4), 20.0 * (i / 4 % 4), 20.0 * (i / 16)};
        /* A random rotation: the plane of the loop spanned by a and b. */
        double a[3] = {frand(-1, 1), frand(-1, 1), frand(-1, 1)}, b[3], z[3];
        double l = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        for (int k = 0; k < 3; ++k)
            a[k] /= l;
        const double v[3] = {frand(-1, 1), frand(-1, 1), frand(-1, 1)};
        z[0] = a[1] * v[2] - a[2] * v[1], z[1] = a[2] * v[0] - a[0] * v[2];
        z[2] = a[0] * v[1] - a[1] * v[0];
        l = sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
        for (int k = 0; k < 3; ++k)
            z[k] /= l;
        b[0] = z[1] * a[2] - z[2] * a[1], b[1] = z[2] * a[0] - z[0] * a[2];
        b[2] = z[0] * a[1] - z[1] * a[0];
        const float r = frand(0.03f, 0.08f);
        for (int q = 0; q < 4; ++q) {
            for (int k = 0; k < 3; ++k)
                c[i].cp[q][k] = (float)(at[k] + loop[q][0] * a[k] + loop[q][1] * b[k]);
            c[i].cp[q][3] = r;
        }
        for (int j = 0; j < PER; ++j) {
            double o[3], d[3], dl = 0;
            cls[i * PER + j] = j & 1;
            if (j & 1) {
                /* From within r / 2 of the crossing, any direction. */
                for (int k = 0; k < 3; ++k) {
                    o[k] = at[k] + xy[0] * a[k] + xy[1] * b[k] + frand(-0.25f, 0.25f) * r;
                    d[k] = frand(-1, 1);
                    dl += d[k] * d[k];
                }
            } else {
                const double t = frand(0, 1), u = 1 - t;
                const double w[4] = {u * u * u, 3 * u * u * t, 3 * u * t * t, t * t * t};
                for (int k = 0; k < 3; ++k) {
                    double blo = c[i].cp[0][k], bhi = blo, p = 0;
                    for (int q = 0; q < 4; ++q) {
                        blo = fmin(blo, c[i].cp[q][k]);
                        bhi = fmax(bhi, c[i].cp[q][k]);
                        p += w[q] * c[i].cp[q][k];
                    }
                    o[k] = frand((float)blo - 0.5f, (float)bhi + 0.5f);
                    d[k] = p - o[k];
                    dl += d[k] * d[k];
                }
            }
            dl = sqrt(dl);
            rays[i * PER + j] = (brt_ray){(float)o[0], (float)o[1], (float)o[2], 0,
                                          (float)(d[0] / dl), (float)(d[1] / dl),
                                          (float)(d[2] / dl), 5.0f};
        }
    }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
    print_message("cut loops: %d segments, %u references\n", NSEG, info.references);
    assert_true(info.references >= 3 * NSEG);
    int hits[BRT_METHOD_COUNT][MAX_CLASSES];
    match_brute_force(ctx, sc, c, NSEG, rays, NRAY, cls, hits);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        print_message("cut loops %s: of %d rays each, %d through the centreline and %d from "
                      "the crossing hit, all as brute force\n",
                      brt_method_name((brt_method)m), NRAY / 2, hits[m][0], hits[m][1]);
        assert_true(hits[m][0] > NRAY / 4);
    }
    /* Every ray from inside the tubes crosses a wall on its way out. */
    assert_int_equal(hits[BRT_METHOD_PHANTOM][1], NRAY / 2);
    free(rays);
    brt_scene_release(sc);
}

/* Joints of C1 strands: with the strand-end policy (an end counts only on a strand's own first
 * and last segment) dropping the interior end minima never loses a hit (no gap), never leaves
 * two accepted minima at one point (no double hit), and removes the spurious ones that counting
 * every end would add; budan's traversal with the policy agrees with the reference. */
static void test_strand_joints_no_gap_no_double(void **state)
{
    brt_context *ctx = *state;
    rng = test_seed(2718) | 1;
    brt_scene_data sd;
    brt_scene_data_init(&sd, "joints");
    enum { STRANDS = 40, PTS = 9 };
    for (int s = 0; s < STRANDS; ++s) {
        float p[PTS][4];
        for (int i = 0; i < PTS; ++i) {
            p[i][0] = 0.1f * (float)s + 0.05f * sinf((float)i + (float)s);
            p[i][1] = 1.0f - 0.25f * (float)i;
            p[i][2] = 0.1f * cosf(0.7f * (float)i + (float)s);
            p[i][3] = 0.01f;
        }
        assert_int_equal(brt_scene_add_strand(&sd, (const float (*)[4])p, PTS), 0);
    }
    brt_scene_data_finish(&sd);
    /* C1 joints: the end of one segment is the start of the next, tangents equal. */
    for (size_t k = 0; k < sd.nstrands; ++k)
        for (size_t i = sd.strand_first[k]; i + 1 < sd.strand_first[k + 1]; ++i)
            for (int j = 0; j < 3; ++j) {
                assert_true(sd.curves[i].cp[3][j] == sd.curves[i + 1].cp[0][j]);
                assert_true(fabsf((sd.curves[i].cp[3][j] - sd.curves[i].cp[2][j]) -
                                  (sd.curves[i + 1].cp[1][j] - sd.curves[i + 1].cp[0][j])) < 1e-6f);
            }
    enum { NRAY = 800 };
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    for (int i = 0; i < NRAY; ++i) {
        /* Aim at a joint (or near one), from the side. */
        const size_t seg = (size_t)i % sd.nseg;
        const float *j = sd.curves[seg].cp[3];
        float o[3] = {j[0] + frand(-0.5f, 0.5f), j[1] + frand(-0.5f, 0.5f), 3};
        float d[3] = {j[0] + frand(-0.012f, 0.012f) - o[0], j[1] + frand(-0.012f, 0.012f) - o[1],
                      j[2] - o[2]};
        rays[i] = (brt_ray){o[0], o[1], o[2], 0, d[0], d[1], d[2], INFINITY};
    }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, sd.curves, sd.ends, (uint32_t)sd.nseg, &sc), BRT_OK);
    brt_hit *hits = calloc(NRAY, sizeof *hits);
    assert_int_equal(brt_scene_intersect(sc, BRT_METHOD_BUDAN, BRT_QUERY_CLOSEST, rays, hits, NRAY,
                                         NULL),
                     BRT_OK);
    int spurious = 0, ref_hits = 0, disagree = 0;
    for (int i = 0; i < NRAY; ++i) {
        int hit_policy = 0, hit_all = 0, accepted_at_joint = 0;
        double best = INFINITY;
        for (size_t k = 0; k < sd.nseg; ++k) {
            brt_ref_result a, b;
            brt_ref_intersect(&rays[i], &sd.curves[k], sd.ends[k], &a);
            brt_ref_intersect(&rays[i], &sd.curves[k], BRT_END_T0 | BRT_END_T1, &b);
            hit_policy |= a.hit;
            hit_all |= b.hit;
            if (a.hit && a.min.s < best)
                best = a.min.s;
            for (int m = 0; m < b.nmin; ++m) {
                const brt_ref_min *x = &b.mins[m];
                const int interior_end = (x->t == 1 && !(sd.ends[k] & BRT_END_T1)) ||
                                         (x->t == 0 && !(sd.ends[k] & BRT_END_T0));
                if (interior_end && x->dist <= x->width)
                    ++spurious;
            }
            for (int m = 0; m < a.nmin; ++m) {
                const brt_ref_min *x = &a.mins[m];
                const int allowed = !((x->t == 1 && !(sd.ends[k] & BRT_END_T1)) ||
                                      (x->t == 0 && !(sd.ends[k] & BRT_END_T0)));
                if (allowed && x->dist <= x->width && (x->t == 0 || x->t == 1))
                    ++accepted_at_joint;
            }
        }
        assert_int_equal(hit_policy, hit_all); /* no gap */
        assert_true(accepted_at_joint <= 1);   /* never two at one joint */
        ref_hits += hit_policy;
        if ((hits[i].segment != BRT_NO_HIT) != hit_policy)
            ++disagree;
        else if (hit_policy)
            assert_true(fabs(hits[i].s - best) <= 1e-5 * best);
    }
    print_message("joints: %d of %d rays hit; %d interior end minima that counting every end "
                  "would accept, none with the policy; budan disagrees on %d\n",
                  ref_hits, NRAY, spurious, disagree);
    assert_true(ref_hits > NRAY / 4);
    assert_true(spurious > 0); /* the case exercises the policy */
    assert_int_equal(disagree, 0);
    free(rays);
    free(hits);
    brt_scene_release(sc);
    brt_scene_data_free(&sd);
}

/* Surface semantics, rays that run inside a strand across its joints: in through the open end
 * of a strand (caps open) or from a start inside the tube (sphere caps), along the axis at a
 * small angle, out through the wall of a later segment. Phantom follows the cone's far
 * crossings only where the ray can be inside a segment's tube (its start is within the hull, or
 * it passes an end's disk); this checks that no such exit is lost, against the exact reference
 * over the whole scene. The rays from outside are also traced with flat caps, where they meet
 * the cap closing the strand's end instead. */
static void test_surface_rays_inside_strands(void **state)
{
    brt_context *ctx = *state;
    rng = test_seed(1618) | 1;
    brt_scene_data sd;
    brt_scene_data_init(&sd, "inside");
    enum { STRANDS = 12, PTS = 13 };
    for (int s = 0; s < STRANDS; ++s) {
        float p[PTS][4];
        for (int i = 0; i < PTS; ++i) {
            /* a gentle arc along +y, strands 1 apart in x; radius 0.05 tapering to 0.03 */
            const float u = (float)i / (float)(PTS - 1);
            p[i][0] = (float)s + 0.3f * sinf(1.5f * u + (float)s);
            p[i][1] = 2.0f * u;
            p[i][2] = 0.3f * cosf(1.1f * u + 0.5f * (float)s);
            p[i][3] = 0.05f - 0.02f * u;
        }
        assert_int_equal(brt_scene_add_strand(&sd, (const float (*)[4])p, PTS), 0);
    }
    brt_scene_data_finish(&sd);
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, sd.curves, sd.ends, (uint32_t)sd.nseg, &sc), BRT_OK);
    const brt_bvh_node *nodes;
    const uint32_t *order;
    brt_scene_get_bvh(sc, &nodes, &order, NULL);
    const brt_scene_view v = {nodes, order, sd.curves, sd.ends};
    enum { NRAY = 400 };
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    brt_surface_hit *hits = calloc(NRAY, sizeof *hits);
    for (int pass = 0; pass < 3; ++pass) {
        const unsigned caps = pass == 0   ? BRT_CAPS_OPEN
                              : pass == 1 ? BRT_CAPS_SPHERE
                                          : BRT_CAPS_FLAT;
        for (int i = 0; i < NRAY; ++i) {
            const size_t k = (size_t)i % sd.nstrands;
            const brt_curve *first = &sd.curves[sd.strand_first[k]];
            /* the axis at the strand's start, and a target point a little off it */
            float a[3], len = 0, tgt[3], o[3], d[3];
            for (int j = 0; j < 3; ++j) {
                a[j] = first->cp[1][j] - first->cp[0][j];
                len += a[j] * a[j];
            }
            len = sqrtf(len);
            const size_t mid = sd.strand_first[k] + (size_t)(i / (int)sd.nstrands) % 3;
            for (int j = 0; j < 3; ++j) {
                a[j] /= len;
                tgt[j] = sd.curves[mid].cp[3][j] + frand(-0.02f, 0.02f);
            }
            if (pass != 1) {
                /* from outside, through the end's disk (off the axis by < r/2) */
                for (int j = 0; j < 3; ++j)
                    o[j] = first->cp[0][j] - 0.3f * a[j] + frand(-0.015f, 0.015f);
            } else {
                /* from a start inside the first segment's tube */
                for (int j = 0; j < 3; ++j)
                    o[j] = 0.5f * (first->cp[1][j] + first->cp[2][j]) + frand(-0.01f, 0.01f);
            }
            for (int j = 0; j < 3; ++j)
                d[j] = tgt[j] - o[j];
            rays[i] = (brt_ray){o[0], o[1], o[2], 0, d[0], d[1], d[2], INFINITY};
        }
        assert_int_equal(brt_scene_intersect_surface(sc, BRT_METHOD_PHANTOM, caps,
                                                     BRT_QUERY_CLOSEST, rays, hits, NRAY, NULL),
                         BRT_OK);
        int ref_hits = 0, past_first = 0, wrong = 0, caps_hit = 0;
        for (int i = 0; i < NRAY; ++i) {
            brt_ref_surface_scene_hit ref;
            brt_ref_trace_surface(&v, &rays[i], caps, &ref);
            if (!ref.hit) {
                wrong += hits[i].segment != BRT_NO_HIT;
                continue;
            }
            ++ref_hits;
            caps_hit += (hits[i].flags & BRT_SURFACE_CAP) != 0;
            const size_t k = (size_t)i % sd.nstrands;
            past_first += ref.segment > sd.strand_first[k];
            const double dl = sqrt((double)rays[i].dir_x * rays[i].dir_x +
                                   (double)rays[i].dir_y * rays[i].dir_y +
                                   (double)rays[i].dir_z * rays[i].dir_z);
            /* the same crossing: within 5e-4 along the ray (1-2% of the radius there) */
            if (hits[i].segment == BRT_NO_HIT || fabs(hits[i].s - ref.h.s) * dl > 5e-4) {
                ++wrong;
                print_error("inside strands (caps %u) ray %d: phantom segment %u s %.9g, "
                            "reference segment %u s %.9g\n",
                            caps, i, hits[i].segment, (double)hits[i].s, ref.segment, ref.h.s);
            }
        }
        print_message("inside strands (caps %s): %d of %d rays hit, %d of them past the first "
                      "segment, %d on a cap; phantom wrong on %d\n",
                      pass == 0 ? "open" : pass == 1 ? "sphere" : "flat", ref_hits, NRAY,
                      past_first, caps_hit, wrong);
        assert_true(ref_hits > NRAY / 2);
        if (pass < 2)
            assert_true(past_first > NRAY / 4); /* the case runs across joints */
        else
            assert_true(caps_hit > NRAY / 2); /* the case meets the flat caps */
        assert_int_equal(wrong, 0);
    }
    free(rays);
    free(hits);
    brt_scene_release(sc);
    brt_scene_data_free(&sd);
}

static void test_scene_argument_errors(void **state)
{
    brt_context *ctx = *state;
    brt_scene *sc = (brt_scene *)&sc;
    brt_curve c[2] = {{{{0, 0, 0, 0.1f}, {1, 0, 0, 0.1f}, {2, 0, 0, 0.1f}, {3, 0, 0, 0.1f}}}};
    c[1] = c[0];
    brt_scene_release(NULL);
    assert_int_equal(brt_scene_create(NULL, c, NULL, 1, &sc), BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_scene_create(ctx, c, NULL, 0, &sc), BRT_ERR_INVALID_ARG);
    assert_null(sc);
    assert_non_null(strstr(brt_last_error(ctx), "count is 0"));
    c[1].cp[2][1] = NAN;
    assert_int_equal(brt_scene_create(ctx, c, NULL, 2, &sc), BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(ctx), "segment 1, control point 2: y is NaN"));
    c[1].cp[2][1] = INFINITY;
    assert_int_equal(brt_scene_create(ctx, c, NULL, 2, &sc), BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(ctx), "segment 1, control point 2: y is infinite"));
    c[1].cp[2][1] = 0;
    c[1].cp[3][3] = -1;
    assert_int_equal(brt_scene_create(ctx, c, NULL, 2, &sc), BRT_ERR_INVALID_ARG);
    assert_non_null(strstr(brt_last_error(ctx), "segment 1, control point 3: negative radius"));
    c[1].cp[3][3] = 0.1f;
    const uint8_t bad_ends[2] = {1, 7};
    assert_int_equal(brt_scene_create(ctx, c, bad_ends, 2, &sc), BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_scene_create(ctx, c, NULL, 2, &sc), BRT_OK);
    brt_ray r = {1.5f, 0, -5, 0, 0, 0, 1, INFINITY};
    brt_hit h;
    assert_int_equal(brt_scene_intersect(sc, (brt_method)9, BRT_QUERY_CLOSEST, &r, &h, 1, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_scene_intersect(sc, BRT_METHOD_BUDAN, (brt_query)5, &r, &h, 1, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_scene_intersect(sc, BRT_METHOD_BUDAN, BRT_QUERY_CLOSEST, &r, &h, 0, NULL),
                     BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_scene_intersect(sc, BRT_METHOD_BUDAN, BRT_QUERY_CLOSEST, &r, &h, 1, NULL),
                     BRT_OK);
    assert_true(h.segment == 0 || h.segment == 1); /* two identical segments: either */
    assert_true(fabsf(h.s - 5) < 1e-5f && fabsf(h.t - 0.5f) < 1e-5f);
    brt_scene_release(sc);
}

/* Rays that cannot hit miss, through the whole traversal and under every method, query and
 * semantics: [tmin, tmax] reversed, too short or beyond the scene, NaN in the origin, tmin or
 * tmax, a zero direction, tmin = tmax = infinity. Each bad ray is a variant of one aimed at a
 * segment's centreline point C(1/2), which every method hits. */
static void test_rays_that_cannot_hit(void **state)
{
    enum { NSEG = 200, AIM = 8, VARIANTS = 9 };
    brt_context *ctx = *state;
    brt_curve *c = random_soup(NSEG, 1.0f, 0.2f, 0.01f);
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    brt_ray rays[AIM * VARIANTS];
    for (int a = 0; a < AIM; ++a) {
        const brt_curve *g = &c[a * (NSEG / AIM)];
        float m[2];
        for (int k = 0; k < 2; ++k)
            m[k] = (g->cp[0][k] + 3 * g->cp[1][k] + 3 * g->cp[2][k] + g->cp[3][k]) / 8;
        const brt_ray aimed = {m[0], m[1], 3, 0, 0, 0, -1, INFINITY};
        for (int v = 0; v < VARIANTS; ++v)
            rays[v * AIM + a] = aimed;
        rays[1 * AIM + a].tmin = 6; /* reversed: the hits lie at s in [1.8, 4.2] */
        rays[1 * AIM + a].tmax = 4;
        rays[2 * AIM + a].tmax = 0.5f; /* short of the scene */
        rays[3 * AIM + a].tmin = 10; /* beyond it */
        rays[4 * AIM + a].org_x = NAN;
        rays[5 * AIM + a].dir_z = 0; /* a zero direction */
        rays[6 * AIM + a].tmin = NAN;
        rays[7 * AIM + a].tmax = NAN;
        rays[8 * AIM + a].tmin = INFINITY;
    }
    for (int m = 0; m < BRT_METHOD_COUNT; ++m)
        for (int q = 0; q < 2; ++q) {
            uint32_t seg[AIM * VARIANTS];
            if (brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE) {
                brt_surface_hit h[AIM * VARIANTS];
                assert_int_equal(brt_scene_intersect_surface(sc, (brt_method)m, BRT_CAPS_SPHERE,
                                                             (brt_query)q, rays, h,
                                                             AIM * VARIANTS, NULL),
                                 BRT_OK);
                for (int i = 0; i < AIM * VARIANTS; ++i)
                    seg[i] = h[i].segment;
            } else {
                brt_hit h[AIM * VARIANTS];
                assert_int_equal(brt_scene_intersect(sc, (brt_method)m, (brt_query)q, rays, h,
                                                     AIM * VARIANTS, NULL),
                                 BRT_OK);
                for (int i = 0; i < AIM * VARIANTS; ++i)
                    seg[i] = h[i].segment;
            }
            for (int i = 0; i < AIM * VARIANTS; ++i) {
                if ((i < AIM) != (seg[i] != BRT_NO_HIT))
                    fail_msg("method %d, query %d: ray %d (variant %d) %s", m, q, i, i / AIM,
                             i < AIM ? "missed" : "hit");
            }
        }
    brt_scene_release(sc);
    free(c);
}

/* The camera: the centre pixel looks at `look`, rays made on the device agree with the
 * camera's formula, and bad cameras are refused. */
static void test_camera(void **state)
{
    brt_context *ctx = *state;
    brt_camera cam;
    const float eye[3] = {0, 0, 5}, look[3] = {0, 0, 0}, up[3] = {0, 1, 0};
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up, 40, 101, 51), BRT_OK);
    brt_ray *rays = calloc(101 * 51, sizeof *rays);
    assert_int_equal(brt_camera_rays(ctx, &cam, 101, 51, rays), BRT_OK);
    const brt_ray *c = &rays[25 * 101 + 50];
    assert_true(fabsf(c->dir_x) < 1e-6f && fabsf(c->dir_y) < 1e-6f && c->dir_z < 0);
    assert_true(c->org_z == 5 && c->tmin == 0 && isinf(c->tmax));
    /* Up in the image is +y: row 0 looks up, column 0 looks left (-x). */
    assert_true(rays[50].dir_y > 0 && rays[25 * 101].dir_x < 0);
    /* The vertical field of view: 40 degrees edge to edge, so pixel centres half a pixel in. */
    const brt_ray *top = &rays[50], *bot = &rays[50 * 101 + 50];
    double a = atan2(top->dir_y, -top->dir_z) - atan2(bot->dir_y, -bot->dir_z);
    const double want = 2 * atan(tan(20 * 3.14159265358979 / 180) * 50.0 / 51);
    assert_true(fabs(a - want) < 1e-5);
    assert_int_equal(brt_camera_look_at(&cam, eye, eye, up, 40, 10, 10), BRT_ERR_INVALID_ARG);
    const float up_bad[3] = {0, 0, 1};
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up_bad, 40, 10, 10), BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up, 180, 10, 10), BRT_ERR_INVALID_ARG);
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up, 40, 0, 10), BRT_ERR_INVALID_ARG);
    free(rays);
}

/* Fails unless the w x h records of `size` bytes in render and trace are the same bits; returns
 * the pixels hit. s_at, seg_at: where a record holds s and segment. */
static int same_pixels(int method, const void *render, const void *trace, size_t size, int w,
                       int h, size_t s_at, size_t seg_at)
{
    const unsigned char *r = render, *t = trace;
    int hits = 0;
    for (int i = 0; i < w * h; ++i, r += size, t += size) {
        float rs, ts;
        uint32_t rseg, tseg;
        memcpy(&rs, r + s_at, sizeof rs);
        memcpy(&ts, t + s_at, sizeof ts);
        memcpy(&rseg, r + seg_at, sizeof rseg);
        memcpy(&tseg, t + seg_at, sizeof tseg);
        if (memcmp(r, t, size) != 0)
            fail_msg("%s pixel (%d, %d): render segment %u s %.9g, trace %u s %.9g",
                     brt_method_name((brt_method)method), i % w, i / w, rseg, (double)rs, tseg,
                     (double)ts);
        hits += tseg != BRT_NO_HIT;
    }
    return hits;
}

/* Renders the w x h image of cam with every method and traces the same camera rays one by one
 * (the render kernels start each tile's rays from the front that brt_tile_front_make finds for
 * it, the trace kernels from the root): every pixel the same, bit for bit, where no two
 * segments meet at the same s, as in a soup. Returns the fewest pixels hit by any method. */
static int render_as_traced(brt_context *ctx, brt_scene *sc, const brt_camera *cam, int W, int H,
                            const char *what)
{
    brt_ray *rays = calloc((size_t)W * H, sizeof *rays);
    assert_int_equal(brt_camera_rays(ctx, cam, W, H, rays), BRT_OK);
    brt_hit *rh = malloc((size_t)W * H * sizeof *rh), *th = malloc((size_t)W * H * sizeof *th);
    brt_surface_hit *rs = malloc((size_t)W * H * sizeof *rs);
    brt_surface_hit *ts = malloc((size_t)W * H * sizeof *ts);
    int fewest = W * H;
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        const int surface = brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE;
        int hits = 0;
        /* A pattern that no pixel keeps unless the kernel writes it. */
        memset(rh, 0xA5, (size_t)W * H * sizeof *rh);
        memset(rs, 0xA5, (size_t)W * H * sizeof *rs);
        if (surface) {
            assert_int_equal(brt_scene_render_surface(sc, (brt_method)m, BRT_CAPS_SPHERE, cam, W,
                                                      H, rs, NULL),
                             BRT_OK);
            assert_int_equal(brt_scene_intersect_surface(sc, (brt_method)m, BRT_CAPS_SPHERE,
                                                         BRT_QUERY_CLOSEST, rays, ts, W * H, NULL),
                             BRT_OK);
            hits = same_pixels(m, rs, ts, sizeof *rs, W, H, offsetof(brt_surface_hit, s),
                               offsetof(brt_surface_hit, segment));
        } else {
            assert_int_equal(brt_scene_render(sc, (brt_method)m, cam, W, H, rh, NULL), BRT_OK);
            assert_int_equal(brt_scene_intersect(sc, (brt_method)m, BRT_QUERY_CLOSEST, rays, th,
                                                 W * H, NULL),
                             BRT_OK);
            hits = same_pixels(m, rh, th, sizeof *rh, W, H, offsetof(brt_hit, s),
                               offsetof(brt_hit, segment));
        }
        print_message("render %s, %s: %d of %d pixels hit, all as traced\n", what,
                      brt_method_name((brt_method)m), hits, W * H);
        if (hits < fewest)
            fewest = hits;
    }
    free(rh);
    free(th);
    free(rs);
    free(ts);
    free(rays);
    return fewest;
}

/* render_as_traced() of the w x h view from eye towards look (up +y, fov degrees), with at
 * least min_hits pixels hit by every method. */
static void view_renders_as_traced(brt_context *ctx, brt_scene *sc, const float eye[3],
                                   const float look[3], float fov, int w, int h,
                                   const char *what, int min_hits)
{
    brt_camera cam;
    const float up[3] = {0, 1, 0};
    assert_int_equal(brt_camera_look_at(&cam, eye, look, up, fov, (uint32_t)w, (uint32_t)h),
                     BRT_OK);
    const int fewest = render_as_traced(ctx, sc, &cam, w, h, what);
    if (fewest < min_hits)
        fail_msg("%s: %d pixels hit, fewer than %d", what, fewest, min_hits);
}

/* The render kernels take the image tile by tile (BRT_RENDER_TILE pixels a side): every pixel
 * of an image whose sides are not multiples of the tile gets the same hit, bit for bit, as its
 * camera ray traced alone. */
static void test_render_matches_trace(void **state)
{
    brt_context *ctx = *state;
    rng = test_seed(2024) | 1;
    enum { W = 101, H = 51, NSEG = 3000 };
    brt_curve *c = random_soup(NSEG, 1.0f, 0.2f, 0.01f);
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    const float eye[3] = {0.3f, 0.2f, 4}, look[3] = {0, 0, 0};
    view_renders_as_traced(ctx, sc, eye, look, 40, W, H, "soup", W * H / 10 + 1);
    brt_scene_release(sc);
    free(c);
}

/* The render kernels' work-groups share the tiles out through a counter that each launch leaves
 * zero (kernels/entry.cl): a launch runs at most a few work-groups a compute unit, so that an
 * image of hundreds of tiles takes each of them through many, and one of a few tiles leaves most
 * of them none. Images of either kind, from a different camera each time, one after the other:
 * every pixel as its camera ray traced alone (a tile that a launch skipped would keep the hits
 * of the render before, another camera's), for every method. */
static void test_render_shares_out_tiles(void **state)
{
    brt_context *ctx = *state;
    rng = test_seed(2026) | 1;
    enum { NSEG = 2000 };
    brt_curve *c = random_soup(NSEG, 1.0f, 0.2f, 0.01f);
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    brt_context_info info;
    assert_int_equal(brt_context_get_info(ctx, &info), BRT_OK);
    const struct {
        float eye[3];
        int w, h;
    } views[] = {
        {{0.3f, 0.2f, 4}, 331, 219},   /* 21 x 14 tiles, the last column and row partial */
        {{-0.5f, 0.1f, 3.5f}, 40, 40}, /* 3 x 3 */
        {{0.2f, -0.4f, 3}, 331, 219},  /* as the first, from elsewhere */
        {{0.1f, 0.3f, 3.8f}, 16, 16},  /* one */
        {{0.3f, 0.2f, 4}, 64, 200},    /* 4 x 13 */
    };
    for (size_t v = 0; v < sizeof views / sizeof views[0]; ++v) {
        const float look[3] = {0, 0, 0};
        char what[64];
        const int ts = BRT_RENDER_TILE;
        snprintf(what, sizeof what, "%dx%d, %d tiles on %u compute units", views[v].w, views[v].h,
                 (views[v].w + ts - 1) / ts * ((views[v].h + ts - 1) / ts), info.compute_units);
        view_renders_as_traced(ctx, sc, views[v].eye, look, 40, views[v].w, views[v].h, what,
                               views[v].w * views[v].h / 10);
    }
    brt_scene_release(sc);
    free(c);
}

/* A tile's front (kernels/camera.cl) drops no box that one of its rays enters. A ball of short
 * hairs, 24,000 segments, whose tree's top is world-frame nodes (above 4096 references; the
 * fronts replace them), seen from outside (the ball filling the image), from far away (the
 * ball inside a few tiles, whose fronts then stop at eight entries), along an axis (the
 * centre rays' x and y components about 0, of either sign within a tile), and from its centre
 * with a wide field of view (the origin inside every box on the way out): every method's
 * pixels as its camera rays traced alone, bit for bit. */
static void test_render_fronts_drop_nothing(void **state)
{
    brt_context *ctx = *state;
    rng = test_seed(2025) | 1;
    enum { NSEG = 24000 };
    brt_curve *c = calloc(NSEG, sizeof *c);
    for (int i = 0; i < NSEG; ++i) {
        float u[3], v[3], l2 = 0;
        do {
            l2 = 0;
            for (int k = 0; k < 3; ++k) {
                u[k] = frand(-1, 1);
                l2 += u[k] * u[k];
            }
        } while (l2 > 1 || l2 < 0.01f);
        for (int k = 0; k < 3; ++k) {
            u[k] /= sqrtf(l2);
            v[k] = u[k] + frand(-0.3f, 0.3f); /* the hair's direction, tilted */
        }
        const float len = frand(0.1f, 0.3f);
        for (int p = 0; p < 4; ++p) {
            for (int k = 0; k < 3; ++k)
                c[i].cp[p][k] = u[k] + v[k] * len * (float)p / 3 + frand(-0.01f, 0.01f);
            c[i].cp[p][3] = 0.004f * (1 - 0.2f * (float)p);
        }
    }
    brt_scene *sc = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &sc), BRT_OK);
    const struct {
        const char *what;
        float eye[3], look[3], fov;
        int w, h, min_hits;
    } views[] = {
        {"outside", {0.3f, 0.2f, 3.5f}, {0, 0, 0}, 45, 77, 45, 77 * 45 / 4},
        {"far away", {1, 2, 60}, {0, 0, 0}, 6, 90, 70, 300},
        {"along z", {0, 0, 4}, {0, 0, 0}, 40, 64, 48, 64 * 48 / 4},
        {"from the centre", {0, 0, 0}, {1, 0.3f, 0.2f}, 110, 83, 61, 83 * 61 / 4},
    };
    for (size_t v = 0; v < sizeof views / sizeof views[0]; ++v)
        view_renders_as_traced(ctx, sc, views[v].eye, views[v].look, views[v].fov, views[v].w,
                               views[v].h, views[v].what, views[v].min_hits);
    brt_scene_release(sc);
    free(c);
}

/* The two traversal paths that only PoCL's CPU devices take by default (kernels/bvh.cl): the
 * prefetch at a push, a hint, and the entered children as the bits of one movmskps. With both
 * off (the portable code that other devices compile), every method's closest and any hits on a
 * soup are the same, bit for bit. The default context's options name BRT_POCL_CPU exactly where
 * the library sets it. */
static void test_cpu_paths_change_no_hit(void **state)
{
    brt_context *ctx = *state, *off = NULL;
    brt_context_info info;
    assert_int_equal(brt_context_get_info(ctx, &info), BRT_OK);
    const int pocl = strstr(info.platform, "Portable Computing Language") != NULL;
    if (pocl && (strstr(info.device, "pthread") || strstr(info.device, "cpu")))
        assert_non_null(strstr(info.build_options, "-DBRT_POCL_CPU=1"));
    if (!pocl)
        assert_null(strstr(info.build_options, "BRT_POCL_CPU"));
    const brt_context_desc desc = {NULL, NULL, "", "-DBRT_PREFETCH=0 -DBRT_MOVMSK=0"};
    assert_int_equal(brt_context_create(&desc, &off), BRT_OK);
    rng = test_seed(77) | 1;
    enum { NSEG = 4000, NRAY = 3000 };
    brt_curve *c = random_soup(NSEG, 1.0f, 0.2f, 0.01f);
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    for (int i = 0; i < NRAY; ++i) {
        rays[i].org_x = frand(-1.5f, 1.5f);
        rays[i].org_y = frand(-1.5f, 1.5f);
        rays[i].org_z = 3.0f;
        rays[i].dir_x = frand(-0.3f, 0.3f);
        rays[i].dir_y = frand(-0.3f, 0.3f);
        rays[i].dir_z = -1.0f;
        rays[i].tmin = 0.0f;
        rays[i].tmax = INFINITY;
    }
    brt_scene *a = NULL, *b = NULL;
    assert_int_equal(brt_scene_create(ctx, c, NULL, NSEG, &a), BRT_OK);
    assert_int_equal(brt_scene_create(off, c, NULL, NSEG, &b), BRT_OK);
    brt_hit *ha = calloc(NRAY, sizeof *ha), *hb = calloc(NRAY, sizeof *hb);
    brt_surface_hit *sa = calloc(NRAY, sizeof *sa), *sb = calloc(NRAY, sizeof *sb);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m)
        for (int q = 0; q < 2; ++q) {
            const brt_query query = q ? BRT_QUERY_ANY : BRT_QUERY_CLOSEST;
            int hits = 0;
            if (brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE) {
                assert_int_equal(brt_scene_intersect_surface(a, (brt_method)m, BRT_CAPS_SPHERE,
                                                             query, rays, sa, NRAY, NULL),
                                 BRT_OK);
                assert_int_equal(brt_scene_intersect_surface(b, (brt_method)m, BRT_CAPS_SPHERE,
                                                             query, rays, sb, NRAY, NULL),
                                 BRT_OK);
                assert_memory_equal(sa, sb, NRAY * sizeof *sa);
                for (int i = 0; i < NRAY; ++i)
                    hits += sa[i].segment != BRT_NO_HIT;
            } else {
                assert_int_equal(brt_scene_intersect(a, (brt_method)m, query, rays, ha, NRAY,
                                                     NULL),
                                 BRT_OK);
                assert_int_equal(brt_scene_intersect(b, (brt_method)m, query, rays, hb, NRAY,
                                                     NULL),
                                 BRT_OK);
                assert_memory_equal(ha, hb, NRAY * sizeof *ha);
                for (int i = 0; i < NRAY; ++i)
                    hits += ha[i].segment != BRT_NO_HIT;
            }
            assert_true(hits > NRAY / 10);
        }
    print_message("prefetch and movmskps (%s): the same hits with both off\n",
                  info.build_options);
    free(ha);
    free(hb);
    free(sa);
    free(sb);
    brt_scene_release(a);
    brt_scene_release(b);
    brt_context_release(off);
    free(rays);
    free(c);
}

/* The tree is the same however many threads build it ($BRT_BUILD_THREADS): the binary nodes,
 * the reference order and the counts, and so the hits; a bad value is refused, naming it. */
static void test_build_threads_same_tree(void **state)
{
    brt_context *ctx = *state;
    rng = 77;
    enum { N = 12000, NRAY = 4096 };
    brt_curve *c = random_soup(N, 4.0f, 0.3f, 0.01f);
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    for (int i = 0; i < NRAY; ++i) {
        const float o[3] = {frand(-6, 6), frand(-6, 6), -9};
        const float a[3] = {frand(-4, 4), frand(-4, 4), frand(-4, 4)};
        rays[i] = (brt_ray){o[0], o[1], o[2], 0, a[0] - o[0], a[1] - o[1], a[2] - o[2], INFINITY};
    }
    static const char *const threads[] = {"1", "2", "5"};
    brt_scene *sc[3] = {NULL, NULL, NULL};
    const brt_bvh_node *nodes[3];
    const uint32_t *order[3];
    brt_bvh_info info[3];
    brt_surface_hit *hits[3];
    for (int k = 0; k < 3; ++k) {
        setenv("BRT_BUILD_THREADS", threads[k], 1);
        assert_int_equal(brt_scene_create(ctx, c, NULL, N, &sc[k]), BRT_OK);
        assert_int_equal(brt_scene_get_bvh(sc[k], &nodes[k], &order[k], &info[k]), BRT_OK);
        hits[k] = calloc(NRAY, sizeof *hits[k]);
        assert_int_equal(brt_scene_intersect_surface(sc[k], BRT_METHOD_PHANTOM, BRT_CAPS_OPEN,
                                                     BRT_QUERY_CLOSEST, rays, hits[k], NRAY, NULL),
                         BRT_OK);
        print_message("build threads %s: %u references, %u nodes, %u device nodes, %.1f ms\n",
                      threads[k], info[k].references, info[k].nodes, info[k].device_nodes,
                      info[k].build_ms);
    }
    unsetenv("BRT_BUILD_THREADS");
    /* Enough references for several jobs (a job here holds at most JOB_REFS of them, 4096:
     * host/bvh_build.c). */
    assert_true(info[0].references > 4 * 4096);
    size_t nhit = 0;
    for (int i = 0; i < NRAY; ++i)
        nhit += hits[0][i].segment != BRT_NO_HIT;
    assert_true(nhit > NRAY / 20);
    for (int k = 1; k < 3; ++k) {
        assert_int_equal(info[k].references, info[0].references);
        assert_int_equal(info[k].nodes, info[0].nodes);
        assert_int_equal(info[k].leaves, info[0].leaves);
        assert_int_equal(info[k].depth, info[0].depth);
        assert_int_equal(info[k].device_nodes, info[0].device_nodes);
        assert_int_equal(info[k].oriented_nodes, info[0].oriented_nodes);
        assert_int_equal(info[k].stack_need, info[0].stack_need);
        assert_memory_equal(nodes[k], nodes[0], info[0].nodes * sizeof *nodes[0]);
        assert_memory_equal(order[k], order[0], info[0].references * sizeof *order[0]);
        assert_memory_equal(hits[k], hits[0], NRAY * sizeof *hits[0]);
    }
    for (int k = 0; k < 3; ++k) {
        brt_scene_release(sc[k]);
        free(hits[k]);
    }
    static const char *const bad[] = {"0", "257", "two", "2x", "-1"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
        setenv("BRT_BUILD_THREADS", bad[k], 1);
        brt_scene *s = (brt_scene *)&s;
        assert_int_equal(brt_scene_create(ctx, c, NULL, 16, &s), BRT_ERR_INVALID_ARG);
        assert_null(s);
        char want[64];
        snprintf(want, sizeof want, "BRT_BUILD_THREADS '%s'", bad[k]);
        assert_non_null(strstr(brt_last_error(ctx), want));
    }
    unsetenv("BRT_BUILD_THREADS");
    free(rays);
    free(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bvh_invariants),
        cmocka_unit_test(test_deep_tree_within_stack),
        cmocka_unit_test(test_traversal_matches_brute_force),
        cmocka_unit_test(test_oriented_nodes_match_brute_force),
        cmocka_unit_test(test_crossed_bundles_get_frames),
        cmocka_unit_test(test_cut_loops_match_brute_force),
        cmocka_unit_test(test_strand_joints_no_gap_no_double),
        cmocka_unit_test(test_surface_rays_inside_strands),
        cmocka_unit_test(test_scene_argument_errors),
        cmocka_unit_test(test_rays_that_cannot_hit),
        cmocka_unit_test(test_camera),
        cmocka_unit_test(test_render_matches_trace),
        cmocka_unit_test(test_render_fronts_drop_nothing),
        cmocka_unit_test(test_render_shares_out_tiles),
        cmocka_unit_test(test_cpu_paths_change_no_hit),
        cmocka_unit_test(test_build_threads_same_tree),
    };
    return cmocka_run_group_tests_name("bvh", tests, test_context_setup, test_context_teardown);
}
