/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "body.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "worker/delaunay.h"

#define F(x) offsetof(BodyParams, x)
const CfgKey body_cfg_keys[] = {
    {"prune", CFG_BOOL, "", "true", 0, 1, NULL, F(prune), 0,
     "cut protrusions one cell thick or hanging by one cell or one spring, keeping the largest "
     "edge-connected piece of triangles. paper: protrusions connected by a single spring are cut "
     "off"},
};
#undef F
const int body_cfg_n_keys = (int)(sizeof body_cfg_keys / sizeof body_cfg_keys[0]);

void body_params_default(BodyParams *p)
{
    p->prune = 1;
}

struct BodyWork {
    int32_t tri[3 * BODY_MAX_TRIS];
    int32_t ea[BODY_MAX_SPRINGS], eb[BODY_MAX_SPRINGS];
    unsigned char edge_ok[BODY_MAX_SPRINGS];
    int32_t edge_t0[BODY_MAX_SPRINGS], edge_t1[BODY_MAX_SPRINGS]; /* kept triangles of an edge */
    int32_t tri_edge[3 * BODY_MAX_TRIS];                          /* edge of (a,b), (b,c), (c,a) */
    unsigned char tri_keep[BODY_MAX_TRIS];
    int32_t parent[BODY_MAX_TRIS]; /* union-find over triangles sharing an edge */
    int32_t size[BODY_MAX_TRIS];
    int32_t node_of[BODY_MAX_NODES]; /* cell -> node, -1 when cut */
};

BodyWork *body_work_create(void)
{
    return calloc(1, sizeof(BodyWork));
}

void body_work_destroy(BodyWork *w)
{
    free(w);
}

double body_unit(double o, double lo, double hi)
{
    if (isnan(o) || !(hi > lo))
        return 0.5;
    double u = (o - lo) / (hi - lo);
    return u < 0.0 ? 0.0 : u > 1.0 ? 1.0 : u;
}

const char *body_reason_name(int reason)
{
    switch (reason) {
    case BODY_OK: return "ok";
    case BODY_TOO_FEW_CELLS: return "too few cells";
    case BODY_COLLINEAR: return "collinear cells";
    case BODY_NO_TRIANGLE: return "no triangle within the link length";
    default: return "unknown";
    }
}

static int find_edge(const BodyWork *w, int n_edges, int32_t a, int32_t b)
{
    if (a > b) {
        int32_t t = a;
        a = b;
        b = t;
    }
    int lo = 0, hi = n_edges - 1;
    while (lo <= hi) {
        int mid = (lo + hi) / 2;
        if (w->ea[mid] < a || (w->ea[mid] == a && w->eb[mid] < b))
            lo = mid + 1;
        else if (w->ea[mid] == a && w->eb[mid] == b)
            return mid;
        else
            hi = mid - 1;
    }
    return -1;
}

static int32_t uf_find(int32_t *parent, int32_t i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

static void uf_union(int32_t *parent, int32_t a, int32_t b)
{
    a = uf_find(parent, a);
    b = uf_find(parent, b);
    if (a == b)
        return;
    /* the smaller index becomes the root, so a piece's root is its lowest triangle */
    if (a < b)
        parent[b] = a;
    else
        parent[a] = b;
}

static void set_invalid(BodyMesh *out, int reason, int n_cells)
{
    out->valid = 0;
    out->reason = reason;
    out->n_nodes = out->n_springs = out->n_tris = out->n_outline = 0;
    out->n_cut = n_cells;
}

/* Keeps the triangles whose three edges pass the length rule; records, for
 * each edge, the (at most two) kept triangles using it. Returns the count. */
static int keep_short_triangles(const BodyEmbryo *e, double max_link, BodyWork *w, int n_tri,
                                int n_edges)
{
    double max2 = max_link * max_link;
    for (int i = 0; i < n_edges; i++) {
        double dx = e->x[w->eb[i]] - e->x[w->ea[i]], dy = e->y[w->eb[i]] - e->y[w->ea[i]];
        w->edge_ok[i] = dx * dx + dy * dy <= max2;
        w->edge_t0[i] = w->edge_t1[i] = -1;
    }
    int kept = 0;
    for (int t = 0; t < n_tri; t++) {
        w->tri_keep[t] = 1;
        for (int k = 0; k < 3; k++) {
            int ed = find_edge(w, n_edges, w->tri[3 * t + k], w->tri[3 * t + (k + 1) % 3]);
            w->tri_edge[3 * t + k] = ed;
            if (ed < 0 || !w->edge_ok[ed])
                w->tri_keep[t] = 0;
        }
        if (!w->tri_keep[t])
            continue;
        kept++;
        for (int k = 0; k < 3; k++) {
            int ed = w->tri_edge[3 * t + k];
            if (w->edge_t0[ed] < 0)
                w->edge_t0[ed] = t;
            else
                w->edge_t1[ed] = t;
        }
    }
    return kept;
}

/* Groups kept triangles into pieces sharing an edge and keeps only the
 * piece with the most triangles (ties: the lowest root triangle). */
static void keep_largest_piece(BodyWork *w, int n_tri, int n_edges)
{
    for (int t = 0; t < n_tri; t++) {
        w->parent[t] = t;
        w->size[t] = 0;
    }
    for (int i = 0; i < n_edges; i++)
        if (w->edge_t0[i] >= 0 && w->edge_t1[i] >= 0)
            uf_union(w->parent, w->edge_t0[i], w->edge_t1[i]);
    int best = -1;
    for (int t = 0; t < n_tri; t++)
        if (w->tri_keep[t])
            w->size[uf_find(w->parent, t)]++;
    for (int t = 0; t < n_tri; t++)
        if (w->tri_keep[t] && w->parent[t] == t && (best < 0 || w->size[t] > w->size[best]))
            best = t;
    for (int t = 0; t < n_tri; t++)
        if (w->tri_keep[t] && uf_find(w->parent, t) != best)
            w->tri_keep[t] = 0;
    /* edges lose the triangles that were cut */
    for (int i = 0; i < n_edges; i++) {
        if (w->edge_t1[i] >= 0 && !w->tri_keep[w->edge_t1[i]])
            w->edge_t1[i] = -1;
        if (w->edge_t0[i] >= 0 && !w->tri_keep[w->edge_t0[i]]) {
            w->edge_t0[i] = w->edge_t1[i];
            w->edge_t1[i] = -1;
        }
    }
}

/* Nodes: the cells of kept triangles, numbered in cell order, with
 * their oscillators. */
static void put_nodes(const SimParams *sp, const BodyEmbryo *e, BodyWork *w, int n_tri, BodyMesh *out)
{
    int n = e->n;
    for (int i = 0; i < n; i++)
        w->node_of[i] = -1;
    for (int t = 0; t < n_tri; t++)
        if (w->tri_keep[t])
            for (int k = 0; k < 3; k++)
                w->node_of[w->tri[3 * t + k]] = 0;
    int m = 0;
    for (int i = 0; i < n; i++) {
        if (w->node_of[i] < 0)
            continue;
        w->node_of[i] = m;
        out->px[m] = e->x[i];
        out->py[m] = e->y[i];
        out->cell[m] = i;
        out->period[m] = sim_period_from_output(sp, e->u_period[i]);
        out->phase[m] = sim_phase_from_output(e->u_phase[i]);
        m++;
    }
    out->n_nodes = m;
    out->n_cut = n - m;
}

/* Springs: edges of kept triangles (edge list is sorted by cell index,
 * and node numbering preserves cell order, so springs stay sorted), rest
 * length = the final centre distance. */
static void put_springs(const BodyWork *w, int n_edges, BodyMesh *out)
{
    int ns = 0;
    for (int i = 0; i < n_edges; i++) {
        if (w->edge_t0[i] < 0)
            continue;
        int32_t a = w->node_of[w->ea[i]], b = w->node_of[w->eb[i]];
        out->sa[ns] = a;
        out->sb[ns] = b;
        out->rest[ns] = hypot(out->px[b] - out->px[a], out->py[b] - out->py[a]);
        ns++;
    }
    out->n_springs = ns;
}

/* Triangles with S0 = their area, and the outline: the edges of exactly
 * one kept triangle, in its direction. */
static void put_triangles_and_outline(const BodyWork *w, int n_tri, BodyMesh *out)
{
    int nt = 0, no = 0;
    for (int t = 0; t < n_tri; t++) {
        if (!w->tri_keep[t])
            continue;
        int32_t v[3];
        for (int k = 0; k < 3; k++)
            v[k] = w->node_of[w->tri[3 * t + k]];
        out->ta[nt] = v[0];
        out->tb[nt] = v[1];
        out->tc[nt] = v[2];
        /* S0 = signed area of the CCW triangle, > 0 */
        out->s0[nt] = 0.5 * ((out->px[v[1]] - out->px[v[0]]) * (out->py[v[2]] - out->py[v[0]]) -
                             (out->py[v[1]] - out->py[v[0]]) * (out->px[v[2]] - out->px[v[0]]));
        nt++;
        for (int k = 0; k < 3; k++) {
            int ed = w->tri_edge[3 * t + k];
            if (w->edge_t1[ed] < 0) { /* exactly one kept triangle: outline */
                out->oa[no] = v[k];
                out->ob[no] = v[(k + 1) % 3];
                no++;
            }
        }
    }
    out->n_tris = nt;
    out->n_outline = no;
}

int body_build(const BodyParams *p, const SimParams *sp, const BodyEmbryo *e, double max_link,
               BodyWork *w, BodyMesh *out, Status *st)
{
    if (!p || !sp || !e || !w || !out)
        return st_fail(st, ST_INVALID, "body_build: NULL argument"), -1;
    if (e->n < 0 || e->n > BODY_MAX_NODES)
        return st_fail(st, ST_INVALID, "body_build: %d cells, expected 0..%d", e->n,
                       BODY_MAX_NODES),
               -1;
    if (e->n > 0 && (!e->x || !e->y || !e->u_period || !e->u_phase))
        return st_fail(st, ST_INVALID, "body_build: NULL cell array"), -1;
    if (!(max_link > 0.0) || !isfinite(max_link))
        return st_fail(st, ST_INVALID, "body_build: max_link %g, expected finite > 0", max_link),
               -1;
    int n = e->n;
    if (n < 3) {
        set_invalid(out, BODY_TOO_FEW_CELLS, n);
        return 0;
    }
    DtResult dr;
    if (dt_triangulate(e->x, e->y, n, w->tri, BODY_MAX_TRIS, w->ea, w->eb, BODY_MAX_SPRINGS, &dr,
                       st))
        return -1;
    if (n - dr.n_dropped < 3) {
        set_invalid(out, BODY_TOO_FEW_CELLS, n);
        return 0;
    }
    if (dr.n_tri == 0) {
        set_invalid(out, BODY_COLLINEAR, n);
        return 0;
    }
    if (keep_short_triangles(e, max_link, w, dr.n_tri, dr.n_edges) == 0) {
        set_invalid(out, BODY_NO_TRIANGLE, n);
        return 0;
    }
    if (p->prune)
        keep_largest_piece(w, dr.n_tri, dr.n_edges);
    put_nodes(sp, e, w, dr.n_tri, out);
    put_springs(w, dr.n_edges, out);
    put_triangles_and_outline(w, dr.n_tri, out);
    out->valid = 1;
    out->reason = BODY_OK;
    return 0;
}

int body_fill_world(const BodyMesh *m, const SimParams *sp, SimWorld *w, Status *st)
{
    sim_world_clear(w);
    if (!m->valid)
        return 0;
    int rc = sim_world_set_nodes(w, m->px, m->py, sp->node_mass, m->n_nodes, st);
    if (!rc)
        rc = sim_world_set_springs(w, m->sa, m->sb, m->rest, m->n_springs, st);
    if (!rc)
        rc = sim_world_set_triangles(w, m->ta, m->tb, m->tc, m->s0, m->n_tris, st);
    if (!rc)
        rc = sim_world_set_edges(w, m->oa, m->ob, m->n_outline, st);
    if (!rc)
        rc = sim_world_set_oscillators(w, m->period, m->phase, m->n_nodes, st);
    return rc;
}
