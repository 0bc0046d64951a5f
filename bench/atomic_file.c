/* atomic_file.c - see atomic_file.h. */
#include <errno.h>
#include <string.h>
#include <unistd.h>

#include "atomic_file.h"

FILE *brt_bench_open_atomic(const char *path, char *tmp, size_t cap)
{
    if (snprintf(tmp, cap, "%s.tmp.%ld", path, (long)getpid()) >= (int)cap) {
        fprintf(stderr, "clbench: %s: path too long\n", path);
        return NULL;
    }
    FILE *f = fopen(tmp, "w");
    if (!f)
        fprintf(stderr, "clbench: %s: cannot write: %s\n", path, strerror(errno));
    return f;
}

int brt_bench_close_atomic(FILE *f, const char *tmp, const char *path)
{
    int bad = ferror(f);
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, path) != 0) {
        fprintf(stderr, "clbench: %s: write failed: %s\n", path, strerror(errno));
        remove(tmp);
        return -1;
    }
    return 0;
}
