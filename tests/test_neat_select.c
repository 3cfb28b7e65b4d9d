/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_neat_select.c - the scores [neat] selection gives NEAT
 * (master/neat/neat_select.h): NSGA-II's fronts on points on and under
 * known curves, its crowding distances and scores against hand-computed
 * values, and a tiny NEAT that, scored by them, finds a known Pareto front
 * and spreads along it where the scalar sqrt(f1 f2) collapses to one
 * point; novelty's sparseness and archive against hand-computed values,
 * and a tiny NEAT that, scored by novelty, covers a behaviour space a
 * fitness leaves. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/net.h"
#include "master/neat/neat.h"
#include "master/neat/neat_select.h"

static const double HALF_PI = 1.57079632679489661923;

/* Points on quarter circles x^2 + y^2 = r^2 (x, y >= 0) of radii 1, 0.8,
 * 0.6, at the same J angles: along such a curve neither of two points
 * dominates the other, and the point of a smaller circle at angle t is
 * dominated by the larger circles' point at t (and by no point of its
 * own circle); so front r is circle r, exactly. Listed in a scrambled
 * order so the sort cannot lean on it. */
#define J 9
#define LAYERS 3
static void circle_points(double *obj, int *layer_of)
{
    static const double radius[LAYERS] = {1.0, 0.8, 0.6};
    for (int n = 0; n < LAYERS * J; n++) {
        int s = (n * 7 + 3) % (LAYERS * J); /* 7 is prime to 27: a permutation */
        int l = s / J, j = s % J;
        double t = (j + 0.5) * HALF_PI / J;
        obj[2 * n] = radius[l] * cos(t);
        obj[2 * n + 1] = radius[l] * sin(t);
        layer_of[n] = l;
    }
}

static void test_neat_select_nsga2_fronts_are_the_known_curves(void **state)
{
    (void)state;
    double obj[2 * LAYERS * J], crowd[LAYERS * J];
    int layer[LAYERS * J], rank[LAYERS * J];
    circle_points(obj, layer);
    assert_int_equal(neat_nsga2_rank(obj, LAYERS * J, 2, rank, crowd), LAYERS);
    for (int n = 0; n < LAYERS * J; n++)
        assert_int_equal(rank[n], layer[n]);

    /* points under the curve's (each below one of them in one coordinate
     * and not above it in the other) are never in front 0; the curve's
     * points always are */
    enum { ON = 12, UNDER = 40 };
    double pts[2 * (ON + UNDER)], cr[ON + UNDER];
    int rk[ON + UNDER];
    for (int i = 0; i < ON; i++) {
        double t = i * HALF_PI / (ON - 1); /* both axes' ends included */
        pts[2 * i] = cos(t);
        pts[2 * i + 1] = sin(t);
    }
    for (int i = 0; i < UNDER; i++) { /* under a curve point: scaled down, or one side lowered */
        const double *c = pts + 2 * (i % ON);
        double s = 0.2 + 0.79 * fmod(i * 0.618033988749895, 1.0);
        pts[2 * (ON + i)] = i % 3 == 1 ? c[0] : s * c[0];
        pts[2 * (ON + i) + 1] = i % 3 == 2 ? c[1] : s * c[1];
    }
    assert_true(neat_nsga2_rank(pts, ON + UNDER, 2, rk, cr) >= 2);
    for (int i = 0; i < ON + UNDER; i++)
        assert_int_equal(rk[i] == 0, i < ON);
}

/* Crowding on the unit circle's J points (front 0 above): the two ends
 * get +inf, point j between them (|cos t_{j+1} - cos t_{j-1}| +
 * |sin t_{j+1} - sin t_{j-1}|) / (range of cos and of sin over the front,
 * the same here); scores follow the crowded-comparison order. */
static void test_neat_select_nsga2_crowding_and_score_hand_computed(void **state)
{
    (void)state;
    double obj[2 * LAYERS * J], crowd[LAYERS * J], score[LAYERS * J];
    int layer[LAYERS * J], rank[LAYERS * J];
    circle_points(obj, layer);
    assert_int_equal(neat_nsga2_rank(obj, LAYERS * J, 2, rank, crowd), LAYERS);
    double t0 = 0.5 * HALF_PI / J, t1 = (J - 0.5) * HALF_PI / J;
    double range = cos(t0) - cos(t1); /* = sin(t1) - sin(t0) */
    for (int n = 0; n < LAYERS * J; n++) {
        if (layer[n] != 0)
            continue;
        double t = atan2(obj[2 * n + 1], obj[2 * n]);
        int j = (int)lround(t / (HALF_PI / J) - 0.5);
        if (j == 0 || j == J - 1) {
            assert_true(isinf(crowd[n]) && crowd[n] > 0);
            continue;
        }
        double a = (j - 0.5) * HALF_PI / J, b = (j + 1.5) * HALF_PI / J;
        double want = (cos(a) - cos(b)) / range + (sin(b) - sin(a)) / range;
        /* the same terms, summed in another order: a few ulps */
        assert_true(fabs(crowd[n] - want) < 1e-12);
    }
    assert_int_equal(neat_nsga2_score(rank, crowd, LAYERS * J, score), 0);
    for (int a = 0; a < LAYERS * J; a++) {
        assert_true(score[a] > 0 && score[a] <= 1);
        for (int b = 0; b < LAYERS * J; b++) {
            int before = rank[a] < rank[b] || (rank[a] == rank[b] && crowd[a] > crowd[b]);
            int equal = rank[a] == rank[b] && crowd[a] == crowd[b];
            if (before)
                assert_true(score[a] > score[b]);
            if (equal)
                assert_true(score[a] == score[b]);
        }
    }

    /* a small case by hand: (3,1) (1,3) (2,2) front 0, (1,1) front 1;
     * crowding of front 0 along x: (1,3) end, (2,2) (3-1)/2, (3,1) end,
     * along y the same: (2,2) gets 2; so (3,1) and (1,3) come first (0
     * before them: score 1), (2,2) third (2 before: 1 - 2/4), (1,1) last */
    const double p[8] = {1, 1, 3, 1, 2, 2, 1, 3};
    int r4[4];
    double c4[4], s4[4];
    assert_int_equal(neat_nsga2_rank(p, 4, 2, r4, c4), 2);
    assert_int_equal(r4[0], 1);
    assert_int_equal(r4[1] + r4[2] + r4[3], 0);
    assert_true(c4[2] == 2.0 && isinf(c4[1]) && isinf(c4[3]));
    assert_int_equal(neat_nsga2_score(r4, c4, 4, s4), 0);
    assert_true(s4[1] == 1.0 && s4[3] == 1.0 && s4[2] == 0.5 && s4[0] == 0.25);

    /* duplicates share a front (neither dominates), and an objective that
     * is constant over a front adds no crowding and no infinite ends */
    const double d[6] = {1, 5, 1, 5, 1, 5};
    int rd[3];
    double cd[3];
    assert_int_equal(neat_nsga2_rank(d, 3, 2, rd, cd), 1);
    for (int i = 0; i < 3; i++)
        assert_true(rd[i] == 0 && cd[i] == 0.0);
    assert_int_equal(neat_nsga2_rank(d, 0, 2, rd, cd), 0);
}

/* ---- a tiny NEAT on a problem with a known front ----------------------
 * Genome -> network (bias and one input 1, two sigmoid outputs o1, o2) ->
 * x = o1, g = max(0, 0.9 - o2) / 0.9 (0 once o2 >= 0.9), objectives
 * (maximised) f1 = x (1 - g), f2 = (1 - x^2) (1 - g). With g = 0 the point
 * is on f2 = 1 - f1^2, which no point dominates; with g > 0 the point
 * (x, 1 - x^2) dominates it. The front is that curve for x in (0, 1). */

/* The tiny NEATs' shape: a bias and one input, both 1, two sigmoid outputs
 * (slope 1), no hidden layer to start; 3..8 species. */
static NeatParams tiny_params(int population, int selection)
{
    Status st;
    NeatParams p;
    assert_int_equal(neat_params_default(&p, &st), 0);
    p.population = population;
    p.init_hidden = 0;
    p.hidden_act = p.output_act = ACT_SIGMOID;
    p.min_species = 3;
    p.max_species = 8;
    p.selection = selection;
    return p;
}

static void outputs(const Genome *g, double *out)
{
    Net net;
    memset(&net, 0, sizeof net);
    Status st;
    assert_int_equal(net_build(&net, g, 1.0, 1, &st), 0);
    double in[2] = {1, 1};
    net_eval_batch(&net, 1, in, out);
    net_free(&net);
}

static void objectives(const Genome *g, double *f, double *on_front_x)
{
    double out[2];
    outputs(g, out);
    double x = out[0], gap = out[1] >= 0.9 ? 0.0 : (0.9 - out[1]) / 0.9;
    f[0] = x * (1 - gap);
    f[1] = (1 - x * x) * (1 - gap);
    *on_front_x = gap == 0.0 ? x : -1;
}

typedef struct FrontRun {
    int on_front;      /* genomes of the last generation on the curve */
    double lo, hi;     /* the smallest and largest x among them */
} FrontRun;

/* G generations of NEAT, scored by nsga2 or by sqrt(f1 f2) (fitness). */
static FrontRun evolve_front(int selection)
{
    enum { N = 60, G = 60 };
    Status st;
    NeatParams p = tiny_params(N, selection);
    NeatPop *pop = neat_pop_create(&p, 2, 2, 11, &st);
    assert_non_null(pop);
    double f[2 * N], score[N], crowd[N], xs[N];
    int rank[N];
    for (int gen = 0;; gen++) {
        for (int i = 0; i < N; i++)
            objectives(neat_pop_genome(pop, i), f + 2 * i, &xs[i]);
        if (gen == G)
            break;
        if (selection == NEAT_SELECT_NSGA2) {
            assert_true(neat_nsga2_rank(f, N, 2, rank, crowd) >= 1);
            assert_int_equal(neat_nsga2_score(rank, crowd, N, score), 0);
        } else {
            for (int i = 0; i < N; i++)
                score[i] = sqrt(f[2 * i] * f[2 * i + 1]);
        }
        assert_int_equal(neat_pop_advance(pop, score, &st), 0);
    }
    FrontRun r = {0, 1, 0};
    for (int i = 0; i < N; i++)
        if (xs[i] >= 0) {
            r.on_front++;
            r.lo = xs[i] < r.lo ? xs[i] : r.lo;
            r.hi = xs[i] > r.hi ? xs[i] : r.hi;
        }
    neat_pop_destroy(pop);
    return r;
}

static void test_neat_select_nsga2_neat_finds_the_known_front(void **state)
{
    (void)state;
    FrontRun nsga = evolve_front(NEAT_SELECT_NSGA2);
    FrontRun scalar = evolve_front(NEAT_SELECT_FITNESS);
    print_message("nsga2: %d on the front, x in [%.3f, %.3f]; sqrt(f1 f2): %d, x in [%.3f, %.3f]\n",
                  nsga.on_front, nsga.lo, nsga.hi, scalar.on_front, scalar.lo, scalar.hi);
    /* found: most of the population sits on the curve ... */
    assert_true(nsga.on_front >= 30);
    /* ... and covers it from near one end to near the other */
    assert_true(nsga.lo < 0.15 && nsga.hi > 0.85);
    /* the scalarisation converges on its optimum x = 1/sqrt(3) and leaves
     * the ends: the spread is nsga2's doing, not the problem's */
    assert_true(nsga.hi - nsga.lo > 2 * (scalar.hi - scalar.lo));
}

/* ---- novelty ---------------------------------------------------------- */

/* Points 0, 1, 2, 3, 10 on a line (dim 1), k = 2: hand-computed means of
 * the two nearest; then an archive point at 9 and an invalid behaviour
 * (never a neighbour, score 0); the bits do not depend on the order. */
static void test_neat_select_novelty_sparseness_hand_computed(void **state)
{
    (void)state;
    NeatNovelty nv;
    neat_novelty_init(&nv, 1, 1.0);
    const double x[5] = {0, 1, 2, 3, 10};
    unsigned char ok[6] = {1, 1, 1, 1, 1, 1};
    double s[6];
    assert_int_equal(neat_novelty_score(&nv, x, ok, 5, 2, s), 0);
    const double want[5] = {1.5, 1.0, 1.0, 1.5, 7.5};
    for (int i = 0; i < 5; i++)
        assert_true(s[i] == want[i]); /* sums of small integers: exact */
    /* k above the neighbours there are: their mean */
    assert_int_equal(neat_novelty_score(&nv, x, ok, 2, 15, s), 0);
    assert_true(s[0] == 1.0 && s[1] == 1.0);
    /* an archived 9: 10's neighbours are now 9 and 3 */
    assert_int_equal(neat_novelty_reserve(&nv, 1), 0);
    nv.point[0] = 9;
    nv.genome_id[0] = 77;
    nv.generation[0] = 0;
    nv.n = 1;
    const double y[6] = {0, 1, 2, 3, 10, 500};
    ok[5] = 0;
    assert_int_equal(neat_novelty_score(&nv, y, ok, 6, 2, s), 0);
    assert_true(s[4] == 4.0 && s[5] == 0.0 && s[3] == 1.5);
    /* 2-D, any order: the same bits for the same point */
    enum { N = 40 };
    double p[2 * N], q[2 * N], sp[N], sq[N];
    unsigned char all[N];
    for (int i = 0; i < N; i++) {
        p[2 * i] = sin(1.3 * i) * 7.0;
        p[2 * i + 1] = cos(0.7 * i) * 3.0 + 0.01 * i;
        int j = (i * 13 + 5) % N; /* 13 is prime to 40: q is p permuted */
        q[2 * j] = p[2 * i];
        q[2 * j + 1] = p[2 * i + 1];
        all[i] = 1;
    }
    NeatNovelty nv2;
    neat_novelty_init(&nv2, 2, 1.0);
    assert_int_equal(neat_novelty_score(&nv2, p, all, N, 5, sp), 0);
    assert_int_equal(neat_novelty_score(&nv2, q, all, N, 5, sq), 0);
    for (int i = 0; i < N; i++)
        assert_memory_equal(&sp[i], &sq[(i * 13 + 5) % N], sizeof(double));
    neat_novelty_free(&nv);
    neat_novelty_free(&nv2);
}

/* The archive takes the valid behaviours above the threshold in genome
 * order, but not twice within the threshold in one generation; more than
 * add_max at once raise the threshold 20 %, stall generations without one
 * lower it 5 %. */
static void test_neat_select_novelty_archive_and_threshold(void **state)
{
    (void)state;
    NeatNovelty nv;
    neat_novelty_init(&nv, 1, 2.0);
    const double x[7] = {0, 1, 5, 9, 14, 20, 10.5};
    unsigned char ok[7] = {1, 1, 1, 1, 0, 1, 1};
    const double s[7] = {3, 1, 2, 2.5, 9, 6, 4};
    const int64_t ids[7] = {10, 11, 12, 13, 14, 15, 16};
    assert_int_equal(neat_novelty_update(&nv, x, ok, s, ids, 4, 7, 3, 2), 0);
    /* 3 > 2, 2.5 > 2, 6 > 2 (2 is not above, 14 is invalid, 10.5 is within
     * the threshold 2 of 9, archived before it in this generation) */
    assert_int_equal(nv.n, 3);
    assert_true(nv.genome_id[0] == 10 && nv.genome_id[1] == 13 && nv.genome_id[2] == 15);
    assert_true(nv.point[1] == 9 && nv.generation[2] == 4);
    assert_true(nv.threshold == 2.0 * NEAT_NOVELTY_RAISE); /* 3 > add_max 2 */
    assert_true(nv.stall == 0);
    /* three generations without an addition: lowered once, the count restarts */
    const double low[6] = {0, 0, 0, 0, 0, 0};
    double t = nv.threshold;
    for (int g = 0; g < 3; g++)
        assert_int_equal(neat_novelty_update(&nv, x, ok, low, ids, 5 + g, 6, 3, 2), 0);
    assert_int_equal(nv.n, 3);
    assert_true(nv.threshold == t * NEAT_NOVELTY_LOWER && nv.stall == 0);
    /* 10.5 again, a generation later: 9 is an older archive point, which
     * its score already counts, so it joins */
    assert_int_equal(neat_novelty_update(&nv, x + 6, ok + 6, s + 6, ids + 6, 8, 1, 3, 2), 0);
    assert_true(nv.n == 4 && nv.genome_id[3] == 16);
    neat_novelty_free(&nv);
}

/* A tiny NEAT whose behaviour is its two sigmoid outputs (o1, o2) in the
 * unit square: scored by novelty, its genomes visit far more of the
 * square's 10 x 10 cells over the run than when scored by a fitness that
 * pulls toward one corner (o1 o2). */
static int cells_visited(int selection)
{
    enum { N = 40, G = 40, K = 10 };
    Status st;
    NeatParams p = tiny_params(N, selection);
    p.novelty_threshold = 0.05;
    NeatPop *pop = neat_pop_create(&p, 2, 2, 5, &st);
    assert_non_null(pop);
    NeatNovelty nv;
    neat_novelty_init(&nv, 2, p.novelty_threshold);
    unsigned char seen[K * K] = {0}, ok[N];
    double beh[2 * N], score[N];
    int64_t ids[N];
    for (int gen = 0; gen < G; gen++) {
        for (int i = 0; i < N; i++) {
            outputs(neat_pop_genome(pop, i), beh + 2 * i);
            int cx = (int)(beh[2 * i] * K), cy = (int)(beh[2 * i + 1] * K);
            seen[(cy < K ? cy : K - 1) * K + (cx < K ? cx : K - 1)] = 1;
            ok[i] = 1;
            ids[i] = neat_pop_genome(pop, i)->id;
        }
        if (selection == NEAT_SELECT_NOVELTY) {
            assert_int_equal(neat_novelty_score(&nv, beh, ok, N, p.novelty_k, score), 0);
            assert_int_equal(neat_novelty_update(&nv, beh, ok, score, ids, gen, N, p.novelty_stall,
                                                 p.novelty_add_max), 0);
        } else {
            for (int i = 0; i < N; i++)
                score[i] = beh[2 * i] * beh[2 * i + 1];
        }
        assert_int_equal(neat_pop_advance(pop, score, &st), 0);
    }
    int n = 0;
    for (int c = 0; c < K * K; c++)
        n += seen[c];
    neat_novelty_free(&nv);
    neat_pop_destroy(pop);
    return n;
}

static void test_neat_select_novelty_neat_explores_the_behaviour_space(void **state)
{
    (void)state;
    int novel = cells_visited(NEAT_SELECT_NOVELTY), fit = cells_visited(NEAT_SELECT_FITNESS);
    print_message("cells of the unit square visited: novelty %d, fitness o1 o2 %d (of 100)\n", novel,
                  fit);
    assert_true(novel >= 90); /* nearly all of the reachable square */
    assert_true(novel >= fit + 20);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_neat_select_nsga2_fronts_are_the_known_curves),
        cmocka_unit_test(test_neat_select_nsga2_crowding_and_score_hand_computed),
        cmocka_unit_test(test_neat_select_nsga2_neat_finds_the_known_front),
        cmocka_unit_test(test_neat_select_novelty_sparseness_hand_computed),
        cmocka_unit_test(test_neat_select_novelty_archive_and_threshold),
        cmocka_unit_test(test_neat_select_novelty_neat_explores_the_behaviour_space),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
