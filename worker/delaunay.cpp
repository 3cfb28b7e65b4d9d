// SPDX-License-Identifier: GPL-3.0-or-later
// delaunay.cpp - the project's only C++ file: CGAL's Delaunay_triangulation_2
// behind the extern "C" API of worker/delaunay.h.
//
// Why each step:
// - Exact_predicates_inexact_constructions_kernel: orientation and in-circle
//   tests are exact (filtered), so co-circular and collinear inputs never
//   make CGAL loop or throw on a bad predicate; we construct no new points.
// - Triangulation_vertex_base_with_info_2<int>: each vertex keeps the index
//   of its input point, so the output speaks the caller's indices.
// - Duplicates: CGAL merges them, keeping an unspecified one. When the
//   vertex count shows it did, we redo the triangulation after our own
//   lexicographic sort of (x, y, index), so the first index of a repeated
//   position is kept and every later one dropped, whatever CGAL's order.
// - Collinear inputs (dimension < 2) are answered by sorting the kept points
//   along the line (lexicographic order is monotone along any line) and
//   linking neighbours in that order: the n-1 chain edges.
// - Every C++ exception (CGAL precondition, std::bad_alloc) is caught here
//   and turned into -1 and one status line; none crosses into C.
extern "C" {
#include "common/status.h"
}
#include "worker/delaunay.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <utility>
#include <vector>

namespace {

typedef CGAL::Exact_predicates_inexact_constructions_kernel K;
typedef CGAL::Triangulation_vertex_base_with_info_2<int, K> Vb;
typedef CGAL::Triangulation_data_structure_2<Vb> Tds;
typedef CGAL::Delaunay_triangulation_2<K, Tds> Dt;
typedef K::Point_2 Point;

// Scratch reused between calls (one per thread) so that a triangulation of
// the same size allocates nothing in the vectors after the first call.
struct Scratch {
    std::vector<int> order;
    std::vector<std::pair<Point, int>> pts;
    std::vector<std::pair<int32_t, int32_t>> edges, sorted;
    std::vector<int> count, fill;
    Dt dt;
};

thread_local Scratch scratch;

int fail(Status *st, int code, const char *msg)
{
    return st_fail(st, code, "delaunay: %s", msg);
}

bool lex_less(const double *x, const double *y, int a, int b)
{
    if (x[a] != x[b])
        return x[a] < x[b];
    if (y[a] != y[b])
        return y[a] < y[b];
    return a < b;
}

// Sorts edges by (a, b) in O(E): a counting sort on a (the smaller
// index), then an insertion sort of each run on b (a run holds the few
// neighbours of one vertex with larger index).
void sort_edges(Scratch &s, int n)
{
    std::vector<std::pair<int32_t, int32_t>> &e = s.edges;
    s.count.assign((size_t)n + 1, 0);
    for (const auto &p : e)
        s.count[(size_t)p.first + 1]++;
    for (int i = 0; i < n; i++)
        s.count[(size_t)i + 1] += s.count[(size_t)i];
    s.sorted.resize(e.size());
    s.fill = s.count;
    for (const auto &p : e)
        s.sorted[(size_t)s.fill[(size_t)p.first]++] = p;
    for (int i = 0; i < n; i++) {
        int lo = s.count[(size_t)i], hi = s.count[(size_t)i + 1];
        for (int k = lo + 1; k < hi; k++) {
            std::pair<int32_t, int32_t> v = s.sorted[(size_t)k];
            int j = k - 1;
            while (j >= lo && s.sorted[(size_t)j].second > v.second) {
                s.sorted[(size_t)j + 1] = s.sorted[(size_t)j];
                j--;
            }
            s.sorted[(size_t)j + 1] = v;
        }
    }
}

int write_edges(Scratch &s, int n, int32_t *ea, int32_t *eb, int edge_cap, DtResult *out,
                Status *st)
{
    sort_edges(s, n);
    out->n_edges = (int)s.sorted.size();
    if (!ea || !eb)
        return 0; // edges not wanted (their count is still reported)
    if (out->n_edges > edge_cap) {
        st_fail(st, ST_INVALID, "delaunay: %d edges do not fit edge_cap %d", out->n_edges,
                edge_cap);
        return -1;
    }
    for (size_t i = 0; i < s.sorted.size(); i++) {
        ea[i] = s.sorted[i].first;
        eb[i] = s.sorted[i].second;
    }
    return 0;
}

// Fills s.pts with the points to triangulate, in lexicographic order, the
// first index of each repeated position kept and later ones counted as
// dropped.
void dedup_sorted(const double *x, const double *y, int n, Scratch &s, DtResult *out)
{
    s.order.resize((size_t)n);
    for (int i = 0; i < n; i++)
        s.order[(size_t)i] = i;
    std::sort(s.order.begin(), s.order.end(),
              [x, y](int a, int b) { return lex_less(x, y, a, b); });
    s.pts.clear();
    out->n_dropped = 0;
    int kept = -1;
    for (int k = 0; k < n; k++) {
        int i = s.order[(size_t)k];
        if (kept >= 0 && x[kept] == x[i] && y[kept] == y[i]) {
            out->n_dropped++;
            continue;
        }
        kept = i;
        s.pts.emplace_back(Point(x[i], y[i]), i);
    }
}

int triangulate(const double *x, const double *y, int n, int32_t *tri, int tri_cap, int32_t *ea,
                int32_t *eb, int edge_cap, DtResult *out, Status *st)
{
    Scratch &s = scratch;
    s.edges.clear();
    // Fast path: all n points straight into CGAL (its own spatial sort).
    // If CGAL merged duplicates (fewer vertices than points), which index
    // it kept is unspecified, so redo it with our deterministic rule.
    s.pts.clear();
    for (int i = 0; i < n; i++)
        s.pts.emplace_back(Point(x[i], y[i]), i);
    s.dt.clear();
    if (n >= 2)
        s.dt.insert(s.pts.begin(), s.pts.end());
    bool sorted = false;
    if (n >= 2 && (int)s.dt.number_of_vertices() < n) {
        dedup_sorted(x, y, n, s, out);
        sorted = true;
        s.dt.clear();
        if (s.pts.size() >= 2)
            s.dt.insert(s.pts.begin(), s.pts.end());
    }
    int m = n - out->n_dropped;
    if (m < 2)
        return write_edges(s, n, ea, eb, edge_cap, out, st);

    if (s.dt.dimension() < 2) {
        // Collinear: lexicographic order is the order along the line.
        if (!sorted)
            dedup_sorted(x, y, n, s, out);
        for (int k = 0; k + 1 < m; k++) {
            int a = s.pts[(size_t)k].second, b = s.pts[(size_t)k + 1].second;
            s.edges.emplace_back(std::min(a, b), std::max(a, b));
        }
        return write_edges(s, n, ea, eb, edge_cap, out, st);
    }

    int nt = (int)s.dt.number_of_faces();
    if (tri) {
        if (nt > tri_cap) {
            st_fail(st, ST_INVALID, "delaunay: %d triangles do not fit tri_cap %d", nt, tri_cap);
            return -1;
        }
        int t = 0;
        for (Dt::Finite_faces_iterator f = s.dt.finite_faces_begin(); f != s.dt.finite_faces_end();
             ++f, ++t) {
            // CGAL faces are counter-clockwise (vertex 0, 1, 2).
            tri[3 * t + 0] = f->vertex(0)->info();
            tri[3 * t + 1] = f->vertex(1)->info();
            tri[3 * t + 2] = f->vertex(2)->info();
        }
    }
    out->n_tri = nt;

    for (Dt::Finite_edges_iterator e = s.dt.finite_edges_begin(); e != s.dt.finite_edges_end();
         ++e) {
        Dt::Face_handle f = e->first;
        int i = e->second;
        int a = f->vertex(f->cw(i))->info();
        int b = f->vertex(f->ccw(i))->info();
        s.edges.emplace_back(std::min(a, b), std::max(a, b));
    }
    return write_edges(s, n, ea, eb, edge_cap, out, st);
}

} // namespace

extern "C" int dt_triangulate(const double *x, const double *y, int n, int32_t *tri, int tri_cap,
                              int32_t *ea, int32_t *eb, int edge_cap, DtResult *out, Status *st)
{
    DtResult local;
    if (!out)
        out = &local;
    out->n_tri = 0;
    out->n_edges = 0;
    out->n_dropped = 0;
    if (n < 0)
        return st_fail(st, ST_INVALID, "delaunay: n = %d points, expected n >= 0", n), -1;
    if (n > 0 && (!x || !y))
        return fail(st, ST_INVALID, "x or y is NULL"), -1;
    if (tri_cap < 0 || edge_cap < 0)
        return fail(st, ST_INVALID, "negative capacity"), -1;
    for (int i = 0; i < n; i++)
        if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
            return st_fail(st, ST_INVALID,
                           "delaunay: point %d is not finite (%g, %g)", i, x[i], y[i]),
                   -1;
    try {
        return triangulate(x, y, n, tri, tri_cap, ea, eb, edge_cap, out, st);
    } catch (const std::exception &e) {
        out->n_tri = out->n_edges = 0;
        st_fail(st, ST_INVALID, "delaunay: CGAL failed: %s", e.what());
        return -1;
    } catch (...) {
        out->n_tri = out->n_edges = 0;
        fail(st, ST_INVALID, "CGAL failed with an unknown exception");
        return -1;
    }
}
