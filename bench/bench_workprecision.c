/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_workprecision.c - `metamorph bench workprecision [--scene water|land|uphill|shore]
 * [--csv FILE] [--png FILE] [--bodies N] [--side S] [--integrator NAME]`: error
 * against run time. --integrator runs only that integrator's rows (same
 * bodies, same reference; no reference-check or default rows), so its rows
 * can be re-measured and merged into an earlier CSV.
 *
 * For each scene, integrator and step (powers of two, some above the
 * stability limit so blow-ups show), N random bodies (S x S jittered
 * lattices, random oscillators) run warm-up + evaluation exactly as an
 * evaluation does (uphill: its signed displacement up the slope, dx, in
 * place of the distance max(0, dx)). Against a converged reference per body (water: RK4 at
 * 2^-12 s; the scenes with a ground, land, uphill and shore: semi-implicit
 * Euler at 2^-16 s), each row reports the
 * distance error (median absolute, and median / 95th percentile divided by
 * the population's spread of reference distances), the RMS error of the
 * centre-of-mass trajectory (sampled every 1/16 s), Spearman's rank
 * correlation of distances against the reference, CPU seconds per
 * simulated second, and how many bodies blew up (flagged invalid here but
 * not in the reference; a body invalid in the reference, e.g. torn past
 * sim.strain_max, is left out of its row). The reference is checked
 * by halving its step, and the chaos floor is measured by nudging
 * the start by 1e-9 L; both are rows of the CSV ("reference_halving",
 * "chaos_1e-9"). --png runs tools/plot_workprecision.py (python3 +
 * matplotlib) on the CSV.
 *
 * --genomes CHECKPOINT measures the bodies evolution keeps instead of
 * random ones: the N best genomes of the checkpoint's population, each
 * developed as its run develops it (the checkpoint's own config, then
 * --set), give one body per scored stage; each scene's rows use the
 * bodies of the stages in that scene (a water2land run: the larvae in
 * water, the adults on land), with the run's [sim] parameters. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app/app.h"
#include "bench/bench.h"
#include "bench/bench_util.h"
#include "common/net.h"
#include "common/rng.h"
#include "worker/body/body.h"
#include "worker/evaluate/eval.h"
#include "worker/sim/sim.h"

#define WP_MAX_BODIES 64

static const char *wp_only; /* --integrator: only this integrator's grid rows */
#define WP_SAMPLE 0.0625 /* s between trajectory samples (exact for steps 2^-k, k >= 4) */
#define WP_MAX_SAMPLES 1024

/* Percentile q in [0,1] of v[0..n) (sorted copy, nearest rank). */
static double percentile(const double *v, int n, double q)
{
    double s[WP_MAX_BODIES];
    if (n <= 0)
        return NAN;
    memcpy(s, v, sizeof(double) * (size_t)n);
    qsort(s, (size_t)n, sizeof s[0], stats_cmp_double);
    int k = (int)ceil(q * n) - 1;
    k = k < 0 ? 0 : (k >= n ? n - 1 : k);
    return s[k];
}

static void ranks(const double *v, int n, double *r)
{
    for (int i = 0; i < n; i++) {
        int less = 0, equal = 0;
        for (int j = 0; j < n; j++) {
            less += v[j] < v[i];
            equal += v[j] == v[i];
        }
        r[i] = less + 0.5 * (equal - 1) + 1.0;
    }
}

static double spearman(const double *a, const double *b, int n)
{
    double ra[WP_MAX_BODIES], rb[WP_MAX_BODIES];
    if (n < 3)
        return NAN;
    ranks(a, n, ra);
    ranks(b, n, rb);
    double ma = 0, mb = 0;
    for (int i = 0; i < n; i++) {
        ma += ra[i] / n;
        mb += rb[i] / n;
    }
    double sab = 0, saa = 0, sbb = 0;
    for (int i = 0; i < n; i++) {
        sab += (ra[i] - ma) * (rb[i] - mb);
        saa += (ra[i] - ma) * (ra[i] - ma);
        sbb += (rb[i] - mb) * (rb[i] - mb);
    }
    return saa > 0 && sbb > 0 ? sab / sqrt(saa * sbb) : NAN;
}

typedef struct Traj {
    int n;
    double x[WP_MAX_SAMPLES], y[WP_MAX_SAMPLES];
} Traj;

static void on_frame(void *user, const SimWorld *w, double t)
{
    (void)t;
    Traj *tr = user;
    if (tr->n < WP_MAX_SAMPLES) {
        sim_world_com(w, &tr->x[tr->n], &tr->y[tr->n]);
        tr->n++;
    }
}

typedef struct RunOut {
    double d, cpu_per_sim;
    int blew;
    Traj tr;
} RunOut;

/* The scenes measured, in the table's order; a scene's index into wp_mesh. */
static const SimScene wp_scenes[] = {SIM_SCENE_WATER, SIM_SCENE_LAND, SIM_SCENE_UPHILL, SIM_SCENE_SHORE};
#define WP_N_SCENES ((int)(sizeof wp_scenes / sizeof wp_scenes[0]))

static int wp_index(int scene)
{
    for (int i = 0; i < WP_N_SCENES; i++)
        if ((int)wp_scenes[i] == scene)
            return i;
    return -1;
}

/* --genomes: the evolved bodies of each scene, copied from the
 * evaluator's meshes; wp_n[scene index] of them. */
static BodyMesh *wp_mesh[WP_N_SCENES][WP_MAX_BODIES];
static int wp_n[WP_N_SCENES];
static int wp_genomes; /* bodies come from --genomes */

static void body(SimWorld *w, const SimParams *p, int side, int b, double nudge, SimScene scene)
{
    if (wp_genomes) {
        body_fill_world(wp_mesh[wp_index(scene)][b], p, w, NULL);
    } else {
        Rng r;
        rng_stream(&r, 7, 0, (uint64_t)b, RNG_PURPOSE_BENCH);
        sim_build_lattice(w, p, side, side, 0.15, &r, NULL);
    }
    for (int i = 0; i < w->n_nodes && nudge != 0.0; i++)
        w->px[i] += nudge * (i % 2 ? 1.0 : -1.0);
}

/* Develops the best genomes of a checkpoint as their run did and keeps
 * each scored stage's body under its scene. 0, or the exit status after
 * one line. */
static int load_genome_bodies(const char *path, int want, SimParams *sim_out)
{
    BenchBest best;
    Status st;
    st_clear(&st);
    EvalSetup *es = NULL;
    Genome g;
    genome_init(&g);
    Net net;
    memset(&net, 0, sizeof net);
    EvalPlan plan;
    int rc = bench_best_load(&best, path, want, &st);
    if (!rc)
        rc = eval_plan_make(&best.app.eval, &best.app.dev, &plan, &st);
    if (!rc && !(es = eval_setup_create(&best.app.dev, &best.app.sim, &best.app.body, &best.app.eval,
                                         best.app.run.seed, &st)))
        rc = st.code;
    for (int k = 0; !rc && k < best.top; k++) {
        if ((rc = bench_best_genome(&best, k, &g, &st)))
            break;
        net_free(&net);
        memset(&net, 0, sizeof net);
        if (net_build(&net, &g, best.app.dev.sigmoid_slope, best.app.dev.max_cells, &st))
            continue; /* not a network (checkpointed genomes always are) */
        dev_reset(es->embryo);
        for (int q = 0; !rc && q < plan.n_stages; q++) {
            const EvalStage *sg = &plan.stage[q];
            if ((rc = dev_run(es->embryo, &net, sg->dev_steps, &st) ? st.code : 0))
                break;
            if (sg->scene == EVAL_NO_SCENE || dev_nonfinite(es->embryo))
                continue;
            if ((rc = eval_build_body(es, &net, &st)))
                break;
            int sc = wp_index(sg->scene);
            if (sc < 0 || !es->mesh->valid || wp_n[sc] >= WP_MAX_BODIES)
                continue;
            if (!(wp_mesh[sc][wp_n[sc]] = malloc(sizeof(BodyMesh)))) {
                rc = st_fail(&st, ST_NOMEM, "bench workprecision: out of memory");
                break;
            }
            *wp_mesh[sc][wp_n[sc]++] = *es->mesh;
        }
    }
    if (!rc) {
        *sim_out = best.app.sim;
        wp_genomes = 1;
    }
    if (rc)
        fprintf(stderr, "metamorph: %s\n", st.msg);
    net_free(&net);
    genome_free(&g);
    eval_setup_destroy(es);
    int code = rc ? bench_best_exit(rc) : 0;
    bench_best_release(&best);
    return code;
}

/* What a row compares: the run's distance; uphill its signed displacement
 * up the slope (the distance before the clamp at 0: a body sliding down
 * has an error too). */
static double scored(SimScene scene, const SimRunResult *res)
{
    return scene == SIM_SCENE_UPHILL ? res->dx : res->distance;
}

static void run_one(SimWorld *w, const SimParams *p, SimScene scene, SimIntegrator integ, double h, int side, int b,
                    double nudge, RunOut *o)
{
    body(w, p, side, b, nudge, scene);
    o->tr.n = 0;
    SimRecorder rec = {on_frame, &o->tr, WP_SAMPLE};
    SimRunResult res;
    double t0 = clock_thread_cpu_s();
    sim_run_locomotion_with(w, scene, p, integ, h, &rec, &res, NULL);
    double cpu = clock_thread_cpu_s() - t0;
    o->blew = res.flags != 0;
    o->d = scored(scene, &res);
    o->cpu_per_sim = res.sim_seconds > 0 ? cpu / res.sim_seconds : NAN;
}

static double traj_rms(const Traj *a, const Traj *b)
{
    int n = a->n < b->n ? a->n : b->n;
    double s = 0.0;
    for (int i = 0; i < n; i++) {
        double dx = a->x[i] - b->x[i], dy = a->y[i] - b->y[i];
        s += dx * dx + dy * dy;
    }
    return n > 0 ? sqrt(s / n) : NAN;
}

typedef struct Row {
    const char *integ;
    double dt, err_med, err_rel_med, err_rel_p95, traj_rms, rho, cpu;
    int blew, n;
} Row;

static void print_row(FILE *out, const char *scene, const Row *r)
{
    printf("%-6s %-17s %10.3g %10.3g %10.3g %10.3g %10.3g %7.4f %10.3g %3d/%d\n", scene, r->integ, r->dt,
           r->err_med, r->err_rel_med, r->err_rel_p95, r->traj_rms, r->rho, r->cpu, r->blew, r->n);
    if (out)
        fprintf(out, "%s,%s,%.10g,%.6g,%.6g,%.6g,%d,%.6g,%.6g,%.6g,%d,%d\n", scene, r->integ, r->dt, r->err_med,
                r->traj_rms, r->cpu, r->blew > 0, r->err_rel_med, r->err_rel_p95, r->rho, r->blew,
                r->n);
}

/* Compares runs o[0..nb) against the reference; fills a row. */
static Row compare(const char *integ, double dt, const RunOut *o, const RunOut *ref, int nb, double spread)
{
    Row r = {integ, dt, NAN, NAN, NAN, NAN, NAN, NAN, 0, nb};
    double err[WP_MAX_BODIES] = {0}, rms[WP_MAX_BODIES] = {0}, cpu[WP_MAX_BODIES] = {0};
    double d[WP_MAX_BODIES] = {0}, dr[WP_MAX_BODIES] = {0};
    int k = 0, nv = 0;
    for (int b = 0; b < nb; b++) {
        if (ref[b].blew)
            continue; /* invalid in the reference too (a torn body): not a blow-up, left out */
        cpu[nv++] = o[b].cpu_per_sim;
        if (o[b].blew) {
            r.blew++;
            continue;
        }
        err[k] = fabs(o[b].d - ref[b].d);
        rms[k] = traj_rms(&o[b].tr, &ref[b].tr);
        d[k] = o[b].d;
        dr[k] = ref[b].d;
        k++;
    }
    r.n = nv;
    r.cpu = percentile(cpu, nv, 0.5);
    if (k > 0) {
        r.err_med = percentile(err, k, 0.5);
        r.err_rel_med = r.err_med / spread;
        r.err_rel_p95 = percentile(err, k, 0.95) / spread;
        r.traj_rms = percentile(rms, k, 0.5);
        r.rho = spearman(d, dr, k);
    }
    return r;
}

static void scene_report(SimWorld *w, const SimParams *p, SimScene scene, int nb, int side, FILE *out)
{
    static RunOut ref[WP_MAX_BODIES], o[WP_MAX_BODIES];
    const char *sn = sim_scene_name(scene);
    /* reference: smooth water -> RK4 at 2^-12 s (~h_crit/100); contact (land, uphill, shore) ->
       semi-implicit Euler at 2^-16 s */
    SimIntegrator ref_int = scene == SIM_SCENE_WATER ? SIM_INT_RK4 : SIM_INT_SYMPLECTIC_EULER;
    double ref_h = scene == SIM_SCENE_WATER ? ldexp(1.0, -12) : ldexp(1.0, -16);
    double dref[WP_MAX_BODIES];
    for (int b = 0; b < nb; b++) {
        run_one(w, p, scene, ref_int, ref_h, side, b, 0.0, &ref[b]);
        dref[b] = ref[b].d;
    }
    double mean = 0.0, var = 0.0;
    int nv = 0;
    for (int b = 0; b < nb; b++)
        nv += !ref[b].blew;
    for (int b = 0; b < nb; b++)
        mean += ref[b].blew ? 0.0 : dref[b] / nv;
    for (int b = 0; b < nb; b++)
        var += ref[b].blew ? 0.0 : (dref[b] - mean) * (dref[b] - mean) / (nv - 1);
    double spread = sqrt(var);
    if (wp_genomes)
        printf("%s: %d evolved bodies (%d invalid in the reference), reference %s at %.3g s: distance mean "
               "%.4g L, spread (sd) %.4g L\n",
               sn, nb, nb - nv, sim_integrator_name(ref_int), ref_h, mean, spread);
    else
        printf("%s: %d bodies of %d masses (%d invalid in the reference), reference %s at %.3g s: distance "
               "mean %.4g L, spread (sd) %.4g L\n",
               sn, nb, side * side, nb - nv, sim_integrator_name(ref_int), ref_h, mean, spread);
    /* reference checks on the first few bodies: halving its step, and (both scenes) a 1e-9 nudge */
    int nc = nb < 4 ? nb : 4;
    for (int b = 0; b < nc && !wp_only; b++)
        run_one(w, p, scene, ref_int, 0.5 * ref_h, side, b, 0.0, &o[b]);
    if (!wp_only) {
        Row half = compare("reference_halving", 0.5 * ref_h, o, ref, nc, spread);
        print_row(out, sn, &half);
    }
    for (int b = 0; b < nc && !wp_only; b++)
        run_one(w, p, scene, ref_int, ref_h, side, b, 1e-9, &o[b]);
    if (!wp_only) {
        Row chaos = compare("chaos_1e-9", ref_h, o, ref, nc, spread);
        print_row(out, sn, &chaos);
    }

    struct {
        SimIntegrator integ;
        int k0, k1; /* steps 2^-k0 .. 2^-k1 */
    } grid[] = {
        {SIM_INT_SYMPLECTIC_EULER, 5, 12},
        {SIM_INT_RK4, 4, 10},
        {SIM_INT_BACKWARD_EULER, 4, 9},
    };
    for (int g = 0; g < 3; g++)
        for (int k = grid[g].k0; k <= grid[g].k1; k++) {
            if (wp_only && strcmp(wp_only, sim_integrator_name(grid[g].integ)) != 0)
                continue;
            double h = ldexp(1.0, -k);
            for (int b = 0; b < nb; b++)
                run_one(w, p, scene, grid[g].integ, h, side, b, 0.0, &o[b]);
            Row r = compare(sim_integrator_name(grid[g].integ), h, o, ref, nb, spread);
            print_row(out, sn, &r);
            fflush(stdout);
        }
    /* what an evaluation uses: the per-body chosen step of the default integrator */
    if (!wp_only) {
        double hs[WP_MAX_BODIES];
        SimIntegrator integ = (SimIntegrator)(sim_scene_has_ground(scene) ? p->integrator_land : p->integrator_water);
        for (int b = 0; b < nb; b++) {
            body(w, p, side, b, 0.0, scene);
            SimRunResult res;
            o[b].tr.n = 0;
            SimRecorder rec = {on_frame, &o[b].tr, WP_SAMPLE};
            double t0 = clock_thread_cpu_s();
            sim_run_locomotion(w, scene, p, &rec, &res, NULL);
            o[b].cpu_per_sim = (clock_thread_cpu_s() - t0) / res.sim_seconds;
            o[b].d = scored(scene, &res);
            o[b].blew = res.flags != 0;
            o[b].tr.n = 0; /* chosen steps are not powers of two: samples do not align */
            hs[b] = res.dt;
        }
        Row r = compare("default_auto", percentile(hs, nb, 0.5), o, ref, nb, spread);
        r.integ = integ == SIM_INT_RK4 ? "default_auto_rk4" : "default_auto";
        print_row(out, sn, &r);
    }
}

int bench_workprecision(int argc, char **argv)
{
    const char *csv = NULL, *png = NULL, *scene_arg = NULL, *genomes = NULL;
    int nb = 24, side = 8;
    const ArgOpt opts[] = {
        {"--csv", ARG_STR, &csv, 0, 0, 0, "a file name", NULL},
        {"--png", ARG_STR, &png, 0, 0, 0, "a file name", NULL},
        {"--scene", ARG_CHOICE, &scene_arg, 0, 0, 0, "water|land|uphill|shore", NULL},
        {"--bodies", ARG_INT, &nb, 3, WP_MAX_BODIES, 0, NULL, NULL},
        {"--side", ARG_INT, &side, 3, 16, 0, NULL, NULL},
        {"--integrator", ARG_CHOICE, &wp_only, 0, 0, 0, "symplectic_euler|rk4|backward_euler", NULL},
        {"--genomes", ARG_STR, &genomes, 0, 0, 0, "a checkpoint", NULL},
    };
    const ArgSpec spec = {"bench workprecision",
                          "bench workprecision [--scene water|land|uphill|shore] [--csv FILE] [--png FILE] [--bodies N] "
                          "[--side S] [--integrator symplectic_euler|rk4|backward_euler] [--genomes CHECKPOINT]",
                          opts, (int)(sizeof opts / sizeof opts[0]), NULL, 0, NULL};
    if (app_args(&spec, argc, argv))
        return 2;
    SimParams p;
    int prc = genomes ? load_genome_bodies(genomes, nb, &p) : bench_sim_params(&p);
    if (prc)
        return prc;
    Status st;
    char tmp_csv[64] = "";
    if (png && !csv) {
        snprintf(tmp_csv, sizeof tmp_csv, "/tmp/metamorph-wp-%ld.csv", (long)time(NULL));
        csv = tmp_csv;
    }
    FILE *out = NULL;
    if (csv && !(out = fopen(csv, "w"))) {
        fprintf(stderr, "metamorph: cannot write %s\n", csv);
        return 1;
    }
    if (out)
        fprintf(out, "scene,integrator,dt,fitness_error,traj_rms_error,cpu_s_per_sim_s,blew_up,"
                     "fitness_err_med_over_spread,fitness_err_p95_over_spread,rank_corr,bodies_blown,bodies\n");
    SimWorld *w = sim_world_create(BODY_MAX_SPRINGS, &st); /* any body_build mesh fits */
    if (!w) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        if (out)
            fclose(out);
        return 1;
    }
    printf("work-precision: warm-up %.3g s + evaluation %.3g s; errors against the reference\n", p.warmup,
           p.eval_time);
    printf("%-6s %-17s %10s %10s %10s %10s %10s %7s %10s %s\n", "scene", "integrator", "dt_s", "err_med_L",
           "err/sprd", "p95/sprd", "traj_rms_L", "rho", "cpu_s/s", "blown");
    for (int sc = 0; sc < WP_N_SCENES; sc++) {
        SimScene scene = wp_scenes[sc];
        if (scene_arg && strcmp(scene_arg, sim_scene_name(scene)) != 0)
            continue;
        int n_scene = genomes ? wp_n[sc] : nb;
        if (n_scene < 3) {
            if (genomes)
                printf("%s: %d evolved bodies in this scene: too few for a row (3 or more)\n",
                       sim_scene_name(scene), n_scene);
            continue;
        }
        scene_report(w, &p, scene, n_scene, side, out);
    }
    for (int sc = 0; sc < WP_N_SCENES; sc++)
        for (int b = 0; b < wp_n[sc]; b++)
            free(wp_mesh[sc][b]);
    sim_world_destroy(w);
    if (out)
        fclose(out);
    int rc = 0;
    if (png) {
        char cmd[8192];
        snprintf(cmd, sizeof cmd, "/usr/bin/python3 tools/plot_workprecision.py '%s' '%s'", csv, png);
        rc = system(cmd);
        if (rc != 0) {
            fprintf(stderr, "metamorph: plotting failed (%s)\n", cmd);
            rc = 1;
        } else {
            printf("wrote %s\n", png);
        }
    }
    if (tmp_csv[0])
        remove(tmp_csv);
    return rc;
}
