/* chart.c - see chart.h. Plain SVG 1.1: opens in any browser or image viewer that reads SVG. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "chart.h"

#define PANEL_W 560
#define PANEL_H 420
#define MARGIN_L 80
#define MARGIN_R 20
#define MARGIN_T 40
#define MARGIN_B 60
#define TITLE_H 48
#define LEGEND_H 36

static const char *const colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                      "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
                                      "#7f7f7f", "#bcbd22", "#000000", "#aec7e8"};
#define NCOLOURS ((int)(sizeof colours / sizeof colours[0]))

typedef struct axis {
    double lo, hi; /* decades: 10^lo .. 10^hi */
} axis;

static axis log_axis(double vmin, double vmax)
{
    axis a;
    a.lo = floor(log10(vmin));
    a.hi = ceil(log10(vmax));
    if (a.hi <= a.lo)
        a.hi = a.lo + 1;
    return a;
}

static void text_escaped(FILE *f, const char *s)
{
    for (; s && *s; ++s) {
        if (*s == '<')
            fputs("&lt;", f);
        else if (*s == '>')
            fputs("&gt;", f);
        else if (*s == '&')
            fputs("&amp;", f);
        else
            fputc(*s, f);
    }
}

static void marker(FILE *f, int series, double x, double y)
{
    const char *c = colours[series % NCOLOURS];
    switch (series % 4) {
    case 0:
        fprintf(f, "<circle cx='%.1f' cy='%.1f' r='5' fill='%s'/>\n", x, y, c);
        break;
    case 1:
        fprintf(f, "<rect x='%.1f' y='%.1f' width='9' height='9' fill='%s'/>\n", x - 4.5, y - 4.5,
                c);
        break;
    case 2:
        fprintf(f, "<polygon points='%.1f,%.1f %.1f,%.1f %.1f,%.1f' fill='%s'/>\n", x, y - 6,
                x - 5.5, y + 4.5, x + 5.5, y + 4.5, c);
        break;
    default:
        fprintf(f, "<polygon points='%.1f,%.1f %.1f,%.1f %.1f,%.1f %.1f,%.1f' fill='%s'/>\n", x,
                y - 6, x + 6, y, x, y + 6, x - 6, y, c);
    }
}

static int cmp_x(const void *a, const void *b)
{
    const brt_chart_point *p = a, *q = b;
    return (p->x > q->x) - (p->x < q->x);
}

/* A panel; lines: each series a polyline through its points in order of x, no Pareto front,
 * points with y <= 0 left out. */
static void panel(FILE *f, const brt_chart_panel *p, double ox, double oy, int lines)
{
    double xmin = INFINITY, xmax = 0, ymin = INFINITY, ymax = 0;
    for (int i = 0; i < p->count; ++i) {
        const brt_chart_point *q = &p->points[i];
        if (q->x > 0) {
            xmin = fmin(xmin, q->x);
            xmax = fmax(xmax, q->x);
        }
        if (q->y > 0) {
            ymin = fmin(ymin, q->y);
            ymax = fmax(ymax, q->y);
        }
    }
    if (!(xmax > 0))
        xmin = 1, xmax = 10;
    if (!(ymax > 0))
        ymin = 1e-12, ymax = 1;
    const axis ax = log_axis(xmin, xmax), ay = log_axis(ymin, ymax);
    const double pw = PANEL_W - MARGIN_L - MARGIN_R, ph = PANEL_H - MARGIN_T - MARGIN_B;
    const double x0 = ox + MARGIN_L, y0 = oy + MARGIN_T;
#define PX(v) (x0 + (log10(v) - ax.lo) / (ax.hi - ax.lo) * pw)
#define PY(v) (y0 + ph - (log10(v) - ay.lo) / (ay.hi - ay.lo) * ph)
    fprintf(f, "<text x='%.1f' y='%.1f' font-size='15' text-anchor='middle' font-weight='bold'>",
            x0 + pw / 2, oy + 24);
    text_escaped(f, p->title);
    fputs("</text>\n", f);
    fprintf(f, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='white' stroke='black'/>\n",
            x0, y0, pw, ph);
    /* Decade grid lines and labels, minor ticks at 2..9. */
    for (double d = ax.lo; d <= ax.hi + 1e-9; d += 1) {
        double x = x0 + (d - ax.lo) / (ax.hi - ax.lo) * pw;
        fprintf(f, "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='#ddd'/>\n", x, y0, x,
                y0 + ph);
        fprintf(f, "<text x='%.1f' y='%.1f' font-size='12' text-anchor='middle'>1e%d</text>\n", x,
                y0 + ph + 18, (int)d);
        for (int m = 2; m < 10 && d < ax.hi; ++m) {
            double xm = x0 + (d + log10(m) - ax.lo) / (ax.hi - ax.lo) * pw;
            fprintf(f, "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='black'/>\n", xm,
                    y0 + ph, xm, y0 + ph - 4);
        }
    }
    for (double d = ay.lo; d <= ay.hi + 1e-9; d += 1) {
        double y = y0 + ph - (d - ay.lo) / (ay.hi - ay.lo) * ph;
        fprintf(f, "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='#ddd'/>\n", x0, y,
                x0 + pw, y);
        fprintf(f, "<text x='%.1f' y='%.1f' font-size='12' text-anchor='end'>1e%d</text>\n", x0 - 6,
                y + 4, (int)d);
        for (int m = 2; m < 10 && d < ay.hi; ++m) {
            double ym = y0 + ph - (d + log10(m) - ay.lo) / (ay.hi - ay.lo) * ph;
            fprintf(f, "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='black'/>\n", x0, ym,
                    x0 + 4, ym);
        }
    }
    fprintf(f, "<text x='%.1f' y='%.1f' font-size='13' text-anchor='middle'>", x0 + pw / 2,
            y0 + ph + 42);
    text_escaped(f, p->xlabel);
    fputs("</text>\n", f);
    fprintf(f,
            "<text x='%.1f' y='%.1f' font-size='13' text-anchor='middle' "
            "transform='rotate(-90 %.1f %.1f)'>",
            ox + 18, y0 + ph / 2, ox + 18, y0 + ph / 2);
    text_escaped(f, p->ylabel);
    fputs("</text>\n", f);

    brt_chart_point *s = malloc((size_t)(p->count ? p->count : 1) * sizeof *s);
    int n = 0;
    for (int i = 0; s && i < p->count; ++i)
        if (p->points[i].x > 0 && (!lines || p->points[i].y > 0))
            s[n++] = p->points[i];
    if (s)
        qsort(s, (size_t)n, sizeof *s, cmp_x);
    if (lines) {
        /* A polyline a series, through its points in order of x (qsort keeps no order among
         * equal x: a series has one point an x), then the markers. */
        for (int series = 0; s; ++series) {
            int any = 0, more = 0;
            for (int i = 0; i < n; ++i) {
                if (s[i].series > series)
                    more = 1;
                if (s[i].series != series)
                    continue;
                if (!any)
                    fprintf(f, "<polyline fill='none' stroke='%s' stroke-width='1.5' points='",
                            colours[series % NCOLOURS]);
                fprintf(f, "%.1f,%.1f ", PX(s[i].x), PY(s[i].y));
                any = 1;
            }
            if (any)
                fputs("'/>\n", f);
            if (!more)
                break;
        }
        for (int i = 0; i < n; ++i)
            marker(f, s[i].series, PX(s[i].x), PY(s[i].y));
        free(s);
        return;
    }
    /* The Pareto front: sorted by x, each point whose y is below every y before it. */
    double best = INFINITY;
    int first = 1;
    fputs("<polyline fill='none' stroke='#444' stroke-width='1.5' stroke-dasharray='6,4' points='",
          f);
    for (int i = 0; i < n; ++i) {
        double y = s[i].y > 0 ? s[i].y : pow(10, ay.lo);
        if (y < best) {
            if (!first) /* a step: across at the old level, then down */
                fprintf(f, "%.1f,%.1f ", PX(s[i].x), PY(best));
            fprintf(f, "%.1f,%.1f ", PX(s[i].x), PY(y));
            best = y;
            first = 0;
        }
    }
    fputs("'/>\n", f);
    free(s);
    int floored = 0;
    for (int i = 0; i < p->count; ++i) {
        const brt_chart_point *q = &p->points[i];
        if (!(q->x > 0))
            continue;
        double y = q->y > 0 ? q->y : pow(10, ay.lo);
        floored |= !(q->y > 0);
        double px = PX(q->x), py = PY(y);
        marker(f, q->series, px, py);
        if (q->label) {
            /* Alternate above and below so that labels of neighbouring points do not collide. */
            fprintf(f, "<text x='%.1f' y='%.1f' font-size='10' fill='%s'>", px + 7,
                    (i & 1) ? py + 14 : py - 5, colours[q->series % NCOLOURS]);
            text_escaped(f, q->label);
            fputs("</text>\n", f);
        }
    }
    if (floored)
        fprintf(f,
                "<text x='%.1f' y='%.1f' font-size='10' fill='#666'>points on the bottom edge: "
                "error 0</text>\n",
                x0 + 6, y0 + ph - 6);
#undef PX
#undef PY
}

/* The width of legend entry s (the Pareto front's after the series', s == nseries). */
static double legend_width(const char *const *series, int nseries, int s)
{
    return s < nseries ? 30 + 8.0 * (double)strlen(series[s]) : 36 + 8.0 * 12;
}

static int write_svg(const char *path, const char *title, const char *const *series, int nseries,
                     const brt_chart_panel *panels, int npanels, int lines, char *err,
                     size_t errcap)
{
    char tmp[4200];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid()) >= (int)sizeof tmp) {
        snprintf(err, errcap, "%s: path too long", path);
        return -1;
    }
    FILE *f = fopen(tmp, "w");
    if (!f) {
        snprintf(err, errcap, "%s: cannot write: %s", path, strerror(errno));
        return -1;
    }
    const int w = PANEL_W * npanels;
    /* The legend's rows: entries left to right, a new row where the next would pass the edge. */
    int rows = 1;
    double lx = MARGIN_L;
    for (int s = 0; s < nseries + !lines; ++s) {
        const double ew = legend_width(series, nseries, s);
        if (lx > MARGIN_L && lx + ew > w - MARGIN_R)
            ++rows, lx = MARGIN_L;
        lx += ew;
    }
    const int h = TITLE_H + PANEL_H + LEGEND_H * rows;
    fprintf(f,
            "<?xml version='1.0' encoding='UTF-8'?>\n"
            "<svg xmlns='http://www.w3.org/2000/svg' width='%d' height='%d' viewBox='0 0 %d %d' "
            "font-family='DejaVu Sans, Helvetica, Arial, sans-serif'>\n"
            "<rect width='100%%' height='100%%' fill='white'/>\n",
            w, h, w, h);
    /* The title's first line in bold, the rest (after a newline) smaller beneath. */
    const char *nl = strchr(title, '\n');
    char head[512];
    snprintf(head, sizeof head, "%.*s", nl ? (int)(nl - title) : (int)strlen(title), title);
    fprintf(f, "<text x='%d' y='22' font-size='17' text-anchor='middle' font-weight='bold'>",
            w / 2);
    text_escaped(f, head);
    fputs("</text>\n", f);
    if (nl) {
        fprintf(f, "<text x='%d' y='40' font-size='12' text-anchor='middle' fill='#444'>", w / 2);
        text_escaped(f, nl + 1);
        fputs("</text>\n", f);
    }
    for (int i = 0; i < npanels; ++i)
        panel(f, &panels[i], (double)(PANEL_W * i), TITLE_H, lines);
    /* The legend, under the panels. */
    double ly = TITLE_H + PANEL_H + 18;
    lx = MARGIN_L;
    for (int s = 0; s < nseries; ++s) {
        if (lx > MARGIN_L && lx + legend_width(series, nseries, s) > w - MARGIN_R)
            lx = MARGIN_L, ly += LEGEND_H;
        if (lines)
            fprintf(f,
                    "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='%s' "
                    "stroke-width='1.5'/>\n",
                    lx - 8, ly, lx + 8, ly, colours[s % NCOLOURS]);
        marker(f, s, lx, ly);
        fprintf(f, "<text x='%.1f' y='%.1f' font-size='13'>", lx + 10, ly + 5);
        text_escaped(f, series[s]);
        fputs("</text>\n", f);
        lx += legend_width(series, nseries, s);
    }
    if (lx > MARGIN_L && lx + legend_width(series, nseries, nseries) > w - MARGIN_R)
        lx = MARGIN_L, ly += LEGEND_H;
    if (!lines)
        fprintf(
            f,
            "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='#444' stroke-width='1.5' "
            "stroke-dasharray='6,4'/><text x='%.1f' y='%.1f' font-size='13'>Pareto front</text>\n",
            lx, ly, lx + 30, ly, lx + 36, ly + 5);
    fputs("</svg>\n", f);
    int bad = ferror(f);
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, path) != 0) {
        snprintf(err, errcap, "%s: write failed: %s", path, strerror(errno));
        remove(tmp);
        return -1;
    }
    return 0;
}

int brt_chart_write_svg(const char *path, const char *title, const char *const *series, int nseries,
                        const brt_chart_panel *panels, int npanels, char *err, size_t errcap)
{
    return write_svg(path, title, series, nseries, panels, npanels, 0, err, errcap);
}

int brt_chart_write_svg_lines(const char *path, const char *title, const char *const *series,
                              int nseries, const brt_chart_panel *panels, int npanels, char *err,
                              size_t errcap)
{
    return write_svg(path, title, series, nseries, panels, npanels, 1, err, errcap);
}
