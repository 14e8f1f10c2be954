/*
 * segment.c — motion blocks from an effector trajectory (seed 3.1) and
 * their reconstruction (seed step 4).
 */
#include "kire/blocks.h"
#include "blocks_internal.h"
#include "path.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void kire_block_opts_default(kire_block_opts *o)
{
    o->spacing = 0.05;
    o->still_seconds = 0.15;
    o->acute_deg = 90;
    o->segmentation = KIRE_SEG_BEATS;
    o->beat_smooth_s = 0.05;
    o->beat_min_s = 0.2;
    o->beat_prominence = 0.1;
    o->beat_relative = 0.25;
}

void kire_blocks_free(kire_blocks *b)
{
    if (!b) return;
    free(b->cp_frame);
    free(b->cp_pos);
    free(b->cp_boundary);
    free(b->block_first);
    free(b->block_last);
    memset(b, 0, sizeof *b);
}

static double dist3(const float *a, const float *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

kire_status kire_blocks_index(kire_blocks *b, kire_error *err)
{
    int nb = 0;
    for (int i = 0; i < b->n_cp; i++) nb += b->cp_boundary[i];
    nb = nb > 1 ? nb - 1 : 1;
    int *first = malloc((size_t)nb * sizeof(int)), *last = malloc((size_t)nb * sizeof(int));
    if (!first || !last) {
        free(first);
        free(last);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory segmenting");
    }
    free(b->block_first);
    free(b->block_last);
    b->block_first = first;
    b->block_last = last;
    b->n_blocks = 0;
    for (int i = 1, prev = 0; i < b->n_cp; i++)
        if (b->cp_boundary[i]) {
            first[b->n_blocks] = prev;
            last[b->n_blocks] = i;
            b->n_blocks++;
            prev = i;
        }
    if (b->n_blocks == 0) { /* a single-frame trajectory */
        first[0] = last[0] = 0;
        b->n_blocks = 1;
    }
    return KIRE_OK;
}

kire_status kire_segment(const float *x, int F, double spacing, int still, double acute_deg, kire_blocks *b,
                         kire_error *err)
{
    memset(b, 0, sizeof *b);
    if (F < 1) return kire_error_set(err, KIRE_ERR_ARG, "cannot segment an empty trajectory");
    if (!(spacing > 0)) return kire_error_set(err, KIRE_ERR_ARG, "minimum sample spacing must be positive");
    if (still < 1) still = 1;
    /* At most one sample per frame plus one extra boundary per stop. */
    size_t cap = (size_t)F * 2 + 2;
    b->cp_frame = malloc(cap * sizeof *b->cp_frame);
    b->cp_pos = malloc(cap * sizeof *b->cp_pos);
    b->cp_boundary = calloc(cap, 1);
    if (!b->cp_frame || !b->cp_pos || !b->cp_boundary) {
        kire_blocks_free(b);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory segmenting");
    }
    /* stop_end[i]: control point i is the extra boundary at the end of a stop
     * (frame f-1), not a sample. */
    unsigned char *stop_end = calloc(cap, 1);
    if (!stop_end) {
        kire_blocks_free(b);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory segmenting");
    }
    int n = 0;
#define ADD(f, bnd)                                                  \
    do {                                                             \
        b->cp_frame[n] = (f);                                        \
        memcpy(b->cp_pos[n], &x[(size_t)(f) * 3], 3 * sizeof(float)); \
        b->cp_boundary[n] = (unsigned char)(bnd);                    \
        n++;                                                         \
    } while (0)
    ADD(0, 1); /* 1. frame 0 is a boundary */
    int last = 0;
    for (int f = 1; f < F; f++) {
        if (dist3(&x[(size_t)f * 3], &x[(size_t)last * 3]) <= spacing) continue;
        if (f - last >= still) {
            /* 2(b). it stood still: the previous sample and frame f-1 are boundaries */
            b->cp_boundary[n - 1] = 1;
            if (f - 1 > last) {
                stop_end[n] = 1;
                ADD(f - 1, 1);
            }
        }
        ADD(f, 0); /* 2(a). a sample */
        last = f;
    }
    if (b->cp_frame[n - 1] != F - 1) ADD(F - 1, 1);
    b->cp_boundary[n - 1] = 1; /* the end closes the last block */
#undef ADD
    /* 2(c). a sample whose angle with its neighbouring samples is acute (the
     * extra boundary that ends a stop lies within the spacing of the stop's
     * sample: the neighbour before it is that sample). */
    double cos_acute = cos(acute_deg * M_PI / 180.0);
    unsigned char *turn = calloc((size_t)n, 1);
    if (!turn) {
        free(stop_end);
        kire_blocks_free(b);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory segmenting");
    }
    for (int i = 1; i + 1 < n; i++) {
        if (b->cp_boundary[i]) continue;
        int ia = stop_end[i - 1] && i >= 2 ? i - 2 : i - 1;
        const float *p = b->cp_pos[i], *a = b->cp_pos[ia], *c = b->cp_pos[i + 1];
        double u[3] = {a[0] - p[0], a[1] - p[1], a[2] - p[2]}, v[3] = {c[0] - p[0], c[1] - p[1], c[2] - p[2]};
        double nu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]), nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (nu < 1e-12 || nv < 1e-12) continue;
        double cosang = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (nu * nv);
        if (cosang > cos_acute) turn[i] = 1; /* angle < acute_deg */
    }
    for (int i = 0; i < n; i++)
        if (turn[i]) b->cp_boundary[i] = 1;
    free(turn);
    free(stop_end);
    b->n_cp = n;
    /* 3. blocks from boundary to boundary */
    kire_status st = kire_blocks_index(b, err);
    if (st) kire_blocks_free(b);
    return st;
}

void kire_limb_trajectory(const kire_motion *m, const float *wp, const kire_limb *l, int is_hand, float *traj)
{
    const int J = m->skel.n_joints;
    for (int f = 0; f < m->n_frames; f++) {
        const float *e = &wp[((size_t)f * J + l->end) * 3], *r = &wp[((size_t)f * J + l->root) * 3];
        for (int c = 0; c < 3; c++) traj[(size_t)f * 3 + c] = is_hand ? e[c] - r[c] : e[c];
    }
}

void kire_blocks_reconstruct(const kire_blocks *b, int F, float *out)
{
    for (int k = 0; k < b->n_blocks; k++) {
        int i0 = b->block_first[k], i1 = b->block_last[k];
        for (int i = i0; i < i1 || (i == i0 && i0 == i1); i++) {
            int ia = i, ib = i < i1 ? i + 1 : i;
            double ta = b->cp_frame[ia], tb = b->cp_frame[ib];
            /* Catmull-Rom tangents in time, one-sided at the block's ends. */
            double ma[3], mb[3];
            for (int c = 0; c < 3; c++) {
                int pa = ia > i0 ? ia - 1 : ia, na = ia + 1 <= i1 ? ia + 1 : ia;
                int pb = ib > i0 ? ib - 1 : ib, nb = ib + 1 <= i1 ? ib + 1 : ib;
                double dta = b->cp_frame[na] - b->cp_frame[pa], dtb = b->cp_frame[nb] - b->cp_frame[pb];
                ma[c] = dta > 0 ? (b->cp_pos[na][c] - b->cp_pos[pa][c]) / dta : 0;
                mb[c] = dtb > 0 ? (b->cp_pos[nb][c] - b->cp_pos[pb][c]) / dtb : 0;
            }
            int f0 = (int)ta, f1 = (int)tb;
            for (int f = f0; f <= f1; f++) {
                if (f < 0 || f >= F) continue;
                double h = tb - ta, s = h > 0 ? (f - ta) / h : 0;
                double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s, h01 = -2 * s * s * s + 3 * s * s,
                       h11 = s * s * s - s * s;
                for (int c = 0; c < 3; c++)
                    out[(size_t)f * 3 + c] =
                        (float)(h00 * b->cp_pos[ia][c] + h10 * h * ma[c] + h01 * b->cp_pos[ib][c] + h11 * h * mb[c]);
            }
            if (i0 == i1) break;
        }
    }
}

void kire_trajectory_at(const float *x, int F, double t, double out[3]) { kire_path_at(x, F, t, out); }
