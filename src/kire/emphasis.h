/*
 * kire/emphasis.h — kire emphasis (seed 3.2 and beyond): each motion
 * block's control-point frames move toward the block's start through a
 * monotone time map, so the path is covered early and eases into its end.
 *
 * Blocks follow the motion's own beats (kire_segment_limb: the seed's stops
 * and acute turns, plus the limb's speed minima), so each movement gets
 * its own snap. The time map's exponent is the seed's 1 + 1.5 strength, or
 * more where the block's own speed peak would stay later than
 * 0.4 / (1 + strength) of it (a punch that accelerates to its end).
 *
 * The path is kept: the effector is re-timed along its own trajectory —
 * the hand relative to its shoulder (the limb's root joint) in world axes,
 * the foot in the world — between frames the C1 cubic through them
 * (kire_trajectory_at), never re-splined in space. The whole limb follows
 * by two-bone IK from the unchanged shoulder or hip, the elbow or knee
 * keeping its own (re-timed) bend direction; only the limb's joint
 * rotations change, so bone lengths stay exact and the skeleton, joint
 * order and channels are the input's. Where the cubic between two frames
 * swings past the limb's full reach the limb stays straight (a few mm at
 * most). Block boundaries keep their frames and poses; strength 0 gives the
 * input back. Feet are re-timed only while airborne.
 *
 * The ceiling: a re-timed block's peak speed stays under a multiple of its
 * own input peak and a limit per limb; where it would not, that block's
 * re-timing eases toward the input until it fits (feet likewise stay
 * within reach of the hip).
 *
 * Beyond the paper: the Cartoon Animation Filter (Wang et al. 2006,
 * x* = x - A * sigma^2 * (x convolved with the Laplacian of a Gaussian):
 * anticipation and follow-through), holds (stops stretched in time, whole
 * body), and stepped output on twos or threes.
 */
#ifndef KIRE_EMPHASIS_H
#define KIRE_EMPHASIS_H

#include "kire.h"

#include "kire/blocks.h"
#include "kire/body.h"
#include "kire/image.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The control points' frames after emphasis, every limb's, rounded to the
 * frames of a to_fps timeline (the motion's own rate times to_fps times
 * its frame time): written to frames (capacity cap), sorted, no repeats;
 * returns the count. */
int kire_emphasis_control_frames(const kire_emphasis_report *rep, double to_fps, int *frames, int cap);

#ifdef __cplusplus
}
#endif
#endif
