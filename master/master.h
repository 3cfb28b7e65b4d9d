/* SPDX-License-Identifier: GPL-3.0-or-later */
/* master.h - rank 0 of `metamorph evolve`: NEAT, the farm, checkpoints,
 * history, progress (docs/evolve.md).
 *
 * One generation: hand every genome of the NEAT population to the
 * workers (master/sched) or, with no workers, to the in-process evaluate
 * function; apply the results in genome order; record one history row and
 * the generation's champion; checkpoint every K generations, at the end
 * and after a stop request; advance NEAT.
 *
 * A checkpoint of generation G (G generations completed) holds the NEAT
 * state of generation G-1 *before* its advance, with that generation's
 * genomes and results in /population; resuming calls neat_pop_advance
 * with the stored fitness, so the trajectory is the same as without the
 * interruption.
 *
 * master/ knows no worker/ header: the evaluate function (serial mode) is
 * handed in by the entry point. Not collective except master_run under
 * MPI (it ends by stopping every worker). */
#ifndef MM_MASTER_H
#define MM_MASTER_H

#include <signal.h>
#include <stdint.h>

#include "common/config.h"
#include "common/genome.h"
#include "common/result.h"
#include "common/status.h"
#include "master/neat/neat.h"

/* The [farm] section: how work is handed out. None of it changes results
 * (so none of it is part of the run identity). */
typedef struct FarmParams {
    int queue_depth; /* tasks held per worker: 1 running + (depth-1) queued */
    int poll_us;     /* sleep between probes while waiting for messages */
} FarmParams;

extern const CfgKey farm_cfg_keys[];
extern const int farm_cfg_n_keys;

/* Evaluates one genome in-process (serial mode). Fills *out (genome_id and
 * generation included); returns 0 or a StatusCode (an outside failure:
 * the run stops). Genome-driven trouble is a flag in out, not a failure. */
typedef int (*MasterEvalFn)(void *ctx, uint32_t kind, const Genome *g, int32_t generation,
                            EvalResult *out, Status *st);

typedef struct MasterRun {
    const char *out_dir;     /* exists; DIR/checkpoint.h5 etc. */
    int resume;              /* continue from DIR/checkpoint.h5 */
    int stop_generation;     /* run until this many generations are completed */
    int checkpoint_every;    /* K */
    int quiet;               /* no progress line */
    int step_guard;          /* re-score each generation's champion at a quarter of the step */
    double step_guard_warn;  /* warn when a stage's relative change exceeds this */
    uint64_t seed;           /* run seed (NEAT streams) */
    const NeatParams *neat;
    double cell_limit_penalty; /* [dev]'s: nsga2's objectives carry it as the fitness does */
    int n_inputs, n_outputs; /* GRN: 6, 7 */
    const FarmParams *farm;
    /* run identity, written as root attributes and checked on resume */
    const char *config_hash, *config_text, *config_resolved, *git_rev, *scenario;
    const char *stages;      /* the life cycle, "water:600, land:600" (root attribute) */
    int n_stages;            /* its stages, 1..RESULT_MAX_STAGES: the columns of every
                                per-stage dataset */
    /* serial mode (comm_size() == 1): */
    MasterEvalFn eval;
    void *eval_ctx;
} MasterRun;

typedef enum MasterOutcome {
    MASTER_FINISHED = 0,    /* stop_generation reached, final checkpoint written */
    MASTER_STOPPED = 1,     /* a stop request: checkpointed, not finished */
    MASTER_WRITE_FAILED = 2 /* a checkpoint or timings.csv write failed (disk
                               full, quota, I/O error): the run stopped; the
                               checkpoint on disk is the last good one and no
                               temporary file is left (evolve exits 74) */
} MasterOutcome;

/* Installs SIGUSR1 / SIGTERM / SIGINT handlers that request a stop at the
 * next safe point (after the current generation), and ignores SIGXFSZ (a
 * file-size limit is then a write error: MASTER_WRITE_FAILED). Cannot
 * fail. */
void master_install_signal_handlers(void);
/* Requests the same stop (tests). */
void master_request_stop(void);
/* A stop is also requested once PATH exists (NULL: no file): checked
 * wherever master_stop_requested is, before and after each generation.
 * A signal can be lost (srun drops one that comes while it is still
 * starting its tasks; a program gets one before its handler is in place);
 * a file cannot. PATH is only looked at, never written or removed; the
 * string must outlive the run. */
void master_watch_stop_file(const char *path);
/* Nonzero once a stop was requested (a signal, master_request_stop, the
 * stop file). */
int master_stop_requested(void);

/* Runs (or resumes) the evolution. Refused starts return ST_REFUSED (a
 * checkpoint of another config or format, a checkpoint in DIR without
 * resume) or ST_FORMAT (truncated / corrupt checkpoint; the message names
 * the previous one when it exists), with nothing on disk changed. Under
 * MPI with workers, every worker is sent STOP before it returns, whatever
 * the outcome. *outcome is set on success, and to MASTER_WRITE_FAILED
 * with the ST_IO line ("FILE: cannot write: REASON") when an output file
 * could not be written. */
int master_run(const MasterRun *r, MasterOutcome *outcome, Status *st);

/* Tells every worker to leave its loop (master_run does it; for callers
 * that fail before master_run). */
void master_stop_workers(void);

#endif
