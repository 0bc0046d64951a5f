/* cmd_sweep.c - `clbench pairs --sweep` (or `clbench sweep`): every method of the distance
 * semantics over its parameter range, one context built per setting, scored against the exact
 * reference: a table, --csv, and --chart (an SVG of time per test against the errors). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "chart.h"
#include "clbench.h"
#include "ref_exact.h"
#include "runners.h"
#include "score.h"

/* One point of the sweep: a method built with one parameter setting. */
typedef struct sweep_setting {
    brt_method method;
    const char *define; /* the build option that sets the parameter */
    const char *label;  /* for the table and the chart */
} sweep_setting;

static const sweep_setting sweep_settings[] = {
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=0", "K=0"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=1", "K=1"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=2", "K=2"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=3", "K=3"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=4", "K=4"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=5", "K=5"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=6", "K=6"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=7", "K=7"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=8", "K=8"},
    {BRT_METHOD_LINEAR, "-DBRT_LINEAR_EPS=0.025f", "eps x1/4"},
    {BRT_METHOD_LINEAR, "-DBRT_LINEAR_EPS=0.1f", "eps x1"},
    {BRT_METHOD_LINEAR, "-DBRT_LINEAR_EPS=0.4f", "eps x4"},
    {BRT_METHOD_UNIFORM, "-DBRT_UNIFORM_N=2", "N=2"},
    {BRT_METHOD_UNIFORM, "-DBRT_UNIFORM_N=4", "N=4"},
    {BRT_METHOD_UNIFORM, "-DBRT_UNIFORM_N=8", "N=8"},
    {BRT_METHOD_UNIFORM, "-DBRT_UNIFORM_N=16", "N=16"},
};
#define SWEEP_COUNT ((int)(sizeof sweep_settings / sizeof sweep_settings[0]))

int brt_bench_sweep(const brt_pairs_options *opt)
{
    brt_pairs p;
    char err[512];
    if (brt_pairs_read(opt->in, &p, err, sizeof err) != 0) {
        fprintf(stderr, "clbench: %s\n", err);
        return 1;
    }
    brt_ref_result *ref = malloc(p.count * sizeof *ref);
    brt_pair_hit *hits = malloc(p.count * sizeof *hits);
    brt_score score[SWEEP_COUNT];
    double ns[SWEEP_COUNT];
    char device[400] = "";
    const brt_bench_batch batch = {opt->repeat, opt->min_batch};
    int rc = (!ref || !hits) ? 1 : 0;
    for (size_t i = 0; i < p.count && !rc; ++i)
        brt_ref_intersect(&p.rays[i], &p.curves[i], BRT_END_T0 | BRT_END_T1, &ref[i]);
    for (int k = 0; k < SWEEP_COUNT && !rc; ++k) {
        const sweep_setting *w = &sweep_settings[k];
        brt_context_desc desc = {NULL, NULL, NULL, w->define};
        brt_context *ctx = NULL;
        brt_status st = brt_context_create(&desc, &ctx);
        if (st != BRT_OK) {
            fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(NULL));
            rc = 1;
            break;
        }
        if (!device[0])
            brt_bench_device_name(ctx, device, sizeof device);
        fprintf(stderr, "clbench: sweep %d/%d: %s %s\n", k + 1, SWEEP_COUNT,
                brt_method_name(w->method), w->label);
        if (brt_bench_time_pairs(ctx, w->method, 0, p.rays, p.curves, p.count, &batch, hits,
                                 &ns[k]))
            rc = 1;
        memset(&score[k], 0, sizeof score[k]);
        for (size_t i = 0; i < p.count && !rc; ++i)
            brt_score_add(&score[k], &p.rays[i], &p.curves[i], &ref[i], &hits[i], i);
        brt_context_release(ctx);
    }
    if (!rc) {
        printf("sweep over %s (%zu pairs) on %s\n", opt->in, p.count, device);
        printf("%-8s %-9s %8s %11s %11s %10s %5s %5s %5s %5s\n", "method", "setting", "ns/test",
               "dist mean", "dist max", "|t-t*|max", "f.hit", "f.mis", "far", "band");
        for (int k = 0; k < SWEEP_COUNT; ++k) {
            const brt_score *c = &score[k];
            printf("%-8s %-9s %8.1f %11.3g %11.3g %10.3g %5zu %5zu %5zu %5zu\n",
                   brt_method_name(sweep_settings[k].method), sweep_settings[k].label, ns[k],
                   brt_score_dist_err_mean(c), c->dist_err_max, c->t_err_max, c->false_hits,
                   c->false_misses, c->far, c->band);
        }
    }
    if (!rc && opt->csv) {
        char tmp[4200];
        FILE *f = brt_bench_open_atomic(opt->csv, tmp, sizeof tmp);
        if (!f)
            rc = 1;
        if (f) {
            fprintf(f, "method,setting,build_option,ns_per_test,dist_err_mean,dist_err_max,"
                       "t_err_max,s_err_max,hits,ref_hits,false_hits,false_misses,far,band\n");
            for (int k = 0; k < SWEEP_COUNT; ++k) {
                const brt_score *c = &score[k];
                fprintf(f, "%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%.6g,%zu,%zu,%zu,%zu,%zu,%zu\n",
                        brt_method_name(sweep_settings[k].method), sweep_settings[k].label,
                        sweep_settings[k].define, ns[k], brt_score_dist_err_mean(c),
                        c->dist_err_max, c->t_err_max, c->s_err_max, c->hits, c->ref_hits,
                        c->false_hits, c->false_misses, c->far, c->band);
            }
            if (brt_bench_close_atomic(f, tmp, opt->csv))
                rc = 1;
        }
    }
    if (!rc) {
        brt_chart_point mean[SWEEP_COUNT], max[SWEEP_COUNT];
        for (int k = 0; k < SWEEP_COUNT; ++k) {
            mean[k] = (brt_chart_point){ns[k], brt_score_dist_err_mean(&score[k]),
                                        (int)sweep_settings[k].method, sweep_settings[k].label};
            max[k] = mean[k];
            max[k].y = score[k].dist_err_max;
        }
        const char *series[BRT_METHOD_COUNT];
        for (int m = 0; m < BRT_METHOD_COUNT; ++m)
            series[m] = brt_method_name((brt_method)m);
        char title[600];
        snprintf(title, sizeof title,
                 "Speed against accuracy on %zu ray/segment pairs\n%s; %s; budan K = 0..8, "
                 "linear eps x1/4..x4, uniform N = 2..16",
                 p.count, opt->in, device);
        const brt_chart_panel panels[2] = {{"Mean distance error", "kernel time per test (ns)",
                                            "mean |dist - dist*| / radius", mean, SWEEP_COUNT},
                                           {"Maximum distance error", "kernel time per test (ns)",
                                            "max |dist - dist*| / radius", max, SWEEP_COUNT}};
        if (brt_chart_write_svg(opt->chart, title, series, BRT_METHOD_COUNT, panels, 2, err,
                                sizeof err) != 0) {
            fprintf(stderr, "clbench: %s\n", err);
            rc = 1;
        }
    }
    free(ref);
    free(hits);
    brt_pairs_free(&p);
    return rc;
}
