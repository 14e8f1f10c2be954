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
#include "kire/landmarks.h"
#include "kire/motion.h"

#include "../src/fit/fit_internal.h"

/* A person 3 m in front of a 640x480 camera (f = 554 px), walking to the right
 * at 0.5 m/s, waving the left arm and bending the right knee. Landmarks are
 * made from simple body geometry, in BlazePose's conventions. */
static double g_walk = 0.5;   /* m/s to the right */
static double g_jump[2] = {0, 0}; /* seconds: both feet off the floor (hips 0.3 m up) */
static double g_slide = 0;    /* m: the left foot slides back and forth by this much (2 Hz) */
static double g_kick = -1;    /* s: when the right leg kicks forward (1.2 rad out and back in 0.4 s); < 0 none */
static double g_depth = 0;    /* m/s toward the camera (from 5 m away when non-zero) */
static double g_tilt = 0;     /* radians: the camera pitched down */
static double g_spin = -1;    /* s: when the person spins a full turn about the vertical (in 0.5 s); < 0 none */
static double g_stance = 0;   /* m: each foot this much farther out to its side (the knees half as much) */
static double g_switch = -1;  /* s: when the feet change sides (crossing in 0.2 s, as in a switch step); < 0 none */
static double g_split = 0;    /* m: the left leg this much forward (+Z), the right as much back */
static double g_yaw = 0;      /* radians: the person turned about the vertical throughout (pi/2: side-on) */
static double g_turn = 0;     /* rad/s: the person turning about the vertical, on from g_yaw */
static double g_elbow = 0.7;  /* radians: the waving left arm's elbow bend */
static double g_knee_hz = 0.5; /* Hz: the right knee's bend and straightening */
static double g_fore_short = 0; /* share: the waving left forearm up to this much shorter from frame to frame, as BlazePose's comes out */
static double g_crouch = 0;   /* radians: both knees bent this much, the ankles under the hips (the right one's g_knee_hz bend not added) */
static double g_feet_wander = 0; /* m: both feet's points wander up and down by up to this (1.1 and 1.9 Hz), as BlazePose's do */
static double g_step = -1;    /* s: when the right foot steps in beside the left (in 0.1 s, to 6 cm from it), to step back out 0.3 s later; < 0 none */

/* Pixels a metre spans at the person's 3 m (make_landmarks' camera). */
static double px_a_metre(void) { return 320 / tan(30 * M_PI / 180) / 3; }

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
        double knee = 0.6 * (0.5 - 0.5 * cos(2 * M_PI * g_knee_hz * t));
        SETP(23, 0.1, 0, 0);
        SETP(24, -0.1, 0, 0);
        SETP(11, 0.18, 0.5, 0);
        SETP(12, -0.18, 0.5, 0);
        /* left arm: from the shoulder out and up by 'wave' radians, elbow bent g_elbow forward */
        double ua = 0.28, fa = 0.25 * (1 - g_fore_short * (((unsigned)i * 2654435761u >> 16 & 0xffff) / 65535.0));
        double ex = 0.18 + ua * cos(wave), ey = 0.5 + ua * sin(wave);
        SETP(13, ex, ey, 0);
        double wx = ex + fa * cos(wave) * cos(g_elbow), wy = ey + fa * sin(wave) * cos(g_elbow), wz = fa * sin(g_elbow);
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
        double sl = g_slide * sin(2 * M_PI * 2 * t);
        SETP(25, 0.1, -0.42, 0.01);
        SETP(27, 0.1 + sl, -0.82, -0.02);
        SETP(29, 0.1 + sl, -0.87, -0.07);
        SETP(31, 0.1 + sl, -0.9, 0.12);
        double kx = -0.1, ky = -0.42 * cos(knee), kz = 0.42 * sin(knee);
        SETP(26, kx, ky, kz);
        double ax = -0.1, ay = ky - 0.40 * cos(knee * 0.5), az = kz - 0.40 * sin(knee * 0.5);
        SETP(28, ax, ay, az);
        SETP(30, ax, ay - 0.05, az - 0.05);
        SETP(32, ax, ay - 0.08, az + 0.14);
        if (g_crouch != 0)
            for (int side = 0; side < 2; side++) { /* the knee forward by half the bend, the shin back by the other half */
                double x = side ? -0.1 : 0.1, c = g_crouch / 2;
                double up = g_feet_wander * 0.5 * (sin(2 * M_PI * 1.1 * t + side) + sin(2 * M_PI * 1.9 * t + 2 * side));
                double ky2 = -0.42 * cos(c), kz2 = 0.42 * sin(c), ay2 = ky2 - 0.40 * cos(c) + up, az2 = kz2 - 0.40 * sin(c);
                SETP(25 + side, x, ky2, kz2);
                SETP(27 + side, x, ay2, az2);
                SETP(29 + side, x, ay2 - 0.05, az2 - 0.05);
                SETP(31 + side, x, ay2 - 0.08, az2 + 0.14);
            }
        double cross = g_switch >= 0 ? fmin(fmax((t - g_switch) / 0.2, 0), 1) : 0;
        cross = cross * cross * (3 - 2 * cross);
        for (int k = 25; k <= 32; k++) /* left (odd) and right legs apart by g_stance, mirrored across as `cross` goes to 1 */
            P[k][0] = (P[k][0] + (k % 2 ? 1 : -1) * g_stance * (k <= 26 ? 0.5 : 1)) * (1 - 2 * cross);
        if (g_step >= 0 && t >= g_step && t < g_step + 0.4) { /* the right foot in beside the left and back */
            double u = fmin(fmin((t - g_step) / 0.1, (g_step + 0.4 - t) / 0.1), 1);
            u = u * u * (3 - 2 * u);
            for (int k = 26; k <= 32; k += 2) P[k][0] += (k == 26 ? 0.5 : 1) * (0.2 + 2 * g_stance - 0.06) * u;
        }
        if (g_kick >= 0 && t >= g_kick && t < g_kick + 0.4) { /* the right leg swung forward about its hip */
            double a = 1.2 * sin(M_PI * (t - g_kick) / 0.4), ca = cos(a), sa = sin(a);
            for (int k = 26; k <= 32; k += 2) {
                double y = P[k][1], z = P[k][2];
                P[k][1] = y * ca - z * sa, P[k][2] = -y * sa + z * ca;
            }
        }
        /* head */
        SETP(7, 0.07, 0.68, -0.03);
        SETP(8, -0.07, 0.68, -0.03);
        SETP(0, 0, 0.66, 0.09);
        for (int k = 1; k <= 6; k++) SETP(k, (k <= 3 ? 0.03 : -0.03) * (1 + (k % 3)) / 2.0, 0.7, 0.07);
        SETP(9, 0.03, 0.62, 0.08);
        SETP(10, -0.03, 0.62, 0.08);
#undef SETP
        for (int k = 25; k <= 32; k++) P[k][2] += (k % 2 ? 1 : -1) * g_split * (k <= 26 ? 0.5 : 1);
        double yaw = g_yaw + g_turn * t;
        if (yaw != 0)
            for (int k = 0; k < KIRE_POSE_N; k++) {
                double x = P[k][0], z = P[k][2];
                P[k][0] = x * cos(yaw) + z * sin(yaw), P[k][2] = -x * sin(yaw) + z * cos(yaw);
            }
        if (g_spin >= 0 && t > g_spin) { /* a full turn about the vertical, smoothly started and stopped */
            double u = fmin((t - g_spin) / 0.5, 1), a = 2 * M_PI * (u - sin(2 * M_PI * u) / (2 * M_PI)), ca = cos(a), sa = sin(a);
            for (int k = 0; k < KIRE_POSE_N; k++) {
                double x = P[k][0], z = P[k][2];
                P[k][0] = x * ca + z * sa, P[k][2] = -x * sa + z * ca;
            }
        }
        double up = t >= g_jump[0] && t < g_jump[1] ? 0.3 * sin(M_PI * (t - g_jump[0]) / (g_jump[1] - g_jump[0])) : 0;
        /* level camera coords: x right, y down, z forward */
        double hip_cam[3] = {-0.5 + g_walk * t, 0.1 - up, g_depth > 0 ? 5.0 - g_depth * t : 3.0};
        double cs = cos(g_tilt), sn = sin(g_tilt);
        for (int k = 0; k < KIRE_POSE_N; k++) {
            /* BlazePose world: x right, y down, z away from the camera, in the (tilted) camera's axes */
            double by = -P[k][1], bz = -P[k][2];
            r.world[k][0] = (float)P[k][0];
            r.world[k][1] = (float)(cs * by - sn * bz);
            r.world[k][2] = (float)(sn * by + cs * bz);
            double X = hip_cam[0] + P[k][0], Yl = hip_cam[1] + by, Zl = hip_cam[2] + bz;
            double Y = cs * Yl - sn * Zl, Z = sn * Yl + cs * Zl;
            r.image[k][0] = (float)(f * X / Z + cx);
            r.image[k][1] = (float)(f * Y / Z + cy);
            r.image[k][3] = 0.99f;
            r.image[k][4] = 0.99f;
        }
        kire_landmarks_append(lm, t, &r, NULL);
    }
}

/* n frames of the person in place (not walking), with one of the knobs above (g_kick, g_spin: a
 * time in seconds) set to `when` for them. */
static void make_in_place(kire_landmarks *lm, int n, double *knob, double when)
{
    double keep = *knob;
    g_walk = 0, *knob = when;
    make_landmarks(lm, n);
    g_walk = 0.5, *knob = keep;
}

/* Two copies of n frames of the person standing (not walking), to plant a fault in one. */
static void make_standing_pair(kire_landmarks *a, kire_landmarks *b, int n)
{
    g_walk = 0;
    make_landmarks(a, n);
    make_landmarks(b, n);
    g_walk = 0.5;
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
    o.contacts = 0; /* this walker skates: its feet slide with the hips */
    o.upright = 0;  /* the landmarks as they are */
    if (kire_fit_motion(&lm, &o, &m, &info, &err)) fail_msg("%s", err.msg);
    assert_int_equal(m.n_frames, n);
    assert_int_equal(m.skel.n_joints, KIRE_J_COUNT);
    assert_string_equal(m.skel.name[KIRE_J_LFOREARM], "LeftForeArm");
    const int J = m.skel.n_joints;
    float *wp = malloc((size_t)n * J * 3 * sizeof(float)), *wr = malloc((size_t)n * J * 4 * sizeof(float));
    kire_motion_fk(&m, wp, wr);
    /* Joint positions relative to the hips match the landmarks they were aimed at. The legs
     * reach full length (the left always, the right at the start): the soft reach bends
     * their knees a little there (3.5 cm off the line at most). The thighs turn about the hip
     * joints' centres, inside and above the landmarks' hips: kire_fit_hip_points gives back where
     * the skeleton puts those, and the other joints are measured from their midpoint. */
    static const struct { int joint, lmk; double tol; } pairs[] = {
        {KIRE_J_LFOREARM, 13, 0.03}, {KIRE_J_LHAND, 15, 0.04}, {KIRE_J_RFOREARM, 14, 0.03}, {KIRE_J_RHAND, 16, 0.04},
        {KIRE_J_LLEG, 25, 0.04},     {KIRE_J_LFOOT, 27, 0.03}, {KIRE_J_RLEG, 26, 0.04},     {KIRE_J_RFOOT, 28, 0.03},
        {-1, 23, 0.005},             {-2, 24, 0.005},
    };
    double worst = 0, inside = 0, above = 1;
    for (int k = 0; k < n; k++) {
        float hp[2][3];
        kire_fit_hip_points(&wp[(size_t)k * J * 3], hp);
        const float hip[3] = {0.5f * (hp[0][0] + hp[1][0]), 0.5f * (hp[0][1] + hp[1][1]), 0.5f * (hp[0][2] + hp[1][2])};
        const float *l = &wp[((size_t)k * J + KIRE_J_LUPLEG) * 3], *r = &wp[((size_t)k * J + KIRE_J_RUPLEG) * 3];
        inside = fmax(inside, (l[0] - r[0]) / (hp[0][0] - hp[1][0]));
        above = fmin(above, wp[(size_t)k * J * 3 + 1] - hip[1]);
        for (size_t p = 0; p < sizeof pairs / sizeof pairs[0]; p++) {
            const float *w = &lm.world[((size_t)k * KIRE_POSE_N + pairs[p].lmk) * 3];
            const float *j = pairs[p].joint == -1 ? hp[0] : pairs[p].joint == -2 ? hp[1] : &wp[((size_t)k * J + pairs[p].joint) * 3];
            double d = sqrt(pow(j[0] - hip[0] - w[0], 2) + pow(j[1] - hip[1] + w[1], 2) + pow(j[2] - hip[2] + w[2], 2));
            worst = fmax(worst, d / pairs[p].tol);
            if (d > pairs[p].tol) fail_msg("frame %d joint %d: %.3f m from its landmark", k, pairs[p].joint, d);
        }
    }
    print_message("worst joint error: %.2f of tolerance; hip joints at most %.2f of the hip points' width apart, "
                  "the root at least %.3f m above their midpoint\n", worst, inside, above);
    assert_true(inside < 0.8 && above > 0.01);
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
                  info.camera.pos[0], info.camera.pos[1], info.camera.pos[2]);
    assert_near(dx, 0.5 * (n - 1) / 30.0, 0.05);
    double lowest = 1e9;
    for (int k = 0; k < n; k++) lowest = fmin(lowest, wp[((size_t)k * J + KIRE_J_LFOOT) * 3 + 1]);
    assert_true(lowest > 0.0 && lowest < 0.12); /* the ankle sits just above the floor */
    /* The camera fit reprojects the hips onto their image position. */
    for (int k = 0; k < n; k += 10) {
        float px[2], hp[2][3];
        kire_fit_hip_points(&wp[(size_t)k * J * 3], hp);
        const float hip[3] = {0.5f * (hp[0][0] + hp[1][0]), 0.5f * (hp[0][1] + hp[1][1]), 0.5f * (hp[0][2] + hp[1][2])};
        assert_true(kire_camera_project(&info.camera, hip, px));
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

/* A gap longer than max_gap (the person gone for 1 s) is not bridged by an invented pose: it holds
 * the last pose seen, frame for frame, and is reported; with a larger max_gap it is bridged. */
static void test_fit_holds_long_gaps(void **state)
{
    (void)state;
    kire_landmarks lm;
    make_landmarks(&lm, 90);
    for (int f = 30; f < 60; f++) lm.present[f] = 0;
    kire_motion m;
    kire_fit_info info;
    kire_error err;
    assert_int_equal(kire_fit_motion(&lm, NULL, &m, &info, &err), KIRE_OK);
    assert_int_equal(info.gap_frames, 30);
    assert_int_equal(info.long_gaps, 1);
    assert_int_equal(info.held_frames, 30);
    const int J = m.skel.n_joints;
    for (int k = 30; k < 60; k++) {
        for (int c = 0; c < J * 4; c++) assert_near(m.local_rot[(size_t)k * J * 4 + c], m.local_rot[(size_t)29 * J * 4 + c], 1e-6);
        for (int c = 0; c < 3; c++) assert_near(m.local_pos[(size_t)k * J * 3 + c], m.local_pos[(size_t)29 * J * 3 + c], 1e-6);
    }
    /* The person is back at frame 60: the motion moves again. */
    double moved = 0;
    for (int c = 0; c < J * 4; c++) moved += fabs(m.local_rot[(size_t)75 * J * 4 + c] - m.local_rot[(size_t)29 * J * 4 + c]);
    assert_true(moved > 1e-3);
    kire_motion_free(&m);
    kire_fit_opts o;
    kire_fit_opts_default(&o);
    o.max_gap = 2;
    assert_int_equal(kire_fit_motion(&lm, &o, &m, &info, &err), KIRE_OK);
    assert_int_equal(info.long_gaps, 0);
    assert_int_equal(info.held_frames, 0);
    moved = 0;
    for (int c = 0; c < J * 4; c++) moved += fabs(m.local_rot[(size_t)45 * J * 4 + c] - m.local_rot[(size_t)29 * J * 4 + c]);
    assert_true(moved > 1e-3); /* bridged: not a held pose */
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
}

static void test_fit_gaps_and_no_person(void **state)
{
    (void)state;
    kire_landmarks lm;
    g_walk = 0; /* standing (a walker whose feet do not step would skate) */
    make_landmarks(&lm, 60);
    g_walk = 0.5;
    /* Nobody in the first 10 and last 5 frames, a gap in the middle. */
    for (int f = 0; f < 60; f++)
        if (f < 10 || f >= 55 || (f >= 30 && f < 35)) lm.present[f] = 0;
    kire_motion m;
    kire_fit_info info;
    kire_error err;
    kire_fit_opts o;
    kire_fit_opts_default(&o);
    o.trim = 1;
    assert_int_equal(kire_fit_motion(&lm, &o, &m, &info, &err), KIRE_OK);
    assert_int_equal(info.first_frame, 10);
    assert_int_equal(info.last_frame, 54);
    assert_int_equal(info.frames_with_person, 40);
    assert_int_equal(info.gap_frames, 5);
    assert_int_equal(m.n_frames, 45);
    assert_near(info.start_time, 10 / 30.0, 1e-9);
    kire_motion_free(&m);
    /* Default: the video's timeline; before and after the person the nearest pose is held. */
    assert_int_equal(kire_fit_motion(&lm, NULL, &m, &info, &err), KIRE_OK);
    assert_int_equal(m.n_frames, 60);
    assert_near(info.start_time, 0, 1e-12);
    const int J = m.skel.n_joints;
    for (int k = 0; k < 10; k++)
        for (int c = 0; c < J * 4; c++) assert_near(m.local_rot[(size_t)k * J * 4 + c], m.local_rot[(size_t)10 * J * 4 + c], 1e-6);
    for (int k = 55; k < 60; k++)
        for (int c = 0; c < 3; c++) assert_near(m.local_pos[(size_t)k * J * 3 + c], m.local_pos[(size_t)54 * J * 3 + c], 1e-6);
    /* The gap (frames 30-34) is bridged: within 6 cm of the fit that saw those frames. */
    float *wp = malloc((size_t)m.n_frames * J * 3 * sizeof(float)), *wf = malloc((size_t)m.n_frames * J * 3 * sizeof(float));
    kire_motion_fk(&m, wp, NULL);
    for (int f = 30; f < 35; f++) lm.present[f] = 1;
    kire_motion full;
    assert_int_equal(kire_fit_motion(&lm, NULL, &full, &info, &err), KIRE_OK);
    kire_motion_fk(&full, wf, NULL);
    for (int k = 30; k < 35; k++)
        for (int j = 0; j < J; j++) {
            const float *a = &wp[((size_t)k * J + j) * 3], *b = &wf[((size_t)k * J + j) * 3];
            float d = hypotf(hypotf(a[0] - b[0], a[1] - b[1]), a[2] - b[2]);
            if (d >= 0.06f) fail_msg("frame %d joint %s is %.3f m off", k, m.skel.name[j], d);
        }
    free(wf);
    kire_motion_free(&full);
    free(wp);
    kire_motion_free(&m);
    /* Landmarks filled by hand without the video's size: refused, not guessed. */
    lm.width = 0;
    assert_int_equal(kire_fit_motion(&lm, NULL, &m, &info, &err), KIRE_ERR_ARG);
    assert_non_null(strstr(err.msg, "width, height and fps"));
    lm.width = 640;
    lm.fps = 0;
    assert_int_equal(kire_fit_motion(&lm, NULL, &m, &info, &err), KIRE_ERR_ARG);
    lm.fps = 30;
    for (int f = 0; f < 60; f++) lm.present[f] = 0;
    assert_int_equal(kire_fit_motion(&lm, NULL, &m, &info, &err), KIRE_ERR_NO_PERSON);
    assert_non_null(strstr(err.msg, "no person"));
    kire_landmarks_free(&lm);
}

/* World positions of the fitted joints (caller frees). */
static float *fit_joints(const kire_landmarks *lm, const kire_fit_opts *o, kire_motion *m, kire_fit_info *info)
{
    kire_error err;
    if (kire_fit_motion(lm, o, m, info, &err)) fail_msg("%s", err.msg);
    float *wp = malloc((size_t)m->n_frames * m->skel.n_joints * 3 * sizeof(float));
    kire_motion_fk(m, wp, NULL);
    return wp;
}

static double joint_dist(const float *a, const float *b, size_t i)
{
    return sqrt(pow(a[3 * i] - b[3 * i], 2) + pow(a[3 * i + 1] - b[3 * i + 1], 2) + pow(a[3 * i + 2] - b[3 * i + 2], 2));
}

/* Swaps left and right labels of landmark pairs (world and image) in frame f. */
static void swap_frame(kire_landmarks *lm, int f, int from_pair, int to_pair)
{
    static const int pairs[16][2] = {{1, 4}, {2, 5}, {3, 6}, {7, 8}, {9, 10}, {11, 12}, {13, 14}, {15, 16},
                                     {17, 18}, {19, 20}, {21, 22}, {23, 24}, {25, 26}, {27, 28}, {29, 30}, {31, 32}};
    for (int p = from_pair; p < to_pair; p++) {
        float *a = &lm->world[((size_t)f * KIRE_POSE_N + pairs[p][0]) * 3], *b = &lm->world[((size_t)f * KIRE_POSE_N + pairs[p][1]) * 3];
        for (int c = 0; c < 3; c++) { float t = a[c]; a[c] = b[c]; b[c] = t; }
        float *ia = &lm->image[((size_t)f * KIRE_POSE_N + pairs[p][0]) * 5], *ib = &lm->image[((size_t)f * KIRE_POSE_N + pairs[p][1]) * 5];
        for (int c = 0; c < 5; c++) { float t = ia[c]; ia[c] = ib[c]; ib[c] = t; }
    }
}

static void test_fit_repairs_swaps_and_flips(void **state)
{
    (void)state;
    kire_landmarks lm, bad;
    make_landmarks(&lm, 90);
    make_landmarks(&bad, 90);
    for (int f = 40; f < 43; f++) swap_frame(&bad, f, 12, 16); /* legs swapped for 3 frames */
    for (int f = 60; f < 62; f++) swap_frame(&bad, f, 0, 16);  /* the whole body flipped for 2 */
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&bad, NULL, &m1, &i1);
    print_message("swaps repaired: %d frames\n", i1.swaps_repaired);
    assert_int_equal(i0.swaps_repaired, 0);
    assert_true(i1.swaps_repaired >= 5);
    double worst = 0;
    for (size_t i = 0; i < (size_t)90 * KIRE_J_COUNT; i++) worst = fmax(worst, joint_dist(w0, w1, i));
    print_message("largest joint difference from the clean fit: %.4f m\n", worst);
    assert_true(worst < 0.01);
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&bad);
}

/* BlazePose taking the front for the back for a quarter of a second (every
 * label swapped, as on a faceless figure walking toward the camera): longer
 * than the swap repair's window, so the facing's half turn between two
 * frames must find it. A real turn, fast (a full spin in 0.5 s, up to 48
 * degrees a frame, as a spin kick), must be left alone. */
static void test_fit_turns_back_facing_flips(void **state)
{
    (void)state;
    kire_landmarks lm, bad;
    make_landmarks(&lm, 90);
    make_landmarks(&bad, 90);
    for (int f = 40; f < 48; f++) swap_frame(&bad, f, 0, 16);
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&bad, NULL, &m1, &i1);
    double worst = 0;
    for (size_t i = 0; i < (size_t)90 * KIRE_J_COUNT; i++) worst = fmax(worst, joint_dist(w0, w1, i));
    print_message("facing flipped 8 frames: %d relabelled, largest joint difference %.4f m\n", i1.swaps_repaired, worst);
    assert_true(i1.swaps_repaired >= 8);
    assert_true(worst < 0.01);
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&bad);
    /* The spin: nothing relabelled, the fitted hips turn with the landmarks', and the shoulders with them
     * (smoothed harder in the world's axes than the hips, they lagged 87 degrees behind). */
    make_in_place(&lm, 60, &g_spin, 1.0);
    kire_motion m;
    kire_fit_info fi;
    float *w = fit_joints(&lm, NULL, &m, &fi);
    double off = 0, twist = 0;
    for (int f = 0; f < 60; f++) {
        const float *l = &lm.world[((size_t)f * KIRE_POSE_N + KIRE_LM_LEFT_HIP) * 3], *r = &lm.world[((size_t)f * KIRE_POSE_N + KIRE_LM_RIGHT_HIP) * 3];
        const float *a = &w[((size_t)f * KIRE_J_COUNT + KIRE_J_LUPLEG) * 3], *b = &w[((size_t)f * KIRE_J_COUNT + KIRE_J_RUPLEG) * 3];
        const float *sl = &w[((size_t)f * KIRE_J_COUNT + KIRE_J_LARM) * 3], *sr = &w[((size_t)f * KIRE_J_COUNT + KIRE_J_RARM) * 3];
        double t = atan2(-(l[2] - r[2]), l[0] - r[0]), q = atan2(a[2] - b[2], a[0] - b[0]); /* yaw, Kire axes */
        off = fmax(off, fabs(remainder(q - t, 2 * M_PI)));
        twist = fmax(twist, fabs(remainder(atan2(sl[2] - sr[2], sl[0] - sr[0]) - q, 2 * M_PI)));
    }
    print_message("spin: %d frames relabelled, hips at most %.1f degrees off the landmarks' turn, the shoulders %.1f off "
                  "the hips'\n", fi.swaps_repaired, off * 180 / M_PI, twist * 180 / M_PI);
    assert_int_equal(fi.swaps_repaired, 0);
    assert_true(off < 30 * M_PI / 180);
    assert_true(twist < 10 * M_PI / 180); /* the figure spins as one body */
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
}

/* BlazePose turning a back the other way: someone turns slowly from the
 * side view through their back (80 to 280 degrees in 5 s, 40 degrees a
 * second), and from 95 degrees to 170 BlazePose has them turn the other
 * way, to face the camera: every label swapped and the depth mirrored (as
 * on the mocap dance at 35 degrees), until it jumps back 160 degrees in a
 * frame. That run starts in the side view, where the mirrored body turns
 * smoothly from the given one; the jump ends it. Labels swapped alone
 * would leave the body the camera's way round in depth: nose and toes
 * behind. */
static void test_fit_turns_back_mirrored_facing(void **state)
{
    (void)state;
    kire_landmarks lm, bad;
    g_yaw = 80 * M_PI / 180;
    make_in_place(&lm, 150, &g_turn, 40 * M_PI / 180);
    make_in_place(&bad, 150, &g_turn, 40 * M_PI / 180);
    g_yaw = 0;
    int planted = 0;
    for (int f = 0; f < 150; f++) {
        double yaw = 80 + 40 * f / 30.0;
        if (yaw <= 95 || yaw >= 170) continue;
        swap_frame(&bad, f, 0, 16);
        for (int k = 0; k < KIRE_POSE_N; k++) bad.world[((size_t)f * KIRE_POSE_N + k) * 3 + 2] *= -1;
        planted++;
    }
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&bad, NULL, &m1, &i1);
    double worst = 0;
    for (size_t i = 0; i < (size_t)150 * KIRE_J_COUNT; i++) worst = fmax(worst, joint_dist(w0, w1, i));
    print_message("facing mirrored on %d frames: %d relabelled (%d in the clean clip), largest joint difference %.4f m\n",
                  planted, i1.swaps_repaired, i0.swaps_repaired, worst);
    assert_int_equal(i0.swaps_repaired, 0);
    assert_true(i1.swaps_repaired >= planted - 3 && i1.swaps_repaired <= planted + 3);
    assert_true(worst < 0.03);
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&bad);
}

/* Copies the left leg's points (world and image) onto the right's in frame f: both labels on one foot. */
static void collapse_legs(kire_landmarks *lm, int f)
{
    for (int k = 25; k <= 31; k += 2) {
        memcpy(&lm->world[((size_t)f * KIRE_POSE_N + k + 1) * 3], &lm->world[((size_t)f * KIRE_POSE_N + k) * 3], 3 * sizeof(float));
        memcpy(&lm->image[((size_t)f * KIRE_POSE_N + k + 1) * 5], &lm->image[((size_t)f * KIRE_POSE_N + k) * 5], 5 * sizeof(float));
    }
}

/* BlazePose losing the legs of someone standing wide (feet 0.6 m apart):
 * both labels fall on one foot for two frames and come back exchanged, the
 * hips with them, for half a second (longer than the swap repair's
 * window), then fall on one foot again and come right. The legs must come
 * out where they stand, on their own hips (relabelled legs alone would
 * hang crossed from the swapped hips: 0.20 m off). A real switch of the
 * feet (crossing in 0.2 s, through the middle) must be left alone. */
static void test_fit_relabels_lost_legs(void **state)
{
    (void)state;
    kire_landmarks lm, bad;
    g_stance = 0.2;
    make_standing_pair(&lm, &bad, 90);
    collapse_legs(&bad, 40), collapse_legs(&bad, 41);
    for (int f = 42; f < 58; f++) swap_frame(&bad, f, 11, 16); /* hips and legs, as BlazePose swaps them */
    collapse_legs(&bad, 58);
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&bad, NULL, &m1, &i1);
    double worst = 0;
    for (size_t i = 46 * KIRE_J_COUNT; i < (size_t)54 * KIRE_J_COUNT; i++) worst = fmax(worst, joint_dist(w0, w1, i));
    print_message("legs lost and swapped 16 frames: %d relabelled, largest joint difference %.4f m (frames 46-53)\n", i1.swaps_repaired, worst);
    assert_int_equal(i0.swaps_repaired, 0);
    assert_true(i1.swaps_repaired >= 16 && i1.swaps_repaired <= 19);
    assert_true(worst < 0.01);
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&bad);
    /* The switch: nothing relabelled, and the left foot ends on the right. */
    make_in_place(&lm, 90, &g_switch, 1.0);
    kire_motion m;
    kire_fit_info fi;
    float *w = fit_joints(&lm, NULL, &m, &fi);
    const float *la = &w[((size_t)80 * KIRE_J_COUNT + KIRE_J_LFOOT) * 3], *ra = &w[((size_t)80 * KIRE_J_COUNT + KIRE_J_RFOOT) * 3];
    print_message("switch step: %d frames relabelled, left ankle %.2f m right of the right ankle after\n", fi.swaps_repaired, ra[0] - la[0]);
    assert_int_equal(fi.swaps_repaired, 0);
    assert_true(ra[0] - la[0] > 0.4);
    g_stance = 0;
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
}

/* BlazePose losing a foot for one frame: the left ankle, heel and toe put
 * at the left knee (picture and world), seen at 0.3, just as the right foot
 * steps in beside where it stands (the mocap dance from the front: 90 px
 * up, at 0.37, which told the legs' labels swapped for the 23 frames
 * before). The feet must stay where they are, nothing relabelled. */
static void test_fit_puts_back_a_lost_foot(void **state)
{
    (void)state;
    kire_landmarks lm, bad;
    g_stance = 0.2, g_step = 1.3;
    make_standing_pair(&lm, &bad, 90);
    g_stance = 0, g_step = -1;
    const int f = 45; /* the right foot beside the left */
    for (int k = 27; k <= 31; k += 2) {
        float *w = &bad.world[((size_t)f * KIRE_POSE_N + k) * 3], *im = &bad.image[((size_t)f * KIRE_POSE_N + k) * 5];
        const float *wk = &bad.world[((size_t)f * KIRE_POSE_N + 25) * 3], *ik = &bad.image[((size_t)f * KIRE_POSE_N + 25) * 5];
        for (int c = 0; c < 3; c++) w[c] = wk[c];
        im[0] = ik[0] + (float)(k - 29), im[1] = ik[1] + 4, im[3] = im[4] = 0.3f;
    }
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&bad, NULL, &m1, &i1);
    double worst = 0;
    for (size_t i = 0; i < (size_t)m0.n_frames * KIRE_J_COUNT; i++) worst = fmax(worst, joint_dist(w0, w1, i));
    print_message("a foot lost for a frame as the other steps in beside it: any joint at most %.4f m off, %d frames relabelled\n",
                  worst, i1.swaps_repaired);
    assert_int_equal(i0.swaps_repaired, 0);
    assert_int_equal(i1.swaps_repaired, 0);
    assert_true(worst < 0.01);
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&bad);
}

/* A standing person's left foot lost for 5 frames, as BlazePose loses a foot behind the other leg
 * (the salsa at 35 degrees: seen at 0.02 to 0.3, thrown about 50 px a frame while it stood): its
 * landmarks jump 0.1 to 0.3 m across and up to 0.3 m up and down at visibility 0.05. Bridged from
 * the frame before to the frame after, every joint stays within 2 mm of the clean clip's (4.8 mm
 * without: the smoothing and the lock only damp such jumps). */
static void test_fit_bridges_a_lost_foot(void **state)
{
    (void)state;
    kire_landmarks lm, bad;
    make_standing_pair(&lm, &bad, 90);
    static const double jump[5][2] = {{0.3, -0.2}, {-0.1, -0.25}, {0.25, 0.05}, {-0.2, -0.1}, {0.15, -0.3}}; /* m across, up */
    const double px_m = px_a_metre();
    for (int f = 40; f < 45; f++)
        for (int k = 27; k <= 31; k += 2) {
            float *w = &bad.world[((size_t)f * KIRE_POSE_N + k) * 3], *im = &bad.image[((size_t)f * KIRE_POSE_N + k) * 5];
            w[0] += (float)jump[f - 40][0], w[1] -= (float)jump[f - 40][1];
            im[0] += (float)(jump[f - 40][0] * px_m), im[1] -= (float)(jump[f - 40][1] * px_m), im[3] = 0.05f;
        }
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&bad, NULL, &m1, &i1);
    double worst = 0;
    for (size_t i = 0; i < (size_t)m0.n_frames * KIRE_J_COUNT; i++) worst = fmax(worst, joint_dist(w0, w1, i));
    print_message("a standing foot lost for 5 frames, its landmarks thrown about: any joint at most %.4f m off\n", worst);
    assert_true(worst < 0.002);
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&bad);
}

/* Frame f as BlazePose gets a person seen from the side wrong: the legs'
 * labels exchanged in the picture (which foot is forward), while its world
 * landmarks keep each leg on its own hip's side (each leg's points
 * reflected across the pelvis's middle). */
static void exchange_legs_front_back(kire_landmarks *lm, int f)
{
    swap_frame(lm, f, 12, 16);
    float *W = &lm->world[(size_t)f * KIRE_POSE_N * 3];
    double m[3], u[3], n = 0;
    for (int c = 0; c < 3; c++) m[c] = 0.5 * (W[23 * 3 + c] + W[24 * 3 + c]), u[c] = W[23 * 3 + c] - W[24 * 3 + c], n += u[c] * u[c];
    for (int k = 25; k <= 32; k++) {
        double d = 0;
        for (int c = 0; c < 3; c++) d += (W[k * 3 + c] - m[c]) * u[c] / n;
        for (int c = 0; c < 3; c++) W[k * 3 + c] -= (float)(2 * d * u[c]);
    }
}

/* Which foot is forward, exchanged for 16 frames on a person standing
 * side-on with the feet 0.6 m apart front to back (the walk from the side,
 * where BlazePose does this at every step): the legs come out where they
 * stand, and the hips keep facing as the shoulders do (swapped with the
 * legs, they turned the pelvis half round against the chest). */
static void test_fit_puts_back_legs_exchanged_front_to_back(void **state)
{
    (void)state;
    kire_landmarks lm, bad;
    g_split = 0.3, g_yaw = M_PI / 2;
    make_standing_pair(&lm, &bad, 90);
    g_split = 0, g_yaw = 0;
    for (int f = 42; f < 58; f++) exchange_legs_front_back(&bad, f);
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&bad, NULL, &m1, &i1);
    double worst = 0, twist = 0;
    for (int f = 0; f < m1.n_frames; f++) {
        for (int j = 0; j < KIRE_J_COUNT; j++) worst = fmax(worst, joint_dist(w0, w1, (size_t)f * KIRE_J_COUNT + j));
        const float *p = &w1[(size_t)f * KIRE_J_COUNT * 3];
        double h[2] = {p[KIRE_J_LUPLEG * 3] - p[KIRE_J_RUPLEG * 3], p[KIRE_J_LUPLEG * 3 + 2] - p[KIRE_J_RUPLEG * 3 + 2]};
        double s[2] = {p[KIRE_J_LARM * 3] - p[KIRE_J_RARM * 3], p[KIRE_J_LARM * 3 + 2] - p[KIRE_J_RARM * 3 + 2]};
        twist = fmax(twist, fabs(atan2(h[0] * s[1] - h[1] * s[0], h[0] * s[0] + h[1] * s[1])));
    }
    print_message("legs exchanged front to back 16 frames: %d relabelled, largest joint difference %.4f m, hips and shoulders "
                  "%.0f degrees apart at most\n", i1.swaps_repaired, worst, twist * 180 / M_PI);
    assert_int_equal(i0.swaps_repaired, 0);
    assert_true(i1.swaps_repaired >= 16 && i1.swaps_repaired <= 19);
    assert_true(worst < 0.015);
    assert_true(twist < M_PI / 4);
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&bad);
}

static void test_fit_stands_leaning_landmarks_upright(void **state)
{
    (void)state;
    kire_landmarks lm, lean;
    make_standing_pair(&lm, &lean, 60);
    /* BlazePose's lean: the whole body pitched 12 degrees (feet farther from the camera). */
    double a = 12 * M_PI / 180;
    for (size_t i = 0; i < (size_t)60 * KIRE_POSE_N; i++) {
        float *w = &lean.world[i * 3], y = w[1], z = w[2];
        w[1] = (float)(cos(a) * y - sin(a) * z);
        w[2] = (float)(sin(a) * y + cos(a) * z);
    }
    kire_motion m0, m1, m2;
    kire_fit_info i0, i1, i2;
    kire_fit_opts keep;
    kire_fit_opts_default(&keep);
    keep.upright = 0;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&lean, NULL, &m1, &i1), *w2 = fit_joints(&lean, &keep, &m2, &i2);
    double e1 = 0, e2 = 0;
    for (int f = 0; f < 60; f++)
        for (int j = 0; j < KIRE_J_COUNT; j++) { /* hip-relative */
            size_t i = (size_t)f * KIRE_J_COUNT + j, h = (size_t)f * KIRE_J_COUNT;
            for (int c = 0; c < 3; c++) {
                e1 += pow((w1[3 * i + c] - w1[3 * h + c]) - (w0[3 * i + c] - w0[3 * h + c]), 2) / (60.0 * KIRE_J_COUNT);
                e2 += pow((w2[3 * i + c] - w2[3 * h + c]) - (w0[3 * i + c] - w0[3 * h + c]), 2) / (60.0 * KIRE_J_COUNT);
            }
        }
    print_message("lean: turned %.1f deg; RMS joint offset from the upright fit %.4f m (%.4f m kept leaning)\n", i1.lean_deg,
                  sqrt(e1), sqrt(e2));
    assert_true(fabs(i1.lean_deg - (i0.lean_deg + 12)) < 3);
    assert_true(sqrt(e1) < 0.3 * sqrt(e2));
    free(w0), free(w1), free(w2);
    kire_motion_free(&m0), kire_motion_free(&m1), kire_motion_free(&m2);
    kire_landmarks_free(&lm), kire_landmarks_free(&lean);
}

/* The camera's pitch (degrees, up positive) from the fit's world -> camera rotation. */
static double camera_pitch(const kire_fit_info *fi) { return asin(fi->camera.R[2][1]) * 180 / M_PI; }

/* A walk toward the camera, seen from a camera pitched 10 degrees down: the
 * upright turn is the camera's tilt, and the floor agrees. The same walk
 * from a level camera with BlazePose's lean (10 degrees back): the floor
 * under the footprints gives the lean back, the camera stays level. */
static void test_fit_camera_tilt_from_floor(void **state)
{
    (void)state;
    kire_landmarks tilted, leaning;
    g_walk = 0, g_depth = 0.8, g_tilt = 10 * M_PI / 180;
    make_landmarks(&tilted, 90);
    g_tilt = 0;
    make_landmarks(&leaning, 90);
    g_walk = 0.5, g_depth = 0;
    double a = 10 * M_PI / 180;
    for (size_t i = 0; i < (size_t)90 * KIRE_POSE_N; i++) {
        float *w = &leaning.world[i * 3], y = w[1], z = w[2];
        w[1] = (float)(cos(a) * y - sin(a) * z);
        w[2] = (float)(sin(a) * y + cos(a) * z);
    }
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&tilted, NULL, &m0, &i0), *w1 = fit_joints(&leaning, NULL, &m1, &i1);
    print_message("tilted camera: turned %.1f deg, camera pitch %.1f deg; leaning landmarks: turned %.1f deg, pitch %.1f deg\n",
                  i0.lean_deg, camera_pitch(&i0), i1.lean_deg, camera_pitch(&i1));
    assert_true(fabs(camera_pitch(&i0) + 10) < 3);
    assert_true(fabs(i1.lean_deg - 10) < 3 && fabs(camera_pitch(&i1)) < 3);
    /* Either way the hips keep their height over the floor as they come nearer (m). */
    for (int c = 0; c < 2; c++) {
        const float *w = c ? w1 : w0;
        double y0 = w[1], y1 = w[((size_t)60 * KIRE_J_COUNT) * 3 + 1]; /* both knees straight */
        assert_true(fabs(y1 - y0) < 0.05);
    }
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&tilted), kire_landmarks_free(&leaning);
}

/* Fastest speed (m/frame, central differences) of point j relative to point h, stride floats per frame. */
static double peak_speed(const float *p, int n, size_t stride, size_t j, size_t h)
{
    double best = 0;
    for (int f = 1; f + 1 < n; f++) {
        double s = 0;
        for (int c = 0; c < 3; c++) {
            double d = (p[(f + 1) * stride + j * 3 + c] - p[(f + 1) * stride + h * 3 + c]) -
                       (p[(f - 1) * stride + j * 3 + c] - p[(f - 1) * stride + h * 3 + c]);
            s += d * d;
        }
        best = fmax(best, 0.5 * sqrt(s));
    }
    return best;
}

static double camera_roll(const kire_fit_info *fi) { return asin(fi->camera.R[0][1]) * 180 / M_PI; }

/* A walk across the picture (1.5 m to the right) from a level camera, with BlazePose's lean seen from
 * the side: the whole body rolled 10 degrees in the camera's axes. The floor under the footprints gives
 * the lean back as the body's: the camera stays level and the hips keep their height. */
static void test_fit_lean_across_from_floor(void **state)
{
    (void)state;
    kire_landmarks lm;
    make_landmarks(&lm, 90);
    double a = 10 * M_PI / 180;
    for (size_t i = 0; i < (size_t)90 * KIRE_POSE_N; i++) {
        float *w = &lm.world[i * 3], x = w[0], y = w[1];
        w[0] = (float)(cos(a) * x - sin(a) * y);
        w[1] = (float)(sin(a) * x + cos(a) * y);
    }
    kire_motion m;
    kire_fit_info info;
    kire_fit_opts o;
    kire_fit_opts_default(&o);
    o.contacts = 0; /* this walker skates: its feet slide with the hips */
    float *w = fit_joints(&lm, &o, &m, &info);
    double y0 = w[1], y1 = w[((size_t)60 * KIRE_J_COUNT) * 3 + 1]; /* both knees straight */
    print_message("rolled landmarks: turned %.1f deg, camera roll %.1f deg, pitch %.1f deg, floor gave back %.1f deg; "
                  "hips %.3f -> %.3f m\n", info.lean_deg, camera_roll(&info), camera_pitch(&info), info.floor_level_deg, y0, y1);
    assert_true(fabs(info.lean_deg - 10) < 3);
    assert_true(fabs(camera_roll(&info)) < 3 && fabs(camera_pitch(&info)) < 3);
    assert_true(fabs(y1 - y0) < 0.05);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
}

/* Moves the picture of frames a..b-1 by dx, dy pixels (a cut in the video: the camera moved). */
static void shift_picture(kire_landmarks *lm, int a, int b, float dx, float dy)
{
    for (int f = a; f < b; f++)
        for (int k = 0; k < KIRE_POSE_N; k++) {
            lm->image[((size_t)f * KIRE_POSE_N + k) * 5] += dx;
            lm->image[((size_t)f * KIRE_POSE_N + k) * 5 + 1] += dy;
        }
}

/* The most pixels the fitted hips (the midpoint of the skeleton's hip points, kire_fit_hip_points) of
 * frames a..b-1 lie off the picture's, each frame seen by its shot's camera (kire_fit_camera_at). */
static double hips_off_picture(const kire_landmarks *lm, const float *w, const kire_fit_info *info, int a, int b)
{
    double off = 0;
    for (int f = a; f < b; f++) {
        float px[2], hp[2][3];
        kire_camera cam;
        kire_fit_camera_at(info, f / 30.0, &cam);
        kire_fit_hip_points(&w[(size_t)f * KIRE_J_COUNT * 3], hp);
        const float hip[3] = {0.5f * (hp[0][0] + hp[1][0]), 0.5f * (hp[0][1] + hp[1][1]), 0.5f * (hp[0][2] + hp[1][2])};
        assert_true(kire_camera_project(&cam, hip, px));
        const float *l = &lm->image[((size_t)f * KIRE_POSE_N + KIRE_LM_LEFT_HIP) * 5], *r = &lm->image[((size_t)f * KIRE_POSE_N + KIRE_LM_RIGHT_HIP) * 5];
        off = fmax(off, hypot(px[0] - 0.5 * (l[0] + r[0]), px[1] - 0.5 * (l[1] + r[1])));
    }
    return off;
}

/* How far the hips move over the floor (m) from frame f - 1 to f. */
static double hips_step(const float *w, int f)
{
    const float *a = &w[(size_t)(f - 1) * KIRE_J_COUNT * 3], *b = &w[(size_t)f * KIRE_J_COUNT * 3];
    return hypot(b[0] - a[0], b[2] - a[2]);
}

/* A cut (the picture jumps 250 px, 2.7 torso lengths, at frame 45): two shots, each solved as if alone
 * (nothing smeared across: the first shot's joints as when the clip ends at the cut, but for the floor
 * and bones both shots share), and the hips on the picture on both sides. A jump that comes back
 * within 0.1 s is a glitch, not a cut. */
static void test_fit_solves_shots_apart(void **state)
{
    (void)state;
    kire_landmarks lm, alone;
    make_standing_pair(&lm, &alone, 90);
    shift_picture(&lm, 45, 90, 250, 0);
    for (int f = 45; f < 90; f++) alone.present[f] = 0;
    kire_motion m, ma;
    kire_fit_info info, ia;
    float *w = fit_joints(&lm, NULL, &m, &info), *wa = fit_joints(&alone, NULL, &ma, &ia);
    double worst = 0, off = hips_off_picture(&lm, w, &info, 35, 55), step = hips_step(w, 45);
    for (size_t i = 0; i < (size_t)45 * KIRE_J_COUNT; i++) worst = fmax(worst, joint_dist(w, wa, i));
    print_message("cut: first shot %.4f m from its solve alone at worst; hips %.1f px off the picture near the cut, "
                  "%.3f m over the floor at it (the second shot moved %.2f m)\n", worst, off, step, info.shot_shift[0][0]);
    assert_int_equal(info.cuts, 1);
    assert_near(info.cut_time[0], 45 / 30.0, 1e-9);
    assert_int_equal(ia.cuts, 0);
    assert_true(worst < 0.02); /* 0.57 m and 107 px with the shots smoothed as one */
    assert_true(off < 5);
    assert_true(step < 0.02); /* a person standing: no leap at the cut (1.34 m before shots were continued) */
    assert_true(fabs(info.shot_shift[0][0]) > 1);
    free(w), free(wa);
    kire_motion_free(&m), kire_motion_free(&ma);
    /* The same jump for three frames only: no cut. */
    shift_picture(&lm, 48, 90, -250, 0);
    w = fit_joints(&lm, NULL, &m, &info);
    assert_int_equal(info.cuts, 0);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm), kire_landmarks_free(&alone);
}

/* The heading (degrees about Y) of the fitted hips' left-to-right line at frame f. */
static double hips_heading_deg(const float *w, int f)
{
    const float *l = &w[((size_t)f * KIRE_J_COUNT + KIRE_J_LUPLEG) * 3], *r = &w[((size_t)f * KIRE_J_COUNT + KIRE_J_RUPLEG) * 3];
    return atan2(-(l[2] - r[2]), l[0] - r[0]) * 180 / M_PI;
}

/* A cut to a camera 40 degrees round the person (their world landmarks turned by that, the picture
 * moved): the second shot is turned back, so the body faces on as it faced before the cut instead of
 * spinning 40 degrees in a frame, and its hips still lie on its picture through its own camera. */
static void test_fit_turns_a_shot_to_face_on(void **state)
{
    (void)state;
    kire_landmarks lm;
    make_in_place(&lm, 90, &g_walk, 0);
    shift_picture(&lm, 45, 90, 250, 0);
    double a = 40 * M_PI / 180;
    for (size_t i = (size_t)45 * KIRE_POSE_N; i < (size_t)90 * KIRE_POSE_N; i++) {
        float *p = &lm.world[i * 3], x = p[0], z = p[2];
        p[0] = (float)(cos(a) * x + sin(a) * z), p[2] = (float)(-sin(a) * x + cos(a) * z);
    }
    kire_motion m;
    kire_fit_info info;
    float *w = fit_joints(&lm, NULL, &m, &info);
    double before = 0, after = 0;
    for (int f = 0; f < 5; f++) before += hips_heading_deg(w, 40 + f) / 5, after += hips_heading_deg(w, 45 + f) / 5;
    double off = fmax(hips_off_picture(&lm, w, &info, 30, 44), hips_off_picture(&lm, w, &info, 45, 60));
    print_message("a shot seen from 40 deg round: hips heading %.1f -> %.1f deg at the cut, the shot turned %.1f deg; "
                  "hips %.1f px off the picture\n", before, after, info.shot_turn_deg[0], off);
    assert_int_equal(info.cuts, 1);
    assert_true(fabs(after - before) < 5);
    assert_true(fabs(fabs(info.shot_turn_deg[0]) - 40) < 8);
    assert_true(off < 5);
    assert_true(hips_step(w, 45) < 0.02);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
}

/* A cut to a camera that looks up at the person from further below (the picture 250 px higher, 2.7
 * torso lengths: someone on a roof, or the next shot filmed from the ground): each shot stands on its
 * own floor — the feet and hips as high over it on both sides of the cut — and the hips lie on each
 * shot's picture through its own camera. */
static void test_fit_stands_each_shot_on_its_floor(void **state)
{
    (void)state;
    kire_landmarks lm;
    make_in_place(&lm, 90, &g_walk, 0);
    shift_picture(&lm, 45, 90, 0, -250);
    kire_motion m;
    kire_fit_info info;
    float *w = fit_joints(&lm, NULL, &m, &info);
    double hips[2] = {0, 0}, ankle[2] = {0, 0};
    for (int f = 0; f < 90; f++) {
        hips[f >= 45] += w[(size_t)f * KIRE_J_COUNT * 3 + 1] / 45;
        ankle[f >= 45] += w[((size_t)f * KIRE_J_COUNT + KIRE_J_LFOOT) * 3 + 1] / 45;
    }
    double off = fmax(hips_off_picture(&lm, w, &info, 30, 44), hips_off_picture(&lm, w, &info, 46, 60));
    print_message("shots on their floors: hips %.3f / %.3f m, left ankle %.3f / %.3f m high; the second shot moved "
                  "%.2f m down; hips %.1f px off the picture\n", hips[0], hips[1], ankle[0], ankle[1], -info.shot_shift[0][1], off);
    assert_int_equal(info.cuts, 1);
    assert_true(fabs(hips[1] - hips[0]) < 0.03); /* 1.34 m apart on one floor for the clip */
    assert_true(fabs(ankle[1] - ankle[0]) < 0.02 && ankle[0] > 0 && ankle[0] < 0.15);
    assert_true(info.shot_shift[0][1] < -0.5);
    assert_true(off < 5);
    assert_true(hips_step(w, 45) < 0.02);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
    /* More cuts than kire_fit_info lists (the picture jumping back and forth every 0.4 s): the shots
     * after the last listed one move with it, so every frame still lies on its camera's picture. */
    make_in_place(&lm, 480, &g_walk, 0);
    for (int f = 12; f < 480; f += 24) shift_picture(&lm, f, f + 12 < 480 ? f + 12 : 480, 250, 0);
    w = fit_joints(&lm, NULL, &m, &info);
    off = hips_off_picture(&lm, w, &info, 0, 480);
    print_message("%d cuts: hips %.1f px off the picture at most\n", info.cuts, off);
    assert_true(info.cuts > KIRE_FIT_CUTS_LISTED);
    assert_true(off < 5);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
}

/* The legs are smoothed harder than the arms (their landmarks tremble
 * most), but a kick (the foot at 7-8 m/s) keeps its speed. */
static void test_fit_keeps_a_kick(void **state)
{
    (void)state;
    kire_landmarks lm;
    make_in_place(&lm, 75, &g_kick, 1.0);
    kire_motion m;
    kire_fit_info info;
    float *w = fit_joints(&lm, NULL, &m, &info);
    double in = peak_speed(lm.world, 75, KIRE_POSE_N * 3, KIRE_LM_RIGHT_ANKLE, KIRE_LM_RIGHT_HIP);
    double out = peak_speed(w, 75, KIRE_J_COUNT * 3, KIRE_J_RFOOT, KIRE_J_RUPLEG);
    print_message("kick: ankle peak %.3f m/frame in the landmarks, %.3f fitted (%.2f)\n", in, out, out / in);
    assert_int_equal(info.cuts, 0); /* fast, not a jump across the picture */
    assert_true(in > 0.15);
    assert_true(out > 0.9 * in && out < 1.1 * in);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
}

/* Mean |third difference| of joint j relative to the hips over n frames (m/frame^3). */
static double joint_jitter(const float *w, int n, int j)
{
    double s = 0;
    for (int f = 0; f + 3 < n; f++) {
        double v = 0;
        for (int d = 0; d < 3; d++) {
            double p[4];
            for (int e = 0; e < 4; e++)
                p[e] = w[((size_t)(f + e) * KIRE_J_COUNT + j) * 3 + d] - w[((size_t)(f + e) * KIRE_J_COUNT) * 3 + d];
            double jk = -p[0] + 3 * p[1] - 3 * p[2] + p[3];
            v += jk * jk;
        }
        s += sqrt(v);
    }
    return s / (n - 3);
}

/* Mean |third difference| of all joints relative to the hips (m/frame^3). */
static double jitter(const float *w, int n)
{
    double s = 0;
    for (int j = 1; j < KIRE_J_COUNT; j++) s += joint_jitter(w, n, j);
    return s / (KIRE_J_COUNT - 1);
}

static void test_fit_removes_jitter(void **state)
{
    (void)state;
    kire_landmarks lm, noisy;
    make_standing_pair(&lm, &noisy, 120);
    unsigned seed = 7;
    for (size_t i = 0; i < (size_t)120 * KIRE_POSE_N; i++) {
        for (int c = 0; c < 3; c++) noisy.world[i * 3 + c] += (float)(0.015 * ((rand_r(&seed) / (double)RAND_MAX) * 2 - 1));
        for (int c = 0; c < 2; c++) noisy.image[i * 5 + c] += (float)(3 * ((rand_r(&seed) / (double)RAND_MAX) * 2 - 1));
    }
    kire_fit_opts pf;
    kire_fit_opts_default(&pf);
    pf.solver = KIRE_FIT_PER_FRAME;
    kire_motion m0, m1, m2;
    kire_fit_info i0, i1, i2;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&noisy, NULL, &m1, &i1), *w2 = fit_joints(&noisy, &pf, &m2, &i2);
    double j0 = jitter(w0, 120), j1 = jitter(w1, 120), j2 = jitter(w2, 120);
    print_message("jitter mm/frame^3: clean %.2f, noisy per-frame %.2f, noisy whole-clip %.2f\n", 1000 * j0, 1000 * j2, 1000 * j1);
    assert_true(j1 < j2 / 3);
    assert_true(j1 < 2 * j0 + 0.001);
    double err = 0;
    for (size_t i = 0; i < (size_t)120 * KIRE_J_COUNT; i++) err += joint_dist(w0, w1, i) / (120 * KIRE_J_COUNT);
    print_message("mean joint distance from the clean fit: %.4f m\n", err);
    assert_true(err < 0.03);
    free(w0), free(w1), free(w2);
    kire_motion_free(&m0), kire_motion_free(&m1), kire_motion_free(&m2);
    kire_landmarks_free(&lm), kire_landmarks_free(&noisy);
}


/* BlazePose's limbs come out a few per cent longer or shorter from frame to frame: here the waving
 * left arm, held nearly straight (its wrist up to 1.9 m/s), has its forearm, and the right leg,
 * bending and straightening at 1.5 Hz, its shin, up to 3 % longer or shorter (world landmarks; the
 * picture is clean). Two-bone IK puts the elbow and the knee where the reach says, and near full
 * reach a millimetre of reach is centimetres of bend: fitted that way, the elbow trembled more than
 * the wrist and the knee than the ankle (mm/frame^3: 3.73 against 3.47, 1.86 against 1.29). The
 * whole-clip solve smooths the first solve's elbows and knees and aims the limbs through them:
 * neither may tremble more than its limb's end (now 1.34 against 4.05, 0.84 against 0.97). */
static void test_fit_steadies_elbows_and_knees(void **state)
{
    (void)state;
    kire_landmarks lm;
    g_walk = 0, g_elbow = 0.15, g_knee_hz = 1.5;
    make_landmarks(&lm, 120);
    g_walk = 0.5, g_elbow = 0.7, g_knee_hz = 0.5;
    unsigned seed = 11;
    for (int f = 0; f < 120; f++) {
        float *w = &lm.world[(size_t)f * KIRE_POSE_N * 3];
        static const int fore[4] = {KIRE_LM_LEFT_WRIST, KIRE_LM_LEFT_PINKY, KIRE_LM_LEFT_INDEX, KIRE_LM_LEFT_THUMB};
        static const int shin[3] = {KIRE_LM_RIGHT_ANKLE, KIRE_LM_RIGHT_HEEL, KIRE_LM_RIGHT_FOOT_INDEX};
        double sa = 1 + 0.03 * ((rand_r(&seed) / (double)RAND_MAX) * 2 - 1), sl = 1 + 0.03 * ((rand_r(&seed) / (double)RAND_MAX) * 2 - 1);
        for (int c = 0; c < 3; c++) {
            const float el = w[KIRE_LM_LEFT_ELBOW * 3 + c], kn = w[KIRE_LM_RIGHT_KNEE * 3 + c];
            for (int k = 0; k < 4; k++) w[fore[k] * 3 + c] = (float)(el + sa * (w[fore[k] * 3 + c] - el));
            for (int k = 0; k < 3; k++) w[shin[k] * 3 + c] = (float)(kn + sl * (w[shin[k] * 3 + c] - kn));
        }
    }
    kire_fit_opts o;
    kire_fit_opts_default(&o);
    o.contacts = 0; /* the right foot swings without leaving the floor's height: planted, it would stand still */
    kire_motion m;
    kire_fit_info info;
    float *w = fit_joints(&lm, &o, &m, &info);
    double elbow = joint_jitter(w, 120, KIRE_J_LFOREARM), wrist = joint_jitter(w, 120, KIRE_J_LHAND);
    double knee = joint_jitter(w, 120, KIRE_J_RLEG), ankle = joint_jitter(w, 120, KIRE_J_RFOOT);
    print_message("jitter mm/frame^3: elbow %.2f, wrist %.2f; knee %.2f, ankle %.2f\n", 1000 * elbow, 1000 * wrist, 1000 * knee, 1000 * ankle);
    assert_true(elbow < wrist);
    assert_true(knee < ankle);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
}

/* BlazePose's depth is its weakest dimension: here the waving left arm's forearm (elbow to wrist
 * and the hand's points) points 0.3 times as far toward the camera as it does, at its own length,
 * in the world landmarks; the picture is right. Pulled across its ray alone the wrist kept that
 * depth; moved toward where its bone has its length on its ray, it comes back toward the clean
 * fit's. */
static void test_fit_puts_the_forearm_at_its_depth(void **state)
{
    (void)state;
    kire_landmarks lm, flat;
    make_standing_pair(&lm, &flat, 90);
    for (int f = 0; f < 90; f++) {
        float *w = &flat.world[(size_t)f * KIRE_POSE_N * 3];
        const float *e = &w[KIRE_LM_LEFT_ELBOW * 3];
        static const int fore[4] = {KIRE_LM_LEFT_WRIST, KIRE_LM_LEFT_PINKY, KIRE_LM_LEFT_INDEX, KIRE_LM_LEFT_THUMB};
        for (int k = 0; k < 4; k++) {
            float *p = &w[fore[k] * 3];
            double d[3] = {p[0] - e[0], p[1] - e[1], p[2] - e[2]}, l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            d[2] *= 0.3; /* BlazePose's z: away from the camera */
            double s = l / sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            for (int c = 0; c < 3; c++) p[c] = (float)(e[c] + s * d[c]);
        }
    }
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&flat, NULL, &m1, &i1);
    double wrist = 0, elbow = 0;
    for (int f = 0; f < 90; f++) {
        wrist += joint_dist(w0, w1, (size_t)f * KIRE_J_COUNT + KIRE_J_LHAND) / 90;
        elbow += joint_dist(w0, w1, (size_t)f * KIRE_J_COUNT + KIRE_J_LFOREARM) / 90;
    }
    print_message("forearm flattened in depth: the wrist %.1f mm from the clean fit's on average, the elbow %.1f\n", 1000 * wrist, 1000 * elbow);
    assert_true(wrist < 0.085); /* 106 mm across the ray alone; 73 now, half way along it by the default weight */
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&flat);
}

/* BlazePose's depth flips where a bone points toward the camera: here, for 5 frames (0.17 s), the
 * waving left arm's forearm (the wrist and the hand's points) points as far away from the camera as
 * it points toward it, about the elbow, in the world landmarks; the picture is right. A forearm
 * turning from front to back passes through the picture's plane: taken frame by frame, the nearer
 * depth to BlazePose's followed the flip and the wrist jumped 307 mm behind where it was and back;
 * the depth chosen over the clip stays in front, and the wrist is pulled half way there (the
 * reprojection weight) from BlazePose's: 144 mm. */
static void test_fit_keeps_a_forearm_from_flipping(void **state)
{
    (void)state;
    kire_landmarks lm, flip;
    make_standing_pair(&lm, &flip, 90);
    double depth = 0;
    for (int f = 40; f < 45; f++) {
        float *w = &flip.world[(size_t)f * KIRE_POSE_N * 3];
        const float *e = &w[KIRE_LM_LEFT_ELBOW * 3];
        static const int fore[4] = {KIRE_LM_LEFT_WRIST, KIRE_LM_LEFT_PINKY, KIRE_LM_LEFT_INDEX, KIRE_LM_LEFT_THUMB};
        depth += fabsf(w[KIRE_LM_LEFT_WRIST * 3 + 2] - e[2]) / 5;
        for (int k = 0; k < 4; k++) w[fore[k] * 3 + 2] = 2 * e[2] - w[fore[k] * 3 + 2]; /* z: away from the camera */
    }
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&flip, NULL, &m1, &i1);
    double off = 0;
    for (int f = 40; f < 45; f++) off = fmax(off, joint_dist(w0, w1, (size_t)f * KIRE_J_COUNT + KIRE_J_LHAND));
    print_message("forearm flipped in depth for 5 frames (the wrist %.0f mm from the elbow's depth): the wrist "
                  "at most %.1f mm from the clean fit's\n", 1000 * depth, 1000 * off);
    assert_true(depth > 0.1);
    assert_true(off < 0.2);
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&flip);
}

/* kire_score's hand turn jitter (degrees/frame^3) of a left hand: the wrist and the tip at frame f at
 * wrist[f * ws] and tip[f * ts]; both hands of the scored track are that hand. */
static double hand_turn_jitter(const float *wrist, size_t ws, const float *tip, size_t ts, int F)
{
    kire_track3d t;
    memset(&t, 0, sizeof t);
    t.n_frames = F;
    t.fps = 30;
    t.pos = calloc((size_t)F * KIRE_SCORE_J * 3, sizeof(float));
    t.valid = malloc((size_t)F);
    t.hand_tip = malloc((size_t)F * 6 * sizeof(float));
    memset(t.valid, 1, (size_t)F);
    for (int f = 0; f < F; f++)
        for (int side = 0; side < 2; side++)
            for (int c = 0; c < 3; c++) {
                t.pos[((size_t)f * KIRE_SCORE_J + 8 + side) * 3 + c] = wrist[f * ws + c]; /* the score's wrists */
                t.hand_tip[((size_t)f * 2 + side) * 3 + c] = tip[f * ts + c];
            }
    kire_score s;
    kire_error err;
    if (kire_score_tracks(&t, &t, &s, &err)) fail_msg("%s", err.msg);
    kire_track3d_free(&t);
    return s.hand_turn_jitter_deg;
}

/* The fitted left hand's turn jitter: its joint to its End Site. */
static double fitted_hand_turn_jitter(const kire_motion *m)
{
    const int J = m->skel.n_joints, F = m->n_frames;
    float *wp = malloc((size_t)F * J * 3 * sizeof(float)), *wr = malloc((size_t)F * J * 4 * sizeof(float));
    float *ep = malloc((size_t)F * J * 3 * sizeof(float));
    kire_motion_fk(m, wp, wr);
    kire_motion_fk_ends(m, wp, wr, ep);
    double j = hand_turn_jitter(&wp[KIRE_J_LHAND * 3], (size_t)J * 3, &ep[KIRE_J_LHAND * 3], (size_t)J * 3, F);
    free(wp), free(wr), free(ep);
    return j;
}

/* The left arm waving fast (its wrist up to 1.7 m/s), the hand straight along the forearm, and
 * BlazePose's few millimetres of tremble (4 mm) on the index, pinky and thumb points only. The hand
 * is smoothed about its wrist: its turn jitter stays under 3 times the clean landmarks' own (0.18
 * deg/frame^3; 0.40 fitted), and the wrist keeps its speed. Smoothed with the arm, the hand's points
 * kept the fast arm's cutoff, and over the 8 cm from the wrist their tremble was a hand turning
 * 1.01 deg/frame^3. */
static void test_fit_steadies_a_trembling_hand(void **state)
{
    (void)state;
    kire_landmarks lm, noisy;
    make_standing_pair(&lm, &noisy, 120);
    unsigned seed = 11;
    for (int f = 0; f < 120; f++)
        for (int k = KIRE_LM_LEFT_PINKY; k <= KIRE_LM_RIGHT_THUMB; k++)
            for (int c = 0; c < 3; c++)
                noisy.world[((size_t)f * KIRE_POSE_N + k) * 3 + c] += (float)(0.004 * ((rand_r(&seed) / (double)RAND_MAX) * 2 - 1));
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&noisy, NULL, &m1, &i1);
    float *knuckles = malloc((size_t)120 * 3 * sizeof(float)); /* the clean landmarks' own hand: index and pinky's midpoint */
    for (int f = 0; f < 120; f++)
        for (int c = 0; c < 3; c++)
            knuckles[f * 3 + c] = 0.5f * (lm.world[((size_t)f * KIRE_POSE_N + KIRE_LM_LEFT_INDEX) * 3 + c] +
                                          lm.world[((size_t)f * KIRE_POSE_N + KIRE_LM_LEFT_PINKY) * 3 + c]);
    double jt = hand_turn_jitter(&lm.world[KIRE_LM_LEFT_WRIST * 3], KIRE_POSE_N * 3, knuckles, 3, 120);
    double j0 = fitted_hand_turn_jitter(&m0), j1 = fitted_hand_turn_jitter(&m1);
    free(knuckles);
    double v0 = peak_speed(w0, 120, KIRE_J_COUNT * 3, KIRE_J_LHAND, KIRE_J_HIPS), v1 = peak_speed(w1, 120, KIRE_J_COUNT * 3, KIRE_J_LHAND, KIRE_J_HIPS);
    print_message("hand turn jitter deg/frame^3: landmarks %.3f, fitted clean %.3f, trembling %.3f; wrist peak %.3f / %.3f m/frame\n", jt, j0, j1, v0, v1);
    assert_true(v0 > 0.05); /* a fast arm */
    assert_true(j1 < 3 * jt);
    assert_true(fabs(v1 - v0) < 0.02 * v0);
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&noisy);
}

/* The frame solver (frame.c) on a leg held straight, BlazePose's tremble
 * about it: the ankle target 0.5 % beyond the leg's reach one frame, 0.5 %
 * short the next, the knee target wobbling 3 mm either side of the line.
 * A two-bone IK stopping hard at full reach snaps the knee between
 * straight and bent (0.5 % short of full reach is a 10 degree bend), and
 * one taking the bend's side from the hint alone swings it from side to
 * side: 4.5 cm a frame with neither softening. The knee must move under
 * 3.5 cm a frame and keep forward. */
static void test_fit_straight_leg_does_not_snap(void **state)
{
    (void)state;
    kire_body b;
    kire_body_default(&b);
    kire_skeleton sk;
    kire_error err;
    assert_int_equal(kire_skeleton_make(&b, &sk, &err), KIRE_OK);
    double reach = b.thigh + b.shin, worst = 0, back = 1e9, miss = 0;
    kire_frame_solver fs;
    memset(&fs, 0, sizeof fs);
    fs.ik = 1;
    v3 last = V(0, 0, 0);
    for (int f = 0; f < 40; f++) {
        v3 T[KIRE_POSE_N];
        for (int k = 0; k < KIRE_POSE_N; k++) T[k] = V(0, 1.4, 0.05); /* the head */
        T[KIRE_LM_LEFT_HIP] = V(b.hip_half, 0.93, 0), T[KIRE_LM_RIGHT_HIP] = V(-b.hip_half, 0.93, 0);
        T[KIRE_LM_LEFT_SHOULDER] = V(b.shoulder_half, 1.43, 0), T[KIRE_LM_RIGHT_SHOULDER] = V(-b.shoulder_half, 1.43, 0);
        T[KIRE_LM_LEFT_EAR] = V(0.07, 1.6, 0), T[KIRE_LM_RIGHT_EAR] = V(-0.07, 1.6, 0), T[KIRE_LM_NOSE] = V(0, 1.6, 0.1);
        for (int side = 0; side < 2; side++) {
            double x = side ? -b.hip_half : b.hip_half, stretch = side ? 0.9 : (f % 2 ? 1.005 : 0.995);
            T[side ? 26 : 25] = V(x + (f % 3 - 1) * 0.003, 0.93 - 0.5 * stretch * reach, 0.002);
            T[side ? 28 : 27] = V(x, 0.93 - stretch * reach, 0);
            T[side ? 30 : 29] = V(x, 0.93 - stretch * reach - 0.05, -0.05);
            T[side ? 32 : 31] = V(x, 0.93 - stretch * reach - 0.07, 0.14);
            double sx = side ? -1 : 1; /* arms hanging, a little bent */
            T[side ? 14 : 13] = V(sx * (b.shoulder_half + 0.02), 1.43 - b.upper_arm, -0.03);
            T[side ? 16 : 15] = V(sx * (b.shoulder_half + 0.03), 1.43 - b.upper_arm - b.forearm * 0.95, 0.05);
            T[side ? 18 : 17] = T[side ? 20 : 19] = T[side ? 22 : 21] = V(sx * (b.shoulder_half + 0.03), 1.43 - b.upper_arm - b.forearm - 0.08, 0.06);
            T[side ? 18 : 17].x -= sx * 0.03;
        }
        m3 W[KIRE_J_COUNT];
        v3 P[KIRE_J_COUNT];
        kire_fit_solve_frame(T, &sk, &fs, W, P);
        v3 knee = P[KIRE_J_LLEG];
        if (f > 0) worst = fmax(worst, len(sub(knee, last)));
        back = fmin(back, knee.z - 0.5 * (P[KIRE_J_LUPLEG].z + P[KIRE_J_LFOOT].z));
        miss = fmax(miss, len(sub(P[KIRE_J_LFOOT], T[27])));
        last = knee;
    }
    print_message("straight leg, target +-0.5 %% of its reach: the knee moves %.1f cm a frame at most, %.1f cm forward at least; "
                  "the ankle %.1f mm from its target at most\n", 100 * worst, 100 * back, 1000 * miss);
    kire_skeleton_free(&sk);
    assert_true(worst < 0.035);
    assert_true(back > 0);
    assert_true(miss < 0.01); /* the ankle still reaches (within 1 cm) */
}

/* Mean horizontal speed of a joint over frames a..b (m/frame). */
static double slide(const float *w, int j, int a, int b)
{
    double s = 0;
    for (int f = a; f < b; f++) {
        const float *p = &w[((size_t)f * KIRE_J_COUNT + j) * 3], *q = &w[((size_t)(f + 1) * KIRE_J_COUNT + j) * 3];
        s += hypot(q[0] - p[0], q[2] - p[2]);
    }
    return s / (b - a);
}

/* A walk toward the camera as BlazePose sees it: its depth does not see
 * the stride (in the world landmarks both feet move with the hips), but
 * the picture does. With the left foot standing still in the picture, it
 * is planted; with it swinging toward the camera (moving in the picture at
 * twice the body's rate, slowly: 0.3 body heights a second, while the right
 * foot stands still in it), it must not be locked. Standing is measured
 * up to 10 frames before the picture lets the foot go: its next footprint
 * lies 1.4 m on (the body came closer meanwhile), which takes it 0.23 s at
 * SWING_MPS, so it leaves this one 3 frames early (space_footprints). */
static double left_ankle_toward_camera(int swing)
{
    kire_landmarks lm;
    g_walk = 0, g_depth = 1.2;
    make_landmarks(&lm, 60);
    g_walk = 0.5, g_depth = 0;
    const int a = 15, b = 45;
    for (int f = a; f < b; f++)
        for (int k = 27; k <= 32; k++) {
            float *p = &lm.image[((size_t)f * KIRE_POSE_N + k) * 5];
            const float *p0 = &lm.image[((size_t)a * KIRE_POSE_N + k) * 5];
            int moves = swing && k % 2; /* the left foot: 27, 29, 31 */
            for (int c = 0; c < 2; c++) p[c] = moves ? p0[c] + 2 * (p[c] - p0[c]) : p0[c];
        }
    kire_motion m;
    kire_fit_info fi;
    float *w = fit_joints(&lm, NULL, &m, &fi);
    double s = slide(w, KIRE_J_LFOOT, a + 5, b - 10);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
    return s;
}

/* A walk across the picture at 0.9 m/s whose world landmarks do not see
 * the stride (both feet move with the hips), the left foot standing still
 * in the picture for frames 10-24 and 40-54 and swinging between at twice
 * the body's rate: its two footprints lie 0.8 m apart and the swing must
 * carry it from one to the other. Returns the largest change of the
 * fitted left ankle's speed from one frame to the next over frames 15-50
 * (m/frame^2). */
static double left_ankle_step_jolt(void)
{
    kire_landmarks lm;
    g_walk = 0.9;
    make_landmarks(&lm, 65);
    g_walk = 0.5;
    for (int f = 10; f < 65; f++)
        for (int k = 27; k <= 31; k += 2) { /* the left foot: 27, 29, 31 */
            float *p = &lm.image[((size_t)f * KIRE_POSE_N + k) * 5];
            const float *p10 = &lm.image[((size_t)10 * KIRE_POSE_N + k) * 5], *p25 = &lm.image[((size_t)25 * KIRE_POSE_N + k) * 5];
            const float *pg = &lm.image[((size_t)(f < 25 ? 25 : f < 40 ? f : 39) * KIRE_POSE_N + k) * 5];
            for (int c = 0; c < 2; c++) p[c] = p10[c] + 2 * (pg[c] - p25[c]);
        }
    kire_motion m;
    kire_fit_info fi;
    float *w = fit_joints(&lm, NULL, &m, &fi);
    double jolt = 0, last = 0;
    for (int f = 15; f < 50; f++) {
        const float *p = &w[((size_t)f * KIRE_J_COUNT + KIRE_J_LFOOT) * 3], *q = p + KIRE_J_COUNT * 3;
        double s = hypot(q[0] - p[0], q[2] - p[2]);
        if (f > 15) jolt = fmax(jolt, fabs(s - last));
        last = s;
    }
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
    return jolt;
}

/* The lock eases out of one footprint and into the next over the whole
 * swing: the foot speeds up and slows down (its speed changed by 95
 * mm/frame between two frames with locks eased over 0.1 s, by 46 now). */
static void test_fit_swings_from_footprint_to_footprint(void **state)
{
    (void)state;
    double jolt = left_ankle_step_jolt();
    print_message("from one footprint to the next: the ankle's speed changes by %.1f mm/frame at most\n", 1000 * jolt);
    assert_true(jolt < 0.065);
}

/* A walk toward the camera as BlazePose can see it: the left foot standing
 * still in the picture through most of its step, then on to its next place
 * in 3 frames and standing there (in the world landmarks it moves with the
 * hips). Its two footprints lie far apart (the body came 1.2 m/s closer
 * meanwhile; on the walk from the front they came out 0.8 m apart with 3
 * frames between, and the foot leapt 0.57 m in a frame): it must go over
 * at under 6 m/s (6.6 with the two footprints' easings taken frame by frame
 * whichever was stronger, or blended but not spaced). */
static void test_fit_takes_time_between_footprints(void **state)
{
    (void)state;
    kire_landmarks lm;
    g_walk = 0, g_depth = 1.2;
    make_landmarks(&lm, 75);
    g_walk = 0.5, g_depth = 0;
    for (int f = 10; f < 75; f++)
        for (int k = 27; k <= 31; k += 2) { /* the left foot held at frame 10's place, then at frame 53's */
            float *p = &lm.image[((size_t)f * KIRE_POSE_N + k) * 5];
            const float *p10 = &lm.image[((size_t)10 * KIRE_POSE_N + k) * 5], *p53 = &lm.image[((size_t)53 * KIRE_POSE_N + k) * 5];
            double u = f <= 50 ? 0 : f >= 53 ? 1 : (f - 50) / 3.0;
            for (int c = 0; c < 2; c++) p[c] = (float)(p10[c] + u * (p53[c] - p10[c]));
        }
    kire_motion m;
    kire_fit_info fi;
    float *w = fit_joints(&lm, NULL, &m, &fi);
    double fastest = 0;
    for (int f = 12; f < 72; f++) {
        const float *p = &w[((size_t)f * KIRE_J_COUNT + KIRE_J_LFOOT) * 3], *q = p + KIRE_J_COUNT * 3;
        fastest = fmax(fastest, hypot(q[0] - p[0], q[2] - p[2]) * 30);
    }
    print_message("walk toward the camera, the left foot 3 frames between footprints in the picture: at most %.1f m/s\n", fastest);
    assert_true(fastest < 6.0);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
}

/* How far (m, over the floor) the left ankle strays from where it stood while the right leg kicks
 * (0.8 to 1.2 s) and the left foot's landmarks, seen at `vis`, drift 15 cm up and 15 cm across toward
 * it and back (in the picture and the world), as BlazePose's do for a standing foot lost behind the
 * other leg (the salsa from the front: its points 45 px up and across with the stepping leg, 14 cm
 * up in the world, seen at 0.2 to 0.5). */
static double left_foot_strays(float vis)
{
    kire_landmarks lm;
    make_in_place(&lm, 60, &g_kick, 0.8);
    const double f_px = px_a_metre();
    for (int f = 26; f < 38; f++)
        for (int k = 27; k <= 31; k += 2) { /* 15 cm up and 15 cm across toward the right foot, and back */
            double u = sin(M_PI * (f - 26) / 12.0);
            float *im = &lm.image[((size_t)f * KIRE_POSE_N + k) * 5], *wo = &lm.world[((size_t)f * KIRE_POSE_N + k) * 3];
            wo[0] -= (float)(0.15 * u), wo[1] -= (float)(0.15 * u);
            im[0] -= (float)(0.15 * u * f_px), im[1] -= (float)(0.15 * u * f_px), im[3] = vis;
        }
    kire_motion m;
    kire_fit_info fi;
    float *w = fit_joints(&lm, NULL, &m, &fi);
    const float *p0 = &w[((size_t)20 * KIRE_J_COUNT + KIRE_J_LFOOT) * 3];
    double most = 0;
    for (int f = 20; f < 44; f++) {
        const float *p = &w[((size_t)f * KIRE_J_COUNT + KIRE_J_LFOOT) * 3];
        most = fmax(most, hypot(p[0] - p0[0], p[2] - p0[2]));
    }
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
    return most;
}

/* A planted foot that BlazePose stops seeing while the other foot is off the floor stays where it
 * stood (0.2 mm; 17.9 without the hold, let go as its landmarks rose); seen, the same drift is a
 * step and the foot goes with it (57 mm). */
static void test_fit_holds_an_unseen_planted_foot(void **state)
{
    (void)state;
    double unseen = left_foot_strays(0.45f), seen = left_foot_strays(0.99f);
    print_message("right kick, the standing left foot's landmarks drifting with it: the ankle strays %.1f mm seen at 0.45, "
                  "%.1f mm seen at 0.99\n", 1000 * unseen, 1000 * seen);
    assert_true(unseen < 0.005);
    assert_true(seen > 0.03);
}

/* Mean place over the floor (X, Z; m) of joint j over frames [a, b). */
static void joint_place(const float *w, int j, int a, int b, double out[2])
{
    out[0] = out[1] = 0;
    for (int f = a; f < b; f++) {
        const float *p = &w[((size_t)f * KIRE_J_COUNT + j) * 3];
        out[0] += p[0] / (b - a), out[1] += p[2] / (b - a);
    }
}

/* Standing in place, the left foot steps 15 cm out (frames 30 to 34, in the picture and the world)
 * without lifting and stands there: a shuffle. How far the fitted left ankle moved over the floor
 * from where it stood (mean of frames 10-25) to where it stands (45-70), and *slide: its mean speed
 * there (m/frame). */
static double left_foot_shuffle(double *slide_out)
{
    kire_landmarks lm;
    make_in_place(&lm, 75, &g_kick, -1);
    const double f_px = px_a_metre();
    for (int f = 30; f < 75; f++)
        for (int k = 27; k <= 31; k += 2) {
            double u = f >= 34 ? 1 : (f - 30) / 4.0;
            u = u * u * (3 - 2 * u);
            lm.world[((size_t)f * KIRE_POSE_N + k) * 3] += (float)(0.15 * u);
            lm.image[((size_t)f * KIRE_POSE_N + k) * 5] += (float)(0.15 * u * f_px);
        }
    kire_motion m;
    kire_fit_info fi;
    float *w = fit_joints(&lm, NULL, &m, &fi);
    double was[2], is[2];
    joint_place(w, KIRE_J_LFOOT, 10, 26, was), joint_place(w, KIRE_J_LFOOT, 45, 70, is);
    *slide_out = slide(w, KIRE_J_LFOOT, 45, 70);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
    return hypot(is[0] - was[0], is[1] - was[1]);
}

/* Standing in place, the left foot slides 45 cm out low over the floor (frames 30 to 38: 1.7 m/s,
 * lifted up to 5 cm) and stops dead, in the picture and the world, as a foot lands. The fitted left
 * ankle's mean slide (m/frame) over the first three frames after it landed. */
static double left_foot_landing_slide(void)
{
    kire_landmarks lm;
    make_in_place(&lm, 75, &g_kick, -1);
    const double f_px = px_a_metre();
    for (int f = 30; f < 75; f++)
        for (int k = 27; k <= 31; k += 2) {
            double u = f >= 38 ? 1 : (f - 30) / 8.0, lift = 0.05 * sin(M_PI * u);
            lm.world[((size_t)f * KIRE_POSE_N + k) * 3] += (float)(0.45 * u);
            lm.world[((size_t)f * KIRE_POSE_N + k) * 3 + 1] -= (float)lift; /* y down */
            lm.image[((size_t)f * KIRE_POSE_N + k) * 5] += (float)(0.45 * u * f_px);
            lm.image[((size_t)f * KIRE_POSE_N + k) * 5 + 1] -= (float)(lift * f_px);
        }
    kire_motion m;
    kire_fit_info fi;
    float *w = fit_joints(&lm, NULL, &m, &fi);
    double s = slide(w, KIRE_J_LFOOT, 38, 41);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
    return s;
}

/* How far (degrees) joint b bends on frame f between its bones to a and to c (0: straight). */
static double bend_at(const float *w, int f, int a, int b, int c)
{
    const float *p = &w[((size_t)f * KIRE_J_COUNT + a) * 3], *q = &w[((size_t)f * KIRE_J_COUNT + b) * 3];
    const float *r = &w[((size_t)f * KIRE_J_COUNT + c) * 3];
    v3 u = V(p[0] - q[0], p[1] - q[1], p[2] - q[2]), v = V(r[0] - q[0], r[1] - q[1], r[2] - q[2]);
    return 180 - acos(dot(u, v) / (len(u) * len(v))) * 180 / M_PI;
}

/* Mean flexion (degrees) of the waving left arm's elbow, bent `bend` radians, its forearm up to
 * `shorter` shorter from frame to frame. */
static double left_elbow_bend(double bend, double shorter, double *hand_jitter)
{
    kire_landmarks lm;
    double keep = g_elbow;
    g_elbow = bend, g_fore_short = shorter;
    make_in_place(&lm, 90, &g_kick, -1);
    g_elbow = keep, g_fore_short = 0;
    kire_motion m;
    kire_fit_info fi;
    float *w = fit_joints(&lm, NULL, &m, &fi);
    double sum = 0;
    int frames = m.n_frames;
    for (int f = 0; f < frames; f++) sum += bend_at(w, f, KIRE_J_LARM, KIRE_J_LFOREARM, KIRE_J_LHAND);
    *hand_jitter = fitted_hand_turn_jitter(&m);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
    return sum / frames;
}

/* A nearly straight arm stays nearly straight where BlazePose's forearm comes out shorter than the
 * skeleton's: two-bone IK onto the wrist alone bent it to reach (28.6 degrees on average for a
 * 14-degree bend with the forearm up to 15 % short from frame to frame, 18.5 with it exact; 22.8
 * and 16.6 now), and the hand does not tremble with the reach (its direction taken from the wrist
 * moved to the reach: 0.40 deg/frame^3 against 0.32 with the forearm exact; 0.32 now). */
static void test_fit_keeps_straight_arms_straight(void **state)
{
    (void)state;
    double j0, j1, exact = left_elbow_bend(0.25, 0, &j0), shorter = left_elbow_bend(0.25, 0.15, &j1);
    print_message("elbow bent 14 degrees: %.1f fitted, %.1f with the forearm up to 15 %% short; the hand's turn jitter %.2f / %.2f deg/frame^3\n",
                  exact, shorter, j0, j1);
    assert_true(exact > 10 && exact < 19);
    assert_true(shorter > 10 && shorter < 25.5);
    assert_true(j1 < 1.15 * j0);
}

/* Mean flexion (degrees) of both knees of a person standing with bent knees, feet wandering
 * up and down by `wander` m as BlazePose's do. */
static double crouched_knee_bend(double wander)
{
    kire_landmarks lm;
    g_crouch = 0.6, g_feet_wander = wander;
    make_in_place(&lm, 90, &g_kick, -1);
    g_crouch = 0, g_feet_wander = 0;
    kire_motion m;
    kire_fit_info fi;
    float *w = fit_joints(&lm, NULL, &m, &fi);
    double sum = 0;
    int frames = m.n_frames;
    for (int f = 0; f < frames; f++)
        sum += bend_at(w, f, KIRE_J_LUPLEG, KIRE_J_LLEG, KIRE_J_LFOOT) + bend_at(w, f, KIRE_J_RUPLEG, KIRE_J_RLEG, KIRE_J_RFOOT);
    free(w);
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
    return sum / (2 * frames);
}

/* A planted foot stands on the floor where it stands, not pulled down to the floor under its lowest
 * wanderings, which stretched the legs straight (the knees bent 20 degrees, not 34, with the feet
 * wandering 8 cm; 29 now). */
static void test_fit_keeps_bent_knees_on_the_floor(void **state)
{
    (void)state;
    double still = crouched_knee_bend(0), wander = crouched_knee_bend(0.08);
    print_message("knees bent 34 degrees: %.1f fitted, %.1f with the feet wandering 8 cm\n", still, wander);
    assert_true(still > 31 && still < 38);
    assert_true(wander > 26 && wander < 38);
}

/* A contact takes hold where the foot stops in the picture, not a frame or two later where the
 * smoothed foot comes to rest: the foot does not slide into its footprint (6.2 mm/frame over the
 * three frames after landing while the run took hold where the smoothed foot stopped, 1.7 then, 2.3
 * with the floor where the planted feet stand: the right foot, raised 9 cm at its knee's bend, is
 * planted under the let-go height and tilts the floor). */
static void test_fit_lands_on_time(void **state)
{
    (void)state;
    double s = left_foot_landing_slide();
    print_message("left foot landing at 1.7 m/s: the ankle slides %.1f mm/frame over the next three frames\n", 1000 * s);
    assert_true(s < 0.003);
}

/* A planted foot that moves to a new place without leaving the floor has a new footprint: it goes
 * there and stands still (a run that merged both places held it at neither). */
static void test_fit_follows_a_shuffle(void **state)
{
    (void)state;
    double still, moved = left_foot_shuffle(&still);
    print_message("left foot shuffled 150 mm out: the ankle moved %.1f mm, then slid %.2f mm/frame\n", 1000 * moved, 1000 * still);
    assert_true(moved > 0.12 && moved < 0.18);
    assert_true(still < 0.0005);
}

static void test_fit_swinging_foot_toward_camera(void **state)
{
    (void)state;
    double planted = left_ankle_toward_camera(0), swinging = left_ankle_toward_camera(1);
    print_message("walk toward the camera: left ankle standing still in the picture %.1f mm/frame, swinging %.1f mm/frame\n",
                  1000 * planted, 1000 * swinging);
    assert_true(planted < 0.005);
    assert_true(swinging > 0.02);
}

/* A contact let go for one frame at 30 fps (BlazePose's doubt, as on the
 * walk toward the camera, where the two runs' footprints lay 0.4 m apart)
 * is one contact; two frames at 30 fps is a lift, two at 60 fps is not;
 * frames before the first run and after the last stay let go. */
static void test_fit_closes_one_frame_contact_gaps(void **state)
{
    (void)state;
    uint8_t a[] = {0, 1, 1, 0, 1, 1, 0, 0, 1, 1, 0};
    const uint8_t a30[] = {0, 1, 1, 1, 1, 1, 0, 0, 1, 1, 0};
    uint8_t b[sizeof a];
    memcpy(b, a, sizeof a);
    kire_fit_close_contact_gaps(a, (int)sizeof a, 30);
    assert_memory_equal(a, a30, sizeof a);
    const uint8_t b60[] = {0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0};
    kire_fit_close_contact_gaps(b, (int)sizeof b, 60);
    assert_memory_equal(b, b60, sizeof b);
}

static void test_fit_plants_feet_and_keeps_jumps(void **state)
{
    (void)state;
    kire_landmarks lm;
    g_walk = 0;
    g_slide = 0.03; /* the planted left foot skates 3 cm back and forth */
    make_landmarks(&lm, 90);
    kire_fit_opts pf;
    kire_fit_opts_default(&pf);
    pf.solver = KIRE_FIT_PER_FRAME;
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, &pf, &m0, &i0), *w1 = fit_joints(&lm, NULL, &m1, &i1);
    double s0 = slide(w0, KIRE_J_LFOOT, 10, 80), s1 = slide(w1, KIRE_J_LFOOT, 10, 80);
    print_message("left ankle sliding mm/frame: per-frame %.2f, whole-clip %.2f; %d frames planted\n", 1000 * s0, 1000 * s1,
                  i1.contact_frames);
    assert_true(s0 > 0.004);
    assert_true(s1 < 0.0005);
    assert_true(i1.contact_frames > 60);
    /* Planted on the floor (Y = 0): the ankle at its height over the heel. */
    for (int f = 10; f < 80; f++) assert_true(fabsf(w1[((size_t)f * KIRE_J_COUNT + KIRE_J_LFOOT) * 3 + 1]) < 0.12f);
    free(w0), free(w1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm);
    /* A jump stays a jump: both feet leave the floor and the hips rise. */
    g_slide = 0;
    g_jump[0] = 1.0, g_jump[1] = 1.5;
    make_landmarks(&lm, 90);
    float *w = fit_joints(&lm, NULL, &m1, &i1);
    double h0 = w[((size_t)15 * KIRE_J_COUNT) * 3 + 1], top = w[((size_t)37 * KIRE_J_COUNT) * 3 + 1];
    double feet = fmin(w[((size_t)37 * KIRE_J_COUNT + KIRE_J_LFOOT) * 3 + 1], w[((size_t)37 * KIRE_J_COUNT + KIRE_J_RFOOT) * 3 + 1]);
    print_message("jump: hips %.3f -> %.3f m, lowest ankle at the top %.3f m\n", h0, top, feet);
    assert_true(top - h0 > 0.22);
    assert_true(feet > 0.2);
    free(w);
    kire_motion_free(&m1);
    kire_landmarks_free(&lm);
    g_walk = 0.5, g_jump[0] = g_jump[1] = 0;
}

/* The lowest toe tip (End Site of either toe joint) of frame f, Y (m); ep from kire_motion_fk_ends. */
static double toe_tip_y(const float *ep, int f)
{
    return fmin(ep[((size_t)f * KIRE_J_COUNT + KIRE_J_LTOE) * 3 + 1], ep[((size_t)f * KIRE_J_COUNT + KIRE_J_RTOE) * 3 + 1]);
}

/* BlazePose shortens a foot that points down and toward the camera: for a
 * third of a second its toe point comes to 0.3 of the way from the ankle,
 * across and in depth, at its own height. The skeleton's foot
 * keeps its length, and aimed the same way its toes went into the floor;
 * they must stay over it (the toe point's 1.5 cm, as the targets keep),
 * tipped up about the ankle, which stays where it was. */
static void test_fit_keeps_toes_over_the_floor(void **state)
{
    (void)state;
    kire_landmarks lm, bad;
    make_standing_pair(&lm, &bad, 90);
    for (int f = 40; f < 50; f++)
        for (int side = 0; side < 2; side++) {
            int an = side ? KIRE_LM_RIGHT_ANKLE : KIRE_LM_LEFT_ANKLE, toe = side ? KIRE_LM_RIGHT_FOOT_INDEX : KIRE_LM_LEFT_FOOT_INDEX;
            float *wa = &bad.world[((size_t)f * KIRE_POSE_N + an) * 3], *wt = &bad.world[((size_t)f * KIRE_POSE_N + toe) * 3];
            float *ia = &bad.image[((size_t)f * KIRE_POSE_N + an) * 5], *it = &bad.image[((size_t)f * KIRE_POSE_N + toe) * 5];
            for (int c = 0; c < 3; c += 2) wt[c] = wa[c] + 0.3f * (wt[c] - wa[c]); /* across and in depth; its height kept */
            it[0] = ia[0] + 0.3f * (it[0] - ia[0]);
        }
    kire_motion m0, m1;
    kire_fit_info i0, i1;
    float *w0 = fit_joints(&lm, NULL, &m0, &i0), *w1 = fit_joints(&bad, NULL, &m1, &i1);
    size_t fj = (size_t)m1.n_frames * KIRE_J_COUNT;
    float *r1 = malloc(fj * 4 * sizeof(float)), *e1 = malloc(fj * 3 * sizeof(float));
    kire_motion_fk(&m1, w1, r1);
    kire_motion_fk_ends(&m1, w1, r1, e1);
    double lowest = INFINITY, ankle = 0;
    for (int f = 0; f < m1.n_frames; f++) {
        lowest = fmin(lowest, toe_tip_y(e1, f));
        for (int j = KIRE_J_LFOOT; j <= KIRE_J_RFOOT; j += KIRE_J_RFOOT - KIRE_J_LFOOT) {
            size_t i = ((size_t)f * KIRE_J_COUNT + j) * 3 + 1;
            ankle = fmax(ankle, fabs(w1[i] - w0[i]));
        }
    }
    double tip45 = toe_tip_y(e1, 45);
    print_message("foreshortened feet: lowest toe tip %.4f m (frame 45: %.4f), ankles' heights within %.4f m of the clean fit's\n", lowest,
                  tip45, ankle);
    assert_true(lowest > KIRE_HEEL_ABOVE_SOLE - 0.001);
    assert_true(tip45 < KIRE_HEEL_ABOVE_SOLE + 0.01); /* tipped up onto the floor, not lifted over it */
    assert_true(ankle < 0.003);
    free(w0), free(w1), free(r1), free(e1);
    kire_motion_free(&m0), kire_motion_free(&m1);
    kire_landmarks_free(&lm), kire_landmarks_free(&bad);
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
        cmocka_unit_test(test_fit_holds_long_gaps),
        cmocka_unit_test(test_fit_solves_shots_apart),
        cmocka_unit_test(test_fit_stands_each_shot_on_its_floor),
        cmocka_unit_test(test_fit_turns_a_shot_to_face_on),
        cmocka_unit_test(test_fit_repairs_swaps_and_flips),
        cmocka_unit_test(test_fit_relabels_lost_legs),
        cmocka_unit_test(test_fit_puts_back_a_lost_foot),
        cmocka_unit_test(test_fit_bridges_a_lost_foot),
        cmocka_unit_test(test_fit_puts_back_legs_exchanged_front_to_back),
        cmocka_unit_test(test_fit_turns_back_facing_flips),
        cmocka_unit_test(test_fit_turns_back_mirrored_facing),
        cmocka_unit_test(test_fit_removes_jitter),
        cmocka_unit_test(test_fit_steadies_a_trembling_hand),
        cmocka_unit_test(test_fit_steadies_elbows_and_knees),
        cmocka_unit_test(test_fit_puts_the_forearm_at_its_depth),
        cmocka_unit_test(test_fit_keeps_a_forearm_from_flipping),
        cmocka_unit_test(test_fit_stands_leaning_landmarks_upright),
        cmocka_unit_test(test_fit_camera_tilt_from_floor),
        cmocka_unit_test(test_fit_lean_across_from_floor),
        cmocka_unit_test(test_fit_keeps_a_kick),
        cmocka_unit_test(test_fit_straight_leg_does_not_snap),
        cmocka_unit_test(test_fit_plants_feet_and_keeps_jumps),
        cmocka_unit_test(test_fit_swinging_foot_toward_camera),
        cmocka_unit_test(test_fit_takes_time_between_footprints),
        cmocka_unit_test(test_fit_holds_an_unseen_planted_foot),
        cmocka_unit_test(test_fit_follows_a_shuffle),
        cmocka_unit_test(test_fit_lands_on_time),
        cmocka_unit_test(test_fit_keeps_bent_knees_on_the_floor),
        cmocka_unit_test(test_fit_keeps_straight_arms_straight),
        cmocka_unit_test(test_fit_closes_one_frame_contact_gaps),
        cmocka_unit_test(test_fit_swings_from_footprint_to_footprint),
        cmocka_unit_test(test_fit_keeps_toes_over_the_floor),
        cmocka_unit_test(test_convert_shared_clips),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", test_tmpdir());
    if (system(cmd)) rc = rc ? rc : 0;
    return rc;
}
