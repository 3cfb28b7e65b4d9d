/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_args.c - the one command-line parser (common/args.h): values land
 * where the table says, defaults stay when a flag is absent, and every bad
 * input (a number with junk after it, out of range, a missing value, an
 * unknown flag, one positional argument too many) is refused with one
 * line naming the command, the flag and what was expected. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "common/args.h"

typedef struct Vals {
    int n, flag;
    uint64_t seed;
    double eps;
    const char *out, *scene;
    const char *pos[2];
    int n_pos;
} Vals;

static int parse(Vals *v, int argc, const char **argv, Status *st)
{
    const ArgOpt opts[] = {
        {"--n", ARG_INT, &v->n, 1, 300, 0, NULL, NULL},
        {"--flag", ARG_FLAG, &v->flag, 0, 0, 0, NULL, NULL},
        {"--seed", ARG_U64, &v->seed, 0, 18446744073709551615.0, 0, "an unsigned seed", NULL},
        {"--eps", ARG_DOUBLE, &v->eps, 0.0, 1.0, ARG_LO_OPEN, NULL, NULL},
        {"--out", ARG_STR, &v->out, 0, 0, 0, "a file name", NULL},
        {"--scene", ARG_CHOICE, &v->scene, 0, 0, 0, "water|land", NULL},
    };
    const ArgSpec spec = {"bench t", "bench t [A [B]] [--n N]", opts, 6, v->pos, 2, &v->n_pos};
    st_clear(st);
    return args_parse(&spec, argc, (char **)argv, st);
}

static void test_args_values_and_defaults(void **state)
{
    (void)state;
    Vals v = {.n = 20, .eps = 1e-9};
    Status st;
    const char *a[] = {"t", "A", "--n", "300", "--flag", "--seed", "18446744073709551615", "--eps",
                       "1", "--out", "o.csv", "B", "--scene", "land"};
    assert_int_equal(parse(&v, 14, a, &st), 0);
    assert_int_equal(v.n, 300);
    assert_int_equal(v.flag, 1);
    assert_true(v.seed == UINT64_MAX);
    assert_true(v.eps == 1.0);
    assert_string_equal(v.out, "o.csv");
    assert_string_equal(v.scene, "land");
    assert_int_equal(v.n_pos, 2);
    assert_string_equal(v.pos[0], "A");
    assert_string_equal(v.pos[1], "B");
    Vals d = {.n = 20, .eps = 1e-9};
    const char *none[] = {"t"};
    assert_int_equal(parse(&d, 1, none, &st), 0);
    assert_int_equal(d.n, 20); /* absent: the default stays */
    assert_true(d.eps == 1e-9);
    assert_null(d.out);
    assert_int_equal(d.n_pos, 0);
}

static void test_args_bad_input_is_one_line(void **state)
{
    (void)state;
    struct {
        int argc;
        const char *argv[4];
        const char *msg;
    } bad[] = {
        {3, {"t", "--n", "0"}, "bench t: --n 0: expected an integer in 1..300"},
        {3, {"t", "--n", "12x"}, "bench t: --n 12x: expected an integer in 1..300"},
        {3, {"t", "--n", ""}, "bench t: --n : expected an integer in 1..300"},
        {3, {"t", "--n", "99999999999999999999"}, "bench t: --n 99999999999999999999: expected"},
        {2, {"t", "--n"}, "bench t: --n needs a value (an integer in 1..300)"},
        {3, {"t", "--seed", "-3"}, "bench t: --seed -3: expected an unsigned seed"},
        {3, {"t", "--eps", "0"}, "bench t: --eps 0: expected a number in (0, 1]"},
        {3, {"t", "--eps", "1e999"}, "bench t: --eps 1e999: expected a number in (0, 1]"},
        {3, {"t", "--eps", "nan"}, "bench t: --eps nan: expected"},
        {3, {"t", "--scene", "air"}, "bench t: --scene air: expected water|land"},
        {2, {"t", "--sizes"}, "bench t: unknown argument '--sizes' (usage: metamorph bench t [A [B]]"},
        {4, {"t", "a", "b", "c"}, "bench t: unexpected argument c (usage: metamorph bench t"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        Vals v = {.n = 20};
        Status st;
        assert_int_equal(parse(&v, bad[k].argc, bad[k].argv, &st), ST_USAGE);
        if (strncmp(st.msg, bad[k].msg, strlen(bad[k].msg)) != 0 || strchr(st.msg, '\n'))
            fail_msg("case %zu: '%s', expected it to start '%s'", k, st.msg, bad[k].msg);
    }
}

static void test_args_int_list(void **state)
{
    (void)state;
    int v[4], n = 0;
    Status st;
    st_clear(&st);
    assert_int_equal(args_int_list("c", "--w", "4,16,32", 1, 256, v, 4, &n, &st), 0);
    assert_int_equal(n, 3);
    assert_int_equal(v[2], 32);
    const char *bad[] = {"", "4,", ",4", "4,,5", "4x", "0", "257", "1,2,3,4,5"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        assert_int_equal(args_int_list("c", "--w", bad[k], 1, 256, v, 4, &n, &st), ST_USAGE);
        assert_non_null(strstr(st.msg, "c: --w"));
        assert_non_null(strstr(st.msg, "expected comma-separated integers in 1..256 (at most 4)"));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_args_values_and_defaults),
        cmocka_unit_test(test_args_bad_input_is_one_line),
        cmocka_unit_test(test_args_int_list),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
