/* SPDX-License-Identifier: GPL-3.0-or-later */
/* dev_grn.c - the GRN (one network shared by all cells, dev.h): its
 * inputs per cell (bias, time, position relative to the first cell, the
 * neighbours' mean morphogens), one batch evaluation per update, and the
 * update rules it drives: morphogens, apoptosis (refused when it would
 * split the embryo), division into a free spot in the chosen direction. */
#include "dev_internal.h"

#include <math.h>
#include <string.h>

static double finite_or_zero(double v) { return isfinite(v) ? v : 0.0; }

void dev_grn_eval(DevEmbryo *e, Net *net, uint64_t want)
{
    SimWorld *w = e->w;
    int n = w->n_nodes;
    if (e->first_alive && n > 0 && e->id[0] == 0) {
        e->ax = w->px[0];
        e->ay = w->py[0];
    }
    const int total = e->life_steps > 0 ? e->life_steps : e->p.larva_steps + e->p.adult_steps;
    const double t = total > 0 ? (double)e->step / (double)total : 0.0;
    const double inv_scale = 1.0 / e->p.coord_scale;
    for (int i = 0; i < n; i++) {
        double s1 = 0.0, s2 = 0.0;
        int deg = e->adj_start[i + 1] - e->adj_start[i];
        for (int k = e->adj_start[i]; k < e->adj_start[i + 1]; k++) {
            s1 += e->m1[e->adj[k]];
            s2 += e->m2[e->adj[k]];
        }
        double *in = e->in + (size_t)i * DEV_N_INPUTS;
        in[DEV_IN_BIAS] = 1.0;
        in[DEV_IN_TIME] = t;
        in[DEV_IN_X] = (w->px[i] - e->ax) * inv_scale;
        in[DEV_IN_Y] = (w->py[i] - e->ay) * inv_scale;
        in[DEV_IN_MORPH1] = deg ? s1 / deg : 0.0;
        in[DEV_IN_MORPH2] = deg ? s2 / deg : 0.0;
    }
    net_eval_batch_some(net, n, e->in, e->out, want);
    for (int i = 0; i < n * DEV_N_OUTPUTS; i++)
        e->out[i] = finite_or_zero(e->out[i]);
}

/* Deaths in slot order; one that would disconnect the remaining cells on
 * the current links is refused (the links after the removal are a
 * superset of these, so accepted deaths never split the embryo). Marks
 * e->dying; returns the number of deaths. */
static int apoptosis(DevEmbryo *e, int n)
{
    const double *out = e->out;
    int n_dying = 0;
    for (int i = 0; i < n; i++)
        e->dying[i] = 0;
    for (int i = 0; i < n; i++) {
        if (!(out[i * DEV_N_OUTPUTS + DEV_OUT_APOPTOSIS] > 0.0))
            continue;
        e->dying[i] = 1;
        int start = -1;
        for (int j = 0; j < n && start < 0; j++)
            if (!e->dying[j])
                start = j;
        if (dev_reach_count(e, e->dying, start) == n - n_dying - 1)
            n_dying++;
        else
            e->dying[i] = 0;
    }
    return n_dying;
}

/* Division directions from the orientations at the update's start: the
 * angle output relative to the neighbours' mean orientation (the cell's
 * own when they cancel). Each cell's cos and sin once, not once per
 * neighbour (the same values: they were taken at every link), and kept
 * from one update to the next while the slot's theta keeps its bits
 * (most cells neither divide nor move to another slot between updates;
 * cos and sin of the same bits are the same bits). */
static void division_directions(DevEmbryo *e, int n)
{
    for (int j = 0; j < n; j++) {
        uint64_t b;
        memcpy(&b, &e->theta[j], sizeof b);
        if (b == e->thc[j])
            continue;
        e->thc[j] = b;
        e->cth[j] = cos(e->theta[j]);
        e->sth[j] = sin(e->theta[j]);
    }
    for (int i = 0; i < n; i++) {
        double rx = 0.0, ry = 0.0;
        for (int k = e->adj_start[i]; k < e->adj_start[i + 1]; k++) {
            rx += e->cth[e->adj[k]];
            ry += e->sth[e->adj[k]];
        }
        double ref = (rx * rx + ry * ry > 1e-18) ? atan2(ry, rx) : e->theta[i];
        e->new_theta[i] = ref + DEV_PI * e->out[i * DEV_N_OUTPUTS + DEV_OUT_ANGLE];
    }
}

/* A hash grid of squares a little wider than the free distance, so that
 * every point closer than it to a spot is in the 3 x 3 squares around
 * the spot's (the square index of a coordinate is computed with one
 * rounding; 1 % of slack covers it). Entry j < n is cell j, n + k the
 * k-th daughter. "Is the spot free" is an or over the points, so the
 * grid gives the same answer as trying every point. */
#define GRID_SLACK 1.01

static int grid_key(double v, double inv, int64_t *k)
{
    double q = floor(v * inv);
    if (!(fabs(q) < 1e9))
        return -1; /* far or not finite: the caller tries every point */
    *k = (int64_t)q;
    return 0;
}

static int grid_bucket(int64_t ix, int64_t iy)
{
    return (int)(((uint64_t)ix * 73856093u ^ (uint64_t)iy * 19349663u) & (DEV_GRID_BUCKETS - 1));
}

static void grid_add(DevEmbryo *e, int entry, double x, double y, double inv)
{
    int64_t ix, iy;
    if (grid_key(x, inv, &ix) || grid_key(y, inv, &iy)) {
        e->grid_far = 1;
        return;
    }
    int b = grid_bucket(ix, iy);
    e->grid_next[entry] = e->grid_head[b];
    e->grid_head[b] = entry;
}

static int point_near(const DevEmbryo *e, int n, int entry, double tx, double ty, double free2)
{
    double px = entry < n ? e->w->px[entry] : e->dx[entry - n];
    double py = entry < n ? e->w->py[entry] : e->dy[entry - n];
    double ddx = px - tx, ddy = py - ty;
    return ddx * ddx + ddy * ddy < free2;
}

/* Is any live cell or earlier daughter closer than free to (tx, ty)? */
static int spot_occupied(const DevEmbryo *e, int n, int n_born, double tx, double ty, double free2,
                         double inv)
{
    int64_t ix, iy;
    if (e->grid_far || grid_key(tx, inv, &ix) || grid_key(ty, inv, &iy)) {
        for (int j = 0; j < n; j++)
            if (!e->dying[j] && point_near(e, n, j, tx, ty, free2))
                return 1;
        for (int j = 0; j < n_born; j++)
            if (point_near(e, n, n + j, tx, ty, free2))
                return 1;
        return 0;
    }
    for (int64_t gx = ix - 1; gx <= ix + 1; gx++)
        for (int64_t gy = iy - 1; gy <= iy + 1; gy++)
            for (int j = e->grid_head[grid_bucket(gx, gy)]; j >= 0; j = e->grid_next[j])
                if (point_near(e, n, j, tx, ty, free2))
                    return 1;
    return 0;
}

/* Divisions: each surviving, uninhibited cell whose spot one diameter
 * away in its direction is free (of cells and of earlier daughters),
 * while the live count stays within max_cells; the daughters go to the
 * e->d* arrays. Returns their number. */
static int divisions(DevEmbryo *e, int n, int n_dying)
{
    const SimWorld *w = e->w;
    const double *out = e->out;
    const double diam = 2.0 * e->p.radius, free = e->p.free_factor * diam, free2 = free * free;
    const double inv = 1.0 / (GRID_SLACK * free);
    int n_born = 0;
    for (int b = 0; b < DEV_GRID_BUCKETS; b++)
        e->grid_head[b] = -1;
    e->grid_far = 0;
    for (int j = 0; j < n; j++)
        if (!e->dying[j])
            grid_add(e, j, w->px[j], w->py[j], inv);
    for (int i = 0; i < n; i++) {
        if (e->dying[i] || out[i * DEV_N_OUTPUTS + DEV_OUT_INHIBIT] > 0.0)
            continue;
        if (n - n_dying + n_born >= e->p.max_cells)
            break;
        e->n_div_tried++;
        double th = e->new_theta[i];
        double tx = w->px[i] + diam * cos(th), ty = w->py[i] + diam * sin(th);
        if (spot_occupied(e, n, n_born, tx, ty, free2, inv)) {
            e->n_div_refused++;
            continue;
        }
        e->theta[i] = th;
        e->dx[n_born] = tx;
        e->dy[n_born] = ty;
        e->dvx[n_born] = w->vx[i];
        e->dvy[n_born] = w->vy[i];
        e->dth[n_born] = th;
        e->dm1[n_born] = e->m1[i];
        e->dm2[n_born] = e->m2[i];
        grid_add(e, n + n_born, tx, ty, inv);
        n_born++;
    }
    return n_born;
}

int dev_grn_update(DevEmbryo *e, Net *net)
{
    SimWorld *w = e->w;
    int n = w->n_nodes;
    if (n == 0)
        return 0;
    dev_build_adjacency(e);
    /* the update's rules read every output but the oscillator's (period,
     * phase: read at the end, by dev_cells) */
    const uint64_t rules = ((uint64_t)1 << DEV_N_OUTPUTS) - 1 - ((uint64_t)1 << DEV_OUT_PERIOD) -
                           ((uint64_t)1 << DEV_OUT_PHASE);
    DEV_TIMED(e, network, dev_grn_eval(e, net, rules));
    const double *out = e->out;
    for (int i = 0; i < n; i++) {
        e->m1[i] = out[i * DEV_N_OUTPUTS + DEV_OUT_MORPH1];
        e->m2[i] = out[i * DEV_N_OUTPUTS + DEV_OUT_MORPH2];
    }
    int n_dying = apoptosis(e, n);
    division_directions(e, n);
    int n_born = divisions(e, n, n_dying);
    if (n_dying == 0 && n_born == 0)
        return 0;
    e->n_died += n_dying;
    /* the kept mesh follows the deaths and births (dev_mesh.h); the
     * caller certifies it, or triangulates when it could not */
    int lazy = e->p.lazy_triangulation;
    if (n_dying) {
        if (lazy)
            DEV_TIMED(e, triangulate, dev_mesh_remove(&e->mesh, w->px, w->py, n, e->dying));
        dev_compact(e, e->dying);
    }
    int k = w->n_nodes;
    for (int j = 0; j < n_born; j++, k++) {
        dev_put_cell(e, k, e->dx[j], e->dy[j], e->dvx[j], e->dvy[j], e->dth[j], e->dm1[j], e->dm2[j],
                     e->next_id++, e->step);
        if (lazy)
            DEV_TIMED(e, triangulate, dev_mesh_insert(&e->mesh, w->px, w->py, k));
    }
    w->n_nodes = k;
    return 1;
}
