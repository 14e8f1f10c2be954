/*
 * fit_internal.h — what the fit's files share: 3x3 helpers (the vector
 * ones are kire/vec3.h's), BlazePose landmark indices, Kire's parents, and
 * the per-frame pose solver that turns 33 target points (Kire's world axes:
 * X right, Y up, Z toward the camera; metres) into world joint rotations.
 */
#ifndef KIRE_FIT_INTERNAL_H
#define KIRE_FIT_INTERNAL_H

#include "kire/landmarks.h"
#include "kire/motion.h"
#include "kire/vec3.h"

#include <math.h>


typedef struct { double m[3][3]; } m3;
static inline v3 mv(const m3 *R, v3 v)
{
    return V(R->m[0][0] * v.x + R->m[0][1] * v.y + R->m[0][2] * v.z, R->m[1][0] * v.x + R->m[1][1] * v.y + R->m[1][2] * v.z,
             R->m[2][0] * v.x + R->m[2][1] * v.y + R->m[2][2] * v.z);
}
static inline m3 mt(const m3 *A)
{
    m3 T;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) T.m[r][c] = A->m[c][r];
    return T;
}
static inline m3 mm(const m3 *A, const m3 *B)
{
    m3 C;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) C.m[r][c] = A->m[r][0] * B->m[0][c] + A->m[r][1] * B->m[1][c] + A->m[r][2] * B->m[2][c];
    return C;
}

extern const int kire_fit_parent[KIRE_J_COUNT];

/* Rest-pose geometry shared by the skeleton and the solvers. */
#define KIRE_SPINE_F 0.12
#define KIRE_CHEST_F 0.33
#define KIRE_NECK_F 0.55
#define KIRE_CLAV_IN 0.2 /* clavicle start, as a fraction of half the shoulder width */
static inline v3 kire_foot_dir0(void) { return unit(V(0, -0.45, 1)); }

/* The hip joints' centres from one frame's 33 target points T (world axes, m), in place: the hip
 * targets moved toward each other to KIRE_HIP_JOINT_WIDTH of their distance and up the trunk (toward
 * the shoulders' midpoint) by KIRE_HIP_JOINT_RAISE of the trunk's length (frame.c). */
#define KIRE_HIP_JOINT_WIDTH 0.7
#define KIRE_HIP_JOINT_RAISE 0.06
void kire_fit_hip_joints(v3 *T);

/* Rotation taking the rest frame (d0 primary, s0 secondary) onto (d, s). */
m3 kire_fit_align(v3 d0, v3 s0, v3 d, v3 s);

/* BlazePose's heel point is on the back of the heel, above the sole (m);
 * its toe point lies as high over a planted sole. */
#define KIRE_HEEL_ABOVE_SOLE 0.015

/* Per-frame pose solver state: the previous frame's twist references. */
typedef struct kire_frame_solver {
    int have_prev;
    int ik;                      /* 1: limbs reach their wrist/ankle targets by two-bone IK */
    int floor;                   /* 1: the targets stand on the floor Y = 0 and the toe tips stay over it */
    const v3 *middle;            /* NULL, or where the elbows and knees go (KIRE_FIT_MIDDLE order, world, m):
                                    the upper bone aims at it, the lower bone at the wrist or ankle target */
    v3 prev_ref[KIRE_J_COUNT];
} kire_frame_solver;

/* The middle joints, in kire_frame_solver.middle's order. */
#define KIRE_FIT_MIDDLE 4
extern const int kire_fit_middle_joint[KIRE_FIT_MIDDLE];

/* World rotations W[J] and positions P[J] of Kire's skeleton s for one
 * frame of 33 target points T (world axes, m); the hips are placed at the
 * midpoint of the hip targets. */
void kire_fit_solve_frame(const v3 *T, const kire_skeleton *s, kire_frame_solver *st, m3 *W, v3 *P);

/* Local rotations of frame k of m from world rotations W[J]; root position. */
void kire_fit_store_frame(kire_motion *m, int k, const m3 *W, v3 root);

/* The pinhole camera of the fit (pixels). */
typedef struct kire_fit_camera {
    double focal, cx, cy;
} kire_fit_camera;

/* Camera-frame hip position (x right, y down, z forward; m) of frame f from
 * its image against its world landmarks; 0 when too few are visible. */
int kire_fit_solve_root(const float *image, const v3 *W, double focal, double cx, double cy, double T[3]);

/* Cuts (cuts.c): cut[f - first] = 1 at each present frame f of first..last
 * where the person jumped across the picture since the last present frame
 * (a cut in the video, or someone else tracked), with a shot of at least
 * 0.3 s on either side; returns how many. */
int kire_fit_find_cuts(const kire_landmarks *lm, int first, int last, uint8_t *cut);

/* A contact's frames (on: 1 planted) with every gap between two runs shorter
 * than CONTACT_GAP_S (0.05 s) closed: no foot steps in a frame (solve.c). */
void kire_fit_close_contact_gaps(uint8_t *on, int n, double fps);

/* The whole-clip solve (solve.c): target points T[(f - first) * 33 + k] for
 * source frames first..last in world axes with the floor at Y = 0, nothing
 * smoothed across a cut (cut as kire_fit_find_cuts marks them); fills the
 * info's swaps_repaired, contact_frames and floor_offset. */
kire_status kire_fit_clip_targets(const kire_landmarks *lm, int first, int last, const uint8_t *cut,
                                  const kire_fit_camera *cam, const kire_fit_opts *o, v3 *T, kire_fit_info *fi,
                                  kire_error *err);

#endif
