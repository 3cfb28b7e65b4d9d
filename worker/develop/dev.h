/* SPDX-License-Identifier: GPL-3.0-or-later */
/* dev.h - development: one cell grows into an embryo under a GRN
 * (Joachimczak, Suzuki & Arita 2015, "Developmental model"; docs/development.md).
 *
 * A DevEmbryo owns every array it needs, sized once at dev_create for
 * params->max_cells live cells (256 in the paper); nothing is allocated
 * while stepping. Cells are discs of radius dev.radius (default 0.5 L:
 * sim.h's length unit is one diameter) and mass sim.node_mass in a viscous
 * plane: the disc scene of worker/sim (sim_disc_step: damped springs of
 * rest length 2 radius = sum of radii between neighbours,
 * implicit medium viscosity, no gravity, pressure or actuation; one step
 * = sim.disc_dt). Neighbours = Delaunay edges of the centres
 * (worker/delaunay) no longer than link_factor x diameter.
 *
 * The GRN (common/net) is shared by all cells: inputs 0..5 = bias (1),
 * time (step / (larva_steps + adult_steps), 0 -> 1; a life of other
 * stages sets its span, dev_set_life_steps), x and y relative to
 * the first cell divided by coord_scale, morphogen 1 and 2 inputs (mean of
 * the neighbours' morphogen outputs of the previous update, 0 for a cell
 * without neighbours); outputs 0..6 = DEV_OUT_* below. Outputs are signed
 * sigmoids in (-1, 1); the exact rules, applied every update_every steps to
 * all cells synchronously (one batch evaluation), are:
 *   - apoptosis:  out[APOPTOSIS] > 0 -> the cell dies (unless refused, see
 *                 "one piece" below);
 *   - division:   out[INHIBIT] <= 0 -> the cell tries to divide; the
 *                 direction is theta = ref + pi * out[ANGLE], ref = the
 *                 direction of the mean orientation of its neighbours (its
 *                 own orientation when they cancel or it has none); the
 *                 daughter goes at centre + diameter * (cos, sin)(theta)
 *                 only if no cell (old or born this update) has its centre
 *                 within free_factor x diameter of that spot, and only
 *                 while fewer than max_cells cells live; mother and
 *                 daughter both take orientation theta.
 * One piece: a death that would disconnect the neighbour graph (tested on
 * the current graph minus the dying cells, which is a subgraph of the new
 * one) is refused; if motion or a birth still splits the graph, only the
 * largest piece is kept (ties: the piece holding the oldest cell) and the
 * others are removed and counted in cells_detached.
 *
 * Failure contract: dev_create returns NULL on allocation failure or bad
 * params (message in st). dev_run fails only when the Delaunay shim fails
 * (returns -1, st set); non-finite positions are not a failure: the
 * embryo is marked (dev_nonfinite) and stops developing. */
#ifndef MM_DEV_H
#define MM_DEV_H

#include <stddef.h>
#include <stdint.h>

#include "common/config.h"
#include "common/net.h"
#include "common/status.h"
#include "worker/sim/sim.h"

/* GRN input / output slots. */
enum { DEV_IN_BIAS = 0, DEV_IN_TIME, DEV_IN_X, DEV_IN_Y, DEV_IN_MORPH1, DEV_IN_MORPH2, DEV_N_INPUTS };
enum {
    DEV_OUT_MORPH1 = 0,
    DEV_OUT_MORPH2,
    DEV_OUT_INHIBIT,
    DEV_OUT_ANGLE,
    DEV_OUT_APOPTOSIS,
    DEV_OUT_PERIOD,
    DEV_OUT_PHASE,
    DEV_N_OUTPUTS
};

#define DEV_MAX_CELLS_HARD 4096 /* bound on the max_cells key */

/* The [dev] section. */
typedef struct DevParams {
    int max_cells;             /* live-cell cap (paper: 256) */
    int max_cells_created;     /* created-cell threshold of the penalty (paper: 1024) */
    double cell_limit_penalty; /* fitness factor above it (paper: 0.1, "reducing by 90%") */
    int update_every;          /* steps between GRN updates (paper: 30) */
    int larva_steps;           /* development steps before stage 1 (paper: 600) */
    int adult_steps;           /* further steps before stage 2 (paper: 600) */
    double radius;             /* cell radius, L (0.5: sim's unit L is one diameter) */
    double link_factor;        /* neighbour links longer than this x diameter dropped (paper: 1.5) */
    double free_factor;        /* division spot occupied within this x diameter */
    double coord_scale;        /* x, y inputs = offset from the first cell / this, L */
    double sigmoid_slope;      /* GRN sigmoid slope */
    int lazy_triangulation;    /* 1: re-triangulate only when needed (same result) */
} DevParams;

extern const CfgKey dev_cfg_keys[];
extern const int dev_cfg_n_keys;

/* Fills p with the table's defaults. Cannot fail. */
void dev_params_default(DevParams *p);

typedef struct DevEmbryo DevEmbryo;

/* Per-update observer for the renderer: called after every GRN update
 * (births and deaths applied), with the step it happened at. */
typedef void (*DevUpdateFn)(const DevEmbryo *e, int step, void *user);

/* One live cell, as read out by dev_cells. */
typedef struct DevCell {
    double x, y;       /* centre, length units */
    int32_t id;        /* creation ordinal: 0 = the first cell */
    int32_t birth;     /* step it was created at (0 for the first cell) */
    double period;     /* raw GRN output DEV_OUT_PERIOD at the current time, (-1, 1) */
    double phase;      /* raw GRN output DEV_OUT_PHASE at the current time, (-1, 1) */
} DevCell;

/* Creates an embryo of capacity p->max_cells (allocated once) holding one
 * cell at the origin with orientation 0 (+x). p and sp are copied. NULL on
 * failure (st set). */
DevEmbryo *dev_create(const DevParams *p, const SimParams *sp, Status *st);
/* Releases e. Accepts NULL. */
void dev_destroy(DevEmbryo *e);
/* Back to one cell at the origin, step 0, counters 0 (created = 1). */
void dev_reset(DevEmbryo *e);
/* Runs n_steps steps with net (built with DEV_N_INPUTS inputs and
 * DEV_N_OUTPUTS outputs, batch capacity >= max_cells). A GRN update
 * happens before the physics of every step s with s % update_every == 0.
 * Returns 0, or -1 with st set (ST_INVALID) when net has other input or
 * output counts or a smaller batch capacity, or when the triangulation
 * fails. */
int dev_run(DevEmbryo *e, Net *net, int n_steps, Status *st);
/* The span of the GRN's time input: it runs 0 -> 1 over n_steps steps of
 * development (a life of several stages: their total); n_steps <= 0
 * restores the default, larva_steps + adult_steps. Kept by dev_reset,
 * dev_save / dev_restore. Cannot fail. */
void dev_set_life_steps(DevEmbryo *e, int n_steps);
/* Observer called after every update (NULL: none). */
void dev_set_observer(DevEmbryo *e, DevUpdateFn fn, void *user);

/* Saved state: a flat copy of everything dev_run reads; restoring it and
 * running gives the same bits as never having stopped. */
typedef struct DevState DevState;
DevState *dev_state_create(const DevEmbryo *e); /* NULL on allocation failure */
void dev_state_destroy(DevState *s);            /* accepts NULL */
void dev_save(const DevEmbryo *e, DevState *s); /* cannot fail */
void dev_restore(DevEmbryo *e, const DevState *s); /* cannot fail (same capacity) */

/* Read-out. */
int dev_n_cells(const DevEmbryo *e);    /* live cells */
int dev_step(const DevEmbryo *e);       /* steps run since reset */
int dev_cells_created(const DevEmbryo *e); /* ever created, the first cell included */
int dev_cells_died(const DevEmbryo *e);    /* removed by apoptosis so far */
int dev_cells_detached(const DevEmbryo *e); /* removed by the one-piece rule so far */
int dev_divisions_tried(const DevEmbryo *e);   /* divisions wanted: alive, not inhibited, room in max_cells */
int dev_divisions_refused(const DevEmbryo *e); /* of those, refused: the spot was occupied */
int dev_nonfinite(const DevEmbryo *e);     /* 1 once a position went non-finite */
/* Writes the live cells (up to cap) into out, evaluating net once on the
 * current state for period/phase (the state is not changed). Returns the
 * number written (0 for a net of the wrong shape, as dev_run refuses).
 * period/phase are in (-1, 1) for sigmoid outputs, unbounded if a genome
 * made an output linear: clamp them. */
int dev_cells(DevEmbryo *e, Net *net, DevCell *out, int cap);
/* Positions of live cells (arrays of dev_n_cells entries; valid until the
 * next dev_run / dev_restore). */
const double *dev_x(const DevEmbryo *e);
const double *dev_y(const DevEmbryo *e);
const int32_t *dev_birth(const DevEmbryo *e);
/* Current neighbour links (a[i] < b[i] cell slots, sorted by (a, b)),
 * count returned. Cell slots are in creation order (0 = oldest live). */
int dev_links(const DevEmbryo *e, const int32_t **a, const int32_t **b);
/* CGAL triangulations done since reset (the start, a resume, and the
 * fallbacks when the kept mesh could not be certified), steps where some
 * centre left its budget and the certificate was evaluated again, and of
 * those the ones mended by flips or hull ears; and (when timing is on,
 * off by default: it costs clock reads) the time split in seconds since
 * reset. */
typedef struct DevTimes {
    double triangulate, physics, network, other;
    int64_t n_triangulations;
    int64_t n_certificate_failures; /* steps whose certificate was evaluated again */
    int64_t n_flip_repairs;         /* of those, mended by edge flips or ears (no CGAL) */
} DevTimes;
DevTimes dev_times(const DevEmbryo *e);
void dev_set_timing(DevEmbryo *e, int on);

#endif
