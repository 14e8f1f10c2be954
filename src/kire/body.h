/*
 * kire/body.h — penetration prevention: a collision body for any humanoid
 * skeleton (capsules for head, neck, chest, abdomen, pelvis, arms, hands,
 * legs, feet, and the floor), per-frame detection of limbs sinking into the
 * body or the floor, and its resolution by two-bone IK.
 *
 * Axes and units: world Y up, metres, as kire_motion's forward kinematics.
 *
 * What is checked: each hand and forearm against the head, neck, chest,
 * abdomen, pelvis and both thighs (parts not joined to them); each foot's
 * ankle and toe against the floor. A depth up to allow_m is a contact (a
 * hand on the hip, on the chest, clapping): listed, left alone. Deeper is a
 * penetration: the hand (or the wrist, for a forearm) is pushed out along
 * the contact normal to clearance_m off the surface, the elbow's hint with
 * it; a foot is lifted onto the floor; the limb is re-solved by two-bone IK
 * from its unchanged shoulder or hip, keeping its bend direction, bone
 * lengths and the wrist's / ankle's world orientation. The correction (not
 * the motion) is eased in and out over ease_s with a smoothstep; frames
 * outside those windows are not touched (bit for bit).
 */
#ifndef KIRE_BODY_H
#define KIRE_BODY_H

#include "kire.h"

#include "kire/blocks.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A part's capsule: a segment between points of the skeleton, per frame
 * (which points: kire_collision_segment), and its radius. */
typedef struct kire_capsule {
    int present;
    float radius_m;
} kire_capsule;

/* The joints a body is built on (-1 where absent): the limbs' chains, the
 * head and neck, the toes, and where the hand points. */
typedef struct kire_collision_body {
    kire_capsule part[KIRE_PART_COUNT];   /* KIRE_PART_FLOOR is the plane Y = floor_y */
    kire_limb limb[KIRE_LIMB_COUNT];
    int head, neck;
    int head_end;                         /* a child of the head (its top), or -1 */
    int toe[2];                           /* left, right: a child of the foot, or -1 */
    int hand_tip[2];                      /* left, right: a child of the wrist, or -1 */
    float head_end_site[3], toe_end_site[2][3], hand_end_site[2][3]; /* End Site offsets (0 if none) */
    double floor_y;                       /* world Y of the floor, metres */
    double scale;                         /* the skeleton's size against a 1.70 m person */
} kire_collision_body;

/* The segment p0 -> p1 (world, metres) of a part at frame f, from world
 * positions wp[F][J][3] and rotations wr[F][J][4] (kire_motion_fk). Returns
 * 0 for an absent part or the floor. */
int kire_collision_segment(const kire_collision_body *b, const kire_skeleton *s, const float *wp, const float *wr, int f, int part,
                      double p0[3], double p1[3]);

/* The collision body of m's skeleton, sized from its bones (proportions of
 * character rigs: docs in src/body/body.c); ref (NULL = m) gives the floor. */
kire_status kire_collision_body_make(const kire_motion *m, const kire_motion *ref, const kire_collision_opts *o, kire_collision_body *b,
                           kire_error *err);

/* Finds the stretches of m (per frame, forward kinematics of m). The caller
 * frees *out (free()). frames_in counts frames deeper than allow_m. */
kire_status kire_penetration_detect(const kire_motion *m, const kire_collision_body *b, const kire_penetration_opts *o,
                                    kire_penetration **out, int *n, int *frames_in, double *max_depth_m, kire_error *err);
/* Resolves m in place; rep (may be NULL) says what was found and what is left. */
kire_status kire_penetration_resolve(kire_motion *m, const kire_collision_body *b, const kire_penetration_opts *o,
                                     kire_penetration_report *rep, kire_error *err);
void kire_penetration_report_free(kire_penetration_report *rep);

#ifdef __cplusplus
}
#endif
#endif
