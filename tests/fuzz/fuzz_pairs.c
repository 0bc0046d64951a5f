/* fuzz_pairs.c - libFuzzer harness for the pairs reader (support/pairs_io.c). */
#include <stdint.h>
#include <stdio.h>

#include "pairs_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0)
        return 0;
    FILE *f = fmemopen((void *)data, size, "r");
    if (!f)
        return 0;
    brt_pairs p;
    char err[512];
    if (brt_pairs_parse(f, "fuzz", &p, err, sizeof err) == 0)
        brt_pairs_free(&p);
    fclose(f);
    return 0;
}
