#include "eval.h"

#include "common/clock.h"
#include "common/stats.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define F(x) offsetof(EvalParams, x)
const CfgKey eval_cfg_keys[] = {
    {"scenario", CFG_ENUM, "", "water2land", 0, 0, "water2land|land2water|water|land",
     F(scenario), 0,
     "environments of the two stages: larva then adult (water2land, land2water), or a one-stage "
     "specialist (water, land). paper: both orders evolved; specialists were the comparison"},
    {"specialist_stage", CFG_ENUM, "", "adult", 0, 0, "adult|larva", F(specialist_stage), 0,
     "development length of a specialist: adult = dev.larva_steps + dev.adult_steps, larva = "
     "dev.larva_steps. paper: not stated; adult gives a specialist the growth time of the "
     "metamorph's adult"},
    {"land_runs", CFG_INT, "", "1", 1, 15, NULL, F(land_runs), 0,
     "a land stage's distance is the median of this many runs of the same body: the first as "
     "developed, the others with every node moved by up to land_nudge (fixed streams of the run "
     "seed). Land gaits can be chaotic, and selection keeps the lucky trajectory of a chaotic "
     "gait; the median scores the gait, not the luck (README physics, bench convergence). paper: "
     "not stated (one run)"},
    {"land_nudge", CFG_DOUBLE, "L", "1e-3", 0, 0.1, NULL, F(land_nudge), 0,
     "the nudge of land_runs' extra runs: a thousandth of a cell, far below anything the body "
     "does, about the size of the trajectory's own step error. paper: not stated"},
};
#undef F
const int eval_cfg_n_keys = (int)(sizeof eval_cfg_keys / sizeof eval_cfg_keys[0]);

void eval_params_default(EvalParams *p)
{
    p->scenario = EVAL_WATER2LAND;
    p->specialist_stage = EVAL_STAGE_ADULT;
    p->land_runs = 1;
    p->land_nudge = 1e-3;
}

const char *eval_scenario_name(int scenario)
{
    static const char *names[] = {"water2land", "land2water", "water", "land"};
    return scenario >= 0 && scenario < 4 ? names[scenario] : "?";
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
    int land = g->scene == SIM_SCENE_LAND; /* land: the median of [eval] land_runs nudged runs */
    g->runs = land ? p->land_runs : 1;
    g->nudge = land && p->land_runs > 1 ? p->land_nudge : 0.0;
}

int eval_plan_make(const EvalParams *p, const DevParams *dp, EvalPlan *plan, Status *st)
{
    memset(plan, 0, sizeof *plan);
    int L = dp->larva_steps, A = dp->adult_steps;
    const unsigned LARVA = EVAL_FLAG_INVALID_LARVA, ADULT = EVAL_FLAG_INVALID_ADULT;
    EvalStage none = {L, EVAL_NO_SCENE, 0, 0, 1, 0.0};
    switch (p->scenario) {
    case EVAL_WATER2LAND:
    case EVAL_LAND2WATER: {
        int w2l = p->scenario == EVAL_WATER2LAND;
        plan->n_stages = 2;
        plan->stage[0] = (EvalStage){L, w2l ? SIM_SCENE_WATER : SIM_SCENE_LAND, 0, LARVA, 1, 0.0};
        plan->stage[1] = (EvalStage){A, w2l ? SIM_SCENE_LAND : SIM_SCENE_WATER, 1, ADULT, 1, 0.0};
        break;
    }
    case EVAL_WATER:
    case EVAL_LAND: {
        int scene = p->scenario == EVAL_WATER ? SIM_SCENE_WATER : SIM_SCENE_LAND;
        plan->specialist = 1;
        if (p->specialist_stage == EVAL_STAGE_LARVA) {
            plan->n_stages = 1;
            plan->stage[0] = (EvalStage){L, scene, 0, LARVA, 1, 0.0};
        } else { /* the larva is counted, not scored; the adult scored as both */
            plan->n_stages = 2;
            plan->stage[0] = none;
            plan->stage[1] = (EvalStage){A, scene, 0, LARVA | ADULT, 1, 0.0};
        }
        break;
    }
    default:
        return st_fail(st, ST_INVALID, "eval: scenario %d unknown", p->scenario);
    }
    for (int k = 0; k < plan->n_stages; k++)
        eval_stage_runs(p, &plan->stage[k]);
    return 0;
}

static int plan_check(const EvalPlan *plan, Status *st)
{
    int ok = plan->n_stages >= 1 && plan->n_stages <= EVAL_MAX_STAGES;
    for (int k = 0; ok && k < plan->n_stages; k++) {
        const EvalStage *g = &plan->stage[k];
        ok = g->dev_steps >= 0 && g->slot >= 0 && g->slot <= 1 && g->runs >= 1 &&
             g->runs <= EVAL_MAX_RUNS && g->nudge >= 0.0 &&
             (g->scene == EVAL_NO_SCENE || g->scene == SIM_SCENE_WATER || g->scene == SIM_SCENE_LAND);
    }
    return ok ? 0 : st_fail(st, ST_INVALID, "eval: a plan of %d stages out of range", plan->n_stages);
}

/* Moves every node of s->world by up to +-eps, uniform from stream
 * (seed, slot, run). */
static void nudge_world(const EvalSetup *s, double eps, uint64_t seed, int slot, int run)
{
    Rng r;
    rng_stream(&r, seed, (uint64_t)slot, (uint64_t)run, RNG_PURPOSE_EVAL);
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
        nudge_world(s, s->nudge, s->nudge_seed, g->slot, run);
    if (run > 0 && g->nudge > 0.0)
        nudge_world(s, g->nudge, s->run_seed, g->slot, run);
    SimRunResult rr;
    double t0 = clock_thread_cpu_s();
    rc = sim_run_locomotion(s->world, (SimScene)g->scene, s->sim, NULL, &rr, st);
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
 * rec's body, masses, flags, median distance and simulated time. */
static int score_runs(const EvalSetup *s, const EvalStage *g, EvalStageRecord *rec, Status *st)
{
    rec->body = EVAL_BODY_RUN;
    rec->masses = s->mesh->n_nodes;
    double d[EVAL_MAX_RUNS];
    int rc = 0;
    for (int r = 0; r < g->runs && !rc; r++)
        rc = scene_run(s, g, r, rec, &d[r], st);
    if (!rc)
        rec->distance = g->runs == 1 ? d[0] : stats_median(d, g->runs);
    return rc;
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

/* Result of the stage records, as eval.h's plan says. */
static void summarize(const EvalSetup *s, const EvalPlan *plan, const EvalStageRecord *rec,
                      EvalResult *out)
{
    const EvalStageRecord *first = &rec[0], *last = &rec[plan->n_stages - 1];
    double d[2] = {0.0, 0.0};
    int32_t masses[2] = {0, 0};
    unsigned flags = 0;
    double sim_s = 0.0;
    for (int k = 0; k < plan->n_stages; k++) {
        const EvalStage *g = &plan->stage[k];
        flags |= rec[k].flags;
        sim_s += rec[k].sim_seconds;
        if (g->scene != EVAL_NO_SCENE) {
            d[g->slot] = rec[k].distance;
            masses[g->slot] = rec[k].masses;
        }
    }
    if (plan->specialist) {
        if (flags & EVAL_FLAG_INVALID_LARVA)
            flags |= EVAL_FLAG_INVALID_ADULT;
        d[1] = d[0];
        masses[1] = masses[0];
    }
    out->cells_larva = first->cells;
    out->cells_adult = last->cells;
    out->cells_added = last->created - first->created;
    out->cells_removed = last->died - first->died;
    out->cells_created = last->created;
    out->size_ratio = first->cells > 0 ? (double)last->cells / (double)first->cells : 0.0;
    out->masses_larva = masses[0];
    out->masses_adult = masses[1];
    out->sim_seconds = sim_s;
    out->d1 = d[0];
    out->d2 = d[1];
    double f = sqrt(d[0] * d[1]);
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
        out->cpu_seconds = clock_thread_cpu_s() - t_start;
        s->times->total += out->cpu_seconds;
        s->times->n_eval++;
        return 0;
    }
    dev_set_timing(s->embryo, s->dev_timing);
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
