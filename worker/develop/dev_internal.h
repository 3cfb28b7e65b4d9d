/* SPDX-License-Identifier: GPL-3.0-or-later */
/* dev_internal.h - what the files of development share and nobody else
 * uses: the embryo itself. dev.c is its lifecycle (create, run, save,
 * restore, read-out), dev_links.c its links and the one-piece rule,
 * dev_grn.c the GRN update (morphogens, apoptosis, division), dev_mesh.c
 * the triangulation it owns. */
#ifndef MM_DEV_INTERNAL_H
#define MM_DEV_INTERNAL_H

#include "common/clock.h"

#include "dev.h"
#include "dev_mesh.h"

#define DEV_PI 3.14159265358979323846
#define DEV_GRID_BUCKETS 1024 /* a power of two */

#define DEV_GONE_MAX 16

struct DevEmbryo {
    DevParams p;
    SimParams sp;
    int cap;
    int life_steps; /* the GRN time input's span (dev_set_life_steps); 0: larva + adult steps */
    SimWorld *w; /* px, py, vx, vy, n_nodes: the cells */
    double *theta;     /* orientation (division direction), rad */
    int32_t *id, *birth;
    double *m1, *m2;   /* morphogen outputs of the last update */
    int step, next_id, n_died, n_detached, nonfinite;
    int n_div_tried, n_div_refused; /* divisions wanted (alive, uninhibited) / refused: spot occupied */
    int first_alive;
    double ax, ay;     /* the first cell's position (frozen when it is gone) */

    /* current links (the cut applied), and the spare buffer */
    int n_links;
    int32_t *la, *lb, *la2, *lb2;
    double *rest;
    int springs_dirty, topo_dirty;
    int links_changed; /* since the last one-piece check */
    /* the one-piece rule's shortcut (dev_links.c): the links were found
     * one piece and only moves changed them since; the links the last
     * change took away (n_gone -1: more than DEV_GONE_MAX) */
    int one_piece, n_gone;
    int32_t gone[2 * DEV_GONE_MAX];
    int64_t n_piece_shortcuts; /* one-piece checks the shortcut answered */

    DevMesh mesh; /* last triangulation and what proves it still Delaunay */

    /* scratch */
    double *in, *out;
    int32_t *adj_start, *adj, *comp, *queue;
    uint8_t *dying;
    double *new_theta;
    double *cth, *sth; /* cos, sin of each slot's thc (division directions) */
    uint64_t *thc;     /* per slot, the bits of the theta cth and sth are of */
    double *dx, *dy, *dvx, *dvy, *dth, *dm1, *dm2;
    int32_t *did;
    /* divisions: a hash grid of the cells and daughters (dev_grn.c) */
    int32_t grid_head[DEV_GRID_BUCKETS];
    int32_t *grid_next; /* 2 cap: cell j, daughter n + k */
    int grid_far;       /* some point too far for the grid: try every point */

    int timing;
    DevTimes times;
    DevUpdateFn obs;
    void *obs_user;
};

static inline double dev_now_s(void) { return clock_wall_s(); }

/* stmt, its wall time added to e->times.field when timing is on */
#define DEV_TIMED(e, field, stmt)                                                                   \
    do {                                                                                            \
        double t0_ = (e)->timing ? dev_now_s() : 0.0;                                               \
        stmt;                                                                                       \
        if ((e)->timing)                                                                            \
            (e)->times.field += dev_now_s() - t0_;                                                  \
    } while (0)

/* dev.c: the cell arrays. Writes every per-cell field of slot k. */
void dev_put_cell(DevEmbryo *e, int k, double x, double y, double vx, double vy, double theta,
                  double m1, double m2, int32_t id, int32_t birth);
/* Drops the cells with drop[i] != 0 (order kept); appends nothing. */
void dev_compact(DevEmbryo *e, const uint8_t *drop);

/* dev_links.c: neighbours. CSR adjacency of the current links
 * (adj_start, adj), for morphogens, orientations and pieces. */
void dev_build_adjacency(DevEmbryo *e);
/* Number of cells with skip[i] == 0 reachable from start over links
 * avoiding skipped cells (skip may be NULL); comp[] gets 1 for reached
 * cells. 0 when start < 0. */
int dev_reach_count(DevEmbryo *e, const uint8_t *skip, int start);
/* Links for the current centres: the mesh kept (or mended) while it is
 * provably Delaunay, else triangulated again (always when force); links
 * over link_factor diameters dropped; then the one-piece rule. 0, or -1
 * with st set when CGAL fails. */
int dev_refresh_neighbours(DevEmbryo *e, int force, Status *st);

/* dev_grn.c: the GRN. Inputs of every live cell at the current state,
 * then one batch into e->out of the outputs j with bit j of want set (the
 * others 0: net_eval_batch_some). Needs the adjacency of the current
 * links. */
void dev_grn_eval(DevEmbryo *e, Net *net, uint64_t want);
/* One update: morphogens, apoptosis, then divisions; 1 when the cell set
 * changed. */
int dev_grn_update(DevEmbryo *e, Net *net);

#endif
