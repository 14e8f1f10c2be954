/*
 * test_fuzz_regress.c — every input the fuzzers ever kept (seeds and any
 * crash found, in fuzz/corpus/<target>/ and tests/fuzz-regressions/) run
 * through the same entry points in the normal build.
 */
#include <dirent.h>

#include "test_util.h"

#include "../fuzz/fuzz_targets.h"

static int replay_dir(const char *dir, int (*fn)(const uint8_t *, size_t))
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.') continue;
        char path[2048];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        FILE *f = fopen(path, "rb");
        if (!f) continue;
        uint8_t *buf = malloc(1 << 22);
        size_t len = buf ? fread(buf, 1, 1 << 22, f) : 0;
        fclose(f);
        if (buf) fn(buf, len);
        free(buf);
        n++;
    }
    closedir(d);
    return n;
}

static void replay(const char *name, int (*fn)(const uint8_t *, size_t), int need)
{
    char a[1024], b[1024];
    snprintf(a, sizeof a, "%s/fuzz/corpus/%s", KIRE_SOURCE_DIR, name);
    snprintf(b, sizeof b, "%s/tests/fuzz-regressions/%s", KIRE_SOURCE_DIR, name);
    int n = replay_dir(a, fn) + replay_dir(b, fn);
    print_message("%s: %d saved inputs replayed\n", name, n);
    if (need) assert_true(n > 0);
}

static void test_bvh_inputs(void **s) { (void)s; replay("bvh", fuzz_bvh, 1); }
static void test_json_inputs(void **s) { (void)s; replay("json", fuzz_json, 1); }
static void test_vmd_inputs(void **s) { (void)s; replay("vmd", fuzz_vmd, 1); }
static void test_pmx_inputs(void **s) { (void)s; replay("pmx", fuzz_pmx, 1); }

/* Model files are not kept in git (they come from npm): the saved crash inputs, if
 * any, plus the installed detector and its truncations. */
static void test_tflite_inputs(void **s)
{
    (void)s;
    replay("tflite", fuzz_tflite, 0);
    FILE *f = fopen(model_path("pose_detection.tflite"), "rb");
    assert_non_null(f);
    uint8_t *buf = malloc(3 << 20);
    size_t n = fread(buf, 1, 3 << 20, f);
    fclose(f);
    for (int k = 1; k <= 8; k++) fuzz_tflite(buf, n * k / 8);
    free(buf);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bvh_inputs),
        cmocka_unit_test(test_tflite_inputs),
        cmocka_unit_test(test_json_inputs),
        cmocka_unit_test(test_vmd_inputs),
        cmocka_unit_test(test_pmx_inputs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
