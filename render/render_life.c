/* SPDX-License-Identifier: GPL-3.0-or-later */
/* render_life.c - draw one genome's life as an observer of the
 * evaluator's run (render_life.h). */
#include "render/render_life.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "common/net.h"
#include "common/stats.h"
#include "render/render.h"
#include "worker/body/body.h"
#include "worker/develop/dev.h"
#include "worker/evaluate/eval.h"
#include "worker/sim/sim.h"

#define SUB 4 /* recorded frames per snapshot interval (video smoothness) */
#define MAX_RECORD 6000 /* frames kept per stage (ring): 6000 x 256 nodes x 24 B = 37 MB */

void render_job_default(RenderJob *j)
{
    memset(j, 0, sizeof *j);
    j->n_snaps = 6;
    j->max_frames = 300;
    j->panel_px = 200;
    j->svg = 1;
    j->video = 1;
}

/* ---- a copy of a body at rest (for the development strip's previews) --- */
typedef struct BodyCopy {
    int n, n_tris, n_edges;
    double x[BODY_MAX_NODES], y[BODY_MAX_NODES];
    int32_t birth[BODY_MAX_NODES];
    int32_t tri[3 * BODY_MAX_TRIS], edge[2 * BODY_MAX_SPRINGS];
} BodyCopy;

static void copy_mesh(const BodyMesh *m, const DevCell *cells, BodyCopy *c)
{
    c->n = m->n_nodes, c->n_tris = m->n_tris, c->n_edges = m->n_outline;
    for (int i = 0; i < m->n_nodes; i++) {
        c->x[i] = m->px[i], c->y[i] = m->py[i];
        c->birth[i] = cells[m->cell[i]].birth;
    }
    for (int t = 0; t < m->n_tris; t++)
        c->tri[3 * t] = m->ta[t], c->tri[3 * t + 1] = m->tb[t], c->tri[3 * t + 2] = m->tc[t];
    for (int e = 0; e < m->n_outline; e++)
        c->edge[2 * e] = m->oa[e], c->edge[2 * e + 1] = m->ob[e];
}

static RenderBody body_of_copy(const BodyCopy *c)
{
    RenderBody b = {c->n, c->x, c->y, c->n_tris, c->tri, NULL, c->n_edges, c->edge, c->birth};
    return b;
}

/* ---- locomotion recording: a ring of the latest frames ----------------- */
typedef struct Rec {
    int n;              /* nodes */
    int cap, count;     /* ring capacity, frames recorded in total */
    double *t;          /* cap */
    double *x, *y, *a;  /* cap * n */
} Rec;

static void rec_frame(void *user, const SimWorld *w, double t)
{
    Rec *r = user;
    int k = r->count % r->cap;
    r->t[k] = t;
    memcpy(r->x + (size_t)k * r->n, w->px, (size_t)r->n * sizeof(double));
    memcpy(r->y + (size_t)k * r->n, w->py, (size_t)r->n * sizeof(double));
    memcpy(r->a + (size_t)k * r->n, w->act, (size_t)r->n * sizeof(double));
    r->count++;
}

/* Ring slot of the i-th oldest frame still held. */
static int rec_slot(const Rec *r, int i)
{
    int held = r->count < r->cap ? r->count : r->cap;
    int first = r->count - held;
    return (first + i) % r->cap;
}

static void rec_free(Rec *r)
{
    free(r->t), free(r->x), free(r->y), free(r->a);
    memset(r, 0, sizeof *r);
}

/* Median of the node periods, clamped as sim_run_locomotion clamps them. */
static double motion_period(const SimWorld *w, const SimParams *p)
{
    double v[SIM_MAX_NODES];
    int n = w->n_nodes < SIM_MAX_NODES ? w->n_nodes : SIM_MAX_NODES;
    for (int i = 0; i < n; i++) {
        double t = w->period[i];
        v[i] = !(t >= p->period_min) ? p->period_min : (t > p->period_max ? p->period_max : t);
    }
    return n ? stats_median(v, n) : p->period_min;
}

/* Per-triangle colour value of one frame: (2/3)(a_a + a_b + a_c). */
static void tri_values(const SimWorld *w, const double *act, double *out)
{
    for (int t = 0; t < w->n_tris; t++)
        out[t] = (2.0 / 3.0) * (act[w->ta[t]] + act[w->tb[t]] + act[w->tc[t]]);
}

typedef struct Ctx {
    const RenderJob *job;
    RenderSummary *sum;
    RenderOptions opt;
    long long genome_id;
    double eval_time; /* s, the stage's evaluation after warm-up (the arrow's run) */
    /* the development strip: frames[0..n_frames) with their cells in fx, fy, fb
       (cap cells each), and each scene's body at rest */
    RenderDevFrame frames[RENDER_MAX_TIMES];
    int n_frames;
    size_t cap;
    double *fx, *fy;
    int32_t *fb;
    BodyCopy *copies; /* EVAL_MAX_STAGES: one per result slot */
    int body_step[EVAL_MAX_STAGES]; /* per slot: the development step its body was built at */
    int32_t tri[3 * SIM_CAP_TRIS(SIM_MAX_NODES)];
    int32_t edge[2 * BODY_MAX_SPRINGS];
    double strain[32][SIM_CAP_TRIS(SIM_MAX_NODES)]; /* per snapshot */
} Ctx;

static void add_file(RenderSummary *s, const char *path)
{
    if (s->n_files < (int)(sizeof s->files / sizeof s->files[0]))
        snprintf(s->files[s->n_files++], RENDER_PATH_MAX, "%s", path);
}

static int path_join(char *out, const char *dir, const char *name, Status *st)
{
    int n = snprintf(out, RENDER_PATH_MAX, "%s/%s", dir, name);
    if (n < 0 || n >= RENDER_PATH_MAX)
        return st_fail(st, ST_INVALID, "render: output path %s/%s is too long", dir, name);
    return 0;
}

/* Writes the gait picture and the numbered frames of one recorded stage.
 * The world still holds the stage's body (triangles, edges). Long (88
 * lines): the gait picture and the frame loop share the snapshot and
 * camera set-up, and the videos (render_video.c) are made of these frames. */
static int draw_stage(Ctx *c, const SimWorld *w, const Rec *r, int stage, SimScene scene,
                      const SimRunResult *rr, RenderStageInfo *info, Status *st)
{
    const char *name = c->sum->name[stage];
    const char *env = eval_stage_scene_name(scene);
    RenderOptions o = c->opt;
    o.land = scene != SIM_SCENE_WATER; /* a ground to draw (uphill: the slope's frame, level) */
    o.shore = scene == SIM_SCENE_SHORE;
    o.ground_y = 0.0;
    for (int t = 0; t < w->n_tris; t++)
        c->tri[3 * t] = w->ta[t], c->tri[3 * t + 1] = w->tb[t], c->tri[3 * t + 2] = w->tc[t];
    for (int e = 0; e < w->n_edges; e++)
        c->edge[2 * e] = w->ea[e], c->edge[2 * e + 1] = w->eb[e];
    int held = r->count < r->cap ? r->count : r->cap;
    int ns = c->job->n_snaps;
    if (held < 1)
        return 0;
    /* the last cycle: ns snapshots SUB recorded frames apart, ending at the
       last frame */
    RenderBody snaps[32];
    double times[32];
    for (int i = 0; i < ns; i++) {
        int back = (ns - 1 - i) * SUB;
        int k = rec_slot(r, held - 1 - (back < held ? back : held - 1));
        tri_values(w, r->a + (size_t)k * r->n, c->strain[i]);
        snaps[i] = (RenderBody){r->n, r->x + (size_t)k * r->n, r->y + (size_t)k * r->n,
                                w->n_tris, c->tri, c->strain[i], w->n_edges, c->edge, NULL};
        times[i] = r->t[k];
    }
    char title[64], png[RENDER_PATH_MAX], svg[RENDER_PATH_MAX], file[64];
    snprintf(title, sizeof title, "%s (%s)", name, env);
    /* the arrow: land distance is along the ground only; its length is the
       mean advance per motion cycle of the drawn run */
    RenderMotion mo = {rr->dx, o.land ? 0.0 : rr->dy, c->eval_time, info->period};
    RenderGait g = {ns, snaps, times, mo, title};
    snprintf(file, sizeof file, "%s_gait.png", name);
    int rc = path_join(png, c->job->out_dir, file, st);
    snprintf(file, sizeof file, "%s_gait.svg", name);
    if (!rc)
        rc = path_join(svg, c->job->out_dir, file, st);
    if (!rc)
        rc = render_gait(&g, &o, png, c->job->svg ? svg : NULL, st);
    if (rc)
        return rc;
    add_file(c->sum, png);
    if (c->job->svg)
        add_file(c->sum, svg);

    /* numbered frames: every stride-th recorded frame, the camera at one
       scale following the body */
    if (c->job->max_frames <= 0)
        return 0;
    char dir[RENDER_PATH_MAX];
    rc = path_join(dir, c->job->out_dir, "frames", st);
    if (rc)
        return rc;
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return st_fail(st, ST_IO, "%s: cannot create folder: %s", dir, strerror(errno));
    int stride = (held + c->job->max_frames - 1) / c->job->max_frames;
    int fw = 2 * c->opt.panel_px, fh = (3 * c->opt.panel_px) / 2;
    info->frame_w = fw, info->frame_h = fh;
    RenderBody first = {r->n, r->x + (size_t)rec_slot(r, 0) * r->n,
                        r->y + (size_t)rec_slot(r, 0) * r->n, w->n_tris, c->tri, NULL,
                        w->n_edges, c->edge, NULL};
    RenderView v;
    v.scale = 0.6 * render_fit_scale(&first, 1, o.cell_radius, fh);
    v.px = 0.5 * fw, v.py = 0.5 * fh;
    double *val = c->strain[0];
    /* the centre of mass of every recorded frame so far: the frames' trail */
    double *tx = malloc((size_t)held * sizeof *tx), *ty = malloc((size_t)held * sizeof *ty);
    if (!tx || !ty) {
        free(tx), free(ty);
        return st_fail(st, ST_NOMEM, "render: out of memory for a trail of %d frames", held);
    }
    for (int i = 0; i < held && !rc; i++) {
        int k = rec_slot(r, i);
        const double *x = r->x + (size_t)k * r->n, *y = r->y + (size_t)k * r->n;
        double cx = 0.0, cy = 0.0;
        for (int j = 0; j < r->n; j++)
            cx += x[j], cy += y[j];
        tx[i] = r->n ? cx / r->n : 0.0;
        ty[i] = r->n ? cy / r->n : 0.0;
        if (i % stride)
            continue;
        v.cx = tx[i];
        v.cy = o.land ? 0.35 * fh / v.scale : ty[i];
        tri_values(w, r->a + (size_t)k * r->n, val);
        RenderBody b = {r->n, x, y, w->n_tris, c->tri, val, w->n_edges, c->edge, NULL};
        char label[96];
        snprintf(label, sizeof label, "%s (%s)  t = %.2f s", name, env, r->t[k]);
        snprintf(file, sizeof file, "frames/%s_%04d.png", name, info->frames);
        rc = path_join(png, c->job->out_dir, file, st);
        RenderFrame fr = {&b, mo, i + 1, tx, ty, label};
        if (!rc)
            rc = render_body_frame(&fr, &o, &v, fw, fh, png, st);
        if (!rc)
            info->frames++;
    }
    free(tx), free(ty);
    return rc;
}

/* ---- the observer of the evaluator's run (worker/evaluate: EvalObserver) */

static int obs_start(void *user, const EvalPlan *plan, int net_rc, const char *msg, Status *st)
{
    (void)plan;
    Ctx *c = user;
    if (net_rc)
        return st_fail(st, net_rc == ST_NOMEM ? ST_NOMEM : ST_INVALID, "render: genome %lld: %s",
                       c->genome_id, msg);
    return 0;
}

static void grab_cells(const DevEmbryo *e, double *x, double *y, int32_t *b, RenderCells *out);

static int obs_dev_frame(void *user, const DevEmbryo *e, int step, Status *st)
{
    (void)st;
    Ctx *c = user;
    int fi = c->n_frames++;
    c->frames[fi].step = step;
    grab_cells(e, c->fx + fi * c->cap, c->fy + fi * c->cap, c->fb + fi * c->cap, &c->frames[fi].cells);
    return 0;
}

/* A scored stage: its numbers for render.txt, then the pictures from a
 * second, recorded run of the same body (the evaluator's run has no
 * recorder: recording splits the stepping into chunks, which sim does not
 * promise to be bit-identical (measured: ~1e-12 relative), so the
 * distance shown is the evaluator's score of the stage (on land the
 * smallest or median of up to [eval] land_runs runs, stopped by land_agree) and the recorded
 * run's, the drawn
 * trajectory of run 0, is reported beside it). */
static int obs_stage_done(void *user, const EvalSetup *s, Net *net, int k, const EvalStage *stage,
                          const EvalStageRecord *er, Status *st)
{
    (void)net, (void)k;
    Ctx *c = user;
    int slot = stage->slot;
    RenderStageInfo *info = &c->sum->stage[slot];
    info->cells = er->cells;
    c->body_step[slot] = er->step;
    if (er->body == EVAL_BODY_NONFINITE) {
        info->why = "non-finite embryo";
        return 0;
    }
    if (er->body == EVAL_BODY_INVALID) {
        info->why = body_reason_name(s->mesh->reason);
        return 0;
    }
    copy_mesh(s->mesh, s->cells, &c->copies[slot]);
    int rc = body_fill_world(s->mesh, s->sim, s->world, st); /* the body as it was built */
    if (rc)
        return rc;
    SimParams sp = *s->sim;
    c->eval_time = sp.eval_time;
    double T = motion_period(s->world, &sp);
    info->period = T;
    double every = T / (c->job->n_snaps * SUB);
    Rec r = {0};
    r.n = s->world->n_nodes;
    double total = sp.warmup + sp.eval_time;
    double est = total / every * 1.5 + 4.0;
    r.cap = est > MAX_RECORD ? MAX_RECORD : (int)est;
    r.t = malloc((size_t)r.cap * sizeof *r.t);
    r.x = malloc((size_t)r.cap * r.n * sizeof *r.x);
    r.y = malloc((size_t)r.cap * r.n * sizeof *r.y);
    r.a = malloc((size_t)r.cap * r.n * sizeof *r.a);
    if (!r.t || !r.x || !r.y || !r.a) {
        rec_free(&r);
        return st_fail(st, ST_NOMEM, "render: out of memory for %d frames", r.cap);
    }
    const SimRunResult *rr = &er->run;
    SimRunResult rr_rec;
    SimRecorder rec = {rec_frame, &r, every};
    rc = sim_run_locomotion(s->world, (SimScene)stage->scene, s->sim, &rec, &rr_rec, st);
    if (!rc) {
        info->valid = !(rr->flags & SIM_FLAG_INVALID_BODY);
        info->distance = er->distance;
        info->run_distance = rr->distance;
        info->rec_distance = rr_rec.distance;
        info->dx = rr->dx, info->dy = rr->dy;
        info->flags = rr->flags;
        if (!info->valid)
            info->why = "invalid body";
        else
            rc = draw_stage(c, s->world, &r, slot, (SimScene)stage->scene, rr, info, st);
    }
    int held = r.count < r.cap ? r.count : r.cap;
    int stride = c->job->max_frames > 0 ? (held + c->job->max_frames - 1) / c->job->max_frames : 1;
    info->frame_dt = every * (stride > 0 ? stride : 1);
    rec_free(&r);
    return rc;
}

/* Copies the embryo's live cells into frame storage x, y, b and points
 * out at it. */
static void grab_cells(const DevEmbryo *e, double *x, double *y, int32_t *b, RenderCells *out)
{
    int n = dev_n_cells(e);
    memcpy(x, dev_x(e), (size_t)n * sizeof *x);
    memcpy(y, dev_y(e), (size_t)n * sizeof *y);
    memcpy(b, dev_birth(e), (size_t)n * sizeof *b);
    *out = (RenderCells){n, x, y, b};
}

/* Development steps of the whole life of plan. */
static int life_total(const EvalPlan *plan)
{
    int t = 0;
    for (int k = 0; k < plan->n_stages; k++)
        t += plan->stage[k].dev_steps;
    return t;
}

int render_job_check(const RenderJob *j, const RenderLifeParams *lp, Status *st)
{
    EvalPlan plan;
    int rc = eval_plan_make(lp->eval, lp->dev, &plan, st);
    if (rc)
        return rc;
    /* a scenario's strip spans larva + adult steps, whatever its plan */
    int total_steps = lp->eval->scenario == EVAL_STAGES ? life_total(&plan)
                                                        : lp->dev->larva_steps + lp->dev->adult_steps;
    if (j->n_snaps < 1 || j->n_snaps > 32)
        return st_fail(st, ST_USAGE, "--snaps %d: expected 1..32", j->n_snaps);
    if (j->max_frames < 0 || j->max_frames > 100000)
        return st_fail(st, ST_USAGE, "--frames %d: expected 0..100000", j->max_frames);
    if (j->panel_px < 16 || j->panel_px > 2000)
        return st_fail(st, ST_USAGE, "--panel %d: expected 16..2000 px", j->panel_px);
    if (j->n_times < 0 || j->n_times > RENDER_MAX_TIMES)
        return st_fail(st, ST_USAGE, "--times: expected 1..%d steps", RENDER_MAX_TIMES);
    for (int i = 0; i < j->n_times; i++) {
        if (j->times[i] < 0 || j->times[i] > total_steps || (i && j->times[i] <= j->times[i - 1]))
            return st_fail(st, ST_USAGE,
                           "--times: step %d: expected increasing steps in 0..%d "
                           "(%s)",
                           j->times[i], total_steps,
                           lp->eval->scenario == EVAL_STAGES ? "the stages' development steps"
                                                             : "dev.larva_steps + dev.adult_steps");
    }
    return 0;
}

static int write_summary(const Ctx *c, const Genome *g, const char *scen, const char *stages,
                         Status *st)
{
    char path[RENDER_PATH_MAX];
    int rc = path_join(path, c->job->out_dir, "render.txt", st);
    if (rc)
        return rc;
    FILE *f = fopen(path, "w");
    if (!f)
        return st_fail(st, ST_IO, "%s: cannot write: %s", path, strerror(errno));
    fprintf(f, "genome %lld\nscenario %s\nstages %s\ncells_created %d\n", (long long)g->id, scen,
            stages, c->sum->cells_created);
    for (int k = 0; k < c->sum->n_names; k++) {
        const RenderStageInfo *i = &c->sum->stage[k];
        fprintf(f, "%s cells %d body %s distance %.17g dx %.17g dy %.17g flags 0x%x period %.17g "
                   "frames %d run0_distance %.17g recorded_distance %.17g\n",
                c->sum->name[k], i->cells, i->valid ? "ok" : (i->why ? i->why : "none"),
                i->distance, i->dx, i->dy, i->flags, i->period, i->frames, i->run_distance, i->rec_distance);
    }
    for (int k = 0; k < c->sum->n_videos; k++) {
        const RenderVideo *v = &c->sum->video[k];
        fprintf(f, "video %s frames %d interval_ms %d size %dx%d", v->name, v->frames,
                v->interval_ms, v->width, v->height);
        if (strcmp(v->name, "gait.gif") == 0)
            for (int j = 0; j < c->sum->n_names && j < RENDER_MAX_CLIPS; j++)
                fprintf(f, " %s %d", c->sum->name[j], v->from[j]);
        fputc('\n', f);
    }
    if (fclose(f) != 0)
        return st_fail(st, ST_IO, "%s: cannot write: %s", path, strerror(errno));
    add_file(c->sum, path);
    return 0;
}

/* The development strip of the observed life: each scored stage's body
 * under the last panel of its stage (a specialist's one body under the
 * last panel of all). */
static int write_strip(Ctx *c, const EvalPlan *plan, Status *st)
{
    const RenderJob *j = c->job;
    RenderBody bodies[EVAL_MAX_STAGES];
    RenderDevStrip strip = {c->n_frames, c->frames, c->sum->n_names, {NULL}, {0}};
    for (int k = 0; k < c->sum->n_names && k < RENDER_MAX_BODIES; k++) {
        bodies[k] = body_of_copy(&c->copies[k]);
        strip.body[k] = c->copies[k].n ? &bodies[k] : NULL;
        strip.body_step[k] = plan->specialist ? INT32_MAX : c->body_step[k];
    }
    char png[RENDER_PATH_MAX], svg[RENDER_PATH_MAX];
    int rc = path_join(png, j->out_dir, "development.png", st);
    if (!rc)
        rc = path_join(svg, j->out_dir, "development.svg", st);
    if (!rc && c->n_frames > 0)
        rc = render_dev_strip(&strip, &c->opt, png, j->svg ? svg : NULL, st);
    if (!rc && c->n_frames > 0) {
        add_file(c->sum, png);
        if (j->svg)
            add_file(c->sum, svg);
    }
    return rc;
}

/* The strip's default steps: four panels per stage (the paper's larval
 * and metamorphosis panels), a specialist four over its whole
 * development (larva + adult steps for a scenario's). */
static void default_times(RenderJob *j, const EvalPlan *plan, int L, int A, int scenario)
{
    j->n_times = 0;
    if (plan->specialist) {
        int total = scenario ? L + A : life_total(plan);
        for (int i = 0; i < 4; i++)
            j->times[j->n_times++] = total * (i + 1) / 4;
        return;
    }
    int start = 0;
    for (int k = 0; k < plan->n_stages && j->n_times + 4 <= RENDER_MAX_TIMES; k++) {
        int n = scenario ? (k ? A : L) : plan->stage[k].dev_steps;
        for (int i = 0; i < 4; i++)
            j->times[j->n_times++] = start + n * (i + 1) / 4;
        start += n;
    }
}

/* The stages' frames as videos (render_video.h), each listed. */
static void write_videos(const RenderJob *j, RenderSummary *sum, Status *st)
{
    RenderClip clips[RENDER_MAX_CLIPS];
    int n = sum->n_names < RENDER_MAX_CLIPS ? sum->n_names : RENDER_MAX_CLIPS;
    for (int k = 0; k < n; k++) {
        const RenderStageInfo *i = &sum->stage[k];
        clips[k] = (RenderClip){sum->name[k], i->frames, i->frame_dt, i->frame_w, i->frame_h};
    }
    sum->n_videos = render_videos(j->out_dir, clips, n, sum->video, sum->video_note,
                                  sizeof sum->video_note);
    for (int k = 0; k < sum->n_videos; k++) {
        char path[RENDER_PATH_MAX];
        if (path_join(path, j->out_dir, sum->video[k].name, st) == 0)
            add_file(sum, path);
    }
}

/* The evaluator's run of g with this file as its observer (EvalObserver:
 * development frames at the strip's steps, each scored stage drawn), then
 * the strip and render.txt. */
int render_life(const RenderLifeParams *lp, const Genome *g, const RenderJob *job, RenderSummary *sum,
                Status *st)
{
    memset(sum, 0, sizeof *sum);
    const DevParams *dp = lp->dev;
    int L = dp->larva_steps, A = dp->adult_steps;
    int rc = render_job_check(job, lp, st);
    if (rc)
        return rc;
    if (g->n_inputs != DEV_N_INPUTS || g->n_outputs != DEV_N_OUTPUTS)
        return st_fail(st, ST_INVALID, "render: genome %lld has %d inputs and %d outputs, expected %d and %d",
                       (long long)g->id, (int)g->n_inputs, (int)g->n_outputs, DEV_N_INPUTS,
                       DEV_N_OUTPUTS);
    EvalPlan plan;
    if ((rc = eval_plan_make(lp->eval, dp, &plan, st)))
        return rc;
    RenderJob j = *job;
    int scenario = lp->eval->scenario != EVAL_STAGES;
    if (j.n_times == 0)
        default_times(&j, &plan, L, A, scenario);
    /* the stages' names: larva and adult for up to two scored stages, else stage1.. */
    int n_scored = 0;
    for (int k = 0; k < plan.n_stages; k++)
        n_scored += plan.stage[k].scene != EVAL_NO_SCENE;
    sum->n_names = n_scored <= 2 ? 2 : n_scored;
    for (int k = 0; k < sum->n_names; k++)
        snprintf(sum->name[k], sizeof sum->name[k], n_scored <= 2 ? (k ? "adult" : "larva") : "stage%d",
                 k + 1);
    Ctx *c = calloc(1, sizeof *c);
    EvalSetup *s = eval_setup_create(lp->dev, lp->sim, lp->body, lp->eval, lp->seed, st);
    size_t cap = (size_t)dp->max_cells;
    if (!s) {
        rc = st && st->code ? st->code : ST_INVALID;
        goto done;
    }
    if (c) {
        c->cap = cap;
        c->fx = malloc((size_t)j.n_times * cap * sizeof *c->fx);
        c->fy = malloc((size_t)j.n_times * cap * sizeof *c->fy);
        c->fb = malloc((size_t)j.n_times * cap * sizeof *c->fb);
        c->copies = calloc(EVAL_MAX_STAGES, sizeof *c->copies);
    }
    if (!c || !c->fx || !c->fy || !c->fb || !c->copies) {
        rc = st_fail(st, ST_NOMEM, "render: out of memory");
        goto done;
    }
    c->job = &j, c->sum = sum, c->genome_id = (long long)g->id;
    render_options_default(&c->opt);
    c->opt.panel_px = j.panel_px;
    c->opt.cell_radius = dp->radius;
    c->opt.larva_steps = L;
    /* cells coloured by the stage they were born in: a scenario's larva
       (amber) and metamorphosis (green); a stages list's own stages */
    for (int k = 0, end = 0; k < plan.n_stages && k < 8; k++) {
        end += scenario ? (k ? A : L) : plan.stage[k].dev_steps;
        c->opt.stage_end[c->opt.n_stage_ends++] = end;
    }
    if (scenario) { /* larva then the rest, as the paper's figures */
        c->opt.n_stage_ends = 2;
        c->opt.stage_end[0] = L;
        c->opt.stage_end[1] = L + A;
    }
    c->opt.strain_full = lp->sim->amplitude > 0.0 ? lp->sim->amplitude : 0.2;
    EvalObserver obs = {c, obs_start, j.times, j.n_times, obs_dev_frame, obs_stage_done};
    EvalResult res;
    rc = eval_genome_plan(s, &plan, &obs, g, 0, &res, st);
    if (!rc) {
        sum->cells_created = res.cells_created;
        rc = write_strip(c, &plan, st);
    }
    if (!rc && j.video)
        write_videos(&j, sum, st);
    if (!rc) {
        char stages[256];
        eval_plan_text(&plan, stages, sizeof stages);
        rc = write_summary(c, g, eval_scenario_name(lp->eval->scenario), stages, st);
    }
done:
    eval_setup_destroy(s);
    if (c)
        free(c->fx), free(c->fy), free(c->fb), free(c->copies);
    free(c);
    return rc;
}
