/* SPDX-License-Identifier: GPL-3.0-or-later */
/* render.c - cairo drawing of development strips, gait snapshots and
 * frames from plain arrays (see render.h). */
#include "render/render.h"

#include <cairo-svg.h>
#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define RENDER_PANEL_MIN 16
#define RENDER_PANEL_MAX 4096
#define RENDER_MAX_PANELS 256
#define RENDER_TAU 6.283185307179586 /* 2 pi; M_PI is not C11 */
#define RENDER_FILL 0.85 /* fraction of a panel the largest shape spans */

/* Text goes through cairo's toy font API, i.e. fontconfig, whose
 * process-lifetime caches are never freed (by design; only FcFini frees
 * them, and fontconfig is not ours to link). LeakSanitizer reads this hook
 * in sanitizer builds; in other builds it is an unused function. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:libfontconfig.so\n"; }
/* ... and without its "Suppressions used" table on stderr, which would
 * break the one-line messages (a render without ffmpeg) under ASan. */
const char *__lsan_default_options(void);
const char *__lsan_default_options(void) { return "print_suppressions=0"; }

void render_options_default(RenderOptions *o)
{
    o->panel_px = 200;
    o->label_px = 24;
    o->legend_px = 40;
    o->cell_radius = 0.5;
    o->larva_steps = 600;
    o->n_stage_ends = 0;
    memset(o->stage_end, 0, sizeof o->stage_end);
    o->strain_full = 0.3;
    o->land = 0;
    o->shore = 0;
    o->ground_y = 0.0;
}

void render_view_apply(const RenderView *v, double wx, double wy, double *px, double *py)
{
    *px = v->px + (wx - v->cx) * v->scale;
    *py = v->py - (wy - v->cy) * v->scale; /* world y up, picture y down */
}

void render_stage_rgb(int k, double rgb[3])
{
    /* no red and no blue: those mean actuation in every picture of render */
    static const double pal[8][3] = {
        {0.95, 0.65, 0.10}, /* made in the larval stage: amber */
        {0.20, 0.62, 0.30}, /* made during metamorphosis: green */
        {0.55, 0.30, 0.75}, {0.55, 0.35, 0.20}, {0.90, 0.45, 0.70},
        {0.55, 0.60, 0.15}, {0.10, 0.60, 0.60}, {0.45, 0.45, 0.45}};
    k = k < 0 ? 0 : k > 7 ? 7 : k;
    rgb[0] = pal[k][0], rgb[1] = pal[k][1], rgb[2] = pal[k][2];
}

void render_cell_rgb(int32_t birth_step, int larva_steps, double rgb[3])
{
    render_stage_rgb(birth_step < larva_steps ? 0 : 1, rgb);
}

/* The stage a cell born at birth_step belongs to under o. */
static int birth_stage(const RenderOptions *o, int32_t birth_step)
{
    if (o->n_stage_ends <= 0)
        return birth_step < o->larva_steps ? 0 : 1;
    int n = o->n_stage_ends < 8 ? o->n_stage_ends : 8;
    for (int k = 0; k < n; k++)
        if (birth_step < o->stage_end[k])
            return k;
    return n - 1;
}

static void cell_rgb(const RenderOptions *o, int32_t birth_step, double rgb[3])
{
    render_stage_rgb(birth_stage(o, birth_step), rgb);
}

void render_strain_rgb(double strain, double full, double rgb[3])
{
    if (!isfinite(strain)) {
        rgb[0] = rgb[1] = rgb[2] = 0.5;
        return;
    }
    if (!(full > 0.0))
        full = 1.0;
    double a = fabs(strain) / full;
    if (a > 1.0)
        a = 1.0;
    /* white -> pure red (expanded) or pure blue (contracted) */
    if (strain >= 0.0) {
        rgb[0] = 1.0, rgb[1] = 1.0 - a, rgb[2] = 1.0 - a;
    } else {
        rgb[0] = 1.0 - a, rgb[1] = 1.0 - a, rgb[2] = 1.0;
    }
}

/* ---- bounding boxes ---------------------------------------------------- */
typedef struct Box {
    double x0, y0, x1, y1;
    int any;
} Box;

static void box_add(Box *b, double x, double y)
{
    if (!isfinite(x) || !isfinite(y))
        return;
    if (!b->any) {
        b->x0 = b->x1 = x, b->y0 = b->y1 = y, b->any = 1;
        return;
    }
    if (x < b->x0) b->x0 = x;
    if (x > b->x1) b->x1 = x;
    if (y < b->y0) b->y0 = y;
    if (y > b->y1) b->y1 = y;
}

static Box cells_box(const RenderCells *c)
{
    Box b = {0};
    for (int i = 0; i < c->n; i++)
        box_add(&b, c->x[i], c->y[i]);
    return b;
}

static Box body_box(const RenderBody *bd)
{
    Box b = {0};
    if (bd)
        for (int i = 0; i < bd->n_nodes; i++)
            box_add(&b, bd->x[i], bd->y[i]);
    return b;
}

/* Centres view v on box b (the origin for an empty box). */
static void box_centre(const Box *b, RenderView *v)
{
    v->cx = b->any ? 0.5 * (b->x0 + b->x1) : 0.0;
    v->cy = b->any ? 0.5 * (b->y0 + b->y1) : 0.0;
}

/* The side of the square a box needs, with radius r of margin. */
static double box_extent(const Box *b, double r)
{
    if (!b->any)
        return 0.0;
    double w = b->x1 - b->x0, h = b->y1 - b->y0;
    return (w > h ? w : h) + 2.0 * r;
}

static double scale_for(double extent, double r, int px)
{
    if (!(extent > 0.0) || !isfinite(extent))
        extent = 2.0 * (r > 0.0 && isfinite(r) ? r : 1.0) * 8.0;
    return RENDER_FILL * px / extent;
}

double render_fit_scale(const RenderBody *bodies, int n_bodies, double radius, int px)
{
    double e = 0.0;
    for (int i = 0; i < n_bodies; i++) {
        Box b = body_box(&bodies[i]);
        double ei = box_extent(&b, radius);
        if (ei > e)
            e = ei;
    }
    return scale_for(e, radius, px);
}

/* ---- primitives -------------------------------------------------------- */
static void set_rgb(cairo_t *cr, const double c[3]) { cairo_set_source_rgb(cr, c[0], c[1], c[2]); }

static void fill_rect(cairo_t *cr, double x, double y, double w, double h, double r, double g,
                      double b)
{
    cairo_set_source_rgb(cr, r, g, b);
    cairo_rectangle(cr, x, y, w, h);
    cairo_fill(cr);
}

static void text_centred(cairo_t *cr, const char *s, double x, double y, double size)
{
    cairo_text_extents_t e;
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
    cairo_text_extents(cr, s, &e);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_move_to(cr, x - (e.width / 2 + e.x_bearing), y - (e.height / 2 + e.y_bearing));
    cairo_show_text(cr, s);
}

/* Draws s with its baseline starting at (x, y); returns the x after it. */
static double text_left(cairo_t *cr, const char *s, double x, double y, double size)
{
    cairo_text_extents_t e;
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
    cairo_text_extents(cr, s, &e);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_move_to(cr, x, y);
    cairo_show_text(cr, s);
    return x + e.x_advance;
}

/* Draws s from (x, y) like text_left, smaller when it would pass `right`
 * at this size (a frame's text, which has no room for a second line). */
static void text_left_fit(cairo_t *cr, const char *s, double x, double y, double size, double right)
{
    cairo_text_extents_t e;
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
    cairo_text_extents(cr, s, &e);
    if (e.x_advance > 0.0 && x + e.x_advance > right && right > x)
        size *= (right - x) / e.x_advance;
    text_left(cr, s, x, y, size);
}

/* ---- legend bands: text that stays inside the picture -------------------
 * A legend band's text flows in lines 0.45 legend_px apart (the first
 * baseline 0.35 legend_px below the band's top): a word that would pass
 * the picture's right edge (less the 8 px margin) starts the next line at
 * the left margin, so a narrow picture (small --panel, few panels) gets a
 * taller band instead of text cut at its edge. The same layout measures
 * (draw = 0: the band's height) and draws. */
typedef struct Flow {
    cairo_t *cr;
    int draw;            /* 0: measure only */
    double x, y;         /* the pen: baseline position */
    double x0, right;    /* a line's left margin; text stays left of right */
    double line_h, fs;   /* line spacing, font size */
    int lines;           /* lines begun */
} Flow;

static Flow flow_begin(cairo_t *cr, int draw, double band_y, double w, const RenderOptions *o)
{
    Flow f = {cr, draw, 8.0, band_y + 0.35 * o->legend_px, 8.0, w - 8.0, 0.45 * o->legend_px,
              0.275 * o->legend_px, 1};
    return f;
}

static void flow_newline(Flow *f)
{
    f->x = f->x0;
    f->y += f->line_h;
    f->lines++;
}

/* Room for a box w px wide at the pen (a colour bar, a swatch): on this
 * line when it fits, else at the start of the next. Returns its x; the pen
 * moves past it. */
static double flow_box(Flow *f, double w)
{
    if (f->x > f->x0 && f->x + w > f->right)
        flow_newline(f);
    double x = f->x;
    f->x += w;
    return x;
}

/* Writes s at the pen word by word (broken at spaces), going on to the
 * next line where a word would pass the right edge; a word wider than a
 * whole line is drawn smaller to fit. */
static void flow_text(Flow *f, const char *s)
{
    cairo_select_font_face(f->cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(f->cr, f->fs);
    cairo_text_extents_t e;
    cairo_text_extents(f->cr, " ", &e);
    double space = e.x_advance;
    while (*s) {
        if (*s == ' ') {
            f->x += space;
            s++;
            continue;
        }
        char word[256];
        size_t n = strcspn(s, " ");
        size_t m = n < sizeof word - 1 ? n : sizeof word - 1;
        memcpy(word, s, m);
        word[m] = '\0';
        s += n;
        cairo_set_font_size(f->cr, f->fs);
        cairo_text_extents(f->cr, word, &e);
        if (f->x > f->x0 && f->x + e.x_advance > f->right)
            flow_newline(f);
        double size = f->fs, adv = e.x_advance;
        if (adv > f->right - f->x && f->right > f->x) {
            size *= (f->right - f->x) / adv;
            adv = f->right - f->x;
        }
        if (f->draw)
            text_left(f->cr, word, f->x, f->y, size);
        f->x += adv;
    }
}

/* The height of a legend band whose layout took `lines` lines: legend_px
 * for the two of a wide picture, one line spacing more per extra line. */
static int flow_band_px(const RenderOptions *o, int lines)
{
    if (o->legend_px < 16)
        return o->legend_px;
    return o->legend_px + (lines > 2 ? (int)lround((lines - 2) * 0.45 * o->legend_px) : 0);
}

/* Runs layout(cr, item, o, band_y = 0, w, draw = 0) on a scratch surface:
 * the lines it needs. */
typedef int (*LegendFn)(cairo_t *cr, const void *item, const RenderOptions *o, double y, double w,
                        int draw);
static int legend_lines(LegendFn layout, const void *item, const RenderOptions *o, double w)
{
    if (o->legend_px < 16)
        return 0;
    cairo_surface_t *sf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1);
    cairo_t *cr = cairo_create(sf);
    int lines = layout(cr, item, o, 0.0, w, 0);
    cairo_destroy(cr);
    cairo_surface_destroy(sf);
    return lines;
}

static void draw_cells(cairo_t *cr, const RenderCells *c, const RenderView *v,
                       const RenderOptions *o)
{
    double r = o->cell_radius * v->scale;
    for (int i = 0; i < c->n; i++) {
        double px, py, rgb[3];
        if (!isfinite(c->x[i]) || !isfinite(c->y[i]))
            continue;
        render_view_apply(v, c->x[i], c->y[i], &px, &py);
        cell_rgb(o, c->birth_step ? c->birth_step[i] : 0, rgb);
        cairo_new_sub_path(cr);
        cairo_arc(cr, px, py, r, 0.0, RENDER_TAU);
        set_rgb(cr, rgb);
        cairo_fill_preserve(cr);
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.15);
        cairo_set_line_width(cr, r > 6.0 ? 1.0 : 0.5);
        cairo_stroke(cr);
    }
}

static int node_ok(const RenderBody *b, int32_t k)
{
    return k >= 0 && k < b->n_nodes && isfinite(b->x[k]) && isfinite(b->y[k]);
}

static void draw_body(cairo_t *cr, const RenderBody *b, const RenderView *v,
                      const RenderOptions *o)
{
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    for (int t = 0; t < b->n_tris; t++) {
        const int32_t *k = b->tri + 3 * t;
        if (!node_ok(b, k[0]) || !node_ok(b, k[1]) || !node_ok(b, k[2]))
            continue;
        double rgb[3], px, py;
        render_strain_rgb(b->tri_strain ? b->tri_strain[t] : 0.0, o->strain_full, rgb);
        for (int j = 0; j < 3; j++) {
            render_view_apply(v, b->x[k[j]], b->y[k[j]], &px, &py);
            if (j == 0)
                cairo_move_to(cr, px, py);
            else
                cairo_line_to(cr, px, py);
        }
        cairo_close_path(cr);
        set_rgb(cr, rgb);
        cairo_fill_preserve(cr);
        cairo_set_source_rgb(cr, 0.55, 0.55, 0.6); /* inner mesh: thin grey */
        cairo_set_line_width(cr, 0.5);
        cairo_stroke(cr);
    }
    cairo_set_source_rgb(cr, 0.05, 0.05, 0.1); /* outline: dark */
    cairo_set_line_width(cr, 1.5);
    for (int e = 0; e < b->n_edges; e++) {
        int32_t a = b->edge[2 * e], c = b->edge[2 * e + 1];
        if (!node_ok(b, a) || !node_ok(b, c))
            continue;
        double ax, ay, cx, cy;
        render_view_apply(v, b->x[a], b->y[a], &ax, &ay);
        render_view_apply(v, b->x[c], b->y[c], &cx, &cy);
        cairo_move_to(cr, ax, ay);
        cairo_line_to(cr, cx, cy);
    }
    cairo_stroke(cr);
    if (b->node_birth) {
        double r = 0.25 * o->cell_radius * v->scale;
        if (r < 1.0)
            r = 1.0;
        for (int i = 0; i < b->n_nodes; i++) {
            double px, py, rgb[3];
            if (!node_ok(b, i))
                continue;
            render_view_apply(v, b->x[i], b->y[i], &px, &py);
            cell_rgb(o, b->node_birth[i], rgb);
            cairo_new_sub_path(cr);
            cairo_arc(cr, px, py, r, 0.0, RENDER_TAU);
            set_rgb(cr, rgb);
            cairo_fill(cr);
        }
    }
}

/* An arrow of length len px from (x, y) along (dx, dy) given in world
 * axes (y up), dark on a white halo so it shows on any colour. Nothing
 * for a zero or non-finite direction or a length under half a pixel. */
static void draw_arrow(cairo_t *cr, double x, double y, double dx, double dy, double len)
{
    double n = hypot(dx, dy);
    if (!(n > 0.0) || !isfinite(n) || !(len >= 0.5) || !isfinite(len))
        return;
    double ux = dx / n, uy = -dy / n; /* picture axes */
    double x1 = x + len * ux, y1 = y + len * uy;
    double h = 0.3 * len < 9.0 ? 0.3 * len : 9.0; /* head: 30 %, at most 9 px */
    if (h < 3.0)
        h = 3.0;
    for (int pass = 0; pass < 2; pass++) { /* halo, then the arrow */
        if (pass == 0)
            cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
        else
            cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        cairo_set_line_width(cr, pass == 0 ? 4.0 : 2.0);
        cairo_move_to(cr, x, y);
        cairo_line_to(cr, x1 - 0.6 * h * ux, y1 - 0.6 * h * uy);
        cairo_stroke(cr);
        cairo_move_to(cr, x1, y1);
        cairo_line_to(cr, x1 - h * ux + 0.5 * h * uy, y1 - h * uy - 0.5 * h * ux);
        cairo_line_to(cr, x1 - h * ux - 0.5 * h * uy, y1 - h * uy + 0.5 * h * ux);
        cairo_close_path(cr);
        if (pass == 0) {
            cairo_set_line_width(cr, 2.0);
            cairo_stroke_preserve(cr);
        }
        cairo_fill(cr);
    }
}

double render_motion_arrow(const RenderMotion *m)
{
    double d = hypot(m->disp_x, m->disp_y);
    if (!isfinite(d))
        return 0.0;
    if (m->period > 0.0 && m->eval_time > 0.0 && isfinite(m->period) && isfinite(m->eval_time))
        return d * m->period / m->eval_time;
    return d;
}

/* Mean of a body's finite nodes (all masses are equal: the centre of
 * mass); 0 when it has none. */
static int body_com(const RenderBody *b, double *x, double *y)
{
    double sx = 0.0, sy = 0.0;
    int n = 0;
    for (int i = 0; i < b->n_nodes; i++)
        if (isfinite(b->x[i]) && isfinite(b->y[i]))
            sx += b->x[i], sy += b->y[i], n++;
    if (!n)
        return 0;
    *x = sx / n, *y = sy / n;
    return 1;
}

/* The world grid's spacing: 1 L (2 cell radii), or 2, 5, 10, ... L when
 * lines 1 L apart would be closer than 8 px. */
static double grid_step(const RenderOptions *o, double scale)
{
    static const double mult[] = {1, 2, 5, 10, 20, 50, 100};
    double L = 2.0 * o->cell_radius;
    for (int i = 0; i < 7; i++)
        if (mult[i] * L * scale >= 8.0)
            return mult[i] * L;
    return 100.0 * L;
}

/* Faint lines at world x (and, in water, y) = multiples of the grid step
 * over the rectangle (x, y, w, h): fixed in the world, so a body that
 * moves passes them. On land only above the ground. */
static void draw_grid(cairo_t *cr, const RenderOptions *o, const RenderView *v, double x,
                      double y, double w, double h)
{
    double g = grid_step(o, v->scale);
    double wx0 = v->cx + (x - v->px) / v->scale, wx1 = v->cx + (x + w - v->px) / v->scale;
    double ybot = y + h;
    if (o->land) {
        double gx, gy;
        render_view_apply(v, v->cx, o->ground_y, &gx, &gy);
        if (gy < ybot)
            ybot = gy;
    }
    cairo_set_source_rgba(cr, 0.2, 0.25, 0.3, 0.18);
    cairo_set_line_width(cr, 1.0);
    for (double k = ceil(wx0 / g); k * g <= wx1; k++) {
        double px, py;
        render_view_apply(v, k * g, 0.0, &px, &py);
        cairo_move_to(cr, floor(px) + 0.5, y);
        cairo_line_to(cr, floor(px) + 0.5, ybot);
    }
    if (!o->land) {
        double wy0 = v->cy - (y + h - v->py) / v->scale, wy1 = v->cy - (y - v->py) / v->scale;
        for (double k = ceil(wy0 / g); k * g <= wy1; k++) {
            double px, py;
            render_view_apply(v, 0.0, k * g, &px, &py);
            cairo_move_to(cr, x, floor(py) + 0.5);
            cairo_line_to(cr, x + w, floor(py) + 0.5);
        }
    }
    cairo_stroke(cr);
}

/* The centre of mass's path through n world points: a thin dark line,
 * a dot at the last point; a cross at the first when cross is set. */
static void draw_trail(cairo_t *cr, const RenderView *v, const double *x, const double *y, int n,
                       int cross)
{
    int first = -1, last = -1;
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_set_line_width(cr, 1.5);
    for (int i = 0; i < n; i++) {
        double px, py;
        if (!isfinite(x[i]) || !isfinite(y[i]))
            continue;
        render_view_apply(v, x[i], y[i], &px, &py);
        if (first < 0)
            cairo_move_to(cr, px, py), first = i;
        else
            cairo_line_to(cr, px, py);
        last = i;
    }
    cairo_stroke(cr);
    if (first < 0)
        return;
    double px, py;
    if (cross) {
        render_view_apply(v, x[first], y[first], &px, &py);
        cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
        cairo_set_line_width(cr, 3.5);
        for (int pass = 0; pass < 2; pass++) {
            cairo_move_to(cr, px - 4, py - 4), cairo_line_to(cr, px + 4, py + 4);
            cairo_move_to(cr, px - 4, py + 4), cairo_line_to(cr, px + 4, py - 4);
            cairo_stroke(cr);
            cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
            cairo_set_line_width(cr, 1.5);
        }
    }
    render_view_apply(v, x[last], y[last], &px, &py);
    cairo_new_sub_path(cr);
    cairo_arc(cr, px, py, 3.0, 0.0, RENDER_TAU);
    cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_set_line_width(cr, 1.2);
    cairo_stroke(cr);
}

/* The actuation colour bar, w x h px at (x, y): blue (contracted, -full)
 * through white (rest) to red (expanded, +full), render_strain_rgb's
 * piecewise-linear map exactly. */
static void draw_colour_bar(cairo_t *cr, double x, double y, double w, double h, double full)
{
    double lo[3], mid[3], hi[3];
    render_strain_rgb(-full, full, lo);
    render_strain_rgb(0.0, full, mid);
    render_strain_rgb(full, full, hi);
    cairo_pattern_t *p = cairo_pattern_create_linear(x, 0.0, x + w, 0.0);
    cairo_pattern_add_color_stop_rgb(p, 0.0, lo[0], lo[1], lo[2]);
    cairo_pattern_add_color_stop_rgb(p, 0.5, mid[0], mid[1], mid[2]);
    cairo_pattern_add_color_stop_rgb(p, 1.0, hi[0], hi[1], hi[2]);
    cairo_rectangle(cr, x, y, w, h);
    cairo_set_source(cr, p);
    cairo_fill_preserve(cr);
    cairo_pattern_destroy(p);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
}

/* Background of a locomotion panel: water blue-grey; land pale (the
 * shore: water) with the ground below y = ground_y filled brown. */
static void draw_scene_bg(cairo_t *cr, const RenderOptions *o, const RenderView *v, double x,
                          double y, double w, double h)
{
    if (!o->land) {
        fill_rect(cr, x, y, w, h, 0.86, 0.92, 0.98);
        return;
    }
    if (o->shore)
        fill_rect(cr, x, y, w, h, 0.86, 0.92, 0.98);
    else
        fill_rect(cr, x, y, w, h, 0.96, 0.95, 0.92);
    double gx, gy;
    render_view_apply(v, v->cx, o->ground_y, &gx, &gy);
    if (gy < y + h) {
        double top = gy > y ? gy : y;
        fill_rect(cr, x, top, w, y + h - top, 0.62, 0.50, 0.36);
    }
}

/* ---- writing PNG + SVG with one draw function -------------------------- */
typedef void (*DrawFn)(cairo_t *cr, const void *ctx);
/* What a picture's draw function gets: the thing drawn, the options, the
 * picture size (px; the writers paint it white first). */
typedef struct DrawCtx {
    const void *item;
    const RenderOptions *o;
    int w, h;
} DrawCtx;

static int write_png(DrawFn fn, const void *ctx, int w, int h, const char *path, Status *st)
{
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
        int rc = st_fail(st, ST_NOMEM, "%s: cannot make a %dx%d picture: %s", path, w, h,
                         cairo_status_to_string(cairo_surface_status(s)));
        cairo_surface_destroy(s);
        return rc;
    }
    cairo_t *cr = cairo_create(s);
    fill_rect(cr, 0, 0, w, h, 1.0, 1.0, 1.0);
    fn(cr, ctx);
    cairo_status_t cs = cairo_status(cr);
    cairo_destroy(cr);
    if (cs == CAIRO_STATUS_SUCCESS)
        cs = cairo_surface_write_to_png(s, path);
    cairo_surface_destroy(s);
    if (cs != CAIRO_STATUS_SUCCESS)
        return st_fail(st, ST_IO, "%s: cannot write PNG: %s", path, cairo_status_to_string(cs));
    return 0;
}

static int write_svg(DrawFn fn, const void *ctx, int w, int h, const char *path, Status *st)
{
    cairo_surface_t *s = cairo_svg_surface_create(path, w, h);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
        int rc = st_fail(st, ST_IO, "%s: cannot create SVG: %s", path,
                         cairo_status_to_string(cairo_surface_status(s)));
        cairo_surface_destroy(s);
        return rc;
    }
    cairo_t *cr = cairo_create(s);
    fill_rect(cr, 0, 0, w, h, 1.0, 1.0, 1.0);
    fn(cr, ctx);
    cairo_status_t cs = cairo_status(cr);
    cairo_destroy(cr);
    cairo_surface_finish(s);
    if (cs == CAIRO_STATUS_SUCCESS)
        cs = cairo_surface_status(s);
    cairo_surface_destroy(s);
    if (cs != CAIRO_STATUS_SUCCESS)
        return st_fail(st, ST_IO, "%s: cannot write SVG: %s", path, cairo_status_to_string(cs));
    return 0;
}

static int write_both(DrawFn fn, const void *ctx, int w, int h, const char *png,
                      const char *svg, Status *st)
{
    int rc = write_png(fn, ctx, w, h, png, st);
    if (!rc && svg)
        rc = write_svg(fn, ctx, w, h, svg, st);
    return rc;
}

static int check_options(const RenderOptions *o, int n_panels, const char *what, Status *st)
{
    if (o->panel_px < RENDER_PANEL_MIN || o->panel_px > RENDER_PANEL_MAX)
        return st_fail(st, ST_INVALID, "render: panel size %d px outside [%d, %d]", o->panel_px,
                       RENDER_PANEL_MIN, RENDER_PANEL_MAX);
    if (o->label_px < 0 || o->label_px > RENDER_PANEL_MAX)
        return st_fail(st, ST_INVALID, "render: label band %d px outside [0, %d]", o->label_px,
                       RENDER_PANEL_MAX);
    if (n_panels < 1 || n_panels > RENDER_MAX_PANELS)
        return st_fail(st, ST_INVALID, "render: %s has %d panels, expected 1..%d", what,
                       n_panels, RENDER_MAX_PANELS);
    if (!(o->cell_radius > 0.0) || !isfinite(o->cell_radius))
        return st_fail(st, ST_INVALID, "render: cell radius %g is not positive", o->cell_radius);
    return 0;
}

/* ---- development strip ------------------------------------------------- */
static int dev_has_bodies(const RenderDevStrip *s)
{
    for (int j = 0; j < s->n_bodies && j < RENDER_MAX_BODIES; j++)
        if (s->body[j])
            return 1;
    return 0;
}

static int dev_legend(cairo_t *cr, const void *item, const RenderOptions *o, double y, double w,
                      int draw);

/* The top of the strip's legend band. */
static int dev_legend_y(const RenderDevStrip *s, const RenderOptions *o)
{
    return o->label_px + o->panel_px * (dev_has_bodies(s) ? 2 : 1);
}

void render_dev_size(const RenderDevStrip *s, const RenderOptions *o, int *w, int *h)
{
    *w = s->n_frames * o->panel_px;
    *h = dev_legend_y(s, o) + flow_band_px(o, legend_lines(dev_legend, s, o, *w));
}

/* The last frame with step <= step, or -1. */
static int dev_frame_at(const RenderDevStrip *s, int step)
{
    int k = -1;
    for (int i = 0; i < s->n_frames; i++)
        if (s->frames[i].step <= step)
            k = i;
    return k;
}

static double dev_scale(const RenderDevStrip *s, const RenderOptions *o)
{
    double e = 0.0;
    for (int i = 0; i < s->n_frames; i++) {
        Box b = cells_box(&s->frames[i].cells);
        double ei = box_extent(&b, o->cell_radius);
        if (ei > e)
            e = ei;
    }
    for (int j = 0; j < s->n_bodies && j < RENDER_MAX_BODIES; j++) {
        Box b = body_box(s->body[j]);
        double ej = box_extent(&b, o->cell_radius);
        if (ej > e)
            e = ej;
    }
    return scale_for(e, o->cell_radius, o->panel_px);
}

static const RenderBody *dev_body_under(const RenderDevStrip *s, int i)
{
    for (int j = (s->n_bodies < RENDER_MAX_BODIES ? s->n_bodies : RENDER_MAX_BODIES) - 1; j >= 0; j--)
        if (s->body[j] && dev_frame_at(s, s->body_step[j]) == i)
            return s->body[j];
    return NULL;
}

RenderView render_dev_view(const RenderDevStrip *s, const RenderOptions *o, int i, int row)
{
    RenderView v;
    v.scale = dev_scale(s, o);
    v.px = (i + 0.5) * o->panel_px;
    v.py = o->label_px + (row + 0.5) * o->panel_px;
    Box b = {0};
    if (row == 0 && i >= 0 && i < s->n_frames)
        b = cells_box(&s->frames[i].cells);
    else if (row == 1)
        b = body_box(dev_body_under(s, i));
    box_centre(&b, &v);
    return v;
}

/* The strip's legend band at picture row y of a picture w px wide: each
 * stage's cell colour and the steps it covers, a scale bar, what the lower
 * row and the dashed line are. Returns the lines it took (Flow). */
static int dev_legend(cairo_t *cr, const void *item, const RenderOptions *o, double y, double w,
                      int draw)
{
    const RenderDevStrip *s = item;
    if (o->legend_px < 16)
        return 0;
    Flow f = flow_begin(cr, draw, y, w, o);
    double fs = f.fs;
    int two = o->n_stage_ends <= 2; /* the paper's larva and metamorphosis */
    int n = o->n_stage_ends > 0 ? (o->n_stage_ends < 8 ? o->n_stage_ends : 8) : 2;
    for (int k = 0; k < n; k++) {
        int a = k == 0 ? 0 : (o->n_stage_ends > 0 ? o->stage_end[k - 1] : o->larva_steps);
        int b = o->n_stage_ends > 0 ? o->stage_end[k] : (k == 0 ? o->larva_steps : -1);
        char t[96];
        const char *what = !two ? NULL : k == 0 ? "larval stage" : "metamorphosis";
        if (what && b > 0)
            snprintf(t, sizeof t, "%s, steps %d-%d", what, a, b - 1);
        else if (what)
            snprintf(t, sizeof t, "%s, steps %d-", what, a);
        else
            snprintf(t, sizeof t, "stage %d, steps %d-%d", k + 1, a, b - 1);
        double rgb[3];
        render_stage_rgb(k, rgb);
        cairo_text_extents_t e;
        cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
        cairo_set_font_size(cr, fs);
        cairo_text_extents(cr, t, &e);
        if (k > 0)
            f.x += 1.2 * fs;
        double x = flow_box(&f, fs + e.x_advance); /* the swatch and its text on one line */
        if (draw) {
            cairo_new_sub_path(cr);
            cairo_arc(cr, x + 0.3 * fs, f.y - 0.35 * fs, 0.4 * fs, 0.0, RENDER_TAU);
            set_rgb(cr, rgb);
            cairo_fill_preserve(cr);
            cairo_set_source_rgb(cr, 0.1, 0.1, 0.15);
            cairo_set_line_width(cr, 0.5);
            cairo_stroke(cr);
        }
        f.x = x + fs;
        flow_text(&f, t);
    }
    /* a scale bar of 1, 2, 5, 10 ... L, at least 20 px */
    double sc = dev_scale(s, o), L = 2.0 * o->cell_radius, bar = L;
    static const double mult[] = {1, 2, 5, 10, 20, 50};
    for (int i = 0; i < 6 && bar * sc < 20.0; i++)
        bar = mult[i] * L;
    flow_newline(&f);
    double bx = flow_box(&f, bar * sc);
    if (draw) {
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        cairo_set_line_width(cr, 2.0);
        cairo_move_to(cr, bx, f.y - 0.3 * fs), cairo_line_to(cr, bx + bar * sc, f.y - 0.3 * fs);
        cairo_stroke(cr);
    }
    f.x += 0.6 * fs;
    char t[320];
    snprintf(t, sizeof t, "%g L (L = cell diameter). Colour: the stage a cell was born in%s%s", bar / L,
             dev_has_bodies(s) ? "; lower row: the soft body built at the end of the stage "
                                 "(protrusions one cell thick cut), at rest"
                               : "",
             n > 1 ? "; dashed line: the next stage begins" : "");
    flow_text(&f, t);
    return f.lines;
}

static void dev_draw(cairo_t *cr, const void *p)
{
    const DrawCtx *c = p;
    const RenderDevStrip *s = c->item;
    const RenderOptions *o = c->o;
    for (int i = 0; i < s->n_frames; i++) {
        char label[64];
        snprintf(label, sizeof label, "step %d", s->frames[i].step);
        text_centred(cr, label, (i + 0.5) * o->panel_px, 0.5 * o->label_px, 0.55 * o->label_px);
        RenderView v = render_dev_view(s, o, i, 0);
        cairo_save(cr);
        cairo_rectangle(cr, i * o->panel_px, o->label_px, o->panel_px, o->panel_px);
        cairo_clip(cr);
        draw_cells(cr, &s->frames[i].cells, &v, o);
        cairo_restore(cr);
        const RenderBody *b = dev_body_under(s, i);
        if (b) {
            RenderView vb = render_dev_view(s, o, i, 1);
            cairo_save(cr);
            cairo_rectangle(cr, i * o->panel_px, o->label_px + o->panel_px, o->panel_px,
                            o->panel_px);
            cairo_clip(cr);
            draw_body(cr, b, &vb, o);
            cairo_restore(cr);
        }
    }
    /* dashed lines between the stages (the larval stage and metamorphosis) */
    int n_ends = o->n_stage_ends > 0 ? (o->n_stage_ends < 8 ? o->n_stage_ends : 8) : 2;
    for (int e = 0; e + 1 < n_ends; e++) {
        int k = dev_frame_at(s, o->n_stage_ends > 0 ? o->stage_end[e] : o->larva_steps);
        if (k < 0 || k >= s->n_frames - 1)
            continue;
        double x = (k + 1) * o->panel_px;
        double dash[2] = {6.0, 4.0};
        cairo_set_dash(cr, dash, 2, 0.0);
        cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
        cairo_set_line_width(cr, 1.5);
        cairo_move_to(cr, x, 0);
        cairo_line_to(cr, x, dev_legend_y(s, o));
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0.0);
    }
    dev_legend(cr, s, o, dev_legend_y(s, o), c->w, 1);
}

int render_dev_strip(const RenderDevStrip *s, const RenderOptions *o, const char *png_path,
                     const char *svg_path, Status *st)
{
    int rc = check_options(o, s->n_frames, "the development strip", st);
    if (rc)
        return rc;
    int w, h;
    render_dev_size(s, o, &w, &h);
    DrawCtx c = {s, o, w, h};
    return write_both(dev_draw, &c, w, h, png_path, svg_path, st);
}

/* ---- gait snapshots ---------------------------------------------------- */
static int gait_legend(cairo_t *cr, const void *item, const RenderOptions *o, double y, double w,
                       int draw);

void render_gait_size(const RenderGait *g, const RenderOptions *o, int *w, int *h)
{
    *w = g->n_snaps * o->panel_px;
    *h = o->label_px + o->panel_px + flow_band_px(o, legend_lines(gait_legend, g, o, *w));
}

RenderView render_gait_view(const RenderGait *g, const RenderOptions *o, int i)
{
    RenderView v;
    Box all = {0};
    for (int k = 0; k < g->n_snaps; k++) {
        Box b = body_box(&g->snaps[k]);
        if (b.any) {
            box_add(&all, b.x0, b.y0);
            box_add(&all, b.x1, b.y1);
        }
    }
    v.scale = scale_for(box_extent(&all, o->cell_radius), o->cell_radius, o->panel_px);
    v.px = (i + 0.5) * o->panel_px;
    v.py = o->label_px + 0.5 * o->panel_px;
    box_centre(&all, &v);
    if (o->land) /* ground at 90 % of the panel height, the same in every panel */
        v.cy = o->ground_y + 0.4 * o->panel_px / v.scale;
    return v;
}

double render_gait_arrow_px(const RenderGait *g, const RenderOptions *o)
{
    return render_motion_arrow(&g->motion) * render_gait_view(g, o, 0).scale;
}

/* The gait picture's legend band at picture row y of a picture w px wide:
 * the colour bar, the arrow's numbers, the trail's marks, the grid's
 * spacing. Returns the lines it took (Flow). */
static int gait_legend(cairo_t *cr, const void *item, const RenderOptions *o, double y, double w,
                       int draw)
{
    const RenderGait *g = item;
    if (o->legend_px < 16)
        return 0;
    Flow f = flow_begin(cr, draw, y, w, o);
    double fs = f.fs;
    /* the bar: 6 legend heights, at most 240 px and a third of the picture */
    double bw = 6.0 * o->legend_px > 240.0 ? 240.0 : 6.0 * o->legend_px;
    if (bw > w / 3.0)
        bw = w / 3.0;
    double bx = flow_box(&f, bw);
    if (draw)
        draw_colour_bar(cr, bx, f.y - 0.8 * fs, bw, 0.9 * fs, o->strain_full);
    f.x += 0.6 * fs;
    char t[256];
    snprintf(t, sizeof t,
             "a triangle's actuated rest-length change: blue contracted (-%.0f %% and below), "
             "white at rest, red expanded (+%.0f %%)",
             100.0 * o->strain_full, 100.0 * o->strain_full);
    flow_text(&f, t);
    flow_newline(&f);
    const RenderMotion *m = &g->motion;
    double L = 2.0 * o->cell_radius, d = hypot(m->disp_x, m->disp_y) / L;
    double step = grid_step(o, render_gait_view(g, o, 0).scale) / L;
    if (m->period > 0.0 && m->eval_time > 0.0)
        snprintf(t, sizeof t,
                 "arrow: mean centre-of-mass displacement per motion cycle (T = %.2f s), %.2f L; "
                 "the run: %.2f L in %.1f s.  x: centre of mass at the cycle's start, dot: now; "
                 "grid %g L (L = cell diameter)",
                 m->period, render_motion_arrow(m) / L, d, m->eval_time, step);
    else
        snprintf(t, sizeof t,
                 "arrow: centre-of-mass displacement, %.2f L.  x: centre of mass at the first "
                 "snapshot, dot: now; grid %g L (L = cell diameter)",
                 d, step);
    flow_text(&f, t);
    return f.lines;
}

static void gait_draw(cairo_t *cr, const void *p)
{
    const DrawCtx *c = p;
    const RenderGait *g = c->item;
    const RenderOptions *o = c->o;
    double comx[RENDER_MAX_PANELS], comy[RENDER_MAX_PANELS];
    for (int i = 0; i < g->n_snaps; i++)
        if (!body_com(&g->snaps[i], &comx[i], &comy[i]))
            comx[i] = comy[i] = NAN;
    double len = render_gait_arrow_px(g, o);
    for (int i = 0; i < g->n_snaps; i++) {
        double x0 = i * o->panel_px, y0 = o->label_px;
        RenderView v = render_gait_view(g, o, i);
        if (g->times) {
            char label[64];
            snprintf(label, sizeof label, "t = %.2f s", g->times[i]);
            text_centred(cr, label, x0 + 0.5 * o->panel_px, 0.5 * o->label_px,
                         0.55 * o->label_px);
        }
        cairo_save(cr);
        cairo_rectangle(cr, x0, y0, o->panel_px, o->panel_px);
        cairo_clip(cr);
        draw_scene_bg(cr, o, &v, x0, y0, o->panel_px, o->panel_px);
        draw_grid(cr, o, &v, x0, y0, o->panel_px, o->panel_px);
        draw_body(cr, &g->snaps[i], &v, o);
        /* where the centre of mass was at the cycle's start, its path since,
           and the arrow of the mean advance per cycle from that start */
        draw_trail(cr, &v, comx, comy, i + 1, 1);
        if (isfinite(comx[0])) {
            double ax, ay;
            render_view_apply(&v, comx[0], comy[0], &ax, &ay);
            draw_arrow(cr, ax, ay, g->motion.disp_x, g->motion.disp_y, len);
        }
        if (i == 0 && g->title)
            text_left(cr, g->title, x0 + 4, y0 + o->panel_px - 6, 0.07 * o->panel_px);
        cairo_restore(cr);
        /* thin separator between panels */
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_set_line_width(cr, 2.0);
        cairo_move_to(cr, x0, y0);
        cairo_line_to(cr, x0, y0 + o->panel_px);
        cairo_stroke(cr);
    }
    gait_legend(cr, g, o, o->label_px + o->panel_px, c->w, 1);
}

int render_gait(const RenderGait *g, const RenderOptions *o, const char *png_path,
                const char *svg_path, Status *st)
{
    int rc = check_options(o, g->n_snaps, "the gait picture", st);
    if (rc)
        return rc;
    int w, h;
    render_gait_size(g, o, &w, &h);
    DrawCtx c = {g, o, w, h};
    return write_both(gait_draw, &c, w, h, png_path, svg_path, st);
}

/* ---- single frames ----------------------------------------------------- */
typedef struct FrameCtx {
    const RenderFrame *f;
    const RenderOptions *o;
    const RenderView *v;
    int w, h;
} FrameCtx;

static void frame_draw(cairo_t *cr, const void *p)
{
    const FrameCtx *c = p;
    const RenderFrame *f = c->f;
    const RenderOptions *o = c->o;
    draw_scene_bg(cr, o, c->v, 0, 0, c->w, c->h);
    draw_grid(cr, o, c->v, 0, 0, c->w, c->h);
    draw_body(cr, f->body, c->v, o);
    if (f->n_trail > 0)
        draw_trail(cr, c->v, f->trail_x, f->trail_y, f->n_trail, 0);
    double cx, cy;
    if (body_com(f->body, &cx, &cy)) {
        double ax, ay;
        render_view_apply(c->v, cx, cy, &ax, &ay);
        draw_arrow(cr, ax, ay, f->motion.disp_x, f->motion.disp_y,
                   render_motion_arrow(&f->motion) * c->v->scale);
    }
    double fs = c->h >= 150 ? 12.0 : 0.08 * c->h;
    if (f->label)
        text_left_fit(cr, f->label, 8, 1.6 * fs, fs, c->w - 8);
    double L = 2.0 * o->cell_radius;
    char t[160];
    snprintf(t, sizeof t,
             c->w >= 320 ? "arrow: %.2f L per cycle (run: %.2f L in %.1f s); grid %g L"
                         : "%.2f L/cycle (%.2f L in %.1f s), grid %g L",
             render_motion_arrow(&f->motion) / L, hypot(f->motion.disp_x, f->motion.disp_y) / L,
             f->motion.eval_time, grid_step(o, c->v->scale) / L);
    text_left_fit(cr, t, 8, 3.0 * fs, 0.85 * fs, c->w - 8);
    if (c->w >= 320) { /* the colour bar, bottom right */
        double bw = 0.35 * c->w, bx = c->w - bw - 8, by = c->h - 1.4 * fs;
        draw_colour_bar(cr, bx, by, bw, 0.6 * fs, o->strain_full);
        text_left(cr, "contracted", bx, by - 0.3 * fs, 0.75 * fs);
        cairo_text_extents_t e;
        cairo_text_extents(cr, "expanded", &e);
        text_left(cr, "expanded", bx + bw - e.x_advance, by - 0.3 * fs, 0.75 * fs);
    }
}

int render_body_frame(const RenderFrame *f, const RenderOptions *o, const RenderView *v, int w,
                      int h, const char *png_path, Status *st)
{
    if (w < RENDER_PANEL_MIN || h < RENDER_PANEL_MIN || w > RENDER_PANEL_MAX ||
        h > RENDER_PANEL_MAX)
        return st_fail(st, ST_INVALID, "render: frame %dx%d px outside [%d, %d]", w, h,
                       RENDER_PANEL_MIN, RENDER_PANEL_MAX);
    FrameCtx c = {f, o, v, w, h};
    return write_png(frame_draw, &c, w, h, png_path, st);
}
