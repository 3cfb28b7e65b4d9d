/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "eval.h"

#include "common/clock.h"
#include "common/stats.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define F(x) offsetof(EvalParams, x)
const CfgKey eval_cfg_keys[] = {
    {"scenario", CFG_ENUM, "", "water2land", 0, 0, "water2land|land2water|water|land|stages",
     F(scenario), 0,
     "environments of the two stages: larva then adult (water2land, land2water), or a one-stage "
     "specialist (water, land); the shorthand of `stages` (stages: the life cycle is that list, "
     "as the resolved config writes it). paper: both orders evolved; specialists were the "
     "comparison"},
    {"stages", CFG_STRING, "", "", 0, 0, NULL, F(stages), 0,
     "the life cycle, 1 to 8 stages SCENE:STEPS in order, each an environment (water, land, "
     "uphill: land tilted by [sim] slope, shore: shallow water over ground) and the development "
     "steps before it, e.g. water:600, land:600 (water2land), water:600, land:600, water:600 (a "
     "return), land:1200 (a specialist), land:600, uphill:600; grow:N develops N steps "
     "unscored. Development resumes from the exact saved state before each stage; fitness = the "
     "geometric mean of the stage distances (x the cell-limit penalty); the GRN time input runs "
     "0 -> 1 over the total. Empty: `scenario` gives the plan; setting both is an error. paper: "
     "two stages of 600 steps; 'straightforward to extend to a larger number of stages (or "
     "consider ability to return to a previous one)'"},
    {"specialist_stage", CFG_ENUM, "", "adult", 0, 0, "adult|larva", F(specialist_stage), 0,
     "development length of a specialist: adult = dev.larva_steps + dev.adult_steps, larva = "
     "dev.larva_steps. paper: not stated; adult gives a specialist the growth time of the "
     "metamorph's adult"},
    {"land_runs", CFG_INT, "", "3", 1, 15, NULL, F(land_runs), 0,
     "a land stage's (any stage with a ground: land, uphill, shore) distance is made from up to "
     "this many runs of the same body (land_statistic: the smallest, or the median): the first "
     "as developed, the others with every node moved by up to land_nudge (streams of the run "
     "seed and the development step the body was taken at), stopped early by land_agree. Some "
     "land gaits are sensitive at the scale of the step's own error (~1e-3 L): a 1e-3 L nudge "
     "moves them tens of percent, and selection on one run keeps the lucky outcome (docs/"
     "physics.md, land convergence; bench convergence). paper: not stated (one run); 3: runs "
     "evolved with a median of 1, 2 and 3 (seed 11, generation 99) change land2water's land "
     "distance between the run's step and a quarter of it by at worst 106 %, 40 % and 20 %"},
    {"land_nudge", CFG_DOUBLE, "L", "1e-3", 0, 0.1, NULL, F(land_nudge), 0,
     "the nudge of land_runs' extra runs: a thousandth of a cell, far below anything the body "
     "does, about the size of the trajectory's own step error. paper: not stated"},
    {"land_agree", CFG_DOUBLE, "", "0.01", 0, 0.5, NULL, F(land_agree), 0,
     "land_runs' runs stop early when they agree to this fraction. land_statistic = min: once "
     "two or more runs have been made and all lie within it of each other (with 3: the first "
     "two agree), the distance is the smallest of them. median: once the runs made pin the "
     "median of all land_runs runs to within it, whatever the others would give; the distance "
     "is then the middle of that interval. Once a run is flagged every run is made, but a run "
     "not made cannot flag. 0: every run is made. paper: not stated; 0.01: 4-13x the median "
     "change a 1e-3 L nudge makes in evolved champions' land distances (0.08-0.23 %), a tenth "
     "of the convergence bound's 10 %; a smooth gait stops after 2 of 3 runs. A 256-cell life "
     "costs 1.58x d52cd49's when its first two runs agree, 2.55x when not (docs/physics.md)"},
    {"land_statistic", CFG_ENUM, "", "min", 0, 0, "median|min", F(land_statistic),
     CFG_IDENTITY_UNLESS_ZERO,
     "how a land stage's runs make its distance: min, the smallest of the runs made (a gait "
     "whose outcome needs luck, or one step, is scored by its worst run), or the median (of "
     "land_runs, stopped by land_agree). paper: not stated (one run); min, with "
     "land_step_spread 0.5 at dt_safety_land 0.35: on runs evolved with it (seeds 11-15, both "
     "orders, generation 99, bench convergence) the top 20's land distances change between the "
     "run's step and a quarter of it by a median 0.3-4.9 % and at worst 27.4 % (the bound met in "
     "all 10 runs) and the step guard warned in 1 of their 1000 generations; with spread "
     "0.1 at 0.25 in 8 of 10 runs (14 warnings), the median at one step (the default through "
     "e80163f) in 5 of 6 (seeds 11-13; 61 warnings in 600 generations), min at one step in 4 "
     "of 8 (docs/physics.md)"},
    {"land_step_spread", CFG_DOUBLE, "", "0.5", 0, 0.9, NULL, F(land_step_spread),
     CFG_IDENTITY_UNLESS_ZERO,
     "land_runs' runs past the first also run at smaller steps: run r of n at the step x (1 - "
     "land_step_spread r / (n - 1)), so with 3 runs and 0.5 at 1, 0.75 and 0.5 of it (each "
     "still nudged by land_nudge). A gait the step itself flatters (a high distance at the "
     "run's step, a low one at smaller steps) then shows it in its runs, and min scores it by "
     "the low one. paper: not stated (one run at one step); 0.5, with [sim] dt_safety_land "
     "0.35 (runs at 0.35, 0.26 and 0.175 of the critical step): on runs evolved with it (seeds "
     "11-15, both orders, generation 99, bench convergence) the top 20's land distances change "
     "between the run's step and a quarter of it by a median 0.3-4.9 % and at worst 27.4 %, "
     "the bound (10 % / 30 %) met in all 10 runs, the step guard warned in 1 of their 1000 "
     "generations; 0.1 at dt_safety_land 0.25 (the default 83c0513-dc1c434) met it in 8 of 10, "
     "missing on gaits whose outcome changes branch between 0.9 and a quarter of the step. Same "
     "cost as that on the same genomes (0.97-1.00x: the longer step pays for the third run, "
     "made for 42-54 % of the genomes with a land stage against 33-40 %; docs/physics.md). 0: "
     "every run at the run's step"},
};
#undef F
const int eval_cfg_n_keys = (int)(sizeof eval_cfg_keys / sizeof eval_cfg_keys[0]);

void eval_params_default(EvalParams *p)
{
    p->scenario = EVAL_WATER2LAND;
    p->specialist_stage = EVAL_STAGE_ADULT;
    p->land_runs = 3;
    p->land_nudge = 1e-3;
    p->land_agree = 0.01;
    p->land_statistic = EVAL_LAND_MIN;
    p->land_step_spread = 0.5;
    p->stages[0] = '\0';
}

const char *eval_scenario_name(int scenario)
{
    static const char *names[] = {"water2land", "land2water", "water", "land", "stages"};
    return scenario >= 0 && scenario < 5 ? names[scenario] : "?";
}

/* ---- stages lists ------------------------------------------------------ */

/* The environments a stage may name, in the order messages list them. */
static const int stage_scenes[] = {SIM_SCENE_WATER, SIM_SCENE_LAND, SIM_SCENE_UPHILL, SIM_SCENE_SHORE,
                                   EVAL_NO_SCENE};
#define N_STAGE_SCENES ((int)(sizeof stage_scenes / sizeof stage_scenes[0]))

const char *eval_stage_scene_name(int scene)
{
    if (scene == EVAL_NO_SCENE)
        return "grow";
    for (int i = 0; i < N_STAGE_SCENES; i++)
        if (stage_scenes[i] == scene)
            return sim_scene_name((SimScene)scene);
    return "?";
}

/* "water, land or grow" */
static void scene_choices(char *buf, size_t size)
{
    size_t len = 0;
    buf[0] = '\0';
    for (int i = 0; i < N_STAGE_SCENES && len < size; i++)
        len += (size_t)snprintf(buf + len, size - len, "%s%s", i == 0 ? "" : i + 1 < N_STAGE_SCENES ? ", " : " or ",
                                eval_stage_scene_name(stage_scenes[i]));
}

/* One item "SCENE:STEPS" (blanks around either trimmed) of length len. */
static int parse_stage(const char *item, size_t len, int k, EvalStageSpec *out, char *why, size_t nwhy)
{
    char buf[CFG_STRING_MAX], choices[96];
    while (len && isspace((unsigned char)*item))
        item++, len--;
    while (len && isspace((unsigned char)item[len - 1]))
        len--;
    if (len >= sizeof buf)
        len = sizeof buf - 1;
    memcpy(buf, item, len);
    buf[len] = '\0';
    scene_choices(choices, sizeof choices);
    char *colon = strchr(buf, ':');
    if (!len || !colon) {
        snprintf(why, nwhy, "stage %d '%s': expected SCENE:STEPS (e.g. water:600), SCENE %s", k + 1,
                 buf, choices);
        return -1;
    }
    *colon = '\0';
    char *name = buf, *steps = colon + 1;
    for (size_t n = strlen(name); n && isspace((unsigned char)name[n - 1]); n--)
        name[n - 1] = '\0';
    while (isspace((unsigned char)*steps))
        steps++;
    out->scene = -2;
    for (int i = 0; i < N_STAGE_SCENES; i++)
        if (strcmp(name, eval_stage_scene_name(stage_scenes[i])) == 0)
            out->scene = stage_scenes[i];
    if (out->scene == -2) {
        snprintf(why, nwhy, "stage %d '%s:%s': unknown environment '%s' (expected %s)", k + 1, name,
                 steps, name, choices);
        return -1;
    }
    char *end;
    errno = 0;
    long v = strtol(steps, &end, 10);
    if (end == steps || *end || errno || v < 0 || v > EVAL_MAX_STAGE_STEPS) {
        snprintf(why, nwhy, "stage %d '%s:%s': expected STEPS an integer 0..%d (development steps "
                 "before the stage)", k + 1, name, steps, EVAL_MAX_STAGE_STEPS);
        return -1;
    }
    out->dev_steps = (int)v;
    return 0;
}

int eval_stages_parse(const char *text, EvalStageSpec *spec, int *n, char *why, size_t nwhy)
{
    int k = 0, scored = 0;
    const char *p = text;
    for (;;) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        if (k == EVAL_MAX_STAGES) {
            int total = k + 1;
            for (const char *q = p; (q = strchr(q, ',')); q++)
                total++;
            snprintf(why, nwhy, "%d stages, expected 1 to %d", total, EVAL_MAX_STAGES);
            return -1;
        }
        if (parse_stage(p, len, k, &spec[k], why, nwhy))
            return -1;
        scored += spec[k].scene != EVAL_NO_SCENE;
        k++;
        if (!comma)
            break;
        p = comma + 1;
    }
    if (!scored) {
        snprintf(why, nwhy, "no stage is scored (grow only develops): expected at least one stage "
                 "in an environment");
        return -1;
    }
    *n = k;
    return 0;
}

void eval_stages_format(const EvalStageSpec *spec, int n, char *buf, size_t size)
{
    size_t len = 0;
    if (size)
        buf[0] = '\0';
    for (int k = 0; k < n && len < size; k++)
        len += (size_t)snprintf(buf + len, size - len, "%s%s:%d", k ? ", " : "",
                                eval_stage_scene_name(spec[k].scene), spec[k].dev_steps);
}

EvalSetup *eval_setup_create(const DevParams *dev, const SimParams *sim, const BodyParams *body,
                             const EvalParams *eval, uint64_t run_seed, Status *st)
{
    if (!dev || !sim || !body || !eval) {
        st_fail(st, ST_INVALID, "eval_setup_create: NULL parameters");
        return NULL;
    }
    if (dev->max_cells < 1 || dev->max_cells > BODY_MAX_NODES) {
        st_fail(st, ST_INVALID,
                "[dev] max_cells = %d: a soft body holds at most %d cells (expected 1..%d)",
                dev->max_cells, BODY_MAX_NODES, BODY_MAX_NODES);
        return NULL;
    }
    EvalSetup *s = calloc(1, sizeof *s);
    if (!s) {
        st_fail(st, ST_NOMEM, "eval_setup_create: out of memory");
        return NULL;
    }
    s->dev = dev;
    s->sim = sim;
    s->body = body;
    s->eval = eval;
    s->run_seed = run_seed;
    size_t n = (size_t)dev->max_cells;
    s->embryo = dev_create(dev, sim, st);
    if (!s->embryo)
        goto fail_st;
    s->saved = dev_state_create(s->embryo);
    s->cells = malloc(n * sizeof *s->cells);
    s->bx = malloc(n * sizeof *s->bx);
    s->by = malloc(n * sizeof *s->by);
    s->bu_period = malloc(n * sizeof *s->bu_period);
    s->bu_phase = malloc(n * sizeof *s->bu_phase);
    s->body_work = body_work_create();
    s->mesh = malloc(sizeof *s->mesh);
    s->times = calloc(1, sizeof *s->times);
    if (!s->saved || !s->cells || !s->bx || !s->by || !s->bu_period || !s->bu_phase ||
        !s->body_work || !s->mesh || !s->times) {
        st_fail(st, ST_NOMEM, "eval_setup_create: out of memory");
        goto fail_st;
    }
    /* room for any mesh body_build can make: outline edges are bounded by
     * the spring count, which the world sizes from its node capacity */
    s->world = sim_world_create(BODY_MAX_SPRINGS, st);
    if (!s->world)
        goto fail_st;
    return s;
fail_st:
    eval_setup_destroy(s);
    return NULL;
}

void eval_setup_destroy(EvalSetup *s)
{
    if (!s)
        return;
    dev_destroy(s->embryo);
    dev_state_destroy(s->saved);
    free(s->cells);
    free(s->bx);
    free(s->by);
    free(s->bu_period);
    free(s->bu_phase);
    body_work_destroy(s->body_work);
    free(s->mesh);
    sim_world_destroy(s->world);
    free(s->times);
    free(s);
}

void eval_times_reset(EvalSetup *s)
{
    memset(s->times, 0, sizeof *s->times);
}

int eval_build_body(const EvalSetup *s, Net *net, Status *st)
{
    int n = dev_cells(s->embryo, net, s->cells, s->dev->max_cells);
    for (int i = 0; i < n; i++) {
        s->bx[i] = s->cells[i].x;
        s->by[i] = s->cells[i].y;
        s->bu_period[i] = body_unit(s->cells[i].period, -1.0, 1.0);
        s->bu_phase[i] = body_unit(s->cells[i].phase, -1.0, 1.0);
    }
    BodyEmbryo be = {n, s->bx, s->by, s->bu_period, s->bu_phase};
    if (body_build(s->body, s->sim, &be, s->dev->link_factor, s->body_work, s->mesh, st))
        return st && st->code ? st->code : ST_INVALID;
    return body_fill_world(s->mesh, s->sim, s->world, st);
}

/* ---- the plan --------------------------------------------------------- */

void eval_stage_runs(const EvalParams *p, EvalStage *g)
{
    /* a scene with a ground (land, uphill, shore): [eval] land_runs nudged runs, scored by
       land_statistic */
    int land = g->scene != EVAL_NO_SCENE && sim_scene_has_ground((SimScene)g->scene);
    g->runs = land ? p->land_runs : 1;
    g->nudge = land && p->land_runs > 1 ? p->land_nudge : 0.0;
    g->agree = land && p->land_runs > 1 ? p->land_agree : 0.0;
    g->statistic = land ? p->land_statistic : EVAL_LAND_MEDIAN;
    g->step_spread = land && p->land_runs > 1 ? p->land_step_spread : 0.0;
}

/* A stage before eval_stage_runs gives it its runs (one, unnudged, until
 * then). */
static EvalStage stage_of(int dev_steps, int scene, int slot, unsigned invalid_flag)
{
    return (EvalStage){.dev_steps = dev_steps, .scene = scene, .slot = slot,
                       .invalid_flag = invalid_flag, .runs = 1};
}

/* One stage per item; the scored ones numbered in order; the first scored
 * flags the larva, the last the adult, the others INVALID_STAGE (one
 * scored stage: both, as a specialist's). */
static void plan_of_specs(const EvalStageSpec *spec, int n, EvalPlan *plan)
{
    int scored = 0, last = -1;
    for (int k = 0; k < n; k++)
        if (spec[k].scene != EVAL_NO_SCENE)
            scored++, last = k;
    plan->n_stages = n;
    plan->specialist = scored == 1;
    for (int k = 0, slot = 0; k < n; k++) {
        EvalStage *g = &plan->stage[k];
        *g = stage_of(spec[k].dev_steps, spec[k].scene, 0, 0);
        plan->life_steps += spec[k].dev_steps;
        if (spec[k].scene == EVAL_NO_SCENE)
            continue;
        g->slot = slot++;
        g->invalid_flag = scored == 1 ? EVAL_FLAG_INVALID_LARVA | EVAL_FLAG_INVALID_ADULT
                          : g->slot == 0 ? EVAL_FLAG_INVALID_LARVA
                          : k == last    ? EVAL_FLAG_INVALID_ADULT
                                         : EVAL_FLAG_INVALID_STAGE;
    }
}

int eval_plan_make(const EvalParams *p, const DevParams *dp, EvalPlan *plan, Status *st)
{
    memset(plan, 0, sizeof *plan);
    int L = dp->larva_steps, A = dp->adult_steps;
    const unsigned LARVA = EVAL_FLAG_INVALID_LARVA, ADULT = EVAL_FLAG_INVALID_ADULT;
    EvalStage none = stage_of(L, EVAL_NO_SCENE, 0, 0);
    plan->life_steps = L + A;
    switch (p->scenario) {
    case EVAL_WATER2LAND:
    case EVAL_LAND2WATER: {
        int w2l = p->scenario == EVAL_WATER2LAND;
        plan->n_stages = 2;
        plan->stage[0] = stage_of(L, w2l ? SIM_SCENE_WATER : SIM_SCENE_LAND, 0, LARVA);
        plan->stage[1] = stage_of(A, w2l ? SIM_SCENE_LAND : SIM_SCENE_WATER, 1, ADULT);
        break;
    }
    case EVAL_WATER:
    case EVAL_LAND: {
        int scene = p->scenario == EVAL_WATER ? SIM_SCENE_WATER : SIM_SCENE_LAND;
        plan->specialist = 1;
        if (p->specialist_stage == EVAL_STAGE_LARVA) {
            plan->n_stages = 1;
            plan->stage[0] = stage_of(L, scene, 0, LARVA);
        } else { /* the larva is counted, not scored; the adult scored as both */
            plan->n_stages = 2;
            plan->stage[0] = none;
            plan->stage[1] = stage_of(A, scene, 0, LARVA | ADULT);
        }
        break;
    }
    case EVAL_STAGES: {
        EvalStageSpec spec[EVAL_MAX_STAGES];
        int n;
        char why[512];
        if (eval_stages_parse(p->stages, spec, &n, why, sizeof why))
            return st_fail(st, ST_CONFIG, "[eval] stages = '%s': %s", p->stages, why);
        plan->life_steps = 0;
        plan_of_specs(spec, n, plan);
        break;
    }
    default:
        return st_fail(st, ST_INVALID, "eval: scenario %d unknown", p->scenario);
    }
    for (int k = 0; k < plan->n_stages; k++)
        eval_stage_runs(p, &plan->stage[k]);
    return 0;
}

void eval_plan_text(const EvalPlan *plan, char *buf, size_t size)
{
    EvalStageSpec spec[EVAL_MAX_STAGES];
    int n = plan->n_stages < EVAL_MAX_STAGES ? plan->n_stages : EVAL_MAX_STAGES;
    for (int k = 0; k < n; k++)
        spec[k] = (EvalStageSpec){plan->stage[k].scene, plan->stage[k].dev_steps};
    eval_stages_format(spec, n, buf, size);
}

static int same_plan(const EvalPlan *a, const EvalPlan *b)
{
    if (a->n_stages != b->n_stages || a->specialist != b->specialist || a->life_steps != b->life_steps)
        return 0;
    for (int k = 0; k < a->n_stages; k++) {
        const EvalStage *x = &a->stage[k], *y = &b->stage[k];
        if (x->dev_steps != y->dev_steps || x->scene != y->scene || x->slot != y->slot ||
            x->invalid_flag != y->invalid_flag || x->runs != y->runs || x->nudge != y->nudge ||
            x->agree != y->agree || x->statistic != y->statistic || x->step_spread != y->step_spread)
            return 0;
    }
    return 1;
}

int eval_params_resolve(EvalParams *p, const DevParams *dp, const char *scen_where,
                        const char *stages_where, Status *st)
{
    const char *sw = stages_where ? stages_where : "defaults";
    if (!p->stages[0]) {
        if (p->scenario == EVAL_STAGES)
            return st_fail(st, ST_CONFIG, "%s: [eval] scenario = stages: expected [eval] stages too "
                           "(a list like stages = water:600, land:600)", scen_where ? scen_where : sw);
        return 0;
    }
    if (scen_where && p->scenario != EVAL_STAGES) {
        if (strcmp(scen_where, sw) == 0)
            return st_fail(st, ST_CONFIG, "%s: [eval] scenario = %s and [eval] stages = '%s' are both "
                           "set: scenario is a shorthand for a stages list; keep one", sw,
                           eval_scenario_name(p->scenario), p->stages);
        return st_fail(st, ST_CONFIG, "[eval] scenario = %s (%s) and [eval] stages = '%s' (%s) are "
                       "both set: scenario is a shorthand for a stages list; keep one",
                       eval_scenario_name(p->scenario), scen_where, p->stages, sw);
    }
    EvalParams q = *p;
    q.scenario = EVAL_STAGES;
    EvalPlan mine, theirs;
    Status local;
    st_clear(&local);
    if (eval_plan_make(&q, dp, &mine, &local))
        return st_fail(st, ST_CONFIG, "%s: %s", sw, local.msg);
    /* a scenario's plan is written as that scenario: one run identity */
    for (int sc = EVAL_WATER2LAND; sc < EVAL_STAGES; sc++) {
        q.scenario = sc;
        if (eval_plan_make(&q, dp, &theirs, &local) == 0 && same_plan(&mine, &theirs)) {
            p->scenario = sc;
            p->stages[0] = '\0';
            return 0;
        }
    }
    p->scenario = EVAL_STAGES;
    eval_plan_text(&mine, p->stages, sizeof p->stages);
    return 0;
}

static int plan_check(const EvalPlan *plan, Status *st)
{
    int ok = plan->n_stages >= 1 && plan->n_stages <= EVAL_MAX_STAGES && plan->life_steps >= 0;
    for (int k = 0; ok && k < plan->n_stages; k++) {
        const EvalStage *g = &plan->stage[k];
        ok = g->dev_steps >= 0 && g->slot >= 0 && g->slot < EVAL_MAX_STAGES && g->runs >= 1 &&
             g->runs <= EVAL_MAX_RUNS && g->nudge >= 0.0 && g->agree >= 0.0 &&
             g->step_spread >= 0.0 && g->step_spread < 1.0 &&
             (g->scene == EVAL_NO_SCENE || g->scene == SIM_SCENE_WATER ||
              sim_scene_has_ground((SimScene)g->scene));
    }
    return ok ? 0 : st_fail(st, ST_INVALID, "eval: a plan of %d stages out of range", plan->n_stages);
}

/* Moves every node of s->world by up to +-eps, uniform from stream
 * (seed, step, run): step is the development step the stage's body was
 * taken at, so a stage's nudges are the same whatever else the life
 * scores (a land specialist at 1200 steps and water2land's adult, or a
 * stage of a longer cycle with grow stages around it). */
static void nudge_world(const EvalSetup *s, double eps, uint64_t seed, int step, int run)
{
    Rng r;
    rng_stream(&r, seed, (uint64_t)step, (uint64_t)run, RNG_PURPOSE_EVAL);
    for (int i = 0; i < s->world->n_nodes; i++) {
        s->world->px[i] += rng_range(&r, -eps, eps);
        s->world->py[i] += rng_range(&r, -eps, eps);
    }
}

/* One run of the body in s->mesh (run 0: the world eval_build_body just
 * filled) in the stage's scene: its distance (0 when flagged), flags
 * ORed into rec. */
static int scene_run(const EvalSetup *s, const EvalStage *g, int run, EvalStageRecord *rec,
                     double *dist, Status *st)
{
    int rc = run > 0 ? body_fill_world(s->mesh, s->sim, s->world, st) : 0;
    if (rc)
        return rc;
    if (s->nudge > 0.0) /* bench convergence's perturbation test */
        nudge_world(s, s->nudge, s->nudge_seed, rec->step, run);
    if (run > 0 && g->nudge > 0.0)
        nudge_world(s, g->nudge, s->run_seed, rec->step, run);
    SimParams spread; /* run r's step: [eval] land_step_spread */
    const SimParams *sim = s->sim;
    if (run > 0 && g->step_spread > 0.0) {
        spread = *s->sim;
        spread.dt_scale *= 1.0 - g->step_spread * run / (g->runs - 1);
        sim = &spread;
    }
    SimRunResult rr;
    double t0 = clock_thread_cpu_s();
    rc = sim_run_locomotion(s->world, (SimScene)g->scene, sim, NULL, &rr, st);
    s->times->scene[g->slot] += clock_thread_cpu_s() - t0;
    if (rc)
        return rc;
    if (run == 0)
        rec->run = rr;
    rec->sim_seconds += rr.sim_seconds;
    if (rr.flags & SIM_FLAG_INVALID_BODY)
        rec->flags |= g->invalid_flag;
    rec->flags |= rr.flags & (EVAL_FLAG_NONFINITE | EVAL_FLAG_STRAIN);
    *dist = 0.0;
    if (rr.flags)
        return 0;
    if (!isfinite(rr.distance)) {
        rec->flags |= EVAL_FLAG_NONFINITE;
        return 0;
    }
    *dist = rr.distance;
    return 0;
}

static int score_runs(const EvalSetup *s, const EvalStage *g, EvalStageRecord *rec, Status *st);

/* The j-th smallest (0-based) of n values lies in [y[j - (n - k)], y[j]]
 * of any k of them sorted (y); out of range: unbounded (+-HUGE_VAL). */
static double order_low(const double *y, int k, int n, int j)
{
    int i = j - (n - k);
    return i >= 0 ? y[i] : -HUGE_VAL;
}

static double order_high(const double *y, int k, int j)
{
    return j < k ? y[j] : HUGE_VAL;
}

int eval_runs_median(const double *d, int k, int n, double agree, double *out)
{
    double y[EVAL_MAX_RUNS];
    memcpy(y, d, (size_t)k * sizeof *y);
    if (k == n) {
        *out = k == 1 ? y[0] : stats_median(y, k);
        return 1;
    }
    if (!(agree > 0.0) || k < 2)
        return 0;
    /* insertion sort: k <= EVAL_MAX_RUNS */
    for (int i = 1; i < k; i++)
        for (int j = i; j > 0 && y[j - 1] > y[j]; j--) {
            double t = y[j];
            y[j] = y[j - 1];
            y[j - 1] = t;
        }
    int a = (n - 1) / 2, b = n / 2; /* the median is the mean of the a-th and b-th smallest */
    double lo = 0.5 * (order_low(y, k, n, a) + order_low(y, k, n, b));
    double hi = 0.5 * (order_high(y, k, a) + order_high(y, k, b));
    if (!isfinite(lo) || !isfinite(hi) || hi - lo > agree * fmax(fabs(lo), fabs(hi)))
        return 0;
    *out = 0.5 * (lo + hi);
    return 1;
}

/* A run's distance is never NaN (scene_run flags a non-finite one and
 * scores it 0), so fmin / fmax see numbers only. */
int eval_runs_min(const double *d, int k, int n, double agree, double *out)
{
    double lo = d[0], hi = d[0];
    for (int i = 1; i < k; i++) {
        lo = fmin(lo, d[i]);
        hi = fmax(hi, d[i]);
    }
    if (k < n && (!(agree > 0.0) || k < 2 || hi - lo > agree * fmax(fabs(lo), fabs(hi))))
        return 0;
    *out = lo;
    return 1;
}

int eval_runs_score(const EvalStage *g, const double *d, int k, double agree, double *out)
{
    return g->statistic == EVAL_LAND_MIN ? eval_runs_min(d, k, g->runs, agree, out)
                                         : eval_runs_median(d, k, g->runs, agree, out);
}

/* The stage's scene on the embryo's current state: body, runs, distance.
 * Returns 0, or a StatusCode for a programming error. */
static int stage_scene(const EvalSetup *s, Net *net, const EvalStage *g, EvalStageRecord *rec,
                       Status *st /* not NULL */)
{
    if (dev_nonfinite(s->embryo)) {
        rec->body = EVAL_BODY_NONFINITE;
        rec->flags |= EVAL_FLAG_NONFINITE | g->invalid_flag;
        return 0;
    }
    double t0 = clock_thread_cpu_s();
    int rc = eval_build_body(s, net, st);
    s->times->body += clock_thread_cpu_s() - t0;
    if (rc)
        return rc;
    if (!s->mesh->valid) {
        rec->body = EVAL_BODY_INVALID;
        rec->flags |= g->invalid_flag;
        return 0;
    }
    return score_runs(s, g, rec, st);
}

/* The runs of a stage on the body in s->mesh (s->world filled from it):
 * rec's body, masses, flags, each run's distance, the score and simulated time. */
static int score_runs(const EvalSetup *s, const EvalStage *g, EvalStageRecord *rec, Status *st)
{
    rec->body = EVAL_BODY_RUN;
    rec->masses = s->mesh->n_nodes;
    double *d = rec->run_distance;
    for (int r = 0; r < g->runs; r++) {
        int rc = scene_run(s, g, r, rec, &d[r], st);
        if (rc)
            return rc;
        rec->runs = r + 1;
        /* once a run is flagged, all the runs are made, as without land_agree */
        if (eval_runs_score(g, d, r + 1, rec->flags ? 0.0 : g->agree, &rec->distance))
            return 0;
    }
    return 0;
}

int eval_score_mesh(const EvalSetup *s, const EvalStage *g, EvalStageRecord *rec, Status *st)
{
    memset(rec, 0, sizeof *rec);
    if (!s->mesh->valid) {
        rec->body = EVAL_BODY_INVALID;
        rec->flags |= g->invalid_flag;
        return 0;
    }
    int rc = body_fill_world(s->mesh, s->sim, s->world, st);
    return rc ? rc : score_runs(s, g, rec, st);
}

/* Development up to step `until`, stopping at the observer's steps on the
 * way (frames: the index of the next one). A non-finite embryo stops
 * stepping (dev_run does not advance it): development ends there. */
static int develop_to(const EvalSetup *s, Net *net, int until, const EvalObserver *obs, int *frame,
                      Status *st)
{
    int n_obs = obs && obs->dev_frame ? obs->n_dev_steps : 0;
    for (;;) {
        int now = dev_step(s->embryo);
        while (*frame < n_obs && obs->dev_steps[*frame] == now) {
            int rc = obs->dev_frame(obs->user, s->embryo, now, st);
            if (rc)
                return rc;
            (*frame)++;
        }
        if (now >= until)
            return 0;
        int next = *frame < n_obs && obs->dev_steps[*frame] < until ? obs->dev_steps[*frame] : until;
        double t0 = clock_thread_cpu_s();
        int rc = dev_run(s->embryo, net, next - now, st);
        s->times->develop += clock_thread_cpu_s() - t0;
        if (rc)
            return st->code ? st->code : ST_INVALID;
        if (dev_step(s->embryo) != next)
            return 0;
    }
}

/* The geometric mean of n distances: the paper's sqrt(dL dA) for two,
 * bit for bit. */
static double geometric_mean(const double *d, int n)
{
    if (n == 1)
        return d[0];
    if (n == 2)
        return sqrt(d[0] * d[1]);
    double prod = 1.0;
    for (int k = 0; k < n; k++)
        prod *= d[k];
    return n == 3 ? cbrt(prod) : pow(prod, 1.0 / n);
}

/* Result of the stage records, as eval.h's plan says. */
static void summarize(const EvalSetup *s, const EvalPlan *plan, const EvalStageRecord *rec,
                      EvalResult *out)
{
    const EvalStageRecord *first = &rec[0], *last = &rec[plan->n_stages - 1];
    double d[EVAL_MAX_STAGES] = {0.0};
    int32_t masses[EVAL_MAX_STAGES] = {0};
    int n_slots = 0;
    unsigned flags = 0;
    double sim_s = 0.0;
    for (int k = 0; k < plan->n_stages; k++) {
        const EvalStage *g = &plan->stage[k];
        flags |= rec[k].flags;
        sim_s += rec[k].sim_seconds;
        if (g->scene != EVAL_NO_SCENE) {
            d[g->slot] = rec[k].distance;
            masses[g->slot] = rec[k].masses;
            n_slots = g->slot + 1 > n_slots ? g->slot + 1 : n_slots;
        }
    }
    if (plan->specialist) { /* its one distance is the larva's and the adult's */
        if (flags & EVAL_FLAG_INVALID_LARVA)
            flags |= EVAL_FLAG_INVALID_ADULT;
        d[1] = d[0];
        masses[1] = masses[0];
        n_slots = 2;
    }
    out->n_stages = plan->n_stages;
    for (int k = 0; k < plan->n_stages; k++) {
        const EvalStageRecord *r = &rec[k];
        out->stage_distance[k] = r->distance;
        out->stage_cells[k] = r->cells;
        out->stage_added[k] = r->created - (k ? rec[k - 1].created : 1);
        out->stage_removed[k] = r->died - (k ? rec[k - 1].died : 0);
        out->stage_masses[k] = r->masses;
        out->stage_flags[k] = r->flags;
        int moved = r->body == EVAL_BODY_RUN && !r->run.flags;
        out->stage_dx[k] = moved ? r->run.dx : 0.0;
        out->stage_dy[k] = moved ? r->run.dy : 0.0;
        out->stage_contact_gap[k] = r->body == EVAL_BODY_RUN ? r->run.contact_gap : 1.0;
    }
    out->cells_larva = first->cells;
    out->cells_adult = last->cells;
    out->cells_added = last->created - first->created;
    out->cells_removed = last->died - first->died;
    out->cells_created = last->created;
    out->size_ratio = first->cells > 0 ? (double)last->cells / (double)first->cells : 0.0;
    out->masses_larva = masses[0];
    out->masses_adult = n_slots ? masses[n_slots - 1] : 0;
    out->sim_seconds = sim_s;
    out->d1 = d[0];
    out->d2 = n_slots ? d[n_slots - 1] : 0.0;
    double f = n_slots ? geometric_mean(d, n_slots) : 0.0;
    if (last->created > s->dev->max_cells_created) {
        flags |= EVAL_FLAG_CELL_LIMIT;
        f *= s->dev->cell_limit_penalty;
    }
    if (flags & (EVAL_FLAG_NONFINITE | EVAL_FLAG_STRAIN) || !isfinite(f))
        f = 0.0;
    out->fitness = f;
    out->flags = flags;
}

/* The stages in order: develop, count, score, watch, restore. */
static int run_plan(const EvalSetup *s, const EvalPlan *plan, const EvalObserver *obs, Net *net,
                    EvalStageRecord *rec, Status *st)
{
    int frame = 0, rc = 0, until = 0;
    for (int k = 0; k < plan->n_stages && !rc; k++) {
        const EvalStage *g = &plan->stage[k];
        until += g->dev_steps;
        if ((rc = develop_to(s, net, until, obs, &frame, st)))
            break;
        EvalStageRecord *r = &rec[k];
        r->step = dev_step(s->embryo);
        r->cells = dev_n_cells(s->embryo);
        r->created = dev_cells_created(s->embryo);
        r->died = dev_cells_died(s->embryo);
        if (g->scene == EVAL_NO_SCENE)
            continue;
        int resume = k + 1 < plan->n_stages;
        if (resume)
            dev_save(s->embryo, s->saved);
        rc = stage_scene(s, net, g, r, st);
        if (!rc && obs && obs->stage_done)
            rc = obs->stage_done(obs->user, s, net, k, g, r, st);
        /* development resumes from the exact state of the stage's end */
        if (resume)
            dev_restore(s->embryo, s->saved);
    }
    return rc;
}

int eval_genome(const EvalSetup *s, const Genome *g, int32_t generation, EvalResult *out,
                Status *st)
{
    EvalPlan plan;
    Status local;
    int rc = eval_plan_make(s->eval, s->dev, &plan, st ? st : &local);
    return rc ? rc : eval_genome_plan(s, &plan, NULL, g, generation, out, st);
}

int eval_genome_plan(const EvalSetup *s, const EvalPlan *plan, const EvalObserver *obs,
                     const Genome *g, int32_t generation, EvalResult *out, Status *st)
{
    double t_start = clock_thread_cpu_s();
    Status local;
    if (!st)
        st = &local;
    st_clear(st);
    memset(out, 0, sizeof *out);
    out->genome_id = g->id;
    out->generation = generation;
    if (g->n_inputs != DEV_N_INPUTS || g->n_outputs != DEV_N_OUTPUTS)
        return st_fail(st, ST_INVALID,
                       "eval: genome %lld has %d inputs and %d outputs, expected %d and %d",
                       (long long)g->id, (int)g->n_inputs, (int)g->n_outputs, DEV_N_INPUTS,
                       DEV_N_OUTPUTS);
    int rc = plan_check(plan, st);
    if (rc)
        return rc;
    out->n_stages = plan->n_stages;
    Net net;
    memset(&net, 0, sizeof net);
    Status nst;
    st_clear(&nst);
    int net_rc = net_build(&net, g, s->dev->sigmoid_slope, s->dev->max_cells, &nst);
    if (obs && obs->start && (rc = obs->start(obs->user, plan, net_rc, nst.msg, st))) {
        net_free(&net);
        return rc;
    }
    if (net_rc == ST_NOMEM) {
        net_free(&net);
        return st_fail(st, ST_NOMEM, "eval: genome %lld: %s", (long long)g->id, nst.msg);
    }
    if (net_rc) { /* genome-driven: a cycle, a dangling link */
        net_free(&net);
        out->flags = EVAL_FLAG_INVALID_LARVA | EVAL_FLAG_INVALID_ADULT;
        for (int k = 0; k < plan->n_stages; k++)
            out->stage_flags[k] = plan->stage[k].invalid_flag;
        out->cpu_seconds = clock_thread_cpu_s() - t_start;
        s->times->total += out->cpu_seconds;
        s->times->n_eval++;
        return 0;
    }
    dev_set_timing(s->embryo, s->dev_timing);
    dev_set_life_steps(s->embryo, plan->life_steps);
    dev_reset(s->embryo);
    EvalStageRecord rec[EVAL_MAX_STAGES];
    memset(rec, 0, sizeof rec);
    rc = run_plan(s, plan, obs, &net, rec, st);
    if (!rc)
        summarize(s, plan, rec, out);
    {
        /* since dev_reset, this evaluation (save/restore keeps the counters) */
        DevTimes dt = dev_times(s->embryo);
        if (s->dev_timing)
            s->times->triangulate += dt.triangulate;
        s->times->n_triangulations += dt.n_triangulations;
    }
    net_free(&net);
    out->cpu_seconds = clock_thread_cpu_s() - t_start;
    s->times->total += out->cpu_seconds;
    s->times->n_eval++;
    return rc;
}
