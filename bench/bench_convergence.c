/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_convergence.c - `metamorph bench convergence CHECKPOINT [--top K]
 * [--csv FILE] [--nudges N] [--nudge EPS]`: do the scores of the genomes
 * evolution keeps converge with the step?
 *
 * The K best genomes of the checkpoint's population (by fitness; ties by
 * their order in the file) are re-scored exactly the way the run scores
 * them (the checkpoint's own resolved config, then --set) at the run's
 * step and at 1/2, 1/4 and 1/8 of it ([sim] dt_scale times the run's
 * dt_scale). Per stage it prints, for each coarser step against the
 * finest: the median and worst relative change |d - d_fine| / d_fine, the
 * sign bias (how many genomes score higher at the coarser step), and how
 * many evaluations change flags; the line `default_vs_quarter` is the
 * issue's acceptance figure (the run's step against a quarter of it).
 *
 * The perturbation test tells step error from chaos: N more evaluations
 * at the run's step with every soft body's node positions moved by up to
 * EPS L (default 1e-9, uniform, fixed seeds 1..N) before its scene; their
 * median and worst relative change against the unperturbed score is the
 * chaos floor. When it is as large as the step change, the step change is
 * the trajectory's sensitivity, not first-order truncation error.
 *
 * A file that is not a metamorph checkpoint is refused with one line
 * (exit 2); nothing is written but --csv. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "bench/bench.h"
#include "bench/bench_util.h"
#include "common/ckpt.h"
#include "common/record.h"
#include "common/schema.h"

#define CV_N_FACTORS 4
static const double cv_factors[CV_N_FACTORS] = {1.0, 0.5, 0.25, 0.125};
#define CV_MAX_TOP 300
#define CV_MAX_NUDGES 32

typedef struct CvArgs {
    const char *checkpoint, *csv;
    int top, nudges;
    double nudge;
} CvArgs;

static int parse_args(int argc, char **argv, CvArgs *a)
{
    *a = (CvArgs){NULL, NULL, 20, 3, 1e-9};
    const ArgOpt opts[] = {
        {"--top", ARG_INT, &a->top, 1, CV_MAX_TOP, 0, NULL, NULL},
        {"--nudges", ARG_INT, &a->nudges, 0, CV_MAX_NUDGES, 0, NULL, NULL},
        {"--nudge", ARG_DOUBLE, &a->nudge, 0.0, 1.0, ARG_LO_OPEN, "a length in (0, 1] L", NULL},
        {"--csv", ARG_STR, &a->csv, 0, 0, 0, "a file name", NULL},
    };
    const ArgSpec spec = {"bench convergence",
                          "bench convergence CHECKPOINT [--top K] [--csv FILE] [--nudges N] [--nudge EPS]",
                          opts, (int)(sizeof opts / sizeof opts[0]), &a->checkpoint, 1, NULL};
    Status st;
    st_clear(&st);
    if (!args_parse(&spec, argc, argv, &st) && !a->checkpoint)
        st_fail(&st, ST_USAGE, "bench convergence: which checkpoint? (usage: metamorph %s)", spec.usage);
    if (st.code) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        return 2;
    }
    return 0;
}

/* |d - ref| / ref; 0 when both are 0; +inf when only ref is 0. */
static double rel_change(double d, double ref)
{
    if (ref > 0.0)
        return fabs(d - ref) / ref;
    return d == ref ? 0.0 : INFINITY;
}


typedef struct CvGenome {
    int64_t id;
    double fitness;
    EvalResult r[CV_N_FACTORS];
    EvalResult nudged[CV_MAX_NUDGES];
} CvGenome;

static double stage_d(const EvalResult *r, int stage)
{
    return stage == 0 ? r->d1 : r->d2;
}

/* The report of one stage: each coarser factor against the finest, the
 * run's step against a quarter of it, and the nudges. */
static void report_stage(const CvGenome *g, int n, int stage, const char *scene, int nudges)
{
    double v[CV_MAX_TOP];
    for (int f = 0; f < CV_N_FACTORS - 1; f++) {
        int higher = 0, flags = 0;
        for (int k = 0; k < n; k++) {
            double d = stage_d(&g[k].r[f], stage), ref = stage_d(&g[k].r[CV_N_FACTORS - 1], stage);
            v[k] = rel_change(d, ref);
            higher += d > ref;
            flags += g[k].r[f].flags != g[k].r[CV_N_FACTORS - 1].flags;
        }
        double med = stats_median(v, n);
        printf("stage %d %-5s step x%-5g vs x%g: median %.3f worst %.3f  higher at the coarser step %d/%d  "
               "flags changed %d\n", stage + 1, scene, cv_factors[f], cv_factors[CV_N_FACTORS - 1], med,
               v[n - 1], higher, n, flags);
    }
    int flags = 0;
    for (int k = 0; k < n; k++) {
        v[k] = rel_change(stage_d(&g[k].r[0], stage), stage_d(&g[k].r[2], stage));
        flags += g[k].r[0].flags != g[k].r[2].flags;
    }
    double med = stats_median(v, n);
    printf("stage %d %-5s default_vs_quarter: median %.3f worst %.3f flags changed %d\n", stage + 1, scene,
           med, v[n - 1], flags);
    if (nudges > 0) {
        int m = 0;
        for (int k = 0; k < n; k++)
            for (int q = 0; q < nudges; q++)
                v[m++ % CV_MAX_TOP] = rel_change(stage_d(&g[k].nudged[q], stage), stage_d(&g[k].r[0], stage));
        m = m > CV_MAX_TOP ? CV_MAX_TOP : m;
        med = stats_median(v, m);
        printf("stage %d %-5s nudged (chaos floor): median %.3g worst %.3g\n", stage + 1, scene, med, v[m - 1]);
    }
}

static int write_csv(const char *path, const CvGenome *g, int n, int nudges, double eps, Status *st)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return st_fail(st, ST_IO, "bench convergence: %s: %s", path, strerror(errno));
    fprintf(f, "genome_id,rank,fitness,run,step_factor,nudge,d1,d2,flags\n");
    for (int k = 0; k < n; k++) {
        for (int q = 0; q < CV_N_FACTORS; q++)
            fprintf(f, "%lld,%d,%.17g,step,%g,0,%.17g,%.17g,%u\n", (long long)g[k].id, k, g[k].fitness,
                    cv_factors[q], g[k].r[q].d1, g[k].r[q].d2, g[k].r[q].flags);
        for (int q = 0; q < nudges; q++)
            fprintf(f, "%lld,%d,%.17g,nudge%d,1,%g,%.17g,%.17g,%u\n", (long long)g[k].id, k, g[k].fitness,
                    q + 1, eps, g[k].nudged[q].d1, g[k].nudged[q].d2, g[k].nudged[q].flags);
    }
    if (fclose(f))
        return st_fail(st, ST_IO, "bench convergence: %s: %s", path, strerror(errno));
    return 0;
}



/* One genome scored at each step factor (sim's dt_scale times the run's,
 * restored after) and under each nudge (the evaluator's perturbation
 * hook, off after). */
static int score_genome(EvalSetup *es, SimParams *sim, const Genome *gen, const CvArgs *a, CvGenome *g,
                        Status *st)
{
    const double base_scale = sim->dt_scale;
    int rc = 0;
    for (int q = 0; q < CV_N_FACTORS && !rc; q++) {
        sim->dt_scale = base_scale * cv_factors[q];
        rc = eval_genome(es, gen, 0, &g->r[q], st);
    }
    sim->dt_scale = base_scale;
    for (int q = 0; q < a->nudges && !rc; q++) {
        es->nudge = a->nudge;
        es->nudge_seed = (uint64_t)q + 1;
        rc = eval_genome(es, gen, 0, &g->nudged[q], st);
    }
    es->nudge = 0.0;
    return rc;
}

int bench_convergence(int argc, char **argv)
{
    CvArgs a;
    int rc = parse_args(argc, argv, &a);
    if (rc)
        return rc;
    Status st;
    st_clear(&st);
    BenchBest best;
    CvGenome *g = NULL;
    EvalSetup *es = NULL;
    Genome gen;
    genome_init(&gen);
    if ((rc = bench_best_load(&best, a.checkpoint, a.top, &st)))
        goto out;
    AppConfig *app = &best.app;
    const int top = best.top;
    g = calloc((size_t)(top > 0 ? top : 1), sizeof *g);
    if (!g) {
        rc = st_fail(&st, ST_NOMEM, "bench convergence: out of memory");
        goto out;
    }
    es = eval_setup_create(&app->dev, &app->sim, &app->body, &app->eval, app->run.seed, &st);
    if (!es) {
        rc = st.code;
        goto out;
    }
    const int scen = app->eval.scenario;
    const char *scene1 = (scen == EVAL_WATER2LAND || scen == EVAL_WATER) ? "water" : "land";
    const char *scene2 = scen == EVAL_WATER2LAND ? "land" : scen == EVAL_LAND2WATER ? "water" : scene1;
    printf("bench convergence: %s, scenario %s, top %d of %d genomes, steps x1 x0.5 x0.25 x0.125 of the "
           "run's, %d nudges of %g L\n", a.checkpoint, eval_scenario_name(scen), top, best.n, a.nudges, a.nudge);
    for (int k = 0; k < top; k++) {
        if ((rc = bench_best_genome(&best, k, &gen, &st)))
            break;
        g[k].id = gen.id;
        g[k].fitness = best.fitness[best.order[k]];
        if ((rc = score_genome(es, &app->sim, &gen, &a, &g[k], &st)))
            break;
        printf("  #%-3d genome %-8lld fitness %-9.4g d1 %9.4g %9.4g %9.4g %9.4g   d2 %9.4g %9.4g %9.4g %9.4g\n",
               k + 1, (long long)g[k].id, g[k].fitness, g[k].r[0].d1, g[k].r[1].d1, g[k].r[2].d1, g[k].r[3].d1,
               g[k].r[0].d2, g[k].r[1].d2, g[k].r[2].d2, g[k].r[3].d2);
        fflush(stdout);
    }
    if (rc)
        goto out;
    int specialist = scen == EVAL_WATER || scen == EVAL_LAND;
    report_stage(g, top, 0, scene1, a.nudges);
    if (!specialist)
        report_stage(g, top, 1, scene2, a.nudges);
    if (a.csv)
        rc = write_csv(a.csv, g, top, a.nudges, a.nudge, &st);
out:
    if (rc)
        fprintf(stderr, "metamorph: %s\n", st.msg);
    genome_free(&gen);
    eval_setup_destroy(es);
    free(g);
    bench_best_release(&best);
    return rc ? bench_best_exit(rc) : 0;
}
