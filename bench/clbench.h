/* clbench.h - what clbench's commands share (bench/clbench.c, bench/clbench_scenes.c). */
#ifndef BRT_CLBENCH_H
#define BRT_CLBENCH_H

#include <stdio.h>

#include "bezierrt.h"
#include "pairs_io.h"

#define METHOD_REFERENCE (-1)

typedef struct options {
    const char *method, *in, *out, *json, *chart, *csv;
    unsigned long repeat, budan_k, min_batch;
    int have_k, sweep;
} options;

void brt_bench_usage(FILE *f);
double brt_bench_now_ns(void);
int brt_bench_cmp_double(const void *a, const void *b);
int brt_bench_parse_uint(const char *opt, const char *s, unsigned long lo, unsigned long hi,
                         unsigned long *out);

/* Runs `method` (or METHOD_REFERENCE) over n pairs, hits out, and times it on a batch of at
 * least opt->min_batch pairs: the median of opt->repeat runs after a warm-up. */
int brt_bench_run_pairs(brt_context *ctx, int method, const brt_ray *rays,
                        const brt_curve *curves, size_t n, const options *opt, brt_pair_hit *hits,
                        double *ns_per_test);

/* The same for any method of the library, under the method's semantics: hits are brt_pair_hit
 * or brt_surface_hit (with `caps`). */
int brt_bench_time_pairs(brt_context *ctx, brt_method method, unsigned caps, const brt_ray *rays,
                         const brt_curve *curves, size_t n, const options *opt, void *hits,
                         double *ns_per_test);

/* Reads a pairs file for clbench pairs: 0, or 1 with the reader's message (or the size limit)
 * printed and *p empty. */
int brt_bench_read_pairs(const char *path, brt_pairs *p);

/* The pairs of category c: a run of n pairs from *first (the file keeps a category together;
 * n is 0 for a category without pairs). */
size_t brt_bench_category_range(const brt_pairs *p, int c, size_t *first);

/* A file written under a temporary name and renamed when complete. */
FILE *brt_bench_open_atomic(const char *path, char *tmp, size_t cap);
int brt_bench_close_atomic(FILE *f, const char *tmp, const char *path);
void brt_bench_json_string(FILE *f, const char *s);

int brt_bench_cmd_scenes(int argc, char **argv);
/* clbench pairs --semantics surface (bench/clbench_surface.c). */
int brt_bench_cmd_pairs_surface(int argc, char **argv);
/* Parses --caps: "open", "flat" or "sphere". */
int brt_bench_parse_caps(const char *s, unsigned *out);
const char *brt_bench_caps_name(unsigned caps);
int brt_bench_cmd_render(int argc, char **argv);

#endif
