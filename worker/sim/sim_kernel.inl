/* SPDX-License-Identifier: GPL-3.0-or-later */
/* sim_kernel.inl - the force kernel, included by the files that step
 * (step.c: the explicit integrators and the scene steps; backward_euler.c)
 * and by nothing else. Like Box2D's contact_solver_wide.inl, the hot loop
 * sits in a file of its own, the solvers around it.
 *
 * One force kernel, `forces()`, is written once with the term set as a
 * parameter; every branch on a term sits outside the element loops. It is
 * forced inline and called with a compile-time constant set by the scene
 * steps (the compiler drops the unused terms entirely) and with a run-time
 * set by sim_step_general. Both run the same floating-point operations in
 * the same order, so their results are bit-identical (test_sim checks). */
#ifndef MM_SIM_KERNEL_INL
#define MM_SIM_KERNEL_INL

#include <math.h>
#include <string.h>

#include "sim_internal.h"

#define SIM_ALWAYS_INLINE static inline __attribute__((always_inline))

/* Two doubles as one value: the lanes of a two-lane (SSE2, NEON) register;
 * memcpy loads and stores, no alignment assumed. */
typedef double v2d __attribute__((vector_size(16)));


SIM_ALWAYS_INLINE v2d ld2(const double *q)
{
    v2d v;
    memcpy(&v, q, sizeof v);
    return v;
}

SIM_ALWAYS_INLINE void st2(double *q, v2d v)
{
    memcpy(q, &v, sizeof v);
}

/* ---- the force kernel -------------------------------------------------- */

/* Damped Hooke springs: f = (k (len - L) + c (dv . u)) u on a, minus on
 * b; with actuation L = L0 (1 + act_a + act_b), equation (1) with act =
 * A_ramp sin(2 pi t / T + phi) per node. */
SIM_ALWAYS_INLINE void spring_forces(const SimWorld *w, const int actuation, const double k, const double c,
                                     const double *px, const double *py, const double *vx,
                                     const double *vy, double *fx, double *fy)
{
    const double *act = w->act;
    const int32_t *sa = w->sa, *sb = w->sb;
    const double *rest = w->rest;
    for (int s = 0; s < w->n_springs; s++) {
        int a = sa[s], b = sb[s];
        double dx = px[b] - px[a], dy = py[b] - py[a];
        double len = sqrt(dx * dx + dy * dy);
        double inv = len > 0.0 ? 1.0 / len : 0.0;
        double ux = dx * inv, uy = dy * inv;
        double L = rest[s];
        if (actuation)
            L = L * (1.0 + act[a] + act[b]);
        double vr = (vx[b] - vx[a]) * ux + (vy[b] - vy[a]) * uy;
        double f = k * (len - L) + c * vr;
        double gx = f * ux, gy = f * uy;
        fx[a] += gx;
        fy[a] += gy;
        fx[b] -= gx;
        fy[b] -= gy;
    }
}

/* Pressure: E = k_area/2 (S - S0)^2, f = -k_area (S - S0) grad S with
 * signed S, so an inverted triangle (S < 0) is pushed back to S0 > 0. S0
 * does not follow the actuation: the paper's pressure "prevents excessive
 * compression or stretching", it resists the springs' rest-length changes
 * rather than following them. */
SIM_ALWAYS_INLINE void area_forces(const SimWorld *w, const double ka, const double *px, const double *py,
                                   double *fx, double *fy)
{
    for (int q = 0; q < w->n_tris; q++) {
        int a = w->ta[q], b = w->tb[q], cc = w->tc[q];
        double xa = px[a], ya = py[a], xb = px[b], yb = py[b], xc = px[cc], yc = py[cc];
        double S = 0.5 * ((xb - xa) * (yc - ya) - (xc - xa) * (yb - ya));
        double S0 = w->area0[q];
        double m = -0.5 * ka * (S - S0);
        fx[a] += m * (yb - yc);
        fy[a] += m * (xc - xb);
        fx[b] += m * (yc - ya);
        fy[b] += m * (xa - xc);
        fx[cc] += m * (ya - yb);
        fy[cc] += m * (xb - xa);
    }
}

/* Resistive drag per outline edge (Sfakiotakis & Tsakiris 2006): edge
 * velocity v = (v_a + v_b)/2 split into normal and tangential parts,
 * f = -len (C_n |v_n| v_n n + C_t |v_t| v_t u), half to each end. */
SIM_ALWAYS_INLINE void drag_forces(const SimWorld *w, const double cn, const double ct, const double *px,
                                   const double *py, const double *vx, const double *vy, double *fx,
                                   double *fy)
{
    for (int e = 0; e < w->n_edges; e++) {
        int a = w->ea[e], b = w->eb[e];
        double ex = px[b] - px[a], ey = py[b] - py[a];
        double len = sqrt(ex * ex + ey * ey);
        double inv = len > 0.0 ? 1.0 / len : 0.0;
        double ux = ex * inv, uy = ey * inv;
        double mvx = 0.5 * (vx[a] + vx[b]), mvy = 0.5 * (vy[a] + vy[b]);
        double vt = mvx * ux + mvy * uy;
        double vn = -mvx * uy + mvy * ux; /* along n = (-uy, ux) */
        double ft = -0.5 * len * ct * fabs(vt) * vt;
        double fnn = -0.5 * len * cn * fabs(vn) * vn;
        double gx = ft * ux - fnn * uy, gy = ft * uy + fnn * ux;
        fx[a] += gx;
        fy[a] += gy;
        fx[b] += gx;
        fy[b] += gy;
    }
}

/* Forces of ctx's terms at state (px, py, vx, vy) into (fx, fy), in a
 * fixed order (gravity (tilted on a slope, lightened in the shore) or
 * zero, springs, pressure, drag, collisions); the
 * ground is not a force but a constraint the integrators apply after the
 * kick (ground_contact). ctx->k, ctx->c are the
 * spring constants (locomotion or disc). Uses w->act (already set for the
 * stage's time) when ACTUATION is on. */
SIM_ALWAYS_INLINE void forces(const SimStepCtx *ctx, const double *px, const double *py, const double *vx,
                              const double *vy, double *fx, double *fy)
{
    SimWorld *w = ctx->w;
    const SimParams *p = ctx->p;
    const unsigned terms = ctx->terms;
    const int n = w->n_nodes;
    if (SIM_HAVE_AVX2 && w->simd && (terms & (SIM_TERM_SPRING | SIM_TERM_AREA | SIM_TERM_DRAG))) {
        /* the same bits four springs / triangles / edges at a time (kernel_avx2.c) */
        sim_kernel_avx2(w, terms, p, ctx->k, ctx->c, px, py, vx, vy, fx, fy);
    } else {
        if ((terms & (SIM_TERM_SLOPE | SIM_TERM_BUOYANCY)) && (terms & SIM_TERM_GRAVITY)) {
            double gx, gy; /* uphill: tilted; shore: lightened */
            sim_gravity_vector(p, terms, &gx, &gy);
            for (int i = 0; i < n; i++) {
                fx[i] = -w->mass[i] * gx;
                fy[i] = -w->mass[i] * gy;
            }
        } else if (terms & SIM_TERM_GRAVITY) {
            const double g = p->gravity;
            for (int i = 0; i < n; i++) {
                fx[i] = 0.0;
                fy[i] = -w->mass[i] * g;
            }
        } else {
            for (int i = 0; i < n; i++)
                fx[i] = fy[i] = 0.0;
        }
        if (terms & SIM_TERM_SPRING)
            spring_forces(w, (terms & SIM_TERM_ACTUATION) != 0, ctx->k, ctx->c, px, py, vx, vy, fx, fy);
        if (terms & SIM_TERM_AREA)
            area_forces(w, p->k_area, px, py, fx, fy);
        if (terms & SIM_TERM_DRAG)
            drag_forces(w, p->drag_normal, p->drag_tangential, px, py, vx, vy, fx, fy);
    }
    if (terms & SIM_TERM_COLLIDE)
        sim_collide_forces(w, p, px, py, fx, fy);
}

/* Body damping ([sim] c_body): every node's velocity relaxes towards the
 * body's rigid motion v_r = V + Omega x (r - R) (V, R the centre of mass's
 * velocity and position, Omega = L / I the angular velocity of the
 * velocities given), implicitly: v <- v_r + (v - v_r) / (1 + hc). The
 * corrections m (v_r - v) sum to zero and have zero moment, so momentum
 * and angular momentum are kept exactly (to rounding); only deformation is
 * damped. The world is taken as one body (the evaluator's worlds hold
 * one; two bodies in one world would have their approach damped).
 * Positions px, py; velocities (vx, vy) in place. body_rigid finds the
 * rigid motion (0: no mass, nothing to do), body_relax moves one node's
 * velocity towards it; the AVX2 node pass (kernel_avx2.c) relaxes four
 * nodes at a time with the same operations. */
SIM_ALWAYS_INLINE int body_rigid(const SimWorld *w, double hc, const double *px, const double *py,
                                  const double *vx, const double *vy, SimRigid *r)
{
    const int n = w->n_nodes;
    double M = 0.0, cx = 0.0, cy = 0.0, ux = 0.0, uy = 0.0;
    if (SIM_HAVE_AVX2 && w->simd) {
        double s[5];
        sim_sums_avx2(w, px, py, vx, vy, s);
        M = s[0], cx = s[1], cy = s[2], ux = s[3], uy = s[4];
    } else {
        for (int i = 0; i < n; i++) {
            double m = w->mass[i];
            M += m;
            cx += m * px[i];
            cy += m * py[i];
            ux += m * vx[i];
            uy += m * vy[i];
        }
    }
    if (!(M > 0.0))
        return 0;
    cx /= M, cy /= M, ux /= M, uy /= M;
    double L = 0.0, I = 0.0;
    if (SIM_HAVE_AVX2 && w->simd) {
        sim_moments_avx2(w, px, py, vx, vy, cx, cy, ux, uy, &L, &I);
    } else {
        for (int i = 0; i < n; i++) {
            double m = w->mass[i], rx = px[i] - cx, ry = py[i] - cy;
            L += m * (rx * (vy[i] - uy) - ry * (vx[i] - ux));
            I += m * (rx * rx + ry * ry);
        }
    }
    *r = (SimRigid){cx, cy, ux, uy, I > 0.0 ? L / I : 0.0, 1.0 / (1.0 + hc)};
    return 1;
}

/* v <- v_r + (v - v_r) f at node i, r from body_rigid. */
SIM_ALWAYS_INLINE void body_relax(const SimRigid *r, double x, double y, double *u, double *v)
{
    double gx = r->ux - r->om * (y - r->cy), gy = r->uy + r->om * (x - r->cx);
    *u = gx + (*u - gx) * r->f;
    *v = gy + (*v - gy) * r->f;
}

SIM_ALWAYS_INLINE void body_damp(const SimWorld *w, double hc, const double *px, const double *py,
                                 double *vx, double *vy)
{
    SimRigid r;
    if (!body_rigid(w, hc, px, py, vx, vy, &r))
        return;
    for (int i = 0; i < w->n_nodes; i++)
        body_relax(&r, px[i], py[i], &vx[i], &vy[i]);
}

/* The ground y = 0 is rigid and the contact inelastic, at the velocity
 * level (Moreau's time-stepping for unilateral contact, restitution 0): a
 * node whose step would end at y_end < 0 receives the normal impulse (per
 * unit mass, a velocity) J = -y_end / h that puts it on the ground, and
 * Coulomb friction bounded by the same impulse: its tangential velocity u
 * loses at most mu J and stops rather than reverses. At rest J = h N / m
 * (N the node's load), so the bound is Coulomb's mu N h / m; in an impact
 * J is the approach speed, so a landing foot can stop sliding. No
 * penetration, no bounce, no contact stiffness: the ground adds no
 * frequency to the step limit and no time scale to resolve. Returns J
 * (0 off the ground); *v and *u are updated. */
SIM_ALWAYS_INLINE double ground_contact(double mu, double h, double y_end, double *u, double *v)
{
    if (!(y_end < 0.0))
        return 0.0;
    double J = -y_end / h;
    *v += J;
    double dv = mu * J, au = fabs(*u);
    double nu = au > dv ? au - dv : 0.0;
    *u = *u < 0.0 ? -nu : nu;
    return J;
}

/* The same constraint after a step that ignored it (RK4, backward Euler):
 * the end state (x, y, u, v) of each node is corrected by the impulse and
 * its displacement h J (first order, like the step's own contact). */
SIM_ALWAYS_INLINE void ground_project(const SimStepCtx *ctx, double *px, double *py, double *vx, double *vy)
{
    const double mu = (ctx->terms & SIM_TERM_FRICTION) ? ctx->p->friction : 0.0, h = ctx->h;
    for (int i = 0; i < ctx->w->n_nodes; i++) {
        double u0 = vx[i], v0 = vy[i];
        if (ground_contact(mu, h, py[i], &vx[i], &vy[i]) > 0.0) {
            px[i] += h * (vx[i] - u0);
            py[i] += h * (vy[i] - v0);
        }
    }
}

#endif
