/*
 * test_mmd.c — MikuMikuDance files and export: VMD written and read back
 * key for key (and the shared real dances byte for byte), truncated or
 * corrupt VMD/PMX/PMD refused cleanly, the shared models' bones and IK,
 * and Kire's motion on a model: every limb pointing where Kire's points,
 * 足ＩＫ where Kire's ankle is, leg IK turned off when FK legs are asked for;
 * a VMD's legs posed by its IK for a BVH.
 */
#include "test_util.h"

#include "kire/clock.h"
#include "kire/landmarks.h"
#include "kire/motion.h"
#include "kire/mmd.h"
#include "kire/render.h"

static const char *const dances[] = {
    "mmd/motions/wavefile/wavefile_v2.vmd",           "mmd/motions/wavefile/wavefile_camera.vmd",
    "mmd/motions/mmdagent_mei/mei_greeting.vmd",      "mmd/motions/mmdagent_mei/mei_bye.vmd",
    "mmd/motions/mmdagent_mei/mei_wait.vmd",          "mmd/motions/mmdagent_mei/mei_self_introduction.vmd",
    "mmd/motions/gene/22_apology.vmd",                "mmd/motions/gene/35_Afraid.vmd",
};

static unsigned char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    rewind(f);
    unsigned char *b = malloc((size_t)len + 1);
    *n = fread(b, 1, (size_t)len, f);
    fclose(f);
    return b;
}

static void tmp_path(char *buf, size_t cap, const char *name)
{
    snprintf(buf, cap, "/tmp/kire-test-mmd-%d-%s", (int)getpid(), name);
}

static void assert_same_keys(const kire_vmd *a, const kire_vmd *b)
{
    assert_string_equal(a->model_name, b->model_name);
    assert_int_equal(a->n_bone_keys, b->n_bone_keys);
    assert_int_equal(a->n_morph_keys, b->n_morph_keys);
    assert_int_equal(a->n_property_keys, b->n_property_keys);
    assert_int_equal(a->n_camera, b->n_camera);
    for (int i = 0; i < a->n_bone_keys; i++) {
        const kire_vmd_bone_key *x = &a->bone_keys[i], *y = &b->bone_keys[i];
        assert_string_equal(x->name, y->name);
        assert_int_equal(x->frame, y->frame);
        for (int c = 0; c < 3; c++) assert_float_equal(x->pos[c], y->pos[c], 1e-5);
        for (int c = 0; c < 4; c++) assert_float_equal(x->rot[c], y->rot[c], 1e-5);
        assert_memory_equal(x->interp, y->interp, 64);
    }
    for (int i = 0; i < a->n_property_keys; i++) {
        assert_int_equal(a->property_keys[i].n_ik, b->property_keys[i].n_ik);
        for (int j = 0; j < a->property_keys[i].n_ik; j++) {
            assert_string_equal(a->property_keys[i].ik[j].name, b->property_keys[i].ik[j].name);
            assert_int_equal(a->property_keys[i].ik[j].enabled, b->property_keys[i].ik[j].enabled);
        }
    }
}

/* Every prefix of a valid file (and corrupted counts) is refused with KIRE_ERR_FORMAT, never a crash. */
static void assert_truncations_refused(const unsigned char *data, size_t n, int is_model)
{
    kire_error err;
    size_t step = n > 4000 ? n / 2000 : 1;
    for (size_t k = 0; k < n; k += step) {
        kire_status st;
        if (is_model) {
            kire_mmd_model m;
            st = kire_mmd_model_parse(data, k, "cut", &m, &err);
            if (!st) kire_mmd_model_free(&m);
        } else {
            kire_vmd v;
            st = kire_vmd_parse(data, k, "cut", &v, &err);
            if (!st) kire_vmd_free(&v);
            /* A VMD may end after any whole section: those cuts are valid files. */
            if (!st) continue;
        }
        if (is_model && !st) continue; /* a model cut after its bones keeps them */
        assert_int_equal(st, KIRE_ERR_FORMAT);
        assert_non_null(strstr(err.msg, "cut"));
    }
}

static void test_vmd_synthetic(void **state)
{
    (void)state;
    kire_vmd v;
    memset(&v, 0, sizeof v);
    snprintf(v.model_name, sizeof v.model_name, "初音ミク");
    kire_vmd_bone_key keys[3];
    memset(keys, 0, sizeof keys);
    const char *names[3] = {"センター", "左足ＩＫ", "右つま先ＩＫ"};
    for (int i = 0; i < 3; i++) {
        snprintf(keys[i].name, sizeof keys[i].name, "%s", names[i]);
        keys[i].frame = (uint32_t)(i * 10);
        keys[i].pos[1] = 0.5f * (float)i;
        keys[i].rot[3] = 1;
        memcpy(keys[i].interp, kire_vmd_interp_linear, 64);
    }
    kire_vmd_ik_state ik[2] = {{"左足ＩＫ", {0}, 0}, {"右足ＩＫ", {0}, 1}};
    kire_vmd_property_key pk = {0, 1, 2, ik};
    v.bone_keys = keys;
    v.n_bone_keys = 3;
    v.property_keys = &pk;
    v.n_property_keys = 1;
    v.n_sections = 6;
    char path[256];
    tmp_path(path, sizeof path, "synthetic.vmd");
    kire_error err;
    assert_int_equal(kire_vmd_write(path, &v, 1, &err), KIRE_OK);
    size_t n = 0;
    unsigned char *data = slurp(path, &n);
    /* 50 header + 4 + 3 x 111 + 4 (morphs) + 3 x 4 (camera, light, shadow) + property key */
    assert_int_equal(n, 50 + 4 + 3 * 111 + 4 + 12 + 4 + 9 + 2 * 21);
    assert_memory_equal(data + 54, "\x83\x5A\x83\x93\x83\x5E\x81\x5B", 8); /* センター in Shift-JIS */
    kire_vmd back;
    assert_int_equal(kire_vmd_parse(data, n, path, &back, &err), KIRE_OK);
    assert_same_keys(&v, &back);
    kire_vmd_free(&back);
    assert_truncations_refused(data, n, 0);
    /* A count that promises more than the file holds. */
    data[50] = 0xFF;
    assert_int_equal(kire_vmd_parse(data, n, "corrupt", &back, &err), KIRE_ERR_FORMAT);
    /* A name longer than its field is refused, not cut. */
    snprintf(keys[0].name, sizeof keys[0].name, "とても長いボーンの名前です");
    assert_int_equal(kire_vmd_write(path, &v, 1, &err), KIRE_ERR_ARG);
    assert_non_null(strstr(err.msg, "とても長い"));
    free(data);
    unlink(path);
}

static void test_vmd_shared_round_trip(void **state)
{
    (void)state;
    int ran = 0;
    for (size_t i = 0; i < sizeof dances / sizeof dances[0]; i++) {
        const char *p = shared_path(dances[i]);
        if (!p) continue;
        kire_vmd v, back;
        kire_error err;
        assert_int_equal(kire_vmd_read(p, &v, &err), KIRE_OK);
        char out[256];
        tmp_path(out, sizeof out, "round.vmd");
        assert_int_equal(kire_vmd_write(out, &v, 1, &err), KIRE_OK);
        assert_int_equal(kire_vmd_read(out, &back, &err), KIRE_OK);
        assert_same_keys(&v, &back);
        size_t na = 0, nb = 0;
        unsigned char *a = slurp(p, &na), *b = slurp(out, &nb);
        print_message("%s: '%s', %d bone keys, %d morph keys, %u camera keys, %d property keys, %d sections; "
                      "written back %s\n", dances[i], v.model_name, v.n_bone_keys, v.n_morph_keys, v.n_camera,
                      v.n_property_keys, v.n_sections, na == nb && !memcmp(a, b, na) ? "byte for byte" : "with other bytes");
        assert_true(na == nb && !memcmp(a, b, na));
        if (i == 2) assert_truncations_refused(a, na, 0);
        free(a);
        free(b);
        unlink(out);
        kire_vmd_free(&v);
        kire_vmd_free(&back);
        ran++;
    }
    if (!ran) skip();
}

static void test_models(void **state)
{
    (void)state;
    static const struct { const char *path; int bones, iks; } models[] = {
        {"mmd/models/miku_v2/miku_v2.pmd", 140, 7},
        {"mmd/models/mei/mei.pmd", 142, 4},
        {"mmd/models/gene/Gene_light.pmx", 224, 6},
    };
    static const char *const standard[] = {"センター", "上半身", "下半身", "首", "頭", "左腕", "左ひじ", "左手首",
                                           "右足", "右ひざ", "右足首", "左足ＩＫ", "右つま先ＩＫ"};
    int ran = 0;
    for (size_t i = 0; i < 3; i++) {
        const char *p = shared_path(models[i].path);
        if (!p) continue;
        kire_mmd_model m;
        kire_error err;
        assert_int_equal(kire_mmd_model_read(p, &m, &err), KIRE_OK);
        int iks = 0;
        for (int b = 0; b < m.n_bones; b++) iks += m.bone[b].ik_target >= 0;
        print_message("%s: '%s', %d bones, %d IK, %d rigid bodies\n", models[i].path, m.name, m.n_bones, iks, m.n_rigid);
        assert_int_equal(m.n_bones, models[i].bones);
        assert_int_equal(iks, models[i].iks);
        for (size_t k = 0; k < sizeof standard / sizeof standard[0]; k++)
            if (kire_mmd_bone_find(&m, standard[k]) < 0) fail_msg("%s: no bone %s", models[i].path, standard[k]);
        int ik = kire_mmd_bone_find(&m, "左足ＩＫ");
        assert_int_equal(m.bone[ik].ik_target, kire_mmd_bone_find(&m, "左足首"));
        assert_int_equal(m.bone[ik].n_links, 2);
        if (strstr(p, ".pmx")) assert_true(m.n_rigid > 0);
        size_t n = 0;
        unsigned char *data = slurp(p, &n);
        assert_truncations_refused(data, n, 1);
        free(data);
        kire_mmd_model_free(&m);
        ran++;
    }
    if (!ran) skip();
}

/* Angle (degrees) between two bone directions, one in MMD axes and one in Kire's. */
static double angle_mmd_kire(const float *a0, const float *a1, const float *k0, const float *k1)
{
    double u[3] = {a1[0] - a0[0], a1[1] - a0[1], -(a1[2] - a0[2])}, v[3] = {k1[0] - k0[0], k1[1] - k0[1], k1[2] - k0[2]};
    double d = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) *
                                                          sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
    return acos(fmax(-1, fmin(1, d))) * 180 / M_PI;
}

/* Kire's demo motion on a model: limbs point where Kire's point, 足ＩＫ at Kire's ankle. */
static void check_export(const kire_mmd_model *model, const char *label)
{
    kire_motion m;
    kire_error err;
    assert_int_equal(kire_demo_motion(4, 30, &m, &err), KIRE_OK);
    kire_mmd_export_opts o;
    kire_mmd_export_opts_default(&o);
    kire_vmd v;
    kire_mmd_export_info info;
    assert_int_equal(kire_mmd_from_motion(&m, model, &o, &v, &info, &err), KIRE_OK);
    kire_mmd_model std_model;
    if (!model) {
        assert_int_equal(kire_mmd_model_standard(&std_model, &err), KIRE_OK);
        model = &std_model;
    }
    assert_int_equal(info.n_frames, m.n_frames);
    assert_true(info.leg_ik);
    const int J = m.skel.n_joints, nb = model->n_bones;
    float *wp = malloc((size_t)m.n_frames * J * 3 * sizeof(float)), *mp = malloc((size_t)nb * 3 * sizeof(float));
    kire_motion_fk(&m, wp, NULL);
    static const struct { const char *a, *b; int ja, jb; } limbs[] = {
        {"左腕", "左ひじ", KIRE_J_LARM, KIRE_J_LFOREARM},  {"左ひじ", "左手首", KIRE_J_LFOREARM, KIRE_J_LHAND},
        {"右腕", "右ひじ", KIRE_J_RARM, KIRE_J_RFOREARM},  {"右ひじ", "右手首", KIRE_J_RFOREARM, KIRE_J_RHAND},
        {"左足", "左ひざ", KIRE_J_LUPLEG, KIRE_J_LLEG},    {"左ひざ", "左足首", KIRE_J_LLEG, KIRE_J_LFOOT},
        {"右足", "右ひざ", KIRE_J_RUPLEG, KIRE_J_RLEG},    {"右ひざ", "右足首", KIRE_J_RLEG, KIRE_J_RFOOT},
        {"首", "頭", KIRE_J_NECK, KIRE_J_HEAD},
    };
    double worst = 0, ik_gap = 0;
    for (int f = 0; f < m.n_frames; f += 7) {
        assert_int_equal(kire_mmd_pose(model, &v, (uint32_t)f, mp, &err), KIRE_OK);
        const float *k = &wp[(size_t)f * J * 3];
        for (size_t i = 0; i < sizeof limbs / sizeof limbs[0]; i++) {
            int a = kire_mmd_bone_find(model, limbs[i].a), b = kire_mmd_bone_find(model, limbs[i].b);
            double ang = angle_mmd_kire(&mp[a * 3], &mp[b * 3], &k[limbs[i].ja * 3], &k[limbs[i].jb * 3]);
            worst = fmax(worst, ang);
        }
        for (int s = 0; s < 2; s++) { /* 足ＩＫ near the FK ankle, and always within the leg's reach */
            int ik = kire_mmd_bone_find(model, s ? "右足ＩＫ" : "左足ＩＫ"), an = kire_mmd_bone_find(model, s ? "右足首" : "左足首");
            int hip = kire_mmd_bone_find(model, s ? "右足" : "左足"), kn = kire_mmd_bone_find(model, s ? "右ひざ" : "左ひざ");
            double d = 0, r = 0, l1 = 0, l2 = 0;
            for (int c = 0; c < 3; c++) {
                d += pow(mp[ik * 3 + c] - mp[an * 3 + c], 2);
                r += pow(mp[ik * 3 + c] - mp[hip * 3 + c], 2);
                l1 += pow(model->bone[kn].pos[c] - model->bone[hip].pos[c], 2);
                l2 += pow(model->bone[an].pos[c] - model->bone[kn].pos[c], 2);
            }
            ik_gap = fmax(ik_gap, sqrt(d) * info.scale);
            assert_true(sqrt(r) <= sqrt(l1) + sqrt(l2) + 1e-3);
        }
    }
    print_message("%s: %d keys (%d bones x %d frames), %.4f m per unit, limbs within %.2f deg of Kire's, "
                  "足ＩＫ within %.1f cm of the FK ankle\n", label, v.n_bone_keys, info.n_bones, info.n_frames, info.scale,
                  worst, ik_gap * 100);
    assert_true(worst < 1.0);
    assert_true(ik_gap < 0.08); /* the model's legs are not Kire's shape: its own IK closes the gap */
    /* Every key's name fits its field, and the file reads back. */
    char path[256];
    tmp_path(path, sizeof path, "export.vmd");
    assert_int_equal(kire_vmd_write(path, &v, 1, &err), KIRE_OK);
    kire_vmd back;
    assert_int_equal(kire_vmd_read(path, &back, &err), KIRE_OK);
    assert_same_keys(&v, &back);
    kire_vmd_free(&back);
    /* FK legs: no 足ＩＫ keys, and a property key turning leg IK off. */
    kire_vmd fk;
    o.fk_legs = 1;
    assert_int_equal(kire_mmd_from_motion(&m, model, &o, &fk, &info, &err), KIRE_OK);
    assert_false(info.leg_ik);
    for (int i = 0; i < fk.n_bone_keys; i++) assert_null(strstr(fk.bone_keys[i].name, "足ＩＫ"));
    assert_int_equal(fk.n_property_keys, 1);
    int off = 0;
    for (int j = 0; j < fk.property_keys[0].n_ik; j++) off += !fk.property_keys[0].ik[j].enabled;
    assert_true(off >= 4);
    assert_int_equal(kire_vmd_write(path, &fk, 1, &err), KIRE_OK);
    kire_vmd_free(&fk);
    unlink(path);
    free(wp);
    free(mp);
    kire_vmd_free(&v);
    if (model == &std_model) kire_mmd_model_free(&std_model);
    kire_motion_free(&m);
}

static void test_export_standard(void **state)
{
    (void)state;
    check_export(NULL, "built-in standard model");
}

static void test_export_shared_models(void **state)
{
    (void)state;
    const char *paths[] = {"mmd/models/miku_v2/miku_v2.pmd", "mmd/models/gene/Gene_light.pmx"};
    int ran = 0;
    for (int i = 0; i < 2; i++) {
        const char *p = shared_path(paths[i]);
        if (!p) continue;
        kire_mmd_model m;
        kire_error err;
        assert_int_equal(kire_mmd_model_read(p, &m, &err), KIRE_OK);
        check_export(&m, paths[i]);
        kire_mmd_model_free(&m);
        ran++;
    }
    if (!ran) skip();
}

/* A motion without Kire's skeleton is refused with a message saying what to do. */
static void test_export_refuses_other_skeletons(void **state)
{
    (void)state;
    kire_skeleton s;
    kire_error err;
    assert_int_equal(kire_skeleton_alloc(&s, 1, &err), KIRE_OK);
    snprintf(s.name[0], KIRE_NAME_MAX, "Root");
    s.parent[0] = -1;
    kire_motion m;
    assert_int_equal(kire_motion_alloc(&m, &s, 3, 1 / 30.0, &err), KIRE_OK);
    kire_vmd v;
    assert_int_equal(kire_mmd_from_motion(&m, NULL, NULL, &v, NULL, &err), KIRE_ERR_UNSUPPORTED);
    assert_non_null(strstr(err.msg, "Kire's skeleton"));
    kire_motion_free(&m);
    kire_skeleton_free(&s);
}

/* VMD -> Kire motion -> VMD with nothing changed gives every key back (Bezier
 * evaluation at the keys themselves, twists folded and unfolded). */
static void test_vmd_motion_round_trip(void **state)
{
    (void)state;
    const char *pm = shared_path("mmd/models/miku_v2/miku_v2.pmd"), *pv = shared_path("mmd/motions/wavefile/wavefile_v2.vmd");
    if (!pm || !pv) skip();
    kire_mmd_model model;
    kire_vmd v, back;
    kire_motion m;
    kire_error err;
    assert_int_equal(kire_mmd_model_read(pm, &model, &err), KIRE_OK);
    assert_int_equal(kire_vmd_read(pv, &v, &err), KIRE_OK);
    assert_int_equal(kire_mmd_to_motion(&model, &v, 0.08, &m, &err), KIRE_OK);
    assert_int_equal(kire_mmd_from_vmd_motion(&model, &v, &m, 0.08, NULL, NULL, &back, &err), KIRE_OK);
    /* Every input key of a model bone, found at its frame in the every-frame output. */
    int checked = 0;
    double worst = 0;
    for (int i = 0; i < v.n_bone_keys; i += 7) {
        const kire_vmd_bone_key *a = &v.bone_keys[i];
        if (kire_mmd_bone_find(&model, a->name) < 0) continue;
        for (int j = 0; j < back.n_bone_keys; j++) {
            const kire_vmd_bone_key *b = &back.bone_keys[j];
            if (b->frame != a->frame || strcmp(b->name, a->name)) continue;
            double dot = 0;
            for (int c = 0; c < 4; c++) dot += (double)a->rot[c] * b->rot[c];
            double n = sqrt((double)a->rot[0] * a->rot[0] + (double)a->rot[1] * a->rot[1] + (double)a->rot[2] * a->rot[2] + (double)a->rot[3] * a->rot[3]);
            worst = fmax(worst, 1 - fabs(dot) / n);
            for (int c = 0; c < 3; c++) worst = fmax(worst, fabs(a->pos[c] - b->pos[c]));
            checked++;
            break;
        }
    }
    print_message("wavefile on Miku: %d joints (twists folded) x %d frames; %d keys checked, largest difference %.2g\n",
                  m.skel.n_joints, m.n_frames, checked, worst);
    assert_true(checked > 1000);
    assert_true(worst < 1e-4);
    kire_vmd_free(&back);
    kire_vmd_free(&v);
    kire_motion_free(&m);
    kire_mmd_model_free(&model);
}

/* A VMD's legs posed for a BVH (kire_mmd_bake): on the standard model, the
 * hips lowered 3 units (a crouch) and 左足ＩＫ moved forward, the left ankle
 * comes to 左足ＩＫ once the knee has started to bend (from a straight knee
 * MMD's CCD bends it slowly), the knee turns about its X axis alone and
 * within its limit, the toe points at 左つま先ＩＫ; 右足ＩＫ switched off
 * from frame 20 leaves the right leg as its keys had it (tests/
 * mmd_player_test.sh compares a real dance with three.js's MMD player). Miku v2's second and third roots
 * (her 足ＩＫ) hang from センター with their world motion kept. */
static double dist3(const float *a, const float *b) { return sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2)); }

static void test_vmd_bake(void **state)
{
    (void)state;
    kire_mmd_model model;
    kire_error err;
    assert_int_equal(kire_mmd_model_standard(&model, &err), KIRE_OK);
    kire_vmd_bone_key keys[6];
    memset(keys, 0, sizeof keys);
    const char *names[6] = {"センター", "センター", "左足ＩＫ", "左足ＩＫ", "右足ＩＫ", "左つま先ＩＫ"};
    for (int i = 0; i < 6; i++) {
        snprintf(keys[i].name, sizeof keys[i].name, "%s", names[i]);
        keys[i].frame = i == 1 || i == 3 ? 30 : 0;
        keys[i].rot[3] = 1;
        memcpy(keys[i].interp, kire_vmd_interp_linear, 64);
    }
    keys[1].pos[1] = -3;                      /* the hips 24 cm lower at frame 30 */
    keys[3].pos[1] = 1.5f, keys[3].pos[2] = -2; /* the left foot lifted and forward (MMD's front is -Z) */
    kire_vmd_ik_state ik[1] = {{"右足ＩＫ", {0}, 0}};
    kire_vmd_property_key pk = {20, 1, 1, ik};
    kire_vmd v;
    memset(&v, 0, sizeof v);
    v.bone_keys = keys, v.n_bone_keys = 6, v.property_keys = &pk, v.n_property_keys = 1, v.n_sections = 6;
    kire_motion m, fk;
    assert_int_equal(kire_mmd_to_motion(&model, &v, 0.08, &m, &err), KIRE_OK);
    assert_int_equal(kire_motion_copy(&fk, &m, &err), KIRE_OK);
    assert_int_equal(kire_mmd_bake(&model, &v, &m, &err), KIRE_OK);
    const int J = m.skel.n_joints, F = m.n_frames;
    float *wp = malloc((size_t)F * J * 3 * sizeof *wp), *wr = malloc((size_t)F * J * 4 * sizeof *wr);
    assert_int_equal(kire_motion_fk(&m, wp, wr), KIRE_OK);
    int an = -1, kn = -1, ik_l = -1, toe = -1, toe_ik = -1, r_kn = -1;
    for (int j = 0; j < J; j++) {
        const char *n = m.skel.name[j];
        if (!strcmp(n, "左足首")) an = j;
        if (!strcmp(n, "左ひざ")) kn = j;
        if (!strcmp(n, "左足ＩＫ")) ik_l = j;
        if (!strcmp(n, "左つま先")) toe = j;
        if (!strcmp(n, "左つま先ＩＫ")) toe_ik = j;
        if (!strcmp(n, "右ひざ")) r_kn = j;
    }
    assert_true(an >= 0 && kn >= 0 && ik_l >= 0 && toe >= 0 && toe_ik >= 0 && r_kn >= 0);
    double worst_ankle = 0, worst_toe = 0, bend = 0;
    for (int f = 0; f < F; f++) {
        /* From a straight knee CCD bends it slowly (as in MMD): by frame 10 the leg is bent 20 degrees. */
        if (f >= 10) worst_ankle = fmax(worst_ankle, dist3(&wp[((size_t)f * J + an) * 3], &wp[((size_t)f * J + ik_l) * 3]));
        const float *q = &m.local_rot[((size_t)f * J + kn) * 4];
        assert_float_equal(q[2], 0, 1e-6);
        assert_float_equal(q[3], 0, 1e-6);
        double a = 2 * atan2(q[1], q[0]); /* Kire's axes: MMD's limit -180..-0.5 degrees about X is 0.5..180 */
        assert_true(a >= 0.5 * M_PI / 180 - 1e-4 && a <= M_PI + 1e-4);
        bend = fmax(bend, a);
        const float *A = &wp[((size_t)f * J + an) * 3], *T = &wp[((size_t)f * J + toe) * 3], *G = &wp[((size_t)f * J + toe_ik) * 3];
        double u[3], g[3], nu = 0, ng = 0, d = 0;
        for (int c = 0; c < 3; c++) u[c] = T[c] - A[c], g[c] = G[c] - A[c], nu += u[c] * u[c], ng += g[c] * g[c], d += u[c] * g[c];
        worst_toe = fmax(worst_toe, acos(fmin(1, d / sqrt(nu * ng))) * 180 / M_PI);
        if (f >= 20) /* the right leg's IK off: its keys' rotation (none: the rest pose) */
            for (int c = 0; c < 4; c++)
                assert_float_equal(m.local_rot[((size_t)f * J + r_kn) * 4 + c], fk.local_rot[((size_t)f * J + r_kn) * 4 + c], 1e-6);
    }
    print_message("bake: left ankle within %.3f mm of 左足ＩＫ (frames 10-30), knee bent up to %.0f degrees, toe %.2f degrees off its IK\n",
                  worst_ankle * 1000, bend * 180 / M_PI, worst_toe);
    assert_true(worst_ankle < 1e-3);
    assert_true(bend > 30 * M_PI / 180); /* the crouch bends it */
    assert_true(worst_toe < 1.0);
    free(wp), free(wr);
    kire_motion_free(&m);
    kire_motion_free(&fk);
    kire_mmd_model_free(&model);

    const char *pm = shared_path("mmd/models/miku_v2/miku_v2.pmd");
    if (!pm) return;
    assert_int_equal(kire_mmd_model_read(pm, &model, &err), KIRE_OK);
    assert_int_equal(kire_mmd_to_motion(&model, &v, 0.08, &m, &err), KIRE_OK);
    int roots = 0;
    for (int j = 0; j < m.skel.n_joints; j++) roots += m.skel.parent[j] < 0;
    assert_true(roots > 1);
    const int J2 = m.skel.n_joints, F2 = m.n_frames;
    float *before = malloc((size_t)F2 * J2 * 3 * sizeof *before), *after = malloc((size_t)F2 * J2 * 3 * sizeof *after);
    assert_int_equal(kire_motion_fk(&m, before, NULL), KIRE_OK);
    assert_int_equal(kire_mmd_bake(&model, &v, &m, &err), KIRE_OK);
    assert_int_equal(kire_motion_fk(&m, after, NULL), KIRE_OK);
    roots = 0;
    double moved = 0;
    for (int j = 0; j < J2; j++) {
        roots += m.skel.parent[j] < 0;
        if (strstr(m.skel.name[j], "ＩＫ"))
            for (int f = 0; f < F2; f++) moved = fmax(moved, dist3(&before[((size_t)f * J2 + j) * 3], &after[((size_t)f * J2 + j) * 3]));
    }
    assert_int_equal(roots, 1);
    assert_true(moved < 1e-5);
    char path[256];
    tmp_path(path, sizeof path, "miku.bvh");
    assert_int_equal(kire_bvh_write(path, &m, NULL, &err), KIRE_OK); /* one root: a BVH takes it */
    unlink(path);
    free(before), free(after);
    kire_motion_free(&m);
    kire_mmd_model_free(&model);
}

static int cmp_key_bytes(const void *a, const void *b) { return memcmp(a, b, sizeof(kire_vmd_bone_key)); }

/* Kire's emphasis on an MMD dance: the hands snap per movement, their paths
 * are kept; bones it does not touch keep their own keys; strength 0 gives
 * the file's keys back. On the shared dance and on Kire's own exported VMD. */
static void check_vmd_emphasis(const kire_mmd_model *model, const kire_vmd *v, const char *label)
{
    kire_emphasis_opts o;
    kire_emphasis_opts_default(&o);
    o.penetration = 0; /* the emphasis alone keeps the path exactly (test_body tests the pass) */
    kire_vmd out;
    kire_emphasis_report rep;
    kire_motion em;
    kire_error err;
    assert_int_equal(kire_mmd_emphasize(model, v, &o, &out, &rep, &em, &err), KIRE_OK);
    kire_emphasis_metrics met;
    assert_int_equal(kire_emphasis_measure(&rep, &em, &met, &err), KIRE_OK);
    double in = 0, o_ = 0;
    int n = 0;
    for (int l = 0; l < 2; l++) {
        in += met.limb[l].movement_peak_in * met.limb[l].n_movements;
        o_ += met.limb[l].movement_peak_out * met.limb[l].n_movements;
        n += met.limb[l].n_movements;
        assert_true(met.limb[l].p95_path_dev_mm <= 1.0);
        assert_int_equal(met.limb[l].n_over_ceiling, 0);
    }
    print_message("%s: hands %d movements, time to peak %.2f -> %.2f, path p95 %.3f / %.3f mm; %d keys -> %d\n", label, n,
                  in / n, o_ / n, met.limb[0].p95_path_dev_mm, met.limb[1].p95_path_dev_mm, v->n_bone_keys, out.n_bone_keys);
    assert_true(n >= 4);
    assert_true(o_ / n <= 0.25);
    assert_int_equal(out.n_morph_keys, v->n_morph_keys);
    /* The legs are untouched: every 足ＩＫ key is the input's. */
    for (int i = 0; i < out.n_bone_keys; i++)
        if (strstr(out.bone_keys[i].name, "足ＩＫ")) {
            int found = 0;
            for (int j = 0; j < v->n_bone_keys && !found; j++)
                found = !memcmp(&out.bone_keys[i], &v->bone_keys[j], sizeof out.bone_keys[i]);
            assert_true(found);
        }
    kire_vmd_free(&out);
    kire_emphasis_metrics_free(&met);
    kire_emphasis_report_free(&rep);
    kire_motion_free(&em);
    o.strength = 0; /* every key back, those of bones the model lacks too */
    assert_int_equal(kire_mmd_emphasize(model, v, &o, &out, NULL, NULL, &err), KIRE_OK);
    assert_int_equal(out.n_bone_keys, v->n_bone_keys);
    kire_vmd_bone_key *a = malloc((size_t)v->n_bone_keys * sizeof *a);
    memcpy(a, v->bone_keys, (size_t)v->n_bone_keys * sizeof *a);
    qsort(a, (size_t)v->n_bone_keys, sizeof *a, cmp_key_bytes);
    qsort(out.bone_keys, (size_t)out.n_bone_keys, sizeof *a, cmp_key_bytes);
    assert_memory_equal(a, out.bone_keys, (size_t)v->n_bone_keys * sizeof *a);
    free(a);
    kire_vmd_free(&out);
}

static void test_vmd_emphasis(void **state)
{
    (void)state;
    kire_mmd_model std_model;
    kire_motion demo;
    kire_vmd v;
    kire_error err;
    assert_int_equal(kire_mmd_model_standard(&std_model, &err), KIRE_OK);
    assert_int_equal(kire_demo_motion(8, 30, &demo, &err), KIRE_OK);
    assert_int_equal(kire_mmd_from_motion(&demo, &std_model, NULL, &v, NULL, &err), KIRE_OK);
    check_vmd_emphasis(&std_model, &v, "Kire's demo as VMD");
    kire_vmd_free(&v);
    kire_motion_free(&demo);
    kire_mmd_model_free(&std_model);
    const char *pm = shared_path("mmd/models/miku_v2/miku_v2.pmd"), *pv = shared_path("mmd/motions/wavefile/wavefile_v2.vmd");
    if (!pm || !pv) return;
    kire_mmd_model model;
    assert_int_equal(kire_mmd_model_read(pm, &model, &err), KIRE_OK);
    assert_int_equal(kire_vmd_read(pv, &v, &err), KIRE_OK);
    check_vmd_emphasis(&model, &v, "wavefile on Miku");
    kire_vmd_free(&v);
    kire_mmd_model_free(&model);
}

/* Keys at the control points: far fewer keys, wrists and feet within 1 cm of every-frame. */
static void check_reduce(const kire_mmd_model *model, const kire_vmd *every, const kire_emphasis_report *rep, const char *label)
{
    int cap = 400000, *frames = malloc((size_t)cap * sizeof(int)), *bones = malloc((size_t)cap * sizeof(int));
    int n = kire_mmd_control_frames(model, rep, frames, bones, cap);
    kire_vmd keys;
    kire_error err;
    double t0 = kire_clock_seconds();
    assert_int_equal(kire_vmd_reduce(model, every, frames, bones, n, NULL, &keys, &err), KIRE_OK);
    double ms = (kire_clock_seconds() - t0) * 1e3, worst;
    assert_int_equal(kire_vmd_compare(model, every, &keys, 0.08, &worst, &err), KIRE_OK);
    print_message("%s: %d control-point keys; %d keys every frame -> %d keyframes (%.0f%%), wrists and feet within %.2f cm; %.0f ms\n",
                  label, n, every->n_bone_keys, keys.n_bone_keys, 100.0 * keys.n_bone_keys / every->n_bone_keys, worst * 100, ms);
    assert_true(worst <= 0.01);
    assert_true(keys.n_bone_keys < every->n_bone_keys);
    char path[256];
    tmp_path(path, sizeof path, "keys.vmd");
    assert_int_equal(kire_vmd_write(path, &keys, 1, &err), KIRE_OK);
    unlink(path);
    kire_vmd_free(&keys);
    free(frames);
    free(bones);
}

static void test_keys_at_control_points(void **state)
{
    (void)state;
    kire_mmd_model std_model;
    kire_motion demo, em;
    kire_vmd every;
    kire_error err;
    assert_int_equal(kire_mmd_model_standard(&std_model, &err), KIRE_OK);
    assert_int_equal(kire_demo_motion(8, 30, &demo, &err), KIRE_OK);
    kire_emphasis_report rep;
    assert_int_equal(kire_emphasize(&demo, NULL, &em, &rep, &err), KIRE_OK);
    assert_int_equal(kire_mmd_from_motion(&em, &std_model, NULL, &every, NULL, &err), KIRE_OK);
    check_reduce(&std_model, &every, &rep, "Kire's demo, emphasised, as VMD");
    kire_vmd_free(&every);
    kire_emphasis_report_free(&rep);
    kire_motion_free(&em);
    kire_motion_free(&demo);
    kire_mmd_model_free(&std_model);
    const char *pm = shared_path("mmd/models/miku_v2/miku_v2.pmd"), *pv = shared_path("mmd/motions/wavefile/wavefile_v2.vmd");
    if (!pm || !pv) return;
    kire_mmd_model model;
    kire_vmd v;
    assert_int_equal(kire_mmd_model_read(pm, &model, &err), KIRE_OK);
    assert_int_equal(kire_vmd_read(pv, &v, &err), KIRE_OK);
    assert_int_equal(kire_mmd_emphasize(&model, &v, NULL, &every, &rep, NULL, &err), KIRE_OK);
    check_reduce(&model, &every, &rep, "wavefile on Miku, emphasised");
    kire_vmd_free(&every);
    kire_emphasis_report_free(&rep);
    kire_vmd_free(&v);
    kire_mmd_model_free(&model);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vmd_synthetic),
        cmocka_unit_test(test_vmd_shared_round_trip),
        cmocka_unit_test(test_models),
        cmocka_unit_test(test_export_standard),
        cmocka_unit_test(test_export_shared_models),
        cmocka_unit_test(test_export_refuses_other_skeletons),
        cmocka_unit_test(test_vmd_motion_round_trip),
        cmocka_unit_test(test_vmd_bake),
        cmocka_unit_test(test_vmd_emphasis),
        cmocka_unit_test(test_keys_at_control_points),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
