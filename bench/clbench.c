/* clbench.c - runs the intersection methods over input files and reports time and accuracy side
 * by side, accuracy always against the exact host reference (support/ref_exact.c).
 *
 *   clbench pairs --method NAME|all --in FILE [--out FILE] [--json FILE] [--repeat N]
 *                 [--budan-k K] [--min-batch N]
 *   clbench pairs --sweep --in FILE --chart FILE.svg [--csv FILE] [--repeat N] [--min-batch N]
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "bezierrt.h"
#include "chart.h"
#include "clbench.h"
#include "pairs_io.h"
#include "ref_exact.h"
#include "score.h"

#define MAX_METHODS 8

void brt_bench_usage(FILE *f)
{
    fprintf(f,
            "usage: clbench pairs --method NAME|all --in FILE [--out FILE] [--json FILE]\n"
            "                     [--repeat N] [--budan-k K] [--min-batch N]\n"
            "       clbench pairs --sweep --in FILE --chart FILE.svg [--csv FILE] [--repeat N]\n"
            "       clbench pairs --semantics surface --in FILE [--method phantom|embree-round|\n"
            "                     reference|all] [--caps open|flat|sphere] [--json FILE]\n"
            "                     [--repeat N] [--min-batch N]\n"
            "  methods: reference (exact, host)");
    for (unsigned m = 0; m < BRT_METHOD_COUNT; ++m)
        if (brt_method_semantics((brt_method)m) == BRT_SEMANTICS_DISTANCE)
            fprintf(f, ", %s", brt_method_name((brt_method)m));
    fprintf(f, "\n"
               "       clbench scenes [--scenes DIR] [--methods LIST] [--json FILE] [--csv FILE]\n"
               "                      [--chart FILE.svg] [--images DIR] [--width W] [--height H]\n"
               "                      [--repeat N] [--semantics distance|surface|all]\n"
               "                      [--caps open|flat|sphere]\n"
               "       clbench render SCENE --method M --out FILE.png|.exr [--width W]\n"
               "                      [--height H] [--error-map FILE.png]\n"
               "                      [--semantics distance|surface] [--caps open|flat|sphere]\n"
               "  --out FILE    one line per pair: hit t s dist (one method only)\n"
               "  --json FILE   {method, pairs, hits, ns_per_test, device, ...}\n"
               "  --repeat N    timed runs (median reported) after one warm-up; default 5\n"
               "  --budan-k K   bisections before the Ridders step (build option BRT_BUDAN_K)\n"
               "  --min-batch N timing batch: the input repeated to at least N pairs (2^20)\n"
               "  with neither --out nor --json: a summary per category against the reference\n"
               "  --sweep       every method over its parameter range (budan K = 0..8, linear\n"
               "                eps x1/4 x1 x4, uniform N = 2 4 8 16): a table, --csv, and\n"
               "                --chart (SVG: ns per test against mean and max distance error)\n"
               "environment: BRT_PLATFORM, BRT_DEVICE pick the OpenCL device\n");
}

int brt_bench_parse_uint(const char *opt, const char *s, unsigned long lo, unsigned long hi,
                      unsigned long *out)
{
    char *end = NULL;
    errno = 0;
    unsigned long v = strtoul(s, &end, 10);
    if (!*s || *end || errno || v < lo || v > hi || *s == '-') {
        fprintf(stderr, "clbench: %s '%s': expected an integer in [%lu, %lu]\n", opt, s, lo, hi);
        return -1;
    }
    *out = v;
    return 0;
}


double brt_bench_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

int brt_bench_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Runs `method` over the pairs (hits out) and times it on a batch of at least opt->min_batch
 * pairs (the input repeated), median of opt->repeat runs after a warm-up. */
int brt_bench_run_pairs(brt_context *ctx, int method, const brt_ray *rays,
                        const brt_curve *curves, size_t n, const options *opt, brt_pair_hit *hits,
                        double *ns_per_test)
{
    if (method == METHOD_REFERENCE) {
        double t0 = brt_bench_now_ns();
        for (size_t i = 0; i < n; ++i) {
            brt_ref_result r;
            brt_ref_intersect(&rays[i], &curves[i], BRT_END_T0 | BRT_END_T1, &r);
            hits[i].hit = (brt_u32)r.hit;
            hits[i].t = r.hit ? (float)r.min.t : NAN;
            hits[i].s = r.hit ? (float)r.min.s : NAN;
            hits[i].dist = r.hit ? (float)r.min.dist : NAN;
        }
        *ns_per_test = (brt_bench_now_ns() - t0) / (double)n;
        return 0;
    }
    return brt_bench_time_pairs(ctx, (brt_method)method, 0, rays, curves, n, opt, hits,
                                ns_per_test);
}

/* One call of the pair kernel of `method`, under its semantics. */
static brt_status pairs_call(brt_context *ctx, brt_method method, unsigned caps,
                             const brt_ray *rays, const brt_curve *curves, void *hits, size_t n,
                             double *ns)
{
    if (brt_method_semantics(method) == BRT_SEMANTICS_SURFACE)
        return brt_intersect_pairs_surface(ctx, method, caps, rays, curves, hits, (uint32_t)n,
                                           ns);
    return brt_intersect_pairs(ctx, method, rays, curves, hits, (uint32_t)n, ns);
}

int brt_bench_time_pairs(brt_context *ctx, brt_method method, unsigned caps, const brt_ray *rays,
                         const brt_curve *curves, size_t n, const options *opt, void *hits,
                         double *ns_per_test)
{
    const size_t hit_bytes = brt_method_semantics(method) == BRT_SEMANTICS_SURFACE
                                 ? sizeof(brt_surface_hit)
                                 : sizeof(brt_pair_hit);
    brt_status st = pairs_call(ctx, method, caps, rays, curves, hits, n, NULL);
    if (st != BRT_OK) {
        fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(ctx));
        return -1;
    }
    size_t reps = (opt->min_batch + n - 1) / n;
    size_t batch = reps * n;
    brt_ray *br = malloc(batch * sizeof *br);
    brt_curve *bc = malloc(batch * sizeof *bc);
    void *bh = malloc(batch * hit_bytes);
    double *times = malloc((opt->repeat + 1) * sizeof *times);
    int rc = 0;
    if (!br || !bc || !bh || !times) {
        fprintf(stderr, "clbench: out of memory for a batch of %zu pairs\n", batch);
        rc = -1;
    }
    for (size_t r = 0; r < reps && !rc; ++r) {
        memcpy(br + r * n, rays, n * sizeof *br);
        memcpy(bc + r * n, curves, n * sizeof *bc);
    }
    for (unsigned long k = 0; k <= opt->repeat && !rc; ++k) {
        double ns = 0;
        st = pairs_call(ctx, method, caps, br, bc, bh, batch, &ns);
        if (st != BRT_OK) {
            fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(ctx));
            rc = -1;
        }
        times[k] = ns; /* times[0] is the warm-up */
    }
    if (!rc) {
        qsort(times + 1, opt->repeat, sizeof *times, brt_bench_cmp_double);
        *ns_per_test = times[1 + opt->repeat / 2] / (double)batch;
    }
    free(br);
    free(bc);
    free(bh);
    free(times);
    return rc;
}

int brt_bench_read_pairs(const char *path, brt_pairs *p)
{
    char err[512];
    if (brt_pairs_read(path, p, err, sizeof err) != 0) {
        fprintf(stderr, "clbench: %s\n", err);
        return 1;
    }
    if (p->count > (1u << 26)) {
        fprintf(stderr, "clbench: %s: %zu pairs, at most %u supported\n", path, p->count,
                1u << 26);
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

/* Writes to a temporary file beside `path`, then renames: never a partial file. */
FILE *brt_bench_open_atomic(const char *path, char *tmp, size_t cap)
{
    if (snprintf(tmp, cap, "%s.tmp.%ld", path, (long)getpid()) >= (int)cap) {
        fprintf(stderr, "clbench: %s: path too long\n", path);
        return NULL;
    }
    FILE *f = fopen(tmp, "w");
    if (!f)
        fprintf(stderr, "clbench: %s: cannot write: %s\n", path, strerror(errno));
    return f;
}

int brt_bench_close_atomic(FILE *f, const char *tmp, const char *path)
{
    int bad = ferror(f);
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, path) != 0) {
        fprintf(stderr, "clbench: %s: write failed: %s\n", path, strerror(errno));
        remove(tmp);
        return -1;
    }
    return 0;
}

void brt_bench_json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; ++s) {
        if (*s == '"' || *s == '\\')
            fprintf(f, "\\%c", *s);
        else if ((unsigned char)*s < 0x20)
            fprintf(f, "\\u%04x", (unsigned)*s);
        else
            fputc(*s, f);
    }
    fputc('"', f);
}

static void json_score(FILE *f, const brt_score *s)
{
    fprintf(f,
            "\"pairs\": %zu, \"hits\": %zu, \"ref_hits\": %zu, \"band\": %zu, "
            "\"false_hits\": %zu, \"false_misses\": %zu, \"far\": %zu, \"wrong\": %zu, "
            "\"dist_err_mean\": %.6g, \"dist_err_max\": %.6g, \"dist_err_abs_mean\": %.6g, "
            "\"dist_err_abs_max\": %.6g, \"t_err_max\": %.6g, \"s_err_max\": %.6g",
            s->pairs, s->hits, s->ref_hits, s->band, s->false_hits, s->false_misses, s->far,
            brt_score_wrong(s), brt_score_dist_err_mean(s), s->dist_err_max,
            s->scored ? s->dist_err_abs_sum / (double)s->scored : 0.0, s->dist_err_abs_max,
            s->t_err_max, s->s_err_max);
}

typedef struct method_run {
    int method;
    const char *name;
    brt_pair_hit *hits;
    double ns;                             /* over the whole input */
    double cat_ns[BRT_PAIRS_MAX_CATEGORIES];
    brt_score total;
    brt_score cat[BRT_PAIRS_MAX_CATEGORIES];
} method_run;

static void print_summary(const brt_pairs *p, const method_run *m, const char *device)
{
    printf("\n%s on %s: %zu pairs; errors against the exact reference; dist err in radii\n",
           m->name, m->method == METHOD_REFERENCE ? "the host" : device, p->count);
    if (m->method == METHOD_REFERENCE)
        printf("(the exact answer rounded to float32 outputs: the floor of any float32 method)\n");
    printf("%-13s %5s %5s %5s %5s %5s %5s %10s %10s %10s %10s %8s\n", "category", "pairs", "hits",
           "ref", "wrong", "far", "band", "dist mean", "dist max", "|t-t*|max", "|s-s*|max",
           "ns/test");
    for (int c = 0; c <= p->ncat; ++c) {
        const brt_score *s = c < p->ncat ? &m->cat[c] : &m->total;
        const char *name = c < p->ncat ? p->names[c] : "all";
        double ns = c < p->ncat ? m->cat_ns[c] : m->ns;
        if (c == p->ncat)
            printf("%.*s\n", 120, "--------------------------------------------------------------"
                                  "----------------------------------------------------------");
        printf("%-13s %5zu %5zu %5zu %5zu %5zu %5zu %10.3g %10.3g %10.3g %10.3g %8.1f\n", name,
               s->pairs, s->hits, s->ref_hits, s->false_hits + s->false_misses, s->far, s->band,
               brt_score_dist_err_mean(s), s->dist_err_max, s->t_err_max, s->s_err_max, ns);
    }
}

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

static int cmd_sweep(const options *opt)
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
        if (!device[0]) {
            brt_context_info info;
            brt_context_get_info(ctx, &info);
            snprintf(device, sizeof device, "%s (%s, %s)", info.device, info.platform,
                     info.driver);
        }
        fprintf(stderr, "clbench: sweep %d/%d: %s %s\n", k + 1, SWEEP_COUNT,
                brt_method_name(w->method), w->label);
        if (brt_bench_run_pairs(ctx, (int)w->method, p.rays, p.curves, p.count, opt, hits, &ns[k]))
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
        const brt_chart_panel panels[2] = {
            {"Mean distance error", "kernel time per test (ns)", "mean |dist - dist*| / radius",
             mean, SWEEP_COUNT},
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

static int cmd_pairs(int argc, char **argv)
{
    options opt = {NULL, NULL, NULL, NULL, NULL, NULL, 5, 0, 1u << 20, 0, 0};
    /* --semantics surface hands the whole command to clbench_surface.c; --semantics distance
     * (the default) is dropped here. */
    for (int i = 1; i + 1 < argc; ++i)
        if (strcmp(argv[i], "--semantics") == 0) {
            if (strcmp(argv[i + 1], "surface") == 0)
                return brt_bench_cmd_pairs_surface(argc, argv);
            if (strcmp(argv[i + 1], "distance") != 0) {
                fprintf(stderr, "clbench pairs: --semantics: '%s' is not distance or surface\n",
                        argv[i + 1]);
                return 2;
            }
            memmove(&argv[i], &argv[i + 2], (size_t)(argc - i - 2) * sizeof *argv);
            argc -= 2;
            --i;
        }
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        int takes = strcmp(a, "--method") == 0 || strcmp(a, "--in") == 0 ||
                    strcmp(a, "--out") == 0 || strcmp(a, "--json") == 0 ||
                    strcmp(a, "--repeat") == 0 || strcmp(a, "--budan-k") == 0 ||
                    strcmp(a, "--min-batch") == 0 || strcmp(a, "--chart") == 0 ||
                    strcmp(a, "--csv") == 0;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            brt_bench_usage(stdout);
            return 0;
        }
        if (strcmp(a, "--sweep") == 0) {
            opt.sweep = 1;
            continue;
        }
        if (!takes) {
            fprintf(stderr, "clbench pairs: unknown option '%s'\n", a);
            brt_bench_usage(stderr);
            return 2;
        }
        if (!v) {
            fprintf(stderr, "clbench pairs: %s needs a value\n", a);
            return 2;
        }
        ++i;
        if (strcmp(a, "--method") == 0)
            opt.method = v;
        else if (strcmp(a, "--in") == 0)
            opt.in = v;
        else if (strcmp(a, "--out") == 0)
            opt.out = v;
        else if (strcmp(a, "--json") == 0)
            opt.json = v;
        else if (strcmp(a, "--chart") == 0)
            opt.chart = v;
        else if (strcmp(a, "--csv") == 0)
            opt.csv = v;
        else if (strcmp(a, "--repeat") == 0) {
            if (brt_bench_parse_uint(a, v, 1, 1000, &opt.repeat))
                return 2;
        } else if (strcmp(a, "--budan-k") == 0) {
            if (brt_bench_parse_uint(a, v, 0, 30, &opt.budan_k))
                return 2;
            opt.have_k = 1;
        } else if (brt_bench_parse_uint(a, v, 1, 1u << 26, &opt.min_batch))
            return 2;
    }
    if (opt.sweep) {
        if (!opt.in || !opt.chart || opt.method || opt.out || opt.json || opt.have_k) {
            fprintf(stderr, "clbench pairs --sweep: needs --in and --chart, takes --csv, "
                            "--repeat, --min-batch, and no --method, --out, --json, --budan-k\n");
            return 2;
        }
        return cmd_sweep(&opt);
    }
    if (opt.chart || opt.csv) {
        fprintf(stderr, "clbench pairs: --chart and --csv go with --sweep\n");
        return 2;
    }
    if (!opt.method || !opt.in) {
        fprintf(stderr, "clbench pairs: --method and --in are required\n");
        brt_bench_usage(stderr);
        return 2;
    }

    int methods[MAX_METHODS], nm = 0;
    if (strcmp(opt.method, "all") == 0) {
        for (unsigned m = 0; m < BRT_METHOD_COUNT; ++m)
            if (brt_method_semantics((brt_method)m) == BRT_SEMANTICS_DISTANCE)
                methods[nm++] = (int)m;
        methods[nm++] = METHOD_REFERENCE;
    } else if (strcmp(opt.method, "reference") == 0) {
        methods[nm++] = METHOD_REFERENCE;
    } else {
        brt_method m;
        if (brt_method_from_name(opt.method, &m) != BRT_OK) {
            fprintf(stderr, "clbench pairs: unknown method '%s' (try --help)\n", opt.method);
            return 2;
        }
        if (brt_method_semantics(m) != BRT_SEMANTICS_DISTANCE) {
            fprintf(stderr, "clbench pairs: method '%s' computes the surface semantics: add "
                            "--semantics surface\n", opt.method);
            return 2;
        }
        methods[nm++] = (int)m;
    }
    if (opt.out && nm != 1) {
        fprintf(stderr, "clbench pairs: --out needs a single method, not '%s'\n", opt.method);
        return 2;
    }

    brt_pairs p;
    if (brt_bench_read_pairs(opt.in, &p))
        return 1;

    int rc = 0;
    brt_context *ctx = NULL;
    char device[400] = "host", build_options[512] = "";
    int need_device = 0;
    for (int i = 0; i < nm; ++i)
        need_device |= methods[i] != METHOD_REFERENCE;
    if (need_device) {
        char kopt[64] = "";
        if (opt.have_k)
            snprintf(kopt, sizeof kopt, "-DBRT_BUDAN_K=%lu", opt.budan_k);
        brt_context_desc desc = {NULL, NULL, NULL, kopt[0] ? kopt : NULL};
        brt_status st = brt_context_create(&desc, &ctx);
        if (st != BRT_OK) {
            fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(NULL));
            brt_pairs_free(&p);
            return 1;
        }
        brt_context_info info;
        brt_context_get_info(ctx, &info);
        snprintf(device, sizeof device, "%s (%s, %s)", info.device, info.platform, info.driver);
        memcpy(build_options, info.build_options, sizeof build_options);
    }

    /* The reference once, for scoring. */
    brt_ref_result *ref = malloc(p.count * sizeof *ref);
    method_run *runs = calloc((size_t)nm, sizeof *runs);
    if (!ref || !runs) {
        fprintf(stderr, "clbench: out of memory\n");
        rc = 1;
    }
    for (size_t i = 0; i < p.count && !rc; ++i)
        brt_ref_intersect(&p.rays[i], &p.curves[i], BRT_END_T0 | BRT_END_T1, &ref[i]);

    const int summary = !opt.out && !opt.json;
    for (int k = 0; k < nm && !rc; ++k) {
        method_run *m = &runs[k];
        m->method = methods[k];
        m->name = m->method == METHOD_REFERENCE ? "reference" : brt_method_name(m->method);
        m->hits = malloc(p.count * sizeof *m->hits);
        if (!m->hits) {
            rc = 1;
            break;
        }
        if (brt_bench_run_pairs(ctx, m->method, p.rays, p.curves, p.count, &opt, m->hits, &m->ns)) {
            rc = 1;
            break;
        }
        for (size_t i = 0; i < p.count; ++i) {
            brt_score_add(&m->total, &p.rays[i], &p.curves[i], &ref[i], &m->hits[i], i);
            brt_score_add(&m->cat[p.category[i]], &p.rays[i], &p.curves[i], &ref[i], &m->hits[i],
                          i);
        }
        if (summary) {
            /* Time each category on its own batch. */
            for (int c = 0; c < p.ncat && !rc; ++c) {
                size_t first;
                const size_t n = brt_bench_category_range(&p, c, &first);
                brt_pair_hit *tmp = malloc((n ? n : 1) * sizeof *tmp);
                if (!tmp || !n ||
                    brt_bench_run_pairs(ctx, m->method, p.rays + first, p.curves + first, n, &opt,
                                        tmp, &m->cat_ns[c]))
                    m->cat_ns[c] = NAN;
                free(tmp);
            }
            print_summary(&p, m, device);
            if (m->total.scored) {
                size_t w = m->total.worst_index;
                printf("worst distance error: %s:%zu (%s)\n", opt.in, p.line[w],
                       p.names[p.category[w]]);
            }
        }
    }

    if (!rc && opt.out) {
        char tmp[4200];
        FILE *f = brt_bench_open_atomic(opt.out, tmp, sizeof tmp);
        if (!f)
            rc = 1;
        for (size_t i = 0; f && i < p.count; ++i) {
            const brt_pair_hit *h = &runs[0].hits[i];
            if (h->hit)
                fprintf(f, "1 %.9g %.9g %.9g\n", (double)h->t, (double)h->s, (double)h->dist);
            else
                fprintf(f, "0 nan nan nan\n");
        }
        if (f && brt_bench_close_atomic(f, tmp, opt.out))
            rc = 1;
    }
    if (!rc && opt.json) {
        char tmp[4200];
        FILE *f = brt_bench_open_atomic(opt.json, tmp, sizeof tmp);
        if (!f)
            rc = 1;
        if (f) {
            if (nm > 1) {
                fprintf(f, "{\"device\": ");
                brt_bench_json_string(f, device);
                fprintf(f, ", \"input\": ");
                brt_bench_json_string(f, opt.in);
                fprintf(f, ", \"results\": [\n");
            }
            for (int k = 0; k < nm; ++k) {
                const method_run *m = &runs[k];
                fprintf(f, "%s{\"method\": ", nm > 1 ? "  " : "");
                brt_bench_json_string(f, m->name);
                fprintf(f, ", \"device\": ");
                brt_bench_json_string(f, m->method == METHOD_REFERENCE ? "host" : device);
                fprintf(f, ", \"ns_per_test\": %.6g, ", m->ns);
                if (m->method != METHOD_REFERENCE) {
                    fprintf(f, "\"build_options\": ");
                    brt_bench_json_string(f, build_options);
                    fprintf(f, ", ");
                }
                json_score(f, &m->total);
                fprintf(f, ",\n   \"categories\": [");
                for (int c = 0; c < p.ncat; ++c) {
                    fprintf(f, "%s\n    {\"category\": ", c ? "," : "");
                    brt_bench_json_string(f, p.names[c]);
                    fprintf(f, ", ");
                    json_score(f, &m->cat[c]);
                    fprintf(f, "}");
                }
                fprintf(f, "]}%s\n", k + 1 < nm ? "," : "");
            }
            if (nm > 1)
                fprintf(f, "]}\n");
            if (brt_bench_close_atomic(f, tmp, opt.json))
                rc = 1;
        }
    }

    for (int k = 0; k < nm && runs; ++k)
        free(runs[k].hits);
    free(runs);
    free(ref);
    brt_context_release(ctx);
    brt_pairs_free(&p);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc < 2 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        brt_bench_usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("clbench (bezierrt %s)\n", brt_version_string());
        return 0;
    }
    if (strcmp(argv[1], "pairs") == 0)
        return cmd_pairs(argc - 1, argv + 1);
    if (strcmp(argv[1], "scenes") == 0)
        return brt_bench_cmd_scenes(argc - 1, argv + 1);
    if (strcmp(argv[1], "render") == 0)
        return brt_bench_cmd_render(argc - 1, argv + 1);
    fprintf(stderr, "clbench: unknown command '%s' (commands: pairs, scenes, render)\n", argv[1]);
    return 2;
}
