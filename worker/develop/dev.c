/* SPDX-License-Identifier: GPL-3.0-or-later */
/* dev.c - development (see dev.h for the rules). One step:
 *   1. every update_every steps: GRN update (one batch), deaths, births;
 *      then a full triangulation and the one-piece rule;
 *   2. disc physics (sim_disc_step) with springs on the current links;
 *   3. neighbours for the new positions: the last triangulation is kept
 *      while it is provably still the Delaunay triangulation (below),
 *      otherwise the centres are triangulated again; links over
 *      link_factor diameters dropped; the one-piece rule.
 * So at the start of every step the links are those of a fresh
 * triangulation of the current centres and the embryo is one piece.
 *
 * This file is the embryo's lifecycle (create, run, save and restore,
 * read-out) and its cell arrays; the step's parts live beside it:
 * dev_grn.c (1), dev_links.c (3: links, the one-piece rule), dev_mesh.c
 * (3: the triangulation and its certificate). */
#include "dev_internal.h"

#include <stdlib.h>
#include <string.h>

struct DevState {
    int cap, n, step, next_id, n_died, n_detached, nonfinite, first_alive, n_div_tried, n_div_refused;
    double ax, ay, t;
    double *px, *py, *vx, *vy, *theta, *m1, *m2;
    int32_t *id, *birth;
};

static void *xcalloc(size_t n, size_t size, int *fail)
{
    void *p = calloc(n ? n : 1, size);
    if (!p)
        *fail = 1;
    return p;
}

/* ---- the cell arrays ---------------------------------------------------- */

/* Writes every per-cell field of slot k. */
void dev_put_cell(DevEmbryo *e, int k, double x, double y, double vx, double vy, double theta,
                  double m1, double m2, int32_t id, int32_t birth)
{
    SimWorld *w = e->w;
    w->px[k] = x;
    w->py[k] = y;
    w->vx[k] = vx;
    w->vy[k] = vy;
    e->theta[k] = theta;
    e->m1[k] = m1;
    e->m2[k] = m2;
    e->id[k] = id;
    e->birth[k] = birth;
}

/* Drops the cells with drop[i] != 0 (order kept); appends nothing. */
void dev_compact(DevEmbryo *e, const uint8_t *drop)
{
    SimWorld *w = e->w;
    int n = w->n_nodes, k = 0;
    for (int i = 0; i < n; i++) {
        if (drop[i]) {
            if (e->id[i] == 0 && e->first_alive) {
                e->first_alive = 0;
                e->ax = w->px[i];
                e->ay = w->py[i];
            }
            continue;
        }
        dev_put_cell(e, k, w->px[i], w->py[i], w->vx[i], w->vy[i], e->theta[i], e->m1[i], e->m2[i],
                     e->id[i], e->birth[i]);
        k++;
    }
    w->n_nodes = k;
}

/* ---- lifecycle ---------------------------------------------------------- */

DevEmbryo *dev_create(const DevParams *p, const SimParams *sp, Status *st)
{
    if (p->max_cells < 1 || p->max_cells > DEV_MAX_CELLS_HARD || p->update_every < 1 ||
        !(p->coord_scale > 0) || !(p->free_factor > 0 && p->free_factor < 1) ||
        !(p->link_factor > 0) || !(p->radius > 0) || !(sp->node_mass > 0)) {
        st_fail(st, ST_INVALID,
                "dev_create: [dev] max_cells %d (1..%d), update_every %d (>= 1), coord_scale %g, "
                "free_factor %g (0..1), link_factor %g, [sim] node_mass %g: out of range",
                p->max_cells, DEV_MAX_CELLS_HARD, p->update_every, p->coord_scale, p->free_factor,
                p->link_factor, sp->node_mass);
        return NULL;
    }
    DevEmbryo *e = calloc(1, sizeof *e);
    if (!e) {
        st_fail(st, ST_NOMEM, "dev_create: out of memory");
        return NULL;
    }
    e->p = *p;
    e->sp = *sp;
    int cap = e->cap = p->max_cells;
    e->w = sim_world_create(cap, st);
    if (!e->w) {
        free(e);
        return NULL;
    }
    int f = dev_mesh_init(&e->mesh, cap, st) != 0;
    e->mesh.link_len = p->link_factor * 2.0 * p->radius; /* compute_links' cut */
    /* tests with less slack than 5 % of a diameter are watched at every
     * step (cells move ~3e-3 diameters a step, new daughters up to 0.05),
     * the others budgeted: on bench develop's 256-cell genome 3 % cost
     * 5 % more instructions than 4.5 %, 6 % the same, 9 % 14 % more */
    e->mesh.watch_slack = 0.05 * 2.0 * p->radius;
    size_t c = (size_t)cap, ec = (size_t)e->mesh.edge_cap;
    e->theta = xcalloc(c, sizeof(double), &f);
    e->id = xcalloc(c, sizeof(int32_t), &f);
    e->birth = xcalloc(c, sizeof(int32_t), &f);
    e->m1 = xcalloc(c, sizeof(double), &f);
    e->m2 = xcalloc(c, sizeof(double), &f);
    e->la = xcalloc(ec, sizeof(int32_t), &f);
    e->lb = xcalloc(ec, sizeof(int32_t), &f);
    e->la2 = xcalloc(ec, sizeof(int32_t), &f);
    e->lb2 = xcalloc(ec, sizeof(int32_t), &f);
    e->rest = xcalloc(ec, sizeof(double), &f);
    e->in = xcalloc(c * DEV_N_INPUTS, sizeof(double), &f);
    e->out = xcalloc(c * DEV_N_OUTPUTS, sizeof(double), &f);
    e->adj_start = xcalloc(c + 1, sizeof(int32_t), &f);
    e->adj = xcalloc(2 * ec, sizeof(int32_t), &f);
    e->comp = xcalloc(c, sizeof(int32_t), &f);
    e->queue = xcalloc(c + 1, sizeof(int32_t), &f);
    e->dying = xcalloc(c, 1, &f);
    e->new_theta = xcalloc(c, sizeof(double), &f);
    e->cth = xcalloc(c, sizeof(double), &f);
    e->sth = xcalloc(c, sizeof(double), &f);
    e->thc = xcalloc(c, sizeof(uint64_t), &f);
    e->dx = xcalloc(c, sizeof(double), &f);
    e->dy = xcalloc(c, sizeof(double), &f);
    e->dvx = xcalloc(c, sizeof(double), &f);
    e->dvy = xcalloc(c, sizeof(double), &f);
    e->dth = xcalloc(c, sizeof(double), &f);
    e->dm1 = xcalloc(c, sizeof(double), &f);
    e->dm2 = xcalloc(c, sizeof(double), &f);
    e->did = xcalloc(c, sizeof(int32_t), &f);
    e->grid_next = xcalloc(2 * c, sizeof(int32_t), &f);
    if (f) {
        dev_destroy(e);
        st_fail(st, ST_NOMEM, "dev_create: out of memory for %d cells", cap);
        return NULL;
    }
    for (size_t i = 0; i < ec; i++)
        e->rest[i] = 2.0 * p->radius; /* the sum of two radii */
    for (int i = 0; i < cap; i++) {
        e->cth[i] = 1.0; /* cos and sin of theta +0 (thc's zero bits) */
        e->sth[i] = 0.0;
        e->w->mass[i] = sp->node_mass;
        e->w->inv_mass[i] = 1.0 / sp->node_mass;
    }
    dev_reset(e);
    return e;
}

void dev_destroy(DevEmbryo *e)
{
    if (!e)
        return;
    sim_world_destroy(e->w);
    dev_mesh_free(&e->mesh);
    void *arrays[] = {e->theta, e->id,    e->birth,     e->m1,  e->m2,   e->la,    e->lb,
                      e->la2,   e->lb2,   e->rest,      e->in,  e->out,  e->adj_start, e->adj,
                      e->comp,  e->queue, e->dying,     e->new_theta, e->dx, e->dy, e->dvx,
                      e->dvy,   e->dth,   e->dm1,       e->dm2, e->did,   e->grid_next, e->cth,
                      e->sth,   e->thc};
    for (size_t i = 0; i < sizeof arrays / sizeof arrays[0]; i++)
        free(arrays[i]);
    free(e);
}

void dev_reset(DevEmbryo *e)
{
    SimWorld *w = e->w;
    w->n_nodes = 1;
    w->n_springs = 0;
    w->t = 0.0;
    w->px[0] = w->py[0] = w->vx[0] = w->vy[0] = 0.0;
    e->theta[0] = 0.0;
    e->id[0] = 0;
    e->birth[0] = 0;
    e->m1[0] = e->m2[0] = 0.0;
    e->step = 0;
    e->next_id = 1;
    e->n_died = e->n_detached = e->nonfinite = 0;
    e->n_div_tried = e->n_div_refused = 0;
    e->first_alive = 1;
    e->ax = e->ay = 0.0;
    e->n_links = 0;
    e->one_piece = 0;
    e->n_piece_shortcuts = 0;
    dev_mesh_clear(&e->mesh);
    e->topo_dirty = 1;
    e->springs_dirty = 1;
    memset(&e->times, 0, sizeof e->times);
}

void dev_set_observer(DevEmbryo *e, DevUpdateFn fn, void *user)
{
    e->obs = fn;
    e->obs_user = user;
}

void dev_set_timing(DevEmbryo *e, int on) { e->timing = on; }

void dev_set_life_steps(DevEmbryo *e, int n_steps) { e->life_steps = n_steps > 0 ? n_steps : 0; }

int dev_run(DevEmbryo *e, Net *net, int n_steps, Status *st)
{
    if (net->n_inputs != DEV_N_INPUTS || net->n_outputs != DEV_N_OUTPUTS || net->cap < e->cap) {
        st_fail(st, ST_INVALID,
                "dev_run: the GRN has %d inputs, %d outputs, batch capacity %d; development needs "
                "%d, %d and >= %d (dev.max_cells)",
                net->n_inputs, net->n_outputs, net->cap, DEV_N_INPUTS, DEV_N_OUTPUTS, e->cap);
        return -1;
    }
    double t_start = e->timing ? dev_now_s() : 0.0;
    DevTimes before = e->times;
    int rc = 0;
    if (e->topo_dirty) {
        rc = dev_refresh_neighbours(e, 1, st);
        if (rc)
            return -1;
        e->topo_dirty = 0;
    }
    for (int s = 0; s < n_steps && !e->nonfinite; s++) {
        if (e->step % e->p.update_every == 0) {
            if (dev_grn_update(e, net) && dev_refresh_neighbours(e, 1, st) != 0)
                return -1;
            if (e->obs)
                e->obs(e, e->step, e->obs_user);
        }
        if (e->springs_dirty) {
            /* counts and indices are ours and valid: edges of a
             * triangulation of the n live cells (at most 3 n - 6, the
             * world's spring capacity), rest lengths one diameter */
            sim_world_put_springs(e->w, e->la, e->lb, e->rest, e->n_links);
            e->springs_dirty = 0;
        }
        unsigned flags = 0;
        DEV_TIMED(e, physics, flags = sim_disc_step(e->w, &e->sp, 1));
        e->step++;
        if (flags & SIM_FLAG_NONFINITE) {
            e->nonfinite = 1;
            break;
        }
        if (dev_refresh_neighbours(e, 0, st) != 0)
            return -1;
    }
    if (e->timing) {
        double spent = dev_now_s() - t_start;
        double inner = (e->times.triangulate - before.triangulate) +
                       (e->times.physics - before.physics) + (e->times.network - before.network);
        e->times.other += spent - inner;
    }
    return rc;
}

DevState *dev_state_create(const DevEmbryo *e)
{
    DevState *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    int f = 0;
    size_t c = (size_t)e->cap;
    s->cap = e->cap;
    s->px = xcalloc(c, sizeof(double), &f);
    s->py = xcalloc(c, sizeof(double), &f);
    s->vx = xcalloc(c, sizeof(double), &f);
    s->vy = xcalloc(c, sizeof(double), &f);
    s->theta = xcalloc(c, sizeof(double), &f);
    s->m1 = xcalloc(c, sizeof(double), &f);
    s->m2 = xcalloc(c, sizeof(double), &f);
    s->id = xcalloc(c, sizeof(int32_t), &f);
    s->birth = xcalloc(c, sizeof(int32_t), &f);
    if (f) {
        dev_state_destroy(s);
        return NULL;
    }
    return s;
}

void dev_state_destroy(DevState *s)
{
    if (!s)
        return;
    free(s->px);
    free(s->py);
    free(s->vx);
    free(s->vy);
    free(s->theta);
    free(s->m1);
    free(s->m2);
    free(s->id);
    free(s->birth);
    free(s);
}

#define COPY_CELLS(dst, src, n)                                                                     \
    do {                                                                                            \
        size_t nd_ = (size_t)(n) * sizeof(double);                                                  \
        memcpy((dst)->px, (src)->px, nd_);                                                          \
        memcpy((dst)->py, (src)->py, nd_);                                                          \
        memcpy((dst)->vx, (src)->vx, nd_);                                                          \
        memcpy((dst)->vy, (src)->vy, nd_);                                                          \
    } while (0)

void dev_save(const DevEmbryo *e, DevState *s)
{
    int n = e->w->n_nodes;
    s->n = n;
    s->step = e->step;
    s->next_id = e->next_id;
    s->n_died = e->n_died;
    s->n_div_tried = e->n_div_tried;
    s->n_div_refused = e->n_div_refused;
    s->n_detached = e->n_detached;
    s->nonfinite = e->nonfinite;
    s->first_alive = e->first_alive;
    s->ax = e->ax;
    s->ay = e->ay;
    s->t = e->w->t;
    COPY_CELLS(s, e->w, n);
    memcpy(s->theta, e->theta, (size_t)n * sizeof(double));
    memcpy(s->m1, e->m1, (size_t)n * sizeof(double));
    memcpy(s->m2, e->m2, (size_t)n * sizeof(double));
    memcpy(s->id, e->id, (size_t)n * sizeof(int32_t));
    memcpy(s->birth, e->birth, (size_t)n * sizeof(int32_t));
}

void dev_restore(DevEmbryo *e, const DevState *s)
{
    int n = s->n <= e->cap ? s->n : e->cap;
    e->w->n_nodes = n;
    e->step = s->step;
    e->next_id = s->next_id;
    e->n_died = s->n_died;
    e->n_div_tried = s->n_div_tried;
    e->n_div_refused = s->n_div_refused;
    e->n_detached = s->n_detached;
    e->nonfinite = s->nonfinite;
    e->first_alive = s->first_alive;
    e->ax = s->ax;
    e->ay = s->ay;
    e->w->t = s->t;
    COPY_CELLS(e->w, s, n);
    memcpy(e->theta, s->theta, (size_t)n * sizeof(double));
    memcpy(e->m1, s->m1, (size_t)n * sizeof(double));
    memcpy(e->m2, s->m2, (size_t)n * sizeof(double));
    memcpy(e->id, s->id, (size_t)n * sizeof(int32_t));
    memcpy(e->birth, s->birth, (size_t)n * sizeof(int32_t));
    /* the links are rebuilt from a fresh triangulation at the next
     * dev_run: the same links the uninterrupted run has (the certificate
     * only skips triangulations whose result is known) */
    e->n_links = 0;
    e->one_piece = 0;
    e->mesh.tracked = 0;
    e->topo_dirty = 1;
    e->springs_dirty = 1;
}

int dev_n_cells(const DevEmbryo *e) { return e->w->n_nodes; }
int dev_step(const DevEmbryo *e) { return e->step; }
int dev_cells_created(const DevEmbryo *e) { return e->next_id; }
int dev_cells_died(const DevEmbryo *e) { return e->n_died; }
int dev_cells_detached(const DevEmbryo *e) { return e->n_detached; }
int dev_divisions_tried(const DevEmbryo *e) { return e->n_div_tried; }
int dev_divisions_refused(const DevEmbryo *e) { return e->n_div_refused; }
int dev_nonfinite(const DevEmbryo *e) { return e->nonfinite; }
const double *dev_x(const DevEmbryo *e) { return e->w->px; }
const double *dev_y(const DevEmbryo *e) { return e->w->py; }
const int32_t *dev_birth(const DevEmbryo *e) { return e->birth; }
DevTimes dev_times(const DevEmbryo *e) { return e->times; }

int dev_links(const DevEmbryo *e, const int32_t **a, const int32_t **b)
{
    *a = e->la;
    *b = e->lb;
    return e->n_links;
}

int dev_cells(DevEmbryo *e, Net *net, DevCell *out, int cap)
{
    int n = e->w->n_nodes;
    if (n == 0 || net->n_inputs != DEV_N_INPUTS || net->n_outputs != DEV_N_OUTPUTS || net->cap < n)
        return 0;
    double ax = e->ax, ay = e->ay; /* grn_eval may move the anchor: keep state unchanged */
    dev_build_adjacency(e);
    dev_grn_eval(e, net, ~(uint64_t)0);
    e->ax = ax;
    e->ay = ay;
    int k = 0;
    for (int i = 0; i < n && k < cap; i++, k++) {
        out[k].x = e->w->px[i];
        out[k].y = e->w->py[i];
        out[k].id = e->id[i];
        out[k].birth = e->birth[i];
        out[k].period = e->out[i * DEV_N_OUTPUTS + DEV_OUT_PERIOD];
        out[k].phase = e->out[i * DEV_N_OUTPUTS + DEV_OUT_PHASE];
    }
    return k;
}