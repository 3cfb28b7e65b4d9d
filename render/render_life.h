/* SPDX-License-Identifier: GPL-3.0-or-later */
/* render_life.h - one genome's life, drawn: the evaluator's own run of it
 * (eval_genome_plan, worker/evaluate) with this module as its observer
 * (EvalObserver): the cells at chosen development steps, each scored
 * stage's body and its locomotion; it never develops or scores a genome
 * itself, so pictures and scores cannot drift apart. It writes into a
 * folder:
 *
 *   development.png/.svg   the development strip (paper Figs. 4/5)
 *   larva_gait.png/.svg    one motion cycle of the larva (Figs. 2/3, left)
 *   adult_gait.png/.svg    one motion cycle of the adult (right)
 *   frames/larva_NNNN.png, frames/adult_NNNN.png   numbered video frames
 *   larva.mp4, adult.mp4, gait.gif   the frames as videos (render_video.h;
 *                          ffmpeg; frames kept as well)
 *   render.txt             what was drawn: genome, scenario, stages, cells,
 *                          d1, d2, the videos' frames, frame interval and size
 *
 * A life of three or more scored stages ([eval] stages) names its stages
 * stage1, stage2, ... instead of larva and adult: stage1_gait.png,
 * frames/stage1_NNNN.png, stage1.mp4, ..., one gait picture and video per
 * stage, and the strip has four panels per stage, each stage's cells in
 * its own colour and each scored stage's body under its last panel.
 *
 * The distances are the evaluator's (its stage records), so they equal
 * eval_genome's d1/d2 bit for bit (tests/test_render.c checks it). The
 * pictures come from a second, recorded run of the same body:
 * recording steps in chunks, which sim does not promise to be
 * bit-identical, so that run's distance is reported beside it. A stage without a valid body (too few cells, ...) gets no gait
 * picture and no frames; render.txt says why.
 *
 * Motion cycle: the median oscillation period T of the body's nodes
 * (clamped to [sim] period_min..period_max as the simulator does);
 * snapshots are n_snaps moments spaced T / n_snaps over the last cycle of
 * the run. Colours of the soft body: a triangle's value is the mean
 * actuated rest-length change of its three springs, (2/3)(a1 + a2 + a3)
 * with a_i = SimWorld.act of its nodes (> 0 expanded: red; < 0
 * contracted: blue; 0 at rest: white), fully saturated at sim.amplitude. */
#ifndef MM_RENDER_LIFE_H
#define MM_RENDER_LIFE_H

#include <stdint.h>

#include "common/genome.h"
#include "common/status.h"
#include "render/render_video.h"
#include "worker/body/body.h"
#include "worker/develop/dev.h"
#include "worker/evaluate/eval.h"
#include "worker/sim/sim.h"

#define RENDER_MAX_TIMES 32
#define RENDER_PATH_MAX 4096

typedef struct RenderJob {
    char out_dir[RENDER_PATH_MAX]; /* must exist */
    int n_times;                   /* development strip steps; 0: the default 8 */
    int times[RENDER_MAX_TIMES];   /* increasing, 0..larva_steps + adult_steps */
    int n_snaps;                   /* gait snapshots per cycle (default 6) */
    int max_frames;                /* numbered frames per stage (default 300; 0: none) */
    int panel_px;                  /* panel side (default 200) */
    int svg;                       /* 1: also SVG (default 1) */
    int video;                     /* 1: encode the videos (default 1) */
} RenderJob;

/* Fills the defaults above (out_dir empty). */
void render_job_default(RenderJob *j);

/* The sections a life is drawn under: the entry point fills them from its
 * config (render/ reads no config itself). Borrowed for the call. */
typedef struct RenderLifeParams {
    const DevParams *dev;
    const BodyParams *body;
    const SimParams *sim;
    const EvalParams *eval;
    uint64_t seed; /* [run] seed, as the evaluator's */
} RenderLifeParams;

typedef struct RenderStageInfo {
    int cells;       /* live cells at the end of the stage */
    int valid;       /* a soft body was built and run */
    const char *why; /* body_reason_name when not valid */
    double distance; /* the evaluator's score of the stage, its d1 / d2 (0 when
                        invalid or flagged; on land the smallest or median of up to
                        land_runs runs (land_statistic), stopped by land_agree) */
    double run_distance; /* run 0's distance (the unnudged run, without recorder) */
    double rec_distance; /* run 0 again with the recorder (the pictures' run);
                            equal to run_distance up to round-off (chunked stepping) */
    double dx, dy;   /* centre-of-mass displacement after warm-up */
    unsigned flags;  /* SIM_FLAG_* of the run */
    double period;   /* s, the motion cycle used for the snapshots */
    int frames;      /* numbered frames written */
    double frame_dt; /* s of simulated time between two numbered frames */
    int frame_w, frame_h; /* px of a numbered frame */
} RenderStageInfo;

typedef struct RenderSummary {
    int n_names;                           /* stage[] entries drawn (2: larva, adult) */
    char name[EVAL_MAX_STAGES][16];        /* "larva", "adult" or "stage1", "stage2", ... */
    RenderStageInfo stage[EVAL_MAX_STAGES]; /* per scored stage (result slot) */
    int cells_created;
    int n_files;
    char files[48][RENDER_PATH_MAX]; /* pictures written, for printing */
    int n_videos;
    RenderVideo video[RENDER_MAX_VIDEOS]; /* the videos written (also in files) */
    char video_note[512]; /* "" or one line: why a video is missing (no
                             ffmpeg, ffmpeg failed); not an error */
} RenderSummary;

/* Checks the job against lp (steps within the life's development steps,
 * increasing; counts in range). 0 or ST_USAGE (ST_CONFIG for a stages
 * list lp's eval refuses). */
int render_job_check(const RenderJob *j, const RenderLifeParams *lp, Status *st);

/* Develops g under lp's [dev] [body] [sim] [eval] sections (the life of
 * eval_plan_make; specialists are drawn as one stage) and writes the
 * pictures of job into job->out_dir. Returns 0, or ST_INVALID (genome
 * without 6 inputs / 7 outputs, bad job), ST_IO (a picture cannot be
 * written), ST_NOMEM, or an evaluation error, with one line in st. A
 * genome whose network cannot be built (cycle) is ST_INVALID. */
int render_life(const RenderLifeParams *lp, const Genome *g, const RenderJob *job, RenderSummary *sum,
                Status *st);

#endif
