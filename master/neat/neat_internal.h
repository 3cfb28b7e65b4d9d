/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_internal.h - the NeatPop layout shared by the engine's files
 * (population, species, reproduction, serialisation). Not for callers:
 * they see neat.h only. */
#ifndef MM_NEAT_INTERNAL_H
#define MM_NEAT_INTERNAL_H

#include "common/rng.h"
#include "neat.h"
#include "neat_innov.h"

#define NEAT_FORMAT_VERSION 1

typedef struct NeatSpecies {
    int32_t id;
    int32_t age;         /* generations completed since it appeared */
    int32_t stagnation;  /* generations without improvement of best_fitness */
    double best_fitness; /* best member fitness ever; -1 before the first */
    Genome rep;          /* representative: its founder, then its champion of
                            the last evaluated generation */
} NeatSpecies;

struct NeatPop {
    NeatParams p;
    int n_inputs, n_outputs;
    uint64_t run_seed;
    int generation;
    int size;
    Genome *genomes;     /* [size], the current generation */
    int32_t *species_of; /* [size], species id of each genome */
    int n_species, cap_species;
    NeatSpecies *species; /* in order of creation (ascending id) */
    NeatInnovDb db;
    int64_t next_genome_id;
    int32_t next_species_id;
    double threshold;
    int has_best;
    double best_fitness;
    Genome best;
};

/* Assigns every genome to its parent's species (hint[i], a species id;
 * hint may be NULL; ignored without species_parent_first) when that
 * representative is closer than the threshold, else to the first species
 * (in order) that is, else to a new species founded by it;
 * with dynamic_compat, steps the threshold and re-speciates (up to
 * compat_retries times) while the count is outside min..max species, the
 * last step carrying over to the next generation. Empty species are
 * removed. 0 or -1 on allocation failure. neat_species.c */
int neat_speciate(NeatPop *pop, const int32_t *hint);

/* Frees species k's representative and removes it from the array. */
void neat_species_remove(NeatPop *pop, int k);

/* Builds the next generation from the current one and its fitness into
 * next[0..size) (each genome_init'ed by the caller) and the species id of
 * each child's first parent into hint[0..size), updating species
 * statistics (age, stagnation, representative = champion) and removing
 * species that get no offspring. 0 or -1 on allocation failure.
 * neat_reproduce.c */
int neat_reproduce(NeatPop *pop, const double *fitness, Rng *rng, Genome *next, int32_t *hint);

/* Allocates an empty population shell with params, counters zeroed. */
NeatPop *neat_pop_alloc(const NeatParams *p, int n_inputs, int n_outputs, Status *st);

#endif
