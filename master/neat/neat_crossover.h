/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_crossover.h - crossover aligned by innovation number, and the
 * compatibility distance (both walk two innovation-sorted gene lists). */
#ifndef MM_NEAT_CROSSOVER_H
#define MM_NEAT_CROSSOVER_H

#include "common/rng.h"
#include "neat.h"

/* child = crossover of a (fitness fa) and b (fitness fb). The fitter
 * parent (on a tie: the one with fewer genes, then a) gives its nodes and
 * its disjoint and excess genes; matching genes take the weight of a
 * random parent (multipoint, P = multipoint_rate per child) or the mean of
 * both; a matching gene disabled in either parent stays disabled with P =
 * disabled_inherit. If the child's enabled links close a cycle (possible
 * when a gene disabled in the fitter parent is re-enabled), every gene
 * takes the fitter parent's enabled flag, which is acyclic. child->id = 0.
 * Returns 0 or -1 on allocation failure. */
int neat_crossover(const Genome *a, double fa, const Genome *b, double fb, const NeatParams *p,
                   Rng *rng, Genome *child);

/* Compatibility distance c_excess E / N + c_disjoint D / N + c_weight W,
 * E excess and D disjoint gene counts, W mean |weight difference| over
 * matching genes (0 when none), N per compat_norm. Cannot fail. */
double neat_compat(const Genome *a, const Genome *b, const NeatParams *p);

#endif
