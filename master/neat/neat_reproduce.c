/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_reproduce.c - one generation of NEAT reproduction (MultiNEAT's
 * order, docs/neat.md): species statistics and stagnation, kill-worst,
 * fitness sharing with the young-age boost and old-age penalty, offspring
 * per species, champions copied, parents from the top of each species,
 * crossover (rarely across species) and mutation, no clones. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/config.h"
#include "neat_crossover.h"
#include "neat_genome.h"
#include "neat_internal.h"

#define CLONE_RETRIES 8

typedef struct SpStat {
    int count, champion, start; /* start: offset into the sorted member list */
    double maxfit, shared;      /* shared: sum of members' shared fitness */
    int alive, quota;
} SpStat;

typedef struct Member {
    double f;
    int i;
} Member;

/* fitness descending, then genome order: a total order, so the sort is
 * deterministic whatever qsort's algorithm */
static int by_fitness(const void *x, const void *y)
{
    const Member *a = x, *b = y;
    if (a->f != b->f)
        return a->f > b->f ? -1 : 1;
    return (a->i > b->i) - (a->i < b->i);
}

/* Largest-remainder rounding of the expected offspring, so the population
 * size is exactly constant; ties go to the earlier species. */
static void apportion(SpStat *s, int n_sp, int total, const double *expect)
{
    int given = 0;
    for (int k = 0; k < n_sp; k++) {
        s[k].quota = s[k].alive ? (int)floor(expect[k]) : 0;
        given += s[k].quota;
    }
    while (given < total) {
        int best = -1;
        double best_r = -1;
        for (int k = 0; k < n_sp; k++) {
            if (!s[k].alive)
                continue;
            double r = expect[k] - s[k].quota;
            if (r > best_r) {
                best_r = r;
                best = k;
            }
        }
        s[best].quota++;
        given++;
    }
    while (given > total) { /* floating-point overshoot: take from the largest */
        int big = 0;
        for (int k = 1; k < n_sp; k++)
            if (s[k].quota > s[big].quota)
                big = k;
        s[big].quota--;
        given--;
    }
}

/* Hash of a genome's genes (innovation, ends, flag, weight bits), so
 * siblings are compared in O(1) each and exactly only on a hash match. */
static uint64_t genes_hash(const Genome *g)
{
    uint64_t h = CFG_FNV_OFFSET;
    for (int c = 0; c < g->n_conns; c++) {
        const ConnGene *k = &g->conns[c];
        h = cfg_fnv1a(&k->innov, sizeof k->innov, h);
        h = cfg_fnv1a(&k->weight, sizeof k->weight, h);
        h = cfg_fnv1a(&k->enabled, sizeof k->enabled, h);
    }
    return h;
}

/* No clones: a child within clone_distance of a parent (MultiNEAT), or
 * identical to an earlier sibling of its species. */
static int is_clone(const Genome *c, uint64_t hc, const Genome *a, const Genome *b,
                    const Genome *sib, const uint64_t *sib_hash, int n_sib, const NeatParams *p)
{
    if (neat_compat(c, a, p) < p->clone_distance)
        return 1;
    if (b && neat_compat(c, b, p) < p->clone_distance)
        return 1;
    for (int i = 0; i < n_sib; i++)
        if (sib_hash[i] == hc && neat_compat(c, &sib[i], p) == 0.0)
            return 1;
    return 0;
}

/* One reproduction's working state, shared by its phases below. */
typedef struct Repro {
    NeatPop *pop;
    const NeatParams *p;
    const double *fit;
    Rng *rng;
    int N, S;      /* genomes, species */
    SpStat *s;     /* per species */
    int *sp;       /* species index of each genome */
    int *sorted;   /* genomes by species (s[k].start on), best first within one */
    double *expect; /* offspring expected per species */
    uint64_t *hash; /* genes_hash of each child */
    int kb;        /* species of the generation's best genome */
} Repro;

/* Members, champions and the best genome of the generation; sorted[] by
 * species, and by fitness within a species. 0, or -1 out of memory. */
static int group_members(Repro *r)
{
    const double *fit = r->fit;
    SpStat *s = r->s;
    int N = r->N, S = r->S, *sp = r->sp, *sorted = r->sorted;
    int best_i = 0;
    for (int i = 0; i < N; i++) {
        int k = 0;
        while (r->pop->species[k].id != r->pop->species_of[i])
            k++;
        sp[i] = k;
        if (s[k].count++ == 0 || fit[i] > s[k].maxfit) {
            s[k].maxfit = fit[i];
            s[k].champion = i;
        }
        if (fit[i] > fit[best_i])
            best_i = i;
    }
    r->kb = sp[best_i];
    for (int k = 0, off = 0; k < S; k++) {
        s[k].start = off;
        off += s[k].count;
    }
    int *fill = calloc((size_t)S, sizeof *fill);
    if (!fill)
        return -1;
    for (int i = 0; i < N; i++)
        sorted[s[sp[i]].start + fill[sp[i]]++] = i;
    free(fill);
    Member *m = malloc((size_t)N * sizeof *m);
    if (!m)
        return -1;
    for (int j = 0; j < N; j++)
        m[j] = (Member){fit[sorted[j]], sorted[j]};
    for (int k = 0; k < S; k++)
        qsort(m + s[k].start, (size_t)s[k].count, sizeof *m, by_fitness);
    for (int j = 0; j < N; j++)
        sorted[j] = m[j].i;
    free(m);
    return 0;
}

/* Stagnation and removal: stagnant species get no offspring (with
 * selection = fitness), and every kill_worst_every generations the
 * weakest grown-up species goes; the best species is exempt from both. */
static void judge_species(Repro *r)
{
    const NeatParams *p = r->p;
    NeatPop *pop = r->pop;
    SpStat *s = r->s;
    int S = r->S, kb = r->kb;
    for (int k = 0; k < S; k++) {
        NeatSpecies *q = &pop->species[k];
        if (q->best_fitness < 0 || s[k].maxfit > q->best_fitness + p->stagnation_delta) {
            q->best_fitness = s[k].maxfit;
            q->stagnation = 0;
        } else {
            q->stagnation++;
        }
        /* a score relative to its generation (nsga2's ranks, novelty
           against a growing archive) has no history to improve on: its
           best would end every species but the best one dropoff_age
           generations after it peaked */
        s[k].alive = k == kb || p->dropoff_age == 0 || q->stagnation <= p->dropoff_age ||
                     p->selection != NEAT_SELECT_FITNESS;
    }
    if (p->kill_worst_every > 0 && (pop->generation + 1) % p->kill_worst_every == 0) {
        int worst = -1;
        for (int k = 0; k < S; k++)
            if (s[k].alive && k != kb && pop->species[k].age >= p->young_age &&
                (worst < 0 || s[k].maxfit <= s[worst].maxfit))
                worst = k;
        if (worst >= 0)
            s[worst].alive = 0;
    }
}

/* Fitness sharing: f / |species|, x young_boost while young, x
 * old_penalty when old; offspring in proportion to the species' sum, the
 * best genome's species always continuing. */
static void share_offspring(Repro *r)
{
    const NeatParams *p = r->p;
    const NeatPop *pop = r->pop;
    SpStat *s = r->s;
    int N = r->N, S = r->S, kb = r->kb;
    double total = 0;
    int alive_members = 0;
    for (int k = 0; k < S; k++) {
        if (!s[k].alive)
            continue;
        double mult = 1.0;
        if (pop->species[k].age < p->young_age)
            mult *= p->young_boost;
        if (pop->species[k].age > p->old_age)
            mult *= p->old_penalty;
        for (int m = 0; m < s[k].count; m++)
            s[k].shared += r->fit[r->sorted[s[k].start + m]] * mult / s[k].count;
        total += s[k].shared;
        alive_members += s[k].count;
    }
    for (int k = 0; k < S; k++)
        r->expect[k] = !s[k].alive ? 0.0
                       : total > 0 ? s[k].shared / total * N
                                   : (double)s[k].count / alive_members * N;
    apportion(s, S, N, r->expect);
    if (s[kb].quota == 0) {
        int big = 0;
        for (int k = 1; k < S; k++)
            if (s[k].quota > s[big].quota)
                big = k;
        s[big].quota--;
        s[kb].quota++;
    }
}

/* Parents of one child of species k: mom from the top `pool` members
 * (mem), and with crossover_rate a dad, rarely (interspecies_rate) from
 * the top of another species, else another of the pool; *dad = NULL for
 * none. */
static void pick_parents(Repro *r, int k, const int *mem, int pool, const Genome **mom, double *fmom,
                         const Genome **dad, double *fdad)
{
    const NeatParams *p = r->p;
    const NeatPop *pop = r->pop;
    int m = (int)rng_below(r->rng, pool);
    *mom = &pop->genomes[mem[m]];
    *fmom = r->fit[mem[m]];
    *dad = NULL;
    *fdad = 0;
    if (!rng_chance(r->rng, p->crossover_rate))
        return;
    if (r->S > 1 && rng_chance(r->rng, p->interspecies_rate)) {
        int o = (int)rng_below(r->rng, r->S - 1);
        o += o >= k;
        int op = (int)floor(p->survival_rate * r->s[o].count + 1.0) + 1;
        op = op > r->s[o].count ? r->s[o].count : op;
        int d = r->sorted[r->s[o].start + rng_below(r->rng, op)];
        *dad = &pop->genomes[d];
        *fdad = r->fit[d];
    } else if (pool > 1) {
        int d = (int)rng_below(r->rng, pool - 1);
        d += d >= m;
        *dad = &pop->genomes[mem[d]];
        *fdad = r->fit[mem[d]];
    }
}

/* The offspring of species k into next[*pos ..]: the champion copied
 * when the species is big enough, then children of crossover and
 * mutation, none a clone of a parent or an earlier sibling. 0, or -1 out
 * of memory. */
static int breed_species(Repro *r, int k, Genome *next, int32_t *hint, int *pos)
{
    const NeatParams *p = r->p;
    NeatPop *pop = r->pop;
    const SpStat *s = r->s;
    uint64_t *hash = r->hash;
    int n = s[k].count, made = 0, first = *pos;
    const int *mem = r->sorted + s[k].start;
    if (genome_copy(&pop->species[k].rep, &pop->genomes[mem[0]]) < 0)
        return -1;
    for (int j = *pos; j < *pos + s[k].quota; j++)
        hint[j] = pop->species[k].id;
    if (s[k].quota >= p->elite_min_size) {
        if (genome_copy(&next[*pos], &pop->genomes[mem[0]]) < 0)
            return -1;
        hash[*pos] = genes_hash(&next[*pos]);
        next[(*pos)++].id = pop->next_genome_id++;
        made++;
    }
    int pool = (int)floor(p->survival_rate * n + 1.0) + 1;
    if (pool > n)
        pool = n;
    while (made < s[k].quota) {
        Genome *c = &next[*pos];
        const Genome *mom, *dad;
        double fmom, fdad;
        pick_parents(r, k, mem, pool, &mom, &fmom, &dad, &fdad);
        if (dad) {
            if (neat_crossover(mom, fmom, dad, fdad, p, r->rng, c) < 0)
                return -1;
        } else if (genome_copy(c, mom) < 0) {
            return -1;
        }
        if ((!dad || rng_chance(r->rng, p->mutate_after_crossover)) && neat_mutate(c, p, &pop->db, r->rng) < 0)
            return -1;
        for (int t = 0;; t++) {
            hash[*pos] = genes_hash(c);
            if (t == CLONE_RETRIES ||
                !is_clone(c, hash[*pos], mom, dad, next + first, hash + first, *pos - first, p))
                break;
            if (neat_mutate(c, p, &pop->db, r->rng) < 0)
                return -1;
        }
        c->id = pop->next_genome_id++;
        (*pos)++;
        made++;
    }
    return 0;
}

int neat_reproduce(NeatPop *pop, const double *fit, Rng *rng, Genome *next, int32_t *hint)
{
    Repro r = {.pop = pop, .p = &pop->p, .fit = fit, .rng = rng, .N = pop->size, .S = pop->n_species};
    int rc = -1;
    r.s = calloc((size_t)r.S, sizeof *r.s);
    r.sp = malloc((size_t)r.N * sizeof *r.sp);
    r.sorted = malloc((size_t)r.N * sizeof *r.sorted);
    r.expect = malloc((size_t)r.S * sizeof *r.expect);
    r.hash = malloc((size_t)r.N * sizeof *r.hash);
    if (!r.s || !r.sp || !r.sorted || !r.expect || !r.hash || group_members(&r) != 0)
        goto out;
    judge_species(&r);
    share_offspring(&r);
    int pos = 0;
    for (int k = 0; k < r.S; k++)
        if (r.s[k].quota > 0 && breed_species(&r, k, next, hint, &pos) != 0)
            goto out;
    /* species without offspring are gone; the rest grow one generation older */
    for (int k = r.S - 1; k >= 0; k--) {
        if (r.s[k].quota == 0)
            neat_species_remove(pop, k);
        else
            pop->species[k].age++;
    }
    rc = 0;
out:
    free(r.s);
    free(r.sp);
    free(r.sorted);
    free(r.expect);
    free(r.hash);
    return rc;
}
