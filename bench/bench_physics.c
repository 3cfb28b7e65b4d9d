/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_physics.c - `metamorph bench physics [--csv FILE] [--repeats N]`:
 * cost of one locomotion step per scene and body size (16, 64, 144, 256
 * masses on jittered triangular lattices with random oscillators), with
 * each force term's share (the term's force evaluation alone on a frozen
 * moving state, minus an empty evaluation, over the full step; collisions
 * include their amortised list rebuilds), min and median over repeats.
 * Times are thread CPU time, so other processes on the machine inflate
 * them less than wall time would. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "bench/bench.h"
#include "bench/bench_util.h"
#include "common/rng.h"
#include "worker/sim/sim.h"

typedef struct Timing {
    double min, median; /* us per step (or per force evaluation) */
} Timing;

static Timing summarize(double *us, int rep)
{
    qsort(us, (size_t)rep, sizeof us[0], stats_cmp_double);
    return (Timing){us[0], us[rep / 2]};
}

typedef struct Saved {
    int n;
    double t;
    double x[SIM_MAX_NODES], y[SIM_MAX_NODES], u[SIM_MAX_NODES], v[SIM_MAX_NODES];
} Saved;

static void save(const SimWorld *w, Saved *s)
{
    s->n = w->n_nodes;
    s->t = w->t;
    memcpy(s->x, w->px, sizeof(double) * (size_t)s->n);
    memcpy(s->y, w->py, sizeof(double) * (size_t)s->n);
    memcpy(s->u, w->vx, sizeof(double) * (size_t)s->n);
    memcpy(s->v, w->vy, sizeof(double) * (size_t)s->n);
}

static void restore(SimWorld *w, const Saved *s)
{
    memcpy(w->px, s->x, sizeof(double) * (size_t)s->n);
    memcpy(w->py, s->y, sizeof(double) * (size_t)s->n);
    memcpy(w->vx, s->u, sizeof(double) * (size_t)s->n);
    memcpy(w->vy, s->v, sizeof(double) * (size_t)s->n);
    w->t = s->t;
    w->pairs_valid = 0;
}

/* Builds the body and runs the scene's warm-up (1 s), so contacts and
 * collisions are live; returns the step the run chose. */
static double prepare(SimWorld *w, const SimParams *p, int side, SimScene scene)
{
    Rng r;
    rng_stream(&r, 1, 0, (uint64_t)side, RNG_PURPOSE_BENCH);
    sim_build_lattice(w, p, side, side, 0.15, &r, NULL);
    SimRunResult out;
    SimParams q = *p;
    q.eval_time = 0.0;
    sim_run_locomotion(w, scene, &q, NULL, &out, NULL);
    return out.dt;
}

/* Full scene steps from the saved state, rep repeats of `steps`. */
static Timing time_steps(SimWorld *w, const SimParams *p, const Saved *s, SimScene scene, double h, int steps,
                         int rep, double *rebuilds_per_step)
{
    double us[64];
    int64_t r0 = w->n_rebuilds;
    for (int k = 0; k < rep; k++) {
        restore(w, s);
        double t0 = clock_thread_cpu_s();
        if (scene == SIM_SCENE_LAND)
            sim_land_step(w, p, SIM_INT_SYMPLECTIC_EULER, h, steps);
        else
            sim_water_step(w, p, SIM_INT_SYMPLECTIC_EULER, h, steps);
        us[k] = (clock_thread_cpu_s() - t0) / steps * 1e6;
    }
    *rebuilds_per_step = (double)(w->n_rebuilds - r0) / ((double)rep * steps);
    return summarize(us, rep);
}

/* One force term alone on the saved state, `calls` evaluations; with
 * force_rebuild the collision list is rebuilt at every call. */
static Timing time_term(SimWorld *w, const SimParams *p, const Saved *s, unsigned term, int calls, int rep,
                        int force_rebuild)
{
    double us[64];
    for (int k = 0; k < rep; k++) {
        restore(w, s);
        double t0 = clock_thread_cpu_s();
        for (int c = 0; c < calls; c++) {
            if (force_rebuild)
                w->pairs_valid = 0;
            sim_forces(w, p, term);
        }
        us[k] = (clock_thread_cpu_s() - t0) / calls * 1e6;
    }
    return summarize(us, rep);
}

static const char *term_names[] = {"spring", "actuation", "area", "gravity", "ground_friction", "drag",
                                   "collide"};
static const unsigned term_bits[] = {SIM_TERM_SPRING,
                                     SIM_TERM_ACTUATION,
                                     SIM_TERM_AREA,
                                     SIM_TERM_GRAVITY,
                                     SIM_TERM_GROUND | SIM_TERM_FRICTION,
                                     SIM_TERM_DRAG,
                                     SIM_TERM_COLLIDE};
enum { NT = 7 };

/* One table row (and CSV row) per scene and lattice side: the step's cost
 * and each term's share of it. */
static void step_rows(SimWorld *w, const SimParams *pp, int rep, FILE *out)
{
    SimParams p = *pp;
    static const int sides[] = {4, 8, 12, 16};
    for (int sc = 0; sc < 2; sc++) {
        SimScene scene = sc ? SIM_SCENE_LAND : SIM_SCENE_WATER;
        unsigned all = sc ? SIM_TERMS_LAND : SIM_TERMS_WATER;
        for (int si = 0; si < 4; si++) {
            int side = sides[si];
            int steps = 100000 / (side * side) + 200;
            double h = prepare(w, &p, side, scene);
            Saved s;
            save(w, &s);
            double rb;
            Timing full = time_steps(w, &p, &s, scene, h, steps, rep, &rb);
            double share[NT], sum = 0.0;
            for (int t = 0; t < NT; t++) {
                share[t] = 0.0;
                if (!(all & term_bits[t]))
                    continue;
                /* a term alone still pays the force clear (and gravity's init): subtract
                   the empty evaluation so shares add up */
                Timing empty = time_term(w, &p, &s, 0u, steps, rep, 0);
                Timing one = time_term(w, &p, &s, term_bits[t], steps, rep, 0);
                double c = one.min - empty.min;
                if (term_bits[t] == SIM_TERM_COLLIDE) {
                    Timing forced = time_term(w, &p, &s, term_bits[t], steps, rep, 1);
                    c += rb * (forced.min - one.min); /* amortised list rebuilds */
                }
                share[t] = (c > 0.0 ? c : 0.0) / full.min;
                sum += share[t];
            }
            int n = side * side;
            double msps = n / (full.min * 1e-6);
            printf("%-6s %6d %7d %9d %9.2f %9.2f %12.1f  ", sim_scene_name(scene), n, w->n_springs, w->n_tris,
                   full.min, full.median, msps / 1e6);
            for (int t = 0; t < NT; t++)
                if (all & term_bits[t])
                    printf(" %s %.0f%%", term_names[t], 100.0 * share[t]);
            printf(" integrate+rest %.0f%% (rebuild every %.0f steps)\n", 100.0 * (1.0 - sum),
                   rb > 0.0 ? 1.0 / rb : 0.0);
            if (out) {
                fprintf(out, "%s,%d,%d,%d,%.4f,%.6g,%.4f,%d", sim_scene_name(scene), n, w->n_springs, w->n_tris,
                        full.min, msps, full.median, rep);
                for (int t = 0; t < NT; t++)
                    fprintf(out, ",%.4f", share[t]);
                fprintf(out, ",%.4f,%.5f\n", 1.0 - sum, rb);
            }
        }
    }
}

/* The cost of a whole 10 s scene (warm-up + evaluation) for the largest
 * body. */
static void whole_runs(SimWorld *w, const SimParams *pp, int rep)
{
    SimParams p = *pp;
    for (int sc = 0; sc < 2; sc++) {
        SimScene scene = sc ? SIM_SCENE_LAND : SIM_SCENE_WATER;
        double best = INFINITY;
        SimRunResult res = {0};
        for (int k = 0; k < (rep < 5 ? rep : 5); k++) {
            Rng r;
            rng_stream(&r, 1, 0, 16, RNG_PURPOSE_BENCH);
            sim_build_lattice(w, &p, 16, 16, 0.15, &r, NULL);
            double t0 = clock_thread_cpu_s();
            sim_run_locomotion(w, scene, &p, NULL, &res, NULL);
            double t = clock_thread_cpu_s() - t0;
            best = t < best ? t : best;
        }
        printf("whole %s run, 256 masses, %.3g s simulated: %ld steps of %.3g ms, %.2f ms CPU (min)\n",
               sim_scene_name(scene), res.sim_seconds, (long)res.steps, 1e3 * res.dt, 1e3 * best);
    }
}

int bench_physics(int argc, char **argv)
{
    const char *csv = NULL;
    int rep = 9;
    const ArgOpt opts[] = {
        {"--csv", ARG_STR, &csv, 0, 0, 0, "a file name", NULL},
        {"--repeats", ARG_INT, &rep, 1, 64, 0, NULL, NULL},
    };
    const ArgSpec spec = {"bench physics", "bench physics [--csv FILE] [--repeats N]", opts, 2, NULL, 0,
                          NULL};
    if (app_args(&spec, argc, argv))
        return 2;
    SimParams p;
    int prc = bench_sim_params(&p);
    if (prc)
        return prc;
    Status st;
    SimWorld *w = sim_world_create(SIM_MAX_NODES, &st);
    if (!w) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        return 1;
    }
    FILE *out = NULL;
    if (csv && !(out = fopen(csv, "w"))) {
        fprintf(stderr, "metamorph: cannot write %s\n", csv);
        sim_world_destroy(w);
        return 1;
    }
    if (out) {
        fprintf(out, "scene,masses,springs,triangles,us_per_step,mass_steps_per_s,us_per_step_median,repeats");
        for (int t = 0; t < NT; t++)
            fprintf(out, ",share_%s", term_names[t]);
        fprintf(out, ",share_integrate_rest,rebuilds_per_step\n");
    }
    printf("soft-body step cost, semi-implicit Euler, min / median of %d repeats (us per step)\n", rep);
    printf("%-6s %6s %7s %9s %9s %9s %12s   term shares (each term alone on a frozen state)\n", "scene", "masses", "springs", "triangles",
           "us_min", "us_med", "Mmass-st/s");
    step_rows(w, &p, rep, out);
    whole_runs(w, &p, rep);
    if (out)
        fclose(out);
    sim_world_destroy(w);
    return 0;
}
