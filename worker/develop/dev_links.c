/* SPDX-License-Identifier: GPL-3.0-or-later */
/* dev_links.c - neighbours of the cells: links = the Delaunay edges no
 * longer than link_factor diameters, their adjacency, and the one-piece
 * rule (the paper: "disjoint structures are prevented"): a death that
 * would split the embryo is refused (dev_grn.c), and when moving cells
 * split the links anyway, only the largest piece is kept. */
#include "dev_internal.h"

#include <string.h>

/* CGAL on the current centres (counted): the start of a development or
 * of a resumed one, and the fallback when the kept mesh cannot be
 * certified. */
static int triangulate(DevEmbryo *e, Status *st)
{
    const int n = e->w->n_nodes;
    if (n <= 2 && e->p.lazy_triangulation) {
        /* what CGAL returns for two centres (one edge if they differ) or
         * fewer, without asking it */
        DevMesh *m = &e->mesh;
        dev_mesh_clear(m);
        m->n_vert = n;
        m->n_edges = n == 2 && (e->w->px[0] != e->w->px[1] || e->w->py[0] != e->w->py[1]);
        m->ea[0] = 0;
        m->eb[0] = 1;
        return 0;
    }
    if (dev_mesh_triangulate(&e->mesh, e->w->px, e->w->py, n, st) != 0)
        return -1;
    e->times.n_triangulations++;
    return 0;
}

/* The links in the old sorted list (oa, ob) and not in the new one
 * (na, nb) into e->gone; n_gone -1 when they are more than DEV_GONE_MAX. */
static void note_gone(DevEmbryo *e, const int32_t *oa, const int32_t *ob, int n_old, const int32_t *na,
                      const int32_t *nb, int n)
{
    /* the common ends first (a change moves the entries between its
     * ends by one at most), then a merge of the middles */
    int lo = 0, ho = n_old, hn = n;
    while (lo < n_old && lo < n && oa[lo] == na[lo] && ob[lo] == nb[lo])
        lo++;
    while (ho > lo && hn > lo && oa[ho - 1] == na[hn - 1] && ob[ho - 1] == nb[hn - 1])
        ho--, hn--;
    int k = 0, j = lo;
    for (int i = lo; i < ho; i++) {
        while (j < hn && (na[j] < oa[i] || (na[j] == oa[i] && nb[j] < ob[i])))
            j++;
        if (j < hn && na[j] == oa[i] && nb[j] == ob[i])
            continue;
        if (k == DEV_GONE_MAX) {
            e->n_gone = -1;
            return;
        }
        e->gone[2 * k] = oa[i];
        e->gone[2 * k + 1] = ob[i];
        k++;
    }
    e->n_gone = k;
}

/* Links = triangulation edges no longer than link_factor diameters (the
 * edge list is sorted, so the links are too). Marks the springs dirty when
 * the set changed, and notes the links it lost (e->gone). */
static void compute_links(DevEmbryo *e)
{
    const double *x = e->w->px, *y = e->w->py;
    const double lmax = e->p.link_factor * 2.0 * e->p.radius, lmax2 = lmax * lmax;
    int n = 0;
    for (int i = 0; i < e->mesh.n_edges; i++) {
        int a = e->mesh.ea[i], b = e->mesh.eb[i];
        double ddx = x[b] - x[a], ddy = y[b] - y[a];
        if (ddx * ddx + ddy * ddy <= lmax2) {
            e->la2[n] = a;
            e->lb2[n] = b;
            n++;
        }
    }
    if (n != e->n_links || memcmp(e->la, e->la2, (size_t)n * sizeof *e->la) != 0 ||
        memcmp(e->lb, e->lb2, (size_t)n * sizeof *e->lb) != 0) {
        note_gone(e, e->la, e->lb, e->n_links, e->la2, e->lb2, n);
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
void dev_build_adjacency(DevEmbryo *e)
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
int dev_reach_count(DevEmbryo *e, const uint8_t *skip, int start)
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


/* The short link between c and p (p, c in any order): compute_links'
 * test (the squared difference is the same either way round). */
static int short_link(const DevEmbryo *e, int p, int q, double lmax2)
{
    const double *x = e->w->px, *y = e->w->py;
    double ddx = x[q] - x[p], ddy = y[q] - y[p];
    return ddx * ddx + ddy * ddy <= lmax2;
}

/* The one-piece rule's shortcut: links that were one piece stay one piece
 * when each link they lost (a, b) is bridged by a centre c with links
 * a-c and c-b (every old path then has a new one). The candidates are a's
 * and b's common neighbours in the mesh, whose edges are the links' (a
 * flip that takes a-b away puts in the quad's diagonal, whose ends are
 * both; a side grown too long keeps its two apexes). 1 when that shows
 * the links one piece, 0 when the full check must tell. */
static int still_one_piece(DevEmbryo *e)
{
    if (!e->one_piece || e->n_gone < 0 || !e->mesh.tracked || e->mesh.n_vert != e->w->n_nodes)
        return 0;
    const double lmax = e->p.link_factor * 2.0 * e->p.radius, lmax2 = lmax * lmax;
    int32_t common[64];
    for (int g = 0; g < e->n_gone; g++) {
        int a = e->gone[2 * g], b = e->gone[2 * g + 1], bridged = 0;
        int nc = dev_mesh_common(&e->mesh, a, b, common, 64);
        for (int k = 0; k < nc && !bridged; k++)
            bridged = short_link(e, a, common[k], lmax2) && short_link(e, common[k], b, lmax2);
        if (!bridged)
            return 0;
    }
    e->n_piece_shortcuts++;
    return 1;
}

/* The one-piece rule's second half: if the links split the embryo, keep
 * the largest piece (ties: the one holding the oldest cell, i.e. the
 * lowest slot) and triangulate again. Removing whole pieces keeps the rest
 * connected (their Delaunay edges survive the removal), so one round
 * suffices; the loop is a guard. */
static int keep_one_piece(DevEmbryo *e, Status *st)
{
    e->one_piece = 0;
    for (int round = 0; round < 4; round++) {
        int n = e->w->n_nodes;
        if (n <= 1 || (dev_build_adjacency(e), dev_reach_count(e, NULL, 0) == n)) {
            e->one_piece = 1;
            return 0;
        }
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
        dev_mesh_remove(&e->mesh, e->w->px, e->w->py, n, e->dying);
        dev_compact(e, e->dying);
        if (!dev_mesh_certify(&e->mesh, e->w->px, e->w->py, e->w->n_nodes) && triangulate(e, st) != 0)
            return -1;
        compute_links(e);
        e->springs_dirty = 1;
    }
    return 0;
}

int dev_refresh_neighbours(DevEmbryo *e, int force, Status *st)
{
    int rc = 0;
    const double *x = e->w->px;
    const double *y = e->w->py;
    const int n = e->w->n_nodes;
    int moved = 1;
    DEV_TIMED(e, triangulate, {
        if (!e->p.lazy_triangulation || !e->mesh.tracked)
            rc = triangulate(e, st);
        else if (force) {
            /* births and deaths were applied to the mesh (dev_grn.c) */
            if (!dev_mesh_certify(&e->mesh, x, y, n))
                rc = triangulate(e, st);
        } else {
            int64_t flips = e->mesh.n_flips;
            int r = dev_mesh_follow(&e->mesh, x, y, n);
            moved = r != 0;
            if (r != 0)
                e->times.n_certificate_failures++;
            if (r < 0)
                rc = triangulate(e, st);
            else if (e->mesh.n_flips != flips)
                e->times.n_flip_repairs++;
        }
        if (!rc && moved)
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
    if (!force && still_one_piece(e))
        return 0;
    return keep_one_piece(e, st);
}
