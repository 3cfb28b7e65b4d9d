/* SPDX-License-Identifier: GPL-3.0-or-later */
/* master_history.c - the run's history (master_internal.h): one row per
 * generation (the best genome's numbers, population means, species
 * count) and each generation's champion, and the best-ever champion. */
#include "master_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/comm.h"
#include "common/farm_msg.h"
#include "common/log.h"
#include "master/farm_mpi.h"

void master_history_free(History *h)
{
    free(h->row);
    for (int i = 0; i < h->n; i++)
        genome_free(&h->champ[i]);
    free(h->champ);
    memset(h, 0, sizeof *h);
}

int master_history_reserve(History *h, int n, Status *st)
{
    if (n <= h->cap)
        return 0;
    int cap = h->cap ? h->cap : 64;
    while (cap < n)
        cap *= 2;
    RecordHistoryRow *p = realloc(h->row, (size_t)cap * sizeof *p);
    if (!p)
        return st_fail(st, ST_NOMEM, "history: out of memory for %d rows", cap);
    h->row = p;
    Genome *g = realloc(h->champ, (size_t)cap * sizeof *g);
    if (!g)
        return st_fail(st, ST_NOMEM, "history: out of memory for %d champions", cap);
    h->champ = g;
    h->cap = cap;
    return 0;
}

/* History row and champions of the generation just evaluated. */
int master_record(Master *m, Status *st)
{
    int rc = master_history_reserve(&m->h, m->h.n + 1, st);
    if (rc)
        return rc;
    int best = 0;
    const int S = m->r->n_stages;
    double sum_f = 0, sum_add = 0, sum_rem = 0, sum_ratio = 0;
    double stage_add[RESULT_MAX_STAGES] = {0}, stage_rem[RESULT_MAX_STAGES] = {0};
    for (int i = 0; i < m->n; i++) {
        const EvalResult *e = &m->res[i];
        if (e->fitness > m->res[best].fitness)
            best = i;
        sum_f += e->fitness;
        sum_add += e->cells_added;
        sum_rem += e->cells_removed;
        sum_ratio += e->size_ratio;
        for (int k = 0; k < S; k++) {
            stage_add[k] += e->stage_added[k];
            stage_rem[k] += e->stage_removed[k];
        }
    }
    const EvalResult *b = &m->res[best];
    int g = m->h.n;
    double n = (double)m->n;
    m->h.row[g] = (RecordHistoryRow){
        .generation = m->cur_gen,
        .n_species = neat_pop_n_species(m->pop),
        .best_cells_larva = b->cells_larva,
        .best_cells_adult = b->cells_adult,
        .best_cells_added = b->cells_added,
        .best_cells_removed = b->cells_removed,
        .best_cells_created = b->cells_created,
        .best_fitness = b->fitness,
        .mean_fitness = sum_f / n,
        .best_d1 = b->d1,
        .best_d2 = b->d2,
        .best_size_ratio = b->size_ratio,
        .mean_cells_added = sum_add / n,
        .mean_cells_removed = sum_rem / n,
        .mean_size_ratio = sum_ratio / n,
        .champion_quarter_d1 = NAN,
        .champion_quarter_d2 = NAN,
        .champion_step_error_d1 = NAN,
        .champion_step_error_d2 = NAN,
    };
    RecordHistoryRow *row = &m->h.row[g];
    for (int k = 0; k < S; k++) {
        row->best_stage_distance[k] = b->stage_distance[k];
        row->best_stage_cells[k] = b->stage_cells[k];
        row->best_stage_added[k] = b->stage_added[k];
        row->best_stage_removed[k] = b->stage_removed[k];
        row->mean_stage_added[k] = stage_add[k] / n;
        row->mean_stage_removed[k] = stage_rem[k] / n;
        row->champion_quarter_stage_distance[k] = NAN;
        row->champion_step_error_stage[k] = NAN;
    }
    genome_init(&m->h.champ[g]);
    if (genome_copy(&m->h.champ[g], neat_pop_genome(m->pop, best)))
        return st_fail(st, ST_NOMEM, "history: out of memory for a champion");
    m->h.n = g + 1;
    if ((rc = master_pareto_update(m, st)))
        return rc;
    if (!m->have_champ || b->fitness > m->champ_res.fitness) {
        if (genome_copy(&m->champ, neat_pop_genome(m->pop, best)))
            return st_fail(st, ST_NOMEM, "master: out of memory for the champion");
        m->champ_res = *b;
        m->champ_gen = m->cur_gen;
        m->have_champ = 1;
    }
    return 0;
}

/* (d - dq) / dq: 0 when both are 0, +inf when only dq is. */
static double step_error(double d, double dq)
{
    if (dq > 0.0)
        return (d - dq) / dq;
    return d == dq ? 0.0 : INFINITY;
}

static const Genome *guard_genome(void *ctx, int task)
{
    (void)task;
    return ctx;
}

int master_step_guard(Master *m, Status *st)
{
    if (!m->r->step_guard)
        return 0;
    double t0 = comm_now();
    RecordHistoryRow *row = &m->h.row[m->h.n - 1];
    const Genome *g = &m->h.champ[m->h.n - 1];
    EvalResult q;
    memset(&q, 0, sizeof q);
    int rc;
    if (m->n_workers == 0) {
        rc = m->r->eval(m->r->eval_ctx, FARM_TASK_STEP_GUARD, g, m->cur_gen, &q, st);
    } else { /* one task on the farm, the same path as the generation's */
        FarmMpi fm;
        memset(&fm, 0, sizeof fm);
        fm.genome = guard_genome;
        fm.ctx = (void *)g;
        fm.generation = m->cur_gen;
        fm.kind = FARM_TASK_STEP_GUARD;
        fm.poll_us = m->r->farm->poll_us;
        fm.buf = m->buf;
        fm.cap = m->cap;
        SchedOps ops = farm_mpi_ops(&fm);
        int64_t id = g->id;
        double cost = 1.0;
        rc = sched_run(m->sched, &ops, 1, &id, &cost, m->cur_gen, &q, NULL, st);
        m->buf = fm.buf;
        m->cap = fm.cap;
    }
    if (rc)
        return rc;
    /* untrusted like any result: a non-finite distance is 0 */
    q.d1 = isfinite(q.d1) && q.d1 > 0.0 ? q.d1 : 0.0;
    q.d2 = isfinite(q.d2) && q.d2 > 0.0 ? q.d2 : 0.0;
    row->champion_quarter_d1 = q.d1;
    row->champion_quarter_d2 = q.d2;
    row->champion_step_error_d1 = step_error(row->best_d1, q.d1);
    row->champion_step_error_d2 = step_error(row->best_d2, q.d2);
    for (int k = 0; k < m->r->n_stages; k++) {
        double d = q.stage_distance[k];
        d = isfinite(d) && d > 0.0 ? d : 0.0;
        row->champion_quarter_stage_distance[k] = d;
        row->champion_step_error_stage[k] = step_error(row->best_stage_distance[k], d);
    }
    const double warn = m->r->step_guard_warn;
    double e1 = fabs(row->champion_step_error_d1), e2 = fabs(row->champion_step_error_d2);
    int stage_over = 0; /* a stage between the first and the last scored ones counts too */
    for (int k = 0; k < m->r->n_stages; k++)
        stage_over |= fabs(row->champion_step_error_stage[k]) > warn;
    if (m->r->n_stages == 2 && (e1 > warn || e2 > warn))
        log_warn("generation %d: the champion's distances change by %.0f %% (d1 %.4g -> %.4g) and %.0f %% "
                 "(d2 %.4g -> %.4g) at a quarter of the step: its score is partly a numerical artefact "
                 "(step_guard_warn %g)",
                 (int)m->cur_gen, 100.0 * row->champion_step_error_d1, row->best_d1, q.d1,
                 100.0 * row->champion_step_error_d2, row->best_d2, q.d2, warn);
    else if (m->r->n_stages != 2 && (e1 > warn || e2 > warn || stage_over)) {
        char what[RESULT_MAX_STAGES * 48] = "";
        size_t len = 0;
        for (int k = 0; k < m->r->n_stages && len < sizeof what; k++)
            len += (size_t)snprintf(what + len, sizeof what - len, "%s%.0f %% (stage %d %.4g -> %.4g)",
                                    k ? ", " : "", 100.0 * row->champion_step_error_stage[k], k + 1,
                                    row->best_stage_distance[k], row->champion_quarter_stage_distance[k]);
        log_warn("generation %d: the champion's distances change by %s at a quarter of the step: its score "
                 "is partly a numerical artefact (step_guard_warn %g)", (int)m->cur_gen, what, warn);
    }
    m->guard_s = comm_now() - t0;
    return 0;
}
