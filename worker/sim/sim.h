/* SPDX-License-Identifier: GPL-3.0-or-later */
/* sim.h - the soft-body simulator: point masses, damped Hooke springs,
 * triangle pressure, outline edges, per-node oscillators; the water, land
 * and disc (development) scenes; three integrators; step choice from the
 * body's highest frequency; invalid-run flags (docs/physics.md).
 *
 * Units (the paper states none; see the [sim] config table):
 *   length  L  = one cell diameter (rest lengths are about 1),
 *   mass    M  = one cell (every node has mass sim.node_mass = 1),
 *   time    s  (seconds of simulated time).
 *   Forces are M L / s^2; k in M / s^2; damping in M / s.
 *
 * Ownership: a SimWorld owns every array it points to. All arrays are
 * allocated once by sim_world_create() for a fixed node capacity; nothing
 * in this module allocates after that (set, step and run functions never
 * allocate). The arrays are plain structure-of-arrays and may be read and
 * written directly by callers (worker/develop, worker/body, render),
 * between calls, as long as counts stay within capacity.
 *
 * Failure contract: functions taking a Status* return 0 or a StatusCode
 * with one line in st. Step functions cannot fail: a non-finite state or
 * a spring strained beyond sim.strain_max is reported through flags
 * (SIM_FLAG_*), never by crashing. Genome-driven values (periods, phases)
 * are clamped. */
#ifndef MM_SIM_H
#define MM_SIM_H

#include <stdint.h>

#include "common/config.h"
#include "common/result.h"
#include "common/rng.h"
#include "common/status.h"

#define SIM_MAX_NODES 256 /* the paper's hard limit of live cells */

/* Capacities for a node capacity n (a planar triangulation of n points
 * has at most 3n-6 edges and 2n-5 triangles; the outline at most n
 * edges). Small n are rounded up so that n < 3 still has room. */
#define SIM_CAP_SPRINGS(n) ((n) < 3 ? 3 : 3 * (n)-6)
#define SIM_CAP_TRIS(n) ((n) < 3 ? 1 : 2 * (n)-5)
#define SIM_CAP_EDGES(n) ((n) < 3 ? 3 : (n))

/* Run flags; equal to the evaluation's flags so the evaluator can OR them
 * straight into EvalResult.flags. */
#define SIM_FLAG_NONFINITE EVAL_FLAG_NONFINITE /* state went NaN/inf: distance 0 */
#define SIM_FLAG_STRAIN EVAL_FLAG_STRAIN       /* |len/rest - 1| > strain_max: distance 0 */
#define SIM_FLAG_INVALID_BODY 0x100u           /* < 3 nodes or no triangle (collinear): distance 0;
                                                  the evaluator maps it to EVAL_FLAG_INVALID_LARVA/ADULT */

typedef enum SimScene {
    SIM_SCENE_WATER = 0, /* springs, actuation, pressure, drag, collisions; no gravity/ground/friction */
    SIM_SCENE_LAND = 1,  /* springs, actuation, pressure, gravity, ground, friction, collisions; no drag */
    SIM_SCENE_DISC = 2,  /* development: damped springs + viscous medium only */
    SIM_SCENE_UPHILL = 3, /* land tilted by [sim] slope: gravity has a part down the slope; distance
                             counted up it (+x of the slope's frame) */
    SIM_SCENE_SHORE = 4   /* shallow water over ground: land's terms and water's drag together, the
                             weight carried partly by the water ([sim] shore_gravity) */
} SimScene;

typedef enum SimIntegrator {
    SIM_INT_SYMPLECTIC_EULER = 0, /* semi-implicit Euler: v += h f/m; x += h v (default) */
    SIM_INT_RK4 = 1,              /* classical RK4 (smooth scenes: water); friction projected after */
    SIM_INT_BACKWARD_EULER = 2    /* backward Euler: Newton on the residual to |g| <= 1e-6 |g(v0)|
                                     (<= 12 iterations, matrix-free CG <= 200 iterations, backtracking
                                     line search on |g|); a step that does not converge is halved,
                                     recursively to h/1024, where the best iterate is taken (counted in
                                     be_unconverged). Stable here means: any forced step is accepted,
                                     the state stays finite, and without actuation the energy does not
                                     grow (test_sim). Costs 20-30x the default's CPU per simulated
                                     second and damps the wobble (bench workprecision) */
} SimIntegrator;

/* Names used in CSV files and the config: "symplectic_euler", "rk4",
 * "backward_euler". Cannot fail (unknown -> "?"). */
const char *sim_integrator_name(SimIntegrator i);
/* "water", "land", "disc", "uphill", "shore". */
const char *sim_scene_name(SimScene s);
/* 1 for the scenes with a ground (land, uphill, shore): the body is set
 * down on it, the land integrator and step safety are used. */
int sim_scene_has_ground(SimScene s);

/* Force terms, as bits; a scene is a fixed set of them. The general step
 * (sim_step_general) takes any set; the specialised scene steps compute
 * exactly their set and give bit-identical results to the general step
 * with the same set. */
#define SIM_TERM_SPRING 1u     /* damped Hooke springs */
#define SIM_TERM_ACTUATION 2u  /* rest lengths follow equation (1) */
#define SIM_TERM_AREA 4u       /* signed-area pressure per triangle */
#define SIM_TERM_GRAVITY 8u
#define SIM_TERM_GROUND 16u    /* rigid ground y = 0: an inelastic normal impulse after the kick */
#define SIM_TERM_FRICTION 32u  /* Coulomb friction bounded by that impulse (needs GROUND) */
#define SIM_TERM_DRAG 64u      /* normal + tangential quadratic drag per outline edge */
#define SIM_TERM_COLLIDE 128u  /* outline nodes against outline edges (candidate list with skin) */
#define SIM_TERM_VISCOUS 256u  /* per-node linear drag of the medium, implicit (disc scene) */
#define SIM_TERM_SLOPE 512u    /* gravity tilted by [sim] slope: the frame is the slope's (x up it,
                                  y its normal), so the ground stays y = 0 (needs GRAVITY) */
#define SIM_TERM_BUOYANCY 1024u /* the water carries part of the weight: gravity is [sim]
                                   shore_gravity (needs GRAVITY) */

#define SIM_TERMS_WATER (SIM_TERM_SPRING | SIM_TERM_ACTUATION | SIM_TERM_AREA | SIM_TERM_DRAG | SIM_TERM_COLLIDE)
#define SIM_TERMS_LAND                                                                            \
    (SIM_TERM_SPRING | SIM_TERM_ACTUATION | SIM_TERM_AREA | SIM_TERM_GRAVITY | SIM_TERM_GROUND |   \
     SIM_TERM_FRICTION | SIM_TERM_COLLIDE)
#define SIM_TERMS_DISC (SIM_TERM_SPRING | SIM_TERM_VISCOUS)
#define SIM_TERMS_UPHILL (SIM_TERMS_LAND | SIM_TERM_SLOPE)
#define SIM_TERMS_SHORE (SIM_TERMS_LAND | SIM_TERM_DRAG | SIM_TERM_BUOYANCY)

/* The [sim] config section. Every field is a key of sim_cfg_keys[] with
 * unit, default and reason (sim_params.c). */
typedef struct SimParams {
    /* body */
    double node_mass;       /* M per node */
    double k_spring;        /* M/s^2, one shared Hooke constant */
    double c_spring;        /* M/s, damping along each spring */
    double c_body;          /* 1/s, damping of velocities relative to the rigid motion */
    double k_area;          /* M/(L^2 s^2): f = -k_area (S - S0) dS/dx */
    double amplitude;       /* A of equation (1) (paper: 0.2) */
    double period_min;      /* s: GRN output 0 maps here; periods are clamped into [min, max] */
    double period_max;      /* s */
    double strain_max;      /* |len/rest - 1| above this ends the run, flag STRAIN */
    /* land */
    double gravity;         /* L/s^2 */
    double friction;        /* Coulomb mu */
    /* water */
    double drag_normal;     /* M/L^2: f_n = -drag_normal * len * |v_n| v_n per outline edge */
    double drag_tangential; /* M/L^2: same for the tangential component */
    /* uphill, shore */
    double slope;           /* degrees: the uphill scene's ground rises towards +x */
    double shore_gravity;   /* L/s^2: gravity less the water's lift in the shore scene */
    /* collisions */
    double k_collide;       /* M/s^2 penalty stiffness node vs outline edge */
    double collide_radius;  /* L: contact distance node-edge */
    double collide_skin;    /* L: candidate list margin; rebuilt when a node moved skin/2 */
    /* stepping */
    int integrator_water;   /* SimIntegrator */
    int integrator_land;    /* SimIntegrator */
    double dt_safety;       /* h = dt_safety * h_crit (h_crit from w_max and damping); water */
    double dt_safety_land;  /* the same on land */
    double dt_fixed;        /* s; 0 = choose per body; > limit is refused */
    double dt_max;          /* s: upper bound on the chosen step */
    double dt_scale;        /* multiplies the chosen (or fixed) step: convergence checks */
    int steps_per_period;   /* h <= shortest period / this */
    double warmup;          /* s: amplitude ramps 0 -> A, distance not counted */
    double eval_time;       /* s: evaluation after the warm-up */
    /* disc (development) scene */
    double disc_k;          /* M/s^2 */
    double disc_c;          /* M/s along springs */
    double disc_viscosity;  /* M/s per node, medium drag (implicit) */
    double disc_dt;         /* s per development step */
} SimParams;

extern const CfgKey sim_cfg_keys[];
extern const int sim_cfg_n_keys;

/* Fills p with the table's defaults. Cannot fail. */
void sim_params_default(SimParams *p);

/* Collision candidate pair: node n against outline edge e. */
typedef struct SimWorld {
    int cap_nodes, cap_springs, cap_tris, cap_edges, cap_pairs;
    int n_nodes, n_springs, n_tris, n_edges;

    /* nodes (n_nodes) */
    double *px, *py;     /* L */
    double *vx, *vy;     /* L/s */
    double *fx, *fy;     /* scratch: force of the last evaluation */
    double *mass;        /* M */
    double *inv_mass;    /* 1/M */
    double *period;      /* s, oscillator period T (clamped at run start) */
    double *phase;       /* rad, oscillator phase phi */
    double *act;         /* current A_ramp * sin(2 pi t/T + phi): > 0 region expanded (red),
                            < 0 contracted (blue); updated every step of an actuated scene */

    /* springs (n_springs) */
    int32_t *sa, *sb;    /* node indices */
    double *rest;        /* L0, L */

    /* triangles (n_tris), counter-clockwise at S0 > 0 */
    int32_t *ta, *tb, *tc;
    double *area0;       /* S0, L^2 (signed area at rest; > 0) */

    /* outline edges (n_edges) */
    int32_t *ea, *eb;

    double t;            /* s, simulated time of the current run */
    int64_t n_steps;     /* steps taken since t = 0 (sim_world_clear, set_nodes, a run's reset) */

    /* internal scratch (do not touch): RK4/CG stages, oscillator state,
       candidate list */
    double *omega;         /* 2 pi / period, rad/s */
    double *osc_s, *osc_c; /* sin, cos of omega t + phase at w->t */
    double *rot_c, *rot_s; /* cos, sin of omega h for the current step */
    int64_t osc_step;      /* n_steps when osc_s/osc_c were last brought to t (-1: stale) */
    double *scratch;
    int32_t *pair_node, *pair_edge;
    int n_pairs;
    int32_t *onode;        /* outline nodes (ends of outline edges), n_onode of them */
    int n_onode;
    int32_t *o_order;      /* outline nodes sorted by x at the last rebuild (sweep) */
    double *o_x;           /* their x, same order */
    int32_t *o_order_y;    /* outline nodes sorted by y */
    double *o_y;           /* their y, same order */
    double *o_xo, *o_yo;   /* the other coordinate of each: y of o_order's, x of o_order_y's */
    int32_t *o_rank, *o_rank_y; /* per node: its place in o_order, in o_order_y */
    double *ref_x, *ref_y; /* positions when the candidate list was built */
    double *fn;            /* per-node scratch: outline marks while setting edges, the ground
                              penalty of backward Euler (its friction bound) */
    double *kr;            /* AVX2 kernel: a record of 8 doubles per node, 64-byte aligned */
    /* AVX2 kernel: the records (kr + 8 x the node index) of sa, sb, ta, tb,
       tc, ea, eb, kept by the setters (index arrays are set through them
       only): a term's end is one load of its address, no arithmetic */
    double **ko_sa, **ko_sb, **ko_ta, **ko_tb, **ko_tc, **ko_ea, **ko_eb;
    int simd;              /* force kernel path: 1 AVX2 (set by sim_world_create when the CPU
                              has it), 0 scalar; both give the same bits */
    int pairs_valid;
    double contact_d2_min; /* the smallest squared node-edge distance of a contact (closer than
                              collide_radius) since the run began (sim_run_locomotion); INFINITY:
                              none. A diagnostic: nothing reads it back into the motion */
    int64_t n_rebuilds;    /* candidate list rebuilds since creation (bench statistic) */
    int64_t be_newton;     /* backward Euler since creation: Newton iterations, */
    int64_t be_halvings;   /* steps split in two because Newton did not converge, */
    int64_t be_unconverged; /* steps taken unconverged at the deepest split (h / 1024) */
} SimWorld;

/* Allocates a world for up to cap_nodes nodes (1..4096) and the matching
 * spring/triangle/edge capacities. Returns NULL with ST_INVALID (bad
 * capacity) or ST_NOMEM in st. Caller destroys. */
SimWorld *sim_world_create(int cap_nodes, Status *st);
/* Frees w and everything it owns. Accepts NULL. */
void sim_world_destroy(SimWorld *w);
/* Empties the world (counts 0, t 0). Cannot fail. */
void sim_world_clear(SimWorld *w);

/* Setters copy the arrays (no allocation) and fail with ST_INVALID when n
 * exceeds capacity, an index is out of range, or a value is not finite.
 * Setting nodes zeroes velocities, sets every mass to `mass` (> 0), period
 * 1 s and phase 0, and invalidates the collision list. */
int sim_world_set_nodes(SimWorld *w, const double *x, const double *y, double mass, int n, Status *st);
int sim_world_set_springs(SimWorld *w, const int32_t *a, const int32_t *b, const double *rest, int n,
                          Status *st);
/* sim_world_set_springs for a caller whose arrays meet its checks by
 * construction (0 <= n <= cap_springs, 0 <= a[i], b[i] < n_nodes, rest[i]
 * finite and >= 0; development's links): the same copy, unchecked.
 * Cannot fail. */
void sim_world_put_springs(SimWorld *w, const int32_t *a, const int32_t *b, const double *rest, int n);
/* S0 may be given negative (clockwise triangle): the triangle is then
 * stored with b and c swapped so that every stored S0 > 0. */
int sim_world_set_triangles(SimWorld *w, const int32_t *a, const int32_t *b, const int32_t *c,
                            const double *area0, int n, Status *st);
int sim_world_set_edges(SimWorld *w, const int32_t *a, const int32_t *b, int n, Status *st);
/* Period in s and phase in rad per node (n must equal n_nodes). Values
 * are stored as given; a run clamps periods into [period_min, period_max]
 * and wraps phases. Non-finite values fail with ST_INVALID. */
int sim_world_set_oscillators(SimWorld *w, const double *period, const double *phase, int n,
                              Status *st);

/* Maps a GRN output in [0, 1] (clamped; NaN -> 0.5) to a period in
 * [period_min, period_max] (linear) and to a phase in [-pi, pi]. */
double sim_period_from_output(const SimParams *p, double out01);
double sim_phase_from_output(double out01);

/* Signed area of triangle (a, b, c) at the current positions, L^2. */
double sim_triangle_area(const SimWorld *w, int a, int b, int c);
/* Centre of mass, L. 0 nodes -> (0, 0). */
void sim_world_com(const SimWorld *w, double *cx, double *cy);

/* Stability: highest angular frequency (rad/s) of the body's stiffness
 * (springs + area, plus the collision penalty) by 30 power iterations on the
 * linearised force Jacobian at the current positions (within ~2 %; never
 * above the Gershgorin bound, which is also returned if gersh != NULL). */
double sim_w_max(const SimWorld *w, const SimParams *p, SimScene scene, double *gersh);
/* Critical step (s) of an integrator for this body: semi-implicit Euler
 * (sqrt(c^2 + 4 w^2) - c) / w^2 with c = c_eff (explicit damping, ~6 c/m),
 * RK4 2.84 / w (damping ignored: it raises RK4's limit on the real axis
 * only slightly), backward Euler +inf. */
double sim_critical_dt(const SimWorld *w, const SimParams *p, SimScene scene, SimIntegrator integ);
/* Chooses the step for a run: dt_fixed if set (refused with ST_CONFIG,
 * naming the limit, when above dt_safety-free critical step or when the
 * shortest period would get fewer than steps_per_period steps), else
 * min(dt_safety * h_crit, dt_max, T_min / steps_per_period) (dt_safety_land
 * on land); either is then
 * multiplied by dt_scale (1: the run's step). *w_max (may
 * be NULL) receives the body's highest frequency, rad/s. */
int sim_choose_dt(const SimWorld *w, const SimParams *p, SimScene scene, SimIntegrator integ, double *dt,
                  double *w_max, Status *st);

/* Steps. Each advances w->t by nsteps * h and returns 0 or SIM_FLAG_*
 * bits (non-finite state, strain beyond strain_max, checked every 16 steps
 * and at the end); cannot fail otherwise. The actuated steps use the
 * amplitude ramp A * min(1, t / warmup). */
unsigned sim_step_general(SimWorld *w, const SimParams *p, unsigned terms, SimIntegrator integ, double h,
                          int nsteps);
unsigned sim_water_step(SimWorld *w, const SimParams *p, SimIntegrator integ, double h, int nsteps);
unsigned sim_land_step(SimWorld *w, const SimParams *p, SimIntegrator integ, double h, int nsteps);
unsigned sim_uphill_step(SimWorld *w, const SimParams *p, SimIntegrator integ, double h, int nsteps);
unsigned sim_shore_step(SimWorld *w, const SimParams *p, SimIntegrator integ, double h, int nsteps);
/* Forces of a term set at the current state into w->fx, w->fy, without
 * stepping (the ground is a constraint of the step, not a force): for
 * benches (per-term cost) and tests. Actuation uses the oscillator state of the last step.
 * Cannot fail. */
void sim_forces(SimWorld *w, const SimParams *p, unsigned terms);

/* Development physics: springs (disc_k, disc_c) between the given
 * neighbours with the given rest lengths (sum of radii), implicit medium
 * viscosity, no gravity, pressure, actuation or collisions; semi-implicit
 * Euler at p->disc_dt. Uses w->px/py/vx/vy in place; the spring set may
 * change between calls (sim_world_set_springs is a copy, no allocation).
 * Returns 0 or SIM_FLAG_NONFINITE. */
unsigned sim_disc_step(SimWorld *w, const SimParams *p, int nsteps);

/* Recording for renders: fn is called at t = 0 and then every `every`
 * seconds of simulated time (0: every step) with the world in its current
 * state (positions, w->act for colour). */
typedef void (*SimFrameFn)(void *user, const SimWorld *w, double t);
typedef struct SimRecorder {
    SimFrameFn fn;
    void *user;
    double every; /* s */
} SimRecorder;

typedef struct SimRunResult {
    double distance;    /* L: land and shore |dx| of the centre of mass after warm-up; water
                           sqrt(dx^2+dy^2); uphill max(0, dx), up the slope; 0 when flags
                           are set */
    double dx, dy;      /* L: centre-of-mass displacement after the warm-up */
    unsigned flags;     /* SIM_FLAG_* */
    double sim_seconds; /* s simulated (warm-up + evaluation, or until invalid) */
    double dt;          /* s, the step used */
    int64_t steps;      /* steps taken */
    double w_max;       /* rad/s, highest body frequency */
    double contact_gap; /* the closest any outline node came to an outline edge of the body
                           during the run, over collide_radius: 1 when no contact fired, near 0
                           when a node reached or crossed an edge (self-penetration) */
} SimRunResult;

/* One locomotion run in place on w: t = 0, velocities zeroed, periods
 * clamped; a scene with a ground lifts the body so its lowest node
 * touches y = 0 (uphill: in the slope's frame, the body set down on the
 * slope as it lies). Picks
 * the step (sim_choose_dt) and the integrator of the scene from p, runs
 * warm-up + evaluation with the specialised step, calls rec (may be NULL).
 * Returns 0 (out filled; an invalid body or run is a flag, not an error),
 * or ST_CONFIG when a forced step is above the limit, ST_INVALID for the
 * disc scene or a NULL argument. The land integrator and dt_safety_land
 * serve every scene with a ground. */
int sim_run_locomotion(SimWorld *w, SimScene scene, const SimParams *p, const SimRecorder *rec,
                       SimRunResult *out, Status *st);

/* As sim_run_locomotion, with this integrator and step and no stability
 * check: for benches that measure blow-ups (work-precision). ST_INVALID
 * for a bad scene or step. */
int sim_run_locomotion_with(SimWorld *w, SimScene scene, const SimParams *p, SimIntegrator integ, double h,
                            const SimRecorder *rec, SimRunResult *out, Status *st);

/* Bodies for tests and benches (worker/body builds the real ones): a
 * triangular lattice of rows x cols nodes at spacing 1 L, each coordinate
 * jittered uniformly in [-jitter, jitter] L from rng; springs on every
 * lattice edge with rest = the jittered length, counter-clockwise
 * triangles with S0 = their area, outline edges = edges of one triangle.
 * With rng, oscillators are random (period uniform in [period_min,
 * period_max], phase in [-pi, pi]); without, period 1 s, phase 0 and no
 * jitter. Needs rows, cols >= 1 and rows * cols <= capacity; fails with
 * ST_INVALID otherwise. */
int sim_build_lattice(SimWorld *w, const SimParams *p, int rows, int cols, double jitter, Rng *rng,
                      Status *st);

/* Kinetic + spring + area + gravity potential energy at rest lengths L0
 * (no actuation), M L^2/s^2, gravity as the terms make it (SLOPE,
 * BUOYANCY); for tests. (The ground stores none: it is rigid.) */
double sim_energy(const SimWorld *w, const SimParams *p, unsigned terms);

#endif
