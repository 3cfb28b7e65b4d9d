/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_util.h - helpers the benchmarks share (their clocks and medians
 * are common/clock.h and common/stats.h, which the evaluator and the
 * renderer use too; their flags: common/args.h). */
#ifndef MM_BENCH_UTIL_H
#define MM_BENCH_UTIL_H

#include "common/args.h"
#include "common/clock.h"
#include "common/stats.h"
#include "app/app.h"
#include "common/bundle.h"
#include "common/record.h"
#include "worker/sim/sim.h"

/* The [sim] parameters: defaults plus every --set. Returns 0, or the exit
 * status (2 for a bad --set) after printing the one-line reason. */
int bench_sim_params(SimParams *out);

/* The n points of a triangular lattice of spacing one diameter (the
 * packing development makes) nearest the centre of an ellipse of
 * width / height `aspect`, (x / aspect)^2 + y^2, ties by lattice index:
 * geometrically similar bodies of any size, deterministic. n <= 6561. */
void bench_ellipse_body(int n, double aspect, double *x, double *y);

/* A checkpoint's best genomes, the way its run scored them: the run's
 * resolved config (then every --set) in app, /population's genome tables
 * and fitness, and order[0..top) the indices of the `top` highest
 * fitnesses, descending, ties in file order. */
typedef struct BenchBest {
    AppConfig app;
    Bundle pop;
    RecordGenomes tab;
    const double *fitness;
    int n, top;
    int *order;
} BenchBest;

/* Loads path (want: how many best genomes, clamped to the population).
 * 0, or the StatusCode with one line naming the file: ST_IO, ST_FORMAT,
 * ST_REFUSED (not a metamorph checkpoint), ST_CONFIG, ST_NOMEM. b is
 * always to be released. */
int bench_best_load(BenchBest *b, const char *path, int want, Status *st);
/* Genome k of the ranking (0 = the best) into g. 0 or ST_FORMAT/ST_NOMEM. */
int bench_best_genome(const BenchBest *b, int k, Genome *g, Status *st);
void bench_best_release(BenchBest *b);
/* The exit status of a load failure: 2 for a file that is not a readable
 * checkpoint (bad input, like a bad flag), app_exit_code otherwise. */
int bench_best_exit(int status_code);

#endif
