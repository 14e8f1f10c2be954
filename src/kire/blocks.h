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

#include "kire.h"

#include "kire/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Segments a trajectory traj[F][3]. spacing_m is absolute (metres), still
 * frames absolute (frames). */
kire_status kire_segment(const float *traj, int n_frames, double spacing_m, int still_frames, double acute_deg,
                         kire_blocks *out, kire_error *err);

/* Speed of a trajectory traj[F][3] (m/s, central differences, frame_time
 * seconds per frame) smoothed by a Gaussian of sigma_s seconds: speed[F]. */
void kire_trajectory_speed(const float *traj, int n_frames, double frame_time, double sigma_s, double *speed);

/* Frames of the beats of a smoothed speed[F] (see kire_block_opts), in time
 * order, at least min_s apart; frames in keep[] (n_keep, may be 0) count as
 * boundaries already there. Returns the count written to beats (capacity F). */
int kire_speed_beats(const double *speed, int n_frames, double frame_time, const kire_block_opts *o, const int *keep,
                     int n_keep, int *beats);

/* Per-frame effector trajectory of a limb: [F][3] world positions of the
 * end joint, minus the root joint's for hands. */
void kire_limb_trajectory(const kire_motion *m, const float *world_pos, const kire_limb *l, int is_hand, float *traj);

/* "The path" of a trajectory traj[F][3] between its frames: the C1 cubic
 * through them (uniform Catmull-Rom, ends clamped), evaluated at the
 * fractional frame t (clamped to [0, F-1]); at whole frames it is the
 * trajectory itself. Hands are their trajectory relative to the shoulder
 * (the limb's root joint) in world axes: what a viewer sees of the arm. */
void kire_trajectory_at(const float *traj, int n_frames, double t, double out[3]);

#ifdef __cplusplus
}
#endif
#endif
