/*
 * penetration.c — finding the frames where a hand or forearm is inside the
 * body or a foot below the floor, and pushing them out (kire/body.h).
 */
#include "kire/body.h"
#include "fit/smooth.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Movers against the parts they may sink into (never a part they are joined to). */
static const int movers[4] = {KIRE_PART_L_FOREARM, KIRE_PART_L_HAND, KIRE_PART_R_FOREARM, KIRE_PART_R_HAND};
static const int obstacles[7] = {KIRE_PART_HEAD,   KIRE_PART_NECK,    KIRE_PART_CHEST,  KIRE_PART_ABDOMEN,
                                 KIRE_PART_PELVIS, KIRE_PART_L_THIGH, KIRE_PART_R_THIGH};
#define N_PAIRS (4 * 7 + 2) /* the arms' pairs, then each foot on the floor */

/* A foot lower than this under the floor is lifted (the floor is the reference's lowest foot point). */
#define FLOOR_ALLOW_M 0.002
/* The eased passes' correction field (correction_field): its cutoff is this over ease_s (3 Hz at
 * the default 0.1 s: a push eases in over about 0.1 s, and its speed does not step); a frame it
 * leaves short of FIELD_REACH of its own correction weighs FIELD_GAIN times more in the next of
 * FIELD_FITS fits. Against corrections eased in over 0.1 s and smoothed along each run alone, on
 * the 17 ground-truth clips: acceleration error 9.11 -> 9.03 mm/f^2, jitter 5.80 -> 5.63 mm/f^3
 * (the mocap kick at 35 degrees 9.58 -> 9.19 and 9.28 -> 8.43), no frame left in. */
#define FIELD_EASE_HZ_S 0.3
#define FIELD_REACH 0.95
#define FIELD_GAIN 4.0
#define FIELD_FITS 3

void kire_penetration_opts_default(kire_penetration_opts *o)
{
    o->allow_m = 0.01;
    o->clearance_m = 0.002;
    o->ease_s = 0.1;
}

void kire_penetration_report_free(kire_penetration_report *rep)
{
    if (!rep) return;
    free(rep->before);
    free(rep->after);
    memset(rep, 0, sizeof *rep);
}

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* Closest points c1 on p0-p1 and c2 on q0-q1 (Ericson, Real-Time Collision Detection 5.1.9); s: c1's parameter. */
static void seg_closest(const double p0[3], const double p1[3], const double q0[3], const double q1[3], double c1[3],
                        double c2[3], double *s_out)
{
    double d1[3], d2[3], r[3];
    for (int c = 0; c < 3; c++) {
        d1[c] = p1[c] - p0[c];
        d2[c] = q1[c] - q0[c];
        r[c] = p0[c] - q0[c];
    }
    double a = dot3(d1, d1), e = dot3(d2, d2), f = dot3(d2, r), s = 0, t = 0;
    if (a <= 1e-12 && e <= 1e-12) {
        s = t = 0;
    } else if (a <= 1e-12) {
        t = fmin(fmax(f / e, 0), 1);
    } else {
        double cc = dot3(d1, r);
        if (e <= 1e-12) {
            s = fmin(fmax(-cc / a, 0), 1);
        } else {
            double b = dot3(d1, d2), den = a * e - b * b;
            s = den > 1e-12 ? fmin(fmax((b * f - cc * e) / den, 0), 1) : 0;
            t = (b * s + f) / e;
            if (t < 0) {
                t = 0;
                s = fmin(fmax(-cc / a, 0), 1);
            } else if (t > 1) {
                t = 1;
                s = fmin(fmax((b - cc) / a, 0), 1);
            }
        }
    }
    for (int c = 0; c < 3; c++) {
        c1[c] = p0[c] + d1[c] * s;
        c2[c] = q0[c] + d2[c] * t;
    }
    *s_out = s;
}

/* Depth of mover segment m0-m1 (radius rm) in the obstacle (o0-o1, ro), and the
 * normal out of the obstacle. Negative: apart. */
static double capsule_depth(const double m0[3], const double m1[3], double rm, const double o0[3], const double o1[3],
                            double ro, double normal[3])
{
    double c1[3], c2[3], s;
    seg_closest(m0, m1, o0, o1, c1, c2, &s);
    double d[3] = {c1[0] - c2[0], c1[1] - c2[1], c1[2] - c2[2]}, dist = sqrt(dot3(d, d)), n = dist;
    if (n < 1e-9) { /* on the axis: out sideways from the obstacle's axis */
        double ax[3] = {o1[0] - o0[0], o1[1] - o0[1], o1[2] - o0[2]};
        d[0] = -ax[2];
        d[1] = 0;
        d[2] = ax[0];
        n = sqrt(dot3(d, d));
        if (n < 1e-9) {
            d[0] = d[1] = 0;
            d[2] = n = 1;
        }
    }
    for (int c = 0; c < 3; c++) normal[c] = d[c] / n;
    return rm + ro - dist;
}

/* The obstacles' segments at one frame. */
typedef struct frame_body {
    double o0[7][3], o1[7][3];
    int has[7];
} frame_body;

static void body_at(const kire_collision_body *b, const kire_skeleton *s, const float *wp, const float *wr, int f, frame_body *fb)
{
    for (int i = 0; i < 7; i++) fb->has[i] = kire_collision_segment(b, s, wp, wr, f, obstacles[i], fb->o0[i], fb->o1[i]);
}

/* The push that takes a mover segment out of every obstacle it is in: each
 * one's normal times its depth plus clearance, summed. Returns the deepest depth. */
static double push_out(const kire_collision_body *b, const frame_body *fb, int mover, const double m0[3], const double m1[3],
                       double clearance, double push[3])
{
    double best = -INFINITY;
    for (int i = 0; i < 7; i++) {
        if (!fb->has[i]) continue;
        double n[3];
        double d = capsule_depth(m0, m1, b->part[mover].radius_m, fb->o0[i], fb->o1[i], b->part[obstacles[i]].radius_m, n);
        if (d > best) best = d;
        if (d > -clearance)
            for (int c = 0; c < 3; c++) push[c] += n[c] * (d + clearance);
    }
    return best;
}

/* Per frame and pair: the depth (m), -inf where absent. depth[F][N_PAIRS]. */
static void depths(const kire_motion *m, const kire_collision_body *b, const float *wp, const float *wr, double *depth)
{
    const int F = m->n_frames;
    for (int f = 0; f < F; f++) {
        frame_body fb;
        body_at(b, &m->skel, wp, wr, f, &fb);
        double *d = depth + (size_t)f * N_PAIRS;
        for (int k = 0; k < 4; k++) {
            double m0[3], m1[3], n[3];
            int has = kire_collision_segment(b, &m->skel, wp, wr, f, movers[k], m0, m1);
            for (int i = 0; i < 7; i++)
                d[k * 7 + i] = has && fb.has[i] ? capsule_depth(m0, m1, b->part[movers[k]].radius_m, fb.o0[i], fb.o1[i],
                                                                b->part[obstacles[i]].radius_m, n)
                                                : -INFINITY;
        }
        for (int side = 0; side < 2; side++) {
            double p0[3], p1[3];
            int has = b->part[KIRE_PART_FLOOR].present &&
                      kire_collision_segment(b, &m->skel, wp, wr, f, side ? KIRE_PART_R_FOOT : KIRE_PART_L_FOOT, p0, p1);
            d[28 + side] = has ? b->floor_y - fmin(p0[1], p1[1]) : -INFINITY;
        }
    }
}

static int pair_limb_part(int p) { return p < 28 ? movers[p / 7] : (p == 28 ? KIRE_PART_L_FOOT : KIRE_PART_R_FOOT); }
static int pair_body_part(int p) { return p < 28 ? obstacles[p % 7] : KIRE_PART_FLOOR; }
static double pair_allow(int p, const kire_penetration_opts *o) { return p < 28 ? o->allow_m : FLOOR_ALLOW_M; }

static kire_status fk_alloc(const kire_motion *m, float **wp, float **wr, kire_error *err)
{
    size_t n = (size_t)m->n_frames * m->skel.n_joints;
    *wp = malloc(n * 3 * sizeof(float));
    *wr = malloc(n * 4 * sizeof(float));
    if (!*wp || !*wr) {
        free(*wp);
        free(*wr);
        *wp = *wr = NULL;
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    kire_motion_fk(m, *wp, *wr);
    return KIRE_OK;
}

/* Stretches of frames with depth > 0 per pair, from depth[F][N_PAIRS]. */
static kire_status stretches(const double *depth, int F, const kire_penetration_opts *o, int only_deep, kire_penetration **out,
                             int *n_out, int *frames_in, double *max_depth, kire_error *err)
{
    int cap = 16, n = 0, fin = 0;
    double mx = 0;
    kire_penetration *list = malloc((size_t)cap * sizeof *list);
    if (!list) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    for (int f = 0; f < F; f++) {
        int in = 0;
        for (int p = 0; p < N_PAIRS; p++) {
            double d = depth[(size_t)f * N_PAIRS + p];
            if (d > pair_allow(p, o)) in = 1;
            if (d > mx) mx = d;
        }
        fin += in;
    }
    for (int p = 0; p < N_PAIRS; p++)
        for (int f = 0; f < F;) {
            if (!(depth[(size_t)f * N_PAIRS + p] > 0)) {
                f++;
                continue;
            }
            int a = f;
            double dm = 0;
            while (f < F && depth[(size_t)f * N_PAIRS + p] > 0) dm = fmax(dm, depth[(size_t)f++ * N_PAIRS + p]);
            int contact = dm <= pair_allow(p, o);
            if (only_deep && contact) continue;
            if (n == cap) {
                kire_penetration *nl = realloc(list, (size_t)(cap *= 2) * sizeof *list);
                if (!nl) {
                    free(list);
                    return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
                }
                list = nl;
            }
            list[n++] = (kire_penetration){pair_limb_part(p), pair_body_part(p), a, f - 1, (float)dm, contact};
        }
    *out = list;
    *n_out = n;
    if (frames_in) *frames_in = fin;
    if (max_depth) *max_depth = mx;
    return KIRE_OK;
}

kire_status kire_penetration_detect(const kire_motion *m, const kire_collision_body *b, const kire_penetration_opts *opts,
                                    kire_penetration **out, int *n, int *frames_in, double *max_depth_m, kire_error *err)
{
    kire_penetration_opts o;
    if (opts) o = *opts;
    else kire_penetration_opts_default(&o);
    *out = NULL;
    *n = 0;
    float *wp, *wr;
    kire_status st = fk_alloc(m, &wp, &wr, err);
    if (st) return st;
    double *depth = malloc((size_t)m->n_frames * N_PAIRS * sizeof(double));
    if (!depth) st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    else {
        depths(m, b, wp, wr, depth);
        st = stretches(depth, m->n_frames, &o, 0, out, n, frames_in, max_depth_m, err);
    }
    free(depth);
    free(wp);
    free(wr);
    return st;
}

/* ---- resolution ---- */

/* Where the elbow (knee) and the wrist (ankle) go for a target and a hint:
 * the two-bone solution kire_motion_two_bone_ik gives, as points. */
static void ik_points(const double A[3], const double T[3], const double hint[3], double l1, double l2, const double up[3],
                      double E[3], double W[3])
{
    double n[3] = {T[0] - A[0], T[1] - A[1], T[2] - A[2]}, d = sqrt(dot3(n, n));
    double dmin = fabs(l1 - l2) * 1.0001 + 1e-9, dmax = (l1 + l2) * 0.999999;
    if (d < 1e-12) {
        memcpy(n, up, sizeof n);
        d = sqrt(dot3(n, n));
    }
    for (int c = 0; c < 3; c++) n[c] /= d > 1e-12 ? d : 1;
    double dd = d < dmin ? dmin : (d > dmax ? dmax : d);
    double x = (l1 * l1 - l2 * l2 + dd * dd) / (2 * dd), h = sqrt(fmax(l1 * l1 - x * x, 0));
    double u[3] = {hint[0] - A[0], hint[1] - A[1], hint[2] - A[2]}, pu = dot3(u, n);
    for (int c = 0; c < 3; c++) u[c] -= pu * n[c];
    if (sqrt(dot3(u, u)) < 1e-9) {
        double pv = dot3(up, n);
        for (int c = 0; c < 3; c++) u[c] = up[c] - pv * n[c];
    }
    double un = sqrt(dot3(u, u));
    for (int c = 0; c < 3; c++) {
        u[c] /= un > 1e-12 ? un : 1;
        E[c] = A[c] + n[c] * x + u[c] * h;
        W[c] = A[c] + n[c] * dd;
    }
}

static void joint_at(const float *wp, int J, int f, int j, double p[3])
{
    for (int c = 0; c < 3; c++) p[c] = wp[((size_t)f * J + j) * 3 + c];
}

/* One arm at one frame: where it is, and what it must stay out of. */
typedef struct arm_frame {
    double A[3], E0[3], W0[3], tip[3], up[3], l1, l2;
    double orig[3], cap;      /* the wrist before any pass, and how far from it it may go (m) */
    frame_body fb;
    int fore, hand;
} arm_frame;

static void arm_frame_at(const kire_collision_body *b, const kire_motion *m, const float *wp, const float *wr, int side, int f,
                         arm_frame *a)
{
    const int J = m->skel.n_joints;
    const kire_limb *L = &b->limb[side];
    a->fore = side ? KIRE_PART_R_FOREARM : KIRE_PART_L_FOREARM;
    a->hand = side ? KIRE_PART_R_HAND : KIRE_PART_L_HAND;
    double h0[3], h1[3];
    joint_at(wp, J, f, L->root, a->A);
    joint_at(wp, J, f, L->mid, a->E0);
    joint_at(wp, J, f, L->end, a->W0);
    kire_collision_segment(b, &m->skel, wp, wr, f, a->hand, h0, h1);
    for (int c = 0; c < 3; c++) {
        a->tip[c] = h1[c] - h0[c]; /* the hand keeps its world orientation */
        a->up[c] = a->E0[c] - a->A[c];
    }
    double lw[3] = {a->W0[0] - a->E0[0], a->W0[1] - a->E0[1], a->W0[2] - a->E0[2]};
    a->l1 = sqrt(dot3(a->up, a->up));
    a->l2 = sqrt(dot3(lw, lw));
    body_at(b, &m->skel, wp, wr, f, &a->fb);
}

/* The arm's depth in the body with the wrist target moved by dT and the elbow hint by dH;
 * push (may be NULL) receives the summed way out. */
static double arm_depth(const kire_collision_body *b, const arm_frame *a, const double dT[3], const double dH[3],
                        double clearance, double push_sum[3])
{
    double T[3], H[3], E[3], W[3], Wt[3], push[3] = {0, 0, 0};
    for (int c = 0; c < 3; c++) {
        T[c] = a->W0[c] + dT[c];
        H[c] = a->E0[c] + dH[c];
    }
    ik_points(a->A, T, H, a->l1, a->l2, a->up, E, W);
    for (int c = 0; c < 3; c++) Wt[c] = W[c] + a->tip[c];
    double d = fmax(push_out(b, &a->fb, a->fore, E, W, clearance, push), push_out(b, &a->fb, a->hand, W, Wt, clearance, push));
    if (push_sum) memcpy(push_sum, push, sizeof push);
    return d;
}

/* From a start (dT, dH), pushes the wrist target and the elbow hint out of
 * every obstacle until the arm is within allow_m; never farther than twice
 * the starting depth plus 2 cm from the start, nor than a->cap from where
 * the wrist was before any pass. Returns the depth left. */
static double arm_search(const kire_collision_body *b, const arm_frame *a, const kire_penetration_opts *o, double dT[3],
                         double dH[3])
{
    double budget = 0, start[3] = {dT[0], dT[1], dT[2]}, d = 0, prev_d = INFINITY;
    double best_d = INFINITY, best_T[3], best_H[3];
    int back_only = 0;
    for (int it = 0; it < 24; it++) {
        double push[3];
        d = arm_depth(b, a, dT, dH, o->clearance_m, push);
        if (d < best_d) { /* the search returns the best it saw, never a worse arm */
            best_d = d;
            memcpy(best_T, dT, sizeof best_T);
            memcpy(best_H, dH, sizeof best_H);
        }
        if (!(d > o->allow_m)) break;
        if (it == 0) budget = 2 * (d + o->clearance_m) + 0.02;
        if (d > prev_d) back_only = 1; /* the push made it worse (the elbow went in): draw back instead */
        prev_d = d;
        /* Pushes that cancel (a hand between the thighs), an arm too straight to go that way, or
         * one the push takes deeper: drawn back toward the shoulder, which it always can. */
        if (back_only || it >= 12 || sqrt(dot3(push, push)) < 0.25 * (d + o->clearance_m)) {
            double back[3], bn;
            for (int c = 0; c < 3; c++) back[c] = a->A[c] - (a->W0[c] + dT[c]);
            bn = sqrt(dot3(back, back));
            for (int c = 0; c < 3; c++) push[c] = bn > 1e-9 ? back[c] / bn * (d + o->clearance_m) : push[c];
        }
        for (int c = 0; c < 3; c++) {
            dT[c] += push[c];
            dH[c] += push[c];
        }
        double moved[3] = {dT[0] - start[0], dT[1] - start[1], dT[2] - start[2]}, mv = sqrt(dot3(moved, moved));
        double total[3], tv;
        for (int c = 0; c < 3; c++) total[c] = a->W0[c] + dT[c] - a->orig[c];
        tv = sqrt(dot3(total, total));
        if (mv > budget || tv > a->cap) { /* over this pass's budget, or too far from where the wrist began */
            double k = fmin(budget / fmax(mv, 1e-12), 1);
            for (int c = 0; c < 3; c++) {
                double nt = start[c] + moved[c] * k;
                dH[c] += nt - dT[c];
                dT[c] = nt;
                total[c] = a->W0[c] + dT[c] - a->orig[c];
            }
            tv = sqrt(dot3(total, total));
            if (tv > a->cap)
                for (int c = 0; c < 3; c++) {
                    double nt = a->orig[c] - a->W0[c] + total[c] * a->cap / tv;
                    dH[c] += nt - dT[c];
                    dT[c] = nt;
                }
            d = arm_depth(b, a, dT, dH, o->clearance_m, NULL);
            if (d < best_d) {
                best_d = d;
                memcpy(best_T, dT, sizeof best_T);
                memcpy(best_H, dH, sizeof best_H);
            }
            break;
        }
    }
    if (best_d < d) {
        memcpy(dT, best_T, sizeof best_T);
        memcpy(dH, best_H, sizeof best_H);
        d = best_d;
    }
    return d;
}

/* An arm's correction at frame f: the wrist target and elbow hint moves that
 * bring its forearm and hand out of every obstacle. Searched from no move and
 * from the previous frame's move (prev, NULL if none); of those that get
 * out, the one nearer the previous frame's, so the correction does not jump
 * from one side of a part to the other between frames. */
static void arm_correction(const kire_collision_body *b, const kire_motion *m, const float *wp, const float *wr, int side, int f,
                           const kire_penetration_opts *o, const double *prev, const double orig[3], double cap, double dT[3],
                           double dH[3])
{
    arm_frame a;
    arm_frame_at(b, m, wp, wr, side, f, &a);
    memcpy(a.orig, orig, sizeof a.orig);
    a.cap = cap;
    double cT[3] = {0, 0, 0}, cH[3] = {0, 0, 0};
    double dc = arm_search(b, &a, o, cT, cH);
    memcpy(dT, cT, sizeof cT);
    memcpy(dH, cH, sizeof cH);
    if (!prev) return;
    double wT[3] = {prev[0], prev[1], prev[2]}, wH[3] = {prev[3], prev[4], prev[5]};
    double dw = arm_search(b, &a, o, wT, wH);
    double jc = 0, jw = 0;
    for (int c = 0; c < 3; c++) {
        jc += (cT[c] - prev[c]) * (cT[c] - prev[c]);
        jw += (wT[c] - prev[c]) * (wT[c] - prev[c]);
    }
    int cold_ok = dc <= o->allow_m, warm_ok = dw <= o->allow_m;
    if ((warm_ok && (!cold_ok || jw < jc)) || (!warm_ok && !cold_ok && dw < dc)) {
        memcpy(dT, wT, sizeof wT);
        memcpy(dH, wH, sizeof wH);
    }
}

static double smoothstep(double x) { return x <= 0 ? 0 : x >= 1 ? 1 : x * x * (3 - 2 * x); }

/* A limb's raw correction at each frame where its pairs are deeper than
 * allowed (own[f] = 1): raw[F][6], the end target's move then the hint's.
 * Arms go out one side per run: a frame pushed against its run's mean way
 * out is searched again from that mean. Returns whether any frame has one. */
static int raw_corrections(const kire_motion *m, const kire_collision_body *b, const float *wp, const float *wr,
                           const double *depth, int l, const kire_penetration_opts *o, int ease, const double *orig, double *raw,
                           unsigned char *own)
{
    const int F = m->n_frames;
    int any = 0;
    for (int f = 0; f < F; f++) {
        const double *d = depth + (size_t)f * N_PAIRS;
        int deep = 0;
        if (l < 2) {
            for (int p = l * 14; p < l * 14 + 14; p++) deep |= d[p] > o->allow_m;
            if (deep)
                arm_correction(b, m, wp, wr, l, f, o, f > 0 && own[f - 1] ? &raw[(f - 1) * 6] : NULL, &orig[(size_t)f * 4],
                               ease ? orig[(size_t)f * 4 + 3] : INFINITY, &raw[f * 6], &raw[f * 6 + 3]);
        } else if (d[28 + (l - 2)] > FLOOR_ALLOW_M) {
            deep = 1;
            raw[f * 6 + 1] = raw[f * 6 + 4] = d[28 + (l - 2)]; /* lift the ankle and the knee's hint onto the floor */
        }
        own[f] = (unsigned char)deep;
        any |= deep;
    }
    for (int a = 0; l < 2 && a < F;) {
        if (!own[a]) {
            a++;
            continue;
        }
        int e = a;
        double mean[6] = {0};
        for (; e < F && own[e]; e++)
            for (int k = 0; k < 6; k++) mean[k] += raw[(size_t)e * 6 + k];
        for (int k = 0; k < 6; k++) mean[k] /= e - a;
        for (int f = a; f < e; f++)
            if (dot3(&raw[(size_t)f * 6], mean) < 0)
                arm_correction(b, m, wp, wr, l, f, o, mean, &orig[(size_t)f * 4], ease ? orig[(size_t)f * 4 + 3] : INFINITY,
                               &raw[f * 6], &raw[f * 6 + 3]);
        a = e;
    }
    return any;
}

/* Easing: each frame within n_e of a corrected frame g takes g's correction
 * times smoothstep(1 - |f - g| / (n_e + 1)), the largest such; a frame with
 * its own correction keeps it. w[F], src[F] out; best[F] work (zeroed). */
static void ease_weights(const double *raw, const unsigned char *own, int F, int n_e, float *w, int *src, double *best)
{
    for (int g = 0; g < F; g++) {
        if (!own[g]) continue;
        double mag = sqrt(dot3(&raw[(size_t)g * 6], &raw[(size_t)g * 6])) + 1e-12;
        for (int f = g - n_e < 0 ? 0 : g - n_e; f <= g + n_e && f < F; f++) {
            double wt = f == g ? 1 : smoothstep(1.0 - fabs((double)(f - g)) / (n_e + 1));
            if (own[f] && f != g) continue;
            if (wt * mag > best[f]) {
                best[f] = wt * mag;
                w[f] = (float)wt;
                src[f] = g;
            }
        }
    }
}

/* The eased passes' corrections as one smooth field over the clip: each of
 * raw's six signals (in place) fitted to its value on the frames with their
 * own correction and to none elsewhere, as the fit smooths a track
 * (kire_smooth_solve, cutoff hz at fps), so a push eases in and out, and
 * one the other way (an arm swinging through the body) turns over
 * smoothly, with no step in its speed. A frame the field leaves short of
 * FIELD_REACH of its own correction weighs FIELD_GAIN times more and the
 * field is fitted again, up to FIELD_FITS times. w[f] = 1 and src[f] = f
 * where the field moves the wrist target at all. */
static kire_status correction_field(double *raw, const unsigned char *own, int F, double hz, double fps, int reach, float *w,
                                    int *src, kire_error *err)
{
    double *y = malloc((size_t)F * 14 * sizeof(double));
    if (!y) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    double *wt = y + F, *lambda = y + 2 * (size_t)F, *x = y + 3 * (size_t)F, *work = y + 4 * (size_t)F, *field = y + 8 * (size_t)F;
    for (int f = 0; f < F; f++) wt[f] = 1, lambda[f] = kire_smooth_lambda(hz, fps);
    for (int fit = 0, short_of = 1; fit < FIELD_FITS && short_of; fit++) {
        for (int k = 0; k < 6; k++) {
            for (int f = 0; f < F; f++) y[f] = own[f] ? raw[(size_t)f * 6 + k] : 0;
            kire_smooth_solve(y, wt, lambda, F, x, work);
            for (int f = 0; f < F; f++) field[(size_t)f * 6 + k] = x[f];
        }
        short_of = 0;
        for (int f = 0; f < F; f++) {
            const double *r = &raw[(size_t)f * 6], *c = &field[(size_t)f * 6];
            if (own[f] && dot3(c, r) < FIELD_REACH * dot3(r, r)) wt[f] *= FIELD_GAIN, short_of = 1;
        }
    }
    memcpy(raw, field, (size_t)F * 6 * sizeof(double));
    for (int f = 0, last = -F; f < F; f++) { /* the distance to the nearest frame with its own correction, in wt */
        if (own[f]) last = f;
        wt[f] = f - last;
    }
    for (int f = F - 1, next = 2 * F; f >= 0; f--) {
        if (own[f]) next = f;
        wt[f] = fmin(wt[f], next - f);
    }
    for (int f = 0; f < F; f++) { /* whole within reach frames of one, nothing from twice that on */
        w[f] = (float)smoothstep(1 - (wt[f] - reach) / (reach + 1.0)), src[f] = f;
    }
    free(y);
    return KIRE_OK;
}

/* One limb: raw corrections, as one smooth field (eased passes) or on their
 * own frames (the last), applied by two-bone IK keeping the end's world
 * orientation. */
static kire_status resolve_limb(kire_motion *m, const kire_collision_body *b, const float *wp, const float *wr, const double *depth,
                                int l, const kire_penetration_opts *o, int ease, const double *orig, unsigned char *changed,
                                kire_error *err)
{
    const int F = m->n_frames, J = m->skel.n_joints;
    const kire_limb *L = &b->limb[l];
    kire_status st = KIRE_OK;
    double *raw = calloc((size_t)F * 6, sizeof(double)), *best = calloc((size_t)F, sizeof(double));
    int *src = malloc((size_t)F * sizeof(int));
    float *w = calloc((size_t)F, sizeof(float));
    unsigned char *own = calloc((size_t)F, 1);
    if (!raw || !best || !src || !w || !own) {
        free(raw), free(best), free(src), free(w), free(own);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    if (raw_corrections(m, b, wp, wr, depth, l, o, ease, orig, raw, own)) {
        if (!ease) ease_weights(raw, own, F, 0, w, src, best); /* the last pass: what is still in, out on its own frames */
        else if ((st = correction_field(raw, own, F, FIELD_EASE_HZ_S / fmax(o->ease_s, 1e-3), 1 / m->frame_time,
                                        (int)fmax(1, lround(o->ease_s / m->frame_time)), w, src, err)))
            goto done;
    }
    for (int f = 0; f < F; f++) {
        if (w[f] <= 0) continue;
        const double *c = &raw[(size_t)src[f] * 6];
        double T[3], H[3];
        for (int k = 0; k < 3; k++) {
            T[k] = wp[((size_t)f * J + L->end) * 3 + k] + w[f] * c[k];
            H[k] = wp[((size_t)f * J + L->mid) * 3 + k] + w[f] * c[3 + k];
        }
        float *r = &m->local_rot[(size_t)f * J * 4];
        kire_motion_two_bone_ik(m, wr, wp, L->root, L->mid, L->end, f, r + L->root * 4, r + L->mid * 4, r + L->end * 4,
                                &wr[((size_t)f * J + L->end) * 4], T, H);
        changed[f] = 1;
    }
done:
    free(raw), free(best), free(src), free(w), free(own);
    return st;
}

/* Where each wrist starts (orig[side][F][0..2]) and how far the eased passes
 * may move it (orig[..][3]): three times the deepest it is within the easing
 * time either side, and 5 cm. */
static void wrist_budgets(const kire_motion *m, const kire_collision_body *b, const float *wp, const double *depth,
                          const kire_penetration_opts *o, double *orig)
{
    const int F = m->n_frames;
    int n_e = (int)lround(o->ease_s / m->frame_time);
    for (int side = 0; side < 2; side++)
        for (int f = 0; f < F && b->limb[side].end >= 0; f++) {
            double *q = &orig[((size_t)side * F + f) * 4], dmax = 0;
            joint_at(wp, m->skel.n_joints, f, b->limb[side].end, q);
            for (int g = f - n_e < 0 ? 0 : f - n_e; g <= f + n_e && g < F; g++)
                for (int p = side * 14; p < side * 14 + 14; p++) dmax = fmax(dmax, depth[(size_t)g * N_PAIRS + p]);
            q[3] = 3 * dmax + 0.05;
        }
}

/* One pass over the limbs, feet first: a leg lifted moves its thigh, which
 * the hands are then kept out of (forward kinematics and depths redone
 * between). wp, wr, depth are m's on entry. */
static kire_status one_pass(kire_motion *m, const kire_collision_body *b, float *wp, float *wr, double *depth,
                            const kire_penetration_opts *o, int ease, const double *orig, unsigned char *changed, kire_error *err)
{
    kire_status st = KIRE_OK;
    for (int l = 2; !st && l < KIRE_LIMB_COUNT; l++)
        if (b->limb[l].root >= 0) st = resolve_limb(m, b, wp, wr, depth, l, o, ease, orig, changed, err);
    if (st) return st;
    kire_motion_fk(m, wp, wr);
    depths(m, b, wp, wr, depth);
    for (int l = 0; !st && l < 2; l++)
        if (b->limb[l].root >= 0) st = resolve_limb(m, b, wp, wr, depth, l, o, ease, &orig[(size_t)l * m->n_frames * 4], changed, err);
    return st;
}

kire_status kire_penetration_resolve(kire_motion *m, const kire_collision_body *b, const kire_penetration_opts *opts,
                                     kire_penetration_report *rep, kire_error *err)
{
    kire_penetration_opts o;
    if (opts) o = *opts;
    else kire_penetration_opts_default(&o);
    kire_penetration_report r;
    memset(&r, 0, sizeof r);
    const int F = m->n_frames;
    r.frames = F;
    float *wp = NULL, *wr = NULL;
    double *depth = malloc((size_t)(F > 0 ? F : 1) * N_PAIRS * sizeof(double));
    double *orig = malloc((size_t)(F > 0 ? F : 1) * 8 * sizeof(double)); /* per arm and frame: wrist (3), cap */
    unsigned char *changed = calloc((size_t)(F > 0 ? F : 1), 1);
    kire_status st = !depth || !changed || !orig ? kire_error_set(err, KIRE_ERR_NOMEM, "out of memory") : fk_alloc(m, &wp, &wr, err);
    /* Passes until nothing is in: a correction eased into a neighbouring frame may meet another
     * part there. The eased passes keep each wrist within three times its depth and 5 cm of where
     * it began (smooth, never far); the last pass corrects only the frames still in, on their own
     * frames, each by at most twice what is left of its depth and 2 cm. */
    enum { PASSES = 5 };
    for (int pass = 0; !st && pass < PASSES; pass++) {
        if (pass > 0) kire_motion_fk(m, wp, wr);
        depths(m, b, wp, wr, depth);
        int in = 0;
        if (pass == 0) {
            st = stretches(depth, F, &o, 0, &r.before, &r.n_before, &r.frames_in_before, &r.max_depth_before_m, err);
            wrist_budgets(m, b, wp, depth, &o, orig);
            in = r.frames_in_before;
        } else {
            kire_penetration *tmp = NULL;
            int nt;
            double mx;
            st = stretches(depth, F, &o, 1, &tmp, &nt, &in, &mx, err);
            free(tmp);
        }
        if (!st && in > 0) st = one_pass(m, b, wp, wr, depth, &o, pass < PASSES - 1, orig, changed, err);
        if (in == 0) break;
    }
    if (!st) {
        kire_motion_fk(m, wp, wr);
        depths(m, b, wp, wr, depth);
        st = stretches(depth, F, &o, 1, &r.after, &r.n_after, &r.frames_in_after, &r.max_depth_after_m, err);
    }
    for (int f = 0; f < F; f++) r.frames_changed += changed[f];
    free(wp);
    free(wr);
    free(depth);
    free(orig);
    free(changed);
    if (st) kire_penetration_report_free(&r);
    if (rep) *rep = r;
    else kire_penetration_report_free(&r);
    return st;
}
