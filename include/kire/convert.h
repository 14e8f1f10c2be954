/*
 * kire/convert.h — the whole pipeline as one call: video -> landmarks ->
 * skeleton motion -> BVH, with the optional side outputs (landmark JSON,
 * an overlay video of the fitted skeleton). All outputs are committed
 * together at the end, so a failure leaves none of them behind.
 */
#ifndef KIRE_CONVERT_H
#define KIRE_CONVERT_H

#include "kire/emphasis.h"
#include "kire/fit.h"
#include "kire/landmarks.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kire_convert_opts {
    kire_track_opts track;       /* pose model, --start/--end, progress */
    kire_fit_opts fit;           /* field of view, root smoothing */
    const char *landmarks_out;   /* optional landmark JSON path */
    const char *overlay_out;     /* optional overlay video path */
    int overwrite;
    double bvh_unit;             /* metres per BVH unit (default 0.01: centimetres) */
    int in_place;                /* keep the hips over the origin (no travel) */
    int emphasize;               /* apply kire emphasis before writing */
    kire_emphasis_opts emphasis;
} kire_convert_opts;

void kire_convert_opts_default(kire_convert_opts *o);

typedef struct kire_convert_summary {
    kire_track_summary track;
    kire_fit_info fit;
    int out_frames;
    double fps;
    double reproj_px;            /* mean distance of the fitted skeleton's projected limb joints from the
                                    image landmarks (12 joints, frames with a person), pixels */
    double seconds;              /* wall time of the whole call */
} kire_convert_summary;

kire_status kire_convert(const char *input, const char *bvh_out, const kire_convert_opts *opts,
                         kire_convert_summary *sum, kire_error *err);

/* Video to fitted motion in memory (the first two stages of kire_convert). */
kire_status kire_motion_from_video(const char *input, const kire_track_opts *track, const kire_fit_opts *fit,
                                   kire_motion *out, kire_fit_info *info, kire_track_summary *sum, kire_error *err);

/* Draws the motion's frame k (skeleton projected with the fit's camera) on img. */
void kire_draw_skeleton(kire_image *img, const kire_motion *m, const float *world_pos, const float *end_pos, int k,
                        const kire_fit_info *fit);

#ifdef __cplusplus
}
#endif
#endif
