/*
 * kire/mmd.h — MikuMikuDance: models (PMX 2.0/2.1, PMD 1.0: bones, IK,
 * rigid bodies), motions (VMD, every section) and Kire's motion written
 * onto an MMD model's standard bones, with leg IK.
 *
 * MMD's axes: left-handed, Y up, the model faces -Z, its left side is +X;
 * lengths in model units (about 8 cm). Kire's world (kire/motion.h) is
 * right-handed and faces +Z with the left side at +X, so a point (x, y, z)
 * of one is (x, y, -z) of the other, and a rotation (w, x, y, z) is
 * (w, -x, -y, z). Names are UTF-8 here; in the files they are Shift-JIS
 * (CP932: VMD, PMD) or UTF-16/UTF-8 (PMX).
 */
#ifndef KIRE_MMD_H
#define KIRE_MMD_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "kire/emphasis.h"
#include "kire/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KIRE_MMD_NAME_MAX 64 /* UTF-8 bytes, with the NUL */

/* ---- Shift-JIS (CP932) names ---- */
/* utf8 to CP932 in out[cap] (not NUL-terminated); *len receives the byte
 * count. A name that does not fit is an error, never cut. */
kire_status kire_sjis_encode(const char *utf8, unsigned char *out, size_t cap, size_t *len, kire_error *err);
/* CP932 bytes (up to the first NUL or n) to UTF-8 in out[cap], NUL-terminated. */
kire_status kire_sjis_decode(const unsigned char *sjis, size_t n, char *out, size_t cap, kire_error *err);

/* ---- models ---- */
typedef struct kire_mmd_ik_link {
    int bone;
    int has_limit;
    float lo[3], hi[3];               /* radians, per local axis */
} kire_mmd_ik_link;

typedef struct kire_mmd_bone {
    char name[KIRE_MMD_NAME_MAX];
    int parent;                       /* -1: none */
    float pos[3];                     /* rest position, model units, MMD axes */
    uint16_t flags;                   /* PMX bone flags (PMD: derived: 0x0020 for IK bones) */
    int ik_target;                    /* IK bones: the bone brought to this one, else -1 */
    int ik_loops;
    float ik_limit;                   /* radians per iteration */
    int n_links;
    kire_mmd_ik_link *links;          /* [n_links], from the target's parent up */
} kire_mmd_bone;

typedef struct kire_mmd_rigid {
    char name[KIRE_MMD_NAME_MAX];
    int bone;                         /* -1: none */
    int shape;                        /* 0 sphere, 1 box, 2 capsule */
    float size[3];                    /* sphere: radius; box: half extents; capsule: radius, height */
    float pos[3], rot[3];             /* model units, MMD axes; radians */
} kire_mmd_rigid;

typedef struct kire_mmd_model {
    char name[128];
    int n_bones;
    kire_mmd_bone *bone;
    int n_rigid;
    kire_mmd_rigid *rigid;
} kire_mmd_model;

/* Reads a .pmx or .pmd (by content); every count and length is checked
 * against the file, so a truncated or corrupt file gives KIRE_ERR_FORMAT. */
kire_status kire_mmd_model_read(const char *path, kire_mmd_model *m, kire_error *err);
kire_status kire_mmd_model_parse(const unsigned char *data, size_t n, const char *name, kire_mmd_model *m,
                                 kire_error *err);
/* A built-in standard-layout model (the bones Kire writes, proportions of
 * MMD自動トレース's trace model: arms 35 degrees below horizontal, 18.3
 * units tall), for when no model is given. */
kire_status kire_mmd_model_standard(kire_mmd_model *m, kire_error *err);
void kire_mmd_model_free(kire_mmd_model *m);
int kire_mmd_bone_find(const kire_mmd_model *m, const char *name);

/* ---- VMD motions ---- */
/* Names: name is UTF-8; sjis holds the file's own field bytes (bytes after
 * the NUL included) and is written back as it is; all zero, name is encoded. */
typedef struct kire_vmd_bone_key {
    char name[KIRE_MMD_NAME_MAX];
    uint8_t sjis[15];
    uint32_t frame;                   /* 30 fps */
    float pos[3];                     /* offset from the rest position, parent axes, model units */
    float rot[4];                     /* x, y, z, w as in the file: local rotation from the rest */
    uint8_t interp[64];               /* Bezier bytes (kire/mmd.h: kire_vmd_interp_linear) */
} kire_vmd_bone_key;

typedef struct kire_vmd_morph_key {
    char name[KIRE_MMD_NAME_MAX];
    uint8_t sjis[15];
    uint32_t frame;
    float weight;
} kire_vmd_morph_key;

typedef struct kire_vmd_ik_state {
    char name[KIRE_MMD_NAME_MAX];
    uint8_t sjis[20];
    uint8_t enabled;
} kire_vmd_ik_state;

typedef struct kire_vmd_property_key {
    uint32_t frame;
    uint8_t visible;
    int n_ik;
    kire_vmd_ik_state *ik;
} kire_vmd_property_key;

typedef struct kire_vmd {
    uint8_t magic[30];                /* the file's header bytes (some writers leave bytes after the NUL), or zeros */
    char model_name[KIRE_MMD_NAME_MAX];
    uint8_t model_sjis[20];
    int n_bone_keys, n_morph_keys, n_property_keys;
    kire_vmd_bone_key *bone_keys;
    kire_vmd_morph_key *morph_keys;
    kire_vmd_property_key *property_keys;
    /* Camera (61 bytes a key), light (28) and self-shadow (9) keys, kept as
     * the file's records and written back byte for byte. */
    uint32_t n_camera, n_light, n_shadow;
    unsigned char *camera, *light, *shadow;
    int n_sections;                   /* sections present after the header (2..6): older files stop early */
} kire_vmd;

/* The linear interpolation block every VMD writer uses (mlib_go's). */
extern const uint8_t kire_vmd_interp_linear[64];

kire_status kire_vmd_read(const char *path, kire_vmd *v, kire_error *err);
kire_status kire_vmd_parse(const unsigned char *data, size_t n, const char *name, kire_vmd *v, kire_error *err);
/* Writes all six sections (or the n_sections the file had, if fewer), atomically.
 * A name that does not fit its field (bones and morphs 15 bytes, IK 20, the
 * model 20) is an error naming it. */
kire_status kire_vmd_write(const char *path, const kire_vmd *v, int overwrite, kire_error *err);
/* The same to an open stream (used by kire_vmd_write and kire_convert). */
kire_status kire_vmd_write_stream(FILE *f, const kire_vmd *v, kire_error *err);
void kire_vmd_free(kire_vmd *v);

/* ---- Kire's motion on an MMD model ---- */
typedef struct kire_mmd_export_opts {
    double scale;                     /* metres per model unit for travel and feet; 0 = from the legs' lengths */
    int fk_legs;                      /* 1: the legs as FK keys and a property key at frame 0 turning leg IK off */
} kire_mmd_export_opts;

void kire_mmd_export_opts_default(kire_mmd_export_opts *o);

typedef struct kire_mmd_export_info {
    double scale;                     /* metres per model unit used */
    int n_frames;                     /* 30 fps frames written */
    int n_bones;                      /* bones keyed */
    int leg_ik;                       /* 1: 足ＩＫ/つま先ＩＫ keyed, 0: IK turned off */
} kire_mmd_export_info;

/* Kire's skeleton motion (kire/fit.h's 21 joints, any frame rate) written as
 * VMD keys for model (NULL: the built-in standard model) at 30 fps: every
 * standard bone the model has (センター 上半身 上半身2 首 頭 下半身 肩 腕 ひじ
 * 手首 足 ひざ 足首, 足ＩＫ and つま先ＩＫ), rotations from each Kire joint's
 * own world rotation turned onto the model's rest direction, センター and
 * 足ＩＫ moved by Kire's hips and ankles scaled to the model. */
kire_status kire_mmd_from_motion(const kire_motion *m, const kire_mmd_model *model, const kire_mmd_export_opts *opts,
                                 kire_vmd *out, kire_mmd_export_info *info, kire_error *err);

/* ---- MMD motions through Kire ---- */
/* v on model as a Kire motion at 30 fps, frames 0 to the last key, every
 * key evaluated with its own Bezier curves; one joint per model bone except
 * twist bones (names with 捩), which are folded into the bone below them
 * (its local rotation becomes twist x own; a twist turns about the bone's
 * axis, so the pose below is the same). Lengths: scale metres per unit
 * (0.08 is MMD's usual); Kire's axes. Joint names are the bones'. */
kire_status kire_mmd_to_motion(const kire_mmd_model *model, const kire_vmd *v, double scale, kire_motion *out,
                               kire_error *err);

/* Back from such a motion m (after emphasis): each bone like keys and
 * changed[bone] marks (changed NULL: all) keyed at every frame, rotations
 * and positions from m; the other bones keep like's own keys and curves. A
 * folded twist takes its own key from like at twist_time[f * n_bones +
 * bone] (NULL: frame f) and the bone below it the rest of the product.
 * Keys of bones the model lacks, and the other sections (morphs, camera,
 * light, shadow, IK), are copied from like. */
kire_status kire_mmd_from_vmd_motion(const kire_mmd_model *model, const kire_vmd *like, const kire_motion *m, double scale,
                                     const float *twist_time, const unsigned char *changed, kire_vmd *out,
                                     kire_error *err);

/* Kire's emphasis on an MMD motion: kire_mmd_to_motion at 0.08 m per unit,
 * kire_emphasize (the hands: under leg IK the legs follow 足ＩＫ, not their
 * own keys), back to keys at every frame. rep and emphasised (may be NULL)
 * receive the report and the motion, for stats and pictures. */
/* The collision body's radii (metres, radius_m[kire_body_part]) from the
 * model's own rigid bodies, by the standard bone each is on (頭 head, 首
 * neck, 上半身* chest, 下半身 abdomen and pelvis, 腕 upper arm, ひじ
 * forearm, 手首 hand, 足 thigh, ひざ shin, 足首 foot; twist bones count with
 * their limb); the largest per part; 0 where the model has none. scale:
 * metres per MMD unit. Returns the number of parts found. */
int kire_mmd_body_radii(const kire_mmd_model *model, double scale, float radius_m[KIRE_PART_COUNT]);

kire_status kire_mmd_emphasize(const kire_mmd_model *model, const kire_vmd *in, const kire_emphasis_opts *opts,
                               kire_vmd *out, kire_emphasis_report *rep, kire_motion *emphasised, kire_error *err);

/* ---- keys at the control points ---- */
typedef struct kire_vmd_reduce_opts {
    double rot_tol_deg;               /* a bone's rotation within this of the every-frame motion (default 0.5) */
    double pos_tol;                   /* a bone's position within this, model units (default 0.02: 1.6 mm) */
} kire_vmd_reduce_opts;

void kire_vmd_reduce_opts_default(kire_vmd_reduce_opts *o);

/* An every-frame VMD (in, on model) as keyframes: each bone keyed at the
 * frames given for it (frames[i] keys bone frame_bone[i], -1 or
 * frame_bone NULL: every bone; 0 and the last frame always), each
 * interval's Bezier curves (one per position axis, one for the rotation's
 * slerp) fitted to the motion between its keys, and an interval the curves
 * cannot follow within the tolerances split at its worst frame until every
 * one does. Other sections copied. */
kire_status kire_vmd_reduce(const kire_mmd_model *model, const kire_vmd *in, const int *frames, const int *frame_bone,
                            int n_frames, const kire_vmd_reduce_opts *opts, kire_vmd *out, kire_error *err);

/* The motion blocks' control points as VMD keys (kire_vmd_reduce's frames
 * and bones): each limb's control points after emphasis, at 30 fps, for
 * the model bones of that limb (腕 ひじ 手首 with their twists, 足 ひざ
 * 足首 and 足ＩＫ), by Kire's joint names or MMD's. Returns the count. */
int kire_mmd_control_frames(const kire_mmd_model *model, const kire_emphasis_report *rep, int *frames, int *bones, int cap);

/* Every-frame v (on model; NULL: the built-in standard model) turned, in
 * place, into keyframes at the control points of rep (kire_mmd_control_frames
 * then kire_vmd_reduce). every (may be NULL) receives the keys it had,
 * max_m (may be NULL) how far its wrists and feet moved (kire_vmd_compare,
 * scale metres per unit). */
kire_status kire_mmd_keyframes(const kire_mmd_model *model, const kire_emphasis_report *rep, double scale, kire_vmd *v,
                               int *every, double *max_m, kire_error *err);

/* How far b's wrists and feet (the ankles' 足ＩＫ where the model has them)
 * are from a's over their common frames, at scale metres per unit: *max_m. */
kire_status kire_vmd_compare(const kire_mmd_model *model, const kire_vmd *a, const kire_vmd *b, double scale, double *max_m,
                             kire_error *err);

/* Forward kinematics of model under v at one frame (each bone's keys
 * evaluated with their curves; IK not solved): world positions
 * [n_bones][3] in model units, MMD axes. */
kire_status kire_mmd_pose(const kire_mmd_model *model, const kire_vmd *v, uint32_t frame, float *world_pos,
                          kire_error *err);

#ifdef __cplusplus
}
#endif
#endif
