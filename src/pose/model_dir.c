/*
 * model_dir.c — where the BlazePose models are found when the caller names
 * no folder: $KIRE_MODEL_DIR, ../share/kire/models beside the loaded
 * libkire or kire (so a moved install still works), the configured
 * prefix's data folder, the build tree's models/.
 */
#define _GNU_SOURCE /* dladdr */
#include "kire/pose.h"

#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef KIRE_MODEL_DIR_DEFAULT
#define KIRE_MODEL_DIR_DEFAULT "models"
#endif
#ifndef KIRE_MODEL_DIR_INSTALLED
#define KIRE_MODEL_DIR_INSTALLED "/usr/local/share/kire/models"
#endif

static char g_found[PATH_MAX];
static pthread_once_t g_once = PTHREAD_ONCE_INIT;

static int has_models(const char *dir)
{
    char p[PATH_MAX + 32];
    snprintf(p, sizeof p, "%s/pose_detection.tflite", dir);
    return access(p, R_OK) == 0;
}

/* ../share/kire/models relative to the file this code was loaded from. */
static int beside_library(char *out, size_t cap)
{
    Dl_info info;
    if (!dladdr((void *)&has_models, &info) || !info.dli_fname) return 0;
    char lib[PATH_MAX];
    if (!realpath(info.dli_fname, lib)) return 0;
    char *slash = strrchr(lib, '/');
    if (!slash) return 0;
    *slash = '\0';
    return snprintf(out, cap, "%s/../share/kire/models", lib) < (int)cap;
}

static void find_once(void)
{
    char beside[PATH_MAX];
    const char *candidates[3] = {beside_library(beside, sizeof beside) ? beside : NULL, KIRE_MODEL_DIR_INSTALLED,
                                 KIRE_MODEL_DIR_DEFAULT};
    for (int i = 0; i < 3; i++)
        if (candidates[i] && has_models(candidates[i])) {
            snprintf(g_found, sizeof g_found, "%s", candidates[i]);
            return;
        }
    snprintf(g_found, sizeof g_found, "%s", KIRE_MODEL_DIR_DEFAULT); /* named in the "missing model" message */
}

const char *kire_default_model_dir(void)
{
    const char *env = getenv("KIRE_MODEL_DIR");
    if (env && *env) return env;
    pthread_once(&g_once, find_once);
    return g_found;
}
