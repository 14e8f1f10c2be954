/*
 * jobs.c — Kire Studio's conversions: uploads in a private folder, one
 * worker thread tracking and fitting them in turn (the rest wait in the
 * queue), progress and cancel through kire_track_opts' callback. Only
 * kire.h calls: the same pipeline as `kire convert`.
 */
#define _GNU_SOURCE /* mkdtemp */
#include "studio.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int on_progress(void *user, const kire_progress *p)
{
    studio_job *j = user;
    atomic_store(&j->frame, (long)p->frame);
    atomic_store(&j->total, (long)p->total);
    return atomic_load(&j->cancel);
}

/* Replaces the private upload path in a message with the user's file name. */
static void name_in_message(studio_job *j)
{
    char out[KIRE_ERROR_MSG_MAX];
    size_t n = 0, k = strlen(j->path);
    for (const char *p = j->error; *p && n + 1 < sizeof out;) {
        if (!strncmp(p, j->path, k)) {
            n += (size_t)snprintf(out + n, sizeof out - n, "%s", j->name);
            if (n >= sizeof out) n = sizeof out - 1;
            p += k;
        } else {
            out[n++] = *p++;
        }
    }
    out[n] = '\0';
    memcpy(j->error, out, sizeof out);
}

/* Tracks and fits one job (kire_convert's first two stages, landmarks kept for the overlay). */
static void run_job(studio_job *j)
{
    kire_error err;
    kire_convert_opts o;
    kire_convert_opts_default(&o);
    kire_status st = kire_convert_opts_set(&o, "model", j->model, &err);
    kire_track_opts t = o.track;
    t.pose.smooth_landmarks = 0; /* the whole-clip solve smooths without lag, as kire convert does */
    t.progress = on_progress;
    t.progress_user = j;
    char json[4300];
    snprintf(json, sizeof json, "%s.landmarks.json", j->path); /* Kire's landmark file, for the page's download */
    t.landmarks_out = json;
    t.source_name = j->name;
    j->started = now_s();
    if (!strcmp(j->ext, ".bvh")) { /* a motion already: emphasis and downloads as kire convert IN.bvh does */
        if (!st) st = kire_bvh_read(j->path, NULL, &j->fitted, &err);
    } else if (!strcmp(j->ext, ".vmd")) { /* an MMD dance on the standard model, as kire emphasize IN.vmd does */
        if (!st) st = kire_mmd_model_standard(&j->mmd, &err);
        if (!st) st = kire_vmd_read(j->path, &j->vmd, &err);
        if (!st) st = kire_mmd_to_motion(&j->mmd, &j->vmd, 0.08, &j->fitted, &err);
        j->is_vmd = !st;
    } else {
        if (!st) st = kire_track_video(j->path, &t, &j->lm, NULL, &err);
        if (!st) st = kire_fit_motion(&j->lm, &o.fit, &j->fitted, &j->fit, &err);
    }
    j->elapsed = now_s() - j->started;
    j->code = st;
    if (st) {
        snprintf(j->error, sizeof j->error, "%s", err.msg);
        name_in_message(j);
    }
    atomic_store(&j->state, st == KIRE_ERR_INTERRUPTED ? JOB_CANCELLED : st ? JOB_FAILED : JOB_READY);
}

static void *worker(void *arg)
{
    studio_jobs *js = arg;
    pthread_mutex_lock(&js->lock);
    while (!js->stop) {
        studio_job *next = NULL;
        for (int i = 0; i < js->n && !next; i++)
            if (js->job[i] && atomic_load(&js->job[i]->state) == JOB_QUEUED) next = js->job[i];
        if (!next) {
            pthread_cond_wait(&js->wake, &js->lock);
            continue;
        }
        atomic_store(&next->state, JOB_TRACKING);
        pthread_mutex_unlock(&js->lock);
        run_job(next);
        pthread_mutex_lock(&js->lock);
    }
    pthread_mutex_unlock(&js->lock);
    return NULL;
}

kire_status studio_jobs_start(studio_jobs *js, int max_jobs, kire_error *err)
{
    memset(js, 0, sizeof *js);
    const char *tmp = getenv("TMPDIR");
    snprintf(js->dir, sizeof js->dir, "%s/kire-studio-XXXXXX", tmp && *tmp && strlen(tmp) < 200 ? tmp : "/tmp");
    if (!mkdtemp(js->dir)) return kire_error_set(err, KIRE_ERR_IO, "cannot make a private folder for uploads in %s", tmp ? tmp : "/tmp");
    js->max = max_jobs > 0 ? max_jobs : 32;
    pthread_mutex_init(&js->lock, NULL);
    pthread_cond_init(&js->wake, NULL);
    if (pthread_create(&js->worker, NULL, worker, js)) {
        rmdir(js->dir);
        return kire_error_set(err, KIRE_ERR_BACKEND, "cannot start the conversion thread");
    }
    js->running = 1;
    return KIRE_OK;
}

static void job_free(studio_job *j)
{
    if (!j) return;
    if (j->path[0]) {
        char json[4300];
        snprintf(json, sizeof json, "%s.landmarks.json", j->path);
        unlink(json);
        unlink(j->path);
    }
    kire_motion_free(&j->fitted);
    kire_landmarks_free(&j->lm);
    kire_vmd_free(&j->vmd);
    kire_mmd_model_free(&j->mmd);
    free(j);
}

void studio_jobs_stop(studio_jobs *js)
{
    if (!js->running) return;
    pthread_mutex_lock(&js->lock);
    js->stop = 1;
    for (int i = 0; i < js->n; i++)
        if (js->job[i]) atomic_store(&js->job[i]->cancel, 1);
    pthread_cond_signal(&js->wake);
    pthread_mutex_unlock(&js->lock);
    pthread_join(js->worker, NULL);
    for (int i = 0; i < js->n; i++) job_free(js->job[i]);
    free(js->job);
    /* Anything else left in the folder (a view being written when we stopped). */
    DIR *d = opendir(js->dir);
    if (d) {
        struct dirent *e;
        char p[600];
        while ((e = readdir(d)))
            if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
                snprintf(p, sizeof p, "%s/%s", js->dir, e->d_name);
                unlink(p);
            }
        closedir(d);
    }
    rmdir(js->dir);
    pthread_cond_destroy(&js->wake);
    pthread_mutex_destroy(&js->lock);
    js->running = 0;
}

/* The page sends the name percent-encoded (encodeURIComponent): decoded into out[cap]. */
static void percent_decode(const char *in, char *out, size_t cap)
{
    size_t n = 0;
    unsigned x;
    for (const char *p = in; *p && n + 1 < cap; p++) {
        if (p[0] == '%' && p[1] && p[2] && sscanf(p + 1, "%2x", &x) == 1) {
            out[n++] = (char)x;
            p += 2;
        } else {
            out[n++] = *p;
        }
    }
    out[n] = '\0';
}

/* The user's name reduced to its last part and to letters, digits, '.', '-', '_' and UTF-8
 * (Japanese names stay readable); it is shown and offered as a download name, never a path. */
static void safe_name(const char *user, char *out, size_t cap)
{
    char decoded[512];
    percent_decode(user ? user : "", decoded, sizeof decoded);
    const char *base = decoded;
    for (const char *p = base; *p; p++)
        if (*p == '/' || *p == '\\') base = p + 1;
    size_t n = 0;
    for (const unsigned char *p = (const unsigned char *)base; *p && n + 1 < cap; p++)
        out[n++] = (char)((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') || *p == '.' ||
                                  *p == '-' || *p == '_' || *p >= 0x80
                              ? *p
                              : '_');
    while (n > 0 && ((unsigned char)out[n - 1] & 0xC0) == 0x80 && n + 1 >= cap) n--; /* no character cut in half */
    while (n > 0 && out[0] == '.') memmove(out, out + 1, n--); /* no hidden or ".." names */
    out[n] = '\0';
    if (!n) snprintf(out, cap, "clip");
}

studio_job *studio_job_new(studio_jobs *js, const char *user_name, const char *model)
{
    static const char *const exts[] = {".mp4", ".m4v", ".mov", ".mkv", ".webm", ".avi", ".jpg", ".jpeg", ".png", ".bvh", ".vmd", NULL};
    studio_job *j = calloc(1, sizeof *j);
    if (!j) return NULL;
    safe_name(user_name, j->name, sizeof j->name);
    const char *dot = strrchr(j->name, '.');
    snprintf(j->ext, sizeof j->ext, ".bin");
    for (int i = 0; dot && exts[i]; i++)
        if (!strcasecmp(dot, exts[i])) snprintf(j->ext, sizeof j->ext, "%s", exts[i]);
    snprintf(j->model, sizeof j->model, "%s", model && (!strcmp(model, "lite") || !strcmp(model, "heavy")) ? model : "full");
    pthread_mutex_lock(&js->lock);
    int live = 0;
    for (int i = 0; i < js->n; i++) live += js->job[i] != NULL;
    if (live >= js->max || (js->n == js->cap && !(js->job = realloc(js->job, (size_t)(js->cap = js->cap * 2 + 8) * sizeof *js->job)))) {
        pthread_mutex_unlock(&js->lock);
        free(j);
        return NULL;
    }
    j->id = js->n + 1;
    js->job[js->n++] = j;
    snprintf(j->path, sizeof j->path, "%s/%d%s", js->dir, j->id, j->ext);
    atomic_store(&j->state, JOB_UPLOADING);
    pthread_mutex_unlock(&js->lock);
    return j;
}

void studio_job_queue(studio_jobs *js, studio_job *j)
{
    pthread_mutex_lock(&js->lock);
    atomic_store(&j->state, JOB_QUEUED);
    pthread_cond_signal(&js->wake);
    pthread_mutex_unlock(&js->lock);
}

void studio_job_drop(studio_jobs *js, studio_job *j, const char *why)
{
    pthread_mutex_lock(&js->lock);
    unlink(j->path);
    j->code = KIRE_ERR_IO;
    snprintf(j->error, sizeof j->error, "%s", why);
    atomic_store(&j->state, JOB_FAILED);
    pthread_mutex_unlock(&js->lock);
}

studio_job *studio_job_get(studio_jobs *js, int id)
{
    pthread_mutex_lock(&js->lock);
    studio_job *j = id >= 1 && id <= js->n ? js->job[id - 1] : NULL;
    pthread_mutex_unlock(&js->lock);
    return j;
}
