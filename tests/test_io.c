/*
 * test_io.c — the JSON reader (valid and malformed documents), atomic
 * output files, and the landmark file round trip.
 */
#include "test_util.h"

#include "kire/io.h"
#include "kire/json.h"
#include "kire/landmarks.h"

static void test_json_valid(void **state)
{
    (void)state;
    const char *doc = " {\"a\": [1, -2.5e1, true, null], \"s\": \"x\\u00e9\\n\\\"\", \"o\": {}, \"e\": [] } ";
    kire_json *j;
    kire_error err;
    assert_int_equal(kire_json_parse(doc, strlen(doc), &j, &err), KIRE_OK);
    const kire_json *a = kire_json_get(j, "a");
    assert_int_equal(a->n, 4);
    assert_near(kire_json_num(kire_json_at(a, 1), 0), -25, 0);
    assert_int_equal(kire_json_at(a, 2)->type, KIRE_JSON_BOOL);
    assert_int_equal(kire_json_at(a, 3)->type, KIRE_JSON_NULL);
    assert_string_equal(kire_json_get(j, "s")->string, "x\xc3\xa9\n\"");
    assert_int_equal(kire_json_get(j, "o")->n, 0);
    assert_null(kire_json_get(j, "missing"));
    assert_null(kire_json_at(a, 9));
    kire_json_free(j);
}

static void test_json_malformed(void **state)
{
    (void)state;
    static const char *bad[] = {"", "{", "[1,]", "{\"a\" 1}", "[01]", "[1.]", "\"abc", "[\"\\q\"]", "nul",
                                "[1] x", "{\"a\":1,}", "[-]", "\"\x01\"", "[1e]"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        kire_json *j = NULL;
        kire_error err;
        if (kire_json_parse(bad[i], strlen(bad[i]), &j, &err) != KIRE_ERR_FORMAT) fail_msg("accepted: %s", bad[i]);
        assert_non_null(strstr(err.msg, "line 1"));
        assert_null(j);
    }
    /* Deep nesting is refused, not a stack overflow. */
    char deep[4001];
    memset(deep, '[', 4000);
    deep[4000] = '\0';
    kire_json *j;
    kire_error err;
    assert_int_equal(kire_json_parse(deep, 4000, &j, &err), KIRE_ERR_FORMAT);
    assert_non_null(strstr(err.msg, "deep"));
    /* Errors name the line. */
    const char *two = "{\n\"a\": ?}";
    assert_int_equal(kire_json_parse(two, strlen(two), &j, &err), KIRE_ERR_FORMAT);
    assert_non_null(strstr(err.msg, "line 2"));
}

static void test_atomic_file(void **state)
{
    (void)state;
    char path[512], missing[512];
    snprintf(path, sizeof path, "%s/out.txt", test_tmpdir());
    snprintf(missing, sizeof missing, "%s/no/such/dir/out.txt", test_tmpdir());
    kire_atomic_file af;
    kire_error err;
    assert_int_equal(kire_atomic_open(&af, path, 0, &err), KIRE_OK);
    fputs("hello", af.f);
    assert_false(file_exists(path)); /* nothing at the destination until commit */
    assert_true(file_exists(af.tmp));
    assert_int_equal(kire_atomic_commit(&af, &err), KIRE_OK);
    assert_true(file_exists(path));
    /* Existing output: refused without overwrite. */
    assert_int_equal(kire_atomic_open(&af, path, 0, &err), KIRE_ERR_EXISTS);
    assert_non_null(strstr(err.msg, "--force"));
    /* Abort leaves the old file and no temporary. */
    assert_int_equal(kire_atomic_open(&af, path, 1, &err), KIRE_OK);
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s", af.tmp);
    fputs("partial", af.f);
    kire_atomic_abort(&af);
    assert_false(file_exists(tmp));
    FILE *f = fopen(path, "r");
    char buf[16] = {0};
    assert_non_null(fgets(buf, sizeof buf, f));
    fclose(f);
    assert_string_equal(buf, "hello");
    assert_int_equal(kire_atomic_open(&af, missing, 0, &err), KIRE_ERR_IO);
    assert_non_null(strstr(err.msg, "does not exist"));
    assert_int_equal(kire_output_check(test_tmpdir(), 1, &err), KIRE_ERR_IO);
}

static void test_landmarks_round_trip(void **state)
{
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/lm.json", test_tmpdir());
    kire_landmarks_writer w;
    kire_error err;
    kire_landmarks_meta meta = {"clip \"quoted\" 日本語.mp4", 640, 480, 30, "full"};
    assert_int_equal(kire_landmarks_writer_open(&w, path, &meta, 1, &err), KIRE_OK);
    kire_pose_result r;
    memset(&r, 0, sizeof r);
    for (int f = 0; f < 3; f++) {
        r.present = f != 1;
        for (int k = 0; k < KIRE_POSE_N; k++) {
            for (int c = 0; c < 5; c++) r.image[k][c] = (float)(f * 100 + k + c * 0.25);
            for (int c = 0; c < 3; c++) r.world[k][c] = (float)(k * 0.01 - c * 0.1);
        }
        assert_int_equal(kire_landmarks_writer_frame(&w, f / 30.0, &r, &err), KIRE_OK);
    }
    assert_int_equal(kire_landmarks_writer_commit(&w, &err), KIRE_OK);
    kire_landmarks lm;
    if (kire_landmarks_read_json(path, &lm, &err)) fail_msg("%s", err.msg);
    assert_int_equal(lm.n_frames, 3);
    assert_int_equal(lm.width, 640);
    assert_int_equal(lm.present[1], 0);
    assert_near(lm.time[2], 2 / 30.0, 1e-6);
    assert_near(lm.image[(2 * KIRE_POSE_N + 5) * 5 + 3], 200 + 5 + 0.75, 1e-3);
    assert_near(lm.world[(2 * KIRE_POSE_N + 7) * 3 + 2], 0.07 - 0.2, 1e-5);
    kire_landmarks_free(&lm);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_json_valid),
        cmocka_unit_test(test_json_malformed),
        cmocka_unit_test(test_atomic_file),
        cmocka_unit_test(test_landmarks_round_trip),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", test_tmpdir());
    if (system(cmd)) rc = rc ? rc : 0;
    return rc;
}
