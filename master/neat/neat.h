/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat.h - the NEAT engine's face (Stanley & Miikkulainen 2002, as the
 * MultiNEAT library the paper used behaves; docs/neat.md).
 *
 * A NeatPop owns a population of Genomes (common/genome.h), its species,
 * the run's innovation database and its counters. The master creates it
 * from (params, seed), evaluates genomes 0..size-1, hands the fitness back
 * in genome order with neat_pop_advance(), and repeats. Everything NEAT
 * draws comes from rng_stream(run_seed, generation, 0, RNG_PURPOSE_NEAT)
 * (initial weights from RNG_PURPOSE_INIT_POP), so a run is a pure function
 * of (params, seed, fitness values) and the (seed, generation) pair is the
 * whole RNG state.
 *
 * Not collective, not thread-safe; the master alone calls it. Failures
 * (bad params, allocation, inconsistent bundle, bad fitness) return a
 * nonzero StatusCode with one line in st. */
#ifndef MM_NEAT_H
#define MM_NEAT_H

#include <stdint.h>

#include "common/bundle.h"
#include "common/config.h"
#include "common/genome.h"
#include "common/status.h"

/* How offspring are mutated. */
typedef enum NeatMutationScheme {
    NEAT_MUT_ROULETTE = 0,   /* MultiNEAT: one mutation per mutated child, picked
                                by roulette over the four probabilities */
    NEAT_MUT_INDEPENDENT = 1, /* each mutation applied with its own probability
                                 (structure, then weights) */
    NEAT_MUT_NEAT2002 = 2     /* NEAT 2002's code: add node with p_add_node, else
                                 add link with p_add_link, else remove link with
                                 p_remove_link, else weights with p_mutate_weights;
                                 a structural change leaves the weights alone */
} NeatMutationScheme;

/* Distribution of weight perturbations and random weights. */
typedef enum NeatWeightDist {
    NEAT_WDIST_TRIANGULAR = 0, /* power (u1 - u2) on [-power, power] (MultiNEAT) */
    NEAT_WDIST_UNIFORM = 1     /* power (2 u - 1), uniform on [-power, power] (NEAT 2002) */
} NeatWeightDist;

/* Genome-size normalisation N of the compatibility distance. */
typedef enum NeatCompatNorm {
    NEAT_NORM_NONE = 0,    /* N = 1 (MultiNEAT) */
    NEAT_NORM_LARGER = 1,  /* N = genes of the larger genome */
    NEAT_NORM_NEAT2002 = 2 /* N = larger genome's genes, or 1 below 20 genes */
} NeatCompatNorm;

/* What NEAT's reproduction reads as each genome's fitness
 * (master/neat/neat_select.h computes the other two). */
typedef enum NeatSelection {
    NEAT_SELECT_FITNESS = 0, /* the evaluation's fitness (the paper's sqrt(dL dA)) */
    NEAT_SELECT_NSGA2 = 1,   /* rank by Pareto front and crowding over the stage distances
                                (Deb et al. 2002) */
    NEAT_SELECT_NOVELTY = 2  /* novelty of the behaviour (Lehman & Stanley 2011) */
} NeatSelection;

/* The [neat] section (master/neat/neat_config.c holds the table: units,
 * bounds, defaults and which values are the paper's / MultiNEAT's). */
typedef struct NeatParams {
    /* population and phenotype */
    int population;          /* genomes per generation */
    int init_hidden;         /* hidden nodes of the initial layer (0: inputs -> outputs) */
    double init_weight;      /* initial weights uniform in [-init_weight, init_weight] */
    int hidden_act;          /* Activation of hidden nodes */
    int output_act;          /* Activation of output nodes */
    double act_slope;        /* slope of the (signed) sigmoid, for the phenotype */
    /* reproduction */
    double survival_rate;        /* fraction of each species allowed to parent */
    double crossover_rate;       /* P(child by crossover) */
    double mutate_after_crossover; /* P(mutating a crossover child) (MultiNEAT OverallMutationRate) */
    double interspecies_rate;    /* P(the second parent from another species) */
    double multipoint_rate;      /* P(multipoint rather than averaging crossover) */
    double disabled_inherit;     /* P(a gene disabled in either parent stays disabled) */
    int elite_min_size;          /* a species' champion is copied unchanged when it gets >= this many offspring */
    double clone_distance;       /* a child closer than this to a parent (or identical to a sibling) is mutated again */
    /* mutation */
    int mutation_scheme;         /* NeatMutationScheme */
    double p_mutate_weights;
    double p_add_node;
    double p_add_link;
    double p_remove_link;
    int link_tries;              /* attempts to find a legal new link */
    int split_bias;              /* may links from the bias be split */
    int split_keeps_disabled;    /* add-node disables (1) or deletes (0) the split link */
    int split_old_first;         /* NEAT 2002's code: genomes under 15 genes split the oldest
                                    eligible link first (each later one with P 0.3), not a
                                    uniformly chosen one */
    int link_reenable;           /* add-link may re-enable a disabled gene (1) or counts it as
                                    existing (0, NEAT 2002's code) */
    double weight_severe;        /* P(a weight mutation replaces every weight) */
    double weight_rate;          /* per-gene P(mutated) in a non-severe weight mutation */
    double weight_replace_rate;  /* per mutated gene, P(replace rather than perturb) */
    double weight_perturb_power; /* perturbation = power * (u1 - u2) */
    double weight_replace_power; /* replacement = power * (u1 - u2) (also new links) */
    int weight_dist;             /* NeatWeightDist of perturbations, replacements, new links */
    double new_link_power;       /* new-link weight power (< 0: weight_replace_power) */
    double max_weight;           /* weights clamped to [-max_weight, max_weight] */
    /* speciation */
    int innovations_forever;     /* keep innovation records for the whole run (MultiNEAT), or
                                    clear them every generation (NEAT 2002) */
    double c_excess, c_disjoint, c_weight;
    int compat_norm;             /* NeatCompatNorm */
    double compat_threshold;     /* initial threshold */
    int dynamic_compat;          /* adjust the threshold to keep min..max species */
    double compat_min;           /* threshold floor */
    double compat_change;        /* threshold step */
    int species_parent_first;    /* a child joins its parent's species when compatible (1), or
                                    the first compatible species in creation order (0, NEAT
                                    2002's code) */
    int compat_retries;          /* re-speciations per generation to get back within bounds (0: one step per generation, MultiNEAT) */
    int min_species, max_species;
    int young_age;               /* species younger than this (generations) get young_boost */
    double young_boost;
    int old_age;                 /* species older than this get old_penalty */
    double old_penalty;
    int dropoff_age;             /* generations without improvement before a species gets no offspring (0: never) */
    double stagnation_delta;     /* improvement needed to reset stagnation */
    int kill_worst_every;        /* remove the worst non-best species every N generations (0: never) */
    /* selection */
    int selection;               /* NeatSelection; not fitness: stagnation (dropoff_age) is not
                                    applied, the score being relative to its generation */
    int novelty_k;               /* nearest neighbours of the sparseness */
    double novelty_threshold;    /* L: initial archive threshold rho_min */
    int novelty_stall;           /* generations without an addition before rho_min x 0.95 */
    int novelty_add_max;         /* more additions than this in a generation: rho_min x 1.2 */
} NeatParams;

extern const CfgKey neat_cfg_keys[];
extern const int neat_cfg_n_keys;

/* Writes the table's defaults into p. Returns 0 (or ST_CONFIG on a table
 * bug). */
int neat_params_default(NeatParams *p, Status *st);

typedef struct NeatPop NeatPop;

/* Initial population: fully connected through one hidden layer of
 * p->init_hidden nodes (directly inputs -> outputs when 0), random weights
 * (the paper). Input 0 is the bias. Speciated on creation. NULL on failure. */
NeatPop *neat_pop_create(const NeatParams *p, int n_inputs, int n_outputs, uint64_t run_seed,
                         Status *st);
/* Accepts NULL. */
void neat_pop_destroy(NeatPop *pop);
int neat_pop_size(const NeatPop *pop);
/* 0 for the initial population, +1 per advance. */
int neat_pop_generation(const NeatPop *pop);
/* Genome i of the current generation, stable order i = 0..size-1; ids are
 * unique within the run. Owned by pop, valid until the next advance. */
const Genome *neat_pop_genome(const NeatPop *pop, int i);
/* fitness[i] >= 0 (finite) of genome i, in genome order: update best-ever
 * and species statistics, share fitness, reproduce, speciate the new
 * generation. Returns 0; ST_INVALID for bad fitness (population
 * unchanged); ST_NOMEM (population unusable: destroy it). */
int neat_pop_advance(NeatPop *pop, const double *fitness, Status *st);
int neat_pop_n_species(const NeatPop *pop);
/* Best genome ever given to advance (NULL before the first advance) and its
 * fitness. Owned by pop. */
const Genome *neat_pop_best_ever(const NeatPop *pop, double *fitness_out);
/* Species id of genome i (after the last speciation, i.e. of the current
 * generation). */
int neat_pop_species_of(const NeatPop *pop, int i);
/* Current compatibility threshold (diagnostics). */
double neat_pop_threshold(const NeatPop *pop);

/* Whole state (genomes as flat node/conn tables + offsets, species,
 * innovation db, RNG seed, counters, best-ever) as named flat arrays; the
 * checkpoint writer stores each as an HDF5 dataset. import(export(pop))
 * produces exactly the same next generation. out must be empty
 * (bundle_init). */
int neat_pop_export(const NeatPop *pop, Bundle *out, Status *st);
/* Refuses inconsistent bundles (and a population size other than
 * p->population) with one line; NULL then. */
NeatPop *neat_pop_import(const NeatParams *p, const Bundle *in, Status *st);

/* For `metamorph eval --random SEED --mutations K` and robustness tests: an
 * initial genome (as neat_pop_create makes) with weights from
 * rng_stream(seed, 0, 0, RNG_PURPOSE_RANDOM_GENOME), then K mutations
 * (add node, add link, remove link, weights) with a private innovation
 * table. out is overwritten (genome_init'ed or a previous genome). */
int neat_genome_random(const NeatParams *p, int n_inputs, int n_outputs, uint64_t seed,
                       int mutations, Genome *out, Status *st);

#endif
