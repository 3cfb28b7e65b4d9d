/* SPDX-License-Identifier: GPL-3.0-or-later */
/* master.c - the evolution loop of rank 0 (see master.h): farm config,
 * stop requests, the master's state, one generation (advance, evaluate,
 * record, checkpoint, report) and the loop. The history is in
 * master_history.c, the checkpoint in master_ckpt.c. */
#include "master_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "common/comm.h"
#include "common/farm_msg.h"
#include "common/log.h"
#include "master/farm_mpi.h"

#define F(x) offsetof(FarmParams, x)
const CfgKey farm_cfg_keys[] = {
    {"queue_depth", CFG_INT, "tasks", "2", 1, 64, NULL, F(queue_depth), CFG_NOT_IDENTITY,
     "tasks a worker holds at once: one running, the rest queued ahead so it never waits for "
     "the master. paper: not stated (no farm); 2 = one queued ahead"},
    {"poll_us", CFG_INT, "us", "50", 1, 1e6, NULL, F(poll_us), CFG_NOT_IDENTITY,
     "sleep between message probes of an idle master or worker (no busy spinning on "
     "oversubscribed nodes). paper: not stated; 50 us: bench farm at 32 workers, oversubscribed "
     "on 2 cores, runs 2.6-4.7 % below its zero-latency bound (docs/benchmarks.md; an earlier run lost "
     "~4 % at 200 us), for ~20k cheap probes/s on the master"},
};
#undef F
const int farm_cfg_n_keys = (int)(sizeof farm_cfg_keys / sizeof farm_cfg_keys[0]);

/* ---- stop requests --------------------------------------------------- */

static volatile sig_atomic_t g_stop;
static const char *g_stop_file;
static int g_stopped_by_file;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

void master_install_signal_handlers(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGUSR1, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    /* A file-size limit (ulimit -f, a site's batch limits) then makes
       write(2) fail with EFBIG, a write error like a full disk, instead of
       killing the process mid-checkpoint. */
    signal(SIGXFSZ, SIG_IGN);
}

void master_request_stop(void) { g_stop = 1; }
void master_watch_stop_file(const char *path) { g_stop_file = path; }

int master_stop_requested(void)
{
    if (!g_stop && g_stop_file && access(g_stop_file, F_OK) == 0) {
        g_stopped_by_file = 1;
        g_stop = 1;
    }
    return g_stop != 0;
}

/* ---- the master's state ---------------------------------------------- */

static void master_free(Master *m)
{
    neat_pop_destroy(m->pop);
    free(m->res);
    master_history_free(&m->h);
    genome_free(&m->champ);
    sched_destroy(m->sched);
    free(m->buf);
    free(m->ids);
    free(m->cost);
    free(m->prev_id);
    free(m->prev_cpu);
    master_pareto_free(&m->front);
    neat_novelty_free(&m->nov);
}

int master_alloc_pop_arrays(Master *m, Status *st)
{
    m->n = neat_pop_size(m->pop);
    m->res = calloc((size_t)m->n, sizeof *m->res);
    m->ids = calloc((size_t)m->n, sizeof *m->ids);
    m->cost = calloc((size_t)m->n, sizeof *m->cost);
    m->prev_id = calloc((size_t)m->n, sizeof *m->prev_id);
    m->prev_cpu = calloc((size_t)m->n, sizeof *m->prev_cpu);
    if (!m->res || !m->ids || !m->cost || !m->prev_id || !m->prev_cpu)
        return st_fail(st, ST_NOMEM, "master: out of memory for a population of %d", m->n);
    return 0;
}

/* ---- one generation ------------------------------------------------- */

static const Genome *pop_genome(void *ctx, int task)
{
    return neat_pop_genome(((const Master *)ctx)->pop, task);
}

static int find_prev(const Master *m, int64_t id)
{
    int lo = 0, hi = m->n_prev - 1;
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        if (m->prev_id[mid] == id)
            return mid;
        if (m->prev_id[mid] < id)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

/* Expected cost: the genome's own last time if it was evaluated in the
 * previous generation (an elite), else genes x last generation's time per
 * gene (genes alone in generation 0). Only the order of work depends on
 * it, never a result. */
static void estimate_costs(Master *m)
{
    for (int i = 0; i < m->n; i++) {
        const Genome *g = neat_pop_genome(m->pop, i);
        m->ids[i] = g->id;
        double genes = (double)(g->n_nodes + genome_count_enabled(g));
        int k = find_prev(m, g->id);
        m->cost[i] = k >= 0 ? m->prev_cpu[k]
                            : (m->prev_cpu_per_gene > 0 ? m->prev_cpu_per_gene * genes : genes);
    }
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static void remember_costs(Master *m)
{
    /* ids sorted with their times: sort an index by id. */
    double sum_cpu = 0, sum_genes = 0;
    int64_t *pairs = malloc((size_t)m->n * 2 * sizeof *pairs);
    if (!pairs) {
        m->n_prev = 0;
        return;
    }
    for (int i = 0; i < m->n; i++) {
        const Genome *g = neat_pop_genome(m->pop, i);
        pairs[2 * i] = m->res[i].genome_id;
        pairs[2 * i + 1] = i;
        sum_cpu += m->res[i].cpu_seconds;
        sum_genes += (double)(g->n_nodes + genome_count_enabled(g));
    }
    qsort(pairs, (size_t)m->n, 2 * sizeof *pairs, cmp_i64);
    for (int i = 0; i < m->n; i++) {
        m->prev_id[i] = pairs[2 * i];
        m->prev_cpu[i] = m->res[pairs[2 * i + 1]].cpu_seconds;
    }
    m->n_prev = m->n;
    m->prev_cpu_per_gene = sum_genes > 0 ? sum_cpu / sum_genes : 0;
    free(pairs);
}

/* Untrusted numbers from an evaluation: non-finite or negative become 0
 * with the non-finite flag (never a crash, never NaN into NEAT). */
static int sanitize(EvalResult *r)
{
    int bad = 0;
    double *v[3] = {&r->fitness, &r->d1, &r->d2};
    for (int k = 0; k < 3; k++)
        if (!isfinite(*v[k]) || *v[k] < 0) {
            *v[k] = 0;
            bad = 1;
        }
    if (!isfinite(r->size_ratio) || r->size_ratio < 0) {
        r->size_ratio = 0;
        bad = 1;
    }
    for (int k = 0; k < RESULT_MAX_STAGES; k++) {
        if (!isfinite(r->stage_distance[k]) || r->stage_distance[k] < 0) {
            r->stage_distance[k] = 0;
            bad = 1;
        }
        double *d[2] = {&r->stage_dx[k], &r->stage_dy[k]};
        for (int j = 0; j < 2; j++)
            if (!isfinite(*d[j])) {
                *d[j] = 0;
                bad = 1;
            }
    }
    if (bad) {
        r->flags |= EVAL_FLAG_NONFINITE;
        r->fitness = 0;
    }
    if (!isfinite(r->cpu_seconds) || r->cpu_seconds < 0)
        r->cpu_seconds = 0;
    return bad;
}

static int evaluate(Master *m, Status *st)
{
    m->cur_gen = (int32_t)neat_pop_generation(m->pop);
    estimate_costs(m);
    int rc = 0;
    if (m->n_workers == 0) {
        for (int i = 0; i < m->n && !rc; i++) {
            double t0 = comm_now();
            memset(&m->res[i], 0, sizeof m->res[i]);
            rc = m->r->eval(m->r->eval_ctx, FARM_TASK_EVAL, neat_pop_genome(m->pop, i), m->cur_gen,
                            &m->res[i], st);
            m->res[i].genome_id = m->ids[i];
            m->res[i].generation = m->cur_gen;
            if (m->res[i].cpu_seconds <= 0)
                m->res[i].cpu_seconds = comm_now() - t0;
        }
    } else {
        FarmMpi fm;
        memset(&fm, 0, sizeof fm);
        fm.genome = pop_genome;
        fm.ctx = m;
        fm.generation = m->cur_gen;
        fm.poll_us = m->r->farm->poll_us;
        fm.buf = m->buf; /* reuse one buffer across generations */
        fm.cap = m->cap;
        SchedOps ops = farm_mpi_ops(&fm);
        rc = sched_run(m->sched, &ops, m->n, m->ids, m->cost, m->cur_gen, m->res, NULL, st);
        m->buf = fm.buf;
        m->cap = fm.cap;
    }
    if (rc)
        return rc;
    int bad = 0;
    for (int i = 0; i < m->n; i++)
        bad += sanitize(&m->res[i]);
    if (bad)
        log_warn("generation %d: %d evaluation(s) gave non-finite or negative numbers: fitness 0",
                 (int)m->cur_gen, bad);
    return 0;
}


/* DIR/timings.csv, appended one whole row at a time by write(2). */
typedef struct Timings {
    int fd; /* -1: no timings */
    char path[4200];
} Timings;

/* Appends line; a failed or short write (disk full, ...) is cut off again,
 * so the file keeps whole rows, and is ST_IO "PATH: cannot write: REASON". */
static int timings_append(Timings *t, const char *line, Status *st)
{
    off_t end = lseek(t->fd, 0, SEEK_END);
    size_t n = strlen(line), done = 0;
    errno = 0;
    while (done < n) {
        ssize_t w = write(t->fd, line + done, n - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            break;
        done += (size_t)w;
    }
    if (done == n)
        return 0;
    int e = errno ? errno : EIO;
    /* /dev/full and the like cannot be cut: nothing was kept there */
    int cut = end >= 0 ? ftruncate(t->fd, end) : -1;
    (void)cut;
    return st_fail(st, ST_IO, "%s: cannot write: %s", t->path, strerror(e));
}

/* Opens (or creates, with its header) DIR/timings.csv. One that cannot be
 * opened is a warning (no timings); a header that cannot be written is
 * ST_IO, as a row would be. */
static int timings_open(Timings *t, const char *dir, Status *st)
{
    snprintf(t->path, sizeof t->path, "%s/timings.csv", dir);
    t->fd = open(t->path, O_WRONLY | O_APPEND | O_CREAT, 0644);
    if (t->fd < 0) {
        log_warn("%s: cannot open (%s): no timings", t->path, strerror(errno));
        return 0;
    }
    struct stat sb;
    if (fstat(t->fd, &sb) == 0 && sb.st_size == 0)
        return timings_append(t,
                              "generation,wall_s,evaluations,evals_per_s,eval_cpu_s,max_eval_s,"
                              "master_s,workers,guard_s\n",
                              st);
    return 0;
}

static void fmt_eta(double s, char *out, size_t n)
{
    if (!(s >= 0) || s > 1e8) {
        snprintf(out, n, "?");
        return;
    }
    long t = (long)(s + 0.5);
    snprintf(out, n, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
}

void master_stop_workers(void)
{
    Status st;
    st_clear(&st);
    for (int w = 1; w < comm_size(); w++)
        comm_send(w, COMM_TAG_STOP, NULL, 0, &st);
    comm_flush(&st);
}

/* Checks, then a fresh population or the resumed state, and the
 * scheduler when there are workers. */
static int start(Master *m, int *fresh, Status *st)
{
    const MasterRun *r = m->r;
    int rc = 0;
    if (m->n_workers == 0 && !r->eval)
        rc = st_fail(st, ST_INVALID, "master: one rank and no in-process evaluation");
    if (!rc)
        rc = master_ckpt_prepare(m, fresh, st);
    if (!rc && *fresh) {
        m->pop = neat_pop_create(r->neat, r->n_inputs, r->n_outputs, r->seed, st);
        rc = m->pop ? master_alloc_pop_arrays(m, st) : (st && st->code ? st->code : ST_INVALID);
        master_novelty_start(m);
    }
    if (!rc && m->n_workers > 0 && !(m->sched = sched_create(m->n_workers, r->farm->queue_depth, st)))
        rc = ST_NOMEM;
    return rc;
}

/* Clock readings of one generation, for timings.csv. */
typedef struct GenClock {
    double t0, te0, te1, t1; /* start; evaluation start and end; end (checkpoint included) */
} GenClock;

/* One generation: the next population from the last one's scores ([neat]
 * selection; fit: scratch of the population's size), its evaluation, the history row,
 * and the checkpoint when one is due. */
static int one_generation(Master *m, double *fit, GenClock *c, Status *st)
{
    const MasterRun *r = m->r;
    int rc;
    c->t0 = comm_now();
    if (m->need_advance) {
        remember_costs(m);
        if ((rc = master_select_scores(m, fit, st)) || (rc = neat_pop_advance(m->pop, fit, st)))
            return rc;
        m->need_advance = 0;
    }
    c->te0 = comm_now();
    if ((rc = evaluate(m, st)))
        return rc;
    c->te1 = comm_now();
    if ((rc = master_record(m, st)) || (rc = master_step_guard(m, st)))
        return rc;
    m->gen_done++;
    m->need_advance = 1;
    if (m->gen_done >= r->stop_generation || master_stop_requested() ||
        m->gen_done % r->checkpoint_every == 0)
        if ((rc = master_ckpt_write(m, st)))
            return rc;
    c->t1 = comm_now();
    return 0;
}

/* The generation's row of timings.csv (when open) and, unless quiet, its
 * progress line with the ETA of the remaining generations. 0, or ST_IO
 * when the row cannot be written. */
static int report(const Master *m, Timings *timings, const GenClock *c, double t_start,
                  int gens_this_run, Status *st)
{
    const MasterRun *r = m->r;
    double wall = c->t1 - c->t0, cpu = 0, cpu_max = 0;
    for (int i = 0; i < m->n; i++) {
        cpu += m->res[i].cpu_seconds;
        if (m->res[i].cpu_seconds > cpu_max)
            cpu_max = m->res[i].cpu_seconds;
    }
    double eps = wall > 0 ? m->n / wall : 0;
    if (timings->fd >= 0) {
        char row[256];
        snprintf(row, sizeof row, "%d,%.6f,%d,%.3f,%.6f,%.6f,%.6f,%d,%.6f\n", m->gen_done - 1, wall, m->n,
                 eps, cpu, cpu_max, (c->te0 - c->t0) + (c->t1 - c->te1) - m->guard_s, m->n_workers,
                 m->guard_s);
        int rc = timings_append(timings, row, st);
        if (rc)
            return rc;
    }
    if (!r->quiet) {
        char eta[32];
        fmt_eta((c->t1 - t_start) / gens_this_run * (r->stop_generation - m->gen_done), eta, sizeof eta);
        int g = m->h.n - 1;
        printf("gen %d (%d/%d)  best %.4g  mean %.4g  d1 %.4g  d2 %.4g  species %lld  evals/s %.1f  "
               "ETA %s\n",
               m->gen_done - 1, m->gen_done, r->stop_generation, m->h.row[g].best_fitness, m->h.row[g].mean_fitness,
               m->h.row[g].best_d1, m->h.row[g].best_d2, (long long)m->h.row[g].n_species, eps, eta);
        fflush(stdout);
    }
    return 0;
}

int master_run(const MasterRun *r, MasterOutcome *outcome, Status *st)
{
    Master m;
    memset(&m, 0, sizeof m);
    genome_init(&m.champ);
    m.r = r;
    m.n_workers = comm_size() - 1;
    m.last_ckpt = -1;
    Timings timings = {-1, ""};
    double *fit = NULL;
    int fresh = 0;
    int rc = r->n_stages >= 1 && r->n_stages <= RESULT_MAX_STAGES && r->stages
                 ? start(&m, &fresh, st)
                 : st_fail(st, ST_INVALID, "master: a life of %d stages ('%s'), expected 1..%d",
                           r->n_stages, r->stages ? r->stages : "", RESULT_MAX_STAGES);
    if (rc)
        goto out;
    if ((rc = timings_open(&timings, r->out_dir, st))) {
        m.write_failed = 1;
        goto out;
    }
    if (!fresh && m.gen_done >= r->stop_generation)
        log_info("%s has %d generations done (0..%d), the run stops at %d: nothing to do", r->out_dir,
                 m.gen_done, m.gen_done - 1, r->stop_generation);
    else if (!fresh)
        log_info("resuming %s at generation %d", r->out_dir, m.gen_done);
    double t_start = comm_now();
    int gens_this_run = 0;
    fit = malloc((size_t)m.n * sizeof *fit);
    if (!fit) {
        rc = st_fail(st, ST_NOMEM, "master: out of memory");
        goto out;
    }
    while (m.gen_done < r->stop_generation && !master_stop_requested()) {
        GenClock c;
        if ((rc = one_generation(&m, fit, &c, st)))
            break;
        gens_this_run++;
        if ((rc = report(&m, &timings, &c, t_start, gens_this_run, st))) {
            m.write_failed = 1;
            break;
        }
    }
    if (!rc && m.gen_done > 0 && m.last_ckpt != m.gen_done)
        rc = master_ckpt_write(&m, st);
    if (!rc && master_stop_requested() && m.gen_done < r->stop_generation) {
        char by[512] = "";
        if (g_stopped_by_file)
            snprintf(by, sizeof by, " (%s exists)", g_stop_file);
        if (gens_this_run > 0)
            log_info("stop requested%s: checkpoint after generation %d written (%d of %d generations done), exiting",
                     by, m.gen_done - 1, m.gen_done, r->stop_generation);
        else if (m.gen_done > 0)
            log_info("stop requested%s before generation %d: the checkpoint stands (%d of %d generations done), exiting",
                     by, m.gen_done, m.gen_done, r->stop_generation);
        else
            log_info("stop requested%s before the first generation: no checkpoint written, exiting", by);
    }
out:
    free(fit);
    if (timings.fd >= 0)
        close(timings.fd);
    if (m.n_workers > 0)
        master_stop_workers();
    if (!rc && outcome)
        *outcome = m.gen_done >= r->stop_generation ? MASTER_FINISHED : MASTER_STOPPED;
    else if (rc && outcome && m.write_failed)
        *outcome = MASTER_WRITE_FAILED;
    master_free(&m);
    return rc;
}
