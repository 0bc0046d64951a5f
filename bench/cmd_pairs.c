/* cmd_pairs.c - `clbench pairs`: the methods of the distance semantics over a pairs file, each
 * pair scored against the exact reference, per category; --out writes one method's hits,
 * --json the scores. --sweep (cmd_sweep.c) and --semantics surface (cmd_pairs_surface.c) are
 * handed on. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "clbench.h"
#include "cli.h"
#include "json.h"
#include "pairs_io.h"
#include "ref_exact.h"
#include "runners.h"
#include "score.h"

#define MAX_METHODS 8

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
    const brt_runner *rn;
    const char *name;
    brt_pair_hit *hits;
    double ns; /* over the whole input */
    double cat_ns[BRT_PAIRS_MAX_CATEGORIES];
    brt_score total;
    brt_score cat[BRT_PAIRS_MAX_CATEGORIES];
} method_run;

static void print_summary(const brt_pairs *p, const method_run *m, const char *device)
{
    printf("\n%s on %s: %zu pairs; errors against the exact reference; dist err in radii\n",
           m->name, m->rn->method < 0 ? "the host" : device, p->count);
    if (m->rn->method < 0)
        printf("(the exact answer rounded to float32 outputs: the floor of any float32 method)\n");
    printf("%-13s %5s %5s %5s %5s %5s %5s %10s %10s %10s %10s %8s\n", "category", "pairs", "hits",
           "ref", "wrong", "far", "band", "dist mean", "dist max", "|t-t*|max", "|s-s*|max",
           "ns/test");
    for (int c = 0; c <= p->ncat; ++c) {
        const brt_score *s = c < p->ncat ? &m->cat[c] : &m->total;
        const char *name = c < p->ncat ? p->names[c] : "all";
        double ns = c < p->ncat ? m->cat_ns[c] : m->ns;
        if (c == p->ncat)
            printf("%.*s\n", 120,
                   "--------------------------------------------------------------"
                   "----------------------------------------------------------");
        printf("%-13s %5zu %5zu %5zu %5zu %5zu %5zu %10.3g %10.3g %10.3g %10.3g %8.1f\n", name,
               s->pairs, s->hits, s->ref_hits, s->false_hits + s->false_misses, s->far, s->band,
               brt_score_dist_err_mean(s), s->dist_err_max, s->t_err_max, s->s_err_max, ns);
    }
}

/* Parses clbench pairs (with sweep preset for clbench sweep) and runs it. */
static int pairs_main(int argc, char **argv, int sweep)
{
    brt_pairs_options opt = {NULL, NULL, NULL, NULL, NULL, NULL, 5, 0, 1u << 20, 0, sweep};
    /* --semantics surface hands the whole command to cmd_pairs_surface.c; --semantics distance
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
    const brt_cli_opt opts[] = {
        {"--method", BRT_CLI_STRING, &opt.method, 0, 0, NULL, NULL},
        {"--in", BRT_CLI_STRING, &opt.in, 0, 0, NULL, NULL},
        {"--out", BRT_CLI_STRING, &opt.out, 0, 0, NULL, NULL},
        {"--json", BRT_CLI_STRING, &opt.json, 0, 0, NULL, NULL},
        {"--chart", BRT_CLI_STRING, &opt.chart, 0, 0, NULL, NULL},
        {"--csv", BRT_CLI_STRING, &opt.csv, 0, 0, NULL, NULL},
        {"--repeat", BRT_CLI_UINT, &opt.repeat, 1, 1000, NULL, NULL},
        {"--budan-k", BRT_CLI_UINT, &opt.budan_k, 0, 30, &opt.have_k, NULL},
        {"--min-batch", BRT_CLI_UINT, &opt.min_batch, 1, 1u << 26, NULL, NULL},
        {"--sweep", BRT_CLI_FLAG, &opt.sweep, 0, 0, NULL, NULL},
    };
    const int prc = brt_cli_parse("pairs", argc, argv, opts, (int)(sizeof opts / sizeof opts[0]),
                                  NULL, brt_bench_usage);
    if (prc)
        return prc == 1 ? 0 : 2;
    if (opt.sweep) {
        if (!opt.in || !opt.chart || opt.method || opt.out || opt.json || opt.have_k) {
            fprintf(stderr, "clbench pairs --sweep: needs --in and --chart, takes --csv, "
                            "--repeat, --min-batch, and no --method, --out, --json, --budan-k\n");
            return 2;
        }
        return brt_bench_sweep(&opt);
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

    const brt_runner *methods[MAX_METHODS];
    int nm = 0;
    if (strcmp(opt.method, "all") == 0) {
        for (int i = 0; i < brt_runner_count() && nm < MAX_METHODS; ++i)
            if (brt_runner_pairs_in(brt_runner_at(i), BRT_SEMANTICS_DISTANCE))
                methods[nm++] = brt_runner_at(i);
    } else {
        const brt_runner *rn = brt_runner_find(opt.method);
        if (!rn || !rn->pairs) {
            fprintf(stderr, "clbench pairs: unknown method '%s' (try --help)\n", opt.method);
            return 2;
        }
        if (!brt_runner_pairs_in(rn, BRT_SEMANTICS_DISTANCE)) {
            fprintf(stderr,
                    "clbench pairs: method '%s' computes the surface semantics: add "
                    "--semantics surface\n",
                    opt.method);
            return 2;
        }
        methods[nm++] = rn;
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
        need_device |= methods[i]->method >= 0;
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
        brt_bench_device_name(ctx, device, sizeof device);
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
    const brt_bench_batch batch = {opt.repeat, opt.min_batch};
    for (int k = 0; k < nm && !rc; ++k) {
        method_run *m = &runs[k];
        m->rn = methods[k];
        m->name = m->rn->name;
        m->hits = malloc(p.count * sizeof *m->hits);
        if (!m->hits) {
            rc = 1;
            break;
        }
        if (m->rn->pairs(m->rn, ctx, BRT_SEMANTICS_DISTANCE, 0, p.rays, p.curves, p.count, &batch,
                         1, m->hits, &m->ns)) {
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
                    m->rn->pairs(m->rn, ctx, BRT_SEMANTICS_DISTANCE, 0, p.rays + first,
                                 p.curves + first, n, &batch, 1, tmp, &m->cat_ns[c]))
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
                brt_bench_json_string(f, m->rn->method < 0 ? "host" : device);
                fprintf(f, ", \"ns_per_test\": %.6g, ", m->ns);
                if (m->rn->method >= 0) {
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

int brt_bench_cmd_pairs(int argc, char **argv)
{
    return pairs_main(argc, argv, 0);
}

int brt_bench_cmd_sweep(int argc, char **argv)
{
    return pairs_main(argc, argv, 1);
}
