/* test_pairs_io.c - the pairs reader refuses bad input with the file, line and field named.
 * Host only. */
#include "test_common.h"

#define GOOD "0 0 -5 0 0 1 0 1e30 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1\n"

/* Parses `text` as file "in.txt"; returns the reader's result and leaves its message in err. */
static int parse(const char *text, brt_pairs *p, char *err, size_t cap)
{
    FILE *f = fmemopen((void *)text, strlen(text), "r");
    assert_non_null(f);
    err[0] = '\0';
    int rc = brt_pairs_parse(f, "in.txt", p, err, cap);
    fclose(f);
    return rc;
}

static void expect_error(const char *text, const char *needle1, const char *needle2)
{
    brt_pairs p;
    char err[512];
    assert_int_equal(parse(text, &p, err, sizeof err), -1);
    print_message("  %s\n", err);
    assert_non_null(strstr(err, needle1));
    if (needle2)
        assert_non_null(strstr(err, needle2));
    assert_int_equal(p.count, 0);
    assert_null(p.rays);
}

static void test_reads_categories_and_lines(void **state)
{
    (void)state;
    brt_pairs p;
    char err[512];
    const char *text = "# a comment\n\n# category alpha\n" GOOD GOOD "# category beta\n" GOOD;
    assert_int_equal(parse(text, &p, err, sizeof err), 0);
    assert_int_equal(p.count, 3);
    assert_int_equal(p.ncat, 2);
    assert_string_equal(p.names[0], "alpha");
    assert_string_equal(p.names[1], "beta");
    assert_int_equal(p.category[2], 1);
    assert_int_equal(p.line[0], 4);
    assert_int_equal(p.line[2], 7);
    assert_true(p.rays[0].org_z == -5.0f && p.rays[0].tmax == 1e30f);
    assert_true(p.curves[0].cp[3][0] == 1.0f && p.curves[0].cp[3][3] == 0.1f);
    brt_pairs_free(&p);
}

static void test_uncategorized_default(void **state)
{
    (void)state;
    brt_pairs p;
    char err[512];
    assert_int_equal(parse(GOOD, &p, err, sizeof err), 0);
    assert_string_equal(p.names[0], "uncategorized");
    brt_pairs_free(&p);
}

static void test_too_few_numbers(void **state)
{
    (void)state;
    expect_error("# category x\n" GOOD "0 0 -5 0 0 1 0 1\n",
                 "in.txt:3:", "field 9, p0x, is missing");
}

static void test_too_many_numbers(void **state)
{
    (void)state;
    expect_error("0 0 -5 0 0 1 0 1e30 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1 7\n",
                 "in.txt:1:", "more than 24 numbers");
}

static void test_word(void **state)
{
    (void)state;
    expect_error("0 0 -5 0 zero 1 0 1e30 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1\n",
                 "in.txt:1: field 5 (dy): 'zero' is not a number", NULL);
    expect_error("0 0 -5 0 0 1 0 1e30 -1 0 0 0.1x -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1\n",
                 "field 12 (r0): '0.1x' is not a number", NULL);
}

static void test_nan_and_inf(void **state)
{
    (void)state;
    expect_error("0 0 -5 0 0 1 0 1e30 nan 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1\n",
                 "field 9 (p0x): 'nan' is NaN", NULL);
    expect_error("0 0 -5 0 0 1 0 inf -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1\n",
                 "field 8 (tmax): 'inf' is infinite", NULL);
}

static void test_outside_float32(void **state)
{
    (void)state;
    expect_error("0 0 -5 0 0 1 0 1e39 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1\n",
                 "field 8 (tmax): '1e39' is outside float32", NULL);
    expect_error("0 0 -5 0 0 1 0 1 -1 0 0 1e-50 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1\n",
                 "field 12 (r0): '1e-50' is outside float32", NULL);
}

static void test_zero_direction(void **state)
{
    (void)state;
    expect_error("0 0 -5 0 0 0 0 1 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1\n",
                 "in.txt:1: fields 4-6 (dx dy dz): the ray direction is zero", NULL);
}

static void test_negative_radius(void **state)
{
    (void)state;
    expect_error(GOOD "0 0 -5 0 0 1 0 1 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 -0.1 1 0 0 0.1\n",
                 "in.txt:2: field 20 (r2): the radius -0.1 is negative", NULL);
}

static void test_tmin_above_tmax(void **state)
{
    (void)state;
    expect_error("0 0 -5 0 0 1 2 1 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1\n",
                 "field 7 (tmin) 2 is greater than field 8 (tmax) 1", NULL);
}

static void test_empty_and_missing_file(void **state)
{
    (void)state;
    expect_error("# category only\n", "in.txt: no pairs", NULL);
    brt_pairs p;
    char err[512];
    assert_int_equal(brt_pairs_read("/nonexistent/pairs.txt", &p, err, sizeof err), -1);
    assert_non_null(strstr(err, "/nonexistent/pairs.txt: cannot open"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reads_categories_and_lines),
        cmocka_unit_test(test_uncategorized_default),
        cmocka_unit_test(test_too_few_numbers),
        cmocka_unit_test(test_too_many_numbers),
        cmocka_unit_test(test_word),
        cmocka_unit_test(test_nan_and_inf),
        cmocka_unit_test(test_outside_float32),
        cmocka_unit_test(test_zero_direction),
        cmocka_unit_test(test_negative_radius),
        cmocka_unit_test(test_tmin_above_tmax),
        cmocka_unit_test(test_empty_and_missing_file),
    };
    return cmocka_run_group_tests_name("pairs_io", tests, NULL, NULL);
}
