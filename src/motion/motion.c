/* motion.c — skeleton and motion storage, copying, forward kinematics. */
#include "kire/motion.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

kire_status kire_skeleton_alloc(kire_skeleton *s, int n, kire_error *err)
{
    memset(s, 0, sizeof *s);
    if (n <= 0 || n > 4096) return kire_error_set(err, KIRE_ERR_ARG, "skeleton with %d joints (1..4096)", n);
    s->n_joints = n;
    s->name = calloc((size_t)n, sizeof *s->name);
    s->parent = calloc((size_t)n, sizeof *s->parent);
    s->offset = calloc((size_t)n, sizeof *s->offset);
    s->has_end = calloc((size_t)n, sizeof *s->has_end);
    s->end_offset = calloc((size_t)n, sizeof *s->end_offset);
    s->n_channels = calloc((size_t)n, sizeof *s->n_channels);
    s->channel = calloc((size_t)n, sizeof *s->channel);
    if (!s->name || !s->parent || !s->offset || !s->has_end || !s->end_offset || !s->n_channels || !s->channel) {
        kire_skeleton_free(s);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for a skeleton");
    }
    return KIRE_OK;
}

void kire_skeleton_free(kire_skeleton *s)
{
    if (!s) return;
    free(s->name);
    free(s->parent);
    free(s->offset);
    free(s->has_end);
    free(s->end_offset);
    free(s->n_channels);
    free(s->channel);
    memset(s, 0, sizeof *s);
}

kire_status kire_skeleton_copy(kire_skeleton *d, const kire_skeleton *s, kire_error *err)
{
    kire_status st = kire_skeleton_alloc(d, s->n_joints, err);
    if (st) return st;
    size_t n = (size_t)s->n_joints;
    memcpy(d->name, s->name, n * sizeof *s->name);
    memcpy(d->parent, s->parent, n * sizeof *s->parent);
    memcpy(d->offset, s->offset, n * sizeof *s->offset);
    memcpy(d->has_end, s->has_end, n * sizeof *s->has_end);
    memcpy(d->end_offset, s->end_offset, n * sizeof *s->end_offset);
    memcpy(d->n_channels, s->n_channels, n * sizeof *s->n_channels);
    memcpy(d->channel, s->channel, n * sizeof *s->channel);
    return KIRE_OK;
}

int kire_skeleton_find(const kire_skeleton *s, const char *name)
{
    for (int j = 0; j < s->n_joints; j++)
        if (strcmp(s->name[j], name) == 0) return j;
    return -1;
}

kire_status kire_motion_alloc(kire_motion *m, const kire_skeleton *skel, int n_frames, double frame_time,
                              kire_error *err)
{
    memset(m, 0, sizeof *m);
    if (n_frames < 0 || n_frames > 50000000) return kire_error_set(err, KIRE_ERR_ARG, "bad frame count %d", n_frames);
    kire_status st = kire_skeleton_copy(&m->skel, skel, err);
    if (st) return st;
    int J = skel->n_joints;
    size_t nf = (size_t)(n_frames ? n_frames : 1);
    m->local_pos = malloc(nf * (size_t)J * 3 * sizeof(float));
    m->local_rot = malloc(nf * (size_t)J * 4 * sizeof(float));
    if (!m->local_pos || !m->local_rot) {
        kire_motion_free(m);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for %d frames of motion", n_frames);
    }
    m->n_frames = n_frames;
    m->frame_time = frame_time;
    m->file_unit = 1.0;
    for (int f = 0; f < n_frames; f++)
        for (int j = 0; j < J; j++) {
            memcpy(&m->local_pos[((size_t)f * J + j) * 3], skel->offset[j], 3 * sizeof(float));
            kire_quat_identity(&m->local_rot[((size_t)f * J + j) * 4]);
        }
    return KIRE_OK;
}

void kire_motion_free(kire_motion *m)
{
    if (!m) return;
    kire_skeleton_free(&m->skel);
    free(m->local_pos);
    free(m->local_rot);
    memset(m, 0, sizeof *m);
}

kire_status kire_motion_copy(kire_motion *d, const kire_motion *s, kire_error *err)
{
    kire_status st = kire_motion_alloc(d, &s->skel, s->n_frames, s->frame_time, err);
    if (st) return st;
    size_t n = (size_t)s->n_frames * (size_t)s->skel.n_joints;
    memcpy(d->local_pos, s->local_pos, n * 3 * sizeof(float));
    memcpy(d->local_rot, s->local_rot, n * 4 * sizeof(float));
    d->file_unit = s->file_unit;
    return KIRE_OK;
}

kire_status kire_motion_fk(const kire_motion *m, float *wp, float *wr_out)
{
    const int J = m->skel.n_joints, F = m->n_frames;
    float *wr = wr_out ? wr_out : malloc((size_t)(F ? F : 1) * (size_t)J * 4 * sizeof(float));
    if (!wr) return KIRE_ERR_NOMEM;
    /* Joint loop outside, frame loop inside: parents are finished before children. */
    for (int j = 0; j < J; j++) {
        int p = m->skel.parent[j];
        for (int f = 0; f < F; f++) {
            size_t i = (size_t)f * J + j;
            const float *lp = &m->local_pos[i * 3], *lr = &m->local_rot[i * 4];
            if (p < 0) {
                memcpy(&wp[i * 3], lp, 3 * sizeof(float));
                memcpy(&wr[i * 4], lr, 4 * sizeof(float));
            } else {
                size_t ip = (size_t)f * J + p;
                float v[3];
                kire_quat_rotate(&wr[ip * 4], lp, v);
                wp[i * 3] = wp[ip * 3] + v[0];
                wp[i * 3 + 1] = wp[ip * 3 + 1] + v[1];
                wp[i * 3 + 2] = wp[ip * 3 + 2] + v[2];
                kire_quat_mul(&wr[ip * 4], lr, &wr[i * 4]);
            }
        }
    }
    if (!wr_out) free(wr);
    return KIRE_OK;
}

void kire_motion_fk_ends(const kire_motion *m, const float *wp, const float *wr, float *ep)
{
    const int J = m->skel.n_joints, F = m->n_frames;
    for (int j = 0; j < J; j++)
        for (int f = 0; f < F; f++) {
            size_t i = (size_t)f * J + j;
            if (!m->skel.has_end[j]) {
                ep[i * 3] = ep[i * 3 + 1] = ep[i * 3 + 2] = 0;
                continue;
            }
            float v[3];
            kire_quat_rotate(&wr[i * 4], m->skel.end_offset[j], v);
            for (int c = 0; c < 3; c++) ep[i * 3 + c] = wp[i * 3 + c] + v[c];
        }
}

kire_status kire_motion_resample(const kire_motion *in, double fps, kire_motion *out, kire_error *err)
{
    memset(out, 0, sizeof *out);
    if (!(fps >= 1 && fps <= 1000)) return kire_error_set(err, KIRE_ERR_ARG, "frame rate must be between 1 and 1000 fps");
    if (in->n_frames < 1) return kire_error_set(err, KIRE_ERR_ARG, "the motion has no frames");
    const int J = in->skel.n_joints, F = in->n_frames;
    double duration = (F - 1) * in->frame_time;
    double nf = duration * fps;
    int n = (int)floor(nf + 0.01 + 1e-5 * nf) + 1; /* BVH frame times are rounded to 1e-6 s */
    kire_status st = kire_motion_alloc(out, &in->skel, n, 1.0 / fps, err);
    if (st) return st;
    out->file_unit = in->file_unit;
    for (int k = 0; k < n; k++) {
        double t = in->frame_time > 0 ? k / fps / in->frame_time : 0; /* in input frames */
        int f0 = (int)floor(t);
        if (f0 > F - 1) f0 = F - 1;
        int f1 = f0 + 1 < F ? f0 + 1 : f0;
        float a = (float)(t - f0);
        if (a < 0) a = 0;
        if (a > 1) a = 1;
        for (int j = 0; j < J; j++) {
            size_t i0 = (size_t)f0 * J + j, i1 = (size_t)f1 * J + j, io = (size_t)k * J + j;
            for (int c = 0; c < 3; c++)
                out->local_pos[io * 3 + c] = in->local_pos[i0 * 3 + c] + a * (in->local_pos[i1 * 3 + c] - in->local_pos[i0 * 3 + c]);
            if (a <= 0 || f1 == f0) memcpy(&out->local_rot[io * 4], &in->local_rot[i0 * 4], 4 * sizeof(float));
            else kire_quat_slerp(&in->local_rot[i0 * 4], &in->local_rot[i1 * 4], a, &out->local_rot[io * 4]);
        }
    }
    return KIRE_OK;
}
