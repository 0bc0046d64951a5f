/* test_cache.c - the disk cache's entries prove themselves: an entry damaged in its payload or
 * its header, cut short, or of the older format is never handed to the driver. The context is
 * built from source, the entry is written again and loads cleanly, and every method gives the
 * same bits as from the good entry. */
#include <sys/stat.h>
#include <unistd.h>

#include "bezierrt.h"
#include "test_common.h"

/* The entry's layout, as host/program.c writes it: the magic with its NUL, then the key, the
 * payload's length and its CRC-64, each a native-endian uint64, then the payload. */
#define ENTRY_MAGIC "BRTCACHE2"
#define AT_KEY (sizeof ENTRY_MAGIC)
#define AT_LEN (AT_KEY + 8)
#define AT_CRC (AT_LEN + 8)
#define HEADER (AT_CRC + 8)

/* CRC-64/XZ, bit by bit: the test's own oracle for the header's field (checked against the
 * standard check value in test_crc_oracle). */
static uint64_t crc64_xz(const unsigned char *p, size_t n)
{
    uint64_t c = ~0ull;
    for (size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int b = 0; b < 8; ++b)
            c = (c >> 1) ^ (0xc96c5795d7870f42ull & (0 - (c & 1)));
    }
    return ~c;
}

static void test_crc_oracle(void **state)
{
    (void)state;
    assert_true(crc64_xz((const unsigned char *)"123456789", 9) == 0x995dc9bbdf1939faull);
}

typedef struct bytes {
    unsigned char *p;
    size_t n;
} bytes;

static bytes read_all(const char *file)
{
    bytes b = {NULL, 0};
    FILE *f = fopen(file, "rb");
    assert_non_null(f);
    assert_int_equal(fseek(f, 0, SEEK_END), 0);
    const long n = ftell(f);
    assert_true(n >= 0);
    rewind(f);
    b.n = (size_t)n;
    b.p = malloc(b.n ? b.n : 1);
    assert_non_null(b.p);
    assert_int_equal(fread(b.p, 1, b.n, f), b.n);
    fclose(f);
    return b;
}

static void write_all(const char *file, const unsigned char *p, size_t n)
{
    FILE *f = fopen(file, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(p, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

static uint64_t get_u64(const unsigned char *p)
{
    uint64_t v;
    memcpy(&v, p, sizeof v);
    return v;
}

static void put_u64(unsigned char *p, uint64_t v)
{
    memcpy(p, &v, sizeof v);
}

/* Fails unless `e` is a whole entry: our magic, a length that is the payload's, the payload's
 * CRC-64. */
static void assert_valid_entry(const bytes *e)
{
    assert_true(e->n > HEADER);
    assert_memory_equal(e->p, ENTRY_MAGIC, sizeof ENTRY_MAGIC);
    assert_true(get_u64(e->p + AT_LEN) == e->n - HEADER);
    assert_true(get_u64(e->p + AT_CRC) == crc64_xz(e->p + HEADER, e->n - HEADER));
}

/* Every method's answers on the stored pairs: the distance methods' hits, then phantom's
 * surface hits without their padding. */
typedef struct answers {
    brt_pair_hit *dist[BRT_METHOD_COUNT];
    brt_surface_hit *surf;
} answers;

static brt_pairs pairs;

static answers run_all(brt_context *ctx)
{
    answers a = {{NULL}, NULL};
    const uint32_t n = (uint32_t)pairs.count;
    for (int m = 0; m < BRT_METHOD_COUNT; ++m) {
        if (brt_method_semantics((brt_method)m) == BRT_SEMANTICS_SURFACE) {
            a.surf = calloc(n, sizeof *a.surf);
            assert_int_equal(brt_intersect_pairs_surface(ctx, (brt_method)m, BRT_CAPS_SPHERE,
                                                         pairs.rays, pairs.curves, a.surf, n, NULL),
                             BRT_OK);
            for (uint32_t i = 0; i < n; ++i)
                a.surf[i].pad = 0;
        } else {
            a.dist[m] = calloc(n, sizeof *a.dist[m]);
            assert_int_equal(brt_intersect_pairs(ctx, (brt_method)m, pairs.rays, pairs.curves,
                                                 a.dist[m], n, NULL),
                             BRT_OK);
        }
    }
    return a;
}

static void assert_same_answers(const answers *a, const answers *b)
{
    for (int m = 0; m < BRT_METHOD_COUNT; ++m)
        if (a->dist[m])
            assert_memory_equal(a->dist[m], b->dist[m], pairs.count * sizeof *a->dist[m]);
    assert_memory_equal(a->surf, b->surf, pairs.count * sizeof *a->surf);
}

static void free_answers(answers *a)
{
    for (int m = 0; m < BRT_METHOD_COUNT; ++m)
        free(a->dist[m]);
    free(a->surf);
}

/* Creates a context on the cache in $BRT_CACHE_DIR; fails unless it came from the cache as
 * `from_cache` says and gives the answers `want`. */
static void create_and_compare(int from_cache, const answers *want)
{
    brt_context_desc d = {NULL, NULL, NULL, "-DBRT_TEST_CACHE_ENTRY=34"};
    brt_context *ctx = NULL;
    assert_int_equal(brt_context_create(&d, &ctx), BRT_OK);
    brt_context_info info;
    assert_int_equal(brt_context_get_info(ctx, &info), BRT_OK);
    assert_int_equal(info.from_cache, from_cache);
    answers got = run_all(ctx);
    assert_same_answers(want, &got);
    free_answers(&got);
    brt_context_release(ctx);
}

/* The one entry in dir, into file. */
static void only_entry(const char *dir, char *file, size_t cap)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "ls %s/*.bin 2>/dev/null", dir);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    int n = 0;
    char line[1100];
    while (fgets(line, sizeof line, p)) {
        if (n++ == 0) {
            line[strcspn(line, "\n")] = '\0';
            snprintf(file, cap, "%s", line);
        }
    }
    pclose(p);
    assert_int_equal(n, 1);
}

/* The ways an entry is damaged. Offsets are from the start of the file; "the middle" is half its
 * size. */
enum damage {
    OVERWRITE_AT_100,   /* 8 bytes of payload at offset 100 */
    OVERWRITE_MIDDLE,   /* 8 bytes at the middle */
    OVERWRITE_LAST_8,   /* the last 8 bytes */
    FLIP_ONE_BIT,       /* one bit of the payload's first byte */
    ZERO_64K_MIDDLE,    /* 64 KiB of zeros centred on the middle */
    TRUNCATE_PAYLOAD,   /* the file cut to the middle */
    TRUNCATE_LAST_BYTE, /* the payload's last byte cut off */
    HEADER_ONLY,        /* the header with no payload */
    HALF_HEADER,        /* cut inside the header */
    EMPTY_FILE,         /* no bytes at all */
    TRAILING_BYTES,     /* 16 bytes appended after the payload */
    LENGTH_SHORT,       /* the length field one less than the payload */
    LENGTH_LONG,        /* the length field one more */
    LENGTH_HUGE,        /* the length field 2^63 */
    CRC_FIELD,          /* the checksum field itself changed */
    OLD_MAGIC,          /* the former format's magic, BRTCACHE1 */
    DAMAGE_COUNT
};

static const char *const damage_names[DAMAGE_COUNT] = {
    [OVERWRITE_AT_100] = "8 bytes at offset 100",
    [OVERWRITE_MIDDLE] = "8 bytes at the middle",
    [OVERWRITE_LAST_8] = "the last 8 bytes",
    [FLIP_ONE_BIT] = "one bit of the payload's first byte",
    [ZERO_64K_MIDDLE] = "64 KiB zeroed at the middle",
    [TRUNCATE_PAYLOAD] = "the payload truncated at the middle",
    [TRUNCATE_LAST_BYTE] = "the payload's last byte cut",
    [HEADER_ONLY] = "the header alone",
    [HALF_HEADER] = "half the header",
    [EMPTY_FILE] = "an empty file",
    [TRAILING_BYTES] = "16 trailing bytes",
    [LENGTH_SHORT] = "the length field one short",
    [LENGTH_LONG] = "the length field one long",
    [LENGTH_HUGE] = "the length field 2^63",
    [CRC_FIELD] = "the checksum field",
    [OLD_MAGIC] = "the former magic BRTCACHE1",
};

/* The damaged copy of the good entry `e` (which it leaves alone); *n its length. */
static unsigned char *damage(const bytes *e, enum damage how, size_t *n)
{
    unsigned char *p = malloc(e->n + 16);
    assert_non_null(p);
    memcpy(p, e->p, e->n);
    *n = e->n;
    const size_t mid = e->n / 2;
    static const unsigned char junk[8] = {0xde, 0xad, 0xbe, 0xef, 0x01, 0x23, 0x45, 0x67};
    switch (how) {
    case OVERWRITE_AT_100:
        memcpy(p + 100, junk, 8);
        break;
    case OVERWRITE_MIDDLE:
        memcpy(p + mid, junk, 8);
        break;
    case OVERWRITE_LAST_8:
        memcpy(p + e->n - 8, junk, 8);
        break;
    case FLIP_ONE_BIT:
        p[HEADER] ^= 0x10;
        break;
    case ZERO_64K_MIDDLE:
        assert_true(e->n > HEADER + 65536 + 2);
        memset(p + mid - 32768, 0, 65536);
        break;
    case TRUNCATE_PAYLOAD:
        *n = mid;
        break;
    case TRUNCATE_LAST_BYTE:
        *n = e->n - 1;
        break;
    case HEADER_ONLY:
        *n = HEADER;
        break;
    case HALF_HEADER:
        *n = HEADER / 2;
        break;
    case EMPTY_FILE:
        *n = 0;
        break;
    case TRAILING_BYTES:
        memset(p + e->n, 0x5a, 16);
        *n = e->n + 16;
        break;
    case LENGTH_SHORT:
        put_u64(p + AT_LEN, e->n - HEADER - 1);
        break;
    case LENGTH_LONG:
        put_u64(p + AT_LEN, e->n - HEADER + 1);
        break;
    case LENGTH_HUGE:
        put_u64(p + AT_LEN, 1ull << 63);
        break;
    case CRC_FIELD:
        p[AT_CRC + 3] ^= 0x01;
        break;
    case OLD_MAGIC:
        memcpy(p, "BRTCACHE1", sizeof ENTRY_MAGIC);
        break;
    case DAMAGE_COUNT:
        break;
    }
    /* Whatever the damage, the bytes are not the good entry's. */
    assert_true(*n != e->n || memcmp(p, e->p, e->n) != 0);
    return p;
}

/* A good entry, then each damage in turn: the next context is built from source (not from the
 * cache), rewrites the entry as a whole one, gives the good entry's answers, and the context
 * after it loads the rewritten entry from the cache. */
static void test_damaged_entries_are_rebuilt(void **state)
{
    (void)state;
    char dir[] = "/tmp/brt-cache34-XXXXXX";
    assert_non_null(mkdtemp(dir));
    const char *old = getenv("BRT_CACHE_DIR");
    char *saved = old ? strdup(old) : NULL;
    assert_int_equal(setenv("BRT_CACHE_DIR", dir, 1), 0);
    assert_int_equal(test_load_pairs(&pairs), 0);

    brt_context_desc d = {NULL, NULL, NULL, "-DBRT_TEST_CACHE_ENTRY=34"};
    brt_context *ctx = NULL;
    assert_int_equal(brt_context_create(&d, &ctx), BRT_OK);
    brt_context_info info;
    brt_context_get_info(ctx, &info);
    assert_int_equal(info.from_cache, 0);
    answers want = run_all(ctx);
    brt_context_release(ctx);
    char file[1100] = "";
    only_entry(dir, file, sizeof file);
    bytes good = read_all(file);
    assert_valid_entry(&good);
    print_message("entry %s: %zu bytes, payload %zu\n", file, good.n, good.n - HEADER);
    create_and_compare(1, &want); /* the good entry loads */

    for (int k = 0; k < DAMAGE_COUNT; ++k) {
        size_t n = 0;
        unsigned char *bad = damage(&good, (enum damage)k, &n);
        write_all(file, bad, n);
        print_message("  %s (%zu bytes)\n", damage_names[k], n);
        create_and_compare(0, &want); /* refused before the driver saw it, rebuilt */
        char again[1100];
        only_entry(dir, again, sizeof again);
        assert_string_equal(again, file);
        bytes e = read_all(file);
        assert_valid_entry(&e);
        assert_true(e.n != n || memcmp(e.p, bad, n) != 0); /* written again */
        create_and_compare(1, &want);                      /* and it loads */
        free(e.p);
        free(bad);
    }
    /* No temporary file is left behind. */
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "test $(ls -A %s | wc -l) -eq 1", dir);
    assert_int_equal(system(cmd), 0);

    free(good.p);
    free_answers(&want);
    brt_pairs_free(&pairs);
    if (saved)
        setenv("BRT_CACHE_DIR", saved, 1);
    else
        unsetenv("BRT_CACHE_DIR");
    free(saved);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_oracle),
        cmocka_unit_test(test_damaged_entries_are_rebuilt),
    };
    return cmocka_run_group_tests_name("cache", tests, NULL, NULL);
}
