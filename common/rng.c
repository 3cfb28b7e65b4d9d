/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "rng.h"

#include <math.h>

uint64_t rng_splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

void rng_seed(Rng *r, uint64_t seed)
{
    uint64_t sm = seed;
    for (int i = 0; i < 4; i++)
        r->s[i] = rng_splitmix64(&sm);
}

void rng_stream(Rng *r, uint64_t run_seed, uint64_t generation, uint64_t genome_id,
                uint64_t purpose)
{
    /* Fold the tuple through splitmix64 one component at a time: each
     * component passes a full avalanche before the next is added, so
     * tuples that differ in any component give unrelated seeds. */
    uint64_t h = run_seed;
    uint64_t parts[3] = {generation, genome_id, purpose};
    uint64_t acc = rng_splitmix64(&h);
    for (int i = 0; i < 3; i++) {
        uint64_t x = acc ^ parts[i];
        acc = rng_splitmix64(&x);
    }
    rng_seed(r, acc);
}

static inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t rng_next(Rng *r)
{
    uint64_t *s = r->s;
    const uint64_t result = rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

double rng_uniform(Rng *r) { return (double)(rng_next(r) >> 11) * 0x1.0p-53; }

double rng_range(Rng *r, double lo, double hi) { return lo + (hi - lo) * rng_uniform(r); }

int64_t rng_below(Rng *r, int64_t n)
{
    if (n <= 0)
        return 0;
    uint64_t un = (uint64_t)n;
    /* Rejection: draw from the largest multiple of n below 2^64. */
    uint64_t limit = UINT64_MAX - UINT64_MAX % un;
    uint64_t x;
    do
        x = rng_next(r);
    while (x >= limit);
    return (int64_t)(x % un);
}

int rng_chance(Rng *r, double p) { return rng_uniform(r) < p; }

double rng_normal(Rng *r)
{
    double u1 = rng_uniform(r);
    double u2 = rng_uniform(r);
    if (u1 < 1e-300)
        u1 = 1e-300;
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}
