/* limbs.c — finding the hands' and feet's joint chains by name. */
#include "kire/blocks.h"

#include <ctype.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

const char *const kire_limb_names[KIRE_LIMB_COUNT] = {"left_hand", "right_hand", "left_foot", "right_foot"};

/* Candidate (root, mid, end) names per limb, by convention. */
static const char *const candidates[KIRE_LIMB_COUNT][7][3] = {
    {{"LeftArm", "LeftForeArm", "LeftHand"},        /* Kire, Mixamo, many */
     {"LeftShoulder", "LeftElbow", "LeftWrist"},    /* CMU */
     {"lShldr", "lForeArm", "lHand"},               /* Daz / Poser (CMU salsa) */
     {"UpperArm_L", "LowerArm_L", "Hand_L"},        /* Bandai Namco */
     {"L_UpperArm", "L_Forearm", "L_Hand"},
     {"upperarm_l", "lowerarm_l", "hand_l"},        /* Unreal */
     {"左腕", "左ひじ", "左手首"}},                   /* MMD (twist bones folded: kire_mmd_to_motion) */
    {{"RightArm", "RightForeArm", "RightHand"},
     {"RightShoulder", "RightElbow", "RightWrist"},
     {"rShldr", "rForeArm", "rHand"},
     {"UpperArm_R", "LowerArm_R", "Hand_R"},
     {"R_UpperArm", "R_Forearm", "R_Hand"},
     {"upperarm_r", "lowerarm_r", "hand_r"},
     {"右腕", "右ひじ", "右手首"}},
    {{"LeftUpLeg", "LeftLeg", "LeftFoot"},
     {"LeftHip", "LeftKnee", "LeftAnkle"},
     {"lThigh", "lShin", "lFoot"},
     {"UpperLeg_L", "LowerLeg_L", "Foot_L"},
     {"L_Thigh", "L_Calf", "L_Foot"},
     {"thigh_l", "calf_l", "foot_l"},
     {"左足", "左ひざ", "左足首"}},
    {{"RightUpLeg", "RightLeg", "RightFoot"},
     {"RightHip", "RightKnee", "RightAnkle"},
     {"rThigh", "rShin", "rFoot"},
     {"UpperLeg_R", "LowerLeg_R", "Foot_R"},
     {"R_Thigh", "R_Calf", "R_Foot"},
     {"thigh_r", "calf_r", "foot_r"},
     {"右足", "右ひざ", "右足首"}},
};

/* Joint by name, ignoring a namespace prefix ("mixamorig:") and case. */
static int find_joint(const kire_skeleton *s, const char *name, size_t len)
{
    const char *colon = memchr(name, ':', len);
    while (colon) { /* the query may carry a namespace too */
        len -= (size_t)(colon + 1 - name);
        name = colon + 1;
        colon = memchr(name, ':', len);
    }
    for (int j = 0; j < s->n_joints; j++) {
        const char *n = s->name[j], *ns = strrchr(n, ':');
        if (ns) n = ns + 1;
        if (strlen(n) == len && strncasecmp(n, name, len) == 0) return j;
    }
    return -1;
}

kire_status kire_limbs_find(const kire_skeleton *s, const char *spec, kire_limb limbs[KIRE_LIMB_COUNT], int *n_found,
                            kire_error *err)
{
    int found = 0;
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        limbs[l].root = limbs[l].mid = limbs[l].end = -1;
        for (int c = 0; c < 7; c++) {
            int r = find_joint(s, candidates[l][c][0], strlen(candidates[l][c][0]));
            int m = find_joint(s, candidates[l][c][1], strlen(candidates[l][c][1]));
            int e = find_joint(s, candidates[l][c][2], strlen(candidates[l][c][2]));
            if (r >= 0 && m >= 0 && e >= 0 && s->parent[m] == r && s->parent[e] == m) {
                limbs[l].root = r;
                limbs[l].mid = m;
                limbs[l].end = e;
                break;
            }
        }
    }
    /* Overrides: "left_hand=A,B,C;..." */
    const char *p = spec;
    while (p && *p) {
        while (*p == ';' || isspace((unsigned char)*p)) p++;
        if (!*p) break;
        const char *eq = strchr(p, '='), *end = strchr(p, ';');
        if (!end) end = p + strlen(p);
        if (!eq || eq > end)
            return kire_error_set(err, KIRE_ERR_ARG, "limb override '%.*s' needs the form limb=root,mid,end", (int)(end - p), p);
        int l = -1;
        for (int k = 0; k < KIRE_LIMB_COUNT; k++)
            if ((size_t)(eq - p) == strlen(kire_limb_names[k]) && !strncmp(p, kire_limb_names[k], (size_t)(eq - p))) l = k;
        if (l < 0)
            return kire_error_set(err, KIRE_ERR_ARG, "unknown limb '%.*s' (use left_hand, right_hand, left_foot, right_foot)",
                                  (int)(eq - p), p);
        int idx[3], n = 0;
        const char *q = eq + 1;
        while (q < end && n < 3) {
            const char *comma = memchr(q, ',', (size_t)(end - q));
            const char *stop = comma ? comma : end;
            idx[n] = find_joint(s, q, (size_t)(stop - q));
            if (idx[n] < 0) return kire_error_set(err, KIRE_ERR_ARG, "limb %s: no joint named '%.*s' in this skeleton", kire_limb_names[l], (int)(stop - q), q);
            n++;
            q = comma ? comma + 1 : end;
        }
        if (n != 3 || s->parent[idx[1]] != idx[0] || s->parent[idx[2]] != idx[1])
            return kire_error_set(err, KIRE_ERR_ARG, "limb %s needs three joints, each the child of the one before", kire_limb_names[l]);
        limbs[l].root = idx[0];
        limbs[l].mid = idx[1];
        limbs[l].end = idx[2];
        p = end;
    }
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) found += limbs[l].root >= 0;
    if (n_found) *n_found = found;
    return KIRE_OK;
}
