/* example.c - the README's example: one ray against one segment. Built against the installed
 * library by `make test-install`. */
#include <stdio.h>

#include <bezierrt.h>

int main(void)
{
    brt_context *ctx = NULL;
    if (brt_context_create(NULL, &ctx) != BRT_OK) {
        fprintf(stderr, "bezierrt: %s\n", brt_last_error(NULL));
        return 1;
    }
    /* A ray along +z towards a segment lying along x, radius 0.1 at every control point. */
    brt_ray ray = {0.0f, 0.02f, -5.0f, 0.0f, /* origin, tmin */
                   0.0f, 0.0f, 1.0f, 1e30f}; /* direction, tmax */
    brt_curve seg = {{{-1, 0, 0, 0.1f}, {-0.3f, 0, 0, 0.1f}, {0.3f, 0, 0, 0.1f}, {1, 0, 0, 0.1f}}};
    brt_pair_hit hit;
    brt_status st = brt_intersect_pairs(ctx, BRT_METHOD_BUDAN, &ray, &seg, &hit, 1, NULL);
    if (st != BRT_OK) {
        fprintf(stderr, "bezierrt: %s: %s\n", brt_status_string(st), brt_last_error(ctx));
        brt_context_release(ctx);
        return 1;
    }
    printf("hit %u  t %.6f  s %.6f  dist %.6f\n", hit.hit, hit.t, hit.s, hit.dist);
    brt_context_release(ctx);
    return hit.hit == 1 ? 0 : 1;
}
