/* cmd_pairs_surface.c - `clbench pairs --semantics surface`: the surface-semantics methods (our
 * phantom, Embree's round curves) over a pairs file, scored against the exact surface reference
 * (docs/surface.md), per category. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "atomic_file.h"
#include "clbench.h"
#include "cli.h"
#include "json.h"
#include "pairs_io.h"
#include "peer_embree.h"
#include "ref_exact.h"
#include "runners.h"
#include "score_surface.h"

#define MAX_METHODS 8

typedef struct srun {
    const brt_runner *rn;
    brt_surface_hit *hits;
    double ns;
    double cat_ns[BRT_PAIRS_MAX_CATEGORIES];
    brt_surface_score total, cat[BRT_PAIRS_MAX_CATEGORIES];
} srun;

static void json_sscore(FILE *f, const brt_surface_score *s)
{
    fprintf(f,
            "\"pairs\": %zu, \"hits\": %zu, \"ref_hits\": %zu, \"band\": %zu, "
            "\"false_hits\": %zu, \"false_misses\": %zu, \"far\": %zu, \"wrong\": %zu, "
            "\"s_err_mean_radii\": %.6g, \"s_err_max_radii\": %.6g, \"normal_err_mean_deg\": %.6g, "
            "\"normal_err_max_deg\": %.6g, \"t_err_max\": %.6g",
            s->pairs, s->hits, s->ref_hits, s->band, s->false_hits, s->false_misses, s->far,
            brt_surface_score_wrong(s), s->scored ? s->s_err_sum / (double)s->scored : 0.0,
            s->s_err_max, s->scored ? s->n_err_sum / (double)s->scored : 0.0, s->n_err_max,
            s->t_err_max);
}

static void print_table(const brt_pairs *p, const srun *r, const char *where, unsigned caps)
{
    printf("\n%s on %s: %zu pairs, surface semantics (caps %s); against the exact surface "
           "reference; |s-s*| in radii, normal error in degrees\n",
           r->rn->name, where, p->count, brt_bench_caps_name(caps));
    if (brt_runner_is_embree(r->rn))
        printf("(Embree's round curves have open ends; its time includes traversing the other "
               "pairs' boxes)\n");
    printf("%-13s %5s %5s %5s %5s %5s %5s %10s %10s %9s %9s %10s %8s\n", "category", "pairs",
           "hits", "ref", "wrong", "far", "band", "|s-s*|avg", "|s-s*|max", "n avg", "n max",
           "|t-t*|max", "ns/test");
    for (int c = 0; c <= p->ncat; ++c) {
        const brt_surface_score *s = c < p->ncat ? &r->cat[c] : &r->total;
        if (c == p->ncat)
            printf("%.*s\n", 120,
                   "------------------------------------------------------------"
                   "------------------------------------------------------------");
        printf("%-13s %5zu %5zu %5zu %5zu %5zu %5zu %10.3g %10.3g %9.3g %9.3g %10.3g %8.1f\n",
               c < p->ncat ? p->names[c] : "all", s->pairs, s->hits, s->ref_hits,
               s->false_hits + s->false_misses, s->far, s->band,
               s->scored ? s->s_err_sum / (double)s->scored : 0.0, s->s_err_max,
               s->scored ? s->n_err_sum / (double)s->scored : 0.0, s->n_err_max, s->t_err_max,
               c < p->ncat ? r->cat_ns[c] : r->ns);
    }
}

int brt_bench_cmd_pairs_surface(int argc, char **argv)
{
    const char *in = NULL, *json = NULL, *method = "all";
    /* clbench pairs hands this command the lines with --semantics surface. */
    static const char *const semantics_names[] = {"surface", NULL};
    int semantics = 0;
    unsigned long repeat = 5, min_batch = 1u << 20;
    unsigned caps = BRT_CAPS_OPEN;
    const brt_cli_opt opts[] = {
        {"--semantics", BRT_CLI_CHOICE, &semantics, 0, 0, NULL, semantics_names},
        {"--method", BRT_CLI_STRING, &method, 0, 0, NULL, NULL},
        {"--in", BRT_CLI_STRING, &in, 0, 0, NULL, NULL},
        {"--json", BRT_CLI_STRING, &json, 0, 0, NULL, NULL},
        {"--caps", BRT_CLI_CAPS, &caps, 0, 0, NULL, NULL},
        {"--repeat", BRT_CLI_UINT, &repeat, 1, 1000, NULL, NULL},
        {"--min-batch", BRT_CLI_UINT, &min_batch, 1, 1u << 26, NULL, NULL},
    };
    const int prc = brt_cli_parse("pairs", argc, argv, opts, (int)(sizeof opts / sizeof opts[0]),
                                  NULL, brt_bench_usage);
    if (prc)
        return prc == 1 ? 0 : 2;
    const brt_runner *ms[MAX_METHODS];
    int nm = 0;
    if (strcmp(method, "all") == 0) {
        for (int i = 0; i < brt_runner_count() && nm < MAX_METHODS; ++i)
            if (brt_runner_pairs_in(brt_runner_at(i), BRT_SEMANTICS_SURFACE))
                ms[nm++] = brt_runner_at(i);
    } else {
        const brt_runner *rn = brt_runner_find(method);
        if (!rn || !brt_runner_pairs_in(rn, BRT_SEMANTICS_SURFACE)) {
            fprintf(stderr, "clbench pairs: --method: '%s' has no surface semantics (", method);
            for (int i = 0, k = 0; i < brt_runner_count(); ++i)
                if (brt_runner_pairs_in(brt_runner_at(i), BRT_SEMANTICS_SURFACE))
                    fprintf(stderr, "%s%s", k++ ? ", " : "", brt_runner_at(i)->name);
            fprintf(stderr, " or all)\n");
            return 2;
        }
        ms[nm++] = rn;
    }
    if (!in) {
        fprintf(stderr, "clbench pairs: --in is required\n");
        return 2;
    }
    brt_pairs p;
    if (brt_bench_read_pairs(in, &p))
        return 1;
    brt_context *ctx = NULL;
    brt_status st = brt_context_create(NULL, &ctx);
    if (st != BRT_OK) {
        fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(NULL));
        brt_pairs_free(&p);
        return 1;
    }
    brt_context_info info;
    brt_context_get_info(ctx, &info);
    char device[400];
    brt_bench_device_name(ctx, device, sizeof device);
    const brt_bench_batch batch = {repeat, min_batch};
    const int threads = info.compute_units > 0 ? (int)info.compute_units : 1;
    char host[128];
    snprintf(host, sizeof host, "the host (Embree %s, %d threads)", brt_embree_version(), threads);

    brt_ref_surface_hit *ref = malloc(p.count * sizeof *ref);
    srun *runs = calloc((size_t)nm, sizeof *runs);
    int rc = ref && runs ? 0 : 1;
    for (size_t i = 0; i < p.count && !rc; ++i)
        brt_ref_surface(&p.rays[i], &p.curves[i], caps, BRT_END_T0 | BRT_END_T1, &ref[i]);
    for (int k = 0; k < nm && !rc; ++k) {
        srun *r = &runs[k];
        r->rn = ms[k];
        r->hits = malloc(p.count * sizeof *r->hits);
        if (!r->hits || r->rn->pairs(r->rn, ctx, BRT_SEMANTICS_SURFACE, caps, p.rays, p.curves,
                                     p.count, &batch, threads, r->hits, &r->ns)) {
            rc = 1;
            break;
        }
        for (size_t i = 0; i < p.count; ++i) {
            const unsigned both = BRT_END_T0 | BRT_END_T1;
            brt_surface_score_add(&r->total, &p.rays[i], &p.curves[i], caps, both, &ref[i],
                                  &r->hits[i], i);
            brt_surface_score_add(&r->cat[p.category[i]], &p.rays[i], &p.curves[i], caps, both,
                                  &ref[i], &r->hits[i], i);
        }
        /* Each category timed on its own batch. */
        for (int c = 0; c < p.ncat && !rc; ++c) {
            size_t first;
            const size_t n = brt_bench_category_range(&p, c, &first);
            brt_surface_hit *tmp = malloc((n ? n : 1) * sizeof *tmp);
            if (!tmp || !n ||
                r->rn->pairs(r->rn, ctx, BRT_SEMANTICS_SURFACE, caps, p.rays + first,
                             p.curves + first, n, &batch, threads, tmp, &r->cat_ns[c]))
                r->cat_ns[c] = NAN;
            free(tmp);
        }
        if (!json) {
            print_table(&p, r, r->rn->method >= 0 ? device : host, caps);
            if (r->total.scored) {
                const size_t w = r->total.worst_index;
                printf("largest |s-s*|: %s:%zu (%s)\n", in, p.line[w], p.names[p.category[w]]);
            }
        }
    }
    if (!rc && json) {
        char tmp[4200];
        FILE *f = brt_bench_open_atomic(json, tmp, sizeof tmp);
        if (!f)
            rc = 1;
        if (f) {
            fprintf(f, "{\"semantics\": \"surface\", \"caps\": \"%s\", \"device\": ",
                    brt_bench_caps_name(caps));
            brt_bench_json_string(f, device);
            fprintf(f, ", \"input\": ");
            brt_bench_json_string(f, in);
            fprintf(f, ", \"results\": [\n");
            for (int k = 0; k < nm; ++k) {
                const srun *r = &runs[k];
                fprintf(f, "  {\"method\": \"%s\", \"device\": ", r->rn->name);
                brt_bench_json_string(f, r->rn->method >= 0 ? device : host);
                fprintf(f, ", \"ns_per_test\": %.6g, ", r->ns);
                json_sscore(f, &r->total);
                fprintf(f, ",\n   \"categories\": [");
                for (int c = 0; c < p.ncat; ++c) {
                    fprintf(f, "%s\n    {\"category\": ", c ? "," : "");
                    brt_bench_json_string(f, p.names[c]);
                    fprintf(f, ", \"ns_per_test\": %.6g, ", r->cat_ns[c]);
                    json_sscore(f, &r->cat[c]);
                    fprintf(f, "}");
                }
                fprintf(f, "]}%s\n", k + 1 < nm ? "," : "");
            }
            fprintf(f, "]}\n");
            if (brt_bench_close_atomic(f, tmp, json))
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
