/* scenes_oppoint.c - clbench scenes --operating-point: on each scene's candidate pairs, budan's
 * default build and linear at each eps setting of the sweep (oppoint.h), each setting in a
 * context of its own, timed as the scenes table times the kernels and scored pair by pair
 * against the exact reference; per scene, the sweep's two rows: linear at the paper's operating
 * point and at matched accuracy, against budan (scenes.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"
#include "parallel.h"
#include "ref_exact.h"
#include "scenes.h"
#include "score.h"

/* Pairs a scoring task: the exact reference is the costly part, spread over the host's threads. */
#define OP_CHUNK 4096

/* One scene's candidate pairs, each run's hits on them, and the scores of each chunk of pairs
 * (BRT_OPPOINT_RUNS a chunk). */
typedef struct op_job {
    const brt_ray *rays;
    const brt_curve *curves;
    size_t n;
    brt_pair_hit *hits[BRT_OPPOINT_RUNS];
    brt_score *scores;
} op_job;

static const char *run_label(int k)
{
    return k == 0 ? "budan" : brt_linear_settings[k - 1].label;
}

/* Times run k (0: budan in ctx; else linear's setting k - 1 in a context of its own) on the
 * pairs, its hits into j->hits[k]: 0, or 1 after a message. */
static int time_run(brt_context *ctx, int k, const op_job *j, const brt_bench_batch *batch,
                    double *ns)
{
    if (k == 0)
        return brt_bench_time_pairs(ctx, BRT_METHOD_BUDAN, 0, j->rays, j->curves, j->n, batch,
                                    j->hits[0], ns) != 0;
    brt_context_desc desc = {NULL, NULL, NULL, brt_linear_settings[k - 1].options};
    brt_context *lc = NULL;
    const brt_status st = brt_context_create(&desc, &lc);
    if (st != BRT_OK) {
        fprintf(stderr, "clbench: %s: %s\n", brt_status_string(st), brt_last_error(NULL));
        return 1;
    }
    const int rc = brt_bench_time_pairs(lc, BRT_METHOD_LINEAR, 0, j->rays, j->curves, j->n, batch,
                                        j->hits[k], ns) != 0;
    brt_context_release(lc);
    return rc;
}

/* Scores the chunks [begin, end) of the pairs. A pair that no run hits has no distance error
 * to score, so its reference is not computed (no count of false misses is reported here). */
static void score_chunks(void *arg, size_t begin, size_t end)
{
    op_job *j = arg;
    for (size_t c = begin; c < end; ++c) {
        brt_score *sc = &j->scores[c * BRT_OPPOINT_RUNS];
        memset(sc, 0, BRT_OPPOINT_RUNS * sizeof *sc);
        const size_t hi = (c + 1) * OP_CHUNK < j->n ? (c + 1) * OP_CHUNK : j->n;
        for (size_t i = c * OP_CHUNK; i < hi; ++i) {
            int any = 0;
            for (int k = 0; k < BRT_OPPOINT_RUNS; ++k)
                any |= j->hits[k][i].hit != 0;
            if (!any)
                continue;
            brt_ref_result ref;
            brt_ref_intersect(&j->rays[i], &j->curves[i], BRT_END_T0 | BRT_END_T1, &ref);
            for (int k = 0; k < BRT_OPPOINT_RUNS; ++k)
                brt_score_add(&sc[k], &j->rays[i], &j->curves[i], &ref, &j->hits[k][i], i);
        }
    }
}

/* Every run's distance error over the pairs, in scene units, into *out. */
static int score_runs(op_job *j, brt_scenes_oppoint *out)
{
    const size_t nchunks = (j->n + OP_CHUNK - 1) / OP_CHUNK;
    j->scores = malloc(nchunks * BRT_OPPOINT_RUNS * sizeof *j->scores);
    if (!j->scores) {
        fprintf(stderr, "clbench: out of memory\n");
        return 1;
    }
    const int threads = brt_bench_host_threads();
    brt_bench_parallel(nchunks, threads < 64 ? threads : 64, score_chunks, j);
    for (int k = 0; k < BRT_OPPOINT_RUNS; ++k) {
        double sum = 0, max = 0;
        size_t scored = 0;
        for (size_t c = 0; c < nchunks; ++c) {
            const brt_score *s = &j->scores[c * BRT_OPPOINT_RUNS + k];
            scored += s->scored;
            sum += s->dist_err_abs_sum;
            max = fmax(max, s->dist_err_abs_max);
        }
        out->scored[k] = scored;
        out->dist_avg[k] = scored ? sum / (double)scored : NAN;
        out->dist_max[k] = scored ? max : NAN;
    }
    return 0;
}

/* The sweep's two rows among linear's settings (runs 1..). */
static void pick_rows(brt_scenes_oppoint *o)
{
    const double *ns = o->ns + 1, *avg = o->dist_avg + 1, *max = o->dist_max + 1;
    o->paper = brt_oppoint_cheapest(ns, avg, max, BRT_LINEAR_SETTINGS,
                                    BRT_OPPOINT_FACTOR * o->dist_avg[0], INFINITY);
    o->matched =
        brt_oppoint_cheapest(ns, avg, max, BRT_LINEAR_SETTINGS, o->dist_avg[0], o->dist_max[0]);
}

int brt_scenes_oppoint_run(brt_context *ctx, const brt_scenes_plan *plan, const char *scene,
                           const brt_ray *rays, const brt_curve *curves, size_t n,
                           brt_scenes_oppoint *out)
{
    memset(out, 0, sizeof *out);
    snprintf(out->scene, sizeof out->scene, "%s", scene);
    out->pairs = n;
    out->paper = out->matched = -1;
    for (int k = 0; k < BRT_OPPOINT_RUNS; ++k)
        out->ns[k] = out->dist_avg[k] = out->dist_max[k] = NAN;
    if (!n)
        return 0;
    op_job j = {rays, curves, n, {NULL}, NULL};
    int rc = 0;
    for (int k = 0; k < BRT_OPPOINT_RUNS; ++k)
        rc |= !(j.hits[k] = malloc(n * sizeof *j.hits[k]));
    if (rc)
        fprintf(stderr, "clbench: out of memory for %zu pairs\n", n);
    const brt_bench_batch batch = {plan->repeat, BRT_SCENES_MIN_BATCH};
    for (int k = 0; k < BRT_OPPOINT_RUNS && !rc; ++k) {
        brt_progress_note(plan->progress, 0.92, "operating point: %s on the candidate pairs",
                          run_label(k));
        rc = time_run(ctx, k, &j, &batch, &out->ns[k]);
    }
    if (!rc) {
        brt_progress_note(plan->progress, 0.98,
                          "operating point: scoring against the exact reference");
        rc = score_runs(&j, out);
    }
    if (!rc)
        pick_rows(out);
    for (int k = 0; k < BRT_OPPOINT_RUNS; ++k)
        free(j.hits[k]);
    free(j.scores);
    return rc;
}

/* ---- the report ---- */

/* A time (%.1f) or an error (%.3g), or "-" where it is NaN, into out[24]. */
static const char *num(double v, int time, char *out)
{
    if (isnan(v))
        return "-";
    if (time)
        snprintf(out, 24, "%.1f", v);
    else
        snprintf(out, 24, "%.3g", v);
    return out;
}

/* One of the two rows of a scene: the setting chosen (k, or -1: not reached) against budan. */
static void print_row(const brt_scenes_oppoint *o, const char *name, int k)
{
    char c[2][24];
    if (k < 0) {
        const int b = brt_oppoint_least(o->dist_avg + 1, BRT_LINEAR_SETTINGS);
        printf("%-12s %9s %-31s %-11s", o->scene, "", name, "not reached");
        if (b >= 0)
            printf(" (the least error: %s, dist avg %.3gx and max %.3gx budan's)",
                   brt_linear_settings[b].label, o->dist_avg[b + 1] / o->dist_avg[0],
                   o->dist_max[b + 1] / o->dist_max[0]);
        printf("\n");
        return;
    }
    printf("%-12s %9s %-31s %-11s %8.1f %10s %10s %14.1f %12.2fx\n", o->scene, "", name,
           brt_linear_settings[k].label, o->ns[k + 1], num(o->dist_avg[k + 1], 0, c[0]),
           num(o->dist_max[k + 1], 0, c[1]), o->ns[0], o->ns[k + 1] / o->ns[0]);
}

void brt_scenes_oppoint_print(const brt_scenes_result *res)
{
    if (!res->nop)
        return;
    printf("\nlinear against budan K=8 (the default build) on each scene's candidate pairs "
           "(--operating-point): dist avg and max in scene units, each pair against its exact "
           "reference\n");
    printf("%-12s %9s %-31s %-11s %8s %10s %10s %14s %13s\n", "scene", "pairs", "row", "linear",
           "ns/test", "dist avg", "dist max", "budan ns/test", "linear/budan");
    for (int i = 0; i < res->nop; ++i) {
        const brt_scenes_oppoint *o = &res->op[i];
        char c[3][24];
        printf("%-12s %9zu %-31s %-11s %8s %10s %10s\n", o->scene, o->pairs, "budan", "-",
               num(o->ns[0], 1, c[0]), num(o->dist_avg[0], 0, c[1]), num(o->dist_max[0], 0, c[2]));
        print_row(o, "at the paper's operating point", o->paper);
        print_row(o, "at matched accuracy", o->matched);
    }
    printf("the paper's operating point: the cheapest linear setting whose dist avg is within "
           "%gx of budan's; matched accuracy: the cheapest whose dist avg and max are at most "
           "budan's; linear/budan: linear's ns/test over budan's\n",
           BRT_OPPOINT_FACTOR);
}

/* `"name": {...}` of a row (k: the setting, -1: null), after a comma. */
static void json_row(FILE *f, const brt_scenes_oppoint *o, const char *name, int k)
{
    fprintf(f, ", \"%s\": ", name);
    if (k < 0) {
        fprintf(f, "null");
        return;
    }
    fprintf(f, "{\"setting\": ");
    brt_bench_json_string(f, brt_linear_settings[k].label);
    brt_bench_json_number(f, "ns_per_test", o->ns[k + 1]);
    brt_bench_json_number(f, "dist_err_avg", o->dist_avg[k + 1]);
    brt_bench_json_number(f, "dist_err_max", o->dist_max[k + 1]);
    brt_bench_json_number(f, "budan_ns_per_test", o->ns[0]);
    brt_bench_json_number(f, "ratio_to_budan", o->ns[k + 1] / o->ns[0]);
    fprintf(f, "}");
}

/* One run's `{"method", "setting", "build_options", "ns_per_test", ...}`. */
static void json_run(FILE *f, const brt_scenes_oppoint *o, int k)
{
    fprintf(f, "{\"method\": \"%s\", \"setting\": ", k ? "linear" : "budan");
    brt_bench_json_string(f, k ? brt_linear_settings[k - 1].label : "K=8");
    fprintf(f, ", \"build_options\": ");
    brt_bench_json_string(f, k ? brt_linear_settings[k - 1].options : "");
    brt_bench_json_number(f, "ns_per_test", o->ns[k]);
    brt_bench_json_number(f, "dist_err_avg", o->dist_avg[k]);
    brt_bench_json_number(f, "dist_err_max", o->dist_max[k]);
    fprintf(f, ", \"scored\": %zu}", o->scored[k]);
}

void brt_scenes_oppoint_json(FILE *f, const brt_scenes_result *res)
{
    if (!res->nop)
        return;
    fprintf(f, ",\n \"operating_point\": [");
    for (int i = 0; i < res->nop; ++i) {
        const brt_scenes_oppoint *o = &res->op[i];
        fprintf(f, "%s\n  {\"scene\": ", i ? "," : "");
        brt_bench_json_string(f, o->scene);
        fprintf(f, ", \"pairs\": %zu, \"runs\": [", o->pairs);
        for (int k = 0; k < BRT_OPPOINT_RUNS; ++k) {
            fprintf(f, "%s\n    ", k ? "," : "");
            json_run(f, o, k);
        }
        fprintf(f, "]");
        json_row(f, o, "paper_operating_point", o->paper);
        json_row(f, o, "matched_accuracy", o->matched);
        fprintf(f, "}");
    }
    fprintf(f, "\n]");
}

/* A row's three cells: the setting, its ns/test and linear / budan (or not reached). */
static void report_row(FILE *f, const brt_scenes_oppoint *o, int k)
{
    if (k < 0) {
        const int b = brt_oppoint_least(o->dist_avg + 1, BRT_LINEAR_SETTINGS);
        if (b >= 0)
            fprintf(f, " not reached (%s: %.3gx budan's average error) | - | - |",
                    brt_linear_settings[b].label, o->dist_avg[b + 1] / o->dist_avg[0]);
        else
            fprintf(f, " not reached | - | - |");
        return;
    }
    fprintf(f, " %s | %.1f | %.2fx |", brt_linear_settings[k].label, o->ns[k + 1],
            o->ns[k + 1] / o->ns[0]);
}

void brt_scenes_oppoint_report(FILE *f, const brt_scenes_result *res)
{
    if (!res->nop)
        return;
    fprintf(f,
            "\nLinear against budan on each scene's candidate pairs, ns per test: at the "
            "paper's operating point (the cheapest linear eps whose average distance error "
            "is within %gx of budan's) and at matched accuracy (the cheapest whose average "
            "and largest error are at most budan's); linear / budan is linear's time over "
            "budan's\n\n",
            BRT_OPPOINT_FACTOR);
    fprintf(f, "| scene | budan | paper's operating point | ns/test | linear / budan | matched "
               "accuracy | ns/test | linear / budan |\n");
    fprintf(f, "| --- | ---: | --- | ---: | ---: | --- | ---: | ---: |\n");
    for (int i = 0; i < res->nop; ++i) {
        const brt_scenes_oppoint *o = &res->op[i];
        char c[24];
        fprintf(f, "| %s | %s |", o->scene, num(o->ns[0], 1, c));
        report_row(f, o, o->paper);
        report_row(f, o, o->matched);
        fprintf(f, "\n");
    }
}
