/* dev.c - development (see dev.h for the rules). One step:
 *   1. every update_every steps: GRN update (one batch), deaths, births;
 *      then a full triangulation and the one-piece rule;
 *   2. disc physics (sim_disc_step) with springs on the current links;
 *   3. neighbours for the new positions: the last triangulation is kept
 *      while it is provably still the Delaunay triangulation (below),
 *      otherwise the centres are triangulated again; links over
 *      link_factor diameters dropped; the one-piece rule.
 * So at the start of every step the links are those of a fresh
 * triangulation of the current centres and the embryo is one piece. */
#include "dev.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "worker/delaunay.h"

#define DEV_PI 3.14159265358979323846

struct DevEmbryo {
    DevParams p;
    SimParams sp;
    int cap;
    SimWorld *w; /* px, py, vx, vy, n_nodes: the cells */
    double *theta;     /* orientation (division direction), rad */
    int32_t *id, *birth;
    double *m1, *m2;   /* morphogen outputs of the last update */
    int step, next_id, n_died, n_detached, nonfinite;
    int first_alive;
    double ax, ay;     /* the first cell's position (frozen when it is gone) */

    /* current links (the cut applied), and the spare buffer */
    int n_links;
    int32_t *la, *lb, *la2, *lb2;
    double *rest;
    int springs_dirty, topo_dirty;
    int links_changed; /* since the last one-piece check */

    /* last triangulation and what proves it still Delaunay */
    int n_tri, n_edges, edge_cap, tri_cap;
    int32_t *tri, *ea, *eb;
    int32_t *estart; /* row starts of the sorted edges by first vertex */
    int tracked;
    int32_t *side_tri, *side_apex; /* 2 per edge */
    int n_quads;
    int32_t *qa, *qb, *qc, *qd;   /* CCW triangle (a, b, c) and the apex d across an edge */
    int32_t *qe;                  /* that edge's index */
    int n_hull;
    int32_t *hull, *hnext;
    int32_t *pairs;     /* flip repair: 2 per triangle side */
    uint8_t *touched;   /* flip repair: triangle changed this round */
    int32_t *rowb;      /* flip repair: 3 per triangle */
    uint8_t *vmark;     /* hull repair: vertex used by an ear this round */

    /* scratch */
    double *in, *out;
    int32_t *adj_start, *adj, *comp, *queue;
    uint8_t *dying;
    double *new_theta;
    double *dx, *dy, *dvx, *dvy, *dth, *dm1, *dm2;
    int32_t *did;

    int timing;
    DevTimes times;
    DevUpdateFn obs;
    void *obs_user;
};

struct DevState {
    int cap, n, step, next_id, n_died, n_detached, nonfinite, first_alive;
    double ax, ay, t;
    double *px, *py, *vx, *vy, *theta, *m1, *m2;
    int32_t *id, *birth;
};

/* ---- small helpers ------------------------------------------------------ */

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#define TIMED(e, field, stmt)                                                                       \
    do {                                                                                            \
        double t0_ = (e)->timing ? now_s() : 0.0;                                                   \
        stmt;                                                                                       \
        if ((e)->timing)                                                                            \
            (e)->times.field += now_s() - t0_;                                                      \
    } while (0)

static void *xcalloc(size_t n, size_t size, int *fail)
{
    void *p = calloc(n ? n : 1, size);
    if (!p)
        *fail = 1;
    return p;
}

/* ---- the Delaunay certificate -------------------------------------------
 * A triangulation whose triangles are all positively oriented, whose
 * boundary is a strictly convex CCW polygon and whose interior edges are
 * all strictly locally Delaunay is the (unique) Delaunay triangulation of
 * its vertices (Delaunay's lemma). Each test must clear a margin of 1e-10
 * of its permanent (the sum of absolute terms), far above the ~1e-15
 * rounding bound of the double evaluation (Shewchuk's errboundA), so a
 * passing test has the sign CGAL's exact predicate gives; near-degenerate
 * configurations fail the margin and are triangulated again. */
#define CERT_MARGIN 1e-10

static int orient_ok(const double *x, const double *y, int a, int b, int c)
{
    double l = (x[b] - x[a]) * (y[c] - y[a]), r = (y[b] - y[a]) * (x[c] - x[a]);
    return l - r > CERT_MARGIN * (fabs(l) + fabs(r));
}

/* d strictly outside the circumcircle of CCW (a, b, c). */
static int outside_ok(const double *x, const double *y, int a, int b, int c, int d)
{
    double adx = x[a] - x[d], ady = y[a] - y[d];
    double bdx = x[b] - x[d], bdy = y[b] - y[d];
    double cdx = x[c] - x[d], cdy = y[c] - y[d];
    double al = adx * adx + ady * ady, bl = bdx * bdx + bdy * bdy, cl = cdx * cdx + cdy * cdy;
    double t1 = bdx * cdy, t2 = cdx * bdy, t3 = cdx * ady, t4 = adx * cdy, t5 = adx * bdy,
           t6 = bdx * ady;
    double det = al * (t1 - t2) + bl * (t3 - t4) + cl * (t5 - t6);
    double perm = al * (fabs(t1) + fabs(t2)) + bl * (fabs(t3) + fabs(t4)) + cl * (fabs(t5) + fabs(t6));
    return det < -CERT_MARGIN * perm;
}

/* Index of edge {u, v} in the sorted edge list, through the row starts
 * estart[] (edges of vertex a are estart[a] .. estart[a+1]-1, about 3). */
static int find_edge(const DevEmbryo *e, int u, int v)
{
    int a = u < v ? u : v, b = u < v ? v : u;
    for (int i = e->estart[a]; i < e->estart[a + 1]; i++)
        if (e->eb[i] == b)
            return i;
    return -1;
}

/* Builds the quads and the hull cycle of the last triangulation; leaves
 * tracked = 0 when the triangulation cannot be certified incrementally. */
static void build_certificate(DevEmbryo *e, int n, int n_dropped)
{
    e->tracked = 0;
    e->n_quads = 0;
    e->n_hull = 0;
    if (n_dropped > 0)
        return;
    if (n <= 2) {
        e->tracked = 1; /* 0 or 1 edge: stays so while two centres differ */
        return;
    }
    if (e->n_tri == 0)
        return; /* collinear: triangulated every step */
    for (int i = 0; i <= n; i++)
        e->estart[i] = 0;
    for (int i = 0; i < e->n_edges; i++)
        e->estart[e->ea[i] + 1]++;
    for (int i = 0; i < n; i++)
        e->estart[i + 1] += e->estart[i];
    for (int i = 0; i < 2 * e->n_edges; i++)
        e->side_tri[i] = e->side_apex[i] = -1;
    for (int t = 0; t < e->n_tri; t++)
        for (int k = 0; k < 3; k++) {
            int u = e->tri[3 * t + k], v = e->tri[3 * t + (k + 1) % 3], apex = e->tri[3 * t + (k + 2) % 3];
            int ei = find_edge(e, u, v);
            if (ei < 0)
                return;
            int s = e->side_tri[2 * ei] < 0 ? 0 : e->side_tri[2 * ei + 1] < 0 ? 1 : -1;
            if (s < 0)
                return;
            e->side_tri[2 * ei + s] = t;
            e->side_apex[2 * ei + s] = apex;
        }
    for (int i = 0; i < n; i++)
        e->hnext[i] = -1;
    for (int ei = 0; ei < e->n_edges; ei++) {
        int t0 = e->side_tri[2 * ei];
        if (t0 < 0)
            return; /* an edge of no triangle: not a triangulated disc */
        if (e->side_tri[2 * ei + 1] >= 0) {
            e->qa[e->n_quads] = e->tri[3 * t0];
            e->qb[e->n_quads] = e->tri[3 * t0 + 1];
            e->qc[e->n_quads] = e->tri[3 * t0 + 2];
            e->qd[e->n_quads] = e->side_apex[2 * ei + 1];
            e->qe[e->n_quads] = ei;
            e->n_quads++;
        } else {
            /* boundary edge: its direction in the CCW triangle is the
             * hull's direction */
            int apex = e->side_apex[2 * ei], u = -1, v = -1;
            for (int k = 0; k < 3; k++)
                if (e->tri[3 * t0 + (k + 2) % 3] == apex) {
                    u = e->tri[3 * t0 + k];
                    v = e->tri[3 * t0 + (k + 1) % 3];
                }
            if (u < 0 || e->hnext[u] >= 0)
                return; /* pinched boundary */
            e->hnext[u] = v;
            e->hull[e->n_hull++] = u;
        }
    }
    e->tracked = 1;
}

/* A hull corner may also be exactly straight: three centres on one
 * axis-parallel line (exact placements do that). A computed difference
 * is 0 only when the coordinates are equal (Sterbenz), so the test is
 * exact; such a corner keeps its hull edges in the unique triangulation. */
static int hull_corner_ok(const double *x, const double *y, int a, int b, int c)
{
    if (orient_ok(x, y, a, b, c))
        return 1;
    return (x[b] - x[a] == 0.0 || y[c] - y[a] == 0.0) && (y[b] - y[a] == 0.0 || x[c] - x[a] == 0.0) &&
           (x[b] != x[a] || y[b] != y[a]) && (x[c] - x[b]) * (x[b] - x[a]) + (y[c] - y[b]) * (y[b] - y[a]) > 0.0;
}

/* Triangles positive and the hull convex: the mesh is a triangulation of
 * the current centres (a positive mesh with a convex boundary is
 * embedded). */
static int mesh_valid(const DevEmbryo *e)
{
    const double *x = e->w->px, *y = e->w->py;
    if (e->w->n_nodes == 2 && x[0] == x[1] && y[0] == y[1])
        return 0; /* CGAL would drop the duplicate */
    for (int t = 0; t < e->n_tri; t++)
        if (!orient_ok(x, y, e->tri[3 * t], e->tri[3 * t + 1], e->tri[3 * t + 2]))
            return 0;
    for (int h = 0; h < e->n_hull; h++) {
        int u = e->hull[h], v = e->hnext[u], w = v >= 0 ? e->hnext[v] : -1;
        if (v < 0 || w < 0 || !hull_corner_ok(x, y, u, v, w))
            return 0;
    }
    return 1;
}

static int quads_delaunay(const DevEmbryo *e)
{
    const double *x = e->w->px, *y = e->w->py;
    for (int q = 0; q < e->n_quads; q++)
        if (!outside_ok(x, y, e->qa[q], e->qb[q], e->qc[q], e->qd[q]))
            return 0;
    return 1;
}

static int certificate_holds(const DevEmbryo *e) { return mesh_valid(e) && quads_delaunay(e); }

/* Sorted unique edges of the triangle list (a counting sort on the first
 * vertex, then insertion sort within its few entries). */
static void edges_from_triangles(DevEmbryo *e, int n)
{
    int m = 0;
    for (int i = 0; i <= n; i++)
        e->estart[i] = 0;
    for (int t = 0; t < e->n_tri; t++)
        for (int k = 0; k < 3; k++) {
            int u = e->tri[3 * t + k], v = e->tri[3 * t + (k + 1) % 3];
            int a = u < v ? u : v, b = u < v ? v : u;
            e->pairs[2 * m] = a;
            e->pairs[2 * m + 1] = b;
            e->estart[a + 1]++;
            m++;
        }
    for (int i = 0; i < n; i++)
        e->estart[i + 1] += e->estart[i];
    int32_t *cur = e->queue; /* n + 1 scratch */
    for (int i = 0; i < n; i++)
        cur[i] = e->estart[i];
    int32_t *row = e->rowb; /* 3 per triangle: every side, duplicates included */
    for (int p = 0; p < m; p++)
        row[cur[e->pairs[2 * p]]++] = e->pairs[2 * p + 1];
    int out = 0;
    for (int a = 0; a < n; a++) {
        int lo = e->estart[a], hi = e->estart[a + 1];
        for (int i = lo + 1; i < hi; i++) /* insertion sort of the row */
            for (int j = i; j > lo && row[j - 1] > row[j]; j--) {
                int32_t t = row[j];
                row[j] = row[j - 1];
                row[j - 1] = t;
            }
        for (int i = lo; i < hi; i++)
            if ((i == lo || row[i] != row[i - 1]) && out < e->edge_cap) {
                e->ea[out] = a;
                e->eb[out] = row[i];
                out++;
            }
    }
    e->n_edges = out;
}

/* A boundary centre that moved inside its neighbours' hull edge makes a
 * reflex hull corner u -> v -> w; the Delaunay triangulation then has the
 * triangle (u, w, v) (the hull goes straight from u to w). Adds such ears
 * (strictly positive, u-w not yet an edge, corners of one round sharing
 * no vertex) and rebuilds the certificate. Gluing a triangle along two
 * consecutive boundary edges keeps the mesh a disc, so the certificate
 * still decides. 1 if some ear was added and the mesh is tracked. */
static int add_hull_ears(DevEmbryo *e)
{
    const double *x = e->w->px, *y = e->w->py;
    int n = e->w->n_nodes, added = 0;
    if (n < 4 || e->n_hull <= 3)
        return 0;
    memset(e->vmark, 0, (size_t)n);
    int n_hull = e->n_hull;
    for (int h = 0; h < n_hull; h++) {
        int u = e->hull[h], v = e->hnext[u], w = v >= 0 ? e->hnext[v] : -1;
        if (v < 0 || w < 0)
            return 0;
        if (hull_corner_ok(x, y, u, v, w))
            continue;
        if (e->vmark[u] || e->vmark[v] || e->vmark[w])
            continue; /* next round */
        if (!orient_ok(x, y, u, w, v) || find_edge(e, u, w) >= 0 || e->n_tri >= e->tri_cap)
            return 0;
        e->vmark[u] = e->vmark[v] = e->vmark[w] = 1;
        int32_t *t = &e->tri[3 * e->n_tri++];
        t[0] = u;
        t[1] = w;
        t[2] = v;
        added++;
    }
    if (!added)
        return 0;
    edges_from_triangles(e, n);
    build_certificate(e, n, 0);
    return e->tracked;
}

/* Lawson's flips: while the mesh is a valid triangulation, an edge that
 * is not locally Delaunay is flipped (in rounds of flips on disjoint
 * triangle pairs, each new triangle strictly positive). It stops when the
 * full certificate holds again -- then the mesh is the unique Delaunay
 * triangulation, the one CGAL would return, and the sorted edge list is
 * the same -- or gives up (0) after a few rounds or on any doubtful test,
 * and the caller triangulates from scratch. */
static int repair_by_flips(DevEmbryo *e)
{
    const double *x = e->w->px, *y = e->w->py;
    int n = e->w->n_nodes;
    for (int k = 0; k < 3 && !mesh_valid(e); k++)
        if (!add_hull_ears(e))
            return 0;
    if (!mesh_valid(e))
        return 0;
    for (int round = 0; round < 6; round++) {
        memset(e->touched, 0, (size_t)e->n_tri);
        int flips = 0;
        for (int q = 0; q < e->n_quads; q++) {
            if (outside_ok(x, y, e->qa[q], e->qb[q], e->qc[q], e->qd[q]))
                continue;
            int ei = e->qe[q], t0 = e->side_tri[2 * ei], t1 = e->side_tri[2 * ei + 1];
            if (e->touched[t0] || e->touched[t1])
                continue;
            int u = e->ea[ei], v = e->eb[ei], c = e->side_apex[2 * ei], d = e->side_apex[2 * ei + 1];
            /* the new diagonal c-d: triangles (c, d, u) and (d, c, v), CCW */
            int32_t A[3] = {c, d, u}, B[3] = {d, c, v};
            if (!orient_ok(x, y, A[0], A[1], A[2])) {
                A[0] = d;
                A[1] = c;
            }
            if (!orient_ok(x, y, B[0], B[1], B[2])) {
                B[0] = c;
                B[1] = d;
            }
            if (!orient_ok(x, y, A[0], A[1], A[2]) || !orient_ok(x, y, B[0], B[1], B[2]))
                return 0; /* not a strictly convex quad: doubtful */
            memcpy(&e->tri[3 * t0], A, sizeof A);
            memcpy(&e->tri[3 * t1], B, sizeof B);
            e->touched[t0] = e->touched[t1] = 1;
            flips++;
        }
        if (flips == 0)
            return 0; /* a failing quad we could not flip */
        edges_from_triangles(e, n);
        build_certificate(e, n, 0);
        if (!e->tracked || !mesh_valid(e))
            return 0;
        if (quads_delaunay(e)) {
            e->times.n_flip_repairs++;
            return 1;
        }
    }
    return 0;
}

static int triangulate(DevEmbryo *e, Status *st)
{
    DtResult r;
    int n = e->w->n_nodes;
    if (dt_triangulate(e->w->px, e->w->py, n, e->tri, e->tri_cap, e->ea, e->eb, e->edge_cap, &r,
                       st) != 0)
        return -1;
    e->n_tri = r.n_tri;
    e->n_edges = r.n_edges;
    e->times.n_triangulations++;
    build_certificate(e, n, r.n_dropped);
    return 0;
}

/* Links = triangulation edges no longer than link_factor diameters (the
 * edge list is sorted, so the links are too). Marks the springs dirty when
 * the set changed. */
static void compute_links(DevEmbryo *e)
{
    const double *x = e->w->px, *y = e->w->py;
    const double lmax = e->p.link_factor * 2.0 * e->p.radius, lmax2 = lmax * lmax;
    int n = 0;
    for (int i = 0; i < e->n_edges; i++) {
        int a = e->ea[i], b = e->eb[i];
        double ddx = x[b] - x[a], ddy = y[b] - y[a];
        if (ddx * ddx + ddy * ddy <= lmax2) {
            e->la2[n] = a;
            e->lb2[n] = b;
            n++;
        }
    }
    if (n != e->n_links || memcmp(e->la, e->la2, (size_t)n * sizeof *e->la) != 0 ||
        memcmp(e->lb, e->lb2, (size_t)n * sizeof *e->lb) != 0) {
        int32_t *t = e->la;
        e->la = e->la2;
        e->la2 = t;
        t = e->lb;
        e->lb = e->lb2;
        e->lb2 = t;
        e->n_links = n;
        e->springs_dirty = 1;
        e->links_changed = 1;
    }
}

/* CSR adjacency of the links, for morphogens, orientations and pieces. */
static void build_adjacency(DevEmbryo *e)
{
    int n = e->w->n_nodes;
    memset(e->adj_start, 0, ((size_t)n + 1) * sizeof *e->adj_start);
    for (int l = 0; l < e->n_links; l++) {
        e->adj_start[e->la[l] + 1]++;
        e->adj_start[e->lb[l] + 1]++;
    }
    for (int i = 0; i < n; i++)
        e->adj_start[i + 1] += e->adj_start[i];
    int32_t *cur = e->queue;
    for (int i = 0; i < n; i++)
        cur[i] = e->adj_start[i];
    for (int l = 0; l < e->n_links; l++) {
        e->adj[cur[e->la[l]]++] = e->lb[l];
        e->adj[cur[e->lb[l]]++] = e->la[l];
    }
}

/* Number of cells with skip[i] == 0 reachable from the first such cell
 * over links avoiding skipped cells; comp[] gets 1 for reached cells. */
static int reach_count(DevEmbryo *e, const uint8_t *skip, int start)
{
    int n = e->w->n_nodes, head = 0, tail = 0;
    for (int i = 0; i < n; i++)
        e->comp[i] = 0;
    if (start < 0)
        return 0;
    e->comp[start] = 1;
    e->queue[tail++] = start;
    while (head < tail) {
        int v = e->queue[head++];
        for (int k = e->adj_start[v]; k < e->adj_start[v + 1]; k++) {
            int u = e->adj[k];
            if (!e->comp[u] && !(skip && skip[u])) {
                e->comp[u] = 1;
                e->queue[tail++] = u;
            }
        }
    }
    return tail;
}

/* Writes every per-cell field of slot k. */
static void put_cell(DevEmbryo *e, int k, double x, double y, double vx, double vy, double theta,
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
static void compact(DevEmbryo *e, const uint8_t *drop)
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
        put_cell(e, k, w->px[i], w->py[i], w->vx[i], w->vy[i], e->theta[i], e->m1[i], e->m2[i],
                 e->id[i], e->birth[i]);
        k++;
    }
    w->n_nodes = k;
}

/* The one-piece rule's second half: if the links split the embryo, keep
 * the largest piece (ties: the one holding the oldest cell, i.e. the
 * lowest slot) and triangulate again. Removing whole pieces keeps the rest
 * connected (their Delaunay edges survive the removal), so one round
 * suffices; the loop is a guard. */
static int keep_one_piece(DevEmbryo *e, Status *st)
{
    for (int round = 0; round < 4; round++) {
        int n = e->w->n_nodes;
        if (n <= 1)
            return 0;
        build_adjacency(e);
        if (reach_count(e, NULL, 0) == n)
            return 0;
        /* label pieces in order of their lowest slot */
        int32_t *label = e->did; /* scratch of capacity cap */
        for (int i = 0; i < n; i++)
            label[i] = -1;
        int best = -1, best_size = 0, n_pieces = 0;
        for (int s = 0; s < n; s++) {
            if (label[s] >= 0)
                continue;
            int head = 0, tail = 0;
            label[s] = n_pieces;
            e->queue[tail++] = s;
            while (head < tail) {
                int v = e->queue[head++];
                for (int k = e->adj_start[v]; k < e->adj_start[v + 1]; k++)
                    if (label[e->adj[k]] < 0) {
                        label[e->adj[k]] = n_pieces;
                        e->queue[tail++] = e->adj[k];
                    }
            }
            if (tail > best_size) {
                best_size = tail;
                best = n_pieces;
            }
            n_pieces++;
        }
        for (int i = 0; i < n; i++)
            e->dying[i] = label[i] != best;
        e->n_detached += n - best_size;
        compact(e, e->dying);
        if (triangulate(e, st) != 0)
            return -1;
        compute_links(e);
        e->springs_dirty = 1;
    }
    return 0;
}

static int refresh_neighbours(DevEmbryo *e, int force, Status *st)
{
    int rc = 0;
    TIMED(e, triangulate, {
        if (force || !e->p.lazy_triangulation || !e->tracked)
            rc = triangulate(e, st);
        else if (!certificate_holds(e)) {
            e->times.n_certificate_failures++;
            if (!repair_by_flips(e))
                rc = triangulate(e, st);
        }
        if (!rc)
            compute_links(e);
    });
    if (rc)
        return rc;
    if (force)
        e->springs_dirty = 1;
    /* the pieces can only change when the links did */
    if (!force && !e->links_changed)
        return 0;
    e->links_changed = 0;
    return keep_one_piece(e, st);
}

/* ---- the GRN ------------------------------------------------------------ */

static double finite_or_zero(double v) { return isfinite(v) ? v : 0.0; }

/* Inputs of every live cell at the current state, then one batch. Needs
 * the adjacency of the current links. */
static void grn_eval(DevEmbryo *e, Net *net)
{
    SimWorld *w = e->w;
    int n = w->n_nodes;
    if (e->first_alive && n > 0 && e->id[0] == 0) {
        e->ax = w->px[0];
        e->ay = w->py[0];
    }
    const int total = e->p.larva_steps + e->p.adult_steps;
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
    net_eval_batch(net, n, e->in, e->out);
    for (int i = 0; i < n * DEV_N_OUTPUTS; i++)
        e->out[i] = finite_or_zero(e->out[i]);
}

/* Apoptosis, then divisions; returns 1 when the cell set changed. */
static int grn_update(DevEmbryo *e, Net *net)
{
    SimWorld *w = e->w;
    int n = w->n_nodes;
    if (n == 0)
        return 0;
    build_adjacency(e);
    TIMED(e, network, grn_eval(e, net));
    const double *out = e->out;
    for (int i = 0; i < n; i++) {
        e->m1[i] = out[i * DEV_N_OUTPUTS + DEV_OUT_MORPH1];
        e->m2[i] = out[i * DEV_N_OUTPUTS + DEV_OUT_MORPH2];
    }
    /* deaths in slot order; one that would disconnect the remaining cells
     * on the current links is refused (the links after the removal are a
     * superset of these, so accepted deaths never split the embryo) */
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
        if (reach_count(e, e->dying, start) == n - n_dying - 1)
            n_dying++;
        else
            e->dying[i] = 0;
    }
    /* division directions from the orientations at the update's start */
    for (int i = 0; i < n; i++) {
        double rx = 0.0, ry = 0.0;
        for (int k = e->adj_start[i]; k < e->adj_start[i + 1]; k++) {
            rx += cos(e->theta[e->adj[k]]);
            ry += sin(e->theta[e->adj[k]]);
        }
        double ref = (rx * rx + ry * ry > 1e-18) ? atan2(ry, rx) : e->theta[i];
        e->new_theta[i] = ref + DEV_PI * out[i * DEV_N_OUTPUTS + DEV_OUT_ANGLE];
    }
    const double diam = 2.0 * e->p.radius, free = e->p.free_factor * diam, free2 = free * free;
    int n_born = 0;
    for (int i = 0; i < n; i++) {
        if (e->dying[i] || out[i * DEV_N_OUTPUTS + DEV_OUT_INHIBIT] > 0.0)
            continue;
        if (n - n_dying + n_born >= e->p.max_cells)
            break;
        double th = e->new_theta[i];
        double tx = w->px[i] + diam * cos(th), ty = w->py[i] + diam * sin(th);
        int occupied = 0;
        for (int j = 0; j < n && !occupied; j++) {
            double ddx = w->px[j] - tx, ddy = w->py[j] - ty;
            occupied = !e->dying[j] && ddx * ddx + ddy * ddy < free2;
        }
        for (int j = 0; j < n_born && !occupied; j++) {
            double ddx = e->dx[j] - tx, ddy = e->dy[j] - ty;
            occupied = ddx * ddx + ddy * ddy < free2;
        }
        if (occupied)
            continue;
        e->theta[i] = th;
        e->dx[n_born] = tx;
        e->dy[n_born] = ty;
        e->dvx[n_born] = w->vx[i];
        e->dvy[n_born] = w->vy[i];
        e->dth[n_born] = th;
        e->dm1[n_born] = e->m1[i];
        e->dm2[n_born] = e->m2[i];
        n_born++;
    }
    if (n_dying == 0 && n_born == 0)
        return 0;
    e->n_died += n_dying;
    if (n_dying)
        compact(e, e->dying);
    int k = w->n_nodes;
    for (int j = 0; j < n_born; j++, k++) {
        put_cell(e, k, e->dx[j], e->dy[j], e->dvx[j], e->dvy[j], e->dth[j], e->dm1[j], e->dm2[j],
                 e->next_id++, e->step);
    }
    w->n_nodes = k;
    return 1;
}

/* ---- public ------------------------------------------------------------- */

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
    e->edge_cap = 3 * cap + 3;
    e->tri_cap = 2 * cap + 1;
    int f = 0;
    size_t c = (size_t)cap, ec = (size_t)e->edge_cap;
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
    e->tri = xcalloc(3 * (size_t)e->tri_cap, sizeof(int32_t), &f);
    e->ea = xcalloc(ec, sizeof(int32_t), &f);
    e->eb = xcalloc(ec, sizeof(int32_t), &f);
    e->estart = xcalloc(c + 1, sizeof(int32_t), &f);
    e->side_tri = xcalloc(2 * ec, sizeof(int32_t), &f);
    e->side_apex = xcalloc(2 * ec, sizeof(int32_t), &f);
    e->qa = xcalloc(ec, sizeof(int32_t), &f);
    e->qb = xcalloc(ec, sizeof(int32_t), &f);
    e->qc = xcalloc(ec, sizeof(int32_t), &f);
    e->qd = xcalloc(ec, sizeof(int32_t), &f);
    e->qe = xcalloc(ec, sizeof(int32_t), &f);
    e->pairs = xcalloc(3 * (size_t)e->tri_cap * 2, sizeof(int32_t), &f);
    e->touched = xcalloc((size_t)e->tri_cap, 1, &f);
    e->rowb = xcalloc(3 * (size_t)e->tri_cap, sizeof(int32_t), &f);
    e->vmark = xcalloc(c, 1, &f);
    e->hull = xcalloc(c, sizeof(int32_t), &f);
    e->hnext = xcalloc(c, sizeof(int32_t), &f);
    e->in = xcalloc(c * DEV_N_INPUTS, sizeof(double), &f);
    e->out = xcalloc(c * DEV_N_OUTPUTS, sizeof(double), &f);
    e->adj_start = xcalloc(c + 1, sizeof(int32_t), &f);
    e->adj = xcalloc(2 * ec, sizeof(int32_t), &f);
    e->comp = xcalloc(c, sizeof(int32_t), &f);
    e->queue = xcalloc(c + 1, sizeof(int32_t), &f);
    e->dying = xcalloc(c, 1, &f);
    e->new_theta = xcalloc(c, sizeof(double), &f);
    e->dx = xcalloc(c, sizeof(double), &f);
    e->dy = xcalloc(c, sizeof(double), &f);
    e->dvx = xcalloc(c, sizeof(double), &f);
    e->dvy = xcalloc(c, sizeof(double), &f);
    e->dth = xcalloc(c, sizeof(double), &f);
    e->dm1 = xcalloc(c, sizeof(double), &f);
    e->dm2 = xcalloc(c, sizeof(double), &f);
    e->did = xcalloc(c, sizeof(int32_t), &f);
    if (f) {
        dev_destroy(e);
        st_fail(st, ST_NOMEM, "dev_create: out of memory for %d cells", cap);
        return NULL;
    }
    for (size_t i = 0; i < ec; i++)
        e->rest[i] = 2.0 * p->radius; /* the sum of two radii */
    for (int i = 0; i < cap; i++) {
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
    void *arrays[] = {e->theta, e->id,   e->birth, e->m1,        e->m2,    e->la,   e->lb,
                      e->la2,   e->lb2,  e->rest,  e->tri,       e->ea,    e->eb,   e->estart, e->side_tri,
                      e->side_apex, e->qa, e->qb,  e->qc,        e->qd,    e->qe, e->pairs, e->touched, e->rowb, e->vmark, e->hull, e->hnext,
                      e->in,    e->out,  e->adj_start, e->adj,   e->comp,  e->queue, e->dying,
                      e->new_theta, e->dx, e->dy,  e->dvx,       e->dvy,   e->dth,  e->dm1,
                      e->dm2,   e->did};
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
    e->first_alive = 1;
    e->ax = e->ay = 0.0;
    e->n_links = 0;
    e->n_tri = e->n_edges = 0;
    e->tracked = 0;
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

int dev_run(DevEmbryo *e, Net *net, int n_steps, Status *st)
{
    if (net->n_inputs != DEV_N_INPUTS || net->n_outputs != DEV_N_OUTPUTS || net->cap < e->cap) {
        st_fail(st, ST_INVALID,
                "dev_run: the GRN has %d inputs, %d outputs, batch capacity %d; development needs "
                "%d, %d and >= %d (dev.max_cells)",
                net->n_inputs, net->n_outputs, net->cap, DEV_N_INPUTS, DEV_N_OUTPUTS, e->cap);
        return -1;
    }
    double t_start = e->timing ? now_s() : 0.0;
    DevTimes before = e->times;
    int rc = 0;
    if (e->topo_dirty) {
        rc = refresh_neighbours(e, 1, st);
        if (rc)
            return -1;
        e->topo_dirty = 0;
    }
    for (int s = 0; s < n_steps && !e->nonfinite; s++) {
        if (e->step % e->p.update_every == 0) {
            if (grn_update(e, net) && refresh_neighbours(e, 1, st) != 0)
                return -1;
            if (e->obs)
                e->obs(e, e->step, e->obs_user);
        }
        if (e->springs_dirty) {
            /* counts and indices are ours and valid: cannot fail */
            (void)sim_world_set_springs(e->w, e->la, e->lb, e->rest, e->n_links, NULL);
            e->springs_dirty = 0;
        }
        unsigned flags = 0;
        TIMED(e, physics, flags = sim_disc_step(e->w, &e->sp, 1));
        e->step++;
        if (flags & SIM_FLAG_NONFINITE) {
            e->nonfinite = 1;
            break;
        }
        if (refresh_neighbours(e, 0, st) != 0)
            return -1;
    }
    if (e->timing) {
        double spent = now_s() - t_start;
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
    e->tracked = 0;
    e->topo_dirty = 1;
    e->springs_dirty = 1;
}

int dev_n_cells(const DevEmbryo *e) { return e->w->n_nodes; }
int dev_step(const DevEmbryo *e) { return e->step; }
int dev_cells_created(const DevEmbryo *e) { return e->next_id; }
int dev_cells_died(const DevEmbryo *e) { return e->n_died; }
int dev_cells_detached(const DevEmbryo *e) { return e->n_detached; }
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
    build_adjacency(e);
    grn_eval(e, net);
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
