/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_render.c - the pictures have the sizes render.h promises and their
 * colours mean what the paper's captions say. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/bundle.h"
#include "common/ckpt.h"
#include "common/genome.h"
#include "common/genome_file.h"
#include "render/render.h"
#include "render/render_load.h"
#include "common/rng.h"
#include "app/app.h"
#include "render/render_life.h"
#include "worker/evaluate/eval.h"

static char tmpdir[256];

static int setup(void **state)
{
    (void)state;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/mm-test-render-XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    return system(cmd) == 0 ? 0 : -1;
}

static void path_in(char *out, size_t n, const char *name)
{
    snprintf(out, n, "%s/%s", tmpdir, name);
}

static long file_size(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0 ? (long)sb.st_size : -1;
}

/* An RGB pixel of a PNG read back from disk (0..255 each). */
typedef struct Px {
    int r, g, b;
} Px;

static cairo_surface_t *load_png(const char *path, int w, int h)
{
    cairo_surface_t *s = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
    assert_int_equal(cairo_image_surface_get_width(s), w);
    assert_int_equal(cairo_image_surface_get_height(s), h);
    return s;
}

/* A legend band's height as the layout makes it: legend_px for the two
 * lines of a wide picture, one line spacing (0.45 legend_px: 18 px of the
 * default 40) more per line the text needs beyond them. */
static int band_is_lines(int band, int legend_px)
{
    int step = (int)lround(0.45 * legend_px);
    return band >= legend_px && (band - legend_px) % step == 0;
}

/* A picture read back whose width is w and whose height is `above` px of
 * labels and panels plus a legend band (band_is_lines); its band height. */
static int load_png_band(const char *path, int w, int above, int legend_px, cairo_surface_t **out)
{
    cairo_surface_t *s = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
    assert_int_equal(cairo_image_surface_get_width(s), w);
    int band = cairo_image_surface_get_height(s) - above;
    if (!band_is_lines(band, legend_px))
        fail_msg("%s: %d px under the panels, not a legend band of whole lines", path, band);
    *out = s;
    return band;
}

static Px pixel(cairo_surface_t *s, double x, double y)
{
    int ix = (int)floor(x), iy = (int)floor(y);
    assert_true(ix >= 0 && ix < cairo_image_surface_get_width(s));
    assert_true(iy >= 0 && iy < cairo_image_surface_get_height(s));
    cairo_surface_flush(s);
    const unsigned char *d = cairo_image_surface_get_data(s);
    uint32_t v = *(const uint32_t *)(d + iy * cairo_image_surface_get_stride(s) + 4 * ix);
    /* ARGB32, native-endian words; the pictures are opaque, so the
     * premultiplied channels are the colour. */
    Px p = {(int)((v >> 16) & 255), (int)((v >> 8) & 255), (int)(v & 255)};
    return p;
}

/* "Red" / "blue" / "white" (actuation: pure red/blue/white for saturated
 * strains) and "amber" / "green" (cells born in the larval stage,
 * (0.95,0.65,0.10), and in metamorphosis, (0.20,0.62,0.30)), each class
 * far from the others; 40-60/255 of slack absorbs antialiasing and
 * outline bleed at the sampled pixel. "Dark": the arrow, outlines, text. */
static int is_red(Px p) { return p.r > 200 && p.g < 90 && p.b < 90; }
static int is_blue(Px p) { return p.b > 200 && p.r < 90 && p.g < 130; }
static int is_white(Px p) { return p.r > 245 && p.g > 245 && p.b > 245; }
static int is_amber(Px p) { return p.r > 200 && p.g > 120 && p.g < 200 && p.b < 80; }
static int is_green(Px p) { return p.g > 120 && p.r < 100 && p.b < 120; }
static int is_dark(Px p) { return p.r < 60 && p.g < 60 && p.b < 60; }
/* "Ink": anything drawn on white, antialiased edges of text included. */
static int is_ink(Px p) { return p.r < 200 || p.g < 200 || p.b < 200; }

/* Pixels of one colour class inside a rectangle. */
static int count_px(cairo_surface_t *s, int x0, int y0, int w, int h, int (*is)(Px))
{
    int n = 0;
    for (int y = y0; y < y0 + h; y++)
        for (int x = x0; x < x0 + w; x++)
            n += is(pixel(s, x + 0.5, y + 0.5));
    return n;
}

/* Two cells side by side: one from the larval stage, one born at 630. */
static const double cx2[] = {0.0, 1.0};
static const double cy2[] = {0.0, 0.0};
static const int32_t birth2[] = {0, 630};

/* A body of four nodes, two triangles. */
static const double bx[] = {0.0, 2.0, 2.0, 0.0};
static const double by[] = {0.0, 0.0, 2.0, 2.0};
static const int32_t btri[] = {0, 1, 2, 0, 2, 3};
static const int32_t bedge[] = {0, 1, 1, 2, 2, 3, 3, 0};

static void test_render_dev_strip_has_expected_size(void **state)
{
    (void)state;
    RenderOptions o;
    render_options_default(&o);
    RenderDevFrame f[3] = {
        {300, {1, cx2, cy2, birth2}},
        {600, {1, cx2, cy2, birth2}},
        {900, {2, cx2, cy2, birth2}},
    };
    RenderBody body = {4, bx, by, 2, btri, NULL, 4, bedge, NULL};
    RenderDevStrip s = {3, f, 2, {&body, &body}, {600, 900}};
    char png[512], svg[512];
    path_in(png, sizeof png, "dev.png");
    path_in(svg, sizeof svg, "dev.svg");
    Status st;
    st_clear(&st);
    assert_int_equal(render_dev_strip(&s, &o, png, svg, &st), 0);
    int w, h;
    render_dev_size(&s, &o, &w, &h);
    assert_int_equal(w, 3 * 200);      /* three panels of the default 200 px */
    /* label band, cells row, body row, legend (its text in as many lines
       as 600 px need) */
    assert_true(band_is_lines(h - (24 + 2 * 200), 40));
    cairo_surface_t *img = load_png(png, w, h);
    cairo_surface_destroy(img);
    assert_true(file_size(svg) > 200);
    FILE *fp = fopen(svg, "r");
    assert_non_null(fp);
    char head[64] = {0};
    assert_true(fread(head, 1, sizeof head - 1, fp) > 0);
    fclose(fp);
    assert_non_null(strstr(head, "<?xml"));

    /* without bodies there is no body row */
    RenderDevStrip s2 = {3, f, 0, {NULL}, {0}};
    render_dev_size(&s2, &o, &w, &h);
    assert_true(band_is_lines(h - (24 + 200), 40));
    /* a picture wide enough for the legend's two lines has the 40 px band */
    o.panel_px = 800;
    render_dev_size(&s, &o, &w, &h);
    assert_int_equal(h, 24 + 2 * 800 + 40);
    o.panel_px = 200;
    o.legend_px = 0; /* and without a legend, no legend band */
    render_dev_size(&s2, &o, &w, &h);
    assert_int_equal(h, 24 + 200);
}

static void test_render_cell_born_after_600_has_the_metamorphosis_colour(void **state)
{
    (void)state;
    RenderOptions o;
    render_options_default(&o);
    RenderDevFrame f[1] = {{900, {2, cx2, cy2, birth2}}};
    RenderDevStrip s = {1, f, 0, {NULL}, {0}};
    char png[512];
    path_in(png, sizeof png, "cells.png");
    Status st;
    st_clear(&st);
    assert_int_equal(render_dev_strip(&s, &o, png, NULL, &st), 0);
    int w, h;
    render_dev_size(&s, &o, &w, &h);
    cairo_surface_t *img = load_png(png, w, h);
    RenderView v = render_dev_view(&s, &o, 0, 0);
    double px, py;
    render_view_apply(&v, cx2[0], cy2[0], &px, &py);
    Px larval = pixel(img, px, py);
    render_view_apply(&v, cx2[1], cy2[1], &px, &py);
    Px adult = pixel(img, px, py);
    assert_true(is_amber(larval));
    assert_true(is_green(adult));
    /* a point a full diameter away from both cells is background */
    render_view_apply(&v, 0.5, 0.9, &px, &py);
    assert_true(is_white(pixel(img, px, py)));
    /* the legend band (under the one 200 px row) names both colours:
       swatches of each */
    assert_true(count_px(img, 0, 24 + 200, w, h - 224, is_amber) > 0);
    assert_true(count_px(img, 0, 24 + 200, w, h - 224, is_green) > 0);
    cairo_surface_destroy(img);

    /* the rule itself: born before larva_steps is larval */
    double rgb[3];
    render_cell_rgb(599, 600, rgb);
    assert_true(rgb[0] > rgb[1] && rgb[1] > rgb[2]); /* amber */
    render_cell_rgb(600, 600, rgb);
    assert_true(rgb[1] > rgb[0] && rgb[1] > rgb[2]); /* green */
    /* no stage colour is actuation's red or blue */
    for (int k = 0; k < 8; k++) {
        render_stage_rgb(k, rgb);
        Px p = {(int)(255 * rgb[0]), (int)(255 * rgb[1]), (int)(255 * rgb[2])};
        assert_false(is_red(p) || is_blue(p));
    }
}

static void test_render_gait_colours_expanded_red_contracted_blue_rest_white(void **state)
{
    (void)state;
    RenderOptions o;
    render_options_default(&o);
    /* three copies of the body: expanded, contracted, at rest */
    const double strain_exp[] = {0.3, 0.5}, strain_con[] = {-0.3, -1.0}, strain_rest[] = {0, 0};
    RenderBody snaps[3] = {
        {4, bx, by, 2, btri, strain_exp, 4, bedge, NULL},
        {4, bx, by, 2, btri, strain_con, 4, bedge, NULL},
        {4, bx, by, 2, btri, strain_rest, 4, bedge, NULL},
    };
    const double times[] = {0.0, 0.5, 1.0};
    RenderGait g = {3, snaps, times, {1.0, 0.0, 0.0, 0.0}, "larva (water)"};
    char png[512], svg[512];
    path_in(png, sizeof png, "gait.png");
    path_in(svg, sizeof svg, "gait.svg");
    Status st;
    st_clear(&st);
    assert_int_equal(render_gait(&g, &o, png, svg, &st), 0);
    int w, h;
    render_gait_size(&g, &o, &w, &h);
    assert_int_equal(w, 3 * 200);
    assert_true(band_is_lines(h - (24 + 200), 40)); /* labels, panels, legend */
    assert_true(file_size(svg) > 200);
    cairo_surface_t *img = load_png(png, w, h);
    /* centroids of the two triangles of each snapshot */
    const double tcx[2] = {4.0 / 3.0, 2.0 / 3.0}, tcy[2] = {2.0 / 3.0, 4.0 / 3.0};
    for (int t = 0; t < 2; t++) {
        double px, py;
        RenderView v0 = render_gait_view(&g, &o, 0), v1 = render_gait_view(&g, &o, 1),
                   v2 = render_gait_view(&g, &o, 2);
        render_view_apply(&v0, tcx[t], tcy[t], &px, &py);
        assert_true(is_red(pixel(img, px, py)));
        render_view_apply(&v1, tcx[t], tcy[t], &px, &py);
        assert_true(is_blue(pixel(img, px, py)));
        render_view_apply(&v2, tcx[t], tcy[t], &px, &py);
        assert_true(is_white(pixel(img, px, py)));
        /* outside the body is the water background, not white */
        render_view_apply(&v2, -0.3, -0.3, &px, &py);
        assert_false(is_white(pixel(img, px, py)));
    }
    /* the legend's colour bar: blue at its left end, red at its right */
    assert_true(count_px(img, 0, 24 + 200, 60, 40, is_blue) > 0);
    assert_true(count_px(img, 0, 24 + 200, 300, 40, is_red) > 0);
    /* every panel is one world frame: the same point, one panel apart */
    RenderView a = render_gait_view(&g, &o, 0), b = render_gait_view(&g, &o, 2);
    assert_true(a.scale == b.scale && a.cx == b.cx && a.cy == b.cy && b.px - a.px == 400.0);
    cairo_surface_destroy(img);

    /* half strain is half way from white */
    double rgb[3];
    render_strain_rgb(0.15, 0.3, rgb);
    assert_true(fabs(rgb[0] - 1.0) < 1e-12 && fabs(rgb[1] - 0.5) < 1e-12); /* exact linear blend */
    render_strain_rgb(-0.15, 0.3, rgb);
    assert_true(fabs(rgb[2] - 1.0) < 1e-12 && fabs(rgb[0] - 0.5) < 1e-12);
}

/* The arrow is the mean displacement per motion cycle at the panels'
 * scale, drawn from the centre of mass at the cycle's start: its length
 * follows the displacement (the function and the pixels both). */
static void test_render_gait_arrow_length_follows_the_displacement(void **state)
{
    (void)state;
    RenderOptions o;
    render_options_default(&o);
    /* the rule: 3.4 L in 10 s at a 2 s cycle is 0.68 L per cycle */
    RenderMotion m = {3.4, 0.0, 10.0, 2.0};
    assert_true(fabs(render_motion_arrow(&m) - 0.68) < 1e-12); /* a product and a quotient */
    m.disp_x = 2.0 * 3.4;
    assert_true(fabs(render_motion_arrow(&m) - 1.36) < 1e-12);
    m.disp_x = 3.0, m.disp_y = 4.0, m.period = 0.0; /* no cycle: the whole displacement */
    assert_true(fabs(render_motion_arrow(&m) - 5.0) < 1e-12);
    m.disp_x = NAN;
    assert_true(render_motion_arrow(&m) == 0.0);

    /* the pixels: one snapshot of the 2 x 2 square (no outline, at rest),
       centre of mass (1, 1) at the panel centre, arrow to +x */
    const double rest[2] = {0.0, 0.0};
    RenderBody body = {4, bx, by, 2, btri, rest, 0, NULL, NULL};
    const double disp[3] = {1.0, 2.0, 3.0};
    double len[3];
    for (int k = 0; k < 3; k++) {
        RenderGait g = {1, &body, NULL, {disp[k], 0.0, 2.0, 1.0}, NULL};
        len[k] = render_gait_arrow_px(&g, &o);
        RenderView v = render_gait_view(&g, &o, 0);
        assert_true(fabs(len[k] - disp[k] * 0.5 * v.scale) < 1e-9);
        char png[512];
        path_in(png, sizeof png, "arrow.png");
        Status st;
        st_clear(&st);
        assert_int_equal(render_gait(&g, &o, png, NULL, &st), 0);
        int w, h;
        render_gait_size(&g, &o, &w, &h);
        cairo_surface_t *img = load_png(png, w, h);
        double cx, cy;
        render_view_apply(&v, 1.0, 1.0, &cx, &cy);
        /* the rightmost dark pixel on the arrow's row past the centre-of-mass
           marks (a 4 px cross, a 3 px dot) is the arrow's tip: within 3 px
           (antialiasing of the head's point) */
        int tip = -1;
        for (int x = (int)cx + 8; x < w; x++)
            if (is_dark(pixel(img, x + 0.5, cy)))
                tip = x;
        if (!(fabs(tip + 0.5 - (cx + len[k])) <= 3.0))
            fail_msg("displacement %g: arrow tip at %d px, expected %.1f", disp[k], tip, cx + len[k]);
        cairo_surface_destroy(img);
    }
    assert_true(fabs(len[1] - 2.0 * len[0]) < 1e-9 && fabs(len[2] - 3.0 * len[0]) < 1e-9);
}

/* No ink in the rightmost 4 px of a legend band (the layout keeps an 8 px
 * margin; text cut at the picture's edge would be there), and text in it. */
static void assert_legend_inside(cairo_surface_t *img, int top, const char *what, int px)
{
    int w = cairo_image_surface_get_width(img), h = cairo_image_surface_get_height(img);
    int edge = count_px(img, w - 4, top, 4, h - top, is_ink);
    if (edge)
        fail_msg("%s, --panel %d: %d px of legend ink in the right 4 px of its %d px width", what, px,
                 edge, w);
    if (count_px(img, 0, top, w, h - top, is_dark) < 20)
        fail_msg("%s, --panel %d: no legend text", what, px);
}

/* The legend bands' text stays inside the picture at every panel size: a
 * picture narrower than its lines gets more lines (a taller band), never
 * text cut at its right edge (as --panel 120's 720 px gait picture had).
 * At 6 x 60 px the gait legend wraps; at 6 x 400 px its band stays 40 px.
 * A frame (one size for the whole video) draws its text smaller instead. */
static void test_render_legend_text_stays_inside_the_picture(void **state)
{
    (void)state;
    RenderOptions o;
    render_options_default(&o);
    const double strain[] = {0.3, -0.3};
    RenderBody snaps[6];
    for (int i = 0; i < 6; i++)
        snaps[i] = (RenderBody){4, bx, by, 2, btri, strain, 4, bedge, NULL};
    const double times[] = {8.17, 8.72, 9.26, 9.81, 10.35, 10.90};
    RenderGait g = {6, snaps, times, {3.0, 1.0, 10.0, 3.26}, "larva (water)"};
    RenderDevFrame f[8];
    for (int k = 0; k < 8; k++)
        f[k] = (RenderDevFrame){150 * (k + 1), {2, cx2, cy2, birth2}};
    RenderBody body = {4, bx, by, 2, btri, NULL, 4, bedge, NULL};
    RenderDevStrip s = {8, f, 2, {&body, &body}, {600, 1200}};
    const int panels[] = {16, 24, 40, 60, 90, 120, 160, 200, 400};
    char png[512];
    Status st;
    for (size_t i = 0; i < sizeof panels / sizeof panels[0]; i++) {
        int px = panels[i], w, h;
        o.panel_px = px;
        st_clear(&st);
        path_in(png, sizeof png, "fit_gait.png");
        assert_int_equal(render_gait(&g, &o, png, NULL, &st), 0);
        render_gait_size(&g, &o, &w, &h);
        cairo_surface_t *img;
        int band = load_png_band(png, 6 * px, 24 + px, 40, &img);
        assert_int_equal(h, 24 + px + band);
        assert_legend_inside(img, 24 + px, "gait", px);
        if (px == 60)
            assert_true(band > 40);
        if (px == 400)
            assert_int_equal(band, 40);
        cairo_surface_destroy(img);
        path_in(png, sizeof png, "fit_dev.png");
        assert_int_equal(render_dev_strip(&s, &o, png, NULL, &st), 0);
        render_dev_size(&s, &o, &w, &h);
        band = load_png_band(png, 8 * px, 24 + 2 * px, 40, &img);
        assert_int_equal(h, 24 + 2 * px + band);
        assert_legend_inside(img, 24 + 2 * px, "development", px);
        if (px == 60)
            assert_true(band > 40);
        cairo_surface_destroy(img);
    }
    /* frames: the text rows (label, arrow's numbers) end inside the frame */
    const int widths[] = {32, 64, 120, 240, 400};
    for (size_t i = 0; i < sizeof widths / sizeof widths[0]; i++) {
        int w = widths[i], h = 3 * w / 4;
        RenderView v = {0.0, 1.0, 1.0, 0.5 * w, 0.5 * h};
        v.scale = 0.1 * h; /* the body small at the centre, away from the text */
        RenderFrame fr = {&body, {3.0, 1.0, 10.0, 3.26}, 0, NULL, NULL, "larva (water)  t = 10.90 s"};
        path_in(png, sizeof png, "fit_frame.png");
        st_clear(&st);
        assert_int_equal(render_body_frame(&fr, &o, &v, w, h, png, &st), 0);
        cairo_surface_t *img = load_png(png, w, h);
        double fs = h >= 150 ? 12.0 : 0.08 * h;
        int rows = (int)ceil(3.4 * fs);
        int edge = count_px(img, w - 4, 0, 4, rows, is_dark);
        if (edge)
            fail_msg("frame %dx%d: %d px of text in the right 4 px", w, h, edge);
        if (h >= 90) /* 7 px text and up is drawn dark enough to count */
            assert_true(count_px(img, 0, 0, w, rows, is_dark) > 0);
        cairo_surface_destroy(img);
    }
}

static void test_render_nonfinite_nodes_are_skipped(void **state)
{
    (void)state;
    RenderOptions o;
    render_options_default(&o);
    double x[4] = {0.0, 2.0, NAN, 0.0};
    double y[4] = {0.0, 0.0, INFINITY, 2.0};
    const double strain[2] = {0.3, 0.3};
    RenderBody b = {4, x, y, 2, btri, strain, 4, bedge, NULL};
    RenderGait g = {1, &b, NULL, {NAN, 0.0, 10.0, 1.0}, NULL};
    char png[512];
    path_in(png, sizeof png, "nan.png");
    Status st;
    st_clear(&st);
    assert_int_equal(render_gait(&g, &o, png, NULL, &st), 0);
    RenderView v = render_gait_view(&g, &o, 0);
    assert_true(isfinite(v.scale) && v.scale > 0.0);
    assert_true(file_size(png) > 0);
}

static void test_render_unwritable_path_fails_with_one_line(void **state)
{
    (void)state;
    RenderOptions o;
    render_options_default(&o);
    RenderDevFrame f[1] = {{600, {2, cx2, cy2, birth2}}};
    RenderDevStrip s = {1, f, 0, {NULL}, {0}};
    Status st;
    st_clear(&st);
    int rc = render_dev_strip(&s, &o, "/nonexistent-dir/x.png", NULL, &st);
    assert_int_equal(rc, ST_IO);
    assert_non_null(strstr(st.msg, "/nonexistent-dir/x.png"));
    assert_null(strchr(st.msg, '\n'));
    o.panel_px = 3;
    st_clear(&st);
    char png[512];
    path_in(png, sizeof png, "small.png");
    assert_int_equal(render_dev_strip(&s, &o, png, NULL, &st), ST_INVALID);
    assert_int_equal(file_size(png), -1); /* nothing written */
}

/* ---- genome loading from checkpoint tables ------------------------------ */
static void make_genome(Genome *g, int64_t id, double w)
{
    genome_init(g);
    assert_int_equal(genome_make_io(g, 6, 7, 1, ACT_SIGNED_SIGMOID), 0);
    g->id = id;
    assert_true(genome_add_node(g, 13, NODE_HIDDEN, ACT_SIGNED_SIGMOID) >= 0);
    assert_true(genome_add_conn(g, 5, 0, 13, w, 1) >= 0);
    assert_true(genome_add_conn(g, 2, 13, 8, -w, 1) >= 0);
    assert_true(genome_add_conn(g, 9, 1, 10, 0.25, 0) >= 0);
}

static int put(Bundle *b, const char *pre, const char *name, BundleType t, const void *d,
               size_t n)
{
    char full[BUNDLE_NAME_MAX];
    snprintf(full, sizeof full, "%s%s", pre, name);
    return bundle_put(b, full, t, d, n);
}

/* The schema's flat tables of n genomes, into b (kinds as uint8, as the
 * farm may store them, the rest int64 / float64). */
static void put_tables(Bundle *b, const char *pre, const Genome *gs, int n, int corrupt)
{
    int64_t noff[8] = {0}, coff[8] = {0}, gid[8], nid[64], innov[64], cin[64], cout[64];
    uint8_t kind[64], act[64], en[64];
    double w[64], d1[8], d2[8], fit[8];
    int nn = 0, nc = 0;
    for (int i = 0; i < n; i++) {
        for (int k = 0; k < gs[i].n_nodes; k++, nn++) {
            nid[nn] = gs[i].nodes[k].id;
            kind[nn] = gs[i].nodes[k].kind;
            act[nn] = gs[i].nodes[k].act;
        }
        for (int k = 0; k < gs[i].n_conns; k++, nc++) {
            innov[nc] = gs[i].conns[k].innov;
            cin[nc] = gs[i].conns[k].in;
            cout[nc] = gs[i].conns[k].out;
            w[nc] = gs[i].conns[k].weight;
            en[nc] = gs[i].conns[k].enabled;
        }
        noff[i + 1] = nn;
        coff[i + 1] = nc;
        gid[i] = gs[i].id;
        d1[i] = 1.0 + i, d2[i] = 2.0 + i, fit[i] = sqrt(d1[i] * d2[i]);
    }
    if (corrupt)
        noff[1] = noff[n] + 5; /* an offset beyond the node table */
    assert_int_equal(put(b, pre, "node_offset", BUNDLE_I64, noff, (size_t)n + 1), 0);
    assert_int_equal(put(b, pre, "conn_offset", BUNDLE_I64, coff, (size_t)n + 1), 0);
    assert_int_equal(put(b, pre, "genome_id", BUNDLE_I64, gid, (size_t)n), 0);
    assert_int_equal(put(b, pre, "node_id", BUNDLE_I64, nid, (size_t)nn), 0);
    assert_int_equal(put(b, pre, "node_kind", BUNDLE_U8, kind, (size_t)nn), 0);
    assert_int_equal(put(b, pre, "node_act", BUNDLE_U8, act, (size_t)nn), 0);
    assert_int_equal(put(b, pre, "conn_innov", BUNDLE_I64, innov, (size_t)nc), 0);
    assert_int_equal(put(b, pre, "conn_in", BUNDLE_I64, cin, (size_t)nc), 0);
    assert_int_equal(put(b, pre, "conn_out", BUNDLE_I64, cout, (size_t)nc), 0);
    assert_int_equal(put(b, pre, "conn_weight", BUNDLE_F64, w, (size_t)nc), 0);
    assert_int_equal(put(b, pre, "conn_enabled", BUNDLE_U8, en, (size_t)nc), 0);
    assert_int_equal(put(b, pre, "d1", BUNDLE_F64, d1, (size_t)n), 0);
    assert_int_equal(put(b, pre, "d2", BUNDLE_F64, d2, (size_t)n), 0);
    assert_int_equal(put(b, pre, "fitness", BUNDLE_F64, fit, (size_t)n), 0);
    double sd[16]; /* genomes x 2 stages */
    for (int i = 0; i < n; i++)
        sd[2 * i] = d1[i], sd[2 * i + 1] = d2[i];
    char name[BUNDLE_NAME_MAX];
    snprintf(name, sizeof name, "%sstage_distance", pre);
    assert_int_equal(bundle_put_rows(b, name, BUNDLE_F64, sd, (size_t)n, 2), 0);
}

/* Equal genomes print the same genome file (weights as %.17g: exact). */
static char *genome_text(const Genome *g)
{
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    assert_non_null(f);
    Status st;
    assert_int_equal(genome_file_fprint(f, g, "memory", &st), 0);
    assert_int_equal(fclose(f), 0);
    return buf;
}

static void assert_same_genome(const Genome *a, const Genome *b)
{
    char *ta = genome_text(a), *tb = genome_text(b);
    assert_string_equal(ta, tb);
    free(ta);
    free(tb);
}

static void write_ckpt(const char *path, const Genome *g, int corrupt)
{
    Bundle champ, pop, hist;
    bundle_init(&champ), bundle_init(&pop), bundle_init(&hist);
    put_tables(&champ, "", &g[1], 1, corrupt);
    put_tables(&pop, "", g, 2, 0);
    put_tables(&hist, "champion/", &g[2], 1, 0);
    /* config_text lacks the run's --set overrides; config_resolved has them */
    CkptMeta m = {NULL, 0, "00", "[run]\nseed = 3\n", "[run]\nseed = 4\n", "test", 7, "land2water",
                  "land:600, water:600"};
    CkptGroup groups[3] = {{"champion", &champ}, {"population", &pop}, {"history", &hist}};
    Status st;
    st_clear(&st);
    int rc = ckpt_write_file(path, &m, groups, 3, &st);
    if (rc)
        fail_msg("%s", st.msg);
    bundle_free(&champ), bundle_free(&pop), bundle_free(&hist);
}

static void test_render_load_checkpoint_finds_best_and_ids(void **state)
{
    (void)state;
    Genome g[3];
    make_genome(&g[0], 100, 0.5);
    make_genome(&g[1], 101, -1.25);
    make_genome(&g[2], 42, 2.0);
    char path[512];
    path_in(path, sizeof path, "ckpt.h5");
    write_ckpt(path, g, 0);
    RenderInput in;
    Status st;
    st_clear(&st);
    assert_int_equal(render_load_checkpoint(path, "best", &in, &st), 0);
    assert_same_genome(&in.genome, &g[1]);
    assert_string_equal(in.where, "/champion");
    assert_string_equal(in.scenario, "land2water");
    assert_string_equal(in.config_text, "[run]\nseed = 4\n"); /* the resolved config */
    assert_int_equal(in.generation, 7);
    assert_true(in.have_scores && in.d1 == 1.0 && in.d2 == 2.0);
    assert_string_equal(in.stages, "land:600, water:600");
    assert_int_equal(in.n_stages, 2);
    assert_true(in.stage_distance[0] == 1.0 && in.stage_distance[1] == 2.0);
    render_input_free(&in);

    assert_int_equal(render_load_checkpoint(path, "100", &in, &st), 0);
    assert_same_genome(&in.genome, &g[0]);
    assert_string_equal(in.where, "/population");
    render_input_free(&in);
    assert_int_equal(render_load_checkpoint(path, "42", &in, &st), 0);
    assert_same_genome(&in.genome, &g[2]);
    assert_string_equal(in.where, "/history/champion");
    render_input_free(&in);

    st_clear(&st);
    assert_int_equal(render_load_checkpoint(path, "999", &in, &st), ST_INVALID);
    assert_non_null(strstr(st.msg, "genome 999 is in neither"));
    assert_int_equal(in.genome.n_nodes, 0);
    st_clear(&st);
    assert_int_equal(render_load_checkpoint(path, "12x", &in, &st), ST_USAGE);
    assert_non_null(strstr(st.msg, "--genome 12x"));

    path_in(path, sizeof path, "bad.h5");
    write_ckpt(path, g, 1);
    st_clear(&st);
    assert_int_equal(render_load_checkpoint(path, "best", &in, &st), ST_FORMAT);
    assert_non_null(strstr(st.msg, "/champion"));
    st_clear(&st);
    path_in(path, sizeof path, "missing.h5");
    assert_int_not_equal(render_load_checkpoint(path, "best", &in, &st), 0);
    assert_non_null(strstr(st.msg, "missing.h5"));
    for (int i = 0; i < 3; i++)
        genome_free(&g[i]);
}

/* ---- the whole life of a fixed genome ---------------------------------- */
/* Fully connected 6 -> 7, weights uniform(-2, 2) from the test stream of
 * `seed`. Seed 12 grows 56 larval cells and adds 52 during metamorphosis
 * under the default config (checked below, not assumed). */
static void fixed_genome(Genome *g, uint64_t seed)
{
    Rng r;
    rng_stream(&r, seed, 0, 0, RNG_PURPOSE_TEST);
    genome_init(g);
    assert_int_equal(genome_make_io(g, 6, 7, 1, ACT_SIGNED_SIGMOID), 0);
    g->id = (int64_t)seed;
    int64_t innov = 0;
    for (int i = 0; i < 6; i++)
        for (int o = 0; o < 7; o++)
            assert_true(genome_add_conn(g, innov++, i, 6 + o, rng_range(&r, -2.0, 2.0), 1) >= 0);
}


/* One render of a known genome checked against the evaluator's own run,
 * property by property (distances, cells, the files and their pixels); 87
 * lines because the checks share that one expensive render. */
static void test_render_life_draws_the_evaluated_individual(void **state)
{
    (void)state;
    AppConfig app;
    Status st;
    st_clear(&st);
    assert_int_equal(app_config_defaults(&app, &st), 0);
    Genome g;
    fixed_genome(&g, 12);

    /* what the evaluator says about this genome */
    EvalSetup *es = eval_setup_create(&app.dev, &app.sim, &app.body, &app.eval, 1, &st);
    assert_non_null(es);
    EvalResult er;
    assert_int_equal(eval_genome(es, &g, 0, &er, &st), 0);
    eval_setup_destroy(es);
    if (er.flags || er.cells_added < 1 || er.masses_larva < 3 || er.masses_adult < 3)
        fail_msg("fixed genome 12 no longer develops two valid bodies with cells added in "
                 "metamorphosis under the default config (flags %x, added %d): pick another seed",
                 er.flags, er.cells_added);

    RenderJob job;
    render_job_default(&job);
    path_in(job.out_dir, sizeof job.out_dir, "life");
    assert_int_equal(mkdir(job.out_dir, 0777), 0);
    job.panel_px = 120;
    job.max_frames = 4;
    job.video = 0;
    RenderSummary *sum = calloc(1, sizeof *sum);
    assert_non_null(sum);
    RenderLifeParams lp = {&app.dev, &app.body, &app.sim, &app.eval, app.run.seed};
    int rc = render_life(&lp, &g, &job, sum, &st);
    if (rc)
        fail_msg("%s", st.msg);

    /* the pictures show the evaluated individual: same distances, bit for bit */
    if (sum->stage[0].distance != er.d1 || sum->stage[1].distance != er.d2)
        fail_msg("render d1 %.17g d2 %.17g, eval d1 %.17g d2 %.17g", sum->stage[0].distance,
                 sum->stage[1].distance, er.d1, er.d2);
    assert_true(sum->stage[0].distance == er.d1);
    assert_true(sum->stage[1].distance == er.d2);
    /* the recorded run (the pictures) is the same trajectory up to
       round-off of chunked stepping: 1e-9 relative is 1000x the measured
       difference (~1e-12) and far below anything visible */
    for (int k = 0; k < 2; k++) {
        double d = sum->stage[k].run_distance, dr = sum->stage[k].rec_distance;
        if (!(fabs(d - dr) <= 1e-9 * (1.0 + fabs(d))))
            fail_msg("stage %d: recorded run distance %.17g, unrecorded %.17g", k, dr, d);
    }
    assert_int_equal(sum->stage[0].cells, er.cells_larva);
    assert_int_equal(sum->stage[1].cells, er.cells_adult);
    assert_int_equal(sum->cells_created, er.cells_created);

    char p[4200];
    /* development strip: 8 panels (steps 150 .. 1200), cells row + body row
       + legend */
    snprintf(p, sizeof p, "%s/development.png", job.out_dir);
    cairo_surface_t *dev;
    int band = load_png_band(p, 8 * 120, 24 + 2 * 120, 40, &dev);
    /* step 150 is larval: amber cells, no green at all; step 1200 has the
       cells added after step 600, drawn green */
    assert_int_equal(count_px(dev, 0, 24, 120, 120, is_green), 0);
    assert_true(count_px(dev, 0, 24, 120, 120, is_amber) > 20);
    assert_true(count_px(dev, 7 * 120, 24, 120, 120, is_green) > 20);
    /* red and blue mean actuation: none anywhere in the strip */
    assert_int_equal(count_px(dev, 0, 0, 8 * 120, 24 + 2 * 120 + band, is_red), 0);
    assert_int_equal(count_px(dev, 0, 0, 8 * 120, 24 + 2 * 120 + band, is_blue), 0);
    cairo_surface_destroy(dev);
    snprintf(p, sizeof p, "%s/development.svg", job.out_dir);
    assert_true(file_size(p) > 1000);
    const char *names[2] = {"larva", "adult"};
    for (int k = 0; k < 2; k++) {
        snprintf(p, sizeof p, "%s/%s_gait.png", job.out_dir, names[k]);
        cairo_surface_t *gs;
        load_png_band(p, 6 * 120, 24 + 120, 40, &gs);
        /* an actuated body shows expanded and contracted regions */
        assert_true(count_px(gs, 0, 24, 6 * 120, 120, is_red) > 0);
        assert_true(count_px(gs, 0, 24, 6 * 120, 120, is_blue) > 0);
        cairo_surface_destroy(gs);
        snprintf(p, sizeof p, "%s/%s_gait.svg", job.out_dir, names[k]);
        assert_true(file_size(p) > 1000);
        assert_true(sum->stage[k].frames >= 1 && sum->stage[k].frames <= 4);
        snprintf(p, sizeof p, "%s/frames/%s_%04d.png", job.out_dir, names[k],
                 sum->stage[k].frames - 1);
        cairo_surface_destroy(load_png(p, 240, 180));
        snprintf(p, sizeof p, "%s/frames/%s_%04d.png", job.out_dir, names[k],
                 sum->stage[k].frames);
        assert_int_equal(file_size(p), -1); /* no more than counted */
    }
    free(sum);
    genome_free(&g);
    app_config_release(&app);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_render_dev_strip_has_expected_size),
        cmocka_unit_test(test_render_cell_born_after_600_has_the_metamorphosis_colour),
        cmocka_unit_test(test_render_gait_colours_expanded_red_contracted_blue_rest_white),
        cmocka_unit_test(test_render_gait_arrow_length_follows_the_displacement),
        cmocka_unit_test(test_render_legend_text_stays_inside_the_picture),
        cmocka_unit_test(test_render_nonfinite_nodes_are_skipped),
        cmocka_unit_test(test_render_unwritable_path_fails_with_one_line),
        cmocka_unit_test(test_render_load_checkpoint_finds_best_and_ids),
        cmocka_unit_test(test_render_life_draws_the_evaluated_individual),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
