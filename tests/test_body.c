/*
 * test_body.c — penetration prevention on planted faults: Kire's demo
 * motion with a hand put inside the chest, a forearm through the head and the
 * feet below the floor for a few frames each. Each comes out resolved, bone
 * lengths exact, frames outside the easing windows bit for bit the input's;
 * a hand swung through the chest pushed out as smoothly as it swung; and
 * the shared mocap, emphasised hard, ends with no frame deeper than 1 cm.
 */
#include "test_util.h"

#include "kire/bvh.h"
#include "kire/emphasis.h"
#include "kire/landmarks.h"
#include "kire/motion.h"
#include "kire/mmd.h"
#include "kire/render.h"

static float *fk_pos(const kire_motion *m, float **wr)
{
    size_t n = (size_t)m->n_frames * m->skel.n_joints;
    float *wp = malloc(n * 3 * sizeof(float));
    *wr = malloc(n * 4 * sizeof(float));
    kire_motion_fk(m, wp, *wr);
    return wp;
}

static void joint(const float *wp, int J, int f, int j, double p[3])
{
    for (int c = 0; c < 3; c++) p[c] = wp[((size_t)f * J + j) * 3 + c];
}

/* Moves limb (root, mid, end) at frames [a, b] so its end is at target + frame offset. */
static void plant(kire_motion *m, int root, int mid, int end, int a, int b, const double target[3], int rel_joint)
{
    float *wr, *wp = fk_pos(m, &wr);
    const int J = m->skel.n_joints;
    for (int f = a; f <= b; f++) {
        double T[3], H[3], base[3];
        joint(wp, J, f, rel_joint, base);
        joint(wp, J, f, mid, H);
        for (int c = 0; c < 3; c++) T[c] = base[c] + target[c];
        float *r = &m->local_rot[(size_t)f * J * 4];
        kire_motion_two_bone_ik(m, wr, wp, root, mid, end, f, r + root * 4, r + mid * 4, r + end * 4, NULL, T, H);
    }
    free(wp);
    free(wr);
}

static double bone_spread(const kire_motion *m)
{
    float *wr, *wp = fk_pos(m, &wr);
    const int J = m->skel.n_joints;
    double worst = 0;
    for (int j = 1; j < J; j++) {
        int p = m->skel.parent[j];
        double rest = sqrt(m->skel.offset[j][0] * m->skel.offset[j][0] + m->skel.offset[j][1] * m->skel.offset[j][1] +
                           m->skel.offset[j][2] * m->skel.offset[j][2]);
        for (int f = 0; f < m->n_frames; f++) {
            double a[3], b[3];
            joint(wp, J, f, j, a);
            joint(wp, J, f, p, b);
            double d = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
            worst = fmax(worst, fabs(d - rest));
        }
    }
    free(wp);
    free(wr);
    return worst;
}

static void test_planted_faults(void **state)
{
    (void)state;
    kire_motion m;
    kire_error err;
    assert_int_equal(kire_demo_motion(4.0, 30, &m, &err), KIRE_OK);
    kire_motion orig;
    assert_int_equal(kire_motion_copy(&orig, &m, &err), KIRE_OK);
    /* The left hand 3 cm in front of the chest's centre line (inside it) at frames 40-44; the right
     * wrist just past the head's centre, so the forearm runs through it, at 80-82. */
    const double in_chest[3] = {0, -0.08, 0.03}, through_head[3] = {0.04, 0.16, 0.05};
    plant(&m, KIRE_J_LARM, KIRE_J_LFOREARM, KIRE_J_LHAND, 40, 44, in_chest, KIRE_J_CHEST);
    plant(&m, KIRE_J_RARM, KIRE_J_RFOREARM, KIRE_J_RHAND, 80, 82, through_head, KIRE_J_HEAD);
    /* The hips 5 cm lower (a straight leg cannot reach lower by itself): both feet under the floor. */
    for (int f = 100; f <= 102; f++) m.local_pos[(size_t)f * m.skel.n_joints * 3 + 1] -= 0.05f;
    kire_motion planted;
    assert_int_equal(kire_motion_copy(&planted, &m, &err), KIRE_OK);

    kire_collision_body body;
    kire_collision_opts bo;
    kire_collision_opts_default(&bo);
    assert_int_equal(kire_collision_body_make(&m, &orig, &bo, &body, &err), KIRE_OK);
    kire_penetration_opts po;
    kire_penetration_opts_default(&po);
    kire_penetration_report rep;
    assert_int_equal(kire_penetration_resolve(&m, &body, &po, &rep, &err), KIRE_OK);
    /* Each planted fault was found, with its parts. */
    int found_chest = 0, found_head = 0, found_floor = 0;
    for (int i = 0; i < rep.n_before; i++) {
        const kire_penetration *p = &rep.before[i];
        if (p->contact) continue;
        found_chest |= p->limb_part <= KIRE_PART_L_HAND && p->limb_part >= KIRE_PART_L_FOREARM &&
                       (p->body_part == KIRE_PART_CHEST || p->body_part == KIRE_PART_ABDOMEN) && p->first <= 44 && p->last >= 40;
        found_head |= p->limb_part == KIRE_PART_R_FOREARM && p->body_part == KIRE_PART_HEAD && p->first <= 82 && p->last >= 80;
        found_floor |= (p->limb_part == KIRE_PART_L_FOOT || p->limb_part == KIRE_PART_R_FOOT) && p->body_part == KIRE_PART_FLOOR && p->first <= 102 && p->last >= 100;
    }
    if (!(found_chest && found_head && found_floor)) {
        for (int i = 0; i < rep.n_before; i++)
            print_message("%s in %s %d-%d %.3f %d\n", kire_body_part_names[rep.before[i].limb_part],
                          kire_body_part_names[rep.before[i].body_part], rep.before[i].first, rep.before[i].last,
                          rep.before[i].max_depth_m, rep.before[i].contact);
        fail_msg("planted faults found: chest %d, head %d, floor %d", found_chest, found_head, found_floor);
    }
    assert_true(rep.frames_in_before >= 11);
    assert_true(rep.max_depth_before_m > 0.03);
    /* Resolved: nothing deeper than allowed, bone lengths exact. */
    assert_int_equal(rep.frames_in_after, 0);
    assert_true(rep.max_depth_after_m <= po.allow_m + 1e-6);
    assert_true(bone_spread(&m) < 1e-5);
    /* Frames outside the easing windows (the correction eases in and out over twice the easing time,
     * 0.2 s = 6 frames either side) are the planted motion's, bit for bit. */
    const int J = m.skel.n_joints;
    for (int f = 0; f < m.n_frames; f++) {
        int near = (f >= 34 && f <= 50) || (f >= 74 && f <= 88) || (f >= 94 && f <= 108);
        size_t off = (size_t)f * J * 4;
        if (!near && memcmp(&m.local_rot[off], &planted.local_rot[off], (size_t)J * 4 * sizeof(float)) != 0)
            fail_msg("frame %d changed outside the easing windows", f);
    }
    assert_true(rep.frames_changed <= 17 + 15 + 15 && rep.frames_changed >= 11);
    /* The easing: no frame-to-frame jump of the left wrist larger than the planted motion's own plus 3 cm. */
    float *wr2, *wp2 = fk_pos(&m, &wr2), *wr3, *wp3 = fk_pos(&planted, &wr3);
    for (int f = 36; f <= 48; f++) {
        double a[3], b[3], c[3], d[3];
        joint(wp2, J, f, KIRE_J_LHAND, a);
        joint(wp2, J, f - 1, KIRE_J_LHAND, b);
        joint(wp3, J, f, KIRE_J_LHAND, c);
        joint(wp3, J, f - 1, KIRE_J_LHAND, d);
        double jo = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
        double jp = sqrt((c[0] - d[0]) * (c[0] - d[0]) + (c[1] - d[1]) * (c[1] - d[1]) + (c[2] - d[2]) * (c[2] - d[2]));
        if (jo > jp + 0.03) fail_msg("the wrist jumps %.3f m at frame %d (planted motion: %.3f)", jo, f, jp);
    }
    free(wp2), free(wr2), free(wp3), free(wr3);
    kire_penetration_report_free(&rep);
    /* The untouched demo motion has nothing to resolve: it comes back bit for bit. */
    kire_motion again;
    assert_int_equal(kire_motion_copy(&again, &orig, &err), KIRE_OK);
    assert_int_equal(kire_penetration_resolve(&again, &body, &po, &rep, &err), KIRE_OK);
    assert_int_equal(rep.frames_changed, 0);
    assert_memory_equal(again.local_rot, orig.local_rot, (size_t)orig.n_frames * J * 4 * sizeof(float));
    kire_penetration_report_free(&rep);
    kire_motion_free(&again);
    kire_motion_free(&planted);
    kire_motion_free(&orig);
    kire_motion_free(&m);
}

/* The left hand swung into the chest and back out over 0.7 s (its path
 * 25 cm in front of the chest's centre line at the ends, 10 cm at the
 * middle: 6.5 cm deep, inside for 11 frames), as an estimate puts a hand
 * that truly brushes past the chest. Pushed out along a path as smooth as
 * the swing: the wrist's acceleration at most 7 mm/frame^2 over the
 * swing's own (corrections eased in over 0.1 s and smoothed along their
 * run alone: 11.1), and nothing left in. */
static void test_swing_through_chest(void **state)
{
    (void)state;
    kire_motion m;
    kire_error err;
    assert_int_equal(kire_demo_motion(4.0, 30, &m, &err), KIRE_OK);
    for (int f = 40; f <= 60; f++) {
        double s = sin(M_PI * (f - 40) / 20.0), target[3] = {0, -0.08, 0.25 - 0.15 * s};
        plant(&m, KIRE_J_LARM, KIRE_J_LFOREARM, KIRE_J_LHAND, f, f, target, KIRE_J_CHEST);
    }
    kire_motion planted;
    assert_int_equal(kire_motion_copy(&planted, &m, &err), KIRE_OK);
    kire_collision_body body;
    kire_collision_opts bo;
    kire_collision_opts_default(&bo);
    assert_int_equal(kire_collision_body_make(&m, &planted, &bo, &body, &err), KIRE_OK);
    kire_penetration_report rep;
    assert_int_equal(kire_penetration_resolve(&m, &body, NULL, &rep, &err), KIRE_OK);
    const int J = m.skel.n_joints;
    float *wr, *wp = fk_pos(&m, &wr), *wr0, *wp0 = fk_pos(&planted, &wr0);
    double kick = 0;
    for (int f = 30; f <= 70; f++) {
        double a[3], b[3], c[3], p[3], q[3], r[3], acc = 0, acc0 = 0;
        joint(wp, J, f - 1, KIRE_J_LHAND, a), joint(wp, J, f, KIRE_J_LHAND, b), joint(wp, J, f + 1, KIRE_J_LHAND, c);
        joint(wp0, J, f - 1, KIRE_J_LHAND, p), joint(wp0, J, f, KIRE_J_LHAND, q), joint(wp0, J, f + 1, KIRE_J_LHAND, r);
        for (int k = 0; k < 3; k++) acc += pow(a[k] - 2 * b[k] + c[k], 2), acc0 += pow(p[k] - 2 * q[k] + r[k], 2);
        kick = fmax(kick, sqrt(acc) - sqrt(acc0));
    }
    print_message("hand swung through the chest: %d frames in, %d after (%.1f mm deep at most), wrist acceleration at most "
                  "%.1f mm/frame^2 over the swing's\n", rep.frames_in_before, rep.frames_in_after, 1000 * rep.max_depth_before_m,
                  1000 * kick);
    assert_true(rep.frames_in_before >= 8);
    assert_int_equal(rep.frames_in_after, 0);
    assert_true(kick < 0.007);
    free(wp), free(wr), free(wp0), free(wr0);
    kire_penetration_report_free(&rep);
    kire_motion_free(&planted);
    kire_motion_free(&m);
}

/* The body's build scales its radii; the floor comes from the reference motion. */
static void test_body_build(void **state)
{
    (void)state;
    kire_motion m;
    kire_error err;
    assert_int_equal(kire_demo_motion(1.0, 30, &m, &err), KIRE_OK);
    kire_collision_body avg, slim, broad;
    kire_collision_opts o;
    kire_collision_opts_default(&o);
    assert_int_equal(kire_collision_body_make(&m, NULL, &o, &avg, &err), KIRE_OK);
    o.build = KIRE_BODY_SLIM;
    assert_int_equal(kire_collision_body_make(&m, NULL, &o, &slim, &err), KIRE_OK);
    o.build = KIRE_BODY_BROAD;
    assert_int_equal(kire_collision_body_make(&m, NULL, &o, &broad, &err), KIRE_OK);
    for (int p = 0; p < KIRE_PART_FLOOR; p++) {
        assert_true(avg.part[p].present);
        assert_true(slim.part[p].radius_m < avg.part[p].radius_m && avg.part[p].radius_m < broad.part[p].radius_m);
    }
    /* A file of radii: the parts it names, the build's elsewhere; a name it does not know, refused. */
    char path[512];
    snprintf(path, sizeof path, "%s/radii.json", test_tmpdir());
    FILE *f = fopen(path, "w");
    fputs("{\"head\": 0.12, \"left_forearm\": 0.05}", f);
    fclose(f);
    kire_collision_opts_default(&o);
    assert_int_equal(kire_collision_opts_load(path, &o, &err), KIRE_OK);
    kire_collision_body filed;
    assert_int_equal(kire_collision_body_make(&m, NULL, &o, &filed, &err), KIRE_OK);
    assert_float_equal(filed.part[KIRE_PART_HEAD].radius_m, 0.12, 1e-6);
    assert_float_equal(filed.part[KIRE_PART_L_FOREARM].radius_m, 0.05, 1e-6);
    assert_float_equal(filed.part[KIRE_PART_CHEST].radius_m, avg.part[KIRE_PART_CHEST].radius_m, 1e-6);
    f = fopen(path, "w");
    fputs("{\"hed\": 0.12}", f);
    fclose(f);
    assert_int_equal(kire_collision_opts_load(path, &o, &err), KIRE_ERR_FORMAT);
    assert_non_null(strstr(err.msg, "hed"));
    unlink(path);
    assert_true(avg.scale > 0.8 && avg.scale < 1.2); /* Kire's skeleton is a 1.7 m adult */
    assert_true(fabs(avg.floor_y) < 0.05);            /* its feet stand on Y = 0 */
    kire_motion_free(&m);
}

/* The shared mocap emphasised hard (strength 3): no frame deeper than 1 cm after. */
static void test_shared_mocap(void **state)
{
    (void)state;
    static const char *const clips[] = {"bvh/bandai-namco/dataset-1_dance-short_normal_001.bvh", "bvh/cmu/salsa_60_01.bvh",
                                        "bvh/bandai-namco/dataset-1_kick_normal_001.bvh"};
    int ran = 0;
    for (size_t i = 0; i < sizeof clips / sizeof clips[0]; i++) {
        const char *path = shared_path(clips[i]);
        if (!path) continue;
        kire_motion m, em;
        kire_error err;
        assert_int_equal(kire_bvh_read(path, NULL, &m, &err), KIRE_OK);
        kire_emphasis_opts e;
        kire_emphasis_opts_default(&e);
        e.strength = 3;
        kire_emphasis_report rep;
        assert_int_equal(kire_emphasize(&m, &e, &em, &rep, &err), KIRE_OK);
        assert_true(rep.have_penetration);
        assert_true(rep.penetration.frames_in_before > 0);
        if (rep.penetration.frames_in_after != 0)
            fail_msg("%s: %d frames still deeper than 1 cm (%.1f cm)", clips[i], rep.penetration.frames_in_after,
                     rep.penetration.max_depth_after_m * 100);
        kire_emphasis_report_free(&rep);
        kire_motion_free(&em);
        kire_motion_free(&m);
        ran++;
    }
    if (!ran) skip();
}

/* A PMX model's rigid bodies give the body's radii (Gene: a capsule or sphere on each standard bone). */
static void test_pmx_radii(void **state)
{
    (void)state;
    const char *path = shared_path("mmd/models/gene/Gene_light.pmx");
    if (!path) skip();
    kire_mmd_model model;
    kire_error err;
    assert_int_equal(kire_mmd_model_read(path, &model, &err), KIRE_OK);
    float r[KIRE_PART_COUNT];
    int n = kire_mmd_body_radii(&model, 0.08, r);
    print_message("Gene's rigid bodies: %d parts; head %.1f cm, chest %.1f, forearm %.1f, thigh %.1f\n", n, r[KIRE_PART_HEAD] * 100,
                  r[KIRE_PART_CHEST] * 100, r[KIRE_PART_L_FOREARM] * 100, r[KIRE_PART_L_THIGH] * 100);
    assert_true(n >= 6);
    static const int parts[] = {KIRE_PART_HEAD, KIRE_PART_NECK, KIRE_PART_CHEST, KIRE_PART_L_FOREARM, KIRE_PART_R_FOREARM,
                                KIRE_PART_L_HAND}; /* Gene has no leg bodies: its cloak covers them */
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; i++) assert_true(r[parts[i]] > 0.005 && r[parts[i]] < 0.2);
    assert_true(r[KIRE_PART_HEAD] > r[KIRE_PART_L_FOREARM]);
    kire_mmd_model_free(&model);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_planted_faults),
        cmocka_unit_test(test_swing_through_chest),
        cmocka_unit_test(test_body_build),
        cmocka_unit_test(test_shared_mocap),
        cmocka_unit_test(test_pmx_radii),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
