/* SPDX-License-Identifier: GPL-3.0-or-later */
/* backward_euler.c - the implicit integrator (SIM_INT_BACKWARD_EULER):
 * Newton on the backward-Euler residual, matrix-free CG, line search and
 * recursive step halving, around the same force kernel (sim_kernel.inl)
 * as the explicit integrators. */
#include "sim_internal.h"

#include <math.h>
#include <string.h>

#include "sim_kernel.inl"

#define SIM_CG_ITERS 200 /* CG iterations per Newton step at most */
#define SIM_CG_TOL 1e-8  /* relative residual to stop CG */

static double dotn(const double *a, const double *b, int n)
{
    double s = 0.0;
    for (int i = 0; i < n; i++)
        s += a[i] * b[i];
    return s;
}

static double maxabs(const double *a, int n)
{
    double m = 0.0;
    for (int i = 0; i < n; i++)
        m = fabs(a[i]) > m ? fabs(a[i]) : m;
    return m;
}

/* One step of size h from (x0, v0) at time t solves the backward-Euler
 * residual for the new velocity v (x = x0 + h v, forces at t + h):
 *   g(v) = M (v - v0) - h f(x0 + h v, v) = 0.
 * Newton on g: J dv = -g with J q = M q - h (f(x + d h q, v + d q) - f) / d
 * ~ (M - h D - h^2 K) q, applied matrix-free by a forward difference of the
 * force and solved by CG (at most SIM_CG_ITERS iterations, relative
 * residual SIM_CG_TOL); a backtracking line search halves the Newton step
 * until |g| falls by the Armijo factor. Converged when |g| <= SIM_BE_RTOL
 * |g(v0)| or |g| <= SIM_BE_ATOL (M |v0| + h |f(x0 + h v0, v0)|). A step
 * that does not converge in SIM_BE_NEWTON iterations (or whose line search
 * fails) is split into two halves, recursively to SIM_BE_DEPTH levels; at
 * the last level the iterate with the smallest finite residual is taken
 * (counted in w->be_unconverged). Viscosity and friction are applied
 * after the solve, as for the explicit schemes.
 *
 * The rigid ground (land) enters the solve as the limit it is of a stiff
 * convex penalty: f_y = SIM_BE_GROUND_K (-y) below y = 0 (a node carrying
 * the weight of a 256-cell column sinks ~1e-4 L), so the step keeps
 * backward Euler's energy inequality at any size; Coulomb friction is
 * bounded by that normal force after the solve. (A bound constraint
 * v_y >= -y0 / h in the Newton solve was tried: with friction after the
 * solve it made energy at steps of a second, and with smoothed friction in
 * the solve Newton stopped converging.) */
#define SIM_BE_GROUND_K 1e6 /* M/s^2 */
#define SIM_BE_NEWTON 12  /* Newton iterations per attempt at most */
#define SIM_BE_RTOL 1e-6  /* |g| relative to |g(v0)| */
#define SIM_BE_ATOL 1e-10 /* |g| relative to M |v0| + h |f| */
#define SIM_BE_LS 12      /* line-search halvings at most */
#define SIM_BE_DEPTH 10   /* step halvings at most: h / 1024 */

/* Scratch layout (n doubles per slot): x0 y0 u0 w0 | F (2) | g (2) | r (2)
 * | pp (2) | Ap (2) | dv (2) | tx ty tu tw | fn0 | v (2) | vt (2) | gt (2)
 * | vbest (2) | Ft (2) = 35 slots. */
SIM_ALWAYS_INLINE double *be_slot(SimWorld *w, int k)
{
    return w->scratch + (size_t)k * (size_t)w->n_nodes;
}

static double norm2n(const double *a, int n)
{
    return sqrt(dotn(a, a, n));
}

/* The ground's penalty at heights y into fy, and into w->fn (friction). */
static void be_ground(const SimStepCtx *ctx, const double *y, double *fy)
{
    if (!(ctx->terms & SIM_TERM_GROUND))
        return;
    SimWorld *w = ctx->w;
    for (int i = 0; i < w->n_nodes; i++) {
        double f = y[i] < 0.0 ? -SIM_BE_GROUND_K * y[i] : 0.0;
        w->fn[i] = f;
        fy[i] += f;
    }
}

/* F = f(x0 + h v, v), g = M (v - v0) - h F; returns |g|. */
static double be_residual(const SimStepCtx *ctx, const double *v, double *F, double *g)
{
    SimWorld *w = ctx->w;
    const double h = ctx->h;
    const int n = w->n_nodes;
    const double *x0 = be_slot(w, 0), *y0 = be_slot(w, 1), *u0 = be_slot(w, 2), *w0 = be_slot(w, 3);
    double *tx = be_slot(w, 16), *ty = be_slot(w, 17);
    for (int i = 0; i < n; i++) {
        tx[i] = x0[i] + h * v[i];
        ty[i] = y0[i] + h * v[n + i];
    }
    forces(ctx, tx, ty, v, v + n, F, F + n);
    be_ground(ctx, ty, F + n);
    for (int i = 0; i < n; i++) {
        g[i] = w->mass[i] * (v[i] - u0[i]) - h * F[i];
        g[n + i] = w->mass[i] * (v[n + i] - w0[i]) - h * F[n + i];
    }
    return norm2n(g, 2 * n);
}

/* out = J q at the iterate v with force F = f(x0 + h v, v). */
static void be_jv(const SimStepCtx *ctx, const double *v, const double *F, const double *q, double *out,
                  double scale)
{
    SimWorld *w = ctx->w;
    const double h = ctx->h;
    const int n = w->n_nodes;
    const double *x0 = be_slot(w, 0), *y0 = be_slot(w, 1);
    double *tx = be_slot(w, 16), *ty = be_slot(w, 17), *tu = be_slot(w, 18), *tw = be_slot(w, 19);
    double *Ft = be_slot(w, 33);
    double qm = maxabs(q, 2 * n);
    if (qm == 0.0) {
        memset(out, 0, 2 * (size_t)n * sizeof *out);
        return;
    }
    double d = 1.5e-8 * scale / qm;
    for (int i = 0; i < n; i++) {
        tx[i] = x0[i] + h * (v[i] + d * q[i]);
        ty[i] = y0[i] + h * (v[n + i] + d * q[n + i]);
        tu[i] = v[i] + d * q[i];
        tw[i] = v[n + i] + d * q[n + i];
    }
    forces(ctx, tx, ty, tu, tw, Ft, Ft + n);
    be_ground(ctx, ty, Ft + n);
    for (int i = 0; i < n; i++) {
        out[i] = w->mass[i] * q[i] - h * (Ft[i] - F[i]) / d;
        out[n + i] = w->mass[i] * q[n + i] - h * (Ft[n + i] - F[n + i]) / d;
    }
}

/* CG on J dv = -g from dv = 0, at the iterate v with force F (at most
 * SIM_CG_ITERS iterations, relative residual SIM_CG_TOL); without any
 * positive curvature, a mass-scaled gradient step. Kept out of line: GCC
 * then compiles the CG loop with the kernel inlined in it on its own (a
 * 16x16 lattice, 2 s of backward Euler in water and on land: 1.48 G
 * instructions, against 1.59 G inlined into be_try). */
__attribute__((noinline)) static void be_cg(const SimStepCtx *ctx, const double *v, const double *F,
                                             const double *g, double scale, double *dv)
{
    SimWorld *w = ctx->w;
    const int n = w->n_nodes, n2 = 2 * n;
    double *r = be_slot(w, 8), *pp = be_slot(w, 10), *Ap = be_slot(w, 12);
    memset(dv, 0, (size_t)n2 * sizeof *dv);
    for (int i = 0; i < n2; i++)
        r[i] = pp[i] = -g[i];
    double rr = dotn(r, r, n2), bb = rr;
    for (int ci = 0; ci < SIM_CG_ITERS && rr > SIM_CG_TOL * SIM_CG_TOL * bb; ci++) {
        be_jv(ctx, v, F, pp, Ap, scale);
        double pAp = dotn(pp, Ap, n2);
        if (!(pAp > 0.0)) {
            if (ci == 0) /* no positive curvature at all: a mass-scaled gradient step */
                for (int i = 0; i < n2; i++)
                    dv[i] = -g[i] * w->inv_mass[i < n ? i : i - n];
            break;
        }
        double alpha = rr / pAp;
        for (int i = 0; i < n2; i++) {
            dv[i] += alpha * pp[i];
            r[i] -= alpha * Ap[i];
        }
        double rr1 = dotn(r, r, n2);
        double beta = rr1 / rr;
        rr = rr1;
        for (int i = 0; i < n2; i++)
            pp[i] = r[i] + beta * pp[i];
    }
}

/* Backtracking line search on |g| along dv from v (|g(v)| = gn): the
 * first a = 1, 1/2, ... (SIM_BE_LS halvings) with an Armijo decrease
 * leaves vt, its force Ft and residual gt and returns 1 (|g(vt)| in
 * *gtn); 0 when none does. */
static int be_line_search(const SimStepCtx *ctx, const double *v, const double *dv, double gn, double *vt,
                          double *Ft, double *gt, double *gtn)
{
    const int n2 = 2 * ctx->w->n_nodes;
    double a = 1.0;
    for (int ls = 0; ls <= SIM_BE_LS; ls++, a *= 0.5) {
        for (int i = 0; i < n2; i++)
            vt[i] = v[i] + a * dv[i];
        *gtn = be_residual(ctx, vt, Ft, gt);
        if (*gtn <= (1.0 - 1e-4 * a) * gn)
            return 1;
    }
    return 0;
}

/* Writes the step from (x0, v0) with the new velocity vs: friction
 * (normal forces F of vs; recomputed when refresh), the viscous medium,
 * x = x0 + h v, t = t1. */
static void be_accept(const SimStepCtx *ctx, const double *vs, int refresh, double *F, double *g, double t1)
{
    SimWorld *w = ctx->w;
    const SimParams *p = ctx->p;
    const unsigned terms = ctx->terms;
    const double h = ctx->h;
    const int n = w->n_nodes;
    const double *x0 = be_slot(w, 0), *y0 = be_slot(w, 1);
    double *fn0 = be_slot(w, 20);
    double *px = w->px, *py = w->py, *vx = w->vx, *vy = w->vy;
    /* normal forces for friction at the accepted iterate */
    if (terms & SIM_TERM_FRICTION) {
        if (refresh)
            be_residual(ctx, vs, F, g);
        memcpy(fn0, w->fn, (size_t)n * sizeof *fn0);
    }
    for (int i = 0; i < n; i++) {
        vx[i] = vs[i];
        vy[i] = vs[n + i];
    }
    if (terms & SIM_TERM_VISCOUS) {
        for (int i = 0; i < n; i++) {
            double d = 1.0 / (1.0 + h * p->disc_viscosity * w->inv_mass[i]);
            vx[i] *= d;
            vy[i] *= d;
        }
    }
    if (terms & SIM_TERM_FRICTION) { /* Coulomb: |dv_x| <= mu h N / m, stopping, not reversing */
        const double mu_h = p->friction * h;
        for (int i = 0; i < n; i++) {
            double dv = mu_h * fn0[i] * w->inv_mass[i], au = fabs(vx[i]);
            double nu = au > dv ? au - dv : 0.0;
            vx[i] = vx[i] < 0.0 ? -nu : nu;
        }
    }
    for (int i = 0; i < n; i++) {
        px[i] = x0[i] + h * vx[i];
        py[i] = y0[i] + h * vy[i];
    }
    w->t = t1;
}

/* One attempt at a step of size h = ctx->h from the world's state at
 * w->t: Newton (be_cg, be_line_search) from v0 until converged. On
 * success (or when `accept` is set: then the best iterate) writes the new
 * state and t + h and returns 1; otherwise leaves the world's state as it
 * was and returns 0. */
static int be_try(const SimStepCtx *ctx, int accept)
{
    SimWorld *w = ctx->w;
    const SimParams *p = ctx->p;
    const double h = ctx->h;
    const int n = w->n_nodes, n2 = 2 * n;
    double *x0 = be_slot(w, 0), *y0 = be_slot(w, 1), *u0 = be_slot(w, 2), *w0 = be_slot(w, 3);
    double *F = be_slot(w, 4), *g = be_slot(w, 6), *dv = be_slot(w, 14);
    double *v = be_slot(w, 21), *vt = be_slot(w, 23), *gt = be_slot(w, 25), *vbest = be_slot(w, 27);
    double *Ft = be_slot(w, 29);
    double t1 = w->t + h;
    if (ctx->terms & SIM_TERM_ACTUATION) {
        sim_osc_sync(w, t1);
        sim_set_act(w, sim_ramp_amp(p, t1));
    }
    memcpy(x0, w->px, (size_t)n * sizeof *x0);
    memcpy(y0, w->py, (size_t)n * sizeof *y0);
    memcpy(u0, w->vx, (size_t)n * sizeof *u0);
    memcpy(w0, w->vy, (size_t)n * sizeof *w0);
    /* body damping first, on the start velocities (it only takes out
       deformation energy), then the implicit step from them: each part
       dissipates, so the step does; applied after the solve it moved the
       positions off the solve's minimiser (energy grew at h = 2 s) */
    if (!(ctx->terms & SIM_TERM_VISCOUS) && p->c_body > 0.0)
        body_damp(w, h * p->c_body, x0, y0, u0, w0);
    memcpy(v, u0, (size_t)n * sizeof *v);
    memcpy(v + n, w0, (size_t)n * sizeof *v);
    double scale = 1.0 + maxabs(x0, n) + maxabs(y0, n) + maxabs(u0, n) + maxabs(w0, n);
    double gn = be_residual(ctx, v, F, g);
    double mv = 0.0;
    for (int i = 0; i < n; i++)
        mv += w->mass[i] * w->mass[i] * (u0[i] * u0[i] + w0[i] * w0[i]);
    double tol = fmax(SIM_BE_RTOL * gn, SIM_BE_ATOL * (sqrt(mv) + h * norm2n(F, n2)));
    double best = gn;
    memcpy(vbest, v, (size_t)n2 * sizeof *v);
    int ok = gn <= tol;
    for (int it = 0; it < SIM_BE_NEWTON && !ok && isfinite(gn); it++) {
        w->be_newton++;
        be_cg(ctx, v, F, g, scale, dv);
        double gtn = INFINITY;
        if (!be_line_search(ctx, v, dv, gn, vt, Ft, gt, &gtn))
            break;
        memcpy(v, vt, (size_t)n2 * sizeof *v);
        memcpy(F, Ft, (size_t)n2 * sizeof *F);
        memcpy(g, gt, (size_t)n2 * sizeof *g);
        gn = gtn;
        if (gn < best) {
            best = gn;
            memcpy(vbest, v, (size_t)n2 * sizeof *v);
        }
        ok = gn <= tol;
    }
    if (!ok && !accept)
        return 0; /* state untouched: px..vy still hold x0, v0 */
    if (!ok)
        w->be_unconverged++;
    be_accept(ctx, ok ? v : vbest, !ok, F, g, t1);
    return 1;
}

/* A step of size ctx->h: tried whole, else as two halves (recursively,
 * depth bounded by SIM_BE_DEPTH; the recursion uses no scratch across
 * calls). */
static void be_advance(const SimStepCtx *ctx, int depth)
{
    if (be_try(ctx, depth >= SIM_BE_DEPTH))
        return;
    SimWorld *w = ctx->w;
    w->be_halvings++;
    double t_end = w->t + ctx->h;
    SimStepCtx half = *ctx;
    half.h = 0.5 * ctx->h;
    be_advance(&half, depth + 1);
    half.h = t_end - w->t;
    be_advance(&half, depth + 1);
}

unsigned sim_run_backward_euler(const SimStepCtx *ctx, int nsteps)
{
    SimWorld *w = ctx->w;
    const double h = ctx->h;
    unsigned flags = 0;
    double t_start = w->t;
    for (int step = 0; step < nsteps; step++) {
        be_advance(ctx, 0);
        w->t = t_start + (double)(step + 1) * h; /* no drift of t from the halvings */
        w->n_steps++;
        if (ctx->terms & SIM_TERM_ACTUATION)
            w->osc_step = w->n_steps; /* be_advance synchronised them at t */
        if ((step + 1) % SIM_CHECK_EVERY == 0 || step + 1 == nsteps) {
            flags = sim_check_state(w, ctx->p);
            if (flags)
                break;
        }
    }
    return flags;
}
