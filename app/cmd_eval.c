/* SPDX-License-Identifier: GPL-3.0-or-later */
/* cmd_eval.c - `metamorph eval CONFIG (--genome FILE | --random SEED
 * [--mutations K]) [--generation G] [--write-genome FILE]`: the whole life
 * of one genome, printed as key=value lines (doubles in %.17g, so two runs
 * can be compared bit for bit):
 *   d1 d2 fitness flags cells_larva cells_adult cells_added cells_removed
 *   cells_created seconds
 * followed by masses_larva masses_adult size_ratio sim_seconds scenario
 * genome_id, then the life cycle (stages=water:600, land:600) and for each
 * stage K = 1.. stageK_scene stageK_steps stageK_distance stageK_cells
 * stageK_added stageK_removed stageK_masses stageK_flags stageK_dx stageK_dy
 * stageK_contact_gap stageK_runs (the scene runs made: 1 in water, up to
 * [eval] land_runs on a ground, fewer when they agreed; 0 without a scene
 * or a valid body). `seconds` is the
 * evaluation's CPU time (the only line that changes between identical
 * runs).
 * Exit 0; 2 for a bad flag, config or genome file (one line on stderr);
 * 1 for an internal failure. */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "app/cmd.h"
#include "common/genome_file.h"

#define EVAL_USAGE                                                                                \
    "eval CONFIG (--genome FILE | --random SEED [--mutations K]) [--generation G] "             \
    "[--write-genome FILE]"

typedef struct EvalArgs {
    const char *config, *genome_path, *write_path;
    uint64_t seed, mutations, generation;
    int have_seed, have_mut;
} EvalArgs;

static int parse_args(int argc, char **argv, EvalArgs *a)
{
    memset(a, 0, sizeof *a);
    const ArgOpt opts[] = {
        {"--genome", ARG_STR, &a->genome_path, 0, 0, 0, "a genome file", NULL},
        {"--write-genome", ARG_STR, &a->write_path, 0, 0, 0, "a file name", NULL},
        {"--random", ARG_U64, &a->seed, 0, 18446744073709551615.0, 0, "an unsigned integer seed",
         &a->have_seed},
        {"--mutations", ARG_U64, &a->mutations, 0, 1000000, 0, NULL, &a->have_mut},
        {"--generation", ARG_U64, &a->generation, 0, INT32_MAX, 0, NULL, NULL},
    };
    const ArgSpec spec = {"eval", EVAL_USAGE, opts, (int)(sizeof opts / sizeof opts[0]), &a->config, 1,
                          NULL};
    Status st;
    st_clear(&st);
    if (args_parse(&spec, argc, argv, &st))
        ;
    else if (!a->config)
        st_fail(&st, ST_USAGE, "eval: missing CONFIG (usage: metamorph %s)", EVAL_USAGE);
    else if (!a->genome_path == !a->have_seed)
        st_fail(&st, ST_USAGE, "eval: give exactly one of --genome FILE and --random SEED (usage: "
                "metamorph %s)", EVAL_USAGE);
    else if (a->have_mut && !a->have_seed)
        st_fail(&st, ST_USAGE, "eval: --mutations goes with --random (usage: metamorph %s)", EVAL_USAGE);
    if (!st.code)
        return 0;
    fprintf(stderr, "metamorph: %s\n", st.msg);
    return 2;
}

/* The scene runs each stage made (an observer: the result is the same
 * bits with it). */
typedef struct StageRuns {
    int runs[EVAL_MAX_STAGES];
} StageRuns;

static int note_runs(void *user, const EvalSetup *s, Net *net, int k, const EvalStage *stage,
                     const EvalStageRecord *rec, Status *st)
{
    (void)s, (void)net, (void)stage, (void)st;
    ((StageRuns *)user)->runs[k] = rec->runs;
    return 0;
}

static void print_result(const EvalResult *r, int scenario, const EvalPlan *plan,
                         const StageRuns *runs)
{
    printf("d1=%.17g\nd2=%.17g\nfitness=%.17g\nflags=%u\n", r->d1, r->d2, r->fitness,
           (unsigned)r->flags);
    printf("cells_larva=%d\ncells_adult=%d\ncells_added=%d\ncells_removed=%d\ncells_created=%d\n",
           (int)r->cells_larva, (int)r->cells_adult, (int)r->cells_added, (int)r->cells_removed,
           (int)r->cells_created);
    printf("seconds=%.6f\n", r->cpu_seconds);
    printf("masses_larva=%d\nmasses_adult=%d\nsize_ratio=%.17g\nsim_seconds=%.17g\n",
           (int)r->masses_larva, (int)r->masses_adult, r->size_ratio, r->sim_seconds);
    printf("scenario=%s\ngenome_id=%" PRId64 "\n", eval_scenario_name(scenario), r->genome_id);
    char stages[256];
    eval_plan_text(plan, stages, sizeof stages);
    printf("stages=%s\n", stages);
    for (int k = 0; k < plan->n_stages; k++) {
        const EvalStage *g = &plan->stage[k];
        printf("stage%d_scene=%s\nstage%d_steps=%d\nstage%d_distance=%.17g\nstage%d_cells=%d\n"
               "stage%d_added=%d\nstage%d_removed=%d\nstage%d_masses=%d\nstage%d_flags=%u\n"
               "stage%d_dx=%.17g\nstage%d_dy=%.17g\n",
               k + 1, eval_stage_scene_name(g->scene), k + 1, g->dev_steps, k + 1,
               r->stage_distance[k], k + 1, (int)r->stage_cells[k], k + 1, (int)r->stage_added[k],
               k + 1, (int)r->stage_removed[k], k + 1, (int)r->stage_masses[k], k + 1,
               (unsigned)r->stage_flags[k], k + 1, r->stage_dx[k], k + 1, r->stage_dy[k]);
        printf("stage%d_contact_gap=%.6f\nstage%d_runs=%d\n", k + 1, r->stage_contact_gap[k], k + 1,
               runs->runs[k]);
    }
}

/* The genome to evaluate (--genome or --random), of the evaluator's shape,
 * written to --write-genome when asked. 0, or the exit status after its
 * one line. */
static int load_genome(const EvalArgs *a, const AppConfig *app, Genome *g, Status *st)
{
    int rc = a->genome_path ? genome_file_read(a->genome_path, g, st)
                            : neat_genome_random(&app->neat, DEV_N_INPUTS, DEV_N_OUTPUTS, a->seed,
                                                 (int)a->mutations, g, st);
    if (rc) {
        fprintf(stderr, "metamorph eval: %s\n", st->msg);
        return rc == ST_NOMEM ? 1 : 2;
    }
    if (g->n_inputs != DEV_N_INPUTS || g->n_outputs != DEV_N_OUTPUTS) {
        fprintf(stderr, "metamorph eval: %s: expected %d inputs and %d outputs, found %d and %d\n",
                a->genome_path ? a->genome_path : "--random", DEV_N_INPUTS, DEV_N_OUTPUTS,
                (int)g->n_inputs, (int)g->n_outputs);
        return 2;
    }
    if (a->write_path && genome_file_write(a->write_path, g, st) != 0) {
        fprintf(stderr, "metamorph eval: %s\n", st->msg);
        return 2;
    }
    return 0;
}

int cmd_eval(int argc, char **argv)
{
    EvalArgs a;
    if (parse_args(argc, argv, &a))
        return 2;
    Status st;
    st_clear(&st);
    AppConfig app;
    Genome g;
    genome_init(&g);
    EvalSetup *setup = NULL;
    int code = 0, rc = app_config_load(&app, a.config, &st);
    if (rc) {
        fprintf(stderr, "metamorph eval: %s\n", st.msg);
        code = app_exit_code(rc);
        goto done;
    }
    if ((code = load_genome(&a, &app, &g, &st)))
        goto done;
    setup = eval_setup_create(&app.dev, &app.sim, &app.body, &app.eval, app.run.seed, &st);
    if (!setup) {
        fprintf(stderr, "metamorph eval: %s\n", st.msg);
        code = st.code == ST_NOMEM ? 1 : 2;
        goto done;
    }
    EvalResult r;
    EvalPlan plan;
    StageRuns runs;
    memset(&runs, 0, sizeof runs);
    EvalObserver obs = {.user = &runs, .stage_done = note_runs};
    rc = eval_plan_make(&app.eval, &app.dev, &plan, &st);
    if (!rc)
        rc = eval_genome_plan(setup, &plan, &obs, &g, (int32_t)a.generation, &r, &st);
    if (rc) {
        fprintf(stderr, "metamorph eval: %s\n", st.msg);
        code = rc == ST_CONFIG ? 2 : 1;
    } else {
        print_result(&r, app.eval.scenario, &plan, &runs);
    }
done:
    eval_setup_destroy(setup);
    genome_free(&g);
    app_config_release(&app);
    return code;
}
