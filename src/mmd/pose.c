/*
 * pose.c — forward kinematics of an MMD model under one frame's keys
 * (kire/mmd.h: kire_mmd_pose), in the model's own axes and units.
 */
#include "kire/mmd.h"

#include <stdlib.h>
#include <string.h>

kire_status kire_mmd_pose(const kire_mmd_model *model, const kire_vmd *v, uint32_t frame, float *out, kire_error *err)
{
    const int nb = model->n_bones;
    float (*G)[4] = malloc((size_t)nb * sizeof *G), (*D)[3] = calloc((size_t)nb, sizeof *D), (*L)[4] = malloc((size_t)nb * sizeof *L);
    unsigned char *done = calloc((size_t)nb + 1, 1);
    if (!G || !D || !L || !done) {
        free(G);
        free(D);
        free(L);
        free(done);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    for (int b = 0; b < nb; b++) kire_quat_identity(L[b]);
    for (int i = 0; i < v->n_bone_keys; i++) {
        const kire_vmd_bone_key *k = &v->bone_keys[i];
        if (k->frame != frame) continue;
        int b = kire_mmd_bone_find(model, k->name);
        if (b < 0) continue;
        memcpy(D[b], k->pos, sizeof D[b]);
        L[b][0] = k->rot[3], L[b][1] = k->rot[0], L[b][2] = k->rot[1], L[b][3] = k->rot[2];
    }
    /* Parents first, by repeated passes (PMX does not promise the order). */
    for (int pass = 0, left = nb; left > 0 && pass <= nb; pass++)
        for (int b = 0; b < nb; b++) {
            int par = model->bone[b].parent;
            if (done[b] || (par >= 0 && !done[par])) continue;
            float off[3], t[3];
            for (int c = 0; c < 3; c++) off[c] = model->bone[b].pos[c] - (par >= 0 ? model->bone[par].pos[c] : 0) + D[b][c];
            if (par >= 0) {
                kire_quat_mul(G[par], L[b], G[b]);
                kire_quat_rotate(G[par], off, t);
                for (int c = 0; c < 3; c++) out[b * 3 + c] = out[par * 3 + c] + t[c];
            } else {
                memcpy(G[b], L[b], sizeof G[b]);
                memcpy(&out[b * 3], off, sizeof off);
            }
            done[b] = 1;
            left--;
        }
    free(G);
    free(D);
    free(L);
    free(done);
    return KIRE_OK;
}
