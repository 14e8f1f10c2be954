/*
 * motion.c — a VMD on its model as a Kire motion, and back (kire/mmd.h):
 * so that Kire's emphasis, blocks and BVH writer work on MMD dances.
 *
 * Keys are evaluated at every frame with the file's own Bezier curves (one
 * per position axis and one for the rotation's slerp). Twist bones (名前に
 * 捩: 腕捩, 手捩) are folded into the bone below them, whose local rotation
 * becomes the product: a twist turns about the bone's own axis, so the pose
 * of everything below is the same, and the arm is a two-bone chain Kire's
 * emphasis can re-time. Going back, the twist takes its own key at the time
 * the re-timed limb shows and the bone below gets the rest of the product.
 */
#include "kire/mmd.h"
#include "mmd_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int is_twist(const kire_mmd_model *m, int b) { return strstr(m->bone[b].name, "捩") != NULL && m->bone[b].parent >= 0; }

/* The motion joint a model bone is (or, for a folded twist, -1). */
typedef struct bone_map {
    int *joint;            /* [n_bones] */
    int *bone;             /* [n_joints] */
    int n_joints;
} bone_map;

/* Joint order: parents first; a folded twist's children hang from its parent. */
static kire_status build_map(const kire_mmd_model *m, bone_map *bm, kire_error *err)
{
    const int nb = m->n_bones;
    bm->joint = malloc((size_t)nb * sizeof(int));
    bm->bone = malloc((size_t)nb * sizeof(int));
    if (!bm->joint || !bm->bone) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    for (int b = 0; b < nb; b++) bm->joint[b] = -2; /* not placed yet */
    bm->n_joints = 0;
    for (int placed = 1; placed;) {
        placed = 0;
        for (int b = 0; b < nb; b++) {
            if (bm->joint[b] != -2) continue;
            int p = m->bone[b].parent;
            if (p >= 0 && bm->joint[p] == -2) continue;
            if (is_twist(m, b)) bm->joint[b] = -1;
            else {
                bm->joint[b] = bm->n_joints;
                bm->bone[bm->n_joints++] = b;
            }
            placed = 1;
        }
    }
    return KIRE_OK;
}

/* The nearest ancestor that is a joint (twists skipped), or -1. */
static int joint_parent(const kire_mmd_model *m, const bone_map *bm, int b)
{
    int p = m->bone[b].parent;
    while (p >= 0 && bm->joint[p] < 0) p = m->bone[p].parent;
    return p;
}

/* MMD (w x y z) to Kire's axes, and back: (w, -x, -y, z) both ways. */
static void mirror_q(const float in[4], float out[4]) { out[0] = in[0], out[1] = -in[1], out[2] = -in[2], out[3] = in[3]; }

kire_status kire_mmd_to_motion(const kire_mmd_model *model, const kire_vmd *v, double scale, kire_motion *out,
                               kire_error *err)
{
    memset(out, 0, sizeof *out);
    if (!(scale > 0)) return kire_error_set(err, KIRE_ERR_ARG, "the MMD scale (metres per unit) must be positive");
    bone_map bm = {0};
    bone_keys k = {0};
    kire_skeleton s;
    memset(&s, 0, sizeof s);
    kire_status st = build_map(model, &bm, err);
    if (!st) st = kire_mmd_index_keys(model, v, &k, err);
    if (!st) st = kire_skeleton_alloc(&s, bm.n_joints, err);
    if (st) goto done;
    uint32_t last = 0;
    for (int i = 0; i < v->n_bone_keys; i++)
        if (kire_mmd_bone_find(model, v->bone_keys[i].name) >= 0 && v->bone_keys[i].frame > last) last = v->bone_keys[i].frame;
    if ((uint64_t)last * (uint64_t)bm.n_joints > (uint64_t)30 * 3600 * 200) {
        st = kire_error_set(err, KIRE_ERR_UNSUPPORTED, "the motion's last key is at frame %u (%.0f min) on %d bones: over an hour of "
                            "200 bones, more than Kire takes", last, last / 1800.0, bm.n_joints);
        goto done;
    }
    for (int j = 0; j < bm.n_joints; j++) {
        int b = bm.bone[j], p = joint_parent(model, &bm, b);
        snprintf(s.name[j], KIRE_NAME_MAX, "%s", model->bone[b].name);
        s.parent[j] = p >= 0 ? bm.joint[p] : -1;
        for (int c = 0; c < 3; c++) s.offset[j][c] = (float)((model->bone[b].pos[c] - (p >= 0 ? model->bone[p].pos[c] : 0)) * scale);
        s.offset[j][2] = -s.offset[j][2];
        s.n_channels[j] = 6;
        static const uint8_t ch[6] = {KIRE_CH_XPOS, KIRE_CH_YPOS, KIRE_CH_ZPOS, KIRE_CH_ZROT, KIRE_CH_XROT, KIRE_CH_YROT};
        memcpy(s.channel[j], ch, 6);
    }
    if ((st = kire_motion_alloc(out, &s, (int)last + 1, 1.0 / 30, err))) goto done;
    out->file_unit = scale;
    const int J = bm.n_joints;
    for (uint32_t f = 0; f <= last; f++)
        for (int j = 0; j < J; j++) {
            int b = bm.bone[j];
            float pos[3], rot[4], q[4];
            kire_mmd_eval_bone(v, &k, b, f, pos, rot);
            /* A folded twist's rotation comes first: parent -> twist -> this bone. */
            int tw = model->bone[b].parent;
            if (tw >= 0 && bm.joint[tw] == -1) {
                float pt[3], rt[4], prod[4];
                kire_mmd_eval_bone(v, &k, tw, f, pt, rt);
                kire_quat_mul(rt, rot, prod);
                memcpy(rot, prod, sizeof prod);
            }
            mirror_q(rot, q);
            float *lp = &out->local_pos[((size_t)f * J + j) * 3];
            lp[0] = s.offset[j][0] + (float)(pos[0] * scale);
            lp[1] = s.offset[j][1] + (float)(pos[1] * scale);
            lp[2] = s.offset[j][2] - (float)(pos[2] * scale);
            memcpy(&out->local_rot[((size_t)f * J + j) * 4], q, sizeof q);
        }
done:
    kire_skeleton_free(&s);
    kire_mmd_keys_free(&k);
    free(bm.joint);
    free(bm.bone);
    if (st) kire_motion_free(out);
    return st;
}

/* Morphs, camera, light, shadow and IK keys, the header: copied. */
kire_status kire_vmd_copy_sections(const kire_vmd *a, kire_vmd *b, kire_error *err)
{
    memcpy(b->magic, a->magic, sizeof b->magic);
    memcpy(b->model_name, a->model_name, sizeof b->model_name);
    memcpy(b->model_sjis, a->model_sjis, sizeof b->model_sjis);
    b->n_sections = a->n_sections;
    b->morph_keys = malloc(((size_t)a->n_morph_keys + 1) * sizeof *b->morph_keys);
    b->camera = malloc((size_t)a->n_camera * 61 + 1);
    b->light = malloc((size_t)a->n_light * 28 + 1);
    b->shadow = malloc((size_t)a->n_shadow * 9 + 1);
    b->property_keys = calloc((size_t)a->n_property_keys + 1, sizeof *b->property_keys);
    if (!b->morph_keys || !b->camera || !b->light || !b->shadow || !b->property_keys)
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    if (a->n_morph_keys) memcpy(b->morph_keys, a->morph_keys, (size_t)a->n_morph_keys * sizeof *b->morph_keys);
    b->n_morph_keys = a->n_morph_keys;
    if (a->n_camera) memcpy(b->camera, a->camera, (size_t)a->n_camera * 61);
    if (a->n_light) memcpy(b->light, a->light, (size_t)a->n_light * 28);
    if (a->n_shadow) memcpy(b->shadow, a->shadow, (size_t)a->n_shadow * 9);
    b->n_camera = a->n_camera, b->n_light = a->n_light, b->n_shadow = a->n_shadow;
    for (int i = 0; i < a->n_property_keys; i++) {
        kire_vmd_property_key *d = &b->property_keys[i];
        *d = a->property_keys[i];
        d->ik = malloc(((size_t)d->n_ik + 1) * sizeof *d->ik);
        if (!d->ik) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        if (d->n_ik) memcpy(d->ik, a->property_keys[i].ik, (size_t)d->n_ik * sizeof *d->ik);
        b->n_property_keys = i + 1;
    }
    return KIRE_OK;
}

kire_status kire_mmd_from_vmd_motion(const kire_mmd_model *model, const kire_vmd *like, const kire_motion *m, double scale,
                                     const float *twist_time, const unsigned char *changed, kire_vmd *out, kire_error *err)
{
    memset(out, 0, sizeof *out);
    bone_map bm = {0};
    bone_keys k = {0};
    kire_status st = build_map(model, &bm, err);
    if (!st) st = kire_mmd_index_keys(model, like, &k, err);
    if (st) goto done;
    if (m->skel.n_joints != bm.n_joints) {
        st = kire_error_set(err, KIRE_ERR_ARG, "the motion is not this model's (%d joints, the model folds to %d)",
                            m->skel.n_joints, bm.n_joints);
        goto done;
    }
    const int J = bm.n_joints, F = m->n_frames, nb = model->n_bones;
    /* Changed bones the input keys get every frame; unchanged ones keep their own keys and curves. */
    size_t n_keys = 0, foreign = 0;
    for (int b = 0; b < nb; b++) n_keys += !k.count[b] ? 0 : !changed || changed[b] ? (size_t)F : (size_t)k.count[b];
    for (int i = 0; i < like->n_bone_keys; i++) foreign += kire_mmd_bone_find(model, like->bone_keys[i].name) < 0;
    n_keys += foreign; /* keys of bones the model lacks go through as they are */
    out->bone_keys = calloc(n_keys + 1, sizeof *out->bone_keys);
    if (!out->bone_keys) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for %zu keys", n_keys);
        goto done;
    }
    for (int b = 0; b < nb; b++)
        if (k.count[b] && changed && !changed[b])
            for (int i = 0; i < k.count[b]; i++) out->bone_keys[out->n_bone_keys++] = like->bone_keys[k.idx[k.start[b] + i]];
    for (int i = 0; i < like->n_bone_keys && foreign; i++)
        if (kire_mmd_bone_find(model, like->bone_keys[i].name) < 0) out->bone_keys[out->n_bone_keys++] = like->bone_keys[i];
    for (int f = 0; f < F; f++)
        for (int b = 0; b < nb; b++) {
            if (!k.count[b] || (changed && !changed[b])) continue;
            kire_vmd_bone_key *key = &out->bone_keys[out->n_bone_keys++];
            snprintf(key->name, sizeof key->name, "%s", model->bone[b].name);
            const kire_vmd_bone_key *first = &like->bone_keys[k.idx[k.start[b]]];
            memcpy(key->sjis, first->sjis, sizeof key->sjis);
            key->frame = (uint32_t)f;
            memcpy(key->interp, kire_vmd_interp_linear, 64);
            float pos[3], rot[4];
            int j = bm.joint[b];
            if (j < 0) { /* a folded twist: its own key at the time its limb shows */
                double t = twist_time ? twist_time[(size_t)f * nb + b] : f;
                kire_mmd_eval_bone(like, &k, b, t, pos, rot);
            } else {
                const float *lp = &m->local_pos[((size_t)f * J + j) * 3], *lr = &m->local_rot[((size_t)f * J + j) * 4];
                pos[0] = (float)((lp[0] - m->skel.offset[j][0]) / scale);
                pos[1] = (float)((lp[1] - m->skel.offset[j][1]) / scale);
                pos[2] = (float)(-(lp[2] - m->skel.offset[j][2]) / scale);
                mirror_q(lr, rot);
                int tw = model->bone[b].parent;
                if (tw >= 0 && bm.joint[tw] == -1) { /* take the twist's share back out */
                    float pt[3], rt[4], inv[4], rest[4];
                    double t = twist_time ? twist_time[(size_t)f * nb + tw] : f;
                    kire_mmd_eval_bone(like, &k, tw, t, pt, rt);
                    kire_quat_conj(rt, inv);
                    kire_quat_mul(inv, rot, rest);
                    memcpy(rot, rest, sizeof rest);
                }
            }
            kire_quat_normalize(rot);
            memcpy(key->pos, pos, sizeof pos);
            key->rot[0] = rot[1], key->rot[1] = rot[2], key->rot[2] = rot[3], key->rot[3] = rot[0];
        }
    if (!st) st = kire_vmd_copy_sections(like, out, err);
done:
    kire_mmd_keys_free(&k);
    free(bm.joint);
    free(bm.bone);
    if (st) kire_vmd_free(out);
    return st;
}

/* The time each folded twist shows at each output frame: its limb's warp
 * (腕捩 between 腕 and ひじ, 手捩 between ひじ and 手首), else the frame. */
static float *twist_times(const kire_mmd_model *model, const kire_emphasis_report *rep, int F, kire_error *err)
{
    const int nb = model->n_bones;
    float *t = malloc((size_t)F * nb * sizeof(float) + 1);
    if (!t) {
        kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        return NULL;
    }
    for (int f = 0; f < F; f++)
        for (int b = 0; b < nb; b++) t[(size_t)f * nb + b] = (float)f;
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        const kire_limb_report *lr = &rep->limb[l];
        if (!lr->found || !lr->warp) continue;
        const char *root = rep->base.skel.name[lr->limb.root], *end = rep->base.skel.name[lr->limb.end];
        for (int b = 0; b < nb; b++) {
            if (!strstr(model->bone[b].name, "捩")) continue;
            /* A twist between this limb's root and end: its nearest non-twist ancestor is the root or the mid. */
            int p = model->bone[b].parent;
            while (p >= 0 && strstr(model->bone[p].name, "捩")) p = model->bone[p].parent;
            const char *mid = rep->base.skel.name[lr->limb.mid];
            if (p < 0 || (strcmp(model->bone[p].name, root) && strcmp(model->bone[p].name, mid))) continue;
            (void)end;
            for (int f = 0; f < F; f++) t[(size_t)f * nb + b] = lr->warp[f];
        }
    }
    return t;
}

int kire_mmd_body_radii(const kire_mmd_model *model, double scale, float radius_m[KIRE_PART_COUNT])
{
    static const struct {
        const char *bone;
        int part;
    } map[] = {{"頭", KIRE_PART_HEAD},           {"首", KIRE_PART_NECK},          {"上半身", KIRE_PART_CHEST},
               {"上半身2", KIRE_PART_CHEST},      {"上半身3", KIRE_PART_CHEST},     {"下半身", KIRE_PART_ABDOMEN},
               {"下半身", KIRE_PART_PELVIS},      {"左腕", KIRE_PART_L_UPPERARM},  {"左腕捩", KIRE_PART_L_UPPERARM},
               {"左ひじ", KIRE_PART_L_FOREARM},   {"左手捩", KIRE_PART_L_FOREARM}, {"左手首", KIRE_PART_L_HAND},
               {"右腕", KIRE_PART_R_UPPERARM},    {"右腕捩", KIRE_PART_R_UPPERARM}, {"右ひじ", KIRE_PART_R_FOREARM},
               {"右手捩", KIRE_PART_R_FOREARM},   {"右手首", KIRE_PART_R_HAND},    {"左足", KIRE_PART_L_THIGH},
               {"左ひざ", KIRE_PART_L_SHIN},      {"左足首", KIRE_PART_L_FOOT},    {"右足", KIRE_PART_R_THIGH},
               {"右ひざ", KIRE_PART_R_SHIN},      {"右足首", KIRE_PART_R_FOOT}};
    memset(radius_m, 0, KIRE_PART_COUNT * sizeof(float));
    for (int i = 0; i < model->n_rigid; i++) {
        const kire_mmd_rigid *r = &model->rigid[i];
        if (r->bone < 0 || r->bone >= model->n_bones) continue;
        /* Sphere and capsule: their radius; box: its smallest half extent. */
        double rad = r->shape == 1 ? fmin(r->size[0], fmin(r->size[1], r->size[2])) : r->size[0];
        if (!(rad > 0 && rad < 100)) continue;
        for (size_t k = 0; k < sizeof map / sizeof map[0]; k++)
            if (!strcmp(model->bone[r->bone].name, map[k].bone) && rad * scale > radius_m[map[k].part])
                radius_m[map[k].part] = (float)(rad * scale);
    }
    int n = 0;
    for (int p = 0; p < KIRE_PART_COUNT; p++) n += radius_m[p] > 0;
    return n;
}

kire_status kire_mmd_emphasize(const kire_mmd_model *model, const kire_vmd *in, const kire_emphasis_opts *opts,
                               kire_vmd *out, kire_emphasis_report *rep, kire_motion *emphasised, kire_error *err)
{
    memset(out, 0, sizeof *out);
    const double scale = 0.08;
    kire_emphasis_opts o;
    if (opts) o = *opts;
    else kire_emphasis_opts_default(&o);
    /* The model's own body for penetration, where its rigid bodies give one (unless the caller gave radii). */
    int given = 0;
    for (int p = 0; p < KIRE_PART_COUNT; p++) given |= o.body.radius_m[p] > 0;
    if (!given) kire_mmd_body_radii(model, scale, o.body.radius_m);
    o.limb_mask &= (1u << KIRE_LIMB_LEFT_HAND) | (1u << KIRE_LIMB_RIGHT_HAND);
    if (o.hold > 0 || o.step > 1)
        return kire_error_set(err, KIRE_ERR_UNSUPPORTED, "holds and stepped output change the timeline: not for VMD (yet)");
    kire_motion m, em;
    memset(&em, 0, sizeof em);
    kire_emphasis_report r;
    memset(&r, 0, sizeof r);
    float *tt = NULL;
    unsigned char *changed = NULL;
    kire_status st = kire_mmd_to_motion(model, in, scale, &m, err);
    if (st) return st;
    if ((st = kire_emphasize(&m, &o, &em, &r, err))) goto done;
    if (!(tt = twist_times(model, &r, em.n_frames, err))) {
        st = KIRE_ERR_NOMEM;
        goto done;
    }
    /* Changed: every joint the emphasis moved, and the twists folded into them. */
    changed = calloc((size_t)model->n_bones + 1, 1);
    if (!changed) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto done;
    }
    for (int j = 0, J = m.skel.n_joints; j < J; j++) {
        int b = kire_mmd_bone_find(model, m.skel.name[j]), moved = 0;
        for (size_t i = (size_t)j; i < (size_t)m.n_frames * J && !moved; i += (size_t)J)
            moved = memcmp(&m.local_rot[i * 4], &em.local_rot[i * 4], 4 * sizeof(float)) ||
                    memcmp(&m.local_pos[i * 3], &em.local_pos[i * 3], 3 * sizeof(float));
        if (!moved || b < 0) continue;
        changed[b] = 1;
        for (int p = model->bone[b].parent; p >= 0 && strstr(model->bone[p].name, "捩"); p = model->bone[p].parent) changed[p] = 1;
    }
    st = kire_mmd_from_vmd_motion(model, in, &em, scale, tt, changed, out, err);
done:
    free(changed);
    free(tt);
    kire_motion_free(&m);
    if (!st && emphasised) *emphasised = em;
    else kire_motion_free(&em);
    if (!st && rep) *rep = r;
    else kire_emphasis_report_free(&r);
    return st;
}
