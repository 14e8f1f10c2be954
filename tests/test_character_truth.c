/*
 * test_character_truth.c — a rigged character rendered by Blender
 * (scripts/render_character.py, one short small clip of Xbot walking) with
 * its exported ground truth: the true joints projected with the exported
 * camera land on the character, not on the room. Skipped where Blender or
 * the shared characters are absent.
 */
#include "test_util.h"

#include "kire/json.h"
#include "kire/video.h"

static void test_truth_projects_onto_character(void **state)
{
    (void)state;
    const char *glb = shared_path("characters/Xbot.glb");
    if (!glb || system("command -v blender >/dev/null 2>&1") != 0) skip();
    char dir[512], cmd[2048], truth[600];
    snprintf(dir, sizeof dir, "%s/xbot", test_tmpdir());
    snprintf(cmd, sizeof cmd,
             "cd '%s' && timeout 600 blender -b --python '%s/scripts/render_character.py' -- '%s' walk '%s' 12 35 320 240 "
             ">'%s/blender.log' 2>&1",
             test_tmpdir(), KIRE_SOURCE_DIR, glb, dir, test_tmpdir());
    if (system(cmd) != 0) fail_msg("blender failed: see %s/blender.log", test_tmpdir());
    snprintf(truth, sizeof truth, "%s/truth.json", dir);
    kire_json *t;
    kire_error err;
    if (kire_json_load(truth, &t, &err)) fail_msg("%s", err.msg);
    const kire_json *cam = kire_json_get(t, "camera"), *frames = kire_json_get(t, "frames");
    const kire_json *pos = kire_json_get(cam, "position"), *R = kire_json_get(cam, "world_to_camera");
    double f = kire_json_num(kire_json_get(cam, "f"), 0), cx = kire_json_num(kire_json_get(cam, "cx"), 0),
           cy = kire_json_num(kire_json_get(cam, "cy"), 0);
    assert_int_equal(frames->n, 12);
    int on = 0, total = 0;
    for (size_t k = 0; k < frames->n; k++) {
        char png[700];
        snprintf(png, sizeof png, "%s/frame_%04zu.png", dir, k);
        kire_video *v;
        const kire_image *img;
        double tm;
        int got;
        assert_int_equal(kire_video_open(png, &v, &err), KIRE_OK);
        assert_int_equal(kire_video_next(v, &img, &tm, &got, &err), KIRE_OK);
        const kire_json *joints = kire_json_get(&frames->child[k], "joints");
        for (size_t j = 0; j < 15; j++) { /* the joints up to the ankles */
            const kire_json *p = kire_json_at(joints, j);
            double w[3], q[3] = {0, 0, 0};
            for (int i = 0; i < 3; i++) w[i] = kire_json_num(kire_json_at(p, (size_t)i), 0) - kire_json_num(kire_json_at(pos, (size_t)i), 0);
            for (int r = 0; r < 3; r++)
                for (int i = 0; i < 3; i++) q[r] += kire_json_num(kire_json_at(kire_json_at(R, (size_t)r), (size_t)i), 0) * w[i];
            int u = (int)lround(f * q[0] / q[2] + cx), vv = (int)lround(f * q[1] / q[2] + cy);
            total++;
            /* On the character within 2 px: Xbot is skin-red, the room grey. */
            int hit = 0;
            for (int dy = -2; dy <= 2 && !hit; dy++)
                for (int dx = -2; dx <= 2 && !hit; dx++) {
                    int x = u + dx, y = vv + dy;
                    if (x < 0 || y < 0 || x >= img->width || y >= img->height) continue;
                    const uint8_t *px = img->data + (size_t)y * img->stride + 3 * (size_t)x;
                    hit = px[0] > px[1] + 15;
                }
            on += hit;
        }
        kire_video_close(v);
    }
    print_message("Xbot true joints on the character: %d of %d\n", on, total);
    assert_true(on >= total * 95 / 100);
    kire_json_free(t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_truth_projects_onto_character)};
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", test_tmpdir());
    if (system(cmd)) rc = rc ? rc : 0;
    return rc;
}
