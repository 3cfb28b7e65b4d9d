/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_species.c - speciation by compatibility distance with a dynamic
 * threshold (MultiNEAT: +change above MaxSpecies, -change below
 * MinSpecies, never below the floor). */
#include <stdlib.h>
#include <string.h>

#include "neat_crossover.h"
#include "neat_internal.h"

void neat_species_remove(NeatPop *pop, int k)
{
    genome_free(&pop->species[k].rep);
    memmove(&pop->species[k], &pop->species[k + 1],
            (size_t)(pop->n_species - k - 1) * sizeof *pop->species);
    pop->n_species--;
}

static int add_species(NeatPop *pop, const Genome *rep)
{
    if (pop->n_species == pop->cap_species) {
        int cap = pop->cap_species ? 2 * pop->cap_species : 16;
        NeatSpecies *s = realloc(pop->species, (size_t)cap * sizeof *s);
        if (!s)
            return -1;
        pop->species = s;
        pop->cap_species = cap;
    }
    NeatSpecies *s = &pop->species[pop->n_species];
    memset(s, 0, sizeof *s);
    genome_init(&s->rep);
    if (genome_copy(&s->rep, rep) < 0)
        return -1;
    s->id = pop->next_species_id++;
    s->best_fitness = -1.0;
    pop->n_species++;
    return 0;
}

/* One pass at the current threshold; returns the number of non-empty
 * species or -1. member_of[i] = species index of genome i. */
static int assign(NeatPop *pop, const int32_t *hint, int *member_of, int *count)
{
    for (int i = 0; i < pop->size; i++) {
        const Genome *g = &pop->genomes[i];
        int k = 0;
        /* the parent's species first: a champion's copy (distance 0 to its
         * species' representative, the champion) always stays home */
        int h = 0;
        while (hint && h < pop->n_species && pop->species[h].id != hint[i])
            h++;
        if (hint && h < pop->n_species && neat_compat(g, &pop->species[h].rep, &pop->p) < pop->threshold)
            k = h;
        else
            while (k < pop->n_species &&
                   !(neat_compat(g, &pop->species[k].rep, &pop->p) < pop->threshold))
                k++;
        if (k == pop->n_species && add_species(pop, g) < 0)
            return -1;
        member_of[i] = k;
    }
    int n = 0;
    memset(count, 0, (size_t)pop->n_species * sizeof *count);
    for (int i = 0; i < pop->size; i++)
        if (count[member_of[i]]++ == 0)
            n++;
    return n;
}

int neat_speciate(NeatPop *pop, const int32_t *hint)
{
    const NeatParams *p = &pop->p;
    int n_old = pop->n_species;
    int32_t next_id = pop->next_species_id;
    int *member_of = malloc((size_t)pop->size * sizeof *member_of);
    int *count = malloc((size_t)(n_old + pop->size) * sizeof *count);
    int rc = -1;
    if (!p->species_parent_first) /* NEAT 2002's code: first compatible species */
        hint = NULL;
    if (!member_of || !count)
        goto out;
    /* MultiNEAT steps the threshold once per generation (compat_retries
     * 0). With retries, search within the generation: step in the needed
     * direction, doubling the step until the count crosses the bounds,
     * then bisect between the last too-low and too-high thresholds. */
    double step = p->compat_change, lo = -1, hi = -1;
    for (int attempt = 0;; attempt++) {
        while (pop->n_species > n_old) /* undo the previous attempt */
            neat_species_remove(pop, pop->n_species - 1);
        pop->next_species_id = next_id;
        int n = assign(pop, hint, member_of, count);
        if (n < 0)
            goto out;
        if (!p->dynamic_compat || (n >= p->min_species && n <= p->max_species))
            break;
        double t = pop->threshold;
        if (n > p->max_species) { /* threshold too low */
            lo = t;
            t = hi >= 0 ? 0.5 * (lo + hi) : t + step;
        } else { /* too high */
            hi = t;
            t = lo >= 0 ? 0.5 * (lo + hi) : t - step;
            if (t < p->compat_min)
                t = p->compat_min;
        }
        if (attempt > 0)
            step *= 2;
        int stuck = t == pop->threshold;
        pop->threshold = t;
        if (stuck || attempt >= p->compat_retries)
            break;
    }
    /* drop the empty species */
    for (int i = 0; i < pop->size; i++)
        pop->species_of[i] = pop->species[member_of[i]].id;
    for (int k = pop->n_species - 1; k >= 0; k--)
        if (count[k] == 0)
            neat_species_remove(pop, k);
    rc = 0;
out:
    free(member_of);
    free(count);
    return rc;
}
