/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_config.c - the table-driven config: types, bounds, the one-line
 * errors, --set overrides, dumps, the identity hash, the shipped configs
 * and the generated parameter reference of docs/config.md. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "common/config.h"
#include "app/app.h"

typedef struct TParams {
    int n;
    uint64_t seed;
    double k;
    int flag;
    int mode;
    char name[CFG_STRING_MAX];
    int stop;
    int sel;
} TParams;

#define F(x) offsetof(TParams, x)
static const CfgKey t_keys[] = {
    {"n", CFG_INT, "cells", "4", 1, 256, NULL, F(n), 0, "count"},
    {"seed", CFG_U64, "", "7", 0, 1.8446744073709552e19, NULL, F(seed), 0, "seed"},
    {"k_spring", CFG_DOUBLE, "N/m", "1000", 0, 1e6, NULL, F(k), 0, "stiffness"},
    {"flag", CFG_BOOL, "", "false", 0, 1, NULL, F(flag), 0, "a flag"},
    {"mode", CFG_ENUM, "", "rk4", 0, 0, "euler|rk4|xpbd", F(mode), 0, "integrator"},
    {"name", CFG_STRING, "", "abc", 0, 0, NULL, F(name), 0, "a name"},
    {"stop", CFG_INT, "", "10", 1, 1000, NULL, F(stop), CFG_NOT_IDENTITY, "stop generation"},
    /* last: the table without it is the table before it was added */
    {"sel", CFG_ENUM, "", "fitness", 0, 0, "fitness|pareto", F(sel), CFG_IDENTITY_UNLESS_DEFAULT,
     "a key added later"},
};
#undef F

typedef struct Fixture {
    TParams p;
    CfgSection sec[1];
    CfgSet set;
} Fixture;

static int setup(void **state)
{
    Fixture *fx = calloc(1, sizeof *fx);
    fx->sec[0] = (CfgSection){"sim", t_keys, (int)(sizeof t_keys / sizeof t_keys[0]), &fx->p};
    fx->set.sections = fx->sec;
    fx->set.n_sections = 1;
    Status st;
    if (cfg_set_defaults(&fx->set, &st) != 0)
        return -1;
    *state = fx;
    return 0;
}

static int teardown(void **state)
{
    Fixture *fx = *state;
    cfg_set_release(&fx->set);
    free(fx);
    return 0;
}

/* Loads text and returns the status code; the message is in st. */
static int load(Fixture *fx, const char *text, Status *st)
{
    st_clear(st);
    return cfg_load_text(&fx->set, text, "x.ini", st);
}

static void test_config_defaults_applied(void **state)
{
    Fixture *fx = *state;
    assert_int_equal(fx->p.n, 4);
    assert_int_equal(fx->p.seed, 7);
    assert_true(fx->p.k == 1000.0);
    assert_int_equal(fx->p.flag, 0);
    assert_int_equal(fx->p.mode, 1);
    assert_string_equal(fx->p.name, "abc");
}

static void test_config_parses_every_type(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx,
                          "; comment\n[sim]\nn = 12\nseed = 18446744073709551615\n"
                          "k_spring = 2.5e3 ; inline comment\nflag = yes\nmode = xpbd\nname = hello\n",
                          &st),
                     0);
    assert_int_equal(fx->p.n, 12);
    assert_true(fx->p.seed == UINT64_MAX);
    assert_true(fx->p.k == 2500.0);
    assert_int_equal(fx->p.flag, 1);
    assert_int_equal(fx->p.mode, 2);
    assert_string_equal(fx->p.name, "hello");
}

static void test_config_unknown_key_names_file_line_and_suggestion(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx, "[sim]\nn = 3\n\nk_sprng = 5\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:4: [sim] k_sprng: unknown key (did you mean k_spring?)");
}

static void test_config_unknown_key_without_close_match(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx, "[sim]\nzzzzzzzzzz = 5\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:2: [sim] zzzzzzzzzz: unknown key");
}

static void test_config_unknown_section(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx, "[simm]\nn = 3\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:2: [simm]: unknown section (did you mean sim?)");
}

static void test_config_wrong_type(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx, "[sim]\nn = 3.5\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:2: [sim] n: expected an integer, found '3.5'");
    assert_int_equal(load(fx, "[sim]\nk_spring = stiff\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:2: [sim] k_spring: expected a number, found 'stiff'");
    assert_int_equal(load(fx, "[sim]\nflag = maybe\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:2: [sim] flag: expected true or false, found 'maybe'");
    assert_int_equal(load(fx, "[sim]\nmode = leapfrog\n", &st), ST_CONFIG);
    assert_string_equal(st.msg,
                        "x.ini:2: [sim] mode: expected one of euler|rk4|xpbd, found 'leapfrog'");
    assert_int_equal(load(fx, "[sim]\nseed = -3\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:2: [sim] seed: expected a non-negative integer, found '-3'");
}

static void test_config_out_of_range(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx, "[sim]\nn = 257\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:2: [sim] n: value 257 out of range [1, 256]");
    assert_int_equal(load(fx, "[sim]\nk_spring = -1\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:2: [sim] k_spring: value -1 out of range [0, 1e+06]");
    assert_int_equal(load(fx, "[sim]\nk_spring = nan\n", &st), ST_CONFIG);
    assert_int_equal(load(fx, "[sim]\nk_spring = inf\n", &st), ST_CONFIG);
    assert_int_equal(load(fx, "[sim]\nn = 99999999999999999999\n", &st), ST_CONFIG);
}

static void test_config_duplicate_key(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx, "[sim]\nn = 3\n[sim]\nn = 4\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:4: [sim] n: duplicate key");
}

static void test_config_syntax_error_names_line(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx, "[sim]\nn = 3\nthis line has no equals sign\n", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini:3: expected '[section]' or 'key = value'");
}

static void test_config_first_error_only(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx, "[sim]\nn = x\nk_spring = y\n", &st), ST_CONFIG);
    assert_null(strchr(st.msg, '\n'));
    assert_non_null(strstr(st.msg, "x.ini:2:"));
}

static void test_config_override_applies(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(cfg_apply_override(&fx->set, "sim.n= 99 ", &st), 0);
    assert_int_equal(fx->p.n, 99);
    assert_int_equal(cfg_apply_override(&fx->set, "sim.mode=euler", &st), 0);
    assert_int_equal(fx->p.mode, 0);
}

static void test_config_override_errors(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(cfg_apply_override(&fx->set, "sim.k_sprng=3", &st), ST_CONFIG);
    assert_string_equal(st.msg, "--set sim.k_sprng=3: [sim] k_sprng: unknown key (did you mean k_spring?)");
    assert_int_equal(cfg_apply_override(&fx->set, "n=3", &st), ST_CONFIG);
    assert_string_equal(st.msg, "--set n=3: expected section.key=value");
    assert_int_equal(cfg_apply_override(&fx->set, "sim.n", &st), ST_CONFIG);
    assert_int_equal(cfg_apply_override(&fx->set, "sim.n=0", &st), ST_CONFIG);
    assert_string_equal(st.msg, "--set sim.n=0: [sim] n: value 0 out of range [1, 256]");
    assert_int_equal(fx->p.n, 4); /* a refused override changes nothing */
}

static void test_config_missing_file(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(cfg_load_file(&fx->set, "/nonexistent/x.ini", NULL, &st), ST_IO);
    assert_non_null(strstr(st.msg, "/nonexistent/x.ini: cannot open config"));
}

static void test_config_dump_lists_every_key_and_round_trips(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx, "[sim]\nk_spring = 0.1\nname = x y\n", &st), 0);
    char *dump = cfg_dump_string(&fx->set, 0);
    assert_non_null(dump);
    for (size_t i = 0; i < sizeof t_keys / sizeof t_keys[0]; i++) {
        char needle[64];
        snprintf(needle, sizeof needle, "\n%s = ", t_keys[i].key);
        assert_non_null(strstr(dump, needle));
    }
    uint64_t h1 = cfg_identity_hash(&fx->set);
    TParams before = fx->p;
    /* reset to defaults, parse the dump back: same values, same hash */
    assert_int_equal(cfg_set_defaults(&fx->set, &st), 0);
    assert_int_equal(load(fx, dump, &st), 0);
    assert_true(fx->p.k == before.k); /* 0.1 printed with enough digits to round-trip */
    assert_string_equal(fx->p.name, before.name);
    assert_true(cfg_identity_hash(&fx->set) == h1);
    free(dump);
}

static void test_config_identity_hash_ignores_non_identity_and_comments(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(load(fx, "[sim]\nn = 5\nstop = 10\n", &st), 0);
    uint64_t h1 = cfg_identity_hash(&fx->set);
    assert_int_equal(cfg_set_defaults(&fx->set, &st), 0);
    assert_int_equal(load(fx, "; other comment\n[sim]\nstop = 900\n\nn = 5 ; five\n", &st), 0);
    assert_true(cfg_identity_hash(&fx->set) == h1);
    assert_int_equal(cfg_apply_override(&fx->set, "sim.n=6", &st), 0);
    assert_true(cfg_identity_hash(&fx->set) != h1);
}

/* A key flagged CFG_IDENTITY_UNLESS_DEFAULT leaves the hash (and the
 * canonical dump) of every config that keeps its default as it was
 * before the key existed; once set to another value it is part of both. */
static void test_config_identity_unless_default_keeps_old_hashes(void **state)
{
    Fixture *fx = *state;
    Status st;
    TParams q;
    memset(&q, 0, sizeof q);
    CfgSection old_sec = {"sim", t_keys, (int)(sizeof t_keys / sizeof t_keys[0]) - 1, &q};
    CfgSet old = {&old_sec, 1, NULL};
    assert_int_equal(cfg_set_defaults(&old, &st), 0);
    assert_int_equal(cfg_load_text(&old, "[sim]\nn = 5\n", "x.ini", &st), 0);
    assert_int_equal(load(fx, "[sim]\nn = 5\n", &st), 0);
    uint64_t h_old = cfg_identity_hash(&old);
    assert_true(cfg_identity_hash(&fx->set) == h_old);
    char *dump = cfg_dump_string(&fx->set, 1);
    assert_non_null(dump);
    assert_null(strstr(dump, "sel"));
    free(dump);
    /* its default spelled out is still the old identity */
    assert_int_equal(cfg_apply_override(&fx->set, "sim.sel=fitness", &st), 0);
    assert_true(cfg_identity_hash(&fx->set) == h_old);
    /* another value is a new identity, and the canonical dump says it */
    assert_int_equal(cfg_apply_override(&fx->set, "sim.sel=pareto", &st), 0);
    assert_true(cfg_identity_hash(&fx->set) != h_old);
    dump = cfg_dump_string(&fx->set, 1);
    assert_non_null(dump);
    assert_non_null(strstr(dump, "\nsel = pareto\n"));
    /* the full dump always lists it */
    free(dump);
    assert_int_equal(cfg_apply_override(&fx->set, "sim.sel=fitness", &st), 0);
    dump = cfg_dump_string(&fx->set, 0);
    assert_non_null(strstr(dump, "\nsel = fitness"));
    free(dump);
    cfg_set_release(&old);
}

/* A key flagged CFG_IDENTITY_UNLESS_ZERO leaves the identity when it holds
 * its type's zero (0, an enum's first choice), whatever its default: runs
 * made before the key (which did what its zero does) keep their hash with
 * the zero spelled out, and a config at a later, other default gets a new
 * identity, which the canonical dump says; a canonical dump read back over
 * cfg_set_identity_zeros is the run it describes. */
static void test_config_identity_unless_zero_moves_with_the_default(void **state)
{
    (void)state;
    typedef struct ZParams {
        int n;
        double spread;
        int stat;
    } ZParams;
    static const CfgKey z_keys[] = {
        {"n", CFG_INT, "", "4", 1, 256, NULL, offsetof(ZParams, n), 0, "count"},
        {"spread", CFG_DOUBLE, "", "0.1", 0, 0.9, NULL, offsetof(ZParams, spread),
         CFG_IDENTITY_UNLESS_ZERO, "added later, default since moved from 0"},
        {"stat", CFG_ENUM, "", "min", 0, 0, "median|min", offsetof(ZParams, stat),
         CFG_IDENTITY_UNLESS_ZERO, "added later, default since moved from median"},
    };
    Status st;
    ZParams a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    CfgSection old_sec = {"sim", z_keys, 1, &a}, new_sec = {"sim", z_keys, 3, &b};
    CfgSet old = {&old_sec, 1, NULL}, now = {&new_sec, 1, NULL};
    assert_int_equal(cfg_set_defaults(&old, &st), 0);
    assert_int_equal(cfg_set_defaults(&now, &st), 0);
    uint64_t h_old = cfg_identity_hash(&old);
    /* at the new defaults: a new identity, and the dump names both keys */
    assert_true(cfg_identity_hash(&now) != h_old);
    char *dump = cfg_dump_string(&now, 1);
    assert_non_null(dump);
    assert_non_null(strstr(dump, "\nspread = 0.1\n"));
    assert_non_null(strstr(dump, "\nstat = min\n"));
    free(dump);
    /* one of them back at its zero: still new */
    assert_int_equal(cfg_apply_override(&now, "sim.spread=0", &st), 0);
    assert_true(cfg_identity_hash(&now) != h_old);
    /* both at their zeros, as the old runs were: the old identity */
    assert_int_equal(cfg_apply_override(&now, "sim.stat=median", &st), 0);
    assert_true(cfg_identity_hash(&now) == h_old);
    dump = cfg_dump_string(&now, 1);
    assert_non_null(dump);
    assert_null(strstr(dump, "spread"));
    assert_null(strstr(dump, "stat"));
    free(dump);
    /* the full dump always lists them */
    dump = cfg_dump_string(&now, 0);
    assert_non_null(strstr(dump, "\nspread = 0 "));
    free(dump);
    /* a canonical dump read back: the keys it leaves out are at their zeros
       (cfg_set_identity_zeros), which is the run it describes; read over
       the defaults alone it would be another run */
    dump = cfg_dump_string(&now, 1);
    ZParams c;
    memset(&c, 0, sizeof c);
    CfgSection back_sec = {"sim", z_keys, 3, &c};
    CfgSet back = {&back_sec, 1, NULL};
    assert_int_equal(cfg_set_defaults(&back, &st), 0);
    assert_int_equal(cfg_load_text(&back, dump, "resolved", &st), 0);
    assert_true(c.spread == 0.1 && c.stat == 1);
    assert_true(cfg_identity_hash(&back) != h_old);
    cfg_set_release(&back);
    assert_int_equal(cfg_set_defaults(&back, &st), 0);
    cfg_set_identity_zeros(&back);
    assert_int_equal(cfg_load_text(&back, dump, "resolved", &st), 0);
    assert_true(c.spread == 0.0 && c.stat == 0);
    assert_true(cfg_identity_hash(&back) == h_old);
    free(dump);
    /* and a key the dump names keeps its value */
    assert_int_equal(cfg_apply_override(&now, "sim.spread=0.2", &st), 0);
    dump = cfg_dump_string(&now, 1);
    cfg_set_release(&back);
    assert_int_equal(cfg_set_defaults(&back, &st), 0);
    cfg_set_identity_zeros(&back);
    assert_int_equal(cfg_load_text(&back, dump, "resolved", &st), 0);
    assert_true(c.spread == 0.2 && c.stat == 0);
    assert_true(cfg_identity_hash(&back) == cfg_identity_hash(&now));
    free(dump);
    cfg_set_release(&back);
    cfg_set_release(&old);
    cfg_set_release(&now);
}

/* Each key says where its value came from: the table, the text, --set. */
static void test_config_key_origin_default_text_set(void **state)
{
    Fixture *fx = *state;
    Status st;
    assert_int_equal(cfg_key_origin(&fx->set, "sim", "n"), CFG_FROM_DEFAULT);
    assert_int_equal(load(fx, "[sim]\nn = 5\n", &st), 0);
    assert_int_equal(cfg_key_origin(&fx->set, "sim", "n"), CFG_FROM_TEXT);
    assert_int_equal(cfg_key_origin(&fx->set, "sim", "k_spring"), CFG_FROM_DEFAULT);
    assert_int_equal(cfg_apply_override(&fx->set, "sim.k_spring=3", &st), 0);
    assert_int_equal(cfg_key_origin(&fx->set, "sim", "k_spring"), CFG_FROM_SET);
    assert_int_equal(cfg_apply_override(&fx->set, "sim.n=6", &st), 0);
    assert_int_equal(cfg_key_origin(&fx->set, "sim", "n"), CFG_FROM_SET);
    assert_int_equal(cfg_key_origin(&fx->set, "sim", "nope"), -1);
    assert_int_equal(cfg_key_origin(&fx->set, "none", "n"), -1);
}

/* A config file of text in a temporary file; its path in path. */
static void write_config(char *path, size_t n, const char *text)
{
    snprintf(path, n, "/tmp/test_config_%d.ini", (int)getpid());
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* The land scheme's keys as a checkpoint's config is read back
 * (app_config_load_text): its config_resolved leaves a key out when it held
 * the value the runs before the key had, so the default now (min, spread
 * 0.5, dt_safety_land 0.35) is written and read back as itself, a run of
 * the scheme before it (spread 0.1 at dt_safety_land 0.25, 83c0513-dc1c434)
 * as itself with its own hash, an old median run's text as median at one
 * step with that run's hash, and a config file that leaves them out gets
 * the defaults. */
static void test_config_checkpoint_text_reads_old_land_scheme(void **state)
{
    (void)state;
    Status st;
    st_clear(&st);
    AppConfig now, back, old;
    assert_int_equal(app_config_load(&now, NULL, &st), 0);
    assert_int_equal(now.eval.land_statistic, EVAL_LAND_MIN);
    assert_true(now.eval.land_step_spread == 0.5);
    assert_true(now.sim.dt_safety_land == 0.35);
    char *resolved = cfg_dump_string(&now.set, 1);
    assert_non_null(strstr(resolved, "\nland_statistic = min\n"));
    assert_int_equal(app_config_load_text(&back, resolved, "resolved", &st), 0);
    assert_int_equal(back.eval.land_statistic, EVAL_LAND_MIN);
    assert_true(back.eval.land_step_spread == 0.5);
    assert_true(back.sim.dt_safety_land == 0.35);
    assert_true(cfg_identity_hash(&back.set) == cfg_identity_hash(&now.set));
    free(resolved);
    app_config_release(&back);
    /* a run of the previous default: both keys written, read back as they ran */
    const char *prev[2] = {"eval.land_step_spread=0.1", "sim.dt_safety_land=0.25"};
    AppConfig was;
    memcpy(app_sets, prev, sizeof prev);
    app_n_sets = 2;
    assert_int_equal(app_config_load(&was, NULL, &st), 0);
    app_n_sets = 0;
    resolved = cfg_dump_string(&was.set, 1);
    assert_int_equal(app_config_load_text(&back, resolved, "resolved", &st), 0);
    assert_true(back.eval.land_step_spread == 0.1);
    assert_true(back.sim.dt_safety_land == 0.25);
    assert_true(cfg_identity_hash(&back.set) == cfg_identity_hash(&was.set));
    assert_true(cfg_identity_hash(&back.set) != cfg_identity_hash(&now.set));
    free(resolved);
    app_config_release(&back);
    app_config_release(&was);
    /* a run at median and one step: its dump has neither key */
    const char *sets[2] = {"eval.land_statistic=median", "eval.land_step_spread=0"};
    memcpy(app_sets, sets, sizeof sets);
    app_n_sets = 2;
    assert_int_equal(app_config_load(&old, NULL, &st), 0);
    app_n_sets = 0;
    resolved = cfg_dump_string(&old.set, 1);
    assert_null(strstr(resolved, "land_statistic"));
    assert_null(strstr(resolved, "land_step_spread"));
    assert_int_equal(app_config_load_text(&back, resolved, "resolved", &st), 0);
    assert_int_equal(back.eval.land_statistic, EVAL_LAND_MEDIAN);
    assert_true(back.eval.land_step_spread == 0.0);
    assert_true(cfg_identity_hash(&back.set) == cfg_identity_hash(&old.set));
    assert_true(cfg_identity_hash(&back.set) != cfg_identity_hash(&now.set));
    app_config_release(&back);
    /* the same text as a config file: the defaults */
    char path[64];
    write_config(path, sizeof path, resolved);
    assert_int_equal(app_config_load(&back, path, &st), 0);
    assert_int_equal(back.eval.land_statistic, EVAL_LAND_MIN);
    assert_true(back.eval.land_step_spread == 0.5);
    unlink(path);
    free(resolved);
    app_config_release(&back);
    app_config_release(&old);
    app_config_release(&now);
}

/* [eval] scenario is the shorthand of [eval] stages: a list given on its
 * own (file or --set) replaces the default scenario; one that is a
 * scenario's plan resolves to that scenario (one run identity); both set
 * is one line naming where each came from. */
static void test_config_stages_and_scenario(void **state)
{
    (void)state;
    char path[256];
    AppConfig app, base;
    Status st;
    st_clear(&st);
    assert_int_equal(app_config_load(&base, NULL, &st), 0);
    uint64_t h_default = cfg_identity_hash(&base.set);
    app_config_release(&base);

    write_config(path, sizeof path, "[eval]\nstages = water:600,land:600\n");
    assert_int_equal(app_config_load(&app, path, &st), 0);
    assert_int_equal(app.eval.scenario, EVAL_WATER2LAND);
    assert_string_equal(app.eval.stages, "");
    assert_true(cfg_identity_hash(&app.set) == h_default);
    app_config_release(&app);

    write_config(path, sizeof path, "[eval]\nstages = water:600,  land:600 , water:300\n");
    assert_int_equal(app_config_load(&app, path, &st), 0);
    assert_int_equal(app.eval.scenario, EVAL_STAGES);
    assert_string_equal(app.eval.stages, "water:600, land:600, water:300");
    /* the resolved config loads back to the same run */
    uint64_t h3 = cfg_identity_hash(&app.set);
    char *resolved = cfg_dump_string(&app.set, 1);
    app_config_release(&app);
    assert_int_equal(app_config_load_text(&app, resolved, "resolved", &st), 0);
    assert_true(cfg_identity_hash(&app.set) == h3);
    free(resolved);
    app_config_release(&app);

    write_config(path, sizeof path, "[eval]\nscenario = land2water\nstages = water:10\n");
    assert_int_equal(app_config_load(&app, path, &st), ST_CONFIG);
    assert_non_null(strstr(st.msg, path));
    assert_non_null(strstr(st.msg, "[eval] scenario = land2water and [eval] stages = 'water:10' are "
                                   "both set"));
    assert_null(strchr(st.msg, '\n'));
    app_config_release(&app);

    /* --set eval.stages over a file that names its scenario: both set */
    write_config(path, sizeof path, "[eval]\nscenario = water2land\n");
    const char *sets[1] = {"eval.stages=land:1200"};
    memcpy(app_sets, sets, sizeof sets);
    app_n_sets = 1;
    assert_int_equal(app_config_load(&app, path, &st), ST_CONFIG);
    assert_non_null(strstr(st.msg, "(--set) are both set"));
    app_config_release(&app);
    /* ... and over a file that does not: the list replaces the default */
    write_config(path, sizeof path, "[run]\nseed = 3\n");
    assert_int_equal(app_config_load(&app, path, &st), 0);
    assert_int_equal(app.eval.scenario, EVAL_STAGES);
    assert_string_equal(app.eval.stages, "land:1200");
    app_config_release(&app);
    /* a bad list: the key, the value, what was expected */
    sets[0] = "eval.stages=water:600, sea:600";
    memcpy(app_sets, sets, sizeof sets);
    assert_int_equal(app_config_load(&app, path, &st), ST_CONFIG);
    assert_string_equal(st.msg, "--set: [eval] stages = 'water:600, sea:600': stage 2 'sea:600': "
                                "unknown environment 'sea' (expected water, land, uphill, shore or grow)");
    app_config_release(&app);
    app_n_sets = 0;

    write_config(path, sizeof path, "[eval]\nscenario = stages\n");
    assert_int_equal(app_config_load(&app, path, &st), ST_CONFIG);
    assert_non_null(strstr(st.msg, "scenario = stages: expected [eval] stages too"));
    app_config_release(&app);
    unlink(path);
}

/* Loads a shipped config through the whole application table. */
static void load_app(const char *path)
{
    AppConfig app;
    Status st;
    st_clear(&st);
    int rc = app_config_load(&app, path, &st);
    if (rc)
        fail_msg("%s", st.msg);
    char *dump = cfg_dump_string(&app.set, 0);
    assert_non_null(dump);
    assert_non_null(strstr(dump, "[run]"));
    free(dump);
    app_config_release(&app);
}

static void test_config_shipped_configs_load(void **state)
{
    (void)state;
    load_app("configs/tiny.ini");
    load_app("configs/demo.ini");
    load_app("configs/paper-water2land.ini");
    load_app("configs/paper-land2water.ini");
    load_app("configs/cycle-water-land-water.ini");
    load_app("configs/flat-uphill.ini");
}

/* The shipped life cycles: the paper's two written as stages lists resolve
 * to their scenarios (the run identity of `scenario = ...`), the new ones
 * keep their lists; all four are paper-sized. */
static void test_config_shipped_life_cycles(void **state)
{
    (void)state;
    struct { const char *path; int scenario; const char *stages; } c[] = {
        {"configs/paper-water2land.ini", EVAL_WATER2LAND, ""},
        {"configs/paper-land2water.ini", EVAL_LAND2WATER, ""},
        {"configs/cycle-water-land-water.ini", EVAL_STAGES, "water:600, land:600, water:600"},
        {"configs/flat-uphill.ini", EVAL_STAGES, "land:600, uphill:600"},
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        AppConfig app;
        Status st;
        st_clear(&st);
        if (app_config_load(&app, c[i].path, &st))
            fail_msg("%s", st.msg);
        assert_int_equal(app.eval.scenario, c[i].scenario);
        assert_string_equal(app.eval.stages, c[i].stages);
        assert_int_equal(app.neat.population, 300);
        assert_int_equal(app.run.generations, 2000);
        if (strstr(c[i].path, "uphill"))
            assert_true(app.sim.slope > 0.0);
        app_config_release(&app);
    }
}

static void test_config_paper_configs_are_population_300_and_2000_generations(void **state)
{
    (void)state;
    const char *paths[] = {"configs/paper-water2land.ini", "configs/paper-land2water.ini"};
    for (int i = 0; i < 2; i++) {
        AppConfig app;
        Status st;
        assert_int_equal(app_config_load(&app, paths[i], &st), 0);
        assert_int_equal(app.run.generations, 2000);
        char *dump = cfg_dump_string(&app.set, 1);
        assert_non_null(dump);
        /* the NEAT section, once present, must carry the paper's population */
        if (strstr(dump, "[neat]"))
            assert_non_null(strstr(dump, "\npopulation = 300\n"));
        free(dump);
        app_config_release(&app);
    }
}

static void test_config_every_key_has_doc_unit_and_valid_default(void **state)
{
    (void)state;
    AppConfig app;
    Status st;
    assert_int_equal(app_config_defaults(&app, &st), 0);
    for (int s = 0; s < app.set.n_sections; s++)
        for (int k = 0; k < app.set.sections[s].n_keys; k++) {
            const CfgKey *key = &app.set.sections[s].keys[k];
            assert_non_null(key->unit);
            assert_non_null(key->doc);
            if (strlen(key->doc) < 8)
                fail_msg("[%s] %s: doc too short", app.set.sections[s].name, key->key);
            if ((key->type == CFG_INT || key->type == CFG_DOUBLE) && !(key->min <= key->max))
                fail_msg("[%s] %s: min > max", app.set.sections[s].name, key->key);
        }
    app_config_release(&app);
}

/* docs/config.md's reference is `metamorph config --markdown`, verbatim. */
static void test_config_docs_reference_is_current(void **state)
{
    (void)state;
    AppConfig app;
    Status st;
    assert_int_equal(app_config_defaults(&app, &st), 0);
    char *md = NULL;
    size_t mdlen = 0;
    FILE *f = open_memstream(&md, &mdlen);
    assert_non_null(f);
    cfg_markdown(&app.set, f);
    fclose(f);
    app_config_release(&app);

    FILE *r = fopen("docs/config.md", "rb");
    assert_non_null(r);
    static char doc[1 << 20];
    size_t n = fread(doc, 1, sizeof doc - 1, r);
    fclose(r);
    doc[n] = '\0';
    const char *begin = strstr(doc, "<!-- BEGIN params -->\n");
    const char *end = strstr(doc, "<!-- END params -->");
    assert_non_null(begin);
    assert_non_null(end);
    begin += strlen("<!-- BEGIN params -->\n");
    size_t have = (size_t)(end - begin);
    if (have != mdlen || memcmp(begin, md, mdlen) != 0)
        fail_msg("docs/config.md parameter reference is stale: run `make config-reference`");
    free(md);
}

int main(void)
{
    /* Tests read configs/ and docs/config.md relative to the project root. */
    if (access("configs", F_OK) != 0 && access("../configs", F_OK) == 0)
        (void)!chdir("..");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_config_defaults_applied, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_parses_every_type, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_unknown_key_names_file_line_and_suggestion, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(test_config_unknown_key_without_close_match, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_unknown_section, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_wrong_type, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_out_of_range, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_duplicate_key, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_syntax_error_names_line, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_first_error_only, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_override_applies, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_override_errors, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_missing_file, setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_dump_lists_every_key_and_round_trips, setup,
                                        teardown),
        cmocka_unit_test(test_config_identity_unless_zero_moves_with_the_default),
        cmocka_unit_test(test_config_checkpoint_text_reads_old_land_scheme),
        cmocka_unit_test_setup_teardown(test_config_identity_unless_default_keeps_old_hashes, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(test_config_identity_hash_ignores_non_identity_and_comments,
                                        setup, teardown),
        cmocka_unit_test_setup_teardown(test_config_key_origin_default_text_set, setup, teardown),
        cmocka_unit_test(test_config_stages_and_scenario),
        cmocka_unit_test(test_config_shipped_configs_load),
        cmocka_unit_test(test_config_shipped_life_cycles),
        cmocka_unit_test(test_config_paper_configs_are_population_300_and_2000_generations),
        cmocka_unit_test(test_config_every_key_has_doc_unit_and_valid_default),
        cmocka_unit_test(test_config_docs_reference_is_current),
    };
    return cmocka_run_group_tests_name("config", tests, NULL, NULL);
}
