/*
 * test_emphasis.c — motion blocks and emphasis: planted stops and sharp
 * turns found where they are, reconstruction close to the input, and on
 * every shared mocap file at the default strength: hand blocks peak early,
 * paths kept, boundary poses and bone lengths exact, no added foot sliding,
 * strength 0 gives the input back; limbs found by name; options.
 */
#include "test_util.h"

#include "kire/bvh.h"
#include "kire/emphasis.h"
#include "kire/landmarks.h"
#include "kire/motion.h"
#include "kire/render.h"

/* A hand path: still until frame 20, a straight reach to frame 50, still until 70,
 * then a V: out to frame 90 and back along a line at 60 degrees to frame 110. */
static int planted(float *x, int *stops, int *turn)
{
    int F = 130;
    for (int f = 0; f < F; f++) {
        double px, py;
        if (f <= 20) px = 0, py = 0;
        else if (f <= 50) {
            double s = (f - 20) / 30.0; /* constant speed: the stop's ends are sharp */
            px = 0.4 * s, py = 0;
        } else if (f <= 70) px = 0.4, py = 0;
        else if (f <= 90) {
            double s = (f - 70) / 20.0;
            px = 0.4 + 0.3 * s, py = 0.3 * s;
        } else if (f <= 110) {
            double s = (f - 90) / 20.0;
            px = 0.7 - 0.3 * s * cos(M_PI / 3) * 2, py = 0.3 + 0.3 * s * 0.1;
        } else px = 0.4, py = 0.33;
        x[f * 3] = (float)px;
        x[f * 3 + 1] = (float)py;
        x[f * 3 + 2] = 0;
    }
    stops[0] = 20;
    stops[1] = 50;
    stops[2] = 70;
    *turn = 90;
    return F;
}

static int has_boundary_near(const kire_blocks *b, int frame, int tol)
{
    for (int i = 0; i < b->n_cp; i++)
        if (b->cp_boundary[i] && abs(b->cp_frame[i] - frame) <= tol) return 1;
    return 0;
}

static void test_planted_stops_and_turns(void **state)
{
    (void)state;
    float x[130 * 3];
    int stops[3], turn;
    int F = planted(x, stops, &turn);
    kire_blocks b;
    kire_error err;
    assert_int_equal(kire_segment(x, F, 0.02, 5, 90, &b, &err), KIRE_OK);
    assert_true(b.cp_boundary[0] && b.cp_frame[0] == 0);
    for (int i = 0; i < 3; i++)
        if (!has_boundary_near(&b, stops[i], 2)) fail_msg("no boundary within 2 frames of the stop at %d", stops[i]);
    if (!has_boundary_near(&b, turn, 2)) fail_msg("no boundary within 2 frames of the sharp turn at %d", turn);
    /* The reach between the stops is one block of several control points, no boundary inside. */
    for (int i = 0; i < b.n_cp; i++)
        if (b.cp_boundary[i]) assert_false(b.cp_frame[i] > 24 && b.cp_frame[i] < 47);
    /* Reconstruction through the control points stays close. */
    float rec[130 * 3];
    kire_blocks_reconstruct(&b, F, rec);
    double se = 0;
    for (int f = 0; f < F; f++)
        for (int c = 0; c < 3; c++) se += pow(rec[f * 3 + c] - x[f * 3 + c], 2);
    double rms = sqrt(se / F);
    print_message("planted path: %d control points, %d blocks, reconstruction RMS %.2f mm\n", b.n_cp, b.n_blocks, rms * 1000);
    assert_true(rms < 0.005);
    kire_blocks_free(&b);
}

static const char *mocap[] = {
    "bvh/bandai-namco/dataset-1_bow_normal_001.bvh",   "bvh/bandai-namco/dataset-1_dance-short_normal_001.bvh",
    "bvh/bandai-namco/dataset-1_kick_normal_001.bvh",  "bvh/bandai-namco/dataset-1_punch_normal_001.bvh",
    "bvh/bandai-namco/dataset-1_run_normal_001.bvh",   "bvh/bandai-namco/dataset-1_walk_normal_001.bvh",
    "bvh/bandai-namco/dataset-2_walk_normal_001.bvh",  "bvh/cmu/131_01.bvh",
    "bvh/cmu/131_03.bvh",                              "bvh/cmu/salsa_60_01.bvh",
};

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void test_shared_mocap_targets(void **state)
{
    (void)state;
    double peaks[4096];
    int np = 0, ran = 0;
    for (size_t i = 0; i < sizeof mocap / sizeof mocap[0]; i++) {
        const char *p = shared_path(mocap[i]);
        if (!p) continue;
        kire_motion in, out, zero;
        kire_error err;
        assert_int_equal(kire_bvh_read(p, NULL, &in, &err), KIRE_OK);
        kire_emphasis_opts o;
        kire_emphasis_opts_default(&o);
        o.penetration = 0; /* the emphasis alone keeps the path exactly (test_body tests the pass) */
        kire_emphasis_report rep;
        if (kire_emphasize(&in, &o, &out, &rep, &err)) fail_msg("%s: %s", mocap[i], err.msg);
        for (int l = 0; l < KIRE_LIMB_COUNT; l++) assert_true(rep.limb[l].found);
        kire_emphasis_metrics m;
        assert_int_equal(kire_emphasis_measure(&rep, &out, &m, &err), KIRE_OK);
        double hand_dev = fmax(m.limb[0].p95_path_dev_mm, m.limb[1].p95_path_dev_mm);
        double hand_max = fmax(m.limb[0].max_path_dev_mm, m.limb[1].max_path_dev_mm);
        double foot_dev = fmax(m.limb[2].p95_path_dev_mm, m.limb[3].p95_path_dev_mm);
        print_message("%s: blocks %d/%d/%d/%d, hand peak %.2f->%.2f, path %.3f/%.3f mm, recon %.1f mm, "
                      "boundary %.1g m, bones %.1g m, slide %.3f->%.3f mm/frame\n",
                      mocap[i], m.limb[0].n_blocks, m.limb[1].n_blocks, m.limb[2].n_blocks, m.limb[3].n_blocks,
                      m.limb[0].median_peak_in, m.limb[0].median_peak_out, hand_dev, foot_dev,
                      m.limb[0].reconstruction_rms_mm, m.boundary_pose_error_m, m.bone_length_change_m,
                      m.foot_slide_in_mm, m.foot_slide_out_mm);
        for (int l = 0; l < 2; l++)
            for (int k = 0; k < m.limb[l].n_blocks; k++)
                if (m.limb[l].block[k].n_cp >= 3 && np < 4096) peaks[np++] = m.limb[l].block[k].peak_out;
        /* On the input's C1 path (95 % of frames within 1 mm; where the cubic between two
         * frames swings past the arm's full reach the arm stays straight: a few mm). */
        assert_true(hand_dev <= 1.0);
        assert_true(hand_max <= 5.0);
        assert_true(foot_dev <= 1.0);
        for (int l = 0; l < KIRE_LIMB_COUNT; l++) assert_int_equal(m.limb[l].n_over_ceiling, 0);
        assert_true(fmax(m.limb[0].peak_speed_out, m.limb[1].peak_speed_out) <=
                    2.0 * fmax(m.limb[0].peak_speed_in, m.limb[1].peak_speed_in) + 1e-6);
        assert_true(m.boundary_pose_error_m <= 1e-6);
        assert_true(m.bone_length_change_m <= 1e-6);
        assert_true(m.foot_slide_out_mm <= m.foot_slide_in_mm + 1.0);
        /* Same skeleton, joint order and channels. */
        assert_int_equal(out.skel.n_joints, in.skel.n_joints);
        assert_int_equal(out.n_frames, in.n_frames);
        for (int j = 0; j < in.skel.n_joints; j++) {
            assert_string_equal(out.skel.name[j], in.skel.name[j]);
            assert_memory_equal(out.skel.channel[j], in.skel.channel[j], 6);
        }
        /* Strength 0 gives the input back. */
        o.strength = 0;
        kire_emphasis_report rep0;
        assert_int_equal(kire_emphasize(&in, &o, &zero, &rep0, &err), KIRE_OK);
        kire_emphasis_metrics m0;
        assert_int_equal(kire_emphasis_measure(&rep0, &zero, &m0, &err), KIRE_OK);
        assert_true(m0.max_strength_change_m <= 1e-6);
        kire_emphasis_metrics_free(&m0);
        kire_emphasis_report_free(&rep0);
        kire_motion_free(&zero);
        kire_emphasis_metrics_free(&m);
        kire_emphasis_report_free(&rep);
        kire_motion_free(&out);
        kire_motion_free(&in);
        ran++;
    }
    if (!ran) skip();
    qsort(peaks, (size_t)np, sizeof *peaks, cmpd);
    print_message("median normalised time to peak speed over %d hand blocks: %.3f\n", np, peaks[np / 2]);
    assert_true(peaks[np / 2] <= 0.25);
}

/* A hand going round a circle (no stop, no sharp turn) whose speed dips every
 * 0.5 s: the seed's rules make one long block; the beats cut it at each dip,
 * at 24, 30 and 120 fps alike. */
static int circle(double fps, float *x)
{
    int F = (int)floor(4.0 * fps) + 1;
    const double T = 0.5, r = 0.25, w = 4.0; /* beat period s, radius m, mean angular speed rad/s */
    for (int f = 0; f < F; f++) {
        double t = f / fps, ph = w * (t + 0.7 * T / (2 * M_PI) * sin(2 * M_PI * t / T));
        x[f * 3] = (float)(r * cos(ph));
        x[f * 3 + 1] = (float)(r * sin(ph));
        x[f * 3 + 2] = 0;
    }
    return F;
}

static void test_beats_on_continuous_motion(void **state)
{
    (void)state;
    static float x[481 * 3];
    static const double rates[] = {24, 30, 120};
    for (int ri = 0; ri < 3; ri++) {
        double fps = rates[ri];
        int F = circle(fps, x);
        kire_block_opts o;
        kire_block_opts_default(&o);
        kire_blocks seed, beats;
        kire_error err;
        o.segmentation = KIRE_SEG_SEED;
        assert_int_equal(kire_segment_limb(x, F, 1 / fps, 0.0275, &o, &seed, &err), KIRE_OK);
        o.segmentation = KIRE_SEG_BEATS;
        assert_int_equal(kire_segment_limb(x, F, 1 / fps, 0.0275, &o, &beats, &err), KIRE_OK);
        print_message("circle at %.0f fps: seed %d blocks, beats %d blocks\n", fps, seed.n_blocks, beats.n_blocks);
        assert_true(seed.n_blocks <= 2);
        /* speed minima at t = 0.25 + 0.5 k: each one a boundary within 2 frames at 30 fps, and nothing else inside */
        int inner = 0;
        for (int i = 0; i < beats.n_cp; i++) {
            if (!beats.cp_boundary[i] || beats.cp_frame[i] == 0 || beats.cp_frame[i] == F - 1) continue;
            double t = beats.cp_frame[i] / fps, k = round((t - 0.25) / 0.5);
            if (fabs(t - (0.25 + 0.5 * k)) > 2 / 30.0 + 1e-9) fail_msg("a boundary at %.3f s, not at a speed dip", t);
            inner++;
        }
        assert_int_equal(inner, 8); /* 0.25, 0.75, ..., 3.75 */
        kire_blocks_free(&seed);
        kire_blocks_free(&beats);
    }
}

/* Fraction of a's boundary times (s) with one of b's within tol. */
static double boundary_agreement(const kire_blocks *a, double dta, const kire_blocks *b, double dtb, double tol)
{
    int n = 0, hit = 0;
    for (int i = 0; i < a->n_cp; i++) {
        if (!a->cp_boundary[i]) continue;
        n++;
        for (int j = 0; j < b->n_cp; j++)
            if (b->cp_boundary[j] && fabs(a->cp_frame[i] * dta - b->cp_frame[j] * dtb) <= tol) {
                hit++;
                break;
            }
    }
    return n ? (double)hit / n : 1;
}

/* The same motion resampled to 24, 30 and 120 fps gives the same blocks, the
 * snap shows per movement and the path is kept; on Kire's own demo motion
 * and, when present, the shared mocap. */
static void test_frame_rates_and_movements(void **state)
{
    (void)state;
    const char *clips[] = {NULL, "bvh/bandai-namco/dataset-1_dance-short_normal_001.bvh", "bvh/cmu/131_03.bvh"};
    for (int c = 0; c < 3; c++) {
        kire_motion src;
        kire_error err;
        if (c == 0) assert_int_equal(kire_demo_motion(8, 30, &src, &err), KIRE_OK);
        else if (!shared_path(clips[c])) continue;
        else assert_int_equal(kire_bvh_read(shared_path(clips[c]), NULL, &src, &err), KIRE_OK);
        kire_emphasis_report ref;
        double dt_ref = 0;
        static const double rates[] = {30, 24, 120};
        for (int r = 0; r < 3; r++) {
            kire_motion m, out;
            assert_int_equal(kire_motion_resample(&src, rates[r], &m, &err), KIRE_OK);
            kire_emphasis_opts o;
            kire_emphasis_opts_default(&o);
            o.penetration = 0; /* the emphasis alone keeps the path exactly (test_body tests the pass) */
            kire_emphasis_report rep;
            assert_int_equal(kire_emphasize(&m, &o, &out, &rep, &err), KIRE_OK);
            kire_emphasis_metrics met;
            assert_int_equal(kire_emphasis_measure(&rep, &out, &met, &err), KIRE_OK);
            double in = 0, o_ = 0;
            int n = 0;
            for (int l = 0; l < 2; l++) {
                in += met.limb[l].movement_peak_in * met.limb[l].n_movements;
                o_ += met.limb[l].movement_peak_out * met.limb[l].n_movements;
                n += met.limb[l].n_movements;
                assert_true(met.limb[l].p95_path_dev_mm <= 1.0);
                assert_int_equal(met.limb[l].n_over_ceiling, 0);
            }
            print_message("%s at %.0f fps: %d movements, time to peak %.2f -> %.2f, hand path p95 %.2f/%.2f mm\n",
                          c ? clips[c] : "demo motion", rates[r], n, in / n, o_ / n, met.limb[0].p95_path_dev_mm,
                          met.limb[1].p95_path_dev_mm);
            assert_true(n >= 5);
            assert_true(o_ / n <= 0.30);
            assert_true(o_ / n <= in / n - 0.15);
            if (r == 0) {
                ref = rep;
                dt_ref = m.frame_time;
            } else {
                for (int l = 0; l < 2; l++) {
                    double a = boundary_agreement(&rep.limb[l].blocks, m.frame_time, &ref.limb[l].blocks, dt_ref, 2 / 30.0 + 1e-9);
                    double b = boundary_agreement(&ref.limb[l].blocks, dt_ref, &rep.limb[l].blocks, m.frame_time, 2 / 30.0 + 1e-9);
                    print_message("  %s boundaries within 2 frames of 30 fps: %.2f / %.2f\n", kire_limb_names[l], a, b);
                    assert_true(a >= 0.85 && b >= 0.85);
                }
                kire_emphasis_report_free(&rep);
            }
            kire_emphasis_metrics_free(&met);
            kire_motion_free(&out);
            kire_motion_free(&m);
        }
        kire_emphasis_report_free(&ref);
        kire_motion_free(&src);
    }
}

/* The ceiling: with a tight one, blocks ease instead of spiking; off, they do not. */
static void test_speed_ceiling(void **state)
{
    (void)state;
    kire_motion in, out;
    kire_error err;
    assert_int_equal(kire_demo_motion(8, 30, &in, &err), KIRE_OK);
    kire_emphasis_opts o;
    kire_emphasis_opts_default(&o);
    o.strength = 3;
    o.ceiling = 0;
    kire_emphasis_report rep;
    kire_emphasis_metrics met;
    assert_int_equal(kire_emphasize(&in, &o, &out, &rep, &err), KIRE_OK);
    assert_int_equal(kire_emphasis_measure(&rep, &out, &met, &err), KIRE_OK);
    double free_peak = fmax(met.limb[0].peak_speed_out, met.limb[1].peak_speed_out);
    double in_peak = fmax(met.limb[0].peak_speed_in, met.limb[1].peak_speed_in);
    assert_int_equal(rep.limb[0].n_limited + rep.limb[1].n_limited, 0);
    kire_emphasis_metrics_free(&met);
    kire_emphasis_report_free(&rep);
    kire_motion_free(&out);
    o.ceiling = 1.3;
    assert_int_equal(kire_emphasize(&in, &o, &out, &rep, &err), KIRE_OK);
    assert_int_equal(kire_emphasis_measure(&rep, &out, &met, &err), KIRE_OK);
    double capped = fmax(met.limb[0].peak_speed_out, met.limb[1].peak_speed_out);
    print_message("strength 3: fastest hand %.2f m/s in, %.2f without a ceiling, %.2f under 1.3x (%d blocks eased)\n", in_peak,
                  free_peak, capped, rep.limb[0].n_limited + rep.limb[1].n_limited);
    assert_true(free_peak > 1.3 * in_peak);
    assert_true(capped <= 1.3 * in_peak * 1.001 + 1e-3);
    assert_true(rep.limb[0].n_limited + rep.limb[1].n_limited > 0);
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) assert_int_equal(met.limb[l].n_over_ceiling, 0);
    assert_true(met.boundary_pose_error_m <= 1e-6);
    kire_emphasis_metrics_free(&met);
    kire_emphasis_report_free(&rep);
    kire_motion_free(&out);
    /* An absolute limit below the motion's own speed never slows the input down. */
    o.ceiling = 2;
    o.hand_max_mps = 0.01;
    assert_int_equal(kire_emphasize(&in, &o, &out, &rep, &err), KIRE_OK);
    assert_int_equal(kire_emphasis_measure(&rep, &out, &met, &err), KIRE_OK);
    assert_true(fmax(met.limb[0].peak_speed_out, met.limb[1].peak_speed_out) <= in_peak * 1.001 + 1e-3);
    kire_emphasis_metrics_free(&met);
    kire_emphasis_report_free(&rep);
    kire_motion_free(&out);
    kire_motion_free(&in);
}

/* Resampling keeps the duration and the poses at shared instants. */
static void test_resample(void **state)
{
    (void)state;
    kire_motion in, a, b;
    kire_error err;
    assert_int_equal(kire_demo_motion(2, 30, &in, &err), KIRE_OK);
    assert_int_equal(kire_motion_resample(&in, 120, &a, &err), KIRE_OK);
    assert_int_equal(a.n_frames, (in.n_frames - 1) * 4 + 1);
    const int J = in.skel.n_joints;
    for (int f = 0; f < in.n_frames; f++)
        for (int j = 0; j < J * 4; j++)
            assert_float_equal(a.local_rot[(size_t)f * 4 * J * 4 + j], in.local_rot[(size_t)f * J * 4 + j], 1e-5);
    assert_int_equal(kire_motion_resample(&a, 30, &b, &err), KIRE_OK);
    assert_int_equal(b.n_frames, in.n_frames);
    for (size_t i = 0; i < (size_t)in.n_frames * J * 3; i++) assert_float_equal(b.local_pos[i], in.local_pos[i], 1e-5);
    kire_motion_free(&a);
    kire_motion_free(&b);
    assert_int_equal(kire_motion_resample(&in, 0, &b, &err), KIRE_ERR_ARG);
    kire_motion_free(&in);
}

/* Emphasis on Kire's own demo motion; options: holds, stepped output, the cartoon filter. */
static void test_options_on_demo_motion(void **state)
{
    (void)state;
    kire_motion in, out;
    kire_error err;
    assert_int_equal(kire_demo_motion(4, 30, &in, &err), KIRE_OK);
    kire_emphasis_opts o;
    kire_emphasis_opts_default(&o);
    o.step = 2;
    assert_int_equal(kire_emphasize(&in, &o, &out, NULL, &err), KIRE_OK);
    const int J = in.skel.n_joints;
    for (int k = 1; k < out.n_frames; k += 2)
        assert_memory_equal(&out.local_rot[(size_t)k * J * 4], &out.local_rot[(size_t)(k - 1) * J * 4], (size_t)J * 4 * sizeof(float));
    kire_motion_free(&out);
    o.step = 1;
    o.hold = 0.5;
    assert_int_equal(kire_emphasize(&in, &o, &out, NULL, &err), KIRE_OK);
    print_message("holds: %d frames -> %d\n", in.n_frames, out.n_frames);
    assert_true(out.n_frames > in.n_frames);
    kire_motion_free(&out);
    /* The cartoon filter moves the hand against the motion before a fast move (anticipation). */
    kire_emphasis_opts c;
    kire_emphasis_opts_default(&c);
    c.strength = 0;
    c.cartoon = 2.0;
    kire_emphasis_report rep;
    assert_int_equal(kire_emphasize(&in, &c, &out, &rep, &err), KIRE_OK);
    kire_emphasis_metrics m;
    assert_int_equal(kire_emphasis_measure(&rep, &out, &m, &err), KIRE_OK);
    assert_true(m.max_strength_change_m > 0.01);
    assert_true(m.bone_length_change_m <= 1e-6);
    kire_emphasis_metrics_free(&m);
    kire_emphasis_report_free(&rep);
    kire_motion_free(&out);
    /* Presets exist; unknown ones are refused. */
    for (int i = 0; kire_emphasis_preset_names[i]; i++) assert_int_equal(kire_emphasis_preset(kire_emphasis_preset_names[i], &o, &err), KIRE_OK);
    assert_int_equal(kire_emphasis_preset("wobbly", &o, &err), KIRE_ERR_ARG);
    kire_motion_free(&in);
}

static void test_limbs_by_name(void **state)
{
    (void)state;
    kire_skeleton s;
    kire_error err;
    kire_body b;
    kire_body_default(&b);
    assert_int_equal(kire_skeleton_make(&b, &s, &err), KIRE_OK);
    kire_limb l[KIRE_LIMB_COUNT];
    int n;
    assert_int_equal(kire_limbs_find(&s, NULL, l, &n, &err), KIRE_OK);
    assert_int_equal(n, 4);
    assert_int_equal(l[KIRE_LIMB_LEFT_HAND].end, KIRE_J_LHAND);
    assert_int_equal(l[KIRE_LIMB_RIGHT_FOOT].root, KIRE_J_RUPLEG);
    /* Mixamo names with a namespace. */
    for (int j = 0; j < s.n_joints; j++) {
        char nm[KIRE_NAME_MAX];
        snprintf(nm, sizeof nm, "mixamorig:%s", s.name[j]);
        memcpy(s.name[j], nm, sizeof nm);
    }
    assert_int_equal(kire_limbs_find(&s, NULL, l, &n, &err), KIRE_OK);
    assert_int_equal(n, 4);
    /* Override, and its errors. */
    assert_int_equal(kire_limbs_find(&s, "left_hand=mixamorig:LeftArm,mixamorig:LeftForeArm,mixamorig:LeftHand", l, &n, &err), KIRE_OK);
    assert_int_equal(kire_limbs_find(&s, "left_hand=Nope,LeftForeArm,LeftHand", l, &n, &err), KIRE_ERR_ARG);
    assert_non_null(strstr(err.msg, "Nope"));
    assert_int_equal(kire_limbs_find(&s, "tail=A,B,C", l, &n, &err), KIRE_ERR_ARG);
    assert_int_equal(kire_limbs_find(&s, "left_hand=LeftArm,LeftHand,LeftForeArm", l, &n, &err), KIRE_ERR_ARG);
    kire_skeleton_free(&s);
    /* Every shared skeleton has its four limbs. */
    for (size_t i = 0; i < sizeof mocap / sizeof mocap[0]; i++) {
        const char *p = shared_path(mocap[i]);
        if (!p) continue;
        kire_motion m;
        assert_int_equal(kire_bvh_read(p, NULL, &m, &err), KIRE_OK);
        assert_int_equal(kire_limbs_find(&m.skel, NULL, l, &n, &err), KIRE_OK);
        if (n != 4) fail_msg("%s: %d limbs found", mocap[i], n);
        kire_motion_free(&m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_planted_stops_and_turns),
        cmocka_unit_test(test_shared_mocap_targets),
        cmocka_unit_test(test_options_on_demo_motion),
        cmocka_unit_test(test_limbs_by_name),
        cmocka_unit_test(test_beats_on_continuous_motion),
        cmocka_unit_test(test_frame_rates_and_movements),
        cmocka_unit_test(test_speed_ceiling),
        cmocka_unit_test(test_resample),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
