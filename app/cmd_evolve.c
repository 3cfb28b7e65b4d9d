/* SPDX-License-Identifier: GPL-3.0-or-later */
/* cmd_evolve.c - `metamorph evolve CONFIG --out DIR [--resume]
 * [--generations N] [--seed S] [--quiet] [--stop-file PATH] [--set k=v]`:
 * the glue between the master (master/, NEAT + farm + checkpoints) and the evaluation
 * (worker/evaluate), the one place that knows both (master/ and worker/ never
 * include each other: tools/check-layers.sh).
 *
 * Rank 0 is the master; ranks 1..N-1 serve evaluations; with one rank the
 * master evaluates in-process. Exit status: 0 finished, 2 bad config /
 * usage / refused start, 99 checkpointed but not finished (a signal, or
 * --stop-file's file appeared), 74 (EVOLVE_EXIT_WRITE_FAILED) an output
 * could not be written, 1 other failures. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "app/app.h"
#include "app/cmd.h"
#include "common/comm.h"
#include "common/log.h"
#include "common/farm_msg.h"
#include "common/version.h"
#include "master/master.h"
#include "worker/evaluate/eval.h"
#include "worker/worker_loop.h"

/* The evaluations a rank serves: the run's own, and the step guard's at
 * a quarter of the run's step (a copy of [sim] with dt_scale x 1/4). */
typedef struct Evaluator {
    SimParams guard_sim;
    EvalSetup *run, *guard;
} Evaluator;

static void evaluator_release(Evaluator *e)
{
    eval_setup_destroy(e->run);
    eval_setup_destroy(e->guard);
    memset(e, 0, sizeof *e);
}

static int evaluator_create(Evaluator *e, const AppConfig *app, Status *st)
{
    memset(e, 0, sizeof *e);
    e->guard_sim = app->sim;
    e->guard_sim.dt_scale *= FARM_STEP_GUARD_FACTOR;
    e->run = eval_setup_create(&app->dev, &app->sim, &app->body, &app->eval, app->run.seed, st);
    if (e->run)
        e->guard = eval_setup_create(&app->dev, &e->guard_sim, &app->body, &app->eval, app->run.seed, st);
    if (e->run && e->guard)
        return 0;
    evaluator_release(e);
    return st->code ? st->code : ST_INVALID;
}

static int eval_adapter(void *ctx, uint32_t kind, const Genome *g, int32_t generation, EvalResult *out,
                        Status *st)
{
    const Evaluator *e = ctx;
    return eval_genome(kind == FARM_TASK_STEP_GUARD ? e->guard : e->run, g, generation, out, st);
}

/* A worker whose setup failed answers every task with that failure, so
 * the master stops the run with the worker's line instead of hanging. */
static char g_setup_error[1024];

static int eval_unavailable(void *ctx, uint32_t kind, const Genome *g, int32_t generation,
                            EvalResult *out, Status *st)
{
    (void)ctx, (void)kind, (void)g, (void)generation, (void)out;
    return st_fail(st, ST_INVALID, "evaluation setup failed: %s", g_setup_error);
}

typedef struct EvolveArgs {
    const char *config, *out;
    int resume, quiet;
    long generations; /* -1: the config's */
    const char *seed;      /* NULL: the config's */
    const char *stop_file; /* NULL: none */
} EvolveArgs;

static int parse_args(int argc, char **argv, EvolveArgs *a, Status *st)
{
    memset(a, 0, sizeof *a);
    int generations = -1;
    const ArgOpt opts[] = {
        {"--out", ARG_STR, &a->out, 0, 0, 0, "a folder", NULL},
        {"--resume", ARG_FLAG, &a->resume, 0, 0, 0, NULL, NULL},
        {"--quiet", ARG_FLAG, &a->quiet, 0, 0, 0, NULL, NULL},
        {"--generations", ARG_INT, &generations, 1, 10000000, 0, NULL, NULL},
        {"--seed", ARG_STR, &a->seed, 0, 0, 0, "a seed", NULL},
        {"--stop-file", ARG_STR, &a->stop_file, 0, 0, 0, "a file path", NULL},
    };
    const char *usage = "evolve CONFIG --out DIR [--resume] [--generations N] [--seed S] [--quiet] "
                        "[--stop-file PATH] [--set k=v]";
    const ArgSpec spec = {"evolve", usage, opts, (int)(sizeof opts / sizeof opts[0]), &a->config, 1,
                          NULL};
    int rc = args_parse(&spec, argc, argv, st);
    a->generations = generations;
    if (rc)
        return rc;
    if (!a->config)
        return st_fail(st, ST_USAGE, "evolve: usage: metamorph %s", usage);
    if (!a->out)
        return st_fail(st, ST_USAGE, "evolve: --out DIR is required");
    return 0;
}

/* A checkpoint or timings.csv write failed (disk full, quota, I/O
 * error): one line "FILE: cannot write: REASON", the temporary file
 * removed, the last checkpoint intact. Not 99: resuming as it is would fail
 * the same way, so a batch script must not requeue it (74 is sysexits.h's
 * EX_IOERR). */
#define EVOLVE_EXIT_WRITE_FAILED 74

static int exit_code(int code)
{
    if (code == ST_OK)
        return 0;
    if (code == ST_CONFIG || code == ST_USAGE || code == ST_REFUSED || code == ST_FORMAT)
        return 2;
    return 1;
}

/* mkdir -p */
static int make_dir(const char *path, Status *st)
{
    char p[4096];
    snprintf(p, sizeof p, "%s", path);
    for (char *c = p + 1; *c; c++)
        if (*c == '/') {
            *c = 0;
            mkdir(p, 0755);
            *c = '/';
        }
    if (mkdir(p, 0755) != 0 && errno != EEXIST)
        return st_fail(st, ST_IO, "evolve: cannot create --out %s: %s", path, strerror(errno));
    struct stat sb;
    if (stat(p, &sb) != 0 || !S_ISDIR(sb.st_mode))
        return st_fail(st, ST_IO, "evolve: --out %s is not a folder", path);
    return 0;
}

static int run_master(const EvolveArgs *a, AppConfig *app, Evaluator *setup, Status *st, int *code)
{
    char hash[32];
    snprintf(hash, sizeof hash, "%016llx", (unsigned long long)cfg_identity_hash(&app->set));
    char *resolved = cfg_dump_string(&app->set, 1);
    if (!resolved)
        return st_fail(st, ST_NOMEM, "evolve: out of memory");
    EvalPlan plan;
    char stages[256];
    if (eval_plan_make(&app->eval, &app->dev, &plan, st)) { /* resolved at load: not expected */
        free(resolved);
        master_stop_workers();
        *code = exit_code(st->code);
        return st->code;
    }
    eval_plan_text(&plan, stages, sizeof stages);
    MasterRun r;
    memset(&r, 0, sizeof r);
    r.out_dir = a->out;
    r.resume = a->resume;
    r.stop_generation = a->generations > 0 ? (int)a->generations : app->run.generations;
    r.checkpoint_every = app->run.checkpoint_every;
    r.quiet = app->run.quiet;
    r.step_guard = app->run.step_guard;
    r.step_guard_warn = app->run.step_guard_warn;
    r.seed = app->run.seed;
    r.neat = &app->neat;
    r.cell_limit_penalty = app->dev.cell_limit_penalty;
    r.n_inputs = DEV_N_INPUTS;
    r.n_outputs = DEV_N_OUTPUTS;
    r.farm = &app->farm;
    r.config_hash = hash;
    r.config_text = app->text ? app->text : "";
    r.config_resolved = resolved;
    r.git_rev = mm_git_rev();
    r.scenario = eval_scenario_name(app->eval.scenario);
    r.stages = stages;
    r.n_stages = plan.n_stages;
    r.eval = setup ? eval_adapter : NULL;
    r.eval_ctx = setup;
    master_install_signal_handlers();
    master_watch_stop_file(a->stop_file);
    MasterOutcome outcome = MASTER_FINISHED;
    int rc = master_run(&r, &outcome, st);
    free(resolved);
    if (rc)
        *code = outcome == MASTER_WRITE_FAILED ? EVOLVE_EXIT_WRITE_FAILED : exit_code(rc);
    else
        *code = outcome == MASTER_STOPPED ? 99 : 0;
    return rc;
}

int cmd_evolve(int argc, char **argv)
{
    Status st;
    st_clear(&st);
    int rc = comm_init(&argc, &argv, &st);
    if (rc) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        return 1;
    }
    int rank = comm_rank(), size = comm_size();
    if (rank > 0)
        worker_ignore_signals(); /* before anything slow: the master decides */
    /* srun with an MPI plugin this MPI does not speak starts every task as
     * a singleton: N masters writing one folder. Refuse before touching it. */
    const char *step_tasks = getenv("SLURM_STEP_NUM_TASKS");
    if (size == 1 && step_tasks && atol(step_tasks) > 1) {
        const char *procid = getenv("SLURM_PROCID");
        if (!procid || strcmp(procid, "0") == 0)
            fprintf(stderr,
                    "metamorph: evolve: MPI world of 1 process in a %ld-task Slurm step "
                    "(SLURM_STEP_NUM_TASKS): every task would be a master writing the same "
                    "--out; the srun MPI plugin likely does not match this MPI (srun "
                    "--mpi=list; Open MPI 4 wants --mpi=pmix)\n",
                    atol(step_tasks));
        comm_finalize();
        return 2;
    }
    EvolveArgs a;
    AppConfig app;
    Evaluator ev, *setup = NULL;
    int code = 0;
    memset(&app, 0, sizeof app);
    rc = parse_args(argc, argv, &a, &st);
    if (!rc)
        rc = app_config_load(&app, a.config, &st);
    if (!rc && a.seed) {
        char set[128];
        snprintf(set, sizeof set, "run.seed=%s", a.seed);
        rc = cfg_apply_override(&app.set, set, &st);
        if (rc)
            snprintf(st.msg, sizeof st.msg, "evolve: --seed: expected an unsigned integer, found '%s'",
                     a.seed);
    }
    if (!rc && a.quiet)
        app.run.quiet = 1;
    /* Every rank reads the same file and arguments, so a bad config fails
     * everywhere the same way; only rank 0 says so. */
    if (!rc && (size == 1 || rank > 0)) {
        rc = evaluator_create(&ev, &app, &st);
        setup = rc ? NULL : &ev;
    }
    if (rank == 0) {
        if (!rc)
            rc = make_dir(a.out, &st);
        if (!rc)
            rc = run_master(&a, &app, setup, &st, &code);
        else {
            master_stop_workers();
            code = exit_code(rc);
        }
        if (rc)
            fprintf(stderr, "metamorph: %s\n", st.msg);
    } else if (!rc) {
        rc = worker_loop(eval_adapter, setup, app.farm.poll_us, NULL, &st);
        if (rc)
            log_error("%s", st.msg);
        code = rc ? 1 : 0;
    } else {
        /* The master fails the same way and sends STOP; wait for it. */
        Status ws;
        snprintf(g_setup_error, sizeof g_setup_error, "%s", st.msg);
        worker_loop(eval_unavailable, NULL, 1000, NULL, &ws);
        code = exit_code(rc);
    }
    if (setup)
        evaluator_release(setup);
    app_config_release(&app);
    comm_finalize();
    return code;
}
