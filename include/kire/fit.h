/*
 * kire/fit.h — from body landmarks to a character's skeleton motion.
 *
 * Kire's skeleton (joint order = BVH order):
 *   Hips > Spine > Chest > Neck > Head
 *                  Chest > LeftShoulder > LeftArm > LeftForeArm > LeftHand
 *                  Chest > RightShoulder > RightArm > RightForeArm > RightHand
 *   Hips > LeftUpLeg > LeftLeg > LeftFoot > LeftToeBase   (and Right...)
 * Rest pose: T-pose facing +Z, Y up, arms along +-X. Bone lengths are
 * estimated once per clip (medians over confidently seen frames), so they
 * are exactly constant; every joint gets a rotation each frame; the hips
 * travel through the world, placed by the perspective position and size of
 * the body in the image; the floor (Y = 0) is under the feet.
 */
#ifndef KIRE_FIT_H
#define KIRE_FIT_H

#include "kire/landmarks.h"
#include "kire/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
    KIRE_J_HIPS = 0, KIRE_J_SPINE, KIRE_J_CHEST, KIRE_J_NECK, KIRE_J_HEAD,
    KIRE_J_LSHOULDER, KIRE_J_LARM, KIRE_J_LFOREARM, KIRE_J_LHAND,
    KIRE_J_RSHOULDER, KIRE_J_RARM, KIRE_J_RFOREARM, KIRE_J_RHAND,
    KIRE_J_LUPLEG, KIRE_J_LLEG, KIRE_J_LFOOT, KIRE_J_LTOE,
    KIRE_J_RUPLEG, KIRE_J_RLEG, KIRE_J_RFOOT, KIRE_J_RTOE,
    KIRE_J_COUNT
};

extern const char *const kire_joint_names[KIRE_J_COUNT];

/* Body dimensions (m) that define Kire's skeleton. */
typedef struct kire_body {
    double hip_half, torso, neck_head, shoulder_half, upper_arm, forearm, hand, thigh, shin, foot, ankle_height;
} kire_body;

/* A 1.7 m adult. */
void kire_body_default(kire_body *b);
/* Kire's skeleton (T-pose rest, BVH channels) for the given body. */
kire_status kire_skeleton_make(const kire_body *b, kire_skeleton *s, kire_error *err);

enum { KIRE_FIT_CLIP = 0, KIRE_FIT_PER_FRAME = 1 };

typedef struct kire_fit_opts {
    double fov_deg;        /* camera field of view across the image's longer side (default 60) */
    int root_motion;       /* 1 (default): hips travel through the world; 0: in place */
    double fps;            /* output frame rate; 0 = the landmarks' (source) rate */
    int solver;            /* KIRE_FIT_CLIP (default): the whole-clip solve; KIRE_FIT_PER_FRAME: each
                              frame on its own (Kire 0.1's fit, kept for comparison) */
    int trim;              /* 1: output only the frames from the first to the last with a person;
                              0 (default): the video's whole timeline, frame k at time k / fps */
    /* Per-frame fit only. */
    double root_smooth;    /* seconds, Gaussian sigma of the root depth track (default 0.2) */
    /* Whole-clip solve only (README, "The whole-clip solve"). */
    double reproj_weight;  /* 0..1: how far each point moves toward its image ray (default 0.5) */
    double smooth_min_hz;  /* smoothing cutoff of a point at rest (default 1 Hz) */
    double smooth_max_hz;  /* cutoff of a point moving at smooth_speed or faster (default 6 Hz) */
    double smooth_speed;   /* m/s (default 1.5) */
    double root_depth_hz;  /* cutoff of the root's distance from the camera (default 0.8 Hz) */
    double accel_knee;     /* m/s^2: accelerations above it are smoothed less (robust), so a punch's
                              start and stop stay sharp (default 40) */
    int contacts;          /* 1 (default): plant feet in contact with the floor */
    int upright;           /* 1 (default): turn the body so that it stands upright on average over the clip
                              (corrects BlazePose's lean and a tilted camera) */
} kire_fit_opts;

void kire_fit_opts_default(kire_fit_opts *o);

typedef struct kire_fit_info {
    int first_frame, last_frame;   /* source frames with a person: first and last */
    int frames_with_person;
    double start_time;             /* source time (s) of output frame 0 */
    double focal_px;               /* pinhole camera used for the root */
    double cx, cy;                 /* principal point (px) */
    float cam_pos[3];              /* camera centre in the motion's world (m); it looks along -Z, Y up */
    double root_travel;            /* path length of the hips over the floor (m) */
    double height;                 /* standing height estimate (m) */
    int swaps_repaired;            /* frames whose left/right labels were swapped back */
    int contact_frames;            /* heel-frames planted, summed over both feet */
    int gap_frames;                /* frames between the first and last with a person that had none */
    double floor_offset;           /* height of the floor found under the feet, before it was moved to Y = 0 */
    double lean_deg;               /* how far the body was turned to stand upright on average (degrees) */
} kire_fit_info;

/* Fits Kire's skeleton to the landmarks, resampled to a uniform frame rate.
 * Output frame k is at source time start_time + k / fps, start_time being 0
 * (the video's timeline) or, with trim, the first frame with a person;
 * frames before the first and after the last frame with a person hold the
 * nearest pose; gaps are bridged by the solve. KIRE_ERR_NO_PERSON when no
 * frame has a person. */
kire_status kire_fit_motion(const kire_landmarks *lm, const kire_fit_opts *opts, kire_motion *out,
                            kire_fit_info *info, kire_error *err);

/* Any humanoid motion (joints found by Kire, Mixamo, CMU, Daz, Bandai
 * Namco or Unreal names) onto Kire's skeleton with the source's
 * proportions, by positions: joint positions follow the source's, the
 * motion turned about Y to face +Z at frame 0. KIRE_ERR_UNSUPPORTED when
 * arms, legs or head cannot be named. */
kire_status kire_fit_retarget(const kire_motion *src, kire_motion *out, kire_error *err);

/* Projects world points (m) of the fitted motion into source-image pixels. */
void kire_fit_project(const kire_fit_info *info, const float p[3], float px[2]);

#ifdef __cplusplus
}
#endif
#endif
