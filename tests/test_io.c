/*
 * test_io.c — the JSON reader (valid and malformed documents), atomic
 * output files, and the landmark file round trip.
 */
#include "test_util.h"

#include <sys/stat.h>
#include <unistd.h>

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

/* Writes text to a new atomic file at dir/name and commits it. */
static kire_status write_one(const char *name, const char *text, int overwrite, char *tmp_out, kire_error *err)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", test_tmpdir(), name);
    kire_atomic_file af;
    kire_status st = kire_atomic_open(&af, path, overwrite, err);
    if (st) return st;
    fputs(text, af.f);
    if (tmp_out) snprintf(tmp_out, 4096, "%s", af.tmp);
    return kire_atomic_commit(&af, err);
}

static int exists_in_tmp(const char *name)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", test_tmpdir(), name);
    return file_exists(path);
}

/* The final step refuses atomically: a path created after the check is not replaced. */
static void test_atomic_no_replace(void **state)
{
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/late.txt", test_tmpdir());
    kire_atomic_file af;
    kire_error err;
    assert_int_equal(kire_atomic_open(&af, path, 0, &err), KIRE_OK);
    fputs("mine", af.f);
    FILE *f = fopen(path, "w"); /* another run got there first */
    fputs("theirs", f);
    fclose(f);
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s", af.tmp);
    assert_int_equal(kire_atomic_commit(&af, &err), KIRE_ERR_EXISTS);
    assert_false(file_exists(tmp));
    char buf[16] = {0};
    f = fopen(path, "r");
    assert_non_null(fgets(buf, sizeof buf, f));
    fclose(f);
    assert_string_equal(buf, "theirs");
    /* A symbolic link or a FIFO is never replaced, even with overwrite. */
    char link_path[512], fifo_path[512];
    snprintf(link_path, sizeof link_path, "%s/link.txt", test_tmpdir());
    snprintf(fifo_path, sizeof fifo_path, "%s/fifo.txt", test_tmpdir());
    assert_int_equal(symlink("late.txt", link_path), 0);
    assert_int_equal(mkfifo(fifo_path, 0644), 0);
    assert_int_equal(kire_output_check(link_path, 1, &err), KIRE_ERR_IO);
    assert_non_null(strstr(err.msg, "symbolic link"));
    assert_int_equal(kire_atomic_open(&af, fifo_path, 1, &err), KIRE_ERR_IO);
    unlink(link_path);
    unlink(fifo_path);
    unlink(path);
}

/* A batch places all its outputs or none. */
static void test_atomic_batch(void **state)
{
    (void)state;
    kire_error err;
    char tmp_a[4096];
    kire_output_batch_begin();
    assert_int_equal(write_one("a.txt", "a", 0, tmp_a, &err), KIRE_OK);
    assert_int_equal(write_one("b.txt", "b", 0, NULL, &err), KIRE_OK);
    assert_false(exists_in_tmp("a.txt")); /* held until the batch commits */
    assert_true(file_exists(tmp_a));
    assert_int_equal(kire_output_batch_commit(&err), KIRE_OK);
    assert_true(exists_in_tmp("a.txt") && exists_in_tmp("b.txt"));
    /* The second output cannot be placed (its path appeared meanwhile): the first is taken back. */
    kire_output_batch_begin();
    assert_int_equal(write_one("c.txt", "c", 0, NULL, &err), KIRE_OK);
    char path_d[512];
    snprintf(path_d, sizeof path_d, "%s/d.txt", test_tmpdir());
    assert_int_equal(write_one("d.txt", "d", 0, NULL, &err), KIRE_OK);
    FILE *f = fopen(path_d, "w");
    fclose(f);
    assert_int_equal(kire_output_batch_commit(&err), KIRE_ERR_EXISTS);
    assert_false(exists_in_tmp("c.txt"));
    /* Aborted: nothing placed, no temporary left. */
    kire_output_batch_begin();
    assert_int_equal(write_one("e.txt", "e", 0, tmp_a, &err), KIRE_OK);
    kire_output_batch_abort();
    assert_false(exists_in_tmp("e.txt"));
    assert_false(file_exists(tmp_a));
    /* Nested: an inner failure spoils the outer batch. */
    kire_output_batch_begin();
    assert_int_equal(write_one("f.txt", "f", 0, NULL, &err), KIRE_OK);
    kire_output_batch_begin();
    kire_output_batch_abort();
    assert_int_equal(kire_output_batch_commit(&err), KIRE_ERR_IO);
    assert_false(exists_in_tmp("f.txt"));
    /* The signal handler's discard removes open temporaries. */
    char path_g[512];
    snprintf(path_g, sizeof path_g, "%s/g.txt", test_tmpdir());
    kire_atomic_file af;
    assert_int_equal(kire_atomic_open(&af, path_g, 0, &err), KIRE_OK);
    snprintf(tmp_a, sizeof tmp_a, "%s", af.tmp);
    kire_atomic_discard_all();
    assert_false(file_exists(tmp_a));
    kire_atomic_abort(&af);
    static const char *const names[] = {"a.txt", "b.txt", "d.txt"};
    for (int i = 0; i < 3; i++) {
        char p[512];
        snprintf(p, sizeof p, "%s/%s", test_tmpdir(), names[i]);
        unlink(p);
    }
}

/* Inputs: a pipe, a device, a folder, an empty file are refused without reading. */
static void test_file_read_refusals(void **state)
{
    (void)state;
    char *data;
    size_t n;
    kire_error err;
    assert_int_equal(kire_file_read("/dev/zero", 1 << 20, "BVH", &data, &n, &err), KIRE_ERR_IO);
    assert_non_null(strstr(err.msg, "not a file"));
    assert_int_equal(kire_file_read(test_tmpdir(), 1 << 20, "BVH", &data, &n, &err), KIRE_ERR_IO);
    char path[512];
    snprintf(path, sizeof path, "%s/empty.bvh", test_tmpdir());
    fclose(fopen(path, "w"));
    assert_int_equal(kire_file_read(path, 1 << 20, "BVH", &data, &n, &err), KIRE_ERR_FORMAT);
    assert_non_null(strstr(err.msg, "empty"));
    FILE *f = fopen(path, "w");
    fputs("0123456789", f);
    fclose(f);
    assert_int_equal(kire_file_read(path, 4, "BVH", &data, &n, &err), KIRE_ERR_UNSUPPORTED);
    assert_int_equal(kire_file_read(path, 1 << 20, "BVH", &data, &n, &err), KIRE_OK);
    assert_int_equal(n, 10);
    assert_string_equal(data, "0123456789");
    free(data);
    unlink(path);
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
        cmocka_unit_test(test_atomic_no_replace),
        cmocka_unit_test(test_atomic_batch),
        cmocka_unit_test(test_file_read_refusals),
        cmocka_unit_test(test_landmarks_round_trip),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", test_tmpdir());
    if (system(cmd)) rc = rc ? rc : 0;
    return rc;
}
