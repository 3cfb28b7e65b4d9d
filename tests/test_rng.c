/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_rng.c - xoshiro256** and splitmix64 against the published
 * reference outputs, and the stream derivation's independence. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "common/rng.h"

/* Blackman & Vigna's reference xoshiro256starstar.c from state {1,2,3,4}
 * (the vector the Rust rand_xoshiro crate's test also uses). */
static void test_rng_xoshiro_reference_outputs(void **state)
{
    (void)state;
    static const uint64_t expected[10] = {
        11520ULL, 0ULL, 1509978240ULL, 1215971899390074240ULL, 1216172134540287360ULL,
        607988272756665600ULL, 16172922978634559625ULL, 8476171486693032832ULL,
        10595114339597558777ULL, 2904607092377533576ULL};
    Rng r = {{1, 2, 3, 4}};
    for (int i = 0; i < 10; i++)
        assert_int_equal(rng_next(&r), expected[i]);
}

/* Vigna's splitmix64.c from state 0. */
static void test_rng_splitmix_reference_outputs(void **state)
{
    (void)state;
    uint64_t s = 0;
    assert_int_equal(rng_splitmix64(&s), 0xE220A8397B1DCDAFULL);
    assert_int_equal(rng_splitmix64(&s), 0x6E789E6AA1B965F4ULL);
    assert_int_equal(rng_splitmix64(&s), 0x06C45D188009454FULL);
}

static void test_rng_seed_is_splitmix_of_seed(void **state)
{
    (void)state;
    Rng r;
    rng_seed(&r, 0);
    assert_int_equal(r.s[0], 0xE220A8397B1DCDAFULL);
    assert_int_equal(r.s[1], 0x6E789E6AA1B965F4ULL);
    assert_int_equal(r.s[2], 0x06C45D188009454FULL);
}

static void test_rng_stream_independent_of_creation_order(void **state)
{
    (void)state;
    Rng a1, b1, a2, b2;
    rng_stream(&a1, 7, 3, 11, RNG_PURPOSE_EVAL);
    for (int i = 0; i < 100; i++)
        rng_next(&a1); /* using a stream does not affect another */
    rng_stream(&b1, 7, 3, 12, RNG_PURPOSE_EVAL);
    rng_stream(&b2, 7, 3, 12, RNG_PURPOSE_EVAL);
    rng_stream(&a2, 7, 3, 11, RNG_PURPOSE_EVAL);
    for (int i = 0; i < 100; i++)
        rng_next(&a2);
    for (int i = 0; i < 50; i++) {
        assert_int_equal(rng_next(&a1), rng_next(&a2));
        assert_int_equal(rng_next(&b1), rng_next(&b2));
    }
}

static void test_rng_stream_components_all_matter(void **state)
{
    (void)state;
    uint64_t tuples[5][4] = {{1, 2, 3, 4}, {2, 2, 3, 4}, {1, 3, 3, 4}, {1, 2, 4, 4}, {1, 2, 3, 5}};
    uint64_t first[5];
    for (int i = 0; i < 5; i++) {
        Rng r;
        rng_stream(&r, tuples[i][0], tuples[i][1], tuples[i][2], tuples[i][3]);
        first[i] = rng_next(&r);
    }
    for (int i = 0; i < 5; i++)
        for (int j = i + 1; j < 5; j++)
            assert_true(first[i] != first[j]);
    /* swapping components gives another stream too */
    Rng x, y;
    rng_stream(&x, 1, 2, 3, 4);
    rng_stream(&y, 1, 3, 2, 4);
    assert_true(rng_next(&x) != rng_next(&y));
}

static void test_rng_uniform_in_unit_interval_with_right_mean(void **state)
{
    (void)state;
    Rng r;
    rng_seed(&r, 42);
    double sum = 0;
    const int n = 200000;
    for (int i = 0; i < n; i++) {
        double u = rng_uniform(&r);
        assert_true(u >= 0.0 && u < 1.0);
        sum += u;
    }
    /* standard error of the mean is sqrt(1/12/n) = 6.5e-4; 5 sigma */
    assert_true(fabs(sum / n - 0.5) < 5 * 6.5e-4);
}

static void test_rng_below_is_unbiased_and_in_range(void **state)
{
    (void)state;
    Rng r;
    rng_seed(&r, 9);
    int counts[7] = {0};
    const int n = 70000;
    for (int i = 0; i < n; i++) {
        int64_t k = rng_below(&r, 7);
        assert_true(k >= 0 && k < 7);
        counts[k]++;
    }
    /* each count ~ Binomial(n, 1/7): sd = sqrt(n p (1-p)) = 92.6; 5 sigma */
    for (int k = 0; k < 7; k++)
        assert_true(fabs(counts[k] - n / 7.0) < 5 * 92.6);
    assert_int_equal(rng_below(&r, 0), 0);
    assert_int_equal(rng_below(&r, 1), 0);
}

static void test_rng_normal_moments(void **state)
{
    (void)state;
    Rng r;
    rng_seed(&r, 5);
    double s1 = 0, s2 = 0;
    const int n = 100000;
    for (int i = 0; i < n; i++) {
        double z = rng_normal(&r);
        assert_true(isfinite(z));
        s1 += z;
        s2 += z * z;
    }
    double mean = s1 / n, var = s2 / n - mean * mean;
    /* se(mean) = 1/sqrt(n) = 3.2e-3, se(var) = sqrt(2/n) = 4.5e-3; 5 sigma */
    assert_true(fabs(mean) < 5 * 3.2e-3);
    assert_true(fabs(var - 1.0) < 5 * 4.5e-3);
}

static void test_rng_range_and_chance(void **state)
{
    (void)state;
    Rng r;
    rng_seed(&r, 77);
    int hits = 0;
    const int n = 100000;
    for (int i = 0; i < n; i++) {
        double x = rng_range(&r, -3.0, 2.0);
        assert_true(x >= -3.0 && x < 2.0);
        hits += rng_chance(&r, 0.25);
    }
    /* Binomial(n, 0.25): sd = 137; 5 sigma */
    assert_true(fabs(hits - 0.25 * n) < 5 * 137.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rng_xoshiro_reference_outputs),
        cmocka_unit_test(test_rng_splitmix_reference_outputs),
        cmocka_unit_test(test_rng_seed_is_splitmix_of_seed),
        cmocka_unit_test(test_rng_stream_independent_of_creation_order),
        cmocka_unit_test(test_rng_stream_components_all_matter),
        cmocka_unit_test(test_rng_uniform_in_unit_interval_with_right_mean),
        cmocka_unit_test(test_rng_below_is_unbiased_and_in_range),
        cmocka_unit_test(test_rng_normal_moments),
        cmocka_unit_test(test_rng_range_and_chance),
    };
    return cmocka_run_group_tests_name("rng", tests, NULL, NULL);
}
