/* SPDX-License-Identifier: GPL-3.0-or-later */
/* eval.h - the whole life of one genome (the
 * paper's "Evolution of metamorphic animats"), run as a plan of stages
 * (EvalPlan below) that an observer may watch (render/ is one):
 *
 *   develop dev.larva_steps -> save -> body -> scene 1 -> d1
 *   restore -> develop dev.adult_steps more -> body -> scene 2 -> d2
 *   f = sqrt(d1 d2), x dev.cell_limit_penalty when more than
 *   dev.max_cells_created cells were ever created.
 *
 * The life cycle is [eval] stages, 1 to EVAL_MAX_STAGES stages SCENE:STEPS
 * (the environment and the development steps before it): water:600,
 * land:600 is the paper's water2land, water:600, land:600, water:600 a
 * return, land:1200 a specialist; a stage `grow:N` develops N steps and
 * is counted, not scored. Development resumes from the exact saved state
 * before each stage (the paper's two, generalised); fitness is the
 * geometric mean of the scored stages' distances (sqrt(d1 d2) for two),
 * x penalty.
 *
 * [eval] scenario is the shorthand for the paper's plans: water2land
 * (scene 1 water, scene 2 land), land2water, and the one-stage
 * specialists water and land (the paper's comparison baseline): develop
 * for [eval] specialist_stage's length (adult: larva_steps + adult_steps,
 * larva: larva_steps), one scene, d1 = d2 = its distance, f = that
 * distance (x penalty). Setting both scenario and stages is an error;
 * eval_params_resolve writes a stages list that is a scenario's plan as
 * that scenario (so the two spellings are one run identity), any other
 * as scenario = stages.
 *
 * Bodies: cells have diameter 1 L (sim's length unit), so the soft body
 * takes the centres as they are; the link rule is dev.link_factor
 * diameters, as in development; periods and phases come from the
 * cells' DEV_OUT_PERIOD / DEV_OUT_PHASE outputs (signed, -1..1) mapped to
 * [0, 1] and then through sim's ranges.
 *
 * Flags (common/result.h): an invalid body (fewer than 3 cells, collinear,
 * no short triangle) sets INVALID_LARVA (the first scored stage) /
 * INVALID_ADULT (the last) / INVALID_STAGE (one between) and that
 * distance 0; a non-finite embryo or simulation sets NONFINITE, a
 * strained spring STRAIN, both making the fitness 0; a genome whose
 * network cannot be built (a cycle, a link naming a missing node) sets
 * both INVALID flags. None of these is an error.
 *
 * No randomness is used: development and locomotion are deterministic, so
 * the same genome gives the same bits whatever the rank or the order
 * (should a stochastic term be added, it must draw from
 * rng_stream(run_seed, generation, genome id, RNG_PURPOSE_EVAL)).
 *
 * Work space: every array is allocated once by eval_setup_create; one
 * evaluation allocates only inside net_build (the GRN of the genome). An
 * EvalSetup is used by one thread at a time. */
#ifndef MM_EVAL_H
#define MM_EVAL_H

#include <stdint.h>

#include "common/config.h"
#include "common/genome.h"
#include "common/net.h"
#include "common/result.h"
#include "common/status.h"
#include "worker/body/body.h"
#include "worker/develop/dev.h"
#include "worker/sim/sim.h"

typedef enum EvalScenario {
    EVAL_WATER2LAND = 0,
    EVAL_LAND2WATER = 1,
    EVAL_WATER = 2, /* specialist */
    EVAL_LAND = 3,  /* specialist */
    EVAL_STAGES = 4 /* the plan is [eval] stages */
} EvalScenario;

#define EVAL_MAX_STAGES RESULT_MAX_STAGES
#define EVAL_MAX_STAGE_STEPS 10000000 /* development steps of one stage */

typedef enum EvalSpecialistStage { EVAL_STAGE_ADULT = 0, EVAL_STAGE_LARVA = 1 } EvalSpecialistStage;

/* How a land stage's runs make its distance ([eval] land_statistic). */
typedef enum EvalLandStatistic { EVAL_LAND_MEDIAN = 0, EVAL_LAND_MIN = 1 } EvalLandStatistic;

/* The [eval] section. */
typedef struct EvalParams {
    int scenario;         /* EvalScenario */
    int specialist_stage; /* EvalSpecialistStage */
    int land_runs;        /* a land stage's distance: from this many runs (land_statistic;
                             land_agree may stop them early) */
    double land_nudge;    /* L: runs 1.. of a land stage move every node by up to this */
    double land_agree;    /* stop a land stage's runs once they agree within this (relative;
                             median: once the median is known within it); 0: all runs */
    int land_statistic;   /* EvalLandStatistic: the median of the runs, or the smallest */
    double land_step_spread; /* run r of land_runs > 1 at the step x (1 - spread r / (runs - 1)) */
    char stages[CFG_STRING_MAX]; /* the life cycle "SCENE:STEPS, ..." ("": scenario's) */
} EvalParams;

extern const CfgKey eval_cfg_keys[];
extern const int eval_cfg_n_keys;

/* The table's defaults. Cannot fail. */
void eval_params_default(EvalParams *p);
/* "water2land", "land2water", "water", "land", "stages"; "?" otherwise. */
const char *eval_scenario_name(int scenario);

/* One stage of an [eval] stages list: a SimScene or EVAL_NO_SCENE
 * ("grow"), and the development steps before it. */
typedef struct EvalStageSpec {
    int scene;
    int dev_steps;
} EvalStageSpec;

/* A stage's environment name: sim_scene_name, "grow" for EVAL_NO_SCENE;
 * "?" otherwise. */
const char *eval_stage_scene_name(int scene);
/* Parses a stages list, "SCENE:STEPS, ..." (1..EVAL_MAX_STAGES items,
 * SCENE water, land, uphill, shore or grow, STEPS 0..EVAL_MAX_STAGE_STEPS, at least one
 * stage scored), into spec[0..*n). 0, or -1 with the reason in why
 * ("stage 2 'lnd:600': unknown environment 'lnd' (expected ...)"). */
int eval_stages_parse(const char *text, EvalStageSpec *spec, int *n, char *why, size_t nwhy);
/* The canonical text of n stages, "water:600, land:600", into buf
 * (truncated to size). Cannot fail. */
void eval_stages_format(const EvalStageSpec *spec, int n, char *buf, size_t size);

/* After a config is loaded: scen_where / stages_where say where [eval]
 * scenario / stages were set ("configs/x.ini", "--set"; NULL: their
 * defaults). Both set (scenario other than `stages`, stages not empty)
 * is ST_CONFIG "WHERE: [eval] scenario = X and [eval] stages = 'Y' are
 * both set: ..."; so are a stages list eval_stages_parse refuses and
 * scenario = stages without a list. Then a list whose plan is a
 * scenario's (with dp's stage lengths and p's specialist_stage) becomes
 * that scenario with stages "", any other scenario = stages with the
 * list in canonical form; without a list p is unchanged. 0 or ST_CONFIG
 * (p unchanged). */
int eval_params_resolve(EvalParams *p, const DevParams *dp, const char *scen_where,
                        const char *stages_where, Status *st);

/* Time split of the evaluations run on a setup since it was created or
 * eval_times_reset, in seconds of this thread's CPU time (robust to a
 * loaded machine). Development includes its triangulations; their count
 * is n_triangulations, and `triangulate` is development's own (wall-clock)
 * measure of them when dev_timing is on. */
typedef struct EvalTimes {
    double develop, triangulate, body, scene[EVAL_MAX_STAGES], total; /* scene[slot] */
    int64_t n_eval, n_triangulations;
} EvalTimes;

typedef struct EvalSetup {
    /* parameters, borrowed: must outlive the setup */
    const DevParams *dev;
    const SimParams *sim;
    const BodyParams *body;
    const EvalParams *eval;
    uint64_t run_seed;
    /* work space, owned */
    DevEmbryo *embryo;
    DevState *saved;
    DevCell *cells;
    double *bx, *by, *bu_period, *bu_phase;
    BodyWork *body_work;
    BodyMesh *mesh;
    SimWorld *world;
    EvalTimes *times;
    int dev_timing; /* 1: ask development for its own split (costs clock reads per step) */
    /* perturbation test (bench convergence): when nudge > 0, every soft body's
       node positions are moved by up to +-nudge L (uniform, from
       rng_stream(nudge_seed, stage, 0, RNG_PURPOSE_EVAL)) before its scene
       runs; 0 in evaluations proper */
    double nudge;
    uint64_t nudge_seed;
} EvalSetup;

/* Allocates the work space for these parameters (dev->max_cells cells,
 * at most BODY_MAX_NODES). Returns NULL with st set (ST_INVALID: max_cells
 * above BODY_MAX_NODES or bad dev params; ST_NOMEM). */
EvalSetup *eval_setup_create(const DevParams *dev, const SimParams *sim, const BodyParams *body,
                             const EvalParams *eval, uint64_t run_seed, Status *st);
/* Releases it. Accepts NULL. */
void eval_setup_destroy(EvalSetup *s);
/* Zeroes the time split. */
void eval_times_reset(EvalSetup *s);

/* The soft body of s->embryo's current state (cells read with dev_cells
 * and net, which must be g's network): fills s->cells (dev_n_cells of
 * them), s->mesh and s->world (emptied when the mesh is invalid; check
 * s->mesh->valid). The one path from embryo to body, for the evaluator
 * and the renderer alike. Returns 0, or a StatusCode for a programming
 * error (Delaunay failure, a world too small). Does not touch the embryo. */
int eval_build_body(const EvalSetup *s, Net *net, Status *st);

/* ---- the plan of a life ------------------------------------------------
 * A life is a list of stages run in order on one embryo. Stage k:
 * development runs dev_steps more steps (from where stage k - 1 left it);
 * the cells are counted (EvalStageRecord); then, unless scene is
 * EVAL_NO_SCENE, the body of that moment is built and run in the scene
 * `runs` times and its distance (their smallest or median) fills result
 * slot `slot` (the scored stages numbered 0, 1, ... in order); when a
 * stage follows, development resumes from the exact state before the
 * body was built (the paper's dev_save / dev_restore). The result's
 * larva numbers are stage 0's census and slot 0's distance and masses,
 * its adult numbers the last stage's census and the last slot's, its
 * stage_* arrays every stage's own (EvalResult: distance, cells, cells
 * added and removed during the stage's development, masses, flags); fitness
 * = the geometric mean of the slots' distances (a specialist's one slot
 * counts as both larva and adult: sqrt(d1 d1)), x penalty.
 *
 * eval_plan_make maps [eval] scenario to it:
 *   water2land  {L, water, slot 0}, {A, land, slot 1}   (L = dev.larva_steps,
 *   land2water  {L, land, slot 0}, {A, water, slot 1}    A = dev.adult_steps)
 *   water|land, specialist_stage = adult   {L, none}, {A, scene, slot 0}
 *   water|land, specialist_stage = larva   {L, scene, slot 0}
 *   stages      one stage per item, in order (grow: none)
 * and the GRN's time input runs over life_steps: L + A for a scenario
 * (also the larva specialist's), the stages' total for a list. */

#define EVAL_NO_SCENE (-1)
#define EVAL_MAX_RUNS 15

typedef struct EvalStage {
    int dev_steps;         /* development steps before the scene, >= 0 */
    int scene;             /* SimScene, or EVAL_NO_SCENE (a census only) */
    int slot;              /* result slot of the distance: 0..EVAL_MAX_STAGES - 1 */
    unsigned invalid_flag; /* EVAL_FLAG_INVALID_* ORed in when no body or run is valid */
    int runs;              /* scene runs, 1..EVAL_MAX_RUNS; distance = eval_runs_score's
                              (the smallest or the median; `agree` may stop them early) */
    double nudge;          /* L: runs 1.. move every node by up to +-nudge (uniform, from
                              rng_stream(run_seed, slot, run, RNG_PURPOSE_EVAL)) before
                              the scene; run 0 is never moved by it */
    double agree;          /* stop once the runs so far pin the median of `runs` to an
                              interval of at most agree x its larger end; the distance is
                              then the interval's middle (eval_runs_median); 0: all runs.
                              EVAL_LAND_MIN: stop once all the runs made (>= 2) agree to
                              agree x the largest (eval_runs_min) */
    int statistic;         /* EvalLandStatistic */
    double step_spread;    /* run r (of runs > 1) at [sim] dt_scale x (1 - step_spread r /
                              (runs - 1)): the last at (1 - step_spread) of run 0's step;
                              0: every run at the run's step */
} EvalStage;

typedef struct EvalPlan {
    int n_stages; /* 1..EVAL_MAX_STAGES */
    EvalStage stage[EVAL_MAX_STAGES];
    int specialist; /* one scene: d2 = d1, masses_adult = masses_larva */
    int life_steps; /* the GRN time input's span (dev_set_life_steps); 0: larva + adult steps */
} EvalPlan;

/* What stage k left behind, for the result and for an observer. */
typedef enum EvalBody {
    EVAL_BODY_NONE = 0,     /* no scene in this stage */
    EVAL_BODY_NONFINITE,    /* the embryo went non-finite: no body built */
    EVAL_BODY_INVALID,      /* body_build refused it (s->mesh->reason says why) */
    EVAL_BODY_RUN           /* built and run (s->mesh, s->cells hold it) */
} EvalBody;

typedef struct EvalStageRecord {
    int step;            /* development step at the end of the stage's development */
    int cells;           /* live cells then */
    int created, died;   /* dev_cells_created / dev_cells_died then */
    int body;            /* EvalBody */
    int masses;          /* point masses of the body (0 when none) */
    unsigned flags;      /* EVAL_FLAG_* of the scene */
    double distance;     /* the stage's score of the runs' distances (eval_runs_score; a
                            flagged run's distance is 0) */
    double sim_seconds;  /* simulated, all runs */
    int runs;            /* scene runs made (fewer than the stage's runs when they agreed) */
    double run_distance[EVAL_MAX_RUNS]; /* each run's distance, 0..runs - 1 (0 when flagged) */
    SimRunResult run;    /* run 0's own result (unflagged distance, dx, dy, flags) */
} EvalStageRecord;

/* The plan of p's scenario and dp's stage lengths (table above). 0, or
 * ST_INVALID for an unknown scenario, ST_CONFIG for a stages list
 * eval_stages_parse refuses. */
int eval_plan_make(const EvalParams *p, const DevParams *dp, EvalPlan *plan, Status *st);
/* The plan's stages as a stages list ("water:600, land:600"; a census
 * stage is grow) into buf. Cannot fail. */
void eval_plan_text(const EvalPlan *plan, char *buf, size_t size);

/* Watches one life without changing it (Box2D's b2DebugDraw): the
 * evaluator calls it, it never re-runs development. Any callback may be
 * NULL; a nonzero return stops the evaluation with that code (its line
 * in st). */
typedef struct EvalObserver {
    void *user;
    /* after the network is built: rc 0, or the StatusCode net_build gave
       (msg: its line); a genome-driven failure is otherwise a flag */
    int (*start)(void *user, const EvalPlan *plan, int net_rc, const char *msg, Status *st);
    /* increasing development steps at which dev_frame sees the embryo
       (development is split there, which does not change its bits) */
    const int *dev_steps;
    int n_dev_steps;
    int (*dev_frame)(void *user, const DevEmbryo *e, int step, Status *st);
    /* stage k is scored: rec holds its numbers; when rec->body is
       EVAL_BODY_RUN, s->mesh and s->cells hold its body and s->world the
       body after run 0's scene (body_fill_world refills it from s->mesh
       for a run of the observer's own); the embryo is not restored yet */
    int (*stage_done)(void *user, const EvalSetup *s, Net *net, int k, const EvalStage *stage,
                      const EvalStageRecord *rec, Status *st);
} EvalObserver;

/* Evaluates g (DEV_N_INPUTS inputs, DEV_N_OUTPUTS outputs) and fills out
 * (genome_id = g->id, generation as given). Returns 0 for every genome,
 * however bad (see Flags above); nonzero only for a programming or
 * allocation error: wrong input/output counts (ST_INVALID), out of memory
 * (ST_NOMEM), a Delaunay failure, or a forced sim step refused (ST_CONFIG).
 * cpu_seconds is the evaluation's thread CPU time (on a dedicated worker
 * core this equals its wall time). */
int eval_genome(const EvalSetup *setup, const Genome *g, int32_t generation, EvalResult *out,
                Status *st);
/* The same life run by `plan` (eval_plan_make's for eval_genome) under
 * the observer obs (NULL: none); eval_genome(s, g, gen, out, st) is
 * eval_genome_plan(s, <the scenario's plan>, NULL, g, gen, out, st). With
 * or without an observer, out is the same bits. ST_INVALID also for a
 * plan out of range. */
int eval_genome_plan(const EvalSetup *setup, const EvalPlan *plan, const EvalObserver *obs,
                     const Genome *g, int32_t generation, EvalResult *out, Status *st);

/* The runs, nudge and agreement [eval] gives a stage of g->scene (a scene
 * with a ground: land_runs, nudged by land_nudge past the first, stopped by
 * land_agree; water: one run). */
void eval_stage_runs(const EvalParams *p, EvalStage *g);

/* After k of n runs with distances d[0..k-1]: 1 when they settle the
 * median of all n, with *out the distance to score; 0 when another run is
 * needed. k = n: the median (stats_median). k < n, agree > 0: the median
 * of n lies in [lo, hi], whatever the other n - k runs give (the j-th
 * smallest of n is between the (j - (n - k))-th and the j-th smallest of
 * any k of them); settled when hi - lo <= agree * max(|lo|, |hi|), and
 * *out = (lo + hi) / 2, within half that width of the median of n. d is
 * not changed. */
int eval_runs_median(const double *d, int k, int n, double agree, double *out);

/* The same for the smallest of the runs (EVAL_LAND_MIN): 1 with *out the
 * smallest of d[0..k-1] when k = n, or when k >= 2, agree > 0 and all k
 * lie within agree * max(|smallest|, |largest|) of each other (a gait
 * whose runs agree stops early; one that does not makes all n and is
 * scored by its worst); 0 when another run is needed. The other n - k
 * runs could still be smaller: this stops on agreement, it does not
 * bound the minimum of n. d is not changed. */
int eval_runs_min(const double *d, int k, int n, double agree, double *out);
/* eval_runs_median or eval_runs_min by the stage's statistic. */
int eval_runs_score(const EvalStage *g, const double *d, int k, double agree, double *out);

/* Scores the body in s->mesh (a caller's, e.g. a benchmark's; the
 * world is filled from it) in stage g's scene exactly as an evaluation
 * scores a stage: g->runs runs, the later ones nudged, eval_runs_score;
 * fills rec (body, masses, flags, distance, sim_seconds, run 0's result).
 * An invalid mesh gives EVAL_BODY_INVALID and g's invalid flag. 0, or a
 * StatusCode for a programming error (a world too small, a forced step
 * refused). */
int eval_score_mesh(const EvalSetup *s, const EvalStage *g, EvalStageRecord *rec, Status *st);

#endif
