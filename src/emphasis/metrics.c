/*
 * metrics.c — what emphasis did, in numbers: per block the normalised time
 * to peak speed and the path covered in the first quarter of the block's
 * time, before and after; the path deviation; boundary pose error; bone
 * length change; foot sliding during contacts; reconstruction error.
 */
#include "kire/emphasis.h"
#include "../blocks/path.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void kire_emphasis_metrics_free(kire_emphasis_metrics *m)
{
    if (!m) return;
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) free(m->limb[l].block);
    memset(m, 0, sizeof *m);
}

static double d3(const float *a, const float *b)
{
    double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
    return sqrt(x * x + y * y + z * z);
}

static double speed_at(const float *x, int f, int F)
{
    int a = f > 0 ? f - 1 : f, b = f + 1 < F ? f + 1 : f;
    return b > a ? d3(&x[(size_t)b * 3], &x[(size_t)a * 3]) / (b - a) : 0;
}

static void block_shape(const float *x, int F, int T0, int T1, double *peak, double *cover)
{
    double best = -1;
    int fb = T0;
    double total = 0, at25 = 0, t25 = T0 + 0.25 * (T1 - T0);
    for (int f = T0; f <= T1; f++) {
        double s = speed_at(x, f, F);
        if (s > best) {
            best = s;
            fb = f;
        }
        if (f > T0) {
            double seg = d3(&x[(size_t)f * 3], &x[(size_t)(f - 1) * 3]);
            if (f <= t25) at25 = total + seg;
            else if (f - 1 < t25) at25 = total + seg * (t25 - (f - 1));
            total += seg;
        }
    }
    *peak = T1 > T0 ? (double)(fb - T0) / (T1 - T0) : 0;
    *cover = total > 0 ? at25 / total : 0;
}

static double seg_dist(const double a[3], const double b[3], const float *p)
{
    double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double l2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
    double t = l2 > 0 ? (ab[0] * ap[0] + ab[1] * ap[1] + ab[2] * ap[2]) / l2 : 0;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    double q[3] = {a[0] + t * ab[0] - p[0], a[1] + t * ab[1] - p[1], a[2] + t * ab[2] - p[2]};
    return sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
}

/* Distance from p to the path of x over frames T0..T1: the C1 cubic through
 * the frames (kire_trajectory_at), sampled 16 times per frame as a polyline
 * (within microns of the curve). A frame interval is refined only where the
 * curve can come nearer than the best so far: the cubic lies within a third
 * of its end tangents of its chord. */
static double to_path(const float *x, int F, int T0, int T1, const float *p)
{
    enum { SUB = 16 };
    double best = INFINITY;
    for (int f = T0; f <= T1; f++) best = fmin(best, d3(&x[(size_t)f * 3], p));
    for (int f = T0; f < T1; f++) {
        double a[3], b[3], tan = 0;
        for (int c = 0; c < 3; c++) {
            a[c] = x[(size_t)f * 3 + c];
            b[c] = x[(size_t)(f + 1) * 3 + c];
        }
        int fp = f > 0 ? f - 1 : f, fn = f + 2 < F ? f + 2 : f + 1;
        tan = fmax(d3(&x[(size_t)(f + 1) * 3], &x[(size_t)fp * 3]) / (f + 1 - fp), d3(&x[(size_t)fn * 3], &x[(size_t)f * 3]) / (fn - f));
        if (seg_dist(a, b, p) - tan / 3 >= best) continue;
        for (int k = 1; k <= SUB; k++) {
            kire_path_at(x, F, f + (double)k / SUB, b);
            best = fmin(best, seg_dist(a, b, p));
            memcpy(a, b, sizeof a);
        }
    }
    return best;
}

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    if (n <= 0) return NAN;
    qsort(v, (size_t)n, sizeof *v, cmpd);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Per movement, independent of Kire's blocks: the input's speed (smoothed
 * 0.05 s) cut at its local minima, cuts less than 0.1 s after the last kept
 * one dropped; a segment runs from its cut up to the frame before the next
 * (the last to the clip's end); segments whose speed peaks under 0.2 m/s
 * (holds) are not movements. Time to peak, 0 at the segment's first frame
 * and 1 at its last, is measured on the same smoothed speed. */
static void measure_movements(const float *ti, const float *to, int F, double dt, kire_limb_metrics *lm, double *buf)
{
    double *vi = buf, *vo = buf + F, *pin = buf + 2 * F, *pout = buf + 3 * F;
    kire_trajectory_speed(ti, F, dt, 0.05, vi);
    kire_trajectory_speed(to, F, dt, 0.05, vo);
    int gap = (int)lround(0.1 / dt), a = 0, n = 0;
    if (gap < 1) gap = 1;
    for (int f = 1; f < F; f++) {
        int cut = f == F - 1 || (vi[f] <= vi[f - 1] && vi[f] < vi[f + 1]);
        if (!cut || f - a < gap) continue;
        int bi = a, bo = a, end = f < F - 1 ? f - 1 : f; /* a segment runs from its cut up to the next */
        for (int k = a; k <= end; k++) {
            if (vi[k] > vi[bi]) bi = k;
            if (vo[k] > vo[bo]) bo = k;
        }
        if (vi[bi] >= 0.2) {
            pin[n] = (double)(bi - a) / (end - a);
            pout[n] = (double)(bo - a) / (end - a);
            n++;
        }
        a = f;
    }
    lm->n_movements = n;
    lm->movement_peak_in = median(pin, n);
    lm->movement_peak_out = median(pout, n);
}

static double peak_speed(const float *x, int T0, int T1, double dt)
{
    double best = 0;
    for (int f = T0 + 1; f <= T1; f++) best = fmax(best, d3(&x[(size_t)f * 3], &x[(size_t)(f - 1) * 3]) / dt);
    return best;
}

/* Distance of each output frame from the input's path within its block:
 * dev[F] (m), the larger of two blocks' at a shared boundary. */
static void measure_path(const kire_blocks *b, const float *ti, const float *to, int F, kire_limb_metrics *lm,
                         double *dev)
{
    for (int f = 0; f < F; f++) dev[f] = 0;
    for (int k = 0; k < b->n_blocks; k++) {
        int T0 = b->cp_frame[b->block_first[k]], T1 = b->cp_frame[b->block_last[k]];
        kire_block_metrics *bm = &lm->block[k];
        for (int f = T0; f <= T1; f++) {
            double d = d3(&ti[(size_t)f * 3], &to[(size_t)f * 3]) < 1e-7 ? 0 : to_path(ti, F, T0, T1, &to[(size_t)f * 3]);
            dev[f] = fmax(dev[f], d);
            bm->path_dev_mm = fmax(bm->path_dev_mm, 1000 * d);
        }
        lm->max_path_dev_mm = fmax(lm->max_path_dev_mm, bm->path_dev_mm);
    }
    qsort(dev, (size_t)F, sizeof *dev, cmpd);
    lm->p95_path_dev_mm = 1000 * dev[(int)floor(0.95 * (F - 1))];
}

/* Blocks of one limb: shape before and after, ceiling, boundary poses. */
static void measure_blocks(const kire_limb_report *lr, const kire_motion *in, const float *pi, const float *po,
                           const float *ti, const float *to, kire_limb_metrics *lm, double *buf, double *bound_err)
{
    const kire_blocks *b = &lr->blocks;
    const int J = in->skel.n_joints, F = in->n_frames;
    double *pk_in = buf, *pk_out = buf + F + 1, *cv_in = buf + 2 * (F + 1), *cv_out = buf + 3 * (F + 1);
    int nm = 0;
    for (int k = 0; k < b->n_blocks; k++) {
        kire_block_metrics *bm = &lm->block[k];
        int i0 = b->block_first[k], i1 = b->block_last[k];
        int T0 = b->cp_frame[i0], T1 = b->cp_frame[i1];
        bm->first_frame = T0;
        bm->last_frame = T1;
        bm->n_cp = i1 - i0 + 1;
        block_shape(ti, F, T0, T1, &bm->peak_in, &bm->cover25_in);
        block_shape(to, F, T0, T1, &bm->peak_out, &bm->cover25_out);
        if (bm->n_cp >= 3 && nm <= F) {
            pk_in[nm] = bm->peak_in;
            pk_out[nm] = bm->peak_out;
            cv_in[nm] = bm->cover25_in;
            cv_out[nm] = bm->cover25_out;
            nm++;
        }
        double vin = peak_speed(ti, T0, T1, in->frame_time), vout = peak_speed(to, T0, T1, in->frame_time);
        double cap = fmin(lr->ceiling * vin, fmax(lr->limit_mps, vin));
        if (lr->ceiling > 0 && vout > cap * 1.001 + 1e-3) lm->n_over_ceiling++;
        /* Boundary poses: the limb and everything below it at the block's boundary frames. */
        for (int e = 0; e < 2; e++) {
            int f = e ? T1 : T0;
            for (int j = 0; j < J; j++) {
                int below = 0;
                for (int q = j; q >= 0 && !below; q = in->skel.parent[q]) below = q == lr->limb.mid;
                if (below) *bound_err = fmax(*bound_err, d3(&pi[((size_t)f * J + j) * 3], &po[((size_t)f * J + j) * 3]));
            }
        }
    }
    lm->n_motion_blocks = nm;
    lm->median_peak_in = median(pk_in, nm);
    lm->median_peak_out = median(pk_out, nm);
    lm->median_cover25_in = median(cv_in, nm);
    lm->median_cover25_out = median(cv_out, nm);
}

kire_status kire_emphasis_measure(const kire_emphasis_report *rep, const kire_motion *out, kire_emphasis_metrics *m,
                                  kire_error *err)
{
    memset(m, 0, sizeof *m);
    const kire_motion *in = &rep->base;
    const int J = in->skel.n_joints, F = in->n_frames;
    if (out->n_frames != F || out->skel.n_joints != J)
        return kire_error_set(err, KIRE_ERR_ARG, "metrics need the output on the input's frames and skeleton");
    size_t nfj = (size_t)F * J;
    float *pi = malloc(nfj * 3 * sizeof(float)), *po = malloc(nfj * 3 * sizeof(float));
    float *ti = malloc((size_t)F * 3 * sizeof(float)), *to = malloc((size_t)F * 3 * sizeof(float));
    float *rec = malloc((size_t)F * 3 * sizeof(float));
    double *buf = malloc((size_t)(F + 1) * 4 * sizeof(double));
    kire_status st = KIRE_OK;
    if (!pi || !po || !ti || !to || !rec || !buf || kire_motion_fk(in, pi, NULL) || kire_motion_fk(out, po, NULL)) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto done;
    }
    for (size_t i = 0; i < nfj; i++) m->max_strength_change_m = fmax(m->max_strength_change_m, d3(&pi[i * 3], &po[i * 3]));
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        const kire_limb_report *lr = &rep->limb[l];
        kire_limb_metrics *lm = &m->limb[l];
        if (!lr->found) continue;
        const kire_blocks *b = &lr->blocks;
        kire_limb_trajectory(in, pi, &lr->limb, lr->is_hand, ti);
        kire_limb_trajectory(out, po, &lr->limb, lr->is_hand, to);
        kire_blocks_reconstruct(b, F, rec);
        double se = 0;
        for (int f = 0; f < F; f++) {
            double d = d3(&rec[(size_t)f * 3], &ti[(size_t)f * 3]);
            se += d * d;
        }
        lm->reconstruction_rms_mm = 1000 * sqrt(se / F);
        lm->n_blocks = b->n_blocks;
        lm->block = calloc((size_t)b->n_blocks + 1, sizeof *lm->block);
        if (!lm->block) {
            kire_emphasis_metrics_free(m);
            st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
            goto done;
        }
        lm->peak_speed_in = peak_speed(ti, 0, F - 1, in->frame_time);
        lm->peak_speed_out = peak_speed(to, 0, F - 1, in->frame_time);
        measure_blocks(lr, in, pi, po, ti, to, lm, buf, &m->boundary_pose_error_m);
        measure_path(b, ti, to, F, lm, buf);
        measure_movements(ti, to, F, in->frame_time, lm, buf);
    }
    /* Bone lengths. */
    for (int j = 0; j < J; j++) {
        int p = in->skel.parent[j];
        if (p < 0) continue;
        for (int f = 0; f < F; f++) {
            size_t a = (size_t)f * J + j, c = (size_t)f * J + p;
            double li = d3(&pi[a * 3], &pi[c * 3]), lo = d3(&po[a * 3], &po[c * 3]);
            m->bone_length_change_m = fmax(m->bone_length_change_m, fabs(li - lo));
        }
    }
    /* Foot sliding during contacts: contact = the input foot low (within 3 cm of its
     * lowest) and slow (under 1 cm per frame at 30 fps). */
    double slide_in = 0, slide_out = 0;
    int contacts = 0;
    for (int l = KIRE_LIMB_LEFT_FOOT; l <= KIRE_LIMB_RIGHT_FOOT; l++) {
        if (!rep->limb[l].found) continue;
        int e = rep->limb[l].limb.end;
        double *h = buf;
        for (int f = 0; f < F; f++) h[f] = pi[((size_t)f * J + e) * 3 + 1];
        qsort(h, (size_t)F, sizeof *h, cmpd);
        double floor_y = h[F / 20];
        double vmax = 0.01 * (30.0 * in->frame_time);
        for (int f = 1; f < F; f++) {
            const float *a = &pi[((size_t)f * J + e) * 3], *a0 = &pi[((size_t)(f - 1) * J + e) * 3];
            const float *c = &po[((size_t)f * J + e) * 3], *c0 = &po[((size_t)(f - 1) * J + e) * 3];
            double vi = hypot(a[0] - a0[0], a[2] - a0[2]), vo = hypot(c[0] - c0[0], c[2] - c0[2]);
            if (a[1] < floor_y + 0.03 && vi < vmax) {
                slide_in += vi;
                slide_out += vo;
                contacts++;
            }
        }
    }
    m->foot_slide_in_mm = contacts ? 1000 * slide_in / contacts : 0;
    m->foot_slide_out_mm = contacts ? 1000 * slide_out / contacts : 0;
done:
    free(pi);
    free(po);
    free(ti);
    free(to);
    free(rec);
    free(buf);
    return st;
}
