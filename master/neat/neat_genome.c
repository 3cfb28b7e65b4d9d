/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_genome.c - initial topology and mutations (as MultiNEAT
 * behaves; NEAT 2002's behaviours behind config keys: docs/neat.md). */
#include "neat_genome.h"

#include <string.h>

double neat_random_weight(Rng *rng, double power)
{
    /* difference of two uniforms: triangular on [-1, 1] (MultiNEAT) */
    return power * (rng_uniform(rng) - rng_uniform(rng));
}

double neat_weight_draw(const NeatParams *p, Rng *rng, double power)
{
    /* NEAT 2002's code: randposneg() * randfloat() * power, uniform */
    if (p->weight_dist == NEAT_WDIST_UNIFORM)
        return power * (2.0 * rng_uniform(rng) - 1.0);
    return neat_random_weight(rng, power);
}

static double clampw(double w, double max)
{
    return w > max ? max : (w < -max ? -max : w);
}

int neat_genome_initial(Genome *g, const NeatParams *p, int n_inputs, int n_outputs,
                        NeatInnovDb *db, Rng *rng)
{
    if (genome_make_io(g, n_inputs, n_outputs, 1, (Activation)p->output_act) < 0)
        return -1;
    int32_t first_hidden = n_inputs + n_outputs;
    for (int h = 0; h < p->init_hidden; h++)
        if (genome_add_node(g, first_hidden + h, NODE_HIDDEN, (Activation)p->hidden_act) < 0)
            return -1;
    if (db->next_node < first_hidden + p->init_hidden)
        db->next_node = first_hidden + p->init_hidden;
    /* layer by layer, in node-id order: the numbering is a function of the
     * shape alone */
    int n_mid = p->init_hidden ? p->init_hidden : n_outputs;
    int32_t mid0 = p->init_hidden ? first_hidden : n_inputs;
    for (int i = 0; i < n_inputs; i++)
        for (int m = 0; m < n_mid; m++) {
            int64_t in = neat_innov_link(db, i, mid0 + m);
            double w = rng_range(rng, -p->init_weight, p->init_weight);
            if (in < 0 || genome_add_conn(g, in, i, mid0 + m, w, 1) < 0)
                return -1;
        }
    if (p->init_hidden)
        for (int m = 0; m < n_mid; m++)
            for (int o = 0; o < n_outputs; o++) {
                int64_t in = neat_innov_link(db, mid0 + m, n_inputs + o);
                double w = rng_range(rng, -p->init_weight, p->init_weight);
                if (in < 0 || genome_add_conn(g, in, mid0 + m, n_inputs + o, w, 1) < 0)
                    return -1;
            }
    return 0;
}

static int is_bias(const Genome *g, int32_t id)
{
    int k = genome_node_index(g, id);
    return k >= 0 && g->nodes[k].kind == NODE_BIAS;
}

static int splittable(const Genome *g, int c, const NeatParams *p)
{
    return g->conns[c].enabled && (p->split_bias || !is_bias(g, g->conns[c].in));
}

int neat_mutate_add_node(Genome *g, const NeatParams *p, NeatInnovDb *db, Rng *rng)
{
    int n_cand = 0;
    for (int c = 0; c < g->n_conns; c++)
        n_cand += splittable(g, c, p);
    if (n_cand == 0)
        return 0;
    int c = 0;
    if (p->split_old_first && g->n_conns < 15) {
        /* NEAT 2002's code (Genome::mutate_add_node): small genomes split
         * older links first, so splits spread over the links instead of
         * piling up on new ones; genes are in innovation (age) order */
        while (c < g->n_conns && !splittable(g, c, p))
            c++;
        while (c < g->n_conns && (rng_chance(rng, 0.3) || (!p->split_bias && is_bias(g, g->conns[c].in))))
            c++;
        if (c == g->n_conns || !g->conns[c].enabled)
            return 0;
    } else {
        int pick = (int)rng_below(rng, n_cand);
        for (;; c++)
            if (splittable(g, c, p) && pick-- == 0)
                break;
    }
    ConnGene old = g->conns[c];
    int32_t node = neat_innov_split(db, g, old.in, old.out);
    if (node < 0)
        return -1;
    int64_t i1 = neat_innov_link(db, old.in, node), i2 = neat_innov_link(db, node, old.out);
    if (i1 < 0 || i2 < 0)
        return -1;
    if (p->split_keeps_disabled) {
        g->conns[c].enabled = 0;
    } else {
        memmove(&g->conns[c], &g->conns[c + 1], (size_t)(g->n_conns - c - 1) * sizeof *g->conns);
        g->n_conns--;
    }
    /* the new node passes the signal on unchanged at first: 1.0 into it,
     * the old weight out of it (NEAT 2002, MultiNEAT) */
    if (genome_add_node(g, node, NODE_HIDDEN, (Activation)p->hidden_act) < 0 ||
        genome_add_conn(g, i1, old.in, node, 1.0, 1) < 0 ||
        genome_add_conn(g, i2, node, old.out, old.weight, 1) < 0)
        return -1;
    return 1;
}

int neat_mutate_add_link(Genome *g, const NeatParams *p, NeatInnovDb *db, Rng *rng)
{
    /* sources: inputs, bias, hidden; targets: hidden, outputs */
    int n_src = 0, n_dst = 0;
    for (int i = 0; i < g->n_nodes; i++) {
        n_src += g->nodes[i].kind != NODE_OUTPUT;
        n_dst += g->nodes[i].kind == NODE_HIDDEN || g->nodes[i].kind == NODE_OUTPUT;
    }
    if (n_src == 0 || n_dst == 0)
        return 0;
    for (int t = 0; t < p->link_tries; t++) {
        int s = (int)rng_below(rng, n_src), d = (int)rng_below(rng, n_dst);
        int32_t in = -1, out = -1;
        for (int i = 0; i < g->n_nodes && (in < 0 || out < 0); i++) {
            int k = g->nodes[i].kind;
            if (k != NODE_OUTPUT && s-- == 0)
                in = g->nodes[i].id;
            if ((k == NODE_HIDDEN || k == NODE_OUTPUT) && d-- == 0)
                out = g->nodes[i].id;
        }
        int have = genome_find_link(g, in, out);
        if (have >= 0 && (g->conns[have].enabled || !p->link_reenable))
            continue;
        if (genome_link_would_cycle(g, in, out))
            continue;
        if (have >= 0) { /* a disabled gene comes back */
            g->conns[have].enabled = 1;
            return 1;
        }
        int64_t innov = neat_innov_link(db, in, out);
        double pw = p->new_link_power < 0 ? p->weight_replace_power : p->new_link_power;
        double w = clampw(neat_weight_draw(p, rng, pw), p->max_weight);
        if (innov < 0 || genome_add_conn(g, innov, in, out, w, 1) < 0)
            return -1;
        return 1;
    }
    return 0;
}

int neat_mutate_remove_link(Genome *g, Rng *rng)
{
    if (g->n_conns <= 1)
        return 0;
    int c = (int)rng_below(rng, g->n_conns);
    memmove(&g->conns[c], &g->conns[c + 1], (size_t)(g->n_conns - c - 1) * sizeof *g->conns);
    g->n_conns--;
    /* a hidden node left with no link at all is dropped (it cannot act) */
    for (int i = g->n_nodes - 1; i >= 0; i--) {
        if (g->nodes[i].kind != NODE_HIDDEN)
            continue;
        int32_t id = g->nodes[i].id;
        int used = 0;
        for (int k = 0; k < g->n_conns && !used; k++)
            used = g->conns[k].in == id || g->conns[k].out == id;
        if (!used) {
            memmove(&g->nodes[i], &g->nodes[i + 1], (size_t)(g->n_nodes - i - 1) * sizeof *g->nodes);
            g->n_nodes--;
        }
    }
    return 1;
}

int neat_mutate_weights(Genome *g, const NeatParams *p, Rng *rng)
{
    if (g->n_conns == 0)
        return 0;
    int severe = rng_chance(rng, p->weight_severe);
    for (int c = 0; c < g->n_conns; c++) {
        double w = g->conns[c].weight;
        if (severe)
            w = neat_weight_draw(p, rng, p->weight_replace_power);
        else if (rng_chance(rng, p->weight_rate)) {
            if (rng_chance(rng, p->weight_replace_rate))
                w = neat_weight_draw(p, rng, p->weight_replace_power);
            else
                w += neat_weight_draw(p, rng, p->weight_perturb_power);
        }
        g->conns[c].weight = clampw(w, p->max_weight);
    }
    return 1;
}

/* A structural operator that finds nothing legal falls back to weights, so
 * a mutated child always differs from its parent when it has links. */
static int apply(int op, int fallback, Genome *g, const NeatParams *p, NeatInnovDb *db, Rng *rng)
{
    int r = 0;
    switch (op) {
    case 1: r = neat_mutate_add_node(g, p, db, rng); break;
    case 2: r = neat_mutate_add_link(g, p, db, rng); break;
    case 3: r = neat_mutate_remove_link(g, rng); break;
    default: break;
    }
    if (r == 0 && fallback)
        r = neat_mutate_weights(g, p, rng);
    return r;
}

int neat_mutate(Genome *g, const NeatParams *p, NeatInnovDb *db, Rng *rng)
{
    double pr[4] = {p->p_mutate_weights, p->p_add_node, p->p_add_link, p->p_remove_link};
    if (p->mutation_scheme == NEAT_MUT_ROULETTE) {
        double total = pr[0] + pr[1] + pr[2] + pr[3];
        if (total <= 0)
            return 0;
        double r = rng_uniform(rng) * total;
        int op = 0;
        while (op < 3 && r >= pr[op]) {
            r -= pr[op];
            op++;
        }
        return apply(op, 1, g, p, db, rng);
    }
    if (p->mutation_scheme == NEAT_MUT_NEAT2002) {
        /* NEAT 2002's code (Species::reproduce): add node, else add link,
         * else the rest; a child that got new structure keeps its weights,
         * so a split starts out passing the signal on unchanged */
        for (int op = 1; op <= 3; op++)
            if (rng_chance(rng, pr[op])) {
                int r = apply(op, 0, g, p, db, rng);
                if (r != 0)
                    return r;
                break; /* nothing legal: on to the weights */
            }
        return rng_chance(rng, pr[0]) ? neat_mutate_weights(g, p, rng) : 0;
    }
    /* independent: each operator with its own probability,
     * structure first, then weights */
    int n = 0;
    for (int op = 1; op <= 3; op++)
        if (rng_chance(rng, pr[op])) {
            int r = apply(op, 0, g, p, db, rng);
            if (r < 0)
                return -1;
            n += r;
        }
    if (rng_chance(rng, pr[0]))
        n += neat_mutate_weights(g, p, rng);
    return n;
}
