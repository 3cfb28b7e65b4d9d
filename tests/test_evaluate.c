/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_evaluate.c - the whole life of a genome: determinism, the cell-cap
 * penalty, both scenario orders against the specialists (which also shows
 * that resuming development at step 600 gives the adult of an
 * uninterrupted run), invalid bodies, hostile genomes, random genomes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/rng.h"
#include "common/stats.h"
#include "master/neat/neat.h"
#include "worker/evaluate/eval.h"

typedef struct Fix {
    DevParams dev;
    SimParams sim;
    BodyParams body;
    EvalParams eval;
} Fix;

static int sanitized(void)
{
    const char *s = getenv("MM_SANITIZED");
    return s && *s && strcmp(s, "0");
}

static void fix_default(Fix *f)
{
    dev_params_default(&f->dev);
    sim_params_default(&f->sim);
    body_params_default(&f->body);
    eval_params_default(&f->eval);
}

static EvalSetup *setup_of(Fix *f)
{
    Status st;
    st_clear(&st);
    EvalSetup *s = eval_setup_create(&f->dev, &f->sim, &f->body, &f->eval, 1, &st);
    if (!s)
        fail_msg("eval_setup_create: %s", st.msg);
    return s;
}

static void evaluate(EvalSetup *s, const Genome *g, EvalResult *r)
{
    Status st;
    st_clear(&st);
    int rc = eval_genome(s, g, 0, r, &st);
    if (rc)
        fail_msg("eval_genome: %s", st.msg);
}

/* The GRN with no links: every output is signed_sigmoid(0) = 0, so no cell
 * is inhibited (inhibitor <= 0 divides) and none dies (apoptosis > 0
 * dies): the embryo grows until space or the cap stops it. Extra links
 * from the bias (input 0) to output j with weight w shift output j. */
static void make_genome(Genome *g, int64_t id, int n_links, const int *out_slot, const double *w)
{
    genome_init(g);
    assert_int_equal(genome_make_io(g, DEV_N_INPUTS, DEV_N_OUTPUTS, 1, ACT_SIGNED_SIGMOID), 0);
    g->id = id;
    for (int k = 0; k < n_links; k++)
        assert_true(genome_add_conn(g, k + 1, DEV_IN_BIAS, DEV_N_INPUTS + out_slot[k], w[k], 1) >= 0);
}

/* A genome that grows a two-dimensional body (the division angle turns
 * with y; angle 0 everywhere would grow a straight, collinear chain) whose
 * period and phase vary in space. */
static void make_grower(Genome *g, int64_t id)
{
    const int slot[1] = {DEV_OUT_ANGLE};
    const double w[1] = {0.5};
    make_genome(g, id, 1, slot, w);
    assert_true(genome_add_conn(g, 10, DEV_IN_Y, DEV_N_INPUTS + DEV_OUT_ANGLE, 2.0, 1) >= 0);
}

static void make_patterned(Genome *g, int64_t id)
{
    make_grower(g, id);
    assert_true(genome_add_conn(g, 11, DEV_IN_X, DEV_N_INPUTS + DEV_OUT_PHASE, 2.5, 1) >= 0);
    assert_true(genome_add_conn(g, 12, DEV_IN_Y, DEV_N_INPUTS + DEV_OUT_PERIOD, -1.5, 1) >= 0);
}

/* Equal except for the clock: every field but cpu_seconds, bit for bit. */
static void assert_same_result(const EvalResult *a, const EvalResult *b)
{
    EvalResult x = *a, y = *b;
    x.cpu_seconds = y.cpu_seconds = 0.0;
    assert_memory_equal(&x, &y, sizeof x);
}

static void test_evaluate_same_genome_same_bits(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    EvalSetup *s1 = setup_of(&f), *s2 = setup_of(&f);
    Genome g, h;
    make_patterned(&g, 5);
    make_genome(&h, 6, 0, NULL, NULL);
    EvalResult a, b, c, other;
    evaluate(s1, &g, &a);
    evaluate(s1, &h, &other); /* a different genome in between: no state leaks */
    evaluate(s1, &g, &b);
    evaluate(s2, &g, &c); /* a fresh work space */
    assert_same_result(&a, &b);
    assert_same_result(&a, &c);
    assert_true(a.genome_id == 5);
    assert_true(a.cells_larva > 2 && a.cells_adult > 2);
    assert_true(a.masses_larva > 2 && a.masses_adult > 2);
    assert_true(isfinite(a.d1) && isfinite(a.d2) && isfinite(a.fitness));
    assert_true(a.fitness >= 0.0);
    assert_true(a.cpu_seconds > 0.0);
    /* the statistics agree with each other */
    assert_true(a.cells_created >= a.cells_adult);
    assert_true(a.cells_adult <= a.cells_larva + a.cells_added);
    assert_true(a.masses_larva <= a.cells_larva && a.masses_adult <= a.cells_adult);
    assert_true(a.size_ratio == (double)a.cells_adult / (double)a.cells_larva);
    /* the water scene once and the land scene 2..land_runs times (land_agree
     * stops at 2 when the first two agree, a flagged run makes them all),
     * each of warm-up + evaluation, each phase rounded up to whole steps of
     * at most dt_max: within 2 dt_max per run above the nominal time */
    assert_int_equal(f.eval.scenario, EVAL_WATER2LAND);
    assert_true(f.eval.land_runs == 3 && f.eval.land_agree > 0.0);
    int made = 0;
    for (int land = 2; land <= f.eval.land_runs; land++) {
        int runs = 1 + land;
        double nominal = runs * (f.sim.warmup + f.sim.eval_time);
        if (a.sim_seconds >= nominal - 1e-9 && a.sim_seconds <= nominal + 2.0 * runs * f.sim.dt_max)
            made = land;
    }
    assert_true(made >= 2 && (a.stage_flags[1] == 0 || made == f.eval.land_runs));
    genome_free(&g);
    genome_free(&h);
    eval_setup_destroy(s1);
    eval_setup_destroy(s2);
}

static void test_evaluate_cell_cap_penalty(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    Genome g;
    make_grower(&g, 1);
    EvalSetup *s = setup_of(&f);
    EvalResult free_run, capped;
    evaluate(s, &g, &free_run);
    eval_setup_destroy(s);
    assert_int_equal(free_run.flags, 0);
    assert_true(free_run.cells_created <= f.dev.max_cells_created);
    /* fitness = sqrt(d1 d2) exactly when nothing is flagged */
    assert_true(free_run.fitness > 0.0);
    assert_true(free_run.fitness == sqrt(free_run.d1 * free_run.d2));
    /* the same genome with the threshold one below what it created */
    f.dev.max_cells_created = free_run.cells_created - 1;
    s = setup_of(&f);
    evaluate(s, &g, &capped);
    eval_setup_destroy(s);
    assert_true(capped.flags & EVAL_FLAG_CELL_LIMIT);
    assert_true(capped.d1 == free_run.d1 && capped.d2 == free_run.d2);
    assert_true(capped.fitness == sqrt(capped.d1 * capped.d2) * f.dev.cell_limit_penalty);
    /* at exactly the threshold: no penalty ("more than 1024") */
    f.dev.max_cells_created = free_run.cells_created;
    s = setup_of(&f);
    evaluate(s, &g, &capped);
    eval_setup_destroy(s);
    assert_false(capped.flags & EVAL_FLAG_CELL_LIMIT);
    genome_free(&g);
}

/* water2land = (water specialist at the larva stage, land specialist at
 * the adult stage), bit for bit; land2water the reverse. The adult
 * specialists never stop at step 600, so equal d2 also proves that the
 * metamorph's saved-and-restored development gives the same adult (and
 * the nudged land runs the same nudges: they are streams of the
 * development step the body was taken at). */
static void test_evaluate_both_orders_match_specialists(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    f.eval.land_runs = 3; /* the nudged land runs (the default) */
    f.eval.land_agree = 0.0; /* every one of them */
    Genome g;
    make_patterned(&g, 9);
    EvalResult r[2], spec_larva[2], spec_adult[2];
    const int orders[2] = {EVAL_WATER2LAND, EVAL_LAND2WATER};
    const int first[2] = {EVAL_WATER, EVAL_LAND}, second[2] = {EVAL_LAND, EVAL_WATER};
    for (int k = 0; k < 2; k++) {
        f.eval.scenario = orders[k];
        EvalSetup *s = setup_of(&f);
        evaluate(s, &g, &r[k]);
        eval_setup_destroy(s);
        f.eval.scenario = first[k];
        f.eval.specialist_stage = EVAL_STAGE_LARVA;
        s = setup_of(&f);
        evaluate(s, &g, &spec_larva[k]);
        eval_setup_destroy(s);
        f.eval.scenario = second[k];
        f.eval.specialist_stage = EVAL_STAGE_ADULT;
        s = setup_of(&f);
        evaluate(s, &g, &spec_adult[k]);
        eval_setup_destroy(s);
        assert_true(r[k].d1 == spec_larva[k].d1);
        assert_true(r[k].d2 == spec_adult[k].d1);
        assert_true(spec_adult[k].d1 == spec_adult[k].d2);
        assert_int_equal(r[k].cells_larva, spec_larva[k].cells_larva);
        assert_int_equal(r[k].cells_adult, spec_adult[k].cells_adult);
        assert_int_equal(r[k].cells_created, spec_adult[k].cells_created);
        assert_int_equal(r[k].masses_larva, spec_larva[k].masses_larva);
        assert_int_equal(r[k].masses_adult, spec_adult[k].masses_adult);
        /* a specialist's fitness is its one distance */
        if (!spec_adult[k].flags)
            assert_true(spec_adult[k].fitness == spec_adult[k].d1);
    }
    /* the orders really differ: the larva swims in one and walks in the other */
    assert_true(r[0].d1 != r[1].d1 || r[0].d2 != r[1].d2);
    assert_int_equal(r[0].cells_larva, r[1].cells_larva);
    genome_free(&g);
}

static void test_evaluate_single_cell_is_invalid(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    /* inhibitor = signed_sigmoid(5) > 0 everywhere: nobody divides */
    const int slot[1] = {DEV_OUT_INHIBIT};
    const double w[1] = {5.0};
    Genome g;
    make_genome(&g, 2, 1, slot, w);
    EvalSetup *s = setup_of(&f);
    EvalResult r;
    evaluate(s, &g, &r);
    assert_int_equal(r.cells_larva, 1);
    assert_int_equal(r.cells_adult, 1);
    assert_int_equal(r.cells_created, 1);
    assert_true(r.flags & EVAL_FLAG_INVALID_LARVA);
    assert_true(r.flags & EVAL_FLAG_INVALID_ADULT);
    assert_true(r.d1 == 0.0 && r.d2 == 0.0 && r.fitness == 0.0);
    assert_int_equal(r.masses_larva, 0);
    assert_true(r.sim_seconds == 0.0);
    genome_free(&g);
    eval_setup_destroy(s);
}

static void test_evaluate_hostile_genomes_flagged_or_refused(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    EvalSetup *s = setup_of(&f);
    Status st;
    EvalResult r;
    /* a cycle through a hidden node: a flag, not an error */
    Genome g;
    make_genome(&g, 3, 0, NULL, NULL);
    assert_true(genome_add_node(&g, 20, NODE_HIDDEN, ACT_SIGNED_SIGMOID) >= 0);
    assert_true(genome_add_conn(&g, 1, 20, 20, 1.0, 1) >= 0);
    st_clear(&st);
    assert_int_equal(eval_genome(s, &g, 4, &r, &st), 0);
    assert_true(r.flags & EVAL_FLAG_INVALID_LARVA);
    assert_true(r.flags & EVAL_FLAG_INVALID_ADULT);
    assert_true(r.fitness == 0.0);
    assert_int_equal(r.generation, 4);
    genome_free(&g);
    /* huge weights: outputs saturate, nothing goes non-finite */
    const int slot[4] = {DEV_OUT_PERIOD, DEV_OUT_PHASE, DEV_OUT_ANGLE, DEV_OUT_MORPH1};
    const double w[4] = {1e300, -1e300, 1e300, 1e308};
    make_genome(&g, 4, 4, slot, w);
    evaluate(s, &g, &r);
    assert_true(isfinite(r.fitness) && r.fitness >= 0.0);
    genome_free(&g);
    /* wrong input/output counts: a programming error, refused */
    genome_init(&g);
    assert_int_equal(genome_make_io(&g, 3, 2, 1, ACT_SIGNED_SIGMOID), 0);
    st_clear(&st);
    assert_int_not_equal(eval_genome(s, &g, 0, &r, &st), 0);
    assert_true(strstr(st.msg, "expected 6 and 7") != NULL);
    genome_free(&g);
    eval_setup_destroy(s);
    /* a setup bigger than a soft body can hold is refused */
    f.dev.max_cells = BODY_MAX_NODES + 1;
    st_clear(&st);
    assert_null(eval_setup_create(&f.dev, &f.sim, &f.body, &f.eval, 1, &st));
    assert_true(strstr(st.msg, "max_cells") != NULL);
}

/* The invariants of a valid mesh built from a real embryo: springs within
 * the link length and at their rest length, S0 > 0 and equal to the
 * current area, outline area (shoelace) = sum of S0, and as many outline
 * edges into each node as out of it. Tolerance 1e-9 relative: sums of
 * up to ~500 products of O(10) coordinates. */
static void check_real_mesh(const EvalSetup *s)
{
    const BodyMesh *m = s->mesh;
    if (!m->valid)
        return;
    double area = 0.0, shoelace = 0.0;
    for (int k = 0; k < m->n_springs; k++) {
        double d = hypot(m->px[m->sb[k]] - m->px[m->sa[k]], m->py[m->sb[k]] - m->py[m->sa[k]]);
        assert_true(d == m->rest[k] && d <= s->dev->link_factor);
    }
    for (int t = 0; t < m->n_tris; t++) {
        assert_true(m->s0[t] > 0.0);
        area += m->s0[t];
    }
    static int deg[BODY_MAX_NODES];
    memset(deg, 0, sizeof deg);
    for (int o = 0; o < m->n_outline; o++) {
        shoelace += 0.5 * (m->px[m->oa[o]] * m->py[m->ob[o]] - m->px[m->ob[o]] * m->py[m->oa[o]]);
        deg[m->oa[o]]++;
        deg[m->ob[o]]--;
    }
    assert_true(fabs(shoelace - area) <= 1e-9 * (1.0 + area));
    for (int i = 0; i < m->n_nodes; i++)
        assert_int_equal(deg[i], 0);
    assert_int_equal(s->world->n_nodes, m->n_nodes);
}

/* A subset of the 10,000-genome robustness run (bench eval --robust):
 * random genomes with many mutations, every output finite, every call
 * returning 0. Fewer genomes under the sanitizers (same checks). */
static void test_evaluate_random_genomes_finite(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    NeatParams np;
    Status nst;
    assert_int_equal(neat_params_default(&np, &nst), 0);
    EvalSetup *s = setup_of(&f);
    int n = sanitized() ? 8 : 80;
    Genome g;
    genome_init(&g);
    int valid_bodies = 0;
    for (int i = 0; i < n; i++) {
        Status st;
        st_clear(&st);
        assert_int_equal(neat_genome_random(&np, DEV_N_INPUTS, DEV_N_OUTPUTS, 1000 + (uint64_t)i,
                                            40, &g, &st),
                         0);
        EvalResult r;
        evaluate(s, &g, &r);
        assert_true(isfinite(r.d1) && isfinite(r.d2) && isfinite(r.fitness));
        assert_true(isfinite(r.size_ratio) && isfinite(r.sim_seconds));
        assert_true(r.d1 >= 0.0 && r.d2 >= 0.0 && r.fitness >= 0.0);
        assert_true(r.cells_adult >= 0 && r.cells_adult <= f.dev.max_cells);
        valid_bodies += !(r.flags & (EVAL_FLAG_INVALID_LARVA | EVAL_FLAG_INVALID_ADULT));
        /* the adult's body, rebuilt from the final embryo, as the evaluator built it */
        Net net;
        memset(&net, 0, sizeof net);
        if (net_build(&net, &g, f.dev.sigmoid_slope, f.dev.max_cells, &st) == 0) {
            assert_int_equal(eval_build_body(s, &net, &st), 0);
            if (!(r.flags & EVAL_FLAG_INVALID_ADULT)) {
                assert_true(s->mesh->valid);
                assert_int_equal(s->mesh->n_nodes, r.masses_adult);
            } else if (!(r.flags & EVAL_FLAG_NONFINITE)) {
                assert_false(s->mesh->valid);
            }
            check_real_mesh(s);
        }
        net_free(&net);
    }
    print_message("random genomes: %d of %d with two valid bodies\n", valid_bodies, n);
    genome_free(&g);
    eval_setup_destroy(s);
}

/* ---- the plan of a life and its observer ------------------------------ */

static void test_evaluate_plan_of_each_scenario(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    int L = f.dev.larva_steps, A = f.dev.adult_steps;
    EvalPlan p;
    Status st;
    st_clear(&st);
    f.eval.scenario = EVAL_LAND2WATER;
    assert_int_equal(eval_plan_make(&f.eval, &f.dev, &p, &st), 0);
    assert_int_equal(p.n_stages, 2);
    assert_int_equal(p.specialist, 0);
    assert_int_equal(p.stage[0].dev_steps, L);
    assert_int_equal(p.stage[0].scene, SIM_SCENE_LAND);
    assert_int_equal(p.stage[1].dev_steps, A);
    assert_int_equal(p.stage[1].scene, SIM_SCENE_WATER);
    assert_int_equal(p.stage[1].slot, 1);
    assert_int_equal(p.stage[1].runs, 1);
    f.eval.scenario = EVAL_WATER; /* adult specialist: the larva counted, not scored */
    assert_int_equal(eval_plan_make(&f.eval, &f.dev, &p, &st), 0);
    assert_int_equal(p.n_stages, 2);
    assert_int_equal(p.specialist, 1);
    assert_int_equal(p.stage[0].scene, EVAL_NO_SCENE);
    assert_int_equal(p.stage[1].scene, SIM_SCENE_WATER);
    assert_int_equal(p.stage[1].slot, 0);
    f.eval.specialist_stage = EVAL_STAGE_LARVA;
    assert_int_equal(eval_plan_make(&f.eval, &f.dev, &p, &st), 0);
    assert_int_equal(p.n_stages, 1);
    assert_int_equal(p.stage[0].dev_steps, L);
    f.eval.scenario = 17;
    assert_int_equal(eval_plan_make(&f.eval, &f.dev, &p, &st), ST_INVALID);
}

typedef struct Seen {
    int starts, frames, stages;
    int frame_step[8];
    int stage_slot[4], stage_cells[4], stage_body[4];
    double stage_dist[4];
} Seen;

static int seen_start(void *u, const EvalPlan *plan, int net_rc, const char *msg, Status *st)
{
    (void)plan, (void)msg, (void)st;
    ((Seen *)u)->starts++;
    return net_rc;
}

static int seen_frame(void *u, const DevEmbryo *e, int step, Status *st)
{
    (void)st;
    Seen *s = u;
    assert_int_equal(dev_step(e), step);
    s->frame_step[s->frames++] = step;
    return 0;
}

static int seen_stage(void *u, const EvalSetup *es, Net *net, int k, const EvalStage *g,
                      const EvalStageRecord *r, Status *st)
{
    (void)es, (void)net, (void)k, (void)st;
    Seen *s = u;
    s->stage_slot[s->stages] = g->slot;
    s->stage_cells[s->stages] = r->cells;
    s->stage_body[s->stages] = r->body;
    s->stage_dist[s->stages++] = r->distance;
    return 0;
}

/* Watching a life does not change it: the observer sees development at
 * the steps it asks for (development split there) and each scored stage
 * with the numbers the result is made of. */
static void test_evaluate_observer_sees_the_same_life(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    EvalSetup *s = setup_of(&f);
    Genome g;
    make_patterned(&g, 31);
    EvalResult plain, watched;
    evaluate(s, &g, &plain);
    if (plain.masses_larva < 3 || plain.masses_adult < 3 || !(plain.d1 > 0.0) || !(plain.d2 > 0.0))
        fail_msg("genome 31 no longer makes two moving bodies: the test shows nothing");
    EvalPlan plan;
    Status st;
    st_clear(&st);
    assert_int_equal(eval_plan_make(&f.eval, &f.dev, &plan, &st), 0);
    int L = f.dev.larva_steps, A = f.dev.adult_steps;
    const int steps[5] = {0, 7, L, L + 1, L + A};
    Seen seen;
    memset(&seen, 0, sizeof seen);
    EvalObserver obs = {&seen, seen_start, steps, 5, seen_frame, seen_stage};
    assert_int_equal(eval_genome_plan(s, &plan, &obs, &g, 0, &watched, &st), 0);
    assert_same_result(&plain, &watched);
    assert_int_equal(seen.starts, 1);
    assert_int_equal(seen.frames, 5);
    assert_memory_equal(seen.frame_step, steps, sizeof steps);
    assert_int_equal(seen.stages, 2);
    assert_int_equal(seen.stage_slot[0], 0);
    assert_int_equal(seen.stage_slot[1], 1);
    assert_int_equal(seen.stage_cells[0], plain.cells_larva);
    assert_int_equal(seen.stage_cells[1], plain.cells_adult);
    assert_true(seen.stage_dist[0] == plain.d1 && seen.stage_dist[1] == plain.d2); /* bits */
    assert_int_equal(seen.stage_body[0], EVAL_BODY_RUN);
    assert_int_equal(seen.stage_body[1], EVAL_BODY_RUN);
    genome_free(&g);
    eval_setup_destroy(s);
}

/* ---- stages lists ------------------------------------------------------ */

static void test_evaluate_stages_parse_and_refuse(void **state)
{
    (void)state;
    EvalStageSpec sp[EVAL_MAX_STAGES];
    int n = 0;
    char why[512], buf[256];
    assert_int_equal(eval_stages_parse(" water:600 ,land:0,  grow:5,water:7", sp, &n, why, sizeof why), 0);
    assert_int_equal(n, 4);
    assert_int_equal(sp[0].scene, SIM_SCENE_WATER);
    assert_int_equal(sp[0].dev_steps, 600);
    assert_int_equal(sp[1].scene, SIM_SCENE_LAND);
    assert_int_equal(sp[1].dev_steps, 0);
    assert_int_equal(sp[2].scene, EVAL_NO_SCENE);
    eval_stages_format(sp, n, buf, sizeof buf);
    assert_string_equal(buf, "water:600, land:0, grow:5, water:7");
    assert_int_equal(eval_stages_parse("land:1200", sp, &n, why, sizeof why), 0);
    assert_int_equal(n, 1);
    /* eight is the most */
    assert_int_equal(eval_stages_parse("water:1,land:1,water:1,land:1,water:1,land:1,water:1,land:1", sp,
                                       &n, why, sizeof why), 0);
    assert_int_equal(n, EVAL_MAX_STAGES);
    struct { const char *text, *why; } bad[] = {
        {"", "stage 1 '': expected SCENE:STEPS"},
        {"water", "stage 1 'water': expected SCENE:STEPS"},
        {"water:600,", "stage 2 '': expected SCENE:STEPS"},
        {"water:600, air:600", "stage 2 'air:600': unknown environment 'air' (expected water, land, uphill, shore or grow)"},
        {"land:-1", "stage 1 'land:-1': expected STEPS an integer 0..10000000"},
        {"land:1e3", "stage 1 'land:1e3': expected STEPS an integer"},
        {"land:10000001", "expected STEPS an integer 0..10000000"},
        {"land:", "stage 1 'land:': expected STEPS"},
        {"grow:600", "no stage is scored"},
        {"water:1,land:1,water:1,land:1,water:1,land:1,water:1,land:1,water:1", "9 stages, expected 1 to 8"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        why[0] = '\0';
        if (eval_stages_parse(bad[i].text, sp, &n, why, sizeof why) != -1 || !strstr(why, bad[i].why))
            fail_msg("'%s': got '%s', expected '%s'", bad[i].text, why, bad[i].why);
    }
}

static EvalPlan plan_of(const Fix *f)
{
    EvalPlan p;
    Status st;
    st_clear(&st);
    if (eval_plan_make(&f->eval, &f->dev, &p, &st))
        fail_msg("eval_plan_make: %s", st.msg);
    return p;
}

static void set_stages(Fix *f, const char *text)
{
    f->eval.scenario = EVAL_STAGES;
    snprintf(f->eval.stages, sizeof f->eval.stages, "%s", text);
}

/* The paper's two plans written as stages lists are the same plans and
 * give the same bits; grow:L, land:A is the land specialist. */
static void test_evaluate_stages_equal_their_scenarios(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    Genome g;
    make_patterned(&g, 9);
    char text[64];
    const int scen[3] = {EVAL_WATER2LAND, EVAL_LAND2WATER, EVAL_LAND};
    const char *lists[3] = {"water:%d, land:%d", "land:%d, water:%d", "grow:%d, land:%d"};
    for (int k = 0; k < 3; k++) {
        f.eval.scenario = scen[k];
        f.eval.stages[0] = '\0';
        EvalPlan a = plan_of(&f);
        EvalSetup *s = setup_of(&f);
        EvalResult ra, rb;
        evaluate(s, &g, &ra);
        eval_setup_destroy(s);
        snprintf(text, sizeof text, lists[k], f.dev.larva_steps, f.dev.adult_steps);
        set_stages(&f, text);
        EvalPlan b = plan_of(&f);
        assert_memory_equal(&a, &b, sizeof a);
        s = setup_of(&f);
        evaluate(s, &g, &rb);
        eval_setup_destroy(s);
        assert_same_result(&ra, &rb);
        /* and the resolved config writes the list as the scenario */
        Status st;
        st_clear(&st);
        assert_int_equal(eval_params_resolve(&f.eval, &f.dev, NULL, "x.ini", &st), 0);
        assert_int_equal(f.eval.scenario, scen[k]);
        assert_string_equal(f.eval.stages, "");
    }
    if (!(f.dev.larva_steps > 0))
        fail_msg("no larva stage");
    set_stages(&f, "water:600, land:600, water:600");
    Status st;
    st_clear(&st);
    assert_int_equal(eval_params_resolve(&f.eval, &f.dev, NULL, "x.ini", &st), 0);
    assert_int_equal(f.eval.scenario, EVAL_STAGES);
    /* both set */
    assert_int_equal(eval_params_resolve(&f.eval, &f.dev, NULL, "x.ini", &st), 0);
    f.eval.scenario = EVAL_LAND;
    assert_int_equal(eval_params_resolve(&f.eval, &f.dev, "x.ini", "x.ini", &st), ST_CONFIG);
    assert_string_equal(st.msg, "x.ini: [eval] scenario = land and [eval] stages = 'water:600, land:600, "
                                "water:600' are both set: scenario is a shorthand for a stages list; "
                                "keep one");
    genome_free(&g);
}

typedef struct Rec3 {
    int n;
    int slot[EVAL_MAX_STAGES], cells[EVAL_MAX_STAGES], created[EVAL_MAX_STAGES];
    double dist[EVAL_MAX_STAGES];
} Rec3;

static int rec3_stage(void *u, const EvalSetup *es, Net *net, int k, const EvalStage *g,
                      const EvalStageRecord *r, Status *st)
{
    (void)es, (void)net, (void)st;
    Rec3 *s = u;
    s->slot[k] = g->slot;
    s->dist[k] = r->distance;
    s->cells[k] = r->cells;
    s->created[k] = r->created;
    s->n++;
    return 0;
}

static EvalResult eval_stages(Fix *f, const Genome *g, const char *text, Rec3 *rec)
{
    set_stages(f, text);
    EvalPlan plan = plan_of(f);
    EvalSetup *s = setup_of(f);
    memset(rec, 0, sizeof *rec);
    EvalObserver obs = {rec, NULL, NULL, 0, NULL, rec3_stage};
    EvalResult r;
    Status st;
    st_clear(&st);
    if (eval_genome_plan(s, &plan, &obs, g, 0, &r, &st))
        fail_msg("eval_genome_plan: %s", st.msg);
    eval_setup_destroy(s);
    return r;
}

/* Three stages with a return to water: each stage's body is the one the
 * uninterrupted development has at its step (development resumes from
 * the exact saved state after every stage, not only the first), so a
 * stage scores the same whether or not the others were scored; fitness
 * is the cube root of the product of the three distances. */
static void test_evaluate_three_stages_resume_exactly(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    Genome g;
    make_patterned(&g, 31);
    Rec3 all, last, middle;
    EvalResult r = eval_stages(&f, &g, "water:600, land:600, water:600", &all);
    EvalResult rl = eval_stages(&f, &g, "grow:600, grow:600, water:600", &last);
    EvalResult rm = eval_stages(&f, &g, "grow:600, land:600, grow:600", &middle);
    assert_int_equal(all.n, 3);
    for (int k = 0; k < 3; k++)
        assert_int_equal(all.slot[k], k);
    /* the same development whatever is scored (grow stages are counted only) */
    assert_int_equal(all.cells[0], rl.cells_larva);
    assert_int_equal(all.cells[2], last.cells[2]);
    assert_int_equal(all.cells[2], rl.cells_adult);
    assert_int_equal(all.cells[1], middle.cells[1]);
    assert_int_equal(all.created[1], middle.created[1]);
    assert_int_equal(r.cells_created, rl.cells_created);
    if (!(all.dist[0] > 0.0 && all.dist[1] > 0.0 && all.dist[2] > 0.0))
        fail_msg("genome 31 no longer moves in all three stages: the test shows nothing");
    assert_true(all.dist[2] == last.dist[2] && rl.d1 == all.dist[2]); /* bits */
    assert_true(all.dist[1] == middle.dist[1] && rm.d1 == all.dist[1]);
    assert_true(r.d1 == all.dist[0] && r.d2 == all.dist[2]);
    assert_int_equal(r.flags, 0);
    assert_true(r.fitness == cbrt(all.dist[0] * all.dist[1] * all.dist[2]));
    assert_int_equal(r.cells_larva, all.cells[0]);
    assert_int_equal(r.cells_adult, all.cells[2]);
    /* the result's per-stage numbers are the records' */
    assert_int_equal(r.n_stages, 3);
    int added = 0;
    for (int k = 0; k < 3; k++) {
        assert_true(r.stage_distance[k] == all.dist[k]);
        assert_int_equal(r.stage_cells[k], all.cells[k]);
        assert_int_equal(r.stage_flags[k], 0);
        assert_true(r.stage_masses[k] >= 3 && r.stage_masses[k] <= r.stage_cells[k]);
        added += r.stage_added[k];
    }
    assert_int_equal(added + 1, r.cells_created);
    assert_int_equal(r.stage_added[1] + r.stage_added[2], r.cells_added);
    assert_int_equal(r.stage_removed[1] + r.stage_removed[2], r.cells_removed);
    /* grow stages are counted, not scored */
    assert_true(rl.stage_distance[0] == 0.0 && rl.stage_distance[1] == 0.0);
    assert_int_equal(rl.stage_masses[0], 0);
    assert_int_equal(rl.stage_cells[1], all.cells[1]);
    /* the GRN's clock spans the whole life: a genome that stops dividing a third
       of the way through (inhibitor = sigmoid(3 t - 1) > 0 from t = 1/3) stops
       at step 400 of a 1200-step life and at step 600 of an 1800-step one */
    Genome h;
    make_patterned(&h, 33);
    assert_true(genome_add_conn(&h, 13, DEV_IN_TIME, DEV_N_INPUTS + DEV_OUT_INHIBIT, 3.0, 1) >= 0);
    assert_true(genome_add_conn(&h, 14, DEV_IN_BIAS, DEV_N_INPUTS + DEV_OUT_INHIBIT, -1.0, 1) >= 0);
    Rec3 two, three;
    const EvalResult r2 = eval_stages(&f, &h, "water:600, land:600", &two);
    EvalResult r3 = eval_stages(&f, &h, "water:600, land:600, water:600", &three);
    assert_true(r2.cells_larva < r3.cells_larva);
    genome_free(&h);
    genome_free(&g);
}

/* The generalist (configs/study-generalist.ini): one body, developed once
 * for the full 1200 steps, then scored in water and on land with no
 * development between (water:1200, land:0). Its body in the second scene
 * is bit for bit its body in the first (the restore before a stage of 0
 * steps gives back the state the first body was built from), so each
 * scene scores exactly what the specialist of that environment scores for
 * the same genome, and the fitness is the geometric mean of the two. */
typedef struct Bodies {
    int n;
    BodyMesh *mesh[2];
    DevCell cells[2][BODY_MAX_NODES];
    int n_cells[2], step[2], scene[2];
} Bodies;

static int bodies_stage(void *u, const EvalSetup *es, Net *net, int k, const EvalStage *g,
                        const EvalStageRecord *r, Status *st)
{
    (void)net, (void)k, (void)st;
    Bodies *b = u;
    assert_true(b->n < 2);
    assert_int_equal(r->body, EVAL_BODY_RUN);
    memcpy(b->mesh[b->n], es->mesh, sizeof *es->mesh);
    b->n_cells[b->n] = r->cells;
    assert_true(r->cells <= BODY_MAX_NODES);
    memcpy(b->cells[b->n], es->cells, (size_t)r->cells * sizeof es->cells[0]);
    b->step[b->n] = r->step;
    b->scene[b->n] = g->scene;
    b->n++;
    return 0;
}

static void test_evaluate_generalist_one_body_both_scenes(void **state)
{
    (void)state;
    Fix f;
    fix_default(&f);
    Genome g;
    make_patterned(&g, 9);
    const int life = f.dev.larva_steps + f.dev.adult_steps;
    char text[64];
    snprintf(text, sizeof text, "water:%d, land:0", life);
    set_stages(&f, text);
    Status st;
    st_clear(&st);
    /* steps of 0 are accepted, and the list is not taken for a scenario */
    assert_int_equal(eval_params_resolve(&f.eval, &f.dev, NULL, "x.ini", &st), 0);
    assert_int_equal(f.eval.scenario, EVAL_STAGES);
    assert_string_equal(f.eval.stages, text);
    EvalPlan plan = plan_of(&f);
    assert_int_equal(plan.n_stages, 2);
    assert_int_equal(plan.life_steps, life);
    assert_int_equal(plan.specialist, 0);
    Bodies *b = calloc(1, sizeof *b);
    assert_non_null(b);
    b->mesh[0] = malloc(sizeof *b->mesh[0]);
    b->mesh[1] = malloc(sizeof *b->mesh[1]);
    assert_true(b->mesh[0] && b->mesh[1]);
    EvalSetup *s = setup_of(&f);
    EvalObserver obs = {b, NULL, NULL, 0, NULL, bodies_stage};
    EvalResult r;
    assert_int_equal(eval_genome_plan(s, &plan, &obs, &g, 0, &r, &st), 0);
    eval_setup_destroy(s);
    assert_int_equal(b->n, 2);
    assert_int_equal(b->scene[0], SIM_SCENE_WATER);
    assert_int_equal(b->scene[1], SIM_SCENE_LAND);
    assert_int_equal(b->step[0], life);
    assert_int_equal(b->step[1], life);
    if (b->mesh[0]->n_nodes < 3 || !(r.d1 > 0.0) || !(r.d2 > 0.0))
        fail_msg("genome 9 no longer makes a body that moves in both scenes: the test shows nothing");
    /* the same body, bit for bit: the embryo's cells and the soft body built from them */
    assert_int_equal(b->n_cells[0], b->n_cells[1]);
    assert_memory_equal(b->cells[0], b->cells[1], (size_t)b->n_cells[0] * sizeof b->cells[0][0]);
    assert_memory_equal(b->mesh[0], b->mesh[1], sizeof *b->mesh[0]);
    /* each scene scores what its specialist scores (bits), fitness sqrt(dw dl) */
    EvalResult spec[2];
    const int scen[2] = {EVAL_WATER, EVAL_LAND};
    for (int k = 0; k < 2; k++) {
        f.eval.scenario = scen[k];
        f.eval.stages[0] = '\0';
        f.eval.specialist_stage = EVAL_STAGE_ADULT;
        s = setup_of(&f);
        evaluate(s, &g, &spec[k]);
        eval_setup_destroy(s);
    }
    assert_true(r.d1 == spec[0].d1 && r.d2 == spec[1].d1);
    assert_true(r.stage_distance[0] == r.d1 && r.stage_distance[1] == r.d2);
    assert_int_equal(r.cells_larva, r.cells_adult);
    assert_int_equal(r.cells_adult, spec[1].cells_adult);
    assert_int_equal(r.cells_added, 0);
    assert_int_equal(r.cells_removed, 0);
    assert_int_equal(r.flags, 0);
    assert_true(r.fitness == sqrt(r.d1 * r.d2));
    free(b->mesh[0]);
    free(b->mesh[1]);
    free(b);
    genome_free(&g);
}

/* A stage run several times (the room a robust score needs): unnudged
 * runs are the same run, so the median is that distance, and the
 * simulated time adds up; nudged runs are reproducible. */
static void test_evaluate_stage_runs_and_median(void **state)
{
    (void)state;
    if (sanitized())
        skip();
    Fix f;
    fix_default(&f);
    EvalSetup *s = setup_of(&f);
    Genome g;
    make_patterned(&g, 32);
    EvalPlan plan;
    Status st;
    st_clear(&st);
    assert_int_equal(eval_plan_make(&f.eval, &f.dev, &plan, &st), 0);
    EvalResult one, three, nudged, again;
    assert_true(plan.stage[1].runs == f.eval.land_runs && plan.stage[1].agree == f.eval.land_agree);
    plan.stage[1].agree = 0.0; /* every run, until the early stop below */
    plan.stage[1].statistic = EVAL_LAND_MEDIAN; /* the median's bound (min: runs_min test) */
    plan.stage[1].step_spread = 0.0; /* every run at the run's step (the spread: its own test) */
    plan.stage[1].runs = 1;
    plan.stage[1].nudge = 0.0;
    assert_int_equal(eval_genome_plan(s, &plan, NULL, &g, 0, &one, &st), 0);
    plan.stage[1].runs = 3;
    assert_int_equal(eval_genome_plan(s, &plan, NULL, &g, 0, &three, &st), 0);
    assert_true(three.d2 == one.d2 && three.d1 == one.d1);
    assert_true(three.fitness == one.fitness);
    assert_true(three.sim_seconds > one.sim_seconds);
    plan.stage[1].nudge = 1e-6;
    assert_int_equal(eval_genome_plan(s, &plan, NULL, &g, 0, &nudged, &st), 0);
    assert_int_equal(eval_genome_plan(s, &plan, NULL, &g, 0, &again, &st), 0);
    assert_same_result(&nudged, &again);
    assert_true(nudged.d1 == one.d1); /* stage 1 untouched */
    /* agreeing runs stop early: fewer simulated seconds, a distance within
       half of agree of the three-run median (land_agree) */
    EvalResult agreed;
    plan.stage[1].agree = 0.5;
    assert_int_equal(eval_genome_plan(s, &plan, NULL, &g, 0, &agreed, &st), 0);
    assert_true(agreed.sim_seconds < nudged.sim_seconds);
    assert_true(fabs(agreed.d2 - nudged.d2) <= 0.25 * fmax(agreed.d2, nudged.d2) / 0.75);
    assert_true(agreed.d1 == one.d1);
    plan.stage[1].agree = 0.0;
    plan.stage[1].runs = EVAL_MAX_RUNS + 1;
    assert_int_equal(eval_genome_plan(s, &plan, NULL, &g, 0, &again, &st), ST_INVALID);
    genome_free(&g);
    eval_setup_destroy(s);
}

/* eval_runs_median: all n runs give the median; fewer settle only when
 * the median of n is pinned within agree whatever the other runs give,
 * and the answer is then within half of that of the median of any
 * completion (checked against random completions, values drawn from two
 * close clusters so that some k < n settle and some do not). */
static void test_evaluate_runs_median_bounds(void **state)
{
    (void)state;
    double out = -1.0;
    const double two[3] = {10.0, 10.05, 99.0};
    assert_int_equal(eval_runs_median(two, 2, 3, 0.01, &out), 1); /* 0.05 <= 0.01 x 10.05 */
    assert_true(out == 0.5 * (10.0 + 10.05));
    assert_int_equal(eval_runs_median(two, 2, 3, 0.004, &out), 0);
    assert_int_equal(eval_runs_median(two, 2, 3, 0.0, &out), 0); /* 0: every run */
    assert_int_equal(eval_runs_median(two, 1, 3, 0.5, &out), 0);  /* one run pins nothing */
    assert_int_equal(eval_runs_median(two, 3, 3, 0.0, &out), 1);
    assert_true(out == 10.05);
    const double apart[2] = {10.0, 20.0};
    assert_int_equal(eval_runs_median(apart, 2, 3, 0.01, &out), 0);
    const double five[5] = {7.0, 7.0, 7.0, 1.0, 2.0};
    assert_int_equal(eval_runs_median(five, 2, 5, 0.01, &out), 0); /* three unknown of five */
    assert_int_equal(eval_runs_median(five, 3, 5, 0.01, &out), 1);
    assert_true(out == 7.0);
    Rng r;
    rng_stream(&r, 17, 0, 0, RNG_PURPOSE_TEST);
    int settled = 0, open = 0;
    for (int trial = 0; trial < 4000; trial++) {
        int n = 2 + (int)(rng_next(&r) % 6);
        double d[EVAL_MAX_RUNS], agree = rng_range(&r, 0.001, 0.05);
        for (int i = 0; i < n; i++)
            d[i] = (rng_uniform(&r) < 0.7 ? 20.0 : 30.0) * (1.0 + rng_range(&r, -0.01, 0.01));
        for (int k = 1; k < n; k++) {
            if (!eval_runs_median(d, k, n, agree, &out)) {
                open++;
                continue;
            }
            settled++;
            for (int c = 0; c < 20; c++) { /* any completion of the n - k others */
                double all[EVAL_MAX_RUNS];
                memcpy(all, d, (size_t)k * sizeof *all);
                for (int i = k; i < n; i++)
                    all[i] = rng_range(&r, -100.0, 100.0);
                double m = stats_median(all, n);
                /* m in [lo, hi], hi - lo <= agree hi, out = (lo + hi) / 2 > 0 */
                assert_true(fabs(out - m) <= 0.5 * agree * out / (1.0 - 0.5 * agree) * (1.0 + 1e-12));
            }
        }
    }
    assert_true(settled > 100 && open > 100);
}

/* What an observer saw of each stage's runs (the tests below). */
typedef struct RunsSeen {
    int runs[EVAL_MAX_STAGES];
    unsigned flags[EVAL_MAX_STAGES];
    double dist[EVAL_MAX_STAGES][EVAL_MAX_RUNS]; /* each run's distance */
} RunsSeen;

static int runs_seen(void *user, const EvalSetup *s, Net *net, int k, const EvalStage *stage,
                     const EvalStageRecord *rec, Status *st)
{
    (void)s, (void)net, (void)stage, (void)st;
    RunsSeen *seen = user;
    seen->runs[k] = rec->runs;
    seen->flags[k] = rec->flags;
    memcpy(seen->dist[k], rec->run_distance, sizeof seen->dist[k]);
    return 0;
}

/* land_statistic = min: the smallest of the runs made; agreeing runs stop
 * early (>= 2 made, all within agree), others make all n. On a whole
 * stage with three nudged runs (seen through the observer): the same runs
 * whatever the statistic, scored by their smallest with min and by their
 * median with median. */
static void test_evaluate_runs_min_is_the_worst_run(void **state)
{
    (void)state;
    double out = -1.0;
    const double u[3] = {10.05, 10.0, 3.0};
    assert_int_equal(eval_runs_min(u, 1, 3, 0.5, &out), 0); /* one run agrees with nothing */
    assert_int_equal(eval_runs_min(u, 2, 3, 0.01, &out), 1);
    assert_true(out == 10.0);
    assert_int_equal(eval_runs_min(u, 2, 3, 0.004, &out), 0);
    assert_int_equal(eval_runs_min(u, 2, 3, 0.0, &out), 0);
    assert_int_equal(eval_runs_min(u, 3, 3, 0.5, &out), 1); /* all made: the worst */
    assert_true(out == 3.0);
    assert_int_equal(eval_runs_min(u, 3, 4, 0.5, &out), 0); /* 3 is far from 10 */
    assert_int_equal(eval_runs_min(u, 1, 1, 0.0, &out), 1);
    assert_true(out == 10.05);
    const double apart[2] = {20.0, 10.0};
    assert_int_equal(eval_runs_min(apart, 2, 2, 0.01, &out), 1); /* all made: the worst */
    assert_true(out == 10.0);
    if (sanitized())
        return;
    Fix f;
    fix_default(&f);
    f.eval.land_statistic = EVAL_LAND_MIN;
    EvalSetup *s = setup_of(&f);
    Genome g;
    make_patterned(&g, 32);
    EvalPlan plan;
    Status st;
    st_clear(&st);
    assert_int_equal(eval_plan_make(&f.eval, &f.dev, &plan, &st), 0);
    assert_int_equal(plan.stage[1].statistic, EVAL_LAND_MIN);
    assert_int_equal(plan.stage[0].statistic, EVAL_LAND_MEDIAN); /* water: one run */
    plan.stage[1].agree = 0.0;
    plan.stage[1].nudge = 1e-2;
    plan.stage[1].runs = 3;
    RunsSeen seen[2]; /* [median, min] */
    EvalResult r[2];
    for (int m = 0; m < 2; m++) {
        plan.stage[1].statistic = m ? EVAL_LAND_MIN : EVAL_LAND_MEDIAN;
        memset(&seen[m], 0, sizeof seen[m]);
        EvalObserver obs = {.user = &seen[m], .stage_done = runs_seen};
        assert_int_equal(eval_genome_plan(s, &plan, &obs, &g, 0, &r[m], &st), 0);
        assert_int_equal(r[m].flags, 0);
        assert_int_equal(seen[m].runs[1], 3);
    }
    const double *d = seen[1].dist[1];
    for (int i = 0; i < 3; i++) /* the same runs whatever the statistic */
        assert_true(d[i] == seen[0].dist[1][i]);
    assert_true(d[0] != d[1] && d[1] != d[2] && d[0] != d[2]); /* the nudge moved them */
    assert_true(r[1].d2 == fmin(fmin(d[0], d[1]), d[2]));
    assert_true(r[0].d2 == stats_median(seen[0].dist[1], 3));
    assert_true(r[1].d2 < r[0].d2);
    assert_true(r[1].d1 == r[0].d1); /* water: one run, the same */
    genome_free(&g);
    eval_setup_destroy(s);
}

/* land_step_spread: run r of a land stage's n runs is the run at [sim]
 * dt_scale x (1 - spread r / (n - 1)); with no nudge and 0.2, the three
 * runs are exactly single runs at 1, 0.9 and 0.8 of the step, and they
 * differ (the step moved them); water keeps one run at its step. */
static void test_evaluate_step_spread_runs_at_smaller_steps(void **state)
{
    (void)state;
    if (sanitized())
        return;
    Genome g;
    make_patterned(&g, 32);
    Status st;
    st_clear(&st);
    Fix f;
    fix_default(&f);
    f.eval.land_runs = 3;
    f.eval.land_agree = 0.0;
    f.eval.land_nudge = 0.0;
    f.eval.land_step_spread = 0.2;
    f.eval.land_statistic = EVAL_LAND_MEDIAN;
    EvalPlan plan;
    assert_int_equal(eval_plan_make(&f.eval, &f.dev, &plan, &st), 0);
    assert_true(plan.stage[1].step_spread == 0.2);
    assert_true(plan.stage[0].step_spread == 0.0); /* water: one run */
    EvalSetup *s = setup_of(&f);
    RunsSeen seen;
    memset(&seen, 0, sizeof seen);
    EvalObserver obs = {.user = &seen, .stage_done = runs_seen};
    EvalResult r;
    assert_int_equal(eval_genome_plan(s, &plan, &obs, &g, 0, &r, &st), 0);
    eval_setup_destroy(s);
    assert_int_equal(r.flags, 0);
    assert_int_equal(seen.runs[1], 3);
    const double *d = seen.dist[1];
    assert_true(d[0] != d[1] && d[1] != d[2] && d[0] != d[2]);
    double sorted[3] = {d[0], d[1], d[2]}; /* stats_median sorts its argument */
    assert_true(r.d2 == stats_median(sorted, 3));
    const double scale[3] = {1.0, 0.9, 0.8};
    for (int k = 0; k < 3; k++) {
        Fix one;
        fix_default(&one);
        one.eval.land_runs = 1;
        one.sim.dt_scale = scale[k];
        EvalSetup *t = setup_of(&one);
        EvalResult q;
        assert_int_equal(eval_genome(t, &g, 0, &q, &st), 0);
        eval_setup_destroy(t);
        assert_true(q.d2 == d[k]);
        assert_true(k > 0 || q.d1 == r.d1); /* water at the run's step */
    }
    genome_free(&g);
}

/* The land runs a stage makes (land_agree): the first two agreeing stop
 * it at 2, a flagged run makes them all (with land_agree 0 a flagged pair
 * of zeros would otherwise "agree"), and land_agree 0 makes every run. */
static void test_evaluate_land_agree_runs_made(void **state)
{
    (void)state;
    Genome g;
    make_patterned(&g, 32);
    const double strain[3] = {10.0, 10.0, 1e-3}; /* the default; every run torn at once */
    const double agree[3] = {0.5, 0.0, 0.5};
    for (int c = 0; c < 3; c++) {
        Fix f;
        fix_default(&f);
        f.sim.strain_max = strain[c];
        f.eval.land_agree = agree[c];
        EvalSetup *s = setup_of(&f);
        EvalPlan plan;
        Status st;
        st_clear(&st);
        assert_int_equal(eval_plan_make(&f.eval, &f.dev, &plan, &st), 0);
        RunsSeen seen;
        memset(&seen, 0, sizeof seen);
        EvalObserver obs = {.user = &seen, .stage_done = runs_seen};
        EvalResult r;
        assert_int_equal(eval_genome_plan(s, &plan, &obs, &g, 0, &r, &st), 0);
        assert_int_equal(seen.runs[0], 1); /* water: one run */
        if (c == 0) {                      /* loose agreement: two runs */
            assert_int_equal(seen.flags[1], 0);
            assert_int_equal(seen.runs[1], 2);
        } else if (c == 1) { /* every run */
            assert_int_equal(seen.runs[1], f.eval.land_runs);
        } else { /* torn: every run, each scored 0 */
            assert_true(seen.flags[1] & EVAL_FLAG_STRAIN);
            assert_int_equal(seen.runs[1], f.eval.land_runs);
        }
        eval_setup_destroy(s);
    }
    genome_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_evaluate_same_genome_same_bits),
        cmocka_unit_test(test_evaluate_plan_of_each_scenario),
        cmocka_unit_test(test_evaluate_observer_sees_the_same_life),
        cmocka_unit_test(test_evaluate_stage_runs_and_median),
        cmocka_unit_test(test_evaluate_runs_median_bounds),
        cmocka_unit_test(test_evaluate_land_agree_runs_made),
        cmocka_unit_test(test_evaluate_runs_min_is_the_worst_run),
        cmocka_unit_test(test_evaluate_step_spread_runs_at_smaller_steps),
        cmocka_unit_test(test_evaluate_stages_parse_and_refuse),
        cmocka_unit_test(test_evaluate_stages_equal_their_scenarios),
        cmocka_unit_test(test_evaluate_three_stages_resume_exactly),
        cmocka_unit_test(test_evaluate_generalist_one_body_both_scenes),
        cmocka_unit_test(test_evaluate_cell_cap_penalty),
        cmocka_unit_test(test_evaluate_both_orders_match_specialists),
        cmocka_unit_test(test_evaluate_single_cell_is_invalid),
        cmocka_unit_test(test_evaluate_hostile_genomes_flagged_or_refused),
        cmocka_unit_test(test_evaluate_random_genomes_finite),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
