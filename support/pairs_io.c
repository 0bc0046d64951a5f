/* pairs_io.c - strict reader of the pairs format: 24 float32 numbers a line, `# category NAME`
 * lines, other `#` lines and blank lines ignored. Every refusal names the file, line and field. */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "pairs_io.h"

const char *const brt_pairs_field_names[BRT_PAIRS_FIELDS] = {
    "ox", "oy", "oz", "dx", "dy", "dz", "tmin", "tmax", "p0x", "p0y", "p0z", "r0",
    "p1x", "p1y", "p1z", "r1", "p2x", "p2y", "p2z", "r2", "p3x", "p3y", "p3z", "r3"};

void brt_pairs_free(brt_pairs *p)
{
    free(p->rays);
    free(p->curves);
    free(p->category);
    free(p->line);
    memset(p, 0, sizeof *p);
}

static int grow(brt_pairs *p, size_t *cap)
{
    if (p->count < *cap)
        return 0;
    size_t n = *cap ? *cap * 2 : 1024;
    brt_ray *r = realloc(p->rays, n * sizeof *r);
    if (r)
        p->rays = r;
    brt_curve *c = realloc(p->curves, n * sizeof *c);
    if (c)
        p->curves = c;
    int *k = realloc(p->category, n * sizeof *k);
    if (k)
        p->category = k;
    size_t *l = realloc(p->line, n * sizeof *l);
    if (l)
        p->line = l;
    if (!r || !c || !k || !l)
        return -1;
    *cap = n;
    return 0;
}

/* Parses one float32 value; 0 on success, else writes why into err. */
static int parse_value(const char *tok, float *out, const char **why)
{
    errno = 0;
    char *end = NULL;
    double v = strtod(tok, &end);
    if (end == tok || *end != '\0') {
        *why = "is not a number";
        return -1;
    }
    if (isnan(v)) {
        *why = "is NaN";
        return -1;
    }
    if (isinf(v) || fabs(v) > FLT_MAX) {
        *why = isinf(v) && errno == 0 && strpbrk(tok, "iI") ? "is infinite" : "is outside float32";
        return -1;
    }
    if (v != 0.0 && fabs(v) < FLT_TRUE_MIN) {
        *why = "is outside float32 (underflows to zero)";
        return -1;
    }
    *out = (float)v;
    return 0;
}

static int category_index(brt_pairs *p, const char *name)
{
    for (int i = 0; i < p->ncat; ++i)
        if (strcmp(p->names[i], name) == 0)
            return i;
    if (p->ncat >= BRT_PAIRS_MAX_CATEGORIES)
        return -1;
    snprintf(p->names[p->ncat], sizeof p->names[0], "%s", name);
    return p->ncat++;
}

int brt_pairs_parse(FILE *f, const char *name, brt_pairs *out, char *err, size_t errcap)
{
    memset(out, 0, sizeof *out);
    size_t cap = 0, lineno = 0, len = 0;
    char *line = NULL;
    int cat = -1, rc = 0;
    while (getline(&line, &len, f) != -1) {
        ++lineno;
        char *s = line + strspn(line, " \t\r\n");
        if (*s == '\0')
            continue;
        if (*s == '#') {
            char cname[64];
            if (sscanf(s, "# category %63s", cname) == 1) {
                cat = category_index(out, cname);
                if (cat < 0) {
                    snprintf(err, errcap, "%s:%zu: more than %d categories", name, lineno,
                             BRT_PAIRS_MAX_CATEGORIES);
                    rc = -1;
                    break;
                }
            }
            continue;
        }
        float v[BRT_PAIRS_FIELDS];
        int n = 0;
        const char *why = NULL;
        char *save = NULL;
        for (char *tok = strtok_r(s, " \t\r\n", &save); tok;
             tok = strtok_r(NULL, " \t\r\n", &save)) {
            if (n >= BRT_PAIRS_FIELDS) {
                snprintf(err, errcap, "%s:%zu: more than %d numbers ('%.32s' is field %d)", name,
                         lineno, BRT_PAIRS_FIELDS, tok, n + 1);
                rc = -1;
                break;
            }
            if (parse_value(tok, &v[n], &why) != 0) {
                snprintf(err, errcap, "%s:%zu: field %d (%s): '%.32s' %s", name, lineno, n + 1,
                         brt_pairs_field_names[n], tok, why);
                rc = -1;
                break;
            }
            ++n;
        }
        if (rc)
            break;
        if (n < BRT_PAIRS_FIELDS) {
            snprintf(err, errcap, "%s:%zu: %d numbers, %d expected (field %d, %s, is missing)",
                     name, lineno, n, BRT_PAIRS_FIELDS, n + 1, brt_pairs_field_names[n]);
            rc = -1;
            break;
        }
        if (v[3] == 0.0f && v[4] == 0.0f && v[5] == 0.0f) {
            snprintf(err, errcap, "%s:%zu: fields 4-6 (dx dy dz): the ray direction is zero", name,
                     lineno);
            rc = -1;
            break;
        }
        if (!(v[6] <= v[7])) {
            snprintf(err, errcap, "%s:%zu: field 7 (tmin) %g is greater than field 8 (tmax) %g",
                     name, lineno, (double)v[6], (double)v[7]);
            rc = -1;
            break;
        }
        for (int i = 0; i < 4 && !rc; ++i) {
            if (v[11 + 4 * i] < 0.0f) {
                snprintf(err, errcap, "%s:%zu: field %d (r%d): the radius %g is negative", name,
                         lineno, 12 + 4 * i, i, (double)v[11 + 4 * i]);
                rc = -1;
            }
        }
        if (rc)
            break;
        if (cat < 0)
            cat = category_index(out, "uncategorized");
        if (grow(out, &cap) != 0) {
            snprintf(err, errcap, "%s:%zu: out of memory", name, lineno);
            rc = -1;
            break;
        }
        brt_ray *r = &out->rays[out->count];
        *r = (brt_ray){v[0], v[1], v[2], v[6], v[3], v[4], v[5], v[7]};
        brt_curve *c = &out->curves[out->count];
        for (int i = 0; i < 4; ++i)
            for (int k = 0; k < 4; ++k)
                c->cp[i][k] = v[8 + 4 * i + k];
        out->category[out->count] = cat;
        out->line[out->count] = lineno;
        ++out->count;
    }
    free(line);
    if (!rc && ferror(f)) {
        snprintf(err, errcap, "%s:%zu: read error", name, lineno);
        rc = -1;
    }
    if (!rc && out->count == 0) {
        snprintf(err, errcap, "%s: no pairs", name);
        rc = -1;
    }
    if (rc)
        brt_pairs_free(out);
    return rc;
}

int brt_pairs_read(const char *path, brt_pairs *out, char *err, size_t errcap)
{
    memset(out, 0, sizeof *out);
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errcap, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    int rc = brt_pairs_parse(f, path, out, err, errcap);
    fclose(f);
    return rc;
}
