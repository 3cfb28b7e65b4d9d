/* SPDX-License-Identifier: GPL-3.0-or-later */
/* dev_mesh.h - mesh upkeep: one Delaunay triangulation of the cell
 * centres kept for the whole development, equal at every step to the one
 * CGAL would return for the current centres, without calling CGAL.
 *
 * Why it is CGAL's: a triangulation whose triangles are all positively
 * oriented, whose boundary is a strictly convex CCW polygon and whose
 * interior edges are all strictly locally Delaunay is the unique Delaunay
 * triangulation of its vertices (Delaunay's lemma), so its edges are the
 * ones CGAL returns whatever the insertion order. Every test must clear a
 * margin of 1e-10 of its permanent, far above the rounding of its double
 * evaluation, so a passing test has the exact sign; a doubtful one (near
 * co-circular or collinear centres) gives up and the caller triangulates
 * with CGAL: the fallback, counted by the caller.
 *
 * The life of the mesh:
 * - dev_mesh_triangulate: CGAL, then the triangle adjacency and the
 *   certificate (the start of a development, a resume, the fallback);
 * - dev_mesh_follow, after each physics step: each centre has a
 *   reference (where it was when its tests were last budgeted) and a
 *   budget, a distance it may move from there; every test that is not
 *   watched keeps its sign and every side its answer to "shorter than the
 *   link length?" while each of its centres stays within its budget,
 *   wherever the others are within theirs (the bound is derived in
 *   dev_mesh.c at "budgets": a test's slack is taken at its centres'
 *   references). A step costs one pass over the centres; a centre that
 *   left its budget is budgeted again: its reference moves (to 0.3 of
 *   its last net move ahead of it, or to where it is) and its tests (the
 *   triangles around it and their sides) get their slacks at the new
 *   references, which may shrink its neighbours' budgets (a neighbour
 *   pushed out of its own is budgeted again in the same step). Tests with
 *   little slack are watched: evaluated at every step, until a new budget
 *   finds them slack enough. A watched test that fails is mended where it
 *   is: Lawson's flips, hull ears (a boundary centre moved inward), or a
 *   centre that folded the mesh taken out at its last position and put in
 *   at its new one; the tests of every triangle a mend changed are
 *   watched from then on. When more than about four fifths of the tests
 *   are watched, everything is evaluated again and every centre gets a
 *   new reference;
 * - dev_mesh_remove, dev_mesh_insert (deaths and births, at the GRN
 *   updates): the vertex's star is emptied by flips and the hole closed,
 *   or the new centre splits the triangle it falls in (or is joined to the
 *   hull edges it sees), then Lawson's flips; dev_mesh_certify then proves
 *   the result as above.
 * tests/test_dev_mesh.c checks every path against CGAL.
 *
 * The embryo owns one DevMesh by value (worker/develop/dev.c); the arrays
 * are allocated once for cap centres. Centres are passed in on each call
 * (x[i], y[i], i < n <= cap). */
#ifndef MM_DEV_MESH_H
#define MM_DEV_MESH_H

#include <stdint.h>

#include "common/status.h"

/* How the slacks of many tests are taken: four at a time (AVX2, where
 * the CPU has it) and two at a time (SSE2), the default; one at a time;
 * two at a time only. The same bits every way. */
enum { DEV_SLACKS_BEST = 0, DEV_SLACKS_SCALAR = 1, DEV_SLACKS_SSE2 = 2 };

typedef struct DevMesh {
    int cap;                      /* centres at most */
    int tri_cap, edge_cap;        /* 2 cap + 1 triangles, 3 cap + 3 edges */
    int n_vert;                   /* centres in the mesh */
    int n_tri, n_edges;           /* the current mesh */
    int32_t *tri;                 /* CCW triangles, 3 per slot t < n_tri (tri[3t] < 0: free) */
    int32_t *nb;                  /* nb[3t+k]: the triangle across the side opposite
                                   * tri[3t+k], -1 on the hull */
    int32_t *ea, *eb;             /* sorted unique edges, ea[i] < eb[i] */
    int tracked;                  /* 1: the mesh is certified (the budgets below hold) */
    int edges_stale;              /* the triangles changed since ea/eb were listed */
    double link_len;              /* edges crossing this length spend budgets too (0: none) */
    double *x0, *y0;              /* each centre's reference: where its budget was set */
    double *budget2;              /* squared distance each centre may move from (x0, y0) */
    double *xp, *yp;              /* the centres where the mesh was last certified */
    int budgets_valid;            /* 0: no budgets (the next follow sets them) */
    double watch_slack;           /* tests with less slack are watched, not budgeted */
    int n_watch;                  /* tests evaluated at every step: */
    int32_t *watch;               /* their ids (t: triangle t; tri_cap + 3t + k: its side k) */
    uint8_t *watched;             /* per test id */
    int32_t *wslot;               /* per watched test id, its slot in watch */
    int32_t *wv;                  /* per slot, the test's centres (4) */
    uint8_t *wkind;               /* per slot: none, triangle, quad, hull corner, broken */
    uint32_t *stamp, epoch;       /* per test id: the budgeting that last saw it */
    int32_t *queue;               /* centres to budget again (this step), circular: */
    int qhead, qlen;
    uint8_t *inq;                 /* per centre: in queue */
    int32_t *outl;                /* the centres a step found out of their budget */
    int32_t *sq;                  /* budgeting a star again: its tests' centres and ids */
    double *sv;                   /* and their slacks */
    int32_t *rq;                  /* budgeting everything: the tests' centres */
    double *rv;                   /* and their slacks */
    int slack_path;               /* DEV_SLACKS_*: how slacks are taken (tests compare the paths) */
    int has_avx2;                 /* the CPU runs AVX2 (set by dev_mesh_init) */
    uint8_t *lstat;               /* per side 3t + k, shorter than link_len when last seen */
    double *tslack;               /* scratch (unfold's positions) */
    int n_live, n_free;           /* live triangles; free slots (tri[3t] < 0) below n_tri */
    int32_t *freet;               /* the free slots */
    int n_dirty;                  /* triangles a mend changed (their tests get watched) */
    int32_t *dirty;
    uint8_t *isdirty;
    int32_t *stack;               /* Lawson's flips: triangle sides still to test */
    int32_t *vtri;                /* a triangle of each vertex (kept by set_tri) */
    int vtri_ok;                  /* 0: a triangle died since vtri was rebuilt */
    int32_t *star, *star_t;       /* vertex removal: the link and its triangles;
                                   * budgeting again: the star's triangles */
    int32_t *remap;               /* vertex removal: old index -> new (-1 removed) */
    int32_t *estart, *pairs, *rowb, *cur; /* edge listing scratch */
    int64_t n_follow_checks;      /* steps where everything was evaluated again */
    int64_t n_rebudgets;          /* centres budgeted again after leaving their budget */
    int64_t n_flips;              /* Lawson flips done, all paths */
    int64_t n_unfolds;            /* folded meshes mended by taking a centre out and in */
    int64_t n_ears;               /* hull ears glued */
    int inverted;                 /* check(): the triangle found not positive, or -1 */
} DevMesh;

/* Allocates m for cap centres, empty and untracked. Returns 0, or -1 on
 * allocation failure (st set, ST_NOMEM) with m released. */
int dev_mesh_init(DevMesh *m, int cap, Status *st);
/* Releases the arrays; accepts a zeroed or released mesh. */
void dev_mesh_free(DevMesh *m);
/* Forgets the mesh: no triangles, no edges, untracked. Cannot fail. */
void dev_mesh_clear(DevMesh *m);

/* Triangulates the n centres (CGAL) and certifies the result (left
 * untracked when it cannot: collinear centres, duplicates, a doubtful
 * test; the caller then triangulates every step). Returns 0, or -1 with
 * st set when CGAL fails. */
int dev_mesh_triangulate(DevMesh *m, const double *x, const double *y, int n, Status *st);
/* After the tracked mesh's n centres moved. 0: no centre left its budget,
 * the edges and which of them are shorter than link_len are as before;
 * 1: the certificate was evaluated again (and mended), the edges are the
 * Delaunay triangulation's (maybe changed); -1: it could not be certified,
 * the mesh is untracked and the caller triangulates. Cannot fail
 * otherwise. */
int dev_mesh_follow(DevMesh *m, const double *x, const double *y, int n);
/* Removes the centres with drop[i] != 0 (i < n, indexed before the
 * removal) from the tracked mesh and renumbers the others as a compaction
 * that keeps their order does. The mesh is left untracked when that
 * cannot be done locally; after it the caller calls dev_mesh_certify.
 * Cannot fail. */
void dev_mesh_remove(DevMesh *m, const double *x, const double *y, int n, const uint8_t *drop);
/* Inserts centre k == m->n_vert (k < cap) into the tracked mesh; left
 * untracked when it cannot be done locally (a doubtful test). Call
 * dev_mesh_certify after the last one. Cannot fail. */
void dev_mesh_insert(DevMesh *m, const double *x, const double *y, int k);
/* Evaluates the certificate of a tracked mesh of n centres at their
 * positions, mends it (hull ears, flips), sets every budget and lists the
 * edges. 1: the mesh is the Delaunay triangulation; 0: it is untracked and
 * the caller triangulates. Cannot fail otherwise. */
int dev_mesh_certify(DevMesh *m, const double *x, const double *y, int n);
/* The centres joined by an edge of the tracked mesh to both u and v, into
 * out (at most max); their count, or -1 when the mesh is not tracked or
 * cannot be walked around them. Cannot fail otherwise. */
int dev_mesh_common(DevMesh *m, int u, int v, int32_t *out, int max);
/* 1 when the tracked mesh is, as it stands, the Delaunay triangulation of
 * the n centres (every test of the certificate passes; nothing changed).
 * For tests. Cannot fail. */
int dev_mesh_holds(const DevMesh *m, const double *x, const double *y, int n);

#endif
