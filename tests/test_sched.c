/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_sched.c - the task farm with a fake transport: results late, out
 * of order, stale, unknown, duplicated; biggest expected cost first; at
 * least one task queued ahead per worker. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/log.h"
#include "common/rng.h"
#include "master/sched.h"

#define MAX_T 512
#define MAX_W 16

/* A fake farm: each worker holds a list of tasks; recv picks a random
 * worker and a random task of its list (so results come back in any
 * order), sometimes reports nothing, and, when asked, slips in bogus
 * results first. */
typedef struct Fake {
    Rng rng;
    int n_workers;
    int held[MAX_W][MAX_T];
    int n_held[MAX_W];
    int max_held;
    int send_log[MAX_T]; /* task of the k-th send */
    int n_sent;
    int n_total;
    int late_queued; /* tasks queued behind a busy worker near the end */
    const int64_t *ids;
    int32_t gen;
    int bogus_left; /* bogus results still to inject */
    int fail_at_send; /* -1: never */
    int last_worker, last_task;
} Fake;

static int fake_send(void *ctx, int worker, int task, Status *st)
{
    Fake *f = ctx;
    if (f->n_sent == f->fail_at_send)
        return st_fail(st, ST_MPI, "fake: send %d fails", f->n_sent);
    if (f->n_held[worker] > 0 && f->n_total - f->n_sent <= f->n_workers)
        f->late_queued++;
    f->held[worker][f->n_held[worker]++] = task;
    if (f->n_held[worker] > f->max_held)
        f->max_held = f->n_held[worker];
    f->send_log[f->n_sent++] = task;
    return 0;
}

static int fake_recv(void *ctx, int *worker, EvalResult *res, int *got, Status *st)
{
    (void)st;
    Fake *f = ctx;
    *got = 0;
    if (rng_chance(&f->rng, 0.2))
        return 0; /* "nothing yet" */
    int w = (int)rng_below(&f->rng, f->n_workers);
    if (f->n_held[w] == 0)
        return 0;
    memset(res, 0, sizeof *res);
    if (f->bogus_left > 0 && f->last_task >= 0) {
        int kind = f->bogus_left-- % 4;
        *worker = f->last_worker;
        res->genome_id = f->ids[f->last_task];
        res->generation = f->gen;
        if (kind == 0)
            res->generation = f->gen - 1; /* stale */
        else if (kind == 1)
            res->genome_id = -12345; /* unknown */
        else if (kind == 3) { /* a pending task, reported by another worker */
            res->genome_id = f->ids[f->held[w][0]];
            *worker = (w + 1) % f->n_workers;
        }
        /* kind 2: duplicate of an accepted result */
        res->d1 = -1.0; /* marks a bogus record */
        *got = 1;
        return 0;
    }
    int k = (int)rng_below(&f->rng, f->n_held[w]);
    int task = f->held[w][k];
    f->held[w][k] = f->held[w][--f->n_held[w]];
    *worker = w;
    res->genome_id = f->ids[task];
    res->generation = f->gen;
    res->d1 = (double)task;
    res->fitness = 2.0 * (double)task;
    f->last_worker = w;
    f->last_task = task;
    *got = 1;
    return 0;
}

static void fake_init(Fake *f, int n_workers, const int64_t *ids, int32_t gen, uint64_t seed)
{
    memset(f, 0, sizeof *f);
    f->n_total = MAX_T; /* set to the task count by the tests that check it */
    rng_stream(&f->rng, seed, 0, 0, RNG_PURPOSE_TEST);
    f->n_workers = n_workers;
    f->ids = ids;
    f->gen = gen;
    f->fail_at_send = -1;
    f->last_task = -1;
}

static void make_tasks(int n, int64_t *ids, double *cost, uint64_t seed)
{
    Rng r;
    rng_stream(&r, seed, 1, 0, RNG_PURPOSE_TEST);
    for (int i = 0; i < n; i++) {
        ids[i] = 1000 + 7 * (int64_t)(n - i); /* ids unrelated to index order */
        cost[i] = (double)rng_below(&r, 50);  /* many ties on purpose */
    }
}

static void test_sched_results_stored_by_id_whatever_the_order(void **state)
{
    (void)state;
    for (int trial = 0; trial < 20; trial++) {
        int n = 1 + (int)(trial * 37 % 300), nw = 1 + trial % MAX_W;
        int64_t ids[MAX_T];
        double cost[MAX_T];
        EvalResult out[MAX_T];
        make_tasks(n, ids, cost, (uint64_t)trial);
        Fake f;
        fake_init(&f, nw, ids, 5, (uint64_t)trial);
        f.n_total = n;
        SchedOps ops = {&f, fake_send, fake_recv};
        Status st;
        st_clear(&st);
        Sched *s = sched_create(nw, 2, &st);
        assert_non_null(s);
        SchedStats stats;
        assert_int_equal(sched_run(s, &ops, n, ids, cost, 5, out, &stats, &st), 0);
        for (int i = 0; i < n; i++) {
            assert_int_equal(out[i].genome_id, ids[i]);
            assert_true(out[i].d1 == (double)i); /* exact: integers */
            assert_int_equal(out[i].generation, 5);
        }
        assert_int_equal(stats.sent, n);
        assert_int_equal(stats.accepted, n);
        assert_int_equal(sched_in_flight(s), 0);
        assert_int_equal(f.late_queued, 0); /* the tail goes to idle workers only */
        for (int w = 0; w < nw; w++)
            assert_int_equal(f.n_held[w], 0);
        sched_destroy(s);
    }
}

static void test_sched_biggest_cost_first(void **state)
{
    (void)state;
    int n = 300, nw = 8;
    int64_t ids[MAX_T];
    double cost[MAX_T];
    EvalResult out[MAX_T];
    make_tasks(n, ids, cost, 99);
    Fake f;
    fake_init(&f, nw, ids, 0, 99);
    SchedOps ops = {&f, fake_send, fake_recv};
    Sched *s = sched_create(nw, 2, NULL);
    assert_int_equal(sched_run(s, &ops, n, ids, cost, 0, out, NULL, NULL), 0);
    /* Sends go out in non-increasing cost, ties by lower index. */
    for (int k = 1; k < n; k++) {
        int a = f.send_log[k - 1], b = f.send_log[k];
        assert_true(cost[a] > cost[b] || (cost[a] == cost[b] && a < b));
    }
    sched_destroy(s);
}

static void test_sched_queues_ahead_but_never_over_depth(void **state)
{
    (void)state;
    int n = 200, nw = 5;
    int64_t ids[MAX_T];
    double cost[MAX_T];
    EvalResult out[MAX_T];
    make_tasks(n, ids, cost, 3);
    for (int depth = 1; depth <= 3; depth++) {
        Fake f;
        fake_init(&f, nw, ids, 0, 3);
        SchedOps ops = {&f, fake_send, fake_recv};
        Sched *s = sched_create(nw, depth, NULL);
        SchedStats stats;
        assert_int_equal(sched_run(s, &ops, n, ids, cost, 0, out, &stats, NULL), 0);
        /* With n >> workers every worker is filled to depth and no further. */
        assert_int_equal(f.max_held, depth);
        assert_int_equal(stats.max_in_flight, depth);
        sched_destroy(s);
    }
}

static void test_sched_rejects_stale_unknown_duplicate_and_wrong_worker(void **state)
{
    (void)state;
    int n = 100, nw = 4;
    int64_t ids[MAX_T];
    double cost[MAX_T];
    EvalResult out[MAX_T];
    make_tasks(n, ids, cost, 11);
    Fake f;
    fake_init(&f, nw, ids, 7, 11);
    f.bogus_left = 40;
    SchedOps ops = {&f, fake_send, fake_recv};
    Sched *s = sched_create(nw, 2, NULL);
    SchedStats stats;
    LogLevel old = log_get_level();
    log_set_level(LOG_ERROR); /* the rejections are logged as warnings */
    assert_int_equal(sched_run(s, &ops, n, ids, cost, 7, out, &stats, NULL), 0);
    log_set_level(old);
    assert_int_equal(stats.rejected_stale + stats.rejected_unknown + stats.rejected_duplicate +
                         stats.rejected_worker,
                     40);
    assert_int_equal(stats.rejected_stale, 10);
    assert_int_equal(stats.rejected_unknown, 10);
    assert_int_equal(stats.rejected_duplicate, 10);
    assert_int_equal(stats.rejected_worker, 10);
    for (int i = 0; i < n; i++) {
        assert_int_equal(out[i].genome_id, ids[i]);
        assert_true(out[i].d1 == (double)i); /* never a bogus record (d1 = -1) */
    }
    sched_destroy(s);
}

static void test_sched_transport_failure_is_reported(void **state)
{
    (void)state;
    int n = 50, nw = 3;
    int64_t ids[MAX_T];
    double cost[MAX_T];
    EvalResult out[MAX_T];
    make_tasks(n, ids, cost, 5);
    Fake f;
    fake_init(&f, nw, ids, 0, 5);
    f.fail_at_send = 20;
    SchedOps ops = {&f, fake_send, fake_recv};
    Sched *s = sched_create(nw, 2, NULL);
    Status st;
    st_clear(&st);
    assert_int_equal(sched_run(s, &ops, n, ids, cost, 0, out, NULL, &st), ST_MPI);
    assert_non_null(strstr(st.msg, "send 20 fails"));
    /* What is still owed is what was sent and not received. */
    int owed = 0;
    for (int w = 0; w < nw; w++)
        owed += f.n_held[w];
    assert_int_equal(sched_in_flight(s), owed);
    sched_destroy(s);
}

static void test_sched_duplicate_ids_refused(void **state)
{
    (void)state;
    int64_t ids[3] = {4, 9, 4};
    double cost[3] = {1, 2, 3};
    EvalResult out[3];
    Fake f;
    fake_init(&f, 1, ids, 0, 1);
    SchedOps ops = {&f, fake_send, fake_recv};
    Sched *s = sched_create(1, 2, NULL);
    Status st;
    st_clear(&st);
    assert_int_equal(sched_run(s, &ops, 3, ids, cost, 0, out, NULL, &st), ST_INVALID);
    assert_non_null(strstr(st.msg, "genome id 4 appears twice"));
    assert_int_equal(f.n_sent, 0);
    sched_destroy(s);
    assert_null(sched_create(0, 2, &st));
    sched_destroy(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sched_results_stored_by_id_whatever_the_order),
        cmocka_unit_test(test_sched_biggest_cost_first),
        cmocka_unit_test(test_sched_queues_ahead_but_never_over_depth),
        cmocka_unit_test(test_sched_rejects_stale_unknown_duplicate_and_wrong_worker),
        cmocka_unit_test(test_sched_transport_failure_is_reported),
        cmocka_unit_test(test_sched_duplicate_ids_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
