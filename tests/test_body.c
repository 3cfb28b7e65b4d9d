/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_body.c - embryo -> soft body on hand-made embryos: outline, S0 and
 * rest lengths, protrusion cuts, largest piece, period/phase scaling, the
 * invalid bodies. Cells are unit-diameter discs on a triangular lattice
 * (neighbours at distance 1), max_link = 1.5 (the paper's 1.5 diameters). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/rng.h"
#include "worker/body/body.h"

#define MAXC 300
#define LINK 1.5
#define PI 3.14159265358979323846

typedef struct Emb {
    int n;
    double x[MAXC], y[MAXC], up[MAXC], uf[MAXC];
} Emb;

static BodyWork *work;
static BodyMesh mesh;

static int setup(void **state)
{
    (void)state;
    work = body_work_create();
    return work ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    body_work_destroy(work);
    return 0;
}

static void add(Emb *e, double x, double y)
{
    e->x[e->n] = x;
    e->y[e->n] = y;
    e->up[e->n] = 0.5;
    e->uf[e->n] = 0.5;
    e->n++;
}

/* Triangular lattice cells within hex distance r of (cx, cy). */
static void add_hex(Emb *e, double cx, double cy, int r)
{
    for (int j = -r; j <= r; j++)
        for (int i = -r; i <= r; i++) {
            int k = -i - j;
            if (abs(i) > r || abs(j) > r || abs(k) > r)
                continue;
            add(e, cx + i + 0.5 * j, cy + j * sqrt(3.0) / 2.0);
        }
}

static int build_sp(const Emb *e, const BodyParams *p, const SimParams *sp)
{
    BodyEmbryo be = {e->n, e->x, e->y, e->up, e->uf};
    Status st;
    st_clear(&st);
    int rc = body_build(p, sp, &be, LINK, work, &mesh, &st);
    if (rc)
        print_error("body_build: %s\n", st.msg);
    return rc;
}

static int build(const Emb *e, const BodyParams *p)
{
    SimParams sp;
    sim_params_default(&sp);
    return build_sp(e, p, &sp);
}

static int build_default(const Emb *e)
{
    BodyParams p;
    body_params_default(&p);
    return build(e, &p);
}

static double cross(int a, int b, int c)
{
    return (mesh.px[b] - mesh.px[a]) * (mesh.py[c] - mesh.py[a]) -
           (mesh.py[b] - mesh.py[a]) * (mesh.px[c] - mesh.px[a]);
}

/* Invariants of any valid mesh: springs sorted and short, rest lengths =
 * distances, S0 = signed areas > 0, each outline edge is the edge of one
 * triangle with the body on its left, the outline's shoelace area equals
 * the sum of S0 (Green's theorem: holds for holes too, as hole boundaries
 * run clockwise), and each outline node has as many outline edges in as
 * out. Tolerance 1e-12: sums of a few hundred O(1) products. */
static void check_mesh(void)
{
    assert_true(mesh.valid);
    for (int s = 0; s < mesh.n_springs; s++) {
        assert_true(mesh.sa[s] < mesh.sb[s] && mesh.sb[s] < mesh.n_nodes);
        if (s > 0)
            assert_true(mesh.sa[s - 1] < mesh.sa[s] ||
                        (mesh.sa[s - 1] == mesh.sa[s] && mesh.sb[s - 1] < mesh.sb[s]));
        double d = hypot(mesh.px[mesh.sb[s]] - mesh.px[mesh.sa[s]],
                         mesh.py[mesh.sb[s]] - mesh.py[mesh.sa[s]]);
        assert_true(d == mesh.rest[s]);
        assert_true(d <= LINK);
    }
    double area = 0.0;
    for (int t = 0; t < mesh.n_tris; t++) {
        assert_true(mesh.s0[t] > 0.0);
        assert_true(fabs(mesh.s0[t] - 0.5 * cross(mesh.ta[t], mesh.tb[t], mesh.tc[t])) <= 1e-12);
        area += mesh.s0[t];
    }
    double shoelace = 0.0;
    int deg_in[MAXC] = {0}, deg_out[MAXC] = {0};
    for (int o = 0; o < mesh.n_outline; o++) {
        int a = mesh.oa[o], b = mesh.ob[o];
        shoelace += 0.5 * (mesh.px[a] * mesh.py[b] - mesh.px[b] * mesh.py[a]);
        deg_out[a]++;
        deg_in[b]++;
        /* exactly one triangle has this edge, and it is a -> b in its CCW order */
        int found = 0;
        for (int t = 0; t < mesh.n_tris; t++) {
            int v[3] = {mesh.ta[t], mesh.tb[t], mesh.tc[t]};
            for (int k = 0; k < 3; k++) {
                if (v[k] == a && v[(k + 1) % 3] == b)
                    found++;
                if (v[k] == b && v[(k + 1) % 3] == a)
                    found += 100; /* the reverse would mean an inner edge */
            }
        }
        assert_int_equal(found, 1);
    }
    assert_true(fabs(shoelace - area) <= 1e-12 * (1.0 + area));
    for (int i = 0; i < mesh.n_nodes; i++)
        assert_int_equal(deg_in[i], deg_out[i]);
    /* nodes in increasing cell order */
    for (int i = 1; i < mesh.n_nodes; i++)
        assert_true(mesh.cell[i - 1] < mesh.cell[i]);
}

static void test_body_hexagon_outline_and_s0(void **state)
{
    (void)state;
    Emb e = {0};
    add_hex(&e, 0.0, 0.0, 1);
    assert_int_equal(e.n, 7);
    assert_int_equal(build_default(&e), 0);
    check_mesh();
    assert_int_equal(mesh.n_nodes, 7);
    assert_int_equal(mesh.n_cut, 0);
    assert_int_equal(mesh.n_tris, 6);
    assert_int_equal(mesh.n_springs, 12);
    assert_int_equal(mesh.n_outline, 6);
    /* S0 of a unit equilateral triangle: sqrt(3)/4 (1e-15: the lattice
     * coordinates carry one rounding of sqrt(3)/2) */
    for (int t = 0; t < 6; t++)
        assert_true(fabs(mesh.s0[t] - sqrt(3.0) / 4.0) <= 1e-15);
    /* the centre cell (index 3 in add_hex order) is on no outline edge */
    for (int o = 0; o < 6; o++)
        assert_true(mesh.cell[mesh.oa[o]] != 3 && mesh.cell[mesh.ob[o]] != 3);
}

static void test_body_rest_and_s0_from_final_geometry(void **state)
{
    (void)state;
    /* a jittered 5-ring hexagon (91 cells): rest lengths and S0 are the
     * final distances and areas, not lattice values */
    Emb e = {0};
    add_hex(&e, 2.0, -1.0, 5);
    Rng r;
    rng_stream(&r, 7, 0, 0, RNG_PURPOSE_TEST);
    for (int i = 0; i < e.n; i++) {
        e.x[i] += rng_range(&r, -0.05, 0.05);
        e.y[i] += rng_range(&r, -0.05, 0.05);
    }
    assert_int_equal(build_default(&e), 0);
    check_mesh();
    assert_int_equal(mesh.n_nodes, 91);
    /* a triangulated disk: T = 2V - B - 2, E = 3V - B - 3 (B = outline) */
    assert_int_equal(mesh.n_outline, 30);
    assert_int_equal(mesh.n_tris, 2 * 91 - 30 - 2);
    assert_int_equal(mesh.n_springs, 3 * 91 - 30 - 3);
}

static void test_body_protrusion_one_cell_thick_cut(void **state)
{
    (void)state;
    Emb e = {0};
    add_hex(&e, 0.0, 0.0, 1);
    add(&e, 2.0, 0.0); /* a chain from the vertex (1, 0) */
    add(&e, 3.0, 0.0);
    add(&e, 4.0, 0.0);
    assert_int_equal(build_default(&e), 0);
    check_mesh();
    assert_int_equal(mesh.n_nodes, 7);
    assert_int_equal(mesh.n_cut, 3);
    assert_int_equal(mesh.n_tris, 6);
    for (int i = 0; i < mesh.n_nodes; i++)
        assert_true(mesh.cell[i] < 7);
    /* a two-cell-thick arm (a strip of triangles) is kept */
    Emb f = {0};
    add_hex(&f, 0.0, 0.0, 1);
    for (int k = 2; k <= 4; k++) {
        add(&f, k, 0.0);
        add(&f, k - 0.5, sqrt(3.0) / 2.0);
    }
    assert_int_equal(build_default(&f), 0);
    check_mesh();
    assert_int_equal(mesh.n_nodes, 13);
    assert_int_equal(mesh.n_cut, 0);
}

static void test_body_piece_hanging_by_one_cell_cut(void **state)
{
    (void)state;
    Emb e = {0};
    add_hex(&e, 0.0, 0.0, 1);
    /* a triangle sharing only the cell (1, 0) with the hexagon; its other
     * cells are 1.54 > 1.5 from the hexagon's nearest cells */
    add(&e, 2.0, 0.5);
    add(&e, 2.0, -0.5);
    assert_int_equal(build_default(&e), 0);
    check_mesh();
    assert_int_equal(mesh.n_nodes, 7);
    assert_int_equal(mesh.n_tris, 6);
    assert_int_equal(mesh.n_cut, 2);
    /* without pruning the bow tie stays: 7 triangles, 9 nodes */
    BodyParams p;
    body_params_default(&p);
    p.prune = 0;
    assert_int_equal(build(&e, &p), 0);
    check_mesh();
    assert_int_equal(mesh.n_nodes, 9);
    assert_int_equal(mesh.n_tris, 7);
}

static void test_body_piece_hanging_by_one_spring_cut(void **state)
{
    (void)state;
    Emb e = {0};
    add_hex(&e, 0.0, 0.0, 1);
    /* a triangle tied to the vertex (1, 0) by one 1.2-long link */
    add(&e, 2.2, 0.0);
    add(&e, 3.0, 0.6);
    add(&e, 3.0, -0.6);
    assert_int_equal(build_default(&e), 0);
    check_mesh();
    assert_int_equal(mesh.n_nodes, 7);
    assert_int_equal(mesh.n_cut, 3);
    assert_int_equal(mesh.n_springs, 12);
}

static void test_body_largest_piece_kept(void **state)
{
    (void)state;
    Emb e = {0};
    add_hex(&e, 0.0, 0.0, 1);  /* cells 0..6: 6 triangles */
    add_hex(&e, 10.0, 0.0, 2); /* cells 7..25: 24 triangles */
    assert_int_equal(build_default(&e), 0);
    check_mesh();
    assert_int_equal(mesh.n_nodes, 19);
    assert_int_equal(mesh.n_tris, 24);
    assert_int_equal(mesh.n_cut, 7);
    for (int i = 0; i < mesh.n_nodes; i++)
        assert_int_equal(mesh.cell[i], 7 + i);
    /* order does not matter: the big piece first */
    Emb f = {0};
    add_hex(&f, 10.0, 0.0, 2);
    add_hex(&f, 0.0, 0.0, 1);
    assert_int_equal(build_default(&f), 0);
    assert_int_equal(mesh.n_nodes, 19);
    assert_int_equal(mesh.cell[18], 18);
}

static void test_body_period_phase_scaled(void **state)
{
    (void)state;
    Emb e = {0};
    add_hex(&e, 0.0, 0.0, 1);
    const double u[7] = {0.0, 1.0, 0.5, 0.25, -3.0, 7.0, NAN};
    for (int i = 0; i < 7; i++)
        e.up[i] = e.uf[i] = u[i];
    BodyParams p;
    body_params_default(&p);
    SimParams sp;
    sim_params_default(&sp);
    sp.period_min = 0.4;
    sp.period_max = 2.4;
    assert_int_equal(build_sp(&e, &p, &sp), 0);
    /* expected period = 0.4 + 2 uc, phase = -pi + 2 pi uc, uc = clamp(u), NaN -> 0.5;
     * 1e-15: one multiply-add on O(1) values */
    const double uc[7] = {0.0, 1.0, 0.5, 0.25, 0.0, 1.0, 0.5};
    for (int i = 0; i < 7; i++) {
        assert_int_equal(mesh.cell[i], i);
        assert_true(fabs(mesh.period[i] - (0.4 + 2.0 * uc[i])) <= 1e-15);
        assert_true(fabs(mesh.phase[i] - (-PI + 2.0 * PI * uc[i])) <= 1e-15);
    }
    /* body_unit maps a signed output range and clamps */
    assert_true(body_unit(0.0, -1.0, 1.0) == 0.5);
    assert_true(body_unit(-2.0, -1.0, 1.0) == 0.0);
    assert_true(body_unit(INFINITY, -1.0, 1.0) == 1.0);
    assert_true(body_unit(NAN, -1.0, 1.0) == 0.5);
}

static void test_body_invalid_bodies(void **state)
{
    (void)state;
    Emb e = {0};
    for (int n = 0; n <= 2; n++) {
        e.n = 0;
        for (int i = 0; i < n; i++)
            add(&e, i, 0.0);
        assert_int_equal(build_default(&e), 0);
        assert_false(mesh.valid);
        assert_int_equal(mesh.reason, BODY_TOO_FEW_CELLS);
        assert_int_equal(mesh.n_nodes, 0);
    }
    e.n = 0;
    for (int i = 0; i < 5; i++)
        add(&e, 0.5 * i, 0.25 * i);
    assert_int_equal(build_default(&e), 0);
    assert_false(mesh.valid);
    assert_int_equal(mesh.reason, BODY_COLLINEAR);
    /* three cells at one place */
    e.n = 0;
    for (int i = 0; i < 3; i++)
        add(&e, 1.0, 1.0);
    assert_int_equal(build_default(&e), 0);
    assert_false(mesh.valid);
    assert_int_equal(mesh.reason, BODY_TOO_FEW_CELLS);
    /* cells farther apart than the link length */
    e.n = 0;
    add(&e, 0.0, 0.0);
    add(&e, 2.0, 0.0);
    add(&e, 1.0, 2.0);
    assert_int_equal(build_default(&e), 0);
    assert_false(mesh.valid);
    assert_int_equal(mesh.reason, BODY_NO_TRIANGLE);
    assert_int_equal(mesh.n_cut, 3);
}

static void test_body_full_embryo_256(void **state)
{
    (void)state;
    /* 16 x 16 cells, rows offset by half a cell: 256 nodes, nothing cut */
    Emb e = {0};
    for (int j = 0; j < 16; j++)
        for (int i = 0; i < 16; i++)
            add(&e, i + 0.5 * (j % 2), j * sqrt(3.0) / 2.0);
    assert_int_equal(build_default(&e), 0);
    check_mesh();
    assert_int_equal(mesh.n_nodes, 256);
    assert_int_equal(mesh.n_cut, 0);
    assert_int_equal(mesh.n_outline, 60);
    assert_int_equal(mesh.n_tris, 2 * 256 - 60 - 2);
    assert_true(mesh.n_springs <= BODY_MAX_SPRINGS);
}

static void test_body_fills_sim_world(void **state)
{
    (void)state;
    Emb e = {0};
    add_hex(&e, 0.0, 0.0, 2);
    for (int i = 0; i < e.n; i++)
        e.up[i] = e.uf[i] = (double)i / e.n;
    assert_int_equal(build_default(&e), 0);
    SimParams sp;
    sim_params_default(&sp);
    Status st;
    st_clear(&st);
    SimWorld *w = sim_world_create(BODY_MAX_SPRINGS, &st);
    assert_non_null(w);
    assert_int_equal(body_fill_world(&mesh, &sp, w, &st), 0);
    assert_int_equal(w->n_nodes, mesh.n_nodes);
    assert_int_equal(w->n_springs, mesh.n_springs);
    assert_int_equal(w->n_tris, mesh.n_tris);
    assert_int_equal(w->n_edges, mesh.n_outline);
    /* at rest: every triangle's area is its S0 (same formula on the same
     * coordinates: exact), every spring at its rest length */
    for (int t = 0; t < w->n_tris; t++)
        assert_true(sim_triangle_area(w, w->ta[t], w->tb[t], w->tc[t]) == w->area0[t]);
    for (int i = 0; i < w->n_nodes; i++) {
        assert_true(w->period[i] == mesh.period[i]);
        assert_true(w->phase[i] == mesh.phase[i]);
        assert_true(w->mass[i] == sp.node_mass);
    }
    /* an invalid mesh empties the world */
    e.n = 2;
    assert_int_equal(build_default(&e), 0);
    assert_int_equal(body_fill_world(&mesh, &sp, w, &st), 0);
    assert_int_equal(w->n_nodes, 0);
    sim_world_destroy(w);
}

static void test_body_bad_arguments_refused(void **state)
{
    (void)state;
    static Emb e;
    e.n = 0;
    for (int i = 0; i < 257; i++)
        add(&e, i % 17, i / 17);
    BodyParams p;
    body_params_default(&p);
    SimParams sp;
    sim_params_default(&sp);
    BodyEmbryo be = {e.n, e.x, e.y, e.up, e.uf};
    Status st;
    st_clear(&st);
    assert_int_equal(body_build(&p, &sp, &be, LINK, work, &mesh, &st), -1);
    assert_true(strstr(st.msg, "257 cells") != NULL);
    be.n = 10;
    assert_int_equal(body_build(&p, &sp, &be, 0.0, work, &mesh, &st), -1);
    assert_int_equal(body_build(&p, &sp, &be, NAN, work, &mesh, &st), -1);
    e.x[3] = NAN;
    assert_int_equal(body_build(&p, &sp, &be, LINK, work, &mesh, &st), -1);
    assert_true(strstr(st.msg, "not finite") != NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_body_hexagon_outline_and_s0),
        cmocka_unit_test(test_body_rest_and_s0_from_final_geometry),
        cmocka_unit_test(test_body_protrusion_one_cell_thick_cut),
        cmocka_unit_test(test_body_piece_hanging_by_one_cell_cut),
        cmocka_unit_test(test_body_piece_hanging_by_one_spring_cut),
        cmocka_unit_test(test_body_largest_piece_kept),
        cmocka_unit_test(test_body_period_phase_scaled),
        cmocka_unit_test(test_body_invalid_bodies),
        cmocka_unit_test(test_body_full_embryo_256),
        cmocka_unit_test(test_body_fills_sim_world),
        cmocka_unit_test(test_body_bad_arguments_refused),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
