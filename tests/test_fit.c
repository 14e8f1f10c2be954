/*
 * test_fit.c — the skeleton fit on landmarks made from a known motion
 * (joint positions recovered, bone lengths exactly constant, the BVH's
 * forward kinematics reproducing the fitted joints, continuous Euler
 * channels, root travel from the perspective fit), and `kire convert` on
 * the shared clips.
 */
#include "test_util.h"

#include "kire/bvh.h"
#include "kire/convert.h"
#include "kire/fit.h"

/* A person 3 m in front of a 640x480 camera (f = 554 px), walking to the right
 * at 0.5 m/s, waving the left arm and bending the right knee. Landmarks are
 * made from simple body geometry, in BlazePose's conventions. */
static void make_landmarks(kire_landmarks *lm, int n)
{
    memset(lm, 0, sizeof *lm);
    lm->width = 640;
    lm->height = 480;
    lm->fps = 30;
    const double f = 320 / tan(30 * M_PI / 180), cx = 320, cy = 240;
    for (int i = 0; i < n; i++) {
        double t = i / 30.0;
        kire_pose_result r;
        memset(&r, 0, sizeof r);
        r.present = 1;
        /* Kire axes (X right, Y up, Z toward camera), hip-centred. */
        double P[KIRE_POSE_N][3] = {{0}};
#define SETP(k, x, y, z) (P[k][0] = (x), P[k][1] = (y), P[k][2] = (z))
        double wave = 0.8 * sin(2 * M_PI * 0.7 * t); /* left arm raised and lowered */
        double knee = 0.6 * (0.5 - 0.5 * cos(2 * M_PI * 0.5 * t));
        SETP(23, 0.1, 0, 0);
        SETP(24, -0.1, 0, 0);
        SETP(11, 0.18, 0.5, 0);
        SETP(12, -0.18, 0.5, 0);
        /* left arm: from the shoulder out and up by 'wave' radians, elbow bent 40 degrees forward */
        double ua = 0.28, fa = 0.25;
        double ex = 0.18 + ua * cos(wave), ey = 0.5 + ua * sin(wave);
        SETP(13, ex, ey, 0);
        double wx = ex + fa * cos(wave) * cos(0.7), wy = ey + fa * sin(wave) * cos(0.7), wz = fa * sin(0.7);
        SETP(15, wx, wy, wz);
        SETP(17, wx + 0.07 * cos(wave), wy + 0.07 * sin(wave), wz - 0.03);
        SETP(19, wx + 0.08 * cos(wave), wy + 0.08 * sin(wave), wz + 0.03);
        SETP(21, wx + 0.03, wy, wz + 0.04);
        /* right arm hanging */
        SETP(14, -0.2, 0.22, 0.02);
        SETP(16, -0.21, -0.03, 0.08);
        SETP(18, -0.21, -0.1, 0.06);
        SETP(20, -0.21, -0.1, 0.1);
        SETP(22, -0.2, -0.07, 0.11);
        /* legs: the right knee bends forward by 'knee' radians, the shin folds back */
        SETP(25, 0.1, -0.42, 0.01);
        SETP(27, 0.1, -0.82, -0.02);
        SETP(29, 0.1, -0.87, -0.07);
        SETP(31, 0.1, -0.9, 0.12);
        double kx = -0.1, ky = -0.42 * cos(knee), kz = 0.42 * sin(knee);
        SETP(26, kx, ky, kz);
        double ax = -0.1, ay = ky - 0.40 * cos(knee * 0.5), az = kz - 0.40 * sin(knee * 0.5);
        SETP(28, ax, ay, az);
        SETP(30, ax, ay - 0.05, az - 0.05);
        SETP(32, ax, ay - 0.08, az + 0.14);
        /* head */
        SETP(7, 0.07, 0.68, -0.03);
        SETP(8, -0.07, 0.68, -0.03);
        SETP(0, 0, 0.66, 0.09);
        for (int k = 1; k <= 6; k++) SETP(k, (k <= 3 ? 0.03 : -0.03) * (1 + (k % 3)) / 2.0, 0.7, 0.07);
        SETP(9, 0.03, 0.62, 0.08);
        SETP(10, -0.03, 0.62, 0.08);
#undef SETP
        double hip_cam[3] = {-0.5 + 0.5 * t, 0.1, 3.0}; /* camera coords: x right, y down, z forward */
        for (int k = 0; k < KIRE_POSE_N; k++) {
            /* BlazePose world: x right, y down, z away from the camera */
            r.world[k][0] = (float)P[k][0];
            r.world[k][1] = (float)-P[k][1];
            r.world[k][2] = (float)-P[k][2];
            double X = hip_cam[0] + r.world[k][0], Y = hip_cam[1] + r.world[k][1], Z = hip_cam[2] + r.world[k][2];
            r.image[k][0] = (float)(f * X / Z + cx);
            r.image[k][1] = (float)(f * Y / Z + cy);
            r.image[k][3] = 0.99f;
            r.image[k][4] = 0.99f;
        }
        kire_landmarks_append(lm, t, &r, NULL);
    }
}

static void test_fit_recovers_joints(void **state)
{
    (void)state;
    kire_landmarks lm;
    const int n = 90;
    make_landmarks(&lm, n);
    kire_motion m;
    kire_fit_info info;
    kire_error err;
    kire_fit_opts o;
    kire_fit_opts_default(&o);
    if (kire_fit_motion(&lm, &o, &m, &info, &err)) fail_msg("%s", err.msg);
    assert_int_equal(m.n_frames, n);
    assert_int_equal(m.skel.n_joints, KIRE_J_COUNT);
    assert_string_equal(m.skel.name[KIRE_J_LFOREARM], "LeftForeArm");
    const int J = m.skel.n_joints;
    float *wp = malloc((size_t)n * J * 3 * sizeof(float)), *wr = malloc((size_t)n * J * 4 * sizeof(float));
    kire_motion_fk(&m, wp, wr);
    /* Joint positions relative to the hips match the landmarks they were aimed at. */
    static const struct { int joint, lmk; double tol; } pairs[] = {
        {KIRE_J_LFOREARM, 13, 0.03}, {KIRE_J_LHAND, 15, 0.04}, {KIRE_J_RFOREARM, 14, 0.03}, {KIRE_J_RHAND, 16, 0.04},
        {KIRE_J_LLEG, 25, 0.02},     {KIRE_J_LFOOT, 27, 0.03}, {KIRE_J_RLEG, 26, 0.02},     {KIRE_J_RFOOT, 28, 0.03},
        {KIRE_J_LUPLEG, 23, 0.005},  {KIRE_J_RUPLEG, 24, 0.005},
    };
    double worst = 0;
    for (int k = 0; k < n; k++) {
        const float *hip = &wp[(size_t)k * J * 3];
        for (size_t p = 0; p < sizeof pairs / sizeof pairs[0]; p++) {
            const float *w = &lm.world[((size_t)k * KIRE_POSE_N + pairs[p].lmk) * 3];
            const float *j = &wp[((size_t)k * J + pairs[p].joint) * 3];
            double d = sqrt(pow(j[0] - hip[0] - w[0], 2) + pow(j[1] - hip[1] + w[1], 2) + pow(j[2] - hip[2] + w[2], 2));
            worst = fmax(worst, d / pairs[p].tol);
            if (d > pairs[p].tol) fail_msg("frame %d joint %s: %.3f m from its landmark", k, m.skel.name[pairs[p].joint], d);
        }
    }
    print_message("worst joint error: %.2f of tolerance\n", worst);
    /* Bone lengths are exactly constant. */
    for (int j = 1; j < J; j++) {
        int p = m.skel.parent[j];
        double l0 = -1;
        for (int k = 0; k < n; k++) {
            const float *a = &wp[((size_t)k * J + j) * 3], *b = &wp[((size_t)k * J + p) * 3];
            double l = sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
            if (l0 < 0) l0 = l;
            assert_near(l, l0, 1e-6);
        }
    }
    /* The hips travel 0.5 m/s for 3 s to the right; the floor is at the feet. */
    double dx = m.local_pos[(size_t)(n - 1) * J * 3] - m.local_pos[0];
    print_message("root moved %.3f m (expected 1.483), travel %.3f m, camera at %.2f %.2f %.2f\n", dx, info.root_travel,
                  info.cam_pos[0], info.cam_pos[1], info.cam_pos[2]);
    assert_near(dx, 0.5 * (n - 1) / 30.0, 0.05);
    double lowest = 1e9;
    for (int k = 0; k < n; k++) lowest = fmin(lowest, wp[((size_t)k * J + KIRE_J_LFOOT) * 3 + 1]);
    assert_true(lowest > 0.0 && lowest < 0.12); /* the ankle sits just above the floor */
    /* The camera fit reprojects the hips onto their image position. */
    for (int k = 0; k < n; k += 10) {
        float px[2];
        kire_fit_project(&info, &wp[(size_t)k * J * 3], px);
        const float *l = &lm.image[(size_t)k * KIRE_POSE_N * 5 + 23 * 5], *r = &lm.image[(size_t)k * KIRE_POSE_N * 5 + 24 * 5];
        assert_near(px[0], 0.5 * (l[0] + r[0]), 2.0);
        assert_near(px[1], 0.5 * (l[1] + r[1]), 2.0);
    }
    /* Written as BVH and read back, forward kinematics gives the same joints. */
    char path[512];
    snprintf(path, sizeof path, "%s/fit.bvh", test_tmpdir());
    kire_bvh_write_opts wo = {0.01, 1};
    assert_int_equal(kire_bvh_write(path, &m, &wo, &err), KIRE_OK);
    kire_motion back;
    assert_int_equal(kire_bvh_read(path, NULL, &back, &err), KIRE_OK);
    assert_near(back.file_unit, 0.01, 0);
    float *wb = malloc((size_t)n * J * 3 * sizeof(float));
    kire_motion_fk(&back, wb, NULL);
    for (size_t i = 0; i < (size_t)n * J * 3; i++) assert_near(wb[i], wp[i], 2e-5);
    /* Rest pose is a T-pose: arms along +-X, legs down. */
    assert_true(back.skel.offset[KIRE_J_LFOREARM][0] > 0.2f && fabsf(back.skel.offset[KIRE_J_LFOREARM][1]) < 1e-6f);
    assert_true(back.skel.offset[KIRE_J_RFOREARM][0] < -0.2f);
    assert_true(back.skel.offset[KIRE_J_LLEG][1] < -0.3f);
    free(wb);
    kire_motion_free(&back);
    free(wp);
    free(wr);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
}

static void test_fit_gaps_and_no_person(void **state)
{
    (void)state;
    kire_landmarks lm;
    make_landmarks(&lm, 60);
    /* Nobody in the first 10 and last 5 frames, a gap in the middle. */
    for (int f = 0; f < 60; f++)
        if (f < 10 || f >= 55 || (f >= 30 && f < 35)) lm.present[f] = 0;
    kire_motion m;
    kire_fit_info info;
    kire_error err;
    assert_int_equal(kire_fit_motion(&lm, NULL, &m, &info, &err), KIRE_OK);
    assert_int_equal(info.first_frame, 10);
    assert_int_equal(info.last_frame, 54);
    assert_int_equal(info.frames_with_person, 40);
    assert_int_equal(m.n_frames, 45);
    assert_near(info.start_time, 10 / 30.0, 1e-9);
    kire_motion_free(&m);
    for (int f = 0; f < 60; f++) lm.present[f] = 0;
    assert_int_equal(kire_fit_motion(&lm, NULL, &m, &info, &err), KIRE_ERR_NO_PERSON);
    assert_non_null(strstr(err.msg, "no person"));
    kire_landmarks_free(&lm);
}

static void test_convert_shared_clips(void **state)
{
    (void)state;
    static const char *clips[] = {"videos/sports2d_demo.mp4", "videos/openpose_video.avi", "videos/synthetic_pose_1.mp4"};
    int ran = 0;
    for (size_t i = 0; i < sizeof clips / sizeof clips[0]; i++) {
        const char *p = shared_path(clips[i]);
        if (!p) continue;
        char out[512];
        snprintf(out, sizeof out, "%s/clip%zu.bvh", test_tmpdir(), i);
        kire_convert_opts o;
        kire_convert_opts_default(&o);
        o.overwrite = 1;
        kire_convert_summary s;
        kire_error err;
        if (kire_convert(p, out, &o, &s, &err)) fail_msg("%s: %s", clips[i], err.msg);
        kire_motion m;
        assert_int_equal(kire_bvh_read(out, NULL, &m, &err), KIRE_OK);
        assert_int_equal(m.n_frames, s.out_frames);
        assert_int_equal(m.skel.n_joints, KIRE_J_COUNT);
        print_message("%s: %d BVH frames, hips travelled %.2f m, height %.2f m\n", clips[i], m.n_frames,
                      s.fit.root_travel, s.fit.height);
        if (strstr(clips[i], "sports2d")) assert_true(s.fit.root_travel >= 3.0); /* walks across the frame */
        assert_true(s.fit.height > 1.2 && s.fit.height < 2.2);
        kire_motion_free(&m);
        ran++;
    }
    if (!ran) skip();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fit_recovers_joints),
        cmocka_unit_test(test_fit_gaps_and_no_person),
        cmocka_unit_test(test_convert_shared_clips),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", test_tmpdir());
    if (system(cmd)) rc = rc ? rc : 0;
    return rc;
}
