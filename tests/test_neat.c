/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_neat.c - the NEAT engine: innovation reuse, crossover alignment
 * and cycle repair, no cycles over 10^5 random operators, compatibility on
 * hand-computed cases, species bounds, constant size, elitism, stagnation,
 * determinism, and export -> import -> identical next generation. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/net.h"
#include "common/rng.h"
#include "master/neat/neat.h"
#include "master/neat/neat_crossover.h"
#include "master/neat/neat_genome.h"
#include "master/neat/neat_innov.h"
#include "master/neat/neat_internal.h"

static NeatParams defaults(void)
{
    NeatParams p;
    Status st;
    assert_int_equal(neat_params_default(&p, &st), 0);
    return p;
}

/* Structural invariants every NEAT genome keeps: io layout, conns strictly
 * sorted by innovation, each (in, out) once, links between existing nodes
 * that do not end in an input, weights within the clamp, acyclic. */
static void check_genome(const Genome *g, double max_weight)
{
    for (int i = 0; i < g->n_inputs + g->n_outputs; i++)
        assert_int_equal(g->nodes[i].id, i);
    for (int c = 0; c < g->n_conns; c++) {
        const ConnGene *k = &g->conns[c];
        if (c > 0)
            assert_true(k->innov > g->conns[c - 1].innov);
        assert_true(genome_node_index(g, k->in) >= 0);
        int o = genome_node_index(g, k->out);
        assert_true(o >= 0);
        assert_true(g->nodes[o].kind == NODE_HIDDEN || g->nodes[o].kind == NODE_OUTPUT);
        assert_true(fabs(k->weight) <= max_weight);
        assert_int_equal(genome_find_link(g, k->in, k->out), c);
    }
    assert_false(genome_has_cycle(g));
}

static int genome_equal(const Genome *a, const Genome *b)
{
    if (a->id != b->id || a->n_nodes != b->n_nodes || a->n_conns != b->n_conns)
        return 0;
    for (int i = 0; i < a->n_nodes; i++)
        if (a->nodes[i].id != b->nodes[i].id || a->nodes[i].kind != b->nodes[i].kind ||
            a->nodes[i].act != b->nodes[i].act)
            return 0;
    for (int c = 0; c < a->n_conns; c++) {
        const ConnGene *x = &a->conns[c], *y = &b->conns[c];
        /* bit equality of weights: determinism means identical arithmetic */
        if (x->innov != y->innov || x->in != y->in || x->out != y->out || x->enabled != y->enabled ||
            memcmp(&x->weight, &y->weight, sizeof x->weight) != 0)
            return 0;
    }
    return 1;
}

static int pop_equal(const NeatPop *a, const NeatPop *b)
{
    if (neat_pop_size(a) != neat_pop_size(b) || neat_pop_n_species(a) != neat_pop_n_species(b) ||
        neat_pop_generation(a) != neat_pop_generation(b))
        return 0;
    for (int i = 0; i < neat_pop_size(a); i++)
        if (!genome_equal(neat_pop_genome(a, i), neat_pop_genome(b, i)) ||
            neat_pop_species_of(a, i) != neat_pop_species_of(b, i))
            return 0;
    return 1;
}

/* XOR fitness (bench_xor's): a deterministic function of the genome. */
static double xor_fit(const Genome *g, double slope)
{
    static const double x[4][2] = {{0, 0}, {0, 1}, {1, 0}, {1, 1}};
    Net net;
    memset(&net, 0, sizeof net);
    Status st;
    assert_int_equal(net_build(&net, g, slope, 1, &st), 0);
    double err = 0;
    for (int k = 0; k < 4; k++) {
        double in[3] = {1, x[k][0], x[k][1]}, out;
        net_eval(&net, in, &out);
        err += fabs(out - (x[k][0] != x[k][1]));
    }
    net_free(&net);
    return (4 - err) * (4 - err);
}

static void eval_all(const NeatPop *pop, double *fit)
{
    for (int i = 0; i < neat_pop_size(pop); i++)
        fit[i] = xor_fit(neat_pop_genome(pop, i), 4.9);
}

static NeatParams xor_params(int population)
{
    NeatParams p = defaults();
    p.population = population;
    p.init_hidden = 0;
    p.hidden_act = p.output_act = ACT_SIGMOID;
    p.act_slope = 4.9;
    p.min_species = 3;
    p.max_species = 8;
    /* more structure than MultiNEAT's rates, so the tests see growth */
    p.p_add_node = 0.1;
    p.p_add_link = 0.2;
    p.p_remove_link = 0.05;
    return p;
}

/* ---- innovations ---- */

static void test_neat_innovation_reuse(void **state)
{
    (void)state;
    NeatInnovDb db;
    assert_int_equal(neat_innov_init(&db, 10, 100), 0);
    int64_t a = neat_innov_link(&db, 1, 5), b = neat_innov_link(&db, 2, 5);
    assert_true(a == 100 && b == 101);
    assert_int_equal(neat_innov_link(&db, 1, 5), a); /* same link, same number */
    /* splits: the same link split in two genomes gives the same node; a
     * genome that already holds that node gets a fresh one */
    Genome g;
    genome_init(&g);
    assert_int_equal(genome_make_io(&g, 3, 1, 1, ACT_SIGMOID), 0);
    int32_t n1 = neat_innov_split(&db, &g, 1, 3);
    assert_int_equal(n1, 10);
    assert_int_equal(neat_innov_split(&db, &g, 1, 3), n1);
    assert_true(genome_add_node(&g, n1, NODE_HIDDEN, ACT_SIGMOID) >= 0);
    int32_t n2 = neat_innov_split(&db, &g, 1, 3);
    assert_int_equal(n2, 11);
    /* many records: the hash index grows and still finds the old ones */
    for (int i = 0; i < 5000; i++)
        assert_true(neat_innov_link(&db, 100 + i, 7) >= 0);
    assert_int_equal(neat_innov_link(&db, 1, 5), a);
    assert_int_equal(neat_innov_link(&db, 100 + 4321, 7), 102 + 4321);
    genome_free(&g);
    neat_innov_free(&db);

    /* in a population: over 30 generations every innovation names one
     * (in, out) pair and every pair one innovation, across all genomes */
    NeatParams p = xor_params(60);
    Status st;
    NeatPop *pop = neat_pop_create(&p, 3, 1, 7, &st);
    assert_non_null(pop);
    double fit[60];
    for (int gen = 0; gen < 30; gen++) {
        eval_all(pop, fit);
        assert_int_equal(neat_pop_advance(pop, fit, &st), 0);
    }
    int64_t seen_in[4096], seen_out[4096];
    for (int k = 0; k < 4096; k++)
        seen_in[k] = -1;
    int pairs_checked = 0;
    for (int i = 0; i < 60; i++) {
        const Genome *x = neat_pop_genome(pop, i);
        for (int c = 0; c < x->n_conns; c++) {
            int64_t in = x->conns[c].innov;
            assert_true(in >= 0 && in < 4096);
            if (seen_in[in] < 0) {
                seen_in[in] = x->conns[c].in;
                seen_out[in] = x->conns[c].out;
            } else {
                assert_int_equal(seen_in[in], x->conns[c].in);
                assert_int_equal(seen_out[in], x->conns[c].out);
                pairs_checked++;
            }
        }
    }
    for (int a1 = 0; a1 < 4096; a1++)
        for (int b1 = a1 + 1; b1 < 4096; b1++)
            if (seen_in[a1] >= 0 && seen_in[b1] >= 0)
                assert_false(seen_in[a1] == seen_in[b1] && seen_out[a1] == seen_out[b1]);
    assert_true(pairs_checked > 100); /* the population shares genes */
    neat_pop_destroy(pop);
}

/* ---- crossover ---- */

/* Parent with inputs 0 (bias), 1, output 2, hidden 3..6 and the given
 * innovations; gene innov k links node (k % 3 == 0 ? 0 : 1) -> hidden 3 +
 * k % 4 (acyclic: inputs into hidden only), weight w0 + k. */
static void make_parent(Genome *g, const int *innov, int n, double w0)
{
    genome_init(g);
    assert_int_equal(genome_make_io(g, 2, 1, 1, ACT_SIGMOID), 0);
    for (int h = 3; h <= 6; h++)
        assert_true(genome_add_node(g, h, NODE_HIDDEN, ACT_SIGMOID) >= 0);
    for (int i = 0; i < n; i++)
        assert_true(genome_add_conn(g, innov[i], innov[i] % 3 == 0 ? 0 : 1, 3 + innov[i] % 4,
                                    w0 + innov[i], 1) >= 0);
}

static void test_neat_crossover_alignment(void **state)
{
    (void)state;
    NeatParams p = defaults();
    p.disabled_inherit = 1.0;
    /* a: 1 2 3 5 8; b: 1 2 4 5 6 7 9 10. Matching 1 2 5; a's disjoint 3 8
     * (8 < 10); b's disjoint 4 6 7, excess 9 10. */
    int ia[] = {1, 2, 3, 5, 8}, ib[] = {1, 2, 4, 5, 6, 7, 9, 10};
    Genome a, b, c;
    make_parent(&a, ia, 5, 0.0);
    make_parent(&b, ib, 8, 100.0);
    genome_init(&c);
    Rng rng;
    rng_stream(&rng, 1, 0, 0, RNG_PURPOSE_TEST);

    /* averaging: a fitter -> exactly a's genes; matching weights averaged */
    p.multipoint_rate = 0.0;
    assert_int_equal(neat_crossover(&a, 2.0, &b, 1.0, &p, &rng, &c), 0);
    assert_int_equal(c.n_conns, 5);
    for (int i = 0; i < 5; i++) {
        assert_int_equal(c.conns[i].innov, ia[i]);
        int matching = ia[i] == 1 || ia[i] == 2 || ia[i] == 5;
        /* (k + (100 + k)) / 2 and k are exact in binary: compare exactly */
        double want = matching ? ia[i] + 50.0 : (double)ia[i];
        assert_true(c.conns[i].weight == want);
    }
    assert_int_equal(c.n_nodes, a.n_nodes);

    /* b fitter -> b's genes including its excess 9 and 10 */
    assert_int_equal(neat_crossover(&a, 1.0, &b, 2.0, &p, &rng, &c), 0);
    assert_int_equal(c.n_conns, 8);
    for (int i = 0; i < 8; i++)
        assert_int_equal(c.conns[i].innov, ib[i]);
    assert_true(c.conns[6].weight == 109.0 && c.conns[7].weight == 110.0);

    /* multipoint: each matching weight is one parent's, both parents occur
     * over many children; non-matching genes always the fitter's */
    p.multipoint_rate = 1.0;
    int from_a = 0, from_b = 0;
    for (int t = 0; t < 200; t++) {
        assert_int_equal(neat_crossover(&a, 2.0, &b, 1.0, &p, &rng, &c), 0);
        for (int i = 0; i < 5; i++) {
            double w = c.conns[i].weight;
            if (ia[i] == 3 || ia[i] == 8) {
                assert_true(w == ia[i]);
            } else {
                assert_true(w == ia[i] || w == ia[i] + 100.0);
                from_a += w == ia[i];
                from_b += w == ia[i] + 100.0;
            }
        }
    }
    assert_true(from_a > 200 && from_b > 200); /* 600 draws at 1/2 each */

    /* a gene disabled in either parent stays disabled (P = 1 here), and is
     * enabled again at P = 0 */
    b.conns[3].enabled = 0; /* innov 5 */
    assert_int_equal(neat_crossover(&a, 2.0, &b, 1.0, &p, &rng, &c), 0);
    assert_int_equal(c.conns[3].innov, 5);
    assert_int_equal(c.conns[3].enabled, 0);
    p.disabled_inherit = 0.0;
    assert_int_equal(neat_crossover(&a, 2.0, &b, 1.0, &p, &rng, &c), 0);
    assert_int_equal(c.conns[3].enabled, 1);

    /* equal fitness: the smaller parent counts as fitter */
    assert_int_equal(neat_crossover(&b, 1.0, &a, 1.0, &p, &rng, &c), 0);
    assert_int_equal(c.n_conns, 5);
    genome_free(&a);
    genome_free(&b);
    genome_free(&c);
}

static void test_neat_crossover_repairs_cycle(void **state)
{
    (void)state;
    /* fitter parent: 3 -> 4 disabled, 4 -> 3 enabled (acyclic). Other
     * parent: 3 -> 4 enabled. With disabled_inherit 0 the child would
     * enable both: a cycle. The repair restores the fitter's flags. */
    NeatParams p = defaults();
    p.disabled_inherit = 0.0;
    Genome f, o, c;
    genome_init(&f);
    genome_init(&o);
    genome_init(&c);
    assert_int_equal(genome_make_io(&f, 2, 1, 1, ACT_SIGMOID), 0);
    assert_true(genome_add_node(&f, 3, NODE_HIDDEN, ACT_SIGMOID) >= 0);
    assert_true(genome_add_node(&f, 4, NODE_HIDDEN, ACT_SIGMOID) >= 0);
    assert_int_equal(genome_copy(&o, &f), 0);
    assert_true(genome_add_conn(&f, 1, 3, 4, 0.5, 0) >= 0);
    assert_true(genome_add_conn(&f, 2, 4, 3, 0.5, 1) >= 0);
    assert_true(genome_add_conn(&o, 1, 3, 4, 0.5, 1) >= 0);
    Rng rng;
    rng_stream(&rng, 2, 0, 0, RNG_PURPOSE_TEST);
    assert_int_equal(neat_crossover(&f, 2.0, &o, 1.0, &p, &rng, &c), 0);
    assert_false(genome_has_cycle(&c));
    assert_int_equal(c.conns[0].enabled, 0);
    assert_int_equal(c.conns[1].enabled, 1);
    genome_free(&f);
    genome_free(&o);
    genome_free(&c);
}

/* 10^5 random operators (all four mutations with one shared innovation db,
 * and crossovers between random pool members with random fitness) on a
 * pool of 16 genomes; after every one the genome is checked. Genomes over
 * 80 genes are replaced by a fresh initial genome to keep the checks
 * cheap. The count is not scaled under sanitizers (the whole file takes
 * about 3 s of CPU under ASan+UBSan). */
static void test_neat_random_ops_never_cycle(void **state)
{
    (void)state;
    NeatParams p = defaults();
    p.init_hidden = 2;
    p.split_keeps_disabled = 1; /* disabled genes make crossover cycles possible */
    p.disabled_inherit = 0.5;
    NeatInnovDb db;
    assert_int_equal(neat_innov_init(&db, 3 + 2, 0), 0);
    Rng rng;
    rng_stream(&rng, 3, 0, 0, RNG_PURPOSE_TEST);
    enum { POOL = 16 };
    Genome pool[POOL], child;
    genome_init(&child);
    for (int i = 0; i < POOL; i++) {
        genome_init(&pool[i]);
        assert_int_equal(neat_genome_initial(&pool[i], &p, 3, 2, &db, &rng), 0);
    }
    long ops = 100000, changed = 0;
    for (long t = 0; t < ops; t++) {
        int i = (int)rng_below(&rng, POOL), r = (int)rng_below(&rng, 5), rc = 0;
        Genome *g = &pool[i];
        switch (r) {
        case 0: rc = neat_mutate_add_node(g, &p, &db, &rng); break;
        case 1: rc = neat_mutate_add_link(g, &p, &db, &rng); break;
        case 2: rc = neat_mutate_remove_link(g, &rng); break;
        case 3: rc = neat_mutate_weights(g, &p, &rng); break;
        default: {
            int j = (int)rng_below(&rng, POOL);
            rc = neat_crossover(g, rng_uniform(&rng), &pool[j], rng_uniform(&rng), &p, &rng, &child);
            assert_int_equal(rc, 0);
            check_genome(&child, p.max_weight);
            assert_int_equal(genome_copy(g, &child), 0);
            rc = 1;
        }
        }
        assert_true(rc >= 0);
        changed += rc;
        check_genome(g, p.max_weight);
        if (g->n_conns > 80)
            assert_int_equal(neat_genome_initial(g, &p, 3, 2, &db, &rng), 0);
    }
    assert_true(changed > ops / 2);
    for (int i = 0; i < POOL; i++)
        genome_free(&pool[i]);
    genome_free(&child);
    neat_innov_free(&db);
}

/* ---- compatibility ---- */

static void test_neat_compat_hand_computed(void **state)
{
    (void)state;
    /* a: innov 1 2 3 5 (weights 1 2 3 5 + 0), b: 1 2 4 6 7 (weights +100
     * on 1 only, so |dw| = 100 on gene 1, 0 on gene 2 -> W = 50).
     * Matching 1 2; disjoint 3 (a), 4 (b), 5 (a, below b's max 7); excess
     * 6 7 (b, above a's max 5): E = 2, D = 3. */
    int ia[] = {1, 2, 3, 5}, ib[] = {1, 2, 4, 6, 7};
    Genome a, b;
    make_parent(&a, ia, 4, 0.0);
    make_parent(&b, ib, 5, 0.0);
    b.conns[0].weight += 100.0;
    NeatParams p = defaults();
    p.c_excess = 1.0;
    p.c_disjoint = 2.0;
    p.c_weight = 0.5;
    /* tolerance 1e-12: a handful of exact-ish double operations */
    p.compat_norm = NEAT_NORM_NONE;
    assert_float_equal(neat_compat(&a, &b, &p), 1.0 * 2 + 2.0 * 3 + 0.5 * 50, 1e-12);
    assert_float_equal(neat_compat(&b, &a, &p), 1.0 * 2 + 2.0 * 3 + 0.5 * 50, 1e-12);
    p.compat_norm = NEAT_NORM_LARGER; /* N = 5 genes */
    assert_float_equal(neat_compat(&a, &b, &p), (1.0 * 2 + 2.0 * 3) / 5.0 + 0.5 * 50, 1e-12);
    p.compat_norm = NEAT_NORM_NEAT2002; /* under 20 genes: N = 1 */
    assert_float_equal(neat_compat(&a, &b, &p), 1.0 * 2 + 2.0 * 3 + 0.5 * 50, 1e-12);
    /* identical genomes: 0; no matching genes: W = 0 */
    assert_float_equal(neat_compat(&a, &a, &p), 0.0, 0.0);
    int ic[] = {20, 21};
    Genome c;
    make_parent(&c, ic, 2, 0.0);
    p.compat_norm = NEAT_NORM_NONE;
    /* a's 1 2 3 5 all below c's max 21: disjoint 4; c's 20 21 excess 2 */
    assert_float_equal(neat_compat(&a, &c, &p), 1.0 * 2 + 2.0 * 4, 1e-12);
    genome_free(&a);
    genome_free(&b);
    genome_free(&c);
}

/* ---- population ---- */

static void test_neat_population_invariants_over_100_generations(void **state)
{
    (void)state;
    /* species within min..max, size constant, ids unique and increasing,
     * best genome kept (elitism) and best-ever never decreasing, every
     * genome well formed */
    NeatParams p = xor_params(80);
    Status st;
    NeatPop *pop = neat_pop_create(&p, 3, 1, 11, &st);
    assert_non_null(pop);
    assert_int_equal(neat_pop_generation(pop), 0);
    assert_null(neat_pop_best_ever(pop, NULL));
    double fit[80], prev_best = -1;
    int64_t last_max_id = 0;
    int generations = 100;
    for (int gen = 0; gen < generations; gen++) {
        assert_int_equal(neat_pop_size(pop), 80);
        int ns = neat_pop_n_species(pop);
        if (gen > 0) /* the initial population is one topology */
            assert_true(ns >= p.min_species && ns <= p.max_species);
        int64_t min_id = INT64_MAX, max_id = 0;
        for (int i = 0; i < 80; i++) {
            const Genome *g = neat_pop_genome(pop, i);
            check_genome(g, p.max_weight);
            min_id = g->id < min_id ? g->id : min_id;
            max_id = g->id > max_id ? g->id : max_id;
            for (int j = 0; j < i; j++)
                assert_true(neat_pop_genome(pop, j)->id != g->id);
            int sid = neat_pop_species_of(pop, i);
            assert_true(sid >= 1);
        }
        assert_true(min_id > last_max_id); /* ids never reused in the run */
        last_max_id = max_id;
        eval_all(pop, fit);
        double gen_best = 0;
        for (int i = 0; i < 80; i++)
            gen_best = fit[i] > gen_best ? fit[i] : gen_best;
        if (gen > 0) /* the previous best's copy was evaluated again */
            assert_true(gen_best >= prev_best);
        prev_best = gen_best;
        assert_int_equal(neat_pop_advance(pop, fit, &st), 0);
        double be;
        assert_non_null(neat_pop_best_ever(pop, &be));
        assert_true(be == gen_best || be > gen_best);
    }
    assert_int_equal(neat_pop_generation(pop), generations);
    neat_pop_destroy(pop);
}

static void test_neat_stagnant_species_removed_but_not_best(void **state)
{
    (void)state;
    /* fitness constant per genome lineage: genomes of the species holding
     * genome 0 at generation 0 get 10, every other genome 1. Nothing
     * improves, so after dropoff_age generations every other species of
     * generation 0 is gone, while the best one lives on. */
    NeatParams p = xor_params(60);
    p.init_hidden = 3;
    p.dynamic_compat = 0;
    p.compat_threshold = 0.6; /* many species from the random initial weights */
    p.dropoff_age = 4;
    p.kill_worst_every = 0;
    p.young_age = 0;
    Status st;
    NeatPop *pop = neat_pop_create(&p, 3, 1, 5, &st);
    assert_non_null(pop);
    int n0 = neat_pop_n_species(pop);
    assert_true(n0 >= 3);
    int best = neat_pop_species_of(pop, 0), initial[60];
    for (int k = 0; k < 60; k++)
        initial[k] = k < n0 ? 0 : -1;
    int n_init = 0;
    for (int i = 0; i < 60; i++) { /* distinct initial species ids */
        int s = neat_pop_species_of(pop, i), dup = 0;
        for (int k = 0; k < n_init; k++)
            dup |= initial[k] == s;
        if (!dup)
            initial[n_init++] = s;
    }
    double fit[60];
    for (int gen = 0; gen < p.dropoff_age + 3; gen++) {
        int best_present = 0;
        for (int i = 0; i < 60; i++) {
            fit[i] = neat_pop_species_of(pop, i) == best ? 10.0 : 1.0;
            best_present |= neat_pop_species_of(pop, i) == best;
        }
        assert_true(best_present);
        assert_int_equal(neat_pop_advance(pop, fit, &st), 0);
    }
    for (int i = 0; i < 60; i++) {
        int s = neat_pop_species_of(pop, i);
        for (int k = 0; k < n_init; k++)
            if (initial[k] != best)
                assert_int_not_equal(s, initial[k]);
    }
    int best_present = 0;
    for (int i = 0; i < 60; i++)
        best_present |= neat_pop_species_of(pop, i) == best;
    assert_true(best_present);
    neat_pop_destroy(pop);
}

static NeatPop *run(const NeatParams *p, uint64_t seed, int gens)
{
    Status st;
    NeatPop *pop = neat_pop_create(p, 3, 1, seed, &st);
    assert_non_null(pop);
    double *fit = malloc((size_t)p->population * sizeof *fit);
    for (int g = 0; g < gens; g++) {
        eval_all(pop, fit);
        assert_int_equal(neat_pop_advance(pop, fit, &st), 0);
    }
    free(fit);
    return pop;
}

static void test_neat_same_seed_identical_after_50_generations(void **state)
{
    (void)state;
    NeatParams p = xor_params(50);
    NeatPop *a = run(&p, 42, 50), *b = run(&p, 42, 50), *c = run(&p, 43, 50);
    assert_true(pop_equal(a, b));
    assert_false(pop_equal(a, c)); /* the comparison can fail */
    neat_pop_destroy(a);
    neat_pop_destroy(b);
    neat_pop_destroy(c);
}

static void test_neat_export_import_identical_next_generation(void **state)
{
    (void)state;
    NeatParams p = xor_params(50);
    p.kill_worst_every = 3; /* exercise every counter */
    Status st;
    NeatPop *a = run(&p, 9, 12);
    Bundle b1, b2;
    bundle_init(&b1);
    bundle_init(&b2);
    assert_int_equal(neat_pop_export(a, &b1, &st), 0);
    NeatPop *b = neat_pop_import(&p, &b1, &st);
    assert_non_null(b);
    assert_true(pop_equal(a, b));
    /* export of the import is the same bundle, array by array */
    assert_int_equal(neat_pop_export(b, &b2, &st), 0);
    assert_int_equal(b1.count, b2.count);
    for (int k = 0; k < b1.count; k++) {
        assert_string_equal(b1.arr[k].name, b2.arr[k].name);
        assert_int_equal(b1.arr[k].n, b2.arr[k].n);
        if (b1.arr[k].n)
            assert_memory_equal(b1.arr[k].data, b2.arr[k].data,
                                b1.arr[k].n * bundle_elem_size(b1.arr[k].type));
    }
    double fit[50];
    for (int g = 0; g < 5; g++) { /* several next generations, both copies */
        eval_all(a, fit);
        assert_int_equal(neat_pop_advance(a, fit, &st), 0);
        assert_int_equal(neat_pop_advance(b, fit, &st), 0);
        assert_true(pop_equal(a, b));
        double fa, fb;
        assert_true(genome_equal(neat_pop_best_ever(a, &fa), neat_pop_best_ever(b, &fb)));
        assert_true(fa == fb);
    }
    neat_pop_destroy(b);

    /* refusals, one line each */
    NeatParams q = p;
    q.population = 51;
    assert_null(neat_pop_import(&q, &b1, &st));
    assert_int_equal(st.code, ST_REFUSED);
    assert_non_null(strstr(st.msg, "population"));
    BundleArray *cin = NULL;
    for (int k = 0; k < b1.count; k++)
        if (strcmp(b1.arr[k].name, "conn/out") == 0)
            cin = &b1.arr[k];
    assert_non_null(cin);
    int64_t saved = ((int64_t *)cin->data)[0];
    ((int64_t *)cin->data)[0] = 999999; /* a dangling link */
    assert_null(neat_pop_import(&p, &b1, &st));
    assert_int_equal(st.code, ST_FORMAT);
    assert_non_null(strstr(st.msg, "connection"));
    ((int64_t *)cin->data)[0] = saved;
    cin->n--; /* truncated table */
    assert_null(neat_pop_import(&p, &b1, &st));
    assert_int_equal(st.code, ST_FORMAT);
    cin->n++;
    assert_non_null(b = neat_pop_import(&p, &b1, &st));
    neat_pop_destroy(b);
    Bundle empty;
    bundle_init(&empty);
    assert_null(neat_pop_import(&p, &empty, &st));
    assert_non_null(strstr(st.msg, "meta"));
    bundle_free(&b1);
    bundle_free(&b2);
    neat_pop_destroy(a);
}

static void test_neat_advance_refuses_bad_fitness(void **state)
{
    (void)state;
    NeatParams p = xor_params(20);
    Status st;
    NeatPop *a = neat_pop_create(&p, 3, 1, 1, &st), *b = neat_pop_create(&p, 3, 1, 1, &st);
    double fit[20];
    for (int i = 0; i < 20; i++)
        fit[i] = 1.0;
    fit[7] = NAN;
    assert_int_equal(neat_pop_advance(a, fit, &st), ST_INVALID);
    assert_non_null(strstr(st.msg, "genome 7"));
    fit[7] = -1.0;
    assert_int_equal(neat_pop_advance(a, fit, &st), ST_INVALID);
    assert_true(pop_equal(a, b)); /* unchanged */
    neat_pop_destroy(a);
    neat_pop_destroy(b);
    neat_pop_destroy(NULL);
}

static void test_neat_initial_population_shape(void **state)
{
    (void)state;
    /* the paper: fully connected through one hidden layer; GRN shape */
    NeatParams p = defaults();
    p.population = 10;
    Status st;
    NeatPop *pop = neat_pop_create(&p, 6, 7, 3, &st);
    assert_non_null(pop);
    for (int i = 0; i < 10; i++) {
        const Genome *g = neat_pop_genome(pop, i);
        assert_int_equal(genome_count_hidden(g), p.init_hidden);
        assert_int_equal(g->n_conns, 6 * p.init_hidden + p.init_hidden * 7);
        assert_int_equal(g->nodes[6].act, ACT_SIGNED_SIGMOID);
        for (int c = 0; c < g->n_conns; c++) {
            assert_int_equal(g->conns[c].innov, neat_pop_genome(pop, 0)->conns[c].innov);
            assert_true(fabs(g->conns[c].weight) <= p.init_weight);
        }
        if (i > 0) /* random weights: not all the same genome */
            assert_true(g->conns[0].weight != neat_pop_genome(pop, 0)->conns[0].weight);
    }
    neat_pop_destroy(pop);
}

static void test_neat_genome_random_deterministic_and_valid(void **state)
{
    (void)state;
    NeatParams p = defaults();
    Status st;
    Genome a, b, c;
    genome_init(&a);
    genome_init(&b);
    genome_init(&c);
    assert_int_equal(neat_genome_random(&p, 6, 7, 77, 200, &a, &st), 0);
    assert_int_equal(neat_genome_random(&p, 6, 7, 77, 200, &b, &st), 0);
    assert_int_equal(neat_genome_random(&p, 6, 7, 78, 200, &c, &st), 0);
    assert_true(genome_equal(&a, &b));
    assert_false(genome_equal(&a, &c));
    check_genome(&a, p.max_weight);
    check_genome(&c, p.max_weight);
    assert_true(genome_count_hidden(&a) > p.init_hidden); /* mutations added structure */
    genome_free(&a);
    genome_free(&b);
    genome_free(&c);
}

/* ---- NEAT 2002 behaviours (config keys) ---- */

static void test_neat_innovations_cleared_each_generation(void **state)
{
    (void)state;
    /* neat_innov_clear forgets the records but not the counters: the same
     * structural mutation gets fresh numbers afterwards */
    NeatInnovDb db;
    assert_int_equal(neat_innov_init(&db, 4, 0), 0);
    int64_t first = neat_innov_link(&db, 0, 3);
    assert_int_equal(neat_innov_link(&db, 0, 3), first);
    int32_t next_node = db.next_node;
    neat_innov_clear(&db);
    assert_int_equal(db.n, 0);
    assert_int_equal(db.next_node, next_node);
    int64_t again = neat_innov_link(&db, 0, 3);
    assert_true(again > first);
    assert_int_equal(neat_innov_link(&db, 0, 3), again); /* reused within the generation */
    neat_innov_free(&db);

    /* in a population: with innovations_forever off every record in the db
     * was made by the last reproduction, so each link record's number is at
     * least the counter before that advance; genomes stay valid; the run is
     * deterministic */
    NeatParams p = xor_params(60);
    p.innovations_forever = 0;
    Status st;
    NeatPop *a = neat_pop_create(&p, 3, 1, 11, &st), *b = neat_pop_create(&p, 3, 1, 11, &st);
    assert_non_null(a);
    assert_non_null(b);
    double fit[60];
    int records = 0;
    for (int g = 0; g < 20; g++) {
        int64_t before = a->db.next_innov;
        eval_all(a, fit);
        assert_int_equal(neat_pop_advance(a, fit, &st), 0);
        eval_all(b, fit);
        assert_int_equal(neat_pop_advance(b, fit, &st), 0);
        for (int r = 0; r < a->db.n; r++)
            if (a->db.kind[r] == NEAT_INNOV_LINK)
                assert_true(a->db.value[r] >= before);
        records += a->db.n;
        for (int i = 0; i < 60; i++)
            check_genome(neat_pop_genome(a, i), p.max_weight);
    }
    assert_true(records > 0); /* structure was added at all */
    assert_true(pop_equal(a, b));
    neat_pop_destroy(a);
    neat_pop_destroy(b);
}

static void test_neat_mutation_scheme_neat2002_structure_keeps_weights(void **state)
{
    (void)state;
    NeatParams p = xor_params(10);
    p.mutation_scheme = NEAT_MUT_NEAT2002;
    p.p_add_node = 1.0; /* always fires: the child gets a node and no weight change */
    p.p_add_link = 1.0;
    p.p_mutate_weights = 1.0;
    p.split_keeps_disabled = 1;
    NeatInnovDb db;
    assert_int_equal(neat_innov_init(&db, 4, 0), 0);
    Rng rng;
    rng_stream(&rng, 5, 0, 0, RNG_PURPOSE_TEST);
    Genome g, orig;
    genome_init(&g);
    genome_init(&orig);
    for (int t = 0; t < 50; t++) {
        genome_free(&g);
        genome_init(&g);
        assert_int_equal(neat_genome_initial(&g, &p, 3, 1, &db, &rng), 0);
        assert_int_equal(genome_copy(&orig, &g), 0);
        assert_int_equal(neat_mutate(&g, &p, &db, &rng), 1);
        assert_int_equal(genome_count_hidden(&g), 1);
        assert_int_equal(g.n_conns, orig.n_conns + 2);
        /* the old genes keep their weights bit for bit (no tolerance: no
         * arithmetic touches them) */
        for (int c = 0; c < orig.n_conns; c++) {
            int k = genome_find_link(&g, orig.conns[c].in, orig.conns[c].out);
            assert_true(k >= 0);
            assert_memory_equal(&g.conns[k].weight, &orig.conns[c].weight, sizeof(double));
        }
        check_genome(&g, p.max_weight);
    }
    /* no structural operator fires: the weights change, the structure not */
    p.p_add_node = p.p_add_link = p.p_remove_link = 0;
    assert_int_equal(genome_copy(&orig, &g), 0);
    assert_int_equal(neat_mutate(&g, &p, &db, &rng), 1);
    assert_int_equal(g.n_conns, orig.n_conns);
    int changed = 0;
    for (int c = 0; c < g.n_conns; c++)
        changed += g.conns[c].weight != orig.conns[c].weight;
    assert_true(changed > 0);
    genome_free(&g);
    genome_free(&orig);
    neat_innov_free(&db);
}

static void test_neat_weight_dist_uniform_and_new_link_power(void **state)
{
    (void)state;
    NeatParams p = defaults();
    Rng rng;
    rng_stream(&rng, 6, 0, 0, RNG_PURPOSE_TEST);
    /* P(|x| > power/2): uniform 0.5, triangular 0.25. 10^5 draws: the
     * fraction's s.d. is <= 0.0016, so 0.01 is over 6 s.d. */
    const int n = 100000;
    for (int dist = 0; dist <= 1; dist++) {
        p.weight_dist = dist;
        int far = 0;
        double sum = 0;
        for (int i = 0; i < n; i++) {
            double x = neat_weight_draw(&p, &rng, 2.5);
            assert_true(fabs(x) <= 2.5);
            far += fabs(x) > 1.25;
            sum += x;
        }
        double want = dist == NEAT_WDIST_UNIFORM ? 0.5 : 0.25;
        assert_true(fabs((double)far / n - want) < 0.01);
        assert_true(fabs(sum / n) < 0.02); /* mean 0; s.d. of the mean <= 0.0046 */
    }
    /* new links take new_link_power (< 0: weight_replace_power) */
    for (int k = 0; k <= 1; k++) {
        p = xor_params(10);
        p.weight_replace_power = 8.0;
        p.new_link_power = k == 0 ? 0.5 : -1.0;
        NeatInnovDb db;
        assert_int_equal(neat_innov_init(&db, 4, 0), 0);
        Genome g, before;
        genome_init(&g);
        genome_init(&before);
        int added = 0, big = 0;
        for (int t = 0; t < 200; t++) {
            genome_free(&g);
            genome_init(&g);
            assert_int_equal(neat_genome_initial(&g, &p, 3, 1, &db, &rng), 0);
            assert_int_equal(neat_mutate_add_node(&g, &p, &db, &rng), 1);
            assert_int_equal(genome_copy(&before, &g), 0);
            if (neat_mutate_add_link(&g, &p, &db, &rng) != 1 || g.n_conns == before.n_conns)
                continue; /* none legal, or a disabled gene came back */
            for (int c = 0; c < g.n_conns; c++)
                if (genome_find_link(&before, g.conns[c].in, g.conns[c].out) < 0) {
                    added++;
                    big += fabs(g.conns[c].weight) > 0.5;
                }
        }
        assert_true(added > 20);
        if (k == 0)
            assert_int_equal(big, 0);
        else
            assert_true(big > 0);
        genome_free(&g);
        genome_free(&before);
        neat_innov_free(&db);
    }
}

/* NEAT 2002's code: a genome under 15 genes splits its oldest enabled
 * non-bias link with P 0.7, the next with 0.21, and nothing with 0.09
 * (past the last); uniform otherwise. Never a bias link. */
static void test_neat_split_old_first(void **state)
{
    (void)state;
    for (int old = 0; old <= 1; old++) {
        NeatParams p = xor_params(10);
        p.split_keeps_disabled = 1;
        p.split_old_first = old;
        Rng rng;
        rng_stream(&rng, 11, 0, 0, RNG_PURPOSE_TEST);
        NeatInnovDb db;
        assert_int_equal(neat_innov_init(&db, 4, 0), 0);
        const int n = 3000;
        int hits[3] = {0, 0, 0}; /* first input's link, second's, none */
        for (int t = 0; t < n; t++) {
            Genome g;
            genome_init(&g);
            assert_int_equal(neat_genome_initial(&g, &p, 3, 1, &db, &rng), 0);
            int r = neat_mutate_add_node(&g, &p, &db, &rng);
            int split = -1;
            for (int c = 0; c < g.n_conns; c++)
                if (!g.conns[c].enabled)
                    split = c;
            if (r == 0) {
                assert_int_equal(split, -1);
                hits[2]++;
            } else {
                assert_int_equal(r, 1);
                int k = genome_node_index(&g, g.conns[split].in);
                assert_int_not_equal(g.nodes[k].kind, NODE_BIAS);
                hits[g.conns[split].in == 1 ? 0 : 1]++;
            }
            genome_free(&g);
        }
        neat_innov_free(&db);
        /* s.d. of each fraction <= 0.0092: bounds over 3 s.d. */
        double f0 = (double)hits[0] / n, f2 = (double)hits[2] / n;
        if (old) {
            assert_true(fabs(f0 - 0.7) < 0.03 && fabs(f2 - 0.09) < 0.03);
        } else {
            assert_true(fabs(f0 - 0.5) < 0.03);
            assert_int_equal(hits[2], 0);
        }
    }
}

/* link_reenable false: add-link never revives a disabled gene (NEAT 2002's
 * code); true: it sometimes does. */
static void test_neat_link_reenable(void **state)
{
    (void)state;
    for (int re = 0; re <= 1; re++) {
        NeatParams p = xor_params(10);
        p.split_keeps_disabled = 1;
        p.link_reenable = re;
        Rng rng;
        rng_stream(&rng, 12, 0, 0, RNG_PURPOSE_TEST);
        NeatInnovDb db;
        assert_int_equal(neat_innov_init(&db, 4, 0), 0);
        int revived = 0;
        for (int t = 0; t < 300; t++) {
            Genome g;
            genome_init(&g);
            assert_int_equal(neat_genome_initial(&g, &p, 3, 1, &db, &rng), 0);
            assert_int_equal(neat_mutate_add_node(&g, &p, &db, &rng), 1);
            int before = genome_count_enabled(&g);
            assert_true(neat_mutate_add_link(&g, &p, &db, &rng) >= 0);
            int disabled = 0;
            for (int c = 0; c < g.n_conns; c++)
                disabled += !g.conns[c].enabled;
            revived += disabled == 0 && genome_count_enabled(&g) > before;
            genome_free(&g);
        }
        neat_innov_free(&db);
        if (re)
            assert_true(revived > 0);
        else
            assert_int_equal(revived, 0);
    }
}

/* species_parent_first false: a child joins the first compatible species
 * in creation order, whatever its parent's species (NEAT 2002's code). */
static void test_neat_species_parent_first(void **state)
{
    (void)state;
    for (int pf = 0; pf <= 1; pf++) {
        NeatParams p = xor_params(4);
        p.dynamic_compat = 0;
        p.compat_threshold = 0.0; /* every genome founds its own species */
        p.species_parent_first = pf;
        Status st;
        memset(&st, 0, sizeof st);
        NeatPop *pop = neat_pop_create(&p, 3, 1, 5, &st);
        assert_non_null(pop);
        assert_int_equal(neat_pop_n_species(pop), 4);
        int32_t last = pop->species[3].id, hint[4];
        for (int i = 0; i < 4; i++)
            hint[i] = last;
        pop->threshold = 1e6; /* now everything is compatible with everything */
        assert_int_equal(neat_speciate(pop, hint), 0);
        assert_int_equal(neat_pop_n_species(pop), 1);
        for (int i = 0; i < 4; i++)
            assert_int_equal(neat_pop_species_of(pop, i), pf ? last : 1);
        neat_pop_destroy(pop);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_neat_innovation_reuse),
        cmocka_unit_test(test_neat_crossover_alignment),
        cmocka_unit_test(test_neat_crossover_repairs_cycle),
        cmocka_unit_test(test_neat_random_ops_never_cycle),
        cmocka_unit_test(test_neat_compat_hand_computed),
        cmocka_unit_test(test_neat_population_invariants_over_100_generations),
        cmocka_unit_test(test_neat_stagnant_species_removed_but_not_best),
        cmocka_unit_test(test_neat_same_seed_identical_after_50_generations),
        cmocka_unit_test(test_neat_export_import_identical_next_generation),
        cmocka_unit_test(test_neat_advance_refuses_bad_fitness),
        cmocka_unit_test(test_neat_initial_population_shape),
        cmocka_unit_test(test_neat_genome_random_deterministic_and_valid),
        cmocka_unit_test(test_neat_innovations_cleared_each_generation),
        cmocka_unit_test(test_neat_mutation_scheme_neat2002_structure_keeps_weights),
        cmocka_unit_test(test_neat_weight_dist_uniform_and_new_link_power),
        cmocka_unit_test(test_neat_split_old_first),
        cmocka_unit_test(test_neat_link_reenable),
        cmocka_unit_test(test_neat_species_parent_first),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
