/*
 * test_peer.c — MediaPipe's own expected outputs (the peer's tests), run
 * through Kire's pipeline: pose_squats.mp4 in VIDEO mode with a 33.333 ms
 * step against pose_squats.full.json / pose_squats_3d.full.json, the still
 * image pose.jpg against pose_jpg_expected.json, and its segmentation mask
 * against pose_segmentation.png. Skipped when ../shared/data is absent.
 */
#include "test_util.h"

#include "kire/json.h"
#include "kire/landmarks.h"
#include "kire/video.h"

#define PEER "peer-tests/mediapipe-pose/"

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static kire_landmarks track(const char *path, kire_pose_model_kind model, double step)
{
    kire_landmarks lm;
    memset(&lm, 0, sizeof lm);
    kire_track_opts o;
    kire_track_opts_default(&o);
    o.pose.model = model;
    o.fixed_timestep = step;
    kire_error err;
    kire_track_summary sum;
    if (kire_track_video(path, &o, &lm, &sum, &err)) fail_msg("%s", err.msg);
    return lm;
}

static void test_squats_video(void **state)
{
    (void)state;
    const char *video = shared_path(PEER "pose_squats.mp4");
    const char *e2p = shared_path(PEER "pose_squats.full.json"), *e3p = shared_path(PEER "pose_squats_3d.full.json");
    if (!video || !e2p || !e3p) skip();
    kire_json *e2, *e3;
    kire_error err;
    assert_int_equal(kire_json_load(e2p, &e2, &err), KIRE_OK);
    assert_int_equal(kire_json_load(e3p, &e3, &err), KIRE_OK);
    kire_landmarks lm = track(video, KIRE_POSE_FULL, 0.033333);
    assert_int_equal(lm.n_frames, (int)e2->n);
    size_t n2 = 0, n3 = 0;
    double *d2 = malloc(e2->n * KIRE_POSE_N * 2 * sizeof(double)), *d3 = malloc(e2->n * KIRE_POSE_N * 3 * sizeof(double));
    double max2 = 0, max3 = 0, sum2 = 0;
    for (int f = 0; f < lm.n_frames; f++) {
        assert_true(lm.present[f]);
        for (int k = 0; k < KIRE_POSE_N; k++) {
            const kire_json *p2 = kire_json_at(kire_json_at(e2, (size_t)f), (size_t)k);
            const kire_json *p3 = kire_json_at(kire_json_at(e3, (size_t)f), (size_t)k);
            for (int c = 0; c < 2; c++) {
                double d = fabs(lm.image[((size_t)f * KIRE_POSE_N + k) * 5 + c] - kire_json_num(kire_json_at(p2, (size_t)c), NAN));
                d2[n2++] = d;
                sum2 += d;
                max2 = fmax(max2, d);
            }
            for (int c = 0; c < 3; c++) {
                double d = fabs(lm.world[((size_t)f * KIRE_POSE_N + k) * 3 + c] - kire_json_num(kire_json_at(p3, (size_t)c), NAN));
                d3[n3++] = d;
                max3 = fmax(max3, d);
            }
        }
    }
    qsort(d2, n2, sizeof *d2, cmp_double);
    qsort(d3, n3, sizeof *d3, cmp_double);
    double mean2 = sum2 / n2, p95_2 = d2[(size_t)(0.95 * n2)], p95_3 = d3[(size_t)(0.95 * n3)];
    print_message("pose_squats full: 2D mean %.2f px, p95 %.2f px, max %.2f px; world p95 %.3f m, max %.3f m\n",
                  mean2, p95_2, max2, p95_3, max3);
    /* The peer's own per-coordinate tolerance (tfjs test) in every frame ... */
    assert_true(max2 <= 31.0);
    assert_true(max3 <= 0.24);
    /* ... and the statistics targets. */
    assert_true(mean2 <= 6.0);
    assert_true(p95_2 <= 15.0);
    assert_true(p95_3 <= 0.11);
    /* Image z is in x's pixel scale (normalised z times the width): plausible magnitudes. */
    assert_true(fabs(lm.image[2]) < 720);
    free(d2);
    free(d3);
    kire_landmarks_free(&lm);
    kire_json_free(e2);
    kire_json_free(e3);
}

static void test_still_image(void **state)
{
    (void)state;
    const char *img = shared_path(PEER "pose.jpg"), *exp_path = shared_path(PEER "pose_jpg_expected.json");
    if (!img || !exp_path) skip();
    kire_json *e;
    kire_error err;
    assert_int_equal(kire_json_load(exp_path, &e, &err), KIRE_OK);
    const kire_json *px = kire_json_get(e, "image_landmarks_px"), *wm = kire_json_get(e, "world_landmarks_m");
    static const kire_pose_model_kind models[3] = {KIRE_POSE_LITE, KIRE_POSE_FULL, KIRE_POSE_HEAVY};
    for (int mi = 0; mi < 3; mi++) {
        kire_landmarks lm = track(img, models[mi], 0);
        assert_int_equal(lm.n_frames, 1);
        assert_int_equal(lm.width, 1000);
        assert_int_equal(lm.height, 667);
        assert_true(lm.present[0]);
        double m2 = 0, m3 = 0;
        for (int k = 0; k < KIRE_POSE_N; k++) {
            for (int c = 0; c < 2; c++)
                m2 = fmax(m2, fabs(lm.image[k * 5 + c] - kire_json_num(kire_json_at(kire_json_at(px, (size_t)k), (size_t)c), NAN)));
            for (int c = 0; c < 3; c++)
                m3 = fmax(m3, fabs(lm.world[k * 3 + c] - kire_json_num(kire_json_at(kire_json_at(wm, (size_t)k), (size_t)c), NAN)));
        }
        print_message("pose.jpg %s: max %.2f px, %.3f m\n", kire_pose_model_name(models[mi]), m2, m3);
        /* MediaPipe's Python test: 15 px / 0.2 m for every model; the full model meets
         * the JavaScript test's 11 px / 0.11 m too. */
        assert_true(m2 < 15.0);
        assert_true(m3 < 0.2);
        if (models[mi] == KIRE_POSE_FULL) {
            assert_true(m2 < 11.0);
            assert_true(m3 < 0.11);
        }
        kire_landmarks_free(&lm);
    }
    kire_json_free(e);
}

static void test_segmentation_mask(void **state)
{
    (void)state;
    const char *img = shared_path(PEER "pose.jpg"), *png = shared_path(PEER "pose_segmentation.png");
    if (!img || !png) skip();
    kire_error err;
    kire_video *v, *vm;
    const kire_image *frame, *mframe;
    double t;
    int got;
    assert_int_equal(kire_video_open(img, &v, &err), KIRE_OK);
    assert_int_equal(kire_video_next(v, &frame, &t, &got, &err), KIRE_OK);
    assert_true(got);
    kire_pose_opts po;
    kire_pose_opts_default(&po);
    po.static_image_mode = 1;
    po.enable_segmentation = 1;
    kire_pose *pose;
    if (kire_pose_create(&po, &pose, &err)) fail_msg("%s", err.msg);
    kire_pose_result r;
    assert_int_equal(kire_pose_process(pose, frame, 0, &r, &err), KIRE_OK);
    assert_true(r.present);
    assert_non_null(r.mask);
    assert_int_equal(kire_video_open(png, &vm, &err), KIRE_OK);
    assert_int_equal(kire_video_next(vm, &mframe, &t, &got, &err), KIRE_OK);
    assert_true(got);
    assert_int_equal(mframe->width, frame->width);
    assert_int_equal(mframe->height, frame->height);
    size_t inter = 0, uni = 0;
    for (int y = 0; y < frame->height; y++)
        for (int x = 0; x < frame->width; x++) {
            int a = r.mask[(size_t)y * frame->width + x] > 0.5f;
            /* The expected mask is a palette PNG: person blue, background red. */
            int b = mframe->data[(size_t)y * mframe->stride + 3 * x + 2] > 127;
            inter += (size_t)(a && b);
            uni += (size_t)(a || b);
        }
    double iou = (double)inter / (double)uni;
    print_message("segmentation IoU %.3f\n", iou);
    assert_true(iou >= 0.88); /* MediaPipe test data notes: IoU >= 0.88 (Python test: 0.85) */
    kire_pose_free(pose);
    kire_video_close(v);
    kire_video_close(vm);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_squats_video),
        cmocka_unit_test(test_still_image),
        cmocka_unit_test(test_segmentation_mask),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
