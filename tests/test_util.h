/* test_util.h — helpers shared by Kire's cmocka tests. */
#ifndef KIRE_TEST_UTIL_H
#define KIRE_TEST_UTIL_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#ifndef KIRE_SHARED_DATA
#define KIRE_SHARED_DATA "../shared/data"
#endif
#ifndef KIRE_SOURCE_DIR
#define KIRE_SOURCE_DIR "."
#endif

/* Path under ../shared/data (or $KIRE_SHARED_DATA); NULL if absent. */
static inline const char *shared_path(const char *rel)
{
    static char buf[8][2048];
    static int slot;
    const char *root = getenv("KIRE_SHARED_DATA");
    if (!root || !*root) root = KIRE_SHARED_DATA;
    char *b = buf[slot++ & 7];
    snprintf(b, sizeof buf[0], "%s/%s", root, rel);
    struct stat sb;
    return stat(b, &sb) == 0 ? b : NULL;
}

static inline const char *model_path(const char *file)
{
    static char buf[4][2048];
    static int slot;
    char *b = buf[slot++ & 3];
    const char *dir = getenv("KIRE_MODEL_DIR");
    snprintf(b, sizeof buf[0], "%s/%s", dir && *dir ? dir : KIRE_SOURCE_DIR "/models", file);
    return b;
}

#define assert_near(a, b, eps)                                                                       \
    do {                                                                                             \
        double a_ = (double)(a), b_ = (double)(b);                                                   \
        if (!(fabs(a_ - b_) <= (eps))) fail_msg("%s = %.9g, expected %.9g (+- %g)", #a, a_, b_, (double)(eps)); \
    } while (0)

#define assert_ok(call)                                               \
    do {                                                              \
        kire_error e_;                                                \
        kire_error_clear(&e_);                                        \
        (void)e_;                                                     \
    } while (0);                                                      \
    do {                                                              \
        kire_status s_ = (call);                                      \
        if (s_ != KIRE_OK) fail_msg("%s failed: %d", #call, (int)s_); \
    } while (0)

/* A temporary folder for one test run. */
static inline const char *test_tmpdir(void)
{
    static char dir[256];
    if (!dir[0]) {
        snprintf(dir, sizeof dir, "/tmp/kire-test-XXXXXX");
        if (!mkdtemp(dir)) dir[0] = '\0';
    }
    return dir;
}

static inline int file_exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0;
}

#endif
