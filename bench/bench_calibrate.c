/* SPDX-License-Identifier: GPL-3.0-or-later */
/* bench_calibrate.c - `metamorph bench calibrate [CONFIG] [--csv FILE]`:
 * the physical benchmarks the [sim] constants the paper leaves open were
 * chosen on (each key's doc names its benchmark), at the config's values
 * (defaults, then CONFIG, then --set), so a changed constant can be judged
 * against the same mechanism.
 *
 * 1. ring-down (k_spring, c_body, period_min): bodies of 16, 64 and 256
 *    cells (2:1 ellipses of the lattice development makes, built by the
 *    body builder), actuation off, in water, bent into a shallow arc and
 *    released. The lowest bending mode's period (from the tip's crossings
 *    of its mean height relative to the centre of mass) and its damping
 *    ratio (log decrement of successive swings). The paper's argument
 *    (actuator power grows with the number of cells) needs every body
 *    driven below its resonance: period_min above the largest body's
 *    period.
 * 2. sag (gravity, k_area): the same bodies flat (2:1) and tall (1:2)
 *    lying on the ground, actuation off, after a whole land run: the
 *    height lost and the area change, and the largest strain.
 * 3. fold (k_area against k_spring): one triangle turned inside out with
 *    its springs at rest length, 10 s of springs and pressure: unfolds
 *    (area back to S0) or stays inside out.
 *
 * 4. impact (k_collide): one outline node thrown head-on at the middle of
 *    an outline edge of two free nodes (all of node_mass, nothing but the
 *    collision penalty), 1 ms steps: the closest approach over
 *    collide_radius and whether it went through, for closing speeds of 5
 *    to 40 L/s, beside the energy balance's speed at which the penalty
 *    can no longer stop it within the radius, r sqrt(k_collide / mu), mu
 *    the reduced mass of the node against the edge's middle (2/3 of a
 *    node's). The paper's collisions are there "to avoid self
 *    penetration"; a node faster than that speed goes through.
 *
 * Not a test: nothing gates on the numbers (tests/test_sim.c checks the
 * fold and the mechanisms); a table, and CSV rows
 * benchmark,body,cells,quantity,value. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "bench/bench.h"
#include "bench/bench_util.h"
#include "worker/body/body.h"

static const int cal_sizes[3] = {16, 64, 256};

typedef struct CalCtx {
    AppConfig *app;
    BodyWork *bw;
    BodyMesh *mesh;
    SimWorld *w;
    FILE *csv;
} CalCtx;

static void row(const CalCtx *c, const char *bench, const char *body, int cells, const char *q, double v)
{
    if (c->csv)
        fprintf(c->csv, "%s,%s,%d,%s,%.9g\n", bench, body, cells, q, v);
}

/* The n-cell ellipse of the given aspect as a soft body in c->w (the
 * oscillators' inputs 0.5; amplitude is the caller's). 0, or 1 after a
 * line. */
static int build(CalCtx *c, int n, double aspect, const SimParams *sp)
{
    double x[BODY_MAX_NODES], y[BODY_MAX_NODES], u[BODY_MAX_NODES];
    bench_ellipse_body(n, aspect, x, y);
    for (int i = 0; i < n; i++)
        u[i] = 0.5;
    BodyEmbryo be = {n, x, y, u, u};
    Status st;
    st_clear(&st);
    if (body_build(&c->app->body, sp, &be, c->app->dev.link_factor, c->bw, c->mesh, &st) || !c->mesh->valid ||
        body_fill_world(c->mesh, sp, c->w, &st)) {
        fprintf(stderr, "metamorph: bench calibrate: no body of %d cells: %s\n", n,
                c->mesh->valid ? st.msg : body_reason_name(c->mesh->reason));
        return 1;
    }
    return 0;
}

static int ring_down(CalCtx *c, double *T_largest)
{
    SimParams sp = c->app->sim;
    sp.amplitude = 0.0;
    printf("ring-down (water, actuation off, bent and released): k_spring %g, c_spring %g, c_body %g\n",
           sp.k_spring, sp.c_spring, sp.c_body);
    printf("%6s %8s %10s %8s %9s\n", "cells", "length", "period s", "zeta", "step ms");
    for (int k = 0; k < 3; k++) {
        int n = cal_sizes[k];
        if (build(c, n, 2.0, &sp))
            return 1;
        SimWorld *w = c->w;
        double xmin = INFINITY, xmax = -INFINITY;
        int tip = 0;
        for (int i = 0; i < w->n_nodes; i++) {
            xmin = w->px[i] < xmin ? w->px[i] : xmin;
            if (w->px[i] > xmax)
                xmax = w->px[i], tip = i;
        }
        double len = xmax - xmin, xc = 0.5 * (xmin + xmax);
        double rel0 = 0.0, cx, cy;
        sim_world_com(w, &cx, &cy);
        rel0 = w->py[tip] - cy; /* the tip's height at rest */
        for (int i = 0; i < w->n_nodes; i++) { /* a shallow arc: 1 % of the length at the ends */
            double s = (w->px[i] - xc) / (0.5 * len);
            w->py[i] += 0.01 * len * s * s;
        }
        double h;
        Status st;
        st_clear(&st);
        if (sim_choose_dt(w, &sp, SIM_SCENE_WATER, SIM_INT_SYMPLECTIC_EULER, &h, NULL, &st)) {
            fprintf(stderr, "metamorph: bench calibrate: %s\n", st.msg);
            return 1;
        }
        /* crossings of the tip's rest height and the largest swing between them */
        double t = 0.0, prev = 0.0, tc[16], amp[16], peak = 0.0;
        int nc = 0;
        for (long s = 0; s < 4000000 && nc < 9 && t < 60.0; s++) {
            sim_water_step(w, &sp, SIM_INT_SYMPLECTIC_EULER, h, 1);
            t += h;
            sim_world_com(w, &cx, &cy);
            double v = w->py[tip] - cy - rel0;
            peak = fabs(v) > peak ? fabs(v) : peak;
            if (s > 0 && (prev < 0.0) != (v < 0.0)) {
                tc[nc] = t;
                amp[nc] = peak;
                peak = 0.0;
                nc++;
            }
            prev = v;
        }
        double T = nc >= 5 ? (tc[4] - tc[0]) / 2.0 : NAN;
        /* swings k and k + 2 are one period apart: amplitude ratio r, zeta = ln r / (2 pi) */
        double zeta = nc >= 5 && amp[3] > 0.0 ? log(amp[1] / amp[3]) / (2.0 * 3.14159265358979323846) : NAN;
        printf("%6d %8.1f %10.3f %8.3f %9.3f\n", n, len, T, zeta, 1e3 * h);
        row(c, "ringdown", "ellipse2:1", n, "period_s", T);
        row(c, "ringdown", "ellipse2:1", n, "zeta", zeta);
        if (k == 2)
            *T_largest = T;
    }
    printf("period_min %g s = %.2f x the largest body's period: %s\n\n", sp.period_min,
           sp.period_min / *T_largest,
           sp.period_min > *T_largest ? "every body is driven below its resonance"
                                      : "the largest bodies are driven at or above their resonance");
    return 0;
}

static void extent(const SimWorld *w, double *height, double *area)
{
    double y0 = INFINITY, y1 = -INFINITY;
    for (int i = 0; i < w->n_nodes; i++) {
        y0 = w->py[i] < y0 ? w->py[i] : y0;
        y1 = w->py[i] > y1 ? w->py[i] : y1;
    }
    *height = y1 - y0;
    *area = 0.0;
    for (int k = 0; k < w->n_tris; k++)
        *area += sim_triangle_area(w, w->ta[k], w->tb[k], w->tc[k]);
}

static int sag(CalCtx *c)
{
    SimParams sp = c->app->sim;
    sp.amplitude = 0.0;
    printf("sag (land, actuation off, a whole run lying on the ground): gravity %g, k_spring %g, k_area %g\n",
           sp.gravity, sp.k_spring, sp.k_area);
    printf("%-6s %6s %9s %9s %8s %8s %10s\n", "shape", "cells", "height", "after", "sag %", "area %",
           "max strain");
    for (int a = 0; a < 2; a++)
        for (int k = 0; k < 3; k++) {
            int n = cal_sizes[k];
            const char *shape = a ? "tall" : "flat";
            if (build(c, n, a ? 0.5 : 2.0, &sp))
                return 1;
            double h0, s0, h1, s1;
            extent(c->w, &h0, &s0);
            SimRunResult rr;
            Status st;
            st_clear(&st);
            if (sim_run_locomotion(c->w, SIM_SCENE_LAND, &sp, NULL, &rr, &st)) {
                fprintf(stderr, "metamorph: bench calibrate: %s\n", st.msg);
                return 1;
            }
            extent(c->w, &h1, &s1);
            double smax = 0.0;
            for (int s = 0; s < c->w->n_springs; s++) {
                int i = c->w->sa[s], j = c->w->sb[s];
                double e = fabs(hypot(c->w->px[j] - c->w->px[i], c->w->py[j] - c->w->py[i]) / c->w->rest[s] - 1.0);
                smax = e > smax ? e : smax;
            }
            double sagp = 100.0 * (1.0 - h1 / h0), areap = 100.0 * (s1 / s0 - 1.0);
            printf("%-6s %6d %9.2f %9.2f %8.1f %8.1f %10.3f%s\n", shape, n, h0, h1, sagp, areap, smax,
                   rr.flags ? " (flagged)" : "");
            char body[16];
            snprintf(body, sizeof body, "%s", a ? "ellipse1:2" : "ellipse2:1");
            row(c, "sag", body, n, "sag_percent", sagp);
            row(c, "sag", body, n, "area_percent", areap);
            row(c, "sag", body, n, "max_strain", smax);
        }
    printf("\n");
    return 0;
}

static int fold(CalCtx *c)
{
    SimParams sp = c->app->sim;
    double x[3] = {0.0, 1.0, 0.5}, y[3] = {0.0, 0.0, -0.6};
    int32_t a[3] = {0, 1, 2}, b[3] = {1, 2, 0}, ta[1] = {0}, tb[1] = {1}, tc[1] = {2};
    double rest[3] = {1.0, 1.0, 1.0}, s0[1] = {0.4330127018922193};
    SimWorld *w = c->w;
    sim_world_clear(w);
    if (sim_world_set_nodes(w, x, y, sp.node_mass, 3, NULL) || sim_world_set_springs(w, a, b, rest, 3, NULL) ||
        sim_world_set_triangles(w, ta, tb, tc, s0, 1, NULL)) {
        fprintf(stderr, "metamorph: bench calibrate: fold: cannot set up the triangle\n");
        return 1;
    }
    sim_step_general(w, &sp, SIM_TERM_SPRING | SIM_TERM_AREA, SIM_INT_SYMPLECTIC_EULER, 0.001, 10000);
    double S = sim_triangle_area(w, 0, 1, 2);
    printf("fold (a triangle inside out, springs at rest length, 10 s): k_area / k_spring = %.2f: area %.4f "
           "(S0 %.4f): %s\n",
           sp.k_area / sp.k_spring, S, s0[0], fabs(S - s0[0]) < 1e-6 ? "unfolds" : "stays folded");
    row(c, "fold", "triangle", 1, "area_over_S0", S / s0[0]);
    return 0;
}

static int impact(CalCtx *c)
{
    SimParams sp = c->app->sim;
    const double r = sp.collide_radius, m = sp.node_mass;
    const double mu = m * (2.0 * m) / (m + 2.0 * m); /* the edge's middle carries 2 m */
    const double v_pass = r * sqrt(sp.k_collide / mu);
    printf("impact (a node head-on at an edge's middle): k_collide %g, radius %g L: the penalty stops it "
           "within the radius up to %.1f L/s\n",
           sp.k_collide, r, v_pass);
    row(c, "impact", "node_edge", 3, "v_pass_analytic", v_pass);
    printf("  closing speed L/s   closest / radius   through\n");
    SimWorld *w = c->w;
    for (int v10 = 50; v10 <= 400; v10 += 50) {
        double v = v10 / 10.0;
        /* the edge 0-1 along y = 0; node 2 above its middle, just outside the radius, with a
           partner 3 far above (an outline node is an edge's end; 3 never comes near) */
        double x[4] = {-0.5, 0.5, 0.0, 0.0}, y[4] = {0.0, 0.0, 1.01 * r, 50.0};
        int32_t ea[2] = {0, 2}, eb[2] = {1, 3};
        sim_world_clear(w);
        if (sim_world_set_nodes(w, x, y, m, 4, NULL) || sim_world_set_edges(w, ea, eb, 2, NULL)) {
            fprintf(stderr, "metamorph: bench calibrate: impact: cannot set up the nodes\n");
            return 1;
        }
        w->vy[2] = -v;
        double closest = INFINITY;
        int through = 0;
        for (int k = 0; k < 2000; k++) { /* 2 s: long enough to bounce or pass */
            sim_step_general(w, &sp, SIM_TERM_COLLIDE, SIM_INT_SYMPLECTIC_EULER, 0.001, 1);
            double d = w->py[2] - 0.5 * (w->py[0] + w->py[1]);
            closest = fabs(d) < closest ? fabs(d) : closest;
            through |= d < 0.0;
        }
        printf("  %17.1f   %16.3f   %s\n", v, closest / r, through ? "yes" : "no");
        char q[48];
        snprintf(q, sizeof q, "closest_over_radius_v%g", v);
        row(c, "impact", "node_edge", 3, q, closest / r);
    }
    return 0;
}

int bench_calibrate(int argc, char **argv)
{
    const char *csv = NULL;
    const ArgOpt opts[] = {
        {"--csv", ARG_STR, &csv, 0, 0, 0, "a file name", NULL},
    };
    const char *pos[1] = {NULL};
    const ArgSpec spec = {"bench calibrate", "bench calibrate [CONFIG] [--csv FILE]", opts,
                          (int)(sizeof opts / sizeof opts[0]), pos, 1, NULL};
    if (app_args(&spec, argc, argv))
        return 2;
    AppConfig app;
    Status st;
    st_clear(&st);
    if (app_config_load(&app, pos[0], &st)) {
        fprintf(stderr, "metamorph: %s\n", st.msg);
        return 2;
    }
    CalCtx c = {&app, body_work_create(), malloc(sizeof(BodyMesh)), sim_world_create(BODY_MAX_NODES, &st), NULL};
    int rc = 0;
    if (!c.bw || !c.mesh || !c.w) {
        fprintf(stderr, "metamorph: bench calibrate: out of memory\n");
        rc = 1;
        goto out;
    }
    if (csv) {
        c.csv = fopen(csv, "w");
        if (!c.csv) {
            fprintf(stderr, "metamorph: bench calibrate: %s: %s\n", csv, strerror(errno));
            rc = 1;
            goto out;
        }
        fprintf(c.csv, "benchmark,body,cells,quantity,value\n");
    }
    double T = NAN;
    rc = ring_down(&c, &T) || sag(&c) || fold(&c) || impact(&c);
    if (c.csv && fclose(c.csv) != 0 && !rc) {
        fprintf(stderr, "metamorph: bench calibrate: %s: %s\n", csv, strerror(errno));
        rc = 1;
    }
out:
    sim_world_destroy(c.w);
    free(c.mesh);
    body_work_destroy(c.bw);
    app_config_release(&app);
    return rc;
}
