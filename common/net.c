/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "net.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

double net_activate(int act, double slope, double x)
{
    switch (act) {
    case ACT_SIGMOID:
        return 1.0 / (1.0 + exp(-slope * x));
    case ACT_SIGNED_SIGMOID:
        return 2.0 / (1.0 + exp(-slope * x)) - 1.0;
    default:
        return x;
    }
}

void net_free(Net *net)
{
    if (!net)
        return;
    free(net->order);
    free(net->act);
    free(net->in_start);
    free(net->in_src);
    free(net->in_w);
    free(net->out_slot);
    free(net->val);
    free(net->need);
    memset(net, 0, sizeof *net);
}

/* Slot of node id: ids are small and dense in practice, but a genome may
 * carry any int32 id, so map through a sorted (id, slot) table. */
typedef struct IdSlot {
    int32_t id, slot;
} IdSlot;

static int cmp_idslot(const void *a, const void *b)
{
    int32_t x = ((const IdSlot *)a)->id, y = ((const IdSlot *)b)->id;
    return (x > y) - (x < y);
}

static int find_slot(const IdSlot *map, int n, int32_t id)
{
    int lo = 0, hi = n - 1;
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        if (map[mid].id == id)
            return map[mid].slot;
        if (map[mid].id < id)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

/* net_build's working state: the genome's sizes and the scratch arrays
 * its phases below share. */
typedef struct Build {
    const Genome *g;
    int nn, ni, no; /* nodes, inputs, outputs */
    int nl;         /* enabled links */
    IdSlot *map;    /* (node id, slot), sorted by id */
    int32_t *src, *dst; /* enabled links as slots */
    int32_t *indeg, *outdeg_start, *out_adj, *pos_of, *depth, *queue;
    int n_eval, max_depth;
} Build;

static void build_free(Build *b)
{
    free(b->map);
    free(b->src);
    free(b->dst);
    free(b->indeg);
    free(b->outdeg_start);
    free(b->out_adj);
    free(b->pos_of);
    free(b->depth);
    free(b->queue);
}

/* The scratch and the network's arrays. 0 or ST_NOMEM. */
static int build_alloc(Build *b, Net *net, int cap, Status *st)
{
    const Genome *g = b->g;
    int nn = b->nn, no = b->no;
    b->map = malloc((size_t)nn * sizeof *b->map);
    b->src = malloc(((size_t)g->n_conns + 1) * sizeof *b->src);
    b->dst = malloc(((size_t)g->n_conns + 1) * sizeof *b->dst);
    b->indeg = calloc((size_t)nn, sizeof *b->indeg);
    b->outdeg_start = calloc((size_t)nn + 1, sizeof *b->outdeg_start);
    b->out_adj = malloc(((size_t)g->n_conns + 1) * sizeof *b->out_adj);
    b->pos_of = malloc((size_t)nn * sizeof *b->pos_of);
    b->depth = calloc((size_t)nn, sizeof *b->depth);
    b->queue = malloc((size_t)nn * sizeof *b->queue);
    net->order = malloc((size_t)nn * sizeof *net->order);
    net->act = malloc((size_t)nn);
    net->in_start = calloc((size_t)nn + 1, sizeof *net->in_start);
    net->in_src = malloc(((size_t)g->n_conns + 1) * sizeof *net->in_src);
    net->in_w = malloc(((size_t)g->n_conns + 1) * sizeof *net->in_w);
    net->out_slot = malloc((size_t)no * sizeof *net->out_slot);
    net->val = calloc((size_t)nn * (size_t)cap, sizeof *net->val);
    net->need = calloc((size_t)nn, 1);
    if (!net->need || !b->map || !b->src || !b->dst || !b->indeg || !b->outdeg_start || !b->out_adj || !b->pos_of ||
        !b->depth || !b->queue || !net->order || !net->act || !net->in_start || !net->in_src ||
        !net->in_w || !net->out_slot || !net->val)
        return st_fail(st, ST_NOMEM, "net: out of memory building genome %lld (%d nodes, %d links)",
                       (long long)g->id, nn, g->n_conns);
    return 0;
}

/* Slots are node-gene indices: inputs 0..ni-1, outputs ni..ni+no-1. Each
 * node in its place, each id once. 0 or ST_INVALID. */
static int map_nodes(Build *b, Net *net, Status *st)
{
    const Genome *g = b->g;
    for (int i = 0; i < b->nn; i++) {
        b->map[i] = (IdSlot){g->nodes[i].id, i};
        net->act[i] = g->nodes[i].act;
        int is_in = g->nodes[i].kind == NODE_INPUT || g->nodes[i].kind == NODE_BIAS;
        if (is_in != (i < b->ni))
            return st_fail(st, ST_INVALID, "net: genome %lld node %d (id %d) kind %d out of place",
                           (long long)g->id, i, g->nodes[i].id, g->nodes[i].kind);
    }
    qsort(b->map, (size_t)b->nn, sizeof *b->map, cmp_idslot);
    for (int i = 1; i < b->nn; i++)
        if (b->map[i].id == b->map[i - 1].id)
            return st_fail(st, ST_INVALID, "net: genome %lld has node id %d twice", (long long)g->id,
                           b->map[i].id);
    return 0;
}

/* The enabled links as (src, dst) slots, with in- and out-degrees. 0 or
 * ST_INVALID for a link to a missing node or into an input. */
static int collect_links(Build *b, Status *st)
{
    const Genome *g = b->g;
    int nl = 0;
    for (int c = 0; c < g->n_conns; c++) {
        const ConnGene *cg = &g->conns[c];
        if (!cg->enabled)
            continue;
        int a = find_slot(b->map, b->nn, cg->in), d = find_slot(b->map, b->nn, cg->out);
        if (a < 0 || d < 0 || d < b->ni)
            return st_fail(st, ST_INVALID,
                           "net: genome %lld link innovation %lld (%d -> %d) names a missing node or "
                           "ends in an input",
                           (long long)g->id, (long long)cg->innov, cg->in, cg->out);
        b->src[nl] = a;
        b->dst[nl] = d;
        b->indeg[d]++;
        b->outdeg_start[a + 1]++;
        nl++;
    }
    b->nl = nl;
    return 0;
}

/* Kahn's algorithm over slots; ties broken by slot so the order is a
 * pure function of the genome. The evaluation order of the non-input
 * nodes into net->order, their depths, the outputs' slots. 0 or
 * ST_INVALID for a cycle. */
static int order_nodes(Build *b, Net *net, Status *st)
{
    int nn = b->nn, ni = b->ni;
    int32_t *outdeg_start = b->outdeg_start, *out_adj = b->out_adj, *queue = b->queue;
    for (int i = 0; i < nn; i++)
        outdeg_start[i + 1] += outdeg_start[i];
    int32_t *fill = b->pos_of; /* reuse as a cursor */
    for (int i = 0; i < nn; i++)
        fill[i] = outdeg_start[i];
    for (int l = 0; l < b->nl; l++)
        out_adj[fill[b->src[l]]++] = b->dst[l];
    int head = 0, tail = 0;
    for (int i = 0; i < nn; i++)
        if (b->indeg[i] == 0)
            queue[tail++] = i;
    int n_eval = 0, max_depth = 0;
    while (head < tail) {
        int v = queue[head++];
        if (v >= ni)
            net->order[n_eval++] = v;
        for (int k = outdeg_start[v]; k < outdeg_start[v + 1]; k++) {
            int w = out_adj[k];
            if (b->depth[v] + 1 > b->depth[w])
                b->depth[w] = b->depth[v] + 1;
            if (--b->indeg[w] == 0)
                queue[tail++] = w;
        }
    }
    if (tail != nn)
        return st_fail(st, ST_INVALID, "net: genome %lld has a cycle over its enabled links",
                       (long long)b->g->id);
    for (int j = 0; j < b->no; j++) {
        net->out_slot[j] = ni + j;
        if (b->depth[ni + j] > max_depth)
            max_depth = b->depth[ni + j];
    }
    b->n_eval = n_eval;
    b->max_depth = max_depth;
    return 0;
}

/* CSR of incoming links per eval position, in genome order. */
static void incoming_links(Build *b, Net *net)
{
    const Genome *g = b->g;
    int n_eval = b->n_eval;
    int32_t *pos_of = b->pos_of;
    for (int p = 0; p < n_eval; p++)
        pos_of[net->order[p]] = p;
    for (int i = 0; i < b->ni; i++)
        pos_of[i] = -1;
    for (int l = 0; l < b->nl; l++)
        net->in_start[pos_of[b->dst[l]] + 1]++;
    for (int p = 0; p < n_eval; p++)
        net->in_start[p + 1] += net->in_start[p];
    int32_t *cur = b->queue; /* reuse */
    for (int p = 0; p < n_eval; p++)
        cur[p] = net->in_start[p];
    int ci = 0;
    for (int c = 0; c < g->n_conns; c++) {
        if (!g->conns[c].enabled)
            continue;
        int p = pos_of[b->dst[ci]];
        net->in_src[cur[p]] = b->src[ci];
        net->in_w[cur[p]] = g->conns[c].weight;
        cur[p]++;
        ci++;
    }
}

int net_build(Net *net, const Genome *g, double slope, int cap, Status *st)
{
    memset(net, 0, sizeof *net);
    Build b = {.g = g, .nn = g->n_nodes, .ni = g->n_inputs, .no = g->n_outputs};
    if (b.ni < 1 || b.no < 1 || b.nn < b.ni + b.no || cap < 1)
        return st_fail(st, ST_INVALID,
                       "net: genome %lld has %d inputs, %d outputs, %d nodes (cap %d); need >= 1 "
                       "input, >= 1 output",
                       (long long)g->id, b.ni, b.no, b.nn, cap);
    int rc = build_alloc(&b, net, cap, st);
    if (!rc)
        rc = map_nodes(&b, net, st);
    if (!rc)
        rc = collect_links(&b, st);
    if (!rc)
        rc = order_nodes(&b, net, st);
    if (!rc) {
        incoming_links(&b, net);
        net->n_inputs = b.ni;
        net->n_outputs = b.no;
        net->n_nodes = b.nn;
        net->n_eval = b.n_eval;
        net->depth = b.max_depth;
        net->cap = cap;
        net->slope = slope;
    }
    build_free(&b);
    if (rc != ST_OK)
        net_free(net);
    return rc;
}

/* need[] for the outputs in want: marked, then every source of a marked
 * node, in reverse evaluation order (a node's consumers come after it) */
static void mark_needed(Net *net, uint64_t want)
{
    memset(net->need, 0, (size_t)net->n_nodes);
    for (int j = 0; j < net->n_outputs; j++)
        if (want >> j & 1u)
            net->need[net->out_slot[j]] = 1;
    for (int p = net->n_eval - 1; p >= 0; p--)
        if (net->need[net->order[p]])
            for (int k = net->in_start[p]; k < net->in_start[p + 1]; k++)
                net->need[net->in_src[k]] = 1;
    net->need_for = want;
}

void net_eval_batch(Net *net, int n, const double *in, double *out)
{
    net_eval_batch_some(net, n, in, out, ~(uint64_t)0);
}

void net_eval_batch_some(Net *net, int n, const double *in, double *out, uint64_t want)
{
    if (n > net->cap)
        n = net->cap;
    const uint64_t every = net->n_outputs >= 64 ? ~(uint64_t)0 : ((uint64_t)1 << net->n_outputs) - 1;
    want &= every;
    const int all = net->n_outputs > 64 || want == every;
    if (!all && net->need_for != want)
        mark_needed(net, want);
    const int cap = net->cap, ni = net->n_inputs, no = net->n_outputs;
    double *val = net->val;
    for (int i = 0; i < ni; i++) {
        double *v = val + (size_t)i * cap;
        for (int c = 0; c < n; c++)
            v[c] = in[(size_t)c * ni + i];
    }
    const double a = net->slope;
    for (int p = 0; p < net->n_eval; p++) {
        int node = net->order[p];
        if (!all && !net->need[node])
            continue; /* feeds none of the outputs wanted */
        double *v = val + (size_t)node * cap;
        for (int c = 0; c < n; c++)
            v[c] = 0.0;
        for (int k = net->in_start[p]; k < net->in_start[p + 1]; k++) {
            const double w = net->in_w[k];
            const double *s = val + (size_t)net->in_src[k] * cap;
            int c = 0;
#ifdef __SSE2__
            /* two cells at a time: the same v + w s per cell (no fused
             * multiply-add), so the same bits as the scalar loop below */
            const __m128d wv = _mm_set1_pd(w);
            for (; c + 2 <= n; c += 2)
                _mm_storeu_pd(v + c, _mm_add_pd(_mm_loadu_pd(v + c), _mm_mul_pd(wv, _mm_loadu_pd(s + c))));
#endif
            for (; c < n; c++)
                v[c] += w * s[c];
        }
        switch (net->act[node]) {
        case ACT_SIGMOID:
            for (int c = 0; c < n; c++)
                v[c] = 1.0 / (1.0 + exp(-a * v[c]));
            break;
        case ACT_SIGNED_SIGMOID:
            for (int c = 0; c < n; c++)
                v[c] = 2.0 / (1.0 + exp(-a * v[c])) - 1.0;
            break;
        default:
            break;
        }
    }
    for (int j = 0; j < no; j++) {
        const double *v = val + (size_t)net->out_slot[j] * cap;
        if (!all && !(want >> j & 1u))
            for (int c = 0; c < n; c++)
                out[(size_t)c * no + j] = 0.0;
        else
            for (int c = 0; c < n; c++)
                out[(size_t)c * no + j] = v[c];
    }
}

void net_eval(Net *net, const double *in, double *out) { net_eval_batch(net, 1, in, out); }
