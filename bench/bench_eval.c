/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_eval.c - `metamorph bench eval [CONFIG] [--genomes N] [--mutations K]
 * [--repeat R] [--csv FILE] [--robust N]`.
 *
 * 1. The Delaunay shim on 256 cell-like points (a jittered hexagonal
 *    patch): microseconds per triangulation, min and median of R batches.
 * 2. Whole-life evaluations of N random genomes (neat_genome_random with K
 *    mutations, seeds from RNG_PURPOSE_BENCH), grouped by final (adult)
 *    cell count: ms per evaluation (min, median) and the median split into
 *    development (of which triangulation), body build, scene 1, scene 2.
 * 3. The genome with the most adult cells among them (or among up to
 *    --search S more, developed only, stopping at the first that reaches
 *    dev.max_cells), re-evaluated R times: its whole-life time, min and
 *    median (the target: <= 30 ms for a 256-cell genome).
 * --robust N instead evaluates N random genomes and counts failures
 * (nonzero returns) and non-finite outputs; exit status 1 if any.
 * Times are wall-clock (CLOCK_THREAD_CPUTIME_ID, as development's own split); the
 * machine is noisy, so trust the
 * minimum for cost and the median for typical. Not a test: nothing here
 * gates on a time. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app/app.h"
#include "bench/bench.h"
#include "bench/bench_util.h"
#include "common/genome_file.h"
#include "common/rng.h"
#include "worker/delaunay.h"


/* usage: bench eval [CONFIG] [--genomes N] [--mutations K] [--repeat R]
 *        [--search S] [--csv FILE] [--robust N] [--genome FILE]
 *        [--write-best FILE]  (--genome: time that genome only) */

/* ---- 1. Delaunay -------------------------------------------------------- */

static void bench_delaunay(int repeat, FILE *csv)
{
    enum { N = 256, CALLS = 400 };
    static double x[N], y[N];
    static int32_t tri[3 * 512], ea[768], eb[768];
    Rng r;
    rng_stream(&r, 1, 0, 0, RNG_PURPOSE_BENCH);
    for (int i = 0; i < N; i++) { /* 16 x 16 offset rows, jittered: like an embryo */
        x[i] = (i % 16) + 0.5 * ((i / 16) % 2) + rng_range(&r, -0.2, 0.2);
        y[i] = (i / 16) * 0.8660254037844386 + rng_range(&r, -0.2, 0.2);
    }
    double *per = malloc((size_t)repeat * sizeof *per);
    if (!per)
        return;
    for (int k = 0; k < repeat; k++) {
        double t0 = clock_thread_cpu_s();
        for (int c = 0; c < CALLS; c++) {
            DtResult dr;
            dt_triangulate(x, y, N, tri, 512, ea, eb, 768, &dr, NULL);
        }
        per[k] = (clock_thread_cpu_s() - t0) / CALLS * 1e6;
    }
    double mn = stats_min(per, repeat), md = stats_median(per, repeat);
    printf("delaunay: 256 points, %d x %d calls: %.1f us min, %.1f us median per triangulation\n",
           repeat, CALLS, mn, md);
    if (csv)
        fprintf(csv, "delaunay_256,%d,%.3f,%.3f,,,,,\n", repeat * CALLS, mn * 1e-3, md * 1e-3);
    free(per);
}

/* ---- 2. evaluations by cell count -------------------------------------- */

typedef struct Sample {
    int cells;
    double total, develop, triangulations, body, scene1, scene2;
} Sample;

static const int bucket_lo[] = {0, 16, 32, 64, 128, 192, 256};
#define N_BUCKETS 6

static int eval_one(EvalSetup *s, const Genome *g, Sample *out, EvalResult *r, Status *st)
{
    EvalTimes before = *s->times;
    int rc = eval_genome(s, g, 0, r, st);
    const EvalTimes *t = s->times;
    out->cells = r->cells_adult;
    out->total = t->total - before.total;
    out->develop = t->develop - before.develop;
    out->triangulations = (double)(t->n_triangulations - before.n_triangulations);
    out->body = t->body - before.body;
    out->scene1 = t->scene[0] - before.scene[0];
    out->scene2 = t->scene[1] - before.scene[1];
    return rc;
}

static void print_bucket(const char *label, Sample *v, int n, FILE *csv)
{
    double *a = malloc((size_t)(n ? n : 1) * sizeof *a);
    if (!a)
        return;
    double col[6];
    for (int c = 0; c < 6; c++) {
        for (int i = 0; i < n; i++) {
            const Sample *s = &v[i];
            double x[6] = {s->total, s->develop, s->triangulations * 1e-3, s->body, s->scene1,
                           s->scene2};
            a[i] = x[c] * 1e3; /* ms, and the count as it is */
        }
        col[c] = stats_median(a, n);
    }
    for (int i = 0; i < n; i++)
        a[i] = v[i].total * 1e3;
    double mn = stats_min(a, n);
    printf("%-12s %6d %9.2f %9.2f %9.2f %9.0f %9.2f %9.2f %9.2f\n", label, n, mn, col[0], col[1],
           col[2], col[3], col[4], col[5]);
    if (csv)
        fprintf(csv, "%s,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", label, n, mn, col[0], col[1],
                col[2], col[3], col[4], col[5]);
    free(a);
}

static int random_genome(const AppConfig *app, uint64_t seed, int mutations, Genome *g,
                         Status *st)
{
    Rng r;
    rng_stream(&r, seed, 0, 0, RNG_PURPOSE_BENCH);
    return neat_genome_random(&app->neat, DEV_N_INPUTS, DEV_N_OUTPUTS, rng_next(&r), mutations,
                              g, st);
}

/* Development only (1200 steps), for the search of a full-size genome:
 * returns the adult cell count, or -1. */
static int adult_cells(EvalSetup *s, const Genome *g, Status *st)
{
    Net net;
    memset(&net, 0, sizeof net);
    if (net_build(&net, g, s->dev->sigmoid_slope, s->dev->max_cells, st)) {
        net_free(&net);
        return -1;
    }
    dev_set_timing(s->embryo, 0);
    dev_reset(s->embryo);
    int rc = dev_run(s->embryo, &net, s->dev->larva_steps + s->dev->adult_steps, st);
    net_free(&net);
    return rc ? -1 : dev_n_cells(s->embryo);
}

static int robust(AppConfig *app, EvalSetup *s, int n, int mutations)
{
    Genome g;
    genome_init(&g);
    int failures = 0, nonfinite = 0, flagged[5] = {0}, clean = 0;
    double t0 = clock_thread_cpu_s();
    for (int i = 0; i < n; i++) {
        Status st;
        st_clear(&st);
        EvalResult r;
        if (random_genome(app, (uint64_t)i, mutations, &g, &st) ||
            eval_genome(s, &g, 0, &r, &st)) {
            failures++;
            fprintf(stderr, "bench eval: genome %d: %s\n", i, st.msg);
            continue;
        }
        double v[4] = {r.d1, r.d2, r.fitness, r.size_ratio};
        int bad = !isfinite(r.sim_seconds);
        for (int k = 0; k < 4; k++)
            bad |= !isfinite(v[k]) || v[k] < 0.0;
        nonfinite += bad;
        for (int b = 0; b < 5; b++)
            flagged[b] += (r.flags >> b) & 1u;
        clean += r.flags == 0;
    }
    genome_free(&g);
    printf("robust: %d random genomes x %d mutations in %.1f s: %d failures, %d non-finite or "
           "negative outputs; flags: nonfinite %d, strain %d, invalid larva %d, invalid adult %d, "
           "cell limit %d; clean %d\n",
           n, mutations, clock_thread_cpu_s() - t0, failures, nonfinite, flagged[0], flagged[1], flagged[2],
           flagged[3], flagged[4], clean);
    return failures || nonfinite ? 1 : 0;
}

/* The run's state: flags, config, work space, samples, the largest
 * genome; bench_eval releases it on one path. */
typedef struct EvBench {
    const char *config, *csv_path, *genome_path, *best_path;
    int n_genomes, mutations, repeat, n_robust, n_search;
    AppConfig app;
    EvalSetup *s;
    FILE *csv;
    Sample *smp, *grp;
    Genome g, best;
    int best_cells;
} EvBench;

static int parse_args(EvBench *b, int argc, char **argv)
{
    const ArgOpt opts[] = {
        {"--genomes", ARG_INT, &b->n_genomes, 1, 100000000, 0, NULL, NULL},
        {"--mutations", ARG_INT, &b->mutations, 0, 100000000, 0, NULL, NULL},
        {"--repeat", ARG_INT, &b->repeat, 1, 100000000, 0, NULL, NULL},
        {"--robust", ARG_INT, &b->n_robust, 1, 100000000, 0, NULL, NULL},
        {"--search", ARG_INT, &b->n_search, 0, 100000000, 0, NULL, NULL},
        {"--csv", ARG_STR, &b->csv_path, 0, 0, 0, "a file name", NULL},
        {"--genome", ARG_STR, &b->genome_path, 0, 0, 0, "a genome file", NULL},
        {"--write-best", ARG_STR, &b->best_path, 0, 0, 0, "a file name", NULL},
    };
    const ArgSpec spec = {"bench eval",
                          "bench eval [CONFIG] [--genomes N] [--mutations K] [--repeat R] [--search S] "
                          "[--csv FILE] [--robust N] [--genome FILE] [--write-best FILE]",
                          opts, (int)(sizeof opts / sizeof opts[0]), &b->config, 1, NULL};
    return app_args(&spec, argc, argv);
}

/* --genomes random genomes, each timed once (or --genome's alone), and
 * the largest adult among them. */
static int time_random(EvBench *b, Status *st)
{
    int rc = 0;
    if (b->genome_path) { /* time this genome only */
        rc = genome_file_read(b->genome_path, &b->best, st);
        b->n_genomes = b->n_search = 0;
        if (!rc)
            b->best_cells = adult_cells(b->s, &b->best, st);
    }
    for (int i = 0; i < b->n_genomes && !rc; i++) {
        EvalResult r;
        rc = random_genome(&b->app, (uint64_t)i, b->mutations, &b->g, st);
        if (!rc)
            rc = eval_one(b->s, &b->g, &b->smp[i], &r, st);
        if (!rc && r.cells_adult > b->best_cells) {
            b->best_cells = r.cells_adult;
            rc = genome_copy(&b->best, &b->g) ? ST_NOMEM : 0;
        }
    }
    return rc;
}

/* The table of the timed genomes by adult cell count. */
static void print_buckets(EvBench *b)
{
    printf("\nms per evaluation by adult cell count (medians of the split; thread CPU time; triangs = CGAL calls)\n");
    printf("%-12s %6s %9s %9s %9s %9s %9s %9s %9s\n", "cells", "n", "min", "median", "develop",
           "triangs", "body", "scene1", "scene2");
    for (int k = 0; k < N_BUCKETS; k++) {
        int n = 0;
        for (int i = 0; i < b->n_genomes; i++)
            if (b->smp[i].cells >= bucket_lo[k] &&
                (b->smp[i].cells < bucket_lo[k + 1] || (k == N_BUCKETS - 1 && b->smp[i].cells == 256)))
                b->grp[n++] = b->smp[i];
        if (n == 0)
            continue;
        char label[32];
        snprintf(label, sizeof label, "%d-%d", bucket_lo[k], k == N_BUCKETS - 1 ? 256 : bucket_lo[k + 1] - 1);
        print_bucket(label, b->grp, n, b->csv);
    }
    if (b->n_genomes)
        print_bucket("all", b->smp, b->n_genomes, b->csv);
}

/* Looks further for a genome that fills the cap (development only), then
 * times the largest --repeat times. */
static int time_largest(EvBench *b, Status *st)
{
    int searched = 0, rc = 0;
    for (int i = 0; i < b->n_search && b->best_cells < b->app.dev.max_cells && !rc; i++, searched++) {
        rc = random_genome(&b->app, (uint64_t)(b->n_genomes + i), b->mutations, &b->g, st);
        int c = rc ? -1 : adult_cells(b->s, &b->g, st);
        if (c > b->best_cells) {
            b->best_cells = c;
            rc = genome_copy(&b->best, &b->g) ? ST_NOMEM : 0;
        }
    }
    if (searched)
        printf("searched %d more genomes (development only) for a larger adult\n", searched);
    if (!rc && b->best_path && (rc = genome_file_write(b->best_path, &b->best, st)) == 0)
        printf("largest genome written to %s\n", b->best_path);
    for (int k = 0; k < b->repeat && !rc; k++) {
        EvalResult r;
        rc = eval_one(b->s, &b->best, &b->grp[k], &r, st);
    }
    if (rc)
        return rc;
    char label[48];
    snprintf(label, sizeof label, "largest:%d", b->best_cells);
    printf("\nthe largest genome (%d adult cells), evaluated %d times:\n", b->best_cells, b->repeat);
    print_bucket(label, b->grp, b->repeat, b->csv);
    const EvalTimes *t = b->s->times;
    printf("triangulations: %lld in %lld evaluations (%.1f per evaluation)\n",
           (long long)t->n_triangulations, (long long)t->n_eval,
           (double)t->n_triangulations / (double)(t->n_eval ? t->n_eval : 1));
    return 0;
}

int bench_eval(int argc, char **argv)
{
    EvBench b = {.n_genomes = 200, .mutations = 40, .repeat = 7, .n_search = 20000, .best_cells = -1};
    genome_init(&b.g);
    genome_init(&b.best);
    if (parse_args(&b, argc, argv))
        return 2;
    Status st;
    st_clear(&st);
    int rc = 0, code = 0;
    if ((rc = app_config_load(&b.app, b.config, &st))) {
        fprintf(stderr, "metamorph bench eval: %s\n", st.msg);
        code = app_exit_code(rc);
        goto done;
    }
    if (!(b.s = eval_setup_create(&b.app.dev, &b.app.sim, &b.app.body, &b.app.eval, b.app.run.seed, &st))) {
        fprintf(stderr, "metamorph bench eval: %s\n", st.msg);
        code = 1;
        goto done;
    }
    if (b.n_robust) {
        code = robust(&b.app, b.s, b.n_robust, b.mutations);
        goto done;
    }
    if (b.csv_path && !(b.csv = fopen(b.csv_path, "w"))) {
        fprintf(stderr, "metamorph bench eval: %s: cannot create: %s\n", b.csv_path, strerror(errno));
        code = 2;
        goto done;
    }
    if (b.csv)
        fprintf(b.csv, "group,n,min_ms,median_ms,develop_ms,triangulations,body_ms,scene1_ms,"
                       "scene2_ms\n");
    printf("bench eval: scenario %s, %d random genomes x %d mutations, repeat %d\n",
           eval_scenario_name(b.app.eval.scenario), b.n_genomes, b.mutations, b.repeat);
    bench_delaunay(b.repeat, b.csv);
    b.s->dev_timing = 1;
    b.smp = malloc((size_t)b.n_genomes * sizeof *b.smp);
    b.grp = malloc((size_t)(b.n_genomes > b.repeat ? b.n_genomes : b.repeat) * sizeof *b.grp);
    rc = (!b.smp || !b.grp) ? ST_NOMEM : time_random(&b, &st);
    if (!rc) {
        print_buckets(&b);
        rc = time_largest(&b, &st);
    }
    if (rc)
        fprintf(stderr, "metamorph bench eval: %s\n", rc == ST_NOMEM ? "out of memory" : st.msg);
    code = rc ? 1 : 0;
    if (b.csv && !rc)
        printf("csv: %s\n", b.csv_path);
done:
    if (b.csv)
        fclose(b.csv);
    free(b.smp);
    free(b.grp);
    genome_free(&b.g);
    genome_free(&b.best);
    eval_setup_destroy(b.s);
    app_config_release(&b.app);
    return code;
}
