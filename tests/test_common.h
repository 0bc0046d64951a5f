/* test_common.h - helpers shared by the cmocka tests: the context setup, the test data location,
 * reading the pairs file, the seed and a small generator. These are static inline functions, so
 * they need no object file; larger shared helpers live in the sources of tests/ that are not
 * tests (tests/bvh_common.c), which the Makefile links into every test. */
#ifndef BRT_TEST_COMMON_H
#define BRT_TEST_COMMON_H

#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h> /* cmocka 1.1 needs the four headers above first */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bezierrt.h"
#include "pairs_io.h"

/* cmocka group setup and teardown: one default context per test file. A missing device fails
 * every test of the file (make deps installs PoCL, so that is a broken set-up, not a skip). */
static inline int test_context_setup(void **state)
{
    brt_context *ctx = NULL;
    if (brt_context_create(NULL, &ctx) != BRT_OK) {
        print_error("no OpenCL device: %s\n", brt_last_error(NULL));
        return -1;
    }
    *state = ctx;
    return 0;
}

static inline int test_context_teardown(void **state)
{
    brt_context_release(*state);
    return 0;
}

/* The test data kept in tests/data: pairs.txt, pairs.expected ($BRT_TESTDATA overrides). */
static inline const char *test_data_path(const char *file, char *buf, size_t cap)
{
    const char *dir = getenv("BRT_TESTDATA");
    snprintf(buf, cap, "%s/%s", dir && *dir ? dir : BRT_SOURCE_ROOT "/tests/data", file);
    return buf;
}

static inline int test_load_pairs(brt_pairs *p)
{
    char path[1024], err[512];
    test_data_path("pairs.txt", path, sizeof path);
    if (brt_pairs_read(path, p, err, sizeof err) != 0) {
        print_error("%s\n", err);
        return -1;
    }
    return 0;
}

/* BRT_TEST_SEED replays a run; the seed is printed so a failure can be replayed. */
static inline unsigned long test_seed(unsigned long fallback)
{
    const char *s = getenv("BRT_TEST_SEED");
    unsigned long seed = s && *s ? strtoul(s, NULL, 0) : fallback;
    print_message("seed = %lu (set BRT_TEST_SEED to replay)\n", seed);
    return seed;
}

/* xorshift64*: a small deterministic generator. */
static inline double test_rand(unsigned long long *st)
{
    *st ^= *st >> 12;
    *st ^= *st << 25;
    *st ^= *st >> 27;
    return (double)((*st * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

#endif
