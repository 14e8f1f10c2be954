/*
 * test_video.c — video and image input on clips the test makes with the
 * ffmpeg tool (sizes, timestamps, rotation metadata, variable frame rate,
 * still images, seeking, damaged and wrong files), and every shared real
 * clip through the tracking stage.
 */
#include "test_util.h"

#include "kire/landmarks.h"
#include "kire/video.h"

static const char *fixture(const char *name, const char *ffmpeg_args)
{
    static char path[8][512];
    static int slot;
    char *p = path[slot++ & 7];
    snprintf(p, sizeof path[0], "%s/%s", test_tmpdir(), name);
    if (!file_exists(p)) {
        char cmd[2048];
        snprintf(cmd, sizeof cmd, "ffmpeg -v error -y %s '%s' </dev/null", ffmpeg_args, p);
        if (system(cmd) != 0) fail_msg("could not make fixture: %s", cmd);
    }
    return p;
}

static int count_frames(const char *path, double *times, int cap, int *w, int *h)
{
    kire_video *v;
    kire_error err;
    if (kire_video_open(path, &v, &err)) fail_msg("%s", err.msg);
    int n = 0;
    for (;;) {
        const kire_image *f;
        double t;
        int got;
        assert_int_equal(kire_video_next(v, &f, &t, &got, &err), KIRE_OK);
        if (!got) break;
        if (n < cap) times[n] = t;
        *w = f->width;
        *h = f->height;
        n++;
    }
    kire_video_close(v);
    return n;
}

static void test_sizes_and_times(void **state)
{
    (void)state;
    const char *p = fixture("cfr.mp4", "-f lavfi -i testsrc=size=320x240:rate=25 -t 1 -pix_fmt yuv420p -c:v libx264");
    double t[64];
    int w, h;
    int n = count_frames(p, t, 64, &w, &h);
    assert_int_equal(n, 25);
    assert_int_equal(w, 320);
    assert_int_equal(h, 240);
    for (int i = 0; i < n; i++) assert_near(t[i], i / 25.0, 1e-3);
    kire_video *v;
    kire_error err;
    assert_int_equal(kire_video_open(p, &v, &err), KIRE_OK);
    assert_near(kire_video_get_info(v)->fps, 25, 1e-6);
    assert_int_equal(kire_video_get_info(v)->frame_estimate, 25);
    assert_false(kire_video_get_info(v)->is_image);
    kire_video_close(v);
}

static void test_rotation_metadata(void **state)
{
    (void)state;
    const char *plain = fixture("plain.mp4", "-f lavfi -i testsrc=size=160x96:rate=10 -t 0.3 -pix_fmt yuv444p -c:v libx264 -qp 0");
    char args[1024];
    snprintf(args, sizeof args, "-i '%s' -c copy -metadata:s:v:0 rotate=90", plain);
    const char *rot = fixture("rot90.mp4", args);
    /* What a player shows: the ffmpeg tool's own auto-rotated first frame. */
    snprintf(args, sizeof args, "-i '%s' -frames:v 1 -pix_fmt rgb24 -f rawvideo", rot);
    const char *raw = fixture("rot90.rgb", args);
    kire_video *b;
    kire_error err;
    const kire_image *fb;
    double t;
    int got;
    assert_int_equal(kire_video_open(rot, &b, &err), KIRE_OK);
    int deg = kire_video_get_info(b)->rotation;
    assert_true(deg == 90 || deg == 270);
    assert_int_equal(kire_video_get_info(b)->width, 96);
    assert_int_equal(kire_video_get_info(b)->height, 160);
    assert_int_equal(kire_video_next(b, &fb, &t, &got, &err), KIRE_OK);
    assert_int_equal(fb->width, 96);
    assert_int_equal(fb->height, 160);
    FILE *f = fopen(raw, "rb");
    assert_non_null(f);
    uint8_t *ref = malloc(96 * 160 * 3);
    assert_int_equal(fread(ref, 1, 96 * 160 * 3, f), 96 * 160 * 3);
    fclose(f);
    double diff = 0;
    for (int r = 0; r < 160; r++)
        for (int c = 0; c < 96 * 3; c++) diff += abs(ref[r * 96 * 3 + c] - fb->data[(size_t)r * fb->stride + c]);
    diff /= 96.0 * 160 * 3;
    print_message("rotated frame: mean difference from ffmpeg's %.2f levels\n", diff);
    assert_true(diff < 4.0); /* a wrong rotation differs by ~100 levels */
    free(ref);
    kire_video_close(b);
}

static void test_variable_frame_rate(void **state)
{
    (void)state;
    /* Frames 0-9 every 40 ms, then every 100 ms. */
    const char *p = fixture("vfr.mkv", "-f lavfi -i testsrc=size=128x96:rate=25:duration=0.8 "
                                       "-vf settb=1/1000,setpts='if(lt(N\\,10)\\,N*0.04\\,0.4+(N-10)*0.1)/TB' -fps_mode vfr "
                                       "-enc_time_base 1/1000 -c:v libx264");
    double t[64];
    int w, h;
    int n = count_frames(p, t, 64, &w, &h);
    assert_int_equal(n, 20);
    assert_near(t[9] - t[8], 0.04, 2e-3);
    assert_near(t[15] - t[14], 0.10, 2e-3);
    for (int i = 1; i < n; i++) assert_true(t[i] > t[i - 1]);
}

static void test_still_image_and_seek(void **state)
{
    (void)state;
    const char *png = fixture("still.png", "-f lavfi -i testsrc=size=64x48 -frames:v 1");
    double t[4];
    int w, h;
    assert_int_equal(count_frames(png, t, 4, &w, &h), 1);
    assert_int_equal(w, 64);
    kire_video *v;
    kire_error err;
    assert_int_equal(kire_video_open(png, &v, &err), KIRE_OK);
    assert_true(kire_video_get_info(v)->is_image);
    kire_video_close(v);
    /* Seeking to 0.5 s in a 25 fps clip: the first frame returned is the one at 0.52 s. */
    const char *p = fixture("cfr.mp4", "-f lavfi -i testsrc=size=320x240:rate=25 -t 1 -pix_fmt yuv420p -c:v libx264");
    assert_int_equal(kire_video_open(p, &v, &err), KIRE_OK);
    assert_int_equal(kire_video_seek(v, 0.5, &err), KIRE_OK);
    const kire_image *f;
    double tt;
    int got;
    assert_int_equal(kire_video_next(v, &f, &tt, &got, &err), KIRE_OK);
    assert_true(got);
    assert_near(tt, 0.52, 1e-3);
    kire_video_close(v);
}

static void test_bad_inputs(void **state)
{
    (void)state;
    kire_video *v;
    kire_error err;
    char path[512];
    assert_int_equal(kire_video_open("/nonexistent/clip.mp4", &v, &err), KIRE_ERR_IO);
    assert_non_null(strstr(err.msg, "/nonexistent/clip.mp4"));
    assert_int_equal(kire_video_open(test_tmpdir(), &v, &err), KIRE_ERR_IO);
    assert_non_null(strstr(err.msg, "folder"));
    snprintf(path, sizeof path, "%s/empty.mp4", test_tmpdir());
    fclose(fopen(path, "wb"));
    assert_int_equal(kire_video_open(path, &v, &err), KIRE_ERR_FORMAT);
    assert_non_null(strstr(err.msg, "empty"));
    snprintf(path, sizeof path, "%s/text.mp4", test_tmpdir());
    FILE *f = fopen(path, "wb");
    fputs("this is a text file, not a video\n", f);
    fclose(f);
    assert_int_equal(kire_video_open(path, &v, &err), KIRE_ERR_FORMAT);
    const char *audio = fixture("audio.m4a", "-f lavfi -i sine=frequency=440:duration=0.5");
    assert_int_equal(kire_video_open(audio, &v, &err), KIRE_ERR_FORMAT);
    assert_non_null(strstr(err.msg, "no video stream"));
    /* A clip cut in half: either refused with a format error or decoded up to the cut. */
    const char *whole = fixture("cut_src.mp4", "-f lavfi -i testsrc=size=320x240:rate=25 -t 2 -pix_fmt yuv420p -c:v libx264 -movflags +faststart");
    snprintf(path, sizeof path, "%s/cut.mp4", test_tmpdir());
    FILE *in = fopen(whole, "rb"), *out = fopen(path, "wb");
    fseek(in, 0, SEEK_END);
    long len = ftell(in);
    fseek(in, 0, SEEK_SET);
    for (long i = 0; i < len / 2; i++) fputc(fgetc(in), out);
    fclose(in);
    fclose(out);
    kire_status st = kire_video_open(path, &v, &err);
    if (st == KIRE_OK) {
        int n = 0;
        for (;;) {
            const kire_image *fr;
            double t;
            int got;
            st = kire_video_next(v, &fr, &t, &got, &err);
            if (st || !got) break;
            n++;
        }
        assert_true(n > 0 && n < 50);
        kire_video_close(v);
    } else {
        assert_int_equal(st, KIRE_ERR_FORMAT);
    }
}

/* Every shared real clip runs through the tracker, and a person is found. */
static void test_shared_clips(void **state)
{
    (void)state;
    static const char *clips[] = {"videos/sports2d_demo.mp4", "videos/openpose_video.avi",
                                  "videos/synthetic_pose_1.mp4"};
    int ran = 0;
    for (size_t i = 0; i < sizeof clips / sizeof clips[0]; i++) {
        const char *p = shared_path(clips[i]);
        if (!p) continue;
        kire_track_opts o;
        kire_track_opts_default(&o);
        kire_track_summary s;
        kire_error err;
        kire_landmarks lm;
        memset(&lm, 0, sizeof lm);
        if (kire_track_video(p, &o, &lm, &s, &err)) fail_msg("%s: %s", clips[i], err.msg);
        print_message("%s: %lld frames, person in %lld, %.1f fps\n", clips[i], (long long)s.frames,
                      (long long)s.frames_with_person, s.frames / s.seconds);
        assert_true(s.frames > 100);
        assert_true(s.frames_with_person > s.frames / 2);
        assert_int_equal(lm.n_frames, (int)s.frames);
        /* Times increase; landmarks of found frames lie on or near the image. */
        for (int f = 1; f < lm.n_frames; f++) assert_true(lm.time[f] > lm.time[f - 1]);
        for (int f = 0; f < lm.n_frames; f++) {
            if (!lm.present[f]) continue;
            float x = lm.image[(size_t)f * KIRE_POSE_N * 5 + 23 * 5], y = lm.image[(size_t)f * KIRE_POSE_N * 5 + 23 * 5 + 1];
            assert_true(x > -0.5f * lm.width && x < 1.5f * lm.width && y > -0.5f * lm.height && y < 1.5f * lm.height);
        }
        kire_landmarks_free(&lm);
        ran++;
    }
    if (!ran) skip();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sizes_and_times),
        cmocka_unit_test(test_rotation_metadata),
        cmocka_unit_test(test_variable_frame_rate),
        cmocka_unit_test(test_still_image_and_seek),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_shared_clips),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", test_tmpdir());
    if (system(cmd)) rc = rc ? rc : 0;
    return rc;
}
