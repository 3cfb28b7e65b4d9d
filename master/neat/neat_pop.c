/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_pop.c - the population: creation (the paper's initial topology),
 * accessors, one generation's advance, and random genomes for tests. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "neat_genome.h"
#include "neat_internal.h"

static int check_params(const NeatParams *p, int n_inputs, int n_outputs, Status *st)
{
    if (n_inputs < 1 || n_outputs < 1)
        return st_fail(st, ST_INVALID, "neat: need >= 1 input (the bias) and >= 1 output, got %d and %d",
                       n_inputs, n_outputs);
    if (p->population < 2)
        return st_fail(st, ST_CONFIG, "[neat] population: expected >= 2, found %d", p->population);
    if (p->min_species > p->max_species)
        return st_fail(st, ST_CONFIG, "[neat] min_species %d > max_species %d", p->min_species,
                       p->max_species);
    if (p->hidden_act < 0 || p->hidden_act > ACT_LINEAR || p->output_act < 0 ||
        p->output_act > ACT_LINEAR)
        return st_fail(st, ST_CONFIG, "[neat] hidden_act/output_act: unknown activation");
    return 0;
}

NeatPop *neat_pop_alloc(const NeatParams *p, int n_inputs, int n_outputs, Status *st)
{
    if (check_params(p, n_inputs, n_outputs, st))
        return NULL;
    NeatPop *pop = calloc(1, sizeof *pop);
    if (!pop) {
        st_fail(st, ST_NOMEM, "neat: out of memory for the population");
        return NULL;
    }
    pop->p = *p;
    pop->n_inputs = n_inputs;
    pop->n_outputs = n_outputs;
    pop->size = p->population;
    pop->genomes = calloc((size_t)pop->size, sizeof *pop->genomes);
    pop->species_of = calloc((size_t)pop->size, sizeof *pop->species_of);
    genome_init(&pop->best);
    if (!pop->genomes || !pop->species_of ||
        neat_innov_init(&pop->db, n_inputs + n_outputs, 0) < 0) {
        neat_pop_destroy(pop);
        st_fail(st, ST_NOMEM, "neat: out of memory for the population");
        return NULL;
    }
    pop->threshold = p->compat_threshold;
    pop->next_genome_id = 1;
    pop->next_species_id = 1;
    return pop;
}

NeatPop *neat_pop_create(const NeatParams *p, int n_inputs, int n_outputs, uint64_t run_seed,
                         Status *st)
{
    NeatPop *pop = neat_pop_alloc(p, n_inputs, n_outputs, st);
    if (!pop)
        return NULL;
    pop->run_seed = run_seed;
    Rng rng;
    rng_stream(&rng, run_seed, 0, 0, RNG_PURPOSE_INIT_POP);
    for (int i = 0; i < pop->size; i++) {
        if (neat_genome_initial(&pop->genomes[i], p, n_inputs, n_outputs, &pop->db, &rng) < 0)
            goto nomem;
        pop->genomes[i].id = pop->next_genome_id++;
    }
    if (neat_speciate(pop, NULL) < 0)
        goto nomem;
    return pop;
nomem:
    neat_pop_destroy(pop);
    st_fail(st, ST_NOMEM, "neat: out of memory creating the initial population");
    return NULL;
}

void neat_pop_destroy(NeatPop *pop)
{
    if (!pop)
        return;
    if (pop->genomes)
        for (int i = 0; i < pop->size; i++)
            genome_free(&pop->genomes[i]);
    free(pop->genomes);
    free(pop->species_of);
    for (int k = 0; k < pop->n_species; k++)
        genome_free(&pop->species[k].rep);
    free(pop->species);
    neat_innov_free(&pop->db);
    genome_free(&pop->best);
    free(pop);
}

int neat_pop_size(const NeatPop *pop) { return pop->size; }
int neat_pop_generation(const NeatPop *pop) { return pop->generation; }
int neat_pop_n_species(const NeatPop *pop) { return pop->n_species; }
double neat_pop_threshold(const NeatPop *pop) { return pop->threshold; }

const Genome *neat_pop_genome(const NeatPop *pop, int i)
{
    return (i >= 0 && i < pop->size) ? &pop->genomes[i] : NULL;
}

int neat_pop_species_of(const NeatPop *pop, int i)
{
    return (i >= 0 && i < pop->size) ? pop->species_of[i] : -1;
}

const Genome *neat_pop_best_ever(const NeatPop *pop, double *fitness_out)
{
    if (fitness_out)
        *fitness_out = pop->has_best ? pop->best_fitness : 0.0;
    return pop->has_best ? &pop->best : NULL;
}

int neat_pop_advance(NeatPop *pop, const double *fitness, Status *st)
{
    for (int i = 0; i < pop->size; i++)
        if (!isfinite(fitness[i]) || fitness[i] < 0)
            return st_fail(st, ST_INVALID,
                           "neat: fitness of genome %d (id %lld) is %g; expected finite and >= 0", i,
                           (long long)pop->genomes[i].id, fitness[i]);
    int best_i = 0;
    for (int i = 1; i < pop->size; i++)
        if (fitness[i] > fitness[best_i])
            best_i = i;
    if (!pop->has_best || fitness[best_i] > pop->best_fitness) {
        if (genome_copy(&pop->best, &pop->genomes[best_i]) < 0)
            return st_fail(st, ST_NOMEM, "neat: out of memory copying the best genome");
        pop->best_fitness = fitness[best_i];
        pop->has_best = 1;
    }
    Genome *next = calloc((size_t)pop->size, sizeof *next);
    int32_t *hint = malloc((size_t)pop->size * sizeof *hint);
    if (!next || !hint) {
        free(next);
        free(hint);
        return st_fail(st, ST_NOMEM, "neat: out of memory for the next generation");
    }
    /* NEAT 2002: the same structural mutation shares its numbers only
     * within the generation that makes it */
    if (!pop->p.innovations_forever)
        neat_innov_clear(&pop->db);
    Rng rng;
    rng_stream(&rng, pop->run_seed, (uint64_t)pop->generation, 0, RNG_PURPOSE_NEAT);
    int rc = neat_reproduce(pop, fitness, &rng, next, hint);
    for (int i = 0; i < pop->size; i++) {
        genome_free(&pop->genomes[i]);
        pop->genomes[i] = next[i];
    }
    free(next);
    if (rc == 0)
        rc = neat_speciate(pop, hint);
    free(hint);
    if (rc < 0)
        return st_fail(st, ST_NOMEM, "neat: out of memory in generation %d (population unusable)",
                       pop->generation);
    pop->generation++;
    return 0;
}

int neat_genome_random(const NeatParams *p, int n_inputs, int n_outputs, uint64_t seed,
                       int mutations, Genome *out, Status *st)
{
    int rc = check_params(p, n_inputs, n_outputs, st);
    if (rc)
        return rc;
    NeatInnovDb db;
    Rng rng;
    rng_stream(&rng, seed, 0, 0, RNG_PURPOSE_RANDOM_GENOME);
    if (neat_innov_init(&db, n_inputs + n_outputs, 0) < 0)
        return st_fail(st, ST_NOMEM, "neat: out of memory for a random genome");
    rc = neat_genome_initial(out, p, n_inputs, n_outputs, &db, &rng);
    /* structure-heavy mix so K mutations exercise topology: add-link 40 %,
     * add-node 30 %, weights 20 %, remove-link 10 % */
    NeatParams q = *p;
    q.mutation_scheme = NEAT_MUT_ROULETTE;
    q.p_add_link = 0.4;
    q.p_add_node = 0.3;
    q.p_mutate_weights = 0.2;
    q.p_remove_link = 0.1;
    for (int k = 0; k < mutations && rc >= 0; k++)
        rc = neat_mutate(out, &q, &db, &rng);
    neat_innov_free(&db);
    if (rc < 0)
        return st_fail(st, ST_NOMEM, "neat: out of memory for a random genome");
    out->id = 0;
    return 0;
}
