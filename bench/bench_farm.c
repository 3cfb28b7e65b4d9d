/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_farm.c - `metamorph bench farm`: worker efficiency of the task
 * farm, busy / (workers x wall), and the master's time per generation.
 *
 * The evaluation is synthetic and sleep-based, so the figure measures the
 * scheduler and the messages, not the CPU: genome (generation, id) of the
 * real NEAT population (population 300 by default) sleeps
 * c = mean x exp(sigma z - sigma^2 / 2), z ~ N(0, 1) from
 * rng_stream(1, generation, id, RNG_PURPOSE_BENCH) - a skewed (log-normal,
 * mean-preserving) cost. The master's expected cost is c x exp(0.3 z')
 * (an imperfect estimate, as a real one is); --mean-ms 0 makes every
 * evaluation free, so the figures are the master's own ceiling. Tasks go through the real
 * path: sched_run + farm_mpi (farm_msg genomes, wire results) + the real
 * worker_loop; after each generation the master runs the real
 * neat_pop_advance, during which workers idle, so it counts against the
 * efficiency. Checkpoints are not written (every K generations; see
 * timings.csv of a real run for their cost).
 *
 * Without MPI the command re-launches itself once per worker count and
 * repeat: mpirun -n W+1 (oversubscribed; root-safe variables set as in
 * tools/mpi-env.sh) BIN bench farm --child ..., and prints a table
 * (min / median over repeats) and a CSV. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/app.h"
#include "bench/bench.h"
#include "bench/bench_util.h"
#include "common/comm.h"
#include "common/rng.h"
#include "master/farm_mpi.h"
#include "master/master.h"
#include "master/neat/neat.h"
#include "master/sched.h"
#include "worker/worker_loop.h"

typedef struct FarmBenchOpts {
    int pop, gens, repeats, depth;
    double mean_ms, sigma;
    long poll_us;
    int workers[8];
    int n_workers;
    const char *csv;
} FarmBenchOpts;

static double true_cost(const FarmBenchOpts *o, int32_t gen, int64_t id)
{
    Rng r;
    rng_stream(&r, 1, (uint64_t)gen, (uint64_t)id, RNG_PURPOSE_BENCH);
    double z = rng_normal(&r);
    return 1e-3 * o->mean_ms * exp(o->sigma * z - 0.5 * o->sigma * o->sigma);
}

static double estimated_cost(const FarmBenchOpts *o, int32_t gen, int64_t id)
{
    Rng r;
    rng_stream(&r, 2, (uint64_t)gen, (uint64_t)id, RNG_PURPOSE_BENCH);
    return true_cost(o, gen, id) * exp(0.3 * rng_normal(&r));
}

static FarmBenchOpts g_opts;

static int sleep_eval(void *ctx, uint32_t kind, const Genome *g, int32_t generation, EvalResult *out,
                      Status *st)
{
    (void)ctx, (void)kind, (void)st;
    double c = true_cost(&g_opts, generation, g->id), t0 = comm_now();
    if (c > 0)
        comm_sleep_us((long)(c * 1e6)); /* --mean-ms 0: free evaluations, the master's ceiling */
    memset(out, 0, sizeof *out);
    out->cpu_seconds = comm_now() - t0; /* busy time, as the worker saw it */
    out->fitness = c;
    return 0;
}

static const Genome *bench_genome(void *ctx, int task) { return neat_pop_genome(ctx, task); }

/* Makespan of the same order (biggest estimate first) on W workers with
 * zero message latency: each task starts on the worker that frees up
 * first. What the policy alone allows; the measured wall adds messages,
 * polling and the NEAT step. O(n W). */
static double simulated_span(const double *est, const double *c, int n, int W)
{
    double *free_at = calloc((size_t)W, sizeof *free_at);
    unsigned char *done = calloc((size_t)n, 1);
    double span = 0;
    if (!free_at || !done) {
        free(free_at);
        free(done);
        return 0;
    }
    for (int k = 0; k < n; k++) {
        int t = -1;
        for (int i = 0; i < n; i++) /* next by estimate, ties lower index */
            if (!done[i] && (t < 0 || est[i] > est[t]))
                t = i;
        done[t] = 1;
        int w = 0;
        for (int j = 1; j < W; j++)
            if (free_at[j] < free_at[w])
                w = j;
        free_at[w] += c[t];
        span = fmax(span, free_at[w]);
    }
    free(free_at);
    free(done);
    return span;
}

/* Rank 0 of a child job: G generations, one result line on stdout. */
static int child_master(const FarmBenchOpts *o, Status *st)
{
    NeatParams np;
    if (neat_params_default(&np, st))
        return st->code;
    np.population = o->pop;
    NeatPop *pop = neat_pop_create(&np, 6, 7, 1, st);
    int W = comm_size() - 1;
    Sched *s = pop ? sched_create(W, o->depth, st) : NULL;
    int n = o->pop, rc = 0;
    int64_t *ids = malloc((size_t)n * sizeof *ids);
    double *cost = malloc((size_t)n * sizeof *cost), *fit = malloc((size_t)n * sizeof *fit);
    double *tc = malloc((size_t)n * sizeof *tc), sim_span = 0;
    EvalResult *res = malloc((size_t)n * sizeof *res);
    if (!s || !ids || !cost || !fit || !res || !tc)
        rc = st->code ? st->code : st_fail(st, ST_NOMEM, "bench farm: out of memory");
    FarmMpi fm;
    memset(&fm, 0, sizeof fm);
    fm.genome = bench_genome;
    fm.ctx = pop;
    fm.poll_us = o->poll_us;
    double busy = 0, wall = 0, master_s = 0, neat_s = 0, ideal_span = 0, max_task = 0, work = 0;
    for (int g = 0; g < o->gens && !rc; g++) {
        double sum_c = 0, max_c = 0;
        for (int i = 0; i < n; i++) {
            const Genome *ge = neat_pop_genome(pop, i);
            ids[i] = ge->id;
            cost[i] = estimated_cost(o, g, ge->id);
            double c = true_cost(o, g, ge->id);
            tc[i] = c;
            sum_c += c;
            max_c = c > max_c ? c : max_c;
        }
        ideal_span += fmax(sum_c / W, max_c);
        sim_span += simulated_span(cost, tc, n, W);
        work += sum_c;
        max_task = fmax(max_task, max_c);
        fm.generation = g;
        fm.wait_s = 0;
        double t0 = comm_now();
        SchedOps ops = farm_mpi_ops(&fm);
        if ((rc = sched_run(s, &ops, n, ids, cost, g, res, NULL, st)))
            break;
        double t1 = comm_now();
        for (int i = 0; i < n; i++) {
            busy += res[i].cpu_seconds;
            fit[i] = res[i].fitness;
        }
        if ((rc = neat_pop_advance(pop, fit, st)))
            break;
        double t2 = comm_now();
        wall += t2 - t0;
        master_s += (t1 - t0 - fm.wait_s) + (t2 - t1);
        neat_s += t2 - t1;
    }
    if (!rc)
        printf("FARMRESULT workers=%d pop=%d gens=%d efficiency=%.6f ideal=%.6f wall_s=%.6f "
               "busy_s=%.6f master_ms_per_gen=%.3f neat_ms_per_gen=%.3f max_task_ms=%.3f policy=%.6f\n",
               W, n, o->gens, busy / (W * wall), work / (W * ideal_span), wall, busy,
               1e3 * master_s / o->gens, 1e3 * neat_s / o->gens, 1e3 * max_task, work / (W * sim_span));
    fflush(stdout);
    master_stop_workers();
    farm_mpi_release(&fm);
    sched_destroy(s);
    neat_pop_destroy(pop);
    free(ids);
    free(cost);
    free(fit);
    free(res);
    free(tc);
    return rc;
}

static int parse_opts(int argc, char **argv, FarmBenchOpts *o, int *child)
{
    *o = (FarmBenchOpts){300, 3, 3, 2, 40.0, 0.6, 50, {4, 16, 32}, 3, NULL};
    *child = 0;
    int poll_us = (int)o->poll_us;
    const char *workers = NULL;
    const ArgOpt opts[] = {
        {"--child", ARG_FLAG, child, 0, 0, 0, NULL, NULL},
        {"--csv", ARG_STR, &o->csv, 0, 0, 0, "a file name", NULL},
        {"--pop", ARG_INT, &o->pop, 2, 1000000, 0, NULL, NULL},
        {"--gens", ARG_INT, &o->gens, 1, 1000000, 0, NULL, NULL},
        {"--repeats", ARG_INT, &o->repeats, 1, 1000, 0, NULL, NULL},
        {"--depth", ARG_INT, &o->depth, 1, 1000, 0, NULL, NULL},
        {"--mean-ms", ARG_DOUBLE, &o->mean_ms, 0.0, 1e6, 0, NULL, NULL}, /* 0: free evaluations */
        {"--sigma", ARG_DOUBLE, &o->sigma, 0.0, 100.0, 0, NULL, NULL},
        {"--poll-us", ARG_INT, &poll_us, 1, 10000000, 0, NULL, NULL},
        {"--workers", ARG_STR, &workers, 0, 0, 0, "a list like 4,16,32", NULL},
    };
    const ArgSpec spec = {"bench farm",
                          "bench farm [--csv FILE] [--workers 4,16,32] [--pop N] [--gens G] "
                          "[--repeats R] [--depth D] [--mean-ms MS] [--sigma S] [--poll-us US]",
                          opts, (int)(sizeof opts / sizeof opts[0]), NULL, 0, NULL};
    Status st;
    st_clear(&st);
    if (!args_parse(&spec, argc, argv, &st) && workers)
        args_int_list(spec.cmd, "--workers", workers, 1, 256, o->workers, 8, &o->n_workers, &st);
    if (st.code) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        return 2;
    }
    o->poll_us = poll_us;
    return 0;
}

typedef struct Row {
    double eff, ideal, master_ms, neat_ms, wall, max_task_ms, policy;
} Row;

static int run_child(const char *self, const FarmBenchOpts *o, int W, Row *row)
{
    char cmd[8192];
    snprintf(cmd, sizeof cmd,
             "mpirun -n %d '%s' bench farm --child --pop %d --gens %d --depth %d --mean-ms %g "
             "--sigma %g --poll-us %ld",
             W + 1, self, o->pop, o->gens, o->depth, o->mean_ms, o->sigma, o->poll_us);
    FILE *p = popen(cmd, "r");
    if (!p)
        return -1;
    char line[1024];
    int found = 0;
    while (fgets(line, sizeof line, p)) {
        int w, pp, gg;
        if (sscanf(line,
                   "FARMRESULT workers=%d pop=%d gens=%d efficiency=%lf ideal=%lf wall_s=%lf "
                   "busy_s=%*f master_ms_per_gen=%lf neat_ms_per_gen=%lf max_task_ms=%lf policy=%lf",
                   &w, &pp, &gg, &row->eff, &row->ideal, &row->wall, &row->master_ms,
                   &row->neat_ms, &row->max_task_ms, &row->policy) == 10)
            found = 1;
    }
    int st = pclose(p);
    return found && st == 0 ? 0 : -1;
}

/* A child job (under mpirun): rank 0 runs the generations, the others
 * serve sleep tasks. The exit status. */
static int child_job(int argc, char **argv, const FarmBenchOpts *o, Status *st)
{
    int rc;
    if ((rc = comm_init(&argc, &argv, st)) || comm_size() < 2) {
        fprintf(stderr, "bench farm --child: needs mpirun with >= 2 ranks%s%s\n", rc ? ": " : "",
                rc ? st->msg : "");
        comm_finalize();
        return 2;
    }
    if (comm_rank() == 0)
        rc = child_master(o, st);
    else
        rc = worker_loop(sleep_eval, NULL, o->poll_us, NULL, st);
    if (rc)
        fprintf(stderr, "bench farm: %s\n", st->msg);
    comm_finalize();
    return rc ? 1 : 0;
}

/* The repeats of one worker count, a CSV row each, and its table row.
 * 1 when a run failed. */
static int worker_row(const char *self, const FarmBenchOpts *o, int W, FILE *csv)
{
    double eff[64], master[64], neat[64], wall[64], ideal = 0, policy = 0;
    int nr = 0, failed = 0;
    for (int r = 0; r < o->repeats && r < 64; r++) {
        Row row;
        if (run_child(self, o, W, &row)) {
            fprintf(stderr, "bench farm: the run with %d workers failed\n", W);
            failed = 1;
            continue;
        }
        if (csv)
            fprintf(csv, "%d,%d,%d,%d,%g,%g,%d,%.6f,%.6f,%.6f,%.3f,%.3f,%.3f,%.6f\n", W, r, o->pop,
                    o->gens, o->mean_ms, o->sigma, o->depth, row.eff, row.ideal, row.wall,
                    row.master_ms, row.neat_ms, row.max_task_ms, row.policy);
        eff[nr] = row.eff;
        master[nr] = row.master_ms;
        neat[nr] = row.neat_ms;
        wall[nr] = row.wall;
        ideal = row.ideal;
        policy = row.policy;
        nr++;
    }
    if (!nr)
        return failed;
    double emin = eff[0], emed = stats_median(eff, nr);
    double mm = stats_median(master, nr), nm = stats_median(neat, nr);
    if (o->mean_ms > 0)
        printf("%8d %9.1f%% %9.1f%% %9.1f%% %9.1f%%", W, 100 * emin, 100 * emed, 100 * policy,
               100 * ideal);
    else /* free evaluations: no busy time to speak of */
        printf("%8d %10s %10s %10s %10s", W, "-", "-", "-", "-");
    printf(" %14.2f %12.2f %16.2f %14.3f\n", mm, nm, 1e3 * (mm - nm) / o->pop, stats_median(wall, nr));
    fflush(stdout);
    return failed;
}

int bench_farm(int argc, char **argv)
{
    int child = 0;
    int rc = parse_opts(argc, argv, &g_opts, &child);
    if (rc)
        return rc;
    const FarmBenchOpts *o = &g_opts;
    Status st;
    st_clear(&st);
    if (child)
        return child_job(argc, argv, o, &st);
    /* tools/mpi-env.sh, without overriding what the user set */
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 0);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 0);
    setenv("OMPI_MCA_rmaps_base_oversubscribe", "1", 0);
    setenv("OMPI_MCA_plm", "isolated", 0);
    setenv("OMPI_MCA_btl_vader_single_copy_mechanism", "none", 0);
    setenv("OMPI_MCA_mpi_yield_when_idle", "1", 0);
    char self[4096];
    ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
    if (len <= 0) {
        fprintf(stderr, "bench farm: cannot find its own binary (/proc/self/exe)\n");
        return 1;
    }
    self[len] = 0;
    FILE *csv = o->csv ? fopen(o->csv, "w") : NULL;
    if (o->csv && !csv) {
        fprintf(stderr, "bench farm: cannot write %s\n", o->csv);
        return 1;
    }
    if (csv)
        fprintf(csv, "workers,repeat,population,generations,mean_ms,sigma,depth,efficiency,"
                     "ideal_efficiency,wall_s,master_ms_per_gen,neat_ms_per_gen,max_task_ms,policy_efficiency\n");
    printf("bench farm: population %d, %d generations, sleep cost log-normal mean %.0f ms sigma "
           "%.2f, queue depth %d, poll %ld us, %d repeats, %ld cores\n",
           o->pop, o->gens, o->mean_ms, o->sigma, o->depth, o->poll_us, o->repeats,
           sysconf(_SC_NPROCESSORS_ONLN));
    printf("%8s %10s %10s %10s %10s %14s %12s %16s %14s\n", "workers", "eff min", "eff median", "policy", "bound",
           "master ms/gen", "of it NEAT", "other us/result", "wall s median");
    int failed = 0;
    for (int k = 0; k < o->n_workers; k++)
        failed |= worker_row(self, o, o->workers[k], csv);
    printf("efficiency = busy / (workers x wall), wall including the master's NEAT step; policy = "
           "the same order with zero latency; bound = total / (workers x max(total / workers, "
           "longest task)); master ms/gen = the master's own time (sending, receiving, the NEAT "
           "step; not its idle waits), other us/result = that less NEAT, per genome\n");
    if (csv) {
        fclose(csv);
        printf("csv: %s\n", o->csv);
    }
    return failed;
}
