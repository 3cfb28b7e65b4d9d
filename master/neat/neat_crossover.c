/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_crossover.c - innovation-aligned crossover and distance. */
#include "neat_crossover.h"

#include <math.h>

int neat_crossover(const Genome *a, double fa, const Genome *b, double fb, const NeatParams *p,
                   Rng *rng, Genome *child)
{
    const Genome *fit = a, *oth = b;
    if (fb > fa || (fb == fa && b->n_conns < a->n_conns)) {
        fit = b;
        oth = a;
    }
    if (genome_copy(child, fit) < 0)
        return -1;
    child->id = 0;
    int multipoint = rng_chance(rng, p->multipoint_rate);
    /* child's genes are the fitter parent's, in the same (sorted) order;
     * walk the other parent alongside to find the matching ones */
    int j = 0;
    for (int i = 0; i < child->n_conns; i++) {
        ConnGene *c = &child->conns[i];
        while (j < oth->n_conns && oth->conns[j].innov < c->innov)
            j++;
        if (j >= oth->n_conns || oth->conns[j].innov != c->innov)
            continue; /* disjoint or excess: the fitter parent's gene as is */
        const ConnGene *o = &oth->conns[j];
        if (multipoint) {
            if (rng_chance(rng, 0.5))
                c->weight = o->weight;
        } else {
            c->weight = 0.5 * (c->weight + o->weight);
        }
        if (!c->enabled || !o->enabled)
            c->enabled = rng_chance(rng, p->disabled_inherit) ? 0 : 1;
    }
    if (genome_has_cycle(child))
        for (int i = 0; i < child->n_conns; i++)
            child->conns[i].enabled = fit->conns[i].enabled;
    return 0;
}

double neat_compat(const Genome *a, const Genome *b, const NeatParams *p)
{
    int i = 0, j = 0, matching = 0, disjoint = 0, excess = 0;
    double wdiff = 0;
    while (i < a->n_conns && j < b->n_conns) {
        int64_t ia = a->conns[i].innov, ib = b->conns[j].innov;
        if (ia == ib) {
            wdiff += fabs(a->conns[i].weight - b->conns[j].weight);
            matching++;
            i++;
            j++;
        } else if (ia < ib) {
            disjoint++;
            i++;
        } else {
            disjoint++;
            j++;
        }
    }
    excess = (a->n_conns - i) + (b->n_conns - j);
    double n = 1.0;
    int larger = a->n_conns > b->n_conns ? a->n_conns : b->n_conns;
    if (p->compat_norm == NEAT_NORM_LARGER && larger > 0)
        n = larger;
    else if (p->compat_norm == NEAT_NORM_NEAT2002 && larger >= 20)
        n = larger;
    double w = matching ? wdiff / matching : 0.0;
    return (p->c_excess * excess + p->c_disjoint * disjoint) / n + p->c_weight * w;
}
