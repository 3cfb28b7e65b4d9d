/* SPDX-License-Identifier: GPL-3.0-or-later */
/* step.c - the explicit integrators (semi-implicit Euler, RK4) around
 * the force kernel (sim_kernel.inl), the state checks, the oscillators,
 * and the public steps: the general step and the specialised scene steps.
 * Collisions are in collide.c, backward Euler in backward_euler.c.
 *
 * Oscillators: sin/cos of (omega t + phi) is computed once per node per
 * step without calling sin(): (s, c) is rotated by the node's
 * (cos omega h, sin omega h) each step, and re-synchronised exactly with
 * sin/cos every SIM_OSC_RESYNC steps of the run (w->n_steps) and when the
 * state is stale (a new run, new nodes, a step without actuation). The
 * count is the run's, not the call's: a run stepped in chunks (render's
 * recorder) is the same bits as in one call. */
#include "sim_internal.h"

#include <math.h>
#include <string.h>

#include "sim_kernel.inl"

#define SIM_OSC_RESYNC 256 /* steps between exact sin/cos re-syncs (drift ~1e-14) */

/* ---- oscillators ------------------------------------------------------ */

void sim_osc_sync(SimWorld *w, double t)
{
    for (int i = 0; i < w->n_nodes; i++) {
        double a = w->omega[i] * t + w->phase[i];
        w->osc_s[i] = sin(a);
        w->osc_c[i] = cos(a);
    }
}

static void osc_tables(SimWorld *w, double h)
{
    for (int i = 0; i < w->n_nodes; i++) {
        w->rot_c[i] = cos(w->omega[i] * h);
        w->rot_s[i] = sin(w->omega[i] * h);
    }
}

static void osc_rotate(SimWorld *w)
{
    double *restrict s = w->osc_s, *restrict c = w->osc_c;
    const double *restrict rc = w->rot_c, *restrict rs = w->rot_s;
    for (int i = 0; i < w->n_nodes; i++) {
        double s1 = s[i] * rc[i] + c[i] * rs[i];
        double c1 = c[i] * rc[i] - s[i] * rs[i];
        s[i] = s1;
        c[i] = c1;
    }
}

/* osc_rotate fused with set_act(amp): one pass per step instead of two,
 * two nodes per two-lane operation (lane-wise the same arithmetic). */
static void osc_rotate_act(SimWorld *w, double amp)
{
    double *restrict s = w->osc_s, *restrict c = w->osc_c, *restrict act = w->act;
    const double *restrict rc = w->rot_c, *restrict rs = w->rot_s;
    const int n = w->n_nodes;
    int i = 0;
    for (; i + 2 <= n; i += 2) {
        v2d si = ld2(s + i), ci = ld2(c + i), rci = ld2(rc + i), rsi = ld2(rs + i);
        v2d s1 = si * rci + ci * rsi;
        v2d c1 = ci * rci - si * rsi;
        st2(s + i, s1);
        st2(c + i, c1);
        st2(act + i, amp * s1);
    }
    for (; i < n; i++) {
        double s1 = s[i] * rc[i] + c[i] * rs[i];
        double c1 = c[i] * rc[i] - s[i] * rs[i];
        s[i] = s1;
        c[i] = c1;
        act[i] = amp * s1;
    }
}

/* ---- state checks ------------------------------------------------------ */

static unsigned check_finite(const SimWorld *w)
{
    /* the sum below of values whose magnitudes sum to less than 1e300
     * cannot overflow: finite (its partial sums stay within 1 + 1e-12 of
     * that); otherwise the sum decides, as always */
    if (SIM_HAVE_AVX2 && w->simd && sim_bounded_avx2(w))
        return 0u;
    double sum = 0.0;
    for (int i = 0; i < w->n_nodes; i++)
        sum += w->px[i] + w->py[i] + w->vx[i] + w->vy[i];
    return isfinite(sum) ? 0u : SIM_FLAG_NONFINITE;
}

unsigned sim_check_state(const SimWorld *w, const SimParams *p)
{
    if (check_finite(w))
        return SIM_FLAG_NONFINITE;
    double hi = (1.0 + p->strain_max), lo = (1.0 - p->strain_max);
    double hi2 = hi * hi, lo2 = lo > 0.0 ? lo * lo : -1.0;
    for (int s = 0; s < w->n_springs; s++) {
        int a = w->sa[s], b = w->sb[s];
        double dx = w->px[b] - w->px[a], dy = w->py[b] - w->py[a];
        double l2 = dx * dx + dy * dy, r2 = w->rest[s] * w->rest[s];
        if (l2 > hi2 * r2 || l2 < lo2 * r2)
            return SIM_FLAG_STRAIN;
    }
    return 0;
}

/* ---- integrators ------------------------------------------------------- */

/* Semi-implicit (symplectic) Euler: v += h f/m (viscous medium implicit:
 * v = (v + h f/m) / (1 + h gamma/m)); the body damping (body_damp); the
 * ground's impulse and friction (ground_contact); x += h v. */
SIM_ALWAYS_INLINE unsigned run_euler(const SimStepCtx *in, int nsteps)
{
    /* A local copy whose address never leaves this function (forces() is
     * inlined): the compiler keeps its fields in registers across the
     * calls below and folds a constant term set; read through `in`, they
     * were reloaded after every call (+2.3 % instructions per step). */
    const SimStepCtx local = *in, *ctx = &local;
    SimWorld *w = ctx->w;
    const SimParams *p = ctx->p;
    const unsigned terms = ctx->terms;
    const double h = ctx->h;
    const int n = w->n_nodes;
    double *px = w->px, *py = w->py, *vx = w->vx, *vy = w->vy, *fx = w->fx, *fy = w->fy;
    if (terms & SIM_TERM_ACTUATION) {
        if (w->osc_step != w->n_steps)
            sim_osc_sync(w, w->t);
        osc_tables(w, h);
    }
    unsigned flags = 0;
    if (terms & SIM_TERM_ACTUATION)
        sim_set_act(w, sim_ramp_amp(p, w->t));
    /* the locomotion scenes' body damping (not the disc scene's medium) */
    const double c_body = (terms & SIM_TERM_VISCOUS) ? 0.0 : p->c_body;
    const double mu = (terms & SIM_TERM_FRICTION) ? p->friction : 0.0;
    const int simd = SIM_HAVE_AVX2 && w->simd;
    const unsigned ground = (terms & SIM_TERM_GROUND) ? SIM_NODES_GROUND : 0u;
    /* the disc scene with AVX2: the force stays in the kernel's records
       for the node pass, which also takes check_finite's bound */
    const int disc_simd = simd && terms == SIM_TERMS_DISC;
    int bounded = 0;
    for (int step = 0; step < nsteps; step++) {
        const int check = (step + 1) % SIM_CHECK_EVERY == 0 || step + 1 == nsteps;
        if (disc_simd) {
            sim_kernel_avx2(w, terms | SIM_KERNEL_RECORDS, p, ctx->k, ctx->c, px, py, vx, vy, fx, fy);
            bounded = sim_disc_nodes_avx2(w, h, h * p->disc_viscosity, check);
        } else {
            forces(ctx, px, py, vx, vy, fx, fy);
        }
        /* kick, friction projection and drift fused into one pass per node */
        if (disc_simd) {
            /* done above */
        } else if (terms & SIM_TERM_VISCOUS) {
            const double hg = h * p->disc_viscosity;
            if (simd)
                sim_nodes_avx2(w, SIM_NODES_VISCOUS | SIM_NODES_DRIFT, h, hg, 0.0, NULL);
            else
                for (int i = 0; i < n; i++) {
                    double im = w->inv_mass[i];
                    double d = 1.0 / (1.0 + hg * im);
                    vx[i] = (vx[i] + h * fx[i] * im) * d;
                    vy[i] = (vy[i] + h * fy[i] * im) * d;
                    px[i] += h * vx[i];
                    py[i] += h * vy[i];
                }
        } else if (c_body > 0.0 && simd) {
            /* the kick, the body's rigid motion (it needs every kicked velocity),
               then the relaxation, the ground and the drift in one pass (each
               node's operations in the order of the loops below) */
            sim_nodes_avx2(w, SIM_NODES_KICK, h, 0.0, mu, NULL);
            SimRigid rigid;
            unsigned relax = body_rigid(w, h * c_body, px, py, vx, vy, &rigid) ? SIM_NODES_RELAX : 0u;
            sim_nodes_avx2(w, relax | ground | SIM_NODES_DRIFT, h, 0.0, mu, &rigid);
        } else if (c_body > 0.0) {
            /* the kick, the body damping (it needs every kicked velocity), then
               the ground and the drift */
            for (int i = 0; i < n; i++) {
                double im = w->inv_mass[i];
                vx[i] += h * fx[i] * im;
                vy[i] += h * fy[i] * im;
            }
            body_damp(w, h * c_body, px, py, vx, vy);
            for (int i = 0; i < n; i++) {
                if (terms & SIM_TERM_GROUND)
                    ground_contact(mu, h, py[i] + h * vy[i], &vx[i], &vy[i]);
                px[i] += h * vx[i];
                py[i] += h * vy[i];
            }
        } else if (simd) {
            sim_nodes_avx2(w, SIM_NODES_KICK | ground | SIM_NODES_DRIFT, h, 0.0, mu, NULL);
        } else if (terms & SIM_TERM_GROUND) {
            for (int i = 0; i < n; i++) {
                double im = w->inv_mass[i];
                double u = vx[i] + h * fx[i] * im;
                double v = vy[i] + h * fy[i] * im;
                ground_contact(mu, h, py[i] + h * v, &u, &v);
                vx[i] = u;
                vy[i] = v;
                px[i] += h * u;
                py[i] += h * v;
            }
        } else {
            for (int i = 0; i < n; i++) {
                double im = w->inv_mass[i];
                vx[i] += h * fx[i] * im;
                vy[i] += h * fy[i] * im;
                px[i] += h * vx[i];
                py[i] += h * vy[i];
            }
        }
        w->t += h;
        w->n_steps++;
        if (terms & SIM_TERM_ACTUATION) {
            if (w->n_steps % SIM_OSC_RESYNC == 0) {
                sim_osc_sync(w, w->t);
                sim_set_act(w, sim_ramp_amp(p, w->t));
            } else if (simd) {
                sim_osc_rotate_act_avx2(w, sim_ramp_amp(p, w->t));
            } else {
                osc_rotate_act(w, sim_ramp_amp(p, w->t));
            }
            w->osc_step = w->n_steps;
        }
        if (check) {
            /* the disc scene's springs change with development: only finiteness
               (bounded: check_finite's shortcut already taken on this state) */
            flags = (terms & SIM_TERM_VISCOUS) ? (bounded ? 0u : check_finite(w)) : sim_check_state(w, p);
            if (flags)
                break;
        }
    }
    return flags;
}

/* The end of an RK4 step from (x0, u0) with the weighted slope sums
 * (ax, ay, au, aw): x = x0 + h/6 sum, the viscous medium implicitly, the
 * body damping, then the ground constraint on the end state
 * (ground_project). */
static void rk4_finish(const SimStepCtx *ctx, double *S)
{
    SimWorld *w = ctx->w;
    const unsigned terms = ctx->terms;
    const double h = ctx->h;
    const int n = w->n_nodes;
    const double *x0 = S, *y0 = S + n, *u0 = S + 2 * n, *w0 = S + 3 * n;
    const double *ax = S + 8 * n, *ay = S + 9 * n, *au = S + 10 * n, *aw = S + 11 * n;
    double *px = w->px, *py = w->py, *vx = w->vx, *vy = w->vy;
    const double h6 = h / 6.0;
    for (int i = 0; i < n; i++) {
        px[i] = x0[i] + h6 * ax[i];
        py[i] = y0[i] + h6 * ay[i];
        vx[i] = u0[i] + h6 * au[i];
        vy[i] = w0[i] + h6 * aw[i];
    }
    if (terms & SIM_TERM_VISCOUS) {
        for (int i = 0; i < n; i++) {
            double d = 1.0 / (1.0 + h * ctx->p->disc_viscosity * w->inv_mass[i]);
            vx[i] *= d;
            vy[i] *= d;
        }
    }
    if (!(terms & SIM_TERM_VISCOUS) && ctx->p->c_body > 0.0)
        body_damp(w, h * ctx->p->c_body, px, py, vx, vy);
    if (terms & SIM_TERM_GROUND)
        ground_project(ctx, px, py, vx, vy);
}

/* Classical RK4 on (x, v). Oscillators are advanced by half steps (the
 * stages sit at t, t+h/2, t+h/2, t+h). Friction is projected after the
 * step with the normal forces of the first stage (x corrected by h dv);
 * the viscous medium is applied implicitly after the step. */
static unsigned run_rk4(const SimStepCtx *ctx, int nsteps)
{
    SimWorld *w = ctx->w;
    const SimParams *p = ctx->p;
    const unsigned terms = ctx->terms;
    const double h = ctx->h;
    const int n = w->n_nodes;
    double *S = w->scratch;
    double *x0 = S, *y0 = S + n, *u0 = S + 2 * n, *w0 = S + 3 * n;
    double *sx = S + 4 * n, *sy = S + 5 * n, *su = S + 6 * n, *sw = S + 7 * n;
    double *ax = S + 8 * n, *ay = S + 9 * n, *au = S + 10 * n, *aw = S + 11 * n; /* accumulators */
    double *px = w->px, *py = w->py, *vx = w->vx, *vy = w->vy, *fx = w->fx, *fy = w->fy;
    if (terms & SIM_TERM_ACTUATION) {
        if (w->osc_step != w->n_steps)
            sim_osc_sync(w, w->t);
        osc_tables(w, 0.5 * h);
    }
    static const double wgt[4] = {1.0, 2.0, 2.0, 1.0};
    static const double off[4] = {0.0, 0.5, 0.5, 1.0}; /* stage state = x0 + off[next] h k */
    unsigned flags = 0;
    for (int step = 0; step < nsteps; step++) {
        double t0 = w->t;
        memcpy(x0, px, (size_t)n * sizeof *px);
        memcpy(y0, py, (size_t)n * sizeof *py);
        memcpy(u0, vx, (size_t)n * sizeof *vx);
        memcpy(w0, vy, (size_t)n * sizeof *vy);
        memcpy(sx, px, (size_t)n * sizeof *px);
        memcpy(sy, py, (size_t)n * sizeof *py);
        memcpy(su, vx, (size_t)n * sizeof *vx);
        memcpy(sw, vy, (size_t)n * sizeof *vy);
        for (int st = 0; st < 4; st++) {
            if (terms & SIM_TERM_ACTUATION) {
                if (st == 1 || st == 3)
                    osc_rotate(w);
                sim_set_act(w, sim_ramp_amp(p, t0 + off[st] * h));
            }
            forces(ctx, sx, sy, su, sw, fx, fy);
            for (int i = 0; i < n; i++) {
                double kx = su[i], ky = sw[i];
                double kvx = fx[i] * w->inv_mass[i], kvy = fy[i] * w->inv_mass[i];
                if (st == 0) {
                    ax[i] = kx;
                    ay[i] = ky;
                    au[i] = kvx;
                    aw[i] = kvy;
                } else {
                    ax[i] += wgt[st] * kx;
                    ay[i] += wgt[st] * ky;
                    au[i] += wgt[st] * kvx;
                    aw[i] += wgt[st] * kvy;
                }
                if (st < 3) {
                    double o = off[st + 1] * h;
                    sx[i] = x0[i] + o * kx;
                    sy[i] = y0[i] + o * ky;
                    su[i] = u0[i] + o * kvx;
                    sw[i] = w0[i] + o * kvy;
                }
            }
        }
        rk4_finish(ctx, S);
        w->t = t0 + h;
        w->n_steps++;
        if (terms & SIM_TERM_ACTUATION) {
            if (w->n_steps % SIM_OSC_RESYNC == 0)
                sim_osc_sync(w, w->t);
            w->osc_step = w->n_steps;
        }
        if ((step + 1) % SIM_CHECK_EVERY == 0 || step + 1 == nsteps) {
            flags = sim_check_state(w, p);
            if (flags)
                break;
        }
    }
    if (terms & SIM_TERM_ACTUATION)
        sim_set_act(w, sim_ramp_amp(p, w->t));
    return flags;
}

/* ---- public steps ------------------------------------------------------ */

void sim_forces(SimWorld *w, const SimParams *p, unsigned terms)
{
    if (terms & SIM_TERM_ACTUATION)
        sim_set_act(w, sim_ramp_amp(p, w->t)); /* from the oscillator state of the last step */
    const SimStepCtx ctx = {w, p, terms, p->k_spring, p->c_spring, 0.0};
    forces(&ctx, w->px, w->py, w->vx, w->vy, w->fx, w->fy);
}

static unsigned step_any(const SimStepCtx *ctx, SimIntegrator integ, int nsteps)
{
    if (nsteps <= 0 || ctx->w->n_nodes == 0)
        return 0;
    switch (integ) {
    case SIM_INT_RK4: return run_rk4(ctx, nsteps);
    case SIM_INT_BACKWARD_EULER: return sim_run_backward_euler(ctx, nsteps);
    case SIM_INT_SYMPLECTIC_EULER: break;
    }
    return run_euler(ctx, nsteps);
}

unsigned sim_step_general(SimWorld *w, const SimParams *p, unsigned terms, SimIntegrator integ, double h,
                          int nsteps)
{
    if (terms & SIM_TERM_FRICTION)
        terms |= SIM_TERM_GROUND; /* friction needs the ground's normal impulse */
    const SimStepCtx ctx = {w, p, terms, p->k_spring, p->c_spring, h};
    return step_any(&ctx, integ, nsteps);
}

/* The scene steps: the term set is a constant (scene_step is forced
 * inline into each), so run_euler's branches fold away; RK4 and backward
 * Euler (costlier anyway) share the general code with the scene's set. */
SIM_ALWAYS_INLINE unsigned scene_step(SimWorld *w, const SimParams *p, const unsigned terms,
                                      SimIntegrator integ, double h, int nsteps)
{
    if (nsteps <= 0 || w->n_nodes == 0)
        return 0;
    const SimStepCtx ctx = {w, p, terms, p->k_spring, p->c_spring, h};
    if (integ == SIM_INT_SYMPLECTIC_EULER)
        return run_euler(&ctx, nsteps);
    return step_any(&ctx, integ, nsteps);
}

unsigned sim_water_step(SimWorld *w, const SimParams *p, SimIntegrator integ, double h, int nsteps)
{
    return scene_step(w, p, SIM_TERMS_WATER, integ, h, nsteps);
}

unsigned sim_land_step(SimWorld *w, const SimParams *p, SimIntegrator integ, double h, int nsteps)
{
    return scene_step(w, p, SIM_TERMS_LAND, integ, h, nsteps);
}

unsigned sim_uphill_step(SimWorld *w, const SimParams *p, SimIntegrator integ, double h, int nsteps)
{
    return scene_step(w, p, SIM_TERMS_UPHILL, integ, h, nsteps);
}

unsigned sim_shore_step(SimWorld *w, const SimParams *p, SimIntegrator integ, double h, int nsteps)
{
    return scene_step(w, p, SIM_TERMS_SHORE, integ, h, nsteps);
}

unsigned sim_disc_step(SimWorld *w, const SimParams *p, int nsteps)
{
    if (nsteps <= 0 || w->n_nodes == 0)
        return 0;
    const SimStepCtx ctx = {w, p, SIM_TERMS_DISC, p->disc_k, p->disc_c, p->disc_dt};
    return run_euler(&ctx, nsteps);
}

