/* alloc.c - the host build's large arrays. A page the kernel has not yet mapped costs a fault at
 * its first touch, and on some machines (virtual ones above all) that fault costs more than
 * writing the page: the build writes hundreds of megabytes of fresh arrays for a large scene. So
 * an array of 2 MiB or more is aligned to 2 MiB and offered the kernel's transparent huge pages
 * (where the system allows them: Linux's "madvise" setting), one fault for 512 pages. Either
 * way the memory is freed with free(). */
#define _DEFAULT_SOURCE /* madvise */
#include <stdlib.h>
#include <sys/mman.h>

#include "internal.h"

#define BIG (2u << 20)

void *brt__alloc_big(size_t bytes)
{
#ifdef MADV_HUGEPAGE
    if (bytes >= BIG) {
        void *p = NULL;
        if (posix_memalign(&p, BIG, bytes) != 0)
            return NULL;
        (void)madvise(p, bytes & ~(size_t)(BIG - 1), MADV_HUGEPAGE); /* advice only */
        return p;
    }
#endif
    return malloc(bytes);
}
