/*
 * fit.c — body landmarks to Kire's skeleton motion: robust constant bone
 * lengths, per-frame joint rotations from the landmark geometry (each bone
 * aimed from its forward-kinematics start at the observed landmark, twist
 * from the limb's bend plane or the hand/head/shoulder lines), the root
 * placed in the world by a pinhole-camera fit of image against world
 * landmarks, resampled to a uniform frame rate, floor under the feet.
 */
#include "kire/fit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *const kire_joint_names[KIRE_J_COUNT] = {
    "Hips", "Spine", "Chest", "Neck", "Head",
    "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
    "RightShoulder", "RightArm", "RightForeArm", "RightHand",
    "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
    "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"};

static const int kire_parent[KIRE_J_COUNT] = {-1, 0, 1, 2, 3, 2, 5, 6, 7, 2, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19};

/* BlazePose landmark indices. */
enum {
    BP_NOSE = 0, BP_LEAR = 7, BP_REAR = 8, BP_LSH = 11, BP_RSH = 12, BP_LEL = 13, BP_REL = 14, BP_LWR = 15,
    BP_RWR = 16, BP_LPINKY = 17, BP_RPINKY = 18, BP_LINDEX = 19, BP_RINDEX = 20, BP_LHIP = 23, BP_RHIP = 24,
    BP_LKNEE = 25, BP_RKNEE = 26, BP_LANK = 27, BP_RANK = 28, BP_LHEEL = 29, BP_RHEEL = 30, BP_LTOE = 31, BP_RTOE = 32
};

void kire_fit_opts_default(kire_fit_opts *o)
{
    o->fov_deg = 60.0;
    o->root_motion = 1;
    o->root_smooth = 0.2;
    o->fps = 0;
}

/* ---- small vector helpers (double precision) ---- */
typedef struct { double x, y, z; } v3;
static v3 V(double x, double y, double z) { v3 r = {x, y, z}; return r; }
static v3 add(v3 a, v3 b) { return V(a.x + b.x, a.y + b.y, a.z + b.z); }
static v3 sub(v3 a, v3 b) { return V(a.x - b.x, a.y - b.y, a.z - b.z); }
static v3 mul(v3 a, double s) { return V(a.x * s, a.y * s, a.z * s); }
static double dot(v3 a, v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static v3 cross(v3 a, v3 b) { return V(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x); }
static double len(v3 a) { return sqrt(dot(a, a)); }
static v3 unit(v3 a)
{
    double l = len(a);
    return l > 1e-12 ? mul(a, 1.0 / l) : V(0, 0, 0);
}
static v3 mid(v3 a, v3 b) { return mul(add(a, b), 0.5); }

typedef struct { double m[3][3]; } m3;
static v3 mv(const m3 *R, v3 v)
{
    return V(R->m[0][0] * v.x + R->m[0][1] * v.y + R->m[0][2] * v.z, R->m[1][0] * v.x + R->m[1][1] * v.y + R->m[1][2] * v.z,
             R->m[2][0] * v.x + R->m[2][1] * v.y + R->m[2][2] * v.z);
}

/* Rotation taking the rest frame (d0 primary, s0 secondary) onto (d, s). */
static m3 align(v3 d0, v3 s0, v3 d, v3 s)
{
    v3 a1 = unit(d0), b1 = unit(d);
    if (len(b1) == 0) b1 = a1;
    v3 a2 = unit(sub(s0, mul(a1, dot(s0, a1))));
    v3 b2 = unit(sub(s, mul(b1, dot(s, b1))));
    if (len(b2) == 0) { /* secondary parallel to primary: any perpendicular */
        v3 t = fabs(b1.x) < 0.9 ? V(1, 0, 0) : V(0, 1, 0);
        b2 = unit(sub(t, mul(b1, dot(t, b1))));
    }
    v3 a3 = cross(a1, a2), b3 = cross(b1, b2);
    m3 R;
    double A[3][3] = {{a1.x, a2.x, a3.x}, {a1.y, a2.y, a3.y}, {a1.z, a2.z, a3.z}};
    double B[3][3] = {{b1.x, b2.x, b3.x}, {b1.y, b2.y, b3.y}, {b1.z, b2.z, b3.z}};
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) R.m[r][c] = B[r][0] * A[c][0] + B[r][1] * A[c][1] + B[r][2] * A[c][2];
    return R;
}

static m3 mt(const m3 *A) /* transpose */
{
    m3 T;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) T.m[r][c] = A->m[c][r];
    return T;
}
static m3 mm(const m3 *A, const m3 *B)
{
    m3 C;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) C.m[r][c] = A->m[r][0] * B->m[0][c] + A->m[r][1] * B->m[1][c] + A->m[r][2] * B->m[2][c];
    return C;
}

/* ---- landmarks in Kire's axes ---- */
/* BlazePose world: x right, y down, z away from the camera -> X right, Y up, Z toward the camera. */
static v3 lmw(const kire_landmarks *lm, int f, int k)
{
    const float *w = &lm->world[((size_t)f * KIRE_POSE_N + k) * 3];
    return V(w[0], -w[1], -w[2]);
}
static double vis(const kire_landmarks *lm, int f, int k) { return lm->image[((size_t)f * KIRE_POSE_N + k) * 5 + 3]; }

typedef kire_body bones;

void kire_body_default(kire_body *b)
{
    b->hip_half = 0.095;
    b->torso = 0.50;
    b->neck_head = 0.15;
    b->shoulder_half = 0.18;
    b->upper_arm = 0.29;
    b->forearm = 0.26;
    b->hand = 0.08;
    b->thigh = 0.43;
    b->shin = 0.42;
    b->foot = 0.16;
    b->ankle_height = 0.08;
}

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Median distance between two landmark sets over confidently seen frames. */
static double median_len(const kire_landmarks *lm, const int *fr, int n, int a1, int a2, int b1, int b2, double *buf)
{
    int m = 0;
    for (int pass = 0; pass < 2 && m < 3; pass++) {
        m = 0;
        for (int i = 0; i < n; i++) {
            int f = fr[i];
            double v = fmin(fmin(vis(lm, f, a1), vis(lm, f, a2)), fmin(vis(lm, f, b1), vis(lm, f, b2)));
            if (pass == 0 && v < 0.5) continue;
            buf[m++] = len(sub(mid(lmw(lm, f, a1), lmw(lm, f, a2)), mid(lmw(lm, f, b1), lmw(lm, f, b2))));
        }
    }
    if (m == 0) return 0;
    qsort(buf, (size_t)m, sizeof *buf, cmpd);
    return buf[m / 2];
}

static void estimate_bones(const kire_landmarks *lm, const int *fr, int n, bones *b, double *buf)
{
    /* Left and right are averaged: characters are symmetric. */
#define SYM(l1, l2, r1, r2) 0.5 * (median_len(lm, fr, n, l1, l1, l2, l2, buf) + median_len(lm, fr, n, r1, r1, r2, r2, buf))
    b->hip_half = 0.5 * median_len(lm, fr, n, BP_LHIP, BP_LHIP, BP_RHIP, BP_RHIP, buf);
    b->shoulder_half = 0.5 * median_len(lm, fr, n, BP_LSH, BP_LSH, BP_RSH, BP_RSH, buf);
    b->torso = median_len(lm, fr, n, BP_LHIP, BP_RHIP, BP_LSH, BP_RSH, buf);
    b->neck_head = median_len(lm, fr, n, BP_LSH, BP_RSH, BP_LEAR, BP_REAR, buf);
    b->upper_arm = SYM(BP_LSH, BP_LEL, BP_RSH, BP_REL);
    b->forearm = SYM(BP_LEL, BP_LWR, BP_REL, BP_RWR);
    b->thigh = SYM(BP_LHIP, BP_LKNEE, BP_RHIP, BP_RKNEE);
    b->shin = SYM(BP_LKNEE, BP_LANK, BP_RKNEE, BP_RANK);
    b->foot = SYM(BP_LANK, BP_LTOE, BP_RANK, BP_RTOE);
    b->ankle_height = SYM(BP_LANK, BP_LHEEL, BP_RANK, BP_RHEEL);
    /* hand: wrist to the middle of index and pinky knuckles */
    b->hand = 0.5 * (median_len(lm, fr, n, BP_LWR, BP_LWR, BP_LINDEX, BP_LPINKY, buf) +
                     median_len(lm, fr, n, BP_RWR, BP_RWR, BP_RINDEX, BP_RPINKY, buf));
#undef SYM
    /* Guard against degenerate estimates (a body part never seen). */
    double s = b->torso > 0.2 ? b->torso / 0.5 : 1.0;
    if (b->torso < 0.2) b->torso = 0.5;
    if (b->hip_half < 0.03) b->hip_half = 0.09 * s;
    if (b->shoulder_half < 0.05) b->shoulder_half = 0.17 * s;
    if (b->neck_head < 0.05) b->neck_head = 0.15 * s;
    if (b->upper_arm < 0.1) b->upper_arm = 0.28 * s;
    if (b->forearm < 0.1) b->forearm = 0.25 * s;
    if (b->hand < 0.03) b->hand = 0.08 * s;
    if (b->thigh < 0.15) b->thigh = 0.42 * s;
    if (b->shin < 0.15) b->shin = 0.40 * s;
    if (b->foot < 0.05) b->foot = 0.15 * s;
    if (b->ankle_height < 0.02 || b->ankle_height > 0.2) b->ankle_height = 0.07 * s;
}

/* Rest-pose geometry shared by the skeleton and the solver. */
#define SPINE_F 0.12
#define CHEST_F 0.33
#define NECK_F 0.55
#define CLAV_IN 0.2   /* clavicle start, as a fraction of half the shoulder width */
static v3 foot_dir0(void) { return unit(V(0, -0.45, 1)); }

static void build_skeleton(const bones *b, kire_skeleton *s)
{
    for (int j = 0; j < KIRE_J_COUNT; j++) {
        snprintf(s->name[j], KIRE_NAME_MAX, "%s", kire_joint_names[j]);
        s->parent[j] = kire_parent[j];
        s->n_channels[j] = 3;
        s->channel[j][0] = KIRE_CH_ZROT;
        s->channel[j][1] = KIRE_CH_XROT;
        s->channel[j][2] = KIRE_CH_YROT;
    }
    s->n_channels[0] = 6;
    static const uint8_t root_ch[6] = {KIRE_CH_XPOS, KIRE_CH_YPOS, KIRE_CH_ZPOS, KIRE_CH_ZROT, KIRE_CH_XROT, KIRE_CH_YROT};
    memcpy(s->channel[0], root_ch, 6);
#define SET(j, x, y, z) (s->offset[j][0] = (float)(x), s->offset[j][1] = (float)(y), s->offset[j][2] = (float)(z))
    double clav = b->shoulder_half * (1 - CLAV_IN);
    SET(KIRE_J_HIPS, 0, 0, 0);
    SET(KIRE_J_SPINE, 0, SPINE_F * b->torso, 0);
    SET(KIRE_J_CHEST, 0, CHEST_F * b->torso, 0);
    SET(KIRE_J_NECK, 0, NECK_F * b->torso, 0);
    SET(KIRE_J_HEAD, 0, b->neck_head, 0);
    SET(KIRE_J_LSHOULDER, CLAV_IN * b->shoulder_half, 0.9 * NECK_F * b->torso, 0);
    SET(KIRE_J_LARM, clav, 0, 0);
    SET(KIRE_J_LFOREARM, b->upper_arm, 0, 0);
    SET(KIRE_J_LHAND, b->forearm, 0, 0);
    SET(KIRE_J_RSHOULDER, -CLAV_IN * b->shoulder_half, 0.9 * NECK_F * b->torso, 0);
    SET(KIRE_J_RARM, -clav, 0, 0);
    SET(KIRE_J_RFOREARM, -b->upper_arm, 0, 0);
    SET(KIRE_J_RHAND, -b->forearm, 0, 0);
    SET(KIRE_J_LUPLEG, b->hip_half, 0, 0);
    SET(KIRE_J_LLEG, 0, -b->thigh, 0);
    SET(KIRE_J_LFOOT, 0, -b->shin, 0);
    SET(KIRE_J_RUPLEG, -b->hip_half, 0, 0);
    SET(KIRE_J_RLEG, 0, -b->thigh, 0);
    SET(KIRE_J_RFOOT, 0, -b->shin, 0);
    v3 fd = foot_dir0();
    SET(KIRE_J_LTOE, fd.x * 0.75 * b->foot, fd.y * 0.75 * b->foot, fd.z * 0.75 * b->foot);
    SET(KIRE_J_RTOE, fd.x * 0.75 * b->foot, fd.y * 0.75 * b->foot, fd.z * 0.75 * b->foot);
#undef SET
    memset(s->has_end, 0, KIRE_J_COUNT);
    s->has_end[KIRE_J_HEAD] = s->has_end[KIRE_J_LHAND] = s->has_end[KIRE_J_RHAND] = 1;
    s->has_end[KIRE_J_LTOE] = s->has_end[KIRE_J_RTOE] = 1;
    s->end_offset[KIRE_J_HEAD][1] = (float)(0.9 * b->neck_head);
    s->end_offset[KIRE_J_LHAND][0] = (float)b->hand;
    s->end_offset[KIRE_J_RHAND][0] = (float)-b->hand;
    for (int c = 0; c < 3; c++) {
        float e = (float)((c == 0 ? fd.x : c == 1 ? fd.y : fd.z) * 0.25 * b->foot);
        s->end_offset[KIRE_J_LTOE][c] = e;
        s->end_offset[KIRE_J_RTOE][c] = e;
    }
}

/* Bend-plane normal of a limb, blended toward a fallback when the limb is straight. */
static v3 bend_normal(v3 a, v3 b, v3 fallback)
{
    v3 n = cross(a, b);
    double sn = len(n) / fmax(len(a) * len(b), 1e-12);
    double w = (sn - 0.12) / 0.2;
    w = w < 0 ? 0 : (w > 1 ? 1 : w);
    v3 r = add(mul(unit(n), w), mul(unit(fallback), 1 - w));
    return len(r) > 1e-9 ? unit(r) : unit(fallback);
}

typedef struct solver_state {
    int have_prev;
    v3 prev_ref[KIRE_J_COUNT]; /* world twist references of the previous frame */
} solver_state;

/* Solves world rotations W[j] for one frame of hip-centred targets. */
static void solve_frame(const kire_landmarks *lm, int f, const kire_skeleton *s, solver_state *st, m3 *W)
{
    v3 P[KIRE_J_COUNT];
    v3 lhip = lmw(lm, f, BP_LHIP), rhip = lmw(lm, f, BP_RHIP), H = mid(lhip, rhip);
    v3 lsh = lmw(lm, f, BP_LSH), rsh = lmw(lm, f, BP_RSH), S = mid(lsh, rsh);
    v3 lear = lmw(lm, f, BP_LEAR), rear = lmw(lm, f, BP_REAR), HC = mid(lear, rear), nose = lmw(lm, f, BP_NOSE);
#define OFF(j) V(s->offset[j][0], s->offset[j][1], s->offset[j][2])
#define CHILD(j, c) (P[c] = add(P[j], mv(&W[j], OFF(c))))
    P[KIRE_J_HIPS] = H;
    W[KIRE_J_HIPS] = align(V(1, 0, 0), V(0, 1, 0), sub(lhip, rhip), sub(S, H));
    CHILD(KIRE_J_HIPS, KIRE_J_SPINE);
    v3 lateral = add(unit(sub(lhip, rhip)), unit(sub(lsh, rsh)));
    W[KIRE_J_SPINE] = align(V(0, 1, 0), V(1, 0, 0), sub(S, P[KIRE_J_SPINE]), lateral);
    CHILD(KIRE_J_SPINE, KIRE_J_CHEST);
    W[KIRE_J_CHEST] = align(V(0, 1, 0), V(1, 0, 0), sub(S, P[KIRE_J_CHEST]), sub(lsh, rsh));
    CHILD(KIRE_J_CHEST, KIRE_J_NECK);
    W[KIRE_J_NECK] = align(V(0, 1, 0), V(1, 0, 0), sub(HC, P[KIRE_J_NECK]), sub(lear, rear));
    CHILD(KIRE_J_NECK, KIRE_J_HEAD);
    W[KIRE_J_HEAD] = align(V(1, 0, 0), V(0, 0, 1), sub(lear, rear), sub(nose, HC));
    v3 chest_fwd = mv(&W[KIRE_J_CHEST], V(0, 0, 1));
    for (int side = 0; side < 2; side++) {
        int sh = side ? KIRE_J_RSHOULDER : KIRE_J_LSHOULDER, arm = sh + 1, fore = sh + 2, hand = sh + 3;
        double sx = side ? -1 : 1;
        v3 t_sh = side ? rsh : lsh, t_el = lmw(lm, f, side ? BP_REL : BP_LEL), t_wr = lmw(lm, f, side ? BP_RWR : BP_LWR);
        v3 t_ix = lmw(lm, f, side ? BP_RINDEX : BP_LINDEX), t_pk = lmw(lm, f, side ? BP_RPINKY : BP_LPINKY);
        CHILD(KIRE_J_CHEST, sh);
        W[sh] = align(V(sx, 0, 0), V(0, 0, 1), sub(t_sh, P[sh]), chest_fwd);
        CHILD(sh, arm);
        v3 n0 = V(0, -sx, 0); /* elbow hinge axis at rest */
        v3 fb = st->have_prev ? st->prev_ref[arm] : mv(&W[sh], n0);
        v3 n = bend_normal(sub(t_el, t_sh), sub(t_wr, t_el), fb);
        st->prev_ref[arm] = n;
        W[arm] = align(V(sx, 0, 0), n0, sub(t_el, P[arm]), n);
        CHILD(arm, fore);
        W[fore] = align(V(sx, 0, 0), n0, sub(t_wr, P[fore]), n);
        CHILD(fore, hand);
        W[hand] = align(V(sx, 0, 0), V(0, 0, 1), sub(mid(t_ix, t_pk), P[hand]), sub(t_ix, t_pk));
    }
    for (int side = 0; side < 2; side++) {
        int up = side ? KIRE_J_RUPLEG : KIRE_J_LUPLEG, leg = up + 1, foot = up + 2, toe = up + 3;
        v3 t_hip = side ? rhip : lhip, t_kn = lmw(lm, f, side ? BP_RKNEE : BP_LKNEE);
        v3 t_an = lmw(lm, f, side ? BP_RANK : BP_LANK), t_toe = lmw(lm, f, side ? BP_RTOE : BP_LTOE);
        CHILD(KIRE_J_HIPS, up);
        v3 fb = st->have_prev ? st->prev_ref[up] : mv(&W[KIRE_J_HIPS], V(1, 0, 0));
        v3 n = bend_normal(sub(t_kn, t_hip), sub(t_an, t_kn), fb);
        st->prev_ref[up] = n;
        W[up] = align(V(0, -1, 0), V(1, 0, 0), sub(t_kn, P[up]), n);
        CHILD(up, leg);
        W[leg] = align(V(0, -1, 0), V(1, 0, 0), sub(t_an, P[leg]), n);
        CHILD(leg, foot);
        W[foot] = align(foot_dir0(), V(1, 0, 0), sub(t_toe, P[foot]), mv(&W[leg], V(1, 0, 0)));
        CHILD(foot, toe);
        W[toe] = W[foot];
    }
#undef OFF
#undef CHILD
    st->have_prev = 1;
}

/* Camera-frame hip position (x right, y down, z forward; m) from image vs world landmarks. */
static int solve_root(const kire_landmarks *lm, int f, double focal, double cx, double cy, double T[3])
{
    double A[3][3] = {{0}}, b[3] = {0};
    int used = 0;
    for (int k = 0; k < KIRE_POSE_N; k++) {
        const float *im = &lm->image[((size_t)f * KIRE_POSE_N + k) * 5];
        const float *w = &lm->world[((size_t)f * KIRE_POSE_N + k) * 3];
        double wt = im[3];
        if (wt < 0.5) continue;
        double du = im[0] - cx, dv = im[1] - cy;
        double rows[2][3] = {{focal, 0, -du}, {0, focal, -dv}};
        double rhs[2] = {du * w[2] - focal * w[0], dv * w[2] - focal * w[1]};
        for (int r = 0; r < 2; r++)
            for (int i = 0; i < 3; i++) {
                b[i] += wt * rows[r][i] * rhs[r];
                for (int j = 0; j < 3; j++) A[i][j] += wt * rows[r][i] * rows[r][j];
            }
        used++;
    }
    if (used < 4) return 0;
    /* Solve the 3x3 system by Cramer's rule. */
    double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                 A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    if (fabs(det) < 1e-12) return 0;
    for (int c = 0; c < 3; c++) {
        double M[3][3];
        memcpy(M, A, sizeof M);
        for (int r = 0; r < 3; r++) M[r][c] = b[r];
        T[c] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / det;
    }
    return T[2] > 0.1;
}

/* Zero-phase smoothing of a series sampled at times t: a Gaussian-weighted
 * local linear fit (keeps steady motion unbiased, also at the clip's ends). */
static void gauss_smooth(const double *t, double *x, int n, double sigma, double *tmp)
{
    if (sigma <= 0 || n < 3) return;
    int lo = 0;
    for (int i = 0; i < n; i++) {
        while (t[i] - t[lo] > 3 * sigma) lo++;
        double s0 = 0, s1 = 0, s2 = 0, sx = 0, stx = 0;
        for (int k = lo; k < n && t[k] - t[i] < 3 * sigma; k++) {
            double d = t[k] - t[i], g = exp(-0.5 * d * d / (sigma * sigma));
            s0 += g;
            s1 += g * d;
            s2 += g * d * d;
            sx += g * x[k];
            stx += g * d * x[k];
        }
        double det = s0 * s2 - s1 * s1;
        tmp[i] = det > 1e-12 * s0 * s0 ? (sx * s2 - stx * s1) / det : sx / s0;
    }
    memcpy(x, tmp, (size_t)n * sizeof *x);
}

kire_status kire_skeleton_make(const kire_body *b, kire_skeleton *s, kire_error *err)
{
    kire_status st = kire_skeleton_alloc(s, KIRE_J_COUNT, err);
    if (st) return st;
    build_skeleton(b, s);
    return KIRE_OK;
}

void kire_fit_project(const kire_fit_info *info, const float p[3], float px[2])
{
    double cxm = p[0] - info->cam_pos[0], cym = -(p[1] - info->cam_pos[1]), czm = -(p[2] - info->cam_pos[2]);
    if (czm < 1e-3) czm = 1e-3;
    px[0] = (float)(info->focal_px * cxm / czm + info->cx);
    px[1] = (float)(info->focal_px * cym / czm + info->cy);
}

kire_status kire_fit_motion(const kire_landmarks *lm, const kire_fit_opts *opts, kire_motion *out,
                            kire_fit_info *info, kire_error *err)
{
    memset(out, 0, sizeof *out);
    kire_fit_opts o;
    if (opts) o = *opts;
    else kire_fit_opts_default(&o);
    kire_fit_info fi;
    memset(&fi, 0, sizeof fi);
    int n = 0;
    for (int f = 0; f < lm->n_frames; f++) n += lm->present[f] != 0;
    if (n == 0)
        return kire_error_set(err, KIRE_ERR_NO_PERSON,
                              "no person found in any of %d frames: film the whole body, facing the camera, in good light",
                              lm->n_frames);
    int *fr = malloc((size_t)n * sizeof *fr);
    double *buf = malloc((size_t)(n > 64 ? n : 64) * 8 * sizeof *buf);
    m3 *W = malloc((size_t)n * KIRE_J_COUNT * sizeof *W);
    if (!fr || !buf || !W) {
        free(fr);
        free(buf);
        free(W);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory fitting the skeleton");
    }
    n = 0;
    for (int f = 0; f < lm->n_frames; f++)
        if (lm->present[f]) fr[n++] = f;
    fi.first_frame = fr[0];
    fi.last_frame = fr[n - 1];
    fi.frames_with_person = n;

    bones b;
    estimate_bones(lm, fr, n, &b, buf);
    kire_skeleton sk;
    kire_status st = kire_skeleton_make(&b, &sk, err);
    if (st) goto done;

    /* Rotations per source frame. */
    solver_state ss;
    memset(&ss, 0, sizeof ss);
    for (int i = 0; i < n; i++) solve_frame(lm, fr[i], &sk, &ss, &W[(size_t)i * KIRE_J_COUNT]);

    /* Root in camera coordinates per source frame, smoothed over time. */
    int W_img = lm->width > 0 ? lm->width : 640, H_img = lm->height > 0 ? lm->height : 480;
    fi.cx = W_img / 2.0;
    fi.cy = H_img / 2.0;
    fi.focal_px = (W_img > H_img ? W_img : H_img) / 2.0 / tan(o.fov_deg * M_PI / 360.0);
    double *tt = buf, *rx = buf + n, *ry = buf + 2 * n, *rz = buf + 3 * n, *tmp = buf + 4 * n;
    double last[3] = {0, 0, 3};
    for (int i = 0; i < n; i++) {
        double T[3];
        if (solve_root(lm, fr[i], fi.focal_px, fi.cx, fi.cy, T)) {
            memcpy(last, T, sizeof last);
        }
        tt[i] = lm->time[fr[i]];
        rx[i] = last[0];
        ry[i] = last[1];
        rz[i] = last[2];
    }
    /* Depth is the noisiest: smooth it most; x and y follow the image closely. */
    gauss_smooth(tt, rz, n, o.root_smooth, tmp);
    gauss_smooth(tt, rx, n, o.root_smooth * 0.25, tmp);
    gauss_smooth(tt, ry, n, o.root_smooth * 0.25, tmp);

    /* Uniform output frames from the first to the last frame with a person. */
    double fps = o.fps > 0 ? o.fps : (lm->fps > 0 ? lm->fps : 30);
    double t0 = tt[0], t1 = tt[n - 1];
    int nout = (int)floor((t1 - t0) * fps + 1e-6) + 1;
    if ((st = kire_motion_alloc(out, &sk, nout, 1.0 / fps, err))) goto done;
    fi.start_time = t0;
    const int J = KIRE_J_COUNT;
    int seg = 0;
    for (int k = 0; k < nout; k++) {
        double t = t0 + k / fps;
        while (seg + 1 < n - 1 && tt[seg + 1] <= t) seg++;
        int i0 = seg, i1 = seg + 1 < n ? seg + 1 : seg;
        double a = (i1 == i0 || tt[i1] <= tt[i0]) ? 0 : (t - tt[i0]) / (tt[i1] - tt[i0]);
        a = a < 0 ? 0 : (a > 1 ? 1 : a);
        float q0[J][4], q1[J][4];
        for (int j = 0; j < J; j++) {
            m3 L0, L1;
            int p = kire_parent[j];
            if (p < 0) {
                L0 = W[(size_t)i0 * J];
                L1 = W[(size_t)i1 * J];
            } else {
                m3 P0 = mt(&W[(size_t)i0 * J + p]), P1 = mt(&W[(size_t)i1 * J + p]);
                L0 = mm(&P0, &W[(size_t)i0 * J + j]);
                L1 = mm(&P1, &W[(size_t)i1 * J + j]);
            }
            kire_quat_from_matrix(L0.m, q0[j]);
            kire_quat_from_matrix(L1.m, q1[j]);
            kire_quat_slerp(q0[j], q1[j], (float)a, &out->local_rot[((size_t)k * J + j) * 4]);
        }
        float *root = &out->local_pos[(size_t)k * J * 3];
        double cxm = rx[i0] + a * (rx[i1] - rx[i0]), cym = ry[i0] + a * (ry[i1] - ry[i0]), czm = rz[i0] + a * (rz[i1] - rz[i0]);
        /* camera (x right, y down, z forward) -> world (X right, Y up, Z toward the camera) */
        root[0] = (float)cxm;
        root[1] = (float)-cym;
        root[2] = (float)-czm;
    }
    /* Keep quaternion signs continuous (for later interpolation). */
    for (int j = 0; j < J; j++)
        for (int k = 1; k < nout; k++) {
            float *q = &out->local_rot[((size_t)k * J + j) * 4], *qp = &out->local_rot[((size_t)(k - 1) * J + j) * 4];
            if (q[0] * qp[0] + q[1] * qp[1] + q[2] * qp[2] + q[3] * qp[3] < 0)
                for (int c = 0; c < 4; c++) q[c] = -q[c];
        }
    /* World origin: on the floor under the first frame's hips. */
    float *wp = malloc((size_t)nout * J * 3 * sizeof(float));
    double *low = malloc((size_t)nout * sizeof *low);
    if (!wp || !low) {
        free(wp);
        free(low);
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto done;
    }
    kire_motion_fk(out, wp, NULL);
    for (int k = 0; k < nout; k++) {
        double m = 1e30;
        /* The ankle over its heel defines contact (toes tip down with the shoe). */
        static const int feet[2] = {KIRE_J_LFOOT, KIRE_J_RFOOT};
        for (int s2 = 0; s2 < 2; s2++) m = fmin(m, wp[((size_t)k * J + feet[s2]) * 3 + 1] - b.ankle_height);
        low[k] = m;
    }
    qsort(low, (size_t)nout, sizeof *low, cmpd);
    double floor_y = low[(nout * 3) / 10]; /* most frames stand: a low percentile of the lowest point */
    double x0 = o.root_motion ? out->local_pos[0] : 0, z0 = o.root_motion ? out->local_pos[2] : 0;
    double travel = 0;
    for (int k = 0; k < nout; k++) {
        float *root = &out->local_pos[(size_t)k * J * 3];
        if (o.root_motion) {
            root[0] -= (float)x0;
            root[2] -= (float)z0;
        }
        root[1] -= (float)floor_y;
        if (k > 0 && o.root_motion) {
            const float *pr = &out->local_pos[(size_t)(k - 1) * J * 3];
            travel += hypot(root[0] - pr[0], root[2] - pr[2]);
        }
    }
    fi.cam_pos[0] = (float)-x0;
    fi.cam_pos[1] = (float)-floor_y;
    fi.cam_pos[2] = (float)-z0;
    if (!o.root_motion) {
        /* In place: keep the height, drop the travel; the camera follows the hips. */
        for (int k = 0; k < nout; k++) {
            float *root = &out->local_pos[(size_t)k * J * 3];
            root[0] = 0;
            root[2] = 0;
        }
    }
    fi.root_travel = travel;
    fi.height = b.neck_head * 1.9 + b.torso + b.thigh + b.shin + b.ankle_height;
    free(wp);
    free(low);
done:
    kire_skeleton_free(&sk);
    free(fr);
    free(buf);
    free(W);
    if (st) kire_motion_free(out);
    else if (info) *info = fi;
    return st;
}
