/* atomic_file.h - clbench's output files: written under a temporary name beside the target and
 * renamed when complete, so that a failed run never leaves a partial file nor touches the one
 * that was there. */
#ifndef BRT_BENCH_ATOMIC_FILE_H
#define BRT_BENCH_ATOMIC_FILE_H

#include <stddef.h>
#include <stdio.h>

/* Opens "<path>.tmp.<pid>" (its name into tmp[cap]) for writing; NULL after a message. */
FILE *brt_bench_open_atomic(const char *path, char *tmp, size_t cap);

/* Closes f and renames tmp to path: 0, or -1 after a message, tmp removed. */
int brt_bench_close_atomic(FILE *f, const char *tmp, const char *path);

#endif
