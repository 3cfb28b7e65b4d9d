/* SPDX-License-Identifier: GPL-3.0-or-later */
/* rng.h - the one random generator: xoshiro256** (Blackman & Vigna 2018),
 * seeded through splitmix64.
 *
 * Every consumer owns an Rng passed in explicitly; there is no global
 * state and no rand(). Independent streams are derived from
 * (run seed, generation, genome id, purpose) by rng_stream(), which is a
 * pure function of its arguments, so a stream never depends on the order
 * in which streams are created or on which rank creates it. */
#ifndef MM_RNG_H
#define MM_RNG_H

#include <stdint.h>

typedef struct Rng {
    uint64_t s[4];
} Rng;

/* What a stream is for; part of the stream's identity. */
typedef enum RngPurpose {
    RNG_PURPOSE_NEAT = 1,          /* the master's NEAT generator */
    RNG_PURPOSE_INIT_POP = 2,      /* initial population weights */
    RNG_PURPOSE_EVAL = 3,          /* anything an evaluation draws */
    RNG_PURPOSE_RANDOM_GENOME = 4, /* `eval --random SEED` */
    RNG_PURPOSE_BENCH = 5,         /* benchmarks' synthetic inputs */
    RNG_PURPOSE_TEST = 6           /* tests */
} RngPurpose;

/* splitmix64 step: advances *state and returns the next output. */
uint64_t rng_splitmix64(uint64_t *state);

/* Seeds r from one 64-bit value (four splitmix64 outputs). Cannot fail. */
void rng_seed(Rng *r, uint64_t seed);

/* Seeds r as the stream (run_seed, generation, genome_id, purpose).
 * Distinct tuples give statistically independent streams. Cannot fail. */
void rng_stream(Rng *r, uint64_t run_seed, uint64_t generation, uint64_t genome_id,
                uint64_t purpose);

/* Next raw 64-bit output. */
uint64_t rng_next(Rng *r);
/* Uniform double in [0, 1) with 53 random bits. */
double rng_uniform(Rng *r);
/* Uniform double in [lo, hi). */
double rng_range(Rng *r, double lo, double hi);
/* Uniform integer in [0, n) without modulo bias; n must be > 0 (returns 0
 * for n <= 0). */
int64_t rng_below(Rng *r, int64_t n);
/* True with probability p. */
int rng_chance(Rng *r, double p);
/* Standard normal (Box-Muller, no cached spare: a draw is 2 outputs). */
double rng_normal(Rng *r);

#endif
