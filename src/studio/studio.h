/*
 * studio.h — Kire Studio inside the `kire` program: a local web page over
 * the same library calls as the CLI (kire.h only). jobs.c holds the
 * conversions (one worker thread, a queue); server.c is the one module
 * that uses libmicrohttpd.
 */
#ifndef KIRE_STUDIO_H
#define KIRE_STUDIO_H

#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>

#include "kire.h"

enum { JOB_UPLOADING = 0, JOB_QUEUED, JOB_TRACKING, JOB_READY, JOB_FAILED, JOB_CANCELLED };

/* One uploaded clip and its fitted motion. Immutable once READY. */
typedef struct studio_job {
    int id;
    char path[4200];              /* the upload in the private folder: <dir>/<id><ext> */
    char name[128];               /* the user's file name, made safe (display, download names) */
    char ext[8];                  /* ".mp4", ...: from a fixed list */
    char model[8];                /* pose model: lite, full, heavy */
    atomic_int state;
    atomic_int cancel;
    atomic_long frame, total;     /* tracking progress */
    double started, elapsed;      /* seconds (kire clock) */
    kire_status code;
    char error[KIRE_ERROR_MSG_MAX];
    kire_motion fitted;           /* the fit, before emphasis */
    kire_fit_info fit;
    kire_landmarks lm;            /* image landmarks, for the overlay */
    int is_vmd;                   /* a VMD on the standard MMD model: emphasised as kire emphasize IN.vmd does */
    kire_vmd vmd;
    kire_mmd_model mmd;
} studio_job;

typedef struct studio_opts {
    const char *host;             /* default 127.0.0.1 */
    int port;                     /* 0: 8421, or any free port when that one is taken */
    int open_browser;
    size_t max_upload;            /* bytes */
    int max_jobs;
    const char *web_dir;          /* the page's files; NULL: found beside the program or in the tree */
    int quiet;
} studio_opts;

typedef struct studio_jobs {
    pthread_mutex_t lock;
    pthread_cond_t wake;
    pthread_t worker;
    int running, stop;
    char dir[256];                /* private temporary folder, mode 0700 */
    studio_job **job;             /* [n], by id - 1 */
    int n, cap, max;
} studio_jobs;

/* The private folder and the worker thread. */
kire_status studio_jobs_start(studio_jobs *js, int max_jobs, kire_error *err);
/* Cancels the running conversion, joins the worker, frees every job, removes the folder. */
void studio_jobs_stop(studio_jobs *js);
/* A new job for an upload about to be written (its path is reserved); NULL when full. */
studio_job *studio_job_new(studio_jobs *js, const char *user_name, const char *model);
/* Queues it once the upload is complete. */
void studio_job_queue(studio_jobs *js, studio_job *j);
/* Marks a job whose upload failed (its file removed; the job stays until shutdown,
 * so a request holding it never sees freed memory). */
void studio_job_drop(studio_jobs *js, studio_job *j, const char *why);
studio_job *studio_job_get(studio_jobs *js, int id);

/* The server: runs until *stop becomes non-zero. */
kire_status studio_serve(const studio_opts *o, volatile int *stop, kire_error *err);

#endif
