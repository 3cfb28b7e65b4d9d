/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_io.c - the whole NEAT state as named flat arrays (common/bundle.h)
 * and back, with every consistency check an untrusted file needs.
 *
 * Arrays (all genomes in one table: the population 0..size-1, then one
 * representative per species, then the best-ever genome when present):
 *   meta            I64 [version, n_inputs, n_outputs, generation, size,
 *                        n_species, has_best, next_genome_id,
 *                        next_species_id, next_node, next_innov]
 *   run_seed        U64 [1]   (with generation, the whole RNG state: the
 *                              NEAT stream is rng_stream(seed, generation))
 *   threshold       F64 [1];  best_fitness F64 [1]
 *   genome/id, genome/node_offset, genome/conn_offset       I64
 *   node/id I64, node/kind U8, node/act U8
 *   conn/innov, conn/in, conn/out I64, conn/weight F64, conn/enabled U8
 *   population/species I64 [size]
 *   species/id, species/age, species/stagnation I64, species/best_fitness F64
 *   innov/kind U8, innov/a, innov/b, innov/value I64 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/record.h"
#include "common/schema.h"
#include "neat_internal.h"

enum { M_VERSION, M_NIN, M_NOUT, M_GEN, M_SIZE, M_NSP, M_HASBEST, M_NEXTG, M_NEXTS, M_NEXTN,
       M_NEXTI, M_COUNT };

#define PUT(name, type, ptr, n)                                                                   \
    do {                                                                                          \
        if (bundle_put(out, name, type, ptr, n) < 0)                                              \
            goto fail;                                                                            \
    } while (0)

/* The genomes of the table, in order: the population, one representative
 * per species, the best-ever genome when present. NULL out of memory. */
static const Genome **table_genomes(const NeatPop *pop, int ng)
{
    const Genome **gs = malloc((size_t)ng * sizeof *gs);
    if (!gs)
        return NULL;
    for (int i = 0; i < pop->size; i++)
        gs[i] = &pop->genomes[i];
    for (int k = 0; k < pop->n_species; k++)
        gs[pop->size + k] = &pop->species[k].rep;
    if (pop->has_best)
        gs[ng - 1] = &pop->best;
    return gs;
}

/* meta, run_seed, threshold, best_fitness, then the genome tables
 * (common/record). 0, or -1 when the bundle refuses an array. */
static int put_counters_and_tables(const NeatPop *pop, const Genome **gs, int ng, Bundle *out,
                                   Status *st)
{
    int64_t meta[M_COUNT] = {NEAT_FORMAT_VERSION, pop->n_inputs, pop->n_outputs, pop->generation,
                             pop->size, pop->n_species, pop->has_best, pop->next_genome_id,
                             pop->next_species_id, pop->db.next_node, pop->db.next_innov};
    PUT(SCHEMA_NEAT_META, BUNDLE_I64, meta, M_COUNT);
    PUT(SCHEMA_NEAT_RUN_SEED, BUNDLE_U64, &pop->run_seed, 1);
    PUT(SCHEMA_NEAT_THRESHOLD, BUNDLE_F64, &pop->threshold, 1);
    double bf = pop->has_best ? pop->best_fitness : 0.0;
    PUT(SCHEMA_NEAT_BEST_FITNESS, BUNDLE_F64, &bf, 1);
    return record_genomes_put(out, &record_genome_names_neat, "", gs, ng, st) ? -1 : 0;
fail:
    return -1;
}

/* population/species, the species/ and innov/ arrays. 0, or -1 out of memory or
 * when the bundle refuses an array. */
static int put_species_and_innovations(const NeatPop *pop, Bundle *out)
{
    int rc = -1;
    size_t big = (size_t)(pop->size > pop->db.n ? pop->size : pop->db.n) + 1;
    int64_t *tmp = malloc(big * 8);
    double *tmpf = malloc(big * 8);
    if (!tmp || !tmpf)
        goto fail;
    for (int i = 0; i < pop->size; i++)
        tmp[i] = pop->species_of[i];
    PUT(SCHEMA_NEAT_POP_SPECIES, BUNDLE_I64, tmp, (size_t)pop->size);
    size_t ns = (size_t)pop->n_species;
#define SPECIES_I64(name, field)                                                                  \
    for (int k = 0; k < pop->n_species; k++)                                                      \
        tmp[k] = pop->species[k].field;                                                           \
    PUT(name, BUNDLE_I64, tmp, ns);
    SPECIES_I64(SCHEMA_NEAT_SPECIES_ID, id)
    SPECIES_I64(SCHEMA_NEAT_SPECIES_AGE, age)
    SPECIES_I64(SCHEMA_NEAT_SPECIES_STAGNATION, stagnation)
#undef SPECIES_I64
    for (int k = 0; k < pop->n_species; k++)
        tmpf[k] = pop->species[k].best_fitness;
    PUT(SCHEMA_NEAT_SPECIES_BEST_FITNESS, BUNDLE_F64, tmpf, ns);
    size_t ni = (size_t)pop->db.n;
    PUT(SCHEMA_NEAT_INNOV_KIND, BUNDLE_U8, pop->db.kind, ni);
    for (size_t r = 0; r < ni; r++)
        tmp[r] = pop->db.a[r];
    PUT(SCHEMA_NEAT_INNOV_A, BUNDLE_I64, tmp, ni);
    for (size_t r = 0; r < ni; r++)
        tmp[r] = pop->db.b[r];
    PUT(SCHEMA_NEAT_INNOV_B, BUNDLE_I64, tmp, ni);
    PUT(SCHEMA_NEAT_INNOV_VALUE, BUNDLE_I64, pop->db.value, ni);
    rc = 0;
fail:
    free(tmp);
    free(tmpf);
    return rc;
}
#undef PUT

int neat_pop_export(const NeatPop *pop, Bundle *out, Status *st)
{
    int ng = pop->size + pop->n_species + (pop->has_best ? 1 : 0);
    const Genome **gs = table_genomes(pop, ng);
    int rc = !gs || put_counters_and_tables(pop, gs, ng, out, st) ||
             put_species_and_innovations(pop, out);
    free(gs);
    if (rc)
        return st_fail(st, ST_NOMEM, "neat export: out of memory or bundle full (%d arrays)", out->count);
    return 0;
}

/* ---- import ---- */

typedef struct In {
    const Bundle *b;
    Status *st;
    int bad;
} In;

static const void *get(In *in, const char *name, BundleType type, size_t n)
{
    if (in->bad)
        return NULL;
    const BundleArray *a = bundle_get(in->b, name, type);
    if (!a) {
        in->bad = st_fail(in->st, ST_FORMAT, "neat import: dataset '%s' missing or of another type",
                          name);
        return NULL;
    }
    if (a->n != n) {
        in->bad = st_fail(in->st, ST_FORMAT, "neat import: dataset '%s' has %zu elements, expected %zu",
                          name, a->n, n);
        return NULL;
    }
    static const char empty[8];
    return a->data ? a->data : empty;
}

static size_t count_of(const Bundle *b, const char *name, BundleType type)
{
    const BundleArray *a = bundle_get(b, name, type);
    return a ? a->n : 0;
}

/* The import's view of the arrays (borrowed from the bundle; NULL until
 * read_view succeeds). */
typedef struct View {
    int ng;                /* genomes in the table */
    size_t ni;             /* innovation records */
    const uint64_t *seed;
    const double *thr, *bf;
    RecordGenomes t; /* the genome tables, checked by common/record */
    const int64_t *gid;
    const int64_t *psp, *sid, *sage, *sstag;
    const double *sbest;
    const uint8_t *ikind;
    const int64_t *ia, *ib, *ival;
} View;

/* Genome gi of the table into g, checked by genome_validate (through
 * common/record) and against this population: its input and output
 * counts, input and output ids equal to their places, weights within the
 * clamp. */
static int load_genome(In *in, Genome *g, int gi, int n_in, int n_out, const View *v, double max_weight)
{
    if (record_genome_get(&v->t, (size_t)gi, g, in->st))
        return in->bad = in->st && in->st->code ? in->st->code : ST_FORMAT;
    const char *bad = NULL;
    if (g->n_inputs != n_in || g->n_outputs != n_out)
        bad = "has another number of inputs or outputs than the population";
    for (int j = 0; !bad && j < n_in + n_out; j++)
        if (g->nodes[j].id != j)
            bad = "has an input or output whose id is not its place";
    for (int c = 0; !bad && c < g->n_conns; c++)
        if (fabs(g->conns[c].weight) > max_weight)
            bad = "has a weight beyond [neat] max_weight";
    if (bad)
        return in->bad = st_fail(in->st, ST_FORMAT, "neat import: genome %d (id %lld) %s", gi,
                                 (long long)g->id, bad);
    return 0;
}

/* The format version, the population size the config asks for, and
 * counters that fit together. 0, or -1 with st set. */
static int check_meta(const NeatParams *p, const int64_t *meta, Status *st)
{
    if (meta[M_VERSION] != NEAT_FORMAT_VERSION) {
        st_fail(st, ST_FORMAT, "neat import: format version %lld, expected %d",
                (long long)meta[M_VERSION], NEAT_FORMAT_VERSION);
        return -1;
    }
    if (meta[M_SIZE] != p->population) {
        st_fail(st, ST_REFUSED, "neat import: the state holds %lld genomes but [neat] population is %d",
                (long long)meta[M_SIZE], p->population);
        return -1;
    }
    int64_t nsp = meta[M_NSP];
    if (nsp < 1 || nsp > meta[M_SIZE] || meta[M_GEN] < 0 || meta[M_GEN] > INT32_MAX ||
        meta[M_NIN] < 1 || meta[M_NOUT] < 1 || meta[M_NIN] + meta[M_NOUT] > 1000000 ||
        (meta[M_HASBEST] != 0 && meta[M_HASBEST] != 1) || meta[M_NEXTG] < 1 ||
        meta[M_NEXTS] < 1 || meta[M_NEXTS] > INT32_MAX || meta[M_NEXTN] < meta[M_NIN] + meta[M_NOUT] ||
        meta[M_NEXTN] > INT32_MAX || meta[M_NEXTI] < 0) {
        st_fail(st, ST_FORMAT, "neat import: 'meta' holds inconsistent counters");
        return -1;
    }
    return 0;
}

/* Every array, of the length meta implies. 0, or in->bad. */
static int read_view(In *in, const int64_t *meta, View *v)
{
    const Bundle *b = in->b;
    int64_t nsp = meta[M_NSP];
    v->seed = get(in, SCHEMA_NEAT_RUN_SEED, BUNDLE_U64, 1);
    v->thr = get(in, SCHEMA_NEAT_THRESHOLD, BUNDLE_F64, 1);
    v->bf = get(in, SCHEMA_NEAT_BEST_FITNESS, BUNDLE_F64, 1);
    v->ng = (int)(meta[M_SIZE] + nsp + meta[M_HASBEST]);
    if (!in->bad && record_genomes_open(b, &record_genome_names_neat, "", "neat import", &v->t, in->st))
        in->bad = ST_FORMAT;
    if (!in->bad && v->t.n != (size_t)v->ng)
        in->bad = st_fail(in->st, ST_FORMAT, "neat import: the genome tables hold %zu genomes, "
                          "'meta' implies %d", v->t.n, v->ng);
    v->gid = v->t.gid;
    v->psp = get(in, SCHEMA_NEAT_POP_SPECIES, BUNDLE_I64, (size_t)meta[M_SIZE]);
    v->sid = get(in, SCHEMA_NEAT_SPECIES_ID, BUNDLE_I64, (size_t)nsp);
    v->sage = get(in, SCHEMA_NEAT_SPECIES_AGE, BUNDLE_I64, (size_t)nsp);
    v->sstag = get(in, SCHEMA_NEAT_SPECIES_STAGNATION, BUNDLE_I64, (size_t)nsp);
    v->sbest = get(in, SCHEMA_NEAT_SPECIES_BEST_FITNESS, BUNDLE_F64, (size_t)nsp);
    v->ni = count_of(b, SCHEMA_NEAT_INNOV_KIND, BUNDLE_U8);
    v->ikind = get(in, SCHEMA_NEAT_INNOV_KIND, BUNDLE_U8, v->ni);
    v->ia = get(in, SCHEMA_NEAT_INNOV_A, BUNDLE_I64, v->ni);
    v->ib = get(in, SCHEMA_NEAT_INNOV_B, BUNDLE_I64, v->ni);
    v->ival = get(in, SCHEMA_NEAT_INNOV_VALUE, BUNDLE_I64, v->ni);
    return in->bad;
}

/* The scalars in range (the tables' offsets: record_genomes_open). 0, or
 * -1 with st set. */
static int check_view(const View *v, Status *st)
{
    if (!isfinite(*v->thr) || *v->thr < 0 || !isfinite(*v->bf) || *v->bf < 0) {
        st_fail(st, ST_FORMAT, "neat import: threshold %g or best fitness %g out of range", *v->thr, *v->bf);
        return -1;
    }
    return 0;
}

/* The species with their representatives (before the genomes, so every
 * genome's species exists). 0, or -1 with st set. */
static int load_species(In *in, NeatPop *pop, const View *v, int64_t nsp, Status *st)
{
    pop->species = calloc((size_t)nsp, sizeof *pop->species);
    if (!pop->species) {
        st_fail(st, ST_NOMEM, "neat import: out of memory");
        return -1;
    }
    pop->cap_species = (int)nsp;
    const int64_t *sid = v->sid, *sage = v->sage, *sstag = v->sstag;
    const double *sbest = v->sbest;
    for (int k = 0; k < nsp; k++) {
        NeatSpecies *s = &pop->species[k];
        pop->n_species++;
        if (load_genome(in, &s->rep, pop->size + k, pop->n_inputs, pop->n_outputs, v, pop->p.max_weight))
            return -1;
        if (sid[k] < 1 || sid[k] >= pop->next_species_id || (k > 0 && sid[k] <= sid[k - 1]) ||
            sage[k] < 0 || sage[k] > INT32_MAX || sstag[k] < 0 || sstag[k] > INT32_MAX ||
            !isfinite(sbest[k]) || sbest[k] < -1) {
            st_fail(st, ST_FORMAT, "neat import: species %d (id %lld) has inconsistent id, age, "
                    "stagnation or best fitness", k, (long long)sid[k]);
            return -1;
        }
        s->id = (int32_t)sid[k];
        s->age = (int32_t)sage[k];
        s->stagnation = (int32_t)sstag[k];
        s->best_fitness = sbest[k];
    }
    return 0;
}

/* The population, each genome in an existing species, then the best-ever
 * genome. 0, or -1 with st set. */
static int load_population(In *in, NeatPop *pop, const View *v, int64_t nsp, Status *st)
{
    for (int i = 0; i < pop->size; i++) {
        if (load_genome(in, &pop->genomes[i], i, pop->n_inputs, pop->n_outputs, v, pop->p.max_weight))
            return -1;
        if (v->gid[i] < 1 || v->gid[i] >= pop->next_genome_id) {
            st_fail(st, ST_FORMAT, "neat import: genome %d id %lld outside 1..%lld", i,
                    (long long)v->gid[i], (long long)pop->next_genome_id - 1);
            return -1;
        }
        int k = 0;
        while (k < nsp && v->sid[k] != v->psp[i])
            k++;
        if (k == nsp) {
            st_fail(st, ST_FORMAT, "neat import: genome %d belongs to species %lld, which is not in "
                    SCHEMA_NEAT_SPECIES_ID, i, (long long)v->psp[i]);
            return -1;
        }
        pop->species_of[i] = (int32_t)v->psp[i];
    }
    if (pop->has_best &&
        load_genome(in, &pop->best, v->ng - 1, pop->n_inputs, pop->n_outputs, v, pop->p.max_weight))
        return -1;
    return 0;
}

/* The innovation records, each within the counters. 0, or -1 with st
 * set. */
static int load_innovations(NeatPop *pop, const View *v, Status *st)
{
    const uint8_t *ikind = v->ikind;
    const int64_t *ia = v->ia, *ib = v->ib, *ival = v->ival;
    for (size_t r = 0; r < v->ni; r++) {
        int ok = ia[r] >= 0 && ia[r] < pop->db.next_node && ib[r] >= 0 && ib[r] < pop->db.next_node;
        if (ikind[r] == NEAT_INNOV_LINK)
            ok = ok && ival[r] >= 0 && ival[r] < pop->db.next_innov;
        else if (ikind[r] == NEAT_INNOV_SPLIT)
            ok = ok && ival[r] >= pop->n_inputs + pop->n_outputs && ival[r] < pop->db.next_node;
        else
            ok = 0;
        if (!ok) {
            st_fail(st, ST_FORMAT, "neat import: innovation record %zu (kind %d, %lld -> %lld, "
                    "value %lld) is out of range", r, ikind[r], (long long)ia[r], (long long)ib[r],
                    (long long)ival[r]);
            return -1;
        }
        if (neat_innov_append(&pop->db, ikind[r], (int32_t)ia[r], (int32_t)ib[r], ival[r]) < 0) {
            st_fail(st, ST_NOMEM, "neat import: out of memory");
            return -1;
        }
    }
    return 0;
}

NeatPop *neat_pop_import(const NeatParams *p, const Bundle *b, Status *st)
{
    In in = {b, st, 0};
    const int64_t *meta = get(&in, SCHEMA_NEAT_META, BUNDLE_I64, M_COUNT);
    if (!meta || check_meta(p, meta, st))
        return NULL;
    NeatPop *pop = neat_pop_alloc(p, (int)meta[M_NIN], (int)meta[M_NOUT], st);
    if (!pop)
        return NULL;
    pop->generation = (int)meta[M_GEN];
    pop->has_best = (int)meta[M_HASBEST];
    pop->next_genome_id = meta[M_NEXTG];
    pop->next_species_id = (int32_t)meta[M_NEXTS];
    pop->db.next_node = (int32_t)meta[M_NEXTN];
    pop->db.next_innov = meta[M_NEXTI];
    View v;
    memset(&v, 0, sizeof v);
    if (read_view(&in, meta, &v))
        goto fail;
    pop->run_seed = *v.seed;
    pop->threshold = *v.thr;
    pop->best_fitness = *v.bf;
    if (check_view(&v, st) || load_species(&in, pop, &v, meta[M_NSP], st) ||
        load_population(&in, pop, &v, meta[M_NSP], st) || load_innovations(pop, &v, st))
        goto fail;
    return pop;
fail:
    neat_pop_destroy(pop);
    return NULL;
}
