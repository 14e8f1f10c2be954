/*
 * mmd_internal.h — what src/mmd/ shares: a VMD's keys per model bone,
 * evaluated between their frames with the file's own Bezier curves.
 */
#ifndef KIRE_MMD_INTERNAL_H
#define KIRE_MMD_INTERNAL_H

#include "kire/mmd.h"

/* Keys of each bone, sorted by frame: idx[start[b] .. start[b] + count[b]) index v->bone_keys. */
typedef struct bone_keys {
    int *start, *count, *idx;
} bone_keys;

kire_status kire_mmd_index_keys(const kire_mmd_model *m, const kire_vmd *v, bone_keys *k, kire_error *err);
void kire_mmd_keys_free(bone_keys *k);
/* Bone b's key values at time t (frames, may be fractional), MMD axes: pos, rot (w x y z); rest without keys. */
void kire_mmd_eval_bone(const kire_vmd *v, const bone_keys *k, int b, double t, float pos[3], float rot[4]);
/* Channel c (0..2 position X Y Z, 3 rotation) of an interpolation block at t in [0, 1]. */
double kire_vmd_bezier(const uint8_t *interp, int c, double t);

/* b gets a's header, morph, camera, light, shadow and property keys (copies); its bone keys are left alone. */
kire_status kire_vmd_copy_sections(const kire_vmd *a, kire_vmd *b, kire_error *err);

#endif
