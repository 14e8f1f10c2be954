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

#include "kire.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "kire/emphasis.h"
#include "kire/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Shift-JIS (CP932) names ---- */
/* utf8 to CP932 in out[cap] (not NUL-terminated); *len receives the byte
 * count. A name that does not fit is an error, never cut. */
kire_status kire_sjis_encode(const char *utf8, unsigned char *out, size_t cap, size_t *len, kire_error *err);
/* CP932 bytes (up to the first NUL or n) to UTF-8 in out[cap], NUL-terminated. */
kire_status kire_sjis_decode(const unsigned char *sjis, size_t n, char *out, size_t cap, kire_error *err);

kire_status kire_mmd_model_parse(const unsigned char *data, size_t n, const char *name, kire_mmd_model *m,
                                 kire_error *err);

kire_status kire_vmd_parse(const unsigned char *data, size_t n, const char *name, kire_vmd *v, kire_error *err);
/* The same to an open stream (used by kire_vmd_write and kire_convert). */
kire_status kire_vmd_write_stream(FILE *f, const kire_vmd *v, kire_error *err);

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

/* How far b's wrists and feet (the ankles' 足ＩＫ where the model has them)
 * are from a's over their common frames, at scale metres per unit: *max_m. */
kire_status kire_vmd_compare(const kire_mmd_model *model, const kire_vmd *a, const kire_vmd *b, double scale, double *max_m,
                             kire_error *err);

#ifdef __cplusplus
}
#endif
#endif
