/*
 * bake.c — an MMD motion made self-contained for a BVH (kire.h:
 * kire_mmd_bake): a VMD's legs follow 足ＩＫ and つま先ＩＫ, which only an
 * MMD player solves, so the leg bones' own keys (often none) do not pose
 * them; and a model may have several root bones (Miku v2's 足ＩＫ), which a
 * BVH cannot.
 *
 * Every IK chain of the model (足ＩＫ: 足首 via ひざ and 足; つま先ＩＫ: つま先
 * via 足首; hair, ties) is solved each frame from the keyed pose, in bone
 * order, as MMD's players solve it: cyclic coordinate descent, a knee kept
 * turning about its X axis within its range (solve_ik; three.js's
 * CCDIKSolver as its MMDLoader sets it up for a PMD). IK switched off by
 * the VMD's property keys is left off. All in Kire's axes (kire/mmd.h).
 */
#include "kire/mmd.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The joint of m named as bone b of the model, or -1. */
static int joint_of(const kire_motion *m, const kire_mmd_model *model, int b)
{
    if (b < 0 || b >= model->n_bones) return -1;
    for (int j = 0; j < m->skel.n_joints; j++)
        if (!strcmp(m->skel.name[j], model->bone[b].name)) return j;
    return -1;
}

/* Whether the IK bone named name is on at frame f (the last property key at or before f that lists it). */
static int ik_on(const kire_vmd *v, const char *name, uint32_t f)
{
    int on = 1;
    uint32_t best = 0;
    for (int i = 0; v && i < v->n_property_keys; i++) {
        const kire_vmd_property_key *p = &v->property_keys[i];
        if (p->frame > f || p->frame < best) continue;
        for (int k = 0; k < p->n_ik; k++)
            if (!strcmp(p->ik[k].name, name)) on = p->ik[k].enabled, best = p->frame;
    }
    return on;
}

/* One frame's forward kinematics (joints are parents first): world places P[J][3] and turns R[J][4],
 * of joint from and all below it (from 0 with below NULL: every joint). below: J bytes of work. */
static void frame_fk(const kire_motion *m, int f, int from, uint8_t *below, float (*P)[3], float (*R)[4])
{
    const int J = m->skel.n_joints;
    if (below) memset(below, 0, (size_t)J), below[from] = 1;
    for (int j = from; j < J; j++) {
        int p = m->skel.parent[j];
        if (below && j > from && (p < 0 || !below[p])) continue;
        if (below) below[j] = 1;
        const float *lp = &m->local_pos[((size_t)f * J + j) * 3], *lr = &m->local_rot[((size_t)f * J + j) * 4];
        if (p < 0) {
            memcpy(P[j], lp, sizeof P[j]);
            memcpy(R[j], lr, sizeof R[j]);
            continue;
        }
        float t[3];
        kire_quat_rotate(R[p], lp, t);
        for (int c = 0; c < 3; c++) P[j][c] = P[p][c] + t[c];
        kire_quat_mul(R[p], lr, R[j]);
    }
}

/* An IK bone's chain in m's joints: the IK bone, the bone it brings (the effector) and the links from
 * the effector's parent up, each the parent of the one before. 0 where it is not such a chain. */
typedef struct ik_chain {
    int ik, effector, n, link[8];
} ik_chain;

static int chain_of(const kire_motion *m, const kire_mmd_model *model, int b, ik_chain *c)
{
    const kire_mmd_bone *B = &model->bone[b];
    if (B->ik_target < 0 || B->n_links < 1 || B->n_links > 8) return 0;
    c->ik = joint_of(m, model, b), c->effector = joint_of(m, model, B->ik_target), c->n = B->n_links;
    if (c->ik < 0 || c->effector < 0) return 0;
    for (int k = 0; k < c->n; k++) {
        c->link[k] = joint_of(m, model, B->links[k].bone);
        if (c->link[k] < 0 || m->skel.parent[k ? c->link[k - 1] : c->effector] != c->link[k]) return 0;
    }
    return 1;
}

/* A link limited to turns about its X axis (a knee): the sign of the turns it allows in Kire's axes
 * (MMD's range lo..hi about X is -hi..-lo here), 0 for any other link. */
static int x_hinge(const kire_mmd_ik_link *L)
{
    if (!L->has_limit || L->lo[1] != 0 || L->hi[1] != 0 || L->lo[2] != 0 || L->hi[2] != 0) return 0;
    return -L->hi[0] - L->lo[0] >= 0 ? 1 : -1;
}

/* MMD's IK as its players solve it (cyclic coordinate descent, three.js's CCDIKSolver): loops times,
 * each link from the effector's parent up turned by the shortest turn (at most limit radians) that
 * points the effector at the IK bone; a knee's turn kept about its X axis, of the same size, and within
 * its range. Frame f's local rotations change; P/R its world places and turns, kept up to date (below:
 * frame_fk's work). */
static void solve_ik(kire_motion *m, const kire_mmd_bone *B, const ik_chain *c, int f, uint8_t *below, float (*P)[3],
                     float (*R)[4])
{
    const int J = m->skel.n_joints;
    float goal[3];
    memcpy(goal, P[c->ik], sizeof goal);
    for (int it = 0; it < B->ik_loops; it++) {
        int turned = 0;
        for (int k = 0; k < c->n; k++) {
            int l = c->link[k];
            float inv[4], e[3], g[3], de[3], dg[3];
            kire_quat_conj(R[l], inv);
            for (int q = 0; q < 3; q++) de[q] = P[c->effector][q] - P[l][q], dg[q] = goal[q] - P[l][q];
            kire_quat_rotate(inv, de, e);
            kire_quat_rotate(inv, dg, g);
            double ne = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), ng = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
            if (ne < 1e-9 || ng < 1e-9) continue;
            double a[3] = {e[0] / ne, e[1] / ne, e[2] / ne}, b[3] = {g[0] / ng, g[1] / ng, g[2] / ng};
            double angle = acos(fmax(-1, fmin(1, a[0] * b[0] + a[1] * b[1] + a[2] * b[2])));
            if (angle < 1e-5) continue;
            if (B->ik_limit > 0 && angle > B->ik_limit) angle = B->ik_limit;
            float axis[3] = {(float)(a[1] * b[2] - a[2] * b[1]), (float)(a[2] * b[0] - a[0] * b[2]), (float)(a[0] * b[1] - a[1] * b[0])};
            double na = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
            if (na < 1e-12) continue;
            for (int q = 0; q < 3; q++) axis[q] = (float)(axis[q] / na);
            float dq[4], nq[4], *lr = &m->local_rot[((size_t)f * J + l) * 4];
            kire_quat_from_axis_angle(axis, (float)angle, dq);
            kire_quat_mul(lr, dq, nq);
            int hinge = x_hinge(&B->links[k]);
            if (hinge) { /* the same turn about X (three.js's "limitation"), within the knee's range */
                double w = fmin(1, fabs(nq[0])), x = hinge * 2 * acos(w);
                double lo = -B->links[k].hi[0], hi = -B->links[k].lo[0];
                if (lo > hi) { double t = lo; lo = hi, hi = t; }
                x = fmax(lo, fmin(hi, x));
                nq[0] = (float)cos(x / 2), nq[1] = (float)sin(x / 2), nq[2] = nq[3] = 0;
            }
            kire_quat_normalize(nq);
            memcpy(lr, nq, sizeof nq);
            frame_fk(m, f, l, below, P, R);
            turned = 1;
        }
        if (!turned) break;
    }
}

/* Roots after the first hung from it, their world motion kept. */
static void one_root(kire_motion *m, const float *wp_all, const float *wr_all)
{
    const int J = m->skel.n_joints;
    for (int j = 1; j < J; j++) {
        if (m->skel.parent[j] >= 0) continue;
        m->skel.parent[j] = 0;
        for (int c = 0; c < 3; c++) m->skel.offset[j][c] -= m->skel.offset[0][c];
        for (int f = 0; f < m->n_frames; f++) {
            const float *P0 = &wp_all[((size_t)f * J) * 3], *R0 = &wr_all[((size_t)f * J) * 4];
            float inv[4], d[3], q[4];
            kire_quat_conj(R0, inv);
            for (int c = 0; c < 3; c++) d[c] = wp_all[((size_t)f * J + j) * 3 + c] - P0[c];
            kire_quat_rotate(inv, d, &m->local_pos[((size_t)f * J + j) * 3]);
            kire_quat_mul(inv, &wr_all[((size_t)f * J + j) * 4], q);
            memcpy(&m->local_rot[((size_t)f * J + j) * 4], q, sizeof q);
        }
    }
}

kire_status kire_mmd_bake(const kire_mmd_model *model, const kire_vmd *v, kire_motion *m, kire_error *err)
{
    const int J = m->skel.n_joints, F = m->n_frames;
    float *wp = malloc((size_t)F * J * 3 * sizeof *wp), *wr = malloc((size_t)F * J * 4 * sizeof *wr);
    ik_chain *chains = malloc((size_t)(model->n_bones ? model->n_bones : 1) * sizeof *chains);
    int *bone = malloc((size_t)(model->n_bones ? model->n_bones : 1) * sizeof *bone), n = 0;
    uint8_t *below = malloc((size_t)J);
    kire_status st = KIRE_OK;
    if (!wp || !wr || !chains || !bone || !below) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory posing the MMD motion's IK (%d frames)", F);
        goto done;
    }
    for (int b = 0; b < model->n_bones; b++) /* in bone order, as MMD and its players solve them */
        if (chain_of(m, model, b, &chains[n])) bone[n++] = b;
    for (int f = 0; f < F && n; f++) {
        float(*P)[3] = (float(*)[3]) & wp[(size_t)f * J * 3], (*R)[4] = (float(*)[4]) & wr[(size_t)f * J * 4];
        frame_fk(m, f, 0, NULL, P, R);
        for (int i = 0; i < n; i++)
            if (ik_on(v, model->bone[bone[i]].name, (uint32_t)f)) solve_ik(m, &model->bone[bone[i]], &chains[i], f, below, P, R);
    }
    if ((st = kire_motion_fk(m, wp, wr))) goto done;
    one_root(m, wp, wr);
done:
    free(wp);
    free(wr);
    free(chains);
    free(bone);
    free(below);
    return st;
}
