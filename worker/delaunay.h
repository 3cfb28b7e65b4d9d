/* SPDX-License-Identifier: GPL-3.0-or-later */
/* delaunay.h - Delaunay triangulation of cell centres (CGAL behind an
 * extern "C" API; worker/delaunay.cpp is the project's only C++ file).
 *
 * Kernel: Exact_predicates_inexact_constructions_kernel; every input
 * point keeps its index. No exception ever reaches C: any CGAL failure
 * returns -1 (and a status message). Degenerate inputs are defined:
 *   n = 0 or 1: 0 triangles, 0 edges;
 *   n = 2: 0 triangles, 1 edge (if the points differ);
 *   collinear points: 0 triangles, the n-1 edges of the chain (sorted);
 *   duplicate positions: the later duplicate is left out of the
 *     triangulation (it gets no edges); dt_* report how many were left out.
 * Planar bounds: at most 3n-6 edges and 2n-5 triangles for n >= 3. */
#ifndef MM_DELAUNAY_H
#define MM_DELAUNAY_H

#include <stdint.h>

#include "common/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct DtResult {
    int n_tri;      /* triangles written to tri[3*i .. 3*i+2], counter-clockwise */
    int n_edges;    /* unique edges written to ea[i] < eb[i], sorted by (ea, eb) */
    int n_dropped;  /* duplicate points left out */
} DtResult;

/* Triangulates points (x[i], y[i]), i < n. tri has room for tri_cap
 * triangles (3 ints each), ea/eb for edge_cap edges; any of tri, ea/eb may
 * be NULL with cap 0 when not wanted. Returns 0, or -1 with st set when a
 * capacity is too small, n < 0, a coordinate is not finite, or CGAL
 * fails. Cost: ~55 us for 256 points here. */
int dt_triangulate(const double *x, const double *y, int n, int32_t *tri, int tri_cap,
                   int32_t *ea, int32_t *eb, int edge_cap, DtResult *out, Status *st);

#ifdef __cplusplus
}
#endif

#endif
