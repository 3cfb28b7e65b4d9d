/* SPDX-License-Identifier: GPL-3.0-or-later */
/* render.h - cairo pictures of one genome's life, drawn from plain arrays
 * (so the drawing code does not depend on how develop/body/sim store their
 * state; app/cmd_render.c fills these structs from them). docs/pictures.md
 * is the user's reference of every picture and what its colours mean.
 *
 * One colour meaning per picture family (the whole family: strip, gait
 * pictures, frames, videos):
 *   red - white - blue   actuation only: a triangle expanded (red),
 *                        contracted (blue), at rest (white), with a
 *                        colour bar in the legend (paper Figs. 2/3);
 *   amber, green, ...    the stage a cell was born in (amber: larval
 *                        stage, green: metamorphosis; render_stage_rgb);
 *                        the paper's Figs. 4/5 used blue and red, which
 *                        here mean actuation;
 *   pale blue / brown    the scene: water / the ground (and air above it).
 *
 *   development strip (paper Figs. 4/5): the embryo's cells at chosen
 *     development steps (labels "step N"), coloured by the stage they were
 *     born in, a dashed line between stages, beneath the last panel of
 *     each scored stage the soft-body preview built from it, and a legend
 *     band (the stage colours, a scale bar in L = cell diameters);
 *   gait snapshots (paper Figs. 2/3): the soft body at moments spread over
 *     one motion cycle (labels "t = X s"), every panel in one fixed world
 *     frame (a grid every 1 L, so motion shows as a shift between panels),
 *     the centre of mass's trail from the cycle's start (a cross), an
 *     arrow whose length is the mean displacement per motion cycle at the
 *     panels' scale, and a legend band (colour bar, the arrow's numbers);
 *   single frames of the same body (numbered frames / the videos): the
 *     camera follows the body at one scale over a world grid every 1 L, the
 *     centre of mass's trail since the run's start, the same arrow.
 *
 * Units: positions are world units (the simulation's length unit; L, the
 * cell diameter, is 2 cell_radius of them), y up; pictures are pixels, y
 * down. Every picture is written as PNG (cairo image surface, ARGB32) and,
 * when svg_path is non-NULL, as SVG (same layout).
 *
 * Failure contract: functions that write files return 0 or an ST_IO /
 * ST_INVALID code with one line in st (which file, what went wrong); no
 * file is left half-written on a cairo error except what cairo itself
 * flushed. Non-finite coordinates (a simulation that blew up) are not an
 * error: those cells / triangles are skipped. Nothing here allocates
 * except cairo surfaces, which are destroyed before returning. */
#ifndef MM_RENDER_H
#define MM_RENDER_H

#include <stdint.h>

#include "common/status.h"

/* The cells of an embryo at one development step. Arrays are borrowed. */
typedef struct RenderCells {
    int n;
    const double *x, *y;       /* centres, world units */
    const int32_t *birth_step; /* development step at which each cell was made */
} RenderCells;

/* A soft body: point masses, triangles, outline. Arrays are borrowed. */
typedef struct RenderBody {
    int n_nodes;
    const double *x, *y;       /* world units */
    int n_tris;
    const int32_t *tri;        /* 3 * n_tris node indices */
    const double *tri_strain;  /* per triangle: area / S0 - 1 (> 0 expanded,
                                  < 0 contracted); NULL = all at rest */
    int n_edges;
    const int32_t *edge;       /* 2 * n_edges outline node indices; may be 0 */
    const int32_t *node_birth; /* per node birth step (preview colouring of the
                                  node dots); NULL = no dots */
} RenderBody;

/* Drawing options. render_options_default() fills the defaults below. */
typedef struct RenderOptions {
    int panel_px;        /* side of one square panel, px (default 200) */
    int label_px;        /* height of the label band above panels (24) */
    int legend_px;       /* height of the legend band under the strip's and
                            the gait picture's panels (40; 0: no legend):
                            its two lines of text; a picture too narrow for
                            them gets 0.45 legend_px more per extra line */
    double cell_radius;  /* cell disc radius, world units (0.5) */
    int larva_steps;     /* cells with birth_step < larva_steps are larval
                            (amber), others were made during metamorphosis
                            (green) (600, paper); used when n_stage_ends is 0 */
    int n_stage_ends;    /* a life of stages (0: larva_steps alone): a cell born before
                            stage_end[0] has stage 0's colour, before stage_end[1]
                            stage 1's, ... (render_stage_rgb); the strip's dashed lines
                            stand after the last panel of each stage but the last */
    int stage_end[8];    /* increasing development steps */
    double strain_full;  /* |area/S0 - 1| drawn fully red / blue (0.3:
                            A = 0.2 per cell, two cells per spring) */
    int land;            /* gait: draw the ground line (y = ground_y) */
    int shore;           /* with land: water above the ground (the shore scene) */
    double ground_y;     /* world units */
} RenderOptions;

void render_options_default(RenderOptions *o);

/* Where a panel's world coordinates land in the picture. */
typedef struct RenderView {
    double scale;  /* px per world unit */
    double cx, cy; /* world point at the panel centre */
    double px, py; /* panel centre in picture pixels */
} RenderView;

/* Picture pixel of world point (wx, wy) under view v. Cannot fail. */
void render_view_apply(const RenderView *v, double wx, double wy, double *px, double *py);

/* Colour of a cell born at birth_step: amber when larval (birth_step <
 * larva_steps), green otherwise. rgb in [0, 1]. Cannot fail. */
void render_cell_rgb(int32_t birth_step, int larva_steps, double rgb[3]);
/* Colour of a cell born in stage k (0: amber, 1: green as above, then
 * purple, brown, pink, olive, teal, grey: never red or blue, which mean
 * actuation). Cannot fail. */
void render_stage_rgb(int k, double rgb[3]);
/* Colour of a region with relative area change strain: white at 0, red
 * at +full and above, blue at -full and below, linear in between.
 * Non-finite strain is drawn grey (0.5). Cannot fail. */
void render_strain_rgb(double strain, double full, double rgb[3]);

/* ---- development strip ------------------------------------------------ */
typedef struct RenderDevFrame {
    int step; /* development step shown by the label "step N" */
    RenderCells cells;
} RenderDevFrame;

#define RENDER_MAX_BODIES 8

typedef struct RenderDevStrip {
    int n_frames;
    const RenderDevFrame *frames; /* in increasing step order */
    int n_bodies;
    const RenderBody *body[RENDER_MAX_BODIES]; /* previews (NULL: none): body j under the
                                                  last frame with step <= body_step[j]
                                                  (a later body wins a shared frame) */
    int body_step[RENDER_MAX_BODIES];          /* the end of the body's stage */
} RenderDevStrip;

/* Picture size: width = n_frames * panel_px, height = label_px + panel_px
 * + the legend band (legend_px, more when its text needs more than two
 * lines at this width), plus panel_px when any body is given. Cannot
 * fail. */
void render_dev_size(const RenderDevStrip *s, const RenderOptions *o, int *w, int *h);
/* The view of frame i (row 0) or of the body row under it (row 1). Every
 * panel shares one scale, so growth is visible; each is centred on its own
 * content. Cannot fail (an empty frame gets a default view). */
RenderView render_dev_view(const RenderDevStrip *s, const RenderOptions *o, int i, int row);
/* Draws the strip into png_path (and svg_path when non-NULL). */
int render_dev_strip(const RenderDevStrip *s, const RenderOptions *o, const char *png_path,
                     const char *svg_path, Status *st);

/* ---- gait snapshots --------------------------------------------------- */
/* How far the body went, for the arrow. */
typedef struct RenderMotion {
    double disp_x, disp_y; /* centre-of-mass displacement over the evaluation,
                              world units (0, 0 or non-finite: no arrow) */
    double eval_time;      /* s the displacement took (the evaluation after warm-up) */
    double period;         /* s, one motion cycle */
} RenderMotion;

/* The arrow's length in world units: the mean displacement per motion
 * cycle, |disp| period / eval_time; |disp| itself when period or
 * eval_time is not positive; 0 for a non-finite displacement. Cannot fail. */
double render_motion_arrow(const RenderMotion *m);

typedef struct RenderGait {
    int n_snaps;
    const RenderBody *snaps; /* the body at n_snaps moments */
    const double *times;     /* per snapshot, seconds, for labels (NULL: none) */
    RenderMotion motion;     /* the arrow */
    const char *title;       /* e.g. "larva (water)"; NULL: none */
} RenderGait;

/* Picture size: width = n_snaps * panel_px, height = label_px + panel_px
 * + the legend band (as render_dev_size's). */
void render_gait_size(const RenderGait *g, const RenderOptions *o, int *w, int *h);
/* The view of snapshot i: one world frame for every panel (scale and
 * centre fit the bounding box of all snapshots; on land the ground stays
 * at 90 % of the panel height), so motion during the cycle is a shift
 * between panels; only the panel centre (px) differs. Cannot fail. */
RenderView render_gait_view(const RenderGait *g, const RenderOptions *o, int i);
/* The arrow's length in picture pixels: render_motion_arrow at the
 * panels' scale (drawn from the cycle's starting centre of mass, clipped
 * at the panel's edge). Cannot fail. */
double render_gait_arrow_px(const RenderGait *g, const RenderOptions *o);
int render_gait(const RenderGait *g, const RenderOptions *o, const char *png_path,
                const char *svg_path, Status *st);

/* One numbered frame (a video frame): the body, the arrow, the centre of
 * mass's trail so far (world units; may be 0 points) and a label (NULL:
 * none). Arrays borrowed. */
typedef struct RenderFrame {
    const RenderBody *body;
    RenderMotion motion;
    int n_trail;
    const double *trail_x, *trail_y;
    const char *label;
} RenderFrame;

/* One picture of one frame, w x h px, drawn under view v (for video
 * frames: the caller keeps v.scale fixed and moves v.cx/cy with the body;
 * the world grid and the trail show the motion). PNG only. */
int render_body_frame(const RenderFrame *f, const RenderOptions *o, const RenderView *v, int w,
                      int h, const char *png_path, Status *st);

/* The scale (px per world unit) that fits the bounding box of all bodies'
 * nodes (with a cell radius of margin) into a square of side px. Returns a
 * positive finite value even for empty / non-finite input. */
double render_fit_scale(const RenderBody *bodies, int n_bodies, double radius, int px);

#endif
