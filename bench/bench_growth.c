/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_growth.c - `metamorph bench growth [CONFIG] [--genomes N]
 * [--mutations K] [--checkpoint FILE [--top K]] [--csv FILE]`: how far can
 * development grow a body?
 *
 * For N random genomes (neat_genome_random: an initial genome as the
 * first population has, seeds 1..N, then K random mutations), or for the
 * K best genomes of a checkpoint (developed under the checkpoint's own
 * config): the live cells at dev.larva_steps and at larva_steps +
 * adult_steps, the cells ever created, the cells created and removed
 * during metamorphosis, and the division attempts (a cell alive, not
 * inhibited, with room under dev.max_cells) refused because the spot in
 * its direction was occupied (the paper's free-space rule). Prints the
 * distribution (median, 90th percentile, largest; shares reaching 64, 128
 * and 256 cells) and the overall refusal rate; --csv writes one row per
 * genome. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "bench/bench.h"
#include "bench/bench_util.h"
#include "common/net.h"
#include "master/neat/neat.h"
#include "worker/develop/dev.h"

typedef struct GrowRow {
    int64_t id;
    int cells_larva, cells_adult, created, added, removed;
    int tried, refused;
    int valid; /* the genome built a network */
} GrowRow;

/* Develops g for the larva's and then the adult's steps; fills r. */
static int grow_one(DevEmbryo *e, const AppConfig *app, const Genome *g, GrowRow *r, Status *st)
{
    memset(r, 0, sizeof *r);
    r->id = g->id;
    Net net;
    memset(&net, 0, sizeof net);
    if (net_build(&net, g, app->dev.sigmoid_slope, app->dev.max_cells, st)) {
        net_free(&net);
        st_clear(st);
        return 0; /* not a network: counted as no body */
    }
    r->valid = 1;
    dev_reset(e);
    int rc = dev_run(e, &net, app->dev.larva_steps, st);
    if (!rc) {
        r->cells_larva = dev_n_cells(e);
        int created = dev_cells_created(e), died = dev_cells_died(e);
        rc = dev_run(e, &net, app->dev.adult_steps, st);
        r->cells_adult = dev_n_cells(e);
        r->created = dev_cells_created(e);
        r->added = r->created - created;
        r->removed = dev_cells_died(e) - died;
        r->tried = dev_divisions_tried(e);
        r->refused = dev_divisions_refused(e);
    }
    net_free(&net);
    return rc;
}

static double pct(double *v, int n, double q)
{
    if (n <= 0)
        return 0.0;
    qsort(v, (size_t)n, sizeof *v, stats_cmp_double);
    int k = (int)(q * (n - 1) + 0.5);
    return v[k];
}

static void summary(const GrowRow *r, int n, const char *what)
{
    double *a = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
    if (!a)
        return;
    printf("%s: %d genomes\n", what, n);
    printf("  %-34s %9s %9s %9s\n", "", "median", "90th pct", "largest");
    const char *names[5] = {"live cells at the larva's step", "live cells at the adult's step",
                            "cells ever created", "cells added in metamorphosis",
                            "cells removed in metamorphosis"};
    for (int c = 0; c < 5; c++) {
        for (int i = 0; i < n; i++)
            a[i] = c == 0 ? r[i].cells_larva
                   : c == 1 ? r[i].cells_adult
                   : c == 2 ? r[i].created
                   : c == 3 ? r[i].added
                            : r[i].removed;
        printf("  %-34s %9.0f %9.0f %9.0f\n", names[c], pct(a, n, 0.5), pct(a, n, 0.9), pct(a, n, 1.0));
    }
    int ge[2][3] = {{0}}, lim[3] = {64, 128, 256};
    long tried = 0, refused = 0;
    for (int i = 0; i < n; i++) {
        for (int k = 0; k < 3; k++) {
            ge[0][k] += r[i].cells_larva >= lim[k];
            ge[1][k] += r[i].cells_adult >= lim[k];
        }
        tried += r[i].tried;
        refused += r[i].refused;
    }
    printf("  reaching 64 / 128 / 256 cells: larva %.1f / %.1f / %.1f %%, adult %.1f / %.1f / %.1f %%\n",
           100.0 * ge[0][0] / n, 100.0 * ge[0][1] / n, 100.0 * ge[0][2] / n, 100.0 * ge[1][0] / n,
           100.0 * ge[1][1] / n, 100.0 * ge[1][2] / n);
    printf("  divisions wanted %ld, refused for lack of space %ld (%.1f %%)\n", tried, refused,
           tried ? 100.0 * (double)refused / (double)tried : 0.0);
    free(a);
}

static int write_csv(const char *path, const GrowRow *r, int n, Status *st)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return st_fail(st, ST_IO, "bench growth: %s: %s", path, strerror(errno));
    fprintf(f, "genome_id,network,cells_larva,cells_adult,cells_created,cells_added,cells_removed,"
               "divisions_wanted,divisions_refused_space\n");
    for (int i = 0; i < n; i++)
        fprintf(f, "%lld,%d,%d,%d,%d,%d,%d,%d,%d\n", (long long)r[i].id, r[i].valid, r[i].cells_larva,
                r[i].cells_adult, r[i].created, r[i].added, r[i].removed, r[i].tried, r[i].refused);
    if (fclose(f))
        return st_fail(st, ST_IO, "bench growth: %s: %s", path, strerror(errno));
    return 0;
}

int bench_growth(int argc, char **argv)
{
    const char *config = NULL, *csv = NULL, *ckpt = NULL;
    int n = 10000, mutations = 0, top = 20;
    const ArgOpt opts[] = {
        {"--genomes", ARG_INT, &n, 1, 1000000, 0, NULL, NULL},
        {"--mutations", ARG_INT, &mutations, 0, 100000, 0, NULL, NULL},
        {"--checkpoint", ARG_STR, &ckpt, 0, 0, 0, "a checkpoint", NULL},
        {"--top", ARG_INT, &top, 1, 100000, 0, NULL, NULL},
        {"--csv", ARG_STR, &csv, 0, 0, 0, "a file name", NULL},
    };
    const char *pos[1] = {NULL};
    const ArgSpec spec = {"bench growth",
                          "bench growth [CONFIG] [--genomes N] [--mutations K] [--checkpoint FILE [--top K]] "
                          "[--csv FILE]",
                          opts, (int)(sizeof opts / sizeof opts[0]), pos, 1, NULL};
    if (app_args(&spec, argc, argv))
        return 2;
    config = pos[0];
    Status st;
    st_clear(&st);
    BenchBest best;
    memset(&best, 0, sizeof best);
    AppConfig own;
    memset(&own, 0, sizeof own);
    AppConfig *app = &own;
    GrowRow *rows = NULL;
    DevEmbryo *e = NULL;
    Genome g;
    genome_init(&g);
    int rc = 0;
    if (ckpt) {
        if ((rc = bench_best_load(&best, ckpt, top, &st)))
            goto out;
        app = &best.app;
        n = best.top;
    } else if ((rc = app_config_load(&own, config, &st))) {
        goto out;
    }
    rows = calloc((size_t)n, sizeof *rows);
    if (!rows || !(e = dev_create(&app->dev, &app->sim, &st))) {
        rc = rows ? st.code : st_fail(&st, ST_NOMEM, "bench growth: out of memory");
        goto out;
    }
    for (int i = 0; i < n && !rc; i++) {
        if (ckpt)
            rc = bench_best_genome(&best, i, &g, &st);
        else
            rc = neat_genome_random(&app->neat, DEV_N_INPUTS, DEV_N_OUTPUTS, (uint64_t)i + 1, mutations, &g, &st);
        if (!rc)
            rc = grow_one(e, app, &g, &rows[i], &st);
    }
    if (rc)
        goto out;
    char what[4400];
    if (ckpt)
        snprintf(what, sizeof what, "the %d best genomes of %s", n, ckpt);
    else
        snprintf(what, sizeof what, "random genomes (seeds 1..%d, %d mutations)", n, mutations);
    summary(rows, n, what);
    if (csv)
        rc = write_csv(csv, rows, n, &st);
out:
    if (rc)
        fprintf(stderr, "metamorph: %s\n", st.msg);
    genome_free(&g);
    dev_destroy(e);
    free(rows);
    if (ckpt)
        bench_best_release(&best);
    else
        app_config_release(&own);
    return rc ? bench_best_exit(rc) : 0;
}
