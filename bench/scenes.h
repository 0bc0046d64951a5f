/* scenes.h - what clbench scenes' two files share: its plan (cmd_scenes.c makes it from the
 * command line) and its result rows, which scenes_report.c prints and writes. */
#ifndef BRT_BENCH_SCENES_H
#define BRT_BENCH_SCENES_H

#include <stddef.h>

#include "frame.h"
#include "runners.h"
#include "scene_run.h"

#define BRT_SCENES_MAX_METHODS 8

/* What to run and where its outputs go. */
typedef struct brt_scenes_plan {
    const char *dir, *json, *csv, *chart, *images, *report, *commit;
    unsigned long w, h, repeat;
    unsigned caps;
    const char *semantics;         /* "distance", "surface" or "all" */
    int sem_distance, sem_surface; /* which semantics run */
    const brt_runner *methods[BRT_SCENES_MAX_METHODS];
    int nm;
    int want;            /* brt_scene_run_prepare's want_ref */
    char (*paths)[4096]; /* the scenes, ns of them */
    int ns;
} brt_scenes_plan;

/* One method on one scene. */
typedef struct brt_scenes_row {
    char scene[128];
    double bvh_bytes_per_segment, bvh_refs_per_segment, bvh_build_ms, peak_rss_mb;
    unsigned bvh_device_nodes, bvh_oriented_nodes, bvh_stack_need; /* the device's tree */
    double read_ms;
    const char *method;
    int surface; /* embree-round: the swept-surface definition, scored by agreement and |ds| */
    size_t segments, rays, tests;
    double ns_per_test, ns_per_ray, mrays_per_s, build_ms;
    unsigned long frames; /* timed frames behind ns_per_ray (their median) */
    double frame_ms_min, frame_ms_median, frame_ms_max; /* over those frames */
    /* The median over the timed rounds of this method's frame time over paired_ref's in the
     * same round: a ratio that a drift of load during the run moves less than the ratio of
     * the two medians. */
    const char *paired_ref;
    double paired_ratio;
    frame_score fs;
    int semantics;         /* BRT_SEMANTICS_SURFACE: scored against the surface reference */
    brt_surface_score ss;  /* those rows' score */
    size_t disagree;       /* surface: hit/miss disagreements with the reference */
    size_t other_segment;  /* surface: both hit, on different segments */
    double ds_sum, ds_max; /* surface: |s - s*| |d| / w* over both-hit rays */
    size_t ds_n;
} brt_scenes_row;

/* The run's rows (plan->nm a scene, in the plan's order) and where they ran. */
typedef struct brt_scenes_result {
    char device[400];
    unsigned compute_units;
    brt_scenes_row *rows;
    int nrows;
} brt_scenes_result;

/* The tables on stdout. */
void brt_scenes_print(const brt_scenes_plan *plan, const brt_scenes_result *res);

/* The files the plan asks for (JSON, CSV, SVG chart, Markdown report): 0, or 1 after a
 * message. */
int brt_scenes_write(const brt_scenes_plan *plan, const brt_scenes_result *res);

#endif
