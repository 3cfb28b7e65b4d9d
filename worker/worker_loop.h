/* SPDX-License-Identifier: GPL-3.0-or-later */
/* worker_loop.h - ranks 1..N-1 of `metamorph evolve`: receive a task
 * (generation, genome), evaluate it, send the result back, until the
 * master says STOP (docs/evolve.md, "The farm").
 *
 * The result carries the task's genome id and generation whatever the
 * evaluate function wrote there. Waiting is MPI_Iprobe + nanosleep
 * (common/comm), so an idle worker leaves its core to others. A failure
 * (an undecodable task, or the evaluate function failing from outside) is
 * sent to the master as one ERROR line; the worker then drops further
 * tasks until STOP, so every rank reaches MPI_Finalize. SIGUSR1, SIGTERM
 * and SIGINT are ignored by workers: the master decides when to stop.
 * Not collective. */
#ifndef MM_WORKER_LOOP_H
#define MM_WORKER_LOOP_H

#include <stdint.h>

#include "common/genome.h"
#include "common/result.h"
#include "common/status.h"

/* Evaluates g for a task of this kind (common/farm_msg.h FarmTaskKind;
 * kinds below FARM_TASK_N reach it). */
typedef int (*WorkerEvalFn)(void *ctx, uint32_t kind, const Genome *g, int32_t generation,
                            EvalResult *out, Status *st);

/* Makes this process ignore SIGUSR1 / SIGTERM / SIGINT. Cannot fail. */
void worker_ignore_signals(void);

/* Serves tasks until STOP. Returns 0, or the StatusCode of the first
 * failure (already reported to the master) once STOP has come. The
 * number of evaluations done is written to *n_done when non-NULL. */
int worker_loop(WorkerEvalFn fn, void *ctx, long poll_us, int64_t *n_done, Status *st);

#endif
