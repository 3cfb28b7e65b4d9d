/* SPDX-License-Identifier: GPL-3.0-or-later */
/* sched.c - self-scheduling farm of one generation (see sched.h). */
#include "sched.h"

#include <stdlib.h>
#include <string.h>

#include "common/log.h"

struct Sched {
    int n_workers, depth;
    int *held;      /* tasks held per worker */
    int cap;        /* capacity of the per-task arrays */
    int *order;     /* task indices, biggest cost first */
    int *assigned;  /* worker per task, -1 before it is sent */
    unsigned char *done;
    int64_t *key_id; /* ids sorted, with key_task their task index */
    int *key_task;
    const double *cost_sort; /* for the comparators */
    const int64_t *id_sort;
    int in_flight;
};

Sched *sched_create(int n_workers, int depth, Status *st)
{
    if (n_workers < 1 || depth < 1) {
        st_fail(st, ST_INVALID, "sched: need at least one worker and depth >= 1 (got %d, %d)",
                n_workers, depth);
        return NULL;
    }
    Sched *s = calloc(1, sizeof *s);
    if (!s || !(s->held = calloc((size_t)n_workers, sizeof *s->held))) {
        free(s);
        st_fail(st, ST_NOMEM, "sched: out of memory for %d workers", n_workers);
        return NULL;
    }
    s->n_workers = n_workers;
    s->depth = depth;
    return s;
}

void sched_destroy(Sched *s)
{
    if (!s)
        return;
    free(s->held);
    free(s->order);
    free(s->assigned);
    free(s->done);
    free(s->key_id);
    free(s->key_task);
    free(s);
}

int sched_in_flight(const Sched *s) { return s ? s->in_flight : 0; }

static int reserve(Sched *s, int n, Status *st)
{
    if (n <= s->cap)
        return 0;
    int *o = realloc(s->order, (size_t)n * sizeof *o);
    if (o)
        s->order = o;
    int *a = realloc(s->assigned, (size_t)n * sizeof *a);
    if (a)
        s->assigned = a;
    unsigned char *d = realloc(s->done, (size_t)n);
    if (d)
        s->done = d;
    int64_t *k = realloc(s->key_id, (size_t)n * sizeof *k);
    if (k)
        s->key_id = k;
    int *kt = realloc(s->key_task, (size_t)n * sizeof *kt);
    if (kt)
        s->key_task = kt;
    if (!o || !a || !d || !k || !kt)
        return st_fail(st, ST_NOMEM, "sched: out of memory for %d tasks", n);
    s->cap = n;
    return 0;
}

/* qsort has no context argument: a file-level pointer, set just around
 * the calls (the scheduler is single-threaded). */
static const Sched *g_sort;

static int by_cost_desc(const void *a, const void *b)
{
    int i = *(const int *)a, j = *(const int *)b;
    double ci = g_sort->cost_sort[i], cj = g_sort->cost_sort[j];
    if (ci > cj)
        return -1;
    if (ci < cj)
        return 1;
    return (i > j) - (i < j);
}

static int by_id(const void *a, const void *b)
{
    int64_t x = g_sort->id_sort[*(const int *)a], y = g_sort->id_sort[*(const int *)b];
    return (x > y) - (x < y);
}

/* Task index of genome id, or -1 (binary search in key_id). */
static int find_task(const Sched *s, int n, int64_t id)
{
    int lo = 0, hi = n - 1;
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        if (s->key_id[mid] == id)
            return s->key_task[mid];
        if (s->key_id[mid] < id)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

static int give(Sched *s, const SchedOps *ops, int worker, int task, SchedStats *stats, Status *st)
{
    int rc = ops->send(ops->ctx, worker, task, st);
    if (rc)
        return rc;
    s->assigned[task] = worker;
    s->held[worker]++;
    s->in_flight++;
    stats->sent++;
    if (s->held[worker] > stats->max_in_flight)
        stats->max_in_flight = s->held[worker];
    return 0;
}

/* The generation's plan: tasks by expected cost (biggest first) and by
 * genome id (for lookups), nothing assigned or held. 0, ST_INVALID for an
 * id given twice, or reserve's ST_NOMEM. */
static int plan(Sched *s, int n_tasks, const int64_t *ids, const double *cost, int32_t generation,
                Status *st)
{
    int rc = reserve(s, n_tasks, st);
    if (rc)
        return rc;
    s->cost_sort = cost;
    s->id_sort = ids;
    g_sort = s;
    for (int i = 0; i < n_tasks; i++) {
        s->order[i] = i;
        s->key_task[i] = i;
        s->assigned[i] = -1;
        s->done[i] = 0;
    }
    qsort(s->order, (size_t)n_tasks, sizeof *s->order, by_cost_desc);
    qsort(s->key_task, (size_t)n_tasks, sizeof *s->key_task, by_id);
    g_sort = NULL;
    for (int i = 0; i < n_tasks; i++) {
        s->key_id[i] = ids[s->key_task[i]];
        if (i && s->key_id[i] == s->key_id[i - 1])
            return st_fail(st, ST_INVALID, "sched: genome id %lld appears twice in generation %d",
                           (long long)s->key_id[i], (int)generation);
    }
    for (int w = 0; w < s->n_workers; w++)
        s->held[w] = 0;
    s->in_flight = 0;
    return 0;
}

/* The task a result from worker answers, or -1 when it is rejected
 * (another generation, an unknown genome, a second result, or a worker
 * the task was not given to), counted in stats and logged. */
static int accept_task(Sched *s, int n_tasks, int32_t generation, int worker, const EvalResult *res,
                       SchedStats *stats)
{
    int task = find_task(s, n_tasks, res->genome_id);
    if (res->generation != generation) {
        stats->rejected_stale++;
        log_warn("sched: result for genome %lld of generation %d rejected (now %d)",
                 (long long)res->genome_id, (int)res->generation, (int)generation);
        return -1;
    }
    if (task < 0) {
        stats->rejected_unknown++;
        log_warn("sched: result for unknown genome %lld rejected", (long long)res->genome_id);
        return -1;
    }
    if (s->done[task]) {
        stats->rejected_duplicate++;
        log_warn("sched: second result for genome %lld rejected", (long long)res->genome_id);
        return -1;
    }
    if (worker < 0 || worker >= s->n_workers || s->assigned[task] != worker) {
        stats->rejected_worker++;
        log_warn("sched: result for genome %lld from worker %d rejected (given to %d)",
                 (long long)res->genome_id, worker, s->assigned[task]);
        return -1;
    }
    return task;
}

int sched_run(Sched *s, const SchedOps *ops, int n_tasks, const int64_t *ids, const double *cost,
              int32_t generation, EvalResult *out, SchedStats *stats_out, Status *st)
{
    SchedStats stats;
    memset(&stats, 0, sizeof stats);
    int rc = plan(s, n_tasks, ids, cost, generation, st);
    if (rc)
        return rc;
    int next = 0;
    /* Round-robin fill: the biggest tasks start first, one per worker,
     * then the queued-ahead ones. A task is queued behind another only
     * while more tasks are unsent than there are workers: near the end of
     * a generation a queued task would wait on a busy worker while
     * another one idles, so the last tasks go only to idle workers. */
    for (int d = 0; d < s->depth && next < n_tasks; d++)
        for (int w = 0; w < s->n_workers && next < n_tasks; w++) {
            if (d > 0 && n_tasks - next <= s->n_workers)
                break;
            if ((rc = give(s, ops, w, s->order[next++], &stats, st)))
                goto out;
        }

    while (stats.accepted < n_tasks) {
        int worker = -1, got = 0;
        EvalResult res;
        if ((rc = ops->recv(ops->ctx, &worker, &res, &got, st)))
            goto out;
        if (!got)
            continue;
        int task = accept_task(s, n_tasks, generation, worker, &res, &stats);
        if (task < 0)
            continue;
        out[task] = res;
        s->done[task] = 1;
        s->held[worker]--;
        s->in_flight--;
        stats.accepted++;
        /* Top this worker up to depth (only to 1 near the end, see above). */
        while (next < n_tasks && s->held[worker] < s->depth &&
               (s->held[worker] == 0 || n_tasks - next > s->n_workers))
            if ((rc = give(s, ops, worker, s->order[next++], &stats, st)))
                goto out;
    }
    rc = 0;
out:
    if (stats_out)
        *stats_out = stats;
    return rc;
}
