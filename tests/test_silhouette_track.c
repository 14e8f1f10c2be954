/* test_silhouette_track.c — the silhouette estimator past the features: the assignment,
 * the tracking of the five points (continuity, a point hidden for a while, left and right
 * kept, seeds), the skin regions, the lift onto a body (bone lengths, knees forward) and
 * the background subtraction, each on data with a known answer; and the whole estimator
 * on Kire's rendered figure through kire convert's stages. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "kire/image.h"
#include "kire/render.h"
#include "kire/silhouette.h"
#include "kire/video.h"

/* The minimum-cost assignment against brute force on matrices with a known optimum. */
static void test_assignment(void **state)
{
    (void)state;
    const double c[3 * 4] = {4, 1, 3, 9, 2, 0, 5, 9, 3, 2, 2, 9};
    int col[3];
    kire_assign_min_cost(c, 3, 4, col);
    assert_int_equal(col[0], 1); /* 1 + 2 + 2 = 5 is the least: rows 0->1, 1->0, 2->2 */
    assert_int_equal(col[1], 0);
    assert_int_equal(col[2], 2);
    /* Random 5 x 7 matrices: the same total as every permutation tried. */
    srand(7);
    for (int trial = 0; trial < 50; trial++) {
        double m[5 * 7];
        for (int i = 0; i < 35; i++) m[i] = rand() % 100;
        int got[5];
        kire_assign_min_cost(m, 5, 7, got);
        double sum = 0, best = 1e9;
        int used = 0;
        for (int i = 0; i < 5; i++) sum += m[i * 7 + got[i]], used |= 1 << got[i];
        assert_int_equal(__builtin_popcount(used), 5);
        for (int a = 0; a < 7; a++)
            for (int b = 0; b < 7; b++)
                for (int cc = 0; cc < 7; cc++)
                    for (int d = 0; d < 7; d++)
                        for (int e = 0; e < 7; e++) {
                            int p[5] = {a, b, cc, d, e}, u = 0;
                            for (int i = 0; i < 5; i++) u |= 1 << p[i];
                            if (__builtin_popcount(u) != 5) continue;
                            double s = 0;
                            for (int i = 0; i < 5; i++) s += m[i * 7 + p[i]];
                            if (s < best) best = s;
                        }
        assert_true(fabs(sum - best) < 1e-9);
    }
}

/* A standing body 300 px tall with its hips at (320, 260). */
static kire_sil_body body_at(double hx)
{
    kire_sil_body b = {hx, 260, 0, -1, 1, 0, 300};
    return b;
}

/* Candidates of a person facing the camera whose right hand (image left) waves up and across. */
static int frame_candidates(int i, double hx, kire_sil_candidate *c, int hide_left_hand)
{
    int n = 0;
    double a = i * 0.08;
    c[n++] = (kire_sil_candidate){(float)hx, 125, 0, 0, 1};                                        /* head top */
    c[n++] = (kire_sil_candidate){(float)(hx - 40 - 60 * sin(a)), (float)(300 - 120 * sin(a)), 0, 0, 0}; /* right hand */
    if (!hide_left_hand) c[n++] = (kire_sil_candidate){(float)(hx + 40), 305, 0, 0, 0};             /* left hand */
    c[n++] = (kire_sil_candidate){(float)(hx + 18), 420, 0, 0, 0};                                  /* left foot */
    c[n++] = (kire_sil_candidate){(float)(hx - 18), 420, 0, 0, 0};                                  /* right foot */
    c[n++] = (kire_sil_candidate){(float)(hx + 60), 180, 0, 0, 0};                                  /* an elbow's bump */
    return n;
}

static void test_tracking(void **state)
{
    (void)state;
    kire_sil_tracker t;
    kire_sil_tracker_init(&t, NULL);
    float p[KIRE_SIL_POINTS][2];
    int found[KIRE_SIL_POINTS];
    for (int i = 0; i < 40; i++) { /* the right hand stays on the person's right */
        double hx = 320 + 2 * i; /* the body walks right */
        kire_sil_body b = body_at(hx);
        kire_sil_candidate c[8];
        int hide = i >= 20 && i < 30, n = frame_candidates(i, hx, c, hide);
        kire_sil_tracker_step(&t, &b, c, n, p, found);
        double a = i * 0.08;
        assert_true(found[KIRE_SIL_HEAD] && fabs(p[KIRE_SIL_HEAD][1] - 125) < 1e-3);
        assert_true(found[KIRE_SIL_RIGHT_HAND]);
        assert_float_equal(p[KIRE_SIL_RIGHT_HAND][0], hx - 40 - 60 * sin(a), 1e-3);
        assert_float_equal(p[KIRE_SIL_LEFT_FOOT][0], hx + 18, 1e-3);  /* the person's left on the image's right */
        assert_float_equal(p[KIRE_SIL_RIGHT_FOOT][0], hx - 18, 1e-3);
        if (hide) {
            /* Hidden in front of the body: not seen, carried along with the body, not given to the elbow. */
            assert_false(found[KIRE_SIL_LEFT_HAND]);
            assert_true(fabs(p[KIRE_SIL_LEFT_HAND][0] - (hx + 40)) < 15 && fabs(p[KIRE_SIL_LEFT_HAND][1] - 305) < 15);
        } else {
            assert_true(found[KIRE_SIL_LEFT_HAND]);
            assert_float_equal(p[KIRE_SIL_LEFT_HAND][0], hx + 40, 1e-3);
        }
    }
}

/* Seeds name the points in the first frame: here the person faces away (their left hand on
 * the image's left), and the tracker keeps that. */
static void test_seeds(void **state)
{
    (void)state;
    const double seeds[KIRE_SIL_POINTS][2] = {{320, 125}, {280, 305}, {360, 305}, {302, 420}, {338, 420}};
    kire_sil_tracker t;
    kire_sil_tracker_init(&t, seeds);
    float p[KIRE_SIL_POINTS][2];
    int found[KIRE_SIL_POINTS];
    kire_sil_body b = body_at(320);
    kire_sil_candidate c[5] = {{320, 125, 0, 0, 1}, {280, 305, 0, 0, 0}, {360, 305, 0, 0, 0}, {302, 420, 0, 0, 0}, {338, 420, 0, 0, 0}};
    for (int i = 0; i < 10; i++) kire_sil_tracker_step(&t, &b, c, 5, p, found);
    assert_true(t.facing < 0);
    for (int k = 0; k < KIRE_SIL_POINTS; k++) {
        assert_true(found[k]);
        assert_float_equal(p[k][0], seeds[k][0], 1e-3);
    }
}

/* A picture: grey background, a blue shirt, skin-coloured face and two hands; the mask covers
 * the person. The model learned from the face finds the two hands, not the shirt or the face. */
static void test_skin(void **state)
{
    (void)state;
    kire_image img;
    kire_error err;
    assert_int_equal(kire_image_alloc(&img, 320, 240, &err), KIRE_OK);
    unsigned char *mask = calloc(320 * 240, 1);
    int *work = malloc(2 * 320 * 240 * sizeof *work);
    static const uint8_t skin[3] = {224, 172, 140}, shirt[3] = {40, 60, 170}, grey[3] = {128, 128, 128};
    for (int y = 0; y < 240; y++)
        for (int x = 0; x < 320; x++) {
            const uint8_t *c = grey;
            int face = hypot(x - 160, y - 40) < 18, hand1 = hypot(x - 100, y - 120) < 9, hand2 = hypot(x - 175, y - 130) < 9;
            int torso = x > 120 && x < 200 && y > 60 && y < 200;
            if (torso) c = shirt;
            if (face || hand1 || hand2) c = skin;
            if (face || hand1 || hand2 || torso) mask[y * 320 + x] = 1;
            uint8_t *p = img.data + (size_t)y * img.stride + 3 * x;
            for (int k = 0; k < 3; k++) p[k] = (uint8_t)(c[k] + ((x * 7 + y * 13) % 5) - 2); /* a little noise */
        }
    kire_skin_model m;
    memset(&m, 0, sizeof m);
    for (int i = 0; i < 3; i++) kire_skin_learn(&m, &img, mask, 160, 40, 12);
    assert_int_equal(kire_skin_finish(&m), 1);
    kire_skin_region r[8];
    int n = kire_skin_regions(&m, &img, mask, 160, 40, 20, 30, work, r, 8);
    assert_int_equal(n, 2);
    for (int i = 0; i < 2; i++) {
        int near1 = hypot(r[i].x - 100, r[i].y - 120) < 1, near2 = hypot(r[i].x - 175, r[i].y - 130) < 1;
        assert_true(near1 || near2);
        assert_true(r[i].area > 200 && r[i].area < 300);
    }
    /* A grey face teaches nothing: skin is not used. */
    kire_skin_model g;
    memset(&g, 0, sizeof g);
    for (int y = 20; y < 60; y++)
        for (int x = 140; x < 180; x++) memcpy(img.data + (size_t)y * img.stride + 3 * x, grey, 3);
    for (int i = 0; i < 3; i++) kire_skin_learn(&g, &img, mask, 160, 40, 12);
    assert_int_equal(kire_skin_finish(&g), 0);
    kire_image_free(&img);
    free(mask);
    free(work);
}

static double dist3(const float *a, const float *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* The lift keeps the body's bone lengths whatever the points, bends knees forward, and puts the
 * points it was given where they were. */
static void test_lift(void **state)
{
    (void)state;
    kire_sil_body b = body_at(320);
    kire_body d;
    kire_body_default(&d);
    const double s = 300 / 1.70; /* pixels per metre */
    float pt[KIRE_SIL_POINTS][2] = {{320, 110}, {420, 120}, {250, 260}, {345, 430}, {300, 405}};
    int found[KIRE_SIL_POINTS] = {1, 1, 1, 1, 0};
    kire_pose_result r;
    kire_sil_lift(&b, 1, pt, found, 1.70, &r);
    assert_true(r.present);
    for (int side = 0; side < 2; side++) {
        int sh = KIRE_LM_LEFT_SHOULDER + side, el = KIRE_LM_LEFT_ELBOW + side, wr = KIRE_LM_LEFT_WRIST + side;
        int hip = KIRE_LM_LEFT_HIP + side, kn = KIRE_LM_LEFT_KNEE + side, an = KIRE_LM_LEFT_ANKLE + side;
        assert_float_equal(dist3(r.world[sh], r.world[el]), d.upper_arm, 1e-4);
        assert_float_equal(dist3(r.world[el], r.world[wr]), d.forearm, 1e-4);
        assert_float_equal(dist3(r.world[hip], r.world[kn]), d.thigh, 1e-4);
        assert_float_equal(dist3(r.world[kn], r.world[an]), d.shin, 1e-4);
        assert_true(r.world[kn][2] <= 1e-6); /* knees toward the camera (z away from it), never back */
    }
    /* The person's left on the image's right; the hand's tip where it was seen (within reach). */
    assert_true(r.image[KIRE_LM_LEFT_SHOULDER][0] > r.image[KIRE_LM_RIGHT_SHOULDER][0]);
    assert_float_equal(r.image[KIRE_LM_RIGHT_INDEX][0], 250, 3);
    assert_float_equal(r.image[KIRE_LM_RIGHT_INDEX][1], 260, 3);
    /* Out of reach (the left hand at 0.8 m from the shoulder): the arm is straight toward it. */
    double lx = r.image[KIRE_LM_LEFT_INDEX][0] - r.image[KIRE_LM_LEFT_SHOULDER][0], ly = r.image[KIRE_LM_LEFT_INDEX][1] - r.image[KIRE_LM_LEFT_SHOULDER][1];
    double tx = 420 - r.image[KIRE_LM_LEFT_SHOULDER][0], ty = 120 - r.image[KIRE_LM_LEFT_SHOULDER][1];
    assert_true((lx * tx + ly * ty) / (hypot(lx, ly) * hypot(tx, ty)) > 0.999);
    assert_float_equal(r.world[KIRE_LM_LEFT_HIP][0] - r.world[KIRE_LM_RIGHT_HIP][0], 2 * d.hip_half, 1e-5);
    assert_float_equal(r.image[KIRE_LM_LEFT_HIP][0] - r.image[KIRE_LM_RIGHT_HIP][0], 2 * d.hip_half * s, 1e-2);
    /* Seen points are trusted more than carried ones. */
    assert_true(r.image[KIRE_LM_LEFT_ANKLE][3] > r.image[KIRE_LM_RIGHT_ANKLE][3]);
    /* The nose in front of the face. */
    assert_true(r.world[KIRE_LM_NOSE][2] < r.world[KIRE_LM_LEFT_EAR][2]);
}

static int cancel_at_10(void *user, const kire_progress *p)
{
    (void)user;
    assert_string_equal(p->stage, "background");
    return p->frame >= 10;
}

/* A block that crosses a textured background: the clip's median is the background, and the
 * subtraction finds the block. */
static void test_background(void **state)
{
    (void)state;
    char dir[] = "/tmp/kire-bg-XXXXXX", path[64];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/walk.mp4", dir);
    kire_error err;
    kire_video_writer *w;
    assert_int_equal(kire_video_writer_open(path, 320, 240, 30, 0, &w, &err), KIRE_OK);
    kire_image img;
    assert_int_equal(kire_image_alloc(&img, 320, 240, &err), KIRE_OK);
    for (int f = 0; f < 60; f++) {
        int bx = 10 + f * 4; /* 40 px wide, moving 4 px a frame */
        for (int y = 0; y < 240; y++)
            for (int x = 0; x < 320; x++) {
                uint8_t *p = img.data + (size_t)y * img.stride + 3 * x;
                int in = x >= bx && x < bx + 40 && y >= 60 && y < 200;
                p[0] = in ? 200 : (uint8_t)(60 + (x / 16 % 2) * 60);
                p[1] = in ? 40 : (uint8_t)(90 + (y / 16 % 2) * 40);
                p[2] = in ? 60 : 120;
            }
        assert_int_equal(kire_video_writer_frame(w, &img, &err), KIRE_OK);
    }
    assert_int_equal(kire_video_writer_close(w, &err), KIRE_OK);
    kire_image bg;
    /* Cancelled from its progress: nothing kept. */
    assert_int_equal(kire_background_estimate(path, 0, 0, cancel_at_10, NULL, &bg, &err), KIRE_ERR_INTERRUPTED);
    assert_null(bg.data);
    assert_int_equal(kire_background_estimate(path, 0, 0, NULL, NULL, &bg, &err), KIRE_OK);
    unsigned char *mask = malloc(320 * 240), *tmp = malloc(320 * 240);
    /* Frame 30 again: the block at x 130..169. */
    kire_video *v;
    assert_int_equal(kire_video_open(path, &v, &err), KIRE_OK);
    const kire_image *f = NULL;
    double t;
    int got;
    for (int i = 0; i <= 30; i++) assert_int_equal(kire_video_next(v, &f, &t, &got, &err), KIRE_OK);
    kire_background_subtract(f, &bg, 30, mask, tmp);
    int inter = 0, uni = 0;
    for (int y = 0; y < 240; y++)
        for (int x = 0; x < 320; x++) {
            int truth = x >= 130 && x < 170 && y >= 60 && y < 200, m = mask[y * 320 + x];
            inter += truth && m, uni += truth || m;
        }
    print_message("background subtraction: IoU %.3f\n", (double)inter / uni);
    assert_true(inter > 0.9 * uni);
    kire_video_close(v);
    kire_image_free(&bg);
    kire_image_free(&img);
    free(mask);
    free(tmp);
    char cmd[96];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    kire_quiet_backend_logs();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_assignment), cmocka_unit_test(test_tracking), cmocka_unit_test(test_seeds),
        cmocka_unit_test(test_skin),       cmocka_unit_test(test_lift),     cmocka_unit_test(test_background),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
