/*
 * kire/video.h — frames from a video or still image, decoded by FFmpeg's
 * libraries (the only module that uses them), streamed one at a time as
 * upright RGB (rotation metadata applied) with presentation times.
 */
#ifndef KIRE_VIDEO_H
#define KIRE_VIDEO_H

#include "kire.h"

#include <stdint.h>

#include "kire/error.h"
#include "kire/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kire_video kire_video;

kire_status kire_video_open(const char *path, kire_video **out, kire_error *err);
void kire_video_close(kire_video *v);
const kire_video_info *kire_video_get_info(const kire_video *v);

/* Decodes the next frame. On success *got is 1 and *frame points at an
 * image owned by v (valid until the next call), *t is its presentation time
 * in seconds from the stream start; at the end *got is 0. */
kire_status kire_video_next(kire_video *v, const kire_image **frame, double *t, int *got, kire_error *err);

/* Skips to the first frame at or after t seconds (decoding from the
 * preceding keyframe). */
kire_status kire_video_seek(kire_video *v, double t, kire_error *err);

/* ---- writing (the same module: FFmpeg's encoders) ---- */

typedef struct kire_video_writer kire_video_writer;

/* Opens an encoder for RGB frames of width x height at fps; the container
 * comes from the file name (mp4, mkv, mov, avi...). H.264 when FFmpeg has
 * it, else MPEG-4 part 2. Written atomically: nothing appears at path until
 * kire_video_writer_close succeeds. */
kire_status kire_video_writer_open(const char *path, int width, int height, double fps, int overwrite,
                                   kire_video_writer **out, kire_error *err);
/* KIRE_OK if path names a container the writer makes (.mp4, .m4v, .mov,
 * .mkv, .avi), else KIRE_ERR_ARG saying so: for a check before any work. */
kire_status kire_video_writer_check(const char *path, kire_error *err);
kire_status kire_video_writer_frame(kire_video_writer *w, const kire_image *rgb, kire_error *err);
/* Flushes, finishes the file and moves it into place; frees w. */
kire_status kire_video_writer_close(kire_video_writer *w, kire_error *err);
/* Discards the output; frees w. */
void kire_video_writer_abort(kire_video_writer *w);

#ifdef __cplusplus
}
#endif
#endif
