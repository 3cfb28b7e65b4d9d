/* SPDX-License-Identifier: GPL-3.0-or-later */
/* sched.h - the self-scheduling task farm of one generation
 * (docs/evolve.md, "The farm").
 *
 * The scheduler knows tasks (index 0..n-1, a genome id, an expected
 * cost), workers (0..n_workers-1) and a transport given as two functions;
 * it knows nothing of MPI, genomes or bytes, so tests drive it with a fake
 * transport that delivers results late and out of order.
 *
 * Policy: tasks go out biggest expected cost first (ties: lower index);
 * every worker holds up to `depth` tasks (depth >= 2: one running, at
 * least one queued ahead), and the moment a result comes back its worker
 * gets the next task. Near the end (no more unsent tasks than workers) a
 * task goes only to a worker holding none, so no task waits behind a busy
 * worker while another one idles. Results are stored by genome id into out[task], so
 * the caller applies them in genome order whatever the arrival order. A
 * result is rejected (logged, counted, never stored) when its generation
 * is not this one (stale), its genome id is unknown, it was already
 * received, or it comes from a worker the task was not given to.
 *
 * Waiting is the transport's job: recv waits a short while (probe +
 * sleep) and reports "nothing yet", so the scheduler never busy-spins. */
#ifndef MM_SCHED_H
#define MM_SCHED_H

#include <stdint.h>

#include "common/result.h"
#include "common/status.h"

typedef struct SchedOps {
    void *ctx;
    /* Hand task `task` to worker `worker`; must not block on the worker. */
    int (*send)(void *ctx, int worker, int task, Status *st);
    /* Wait briefly for one result: *got = 1 with *worker and *res filled,
     * or *got = 0 when none came. Returns 0 or a StatusCode. */
    int (*recv)(void *ctx, int *worker, EvalResult *res, int *got, Status *st);
} SchedOps;

typedef struct SchedStats {
    int64_t sent, accepted;
    int64_t rejected_stale;     /* other generation */
    int64_t rejected_unknown;   /* genome id not in this generation */
    int64_t rejected_duplicate; /* second result for a task */
    int64_t rejected_worker;    /* task was given to another worker */
    int max_in_flight;          /* most tasks held by one worker at once */
} SchedStats;

typedef struct Sched Sched;

/* Creates a scheduler for n_workers >= 1 workers holding up to depth >= 1
 * tasks each. NULL on bad arguments or allocation failure (st says). */
Sched *sched_create(int n_workers, int depth, Status *st);
/* Accepts NULL. */
void sched_destroy(Sched *s);

/* Runs one generation: n_tasks tasks with distinct ids[] and expected
 * costs cost[] (any unit, larger = longer); results go to out[0..n_tasks)
 * by genome id. Returns once every task has its result (0), or at the
 * first transport failure or duplicate id in ids[] (a StatusCode; then
 * sched_in_flight says how many results are still owed). stats may be
 * NULL; it is filled, not accumulated. */
int sched_run(Sched *s, const SchedOps *ops, int n_tasks, const int64_t *ids, const double *cost,
              int32_t generation, EvalResult *out, SchedStats *stats, Status *st);

/* Results still owed by workers after an interrupted sched_run. */
int sched_in_flight(const Sched *s);

#endif
