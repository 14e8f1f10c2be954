/*
 * retarget.c — any humanoid BVH onto Kire's skeleton, by positions: the
 * source's joints (found by name: Kire, Mixamo, CMU, Daz, Bandai Namco,
 * Unreal, MMD conventions) give BlazePose's 33 points per frame — hips,
 * shoulders, elbows, wrists, knees, ankles directly; head, hands and feet
 * from the source joints' own rotations, calibrated once per clip — and
 * the per-frame solver (frame.c) poses a Kire skeleton with the source's
 * proportions on them. Used to render mocap with exact ground truth.
 */
#include "fit_internal.h"
#include "kire/blocks.h"

#include <stdlib.h>
#include <string.h>
#include <strings.h>

static int find_name(const kire_skeleton *s, const char *a, const char *b)
{
    for (int j = 0; j < s->n_joints; j++) {
        const char *n = s->name[j], *c = strrchr(n, ':');
        if (c) n = c + 1;
        if (!strcasecmp(n, a) || (b && !strcasecmp(n, b))) return j;
    }
    return -1;
}

static int first_child(const kire_skeleton *s, int j)
{
    for (int c = j + 1; c < s->n_joints; c++)
        if (s->parent[c] == j) return c;
    return -1;
}

typedef struct src_map {
    kire_limb limb[KIRE_LIMB_COUNT]; /* left hand, right hand, left foot, right foot */
    int head, neck, toe[2];
} src_map;

typedef struct src_frames {
    const kire_motion *m;
    float *wp, *wr, *ep;             /* FK of the source */
    double yaw_c, yaw_s;             /* rotation about Y applied to the source (faces +Z at frame 0) */
} src_frames;

static v3 sp(const src_frames *s, int f, int j)
{
    const float *p = &s->wp[((size_t)f * s->m->skel.n_joints + j) * 3];
    return V(s->yaw_c * p[0] + s->yaw_s * p[2], p[1], -s->yaw_s * p[0] + s->yaw_c * p[2]);
}
static v3 sr(const src_frames *s, int f, int j, v3 local) /* a joint-local direction in the (turned) world */
{
    float v[3] = {(float)local.x, (float)local.y, (float)local.z}, o[3];
    kire_quat_rotate(&s->wr[((size_t)f * s->m->skel.n_joints + j) * 4], v, o);
    return V(s->yaw_c * o[0] + s->yaw_s * o[2], o[1], -s->yaw_s * o[0] + s->yaw_c * o[2]);
}
static v3 sr_inv(const src_frames *s, int f, int j, v3 world) /* world direction into joint-local */
{
    v3 w = V(s->yaw_c * world.x - s->yaw_s * world.z, world.y, s->yaw_s * world.x + s->yaw_c * world.z);
    float q[4], v[3] = {(float)w.x, (float)w.y, (float)w.z}, o[3];
    kire_quat_conj(&s->wr[((size_t)f * s->m->skel.n_joints + j) * 4], q);
    kire_quat_rotate(q, v, o);
    return V(o[0], o[1], o[2]);
}

/* Toe tip of a foot: the toe joint's End Site (or child), else ahead of the toe joint. */
static v3 toe_tip(const src_frames *s, const src_map *mp, int f, int side)
{
    int foot = mp->limb[2 + side].end, toe = mp->toe[side];
    const kire_skeleton *k = &s->m->skel;
    if (toe < 0) return add(sp(s, f, foot), mul(sr(s, f, foot, V(0, 0, 0.15)), 1));
    if (k->has_end[toe]) {
        const float *e = &s->ep[((size_t)f * k->n_joints + toe) * 3];
        v3 tip = V(s->yaw_c * e[0] + s->yaw_s * e[2], e[1], -s->yaw_s * e[0] + s->yaw_c * e[2]);
        if (len(sub(tip, sp(s, f, toe))) > 0.01) return tip;
    }
    int c = first_child(k, toe);
    if (c >= 0) return sp(s, f, c);
    return add(sp(s, f, toe), mul(sub(sp(s, f, toe), sp(s, f, foot)), 0.35));
}

static v3 chest_forward(const src_frames *s, const src_map *mp, int f)
{
    v3 lat = sub(sp(s, f, mp->limb[0].root), sp(s, f, mp->limb[1].root));
    v3 up = sub(mid(sp(s, f, mp->limb[0].root), sp(s, f, mp->limb[1].root)),
                mid(sp(s, f, mp->limb[2].root), sp(s, f, mp->limb[3].root)));
    return unit(cross(lat, up));
}

/* Joint-local axes calibrated over the clip: head forward and left, each hand's palm lateral. */
typedef struct calib {
    v3 head_fwd, head_left, head_up, palm[2];
} calib;

static void calibrate(const src_frames *s, const src_map *mp, calib *c)
{
    v3 hf = V(0, 0, 0), hl = V(0, 0, 0), hu = V(0, 0, 0), pl[2] = {{0, 0, 0}, {0, 0, 0}};
    for (int f = 0; f < s->m->n_frames; f++) {
        v3 fwd = chest_forward(s, mp, f), lat = unit(sub(sp(s, f, mp->limb[0].root), sp(s, f, mp->limb[1].root)));
        hf = add(hf, sr_inv(s, f, mp->head, fwd));
        hl = add(hl, sr_inv(s, f, mp->head, lat));
        hu = add(hu, sr_inv(s, f, mp->head, unit(cross(fwd, lat))));
        for (int side = 0; side < 2; side++) {
            const kire_limb *l = &mp->limb[side];
            v3 up = sub(sp(s, f, l->mid), sp(s, f, l->root)), fo = sub(sp(s, f, l->end), sp(s, f, l->mid));
            v3 n = cross(up, fo);
            double w = len(n) / fmax(len(up) * len(fo), 1e-9); /* only bent elbows define the plane */
            if (w < 0.3) continue;
            pl[side] = add(pl[side], mul(sr_inv(s, f, l->end, unit(cross(unit(n), unit(fo)))), w));
        }
    }
    c->head_fwd = unit(hf);
    c->head_left = unit(hl);
    c->head_up = unit(hu);
    for (int side = 0; side < 2; side++) c->palm[side] = len(pl[side]) > 0 ? unit(pl[side]) : V(0, 0, 1);
}

/* BlazePose's 33 points of source frame f (world, m). */
static void targets(const src_frames *s, const src_map *mp, const calib *cb, int f, v3 *T)
{
    for (int k = 0; k < KIRE_POSE_N; k++) T[k] = V(0, 0, 0);
    static const int arm_bp[2][6] = {{KIRE_LM_LEFT_SHOULDER, KIRE_LM_LEFT_ELBOW, KIRE_LM_LEFT_WRIST, KIRE_LM_LEFT_INDEX, KIRE_LM_LEFT_PINKY, KIRE_LM_LEFT_THUMB},
                                     {KIRE_LM_RIGHT_SHOULDER, KIRE_LM_RIGHT_ELBOW, KIRE_LM_RIGHT_WRIST, KIRE_LM_RIGHT_INDEX, KIRE_LM_RIGHT_PINKY, KIRE_LM_RIGHT_THUMB}};
    static const int leg_bp[2][5] = {{KIRE_LM_LEFT_HIP, KIRE_LM_LEFT_KNEE, KIRE_LM_LEFT_ANKLE, KIRE_LM_LEFT_HEEL, KIRE_LM_LEFT_FOOT_INDEX}, {KIRE_LM_RIGHT_HIP, KIRE_LM_RIGHT_KNEE, KIRE_LM_RIGHT_ANKLE, KIRE_LM_RIGHT_HEEL, KIRE_LM_RIGHT_FOOT_INDEX}};
    for (int side = 0; side < 2; side++) {
        const kire_limb *a = &mp->limb[side], *l = &mp->limb[2 + side];
        v3 sh = sp(s, f, a->root), el = sp(s, f, a->mid), wr = sp(s, f, a->end);
        v3 dir = unit(sub(wr, el)), lat = sr(s, f, a->end, cb->palm[side]);
        v3 knuckle = add(wr, mul(dir, 0.08));
        T[arm_bp[side][0]] = sh, T[arm_bp[side][1]] = el, T[arm_bp[side][2]] = wr;
        T[arm_bp[side][3]] = add(knuckle, mul(lat, 0.025));
        T[arm_bp[side][4]] = sub(knuckle, mul(lat, 0.025));
        T[arm_bp[side][5]] = add(wr, mul(lat, 0.03));
        v3 hip = sp(s, f, l->root), kn = sp(s, f, l->mid), an = sp(s, f, l->end), tip = toe_tip(s, mp, f, side);
        v3 fd = unit(sub(tip, an)), down = unit(sub(V(0, -1, 0), mul(fd, -fd.y)));
        T[leg_bp[side][0]] = hip, T[leg_bp[side][1]] = kn, T[leg_bp[side][2]] = an;
        T[leg_bp[side][3]] = add(an, add(mul(down, 0.05), mul(fd, -0.03)));
        T[leg_bp[side][4]] = tip;
    }
    v3 head = sp(s, f, mp->head);
    v3 up = sr(s, f, mp->head, cb->head_up), fwd = sr(s, f, mp->head, cb->head_fwd), left = sr(s, f, mp->head, cb->head_left);
    v3 hc = add(head, mul(up, 0.08));
    T[KIRE_LM_LEFT_EAR] = add(hc, mul(left, 0.075));
    T[KIRE_LM_RIGHT_EAR] = sub(hc, mul(left, 0.075));
    T[KIRE_LM_NOSE] = add(hc, mul(fwd, 0.1));
}

kire_status kire_fit_retarget(const kire_motion *src, kire_motion *out, kire_error *err)
{
    memset(out, 0, sizeof *out);
    const kire_skeleton *k = &src->skel;
    src_map mp;
    int found = 0;
    kire_status st = kire_limbs_find(k, NULL, mp.limb, &found, err);
    if (st) return st;
    mp.head = find_name(k, "Head", "頭"); /* MMD's names as well: Kire writes them (kire emphasize IN.vmd -o OUT.bvh) */
    mp.neck = find_name(k, "Neck", "Neck1");
    if (mp.neck < 0) mp.neck = find_name(k, "首", NULL);
    if (found < 4 || mp.head < 0)
        return kire_error_set(err, KIRE_ERR_UNSUPPORTED,
                              "this skeleton has no arms, legs and head Kire can name (Kire, Mixamo, CMU, Daz, Bandai Namco, "
                              "Unreal or MMD names are needed)");
    for (int side = 0; side < 2; side++) mp.toe[side] = first_child(k, mp.limb[2 + side].end);
    const int J = k->n_joints, F = src->n_frames;
    src_frames s = {src, malloc((size_t)F * J * 3 * sizeof(float)), malloc((size_t)F * J * 4 * sizeof(float)),
                    malloc((size_t)F * J * 3 * sizeof(float)), 1, 0};
    m3 *W = malloc(KIRE_J_COUNT * sizeof *W);
    kire_skeleton sk;
    memset(&sk, 0, sizeof sk);
    if (!s.wp || !s.wr || !s.ep || !W) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory retargeting %d frames", F);
        goto done;
    }
    kire_motion_fk(src, s.wp, s.wr);
    kire_motion_fk_ends(src, s.wp, s.wr, s.ep);
    /* Turn the source about Y so that it faces +Z (the camera) at frame 0. */
    v3 fwd = chest_forward(&s, &mp, 0);
    double yaw = atan2(fwd.x, fwd.z);
    s.yaw_c = cos(yaw), s.yaw_s = -sin(yaw);
    calib cb;
    calibrate(&s, &mp, &cb);
    /* Proportions from frame 0 (the source's bones are rigid). */
    v3 T[KIRE_POSE_N], P[KIRE_J_COUNT];
    targets(&s, &mp, &cb, 0, T);
    kire_body b;
    b.hip_half = 0.5 * len(sub(T[KIRE_LM_LEFT_HIP], T[KIRE_LM_RIGHT_HIP]));
    b.shoulder_half = 0.5 * len(sub(T[KIRE_LM_LEFT_SHOULDER], T[KIRE_LM_RIGHT_SHOULDER]));
    b.torso = len(sub(mid(T[KIRE_LM_LEFT_SHOULDER], T[KIRE_LM_RIGHT_SHOULDER]), mid(T[KIRE_LM_LEFT_HIP], T[KIRE_LM_RIGHT_HIP])));
    b.neck_head = len(sub(mid(T[KIRE_LM_LEFT_EAR], T[KIRE_LM_RIGHT_EAR]), mid(T[KIRE_LM_LEFT_SHOULDER], T[KIRE_LM_RIGHT_SHOULDER])));
    b.upper_arm = 0.5 * (len(sub(T[KIRE_LM_LEFT_ELBOW], T[KIRE_LM_LEFT_SHOULDER])) + len(sub(T[KIRE_LM_RIGHT_ELBOW], T[KIRE_LM_RIGHT_SHOULDER])));
    b.forearm = 0.5 * (len(sub(T[KIRE_LM_LEFT_WRIST], T[KIRE_LM_LEFT_ELBOW])) + len(sub(T[KIRE_LM_RIGHT_WRIST], T[KIRE_LM_RIGHT_ELBOW])));
    b.hand = 0.08;
    b.thigh = 0.5 * (len(sub(T[KIRE_LM_LEFT_KNEE], T[KIRE_LM_LEFT_HIP])) + len(sub(T[KIRE_LM_RIGHT_KNEE], T[KIRE_LM_RIGHT_HIP])));
    b.shin = 0.5 * (len(sub(T[KIRE_LM_LEFT_ANKLE], T[KIRE_LM_LEFT_KNEE])) + len(sub(T[KIRE_LM_RIGHT_ANKLE], T[KIRE_LM_RIGHT_KNEE])));
    b.foot = 0.5 * (len(sub(T[KIRE_LM_LEFT_FOOT_INDEX], T[KIRE_LM_LEFT_ANKLE])) + len(sub(T[KIRE_LM_RIGHT_FOOT_INDEX], T[KIRE_LM_RIGHT_ANKLE])));
    b.ankle_height = 0.07;
    if ((st = kire_skeleton_make(&b, &sk, err))) goto done;
    if ((st = kire_motion_alloc(out, &sk, F, src->frame_time, err))) goto done;
    kire_frame_solver fs;
    memset(&fs, 0, sizeof fs);
    fs.ik = 1;
    for (int f = 0; f < F; f++) {
        targets(&s, &mp, &cb, f, T);
        kire_fit_solve_frame(T, &sk, &fs, W, P);
        kire_fit_store_frame(out, f, W, P[KIRE_J_HIPS]);
    }
done:
    free(s.wp), free(s.wr), free(s.ep), free(W);
    kire_skeleton_free(&sk);
    if (st) kire_motion_free(out);
    return st;
}
