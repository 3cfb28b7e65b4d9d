/* step.c - force terms and integrators; the general step and the
 * specialised scene steps.
 *
 * One force kernel, `forces()`, is written once with the term set as a
 * parameter; every branch on a term sits outside the element loops. It is
 * forced inline and called with a compile-time constant set by the scene
 * steps (the compiler drops the unused terms entirely) and with a run-time
 * set by sim_step_general. Both run the same floating-point operations in
 * the same order, so their results are bit-identical (test_sim checks).
 *
 * Oscillators: sin/cos of (omega t + phi) is computed once per node per
 * step without calling sin(): (s, c) is rotated by the node's
 * (cos omega h, sin omega h) each step, and re-synchronised exactly with
 * sin/cos at the start of every call and every SIM_OSC_RESYNC steps. */
#include "sim_internal.h"

#include <math.h>
#include <string.h>

#define SIM_OSC_RESYNC 256 /* steps between exact sin/cos re-syncs (drift ~1e-14) */
#define SIM_CHECK_EVERY 16 /* steps between non-finite / strain checks */
#define SIM_CG_ITERS 200   /* backward Euler: CG iterations per Newton step at most */
#define SIM_CG_TOL 1e-8    /* backward Euler: relative residual to stop CG */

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

/* ---- oscillators ------------------------------------------------------ */

static void osc_sync(SimWorld *w, double t)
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

/* A ramped linearly from 0 at t = 0 to A at t = warmup. */
static double ramp_amp(const SimParams *p, double t)
{
    if (!(p->warmup > 0.0) || t >= p->warmup)
        return p->amplitude;
    return t <= 0.0 ? 0.0 : p->amplitude * (t / p->warmup);
}

static void set_act(SimWorld *w, double amp)
{
    for (int i = 0; i < w->n_nodes; i++)
        w->act[i] = amp * w->osc_s[i];
}

/* ---- collisions: candidate list with skin ----------------------------- */

/* Only outline nodes collide: two parts of the body first touch boundary
 * to boundary, and an interior node cannot reach an outline edge without
 * inverting triangles, which the signed-area pressure undoes.
 *
 * Rebuilds the (node, outline edge) pairs closer than radius + skin. A
 * contact can appear only after the pair distance shrank by the skin,
 * which needs some node to move more than skin/2: the list is rebuilt
 * before that (needs_rebuild), so no contact is missed. */
/* Sorts ord[0..n) by key (insertion sort from the previous order: nearly
 * sorted between rebuilds, so ~linear; ties keep their order). */
static void sort_by(int32_t *ord, double *key, const double *coord, int n)
{
    for (int k = 0; k < n; k++)
        key[k] = coord[ord[k]];
    for (int k = 1; k < n; k++) {
        int32_t id = ord[k];
        double x = key[k];
        int j = k - 1;
        while (j >= 0 && key[j] > x) {
            key[j + 1] = key[j];
            ord[j + 1] = ord[j];
            j--;
        }
        key[j + 1] = x;
        ord[j + 1] = id;
    }
}

static void pairs_build(SimWorld *w, const SimParams *p, const double *px, const double *py)
{
    double reach = p->collide_radius + p->collide_skin;
    /* sweep: outline nodes sorted by x and by y; an edge scans the nodes inside
       its range along the axis it runs along (a strip across a vertical edge would
       hold the whole vertical side, a strip along it only the few places where the
       outline crosses that band). The result is a pure function of the trajectory. */
    int no = w->n_onode;
    sort_by(w->o_order, w->o_x, px, no);
    sort_by(w->o_order_y, w->o_y, py, no);
    int np = 0;
    for (int e = 0; e < w->n_edges; e++) {
        int a = w->ea[e], b = w->eb[e];
        double ax = px[a], ay = py[a], bx = px[b], by = py[b];
        /* ternaries, not fmin/fmax: those are library calls without -ffast-math */
        double x0 = (ax < bx ? ax : bx) - reach, x1 = (ax > bx ? ax : bx) + reach;
        double y0 = (ay < by ? ay : by) - reach, y1 = (ay > by ? ay : by) + reach;
        double ex = bx - ax, ey = by - ay, ee = ex * ex + ey * ey;
        double inv_ee = ee > 0.0 ? 1.0 / ee : 0.0;
        int along_y = fabs(ey) > fabs(ex);
        const double *key = along_y ? w->o_y : w->o_x;
        const int32_t *ord = along_y ? w->o_order_y : w->o_order;
        double k0 = along_y ? y0 : x0, k1 = along_y ? y1 : x1;
        int lo = 0, hi = no; /* first k with key[k] >= k0 */
        while (lo < hi) {
            int mid = (lo + hi) / 2;
            if (key[mid] < k0)
                lo = mid + 1;
            else
                hi = mid;
        }
        for (int k = lo; k < no && key[k] <= k1; k++) {
            int i = ord[k];
            double x = px[i], y = py[i];
            if (i == a || i == b || x < x0 || x > x1 || y < y0 || y > y1)
                continue;
            double s = ((x - ax) * ex + (y - ay) * ey) * inv_ee;
            s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
            double dx = x - (ax + s * ex), dy = y - (ay + s * ey);
            if (dx * dx + dy * dy < reach * reach && np < w->cap_pairs) {
                w->pair_node[np] = i;
                w->pair_edge[np] = e;
                np++;
            }
        }
    }
    w->n_pairs = np;
    memcpy(w->ref_x, px, (size_t)w->n_nodes * sizeof *px);
    memcpy(w->ref_y, py, (size_t)w->n_nodes * sizeof *py);
    w->pairs_valid = 1;
    w->n_rebuilds++;
}

/* Distances are translation invariant, so what counts is each outline
 * node's displacement minus a common vector c (here the mean
 * displacement): the distance of node i to edge (a, b), i not a or b,
 * then changes by at most |d_i - c| + max(|d_a - c|, |d_b - c|), which is
 * at most D1 + D2, the two largest |d_j - c| (i and the edge's ends are
 * distinct nodes). The list stays complete while D1 + D2 < skin. A body
 * that walks or jumps as a whole does not force rebuilds. */
static int needs_rebuild(const SimWorld *w, const SimParams *p, const double *px, const double *py)
{
    if (!w->pairs_valid)
        return 1;
    double cx = 0.0, cy = 0.0;
    for (int o = 0; o < w->n_onode; o++) {
        int i = w->onode[o];
        cx += px[i] - w->ref_x[i];
        cy += py[i] - w->ref_y[i];
    }
    if (w->n_onode > 0) {
        cx /= w->n_onode;
        cy /= w->n_onode;
    }
    double d1 = 0.0, d2 = 0.0, all = 0.0; /* the two largest squared displacements, their sum */
    for (int o = 0; o < w->n_onode; o++) {
        int i = w->onode[o];
        double dx = px[i] - w->ref_x[i] - cx, dy = py[i] - w->ref_y[i] - cy;
        double q = dx * dx + dy * dy;
        double lo = q < d1 ? q : d1;
        d1 = q > d1 ? q : d1;
        d2 = lo > d2 ? lo : d2;
        all += q;
    }
    if (!(all == all))
        return 1; /* non-finite positions rebuild too (and then flag) */
    return !(sqrt(d1) + sqrt(d2) < p->collide_skin);
}

/* Penalty f = k_collide (r - d) n for a node closer than r to an edge;
 * the reaction goes to the edge's ends by the contact parameter. */
static void collide_forces(SimWorld *w, const SimParams *p, const double *px, const double *py,
                           double *fx, double *fy)
{
    if (needs_rebuild(w, p, px, py))
        pairs_build(w, p, px, py);
    double r = p->collide_radius, kc = p->k_collide;
    for (int q = 0; q < w->n_pairs; q++) {
        int i = w->pair_node[q], e = w->pair_edge[q];
        int a = w->ea[e], b = w->eb[e];
        double ax = px[a], ay = py[a];
        double ex = px[b] - ax, ey = py[b] - ay, ee = ex * ex + ey * ey;
        double s = ee > 0.0 ? ((px[i] - ax) * ex + (py[i] - ay) * ey) / ee : 0.0;
        s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
        double dx = px[i] - (ax + s * ex), dy = py[i] - (ay + s * ey);
        double d2 = dx * dx + dy * dy;
        if (d2 >= r * r || d2 == 0.0)
            continue;
        double d = sqrt(d2);
        double f = kc * (r - d) / d;
        double gx = f * dx, gy = f * dy;
        fx[i] += gx;
        fy[i] += gy;
        fx[a] -= (1.0 - s) * gx;
        fy[a] -= (1.0 - s) * gy;
        fx[b] -= s * gx;
        fy[b] -= s * gy;
    }
}

/* ---- the force kernel -------------------------------------------------- */

/* Forces at state (px, py, vx, vy) into (fx, fy); ground normal forces
 * into w->fn. k, c are the spring constants (locomotion or disc). Uses
 * w->act (already set for the stage's time) when ACTUATION is on. */
SIM_ALWAYS_INLINE void forces(SimWorld *w, const SimParams *p, const unsigned terms, double k, double c,
                              const double *px, const double *py, const double *vx, const double *vy,
                              double *fx, double *fy)
{
    const int n = w->n_nodes;
    const double *act = w->act;
    if (terms & SIM_TERM_GRAVITY) {
        const double g = p->gravity;
        for (int i = 0; i < n; i++) {
            fx[i] = 0.0;
            fy[i] = -w->mass[i] * g;
        }
    } else {
        for (int i = 0; i < n; i++)
            fx[i] = fy[i] = 0.0;
    }

    if (terms & SIM_TERM_SPRING) {
        /* f = (k (len - L) + c (dv . u)) u on a, minus on b; L = L0 (1 + act_a + act_b),
           equation (1) with act = A_ramp sin(2 pi t / T + phi) per node. */
        const int32_t *sa = w->sa, *sb = w->sb;
        const double *rest = w->rest;
        for (int s = 0; s < w->n_springs; s++) {
            int a = sa[s], b = sb[s];
            double dx = px[b] - px[a], dy = py[b] - py[a];
            double len = sqrt(dx * dx + dy * dy);
            double inv = len > 0.0 ? 1.0 / len : 0.0;
            double ux = dx * inv, uy = dy * inv;
            double L = rest[s];
            if (terms & SIM_TERM_ACTUATION)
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

    if (terms & SIM_TERM_AREA) {
        /* E = k_area/2 (S - S0)^2, f = -k_area (S - S0) grad S with signed S, so an
           inverted triangle (S < 0) is pushed back to S0 > 0. S0 does not follow the
           actuation: the paper's pressure "prevents excessive compression or stretching",
           it resists the springs' rest-length changes rather than following them. */
        const double ka = p->k_area;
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

    if (terms & SIM_TERM_GROUND) {
        /* Penalty normal force below y = 0 with normal damping, never pulling. */
        const double kg = p->k_ground, cg = p->c_ground;
        double *fn = w->fn;
        for (int i = 0; i < n; i++) {
            double pen = -py[i];
            double f = kg * pen - cg * vy[i];
            f = (pen > 0.0 && f > 0.0) ? f : 0.0;
            fn[i] = f;
            fy[i] += f;
        }
    }

    if (terms & SIM_TERM_DRAG) {
        /* Resistive drag per outline edge (Sfakiotakis & Tsakiris 2006): edge velocity
           v = (v_a + v_b)/2 split into normal and tangential parts,
           f = -len (C_n |v_n| v_n n + C_t |v_t| v_t u), half to each end. */
        const double cn = p->drag_normal, ct = p->drag_tangential;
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

    if (terms & SIM_TERM_COLLIDE)
        collide_forces(w, p, px, py, fx, fy);
}

/* Coulomb friction as a velocity projection after the kick: the tangential
 * (x) velocity loses at most mu F_n h / m; it stops exactly instead of
 * reversing, so static contact sticks and there is no step limit. */
SIM_ALWAYS_INLINE void friction_project(SimWorld *w, const SimParams *p, double h, const double *fn,
                                        double *vx)
{
    const double mu_h = p->friction * h;
    for (int i = 0; i < w->n_nodes; i++) {
        double dv = mu_h * fn[i] * w->inv_mass[i];
        double v = vx[i];
        double av = fabs(v);
        double nv = av > dv ? av - dv : 0.0;
        vx[i] = v < 0.0 ? -nv : nv;
    }
}

/* ---- state checks ------------------------------------------------------ */

static unsigned check_finite(const SimWorld *w)
{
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
 * v = (v + h f/m) / (1 + h gamma/m)); friction projection; x += h v. */
SIM_ALWAYS_INLINE unsigned run_euler(SimWorld *w, const SimParams *p, const unsigned terms, double k,
                                     double c, double h, int nsteps)
{
    const int n = w->n_nodes;
    double *px = w->px, *py = w->py, *vx = w->vx, *vy = w->vy, *fx = w->fx, *fy = w->fy;
    if (terms & SIM_TERM_ACTUATION) {
        osc_sync(w, w->t);
        osc_tables(w, h);
    }
    unsigned flags = 0;
    if (terms & SIM_TERM_ACTUATION)
        set_act(w, ramp_amp(p, w->t));
    for (int step = 0; step < nsteps; step++) {
        forces(w, p, terms, k, c, px, py, vx, vy, fx, fy);
        /* kick, friction projection and drift fused into one pass per node */
        if (terms & SIM_TERM_VISCOUS) {
            const double hg = h * p->disc_viscosity;
            for (int i = 0; i < n; i++) {
                double im = w->inv_mass[i];
                double d = 1.0 / (1.0 + hg * im);
                vx[i] = (vx[i] + h * fx[i] * im) * d;
                vy[i] = (vy[i] + h * fy[i] * im) * d;
                px[i] += h * vx[i];
                py[i] += h * vy[i];
            }
        } else if (terms & SIM_TERM_FRICTION) {
            const double mu_h = p->friction * h;
            const double *fn = w->fn;
            for (int i = 0; i < n; i++) {
                double im = w->inv_mass[i];
                double u = vx[i] + h * fx[i] * im;
                double v = vy[i] + h * fy[i] * im;
                double dv = mu_h * fn[i] * im; /* as friction_project */
                double au = fabs(u);
                double nu = au > dv ? au - dv : 0.0;
                u = u < 0.0 ? -nu : nu;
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
        if (terms & SIM_TERM_ACTUATION) {
            if ((step + 1) % SIM_OSC_RESYNC == 0) {
                osc_sync(w, w->t);
                set_act(w, ramp_amp(p, w->t));
            } else {
                osc_rotate_act(w, ramp_amp(p, w->t));
            }
        }
        if ((step + 1) % SIM_CHECK_EVERY == 0 || step + 1 == nsteps) {
            /* the disc scene's springs change with development: only finiteness */
            flags = (terms & SIM_TERM_VISCOUS) ? check_finite(w) : sim_check_state(w, p);
            if (flags)
                break;
        }
    }
    return flags;
}

/* Classical RK4 on (x, v). Oscillators are advanced by half steps (the
 * stages sit at t, t+h/2, t+h/2, t+h). Friction is projected after the
 * step with the normal forces of the first stage (x corrected by h dv);
 * the viscous medium is applied implicitly after the step. */
static unsigned run_rk4(SimWorld *w, const SimParams *p, unsigned terms, double k, double c, double h,
                        int nsteps)
{
    const int n = w->n_nodes;
    double *S = w->scratch;
    double *x0 = S, *y0 = S + n, *u0 = S + 2 * n, *w0 = S + 3 * n;
    double *sx = S + 4 * n, *sy = S + 5 * n, *su = S + 6 * n, *sw = S + 7 * n;
    double *ax = S + 8 * n, *ay = S + 9 * n, *au = S + 10 * n, *aw = S + 11 * n; /* accumulators */
    double *fn0 = S + 12 * n;
    double *px = w->px, *py = w->py, *vx = w->vx, *vy = w->vy, *fx = w->fx, *fy = w->fy;
    if (terms & SIM_TERM_ACTUATION) {
        osc_sync(w, w->t);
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
                set_act(w, ramp_amp(p, t0 + off[st] * h));
            }
            forces(w, p, terms, k, c, sx, sy, su, sw, fx, fy);
            if (st == 0 && (terms & SIM_TERM_FRICTION))
                memcpy(fn0, w->fn, (size_t)n * sizeof *fn0);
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
        const double h6 = h / 6.0;
        for (int i = 0; i < n; i++) {
            px[i] = x0[i] + h6 * ax[i];
            py[i] = y0[i] + h6 * ay[i];
            vx[i] = u0[i] + h6 * au[i];
            vy[i] = w0[i] + h6 * aw[i];
        }
        if (terms & SIM_TERM_VISCOUS) {
            for (int i = 0; i < n; i++) {
                double d = 1.0 / (1.0 + h * p->disc_viscosity * w->inv_mass[i]);
                vx[i] *= d;
                vy[i] *= d;
            }
        }
        if (terms & SIM_TERM_FRICTION) {
            memcpy(sx, vx, (size_t)n * sizeof *vx);
            friction_project(w, p, h, fn0, vx);
            for (int i = 0; i < n; i++)
                px[i] += h * (vx[i] - sx[i]);
        }
        w->t = t0 + h;
        if ((terms & SIM_TERM_ACTUATION) && (step + 1) % SIM_OSC_RESYNC == 0)
            osc_sync(w, w->t);
        if ((step + 1) % SIM_CHECK_EVERY == 0 || step + 1 == nsteps) {
            flags = sim_check_state(w, p);
            if (flags)
                break;
        }
    }
    if (terms & SIM_TERM_ACTUATION)
        set_act(w, ramp_amp(p, w->t));
    return flags;
}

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

/* ---- backward Euler ------------------------------------------------------
 *
 * One step of size h from (x0, v0) at time t solves the backward-Euler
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
 * (counted in w->be_unconverged). Friction and viscosity are applied after
 * the solve, as for the explicit schemes. */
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

/* F = f(x0 + h v, v), g = M (v - v0) - h F; returns |g|. */
static double be_residual(SimWorld *w, const SimParams *p, unsigned terms, double k, double c, double h,
                          const double *v, double *F, double *g)
{
    const int n = w->n_nodes;
    const double *x0 = be_slot(w, 0), *y0 = be_slot(w, 1), *u0 = be_slot(w, 2), *w0 = be_slot(w, 3);
    double *tx = be_slot(w, 16), *ty = be_slot(w, 17);
    for (int i = 0; i < n; i++) {
        tx[i] = x0[i] + h * v[i];
        ty[i] = y0[i] + h * v[n + i];
    }
    forces(w, p, terms, k, c, tx, ty, v, v + n, F, F + n);
    for (int i = 0; i < n; i++) {
        g[i] = w->mass[i] * (v[i] - u0[i]) - h * F[i];
        g[n + i] = w->mass[i] * (v[n + i] - w0[i]) - h * F[n + i];
    }
    return norm2n(g, 2 * n);
}

/* out = J q at the iterate v with force F = f(x0 + h v, v). */
static void be_jv(SimWorld *w, const SimParams *p, unsigned terms, double k, double c, double h,
                  const double *v, const double *F, const double *q, double *out, double scale)
{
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
    forces(w, p, terms, k, c, tx, ty, tu, tw, Ft, Ft + n);
    for (int i = 0; i < n; i++) {
        out[i] = w->mass[i] * q[i] - h * (Ft[i] - F[i]) / d;
        out[n + i] = w->mass[i] * q[n + i] - h * (Ft[n + i] - F[n + i]) / d;
    }
}

/* One attempt at a step of size h from the world's state at w->t. On
 * success (or when `accept` is set) writes the new state and t + h and
 * returns 1; otherwise leaves the world's state as it was and returns 0. */
static int be_try(SimWorld *w, const SimParams *p, unsigned terms, double k, double c, double h, int accept)
{
    const int n = w->n_nodes, n2 = 2 * n;
    double *x0 = be_slot(w, 0), *y0 = be_slot(w, 1), *u0 = be_slot(w, 2), *w0 = be_slot(w, 3);
    double *F = be_slot(w, 4), *g = be_slot(w, 6), *r = be_slot(w, 8), *pp = be_slot(w, 10);
    double *Ap = be_slot(w, 12), *dv = be_slot(w, 14), *fn0 = be_slot(w, 20);
    double *v = be_slot(w, 21), *vt = be_slot(w, 23), *gt = be_slot(w, 25), *vbest = be_slot(w, 27);
    double *Ft = be_slot(w, 29);
    double *px = w->px, *py = w->py, *vx = w->vx, *vy = w->vy;
    double t1 = w->t + h;
    if (terms & SIM_TERM_ACTUATION) {
        osc_sync(w, t1);
        set_act(w, ramp_amp(p, t1));
    }
    memcpy(x0, px, (size_t)n * sizeof *px);
    memcpy(y0, py, (size_t)n * sizeof *py);
    memcpy(u0, vx, (size_t)n * sizeof *vx);
    memcpy(w0, vy, (size_t)n * sizeof *vy);
    memcpy(v, u0, (size_t)n * sizeof *v);
    memcpy(v + n, w0, (size_t)n * sizeof *v);
    double scale = 1.0 + maxabs(x0, n) + maxabs(y0, n) + maxabs(u0, n) + maxabs(w0, n);
    double gn = be_residual(w, p, terms, k, c, h, v, F, g);
    double mv = 0.0;
    for (int i = 0; i < n; i++)
        mv += w->mass[i] * w->mass[i] * (u0[i] * u0[i] + w0[i] * w0[i]);
    double tol = fmax(SIM_BE_RTOL * gn, SIM_BE_ATOL * (sqrt(mv) + h * norm2n(F, n2)));
    double best = gn;
    memcpy(vbest, v, (size_t)n2 * sizeof *v);
    int ok = gn <= tol;
    for (int it = 0; it < SIM_BE_NEWTON && !ok && isfinite(gn); it++) {
        w->be_newton++;
        /* CG on J dv = -g from dv = 0 */
        memset(dv, 0, (size_t)n2 * sizeof *dv);
        for (int i = 0; i < n2; i++)
            r[i] = pp[i] = -g[i];
        double rr = dotn(r, r, n2), bb = rr;
        for (int ci = 0; ci < SIM_CG_ITERS && rr > SIM_CG_TOL * SIM_CG_TOL * bb; ci++) {
            be_jv(w, p, terms, k, c, h, v, F, pp, Ap, scale);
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
        /* backtracking line search on |g| */
        double a = 1.0, gtn = INFINITY;
        int acc = 0;
        for (int ls = 0; ls <= SIM_BE_LS; ls++, a *= 0.5) {
            for (int i = 0; i < n2; i++)
                vt[i] = v[i] + a * dv[i];
            gtn = be_residual(w, p, terms, k, c, h, vt, Ft, gt);
            if (gtn <= (1.0 - 1e-4 * a) * gn) {
                acc = 1;
                break;
            }
        }
        if (!acc)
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
    /* normal forces for friction at the accepted iterate */
    const double *vs = ok ? v : vbest;
    if (terms & SIM_TERM_FRICTION) {
        if (!ok)
            be_residual(w, p, terms, k, c, h, vs, F, g);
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
    if (terms & SIM_TERM_FRICTION)
        friction_project(w, p, h, fn0, vx);
    for (int i = 0; i < n; i++) {
        px[i] = x0[i] + h * vx[i];
        py[i] = y0[i] + h * vy[i];
    }
    w->t = t1;
    return 1;
}

/* A step of size h: tried whole, else as two halves (recursively, depth
 * bounded by SIM_BE_DEPTH; the recursion uses no scratch across calls). */
static void be_advance(SimWorld *w, const SimParams *p, unsigned terms, double k, double c, double h,
                       int depth)
{
    if (be_try(w, p, terms, k, c, h, depth >= SIM_BE_DEPTH))
        return;
    w->be_halvings++;
    double t_end = w->t + h;
    be_advance(w, p, terms, k, c, 0.5 * h, depth + 1);
    be_advance(w, p, terms, k, c, t_end - w->t, depth + 1);
}

static unsigned run_backward_euler(SimWorld *w, const SimParams *p, unsigned terms, double k, double c,
                                   double h, int nsteps)
{
    unsigned flags = 0;
    double t_start = w->t;
    for (int step = 0; step < nsteps; step++) {
        be_advance(w, p, terms, k, c, h, 0);
        w->t = t_start + (double)(step + 1) * h; /* no drift of t from the halvings */
        if ((step + 1) % SIM_CHECK_EVERY == 0 || step + 1 == nsteps) {
            flags = sim_check_state(w, p);
            if (flags)
                break;
        }
    }
    return flags;
}

/* ---- public steps ------------------------------------------------------ */

void sim_forces(SimWorld *w, const SimParams *p, unsigned terms)
{
    if (terms & SIM_TERM_ACTUATION)
        set_act(w, ramp_amp(p, w->t)); /* from the oscillator state of the last step */
    forces(w, p, terms, p->k_spring, p->c_spring, w->px, w->py, w->vx, w->vy, w->fx, w->fy);
}

static unsigned step_any(SimWorld *w, const SimParams *p, unsigned terms, SimIntegrator integ, double k,
                         double c, double h, int nsteps)
{
    if (nsteps <= 0 || w->n_nodes == 0)
        return 0;
    switch (integ) {
    case SIM_INT_RK4: return run_rk4(w, p, terms, k, c, h, nsteps);
    case SIM_INT_BACKWARD_EULER: return run_backward_euler(w, p, terms, k, c, h, nsteps);
    case SIM_INT_SYMPLECTIC_EULER: break;
    }
    return run_euler(w, p, terms, k, c, h, nsteps);
}

unsigned sim_step_general(SimWorld *w, const SimParams *p, unsigned terms, SimIntegrator integ, double h,
                          int nsteps)
{
    if (terms & SIM_TERM_FRICTION)
        terms |= SIM_TERM_GROUND; /* friction needs the normal force */
    return step_any(w, p, terms, integ, p->k_spring, p->c_spring, h, nsteps);
}

/* The scene steps: the term set is a constant, so run_euler's branches
 * fold away; RK4 and backward Euler (costlier anyway) share the general
 * code with the scene's set. */
unsigned sim_water_step(SimWorld *w, const SimParams *p, SimIntegrator integ, double h, int nsteps)
{
    if (nsteps <= 0 || w->n_nodes == 0)
        return 0;
    if (integ == SIM_INT_SYMPLECTIC_EULER)
        return run_euler(w, p, SIM_TERMS_WATER, p->k_spring, p->c_spring, h, nsteps);
    return step_any(w, p, SIM_TERMS_WATER, integ, p->k_spring, p->c_spring, h, nsteps);
}

unsigned sim_land_step(SimWorld *w, const SimParams *p, SimIntegrator integ, double h, int nsteps)
{
    if (nsteps <= 0 || w->n_nodes == 0)
        return 0;
    if (integ == SIM_INT_SYMPLECTIC_EULER)
        return run_euler(w, p, SIM_TERMS_LAND, p->k_spring, p->c_spring, h, nsteps);
    return step_any(w, p, SIM_TERMS_LAND, integ, p->k_spring, p->c_spring, h, nsteps);
}

unsigned sim_disc_step(SimWorld *w, const SimParams *p, int nsteps)
{
    if (nsteps <= 0 || w->n_nodes == 0)
        return 0;
    return run_euler(w, p, SIM_TERMS_DISC, p->disc_k, p->disc_c, p->disc_dt, nsteps);
}
