/* bezierrt_types.h - plain data shared verbatim by the C11 host and the OpenCL C 1.2 kernels.
 * 32-bit scalars only, every struct a whole number of 16-byte rows, so the two compilers cannot
 * lay them out differently. Change a struct, change its asserts (host) and tests/test_kernels.c
 * (the device layout probe). */
#ifndef BEZIERRT_TYPES_H
#define BEZIERRT_TYPES_H

#ifdef __OPENCL_VERSION__
typedef uint brt_u32;
/* OpenCL C 1.2 is C99: no _Static_assert. The device side is checked at run time by
 * brt_layout_probe (kernels/probe.cl) against the host's numbers in tests/test_kernels.c. */
#define BRT_STATIC_ASSERT(cond, msg)
#else
#include <stddef.h>
#include <stdint.h>
typedef uint32_t brt_u32;
#define BRT_STATIC_ASSERT(cond, msg) _Static_assert(cond, msg)
#endif
#define BRT_ALIGN16 __attribute__((aligned(16))) /* GCC, Clang and OpenCL C */

/* What a method computes (docs/surface.md). The distance semantics (brt_pair_hit, brt_hit):
 * the minimum of the distance from the centreline to the ray's line, a hit when it is within
 * the radius (docs/algorithm.md). The surface semantics (brt_surface_hit): the first crossing of
 * the ray with the swept surface of the thick curve, with its true normal; its calls end in
 * _surface and take the end caps (BRT_CAPS_*). A method serves one semantics; the other's calls
 * refuse it with BRT_ERR_INVALID_ARG. */
typedef enum brt_semantics {
    BRT_SEMANTICS_DISTANCE = 0,
    BRT_SEMANTICS_SURFACE = 1
} brt_semantics;

/* The method table: every list of the intersection methods is made from it. BRT_METHOD_LIST(X)
 * calls X(name, NAME, id, SEM, CULL) once a method:
 *   name  its name (brt_method_name) and the stem of its OpenCL names: the entry kernels
 *         brt_pairs_<name>, brt_trace_<name>, brt_render_<name> (kernels/entry.cl) and the
 *         intersectors they call, brt_<name>_intersect and brt_<name>_intersect_frame (and,
 *         for a LANES method, brt_<name>_intersect_survivor);
 *   NAME  its enum constant BRT_METHOD_<NAME>;
 *   id    its value, pinned (append only: 0, 1, 2, ... in order);
 *   SEM   DISTANCE or SURFACE: the semantics it computes (BRT_SEMANTICS_<SEM>), which fixes its
 *         intersectors' signature and hit type, and so its kernels' arguments.
 *   CULL  LANES or SCALAR: whether its candidates first go through the exact cull of
 *         kernels/lanes.cl, BRT_LANES of them at once (a leaf's segments; the pairs kernel then
 *         takes BRT_LANES pairs a work-item), before its own scalar code (BRT_CULL_<CULL>).
 * From it: the enum below, the host's names, semantics and kernels (host/context.c), the entry
 * kernels (kernels/entry.cl) and the traversal's dispatch (brt_intersect_method, kernels/bvh.cl).
 * Adding a method: docs/methods.md. */
#define BRT_METHOD_LIST(X)                                                                         \
    X(budan, BUDAN, 0, DISTANCE, LANES)      /* Budan-Fourier / Vincent isolation, Ridders */  \
    X(linear, LINEAR, 1, DISTANCE, SCALAR)   /* adaptive linearization as pbrt does it */      \
    X(uniform, UNIFORM, 2, DISTANCE, SCALAR) /* fixed-N linearization, as Embree's flat */     \
    X(phantom, PHANTOM, 3, SURFACE, LANES)   /* Reshetov-Luebke 2018 cone iteration */

/* Whether a method's candidates go through the lanes' cull (the table's CULL column). */
#define BRT_CULL_LANES 1
#define BRT_CULL_SCALAR 0

#define BRT_METHOD_ENUM_(name, NAME, id, SEM, CULL) BRT_METHOD_##NAME = id,
#define BRT_METHOD_ONE_(name, NAME, id, SEM, CULL) +1
typedef enum brt_method { BRT_METHOD_LIST(BRT_METHOD_ENUM_) } brt_method;
enum { BRT_METHOD_COUNT_ = 0 BRT_METHOD_LIST(BRT_METHOD_ONE_) };
/* The number of methods, a literal so that the preprocessor can test it; checked against the
 * table below. */
#define BRT_METHOD_COUNT 4
#undef BRT_METHOD_ENUM_
#undef BRT_METHOD_ONE_

/* One cubic Bezier segment: control points P0..P3 as {x, y, z, radius}, the order of Embree's
 * RTC_FORMAT_FLOAT4 curve vertices. The radius (half-width) is interpolated with the same
 * Bernstein weights as the points. */
typedef struct BRT_ALIGN16 brt_curve {
    float cp[4][4];
} brt_curve;

/* A ray o + s*d for s in [tmin, tmax]. d need not be unit length; s is in units of |d|. */
typedef struct BRT_ALIGN16 brt_ray {
    float org_x, org_y, org_z, tmin;
    float dir_x, dir_y, dir_z, tmax;
} brt_ray;

/* Result of one (ray, segment) query under the distance semantics (docs/algorithm.md, "The
 * distance semantics"): t is the curve parameter of the accepted minimum of the distance, s its
 * foot point's ray parameter, dist the distance from the centreline point C(t) to the ray's
 * line. On a miss, hit == 0 and t, s, dist are NaN. */
typedef struct BRT_ALIGN16 brt_pair_hit {
    float t, s, dist;
    brt_u32 hit;
} brt_pair_hit;

/* Flat BVH2 node, two rows. Inner: count == 0, children at first and first + 1.
 * Leaf: segments [first, first + count) of the scene's (BVH-ordered) segment array. */
typedef struct BRT_ALIGN16 brt_bvh_node {
    float min_x, min_y, min_z;
    brt_u32 first;
    float max_x, max_y, max_z;
    brt_u32 count;
} brt_bvh_node;

/* The device's BVH: BRT_BVH_WIDTH (8) children a node, tested together (one float8 per slab),
 * made from the brt_bvh_node tree by collapsing its subtrees (host/bvh_build.c). Rows: the
 * children's box bounds by axis, then per child `first` and `count`: count 0 or BRT_BVH_FRAMED
 * an inner child (first: its node), count in (0, BRT_BVH_FRAMED) a leaf (references
 * [first, first + count)); a slot with first == BRT_NO_HIT and count == 0 is empty. Node 0
 * is the root; its children are the root's.
 * The boxes are in the node's own frame, x' = M x + m: the identity in the upper tree, and
 * where the children's hairs share a direction, a frame whose third axis is that direction, in
 * which their boxes are far tighter (an oriented box each, one transform of the ray for all
 * eight). Such a node's frame rows are M's three columns, with .w of the first the pad base b,
 * then (m, scale), scale > 0: the boxes are tested grown by scale * (|o|_1 + b), o the ray's
 * origin, which covers the rounding of the ray's transform. Other nodes' frame rows are the
 * identity with zero pad and scale. An inner child whose node is oriented has count
 * BRT_BVH_FRAMED instead of 0, so that the traversal knows it from the stack, before the node's
 * loads; a leaf child's count is below it. */
#define BRT_BVH_WIDTH 8
#define BRT_BVH_FRAMED 0x80000000u /* an inner child's count: its node's frame is oriented */
typedef struct BRT_ALIGN16 brt_bvh8_node {
    float lo_x[BRT_BVH_WIDTH], hi_x[BRT_BVH_WIDTH];
    float lo_y[BRT_BVH_WIDTH], hi_y[BRT_BVH_WIDTH];
    float lo_z[BRT_BVH_WIDTH], hi_z[BRT_BVH_WIDTH];
    brt_u32 first[BRT_BVH_WIDTH];
    brt_u32 count[BRT_BVH_WIDTH];
    float frame[4][4];
} brt_bvh8_node;

/* A scene query's result: the closest (or, for shadow queries, any) hit along the ray. s is the
 * ray parameter, t the curve parameter on `segment` (the caller's index), dist the distance
 * from C(t) to the ray's line. segment == BRT_NO_HIT on a miss (s, t, dist then NaN). */
typedef struct BRT_ALIGN16 brt_hit {
    float s, t, dist;
    brt_u32 segment;
} brt_hit;

#define BRT_NO_HIT 0xFFFFFFFFu

/* Result of a query under the surface semantics (docs/surface.md): the ray against the thick
 * curve's swept surface. s is the ray parameter where the ray crosses it, t the curve parameter
 * of the circle met (0 or 1 on an end cap), n the unit surface normal there, pointing out of
 * the tube. segment: the caller's index (scene queries) or 0 (pair queries) on a hit,
 * BRT_NO_HIT on a miss (s, t, n then NaN, flags 0). */
typedef struct BRT_ALIGN16 brt_surface_hit {
    float s, t;
    brt_u32 segment;
    brt_u32 flags; /* BRT_SURFACE_* */
    float nx, ny, nz;
    float pad;
} brt_surface_hit;

#define BRT_SURFACE_HIT 1u    /* a crossing in [tmin, tmax] */
#define BRT_SURFACE_INSIDE 2u /* the crossing leaves the tube (n . d > 0): the ray began inside */
#define BRT_SURFACE_CAP 4u    /* the crossing is on an end cap */

/* End caps of the surface semantics, at a strand's own ends (the BRT_END_* bits); interior
 * joints never get one. Values pinned. */
#define BRT_CAPS_OPEN 0u   /* none: the tube is open (Embree's and OptiX's round curves) */
#define BRT_CAPS_FLAT 1u   /* the disk of radius r in the normal plane at the end */
#define BRT_CAPS_SPHERE 2u /* the outer half of the sphere of radius r about the end */
#define BRT_CAPS_COUNT 3u

/* A pinhole camera as the kernels use it: the ray of pixel (x, y) leaves `org` along
 * dir00 + (x + 1/2) du + (y + 1/2) dv (not normalized), for s in [0, tmax]; y grows downwards.
 * brt_camera_look_at() fills it. */
typedef struct BRT_ALIGN16 brt_camera {
    float org_x, org_y, org_z, tmax;
    float dir00_x, dir00_y, dir00_z, pad0;
    float du_x, du_y, du_z, pad1;
    float dv_x, dv_y, dv_z, pad2;
} brt_camera;

/* Argument order of the per-pair kernels (brt_pairs_<method> in kernels/entry.cl). */
enum brt_pairs_arg {
    BRT_PAIRS_ARG_RAYS = 0,   /* __global const brt_ray *   */
    BRT_PAIRS_ARG_CURVES = 1, /* __global const brt_curve * */
    BRT_PAIRS_ARG_HITS = 2,   /* __global brt_pair_hit *    */
    BRT_PAIRS_ARG_COUNT = 3,  /* uint: number of pairs      */
    BRT_PAIRS_ARG_CAPS = 4    /* uint: BRT_CAPS_* (surface-semantics kernels only; their hits
                                 are brt_surface_hit) */
};

/* Bits of the `ends` argument of the intersectors: which curve ends may count as end-point
 * minima. A lone segment sets both; inside a strand only the strand's own ends do, so that a
 * joint shared by two segments never yields a double hit. */
#define BRT_END_T0 1u
#define BRT_END_T1 2u

/* Argument order of the scene kernels (brt_trace_<method>, brt_render_<method>). */
enum brt_scene_arg {
    BRT_SCENE_ARG_CURVES = 0, /* __global const brt_curve *: one per reference, BVH order */
    BRT_SCENE_ARG_ENDS = 1,   /* __global const uint *: BRT_END_* bits per reference */
    BRT_SCENE_ARG_IDS = 2,    /* __global const uint *: the caller's segment index per reference */
    BRT_SCENE_ARG_NODES = 3,  /* __global const brt_bvh8_node * */
    BRT_SCENE_ARG_INPUT = 4,  /* rays (__global const brt_ray *) or the camera (brt_camera) */
    BRT_SCENE_ARG_HITS = 5,   /* __global brt_hit * */
    BRT_SCENE_ARG_COUNT = 6,  /* uint: rays, or the image width */
    BRT_SCENE_ARG_EXTRA = 7,  /* uint: any-hit flag (trace), or the image height (render) */
    BRT_SCENE_ARG_CAPS = 8,   /* uint: BRT_CAPS_* (the surface semantics' kernels, whose hits
                                 are brt_surface_hit; the distance render kernels take it and
                                 ignore it; the distance trace kernels have none) */
    BRT_SCENE_ARG_WORK = 9    /* __global uint[2] (render kernels): the counters by which the
                                 work-groups share out the tiles; zero before the first launch,
                                 and each launch that runs to its end leaves them zero */
};

/* The render kernels take the image in square tiles of BRT_RENDER_TILE pixels a side, tile
 * after tile in row-major order, each tile traced by one work-group (its items on neighbouring
 * rays, a few each), which takes the tiles one by one from a shared counter
 * (BRT_SCENE_ARG_WORK); the scene kernels run in work-groups of BRT_GROUP_SIZE items where the
 * device allows. */
#define BRT_RENDER_TILE 16
#define BRT_GROUP_SIZE 64

/* Depth of the traversal stack: the host builder keeps every path's need below it. */
#define BRT_BVH_STACK 64

/* Number of words brt_layout_probe writes. */
#define BRT_LAYOUT_PROBE_WORDS 29

#define BRT_METHOD_ID_CHECK_(name, NAME, id, SEM, CULL)                                            \
    BRT_STATIC_ASSERT(BRT_METHOD_##NAME < BRT_METHOD_COUNT, "method ids are 0 .. count - 1");
BRT_METHOD_LIST(BRT_METHOD_ID_CHECK_)
BRT_STATIC_ASSERT((int)BRT_METHOD_COUNT_ == BRT_METHOD_COUNT, "BRT_METHOD_COUNT is the table's size");
#undef BRT_METHOD_ID_CHECK_
BRT_STATIC_ASSERT(sizeof(brt_curve) == 64, "brt_curve is 4 rows");
BRT_STATIC_ASSERT(sizeof(brt_ray) == 32, "brt_ray is 2 rows");
BRT_STATIC_ASSERT(offsetof(brt_ray, tmin) == 12, "tmin is the .w of row 0");
BRT_STATIC_ASSERT(offsetof(brt_ray, tmax) == 28, "tmax is the .w of row 1");
BRT_STATIC_ASSERT(sizeof(brt_pair_hit) == 16, "brt_pair_hit is 1 row");
BRT_STATIC_ASSERT(offsetof(brt_pair_hit, hit) == 12, "hit is the .w of the row");
BRT_STATIC_ASSERT(sizeof(brt_bvh_node) == 32, "brt_bvh_node is 2 rows");
BRT_STATIC_ASSERT(offsetof(brt_bvh_node, first) == 12, "first is the .w of row 0");
BRT_STATIC_ASSERT(offsetof(brt_bvh_node, count) == 28, "count is the .w of row 1");
BRT_STATIC_ASSERT(sizeof(brt_bvh8_node) == 320, "brt_bvh8_node is 8 rows of 8, then 4 of 4");
BRT_STATIC_ASSERT(offsetof(brt_bvh8_node, hi_z) == 160, "the bounds are rows 0..5");
BRT_STATIC_ASSERT(offsetof(brt_bvh8_node, first) == 192, "first is row 6");
BRT_STATIC_ASSERT(offsetof(brt_bvh8_node, count) == 224, "count is row 7");
BRT_STATIC_ASSERT(offsetof(brt_bvh8_node, frame) == 256, "the frame follows, 4 float4 rows");
BRT_STATIC_ASSERT(sizeof(brt_hit) == 16, "brt_hit is 1 row");
BRT_STATIC_ASSERT(offsetof(brt_hit, segment) == 12, "segment is the .w of the row");
BRT_STATIC_ASSERT(sizeof(brt_camera) == 64, "brt_camera is 4 rows");
BRT_STATIC_ASSERT(sizeof(brt_surface_hit) == 32, "brt_surface_hit is 2 rows");
BRT_STATIC_ASSERT(offsetof(brt_surface_hit, flags) == 12, "flags is the .w of row 0");
BRT_STATIC_ASSERT(offsetof(brt_surface_hit, nx) == 16, "the normal starts row 1");

#endif /* BEZIERRT_TYPES_H */
