/*
 * test_pose.c — the BlazePose stages with known answers: anchors, weighted
 * NMS, ROI geometry, the one-euro filter, the OpenCV-compatible warp, two
 * looks made one.
 */
#include "test_util.h"

#include "kire/image.h"
#include "../src/pose/pose_internal.h"

static void test_anchors(void **state)
{
    (void)state;
    static float a[POSE_ANCHORS][2];
    pose_anchors(a);
    /* First cell of the stride-8 grid, twice. */
    assert_near(a[0][0], 0.5 / 28, 1e-7);
    assert_near(a[1][0], 0.5 / 28, 1e-7);
    assert_near(a[2][0], 1.5 / 28, 1e-7);
    /* Last anchor of the 28x28 grid, first of the 14x14 grid. */
    assert_near(a[1567][0], 27.5 / 28, 1e-6);
    assert_near(a[1567][1], 27.5 / 28, 1e-6);
    assert_near(a[1568][0], 0.5 / 14, 1e-7);
    /* 6 anchors per cell in the 7x7 grid; the very last is the bottom-right cell. */
    assert_near(a[1960][0], 0.5 / 7, 1e-7);
    assert_near(a[1965][0], 0.5 / 7, 1e-7);
    assert_near(a[1966][0], 1.5 / 7, 1e-7);
    assert_near(a[2253][0], 6.5 / 7, 1e-6);
    assert_near(a[2253][1], 6.5 / 7, 1e-6);
}

static void put(float *boxes, float *scores, int i, float xc, float yc, float w, float kx, float logit,
                const float anchors[POSE_ANCHORS][2])
{
    float *r = boxes + (size_t)i * 12;
    r[0] = (xc - anchors[i][0]) * 224;
    r[1] = (yc - anchors[i][1]) * 224;
    r[2] = w * 224;
    r[3] = w * 224;
    for (int k = 0; k < 4; k++) {
        r[4 + 2 * k] = (kx - anchors[i][0]) * 224;
        r[5 + 2 * k] = (yc - anchors[i][1]) * 224;
    }
    scores[i] = logit;
}

static void test_weighted_nms(void **state)
{
    (void)state;
    static float anchors[POSE_ANCHORS][2];
    pose_anchors(anchors);
    float *boxes = calloc(POSE_ANCHORS * 12, sizeof(float)), *scores = malloc(POSE_ANCHORS * sizeof(float));
    for (int i = 0; i < POSE_ANCHORS; i++) scores[i] = -50;
    /* Two overlapping boxes (IoU > 0.3) with scores sigmoid(2) and sigmoid(0) = 0.5,
     * and a separate, weaker box far away. */
    put(boxes, scores, 100, 0.40f, 0.40f, 0.2f, 0.30f, 2.0f, anchors);
    put(boxes, scores, 101, 0.42f, 0.40f, 0.2f, 0.50f, 0.0f, anchors);
    put(boxes, scores, 2000, 0.85f, 0.85f, 0.1f, 0.85f, 1.0f, anchors);
    pose_detection d;
    assert_int_equal(pose_decode_detection(boxes, scores, anchors, 0.5f, 0.3f, &d), 1);
    double s1 = 1 / (1 + exp(-2.0)), s2 = 0.5;
    assert_near(d.score, s1, 1e-6); /* the top score, not averaged */
    assert_near(d.kp[0][0], (s1 * 0.30 + s2 * 0.50) / (s1 + s2), 1e-5);
    assert_near(d.xmin, (s1 * 0.30 + s2 * 0.32) / (s1 + s2), 1e-5);
    /* Below the threshold: nothing. */
    assert_int_equal(pose_decode_detection(boxes, scores, anchors, 0.95f, 0.3f, &d), 0);
    free(boxes);
    free(scores);
}

static void test_roi_geometry(void **state)
{
    (void)state;
    /* Scale point straight above the hips: upright, rotation 0, side 2.5 x distance. */
    kire_rect r = pose_roi_from_points(100, 200, 100, 150, 1.25f);
    assert_near(r.angle, 0, 1e-6);
    assert_near(r.w, 125, 1e-4);
    assert_near(r.cx, 100, 0);
    /* Scale point to the right: rotation +90 degrees (image-right becomes up). */
    r = pose_roi_from_points(100, 200, 150, 200, 1.0f);
    assert_near(r.angle, M_PI / 2, 1e-6);
    /* Below: +-180 degrees, normalised into [-pi, pi). */
    r = pose_roi_from_points(100, 200, 100, 250, 1.0f);
    assert_near(fabs(r.angle), M_PI, 1e-6);
    assert_true(r.angle < M_PI);
    /* Aspect padding of a wide rect to square. */
    kire_rect wide = {50, 50, 200, 100, 0};
    float pad[4];
    pose_pad_roi(&wide, pad);
    assert_near(wide.h, 200, 1e-4);
    assert_near(pad[1], 0.25, 1e-6);
    assert_near(pad[0], 0, 0);
}

static void test_one_euro(void **state)
{
    (void)state;
    pose_one_euro f;
    pose_one_euro_init(&f, 0.05, 80.0, 1.0);
    /* First sample passes through. */
    assert_near(pose_one_euro_apply(&f, 1.0, 0.01, 10.0), 10.0, 1e-6);
    /* A constant signal stays put. */
    for (int i = 1; i < 10; i++) assert_near(pose_one_euro_apply(&f, 1.0 + i / 30.0, 0.01, 10.0), 10.0, 1e-5);
    /* A step: with derivative 0 at first the cutoff is min_cutoff + beta*|ed|;
     * output lies strictly between old and new value. */
    double y = pose_one_euro_apply(&f, 1.0 + 10 / 30.0, 0.01, 20.0);
    assert_true(y > 10.0 && y < 20.0);
    /* Hand computation of that step: dv = 10*0.01*30 = 3; alpha_d(1 Hz at 30 Hz) = 1/(1+30/(2pi));
     * ed = alpha_d*3; cutoff = 0.05 + 80*ed; alpha = 1/(1+30/(2pi*cutoff)). */
    double ad = 1.0 / (1.0 + 30.0 / (2 * M_PI * 1.0));
    double ed = ad * 3.0, cutoff = 0.05 + 80.0 * ed, a = 1.0 / (1.0 + 30.0 / (2 * M_PI * cutoff));
    assert_near(y, a * 20.0 + (1 - a) * 10.0, 1e-3);
    /* A repeated timestamp returns the input unchanged. */
    assert_near(pose_one_euro_apply(&f, 1.0 + 10 / 30.0, 0.01, 99.0), 99.0, 0);
}

static void test_warp_matches_opencv_rules(void **state)
{
    (void)state;
    kire_image img;
    assert_int_equal(kire_image_alloc(&img, 4, 3, NULL), KIRE_OK);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 4; c++)
            for (int ch = 0; ch < 3; ch++) img.data[r * img.stride + 3 * c + ch] = (uint8_t)(10 * c + 50 * r + ch);
    uint8_t out[4 * 3 * 3];
    /* Identity map reproduces the image. */
    double id[6] = {1, 0, 0, 0, 1, 0};
    kire_warp_affine_rgb(&img, id, 4, 3, KIRE_BORDER_ZERO, out);
    assert_memory_equal(out, img.data, sizeof out);
    /* Half-pixel shift in x: (10c + 10(c+1))/2 = 10c + 5, rounded half up (fixed point). */
    double half[6] = {1, 0, 0.5, 0, 1, 0};
    kire_warp_affine_rgb(&img, half, 3, 1, KIRE_BORDER_ZERO, out);
    assert_int_equal(out[0], 5);
    assert_int_equal(out[3], 15);
    /* Outside the image: zero border is black, replicate copies the edge. */
    double shift[6] = {1, 0, -2, 0, 1, 0};
    kire_warp_affine_rgb(&img, shift, 1, 1, KIRE_BORDER_ZERO, out);
    assert_int_equal(out[0], 0);
    kire_warp_affine_rgb(&img, shift, 1, 1, KIRE_BORDER_REPLICATE, out);
    assert_int_equal(out[0], 0 + 0);
    assert_int_equal(out[1], 1);
    double far[6] = {1, 0, 10, 0, 1, 1};
    kire_warp_affine_rgb(&img, far, 1, 1, KIRE_BORDER_REPLICATE, out);
    assert_int_equal(out[0], 30 + 50);
    /* Rotation by 90 degrees clockwise through kire_image_rotate. */
    kire_image rot;
    assert_int_equal(kire_image_rotate(&img, 90, &rot, NULL), KIRE_OK);
    assert_int_equal(rot.width, 3);
    assert_int_equal(rot.height, 4);
    /* Top-left of the rotated image is the bottom-left of the source. */
    assert_int_equal(rot.data[0], img.data[2 * img.stride]);
    kire_image_free(&rot);
    kire_image_free(&img);
}

/* A look of a standing person in a 640x640 frame: shoulders 0.3, hips 0.6 of
 * the height (a torso of 192 px), every other point somewhere of its own. */
static void make_look(pose_look *l)
{
    memset(l, 0, sizeof *l);
    for (int k = 0; k < POSE_LM_ALL; k++) {
        l->lm[k][0] = 0.3f + 0.01f * (float)k, l->lm[k][1] = 0.2f + 0.015f * (float)k, l->lm[k][2] = 0.001f * (float)k;
        l->lm[k][3] = l->lm[k][4] = 0.9f;
        if (k < KIRE_POSE_N) l->world[k][0] = 0.02f * (float)k, l->world[k][1] = -0.03f * (float)k, l->world[k][2] = 0.01f;
    }
    const float torso[4][2] = {{0.55f, 0.3f}, {0.45f, 0.3f}, {0.53f, 0.6f}, {0.47f, 0.6f}}; /* 11, 12, 23, 24 */
    const int id[4] = {11, 12, 23, 24};
    for (int t = 0; t < 4; t++) l->lm[id[t]][0] = torso[t][0], l->lm[id[t]][1] = torso[t][1];
}

/* Whether two looks hold the same values (within float rounding). */
static int same_look(const pose_look *a, const pose_look *b)
{
    const float *x = &a->lm[0][0], *y = &b->lm[0][0];
    for (size_t i = 0; i < sizeof *a / sizeof(float); i++)
        if (fabsf(x[i] - y[i]) > 1e-7f) return 0;
    return 1;
}

static void shift_look(pose_look *l, float dx)
{
    for (int k = 0; k < POSE_LM_ALL; k++) l->lm[k][0] += dx;
}

/* The second look: mirrored labels turned back before averaging, half
 * weight where the torsos agree, less as they part, none for another person. */
static void test_second_look_combined(void **state)
{
    (void)state;
    pose_look a, b, ref;
    make_look(&ref);
    /* The same look: nothing moves. */
    a = ref, b = ref;
    pose_combine_looks(&a, &b, 640, 640);
    assert_true(same_look(&a, &ref));
    /* Every label the other way round (the body read facing the other way), the left knee 10 px
     * further right: turned back, then averaged at half weight (the left knee moves 5 px). */
    a = ref;
    for (int k = 0; k < POSE_LM_ALL; k++) {
        int m = pose_mirror_of(k);
        memcpy(b.lm[m], ref.lm[k], sizeof b.lm[m]);
        if (k < KIRE_POSE_N) memcpy(b.world[m], ref.world[k], sizeof b.world[m]);
    }
    b.lm[pose_mirror_of(25)][0] += 10.0f / 640;
    b.lm[pose_mirror_of(25)][3] = 0.5f;
    pose_combine_looks(&a, &b, 640, 640);
    assert_float_equal(a.lm[25][0], ref.lm[25][0] + 5.0f / 640, 1e-6);
    assert_float_equal(a.lm[25][3], 0.5f, 1e-6); /* visibility: the lower */
    assert_float_equal(a.lm[26][0], ref.lm[26][0], 1e-6);
    assert_float_equal(a.world[15][0], ref.world[15][0], 1e-6);
    /* Another person 0.6 torso lengths away: ignored. */
    a = ref, b = ref;
    shift_look(&b, 0.6f * 0.3f);
    pose_combine_looks(&a, &b, 640, 640);
    assert_true(same_look(&a, &ref));
    /* Halfway between agreeing (0.15 torso lengths) and apart (0.4): a quarter weight. */
    a = ref, b = ref;
    shift_look(&b, 0.275f * 0.3f);
    pose_combine_looks(&a, &b, 640, 640);
    assert_float_equal(a.lm[0][0], ref.lm[0][0] + 0.25f * 0.275f * 0.3f, 1e-5);
    /* The mirror of a mirror is itself; left eye <-> right eye, left hip <-> right hip, nose alone. */
    for (int k = 0; k < POSE_LM_ALL; k++) assert_int_equal(pose_mirror_of(pose_mirror_of(k)), k);
    assert_int_equal(pose_mirror_of(2), 5);
    assert_int_equal(pose_mirror_of(23), 24);
    assert_int_equal(pose_mirror_of(0), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_anchors),
        cmocka_unit_test(test_weighted_nms),
        cmocka_unit_test(test_roi_geometry),
        cmocka_unit_test(test_one_euro),
        cmocka_unit_test(test_warp_matches_opencv_rules),
        cmocka_unit_test(test_second_look_combined),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
