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

#include "tools/render.h"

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

/* "Red" / "blue" / "white" with margins far from the other colours: the
 * drawn colours are (0.9,0.2,0.15)/(0.2,0.4,0.9) for cells and pure
 * red/blue/white for saturated strains; 60/255 of slack absorbs
 * antialiasing and outline bleed at the sampled pixel. */
static int is_red(Px p) { return p.r > 200 && p.g < 90 && p.b < 90; }
static int is_blue(Px p) { return p.b > 200 && p.r < 90 && p.g < 130; }
static int is_white(Px p) { return p.r > 245 && p.g > 245 && p.b > 245; }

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
    RenderDevStrip s = {3, f, &body, &body};
    char png[512], svg[512];
    path_in(png, sizeof png, "dev.png");
    path_in(svg, sizeof svg, "dev.svg");
    Status st;
    st_clear(&st);
    assert_int_equal(render_dev_strip(&s, &o, png, svg, &st), 0);
    int w, h;
    render_dev_size(&s, &o, &w, &h);
    assert_int_equal(w, 3 * 200);      /* three panels of the default 200 px */
    assert_int_equal(h, 24 + 2 * 200); /* label band, cells row, body row */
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
    RenderDevStrip s2 = {3, f, NULL, NULL};
    render_dev_size(&s2, &o, &w, &h);
    assert_int_equal(h, 24 + 200);
}

static void test_render_cell_born_after_600_is_red(void **state)
{
    (void)state;
    RenderOptions o;
    render_options_default(&o);
    RenderDevFrame f[1] = {{900, {2, cx2, cy2, birth2}}};
    RenderDevStrip s = {1, f, NULL, NULL};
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
    assert_true(is_blue(larval));
    assert_true(is_red(adult));
    /* a point a full diameter away from both cells is background */
    render_view_apply(&v, 0.5, 0.9, &px, &py);
    assert_true(is_white(pixel(img, px, py)));
    cairo_surface_destroy(img);

    /* the rule itself: born before larva_steps is larval */
    double rgb[3];
    render_cell_rgb(599, 600, rgb);
    assert_true(rgb[2] > rgb[0]);
    render_cell_rgb(600, 600, rgb);
    assert_true(rgb[0] > rgb[2]);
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
    RenderGait g = {3, snaps, times, 1.0, 0.0, "larva (water)"};
    char png[512], svg[512];
    path_in(png, sizeof png, "gait.png");
    path_in(svg, sizeof svg, "gait.svg");
    Status st;
    st_clear(&st);
    assert_int_equal(render_gait(&g, &o, png, svg, &st), 0);
    int w, h;
    render_gait_size(&g, &o, &w, &h);
    assert_int_equal(w, 3 * 200);
    assert_int_equal(h, 24 + 200);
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
    cairo_surface_destroy(img);

    /* half strain is half way from white */
    double rgb[3];
    render_strain_rgb(0.15, 0.3, rgb);
    assert_true(fabs(rgb[0] - 1.0) < 1e-12 && fabs(rgb[1] - 0.5) < 1e-12); /* exact linear blend */
    render_strain_rgb(-0.15, 0.3, rgb);
    assert_true(fabs(rgb[2] - 1.0) < 1e-12 && fabs(rgb[0] - 0.5) < 1e-12);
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
    RenderGait g = {1, &b, NULL, NAN, 0.0, NULL};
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
    RenderDevStrip s = {1, f, NULL, NULL};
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_render_dev_strip_has_expected_size),
        cmocka_unit_test(test_render_cell_born_after_600_is_red),
        cmocka_unit_test(test_render_gait_colours_expanded_red_contracted_blue_rest_white),
        cmocka_unit_test(test_render_nonfinite_nodes_are_skipped),
        cmocka_unit_test(test_render_unwritable_path_fails_with_one_line),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
