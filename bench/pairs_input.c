/* pairs_input.c - what clbench's pairs commands share: the input read, its categories, the
 * device's name (clbench.h). */
#include <stdio.h>

#include "clbench.h"

int brt_bench_read_pairs(const char *path, brt_pairs *p)
{
    char err[512];
    if (brt_pairs_read(path, p, err, sizeof err) != 0) {
        fprintf(stderr, "clbench: %s\n", err);
        return 1;
    }
    if (p->count > (1u << 26)) {
        fprintf(stderr, "clbench: %s: %zu pairs, at most %u supported\n", path, p->count, 1u << 26);
        brt_pairs_free(p);
        return 1;
    }
    return 0;
}

size_t brt_bench_category_range(const brt_pairs *p, int c, size_t *first)
{
    size_t f = 0, n = 0;
    while (f < p->count && p->category[f] != c)
        ++f;
    while (f + n < p->count && p->category[f + n] == c)
        ++n;
    *first = f;
    return n;
}

void brt_bench_device_name(brt_context *ctx, char *out, size_t cap)
{
    brt_context_info info;
    brt_context_get_info(ctx, &info);
    snprintf(out, cap, "%s (%s, %s)", info.device, info.platform, info.driver);
}
