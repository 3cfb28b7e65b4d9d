/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_master.c - the master loop in serial mode with synthetic
 * evaluations: untrusted numbers (NaN, inf, negative) become fitness 0
 * with the NONFINITE flag and the run goes on; history and champion
 * follow the results; a run stopped and resumed equals the straight run
 * byte for byte; a stop request before the end gives MASTER_STOPPED. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/ckpt.h"
#include "common/log.h"
#include "master/master.h"

static char g_dir[256];

static int setup(void **state)
{
    (void)state;
    snprintf(g_dir, sizeof g_dir, "/tmp/test_master.XXXXXX");
    log_set_level(LOG_ERROR); /* the sanitising warnings are expected here */
    return mkdtemp(g_dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* fitness = |sum of weights| (finite, deterministic); every 5th genome
 * (by id) NaN, every 7th -1, every 11th +inf; every 3rd an invalid body. */
static int g_stop_at_call;
static int synth_eval(void *ctx, uint32_t kind, const Genome *g, int32_t generation, EvalResult *out,
                      Status *st)
{
    (void)st, (void)kind;
    int *calls = ctx;
    (*calls)++;
    if (g_stop_at_call && *calls == g_stop_at_call)
        master_request_stop(); /* as the signal handler does */
    memset(out, 0, sizeof *out);
    out->genome_id = g->id;
    out->generation = generation;
    double s = 0;
    for (int i = 0; i < g->n_conns; i++)
        s += g->conns[i].weight;
    out->d1 = fabs(s);
    out->d2 = 1.0;
    out->fitness = fabs(s);
    out->cells_larva = 3;
    out->cells_adult = 4;
    out->size_ratio = 4.0 / 3.0;
    if (g->id % 3 == 0) {
        out->flags = EVAL_FLAG_INVALID_LARVA | EVAL_FLAG_INVALID_ADULT;
        out->d1 = out->d2 = out->fitness = 0;
    }
    if (g->id % 5 == 0)
        out->fitness = NAN;
    else if (g->id % 7 == 0)
        out->fitness = -1;
    else if (g->id % 11 == 0)
        out->d2 = INFINITY;
    return 0;
}

static NeatParams g_neat;
static FarmParams g_farm = {2, 50};

static MasterRun make_run(const char *dir, int stop, int resume, int *calls)
{
    MasterRun r;
    memset(&r, 0, sizeof r);
    r.out_dir = dir;
    r.resume = resume;
    r.stop_generation = stop;
    r.checkpoint_every = 2;
    r.quiet = 1;
    r.seed = 9;
    r.neat = &g_neat;
    r.n_inputs = 6;
    r.n_outputs = 7;
    r.farm = &g_farm;
    r.config_hash = "00000000000000aa";
    r.config_text = "";
    r.config_resolved = "";
    r.git_rev = "test";
    r.scenario = "synthetic";
    r.stages = "water:600, land:600";
    r.n_stages = 2;
    r.eval = synth_eval;
    r.eval_ctx = calls;
    return r;
}

static void subdir(char *out, size_t n, const char *name)
{
    snprintf(out, n, "%s/%s", g_dir, name);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "mkdir -p '%s'", out);
    assert_int_equal(system(cmd), 0);
}

static int files_equal(const char *p, const char *q)
{
    char cmd[1400];
    snprintf(cmd, sizeof cmd, "cmp -s '%s' '%s'", p, q);
    return system(cmd) == 0;
}

static void test_master_untrusted_numbers_become_zero(void **state)
{
    (void)state;
    assert_int_equal(neat_params_default(&g_neat, NULL), 0);
    g_neat.population = 24;
    char d[512];
    subdir(d, sizeof d, "nan");
    int calls = 0;
    MasterRun r = make_run(d, 3, 0, &calls);
    MasterOutcome oc;
    Status st;
    st_clear(&st);
    assert_int_equal(master_run(&r, &oc, &st), 0);
    assert_int_equal(oc, MASTER_FINISHED);
    assert_int_equal(calls, 3 * 24);
    char p[600];
    snprintf(p, sizeof p, "%s/%s", d, CKPT_FILE);
    CkptMeta m;
    CkptFile *f = ckpt_open(p, &m, &st);
    assert_non_null(f);
    assert_int_equal(m.generation, 3);
    Bundle pop, hist;
    bundle_init(&pop);
    bundle_init(&hist);
    assert_int_equal(ckpt_read_group(f, "population", &pop, &st), 0);
    assert_int_equal(ckpt_read_group(f, "history", &hist, &st), 0);
    const int64_t *id = bundle_get(&pop, "genome_id", BUNDLE_I64)->data;
    const int64_t *fl = bundle_get(&pop, "flags", BUNDLE_I64)->data;
    const double *fit = bundle_get(&pop, "fitness", BUNDLE_F64)->data;
    const double *d2 = bundle_get(&pop, "d2", BUNDLE_F64)->data;
    double best = 0, sum = 0;
    int n_bad = 0;
    for (int i = 0; i < 24; i++) {
        assert_true(isfinite(fit[i]) && fit[i] >= 0 && isfinite(d2[i]));
        int bad = id[i] % 3 != 0 && (id[i] % 5 == 0 || id[i] % 7 == 0 || id[i] % 11 == 0);
        bad = bad || (id[i] % 3 == 0 && id[i] % 5 == 0); /* NaN fitness even with no body */
        if (bad) {
            n_bad++;
            assert_true(fl[i] & EVAL_FLAG_NONFINITE);
            assert_true(fit[i] == 0); /* exact: set to 0 */
        }
        best = fmax(best, fit[i]);
        sum += fit[i];
    }
    assert_true(n_bad > 0); /* otherwise this test shows nothing */
    const double *hb = bundle_get(&hist, "best_fitness", BUNDLE_F64)->data;
    const double *hm = bundle_get(&hist, "mean_fitness", BUNDLE_F64)->data;
    assert_true(hb[2] == best);
    /* the mean is the same sum in the same order: bit-equal */
    assert_true(hm[2] == sum / 24);
    ckpt_close(f);
    ckpt_meta_free(&m);
    bundle_free(&pop);
    bundle_free(&hist);
}

static void test_master_stop_and_resume_equals_straight_run(void **state)
{
    (void)state;
    char a[512], b[512];
    subdir(a, sizeof a, "straight");
    subdir(b, sizeof b, "stopped");
    int calls = 0;
    MasterOutcome oc;
    Status st;
    st_clear(&st);
    MasterRun r = make_run(a, 5, 0, &calls);
    assert_int_equal(master_run(&r, &oc, &st), 0);
    r = make_run(b, 2, 0, &calls); /* as if stopped after generation 2 */
    assert_int_equal(master_run(&r, &oc, &st), 0);
    r = make_run(b, 5, 1, &calls);
    assert_int_equal(master_run(&r, &oc, &st), 0);
    assert_int_equal(oc, MASTER_FINISHED);
    char p[600], q[600];
    snprintf(p, sizeof p, "%s/%s", a, CKPT_FILE);
    snprintf(q, sizeof q, "%s/%s", b, CKPT_FILE);
    assert_true(files_equal(p, q));
    /* A stop request in the middle of generation 1 (0-based): that
     * generation is finished and checkpointed (2 done), then STOPPED. */
    char c[512];
    subdir(c, sizeof c, "signal");
    calls = 0;
    g_stop_at_call = 24 + 5;
    r = make_run(c, 5, 0, &calls);
    assert_int_equal(master_run(&r, &oc, &st), 0);
    g_stop_at_call = 0;
    assert_int_equal(oc, MASTER_STOPPED);
    assert_int_equal(calls, 2 * 24);
    snprintf(q, sizeof q, "%s/%s", c, CKPT_FILE);
    CkptMeta m;
    CkptFile *f = ckpt_open(q, &m, &st);
    assert_non_null(f);
    assert_int_equal(m.generation, 2);
    ckpt_close(f);
    ckpt_meta_free(&m);
    snprintf(q, sizeof q, "%s/%s", b, CKPT_FILE);
    /* Another config hash is refused and changes nothing. */
    r = make_run(b, 6, 1, &calls);
    r.config_hash = "00000000000000bb";
    int before = calls;
    assert_int_equal(master_run(&r, &oc, &st), ST_REFUSED);
    assert_non_null(strstr(st.msg, "config hash 00000000000000aa"));
    assert_int_equal(calls, before);
    assert_true(files_equal(p, q));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_master_untrusted_numbers_become_zero),
        cmocka_unit_test(test_master_stop_and_resume_equals_straight_run),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
