/* test_silhouette.c — the seed's silhouette features on shapes with known answers:
 * an ellipse's centroid and axis, a star's five tips, a T-posed figure's head, hands
 * and feet, a figure with its arms down, noise beside the person, the contour's own
 * properties, and an empty frame. */
#include <math.h>
#include <stdio.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "kire/render.h"
#include "kire/silhouette.h"

enum { W = 400, H = 400 };

/* Pixels whose centre is inside the polygon (even-odd rule) are set. */
static void fill_polygon(unsigned char *m, const double (*p)[2], int n)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int in = 0;
            for (int i = 0, j = n - 1; i < n; j = i++)
                if ((p[i][1] > y) != (p[j][1] > y) && x < (p[j][0] - p[i][0]) * (y - p[i][1]) / (p[j][1] - p[i][1]) + p[i][0]) in = !in;
            if (in) m[y * W + x] = 1;
        }
}

static void fill_rect(unsigned char *m, int x0, int y0, int x1, int y1)
{
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) m[y * W + x] = 1;
}

static void fill_disc(unsigned char *m, double cx, double cy, double r)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) m[y * W + x] = 1;
}

/* The extremum nearest (x, y), or -1; its distance in *d. */
static int nearest(const kire_sil_features *f, double x, double y, double *d)
{
    int best = -1;
    *d = 1e30;
    for (int e = 0; e < f->n_extrema; e++) {
        double dd = hypot(f->extrema[e].x - x, f->extrema[e].y - y);
        if (dd < *d) *d = dd, best = e;
    }
    return best;
}

static void test_ellipse(void **state)
{
    (void)state;
    unsigned char *m = calloc(W * H, 1);
    const double a = 120, b = 45, th = 30 * M_PI / 180, cx = 210.3, cy = 190.7;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double u = (x - cx) * cos(th) + (y - cy) * sin(th), v = -(x - cx) * sin(th) + (y - cy) * cos(th);
            if (u * u / (a * a) + v * v / (b * b) <= 1) m[y * W + x] = 1;
        }
    kire_sil_features f;
    kire_error err;
    kire_sil_opts o;
    kire_sil_opts_default(&o);
    o.head_weight = 0; /* the distance from the centroid alone */
    assert_int_equal(kire_silhouette_features(m, W, H, &o, NULL, &f, &err), KIRE_OK);
    assert_true(fabs(f.cx - cx) < 0.3 && fabs(f.cy - cy) < 0.3);
    assert_true(fabs(f.axis_angle - th) < 0.5 * M_PI / 180);
    /* A uniform ellipse's standard deviation along a semi-axis is half of it. */
    assert_true(fabs(f.axis_major - a / 2) < 0.5 && fabs(f.axis_minor - b / 2) < 0.5);
    /* Two maxima of the distance: the ends of the long axis. */
    assert_int_equal(f.n_extrema, 2);
    double d;
    assert_true(nearest(&f, cx + a * cos(th), cy + a * sin(th), &d) >= 0 && d < 3);
    assert_true(nearest(&f, cx - a * cos(th), cy - a * sin(th), &d) >= 0 && d < 3);
    kire_sil_features_free(&f);
    /* With the head-top term (the default), the head top (here the end of the short axis nearest the
     * image's up) is a maximum of its own, beside the long axis' ends. */
    assert_int_equal(kire_silhouette_features(m, W, H, NULL, NULL, &f, &err), KIRE_OK);
    assert_int_equal(f.n_extrema, 3);
    assert_true(nearest(&f, cx + b * sin(th), cy - b * cos(th), &d) == f.head && d < 3);
    assert_true(nearest(&f, cx + a * cos(th), cy + a * sin(th), &d) >= 0 && d < 3);
    assert_true(nearest(&f, cx - a * cos(th), cy - a * sin(th), &d) >= 0 && d < 3);
    kire_sil_features_free(&f);
    free(m);
}

static void test_star(void **state)
{
    (void)state;
    unsigned char *m = calloc(W * H, 1);
    double p[10][2];
    for (int i = 0; i < 10; i++) {
        double r = i % 2 ? 55 : 150, t = -M_PI / 2 + i * M_PI / 5;
        p[i][0] = 200 + r * cos(t);
        p[i][1] = 200 + r * sin(t);
    }
    fill_polygon(m, (const double(*)[2])p, 10);
    kire_sil_features f;
    kire_error err;
    assert_int_equal(kire_silhouette_features(m, W, H, NULL, NULL, &f, &err), KIRE_OK);
    assert_int_equal(f.n_extrema, 5);
    for (int i = 0; i < 10; i += 2) {
        double d;
        assert_true(nearest(&f, p[i][0], p[i][1], &d) >= 0);
        if (d >= 4) fail_msg("tip %d: nearest maximum %.1f px away", i / 2, d);
    }
    /* The head is the tip at the top. */
    assert_true(f.head >= 0 && fabs(f.extrema[f.head].y - p[0][1]) < 4);
    kire_sil_features_free(&f);
    free(m);
}

/* A figure: head, neck, torso, arms (out or down), legs apart. */
static void figure(unsigned char *m, int arms_out)
{
    fill_disc(m, 200, 60, 22);                /* head: top at y = 38 */
    fill_rect(m, 193, 80, 207, 95);           /* neck */
    fill_rect(m, 170, 95, 230, 220);          /* torso */
    if (arms_out) {
        fill_rect(m, 70, 100, 170, 114);      /* left arm: hand at x = 70 */
        fill_rect(m, 230, 100, 330, 114);     /* right arm: hand at x = 330 */
    } else {
        fill_rect(m, 148, 95, 252, 110);      /* shoulders */
        fill_rect(m, 148, 100, 162, 230);     /* arms hanging, 7 px from the torso (no enclosed hole) */
        fill_rect(m, 238, 100, 252, 230);
    }
    double leg_l[4][2] = {{172, 215}, {192, 215}, {168, 370}, {146, 370}}, leg_r[4][2] = {{208, 215}, {228, 215}, {254, 370}, {232, 370}};
    fill_polygon(m, (const double(*)[2])leg_l, 4);
    fill_polygon(m, (const double(*)[2])leg_r, 4);
}

static void test_figure_t_pose(void **state)
{
    (void)state;
    unsigned char *m = calloc(W * H, 1);
    figure(m, 1);
    kire_sil_features f;
    kire_error err;
    assert_int_equal(kire_silhouette_features(m, W, H, NULL, NULL, &f, &err), KIRE_OK);
    const double pts[5][2] = {{200, 38}, {70, 107}, {330, 107}, {157, 369}, {243, 369}}; /* head, hands, feet */
    const char *names[5] = {"head", "left hand", "right hand", "left foot", "right foot"};
    for (int i = 0; i < 5; i++) {
        double d;
        int e = nearest(&f, pts[i][0], pts[i][1], &d);
        if (e < 0 || d > 14) fail_msg("%s: nearest maximum %.1f px away (%d maxima)", names[i], d, f.n_extrema);
        if (i == 0) assert_int_equal(e, f.head);
    }
    /* The five stick out most: they are the five most prominent maxima. */
    assert_true(f.n_extrema >= 5);
    for (int e = 0; e < 5; e++) {
        double best = 1e30;
        for (int i = 0; i < 5; i++) best = fmin(best, hypot(f.extrema[e].x - pts[i][0], f.extrema[e].y - pts[i][1]));
        if (best > 14) fail_msg("maximum %d (prominence %.1f) at %.0f,%.0f is none of the five", e, f.extrema[e].prominence, f.extrema[e].x,
                                f.extrema[e].y);
    }
    kire_sil_features_free(&f);
    free(m);
}

static void test_arms_down_and_noise(void **state)
{
    (void)state;
    unsigned char *m = calloc(W * H, 1);
    figure(m, 0);
    fill_disc(m, 360, 40, 6); /* noise: a small blob apart from the person */
    int *work = malloc(2 * (size_t)W * H * sizeof *work);
    kire_sil_features f;
    kire_error err;
    assert_int_equal(kire_silhouette_features(m, W, H, NULL, work, &f, &err), KIRE_OK);
    /* The noise is not the person: the centroid stays on the body's axis, the head at the top. */
    assert_true(fabs(f.cx - 200) < 2);
    assert_true(f.head >= 0 && fabs(f.extrema[f.head].x - 200) < 6 && fabs(f.extrema[f.head].y - 38) < 6);
    assert_true(fabs(fabs(f.axis_angle) - M_PI / 2) < 5 * M_PI / 180); /* standing: the long axis is vertical */
    /* Every boundary pixel of the person is on the contour, and the contour steps one pixel at a time. */
    unsigned char *on = calloc(W * H, 1);
    for (int i = 0; i < f.n_contour; i++) {
        on[f.contour[i][1] * W + f.contour[i][0]] = 1;
        int j = (i + 1) % f.n_contour;
        assert_true(abs(f.contour[i][0] - f.contour[j][0]) <= 1 && abs(f.contour[i][1] - f.contour[j][1]) <= 1);
    }
    int missed = 0;
    for (int y = 1; y < H - 1; y++)
        for (int x = 1; x < W - 1; x++) {
            int i = y * W + x;
            if (!m[i] || hypot(x - 360, y - 40) < 8) continue;
            int edge = !m[i - 1] || !m[i + 1] || !m[i - W] || !m[i + W];
            /* The figure has no hole, so every edge pixel is on the outer boundary. */
            if (edge && !on[i]) missed++;
        }
    assert_int_equal(missed, 0);
    kire_sil_features_free(&f);
    /* Every region kept: the noise pulls the centroid. */
    kire_sil_opts o;
    kire_sil_opts_default(&o);
    o.keep_largest = 0;
    assert_int_equal(kire_silhouette_features(m, W, H, &o, work, &f, &err), KIRE_OK);
    assert_true(f.cx > 200.05);
    kire_sil_features_free(&f);
    free(on);
    free(work);
    free(m);
}

static void test_edge_cases(void **state)
{
    (void)state;
    unsigned char *m = calloc(W * H, 1);
    kire_sil_features f;
    kire_error err;
    assert_int_equal(kire_silhouette_features(m, W, H, NULL, NULL, &f, &err), KIRE_ERR_NO_PERSON);
    assert_non_null(strstr(err.msg, "empty"));
    m[200 * W + 200] = 1; /* one pixel */
    assert_int_equal(kire_silhouette_features(m, W, H, NULL, NULL, &f, &err), KIRE_OK);
    assert_int_equal(f.area, 1);
    assert_int_equal(f.n_contour, 1);
    kire_sil_features_free(&f);
    for (int x = 100; x < 300; x++) m[200 * W + x] = 1; /* a line one pixel wide: the trace ends */
    assert_int_equal(kire_silhouette_features(m, W, H, NULL, NULL, &f, &err), KIRE_OK);
    assert_int_equal(f.n_contour, 2 * 200 - 2);
    kire_sil_features_free(&f);
    fill_rect(m, 0, 0, W - 1, H - 1); /* the whole frame, touching every border */
    assert_int_equal(kire_silhouette_features(m, W, H, NULL, NULL, &f, &err), KIRE_OK);
    assert_int_equal(f.n_contour, 2 * (W - 1) + 2 * (H - 1));
    kire_sil_features_free(&f);
    assert_int_equal(kire_silhouette_features(m, 2, 2, NULL, NULL, &f, &err), KIRE_ERR_ARG);
    free(m);
}

/* Kire's rendered figure (640x480, exact truth), the silhouette from BlazePose's segmentation
 * mask: the head top, hand tips and toe tips within 25 px in 90 % of the frames where each
 * sticks out (issue 16's target). */
static void test_rendered_figure(void **state)
{
    (void)state;
    char dir[] = "/tmp/kire-sil-XXXXXX", video[64], truth[64], cmd[96];
    assert_non_null(mkdtemp(dir));
    snprintf(video, sizeof video, "%s/d.mp4", dir);
    snprintf(truth, sizeof truth, "%s/t.json", dir);
    kire_demo_clip_opts o;
    kire_demo_clip_opts_default(&o);
    o.truth_json = truth;
    kire_error err;
    if (kire_render_demo_clip(video, &o, &err)) fail_msg("%s", err.msg);
    kire_sil_truth_score s;
    if (kire_silhouette_score_clip(video, truth, NULL, 25, &s, &err)) fail_msg("%s", err.msg);
    static const char *const names[5] = {"head top", "left hand", "right hand", "left toe", "right toe"};
    print_message("%d frames with a silhouette\n", s.frames[0]);
    for (int k = 0; k < 2; k++)
        for (int w = 0; w < 5; w++) {
            print_message("%s %-10s within 25 px in %d of %d frames, mean %.1f px\n", k ? "tracked" : "maximum", names[w],
                          s.hit[k][w], s.out[k][w], s.mean_px[k][w]);
            if (s.out[k][w] && s.hit[k][w] < 0.9 * s.out[k][w]) fail_msg("%s: %d of %d", names[w], s.hit[k][w], s.out[k][w]);
        }
    assert_true(s.frames[0] >= 110 && s.out[1][0] == s.frames[1] && s.out[1][1] + s.out[1][2] > 100);
    assert_true(s.out[2][1] == s.out[1][1] && s.out[2][3] == s.out[1][3]); /* BlazePose scored on the same frames */
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    kire_quiet_backend_logs();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ellipse),
        cmocka_unit_test(test_star),
        cmocka_unit_test(test_figure_t_pose),
        cmocka_unit_test(test_arms_down_and_noise),
        cmocka_unit_test(test_edge_cases),
        cmocka_unit_test(test_rendered_figure),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
