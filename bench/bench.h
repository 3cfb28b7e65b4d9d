/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench.h - the benchmarks, `metamorph bench NAME [options]`: one file
 * each (bench/bench_NAME.c), registered in app/main.c's dispatch table.
 * The arrows (`make check-layers`): bench/ uses the core (common, worker,
 * master) and app/app.h (config loading) and nothing else of app/; of
 * app/, only main.c includes this header.
 *
 * Each has the subcommands' shape: argv[0] = the benchmark's name; returns
 * the process exit status (0 ok, 2 bad flag or config, 1 other failure). */
#ifndef MM_BENCH_H
#define MM_BENCH_H

int bench_physics(int argc, char **argv);
int bench_workprecision(int argc, char **argv);
int bench_xor(int argc, char **argv);
int bench_eval(int argc, char **argv);
int bench_farm(int argc, char **argv);
int bench_develop(int argc, char **argv);
int bench_scaling(int argc, char **argv);
int bench_convergence(int argc, char **argv);
int bench_growth(int argc, char **argv);
int bench_calibrate(int argc, char **argv);

#endif
