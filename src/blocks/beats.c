/*
 * beats.c — boundaries at the motion's own beats: local minima of a limb's
 * smoothed speed, kept by prominence and spaced in seconds, added to the
 * seed's stops and acute turns (kire_segment_limb).
 */
#include "kire/blocks.h"
#include "blocks_internal.h"
#include "path.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void kire_trajectory_speed(const float *x, int F, double dt, double sigma_s, double *v)
{
    if (F < 1) return;
    double sig = dt > 0 ? sigma_s / dt : 0; /* frames */
    int R = (int)ceil(3 * sig);
    if (R > F) R = F;
    double *raw = malloc((size_t)(F + R + 1) * sizeof(double)), *g = raw ? raw + F : NULL;
    for (int f = 0; f < F; f++) {
        int a = f > 0 ? f - 1 : f, b = f + 1 < F ? f + 1 : f;
        double d = 0;
        for (int c = 0; c < 3; c++) {
            double e = x[(size_t)b * 3 + c] - x[(size_t)a * 3 + c];
            d += e * e;
        }
        double s = b > a && dt > 0 ? sqrt(d) / ((b - a) * dt) : 0;
        if (raw) raw[f] = s;
        else v[f] = s; /* out of memory: unsmoothed */
    }
    if (!raw) return;
    for (int k = 0; k <= R; k++) g[k] = R > 0 ? exp(-0.5 * k * k / (sig * sig)) : 1;
    for (int f = 0; f < F; f++) {
        double s = 0, w = 0;
        int lo = f - R < 0 ? -f : -R, hi = f + R >= F ? F - 1 - f : R; /* truncated at the ends, renormalised */
        for (int k = lo; k <= hi; k++) {
            double gk = g[k < 0 ? -k : k];
            s += gk * raw[f + k];
            w += gk;
        }
        v[f] = s / w;
    }
    free(raw);
}

typedef struct beat_cand {
    int frame;
    double prominence;
} beat_cand;

static int by_prominence(const void *a, const void *b)
{
    double x = ((const beat_cand *)a)->prominence, y = ((const beat_cand *)b)->prominence;
    return x > y ? -1 : x < y;
}

static int cmp_int(const void *a, const void *b) { return *(const int *)a - *(const int *)b; }

/* The highest speed on one side of frame f before it falls below v[f]
 * (or the window ends), and whether such a lower point was reached. */
static double rise(const double *v, int F, int f, int dir, int window)
{
    double top = v[f];
    for (int k = 1; k <= window; k++) {
        int i = f + dir * k;
        if (i < 0 || i >= F || v[i] < v[f]) break;
        if (v[i] > top) top = v[i];
    }
    return top;
}

int kire_speed_beats(const double *v, int F, double dt, const kire_block_opts *o, const int *keep, int n_keep, int *beats)
{
    if (F < 3 || !(dt > 0)) return 0;
    int window = (int)ceil(2.0 / dt); /* prominence looks at most 2 s either side */
    beat_cand *c = malloc((size_t)F * sizeof *c);
    char *taken = calloc((size_t)F, 1);
    if (!c || !taken) {
        free(c);
        free(taken);
        return 0;
    }
    int n = 0;
    for (int f = 1; f + 1 < F; f++) {
        if (!(v[f] <= v[f - 1] && v[f] < v[f + 1])) continue; /* a minimum (the last frame of a flat bottom) */
        double l = rise(v, F, f, -1, window), r = rise(v, F, f, +1, window);
        double low = l < r ? l : r, prom = low - v[f];
        if (prom >= o->beat_prominence && prom >= o->beat_relative * low) c[n++] = (beat_cand){f, prom};
    }
    qsort(c, (size_t)n, sizeof *c, by_prominence);
    int gap = (int)lround(o->beat_min_s / dt);
    if (gap < 1) gap = 1;
    /* taken[f]: a kept boundary lies within gap frames of f. */
    for (int i = 0; i < n_keep; i++)
        for (int k = keep[i] - gap + 1; k < keep[i] + gap; k++)
            if (k >= 0 && k < F) taken[k] = 1;
    int nb = 0;
    for (int i = 0; i < n; i++) {
        int f = c[i].frame;
        if (taken[f]) continue;
        beats[nb++] = f;
        for (int k = f - gap + 1; k < f + gap; k++)
            if (k >= 0 && k < F) taken[k] = 1;
    }
    qsort(beats, (size_t)nb, sizeof *beats, cmp_int);
    free(c);
    free(taken);
    return nb;
}

/* Adds boundary control points at the frames beats[nb] (sorted; the
 * trajectory's own positions there), or marks the control points already
 * there, in one merge. b has room for them (kire_segment's capacity). */
static void insert_boundaries(kire_blocks *b, const float *x, const int *beats, int nb)
{
    int n = b->n_cp, total = n, i = n - 1, j = nb - 1;
    for (int k = 0, c = 0; k < nb; k++) { /* count the new frames */
        while (c < n && b->cp_frame[c] < beats[k]) c++;
        if (c >= n || b->cp_frame[c] != beats[k]) total++;
    }
    for (int o = total - 1; o >= 0; o--) { /* merge from the back, in place */
        if (j >= 0 && (i < 0 || beats[j] > b->cp_frame[i])) {
            b->cp_frame[o] = beats[j];
            memcpy(b->cp_pos[o], &x[(size_t)beats[j] * 3], 3 * sizeof(float));
            b->cp_boundary[o] = 1;
            j--;
        } else {
            int same = j >= 0 && beats[j] == b->cp_frame[i];
            b->cp_frame[o] = b->cp_frame[i];
            memmove(b->cp_pos[o], b->cp_pos[i], 3 * sizeof(float));
            b->cp_boundary[o] = (unsigned char)(b->cp_boundary[i] | same);
            if (same) j--;
            i--;
        }
    }
    b->n_cp = total;
}

/* Boundaries closer than gap frames are one change of motion seen twice (a
 * stop's end and a turn, a turn and a beat, a turnaround the seed took for a
 * stop): of each such run only the one at the lowest speed stays, or the
 * clip's first or last frame. Returns how many were dropped. */
static int merge_close(kire_blocks *b, const double *v, int F, int gap)
{
    int dropped = 0;
    for (int i = 0; i < b->n_cp;) {
        if (!b->cp_boundary[i]) {
            i++;
            continue;
        }
        int j = i, best = i; /* the run of boundaries i..j */
        for (int k = i + 1; k < b->n_cp; k++) {
            if (!b->cp_boundary[k]) continue;
            int a = b->cp_frame[j], c = b->cp_frame[k];
            if (c - a >= gap) break;
            j = k;
        }
        for (int k = i; k <= j; k++) {
            if (!b->cp_boundary[k]) continue;
            int f = b->cp_frame[k], fb = b->cp_frame[best];
            if (f == 0 || f == F - 1 || (fb != 0 && fb != F - 1 && v[f] < v[fb])) best = k;
        }
        for (int k = i; k <= j; k++)
            if (b->cp_boundary[k] && k != best) {
                b->cp_boundary[k] = 0;
                dropped++;
            }
        i = j + 1;
    }
    return dropped;
}

/* The seed's rules and the beats on a trajectory at its own rate. */
static kire_status segment_beats(const float *x, int F, double dt, double spacing_m, const kire_block_opts *o,
                                 kire_blocks *b, kire_error *err)
{
    int still = (int)lround(o->still_seconds / dt);
    if (still < 1) still = 1;
    kire_status st = kire_segment(x, F, spacing_m, still, o->acute_deg, b, err);
    if (st || F < 3) return st;
    double *v = malloc((size_t)F * sizeof(double));
    int *keep = malloc((size_t)b->n_cp * sizeof(int)), *beats = malloc((size_t)F * sizeof(int));
    char *in_stop = calloc((size_t)F, 1);
    if (!v || !keep || !beats || !in_stop) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory segmenting");
        goto done;
    }
    kire_trajectory_speed(x, F, dt, o->beat_smooth_s, v);
    /* Stops (a block of two control points held for the still time) already cut
     * the motion; the seed ends a stop where the limb has left it by the sample
     * spacing, but the next movement began earlier, at the stop's last speed
     * minimum: its end boundary moves back there. */
    for (int k = 0; k < b->n_blocks; k++) {
        int i0 = b->block_first[k], i1 = b->block_last[k];
        int s0 = b->cp_frame[i0], s1 = b->cp_frame[i1];
        if (i1 - i0 != 1 || s1 - s0 < still) continue;
        if (k + 1 < b->n_blocks && s1 < F - 1) {
            int m = s1;
            while (m > s0 + 1 && !(v[m] <= v[m - 1] && v[m] < v[m + 1])) m--;
            if (m > s0 + 1 && m < s1) {
                b->cp_frame[i1] = m;
                memcpy(b->cp_pos[i1], &x[(size_t)m * 3], 3 * sizeof(float));
                s1 = m;
            }
        }
        for (int f = s0; f <= s1; f++) in_stop[f] = 1;
    }
    int n_keep = 0;
    for (int i = 0; i < b->n_cp; i++)
        if (b->cp_boundary[i]) keep[n_keep++] = b->cp_frame[i];
    int nb = kire_speed_beats(v, F, dt, o, keep, n_keep, beats);
    int added = 0;
    for (int i = 0; i < nb; i++)
        if (!in_stop[beats[i]]) beats[added++] = beats[i];
    insert_boundaries(b, x, beats, added); /* within kire_segment's 2F + 2 control points */
    added += merge_close(b, v, F, (int)lround(0.5 * o->beat_min_s / dt));
    if (added) st = kire_blocks_index(b, err);
done:
    free(v);
    free(keep);
    free(beats);
    free(in_stop);
    if (st) kire_blocks_free(b);
    return st;
}

/* Inner boundaries found on the canonical timeline, moved to the input's own
 * speed minimum within r frames (and between their neighbours): the 60 fps
 * minimum is a frame or two off at 120 fps, and a snapped block starts at
 * its fastest, so its first frame must be the motion's own slowest. */
static void snap_to_minima(kire_blocks *b, const float *x, int F, double dt, double sigma_s, int r)
{
    double *v = malloc((size_t)F * sizeof(double));
    if (!v) return; /* the boundaries stay where they are */
    kire_trajectory_speed(x, F, dt, sigma_s, v);
    for (int i = 1; i + 1 < b->n_cp; i++) {
        if (!b->cp_boundary[i]) continue;
        int f = b->cp_frame[i], lo = f - r, hi = f + r, m = f;
        if (lo <= b->cp_frame[i - 1]) lo = b->cp_frame[i - 1] + 1;
        if (hi >= b->cp_frame[i + 1]) hi = b->cp_frame[i + 1] - 1;
        for (int k = lo; k <= hi; k++)
            if (v[k] < v[m]) m = k;
        b->cp_frame[i] = m;
        memcpy(b->cp_pos[i], &x[(size_t)m * 3], 3 * sizeof(float));
    }
    free(v);
}

/* The canonical timeline beats are found on: the seed's sample rules count
 * frames, so the same motion at 24 and 120 fps would be cut differently; on
 * the path (kire_trajectory_at) resampled at this rate they see the same
 * samples, and the boundaries map back to the nearest input frame. */
#define KIRE_SEGMENT_FPS 60.0

kire_status kire_segment_limb(const float *x, int F, double dt, double spacing_m, const kire_block_opts *o,
                              kire_blocks *b, kire_error *err)
{
    memset(b, 0, sizeof *b);
    if (!(dt > 0)) return kire_error_set(err, KIRE_ERR_ARG, "segmenting needs a positive frame time");
    if (o->segmentation == KIRE_SEG_SEED) {
        int still = (int)lround(o->still_seconds / dt);
        return kire_segment(x, F, spacing_m, still < 1 ? 1 : still, o->acute_deg, b, err);
    }
    double rate = KIRE_SEGMENT_FPS * dt; /* canonical frames per input frame */
    if (F < 3 || fabs(rate - 1) < 1e-6) return segment_beats(x, F, dt, spacing_m, o, b, err);
    double nc_d = floor((F - 1) * rate + 1e-6) + 1;
    if (nc_d > 4e8) return kire_error_set(err, KIRE_ERR_ARG, "the motion is too long to segment");
    int Nc = (int)nc_d;
    float *xc = malloc((size_t)Nc * 3 * sizeof(float));
    if (!xc) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory segmenting");
    for (int k = 0; k < Nc; k++) {
        double p[3];
        kire_path_at(x, F, k / rate, p);
        for (int c = 0; c < 3; c++) xc[(size_t)k * 3 + c] = (float)p[c];
    }
    kire_blocks bc;
    kire_status st = segment_beats(xc, Nc, 1.0 / KIRE_SEGMENT_FPS, spacing_m, o, &bc, err);
    free(xc);
    if (st) return st;
    /* Back to input frames: control points at the nearest frame, merged where two meet. */
    b->cp_frame = malloc((size_t)(bc.n_cp + 2) * sizeof *b->cp_frame);
    b->cp_pos = malloc((size_t)(bc.n_cp + 2) * sizeof *b->cp_pos);
    b->cp_boundary = calloc((size_t)bc.n_cp + 2, 1);
    if (!b->cp_frame || !b->cp_pos || !b->cp_boundary) {
        kire_blocks_free(&bc);
        kire_blocks_free(b);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory segmenting");
    }
    int n = 0;
    for (int i = 0; i < bc.n_cp; i++) {
        long f = lround(bc.cp_frame[i] / rate);
        if (f > F - 1) f = F - 1;
        if (i == bc.n_cp - 1) f = F - 1; /* the end closes the last block */
        if (n > 0 && b->cp_frame[n - 1] >= f) {
            b->cp_boundary[n - 1] |= bc.cp_boundary[i];
            continue;
        }
        b->cp_frame[n] = (int)f;
        memcpy(b->cp_pos[n], &x[(size_t)f * 3], 3 * sizeof(float));
        b->cp_boundary[n] = bc.cp_boundary[i];
        n++;
    }
    b->cp_boundary[0] = b->cp_boundary[n - 1] = 1;
    b->n_cp = n;
    kire_blocks_free(&bc);
    snap_to_minima(b, x, F, dt, o->beat_smooth_s, (int)ceil(1 / rate));
    st = kire_blocks_index(b, err);
    if (st) kire_blocks_free(b);
    return st;
}
