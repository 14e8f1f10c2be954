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

#include "kire.h"

#include "kire/error.h"
#include "kire/image.h"
#include "kire/nn.h"

#ifdef __cplusplus
extern "C" {
#endif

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
/* The kernels the landmark model runs on ("xnnpack", "reference"); *fallback
 * (may be NULL) gets why AUTO fell back to the reference kernels, or "". */
const char *kire_pose_backend(const kire_pose *p, const char **fallback);
const kire_nn_model *kire_pose_detector_model(const kire_pose *p);

#ifdef __cplusplus
}
#endif
#endif
