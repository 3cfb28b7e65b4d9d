/* SPDX-License-Identifier: GPL-3.0-or-later */
/* sim_internal.h - what the sim module's files share and nobody else
 * uses. */
#ifndef MM_SIM_INTERNAL_H
#define MM_SIM_INTERNAL_H

#include <math.h>

#include "sim.h"

#define SIM_PI 3.14159265358979323846

#define SIM_CHECK_EVERY 16 /* steps between non-finite / strain checks */

/* The constants of one stepping call (Box2D's b2StepContext): the world,
 * the parameters, the term set (SIM_TERM_*), the spring constants
 * (locomotion or disc) and the step. Built by the public steps, passed
 * down to the kernel and the integrators, never stored. Functions copy
 * the fields they use into locals first, so a constant term set still
 * folds away and the loops keep their constants in registers. */
typedef struct SimStepCtx {
    SimWorld *w;
    const SimParams *p;
    unsigned terms;
    double k, c; /* spring stiffness M/s^2, damping M/s */
    double h;    /* step, s */
} SimStepCtx;

/* Gravity of a term set (L/s^2, as a vector in the scene's frame): 0
 * without GRAVITY; (0, gravity) on land; shore_gravity with BUOYANCY;
 * tilted by slope degrees with SLOPE (the slope's frame: x up it). */
static inline void sim_gravity_vector(const SimParams *p, unsigned terms, double *gx, double *gy)
{
    double g = (terms & SIM_TERM_GRAVITY) ? ((terms & SIM_TERM_BUOYANCY) ? p->shore_gravity : p->gravity) : 0.0;
    *gx = 0.0, *gy = g;
    if (terms & SIM_TERM_SLOPE) {
        double a = p->slope * (SIM_PI / 180.0);
        *gx = g * sin(a), *gy = g * cos(a);
    }
}

/* The AVX2 force kernel (kernel_avx2.c) is built on x86-64 with GCC or
 * clang; elsewhere only the scalar loops exist. A build with
 * -DSIM_HAVE_AVX2=0 (CPPFLAGS) has only the scalar loops anywhere. */
#ifndef SIM_HAVE_AVX2
#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
#define SIM_HAVE_AVX2 1
#else
#define SIM_HAVE_AVX2 0
#endif
#endif

/* 1 when this CPU and OS run AVX2 code (cpuid, xgetbv), else 0. Cannot
 * fail. */
int sim_cpu_has_avx2(void);

/* The force kernel's terms before the collisions (sim_kernel.inl's
 * forces()) four at a time: (fx, fy) = gravity or zero, then springs (k,
 * c; rest lengths actuated when terms has ACTUATION), pressure and drag
 * when terms has them, at state (px, py, vx, vy); the same bits as the
 * scalar loops. Uses w->kr. Only where sim_cpu_has_avx2() is 1. */
void sim_kernel_avx2(const SimWorld *w, unsigned terms, const SimParams *p, double k, double c,
                     const double *px, const double *py, const double *vx, const double *vy, double *fx,
                     double *fy);

/* The body's rigid motion for body damping (sim_kernel.inl): centre of
 * mass (cx, cy), its velocity (ux, uy), angular velocity om, and the
 * implicit factor f = 1 / (1 + h c_body). */
typedef struct SimRigid {
    double cx, cy, ux, uy, om, f;
} SimRigid;

/* body_rigid's sums s = (M, sum m x, sum m y, sum m vx, sum m vy), the
 * products four nodes at a time, each sum in node order (the same bits
 * as the scalar loop). */
void sim_sums_avx2(const SimWorld *w, const double *px, const double *py, const double *vx,
                   const double *vy, double s[5]);

/* body_rigid's angular momentum L and moment of inertia I about (cx,
 * cy), the terms four nodes at a time and summed in node order (the
 * same bits as the scalar loop). */
void sim_moments_avx2(const SimWorld *w, const double *px, const double *py, const double *vx,
                      const double *vy, double cx, double cy, double ux, double uy, double *L, double *I);

/* run_euler's pass over the nodes, four at a time (the same bits as
 * step.c's loops): a set of */
#define SIM_NODES_KICK 1u    /* v += h f / m */
#define SIM_NODES_VISCOUS 2u /* v = (v + h f / m) / (1 + hg / m) */
#define SIM_NODES_GROUND 4u  /* ground_contact (sim_kernel.inl) with mu */
#define SIM_NODES_DRIFT 8u   /* x += h v */
#define SIM_NODES_RELAX 16u  /* body_relax towards rigid (before the ground) */
void sim_nodes_avx2(SimWorld *w, unsigned what, double h, double hg, double mu, const SimRigid *rigid);

/* 1 when the nodes' sum |x| + |y| + |vx| + |vy| (any order) is below
 * 1e300: every value finite and check_finite's sum bound to be; 0 when
 * not finite or too large to tell. Cannot fail. */
int sim_bounded_avx2(const SimWorld *w);

/* A bit of sim_kernel_avx2's terms (above every SIM_TERM_*): leave the
 * force in w->kr's records, fx and fy unwritten, for
 * sim_disc_nodes_avx2. */
#define SIM_KERNEL_RECORDS (1u << 30)

/* The disc step's node pass after sim_kernel_avx2 with
 * SIM_KERNEL_RECORDS: fx, fy from the records, then sim_nodes_avx2's
 * VISCOUS | DRIFT (the same bits); with bound, sim_bounded_avx2's answer
 * on the new state, else 0. */
int sim_disc_nodes_avx2(SimWorld *w, double h, double hg, int bound);

/* step.c's osc_rotate_act four nodes at a time (the same bits). */
void sim_osc_rotate_act_avx2(SimWorld *w, double amp);

/* Strain bound and finiteness of the current state: 0 or SIM_FLAG_*. */
unsigned sim_check_state(const SimWorld *w, const SimParams *p);

/* Oscillators (step.c): (osc_s, osc_c) = sin/cos(omega t + phi) exactly. */
void sim_osc_sync(SimWorld *w, double t);

/* A ramped linearly from 0 at t = 0 to A at t = warmup. */
static inline double sim_ramp_amp(const SimParams *p, double t)
{
    if (!(p->warmup > 0.0) || t >= p->warmup)
        return p->amplitude;
    return t <= 0.0 ? 0.0 : p->amplitude * (t / p->warmup);
}

/* act = amp sin(omega t + phi) from the oscillator state. */
static inline void sim_set_act(SimWorld *w, double amp)
{
    for (int i = 0; i < w->n_nodes; i++)
        w->act[i] = amp * w->osc_s[i];
}

/* Collisions (collide.c): penalty f = k_collide (r - d) n for an outline
 * node closer than r to an outline edge, the reaction to the edge's ends
 * by the contact parameter, added to (fx, fy) at positions (px, py);
 * rebuilds the candidate list first when it may have gone stale. */
void sim_collide_forces(SimWorld *w, const SimParams *p, const double *px, const double *py,
                        double *fx, double *fy);

/* One outline edge's strip while the collision list is built (collide.c):
 * the sorted outline nodes' coordinates (x, y) and the one tested for
 * range (o: y along x, x along y), their node ids, the edge (a, b, index
 * e) from (ax, ay) along (ex, ey) with 1/|e|^2, the range [q0, q1] of the
 * other coordinate and the squared reach. */
typedef struct SimStrip {
    const double *x, *y, *o;
    const int32_t *ord;
    double ax, ay, ex, ey, inv_ee, q0, q1, reach2;
    int a, b, e;
} SimStrip;

/* The strip's nodes k in [lo, end) in range and within reach of the
 * segment (not a or b), appended to (pn, pe) in k order while np < cap,
 * four at a time; returns the new np. The same list as collide.c's scalar
 * strip. Only where sim_cpu_has_avx2() is 1. */
int sim_strip_avx2(const SimStrip *st, int lo, int end, int32_t *pn, int32_t *pe, int np, int cap);

/* Backward Euler (backward_euler.c): nsteps steps of ctx's size, term set
 * and spring constants; flags as the other integrators. */
unsigned sim_run_backward_euler(const SimStepCtx *ctx, int nsteps);

#endif
