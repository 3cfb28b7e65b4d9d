/* SPDX-License-Identifier: GPL-3.0-or-later */
/* render_cmd.c - `metamorph render (CHECKPOINT [--genome best|ID] |
 * --genome-file F [--config FILE]) --out DIR [options]`: loads the genome
 * and the config it was evolved under, and draws its life
 * (render/render_life.h). Every input is checked before DIR is created, so
 * a refused command changes nothing on disk. */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "app/app.h"
#include "app/cmd.h"
#include "common/config.h"
#include "render/render_life.h"
#include "render/render_load.h"

static const char *const usage =
    "usage: metamorph render (CHECKPOINT [--genome best|ID] | --genome-file F [--config FILE])\n"
    "                        --out DIR [--times S1,S2,...] [--snaps N] [--frames N]\n"
    "                        [--panel PX] [--no-svg] [--no-video] [--set section.key=value]\n";

typedef struct Args {
    const char *checkpoint, *which, *genome_file, *config, *out;
    int help;
    RenderJob job;
} Args;

static int parse_args(int argc, char **argv, Args *a, Status *st)
{
    memset(a, 0, sizeof *a);
    render_job_default(&a->job);
    int no_svg = 0, no_video = 0;
    const char *times = NULL;
    const ArgOpt opts[] = {
        {"--help", ARG_FLAG, &a->help, 0, 0, 0, NULL, NULL},
        {"-h", ARG_FLAG, &a->help, 0, 0, 0, NULL, NULL},
        {"--genome", ARG_STR, &a->which, 0, 0, 0, "best or a genome id", NULL},
        {"--genome-file", ARG_STR, &a->genome_file, 0, 0, 0, "a genome file", NULL},
        {"--config", ARG_STR, &a->config, 0, 0, 0, "a config file", NULL},
        {"--out", ARG_STR, &a->out, 0, 0, 0, "a folder", NULL},
        {"--times", ARG_STR, &times, 0, 0, 0, "comma-separated steps like 150,300,600", NULL},
        {"--snaps", ARG_INT, &a->job.n_snaps, 1, 32, 0, NULL, NULL},
        {"--frames", ARG_INT, &a->job.max_frames, 0, 100000, 0, NULL, NULL},
        {"--panel", ARG_INT, &a->job.panel_px, 16, 2000, 0, NULL, NULL},
        {"--no-svg", ARG_FLAG, &no_svg, 0, 0, 0, NULL, NULL},
        {"--no-video", ARG_FLAG, &no_video, 0, 0, 0, NULL, NULL},
    };
    const ArgSpec spec = {"render",
                          "render (CHECKPOINT [--genome best|ID] | --genome-file F [--config FILE]) "
                          "--out DIR [options]",
                          opts, (int)(sizeof opts / sizeof opts[0]), &a->checkpoint, 1, NULL};
    int rc = args_parse(&spec, argc, argv, st);
    if (rc || a->help)
        return rc;
    a->job.svg = !no_svg;
    a->job.video = !no_video;
    if (times && (rc = args_int_list("render", "--times", times, 0, INT_MAX, a->job.times,
                                     RENDER_MAX_TIMES, &a->job.n_times, st)))
        return rc;
    if (!a->out)
        return st_fail(st, ST_USAGE, "render: --out DIR is required");
    if (!!a->checkpoint == !!a->genome_file)
        return st_fail(st, ST_USAGE, "render: give either a CHECKPOINT or --genome-file F");
    if (a->which && !a->checkpoint)
        return st_fail(st, ST_USAGE, "render: --genome best|ID selects from a CHECKPOINT");
    if (a->config && a->checkpoint)
        return st_fail(st, ST_USAGE,
                       "render: --config is for --genome-file; a checkpoint carries its own "
                       "config (use --set to change a key)");
    if (strlen(a->out) >= RENDER_PATH_MAX - 64)
        return st_fail(st, ST_USAGE, "render: --out path too long");
    snprintf(a->job.out_dir, sizeof a->job.out_dir, "%s", a->out);
    return 0;
}

int cmd_render(int argc, char **argv)
{
    Status st;
    st_clear(&st);
    Args a;
    int rc = parse_args(argc, argv, &a, &st);
    if (!rc && a.help) {
        fputs(usage, stdout);
        return 0;
    }
    if (rc) {
        /* one line; the usage text only when asked for */
        fprintf(stderr, "metamorph: %s (see `metamorph render --help`)\n", st.msg);
        return app_exit_code(rc);
    }
    RenderInput in;
    AppConfig app;
    memset(&app, 0, sizeof app);
    if (a.checkpoint) {
        rc = render_load_checkpoint(a.checkpoint, a.which ? a.which : "best", &in, &st);
        if (!rc) {
            char origin[RENDER_PATH_MAX + 32];
            snprintf(origin, sizeof origin, "%s (config_text)", a.checkpoint);
            rc = app_config_load_text(&app, in.config_text, origin, &st);
        }
    } else {
        rc = render_load_genome_file(a.genome_file, &in, &st);
        if (!rc)
            rc = app_config_load(&app, a.config, &st);
    }
    if (!rc && in.scenario[0] && strcmp(in.scenario, eval_scenario_name(app.eval.scenario)) != 0)
        fprintf(stderr, "metamorph: render: warning: the checkpoint says scenario %s, the config %s; "
                        "drawing %s\n",
                in.scenario, eval_scenario_name(app.eval.scenario),
                eval_scenario_name(app.eval.scenario));
    else if (!rc && in.stages[0]) {
        EvalPlan plan;
        char stages[256];
        if (eval_plan_make(&app.eval, &app.dev, &plan, &st) == 0) {
            eval_plan_text(&plan, stages, sizeof stages);
            if (strcmp(stages, in.stages) != 0)
                fprintf(stderr, "metamorph: render: warning: the checkpoint says stages %s, the config "
                                "%s; drawing %s\n", in.stages, stages, stages);
        }
    }
    if (!rc && (in.genome.n_inputs != DEV_N_INPUTS || in.genome.n_outputs != DEV_N_OUTPUTS))
        rc = st_fail(&st, ST_INVALID, "%s: genome %lld has %d inputs and %d outputs, expected %d and %d",
                     a.checkpoint ? a.checkpoint : a.genome_file, (long long)in.genome.id,
                     (int)in.genome.n_inputs, (int)in.genome.n_outputs, DEV_N_INPUTS, DEV_N_OUTPUTS);
    RenderLifeParams lp = {&app.dev, &app.body, &app.sim, &app.eval, app.run.seed};
    if (!rc)
        rc = render_job_check(&a.job, &lp, &st);
    if (!rc && mkdir(a.out, 0777) != 0 && errno != EEXIST)
        rc = st_fail(&st, ST_IO, "%s: cannot create folder: %s", a.out, strerror(errno));
    RenderSummary *sum = NULL;
    if (!rc) {
        sum = calloc(1, sizeof *sum);
        rc = sum ? render_life(&lp, &in.genome, &a.job, sum, &st)
                 : st_fail(&st, ST_NOMEM, "render: out of memory");
    }
    if (rc) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
    } else {
        for (int i = 0; i < sum->n_files; i++)
            printf("%s\n", sum->files[i]);
        if (sum->video_note[0]) /* no video is not a failed render: exit 0 */
            fprintf(stderr, "metamorph: %s\n", sum->video_note);
        for (int k = 0; k < sum->n_names; k++) {
            const RenderStageInfo *s = &sum->stage[k];
            if (s->frames > 0)
                printf("%s/frames/%s_0000.png .. %04d.png (%d frames)\n", a.out, sum->name[k],
                       s->frames - 1, s->frames);
            else if (!s->valid && s->why)
                printf("%s: no soft body (%s), %d cells\n", sum->name[k], s->why, s->cells);
        }
        if (in.have_scores)
            printf("checkpoint %s: d1 %.17g, d2 %.17g; render: d1 %.17g, d2 %.17g\n", in.where, in.d1,
                   in.d2, sum->stage[0].distance, sum->stage[sum->n_names > 2 ? sum->n_names - 1 : 1].distance);
        EvalPlan plan;
        if (in.have_scores && sum->n_names > 2 && eval_plan_make(&app.eval, &app.dev, &plan, &st) == 0) {
            printf("checkpoint %s: stage distances", in.where);
            for (int k = 0; k < in.n_stages && k < plan.n_stages; k++)
                if (plan.stage[k].scene != EVAL_NO_SCENE)
                    printf(" %.17g", in.stage_distance[k]);
            printf("; render:");
            for (int k = 0; k < sum->n_names; k++)
                printf(" %.17g", sum->stage[k].distance);
            putchar('\n');
        }
    }
    free(sum);
    render_input_free(&in);
    app_config_release(&app);
    return app_exit_code(rc);
}
