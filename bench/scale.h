/* scale.h - what clbench scale's two files share: its plan (cmd_scale.c makes it from the command
 * line) and its rows, one a scene file, each measured in a process of its own (cmd_scale.c);
 * scale_report.c prints and writes them. */
#ifndef BRT_BENCH_SCALE_H
#define BRT_BENCH_SCALE_H

#include <stdint.h>
#include <stdio.h>

#include "runners.h"

#define BRT_SCALE_MAX_FILES 64
#define BRT_SCALE_MAX_LIB 4   /* the library's methods of a run */
#define BRT_SCALE_MAX_PEERS 2 /* Embree's */
#define BRT_SCALE_MAX_QUALITIES 3

/* What to run and where its outputs go. */
typedef struct brt_scale_plan {
    const char *scenes, *json, *csv, *chart, *report, *commit;
    const char *methods_arg, *qualities_arg;
    const char *one;      /* --one FILE: that file, in this process */
    unsigned long row_fd; /* with --row-fd: the row goes to this descriptor, nothing else out */
    int have_row_fd;
    unsigned long w, h, repeat;
    const brt_runner *lib[BRT_SCALE_MAX_LIB];
    int nlib;
    const brt_runner *peer[BRT_SCALE_MAX_PEERS];
    int npeer;
    brt_build_quality quality[BRT_SCALE_MAX_QUALITIES];
    int nq;
    char (*paths)[4096]; /* the files, nfiles of them */
    int nfiles;
} brt_scale_plan;

/* A method's frames after a build: the first one's wall time (the call, its hits read back
 * included), then the median of `frames` more as the runner times them (clbench scenes' frame
 * time: the kernels' for ours, the wall time for Embree's) and of their wall times. */
typedef struct brt_scale_frames {
    double first_ms, median_ms, median_wall_ms;
    unsigned long frames;
} brt_scale_frames;

/* Our build at one quality: brt_bvh_info's build and upload times, the wall time of
 * brt_scene_create_desc (both, and the input's checks), the tree's size; each library
 * method's frames in it. */
typedef struct brt_scale_build {
    int quality; /* brt_bvh_info.quality */
    double build_ms, upload_ms, create_ms;
    uint64_t bvh_bytes;
    uint32_t references, device_nodes;
    brt_scale_frames fr[BRT_SCALE_MAX_LIB];
} brt_scale_build;

/* An Embree peer: rtcCommitScene's time, the wall time of the whole set-up (device, geometry,
 * commit), its frames. */
typedef struct brt_scale_peer {
    double build_ms, create_ms;
    brt_scale_frames fr;
} brt_scale_peer;

/* One scene file. Plain data (no pointers): a child process sends it to clbench scale as it is. */
typedef struct brt_scale_row {
    char path[1024], scene[128], device[400];
    unsigned compute_units;
    uint64_t segments;
    double file_mb, read_ms;
    double context_ms; /* the context, and a frame of each method on a tiny scene: once a process */
    /* Resident memory, MiB: the process's peak (getrusage's ru_maxrss, read before each reset
     * below and at the end, and the peaks below: the largest); from Linux's VmHWM, the peak before
     * the file is read (the context and the warm-up: the base), the peak after the read (the data),
     * then, VmHWM reset between them (/proc/self/clear_refs), the peaks over our builds and
     * frames and over Embree's; NaN where not measured. */
    double peak_rss_mb, rss_base_mb, rss_data_mb, rss_ours_mb, rss_peer_mb;
    brt_scale_build q[BRT_SCALE_MAX_QUALITIES];
    brt_scale_peer peer[BRT_SCALE_MAX_PEERS];
} brt_scale_row;

/* The rows of a run. */
typedef struct brt_scale_result {
    brt_scale_row *rows;
    int n;
} brt_scale_result;

/* "low", "medium" or "high". */
const char *brt_scale_quality_name(int quality);

/* The report (scale_report.c): the tables and the ratios as Markdown, to stdout and --report,
 * and the --json, --csv and --chart files: 0, or 1 after a message. */
int brt_scale_write(const brt_scale_plan *plan, const brt_scale_result *res);

#endif
