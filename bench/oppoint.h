/* oppoint.h - linear against budan where the paper compares them (docs/algorithm.md, the paper's table): the
 * eps settings of linear that clbench pairs --sweep runs and clbench scenes --operating-point
 * times, and the choice of the two rows both report, "at the paper's operating point" and "at
 * matched accuracy". */
#ifndef BRT_BENCH_OPPOINT_H
#define BRT_BENCH_OPPOINT_H

/* One setting of linear: the build options of its context, and its label. */
typedef struct brt_linear_setting {
    const char *options;
    const char *label;
} brt_linear_setting;

/* eps x4 down to x1/256 of BRT_LINEAR_EPS's default 0.1f, coarse to fine. */
#define BRT_LINEAR_SETTINGS 6
extern const brt_linear_setting brt_linear_settings[BRT_LINEAR_SETTINGS];

/* The paper's operating point: linear's mean distance error within this factor of budan's. */
#define BRT_OPPOINT_FACTOR 1000.0

/* The paper's own comparison holds for errors that float32 can resolve: the stress category of
 * radii near float32's resolution of the distance is reported apart from the error axes. */
#define BRT_OPPOINT_THIN "thin"

/* The cheapest of n settings (least ns[i]) whose mean[i] <= mean_bound and max[i] <= max_bound,
 * or -1 where none is. A NaN (a setting not timed, or with no scored hit) never qualifies. The
 * paper's operating point is mean_bound = BRT_OPPOINT_FACTOR times budan's mean, max_bound
 * infinite; matched accuracy is budan's mean and max. */
int brt_oppoint_cheapest(const double *ns, const double *mean, const double *max, int n,
                         double mean_bound, double max_bound);

/* The setting of least mean[i] (the nearest to budan where a row is not reached), or -1 where
 * every one is NaN. */
int brt_oppoint_least(const double *mean, int n);

#endif
