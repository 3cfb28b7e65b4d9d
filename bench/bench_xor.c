/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_xor.c - `metamorph bench xor`: NEAT on XOR (Stanley & Miikkulainen
 * 2002, section 4.1): two inputs plus bias, one output, fitness
 * (4 - sum of absolute errors)^2 (clamped at 0: a signed-sigmoid output can
 * miss by more than 1), solved when every output is on the right side of
 * 0.5. Reference: 100/100 runs, mean 32 generations, 4,755 evaluations,
 * 2.35 hidden nodes, 7.48 connections (population 150).
 *
 * With --advance-timing it instead times neat_pop_advance (one
 * reproduction step) with the config's population on the GRN's shape
 * (6 inputs, 7 outputs) under a synthetic fitness that rewards size, so
 * genomes grow as they would in a run.
 *
 * Prints one summary line (means and median over the solved runs; a run
 * stops unsolved at --max-generations, default 1000); --csv FILE writes one
 * row per run (or per timed generation). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app/app.h"
#include "bench/bench.h"
#include "bench/bench_util.h"
#include "common/net.h"
#include "common/rng.h"
#include "master/neat/neat.h"

typedef struct XorRun {
    int solved, generations, hidden, connections;
    long evaluations;
} XorRun;

/* fitness of g on the four XOR cases; *solved when all four are on the
 * right side of 0.5. */
static int xor_fitness(const Genome *g, double slope, Net *net, double *fit, int *solved, Status *st)
{
    static const double x[4][2] = {{0, 0}, {0, 1}, {1, 0}, {1, 1}};
    int rc = net_build(net, g, slope, 1, st);
    if (rc)
        return rc;
    double err = 0;
    int ok = 1;
    for (int k = 0; k < 4; k++) {
        double in[3] = {1.0, x[k][0], x[k][1]}, out;
        double want = (x[k][0] != x[k][1]) ? 1.0 : 0.0;
        net_eval(net, in, &out);
        if (!isfinite(out))
            out = 0.5 + (want > 0.5 ? -1 : 1); /* a non-finite net is wrong */
        err += fabs(out - want);
        ok = ok && ((out > 0.5) == (want > 0.5));
    }
    double f = 4.0 - err;
    *fit = f > 0 ? f * f : 0.0;
    *solved = ok;
    net_free(net);
    return 0;
}

static int xor_run(const NeatParams *p, uint64_t seed, int max_gen, XorRun *r, Status *st)
{
    memset(r, 0, sizeof *r);
    NeatPop *pop = neat_pop_create(p, 3, 1, seed, st);
    if (!pop)
        return st->code;
    int n = neat_pop_size(pop), rc = 0;
    double *fit = malloc((size_t)n * sizeof *fit);
    Net net;
    memset(&net, 0, sizeof net);
    if (!fit) {
        neat_pop_destroy(pop);
        return st_fail(st, ST_NOMEM, "bench xor: out of memory");
    }
    for (int gen = 0; gen < max_gen && !r->solved && rc == 0; gen++) {
        for (int i = 0; i < n && rc == 0; i++) {
            int solved = 0;
            const Genome *g = neat_pop_genome(pop, i);
            rc = xor_fitness(g, p->act_slope, &net, &fit[i], &solved, st);
            r->evaluations++;
            if (solved && !r->solved) {
                r->solved = 1;
                r->generations = gen + 1;
                r->hidden = genome_count_hidden(g);
                r->connections = genome_count_enabled(g);
                break;
            }
        }
        if (!r->solved && rc == 0)
            rc = neat_pop_advance(pop, fit, st);
    }
    if (!r->solved)
        r->generations = max_gen;
    free(fit);
    neat_pop_destroy(pop);
    return rc;
}

static int cmp_int(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

/* Times neat_pop_advance over `gens` generations at the config's
 * population, 6 inputs and 7 outputs (the GRN). */
static int advance_timing(const NeatParams *p, uint64_t seed, int gens, FILE *csv, Status *st)
{
    NeatPop *pop = neat_pop_create(p, 6, 7, seed, st);
    if (!pop)
        return st->code;
    int n = neat_pop_size(pop), rc = 0;
    double *fit = malloc((size_t)n * sizeof *fit), *t = malloc((size_t)gens * sizeof *t);
    if (!fit || !t) {
        free(fit);
        free(t);
        neat_pop_destroy(pop);
        return st_fail(st, ST_NOMEM, "bench xor: out of memory");
    }
    Rng rng;
    rng_stream(&rng, seed, 0, 0, RNG_PURPOSE_BENCH);
    if (csv)
        fprintf(csv, "generation,advance_s,species,mean_connections\n");
    for (int gen = 0; gen < gens && rc == 0; gen++) {
        double conns = 0;
        for (int i = 0; i < n; i++) {
            const Genome *g = neat_pop_genome(pop, i);
            conns += g->n_conns;
            fit[i] = rng_uniform(&rng) * (1.0 + 0.1 * g->n_conns + genome_count_hidden(g));
        }
        double t0 = clock_wall_s();
        rc = neat_pop_advance(pop, fit, st);
        t[gen] = clock_wall_s() - t0;
        if (csv)
            fprintf(csv, "%d,%.6f,%d,%.2f\n", gen, t[gen], neat_pop_n_species(pop), conns / n);
    }
    if (rc == 0) {
        double last_conns = 0;
        for (int i = 0; i < n; i++)
            last_conns += neat_pop_genome(pop, i)->n_conns;
        qsort(t, (size_t)gens, sizeof *t, stats_cmp_double);
        printf("advance_timing population=%d generations=%d min_ms=%.3f median_ms=%.3f max_ms=%.3f "
               "final_mean_connections=%.1f species=%d\n",
               n, gens, 1e3 * t[0], 1e3 * t[gens / 2], 1e3 * t[gens - 1], last_conns / n,
               neat_pop_n_species(pop));
    }
    free(fit);
    free(t);
    neat_pop_destroy(pop);
    return rc;
}

/* `runs` XOR runs from consecutive seeds, a CSV row each, and the
 * summary line. 0, or a StatusCode with st set. */
static int xor_runs(const NeatParams *np, uint64_t seed, int runs, int max_gen, FILE *csv, Status *st)
{
    XorRun *r = calloc((size_t)runs, sizeof *r);
    int *gens = calloc((size_t)runs, sizeof *gens);
    int rc = 0;
    if (!r || !gens) {
        free(r);
        free(gens);
        return st_fail(st, ST_NOMEM, "out of memory");
    }
    if (csv)
        fprintf(csv, "run,seed,solved,generations,evaluations,hidden,connections\n");
    int k = 0;
    double sg = 0, se = 0, sh = 0, sc = 0;
    for (int i = 0; i < runs && rc == 0; i++) {
        rc = xor_run(np, seed + (uint64_t)i, max_gen, &r[i], st);
        if (csv)
            fprintf(csv, "%d,%llu,%d,%d,%ld,%d,%d\n", i, (unsigned long long)(seed + (uint64_t)i),
                    r[i].solved, r[i].generations, r[i].evaluations, r[i].hidden, r[i].connections);
        if (r[i].solved) {
            gens[k++] = r[i].generations;
            sg += r[i].generations;
            se += (double)r[i].evaluations;
            sh += r[i].hidden;
            sc += r[i].connections;
        }
    }
    if (rc == 0) {
        qsort(gens, (size_t)k, sizeof *gens, cmp_int);
        double d = k ? k : 1;
        double med = k == 0 ? 0 : (k % 2 ? gens[k / 2] : 0.5 * (gens[k / 2 - 1] + gens[k / 2]));
        printf("solved=%d/%d mean_generations=%.2f median_generations=%.1f mean_evaluations=%.0f "
               "mean_hidden=%.2f mean_connections=%.2f\n",
               k, runs, sg / d, med, se / d, sh / d, sc / d);
    }
    free(r);
    free(gens);
    return rc;
}

int bench_xor(int argc, char **argv)
{
    int runs = 100, max_gen = 1000, timing = 0;
    uint64_t seed = 1;
    const char *config = NULL, *csv_path = NULL;
    const ArgOpt opts[] = {
        {"--runs", ARG_INT, &runs, 1, 100000000, 0, NULL, NULL},
        {"--seed", ARG_U64, &seed, 0, 18446744073709551615.0, 0, "an unsigned 64-bit integer", NULL},
        {"--config", ARG_STR, &config, 0, 0, 0, "a config file", NULL},
        {"--max-generations", ARG_INT, &max_gen, 1, 100000000, 0, NULL, NULL},
        {"--csv", ARG_STR, &csv_path, 0, 0, 0, "a file name", NULL},
        {"--advance-timing", ARG_INT, &timing, 0, 100000000, 0, NULL, NULL},
    };
    const ArgSpec spec = {"bench xor",
                          "bench xor [--runs N] [--seed S] [--config FILE] [--max-generations G] "
                          "[--csv FILE] [--advance-timing GENERATIONS]",
                          opts, (int)(sizeof opts / sizeof opts[0]), NULL, 0, NULL};
    if (app_args(&spec, argc, argv))
        return 2;
    AppConfig app;
    Status st;
    st_clear(&st);
    int rc = app_config_load(&app, config, &st);
    if (rc) {
        fprintf(stderr, "metamorph bench xor: %s\n", st.msg);
        app_config_release(&app);
        return app_exit_code(rc);
    }
    FILE *csv = NULL;
    if (csv_path && !(csv = fopen(csv_path, "w"))) {
        fprintf(stderr, "metamorph bench xor: cannot write %s\n", csv_path);
        app_config_release(&app);
        return 1;
    }
    if (timing) {
        rc = advance_timing(&app.neat, seed, timing, csv, &st);
        goto done;
    }
    rc = xor_runs(&app.neat, seed, runs, max_gen, csv, &st);
done:
    if (csv)
        fclose(csv);
    app_config_release(&app);
    if (rc) {
        fprintf(stderr, "metamorph bench xor: %s\n", st.msg);
        return app_exit_code(rc);
    }
    return 0;
}
