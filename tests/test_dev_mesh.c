/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_dev_mesh.c - mesh upkeep (worker/develop/dev_mesh.h) against CGAL:
 * whenever the kept mesh follows moved centres (within their budgets, or
 * checked and mended by flips, hull ears, a centre taken out and in) and
 * whenever it takes deaths and births, its sorted edge list is the one a
 * fresh CGAL triangulation gives; degenerate inputs are left untracked. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "common/rng.h"
#include "worker/delaunay.h"
#include "worker/develop/dev_mesh.h"

#define CAP 256

static double x[CAP], y[CAP];
static int32_t tri[3 * (2 * CAP + 1)], ea[3 * CAP + 3], eb[3 * CAP + 3];

/* A jittered hexagonal patch of n unit-spaced centres, as cells pack. */
static void hex_patch(Rng *r, int n)
{
    int side = (int)ceil(sqrt((double)n)) + 1;
    for (int i = 0; i < n; i++) {
        int row = i / side, col = i % side;
        x[i] = col + 0.5 * (row % 2) + rng_range(r, -0.15, 0.15);
        y[i] = row * 0.8660254037844386 + rng_range(r, -0.15, 0.15);
    }
}

/* CGAL's triangulation of the current centres into tri/ea/eb. */
static DtResult cgal(int n)
{
    DtResult r;
    Status st;
    st_clear(&st);
    if (dt_triangulate(x, y, n, tri, 2 * CAP + 1, ea, eb, 3 * CAP + 3, &r, &st) != 0)
        fail_msg("dt_triangulate: %s", st.msg);
    return r;
}

/* The mesh's edges are exactly CGAL's for the current centres. */
static int same_as_cgal(const DevMesh *m, int n)
{
    DtResult r = cgal(n);
    return r.n_edges == m->n_edges && r.n_tri == m->n_live &&
           memcmp(ea, m->ea, (size_t)r.n_edges * sizeof *ea) == 0 &&
           memcmp(eb, m->eb, (size_t)r.n_edges * sizeof *eb) == 0;
}

static void init(DevMesh *m)
{
    Status st;
    st_clear(&st);
    assert_int_equal(dev_mesh_init(m, CAP, &st), 0);
}

/* As development sets it up (dev_create): the link length 1.5 diameters,
 * tests with less than 3 % of a diameter of slack watched. */
static void init_as_development(DevMesh *m)
{
    init(m);
    m->link_len = 1.5;
    m->watch_slack = 0.03;
}

static void triangulate(DevMesh *m, int n)
{
    Status st;
    st_clear(&st);
    assert_int_equal(dev_mesh_triangulate(m, x, y, n, &st), 0);
}

static void test_dev_mesh_triangulation_is_cgals_and_tracked(void **state)
{
    (void)state;
    DevMesh m;
    init(&m);
    Rng r;
    rng_stream(&r, 1, 0, 1, RNG_PURPOSE_TEST);
    for (int n = 3; n <= CAP; n += 37) {
        hex_patch(&r, n);
        triangulate(&m, n);
        assert_true(same_as_cgal(&m, n));
        assert_int_equal(m.tracked, 1);
        assert_true(dev_mesh_holds(&m, x, y, n)); /* unmoved: the certificate holds */
    }
    dev_mesh_free(&m);
}

/* Moves of every size (disc physics moves cells by 1e-4 to a few
 * percent of a diameter per step), several steps in a row: whenever
 * dev_mesh_follow keeps the mesh (no centre left its budget, or the
 * certificate was evaluated again and mended by flips, ears or taking a
 * centre out and in), its sorted edge list is the one a fresh CGAL
 * triangulation gives. Each outcome must occur over the trials, or the
 * test proves nothing. */
static void test_dev_mesh_follow_gives_cgals_edges(void **state)
{
    (void)state;
    DevMesh m;
    init_as_development(&m);
    Rng r;
    rng_stream(&r, 1, 0, 2, RNG_PURPOSE_TEST);
    int skipped = 0, checked = 0, gave_up = 0;
    int64_t flips = 0, unfolds = 0;
    for (int trial = 0; trial < 300; trial++) {
        int n = 8 + (int)rng_below(&r, CAP - 8);
        hex_patch(&r, n);
        triangulate(&m, n);
        if (!m.tracked)
            continue;
        const double steps[] = {1e-4, 0.01, 0.04, 0.12};
        double step = steps[trial % 4];
        for (int s = 0; s < 6 && m.tracked; s++) {
            for (int i = 0; i < n; i++) {
                x[i] += rng_range(&r, -step, step);
                y[i] += rng_range(&r, -step, step);
            }
            int64_t f0 = m.n_flips, u0 = m.n_unfolds;
            int got = dev_mesh_follow(&m, x, y, n);
            if (got < 0) {
                gave_up++;
                break;
            }
            if (!same_as_cgal(&m, n)) {
                DtResult rr = cgal(n);
                fail_msg("trial %d step %d: follow returned %d but the edges differ from CGAL's (n %d, tri %d/%d, edges %d/%d, watch %d, flips %lld unf %lld)",
                         trial, s, got, n, m.n_live, rr.n_tri, m.n_edges, rr.n_edges, m.n_watch, (long long)(m.n_flips - f0), (long long)(m.n_unfolds - u0));
            }
            assert_true(dev_mesh_holds(&m, x, y, n));
            skipped += got == 0;
            checked += got == 1;
            flips += m.n_flips - f0;
            unfolds += m.n_unfolds - u0;
        }
    }
    print_message("skipped %d, checked %d (flips %lld, unfolds %lld), gave up %d\n", skipped,
                  checked, (long long)flips, (long long)unfolds, gave_up);
    if (skipped == 0 || checked == 0 || flips == 0 || unfolds == 0)
        fail_msg("every path must occur");
    dev_mesh_free(&m);
}

/* The slacks of a star's tests (and of a full budgeting) taken four
 * (AVX2, where the CPU has it) or two (SSE2) at a time give the same bits
 * as one at a time: meshes that follow the same moves, one per
 * m->slack_path, have the same references, budgets and watched tests
 * after every step, and the same answers. */
static void test_dev_mesh_batched_slacks_equal_scalar_ones(void **state)
{
    (void)state;
    enum { NP = 3 };
    DevMesh mm[NP];
    for (int v = 0; v < NP; v++) {
        init_as_development(&mm[v]);
        mm[v].slack_path = v == 0 ? DEV_SLACKS_SCALAR : v == 1 ? DEV_SLACKS_SSE2 : DEV_SLACKS_BEST;
    }
    if (!mm[2].has_avx2)
        print_message("this CPU has no AVX2: the default path is the SSE2 one here\n");
    DevMesh *b = &mm[0];
    Rng r;
    rng_stream(&r, 1, 0, 6, RNG_PURPOSE_TEST);
    int64_t rebudgets = 0;
    for (int trial = 0; trial < 40; trial++) {
        int n = 8 + (int)rng_below(&r, CAP - 8);
        hex_patch(&r, n);
        for (int v = 0; v < NP; v++)
            triangulate(&mm[v], n);
        const double steps[] = {1e-3, 3e-3, 0.01, 0.03};
        double step = steps[trial % 4];
        for (int s = 0; s < 40 && b->tracked; s++) {
            for (int i = 0; i < n; i++) {
                x[i] += rng_range(&r, -step, step) + 0.3 * step; /* a drift, as cells have */
                y[i] += rng_range(&r, -step, step);
            }
            int gb = dev_mesh_follow(b, x, y, n);
            for (int v = 1; v < NP; v++) {
                DevMesh *a = &mm[v];
                int ga = dev_mesh_follow(a, x, y, n);
                assert_int_equal(ga, gb);
                assert_int_equal(a->tracked, b->tracked);
                if (!b->tracked)
                    continue;
                size_t nd = (size_t)n * sizeof(double);
                assert_int_equal(a->n_rebudgets, b->n_rebudgets);
                assert_int_equal(a->n_watch, b->n_watch);
                assert_memory_equal(a->x0, b->x0, nd);
                assert_memory_equal(a->y0, b->y0, nd);
                assert_memory_equal(a->budget2, b->budget2, nd);
                assert_memory_equal(a->watched, b->watched, (size_t)(4 * a->tri_cap));
                assert_memory_equal(a->watch, b->watch, (size_t)a->n_watch * sizeof *a->watch);
            }
        }
        rebudgets = b->n_rebudgets;
    }
    print_message("%lld centres budgeted again\n", (long long)rebudgets);
    assert_true(rebudgets > 1000);
    for (int v = 0; v < NP; v++)
        dev_mesh_free(&mm[v]);
}

/* A hull cell that moved inward makes a reflex hull corner: the mesh
 * glues the ear (one more triangle) and the result is CGAL's. */
static void test_dev_mesh_hull_ear_repair_gives_cgals_edges(void **state)
{
    (void)state;
    DevMesh m;
    init(&m);
    Rng r;
    rng_stream(&r, 1, 0, 3, RNG_PURPOSE_TEST);
    int ears = 0;
    for (int trial = 0; trial < 200; trial++) {
        int n = 12 + (int)rng_below(&r, 100);
        hex_patch(&r, n);
        triangulate(&m, n);
        /* the hull centres: the ends of the sides with no neighbour */
        int hull[CAP], n_hull = 0;
        for (int t = 0; m.tracked && t < m.n_tri; t++)
            for (int k = 0; k < 3; k++)
                if (m.tri[3 * t] >= 0 && m.nb[3 * t + k] < 0)
                    hull[n_hull++] = m.tri[3 * t + (k + 2) % 3];
        if (!m.tracked || n_hull < 4)
            continue;
        /* move one hull centre towards the centroid */
        int v = hull[rng_below(&r, (uint64_t)n_hull)];
        double cx = 0.0, cy = 0.0;
        for (int i = 0; i < n; i++) {
            cx += x[i] / n;
            cy += y[i] / n;
        }
        double f = rng_range(&r, 0.05, 0.3);
        double d = sqrt((cx - x[v]) * (cx - x[v]) + (cy - y[v]) * (cy - y[v]));
        x[v] += f * (cx - x[v]) / d;
        y[v] += f * (cy - y[v]) / d;
        int before = m.n_live;
        if (dev_mesh_follow(&m, x, y, n) < 0)
            continue;
        if (!same_as_cgal(&m, n))
            fail_msg("trial %d: mended, but the edges differ from CGAL's", trial);
        ears += m.n_live > before;
    }
    if (ears == 0)
        fail_msg("no repair glued a hull ear in 200 trials");
    dev_mesh_free(&m);
}

/* Deaths and births as development does them: marked centres removed
 * (the others renumbered in order, as dev_compact does), daughters one
 * diameter from a mother appended and inserted one by one; after
 * dev_mesh_certify the edges are CGAL's. Inner and hull centres die,
 * daughters land inside and outside the hull. */
static void test_dev_mesh_births_and_deaths_give_cgals_edges(void **state)
{
    (void)state;
    DevMesh m;
    init_as_development(&m);
    Rng r;
    rng_stream(&r, 1, 0, 4, RNG_PURPOSE_TEST);
    int kept = 0, gave_up = 0, removed = 0, born = 0;
    uint8_t drop[CAP];
    for (int trial = 0; trial < 300; trial++) {
        int n = 10 + (int)rng_below(&r, CAP - 60);
        hex_patch(&r, n);
        triangulate(&m, n);
        if (!m.tracked)
            continue;
        int k = 0, nd = 0;
        for (int i = 0; i < n; i++) {
            drop[i] = rng_below(&r, 8) == 0 && nd < n - 6;
            nd += drop[i];
        }
        dev_mesh_remove(&m, x, y, n, drop);
        for (int i = 0; i < n; i++)
            if (!drop[i]) {
                x[k] = x[i];
                y[k] = y[i];
                k++;
            }
        int nb = 1 + (int)rng_below(&r, 12);
        for (int j = 0; j < nb && k < CAP; j++, k++) {
            int mother = (int)rng_below(&r, (uint64_t)k);
            double th = rng_range(&r, 0.0, 6.283185307179586);
            x[k] = x[mother] + cos(th);
            y[k] = y[mother] + sin(th);
            dev_mesh_insert(&m, x, y, k);
        }
        if (!dev_mesh_certify(&m, x, y, k)) {
            gave_up++;
            continue;
        }
        if (!same_as_cgal(&m, k))
            fail_msg("trial %d: %d died, %d born, certified, but the edges differ from CGAL's",
                     trial, nd, nb);
        kept++;
        removed += nd;
        born += nb;
    }
    print_message("kept %d (%d deaths, %d births), gave up %d\n", kept, removed, born, gave_up);
    if (kept < 100 || removed == 0)
        fail_msg("kept %d meshes through births and deaths: too few to prove anything", kept);
    dev_mesh_free(&m);
}

/* Collinear centres and duplicate positions cannot be certified: the mesh
 * stays untracked, so the embryo triangulates them every step. */
static void test_dev_mesh_degenerate_inputs_are_untracked(void **state)
{
    (void)state;
    DevMesh m;
    init(&m);
    for (int i = 0; i < 5; i++) {
        x[i] = i;
        y[i] = 2.0 * i;
    }
    triangulate(&m, 5);
    assert_int_equal(m.n_tri, 0);
    assert_int_equal(m.n_edges, 4);
    assert_int_equal(m.tracked, 0);
    double px[] = {0, 1, 0, 1, 1}, py[] = {0, 0, 1, 1, 1}; /* the last duplicates the fourth */
    memcpy(x, px, sizeof px);
    memcpy(y, py, sizeof py);
    triangulate(&m, 5);
    assert_int_equal(m.tracked, 0);
    dev_mesh_clear(&m);
    assert_int_equal(m.n_tri + m.n_edges + m.tracked, 0);
    dev_mesh_free(&m);
    dev_mesh_free(&m); /* a released mesh may be released again */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dev_mesh_triangulation_is_cgals_and_tracked),
        cmocka_unit_test(test_dev_mesh_follow_gives_cgals_edges),
        cmocka_unit_test(test_dev_mesh_batched_slacks_equal_scalar_ones),
        cmocka_unit_test(test_dev_mesh_hull_ear_repair_gives_cgals_edges),
        cmocka_unit_test(test_dev_mesh_births_and_deaths_give_cgals_edges),
        cmocka_unit_test(test_dev_mesh_degenerate_inputs_are_untracked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
