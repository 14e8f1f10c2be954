/*
 * kire/score.h — how close a motion is to the truth, on a common joint set:
 * pelvis, spine (midway pelvis-neck), neck, head, shoulders, elbows, wrists,
 * hips, knees, ankles, toes (16 joints). All positions in the camera's
 * axes (x right, y down, z forward), metres; errors reported in mm.
 */
#ifndef KIRE_SCORE_H
#define KIRE_SCORE_H

#include "kire.h"

#include "kire/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef __cplusplus
}
#endif
#endif
