/*
 * kire/convert.h — the whole pipeline as one call: video -> landmarks ->
 * skeleton motion -> BVH or VMD (MikuMikuDance), with the optional side outputs (landmark JSON,
 * an overlay video of the fitted skeleton). All outputs are committed
 * together at the end, so a failure leaves none of them behind.
 */
#ifndef KIRE_CONVERT_H
#define KIRE_CONVERT_H

#include "kire.h"

#include "kire/emphasis.h"
#include "kire/landmarks.h"
#include "kire/motion.h"
#include "kire/mmd.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Draws the motion's frame k (skeleton projected with the fit's camera) on img. */
void kire_draw_skeleton(kire_image *img, const kire_motion *m, const float *world_pos, const float *end_pos, int k,
                        const kire_fit_info *fit);

#ifdef __cplusplus
}
#endif
#endif
