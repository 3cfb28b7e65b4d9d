/* SPDX-License-Identifier: GPL-3.0-or-later */
/* world.c - SimWorld: allocation once, setters that copy (no allocation),
 * geometry helpers. */
#include "sim_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Scratch doubles per node: RK4 needs x0, v0, 4 accumulators and stage
 * state (10 arrays of n); backward Euler's CG needs f0, b, r, p, Ap, dv,
 * perturbed x and v (12 arrays of n). 24 covers both with room. */
#define SIM_SCRATCH_PER_NODE 36

SimWorld *sim_world_create(int cap_nodes, Status *st)
{
    if (cap_nodes < 1 || cap_nodes > 4096) {
        st_fail(st, ST_INVALID, "sim_world_create: capacity %d nodes, expected 1..4096", cap_nodes);
        return NULL;
    }
    SimWorld *w = calloc(1, sizeof *w);
    if (!w) {
        st_fail(st, ST_NOMEM, "sim_world_create: out of memory");
        return NULL;
    }
    int n = cap_nodes;
    w->cap_nodes = n;
    w->cap_springs = SIM_CAP_SPRINGS(n);
    w->cap_tris = SIM_CAP_TRIS(n);
    w->cap_edges = SIM_CAP_EDGES(n);
    w->cap_pairs = n * w->cap_edges;
    int ok = 1;
#define ALLOC(ptr, count) ok &= ((ptr) = calloc((size_t)(count), sizeof *(ptr))) != NULL
    ALLOC(w->px, n);
    ALLOC(w->py, n);
    ALLOC(w->vx, n);
    ALLOC(w->vy, n);
    ALLOC(w->fx, n);
    ALLOC(w->fy, n);
    ALLOC(w->mass, n);
    ALLOC(w->inv_mass, n);
    ALLOC(w->period, n);
    ALLOC(w->phase, n);
    ALLOC(w->act, n);
    ALLOC(w->omega, n);
    ALLOC(w->osc_s, n);
    ALLOC(w->osc_c, n);
    ALLOC(w->rot_c, n);
    ALLOC(w->rot_s, n);
    ALLOC(w->sa, w->cap_springs);
    ALLOC(w->sb, w->cap_springs);
    ALLOC(w->rest, w->cap_springs);
    ALLOC(w->ta, w->cap_tris);
    ALLOC(w->tb, w->cap_tris);
    ALLOC(w->tc, w->cap_tris);
    ALLOC(w->area0, w->cap_tris);
    ALLOC(w->ea, w->cap_edges);
    ALLOC(w->eb, w->cap_edges);
    ALLOC(w->scratch, (size_t)n * SIM_SCRATCH_PER_NODE);
    ALLOC(w->pair_node, w->cap_pairs);
    ALLOC(w->pair_edge, w->cap_pairs);
    ALLOC(w->ref_x, n);
    ALLOC(w->ref_y, n);
    ALLOC(w->fn, n);
    ALLOC(w->onode, n);
    ALLOC(w->o_order, n);
    ALLOC(w->o_x, n);
    ALLOC(w->o_order_y, n);
    ALLOC(w->o_y, n);
    ALLOC(w->o_xo, n);
    ALLOC(w->o_yo, n);
    ALLOC(w->ko_sa, w->cap_springs);
    ALLOC(w->ko_sb, w->cap_springs);
    ALLOC(w->ko_ta, w->cap_tris);
    ALLOC(w->ko_tb, w->cap_tris);
    ALLOC(w->ko_tc, w->cap_tris);
    ALLOC(w->ko_ea, w->cap_edges);
    ALLOC(w->ko_eb, w->cap_edges);
    ALLOC(w->o_rank, n);
    ALLOC(w->o_rank_y, n);
#undef ALLOC
    /* aligned_alloc wants a multiple of the alignment */
    ok &= (w->kr = aligned_alloc(64, (size_t)n * 8 * sizeof(double))) != NULL;
    w->simd = sim_cpu_has_avx2();
    if (!ok) {
        sim_world_destroy(w);
        st_fail(st, ST_NOMEM, "sim_world_create: out of memory for %d nodes", n);
        return NULL;
    }
    w->osc_step = -1;
    w->contact_d2_min = INFINITY;
    return w;
}

void sim_world_destroy(SimWorld *w)
{
    if (!w)
        return;
    void *ptrs[] = {w->px,    w->py,     w->vx,       w->vy,        w->fx,        w->fy,
                    w->mass,  w->inv_mass, w->period, w->phase,     w->act,       w->omega,
                    w->osc_s, w->osc_c,  w->rot_c,    w->rot_s,     w->sa,        w->sb,
                    w->rest,  w->ta,     w->tb,       w->tc,        w->area0,     w->ea,
                    w->eb,    w->scratch, w->pair_node, w->pair_edge, w->ref_x,   w->ref_y,
                    w->fn,    w->onode,  w->o_order, w->o_x, w->o_order_y, w->o_y,
                    w->kr,    w->o_xo,   w->o_yo,     w->o_rank,    w->o_rank_y,  w->ko_sa,
                    w->ko_sb, w->ko_ta,  w->ko_tb,    w->ko_tc,     w->ko_ea,     w->ko_eb};
    for (size_t i = 0; i < sizeof ptrs / sizeof ptrs[0]; i++)
        free(ptrs[i]);
    free(w);
}

void sim_world_clear(SimWorld *w)
{
    if (!w)
        return;
    w->n_nodes = w->n_springs = w->n_tris = w->n_edges = 0;
    w->n_pairs = 0;
    w->pairs_valid = 0;
    w->contact_d2_min = INFINITY;
    w->t = 0.0;
    w->n_steps = 0;
    w->osc_step = -1;
}

/* The AVX2 kernel's node records of idx (kernel_avx2.c). */
static void record_offsets(const SimWorld *w, double **ko, const int32_t *idx, int n)
{
    for (int i = 0; i < n; i++)
        ko[i] = w->kr + (size_t)idx[i] * 8;
}

static int check_index(const int32_t *idx, int n, int n_nodes)
{
    for (int i = 0; i < n; i++)
        if (idx[i] < 0 || idx[i] >= n_nodes)
            return i;
    return -1;
}

int sim_world_set_nodes(SimWorld *w, const double *x, const double *y, double mass, int n, Status *st)
{
    if (n < 0 || n > w->cap_nodes)
        return st_fail(st, ST_INVALID, "sim_world_set_nodes: %d nodes, capacity %d", n, w->cap_nodes);
    if (!(mass > 0.0) || !isfinite(mass))
        return st_fail(st, ST_INVALID, "sim_world_set_nodes: mass %g, expected > 0", mass);
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]) || !isfinite(y[i]))
            return st_fail(st, ST_INVALID, "sim_world_set_nodes: node %d position not finite", i);
    if (n > 0) {
        memcpy(w->px, x, (size_t)n * sizeof *x);
        memcpy(w->py, y, (size_t)n * sizeof *y);
    }
    for (int i = 0; i < n; i++) {
        w->vx[i] = w->vy[i] = 0.0;
        w->mass[i] = mass;
        w->inv_mass[i] = 1.0 / mass;
        w->period[i] = 1.0;
        w->phase[i] = 0.0;
        w->omega[i] = 2.0 * SIM_PI;
        w->act[i] = 0.0;
    }
    w->n_nodes = n;
    w->n_onode = 0;
    w->n_edges = 0; /* edges refer to the old nodes */
    w->pairs_valid = 0;
    w->osc_step = -1; /* new periods and phases */
    return 0;
}

int sim_world_set_springs(SimWorld *w, const int32_t *a, const int32_t *b, const double *rest, int n,
                          Status *st)
{
    if (n < 0 || n > w->cap_springs)
        return st_fail(st, ST_INVALID, "sim_world_set_springs: %d springs, capacity %d", n,
                       w->cap_springs);
    int bad = check_index(a, n, w->n_nodes);
    if (bad < 0)
        bad = check_index(b, n, w->n_nodes);
    if (bad >= 0)
        return st_fail(st, ST_INVALID, "sim_world_set_springs: spring %d node index out of 0..%d", bad,
                       w->n_nodes - 1);
    for (int i = 0; i < n; i++)
        if (!isfinite(rest[i]) || rest[i] < 0.0)
            return st_fail(st, ST_INVALID, "sim_world_set_springs: spring %d rest %g, expected >= 0", i,
                           rest[i]);
    sim_world_put_springs(w, a, b, rest, n);
    return 0;
}

void sim_world_put_springs(SimWorld *w, const int32_t *a, const int32_t *b, const double *rest, int n)
{
    if (n > 0) {
        memcpy(w->sa, a, (size_t)n * sizeof *a);
        memcpy(w->sb, b, (size_t)n * sizeof *b);
        memcpy(w->rest, rest, (size_t)n * sizeof *rest);
    }
    record_offsets(w, w->ko_sa, w->sa, n);
    record_offsets(w, w->ko_sb, w->sb, n);
    w->n_springs = n;
}

int sim_world_set_triangles(SimWorld *w, const int32_t *a, const int32_t *b, const int32_t *c,
                            const double *area0, int n, Status *st)
{
    if (n < 0 || n > w->cap_tris)
        return st_fail(st, ST_INVALID, "sim_world_set_triangles: %d triangles, capacity %d", n,
                       w->cap_tris);
    int bad = check_index(a, n, w->n_nodes);
    if (bad < 0)
        bad = check_index(b, n, w->n_nodes);
    if (bad < 0)
        bad = check_index(c, n, w->n_nodes);
    if (bad >= 0)
        return st_fail(st, ST_INVALID, "sim_world_set_triangles: triangle %d node index out of 0..%d",
                       bad, w->n_nodes - 1);
    for (int i = 0; i < n; i++) {
        if (!isfinite(area0[i]))
            return st_fail(st, ST_INVALID, "sim_world_set_triangles: triangle %d S0 not finite", i);
        w->ta[i] = a[i];
        if (area0[i] >= 0.0) {
            w->tb[i] = b[i];
            w->tc[i] = c[i];
            w->area0[i] = area0[i];
        } else { /* clockwise: swap to make S0 > 0 */
            w->tb[i] = c[i];
            w->tc[i] = b[i];
            w->area0[i] = -area0[i];
        }
    }
    record_offsets(w, w->ko_ta, w->ta, n);
    record_offsets(w, w->ko_tb, w->tb, n);
    record_offsets(w, w->ko_tc, w->tc, n);
    w->n_tris = n;
    return 0;
}

int sim_world_set_edges(SimWorld *w, const int32_t *a, const int32_t *b, int n, Status *st)
{
    if (n < 0 || n > w->cap_edges)
        return st_fail(st, ST_INVALID, "sim_world_set_edges: %d edges, capacity %d", n, w->cap_edges);
    int bad = check_index(a, n, w->n_nodes);
    if (bad < 0)
        bad = check_index(b, n, w->n_nodes);
    if (bad >= 0)
        return st_fail(st, ST_INVALID, "sim_world_set_edges: edge %d node index out of 0..%d", bad,
                       w->n_nodes - 1);
    if (n > 0) {
        memcpy(w->ea, a, (size_t)n * sizeof *a);
        memcpy(w->eb, b, (size_t)n * sizeof *b);
    }
    record_offsets(w, w->ko_ea, w->ea, n);
    record_offsets(w, w->ko_eb, w->eb, n);
    w->n_edges = n;
    /* outline nodes, in index order (marks in fn, which is scratch here) */
    for (int i = 0; i < w->n_nodes; i++)
        w->fn[i] = 0.0;
    for (int e = 0; e < n; e++)
        w->fn[a[e]] = w->fn[b[e]] = 1.0;
    w->n_onode = 0;
    for (int i = 0; i < w->n_nodes; i++) {
        if (w->fn[i] != 0.0) {
            w->o_order[w->n_onode] = i;
            w->o_order_y[w->n_onode] = i;
            w->onode[w->n_onode++] = i;
        }
        w->fn[i] = 0.0;
    }
    w->pairs_valid = 0;
    return 0;
}

int sim_world_set_oscillators(SimWorld *w, const double *period, const double *phase, int n, Status *st)
{
    if (n != w->n_nodes)
        return st_fail(st, ST_INVALID, "sim_world_set_oscillators: %d values for %d nodes", n,
                       w->n_nodes);
    for (int i = 0; i < n; i++)
        if (!isfinite(period[i]) || !(period[i] > 0.0) || !isfinite(phase[i]))
            return st_fail(st, ST_INVALID,
                           "sim_world_set_oscillators: node %d period %g phase %g, expected finite, "
                           "period > 0",
                           i, period[i], phase[i]);
    for (int i = 0; i < n; i++) {
        w->period[i] = period[i];
        w->phase[i] = phase[i];
        w->omega[i] = 2.0 * SIM_PI / period[i];
    }
    return 0;
}

double sim_period_from_output(const SimParams *p, double out01)
{
    double o = out01;
    if (!(o == o))
        o = 0.5;
    o = o < 0.0 ? 0.0 : (o > 1.0 ? 1.0 : o);
    return p->period_min + o * (p->period_max - p->period_min);
}

double sim_phase_from_output(double out01)
{
    double o = out01;
    if (!(o == o))
        o = 0.5;
    o = o < 0.0 ? 0.0 : (o > 1.0 ? 1.0 : o);
    return -SIM_PI + 2.0 * SIM_PI * o;
}

double sim_triangle_area(const SimWorld *w, int a, int b, int c)
{
    return 0.5 * ((w->px[b] - w->px[a]) * (w->py[c] - w->py[a]) -
                  (w->px[c] - w->px[a]) * (w->py[b] - w->py[a]));
}

void sim_world_com(const SimWorld *w, double *cx, double *cy)
{
    double sx = 0.0, sy = 0.0, sm = 0.0;
    for (int i = 0; i < w->n_nodes; i++) {
        sx += w->mass[i] * w->px[i];
        sy += w->mass[i] * w->py[i];
        sm += w->mass[i];
    }
    *cx = sm > 0.0 ? sx / sm : 0.0;
    *cy = sm > 0.0 ? sy / sm : 0.0;
}

const char *sim_integrator_name(SimIntegrator i)
{
    switch (i) {
    case SIM_INT_SYMPLECTIC_EULER: return "symplectic_euler";
    case SIM_INT_RK4: return "rk4";
    case SIM_INT_BACKWARD_EULER: return "backward_euler";
    }
    return "?";
}

const char *sim_scene_name(SimScene s)
{
    switch (s) {
    case SIM_SCENE_WATER: return "water";
    case SIM_SCENE_LAND: return "land";
    case SIM_SCENE_DISC: return "disc";
    case SIM_SCENE_UPHILL: return "uphill";
    case SIM_SCENE_SHORE: return "shore";
    }
    return "?";
}

int sim_scene_has_ground(SimScene s)
{
    return s == SIM_SCENE_LAND || s == SIM_SCENE_UPHILL || s == SIM_SCENE_SHORE;
}
