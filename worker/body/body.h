/* SPDX-License-Identifier: GPL-3.0-or-later */
/* body.h - embryo -> soft body (docs/development.md, "Soft body and whole-life
 * evaluation").
 *
 * Input: the live cells of an embryo at the end of a developmental stage
 * (centres, and each cell's period and phase outputs). Output: a BodyMesh,
 * structure-of-arrays, ready to be copied into a SimWorld:
 *   - a point mass (node) at each kept cell centre;
 *   - the Delaunay triangles of the centres whose three edges are all no
 *     longer than max_link (the development's 1.5-diameter rule);
 *   - springs = the edges of the kept triangles, rest length = the final
 *     centre distance; each triangle keeps S0 = its final (signed, > 0)
 *     area;
 *   - the outline = edges of exactly one kept triangle, oriented as in that
 *     triangle (counter-clockwise), so the body lies to the left of a -> b
 *     and the outward normal is (dy, -dx) / length;
 *   - pruning: triangles are grouped into pieces that share EDGES. A
 *     protrusion one cell thick has no triangle (all of its cells are lost
 *     with it) and a piece that hangs from the rest by a single cell or a
 *     single spring shares no edge with it: both end up as separate pieces,
 *     and only the largest piece (most triangles; ties: the piece of the
 *     lowest-numbered triangle, i.e. deterministic) is kept;
 *   - each node's period T and phase phi come from its cell's outputs
 *     mapped to [0, 1] (u_period, u_phase) by the simulator's one mapping
 *     (sim_period_from_output: [sim] period_min..period_max, linear;
 *     sim_phase_from_output: -pi..pi); outputs are untrusted: clamped,
 *     NaN -> 0.5.
 * Nodes are numbered in increasing order of their cell index.
 *
 * A body is INVALID (valid = 0, reason set) when fewer than 3 cells are
 * given, all cells are collinear or coincide, or no triangle survives the
 * length rule. That is a genome-driven outcome, not an error.
 *
 * Units: lengths as given (the development's length unit), periods in
 * seconds, phases in radians. No allocation: capacities are fixed by the
 * 256-cell limit. */
#ifndef MM_BODY_H
#define MM_BODY_H

#include <stddef.h>
#include <stdint.h>

#include "common/config.h"
#include "common/status.h"
#include "worker/sim/sim.h"

#define BODY_MAX_NODES 256
#define BODY_MAX_SPRINGS (3 * BODY_MAX_NODES - 6) /* planar bound 3n-6 */
#define BODY_MAX_TRIS (2 * BODY_MAX_NODES - 5)    /* planar bound 2n-5 */

/* The [body] section. The period range belongs to [sim] (period_min,
 * period_max), the link length to [dev] (link_factor). */
typedef struct BodyParams {
    int prune; /* 1: keep only the largest edge-connected piece */
} BodyParams;

extern const CfgKey body_cfg_keys[];
extern const int body_cfg_n_keys;

/* The table's defaults. Cannot fail. */
void body_params_default(BodyParams *p);

typedef enum BodyInvalid {
    BODY_OK = 0,
    BODY_TOO_FEW_CELLS = 1, /* fewer than 3 distinct cells */
    BODY_COLLINEAR = 2,     /* Delaunay gave no triangle */
    BODY_NO_TRIANGLE = 3    /* no triangle survived the length rule */
} BodyInvalid;

/* One embryo as plain arrays (cell i: centre (x[i], y[i]); u_period[i],
 * u_phase[i] = its period / phase outputs already mapped to [0, 1]). The
 * arrays are borrowed for the call. */
typedef struct BodyEmbryo {
    int n;
    const double *x, *y;
    const double *u_period, *u_phase;
} BodyEmbryo;

typedef struct BodyMesh {
    int valid;  /* 1 when a body was built */
    int reason; /* BodyInvalid */
    int n_nodes, n_springs, n_tris, n_outline;
    int n_cut;  /* cells of the embryo left out (protrusions, smaller pieces) */
    /* nodes */
    double px[BODY_MAX_NODES], py[BODY_MAX_NODES];
    double period[BODY_MAX_NODES]; /* s */
    double phase[BODY_MAX_NODES];  /* rad, [-pi, pi] */
    int32_t cell[BODY_MAX_NODES];  /* the embryo cell of each node */
    /* springs, sorted by (sa, sb), sa < sb */
    int32_t sa[BODY_MAX_SPRINGS], sb[BODY_MAX_SPRINGS];
    double rest[BODY_MAX_SPRINGS];
    /* triangles, counter-clockwise, with their equilibrium areas */
    int32_t ta[BODY_MAX_TRIS], tb[BODY_MAX_TRIS], tc[BODY_MAX_TRIS];
    double s0[BODY_MAX_TRIS];
    /* outline edges, body on the left of oa -> ob */
    int32_t oa[BODY_MAX_SPRINGS], ob[BODY_MAX_SPRINGS];
} BodyMesh;

/* Scratch space for body_build (Delaunay output, piece labels). */
typedef struct BodyWork BodyWork;

/* Returns a work space, or NULL when allocation fails. */
BodyWork *body_work_create(void);
/* Releases it. Accepts NULL. */
void body_work_destroy(BodyWork *w);

/* Builds the soft body of embryo e into out. max_link: the longest link
 * kept (length units; > 0). Returns 0 (out->valid says whether a body
 * exists), or -1 with st set for a programming error: e->n outside
 * 0..BODY_MAX_NODES, NULL arrays, max_link not positive and finite, a
 * non-finite position, or a Delaunay failure. */
int body_build(const BodyParams *p, const SimParams *sp, const BodyEmbryo *e, double max_link,
               BodyWork *w, BodyMesh *out, Status *st);

/* Copies a valid mesh into w (nodes of mass sp->node_mass, springs,
 * triangles, outline edges, oscillators). Returns 0, or the setter's
 * StatusCode (capacity too small, non-finite value) with st set. An
 * invalid mesh empties w and returns 0. */
int body_fill_world(const BodyMesh *m, const SimParams *sp, SimWorld *w, Status *st);

/* Maps a raw output o in [lo, hi] to [0, 1], clamped; NaN -> 0.5 (the
 * simulator's convention), +-inf clamp. Cannot fail. */
double body_unit(double o, double lo, double hi);

/* Name of a BodyInvalid reason ("ok", "too few cells", ...). */
const char *body_reason_name(int reason);

#endif
