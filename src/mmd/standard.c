/*
 * standard.c — a built-in standard-layout MMD model for when the user gives
 * none: the bones Kire writes, at the proportions of MMD自動トレース v4's
 * trace model (../shared/docs/mmd.md, 1.5): 18.3 units tall, arms 35
 * degrees below horizontal, toes on the floor, leg IK as MMD models have it
 * (40 loops, 1 rad per iteration, knees bending one way only).
 */
#include "kire/mmd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct std_bone {
    const char *name, *parent;
    float x, y, z;                   /* MMD axes, units; left side (+X) only for the paired bones */
    int paired;                      /* 1: a 左 bone, mirrored to 右 */
} std_bone;

#define ARM_C 0.8191520f             /* cos 35 deg */
#define ARM_S 0.5735764f             /* sin 35 deg */

static const std_bone bones[] = {
    {"全ての親", NULL, 0, 0, 0, 0},
    {"センター", "全ての親", 0, 7.927f, 0, 0},
    {"グルーブ", "センター", 0, 9.06f, 0, 0},
    {"上半身", "グルーブ", 0, 11.975f, 0.05f, 0},
    {"上半身2", "上半身", 0, 13.2f, 0.05f, 0},
    {"首", "上半身2", 0, 15.55f, 0.2f, 0},
    {"頭", "首", 0, 16.45f, 0.1f, 0},
    {"下半身", "グルーブ", 0, 11.975f, 0.05f, 0},
    {"左肩", "上半身2", 0.35f, 15.25f, 0.2f, 1},
    {"左腕", "左肩", 1.357f, 15.0f, 0.2f, 1},
    {"左ひじ", "左腕", 1.357f + 2.748f * ARM_C, 15.0f - 2.748f * ARM_S, 0.2f, 1},
    {"左手首", "左ひじ", 1.357f + 5.432f * ARM_C, 15.0f - 5.432f * ARM_S, 0.2f, 1},
    {"左足", "下半身", 0.9645f, 10.9f, 0.05f, 1},
    {"左ひざ", "左足", 0.9645f, 6.487f, -0.007f, 1},
    {"左足首", "左ひざ", 0.9645f, 1.286f, 0.405f, 1},
    {"左つま先", "左足首", 0.9645f, 0.0f, -1.71f, 1},
    {"左足ＩＫ", "全ての親", 0.9645f, 1.286f, 0.405f, 1},
    {"左つま先ＩＫ", "左足ＩＫ", 0.9645f, 0.0f, -1.71f, 1},
};
enum { N_STD = sizeof bones / sizeof bones[0] };

/* The 右 name of a 左 bone (same bytes after the first character). */
static void right_name(const char *left, char *out, size_t cap)
{
    snprintf(out, cap, "右%s", left + strlen("左"));
}

static kire_status add_ik(kire_mmd_model *m, const char *ik, const char *target, const char *const *links, int n_links,
                          int loops, float limit, kire_error *err)
{
    int b = kire_mmd_bone_find(m, ik), t = kire_mmd_bone_find(m, target);
    kire_mmd_bone *B = &m->bone[b];
    B->links = calloc((size_t)n_links, sizeof *B->links);
    if (!B->links) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    B->flags |= 0x0020;
    B->ik_target = t;
    B->ik_loops = loops;
    B->ik_limit = limit;
    B->n_links = n_links;
    for (int k = 0; k < n_links; k++) {
        B->links[k].bone = kire_mmd_bone_find(m, links[k]);
        if (strstr(links[k], "ひざ")) {
            B->links[k].has_limit = 1;
            B->links[k].lo[0] = (float)(-M_PI);
            B->links[k].hi[0] = (float)(-0.5 * M_PI / 180);
        }
    }
    return KIRE_OK;
}

kire_status kire_mmd_model_standard(kire_mmd_model *m, kire_error *err)
{
    memset(m, 0, sizeof *m);
    int n = 0;
    for (int i = 0; i < N_STD; i++) n += bones[i].paired ? 2 : 1;
    m->bone = calloc((size_t)n, sizeof *m->bone);
    if (!m->bone) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    snprintf(m->name, sizeof m->name, "Kire standard");
    for (int side = 0; side < 2; side++)
        for (int i = 0; i < N_STD; i++) {
            const std_bone *s = &bones[i];
            if (side && !s->paired) continue;
            kire_mmd_bone *b = &m->bone[m->n_bones++];
            if (side) right_name(s->name, b->name, sizeof b->name);
            else snprintf(b->name, sizeof b->name, "%s", s->name);
            b->pos[0] = side ? -s->x : s->x;
            b->pos[1] = s->y;
            b->pos[2] = s->z;
            b->ik_target = -1;
            b->parent = -1;
        }
    /* Parents by name, once every bone exists (a 右 bone's parent is its own side's). */
    for (int side = 0, k = 0; side < 2; side++)
        for (int i = 0; i < N_STD; i++) {
            const std_bone *s = &bones[i];
            if (side && !s->paired) continue;
            char pn[KIRE_MMD_NAME_MAX];
            if (s->parent && side && !strncmp(s->parent, "左", strlen("左"))) right_name(s->parent, pn, sizeof pn);
            else snprintf(pn, sizeof pn, "%s", s->parent ? s->parent : "");
            m->bone[k++].parent = s->parent ? kire_mmd_bone_find(m, pn) : -1;
        }
    static const char *const legL[] = {"左ひざ", "左足"}, *const legR[] = {"右ひざ", "右足"};
    static const char *const toeL[] = {"左足首"}, *const toeR[] = {"右足首"};
    kire_status st = add_ik(m, "左足ＩＫ", "左足首", legL, 2, 40, 1.0f, err);
    if (!st) st = add_ik(m, "右足ＩＫ", "右足首", legR, 2, 40, 1.0f, err);
    if (!st) st = add_ik(m, "左つま先ＩＫ", "左つま先", toeL, 1, 3, 4.0f, err);
    if (!st) st = add_ik(m, "右つま先ＩＫ", "右つま先", toeR, 1, 3, 4.0f, err);
    if (st) kire_mmd_model_free(m);
    return st;
}
