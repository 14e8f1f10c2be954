/*
 * kire/bvh.h — BVH (Biovision hierarchy) motion files, read and written.
 *
 * Reading accepts any channel layout (3 or 6 channels per joint, mixed
 * rotation orders, position channels on any joint), End Sites, any frame
 * rate; a malformed file gives KIRE_ERR_FORMAT with "file:line: what".
 * Values are converted to metres and radians; the writer converts back and
 * keeps the skeleton's joint order and channels, with Euler angles kept
 * continuous from frame to frame (no 360-degree jumps).
 */
#ifndef KIRE_BVH_H
#define KIRE_BVH_H

#include "kire.h"

#include <stddef.h>
#include <stdio.h>

#include "kire/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Writes to an open stream (used by kire_bvh_write). */
kire_status kire_bvh_write_stream(FILE *f, const kire_motion *m, double unit, kire_error *err);

/* The unit kire_bvh_read guesses for a skeleton (metres per unit). */
double kire_bvh_guess_unit(const kire_skeleton *s_in_file_units);

#ifdef __cplusplus
}
#endif
#endif
