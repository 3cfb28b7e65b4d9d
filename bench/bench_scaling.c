/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_scaling.c - `metamorph bench scaling [CONFIG] [--csv FILE]
 * [--scene water|land] [--png FILE] [--all FILE]`: does a bigger body go
 * further?
 *
 * Bodies: for n = 8, 16, 32, 64, 128, 256 cells, the n points of a
 * triangular lattice of spacing one diameter (the packing development
 * makes) nearest the centre of a 2:1 ellipse, i.e. geometrically similar
 * elongated bodies, turned into soft bodies by the evaluator's own path
 * (worker/body: Delaunay, link rule, pruning, S0, outline).
 *
 * Gaits: every cell gets the same period T and a phase that makes a
 * travelling wave along the body's long axis,
 *     phi_i = s 2 pi w (x_i - x_min) / length  (+ pi above the axis for a
 *     bending wave), s = +-1 (direction),
 * over a grid of 5 periods (log-spaced over [sim] period_min..period_max)
 * x 4 wave numbers w (0.5, 1, 1.5, 2 waves per body length) x 2
 * directions x 2 modes (compression, bending): 80 gaits per body and
 * scene, each scored exactly as an evaluation scores a stage of that
 * scene (eval_score_mesh: warm-up + evaluation, the scene's distance
 * rule, on land up to [eval] land_runs nudged runs scored by
 * land_statistic, stopped by land_agree).
 *
 * Output: a table and CSV `scene,cells,best_distance,best_period,
 * best_waves,n_strain,n_nonfinite` (best over the grid; how many gaits
 * ended STRAIN or NONFINITE), then the lines
 *     alpha_water=A alpha_land=B land_over_water=R
 * alpha: least-squares slope of log(best distance) against log(cells) over
 * 16..256 cells; R: median over 32..256 cells of land / water. --all
 * writes every gait's row; --png plots the CSV (tools/plot_scaling.py). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench_util.h"
#include "app/app.h"
#include "bench/bench.h"
#include "worker/body/body.h"
#include "worker/evaluate/eval.h"

#define SC_PI 3.14159265358979323846
#define SC_N_SIZES 6
#define SC_N_PERIODS 5
#define SC_N_WAVES 4
static const int sc_sizes[SC_N_SIZES] = {8, 16, 32, 64, 128, 256};
static const double sc_waves[SC_N_WAVES] = {0.5, 1.0, 1.5, 2.0};

typedef struct ScRow {
    int scene, cells, masses;
    double best, best_period, best_waves;
    int best_dir, best_mode, n_strain, n_nonfinite;
} ScRow;

/* Least-squares slope of log d against log n over rows with n >= 16. */
static double slope(const ScRow *r, int nr)
{
    /* a scene left out by --scene has no rows: no slope */
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int k = 0;
    for (int i = 0; i < nr; i++) {
        if (r[i].cells < 16 || !(r[i].best > 0.0))
            continue;
        double lx = log(r[i].cells), ly = log(r[i].best);
        sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
        k++;
    }
    if (k < 2)
        return NAN;
    return (k * sxy - sx * sy) / (k * sxx - sx * sx);
}

static int parse_args(int argc, char **argv, const char **config, const char **csv, const char **png,
                      const char **all, const char **scene)
{
    const ArgOpt opts[] = {
        {"--csv", ARG_STR, csv, 0, 0, 0, "a file name", NULL},
        {"--png", ARG_STR, png, 0, 0, 0, "a file name", NULL},
        {"--all", ARG_STR, all, 0, 0, 0, "a file name", NULL},
        {"--scene", ARG_CHOICE, scene, 0, 0, 0, "water|land", NULL},
    };
    const ArgSpec spec = {"bench scaling",
                          "bench scaling [CONFIG] [--scene water|land] [--csv FILE] [--png FILE] [--all FILE]",
                          opts, (int)(sizeof opts / sizeof opts[0]), config, 1, NULL};
    Status st;
    st_clear(&st);
    if (args_parse(&spec, argc, argv, &st)) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        return 2;
    }
    return 0;
}

/* What every row of the table shares: the config, the work space, the
 * period grid, the --all file. */
typedef struct ScCtx {
    const AppConfig *app;
    EvalSetup *es; /* its body work, mesh and world; scores the way evaluations do */
    FILE *fa;
    double periods[SC_N_PERIODS];
} ScCtx;

/* Every gait of the grid on the mesh (x from xmin over len, ymid the
 * split of the bending mode) into r's best. 0, or the exit status after
 * its line. */
static int run_grid(ScCtx *c, int scene, double xmin, double len, double ymid, ScRow *r, Status *st)
{
    BodyMesh *mesh = c->es->mesh;
    /* a stage of this scene, scored as the config scores one ([eval] land_runs on land) */
    EvalStage stage = {.scene = scene};
    eval_stage_runs(&c->app->eval, &stage);
    for (int pk = 0; pk < SC_N_PERIODS; pk++)
        for (int wk = 0; wk < SC_N_WAVES; wk++)
            for (int dir = -1; dir <= 1; dir += 2)
                for (int mode = 0; mode < 2; mode++) {
                    for (int i = 0; i < mesh->n_nodes; i++) {
                        mesh->period[i] = c->periods[pk];
                        mesh->phase[i] = dir * 2.0 * SC_PI * sc_waves[wk] * (mesh->px[i] - xmin) / len;
                        if (mode == 1 && mesh->py[i] > ymid)
                            mesh->phase[i] += SC_PI;
                    }
                    EvalStageRecord rec;
                    int rc = eval_score_mesh(c->es, &stage, &rec, st);
                    if (rc) {
                        fprintf(stderr, "metamorph: bench scaling: %s\n", st->msg);
                        return app_exit_code(rc);
                    }
                    r->n_strain += (rec.flags & SIM_FLAG_STRAIN) != 0;
                    r->n_nonfinite += (rec.flags & SIM_FLAG_NONFINITE) != 0;
                    if (c->fa)
                        fprintf(c->fa, "%s,%d,%d,%.6g,%.6g,%d,%s,%.9g,%u\n", sim_scene_name(scene),
                                r->cells, mesh->n_nodes, c->periods[pk], sc_waves[wk], dir,
                                mode ? "bending" : "compression", rec.distance, rec.flags);
                    if (rec.distance > r->best) {
                        r->best = rec.distance;
                        r->best_period = c->periods[pk];
                        r->best_waves = sc_waves[wk];
                        r->best_dir = dir;
                        r->best_mode = mode;
                    }
                }
    return 0;
}

/* The n-cell body's row in scene: built, run over the grid, printed. 0,
 * or the exit status after its line. */
static int scale_row(ScCtx *c, int scene, int n, ScRow *r, Status *st)
{
    BodyMesh *mesh = c->es->mesh;
    double x[BODY_MAX_NODES], y[BODY_MAX_NODES], u[BODY_MAX_NODES];
    bench_ellipse_body(n, 2.0, x, y);
    for (int i = 0; i < n; i++)
        u[i] = 0.5;
    BodyEmbryo be = {n, x, y, u, u};
    if (body_build(&c->app->body, &c->app->sim, &be, c->app->dev.link_factor, c->es->body_work, mesh, st) ||
        !mesh->valid) {
        fprintf(stderr, "metamorph: bench scaling: no body of %d cells: %s\n", n,
                mesh->valid ? st->msg : body_reason_name(mesh->reason));
        return 1;
    }
    double xmin = INFINITY, xmax = -INFINITY, ymid = 0.0;
    for (int i = 0; i < mesh->n_nodes; i++) {
        xmin = mesh->px[i] < xmin ? mesh->px[i] : xmin;
        xmax = mesh->px[i] > xmax ? mesh->px[i] : xmax;
        ymid += mesh->py[i] / mesh->n_nodes;
    }
    double len = xmax - xmin > 1.0 ? xmax - xmin : 1.0;
    *r = (ScRow){scene, n, mesh->n_nodes, -1.0, 0, 0, 0, 0, 0, 0};
    int rc = run_grid(c, scene, xmin, len, ymid, r, st);
    if (rc)
        return rc;
    printf("%-6s %5d %6d %9.3f %8.3f %6.2g %4d %-11s %7d %7d\n", sim_scene_name(scene), n, r->masses,
           r->best, r->best_period, r->best_waves, r->best_dir, r->best_mode ? "bending" : "compression",
           r->n_strain, r->n_nonfinite);
    fflush(stdout);
    return 0;
}

/* The CSV: one line per row that was run. 0 or 1 after its line. */
static int write_csv(const char *csv, const ScRow *rows, int nr)
{
    FILE *f = fopen(csv, "w");
    if (!f) {
        fprintf(stderr, "metamorph: bench scaling: %s: %s\n", csv, strerror(errno));
        return 1;
    }
    fprintf(f, "scene,cells,best_distance,best_period,best_waves,n_strain,n_nonfinite\n");
    for (int i = 0; i < nr; i++)
        if (rows[i].masses > 0) /* not a scene left out by --scene */
            fprintf(f, "%s,%d,%.9g,%.6g,%.6g,%d,%d\n", sim_scene_name(rows[i].scene), rows[i].cells,
                    rows[i].best, rows[i].best_period, rows[i].best_waves, rows[i].n_strain,
                    rows[i].n_nonfinite);
    if (fclose(f)) {
        fprintf(stderr, "metamorph: bench scaling: %s: %s\n", csv, strerror(errno));
        return 1;
    }
    return 0;
}

int bench_scaling(int argc, char **argv)
{
    const char *config = NULL, *csv = NULL, *png = NULL, *all = NULL, *only = NULL;
    int rc = parse_args(argc, argv, &config, &csv, &png, &all, &only);
    if (rc)
        return rc;
    AppConfig app;
    Status st;
    st_clear(&st);
    ScCtx c = {&app, NULL, NULL, {0}};
    if (app_config_load(&app, config, &st)) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        rc = app_exit_code(st.code);
        goto out;
    }
    const SimParams *sp = &app.sim;
    c.es = eval_setup_create(&app.dev, &app.sim, &app.body, &app.eval, app.run.seed, &st);
    c.fa = all ? fopen(all, "w") : NULL;
    if (!c.es || (all && !c.fa)) {
        fprintf(stderr, "metamorph: bench scaling: %s\n", !c.es ? st.msg : strerror(errno));
        rc = 1;
        goto out;
    }
    if (c.fa)
        fprintf(c.fa, "scene,cells,masses,period,waves,direction,mode,distance,flags\n");
    for (int k = 0; k < SC_N_PERIODS; k++)
        c.periods[k] = sp->period_min * pow(sp->period_max / sp->period_min, k / (SC_N_PERIODS - 1.0));
    ScRow rows[2 * SC_N_SIZES];
    int nr = 0;
    printf("%-6s %5s %6s %9s %8s %6s %4s %-11s %7s %7s\n", "scene", "cells", "masses", "best_L", "period_s",
           "waves", "dir", "mode", "strain", "nonfin");
    for (int scene = SIM_SCENE_WATER; scene <= SIM_SCENE_LAND && !rc; scene++)
        for (int si = 0; si < SC_N_SIZES && !rc; si++) {
            int n = sc_sizes[si];
            if (only && strcmp(only, sim_scene_name(scene)) != 0)
                rows[nr++] = (ScRow){scene, n, 0, 0.0, 0, 0, 0, 0, 0, 0};
            else
                rc = scale_row(&c, scene, n, &rows[nr++], &st);
        }
    if (rc)
        goto out;
    double aw = slope(rows, SC_N_SIZES), al = slope(rows + SC_N_SIZES, SC_N_SIZES);
    double ratio[SC_N_SIZES];
    int nq = 0;
    for (int si = 0; si < SC_N_SIZES; si++)
        if (sc_sizes[si] >= 32 && rows[si].best > 0.0 && rows[SC_N_SIZES + si].best > 0.0)
            ratio[nq++] = rows[SC_N_SIZES + si].best / rows[si].best;
    double med = stats_median(ratio, nq);
    if (csv && (rc = write_csv(csv, rows, nr)))
        goto out;
    printf("alpha_water=%.3f alpha_land=%.3f land_over_water=%.3f\n", aw, al, med);
    if (png && csv) {
        char cmd[8192];
        snprintf(cmd, sizeof cmd, "/usr/bin/python3 tools/plot_scaling.py '%s' '%s'", csv, png);
        if (system(cmd) != 0) {
            fprintf(stderr, "metamorph: bench scaling: plotting %s failed\n", png);
            rc = 1;
        }
    } else if (png) {
        fprintf(stderr, "metamorph: bench scaling: --png needs --csv\n");
        rc = 2;
    }
out:
    if (c.fa)
        fclose(c.fa);
    eval_setup_destroy(c.es);
    app_config_release(&app);
    return rc;
}
