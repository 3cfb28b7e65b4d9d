/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_genome.h - NEAT's operators on one genome: the initial topology and
 * the four mutations. Every draw comes from the Rng passed in; every
 * structural change takes its numbers from the innovation db passed in.
 * Genomes stay acyclic over enabled links (cycle-closing links are never
 * added), conns stay sorted by innovation, no (in, out) pair twice,
 * weights stay within [-max_weight, max_weight]. */
#ifndef MM_NEAT_GENOME_H
#define MM_NEAT_GENOME_H

#include "common/rng.h"
#include "neat.h"
#include "neat_innov.h"

/* g = inputs (0 = bias) -> init_hidden hidden -> outputs, fully connected
 * (inputs -> outputs when init_hidden is 0), weights uniform in
 * [-init_weight, init_weight]. Numbers from db (the same topology gets the
 * same numbers). Returns 0 or -1 on allocation failure. */
int neat_genome_initial(Genome *g, const NeatParams *p, int n_inputs, int n_outputs,
                        NeatInnovDb *db, Rng *rng);

/* Each returns 1 when g changed, 0 when no legal change exists (g
 * untouched), -1 on allocation failure. */
int neat_mutate_add_node(Genome *g, const NeatParams *p, NeatInnovDb *db, Rng *rng);
int neat_mutate_add_link(Genome *g, const NeatParams *p, NeatInnovDb *db, Rng *rng);
int neat_mutate_remove_link(Genome *g, Rng *rng);
int neat_mutate_weights(Genome *g, const NeatParams *p, Rng *rng);

/* One mutation step of the configured scheme (roulette: one operator, a
 * structural one that finds nothing legal falling back to weights;
 * independent: each with its own probability, structure first; neat2002:
 * the first structural operator that fires, else weights). Returns the number of
 * operators applied (>= 0) or -1 on allocation failure. */
int neat_mutate(Genome *g, const NeatParams *p, NeatInnovDb *db, Rng *rng);

/* A random weight power * (u1 - u2) (triangular on [-power, power]). */
double neat_random_weight(Rng *rng, double power);
/* A random weight of p->weight_dist on [-power, power]. Cannot fail. */
double neat_weight_draw(const NeatParams *p, Rng *rng, double power);

#endif
