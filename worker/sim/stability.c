/* SPDX-License-Identifier: GPL-3.0-or-later */
/* stability.c - the body's highest frequency and the step it allows.
 *
 * Linearised about the current shape, the springs' material stiffness is
 * K_s = sum k u u^T and the area term's is K_a = sum k_area g g^T (g the
 * gradient of the triangle's signed area); the spring damping matrix is
 * C = (c/k) K_s. The highest angular frequency is w_max = sqrt(lambda_max
 * (M^-1 (K_s + K_a))), found by power iteration (30 products, Rayleigh
 * quotient), bounded above by Gershgorin row sums. The collision penalty
 * adds at most k_collide/m to w^2 at a node. The ground is a constraint
 * applied by impulses (sim_kernel.inl), so it adds neither a frequency nor
 * a damping rate. */
#include "sim_internal.h"

#include <math.h>
#include <string.h>

#define SIM_POWER_ITERS 30

/* The operator's constants at the current shape, computed once for all
 * of the power iteration's products (they were recomputed in each, 60
 * times per chosen step): sm[i] = sqrt(1/m_i); per spring (len, ux, uy);
 * per triangle the area gradient's halves (gx[3], gy[3]). The same
 * operations as before on the same values, so the same bits. */
typedef struct StiffPre {
    double *sm, *sp, *tg;
} StiffPre;

static void stiff_pre(const SimWorld *w, double ka, const StiffPre *pre)
{
    const double *px = w->px, *py = w->py;
    for (int i = 0; i < w->n_nodes; i++)
        pre->sm[i] = sqrt(w->inv_mass[i]);
    for (int s = 0; s < w->n_springs; s++) {
        int a = w->sa[s], b = w->sb[s];
        double dx = px[b] - px[a], dy = py[b] - py[a];
        double len = sqrt(dx * dx + dy * dy), *q = pre->sp + 3 * (size_t)s;
        q[0] = len;
        q[1] = len > 0.0 ? dx / len : 0.0;
        q[2] = len > 0.0 ? dy / len : 0.0;
    }
    for (int t = 0; ka > 0.0 && t < w->n_tris; t++) {
        double xa = px[w->ta[t]], ya = py[w->ta[t]], xb = px[w->tb[t]], yb = py[w->tb[t]];
        double xc = px[w->tc[t]], yc = py[w->tc[t]], *g = pre->tg + 6 * (size_t)t;
        g[0] = 0.5 * (yb - yc), g[1] = 0.5 * (yc - ya), g[2] = 0.5 * (ya - yb);
        g[3] = 0.5 * (xc - xb), g[4] = 0.5 * (xa - xc), g[5] = 0.5 * (xb - xa);
    }
}

/* y = M^-1/2 (ks K_s + ka K_a) M^-1/2 x over 2n unknowns [x | y]. */
static void stiff_apply(const SimWorld *w, double ks, double ka, const StiffPre *pre, const double *x, double *y)
{
    const int n = w->n_nodes;
    memset(y, 0, 2 * (size_t)n * sizeof *y);
    const double *sm = pre->sm;
    for (int s = 0; s < w->n_springs; s++) {
        const double *q = pre->sp + 3 * (size_t)s;
        if (!(q[0] > 0.0))
            continue;
        int a = w->sa[s], b = w->sb[s];
        double ux = q[1], uy = q[2];
        double sa = sm[a], sb = sm[b];
        double d = (x[b] * sb - x[a] * sa) * ux + (x[n + b] * sb - x[n + a] * sa) * uy;
        d *= ks;
        y[b] += sb * d * ux;
        y[n + b] += sb * d * uy;
        y[a] -= sa * d * ux;
        y[n + a] -= sa * d * uy;
    }
    if (ka > 0.0) {
        for (int t = 0; t < w->n_tris; t++) {
            int id[3] = {w->ta[t], w->tb[t], w->tc[t]};
            const double *gx = pre->tg + 6 * (size_t)t, *gy = gx + 3;
            double d = 0.0;
            for (int j = 0; j < 3; j++)
                d += sm[id[j]] * (gx[j] * x[id[j]] + gy[j] * x[n + id[j]]);
            d *= ka;
            for (int j = 0; j < 3; j++) {
                y[id[j]] += sm[id[j]] * d * gx[j];
                y[n + id[j]] += sm[id[j]] * d * gy[j];
            }
        }
    }
}

/* Largest eigenvalue of the operator by power iteration from a fixed,
 * rank-independent start vector; uses the world's scratch: x, y (2n each),
 * then the constants (n + 3 per spring + 6 per triangle: 26 per node at
 * most, of SIM_SCRATCH_PER_NODE). */
static double power_lambda(const SimWorld *w, double ks, double ka)
{
    const int n = w->n_nodes;
    double *x = w->scratch, *y = w->scratch + 2 * n;
    StiffPre pre = {w->scratch + 4 * n, NULL, NULL};
    pre.sp = pre.sm + n;
    pre.tg = pre.sp + 3 * (size_t)w->n_springs;
    stiff_pre(w, ka, &pre);
    uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (int i = 0; i < 2 * n; i++) {
        h ^= h >> 33;
        h *= 0xff51afd7ed558ccdULL;
        h ^= h >> 29;
        x[i] = (double)(h >> 11) * 0x1.0p-53 - 0.5;
    }
    double lam = 0.0;
    for (int it = 0; it < SIM_POWER_ITERS; it++) {
        double nx = 0.0;
        for (int i = 0; i < 2 * n; i++)
            nx += x[i] * x[i];
        nx = sqrt(nx);
        if (!(nx > 0.0))
            return 0.0;
        for (int i = 0; i < 2 * n; i++)
            x[i] /= nx;
        stiff_apply(w, ks, ka, &pre, x, y);
        double r = 0.0;
        for (int i = 0; i < 2 * n; i++)
            r += x[i] * y[i];
        lam = r; /* Rayleigh quotient: a lower bound that converges from below */
        memcpy(x, y, 2 * (size_t)n * sizeof *x);
    }
    return lam;
}

/* Gershgorin: lambda_max <= max row sum of |M^-1 K| over scalar unknowns. */
static double gershgorin_lambda(const SimWorld *w, double ks, double ka)
{
    const int n = w->n_nodes;
    double *rx = w->scratch, *ry = w->scratch + n;
    memset(rx, 0, 2 * (size_t)n * sizeof *rx);
    for (int s = 0; s < w->n_springs; s++) {
        int a = w->sa[s], b = w->sb[s];
        double dx = w->px[b] - w->px[a], dy = w->py[b] - w->py[a];
        double len = sqrt(dx * dx + dy * dy);
        if (!(len > 0.0))
            continue;
        double ux = fabs(dx / len), uy = fabs(dy / len);
        /* rows of k u u^T over (a, b): each |u_i| (|ux| + |uy|), twice */
        double fx = 2.0 * ks * ux * (ux + uy), fy = 2.0 * ks * uy * (ux + uy);
        rx[a] += fx;
        ry[a] += fy;
        rx[b] += fx;
        ry[b] += fy;
    }
    for (int q = 0; ka > 0.0 && q < w->n_tris; q++) {
        int id[3] = {w->ta[q], w->tb[q], w->tc[q]};
        double xa = w->px[id[0]], ya = w->py[id[0]], xb = w->px[id[1]], yb = w->py[id[1]];
        double xc = w->px[id[2]], yc = w->py[id[2]];
        double gx[3] = {0.5 * (yb - yc), 0.5 * (yc - ya), 0.5 * (ya - yb)};
        double gy[3] = {0.5 * (xc - xb), 0.5 * (xa - xc), 0.5 * (xb - xa)};
        double sum = 0.0;
        for (int j = 0; j < 3; j++)
            sum += fabs(gx[j]) + fabs(gy[j]);
        for (int j = 0; j < 3; j++) {
            rx[id[j]] += ka * fabs(gx[j]) * sum;
            ry[id[j]] += ka * fabs(gy[j]) * sum;
        }
    }
    double m = 0.0;
    for (int i = 0; i < n; i++) {
        double r = fmax(rx[i], ry[i]) * w->inv_mass[i];
        m = r > m ? r : m;
    }
    return m;
}

static double max_inv_mass(const SimWorld *w)
{
    double m = 0.0;
    for (int i = 0; i < w->n_nodes; i++)
        m = w->inv_mass[i] > m ? w->inv_mass[i] : m;
    return m;
}

/* Extra w^2 from the collision penalty in the scene. */
static double contact_w2(const SimWorld *w, const SimParams *p, SimScene scene)
{
    return (scene == SIM_SCENE_DISC || w->n_edges == 0) ? 0.0 : p->k_collide * max_inv_mass(w);
}

double sim_w_max(const SimWorld *w, const SimParams *p, SimScene scene, double *gersh)
{
    if (w->n_nodes == 0) {
        if (gersh)
            *gersh = 0.0;
        return 0.0;
    }
    double ks = scene == SIM_SCENE_DISC ? p->disc_k : p->k_spring;
    double ka = scene == SIM_SCENE_DISC ? 0.0 : p->k_area;
    double lam_g = gershgorin_lambda(w, ks, ka);
    double lam = power_lambda(w, ks, ka);
    if (lam > lam_g)
        lam = lam_g;
    double extra = contact_w2(w, p, scene);
    if (gersh)
        *gersh = sqrt(lam_g + extra);
    return sqrt(lam + extra);
}

/* The damping rate of the fastest damped mode: C = (c/k) K_s, so its top
 * eigenvalue is (c/k) lambda_max(K_s) (power iteration on springs only). */
static double damping_rate(const SimWorld *w, const SimParams *p, SimScene scene)
{
    double ks = scene == SIM_SCENE_DISC ? p->disc_k : p->k_spring;
    double c = scene == SIM_SCENE_DISC ? p->disc_c : p->c_spring;
    if (!(ks > 0.0) || !(c > 0.0))
        return 0.0;
    double lam = power_lambda(w, ks, 0.0);
    double gl = gershgorin_lambda(w, ks, 0.0);
    lam = lam > gl ? gl : lam;
    return (c / ks) * lam;
}

static double critical_dt(const SimWorld *w, const SimParams *p, SimScene scene, SimIntegrator integ,
                          double *w_out)
{
    double wm = sim_w_max(w, p, scene, NULL);
    *w_out = wm;
    if (integ == SIM_INT_BACKWARD_EULER)
        return INFINITY;
    double cr = damping_rate(w, p, scene);
    if (integ == SIM_INT_RK4) {
        /* RK4's stability region reaches 2.83 on the imaginary axis and 2.78 on the
           negative real axis; take the tighter of the two (slightly conservative). */
        double h1 = wm > 0.0 ? 2.82 / wm : INFINITY;
        double h2 = cr > 0.0 ? 2.78 / cr : INFINITY;
        return h1 < h2 ? h1 : h2;
    }
    /* Semi-implicit Euler on x'' = -w^2 x - cr x': stable iff h^2 w^2 + 2 h cr < 4,
       i.e. h < (sqrt(cr^2 + 4 w^2) - cr) / w^2 (the
       eigenvalues of the one-step map of the damped oscillator). */
    if (!(wm > 0.0))
        return cr > 0.0 ? 2.0 / cr : INFINITY;
    return (sqrt(cr * cr + 4.0 * wm * wm) - cr) / (wm * wm);
}

double sim_critical_dt(const SimWorld *w, const SimParams *p, SimScene scene, SimIntegrator integ)
{
    double wm;
    if (integ == SIM_INT_BACKWARD_EULER)
        return INFINITY;
    return critical_dt(w, p, scene, integ, &wm);
}

static double shortest_period(const SimWorld *w, const SimParams *p)
{
    double tm = INFINITY;
    for (int i = 0; i < w->n_nodes; i++) {
        double t = w->period[i];
        t = t < p->period_min ? p->period_min : (t > p->period_max ? p->period_max : t);
        tm = t < tm ? t : tm;
    }
    return tm;
}

int sim_choose_dt(const SimWorld *w, const SimParams *p, SimScene scene, SimIntegrator integ, double *dt,
                  double *w_max, Status *st)
{
    double wm;
    double hc = critical_dt(w, p, scene, integ, &wm);
    if (w_max)
        *w_max = wm;
    double hp = scene == SIM_SCENE_DISC ? INFINITY : shortest_period(w, p) / p->steps_per_period;
    if (p->dt_fixed > 0.0) {
        if (p->dt_fixed >= hc)
            return st_fail(st, ST_CONFIG,
                           "[sim] dt_fixed = %g s is above this body's stability limit %g s "
                           "(%s, %s, w_max %.4g rad/s); lower it or set 0 to choose per body",
                           p->dt_fixed, hc, sim_scene_name(scene), sim_integrator_name(integ), wm);
        if (p->dt_fixed > hp)
            return st_fail(st, ST_CONFIG,
                           "[sim] dt_fixed = %g s gives the shortest period fewer than "
                           "steps_per_period = %d steps (limit %g s)",
                           p->dt_fixed, p->steps_per_period, hp);
        *dt = p->dt_fixed * p->dt_scale;
        return 0;
    }
    double h = (sim_scene_has_ground(scene) ? p->dt_safety_land : p->dt_safety) * hc;
    if (h > p->dt_max)
        h = p->dt_max;
    if (h > hp)
        h = hp;
    if (!(h > 0.0) || !isfinite(h))
        return st_fail(st, ST_INVALID, "sim_choose_dt: no finite step (limit %g s)", hc);
    *dt = h * p->dt_scale;
    return 0;
}
