/*
 * looks.c — two looks at one frame (kire_pose_opts.second_look) made one:
 * the second look's labels turned to the first's facing, then averaged in
 * with a weight that falls as the two torsos part.
 */
#include "pose_internal.h"

#include <math.h>
#include <string.h>

/* Torso distance (torso lengths) between two looks up to which the second counts half, and from which not at all. */
#define LOOKS_APART_MIN 0.15f
#define LOOKS_APART_MAX 0.4f

/* The landmark whose mirror image landmark k is (left <-> right; the
 * nose and the aux points are their own). */
int pose_mirror_of(int k)
{
    if (k == 0 || k >= KIRE_POSE_N) return k;
    if (k <= 6) return k <= 3 ? k + 3 : k - 3;
    return k % 2 ? k + 1 : k - 1;
}

/* How far two looks are apart: the mean distance of their shoulders and
 * hips (image), in torso lengths; b's labels mirrored where mirrored. */
static float looks_apart(const pose_look *a, const pose_look *b, int mirrored, float W, float H)
{
    static const int torso[4] = {11, 12, 23, 24};
    float sx = 0.5f * (a->lm[11][0] + a->lm[12][0] - a->lm[23][0] - a->lm[24][0]) * W;
    float sy = 0.5f * (a->lm[11][1] + a->lm[12][1] - a->lm[23][1] - a->lm[24][1]) * H;
    float len = sqrtf(sx * sx + sy * sy), d = 0;
    for (int t = 0; t < 4; t++) {
        int k = torso[t], kb = mirrored ? pose_mirror_of(k) : k;
        d += 0.25f * hypotf((a->lm[k][0] - b->lm[kb][0]) * W, (a->lm[k][1] - b->lm[kb][1]) * H);
    }
    return len > 0 ? d / len : 1e9f;
}

/* b's left and right labels exchanged (every pair). */
static void relabel_look(pose_look *b)
{
    pose_look t = *b;
    for (int k = 0; k < POSE_LM_ALL; k++) {
        int m = pose_mirror_of(k);
        memcpy(b->lm[k], t.lm[m], sizeof b->lm[k]);
        if (k < KIRE_POSE_N) memcpy(b->world[k], t.world[m], sizeof b->world[k]);
    }
}

/* a = the mean of two looks, b weighted by w (visibility and presence: the lower). */
static void average_looks(pose_look *a, const pose_look *b, float w)
{
    for (int k = 0; k < POSE_LM_ALL; k++) {
        for (int c = 0; c < 3; c++) a->lm[k][c] += w * (b->lm[k][c] - a->lm[k][c]);
        for (int c = 3; c < 5; c++) a->lm[k][c] = fminf(a->lm[k][c], b->lm[k][c]);
        if (k < KIRE_POSE_N)
            for (int c = 0; c < 3; c++) a->world[k][c] += w * (b->world[k][c] - a->world[k][c]);
    }
}

/* The solve's left/right repair decides the facing over time; a look
 * LOOKS_APART_MAX or more from the first is another person, or missed. */
void pose_combine_looks(pose_look *a, pose_look *b, float W, float H)
{
    float d = looks_apart(a, b, 0, W, H), dm = looks_apart(a, b, 1, W, H);
    if (dm < d) relabel_look(b), d = dm;
    float w = 0.5f * fminf(1, fmaxf(0, (LOOKS_APART_MAX - d) / (LOOKS_APART_MAX - LOOKS_APART_MIN)));
    if (w > 0) average_looks(a, b, w);
}
