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

#include "kire/blocks.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum kire_body_part {
    KIRE_PART_HEAD = 0, KIRE_PART_NECK, KIRE_PART_CHEST, KIRE_PART_ABDOMEN, KIRE_PART_PELVIS,
    KIRE_PART_L_UPPERARM, KIRE_PART_L_FOREARM, KIRE_PART_L_HAND,
    KIRE_PART_R_UPPERARM, KIRE_PART_R_FOREARM, KIRE_PART_R_HAND,
    KIRE_PART_L_THIGH, KIRE_PART_L_SHIN, KIRE_PART_L_FOOT,
    KIRE_PART_R_THIGH, KIRE_PART_R_SHIN, KIRE_PART_R_FOOT,
    KIRE_PART_FLOOR,
    KIRE_PART_COUNT
} kire_body_part;

extern const char *const kire_body_part_names[KIRE_PART_COUNT]; /* "head", ..., "floor" */

typedef enum kire_body_build { KIRE_BODY_AVERAGE = 0, KIRE_BODY_SLIM, KIRE_BODY_BROAD } kire_body_build;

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

typedef struct kire_collision_opts {
    kire_body_build build;    /* radii: average (default), slim (x0.85), broad (x1.2) */
    double radius_scale;      /* times the build's radii (default 1) */
    const char *limbs;        /* limb override (kire_limbs_find), NULL = by name */
    double floor_y;           /* NaN (default): the lowest foot point of the reference motion */
    float radius_m[KIRE_PART_COUNT]; /* > 0: this part's radius in metres, instead of the build's
                                        (e.g. a PMX model's rigid bodies: kire_mmd_body_radii) */
} kire_collision_opts;

void kire_collision_opts_default(kire_collision_opts *o);
/* Radii from a small JSON file: {"head": 0.1, "chest": 0.12, ...} (part
 * names as kire_body_part_names, metres; parts not named keep the build's).
 * An unknown name or a radius outside 0.5-50 cm is refused, naming it. */
kire_status kire_collision_opts_load(const char *path, kire_collision_opts *o, kire_error *err);
/* The collision body of m's skeleton, sized from its bones (proportions of
 * character rigs: docs in src/body/body.c); ref (NULL = m) gives the floor. */
kire_status kire_collision_body_make(const kire_motion *m, const kire_motion *ref, const kire_collision_opts *o, kire_collision_body *b,
                           kire_error *err);

/* One stretch of frames where a limb part is in a body part (or the floor). */
typedef struct kire_penetration {
    int limb_part, body_part;     /* kire_body_part */
    int first, last;              /* frames, inclusive */
    float max_depth_m;
    int contact;                  /* 1: within allow_m, an intended contact */
} kire_penetration;

typedef struct kire_penetration_opts {
    double allow_m;           /* deepest contact left alone (default 0.01) */
    double clearance_m;       /* a pushed-out part ends this far off the surface (default 0.002) */
    double ease_s;            /* the correction eases in and out over this (default 0.1) */
} kire_penetration_opts;

typedef struct kire_penetration_report {
    int frames;
    int frames_in_before, frames_in_after;    /* frames with a penetration deeper than allow_m */
    double max_depth_before_m, max_depth_after_m;
    int frames_changed;                       /* frames the correction touched */
    kire_penetration *before;                 /* the stretches found, before resolution */
    int n_before;
    kire_penetration *after;                  /* what is left after it (depth > allow_m), normally none */
    int n_after;
} kire_penetration_report;

void kire_penetration_opts_default(kire_penetration_opts *o);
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
