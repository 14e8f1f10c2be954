/*
 * kire/score.h — how close a motion is to the truth, on a common joint set:
 * pelvis, spine (midway pelvis-neck), neck, head, shoulders, elbows, wrists,
 * hips, knees, ankles, toes (16 joints). All positions in the camera's
 * axes (x right, y down, z forward), metres; errors reported in mm.
 */
#ifndef KIRE_SCORE_H
#define KIRE_SCORE_H

#include "kire/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KIRE_SCORE_J 16
extern const char *const kire_score_joint_names[KIRE_SCORE_J];

/* A joint track: frames x 16 joints x 3 (camera axes, m); valid[f] = 0
 * where the source has no data. up[3] is the world's up direction in camera
 * axes and floor_y the floor's height along it (for floor metrics), when
 * known (has_floor). */
typedef struct kire_track3d {
    int n_frames;
    double fps;
    float *pos;            /* [F][16][3] */
    unsigned char *valid;  /* [F] */
    int has_floor;
    double up[3];
    double floor_h;        /* floor height along up (m) */
} kire_track3d;

void kire_track3d_free(kire_track3d *t);

typedef struct kire_score {
    int frames;                /* frames compared */
    double mpjpe_mm;           /* root (pelvis) aligned */
    double pa_mpjpe_mm;        /* per-frame similarity (Procrustes) aligned */
    double accel_err_mm;       /* mean |a_pred - a_true|, mm/frame^2 */
    double jitter_mm;          /* mean |jerk| of the prediction, mm/frame^3 */
    double jitter_true_mm;     /* the same for the truth */
    double foot_slide_mm;      /* mean horizontal speed of predicted ankles in true contacts, mm/frame */
    double penetration_mm, floating_mm; /* predicted lowest foot below / above the floor in true contacts */
    double bone_std_mm;        /* mean over bones of the std of their length */
    double hand_peak_ratio;    /* fastest wrist speed (pelvis-relative) of the prediction over the truth's,
                                  averaged over both wrists: below 1 the fastest moves lost speed */
} kire_score;

/* Scores pred against truth (frame k of pred matched to frame k of truth). */
kire_status kire_score_tracks(const kire_track3d *pred, const kire_track3d *truth, kire_score *out, kire_error *err);

/* Readers: the truth file of `kire render-demo` / the Blender renders,
 * Kire's BVH (with its level camera: world X right, Y up, Z toward the
 * camera) and Kire's landmark JSON (BlazePose world landmarks, hip-centred). */
kire_status kire_track3d_from_truth(const char *path, kire_track3d *t, kire_error *err);
kire_status kire_track3d_from_bvh(const char *path, kire_track3d *t, kire_error *err);
kire_status kire_track3d_from_landmarks(const char *path, kire_track3d *t, kire_error *err);

#ifdef __cplusplus
}
#endif
#endif
