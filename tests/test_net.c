/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_net.c - the feed-forward GRN phenotype: closed forms, the
 * equivalence with MultiNEAT-style repeated synchronous propagation, batch
 * = single, refusal of cycles and broken links. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/genome.h"
#include "common/net.h"
#include "common/rng.h"

/* A random acyclic genome: ni inputs (bias first), no outputs, nh hidden;
 * links only go from a lower to a higher rank in a random permutation, so
 * there is no cycle; innovations are random so genome order is not
 * topological order; about 1 in 8 links disabled. */
static void random_dag(Genome *g, Rng *r, int ni, int no, int nh, int n_links)
{
    genome_init(g);
    assert_int_equal(genome_make_io(g, ni, no, 1, ACT_SIGNED_SIGMOID), 0);
    for (int h = 0; h < nh; h++)
        assert_true(genome_add_node(g, ni + no + h, NODE_HIDDEN,
                                    rng_chance(r, 0.5) ? ACT_SIGNED_SIGMOID : ACT_SIGMOID) >= 0);
    int nn = g->n_nodes;
    int *rank = malloc((size_t)nn * sizeof *rank);
    /* inputs rank lowest, outputs/hidden shuffled above them */
    for (int i = 0; i < nn; i++)
        rank[i] = i;
    for (int i = nn - 1; i > ni; i--) {
        int j = ni + (int)rng_below(r, i - ni + 1);
        int t = rank[i];
        rank[i] = rank[j];
        rank[j] = t;
    }
    for (int l = 0; l < n_links; l++) {
        int a = (int)rng_below(r, nn), b = (int)rng_below(r, nn);
        if (rank[a] == rank[b])
            continue;
        if (rank[a] > rank[b]) {
            int t = a;
            a = b;
            b = t;
        }
        if (b < ni || genome_find_link(g, g->nodes[a].id, g->nodes[b].id) >= 0)
            continue;
        assert_true(genome_add_conn(g, (int64_t)rng_below(r, 1000000), g->nodes[a].id,
                                    g->nodes[b].id, rng_range(r, -4, 4), !rng_chance(r, 0.125)) >= 0);
    }
    free(rank);
    assert_false(genome_has_cycle(g));
}

/* Passes of synchronous propagation after which every output is final:
 * an input is final at 0, a non-input node one pass after its last source
 * (so after 1 pass when it has none: f(0)). Without sourceless hidden
 * nodes this is the longest input->output path. By relaxation. */
static int sync_depth(const Genome *g, int sourceless_start)
{
    int nn = g->n_nodes, *d = calloc((size_t)nn, sizeof *d), changed = 1, best = 0;
    for (int i = g->n_inputs; i < nn; i++)
        d[i] = sourceless_start;
    while (changed) {
        changed = 0;
        for (int c = 0; c < g->n_conns; c++) {
            if (!g->conns[c].enabled)
                continue;
            int a = genome_node_index(g, g->conns[c].in), b = genome_node_index(g, g->conns[c].out);
            if (d[a] + 1 > d[b]) {
                d[b] = d[a] + 1;
                changed = 1;
            }
        }
    }
    for (int j = 0; j < g->n_outputs; j++)
        if (d[g->n_inputs + j] > best)
            best = d[g->n_inputs + j];
    free(d);
    return best;
}

/* MultiNEAT's Activate(): every link carries source x weight into its
 * target's sum (links in genome order), then every non-input node takes
 * f(sum); repeated `passes` times from zero state. */
static void reference_propagate(const Genome *g, double slope, int passes, const double *in,
                                double *out)
{
    int nn = g->n_nodes;
    double *a = calloc((size_t)nn, sizeof *a), *s = calloc((size_t)nn, sizeof *s);
    for (int i = 0; i < g->n_inputs; i++)
        a[i] = in[i];
    for (int p = 0; p < passes; p++) {
        memset(s, 0, (size_t)nn * sizeof *s);
        for (int c = 0; c < g->n_conns; c++) {
            if (!g->conns[c].enabled)
                continue;
            int x = genome_node_index(g, g->conns[c].in), y = genome_node_index(g, g->conns[c].out);
            s[y] += g->conns[c].weight * a[x];
        }
        for (int i = g->n_inputs; i < nn; i++)
            a[i] = net_activate(g->nodes[i].act, slope, s[i]);
    }
    for (int j = 0; j < g->n_outputs; j++)
        out[j] = a[g->n_inputs + j];
    free(a);
    free(s);
}

static void test_net_single_link_matches_closed_form(void **state)
{
    (void)state;
    Genome g;
    genome_init(&g);
    assert_int_equal(genome_make_io(&g, 2, 2, 1, ACT_SIGNED_SIGMOID), 0);
    g.nodes[3].act = ACT_SIGMOID;
    assert_true(genome_add_conn(&g, 1, 1, 2, 0.75, 1) >= 0);
    assert_true(genome_add_conn(&g, 2, 0, 3, -2.0, 1) >= 0);
    Net net;
    assert_int_equal(net_build(&net, &g, 4.9, 1, NULL), 0);
    assert_int_equal(net.depth, 1);
    double in[2] = {1.0, 0.3}, out[2];
    net_eval(&net, in, out);
    /* the same expression evaluated in the same order: exact equality */
    assert_true(out[0] == 2.0 / (1.0 + exp(-4.9 * (0.75 * 0.3))) - 1.0);
    assert_true(out[1] == 1.0 / (1.0 + exp(-4.9 * -2.0)));
    /* ranges: signed in (-1, 1), unsigned in (0, 1); f(0) = 0 / 0.5 */
    assert_true(net_activate(ACT_SIGNED_SIGMOID, 1.0, 0.0) == 0.0);
    assert_true(net_activate(ACT_SIGMOID, 1.0, 0.0) == 0.5);
    assert_true(net_activate(ACT_SIGNED_SIGMOID, 1.0, 30.0) < 1.0);
    assert_true(net_activate(ACT_SIGNED_SIGMOID, 1.0, -30.0) > -1.0);
    net_free(&net);
    net_free(NULL);
    genome_free(&g);
}

static void test_net_one_pass_equals_longest_path_propagation(void **state)
{
    (void)state;
    Rng r;
    rng_stream(&r, 7, 0, 0, RNG_PURPOSE_TEST);
    int deep_seen = 0;
    for (int trial = 0; trial < 200; trial++) {
        Genome g;
        random_dag(&g, &r, 6, 7, (int)rng_below(&r, 12), 10 + (int)rng_below(&r, 60));
        Net net;
        assert_int_equal(net_build(&net, &g, 1.0, 4, NULL), 0);
        int depth = sync_depth(&g, 1);
        assert_int_equal(net.depth, sync_depth(&g, 0));
        for (int k = 0; k < 4; k++) {
            double in[6] = {1.0}, out[7], ref[7];
            for (int i = 1; i < 6; i++)
                in[i] = rng_range(&r, -1, 1);
            net_eval(&net, in, out);
            reference_propagate(&g, 1.0, depth, in, ref);
            /* same sums in the same order: bit-identical, not just close */
            assert_memory_equal(out, ref, sizeof out);
            if (depth >= 2) {
                /* and depth - 1 passes are not enough somewhere: the
                 * comparison above is not vacuous */
                double short_ref[7];
                reference_propagate(&g, 1.0, depth - 1, in, short_ref);
                if (memcmp(short_ref, ref, sizeof ref) != 0)
                    deep_seen++;
            }
        }
        net_free(&net);
        genome_free(&g);
    }
    assert_true(deep_seen > 50);
}

/* the batch (two cells at a time with SSE2) and one cell (the scalar loop)
 * give the same bits */
static void test_net_batch_equals_single(void **state)
{
    (void)state;
    Rng r;
    rng_stream(&r, 8, 0, 0, RNG_PURPOSE_TEST);
    Genome g;
    random_dag(&g, &r, 6, 7, 8, 60);
    Net net;
    assert_int_equal(net_build(&net, &g, 1.0, 256, NULL), 0);
    enum { N = 256 };
    static double in[N * 6], out[N * 7];
    for (int c = 0; c < N; c++) {
        in[c * 6] = 1.0;
        for (int i = 1; i < 6; i++)
            in[c * 6 + i] = rng_range(&r, -2, 2);
    }
    net_eval_batch(&net, N, in, out);
    for (int c = 0; c < N; c++) {
        double one[7];
        net_eval(&net, in + c * 6, one);
        assert_memory_equal(one, out + c * 7, sizeof one);
    }
    net_free(&net);
    genome_free(&g);
}

/* Some outputs only (net_eval_batch_some): those have the bits of the
 * whole evaluation, the others are 0, whatever masks came before (the
 * needed nodes are worked out again when the mask changes); random DAGs
 * whose outputs also feed other nodes. */
static void test_net_some_outputs_equal_all_outputs(void **state)
{
    (void)state;
    Rng r;
    rng_stream(&r, 9, 0, 0, RNG_PURPOSE_TEST);
    enum { N = 37 };
    static double in[N * 6], all[N * 7], some[N * 7];
    int skipped = 0;
    for (int k = 0; k < 40; k++) {
        Genome g;
        random_dag(&g, &r, 6, 7, 1 + k % 9, 10 + 3 * k);
        Net net;
        assert_int_equal(net_build(&net, &g, 1.0, N, NULL), 0);
        for (int c = 0; c < N; c++) {
            in[c * 6] = 1.0;
            for (int i = 1; i < 6; i++)
                in[c * 6 + i] = rng_range(&r, -2, 2);
        }
        net_eval_batch(&net, N, in, all);
        for (int m = 0; m < 6; m++) {
            uint64_t want = m == 0 ? 0x7f : m == 1 ? 0 : rng_below(&r, 128);
            net_eval_batch_some(&net, N, in, some, want);
            for (int c = 0; c < N; c++)
                for (int j = 0; j < 7; j++) {
                    if (want >> j & 1u)
                        assert_memory_equal(&some[c * 7 + j], &all[c * 7 + j], sizeof(double));
                    else
                        assert_true(some[c * 7 + j] == 0.0);
                }
        }
        for (int i = 0; i < net.n_nodes; i++)
            skipped += !net.need[i];
        net_free(&net);
        genome_free(&g);
    }
    assert_true(skipped > 0); /* some masks left nodes out */
}

static void test_net_disabled_links_are_ignored(void **state)
{
    (void)state;
    Genome g;
    genome_init(&g);
    assert_int_equal(genome_make_io(&g, 2, 1, 1, ACT_SIGNED_SIGMOID), 0);
    assert_true(genome_add_conn(&g, 1, 1, 2, 3.0, 0) >= 0);
    Net net;
    assert_int_equal(net_build(&net, &g, 1.0, 1, NULL), 0);
    double in[2] = {1.0, 0.9}, out[1];
    net_eval(&net, in, out);
    assert_true(out[0] == 0.0);
    assert_int_equal(net.depth, 0);
    net_free(&net);
    genome_free(&g);
}

static void test_net_refuses_cycles_and_broken_links(void **state)
{
    (void)state;
    Genome g;
    genome_init(&g);
    assert_int_equal(genome_make_io(&g, 2, 1, 1, ACT_SIGNED_SIGMOID), 0);
    assert_true(genome_add_node(&g, 3, NODE_HIDDEN, ACT_SIGMOID) >= 0);
    assert_true(genome_add_conn(&g, 1, 1, 3, 1.0, 1) >= 0);
    assert_true(genome_add_conn(&g, 2, 3, 2, 1.0, 1) >= 0);
    assert_true(genome_add_conn(&g, 3, 2, 3, 1.0, 1) >= 0); /* 3 -> 2 -> 3 */
    Net net;
    Status st;
    st_clear(&st);
    assert_int_equal(net_build(&net, &g, 1.0, 1, &st), ST_INVALID);
    assert_non_null(strstr(st.msg, "cycle"));
    assert_null(net.val); /* left empty */
    g.conns[2].enabled = 0; /* the cycle through a disabled link is fine */
    assert_int_equal(net_build(&net, &g, 1.0, 1, &st), 0);
    net_free(&net);
    assert_true(genome_add_conn(&g, 4, 1, 99, 1.0, 1) >= 0); /* missing node */
    assert_int_equal(net_build(&net, &g, 1.0, 1, &st), ST_INVALID);
    assert_non_null(strstr(st.msg, "missing"));
    g.conns[3].out = 0; /* into an input */
    assert_int_equal(net_build(&net, &g, 1.0, 1, &st), ST_INVALID);
    genome_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_net_single_link_matches_closed_form),
        cmocka_unit_test(test_net_one_pass_equals_longest_path_propagation),
        cmocka_unit_test(test_net_batch_equals_single),
        cmocka_unit_test(test_net_some_outputs_equal_all_outputs),
        cmocka_unit_test(test_net_disabled_links_are_ignored),
        cmocka_unit_test(test_net_refuses_cycles_and_broken_links),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
