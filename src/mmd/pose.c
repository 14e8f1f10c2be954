/*
 * pose.c — forward kinematics of an MMD model under one frame's keys
 * (kire/mmd.h: kire_mmd_pose), in the model's own axes and units, and the
 * evaluation of a VMD's keys between their frames (mmd_internal.h).
 */
#include "kire/mmd.h"
#include "mmd_internal.h"

#include <math.h>

#include <stdlib.h>
#include <string.h>

/* ---- Bezier curves of the 64-byte block ---- */
/* Channel c (0..2 position X Y Z, 3 rotation) reads row c: x1, y1, x2, y2 at 16c + 0, 4, 8, 12. */
double kire_vmd_bezier(const uint8_t *interp, int c, double t)
{
    double x1 = interp[16 * c] / 127.0, y1 = interp[16 * c + 4] / 127.0, x2 = interp[16 * c + 8] / 127.0,
           y2 = interp[16 * c + 12] / 127.0;
    if (x1 == y1 && x2 == y2) return t; /* linear */
    double lo = 0, hi = 1, s = t;
    for (int it = 0; it < 32; it++) { /* x(s) = t: x is monotone in s for x1, x2 in [0, 1] */
        s = 0.5 * (lo + hi);
        double x = 3 * (1 - s) * (1 - s) * s * x1 + 3 * (1 - s) * s * s * x2 + s * s * s;
        if (x < t) lo = s;
        else hi = s;
    }
    return 3 * (1 - s) * (1 - s) * s * y1 + 3 * (1 - s) * s * s * y2 + s * s * s;
}

/* Keys of each bone, sorted by frame: index lists into v->bone_keys. */
typedef struct frame_key {
    uint32_t frame;
    int idx;
} frame_key;

static int cmp_key(const void *a, const void *b)
{
    const frame_key *x = a, *y = b;
    return x->frame < y->frame ? -1 : x->frame > y->frame ? 1 : x->idx - y->idx;
}

kire_status kire_mmd_index_keys(const kire_mmd_model *m, const kire_vmd *v, bone_keys *k, kire_error *err)
{
    const int nb = m->n_bones;
    k->start = calloc((size_t)nb + 1, sizeof(int));
    k->count = calloc((size_t)nb + 1, sizeof(int));
    k->idx = malloc(((size_t)v->n_bone_keys + 1) * sizeof(int));
    int *bone_of = malloc(((size_t)v->n_bone_keys + 1) * sizeof(int));
    if (!k->start || !k->count || !k->idx || !bone_of) {
        free(bone_of);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    for (int i = 0; i < v->n_bone_keys; i++) {
        bone_of[i] = kire_mmd_bone_find(m, v->bone_keys[i].name);
        if (bone_of[i] >= 0) k->count[bone_of[i]]++;
    }
    for (int b = 1; b < nb; b++) k->start[b] = k->start[b - 1] + k->count[b - 1];
    int *fill = calloc((size_t)nb + 1, sizeof(int));
    if (!fill) {
        free(bone_of);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    for (int i = 0; i < v->n_bone_keys; i++)
        if (bone_of[i] >= 0) k->idx[k->start[bone_of[i]] + fill[bone_of[i]]++] = i;
    frame_key *fk = malloc(((size_t)v->n_bone_keys + 1) * sizeof *fk);
    if (!fk) {
        free(fill);
        free(bone_of);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    for (int b = 0; b < nb; b++) { /* each bone's keys in frame order (a file's order within a frame) */
        int *ix = &k->idx[k->start[b]];
        for (int i = 0; i < k->count[b]; i++) fk[i] = (frame_key){v->bone_keys[ix[i]].frame, ix[i]};
        qsort(fk, (size_t)k->count[b], sizeof *fk, cmp_key);
        for (int i = 0; i < k->count[b]; i++) ix[i] = fk[i].idx;
    }
    free(fk);
    free(fill);
    free(bone_of);
    return KIRE_OK;
}

void kire_mmd_keys_free(bone_keys *k)
{
    free(k->start);
    free(k->count);
    free(k->idx);
}

/* Bone b's key values at time t (frames, may be fractional), MMD axes: pos, rot (w x y z). */
void kire_mmd_eval_bone(const kire_vmd *v, const bone_keys *k, int b, double t, float pos[3], float rot[4])
{
    int n = k->count[b];
    const int *ix = &k->idx[k->start[b]];
    pos[0] = pos[1] = pos[2] = 0;
    kire_quat_identity(rot);
    if (n == 0) return;
    int i = 0;
    while (i + 1 < n && v->bone_keys[ix[i + 1]].frame <= t) i++;
    const kire_vmd_bone_key *a = &v->bone_keys[ix[i]];
    float qa[4] = {a->rot[3], a->rot[0], a->rot[1], a->rot[2]};
    if (i + 1 >= n || t <= a->frame) {
        memcpy(pos, a->pos, 3 * sizeof(float));
        memcpy(rot, qa, sizeof qa);
        kire_quat_normalize(rot);
        return;
    }
    const kire_vmd_bone_key *c = &v->bone_keys[ix[i + 1]];
    double u = (t - a->frame) / ((double)c->frame - a->frame);
    for (int ch = 0; ch < 3; ch++) pos[ch] = (float)(a->pos[ch] + (c->pos[ch] - a->pos[ch]) * kire_vmd_bezier(c->interp, ch, u));
    float qc[4] = {c->rot[3], c->rot[0], c->rot[1], c->rot[2]};
    kire_quat_normalize(qa);
    kire_quat_normalize(qc);
    kire_quat_slerp(qa, qc, (float)kire_vmd_bezier(c->interp, 3, u), rot);
}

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
    bone_keys k = {0};
    kire_status st = kire_mmd_index_keys(model, v, &k, err);
    if (st) {
        free(G);
        free(D);
        free(L);
        free(done);
        return st;
    }
    for (int b = 0; b < nb; b++) kire_mmd_eval_bone(v, &k, b, frame, D[b], L[b]);
    kire_mmd_keys_free(&k);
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
