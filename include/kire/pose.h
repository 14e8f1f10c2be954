/*
 * kire/pose.h — BlazePose GHUM 3D body landmarks from RGB frames, following
 * MediaPipe's legacy CPU pose graph (pose_landmark_cpu): detector on the
 * first frame or after losing the person, then tracking from the previous
 * frame's landmarks, one-euro smoothing, optional segmentation mask.
 *
 * Units and axes:
 *  - image landmarks: x, y in pixels of the (rotation-corrected) frame,
 *    origin top-left, y down; z in the same pixel scale as x, relative to
 *    the hips, smaller = nearer the camera.
 *  - world landmarks: metres, origin at the hip centre, x to the image's
 *    right, y down, z away from the camera (MediaPipe's convention).
 *  - visibility / presence: probabilities in [0, 1].
 */
#ifndef KIRE_POSE_H
#define KIRE_POSE_H

#include "kire/error.h"
#include "kire/image.h"
#include "kire/nn.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KIRE_POSE_N 33    /* BlazePose landmarks (see README for the list) */

typedef enum kire_pose_model_kind {
    KIRE_POSE_LITE = 0,
    KIRE_POSE_FULL = 1,
    KIRE_POSE_HEAVY = 2
} kire_pose_model_kind;

typedef struct kire_pose_opts {
    kire_pose_model_kind model;    /* default FULL */
    const char *model_dir;         /* folder with the .tflite files; NULL = kire_default_model_dir() */
    float min_detection_confidence;/* detector score threshold, default 0.5 */
    float min_tracking_confidence; /* pose presence threshold, default 0.5 */
    int static_image_mode;         /* 1: detect on every frame, no smoothing */
    int smooth_landmarks;          /* default 1 */
    int enable_segmentation;       /* default 0 */
    int smooth_segmentation;       /* default 1 */
    int threads;                   /* 0 = all cores */
    kire_nn_backend backend;       /* default AUTO */
} kire_pose_opts;

void kire_pose_opts_default(kire_pose_opts *o);
const char *kire_pose_model_name(kire_pose_model_kind k);
/* KIRE_MODEL_DIR from the environment, else the folder set at build time. */
const char *kire_default_model_dir(void);

/* A rotated rectangle in pixels: centre, size, rotation (radians, clockwise
 * on screen since y points down). */
typedef struct kire_rect {
    float cx, cy, w, h, angle;
} kire_rect;

typedef struct kire_pose_result {
    int present;                       /* 0: no person this frame */
    float image[KIRE_POSE_N][5];       /* x px, y px, z (x's scale), visibility, presence */
    float world[KIRE_POSE_N][3];       /* metres */
    kire_rect roi;                     /* landmark crop used this frame */
    int detector_ran;                  /* 1 if the detector ran this frame */
    float score;                       /* pose flag (presence probability) */
    const float *mask;                 /* width*height in [0,1] when segmentation is on, else NULL;
                                          owned by the tracker, valid until the next call */
} kire_pose_result;

typedef struct kire_pose kire_pose;

kire_status kire_pose_create(const kire_pose_opts *opts, kire_pose **out, kire_error *err);
void kire_pose_free(kire_pose *p);
/* Forgets tracking and smoothing state (a new clip). */
void kire_pose_reset(kire_pose *p);
/* Processes one frame at time t (seconds, increasing). */
kire_status kire_pose_process(kire_pose *p, const kire_image *rgb, double t, kire_pose_result *out,
                              kire_error *err);
/* Per-call timings of the last frame (ms): detector, landmark model. */
void kire_pose_last_timing(const kire_pose *p, double *detector_ms, double *landmark_ms);
const kire_nn_model *kire_pose_landmark_model(const kire_pose *p);
const kire_nn_model *kire_pose_detector_model(const kire_pose *p);

#ifdef __cplusplus
}
#endif
#endif
