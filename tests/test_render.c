/*
 * test_render.c — the built-in demo clip: its ground truth agrees with its
 * pixels (true joints projected with the exported camera land on the
 * figure), and BlazePose tracks the rendered figure (every frame, small 2D
 * error against the true joints, no left/right swap), with one look or two.
 */
#include "test_util.h"

#include "kire/landmarks.h"
#include "kire/motion.h"
#include "kire/json.h"
#include "kire/render.h"
#include "kire/video.h"

static char video[512], truth[512];

static int setup(void **state)
{
    (void)state;
    snprintf(video, sizeof video, "%s/demo.mp4", test_tmpdir());
    snprintf(truth, sizeof truth, "%s/truth.json", test_tmpdir());
    kire_demo_clip_opts o;
    kire_demo_clip_opts_default(&o);
    o.seconds = 2;
    o.truth_json = truth;
    o.overwrite = 1;
    kire_error err;
    if (kire_render_demo_clip(video, &o, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return -1;
    }
    return 0;
}

static void test_truth_lands_on_figure(void **state)
{
    (void)state;
    kire_json *t;
    kire_error err;
    if (kire_json_load(truth, &t, &err)) fail_msg("%s", err.msg);
    const kire_json *cam = kire_json_get(t, "camera"), *frames = kire_json_get(t, "frames");
    double f = kire_json_num(kire_json_get(cam, "f"), 0), cx = kire_json_num(kire_json_get(cam, "cx"), 0),
           cy = kire_json_num(kire_json_get(cam, "cy"), 0);
    const kire_json *pos = kire_json_get(cam, "position"), *R = kire_json_get(cam, "world_to_camera");
    assert_int_equal(frames->n, 60);
    /* The room alone, from the same camera: pixels the figure covers differ from it. */
    kire_camera c;
    kire_demo_camera(640, 480, 0, &c);
    kire_raster room;
    assert_int_equal(kire_raster_init(&room, &c, &err), KIRE_OK);
    kire_render_room(&room);
    kire_video *v;
    assert_int_equal(kire_video_open(video, &v, &err), KIRE_OK);
    int checked = 0, on = 0;
    for (size_t k = 0; k < frames->n; k++) {
        const kire_image *img;
        double tm;
        int got;
        assert_int_equal(kire_video_next(v, &img, &tm, &got, &err), KIRE_OK);
        assert_true(got);
        assert_near(tm, k / 30.0, 1e-3);
        const kire_json *joints = kire_json_get(&frames->child[k], "joints");
        for (size_t j = 0; j < KIRE_J_COUNT; j++) {
            const kire_json *p = kire_json_at(joints, j);
            double w[3], q[3] = {0, 0, 0};
            for (int i = 0; i < 3; i++) w[i] = kire_json_num(kire_json_at(p, (size_t)i), 0) - kire_json_num(kire_json_at(pos, (size_t)i), 0);
            for (int r = 0; r < 3; r++)
                for (int i = 0; i < 3; i++) q[r] += kire_json_num(kire_json_at(kire_json_at(R, (size_t)r), (size_t)i), 0) * w[i];
            int u = (int)(f * q[0] / q[2] + cx), vv = (int)(f * q[1] / q[2] + cy);
            assert_true(u >= 0 && u < 640 && vv >= 0 && vv < 480);
            const uint8_t *a = img->data + (size_t)vv * img->stride + 3 * u, *b = room.img.data + (size_t)vv * room.img.stride + 3 * u;
            int d = abs(a[0] - b[0]) + abs(a[1] - b[1]) + abs(a[2] - b[2]);
            checked++;
            on += d > 30;
        }
    }
    print_message("true joints on the figure: %d of %d\n", on, checked);
    assert_true(on >= checked * 97 / 100); /* joints sit inside the limbs' volumes */
    kire_video_close(v);
    kire_raster_free(&room);
    kire_json_free(t);
}

/* Tracks the demo clip with one look or two (kire_pose_opts.second_look):
 * mean limb-joint error (px) against the truth's pixels, frames whose left
 * shoulder lies nearer the true right one; the landmarks in *lm (freed by the caller). */
static void track_figure(int look, double *err_px, int *swaps_out, kire_landmarks *out)
{
    kire_landmarks lm;
    memset(&lm, 0, sizeof lm);
    kire_track_opts o;
    kire_track_opts_default(&o);
    o.pose.second_look = look;
    kire_track_summary s;
    kire_error err;
    if (kire_track_video(video, &o, &lm, &s, &err)) fail_msg("%s", err.msg);
    assert_int_equal(s.frames, 60);
    assert_int_equal(s.frames_with_person, 60);
    kire_json *t;
    assert_int_equal(kire_json_load(truth, &t, &err), KIRE_OK);
    const kire_json *frames = kire_json_get(t, "frames");
    static const int pairs[12][2] = {{11, KIRE_J_LARM},  {12, KIRE_J_RARM},  {13, KIRE_J_LFOREARM}, {14, KIRE_J_RFOREARM},
                                     {15, KIRE_J_LHAND}, {16, KIRE_J_RHAND}, {23, KIRE_J_LUPLEG},   {24, KIRE_J_RUPLEG},
                                     {25, KIRE_J_LLEG},  {26, KIRE_J_RLEG},  {27, KIRE_J_LFOOT},    {28, KIRE_J_RFOOT}};
    double sum = 0;
    int n = 0, swaps = 0;
    for (int k = 0; k < 60; k++) {
        const kire_json *px = kire_json_get(&frames->child[k], "pixels");
        for (int p = 0; p < 12; p++) {
            const float *l = &lm.image[((size_t)k * KIRE_POSE_N + pairs[p][0]) * 5];
            const kire_json *tp = kire_json_at(px, (size_t)pairs[p][1]);
            double dx = l[0] - kire_json_num(kire_json_at(tp, 0), 0), dy = l[1] - kire_json_num(kire_json_at(tp, 1), 0);
            sum += sqrt(dx * dx + dy * dy);
            n++;
        }
        /* Left shoulder landmark nearer the true left shoulder than the right one. */
        const float *ls = &lm.image[((size_t)k * KIRE_POSE_N + 11) * 5];
        const kire_json *tl = kire_json_at(px, KIRE_J_LARM), *tr = kire_json_at(px, KIRE_J_RARM);
        double dl = fabs(ls[0] - kire_json_num(kire_json_at(tl, 0), 0)), dr = fabs(ls[0] - kire_json_num(kire_json_at(tr, 0), 0));
        swaps += dl > dr;
    }
    *err_px = sum / n, *swaps_out = swaps;
    kire_json_free(t);
    if (out) *out = lm;
    else kire_landmarks_free(&lm);
}

static void test_pose_tracks_rendered_figure(void **state)
{
    (void)state;
    double e;
    int swaps;
    track_figure(KIRE_POSE_LOOK_ONCE, &e, &swaps, NULL);
    print_message("rendered figure: mean limb-joint error %.1f px, %d left/right swaps\n", e, swaps);
    assert_true(e < 15.0);
    assert_int_equal(swaps, 0);
}

/* A second look, on the mirrored crop or the detector's: the same person,
 * labels mirrored back (a wrong mirror would put every left on the right),
 * within 1.5 px of one look on this clean render, and not one look again
 * (the two estimates differ, so their mean moves the points). */
static void test_second_look_agrees(void **state)
{
    (void)state;
    double e1;
    int s1;
    kire_landmarks one, two;
    track_figure(KIRE_POSE_LOOK_ONCE, &e1, &s1, &one);
    for (int look = KIRE_POSE_LOOK_MIRROR; look <= KIRE_POSE_LOOK_DETECTOR; look++) {
        double e, moved = 0;
        int swaps;
        track_figure(look, &e, &swaps, &two);
        for (size_t i = 0; i < (size_t)one.n_frames * KIRE_POSE_N; i++)
            moved += hypot(one.image[i * 5] - two.image[i * 5], one.image[i * 5 + 1] - two.image[i * 5 + 1]);
        moved /= (double)one.n_frames * KIRE_POSE_N;
        print_message("second look %s: mean limb-joint error %.1f px (one look %.1f), %d swaps, points moved %.2f px\n",
                      look == KIRE_POSE_LOOK_MIRROR ? "mirror" : "detector", e, e1, swaps, moved);
        assert_int_equal(swaps, 0);
        assert_true(e < e1 + 1.5);
        assert_true(moved > 0.1);
        kire_landmarks_free(&two);
    }
    kire_landmarks_free(&one);
}

static int teardown(void **state)
{
    (void)state;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", test_tmpdir());
    return system(cmd) ? 0 : 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_truth_lands_on_figure),
        cmocka_unit_test(test_pose_tracks_rendered_figure),
        cmocka_unit_test(test_second_look_agrees),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
