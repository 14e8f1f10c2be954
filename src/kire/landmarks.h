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

#include "kire.h"

#include <stdint.h>

#include "kire/error.h"
#include "kire/io.h"
#include "kire/pose.h"
#include "kire/video.h"

#ifdef __cplusplus
extern "C" {
#endif

kire_status kire_landmarks_append(kire_landmarks *lm, double t, const kire_pose_result *r, kire_error *err);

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

#ifdef __cplusplus
}
#endif
#endif
