/* oppoint.c - see oppoint.h. */
#include <math.h>

#include "oppoint.h"

/* Each quartering of eps raises pbrt's depth, floor(log2 r0) / 2 with r0 proportional to
 * 1 / eps, by one level; the cap is raised with it, so that it bounds a fine setting where it
 * bounds the default, no sooner. */
const brt_linear_setting brt_linear_settings[BRT_LINEAR_SETTINGS] = {
    {"-DBRT_LINEAR_EPS=0.4f", "eps x4"},
    {"-DBRT_LINEAR_EPS=0.1f", "eps x1"},
    {"-DBRT_LINEAR_EPS=0.025f -DBRT_LINEAR_MAX_DEPTH=11", "eps x1/4"},
    {"-DBRT_LINEAR_EPS=0.00625f -DBRT_LINEAR_MAX_DEPTH=12", "eps x1/16"},
    {"-DBRT_LINEAR_EPS=0.0015625f -DBRT_LINEAR_MAX_DEPTH=13", "eps x1/64"},
    {"-DBRT_LINEAR_EPS=0.000390625f -DBRT_LINEAR_MAX_DEPTH=14", "eps x1/256"},
};

int brt_oppoint_least(const double *mean, int n)
{
    int best = -1;
    for (int i = 0; i < n; ++i)
        if (!isnan(mean[i]) && (best < 0 || mean[i] < mean[best]))
            best = i;
    return best;
}

int brt_oppoint_cheapest(const double *ns, const double *mean, const double *max, int n,
                         double mean_bound, double max_bound)
{
    int best = -1;
    for (int i = 0; i < n; ++i) {
        if (!(mean[i] <= mean_bound && max[i] <= max_bound && isfinite(ns[i])))
            continue;
        if (best < 0 || ns[i] < ns[best])
            best = i;
    }
    return best;
}
