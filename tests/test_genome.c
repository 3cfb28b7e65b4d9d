/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_genome.c - the shared genome: construction, sorted innovations,
 * copy, and the cycle checks NEAT and crossover rely on. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "common/genome.h"

/* 2 inputs (bias first), 1 output (id 2), hidden ids 3 and 4. */
static void make_small(Genome *g)
{
    genome_init(g);
    assert_int_equal(genome_make_io(g, 2, 1, 1, ACT_SIGMOID), 0);
    assert_true(genome_add_node(g, 3, NODE_HIDDEN, ACT_SIGMOID) >= 0);
    assert_true(genome_add_node(g, 4, NODE_HIDDEN, ACT_SIGMOID) >= 0);
}

static void test_genome_make_io_layout(void **state)
{
    (void)state;
    Genome g;
    genome_init(&g);
    assert_int_equal(genome_make_io(&g, 6, 7, 1, ACT_SIGNED_SIGMOID), 0);
    assert_int_equal(g.n_nodes, 13);
    assert_int_equal(g.nodes[0].kind, NODE_BIAS);
    assert_int_equal(g.nodes[5].kind, NODE_INPUT);
    assert_int_equal(g.nodes[6].kind, NODE_OUTPUT);
    assert_int_equal(g.nodes[6].id, 6);
    assert_int_equal(g.nodes[12].act, ACT_SIGNED_SIGMOID);
    assert_int_equal(genome_count_hidden(&g), 0);
    genome_free(&g);
    genome_free(NULL);
}

static void test_genome_conns_stay_sorted_by_innovation(void **state)
{
    (void)state;
    Genome g;
    make_small(&g);
    int64_t innovs[] = {9, 2, 7, 1, 5};
    for (int i = 0; i < 5; i++)
        assert_true(genome_add_conn(&g, innovs[i], 0, 2, 0.5, 1) >= 0);
    for (int i = 1; i < g.n_conns; i++)
        assert_true(g.conns[i - 1].innov < g.conns[i].innov);
    assert_int_equal(genome_conn_index(&g, 7), 3);
    assert_int_equal(genome_conn_index(&g, 8), -1);
    genome_free(&g);
}

static void test_genome_copy_is_deep(void **state)
{
    (void)state;
    Genome a, b;
    make_small(&a);
    genome_add_conn(&a, 1, 0, 3, 1.5, 1);
    genome_init(&b);
    assert_int_equal(genome_copy(&b, &a), 0);
    a.conns[0].weight = -2;
    assert_true(b.conns[0].weight == 1.5);
    assert_int_equal(b.n_nodes, a.n_nodes);
    genome_free(&a);
    genome_free(&b);
}

static void test_genome_cycle_detection(void **state)
{
    (void)state;
    Genome g;
    make_small(&g);
    genome_add_conn(&g, 1, 0, 3, 1, 1);
    genome_add_conn(&g, 2, 3, 4, 1, 1);
    genome_add_conn(&g, 3, 4, 2, 1, 1);
    assert_false(genome_has_cycle(&g));
    assert_true(genome_link_would_cycle(&g, 4, 3));
    assert_true(genome_link_would_cycle(&g, 3, 3));
    assert_false(genome_link_would_cycle(&g, 1, 4));
    genome_add_conn(&g, 4, 4, 3, 1, 1);
    assert_true(genome_has_cycle(&g));
    /* a disabled link does not close a cycle */
    g.conns[genome_conn_index(&g, 4)].enabled = 0;
    assert_false(genome_has_cycle(&g));
    genome_free(&g);
}

static void test_genome_dangling_link_counts_as_broken(void **state)
{
    (void)state;
    Genome g;
    make_small(&g);
    genome_add_conn(&g, 1, 0, 99, 1, 1);
    assert_true(genome_has_cycle(&g));
    assert_true(genome_link_would_cycle(&g, 0, 98));
    genome_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_genome_make_io_layout),
        cmocka_unit_test(test_genome_conns_stay_sorted_by_innovation),
        cmocka_unit_test(test_genome_copy_is_deep),
        cmocka_unit_test(test_genome_cycle_detection),
        cmocka_unit_test(test_genome_dangling_link_counts_as_broken),
    };
    return cmocka_run_group_tests_name("genome", tests, NULL, NULL);
}
