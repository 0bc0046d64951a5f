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

/* Result of one (ray, segment) query under the distance semantics (ALGORITHM.md section 1):
 * t is the curve parameter of the accepted minimum of the distance, s its foot point's ray
 * parameter, dist the distance from the centreline point C(t) to the ray's line. On a miss,
 * hit == 0 and t, s, dist are NaN. */
typedef struct BRT_ALIGN16 brt_pair_hit {
    float t, s, dist;
    brt_u32 hit;
} brt_pair_hit;

/* Argument order of the per-pair kernels (brt_pairs_<method> in kernels/entry.cl). */
enum brt_pairs_arg {
    BRT_PAIRS_ARG_RAYS = 0,   /* __global const brt_ray *   */
    BRT_PAIRS_ARG_CURVES = 1, /* __global const brt_curve * */
    BRT_PAIRS_ARG_HITS = 2,   /* __global brt_pair_hit *    */
    BRT_PAIRS_ARG_COUNT = 3   /* uint: number of pairs      */
};

/* Bits of the `ends` argument of the intersectors: which curve ends may count as end-point
 * minima. A lone segment sets both; inside a strand only the strand's own ends do, so that a
 * joint shared by two segments never yields a double hit. */
#define BRT_END_T0 1u
#define BRT_END_T1 2u

/* Number of words brt_layout_probe writes. */
#define BRT_LAYOUT_PROBE_WORDS 12

BRT_STATIC_ASSERT(sizeof(brt_curve) == 64, "brt_curve is 4 rows");
BRT_STATIC_ASSERT(sizeof(brt_ray) == 32, "brt_ray is 2 rows");
BRT_STATIC_ASSERT(offsetof(brt_ray, tmin) == 12, "tmin is the .w of row 0");
BRT_STATIC_ASSERT(offsetof(brt_ray, tmax) == 28, "tmax is the .w of row 1");
BRT_STATIC_ASSERT(sizeof(brt_pair_hit) == 16, "brt_pair_hit is 1 row");
BRT_STATIC_ASSERT(offsetof(brt_pair_hit, hit) == 12, "hit is the .w of the row");

#endif /* BEZIERRT_TYPES_H */
