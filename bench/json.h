/* json.h - the two JSON writers clbench's outputs need. */
#ifndef BRT_BENCH_JSON_H
#define BRT_BENCH_JSON_H

#include <stdio.h>

/* s as a JSON string, quotes and escapes included. */
void brt_bench_json_string(FILE *f, const char *s);

/* `, "key": v`, or `, "key": null` when v is not finite (JSON has no NaN or infinity). */
void brt_bench_json_number(FILE *f, const char *key, double v);

#endif
