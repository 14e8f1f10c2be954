/*
 * export.c — Kire's motion on an MMD model's standard bones (kire/mmd.h).
 *
 * Work is in Kire's axes (right-handed, facing +Z) with the model's rest
 * positions mirrored into them ((x, y, z) -> (x, y, -z)) and in model units;
 * keys are mirrored back into MMD's axes when written: position (x, y, -z),
 * rotation (w, x, y, z) -> file (-x, -y, z, w).
 *
 * Rotations: Kire's rest pose has every joint's world rotation the
 * identity (a T-pose), MMD's is axis-aligned with its bones wherever they
 * point (an A-pose). A model bone's world rotation at frame f is Kire's
 * joint's, G = W(f) C, where C turns the model's rest bone direction onto
 * Kire's rest bone direction (the shortest arc; the identity for the trunk,
 * upright in both). Its key is the local rotation G_parent^-1 G. Bones
 * Kire does not key (twists, fingers, 腰, グルーブ …) stay at rest.
 *
 * Travel and feet: センター moves by Kire's hips, 足ＩＫ goes to Kire's
 * ankle, each relative to its rest and divided by the scale (metres per
 * unit; by default Kire's leg length over the model's), and turns with the
 * foot, so the model's own leg IK puts the feet where Kire planted them.
 */
#include "kire/landmarks.h"
#include "kire/motion.h"
#include "kire/mmd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void kire_mmd_export_opts_default(kire_mmd_export_opts *o)
{
    memset(o, 0, sizeof *o);
}

/* Model bones Kire keys by rotation: the Kire joint, and the rest direction
 * pairs (Kire joints, model bones) the arc C is built from (-1 / NULL: none). */
typedef struct rot_map {
    const char *bone;
    int joint, from, to;
    const char *mfrom, *mto;
} rot_map;

static const rot_map ROT[] = {
    {"下半身", KIRE_J_HIPS, -1, -1, NULL, NULL},
    {"上半身", KIRE_J_SPINE, KIRE_J_SPINE, KIRE_J_CHEST, "上半身", "上半身2"},
    {"上半身2", KIRE_J_CHEST, KIRE_J_CHEST, KIRE_J_NECK, "上半身2", "首"},
    {"首", KIRE_J_NECK, KIRE_J_NECK, KIRE_J_HEAD, "首", "頭"},
    {"頭", KIRE_J_HEAD, -1, -1, NULL, NULL},
    {"左肩", KIRE_J_LSHOULDER, KIRE_J_LSHOULDER, KIRE_J_LARM, "左肩", "左腕"},
    {"左腕", KIRE_J_LARM, KIRE_J_LARM, KIRE_J_LFOREARM, "左腕", "左ひじ"},
    {"左ひじ", KIRE_J_LFOREARM, KIRE_J_LFOREARM, KIRE_J_LHAND, "左ひじ", "左手首"},
    {"左手首", KIRE_J_LHAND, KIRE_J_LFOREARM, KIRE_J_LHAND, "左ひじ", "左手首"},
    {"右肩", KIRE_J_RSHOULDER, KIRE_J_RSHOULDER, KIRE_J_RARM, "右肩", "右腕"},
    {"右腕", KIRE_J_RARM, KIRE_J_RARM, KIRE_J_RFOREARM, "右腕", "右ひじ"},
    {"右ひじ", KIRE_J_RFOREARM, KIRE_J_RFOREARM, KIRE_J_RHAND, "右ひじ", "右手首"},
    {"右手首", KIRE_J_RHAND, KIRE_J_RFOREARM, KIRE_J_RHAND, "右ひじ", "右手首"},
    {"左足", KIRE_J_LUPLEG, KIRE_J_LUPLEG, KIRE_J_LLEG, "左足", "左ひざ"},
    {"左ひざ", KIRE_J_LLEG, KIRE_J_LLEG, KIRE_J_LFOOT, "左ひざ", "左足首"},
    {"左足首", KIRE_J_LFOOT, KIRE_J_LFOOT, KIRE_J_LTOE, "左足首", "左つま先"},
    {"右足", KIRE_J_RUPLEG, KIRE_J_RUPLEG, KIRE_J_RLEG, "右足", "右ひざ"},
    {"右ひざ", KIRE_J_RLEG, KIRE_J_RLEG, KIRE_J_RFOOT, "右ひざ", "右足首"},
    {"右足首", KIRE_J_RFOOT, KIRE_J_RFOOT, KIRE_J_RTOE, "右足首", "右つま先"},
};
enum { N_ROT = sizeof ROT / sizeof ROT[0] };

static const char *const LEG_IK[2] = {"左足ＩＫ", "右足ＩＫ"};
static const char *const ANKLE[2] = {"左足首", "右足首"};
static const int ANKLE_J[2] = {KIRE_J_LFOOT, KIRE_J_RFOOT};

/* The model in Kire's axes, and what each bone gets. */
typedef struct plan {
    const kire_mmd_model *model;
    int nb;
    float (*rest)[3];      /* [nb] rest positions, Kire axes, units */
    int *joint;            /* [nb] Kire joint keyed by rotation, or -1 */
    float (*arc)[4];       /* [nb] C */
    int center, leg_ik[2], ankle[2], hip[2];
    double leg_len[2];     /* units, hip to knee to ankle */
    double scale;          /* metres per unit */
} plan;

static void v_sub(const float *a, const float *b, double o[3])
{
    for (int c = 0; c < 3; c++) o[c] = (double)a[c] - b[c];
}

static double v_len(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* Shortest rotation taking direction a onto direction b. */
static void arc_quat(const double a_in[3], const double b_in[3], float q[4])
{
    double a[3], b[3], la = v_len(a_in), lb = v_len(b_in);
    kire_quat_identity(q);
    if (la < 1e-9 || lb < 1e-9) return;
    for (int c = 0; c < 3; c++) a[c] = a_in[c] / la, b[c] = b_in[c] / lb;
    double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    double x[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    if (d < -0.999999) { /* opposite: any perpendicular axis */
        double p[3] = {fabs(a[0]) < 0.9 ? 1 : 0, fabs(a[0]) < 0.9 ? 0 : 1, 0};
        x[0] = a[1] * p[2] - a[2] * p[1], x[1] = a[2] * p[0] - a[0] * p[2], x[2] = a[0] * p[1] - a[1] * p[0];
        d = -1;
    }
    q[0] = (float)(1 + d), q[1] = (float)x[0], q[2] = (float)x[1], q[3] = (float)x[2];
    kire_quat_normalize(q);
}

static double leg_length(const float (*pos)[3], int hip, int knee, int ankle)
{
    double a[3], b[3];
    v_sub(pos[knee], pos[hip], a);
    v_sub(pos[ankle], pos[knee], b);
    return v_len(a) + v_len(b);
}

static kire_status make_plan(const kire_mmd_model *model, const float *kire_rest, const kire_mmd_export_opts *o, plan *p,
                             kire_error *err)
{
    memset(p, 0, sizeof *p);
    p->model = model;
    p->nb = model->n_bones;
    p->rest = malloc((size_t)p->nb * sizeof *p->rest);
    p->joint = malloc((size_t)p->nb * sizeof *p->joint);
    p->arc = malloc((size_t)p->nb * sizeof *p->arc);
    if (!p->rest || !p->joint || !p->arc) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    for (int b = 0; b < p->nb; b++) {
        p->rest[b][0] = model->bone[b].pos[0], p->rest[b][1] = model->bone[b].pos[1], p->rest[b][2] = -model->bone[b].pos[2];
        p->joint[b] = -1;
        kire_quat_identity(p->arc[b]);
    }
    const float (*kr)[3] = (const float (*)[3])kire_rest;
    int has_chest = kire_mmd_bone_find(model, "上半身2") >= 0;
    for (int i = 0; i < N_ROT; i++) {
        int b = kire_mmd_bone_find(model, ROT[i].bone);
        if (b < 0) continue;
        /* Without 上半身2 the arms hang from 上半身: it turns with Kire's chest, pointing at the neck. */
        int alone = !has_chest && ROT[i].joint == KIRE_J_SPINE;
        p->joint[b] = alone ? KIRE_J_CHEST : ROT[i].joint;
        if (ROT[i].from < 0) continue;
        int mf = kire_mmd_bone_find(model, ROT[i].mfrom), mt = kire_mmd_bone_find(model, alone ? "首" : ROT[i].mto);
        double dm[3] = {0, -0.5, 1}, dk[3]; /* a foot without a toe bone: forward and down */
        if (mf >= 0 && mt >= 0) v_sub(p->rest[mt], p->rest[mf], dm);
        v_sub(kr[alone ? KIRE_J_NECK : ROT[i].to], kr[alone ? KIRE_J_CHEST : ROT[i].from], dk);
        arc_quat(dm, dk, p->arc[b]);
    }
    p->center = kire_mmd_bone_find(model, "センター");
    static const char *const HIP[2] = {"左足", "右足"}, *const KNEE[2] = {"左ひざ", "右ひざ"};
    for (int s = 0; s < 2; s++) {
        p->leg_ik[s] = o->fk_legs ? -1 : kire_mmd_bone_find(model, LEG_IK[s]);
        p->ankle[s] = kire_mmd_bone_find(model, ANKLE[s]);
        p->hip[s] = kire_mmd_bone_find(model, HIP[s]);
        int kn = kire_mmd_bone_find(model, KNEE[s]);
        p->leg_len[s] = p->hip[s] >= 0 && kn >= 0 && p->ankle[s] >= 0 ? leg_length((const float (*)[3])p->rest, p->hip[s], kn, p->ankle[s]) : 0;
        if (kn < 0 || p->ankle[s] < 0) p->hip[s] = -1;
    }
    p->scale = o->scale;
    int hip = kire_mmd_bone_find(model, "左足"), knee = kire_mmd_bone_find(model, "左ひざ"), ank = p->ankle[0];
    if (!(p->scale > 0)) {
        double km = leg_length(kr, KIRE_J_LUPLEG, KIRE_J_LLEG, KIRE_J_LFOOT);
        double mu = hip >= 0 && knee >= 0 && ank >= 0 ? leg_length((const float (*)[3])p->rest, hip, knee, ank) : 0;
        p->scale = mu > 1e-6 ? km / mu : 0.08;
    }
    return KIRE_OK;
}

static void plan_free(plan *p)
{
    free(p->rest);
    free(p->joint);
    free(p->arc);
}

/* World rotation G[b] of every model bone at one frame (Kire axes); done[] marks them. */
static void world_rot(const plan *p, const float *W, int b, float (*G)[4], unsigned char *done)
{
    if (done[b]) return;
    int par = p->model->bone[b].parent;
    if (p->joint[b] >= 0) kire_quat_mul(&W[p->joint[b] * 4], p->arc[b], G[b]);
    else if (par >= 0) {
        world_rot(p, W, par, G, done);
        memcpy(G[b], G[par], sizeof G[b]);
    } else kire_quat_identity(G[b]);
    done[b] = 1;
}

/* World position P[b] (Kire axes, units) given rotations G and key offsets D (parent axes). */
static void world_pos(const plan *p, int b, float (*G)[4], const float (*D)[3], float (*P)[3], unsigned char *done)
{
    if (done[b]) return;
    int par = p->model->bone[b].parent;
    if (par < 0) {
        for (int c = 0; c < 3; c++) P[b][c] = p->rest[b][c] + D[b][c];
    } else {
        world_pos(p, par, G, D, P, done);
        float off[3], v[3];
        for (int c = 0; c < 3; c++) off[c] = p->rest[b][c] - p->rest[par][c] + D[b][c];
        kire_quat_rotate(G[par], off, v);
        for (int c = 0; c < 3; c++) P[b][c] = P[par][c] + v[c];
    }
    done[b] = 1;
}

static void add_key(kire_vmd *v, const kire_mmd_model *model, int b, uint32_t frame, const float pos[3], const float q[4])
{
    kire_vmd_bone_key *k = &v->bone_keys[v->n_bone_keys++];
    memset(k, 0, sizeof *k);
    snprintf(k->name, sizeof k->name, "%s", model->bone[b].name);
    k->frame = frame;
    k->pos[0] = pos[0], k->pos[1] = pos[1], k->pos[2] = -pos[2];
    k->rot[0] = -q[1], k->rot[1] = -q[2], k->rot[2] = q[3], k->rot[3] = q[0];
    memcpy(k->interp, kire_vmd_interp_linear, 64);
}

/* Local rotation of b: G_parent^-1 G_b. */
static void local_rot(const plan *p, float (*G)[4], int b, float q[4])
{
    int par = p->model->bone[b].parent;
    if (par < 0) {
        memcpy(q, G[b], 4 * sizeof(float));
        return;
    }
    float inv[4];
    kire_quat_conj(G[par], inv);
    kire_quat_mul(inv, G[b], q);
    kire_quat_normalize(q);
}

/* One frame's keys. wp, wr: Kire's world positions [J][3] and rotations [J][4]; kr: Kire's rest. */
static void frame_keys(const plan *p, const float *wp, const float *wr, const float *kr, uint32_t frame, kire_vmd *v,
                       float (*G)[4], float (*D)[3], float (*P)[3], unsigned char *done)
{
    const int nb = p->nb;
    memset(done, 0, (size_t)nb);
    for (int b = 0; b < nb; b++) world_rot(p, wr, b, G, done);
    memset(D, 0, (size_t)nb * sizeof *D);
    if (p->center >= 0) { /* the hips' travel, in センター's parent axes */
        float d[3], inv[4];
        for (int c = 0; c < 3; c++) d[c] = (float)((wp[KIRE_J_HIPS * 3 + c] - kr[KIRE_J_HIPS * 3 + c]) / p->scale);
        int par = p->model->bone[p->center].parent;
        if (par >= 0) {
            kire_quat_conj(G[par], inv);
            kire_quat_rotate(inv, d, D[p->center]);
        } else memcpy(D[p->center], d, sizeof d);
    }
    for (int b = 0; b < nb; b++) {
        if (p->joint[b] < 0 && b != p->center) continue;
        float q[4];
        local_rot(p, G, b, q);
        add_key(v, p->model, b, frame, D[b], q);
    }
    for (int s = 0; s < 2; s++) {
        int b = p->leg_ik[s], a = p->ankle[s];
        if (b < 0 || a < 0) continue;
        memset(done, 0, (size_t)nb);
        int par = p->model->bone[b].parent;
        float T[3], off[3] = {0, 0, 0}, q[4], inv[4];
        for (int c = 0; c < 3; c++)
            T[c] = (float)(p->rest[a][c] + (wp[ANKLE_J[s] * 3 + c] - kr[ANKLE_J[s] * 3 + c]) / p->scale);
        if (p->hip[s] >= 0) { /* within the model's reach (its legs need not be Kire's shape) */
            world_pos(p, p->hip[s], G, (const float (*)[3])D, P, done);
            double d[3];
            v_sub(T, P[p->hip[s]], d);
            double len = v_len(d), reach = 0.999 * p->leg_len[s];
            if (len > reach)
                for (int c = 0; c < 3; c++) T[c] = (float)(P[p->hip[s]][c] + d[c] * reach / len);
        }
        /* The key offset that puts 足ＩＫ at T: (G_par^-1 (T - P_par)) - rest offset. */
        if (par >= 0) {
            world_pos(p, par, G, (const float (*)[3])D, P, done);
            float d[3];
            for (int c = 0; c < 3; c++) d[c] = T[c] - P[par][c];
            kire_quat_conj(G[par], inv);
            kire_quat_rotate(inv, d, off);
            for (int c = 0; c < 3; c++) off[c] -= p->rest[b][c] - p->rest[par][c];
        } else {
            for (int c = 0; c < 3; c++) off[c] = T[c] - p->rest[b][c];
        }
        memcpy(G[b], G[a], sizeof G[b]); /* 足ＩＫ turns with the foot, carrying つま先ＩＫ to the toe */
        local_rot(p, G, b, q);
        add_key(v, p->model, b, frame, off, q);
    }
}

/* The model's name for the header, cut at a character to fit 20 Shift-JIS bytes. */
static void header_name(const char *name, kire_vmd *v)
{
    char buf[KIRE_MMD_NAME_MAX];
    size_t len = strlen(name);
    if (len >= sizeof buf) len = sizeof buf - 1;
    memcpy(buf, name, len);
    buf[len] = '\0';
    for (size_t n = len;; n--) {
        while (n > 0 && ((unsigned char)buf[n] & 0xC0) == 0x80) n--;
        buf[n] = '\0';
        unsigned char sj[20];
        size_t used;
        kire_error e;
        if (!kire_sjis_encode(buf, sj, sizeof sj, &used, &e) || n == 0) break;
    }
    snprintf(v->model_name, sizeof v->model_name, "%s", buf);
}

/* FK legs: a property key at frame 0 with every leg IK off (the others on). */
static kire_status ik_off_key(const kire_mmd_model *model, kire_vmd *v, kire_error *err)
{
    int n = 0;
    for (int b = 0; b < model->n_bones; b++) n += (model->bone[b].flags & 0x0020) != 0;
    v->property_keys = calloc(1, sizeof *v->property_keys);
    if (!v->property_keys) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    kire_vmd_property_key *k = &v->property_keys[0];
    v->n_property_keys = 1;
    k->visible = 1;
    k->ik = calloc(n ? (size_t)n : 1, sizeof *k->ik);
    if (!k->ik) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    for (int b = 0; b < model->n_bones; b++) {
        if (!(model->bone[b].flags & 0x0020)) continue;
        kire_vmd_ik_state *s = &k->ik[k->n_ik++];
        snprintf(s->name, sizeof s->name, "%s", model->bone[b].name);
        s->enabled = !(strstr(s->name, "足ＩＫ") || strstr(s->name, "つま先ＩＫ"));
    }
    return KIRE_OK;
}

static kire_status check_skeleton(const kire_motion *m, int *map, kire_error *err)
{
    for (int j = 0; j < KIRE_J_COUNT; j++) {
        map[j] = kire_skeleton_find(&m->skel, kire_joint_names[j]);
        if (map[j] < 0)
            return kire_error_set(err, KIRE_ERR_UNSUPPORTED,
                                  "VMD export needs Kire's skeleton (joint '%s' is missing): convert the motion with kire first",
                                  kire_joint_names[j]);
    }
    return KIRE_OK;
}

kire_status kire_mmd_from_motion(const kire_motion *m, const kire_mmd_model *model, const kire_mmd_export_opts *opts,
                                 kire_vmd *v, kire_mmd_export_info *info, kire_error *err)
{
    memset(v, 0, sizeof *v);
    kire_mmd_export_opts o;
    if (opts) o = *opts;
    else kire_mmd_export_opts_default(&o);
    int map[KIRE_J_COUNT];
    kire_status st = check_skeleton(m, map, err);
    if (st) return st;
    if (m->n_frames < 1) return kire_error_set(err, KIRE_ERR_ARG, "the motion has no frames");
    kire_mmd_model std_model;
    int own = !model;
    if (own && (st = kire_mmd_model_standard(&std_model, err))) return st;
    if (own) model = &std_model;
    kire_motion m30, rest;
    memset(&m30, 0, sizeof m30);
    memset(&rest, 0, sizeof rest);
    plan p;
    memset(&p, 0, sizeof p);
    const int J = m->skel.n_joints, nb = model->n_bones;
    float *wp = NULL, *wr = NULL, *rp = NULL, *kp = NULL, *kw = NULL, *kr = NULL, (*G)[4] = NULL, (*D)[3] = NULL, (*P)[3] = NULL;
    unsigned char *done = NULL;
    if (fabs(m->frame_time - 1.0 / 30) > 1e-5) st = kire_motion_resample(m, 30, &m30, err);
    else st = kire_motion_copy(&m30, m, err);
    if (!st) st = kire_motion_alloc(&rest, &m->skel, 1, 1.0 / 30, err);
    if (st) goto done;
    const int F = m30.n_frames;
    wp = malloc((size_t)F * J * 3 * sizeof(float)), wr = malloc((size_t)F * J * 4 * sizeof(float));
    rp = malloc((size_t)J * 3 * sizeof(float)), kp = malloc(KIRE_J_COUNT * 3 * sizeof(float));
    kw = malloc(KIRE_J_COUNT * 4 * sizeof(float)), kr = malloc(KIRE_J_COUNT * 3 * sizeof(float));
    G = malloc((size_t)nb * sizeof *G), D = malloc((size_t)nb * sizeof *D), P = malloc((size_t)nb * sizeof *P);
    done = malloc((size_t)nb + 1);
    v->bone_keys = malloc(((size_t)N_ROT + 3) * (size_t)F * sizeof *v->bone_keys);
    if (!wp || !wr || !rp || !kp || !kw || !kr || !G || !D || !P || !done || !v->bone_keys) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for %d frames of MMD keys", F);
        goto done;
    }
    kire_motion_fk(&m30, wp, wr);
    if (kire_motion_fk(&rest, rp, NULL)) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for the rest pose");
        goto done;
    }
    for (int j = 0; j < KIRE_J_COUNT; j++) memcpy(&kr[j * 3], &rp[map[j] * 3], 3 * sizeof(float));
    if ((st = make_plan(model, kr, &o, &p, err))) goto done;
    /* Kire's rest stands on the floor (Y = 0, as MMD's), hips over the origin: its toe
     * tips (the toe joints' End Sites) on the floor, so a planted foot's ankle is at its
     * rest height in both and 足ＩＫ stays at the model's own ankle height. */
    double lowest = INFINITY;
    static const int TOE[2] = {KIRE_J_LTOE, KIRE_J_RTOE};
    for (int s = 0; s < 2; s++) {
        int t = map[TOE[s]];
        lowest = fmin(lowest, kr[TOE[s] * 3 + 1]);
        if (m->skel.has_end[t]) lowest = fmin(lowest, kr[TOE[s] * 3 + 1] + m->skel.end_offset[t][1]);
    }
    float shift[3] = {-kr[KIRE_J_HIPS * 3], (float)-lowest, -kr[KIRE_J_HIPS * 3 + 2]};
    for (int j = 0; j < KIRE_J_COUNT; j++)
        for (int c = 0; c < 3; c++) kr[j * 3 + c] += shift[c];
    for (int f = 0; f < F; f++) {
        for (int j = 0; j < KIRE_J_COUNT; j++) {
            memcpy(&kp[j * 3], &wp[((size_t)f * J + map[j]) * 3], 3 * sizeof(float));
            memcpy(&kw[j * 4], &wr[((size_t)f * J + map[j]) * 4], 4 * sizeof(float));
        }
        frame_keys(&p, kp, kw, kr, (uint32_t)f, v, G, D, P, done);
    }
    header_name(model->name, v);
    v->n_sections = 6;
    if (o.fk_legs) st = ik_off_key(model, v, err);
    if (info) {
        info->scale = p.scale;
        info->n_frames = F;
        info->n_bones = F ? v->n_bone_keys / F : 0;
        info->leg_ik = !o.fk_legs && p.leg_ik[0] >= 0;
    }
done:
    free(wp);
    free(wr);
    free(rp);
    free(kp);
    free(kw);
    free(kr);
    free(G);
    free(D);
    free(P);
    free(done);
    plan_free(&p);
    kire_motion_free(&m30);
    kire_motion_free(&rest);
    if (own) kire_mmd_model_free(&std_model);
    if (st) kire_vmd_free(v);
    return st;
}
