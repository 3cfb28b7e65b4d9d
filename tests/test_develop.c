/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_develop.c - development rules one at a time with hand-built GRNs
 * (closed-form expectations), then the invariants on random genomes: one
 * piece after every step, neighbour sets equal to re-triangulating every
 * step, the cap and the created-cell counter, determinism, and resuming
 * from the saved larval state. */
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
#include "worker/delaunay.h"
#include "worker/develop/dev.h"
#include "worker/develop/dev_internal.h" /* the kept cos and sin (thc) */
#include "worker/sim/sim.h"

#define OUT(j) (DEV_N_INPUTS + (j)) /* node id of output j */

static int64_t innov_counter;

/* A GRN with no links: every output is exactly 0 (signed sigmoid of 0),
 * so cells never inhibit, never die, and divide at angle 0. */
static void empty_grn(Genome *g)
{
    genome_init(g);
    assert_int_equal(genome_make_io(g, DEV_N_INPUTS, DEV_N_OUTPUTS, 1, ACT_SIGNED_SIGMOID), 0);
}

static void link(Genome *g, int in, int out_node, double w)
{
    assert_true(genome_add_conn(g, ++innov_counter, in, out_node, w, 1) >= 0);
}

typedef struct Fixture {
    DevParams dp;
    SimParams sp;
    DevEmbryo *e;
    Net net;
} Fixture;

static void fixture_open(Fixture *f, const Genome *g, int max_cells)
{
    dev_params_default(&f->dp);
    sim_params_default(&f->sp);
    f->dp.max_cells = max_cells;
    Status st;
    f->e = dev_create(&f->dp, &f->sp, &st);
    if (!f->e)
        fail_msg("dev_create: %s", st.msg);
    assert_int_equal(net_build(&f->net, g, f->dp.sigmoid_slope, max_cells, &st), 0);
}

static void fixture_close(Fixture *f)
{
    dev_destroy(f->e);
    net_free(&f->net);
}

static void run(Fixture *f, int steps)
{
    Status st;
    if (dev_run(f->e, &f->net, steps, &st) != 0)
        fail_msg("dev_run: %s", st.msg);
}

static int connected(const DevEmbryo *e)
{
    int n = dev_n_cells(e);
    if (n <= 1)
        return 1;
    const int32_t *a, *b;
    int m = dev_links(e, &a, &b);
    int *lab = malloc((size_t)n * sizeof *lab);
    for (int i = 0; i < n; i++)
        lab[i] = i;
    /* union by repeated relaxation: small n, simple and obviously right */
    for (int changed = 1; changed;) {
        changed = 0;
        for (int l = 0; l < m; l++) {
            int lo = lab[a[l]] < lab[b[l]] ? lab[a[l]] : lab[b[l]];
            if (lab[a[l]] != lo || lab[b[l]] != lo) {
                lab[a[l]] = lab[b[l]] = lo;
                changed = 1;
            }
        }
    }
    int ok = 1;
    for (int i = 0; i < n; i++)
        ok &= lab[i] == 0;
    free(lab);
    return ok;
}

static void test_develop_always_inhibit_stays_one_cell(void **state)
{
    (void)state;
    Genome g;
    empty_grn(&g);
    link(&g, DEV_IN_BIAS, OUT(DEV_OUT_INHIBIT), 5.0); /* out = 0.987 > 0 */
    Fixture f;
    fixture_open(&f, &g, 256);
    run(&f, 1200);
    assert_int_equal(dev_n_cells(f.e), 1);
    assert_int_equal(dev_cells_created(f.e), 1);
    assert_int_equal(dev_step(f.e), 1200);
    /* one disc, no springs, no forces: it never moves */
    assert_true(dev_x(f.e)[0] == 0.0 && dev_y(f.e)[0] == 0.0);
    fixture_close(&f);
    genome_free(&g);
}

/* Snapshots of the embryo right after chosen updates. */
typedef struct Snap {
    int want_step, n;
    double x[16], y[16];
} Snap;

static void snap_observer(const DevEmbryo *e, int step, void *user)
{
    Snap *s = user;
    for (int k = 0; k < 4; k++)
        if (s[k].want_step == step) {
            s[k].n = dev_n_cells(e);
            for (int i = 0; i < s[k].n && i < 16; i++) {
                s[k].x[i] = dev_x(e)[i];
                s[k].y[i] = dev_y(e)[i];
            }
        }
}

static void test_develop_angle_zero_grows_a_straight_chain(void **state)
{
    (void)state;
    /* angle 0: every daughter goes the way its neighbours point (+x);
     * the mother's spot is taken, so only the tip divides: one cell per
     * update, all on y = 0, one diameter apart (springs at rest: no
     * motion at all, so the positions are exact) */
    Genome g;
    empty_grn(&g);
    Fixture f;
    fixture_open(&f, &g, 256);
    run(&f, 1200);
    int n = dev_n_cells(f.e);
    assert_int_equal(n, 1200 / 30 + 1);
    for (int i = 0; i < n; i++) {
        assert_true(dev_y(f.e)[i] == 0.0);
        assert_true(dev_x(f.e)[i] == (double)i);
        assert_int_equal(dev_birth(f.e)[i], i == 0 ? 0 : 30 * (i - 1));
    }
    assert_true(connected(f.e));
    fixture_close(&f);
    genome_free(&g);
}

static void test_develop_angle_rule_is_relative_to_neighbours(void **state)
{
    (void)state;
    /* angle output 0.5 (weight ln 3 on the bias: 2/(1+1/3)-1 = 1/2) turns
     * each division a quarter turn from the neighbours' mean orientation:
     * update 0: the lone cell (orientation 0) buds up to (0, 1), both now
     * point up (pi/2); update 30: each sees the other pointing up and
     * turns to pi: buds at (-1, 0) and (-1, 1). A 2 x 2 square, doubled
     * twice. */
    Genome g;
    empty_grn(&g);
    link(&g, DEV_IN_BIAS, OUT(DEV_OUT_ANGLE), log(3.0));
    Fixture f;
    fixture_open(&f, &g, 256);
    Snap s[4] = {{0, 0, {0}, {0}}, {30, 0, {0}, {0}}, {-1, 0, {0}, {0}}, {-1, 0, {0}, {0}}};
    dev_set_observer(f.e, snap_observer, s);
    run(&f, 31);
    assert_int_equal(s[0].n, 2);
    assert_int_equal(s[1].n, 4);
    /* tolerance 1e-12 L: cos(pi/2) = 6e-17 and the springs start at rest
     * to that precision, so nothing moves by more than rounding */
    const double ex[4] = {0, 0, -1, -1}, ey[4] = {0, 1, 0, 1};
    for (int i = 0; i < 4; i++) {
        assert_true(fabs(s[1].x[i] - ex[i]) < 1e-12);
        assert_true(fabs(s[1].y[i] - ey[i]) < 1e-12);
    }
    assert_true(fabs(s[0].x[1]) < 1e-12 && fabs(s[0].y[1] - 1.0) < 1e-12);
    fixture_close(&f);
    genome_free(&g);
}

static void test_develop_never_inhibit_fills_to_the_cap(void **state)
{
    (void)state;
    Genome g;
    empty_grn(&g);
    link(&g, DEV_IN_BIAS, OUT(DEV_OUT_ANGLE), log(3.0));
    /* (free space runs out for a constant angle at ~15 cells: only cells
     * facing outward can divide; a cap below that is reached) */
    Fixture f;
    fixture_open(&f, &g, 12);
    int prev = 1, reached = -1;
    for (int s = 0; s < 1200; s++) {
        run(&f, 1);
        int n = dev_n_cells(f.e);
        assert_true(n >= prev);  /* nothing dies */
        assert_true(n <= 12);    /* the cap */
        assert_int_equal(dev_cells_created(f.e), n); /* every cell ever made is alive */
        if (n == 12 && reached < 0)
            reached = s;
        prev = n;
    }
    assert_true(reached >= 0);
    assert_int_equal(dev_n_cells(f.e), 12);
    fixture_close(&f);
    genome_free(&g);
}

static void test_develop_apoptosis_and_created_counter(void **state)
{
    (void)state;
    /* apoptosis = sigmoid(20 x): every cell right of the first dies at the
     * next update; the first cell (x = 0, output exactly 0: not > 0)
     * lives and divides into the freed spot each time. 40 updates: 41
     * cells created, 39 died, 2 alive (the first and the newest). */
    Genome g;
    empty_grn(&g);
    link(&g, DEV_IN_X, OUT(DEV_OUT_APOPTOSIS), 20.0);
    Fixture f;
    fixture_open(&f, &g, 256);
    run(&f, 1200);
    assert_int_equal(dev_cells_created(f.e), 41);
    assert_int_equal(dev_cells_died(f.e), 39);
    assert_int_equal(dev_n_cells(f.e), 2);
    assert_int_equal(dev_cells_detached(f.e), 0);
    assert_int_equal(dev_birth(f.e)[1], 1170);
    fixture_close(&f);
    genome_free(&g);
}

static void test_develop_apoptosis_never_splits_the_embryo(void **state)
{
    (void)state;
    /* a chain of 11 (inhibit from step 300 on), then from step 600 the
     * middle cell (x = 5) wants to die: removing it would cut the chain,
     * so the death is refused, at every update. */
    Genome g;
    empty_grn(&g);
    g.nodes[DEV_N_INPUTS + DEV_OUT_INHIBIT].act = ACT_LINEAR;
    link(&g, DEV_IN_TIME, OUT(DEV_OUT_INHIBIT), 100.0);
    link(&g, DEV_IN_BIAS, OUT(DEV_OUT_INHIBIT), -100.0 * 290.0 / 1200.0); /* > 0 after step 290 */
    /* h1 = s(400 (X - 4.5/8)), h2 = s(400 (X - 5.5/8)) with X = x / 8:
     * h1 - h2 = 2 (to 1e-40) at x = 5, 0 at other integers; the gate
     * h3 = s(400 (t - 0.49)) is -1 before step 588, +1 after; apoptosis
     * = h1 - h2 + h3 - 2 is > 0 only for the x = 5 cell after 588 */
    assert_true(genome_add_node(&g, 60, NODE_HIDDEN, ACT_SIGNED_SIGMOID) >= 0);
    assert_true(genome_add_node(&g, 61, NODE_HIDDEN, ACT_SIGNED_SIGMOID) >= 0);
    assert_true(genome_add_node(&g, 62, NODE_HIDDEN, ACT_SIGNED_SIGMOID) >= 0);
    link(&g, DEV_IN_X, 60, 400.0);
    int64_t bump_lo = innov_counter + 1;
    link(&g, DEV_IN_BIAS, 60, -400.0 * 4.5 / 8.0);
    link(&g, DEV_IN_X, 61, 400.0);
    int64_t bump_hi = innov_counter + 1;
    link(&g, DEV_IN_BIAS, 61, -400.0 * 5.5 / 8.0);
    link(&g, DEV_IN_TIME, 62, 400.0);
    link(&g, DEV_IN_BIAS, 62, -400.0 * 0.49);
    g.nodes[DEV_N_INPUTS + DEV_OUT_APOPTOSIS].act = ACT_LINEAR;
    link(&g, 60, OUT(DEV_OUT_APOPTOSIS), 1.0);
    link(&g, 61, OUT(DEV_OUT_APOPTOSIS), -1.0);
    link(&g, 62, OUT(DEV_OUT_APOPTOSIS), 1.0);
    link(&g, DEV_IN_BIAS, OUT(DEV_OUT_APOPTOSIS), -2.0);
    Fixture f;
    fixture_open(&f, &g, 256);
    run(&f, 1200);
    assert_int_equal(dev_n_cells(f.e), 11);
    assert_int_equal(dev_cells_died(f.e), 0);
    assert_true(connected(f.e));
    fixture_close(&f);
    /* the same bump at the tip (x = 10): a leaf may die, and does */
    g.conns[genome_conn_index(&g, bump_lo)].weight = -400.0 * 9.5 / 8.0;
    g.conns[genome_conn_index(&g, bump_hi)].weight = -400.0 * 10.5 / 8.0;
    fixture_open(&f, &g, 256);
    run(&f, 1200);
    assert_int_equal(dev_cells_died(f.e), 1);
    assert_int_equal(dev_n_cells(f.e), 10);
    fixture_close(&f);
    genome_free(&g);
}

static void test_develop_morphogen_input_is_the_neighbour_mean(void **state)
{
    (void)state;
    /* a static chain (angle 0, inhibited after step 150); morphogen 1
     * output = X input (linear), morphogen 2 output = -X; the period
     * output reads the morphogen 1 input, the phase output morphogen 2.
     * Cell i sits at x = i (exact), X = i / 8, so the period of cell i is
     * the mean of its chain neighbours' i -+ 1 over 8. */
    Genome g;
    empty_grn(&g);
    for (int j = 0; j < DEV_N_OUTPUTS; j++)
        g.nodes[DEV_N_INPUTS + j].act = ACT_LINEAR;
    link(&g, DEV_IN_TIME, OUT(DEV_OUT_INHIBIT), 100.0);
    link(&g, DEV_IN_BIAS, OUT(DEV_OUT_INHIBIT), -100.0 * 150.0 / 1200.0);
    link(&g, DEV_IN_X, OUT(DEV_OUT_MORPH1), 1.0);
    link(&g, DEV_IN_X, OUT(DEV_OUT_MORPH2), -1.0);
    link(&g, DEV_IN_MORPH1, OUT(DEV_OUT_PERIOD), 1.0);
    link(&g, DEV_IN_MORPH2, OUT(DEV_OUT_PHASE), 1.0);
    Fixture f;
    fixture_open(&f, &g, 256);
    run(&f, 600);
    DevCell c[16];
    int n = dev_cells(f.e, &f.net, c, 16);
    /* inhibit = 100 t - 12.5 is > 0 from step 180 on: divisions at the
     * updates 0, 30, ..., 150 make 7 cells */
    assert_int_equal(n, 7);
    for (int i = 0; i < n; i++) {
        double mean = 0;
        int deg = 0;
        if (i > 0)
            mean += (i - 1) / 8.0, deg++;
        if (i < n - 1)
            mean += (i + 1) / 8.0, deg++;
        mean /= deg;
        /* 1e-15: X = i / 8 and their means are exact in binary; only
         * the dot products' additions of exact zeros intervene */
        assert_true(fabs(c[i].period - mean) < 1e-15);
        assert_true(fabs(c[i].phase + mean) < 1e-15);
        assert_int_equal(c[i].id, i);
    }
    fixture_close(&f);
    genome_free(&g);
}

/* ---- random genomes ------------------------------------------------------ */

/* A NEAT-like random GRN: every input linked to every output with a
 * random weight, some links split by hidden nodes, strong enough weights
 * that cells differ. Acyclic by construction (splits only). */
static void random_grn(Genome *g, Rng *r, int n_splits)
{
    empty_grn(g);
    for (int i = 0; i < DEV_N_INPUTS; i++)
        for (int j = 0; j < DEV_N_OUTPUTS; j++)
            link(g, i, OUT(j), rng_range(r, -3, 3));
    for (int s = 0; s < n_splits; s++) {
        int c = (int)rng_below(r, g->n_conns);
        if (!g->conns[c].enabled)
            continue;
        int32_t in = g->conns[c].in, out = g->conns[c].out, h = 100 + s;
        double w = g->conns[c].weight;
        g->conns[c].enabled = 0;
        assert_true(genome_add_node(g, h, NODE_HIDDEN, ACT_SIGNED_SIGMOID) >= 0);
        link(g, in, h, 1.0);
        link(g, h, out, w);
    }
}

/* Links of a fresh triangulation of the current centres, cut at
 * link_factor diameters, compared with the embryo's. */
static void assert_links_fresh(const DevEmbryo *e, double link_factor)
{
    int n = dev_n_cells(e);
    static int32_t tri[3 * 600], ea[900], eb[900];
    DtResult r;
    Status st;
    assert_int_equal(dt_triangulate(dev_x(e), dev_y(e), n, tri, 600, ea, eb, 900, &r, &st), 0);
    const int32_t *a, *b;
    int m = dev_links(e, &a, &b), k = 0;
    const double *x = dev_x(e), *y = dev_y(e);
    for (int i = 0; i < r.n_edges; i++) {
        double dx = x[eb[i]] - x[ea[i]], dy = y[eb[i]] - y[ea[i]];
        if (dx * dx + dy * dy > link_factor * link_factor)
            continue;
        if (k >= m || a[k] != ea[i] || b[k] != eb[i])
            fail_msg("step %d: link %d differs from a fresh triangulation", dev_step(e), k);
        k++;
    }
    assert_int_equal(k, m);
}

/* Runs g for 1200 steps (lazy, no checks) to see whether it is worth a
 * checked run: final live cells and deaths. */
static void screen(const Genome *g, int *cells, int *died)
{
    Fixture f;
    fixture_open(&f, g, 256);
    run(&f, 1200);
    *cells = dev_n_cells(f.e);
    *died = dev_cells_died(f.e);
    fixture_close(&f);
}

/* Next random genome (from r) that ends with >= min_cells live cells or
 * (want_deaths) has deaths; 0 if none within 400 draws. */
static int next_interesting(Rng *r, Genome *g, int min_cells, int want_deaths)
{
    for (int k = 0; k < 400; k++) {
        random_grn(g, r, 4);
        int cells, died;
        screen(g, &cells, &died);
        if (cells >= min_cells || (want_deaths && died > 0 && cells >= 10))
            return 1;
        genome_free(g);
    }
    return 0;
}

static void test_develop_random_genomes_one_piece_and_fresh_neighbours(void **state)
{
    (void)state;
    Rng r;
    rng_stream(&r, 11, 0, 0, RNG_PURPOSE_TEST);
    int n_check = getenv("MM_SANITIZED") ? 2 : 6, big = 0, deaths = 0, max_cells = 0;
    for (int k = 0; k < n_check; k++) {
        Genome g;
        assert_true(next_interesting(&r, &g, k % 2 ? 10 : 60, k % 2));
        Fixture f;
        fixture_open(&f, &g, 256);
        for (int s = 0; s < 1200; s++) {
            run(&f, 1);
            assert_true(connected(f.e));
            assert_links_fresh(f.e, f.dp.link_factor);
            assert_true(dev_n_cells(f.e) <= 256);
            assert_int_equal(dev_n_cells(f.e) + dev_cells_died(f.e) + dev_cells_detached(f.e),
                             dev_cells_created(f.e));
        }
        big += dev_n_cells(f.e) >= 60;
        deaths += dev_cells_died(f.e) > 0;
        if (dev_n_cells(f.e) > max_cells)
            max_cells = dev_n_cells(f.e);
        fixture_close(&f);
        genome_free(&g);
    }
    print_message("checked %d genomes every step: %d with >= 60 cells (max %d), %d with deaths\n",
                  n_check, big, max_cells, deaths);
    /* not vacuous: large embryos and deaths were among them */
    assert_true(big >= 1);
    assert_true(deaths >= 1);
}

static void hash_state(const DevEmbryo *e, uint64_t *h)
{
    int n = dev_n_cells(e);
    *h = cfg_fnv1a(dev_x(e), (size_t)n * sizeof(double), *h);
    *h = cfg_fnv1a(dev_y(e), (size_t)n * sizeof(double), *h);
    *h = cfg_fnv1a(dev_birth(e), (size_t)n * sizeof(int32_t), *h);
}

/* Same genome, lazy (the kept mesh) vs eager triangulation (CGAL after
 * every step), and a second run: same bits; the lazy run calls CGAL a
 * handful of times. */
static void test_develop_lazy_triangulation_is_bit_identical_and_deterministic(void **state)
{
    (void)state;
    Rng r;
    rng_stream(&r, 12, 0, 0, RNG_PURPOSE_TEST);
    int64_t total_flips = 0;
    for (int k = 0; k < 3; k++) {
        Genome g;
        assert_true(next_interesting(&r, &g, 40, 0));
        uint64_t h[3] = {CFG_FNV_OFFSET, CFG_FNV_OFFSET, CFG_FNV_OFFSET};
        int64_t ntri[3], flips = 0;
        for (int v = 0; v < 3; v++) {
            Fixture f;
            fixture_open(&f, &g, 256);
            dev_destroy(f.e);
            f.dp.lazy_triangulation = v != 1;
            f.e = dev_create(&f.dp, &f.sp, NULL);
            run(&f, 1200);
            hash_state(f.e, &h[v]);
            ntri[v] = dev_times(f.e).n_triangulations;
            if (v == 0)
                flips = dev_times(f.e).n_flip_repairs;
            fixture_close(&f);
        }
        assert_true(h[0] == h[1]); /* lazy == eager, bit for bit */
        assert_true(h[0] == h[2]); /* and a second lazy run */
        assert_true(ntri[0] == ntri[2]);
        /* eager triangulates after every step; lazy keeps one mesh for
         * the whole life (births, deaths and moves applied to it) and
         * calls CGAL only at the start and on a fallback */
        assert_true(ntri[1] >= 1200);
        assert_true(ntri[0] < ntri[1] / 20);
        print_message("triangulations lazy %lld (+%lld flip repairs), eager %lld\n",
                      (long long)ntri[0], (long long)flips, (long long)ntri[1]);
        total_flips += flips;
        genome_free(&g);
    }
    assert_true(total_flips > 0); /* the flip-repair path was exercised */
}

/* The cap on random genomes: with max_cells 48, embryos that reach it stay
 * there (no birth beyond it, whatever the GRN says) and the counters
 * balance at every step. */
static void test_develop_cap_holds_for_random_genomes(void **state)
{
    (void)state;
    Rng r;
    rng_stream(&r, 14, 0, 0, RNG_PURPOSE_TEST);
    int at_cap = 0;
    for (int k = 0; k < 300 && at_cap < 2; k++) {
        Genome g;
        random_grn(&g, &r, 2);
        Fixture f;
        fixture_open(&f, &g, 48);
        int hit = 0;
        for (int s = 0; s < 1200; s++) {
            run(&f, 1);
            int n = dev_n_cells(f.e);
            assert_true(n <= 48);
            assert_int_equal(n + dev_cells_died(f.e) + dev_cells_detached(f.e), dev_cells_created(f.e));
            hit |= n == 48;
        }
        at_cap += hit;
        fixture_close(&f);
        genome_free(&g);
    }
    assert_int_equal(at_cap, 2);
}

static void test_develop_resume_at_600_equals_not_stopping(void **state)
{
    (void)state;
    Rng r;
    rng_stream(&r, 13, 0, 0, RNG_PURPOSE_TEST);
    for (int k = 0; k < 3; k++) {
        Genome g;
        assert_true(next_interesting(&r, &g, 30, k == 2));
        Fixture a, b;
        fixture_open(&a, &g, 256);
        fixture_open(&b, &g, 256);
        run(&a, 1200);
        run(&b, 600);
        DevState *s = dev_state_create(b.e);
        assert_non_null(s);
        dev_save(b.e, s);
        run(&b, 333); /* wander off, as the locomotion stage would not, but anyway */
        dev_restore(b.e, s);
        assert_int_equal(dev_step(b.e), 600);
        run(&b, 600);
        uint64_t ha = CFG_FNV_OFFSET, hb = CFG_FNV_OFFSET;
        hash_state(a.e, &ha);
        hash_state(b.e, &hb);
        assert_true(ha == hb);
        assert_int_equal(dev_cells_created(a.e), dev_cells_created(b.e));
        assert_int_equal(dev_cells_died(a.e), dev_cells_died(b.e));
        /* and into a fresh embryo */
        Fixture c;
        fixture_open(&c, &g, 256);
        dev_restore(c.e, s);
        run(&c, 600);
        uint64_t hc = CFG_FNV_OFFSET;
        hash_state(c.e, &hc);
        assert_true(ha == hc);
        dev_state_destroy(s);
        dev_state_destroy(NULL);
        fixture_close(&a);
        fixture_close(&b);
        fixture_close(&c);
        genome_free(&g);
    }
    dev_destroy(NULL);
}

/* After every update: no slot's cos and sin are kept for the next one. */
static void forget_cos_sin(const DevEmbryo *e, int step, void *user)
{
    (void)e;
    (void)step;
    DevEmbryo *m = user;
    for (int i = 0; i < m->cap; i++)
        m->thc[i] = ~m->thc[i];
}

/* division_directions keeps each slot's cos and sin of theta from one
 * update to the next while theta keeps its bits: a development that
 * takes them afresh at every update has the same bits. */
static void test_develop_kept_cos_sin_equal_fresh_ones(void **state)
{
    (void)state;
    Rng r;
    rng_stream(&r, 15, 0, 0, RNG_PURPOSE_TEST);
    for (int k = 0; k < 3; k++) {
        Genome g;
        assert_true(next_interesting(&r, &g, 40, k == 2));
        Fixture a, b;
        fixture_open(&a, &g, 256);
        fixture_open(&b, &g, 256);
        dev_set_observer(b.e, forget_cos_sin, b.e);
        run(&a, 1200);
        run(&b, 1200);
        uint64_t ha = CFG_FNV_OFFSET, hb = CFG_FNV_OFFSET;
        hash_state(a.e, &ha);
        hash_state(b.e, &hb);
        assert_true(ha == hb);
        assert_true(dev_divisions_tried(a.e) > 0);
        assert_int_equal(dev_divisions_tried(a.e), dev_divisions_tried(b.e));
        assert_int_equal(dev_divisions_refused(a.e), dev_divisions_refused(b.e));
        fixture_close(&a);
        fixture_close(&b);
        genome_free(&g);
    }
}

static void forget_one_piece(const DevEmbryo *e, int step, void *user)
{
    (void)e;
    (void)step;
    ((DevEmbryo *)user)->one_piece = 0;
}

/* The one-piece rule's shortcut (dev_links.c: each lost link bridged by a
 * common neighbour) answers as the full check does: developments that
 * never take it (e->one_piece cleared before every step and after every
 * update) have the same
 * bits, and the shortcut was taken. */
static void test_develop_one_piece_shortcut_equals_the_full_check(void **state)
{
    (void)state;
    Rng r;
    rng_stream(&r, 16, 0, 0, RNG_PURPOSE_TEST);
    int64_t shortcuts = 0;
    for (int k = 0; k < 3; k++) {
        Genome g;
        assert_true(next_interesting(&r, &g, 60, k == 2));
        Fixture a, b;
        fixture_open(&a, &g, 256);
        fixture_open(&b, &g, 256);
        run(&a, 1200);
        dev_set_observer(b.e, forget_one_piece, b.e); /* after an update's full check */
        for (int s = 0; s < 1200; s++) {
            b.e->one_piece = 0;
            run(&b, 1);
            assert_true(connected(b.e));
        }
        uint64_t ha = CFG_FNV_OFFSET, hb = CFG_FNV_OFFSET;
        hash_state(a.e, &ha);
        hash_state(b.e, &hb);
        assert_true(ha == hb);
        assert_int_equal(b.e->n_piece_shortcuts, 0);
        assert_int_equal(dev_cells_detached(a.e), dev_cells_detached(b.e));
        shortcuts += a.e->n_piece_shortcuts;
        fixture_close(&a);
        fixture_close(&b);
        genome_free(&g);
    }
    print_message("%lld one-piece checks answered by the shortcut\n", (long long)shortcuts);
    assert_true(shortcuts > 0);
}

/* Three cells and a fourth linked to one of them only, thrown away from
 * it: when that link breaks, the cells its ends share in the mesh have no
 * short links to the far one, so the shortcut leaves the check to the
 * full rule, which detaches it; as without the shortcut, and one piece at
 * every step. */
static void test_develop_a_cell_thrown_off_detaches_with_the_shortcut(void **state)
{
    (void)state;
    Genome g;
    empty_grn(&g);
    link(&g, DEV_IN_BIAS, OUT(DEV_OUT_INHIBIT), 5.0); /* no births, no deaths */
    Fixture f[2];
    for (int v = 0; v < 2; v++) {
        fixture_open(&f[v], &g, 16);
        DevEmbryo *e = f[v].e;
        dev_put_cell(e, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 0);
        dev_put_cell(e, 1, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1, 0);
        dev_put_cell(e, 2, 0.5, 0.8660254, 0.0, 0.0, 0.0, 0.0, 0.0, 2, 0);
        dev_put_cell(e, 3, 0.5, 0.8660254 + 1.45, 0.0, 40.0, 0.0, 0.0, 0.0, 3, 0); /* link 2-3 only */
        e->w->n_nodes = 4;
        e->next_id = 4;
        e->topo_dirty = 1;
        e->springs_dirty = 1;
        if (v == 1)
            dev_set_observer(e, forget_one_piece, e);
    }
    int when = -1;
    for (int s = 0; s < 60; s++) {
        f[1].e->one_piece = 0;
        run(&f[0], 1);
        run(&f[1], 1);
        assert_true(connected(f[0].e));
        assert_int_equal(dev_cells_detached(f[0].e), dev_cells_detached(f[1].e));
        if (when < 0 && dev_cells_detached(f[0].e) > 0)
            when = s;
    }
    print_message("detached at step %d\n", when);
    assert_true(when >= 0);
    assert_int_equal(dev_n_cells(f[0].e), 3);
    uint64_t h0 = CFG_FNV_OFFSET, h1 = CFG_FNV_OFFSET;
    hash_state(f[0].e, &h0);
    hash_state(f[1].e, &h1);
    assert_true(h0 == h1);
    fixture_close(&f[0]);
    fixture_close(&f[1]);
    genome_free(&g);
}

static void test_develop_refuses_a_grn_of_the_wrong_shape(void **state)
{
    (void)state;
    Genome g, small;
    empty_grn(&g);
    genome_init(&small);
    assert_int_equal(genome_make_io(&small, 3, 2, 1, ACT_SIGNED_SIGMOID), 0);
    Fixture f;
    fixture_open(&f, &g, 16);
    Net wrong;
    Status st;
    assert_int_equal(net_build(&wrong, &small, 1.0, 16, NULL), 0);
    assert_int_equal(dev_run(f.e, &wrong, 30, &st), -1);
    assert_int_equal(st.code, ST_INVALID);
    DevCell c[4];
    assert_int_equal(dev_cells(f.e, &wrong, c, 4), 0);
    net_free(&wrong);
    assert_int_equal(net_build(&wrong, &g, 1.0, 8, NULL), 0); /* batch below max_cells */
    assert_int_equal(dev_run(f.e, &wrong, 30, &st), -1);
    assert_int_equal(dev_step(f.e), 0); /* nothing ran */
    net_free(&wrong);
    fixture_close(&f);
    genome_free(&g);
    genome_free(&small);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_develop_always_inhibit_stays_one_cell),
        cmocka_unit_test(test_develop_angle_zero_grows_a_straight_chain),
        cmocka_unit_test(test_develop_angle_rule_is_relative_to_neighbours),
        cmocka_unit_test(test_develop_never_inhibit_fills_to_the_cap),
        cmocka_unit_test(test_develop_apoptosis_and_created_counter),
        cmocka_unit_test(test_develop_apoptosis_never_splits_the_embryo),
        cmocka_unit_test(test_develop_morphogen_input_is_the_neighbour_mean),
        cmocka_unit_test(test_develop_random_genomes_one_piece_and_fresh_neighbours),
        cmocka_unit_test(test_develop_lazy_triangulation_is_bit_identical_and_deterministic),
        cmocka_unit_test(test_develop_cap_holds_for_random_genomes),
        cmocka_unit_test(test_develop_resume_at_600_equals_not_stopping),
        cmocka_unit_test(test_develop_kept_cos_sin_equal_fresh_ones),
        cmocka_unit_test(test_develop_one_piece_shortcut_equals_the_full_check),
        cmocka_unit_test(test_develop_a_cell_thrown_off_detaches_with_the_shortcut),
        cmocka_unit_test(test_develop_refuses_a_grn_of_the_wrong_shape),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
