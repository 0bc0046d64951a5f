/* bezierrt.h - ray tracing of cubic Bezier curves (hair, fur, grass) with OpenCL kernels.
 *
 * The library owns an OpenCL context (PoCL on the CPU by default), builds its kernels once per
 * context from sources embedded at build time, caches the built program on disk, and runs
 * per-ray kernels. No OpenCL type appears in this header.
 *
 * Parameters: a curve segment is a cubic Bezier C(t), t in [0,1] (the curve parameter); a ray
 * is o + s*d, s in [tmin, tmax] (the ray parameter, in units of |d|).
 *
 * Threads: a context is not thread-safe. Use one per thread, or lock outside.
 * Errors: every fallible call returns a brt_status; on failure its outputs are left NULL or
 * untouched, and brt_last_error() says what failed (the OpenCL call and its error code, the
 * whole kernel build log, or the argument at fault). */
#ifndef BEZIERRT_H
#define BEZIERRT_H

#include "bezierrt_types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define BRT_VERSION_MAJOR 0
#define BRT_VERSION_MINOR 5
#define BRT_VERSION_PATCH 0
#define BRT_STR_(x) #x
#define BRT_STR(x) BRT_STR_(x)
#define BRT_VERSION_STRING                                                                         \
    BRT_STR(BRT_VERSION_MAJOR) "." BRT_STR(BRT_VERSION_MINOR) "." BRT_STR(BRT_VERSION_PATCH)
#define BRT_VERSION_NUMBER (BRT_VERSION_MAJOR * 10000 + BRT_VERSION_MINOR * 100 + BRT_VERSION_PATCH)

#if defined(__GNUC__)
#define BRT_API __attribute__((visibility("default")))
#else
#define BRT_API
#endif

/* Status codes. The values are pinned: append only. */
typedef enum brt_status {
    BRT_OK = 0,
    BRT_ERR_INVALID_ARG = 1,   /* NULL pointer, zero count, unknown method, malformed value */
    BRT_ERR_OUT_OF_MEMORY = 2, /* host or device allocation failed */
    BRT_ERR_NO_DEVICE = 3,     /* no OpenCL platform or no device matched the request */
    BRT_ERR_BUILD = 4,         /* the kernel build failed; brt_last_error() holds the log */
    BRT_ERR_OPENCL = 5         /* an OpenCL call failed; brt_last_error() names it */
} brt_status;
#define BRT_STATUS_COUNT 6

/* The methods (brt_method, BRT_METHOD_*, BRT_METHOD_COUNT) and what each computes (brt_semantics)
 * are defined in bezierrt_types.h, from its one method table (BRT_METHOD_LIST). */

typedef struct brt_context brt_context;
typedef struct brt_scene brt_scene;

/* Scene queries. */
typedef enum brt_query {
    BRT_QUERY_CLOSEST = 0, /* the hit of smallest s */
    BRT_QUERY_ANY = 1      /* any hit in [tmin, tmax] (shadow rays): traversal stops at the first */
} brt_query;

/* The flat BVH a scene holds, and what building it cost. */
typedef struct brt_bvh_info {
    uint32_t nodes, leaves, depth, max_leaf_size;
    /* Entries of the BVH's segment order: a long or diagonal segment is referenced from up to
     * 4 leaves (one box per stretch of its parameter range), so this is at least the segment
     * count. Each entry is the whole segment on the device. */
    uint32_t references;
    /* The device's tree (brt_bvh8_node, up to BRT_BVH_WIDTH children a node, from this one):
     * its nodes, and the most traversal stack entries a ray can hold in it (<= BRT_BVH_STACK;
     * a deep tree's lower nodes get fewer children to keep it so). */
    uint32_t device_nodes, stack_need;
    /* Device nodes whose children's boxes are in an oriented frame (the rest: world axes). */
    uint32_t oriented_nodes;
    uint64_t bytes;  /* nodes + references (segment, ends and id each) on the device */
    double build_ms; /* host build and flattening */
    /* Where build_ms went (wall time): the references and their boxes; the binary tree; its
     * collapse into the device tree; the device nodes' frames and boxes. The rest is the leaves'
     * merge and the copies between. */
    double refs_ms, tree_ms, collapse_ms, frames_ms;
    double upload_ms; /* the device buffers: the references' copies in BVH order and their writes */
    /* The device tree's surface-area cost, a measure of its quality that needs no rays: the sum
     * over every node's children of their box's area (in the node's frame) times 1 for an inner
     * child or its count for a leaf, over the root's box's area. Lower is better. */
    double sah_cost;
    int quality; /* the brt_build_quality the tree was built at (never DEFAULT) */
} brt_bvh_info;

/* How hard brt_scene_create_desc works on the tree: each level trades build time for frame
 * time (docs/bvh.md, "Build qualities", says what each does and docs/performance.md what each
 * costs). A level's tree is the same, bit for bit, on any number of threads. */
typedef enum brt_build_quality {
    BRT_BUILD_QUALITY_DEFAULT = 0, /* $BRT_BUILD_QUALITY (low, medium or high) if set, else MEDIUM */
    BRT_BUILD_QUALITY_LOW = 1,     /* the fastest build, for scenes traced briefly */
    BRT_BUILD_QUALITY_MEDIUM = 2,  /* the default */
    BRT_BUILD_QUALITY_HIGH = 3     /* the slowest build, for the least frame time */
} brt_build_quality;

/* What brt_scene_create_desc builds. A zero-initialised descriptor with curves and count set
 * is brt_scene_create's scene. */
typedef struct brt_scene_desc {
    const brt_curve *curves;   /* count segments */
    const uint8_t *ends;       /* as brt_scene_create's; NULL: every segment a lone one */
    uint32_t count;
    brt_build_quality quality; /* BRT_BUILD_QUALITY_*; 0 is DEFAULT */
} brt_scene_desc;

/* How to create a context. A NULL descriptor, or a zero-initialised one, means the defaults. */
typedef struct brt_context_desc {
    /* Platform: a decimal index, or a case-insensitive substring of CL_PLATFORM_NAME, else of
     * CL_PLATFORM_VENDOR, else of CL_PLATFORM_ICD_SUFFIX_KHR (the first platform that matches,
     * names before vendors before suffixes): "pocl" finds "Portable Computing Language".
     * NULL: $BRT_PLATFORM if set, else the PoCL platform if present, else the first one. */
    const char *platform;
    /* Device of that platform: a decimal index, or a substring of CL_DEVICE_NAME.
     * NULL: $BRT_DEVICE if set, else the platform's first device. */
    const char *device;
    /* Directory of the on-disk program cache. NULL: $BRT_CACHE_DIR if set, else
     * $XDG_CACHE_HOME/bezierrt, else $HOME/.cache/bezierrt. "" turns the disk cache off. */
    const char *cache_dir;
    /* Extra OpenCL build options appended after the library's own: the methods' parameters
     * -DBRT_BUDAN_K=n (default 8), -DBRT_LINEAR_EPS=f (flatness as a fraction of the largest
     * radius, default 0.1f), -DBRT_LINEAR_MAX_DEPTH=n (linear's cap on its halvings, default 10,
     * pbrt's), -DBRT_UNIFORM_N=n (pieces, default 4); -DBRT_PREFETCH=0 or 1,
     * traversal's prefetch at a push (default 1 on PoCL's CPU devices, for which the library
     * adds -DBRT_POCL_CPU=1 before these; 1 needs a clang-based OpenCL compiler);
     * -DBRT_LANES_HALVINGS=n (the lanes' cull's pieces, 2^n, default 2),
     * -DBRT_LANES_TRAVERSAL=1 (leaves through the lanes' cull too, default 0). The library also
     * adds -DBRT_LANES=W, from $BRT_LANES or the device (see brt_context_info.lanes), which these must not define.
     * $BRT_BUILD_OPTIONS is appended after these. NULL: none. */
    const char *build_options;
} brt_context_desc;

/* What a context runs on, and how its program was obtained. */
typedef struct brt_context_info {
    char platform[128];      /* CL_PLATFORM_NAME */
    char device[128];        /* CL_DEVICE_NAME */
    char driver[64];         /* CL_DRIVER_VERSION */
    char device_version[64]; /* CL_DEVICE_VERSION */
    char build_options[512]; /* the final build options, as hashed into the cache key */
    unsigned compute_units;  /* CL_DEVICE_MAX_COMPUTE_UNITS */
    int from_cache;          /* 1: the program binary came from the disk cache */
    double build_ms;         /* wall time of program creation and build (or cache load) */
    unsigned lanes;          /* segments the exact cull takes at once (BRT_LANES) */
} brt_context_info;

/* brt_context_create() :
 * Picks a platform and device, builds the kernels (or loads them from the disk cache, falling
 * back to a build from source when the entry is missing, unreadable or rejected).
 * `desc` may be NULL. Blocks until the program is built.
 * @return BRT_OK and *out set; or an error with *out == NULL, and brt_last_error(NULL) says why
 *         (BRT_ERR_NO_DEVICE names the package to install when no OpenCL platform exists). */
BRT_API brt_status brt_context_create(const brt_context_desc *desc, brt_context **out);

/* brt_context_release() : frees the context and its device buffers. NULL is a no-op. */
BRT_API void brt_context_release(brt_context *ctx);

/* brt_context_get_info() : fills *info. @return BRT_ERR_INVALID_ARG on a NULL argument. */
BRT_API brt_status brt_context_get_info(const brt_context *ctx, brt_context_info *info);

/* The input range: what every call that takes segments or rays accepts (brt_intersect_pairs,
 * brt_intersect_pairs_surface, brt_scene_create, brt_scene_intersect,
 * brt_scene_intersect_surface, and the renders' scene). Input outside it is refused, never
 * clamped: BRT_ERR_INVALID_ARG before any work, and brt_last_error() names the call, the item
 * (pair i, segment i or ray i), its part (ray, segment or control point p), the field, its value
 * and the bound, in one shape everywhere:
 *     "brt_intersect_pairs: pair 12, ray: tmin is NaN"
 *     "brt_scene_create: segment 3, control point 2: radius is negative (-0.1)"
 *     "brt_intersect_pairs: pair 7, segment: extent is 3e+18, outside the range: 0, or
 *      2^-56 to 2^60 (1.39e-17 to 1.15e+18)"
 * A ray: org_* and dir_* finite, |org_*| <= 2^BRT_RANGE_COORD_LOG2; the direction's length |d|
 *   within 2^-BRT_RANGE_DIR_LOG2 .. 2^BRT_RANGE_DIR_LOG2 (a zero direction is refused: s would
 *   have no unit); tmin finite (it may be negative); tmax not NaN and >= tmin (+INFINITY: no
 *   limit; tmin == tmax is the one point).
 * A segment: every coordinate finite with |x|, |y|, |z| <= 2^BRT_RANGE_COORD_LOG2; every radius
 *   finite, 0 or within 2^BRT_RANGE_RADIUS_MIN_LOG2 .. 2^BRT_RANGE_SIZE_MAX_LOG2; its extent, the
 *   largest side of the box of its four control points, 0 (a point) or within
 *   2^BRT_RANGE_SIZE_MIN_LOG2 .. 2^BRT_RANGE_SIZE_MAX_LOG2. The range is the same for every
 *   method (budan scales F before its Ridders step squares it, phantom its ray space before the
 *   cone's discriminant, of degree 6; linear's and uniform's squared chords set the bounds).
 * Inside it every method meets its stated accuracy, at any scale (docs/algorithm.md, "The
 * metrics"; the bounds of tests/test_budan.c and tests/test_stability.c, which
 * tests/test_range.c checks on both sides of the range). Coordinates count relative to the ray
 * origin, so far from the world origin costs nothing. Float32's resolution still applies inside
 * the range: a radius below about 2^-22 of its distance from the ray origin is decided within
 * the float32 band, and one below about 2^-20 of its segment's extent has the floor of a float32
 * t (the `thin` stress category); neither ratio is refused. docs/algorithm.md, "The input
 * range", derives the bounds from the kernels' arithmetic. The kernels called from another
 * OpenCL program get no such checks: there a zero or non-finite direction never hits. */
#define BRT_RANGE_COORD_LOG2 64         /* |coordinate| <= 2^64, ray origins included */
#define BRT_RANGE_DIR_LOG2 32           /* 2^-32 <= |d| <= 2^32 */
#define BRT_RANGE_RADIUS_MIN_LOG2 (-60) /* a radius is 0 or >= 2^-60 */
#define BRT_RANGE_SIZE_MIN_LOG2 (-56)   /* a segment's extent is 0 or >= 2^-56 */
#define BRT_RANGE_SIZE_MAX_LOG2 60      /* extents and radii <= 2^60 */

/* brt_intersect_pairs() :
 * Intersects `count` independent pairs: ray rays[i] against segment curves[i], with `method`
 * (a distance-semantics method: budan, linear or uniform), under the distance semantics (see
 * brt_pair_hit), both curve ends counting as possible minima. Writes hits[i]. Blocks until `hits`
 * is filled. Device buffers are kept in the context and reused by the next call of the same or
 * smaller size. kernel_ns: if not NULL, receives the kernel's execution time from OpenCL profiling
 * events (upload and read-back excluded).
 * @return BRT_OK; BRT_ERR_INVALID_ARG for a NULL pointer, count == 0, an unknown method, or a
 *         pair outside the input range (above: the first, by index, is named, and no hit is
 *         written); BRT_ERR_OUT_OF_MEMORY or BRT_ERR_OPENCL from the device. */
BRT_API brt_status brt_intersect_pairs(brt_context *ctx,
                                       brt_method method,
                                       const brt_ray *rays,
                                       const brt_curve *curves,
                                       brt_pair_hit *hits,
                                       uint32_t count,
                                       double *kernel_ns);

/* brt_intersect_pairs_surface() :
 * As brt_intersect_pairs(), under the surface semantics: the first crossing in [tmin, tmax] of
 * ray rays[i] with the swept surface of segment curves[i] (docs/surface.md), both ends capped
 * as `caps` says (BRT_CAPS_OPEN, BRT_CAPS_FLAT or BRT_CAPS_SPHERE), written to hits[i]
 * (segment 0 on a hit). `method` must be a surface-semantics method (BRT_METHOD_PHANTOM).
 * Build options: -DBRT_PHANTOM_ITERS=n (cone steps a pass, default 32), -DBRT_PHANTOM_EPS=f
 * (the stop rule on the step in t, default 5e-5f).
 * @return as brt_intersect_pairs(); BRT_ERR_INVALID_ARG also for a distance-semantics method or
 *         unknown caps. */
BRT_API brt_status brt_intersect_pairs_surface(brt_context *ctx,
                                               brt_method method,
                                               unsigned caps,
                                               const brt_ray *rays,
                                               const brt_curve *curves,
                                               brt_surface_hit *hits,
                                               uint32_t count,
                                               double *kernel_ns);

/* brt_scene_create() :
 * Builds a flat BVH over `count` segments on the host (binned SAH over segment references: a
 * segment's box is the control points' hull grown by its largest radius, or, for a long or
 * diagonal segment, 2 or 4 boxes, one per stretch of its parameter range) and uploads the
 * segments, the nodes and the per-segment `ends` once. ends[i] holds BRT_END_T0 / BRT_END_T1
 * for the curve ends of segment i that may count as end-point minima: the strand's own ends. Every
 * other end is a joint, and the joint rule (docs/algorithm.md, "Joints") makes a minimum lying on
 * a joint count exactly once: where the distance's derivative there is zero within rounding, the
 * later segment (its t = 0) takes it, the earlier one never does. That needs the two tangents at
 * the joint, P3 - P2 and the next segment's P1 - P0, to be the same float32 vector.
 * ends == NULL: every segment is a lone segment (both bits). Segments are reported by their
 * index in `curves`. The tree is built at the quality $BRT_BUILD_QUALITY names (low, medium or
 * high; unset: medium; brt_scene_create_desc chooses it per scene), on $BRT_BUILD_THREADS
 * threads (1 to 256; unset: the processors online, at most 64), the calling one among them; it
 * is the same, bit for bit, on any number of threads.
 * @return BRT_OK and *out; BRT_ERR_INVALID_ARG for NULL, count == 0, a segment outside every
 *         method's input range (above; the message names the segment, the field and the bound),
 *         ends with other bits, a bad $BRT_BUILD_THREADS or $BRT_BUILD_QUALITY (the message
 *         names it), or a tree deeper than BRT_BVH_STACK; BRT_ERR_OUT_OF_MEMORY /
 *         BRT_ERR_OPENCL from the device. */
BRT_API brt_status brt_scene_create(brt_context *ctx,
                                    const brt_curve *curves,
                                    const uint8_t *ends,
                                    uint32_t count,
                                    brt_scene **out);

/* brt_scene_create_desc() :
 * As brt_scene_create(desc->curves, desc->ends, desc->count), the tree built at desc->quality
 * (BRT_BUILD_QUALITY_DEFAULT: $BRT_BUILD_QUALITY, low, medium or high, if set; else medium).
 * @return as brt_scene_create(); BRT_ERR_INVALID_ARG also for a NULL desc, an unknown quality or
 *         a bad $BRT_BUILD_QUALITY (the message names it). */
BRT_API brt_status brt_scene_create_desc(brt_context *ctx,
                                         const brt_scene_desc *desc,
                                         brt_scene **out);

/* brt_scene_release() : frees the scene's device buffers; before its context. NULL is a no-op. */
BRT_API void brt_scene_release(brt_scene *scene);

/* brt_scene_get_bvh() : the scene's BVH as built (host copies, valid while the scene lives):
 * nodes (node 0 is the root) and order (order[k] = the caller's index of the segment of the
 * k-th reference in BVH order, k < info.references, which leaves refer to; every segment
 * appears at least once, in at most 4 leaves, and at most once in a leaf). Any pointer may be
 * NULL. */
BRT_API brt_status brt_scene_get_bvh(const brt_scene *scene,
                                     const brt_bvh_node **nodes,
                                     const uint32_t **order,
                                     brt_bvh_info *info);

/* brt_scene_intersect() :
 * Traces `count` rays through the scene with `method` and writes one brt_hit each. Blocks.
 * kernel_ns as for brt_intersect_pairs (traversal and intersection together).
 * @return BRT_OK; BRT_ERR_INVALID_ARG for NULL, count == 0, an unknown method or query, or a ray
 *         outside the input range (above; the first is named). */
BRT_API brt_status brt_scene_intersect(brt_scene *scene,
                                       brt_method method,
                                       brt_query query,
                                       const brt_ray *rays,
                                       brt_hit *hits,
                                       uint32_t count,
                                       double *kernel_ns);

/* brt_scene_intersect_surface() :
 * As brt_scene_intersect(), under the surface semantics with a surface-semantics method: caps
 * (BRT_CAPS_*) close the strands' own ends (the `ends` bits given to brt_scene_create); interior
 * joints are never capped, so a C1 strand has neither a crack nor a second crossing there.
 * BRT_CAPS_SPHERE is the choice for rendering (closed, round tips); BRT_CAPS_OPEN matches
 * Embree's round curves. */
BRT_API brt_status brt_scene_intersect_surface(brt_scene *scene,
                                               brt_method method,
                                               unsigned caps,
                                               brt_query query,
                                               const brt_ray *rays,
                                               brt_surface_hit *hits,
                                               uint32_t count,
                                               double *kernel_ns);

/* brt_camera_look_at() : a pinhole camera at `eye` looking at `look`, `up` giving the image's
 * up direction, `fov_y_deg` the vertical field of view, for a width x height image.
 * @return BRT_ERR_INVALID_ARG for a NULL pointer, a NaN or infinite component (named, checked
 *         first), a zero size, eye == look, up parallel to the view direction, or fov_y_deg
 *         outside (0, 180). */
BRT_API brt_status brt_camera_look_at(brt_camera *cam,
                                      const float eye[3],
                                      const float look[3],
                                      const float up[3],
                                      float fov_y_deg,
                                      uint32_t width,
                                      uint32_t height);

/* brt_camera_rays() : the rays the render kernels trace, made on the device (row-major, y down),
 * written to rays[width * height].
 * @return BRT_ERR_INVALID_ARG for a NULL pointer, a zero size, more than 2^32 - 1 pixels, or a
 *         camera outside the input range (its origin, vectors and tmax, and the rays of its
 *         corner pixels, checked as rays are: "brt_camera_rays: camera: du_x is NaN");
 *         BRT_ERR_OUT_OF_MEMORY, before OpenCL is asked, for rays the device cannot hold. */
BRT_API brt_status brt_camera_rays(brt_context *ctx,
                                   const brt_camera *cam,
                                   uint32_t width,
                                   uint32_t height,
                                   brt_ray *rays);

/* brt_scene_render() : closest hits of the camera's width x height primary rays, made on the
 * device, written row-major to hits[width * height]. Blocks. kernel_ns: the whole frame's
 * kernel time (ray generation, traversal and intersection).
 * @return BRT_OK; BRT_ERR_INVALID_ARG for NULL, an unknown method, a zero size, a size whose
 *         (width + BRT_RENDER_TILE) * (height + BRT_RENDER_TILE) exceeds 2^32 - 1 (the message
 *         names it), or a camera outside the input range (as for brt_camera_rays);
 *         BRT_ERR_OUT_OF_MEMORY for hits the device cannot hold. */
BRT_API brt_status brt_scene_render(brt_scene *scene,
                                    brt_method method,
                                    const brt_camera *cam,
                                    uint32_t width,
                                    uint32_t height,
                                    brt_hit *hits,
                                    double *kernel_ns);

/* brt_scene_render_surface() : brt_scene_render() under the surface semantics (see
 * brt_scene_intersect_surface). */
BRT_API brt_status brt_scene_render_surface(brt_scene *scene,
                                            brt_method method,
                                            unsigned caps,
                                            const brt_camera *cam,
                                            uint32_t width,
                                            uint32_t height,
                                            brt_surface_hit *hits,
                                            double *kernel_ns);

/* brt_method_name() : the method's name in the method table (BRT_METHOD_LIST: "budan", ...); NULL
 * for an unknown value. */
BRT_API const char *brt_method_name(brt_method method);

/* brt_method_semantics() : BRT_SEMANTICS_DISTANCE or BRT_SEMANTICS_SURFACE; -1 for an unknown
 * method. */
BRT_API int brt_method_semantics(brt_method method);

/* brt_method_from_name() : the inverse of brt_method_name(). @return BRT_ERR_INVALID_ARG for an
 * unknown name (or a NULL argument), *out untouched. */
BRT_API brt_status brt_method_from_name(const char *name, brt_method *out);

/* brt_status_string() : the fixed name of a status code; static, never NULL. */
BRT_API const char *brt_status_string(brt_status status);

/* brt_last_error() : the detail of the last failure on `ctx`, or, with ctx == NULL, of the last
 * failure on this thread that had no context (brt_context_create). "" if none. Valid until the
 * next call on the same context or thread. */
BRT_API const char *brt_last_error(const brt_context *ctx);

/* brt_version_number() : BRT_VERSION_NUMBER of the library actually loaded. */
BRT_API unsigned brt_version_number(void);

/* brt_version_string() : BRT_VERSION_STRING of the library actually loaded. */
BRT_API const char *brt_version_string(void);

#ifdef __cplusplus
}
#endif
#endif /* BEZIERRT_H */
