/* chart.h - log-log charts as SVG: scatter panels with a Pareto front (clbench's
 * speed-versus-accuracy pictures), or a line a series (costs against a size). */
#ifndef BRT_CHART_H
#define BRT_CHART_H

#include <stddef.h>

typedef struct brt_chart_point {
    double x, y;       /* both > 0; y <= 0 is drawn at the panel's floor and said so */
    int series;        /* index into the series names (>= 0): colour and marker */
    const char *label; /* short text beside the point, or NULL */
} brt_chart_point;

typedef struct brt_chart_panel {
    const char *title, *xlabel, *ylabel;
    const brt_chart_point *points;
    int count;
} brt_chart_panel;

/* Writes panels side by side under `title` (a second line after a '\n' is set smaller), one
 * shared legend, the Pareto front of each panel (the points no
 * other point beats in both x and y, lower is better) as a dashed line. Written to a temporary
 * file and renamed. @return 0, or -1 with a message in err. */
int brt_chart_write_svg(const char *path, const char *title, const char *const *series,
                        int nseries, const brt_chart_panel *panels, int npanels, char *err,
                        size_t errcap);

/* As brt_chart_write_svg, each series drawn as a line through its points in order of x (a
 * series has at most one point an x in a panel), with no Pareto front; points whose y <= 0
 * (not measured) are left out, and labels are not drawn. */
int brt_chart_write_svg_lines(const char *path, const char *title, const char *const *series,
                              int nseries, const brt_chart_panel *panels, int npanels, char *err,
                              size_t errcap);

#endif
