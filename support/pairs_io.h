/* pairs_io.h - reader of the ray/segment pairs format, shared by clbench and the tests. One pair
 * a line: 24 float32 numbers, `ox oy oz dx dy dz tmin tmax` and four control points `x y z r`;
 * a `# category NAME` line starts a category, other `#` lines and blank lines are ignored
 * (docs/benchmarking.md, "The pairs file"; tests/data/pairs.txt is an instance). */
#ifndef BRT_PAIRS_IO_H
#define BRT_PAIRS_IO_H

#include <stddef.h>
#include <stdio.h>

#include "bezierrt_types.h"

#define BRT_PAIRS_FIELDS 24
#define BRT_PAIRS_MAX_CATEGORIES 64

typedef struct brt_pairs {
    size_t count;
    brt_ray *rays;
    brt_curve *curves;
    int *category;   /* index into names, per pair */
    size_t *line;    /* source line, per pair */
    int ncat;
    char names[BRT_PAIRS_MAX_CATEGORIES][64];
} brt_pairs;

/* Reads `path`. On error returns -1 and writes "PATH:LINE: ..." (naming the field) into err;
 * *out is then empty. Pairs before any `# category` line go to category "uncategorized". */
int brt_pairs_read(const char *path, brt_pairs *out, char *err, size_t errcap);

/* The same from an open stream; `name` is used in messages. */
int brt_pairs_parse(FILE *f, const char *name, brt_pairs *out, char *err, size_t errcap);

void brt_pairs_free(brt_pairs *p);

/* The field names, in file order: "ox", ..., "r3". */
extern const char *const brt_pairs_field_names[BRT_PAIRS_FIELDS];

#endif
