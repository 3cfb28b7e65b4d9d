/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "genome.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void genome_init(Genome *g) { memset(g, 0, sizeof *g); }

void genome_free(Genome *g)
{
    if (!g)
        return;
    free(g->nodes);
    free(g->conns);
    genome_init(g);
}

static int reserve_nodes(Genome *g, int need)
{
    if (need <= g->cap_nodes)
        return 0;
    int cap = g->cap_nodes ? g->cap_nodes : 16;
    while (cap < need)
        cap *= 2;
    NodeGene *p = realloc(g->nodes, (size_t)cap * sizeof *p);
    if (!p)
        return -1;
    g->nodes = p;
    g->cap_nodes = cap;
    return 0;
}

static int reserve_conns(Genome *g, int need)
{
    if (need <= g->cap_conns)
        return 0;
    int cap = g->cap_conns ? g->cap_conns : 32;
    while (cap < need)
        cap *= 2;
    ConnGene *p = realloc(g->conns, (size_t)cap * sizeof *p);
    if (!p)
        return -1;
    g->conns = p;
    g->cap_conns = cap;
    return 0;
}

int genome_make_io(Genome *g, int n_inputs, int n_outputs, int bias_first, Activation out_act)
{
    genome_free(g);
    g->n_inputs = n_inputs;
    g->n_outputs = n_outputs;
    for (int i = 0; i < n_inputs; i++)
        if (genome_add_node(g, i, (bias_first && i == 0) ? NODE_BIAS : NODE_INPUT, ACT_LINEAR) < 0)
            goto fail;
    for (int j = 0; j < n_outputs; j++)
        if (genome_add_node(g, n_inputs + j, NODE_OUTPUT, out_act) < 0)
            goto fail;
    return 0;
fail:
    genome_free(g);
    return -1;
}

int genome_copy(Genome *dst, const Genome *src)
{
    if (dst == src)
        return 0;
    Genome tmp = *dst;
    if (reserve_nodes(&tmp, src->n_nodes) < 0 || reserve_conns(&tmp, src->n_conns) < 0) {
        /* reserve may have grown one array; keep it (dst stays valid) */
        dst->nodes = tmp.nodes;
        dst->cap_nodes = tmp.cap_nodes;
        dst->conns = tmp.conns;
        dst->cap_conns = tmp.cap_conns;
        return -1;
    }
    if (src->n_nodes)
        memcpy(tmp.nodes, src->nodes, (size_t)src->n_nodes * sizeof *tmp.nodes);
    if (src->n_conns)
        memcpy(tmp.conns, src->conns, (size_t)src->n_conns * sizeof *tmp.conns);
    tmp.id = src->id;
    tmp.n_inputs = src->n_inputs;
    tmp.n_outputs = src->n_outputs;
    tmp.n_nodes = src->n_nodes;
    tmp.n_conns = src->n_conns;
    *dst = tmp;
    return 0;
}

int genome_add_node(Genome *g, int32_t id, NodeKind kind, Activation act)
{
    if (reserve_nodes(g, g->n_nodes + 1) < 0)
        return -1;
    NodeGene *n = &g->nodes[g->n_nodes];
    n->id = id;
    n->kind = (uint8_t)kind;
    n->act = (uint8_t)act;
    return g->n_nodes++;
}

int genome_add_conn(Genome *g, int64_t innov, int32_t in, int32_t out, double weight, int enabled)
{
    if (reserve_conns(g, g->n_conns + 1) < 0)
        return -1;
    int pos = g->n_conns;
    while (pos > 0 && g->conns[pos - 1].innov > innov)
        pos--;
    memmove(&g->conns[pos + 1], &g->conns[pos], (size_t)(g->n_conns - pos) * sizeof *g->conns);
    ConnGene *c = &g->conns[pos];
    c->innov = innov;
    c->in = in;
    c->out = out;
    c->weight = weight;
    c->enabled = enabled ? 1 : 0;
    g->n_conns++;
    return pos;
}

int genome_node_index(const Genome *g, int32_t id)
{
    for (int i = 0; i < g->n_nodes; i++)
        if (g->nodes[i].id == id)
            return i;
    return -1;
}

int genome_conn_index(const Genome *g, int64_t innov)
{
    int lo = 0, hi = g->n_conns - 1;
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        if (g->conns[mid].innov == innov)
            return mid;
        if (g->conns[mid].innov < innov)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

int genome_find_link(const Genome *g, int32_t in, int32_t out)
{
    for (int i = 0; i < g->n_conns; i++)
        if (g->conns[i].in == in && g->conns[i].out == out)
            return i;
    return -1;
}

/* Depth-first search from `from` over enabled links: can it reach `to`?
 * Iterative with an explicit stack so hostile genomes cannot overflow the
 * C stack. Returns 1 reachable, 0 not, -1 allocation failure. */
static int reaches(const Genome *g, int from_idx, int to_idx)
{
    int n = g->n_nodes;
    if (from_idx == to_idx)
        return 1;
    char *seen = calloc((size_t)n, 1);
    int *stack = malloc((size_t)n * sizeof *stack);
    if (!seen || !stack) {
        free(seen);
        free(stack);
        return -1;
    }
    int top = 0, found = 0;
    stack[top++] = from_idx;
    seen[from_idx] = 1;
    while (top > 0 && !found) {
        int u = stack[--top];
        int32_t uid = g->nodes[u].id;
        for (int c = 0; c < g->n_conns; c++) {
            if (!g->conns[c].enabled || g->conns[c].in != uid)
                continue;
            int v = genome_node_index(g, g->conns[c].out);
            if (v < 0 || seen[v])
                continue;
            if (v == to_idx) {
                found = 1;
                break;
            }
            seen[v] = 1;
            stack[top++] = v;
        }
    }
    free(seen);
    free(stack);
    return found;
}

int genome_link_would_cycle(const Genome *g, int32_t in, int32_t out)
{
    if (in == out)
        return 1;
    int a = genome_node_index(g, in), b = genome_node_index(g, out);
    if (a < 0 || b < 0)
        return 1;
    /* in -> out closes a cycle iff out already reaches in. */
    return reaches(g, b, a) != 0;
}

int genome_has_cycle(const Genome *g)
{
    /* Kahn's algorithm over enabled links: a cycle leaves nodes unsorted. */
    int n = g->n_nodes;
    if (n == 0)
        return 0;
    int *indeg = calloc((size_t)n, sizeof *indeg);
    int *queue = malloc((size_t)n * sizeof *queue);
    int *src = malloc((size_t)(g->n_conns ? g->n_conns : 1) * sizeof *src);
    int *dst = malloc((size_t)(g->n_conns ? g->n_conns : 1) * sizeof *dst);
    int bad = 0;
    if (!indeg || !queue || !src || !dst) {
        bad = 1;
        goto out;
    }
    for (int c = 0; c < g->n_conns; c++) {
        src[c] = dst[c] = -1;
        if (!g->conns[c].enabled)
            continue;
        src[c] = genome_node_index(g, g->conns[c].in);
        dst[c] = genome_node_index(g, g->conns[c].out);
        if (src[c] < 0 || dst[c] < 0) {
            bad = 1;
            goto out;
        }
        indeg[dst[c]]++;
    }
    int head = 0, tail = 0, done = 0;
    for (int i = 0; i < n; i++)
        if (indeg[i] == 0)
            queue[tail++] = i;
    while (head < tail) {
        int u = queue[head++];
        done++;
        for (int c = 0; c < g->n_conns; c++)
            if (src[c] == u && --indeg[dst[c]] == 0)
                queue[tail++] = dst[c];
    }
    bad = done != n;
out:
    free(indeg);
    free(queue);
    free(src);
    free(dst);
    return bad;
}

int genome_count_hidden(const Genome *g)
{
    int k = 0;
    for (int i = 0; i < g->n_nodes; i++)
        k += g->nodes[i].kind == NODE_HIDDEN;
    return k;
}

int genome_count_enabled(const Genome *g)
{
    int k = 0;
    for (int i = 0; i < g->n_conns; i++)
        k += g->conns[i].enabled != 0;
    return k;
}

/* ---- validation ------------------------------------------------------ */

static int cmp_i32(const void *a, const void *b)
{
    int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
    return (x > y) - (x < y);
}

static int sorted_has(const int32_t *v, int n, int32_t id)
{
    return bsearch(&id, v, (size_t)n, sizeof *v, cmp_i32) != NULL;
}

/* The node genes: counts, places, activations, ids (sorted into ids[] and
 * the input ids into in_ids[]). */
static int validate_nodes(const Genome *g, const char *o, int32_t *ids, int32_t *in_ids, Status *st)
{
    long long gid = (long long)g->id;
    int ni = g->n_inputs, no = g->n_outputs;
    if (ni < 1 || no < 1 || g->n_nodes < ni + no || g->n_nodes > GENOME_MAX_NODES ||
        g->n_conns < 0 || g->n_conns > GENOME_MAX_CONNS)
        return st_fail(st, ST_FORMAT, "%s: genome %lld: expected >= 1 inputs, >= 1 outputs, "
                       "inputs + outputs <= nodes <= %d and <= %d connections, found %d inputs, "
                       "%d outputs, %d nodes, %d connections", o, gid, GENOME_MAX_NODES,
                       GENOME_MAX_CONNS, ni, no, g->n_nodes, g->n_conns);
    for (int i = 0; i < g->n_nodes; i++) {
        const NodeGene *n = &g->nodes[i];
        int want = i < ni ? NODE_INPUT : i < ni + no ? NODE_OUTPUT : NODE_HIDDEN;
        int is = n->kind == NODE_BIAS ? NODE_INPUT : n->kind;
        if (is != want)
            return st_fail(st, ST_FORMAT, "%s: genome %lld: node %d (id %d) has kind %u out of "
                           "place, expected %s", o, gid, i, (int)n->id, n->kind,
                           want == NODE_INPUT ? "an input or bias" : want == NODE_OUTPUT ? "an output"
                                                                                        : "hidden");
        if (n->act > ACT_LINEAR)
            return st_fail(st, ST_FORMAT, "%s: genome %lld: node %d has unknown activation %u", o,
                           gid, i, n->act);
        if (n->id < 0)
            return st_fail(st, ST_FORMAT, "%s: genome %lld: node %d has id %d, expected >= 0", o,
                           gid, i, (int)n->id);
        ids[i] = n->id;
        if (i < ni)
            in_ids[i] = n->id;
    }
    qsort(ids, (size_t)g->n_nodes, sizeof *ids, cmp_i32);
    qsort(in_ids, (size_t)ni, sizeof *in_ids, cmp_i32);
    for (int i = 1; i < g->n_nodes; i++)
        if (ids[i] == ids[i - 1])
            return st_fail(st, ST_FORMAT, "%s: genome %lld: node id %d appears twice", o, gid,
                           (int)ids[i]);
    return 0;
}

static int validate_conns(const Genome *g, const char *o, const int32_t *ids, const int32_t *in_ids,
                          Status *st)
{
    long long gid = (long long)g->id;
    for (int i = 0; i < g->n_conns; i++) {
        const ConnGene *c = &g->conns[i];
        const char *bad = NULL;
        if (c->innov < 0 || (i > 0 && c->innov <= g->conns[i - 1].innov))
            bad = "innovation not ascending";
        else if (!sorted_has(ids, g->n_nodes, c->in) || !sorted_has(ids, g->n_nodes, c->out))
            bad = "names a missing node";
        else if (sorted_has(in_ids, g->n_inputs, c->out))
            bad = "ends in an input";
        else if (!isfinite(c->weight))
            bad = "weight is not finite";
        else if (c->enabled > 1)
            bad = "enabled flag not 0 or 1";
        if (bad)
            return st_fail(st, ST_FORMAT, "%s: genome %lld: connection %d (innovation %lld, %d -> "
                           "%d, weight %g, enabled %u): %s", o, gid, i, (long long)c->innov,
                           (int)c->in, (int)c->out, c->weight, c->enabled, bad);
    }
    return 0;
}

int genome_validate(const Genome *g, const char *origin, Status *st)
{
    const char *o = origin ? origin : "genome";
    int32_t *ids = malloc((size_t)(g->n_nodes > 0 ? g->n_nodes : 1) * sizeof *ids);
    int32_t *in_ids = malloc((size_t)(g->n_inputs > 0 ? g->n_inputs : 1) * sizeof *in_ids);
    int rc = 0;
    if (!ids || !in_ids)
        rc = st_fail(st, ST_NOMEM, "%s: out of memory checking genome %lld", o, (long long)g->id);
    if (!rc)
        rc = validate_nodes(g, o, ids, in_ids, st);
    if (!rc)
        rc = validate_conns(g, o, ids, in_ids, st);
    if (!rc && genome_has_cycle(g))
        rc = st_fail(st, ST_FORMAT, "%s: genome %lld: expected a feed-forward genome, found a "
                     "cycle over enabled connections", o, (long long)g->id);
    free(ids);
    free(in_ids);
    return rc;
}
