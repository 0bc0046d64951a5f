/* test_bvh_build.c - the host BVH builder: its invariants on soups and single segments, the
 * wide device tree within the traversal stack, oriented frames (traced as brute force does), and
 * the same tree for any number of build threads. */
#include <math.h>

#include "bezierrt.h"
#include "bvh_common.h"
#include "test_common.h"

static int box_inside(const brt_bvh_node *in, const brt_bvh_node *out)
{
    return in->min_x >= out->min_x && in->min_y >= out->min_y && in->min_z >= out->min_z &&
           in->max_x <= out->max_x && in->max_y <= out->max_y && in->max_z <= out->max_z;
}

static int point_inside(const brt_bvh_node *nd, double x, double y, double z)
{
    return x >= nd->min_x && x <= nd->max_x && y >= nd->min_y && y <= nd->max_y && z >= nd->min_z &&
           z <= nd->max_z;
}

/* Most leaves a segment may be referenced from (MAX_PIECES in host/bvh_build.c). */
#define MAX_REFS 4

static const char *const quality_names[] = {"default", "low", "medium", "high"};

/* Checks the builder's invariants on the n segments c, the tree built at `quality`, and returns
 * the number of references. */
static uint32_t check_bvh_q(brt_context *ctx, const brt_curve *c, uint32_t n,
                            brt_build_quality quality)
{
    brt_scene *sc = NULL;
    const brt_scene_desc desc = {c, NULL, n, quality};
    assert_int_equal(brt_scene_create_desc(ctx, &desc, &sc), BRT_OK);
    const brt_bvh_node *nodes;
    const uint32_t *order;
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, &nodes, &order, &info), BRT_OK);
    print_message("bvh (%s): %u segments, %u references, %u nodes, %u leaves, depth %u, largest "
                  "leaf %u, %.1f ms, %.1f bytes per segment on the device\n",
                  quality_names[info.quality], n, info.references, info.nodes, info.leaves,
                  info.depth, info.max_leaf_size, info.build_ms, (double)info.bytes / n);
    assert_int_equal(info.quality, quality ? (int)quality : BRT_BUILD_QUALITY_MEDIUM);
    assert_int_equal(info.nodes, 2 * info.leaves - 1);
    assert_true(info.depth < BRT_BVH_STACK);
    /* The collapse into wide nodes keeps them full: children a device node (every device node
     * but the root is a child; the leaves are the rest). */
    const double fill = (double)(info.device_nodes - 1 + info.leaves) / info.device_nodes;
    print_message("bvh: %u device nodes, %.2f children a node\n", info.device_nodes, fill);
    /* A collapse that pulls up the largest inner child first falls short of this bound: it
     * leaves many nodes of two leaves under full ones. */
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

static uint32_t check_bvh(brt_context *ctx, const brt_curve *c, uint32_t n)
{
    return check_bvh_q(ctx, c, n, BRT_BUILD_QUALITY_DEFAULT);
}

static void test_bvh_invariants(void **state)
{
    bvh_rng = test_seed(31337) | 1;
    brt_curve *c = bvh_random_soup(5000, 2, 0.1f, 0.01f);
    for (int q = BRT_BUILD_QUALITY_LOW; q <= BRT_BUILD_QUALITY_HIGH; ++q)
        check_bvh_q(*state, c, 5000, (brt_build_quality)q);
    /* Identical segments: every centroid equal (and every Morton code); split by index, still
     * a valid tree. */
    for (int i = 1; i < 300; ++i)
        c[i] = c[0];
    for (int q = BRT_BUILD_QUALITY_LOW; q <= BRT_BUILD_QUALITY_HIGH; ++q) {
        check_bvh_q(*state, c, 300, (brt_build_quality)q);
        check_bvh_q(*state, c, 1, (brt_build_quality)q);
    }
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
    assert_int_equal(check_bvh_q(*state, &d, 1, BRT_BUILD_QUALITY_HIGH), 4);
    /* The low quality keeps every segment whole. */
    assert_int_equal(check_bvh_q(*state, &d, 1, BRT_BUILD_QUALITY_LOW), 1);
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
    assert_int_equal(
        brt_scene_intersect(sc, BRT_METHOD_BUDAN, BRT_QUERY_CLOSEST, rays, hits, 2, NULL), BRT_OK);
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
 * kernel's hit on it. The outer cube's half-side is 2^32, so that the innermost segments, 4^-26
 * of it, lie well inside the input range (include/bezierrt.h, "The input range"). */
static void deep_tree_within_stack(brt_context *ctx, brt_build_quality quality)
{
    enum { LEVELS = 26, N = 7 * LEVELS + 1 };
    brt_curve c[N];
    brt_ray rays[N];
    double half = 0x1p32;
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
    const brt_scene_desc desc = {c, NULL, N, quality};
    assert_int_equal(brt_scene_create_desc(ctx, &desc, &sc), BRT_OK);
    const brt_bvh_node *nodes;
    const uint32_t *order;
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, &nodes, &order, &info), BRT_OK);
    print_message("deep (%s): depth %u, %u nodes, %u device nodes, stack need %u of %d\n",
                  quality_names[quality], info.depth, info.nodes, info.device_nodes,
                  info.stack_need, BRT_BVH_STACK);
    assert_true(info.stack_need <= BRT_BVH_STACK);
    assert_true(info.device_nodes < (info.nodes - 1) / 4); /* binary: (nodes - 1) / 2 */
    brt_hit hits[N];
    brt_pair_hit ph[N];
    assert_int_equal(
        brt_scene_intersect(sc, BRT_METHOD_BUDAN, BRT_QUERY_CLOSEST, rays, hits, N, NULL), BRT_OK);
    assert_int_equal(brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, rays, c, ph, N, NULL), BRT_OK);
    for (int i = 0; i < N; ++i) {
        assert_true(ph[i].hit);
        assert_int_equal(hits[i].segment, (uint32_t)i);
        assert_true(hits[i].s == ph[i].s && hits[i].t == ph[i].t);
    }
    brt_scene_release(sc);
}

static void test_deep_tree_within_stack(void **state)
{
    for (int q = BRT_BUILD_QUALITY_LOW; q <= BRT_BUILD_QUALITY_HIGH; ++q)
        deep_tree_within_stack(*state, (brt_build_quality)q);
}

/* Oriented nodes (a frame about the hairs' common direction): straight parallel diagonal
 * hairs, as on a patch of fur, centred at (at, at, at), whose tree gets them, traced as brute
 * force does; at least min_hits of each class of 80 rays hit. Their frame's
 * axes are the host's (host/bvh_build.c, frame_axes: z the hairs' direction). The rays: aimed
 * at a hair; grazing one at (1 - 1e-4) of its radius off its axis along the frame's x or y
 * axis, normal to both (so parallel to its box's faces in the frame, 1e-4 r inside: a box a
 * few ulps too tight loses them); the same at 0.99 r from 2000 units away (the pad that covers
 * the rounding of the ray's transform, 1e-3 there, grows with |o|); along a world axis. */
static void oriented_patch(brt_context *ctx, double at, int min_hits, brt_build_quality quality)
{
    bvh_rng = test_seed(9001) | 1;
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
        const double x = bvh_frand(-0.6f, 0.6f), y = bvh_frand(-0.6f, 0.6f),
                     h = bvh_frand(0.08f, 0.12f);
        const float r = bvh_frand(0.003f, 0.008f);
        for (int p = 0; p < 4; ++p) {
            for (int k = 0; k < 3; ++k)
                c[i].cp[p][k] = (float)(at + x * fx[k] + y * fy[k] + h * (p / 3.0) * u[k]);
            c[i].cp[p][3] = r;
        }
    }
    brt_scene *sc = NULL;
    const brt_scene_desc desc = {c, NULL, NSEG, quality};
    assert_int_equal(brt_scene_create_desc(ctx, &desc, &sc), BRT_OK);
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
    print_message("oriented (%s, at %g): %u segments, %u references, %u of %u device nodes "
                  "oriented\n",
                  quality_names[quality], at, NSEG, info.references, info.oriented_nodes,
                  info.device_nodes);
    assert_true(info.oriented_nodes > info.device_nodes / 2);
    assert_true(info.references < NSEG + NSEG / 10); /* straight hairs stay whole */
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    int cls[NRAY];
    for (int i = 0; i < NRAY; ++i) {
        const brt_curve *h = &c[(size_t)i * 13 % NSEG];
        const double t = bvh_frand(0.05f, 0.95f), w = 1 - t;
        const double bw[4] = {w * w * w, 3 * w * w * t, 3 * w * t * t, t * t * t};
        double p[4] = {0, 0, 0, 0};
        for (int q = 0; q < 4; ++q)
            for (int k = 0; k < 4; ++k)
                p[k] += bw[q] * h->cp[q][k];
        double o[3], d[3] = {bvh_frand(-1, 1), bvh_frand(-1, 1), bvh_frand(-1, 1)};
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
    int hits[BRT_METHOD_COUNT][BVH_MAX_CLASSES];
    bvh_match_brute_force(ctx, sc, c, NSEG, rays, NRAY, cls, hits);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        print_message("oriented %s: of %d rays each, %d aimed, %d grazing, %d grazing from 2000 "
                      "away, %d along an axis hit, all as brute force\n",
                      brt_method_name((brt_method)m), NRAY / 4, hits[m][0], hits[m][1], hits[m][2],
                      hits[m][3]);
        for (int k = 0; k < BVH_MAX_CLASSES; ++k)
            assert_true(hits[m][k] >= min_hits);
    }
    free(rays);
    free(c);
    brt_scene_release(sc);
}

/* The patch at the origin, where at least 90% of each class hits, and moved to (1e4, 1e4,
 * 1e4), where the frames' offsets and the pad's base are 1e4 and float32 rounds the hairs and
 * rays by 1e-3 (a fifth of a radius): fewer grazing rays hit there, but each as brute force. At
 * every build quality: high's boxes in double, medium's and low's from float points padded by
 * their rounding bound. */
static void test_oriented_nodes_match_brute_force(void **state)
{
    for (int q = BRT_BUILD_QUALITY_LOW; q <= BRT_BUILD_QUALITY_HIGH; ++q) {
        oriented_patch(*state, 0.0, 72, (brt_build_quality)q);
        oriented_patch(*state, 1e4, 32, (brt_build_quality)q);
    }
}

/* Two bundles of straight hairs crossing at right angles, along (1, 1, 1) and (1, -1, 0),
 * interleaved 0.05 apart along their common normal: the mean direction of all suits neither,
 * so a node's frame comes from one child's own hairs; at medium and high every device node is
 * oriented (with the mean of all alone, as at low, most were not), and at every quality
 * traversal matches brute force. */
static void crossed_bundles(brt_context *ctx, brt_build_quality quality)
{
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
    const brt_scene_desc desc = {c, NULL, NSEG, quality};
    assert_int_equal(brt_scene_create_desc(ctx, &desc, &sc), BRT_OK);
    brt_bvh_info info;
    assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
    print_message("crossed bundles (%s): %u of %u device nodes oriented\n",
                  quality_names[quality], info.oriented_nodes, info.device_nodes);
    assert_true(info.device_nodes > 1);
    if (quality != BRT_BUILD_QUALITY_LOW)
        assert_int_equal(info.oriented_nodes, info.device_nodes);
    bvh_rng = test_seed(31) | 1;
    brt_ray rays[NRAY];
    int cls[NRAY];
    for (int i = 0; i < NRAY; ++i) {
        /* From a random direction, 3 away, through a point of a random hair's axis. */
        const brt_curve *h = &c[(int)bvh_frand(0, NSEG - 0.01f)];
        const float t = bvh_frand(0, 1);
        float d[3] = {bvh_frand(-1, 1), bvh_frand(-1, 1), bvh_frand(-1, 1)};
        const float dl = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        float o[3];
        for (int k = 0; k < 3; ++k) {
            d[k] /= dl;
            o[k] = h->cp[0][k] + t * (h->cp[3][k] - h->cp[0][k]) - 3.0f * d[k];
        }
        rays[i] = (brt_ray){o[0], o[1], o[2], 0, d[0], d[1], d[2], INFINITY};
        cls[i] = 0;
    }
    int hits[BRT_METHOD_COUNT][BVH_MAX_CLASSES];
    bvh_match_brute_force(ctx, sc, c, NSEG, rays, NRAY, cls, hits);
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        print_message("crossed bundles %s: %d of %d rays hit, all as brute force\n",
                      brt_method_name((brt_method)m), hits[m][0], NRAY);
        assert_true(hits[m][0] >= NRAY * 9 / 10);
    }
    brt_scene_release(sc);
}

static void test_crossed_bundles_get_frames(void **state)
{
    for (int q = BRT_BUILD_QUALITY_LOW; q <= BRT_BUILD_QUALITY_HIGH; ++q)
        crossed_bundles(*state, (brt_build_quality)q);
}

/* The tree is the same however many threads build it ($BRT_BUILD_THREADS): the binary nodes,
 * the reference order and the counts, and so the hits. */
static void build_threads_same_tree(brt_context *ctx, brt_build_quality quality)
{
    bvh_rng = 77;
    enum { N = 20000, NRAY = 4096 };
    brt_curve *c = bvh_random_soup(N, 4.0f, 0.3f, 0.01f);
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    for (int i = 0; i < NRAY; ++i) {
        const float o[3] = {bvh_frand(-6, 6), bvh_frand(-6, 6), -9};
        const float a[3] = {bvh_frand(-4, 4), bvh_frand(-4, 4), bvh_frand(-4, 4)};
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
        const brt_scene_desc desc = {c, NULL, N, quality};
        assert_int_equal(brt_scene_create_desc(ctx, &desc, &sc[k]), BRT_OK);
        assert_int_equal(brt_scene_get_bvh(sc[k], &nodes[k], &order[k], &info[k]), BRT_OK);
        hits[k] = calloc(NRAY, sizeof *hits[k]);
        assert_int_equal(brt_scene_intersect_surface(sc[k], BRT_METHOD_PHANTOM, BRT_CAPS_OPEN,
                                                     BRT_QUERY_CLOSEST, rays, hits[k], NRAY, NULL),
                         BRT_OK);
        print_message("build (%s) threads %s: %u references, %u nodes, %u device nodes, SAH "
                      "cost %.3f, %.1f ms\n",
                      quality_names[quality], threads[k], info[k].references, info[k].nodes,
                      info[k].device_nodes, info[k].sah_cost, info[k].build_ms);
    }
    unsetenv("BRT_BUILD_THREADS");
    /* Enough references for several jobs (a job here holds at most JOB_REFS of them, 4096:
     * host/bvh_build.c), and for the root to be binned on the threads (PAR_BIN_REFS, 32768);
     * the low level's Morton tree has a reference a segment. */
    if (quality == BRT_BUILD_QUALITY_LOW)
        assert_int_equal(info[0].references, N);
    else
        assert_true(info[0].references > 32768);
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
        assert_true(info[k].sah_cost == info[0].sah_cost);
        assert_memory_equal(nodes[k], nodes[0], info[0].nodes * sizeof *nodes[0]);
        assert_memory_equal(order[k], order[0], info[0].references * sizeof *order[0]);
        assert_memory_equal(hits[k], hits[0], NRAY * sizeof *hits[0]);
    }
    for (int k = 0; k < 3; ++k) {
        brt_scene_release(sc[k]);
        free(hits[k]);
    }
    free(rays);
    free(c);
}

/* The same tree on any number of threads at every quality; a bad $BRT_BUILD_THREADS is refused,
 * naming it. */
static void test_build_threads_same_tree(void **state)
{
    brt_context *ctx = *state;
    for (int q = BRT_BUILD_QUALITY_LOW; q <= BRT_BUILD_QUALITY_HIGH; ++q)
        build_threads_same_tree(ctx, (brt_build_quality)q);
    brt_curve *c = bvh_random_soup(16, 4.0f, 0.3f, 0.01f);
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
    free(c);
}

/* The build qualities: chosen by the descriptor, else by $BRT_BUILD_QUALITY, else medium; a bad
 * value of either is refused, naming it. On a patch of parallel hairs and on a soup, every
 * level's tree traces as brute force, and medium's costs at most 5% more than high's by the
 * surface-area measure (brt_bvh_info.sah_cost) while low's costs more than either. */
static void test_build_qualities(void **state)
{
    brt_context *ctx = *state;
    bvh_rng = test_seed(4242) | 1;
    enum { NSEG = 3000, NRAY = 600 };
    brt_curve *c = calloc(NSEG, sizeof *c);
    for (int i = 0; i < NSEG; ++i) {
        /* Hairs along (0.6, 0.8, 0) bent a little, rooted in the unit square of z = 0 ... 0.2. */
        const float x = bvh_frand(-1, 1), y = bvh_frand(-1, 1), z = bvh_frand(0, 0.2f);
        const float bend = bvh_frand(-0.02f, 0.02f), r = bvh_frand(0.002f, 0.004f);
        for (int p = 0; p < 4; ++p) {
            const float t = (float)p / 3.0f;
            c[i].cp[p][0] = x + 0.6f * 0.15f * t;
            c[i].cp[p][1] = y + 0.8f * 0.15f * t;
            c[i].cp[p][2] = z + bend * t * (1 - t) * 4;
            c[i].cp[p][3] = r;
        }
    }
    brt_ray *rays = calloc(NRAY, sizeof *rays);
    int *cls = calloc(NRAY, sizeof *cls);
    for (int i = 0; i < NRAY; ++i) {
        /* From above, at a random hair's middle, or a random point of the square. */
        const brt_curve *h = &c[(int)bvh_frand(0, NSEG - 0.01f)];
        cls[i] = i % 2;
        const float tx = cls[i] ? bvh_frand(-1, 1) : 0.5f * (h->cp[1][0] + h->cp[2][0]);
        const float ty = cls[i] ? bvh_frand(-1, 1) : 0.5f * (h->cp[1][1] + h->cp[2][1]);
        const float o[3] = {bvh_frand(-2, 2), bvh_frand(-2, 2), 3};
        rays[i] = (brt_ray){o[0], o[1], o[2], 0, tx - o[0], ty - o[1], 0.1f - o[2], INFINITY};
    }
    double sah[4] = {0, 0, 0, 0};
    for (int q = BRT_BUILD_QUALITY_LOW; q <= BRT_BUILD_QUALITY_HIGH; ++q) {
        brt_scene *sc = NULL;
        const brt_scene_desc desc = {c, NULL, NSEG, (brt_build_quality)q};
        assert_int_equal(brt_scene_create_desc(ctx, &desc, &sc), BRT_OK);
        brt_bvh_info info;
        assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
        assert_int_equal(info.quality, q);
        sah[q] = info.sah_cost;
        int hits[BRT_METHOD_COUNT][BVH_MAX_CLASSES];
        bvh_match_brute_force(ctx, sc, c, NSEG, rays, NRAY, cls, hits);
        print_message("quality %s: %u references, %u device nodes (%u oriented), SAH cost "
                      "%.3f; budan hits %d of %d aimed, %d of %d at random, as brute force\n",
                      quality_names[q], info.references, info.device_nodes, info.oriented_nodes,
                      info.sah_cost, hits[BRT_METHOD_BUDAN][0], NRAY / 2,
                      hits[BRT_METHOD_BUDAN][1], NRAY / 2);
        assert_true(hits[BRT_METHOD_BUDAN][0] > NRAY / 4);
        brt_scene_release(sc);
    }
    assert_true(sah[BRT_BUILD_QUALITY_MEDIUM] <= 1.05 * sah[BRT_BUILD_QUALITY_HIGH]);
    assert_true(sah[BRT_BUILD_QUALITY_LOW] > sah[BRT_BUILD_QUALITY_MEDIUM]);
    assert_true(sah[BRT_BUILD_QUALITY_LOW] > sah[BRT_BUILD_QUALITY_HIGH]);

    /* Which level a scene gets. */
    static const struct {
        const char *env;
        brt_build_quality desc;
        int want;
    } pick[] = {
        {NULL, BRT_BUILD_QUALITY_DEFAULT, BRT_BUILD_QUALITY_MEDIUM},
        {"low", BRT_BUILD_QUALITY_DEFAULT, BRT_BUILD_QUALITY_LOW},
        {"medium", BRT_BUILD_QUALITY_DEFAULT, BRT_BUILD_QUALITY_MEDIUM},
        {"high", BRT_BUILD_QUALITY_DEFAULT, BRT_BUILD_QUALITY_HIGH},
        {"low", BRT_BUILD_QUALITY_HIGH, BRT_BUILD_QUALITY_HIGH},
        {"high", BRT_BUILD_QUALITY_LOW, BRT_BUILD_QUALITY_LOW},
    };
    for (size_t k = 0; k < sizeof pick / sizeof pick[0]; ++k) {
        if (pick[k].env)
            setenv("BRT_BUILD_QUALITY", pick[k].env, 1);
        else
            unsetenv("BRT_BUILD_QUALITY");
        brt_scene *sc = NULL;
        const brt_scene_desc desc = {c, NULL, 64, pick[k].desc};
        assert_int_equal(brt_scene_create_desc(ctx, &desc, &sc), BRT_OK);
        brt_bvh_info info;
        assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
        assert_int_equal(info.quality, pick[k].want);
        brt_scene_release(sc);
        if (pick[k].desc == BRT_BUILD_QUALITY_DEFAULT) { /* brt_scene_create reads it too */
            assert_int_equal(brt_scene_create(ctx, c, NULL, 64, &sc), BRT_OK);
            assert_int_equal(brt_scene_get_bvh(sc, NULL, NULL, &info), BRT_OK);
            assert_int_equal(info.quality, pick[k].want);
            brt_scene_release(sc);
        }
    }
    /* Refused: a bad variable (for a descriptor that defers to it), a level that is none, no
     * descriptor. */
    static const char *const bad[] = {"fast", "LOW", "2", " low"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
        setenv("BRT_BUILD_QUALITY", bad[k], 1);
        brt_scene *sc = (brt_scene *)&sc;
        assert_int_equal(brt_scene_create(ctx, c, NULL, 64, &sc), BRT_ERR_INVALID_ARG);
        assert_null(sc);
        char want[96];
        snprintf(want, sizeof want,
                 "brt_scene_create: BRT_BUILD_QUALITY '%s': expected low, medium or high",
                 bad[k]);
        assert_string_equal(brt_last_error(ctx), want);
        const brt_scene_desc desc = {c, NULL, 64, BRT_BUILD_QUALITY_HIGH};
        assert_int_equal(brt_scene_create_desc(ctx, &desc, &sc), BRT_OK); /* not read */
        brt_scene_release(sc);
    }
    unsetenv("BRT_BUILD_QUALITY");
    brt_scene *sc = (brt_scene *)&sc;
    const brt_scene_desc none = {c, NULL, 64, (brt_build_quality)7};
    assert_int_equal(brt_scene_create_desc(ctx, &none, &sc), BRT_ERR_INVALID_ARG);
    assert_null(sc);
    assert_string_equal(brt_last_error(ctx), "brt_scene_create_desc: quality 7 is not a "
                                             "brt_build_quality (0 default, 1 low, 2 medium, 3 "
                                             "high)");
    assert_int_equal(brt_scene_create_desc(ctx, NULL, &sc), BRT_ERR_INVALID_ARG);
    assert_string_equal(brt_last_error(ctx), "brt_scene_create_desc: desc is NULL");
    const brt_scene_desc empty = {c, NULL, 0, BRT_BUILD_QUALITY_LOW};
    assert_int_equal(brt_scene_create_desc(ctx, &empty, &sc), BRT_ERR_INVALID_ARG);
    assert_string_equal(brt_last_error(ctx),
                        "brt_scene_create_desc: count is 0 (a scene needs a segment)");
    free(rays);
    free(cls);
    free(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bvh_invariants),
        cmocka_unit_test(test_deep_tree_within_stack),
        cmocka_unit_test(test_oriented_nodes_match_brute_force),
        cmocka_unit_test(test_crossed_bundles_get_frames),
        cmocka_unit_test(test_build_threads_same_tree),
        cmocka_unit_test(test_build_qualities),
    };
    return cmocka_run_group_tests_name("bvh_build", tests, test_context_setup,
                                       test_context_teardown);
}
