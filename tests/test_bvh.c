/*
 * test_bvh.c — Euler conversions in every axis order, BVH reading of every
 * shared mocap file (6-channel joints, mixed orders, 120 fps, fingers, CMU
 * units), round trips (read -> write -> read: same joint positions),
 * continuity of written angles, and errors naming file and line.
 */
#include "test_util.h"

#include "kire/bvh.h"

static void test_euler_all_orders(void **state)
{
    (void)state;
    static const int orders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    unsigned seed = 3;
    for (int o = 0; o < 6; o++)
        for (int t = 0; t < 200; t++) {
            double ang[3];
            for (int k = 0; k < 3; k++) {
                seed = seed * 1103515245u + 12345u;
                ang[k] = ((seed >> 8) % 20000) / 20000.0 * 2 * M_PI - M_PI;
            }
            if (t == 0) ang[1] = M_PI / 2; /* gimbal lock */
            float q[4], q2[4];
            kire_quat_from_euler(orders[o], ang, 3, q);
            double back[3];
            kire_quat_to_euler(q, orders[o], NULL, back);
            kire_quat_from_euler(orders[o], back, 3, q2);
            double dot = fabs((double)q[0] * q2[0] + (double)q[1] * q2[1] + (double)q[2] * q2[2] + (double)q[3] * q2[3]);
            if (dot < 1 - 1e-6) fail_msg("order %d: angles %g %g %g -> %g %g %g", o, ang[0], ang[1], ang[2], back[0], back[1], back[2]);
        }
    /* Continuity: a rotation swept past 180 degrees keeps increasing instead of jumping to -180. */
    int zxy[3] = {2, 0, 1};
    double prev[3] = {0, 0, 0}, cur[3];
    for (int i = 0; i <= 100; i++) {
        double a[3] = {i * 0.05, 0.3, -0.2};
        float q[4];
        kire_quat_from_euler(zxy, a, 3, q);
        kire_quat_to_euler(q, zxy, i ? prev : NULL, cur);
        assert_near(cur[0], a[0], 1e-4);
        memcpy(prev, cur, sizeof cur);
    }
}

static const char *shared_bvh[] = {
    "bvh/bandai-namco/dataset-1_bow_normal_001.bvh",   "bvh/bandai-namco/dataset-1_dance-short_normal_001.bvh",
    "bvh/bandai-namco/dataset-1_kick_normal_001.bvh",  "bvh/bandai-namco/dataset-1_punch_normal_001.bvh",
    "bvh/bandai-namco/dataset-1_run_normal_001.bvh",   "bvh/bandai-namco/dataset-1_walk_normal_001.bvh",
    "bvh/bandai-namco/dataset-2_walk_normal_001.bvh",  "bvh/cmu/131_01.bvh",
    "bvh/cmu/131_03.bvh",                              "bvh/cmu/salsa_60_01.bvh",
};

static void test_shared_files_round_trip(void **state)
{
    (void)state;
    int ran = 0;
    for (size_t i = 0; i < sizeof shared_bvh / sizeof shared_bvh[0]; i++) {
        const char *p = shared_path(shared_bvh[i]);
        if (!p) continue;
        kire_motion a, b;
        kire_error err;
        if (kire_bvh_read(p, NULL, &a, &err)) fail_msg("%s", err.msg);
        assert_true(a.n_frames > 10);
        /* Units come out in metres: a standing person's hips are 0.6..1.3 m from the lowest joint. */
        const int J = a.skel.n_joints;
        float *wa = malloc((size_t)a.n_frames * J * 3 * sizeof(float));
        kire_motion_fk(&a, wa, NULL);
        float lo = 1e9f, hi = -1e9f;
        for (int j = 0; j < J; j++) {
            lo = fminf(lo, wa[j * 3 + 1]);
            hi = fmaxf(hi, wa[j * 3 + 1]);
        }
        if (!(hi - lo > 1.0f && hi - lo < 2.3f)) fail_msg("%s: first-frame height %.2f m", p, hi - lo);
        char out[512];
        snprintf(out, sizeof out, "%s/rt.bvh", test_tmpdir());
        kire_bvh_write_opts wo = {0, 1};
        if (kire_bvh_write(out, &a, &wo, &err)) fail_msg("%s", err.msg);
        if (kire_bvh_read(out, NULL, &b, &err)) fail_msg("%s", err.msg);
        assert_int_equal(b.n_frames, a.n_frames);
        assert_int_equal(b.skel.n_joints, J);
        assert_near(b.frame_time, a.frame_time, 1e-8);
        assert_near(b.file_unit, a.file_unit, 1e-12);
        for (int j = 0; j < J; j++) {
            assert_string_equal(a.skel.name[j], b.skel.name[j]);
            assert_int_equal(a.skel.parent[j], b.skel.parent[j]);
            assert_int_equal(a.skel.n_channels[j], b.skel.n_channels[j]);
            assert_memory_equal(a.skel.channel[j], b.skel.channel[j], a.skel.n_channels[j]);
        }
        float *wb = malloc((size_t)b.n_frames * J * 3 * sizeof(float));
        kire_motion_fk(&b, wb, NULL);
        double worst = 0;
        for (size_t k = 0; k < (size_t)a.n_frames * J * 3; k++) worst = fmax(worst, fabs(wa[k] - wb[k]));
        print_message("%s: %d joints, %d frames at %.0f fps, unit %.4g m, round trip %.2g m\n", shared_bvh[i], J,
                      a.n_frames, 1 / a.frame_time, a.file_unit, worst);
        assert_true(worst < 1e-5);
        /* Written Euler channels never jump by more than 180 degrees between frames. */
        FILE *f = fopen(out, "r");
        char line[1 << 16];
        double *prevv = NULL;
        int nvals = 0, in_motion = 0;
        while (fgets(line, sizeof line, f)) {
            if (!strncmp(line, "Frame Time:", 11)) {
                in_motion = 1;
                continue;
            }
            if (!in_motion) continue;
            double vals[2048];
            int n = 0;
            char *s = line, *e;
            while (n < 2048) {
                double v = strtod(s, &e);
                if (e == s) break;
                vals[n++] = v;
                s = e;
            }
            if (prevv)
                for (int k = 0; k < n && k < nvals; k++)
                    if (fabs(vals[k] - prevv[k]) > 180) fail_msg("%s: channel %d jumps %g -> %g", shared_bvh[i], k, prevv[k], vals[k]);
            free(prevv);
            prevv = malloc((size_t)n * sizeof(double));
            memcpy(prevv, vals, (size_t)n * sizeof(double));
            nvals = n;
        }
        free(prevv);
        fclose(f);
        free(wa);
        free(wb);
        kire_motion_free(&a);
        kire_motion_free(&b);
        ran++;
    }
    if (!ran) skip();
}

static const char *good =
    "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    " JOINT Spine\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "  End Site\n  {\n   OFFSET 0 10 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n"
    "1 90 2 0 0 0 0 0 0\n1 90 2 90 0 0 0 0 0\n";

static void test_small_file_semantics(void **state)
{
    (void)state;
    kire_motion m;
    kire_error err;
    kire_bvh_read_opts o = {0.01};
    assert_int_equal(kire_bvh_parse(good, strlen(good), "small.bvh", &o, &m, &err), KIRE_OK);
    assert_int_equal(m.skel.n_joints, 2);
    assert_true(m.skel.has_end[1]);
    float wp[2 * 2 * 3];
    kire_motion_fk(&m, wp, NULL);
    /* Frame 0: root at (0.01, 0.9, 0.02) m, spine 0.1 m above it. */
    assert_near(wp[0], 0.01, 1e-6);
    assert_near(wp[1], 0.90, 1e-6);
    assert_near(wp[4], 1.00, 1e-6);
    /* Frame 1: root turned 90 degrees about Z: the spine points along -X. */
    assert_near(wp[6 + 3], 0.01 - 0.10, 1e-6);
    assert_near(wp[6 + 4], 0.90, 1e-6);
    kire_motion_free(&m);
}

static void test_broken_files(void **state)
{
    (void)state;
    static const struct { const char *text; int line; } bad[] = {
        {"", 1},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0\n}\n", 5},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Qrotation\n}\n", 5},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n1\n2\n", 12},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0\n1\n", 9},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\nnan\n", 10},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 9 Zrotation\n}\n", 5},
        {"not a bvh at all", 1},
        /* One frame a line with exactly the channels' values; the frame count honest (issue 11). */
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 2 Zrotation Xrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n4 5\n", 10},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 2 Zrotation Xrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1\n2 3\n", 10},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1\n2\n3\n", 11},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1\njunk\n", 11},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n}\nMOTION\nFrames: 9000000\nFrame Time: 0.1\n1\n", 9},
        {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 0\n}\nMOTION\nFrames: 5\nFrame Time: 0.1\n", 9},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        kire_motion m;
        kire_error err;
        kire_status st = kire_bvh_parse(bad[i].text, strlen(bad[i].text), "broken.bvh", NULL, &m, &err);
        assert_int_equal(st, KIRE_ERR_FORMAT);
        char want[64];
        snprintf(want, sizeof want, "broken.bvh:%d:", bad[i].line);
        if (!strstr(err.msg, want)) fail_msg("case %zu: '%s' does not name %s", i, err.msg, want);
        if (i >= 8) print_message("%s\n", err.msg);
    }
    /* Every truncation of a valid file is an error or a valid motion, never a crash. */
    size_t n = strlen(good);
    for (size_t len = 0; len < n; len++) {
        kire_motion m;
        kire_error err;
        if (kire_bvh_parse(good, len, "cut.bvh", NULL, &m, &err) == KIRE_OK) kire_motion_free(&m);
    }
    kire_motion m;
    kire_error err;
    assert_int_equal(kire_bvh_read("/nonexistent.bvh", NULL, &m, &err), KIRE_ERR_IO);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_euler_all_orders),
        cmocka_unit_test(test_shared_files_round_trip),
        cmocka_unit_test(test_small_file_semantics),
        cmocka_unit_test(test_broken_files),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", test_tmpdir());
    if (system(cmd)) rc = rc ? rc : 0;
    return rc;
}
