/*
 * score.c — metrics against ground truth: MPJPE, PA-MPJPE, acceleration
 * error, jitter, foot sliding, floor penetration and floating, bone-length
 * spread, the hands' turn jitter; and readers turning truth files, BVH
 * and landmark files into one joint track in camera axes.
 */
#define _GNU_SOURCE /* strcasestr */
#include "kire.h"
#include "kire/bvh.h"
#include "kire/json.h"
#include "kire/landmarks.h"
#include "kire/pose.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

const char *const kire_score_joint_names[KIRE_SCORE_J] = {
    "pelvis", "spine", "neck", "head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle"};
/* toes are scored through the ankles' contacts; 16 joints keep the set small and common */

enum { S_PELVIS, S_SPINE, S_NECK, S_HEAD, S_LSH, S_RSH, S_LEL, S_REL, S_LWR, S_RWR, S_LHIP, S_RHIP, S_LKNEE, S_RKNEE, S_LANK, S_RANK };
static const int bones[][2] = {{S_PELVIS, S_SPINE}, {S_SPINE, S_NECK}, {S_NECK, S_HEAD}, {S_LSH, S_LEL}, {S_RSH, S_REL},
                               {S_LEL, S_LWR},      {S_REL, S_RWR},   {S_LHIP, S_LKNEE}, {S_RHIP, S_RKNEE},
                               {S_LKNEE, S_LANK},   {S_RKNEE, S_RANK}};

void kire_track3d_free(kire_track3d *t)
{
    if (!t) return;
    free(t->pos);
    free(t->valid);
    free(t->foot_low);
    free(t->hand_tip);
    memset(t, 0, sizeof *t);
}

static kire_status track_alloc(kire_track3d *t, int n, double fps, kire_error *err)
{
    memset(t, 0, sizeof *t);
    t->pos = calloc((size_t)(n ? n : 1) * KIRE_SCORE_J * 3, sizeof(float));
    t->valid = calloc((size_t)(n ? n : 1), 1);
    t->foot_low = calloc((size_t)(n ? n : 1) * 2, sizeof(float));
    if (!t->pos || !t->valid || !t->foot_low) {
        kire_track3d_free(t);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    t->n_frames = n;
    t->fps = fps;
    return KIRE_OK;
}

static const float *P(const kire_track3d *t, int f, int j) { return &t->pos[((size_t)f * KIRE_SCORE_J + j) * 3]; }

/* Umeyama similarity alignment of x onto y (n points); returns the aligned x in xa. */
static void procrustes(const double (*x)[3], const double (*y)[3], int n, double (*xa)[3])
{
    double mx[3] = {0}, my[3] = {0};
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) {
            mx[c] += x[i][c] / n;
            my[c] += y[i][c] / n;
        }
    double S[3][3] = {{0}}, vx = 0;
    for (int i = 0; i < n; i++) {
        double a[3], b[3];
        for (int c = 0; c < 3; c++) {
            a[c] = x[i][c] - mx[c];
            b[c] = y[i][c] - my[c];
            vx += a[c] * a[c] / n;
        }
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) S[r][c] += b[r] * a[c] / n;
    }
    /* Rotation from S by polar decomposition via quaternion (Horn's method). */
    double N[4][4] = {{S[0][0] + S[1][1] + S[2][2], S[2][1] - S[1][2], S[0][2] - S[2][0], S[1][0] - S[0][1]},
                      {S[2][1] - S[1][2], S[0][0] - S[1][1] - S[2][2], S[0][1] + S[1][0], S[0][2] + S[2][0]},
                      {S[0][2] - S[2][0], S[0][1] + S[1][0], -S[0][0] + S[1][1] - S[2][2], S[1][2] + S[2][1]},
                      {S[1][0] - S[0][1], S[0][2] + S[2][0], S[1][2] + S[2][1], -S[0][0] - S[1][1] + S[2][2]}};
    /* Largest eigenvector by power iteration on N + shift. */
    double q[4] = {1, 0, 0, 0}, shift = 0;
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) shift += fabs(N[r][c]);
    for (int it = 0; it < 200; it++) {
        double nq[4] = {0};
        for (int r = 0; r < 4; r++) {
            nq[r] = shift * q[r];
            for (int c = 0; c < 4; c++) nq[r] += N[r][c] * q[c];
        }
        double l = sqrt(nq[0] * nq[0] + nq[1] * nq[1] + nq[2] * nq[2] + nq[3] * nq[3]);
        if (l < 1e-30) break;
        for (int r = 0; r < 4; r++) q[r] = nq[r] / l;
    }
    double w = q[0], X = q[1], Y = q[2], Z = q[3];
    double R[3][3] = {{1 - 2 * (Y * Y + Z * Z), 2 * (X * Y - w * Z), 2 * (X * Z + w * Y)},
                      {2 * (X * Y + w * Z), 1 - 2 * (X * X + Z * Z), 2 * (Y * Z - w * X)},
                      {2 * (X * Z - w * Y), 2 * (Y * Z + w * X), 1 - 2 * (X * X + Y * Y)}};
    double tr = 0; /* scale = trace(R^T S) / var(x) */
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) tr += R[r][c] * S[r][c];
    double s = vx > 1e-30 ? tr / vx : 1;
    for (int i = 0; i < n; i++)
        for (int r = 0; r < 3; r++) {
            double v = 0;
            for (int c = 0; c < 3; c++) v += R[r][c] * (x[i][c] - mx[c]);
            xa[i][r] = s * v + my[r];
        }
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The 5th percentile of h[0..m) (sorted in place), or `none` when m is 0. */
static double fifth_percentile(double *h, int m, double none)
{
    if (!m) return none;
    qsort(h, (size_t)m, sizeof *h, cmp_double);
    return h[m / 20];
}

/* Height of a true ankle when planted: a low percentile of its height over the floor (h: F doubles of work). */
static double standing_height(const kire_track3d *gt, int F, int a, double *h)
{
    if (!gt->has_floor || F < 1) return 0;
    int m = 0;
    for (int f = 0; f < F; f++)
        if (gt->valid[f]) {
            const float *p = P(gt, f, a);
            h[m++] = p[0] * gt->up[0] + p[1] * gt->up[1] + p[2] * gt->up[2] - gt->floor_h;
        }
    return fifth_percentile(h, m, 0.07);
}

/* A foot's planted height: the 5th percentile of its lowest point's height over the floor (h: F doubles of work). */
static double planted_low(const kire_track3d *t, int F, int side, double *h)
{
    int m = 0;
    for (int f = 0; f < F; f++)
        if (t->valid[f]) h[m++] = t->foot_low[(size_t)f * 2 + side];
    return fifth_percentile(h, m, 0);
}

/* Fastest central-difference speed of a wrist relative to the pelvis over frames with valid neighbours. */
static double peak_speed(const kire_track3d *t, const kire_track3d *other, int F, int j)
{
    double best = 0;
    for (int f = 1; f + 1 < F; f++) {
        if (!t->valid[f - 1] || !t->valid[f + 1] || !other->valid[f - 1] || !other->valid[f + 1]) continue;
        double s = 0;
        for (int c = 0; c < 3; c++) {
            double d = (P(t, f + 1, j)[c] - P(t, f + 1, 0)[c]) - (P(t, f - 1, j)[c] - P(t, f - 1, 0)[c]);
            s += d * d;
        }
        best = fmax(best, 0.5 * sqrt(s));
    }
    return best;
}

static double dist_ff(const float *a, const float *b)
{
    return sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
}

/* Whether frame f's arms or legs (pelvis-aligned) match the truth's other side clearly better. */
static int swapped(const kire_track3d *pr, const kire_track3d *gt, int f)
{
    static const int pairs[2][2][2] = {{{S_LEL, S_REL}, {S_LWR, S_RWR}}, {{S_LKNEE, S_RKNEE}, {S_LANK, S_RANK}}};
    for (int limb = 0; limb < 2; limb++) {
        double same = 0, other = 0;
        for (int q = 0; q < 2; q++) {
            int l = pairs[limb][q][0], r = pairs[limb][q][1];
            float pl[3], pr_[3], gl[3], gr[3];
            for (int c = 0; c < 3; c++) {
                pl[c] = P(pr, f, l)[c] - P(pr, f, S_PELVIS)[c], pr_[c] = P(pr, f, r)[c] - P(pr, f, S_PELVIS)[c];
                gl[c] = P(gt, f, l)[c] - P(gt, f, S_PELVIS)[c], gr[c] = P(gt, f, r)[c] - P(gt, f, S_PELVIS)[c];
            }
            same += dist_ff(pl, gl) + dist_ff(pr_, gr);
            other += dist_ff(pl, gr) + dist_ff(pr_, gl);
        }
        if (same > 0.4 && other < 0.5 * same) return 1; /* 4 joints, over 10 cm each on average */
    }
    return 0;
}

/* Whether frame f's shoulders' left-to-right line, seen along up (unit),
 * turns more than 90 degrees from its hips'. */
static int twisted(const kire_track3d *t, const double *up, int f)
{
    double h[3], s[3], hu = 0, su = 0, d = 0;
    for (int c = 0; c < 3; c++) {
        h[c] = P(t, f, S_LHIP)[c] - P(t, f, S_RHIP)[c], s[c] = P(t, f, S_LSH)[c] - P(t, f, S_RSH)[c];
        hu += h[c] * up[c], su += s[c] * up[c];
    }
    for (int c = 0; c < 3; c++) d += (h[c] - hu * up[c]) * (s[c] - su * up[c]);
    return d < 0;
}

static double hand_peak_ratio(const kire_track3d *pr, const kire_track3d *gt, int F)
{
    double r = 0;
    for (int side = 0; side < 2; side++) {
        int j = side ? S_RWR : S_LWR;
        double g = peak_speed(gt, pr, F, j);
        if (!(g > 0)) return NAN;
        r += 0.5 * peak_speed(pr, gt, F, j) / g;
    }
    return r;
}

/* Mean |third difference| of each hand's unit direction (wrist to hand_tip), degrees per frame^3, over
 * frames where both t and other are valid; NaN without hand tips. */
static double hand_turn_jitter(const kire_track3d *t, const kire_track3d *other, int F)
{
    if (!t->hand_tip || !other->hand_tip) return NAN;
    double sum = 0;
    long n = 0;
    for (int f = 1; f + 2 < F; f++) {
        int ok = 1;
        for (int k = f - 1; k <= f + 2; k++) ok &= t->valid[k] && other->valid[k];
        for (int side = 0; ok && side < 2; side++) {
            double u[4][3], j2 = 0;
            for (int k = 0; k < 4; k++) {
                const float *w = P(t, f - 1 + k, side ? S_RWR : S_LWR), *e = &t->hand_tip[((size_t)(f - 1 + k) * 2 + side) * 3];
                double d[3] = {e[0] - w[0], e[1] - w[1], e[2] - w[2]}, l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                for (int c = 0; c < 3; c++) u[k][c] = l > 1e-9 ? d[c] / l : 0;
            }
            for (int c = 0; c < 3; c++) j2 += pow(-u[0][c] + 3 * u[1][c] - 3 * u[2][c] + u[3][c], 2);
            sum += sqrt(j2) * 180 / M_PI;
            n++;
        }
    }
    return n ? sum / n : NAN;
}

kire_status kire_score_tracks(const kire_track3d *pr, const kire_track3d *gt, kire_score *o, kire_error *err)
{
    memset(o, 0, sizeof *o);
    int F = pr->n_frames < gt->n_frames ? pr->n_frames : gt->n_frames;
    if (F < 1) return kire_error_set(err, KIRE_ERR_ARG, "nothing to compare");
    double mp = 0, pa = 0, acc = 0, jit = 0, jitg = 0, slide = 0, pen = 0, flo = 0;
    long n = 0, na = 0, nj = 0, ns = 0;
    double stand[2], plant_p[2] = {0, 0}, plant_g[2] = {0, 0}, *h = malloc((size_t)F * sizeof *h);
    int feet = gt->has_floor && pr->has_floor && gt->foot_low && pr->foot_low; /* penetration and floating measurable */
    if (!h) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory scoring %d frames", F);
    for (int side = 0; side < 2; side++) {
        stand[side] = standing_height(gt, F, side ? S_RANK : S_LANK, h);
        if (feet) plant_p[side] = planted_low(pr, F, side, h), plant_g[side] = planted_low(gt, F, side, h);
    }
    free(h);
    for (int f = 0; f < F; f++) {
        if (!pr->valid[f] || !gt->valid[f]) continue;
        double x[KIRE_SCORE_J][3], y[KIRE_SCORE_J][3], xa[KIRE_SCORE_J][3];
        for (int j = 0; j < KIRE_SCORE_J; j++)
            for (int c = 0; c < 3; c++) {
                x[j][c] = P(pr, f, j)[c] - P(pr, f, S_PELVIS)[c];
                y[j][c] = P(gt, f, j)[c] - P(gt, f, S_PELVIS)[c];
            }
        procrustes((const double(*)[3])x, (const double(*)[3])y, KIRE_SCORE_J, xa);
        if (pr != gt) o->swapped_frames += swapped(pr, gt, f);
        o->twisted_frames += twisted(pr, pr->has_floor ? pr->up : gt->up, f);
        for (int j = 0; j < KIRE_SCORE_J; j++) {
            mp += sqrt(pow(x[j][0] - y[j][0], 2) + pow(x[j][1] - y[j][1], 2) + pow(x[j][2] - y[j][2], 2));
            pa += sqrt(pow(xa[j][0] - y[j][0], 2) + pow(xa[j][1] - y[j][1], 2) + pow(xa[j][2] - y[j][2], 2));
        }
        n++;
        /* Accelerations and jerks of root-aligned joints (needs valid neighbours). */
        if (f >= 1 && f + 2 < F && pr->valid[f - 1] && pr->valid[f + 1] && pr->valid[f + 2] && gt->valid[f - 1] &&
            gt->valid[f + 1] && gt->valid[f + 2]) {
            for (int j = 0; j < KIRE_SCORE_J; j++) {
                double ap[3], ag[3], jp[3], jg[3];
                for (int c = 0; c < 3; c++) {
                    double p0 = P(pr, f - 1, j)[c] - P(pr, f - 1, 0)[c], p1 = P(pr, f, j)[c] - P(pr, f, 0)[c];
                    double p2 = P(pr, f + 1, j)[c] - P(pr, f + 1, 0)[c], p3 = P(pr, f + 2, j)[c] - P(pr, f + 2, 0)[c];
                    double g0 = P(gt, f - 1, j)[c] - P(gt, f - 1, 0)[c], g1 = P(gt, f, j)[c] - P(gt, f, 0)[c];
                    double g2 = P(gt, f + 1, j)[c] - P(gt, f + 1, 0)[c], g3 = P(gt, f + 2, j)[c] - P(gt, f + 2, 0)[c];
                    ap[c] = p0 - 2 * p1 + p2;
                    ag[c] = g0 - 2 * g1 + g2;
                    jp[c] = -p0 + 3 * p1 - 3 * p2 + p3;
                    jg[c] = -g0 + 3 * g1 - 3 * g2 + g3;
                }
                acc += sqrt(pow(ap[0] - ag[0], 2) + pow(ap[1] - ag[1], 2) + pow(ap[2] - ag[2], 2));
                jit += sqrt(jp[0] * jp[0] + jp[1] * jp[1] + jp[2] * jp[2]);
                jitg += sqrt(jg[0] * jg[0] + jg[1] * jg[1] + jg[2] * jg[2]);
                na++;
            }
            nj++;
        }
        /* Foot contacts from the truth: ankle within 5 cm of its floor-level height and slow. */
        if (gt->has_floor && f >= 1 && pr->valid[f - 1] && gt->valid[f - 1]) {
            for (int side = 0; side < 2; side++) {
                int a = side ? S_RANK : S_LANK;
                const double *u = gt->up;
                double hg = P(gt, f, a)[0] * u[0] + P(gt, f, a)[1] * u[1] + P(gt, f, a)[2] * u[2] - gt->floor_h;
                double dg[3], dp[3];
                for (int c = 0; c < 3; c++) {
                    dg[c] = P(gt, f, a)[c] - P(gt, f - 1, a)[c];
                    dp[c] = P(pr, f, a)[c] - P(pr, f - 1, a)[c];
                }
                double vg_up = dg[0] * u[0] + dg[1] * u[1] + dg[2] * u[2];
                double hg_speed = sqrt(fmax(0, dg[0] * dg[0] + dg[1] * dg[1] + dg[2] * dg[2] - vg_up * vg_up));
                if (hg > stand[side] + 0.05 || hg_speed > 0.01 * 30 / gt->fps) continue;
                const double *up = pr->has_floor ? pr->up : gt->up;
                double vp_up = dp[0] * up[0] + dp[1] * up[1] + dp[2] * up[2];
                slide += sqrt(fmax(0, dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2] - vp_up * vp_up));
                if (feet) { /* the foot's lowest point: under the floor, or higher over its planted height than the truth's */
                    double lp = pr->foot_low[(size_t)f * 2 + side], lg = gt->foot_low[(size_t)f * 2 + side];
                    if (lp < 0) pen += -lp;
                    double d = (lp - plant_p[side]) - (lg - plant_g[side]);
                    if (d > 0) flo += d;
                }
                ns++;
            }
        }
    }
    if (!n) return kire_error_set(err, KIRE_ERR_ARG, "no frame has both a prediction and the truth");
    o->frames = (int)n;
    o->mpjpe_mm = 1000 * mp / (n * KIRE_SCORE_J);
    o->pa_mpjpe_mm = 1000 * pa / (n * KIRE_SCORE_J);
    o->accel_err_mm = na ? 1000 * acc / na : NAN;
    o->jitter_mm = na ? 1000 * jit / na : NAN;
    o->jitter_true_mm = na ? 1000 * jitg / na : NAN;
    o->foot_slide_mm = ns ? 1000 * slide / ns : NAN;
    o->penetration_mm = ns && feet ? 1000 * pen / ns : NAN;
    o->floating_mm = ns && feet ? 1000 * flo / ns : NAN;
    double bs = 0;
    int nb = (int)(sizeof bones / sizeof bones[0]);
    for (int b = 0; b < nb; b++) {
        double s1 = 0, s2 = 0;
        int m = 0;
        for (int pass = 0; pass < 2; pass++)
            for (int f = 0; f < pr->n_frames; f++) {
                if (!pr->valid[f]) continue;
                const float *a = P(pr, f, bones[b][0]), *c = P(pr, f, bones[b][1]);
                double l = sqrt(pow(a[0] - c[0], 2) + pow(a[1] - c[1], 2) + pow(a[2] - c[2], 2));
                if (pass == 0) {
                    s1 += l;
                    m++;
                } else {
                    s2 += (l - s1 / m) * (l - s1 / m); /* two passes: no cancellation */
                }
            }
        if (m) bs += sqrt(s2 / m);
    }
    o->bone_std_mm = 1000 * bs / nb;
    o->hand_peak_ratio = hand_peak_ratio(pr, gt, F);
    o->hand_turn_jitter_deg = hand_turn_jitter(pr, gt, F);
    o->hand_turn_jitter_true_deg = hand_turn_jitter(gt, pr, F);
    return KIRE_OK;
}

/* ---- readers ---- */

static void set_joint(kire_track3d *t, int f, int j, double x, double y, double z)
{
    float *p = &t->pos[((size_t)f * KIRE_SCORE_J + j) * 3];
    p[0] = (float)x;
    p[1] = (float)y;
    p[2] = (float)z;
}

static void finish_spine(kire_track3d *t, int f)
{
    for (int c = 0; c < 3; c++)
        t->pos[((size_t)f * KIRE_SCORE_J + S_SPINE) * 3 + c] =
            0.5f * (P(t, f, S_PELVIS)[c] + P(t, f, S_NECK)[c]);
}

/* Names in Kire's skeleton (and Mixamo's) for each scored joint. */
static const char *const kire_names[KIRE_SCORE_J] = {"Hips", NULL, "Neck", "Head", "LeftArm", "RightArm", "LeftForeArm",
                                                     "RightForeArm", "LeftHand", "RightHand", "LeftUpLeg", "RightUpLeg",
                                                     "LeftLeg", "RightLeg", "LeftFoot", "RightFoot"};

static int name_index(const char *nm)
{
    const char *c = strrchr(nm, ':');
    if (c) nm = c + 1;
    for (int j = 0; j < KIRE_SCORE_J; j++)
        if (kire_names[j] && !strcasecmp(nm, kire_names[j])) return j;
    return -1;
}

/* Whether a truth joint belongs to the given foot: "LeftFoot", "LeftToeBase", "LeftToeTip" (a Mixamo prefix allowed). */
static int is_foot_point(const char *nm, int side)
{
    const char *c = strrchr(nm, ':'), *pre = side ? "Right" : "Left";
    if (c) nm = c + 1;
    return !strncasecmp(nm, pre, strlen(pre)) && (strcasestr(nm, "foot") || strcasestr(nm, "toe"));
}

/* foot_low of a truth file: each foot's lowest joint (world Y up) over the floor. */
static void truth_feet(const kire_json *names, const kire_json *fr, double floor_y, kire_track3d *t)
{
    for (size_t f = 0; f < fr->n; f++) {
        const kire_json *jt = kire_json_get(&fr->child[f], "joints");
        for (int side = 0; side < 2; side++) {
            double lo = INFINITY;
            for (size_t i = 0; i < names->n; i++)
                if (names->child[i].string && is_foot_point(names->child[i].string, side))
                    lo = fmin(lo, kire_json_num(kire_json_at(kire_json_at(jt, i), 1), INFINITY) - floor_y);
            t->foot_low[f * 2 + side] = isfinite(lo) ? (float)lo : 0;
        }
    }
}

/* A truth file's world point p (a JSON [x, y, z]) in camera axes q: R (world to camera) times p minus the camera's place cp. */
static void truth_point(double R[3][3], const double cp[3], const kire_json *p, double q[3])
{
    double w[3];
    for (int c = 0; c < 3; c++) w[c] = kire_json_num(kire_json_at(p, (size_t)c), 0) - cp[c];
    for (int r = 0; r < 3; r++) q[r] = R[r][0] * w[0] + R[r][1] * w[1] + R[r][2] * w[2];
}

/* hand_tip of a truth file, in camera axes: its "LeftHandTip" and "RightHandTip" joints (a Mixamo prefix
 * allowed); left NULL without both. Returns -1 out of memory, else 0. */
static int truth_hands(const kire_json *names, const kire_json *fr, double R[3][3], const double cp[3], kire_track3d *t)
{
    int tip[2] = {-1, -1};
    for (size_t i = 0; i < names->n; i++) {
        const char *nm = names->child[i].string, *c = nm ? strrchr(nm, ':') : NULL;
        if (c) nm = c + 1;
        for (int side = 0; nm && side < 2; side++)
            if (!strcasecmp(nm, side ? "RightHandTip" : "LeftHandTip")) tip[side] = (int)i;
    }
    if (tip[0] < 0 || tip[1] < 0) return 0;
    if (!(t->hand_tip = calloc(fr->n * 6 + 1, sizeof(float)))) return -1;
    for (size_t f = 0; f < fr->n; f++)
        for (int side = 0; side < 2; side++) {
            double q[3];
            truth_point(R, cp, kire_json_at(kire_json_get(&fr->child[f], "joints"), (size_t)tip[side]), q);
            for (int r = 0; r < 3; r++) t->hand_tip[(f * 2 + side) * 3 + r] = (float)q[r];
        }
    return 0;
}

kire_status kire_track3d_from_truth(const char *path, kire_track3d *t, kire_error *err)
{
    kire_json *j;
    kire_status st = kire_json_load(path, &j, err);
    if (st) return st;
    const kire_json *cam = kire_json_get(j, "camera"), *names = kire_json_get(j, "joint_names"), *fr = kire_json_get(j, "frames");
    const kire_json *R = kire_json_get(cam, "world_to_camera"), *pos = kire_json_get(cam, "position");
    if (!cam || !names || !fr || !R || !pos) {
        kire_json_free(j);
        return kire_error_set(err, KIRE_ERR_FORMAT, "%s is not a Kire truth file (camera, joint_names, frames)", path);
    }
    int map[KIRE_SCORE_J];
    for (int k = 0; k < KIRE_SCORE_J; k++) map[k] = -1;
    for (size_t i = 0; i < names->n; i++) {
        int k = names->child[i].string ? name_index(names->child[i].string) : -1;
        if (k >= 0 && map[k] < 0) map[k] = (int)i;
    }
    double Rm[3][3], cp[3];
    for (int r = 0; r < 3; r++) {
        cp[r] = kire_json_num(kire_json_at(pos, (size_t)r), 0);
        for (int c = 0; c < 3; c++) Rm[r][c] = kire_json_num(kire_json_at(kire_json_at(R, (size_t)r), (size_t)c), 0);
    }
    if ((st = track_alloc(t, (int)fr->n, kire_json_num(kire_json_get(j, "fps"), 30), err))) {
        kire_json_free(j);
        return st;
    }
    for (size_t f = 0; f < fr->n; f++) {
        const kire_json *jt = kire_json_get(&fr->child[f], "joints");
        int ok = 1;
        for (int k = 0; k < KIRE_SCORE_J; k++) {
            if (k == S_SPINE) continue;
            const kire_json *p = map[k] >= 0 ? kire_json_at(jt, (size_t)map[k]) : NULL;
            if (!p) {
                ok = 0;
                continue;
            }
            double q[3];
            truth_point(Rm, cp, p, q);
            set_joint(t, (int)f, k, q[0], q[1], q[2]);
        }
        finish_spine(t, (int)f);
        t->valid[f] = (unsigned char)ok;
    }
    if (truth_hands(names, fr, Rm, cp, t)) {
        kire_track3d_free(t);
        kire_json_free(j);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    /* The world's up (Y) in camera axes, and the floor (Y = floor_y, default 0) along it. */
    t->has_floor = 1;
    truth_feet(names, fr, kire_json_num(kire_json_get(j, "floor_y"), 0), t);
    for (int r = 0; r < 3; r++) t->up[r] = Rm[r][1];
    double fl[3] = {-cp[0], kire_json_num(kire_json_get(j, "floor_y"), 0) - cp[1], -cp[2]}, q[3];
    for (int r = 0; r < 3; r++) q[r] = Rm[r][0] * fl[0] + Rm[r][1] * fl[1] + Rm[r][2] * fl[2];
    t->floor_h = t->up[0] * q[0] + t->up[1] * q[1] + t->up[2] * q[2];
    kire_json_free(j);
    return KIRE_OK;
}

/* foot_low of a BVH (Y up, the floor at 0): each foot joint's lowest point, itself, a descendant or an End Site. */
static void bvh_feet(const kire_skeleton *sk, int F, int lfoot, int rfoot, const float *wp, const float *ep, kire_track3d *t)
{
    const int J = sk->n_joints;
    for (int f = 0; f < F; f++)
        for (int side = 0; side < 2; side++) {
            int foot = side ? rfoot : lfoot;
            double lo = INFINITY;
            for (int j = 0; j < J; j++) {
                int a = j;
                while (a >= 0 && a != foot) a = sk->parent[a];
                if (a != foot) continue;
                lo = fmin(lo, wp[((size_t)f * J + j) * 3 + 1]);
                if (sk->has_end[j]) lo = fmin(lo, ep[((size_t)f * J + j) * 3 + 1]);
            }
            t->foot_low[(size_t)f * 2 + side] = (float)lo;
        }
}

/* hand_tip of a BVH, in the track's axes (x, -y, -z): each hand joint's End Site, or the mean of its
 * children (the fingers); left NULL where a hand has neither. Returns -1 out of memory, else 0. */
static int bvh_hands(const kire_skeleton *sk, int F, int lhand, int rhand, const float *wp, const float *ep, kire_track3d *t)
{
    const int J = sk->n_joints;
    int kids[2] = {0, 0};
    for (int j = 0; j < J; j++) kids[0] += sk->parent[j] == lhand, kids[1] += sk->parent[j] == rhand;
    if (!(sk->has_end[lhand] || kids[0]) || !(sk->has_end[rhand] || kids[1])) return 0;
    if (!(t->hand_tip = calloc((size_t)F * 6 + 1, sizeof(float)))) return -1;
    for (int f = 0; f < F; f++)
        for (int side = 0; side < 2; side++) {
            int h = side ? rhand : lhand;
            double e[3] = {0, 0, 0};
            if (sk->has_end[h]) {
                for (int c = 0; c < 3; c++) e[c] = ep[((size_t)f * J + h) * 3 + c];
            } else {
                for (int j = 0; j < J; j++)
                    for (int c = 0; sk->parent[j] == h && c < 3; c++) e[c] += wp[((size_t)f * J + j) * 3 + c] / kids[side];
            }
            float *o = &t->hand_tip[((size_t)f * 2 + side) * 3];
            o[0] = (float)e[0], o[1] = (float)-e[1], o[2] = (float)-e[2];
        }
    return 0;
}

kire_status kire_track3d_from_bvh(const char *path, kire_track3d *t, kire_error *err)
{
    kire_motion m;
    kire_status st = kire_bvh_read(path, NULL, &m, err);
    if (st) return st;
    int map[KIRE_SCORE_J];
    for (int k = 0; k < KIRE_SCORE_J; k++) map[k] = -1;
    for (int jj = 0; jj < m.skel.n_joints; jj++) {
        int k = name_index(m.skel.name[jj]);
        if (k >= 0 && map[k] < 0) map[k] = jj;
    }
    for (int k = 0; k < KIRE_SCORE_J; k++)
        if (k != S_SPINE && map[k] < 0) {
            kire_motion_free(&m);
            return kire_error_set(err, KIRE_ERR_UNSUPPORTED, "%s: no joint for %s (Kire or Mixamo names needed)", path,
                                  kire_score_joint_names[k]);
        }
    const int J = m.skel.n_joints;
    size_t fj = (size_t)m.n_frames * J;
    float *wp = malloc(fj * 3 * sizeof(float)), *wr = malloc(fj * 4 * sizeof(float)), *ep = malloc(fj * 3 * sizeof(float));
    if (!wp || !wr || !ep || (st = track_alloc(t, m.n_frames, 1 / m.frame_time, err))) {
        free(wp), free(wr), free(ep);
        kire_motion_free(&m);
        return st ? st : kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    kire_motion_fk(&m, wp, wr);
    kire_motion_fk_ends(&m, wp, wr, ep);
    bvh_feet(&m.skel, m.n_frames, map[S_LANK], map[S_RANK], wp, ep, t);
    int nomem = bvh_hands(&m.skel, m.n_frames, map[S_LWR], map[S_RWR], wp, ep, t);
    free(wr), free(ep);
    if (nomem) {
        free(wp);
        kire_track3d_free(t);
        kire_motion_free(&m);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    for (int f = 0; f < m.n_frames; f++) {
        for (int k = 0; k < KIRE_SCORE_J; k++) {
            if (k == S_SPINE) continue;
            const float *p = &wp[((size_t)f * J + map[k]) * 3];
            set_joint(t, f, k, p[0], -p[1], -p[2]); /* Kire's world: X right, Y up, Z toward the camera */
        }
        finish_spine(t, f);
        t->valid[f] = 1;
    }
    t->has_floor = 1;
    t->up[0] = 0;
    t->up[1] = -1;
    t->up[2] = 0;
    t->floor_h = 0;
    free(wp);
    kire_motion_free(&m);
    return KIRE_OK;
}

kire_status kire_track3d_from_landmarks(const char *path, kire_track3d *t, kire_error *err)
{
    kire_landmarks lm;
    kire_status st = kire_landmarks_read_json(path, &lm, err);
    if (st) return st;
    if ((st = track_alloc(t, lm.n_frames, lm.fps, err))) {
        kire_landmarks_free(&lm);
        return st;
    }
    /* Each score joint as the midpoint of two landmarks (the same one twice: that landmark). */
    static const int bp[KIRE_SCORE_J][2] = {
        {KIRE_LM_LEFT_HIP, KIRE_LM_RIGHT_HIP}, {-1, -1}, {KIRE_LM_LEFT_SHOULDER, KIRE_LM_RIGHT_SHOULDER},
        {KIRE_LM_LEFT_EAR, KIRE_LM_RIGHT_EAR}, {KIRE_LM_LEFT_SHOULDER, KIRE_LM_LEFT_SHOULDER},
        {KIRE_LM_RIGHT_SHOULDER, KIRE_LM_RIGHT_SHOULDER}, {KIRE_LM_LEFT_ELBOW, KIRE_LM_LEFT_ELBOW},
        {KIRE_LM_RIGHT_ELBOW, KIRE_LM_RIGHT_ELBOW}, {KIRE_LM_LEFT_WRIST, KIRE_LM_LEFT_WRIST},
        {KIRE_LM_RIGHT_WRIST, KIRE_LM_RIGHT_WRIST}, {KIRE_LM_LEFT_HIP, KIRE_LM_LEFT_HIP}, {KIRE_LM_RIGHT_HIP, KIRE_LM_RIGHT_HIP},
        {KIRE_LM_LEFT_KNEE, KIRE_LM_LEFT_KNEE}, {KIRE_LM_RIGHT_KNEE, KIRE_LM_RIGHT_KNEE},
        {KIRE_LM_LEFT_ANKLE, KIRE_LM_LEFT_ANKLE}, {KIRE_LM_RIGHT_ANKLE, KIRE_LM_RIGHT_ANKLE}};
    if (!(t->hand_tip = calloc((size_t)lm.n_frames * 6 + 1, sizeof(float)))) {
        kire_track3d_free(t);
        kire_landmarks_free(&lm);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    for (int f = 0; f < lm.n_frames; f++) {
        t->valid[f] = lm.present[f];
        for (int k = 0; k < KIRE_SCORE_J; k++) {
            if (k == S_SPINE) continue;
            const float *a = &lm.world[((size_t)f * KIRE_POSE_N + bp[k][0]) * 3], *b = &lm.world[((size_t)f * KIRE_POSE_N + bp[k][1]) * 3];
            set_joint(t, f, k, 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2]));
        }
        finish_spine(t, f);
        for (int side = 0; side < 2; side++) { /* the hand's far end: the knuckles, index and pinky's midpoint */
            const float *a = &lm.world[((size_t)f * KIRE_POSE_N + (side ? KIRE_LM_RIGHT_INDEX : KIRE_LM_LEFT_INDEX)) * 3];
            const float *b = &lm.world[((size_t)f * KIRE_POSE_N + (side ? KIRE_LM_RIGHT_PINKY : KIRE_LM_LEFT_PINKY)) * 3];
            for (int c = 0; c < 3; c++) t->hand_tip[((size_t)f * 2 + side) * 3 + c] = 0.5f * (a[c] + b[c]);
        }
    }
    t->has_floor = 0; /* hip-centred: no floor */
    kire_landmarks_free(&lm);
    return KIRE_OK;
}
