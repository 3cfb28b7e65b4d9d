/* SPDX-License-Identifier: GPL-3.0-or-later */
/* collide.c - collisions: the candidate list of (outline node, outline
 * edge) pairs with a skin, and the penalty forces of the pairs in contact
 * (sim_internal.h). */
#include "sim_internal.h"

#include <math.h>
#include <string.h>

/* Only outline nodes collide: two parts of the body first touch boundary
 * to boundary, and an interior node cannot reach an outline edge without
 * inverting triangles, which the signed-area pressure undoes.
 *
 * Rebuilds the (node, outline edge) pairs closer than radius + skin. A
 * contact can appear only after the pair distance shrank by the skin,
 * which needs some node to move more than skin/2: the list is rebuilt
 * before that (needs_rebuild), so no contact is missed. */
/* Sorts ord[0..n) by key (insertion sort from the previous order: nearly
 * sorted between rebuilds, so ~linear; ties keep their order). */
static void sort_by(int32_t *ord, double *key, const double *coord, int n)
{
    for (int k = 0; k < n; k++)
        key[k] = coord[ord[k]];
    for (int k = 1; k < n; k++) {
        int32_t id = ord[k];
        double x = key[k];
        int j = k - 1;
        while (j >= 0 && key[j] > x) {
            key[j + 1] = key[j];
            ord[j + 1] = ord[j];
            j--;
        }
        key[j + 1] = x;
        ord[j + 1] = id;
    }
}

/* The strip of one edge, scalar: the nodes k in [lo, end) of the sorted
 * order whose other coordinate is in range, which are not the edge's
 * ends and are within reach of the segment, appended to (pn, pe) in k
 * order while np < cap. Returns the new np. */
static int strip_scalar(const SimStrip *st, int lo, int end, int32_t *pn, int32_t *pe, int np, int cap)
{
    for (int k = lo; k < end; k++) {
        double o = st->o[k];
        if (o < st->q0 || o > st->q1)
            continue;
        int i = st->ord[k];
        if (i == st->a || i == st->b)
            continue;
        double x = st->x[k], y = st->y[k];
        double s = ((x - st->ax) * st->ex + (y - st->ay) * st->ey) * st->inv_ee;
        s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
        double dx = x - (st->ax + s * st->ex), dy = y - (st->ay + s * st->ey);
        if (dx * dx + dy * dy < st->reach2 && np < cap) {
            pn[np] = i;
            pe[np] = st->e;
            np++;
        }
    }
    return np;
}

/* The list as it was built before the strips (a bisection per edge, every
 * coordinate tested): the path for a NaN position, where the sorted
 * orders are not ascending and only this gives the same list. */
static int pairs_nan(SimWorld *w, const double *px, const double *py, double reach)
{
    int no = w->n_onode, np = 0;
    for (int e = 0; e < w->n_edges; e++) {
        int a = w->ea[e], b = w->eb[e];
        double ax = px[a], ay = py[a], bx = px[b], by = py[b];
        double x0 = (ax < bx ? ax : bx) - reach, x1 = (ax > bx ? ax : bx) + reach;
        double y0 = (ay < by ? ay : by) - reach, y1 = (ay > by ? ay : by) + reach;
        double ex = bx - ax, ey = by - ay, ee = ex * ex + ey * ey;
        double inv_ee = ee > 0.0 ? 1.0 / ee : 0.0;
        int along_y = fabs(ey) > fabs(ex);
        const double *key = along_y ? w->o_y : w->o_x;
        const int32_t *ord = along_y ? w->o_order_y : w->o_order;
        double k0 = along_y ? y0 : x0, k1 = along_y ? y1 : x1;
        int lo = 0, hi = no; /* first k with key[k] >= k0 */
        while (lo < hi) {
            int mid = (lo + hi) / 2;
            if (key[mid] < k0)
                lo = mid + 1;
            else
                hi = mid;
        }
        for (int k = lo; k < no && key[k] <= k1; k++) {
            int i = ord[k];
            double x = px[i], y = py[i];
            if (i == a || i == b || x < x0 || x > x1 || y < y0 || y > y1)
                continue;
            double s = ((x - ax) * ex + (y - ay) * ey) * inv_ee;
            s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
            double dx = x - (ax + s * ex), dy = y - (ay + s * ey);
            if (dx * dx + dy * dy < reach * reach && np < w->cap_pairs) {
                w->pair_node[np] = i;
                w->pair_edge[np] = e;
                np++;
            }
        }
    }
    return np;
}

static void pairs_build(SimWorld *w, const SimParams *p, const double *px, const double *py)
{
    double reach = p->collide_radius + p->collide_skin;
    /* sweep: outline nodes sorted by x and by y; an edge scans the nodes inside
       its range along the axis it runs along (a strip across a vertical edge would
       hold the whole vertical side, a strip along it only the few places where the
       outline crosses that band). The result is a pure function of the trajectory. */
    int no = w->n_onode;
    sort_by(w->o_order, w->o_x, px, no);
    sort_by(w->o_order_y, w->o_y, py, no);
    /* beside each sorted key the node's other coordinate (so a strip is read
       in order, not through node indices) and each node's place */
    int finite = 1;
    for (int k = 0; k < no; k++) {
        w->o_xo[k] = py[w->o_order[k]];
        w->o_yo[k] = px[w->o_order_y[k]];
        w->o_rank[w->o_order[k]] = k;
        w->o_rank_y[w->o_order_y[k]] = k;
        finite &= (w->o_x[k] == w->o_x[k]) & (w->o_y[k] == w->o_y[k]);
    }
    /* with no NaN key both orders are ascending, so an edge's strip, the k
       whose key is within [k0, k1], is where the list above found it, and a
       key in the strip is the node's coordinate in range: only the other
       coordinate is tested */
    int np = finite ? 0 : pairs_nan(w, px, py, reach);
    for (int e = 0; finite && e < w->n_edges; e++) {
        int a = w->ea[e], b = w->eb[e];
        double ax = px[a], ay = py[a], bx = px[b], by = py[b];
        /* ternaries, not fmin/fmax: those are library calls without -ffast-math */
        double x0 = (ax < bx ? ax : bx) - reach, x1 = (ax > bx ? ax : bx) + reach;
        double y0 = (ay < by ? ay : by) - reach, y1 = (ay > by ? ay : by) + reach;
        double ex = bx - ax, ey = by - ay, ee = ex * ex + ey * ey;
        int along_y = fabs(ey) > fabs(ex);
        SimStrip st = {
            .x = along_y ? w->o_yo : w->o_x, .y = along_y ? w->o_y : w->o_xo,
            .o = along_y ? w->o_yo : w->o_xo, .ord = along_y ? w->o_order_y : w->o_order,
            .ax = ax, .ay = ay, .ex = ex, .ey = ey, .inv_ee = ee > 0.0 ? 1.0 / ee : 0.0,
            .q0 = along_y ? x0 : y0, .q1 = along_y ? x1 : y1, .reach2 = reach * reach,
            .a = a, .b = b, .e = e,
        };
        const double *key = along_y ? w->o_y : w->o_x;
        const int32_t *rank = along_y ? w->o_rank_y : w->o_rank;
        double k0 = along_y ? y0 : x0, k1 = along_y ? y1 : x1;
        /* the strip [lo, end): from the edge's lower end (key k0 + reach) down,
           from its upper end (key k1 - reach) up, over the few keys within
           reach (a bisection's chain of dependent loads was most of this
           function's time) */
        int lo = rank[along_y ? (ay < by ? a : b) : (ax < bx ? a : b)];
        while (lo > 0 && key[lo - 1] >= k0)
            lo--;
        int end = rank[along_y ? (ay < by ? b : a) : (ax < bx ? b : a)] + 1;
        while (end < no && key[end] <= k1)
            end++;
        if (SIM_HAVE_AVX2 && w->simd)
            np = sim_strip_avx2(&st, lo, end, w->pair_node, w->pair_edge, np, w->cap_pairs);
        else
            np = strip_scalar(&st, lo, end, w->pair_node, w->pair_edge, np, w->cap_pairs);
    }
    w->n_pairs = np;
    memcpy(w->ref_x, px, (size_t)w->n_nodes * sizeof *px);
    memcpy(w->ref_y, py, (size_t)w->n_nodes * sizeof *py);
    w->pairs_valid = 1;
    w->n_rebuilds++;
}

/* Distances are translation invariant, so what counts is each outline
 * node's displacement minus a common vector c (here the mean
 * displacement): the distance of node i to edge (a, b), i not a or b,
 * then changes by at most |d_i - c| + max(|d_a - c|, |d_b - c|), which is
 * at most D1 + D2, the two largest |d_j - c| (i and the edge's ends are
 * distinct nodes). The list stays complete while D1 + D2 < skin. A body
 * that walks or jumps as a whole does not force rebuilds. */
static int needs_rebuild(const SimWorld *w, const SimParams *p, const double *px, const double *py)
{
    if (!w->pairs_valid)
        return 1;
    double cx = 0.0, cy = 0.0;
    for (int o = 0; o < w->n_onode; o++) {
        int i = w->onode[o];
        cx += px[i] - w->ref_x[i];
        cy += py[i] - w->ref_y[i];
    }
    if (w->n_onode > 0) {
        cx /= w->n_onode;
        cy /= w->n_onode;
    }
    double d1 = 0.0, d2 = 0.0, all = 0.0; /* the two largest squared displacements, their sum */
    for (int o = 0; o < w->n_onode; o++) {
        int i = w->onode[o];
        double dx = px[i] - w->ref_x[i] - cx, dy = py[i] - w->ref_y[i] - cy;
        double q = dx * dx + dy * dy;
        double lo = q < d1 ? q : d1;
        d1 = q > d1 ? q : d1;
        d2 = lo > d2 ? lo : d2;
        all += q;
    }
    if (!(all == all))
        return 1; /* non-finite positions rebuild too (and then flag) */
    return !(sqrt(d1) + sqrt(d2) < p->collide_skin);
}

void sim_collide_forces(SimWorld *w, const SimParams *p, const double *px, const double *py,
                        double *fx, double *fy)
{
    if (needs_rebuild(w, p, px, py))
        pairs_build(w, p, px, py);
    double r = p->collide_radius, kc = p->k_collide, d2_min = w->contact_d2_min;
    for (int q = 0; q < w->n_pairs; q++) {
        int i = w->pair_node[q], e = w->pair_edge[q];
        int a = w->ea[e], b = w->eb[e];
        double ax = px[a], ay = py[a];
        double ex = px[b] - ax, ey = py[b] - ay, ee = ex * ex + ey * ey;
        double s = ee > 0.0 ? ((px[i] - ax) * ex + (py[i] - ay) * ey) / ee : 0.0;
        s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
        double dx = px[i] - (ax + s * ex), dy = py[i] - (ay + s * ey);
        double d2 = dx * dx + dy * dy;
        if (d2 >= r * r)
            continue;
        d2_min = d2 < d2_min ? d2 : d2_min;
        if (d2 == 0.0)
            continue;
        double d = sqrt(d2);
        double f = kc * (r - d) / d;
        double gx = f * dx, gy = f * dy;
        fx[i] += gx;
        fy[i] += gy;
        fx[a] -= (1.0 - s) * gx;
        fy[a] -= (1.0 - s) * gy;
        fx[b] -= s * gx;
        fy[b] -= s * gy;
    }
    w->contact_d2_min = d2_min;
}
