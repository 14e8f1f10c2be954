/*
 * keys.c — an every-frame VMD turned into an animator's keyframes: keys at
 * the motion blocks' control points (the seed's own keyframes), each with
 * the Bezier curves of its interval fitted to the motion between them, so
 * the snap lives in the curves as animators draw them; an interval the
 * curves cannot follow closely enough is split at its worst frame.
 *
 * VMD gives one curve per position axis and one for the rotation's slerp
 * parameter, each (0,0) (x1,y1) (x2,y2) (1,1) with bytes 0..127. A curve is
 * fitted to the interval's progress (for a rotation: the angle from the
 * first key over the angle between the two keys) by coordinate descent on
 * the four bytes, steps 32 down to 1.
 */
#include "kire/mmd.h"
#include "mmd_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void kire_vmd_reduce_opts_default(kire_vmd_reduce_opts *o)
{
    o->rot_tol_deg = 0.5;
    o->pos_tol = 0.02;
}

/* y of a curve with bytes p[4] = x1, y1, x2, y2 at x in [0, 1]: s with x(s) = x by
 * Newton's steps from s = x (x(s) is monotone for x1, x2 in [0, 1]), bisection where
 * a step would leave the bracket. */
static double curve_y(const int p[4], double x)
{
    double x1 = p[0] / 127.0, y1 = p[1] / 127.0, x2 = p[2] / 127.0, y2 = p[3] / 127.0, lo = 0, hi = 1, s = x;
    for (int it = 0; it < 12; it++) {
        double u = 1 - s, xs = 3 * u * u * s * x1 + 3 * u * s * s * x2 + s * s * s - x;
        if (fabs(xs) < 1e-7) break;
        if (xs < 0) lo = s;
        else hi = s;
        double d = 3 * u * u * x1 + 6 * u * s * (x2 - x1) + 3 * s * s * (1 - x2), ns = d > 1e-9 ? s - xs / d : -1;
        s = ns > lo && ns < hi ? ns : 0.5 * (lo + hi);
    }
    double u = 1 - s;
    return 3 * u * u * s * y1 + 3 * u * s * s * y2 + s * s * s;
}

static double curve_err(const int p[4], const double *x, const double *y, int n)
{
    double e = 0;
    for (int i = 0; i < n; i++) {
        double d = curve_y(p, x[i]) - y[i];
        e += d * d;
    }
    return e;
}

/* The curve through (x[i], y[i]) (x in (0, 1)): bytes into p. */
static void fit_curve(const double *x, const double *y, int n, int p[4])
{
    p[0] = 20, p[1] = 20, p[2] = 107, p[3] = 107;
    if (n == 0) return;
    double best = curve_err(p, x, y, n);
    for (int step = 32; step >= 1; step /= 2)
        for (int improved = 1; improved;) {
            improved = 0;
            for (int k = 0; k < 4; k++)
                for (int d = -1; d <= 1; d += 2) {
                    int q[4] = {p[0], p[1], p[2], p[3]};
                    q[k] += d * step;
                    if (q[k] < 0 || q[k] > 127) continue;
                    double e = curve_err(q, x, y, n);
                    if (e < best - 1e-12) {
                        best = e;
                        memcpy(p, q, sizeof q);
                        improved = 1;
                    }
                }
        }
}

/* Channel c's curve into a block written as MikuMikuDance does (kire_vmd_interp_linear):
 * row 0 interleaves the channels at c, 4 + c, 8 + c, 12 + c; rows 1-3 are it shifted. */
static void put_curve(uint8_t *interp, int c, const int p[4])
{
    uint8_t row0[16];
    memcpy(row0, interp, 16);
    row0[c] = (uint8_t)p[0], row0[4 + c] = (uint8_t)p[1], row0[8 + c] = (uint8_t)p[2], row0[12 + c] = (uint8_t)p[3];
    static const uint8_t pad[3] = {1, 0, 0};
    for (int r = 0; r < 4; r++)
        for (int b = 0; b < 16; b++) interp[16 * r + b] = b + r < 16 ? row0[b + r] : pad[b + r - 16];
}

static double quat_angle(const float *a, const float *b)
{
    double d = fabs((double)a[0] * b[0] + (double)a[1] * b[1] + (double)a[2] * b[2] + (double)a[3] * b[3]);
    return 2 * acos(d > 1 ? 1 : d);
}

/* One bone's every-frame values (MMD axes): pos[F][3], rot[F][4] (w x y z). */
typedef struct track {
    int F;
    float (*pos)[3], (*rot)[4];
} track;

/* Fits the interval a..b of a track: its curves into interp; returns the frame where
 * the curves miss most (relative to the tolerances), or -1 if they are within them. */
static int fit_interval(const track *t, int a, int b, const kire_vmd_reduce_opts *o, uint8_t *interp, double *buf)
{
    /* The curves are fitted to at most 32 of the interval's frames, evenly spread; the miss is checked on all. */
    const int inner = b - a - 1, n = inner < 32 ? inner : 32;
    double *x = buf, *y = buf + n + 1;
    memcpy(interp, kire_vmd_interp_linear, 64);
    int p[4];
    for (int c = 0; c < 4; c++) {
        double span = c < 3 ? t->pos[b][c] - t->pos[a][c] : quat_angle(t->rot[a], t->rot[b]);
        if (fabs(span) < 1e-6) continue;
        for (int i = 0; i < n; i++) {
            int f = a + 1 + (int)((long)i * inner / n);
            x[i] = (double)(f - a) / (b - a);
            y[i] = c < 3 ? (t->pos[f][c] - t->pos[a][c]) / span : quat_angle(t->rot[a], t->rot[f]) / span;
        }
        fit_curve(x, y, n, p);
        put_curve(interp, c, p);
    }
    /* Where do the curves miss most? */
    int worst = -1;
    double worst_e = 1;
    float qa[4], qb[4], q[4];
    memcpy(qa, t->rot[a], sizeof qa);
    memcpy(qb, t->rot[b], sizeof qb);
    for (int f = a + 1; f < b; f++) {
        double u = (double)(f - a) / (b - a), e = 0;
        for (int c = 0; c < 3; c++) {
            double v = t->pos[a][c] + (t->pos[b][c] - t->pos[a][c]) * kire_vmd_bezier(interp, c, u);
            e = fmax(e, fabs(v - t->pos[f][c]) / o->pos_tol);
        }
        kire_quat_slerp(qa, qb, (float)kire_vmd_bezier(interp, 3, u), q);
        e = fmax(e, quat_angle(q, t->rot[f]) * 180 / M_PI / o->rot_tol_deg);
        if (e > worst_e) worst_e = e, worst = f;
    }
    return worst;
}

static int cmp_int(const void *a, const void *b) { return *(const int *)a - *(const int *)b; }

/* Keys for one track: the frames in keys[0..nk) (sorted, first 0 and last F-1) plus the splits. */
static kire_status reduce_track(const track *t, const int *frames, int nk, const kire_vmd_reduce_opts *o,
                                const kire_vmd_bone_key *proto, kire_vmd *out, int *cap, double *buf, kire_error *err)
{
    int *k = malloc((size_t)t->F * sizeof(int)), n = 0;
    unsigned char *is_key = calloc((size_t)t->F, 1);
    uint8_t (*interp)[64] = malloc((size_t)t->F * 64);
    if (!k || !is_key || !interp) {
        free(k);
        free(is_key);
        free(interp);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    for (int i = 0; i < nk; i++)
        if (frames[i] >= 0 && frames[i] < t->F) is_key[frames[i]] = 1;
    is_key[0] = is_key[t->F - 1] = 1;
    for (int f = 0; f < t->F; f++)
        if (is_key[f]) k[n++] = f;
    /* Split every interval the curves miss until none does. */
    for (int i = 0; i + 1 < n;) {
        int w = k[i + 1] - k[i] > 1 ? fit_interval(t, k[i], k[i + 1], o, interp[k[i + 1]], buf) : -1;
        if (k[i + 1] - k[i] <= 1) memcpy(interp[k[i + 1]], kire_vmd_interp_linear, 64);
        if (w < 0) {
            i++;
            continue;
        }
        memmove(&k[i + 2], &k[i + 1], (size_t)(n - i - 1) * sizeof(int));
        k[i + 1] = w;
        n++;
    }
    kire_status st = KIRE_OK;
    if (out->n_bone_keys + n > *cap) {
        int nc = (out->n_bone_keys + n) * 2;
        kire_vmd_bone_key *nb = realloc(out->bone_keys, (size_t)nc * sizeof *nb);
        if (!nb) st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        else out->bone_keys = nb, *cap = nc;
    }
    for (int i = 0; i < n && !st; i++) {
        kire_vmd_bone_key *key = &out->bone_keys[out->n_bone_keys++];
        *key = *proto;
        key->frame = (uint32_t)k[i];
        memcpy(key->pos, t->pos[k[i]], sizeof key->pos);
        const float *q = t->rot[k[i]];
        key->rot[0] = q[1], key->rot[1] = q[2], key->rot[2] = q[3], key->rot[3] = q[0];
        memcpy(key->interp, i ? interp[k[i]] : kire_vmd_interp_linear, 64);
    }
    free(k);
    free(is_key);
    free(interp);
    return st;
}

kire_status kire_vmd_reduce(const kire_mmd_model *model, const kire_vmd *in, const int *frames, const int *frame_bone,
                            int n_frames, const kire_vmd_reduce_opts *opts, kire_vmd *out, kire_error *err)
{
    memset(out, 0, sizeof *out);
    kire_vmd_reduce_opts o;
    if (opts) o = *opts;
    else kire_vmd_reduce_opts_default(&o);
    bone_keys bk = {0};
    kire_status st = kire_mmd_index_keys(model, in, &bk, err);
    if (st) return st;
    uint32_t last = 0;
    for (int i = 0; i < in->n_bone_keys; i++) last = in->bone_keys[i].frame > last ? in->bone_keys[i].frame : last;
    const int F = (int)last + 1;
    int *fr = malloc(((size_t)n_frames + 1) * sizeof(int)), cap = 0;
    track t = {F, malloc((size_t)F * sizeof *t.pos), malloc((size_t)F * sizeof *t.rot)};
    double *buf = malloc((size_t)(2 * F + 4) * sizeof(double));
    if (!fr || !t.pos || !t.rot || !buf) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto done;
    }
    for (int b = 0; b < model->n_bones && !st; b++) {
        if (!bk.count[b]) continue;
        if (bk.count[b] < F) { /* a bone with keyframes of its own (not every frame) keeps them */
            if (out->n_bone_keys + bk.count[b] > cap) {
                int nc = (out->n_bone_keys + bk.count[b]) * 2;
                kire_vmd_bone_key *nk = realloc(out->bone_keys, (size_t)nc * sizeof *nk);
                if (!nk) {
                    st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
                    break;
                }
                out->bone_keys = nk, cap = nc;
            }
            for (int i = 0; i < bk.count[b]; i++) out->bone_keys[out->n_bone_keys++] = in->bone_keys[bk.idx[bk.start[b] + i]];
            continue;
        }
        int nf = 0; /* this bone's frames: those given for it or for every bone */
        for (int i = 0; i < n_frames; i++)
            if (!frame_bone || frame_bone[i] < 0 || frame_bone[i] == b) fr[nf++] = frames[i];
        qsort(fr, (size_t)nf, sizeof(int), cmp_int);
        for (int f = 0; f < F; f++) kire_mmd_eval_bone(in, &bk, b, f, t.pos[f], t.rot[f]);
        st = reduce_track(&t, fr, nf, &o, &in->bone_keys[bk.idx[bk.start[b]]], out, &cap, buf, err);
    }
    /* Keys of bones the model lacks as they were, and the other sections. */
    for (int i = 0; i < in->n_bone_keys && !st; i++) {
        if (kire_mmd_bone_find(model, in->bone_keys[i].name) >= 0) continue;
        if (out->n_bone_keys + 1 > cap) {
            int nc = (out->n_bone_keys + 1) * 2;
            kire_vmd_bone_key *nk = realloc(out->bone_keys, (size_t)nc * sizeof *nk);
            if (!nk) {
                st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
                break;
            }
            out->bone_keys = nk, cap = nc;
        }
        out->bone_keys[out->n_bone_keys++] = in->bone_keys[i];
    }
    if (!st) st = kire_vmd_copy_sections(in, out, err);
done:
    free(fr);
    free(t.pos);
    free(t.rot);
    free(buf);
    kire_mmd_keys_free(&bk);
    if (st) kire_vmd_free(out);
    return st;
}

kire_status kire_vmd_compare(const kire_mmd_model *model, const kire_vmd *a, const kire_vmd *b, double scale, double *max_m,
                             kire_error *err)
{
    *max_m = 0;
    kire_motion ma, mb;
    kire_status st = kire_mmd_to_motion(model, a, scale, &ma, err);
    if (st) return st;
    if ((st = kire_mmd_to_motion(model, b, scale, &mb, err))) {
        kire_motion_free(&ma);
        return st;
    }
    const int J = ma.skel.n_joints, F = ma.n_frames < mb.n_frames ? ma.n_frames : mb.n_frames;
    float *pa = malloc((size_t)ma.n_frames * J * 3 * sizeof(float)), *pb = malloc((size_t)mb.n_frames * J * 3 * sizeof(float));
    if (!pa || !pb || kire_motion_fk(&ma, pa, NULL) || kire_motion_fk(&mb, pb, NULL)) st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    else {
        static const char *const ends[] = {"左手首", "右手首", "左足ＩＫ", "右足ＩＫ", "左足首", "右足首"};
        for (int e = 0; e < 6; e++) {
            int j = kire_skeleton_find(&ma.skel, ends[e]);
            if (j < 0 || (e >= 4 && kire_skeleton_find(&ma.skel, ends[e - 2]) >= 0)) continue; /* ankles: by their IK */
            for (int f = 0; f < F; f++) {
                const float *x = &pa[((size_t)f * J + j) * 3], *y = &pb[((size_t)f * J + j) * 3];
                double d = sqrt((x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]));
                if (d > *max_m) *max_m = d;
            }
        }
    }
    free(pa);
    free(pb);
    kire_motion_free(&ma);
    kire_motion_free(&mb);
    return st;
}

/* The model bones a limb's control points key: its chain by Kire's names or MMD's,
 * the twists between, and for a foot its leg IK. */
static int limb_bones(const kire_mmd_model *m, const char *const names[3], int foot, int side, int *out)
{
    static const char *const kire_names[4][3] = {{"LeftArm", "LeftForeArm", "LeftHand"}, {"RightArm", "RightForeArm", "RightHand"},
                                                 {"LeftUpLeg", "LeftLeg", "LeftFoot"}, {"RightUpLeg", "RightLeg", "RightFoot"}};
    static const char *const mmd_names[4][3] = {{"左腕", "左ひじ", "左手首"}, {"右腕", "右ひじ", "右手首"},
                                                {"左足", "左ひざ", "左足首"}, {"右足", "右ひざ", "右足首"}};
    int limb = 2 * foot + side, n = 0;
    for (int k = 0; k < 3; k++) {
        const char *nm = names[k];
        for (int j = 0; j < 3; j++)
            if (!strcmp(nm, kire_names[limb][j])) nm = mmd_names[limb][j];
        int b = kire_mmd_bone_find(m, nm);
        if (b < 0) continue;
        out[n++] = b;
        for (int p = m->bone[b].parent; p >= 0 && strstr(m->bone[p].name, "捩"); p = m->bone[p].parent) out[n++] = p;
    }
    if (foot) {
        int ik = kire_mmd_bone_find(m, side ? "右足ＩＫ" : "左足ＩＫ"), toe = kire_mmd_bone_find(m, side ? "右つま先ＩＫ" : "左つま先ＩＫ");
        if (ik >= 0) out[n++] = ik;
        if (toe >= 0) out[n++] = toe;
    }
    return n;
}

int kire_mmd_control_frames(const kire_mmd_model *model, const kire_emphasis_report *rep, int *frames, int *bones, int cap)
{
    int n = 0;
    double k = 30 * rep->base.frame_time;
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        const kire_limb_report *lr = &rep->limb[l];
        if (!lr->found || !lr->cp_new_frame) continue;
        const char *names[3] = {rep->base.skel.name[lr->limb.root], rep->base.skel.name[lr->limb.mid],
                                rep->base.skel.name[lr->limb.end]};
        int lb[16], nb = limb_bones(model, names, l >= 2, l % 2, lb);
        for (int i = 0; i < lr->blocks.n_cp; i++)
            for (int j = 0; j < nb && n < cap; j++) {
                frames[n] = (int)lround(lr->cp_new_frame[i] * k);
                bones[n++] = lb[j];
            }
    }
    return n;
}

kire_status kire_mmd_keyframes(const kire_mmd_model *model, const kire_emphasis_report *rep, double scale, kire_vmd *v,
                               int *every, double *max_m, kire_error *err)
{
    kire_mmd_model std_model;
    kire_status st = KIRE_OK;
    if (!model && (st = kire_mmd_model_standard(&std_model, err))) return st;
    const kire_mmd_model *mm = model ? model : &std_model;
    int cap = 1; /* a limb keys at most its chain, two twists and two IK bones at each control point */
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) cap += rep->limb[l].blocks.n_cp * 8;
    int *frames = malloc((size_t)cap * sizeof(int)), *bones = malloc((size_t)cap * sizeof(int));
    kire_vmd keys;
    memset(&keys, 0, sizeof keys);
    if (!frames || !bones) st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    else {
        int n = kire_mmd_control_frames(mm, rep, frames, bones, cap);
        if (every) *every = v->n_bone_keys;
        st = kire_vmd_reduce(mm, v, frames, bones, n, NULL, &keys, err);
        double worst = 0;
        if (!st) st = kire_vmd_compare(mm, v, &keys, scale, &worst, err);
        if (!st && max_m) *max_m = worst;
        if (!st) {
            kire_vmd_free(v);
            *v = keys;
        } else kire_vmd_free(&keys);
    }
    free(frames);
    free(bones);
    if (!model) kire_mmd_model_free(&std_model);
    return st;
}
