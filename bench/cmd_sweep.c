/* cmd_sweep.c - `clbench pairs --sweep` (or `clbench sweep`): every method of the distance
 * semantics over its parameter range, one context built per setting, scored against the exact
 * reference: a table, --csv, and --chart (an SVG of time per test against the errors). Below
 * the table, linear against budan's default where the paper compares them (oppoint.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "chart.h"
#include "clbench.h"
#include "oppoint.h"
#include "ref_exact.h"
#include "runners.h"
#include "score.h"

/* One point of the sweep: a method built with one parameter setting. */
typedef struct sweep_setting {
    brt_method method;
    const char *define; /* the build options that set the parameter */
    const char *label;  /* for the table and the chart */
} sweep_setting;

static const sweep_setting budan_settings[] = {
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=0", "K=0"}, {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=1", "K=1"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=2", "K=2"}, {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=3", "K=3"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=4", "K=4"}, {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=5", "K=5"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=6", "K=6"}, {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=7", "K=7"},
    {BRT_METHOD_BUDAN, "-DBRT_BUDAN_K=8", "K=8"},
};
static const sweep_setting uniform_settings[] = {
    {BRT_METHOD_UNIFORM, "-DBRT_UNIFORM_N=2", "N=2"},
    {BRT_METHOD_UNIFORM, "-DBRT_UNIFORM_N=4", "N=4"},
    {BRT_METHOD_UNIFORM, "-DBRT_UNIFORM_N=8", "N=8"},
    {BRT_METHOD_UNIFORM, "-DBRT_UNIFORM_N=16", "N=16"},
};
#define N_BUDAN ((int)(sizeof budan_settings / sizeof budan_settings[0]))
#define N_UNIFORM ((int)(sizeof uniform_settings / sizeof uniform_settings[0]))
#define SWEEP_COUNT (N_BUDAN + BRT_LINEAR_SETTINGS + N_UNIFORM)
/* The settings in the sweep's order: budan, then linear (from SWEEP_LINEAR on), then uniform. */
#define SWEEP_LINEAR N_BUDAN
/* Budan's default build (K = 8), the one that linear's two rows are compared with. */
#define SWEEP_BUDAN_DEFAULT (N_BUDAN - 1)

static void sweep_list(sweep_setting *s)
{
    int k = 0;
    for (int i = 0; i < N_BUDAN; ++i)
        s[k++] = budan_settings[i];
    for (int i = 0; i < BRT_LINEAR_SETTINGS; ++i)
        s[k++] = (sweep_setting){BRT_METHOD_LINEAR, brt_linear_settings[i].options,
                                 brt_linear_settings[i].label};
    for (int i = 0; i < N_UNIFORM; ++i)
        s[k++] = uniform_settings[i];
}

/* One setting's time and scores. The error axes come from the categories that float32 can
 * resolve (every one but thin), thin's are reported apart, the wrong decisions over all pairs
 * (the float32 band takes the undecidable ones out). */
typedef struct sweep_result {
    double ns;
    brt_score all, resolved, thin;
} sweep_result;

/* The run's pairs, their exact answers, and where the thin category is (-1: none). */
typedef struct sweep_input {
    const char *path;
    brt_pairs p;
    brt_ref_result *ref;
    int thin;
} sweep_input;

/* The mean error of the resolved categories, NaN where no pair was scored. */
static double resolved_mean(const sweep_result *r)
{
    return r->resolved.scored ? brt_score_dist_err_mean(&r->resolved) : NAN;
}

static double resolved_max(const sweep_result *r)
{
    return r->resolved.scored ? r->resolved.dist_err_max : NAN;
}

/* Setting w in a context of its own over every pair: its time and scores into *out. */
static int run_setting(const sweep_input *in, const sweep_setting *w, const brt_bench_batch *batch,
                       brt_pair_hit *hits, char *device, size_t device_cap, sweep_result *out)
{
    brt_context_desc desc = {NULL, NULL, NULL, w->define};
    brt_context *ctx = NULL;
    brt_status st = brt_context_create(&desc, &ctx);
    if (st != BRT_OK) {
        fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(NULL));
        return 1;
    }
    if (!device[0])
        brt_bench_device_name(ctx, device, device_cap);
    const brt_pairs *p = &in->p;
    int rc = brt_bench_time_pairs(ctx, w->method, 0, p->rays, p->curves, p->count, batch, hits,
                                  &out->ns) != 0;
    memset(&out->all, 0, sizeof out->all);
    out->resolved = out->thin = out->all;
    for (size_t i = 0; i < p->count && !rc; ++i) {
        const int thin = p->category[i] == in->thin;
        brt_score_add(&out->all, &p->rays[i], &p->curves[i], &in->ref[i], &hits[i], i);
        brt_score_add(thin ? &out->thin : &out->resolved, &p->rays[i], &p->curves[i], &in->ref[i],
                      &hits[i], i);
    }
    brt_context_release(ctx);
    return rc;
}

/* The two rows: the settings of linear chosen (-1: not reached), as indices of the sweep. */
typedef struct sweep_rows {
    int paper, matched;
} sweep_rows;

static sweep_rows pick_rows(const sweep_result *res)
{
    double ns[BRT_LINEAR_SETTINGS], mean[BRT_LINEAR_SETTINGS], max[BRT_LINEAR_SETTINGS];
    for (int i = 0; i < BRT_LINEAR_SETTINGS; ++i) {
        ns[i] = res[SWEEP_LINEAR + i].ns;
        mean[i] = resolved_mean(&res[SWEEP_LINEAR + i]);
        max[i] = resolved_max(&res[SWEEP_LINEAR + i]);
    }
    const sweep_result *b = &res[SWEEP_BUDAN_DEFAULT];
    const int paper = brt_oppoint_cheapest(ns, mean, max, BRT_LINEAR_SETTINGS,
                                           BRT_OPPOINT_FACTOR * resolved_mean(b), INFINITY);
    const int matched =
        brt_oppoint_cheapest(ns, mean, max, BRT_LINEAR_SETTINGS, resolved_mean(b), resolved_max(b));
    return (sweep_rows){paper < 0 ? -1 : SWEEP_LINEAR + paper,
                        matched < 0 ? -1 : SWEEP_LINEAR + matched};
}

/* A number of the table, or "-" where it is NaN, into out[16]. */
static const char *cell(double v, char *out)
{
    if (isnan(v))
        return "-";
    snprintf(out, 16, "%.3g", v);
    return out;
}

static void print_settings(const sweep_input *in, const sweep_setting *s, const sweep_result *res,
                           const char *device)
{
    printf("sweep over %s (%zu pairs) on %s\n", in->path, in->p.count, device);
    printf("dist mean, dist max, |t-t*|max: in radii, over the categories float32 resolves (all "
           "but %s, apart); f.hit f.mis far band: over all pairs\n",
           BRT_OPPOINT_THIN);
    printf("%-8s %-10s %8s %10s %10s %10s %10s %10s %5s %5s %5s %5s\n", "method", "setting",
           "ns/test", "dist mean", "dist max", "|t-t*|max", "thin mean", "thin max", "f.hit",
           "f.mis", "far", "band");
    for (int k = 0; k < SWEEP_COUNT; ++k) {
        const sweep_result *r = &res[k];
        const int thin = r->thin.scored > 0;
        char c[5][16];
        printf("%-8s %-10s %8.1f %10s %10s %10s %10s %10s %5zu %5zu %5zu %5zu\n",
               brt_method_name(s[k].method), s[k].label, r->ns, cell(resolved_mean(r), c[0]),
               cell(resolved_max(r), c[1]),
               cell(r->resolved.scored ? r->resolved.t_err_max : NAN, c[2]),
               cell(thin ? brt_score_dist_err_mean(&r->thin) : NAN, c[3]),
               cell(thin ? r->thin.dist_err_max : NAN, c[4]), r->all.false_hits,
               r->all.false_misses, r->all.far, r->all.band);
    }
}

/* One of the two rows: the chosen setting k (or "not reached") against budan's default. */
static void print_row(const char *name, int k, const sweep_setting *s, const sweep_result *res)
{
    const double budan_ns = res[SWEEP_BUDAN_DEFAULT].ns;
    char c[2][16];
    if (k < 0) {
        double mean[BRT_LINEAR_SETTINGS];
        for (int i = 0; i < BRT_LINEAR_SETTINGS; ++i)
            mean[i] = resolved_mean(&res[SWEEP_LINEAR + i]);
        const int b = SWEEP_LINEAR + brt_oppoint_least(mean, BRT_LINEAR_SETTINGS);
        const sweep_result *u = &res[SWEEP_BUDAN_DEFAULT];
        printf("%-31s %-11s", name, "not reached");
        if (b >= SWEEP_LINEAR)
            printf(" (the least error: %s, mean %.3gx and max %.3gx budan's)", s[b].label,
                   resolved_mean(&res[b]) / resolved_mean(u),
                   resolved_max(&res[b]) / resolved_max(u));
        printf("\n");
        return;
    }
    printf("%-31s %-11s %8.1f %10s %10s %14.1f %12.2fx\n", name, s[k].label, res[k].ns,
           cell(resolved_mean(&res[k]), c[0]), cell(resolved_max(&res[k]), c[1]), budan_ns,
           res[k].ns / budan_ns);
}

static void print_rows(const sweep_setting *s, const sweep_result *res, sweep_rows rows)
{
    const sweep_result *b = &res[SWEEP_BUDAN_DEFAULT];
    char c[2][16];
    printf("\nlinear against budan %s (the default build): mean %s, max %s radii\n",
           s[SWEEP_BUDAN_DEFAULT].label, cell(resolved_mean(b), c[0]), cell(resolved_max(b), c[1]));
    printf("%-31s %-11s %8s %10s %10s %14s %13s\n", "row", "linear", "ns/test", "dist mean",
           "dist max", "budan ns/test", "linear/budan");
    print_row("at the paper's operating point", rows.paper, s, res);
    print_row("at matched accuracy", rows.matched, s, res);
    printf("the paper's operating point: the cheapest linear setting whose mean error is within "
           "%gx of budan's; matched accuracy: the cheapest whose mean and max error are at most "
           "budan's; linear/budan: linear's ns/test over budan's\n",
           BRT_OPPOINT_FACTOR);
}

/* One line of the CSV: setting k's, or where `row` is given, the row that chose k. */
static void csv_line(FILE *f, const sweep_setting *s, const sweep_result *res, int k,
                     const char *row)
{
    const double budan_ns = res[SWEEP_BUDAN_DEFAULT].ns;
    if (k < 0) {
        fprintf(f, "linear,not reached,,,,,,,,,,,,,,,,,%s\n", row);
        return;
    }
    const sweep_result *r = &res[k];
    const brt_score *c = &r->resolved, *a = &r->all, *t = &r->thin;
    fprintf(f, "%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%.6g,%zu,%zu,%zu,%zu,%zu,%zu,",
            brt_method_name(s[k].method), s[k].label, s[k].define, r->ns, resolved_mean(r),
            resolved_max(r), c->t_err_max, c->s_err_max, a->hits, a->ref_hits, a->false_hits,
            a->false_misses, a->far, a->band);
    fprintf(f, "%.6g,%.6g,%.6g,%.6g,%s\n", t->scored ? brt_score_dist_err_mean(t) : NAN,
            t->scored ? t->dist_err_max : NAN, budan_ns, r->ns / budan_ns, row);
}

static int write_csv(const char *path, const sweep_setting *s, const sweep_result *res,
                     sweep_rows rows)
{
    char tmp[4200];
    FILE *f = brt_bench_open_atomic(path, tmp, sizeof tmp);
    if (!f)
        return 1;
    fprintf(f, "method,setting,build_option,ns_per_test,dist_err_mean,dist_err_max,t_err_max,"
               "s_err_max,hits,ref_hits,false_hits,false_misses,far,band,thin_dist_err_mean,"
               "thin_dist_err_max,budan_ns_per_test,ratio_to_budan,row\n");
    for (int k = 0; k < SWEEP_COUNT; ++k)
        csv_line(f, s, res, k, "");
    csv_line(f, s, res, rows.paper, "paper_operating_point");
    csv_line(f, s, res, rows.matched, "matched_accuracy");
    return brt_bench_close_atomic(f, tmp, path) ? 1 : 0;
}

static int write_chart(const char *path, const sweep_input *in, const sweep_setting *s,
                       const sweep_result *res, const char *device)
{
    /* A setting without a scored hit is drawn at the panel's floor (y = 0), as the chart says. */
    brt_chart_point mean[SWEEP_COUNT], max[SWEEP_COUNT];
    const int n = SWEEP_COUNT;
    for (int k = 0; k < n; ++k) {
        const int scored = res[k].resolved.scored > 0;
        mean[k] = (brt_chart_point){res[k].ns, scored ? resolved_mean(&res[k]) : 0,
                                    (int)s[k].method, s[k].label};
        max[k] = mean[k];
        max[k].y = scored ? resolved_max(&res[k]) : 0;
    }
    const char *series[BRT_METHOD_COUNT];
    for (int m = 0; m < BRT_METHOD_COUNT; ++m)
        series[m] = brt_method_name((brt_method)m);
    char title[600], err[512];
    snprintf(title, sizeof title,
             "Speed against accuracy on %zu ray/segment pairs\n%s; %s; budan K = 0..8, linear "
             "eps x4..x1/256, uniform N = 2..16",
             in->p.count, in->path, device);
    /* The error axes leave the thin category out (sweep_result). */
    const brt_chart_panel panels[2] = {
        {"Mean distance error, all categories but " BRT_OPPOINT_THIN, "kernel time per test (ns)",
         "mean |dist - dist*| / radius", mean, n},
        {"Maximum distance error, all categories but " BRT_OPPOINT_THIN,
         "kernel time per test (ns)", "max |dist - dist*| / radius", max, n}};
    if (brt_chart_write_svg(path, title, series, BRT_METHOD_COUNT, panels, 2, err, sizeof err)) {
        fprintf(stderr, "clbench: %s\n", err);
        return 1;
    }
    return 0;
}

/* The pairs of `path`, their exact answers, and the thin category: 0, or 1 after a message. */
static int read_input(const char *path, sweep_input *in)
{
    char err[512];
    memset(in, 0, sizeof *in);
    in->path = path;
    in->thin = -1;
    if (brt_pairs_read(path, &in->p, err, sizeof err) != 0) {
        fprintf(stderr, "clbench: %s\n", err);
        return 1;
    }
    in->ref = malloc((in->p.count ? in->p.count : 1) * sizeof *in->ref);
    if (!in->ref) {
        fprintf(stderr, "clbench: out of memory\n");
        return 1;
    }
    for (size_t i = 0; i < in->p.count; ++i)
        brt_ref_intersect(&in->p.rays[i], &in->p.curves[i], BRT_END_T0 | BRT_END_T1, &in->ref[i]);
    for (int c = 0; c < in->p.ncat; ++c)
        if (strcmp(in->p.names[c], BRT_OPPOINT_THIN) == 0)
            in->thin = c;
    return 0;
}

int brt_bench_sweep(const brt_pairs_options *opt)
{
    sweep_input in;
    sweep_setting s[SWEEP_COUNT];
    sweep_result res[SWEEP_COUNT];
    char device[400] = "";
    const brt_bench_batch batch = {opt->repeat, opt->min_batch};
    sweep_list(s);
    int rc = read_input(opt->in, &in);
    brt_pair_hit *hits = rc ? NULL : malloc((in.p.count ? in.p.count : 1) * sizeof *hits);
    rc = rc || !hits;
    for (int k = 0; k < SWEEP_COUNT && !rc; ++k) {
        fprintf(stderr, "clbench: sweep %d/%d: %s %s\n", k + 1, SWEEP_COUNT,
                brt_method_name(s[k].method), s[k].label);
        rc = run_setting(&in, &s[k], &batch, hits, device, sizeof device, &res[k]);
    }
    const sweep_rows rows = rc ? (sweep_rows){-1, -1} : pick_rows(res);
    if (!rc) {
        print_settings(&in, s, res, device);
        print_rows(s, res, rows);
    }
    if (!rc && opt->csv)
        rc = write_csv(opt->csv, s, res, rows);
    if (!rc)
        rc = write_chart(opt->chart, &in, s, res, device);
    free(in.ref);
    free(hits);
    brt_pairs_free(&in.p);
    return rc;
}
