/* internal.h - the library's private structs and helpers (brt__ names are hidden). */
#ifndef BRT_INTERNAL_H
#define BRT_INTERNAL_H

#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include "bezierrt.h"

/* Longest detail message kept (a whole build log fits in practice; longer is cut, and says so). */
#define BRT__ERR_CAP 65536

/* A BVH as built on the host. */
typedef struct brt__bvh {
    brt_bvh_node *nodes;
    uint32_t *order; /* order[k]: the caller's index of the k-th reference's segment, for k in
                        [0, info.references) (a segment may be referenced more than once) */
    brt_bvh_info info;
    brt_bvh8_node *wide; /* the device's tree (brt__bvh_widen) */
    uint32_t wide_nodes, stack_need, frames; /* frames: wide nodes with an oriented frame */
    /* What brt__bvh_widen needs of the build and then frees: the references before the
     * leaves were merged (pre_seg[k] the segment, pre_piece[k] its stretch: index | pieces <<
     * 4) and each binary node's range of them, [range[2 i], range[2 i + 1]). */
    uint32_t *pre_seg, *range;
    uint8_t *pre_piece;
    struct ref_pts *pre_pts; /* the references' float points in that order (medium and low) */
    int threads; /* that build and widen it ($BRT_BUILD_THREADS or the processors online) */
} brt__bvh;

/* An array of `bytes` for the build (host/alloc.c: huge pages where it is large), for realloc and
 * free like malloc's; NULL when out of memory. */
void *brt__alloc_big(size_t bytes);

/* The binary tree at quality `quality` (BRT_BUILD_QUALITY_LOW..HIGH). */
brt_status brt__bvh_build(const brt_curve *curves, uint32_t n, int quality, brt__bvh *out);
/* The device's 8-wide tree from b->nodes (b->wide, b->wide_nodes, b->stack_need), its boxes
 * in each node's frame (the curves are the ones b was built from). */
brt_status brt__bvh_widen(brt__bvh *b, const brt_curve *curves);
void brt__bvh_free(brt__bvh *b);

struct brt_context {
    cl_platform_id platform;
    cl_device_id device;
    cl_context cl;
    cl_command_queue queue;
    cl_program program;
    cl_kernel pairs[BRT_METHOD_COUNT];  /* brt_pairs_<method> */
    cl_kernel trace[BRT_METHOD_COUNT];  /* brt_trace_<method> */
    cl_kernel render[BRT_METHOD_COUNT]; /* brt_render_<method> */
    cl_kernel camera_rays;
    cl_mem work;     /* the render kernels' tile counters (BRT_SCENE_ARG_WORK), kept zero */
    int work_unsure; /* a render failed, perhaps once launched: zero them before the next */
    cl_mem rays, curves, hits;         /* pair buffers, grown on demand */
    size_t capacity;                   /* pairs the buffers hold */
    void *staging;                     /* read-back, copied out only on success */
    brt_context_info info;
    cl_ulong max_alloc;  /* CL_DEVICE_MAX_MEM_ALLOC_SIZE, or $BRT_DEVICE_MEMORY_LIMIT if smaller */
    cl_ulong global_mem; /* CL_DEVICE_GLOBAL_MEM_SIZE, likewise */
    int limited;         /* $BRT_DEVICE_MEMORY_LIMIT lowered one of them */
    char err[BRT__ERR_CAP];
};

/* Refuses, with a message naming `what` and the limit, a buffer of `bytes` that the device
 * cannot hold, before OpenCL is asked (drivers differ in how they fail). `total` is everything
 * the operation needs at once. */
brt_status brt__check_alloc(brt_context *ctx, const char *what, size_t bytes, size_t total);

/* Records a failure on ctx (or, for NULL, on this thread) and returns `status`. */
brt_status brt__fail(brt_context *ctx, brt_status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
void brt__clear_error(brt_context *ctx);
/* Appends text to the detail message of ctx (or this thread) without changing the status. */
void brt__append_error(brt_context *ctx, const char *text);
const char *brt__cl_error_name(cl_int err);

/* Refuses an unknown method, or one that does not compute semantics `want` (BRT_SEMANTICS_*),
 * with a message naming the function `fn` and the call to use instead. */
brt_status brt__check_method(brt_context *ctx, const char *fn, brt_method method, int want);
/* Pairs a work-item of the method's pairs kernel takes: BRT_LANES (ctx->info.lanes) for the
 * methods of the lanes' cull (the table's CULL column), else 1. */
unsigned brt__pairs_per_item(const brt_context *ctx, brt_method method);
/* Refuses caps that are not a BRT_CAPS_* value. */
brt_status brt__check_caps(brt_context *ctx, const char *fn, unsigned caps);

/* The input contract (host/validate.c; include/bezierrt.h, "The input range"). Each refuses the
 * first item outside it with BRT_ERR_INVALID_ARG and a message naming the call `fn`, the item,
 * the field, its value and the bound. */
/* The largest side of the box of a segment's control points. */
double brt__extent(const brt_curve *c);
/* Pairs: ray i and segment i, in order. */
brt_status brt__validate_pairs(brt_context *ctx, const char *fn, const brt_ray *rays,
                               const brt_curve *curves, uint32_t count);
/* The rays of a scene query. */
brt_status brt__validate_rays(brt_context *ctx, const char *fn, const brt_ray *rays,
                              uint32_t count);
/* A camera (brt_camera_look_at's or filled by hand) for a width x height image: its origin, vectors
 * and tmax, and the rays of its corner pixels, as rays are checked. */
brt_status brt__validate_camera(brt_context *ctx, const char *fn, const brt_camera *cam,
                                uint32_t width, uint32_t height);
/* A scene's segments. */
brt_status brt__validate_segments(brt_context *ctx, const char *fn, const brt_curve *curves,
                                  uint32_t count);

/* Frees the context's pair buffers (brt_intersect_pairs), leaving it with none. */
void brt__release_pair_buffers(brt_context *ctx);

/* Runs kernel k over `global` items and reads `bytes` of buffer `out` into dst, only on success
 * (through `staging`, room for them, or NULL: memory of its own for the call); *kernel_ns, when
 * kernel_ns is not NULL, the kernel's time from its event. In work-groups of `group` items where
 * the kernel allows as many (global then rounded up to a multiple: the kernels skip the items
 * past their end); group 0 or too large: the device's choice. */
brt_status brt__launch(brt_context *ctx, cl_kernel k, size_t global, size_t group, cl_mem out,
                       size_t bytes, void *dst, void *staging, double *kernel_ns);

/* Builds ctx->program for ctx->device, through the disk cache in `cache_dir` ("" for none). */
brt_status brt__program_build(brt_context *ctx, const char *cache_dir, const char *extra_options);

/* Milliseconds from a monotonic clock. */
double brt__now_ms(void);

/* The kernel sources, concatenated in the Makefile's KERNEL_SRC order (build/kernel_source.c). */
extern const unsigned char brt__kernel_source[];
extern const unsigned long brt__kernel_source_len;

struct brt_scene {
    brt_context *ctx;
    brt__bvh bvh;
    uint32_t count;
    cl_mem curves, ends, ids, nodes; /* BVH order */
    cl_mem rays, hits;               /* per-query buffers, grown on demand */
    size_t ray_capacity, hit_capacity;
};

/* Quotes the failing call, its error name and code; ctx may be NULL. */
#define BRT_TRY_CL(ctx, call)                                                                      \
    do {                                                                                           \
        cl_int err_ = (call);                                                                      \
        if (err_ != CL_SUCCESS)                                                                    \
            return brt__fail((ctx), err_ == CL_OUT_OF_HOST_MEMORY ||                               \
                                            err_ == CL_MEM_OBJECT_ALLOCATION_FAILURE ||            \
                                            err_ == CL_OUT_OF_RESOURCES                            \
                                        ? BRT_ERR_OUT_OF_MEMORY                                    \
                                        : BRT_ERR_OPENCL,                                          \
                             "%s: %s (%d)", #call, brt__cl_error_name(err_), (int)err_);           \
    } while (0)

#endif /* BRT_INTERNAL_H */
