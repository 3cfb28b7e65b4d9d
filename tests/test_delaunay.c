/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_delaunay.c - the CGAL shim (worker/delaunay.h): degenerate inputs,
 * planar bounds, Euler's formula and the empty-circle property. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <string.h>

#include <cmocka.h>

#include "common/rng.h"
#include "worker/delaunay.h"

#define CAP 2048

static int32_t tri[3 * CAP], ea[CAP], eb[CAP];

static int run(const double *x, const double *y, int n, DtResult *r)
{
    Status st;
    st_clear(&st);
    int rc = dt_triangulate(x, y, n, tri, CAP, ea, eb, CAP, r, &st);
    if (rc)
        print_error("dt_triangulate: %s\n", st.msg);
    return rc;
}

/* Edges must be unique, ea < eb, sorted by (ea, eb), inside [0, n). */
static void check_edges_sorted(const DtResult *r, int n)
{
    for (int i = 0; i < r->n_edges; i++) {
        assert_true(ea[i] >= 0 && ea[i] < eb[i] && eb[i] < n);
        if (i > 0)
            assert_true(ea[i - 1] < ea[i] || (ea[i - 1] == ea[i] && eb[i - 1] < eb[i]));
    }
}

static int has_edge(const DtResult *r, int a, int b)
{
    if (a > b) {
        int t = a;
        a = b;
        b = t;
    }
    for (int i = 0; i < r->n_edges; i++)
        if (ea[i] == a && eb[i] == b)
            return 1;
    return 0;
}

static double orient(const double *x, const double *y, int a, int b, int c)
{
    return (x[b] - x[a]) * (y[c] - y[a]) - (y[b] - y[a]) * (x[c] - x[a]);
}

/* Every triangle is counter-clockwise, its three edges are in the edge
 * list, and no input point lies strictly inside its circumcircle. The
 * in-circle determinant is compared with a tolerance of 1e-9 times the
 * product of squared extents (coordinates are O(1); the determinant is a
 * degree-4 polynomial, so rounding is ~1e-15 relative and co-circular
 * points give |det| at rounding level, never 1e-9). */
static void check_delaunay(const double *x, const double *y, int n, const DtResult *r)
{
    for (int t = 0; t < r->n_tri; t++) {
        int a = tri[3 * t], b = tri[3 * t + 1], c = tri[3 * t + 2];
        assert_true(orient(x, y, a, b, c) > 0);
        assert_true(has_edge(r, a, b) && has_edge(r, b, c) && has_edge(r, a, c));
        for (int p = 0; p < n; p++) {
            if (p == a || p == b || p == c)
                continue;
            double adx = x[a] - x[p], ady = y[a] - y[p];
            double bdx = x[b] - x[p], bdy = y[b] - y[p];
            double cdx = x[c] - x[p], cdy = y[c] - y[p];
            double det = (adx * adx + ady * ady) * (bdx * cdy - cdx * bdy) -
                         (bdx * bdx + bdy * bdy) * (adx * cdy - cdx * ady) +
                         (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady);
            assert_true(det <= 1e-9);
        }
    }
}

/* Hull edges = edges of exactly one triangle; with Euler's formula for a
 * triangulation of n points with h on the hull: T = 2n - 2 - h,
 * E = 3n - 3 - h. */
static int count_hull_edges(const DtResult *r)
{
    int h = 0;
    for (int i = 0; i < r->n_edges; i++) {
        int k = 0;
        for (int t = 0; t < r->n_tri; t++) {
            int v[3] = {tri[3 * t], tri[3 * t + 1], tri[3 * t + 2]};
            int ha = (v[0] == ea[i]) + (v[1] == ea[i]) + (v[2] == ea[i]);
            int hb = (v[0] == eb[i]) + (v[1] == eb[i]) + (v[2] == eb[i]);
            k += ha && hb;
        }
        assert_true(k == 1 || k == 2);
        h += k == 1;
    }
    return h;
}

static void test_delaunay_zero_one_two_points(void **state)
{
    (void)state;
    double x[2] = {0.0, 1.0}, y[2] = {0.0, 0.5};
    DtResult r;
    assert_int_equal(run(x, y, 0, &r), 0);
    assert_int_equal(r.n_tri, 0);
    assert_int_equal(r.n_edges, 0);
    assert_int_equal(run(x, y, 1, &r), 0);
    assert_int_equal(r.n_tri, 0);
    assert_int_equal(r.n_edges, 0);
    assert_int_equal(run(x, y, 2, &r), 0);
    assert_int_equal(r.n_tri, 0);
    assert_int_equal(r.n_edges, 1);
    assert_int_equal(ea[0], 0);
    assert_int_equal(eb[0], 1);
    /* two points at one place: no edge, one dropped */
    double xs[2] = {0.25, 0.25}, ys[2] = {-1.0, -1.0};
    assert_int_equal(run(xs, ys, 2, &r), 0);
    assert_int_equal(r.n_edges, 0);
    assert_int_equal(r.n_dropped, 1);
}

static void test_delaunay_collinear_gives_sorted_chain(void **state)
{
    (void)state;
    /* points on y = 2x + 1 in shuffled order: index i sits at parameter p[i] */
    const double p[6] = {3.0, -1.0, 0.5, 2.0, -2.5, 1.0};
    double x[6], y[6];
    for (int i = 0; i < 6; i++) {
        x[i] = p[i];
        y[i] = 2.0 * p[i] + 1.0;
    }
    DtResult r;
    assert_int_equal(run(x, y, 6, &r), 0);
    assert_int_equal(r.n_tri, 0);
    assert_int_equal(r.n_edges, 5);
    check_edges_sorted(&r, 6);
    /* chain in parameter order: 4(-2.5) 1(-1) 2(0.5) 5(1) 3(2) 0(3) */
    const int chain[6] = {4, 1, 2, 5, 3, 0};
    for (int k = 0; k + 1 < 6; k++)
        assert_true(has_edge(&r, chain[k], chain[k + 1]));
    /* a vertical line (x constant) too */
    for (int i = 0; i < 6; i++) {
        x[i] = 7.0;
        y[i] = p[i];
    }
    assert_int_equal(run(x, y, 6, &r), 0);
    assert_int_equal(r.n_tri, 0);
    assert_int_equal(r.n_edges, 5);
    for (int k = 0; k + 1 < 6; k++)
        assert_true(has_edge(&r, chain[k], chain[k + 1]));
}

static void test_delaunay_duplicates_dropped_later_index(void **state)
{
    (void)state;
    /* unit square 0..3, then copies of corners 0 and 2 as points 4 and 5 and
     * a second copy of corner 0 as point 6 */
    double x[7] = {0, 1, 1, 0, 0, 1, 0}, y[7] = {0, 0, 1, 1, 0, 1, 0};
    DtResult r;
    assert_int_equal(run(x, y, 7, &r), 0);
    assert_int_equal(r.n_dropped, 3);
    assert_int_equal(r.n_tri, 2);
    assert_int_equal(r.n_edges, 5);
    check_edges_sorted(&r, 7);
    for (int i = 0; i < r.n_edges; i++)
        assert_true(ea[i] < 4 && eb[i] < 4);
    for (int t = 0; t < 3 * r.n_tri; t++)
        assert_true(tri[t] < 4);
    /* duplicates of a collinear set */
    double xc[4] = {0, 1, 2, 1}, yc[4] = {0, 0, 0, 0};
    assert_int_equal(run(xc, yc, 4, &r), 0);
    assert_int_equal(r.n_dropped, 1);
    assert_int_equal(r.n_edges, 2);
    assert_true(has_edge(&r, 0, 1) && has_edge(&r, 1, 2));
}

static void test_delaunay_cocircular_square_grid(void **state)
{
    (void)state;
    /* 8 x 8 grid: every unit square's 4 corners are co-circular, so the
     * diagonal is arbitrary, but the counts are not: h = 28 hull points,
     * all hull edges collinear pieces; T = 2*64-2-28 = 98, E = 3*64-3-28 = 161. */
    double x[64], y[64];
    for (int i = 0; i < 64; i++) {
        x[i] = i % 8;
        y[i] = i / 8;
    }
    DtResult r;
    assert_int_equal(run(x, y, 64, &r), 0);
    assert_int_equal(r.n_dropped, 0);
    assert_int_equal(r.n_tri, 98);
    assert_int_equal(r.n_edges, 161);
    check_edges_sorted(&r, 64);
    check_delaunay(x, y, 64, &r);
    assert_int_equal(count_hull_edges(&r), 28);
    /* every grid edge is present (they are Delaunay whatever the diagonals) */
    for (int i = 0; i < 64; i++) {
        if (i % 8 < 7)
            assert_true(has_edge(&r, i, i + 1));
        if (i / 8 < 7)
            assert_true(has_edge(&r, i, i + 8));
    }
}

static void test_delaunay_random_points_planar_bounds(void **state)
{
    (void)state;
    enum { N = 256 };
    static double x[N], y[N];
    for (int rep = 0; rep < 4; rep++) {
        Rng rng;
        rng_stream(&rng, 42, (uint64_t)rep, 0, RNG_PURPOSE_TEST);
        for (int i = 0; i < N; i++) {
            x[i] = rng_range(&rng, -3.0, 3.0);
            y[i] = rng_range(&rng, -3.0, 3.0);
        }
        DtResult r;
        assert_int_equal(run(x, y, N, &r), 0);
        assert_int_equal(r.n_dropped, 0);
        assert_true(r.n_edges <= 3 * N - 6);
        assert_true(r.n_tri <= 2 * N - 5);
        check_edges_sorted(&r, N);
        check_delaunay(x, y, N, &r);
        int h = count_hull_edges(&r);
        assert_true(h >= 3);
        assert_int_equal(r.n_tri, 2 * N - 2 - h);
        assert_int_equal(r.n_edges, 3 * N - 3 - h);
        /* every point is used (general position, no duplicates) */
        for (int i = 0; i < N; i++) {
            int used = 0;
            for (int e = 0; e < r.n_edges && !used; e++)
                used = ea[e] == i || eb[e] == i;
            assert_true(used);
        }
    }
}

static void test_delaunay_bad_input_refused(void **state)
{
    (void)state;
    double x[4] = {0, 1, 0, 1}, y[4] = {0, 0, 1, 1};
    DtResult r;
    Status st;
    st_clear(&st);
    assert_int_equal(dt_triangulate(x, y, -1, tri, CAP, ea, eb, CAP, &r, &st), -1);
    assert_true(strstr(st.msg, "n >= 0") != NULL);
    double bad = x[2];
    x[2] = NAN;
    st_clear(&st);
    assert_int_equal(dt_triangulate(x, y, 4, tri, CAP, ea, eb, CAP, &r, &st), -1);
    assert_true(strstr(st.msg, "point 2") != NULL);
    x[2] = INFINITY;
    assert_int_equal(dt_triangulate(x, y, 4, tri, CAP, ea, eb, CAP, &r, &st), -1);
    x[2] = bad;
    /* capacities too small */
    st_clear(&st);
    assert_int_equal(dt_triangulate(x, y, 4, tri, 1, ea, eb, CAP, &r, &st), -1);
    assert_true(strstr(st.msg, "tri_cap") != NULL);
    st_clear(&st);
    assert_int_equal(dt_triangulate(x, y, 4, tri, CAP, ea, eb, 4, &r, &st), -1);
    assert_true(strstr(st.msg, "edge_cap") != NULL);
    /* NULL outputs with cap 0: counts only */
    assert_int_equal(dt_triangulate(x, y, 4, NULL, 0, NULL, NULL, 0, &r, &st), 0);
    assert_int_equal(r.n_tri, 2);
    assert_int_equal(r.n_edges, 5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_delaunay_zero_one_two_points),
        cmocka_unit_test(test_delaunay_collinear_gives_sorted_chain),
        cmocka_unit_test(test_delaunay_duplicates_dropped_later_index),
        cmocka_unit_test(test_delaunay_cocircular_square_grid),
        cmocka_unit_test(test_delaunay_random_points_planar_bounds),
        cmocka_unit_test(test_delaunay_bad_input_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
