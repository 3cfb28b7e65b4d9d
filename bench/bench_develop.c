/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_develop.c - `metamorph bench develop [CONFIG] [--csv FILE]
 * [--reps N] [--screen N]`: the cost of 1200 development steps
 * (dev.larva_steps + dev.adult_steps) by final cell count, split into
 * triangulation (CGAL + the Delaunay certificate + links), disc physics,
 * GRN evaluation and the rest (update rules, one-piece checks).
 *
 * Genomes: NEAT-like random GRNs (every input linked to every output,
 * weights uniform in [-3, 3], stream (seed 1, 0, k, RNG_PURPOSE_BENCH)),
 * screened once; the first of each final-size class (<= 32, <= 64, <= 128,
 * < 250, >= 250 cells) is timed reps times. Prints min and median per
 * class (process CPU time, and wall time with its split from dev_times);
 * the CSV has one row per timed repetition. On a shared machine the wall
 * split includes preemption: compare minima, not single runs. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app/app.h"
#include "bench/bench.h"
#include "bench/bench_util.h"
#include "common/genome.h"
#include "common/net.h"
#include "common/rng.h"
#include "worker/develop/dev.h"

static void bench_genome(Genome *g, int64_t k)
{
    Rng r;
    rng_stream(&r, 1, 0, (uint64_t)k, RNG_PURPOSE_BENCH);
    genome_init(g);
    if (genome_make_io(g, DEV_N_INPUTS, DEV_N_OUTPUTS, 1, ACT_SIGNED_SIGMOID) != 0)
        return;
    int64_t innov = 0;
    for (int i = 0; i < DEV_N_INPUTS; i++)
        for (int j = 0; j < DEV_N_OUTPUTS; j++)
            genome_add_conn(g, ++innov, i, DEV_N_INPUTS + j, rng_range(&r, -3, 3), 1);
}

enum { N_CLASS = 5 };

/* The first genome of each cell-count class (<= 32, 64, 128, 249 and
 * more cells, at least 8) among the first `screen` benchmark genomes;
 * pick[c] = -1 when none. 0, or a dev_run failure (st set). */
static int screen_genomes(const AppConfig *app, DevEmbryo *e, int screen, int64_t pick[N_CLASS],
                          Status *st)
{
    const int steps = app->dev.larva_steps + app->dev.adult_steps;
    const int upper[N_CLASS] = {32, 64, 128, 249, 1 << 30};
    for (int c = 0; c < N_CLASS; c++)
        pick[c] = -1;
    int rc = 0;
    for (int64_t k = 0; k < screen && rc == 0; k++) {
        Genome g;
        Net net;
        bench_genome(&g, k);
        if (net_build(&net, &g, app->dev.sigmoid_slope, app->dev.max_cells, st) == 0) {
            dev_reset(e);
            rc = dev_run(e, &net, steps, st);
            int n = dev_n_cells(e), c = 0;
            while (n > upper[c])
                c++;
            if (pick[c] < 0 && n >= 8)
                pick[c] = k;
            net_free(&net);
        }
        genome_free(&g);
    }
    return rc;
}

/* Per-repeat times of one genome's development, ms. */
typedef struct DevTimesMs {
    double *tot, *tri, *phy, *nw, *oth, *cpu;
} DevTimesMs;

/* Develops genome k reps times, one CSV row each, and prints its table
 * row. 0, or a dev_run failure. */
static int time_genome(const AppConfig *app, DevEmbryo *e, int64_t k, int reps, DevTimesMs *m,
                       FILE *out, Status *st)
{
    const int steps = app->dev.larva_steps + app->dev.adult_steps;
    Genome g;
    Net net;
    bench_genome(&g, k);
    if (net_build(&net, &g, app->dev.sigmoid_slope, app->dev.max_cells, st) != 0) {
        genome_free(&g);
        return 0;
    }
    int cells = 0, created = 0, rc = 0;
    int64_t ntri = 0, ncert = 0;
    for (int r = 0; r < reps && rc == 0; r++) {
        dev_reset(e);
        dev_set_timing(e, 1);
        double t0 = clock_wall_s(), c0 = clock_process_cpu_s();
        rc = dev_run(e, &net, steps, st);
        double c1 = clock_process_cpu_s(), t1 = clock_wall_s();
        DevTimes t = dev_times(e);
        m->tot[r] = 1e3 * (t1 - t0);
        m->cpu[r] = 1e3 * (c1 - c0);
        m->tri[r] = 1e3 * t.triangulate;
        m->phy[r] = 1e3 * t.physics;
        m->nw[r] = 1e3 * t.network;
        m->oth[r] = 1e3 * t.other;
        cells = dev_n_cells(e);
        created = dev_cells_created(e);
        ntri = t.n_triangulations;
        ncert = t.n_flip_repairs;
        if (out)
            fprintf(out, "%lld,%d,%d,%lld,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", (long long)k, cells,
                    created, (long long)ntri, m->cpu[r], m->tot[r], m->tri[r], m->phy[r], m->nw[r],
                    m->oth[r]);
    }
    double mn = stats_min(m->tot, reps), cmn = stats_min(m->cpu, reps);
    printf("%8lld %6d %8d %6lld %6lld | %8.3f %8.3f %8.3f | %8.3f %8.3f %8.3f %8.3f\n",
           (long long)k, cells, created, (long long)ntri, (long long)ncert, cmn, mn,
           stats_median(m->tot, reps), stats_median(m->tri, reps), stats_median(m->phy, reps),
           stats_median(m->nw, reps), stats_median(m->oth, reps));
    net_free(&net);
    genome_free(&g);
    return rc;
}

int bench_develop(int argc, char **argv)
{
    const char *csv = NULL, *config = NULL;
    int reps = 7, screen = 3000;
    const ArgOpt opts[] = {
        {"--csv", ARG_STR, &csv, 0, 0, 0, "a file name", NULL},
        {"--reps", ARG_INT, &reps, 1, 1000, 0, NULL, NULL},
        {"--screen", ARG_INT, &screen, 1, 10000000, 0, NULL, NULL},
    };
    const ArgSpec spec = {"bench develop", "bench develop [CONFIG] [--csv FILE] [--reps N] [--screen N]",
                          opts, 3, &config, 1, NULL};
    if (app_args(&spec, argc, argv))
        return 2;
    AppConfig app;
    Status st;
    st_clear(&st);
    DevEmbryo *e = NULL;
    FILE *out = NULL;
    DevTimesMs m = {0};
    double **cols[6] = {&m.tot, &m.tri, &m.phy, &m.nw, &m.oth, &m.cpu};
    int rc = 0, code = 0;
    if (app_config_load(&app, config, &st) != 0) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        code = app_exit_code(st.code);
        goto done;
    }
    e = dev_create(&app.dev, &app.sim, &st);
    if (!e || (csv && !(out = fopen(csv, "w")))) {
        fprintf(stderr, "metamorph: %s\n", e ? "cannot write the CSV file" : st.msg);
        code = 1;
        goto done;
    }
    if (out)
        fprintf(out, "genome,cells,created,triangulations,cpu_ms,total_ms,triangulate_ms,physics_ms,"
                     "network_ms,other_ms\n");
    int64_t pick[N_CLASS];
    rc = screen_genomes(&app, e, screen, pick, &st);
    printf("development, %d steps (update every %d), %d reps; ms per development\n",
           app.dev.larva_steps + app.dev.adult_steps, app.dev.update_every, reps);
    printf("%8s %6s %8s %6s %6s | %8s %8s %8s | %8s %8s %8s %8s\n", "genome", "cells", "created",
           "tris", "flips", "cpu_min", "wall_min", "wall_med", "triang", "physics", "network", "other");
    for (int k = 0; k < 6; k++)
        *cols[k] = calloc((size_t)reps, sizeof **cols[k]);
    for (int c = 0; c < N_CLASS && rc == 0 && m.tot && m.tri && m.phy && m.nw && m.oth && m.cpu; c++)
        if (pick[c] >= 0)
            rc = time_genome(&app, e, pick[c], reps, &m, out, &st);
    dev_set_timing(e, 0);
    if (rc)
        fprintf(stderr, "metamorph: %s\n", st.msg);
    code = rc ? 1 : 0;
done:
    for (int k = 0; k < 6; k++)
        free(*cols[k]);
    if (out)
        fclose(out);
    dev_destroy(e);
    app_config_release(&app);
    return code;
}
