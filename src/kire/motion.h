/*
 * kire/motion.h — the one motion type every later stage passes around.
 *
 * Conventions (all of Kire):
 *  - lengths in metres, time in seconds, angles in radians; BVH's degrees
 *    and file units appear only in io/bvh.c;
 *  - world frame: right-handed, Y up, the floor at Y = 0; a character
 *    facing the camera faces +Z, its left side is +X;
 *  - quaternions are float[4] = (w, x, y, z), Hamilton product, acting on
 *    column vectors: v' = q v q*; a rotation matrix R has R[row][col];
 *  - a skeleton lists parents before children (parent[0] = -1: the root).
 *
 * Storage is frames x joints in flat arrays: local_pos[(f*J + j)*3 + c],
 * local_rot[(f*J + j)*4 + c]. The root's local position is its world
 * position. A joint's local position is its rest offset unless its BVH
 * channels animate it.
 */
#ifndef KIRE_MOTION_H
#define KIRE_MOTION_H

#include "kire.h"

#include <stdint.h>

#include "kire/error.h"

#ifdef __cplusplus
extern "C" {
#endif

kire_status kire_skeleton_copy(kire_skeleton *dst, const kire_skeleton *src, kire_error *err);

/* Two-bone IK at frame k of m for the chain root -> mid -> end (mid the
 * child of root, end of mid): the end reaches target (world, metres; clamped
 * to the chain's reach), the mid joint on the circle of solutions nearest
 * hint (world). world_rot / world_pos [F][J] are m's forward kinematics for
 * the joints above the chain (the root's parent rotation and the root's
 * position are read from them). lr, lm, le are the chain's current local
 * rotations; the end keeps end_world as its world rotation when given, else
 * its local le. Writes the three local rotations of frame k; bone lengths
 * are the skeleton's, unchanged. */
void kire_motion_two_bone_ik(kire_motion *m, const float *world_rot, const float *world_pos, int root, int mid, int end, int k,
                             const float *lr, const float *lm, const float *le, const float *end_world, const double target[3],
                             const double hint[3]);

/* ---- quaternions and Euler angles ---- */
void kire_quat_identity(float q[4]);
void kire_quat_mul(const float a[4], const float b[4], float out[4]);
void kire_quat_conj(const float q[4], float out[4]);
void kire_quat_rotate(const float q[4], const float v[3], float out[3]);
void kire_quat_normalize(float q[4]);
void kire_quat_from_axis_angle(const float axis[3], float angle, float out[4]);
void kire_quat_from_matrix(const double R[3][3], float out[4]);
void kire_quat_to_matrix(const float q[4], double R[3][3]);
void kire_quat_slerp(const float a[4], const float b[4], float t, float out[4]);
/* The shortest rotation taking unit vector a to unit vector b. */
void kire_quat_arc(const double a[3], const double b[3], float q[4]);
/* Rotation of angles[n] about axes[n] (0=X,1=Y,2=Z) applied as
 * R = R_axes[0](a0) R_axes[1](a1) ... (BVH's channel order). */
void kire_quat_from_euler(const int *axes, const double *angles, int n, float out[4]);
/* Inverse for three distinct axes; prev (may be NULL) picks, among the
 * equivalent triples, the one nearest the previous frame's angles, with
 * 2*pi unwrapping, so curves stay continuous. */
void kire_quat_to_euler(const float q[4], const int axes[3], const double *prev, double out[3]);

#ifdef __cplusplus
}
#endif
#endif
