/*
 * fit.c — body landmarks to Kire's skeleton motion: robust constant bone
 * lengths, per-frame joint rotations from the landmark geometry (each bone
 * aimed from its forward-kinematics start at the observed landmark, twist
 * from the limb's bend plane or the hand/head/shoulder lines), the root
 * placed in the world by a pinhole-camera fit of image against world
 * landmarks, resampled to a uniform frame rate, floor under the feet.
 */
#include "fit_internal.h"
#include "smooth.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *const kire_joint_names[KIRE_J_COUNT] = {
    "Hips", "Spine", "Chest", "Neck", "Head",
    "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
    "RightShoulder", "RightArm", "RightForeArm", "RightHand",
    "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
    "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"};


void kire_fit_opts_default(kire_fit_opts *o)
{
    o->fov_deg = 60.0;
    o->root_motion = 1;
    o->root_smooth = 0.2;
    o->fps = 0;
    o->solver = KIRE_FIT_CLIP;
    o->trim = 0;
    o->reproj_weight = 0.5;
    o->smooth_min_hz = 1.0;
    o->smooth_max_hz = 5.0;
    o->smooth_speed = 1.5;
    o->root_depth_hz = 0.8;
    o->contacts = 1;
    o->upright = 1;
    o->accel_knee = 40;
    o->max_gap = 0.5;
}

/* ---- landmarks in Kire's axes ---- */
/* BlazePose world: x right, y down, z away from the camera -> X right, Y up, Z toward the camera. */
static v3 lmw(const kire_landmarks *lm, int f, int k)
{
    const float *w = &lm->world[((size_t)f * KIRE_POSE_N + k) * 3];
    return V(w[0], -w[1], -w[2]);
}
/* BlazePose world as it comes: camera axes (x right, y down, z away from the camera). */
static v3 lm_cam(const kire_landmarks *lm, int f, int k)
{
    const float *w = &lm->world[((size_t)f * KIRE_POSE_N + k) * 3];
    return V(w[0], w[1], w[2]);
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

/* Median length of the thighs, from the hip joints' centres (kire_fit_hip_joints) to the knees, both
 * sides averaged, over confidently seen frames (all frames where fewer than three are). */
static double median_thigh(const kire_landmarks *lm, const int *fr, int n, double *buf)
{
    static const int pts[6] = {KIRE_LM_LEFT_HIP, KIRE_LM_RIGHT_HIP, KIRE_LM_LEFT_SHOULDER, KIRE_LM_RIGHT_SHOULDER,
                               KIRE_LM_LEFT_KNEE, KIRE_LM_RIGHT_KNEE};
    double sum = 0;
    for (int side = 0; side < 2; side++) {
        int hip = side ? KIRE_LM_RIGHT_HIP : KIRE_LM_LEFT_HIP, knee = side ? KIRE_LM_RIGHT_KNEE : KIRE_LM_LEFT_KNEE, m = 0;
        for (int pass = 0; pass < 2 && m < 3; pass++) {
            m = 0;
            for (int i = 0; i < n; i++) {
                int f = fr[i];
                double v = fmin(fmin(vis(lm, f, KIRE_LM_LEFT_HIP), vis(lm, f, KIRE_LM_RIGHT_HIP)), vis(lm, f, knee));
                if (pass == 0 && v < 0.5) continue;
                v3 T[KIRE_POSE_N];
                for (int k = 0; k < 6; k++) T[pts[k]] = lmw(lm, f, pts[k]);
                kire_fit_hip_joints(T);
                buf[m++] = len(sub(T[hip], T[knee]));
            }
        }
        if (!m) return 0;
        qsort(buf, (size_t)m, sizeof *buf, cmpd);
        sum += 0.5 * buf[m / 2];
    }
    return sum;
}

/* Bone lengths (m) from the landmarks: the hips' width and the trunk's length between the hip
 * joints' centres (kire_fit_hip_joints), not BlazePose's hip points. */
static void estimate_bones(const kire_landmarks *lm, const int *fr, int n, bones *b, double *buf)
{
    /* Left and right are averaged: characters are symmetric. */
#define SYM(l1, l2, r1, r2) 0.5 * (median_len(lm, fr, n, l1, l1, l2, l2, buf) + median_len(lm, fr, n, r1, r1, r2, r2, buf))
    b->hip_half = 0.5 * median_len(lm, fr, n, KIRE_LM_LEFT_HIP, KIRE_LM_LEFT_HIP, KIRE_LM_RIGHT_HIP, KIRE_LM_RIGHT_HIP, buf);
    b->shoulder_half = 0.5 * median_len(lm, fr, n, KIRE_LM_LEFT_SHOULDER, KIRE_LM_LEFT_SHOULDER, KIRE_LM_RIGHT_SHOULDER, KIRE_LM_RIGHT_SHOULDER, buf);
    b->torso = median_len(lm, fr, n, KIRE_LM_LEFT_HIP, KIRE_LM_RIGHT_HIP, KIRE_LM_LEFT_SHOULDER, KIRE_LM_RIGHT_SHOULDER, buf);
    b->neck_head = median_len(lm, fr, n, KIRE_LM_LEFT_SHOULDER, KIRE_LM_RIGHT_SHOULDER, KIRE_LM_LEFT_EAR, KIRE_LM_RIGHT_EAR, buf);
    b->upper_arm = SYM(KIRE_LM_LEFT_SHOULDER, KIRE_LM_LEFT_ELBOW, KIRE_LM_RIGHT_SHOULDER, KIRE_LM_RIGHT_ELBOW);
    b->forearm = SYM(KIRE_LM_LEFT_ELBOW, KIRE_LM_LEFT_WRIST, KIRE_LM_RIGHT_ELBOW, KIRE_LM_RIGHT_WRIST);
    b->thigh = median_thigh(lm, fr, n, buf);
    b->shin = SYM(KIRE_LM_LEFT_KNEE, KIRE_LM_LEFT_ANKLE, KIRE_LM_RIGHT_KNEE, KIRE_LM_RIGHT_ANKLE);
    b->foot = SYM(KIRE_LM_LEFT_ANKLE, KIRE_LM_LEFT_FOOT_INDEX, KIRE_LM_RIGHT_ANKLE, KIRE_LM_RIGHT_FOOT_INDEX);
    b->ankle_height = SYM(KIRE_LM_LEFT_ANKLE, KIRE_LM_LEFT_HEEL, KIRE_LM_RIGHT_ANKLE, KIRE_LM_RIGHT_HEEL);
    /* hand: wrist to the middle of index and pinky knuckles */
    b->hand = 0.5 * (median_len(lm, fr, n, KIRE_LM_LEFT_WRIST, KIRE_LM_LEFT_WRIST, KIRE_LM_LEFT_INDEX, KIRE_LM_LEFT_PINKY, buf) +
                     median_len(lm, fr, n, KIRE_LM_RIGHT_WRIST, KIRE_LM_RIGHT_WRIST, KIRE_LM_RIGHT_INDEX, KIRE_LM_RIGHT_PINKY, buf));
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
    b->hip_half *= KIRE_HIP_JOINT_WIDTH;
    b->torso *= 1 - KIRE_HIP_JOINT_RAISE;
}


static void build_skeleton(const bones *b, kire_skeleton *s)
{
    for (int j = 0; j < KIRE_J_COUNT; j++) {
        snprintf(s->name[j], KIRE_NAME_MAX, "%s", kire_joint_names[j]);
        s->parent[j] = kire_fit_parent[j];
        s->n_channels[j] = 3;
        s->channel[j][0] = KIRE_CH_ZROT;
        s->channel[j][1] = KIRE_CH_XROT;
        s->channel[j][2] = KIRE_CH_YROT;
    }
    s->n_channels[0] = 6;
    static const uint8_t root_ch[6] = {KIRE_CH_XPOS, KIRE_CH_YPOS, KIRE_CH_ZPOS, KIRE_CH_ZROT, KIRE_CH_XROT, KIRE_CH_YROT};
    memcpy(s->channel[0], root_ch, 6);
#define SET(j, x, y, z) (s->offset[j][0] = (float)(x), s->offset[j][1] = (float)(y), s->offset[j][2] = (float)(z))
    double clav = b->shoulder_half * (1 - KIRE_CLAV_IN);
    SET(KIRE_J_HIPS, 0, 0, 0);
    SET(KIRE_J_SPINE, 0, KIRE_SPINE_F * b->torso, 0);
    SET(KIRE_J_CHEST, 0, KIRE_CHEST_F * b->torso, 0);
    SET(KIRE_J_NECK, 0, KIRE_NECK_F * b->torso, 0);
    SET(KIRE_J_HEAD, 0, b->neck_head, 0);
    SET(KIRE_J_LSHOULDER, KIRE_CLAV_IN * b->shoulder_half, 0.9 * KIRE_NECK_F * b->torso, 0);
    SET(KIRE_J_LARM, clav, 0, 0);
    SET(KIRE_J_LFOREARM, b->upper_arm, 0, 0);
    SET(KIRE_J_LHAND, b->forearm, 0, 0);
    SET(KIRE_J_RSHOULDER, -KIRE_CLAV_IN * b->shoulder_half, 0.9 * KIRE_NECK_F * b->torso, 0);
    SET(KIRE_J_RARM, -clav, 0, 0);
    SET(KIRE_J_RFOREARM, -b->upper_arm, 0, 0);
    SET(KIRE_J_RHAND, -b->forearm, 0, 0);
    SET(KIRE_J_LUPLEG, b->hip_half, 0, 0);
    SET(KIRE_J_LLEG, 0, -b->thigh, 0);
    SET(KIRE_J_LFOOT, 0, -b->shin, 0);
    SET(KIRE_J_RUPLEG, -b->hip_half, 0, 0);
    SET(KIRE_J_RLEG, 0, -b->thigh, 0);
    SET(KIRE_J_RFOOT, 0, -b->shin, 0);
    v3 fd = kire_foot_dir0();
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

/* Camera-frame hip position (x right, y down, z forward; m) from one frame's
 * image landmarks (33 x 5: px, px, z, visibility, presence) against its
 * hip-relative points W (camera axes, m). */
int kire_fit_solve_root(const float *image, const v3 *W, double focal, double cx, double cy, double T[3])
{
    double A[3][3] = {{0}}, b[3] = {0};
    int used = 0;
    for (int k = 0; k < KIRE_POSE_N; k++) {
        const float *im = &image[k * 5];
        const double w[3] = {W[k].x, W[k].y, W[k].z};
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


/* Pose samples at source times, before resampling: world rotations and the
 * hips' world position (X right, Y up, Z toward the camera). */
typedef struct samples {
    int n;
    double *t;
    m3 *W;     /* [n][J] */
    v3 *root;  /* [n] */
} samples;

/* Gaps longer than max_gap seconds (samples of frames first.. without a person) hold the last pose
 * before them: the solve would bridge them with a pose nobody saw. So does a gap before a cut (cut[]
 * as kire_fit_find_cuts marks them, or NULL): what lies between two shots is not known. */
static void hold_long_gaps(const kire_landmarks *lm, int first, samples *S, double max_gap, const uint8_t *cut,
                           kire_fit_info *fi)
{
    const int J = KIRE_J_COUNT;
    for (int i = 0; i < S->n;) {
        if (lm->present[first + i]) {
            i++;
            continue;
        }
        int e = i;
        while (e < S->n && !lm->present[first + e]) e++;
        int is_long = (e - i) / (lm->fps > 0 ? lm->fps : 30) > max_gap + 1e-9;
        if (i > 0 && e < S->n && (is_long || (cut && cut[e]))) {
            for (int k = i; k < e; k++) {
                memcpy(&S->W[(size_t)k * J], &S->W[(size_t)(i - 1) * J], J * sizeof *S->W);
                S->root[k] = S->root[i - 1];
            }
            fi->long_gaps += is_long;
            fi->held_frames += e - i;
        }
        i = e;
    }
}

/* Kire 0.1's fit: each present frame on its own from hip-centred world
 * landmarks; the root from the camera fit, Gaussian-smoothed; floor from
 * the ankles. */
static void per_frame_samples(const kire_landmarks *lm, const int *fr, int n, const kire_skeleton *sk,
                              const kire_fit_camera *cam, const kire_fit_opts *o, samples *S, double *buf)
{
    kire_frame_solver fs;
    memset(&fs, 0, sizeof fs);
    v3 T[KIRE_POSE_N], Wc[KIRE_POSE_N], P[KIRE_J_COUNT];
    double *rx = buf + n, *ry = buf + 2 * n, *rz = buf + 3 * n, *tmp = buf + 4 * n;
    double last[3] = {0, 0, 3};
    for (int i = 0; i < n; i++) {
        for (int k = 0; k < KIRE_POSE_N; k++) T[k] = lmw(lm, fr[i], k), Wc[k] = lm_cam(lm, fr[i], k);
        kire_fit_hip_joints(T);
        kire_fit_solve_frame(T, sk, &fs, &S->W[(size_t)i * KIRE_J_COUNT], P);
        S->root[i] = P[KIRE_J_HIPS]; /* the hip joints' centre from BlazePose's hip midpoint (T is hip-centred) */
        double R[3];
        if (kire_fit_solve_root(&lm->image[(size_t)fr[i] * KIRE_POSE_N * 5], Wc, cam->focal, cam->cx, cam->cy, R)) memcpy(last, R, sizeof last);
        S->t[i] = lm->time[fr[i]];
        rx[i] = last[0], ry[i] = last[1], rz[i] = last[2];
    }
    /* Depth is the noisiest: smooth it most; x and y follow the image closely. */
    gauss_smooth(S->t, rz, n, o->root_smooth, tmp);
    gauss_smooth(S->t, rx, n, o->root_smooth * 0.25, tmp);
    gauss_smooth(S->t, ry, n, o->root_smooth * 0.25, tmp);
    for (int i = 0; i < n; i++) S->root[i] = add(V(rx[i], -ry[i], -rz[i]), S->root[i]);
    S->n = n;
}

/* The elbows and knees of a first solve (mid[n][KIRE_FIT_MIDDLE], world, m), smoothed in place over
 * the clip relative to the hips (hips[n]), apart at each cut (cut[i]: frame i starts a shot). Two-bone
 * IK puts a middle joint where its limb's reach says, and near full reach a millimetre of reach is
 * centimetres of bend: BlazePose's limbs come out a few per cent longer or shorter than the
 * skeleton's from frame to frame, and the first solve's elbows and knees trembled two to four times
 * as much as their own targets (the mocap kick: a knee 33 mm/frame³, its target 8). The cutoff is
 * MIDDLE_HZ_SHARE of the fastest points' and rises with the speed of the limb's end (end[n][4]: the
 * wrists and ankles as solved, hip-relative) to theirs at MIDDLE_FAST times o->smooth_speed: a kick
 * or a punch (6-9 m/s) is not smoothed harder than its targets were. */
#define MIDDLE_HZ_SHARE 0.5
#define MIDDLE_FAST 3.0
static kire_status smooth_middle(v3 *mid, const v3 *end, const v3 *hips, const uint8_t *cut, int n, const kire_fit_opts *o,
                                 double fps, kire_error *err)
{
    double *buf = malloc((size_t)n * 12 * sizeof *buf), *w = buf, *lambda = buf + n, *work = buf + 2 * (size_t)n;
    double *y[3] = {buf + 6 * (size_t)n, buf + 7 * (size_t)n, buf + 8 * (size_t)n};
    double *x[3] = {buf + 9 * (size_t)n, buf + 10 * (size_t)n, buf + 11 * (size_t)n};
    if (!buf) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory smoothing the elbows and knees (%d frames)", n);
    double rest = MIDDLE_HZ_SHARE * o->smooth_max_hz;
    for (int i = 0; i < n; i++) w[i] = 1;
    for (int j = 0; j < KIRE_FIT_MIDDLE; j++) {
        v3 *m = &mid[j];
        const v3 *e = &end[j];
        for (int i = 0; i < n; i++) {
            v3 r = sub(m[(size_t)i * KIRE_FIT_MIDDLE], hips[i]);
            y[0][i] = r.x, y[1][i] = r.y, y[2][i] = r.z;
            int a = i > 0 ? i - 1 : i, b = i + 1 < n ? i + 1 : i; /* the end's speed, m/s */
            v3 d = sub(sub(e[(size_t)b * KIRE_FIT_MIDDLE], hips[b]), sub(e[(size_t)a * KIRE_FIT_MIDDLE], hips[a]));
            double v = b > a ? len(d) * fps / (b - a) : 0;
            lambda[i] = kire_smooth_lambda(rest + fmin(v / (MIDDLE_FAST * o->smooth_speed), 1) * (o->smooth_max_hz - rest), fps);
        }
        kire_smooth_break_at_cuts(cut, n, lambda);
        for (int a = 0; a < 3; a++) kire_smooth_solve(y[a], w, lambda, n, x[a], work);
        for (int i = 0; i < n; i++) m[(size_t)i * KIRE_FIT_MIDDLE] = add(hips[i], V(x[0][i], x[1][i], x[2][i]));
    }
    free(buf);
    return KIRE_OK;
}

/* The whole-clip solve: the cuts, targets for every source frame first..last, then IK per frame,
 * twice: the second time the upper arms and thighs aim at the first's elbows and knees smoothed
 * (smooth_middle); gaps held where too long or at a cut. */
static kire_status clip_samples(const kire_landmarks *lm, int first, int last, const kire_skeleton *sk,
                                const kire_fit_camera *cam, const kire_fit_opts *o, samples *S, kire_fit_info *fi,
                                kire_error *err)
{
    int n = last - first + 1;
    v3 *T = malloc((size_t)n * KIRE_POSE_N * sizeof *T), P[KIRE_J_COUNT];
    uint8_t *cut = malloc((size_t)n);
    if (!T || !cut) {
        free(T), free(cut);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory solving the clip (%d frames)", n);
    }
    fi->cuts = kire_fit_find_cuts(lm, first, last, cut);
    for (int i = 0, k = 0; i < n && k < KIRE_FIT_CUTS_LISTED; i++)
        if (cut[i]) fi->cut_time[k++] = lm->time[first + i];
    kire_status st = kire_fit_clip_targets(lm, first, last, cut, cam, o, T, fi, err);
    for (int i = 0; !st && i < n; i++) kire_fit_hip_joints(&T[(size_t)i * KIRE_POSE_N]);
    v3 *mid = st ? NULL : malloc((size_t)n * 2 * KIRE_FIT_MIDDLE * sizeof *mid), *end = mid ? mid + (size_t)n * KIRE_FIT_MIDDLE : NULL;
    if (!st && !mid) st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory solving the clip (%d frames)", n);
    for (int pass = 0; pass < 2 && !st; pass++) {
        kire_frame_solver fs;
        memset(&fs, 0, sizeof fs);
        fs.ik = 1;
        fs.floor = 1;
        for (int i = 0; i < n; i++) {
            fs.middle = pass ? &mid[(size_t)i * KIRE_FIT_MIDDLE] : NULL;
            kire_fit_solve_frame(&T[(size_t)i * KIRE_POSE_N], sk, &fs, &S->W[(size_t)i * KIRE_J_COUNT], P);
            S->root[i] = P[KIRE_J_HIPS];
            S->t[i] = lm->time[first + i];
            for (int j = 0; !pass && j < KIRE_FIT_MIDDLE; j++) {
                mid[(size_t)i * KIRE_FIT_MIDDLE + j] = P[kire_fit_middle_joint[j]];
                end[(size_t)i * KIRE_FIT_MIDDLE + j] = P[kire_fit_middle_joint[j] + 1];
            }
        }
        if (!pass) st = smooth_middle(mid, end, S->root, cut, n, o, lm->fps > 0 ? lm->fps : 30, err);
    }
    if (!st) {
        S->n = n;
        hold_long_gaps(lm, first, S, o->max_gap, cut, fi);
    }
    free(mid);
    free(T);
    free(cut);
    return st;
}

/* Output frame k at time t0 + k / fps from the samples (slerp between the two nearest; held at the ends). */
static void resample(const samples *S, double t0, double fps, kire_motion *out)
{
    const int J = KIRE_J_COUNT;
    int seg = 0, n = S->n;
    for (int k = 0; k < out->n_frames; k++) {
        double t = t0 + k / fps;
        while (seg + 1 < n - 1 && S->t[seg + 1] <= t) seg++;
        int i0 = seg, i1 = seg + 1 < n ? seg + 1 : seg;
        double a = (i1 == i0 || S->t[i1] <= S->t[i0]) ? 0 : (t - S->t[i0]) / (S->t[i1] - S->t[i0]);
        a = a < 0 ? 0 : (a > 1 ? 1 : a);
        for (int j = 0; j < J; j++) {
            m3 L0, L1;
            int p = kire_fit_parent[j];
            if (p < 0) {
                L0 = S->W[(size_t)i0 * J];
                L1 = S->W[(size_t)i1 * J];
            } else {
                m3 P0 = mt(&S->W[(size_t)i0 * J + p]), P1 = mt(&S->W[(size_t)i1 * J + p]);
                L0 = mm(&P0, &S->W[(size_t)i0 * J + j]);
                L1 = mm(&P1, &S->W[(size_t)i1 * J + j]);
            }
            float q0[4], q1[4];
            kire_quat_from_matrix(L0.m, q0);
            kire_quat_from_matrix(L1.m, q1);
            kire_quat_slerp(q0, q1, (float)a, &out->local_rot[((size_t)k * J + j) * 4]);
        }
        v3 r = lerp3(S->root[i0], S->root[i1], a);
        float *root = &out->local_pos[(size_t)k * J * 3];
        root[0] = (float)r.x, root[1] = (float)r.y, root[2] = (float)r.z;
    }
    /* Keep quaternion signs continuous (for later interpolation). */
    for (int j = 0; j < J; j++)
        for (int k = 1; k < out->n_frames; k++) {
            float *q = &out->local_rot[((size_t)k * J + j) * 4], *qp = &out->local_rot[((size_t)(k - 1) * J + j) * 4];
            if (q[0] * qp[0] + q[1] * qp[1] + q[2] * qp[2] + q[3] * qp[3] < 0)
                for (int c = 0; c < 4; c++) q[c] = -q[c];
        }
}

/* Kire 0.1's floor: a low percentile of the ankles' height over their heels. */
static kire_status ankle_floor(const kire_motion *m, const bones *b, double *floor_y, kire_error *err)
{
    const int J = KIRE_J_COUNT;
    int nout = m->n_frames;
    float *wp = malloc((size_t)nout * J * 3 * sizeof(float));
    double *low = malloc((size_t)nout * sizeof *low);
    if (!wp || !low || kire_motion_fk(m, wp, NULL)) {
        free(wp);
        free(low);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    for (int k = 0; k < nout; k++) {
        double lo = 1e30;
        static const int feet[2] = {KIRE_J_LFOOT, KIRE_J_RFOOT};
        for (int s2 = 0; s2 < 2; s2++) lo = fmin(lo, wp[((size_t)k * J + feet[s2]) * 3 + 1] - b->ankle_height);
        low[k] = lo;
    }
    qsort(low, (size_t)nout, sizeof *low, cmpd);
    *floor_y = low[(nout * 3) / 10]; /* most frames stand: a low percentile of the lowest point */
    free(wp);
    free(low);
    return KIRE_OK;
}

/* p (3 doubles) turned about +Y by th radians (as the whole-clip solve turns a shot). */
static void turn_y3(double p[3], double th)
{
    double x = p[0], z = p[2];
    p[0] = cos(th) * x + sin(th) * z, p[2] = -sin(th) * x + cos(th) * z;
}

/* World origin on the floor under the first frame's hips; travel; the camera's place. */
static void place_origin(kire_motion *out, const kire_fit_opts *o, double floor_y, double cam_y, kire_fit_info *fi)
{
    const int J = KIRE_J_COUNT;
    double x0 = o->root_motion ? out->local_pos[0] : 0, z0 = o->root_motion ? out->local_pos[2] : 0;
    double travel = 0;
    for (int k = 0; k < out->n_frames; k++) {
        float *root = &out->local_pos[(size_t)k * J * 3];
        if (o->root_motion) {
            root[0] -= (float)x0;
            root[2] -= (float)z0;
        } else {
            root[0] = root[2] = 0; /* in place: keep the height, drop the travel */
        }
        root[1] -= (float)floor_y;
        if (k > 0 && o->root_motion) {
            const float *pr = &out->local_pos[(size_t)(k - 1) * J * 3];
            travel += hypot(root[0] - pr[0], root[2] - pr[2]);
        }
    }
    fi->camera.pos[0] = -x0;
    fi->camera.pos[1] = cam_y - floor_y;
    fi->camera.pos[2] = -z0;
    for (int k = 0; k < fi->cuts && k < KIRE_FIT_CUTS_LISTED; k++) { /* each shot's move, from the new origin */
        double org[3] = {x0, 0, z0};
        turn_y3(org, fi->shot_turn_deg[k] * M_PI / 180);
        fi->shot_shift[k][0] += org[0] - x0, fi->shot_shift[k][2] += org[2] - z0;
    }
    fi->root_travel = travel;
}

void kire_fit_camera_at(const kire_fit_info *fi, double t, kire_camera *cam)
{
    *cam = fi->camera;
    int k = 0, listed = fi->cuts < KIRE_FIT_CUTS_LISTED ? fi->cuts : KIRE_FIT_CUTS_LISTED;
    while (k < listed && fi->cut_time[k] <= t + 1e-6) k++;
    if (!k) return;
    double th = fi->shot_turn_deg[k - 1] * M_PI / 180;
    turn_y3(cam->pos, th);
    for (int a = 0; a < 3; a++) cam->pos[a] += fi->shot_shift[k - 1][a];
    for (int r = 0; r < 3; r++) { /* R turned back: q = R turn(-th) (p - pos) */
        double x = fi->camera.R[r][0], z = fi->camera.R[r][2];
        cam->R[r][0] = cos(th) * x + sin(th) * z, cam->R[r][2] = -sin(th) * x + cos(th) * z;
    }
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
    /* The camera and the timeline come from these: never guessed. */
    if (lm->width <= 0 || lm->height <= 0 || !(lm->fps > 0 && lm->fps <= 1000))
        return kire_error_set(err, KIRE_ERR_ARG,
                              "landmarks without their video's size and rate (%dx%d px, %g fps): set width, height and fps "
                              "of the kire_landmarks (kire_track_video and kire_landmarks_read_json do)",
                              lm->width, lm->height, lm->fps);
    int n = 0;
    for (int f = 0; f < lm->n_frames; f++) n += lm->present[f] != 0;
    if (n == 0)
        return kire_error_set(err, KIRE_ERR_NO_PERSON,
                              "no person found in any of %d frames: film the whole body, facing the camera, in good light",
                              lm->n_frames);
    int *fr = malloc((size_t)n * sizeof *fr);
    double *buf = malloc((size_t)(n > 64 ? n : 64) * 8 * sizeof *buf);
    n = 0;
    for (int f = 0; f < lm->n_frames && fr; f++)
        if (lm->present[f]) fr[n++] = f;
    int first = fr ? fr[0] : 0, last = fr ? fr[n - 1] : 0, ns = o.solver == KIRE_FIT_CLIP ? last - first + 1 : n;
    samples S = {0, malloc((size_t)ns * sizeof(double)), malloc((size_t)ns * KIRE_J_COUNT * sizeof(m3)),
                 malloc((size_t)ns * sizeof(v3))};
    kire_skeleton sk;
    memset(&sk, 0, sizeof sk);
    kire_status st = KIRE_OK;
    if (!fr || !buf || !S.t || !S.W || !S.root) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory fitting the skeleton");
        goto done;
    }
    fi.first_frame = first;
    fi.last_frame = last;
    fi.frames_with_person = n;
    fi.gap_frames = last - first + 1 - n;

    bones b;
    estimate_bones(lm, fr, n, &b, buf);
    if ((st = kire_skeleton_make(&b, &sk, err))) goto done;
    int W_img = lm->width, H_img = lm->height;
    kire_fit_camera cam = {(W_img > H_img ? W_img : H_img) / 2.0 / tan(o.fov_deg * M_PI / 360.0), W_img / 2.0, H_img / 2.0};
    /* Level: camera x = world X, camera y (down) = -Y, camera z (forward) = -Z. */
    fi.camera = (kire_camera){W_img, H_img, cam.focal, cam.cx, cam.cy, {0, 0, 0}, {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}}};
    if (o.solver == KIRE_FIT_CLIP) {
        if ((st = clip_samples(lm, first, last, &sk, &cam, &o, &S, &fi, err))) goto done;
    } else {
        per_frame_samples(lm, fr, n, &sk, &cam, &o, &S, buf);
    }
    /* Uniform output frames: the video's timeline from its first decoded frame (time 0, or --start),
     * or the person's stretch, with trim. */
    double fps = o.fps > 0 ? o.fps : lm->fps;
    double t_first = lm->time[0] < 0.5 / fps ? 0 : lm->time[0];
    double t0 = o.trim ? S.t[0] : t_first, t1 = o.trim ? S.t[S.n - 1] : fmax(lm->time[lm->n_frames - 1], S.t[S.n - 1]);
    if (t0 > S.t[0]) t0 = S.t[0];
    int nout = (int)floor((t1 - t0) * fps + 1e-6) + 1;
    if ((st = kire_motion_alloc(out, &sk, nout, 1.0 / fps, err))) goto done;
    fi.start_time = t0;
    resample(&S, t0, fps, out);
    double floor_y = 0, cam_y = -fi.floor_offset;
    if (o.solver != KIRE_FIT_CLIP && (st = ankle_floor(out, &b, &floor_y, err))) goto done;
    if (o.solver != KIRE_FIT_CLIP) cam_y = 0;
    place_origin(out, &o, floor_y, cam_y, &fi);
    fi.height = b.neck_head * 1.9 + b.torso + b.thigh + b.shin + b.ankle_height;
done:
    kire_skeleton_free(&sk);
    free(fr);
    free(buf);
    free(S.t);
    free(S.W);
    free(S.root);
    if (st) kire_motion_free(out);
    else if (info) *info = fi;
    return st;
}
