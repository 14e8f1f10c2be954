/*
 * emphasis.c — re-timing motion blocks toward their start (seed 3.2) with
 * the path kept exact and the limb following by two-bone IK; holds, the
 * Cartoon Animation Filter and stepped output on top.
 */
#include "kire/emphasis.h"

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

static double pchip_eval(const double *x, const double *y, const double *m, int n, double t)
{
    if (t <= x[0]) return y[0];
    if (t >= x[n - 1]) return y[n - 1];
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (x[mid] <= t) lo = mid;
        else hi = mid;
    }
    double h = x[hi] - x[lo], s = (t - x[lo]) / h;
    double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s, h01 = -2 * s * s * s + 3 * s * s,
           h11 = s * s * s - s * s;
    return h00 * y[lo] + h10 * h * m[lo] + h01 * y[hi] + h11 * h * m[hi];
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

/* Shortest rotation taking unit a to unit b. */
static void qarc(const double a[3], const double b[3], float q[4])
{
    double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    if (d < -0.999999) {
        double ax[3] = {0, -a[2], a[1]};
        if (fabs(a[0]) > 0.9 || (ax[1] * ax[1] + ax[2] * ax[2]) < 1e-6) {
            ax[0] = -a[1];
            ax[1] = a[0];
            ax[2] = 0;
        }
        double n = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
        q[0] = 0;
        q[1] = (float)(ax[0] / n);
        q[2] = (float)(ax[1] / n);
        q[3] = (float)(ax[2] / n);
        return;
    }
    q[0] = (float)(1 + d);
    q[1] = (float)c[0];
    q[2] = (float)c[1];
    q[3] = (float)c[2];
    kire_quat_normalize(q);
}

static void unit3(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (n > 1e-12)
        for (int i = 0; i < 3; i++) v[i] /= n;
}

static double bone_len(const float *v) { return sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]); }

/* ---- holds: stretch the stops of the hands in time (whole body) ---- */
static kire_status apply_holds(const kire_motion *in, const kire_limb *limbs, const kire_emphasis_opts *o,
                               kire_motion *out, kire_error *err)
{
    const int J = in->skel.n_joints, F = in->n_frames;
    float *wp = malloc((size_t)F * J * 3 * sizeof(float)), *traj = malloc((size_t)F * 3 * sizeof(float));
    double *rate = malloc((size_t)(F > 1 ? F : 2) * sizeof(double)); /* output frames per input frame, per interval */
    if (!wp || !traj || !rate) {
        free(wp);
        free(traj);
        free(rate);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    kire_motion_fk(in, wp, NULL);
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


/* Two-bone IK for one limb at frame k: the root's parent pose is the base's;
 * lr/lm/le are the re-timed local rotations; target and hint in world. */
static void solve_limb(kire_motion *out, const float *base_wr, const float *base_wp, const kire_limb *L, int k,
                       const float *lr, const float *lm, const float *le, const float *foot_world, const double T[3],
                       const double hint[3])
{
    const int J = out->skel.n_joints;
    int pr = out->skel.parent[L->root];
    float qp[4] = {1, 0, 0, 0};
    if (pr >= 0) memcpy(qp, &base_wr[((size_t)k * J + pr) * 4], sizeof qp);
    const float *A = &base_wp[((size_t)k * J + L->root) * 3];
    const float *lp_mid = &out->local_pos[((size_t)k * J + L->mid) * 3], *lp_end = &out->local_pos[((size_t)k * J + L->end) * 3];
    double l1 = bone_len(lp_mid), l2 = bone_len(lp_end);
    float q_root[4], q_mid[4], q_end[4], tmp[4];
    kire_quat_mul(qp, lr, q_root);
    /* Elbow/knee position on the circle of solutions, nearest the hint. */
    double n[3] = {T[0] - A[0], T[1] - A[1], T[2] - A[2]};
    double d = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    double dmin = fabs(l1 - l2) * 1.0001 + 1e-9, dmax = (l1 + l2) * 0.999999;
    if (d < 1e-12) {
        float v[3];
        kire_quat_rotate(q_root, lp_mid, v);
        n[0] = v[0];
        n[1] = v[1];
        n[2] = v[2];
        d = dmin;
    }
    unit3(n);
    double dd = d < dmin ? dmin : (d > dmax ? dmax : d);
    double x = (l1 * l1 - l2 * l2 + dd * dd) / (2 * dd), h = sqrt(fmax(l1 * l1 - x * x, 0));
    double u[3] = {hint[0] - A[0], hint[1] - A[1], hint[2] - A[2]};
    double pu = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
    for (int c = 0; c < 3; c++) u[c] -= pu * n[c];
    if (sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) < 1e-9) {
        float v[3];
        kire_quat_rotate(q_root, lp_mid, v);
        double pv = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
        for (int c = 0; c < 3; c++) u[c] = v[c] - pv * n[c];
    }
    unit3(u);
    double E[3], Te[3];
    for (int c = 0; c < 3; c++) {
        E[c] = A[c] + n[c] * x + u[c] * h;
        Te[c] = A[c] + n[c] * dd;
    }
    /* Swing the upper bone onto A->E, the lower onto E->T. */
    float v1[3];
    kire_quat_rotate(q_root, lp_mid, v1);
    double a1[3] = {v1[0], v1[1], v1[2]}, b1[3] = {E[0] - A[0], E[1] - A[1], E[2] - A[2]};
    unit3(a1);
    unit3(b1);
    float sw[4];
    qarc(a1, b1, sw);
    kire_quat_mul(sw, q_root, tmp);
    memcpy(q_root, tmp, sizeof tmp);
    kire_quat_mul(q_root, lm, q_mid);
    float v2[3];
    kire_quat_rotate(q_mid, lp_end, v2);
    double a2[3] = {v2[0], v2[1], v2[2]}, b2[3] = {Te[0] - E[0], Te[1] - E[1], Te[2] - E[2]};
    unit3(a2);
    unit3(b2);
    qarc(a2, b2, sw);
    kire_quat_mul(sw, q_mid, tmp);
    memcpy(q_mid, tmp, sizeof tmp);
    if (foot_world) memcpy(q_end, foot_world, sizeof q_end);
    else kire_quat_mul(q_mid, le, q_end);
    /* Back to local rotations. */
    float inv[4];
    kire_quat_conj(qp, inv);
    kire_quat_mul(inv, q_root, &out->local_rot[((size_t)k * J + L->root) * 4]);
    kire_quat_conj(q_root, inv);
    kire_quat_mul(inv, q_mid, &out->local_rot[((size_t)k * J + L->mid) * 4]);
    kire_quat_conj(q_mid, inv);
    kire_quat_mul(inv, q_end, &out->local_rot[((size_t)k * J + L->end) * 4]);
    for (int j = 0; j < 3; j++) kire_quat_normalize(&out->local_rot[((size_t)k * J + (j == 0 ? L->root : j == 1 ? L->mid : L->end)) * 4]);
}

kire_status kire_emphasize(const kire_motion *in, const kire_emphasis_opts *opts, kire_motion *out,
                           kire_emphasis_report *rep, kire_error *err)
{
    memset(out, 0, sizeof *out);
    kire_emphasis_opts o;
    if (opts) o = *opts;
    else kire_emphasis_opts_default(&o);
    if (!(o.strength >= 0 && o.strength <= 3)) return kire_error_set(err, KIRE_ERR_ARG, "strength must be between 0 and 3");
    if (o.step < 1 || o.step > 4) return kire_error_set(err, KIRE_ERR_ARG, "step must be 1 (every frame) to 4");
    if (!(o.hold >= 0 && o.hold <= 4)) return kire_error_set(err, KIRE_ERR_ARG, "hold must be between 0 and 4");
    if (!(o.cartoon >= 0 && o.cartoon <= 10)) return kire_error_set(err, KIRE_ERR_ARG, "cartoon amount must be between 0 and 10");
    if (in->n_frames < 1) return kire_error_set(err, KIRE_ERR_ARG, "the motion has no frames");
    kire_emphasis_report r;
    memset(&r, 0, sizeof r);
    kire_limb limbs[KIRE_LIMB_COUNT];
    int nl;
    kire_status st = kire_limbs_find(&in->skel, o.limbs, limbs, &nl, err);
    if (st) return st;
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
    size_t nfj = (size_t)F * J;
    float *wp = malloc(nfj * 3 * sizeof(float)), *wr = malloc(nfj * 4 * sizeof(float));
    float *traj = malloc((size_t)F * 3 * sizeof(float)), *hint = malloc((size_t)F * 3 * sizeof(float));
    double *tmp = malloc((size_t)(F + 8) * 6 * sizeof(double)); /* 3 series of F+8, or a sorted copy */
    if (!wp || !wr || !traj || !hint || !tmp) {
        free(wp);
        free(wr);
        free(traj);
        free(hint);
        free(tmp);
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto fail;
    }
    kire_motion_fk(b, wp, wr);
    int still = (int)lround(o.blocks.still_seconds / b->frame_time);
    if (still < 1) still = 1;
    double p = 1.0 + 1.5 * o.strength; /* the time map's exponent */
    for (int l = 0; l < KIRE_LIMB_COUNT && !st; l++) {
        kire_limb_report *lr = &r.limb[l];
        lr->limb = limbs[l];
        lr->is_hand = l < 2;
        if (limbs[l].root < 0) continue;
        lr->found = 1;
        const kire_skeleton *s = &b->skel;
        double len = bone_len(s->offset[limbs[l].mid]) + bone_len(s->offset[limbs[l].end]);
        lr->spacing_m = o.blocks.spacing * len;
        lr->still_frames = still;
        kire_limb_trajectory(b, wp, &limbs[l], lr->is_hand, traj);
        if ((st = kire_segment(traj, F, lr->spacing_m, still, o.blocks.acute_deg, &lr->blocks, err))) break;
        lr->cp_new_frame = malloc((size_t)lr->blocks.n_cp * sizeof(float));
        lr->warp = malloc((size_t)F * sizeof(float));
        if (!lr->cp_new_frame || !lr->warp) {
            st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
            break;
        }
        for (int i = 0; i < lr->blocks.n_cp; i++) lr->cp_new_frame[i] = (float)lr->blocks.cp_frame[i];
        for (int f = 0; f < F; f++) lr->warp[f] = (float)f;
        if (!(o.limb_mask & (1u << l))) continue;
        /* Feet: only the airborne part of a block is re-timed, so planted feet stay planted
         * (grounded = within 3 cm of the foot's lowest height). */
        unsigned char *grounded = NULL;
        if (!lr->is_hand) {
            grounded = calloc((size_t)F, 1);
            double *h = malloc((size_t)F * sizeof(double));
            if (!grounded || !h) {
                free(grounded);
                free(h);
                st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
                break;
            }
            for (int f = 0; f < F; f++) h[f] = wp[((size_t)f * J + limbs[l].end) * 3 + 1];
            double *hs = tmp;
            memcpy(hs, h, (size_t)F * sizeof(double));
            qsort(hs, (size_t)F, sizeof(double), cmp_double);
            double floor_y = hs[F / 20];
            for (int f = 0; f < F; f++) grounded[f] = h[f] < floor_y + 0.03;
            free(h);
        }
        /* Per block: control points move toward the start, v = 1 - (1 - u)^(1/p). For feet
         * each airborne run inside a block is re-timed on its own; grounded frames stay. */
        for (int k = 0; k < lr->blocks.n_blocks && o.strength > 0; k++) {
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
                /* Control points strictly inside (T0, T1), plus the two ends. */
                int n = 0;
                double *xs = tmp, *ys = tmp + (F + 8), *ms = tmp + 2 * (F + 8);
                ys[n++] = T0;
                for (int i = bi0; i <= bi1; i++)
                    if (lr->blocks.cp_frame[i] > T0 && lr->blocks.cp_frame[i] < T1) ys[n++] = lr->blocks.cp_frame[i];
                ys[n++] = T1;
                if (n >= 3 && T1 - T0 >= 2) {
                    double D = T1 - T0;
                    for (int i = 0; i < n; i++) xs[i] = T0 + D * (1 - pow(1 - (ys[i] - T0) / D, 1 / p));
                    for (int i = bi0; i <= bi1; i++) {
                        double t = lr->blocks.cp_frame[i];
                        if (t > T0 && t < T1) lr->cp_new_frame[i] = (float)(T0 + D * (1 - pow(1 - (t - T0) / D, 1 / p)));
                    }
                    pchip_slopes(xs, ys, n, ms);
                    for (int f = T0 + 1; f < T1; f++) lr->warp[f] = (float)pchip_eval(xs, ys, ms, n, f);
                }
                if (!grounded) break;
                T0 = T1 + 1;
            }
        }
        /* Feet: keep the target within reach of the (unchanged) hip, pulling the warp
         * back toward the identity where it is not, then keep it monotone. */
        if (grounded) {
            for (int f = 0; f < F; f++) {
                if (lr->warp[f] == (float)f) continue;
                const float *A = &wp[((size_t)f * J + limbs[l].root) * 3];
                double lo = 0, hi = 1;
                for (int it = 0; it < 14; it++) {
                    double a = it == 0 ? 1 : 0.5 * (lo + hi);
                    double w = f + a * (lr->warp[f] - f);
                    int f0 = (int)floor(w), f1 = f0 + 1 < F ? f0 + 1 : f0;
                    double fr = w - f0, dd = 0;
                    for (int c = 0; c < 3; c++) {
                        const float *E0 = &wp[((size_t)f0 * J + limbs[l].end) * 3], *E1 = &wp[((size_t)f1 * J + limbs[l].end) * 3];
                        double e = E0[c] + fr * (E1[c] - E0[c]) - A[c];
                        dd += e * e;
                    }
                    int ok = sqrt(dd) <= 0.995 * (bone_len(&out->local_pos[((size_t)f * J + limbs[l].mid) * 3]) +
                                                  bone_len(&out->local_pos[((size_t)f * J + limbs[l].end) * 3]));
                    if (it == 0) {
                        if (ok) break;
                        continue;
                    }
                    if (ok) lo = a;
                    else hi = a;
                    if (it == 13) lr->warp[f] = (float)(f + lo * (lr->warp[f] - f));
                }
            }
            /* Monotone again by lowering (toward the identity, which is reachable). */
            for (int f = F - 2; f >= 0; f--)
                if (lr->warp[f] > lr->warp[f + 1]) lr->warp[f] = lr->warp[f + 1];
            free(grounded);
        }
        /* Re-timed targets: the trajectory (and the elbow/knee hint) at the warped time. */
        int changed = o.cartoon > 0;
        for (int f = 0; f < F && !changed; f++) changed = lr->warp[f] != (float)f;
        if (!changed) continue;
        for (int f = 0; f < F; f++) {
            double w = lr->warp[f];
            int f0 = (int)floor(w);
            if (f0 < 0) f0 = 0;
            if (f0 > F - 1) f0 = F - 1;
            int f1 = f0 + 1 < F ? f0 + 1 : f0;
            double a = w - f0;
            const float *R0 = &wp[((size_t)f0 * J + limbs[l].root) * 3], *R1 = &wp[((size_t)f1 * J + limbs[l].root) * 3];
            const float *E0 = &wp[((size_t)f0 * J + limbs[l].end) * 3], *E1 = &wp[((size_t)f1 * J + limbs[l].end) * 3];
            const float *M0 = &wp[((size_t)f0 * J + limbs[l].mid) * 3], *M1 = &wp[((size_t)f1 * J + limbs[l].mid) * 3];
            for (int c = 0; c < 3; c++) {
                double e = E0[c] + a * (E1[c] - E0[c]), m = M0[c] + a * (M1[c] - M0[c]), rt = R0[c] + a * (R1[c] - R0[c]);
                traj[(size_t)f * 3 + c] = (float)(lr->is_hand ? e - rt : e);
                hint[(size_t)f * 3 + c] = (float)(m - rt); /* relative to the root */
            }
        }
        cartoon_filter(traj, F, o.cartoon, o.cartoon_sigma / b->frame_time, tmp);
        for (int f = 0; f < F; f++) {
            if (lr->warp[f] == (float)f && o.cartoon <= 0) continue; /* unchanged frame: keep it exactly */
            double w = lr->warp[f];
            int f0 = (int)floor(w);
            if (f0 < 0) f0 = 0;
            if (f0 > F - 1) f0 = F - 1;
            int f1 = f0 + 1 < F ? f0 + 1 : f0;
            float a = (float)(w - f0);
            float qr[4], qm[4], qe[4], qfw[4];
            const kire_limb *L = &limbs[l];
            qslerp_frames(&b->local_rot[((size_t)f0 * J + L->root) * 4], &b->local_rot[((size_t)f1 * J + L->root) * 4], a, qr);
            qslerp_frames(&b->local_rot[((size_t)f0 * J + L->mid) * 4], &b->local_rot[((size_t)f1 * J + L->mid) * 4], a, qm);
            qslerp_frames(&b->local_rot[((size_t)f0 * J + L->end) * 4], &b->local_rot[((size_t)f1 * J + L->end) * 4], a, qe);
            if (!lr->is_hand)
                qslerp_frames(&wr[((size_t)f0 * J + L->end) * 4], &wr[((size_t)f1 * J + L->end) * 4], a, qfw);
            const float *A = &wp[((size_t)f * J + L->root) * 3];
            double T[3], H[3];
            for (int c = 0; c < 3; c++) {
                T[c] = traj[(size_t)f * 3 + c] + (lr->is_hand ? A[c] : 0);
                H[c] = hint[(size_t)f * 3 + c] + A[c];
            }
            solve_limb(out, wr, wp, L, f, qr, qm, qe, lr->is_hand ? NULL : qfw, T, H);
        }
    }
    free(wp);
    free(wr);
    free(traj);
    free(hint);
    free(tmp);
    if (st) goto fail;
    /* Stepped output: each pose held for `step` frames. */
    if (o.step > 1)
        for (int k = 0; k < out->n_frames; k++) {
            int src = k - k % o.step;
            if (src == k) continue;
            memcpy(&out->local_pos[(size_t)k * J * 3], &out->local_pos[(size_t)src * J * 3], (size_t)J * 3 * sizeof(float));
            memcpy(&out->local_rot[(size_t)k * J * 4], &out->local_rot[(size_t)src * J * 4], (size_t)J * 4 * sizeof(float));
        }
    if (rep) *rep = r;
    else kire_emphasis_report_free(&r);
    return KIRE_OK;
fail:
    kire_motion_free(out);
    kire_emphasis_report_free(&r);
    return st;
}
