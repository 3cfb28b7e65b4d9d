/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_sim.c - the soft-body simulator against closed forms and
 * invariants: damped oscillator and observed order, stability limit,
 * momentum, energy, terminal velocity, Coulomb stopping distance, an
 * inverted triangle, invalid bodies, stiff and extreme configs, scene steps
 * bit-identical to the general step, swimming and walking; the uphill
 * scene (a block holds or slides by friction against tan(slope), distance
 * counted up the slope) and the shore scene (lightened weight, drag and
 * friction together). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/rng.h"
#include "worker/sim/sim.h"
#include "worker/sim/sim_internal.h" /* sim_cpu_has_avx2 */

static SimWorld *W;
static SimParams P;

static int setup(void **state)
{
    (void)state;
    W = sim_world_create(SIM_MAX_NODES, NULL);
    sim_params_default(&P);
    return W ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    sim_world_destroy(W);
    return 0;
}

static int sanitized(void)
{
    const char *s = getenv("MM_SANITIZED");
    return s && *s && strcmp(s, "0") != 0;
}

/* Two unit masses joined by one spring along x, stretched by u0. */
static void two_masses(SimWorld *w, double rest, double u0)
{
    double x[2] = {0.0, rest + u0}, y[2] = {0.0, 0.0};
    int32_t a[1] = {0}, b[1] = {1};
    double r[1] = {rest};
    sim_world_clear(w);
    assert_int_equal(sim_world_set_nodes(w, x, y, 1.0, 2, NULL), 0);
    assert_int_equal(sim_world_set_springs(w, a, b, r, 1, NULL), 0);
}

/* Closed form of the relative coordinate u'' + 2 g u' + w0^2 u = 0 with
 * u(0) = u0, u'(0) = 0: for unit masses w0^2 = 2k, g = c (reduced mass 1/2). */
static double damped_u(double k, double c, double u0, double t)
{
    double w0 = sqrt(2.0 * k), g = c, wd = sqrt(w0 * w0 - g * g);
    return exp(-g * t) * (u0 * cos(wd * t) + g * u0 / wd * sin(wd * t));
}

static double oscillator_error(SimIntegrator integ, double h, double T)
{
    SimParams p = P;
    p.k_spring = 50.0;
    p.c_spring = 1.0;
    p.c_body = 0.0; /* the closed form has the spring's damping only */
    two_masses(W, 1.0, 0.1);
    int n = (int)llround(T / h);
    sim_step_general(W, &p, SIM_TERM_SPRING, integ, h, n);
    double u = W->px[1] - W->px[0] - 1.0;
    return fabs(u - damped_u(p.k_spring, p.c_spring, 0.1, n * h));
}

static void test_sim_damped_oscillator_matches_closed_form_and_order(void **state)
{
    (void)state;
    struct {
        SimIntegrator integ;
        double h, order, tol_at_h;
    } cases[] = {
        /* tol_at_h: the error at the finest step, from the leading term (w0 h)^p
           with w0 = 10 rad/s over 1 s, times ~2 for the constant. */
        {SIM_INT_SYMPLECTIC_EULER, 1e-3, 1.0, 2e-3},
        {SIM_INT_RK4, 1e-2, 4.0, 1e-5},
        {SIM_INT_BACKWARD_EULER, 1e-3, 1.0, 3e-3},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double e1 = oscillator_error(cases[i].integ, 4.0 * cases[i].h, 1.0);
        double e2 = oscillator_error(cases[i].integ, 2.0 * cases[i].h, 1.0);
        double e3 = oscillator_error(cases[i].integ, cases[i].h, 1.0);
        double order = log2(e2 / e3);
        print_message("%s: errors %.3e %.3e %.3e, observed order %.2f (%.2f from coarser)\n",
                      sim_integrator_name(cases[i].integ), e1, e2, e3, order, log2(e1 / e2));
        assert_true(e3 < cases[i].tol_at_h);
        /* observed order within 0.3 of the theoretical: the next term of the error
           expansion is O(h) smaller, ~0.1-0.2 at these steps */
        assert_true(fabs(order - cases[i].order) < 0.3);
    }
}

/* Runs a perturbed 2-mass oscillator for 200 periods; reports blow-up. */
static int blows_up(SimIntegrator integ, double c, double h)
{
    SimParams p = P;
    p.k_spring = 1000.0;
    p.c_spring = c;
    p.c_body = 0.0; /* the limit is the springs' (implicit body damping moves it) */
    two_masses(W, 1.0, 0.01);
    int n = (int)(200.0 * (2.0 * 3.14159265358979323846 / sqrt(2.0 * p.k_spring)) / h);
    unsigned f = sim_step_general(W, &p, SIM_TERM_SPRING, integ, h, n);
    double u = fabs(W->px[1] - W->px[0] - 1.0);
    /* below the limit the amplitude stays within u0 / sqrt(1 - (w h / 2)^2) = 3.2 u0 at
       0.95 h_crit; above it grows geometrically (x 1e4 and more over 200 periods) */
    return f != 0 || !(u < 10.0 * 0.01);
}

static void test_sim_stable_below_and_divergent_above_critical_step(void **state)
{
    (void)state;
    double cs[] = {0.0, 5.0};
    SimIntegrator ints[] = {SIM_INT_SYMPLECTIC_EULER, SIM_INT_RK4};
    for (int ic = 0; ic < 2; ic++)
        for (int ii = 0; ii < 2; ii++) {
            SimParams p = P;
            p.k_spring = 1000.0;
            p.c_spring = cs[ic];
            p.c_body = 0.0; /* the estimate is the springs' (implicit body damping moves the limit) */
            p.k_collide = 0.0;
            two_masses(W, 1.0, 0.01);
            double hc = sim_critical_dt(W, &p, SIM_SCENE_WATER, ints[ii]);
            /* 2-mass: w_max = sqrt(2k/m) exactly (power iteration on a rank-1 operator) */
            double wm = sim_w_max(W, &p, SIM_SCENE_WATER, NULL);
            assert_true(fabs(wm - sqrt(2.0 * p.k_spring)) < 1e-9 * wm);
            print_message("%s c=%g: h_crit %.6f s\n", sim_integrator_name(ints[ii]), cs[ic], hc);
            assert_false(blows_up(ints[ii], cs[ic], 0.95 * hc));
            assert_true(blows_up(ints[ii], cs[ic], 1.05 * hc));
        }
}

static void random_body(SimWorld *w, int rows, int cols, uint64_t seed)
{
    Rng r;
    rng_stream(&r, 42, 0, seed, RNG_PURPOSE_TEST);
    assert_int_equal(sim_build_lattice(w, &P, rows, cols, 0.15, &r, NULL), 0);
}

static void momenta(const SimWorld *w, double *px, double *py, double *L)
{
    *px = *py = *L = 0.0;
    for (int i = 0; i < w->n_nodes; i++) {
        *px += w->mass[i] * w->vx[i];
        *py += w->mass[i] * w->vy[i];
        *L += w->mass[i] * (w->px[i] * w->vy[i] - w->py[i] * w->vx[i]);
    }
}

static void test_sim_free_body_conserves_momentum(void **state)
{
    (void)state;
    random_body(W, 8, 8, 1);
    /* give it a spin and a drift so that the momenta are not trivially zero */
    for (int i = 0; i < W->n_nodes; i++) {
        W->vx[i] = 0.3 - 0.2 * W->py[i];
        W->vy[i] = -0.1 + 0.2 * W->px[i];
    }
    double p0x, p0y, L0;
    momenta(W, &p0x, &p0y, &L0);
    unsigned terms = SIM_TERM_SPRING | SIM_TERM_ACTUATION | SIM_TERM_AREA;
    unsigned f = sim_step_general(W, &P, terms, SIM_INT_SYMPLECTIC_EULER, 0.005, 2000);
    assert_int_equal(f, 0);
    double p1x, p1y, L1;
    momenta(W, &p1x, &p1y, &L1);
    print_message("momentum drift %.2e %.2e, angular %.2e (of %.3g)\n", p1x - p0x, p1y - p0y, L1 - L0, L0);
    /* internal forces cancel pairwise up to rounding: 2000 steps x ~1e-13 per step */
    assert_true(fabs(p1x - p0x) < 1e-10 && fabs(p1y - p0y) < 1e-10);
    /* semi-implicit Euler conserves angular momentum exactly for torque-free
       forces (L_{n+1} = L_n + h sum x_n x F(x_n)); rounding only */
    assert_true(fabs(L1 - L0) < 1e-10 * (1.0 + fabs(L0)));
}

/* Body damping ([sim] c_body) takes out deformation only: the momenta of
 * a drifting, spinning, wobbling free body are kept as exactly as without
 * it, while the wobble (kinetic energy relative to the rigid motion)
 * decays, here after 2 s at c_body = 3 /s to less than a hundredth of the
 * undamped body's. */
static double wobble_energy(const SimWorld *w)
{
    double M = 0, cx = 0, cy = 0, ux = 0, uy = 0, L = 0, I = 0, e = 0;
    for (int i = 0; i < w->n_nodes; i++) {
        M += w->mass[i], cx += w->mass[i] * w->px[i], cy += w->mass[i] * w->py[i];
        ux += w->mass[i] * w->vx[i], uy += w->mass[i] * w->vy[i];
    }
    cx /= M, cy /= M, ux /= M, uy /= M;
    for (int i = 0; i < w->n_nodes; i++) {
        double rx = w->px[i] - cx, ry = w->py[i] - cy;
        L += w->mass[i] * (rx * (w->vy[i] - uy) - ry * (w->vx[i] - ux));
        I += w->mass[i] * (rx * rx + ry * ry);
    }
    for (int i = 0; i < w->n_nodes; i++) {
        double gx = ux - (L / I) * (w->py[i] - cy), gy = uy + (L / I) * (w->px[i] - cx);
        e += 0.5 * w->mass[i] * ((w->vx[i] - gx) * (w->vx[i] - gx) + (w->vy[i] - gy) * (w->vy[i] - gy));
    }
    return e;
}

static void test_sim_body_damping_keeps_momenta_damps_wobble(void **state)
{
    (void)state;
    double wob[2];
    for (int damped = 0; damped < 2; damped++) {
        SimParams p = P;
        p.c_body = damped ? 3.0 : 0.0;
        random_body(W, 8, 8, 1);
        for (int i = 0; i < W->n_nodes; i++) { /* drift, spin, and a wobble */
            W->vx[i] = 0.3 - 0.2 * W->py[i] + 0.5 * sin(3.0 * W->py[i]);
            W->vy[i] = -0.1 + 0.2 * W->px[i] + 0.5 * cos(2.0 * W->px[i]);
        }
        double p0x, p0y, L0;
        momenta(W, &p0x, &p0y, &L0);
        unsigned f = sim_step_general(W, &p, SIM_TERM_SPRING | SIM_TERM_AREA, SIM_INT_SYMPLECTIC_EULER, 0.005, 400);
        assert_int_equal(f, 0);
        double p1x, p1y, L1;
        momenta(W, &p1x, &p1y, &L1);
        wob[damped] = wobble_energy(W);
        print_message("c_body %g: momentum drift %.2e %.2e, angular %.2e (of %.3g); wobble energy %.3g\n",
                      p.c_body, p1x - p0x, p1y - p0y, L1 - L0, L0, wob[damped]);
        /* as test_sim_free_body_conserves_momentum: rounding only */
        assert_true(fabs(p1x - p0x) < 1e-10 && fabs(p1y - p0y) < 1e-10);
        assert_true(fabs(L1 - L0) < 1e-10 * (1.0 + fabs(L0)));
    }
    /* exp(-2 c_body t) ~ 6e-6 for a mode slow enough to feel only c_body;
       the bound leaves room for the modes the springs exchange energy with */
    assert_true(wob[1] < 0.01 * wob[0]);
}

static void test_sim_undamped_energy_bounded_without_drift(void **state)
{
    (void)state;
    SimParams p = P;
    p.c_spring = 0.0;
    p.c_body = 0.0; /* undamped */
    random_body(W, 6, 6, 2);
    for (int i = 0; i < W->n_nodes; i++) /* squeeze: potential energy to start */
        W->px[i] *= 0.97;
    unsigned terms = SIM_TERM_SPRING | SIM_TERM_AREA;
    double e0 = sim_energy(W, &p, terms);
    double h = 0.25 * sim_critical_dt(W, &p, SIM_SCENE_WATER, SIM_INT_SYMPLECTIC_EULER);
    double max_first = 0.0, max_last = 0.0;
    for (int k = 0; k < 400; k++) {
        sim_step_general(W, &p, terms, SIM_INT_SYMPLECTIC_EULER, h, 50);
        double err = fabs(sim_energy(W, &p, terms) - e0) / e0;
        if (k < 200)
            max_first = fmax(max_first, err);
        else
            max_last = fmax(max_last, err);
    }
    print_message("energy error: max %.3e in first half, %.3e in second half\n", max_first, max_last);
    /* semi-implicit Euler conserves a shadow energy that differs from E by O(h): for
       an oscillator |E - E~| / E <= w h / 2, so the error is bounded by w_max h / 2
       (0.25 here; measured ~0.05-0.06, since most energy sits in slower modes), and
       it oscillates: the second half is no worse than 1.5x the first (no drift) */
    double bound = 0.5 * sim_w_max(W, &p, SIM_SCENE_WATER, NULL) * h;
    assert_true(max_first < bound && max_last < bound);
    assert_true(max_last < 1.5 * max_first + 1e-12);
}

static void test_sim_terminal_velocity_under_drag(void **state)
{
    (void)state;
    SimParams p = P;
    /* a horizontal edge (two unit masses, length 1) falling broadside under gravity:
       weight 2 m g = C_n len v^2, so v_t = sqrt(2 g / C_n) */
    two_masses(W, 1.0, 0.0);
    int32_t a[1] = {0}, b[1] = {1};
    assert_int_equal(sim_world_set_edges(W, a, b, 1, NULL), 0);
    unsigned terms = SIM_TERM_SPRING | SIM_TERM_GRAVITY | SIM_TERM_DRAG;
    sim_step_general(W, &p, terms, SIM_INT_SYMPLECTIC_EULER, 1e-3, 20000);
    double vt = sqrt(2.0 * p.gravity / p.drag_normal);
    print_message("terminal velocity %.6f, closed form %.6f\n", -W->vy[0], vt);
    /* 20 s is > 30 relaxation times (v_t / g = 0.2 s): converged to ~1e-12; the
       step biases v by O(h) ~ 1e-3 relative at most */
    assert_true(fabs(-W->vy[0] - vt) < 1e-3 * vt);
    /* and the tangential coefficient alone sets the speed edge-on */
    double x[2] = {0.0, 0.0}, y[2] = {0.0, 1.0};
    sim_world_set_nodes(W, x, y, 1.0, 2, NULL);
    double r[1] = {1.0};
    sim_world_set_springs(W, a, b, r, 1, NULL);
    sim_world_set_edges(W, a, b, 1, NULL);
    sim_step_general(W, &p, terms, SIM_INT_SYMPLECTIC_EULER, 1e-3, 40000);
    double vtt = sqrt(2.0 * p.gravity / p.drag_tangential);
    print_message("edge-on terminal velocity %.6f, closed form %.6f\n", -W->vy[0], vtt);
    assert_true(fabs(-W->vy[0] - vtt) < 1e-3 * vtt);
}

static void test_sim_coulomb_block_stopping_distance(void **state)
{
    (void)state;
    SimParams p = P;
    double mu = 0.5, v0 = 2.0, h = 1e-3;
    p.friction = mu;
    /* one node resting on the rigid ground */
    double x[1] = {0.0}, y[1] = {0.0};
    sim_world_clear(W);
    sim_world_set_nodes(W, x, y, 1.0, 1, NULL);
    W->vx[0] = v0;
    unsigned terms = SIM_TERM_GRAVITY | SIM_TERM_GROUND | SIM_TERM_FRICTION;
    int steps = 0;
    while (W->vx[0] > 0.0 && steps < 100000) {
        sim_step_general(W, &p, terms, SIM_INT_SYMPLECTIC_EULER, h, 1);
        steps++;
    }
    double d = W->px[0], d_exact = v0 * v0 / (2.0 * mu * p.gravity);
    print_message("stopping distance %.6f, v0^2/(2 mu g) = %.6f (%.3f %%)\n", d, d_exact,
                  100.0 * (d - d_exact) / d_exact);
    /* the bound: 1 %; the discretisation error is h v0 / 2 / d ~ 0.1 % */
    assert_true(fabs(d - d_exact) < 0.01 * d_exact);
    /* and it stays stopped (static friction sticks exactly) */
    double xs = W->px[0];
    sim_step_general(W, &p, terms, SIM_INT_SYMPLECTIC_EULER, h, 1000);
    assert_true(W->px[0] == xs);
}

/* The ground is rigid and the contact inelastic (sim_kernel.inl,
 * ground_contact): a node dropped from 1 L lands and stays on y = 0, never
 * below it (to rounding), with no bounce, at any step, including steps far
 * longer than the fall (no contact stiffness, so no step limit). */
static void test_sim_ground_is_rigid_and_inelastic(void **state)
{
    (void)state;
    const unsigned terms = SIM_TERM_GRAVITY | SIM_TERM_GROUND | SIM_TERM_FRICTION;
    const double hs[] = {1e-4, 1e-3, 0.01, 0.1, 1.0};
    for (int k = 0; k < 5; k++) {
        double x[1] = {0.0}, y[1] = {1.0};
        sim_world_clear(W);
        sim_world_set_nodes(W, x, y, 1.0, 1, NULL);
        int landed = -1, n = (int)ceil(3.0 / hs[k]);
        double ymin = INFINITY, vmax_after = 0.0;
        for (int s = 0; s < n; s++) {
            sim_step_general(W, &P, terms, SIM_INT_SYMPLECTIC_EULER, hs[k], 1);
            ymin = fmin(ymin, W->py[0]);
            if (landed < 0 && W->py[0] <= 0.0)
                landed = s;
            if (landed >= 0 && s > landed)
                vmax_after = fmax(vmax_after, fabs(W->vy[0]));
        }
        print_message("h %g s: lands at step %d, lowest y %.3g, largest |v_y| after landing %.3g\n", hs[k],
                      landed, ymin, vmax_after);
        assert_true(landed >= 0);
        /* -y/h * h may round: within a few ulps of 0, never a penetration */
        assert_true(ymin >= -1e-15);
        /* landed means stopped: the next steps only cancel gravity's kick to rounding */
        assert_true(vmax_after <= 1e-12);
        assert_true(fabs(W->py[0]) <= 1e-15);
    }
}

/* Friction is bounded by the same step's normal impulse: a node landing at
 * v_y = -V while sliding at v_x = U loses min(U, mu V) of its slide in the
 * landing step (an impact can stop a foot), then only mu g h per step. */
static void test_sim_ground_friction_bounded_by_impact_impulse(void **state)
{
    (void)state;
    SimParams p = P;
    p.friction = 0.5;
    p.gravity = 0.0; /* the impact alone */
    const unsigned terms = SIM_TERM_GRAVITY | SIM_TERM_GROUND | SIM_TERM_FRICTION;
    const double U[2] = {3.0, 0.5}, V = 2.0, h = 1e-3;
    for (int c = 0; c < 2; c++) {
        double x[1] = {0.0}, y[1] = {0.5 * V * h}; /* reaches the ground within the step */
        sim_world_clear(W);
        sim_world_set_nodes(W, x, y, 1.0, 1, NULL);
        W->vx[0] = U[c];
        W->vy[0] = -V;
        sim_step_general(W, &p, terms, SIM_INT_SYMPLECTIC_EULER, h, 1);
        /* the impulse is J = -y_end / h = V - y0 / h = 1.5 m/s-units; friction takes mu J */
        double J = V - y[0] / h, want = fmax(0.0, U[c] - p.friction * J);
        print_message("slide %.2f -> %.6f after the impact (want %.6f); on the ground: y %.3g, v_y %.3g\n",
                      U[c], W->vx[0], want, W->py[0], W->vy[0]);
        /* exact arithmetic of one step: tolerance of a few roundings of O(1) values */
        assert_true(fabs(W->vx[0] - want) < 1e-12);
        assert_true(fabs(W->py[0]) < 1e-15);
    }
}

/* A body set down on the ground without actuation settles and stays put:
 * static friction holds every node, so the contact itself makes no creep.
 * The body is damped hard (c_body = 20 /s) so that its elastic ringing,
 * which rocks an undamped body on its contact nodes forever, is gone after
 * the 30 s it is given to settle. resting_dx: the displacement over the
 * evaluation of that damped, unactuated 6x6 body set down in scene under p
 * (flags must be 0). */
static double resting_dx(SimScene scene, SimParams p)
{
    p.amplitude = 0.0;
    p.c_body = 20.0;
    p.warmup = 30.0;
    SimRunResult out;
    Status st;
    random_body(W, 6, 6, 11);
    assert_int_equal(sim_run_locomotion(W, scene, &p, NULL, &out, &st), 0);
    print_message("unactuated 6x6 body, %s: dx over the evaluation %.3g L, flags %u\n",
                  sim_scene_name(scene), out.dx, out.flags);
    assert_int_equal(out.flags, 0);
    assert_true(out.distance == 0.0 || out.distance == fabs(out.dx) || out.distance == out.dx);
    return out.dx;
}

static void test_sim_body_at_rest_on_ground_does_not_creep(void **state)
{
    (void)state;
    /* 1e-9 L is far below any gait (the least random walker goes ~1 L) */
    assert_true(fabs(resting_dx(SIM_SCENE_LAND, P)) < 1e-9);
}

static void test_sim_inverted_triangle_recovers(void **state)
{
    (void)state;
    /* rest triangle (0,0) (1,0) (0.5,0.866): S0 > 0; start with c mirrored below */
    double x[3] = {0.0, 1.0, 0.5}, y[3] = {0.0, 0.0, -0.6};
    int32_t a[3] = {0, 1, 2}, b[3] = {1, 2, 0}, ta[1] = {0}, tb[1] = {1}, tc[1] = {2};
    double rest[3] = {1.0, 1.0, 1.0}, s0[1] = {0.4330127018922193};
    sim_world_clear(W);
    sim_world_set_nodes(W, x, y, 1.0, 3, NULL);
    sim_world_set_springs(W, a, b, rest, 3, NULL);
    sim_world_set_triangles(W, ta, tb, tc, s0, 1, NULL);
    assert_true(sim_triangle_area(W, 0, 1, 2) < 0.0);
    sim_step_general(W, &P, SIM_TERM_SPRING | SIM_TERM_AREA, SIM_INT_SYMPLECTIC_EULER, 0.002, 5000);
    double S = sim_triangle_area(W, 0, 1, 2);
    print_message("area after 10 s: %.6f (S0 %.6f)\n", S, s0[0]);
    /* damped for 10 s (>> 1/c_eff): at rest within 1e-6 */
    assert_true(fabs(S - s0[0]) < 1e-6);
}

static void test_sim_invalid_bodies_are_flagged(void **state)
{
    (void)state;
    SimRunResult out;
    Status st;
    for (int n = 0; n <= 2; n++) {
        double x[2] = {0.0, 1.0}, y[2] = {0.0, 0.0};
        sim_world_clear(W);
        sim_world_set_nodes(W, x, y, 1.0, n, NULL);
        assert_int_equal(sim_run_locomotion(W, SIM_SCENE_LAND, &P, NULL, &out, &st), 0);
        assert_true(out.flags & SIM_FLAG_INVALID_BODY);
        assert_true(out.distance == 0.0);
    }
    /* collinear: a 1 x 5 line has springs but no triangle */
    assert_int_equal(sim_build_lattice(W, &P, 1, 5, 0.0, NULL, NULL), 0);
    assert_int_equal(W->n_tris, 0);
    assert_int_equal(sim_run_locomotion(W, SIM_SCENE_WATER, &P, NULL, &out, &st), 0);
    assert_true(out.flags & SIM_FLAG_INVALID_BODY);
    assert_true(out.distance == 0.0);
    /* the disc scene is not a locomotion scene */
    random_body(W, 3, 3, 3);
    assert_int_equal(sim_run_locomotion(W, SIM_SCENE_DISC, &P, NULL, &out, &st), ST_INVALID);
}

static void test_sim_nonfinite_state_is_flagged_not_crashed(void **state)
{
    (void)state;
    random_body(W, 4, 4, 4);
    W->vx[3] = NAN;
    unsigned f = sim_water_step(W, &P, SIM_INT_SYMPLECTIC_EULER, 0.005, 100);
    assert_true(f & SIM_FLAG_NONFINITE);
    /* a forced step far above the limit with the limit check bypassed (general step):
       explodes, and is reported as non-finite or strain, never a huge distance */
    random_body(W, 4, 4, 4);
    f = sim_water_step(W, &P, SIM_INT_SYMPLECTIC_EULER, 0.2, 200);
    assert_true(f & (SIM_FLAG_NONFINITE | SIM_FLAG_STRAIN));
}

static double run_distance(SimScene scene, const SimParams *p, int rows, uint64_t seed, SimRunResult *out)
{
    random_body(W, rows, rows, seed);
    Status st;
    int rc = sim_run_locomotion(W, scene, p, NULL, out, &st);
    if (rc)
        print_message("run: %s\n", st.msg);
    assert_int_equal(rc, 0);
    return out->distance;
}

static void test_sim_stiff_and_extreme_configs(void **state)
{
    (void)state;
    SimRunResult out;
    Status st;
    SimParams p = P;
    p.eval_time = sanitized() ? 1.0 : 3.0;
    run_distance(SIM_SCENE_LAND, &p, 6, 5, &out);
    double h_default = out.dt;
    assert_int_equal(out.flags, 0);

    /* stiff: k x 100 -> the step shrinks by ~sqrt(100) (the area term and ground do not
       scale, so a bit less); still valid */
    SimParams s = p;
    s.k_spring *= 100.0;
    s.dt_max = 1.0;
    p.dt_max = 1.0;
    run_distance(SIM_SCENE_LAND, &p, 6, 5, &out);
    double h_free = out.dt;
    run_distance(SIM_SCENE_LAND, &s, 6, 5, &out);
    print_message("stiff: step %.3g ms vs %.3g ms (default %.3g ms)\n", 1e3 * out.dt, 1e3 * h_free,
                  1e3 * h_default);
    assert_int_equal(out.flags, 0);
    assert_true(out.dt < h_free / 5.0 && out.dt > h_free / 12.0);

    /* c = 0: no damping, still valid and finite */
    s = p;
    s.c_spring = 0.0;
    run_distance(SIM_SCENE_WATER, &s, 6, 5, &out);
    assert_int_equal(out.flags, 0);
    assert_true(isfinite(out.distance));

    /* huge c: the step follows the damping limit h < 2/c_rate and the run stays valid */
    s = p;
    s.c_spring = 200.0;
    s.eval_time = 0.5;
    s.warmup = 0.2;
    random_body(W, 4, 4, 5); /* the body the run starts from, whose limit chose its step */
    double hc = sim_critical_dt(W, &s, SIM_SCENE_WATER, SIM_INT_SYMPLECTIC_EULER);
    run_distance(SIM_SCENE_WATER, &s, 4, 5, &out);
    print_message("huge c: step %.3g ms, limit %.3g ms\n", 1e3 * out.dt, 1e3 * hc);
    assert_int_equal(out.flags, 0);
    assert_true(out.dt <= s.dt_safety * hc * (1 + 1e-12));

    /* a forced huge step is refused with the limit named */
    s = p;
    s.dt_fixed = 0.1;
    random_body(W, 6, 6, 5);
    assert_int_equal(sim_run_locomotion(W, SIM_SCENE_LAND, &s, NULL, &out, &st), ST_CONFIG);
    print_message("refused: %s\n", st.msg);
    assert_non_null(strstr(st.msg, "stability limit"));

    /* a period shorter than 20 steps: the chosen step shrinks to T/20; a forced step
       that would give fewer steps per period is refused */
    s = p;
    s.period_min = s.period_max = 0.05;
    run_distance(SIM_SCENE_WATER, &s, 4, 5, &out);
    assert_true(out.dt <= 0.05 / 20 * (1 + 1e-12));
    s.dt_fixed = 0.004;
    random_body(W, 4, 4, 5);
    assert_int_equal(sim_run_locomotion(W, SIM_SCENE_WATER, &s, NULL, &out, &st), ST_CONFIG);
    assert_non_null(strstr(st.msg, "steps_per_period"));
}

static int same_state(const SimWorld *a, const SimWorld *b)
{
    size_t n = (size_t)a->n_nodes * sizeof(double);
    return a->n_nodes == b->n_nodes && memcmp(a->px, b->px, n) == 0 && memcmp(a->py, b->py, n) == 0 &&
           memcmp(a->vx, b->vx, n) == 0 && memcmp(a->vy, b->vy, n) == 0;
}

static void test_sim_scene_steps_bit_identical_to_general(void **state)
{
    (void)state;
    SimWorld *g = sim_world_create(SIM_MAX_NODES, NULL);
    assert_non_null(g);
    SimIntegrator ints[] = {SIM_INT_SYMPLECTIC_EULER, SIM_INT_RK4, SIM_INT_BACKWARD_EULER};
    for (int cb = 0; cb < 2; cb++) /* without and with body damping */
        for (int ii = 0; ii < 3; ii++) {
            SimParams p = P;
            p.c_body = cb ? 2.0 : P.c_body;
            int steps = ints[ii] == SIM_INT_BACKWARD_EULER ? 100 : 600;
            random_body(W, 8, 8, 6);
            random_body(g, 8, 8, 6);
            sim_water_step(W, &p, ints[ii], 0.005, steps);
            sim_step_general(g, &p, SIM_TERMS_WATER, ints[ii], 0.005, steps);
            assert_true(same_state(W, g));
            random_body(W, 8, 8, 6);
            random_body(g, 8, 8, 6);
            for (int i = 0; i < W->n_nodes; i++) {
                W->py[i] += 0.02; /* start just above the ground */
                g->py[i] += 0.02;
            }
            sim_land_step(W, &p, ints[ii], 0.005, steps);
            sim_step_general(g, &p, SIM_TERMS_LAND, ints[ii], 0.005, steps);
            assert_true(same_state(W, g));
        }
    /* disc scene = general step with springs + viscosity at the disc constants */
    SimParams q = P;
    q.k_spring = P.disc_k;
    q.c_spring = P.disc_c;
    random_body(W, 8, 8, 7);
    random_body(g, 8, 8, 7);
    sim_disc_step(W, &P, 300);
    sim_step_general(g, &q, SIM_TERMS_DISC, SIM_INT_SYMPLECTIC_EULER, P.disc_dt, 300);
    assert_true(same_state(W, g));
    /* and the unused terms really matter when switched on (the test can fail) */
    random_body(W, 8, 8, 6);
    random_body(g, 8, 8, 6);
    sim_water_step(W, &P, SIM_INT_SYMPLECTIC_EULER, 0.005, 100);
    sim_step_general(g, &P, SIM_TERMS_WATER | SIM_TERM_GRAVITY, SIM_INT_SYMPLECTIC_EULER, 0.005, 100);
    assert_false(same_state(W, g));
    sim_world_destroy(g);
}

/* ---- uphill and shore ---------------------------------------------------- */

/* One node on the slope: held by friction when mu >= tan(slope), else
 * sliding down with a = g (sin - mu cos), x = -a t^2 / 2. In the slope's
 * frame the kick gives the node u = -h g sin, v = -h g cos; the ground's
 * impulse is J = h g cos and friction takes mu J, so the hold is exact. */
static void test_sim_uphill_block_holds_or_slides_by_friction(void **state)
{
    (void)state;
    const unsigned terms = SIM_TERM_GRAVITY | SIM_TERM_GROUND | SIM_TERM_FRICTION | SIM_TERM_SLOPE;
    const double h = 1e-3, T = 2.0;
    const int n = (int)llround(T / h);
    SimParams p = P;
    p.slope = 20.0;
    const double th = p.slope * 3.14159265358979323846 / 180.0;
    const double mus[3] = {0.8, tan(th) + 1e-9, 0.2};
    for (int c = 0; c < 3; c++) {
        p.friction = mus[c];
        double x[1] = {0.0}, y[1] = {0.0};
        sim_world_clear(W);
        sim_world_set_nodes(W, x, y, 1.0, 1, NULL);
        sim_step_general(W, &p, terms, SIM_INT_SYMPLECTIC_EULER, h, n);
        double a = p.gravity * (sin(th) - mus[c] * cos(th));
        print_message("slope %.0f deg, mu %.4f (tan %.4f): x after %.0f s %.6g, y %.3g\n", p.slope,
                      mus[c], tan(th), T, W->px[0], W->py[0]);
        if (a <= 0.0) { /* static friction: not one ulp of creep */
            assert_true(W->px[0] == 0.0 && W->vx[0] == 0.0);
        } else {
            /* semi-implicit Euler under constant a: x_n = -a h^2 n (n + 1) / 2,
               i.e. the closed form times (1 + h / T): 5e-4 relative */
            double want = -0.5 * a * T * T;
            print_message("  sliding: closed form %.6f, relative error %.2e\n", want,
                          (W->px[0] - want) / want);
            assert_true(fabs(W->px[0] - want) < 1e-3 * fabs(want));
        }
        assert_true(fabs(W->py[0]) < 1e-15); /* on the slope, never into it */
    }
}

/* A whole body set down on the slope without actuation, friction above
 * tan(slope), stays: static friction holds every contact node (the body
 * damped hard, as on flat ground above). */
static void test_sim_uphill_body_at_rest_stays(void **state)
{
    (void)state;
    SimParams p = P;
    p.slope = 20.0;
    p.friction = 0.8; /* tan 20 deg = 0.364 */
    assert_true(fabs(resting_dx(SIM_SCENE_UPHILL, p)) < 1e-9); /* far below any gait, as on flat ground */
}

/* Distance is counted up the slope: a passive body on a frictionless slope
 * slides down and scores 0; on the mirrored slope (ground falling towards
 * +x) it slides towards +x and scores its displacement, which is the
 * closed form: the ground pushes only normal to it and friction is off,
 * so the centre of mass accelerates at g sin(slope) along x exactly
 * (internal forces and body damping cancel). Over the evaluation window
 * [w, w + e] from rest: dx = g sin(slope) ((w + e)^2 - w^2) / 2, to the
 * step's first-order error (h / (2w + e) and the window's ends rounded to
 * whole steps: ~0.5 % at the chosen step; tolerance 1 %). */
static void test_sim_uphill_distance_counts_up_the_slope(void **state)
{
    (void)state;
    SimParams p = P;
    p.amplitude = 0.0;
    p.friction = 0.0;
    p.eval_time = 2.0;
    double dx[2];
    for (int k = 0; k < 2; k++) {
        p.slope = k ? -10.0 : 10.0;
        SimRunResult out;
        Status st;
        random_body(W, 5, 5, 3);
        assert_int_equal(sim_run_locomotion(W, SIM_SCENE_UPHILL, &p, NULL, &out, &st), 0);
        assert_int_equal(out.flags, 0);
        double a = -p.gravity * sin(p.slope * 3.14159265358979323846 / 180.0);
        double w0 = p.warmup, w1 = p.warmup + p.eval_time;
        double want = 0.5 * a * (w1 * w1 - w0 * w0);
        print_message("slope %+.0f deg, frictionless: dx %.6f (closed form %.6f), distance %.6f\n",
                      p.slope, out.dx, want, out.distance);
        assert_true(fabs(out.dx - want) < 0.01 * fabs(want));
        assert_true(out.distance == (k ? out.dx : 0.0));
        dx[k] = out.dx;
    }
    assert_true(dx[0] < 0.0 && dx[1] > 0.0);
}

/* The shore: the water carries part of the weight and drags. (1) An edge
 * sinking broadside well above the ground reaches v_t = sqrt(2 g_s / C_n)
 * with the lightened gravity g_s = shore_gravity; (2) an edge lying along
 * the ground, pushed along itself at v0, stops under friction bounded by
 * the lightened weight and tangential drag together: M dv/dt = -mu M g_s
 * - C_t len v^2, so it slides D = ln(1 + b v0^2 / a) / (2 b) with a = mu
 * g_s, b = C_t len / M, shorter than friction alone, v0^2 / (2 a). */
static void test_sim_shore_drag_and_friction_together(void **state)
{
    (void)state;
    SimParams p = P;
    p.amplitude = 0.0;
    int32_t a[1] = {0}, b[1] = {1};
    double r[1] = {1.0};
    double x[2] = {0.0, 1.0}, y[2] = {100.0, 100.0};
    sim_world_clear(W);
    sim_world_set_nodes(W, x, y, 1.0, 2, NULL);
    sim_world_set_springs(W, a, b, r, 1, NULL);
    sim_world_set_edges(W, a, b, 1, NULL);
    sim_shore_step(W, &p, SIM_INT_SYMPLECTIC_EULER, 1e-3, 20000);
    double vt = sqrt(2.0 * p.shore_gravity / p.drag_normal);
    print_message("shore: sinking at %.6f, closed form %.6f (land's gravity would give %.6f)\n", -W->vy[0],
                  vt, sqrt(2.0 * p.gravity / p.drag_normal));
    /* as the water test: converged after > 30 relaxation times, O(h) bias */
    assert_true(W->py[0] > 1.0); /* still above the ground */
    assert_true(fabs(-W->vy[0] - vt) < 1e-3 * vt);

    const double mu = 0.5, v0 = 2.0, h = 1e-3;
    p.friction = mu;
    for (int drag = 0; drag < 2; drag++) {
        p.drag_tangential = drag ? 0.5 : 0.0;
        p.drag_normal = drag ? P.drag_normal : 0.0;
        double y0[2] = {0.0, 0.0};
        sim_world_clear(W);
        sim_world_set_nodes(W, x, y0, 1.0, 2, NULL);
        sim_world_set_springs(W, a, b, r, 1, NULL);
        sim_world_set_edges(W, a, b, 1, NULL);
        W->vx[0] = W->vx[1] = v0;
        int steps = 0;
        while (W->vx[0] > 0.0 && steps < 100000) {
            sim_shore_step(W, &p, SIM_INT_SYMPLECTIC_EULER, h, 1);
            steps++;
        }
        double A = mu * p.shore_gravity, B = p.drag_tangential * 1.0 / 2.0;
        double want = drag ? log(1.0 + B * v0 * v0 / A) / (2.0 * B) : v0 * v0 / (2.0 * A);
        print_message("shore slide (drag %s): %.6f, closed form %.6f (%.3f %%)\n", drag ? "on" : "off",
                      W->px[0], want, 100.0 * (W->px[0] - want) / want);
        /* as the Coulomb block: discretisation ~ h v0 / (2 D), 0.2 % at D ~ 0.6 L; tolerance 1 % */
        assert_true(fabs(W->px[0] - want) < 0.01 * want);
        assert_true(W->vx[1] == W->vx[0] && fabs(W->px[1] - W->px[0] - 1.0) < 1e-12); /* slid as one */
    }
}

/* The uphill and shore steps compute exactly their term sets: bit-identical
 * to the general step with those sets, for every integrator, without and
 * with body damping; and their extra terms do something (the test can fail). */
static void test_sim_uphill_and_shore_steps_bit_identical_to_general(void **state)
{
    (void)state;
    SimWorld *g = sim_world_create(SIM_MAX_NODES, NULL);
    assert_non_null(g);
    SimIntegrator ints[] = {SIM_INT_SYMPLECTIC_EULER, SIM_INT_RK4, SIM_INT_BACKWARD_EULER};
    unsigned (*step[2])(SimWorld *, const SimParams *, SimIntegrator, double, int) = {sim_uphill_step,
                                                                                     sim_shore_step};
    const unsigned terms[2] = {SIM_TERMS_UPHILL, SIM_TERMS_SHORE};
    for (int sc = 0; sc < 2; sc++)
        for (int cb = 0; cb < 2; cb++)
            for (int ii = 0; ii < 3; ii++) {
                SimParams p = P;
                p.c_body = cb ? 2.0 : P.c_body;
                int steps = ints[ii] == SIM_INT_BACKWARD_EULER ? 100 : 600;
                random_body(W, 8, 8, 6);
                random_body(g, 8, 8, 6);
                for (int i = 0; i < W->n_nodes; i++) {
                    W->py[i] += 0.02; /* start just above the ground */
                    g->py[i] += 0.02;
                }
                step[sc](W, &p, ints[ii], 0.005, steps);
                sim_step_general(g, &p, terms[sc], ints[ii], 0.005, steps);
                assert_true(same_state(W, g));
            }
    for (int sc = 0; sc < 2; sc++) {
        random_body(W, 8, 8, 6);
        random_body(g, 8, 8, 6);
        step[sc](W, &P, SIM_INT_SYMPLECTIC_EULER, 0.005, 100);
        sim_land_step(g, &P, SIM_INT_SYMPLECTIC_EULER, 0.005, 100);
        assert_false(same_state(W, g));
    }
    sim_world_destroy(g);
}

static void test_sim_disc_scene_relaxes_at_default_step(void **state)
{
    (void)state;
    /* a hexagonal patch of discs squeezed by 20 %: overdamped relaxation to rest
       lengths, no NaN, at the development step */
    assert_int_equal(sim_build_lattice(W, &P, 7, 7, 0.0, NULL, NULL), 0);
    for (int i = 0; i < W->n_nodes; i++) {
        W->px[i] *= 0.8;
        W->py[i] *= 0.8;
    }
    double hc = sim_critical_dt(W, &P, SIM_SCENE_DISC, SIM_INT_SYMPLECTIC_EULER);
    print_message("disc: dt %.3g s, explicit limit without viscosity %.3g s\n", P.disc_dt, hc);
    assert_int_equal(sim_disc_step(W, &P, 600), 0);
    double worst = 0.0;
    for (int s = 0; s < W->n_springs; s++) {
        double l = hypot(W->px[W->sb[s]] - W->px[W->sa[s]], W->py[W->sb[s]] - W->py[W->sa[s]]);
        worst = fmax(worst, fabs(l / W->rest[s] - 1.0));
    }
    print_message("disc: worst strain after 600 steps %.2e\n", worst);
    /* relaxation time ~ viscosity / k_eff ~ 0.2 s << 30 s: at rest to 1e-6 */
    assert_true(worst < 1e-6);
}

static void test_sim_w_max_within_gershgorin(void **state)
{
    (void)state;
    random_body(W, 16, 16, 8);
    double g;
    double wm = sim_w_max(W, &P, SIM_SCENE_WATER, &g);
    print_message("256 masses: w_max %.2f rad/s, Gershgorin %.2f, sqrt(k/m) %.2f\n", wm, g,
                  sqrt(P.k_spring));
    assert_true(wm <= g);
    /* lattice bodies: springs + area give 3.1-4.5 sqrt(k/m), collisions add to it */
    assert_true(wm > 2.4 * sqrt(P.k_spring) && wm < 5.0 * sqrt(P.k_spring));
}

/* Median distance over bodies; water or land with params p. */
static double median_distance(SimScene scene, const SimParams *p, int nb, int rows)
{
    double d[16];
    SimRunResult out;
    for (int i = 0; i < nb; i++) {
        d[i] = run_distance(scene, p, rows, 100 + (uint64_t)i, &out);
        assert_int_equal(out.flags, 0);
    }
    for (int i = 1; i < nb; i++) /* insertion sort */
        for (int j = i; j > 0 && d[j - 1] > d[j]; j--) {
            double t = d[j];
            d[j] = d[j - 1];
            d[j - 1] = t;
        }
    return nb % 2 ? d[nb / 2] : 0.5 * (d[nb / 2 - 1] + d[nb / 2]);
}

/* A strip 3 x 16 bent by one travelling wave (phase -2 pi x / length,
 * the bottom row half a period behind the top, the shortest period): an
 * undulating swimmer. Resistive force theory (Sfakiotakis & Tsakiris, the
 * paper's drag model) gives it a thrust proportional to C_n - C_t, so it
 * swims with C_t << C_n and hardly at all with C_t = C_n. */
static double undulation_distance(const SimParams *p)
{
    assert_int_equal(sim_build_lattice(W, p, 3, 16, 0.0, NULL, NULL), 0);
    const double pi = 3.14159265358979323846;
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
    for (int i = 0; i < W->n_nodes; i++) {
        xmin = W->px[i] < xmin ? W->px[i] : xmin;
        xmax = W->px[i] > xmax ? W->px[i] : xmax;
        ymin = W->py[i] < ymin ? W->py[i] : ymin;
        ymax = W->py[i] > ymax ? W->py[i] : ymax;
    }
    for (int i = 0; i < W->n_nodes; i++) {
        W->period[i] = p->period_min;
        W->phase[i] = -2.0 * pi * (W->px[i] - xmin) / (xmax - xmin) + pi * (W->py[i] - ymin) / (ymax - ymin);
    }
    SimRunResult out;
    Status st;
    int rc = sim_run_locomotion(W, SIM_SCENE_WATER, p, NULL, &out, &st);
    if (rc)
        print_message("run: %s\n", st.msg);
    assert_int_equal(rc, 0);
    assert_int_equal(out.flags, 0);
    return out.distance;
}

static void test_sim_undulation_swims_by_anisotropic_drag(void **state)
{
    (void)state;
    SimParams p = P;
    p.eval_time = sanitized() ? 3.0 : 10.0;
    double aniso = undulation_distance(&p);
    p.drag_tangential = p.drag_normal;
    double iso = undulation_distance(&p);
    p.drag_normal = p.drag_tangential = 0.0;
    double none = undulation_distance(&p);
    print_message("undulating strip: anisotropic %.4f L, isotropic %.4f L, no drag %.2e L\n", aniso, iso,
                  none);
    /* without drag there is no external force: the centre of mass cannot move
       (rounding only) */
    assert_true(none < 1e-9);
    /* measured 22.3 L against 1.48 L over 10 s at the default constants */
    assert_true(aniso > 2.0);
    assert_true(aniso > 5.0 * iso);
}

static void test_sim_random_body_walks_by_friction(void **state)
{
    (void)state;
    SimParams p = P;
    int nb = sanitized() ? 3 : 8;
    p.eval_time = sanitized() ? 3.0 : 10.0;
    double walk = median_distance(SIM_SCENE_LAND, &p, nb, 6);
    p.friction = 0.0;
    double slide = median_distance(SIM_SCENE_LAND, &p, nb, 6);
    print_message("land median distance: friction %.4f, frictionless %.2e\n", walk, slide);
    /* no friction: no horizontal external force, x of the centre of mass is fixed */
    assert_true(slide < 1e-9);
    assert_true(walk > 0.2);
}

/* Two 3 x 3 bodies in one world, B thrown at A at 3 L/s: only the
 * collision term keeps them apart. */
static void two_bodies(SimWorld *w)
{
    SimWorld *t = sim_world_create(16, NULL);
    assert_non_null(t);
    assert_int_equal(sim_build_lattice(t, &P, 3, 3, 0.0, NULL, NULL), 0);
    int n = t->n_nodes, ns = t->n_springs, nt = t->n_tris, ne = t->n_edges;
    double x[18], y[18], rest[40], s0[20];
    int32_t sa[40], sb[40], ta[20], tb[20], tc[20], ea[20], eb[20];
    for (int k = 0; k < 2; k++) {
        for (int i = 0; i < n; i++) {
            x[k * n + i] = t->px[i] + 3.5 * k;
            y[k * n + i] = t->py[i] + 0.6 * k; /* offset: an oblique hit */
        }
        for (int s = 0; s < ns; s++) {
            sa[k * ns + s] = t->sa[s] + k * n;
            sb[k * ns + s] = t->sb[s] + k * n;
            rest[k * ns + s] = t->rest[s];
        }
        for (int q = 0; q < nt; q++) {
            ta[k * nt + q] = t->ta[q] + k * n;
            tb[k * nt + q] = t->tb[q] + k * n;
            tc[k * nt + q] = t->tc[q] + k * n;
            s0[k * nt + q] = t->area0[q];
        }
        for (int e = 0; e < ne; e++) {
            ea[k * ne + e] = t->ea[e] + k * n;
            eb[k * ne + e] = t->eb[e] + k * n;
        }
    }
    sim_world_destroy(t);
    sim_world_clear(w);
    assert_int_equal(sim_world_set_nodes(w, x, y, 1.0, 2 * n, NULL), 0);
    assert_int_equal(sim_world_set_springs(w, sa, sb, rest, 2 * ns, NULL), 0);
    assert_int_equal(sim_world_set_triangles(w, ta, tb, tc, s0, 2 * nt, NULL), 0);
    assert_int_equal(sim_world_set_edges(w, ea, eb, 2 * ne, NULL), 0);
    for (int i = n; i < 2 * n; i++)
        w->vx[i] = -3.0;
}

/* One outline node thrown head-on at the middle of an outline edge of two
 * free nodes (bench calibrate's impact): the collision penalty stops it
 * within the radius below r sqrt(k / mu), mu = 2/3 of a node's mass, and
 * lets it through above; contact_d2_min holds the closest approach the
 * forces saw. Returns the closest |d| / r; *through when it crossed. */
static double impact(SimWorld *w, const SimParams *p, double v, int *through)
{
    double r = p->collide_radius;
    double x[4] = {-0.5, 0.5, 0.0, 0.0}, y[4] = {0.0, 0.0, 1.01 * r, 50.0};
    int32_t ea[2] = {0, 2}, eb[2] = {1, 3};
    sim_world_clear(w);
    assert_int_equal(sim_world_set_nodes(w, x, y, p->node_mass, 4, NULL), 0);
    assert_int_equal(sim_world_set_edges(w, ea, eb, 2, NULL), 0);
    w->vy[2] = -v;
    double closest = INFINITY;
    *through = 0;
    for (int k = 0; k < 2000; k++) {
        double d = w->py[2] - 0.5 * (w->py[0] + w->py[1]); /* the distance the forces see */
        closest = fabs(d) < closest ? fabs(d) : closest;
        *through |= d < 0.0;
        sim_step_general(w, p, SIM_TERM_COLLIDE, SIM_INT_SYMPLECTIC_EULER, 0.001, 1);
    }
    /* every distance the forces saw inside the radius, and only those, went into the minimum */
    assert_true(closest < r);
    assert_true(fabs(sqrt(w->contact_d2_min) - closest) < 1e-12);
    return closest / r;
}

static void test_sim_collision_stops_a_node_below_the_pass_speed(void **state)
{
    (void)state;
    SimParams p = P;
    p.collide_radius = 0.25;
    p.node_mass = 1.0;
    const double ks[2] = {2000.0, 8000.0};
    for (int j = 0; j < 2; j++) {
        p.k_collide = ks[j];
        double v_pass = p.collide_radius * sqrt(p.k_collide / (2.0 / 3.0)); /* 13.7, 27.4 L/s */
        int through;
        double slow = impact(W, &p, 0.9 * v_pass, &through);
        print_message("k_collide %g: pass speed %.1f L/s; at 0.9x closest %.3f r\n", p.k_collide, v_pass, slow);
        assert_false(through);
        assert_true(slow > 0.05 && slow < 0.2); /* energy balance: penetration v sqrt(mu / k) = 0.9 r */
        impact(W, &p, 1.1 * v_pass, &through);
        assert_true(through);
    }
    /* a world without contacts since it was cleared reports none */
    sim_world_clear(W);
    assert_true(isinf(W->contact_d2_min));
}

static void test_sim_collision_list_misses_no_contact(void **state)
{
    (void)state;
    SimWorld *b = sim_world_create(SIM_MAX_NODES, NULL);
    assert_non_null(b);
    unsigned terms = SIM_TERM_SPRING | SIM_TERM_AREA | SIM_TERM_COLLIDE;
    /* two bodies in one world: body damping (c_body) would take their
       approach for deformation of one body and damp it */
    SimParams base = P;
    base.c_body = 0.0;
    SimParams every = base;
    every.collide_skin = 1e-9; /* rebuilt at (almost) every step: the brute-force answer */
    two_bodies(W);
    two_bodies(b);
    int64_t r0 = W->n_rebuilds, r1 = b->n_rebuilds;
    sim_step_general(W, &base, terms, SIM_INT_SYMPLECTIC_EULER, 0.002, 1000);
    sim_step_general(b, &every, terms, SIM_INT_SYMPLECTIC_EULER, 0.002, 1000);
    double worst = 0.0;
    for (int i = 0; i < W->n_nodes; i++)
        worst = fmax(worst, fmax(fabs(W->px[i] - b->px[i]), fabs(W->py[i] - b->py[i])));
    print_message("list rebuilds %ld vs %ld; largest position difference %.2e\n", (long)(W->n_rebuilds - r0),
                  (long)(b->n_rebuilds - r1), worst);
    /* same contacts; only the summation order of contact forces may differ
       (rounding, ~1e-15, grown by a non-chaotic 2 s collision); measured: equal */
    assert_true(worst < 1e-9);
    assert_true(W->n_rebuilds - r0 < (b->n_rebuilds - r1) / 4);
    /* and the collision mattered: without it B passes through A */
    SimParams off = base;
    off.k_collide = 0.0;
    two_bodies(b);
    sim_step_general(b, &off, terms, SIM_INT_SYMPLECTIC_EULER, 0.002, 1000);
    double mean_b_with = 0.0, mean_b_without = 0.0;
    for (int i = 9; i < 18; i++) {
        mean_b_with += W->px[i] / 9.0;
        mean_b_without += b->px[i] / 9.0;
    }
    print_message("body B mean x after 2 s: %.3f with collisions, %.3f without\n", mean_b_with, mean_b_without);
    assert_true(mean_b_with - mean_b_without > 1.0);
    sim_world_destroy(b);
}

/* Everything a step or a force evaluation writes, bit for bit: state,
 * forces, actuation, the collision list and its rebuild count. */
static int same_everything(const SimWorld *a, const SimWorld *b)
{
    size_t n = (size_t)a->n_nodes * sizeof(double);
    size_t np = (size_t)a->n_pairs * sizeof(int32_t);
    return same_state(a, b) && memcmp(a->fx, b->fx, n) == 0 && memcmp(a->fy, b->fy, n) == 0 &&
           memcmp(a->act, b->act, n) == 0 && a->t == b->t && a->n_pairs == b->n_pairs &&
           memcmp(a->pair_node, b->pair_node, np) == 0 && memcmp(a->pair_edge, b->pair_edge, np) == 0 &&
           a->n_rebuilds == b->n_rebuilds;
}

/* A copy of w's body and state into c (the setters, then the state). */
static void copy_world(SimWorld *c, const SimWorld *w)
{
    sim_world_clear(c);
    assert_int_equal(sim_world_set_nodes(c, w->px, w->py, w->mass[0], w->n_nodes, NULL), 0);
    assert_int_equal(sim_world_set_springs(c, w->sa, w->sb, w->rest, w->n_springs, NULL), 0);
    assert_int_equal(sim_world_set_triangles(c, w->ta, w->tb, w->tc, w->area0, w->n_tris, NULL), 0);
    assert_int_equal(sim_world_set_edges(c, w->ea, w->eb, w->n_edges, NULL), 0);
    assert_int_equal(sim_world_set_oscillators(c, w->period, w->phase, w->n_nodes, NULL), 0);
    size_t n = (size_t)w->n_nodes * sizeof(double);
    memcpy(c->vx, w->vx, n);
    memcpy(c->vy, w->vy, n);
    memcpy(c->act, w->act, n);
    memcpy(c->osc_s, w->osc_s, n);
    memcpy(c->osc_c, w->osc_c, n);
    c->t = w->t;
}

/* sim_world_put_springs (unchecked, development's) sets what
 * sim_world_set_springs sets from the same valid arrays. */
static void test_sim_put_springs_equals_set_springs(void **state)
{
    (void)state;
    SimWorld *v = sim_world_create(SIM_MAX_NODES, NULL);
    assert_non_null(v);
    for (int z = 2; z <= 9; z += 7) {
        random_body(W, z, z + 1, (uint64_t)z);
        copy_world(v, W);
        int n = W->n_springs;
        static int32_t a[SIM_CAP_SPRINGS(SIM_MAX_NODES)], b[SIM_CAP_SPRINGS(SIM_MAX_NODES)];
        static double rest[SIM_CAP_SPRINGS(SIM_MAX_NODES)];
        for (int i = 0; i < n - 1; i++) { /* another valid set */
            a[i] = W->sb[i + 1];
            b[i] = W->sa[i];
            rest[i] = 0.5 + 0.1 * i;
        }
        sim_world_put_springs(v, a, b, rest, n - 1);
        assert_int_equal(sim_world_set_springs(W, a, b, rest, n - 1, NULL), 0);
        assert_int_equal(v->n_springs, W->n_springs);
        assert_memory_equal(v->sa, W->sa, (size_t)(n - 1) * sizeof *v->sa);
        assert_memory_equal(v->sb, W->sb, (size_t)(n - 1) * sizeof *v->sb);
        assert_memory_equal(v->rest, W->rest, (size_t)(n - 1) * sizeof *v->rest);
        for (int i = 0; i < n - 1; i++) {
            assert_true(v->ko_sa[i] - v->kr == W->ko_sa[i] - W->kr);
            assert_true(v->ko_sb[i] - v->kr == W->ko_sb[i] - W->kr);
        }
    }
    sim_world_destroy(v);
}

/* The AVX2 tests compare the two paths: on a CPU without AVX2 only the
 * scalar one runs, so they skip (cmocka's skip() returns from the test). */
static void skip_without_avx2(void)
{
    if (!sim_cpu_has_avx2()) {
        print_message("this CPU has no AVX2: only the scalar path runs here, nothing to compare\n");
        skip();
    }
}

/* The AVX2 force kernel, node pass, oscillators and collision strips
 * (kernel_avx2.c) against the scalar loops: scalar world s (simd 0),
 * vector world v (simd 1), the same body and state, the same call. */
static void simd_check(SimWorld *s, SimWorld *v, const char *what)
{
    if (same_everything(s, v))
        return;
    size_t n = (size_t)s->n_nodes * sizeof(double);
    print_message("state same %d, fx %d, fy %d, act %d, t %d; pairs %d / %d, rebuilds %ld / %ld\n",
                  same_state(s, v), memcmp(s->fx, v->fx, n) == 0, memcmp(s->fy, v->fy, n) == 0,
                  memcmp(s->act, v->act, n) == 0, s->t == v->t, s->n_pairs, v->n_pairs, (long)s->n_rebuilds,
                  (long)v->n_rebuilds);
    fail_msg("AVX2 and scalar paths differ after %s (%d nodes, %d springs, %d triangles)", what, s->n_nodes,
             s->n_springs, s->n_tris);
}

static void simd_body(SimWorld *s, SimWorld *v, int rows, int cols, uint64_t seed)
{
    random_body(s, rows, cols, seed);
    /* moving, so velocity terms (damping, drag) and contacts are live */
    for (int i = 0; i < s->n_nodes; i++) {
        s->vx[i] = 0.4 * sin(1.7 * i + (double)seed);
        s->vy[i] = 0.4 * cos(2.3 * i);
    }
    copy_world(v, s);
    s->simd = 0;
    v->simd = 1;
    s->n_rebuilds = v->n_rebuilds = 0;
}

static void test_sim_simd_kernel_bit_identical(void **state)
{
    (void)state;
    skip_without_avx2();
    SimWorld *s = W, *v = sim_world_create(SIM_MAX_NODES, NULL);
    assert_non_null(v);
    /* sizes whose node, spring, triangle and edge counts leave every remainder
       of the four-wide loops */
    static const int sizes[][2] = {{3, 3}, {4, 5}, {5, 7}, {7, 13}, {8, 8}, {16, 16}};
    static const unsigned sets[] = {SIM_TERM_SPRING, SIM_TERM_SPRING | SIM_TERM_ACTUATION, SIM_TERM_AREA,
                                    SIM_TERM_DRAG, SIM_TERM_GRAVITY | SIM_TERM_AREA,
                                    SIM_TERM_SPRING | SIM_TERM_DRAG | SIM_TERM_COLLIDE, SIM_TERMS_WATER,
                                    SIM_TERMS_LAND, SIM_TERMS_DISC, SIM_TERMS_UPHILL, SIM_TERMS_SHORE};
    SimIntegrator ints[] = {SIM_INT_SYMPLECTIC_EULER, SIM_INT_RK4, SIM_INT_BACKWARD_EULER};
    static const struct {
        unsigned (*step)(SimWorld *, const SimParams *, SimIntegrator, double, int);
        const char *what;
    } scene_steps[] = {{sim_water_step, "water steps"},
                       {sim_land_step, "land steps"},
                       {sim_uphill_step, "uphill steps"},
                       {sim_shore_step, "shore steps"}};
    int quick = sanitized();
    for (size_t z = 0; z < sizeof sizes / sizeof sizes[0]; z++) {
        int rows = sizes[z][0], cols = sizes[z][1];
        for (uint64_t seed = 1; seed <= (quick ? 1u : 3u); seed++) {
            /* each term set alone on a frozen state */
            for (size_t t = 0; t < sizeof sets / sizeof sets[0]; t++) {
                simd_body(s, v, rows, cols, seed);
                sim_forces(s, &P, sets[t]);
                sim_forces(v, &P, sets[t]);
                simd_check(s, v, "one force evaluation");
            }
            /* the scenes, each integrator, without and with body damping */
            for (int cb = 0; cb < 2; cb++)
                for (int ii = 0; ii < 3; ii++) {
                    SimParams p = P;
                    p.c_body = cb ? 2.0 : 0.0;
                    int steps = ints[ii] == SIM_INT_BACKWARD_EULER ? 20 : (quick ? 100 : 400);
                    for (size_t k = 0; k < sizeof scene_steps / sizeof scene_steps[0]; k++) {
                        simd_body(s, v, rows, cols, seed);
                        scene_steps[k].step(s, &p, ints[ii], 0.005, steps);
                        scene_steps[k].step(v, &p, ints[ii], 0.005, steps);
                        simd_check(s, v, scene_steps[k].what);
                    }
                }
            simd_body(s, v, rows, cols, seed);
            sim_disc_step(s, &P, 200);
            sim_disc_step(v, &P, 200);
            simd_check(s, v, "disc steps");
            /* whole runs: warm-up, evaluation, the chosen step */
            SimRunResult rs, rv;
            static const SimScene scenes[] = {SIM_SCENE_WATER, SIM_SCENE_LAND, SIM_SCENE_UPHILL, SIM_SCENE_SHORE};
            for (int sc = 0; sc < 4; sc++) {
                SimScene scene = scenes[sc];
                SimParams p = P;
                p.eval_time = quick ? 1.0 : 4.0;
                simd_body(s, v, rows, cols, seed);
                assert_int_equal(sim_run_locomotion(s, scene, &p, NULL, &rs, NULL), 0);
                assert_int_equal(sim_run_locomotion(v, scene, &p, NULL, &rv, NULL), 0);
                simd_check(s, v, "a whole run");
                assert_memory_equal(&rs.distance, &rv.distance, sizeof rs.distance);
            }
        }
    }
    /* collisions that happen: two bodies thrown at each other, the list
       compared along the way */
    two_bodies(s);
    copy_world(v, s);
    s->simd = 0;
    v->simd = 1;
    s->n_rebuilds = v->n_rebuilds = 0;
    for (int k = 0; k < 20; k++) {
        sim_step_general(s, &P, SIM_TERM_SPRING | SIM_TERM_AREA | SIM_TERM_COLLIDE, SIM_INT_SYMPLECTIC_EULER,
                         0.002, 50);
        sim_step_general(v, &P, SIM_TERM_SPRING | SIM_TERM_AREA | SIM_TERM_COLLIDE, SIM_INT_SYMPLECTIC_EULER,
                         0.002, 50);
        simd_check(s, v, "colliding bodies");
    }
    assert_true(s->n_rebuilds > 10);
    /* degenerate: two nodes on one spot (a spring of length 0) and a NaN */
    simd_body(s, v, 5, 7, 9);
    s->px[1] = s->px[0], s->py[1] = s->py[0];
    v->px[1] = v->px[0], v->py[1] = v->py[0];
    sim_forces(s, &P, SIM_TERMS_WATER);
    sim_forces(v, &P, SIM_TERMS_WATER);
    simd_check(s, v, "a zero-length spring");
    s->vx[6] = v->vx[6] = NAN;   /* inside */
    s->py[11] = v->py[11] = NAN; /* inside */
    s->px[3] = v->px[3] = NAN;   /* on the outline: the collision list's NaN path */
    sim_water_step(s, &P, SIM_INT_SYMPLECTIC_EULER, 0.005, 40);
    sim_water_step(v, &P, SIM_INT_SYMPLECTIC_EULER, 0.005, 40);
    simd_check(s, v, "a NaN in the state");
    /* and the comparison sees a difference when there is one */
    simd_body(s, v, 8, 8, 2);
    v->px[5] = nextafter(v->px[5], INFINITY);
    sim_forces(s, &P, SIM_TERMS_WATER);
    sim_forces(v, &P, SIM_TERMS_WATER);
    assert_false(same_everything(s, v));
    sim_world_destroy(v);
}

/* check_finite's shortcut (sim_bounded_avx2: magnitudes summing below
 * 1e300 mean a finite sum) against the sum alone, through
 * sim_check_state with a strain bound nothing reaches: the same flag on
 * finite states of every node count's remainder, on values near the
 * bound and past it (1e299 each: a finite sum the shortcut cannot vouch
 * for; 1e308 pairs: one that overflows, or cancels), and on NaN and
 * infinities anywhere. */
static void test_sim_simd_finite_check_matches_the_sum(void **state)
{
    (void)state;
    skip_without_avx2();
    SimParams p = P;
    p.strain_max = 1e300;
    static const double odd[] = {1e299, -1e299, 1e308, -1e308, 3e299, NAN, INFINITY, -INFINITY};
    int n_flagged = 0, n_cases = 0;
    for (int rows = 2; rows <= 4; rows++)
        for (int cols = 2; cols <= 5; cols++) {
            random_body(W, rows, cols, (uint64_t)(rows * 7 + cols));
            int n = W->n_nodes;
            for (int i = 0; i < n; i++) {
                W->vx[i] = 0.3 * sin(1.3 * i);
                W->vy[i] = -0.2 * cos(0.7 * i);
            }
            double *arr[4] = {W->px, W->py, W->vx, W->vy};
            for (int c = -1; c < (int)(sizeof odd / sizeof odd[0]); c++)
                for (int k = 0; k < (c < 0 ? 1 : 4); k++)
                    for (int at = 0; at < (c < 0 ? 1 : n); at++) {
                        double *a = arr[k], *b = arr[(k + 1) % 4], keep = 0.0, keep2 = 0.0;
                        int at2 = (at + 1) % n;
                        if (c >= 0) {
                            keep = a[at];
                            keep2 = b[at2];
                            a[at] = odd[c];
                            b[at2] = odd[c]; /* a pair: sums that overflow or grow */
                        }
                        W->simd = 0;
                        unsigned fs = sim_check_state(W, &p);
                        W->simd = 1;
                        unsigned fv = sim_check_state(W, &p);
                        assert_int_equal(fs, fv);
                        n_flagged += fs != 0;
                        n_cases++;
                        if (c >= 0) {
                            a[at] = keep;
                            b[at2] = keep2;
                        }
                    }
        }
    W->simd = sim_cpu_has_avx2();
    print_message("%d states, %d flagged\n", n_cases, n_flagged);
    assert_true(n_flagged > 0 && n_flagged < n_cases); /* both answers were compared */
}

/* The disc step's AVX2 node pass (sim_disc_nodes_avx2: the force from
 * the kernel's records, check_finite's bound taken on the way) against
 * the scalar step: the same flag after one and three steps (the bound
 * only at the last) on finite states of every node count's remainder and
 * with values near the bound, past it, NaN and infinities anywhere; the
 * same state and forces when no flag is raised. */
static void test_sim_simd_disc_step_matches_scalar(void **state)
{
    (void)state;
    skip_without_avx2();
    SimWorld *s = W, *v = sim_world_create(SIM_MAX_NODES, NULL);
    assert_non_null(v);
    static const double odd[] = {1e299, -1e299, 1e308, -1e308, 3e299, NAN, INFINITY, -INFINITY};
    int n_flagged = 0, n_cases = 0;
    for (int rows = 2; rows <= 4; rows++)
        for (int cols = 2; cols <= 5; cols++)
            for (int nsteps = 1; nsteps <= 3; nsteps += 2)
                for (int c = -1; c < (int)(sizeof odd / sizeof odd[0]); c++)
                    for (int k = 0; k < (c < 0 ? 1 : 4); k++) {
                        int n = rows * cols;
                        for (int at = 0; at < (c < 0 ? 1 : n); at++) {
                            simd_body(s, v, rows, cols, (uint64_t)(rows * 7 + cols));
                            if (c >= 0) /* the same values in both (the setters refuse them) */
                                for (int wi = 0; wi < 2; wi++) {
                                    SimWorld *x = wi ? v : s;
                                    double *a[4] = {x->px, x->py, x->vx, x->vy};
                                    a[k][at] = odd[c];
                                    a[(k + 1) % 4][(at + 1) % n] = odd[c];
                                }
                            unsigned fs = sim_disc_step(s, &P, nsteps);
                            unsigned fv = sim_disc_step(v, &P, nsteps);
                            assert_int_equal(fs, fv);
                            if (!fs)
                                simd_check(s, v, "disc steps");
                            n_flagged += fs != 0;
                            n_cases++;
                        }
                    }
    sim_world_destroy(v);
    W->simd = sim_cpu_has_avx2();
    print_message("%d states, %d flagged\n", n_cases, n_flagged);
    assert_true(n_flagged > 0 && n_flagged < n_cases); /* both answers were compared */
}

/* The collision list as it is defined, by brute force: for each outline
 * edge in order, every outline node in the order of the sweep (sorted by
 * the coordinate the edge runs along, as the last rebuild left them), not
 * an end of the edge, inside the edge's box grown by the reach and within
 * the reach of the segment, at the positions of that rebuild. */
static int brute_pairs(const SimWorld *w, const SimParams *p, int32_t *pn, int32_t *pe)
{
    const double *px = w->ref_x, *py = w->ref_y;
    double reach = p->collide_radius + p->collide_skin;
    int np = 0;
    for (int e = 0; e < w->n_edges; e++) {
        int a = w->ea[e], b = w->eb[e];
        double ax = px[a], ay = py[a], bx = px[b], by = py[b];
        double ex = bx - ax, ey = by - ay, ee = ex * ex + ey * ey;
        const int32_t *ord = fabs(ey) > fabs(ex) ? w->o_order_y : w->o_order;
        for (int k = 0; k < w->n_onode; k++) {
            int i = ord[k];
            double x = px[i], y = py[i];
            if (i == a || i == b || x < fmin(ax, bx) - reach || x > fmax(ax, bx) + reach ||
                y < fmin(ay, by) - reach || y > fmax(ay, by) + reach)
                continue;
            double t = ee > 0.0 ? ((x - ax) * ex + (y - ay) * ey) * (1.0 / ee) : 0.0;
            t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
            double dx = x - (ax + t * ex), dy = y - (ay + t * ey);
            if (dx * dx + dy * dy < reach * reach) {
                pn[np] = i;
                pe[np] = e;
                np++;
            }
        }
    }
    return np;
}

static void test_sim_collision_list_is_brute_force_list(void **state)
{
    (void)state;
    int32_t *pn = malloc(sizeof(int32_t) * (size_t)W->cap_pairs), *pe = malloc(sizeof(int32_t) * (size_t)W->cap_pairs);
    assert_non_null(pn);
    assert_non_null(pe);
    /* a large body wobbling hard (many nodes per strip) and two bodies in contact */
    SimParams p = P;
    p.amplitude = 0.45;
    int total = 0, lists = 0;
    for (int body = 0; body < 2; body++) {
        if (body == 0)
            random_body(W, 16, 16, 5);
        else
            two_bodies(W);
        for (int simd = 0; simd <= sim_cpu_has_avx2(); simd++) {
            W->simd = simd;
            for (int k = 0; k < 40; k++) {
                unsigned terms = body ? SIM_TERM_SPRING | SIM_TERM_AREA | SIM_TERM_COLLIDE : SIM_TERMS_WATER;
                sim_step_general(W, &p, terms, SIM_INT_SYMPLECTIC_EULER, 0.004, 25);
                W->pairs_valid = 0; /* a rebuild at this state */
                sim_forces(W, &p, SIM_TERM_COLLIDE);
                int np = brute_pairs(W, &p, pn, pe);
                assert_int_equal(W->n_pairs, np);
                assert_memory_equal(W->pair_node, pn, sizeof(int32_t) * (size_t)np);
                assert_memory_equal(W->pair_edge, pe, sizeof(int32_t) * (size_t)np);
                total += np;
                lists++;
            }
        }
    }
    print_message("%d lists, %d pairs in all\n", lists, total);
    assert_true(total > lists); /* lists with pairs in them, not only empty ones */
    free(pn);
    free(pe);
}

/* Whole runs of the bench's 256-mass lattice with every parameter the run
 * reads pinned here (today's defaults), hashed bit for bit (FNV-1a over
 * x, y, vx, vy at the end): a change of any result bit, by a kernel change,
 * a compiler or a libm (sin, cos), shows here, on either force path. */
static uint64_t state_hash(const SimWorld *w)
{
    uint64_t h = 1469598103934665603ull;
    const double *arr[] = {w->px, w->py, w->vx, w->vy};
    for (int k = 0; k < 4; k++)
        for (int i = 0; i < w->n_nodes; i++) {
            uint64_t u;
            memcpy(&u, &arr[k][i], sizeof u);
            h = (h ^ u) * 1099511628211ull;
        }
    return h;
}

static void test_sim_golden_lattice_runs(void **state)
{
    (void)state;
    SimParams p;
    sim_params_default(&p);
    p.node_mass = 1.0, p.k_spring = 1000.0, p.c_spring = 5.0, p.c_body = 0.0, p.k_area = 2000.0;
    p.amplitude = 0.2, p.period_min = 0.25, p.period_max = 2.0, p.strain_max = 10.0;
    p.gravity = 5.0, p.friction = 0.8, p.drag_normal = 10.0, p.drag_tangential = 0.5;
    p.k_collide = 2000.0, p.collide_radius = 0.25, p.collide_skin = 0.25;
    p.integrator_water = p.integrator_land = SIM_INT_SYMPLECTIC_EULER;
    p.dt_safety = p.dt_safety_land = 0.5, p.dt_fixed = 0.0, p.dt_scale = 1.0, p.dt_max = 0.01;
    p.steps_per_period = 20, p.warmup = 1.0, p.eval_time = 10.0;
    /* main at c6a7245, before the AVX2 kernel, gave these; since, both paths do */
    static const uint64_t golden[2] = {0x06ecf66963e85e0full, 0xfcf1cb7789f6e40cull};
    for (int simd = 0; simd <= sim_cpu_has_avx2(); simd++)
        for (int sc = 0; sc < 2; sc++) {
            Rng r;
            rng_stream(&r, 1, 0, 16, RNG_PURPOSE_BENCH);
            assert_int_equal(sim_build_lattice(W, &p, 16, 16, 0.15, &r, NULL), 0);
            W->simd = simd;
            SimRunResult out;
            assert_int_equal(sim_run_locomotion(W, sc ? SIM_SCENE_LAND : SIM_SCENE_WATER, &p, NULL, &out, NULL), 0);
            uint64_t h = state_hash(W);
            print_message("%s, %s path: %ld steps, state hash %016llx\n", sc ? "land" : "water",
                          simd ? "AVX2" : "scalar", (long)out.steps, (unsigned long long)h);
            assert_int_equal(out.steps, 1363);
            if (h != golden[sc])
                fail_msg("%s run: hash %016llx, expected %016llx", sc ? "land" : "water", (unsigned long long)h,
                         (unsigned long long)golden[sc]);
        }
    W->simd = sim_cpu_has_avx2();
}

/* Backward Euler at forced steps far above the explicit limits (~15 ms for
 * semi-implicit Euler, ~25 ms for RK4 on these bodies): every random body,
 * actuated, in water and on land, runs warm-up + evaluation with finite
 * state and never the NONFINITE flag (Newton to convergence, line search,
 * halving of steps that do not converge). */
static void test_sim_backward_euler_forced_huge_steps_stay_finite(void **state)
{
    (void)state;
    const double hs[] = {0.0625, 0.125, 0.5, 2.0};
    const int nb = sanitized() ? 2 : 6;
    SimParams p = P;
    p.eval_time = sanitized() ? 4.0 : 10.0;
    for (int sc = 0; sc < 2; sc++) {
        SimScene scene = sc == 0 ? SIM_SCENE_WATER : SIM_SCENE_LAND;
        for (int k = 0; k < 4; k++) {
            int strained = 0;
            int64_t nw0 = W->be_newton, hv0 = W->be_halvings, un0 = W->be_unconverged;
            for (int b = 0; b < nb; b++) {
                random_body(W, 8, 8, 100 + (uint64_t)b);
                SimRunResult out;
                Status st;
                assert_int_equal(
                    sim_run_locomotion_with(W, scene, &p, SIM_INT_BACKWARD_EULER, hs[k], NULL, &out, &st), 0);
                assert_int_equal(out.flags & SIM_FLAG_NONFINITE, 0);
                strained += (out.flags & SIM_FLAG_STRAIN) != 0;
                for (int i = 0; i < W->n_nodes; i++)
                    assert_true(isfinite(W->px[i]) && isfinite(W->py[i]) && isfinite(W->vx[i]) &&
                                isfinite(W->vy[i]));
                assert_true(isfinite(out.distance));
            }
            print_message("%s h %.4g s: %d bodies finite, %d strained; Newton its %lld, halvings %lld, "
                          "unconverged %lld\n",
                          sim_scene_name(scene), hs[k], nb, strained, (long long)(W->be_newton - nw0),
                          (long long)(W->be_halvings - hv0), (long long)(W->be_unconverged - un0));
            assert_int_equal(strained, 0);
        }
    }
}

/* Without actuation (no energy input), a body squeezed and thrown with
 * random velocities loses energy under backward Euler at every forced step:
 * for a convex potential E, the backward-Euler step satisfies
 * E(x1) + |v1|^2_M / 2 <= E(x0) + |v0|^2_M / 2 - |v1 - v0|^2_M / 2, and
 * damping, drag and friction only take energy out. The springs are not
 * convex in compression and the Newton solve stops at a relative residual
 * of 1e-6, so the bound checked is H(t) <= H(0) (1 + 1e-3) after every
 * step, with H(end) < H(0). */
static void test_sim_backward_euler_energy_does_not_grow(void **state)
{
    (void)state;
    const double hs[] = {0.0625, 0.125, 0.5, 2.0};
    const unsigned terms_of[2] = {SIM_TERM_SPRING | SIM_TERM_AREA | SIM_TERM_DRAG | SIM_TERM_COLLIDE,
                                  SIM_TERM_SPRING | SIM_TERM_AREA | SIM_TERM_GRAVITY | SIM_TERM_GROUND |
                                      SIM_TERM_FRICTION | SIM_TERM_COLLIDE};
    const int nb = sanitized() ? 2 : 4;
    for (int sc = 0; sc < 2; sc++) {
        unsigned terms = terms_of[sc];
        for (int k = 0; k < 4; k++) {
            double worst = -INFINITY, last = -INFINITY;
            for (int b = 0; b < nb; b++) {
                Rng r;
                rng_stream(&r, 7, 0, (uint64_t)b, RNG_PURPOSE_TEST);
                random_body(W, 8, 8, 200 + (uint64_t)b);
                for (int i = 0; i < W->n_nodes; i++) {
                    W->px[i] *= 0.9;
                    W->py[i] = 0.9 * W->py[i] + (sc == 1 ? 0.5 : 0.0); /* land: dropped from 0.5 L */
                    W->vx[i] = 2.0 * (rng_uniform(&r) - 0.5);
                    W->vy[i] = 2.0 * (rng_uniform(&r) - 0.5);
                }
                W->t = 0.0;
                double e0 = sim_energy(W, &P, terms), e = e0;
                int nsteps = (int)ceil(8.0 / hs[k]);
                for (int s = 0; s < nsteps; s++) {
                    unsigned f = sim_step_general(W, &P, terms, SIM_INT_BACKWARD_EULER, hs[k], 1);
                    assert_int_equal(f & SIM_FLAG_NONFINITE, 0);
                    e = sim_energy(W, &P, terms);
                    assert_true(isfinite(e));
                    worst = fmax(worst, (e - e0) / fabs(e0));
                }
                last = fmax(last, (e - e0) / fabs(e0));
                if (!(e <= e0 * (1.0 + 1e-3)))
                    print_message("body %d: H0 %.6g H %.6g\n", b, e0, e);
                assert_true(e <= e0 * (1.0 + 1e-3));
                assert_true(e < e0);
            }
            print_message("%s h %.4g s: max (H - H0)/H0 over steps %.2e, at end %.2e\n", sc ? "land" : "water",
                          hs[k], worst, last);
            assert_true(worst <= 1e-3);
        }
    }
}

static void test_sim_recorder_sees_frames_and_actuation(void **state);

typedef struct Frames {
    int n;
    double last_t;
    int saw_pos, saw_neg;
} Frames;

static void on_frame(void *user, const SimWorld *w, double t)
{
    Frames *f = user;
    f->n++;
    f->last_t = t;
    for (int i = 0; i < w->n_nodes; i++) {
        f->saw_pos |= w->act[i] > 0.0;
        f->saw_neg |= w->act[i] < 0.0;
    }
}

static void test_sim_recorder_sees_frames_and_actuation(void **state)
{
    (void)state;
    SimParams p = P;
    p.warmup = 0.5;
    p.eval_time = 2.0;
    random_body(W, 5, 5, 9);
    Frames fr = {0};
    SimRecorder rec = {on_frame, &fr, 0.1};
    SimRunResult out;
    assert_int_equal(sim_run_locomotion(W, SIM_SCENE_WATER, &p, &rec, &out, NULL), 0);
    /* frames at 0 and every ~0.1 s (rounded to whole steps) over 2.5 s */
    print_message("%d frames, last at %.3f s of %.3f s\n", fr.n, fr.last_t, out.sim_seconds);
    assert_true(fr.n >= 24 && fr.n <= 28);
    assert_true(fr.saw_pos && fr.saw_neg);
}

static void test_sim_config_defaults_parse(void **state)
{
    (void)state;
    SimParams p;
    memset(&p, 0xff, sizeof p);
    sim_params_default(&p);
    assert_true(p.k_spring == 4000.0 && p.amplitude == 0.2 && p.integrator_water == 0);
    assert_true(p.eval_time == 10.0 && p.disc_dt == 0.05);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sim_config_defaults_parse),
        cmocka_unit_test(test_sim_damped_oscillator_matches_closed_form_and_order),
        cmocka_unit_test(test_sim_stable_below_and_divergent_above_critical_step),
        cmocka_unit_test(test_sim_free_body_conserves_momentum),
        cmocka_unit_test(test_sim_body_damping_keeps_momenta_damps_wobble),
        cmocka_unit_test(test_sim_undamped_energy_bounded_without_drift),
        cmocka_unit_test(test_sim_terminal_velocity_under_drag),
        cmocka_unit_test(test_sim_coulomb_block_stopping_distance),
        cmocka_unit_test(test_sim_ground_is_rigid_and_inelastic),
        cmocka_unit_test(test_sim_ground_friction_bounded_by_impact_impulse),
        cmocka_unit_test(test_sim_body_at_rest_on_ground_does_not_creep),
        cmocka_unit_test(test_sim_inverted_triangle_recovers),
        cmocka_unit_test(test_sim_invalid_bodies_are_flagged),
        cmocka_unit_test(test_sim_nonfinite_state_is_flagged_not_crashed),
        cmocka_unit_test(test_sim_stiff_and_extreme_configs),
        cmocka_unit_test(test_sim_scene_steps_bit_identical_to_general),
        cmocka_unit_test(test_sim_disc_scene_relaxes_at_default_step),
        cmocka_unit_test(test_sim_w_max_within_gershgorin),
        cmocka_unit_test(test_sim_undulation_swims_by_anisotropic_drag),
        cmocka_unit_test(test_sim_random_body_walks_by_friction),
        cmocka_unit_test(test_sim_recorder_sees_frames_and_actuation),
        cmocka_unit_test(test_sim_collision_list_misses_no_contact),
        cmocka_unit_test(test_sim_collision_stops_a_node_below_the_pass_speed),
        cmocka_unit_test(test_sim_backward_euler_forced_huge_steps_stay_finite),
        cmocka_unit_test(test_sim_backward_euler_energy_does_not_grow),
        cmocka_unit_test(test_sim_uphill_block_holds_or_slides_by_friction),
        cmocka_unit_test(test_sim_uphill_body_at_rest_stays),
        cmocka_unit_test(test_sim_uphill_distance_counts_up_the_slope),
        cmocka_unit_test(test_sim_shore_drag_and_friction_together),
        cmocka_unit_test(test_sim_uphill_and_shore_steps_bit_identical_to_general),
        cmocka_unit_test(test_sim_simd_kernel_bit_identical),
        cmocka_unit_test(test_sim_simd_disc_step_matches_scalar),
        cmocka_unit_test(test_sim_simd_finite_check_matches_the_sum),
        cmocka_unit_test(test_sim_put_springs_equals_set_springs),
        cmocka_unit_test(test_sim_collision_list_is_brute_force_list),
        cmocka_unit_test(test_sim_golden_lattice_runs),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
