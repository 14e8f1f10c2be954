/*
 * kire/landmarks.h — a clip's body landmarks as flat arrays (frames x 33),
 * the JSON file format for them, and the tracking stage that fills them
 * from a video.
 *
 * Layout: image[f*33*5 + k*5 + c], c = x px, y px, z (x's pixel scale),
 * visibility, presence; world[f*33*3 + k*3 + c] in metres (see kire/pose.h
 * for axes). Frames without a person have present[f] = 0 and zeros.
 */
#ifndef KIRE_LANDMARKS_H
#define KIRE_LANDMARKS_H

#include <stdint.h>

#include "kire/error.h"
#include "kire/io.h"
#include "kire/pose.h"
#include "kire/video.h"

#ifdef __cplusplus
extern "C" {
#endif

extern const char *const kire_landmark_names[KIRE_POSE_N];

typedef struct kire_landmarks {
    int n_frames, capacity;
    int width, height;      /* frame size in pixels */
    double fps;             /* nominal frame rate of the source */
    double *time;           /* [F] seconds */
    uint8_t *present;       /* [F] */
    float *image;           /* [F][33][5] */
    float *world;           /* [F][33][3] */
} kire_landmarks;

kire_status kire_landmarks_append(kire_landmarks *lm, double t, const kire_pose_result *r, kire_error *err);
void kire_landmarks_free(kire_landmarks *lm);
kire_status kire_landmarks_read_json(const char *path, kire_landmarks *lm, kire_error *err);

/* Streaming JSON writer (atomic: nothing appears at path until commit). */
typedef struct kire_landmarks_writer {
    kire_atomic_file file;
    int64_t frames;
} kire_landmarks_writer;

typedef struct kire_landmarks_meta {
    const char *source;
    int width, height;
    double fps;
    const char *model;
} kire_landmarks_meta;

kire_status kire_landmarks_writer_open(kire_landmarks_writer *w, const char *path, const kire_landmarks_meta *meta,
                                       int overwrite, kire_error *err);
kire_status kire_landmarks_writer_frame(kire_landmarks_writer *w, double t, const kire_pose_result *r,
                                        kire_error *err);
kire_status kire_landmarks_writer_commit(kire_landmarks_writer *w, kire_error *err);
void kire_landmarks_writer_abort(kire_landmarks_writer *w);

/* ---- the tracking stage: video -> landmarks ---- */

typedef struct kire_progress {
    const char *stage;      /* "tracking", "overlay", ... */
    int64_t frame;          /* frames done */
    int64_t total;          /* expected frames, 0 if unknown */
    double elapsed;         /* seconds */
    double media_time;      /* seconds of video done */
} kire_progress;

/* Return non-zero to cancel (the stage then returns KIRE_ERR_INTERRUPTED). */
typedef int (*kire_progress_fn)(void *user, const kire_progress *p);
/* What the tracking stage hands the caller for every decoded frame in range. */
typedef struct kire_track_frame {
    int64_t index;                 /* 0-based, counted from --start */
    double t;                      /* presentation time, seconds */
    const kire_image *image;       /* upright RGB frame */
    const kire_pose_result *result;
    const kire_video_info *video;  /* the source's size, rate, codec */
} kire_track_frame;
typedef kire_status (*kire_frame_fn)(void *user, const kire_track_frame *f, kire_error *err);

typedef struct kire_track_opts {
    kire_pose_opts pose;
    double start, end;          /* seconds; end <= 0 = to the end */
    double fixed_timestep;      /* > 0: feed the filters t = (i+1)*step instead of the stream's times */
    kire_progress_fn progress;
    void *progress_user;
    kire_frame_fn on_frame;
    void *frame_user;
} kire_track_opts;

void kire_track_opts_default(kire_track_opts *o);

typedef struct kire_track_summary {
    int64_t frames, frames_with_person;
    int64_t first_person, last_person;  /* frame indices, -1 if none */
    int width, height;
    double fps, seconds;                /* seconds of wall time */
    double infer_ms;                    /* total model time */
} kire_track_summary;

/* Tracks the person through a video or image. Landmarks are appended to lm
 * when it is non-NULL. */
kire_status kire_track_video(const char *path, const kire_track_opts *opts, kire_landmarks *lm,
                             kire_track_summary *sum, kire_error *err);

#ifdef __cplusplus
}
#endif
#endif
