/*
 * kire/blocks.h — motion blocks (seed method, section 3): the trajectories
 * of both hands (relative to their shoulder) and both feet cut into simple
 * motions, each held as control points (3D position + frame number).
 *
 * Segmentation (3.1), exactly as the paper writes it:
 *  1. frame 0 is a boundary;
 *  2. scanning in time, a point farther than the minimum sample spacing from
 *     the previous sample becomes a sample; if reaching that distance took
 *     at least the minimum still frames, the previous sample becomes a
 *     boundary and a second boundary is added at frame (current - 1) — the
 *     motion stopped there; its position is the trajectory's own at that
 *     frame, which lies within the spacing of the held sample;
 *  3. a sample whose angle with its neighbouring samples is acute becomes a
 *     boundary (a sudden change of direction);
 *  4. the last frame closes the last block.
 * A block runs from one boundary to the next and holds both boundaries and
 * every sample between them as its control points.
 *
 * Beyond the paper (kire_segment_limb, the default): boundaries also at the
 * motion's beats, the limb's speed minima, so continuous motion (no stop,
 * no sharp turn) is cut into its movements too. That segmentation runs on
 * the trajectory's C1 path resampled at 60 fps and maps back to the
 * input's frames, so the same motion at 24, 30 or 120 fps gives the same
 * blocks; a stop's end moves back to its last speed minimum (where the
 * next movement really begins), and boundaries within 0.1 s of each other
 * merge into the slowest of them.
 */
#ifndef KIRE_BLOCKS_H
#define KIRE_BLOCKS_H

#include "kire/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum kire_limb_kind { KIRE_LIMB_LEFT_HAND = 0, KIRE_LIMB_RIGHT_HAND, KIRE_LIMB_LEFT_FOOT, KIRE_LIMB_RIGHT_FOOT,
                              KIRE_LIMB_COUNT } kire_limb_kind;

extern const char *const kire_limb_names[KIRE_LIMB_COUNT]; /* "left_hand", ... */

/* A two-bone limb: root (shoulder / hip joint), mid (elbow / knee), end
 * (wrist / ankle). Hands are tracked relative to their root joint. */
typedef struct kire_limb {
    int root, mid, end;      /* joint indices, -1 if the limb was not found */
} kire_limb;

/* Finds the four limbs by common joint names (Kire, Mixamo "mixamorig:*",
 * CMU, Daz/Poser, Bandai Namco) or by an override string
 * "left_hand=A,B,C;right_foot=D,E,F" (joint names, root to end). Returns the
 * number of limbs found; an override naming a missing joint is an error. */
kire_status kire_limbs_find(const kire_skeleton *s, const char *override_spec, kire_limb limbs[KIRE_LIMB_COUNT],
                            int *n_found, kire_error *err);

typedef enum kire_segmentation {
    KIRE_SEG_BEATS = 0,      /* the seed's boundaries and the motion's beats (default) */
    KIRE_SEG_SEED            /* the paper's rules alone */
} kire_segmentation;

typedef struct kire_block_opts {
    double spacing;          /* minimum sample spacing as a fraction of the limb's length (default 0.05) */
    double still_seconds;    /* minimum still time (default 0.15 s) */
    double acute_deg;        /* angles below this are "acute" (default 90) */
    kire_segmentation segmentation;
    /* Beats: local minima of the limb's speed, smoothed by a Gaussian of
     * beat_smooth_s seconds, whose prominence (how far the speed rises on
     * both sides before it falls lower again) is at least beat_prominence
     * (m/s) and beat_relative times the lower of the two rises' peaks; a
     * beat closer than beat_min_s to a kept boundary is dropped, the more
     * prominent ones being kept first. All in seconds and metres, so the
     * same motion at 24, 30 or 120 fps gives the same blocks. */
    double beat_smooth_s;    /* default 0.05 s */
    double beat_min_s;       /* minimum block duration around a beat (default 0.2 s) */
    double beat_prominence;  /* default 0.1 m/s */
    double beat_relative;    /* default 0.25 */
} kire_block_opts;

void kire_block_opts_default(kire_block_opts *o);

/* One limb's segmentation. Control points are in time order; blocks are
 * ranges [first_cp, last_cp] of them, consecutive blocks sharing a
 * boundary control point. */
typedef struct kire_blocks {
    int n_cp, n_blocks;
    int *cp_frame;           /* [n_cp] */
    float (*cp_pos)[3];      /* [n_cp] metres (hands: relative to the shoulder) */
    unsigned char *cp_boundary; /* [n_cp] 1 = boundary */
    int *block_first, *block_last; /* [n_blocks] control point indices */
} kire_blocks;

/* Segments a trajectory traj[F][3]. spacing_m is absolute (metres), still
 * frames absolute (frames). */
kire_status kire_segment(const float *traj, int n_frames, double spacing_m, int still_frames, double acute_deg,
                         kire_blocks *out, kire_error *err);
void kire_blocks_free(kire_blocks *b);

/* Speed of a trajectory traj[F][3] (m/s, central differences, frame_time
 * seconds per frame) smoothed by a Gaussian of sigma_s seconds: speed[F]. */
void kire_trajectory_speed(const float *traj, int n_frames, double frame_time, double sigma_s, double *speed);

/* Frames of the beats of a smoothed speed[F] (see kire_block_opts), in time
 * order, at least min_s apart; frames in keep[] (n_keep, may be 0) count as
 * boundaries already there. Returns the count written to beats (capacity F). */
int kire_speed_beats(const double *speed, int n_frames, double frame_time, const kire_block_opts *o, const int *keep,
                     int n_keep, int *beats);

/* A limb's segmentation with o's rules: the seed's (kire_segment, spacing in
 * metres), then, unless o->segmentation is KIRE_SEG_SEED, a boundary control
 * point at each beat that is not inside a stop. */
kire_status kire_segment_limb(const float *traj, int n_frames, double frame_time, double spacing_m,
                              const kire_block_opts *o, kire_blocks *out, kire_error *err);

/* Per-frame effector trajectory of a limb: [F][3] world positions of the
 * end joint, minus the root joint's for hands. */
void kire_limb_trajectory(const kire_motion *m, const float *world_pos, const kire_limb *l, int is_hand, float *traj);

/* "The path" of a trajectory traj[F][3] between its frames: the C1 cubic
 * through them (uniform Catmull-Rom, ends clamped), evaluated at the
 * fractional frame t (clamped to [0, F-1]); at whole frames it is the
 * trajectory itself. Hands are their trajectory relative to the shoulder
 * (the limb's root joint) in world axes: what a viewer sees of the arm. */
void kire_trajectory_at(const float *traj, int n_frames, double t, double out[3]);

/* Reconstruction (seed step 4): per-frame positions from each block's
 * spline through its control points at their frame numbers (cubic Hermite,
 * Catmull-Rom tangents in time). out[F][3]. */
void kire_blocks_reconstruct(const kire_blocks *b, int n_frames, float *out);

#ifdef __cplusplus
}
#endif
#endif
