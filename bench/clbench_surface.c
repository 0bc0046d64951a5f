/* clbench_surface.c - `clbench pairs --semantics surface`: the surface-semantics methods (our
 * phantom, Embree's round curves) over a pairs file, scored against the exact surface reference
 * (docs/surface.md), per category. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "clbench.h"
#include "pairs_io.h"
#include "peer_embree.h"
#include "ref_exact.h"
#include "score_surface.h"

static const char *const caps_names[BRT_CAPS_COUNT] = {"open", "flat", "sphere"};

int brt_bench_parse_caps(const char *s, unsigned *out)
{
    for (unsigned c = 0; c < BRT_CAPS_COUNT; ++c)
        if (strcmp(s, caps_names[c]) == 0) {
            *out = c;
            return 0;
        }
    fprintf(stderr, "clbench: --caps: '%s' is not open, flat or sphere\n", s);
    return -1;
}

const char *brt_bench_caps_name(unsigned caps)
{
    return caps < BRT_CAPS_COUNT ? caps_names[caps] : "?";
}

enum { M_PHANTOM, M_EMBREE, M_REFERENCE, M_COUNT };
static const char *const mnames[M_COUNT] = {"phantom", "embree-round", "reference"};

typedef struct srun {
    int m;
    brt_surface_hit *hits;
    double ns;
    double cat_ns[BRT_PAIRS_MAX_CATEGORIES];
    brt_surface_score total, cat[BRT_PAIRS_MAX_CATEGORIES];
} srun;

/* The reference's answer as a method's output (float32), for the reference row. */
static brt_surface_hit from_ref(const brt_ref_surface_hit *r)
{
    brt_surface_hit h;
    memset(&h, 0, sizeof h);
    h.segment = r->hit ? 0u : BRT_NO_HIT;
    h.flags = r->hit ? BRT_SURFACE_HIT | (r->cap ? BRT_SURFACE_CAP : 0u) : 0u;
    h.s = r->hit ? (float)r->s : NAN;
    h.t = r->hit ? (float)r->t : NAN;
    h.nx = r->hit ? (float)r->normal[0] : NAN;
    h.ny = r->hit ? (float)r->normal[1] : NAN;
    h.nz = r->hit ? (float)r->normal[2] : NAN;
    return h;
}

/* Runs method m over pairs [first, first + n): hits out and the time per pair. */
static int run_method(brt_context *ctx, int m, unsigned caps, const brt_pairs *p, size_t first,
                      size_t n, const options *opt, int threads, brt_surface_hit *hits,
                      double *ns)
{
    const brt_ray *rays = p->rays + first;
    const brt_curve *curves = p->curves + first;
    if (m == M_PHANTOM)
        return brt_bench_time_pairs(ctx, BRT_METHOD_PHANTOM, caps, rays, curves, n, opt, hits, ns);
    if (m == M_REFERENCE) {
        const double t0 = brt_bench_now_ns();
        for (size_t i = 0; i < n; ++i) {
            brt_ref_surface_hit r;
            brt_ref_surface(&rays[i], &curves[i], caps, BRT_END_T0 | BRT_END_T1, &r);
            hits[i] = from_ref(&r);
        }
        *ns = (brt_bench_now_ns() - t0) / (double)n;
        return 0;
    }
    /* Embree: one scene over the pairs' segments, a filter keeping each ray to its own; the
     * median of opt->repeat batches after a warm-up. */
    brt_embree *e = NULL;
    char err[512];
    double build_ms, *times = malloc((opt->repeat + 1) * sizeof *times);
    if (!times || brt_embree_create(curves, n, BRT_EMBREE_PAIRS, threads, &e, &build_ms, err,
                                    sizeof err)) {
        fprintf(stderr, "clbench: %s\n", times ? err : "out of memory");
        free(times);
        return -1;
    }
    for (unsigned long k = 0; k <= opt->repeat; ++k)
        brt_embree_pairs(e, rays, n, threads, hits, &times[k]);
    qsort(times + 1, opt->repeat, sizeof *times, brt_bench_cmp_double);
    *ns = times[1 + opt->repeat / 2] / (double)n;
    free(times);
    brt_embree_release(e);
    return 0;
}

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
           mnames[r->m], where, p->count, brt_bench_caps_name(caps));
    if (r->m == M_EMBREE)
        printf("(Embree's round curves have open ends; its time includes traversing the other "
               "pairs' boxes)\n");
    printf("%-13s %5s %5s %5s %5s %5s %5s %10s %10s %9s %9s %10s %8s\n", "category", "pairs",
           "hits", "ref", "wrong", "far", "band", "|s-s*|avg", "|s-s*|max", "n avg", "n max",
           "|t-t*|max", "ns/test");
    for (int c = 0; c <= p->ncat; ++c) {
        const brt_surface_score *s = c < p->ncat ? &r->cat[c] : &r->total;
        if (c == p->ncat)
            printf("%.*s\n", 120, "------------------------------------------------------------"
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
    options opt = {NULL, NULL, NULL, NULL, NULL, NULL, 5, 0, 1u << 20, 0, 0};
    const char *method = "all";
    unsigned caps = BRT_CAPS_OPEN;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v) {
            fprintf(stderr, "clbench pairs: %s needs a value\n", a);
            return 2;
        }
        ++i;
        if (strcmp(a, "--semantics") == 0) {
            if (strcmp(v, "surface") != 0) {
                fprintf(stderr, "clbench pairs: --semantics: '%s' is not distance or surface\n", v);
                return 2;
            }
        } else if (strcmp(a, "--method") == 0) {
            method = v;
        } else if (strcmp(a, "--in") == 0) {
            opt.in = v;
        } else if (strcmp(a, "--json") == 0) {
            opt.json = v;
        } else if (strcmp(a, "--caps") == 0) {
            if (brt_bench_parse_caps(v, &caps))
                return 2;
        } else if (strcmp(a, "--repeat") == 0) {
            if (brt_bench_parse_uint(a, v, 1, 1000, &opt.repeat))
                return 2;
        } else if (strcmp(a, "--min-batch") == 0) {
            if (brt_bench_parse_uint(a, v, 1, 1u << 26, &opt.min_batch))
                return 2;
        } else {
            fprintf(stderr, "clbench pairs --semantics surface: unknown option '%s' (takes "
                            "--in, --method, --caps, --json, --repeat, --min-batch)\n", a);
            return 2;
        }
    }
    int ms[M_COUNT], nm = 0;
    if (strcmp(method, "all") == 0) {
        for (int m = 0; m < M_COUNT; ++m)
            ms[nm++] = m;
    } else {
        for (int m = 0; m < M_COUNT; ++m)
            if (strcmp(method, mnames[m]) == 0)
                ms[nm++] = m;
        if (!nm) {
            fprintf(stderr, "clbench pairs: --method: '%s' has no surface semantics (phantom, "
                            "embree-round, reference or all)\n", method);
            return 2;
        }
    }
    if (!opt.in) {
        fprintf(stderr, "clbench pairs: --in is required\n");
        return 2;
    }
    brt_pairs p;
    if (brt_bench_read_pairs(opt.in, &p))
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
    snprintf(device, sizeof device, "%s (%s, %s)", info.device, info.platform, info.driver);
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
        r->m = ms[k];
        r->hits = malloc(p.count * sizeof *r->hits);
        if (!r->hits ||
            run_method(ctx, r->m, caps, &p, 0, p.count, &opt, threads, r->hits, &r->ns)) {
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
            if (!tmp || !n || run_method(ctx, r->m, caps, &p, first, n, &opt, threads, tmp,
                                         &r->cat_ns[c]))
                r->cat_ns[c] = NAN;
            free(tmp);
        }
        if (!opt.json) {
            print_table(&p, r, r->m == M_PHANTOM ? device : host, caps);
            if (r->total.scored) {
                const size_t w = r->total.worst_index;
                printf("largest |s-s*|: %s:%zu (%s)\n", opt.in, p.line[w], p.names[p.category[w]]);
            }
        }
    }
    if (!rc && opt.json) {
        char tmp[4200];
        FILE *f = brt_bench_open_atomic(opt.json, tmp, sizeof tmp);
        if (!f)
            rc = 1;
        if (f) {
            fprintf(f, "{\"semantics\": \"surface\", \"caps\": \"%s\", \"device\": ",
                    brt_bench_caps_name(caps));
            brt_bench_json_string(f, device);
            fprintf(f, ", \"input\": ");
            brt_bench_json_string(f, opt.in);
            fprintf(f, ", \"results\": [\n");
            for (int k = 0; k < nm; ++k) {
                const srun *r = &runs[k];
                fprintf(f, "  {\"method\": \"%s\", \"device\": ", mnames[r->m]);
                brt_bench_json_string(f, r->m == M_PHANTOM ? device : host);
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
