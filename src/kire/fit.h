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

#include "kire.h"

#include "kire/landmarks.h"
#include "kire/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef __cplusplus
}
#endif
#endif
