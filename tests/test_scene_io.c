/* test_scene_io.c - the scene format and the cyHair reader: round trips, the Catmull-Rom
 * conversion, and refusals that name the file, the line or offset, and the field. Host only. */
#include <float.h>
#include <math.h>
#include <unistd.h>

#include "scene_io.h"
#include "test_common.h"

static char tmpdir[] = "/tmp/brt-scene-io-XXXXXX";

static int setup(void **state)
{
    (void)state;
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf %s", tmpdir);
    return system(cmd) == 0 ? 0 : -1;
}

static const char *path_of(const char *name, char *buf, size_t cap)
{
    snprintf(buf, cap, "%s/%s", tmpdir, name);
    return buf;
}

static void write_file(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, n, f), n);
    fclose(f);
}

static void expect_text_error(const char *text, const char *needle)
{
    char path[512], err[512];
    path_of("bad.brs", path, sizeof path);
    write_file(path, text, strlen(text));
    brt_scene_data s;
    assert_int_equal(brt_scene_read(path, &s, err, sizeof err), -1);
    print_message("  %s\n", err);
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, needle));
    assert_null(s.curves);
}

static void test_catmull_rom_strands_are_c1_through_their_points(void **state)
{
    (void)state;
    brt_scene_data s;
    brt_scene_data_init(&s, "t");
    float p[5][4] = {{0, 0, 0, 0.1f}, {1, 0.5f, 0, 0.2f}, {2, 0, 1, 0.3f}, {3, 1, 1, 0.2f},
                     {4, 0, 0, 0.05f}};
    assert_int_equal(brt_scene_add_strand(&s, (const float (*)[4])p, 5), 0);
    assert_int_equal(brt_scene_add_strand(&s, (const float (*)[4])p, 1), -1); /* no segment */
    assert_int_equal(s.nseg, 4);
    assert_int_equal(s.nstrands, 1);
    for (int i = 0; i < 4; ++i) {
        for (int k = 0; k < 4; ++k) {
            assert_true(s.curves[i].cp[0][k] == p[i][k]);     /* through every point */
            assert_true(s.curves[i].cp[3][k] == p[i + 1][k]); /* tips kept */
        }
        if (i < 3)
            for (int k = 0; k < 3; ++k) /* equal tangents at the joint, as float32 computes them */
                assert_true(s.curves[i].cp[3][k] - s.curves[i].cp[2][k] ==
                            s.curves[i + 1].cp[1][k] - s.curves[i + 1].cp[0][k]);
        /* The radius linear along each segment: Bernstein thirds. */
        assert_true(fabsf(s.curves[i].cp[1][3] - (2 * p[i][3] + p[i + 1][3]) / 3) < 1e-7f);
    }
    assert_int_equal(s.ends[0], BRT_END_T0);
    assert_int_equal(s.ends[1], 0);
    assert_int_equal(s.ends[3], BRT_END_T1);
    brt_scene_data_free(&s);
}

/* The joint rule needs P3 - P2 of a segment and P1 - P0 of the next to be the same float32
 * vector. Random strands of every scale and place, crossing zero and binade edges, with long and
 * short steps: the tangents must match bit for bit at every joint, within a few ulps of the
 * Catmull-Rom tangent. */
static void test_catmull_rom_joints_are_bit_exact(void **state)
{
    (void)state;
    unsigned long long st = test_seed(34) | 1;
    brt_scene_data s;
    brt_scene_data_init(&s, "t");
    enum { STRANDS = 4000, N = 9 };
    for (int k = 0; k < STRANDS; ++k) {
        float p[N][4];
        const double scale = ldexp(1.0, (int)(test_rand(&st) * 40) - 20);
        const double step = scale * ldexp(1.0, -(int)(test_rand(&st) * 12));
        double x[3];
        for (int a = 0; a < 3; ++a)
            x[a] = (k % 4 == 0) ? 0.0 : (test_rand(&st) - 0.5) * 4 * scale;
        for (int i = 0; i < N; ++i) {
            for (int a = 0; a < 3; ++a) {
                p[i][a] = (float)x[a];
                x[a] += (test_rand(&st) - 0.5) * step;
            }
            p[i][3] = (float)(0.01 * step);
        }
        assert_int_equal(brt_scene_add_strand(&s, (const float (*)[4])p, N), 0);
    }
    size_t joints = 0, moved = 0;
    for (size_t i = 0; i + 1 < s.nseg; ++i) {
        if (s.ends[i] & BRT_END_T1)
            continue; /* a strand's last segment */
        ++joints;
        const brt_curve *l = &s.curves[i], *r = &s.curves[i + 1];
        for (int a = 0; a < 3; ++a) {
            const float tl = l->cp[3][a] - l->cp[2][a], tr = r->cp[1][a] - r->cp[0][a];
            assert_true(l->cp[3][a] == r->cp[0][a]);
            assert_true(tl == tr);
            /* Within a few ulps of the rounded Catmull-Rom tangent of the points around it. */
            const float h = (r->cp[3][a] - l->cp[0][a]) / 6.0f;
            const float tol = 8 * FLT_EPSILON * (fabsf(r->cp[0][a]) + fabsf(h));
            assert_true(fabsf(tl - h) <= tol);
            moved += tl != h;
        }
    }
    print_message("%zu joints, equal tangents at all; %zu coordinates moved from the rounded "
                  "tangent\n", joints, moved);
    assert_int_equal(joints, (size_t)STRANDS * (N - 2));
    brt_scene_data_free(&s);
}

static void test_text_round_trip(void **state)
{
    (void)state;
    brt_scene_data s, r;
    brt_scene_data_init(&s, "round trip");
    unsigned long long st = 99;
    for (int k = 0; k < 5; ++k) {
        float p[7][4];
        for (int i = 0; i < 7; ++i)
            for (int j = 0; j < 4; ++j)
                p[i][j] = (float)(j == 3 ? 0.01 * test_rand(&st) : 10 * test_rand(&st) - 5);
        assert_int_equal(brt_scene_add_strand(&s, (const float (*)[4])p, 2 + (size_t)k), 0);
    }
    s.has_camera = 1;
    s.eye[2] = 5, s.up[1] = 1, s.fov_y = 33.5f;
    brt_scene_data_finish(&s);
    char path[512], err[512];
    path_of("rt.brs", path, sizeof path);
    assert_int_equal(brt_scene_write(path, &s, err, sizeof err), 0);
    assert_int_equal(brt_scene_read(path, &r, err, sizeof err), 0);
    assert_string_equal(r.name, "round trip");
    assert_int_equal(r.nseg, s.nseg);
    assert_int_equal(r.nstrands, s.nstrands);
    assert_memory_equal(r.curves, s.curves, s.nseg * sizeof *s.curves);
    assert_memory_equal(r.ends, s.ends, s.nseg);
    assert_true(r.has_camera && r.eye[2] == 5 && r.fov_y == 33.5f);
    brt_scene_data_free(&s);
    brt_scene_data_free(&r);
}

static void test_text_refusals(void **state)
{
    (void)state;
    expect_text_error("hello\n", ":1: not a bezierrt scene");
    expect_text_error("bezierrt-scene 2\n", ":1: scene format version 2");
    expect_text_error("bezierrt-scene 1\nstrand 1\n0 0 0 1\n1 0 0 1\n2 0 0 1\n3 0 0\n",
                      ":6: 3 numbers, 4 expected (field r is missing)");
    expect_text_error("bezierrt-scene 1\nstrand 1\n0 0 0 1\n1 0 0 1\n2 0 0 1\n",
                      ":5: the strand of line 2 ends after 3 of 4 control points");
    expect_text_error("bezierrt-scene 1\nstrand 1\n0 0 0 1\n1 nan 0 1\n2 0 0 1\n3 0 0 1\n",
                      ":4: field y: 'nan' is NaN");
    expect_text_error("bezierrt-scene 1\nstrand 1\n0 0 0 1\n1 0 0 1\n2 0 1e39 1\n3 0 0 1\n",
                      ":5: field z: '1e39' is not a finite float32");
    expect_text_error("bezierrt-scene 1\nstrand 1\n0 0 0 1\n1 0 0 -1\n2 0 0 1\n3 0 0 1\n",
                      ":4: field r: the radius -1 is negative");
    expect_text_error("bezierrt-scene 1\nstrand zero\n", ":2: field segments");
    expect_text_error("bezierrt-scene 1\nstrand 0\n", ":2: field segments: 0, expected 1..100000");
    expect_text_error("bezierrt-scene 1\ncamera 0 0 5 0 0 0 0 1 0\n",
                      ":2: 9 numbers, 10 expected (field fov is missing)");
    expect_text_error("bezierrt-scene 1\ncamera 0 0 5 0 0 0 0 1 0 190\n",
                      ":2: field fov: 190 degrees");
    expect_text_error("bezierrt-scene 1\nlight 1 2 3\n", ":2: unknown keyword 'light'");
    expect_text_error("bezierrt-scene 1\n# nothing\n", "no strand");
    char err[512];
    brt_scene_data s;
    assert_int_equal(brt_scene_read("/nonexistent/x.brs", &s, err, sizeof err), -1);
    assert_non_null(strstr(err, "/nonexistent/x.brs: cannot open"));
}

/* A cyHair file: 128-byte header, then segments (uint16 per strand), points (3 floats each),
 * thickness (1 float each), as its bit field says. */
static size_t make_hair(unsigned char *buf, int with_segments, int with_thickness)
{
    static const uint16_t segs[2] = {2, 3};
    const uint32_t nhair = 2, npts = with_segments ? 7 : 6;
    const uint32_t bits = 2u | (with_segments ? 1u : 0) | (with_thickness ? 4u : 0);
    const uint32_t dseg = 2;
    const float dthick = 0.02f;
    memset(buf, 0, 128);
    memcpy(buf, "HAIR", 4);
    memcpy(buf + 4, &nhair, 4);
    memcpy(buf + 8, &npts, 4);
    memcpy(buf + 12, &bits, 4);
    memcpy(buf + 16, &dseg, 4);
    memcpy(buf + 20, &dthick, 4);
    size_t off = 128;
    if (with_segments) {
        memcpy(buf + off, segs, sizeof segs);
        off += sizeof segs;
    }
    for (uint32_t i = 0; i < npts; ++i) {
        float p[3] = {(float)i, (float)(i % 2), 0.5f * (float)i};
        memcpy(buf + off, p, 12);
        off += 12;
    }
    for (uint32_t i = 0; with_thickness && i < npts; ++i) {
        float t = 0.01f * (float)(i + 1);
        memcpy(buf + off, &t, 4);
        off += 4;
    }
    return off;
}

static void test_cyhair_read(void **state)
{
    (void)state;
    unsigned char buf[512];
    char path[512], err[512];
    size_t n = make_hair(buf, 1, 1);
    write_file(path_of("a.hair", path, sizeof path), buf, n);
    brt_scene_data s;
    assert_int_equal(brt_scene_read(path, &s, err, sizeof err), 0);
    assert_int_equal(s.nstrands, 2);
    assert_int_equal(s.nseg, 5); /* 2 + 3 */
    /* The first strand passes through points 0, 1, 2; the second starts at point 3. */
    assert_true(s.curves[0].cp[0][0] == 0 && s.curves[1].cp[3][0] == 2);
    assert_true(s.curves[2].cp[0][0] == 3 && s.curves[4].cp[3][0] == 6);
    assert_true(fabsf(s.curves[0].cp[0][3] - 0.005f) < 1e-8f); /* radius = thickness / 2 */
    assert_true(s.ends[0] == BRT_END_T0 && s.ends[1] == BRT_END_T1 && s.ends[3] == 0);
    assert_true(s.has_camera); /* a default camera framing the box */
    brt_scene_data_free(&s);

    n = make_hair(buf, 0, 0); /* d_segments and d_thickness instead of arrays */
    write_file(path, buf, n);
    assert_int_equal(brt_scene_read(path, &s, err, sizeof err), 0);
    assert_int_equal(s.nseg, 4);
    assert_true(fabsf(s.curves[0].cp[0][3] - 0.01f) < 1e-8f);
    brt_scene_data_free(&s);
}

static void expect_hair_error(const unsigned char *buf, size_t n, const char *needle)
{
    char path[512], err[512];
    write_file(path_of("bad.hair", path, sizeof path), buf, n);
    brt_scene_data s;
    assert_int_equal(brt_scene_read(path, &s, err, sizeof err), -1);
    print_message("  %s\n", err);
    assert_non_null(strstr(err, needle));
    assert_null(s.curves);
}

static void test_cyhair_refusals(void **state)
{
    (void)state;
    unsigned char buf[512];
    const size_t n = make_hair(buf, 1, 1);
    expect_hair_error(buf, 60, "offset 0: header: truncated");
    expect_hair_error(buf, 129, "offset 128: segments array: truncated");
    expect_hair_error(buf, 140, "offset 132: points array: truncated");
    expect_hair_error(buf, n - 3, "thickness array: truncated");
    unsigned char bad[512];
    memcpy(bad, buf, n);
    uint32_t npts = 9;
    memcpy(bad + 8, &npts, 4);
    /* The header promises 9 points: the arrays no longer fit the file. */
    expect_hair_error(bad, n, "thickness array: truncated (36 bytes expected");
    /* With room for 9, the segments array (2 + 3 segments = 7 points) contradicts it. */
    memset(bad + n, 0, 2 * 16);
    expect_hair_error(bad, n + 2 * 16,
                      "the strands have 7 points, the header's point_count (offset 8) is 9");
    memcpy(bad, buf, n);
    float nanv = NAN;
    memcpy(bad + 132 + 12 * 4 + 4, &nanv, 4);
    expect_hair_error(bad, n, "offset 184: points array: point 4 coordinate y is NaN");
    memcpy(bad, buf, n);
    uint32_t bits = 1; /* no points */
    memcpy(bad + 12, &bits, 4);
    expect_hair_error(bad, n, "offset 12: arrays: no point array");
    memcpy(bad, buf, n);
    float neg = -1;
    memcpy(bad + 132 + 7 * 12 + 8, &neg, 4);
    expect_hair_error(bad, n, "thickness array: value 2 is -1");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_catmull_rom_strands_are_c1_through_their_points),
        cmocka_unit_test(test_catmull_rom_joints_are_bit_exact),
        cmocka_unit_test(test_text_round_trip),
        cmocka_unit_test(test_text_refusals),
        cmocka_unit_test(test_cyhair_read),
        cmocka_unit_test(test_cyhair_refusals),
    };
    return cmocka_run_group_tests_name("scene_io", tests, setup, teardown);
}
