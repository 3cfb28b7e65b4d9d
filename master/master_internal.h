/* SPDX-License-Identifier: GPL-3.0-or-later */
/* master_internal.h - what the files of the master loop share and nobody
 * else uses: the master's state. master.c is the loop (one generation:
 * advance, evaluate, record, checkpoint, report), master_history.c the
 * history rows and champions, master_ckpt.c the checkpoint's write and
 * resume. */
#ifndef MM_MASTER_INTERNAL_H
#define MM_MASTER_INTERNAL_H

#include <stdint.h>
#include <sys/stat.h>

#include "master.h"
#include "common/record.h"
#include "master/neat/neat_select.h"
#include "master/sched.h"

/* ---- history (master_history.c) -------------------------------------- */

/* The rows of /history, one per generation (their columns:
 * record_history_cols, common/record.h), and each generation's champion. */
typedef struct History {
    int n, cap;
    RecordHistoryRow *row;
    Genome *champ; /* each generation's champion */
} History;

/* Releases h; leaves it empty. */
void master_history_free(History *h);
/* Room for n rows. 0 or ST_NOMEM. */
int master_history_reserve(History *h, int n, Status *st);

/* ---- selection (master_select.c) -------------------------------------- */

/* Objectives a genome can have: its stages. */
#define MASTER_MAX_OBJ RESULT_MAX_STAGES

/* nsga2's Pareto front of every genome evaluated so far (/history/pareto):
 * n genomes, the generation each was evaluated in, n_obj objectives each
 * (row i at obj + i * MASTER_MAX_OBJ). */
typedef struct ParetoSet {
    int n, cap, n_obj;
    Genome *g;
    int64_t *gen;
    double *obj;
} ParetoSet;

void master_pareto_free(ParetoSet *ps);

/* ---- the master's state ---------------------------------------------- */

typedef struct Master {
    const MasterRun *r;
    NeatPop *pop;
    int gen_done;    /* generations completed */
    int need_advance; /* the population is evaluated (res[] holds its results) */
    int n;            /* population size */
    EvalResult *res;
    History h;
    Genome champ;
    EvalResult champ_res;
    int64_t champ_gen;
    int have_champ;
    int n_workers;
    Sched *sched;
    uint8_t *buf;
    size_t cap;
    int64_t *ids;
    double *cost;
    /* last generation's cost per genome id (scheduling only) */
    int64_t *prev_id;
    double *prev_cpu;
    int n_prev;
    double prev_cpu_per_gene;
    int32_t cur_gen;
    int last_ckpt;
    int write_failed; /* a checkpoint or timings write failed: MASTER_WRITE_FAILED */
    double guard_s; /* wall seconds of the last generation's step guard */
    ParetoSet front; /* [neat] selection = nsga2: the run's Pareto front */
    NeatNovelty nov; /* [neat] selection = novelty: the archive */
} Master;

static inline int master_exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0;
}

/* master.c: the per-genome arrays for the population's size. 0 or
 * ST_NOMEM. */
int master_alloc_pop_arrays(Master *m, Status *st);

/* master_history.c: the history row and the champions of the generation
 * just evaluated (m->res). 0 or ST_NOMEM. */
int master_record(Master *m, Status *st);

/* master_history.c: the step guard of the generation just recorded: its
 * champion re-scored at a quarter of the step (through eval, or one
 * FARM_TASK_STEP_GUARD task on the farm), the row's guard columns filled
 * (NaN when [run] step_guard is off), one warning line when a stage
 * changes by more than [run] step_guard_warn. 0, or the evaluation's or
 * the farm's StatusCode. */
int master_step_guard(Master *m, Status *st);

/* master_select.c: the objectives nsga2 sees for result r (its stage
 * distances with its fitness's penalties: 0 for a non-finite or strained
 * run, x [dev] cell_limit_penalty over the cell limit) into obj; returns
 * their count (<= MASTER_MAX_OBJ). Cannot fail. */
int master_objectives(const Master *m, const EvalResult *r, double *obj);
/* The score NEAT reads for each genome of m->res ([neat] selection) into
 * score[0..n); novelty also archives the generation's most novel
 * behaviours (so it is called once per generation, before the advance).
 * 0, ST_NOMEM or ST_CONFIG. */
int master_select_scores(Master *m, double *score, Status *st);
/* nsga2: merges the generation just evaluated into m->front (nothing for
 * another selection). 0 or ST_NOMEM. */
int master_pareto_update(Master *m, Status *st);
/* novelty: the empty archive of a fresh run (nothing for another
 * selection). Cannot fail. */
void master_novelty_start(Master *m);
/* novelty: /novelty into nb (and the behaviour columns of the population
 * into pb) / the archive back from nb of the checkpoint at path
 * (every dataset checked; behaviours of 2 x stages numbers); nothing for
 * another selection. 0, ST_NOMEM, ST_FORMAT. */
int master_novelty_put(const Master *m, Bundle *nb, Bundle *pb, Status *st);
int master_novelty_get(Master *m, const Bundle *nb, int G, const char *path, Status *st);

/* nsga2: /history/pareto into hist / from hb of a checkpoint of G
 * generations (path names the file in messages; every dataset checked);
 * nothing for another selection. 0, ST_NOMEM, ST_FORMAT. */
int master_pareto_put(const Master *m, Bundle *hist, Status *st);
int master_pareto_get(Master *m, const Bundle *hb, int G, const char *path, Status *st);

/* master_ckpt.c: writes the checkpoint of generation m->gen_done (signals
 * held off meanwhile); m->last_ckpt on success. 0 or a ckpt_write code
 * (m->write_failed set when the file could not be written). */
int master_ckpt_write(Master *m, Status *st);
/* Decides how the run starts; on resume loads the state. *fresh = 1 for a
 * new run. Nothing on disk is touched. 0, or the code of the one-line
 * refusal in st. */
int master_ckpt_prepare(Master *m, int *fresh, Status *st);

#endif
