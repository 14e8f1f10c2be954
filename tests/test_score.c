/*
 * test_score.c — the ground-truth metrics with known answers: identical
 * tracks score 0; an offset, a rotation and a scale leave the aligned
 * errors at 0 while MPJPE sees the rotation; alternating noise gives the
 * expected acceleration error; constant bones have zero spread; frames with
 * the arms or legs swapped are counted; a foot under the floor and a foot
 * lifted in contact are told apart from a skeleton with higher toes; frames
 * whose shoulders turn more than 90 degrees from the hips are counted; a hand
 * turning steadily and a hand trembling about its wrist give their known
 * turn jitters.
 */
#include "test_util.h"

#include "kire.h"
#include "kire/motion.h"

static void make(kire_track3d *t, int F)
{
    memset(t, 0, sizeof *t);
    t->n_frames = F;
    t->fps = 30;
    t->pos = calloc((size_t)F * KIRE_SCORE_J * 3, sizeof(float));
    t->valid = malloc((size_t)F);
    memset(t->valid, 1, (size_t)F);
    t->foot_low = calloc((size_t)F * 2, sizeof(float));
    for (int f = 0; f < F; f++)
        for (int j = 0; j < KIRE_SCORE_J; j++) {
            float *p = &t->pos[((size_t)f * KIRE_SCORE_J + j) * 3];
            p[0] = (float)(0.1 * (j % 4) + 0.01 * sin(f * 0.2 + j));
            p[1] = (float)(0.15 * (j / 4) - 0.5);
            p[2] = (float)(3.0 + 0.05 * ((j * 7) % 5));
        }
}

static void test_identical_and_aligned(void **state)
{
    (void)state;
    kire_track3d a, b;
    make(&a, 40);
    make(&b, 40);
    kire_score s;
    kire_error err;
    assert_int_equal(kire_score_tracks(&a, &b, &s, &err), KIRE_OK);
    assert_near(s.mpjpe_mm, 0, 1e-4);
    assert_near(s.pa_mpjpe_mm, 0, 1e-3);
    assert_near(s.accel_err_mm, 0, 1e-4);
    /* A constant offset: root alignment removes it. */
    for (size_t i = 0; i < (size_t)40 * KIRE_SCORE_J; i++) b.pos[i * 3] += 0.5f;
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_OK);
    assert_near(s.mpjpe_mm, 0, 1e-3);
    /* Rotation by 30 degrees about the camera axis, and scale 1.2: Procrustes removes both. */
    double c = cos(M_PI / 6), sn = sin(M_PI / 6);
    for (size_t i = 0; i < (size_t)40 * KIRE_SCORE_J; i++) {
        float *p = &b.pos[i * 3];
        double x = p[0], y = p[1];
        p[0] = (float)(1.2 * (c * x - sn * y));
        p[1] = (float)(1.2 * (sn * x + c * y));
        p[2] = (float)(1.2 * p[2]);
    }
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_OK);
    assert_true(s.mpjpe_mm > 20);
    assert_near(s.pa_mpjpe_mm, 0, 0.05);
    kire_track3d_free(&a);
    kire_track3d_free(&b);
}

/* Frames with the arms or the legs on the other side are counted, and only those. */
static void test_swapped_frames(void **state)
{
    (void)state;
    kire_track3d a, b;
    make(&a, 40);
    /* Left limbs (elbows 6, wrists 8, knees 12, ankles 14) 0.2 m to one side, right ones to the other. */
    for (int f = 0; f < 40; f++)
        for (int j = 6; j <= 15; j++) {
            if (j == 10 || j == 11) continue; /* the hips */
            a.pos[((size_t)f * KIRE_SCORE_J + j) * 3] = (float)(j % 2 ? 0.2 : -0.2);
        }
    make(&b, 40);
    memcpy(b.pos, a.pos, (size_t)40 * KIRE_SCORE_J * 3 * sizeof(float));
    kire_score s;
    kire_error err;
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_OK);
    assert_int_equal(s.swapped_frames, 0);
    /* Arms swapped in frames 10-14, legs in frame 20, a small 3 cm wobble of every joint elsewhere. */
    for (int f = 0; f < 40; f++)
        for (int j = 6; j <= 15; j += 2) {
            if (j == 10) continue;
            int arms = j < 10, swap = arms ? (f >= 10 && f < 15) : f == 20;
            float *l = &b.pos[((size_t)f * KIRE_SCORE_J + j) * 3], *r = l + 3;
            if (swap)
                for (int c = 0; c < 3; c++) {
                    float t = l[c];
                    l[c] = r[c], r[c] = t;
                }
            else l[0] += 0.03f, r[1] += 0.03f;
        }
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_OK);
    assert_int_equal(s.swapped_frames, 6);
    kire_track3d_free(&a);
    kire_track3d_free(&b);
}

/* Frames whose shoulders turn more than 90 degrees from the hips about the
 * up axis are counted (60 degrees is a twist people make), truth or not. */
static void test_twisted_frames(void **state)
{
    (void)state;
    kire_track3d a;
    make(&a, 20);
    a.has_floor = 1, a.up[1] = 1; /* Y up */
    for (int f = 0; f < 20; f++) {
        double turn = f < 5 ? 0 : f < 10 ? M_PI / 3 : f < 13 ? 2 * M_PI / 3 : M_PI; /* 5, 5, 3 and 7 frames */
        float *p = &a.pos[(size_t)f * KIRE_SCORE_J * 3];
        for (int side = 0; side < 2; side++) {
            double x = side ? -0.2 : 0.2; /* left (4, 10) at +X, right (5, 11) at -X */
            p[(10 + side) * 3] = (float)x, p[(10 + side) * 3 + 2] = 3;
            p[(4 + side) * 3] = (float)(x * cos(turn)), p[(4 + side) * 3 + 2] = (float)(3 + x * sin(turn));
        }
    }
    kire_score s;
    kire_error err;
    assert_int_equal(kire_score_tracks(&a, &a, &s, &err), KIRE_OK);
    assert_int_equal(s.twisted_frames, 10);
    kire_track3d_free(&a);
}

static void test_jitter_and_bones(void **state)
{
    (void)state;
    kire_track3d a, b;
    make(&a, 60);
    make(&b, 60);
    /* +-2 mm alternating on one joint (the left wrist): its acceleration error is 4 x 2 mm,
     * averaged over the 16 joints. */
    for (int f = 0; f < 60; f++) b.pos[((size_t)f * KIRE_SCORE_J + 8) * 3] += (float)(f % 2 ? 0.002 : -0.002);
    kire_score s;
    kire_error err;
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_OK);
    assert_near(s.accel_err_mm, 8.0 / 16, 0.01);
    assert_true(s.jitter_mm > s.jitter_true_mm);
    assert_near(s.mpjpe_mm, 2.0 / 16, 0.01);
    /* Rigid tracks: bone lengths do not vary (make() varies x a little per frame, so use a copy of frame 0). */
    for (int f = 1; f < 60; f++) memcpy(&a.pos[(size_t)f * KIRE_SCORE_J * 3], a.pos, KIRE_SCORE_J * 3 * sizeof(float));
    assert_int_equal(kire_score_tracks(&a, &a, &s, &err), KIRE_OK);
    assert_near(s.bone_std_mm, 0, 1e-6);
    /* Invalid frames are skipped; nothing valid is an error. */
    memset(b.valid, 0, 60);
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_ERR_ARG);
    kire_track3d_free(&a);
    kire_track3d_free(&b);
}

/* Penetration: the predicted foot's lowest point under its floor, absolute;
 * floating: its height over its own planted height beyond the truth's, so a
 * skeleton whose toes sit higher over the sole is not counted as floating.
 * The truth's feet stand (planted, 2 cm over the floor) on every frame. */
static void test_floor_contacts(void **state)
{
    (void)state;
    kire_track3d a, b;
    make(&a, 40);
    make(&b, 40);
    a.has_floor = b.has_floor = 1;
    a.up[1] = b.up[1] = -1; /* camera axes: y down */
    a.floor_h = b.floor_h = 0.2;
    for (int f = 0; f < 40; f++) a.foot_low[f * 2] = a.foot_low[f * 2 + 1] = 0.02f;
    kire_score s;
    kire_error err;
    /* The prediction's feet planted on its floor (0; the truth's 2 cm over theirs); its left foot
     * 4 mm under the floor on frames 30-31 and lifted 3 cm on 32-39. */
    for (int f = 30; f < 40; f++) b.foot_low[f * 2] = f < 32 ? -0.004f : 0.03f;
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_OK);
    /* 39 frames (each after a first) x 2 feet in contact. */
    assert_near(s.penetration_mm, 2 * 4.0 / 78, 1e-3);
    assert_near(s.floating_mm, 8 * 30.0 / 78, 1e-3);
    /* Another skeleton, its feet' lowest points 5 cm higher over the floor when planted: not floating. */
    for (int f = 0; f < 40; f++) b.foot_low[f * 2] = b.foot_low[f * 2 + 1] = 0.05f;
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_OK);
    assert_near(s.penetration_mm, 0, 1e-6);
    assert_near(s.floating_mm, 0, 1e-4);
    /* Without the feet's lowest points (a caller's own track): not measured. */
    free(b.foot_low);
    b.foot_low = NULL;
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_OK);
    assert_true(isnan(s.penetration_mm) && isnan(s.floating_mm));
    kire_track3d_free(&a);
    kire_track3d_free(&b);
}

/* A BVH's feet: the lowest of the foot joint, its descendants and their End
 * Sites. Kire's demo BVH in its rest pose (every rotation nought), hips
 * 1 m up: the toe tip is lowest, at 1 m plus the chain's offsets. */
/* Each hand's tip 8 cm from its wrist at angle theta(f) in the camera's x-y plane. */
static void hand_tips(kire_track3d *t, double (*theta)(int))
{
    t->hand_tip = calloc((size_t)t->n_frames * 6, sizeof(float));
    for (int f = 0; f < t->n_frames; f++)
        for (int side = 0; side < 2; side++) {
            const float *w = &t->pos[((size_t)f * KIRE_SCORE_J + (side ? 9 : 8)) * 3]; /* the wrists */
            float *e = &t->hand_tip[((size_t)f * 2 + side) * 3];
            e[0] = w[0] + (float)(0.08 * cos(theta(f))), e[1] = w[1] + (float)(0.08 * sin(theta(f))), e[2] = w[2];
        }
}
static double steady_turn(int f) { return 0.1 * f; }
static double tremble(int f) { return f % 2 ? -0.01 : 0.01; }

static void test_hand_turn_jitter(void **state)
{
    (void)state;
    kire_track3d a, b;
    make(&a, 40);
    make(&b, 40);
    kire_score s;
    kire_error err;
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_OK);
    assert_true(isnan(s.hand_turn_jitter_deg) && isnan(s.hand_turn_jitter_true_deg)); /* no hand tips */
    hand_tips(&a, steady_turn);
    hand_tips(&b, tremble);
    assert_int_equal(kire_score_tracks(&b, &a, &s, &err), KIRE_OK);
    /* A steady turn of w a frame: |third difference| of the unit direction (2 sin(w/2))^3; a tremble of
     * +-e about one direction: 8 sin e, every frame. */
    assert_near(s.hand_turn_jitter_true_deg, pow(2 * sin(0.05), 3) * 180 / M_PI, 1e-3);
    assert_near(s.hand_turn_jitter_deg, 8 * sin(0.01) * 180 / M_PI, 1e-2);
    kire_track3d_free(&a);
    kire_track3d_free(&b);
}

static void test_bvh_feet(void **state)
{
    (void)state;
    kire_motion m;
    kire_error err;
    assert_int_equal(kire_bvh_read(KIRE_SOURCE_DIR "/fuzz/corpus/bvh/kire_demo.bvh", NULL, &m, &err), KIRE_OK);
    const int J = m.skel.n_joints;
    for (int j = 0; j < J; j++) kire_quat_identity(&m.local_rot[j * 4]);
    m.local_pos[1] = 1.0f;
    double expect = 1.0;
    int toe = kire_skeleton_find(&m.skel, "LeftToeBase");
    assert_true(toe > 0 && m.skel.has_end[toe]);
    for (int j = toe; j > 0; j = m.skel.parent[j]) expect += m.skel.offset[j][1];
    expect += m.skel.end_offset[toe][1];
    char path[512];
    snprintf(path, sizeof path, "%s/rest.bvh", test_tmpdir());
    kire_bvh_write_opts wo = {0, 1};
    assert_int_equal(kire_bvh_write(path, &m, &wo, &err), KIRE_OK);
    kire_track3d t;
    assert_int_equal(kire_track3d_from_bvh(path, &t, &err), KIRE_OK);
    print_message("rest pose: left foot's lowest point %.4f m, the chain's offsets say %.4f\n", t.foot_low[0], expect);
    assert_true(expect > 0.01 && expect < 0.2);
    assert_near(t.foot_low[0], expect, 1e-4);
    assert_near(t.foot_low[1], expect, 1e-4); /* the skeleton is symmetric */
    /* Each hand's tip is its End Site: as far from the wrist as the End Site's offset. */
    int hand = kire_skeleton_find(&m.skel, "LeftHand");
    assert_true(hand > 0 && m.skel.has_end[hand] && t.hand_tip);
    const float *e = m.skel.end_offset[hand], *w = &t.pos[8 * 3], *tip = t.hand_tip;
    assert_near(sqrt(pow(tip[0] - w[0], 2) + pow(tip[1] - w[1], 2) + pow(tip[2] - w[2], 2)),
                sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), 1e-4);
    kire_track3d_free(&t);
    kire_motion_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identical_and_aligned),
        cmocka_unit_test(test_jitter_and_bones),
        cmocka_unit_test(test_swapped_frames),
        cmocka_unit_test(test_twisted_frames),
        cmocka_unit_test(test_floor_contacts),
        cmocka_unit_test(test_hand_turn_jitter),
        cmocka_unit_test(test_bvh_feet),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
