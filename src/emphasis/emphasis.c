/*
 * emphasis.c — re-timing motion blocks toward their start (seed 3.2) with
 * the path kept exact and the limb following by two-bone IK; holds, the
 * Cartoon Animation Filter and stepped output on top.
 */
#include "kire/emphasis.h"
#include "../blocks/path.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

const char *const kire_emphasis_preset_names[] = {"none", "subtle", "default", "anime", "snappy", "cartoon", NULL};

void kire_emphasis_opts_default(kire_emphasis_opts *o)
{
    memset(o, 0, sizeof *o);
    o->strength = 1.0;
    kire_block_opts_default(&o->blocks);
    o->limb_mask = 0xF;
    o->cartoon_sigma = 0.05;
    o->step = 1;
    o->ceiling = 2.0;
    o->hand_max_mps = 12.0;
    o->foot_max_mps = 16.0;
    o->penetration = 1;
    kire_collision_opts_default(&o->body);
    kire_penetration_opts_default(&o->pen);
}

kire_status kire_emphasis_preset(const char *name, kire_emphasis_opts *o, kire_error *err)
{
    kire_emphasis_opts_default(o);
    if (!strcasecmp(name, "none")) {
        o->strength = 0;
    } else if (!strcasecmp(name, "subtle")) {
        o->strength = 0.5;
    } else if (!strcasecmp(name, "default")) {
        /* strength 1 */
    } else if (!strcasecmp(name, "anime")) {
        o->strength = 1.3;
        o->hold = 0.3;
        o->cartoon = 0.6;
    } else if (!strcasecmp(name, "snappy")) {
        o->strength = 1.8;
        o->hold = 0.2;
        o->step = 2;
    } else if (!strcasecmp(name, "cartoon")) {
        o->strength = 1.0;
        o->cartoon = 1.5;
        o->hold = 0.4;
    } else {
        return kire_error_set(err, KIRE_ERR_ARG,
                              "unknown preset '%s' (use none, subtle, default, anime, snappy or cartoon)", name);
    }
    return KIRE_OK;
}

void kire_emphasis_report_free(kire_emphasis_report *rep)
{
    if (!rep) return;
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        kire_blocks_free(&rep->limb[l].blocks);
        free(rep->limb[l].cp_new_frame);
        free(rep->limb[l].warp);
    }
    kire_motion_free(&rep->base);
    kire_penetration_report_free(&rep->penetration);
    memset(rep, 0, sizeof *rep);
}

/* ---- monotone cubic interpolation (Fritsch-Carlson) ---- */
static void pchip_slopes(const double *x, const double *y, int n, double *m)
{
    if (n < 2) {
        if (n == 1) m[0] = 0;
        return;
    }
    for (int k = 0; k < n; k++) {
        double dl = k > 0 ? (y[k] - y[k - 1]) / (x[k] - x[k - 1]) : 0;
        double dr = k + 1 < n ? (y[k + 1] - y[k]) / (x[k + 1] - x[k]) : 0;
        if (k == 0) m[k] = dr;
        else if (k == n - 1) m[k] = dl;
        else if (dl * dr <= 0) m[k] = 0;
        else {
            double wl = 2 * (x[k + 1] - x[k]) + (x[k] - x[k - 1]), wr = (x[k + 1] - x[k]) + 2 * (x[k] - x[k - 1]);
            m[k] = (wl + wr) / (wl / dl + wr / dr);
        }
    }
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* ---- quaternion helpers ---- */
static void qslerp_frames(const float *a, const float *b, float t, float *o)
{
    if (t <= 0) {
        memcpy(o, a, 4 * sizeof(float));
        return;
    }
    if (t >= 1) {
        memcpy(o, b, 4 * sizeof(float));
        return;
    }
    kire_quat_slerp(a, b, t, o);
}

static double bone_len(const float *v) { return sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]); }

/* ---- holds: stretch the stops of the hands in time (whole body) ---- */
static kire_status apply_holds(const kire_motion *in, const kire_limb *limbs, const kire_emphasis_opts *o,
                               kire_motion *out, kire_error *err)
{
    const int J = in->skel.n_joints, F = in->n_frames;
    float *wp = malloc((size_t)F * J * 3 * sizeof(float)), *traj = malloc((size_t)F * 3 * sizeof(float));
    double *rate = malloc((size_t)(F > 1 ? F : 2) * sizeof(double)); /* output frames per input frame, per interval */
    if (!wp || !traj || !rate || kire_motion_fk(in, wp, NULL)) {
        free(wp);
        free(traj);
        free(rate);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    for (int f = 0; f < F; f++) rate[f] = 1.0;
    int still = (int)lround(o->blocks.still_seconds / in->frame_time);
    if (still < 1) still = 1;
    for (int l = 0; l < 2; l++) { /* the hands' stops */
        if (limbs[l].root < 0) continue;
        const kire_skeleton *s = &in->skel;
        double len = sqrt(s->offset[limbs[l].mid][0] * s->offset[limbs[l].mid][0] + s->offset[limbs[l].mid][1] * s->offset[limbs[l].mid][1] +
                          s->offset[limbs[l].mid][2] * s->offset[limbs[l].mid][2]) +
                     sqrt(s->offset[limbs[l].end][0] * s->offset[limbs[l].end][0] + s->offset[limbs[l].end][1] * s->offset[limbs[l].end][1] +
                          s->offset[limbs[l].end][2] * s->offset[limbs[l].end][2]);
        kire_limb_trajectory(in, wp, &limbs[l], 1, traj);
        kire_blocks b;
        kire_status st = kire_segment(traj, F, o->blocks.spacing * len, still, o->blocks.acute_deg, &b, err);
        if (st) {
            free(wp);
            free(traj);
            free(rate);
            return st;
        }
        for (int k = 0; k < b.n_blocks; k++) {
            int i0 = b.block_first[k], i1 = b.block_last[k];
            int t0 = b.cp_frame[i0], t1 = b.cp_frame[i1];
            if (i1 - i0 == 1 && t1 - t0 >= still)
                for (int f = t0; f < t1; f++) rate[f] = 1.0 + o->hold;
        }
        kire_blocks_free(&b);
    }
    double total = 0;
    for (int f = 0; f + 1 < F; f++) total += rate[f];
    int n_out = (int)lround(total) + 1;
    kire_status st = kire_motion_alloc(out, &in->skel, n_out, in->frame_time, err);
    if (!st) {
        out->file_unit = in->file_unit;
        int f = 0;
        double acc = 0; /* output time at the start of input interval f */
        for (int k = 0; k < n_out; k++) {
            while (f + 1 < F - 1 && acc + rate[f] <= k) {
                acc += rate[f];
                f++;
            }
            double a = F > 1 ? (k - acc) / rate[f] : 0;
            a = a < 0 ? 0 : (a > 1 ? 1 : a);
            int f1 = f + 1 < F ? f + 1 : f;
            for (int j = 0; j < J; j++) {
                size_t i0 = (size_t)f * J + j, i1 = (size_t)f1 * J + j, io = (size_t)k * J + j;
                for (int c = 0; c < 3; c++)
                    out->local_pos[io * 3 + c] = (float)(in->local_pos[i0 * 3 + c] + a * (in->local_pos[i1 * 3 + c] - in->local_pos[i0 * 3 + c]));
                qslerp_frames(&in->local_rot[i0 * 4], &in->local_rot[i1 * 4], (float)a, &out->local_rot[io * 4]);
            }
        }
    }
    free(wp);
    free(traj);
    free(rate);
    return st;
}

/* ---- the Cartoon Animation Filter on a trajectory ---- */
static void cartoon_filter(float *x, int F, double amount, double sigma_frames, double *tmp)
{
    if (amount <= 0 || sigma_frames <= 0 || F < 3) return;
    int R = (int)ceil(3 * sigma_frames);
    /* Gaussian smoothing (edges clamped), then the second difference scaled by sigma^2. */
    for (int c = 0; c < 3; c++) {
        for (int f = 0; f < F; f++) {
            double s = 0, w = 0;
            for (int k = -R; k <= R; k++) {
                int i = f + k;
                i = i < 0 ? 0 : (i >= F ? F - 1 : i);
                double g = exp(-0.5 * k * k / (sigma_frames * sigma_frames));
                s += g * x[(size_t)i * 3 + c];
                w += g;
            }
            tmp[f] = s / w;
        }
        for (int f = 1; f + 1 < F; f++) {
            double lap = tmp[f - 1] - 2 * tmp[f] + tmp[f + 1];
            x[(size_t)f * 3 + c] = (float)(x[(size_t)f * 3 + c] - amount * sigma_frames * sigma_frames * lap);
        }
    }
}


/* Two-bone IK for one limb at frame k (kire_motion_two_bone_ik). */
static void solve_limb(kire_motion *out, const float *base_wr, const float *base_wp, const kire_limb *L, int k,
                       const float *lr, const float *lm, const float *le, const float *foot_world, const double T[3],
                       const double hint[3])
{
    kire_motion_two_bone_ik(out, base_wr, base_wp, L->root, L->mid, L->end, k, lr, lm, le, foot_world, T, hint);
}

/* ---- re-timing one limb ---- */

/* Per-limb working arrays, [F][3] each. */
typedef struct limb_work {
    float *src;      /* the trajectory: hand relative to the shoulder, foot in the world */
    float *hint;     /* the elbow / knee relative to the limb's root */
    float *tgt;      /* re-timed trajectory */
    float *tgt_hint; /* re-timed elbow / knee hint */
    float *desired;  /* [F] the warp before the ceiling */
    double *speed;   /* [F] the trajectory's speed, smoothed 0.05 s (m/s) */
    float *root;     /* feet: [F][3] the hip in the world, NULL for hands */
    double *reach;   /* feet: [F] how far the foot may be from the hip (m) */
    double *arc;     /* [9 F + 16] a block's arc-length table and steps */
} limb_work;

/* The time map's exponent for frames T0..T1: the seed's p_base, or more where
 * that would leave the block's own speed peak later than peak_to of the block
 * (the snap is seen per movement: a punch that peaks late still peaks early). */
static double block_exponent(const double *speed, int T0, int T1, double p_base, double peak_to)
{
    int pk = T0;
    for (int f = T0; f <= T1; f++)
        if (speed[f] > speed[pk]) pk = f;
    double u = (double)(pk - T0) / (T1 - T0), p = p_base;
    if (u > peak_to && u < 1) p = fmax(p, log(1 - u) / log(1 - peak_to));
    return fmin(p, 8.0);
}

/* Whether the warp at alpha keeps frames T0..T1 at or under cap (m/s) and, for
 * feet, each frame within reach of the (unchanged) hip or no farther than the
 * input foot was. Stops at the first frame that does not. */
static int retime_fits(const limb_work *w, int F, const float *d, int T0, int T1, double alpha, double dt, double cap)
{
    double prev[3], cur[3], cap_step = cap * dt;
    kire_path_at(w->src, F, T0 + alpha * (d[T0] - T0), prev);
    for (int f = T0 + 1; f <= T1; f++) {
        kire_path_at(w->src, F, f + alpha * (d[f] - f), cur);
        double e[3] = {cur[0] - prev[0], cur[1] - prev[1], cur[2] - prev[2]};
        if (e[0] * e[0] + e[1] * e[1] + e[2] * e[2] > cap_step * cap_step) return 0;
        if (w->root) {
            const float *A = &w->root[(size_t)f * 3], *X = &w->src[(size_t)f * 3];
            double r2 = (cur[0] - A[0]) * (cur[0] - A[0]) + (cur[1] - A[1]) * (cur[1] - A[1]) + (cur[2] - A[2]) * (cur[2] - A[2]);
            double r02 = (X[0] - A[0]) * (X[0] - A[0]) + (X[1] - A[1]) * (X[1] - A[1]) + (X[2] - A[2]) * (X[2] - A[2]);
            if (r2 > w->reach[f] * w->reach[f] && r2 > r02) return 0;
        }
        memcpy(prev, cur, sizeof prev);
    }
    return 1;
}

/* The warp of frames T0..T1 through the n control-point times ys moved to
 * v = T0 + D (1 - (1 - u)^(1/p)), monotone cubic between them: w->desired. */
static void block_warp(const limb_work *w, const double *ys, int n, int T0, int T1, double p, double *xs, double *ms)
{
    double D = T1 - T0;
    for (int i = 0; i < n; i++) xs[i] = T0 + D * (1 - pow(1 - (ys[i] - T0) / D, 1 / p));
    pchip_slopes(xs, ys, n, ms);
    w->desired[T0] = (float)T0;
    w->desired[T1] = (float)T1;
    for (int f = T0 + 1, k = 0; f < T1; f++) { /* frames in order: walk the intervals */
        while (k + 2 < n && xs[k + 1] <= f) k++;
        double h = xs[k + 1] - xs[k], t = h > 0 ? (f - xs[k]) / h : 0, t2 = t * t, t3 = t2 * t;
        w->desired[f] = (float)((2 * t3 - 3 * t2 + 1) * ys[k] + (t3 - 2 * t2 + t) * h * ms[k] + (-2 * t3 + 3 * t2) * ys[k + 1] +
                                (t3 - t2) * h * ms[k + 1]);
    }
}

/* Arc length at t frames into a block from its table S[K] at 1/sub frame. */
static double arc_at(const double *S, int K, int sub, double t)
{
    double x = t * sub;
    int k = (int)x;
    k = k < 0 ? 0 : (k > K - 2 ? K - 2 : k);
    return S[k] + (x - k) * (S[k + 1] - S[k]);
}

/* The ceiling's step for output frame f of D: cap_step at the block's start,
 * falling by a quarter to its end, so a capped move still peaks first. */
static double cap_at(double cap_step, int f, int D) { return cap_step * (1 - 0.25 * f / D); }

/* The ceiling, keeping the snap: where the warp w->desired would move the limb
 * farther than the cap (cap_at, m) in one output frame, those frames move
 * exactly that far and the arc they lose goes, in proportion, to the frames
 * under it (the largest such scale, found by bisection): the move starts as
 * fast as allowed and eases for longer, instead of being slowed down as a
 * whole. Works on the path's arc length (arc_table, chords below arcs).
 * Returns 0 if nothing was over, 1 if eased, -1 if it cannot fit. */
enum { ARC_SUB = 2 }; /* arc-length table steps per frame */

/* The arc-length table of the path over frames T0..T1: w->arc[ARC_SUB D + 1]. */
static void arc_table(const limb_work *w, int F, int T0, int T1)
{
    const int K = ARC_SUB * (T1 - T0) + 1;
    double *S = w->arc, prev[3], cur[3];
    kire_path_at(w->src, F, T0, prev);
    S[0] = 0;
    for (int k = 1; k < K; k++) {
        kire_path_at(w->src, F, T0 + (double)k / ARC_SUB, cur);
        S[k] = S[k - 1] + sqrt((cur[0] - prev[0]) * (cur[0] - prev[0]) + (cur[1] - prev[1]) * (cur[1] - prev[1]) +
                               (cur[2] - prev[2]) * (cur[2] - prev[2]));
        memcpy(prev, cur, sizeof prev);
    }
}

static int cap_warp(const limb_work *w, int T0, int T1, double cap_step)
{
    enum { SUB = ARC_SUB };
    const int D = T1 - T0, K = SUB * D + 1;
    double *S = w->arc, *step = w->arc + K;
    double L = S[K - 1], over = 0;
    if (!(L > 0)) return 0;
    for (int f = 0; f < D; f++) {
        step[f] = arc_at(S, K, SUB, w->desired[T0 + f + 1] - T0) - arc_at(S, K, SUB, w->desired[T0 + f] - T0);
        if (step[f] < 0) step[f] = 0;
        step[f] += 1e-6 * L / D; /* every frame can take a little */
        over = fmax(over, step[f] - cap_at(cap_step, f, D));
    }
    if (over <= 0) return 0;
    if (D * cap_at(cap_step, D / 2, D) < L) return -1;
    double lo = 0, hi = 1;
    for (;;) { /* hi: a scale that covers the whole arc */
        double g = 0;
        for (int f = 0; f < D; f++) g += fmin(cap_at(cap_step, f, D), hi * step[f]);
        if (g >= L || hi > 1e12) break;
        hi *= 2;
    }
    for (int it = 0; it < 24; it++) {
        double mid = 0.5 * (lo + hi), g = 0;
        for (int f = 0; f < D; f++) g += fmin(cap_at(cap_step, f, D), mid * step[f]);
        if (g < L) lo = mid;
        else hi = mid;
    }
    /* Back from arc length to source time, frames in order. */
    double sigma = 0;
    for (int f = 1, k = 0; f < D; f++) {
        sigma += fmin(cap_at(cap_step, f - 1, D), hi * step[f - 1]);
        while (k + 2 < K && S[k + 1] < sigma) k++;
        double seg = S[k + 1] - S[k], a = seg > 0 ? (sigma - S[k]) / seg : 0;
        w->desired[T0 + f] = (float)(T0 + (k + fmin(fmax(a, 0), 1)) / SUB);
    }
    return 1;
}

/* Control points' new frames: where the warp shows their source frame. */
static void cp_frames_from_warp(kire_limb_report *lr, int bi0, int bi1, int T0, int T1)
{
    for (int i = bi0, f = T0; i <= bi1; i++) {
        double t = lr->blocks.cp_frame[i];
        if (t <= T0 || t >= T1) continue;
        while (f + 1 < T1 && lr->warp[f + 1] <= t) f++;
        double a = lr->warp[f + 1] - lr->warp[f];
        lr->cp_new_frame[i] = (float)(f + (a > 0 ? (t - lr->warp[f]) / a : 0));
    }
}

/* Re-times output frames T0..T1 (ends fixed) of one block: its control points
 * inside move toward T0 with the block's exponent; the ceiling caps the fast
 * frames (cap_warp); where that cannot fit (or, for feet, leaves the reach),
 * the exponent eases toward 1 (the input's timing) to the largest that fits.
 * Returns 1 if re-timed, 2 if eased too. */
static int retime_interval(kire_limb_report *lr, const limb_work *w, int F, double dt, int bi0, int bi1, int T0, int T1,
                           double p_base, double peak_to, double *tmp)
{
    int n = 0;
    double *xs = tmp, *ys = tmp + (F + 8), *ms = tmp + 2 * (F + 8);
    ys[n++] = T0;
    for (int i = bi0; i <= bi1; i++)
        if (lr->blocks.cp_frame[i] > T0 && lr->blocks.cp_frame[i] < T1) ys[n++] = lr->blocks.cp_frame[i];
    ys[n++] = T1;
    if (n < 3 || T1 - T0 < 2) return 0;
    double p = block_exponent(w->speed, T0, T1, p_base, peak_to);
    double in_peak = 0; /* the input's own peak: frame to frame */
    for (int f = T0 + 1; f <= T1; f++) {
        const float *a = &w->src[(size_t)(f - 1) * 3], *c = &w->src[(size_t)f * 3];
        in_peak = fmax(in_peak, sqrt((c[0] - a[0]) * (c[0] - a[0]) + (c[1] - a[1]) * (c[1] - a[1]) + (c[2] - a[2]) * (c[2] - a[2])) / dt);
    }
    double cap = lr->ceiling > 0 ? fmin(lr->ceiling * in_peak, fmax(lr->limit_mps, in_peak)) : INFINITY;
    int eased = 0;
    if (isfinite(cap)) arc_table(w, F, T0, T1);
#define TRY(pp) (block_warp(w, ys, n, T0, T1, (pp), xs, ms), \
                 (isfinite(cap) ? (eased |= cap_warp(w, T0, T1, 0.995 * cap * dt) != 0) : 0), \
                 retime_fits(w, F, w->desired, T0, T1, 1.0, dt, cap))
    if (!TRY(p)) {
        double lo = 1, hi = p; /* p = 1 is the input: within the cap and the reach */
        for (int it = 0; it < 8; it++) {
            double mid = 0.5 * (lo + hi);
            if (TRY(mid)) lo = mid;
            else hi = mid;
        }
        TRY(lo);
        eased = 1;
    }
#undef TRY
    for (int f = T0 + 1; f < T1; f++) lr->warp[f] = w->desired[f];
    cp_frames_from_warp(lr, bi0, bi1, T0, T1);
    return eased ? 2 : 1;
}

/* Feet: grounded[f] = the foot within 3 cm of its lowest height (5th percentile). */
static unsigned char *foot_grounded(const float *wp, int F, int J, int end, double *tmp)
{
    unsigned char *g = calloc((size_t)F, 1);
    if (!g) return NULL;
    for (int f = 0; f < F; f++) tmp[f] = wp[((size_t)f * J + end) * 3 + 1];
    qsort(tmp, (size_t)F, sizeof(double), cmp_double);
    double floor_y = tmp[F / 20];
    for (int f = 0; f < F; f++) g[f] = wp[((size_t)f * J + end) * 3 + 1] < floor_y + 0.03;
    return g;
}

/* Every block re-timed; for feet each airborne run inside a block on its own
 * (grounded frames stay, so planted feet stay planted). */
static void retime_blocks(kire_limb_report *lr, const limb_work *w, const unsigned char *grounded, int F, double dt,
                          double p, double peak_to, double *tmp)
{
    for (int k = 0; k < lr->blocks.n_blocks; k++) {
        int bi0 = lr->blocks.block_first[k], bi1 = lr->blocks.block_last[k];
        int B0 = lr->blocks.cp_frame[bi0], B1 = lr->blocks.cp_frame[bi1];
        for (int T0 = B0; T0 < B1;) {
            int T1 = B1;
            if (grounded) {
                while (T0 < B1 && grounded[T0]) T0++;
                T1 = T0;
                while (T1 < B1 && !grounded[T1 + 1]) T1++;
                if (T0 > B0 && T0 < B1) T0--; /* start from the last grounded frame */
                if (T1 < B1 && T1 + 1 <= B1) T1++;
            }
            if (T1 <= T0) break;
            int r = retime_interval(lr, w, F, dt, bi0, bi1, T0, T1, p, peak_to, tmp);
            lr->n_retimed += r > 0;
            lr->n_limited += r == 2;
            if (!grounded) break;
            T0 = T1 + 1;
        }
    }
}

/* The limb posed by IK on its re-timed path (and the cartoon filter), frame by frame. */
static void pose_limb(const kire_limb_report *lr, const limb_work *w, const kire_motion *b, const float *wp,
                      const float *wr, const kire_emphasis_opts *o, kire_motion *out, double *tmp)
{
    const int J = b->skel.n_joints, F = b->n_frames;
    const kire_limb *L = &lr->limb;
    for (int f = 0; f < F; f++) {
        double T[3], H[3];
        if (lr->warp[f] == (float)f) { /* not re-timed: the frame itself */
            memcpy(&w->tgt[(size_t)f * 3], &w->src[(size_t)f * 3], 3 * sizeof(float));
            memcpy(&w->tgt_hint[(size_t)f * 3], &w->hint[(size_t)f * 3], 3 * sizeof(float));
            continue;
        }
        kire_path_at(w->src, F, lr->warp[f], T);
        kire_path_at(w->hint, F, lr->warp[f], H);
        for (int c = 0; c < 3; c++) {
            w->tgt[(size_t)f * 3 + c] = (float)T[c];
            w->tgt_hint[(size_t)f * 3 + c] = (float)H[c];
        }
    }
    cartoon_filter(w->tgt, F, o->cartoon, o->cartoon_sigma / b->frame_time, tmp);
    for (int f = 0; f < F; f++) {
        if (lr->warp[f] == (float)f && o->cartoon <= 0) continue; /* unchanged frame: keep it exactly */
        double wt = lr->warp[f];
        int f0 = (int)floor(wt);
        if (f0 < 0) f0 = 0;
        if (f0 > F - 1) f0 = F - 1;
        int f1 = f0 + 1 < F ? f0 + 1 : f0;
        float a = (float)(wt - f0);
        float qr[4], qm[4], qe[4], qfw[4];
        qslerp_frames(&b->local_rot[((size_t)f0 * J + L->root) * 4], &b->local_rot[((size_t)f1 * J + L->root) * 4], a, qr);
        qslerp_frames(&b->local_rot[((size_t)f0 * J + L->mid) * 4], &b->local_rot[((size_t)f1 * J + L->mid) * 4], a, qm);
        qslerp_frames(&b->local_rot[((size_t)f0 * J + L->end) * 4], &b->local_rot[((size_t)f1 * J + L->end) * 4], a, qe);
        if (!lr->is_hand) qslerp_frames(&wr[((size_t)f0 * J + L->end) * 4], &wr[((size_t)f1 * J + L->end) * 4], a, qfw);
        const float *A = &wp[((size_t)f * J + L->root) * 3];
        double T[3], H[3];
        for (int c = 0; c < 3; c++) {
            T[c] = w->tgt[(size_t)f * 3 + c] + (lr->is_hand ? A[c] : 0);
            H[c] = w->tgt_hint[(size_t)f * 3 + c] + A[c];
        }
        solve_limb(out, wr, wp, L, f, qr, qm, qe, lr->is_hand ? NULL : qfw, T, H);
    }
}

/* Segments one limb of the base b and, if it is in the mask, re-times it into out. */
static kire_status emphasize_limb(const kire_motion *b, const float *wp, const float *wr, const kire_emphasis_opts *o,
                                  int l, kire_limb_report *lr, const limb_work *w, double *tmp, kire_motion *out,
                                  kire_error *err)
{
    const int J = b->skel.n_joints, F = b->n_frames;
    const kire_limb *L = &lr->limb;
    lr->is_hand = l < 2;
    lr->found = 1;
    double limb_m = bone_len(b->skel.offset[L->mid]) + bone_len(b->skel.offset[L->end]);
    if (!(limb_m > 1e-3))
        return kire_error_set(err, KIRE_ERR_FORMAT, "the skeleton's %s (%s to %s) has no length: its OFFSETs are zero, "
                                                    "so it cannot move; check the file's hierarchy",
                              kire_limb_names[l], b->skel.name[L->root], b->skel.name[L->end]);
    lr->spacing_m = o->blocks.spacing * limb_m;
    lr->still_frames = (int)lround(o->blocks.still_seconds / b->frame_time);
    if (lr->still_frames < 1) lr->still_frames = 1;
    lr->ceiling = o->ceiling;
    lr->limit_mps = lr->is_hand ? o->hand_max_mps : o->foot_max_mps;
    kire_limb_trajectory(b, wp, L, lr->is_hand, w->src);
    for (int f = 0; f < F; f++)
        for (int c = 0; c < 3; c++)
            w->hint[(size_t)f * 3 + c] = wp[((size_t)f * J + L->mid) * 3 + c] - wp[((size_t)f * J + L->root) * 3 + c];
    kire_status st = kire_segment_limb(w->src, F, b->frame_time, lr->spacing_m, &o->blocks, &lr->blocks, err);
    if (st) return st;
    lr->cp_new_frame = malloc((size_t)lr->blocks.n_cp * sizeof(float));
    lr->warp = malloc((size_t)F * sizeof(float));
    if (!lr->cp_new_frame || !lr->warp) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    for (int i = 0; i < lr->blocks.n_cp; i++) lr->cp_new_frame[i] = (float)lr->blocks.cp_frame[i];
    for (int f = 0; f < F; f++) lr->warp[f] = (float)f;
    if (!(o->limb_mask & (1u << l))) return KIRE_OK;
    unsigned char *grounded = NULL;
    if (!lr->is_hand && !(grounded = foot_grounded(wp, F, J, L->end, tmp)))
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    kire_trajectory_speed(w->src, F, b->frame_time, 0.05, w->speed);
    limb_work lw = *w;
    if (lr->is_hand) lw.root = NULL, lw.reach = NULL;
    else
        for (int f = 0; f < F; f++) {
            memcpy(&lw.root[(size_t)f * 3], &wp[((size_t)f * J + L->root) * 3], 3 * sizeof(float));
            lw.reach[f] = 0.995 * (bone_len(&out->local_pos[((size_t)f * J + L->mid) * 3]) +
                                   bone_len(&out->local_pos[((size_t)f * J + L->end) * 3]));
        }
    w = &lw;
    /* The seed's exponent 1 + 1.5 s; each block's speed peak at most 0.4 / (1 + s) into it. */
    if (o->strength > 0)
        retime_blocks(lr, w, grounded, F, b->frame_time, 1.0 + 1.5 * o->strength, 0.4 / (1.0 + o->strength), tmp);
    free(grounded);
    int changed = o->cartoon > 0;
    for (int f = 0; f < F && !changed; f++) changed = lr->warp[f] != (float)f;
    if (changed) pose_limb(lr, w, b, wp, wr, o, out, tmp);
    return KIRE_OK;
}

static kire_status check_opts(const kire_emphasis_opts *o, const kire_motion *in, kire_error *err)
{
    if (!(o->strength >= 0 && o->strength <= 3)) return kire_error_set(err, KIRE_ERR_ARG, "strength must be between 0 and 3");
    if (o->step < 1 || o->step > 4) return kire_error_set(err, KIRE_ERR_ARG, "step must be 1 (every frame) to 4");
    if (!(o->hold >= 0 && o->hold <= 4)) return kire_error_set(err, KIRE_ERR_ARG, "hold must be between 0 and 4");
    if (!(o->cartoon >= 0 && o->cartoon <= 10)) return kire_error_set(err, KIRE_ERR_ARG, "cartoon amount must be between 0 and 10");
    if (!(o->ceiling == 0 || (o->ceiling >= 1 && o->ceiling <= 10)))
        return kire_error_set(err, KIRE_ERR_ARG, "the speed ceiling must be 0 (off) or between 1 and 10 times the input's");
    if (!(o->hand_max_mps > 0 && o->foot_max_mps > 0)) return kire_error_set(err, KIRE_ERR_ARG, "speed limits must be positive");
    if (in->n_frames < 1) return kire_error_set(err, KIRE_ERR_ARG, "the motion has no frames");
    if (!(in->frame_time > 0)) return kire_error_set(err, KIRE_ERR_ARG, "the motion has no frame time");
    return KIRE_OK;
}

/* Stepped output: each pose held for `step` frames. */
static void hold_steps(kire_motion *out, int step)
{
    const int J = out->skel.n_joints;
    for (int k = 0; step > 1 && k < out->n_frames; k++) {
        int src = k - k % step;
        if (src == k) continue;
        memcpy(&out->local_pos[(size_t)k * J * 3], &out->local_pos[(size_t)src * J * 3], (size_t)J * 3 * sizeof(float));
        memcpy(&out->local_rot[(size_t)k * J * 4], &out->local_rot[(size_t)src * J * 4], (size_t)J * 4 * sizeof(float));
    }
}

kire_status kire_emphasize(const kire_motion *in, const kire_emphasis_opts *opts, kire_motion *out,
                           kire_emphasis_report *rep, kire_error *err)
{
    memset(out, 0, sizeof *out);
    kire_emphasis_opts o;
    if (opts) o = *opts;
    else kire_emphasis_opts_default(&o);
    kire_status st = check_opts(&o, in, err);
    if (st) return st;
    kire_emphasis_report r;
    memset(&r, 0, sizeof r);
    kire_limb limbs[KIRE_LIMB_COUNT];
    int nl;
    if ((st = kire_limbs_find(&in->skel, o.limbs, limbs, &nl, err))) return st;
    if (nl == 0)
        return kire_error_set(err, KIRE_ERR_UNSUPPORTED,
                              "no hands or feet found by joint name in this skeleton: name them with --limbs left_hand=A,B,C;...");
    /* Holds first (whole body), then everything else works on that base. */
    if (o.hold > 0) st = apply_holds(in, limbs, &o, &r.base, err);
    else st = kire_motion_copy(&r.base, in, err);
    if (st) return st;
    const kire_motion *b = &r.base;
    const int J = b->skel.n_joints, F = b->n_frames;
    if ((st = kire_motion_copy(out, b, err))) goto fail;
    size_t nfj = (size_t)F * J, n3 = (size_t)F * 3;
    float *wp = malloc(nfj * 3 * sizeof(float)), *wr = malloc(nfj * 4 * sizeof(float));
    float *buf = malloc(n3 * 4 * sizeof(float) + (size_t)F * sizeof(float));
    double *tmp = malloc((size_t)(F + 8) * 6 * sizeof(double)); /* 3 series of F+8, or a sorted copy */
    double *speed = malloc((size_t)F * 11 * sizeof(double) + 16 * sizeof(double));
    float *root = malloc(n3 * sizeof(float));
    if (!wp || !wr || !buf || !tmp || !speed || !root) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    } else {
        limb_work w = {buf, buf + n3, buf + 2 * n3, buf + 3 * n3, buf + 4 * n3, speed, root, speed + F, speed + 2 * F};
        kire_motion_fk(b, wp, wr);
        for (int l = 0; l < KIRE_LIMB_COUNT && !st; l++) {
            r.limb[l].limb = limbs[l];
            r.limb[l].is_hand = l < 2;
            if (limbs[l].root >= 0) st = emphasize_limb(b, wp, wr, &o, l, &r.limb[l], &w, tmp, out, err);
        }
    }
    free(wp);
    free(wr);
    free(buf);
    free(tmp);
    free(speed);
    free(root);
    if (st) goto fail;
    if (o.penetration) { /* the body from the output's skeleton, the floor from the input */
        kire_collision_body body;
        kire_collision_opts bo = o.body;
        bo.limbs = o.limbs;
        if ((st = kire_collision_body_make(out, &r.base, &bo, &body, err)) ||
            (st = kire_penetration_resolve(out, &body, &o.pen, &r.penetration, err)))
            goto fail;
        r.have_penetration = 1;
    }
    hold_steps(out, o.step);
    if (rep) *rep = r;
    else kire_emphasis_report_free(&r);
    return KIRE_OK;
fail:
    kire_motion_free(out);
    kire_emphasis_report_free(&r);
    return st;
}

static int cmp_int(const void *a, const void *b) { return *(const int *)a - *(const int *)b; }

int kire_emphasis_control_frames(const kire_emphasis_report *rep, double to_fps, int *frames, int cap)
{
    int n = 0;
    double k = to_fps * rep->base.frame_time;
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        const kire_limb_report *lr = &rep->limb[l];
        if (!lr->found || !lr->cp_new_frame) continue;
        for (int i = 0; i < lr->blocks.n_cp && n < cap; i++) frames[n++] = (int)lround(lr->cp_new_frame[i] * k);
    }
    qsort(frames, (size_t)n, sizeof *frames, cmp_int);
    int m = 0;
    for (int i = 0; i < n; i++)
        if (!m || frames[i] != frames[m - 1]) frames[m++] = frames[i];
    return m;
}
