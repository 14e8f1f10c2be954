/*
 * kire/convert.h — the whole pipeline as one call: video -> landmarks ->
 * skeleton motion -> BVH or VMD (MikuMikuDance), with the optional side outputs (landmark JSON,
 * an overlay video of the fitted skeleton). All outputs are committed
 * together at the end, so a failure leaves none of them behind.
 */
#ifndef KIRE_CONVERT_H
#define KIRE_CONVERT_H

#include "kire/emphasis.h"
#include "kire/fit.h"
#include "kire/landmarks.h"
#include "kire/mmd.h"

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
    int format;                  /* KIRE_FORMAT_AUTO (from the output's extension: .vmd or else BVH), _BVH, _VMD */
    const char *mmd_model;       /* VMD: the target model (.pmx/.pmd); NULL = the built-in standard model */
    kire_mmd_export_opts mmd;    /* VMD: scale, FK legs */
    int vmd_keys;                /* VMD: KIRE_VMD_KEYS_EVERY_FRAME (default) or _BLOCKS: keyframes at the motion
                                    blocks' control points with fitted Bezier curves (kire_vmd_reduce) */
} kire_convert_opts;

enum { KIRE_FORMAT_AUTO = 0, KIRE_FORMAT_BVH, KIRE_FORMAT_VMD };
enum { KIRE_VMD_KEYS_EVERY_FRAME = 0, KIRE_VMD_KEYS_BLOCKS };

void kire_convert_opts_default(kire_convert_opts *o);

typedef struct kire_convert_summary {
    kire_track_summary track;
    kire_fit_info fit;
    int out_frames;
    double fps;
    double reproj_px;            /* mean distance of the fitted skeleton's projected limb joints from the
                                    image landmarks (12 joints, frames with a person), pixels */
    double seconds;              /* wall time of the whole call */
    int format;                  /* what was written: KIRE_FORMAT_BVH or _VMD */
    kire_mmd_export_info mmd;    /* VMD: scale, frames, bones, leg IK */
    int vmd_keys;                /* VMD: bone keys written */
    int vmd_every_frame_keys;    /* VMD keyframes: the keys every frame would have taken */
    double vmd_key_error_m;      /* VMD keyframes: farthest wrist or foot from the every-frame motion (m) */
    int penetration;             /* the penetration pass ran: the figures below (kire_penetration_report) */
    int pen_frames_before, pen_frames_after, pen_frames_changed;
    double pen_max_before_m, pen_max_after_m;
} kire_convert_summary;

kire_status kire_convert(const char *input, const char *bvh_out, const kire_convert_opts *opts,
                         kire_convert_summary *sum, kire_error *err);

/* A BVH (any humanoid skeleton) to VMD, or to an emphasised BVH: as
 * kire_convert after the fit. For VMD a skeleton other than Kire's is first
 * retargeted onto Kire's (kire_fit_retarget). */
kire_status kire_convert_bvh(const char *input, const char *out, const kire_convert_opts *opts,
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
