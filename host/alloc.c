/* alloc.c - the host build's large arrays. A page the kernel has not yet mapped costs a fault at
 * its first touch, and on some machines (virtual ones above all) that fault costs more than
 * writing the page: the build writes hundreds of megabytes of fresh arrays for a large scene. So
 * an array of 2 MiB or more is aligned to 2 MiB (C11's aligned_alloc, its size rounded up to a
 * whole number of 2 MiB; the pages never touched cost nothing) and offered the kernel's
 * transparent huge pages (where the system allows them: Linux's "madvise" setting), one fault
 * for 512 pages. Either way the memory is an allocation that realloc and free take. */
#define _DEFAULT_SOURCE /* madvise */
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>

#include "internal.h"

#define BIG ((size_t)2 << 20)

void *brt__alloc_big(size_t bytes)
{
#ifdef MADV_HUGEPAGE
    if (bytes >= BIG && bytes <= SIZE_MAX - BIG) {
        const size_t whole = (bytes + BIG - 1) & ~(BIG - 1);
        void *p = aligned_alloc(BIG, whole);
        if (p)
            (void)madvise(p, whole, MADV_HUGEPAGE); /* advice only */
        return p;
    }
#endif
    return malloc(bytes);
}
