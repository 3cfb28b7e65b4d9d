/* SPDX-License-Identifier: GPL-3.0-or-later */
/* run.c - a locomotion run (warm-up + evaluation, distance, flags,
 * recording), energy for tests, and lattice bodies for tests/benches. */
#include "sim_internal.h"

#include <math.h>
#include <stdlib.h>

static unsigned scene_step(SimWorld *w, const SimParams *p, SimScene scene, SimIntegrator integ, double h,
                           int n)
{
    switch (scene) {
    case SIM_SCENE_LAND: return sim_land_step(w, p, integ, h, n);
    case SIM_SCENE_UPHILL: return sim_uphill_step(w, p, integ, h, n);
    case SIM_SCENE_SHORE: return sim_shore_step(w, p, integ, h, n);
    default: return sim_water_step(w, p, integ, h, n);
    }
}

/* The scenes a locomotion run may take. */
static int locomotion_scene(SimScene s) { return s == SIM_SCENE_WATER || sim_scene_has_ground(s); }

/* Runs n steps in chunks that end on recorder frames. */
static unsigned run_phase(SimWorld *w, const SimParams *p, SimScene scene, SimIntegrator integ, double h,
                          int64_t n, const SimRecorder *rec, int64_t *frame_left, int64_t frame_steps,
                          int64_t *done)
{
    while (n > 0) {
        int64_t chunk = n;
        if (rec && rec->fn && *frame_left < chunk)
            chunk = *frame_left;
        if (chunk > (1 << 30))
            chunk = 1 << 30;
        unsigned f = scene_step(w, p, scene, integ, h, (int)chunk);
        *done += chunk;
        n -= chunk;
        if (f)
            return f;
        if (rec && rec->fn) {
            *frame_left -= chunk;
            if (*frame_left <= 0) {
                rec->fn(rec->user, w, w->t);
                *frame_left = frame_steps;
            }
        }
    }
    return 0;
}

/* Resets the world for a run: t = 0, zero velocities, periods clamped,
 * phases wrapped, land body lifted onto y = 0. 0, or SIM_FLAG_INVALID_BODY. */
static unsigned run_reset(SimWorld *w, SimScene scene, const SimParams *p)
{
    if (w->n_nodes < 3 || w->n_tris == 0)
        return SIM_FLAG_INVALID_BODY; /* 0-2 nodes or collinear: no area, no body */
    for (int i = 0; i < w->n_nodes; i++) {
        double t = w->period[i];
        t = t < p->period_min ? p->period_min : (t > p->period_max ? p->period_max : t);
        w->period[i] = t;
        w->omega[i] = 2.0 * SIM_PI / t;
        w->phase[i] = remainder(w->phase[i], 2.0 * SIM_PI);
        w->vx[i] = w->vy[i] = 0.0;
        w->act[i] = 0.0;
    }
    w->t = 0.0;
    w->n_steps = 0;
    w->osc_step = -1; /* periods and phases changed */
    w->pairs_valid = 0;
    w->contact_d2_min = INFINITY;
    if (sim_scene_has_ground(scene)) {
        double ymin = INFINITY;
        for (int i = 0; i < w->n_nodes; i++)
            ymin = w->py[i] < ymin ? w->py[i] : ymin;
        for (int i = 0; i < w->n_nodes; i++)
            w->py[i] -= ymin;
    }
    return 0;
}

/* Warm-up + evaluation at step h after run_reset; fills out. */
static void run_body(SimWorld *w, SimScene scene, const SimParams *p, SimIntegrator integ, double h,
                     const SimRecorder *rec, SimRunResult *out)
{
    out->dt = h;
    int64_t n_warm = (int64_t)ceil(p->warmup / h - 1e-9);
    int64_t n_eval = (int64_t)ceil(p->eval_time / h - 1e-9);
    int64_t frame_steps = 1;
    if (rec && rec->fn) {
        frame_steps = rec->every > 0.0 ? (int64_t)llround(rec->every / h) : 1;
        frame_steps = frame_steps < 1 ? 1 : frame_steps;
        rec->fn(rec->user, w, 0.0);
    }
    int64_t frame_left = frame_steps, done = 0;
    unsigned f = run_phase(w, p, scene, integ, h, n_warm, rec, &frame_left, frame_steps, &done);
    double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
    sim_world_com(w, &x0, &y0);
    if (!f)
        f = run_phase(w, p, scene, integ, h, n_eval, rec, &frame_left, frame_steps, &done);
    sim_world_com(w, &x1, &y1);
    out->steps = done;
    double r = p->collide_radius;
    out->contact_gap = r > 0.0 && w->contact_d2_min < r * r ? sqrt(w->contact_d2_min) / r : 1.0;
    out->sim_seconds = (double)done * h;
    out->flags = f;
    if (f || !isfinite(x1 - x0) || !isfinite(y1 - y0)) {
        out->flags |= f ? 0u : SIM_FLAG_NONFINITE;
        return; /* invalid: distance 0 */
    }
    out->dx = x1 - x0;
    out->dy = y1 - y0;
    /* along the ground; up the slope (a body that slides or walks down it scores 0) */
    out->distance = scene == SIM_SCENE_WATER    ? hypot(out->dx, out->dy)
                    : scene == SIM_SCENE_UPHILL ? fmax(0.0, out->dx)
                                                : fabs(out->dx);
}

int sim_run_locomotion(SimWorld *w, SimScene scene, const SimParams *p, const SimRecorder *rec,
                       SimRunResult *out, Status *st)
{
    if (!w || !p || !out)
        return st_fail(st, ST_INVALID, "sim_run_locomotion: NULL argument");
    if (!locomotion_scene(scene))
        return st_fail(st, ST_INVALID, "sim_run_locomotion: scene %d is not water, land, uphill or shore",
                       (int)scene);
    *out = (SimRunResult){0};
    if ((out->flags = run_reset(w, scene, p)))
        return 0;
    SimIntegrator integ = (SimIntegrator)(sim_scene_has_ground(scene) ? p->integrator_land : p->integrator_water);
    double h;
    int rc = sim_choose_dt(w, p, scene, integ, &h, &out->w_max, st);
    if (rc)
        return rc;
    run_body(w, scene, p, integ, h, rec, out);
    return 0;
}

int sim_run_locomotion_with(SimWorld *w, SimScene scene, const SimParams *p, SimIntegrator integ, double h,
                            const SimRecorder *rec, SimRunResult *out, Status *st)
{
    if (!w || !p || !out)
        return st_fail(st, ST_INVALID, "sim_run_locomotion_with: NULL argument");
    if (!locomotion_scene(scene) || !(h > 0.0) || !isfinite(h))
        return st_fail(st, ST_INVALID, "sim_run_locomotion_with: scene %d, step %g: expected water, land, "
                       "uphill or shore and a finite step > 0", (int)scene, h);
    *out = (SimRunResult){0};
    if ((out->flags = run_reset(w, scene, p)))
        return 0;
    out->w_max = sim_w_max(w, p, scene, NULL);
    run_body(w, scene, p, integ, h, rec, out);
    return 0;
}

double sim_energy(const SimWorld *w, const SimParams *p, unsigned terms)
{
    double e = 0.0, gx, gy;
    sim_gravity_vector(p, terms, &gx, &gy);
    for (int i = 0; i < w->n_nodes; i++) {
        e += 0.5 * w->mass[i] * (w->vx[i] * w->vx[i] + w->vy[i] * w->vy[i]);
        if (terms & SIM_TERM_GRAVITY)
            e += w->mass[i] * gx * w->px[i] + w->mass[i] * gy * w->py[i];
    }
    if (terms & SIM_TERM_SPRING)
        for (int s = 0; s < w->n_springs; s++) {
            int a = w->sa[s], b = w->sb[s];
            double d = hypot(w->px[b] - w->px[a], w->py[b] - w->py[a]) - w->rest[s];
            e += 0.5 * p->k_spring * d * d;
        }
    if (terms & SIM_TERM_AREA)
        for (int q = 0; q < w->n_tris; q++) {
            double d = sim_triangle_area(w, w->ta[q], w->tb[q], w->tc[q]) - w->area0[q];
            e += 0.5 * p->k_area * d * d;
        }
    return e;
}

/* Node k = i cols + j of a triangular lattice (unit spacing, odd rows
 * shifted by half), jittered, with random oscillators when rng is given. */
static void lattice_nodes(const SimParams *p, int rows, int cols, double jitter, Rng *rng, double *x,
                          double *y, double *per, double *ph)
{
    for (int i = 0; i < rows; i++)
        for (int j = 0; j < cols; j++) {
            int k = i * cols + j;
            x[k] = j + 0.5 * (i & 1);
            y[k] = i * 0.86602540378443864676;
            if (rng && jitter > 0.0) {
                x[k] += rng_range(rng, -jitter, jitter);
                y[k] += rng_range(rng, -jitter, jitter);
            }
            per[k] = rng ? rng_range(rng, p->period_min, p->period_max) : 1.0;
            ph[k] = rng ? rng_range(rng, -SIM_PI, SIM_PI) : 0.0;
        }
}

/* The lattice's CCW triangles, two per cell of the grid; returns their
 * number. */
static int lattice_triangles(int rows, int cols, int32_t *tri)
{
    int nt = 0;
    for (int i = 0; i + 1 < rows; i++)
        for (int j = 0; j + 1 < cols; j++) {
            int a = i * cols + j, b = a + 1, c = a + cols, d = c + 1;
            if ((i & 1) == 0) { /* up (a, b, c), down (b, d, c) */
                tri[3 * nt] = a, tri[3 * nt + 1] = b, tri[3 * nt + 2] = c, nt++;
                tri[3 * nt] = b, tri[3 * nt + 1] = d, tri[3 * nt + 2] = c, nt++;
            } else { /* up (a, b, d), down (a, d, c) */
                tri[3 * nt] = a, tri[3 * nt + 1] = b, tri[3 * nt + 2] = d, nt++;
                tri[3 * nt] = a, tri[3 * nt + 1] = d, tri[3 * nt + 2] = c, nt++;
            }
        }
    return nt;
}

int sim_build_lattice(SimWorld *w, const SimParams *p, int rows, int cols, double jitter, Rng *rng,
                      Status *st)
{
    int n = rows * cols;
    if (rows < 1 || cols < 1 || n > w->cap_nodes)
        return st_fail(st, ST_INVALID, "sim_build_lattice: %d x %d nodes, capacity %d", rows, cols,
                       w->cap_nodes);
    int ntri_max = 2 * (rows - 1) * (cols - 1);
    double *x = malloc(sizeof(double) * (size_t)n), *y = malloc(sizeof(double) * (size_t)n);
    double *per = malloc(sizeof(double) * (size_t)n), *ph = malloc(sizeof(double) * (size_t)n);
    int32_t *tri = malloc(sizeof(int32_t) * 3 * (size_t)(ntri_max + 1));
    unsigned char *cnt = calloc((size_t)n * (size_t)n, 1);
    int32_t *sa = malloc(sizeof(int32_t) * (size_t)(3 * n + 3));
    int32_t *sb = malloc(sizeof(int32_t) * (size_t)(3 * n + 3));
    double *rest = malloc(sizeof(double) * (size_t)(3 * n + 3));
    int32_t *ea = malloc(sizeof(int32_t) * (size_t)(3 * n + 3));
    int32_t *eb = malloc(sizeof(int32_t) * (size_t)(3 * n + 3));
    double *s0 = malloc(sizeof(double) * (size_t)(ntri_max + 1));
    int32_t *t0 = malloc(sizeof(int32_t) * (size_t)(ntri_max + 1));
    int32_t *t1 = malloc(sizeof(int32_t) * (size_t)(ntri_max + 1));
    int32_t *t2 = malloc(sizeof(int32_t) * (size_t)(ntri_max + 1));
    int rc = 0;
    if (!x || !y || !per || !ph || !tri || !cnt || !sa || !sb || !rest || !ea || !eb || !s0 || !t0 || !t1 ||
        !t2) {
        rc = st_fail(st, ST_NOMEM, "sim_build_lattice: out of memory");
        goto done;
    }
    lattice_nodes(p, rows, cols, jitter, rng, x, y, per, ph);
    int nt = lattice_triangles(rows, cols, tri);
    int ns = 0, ne = 0;
    for (int q = 0; q < nt; q++) {
        for (int e = 0; e < 3; e++) {
            int a = tri[3 * q + e], b = tri[3 * q + (e + 1) % 3];
            int lo = a < b ? a : b, hi = a < b ? b : a;
            cnt[lo * n + hi]++;
        }
        double xa = x[tri[3 * q]], ya = y[tri[3 * q]];
        t0[q] = tri[3 * q];
        t1[q] = tri[3 * q + 1];
        t2[q] = tri[3 * q + 2];
        s0[q] = 0.5 * ((x[t1[q]] - xa) * (y[t2[q]] - ya) - (x[t2[q]] - xa) * (y[t1[q]] - ya));
    }
    for (int a = 0; a < n; a++)
        for (int b = a + 1; b < n; b++) {
            unsigned c = cnt[a * n + b];
            if (!c)
                continue;
            sa[ns] = a;
            sb[ns] = b;
            rest[ns] = hypot(x[b] - x[a], y[b] - y[a]);
            ns++;
            if (c == 1) {
                ea[ne] = a;
                eb[ne] = b;
                ne++;
            }
        }
    if (rows == 1 || cols == 1) { /* a line: springs along it, no triangles */
        ns = 0;
        for (int k = 0; k + 1 < n; k++) {
            sa[ns] = k;
            sb[ns] = k + 1;
            rest[ns] = hypot(x[k + 1] - x[k], y[k + 1] - y[k]);
            ns++;
        }
    }
    sim_world_clear(w);
    if ((rc = sim_world_set_nodes(w, x, y, p->node_mass, n, st)) ||
        (rc = sim_world_set_springs(w, sa, sb, rest, ns, st)) ||
        (rc = sim_world_set_triangles(w, t0, t1, t2, s0, nt, st)) ||
        (rc = sim_world_set_edges(w, ea, eb, ne, st)) || (rc = sim_world_set_oscillators(w, per, ph, n, st)))
        goto done;
done:
    free(x), free(y), free(per), free(ph), free(tri), free(cnt), free(sa), free(sb), free(rest);
    free(ea), free(eb), free(s0), free(t0), free(t1), free(t2);
    return rc;
}
