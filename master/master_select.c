/* SPDX-License-Identifier: GPL-3.0-or-later */
/* master_select.c - [neat] selection on the master's side
 * (master_internal.h): the score NEAT reads for each genome of the
 * generation just evaluated, nsga2's Pareto front of the whole run, kept
 * in /history/pareto, and novelty's archive, kept in /novelty.
 *
 * nsga2's objectives are a genome's stage distances ([eval] stages; a
 * grow stage's, always 0, changes no front and no crowding), with the
 * penalties its fitness has: all 0 when a simulation went non-finite or a
 * spring over-strained (its fitness is 0 and its distances are not to be
 * trusted), each x [dev] cell_limit_penalty over the cell limit.
 *
 * novelty's behaviour is the centre-of-mass displacement (dx, dy) of each
 * stage; a genome whose run went non-finite or over-strained has none (it
 * scores 0 and is nobody's neighbour), one over the cell limit has its
 * novelty x the penalty (the archive takes the novelty itself). The
 * archive is updated when the scores are taken, just before the advance,
 * so a checkpoint of G generations holds the archive of generations
 * 0..G-2 and resuming scores generation G-1 against it as the run that
 * never stopped did. */
#include "master_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/schema.h"
#include "master/neat/neat_select.h"

#define GT (&record_genome_names_ckpt)

/* A run whose numbers are not to be trusted (its fitness is 0). */
static int bad_run(const EvalResult *r)
{
    return (r->flags & (EVAL_FLAG_NONFINITE | EVAL_FLAG_STRAIN)) != 0;
}

int master_objectives(const Master *m, const EvalResult *r, double *obj)
{
    int n = m->r->n_stages;
    for (int k = 0; k < n; k++)
        obj[k] = r->stage_distance[k];
    double f = 1.0;
    if (bad_run(r))
        f = 0.0;
    else if (r->flags & EVAL_FLAG_CELL_LIMIT)
        f = m->r->cell_limit_penalty;
    for (int k = 0; k < n; k++)
        obj[k] *= f;
    return n;
}

/* The generation's objectives, n x *n_obj, into a new array (NULL out of
 * memory). */
static double *all_objectives(const Master *m, int *n_obj)
{
    double one[MASTER_MAX_OBJ];
    *n_obj = master_objectives(m, &m->res[0], one);
    double *obj = malloc((size_t)m->n * (size_t)*n_obj * sizeof *obj);
    for (int i = 0; obj && i < m->n; i++)
        master_objectives(m, &m->res[i], obj + (size_t)i * (size_t)*n_obj);
    return obj;
}

void master_novelty_start(Master *m)
{
    if (m->r->neat->selection == NEAT_SELECT_NOVELTY)
        neat_novelty_init(&m->nov, 2 * m->r->n_stages, m->r->neat->novelty_threshold);
}

/* Novelty of the generation against the archive, then the archive's
 * update with it. */
static int novelty_scores(Master *m, double *score, Status *st)
{
    const NeatParams *p = m->r->neat;
    const int dim = m->nov.dim, S = dim / 2;
    double *beh = malloc((size_t)m->n * (size_t)dim * sizeof *beh);
    unsigned char *valid = malloc((size_t)m->n);
    int64_t *ids = malloc((size_t)m->n * sizeof *ids);
    int rc = 0;
    if (!beh || !valid || !ids) {
        rc = st_fail(st, ST_NOMEM, "selection: out of memory for novelty");
        goto out;
    }
    for (int i = 0; i < m->n; i++) {
        const EvalResult *r = &m->res[i];
        for (int k = 0; k < S; k++) {
            beh[(size_t)i * (size_t)dim + 2 * (size_t)k] = r->stage_dx[k];
            beh[(size_t)i * (size_t)dim + 2 * (size_t)k + 1] = r->stage_dy[k];
        }
        valid[i] = !bad_run(r);
        ids[i] = r->genome_id;
    }
    if (neat_novelty_score(&m->nov, beh, valid, m->n, p->novelty_k, score) < 0 ||
        neat_novelty_update(&m->nov, beh, valid, score, ids, neat_pop_generation(m->pop), m->n,
                            p->novelty_stall, p->novelty_add_max) < 0) {
        rc = st_fail(st, ST_NOMEM, "selection: out of memory for the novelty archive");
        goto out;
    }
    for (int i = 0; i < m->n; i++)
        if (m->res[i].flags & EVAL_FLAG_CELL_LIMIT)
            score[i] *= m->r->cell_limit_penalty;
out:
    free(beh);
    free(valid);
    free(ids);
    return rc;
}

int master_select_scores(Master *m, double *score, Status *st)
{
    const NeatParams *p = m->r->neat;
    if (p->selection == NEAT_SELECT_FITNESS) {
        for (int i = 0; i < m->n; i++)
            score[i] = m->res[i].fitness;
        return 0;
    }
    if (p->selection == NEAT_SELECT_NOVELTY)
        return novelty_scores(m, score, st);
    if (p->selection != NEAT_SELECT_NSGA2)
        return st_fail(st, ST_CONFIG, "[neat] selection: unknown value %d", p->selection);
    int n_obj, rc = 0;
    double *obj = all_objectives(m, &n_obj), *crowd = malloc((size_t)m->n * sizeof *crowd);
    int *rank = malloc((size_t)m->n * sizeof *rank);
    if (!obj || !crowd || !rank || neat_nsga2_rank(obj, m->n, n_obj, rank, crowd) < 0 ||
        neat_nsga2_score(rank, crowd, m->n, score) < 0)
        rc = st_fail(st, ST_NOMEM, "selection: out of memory for nsga2's ranks");
    free(obj);
    free(crowd);
    free(rank);
    return rc;
}

/* ---- the run's Pareto front ------------------------------------------ */

void master_pareto_free(ParetoSet *ps)
{
    for (int i = 0; i < ps->n; i++)
        genome_free(&ps->g[i]);
    free(ps->g);
    free(ps->obj);
    free(ps->gen);
    memset(ps, 0, sizeof *ps);
}

static int pareto_reserve(ParetoSet *ps, int n)
{
    if (n <= ps->cap)
        return 0;
    int cap = ps->cap ? 2 * ps->cap : 32;
    while (cap < n)
        cap *= 2;
    double *obj = realloc(ps->obj, (size_t)cap * MASTER_MAX_OBJ * sizeof *obj);
    if (obj)
        ps->obj = obj;
    int64_t *gen = realloc(ps->gen, (size_t)cap * sizeof *gen);
    if (gen)
        ps->gen = gen;
    Genome *g = realloc(ps->g, (size_t)cap * sizeof *g);
    if (g)
        ps->g = g;
    if (!obj || !gen || !g)
        return -1;
    ps->cap = cap;
    return 0;
}

static int all_zero(const double *v, int n)
{
    for (int k = 0; k < n; k++)
        if (v[k] != 0.0)
            return 0;
    return 1;
}

static int same_point(const double *a, const double *b, int n)
{
    for (int k = 0; k < n; k++)
        if (a[k] != b[k])
            return 0;
    return 1;
}

/* The front so far and the generation's genomes that could join it in
 * one list, the front first; those of the list nobody in it dominates are
 * the new front, in that order. A point is listed once, by the first
 * genome that reached it (a champion's copy, which NEAT gives a new id,
 * repeats its parent's point), and the origin never (a body that moved
 * nowhere in every stage is no trade-off). */
int master_pareto_update(Master *m, Status *st)
{
    if (m->r->neat->selection != NEAT_SELECT_NSGA2)
        return 0;
    ParetoSet *ps = &m->front;
    int n_obj;
    double *cur = all_objectives(m, &n_obj);
    int total = ps->n + m->n;
    double *obj = malloc((size_t)total * (size_t)n_obj * sizeof *obj),
           *crowd = malloc((size_t)total * sizeof *crowd);
    int *from = malloc((size_t)total * sizeof *from), *rank = malloc((size_t)total * sizeof *rank);
    int rc = 0;
    if (!cur || !obj || !crowd || !from || !rank) {
        rc = st_fail(st, ST_NOMEM, "history: out of memory for the Pareto front");
        goto out;
    }
    if (ps->n > 0 && ps->n_obj != n_obj) {
        rc = st_fail(st, ST_INVALID, "history: the Pareto front has %d objectives, the generation %d",
                     ps->n_obj, n_obj);
        goto out;
    }
    int n = 0;
    for (int i = 0; i < ps->n; i++, n++) { /* from < 0: the front's entry -1 - from */
        memcpy(obj + (size_t)n * (size_t)n_obj, ps->obj + (size_t)i * MASTER_MAX_OBJ,
               (size_t)n_obj * sizeof *obj);
        from[n] = -1 - i;
    }
    for (int i = 0; i < m->n; i++) {
        const double *v = cur + (size_t)i * (size_t)n_obj;
        int known = all_zero(v, n_obj);
        for (int j = 0; j < n && !known; j++)
            known = same_point(obj + (size_t)j * (size_t)n_obj, v, n_obj);
        if (known)
            continue;
        memcpy(obj + (size_t)n * (size_t)n_obj, v, (size_t)n_obj * sizeof *obj);
        from[n++] = i;
    }
    if (neat_nsga2_rank(obj, n, n_obj, rank, crowd) < 0) {
        rc = st_fail(st, ST_NOMEM, "history: out of memory for the Pareto front");
        goto out;
    }
    /* compact the old entries in place (they come first and keep their
     * order), then append the newcomers */
    int keep = 0;
    for (int j = 0; j < n && from[j] < 0; j++) {
        int i = -1 - from[j];
        if (rank[j] != 0) {
            genome_free(&ps->g[i]);
            continue;
        }
        if (keep != i) {
            ps->g[keep] = ps->g[i];
            ps->gen[keep] = ps->gen[i];
            memcpy(ps->obj + (size_t)keep * MASTER_MAX_OBJ, ps->obj + (size_t)i * MASTER_MAX_OBJ,
                   MASTER_MAX_OBJ * sizeof *ps->obj);
        }
        keep++;
    }
    ps->n = keep;
    ps->n_obj = n_obj;
    for (int j = 0; j < n; j++) {
        if (from[j] < 0 || rank[j] != 0)
            continue;
        if (pareto_reserve(ps, ps->n + 1) < 0) {
            rc = st_fail(st, ST_NOMEM, "history: out of memory for the Pareto front");
            goto out;
        }
        Genome *g = &ps->g[ps->n];
        genome_init(g);
        if (genome_copy(g, neat_pop_genome(m->pop, from[j])) < 0) {
            genome_free(g);
            rc = st_fail(st, ST_NOMEM, "history: out of memory for the Pareto front");
            goto out;
        }
        ps->gen[ps->n] = m->cur_gen;
        memset(ps->obj + (size_t)ps->n * MASTER_MAX_OBJ, 0, MASTER_MAX_OBJ * sizeof *ps->obj);
        memcpy(ps->obj + (size_t)ps->n * MASTER_MAX_OBJ, obj + (size_t)j * (size_t)n_obj,
               (size_t)n_obj * sizeof *obj);
        ps->n++;
    }
out:
    free(cur);
    free(obj);
    free(crowd);
    free(from);
    free(rank);
    return rc;
}

/* /history/pareto: the front's genome tables, the generation each was
 * found in, its objectives (n x stages). */
int master_pareto_put(const Master *m, Bundle *hist, Status *st)
{
    if (m->r->neat->selection != NEAT_SELECT_NSGA2)
        return 0;
    const ParetoSet *ps = &m->front;
    const size_t S = (size_t)m->r->n_stages;
    const Genome **gs = malloc((size_t)(ps->n + 1) * sizeof *gs);
    double *d = malloc((size_t)(ps->n + 1) * S * sizeof *d);
    int rc = 0;
    if (!gs || !d) {
        rc = st_fail(st, ST_NOMEM, "checkpoint: out of memory for the Pareto front");
        goto out;
    }
    for (int i = 0; i < ps->n; i++) {
        gs[i] = &ps->g[i];
        memcpy(d + (size_t)i * S, ps->obj + (size_t)i * MASTER_MAX_OBJ, S * sizeof *d);
    }
    if ((rc = record_genomes_put(hist, GT, SCHEMA_HISTORY_PARETO_PREFIX, gs, ps->n, st)))
        goto out;
    if (bundle_put(hist, SCHEMA_PARETO_GENERATION, BUNDLE_I64, ps->gen, (size_t)ps->n) ||
        bundle_put_rows(hist, SCHEMA_PARETO_STAGE_DISTANCE, BUNDLE_F64, d, (size_t)ps->n, S))
        rc = st_fail(st, ST_NOMEM, "checkpoint: cannot add /%s", SCHEMA_GROUP_HISTORY_PARETO);
out:
    free(gs);
    free(d);
    return rc;
}

/* A dataset's name inside /history/pareto, for messages. */
static const char *short_name(const char *full)
{
    return full + strlen(SCHEMA_HISTORY_PARETO_PREFIX);
}

int master_pareto_get(Master *m, const Bundle *hb, int G, const char *path, Status *st)
{
    if (m->r->neat->selection != NEAT_SELECT_NSGA2)
        return 0;
    char origin[4400];
    snprintf(origin, sizeof origin, "%s: /%s", path, SCHEMA_GROUP_HISTORY_PARETO);
    RecordGenomes t;
    int rc = record_genomes_open(hb, GT, SCHEMA_HISTORY_PARETO_PREFIX, origin, &t, st);
    if (rc)
        return rc;
    const size_t S = (size_t)m->r->n_stages;
    const BundleArray *gen = bundle_get(hb, SCHEMA_PARETO_GENERATION, BUNDLE_I64);
    const BundleArray *d = bundle_get(hb, SCHEMA_PARETO_STAGE_DISTANCE, BUNDLE_F64);
    if (!gen || gen->cols != 0 || gen->n != t.n)
        return st_fail(st, ST_FORMAT, "%s/%s: expected %zu int64 values, found %s", origin,
                       short_name(SCHEMA_PARETO_GENERATION), t.n, gen ? "another shape" : "none");
    if (!d || d->cols != S || d->n != t.n * S)
        return st_fail(st, ST_FORMAT, "%s/%s: expected %zu x %zu float64 values (genomes x stages), "
                       "found %s", origin, short_name(SCHEMA_PARETO_STAGE_DISTANCE), t.n, S,
                       d ? "another shape" : "none");
    ParetoSet *ps = &m->front;
    if (pareto_reserve(ps, (int)t.n) < 0)
        return st_fail(st, ST_NOMEM, "%s: out of memory", origin);
    ps->n_obj = (int)S;
    for (size_t i = 0; i < t.n; i++) {
        genome_init(&ps->g[i]);
        ps->n = (int)i + 1;
        if ((rc = record_genome_get(&t, i, &ps->g[i], st)))
            return rc;
        ps->gen[i] = ((const int64_t *)gen->data)[i];
        if (ps->gen[i] < 0 || ps->gen[i] >= G)
            return st_fail(st, ST_FORMAT, "%s/%s[%zu] = %lld: expected 0..%d", origin,
                           short_name(SCHEMA_PARETO_GENERATION), i, (long long)ps->gen[i],
                           G - 1);
        memset(ps->obj + i * MASTER_MAX_OBJ, 0, MASTER_MAX_OBJ * sizeof *ps->obj);
        for (size_t k = 0; k < S; k++) {
            double v = ((const double *)d->data)[i * S + k];
            if (!isfinite(v) || v < 0)
                return st_fail(st, ST_FORMAT, "%s/%s[%zu][%zu] = %g: expected finite >= 0", origin,
                               short_name(SCHEMA_PARETO_STAGE_DISTANCE), i, k, v);
            ps->obj[i * MASTER_MAX_OBJ + k] = v;
        }
    }
    return 0;
}

/* ---- novelty's archive in the checkpoint ------------------------------ */

int master_novelty_put(const Master *m, Bundle *nb, Bundle *pb, Status *st)
{
    if (m->r->neat->selection != NEAT_SELECT_NOVELTY)
        return 0;
    const NeatNovelty *nv = &m->nov;
    int rc = record_cols_put(pb, record_result_cols, record_result_n_cols, REC_BEHAVIOUR, m->res,
                             sizeof *m->res, (size_t)m->n, m->r->n_stages, st);
    if (rc)
        return rc;
    if (bundle_put_rows(nb, SCHEMA_NOVELTY_BEHAVIOUR, BUNDLE_F64, nv->point, (size_t)nv->n,
                        (size_t)nv->dim) ||
        bundle_put(nb, SCHEMA_NOVELTY_GENOME_ID, BUNDLE_I64, nv->genome_id, (size_t)nv->n) ||
        bundle_put(nb, SCHEMA_NOVELTY_GENERATION, BUNDLE_I64, nv->generation, (size_t)nv->n) ||
        bundle_put(nb, SCHEMA_NOVELTY_THRESHOLD, BUNDLE_F64, &nv->threshold, 1) ||
        bundle_put(nb, SCHEMA_NOVELTY_STALL, BUNDLE_I64, &nv->stall, 1))
        return st_fail(st, ST_NOMEM, "checkpoint: cannot build /%s", SCHEMA_GROUP_NOVELTY);
    return 0;
}

int master_novelty_get(Master *m, const Bundle *nb, int G, const char *path, Status *st)
{
    if (m->r->neat->selection != NEAT_SELECT_NOVELTY)
        return 0;
    char origin[4400];
    snprintf(origin, sizeof origin, "%s: /%s", path, SCHEMA_GROUP_NOVELTY);
    const size_t dim = 2 * (size_t)m->r->n_stages;
    const BundleArray *b = bundle_get(nb, SCHEMA_NOVELTY_BEHAVIOUR, BUNDLE_F64),
                      *id = bundle_get(nb, SCHEMA_NOVELTY_GENOME_ID, BUNDLE_I64),
                      *gen = bundle_get(nb, SCHEMA_NOVELTY_GENERATION, BUNDLE_I64),
                      *t = bundle_get(nb, SCHEMA_NOVELTY_THRESHOLD, BUNDLE_F64),
                      *stall = bundle_get(nb, SCHEMA_NOVELTY_STALL, BUNDLE_I64);
    if (!b || b->cols != dim)
        return st_fail(st, ST_FORMAT, "%s/%s: expected n x %zu float64 values (archived x 2 stages), "
                       "found %s", origin, SCHEMA_NOVELTY_BEHAVIOUR, dim, b ? "another shape" : "none");
    size_t n = b->n / dim;
    const BundleArray *one[2] = {id, gen};
    const char *one_name[2] = {SCHEMA_NOVELTY_GENOME_ID, SCHEMA_NOVELTY_GENERATION};
    for (int k = 0; k < 2; k++)
        if (!one[k] || one[k]->cols != 0 || one[k]->n != n)
            return st_fail(st, ST_FORMAT, "%s/%s: expected %zu int64 values, found %s", origin,
                           one_name[k], n, one[k] ? "another length" : "none");
    if (!t || t->n != 1 || !isfinite(*(const double *)t->data) || !(*(const double *)t->data > 0))
        return st_fail(st, ST_FORMAT, "%s/%s: expected 1 finite float64 > 0, found %s", origin,
                       SCHEMA_NOVELTY_THRESHOLD, t && t->n == 1 ? "another value" : "none");
    if (!stall || stall->n != 1 || *(const int64_t *)stall->data < 0)
        return st_fail(st, ST_FORMAT, "%s/%s: expected 1 int64 >= 0, found %s", origin,
                       SCHEMA_NOVELTY_STALL, stall && stall->n == 1 ? "another value" : "none");
    NeatNovelty *nv = &m->nov;
    neat_novelty_init(nv, (int)dim, *(const double *)t->data);
    nv->stall = *(const int64_t *)stall->data;
    if (n > (size_t)INT32_MAX || neat_novelty_reserve(nv, (int)n) < 0)
        return st_fail(st, ST_NOMEM, "%s: out of memory for %zu archived behaviours", origin, n);
    for (size_t i = 0; i < n; i++) {
        int64_t g = ((const int64_t *)gen->data)[i];
        if (g < 0 || g > G - 2)
            return st_fail(st, ST_FORMAT, "%s/%s[%zu] = %lld: expected 0..%d", origin,
                           SCHEMA_NOVELTY_GENERATION, i, (long long)g, G - 2);
        for (size_t k = 0; k < dim; k++)
            if (!isfinite(((const double *)b->data)[i * dim + k]))
                return st_fail(st, ST_FORMAT, "%s/%s[%zu][%zu]: not finite", origin,
                               SCHEMA_NOVELTY_BEHAVIOUR, i, k);
    }
    if (n) {
        memcpy(nv->point, b->data, n * dim * sizeof *nv->point);
        memcpy(nv->genome_id, id->data, n * sizeof *nv->genome_id);
        memcpy(nv->generation, gen->data, n * sizeof *nv->generation);
    }
    nv->n = (int)n;
    return 0;
}
